"""The fitted parameters of the calibration: their physical ranges, their starting values, their
scaling to the unit box, and how a parameter vector applies to a morphology and a trial variation
(docs/calibration.md)."""

from __future__ import annotations

import math
from collections.abc import Sequence
from dataclasses import dataclass

import numpy as np
import numpy.typing as npt

from selfright.errors import InputError
from selfright.geometry.morphology import Morphology
from selfright.trials.spec import Variation
from selfright.units import DEG

PRESET = "robot-83g"
"""The preset that is calibrated; ``robot-100g`` shares its fitted values."""


@dataclass(frozen=True)
class FittedParameter:
    """One fitted parameter: where it goes, its starting value and its bounds (SI).

    Attributes
    ----------
    name : str
        Key in ``calibration.json``.
    target : {"morphology", "variation"}
        The object that the value goes into.
    field : str
        The :class:`Morphology` or :class:`Variation` field; ``"com_body_x"`` and
        ``"com_body_z"`` for the body CoM's components.
    start : float
        Starting value: the study's morphology, the assumed variation (``unit``).
    lo, hi : float
        Lower and upper bounds, closed (``unit``).
    unit : str
        SI unit of the values, "-" for none.
    note : str
        Why these bounds.
    """

    name: str  # key in calibration.json
    target: str  # "morphology" or "variation"
    field: str  # Morphology or Variation field; "com_body_x"/"com_body_z" for the CoM
    start: float  # starting value (the study's morphology, the assumed variation)
    lo: float  # lower bound
    hi: float  # upper bound
    unit: str
    note: str  # why these bounds


PARAMETERS: tuple[FittedParameter, ...] = (
    FittedParameter(
        "roll_per_pitch",
        "morphology",
        "roll_per_pitch",
        1.0,
        0.6,
        1.4,
        "-",
        "without roll the model never rights; roll near pitch",
    ),
    FittedParameter(
        "roll_axis_y",
        "morphology",
        "roll_axis_y",
        0.0,
        0.0,
        0.0225,
        "m",
        "from the sagittal plane out to the body's side (w_body / 2)",
    ),
    FittedParameter(
        "x_hinge",
        "morphology",
        "x_hinge",
        0.005,
        -0.005,
        0.010,
        "m",
        "near the body's front face: 0.5 cm behind to 1 cm ahead of it",
    ),
    FittedParameter(
        "z_hinge",
        "morphology",
        "z_hinge",
        0.025,
        0.018,
        0.030,
        "m",
        "near the body's top (h_body = 2.5 cm)",
    ),
    FittedParameter(
        "com_body_x",
        "morphology",
        "com_body_x",
        -0.035,
        -0.065,
        -0.010,
        "m",
        "within the 8 cm body, at least 1.5 cm from either end",
    ),
    FittedParameter(
        "com_body_z",
        "morphology",
        "com_body_z",
        0.0125,
        0.005,
        0.020,
        "m",
        "within the 2.5 cm body, at least 0.5 cm from top and bottom",
    ),
    FittedParameter(
        "friction",
        "morphology",
        "friction",
        0.8,
        0.4,
        1.2,
        "-",
        "plastic or metal on rigid flat ground",
    ),
    FittedParameter(
        "servo_kp",
        "morphology",
        "servo_kp",
        2.0,
        0.5,
        5.0,
        "N m/rad",
        "a small hobby servo reaches its stall torque within a few degrees",
    ),
    FittedParameter(
        "servo_damping",
        "morphology",
        "servo_damping",
        0.02,
        0.002,
        0.05,
        "N m s/rad",
        "small hobby servo",
    ),
    FittedParameter(
        "servo_torque_max",
        "morphology",
        "servo_torque_max",
        0.25,
        0.10,
        0.40,
        "N m",
        "small hobby servos stall at 1 to 4 kg cm",
    ),
    FittedParameter(
        "variation_pitch",
        "variation",
        "pitch",
        2.0 * DEG,
        0.0,
        4.0 * DEG,
        "rad",
        "initial pitch scatter",
    ),
    FittedParameter(
        "variation_roll",
        "variation",
        "roll",
        2.0 * DEG,
        0.0,
        4.0 * DEG,
        "rad",
        "initial roll scatter",
    ),
    FittedParameter(
        "variation_yaw",
        "variation",
        "yaw",
        5.0 * DEG,
        0.0,
        10.0 * DEG,
        "rad",
        "initial heading scatter",
    ),
    FittedParameter(
        "variation_friction_scale",
        "variation",
        "friction_scale",
        0.1,
        0.0,
        0.2,
        "-",
        "relative friction scatter",
    ),
    FittedParameter(
        "variation_delay", "variation", "delay", 0.02, 0.0, 0.04, "s", "servo start delay"
    ),
    FittedParameter(
        "variation_speed_scale",
        "variation",
        "speed_scale",
        0.05,
        0.0,
        0.1,
        "-",
        "relative servo speed scatter",
    ),
)
"""The fitted parameters, their starting values and their bounds (docs/calibration.md)."""

_LO = np.array([p.lo for p in PARAMETERS])
_HI = np.array([p.hi for p in PARAMETERS])

_BY_NAME = {p.name: p for p in PARAMETERS}
_VARIATION_PARAMETERS = tuple(p for p in PARAMETERS if p.target == "variation")
_SERVO_PARAMETERS = tuple(
    p
    for p in PARAMETERS
    if p.field in ("friction", "servo_kp", "servo_damping", "servo_torque_max")
)

OBLIQUE_AXIS_PARAMETERS: tuple[FittedParameter, ...] = (
    FittedParameter(
        "wing_axis_sweep",
        "morphology",
        "wing_axis_sweep",
        40.0 * DEG,
        20.0 * DEG,
        60.0 * DEG,
        "rad",
        "the hinge axis swept rearward at its outer end, as a four-bar linkage's output axis",
    ),
    FittedParameter(
        "wing_axis_tilt",
        "morphology",
        "wing_axis_tilt",
        5.0 * DEG,
        -10.0 * DEG,
        15.0 * DEG,
        "rad",
        "the hinge axis tilted dorsally at its outer end; a few degrees either way",
    ),
    FittedParameter(
        "wing_pivot_y",
        "morphology",
        "wing_pivot_y",
        0.015,
        0.0,
        0.015,
        "m",
        "the hinge's pivot from the midline out to the body's side (w_body / 2 = 1.5 cm)",
    ),
    _BY_NAME["x_hinge"],
    FittedParameter(
        "z_hinge",
        "morphology",
        "z_hinge",
        0.032,
        0.018,
        0.035,
        "m",
        "near the body's top (h_body = 2.5 cm), up to 1 cm above it (a servo horn)",
    ),
    FittedParameter(
        "com_body_x",
        "morphology",
        "com_body_x",
        -0.0325,
        -0.065,
        -0.010,
        "m",
        "within the 8 cm body, at least 1.5 cm from either end",
    ),
    _BY_NAME["com_body_z"],
    *_SERVO_PARAMETERS,
    *_VARIATION_PARAMETERS,
    FittedParameter(
        "variation_friction_part_scale",
        "variation",
        "friction_part_scale",
        0.05,
        0.0,
        0.2,
        "-",
        "relative friction scatter of each part's contacts (shell and body wear differently)",
    ),
)
"""The fitted parameters of the oblique-axis wing joint (docs/roll.md, docs/calibration.md):
the hinge axis's sweep and tilt, its pivot, the body CoM, friction, servos and the variation;
its pitch axis has no coupled roll (``roll_per_pitch = 0``)."""

BODY_FRONT_RADIUS = FittedParameter(
    "body_front_radius",
    "morphology",
    "body_front_radius",
    0.005,
    0.0,
    0.0125,
    "m",
    "the rounding of the body's front edges, on which the robot stands in the head-stand: "
    "from square edges to a half-round front (h_body / 2)",
)
"""The radius of the rounded body front (docs/morphology.md#structural-options), fitted where
the base has a rounded front."""

SHELL_REAR_VERTEX = FittedParameter(
    "D",
    "morphology",
    "D",
    0.15,
    0.12,
    0.18,
    "m",
    "the wing shell's rear vertex behind the front, from two thirds of the ellipsoid's length "
    "L to all of it; quasi-statically it sets how far the body rises toward the head-stand "
    "at small openings (docs/roll.md)",
)
"""The wing shells' rear vertex ``D`` (docs/morphology.md), fitted where the base has a rounded
front."""

OBLIQUE_ROUNDED_FRONT_PARAMETERS: tuple[FittedParameter, ...] = (
    *OBLIQUE_AXIS_PARAMETERS,
    BODY_FRONT_RADIUS,
    SHELL_REAR_VERTEX,
)
"""The fitted parameters of the oblique-axis wing joint with a rounded body front
(docs/roll.md): :data:`OBLIQUE_AXIS_PARAMETERS`, then the two fields that shape the
head-stand, :data:`BODY_FRONT_RADIUS` and :data:`SHELL_REAR_VERTEX`."""


@dataclass(frozen=True)
class ParameterSet:
    """The fitted parameters of one wing-joint structure, with their scaling to the unit box
    (docs/calibration.md).

    Attributes
    ----------
    name : str
        The structure: ``"pitch-then-roll"`` or ``"oblique-axis"``.
    parameters : tuple of FittedParameter
        The parameters, in the order of every parameter vector of this set.
    """

    name: str
    parameters: tuple[FittedParameter, ...]

    @property
    def lo(self) -> npt.NDArray[np.float64]:
        """Lower bounds (SI), shape (d,)."""
        return np.array([p.lo for p in self.parameters])

    @property
    def hi(self) -> npt.NDArray[np.float64]:
        """Upper bounds (SI), shape (d,)."""
        return np.array([p.hi for p in self.parameters])

    @property
    def start(self) -> npt.NDArray[np.float64]:
        """Starting values (SI), shape (d,)."""
        return np.array([p.start for p in self.parameters])

    def to_scaled(self, x: npt.ArrayLike) -> npt.NDArray[np.float64]:
        """Parameters (SI) scaled to their bounds, u in [0, 1]; not clipped.

        Parameters
        ----------
        x : array_like, shape (d,) or (n, d)
            Parameter values (SI), in this set's order.
        """
        scaled: npt.NDArray[np.float64] = (np.asarray(x, dtype=float) - self.lo) / (
            self.hi - self.lo
        )
        return scaled

    def from_scaled(self, u: npt.ArrayLike) -> npt.NDArray[np.float64]:
        """Inverse of :meth:`to_scaled`; u is clipped to [0, 1] so bounds always hold.

        Parameters
        ----------
        u : array_like, shape (d,) or (n, d)
            Scaled parameters (-), in this set's order.
        """
        clipped = np.clip(np.asarray(u, dtype=float), 0.0, 1.0)
        x: npt.NDArray[np.float64] = self.lo + clipped * (self.hi - self.lo)
        return x

    def prior(self, u: npt.ArrayLike) -> float:
        """Mean squared distance of scaled parameters ``u`` from the starting point (-).

        Parameters
        ----------
        u : array_like, shape (d,)
            Scaled parameters (-), in this set's order.
        """
        d = np.asarray(u, dtype=float) - self.to_scaled(self.start)
        return float(np.mean(d * d))

    def apply(self, x: npt.ArrayLike, base: Morphology) -> tuple[Morphology, Variation]:
        """The morphology and variation of parameters ``x`` (SI, this set's order).

        Parameters
        ----------
        x : array_like, shape (d,)
            Parameter values (SI), each within its bounds (else :class:`InputError`).
        base : Morphology
            The morphology whose fields that are not fitted are kept.
        """
        return _apply(self.parameters, x, base)

    def values_of(self, m: Morphology, variation: Variation) -> npt.NDArray[np.float64]:
        """The parameters' current values in ``m`` and ``variation`` (SI), shape (d,).

        Parameters
        ----------
        m : Morphology
            The morphology.
        variation : Variation
            The trial variation.
        """
        return np.array([_value_of(p, m, variation) for p in self.parameters])


def fitted_document(
    parameters: Sequence[FittedParameter], x: Sequence[float]
) -> dict[str, dict[str, object]]:
    """The ``fitted`` entry of ``calibration.json``: each parameter's value, unit, starting
    value, bounds and target (SI).

    Parameters
    ----------
    parameters : sequence of FittedParameter
        The fitted parameters.
    x : sequence of float
        Their values (SI), in the same order.
    """
    return {
        p.name: {
            "value": float(v),
            "unit": p.unit,
            "start": p.start,
            "bounds": [p.lo, p.hi],
            "target": f"{p.target}.{p.field}",
        }
        for p, v in zip(parameters, x, strict=True)
    }


PITCH_THEN_ROLL = ParameterSet("pitch-then-roll", PARAMETERS)
"""The parameters of the pitch-then-roll joint, :data:`PARAMETERS`."""
OBLIQUE_AXIS = ParameterSet("oblique-axis", OBLIQUE_AXIS_PARAMETERS)
"""The parameters of the oblique-axis joint, :data:`OBLIQUE_AXIS_PARAMETERS`."""
OBLIQUE_ROUNDED_FRONT = ParameterSet("oblique-axis-rounded-front", OBLIQUE_ROUNDED_FRONT_PARAMETERS)
"""The parameters of the oblique-axis joint with a rounded body front,
:data:`OBLIQUE_ROUNDED_FRONT_PARAMETERS`."""


def parameter_set(m: Morphology) -> ParameterSet:
    """The parameters to fit for ``m``'s wing-joint structure: :data:`OBLIQUE_AXIS` where it
    gives a ``wing_axis`` (:data:`OBLIQUE_ROUNDED_FRONT` where it also gives a
    ``body_front_radius``), else :data:`PITCH_THEN_ROLL` (docs/calibration.md).

    Parameters
    ----------
    m : Morphology
        The base morphology of a calibration.
    """
    if m.wing_axis is None:
        return PITCH_THEN_ROLL
    return OBLIQUE_AXIS if m.body_front_radius is None else OBLIQUE_ROUNDED_FRONT


def oblique_axis(sweep: float, tilt: float) -> tuple[float, float, float]:
    """The left wing's hinge axis swept rearward by ``sweep`` at its outer end and tilted
    dorsally by ``tilt`` (docs/roll.md): (-sin s cos t, cos s cos t, sin t), a unit vector.

    Parameters
    ----------
    sweep, tilt : float
        Angles (rad).
    """
    return (
        -math.sin(sweep) * math.cos(tilt),
        math.cos(sweep) * math.cos(tilt),
        math.sin(tilt),
    )


def axis_angles(axis: Sequence[float]) -> tuple[float, float]:
    """The (sweep, tilt) of a left hinge axis (rad), the inverse of :func:`oblique_axis`.

    Parameters
    ----------
    axis : sequence of 3 float
        A direction in B (any length > 0).
    """
    a = np.asarray(axis, dtype=float)
    a = a / np.linalg.norm(a)
    return math.atan2(-a[0], a[1]), math.asin(float(np.clip(a[2], -1.0, 1.0)))


START = np.array([p.start for p in PARAMETERS])
"""Starting values (SI), shape (d,)."""

PRIOR_WEIGHT = 0.5
"""lambda of the criterion's pull toward the starting values (docs/calibration.md)."""


def to_scaled(x: npt.ArrayLike) -> npt.NDArray[np.float64]:
    """Parameters (SI, in :data:`PARAMETERS` order) scaled to their bounds: u in [0, 1].

    Parameters
    ----------
    x : array_like, shape (d,) or (n, d)
        Parameter values (SI), d = ``len(PARAMETERS)``; not clipped.
    """
    scaled: npt.NDArray[np.float64] = (np.asarray(x, dtype=float) - _LO) / (_HI - _LO)
    return scaled


def from_scaled(u: npt.ArrayLike) -> npt.NDArray[np.float64]:
    """Inverse of :func:`to_scaled`; u is clipped to [0, 1] so bounds always hold.

    Parameters
    ----------
    u : array_like, shape (d,) or (n, d)
        Scaled parameters (-), in :data:`PARAMETERS` order.
    """
    x: npt.NDArray[np.float64] = _LO + np.clip(np.asarray(u, dtype=float), 0.0, 1.0) * (_HI - _LO)
    return x


def prior(u: npt.ArrayLike) -> float:
    """Mean squared distance of scaled parameters ``u`` from the starting point (-).

    Parameters
    ----------
    u : array_like, shape (d,)
        Scaled parameters (-), in :data:`PARAMETERS` order.
    """
    d = np.asarray(u, dtype=float) - to_scaled(START)
    return float(np.mean(d * d))


def apply(x: npt.ArrayLike, base: Morphology) -> tuple[Morphology, Variation]:
    """The morphology and variation of parameters ``x`` (SI, :data:`PARAMETERS` order).

    Parameters
    ----------
    x : array_like, shape (d,)
        Parameter values (SI), each within its bounds (else :class:`InputError`).
    base : Morphology
        The morphology whose fields that are not fitted are kept.
    """
    return _apply(PARAMETERS, x, base)


def _apply(
    parameters: Sequence[FittedParameter], x: npt.ArrayLike, base: Morphology
) -> tuple[Morphology, Variation]:
    """:meth:`ParameterSet.apply` of ``parameters``; the variation fields that they leave out
    are 0."""
    values = np.asarray(x, dtype=float)
    if values.shape != (len(parameters),):
        raise InputError(f"x must have {len(parameters)} values, got shape {values.shape}")
    morph: dict[str, object] = {}
    var: dict[str, float] = {
        "pitch": 0.0,
        "roll": 0.0,
        "yaw": 0.0,
        "friction_scale": 0.0,
        "delay": 0.0,
        "speed_scale": 0.0,
        "friction_part_scale": 0.0,
    }
    com = list(base.body_com)
    for p, v in zip(parameters, values, strict=True):
        if not (math.isfinite(v) and p.lo <= v <= p.hi):
            raise InputError(f"{p.name} must be in [{p.lo:g}, {p.hi:g}] {p.unit}, got {v!r}")
        if p.field in ("com_body_x", "com_body_z"):
            com["xyz".index(p.field[-1])] = float(v)
        elif p.target == "morphology":
            morph[p.field] = float(v)
        else:
            var[p.field] = float(v)
    morph["com_body"] = (com[0], 0.0, com[2])
    return base.replace(**_joint_fields(morph, base)), Variation(**var)


def _joint_fields(morph: dict[str, object], base: Morphology) -> dict[str, object]:
    """``morph`` with the oblique axis's sweep, tilt and pivot turned into ``wing_axis`` and
    ``wing_pivot``: the pivot lies at (x_hinge, wing_pivot_y, z_hinge)."""
    if "wing_axis_sweep" not in morph:
        return morph
    out = dict(morph)
    sweep, tilt = float(out.pop("wing_axis_sweep")), float(out.pop("wing_axis_tilt"))  # type: ignore[arg-type]
    y = float(out.pop("wing_pivot_y"))  # type: ignore[arg-type]
    x_h = float(out.get("x_hinge", base.x_hinge))  # type: ignore[arg-type]
    z_h = float(out.get("z_hinge", base.z_hinge))  # type: ignore[arg-type]
    out["wing_axis"] = oblique_axis(sweep, tilt)
    out["wing_pivot"] = (x_h, y, z_h)
    out["roll_per_pitch"] = 0.0
    return out


def _value_of(p: FittedParameter, m: Morphology, variation: Variation) -> float:
    """The value of parameter ``p`` in ``m`` and ``variation`` (SI)."""
    if p.field in ("com_body_x", "com_body_z"):
        return float(m.body_com["xyz".index(p.field[-1])])
    if p.field in ("wing_axis_sweep", "wing_axis_tilt"):
        axis = m.wing_axis if m.wing_axis is not None else (0.0, 1.0, 0.0)
        return axis_angles(axis)[p.field == "wing_axis_tilt"]
    if p.field == "wing_pivot_y":
        return 0.0 if m.wing_pivot is None else float(m.wing_pivot[1])
    if p.field == "body_front_radius":
        return 0.0 if m.body_front_radius is None else float(m.body_front_radius)
    if p.target == "morphology":
        return float(getattr(m, p.field))
    return float(getattr(variation, p.field))


def values_of(m: Morphology, variation: Variation) -> npt.NDArray[np.float64]:
    """The fitted parameters' current values in ``m`` and ``variation`` (SI), shape (d,).

    Parameters
    ----------
    m : Morphology
        The morphology (its body CoM gives ``com_body_x`` and ``com_body_z``).
    variation : Variation
        The trial variation.
    """
    return PITCH_THEN_ROLL.values_of(m, variation)
