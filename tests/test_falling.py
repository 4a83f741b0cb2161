"""The reduced-order falling model (docs/falling.md) and the opening-power estimate."""

from __future__ import annotations

import math
import time

import numpy as np
import pytest
from hypothesis import assume, given, settings
from hypothesis import strategies as st
from scipy.special import ellipkinc

from selfright import presets
from selfright.errors import InputError
from selfright.geometry.shape import wing_pose, wing_shell_mesh
from selfright.models.falling import (
    FallingModel,
    fall_time,
    fall_time_curve,
    fall_time_euler,
    fall_time_family,
    falling_model,
    omega0_for_fall_time,
    opening_power,
    wing_kinetic_energy,
)

DEG = math.pi / 180.0


@pytest.fixture(scope="module")
def model() -> FallingModel:
    return falling_model(presets.get("robot-83g"))


def test_k_from_the_study_values(model):
    # docs/falling.md: m = 83 g, L_pivot = 0.08 m, I_pitch = 1.1e-4 kg m^2, g = 9.81 m/s^2.
    assert model.k == pytest.approx(0.083 * 9.81 * 0.08 / (1.1e-4 + 0.083 * 0.08**2), rel=1e-14)
    assert falling_model(presets.get("robot-100g")).m == pytest.approx(0.100)


def test_cockroach_has_no_falling_model():
    with pytest.raises(InputError, match="L_pivot/I_pitch"):
        falling_model(presets.get("cockroach"))


@pytest.mark.parametrize("method", ["exact", "accurate"])
def test_separatrix_closed_form(model, method):
    # omega0 = 2 sqrt(k) sin(theta0 / 2) puts the body on the separatrix of the inverted
    # pendulum: omega = 2 sqrt(k) sin(theta / 2), so
    # t = (1 / sqrt k) [ln tan(theta / 4)] from theta0 to 90 deg.
    theta0 = 0.3
    w0 = 2.0 * math.sqrt(model.k) * math.sin(theta0 / 2.0)
    expected = (math.log(math.tan(math.pi / 8.0)) - math.log(math.tan(theta0 / 4.0))) / math.sqrt(
        model.k
    )
    assert fall_time(model, theta0, w0, method=method).t_fall == pytest.approx(expected, abs=1e-9)


@pytest.mark.parametrize("omega0", [0.01, 1.0, 20.0])
def test_entire_fall_is_an_incomplete_elliptic_integral(model, omega0):
    # theta0 = 0: omega^2 = omega0^2 + 4k sin^2(theta / 2), so with u = theta / 2,
    # t = (2 / omega0) F(pi / 4 | -4k / omega0^2).
    expected = 2.0 / omega0 * ellipkinc(math.pi / 4.0, -4.0 * model.k / omega0**2)
    assert fall_time(model, 0.0, omega0).t_fall == pytest.approx(expected, rel=1e-10)


def test_fast_start_is_a_uniform_rotation(model):
    w0 = 500.0  # gravity hardly acts during the 3 ms fall
    uniform = math.pi / 2 / w0
    assert fall_time(model, 0.0, w0).t_fall == pytest.approx(uniform, rel=1e-3)
    assert fall_time(model, 0.0, w0).t_fall < uniform


CASES = [
    (0.0, 1.0),
    (0.0, 0.05),
    (0.0, 1e-4),
    (0.3, 0.0),
    (0.3, 2.0),
    (1.2, 0.0),
    (0.3, -0.5),
    (0.05, -0.2),
    (1.0, 6.0),
]


@pytest.mark.parametrize(("theta0", "omega0"), CASES)
def test_accurate_integrator_agrees_with_the_quadrature(model, theta0, omega0):
    exact = fall_time(model, theta0, omega0, method="exact")
    accurate = fall_time(model, theta0, omega0, method="accurate")
    assert exact.falls and accurate.falls
    assert accurate.t_fall == pytest.approx(exact.t_fall, abs=1e-6)


@given(theta0=st.floats(0.0, 85 * DEG), omega0=st.floats(-3.0, 10.0))
@settings(max_examples=30, deadline=None)
def test_the_three_methods_agree_on_whether_and_when_it_falls(model, theta0, omega0):
    # The accurate integrator refuses starts within 1e-250 of the equilibrium (tested below).
    assume(theta0 == omega0 == 0.0 or max(theta0, abs(omega0)) > 1e-200)
    exact = fall_time(model, theta0, omega0, method="exact")
    accurate = fall_time(model, theta0, omega0, method="accurate")
    assert exact.falls == accurate.falls
    if exact.falls:
        assert accurate.t_fall == pytest.approx(exact.t_fall, abs=1e-6)
        # Near the turning threshold the fall takes long and Euler's error grows with it.
        if exact.t_fall < 1.0:
            euler = fall_time(model, theta0, omega0, method="euler", dt=1e-4)
            assert euler.t_fall == pytest.approx(exact.t_fall, rel=5e-3)
    else:
        assert exact.explanation and math.isinf(accurate.t_fall)


@pytest.mark.parametrize(("theta0", "omega0"), [(0.0, 1.0), (0.4, 0.0), (0.2, -0.3)])
def test_euler_converges_at_first_order(model, theta0, omega0):
    exact = fall_time(model, theta0, omega0).t_fall
    errors = [
        fall_time_euler(model, theta0, omega0, dt).t_fall - exact for dt in (4e-4, 2e-4, 1e-4)
    ]
    assert abs(errors[2]) < 1e-3 * exact
    for coarse, fine in zip(errors[:-1], errors[1:], strict=True):
        assert coarse / fine == pytest.approx(2.0, rel=0.1)


@pytest.mark.parametrize("method", ["exact", "accurate", "euler"])
def test_vertical_at_rest_never_falls_and_returns_at_once(model, method):
    start = time.perf_counter()
    res = fall_time(model, 0.0, 0.0, method=method)
    assert time.perf_counter() - start < 1.0
    assert math.isinf(res.t_fall) and not res.falls
    assert "unstable equilibrium" in res.explanation


@pytest.mark.parametrize("method", ["exact", "accurate", "euler"])
def test_falling_backward_never_reaches_upright(model, method):
    theta0 = 0.3
    w_back = math.sqrt(2.0 * model.k * (1.0 - math.cos(theta0)))
    res = fall_time(model, theta0, -1.01 * w_back, method=method)
    assert math.isinf(res.t_fall) and "back past vertical" in res.explanation
    turning = fall_time(model, theta0, -0.9 * w_back, method=method)
    assert turning.falls
    # Turning back costs time: slower than starting from rest at theta0.
    assert turning.t_fall > fall_time(model, theta0, 0.0, method=method).t_fall


def test_starting_upright_takes_no_time(model):
    for method in ("exact", "accurate", "euler"):
        assert fall_time(model, math.pi / 2, 1.0, method=method).t_fall == 0.0


def test_t_fall_decreases_with_omega0_and_with_theta0(model):
    w = np.linspace(0.1, 8.0, 25)
    family = fall_time_family(model, w, np.radians([0.0, 20.0, 45.0]))
    for curve in family:
        assert np.all(np.diff(curve.t_fall) < 0)
    assert np.all(family[0].t_fall > family[1].t_fall)
    assert np.all(family[1].t_fall > family[2].t_fall)
    euler = fall_time_curve(model, w, 0.0, method="euler", dt=1e-3)
    assert euler.dt == 1e-3 and family[0].dt is None
    np.testing.assert_allclose(euler.t_fall, family[0].t_fall, rtol=2e-2)


@pytest.mark.parametrize(
    ("theta0", "omega0"), [(0.0, 0.1), (0.0, 1.0), (0.0, 7.5), (0.3, 0.2), (0.8, 3.0)]
)
def test_inverse_round_trip(model, theta0, omega0):
    t = fall_time(model, theta0, omega0).t_fall
    assert omega0_for_fall_time(model, t, theta0) == pytest.approx(omega0, rel=1e-8)


def test_inverse_rejects_unreachable_times(model):
    t_rest = fall_time(model, 0.5, 0.0).t_fall
    with pytest.raises(InputError, match=r"t_fall must be < .* \(the fall from rest"):
        omega0_for_fall_time(model, 1.01 * t_rest, 0.5)
    with pytest.raises(InputError, match=r"t_fall must be > "):
        omega0_for_fall_time(model, 1e-4, 0.0)
    with pytest.raises(InputError, match="t_fall must be"):
        omega0_for_fall_time(model, -1.0)
    with pytest.raises(InputError, match="t_fall must be"):
        omega0_for_fall_time(model, float("nan"))


def test_accurate_integrator_refuses_starts_beyond_floating_point_reach(model):
    with pytest.raises(InputError, match="method 'exact'"):
        fall_time(model, 0.0, 1e-300, method="accurate")
    assert fall_time(model, 0.0, 1e-300, method="exact").t_fall == pytest.approx(
        fall_time(model, 0.0, 1e-200, method="exact").t_fall
        + 100 * math.log(10) / math.sqrt(model.k),
        rel=1e-9,
    )


def test_bad_falling_input(model):
    with pytest.raises(InputError, match="theta0 must be in"):
        fall_time(model, -0.1, 1.0)
    with pytest.raises(InputError, match="omega0 must be"):
        fall_time(model, 0.0, float("inf"))
    with pytest.raises(InputError, match="unknown method"):
        fall_time(model, 0.0, 1.0, method="rk4")
    with pytest.raises(InputError, match="dt must be in"):
        fall_time(model, 0.0, 1.0, method="euler", dt=0.0)
    with pytest.raises(InputError, match="dt must be >="):
        fall_time(model, 0.0, 1.0, method="euler", dt=1e-9)  # would take ~3e8 steps
    with pytest.raises(InputError, match="I_pitch must be"):
        FallingModel(m=0.083, L_pivot=0.08, I_pitch=0.0)


# --- opening power ---------------------------------------------------------------------------


def _kinetic_energy_by_differences(m, theta: float, omega: float, h: float = 1e-6) -> float:
    """Both wings' kinetic energy from finite differences of moving mesh points."""
    total = 0.0
    for side in ("left", "right"):
        v, tri = wing_shell_mesh(m, side, n_psi=121, n_phi=61)
        p0, p1, p2 = v[tri[:, 0]], v[tri[:, 1]], v[tri[:, 2]]
        area = 0.5 * np.linalg.norm(np.cross(p1 - p0, p2 - p0), axis=1)
        mass = m.m_wing * area / area.sum()
        Ra, ta = wing_pose(m, side, theta + h)
        Rb, tb = wing_pose(m, side, theta - h)
        # A triangle's kinetic energy under a rigid motion: (m / 12) (sum v_i^2 + (sum v_i)^2).
        vel = [((Ra - Rb) @ p.T).T / (2 * h) + (ta - tb) / (2 * h) for p in (p0, p1, p2)]
        s = vel[0] + vel[1] + vel[2]
        sq = sum(np.einsum("ij,ij->i", x, x) for x in vel) + np.einsum("ij,ij->i", s, s)
        total += float(np.sum(mass * sq / 12.0)) * omega**2 / 2.0
    return total


@pytest.mark.parametrize(
    ("roll", "axis_y", "theta_deg"), [(1.0, 0.0, 30.0), (0.0, 0.0, 50.0), (1.0, 0.01, 10.0)]
)
def test_wing_kinetic_energy_matches_moving_the_shell(roll, axis_y, theta_deg):
    m = presets.get("robot-83g").replace(roll_per_pitch=roll, roll_axis_y=axis_y)
    ke = wing_kinetic_energy(m, theta_deg * DEG, 2.0)
    # Two triangulations of the same thin shell (81 x 41 inside the library, 121 x 61 here).
    assert ke == pytest.approx(_kinetic_energy_by_differences(m, theta_deg * DEG, 2.0), rel=5e-4)


def test_opening_power_scales_as_the_model_says():
    m = presets.get("robot-83g")
    slow = opening_power(m, 60 * DEG, 25 * DEG)
    fast = opening_power(m, 60 * DEG, 125 * DEG)
    assert slow.duration == pytest.approx(60.0 / 25.0)
    assert slow.omega_peak == pytest.approx(25 * DEG / 0.95)
    assert slow.t_accel == pytest.approx(0.05 * slow.duration)
    assert fast.lift_work == pytest.approx(slow.lift_work)  # quasi-static lift: no speed
    assert fast.kinetic_energy == pytest.approx(25.0 * slow.kinetic_energy, rel=1e-3)
    assert fast.mean_power == pytest.approx((fast.kinetic_energy + fast.lift_work) / fast.duration)
    assert fast.mean_power > slow.mean_power > 0.0
    # Lifting the robot from its shell: its weight times the CoM rise, which is bounded by
    # the CoM's distance to the wing tips.
    assert 0.0 < slow.lift_work < m.m_total * 9.81 * m.L


def test_opening_power_rejects_bad_input():
    m = presets.get("robot-83g")
    with pytest.raises(InputError, match="theta_wing must be in"):
        opening_power(m, 80 * DEG, 1.0)
    with pytest.raises(InputError, match="omega_wing must be"):
        opening_power(m, 60 * DEG, 0.0)
