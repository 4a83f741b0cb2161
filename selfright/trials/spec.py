"""The trial spec layer: what one trial asks for and what it gives back (docs/simulation.md).

* :class:`Variation`: the magnitudes of a robot's trial-to-trial variation. It has no defaults:
  each preset carries its own (:func:`selfright.presets.variation`), and a morphology file may
  give one in its ``[variation]`` table (docs/simulation.md).
* :class:`VariationSample`: one trial's draw from a :class:`Variation`.
* :class:`TrialSpec`: one trial's wing commands, seed, variation and duration.
* :class:`TrialResult`: a simulated trial's recordings and metrics.

Values are SI (rad, rad/s, s); the TOML form of a :class:`Variation` has the unit in every key
name (:data:`VARIATION_TOML_KEYS`), as morphology files do.
"""

from __future__ import annotations

import math
from collections.abc import Mapping
from dataclasses import dataclass, field, fields
from typing import TYPE_CHECKING

import numpy as np

from selfright.errors import InputError, check_finite, check_positive_int, check_range
from selfright.geometry.morphology import Morphology
from selfright.units import DEG

if TYPE_CHECKING:
    from selfright.trials import analysis as trial


# ---------------------------------------------------------------------------------------------
# Trial-to-trial variation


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


# ---------------------------------------------------------------------------------------------
# Trial specification and result


@dataclass(frozen=True)
class TrialSpec:
    """One simulated trial (docs/simulation.md). Angles in rad, speeds in rad/s, times in s.

    Attributes
    ----------
    theta_left, theta_right : float
        Final opening of the left and right wing (rad), in [0, pi]; at most the morphology's
        ``theta_wing_max`` (:meth:`check_for`).
    omega_left, omega_right : float
        Mean opening speed of each wing (rad/s), in (0, 100]; a wing with ``theta = 0`` may
        have speed 0.
    seed : int
        Seed of the trial's variation draw (:meth:`Variation.draw`), >= 0.
    variation : Variation
        Magnitudes of the trial-to-trial variation.
    duration : float
        Time simulated after the opening starts (s), in (0, 600]; at most: the trial stops
        earlier once at rest.
    """

    theta_left: float
    theta_right: float
    omega_left: float
    omega_right: float
    seed: int
    variation: Variation
    duration: float = 3.0

    def __post_init__(self) -> None:
        for side, theta, omega in (
            ("left", self.theta_left, self.omega_left),
            ("right", self.theta_right, self.omega_right),
        ):
            theta = check_range(f"theta_{side}", theta, 0.0, math.pi, unit="rad")
            check_range(f"omega_{side}", omega, 0.0, 100.0, lo_open=theta > 0.0, unit="rad/s")
        check_positive_int("seed", self.seed, lo=0)
        if not isinstance(self.variation, Variation):
            raise InputError("variation must be a Variation")
        check_range("duration", self.duration, 0.0, 600.0, lo_open=True, unit="s")

    def check_for(self, m: Morphology) -> None:
        """Check the wing angles against the joint limit of ``m`` (docs/morphology.md).

        Parameters
        ----------
        m : Morphology
            Its ``theta_wing_max`` (rad) bounds ``theta_left`` and ``theta_right``.
        """
        for side, theta in (("left", self.theta_left), ("right", self.theta_right)):
            check_range(f"theta_{side}", theta, 0.0, m.theta_wing_max, unit="rad")

    def mirrored(self) -> TrialSpec:
        """The same trial with the left and right wings swapped."""
        return TrialSpec(
            self.theta_right,
            self.theta_left,
            self.omega_right,
            self.omega_left,
            self.seed,
            self.variation,
            self.duration,
        )


@dataclass(frozen=True)
class TrialResult:
    """A simulated trial (docs/simulation.md): its spec, pose series, metrics and recordings.

    Attributes
    ----------
    spec : TrialSpec
    series : trial.PoseSeries
        Frames at ``t`` (n,): body origin position (n, 3) in W, quaternion (n, 4) wxyz, CoM
        (n, 3), kinetic and potential energy (n,) in J, actuator power (n,) in W, the command
        window and the health error.
    metrics : trial.TrialMetrics
        :func:`selfright.trials.analysis.analyse` of ``series``.
    sample : VariationSample
        The drawn variation.
    wing_angle : ndarray, shape (n, 2)
        Pitch of the (left, right) wing (rad).
    wing_roll : ndarray, shape (n, 2)
        Roll of the (left, right) wing (rad).
    wing_command : ndarray, shape (n, 2)
        Commanded pitch (rad).
    torque : ndarray, shape (n, 2)
        Servo torques (N m).
    contact : ndarray of bool, shape (n, 3)
        Ground contact of (body, left wing, right wing).
    qpos : ndarray, shape (n, nq)
        Full MuJoCo positions, for rendering.
    at_rest : bool
        Whether the trial ended at rest (else at the time limit or on an error).
    model_hash : str
        SHA-256 of the model's MJCF (without the trial's friction scale).
    """

    spec: TrialSpec
    series: trial.PoseSeries
    metrics: trial.TrialMetrics
    sample: VariationSample
    wing_angle: np.ndarray
    wing_roll: np.ndarray
    wing_command: np.ndarray
    torque: np.ndarray
    contact: np.ndarray
    qpos: np.ndarray = field(repr=False)
    at_rest: bool
    model_hash: str

    @property
    def error(self) -> str | None:
        """The health error, or None for a healthy trial."""
        return self.series.error
