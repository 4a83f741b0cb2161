"""Wing-opening commands (docs/simulation.md): trapezoidal speed profiles and the asymmetric rule.

A wing opens from 0 to ``theta`` in the actuation time ``T = theta / omega``, so that its
average speed is the commanded ``omega``. Its speed ramps up linearly, cruises at
``omega_peak`` and ramps down linearly; the two ramps together take ``ramp_fraction * T``
(10% by default, each ramp half of it). The wing then holds ``theta``; it never folds back.

.. math::

    t_a = \\tfrac{1}{2} f T, \\qquad \\omega_{peak} = \\frac{\\omega}{1 - f/2}

All functions are pure functions of time arrays; angles in rad, speeds in rad/s, times in s.
"""

from __future__ import annotations

import math

import numpy as np

from selfright.errors import InputError, check_finite, check_range

# (125 pi) / 180, not 125 * DEG, which differs in the last bit: the stored trials' value.
OMEGA_ASYMMETRIC = 125.0 * math.pi / 180.0
"""Speed of the wing with the larger opening in asymmetric trials (rad/s), docs/simulation.md."""

RAMP_FRACTION = 0.1
"""Fraction of the actuation time spent accelerating plus decelerating (docs/simulation.md)."""


def _check_profile(theta: float, omega: float, ramp_fraction: float) -> tuple[float, float, float]:
    theta = check_range("theta", theta, 0.0, None, unit="rad")
    omega = check_range("omega", omega, 0.0, None, lo_open=theta > 0.0, unit="rad/s")
    f = check_range("ramp_fraction", ramp_fraction, 0.0, 1.0, unit="")
    return theta, omega, f


def trapezoid_timing(
    theta: float, omega: float, ramp_fraction: float = RAMP_FRACTION
) -> tuple[float, float, float]:
    """Actuation time ``T`` (s), ramp time ``t_a`` (s) and cruise speed ``omega_peak`` (rad/s)
    of a trapezoidal opening (module docstring); the inputs are not checked.

    Parameters
    ----------
    theta : float
        Target opening (rad), > 0.
    omega : float
        Average opening speed (rad/s), > 0.
    ramp_fraction : float
        Share of ``T`` spent in the two ramps, in [0, 1].
    """
    T = theta / omega
    return T, 0.5 * ramp_fraction * T, omega / (1.0 - 0.5 * ramp_fraction)


def actuation_time(theta: float, omega: float) -> float:
    """Time (s) to open by ``theta`` (rad) at the average speed ``omega`` (rad/s): theta/omega.

    Parameters
    ----------
    theta : float
        Target opening (rad), >= 0; 0 gives 0 s.
    omega : float
        Average opening speed (rad/s), > 0 (any value >= 0 when ``theta`` is 0).
    """
    theta, omega, _ = _check_profile(theta, omega, RAMP_FRACTION)
    return 0.0 if theta == 0.0 else theta / omega


def opening_angle(
    t: np.ndarray,
    theta: float,
    omega: float,
    *,
    t_start: float = 0.0,
    ramp_fraction: float = RAMP_FRACTION,
) -> np.ndarray:
    """Commanded wing angle (rad) at times ``t`` (s) of a trapezoidal opening.

    Parameters
    ----------
    t : array_like, shape (n,)
        Times (s).
    theta : float
        Target opening (rad), >= 0.
    omega : float
        Average opening speed (rad/s), > 0 (any value >= 0 when ``theta`` is 0).
    t_start : float
        Time at which the opening starts (s).
    ramp_fraction : float
        Share of the actuation time spent in the two ramps, in [0, 1].

    Returns
    -------
    ndarray, shape (n,)
        0 before ``t_start``, ``theta`` after ``t_start + theta / omega``.
    """
    theta, omega, f = _check_profile(theta, omega, ramp_fraction)
    t_start = check_finite("t_start", t_start, "s")
    tau = np.asarray(t, dtype=float) - t_start
    if theta == 0.0:
        return np.zeros_like(tau)
    T, ta, v = trapezoid_timing(theta, omega, f)
    # Each phase's expression at every time, then chosen element by element: the same
    # numbers as evaluating each phase on its own times, without the masked copies (the
    # values of a phase outside its own times, which may overflow, are dropped).
    out = v * (tau - ta) + (0.5 * v * ta)
    if ta > 0.0:
        acc = v / ta
        with np.errstate(over="ignore", invalid="ignore"):
            out = np.where(tau < ta, 0.5 * acc * tau**2, out)
            out = np.where(tau > T - ta, theta - 0.5 * acc * (T - tau) ** 2, out)
    out = np.where(tau <= 0.0, 0.0, out)
    return np.where(tau >= T, theta, out)


def opening_speed(
    t: np.ndarray,
    theta: float,
    omega: float,
    *,
    t_start: float = 0.0,
    ramp_fraction: float = RAMP_FRACTION,
) -> np.ndarray:
    """Commanded wing speed (rad/s) at times ``t`` (s): the derivative of :func:`opening_angle`.

    Parameters
    ----------
    t : array_like, shape (n,)
        Times (s).
    theta, omega, t_start, ramp_fraction
        The opening, as for :func:`opening_angle`.

    Returns
    -------
    ndarray, shape (n,)
    """
    theta, omega, f = _check_profile(theta, omega, ramp_fraction)
    t_start = check_finite("t_start", t_start, "s")
    tau = np.asarray(t, dtype=float) - t_start
    if theta == 0.0:
        return np.zeros_like(tau)
    T, ta, v = trapezoid_timing(theta, omega, f)
    out = np.full_like(tau, v)
    if ta > 0.0:
        up = tau < ta
        out[up] = v * tau[up] / ta
        down = tau > T - ta
        out[down] = v * (T - tau[down]) / ta
    out[(tau <= 0.0) | (tau >= T)] = 0.0
    return out


def asymmetric_speeds(
    theta_left: float, theta_right: float, omega_max: float = OMEGA_ASYMMETRIC
) -> tuple[float, float]:
    """Opening speeds (rad/s) so that both wings start and stop together (docs/simulation.md).

    The wing with the larger opening moves at ``omega_max``; the other at
    ``omega_max * theta_small / theta_large``, so that theta_L / omega_L = theta_R / omega_R.

    Parameters
    ----------
    theta_left, theta_right : float
        Openings of the two wings (rad), each >= 0, not both 0.
    omega_max : float
        Speed of the wing with the larger opening (rad/s), > 0.

    Returns
    -------
    (omega_left, omega_right) : tuple of float
        A wing that does not open (theta = 0) gets speed 0.
    """
    tl = check_range("theta_left", theta_left, 0.0, None, unit="rad")
    tr = check_range("theta_right", theta_right, 0.0, None, unit="rad")
    w = check_range("omega_max", omega_max, 0.0, None, lo_open=True, unit="rad/s")
    big = max(tl, tr)
    if big == 0.0:
        raise InputError("theta_left and theta_right must not both be 0 rad for an opening")
    return w * (tl / big), w * (tr / big)
