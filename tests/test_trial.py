"""Trial analysis (docs/trials.md): outcome, times, heading change and the other metrics.

The references are constructed pose series whose crossings and headings are known in closed form.
"""

from __future__ import annotations

import json
import math

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st
from scipy.spatial.transform import Rotation, Slerp

from selfright.errors import InputError
from selfright.geometry.orientation import pitch_roll_matrix
from selfright.report import figures
from selfright.trials.analysis import (
    JSON_KEYS,
    PoseSeries,
    Thresholds,
    TrialMetrics,
    analyse,
    classify_outcome,
    heading,
    resample,
    theta_body,
)

DEG = math.pi / 180.0
UPSIDE_DOWN = Rotation.from_euler("x", 180.0, degrees=True)  # z_B = -Z, heading 0


def pitch_over(phi: np.ndarray) -> Rotation:
    """Upside down, then pitched nose-down over the head by phi (0 overturned, pi upright)."""
    return UPSIDE_DOWN * Rotation.from_rotvec(np.outer(-np.asarray(phi), [0.0, 1.0, 0.0]))


def ramp(t: np.ndarray, t_a: float, t_b: float) -> np.ndarray:
    return np.clip((t - t_a) / (t_b - t_a), 0.0, 1.0)


def make_series(
    rot: Rotation,
    t: np.ndarray,
    t_open_start: float = 0.0,
    t_open_end: float | None = None,
    **kw: object,
) -> PoseSeries:
    return PoseSeries(
        t=t,
        position=np.zeros((len(t), 3)),
        quat=rot.as_quat(scalar_first=True),
        t_open_start=t_open_start,
        t_open_end=t_open_start if t_open_end is None else t_open_end,
        **kw,
    )


T = np.linspace(0.0, 2.0, 2001)  # 1 kHz


def linear_righting() -> PoseSeries:
    """Pitch over at a constant pi rad/s from t = 0.5 s to 1.5 s, opening from t = 0.2 s."""
    return make_series(pitch_over(math.pi * ramp(T, 0.5, 1.5)), T, 0.2, 0.8)


# -- theta_body and heading (docs/conventions.md) ---------------------------------------------------------


@given(
    phi=st.floats(0.0, math.pi),
    psi=st.floats(-math.pi, math.pi),
    scale=st.floats(0.1, 10.0),
    sign=st.sampled_from([-1.0, 1.0]),
)
def test_theta_body_is_the_sagittal_pitch_and_heading_turns_by_pi_past_vertical(
    phi, psi, scale, sign
):
    rot = Rotation.from_euler("z", psi) * pitch_over([phi])
    q = sign * scale * rot.as_quat(scalar_first=True)  # the quaternion need not be normalised
    assert theta_body(q)[0] == pytest.approx(phi - math.pi / 2, abs=1e-9)
    if abs(phi - math.pi / 2) > 1e-3:
        expected = psi if phi < math.pi / 2 else psi + math.pi
        diff = heading(q)[0] - expected
        assert math.atan2(math.sin(diff), math.cos(diff)) == pytest.approx(0.0, abs=1e-9)


def test_heading_is_undefined_when_the_fore_aft_axis_is_vertical():
    assert np.isnan(heading(pitch_over([math.pi / 2]).as_quat(scalar_first=True))[0])


# -- outcome ---------------------------------------------------------------------------------


def over_righting() -> PoseSeries:
    """Pitch over to upright, then roll 90 deg onto the left side."""
    roll = Rotation.from_rotvec(np.outer(math.pi / 2 * ramp(T, 1.6, 1.9), [1.0, 0.0, 0.0]))
    return make_series(pitch_over(math.pi * ramp(T, 0.5, 1.5)) * roll, T, 0.2, 0.8)


def under_righting() -> PoseSeries:
    """Roll 100 deg from upside down onto the side (theta_body +10 deg), never upright."""
    roll = Rotation.from_rotvec(np.outer(100 * DEG * ramp(T, 0.5, 1.5), [1.0, 0.0, 0.0]))
    return make_series(UPSIDE_DOWN * roll, T, 0.2, 0.8)


def stuck_on_head() -> PoseSeries:
    """Pitch to 80 deg (theta_body -10 deg, nearly vertical on its head) and stay."""
    return make_series(pitch_over(80 * DEG * ramp(T, 0.5, 1.5)), T, 0.2, 0.8)


def still_overturned() -> PoseSeries:
    return make_series(pitch_over(20 * DEG * ramp(T, 0.5, 1.0)), T, 0.2, 0.8)


@pytest.mark.parametrize(
    "build, outcome, p_right",
    [
        (linear_righting, "success", 1.0),
        (over_righting, "over_righting", 0.5),
        (under_righting, "under_righting", 0.5),
        (stuck_on_head, "failure", 0.0),
        (still_overturned, "failure", 0.0),
    ],
)
def test_outcome_of_each_class(build, outcome, p_right):
    series = build()
    assert classify_outcome(series.quat, Thresholds()) == outcome
    m = analyse(series)
    assert (m.outcome, m.p_right) == (outcome, p_right)
    if outcome != "success":  # docs/trials.md: times undefined for trials that do not right
        assert m.t_rise is None and m.t_fall is None and m.t_right is None


# The asymmetric protocol's outcomes through body roll (docs/roll.md), each ending at a known
# roll: from upside down (roll 180 deg) the body rolls about its own x axis by an angle, so its
# final roll is 180 deg + that angle, wrapped to (-180, 180].


def roll_from_upside_down(angle_deg: float) -> PoseSeries:
    """From upside down, roll by ``angle_deg`` about the body's x axis (t = 0.5 s to 1.5 s)."""
    roll = Rotation.from_rotvec(np.outer(angle_deg * DEG * ramp(T, 0.5, 1.5), [1.0, 0.0, 0.0]))
    return make_series(UPSIDE_DOWN * roll, T, 0.2, 0.8)


def settle_at(pitch_deg: float, roll_deg: float) -> PoseSeries:
    """From upside down to the landscape state (pitch, roll), slerped (t = 0.5 s to 1.5 s)."""
    end = Rotation.from_matrix(pitch_roll_matrix(pitch_deg * DEG, roll_deg * DEG))
    path = Slerp([0.0, 1.0], Rotation.concatenate([UPSIDE_DOWN, end]))(ramp(T, 0.5, 1.5))
    return make_series(path, T, 0.2, 0.8)


@pytest.mark.parametrize(
    "build, outcome, roll_final_deg",
    [
        (lambda: roll_from_upside_down(180.0), "success", 0.0),  # rolled upright
        (lambda: roll_from_upside_down(-180.0), "success", 0.0),
        (lambda: roll_from_upside_down(270.0), "over_righting", 90.0),  # past upright
        (lambda: roll_from_upside_down(-270.0), "over_righting", -90.0),
        (lambda: roll_from_upside_down(90.0), "under_righting", -90.0),  # stays on a side
        (lambda: roll_from_upside_down(-100.0), "under_righting", 80.0),
        (lambda: settle_at(20.0, -160.0), "failure", -160.0),  # slightly pitched and rolled
        (lambda: settle_at(15.0, 150.0), "failure", 150.0),
    ],
)
def test_outcomes_through_body_roll_and_their_final_roll(build, outcome, roll_final_deg):
    m = analyse(build())
    assert m.outcome == outcome
    assert m.p_right == {"success": 1.0, "failure": 0.0}.get(outcome, 0.5)
    assert math.degrees(m.roll_body_final) == pytest.approx(roll_final_deg, abs=1e-9)
    assert m.to_json()["roll_body_final_deg"] == pytest.approx(roll_final_deg, abs=1e-9)


@pytest.mark.parametrize(
    "build, roll_final_deg",
    [
        (linear_righting, 0.0),
        (over_righting, 90.0),
        (under_righting, -80.0),
        (stuck_on_head, 180.0),
        (still_overturned, 180.0),
    ],
)
def test_final_roll_of_the_pitch_series(build, roll_final_deg):
    roll = math.degrees(analyse(build()).roll_body_final)
    assert math.remainder(roll - roll_final_deg, 360.0) == pytest.approx(0.0, abs=1e-9)


@given(pitch=st.floats(-89.0, 89.0), roll=st.floats(-179.0, 180.0), yaw=st.floats(-180.0, 180.0))
def test_final_roll_is_the_landscapes_roll_of_the_final_pose(pitch, roll, yaw):
    """roll_body_final of a pose R_z(yaw) R_y(p) R_x(r) is r (docs/conventions.md)."""
    rot = Rotation.from_euler("z", yaw, degrees=True) * Rotation.from_matrix(
        pitch_roll_matrix(pitch * DEG, roll * DEG)
    )
    series = make_series(Rotation.concatenate([UPSIDE_DOWN, rot]), np.array([0.0, 1.0]))
    got = math.degrees(analyse(series).roll_body_final)
    assert math.remainder(got - roll, 360.0) == pytest.approx(0.0, abs=1e-7)


def test_final_roll_mirrors_under_a_left_right_swap():
    """Mirroring a trial in the sagittal plane (R -> M R M, M = diag(1, -1, 1)) flips the roll."""
    M = np.diag([1.0, -1.0, 1.0])
    for build in (lambda: settle_at(20.0, -160.0), lambda: roll_from_upside_down(-100.0)):
        series = build()
        mirrored = Rotation.from_matrix(M @ series.rotation.as_matrix() @ M)
        a, b = analyse(series), analyse(make_series(mirrored, series.t, 0.2, 0.8))
        assert a.outcome == b.outcome
        assert b.roll_body_final == pytest.approx(-a.roll_body_final, abs=1e-12)


def test_side_after_a_brief_pass_through_upright_is_over_righting_only_if_it_was_upright():
    # Pitch to 55 deg short of upright (theta_body 35 deg), fall back, then roll onto the side.
    phi = 125 * DEG * (ramp(T, 0.3, 0.8) - ramp(T, 0.9, 1.4))
    roll = Rotation.from_rotvec(np.outer(math.pi / 2 * ramp(T, 1.5, 1.9), [1.0, 0.0, 0.0]))
    series = make_series(pitch_over(phi) * roll, T)
    final_dorsal = series.rotation[-1].apply([0.0, 0.0, 1.0])
    assert abs(final_dorsal[2]) < 0.6  # it really ends on its side
    assert classify_outcome(series.quat) == "under_righting"
    assert classify_outcome(series.quat, Thresholds(through_upright=60 * DEG)) == "over_righting"


def test_thresholds_are_parameters_of_the_success_cone():
    tilted = make_series(pitch_over(140 * DEG * ramp(T, 0.5, 1.5)), T)  # 40 deg from upright
    assert analyse(tilted).outcome == "failure"
    assert analyse(tilted, Thresholds(upright=45 * DEG)).outcome == "success"


@settings(max_examples=25, deadline=None)
@given(
    psi=st.floats(-math.pi, math.pi),
    shift=st.floats(-5.0, 5.0),
    build=st.sampled_from([linear_righting, over_righting, under_righting, stuck_on_head]),
)
def test_metrics_do_not_depend_on_yaw_or_on_the_time_origin(psi, shift, build):
    base = build()
    moved = PoseSeries(
        t=base.t + shift,
        position=base.position + [0.3, -0.2, 0.0],
        quat=(Rotation.from_euler("z", psi) * base.rotation).as_quat(scalar_first=True),
        t_open_start=base.t_open_start + shift,
        t_open_end=base.t_open_end + shift,
    )
    a, b = analyse(base).to_json(), analyse(moved).to_json()
    assert a["outcome"] == b["outcome"]
    for key in JSON_KEYS[1:-1]:
        if a[key] is None:
            assert b[key] is None, key
        elif key == "roll_body_final_deg":  # an angle: +180 and -180 are the same roll
            assert math.remainder(b[key] - a[key], 360.0) == pytest.approx(0.0, abs=1e-6)
        else:
            assert b[key] == pytest.approx(a[key], abs=1e-6), key


# -- times and omega_body at vertical --------------------------------------------------------


def test_times_and_omega_of_a_constant_rate_righting_are_exact():
    m = analyse(linear_righting())
    # theta_body = phi - 90 deg crosses 0 at phi = 90 deg (t = 1.0 s) and 85 deg at phi = 175
    # deg (t = 0.5 + 175/180 s); linear interpolation is exact for a linear signal.
    assert m.t_rise == pytest.approx(1.0 - 0.2, abs=1e-12)
    assert m.t_fall == pytest.approx(175 / 180 - 0.5, abs=1e-12)
    assert m.t_right == pytest.approx(m.t_rise + m.t_fall, abs=1e-15)
    assert m.omega_body_vertical == pytest.approx(math.pi, rel=1e-9)
    assert m.theta_body_final == pytest.approx(math.pi / 2, abs=1e-9)
    assert m.theta_body_start == pytest.approx(-math.pi / 2, abs=1e-9)
    assert m.beta == pytest.approx(math.pi, abs=1e-9)  # pitch over the head reverses heading


def test_times_and_omega_of_a_smooth_righting_match_the_closed_form():
    # phi(t) = pi (1 - cos(pi s)) / 2, s = (t - 0.5) / T_m: theta_body = -pi/2 cos(pi s).
    t_m = 0.8
    s = ramp(T, 0.5, 0.5 + t_m)
    m = analyse(make_series(pitch_over(math.pi * (1 - np.cos(math.pi * s)) / 2), T, 0.3))
    s_fall = math.acos(-math.radians(85) / (math.pi / 2)) / math.pi
    assert m.t_rise == pytest.approx(0.5 + t_m / 2 - 0.3, abs=1e-6)
    # linear interpolation misplaces a crossing by at most h^2 |theta''| / (8 |theta'|)
    bound = 1e-3**2 / 8 * (math.pi / t_m) / abs(math.tan(math.pi * s_fall))
    assert m.t_fall == pytest.approx(t_m * (s_fall - 0.5), abs=1.01 * bound)
    assert m.omega_body_vertical == pytest.approx(math.pi**2 / (2 * t_m), rel=1e-5)


def test_omega_from_a_least_squares_window_matches_the_closed_form_and_filters_noise():
    t_m = 0.8
    s = ramp(T, 0.5, 0.5 + t_m)
    rot = pitch_over(math.pi * (1 - np.cos(math.pi * s)) / 2)
    exact = math.pi**2 / (2 * t_m)
    assert analyse(make_series(rot, T), omega_window=0.03).omega_body_vertical == pytest.approx(
        exact, rel=2e-3
    )
    # +-0.3 deg of pitch jitter at 1 kHz: a finite difference is off by far more than the fit
    jitter = Rotation.from_rotvec(
        np.outer(np.random.default_rng(0).normal(0, 0.3 * DEG, len(T)), [0.0, 1.0, 0.0])
    )
    noisy = make_series(rot * jitter, T)
    fd = analyse(noisy).omega_body_vertical
    fit = analyse(noisy, omega_window=0.03).omega_body_vertical
    assert abs(fit - exact) < 0.03 * exact < abs(fd - exact)
    with pytest.raises(InputError, match="omega_window"):
        analyse(noisy, omega_window=-1.0)


def test_t_fall_uses_the_first_crossing_of_85_deg_despite_oscillation_on_impact():
    # Overshoot past upright (theta_body dips to 80 deg and back): the first crossing counts.
    phi = math.pi * ramp(T, 0.5, 1.5) + 10 * DEG * np.sin(math.pi * ramp(T, 1.5, 1.8))
    m = analyse(make_series(pitch_over(phi), T))
    assert theta_body(pitch_over(phi).as_quat(scalar_first=True))[1650] < 85 * DEG
    assert m.outcome == "success"
    assert m.t_fall == pytest.approx(175 / 180 - 0.5, abs=1e-12)


def test_omega_is_defined_for_an_over_righting_and_times_are_not():
    m = analyse(over_righting())
    assert m.omega_body_vertical == pytest.approx(math.pi, rel=1e-9)
    assert m.t_vertical == pytest.approx(1.0, abs=1e-12)
    assert m.t_rise is None


def test_a_body_already_past_vertical_at_the_opening_start_has_no_rise():
    m = analyse(make_series(pitch_over(math.pi * ramp(T, 0.5, 1.5)), T, 1.2))
    assert m.outcome == "success"
    assert m.t_rise is None and m.omega_body_vertical is None and m.beta is None


# -- heading change beta ---------------------------------------------------------------------


def ellipsoid_turn(beta: float, t: np.ndarray = T) -> Rotation:
    """Rotate 180 deg about the ground axis at beta/2 from the initial fore-aft axis (docs/heading.md)."""
    u = np.array([math.cos(beta / 2), math.sin(beta / 2), 0.0])
    return Rotation.from_rotvec(np.outer(math.pi * ramp(t, 0.5, 1.5), u)) * UPSIDE_DOWN


def expected_beta(beta: float, tol: float) -> float:
    """Heading at the first instant past vertical with the fore-aft axis within tol of level.

    Rotating by alpha about u = (c, s, 0), c = cos(beta/2), s = sin(beta/2), takes x_B to
    (c^2 + s^2 cos alpha, c s (1 - cos alpha), -s sin alpha); vertical is alpha = 90 deg.
    """
    c, s = math.cos(beta / 2), math.sin(beta / 2)
    alpha = math.pi / 2 if s <= math.sin(tol) else math.pi - math.asin(math.sin(tol) / s)
    return math.atan2(c * s * (1 - math.cos(alpha)), c * c + s * s * math.cos(alpha))


@settings(max_examples=40, deadline=None)
@given(beta_deg=st.floats(0.0, 180.0), tol_deg=st.floats(0.5, 5.0))
def test_beta_of_a_turn_about_a_fixed_ground_axis_matches_the_closed_form(beta_deg, tol_deg):
    series = make_series(ellipsoid_turn(beta_deg * DEG), T)
    m = analyse(series, Thresholds(parallel=tol_deg * DEG))
    assert m.outcome == "success"
    assert math.degrees(m.beta) == pytest.approx(
        math.degrees(expected_beta(beta_deg * DEG, tol_deg * DEG)), abs=0.02
    )


def test_beta_tends_to_the_heading_change_as_the_tolerance_shrinks():
    m = analyse(make_series(ellipsoid_turn(60 * DEG), T), Thresholds(parallel=0.01 * DEG))
    assert math.degrees(m.beta) == pytest.approx(60.0, abs=0.01)


def test_beta_of_a_yawing_pitch_over():
    # Yaw by 50 deg while rising (done before the axis levels out), then pitch over: the heading
    # reverses and turns by 50 deg, so beta = 180 - 50 deg.
    yaw = Rotation.from_euler("z", 50 * DEG * ramp(T, 0.5, 1.0)[:, None])
    m = analyse(make_series(yaw * pitch_over(math.pi * ramp(T, 0.5, 1.5)), T))
    assert math.degrees(m.beta) == pytest.approx(130.0, abs=1e-9)


def test_beta_finds_the_axis_crossing_horizontal_between_coarse_frames():
    # Frames every 20 deg of pitch, from 10 to 190 deg: the fore-aft elevation jumps from -10 to
    # +10 deg and never lies within 2 deg at a frame.
    t = np.linspace(0.0, 0.9, 10)
    phi = np.radians(np.linspace(10.0, 190.0, 10))
    rot = pitch_over(phi)
    elevation = np.degrees(np.arcsin(rot.as_matrix()[:, 2, 0]))
    assert np.all(np.abs(elevation) > 2.0)
    m = analyse(make_series(rot, t))
    assert m.beta == pytest.approx(math.pi, abs=1e-9)


def test_beta_is_undefined_without_passing_vertical():
    assert analyse(still_overturned()).beta is None


# -- power, CoM height, kinetic energy -------------------------------------------------------


def test_mean_positive_power_over_the_opening():
    t_open = (0.2, 0.7)
    power = np.sin(2 * math.pi * (T - t_open[0]) / 0.5) + np.where(T > 0.75, 5.0, 0.0)
    m = analyse(make_series(pitch_over(math.pi * ramp(T, 0.5, 1.5)), T, *t_open, power=power))
    # mean of max(sin, 0) over one period is 1/pi; the 5 W after the opening is outside it
    assert m.mean_power == pytest.approx(1 / math.pi, rel=1e-4)
    braking = analyse(
        make_series(pitch_over(math.pi * ramp(T, 0.5, 1.5)), T, *t_open, power=-np.ones_like(T))
    )
    assert braking.mean_power == 0.0
    assert analyse(linear_righting()).mean_power is None


def test_peak_com_height_and_kinetic_energy_injected_before_vertical():
    com = np.zeros((len(T), 3))
    com[:, 2] = 0.02 + 0.01 * np.exp(-(((T - 1.2) / 0.1) ** 2))
    com[T < 0.1, 2] = 0.5  # the drop before the opening is not part of the trial
    kinetic = 1e-3 * np.exp(-(((T - 0.8) / 0.05) ** 2)) + np.where(T > 1.0, 1.0, 0.0)
    m = analyse(
        make_series(pitch_over(math.pi * ramp(T, 0.5, 1.5)), T, 0.2, 0.9, com=com, kinetic=kinetic)
    )
    assert m.peak_com_height == pytest.approx(0.03, abs=1e-9)
    # the fall after vertical (t = 1 s) feeds on gravity, not on the opening
    assert m.kinetic_injected == pytest.approx(1e-3, rel=1e-9)


# -- errors, JSON and validation -------------------------------------------------------------


def test_an_error_series_has_no_metrics_and_accepts_nan():
    nan = np.full((3, 4), np.nan)
    series = PoseSeries(
        t=[0.0, 0.01, 0.02],
        position=np.zeros((3, 3)),
        quat=nan,
        t_open_start=0.0,
        t_open_end=0.0,
        error="simulation diverged",
    )
    m = analyse(series)
    doc = m.to_json()
    assert doc["outcome"] == "error" and doc["error"] == "simulation diverged"
    assert all(doc[k] is None for k in JSON_KEYS if k not in ("outcome", "error"))
    assert m == TrialMetrics.errored("simulation diverged")


def test_to_json_has_exactly_the_contract_keys_in_si_and_degrees():
    m = analyse(linear_righting())
    doc = m.to_json()
    assert tuple(doc) == JSON_KEYS
    assert doc["beta_deg"] == pytest.approx(180.0)
    assert doc["theta_body_final_deg"] == pytest.approx(90.0)
    assert doc["omega_body_vertical_rad_s"] == pytest.approx(math.pi)
    assert doc["mean_power_W"] is None
    assert json.loads(json.dumps(doc, allow_nan=False)) == doc


@pytest.mark.parametrize(
    "change, fragment",
    [
        ({"t": [0.0, 0.02, 0.01]}, "t must be strictly increasing"),
        (
            {"t": [0.0], "position": np.zeros((1, 3)), "quat": [[1.0, 0, 0, 0]]},
            "at least 2 samples",
        ),
        ({"position": np.zeros((3, 2))}, "position must have shape (3, 3)"),
        ({"quat": np.zeros((3, 4))}, "quat must have a non-zero norm"),
        ({"quat": np.full((3, 4), np.nan)}, "quat must contain only finite numbers"),
        ({"power": [1.0, math.inf, 0.0]}, "power must contain only finite numbers"),
        ({"kinetic": [1.0, 2.0]}, "kinetic must have shape (3,)"),
        ({"t_open_end": -1.0}, "t_open_end must be >= t_open_start"),
        ({"t_open_start": math.nan}, "t_open_start must be a finite number"),
        ({"t": ["a", "b", "c"]}, "t must be an array of numbers"),
        ({"t": np.zeros((3, 1))}, "t must have shape (n,)"),
    ],
)
def test_pose_series_rejects_bad_input_in_one_line(change, fragment):
    kw = {
        "t": [0.0, 0.01, 0.02],
        "position": np.zeros((3, 3)),
        "quat": np.tile([1.0, 0, 0, 0], (3, 1)),
        "t_open_start": 0.0,
        "t_open_end": 0.0,
    }
    kw.update(change)
    with pytest.raises(InputError) as exc:
        PoseSeries(**kw)
    assert fragment in str(exc.value) and "\n" not in str(exc.value)


@given(
    name=st.sampled_from(["upright", "side", "parallel", "through_upright"]),
    value=st.one_of(st.floats(max_value=0.0), st.floats(min_value=math.pi / 2), st.just(math.nan)),
)
def test_thresholds_reject_cones_outside_zero_to_ninety_degrees(name, value):
    with pytest.raises(InputError, match=name):
        Thresholds(**{name: value})


def test_theta_fall_must_lie_above_theta_rise():
    with pytest.raises(InputError, match="theta_fall"):
        Thresholds(theta_rise=0.5, theta_fall=0.4)


def test_theta_body_rejects_malformed_quaternions():
    with pytest.raises(InputError, match="quat"):
        theta_body(np.zeros((2, 3)))


# -- resampling and the figure ---------------------------------------------------------------


def test_resampling_at_a_camera_rate_keeps_the_metrics_within_a_frame():
    fine = linear_righting()
    coarse = resample(fine, 100.0)
    assert coarse.t[1] - coarse.t[0] == pytest.approx(0.01)
    assert coarse.t[-1] == pytest.approx(fine.t[-1])
    a, b = analyse(fine), analyse(coarse)
    assert b.outcome == a.outcome
    assert b.t_right == pytest.approx(a.t_right, abs=1e-9)  # linear signal: exact
    assert b.beta == pytest.approx(a.beta, abs=1e-9)
    with pytest.raises(InputError, match="fps"):
        resample(fine, 0.0)


def test_theta_body_series_figure_plots_theta_body_in_degrees_from_the_opening_start():
    runs = [linear_righting(), under_righting()]
    fig = figures.theta_body_series(runs, ["success", "under"])
    lines = [ln for ln in fig.axes[0].get_lines() if ln.get_label() in ("success", "under")]
    assert len(lines) == 2
    x, y = lines[0].get_data()
    np.testing.assert_allclose(x, T - 0.2)
    np.testing.assert_allclose(y, np.degrees(theta_body(runs[0].quat)))
    assert y[0] == pytest.approx(-90.0) and y[-1] == pytest.approx(90.0)
    with pytest.raises(InputError, match="labels"):
        figures.theta_body_series(runs, ["one"])


def test_a_sweep_row_stores_the_final_roll_in_degrees():
    from selfright import presets
    from selfright.experiments import protocols, store

    cfg = protocols.asymmetric(
        presets.get("robot-100g"), theta_left=[25 * DEG], theta_right=[45 * DEG], trials_per_cell=1
    )
    m = analyse(settle_at(20.0, -160.0))
    row = store.trial_row(
        cfg.trials()[0],
        experiment="asymmetric",
        preset="robot-100g",
        metrics=m,
        mujoco_version="0",
        model_hash="hash",
    )
    assert row["roll_body_final_deg"] == pytest.approx(-160.0, abs=1e-9)
    assert row["theta_body_final_deg"] == pytest.approx(math.degrees(m.theta_body_final))
    table = store.rows_to_table([row])
    assert table.column("roll_body_final_deg").to_pylist() == [row["roll_body_final_deg"]]
