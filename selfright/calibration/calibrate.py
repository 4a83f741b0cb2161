"""Calibration of ``robot-83g`` to the physical robot's observations (SPEC 8).

The parameters that the study does not give (:data:`PARAMETERS`: wing roll coupling and roll
axis, hinge position, body CoM, friction, servo gains and torque limit, and the magnitudes of
the trial-to-trial variation of SPEC 6) are fitted so that the simulated symmetric protocol
reproduces the observations of SPEC 8. Every other value of the preset stays as SPEC 2 gives it.

Bounds (SI; starting value in brackets), also in :data:`PARAMETERS`:

============================  ======================  ===========================
roll_per_pitch                0.6 .. 1.4 (1)          -
roll_axis_y                   0 .. 0.0225 (0)         m, out to the body's side
x_hinge, z_hinge              -0.005 .. 0.010 (0.005) m; 0.018 .. 0.030 (0.025) m
com_body x, z                 -0.065 .. -0.010        m (-0.035); 0.005 .. 0.020 (0.0125) m
friction                      0.4 .. 1.2 (0.8)        -
servo_kp                      0.5 .. 5 (2)            N m/rad
servo_damping                 0.002 .. 0.05 (0.02)    N m s/rad
servo_torque_max              0.10 .. 0.40 (0.25)     N m (1 to 4 kg cm)
variation pitch, roll, yaw    0 .. 4, 4, 10 deg       (2, 2, 5 deg)
variation friction, speed     0 .. 0.2, 0.1           (0.1, 0.05)
variation delay               0 .. 0.04 s             (0.02 s)
============================  ======================  ===========================

**Evaluation.** One evaluation of a parameter vector runs the symmetric protocol
(:func:`selfright.experiments.symmetric`, 35 cells by default) with few trials per cell through
the batched rollout, aggregates it with :func:`selfright.store.summarise`, and measures the
servo tracking and body postures of each trial (:class:`TrialMotion`). Every evaluation uses
the same trial seeds (root seed :data:`FIT_ROOT_SEED` + ``seed``), so two parameter vectors are
compared on common random numbers and the objective is a deterministic function of them.

**Objective.** The misfit of an evaluation is a weighted sum of per-observation penalties,

.. math:: J_{obs} = \\sum_k w_k \\, p_k ,

each ``p_k >= 0`` and zero when the observation is met (:func:`penalties`, weights
:data:`WEIGHTS`). On the grid of P_right(theta_i, omega_j), mean times T(theta_i, omega_j)
(NaN where no trial righted) and the per-trial motions:

* ``never``: mean of P over the cells with theta <= 40 deg;
* ``always``: mean of 1 - P over the cells with theta >= 60 deg;
* ``faster``: sum over 40 < theta < 60 deg and consecutive speeds of max(0, P_j - P_{j+1});
* ``boundary_moves``: with the boundary theta*(omega) = e_0 + sum_i (1 - P_i) w_i (e_0 the
  grid's lower edge, w_i the width of theta_i's grid cell; for a step in P it is the midpoint
  between the last failing and the first righting theta), max(0, s - (theta*(omega_1) -
  theta*(omega_n))) / s plus sum_j max(0, theta*(omega_{j+1}) - theta*(omega_j)) / s, with
  the required shift s = :data:`BOUNDARY_SHIFT` (one grid step);
* ``t_right_omega``, ``t_right_theta``, ``t_fall_omega``, ``t_fall_theta``: the summed relative
  rise sum max(0, T_next / T_prev - 1) over consecutive defined cells along omega (at each
  theta) or along theta (at each omega);
* ``t_rise_inv_omega``: mean over theta of max(0, CV - tau) / tau, with CV the coefficient of
  variation of t_rise * omega across speeds (constant if t_rise is proportional to 1/omega) and
  tau = :data:`RISE_TOLERANCE`;
* ``t_rise_theta``: mean over omega of max(0, r - tau) / tau, with r = (max - min) / mean of
  t_rise across theta;
* ``start``, ``end``: max(0, |mean theta_body - target| - tol) / tol over the righted trials'
  initial and final postures (targets -80 and +90 deg, tol = :data:`POSTURE_TOLERANCE`);
* ``sd``: sum over cells of max(0, SD(t_right) - 0.1 s) / 0.1 s;
* ``servo_angle``, ``servo_speed``, ``servo_torque``: max(0, e - tol) / tol for the worst trial's
  final wing-angle error (tol 2 deg), relative opening-speed error (tol 0.05) and fraction of
  the opening spent at the torque limit (tol 0.05);
* ``errors``: the fraction of trials that failed to simulate (SPEC 6 health).

The fit minimises the criterion

.. math:: J = J_{obs} + \\lambda \\, \\overline{(u - u_0)^2},

where u in [0, 1]^d are the parameters scaled to their bounds, u_0 the starting values of SPEC 2
and SPEC 6, and lambda = :data:`PRIOR_WEIGHT`. The small prior term picks, among parameter sets
that meet the observations equally well, the one closest to the starting values: the
observations constrain several parameters (the variation magnitudes, the servo damping) only
loosely.

**Search.** A designed search (:func:`calibrate`): the starting point and a scrambled Sobol
design over the bounds (a third of the budget), then rounds of scrambled Sobol designs in boxes
of half-width :data:`LOCAL_HALF_WIDTHS` (in scaled units, shifted to stay inside the bounds)
around the best point so far. Designs are seeded from ``seed``, so a calibration is
deterministic.

**Observations.** :func:`observations` gives the table of every SPEC 8 observation, with the
model's value, whether it is met, and the margin (positive: met by that much; negative: missed
by that much; for the P_right bands the margin is in theta_wing, the distance of the lowest
righting or highest failing opening from the band's edge, and 0 means not met).
``oscillation`` and ``failure_posture`` are reported but carry no weight in the objective: the
first is not quantified in the study, and for the second SPEC 8 asks to report which posture a
rigid model with a front hinge reaches.
"""

from __future__ import annotations

import math
import time
from collections.abc import Iterator, Mapping, Sequence
from dataclasses import dataclass, field

import mujoco
import numpy as np
from scipy.stats import qmc

from selfright import presets as preset_registry
from selfright import progress as progress_bars
from selfright.errors import InputError, check_positive_int
from selfright.experiments import protocols as experiments
from selfright.experiments.protocols import DEG
from selfright.experiments.store import SweepSummary, rows_to_table, summarise, trial_row
from selfright.geometry.morphology import Morphology
from selfright.sim.rollout import run_trials
from selfright.trials import analysis as trial_analysis
from selfright.trials.spec import TrialResult, Variation

PRESET = "robot-83g"
"""The preset that is calibrated (SPEC 8); ``robot-100g`` shares its fitted values."""

# ---------------------------------------------------------------------------------------------
# Fitted parameters


@dataclass(frozen=True)
class FittedParameter:
    """One fitted parameter: where it goes, its starting value and its bounds (SI)."""

    name: str  # key in calibration.json
    target: str  # "morphology" or "variation"
    field: str  # Morphology or Variation field; "com_body_x"/"com_body_z" for the CoM
    start: float  # starting value (SPEC 2 for the morphology, SPEC 6 defaults for the variation)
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
        "without roll the model never rights (SPEC 8); roll near pitch",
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
"""The parameters of SPEC 8's calibration, their starting values and their bounds."""

_LO = np.array([p.lo for p in PARAMETERS])
_HI = np.array([p.hi for p in PARAMETERS])


def to_scaled(x: Sequence[float]) -> np.ndarray:
    """Parameters (SI, in :data:`PARAMETERS` order) scaled to their bounds: u in [0, 1]."""
    return (np.asarray(x, dtype=float) - _LO) / (_HI - _LO)


def from_scaled(u: Sequence[float]) -> np.ndarray:
    """Inverse of :func:`to_scaled`; u is clipped to [0, 1] so bounds always hold."""
    return _LO + np.clip(np.asarray(u, dtype=float), 0.0, 1.0) * (_HI - _LO)


START = np.array([p.start for p in PARAMETERS])
"""Starting values (SI), shape (d,)."""


def apply(x: Sequence[float], base: Morphology) -> tuple[Morphology, Variation]:
    """The morphology and variation of parameters ``x`` (SI, :data:`PARAMETERS` order).

    The fields of ``base`` that are not fitted are kept. Raises :class:`InputError` if a value
    lies outside its bounds.
    """
    x = np.asarray(x, dtype=float)
    if x.shape != (len(PARAMETERS),):
        raise InputError(f"x must have {len(PARAMETERS)} values, got shape {x.shape}")
    morph: dict[str, object] = {}
    var: dict[str, float] = {}
    com = list(base.body_com)
    for p, v in zip(PARAMETERS, x, strict=True):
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


def values_of(m: Morphology, variation: Variation) -> np.ndarray:
    """The fitted parameters' current values in ``m`` and ``variation`` (SI), shape (d,)."""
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


# ---------------------------------------------------------------------------------------------
# Observations, tolerances and weights

NEVER_THETA = 40.0 * DEG
"""At or below this opening (rad) the robot never righted (SPEC 8)."""
ALWAYS_THETA = 60.0 * DEG
"""At or above this opening (rad) the robot always righted (SPEC 8)."""
BOUNDARY_SHIFT = 5.0 * DEG
"""The smallest shift (rad) of the P_right boundary from the slowest to the fastest opening that
counts as "the boundary moves": one step of the protocol's theta grid."""
RISE_TOLERANCE = 0.15
"""Relative spread that "nearly proportional to 1/omega" and "hardly depends on theta" allow."""
START_THETA = -80.0 * DEG
"""Initial theta_body of the righted trials (rad), "near -80 deg" (SPEC 8)."""
END_THETA = 90.0 * DEG
"""Final theta_body of the righted trials (rad)."""
POSTURE_TOLERANCE = 5.0 * DEG
"""What "near" a posture allows (rad)."""
SD_LIMIT = 0.1
"""Upper limit of the SD of t_right in a cell (s)."""
SERVO_ANGLE_TOLERANCE = 2.0 * DEG
"""Final wing-angle error (rad) that still counts as reaching the commanded angle."""
SERVO_SPEED_TOLERANCE = 0.05
"""Relative opening-speed error that still counts as reaching the commanded speed."""
SERVO_SATURATION_TOLERANCE = 0.05
"""Fraction of the opening at the torque limit that still counts as strong enough."""
OSCILLATION_FRACTION = 0.25
"""Fraction of righted trials that rebound on impact that counts as "often" (reported only)."""
REBOUND = 2.0 * DEG
"""A drop of theta_body (rad) below its final value, after it first reached 85 deg, that counts
as a rebound on impact."""
ANGLE_RESOLUTION = 1e-9
"""Angles (rad) are compared to this resolution, so grid arithmetic in degrees does not decide
an observation by round-off."""
FAILURE_VERTICAL = 20.0 * DEG
"""|theta_body| (rad) of a failed trial's final posture that counts as "nearly vertical"."""

WEIGHTS: Mapping[str, float] = {
    "never": 5.0,
    "always": 5.0,
    "faster": 1.0,
    "boundary_moves": 1.0,
    "t_right_omega": 5.0,
    "t_right_theta": 5.0,
    "t_rise_inv_omega": 1.0,
    "t_rise_theta": 1.0,
    "t_fall_omega": 5.0,
    "t_fall_theta": 5.0,
    "start": 1.0,
    "end": 1.0,
    "sd": 1.0,
    "servo_angle": 1.0,
    "servo_speed": 1.0,
    "servo_torque": 1.0,
    "errors": 5.0,
}
"""Weight w_k of each penalty in the misfit J_obs. The P_right bands and the time trends carry
more weight: one wrong cell of a band costs 1, and the trends' penalties are relative rises."""
PRIOR_WEIGHT = 0.5
"""lambda of the criterion's pull toward the starting values."""
FIT_ROOT_SEED = 1
"""The fit's trials use root seed ``FIT_ROOT_SEED + seed``, so that the protocol's own sweep
(root seed 0) is an independent check of the fitted model."""
FIT_TRIALS = 2
"""Trials per cell of each evaluation of the fit (2: the SD of t_right is defined)."""
DEFAULT_BUDGET = 192
"""Evaluations of a calibration at its default budget: one evaluation of the full protocol with
2 trials per cell takes about 1.5 to 2 s on 2 cores, so the calibration takes about 5 to 7
minutes."""
LOCAL_HALF_WIDTHS = (0.2, 0.1, 0.05)
"""Half-widths of the refinement boxes, in scaled units (fractions of each parameter's range)."""
GLOBAL_FRACTION = 1.0 / 3.0
"""Share of the budget for the global design (the starting point included)."""
QUICK: Mapping[str, object] = {
    "budget": 4,
    "trials_per_cell": 1,
    "theta_wing": (40.0 * DEG, 55.0 * DEG, 70.0 * DEG),
    "omega_wing": (25.0 * DEG, 125.0 * DEG),
    "check_trials": 1,
}
"""A reduced calibration for tests and CI (``selfright calibrate --quick``): 4 evaluations of a
3 x 2 grid with one trial per cell; it runs the whole pipeline but fits nothing meaningful."""


# ---------------------------------------------------------------------------------------------
# Per-trial motion


@dataclass(frozen=True)
class TrialMotion:
    """Postures and servo tracking of one trial (SPEC 8 observations). SI units; None where
    undefined (an error trial)."""

    cell: int  # -, cell index in the protocol
    outcome: str  # SPEC 7 outcome, or "error"
    theta_body_start: float | None  # rad, at the opening start
    theta_body_final: float | None  # rad, final posture
    rebounded: bool | None  # theta_body dropped by REBOUND after first reaching 85 deg
    angle_error: float | None  # rad, worst wing's |final angle - target|
    speed_error: float | None  # -, worst wing's |achieved / commanded opening speed - 1|
    saturation: float | None  # -, worst wing's fraction of the opening at the torque limit


def trial_motion(result: TrialResult, m: Morphology, cell: int) -> TrialMotion:
    """Measure :class:`TrialMotion` of a simulated trial.

    The achieved opening speed is the wing's angle change between 10% and 90% of its command
    window divided by the command's change over the same window; the saturation is the share of
    the frames of the command window with ``|torque| >= 0.99 servo_torque_max``.
    """
    metrics = result.metrics
    if result.error is not None:
        return TrialMotion(cell, "error", None, None, None, None, None, None)
    t = result.series.t
    spec, sample = result.spec, result.sample
    angle_err, speed_err, sat = 0.0, 0.0, 0.0
    for i, (theta, omega) in enumerate(
        ((spec.theta_left, spec.omega_left), (spec.theta_right, spec.omega_right))
    ):
        if theta <= 0.0:
            continue
        t0 = sample.delay[i]
        t1 = t0 + theta / (omega * sample.speed_scale[i])
        ang, cmd = result.wing_angle[:, i], result.wing_command[:, i]
        angle_err = max(angle_err, abs(float(ang[-1]) - theta))
        ta, tb = t0 + 0.1 * (t1 - t0), t0 + 0.9 * (t1 - t0)
        d_cmd = float(np.interp(tb, t, cmd) - np.interp(ta, t, cmd))
        d_ang = float(np.interp(tb, t, ang) - np.interp(ta, t, ang))
        speed_err = max(speed_err, abs(d_ang / d_cmd - 1.0))
        window = (t >= t0) & (t <= t1)
        if window.any():
            limit = 0.99 * m.servo_torque_max
            sat = max(sat, float(np.mean(np.abs(result.torque[window, i]) >= limit)))
    rebounded = None
    if metrics.outcome == "success":
        theta_b = trial_analysis.theta_body(result.series.quat)
        reached = np.nonzero(theta_b >= 85.0 * DEG)[0]
        if reached.size:
            after = theta_b[reached[0] :]
            rebounded = bool(np.any(after < float(theta_b[-1]) - REBOUND))
        else:
            rebounded = False
    return TrialMotion(
        cell,
        metrics.outcome,
        metrics.theta_body_start,
        metrics.theta_body_final,
        rebounded,
        angle_err,
        speed_err,
        sat,
    )


# ---------------------------------------------------------------------------------------------
# Measures of a protocol's summary


def _pairs(z: np.ndarray, axis: int) -> list[tuple[float, float]]:
    """Consecutive pairs (prev, next) of defined values along ``axis`` of a grid."""
    zz = z if axis == 1 else z.T
    out = []
    for row in zz:
        v = row[np.isfinite(row)]
        out.extend(zip(v[:-1].tolist(), v[1:].tolist(), strict=True))
    return out


def _edges(x: np.ndarray) -> np.ndarray:
    """Grid-cell edges of sorted centres x (n >= 2), shape (n + 1,)."""
    mid = 0.5 * (x[1:] + x[:-1])
    return np.concatenate([[x[0] - (mid[0] - x[0])], mid, [x[-1] + (x[-1] - mid[-1])]])


def boundary(summary: SweepSummary) -> tuple[np.ndarray, np.ndarray]:
    """The P_right boundary theta*(omega) of a symmetric summary (module docstring).

    Returns
    -------
    omega : ndarray, shape (n_omega,)
        rad/s.
    theta_star : ndarray, shape (n_omega,)
        rad; NaN with fewer than two openings. Cells without a defined P count as 0.5.
    """
    theta, omega, p = summary.grid("p_right")
    if theta.size < 2:
        return omega, np.full(omega.size, np.nan)
    e = _edges(theta)
    w = np.diff(e)
    p = np.where(np.isfinite(p), p, 0.5)
    return omega, e[0] + ((1.0 - p) * w[:, None]).sum(axis=0)


@dataclass(frozen=True)
class _Measures:
    """Raw quantities of an evaluation, shared by :func:`penalties` and :func:`observations`."""

    theta: np.ndarray
    omega: np.ndarray
    p: np.ndarray
    never_mean: float | None  # mean P, theta <= 40 deg
    first_right: float | None  # rad, lowest theta with P > 0 at any speed
    always_mean: float | None  # mean 1 - P, theta >= 60 deg
    last_fail: float | None  # rad, highest theta with P < 1 at any speed
    band_drops: float | None  # summed P drops with faster opening in the band
    band_gain: float | None  # largest P(omega_max) - P(omega_min) in the band
    theta_star: np.ndarray
    trends: dict[str, list[tuple[float, float]]]
    rise_cv: list[float]
    rise_spread: list[float]
    start: float | None
    end: float | None
    sd: np.ndarray
    n_trials: int
    n_errors: int
    motions: tuple[TrialMotion, ...]


def _measure(summary: SweepSummary, motions: Sequence[TrialMotion]) -> _Measures:
    if tuple(summary.grid_keys) != ("theta_wing", "omega_wing"):
        raise InputError(
            "calibration needs a symmetric-protocol summary "
            f"(grid theta_wing x omega_wing), got {summary.grid_keys}"
        )
    theta, omega, p = summary.grid("p_right")
    tol = 1e-9
    never = theta <= NEVER_THETA + tol
    always = theta >= ALWAYS_THETA - tol
    band = ~never & ~always

    def mean_of(z: np.ndarray) -> float | None:
        z = z[np.isfinite(z)]
        return float(z.mean()) if z.size else None

    rights = np.isfinite(p) & (p > 0.0)
    fails = np.isfinite(p) & (p < 1.0)
    first_right = float(theta[rights.any(axis=1)].min()) if rights.any() else None
    last_fail = float(theta[fails.any(axis=1)].max()) if fails.any() else None
    drops = gain = None
    if band.any() and omega.size >= 2:
        drops = float(sum(max(0.0, a - b) for a, b in _pairs(p[band], axis=1)))
        g = p[band][:, -1] - p[band][:, 0]
        g = g[np.isfinite(g)]
        gain = float(g.max()) if g.size else None
    _, theta_star = boundary(summary)
    trends = {}
    for q in ("t_right", "t_fall"):
        z = summary.grid(f"{q}_mean")[2]
        trends[f"{q}_omega"] = _pairs(z, axis=1)
        trends[f"{q}_theta"] = _pairs(z, axis=0)
    rise = summary.grid("t_rise_mean")[2]
    cv = []
    for row in rise * omega[None, :]:
        v = row[np.isfinite(row)]
        if v.size >= 2:
            cv.append(float(v.std() / v.mean()))
    spread = []
    for col in rise.T:
        v = col[np.isfinite(col)]
        if v.size >= 2:
            spread.append(float((v.max() - v.min()) / v.mean()))
    ok = [mo for mo in motions if mo.outcome == "success"]
    start = (
        float(np.mean([mo.theta_body_start for mo in ok]))
        if ok and all(mo.theta_body_start is not None for mo in ok)
        else None
    )
    end = (
        float(np.mean([mo.theta_body_final for mo in ok]))
        if ok and all(mo.theta_body_final is not None for mo in ok)
        else None
    )
    sd = summary.values("t_right_sd")
    return _Measures(
        theta=theta,
        omega=omega,
        p=p,
        never_mean=mean_of(p[never]),
        first_right=first_right,
        always_mean=None if (m := mean_of(p[always])) is None else 1.0 - m,
        last_fail=last_fail,
        band_drops=drops,
        band_gain=gain,
        theta_star=theta_star,
        trends=trends,
        rise_cv=cv,
        rise_spread=spread,
        start=start,
        end=end,
        sd=sd[np.isfinite(sd)],
        n_trials=int(sum(c.n_trials for c in summary.cells)),
        n_errors=int(sum(c.outcomes.get("error", 0) for c in summary.cells)),
        motions=tuple(motions),
    )


def _snap(x: float) -> float:
    """An angle (rad) rounded to :data:`ANGLE_RESOLUTION`."""
    return round(x / ANGLE_RESOLUTION) * ANGLE_RESOLUTION


def _boundary_shift(theta_star: np.ndarray) -> tuple[float | None, float]:
    """The boundary's excess shift theta*(omega_1) - theta*(omega_n) - BOUNDARY_SHIFT and the
    summed rises of theta* (rad), rounded to :data:`ANGLE_RESOLUTION` so that a shift of
    exactly one grid step counts as one; the excess is None with fewer than two speeds."""
    if theta_star.size < 2 or not np.all(np.isfinite(theta_star)):
        return None, 0.0
    excess = _snap(float(theta_star[0] - theta_star[-1]) - BOUNDARY_SHIFT)
    rises = _snap(float(np.sum(np.maximum(0.0, np.diff(theta_star)))))
    return excess, rises


def _worst(motions: Sequence[TrialMotion], attr: str) -> float | None:
    vals = [getattr(mo, attr) for mo in motions if getattr(mo, attr) is not None]
    return float(max(vals)) if vals else None


def _excess(value: float | None, tolerance: float) -> float:
    return 0.0 if value is None else max(0.0, value - tolerance) / tolerance


def penalties(summary: SweepSummary, motions: Sequence[TrialMotion] = ()) -> dict[str, float]:
    """The per-observation penalties p_k of a symmetric-protocol evaluation (module docstring).

    Parameters
    ----------
    summary : SweepSummary
        The symmetric protocol's per-cell aggregates (any sub-grid of theta x omega).
    motions : sequence of TrialMotion
        The trials' postures and servo tracking; without them, the posture and servo penalties
        are 0.

    Returns
    -------
    dict
        One non-negative, dimensionless value for each key of :data:`WEIGHTS`.
    """
    ms = _measure(summary, motions)
    out = dict.fromkeys(WEIGHTS, 0.0)
    out["never"] = ms.never_mean or 0.0
    out["always"] = ms.always_mean or 0.0
    out["faster"] = ms.band_drops or 0.0
    excess, rises = _boundary_shift(ms.theta_star)
    if excess is not None:
        out["boundary_moves"] = (max(0.0, -excess) + rises) / BOUNDARY_SHIFT
    for key, pairs in ms.trends.items():
        out[key] = float(sum(max(0.0, b / a - 1.0) for a, b in pairs))
    if ms.rise_cv:
        out["t_rise_inv_omega"] = float(np.mean([_excess(c, RISE_TOLERANCE) for c in ms.rise_cv]))
    if ms.rise_spread:
        out["t_rise_theta"] = float(np.mean([_excess(r, RISE_TOLERANCE) for r in ms.rise_spread]))
    if ms.start is not None:
        out["start"] = _excess(abs(ms.start - START_THETA), POSTURE_TOLERANCE)
    if ms.end is not None:
        out["end"] = _excess(abs(ms.end - END_THETA), POSTURE_TOLERANCE)
    out["sd"] = float(sum(_excess(s, SD_LIMIT) for s in ms.sd))
    out["servo_angle"] = _excess(_worst(ms.motions, "angle_error"), SERVO_ANGLE_TOLERANCE)
    out["servo_speed"] = _excess(_worst(ms.motions, "speed_error"), SERVO_SPEED_TOLERANCE)
    out["servo_torque"] = _excess(_worst(ms.motions, "saturation"), SERVO_SATURATION_TOLERANCE)
    out["errors"] = ms.n_errors / ms.n_trials if ms.n_trials else 0.0
    return out


def objective(
    summary: SweepSummary,
    motions: Sequence[TrialMotion] = (),
    weights: Mapping[str, float] = WEIGHTS,
) -> float:
    """The misfit J_obs = sum_k w_k p_k of an evaluation (module docstring); 0 when every
    weighted observation is met."""
    pen = penalties(summary, motions)
    unknown = set(weights) - set(pen)
    if unknown:
        raise InputError(f"unknown penalty {sorted(unknown)[0]!r}; valid: {', '.join(pen)}")
    return float(sum(w * pen[k] for k, w in weights.items()))


def prior(u: Sequence[float]) -> float:
    """Mean squared distance of scaled parameters ``u`` from the starting point (-)."""
    d = np.asarray(u, dtype=float) - to_scaled(START)
    return float(np.mean(d * d))


# ---------------------------------------------------------------------------------------------
# Observation table


@dataclass(frozen=True)
class ObservationCheck:
    """One row of the observation table (SPEC 8).

    ``value`` and ``margin`` are in ``unit`` (SI); ``margin > 0`` means the observation is met
    by that much, ``< 0`` missed by that much. ``met`` is None where the observation cannot be
    evaluated (for example the SD of t_right with one trial per cell). ``weighted`` says
    whether the observation enters the objective.
    """

    key: str
    observation: str  # SPEC 8's words
    criterion: str  # how the model is tested
    value: float | None
    unit: str  # "rad", "s" or "-"
    met: bool | None
    margin: float | None
    detail: str  # what the value is, counts
    weighted: bool

    def to_dict(self) -> dict[str, object]:
        """The row for JSON and report tables: angles in degrees."""
        f = 1.0 / DEG if self.unit == "rad" else 1.0
        unit = "deg" if self.unit == "rad" else self.unit

        def conv(x: float | None) -> float | None:
            return None if x is None or not math.isfinite(x) else float(x) * f

        return {
            "key": self.key,
            "observation": self.observation,
            "criterion": self.criterion,
            "value": conv(self.value),
            "unit": unit,
            "met": self.met,
            "margin": conv(self.margin),
            "detail": self.detail,
            "weighted": self.weighted,
        }


def _trend_row(
    key: str, text: str, pairs: list[tuple[float, float]], along: str
) -> ObservationCheck:
    if not pairs:
        return ObservationCheck(
            key,
            text,
            f"mean time falls at every step of {along}",
            None,
            "-",
            None,
            None,
            "no two neighbouring cells righted",
            True,
        )
    dec = [(a - b) / a for a, b in pairs]
    worst = float(min(dec))
    n_bad = sum(d <= 0.0 for d in dec)
    return ObservationCheck(
        key,
        text,
        f"mean time falls at every step of {along} (relative decrease > 0)",
        worst,
        "-",
        worst > 0.0,
        worst,
        f"smallest relative decrease over {len(dec)} neighbouring pairs; {n_bad} do not fall",
        True,
    )


def observations(
    summary: SweepSummary, motions: Sequence[TrialMotion] = ()
) -> list[ObservationCheck]:
    """The table of SPEC 8's observations for a symmetric-protocol evaluation.

    Parameters
    ----------
    summary : SweepSummary
        Per-cell aggregates of the symmetric protocol (any sub-grid).
    motions : sequence of TrialMotion
        Per-trial postures and servo tracking; without them those rows are not evaluated.

    Returns
    -------
    list of ObservationCheck
        In the order of SPEC 8's list.
    """
    ms = _measure(summary, motions)
    rows: list[ObservationCheck] = []
    deg = "deg"
    has_never = bool(np.any(ms.theta <= NEVER_THETA + 1e-9))
    has_always = bool(np.any(ms.theta >= ALWAYS_THETA - 1e-9))
    # theta <= 40 deg never rights.
    if not has_never:
        rows.append(
            ObservationCheck(
                "never",
                "theta_wing <= 40 deg: never righted (25-125 deg/s)",
                "P_right = 0 in every cell",
                None,
                "rad",
                None,
                None,
                f"no cell at or below 40 {deg}",
                True,
            )
        )
    else:
        met = None if ms.never_mean is None else ms.never_mean == 0.0
        fr = ms.first_right
        rows.append(
            ObservationCheck(
                "never",
                "theta_wing <= 40 deg: never righted (25-125 deg/s)",
                "P_right = 0 in every cell with theta_wing <= 40 deg; margin: lowest righting "
                "theta_wing - 40 deg",
                fr,
                "rad",
                met,
                None if fr is None else fr - NEVER_THETA,
                "lowest theta_wing with P_right > 0 at any speed"
                if fr is not None
                else "the model never rights on this grid",
                True,
            )
        )
    # theta >= 60 deg always rights.
    if not has_always:
        rows.append(
            ObservationCheck(
                "always",
                "theta_wing >= 60 deg: always righted, even at 25 deg/s",
                "P_right = 1 in every cell",
                None,
                "rad",
                None,
                None,
                f"no cell at or above 60 {deg}",
                True,
            )
        )
    else:
        met = None if ms.always_mean is None else ms.always_mean == 0.0
        lf = ms.last_fail
        rows.append(
            ObservationCheck(
                "always",
                "theta_wing >= 60 deg: always righted, even at 25 deg/s",
                "P_right = 1 in every cell with theta_wing >= 60 deg; margin: 60 deg - highest "
                "theta_wing that fails",
                lf,
                "rad",
                met,
                None if lf is None else ALWAYS_THETA - lf,
                "highest theta_wing with P_right < 1 at any speed"
                if lf is not None
                else "the model rights in every cell",
                True,
            )
        )
    # In between: rights at faster openings, fails at slower ones.
    text = "40 < theta_wing < 60 deg: righted at faster openings, failed at slower ones"
    crit = (
        "P_right never falls as omega_wing grows, and rises from slowest to fastest at "
        "some theta_wing"
    )
    if ms.band_gain is None:
        rows.append(
            ObservationCheck(
                "faster",
                text,
                crit,
                None,
                "-",
                None,
                None,
                "no opening strictly between 40 and 60 deg, or one speed",
                True,
            )
        )
    else:
        drops = ms.band_drops or 0.0
        met = ms.band_gain > 0.0 and drops == 0.0
        rows.append(
            ObservationCheck(
                "faster",
                text,
                crit,
                ms.band_gain,
                "-",
                met,
                ms.band_gain if drops == 0.0 else -drops,
                f"largest P_right gain from slowest to fastest opening; P_right drops by {drops:g} "
                "in total as omega_wing grows",
                True,
            )
        )
    # The boundary moves to smaller theta as omega grows.
    ts = ms.theta_star
    text = "the boundary moves to smaller theta_wing as omega_wing grows"
    crit = (
        "boundary theta* (50% crossing of P_right) falls by >= 5 deg from slowest to "
        "fastest opening, never rising"
    )
    excess, rises = _boundary_shift(ts)
    if excess is None:
        rows.append(
            ObservationCheck(
                "boundary_moves",
                text,
                crit,
                None,
                "rad",
                None,
                None,
                "needs two openings and two speeds",
                True,
            )
        )
    else:
        shift = excess + BOUNDARY_SHIFT
        margin = excess if rises == 0.0 else min(excess, -rises)
        rows.append(
            ObservationCheck(
                "boundary_moves",
                text,
                crit,
                shift,
                "rad",
                margin >= 0.0,
                margin,
                "theta*(slowest) - theta*(fastest); theta* = "
                + ", ".join(f"{v / DEG:.1f}" for v in ts)
                + f" {deg} from slowest to fastest",
                True,
            )
        )
    rows.append(
        _trend_row(
            "t_right_omega",
            "t_right fell with omega_wing at each theta_wing",
            ms.trends["t_right_omega"],
            "omega_wing",
        )
    )
    rows.append(
        _trend_row(
            "t_right_theta",
            "t_right fell with theta_wing at each omega_wing",
            ms.trends["t_right_theta"],
            "theta_wing",
        )
    )
    text = "t_rise nearly proportional to 1/omega_wing"
    if ms.rise_cv:
        v = max(ms.rise_cv)
        rows.append(
            ObservationCheck(
                "t_rise_inv_omega",
                text,
                f"coefficient of variation of t_rise * omega_wing across speeds <= {RISE_TOLERANCE:g}"
                " at each theta_wing",
                v,
                "-",
                v <= RISE_TOLERANCE,
                RISE_TOLERANCE - v,
                f"largest over {len(ms.rise_cv)} openings",
                True,
            )
        )
    else:
        rows.append(
            ObservationCheck(
                "t_rise_inv_omega",
                text,
                "needs two righting speeds",
                None,
                "-",
                None,
                None,
                "no opening rights at two speeds",
                True,
            )
        )
    text = "t_rise hardly depended on theta_wing"
    if ms.rise_spread:
        v = max(ms.rise_spread)
        rows.append(
            ObservationCheck(
                "t_rise_theta",
                text,
                f"(max - min) / mean of t_rise across theta_wing <= {RISE_TOLERANCE:g} at each "
                "omega_wing",
                v,
                "-",
                v <= RISE_TOLERANCE,
                RISE_TOLERANCE - v,
                f"largest over {len(ms.rise_spread)} speeds",
                True,
            )
        )
    else:
        rows.append(
            ObservationCheck(
                "t_rise_theta",
                text,
                "needs two righting openings",
                None,
                "-",
                None,
                None,
                "no speed rights at two openings",
                True,
            )
        )
    rows.append(
        _trend_row(
            "t_fall_omega", "t_fall fell with omega_wing", ms.trends["t_fall_omega"], "omega_wing"
        )
    )
    rows.append(
        _trend_row(
            "t_fall_theta", "t_fall fell with theta_wing", ms.trends["t_fall_theta"], "theta_wing"
        )
    )
    ok = [mo for mo in ms.motions if mo.outcome == "success"]
    for key, text, target, value in (
        ("start", "successful trials started near theta_body = -80 deg", START_THETA, ms.start),
        ("end", "successful trials ended at theta_body = +90 deg", END_THETA, ms.end),
    ):
        crit = f"|mean theta_body - ({target / DEG:+.0f} deg)| <= {POSTURE_TOLERANCE / DEG:g} deg"
        if value is None:
            rows.append(
                ObservationCheck(
                    key,
                    text,
                    crit,
                    None,
                    "rad",
                    None,
                    None,
                    "no righted trial with motion data",
                    True,
                )
            )
        else:
            margin = POSTURE_TOLERANCE - abs(value - target)
            vals = [
                getattr(mo, f"theta_body_{'start' if key == 'start' else 'final'}") for mo in ok
            ]
            rows.append(
                ObservationCheck(
                    key,
                    text,
                    crit,
                    value,
                    "rad",
                    margin >= 0.0,
                    margin,
                    f"mean over {len(ok)} righted trials, range {min(vals) / DEG:.1f} to "
                    f"{max(vals) / DEG:.1f} {deg}",
                    True,
                )
            )
    reb = [mo.rebounded for mo in ok if mo.rebounded is not None]
    text = "successful trials often oscillated on impact before settling"
    crit = (
        f"share of righted trials whose theta_body drops >= {REBOUND / DEG:g} deg below its "
        f"final value after reaching 85 deg >= {OSCILLATION_FRACTION:g} (reported only)"
    )
    if reb:
        v = float(np.mean(reb))
        rows.append(
            ObservationCheck(
                "oscillation",
                text,
                crit,
                v,
                "-",
                v >= OSCILLATION_FRACTION,
                v - OSCILLATION_FRACTION,
                f"{sum(reb)} of {len(reb)} righted trials rebound",
                False,
            )
        )
    else:
        rows.append(
            ObservationCheck(
                "oscillation",
                text,
                crit,
                None,
                "-",
                None,
                None,
                "no righted trial with motion data",
                False,
            )
        )
    fail = [
        mo.theta_body_final
        for mo in ms.motions
        if mo.outcome == "failure" and mo.theta_body_final is not None
    ]
    text = "failed trials settled nearly vertical (theta_body about 0; the study's description)"
    crit = (
        f"|mean final theta_body of failed trials| <= {FAILURE_VERTICAL / DEG:g} deg "
        "(reported only: a rigid model with a front hinge rests pitched about as far as "
        "the wings)"
    )
    if fail:
        v = float(np.mean(fail))
        rows.append(
            ObservationCheck(
                "failure_posture",
                text,
                crit,
                v,
                "rad",
                abs(v) <= FAILURE_VERTICAL,
                FAILURE_VERTICAL - abs(v),
                f"mean over {len(fail)} failed trials, range {min(fail) / DEG:.1f} to "
                f"{max(fail) / DEG:.1f} {deg}",
                False,
            )
        )
    else:
        rows.append(
            ObservationCheck(
                "failure_posture",
                text,
                crit,
                None,
                "rad",
                None,
                None,
                "no failed trial with motion data",
                False,
            )
        )
    text = "trials were highly repeatable: SD of t_right < 0.1 s"
    if ms.sd.size:
        v = float(ms.sd.max())
        n_bad = int(np.sum(ms.sd >= SD_LIMIT))
        rows.append(
            ObservationCheck(
                "sd",
                text,
                "largest SD of t_right over the cells < 0.1 s",
                v,
                "s",
                v < SD_LIMIT,
                SD_LIMIT - v,
                f"{ms.sd.size} cells with >= 2 righted trials; {n_bad} at or above 0.1 s",
                True,
            )
        )
    else:
        rows.append(
            ObservationCheck(
                "sd",
                text,
                "needs >= 2 righted trials in a cell",
                None,
                "s",
                None,
                None,
                "no cell with two righted trials",
                True,
            )
        )
    for key, text, attr, tol, unit, crit in (
        (
            "servo_angle",
            "the wings reached their commanded angles",
            "angle_error",
            SERVO_ANGLE_TOLERANCE,
            "rad",
            f"worst final |wing angle - commanded| <= {SERVO_ANGLE_TOLERANCE / DEG:g} deg",
        ),
        (
            "servo_speed",
            "the wings reached their commanded speeds",
            "speed_error",
            SERVO_SPEED_TOLERANCE,
            "-",
            f"worst |achieved / commanded opening speed - 1| <= {SERVO_SPEED_TOLERANCE:g}",
        ),
        (
            "servo_torque",
            "the servos were strong enough",
            "saturation",
            SERVO_SATURATION_TOLERANCE,
            "-",
            f"worst share of the opening at the torque limit <= {SERVO_SATURATION_TOLERANCE:g}",
        ),
    ):
        v = _worst(ms.motions, attr)
        n = sum(getattr(mo, attr) is not None for mo in ms.motions)
        rows.append(
            ObservationCheck(
                key,
                text,
                crit,
                v,
                unit,
                None if v is None else v <= tol,
                None if v is None else tol - v,
                f"worst of {n} trials" if n else "no motion data",
                True,
            )
        )
    return rows


def format_table(checks: Sequence[ObservationCheck]) -> str:
    """The observation table as Markdown (angles in degrees)."""
    lines = ["| observation | model | met | margin | detail |", "|---|---|---|---|---|"]
    for c in checks:
        d = c.to_dict()
        unit = "" if d["unit"] == "-" else f" {d['unit']}"
        val = "n/a" if d["value"] is None else f"{d['value']:.3g}{unit}"
        mar = "n/a" if d["margin"] is None else f"{d['margin']:+.3g}{unit}"
        met = {True: "met", False: "not met", None: "not evaluated"}[c.met]
        if not c.weighted:
            met += " (reported only)"
        lines.append(f"| {c.observation} | {val} | {met} | {mar} | {c.detail} |")
    return "\n".join(lines)


# ---------------------------------------------------------------------------------------------
# Evaluation


@dataclass(frozen=True)
class Evaluation:
    """One run of the symmetric protocol for a parameter set, and its misfit."""

    summary: SweepSummary
    motions: tuple[TrialMotion, ...]
    penalties: Mapping[str, float]
    misfit: float  # J_obs
    wall_time: float  # s

    def observations(self) -> list[ObservationCheck]:
        """:func:`observations` of this evaluation."""
        return observations(self.summary, self.motions)

    def to_dict(self) -> dict[str, object]:
        """JSON-ready: the misfit, penalties, observation table and the per-cell summary."""
        return {
            "misfit": self.misfit,
            "penalties": dict(self.penalties),
            "observations": [c.to_dict() for c in self.observations()],
            "summary": self.summary.to_dict(),
            "wall_time_s": self.wall_time,
        }


def evaluate(
    m: Morphology,
    variation: Variation,
    *,
    trials_per_cell: int = FIT_TRIALS,
    root_seed: int = FIT_ROOT_SEED,
    theta_wing: Sequence[float] | None = None,
    omega_wing: Sequence[float] | None = None,
    n_threads: int = 1,
    weights: Mapping[str, float] = WEIGHTS,
) -> Evaluation:
    """Run the symmetric protocol for ``m`` and ``variation`` and score it (module docstring).

    Grids in rad and rad/s (default: the protocol's 7 x 5); ``n_threads`` threads of the
    batched rollout. The result depends only on the arguments, not on ``n_threads``.
    """
    t0 = time.perf_counter()
    config = experiments.symmetric(
        m,
        trials_per_cell=trials_per_cell,
        root_seed=root_seed,
        theta_wing=theta_wing,
        omega_wing=omega_wing,
        variation=variation,
    )
    planned = config.trials()
    results = run_trials(m, [p.spec for p in planned], n_threads=n_threads)
    rows = [
        trial_row(
            p,
            config.experiment,
            m.name,
            r.metrics,
            mujoco.__version__,
            r.model_hash,
            t_end=float(r.series.t[-1]),
            at_rest=r.at_rest,
        )
        for p, r in zip(planned, results, strict=True)
    ]
    summary = summarise(rows_to_table(rows), config)
    motions = tuple(trial_motion(r, m, p.cell.index) for p, r in zip(planned, results, strict=True))
    pen = penalties(summary, motions)
    misfit = float(sum(w * pen[k] for k, w in weights.items()))
    return Evaluation(summary, motions, pen, misfit, time.perf_counter() - t0)


# ---------------------------------------------------------------------------------------------
# The designed search


def global_design(n: int, seed: int) -> np.ndarray:
    """The global stage's points in scaled units: the starting point, then the first ``n - 1``
    points of a scrambled Sobol sequence seeded by ``seed``.

    Returns
    -------
    ndarray, shape (n, d)
        In [0, 1].
    """
    n = check_positive_int("n", n, lo=1)
    seed = check_positive_int("seed", seed, lo=0)
    d = len(PARAMETERS)
    pts = [to_scaled(START)[None]]
    if n > 1:
        sobol = qmc.Sobol(d, scramble=True, seed=np.random.default_rng([seed, 0]))
        pts.append(sobol.random_base2(max(0, math.ceil(math.log2(n - 1))))[: n - 1])
    return np.vstack(pts)


def local_design(
    centre: Sequence[float], half_width: float, n: int, seed: int, stage: int
) -> np.ndarray:
    """``n`` scrambled Sobol points in the box of ``half_width`` (scaled units) around
    ``centre``, the box shifted to lie inside [0, 1]^d (seeded by ``seed`` and ``stage``).

    Returns
    -------
    ndarray, shape (n, d)
    """
    n = check_positive_int("n", n, lo=1)
    c = np.asarray(centre, dtype=float)
    h = min(float(half_width), 0.5)
    lo = np.clip(c - h, 0.0, 1.0 - 2.0 * h)
    sobol = qmc.Sobol(c.size, scramble=True, seed=np.random.default_rng([seed, stage]))
    s = sobol.random_base2(math.ceil(math.log2(n)))[:n]
    return np.clip(lo + 2.0 * h * s, 0.0, 1.0)


def stage_sizes(budget: int) -> list[int]:
    """Evaluations of each stage for ``budget``: the global design, then one per half-width of
    :data:`LOCAL_HALF_WIDTHS` (fewer stages for a small budget)."""
    budget = check_positive_int("budget", budget, lo=1)
    n_global = max(1, math.ceil(budget * GLOBAL_FRACTION))
    rest = budget - n_global
    n_local = min(len(LOCAL_HALF_WIDTHS), rest)
    sizes = [n_global]
    for i in range(n_local):
        sizes.append(rest // n_local + (1 if i < rest % n_local else 0))
    return sizes


@dataclass(frozen=True)
class DesignPoint:
    """One evaluated point of the search."""

    stage: int  # -, 0 global, 1.. refinement rounds
    u: tuple[float, ...]  # scaled parameters
    x: tuple[float, ...]  # SI parameters
    misfit: float  # J_obs
    criterion: float  # J = J_obs + lambda * prior


@dataclass(frozen=True)
class CalibrationResult:
    """A finished calibration (SPEC 8)."""

    morphology: Morphology  # fitted
    variation: Variation  # fitted
    x: tuple[float, ...]  # fitted parameters (SI, PARAMETERS order)
    fit: Evaluation  # the best point's evaluation
    start: Evaluation  # the starting point's evaluation
    criterion: float  # J at the best point
    check: Evaluation | None  # the fitted model on the protocol's own trials
    history: tuple[DesignPoint, ...]
    budget: int
    seed: int
    trials_per_cell: int
    root_seed: int
    check_trials: int | None
    theta_wing: tuple[float, ...]  # rad
    omega_wing: tuple[float, ...]  # rad/s
    stages: tuple[int, ...]
    wall_time: float  # s
    mujoco_version: str = field(default=mujoco.__version__)

    def to_dict(self) -> dict[str, object]:
        """The ``calibration.json`` document (SI values with their units; tables in degrees)."""
        fitted = {
            p.name: {
                "value": float(v),
                "unit": p.unit,
                "start": p.start,
                "bounds": [p.lo, p.hi],
                "target": f"{p.target}.{p.field}",
            }
            for p, v in zip(PARAMETERS, self.x, strict=True)
        }
        best = min(range(len(self.history)), key=lambda i: self.history[i].criterion)
        obs = (self.check or self.fit).observations()
        doc: dict[str, object] = {
            "preset": self.morphology.name,
            "fitted": fitted,
            "objective": {
                "formula": "J = sum_k w_k p_k + lambda * mean((u - u0)^2); see selfright.calibrate",
                "weights": dict(WEIGHTS),
                "prior_weight": PRIOR_WEIGHT,
                "criterion": self.criterion,
                "misfit": self.fit.misfit,
                "prior": self.criterion - self.fit.misfit,
                "penalties": dict(self.fit.penalties),
                "start_misfit": self.start.misfit,
                "start_penalties": dict(self.start.penalties),
                "check_misfit": None if self.check is None else self.check.misfit,
                "check_penalties": None if self.check is None else dict(self.check.penalties),
            },
            "observations": [c.to_dict() for c in obs],
            "observations_of": (
                "check: the fitted model on the protocol's trials "
                f"({self.check_trials} per cell, root seed 0)"
                if self.check is not None
                else "fit: the best evaluation of the search"
            ),
            "fit_observations": [c.to_dict() for c in self.fit.observations()],
            "design": {
                "method": "starting point + scrambled Sobol design over the bounds, then "
                "scrambled Sobol designs in shrinking boxes around the best point",
                "budget": self.budget,
                "stages": list(self.stages),
                "local_half_widths": list(LOCAL_HALF_WIDTHS[: len(self.stages) - 1]),
                "seed": self.seed,
                "trials_per_cell": self.trials_per_cell,
                "root_seed": self.root_seed,
                "theta_wing_deg": [experiments.grid_deg(t) for t in self.theta_wing],
                "omega_wing_deg_s": [experiments.grid_deg(w) for w in self.omega_wing],
                "best_index": best,
                "points": [
                    {
                        "stage": h.stage,
                        "x": dict(zip((p.name for p in PARAMETERS), h.x, strict=True)),
                        "misfit": h.misfit,
                        "criterion": h.criterion,
                    }
                    for h in self.history
                ],
            },
            "check": None
            if self.check is None
            else {
                "trials_per_cell": self.check_trials,
                "root_seed": 0,
                "summary": self.check.summary.to_dict(),
            },
            "fit_summary": self.fit.summary.to_dict(),
            "wall_time_s": self.wall_time,
            "mujoco_version": self.mujoco_version,
            "selfright_version": experiments._release(),
        }
        return doc

    def to_preset(self) -> preset_registry.Preset:
        """The fitted preset (docs/presets.md): the fitted values with provenance ``fitted``,
        the others with that of the preset calibrated (none for another morphology), this
        MuJoCo release, and a note on the objective, the design and the budget."""
        base = preset_registry.load(PRESET) if self.morphology.name == PRESET else None
        provenance = {} if base is None else dict(base.provenance)
        var_provenance = {} if base is None else dict(base.variation_provenance)
        for p in PARAMETERS:
            if p.target == "variation":
                var_provenance[p.field] = "fitted"
            else:
                provenance["com_body" if p.field.startswith("com_body") else p.field] = "fitted"
        n_theta, n_omega = len(self.theta_wing), len(self.omega_wing)
        note = (
            f"Fitted by `selfright calibrate` to the physical robot's observations of the "
            f"symmetric protocol (docs/calibration.md): J = sum_k w_k p_k + {PRIOR_WEIGHT:g} * "
            f"mean((u - u0)^2), criterion {self.criterion:.6g} (misfit {self.fit.misfit:.6g}, "
            f"at the start {self.start.misfit:.6g}); the starting point, a scrambled Sobol "
            f"design and Sobol designs in shrinking boxes, budget {self.budget} evaluations of "
            f"{n_theta} x {n_omega} cells x {self.trials_per_cell} trials (root seed "
            f"{self.root_seed}), seed {self.seed}. The values marked study or assumed were "
            "held fixed."
        )
        return preset_registry.Preset(
            morphology=self.morphology,
            variation=self.variation,
            provenance=provenance,
            variation_provenance=var_provenance,
            mujoco_version=self.mujoco_version,
            note=note,
        )


def calibrate(
    base: Morphology | None = None,
    *,
    budget: int = DEFAULT_BUDGET,
    seed: int = 0,
    trials_per_cell: int = FIT_TRIALS,
    theta_wing: Sequence[float] | None = None,
    omega_wing: Sequence[float] | None = None,
    check_trials: int | None = experiments.SYMMETRIC_TRIALS[PRESET],
    n_threads: int = 1,
    progress: bool = False,
) -> CalibrationResult:
    """Fit :data:`PARAMETERS` to SPEC 8's observations (module docstring).

    Parameters
    ----------
    base : Morphology
        The morphology whose other fields are kept (default: the ``robot-83g`` preset).
    budget : int
        Evaluations of the symmetric protocol, the starting point included (>= 1).
    seed : int
        Seeds the designs and the fit's trials (root seed ``FIT_ROOT_SEED + seed``).
    trials_per_cell : int
        Trials per cell of each evaluation.
    theta_wing, omega_wing : sequence of float
        The grid (rad, rad/s); default the protocol's.
    check_trials : int or None
        After the fit, run the fitted model on the protocol's own trials (root seed 0) with
        this many trials per cell, on the same grid; None skips it.
    n_threads : int
        Rollout threads.
    progress : bool
        Draw a progress bar on a terminal.

    Returns
    -------
    CalibrationResult
    """
    t_start = time.perf_counter()
    base = preset_registry.get(PRESET) if base is None else base
    if not isinstance(base, Morphology):
        raise InputError("base must be a selfright Morphology")
    budget = check_positive_int("budget", budget, lo=1)
    seed = check_positive_int("seed", seed, lo=0)
    trials_per_cell = check_positive_int("trials_per_cell", trials_per_cell, lo=1)
    n_threads = check_positive_int("n_threads", n_threads, lo=1, hi=256)
    if check_trials is not None:
        check_trials = check_positive_int("check_trials", check_trials, lo=1)
    grid = experiments.symmetric(base, theta_wing=theta_wing, omega_wing=omega_wing)
    root = FIT_ROOT_SEED + seed
    sizes = stage_sizes(budget)
    history: list[DesignPoint] = []
    evaluations: list[Evaluation] = []

    def run(u: np.ndarray) -> Evaluation:
        m, var = apply(from_scaled(u), base)
        return evaluate(
            m,
            var,
            trials_per_cell=trials_per_cell,
            root_seed=root,
            theta_wing=grid.theta_wing,
            omega_wing=grid.omega_wing,
            n_threads=n_threads,
        )

    def points() -> Iterator[tuple[int, np.ndarray]]:
        for u in global_design(sizes[0], seed):
            yield 0, u
        for stage, (n, h) in enumerate(zip(sizes[1:], LOCAL_HALF_WIDTHS, strict=False), 1):
            best = min(history, key=lambda d: d.criterion)
            for u in local_design(best.u, h, n, seed, stage):
                yield stage, u

    for stage, u in progress_bars.track(
        points(), f"calibrate {base.name}", total=budget, enabled=progress
    ):
        ev = run(u)
        x = from_scaled(u)
        history.append(
            DesignPoint(
                stage,
                tuple(map(float, u)),
                tuple(map(float, x)),
                ev.misfit,
                ev.misfit + PRIOR_WEIGHT * prior(u),
            )
        )
        evaluations.append(ev)
    best = min(range(len(history)), key=lambda i: history[i].criterion)
    m_fit, var_fit = apply(history[best].x, base)
    check = None
    if check_trials is not None:
        check = evaluate(
            m_fit,
            var_fit,
            trials_per_cell=check_trials,
            root_seed=0,
            theta_wing=grid.theta_wing,
            omega_wing=grid.omega_wing,
            n_threads=n_threads,
        )
    return CalibrationResult(
        morphology=m_fit,
        variation=var_fit,
        x=history[best].x,
        fit=evaluations[best],
        start=evaluations[0],
        criterion=history[best].criterion,
        check=check,
        history=tuple(history),
        budget=budget,
        seed=seed,
        trials_per_cell=trials_per_cell,
        root_seed=root,
        check_trials=check_trials,
        theta_wing=grid.theta_wing,
        omega_wing=grid.omega_wing,
        stages=tuple(sizes),
        wall_time=time.perf_counter() - t_start,
    )
