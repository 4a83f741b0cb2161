"""The fitted parameters of the calibration: their physical ranges, their starting values, their
scaling to the unit box, and how a parameter vector applies to a morphology and a trial variation
(docs/calibration.md)."""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np
import numpy.typing as npt

from selfright.errors import InputError
from selfright.experiments.protocols import DEG
from selfright.geometry.morphology import Morphology
from selfright.trials.spec import Variation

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
    values = np.asarray(x, dtype=float)
    if values.shape != (len(PARAMETERS),):
        raise InputError(f"x must have {len(PARAMETERS)} values, got shape {values.shape}")
    morph: dict[str, object] = {}
    var: dict[str, float] = {}
    com = list(base.body_com)
    for p, v in zip(PARAMETERS, values, strict=True):
        if not (math.isfinite(v) and p.lo <= v <= p.hi):
            raise InputError(f"{p.name} must be in [{p.lo:g}, {p.hi:g}] {p.unit}, got {v!r}")
        if p.field == "com_body_x":
            com[0] = float(v)
        elif p.field == "com_body_z":
            com[2] = float(v)
        elif p.target == "morphology":
            morph[p.field] = float(v)
        else:
            var[p.field] = float(v)
    morph["com_body"] = (com[0], 0.0, com[2])
    return base.replace(**morph), Variation(**var)


def values_of(m: Morphology, variation: Variation) -> npt.NDArray[np.float64]:
    """The fitted parameters' current values in ``m`` and ``variation`` (SI), shape (d,).

    Parameters
    ----------
    m : Morphology
        The morphology (its body CoM gives ``com_body_x`` and ``com_body_z``).
    variation : Variation
        The trial variation.
    """
    out = []
    for p in PARAMETERS:
        if p.field == "com_body_x":
            out.append(float(m.body_com[0]))
        elif p.field == "com_body_z":
            out.append(float(m.body_com[2]))
        elif p.target == "morphology":
            out.append(float(getattr(m, p.field)))
        else:
            out.append(float(getattr(variation, p.field)))
    return np.array(out)
