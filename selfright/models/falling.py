"""The reduced-order falling-phase model and the power that opening needs (docs/falling.md).

During the falling phase the robot is a rigid body pitching in the sagittal plane about a fixed
pivot at the front edge of the wings (Li, Kessens, Fearing & Full 2017, Fig. 7),

.. math::

    \\dot\\omega = k \\sin\\theta, \\qquad k = \\frac{m g L_{pivot}}{I_{pitch} + m L_{pivot}^2},

with theta measured from vertical (0) toward upright (90 deg): the planar theta_body itself on
[0, 90] deg (:func:`selfright.geometry.orientation.falling_angle_from_theta_body`, and
docs/conventions.md). The falling time t_fall runs from (theta0, omega0) to theta = 90 deg, by
forward Euler (the study's method), an adaptive Runge-Kutta integrator or the exact quadrature
of the energy integral. Starts that never reach 90 deg are recognised from the energy before
any stepping. :func:`opening_power` estimates the power that a symmetric opening needs.
"""

from __future__ import annotations

import math
from collections.abc import Callable, Sequence
from dataclasses import dataclass

import numpy as np
from scipy.integrate import quad, solve_ivp
from scipy.optimize import brentq

from selfright.errors import (
    InputError,
    check_choice,
    check_finite,
    check_finite_array,
    check_positive_int,
    check_range,
)
from selfright.geometry.morphology import G, Morphology
from selfright.geometry.shape import wing_mass_properties, wing_pose, wing_roll_rate
from selfright.models.opening import RAMP_FRACTION, trapezoid_timing

METHODS = ("euler", "accurate", "exact")
"""The integrators of the falling model (docs/falling.md)."""

HALF_PI = math.pi / 2.0
EULER_MAX_STEPS = 5_000_000
"""Forward Euler refuses time steps that would need more steps than this."""
CURVE_MAX_POINTS = 100_000
"""Most falls of one :func:`fall_time_curve` or :func:`fall_time_family` (docs/inputs.md): about
3 s exact, 2 minutes accurate."""
CURVE_MAX_EULER_STEPS = 10 * EULER_MAX_STEPS
"""Most Euler steps of all the falls of one curve or family together, about 5 s
(docs/inputs.md)."""
OMEGA_WING_MAX = 100.0
"""Largest opening speed (rad/s, about 5730 deg/s) of :func:`opening_power`, as of a simulated
trial (docs/inputs.md)."""


@dataclass(frozen=True)
class FallingModel:
    """The inverted-pendulum falling model of a robot (docs/falling.md).

    Attributes
    ----------
    m : float
        Total mass (kg).
    L_pivot : float
        Distance from the CoM to the pivot (m).
    I_pitch : float
        Pitch inertia about the CoM (kg m^2).
    """

    m: float
    L_pivot: float
    I_pitch: float

    def __post_init__(self) -> None:
        check_range("m", self.m, 0.0, None, lo_open=True, unit="kg")
        check_range("L_pivot", self.L_pivot, 0.0, None, lo_open=True, unit="m")
        check_range("I_pitch", self.I_pitch, 0.0, None, lo_open=True, unit="kg m^2")

    @property
    def k(self) -> float:
        """``m g L_pivot / (I_pitch + m L_pivot^2)`` (1/s^2)."""
        return self.m * G * self.L_pivot / (self.I_pitch + self.m * self.L_pivot**2)


def falling_model(m: Morphology) -> FallingModel:
    """The falling model of morphology ``m``; it needs ``L_pivot`` and ``I_pitch``.

    Parameters
    ----------
    m : Morphology
        Its ``m_total``, ``L_pivot`` and ``I_pitch`` give the model; :class:`InputError` when
        either of the last two is None.
    """
    if m.L_pivot is None or m.I_pitch is None:
        raise InputError(
            f"morphology {m.name!r} has no L_pivot/I_pitch, which the falling model needs "
            "(give L_pivot_m and I_pitch_kg_m2 in a morphology file)"
        )
    return FallingModel(m=m.m_total, L_pivot=m.L_pivot, I_pitch=m.I_pitch)


@dataclass(frozen=True)
class FallResult:
    """One falling time (docs/falling.md).

    Attributes
    ----------
    t_fall : float
        Time from (theta0, omega0) to theta = 90 deg (s); inf when it never gets there.
    theta0 : float
        Initial angle from vertical (rad).
    omega0 : float
        Initial angular speed (rad/s).
    method : str
        "euler", "accurate" or "exact".
    dt : float or None
        Euler time step (s); None for the other methods.
    k : float
        Model constant (1/s^2).
    explanation : str
        Why it never falls ("" when it falls).
    """

    t_fall: float
    theta0: float
    omega0: float
    method: str
    dt: float | None
    k: float
    explanation: str = ""

    @property
    def falls(self) -> bool:
        """Whether the body reaches 90 deg."""
        return math.isfinite(self.t_fall)


def _check_state(theta0: float, omega0: float) -> tuple[float, float]:
    theta0 = check_range("theta0", theta0, 0.0, HALF_PI, unit="rad")
    omega0 = check_range("omega0", omega0, -1e3, 1e3, unit="rad/s")
    return theta0, omega0


def _start(
    model: FallingModel, theta0: float, omega0: float, method: str, dt: float | None = None
) -> tuple[float, float, FallResult | None]:
    """Checked (theta0, omega0), and the result when no integration is needed: an infinite
    time with its explanation when the body never reaches 90 deg, 0 when it starts there."""
    theta0, omega0 = _check_state(theta0, omega0)
    k = model.k
    why = _never_falls(k, theta0, omega0)
    if why:
        return theta0, omega0, FallResult(math.inf, theta0, omega0, method, dt, k, why)
    if theta0 >= HALF_PI:
        return theta0, omega0, FallResult(0.0, theta0, omega0, method, dt, k)
    return theta0, omega0, None


def _never_falls(k: float, theta0: float, omega0: float) -> str:
    """Why (theta0, omega0) never reaches 90 deg, or "" when it does (from the energy)."""
    if theta0 >= HALF_PI:
        return ""
    if theta0 == 0.0 and omega0 == 0.0:
        return (
            "theta0 = 0 and omega0 = 0 is the unstable equilibrium (vertical, at rest): "
            "the body never falls"
        )
    if omega0 >= 0.0:
        return ""
    omega_back = math.sqrt(4.0 * k) * math.sin(theta0 / 2.0)  # sqrt(2k(1 - cos theta0))
    if -omega0 >= omega_back:
        return (
            f"omega0 = {omega0:g} rad/s carries the body back past vertical (it turns "
            f"before vertical only for |omega0| < {omega_back:.6g} rad/s): it falls "
            "backward and never reaches 90 deg"
        )
    return ""


def _arc_ratio(arc: Callable[[float], float], a: float, b: float) -> float:
    """``asinh(a / b)`` or ``acosh(a / b)`` (``arc``), in logarithms when a / b is huge."""
    if a == 0.0:
        return 0.0
    if a < 1e150 * b:
        return arc(a / b)
    return math.log(2.0) + math.log(a) - math.log(b)  # both arcs tend to ln(2 y)


def _sweep_time(k: float, root_energy: float, above: bool, w_a: float, w_b: float) -> float:
    """(1 / sqrt k) * integral of dw / sqrt(1 - x(w)^2) over [w_a, w_b] (see fall_time_exact).

    ``root_energy`` is sqrt|E| (rad/s); ``above`` tells whether E > 0.
    """
    if w_b <= w_a:
        return 0.0
    # x = scale sinh(w) above the separatrix, scale cosh(w) below, scale = sqrt|E| / (2 sqrt k),
    # written with exponentials so that large w cannot overflow.
    log_half_scale = math.log(root_energy) - math.log(4.0 * math.sqrt(k))
    sign = 1.0 if above else -1.0

    def integrand(w: float) -> float:
        x = math.exp(w + log_half_scale) - sign * math.exp(-w + log_half_scale)
        return 1.0 / math.sqrt(1.0 - x * x)

    val, _ = quad(integrand, w_a, w_b, epsabs=1e-14, epsrel=1e-13, limit=400)
    return val / math.sqrt(k)


def fall_time_exact(model: FallingModel, theta0: float, omega0: float) -> FallResult:
    """t_fall from the exact quadrature of the energy integral (docs/falling.md).

    With ``x = sin(theta / 2)`` the energy integral reads ``omega^2 = E + 4 k x^2``,
    ``E = omega0^2 - 4 k sin^2(theta0 / 2)``, and
    ``t = 2 integral dx / (sqrt(1 - x^2) sqrt(E + 4 k x^2))`` from ``x0 = sin(theta0 / 2)`` to
    ``sin 45 deg``. The substitution ``x = sqrt(E) / (2 sqrt k) sinh w`` (E > 0) or
    ``x = sqrt(-E) / (2 sqrt k) cosh w`` (E < 0; w = 0 is the turning point) turns it into
    ``(1 / sqrt k) integral dw / sqrt(1 - x^2)``, whose integrand is smooth and bounded by
    sqrt 2: the 1/sqrt singularity of a start from rest and the logarithmic growth near the
    separatrix become a finite, longer range of w. On the separatrix (E = 0),
    ``t = (1 / sqrt k) [ln(x / (1 + sqrt(1 - x^2)))]`` between the two ends.

    Parameters
    ----------
    model : FallingModel
        The pendulum.
    theta0 : float
        Initial angle from vertical (rad), in [0, pi/2].
    omega0 : float
        Initial angular speed (rad/s), in [-1000, 1000]; positive toward upright.
    """
    theta0, omega0, done = _start(model, theta0, omega0, "exact")
    if done is not None:
        return done
    k = model.k
    x0, x1 = math.sin(theta0 / 2.0), math.sin(math.pi / 4.0)
    speed, gap = abs(omega0), 2.0 * math.sqrt(k) * x0  # E = speed^2 - gap^2
    # sqrt|E| as a product, so that omega0^2 cannot underflow or cancel.
    root_energy = math.sqrt(abs(speed - gap)) * math.sqrt(speed + gap)
    top = 2.0 * math.sqrt(k) * x1  # speed gained from vertical to 90 deg, 2 sqrt(k) x1
    if speed == gap:

        def primitive(x: float) -> float:
            return math.log(x / (1.0 + math.sqrt(1.0 - x * x)))

        t = (primitive(x1) - primitive(x0)) / math.sqrt(k)
    elif speed > gap:  # sinh w = 2 sqrt(k) x / sqrt(E)
        t = _sweep_time(
            k,
            root_energy,
            True,
            _arc_ratio(math.asinh, gap, root_energy),
            _arc_ratio(math.asinh, top, root_energy),
        )
    else:  # cosh w = 2 sqrt(k) x / sqrt(-E); sinh w0 = speed / sqrt(-E) avoids acosh near 1
        w0 = _arc_ratio(math.asinh, speed, root_energy)
        w1 = _arc_ratio(math.acosh, top, root_energy)
        if omega0 >= 0.0:
            t = _sweep_time(k, root_energy, False, w0, w1)
        else:  # back up to the turning point first, then all the way down
            t = _sweep_time(k, root_energy, False, 0.0, w0) + _sweep_time(
                k, root_energy, False, 0.0, w1
            )
    return FallResult(t, theta0, omega0, "exact", None, k)


@dataclass(frozen=True)
class _Crossing:
    """A terminal event of ``solve_ivp``: theta crossing ``level`` (rad) in ``direction``."""

    level: float
    direction: float  # +1 rising, -1 falling
    terminal: bool = True

    def __call__(self, _t: float, y: np.ndarray) -> float:
        return float(y[0] - self.level)


def fall_time_accurate(model: FallingModel, theta0: float, omega0: float) -> FallResult:
    """t_fall from an adaptive 8th-order Runge-Kutta integration with a terminal event at 90 deg.

    DOP853 with rtol = 1e-12 and an absolute tolerance of 1e-12 times the size of the start
    (theta0 or omega0 / sqrt(k), at most 1).

    Parameters
    ----------
    model : FallingModel
        The pendulum.
    theta0, omega0 : float
        Initial state as for :func:`fall_time_exact`; ``theta0`` or ``omega0 / sqrt(k)``
        must be >= 1e-250.
    """
    theta0, omega0, done = _start(model, theta0, omega0, "accurate")
    if done is not None:
        return done
    k = model.k

    def rhs(_t: float, y: np.ndarray) -> list[float]:
        return [y[1], k * math.sin(y[0])]

    upright, backward = _Crossing(HALF_PI, 1.0), _Crossing(0.0, -1.0)
    # The absolute tolerance follows the size of the start, so that a start a hair from the
    # unstable equilibrium is still resolved relative to itself.
    size = max(theta0, abs(omega0) / math.sqrt(k))
    if size < 1e-250:
        raise InputError(
            "theta0 and omega0 / sqrt(k) must be >= 1e-250 for the accurate "
            "integrator (closer to the equilibrium use method 'exact')"
        )
    atol = [1e-12 * min(size, 1.0), 1e-12 * min(size, 1.0) * math.sqrt(k)]
    # t_fall grows like ln(1 / size) / sqrt(k) near the equilibrium; ln(1e250) < 600.
    horizon = 1000.0 / math.sqrt(k)
    sol = solve_ivp(
        rhs,
        (0.0, horizon),
        [theta0, omega0],
        method="DOP853",
        rtol=1e-12,
        atol=atol,
        events=(upright, backward),
    )
    if sol.t_events[0].size:
        return FallResult(float(sol.t_events[0][0]), theta0, omega0, "accurate", None, k)
    why = (
        "the trajectory fell back past vertical"
        if sol.t_events[1].size
        else f"it did not reach 90 deg within {horizon:.3g} s"
    )
    return FallResult(math.inf, theta0, omega0, "accurate", None, k, why)


def fall_time_euler(
    model: FallingModel, theta0: float, omega0: float, dt: float = 1e-4
) -> FallResult:
    """t_fall by forward Euler with time step ``dt`` (s), as the study integrated (Fig. 7).

    ``theta += omega dt; omega += k sin(theta_old) dt``; the crossing of 90 deg is
    interpolated linearly within the last step. First-order accurate in ``dt``.

    Parameters
    ----------
    model : FallingModel
        The pendulum.
    theta0, omega0 : float
        Initial state as for :func:`fall_time_exact`.
    dt : float
        Time step (s), in (0, 0.1], and large enough for at most :data:`EULER_MAX_STEPS`
        steps.
    """
    theta0, omega0 = _check_state(theta0, omega0)
    dt = check_range("dt", dt, 0.0, 0.1, lo_open=True, unit="s")
    theta0, omega0, done = _start(model, theta0, omega0, "euler", dt)
    if done is not None:
        return done
    k = model.k
    estimate = fall_time_exact(model, theta0, omega0).t_fall
    if estimate / dt > EULER_MAX_STEPS:
        raise InputError(
            f"dt must be >= {estimate / EULER_MAX_STEPS:.3g} s for this fall "
            f"(at most {EULER_MAX_STEPS} Euler steps), got {dt:g}"
        )
    theta, omega, t = theta0, omega0, 0.0
    sin = math.sin
    for _ in range(2 * EULER_MAX_STEPS):
        new_theta = theta + omega * dt
        if new_theta >= HALF_PI:
            t += dt * (HALF_PI - theta) / (new_theta - theta)
            return FallResult(t, theta0, omega0, "euler", dt, k)
        omega += k * sin(theta) * dt
        theta = new_theta
        t += dt
        if theta < 0.0 and omega <= 0.0:
            return FallResult(
                math.inf,
                theta0,
                omega0,
                "euler",
                dt,
                k,
                "the Euler trajectory fell back past vertical",
            )
    return FallResult(
        math.inf,
        theta0,
        omega0,
        "euler",
        dt,
        k,
        f"it did not reach 90 deg within {2 * EULER_MAX_STEPS} Euler steps",
    )


def fall_time(
    model: FallingModel,
    theta0: float = 0.0,
    omega0: float = 1.0,
    *,
    method: str = "exact",
    dt: float = 1e-4,
) -> FallResult:
    """t_fall from (theta0 (rad), omega0 (rad/s)) by ``method`` (one of :data:`METHODS`).

    Parameters
    ----------
    model : FallingModel
        The pendulum.
    theta0, omega0 : float
        Initial state as for :func:`fall_time_exact`.
    method : {"exact", "accurate", "euler"}
        :func:`fall_time_exact`, :func:`fall_time_accurate` or :func:`fall_time_euler`.
    dt : float
        Euler time step (s); the other methods ignore it.
    """
    check_choice("method", method, METHODS)
    if method == "euler":
        return fall_time_euler(model, theta0, omega0, dt)
    if method == "accurate":
        return fall_time_accurate(model, theta0, omega0)
    return fall_time_exact(model, theta0, omega0)


def omega0_for_fall_time(
    model: FallingModel, t_fall: float, theta0: float = 0.0, omega_max: float = 100.0
) -> float:
    """The initial speed omega0 >= 0 (rad/s) whose exact t_fall from ``theta0`` is ``t_fall``.

    The inverse of the falling model by root finding (brentq) on the exact quadrature, which falls
    monotonically with omega0. Reachable times lie between t_fall(omega_max) and
    t_fall(0) (the fall from rest at theta0, unbounded at theta0 = 0).

    Parameters
    ----------
    model : FallingModel
        The pendulum.
    t_fall : float
        Target falling time (s), > 0 and within the reachable range.
    theta0 : float
        Initial angle from vertical (rad), in [0, pi/2).
    omega_max : float
        Upper end of the search (rad/s), in (0, 1000].
    """
    t_fall = check_range("t_fall", t_fall, 0.0, None, lo_open=True, unit="s")
    theta0, _ = _check_state(theta0, 0.0)
    omega_max = check_range("omega_max", omega_max, 0.0, 1e3, lo_open=True, unit="rad/s")
    if theta0 >= HALF_PI:
        raise InputError("theta0 must be < 90 deg for the inverse (at 90 deg t_fall is 0)")
    t_fast = fall_time_exact(model, theta0, omega_max).t_fall
    if t_fall <= t_fast:
        raise InputError(
            f"t_fall must be > {t_fast:.6g} s (reached at omega0 = "
            f"{omega_max:g} rad/s), got {t_fall:g}"
        )
    t_rest = fall_time_exact(model, theta0, 0.0).t_fall
    if t_fall >= t_rest:
        raise InputError(
            f"t_fall must be < {t_rest:.6g} s (the fall from rest at theta0 = "
            f"{math.degrees(theta0):g} deg), got {t_fall:g}"
        )
    lo = 0.0
    if not math.isfinite(t_rest):
        # Bracket from above: t_fall grows without bound as omega0 -> 0.
        lo = omega_max
        while fall_time_exact(model, theta0, lo).t_fall < t_fall:
            lo /= 10.0
            if lo < 1e-200:
                t_slow = fall_time_exact(model, theta0, 1e-200).t_fall
                raise InputError(
                    f"t_fall must be < {t_slow:.6g} s (reached at omega0 = "
                    f"1e-200 rad/s), got {t_fall:g}"
                )
    return brentq(
        lambda w: fall_time_exact(model, theta0, w).t_fall - t_fall,
        lo,
        omega_max,
        xtol=1e-14,
        rtol=1e-13,
        maxiter=200,
    )


@dataclass(frozen=True)
class FallCurve:
    """t_fall against omega0 at one theta0 (the study's Figs. 7b-c).

    Attributes
    ----------
    theta0 : float
        Initial angle from vertical (rad).
    omega0 : ndarray, shape (n,)
        Initial angular speeds (rad/s).
    t_fall : ndarray, shape (n,)
        Falling time of each (s); inf where it never falls.
    method : str
        The integrator, one of :data:`METHODS`.
    dt : float or None
        Euler time step (s); None for the other methods.
    """

    theta0: float
    omega0: np.ndarray
    t_fall: np.ndarray
    method: str
    dt: float | None = None


def fall_time_curve(
    model: FallingModel,
    omega0: Sequence[float] | np.ndarray,
    theta0: float = 0.0,
    *,
    method: str = "exact",
    dt: float = 1e-4,
) -> FallCurve:
    """t_fall at each omega0 (rad/s, shape (n,)) from ``theta0`` (rad) by ``method``.

    At most :data:`CURVE_MAX_POINTS` falls, and with Euler at most
    :data:`CURVE_MAX_EULER_STEPS` steps in all.

    Parameters
    ----------
    model : FallingModel
        The pendulum.
    omega0 : sequence of float or ndarray, shape (n,)
        Initial angular speeds (rad/s), each in [-1000, 1000].
    theta0 : float
        Initial angle from vertical (rad), in [0, pi/2].
    method : {"exact", "accurate", "euler"}
        The integrator, as for :func:`fall_time`.
    dt : float
        Euler time step (s), in (0, 0.1]; the other methods ignore it.
    """
    w = np.atleast_1d(check_finite_array("omega0", omega0, "rad/s"))
    _check_curve_size(model, w, np.atleast_1d(float(check_finite("theta0", theta0))), method, dt)
    t = np.array([fall_time(model, theta0, float(x), method=method, dt=dt).t_fall for x in w])
    return FallCurve(
        theta0=float(theta0),
        omega0=w,
        t_fall=t,
        method=method,
        dt=dt if method == "euler" else None,
    )


def fall_time_family(
    model: FallingModel,
    omega0: Sequence[float] | np.ndarray,
    theta0: Sequence[float] | np.ndarray,
    *,
    method: str = "exact",
    dt: float = 1e-4,
) -> list[FallCurve]:
    """One :class:`FallCurve` per theta0 (rad), the partial passive falls of Fig. 7c.

    At most :data:`CURVE_MAX_POINTS` falls in all (and Euler steps as in
    :func:`fall_time_curve`).

    Parameters
    ----------
    model : FallingModel
        The pendulum.
    omega0 : sequence of float or ndarray, shape (n,)
        Initial angular speeds of every curve (rad/s).
    theta0 : sequence of float or ndarray, shape (n_curves,)
        Initial angle of each curve (rad), each in [0, pi/2].
    method, dt
        As for :func:`fall_time_curve`.
    """
    th = np.atleast_1d(check_finite_array("theta0", theta0, "rad"))
    w = np.atleast_1d(check_finite_array("omega0", omega0, "rad/s"))
    _check_curve_size(model, w, th, method, dt)
    return [fall_time_curve(model, omega0, float(t), method=method, dt=dt) for t in th]


def _check_curve_size(
    model: FallingModel, omega0: np.ndarray, theta0: np.ndarray, method: str, dt: float
) -> None:
    """Refuse a curve or family beyond :data:`CURVE_MAX_POINTS` falls or, with Euler, beyond
    :data:`CURVE_MAX_EULER_STEPS` steps (estimated from the exact fall times)."""
    check_choice("method", method, METHODS)
    n = omega0.size * theta0.size
    if n > CURVE_MAX_POINTS:
        raise InputError(
            f"a fall-time curve of {omega0.size} omega0 x {theta0.size} theta0 = {n} falls "
            f"exceeds the limit of {CURVE_MAX_POINTS} falls: use fewer values"
        )
    if method != "euler":
        return
    dt = check_range("dt", dt, 0.0, 0.1, lo_open=True, unit="s")
    steps = 0.0
    for th in theta0:
        for w in omega0:
            t = fall_time_exact(model, float(th), float(w)).t_fall
            steps += min(t / dt, EULER_MAX_STEPS) if math.isfinite(t) else EULER_MAX_STEPS
    if steps > CURVE_MAX_EULER_STEPS:
        raise InputError(
            f"the Euler falls of this curve need about {steps:.3g} steps of dt = {dt:g} s; "
            f"the limit is {CURVE_MAX_EULER_STEPS:.3g}: use a larger dt or fewer values"
        )


# ---------------------------------------------------------------------------------------------
# Power that opening needs (docs/falling.md)


@dataclass(frozen=True)
class OpeningPower:
    """Mechanical power estimated for a symmetric wing opening (docs/falling.md).

    Attributes
    ----------
    theta_wing : float
        Opening of each wing (rad).
    omega_wing : float
        Commanded (average) opening speed (rad/s).
    duration : float
        Opening time ``theta_wing / omega_wing`` (s).
    t_accel : float
        Duration of the acceleration ramp (s).
    omega_peak : float
        Cruise speed of the trapezoidal profile (rad/s).
    kinetic_energy : float
        Kinetic energy of both wings at the cruise speed (J).
    lift_work : float
        Work lifting the robot's CoM quasi-statically during the opening (J).
    kinetic_power : float
        ``kinetic_energy / t_accel`` (W), during the acceleration.
    lift_power : float
        ``lift_work / duration`` (W).
    mean_power : float
        ``(kinetic_energy + lift_work) / duration`` (W): mean positive power over the opening
        when the servos do not recover the wings' kinetic energy while braking.
    peak_power : float
        ``kinetic_power + lift_power`` (W).
    """

    theta_wing: float
    omega_wing: float
    duration: float
    t_accel: float
    omega_peak: float
    kinetic_energy: float
    lift_work: float
    kinetic_power: float
    lift_power: float
    mean_power: float
    peak_power: float


def wing_kinetic_energy(m: Morphology, theta: float, omega: float) -> float:
    """Kinetic energy (J) of both wings at opening angle ``theta`` (rad) and rate ``omega``.

    Each wing (a thin shell) turns about the fixed point where its roll axis meets the pitch
    axis, with angular velocity ``omega (e_y + R_y(theta) (+-k e_x))`` in the body frame
    (k = d roll / d theta, ``roll_per_pitch`` for a proportional roll); the body is held still.

    Parameters
    ----------
    m : Morphology
        The wings' shells, masses and joint.
    theta : float
        Opening angle of each wing (rad), in [0, ``m.theta_wing_max``].
    omega : float
        Opening rate of each wing (rad/s).
    """
    total = 0.0
    k = wing_roll_rate(m, theta)
    for side, sgn in (("left", 1.0), ("right", -1.0)):
        props = wing_mass_properties(m, side)
        R, t = wing_pose(m, side, theta)
        com = R @ props.com + t
        inertia = R @ props.inertia @ R.T
        pivot = np.array([m.x_hinge, sgn * m.roll_axis_y, m.z_hinge])
        d = com - pivot
        I_p = inertia + props.mass * (float(d @ d) * np.eye(3) - np.outer(d, d))
        w = omega * np.array(
            [
                sgn * k * math.cos(theta),
                1.0,
                -sgn * k * math.sin(theta),
            ]
        )
        total += 0.5 * float(w @ I_p @ w)
    return total


def opening_power(
    m: Morphology,
    theta_wing: float,
    omega_wing: float,
    *,
    ramp_fraction: float = RAMP_FRACTION,
    n_steps: int = 16,
) -> OpeningPower:
    """Mechanical power that a symmetric opening needs, from inertia and kinematics.

    Model and assumptions (docs/falling.md):

    * Kinematics: both wings open from 0 to ``theta_wing`` (rad) with the trapezoidal profile
      that the simulation commands (:mod:`selfright.models.opening`): duration
      ``T = theta / omega``, the two ramps together ``ramp_fraction * T``, cruise speed
      ``omega_peak = omega / (1 - ramp_fraction / 2)``, so the average speed is ``omega``.
    * Inertia: each wing is the morphology's thin shell (its mass properties from
      :func:`~selfright.geometry.shape.wing_mass_properties`), turning about its fixed pivot with
      the coupled roll; the body is held still, so the reaction on the body and the body's own
      motion are ignored. The kinetic energy at the end of the acceleration ramp
      (:func:`wing_kinetic_energy`) is supplied during the ramp (``t_accel = ramp_fraction T / 2``).
    * Lift: the robot starts upside down and its resting state is followed quasi-statically as
      the wings open (:func:`selfright.models.landscape.overturned_track` at ``n_steps`` + 1 wing
      angles, CoM from :func:`~selfright.geometry.shape.total_com`). Every rise of the resting CoM
      is work the servos do; drops (falling to another resting state) return nothing.
    * Dissipation (friction, servo losses) and the wings' weight moment about the hinge, which
      is part of the lift, are not counted separately.

    Parameters
    ----------
    m : Morphology
        The robot.
    theta_wing : float
        Opening of each wing (rad), in (0, ``m.theta_wing_max``].
    omega_wing : float
        Average opening speed (rad/s), in (0, :data:`OMEGA_WING_MAX`].
    ramp_fraction : float
        Both ramps' share of the opening time (-), in (0, 1).
    n_steps : int
        Steps of the quasi-static lift, in [1, 100000] (docs/inputs.md).
    """
    from selfright.models.landscape import overturned_track

    theta_wing = check_range(
        "theta_wing", theta_wing, 0.0, m.theta_wing_max, lo_open=True, unit="rad"
    )
    omega_wing = check_range(
        "omega_wing", omega_wing, 0.0, OMEGA_WING_MAX, lo_open=True, unit="rad/s"
    )
    f = check_range("ramp_fraction", ramp_fraction, 0.0, 1.0, lo_open=True, hi_open=True)
    n_steps = check_positive_int("n_steps", n_steps, lo=1, hi=100_000)
    T, t_a, w_peak = trapezoid_timing(theta_wing, omega_wing, f)
    theta_a = 0.5 * w_peak * t_a
    ke = wing_kinetic_energy(m, theta_a, w_peak)
    track = overturned_track(m, np.linspace(0.0, theta_wing, n_steps + 1))
    lift = m.m_total * G * float(np.clip(np.diff(track.z_com), 0.0, None).sum())
    return OpeningPower(
        theta_wing=theta_wing,
        omega_wing=omega_wing,
        duration=T,
        t_accel=t_a,
        omega_peak=w_peak,
        kinetic_energy=ke,
        lift_work=lift,
        kinetic_power=ke / t_a,
        lift_power=lift / T,
        mean_power=(ke + lift) / T,
        peak_power=ke / t_a + lift / T,
    )
