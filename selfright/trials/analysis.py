"""Trial analysis: a body-pose time series to its outcome and metrics (docs/trials.md).

One function, :func:`analyse`, serves simulated trials (docs/simulation.md) and tracked ones
(:mod:`selfright.trials.tracking`) alike. It takes a :class:`PoseSeries` and returns
:class:`TrialMetrics`.

Conventions (docs/conventions.md). The body frame B has x anterior, y left and z dorsal; the
world frame W has Z up. Orientations are unit quaternions, scalar first ``(w, x, y, z)`` as in
MuJoCo, mapping B-vectors to W-vectors. theta_body is the elevation ``asin(z_B . Z)`` of the
dorsal axis (-90 deg upside down, 0 vertical, +90 upright) and the heading the azimuth of x_B
projected onto the ground. Between samples the orientation is slerped and scalar signals are
interpolated linearly; every crossing time is the linear interpolation between the two samples
that bracket it. docs/trials.md defines the outcomes and every metric.
"""

from __future__ import annotations

import dataclasses
import math
from dataclasses import dataclass

import numpy as np
from scipy.spatial.transform import Rotation, Slerp

from selfright.errors import InputError, check_finite, check_range
from selfright.geometry import orientation
from selfright.trials import righting_path, rotations

OUTCOMES = ("success", "over_righting", "under_righting", "failure", "error", "slid")
"""Every value :attr:`TrialMetrics.outcome` can take (docs/trials.md); ``slid`` only on a
slope (docs/terrain.md)."""

END_STATES = ("upright", "tilted_on_wings", "on_side", "not_righted")
"""Every value :attr:`TrialMetrics.end_state` can take besides None (docs/trials.md): the
final posture in more detail than the outcome, which it refines and never changes."""

THETA_FALL_DEFAULT = math.radians(85.0)
"""theta_body that ends the fall (rad), the study's 85 deg (:attr:`Thresholds.theta_fall`)."""

UPRIGHT_CONE_DEFAULT = math.radians(30.0)
"""Success cone of the dorsal axis about +Z (rad), the study's 30 deg (:attr:`Thresholds.upright`)."""

P_RIGHT = {
    "success": 1.0,
    "over_righting": 0.5,
    "under_righting": 0.5,
    "failure": 0.0,
    "slid": 0.0,
}
"""Righting score of each outcome, the study's scoring (docs/trials.md). An error trial has none."""

JSON_KEYS = (
    "outcome",
    "p_right",
    "t_rise_s",
    "t_fall_s",
    "t_right_s",
    "beta_deg",
    "omega_body_vertical_rad_s",
    "mean_power_W",
    "theta_body_final_deg",
    "roll_body_final_deg",
    "peak_com_height_m",
    "t_peak_com_s",
    "rise_axis_deg",
    "turn_axis_deg",
    "righting_mode",
    "first_contact",
    "t_first_contact_s",
    "error",
    "end_state",
)
"""The keys of :meth:`TrialMetrics.to_json`, in order."""


def _frozen_array(name: str, value: object, shape: tuple[int | None, ...]) -> np.ndarray:
    try:
        arr = np.array(value, dtype=float)
    except (TypeError, ValueError):
        raise InputError(f"{name} must be an array of numbers, got non-numeric values") from None
    if arr.ndim != len(shape) or any(
        s is not None and s != a for s, a in zip(shape, arr.shape, strict=True)
    ):
        want = str(tuple("n" if s is None else s for s in shape)).replace("'", "")
        raise InputError(f"{name} must have shape {want}, got {arr.shape}")
    arr.flags.writeable = False
    return arr


@dataclass(frozen=True, eq=False)  # holds arrays, so == is identity
class PoseSeries:
    """A trial's body-pose time series, simulated or tracked (docs/trials.md).

    Arrays are copied and made read-only. Unless ``error`` is set, every array must be finite,
    ``t`` strictly increasing with at least 2 samples, and ``t_open_start <= t_open_end``. A series
    with ``error`` set (a diverged or NaN simulation, docs/simulation.md) is taken as it is: its
    metrics are undefined and :func:`analyse` reports the error.

    Attributes
    ----------
    t : ndarray, shape (n,)
        Sample times (s), strictly increasing.
    position : ndarray, shape (n, 3)
        Origin of the body frame B in the world frame W (m, Z up).
    quat : ndarray, shape (n, 4)
        Body orientation, B to W, scalar first (w, x, y, z); need not be normalised.
    t_open_start, t_open_end : float
        Start and end of the wing opening (s, on the clock of ``t``).
    com : ndarray, shape (n, 3), optional
        Whole-robot CoM in W (m), if known.
    kinetic, potential : ndarray, shape (n,), optional
        Total kinetic and gravitational potential energy (J), if known.
    power : ndarray, shape (n,), optional
        Total actuator mechanical power (W), if known.
    error : str, optional
        Health error (non-finite state, divergence, solver warning): the metrics are undefined.
    """

    t: np.ndarray  # (n,) s, strictly increasing
    position: np.ndarray  # (n, 3) m, body-frame origin in W (Z up)
    quat: np.ndarray  # (n, 4) -, body orientation, scalar first (w, x, y, z), B to W
    t_open_start: float  # s, start of wing opening
    t_open_end: float  # s, end of wing opening
    com: np.ndarray | None = None  # (n, 3) m, whole-robot CoM in W, if known
    kinetic: np.ndarray | None = None  # (n,) J, total kinetic energy, if known
    potential: np.ndarray | None = None  # (n,) J, gravitational potential energy, if known
    power: np.ndarray | None = None  # (n,) W, total actuator mechanical power, if known
    error: str | None = None  # health error (NaN, divergence): metrics undefined

    def __post_init__(self) -> None:
        if self.error is not None and not isinstance(self.error, str):
            raise InputError(f"error must be a string or None, got {type(self.error).__name__}")
        t = _frozen_array("t", self.t, (None,))
        n = t.shape[0]
        object.__setattr__(self, "t", t)
        object.__setattr__(self, "position", _frozen_array("position", self.position, (n, 3)))
        object.__setattr__(self, "quat", _frozen_array("quat", self.quat, (n, 4)))
        for name, shape in (
            ("com", (n, 3)),
            ("kinetic", (n,)),
            ("potential", (n,)),
            ("power", (n,)),
        ):
            value = getattr(self, name)
            if value is not None:
                object.__setattr__(self, name, _frozen_array(name, value, shape))
        if self.error is not None:
            return
        if n < 2:
            raise InputError(f"t must have at least 2 samples, got {n}")
        for name in ("t", "position", "quat", "com", "kinetic", "potential", "power"):
            value = getattr(self, name)
            if value is not None and not np.all(np.isfinite(value)):
                raise InputError(
                    f"{name} must contain only finite numbers, got NaN or inf "
                    "(set error for an unhealthy trial)"
                )
        if not np.all(np.diff(t) > 0):
            raise InputError("t must be strictly increasing")
        if np.any(np.linalg.norm(self.quat, axis=1) < 1e-12):
            raise InputError("quat must have a non-zero norm in every row")
        start = check_finite("t_open_start", self.t_open_start, "s")
        end = check_finite("t_open_end", self.t_open_end, "s")
        if end < start:
            raise InputError(f"t_open_end must be >= t_open_start = {start:g} s, got {end:g}")
        object.__setattr__(self, "t_open_start", start)
        object.__setattr__(self, "t_open_end", end)

    @property
    def rotation(self) -> Rotation:
        """The orientations as one scipy :class:`~scipy.spatial.transform.Rotation` of length n."""
        return orientation.rotation_from_quat(self.quat)


_HALF_PI = math.pi / 2.0


@dataclass(frozen=True)
class Thresholds:
    """Parameters of the classification and metrics (docs/trials.md), in radians.

    A cone is the largest angle between an axis and the vertical that still counts as "along
    the vertical".

    Attributes
    ----------
    upright : float
        Success cone of the dorsal axis about +Z (rad), in (0, pi/2); default
        :data:`UPRIGHT_CONE_DEFAULT`, the study's 30 deg.
    side : float
        Cone of the lateral axis about the vertical, either sense, for "on its side" (rad),
        in (0, pi/2).
    parallel : float
        Largest fore-aft elevation that counts as horizontal, for beta (rad), in (0, pi/2).
    through_upright : float
        Dorsal cone about +Z that counts as having passed through upright (rad), in (0, pi/2).
    theta_rise : float
        theta_body that ends the rise, ``t_vertical`` (rad), in (-pi/2, pi/2).
    theta_fall : float
        theta_body that ends the fall (rad), in (theta_rise, pi/2]; default
        :data:`THETA_FALL_DEFAULT`, the study's 85 deg. A success that settles below it is
        ``tilted_on_wings`` (:func:`classify_end_state`).
    """

    upright: float = UPRIGHT_CONE_DEFAULT  # rad, success cone of the dorsal axis
    side: float = math.radians(30.0)  # rad, cone of the lateral axis for "on its side"
    parallel: float = math.radians(2.0)  # rad, |fore-aft elevation| that counts as horizontal
    through_upright: float = math.radians(30.0)  # rad, dorsal cone that counts as passing upright
    theta_rise: float = 0.0  # rad, theta_body that ends the rise (vertical)
    theta_fall: float = THETA_FALL_DEFAULT  # rad, theta_body that ends the fall

    def __post_init__(self) -> None:
        for name in ("upright", "side", "through_upright"):
            check_range(
                name, getattr(self, name), 0.0, _HALF_PI, lo_open=True, hi_open=True, unit="rad"
            )
        check_range(
            "parallel", self.parallel, 0.0, _HALF_PI, lo_open=True, hi_open=True, unit="rad"
        )
        check_range(
            "theta_rise",
            self.theta_rise,
            -_HALF_PI,
            _HALF_PI,
            lo_open=True,
            hi_open=True,
            unit="rad",
        )
        check_range(
            "theta_fall", self.theta_fall, self.theta_rise, _HALF_PI, lo_open=True, unit="rad"
        )


@dataclass(frozen=True)
class TrialMetrics:
    """Outcome and metrics of one trial (docs/trials.md). SI units; ``None`` where undefined.

    Attributes
    ----------
    outcome : str
        One of :data:`OUTCOMES`.
    p_right : float or None
        Righting score (:data:`P_RIGHT`): 1, 0.5 or 0; None for an error.
    t_rise : float or None
        From the opening start to theta_body = 0 (s); success only.
    t_fall : float or None
        From theta_body = 0 to 85 deg (s); success only.
    t_right : float or None
        ``t_rise + t_fall`` (s); success only.
    beta : float or None
        Heading change (rad), in [0, pi].
    omega_body_vertical : float or None
        d theta_body / dt when the body passes vertical (rad/s).
    mean_power : float or None
        Mean positive actuator power over the opening (W).
    theta_body_final : float or None
        theta_body of the final, settled posture (rad), in [-pi/2, pi/2].
    peak_com_height : float or None
        Highest CoM height from the opening start on (m).
    error : str or None
        The trial's health error, if any.
    kinetic_injected : float or None
        Peak kinetic energy from the opening start to vertical (J).
    theta_body_start : float or None
        theta_body at the opening start (rad).
    t_vertical : float or None
        Time (s, on the series' clock) at which the body first passes vertical.
    roll_body_final : float or None
        Body roll of the final posture (rad), in (-pi, pi], the landscape's convention
        (docs/roll.md).
    end_state : str or None
        The final posture, one of :data:`END_STATES` (:func:`classify_end_state`); None for an
        error.
    t_peak_com : float or None
        When the CoM is highest (s from the opening start); with ``peak_com_height``.
    rise_axis_angle : float or None
        Angle (rad, [0, pi/2]) of the rise's ground-plane rotation axis to the initial
        fore-aft axis, from the opening start to t_vertical
        (:func:`selfright.trials.righting_path.rotation_axis_angle`).
    turn_axis_angle : float or None
        The same angle for the whole turn, from the opening start to beta's instant (the
        final pose if the fore-aft axis never returns to horizontal): the study's beta/2.
    righting_mode : str or None
        ``pitch`` (over the head) or ``roll`` (over a side) of a ``success``, from
        ``turn_axis_angle`` (:func:`selfright.trials.righting_path.righting_mode`).
    first_contact : str or None
        The base body's region that first touches the ground at or after t_vertical, one of
        :data:`selfright.trials.righting_path.FIRST_CONTACTS`; None without the body's shape.
    t_first_contact : float or None
        When it touches (s from the opening start).
    """

    outcome: str  # one of OUTCOMES
    p_right: float | None  # -, righting score: 1, 0.5, 0.5 or 0 (None for an error)
    t_rise: float | None  # s, opening start to theta_body = 0 (success only)
    t_fall: float | None  # s, theta_body = 0 to 85 deg (success only)
    t_right: float | None  # s, t_rise + t_fall (success only)
    beta: float | None  # rad, heading change in [0, pi]
    omega_body_vertical: float | None  # rad/s, d theta_body / dt when the body passes vertical
    mean_power: float | None  # W, mean positive actuator power over the opening
    theta_body_final: float | None  # rad, theta_body of the final (settled) posture
    peak_com_height: float | None  # m, highest CoM height from the opening start on
    error: str | None  # health error of the trial, if any
    kinetic_injected: float | None = None  # J, peak kinetic energy from opening to vertical
    theta_body_start: float | None = None  # rad, theta_body at the opening start
    t_vertical: float | None = None  # s, absolute time the body first passes vertical
    roll_body_final: float | None = None  # rad, body roll of the final posture, in (-pi, pi]
    end_state: str | None = None  # one of END_STATES (None for an error)
    t_peak_com: float | None = None  # s from the opening start, when the CoM is highest
    rise_axis_angle: float | None = None  # rad, rise's rotation axis to the fore-aft axis
    turn_axis_angle: float | None = None  # rad, whole turn's rotation axis: beta/2
    righting_mode: str | None = None  # "pitch" or "roll" (success only)
    first_contact: str | None = None  # one of righting_path.FIRST_CONTACTS
    t_first_contact: float | None = None  # s from the opening start, first body contact

    @classmethod
    def errored(cls, error: str) -> TrialMetrics:
        """The metrics of an unhealthy trial: outcome ``error`` and nothing else defined.

        Parameters
        ----------
        error : str
            The health error, kept in :attr:`TrialMetrics.error`.
        """
        return cls("error", None, None, None, None, None, None, None, None, None, str(error))

    def to_json(self) -> dict[str, object]:
        """The metrics as a JSON-ready dict with exactly the keys :data:`JSON_KEYS`.

        Angles are in degrees and the angular speed in rad/s, as the key names say; an undefined
        value is ``None`` (JSON ``null``).
        """

        def deg(x: float | None) -> float | None:
            return None if x is None else math.degrees(x)

        def num(x: float | None) -> float | None:
            return None if x is None else float(x)

        return {
            "outcome": self.outcome,
            "p_right": num(self.p_right),
            "t_rise_s": num(self.t_rise),
            "t_fall_s": num(self.t_fall),
            "t_right_s": num(self.t_right),
            "beta_deg": deg(self.beta),
            "omega_body_vertical_rad_s": num(self.omega_body_vertical),
            "mean_power_W": num(self.mean_power),
            "theta_body_final_deg": deg(self.theta_body_final),
            "roll_body_final_deg": deg(self.roll_body_final),
            "peak_com_height_m": num(self.peak_com_height),
            "t_peak_com_s": num(self.t_peak_com),
            "rise_axis_deg": deg(self.rise_axis_angle),
            "turn_axis_deg": deg(self.turn_axis_angle),
            "righting_mode": self.righting_mode,
            "first_contact": self.first_contact,
            "t_first_contact_s": num(self.t_first_contact),
            "error": self.error,
            "end_state": self.end_state,
        }


def _rotation(quat: object) -> Rotation:
    q = np.asarray(quat, dtype=float)
    given = q.shape
    if q.ndim == 1:
        q = q[None, :]
    if q.ndim != 2 or q.shape[1] != 4 or q.shape[0] == 0:
        raise InputError(f"quat must have shape (n, 4) with n >= 1, got {given}")
    if not np.all(np.isfinite(q)) or np.any(np.linalg.norm(q, axis=1) < 1e-12):
        raise InputError("quat must be finite with a non-zero norm in every row")
    return orientation.rotation_from_quat(q)


def _elevation(rot: Rotation, axis: int) -> np.ndarray:
    """Elevation (rad) of body axis ``axis`` (0 x, 1 y, 2 z) above the ground, shape (n,).

    :func:`selfright.geometry.orientation.axis_elevation` of the rotations' matrices.
    """
    return orientation.axis_elevation(rot.as_matrix().reshape(-1, 3, 3), axis)


def theta_body(quat: object) -> np.ndarray:
    """Body pitch theta_body = asin(z_B . Z) (docs/trials.md), in rad.

    The elevation of the dorsal axis (:func:`selfright.geometry.orientation.axis_elevation`),
    not the signed pitch :func:`selfright.geometry.orientation.theta_body`: it reads the same
    for a nose-down and a nose-up tilt from upside down.

    Parameters
    ----------
    quat : array_like, shape (n, 4)
        Orientations, scalar first (w, x, y, z); they need not be normalised.

    Returns
    -------
    ndarray, shape (n,)
        -pi/2 upside down, 0 vertical, +pi/2 upright. Equals the sagittal pitch for planar motion.
    """
    return _elevation(_rotation(quat), 2)


def _heading_of(rot: Rotation) -> np.ndarray:
    matrix = rot.as_matrix().reshape(-1, 3, 3)
    return np.asarray(orientation.heading(matrix, undefined_below=1e-9))


def heading(quat: object) -> np.ndarray:
    """Heading (docs/conventions.md): azimuth of the body x axis projected onto the ground, in rad.

    .. math:: \\psi = \\operatorname{atan2}(x_B \\cdot Y,\\; x_B \\cdot X) \\in (-\\pi, \\pi]

    Parameters
    ----------
    quat : array_like, shape (n, 4)
        Orientations, scalar first (w, x, y, z).

    Returns
    -------
    ndarray, shape (n,)
        NaN where x_B is vertical (its ground projection shorter than 1e-9), where no heading
        exists.
    """
    return _heading_of(_rotation(quat))


def classify_outcome(quat: object, thresholds: Thresholds = Thresholds()) -> str:
    """The outcome of a trial from its final posture (docs/trials.md).

    The series is taken to end settled (the simulation runs until the robot is at rest or a time
    limit passes), so the final posture is the last sample. With ``z_B`` and ``y_B`` the dorsal
    and lateral axes in W:

    * ``success``: the final dorsal axis lies within ``thresholds.upright`` of +Z;
    * ``over_righting``: the final lateral axis lies within ``thresholds.side`` of the vertical
      (either sense), and the body passed through upright earlier;
    * ``under_righting``: the same final posture without having passed through upright;
    * ``failure``: anything else (near vertical on the head, still overturned, ...).

    "Passed through upright" means that at some sample the dorsal axis was within
    ``thresholds.through_upright`` of +Z, that is theta_body >= 90 deg - through_upright.

    Parameters
    ----------
    quat : array_like, shape (n, 4)
        The trial's orientations, scalar first.
    thresholds : Thresholds
        Cones in rad.

    Returns
    -------
    str
        One of ``success``, ``over_righting``, ``under_righting``, ``failure``.
    """
    return _classify(_rotation(quat).as_matrix().reshape(-1, 3, 3), thresholds)


def _classify(m: np.ndarray, thresholds: Thresholds) -> str:
    """:func:`classify_outcome` of the rotation matrices ``m`` (n, 3, 3), B to W."""
    dorsal_up = m[:, 2, 2]
    if dorsal_up[-1] >= math.cos(thresholds.upright):
        return "success"
    if abs(m[-1, 2, 1]) >= math.cos(thresholds.side):
        passed = bool(np.any(dorsal_up >= math.cos(thresholds.through_upright)))
        return "over_righting" if passed else "under_righting"
    return "failure"


def classify_end_state(quat: object, thresholds: Thresholds = Thresholds()) -> str:
    """The final posture of a trial, a refinement of its outcome (docs/trials.md).

    * ``upright``: a ``success`` whose final theta_body is at least ``thresholds.theta_fall``
      (85 deg);
    * ``tilted_on_wings``: a ``success`` that settles below ``thresholds.theta_fall``, resting
      tilted on its open wings (about 70 deg): its fall never ends, so t_fall and t_right are
      undefined;
    * ``on_side``: an ``over_righting`` or ``under_righting``;
    * ``not_righted``: a ``failure``.

    Parameters
    ----------
    quat : array_like, shape (n, 4)
        The trial's orientations, scalar first.
    thresholds : Thresholds
        Cones and levels in rad.

    Returns
    -------
    str
        One of :data:`END_STATES`.
    """
    m = _rotation(quat).as_matrix().reshape(-1, 3, 3)
    return _end_state(m, _classify(m, thresholds), thresholds)


def _end_state(m: np.ndarray, outcome: str, thresholds: Thresholds) -> str:
    """:func:`classify_end_state` of the rotation matrices ``m`` (n, 3, 3), whose
    :func:`classify_outcome` is ``outcome``."""
    if outcome == "success":
        final = float(orientation.axis_elevation(m[-1:], 2)[0])
        return "upright" if final >= thresholds.theta_fall else "tilted_on_wings"
    return "on_side" if outcome in ("over_righting", "under_righting") else "not_righted"


def _first_rise(t: np.ndarray, y: np.ndarray, level: float, t_from: float) -> float | None:
    """First time >= t_from at which the linearly interpolated ``y`` rises to ``level``.

    Only a rise counts: if ``y`` is already >= level at ``t_from``, there is none (None).
    """
    if t_from > t[-1]:
        return None
    t_from = max(t_from, float(t[0]))
    y_from = float(np.interp(t_from, t, y))
    if y_from >= level:
        return None
    after = np.nonzero((t > t_from) & (y >= level))[0]
    if after.size == 0:
        return None
    i = int(after[0])
    if t[i - 1] >= t_from:
        t_a, y_a = float(t[i - 1]), float(y[i - 1])
    else:
        t_a, y_a = t_from, y_from
    return t_a + (level - y_a) / (float(y[i]) - y_a) * (float(t[i]) - t_a)


def _window(t: np.ndarray, y: np.ndarray, a: float, b: float) -> tuple[np.ndarray, np.ndarray]:
    """Samples of the linearly interpolated ``y`` on [a, b] (a <= b), ends included."""
    inner = (t > a) & (t < b)
    tw = np.concatenate([[a], t[inner], [b]])
    return tw, np.interp(tw, t, y)


def _rotation_at(t: np.ndarray, quat: np.ndarray, times: object) -> np.ndarray:
    """Rotation matrices (k, 3, 3) at ``times`` (k,) (clipped to the series), slerped between
    bracketing samples of the unit quaternions ``quat`` (n, 4), scalar last
    (:func:`selfright.trials.rotations.slerp_between`)."""
    tq = np.clip(np.atleast_1d(np.asarray(times, dtype=float)), t[0], t[-1])
    i = np.clip(np.searchsorted(t, tq, side="right") - 1, 0, len(t) - 2)
    frac = (tq - t[i]) / (t[i + 1] - t[i])
    return rotations.matrices(rotations.slerp_between(quat, i, frac))


def _parallel_instant(
    t: np.ndarray, fore: np.ndarray, t_from: float, start: np.ndarray, tol: float
) -> float | None:
    """First time >= t_from when |fore-aft elevation| <= tol, or None.

    The elevation is interpolated linearly between samples, so a sign change between two
    samples that both lie outside the band still counts: the axis crossed horizontal.
    ``fore``: the fore-aft elevation of every sample (rad), shape (n,); ``start``: that of
    the slerped pose at ``t_from``, shape (1,).
    """
    if t_from > t[-1]:
        return None
    keep = t > t_from
    ts = np.concatenate([[t_from], t[keep]])
    e = np.concatenate([start, fore[keep]])
    if abs(e[0]) <= tol:
        return float(ts[0])
    ea, eb = e[:-1], e[1:]
    with np.errstate(divide="ignore", invalid="ignore"):
        s_hi = np.where((ea > tol) & (eb <= tol), (tol - ea) / (eb - ea), np.nan)
        s_lo = np.where((ea < -tol) & (eb >= -tol), (-tol - ea) / (eb - ea), np.nan)
    s = np.fmin(s_hi, s_lo)
    hits = np.nonzero(np.isfinite(s))[0]
    if hits.size == 0:
        return None
    k = int(hits[0])
    return float(ts[k] + s[k] * (ts[k + 1] - ts[k]))


def _wrap_abs(angle: float) -> float:
    return abs(math.atan2(math.sin(angle), math.cos(angle)))


# long: one keyword per metric in the result, and every parameter documented
def analyse(
    series: PoseSeries,
    thresholds: Thresholds = Thresholds(),
    *,
    omega_window: float = 0.0,
    body_points: object = None,
    body_contact: object = None,
    downhill: tuple[float, float] | None = None,
) -> TrialMetrics:
    """Outcome and metrics of one trial (docs/trials.md).

    With ``t0 = series.t_open_start``: the outcome (:func:`classify_outcome`, :data:`P_RIGHT`);
    t_vertical, the first rise of theta_body to ``thresholds.theta_rise`` at or after t0, and
    from it t_rise, t_fall and t_right (:func:`_righting_times`, success only); omega at
    vertical (:func:`_omega_vertical`); the heading change beta (:func:`_heading_change`); the
    mean positive actuator power over the opening (:func:`_mean_power`); the peak CoM height
    from t0 on; the kinetic energy injected before vertical (:func:`_kinetic_injected`); and
    theta_body at t0 and at the end, and the body roll at the end
    (:func:`selfright.geometry.orientation.roll_body`: +-pi upside down, +-pi/2 on a side, 0
    upright); the end state (:func:`classify_end_state`); the path taken (:func:`_path_metrics`).
    Crossing times are interpolated between bracketing samples; a metric without inputs is None.

    Parameters
    ----------
    series : PoseSeries
        The trial. If ``series.error`` is set, every metric is None and the outcome is ``error``;
        else ``series.t_open_start`` must lie within ``series.t`` (docs/inputs.md).
    thresholds : Thresholds
        Cones and levels of the classification and metrics (rad).
    omega_window : float
        Half-width (s) of the least-squares window for omega_body_vertical; 0 for finite
        differences.
    body_points : array_like, shape (k, 3), optional
        The base body's collision shape in B (m), its ``penetration_geom`` (docs/robots.md);
        without it the first contact is None.
    body_contact : array_like of bool, shape (n,), optional
        The base body's ground contact per sample, if recorded; else read from the pose.
    downhill : (float, float), optional
        Downhill unit vector (W's x, y) on a slope: a ``failure`` that :func:`slid` is ``slid``.

    Returns
    -------
    TrialMetrics
    """
    omega_window = check_range("omega_window", omega_window, 0.0, None, unit="s")
    if series.error is not None:
        return TrialMetrics.errored(series.error)
    t = series.t
    # An opening outside the record would be clipped into it silently (docs/trials.md).
    check_range("t_open_start", series.t_open_start, float(t[0]), float(t[-1]), unit="s")
    # The unit quaternions and matrices once for every measure that reads them
    # (docs/trials.md), as series.rotation gives them.
    quat = rotations.unit_quat(series.quat)
    matrix = rotations.matrices(quat).reshape(-1, 3, 3)
    theta = orientation.axis_elevation(matrix, 2)
    classified = _classify(matrix, thresholds)
    outcome = _outcome(series, classified, downhill, body_points)
    t_vert = _first_rise(t, theta, thresholds.theta_rise, series.t_open_start)
    t_rise, t_fall, t_right = _righting_times(
        t, theta, series.t_open_start, t_vert, thresholds, outcome
    )
    t_start = min(max(series.t_open_start, float(t[0])), float(t[-1]))
    peak, t_peak = _peak_com(series, t_start)
    t_par, at = _instants(t, quat, matrix, (t_start, t_vert), thresholds.parallel)
    path = _path_metrics(series, matrix, (t_vert, at), outcome, body_points, body_contact)
    return TrialMetrics(
        outcome=outcome,
        p_right=P_RIGHT[outcome],
        t_rise=t_rise,
        t_fall=t_fall,
        t_right=t_right,
        beta=_heading_change(at, t_par),
        omega_body_vertical=_omega_vertical(t, theta, t_vert, omega_window),
        mean_power=_mean_power(series, t_start),
        theta_body_final=float(theta[-1]),
        peak_com_height=peak,
        error=None,
        kinetic_injected=_kinetic_injected(series, t_start, t_vert),
        theta_body_start=float(np.interp(t_start, t, theta)),
        t_vertical=t_vert,
        roll_body_final=float(orientation.roll_body(matrix[-1])),
        end_state=_end_state(matrix, classified, thresholds),
        t_peak_com=t_peak,
        **{f.name: getattr(path, f.name) for f in dataclasses.fields(path)},
    )


def _instants(
    t: np.ndarray,
    quat: np.ndarray,
    matrix: np.ndarray,
    times: tuple[float, float | None],
    parallel: float,
) -> tuple[float | None, np.ndarray | None]:
    """Beta's instant and the poses that the path and beta read (docs/trials.md).

    With ``times = (t_start, t_vert)``: beta's instant t_par is the first time at or after
    ``t_vert`` at which the fore-aft axis lies within ``parallel`` (rad) of horizontal
    (:func:`_parallel_instant`); the poses are the rotation matrices (3, 3, 3), slerped
    (:func:`_rotation_at`), at ``t_start``, ``t_vert`` and t_par (the last sample where there
    is no t_par). ``quat`` (n, 4) and ``matrix`` (n, 3, 3): the series' unit quaternions,
    scalar last, and rotation matrices. (None, None) without ``t_vert``.
    """
    t_start, t_vert = times
    if t_vert is None:
        return None, None
    # One slerp for all three instants (each pose is slerped on its own, the same numbers).
    at = _rotation_at(t, quat, [t_start, t_vert, float(t[-1])])
    fore = orientation.axis_elevation(matrix, 0)
    t_par = _parallel_instant(t, fore, t_vert, orientation.axis_elevation(at[1:2], 0), parallel)
    if t_par is not None:
        at[2] = _rotation_at(t, quat, [t_par])[0]
    return t_par, at


def _outcome(
    series: PoseSeries,
    classified: str,
    downhill: tuple[float, float] | None,
    body_points: object,
) -> str:
    """The outcome :func:`classify_outcome` gave (``classified``), and ``slid`` for a
    failure that :func:`slid` downhill."""
    outcome = classified
    if outcome == "failure" and downhill is not None and slid(series, downhill, body_points):
        return "slid"
    return outcome


def slid(series: PoseSeries, downhill: tuple[float, float], body_points: object) -> bool:
    """Whether a trial's CoM moved downhill by more than a body length (docs/terrain.md).

    .. math:: (c(t_{end}) - c(t_0)) \\cdot d > L

    with the CoM c (the pose's position where the series has no CoM), the downhill unit
    vector d in the ground's plane and L the largest extent of the base body's collision
    shape (its length; 0.1 m without it).

    Parameters
    ----------
    series : PoseSeries
    downhill : (float, float)
        d (W's x, y), a unit vector.
    body_points : array_like, shape (k, 3) or None
        The base body's collision shape in B (m).
    """
    c = series.com if series.com is not None else series.position
    travel = float((c[-1, 0] - c[0, 0]) * downhill[0] + (c[-1, 1] - c[0, 1]) * downhill[1])
    if body_points is None:
        length = 0.1
    else:
        pts = np.asarray(body_points, dtype=float)
        length = float(np.max(pts.max(axis=0) - pts.min(axis=0)))
    return travel > length


def _peak_com(series: PoseSeries, t_start: float) -> tuple[float | None, float | None]:
    """The highest CoM height (m) from ``t_start`` on and its time from the opening start (s),
    the first sample of the highest value; None without ``com``."""
    if series.com is None:
        return None, None
    tw, zw = _window(series.t, series.com[:, 2], t_start, float(series.t[-1]))
    k = int(np.argmax(zw))
    return float(zw[k]), float(tw[k]) - series.t_open_start


@dataclass(frozen=True)
class _Path:
    """The path metrics of :func:`_path_metrics`: fields of :class:`TrialMetrics`."""

    rise_axis_angle: float | None = None  # rad
    turn_axis_angle: float | None = None  # rad
    righting_mode: str | None = None
    first_contact: str | None = None
    t_first_contact: float | None = None  # s from the opening start


def _path_metrics(
    series: PoseSeries,
    matrix: np.ndarray,
    at: tuple[float | None, np.ndarray | None],
    outcome: str,
    body_points: object,
    contact: object,
) -> _Path:
    """The rotation axes, righting mode and first contact of a trial (docs/trials.md).

    ``matrix`` (n, 3, 3): the series' rotation matrices; ``at``: ``t_vert`` and the poses
    (3, 3, 3) at ``t_start``, ``t_vert`` and beta's instant or the last sample
    (:func:`_instants`), None without ``t_vert``. ``rise_axis_angle`` is
    :func:`selfright.trials.righting_path.rotation_axis_angle` from ``t_start`` to ``t_vert``;
    ``turn_axis_angle`` from ``t_start`` to beta's instant (the first time at or after
    ``t_vert`` at which the fore-aft axis lies within ``thresholds.parallel`` of horizontal),
    or to the last sample if there is none; the mode is
    :func:`selfright.trials.righting_path.righting_mode` of the turn axis, for a ``success``;
    the first contact :func:`selfright.trials.righting_path.first_contact` from ``t_vert`` on,
    with ``body_points``. Each is None without ``t_vert``.
    """
    t_vert, poses = at
    if t_vert is None or poses is None:
        return _Path()
    t = series.t
    rise, turn = righting_path.rotation_axis_angles(poses[0], poses[1:])
    mode = righting_path.righting_mode(turn) if outcome == "success" and turn is not None else None
    if body_points is None:
        return _Path(rise, turn, mode)
    flags = None
    if contact is not None:
        flags = np.asarray(contact, dtype=bool)
        if flags.shape != t.shape:
            raise InputError(f"body_contact must have shape {t.shape}, got {flags.shape}")
    t_hit, region = righting_path.first_contact(
        t,
        series.position,
        matrix,
        t_from=t_vert,
        body_points=body_points,
        contact=flags,
    )
    t_rel = None if t_hit is None else t_hit - series.t_open_start
    return _Path(rise, turn, mode, region, t_rel)


def _righting_times(
    t: np.ndarray,
    theta: np.ndarray,
    t0: float,
    t_vert: float | None,
    thresholds: Thresholds,
    outcome: str,
) -> tuple[float | None, float | None, float | None]:
    """t_rise, t_fall and t_right (s) of a trial with theta_body ``theta`` (n,) at ``t`` (n,).

    t_rise = t_vert - t0; t_fall runs from t_vert to the first rise of theta_body to
    ``thresholds.theta_fall`` (85 deg); t_right = t_rise + t_fall. Defined only for a
    ``success`` (undefined for trials that do not right), and each only if its crossings exist.
    """
    if outcome != "success" or t_vert is None:
        return None, None, None
    t_rise = t_vert - t0
    t_top = _first_rise(t, theta, thresholds.theta_fall, t_vert)
    if t_top is None:
        return t_rise, None, None
    t_fall = t_top - t_vert
    return t_rise, t_fall, t_rise + t_fall


def _omega_vertical(
    t: np.ndarray, theta: np.ndarray, t_vert: float | None, omega_window: float
) -> float | None:
    """d theta_body / dt (rad/s) at t_vert, or None when the body never passes vertical.

    With ``omega_window = 0`` the derivative is taken at the samples by second-order finite
    differences (``numpy.gradient``, which handles uneven spacing) and interpolated linearly to
    t_vert: exact for a quadratic signal and suited to simulated data. Noisy tracked data
    amplify noise in a finite difference; ``omega_window > 0`` (s) instead fits a quadratic by
    least squares to the samples within ``omega_window`` of t_vert and takes its slope there
    (the finite difference is used if fewer than 4 samples fall in it).
    """
    if t_vert is None:
        return None
    near = np.abs(t - t_vert) <= omega_window
    if near.sum() >= 4:
        return float(np.polyfit(t[near] - t_vert, theta[near], 2)[1])
    dtheta = np.gradient(theta, t, edge_order=2 if t.size >= 3 else 1)
    return float(np.interp(t_vert, t, dtheta))


def _heading_change(at: np.ndarray | None, t_par: float | None) -> float | None:
    """beta = |heading(t*) - heading(t_start)| wrapped to [0, pi] (rad), or None.

    t* = ``t_par`` is the first instant at or after t_vert at which the fore-aft axis lies
    within ``thresholds.parallel`` of horizontal (:func:`_parallel_instant`); ``at``
    (3, 3, 3) holds the poses at t_start and t*, slerped between samples, first and last
    (:func:`_instants`). Defined whenever both instants exist and both headings are defined,
    for any outcome. A pitch over the head gives pi, a roll onto the side and over 0.
    """
    if t_par is None or at is None:
        return None
    h0, h1 = np.asarray(orientation.heading(np.stack([at[0], at[2]]), undefined_below=1e-9))
    if np.isfinite(h0) and np.isfinite(h1):
        return _wrap_abs(float(h1 - h0))
    return None


def _mean_power(series: PoseSeries, t_start: float) -> float | None:
    """Time mean (W) of max(power, 0) from ``t_start`` to t_open_end, clipped to the series.

    By the trapezoid rule; negative power (the load driving the servo) counts as zero, as a
    servo does not recover energy. None without ``power`` or an opening of positive length.
    """
    t = series.t
    a, b = t_start, min(series.t_open_end, float(t[-1]))
    if series.power is None or not b > a:
        return None
    tw, pw = _window(t, np.maximum(series.power, 0.0), a, b)
    return float(np.trapezoid(pw, tw) / (b - a))


def _kinetic_injected(series: PoseSeries, t_start: float, t_vert: float | None) -> float | None:
    """Peak kinetic energy (J) from ``t_start`` to t_vert, or to t_open_end if the body never
    passes vertical: the energy that the opening injects against the landscape barrier, before
    gravity starts to feed the fall. None without ``kinetic``."""
    if series.kinetic is None:
        return None
    t = series.t
    end = t_vert if t_vert is not None else min(max(series.t_open_end, t_start), float(t[-1]))
    _, kw = _window(t, series.kinetic, t_start, end)
    return float(np.max(kw))


def resample(series: PoseSeries, fps: float) -> PoseSeries:
    """The series sampled uniformly at ``fps`` frames/s from its first sample (docs/trials.md).

    Orientations are slerped; position, CoM, energies and power are interpolated linearly. The
    frames are ``t[0] + k / fps`` for every k with the time not past ``t[-1]``; at least two frames
    must result. Use it to write virtual markers at a camera's frame rate (the study's cameras:
    100 frames/s).

    Parameters
    ----------
    series : PoseSeries
        A healthy series (``error`` None).
    fps : float
        Frame rate (frames/s), > 0.
    """
    if series.error is not None:
        raise InputError("cannot resample a series with a health error")
    fps = check_range("fps", fps, 0.0, None, lo_open=True, unit="frames/s")
    t = series.t
    n = int(math.floor((t[-1] - t[0]) * fps * (1.0 + 1e-12))) + 1
    if n < 2:
        raise InputError(
            f"fps must give at least 2 frames over the series' {t[-1] - t[0]:g} s, "
            f"got {fps:g} frames/s"
        )
    tn = t[0] + np.arange(n) / fps
    tn[-1] = min(tn[-1], t[-1])

    def lin(y: np.ndarray) -> np.ndarray:
        if y.ndim == 1:
            return np.interp(tn, t, y)
        return np.column_stack([np.interp(tn, t, y[:, j]) for j in range(y.shape[1])])

    quat = orientation.quat_from_rotation(Slerp(t, series.rotation)(tn))
    return PoseSeries(
        t=tn,
        position=lin(series.position),
        quat=quat,
        t_open_start=series.t_open_start,
        t_open_end=series.t_open_end,
        com=None if series.com is None else lin(series.com),
        kinetic=None if series.kinetic is None else lin(series.kinetic),
        potential=None if series.potential is None else lin(series.potential),
        power=None if series.power is None else lin(series.power),
    )
