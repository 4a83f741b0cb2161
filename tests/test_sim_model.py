"""Tests of the MuJoCo model (SPEC 6) against the morphology's own geometry (SPEC 2)."""

import os

os.environ.setdefault("MUJOCO_GL", "osmesa")

import math  # noqa: E402

import mujoco  # noqa: E402
import numpy as np  # noqa: E402
import pytest  # noqa: E402
from hypothesis import given, settings  # noqa: E402
from hypothesis import strategies as st  # noqa: E402

from selfright import presets  # noqa: E402
from selfright.errors import InputError  # noqa: E402
from selfright.geometry.morphology import total_com, wing_mass_properties, wing_pose  # noqa: E402
from selfright.sim.model import (  # noqa: E402
    SIDES,
    ModelIndex,
    SimOptions,
    build_model,
    model_hash,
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
    """Cross-model check: MuJoCo's joint chain moves each hull point as morphology.wing_pose."""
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


def test_mjcf_export_loads_from_a_file(tmp_path):
    text = to_mjcf(ROBOT)
    path = tmp_path / "robot.xml"
    path.write_text(text)
    loaded = mujoco.MjModel.from_xml_path(str(path))
    assert list(tmp_path.iterdir()) == [path]  # meshes inline, no side files
    assert loaded.nmesh == 2 and loaded.nq == 11 and loaded.nu == 2 and loaded.neq == 2
    assert np.array_equal(loaded.mesh_vert, MODELS["robot-83g"][1].mesh_vert)


def test_model_hash_identifies_the_model():
    h = model_hash(ROBOT)
    assert len(h) == 64 and h == model_hash(presets.get("robot-83g"))
    assert h != model_hash(ROBOT.replace(friction=0.7))
    assert h != model_hash(ROBOT, SimOptions(n_psi=20))


def test_roll_sense_lifts_outer_rims():
    """Positive roll lifts each wing's outer rim dorsally (SPEC 2), in the simulated model."""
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
