"""A robot's observations as a TOML file, for ``selfright calibrate --observations FILE``
(docs/calibration.md): the numbers of the symmetric observations and of the optional
asymmetric ones, and the grids the fit evaluates them on. The study's robot-83g and robot-100g
are ``examples/observations/robot-83g.toml``.
"""

from __future__ import annotations

import tomllib
from collections.abc import Mapping
from dataclasses import dataclass
from pathlib import Path

from selfright.calibration.asymmetric import AsymmetricTargets
from selfright.calibration.joint import ADDED_MASS, ASYMMETRIC_FIT_THETA, JointGrid
from selfright.calibration.observations import SymmetricTargets
from selfright.errors import InputError, check_finite, check_range
from selfright.experiments import protocols as experiments
from selfright.units import DEG

_SYMMETRIC_KEYS = {
    # key: (SymmetricTargets field, factor to SI)
    "never_theta_deg": ("never_theta", DEG),
    "always_theta_deg": ("always_theta", DEG),
    "start_theta_deg": ("start_theta", DEG),
    "end_theta_deg": ("end_theta", DEG),
    "sd_limit_s": ("sd_limit", 1.0),
    "failure_theta_deg": ("failure_theta", DEG),
}
_ASYMMETRIC_KEYS = {
    "small_theta_deg": ("small_theta", DEG),
    "large_theta_deg": ("large_theta", DEG),
    "p_large": ("p_large", 1.0),
    "p_small_symmetric": ("p_small_symmetric", 1.0),
    "p_small_asymmetric": ("p_small_asymmetric", 1.0),
    "p_tolerance": ("p_tolerance", 1.0),
}


@dataclass(frozen=True)
class ObservationSet:
    """A robot's observations and the fit's grids (docs/calibration.md).

    Attributes
    ----------
    symmetric : SymmetricTargets
        The symmetric observations' numbers.
    theta_wing, omega_wing : tuple of float
        The symmetric grid (rad, rad/s).
    asymmetric : AsymmetricTargets or None
        The asymmetric observations' numbers; None if the file has no ``[asymmetric]`` table.
    added_mass : float
        Mass that makes the asymmetric robot from the symmetric one (kg).
    asymmetric_theta : tuple of float
        The openings of each wing in the fit's asymmetric grid (rad).
    source : str
        The file it was read from.
    """

    symmetric: SymmetricTargets
    theta_wing: tuple[float, ...]
    omega_wing: tuple[float, ...]
    asymmetric: AsymmetricTargets | None
    added_mass: float
    asymmetric_theta: tuple[float, ...]
    source: str = ""

    def joint_grid(self) -> JointGrid:
        """The grids of a joint fit on these observations."""
        return JointGrid(self.theta_wing, self.omega_wing, asymmetric_theta=self.asymmetric_theta)


def _numbers(
    table: Mapping[str, object],
    keys: Mapping[str, tuple[str, float]],
    other: tuple[str, ...],
    where: str,
) -> dict[str, float]:
    """The table's numbers as keyword arguments (SI) of the targets; unknown keys refused."""
    if not isinstance(table, Mapping):
        raise InputError(f"{where} must be a table")
    unknown = sorted(set(table) - set(keys) - set(other))
    if unknown:
        valid = ", ".join([*keys, *other])
        raise InputError(f"{where}: unknown key {unknown[0]!r}; valid keys: {valid}")
    return {
        field: check_finite(f"{where} {key}", table[key]) * factor
        for key, (field, factor) in keys.items()
        if key in table
    }


def _grid(
    table: Mapping[str, object], key: str, default: tuple[float, ...], where: str
) -> tuple[float, ...]:
    """The grid ``table[key]`` in degrees (or deg/s) as SI, ``default`` where absent."""
    if key not in table:
        return default
    values = table[key]
    if not isinstance(values, list) or not values:
        raise InputError(f"{where} {key} must be a non-empty list of numbers")
    return tuple(check_finite(f"{where} {key}", v) * DEG for v in values)


def read_observations(path: str | Path) -> ObservationSet:
    """Read an observation file (docs/calibration.md); every key is optional and keeps the
    study's value when left out. Raises :class:`InputError` on an unknown table or key, a value
    out of its range, or a file that is not TOML.

    Parameters
    ----------
    path : str or Path
        The TOML file.
    """
    path = Path(path)
    try:
        doc = tomllib.loads(path.read_text())
    except (OSError, UnicodeDecodeError, tomllib.TOMLDecodeError) as exc:
        raise InputError(f"--observations {path}: cannot read it as TOML ({exc})") from None
    extra = sorted(set(doc) - {"symmetric", "asymmetric"})
    if extra:
        raise InputError(
            f"--observations {path}: unknown table {extra[0]!r}; valid: symmetric, asymmetric"
        )
    sym = doc.get("symmetric", {})
    where = f"{path} [symmetric]"
    grids = ("theta_wing_deg", "omega_wing_deg_s")
    targets = SymmetricTargets(**_numbers(sym, _SYMMETRIC_KEYS, grids, where))
    theta = _grid(sym, "theta_wing_deg", experiments.SYMMETRIC_THETA_WING, where)
    omega = _grid(sym, "omega_wing_deg_s", experiments.SYMMETRIC_OMEGA_WING, where)
    asym = doc.get("asymmetric")
    if asym is None:
        return ObservationSet(
            targets, theta, omega, None, ADDED_MASS, ASYMMETRIC_FIT_THETA, str(path)
        )
    where = f"{path} [asymmetric]"
    numbers = _numbers(asym, _ASYMMETRIC_KEYS, ("added_mass_kg", "theta_deg"), where)
    added = check_range(
        f"{where} added_mass_kg", asym.get("added_mass_kg", ADDED_MASS), 0.0, 1.0, unit="kg"
    )
    return ObservationSet(
        targets,
        theta,
        omega,
        AsymmetricTargets(**numbers),
        added,
        _grid(asym, "theta_deg", ASYMMETRIC_FIT_THETA, where),
        str(path),
    )
