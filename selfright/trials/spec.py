"""A robot's trial-to-trial variation (docs/simulation.md).

* :class:`Variation`: the magnitudes of a robot's trial-to-trial variation. It has no defaults:
  each preset carries its own (:func:`selfright.presets.variation`), and a morphology file may
  give one in its ``[variation]`` table (docs/simulation.md).
* :class:`VariationSample`: one trial's draw from a :class:`Variation`.

The simulator's trial input and output, :class:`~selfright.sim.trial.TrialSpec` and
:class:`~selfright.sim.trial.TrialResult`, live beside the simulator in :mod:`selfright.sim.trial`;
this module sits below the presets, which read a robot's variation, so it keeps only that.

Values are SI (rad, rad/s, s); the TOML form of a :class:`Variation` has the unit in every key
name (:data:`VARIATION_TOML_KEYS`), as morphology files do.
"""

from __future__ import annotations

import math
from collections.abc import Mapping
from dataclasses import dataclass, fields
from typing import TYPE_CHECKING

import numpy as np

from selfright import deprecation
from selfright.errors import InputError, check_finite, check_positive_int, check_range
from selfright.units import DEG

if TYPE_CHECKING:
    pass


@dataclass(frozen=True)
class Variation:
    """Magnitudes of the trial-to-trial variation (docs/simulation.md). Each is the half-width
    of a uniform distribution; every field is required, and each preset gives its own values
    (:func:`selfright.presets.variation`).

    Attributes
    ----------
    pitch, roll : float
        Initial body pitch (about y_B) and roll (about x_B) perturbation (rad), valid
        [0, 10] deg.
    yaw : float
        Initial heading perturbation (rad), valid [0, 180] deg.
    friction_scale : float
        Relative friction change: friction * U(1 - f, 1 + f) (-), valid [0, 0.5].
    delay : float
        Servo start delay (s), drawn in U(0, delay) for each wing, valid [0, 0.5] s.
    speed_scale : float
        Relative servo speed change: omega * U(1 - s, 1 + s) for each wing (-), valid [0, 0.5].
    friction_part_scale : float
        Relative friction change of each part's contacts with the ground, on top of
        ``friction_scale``: the body's, the left wing's and the right wing's friction are each
        multiplied by U(1 - g, 1 + g) (-), valid [0, 0.5]; 0: every contact the same.
    """

    pitch: float  # rad
    roll: float  # rad
    yaw: float  # rad
    friction_scale: float  # -
    delay: float  # s
    speed_scale: float  # -
    friction_part_scale: float  # -

    def __post_init__(self) -> None:
        check_range("variation pitch", self.pitch, 0.0, 10.0 * DEG, unit="rad")
        check_range("variation roll", self.roll, 0.0, 10.0 * DEG, unit="rad")
        check_range("variation yaw", self.yaw, 0.0, math.pi, unit="rad")
        check_range("variation friction_scale", self.friction_scale, 0.0, 0.5)
        check_range("variation delay", self.delay, 0.0, 0.5, unit="s")
        check_range("variation speed_scale", self.speed_scale, 0.0, 0.5)
        check_range("variation friction_part_scale", self.friction_part_scale, 0.0, 0.5)

    @classmethod
    def none(cls) -> Variation:
        """No variation: every trial of a spec is the same."""
        return cls(0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0)

    def draw(self, seed: int) -> VariationSample:
        """The variation of one trial, drawn from ``default_rng(seed)``.

        The same number of values is drawn in the same order whatever the magnitudes, so a
        seed means the same relative draw for any :class:`Variation`.

        Parameters
        ----------
        seed : int
            The trial's seed, >= 0.
        """
        seed = check_positive_int("seed", seed, lo=0)
        # The part frictions come last: the first 8 values are those of a draw of 8, so
        # the other fields' draws do not depend on whether the part frictions vary.
        u = np.random.default_rng(seed).uniform(-1.0, 1.0, size=11)
        return VariationSample(
            pitch=float(self.pitch * u[0]),
            roll=float(self.roll * u[1]),
            yaw=float(self.yaw * u[2]),
            friction_scale=float(1.0 + self.friction_scale * u[3]),
            delay=(float(self.delay * 0.5 * (1 + u[4])), float(self.delay * 0.5 * (1 + u[5]))),
            speed_scale=(
                float(1.0 + self.speed_scale * u[6]),
                float(1.0 + self.speed_scale * u[7]),
            ),
            friction_part_scale=(
                float(1.0 + self.friction_part_scale * u[8]),
                float(1.0 + self.friction_part_scale * u[9]),
                float(1.0 + self.friction_part_scale * u[10]),
            ),
        )


@dataclass(frozen=True)
class VariationSample:
    """One trial's drawn variation (:meth:`Variation.draw`).

    Attributes
    ----------
    pitch, roll : float
        Rotation of the settled pose about y_B and x_B, through the CoM (rad).
    yaw : float
        Rotation about the vertical (rad).
    friction_scale : float
        Factor on every geom's sliding friction (-), in [0.5, 1.5].
    delay : tuple of float
        Servo start delay of the (left, right) wing (s), >= 0.
    speed_scale : tuple of float
        Factor on the mean opening speed of the (left, right) wing (-), in [0.5, 1.5].
    friction_part_scale : tuple of float
        Further factor on the sliding friction of the (body, left wing, right wing) contacts
        with the ground (-), in [0.5, 1.5].
    """

    pitch: float
    roll: float
    yaw: float
    friction_scale: float
    delay: tuple[float, float]
    speed_scale: tuple[float, float]
    friction_part_scale: tuple[float, float, float] = (1.0, 1.0, 1.0)


VARIATION_TOML_KEYS: dict[str, str] = {
    # field: key in a preset or morphology file's [variation] table, SI unit in the name
    "pitch": "pitch_rad",
    "roll": "roll_rad",
    "yaw": "yaw_rad",
    "friction_scale": "friction_scale",
    "delay": "delay_s",
    "speed_scale": "speed_scale",
    "friction_part_scale": "friction_part_scale",
}
"""The TOML key of each :class:`Variation` field (SI units, so no conversion factors)."""


def variation_to_toml_dict(v: Variation) -> dict[str, float]:
    """The variation as a TOML-ready ``[variation]`` table, units in the key names.

    Parameters
    ----------
    v : Variation
        Written with the keys of :data:`VARIATION_TOML_KEYS`.
    """
    return {VARIATION_TOML_KEYS[f.name]: float(getattr(v, f.name)) for f in fields(v)}


def variation_from_toml_dict(
    data: Mapping[str, object], base: Variation, source: str = "morphology file"
) -> Variation:
    """Build and validate a variation from a ``[variation]`` table.

    Keys that the table leaves out keep their value in ``base``. Raises :class:`InputError`
    on an unknown key or a value out of range.

    Parameters
    ----------
    data : mapping of str to number
        The table: keys of :data:`VARIATION_TOML_KEYS` (units in the names) to values.
    base : Variation
        The values of the keys that ``data`` leaves out.
    source : str
        What the table comes from (a file name), named in error messages.
    """
    by_key = {key: name for name, key in VARIATION_TOML_KEYS.items()}
    unknown = sorted(set(data) - set(by_key))
    if unknown:
        raise InputError(
            f"{source}: unknown key {unknown[0]!r} in [variation]; valid keys: "
            + ", ".join(VARIATION_TOML_KEYS.values())
        )
    values = {f.name: getattr(base, f.name) for f in fields(base)}
    for key, value in data.items():
        values[by_key[key]] = check_finite(f"variation {key}", value)
    return Variation(**values)


_RENAMED = {
    "TrialSpec": "selfright.sim.trial.TrialSpec",
    "TrialResult": "selfright.sim.trial.TrialResult",
}


def __getattr__(name: str) -> object:
    """Deprecated names: the trial types moved to :mod:`selfright.sim.trial`."""
    return deprecation.forward(__name__, name, _RENAMED)
