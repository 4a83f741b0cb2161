"""Tests of the wing-opening commands (docs/simulation.md): trapezoid closed forms and the asymmetric rule."""

import math

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from selfright.errors import InputError
from selfright.models.opening import (
    OMEGA_ASYMMETRIC,
    actuation_time,
    asymmetric_speeds,
    opening_angle,
    opening_speed,
)

thetas = st.floats(0.05, 2.0)
omegas = st.floats(0.05, 5.0)
fractions = st.floats(0.0, 1.0)


@settings(max_examples=60, deadline=None)
@given(thetas, omegas, fractions, st.floats(-1.0, 1.0))
def test_trapezoid_reaches_target_at_average_speed_and_holds(theta, omega, f, t0):
    T = theta / omega
    t = np.linspace(t0 - 0.5, t0 + 2.0 * T + 0.5, 4001)
    a = opening_angle(t, theta, omega, t_start=t0, ramp_fraction=f)
    assert np.all(a[t <= t0] == 0.0)
    assert np.all(a[t >= t0 + T + 1e-9] == theta)  # holds; never folds back
    assert np.all(np.diff(a) >= -1e-12)  # monotone opening
    assert np.all((a >= 0.0) & (a <= theta))
    # Average speed over the actuation time is the commanded speed (closed form theta / T).
    assert (
        opening_angle(np.array([t0 + T]), theta, omega, t_start=t0, ramp_fraction=f)[0] - 0.0
    ) / T == pytest.approx(omega, rel=1e-12)


@settings(max_examples=60, deadline=None)
@given(thetas, omegas, st.floats(0.02, 1.0))
def test_ramp_share_and_peak_speed(theta, omega, f):
    """Ramps take f*T in total; the cruise speed is omega / (1 - f/2); speed = d(angle)/dt."""
    T = theta / omega
    t = np.linspace(0.0, T, 20001)
    v = opening_speed(t, theta, omega, t_start=0.0, ramp_fraction=f)
    peak = omega / (1.0 - f / 2.0)
    assert v.max() == pytest.approx(peak, rel=1e-9)
    accelerating = np.mean(np.abs(v - peak) > 1e-9 * peak)
    assert accelerating == pytest.approx(f, abs=2e-3)
    # Speed integrates to the angle (trapezoid rule; the angle is piecewise quadratic).
    a = opening_angle(t, theta, omega, t_start=0.0, ramp_fraction=f)
    integral = np.concatenate([[0.0], np.cumsum(0.5 * (v[1:] + v[:-1]) * np.diff(t))])
    assert np.max(np.abs(integral - a)) < 1e-6 * theta


def test_default_ramp_is_ten_percent():
    theta, omega = math.radians(60), math.radians(50)
    T = theta / omega
    t = np.linspace(0, T, 100001)
    v = opening_speed(t, theta, omega)
    assert np.mean(v < v.max() * (1 - 1e-9)) == pytest.approx(0.10, abs=1e-3)
    assert actuation_time(theta, omega) == pytest.approx(1.2)


@settings(max_examples=60, deadline=None)
@given(st.one_of(st.just(0.0), st.floats(1e-6, 1.4)), st.one_of(st.just(0.0), st.floats(1e-6, 1.4)))
def test_asymmetric_rule(tl, tr):
    if tl == 0.0 and tr == 0.0:
        with pytest.raises(InputError):
            asymmetric_speeds(tl, tr)
        return
    wl, wr = asymmetric_speeds(tl, tr)
    assert max(wl, wr) == pytest.approx(OMEGA_ASYMMETRIC)
    assert OMEGA_ASYMMETRIC == pytest.approx(math.radians(125.0))
    # Start and stop together: theta_L / omega_L == theta_R / omega_R.
    if tl > 0 and tr > 0:
        assert tl / wl == pytest.approx(tr / wr, rel=1e-12)
    assert (wl == 0.0) == (tl == 0.0) and (wr == 0.0) == (tr == 0.0)


@pytest.mark.parametrize(
    "kwargs",
    [
        {"theta": -0.1, "omega": 1.0},
        {"theta": 1.0, "omega": 0.0},
        {"theta": 1.0, "omega": -1.0},
        {"theta": float("nan"), "omega": 1.0},
        {"theta": 1.0, "omega": float("inf")},
        {"theta": 1.0, "omega": 1.0, "ramp_fraction": 1.5},
    ],
)
def test_bad_profile_input(kwargs):
    with pytest.raises(InputError) as err:
        opening_angle(np.zeros(3), **kwargs)
    assert "\n" not in str(err.value)


def test_closed_wing_needs_no_speed():
    assert np.all(opening_angle(np.linspace(0, 1, 5), 0.0, 0.0) == 0.0)
