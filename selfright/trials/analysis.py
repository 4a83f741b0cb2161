"""Trial analysis: a body-pose time series to its outcome and metrics (SPEC 7).

One function, :func:`analyse`, serves simulated trials (SPEC 6) and tracked ones
(:mod:`selfright.tracking`) alike. It takes a :class:`PoseSeries` and returns
:class:`TrialMetrics`.

Conventions (SPEC 1). The body frame B has x anterior, y left and z dorsal; the world frame W has
Z up. Orientations are unit quaternions, scalar first ``(w, x, y, z)`` as in MuJoCo, mapping
B-vectors to W-vectors. The elevation of a body axis ``a`` is ``asin(a_W . Z)``:

* ``theta_body``: elevation of the dorsal axis z_B (-90 deg upside down, 0 vertical, +90 upright);
* the fore-aft elevation: elevation of x_B (0 when the fore-aft axis is horizontal);
* the heading: azimuth of x_B projected onto the ground, ``atan2(x_B . Y, x_B . X)``.

Between samples the pose is interpolated: the orientation by slerp, and scalar signals
(theta_body, elevations, power, energies) linearly. Every crossing time below is the linear
interpolation between the two samples that bracket it, so that it is exact for a signal that is
linear in time and second-order accurate for a smooth one.

Choices that the SPEC leaves open are documented where they are made: in :func:`classify_outcome`
(what "settled" and "passed through upright" mean) and in :func:`analyse` (the instants, the
derivative and the windows).
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np
from scipy.spatial.transform import Rotation, Slerp

from selfright.errors import InputError, check_finite, check_range
from selfright.geometry import orientation

OUTCOMES = ("success", "over_righting", "under_righting", "failure", "error")
"""Every value :attr:`TrialMetrics.outcome` can take (SPEC 7)."""

P_RIGHT = {"success": 1.0, "over_righting": 0.5, "under_righting": 0.5, "failure": 0.0}
"""Righting score of each outcome, the study's scoring (SPEC 7). An error trial has none."""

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
    "error",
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
    """A trial's body-pose time series, simulated or tracked (SPEC 7).

    Arrays are copied and made read-only. Unless ``error`` is set, every array must be finite,
    ``t`` strictly increasing with at least 2 samples, and ``t_open_start <= t_open_end``. A series
    with ``error`` set (a diverged or NaN simulation, SPEC 6) is taken as it is: its metrics are
    undefined and :func:`analyse` reports the error.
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
    """Parameters of the SPEC 7 classification and metrics, in radians.

    A cone is the largest angle between an axis and the vertical that still counts as "along
    the vertical".
    """

    upright: float = math.radians(30.0)  # rad, success cone of the dorsal axis
    side: float = math.radians(30.0)  # rad, cone of the lateral axis for "on its side"
    parallel: float = math.radians(2.0)  # rad, |fore-aft elevation| that counts as horizontal
    through_upright: float = math.radians(30.0)  # rad, dorsal cone that counts as passing upright
    theta_rise: float = 0.0  # rad, theta_body that ends the rise (vertical)
    theta_fall: float = math.radians(85.0)  # rad, theta_body that ends the fall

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
    """Outcome and metrics of one trial (SPEC 7). SI units; ``None`` where undefined."""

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

    @classmethod
    def errored(cls, error: str) -> TrialMetrics:
        """The metrics of an unhealthy trial: outcome ``error`` and nothing else defined."""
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
            "error": self.error,
        }


def _rotation(quat: object) -> Rotation:
    q = np.asarray(quat, dtype=float)
    if q.ndim == 1:
        q = q[None, :]
    if q.ndim != 2 or q.shape[1] != 4 or q.shape[0] == 0:
        raise InputError(f"quat must have shape (n, 4) with n >= 1, got {np.shape(quat)}")
    if not np.all(np.isfinite(q)) or np.any(np.linalg.norm(q, axis=1) < 1e-12):
        raise InputError("quat must be finite with a non-zero norm in every row")
    return orientation.rotation_from_quat(q)


def _elevation(rot: Rotation, axis: int) -> np.ndarray:
    """Elevation (rad) of body axis ``axis`` (0 x, 1 y, 2 z) above the ground, shape (n,).

    :func:`selfright.geometry.orientation.axis_elevation` of the rotations' matrices.
    """
    return orientation.axis_elevation(rot.as_matrix().reshape(-1, 3, 3), axis)


def theta_body(quat: object) -> np.ndarray:
    """Body pitch theta_body = asin(z_B . Z) (SPEC 1), in rad.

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
    """Heading (SPEC 1): azimuth of the body x axis projected onto the ground, in rad.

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
    """The outcome of a trial from its final posture (SPEC 7).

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
    rot = _rotation(quat)
    m = rot.as_matrix().reshape(-1, 3, 3)
    dorsal_up = m[:, 2, 2]
    if dorsal_up[-1] >= math.cos(thresholds.upright):
        return "success"
    if abs(m[-1, 2, 1]) >= math.cos(thresholds.side):
        passed = bool(np.any(dorsal_up >= math.cos(thresholds.through_upright)))
        return "over_righting" if passed else "under_righting"
    return "failure"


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


def _rotation_at(t: np.ndarray, rot: Rotation, times: object) -> Rotation:
    """Orientations at ``times`` (clipped to the series), slerped between bracketing samples."""
    tq = np.clip(np.atleast_1d(np.asarray(times, dtype=float)), t[0], t[-1])
    i = np.clip(np.searchsorted(t, tq, side="right") - 1, 0, len(t) - 2)
    frac = (tq - t[i]) / (t[i + 1] - t[i])
    a = rot[i]
    return a * Rotation.from_rotvec((a.inv() * rot[i + 1]).as_rotvec() * frac[:, None])


def _parallel_instant(t: np.ndarray, rot: Rotation, t_from: float, tol: float) -> float | None:
    """First time >= t_from when |fore-aft elevation| <= tol, or None.

    The elevation is interpolated linearly between samples, so a sign change between two
    samples that both lie outside the band still counts: the axis crossed horizontal.
    """
    if t_from > t[-1]:
        return None
    keep = t > t_from
    ts = np.concatenate([[t_from], t[keep]])
    start = _rotation_at(t, rot, t_from)
    e = _elevation(Rotation.concatenate([start, rot[keep]]) if keep.any() else start, 0)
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


def analyse(
    series: PoseSeries, thresholds: Thresholds = Thresholds(), *, omega_window: float = 0.0
) -> TrialMetrics:
    """Outcome and metrics of one trial (SPEC 7).

    Definitions (``t0 = series.t_open_start``):

    * **outcome**, **p_right**: :func:`classify_outcome` and :data:`P_RIGHT`.
    * **t_vertical**: the first time at or after t0 when theta_body rises to
      ``thresholds.theta_rise`` (0, vertical), linearly interpolated between the samples that
      bracket it. A body already at or beyond vertical at t0 has no rise.
    * **t_rise** = t_vertical - t0; **t_fall**: from t_vertical to the first rise of theta_body to
      ``thresholds.theta_fall`` (85 deg); **t_right** = t_rise + t_fall. They are defined only
      for a ``success`` (SPEC 7: undefined for trials that do not right), and each only if its
      crossings exist.
    * **omega_body_vertical**: d theta_body / dt at t_vertical, defined whenever t_vertical is.
      With ``omega_window = 0`` (default) the derivative is taken at the samples by second-order
      finite differences (``numpy.gradient``, which handles uneven spacing) and interpolated
      linearly to t_vertical: exact for a quadratic signal and suited to simulated data. Noisy
      tracked data amplify noise in a finite difference; ``omega_window > 0`` instead fits a
      quadratic by least squares to the samples within ``omega_window`` (s) of t_vertical and
      takes its slope there (the finite difference is used if fewer than 4 samples fall in it).
    * **beta**: |heading(t*) - heading(t0)| wrapped to [0, pi], where t* is the first instant at
      or after t_vertical at which the fore-aft axis lies within ``thresholds.parallel`` of
      horizontal. The fore-aft elevation is interpolated linearly between samples, so an axis
      that crosses horizontal between two frames that both lie outside the band still counts,
      as does one that settles into the band without crossing. The poses at t0 and t* are
      slerped between samples. Defined whenever both instants exist and both headings are
      defined, for any outcome; which outcomes to average is the experiment's choice. A pitch
      over the head gives pi, a roll onto the side and over gives 0 (SPEC 5a).
    * **mean_power**: time mean of max(power, 0) over [t0, t_open_end] clipped to the series,
      by the trapezoid rule; negative power (the load driving the servo) is taken as zero, as a
      servo does not recover energy. Needs ``power`` and an opening of positive length.
    * **peak_com_height**: the largest CoM Z from t0 on (the settle before the opening is not
      part of the trial). Needs ``com``.
    * **kinetic_injected**: the peak kinetic energy from t0 to t_vertical, or to t_open_end if
      the body never passes vertical: the energy that the opening injects against the landscape
      barrier, before gravity starts to feed the fall. Needs ``kinetic``.
    * **theta_body_final**: theta_body of the last sample; **theta_body_start**: at t0.

    Parameters
    ----------
    series : PoseSeries
        The trial. If ``series.error`` is set, every metric is None and the outcome is ``error``.
    thresholds : Thresholds
        SPEC 7 parameters (rad).
    omega_window : float
        Half-width (s) of the least-squares window for omega_body_vertical; 0 for finite
        differences.

    Returns
    -------
    TrialMetrics
    """
    omega_window = check_range("omega_window", omega_window, 0.0, None, unit="s")
    if series.error is not None:
        return TrialMetrics.errored(series.error)
    t = series.t
    rot = series.rotation
    theta = _elevation(rot, 2)
    t0 = series.t_open_start
    outcome = classify_outcome(series.quat, thresholds)

    t_vert = _first_rise(t, theta, thresholds.theta_rise, t0)
    t_top = None if t_vert is None else _first_rise(t, theta, thresholds.theta_fall, t_vert)
    t_rise = t_fall = t_right = None
    if outcome == "success" and t_vert is not None:
        t_rise = t_vert - t0
        if t_top is not None:
            t_fall = t_top - t_vert
            t_right = t_rise + t_fall

    omega = None
    if t_vert is not None:
        near = np.abs(t - t_vert) <= omega_window
        if near.sum() >= 4:
            omega = float(np.polyfit(t[near] - t_vert, theta[near], 2)[1])
        else:
            dtheta = np.gradient(theta, t, edge_order=2 if t.size >= 3 else 1)
            omega = float(np.interp(t_vert, t, dtheta))

    beta = None
    t_start = min(max(t0, float(t[0])), float(t[-1]))
    if t_vert is not None:
        t_par = _parallel_instant(t, rot, t_vert, thresholds.parallel)
        if t_par is not None:
            h0, h1 = _heading_of(_rotation_at(t, rot, [t_start, t_par]))
            if np.isfinite(h0) and np.isfinite(h1):
                beta = _wrap_abs(float(h1 - h0))

    a, b = t_start, min(series.t_open_end, float(t[-1]))
    mean_power = None
    if series.power is not None and b > a:
        tw, pw = _window(t, np.maximum(series.power, 0.0), a, b)
        mean_power = float(np.trapezoid(pw, tw) / (b - a))

    peak = None
    if series.com is not None:
        _, zw = _window(t, series.com[:, 2], t_start, float(t[-1]))
        peak = float(np.max(zw))

    kinetic = None
    if series.kinetic is not None:
        end = t_vert if t_vert is not None else min(max(series.t_open_end, t_start), float(t[-1]))
        _, kw = _window(t, series.kinetic, t_start, end)
        kinetic = float(np.max(kw))

    return TrialMetrics(
        outcome=outcome,
        p_right=P_RIGHT[outcome],
        t_rise=t_rise,
        t_fall=t_fall,
        t_right=t_right,
        beta=beta,
        omega_body_vertical=omega,
        mean_power=mean_power,
        theta_body_final=float(theta[-1]),
        peak_com_height=peak,
        error=None,
        kinetic_injected=kinetic,
        theta_body_start=float(np.interp(t_start, t, theta)),
        t_vertical=t_vert,
    )


def resample(series: PoseSeries, fps: float) -> PoseSeries:
    """The series sampled uniformly at ``fps`` frames/s from its first sample (SPEC 7).

    Orientations are slerped; position, CoM, energies and power are interpolated linearly. The
    frames are ``t[0] + k / fps`` for every k with the time not past ``t[-1]``; at least two frames
    must result. Use it to write virtual markers at a camera's frame rate (SPEC 6: 100 frames/s).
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

    def lin(y: np.ndarray | None) -> np.ndarray | None:
        if y is None:
            return None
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
        com=lin(series.com),
        kinetic=lin(series.kinetic),
        potential=lin(series.potential),
        power=lin(series.power),
    )
