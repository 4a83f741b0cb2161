"""Tests of the MuJoCo model (docs/simulation.md) against the morphology's own geometry and mass
(docs/morphology.md): the MjSpec model's quantities, its MJCF text and its named sensors."""

import math

import mujoco
import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from selfright import presets
from selfright.errors import InputError
from selfright.geometry.morphology import G
from selfright.geometry.shape import total_com, wing_mass_properties, wing_pose
from selfright.sim.model import (
    CONTACT_GEOMS,
    PARTS,
    SIDES,
    ModelIndex,
    PartInertia,
    SensorLayout,
    SimOptions,
    build_model,
    kinetic_energy,
    model_hash,
    model_spec,
    to_mjcf,
    wing_hull_points,
)

ROBOT = presets.get("robot-83g")
# A variant that exercises every term of the wing transform: an offset roll axis and a
# different roll ratio.
VARIANT = ROBOT.replace(name="variant", roll_per_pitch=0.7, roll_axis_y=0.012)
MODELS = {m.name: (m, build_model(m)) for m in (ROBOT, VARIANT)}


def _pose(model, m, theta_l, theta_r, free=(0.1, -0.2, 0.3, 0.3, -0.5, 1.0)):
    """Data with the body at a general pose and the joints at the coupled angles."""
    idx = ModelIndex.of(model)
    data = mujoco.MjData(model)
    data.qpos[0:3] = free[:3]
    q = np.empty(4)
    mujoco.mju_euler2Quat(q, np.array(free[3:]), "xyz")
    data.qpos[3:7] = q
    for s, th in enumerate((theta_l, theta_r)):
        data.qpos[idx.qpos_pitch[s]] = th
        data.qpos[idx.qpos_roll[s]] = m.roll_per_pitch * th
    mujoco.mj_kinematics(model, data)
    mujoco.mj_comPos(model, data)
    return data, idx


@settings(max_examples=25, deadline=None)
@given(st.sampled_from(sorted(MODELS)), st.floats(0.0, 1.0), st.floats(0.0, 1.0))
def test_wing_geometry_matches_morphology_wing_pose(name, fl, fr):
    """Cross-model check: MuJoCo's joint chain moves each hull point as shape.wing_pose."""
    m, model = MODELS[name]
    th = (fl * m.theta_wing_max, fr * m.theta_wing_max)
    data, idx = _pose(model, m, *th)
    Rb = data.xmat[idx.body].reshape(3, 3)
    pb = data.xpos[idx.body]
    for s, side in enumerate(SIDES):
        g = idx.geom_wing[s]
        a, n = model.mesh_vertadr[s], model.mesh_vertnum[s]
        world = model.mesh_vert[a : a + n] @ data.geom_xmat[g].reshape(3, 3).T + data.geom_xpos[g]
        R, t = wing_pose(m, side, th[s])
        expected = (wing_hull_points(m, side) @ R.T + t) @ Rb.T + pb
        # MuJoCo stores mesh vertices in single precision.
        assert np.max(np.abs(world - expected)) < 1e-7


@settings(max_examples=25, deadline=None)
@given(st.sampled_from(sorted(MODELS)), st.floats(0.0, 1.0), st.floats(0.0, 1.0))
def test_total_com_matches_morphology(name, fl, fr):
    m, model = MODELS[name]
    th = (fl * m.theta_wing_max, fr * m.theta_wing_max)
    data, idx = _pose(model, m, *th)
    Rb = data.xmat[idx.body].reshape(3, 3)
    expected = Rb @ total_com(m, *th) + data.xpos[idx.body]
    assert np.max(np.abs(data.subtree_com[idx.body] - expected)) < 1e-12
    assert model.body_subtreemass[idx.body] == pytest.approx(m.m_total, rel=1e-12)


def test_explicit_inertias():
    """The thin-shell wing inertia and the body box inertia are used, not mesh-derived ones."""
    m, model = MODELS["robot-83g"]
    idx = ModelIndex.of(model)
    assert model.body_mass[idx.body] == pytest.approx(m.m_body)
    assert np.allclose(model.body_ipos[idx.body], m.body_com)
    assert np.allclose(np.sort(model.body_inertia[idx.body]), np.sort(m.body_inertia), rtol=1e-9)
    for s, side in enumerate(SIDES):
        props = wing_mass_properties(m, side)
        b = idx.wing[s]
        assert model.body_mass[b] == pytest.approx(props.mass)
        assert np.allclose(model.body_ipos[b], props.com, atol=1e-12)
        # Principal moments of the thin-shell tensor (MuJoCo diagonalises fullinertia).
        assert np.allclose(
            np.sort(model.body_inertia[b]), np.linalg.eigvalsh(props.inertia), rtol=1e-6
        )
    # A solid of the hull's volume at the wing's mass would differ: the shell puts its mass
    # on the surface, far from the hull's centroid.
    assert not np.allclose(
        model.body_ipos[idx.wing[0]], model.geom_pos[idx.geom_wing[0]], atol=1e-3
    )


def test_servos_joints_and_contacts_follow_morphology():
    m, model = MODELS["robot-83g"]
    idx = ModelIndex.of(model)
    assert model.opt.timestep == 0.001
    for s, side in enumerate(SIDES):
        a = mujoco.mj_name2id(model, mujoco.mjtObj.mjOBJ_ACTUATOR, f"servo_{side}")
        assert model.actuator_gainprm[a, 0] == m.servo_kp
        assert model.actuator_biasprm[a, 1] == -m.servo_kp
        assert tuple(model.actuator_forcerange[a]) == (-m.servo_torque_max, m.servo_torque_max)
        j = mujoco.mj_name2id(model, mujoco.mjtObj.mjOBJ_JOINT, f"pitch_{side}")
        assert tuple(model.jnt_range[j]) == (0.0, m.theta_wing_max)
        assert model.dof_damping[idx.dof_pitch[s]] == m.servo_damping
    assert np.all(model.geom_friction[:, 0] == m.friction)


def test_only_ground_contacts():
    """With the wings folded the shell hulls overlap the body box; no contact may result."""
    m, model = MODELS["robot-83g"]
    idx = ModelIndex.of(model)
    for th in (0.0, 0.6, m.theta_wing_max):
        data = mujoco.MjData(model)
        data.qpos[2] = 0.001  # resting on the body's underside, upright
        for s in range(2):
            data.qpos[idx.qpos_pitch[s]] = th
            data.qpos[idx.qpos_roll[s]] = th * m.roll_per_pitch
        mujoco.mj_forward(model, data)
        pairs = {frozenset((int(c.geom1), int(c.geom2))) for c in data.contact[: data.ncon]}
        assert all(idx.geom_ground in p for p in pairs)
    # The overlap is real: the wing hull contains body-box points at theta = 0.
    data = mujoco.MjData(model)
    mujoco.mj_forward(model, data)
    gap = mujoco.mj_geomDistance(model, data, idx.geom_body, idx.geom_wing[0], 0.01, None)
    assert gap < 0.0


def _binary(model: mujoco.MjModel) -> bytes:
    """The compiled model as MuJoCo saves it (MJB): every array and option, bit for bit."""
    buffer = np.zeros(mujoco.mj_sizeModel(model), dtype=np.uint8)
    mujoco.mj_saveModel(model, None, buffer)
    return buffer.tobytes()


@pytest.mark.parametrize("name", sorted(MODELS))
def test_mjcf_export_loads_from_a_file(tmp_path, name):
    """The exported MJCF compiles to the very model of build_model, bit for bit."""
    m, model = MODELS[name]
    text = to_mjcf(m)
    path = tmp_path / "robot.xml"
    path.write_text(text)
    loaded = mujoco.MjModel.from_xml_path(str(path))
    assert list(tmp_path.iterdir()) == [path]  # meshes inline, no side files
    assert loaded.nmesh == 2 and loaded.nq == 11 and loaded.nu == 2 and loaded.neq == 2
    assert np.array_equal(loaded.mesh_vert, model.mesh_vert)
    assert _binary(loaded) == _binary(model)


def test_model_spec_is_a_fresh_copy():
    spec = model_spec(ROBOT)
    spec.option.timestep = 0.002
    spec.body("body").mass = 1.0
    again = build_model(ROBOT)
    assert again.opt.timestep == 0.001 and again.body_mass[1] == pytest.approx(ROBOT.m_body)
    assert spec.compile().opt.timestep == 0.002


def test_model_hash_identifies_the_model():
    h = model_hash(ROBOT)
    assert len(h) == 64 and h == model_hash(presets.get("robot-83g"))
    assert h != model_hash(ROBOT.replace(friction=0.7))
    assert h != model_hash(ROBOT, SimOptions(n_psi=20))


def test_roll_sense_lifts_outer_rims():
    """Positive roll lifts each wing's outer rim dorsally (docs/morphology.md), in the simulated model."""
    m, model = MODELS["robot-83g"]
    data, idx = _pose(model, m, 0.0, 0.0, free=(0, 0, 0, 0, 0, 0))
    rims = {}
    for s, side in enumerate(SIDES):
        g = idx.geom_wing[s]
        a, n = model.mesh_vertadr[s], model.mesh_vertnum[s]
        rims[side] = (
            model.mesh_vert[a : a + n] @ data.geom_xmat[g].reshape(3, 3).T + data.geom_xpos[g]
        )
    # Roll only (pitch held at 0) by a small angle about the hinge.
    for s in range(2):
        data.qpos[idx.qpos_roll[s]] = 0.2
    mujoco.mj_kinematics(model, data)
    for s, side in enumerate(SIDES):
        g = idx.geom_wing[s]
        a, n = model.mesh_vertadr[s], model.mesh_vertnum[s]
        moved = model.mesh_vert[a : a + n] @ data.geom_xmat[g].reshape(3, 3).T + data.geom_xpos[g]
        outer = np.argmax(np.abs(rims[side][:, 1]))
        assert moved[outer, 2] > rims[side][outer, 2] + 0.005


@pytest.mark.parametrize(
    "kwargs",
    [
        {"timestep": 0.0},
        {"timestep": float("nan")},
        {"n_psi": 2},
        {"n_phi": 1.5},
        {"contact_solref": (0.0001, 1.0)},
        {"iterations": 0},
    ],
)
def test_bad_options(kwargs):
    with pytest.raises(InputError):
        SimOptions(**kwargs)


def test_roll_coupling_holds_in_motion():
    """The equality constraint keeps roll = roll_per_pitch * pitch while the servo moves."""
    m = VARIANT
    model = build_model(m)
    model.opt.gravity[:] = 0.0  # free flight, no ground contact
    idx = ModelIndex.of(model)
    data = mujoco.MjData(model)
    data.qpos[2] = 0.2
    worst = 0.0
    for k in range(400):
        data.ctrl[:] = min(1.0, k / 300) * math.radians(60)
        mujoco.mj_step(model, data)
        for s in range(2):
            err = data.qpos[idx.qpos_roll[s]] - m.roll_per_pitch * data.qpos[idx.qpos_pitch[s]]
            worst = max(worst, abs(err))
    assert worst < math.radians(1.0)
    assert data.qpos[idx.qpos_pitch[0]] > math.radians(50)


def test_model_quantities_match_closed_forms():
    """The MjSpec model's masses, inertias, joints, coupling, servos, contacts and options."""
    m, model = MODELS["variant"]
    idx = ModelIndex.of(model)
    # Masses (docs/morphology.md): m_body = (1 - mu) m_total, each wing mu m_total / 2.
    assert model.body_mass[idx.body] == (1.0 - m.mu) * m.m_total
    assert model.body_subtreemass[idx.body] == pytest.approx(m.m_total, rel=1e-15)
    # The body box's principal inertia about its CoM, axes along B: m/12 (b^2 + c^2, ...).
    lb, wb, hb = m.l_body, m.w_body, m.h_body
    box = m.m_body / 12.0 * np.array([wb**2 + hb**2, lb**2 + hb**2, lb**2 + wb**2])
    np.testing.assert_allclose(model.body_inertia[idx.body], box, rtol=1e-15)
    assert np.array_equal(model.body_iquat[idx.body], [1.0, 0.0, 0.0, 0.0])
    assert np.array_equal(model.body_ipos[idx.body], m.body_com)
    for s, side in enumerate(SIDES):
        sgn = 1.0 if side == "left" else -1.0
        props = wing_mass_properties(m, side)
        b = idx.wing[s]
        assert model.body_mass[b] == props.mass == m.mu * m.m_total / 2.0
        np.testing.assert_allclose(model.body_ipos[b], props.com, rtol=0.0, atol=1e-15)
        # MuJoCo diagonalises the thin-shell tensor: R diag(I) R^T gives it back.
        R = np.empty(9)
        mujoco.mju_quat2Mat(R, model.body_iquat[b])
        R = R.reshape(3, 3)
        full = R @ np.diag(model.body_inertia[b]) @ R.T
        np.testing.assert_allclose(full, props.inertia, rtol=0.0, atol=1e-9 * props.inertia.max())
        pitch, roll = (
            mujoco.mj_name2id(model, mujoco.mjtObj.mjOBJ_JOINT, f"{j}_{side}")
            for j in ("pitch", "roll")
        )
        assert np.array_equal(model.jnt_pos[pitch], [m.x_hinge, 0.0, m.z_hinge])
        assert np.array_equal(model.jnt_axis[pitch], [0.0, 1.0, 0.0])
        assert np.array_equal(model.jnt_pos[roll], [m.x_hinge, sgn * m.roll_axis_y, m.z_hinge])
        assert np.array_equal(model.jnt_axis[roll], [sgn, 0.0, 0.0])
        assert model.jnt_limited[pitch] and not model.jnt_limited[roll]
        e = mujoco.mj_name2id(model, mujoco.mjtObj.mjOBJ_EQUALITY, f"coupling_{side}")
        assert model.eq_obj1id[e] == roll and model.eq_obj2id[e] == pitch
        assert np.array_equal(model.eq_data[e, :5], [0.0, m.roll_per_pitch, 0.0, 0.0, 0.0])
        assert tuple(model.eq_solref[e]) == SimOptions().coupling_solref
    for g in (idx.geom_body, *idx.geom_wing):
        assert (model.geom_contype[g], model.geom_conaffinity[g]) == (2, 1)
    assert (model.geom_contype[idx.geom_ground], model.geom_conaffinity[idx.geom_ground]) == (1, 2)
    assert np.all(model.geom_condim == 3)
    assert np.all(model.geom_friction == [m.friction, 0.005, 0.0001])
    assert np.all(model.geom_solref == SimOptions().contact_solref)
    opt = model.opt
    assert tuple(opt.gravity) == (0.0, 0.0, -G)
    assert opt.integrator == mujoco.mjtIntegrator.mjINT_IMPLICITFAST
    assert opt.solver == mujoco.mjtSolver.mjSOL_NEWTON
    assert opt.cone == mujoco.mjtCone.mjCONE_ELLIPTIC
    assert (opt.iterations, opt.ls_iterations, opt.tolerance) == (100, 50, 1e-10)
    assert opt.enableflags & mujoco.mjtEnableBit.mjENBL_ENERGY
    assert model.opt.disableflags == 0


def test_sensor_layout_covers_sensordata_by_name():
    _, model = MODELS["robot-83g"]
    layout = SensorLayout.of(model)
    names = ["com", "potential"]
    names += [f"{k}_{p}" for p in PARTS for k in ("v", "w", "q")]
    names += [f"torque_{s}" for s in SIDES] + [f"touch_{g}" for g in CONTACT_GEOMS]
    assert sorted(layout.columns) == sorted(names)
    dims = {"com": 3, "potential": 1, "torque_left": 1, "torque_right": 1}
    for name, cols in layout.columns.items():
        dim = dims.get(name, 4 if name.startswith("q_") else 3 if name[:2] in ("v_", "w_") else 1)
        assert cols.stop - cols.start == dim, name
    covered = np.concatenate([np.arange(c.start, c.stop) for c in layout.columns.values()])
    assert sorted(covered) == list(range(model.nsensordata))
    with pytest.raises(KeyError, match="no sensor named 'speed'"):
        layout.read(np.zeros((1, model.nsensordata)), "speed")


def _sensor_state(model, m, free, thetas, seed):
    """Data at a pose (free joint: position, xyz Euler angles) with random speeds, forwarded."""
    data, idx = _pose(model, m, *thetas, free=free)
    data.qvel[:] = np.random.default_rng(seed).uniform(-1.0, 1.0, model.nv)
    data.ctrl[:] = (0.6, 0.1)
    mujoco.mj_forward(model, data)
    return data, idx


@pytest.mark.parametrize(
    ("free", "thetas"),
    [
        ((0.0, 0.0, -0.001, 0.0, 0.0, 0.0), (0.3, 0.5)),  # upright, the body box on the ground
        # Upside down, the shell 1 mm deep (its top is 30.6 mm above B's origin).
        ((0.0, 0.0, 0.0296, math.pi, 0.0, 0.0), (0.0, 0.0)),
        ((0.1, -0.2, 0.3, 0.3, -0.5, 1.0), (0.4, 0.9)),  # in the air
    ],
)
def test_sensors_by_name_read_the_right_values(free, thetas):
    m, model = MODELS["variant"]
    data, idx = _sensor_state(model, m, free, thetas, seed=3)
    layout = SensorLayout.of(model)
    sd = data.sensordata[None]
    assert np.array_equal(layout.read(sd, "com")[0], data.subtree_com[idx.body])
    assert layout.read(sd, "potential")[0, 0] == data.energy[0]
    assert np.array_equal(layout.read(sd, "torque_left", "torque_right")[0], data.actuator_force)
    for part in PARTS:
        b = mujoco.mj_name2id(model, mujoco.mjtObj.mjOBJ_BODY, part)
        velocity = np.empty(6)  # (angular, linear) at the part's CoM, in W
        mujoco.mj_objectVelocity(model, data, mujoco.mjtObj.mjOBJ_BODY, b, velocity, 0)
        np.testing.assert_allclose(layout.read(sd, f"w_{part}")[0], velocity[:3], atol=1e-12)
        np.testing.assert_allclose(layout.read(sd, f"v_{part}")[0], velocity[3:], atol=1e-12)
        axes = np.empty(9)
        mujoco.mju_quat2Mat(axes, layout.read(sd, f"q_{part}")[0])
        np.testing.assert_allclose(axes, data.ximat[b], atol=1e-12)
    found = {int(c.geom1) for c in data.contact[: data.ncon]} | {
        int(c.geom2) for c in data.contact[: data.ncon]
    }
    for geom in CONTACT_GEOMS:
        g = mujoco.mj_name2id(model, mujoco.mjtObj.mjOBJ_GEOM, geom)
        assert (layout.read(sd, f"touch_{geom}")[0, 0] > 0) == (g in found), geom
    # The kinetic energy from the part sensors is MuJoCo's own 1/2 qvel^T M qvel.
    assert kinetic_energy(model, sd)[0] == pytest.approx(data.energy[1], rel=1e-12)


def test_contact_sensors_see_each_part():
    """The poses above touch the ground with the body box, then with both wings."""
    m, model = MODELS["variant"]
    layout = SensorLayout.of(model)
    names = [f"touch_{g}" for g in CONTACT_GEOMS]
    upright, _ = _sensor_state(model, m, (0.0, 0.0, -0.001, 0.0, 0.0, 0.0), (0.3, 0.5), 3)
    flipped, _ = _sensor_state(model, m, (0.0, 0.0, 0.0296, math.pi, 0.0, 0.0), (0.0, 0.0), 3)
    assert list(layout.read(upright.sensordata[None], *names)[0] > 0) == [True, False, False]
    assert list(layout.read(flipped.sensordata[None], *names)[0] > 0) == [False, True, True]


def _kinetic_reference(model, sensordata):
    """The kinetic energy term by term with numpy.cross, each part's sensors read by name."""
    layout = SensorLayout.of(model)
    names = [name[2:] for name in layout.columns if name.startswith("v_")]
    parts = np.stack([layout.read(sensordata, f"v_{b}", f"w_{b}", f"q_{b}") for b in names], 1)
    bodies = [mujoco.mj_name2id(model, mujoco.mjtObj.mjOBJ_BODY, b) for b in names]
    v, w, q = parts[..., 0:3], parts[..., 3:6], parts[..., 6:10]
    qw, qv = q[..., :1], q[..., 1:]
    t = 2.0 * np.cross(-qv, w)
    w_local = w + qw * t + np.cross(-qv, t)
    lin = 0.5 * (model.body_mass[bodies] * (v**2).sum(-1)).sum(-1)
    rot = 0.5 * (model.body_inertia[bodies] * w_local**2).sum(-1).sum(-1)
    return lin + rot


@pytest.mark.parametrize("name", sorted(MODELS))
def test_the_parts_found_once_give_the_kinetic_energy_bit_for_bit(name):
    """PartInertia, looked up once per batch, gives kinetic_energy to the last bit, and so does
    the term-by-term reference with numpy.cross, on random sensor rows."""
    _, model = MODELS[name]
    sd = np.random.default_rng(7).normal(size=(50, model.nsensordata))
    parts = PartInertia.of(model)
    assert parts.columns.shape == (len(PARTS), 10)
    assert np.array_equal(parts.kinetic_energy(sd), kinetic_energy(model, sd))
    assert np.array_equal(parts.kinetic_energy(sd), _kinetic_reference(model, sd))
