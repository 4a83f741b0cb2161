"""Tests of the simulated trials (docs/simulation.md): determinism, symmetry, energy, batching, health."""

import dataclasses
import math

import mujoco
import numpy as np
import pytest
from hypothesis import example, given, settings
from hypothesis import strategies as st
from rollout_reference import python_rollout

from selfright import presets
from selfright.errors import InputError
from selfright.geometry.shape import body_box_corners
from selfright.sim import rollout as R
from selfright.sim.model import ModelIndex, build_model
from selfright.sim.trial import TrialResult, TrialSpec
from selfright.trials import analysis as trial
from selfright.trials.spec import Variation

DEG = math.pi / 180.0
ROBOT = presets.get("robot-83g")
NONE = Variation.none()


def _spec(tl, tr, wl, wr, seed=0, variation=NONE, duration=0.8):
    return TrialSpec(tl * DEG, tr * DEG, wl * DEG, wr * DEG, seed, variation, duration)


def _same(a: TrialResult, b: TrialResult) -> bool:
    sa, sb = a.series, b.series
    return (
        np.array_equal(sa.t, sb.t)
        and np.array_equal(sa.position, sb.position)
        and np.array_equal(sa.quat, sb.quat)
        and np.array_equal(sa.power, sb.power)
        and np.array_equal(a.qpos, b.qpos)
        and a.metrics == b.metrics
    )


def test_same_seed_bit_identical_whatever_threads_and_batch():
    v = presets.variation("robot-83g")
    a = _spec(60, 55, 120, 110, seed=11, variation=v)
    b = _spec(50, 50, 80, 80, seed=12, variation=v)
    c = _spec(45, 65, 87, 125, seed=13, variation=v, duration=0.5)
    first = R.run_trials(ROBOT, [a, b, c], n_threads=1)
    again = R.run_trials(ROBOT, [c, a], n_threads=2)
    alone = R.run_trials(ROBOT, [a], n_threads=3)
    assert _same(first[0], again[1]) and _same(first[0], alone[0])
    assert _same(first[2], again[0])
    # Different seeds do differ (the variation is real).
    other = R.run_trials(
        ROBOT,
        [TrialSpec(a.theta_left, a.theta_right, a.omega_left, a.omega_right, 99, v, a.duration)],
    )[0]
    assert not np.array_equal(other.series.position, first[0].series.position)


def test_a_thread_s_reused_models_carry_no_friction_from_one_batch_to_the_next():
    """Each thread reuses its models from batch to batch, each trial writing its friction into
    one: a nominal trial after trials with scaled friction, in the same thread, equals the trial
    in a thread of its own (fresh models) and its plan's own copied model."""
    import threading

    v = presets.variation("robot-83g")
    scaled = [_spec(60, 55, 120, 110, seed=s, variation=v, duration=0.3) for s in (21, 22)]
    nominal = _spec(50, 50, 80, 80, duration=0.3)
    assert R.plan_trial(ROBOT, scaled[0]).sample.friction_scale != 1.0
    R.run_trials(ROBOT, scaled)
    after = R.run_trials(ROBOT, [nominal, scaled[1]])
    fresh: list[TrialResult] = []
    worker = threading.Thread(
        target=lambda: fresh.extend(R.run_trials(ROBOT, [scaled[1], nominal]))
    )
    worker.start()
    worker.join()
    assert _same(after[0], fresh[1]) and _same(after[1], fresh[0])
    plan = R.plan_trial(ROBOT, scaled[1])
    base = build_model(ROBOT)
    assert not np.array_equal(plan.model.geom_friction, base.geom_friction)
    assert np.array_equal(R.plan_trial(ROBOT, nominal).model.geom_friction, base.geom_friction)


def test_batched_rollout_equals_plain_step_loop():
    """mujoco.rollout in run_trials against mj_step in Python, segment by segment, bit for bit."""
    spec = _spec(
        60, 40, 125, 125 * 40 / 60, seed=5, variation=presets.variation("robot-83g"), duration=0.6
    )
    result = R.run_trials(ROBOT, [spec], n_threads=2)[0]
    plan = R.plan_trial(ROBOT, spec)
    assert plan.model is not None and plan.sample.friction_scale != 1.0
    dt = plan.model.opt.timestep
    seg = int(round(R.SEGMENT_DURATION / dt))
    n = int(math.ceil(plan.t_limit / dt - 1e-9))
    data = mujoco.MjData(plan.model)
    state, states = plan.state0.copy(), [plan.state0[None]]
    for k0 in range(0, n, seg):
        ctrl = plan.commands((k0 + np.arange(seg)) * dt)
        out = python_rollout(plan.model, data, state, ctrl)
        states.append(out[: min(seg, n - k0)])
        state = out[-1]
    states = np.vstack(states)
    every = int(round(1.0 / (R.FRAME_RATE * dt)))
    nq = plan.model.nq
    # Frames every 1/FRAME_RATE s, and the trial's last state.
    frames = states[::every] if n % every == 0 else np.vstack([states[::every], states[-1:]])
    reference = frames[:, 1 : 1 + nq]
    assert reference.shape == result.qpos.shape
    assert np.max(np.abs(reference - result.qpos)) <= 1e-12
    # The recordings taken inside the rollout (sensors) equal mj_forward at each frame.
    ctrl = plan.commands(frames[:, 0])
    for k in range(len(frames)):
        mujoco.mj_setState(plan.model, data, frames[k], R.FULLPHYSICS)
        data.ctrl[:] = ctrl[k]
        mujoco.mj_forward(plan.model, data)
        assert np.allclose(result.series.com[k], data.subtree_com[1], rtol=0, atol=1e-12)
        assert result.series.potential[k] == pytest.approx(data.energy[0], abs=1e-12)
        assert result.series.kinetic[k] == pytest.approx(data.energy[1], abs=1e-12)
        assert np.allclose(result.torque[k], data.actuator_force, rtol=0, atol=1e-12)
        touching = {int(g) for g in data.contact.geom.ravel()} if data.ncon else set()
        idx = ModelIndex.of(plan.model)
        assert list(result.contact[k]) == [g in touching for g in (idx.geom_body, *idx.geom_wing)]


def test_swapping_wings_mirrors_the_trajectory():
    spec = _spec(65, 45, 125, 125 * 45 / 65, duration=1.5)
    a, b = R.run_trials(ROBOT, [spec, spec.mirrored()], n_threads=2)
    assert a.error is None and b.error is None
    M = np.diag([1.0, -1.0, 1.0])
    Ra, Rb = a.series.rotation.as_matrix(), b.series.rotation.as_matrix()
    n = min(len(Ra), len(Rb))
    err = np.abs(M @ Ra[:n] @ M - Rb[:n]).max(axis=(1, 2))
    rising = a.series.t[:n] < a.metrics.t_vertical
    assert rising.sum() > 50
    # Until the first impact the mirror holds to round-off (the settled pose is symmetric to
    # 1e-7); impacts then amplify round-off differences of the contact order.
    assert err[rising].max() < 1e-5
    assert (
        np.abs(a.series.position[:n][rising] * [1, -1, 1] - b.series.position[:n][rising]).max()
        < 1e-6
    )
    assert a.metrics.outcome == b.metrics.outcome
    assert a.metrics.beta == pytest.approx(b.metrics.beta, abs=1 * DEG)
    roll_a = np.arcsin(Ra[:, 2, 1])
    roll_b = np.arcsin(Rb[:, 2, 1])
    assert roll_a[rising].max() > 2 * DEG  # the asymmetric opening does roll the body
    assert np.allclose(roll_a[:n][rising], -roll_b[:n][rising], atol=1e-5)
    assert np.allclose(a.wing_angle[:n][rising], b.wing_angle[:n][rising][:, ::-1], atol=1e-6)


def test_symmetric_opening_keeps_roll_zero():
    r = R.run_trials(ROBOT, [_spec(60, 60, 125, 125, duration=1.2)])[0]
    assert r.metrics.outcome == "success"
    rot = r.series.rotation.as_matrix()
    assert np.abs(np.arcsin(rot[:, 2, 1])).max() < 1e-5  # lateral axis stays horizontal
    assert np.abs(r.series.position[:, 1]).max() < 1e-6
    assert np.allclose(r.wing_angle[:, 0], r.wing_angle[:, 1], atol=1e-9)


def _drop(contact: bool):
    """Servos off: the robot tumbles from 8 cm, wings free; total energy after each step."""
    model = build_model(ROBOT)
    model.actuator_gainprm[:, 0] = 0.0
    model.actuator_biasprm[:, :3] = 0.0
    if not contact:
        model.opt.disableflags |= int(mujoco.mjtDisableBit.mjDSBL_CONTACT)
    idx = ModelIndex.of(model)
    data = mujoco.MjData(model)
    data.qpos[2] = 0.08
    q = np.empty(4)
    mujoco.mju_euler2Quat(q, np.array([0.7, 0.4, 0.2]), "xyz")
    data.qpos[3:7] = q
    # The left wing starts open with its roll on the coupling (roll = roll_per_pitch * pitch):
    # a start off it would load the soft coupling constraint, whose stored energy MuJoCo's
    # energy sum leaves out.
    data.qpos[idx.qpos_pitch[0]] = 0.5
    data.qpos[idx.qpos_roll[0]] = ROBOT.roll_per_pitch * 0.5
    data.qvel[3:6] = (2.0, 1.0, -1.0)
    data.qvel[idx.dof_pitch[1]] = 3.0
    mujoco.mj_forward(model, data)
    energy = [data.energy.sum()]
    for _ in range(1500):
        mujoco.mj_step(model, data)
        energy.append(data.energy.sum())
    return np.array(energy)


def test_energy_never_rises_with_servos_off():
    """Drop test. Free flight: gravity, hinge damping and the soft roll coupling only."""
    e = _drop(contact=False)
    assert np.all(np.diff(e) <= 1e-12 * e[0])
    assert e[-1] < e[0]  # the damped wings dissipate


def test_energy_never_rises_on_impact_beyond_the_soft_contact_store():
    """With ground contact, MuJoCo's energy leaves out the elastic energy of its soft contacts:
    while the shell sinks up to about 2 mm into the ground, weight times depth can reappear.
    Any rise beyond m g * 2 mm would be energy from nowhere."""
    e = _drop(contact=True)
    rise = e - np.minimum.accumulate(e)
    assert rise.max() < ROBOT.m_total * 9.81 * 0.002
    assert e[-1] < 0.3 * e[0]


def test_recordings_are_consistent():
    r = R.run_trials(ROBOT, [_spec(55, 55, 125, 125, duration=1.0)])[0]
    s = r.series
    assert np.all(np.diff(s.t) <= 0.01 + 1e-12)  # 100 frames/s or finer
    assert np.allclose(s.potential, ROBOT.m_total * 9.81 * s.com[:, 2], rtol=1e-9)
    model = build_model(ROBOT)
    idx = ModelIndex.of(model)
    omega = np.gradient(r.wing_angle[:, 0], s.t)
    # Servo torque follows the position law within its torque limit.
    expected = np.clip(
        ROBOT.servo_kp * (r.wing_command - r.wing_angle),
        -ROBOT.servo_torque_max,
        ROBOT.servo_torque_max,
    )
    assert np.allclose(r.torque, expected, atol=1e-12)
    # Servo work: the time integral of the recorded power equals the sum of torque times the
    # wing's angle increments (trapezoid rules on the same frames).
    work_power = np.trapezoid(s.power, s.t)
    work_angle = (0.5 * (r.torque[1:] + r.torque[:-1]) * np.diff(r.wing_angle, axis=0)).sum()
    assert work_power == pytest.approx(work_angle, rel=0.01)
    assert work_power > 0
    assert omega.max() > 100 * DEG  # the wings do open at about the command
    assert np.abs(r.wing_angle[-1] - 55 * DEG).max() < 1.5 * DEG
    assert np.abs(r.wing_roll - ROBOT.roll_per_pitch * r.wing_angle).max() < 1.0 * DEG
    assert r.contact[0, 1] and r.contact[0, 2]  # starts on the shell
    assert r.contact[-1, 0]  # ends on the body's underside
    assert r.qpos.shape == (len(s.t), model.nq) and idx.body == 1
    # The metrics are the analysis of the series with the body box and its contact sensor.
    body = body_box_corners(ROBOT)
    assert r.metrics == trial.analyse(s, body_points=body, body_contact=r.contact[:, 0])
    assert dataclasses.replace(r.metrics, first_contact=None, t_first_contact=None) == (
        trial.analyse(s)
    )
    assert r.metrics.mean_power is not None and r.metrics.mean_power > 0


def test_trial_stops_at_rest():
    r = R.run_trials(ROBOT, [_spec(40, 40, 125, 125, duration=3.0)])[0]
    assert r.at_rest and r.metrics.outcome == "failure"
    assert r.series.t[-1] < 2.5
    assert r.series.t[-1] >= r.series.t_open_end + R.REST_WINDOW


def test_settled_upside_down_on_the_shell():
    s = R.settle(ROBOT)
    assert s.error is None
    theta = trial.theta_body(s.state[4:8][None])[0]
    assert -90 * DEG <= theta < -80 * DEG
    assert -0.001 < s.z_lowest < 0.0  # resting in (soft) contact


@settings(max_examples=30, deadline=None)
@given(st.integers(0, 2**32))
def test_variation_draws_are_seeded_and_in_range(seed):
    v = presets.variation("robot-83g")
    a, b = v.draw(seed), v.draw(seed)
    assert a == b
    assert abs(a.pitch) <= v.pitch and abs(a.roll) <= v.roll and abs(a.yaw) <= v.yaw
    assert abs(a.friction_scale - 1) <= v.friction_scale
    assert all(0 <= d <= v.delay for d in a.delay)
    assert all(abs(s - 1) <= v.speed_scale for s in a.speed_scale)
    z = Variation.none().draw(seed)
    assert (z.pitch, z.roll, z.yaw, z.friction_scale, z.delay, z.speed_scale) == (
        0.0,
        0.0,
        0.0,
        1.0,
        (0.0, 0.0),
        (1.0, 1.0),
    )


def test_initial_pose_perturbation():
    v = Variation(
        pitch=5 * DEG,
        roll=0.0,
        yaw=0.0,
        friction_scale=0,
        delay=0,
        speed_scale=0,
        friction_part_scale=0,
    )
    sample = v.draw(3)
    state = R.initial_state(ROBOT, sample)
    base = R.settle(ROBOT).state
    rot = trial.PoseSeries(
        t=[0, 1],
        position=[base[1:4], state[1:4]],
        quat=[base[4:8], state[4:8]],
        t_open_start=0,
        t_open_end=0,
    ).rotation
    # The perturbation is a rotation by |pitch| about the body's y axis.
    rel = (rot[0].inv() * rot[1]).as_rotvec()
    assert np.allclose(rel, [0.0, sample.pitch, 0.0], atol=1e-12)
    R_ = trial.PoseSeries(
        t=[0, 1], position=[state[1:4]] * 2, quat=[state[4:8]] * 2, t_open_start=0, t_open_end=0
    ).rotation.as_matrix()[0]
    points = R._hull_points_closed(ROBOT, R.DEFAULT_OPTIONS)
    assert (points @ R_.T + state[1:4])[:, 2].min() == pytest.approx(R.settle(ROBOT).z_lowest)


def test_unstable_servo_is_an_error_not_an_outcome():
    stiff = ROBOT.replace(name="stiff", servo_kp=1e3, servo_torque_max=1e6)
    r = R.run_trials(stiff, [_spec(60, 60, 125, 125)])[0]
    assert r.error is not None and r.metrics.outcome == "error"
    assert r.metrics.p_right is None


def test_the_cockroach_preset_simulates_at_the_protocols_speeds():
    """Its servos are the robot's scaled to 2.6 g and 5 cm (docs/presets.md); with the robot's
    own values, 2 N m/rad on 65 mg wings, every trial diverged within 2 ms."""
    chosen = presets.load("cockroach")
    specs = [
        TrialSpec(math.radians(60), math.radians(60), w, w, seed, chosen.variation, 1.0)
        for w in (math.radians(25), math.radians(125))
        for seed in range(2)
    ]
    for r in R.run_trials(chosen.morphology, specs, n_threads=2):
        assert r.error is None
        assert r.metrics.outcome in ("success", "failure")
        assert r.metrics.p_right in (0.0, 1.0)


def test_health_check_flags_divergence():
    model = build_model(ROBOT)
    corners = body_box_corners(ROBOT)
    plan = R.plan_trial(ROBOT, _spec(50, 50, 50, 50))
    data = mujoco.MjData(model)
    good = python_rollout(model, data, plan.state0, np.zeros((20, 2)))
    assert R._health(model, corners, good, 0.0, 0.001) is None
    nan = good.copy()
    nan[7, 5] = np.nan
    assert "non-finite" in R._health(model, corners, nan, 0.0, 0.001)
    fast = good.copy()
    fast[3, 1 + model.nq] = 80.0
    assert "speed" in R._health(model, corners, fast, 0.0, 0.001)
    sunk = good.copy()
    sunk[4:, 3] -= 0.05
    assert "below the ground" in R._health(model, corners, sunk, 0.0, 0.001)
    stalled = good.copy()
    stalled[10:, 0] = stalled[9, 0]
    assert "warning" in R._health(model, corners, stalled, 0.0, 0.001)


@settings(max_examples=60, deadline=None)
@given(
    kind=st.sampled_from(["none", "nan", "inf", "speed", "distance", "sunk", "stalled"]),
    step=st.integers(0, 19),
    excess=st.floats(-1e-6, 1e-6),
)
@example(kind="stalled", step=19, excess=0.0)  # the last sample only, at the threshold
def test_the_batch_screen_passes_only_what_the_health_check_passes(kind, step, excess):
    # The screen may flag a healthy segment (the check then decides) but never pass a sick one,
    # also within round-off of each threshold.
    model = build_model(ROBOT)
    corners = body_box_corners(ROBOT)
    plan = R.plan_trial(ROBOT, _spec(50, 50, 50, 50))
    good = python_rollout(model, mujoco.MjData(model), plan.state0, np.zeros((20, 2)))
    seg = good.copy()
    if kind in ("nan", "inf"):
        seg[step, 5] = np.nan if kind == "nan" else np.inf
    elif kind == "speed":
        seg[step, 1 + model.nq + 4] = -(R.MAX_SPEED + excess)
    elif kind == "distance":
        seg[step, 1:4] = np.array([0.6, 0.0, 0.8]) * (R.MAX_DISTANCE + excess)
    elif kind == "sunk":
        z = R._corner_heights(seg[step, 1:8], corners)
        seg[step, 3] += -R.MAX_PENETRATION + excess - z
    elif kind == "stalled":
        # Beyond half a step late (exactly half a step is on time, by design of the check).
        seg[step:, 0] = seg[step, 0] - 0.5e-3 * (1 + 1e-6) - abs(excess)
    other = good.copy()
    batch = np.stack([good, seg, other])
    screened = R._healthy(model, corners, batch, 0.0, 0.001)
    assert screened[0] and screened[2]
    if screened[1]:
        assert R._health(model, corners, seg, 0.0, 0.001) is None
    if kind in ("nan", "inf", "stalled"):
        assert not screened[1]


@pytest.mark.parametrize(
    "kwargs, name",
    [
        ({"theta_left": -0.1}, "theta_left"),
        ({"theta_right": float("nan")}, "theta_right"),
        ({"omega_left": 0.0}, "omega_left"),
        ({"omega_right": -1.0}, "omega_right"),
        ({"duration": 0.0}, "duration"),
        ({"duration": float("inf")}, "duration"),
        ({"seed": -1}, "seed"),
        ({"seed": 1.5}, "seed"),
        ({"variation": None}, "variation"),
    ],
)
def test_bad_trial_spec(kwargs, name):
    args = {
        "theta_left": 1.0,
        "theta_right": 1.0,
        "omega_left": 1.0,
        "omega_right": 1.0,
        "seed": 0,
        "variation": NONE,
        "duration": 1.0,
        **kwargs,
    }
    with pytest.raises(InputError) as err:
        TrialSpec(**args)
    assert name in str(err.value) and "\n" not in str(err.value)


def test_bad_run_input():
    with pytest.raises(InputError, match="theta_left"):
        R.run_trials(ROBOT, [_spec(80, 50, 50, 50)])  # beyond theta_wing_max = 75 deg
    with pytest.raises(InputError, match="n_threads"):
        R.run_trials(ROBOT, [_spec(50, 50, 50, 50)], n_threads=0)
    with pytest.raises(InputError, match="frame_rate"):
        R.run_trials(ROBOT, [_spec(50, 50, 50, 50)], frame_rate=10.0)
    with pytest.raises(InputError, match="variation pitch"):
        Variation(0.5, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0)
    assert R.run_trials(ROBOT, []) == []
