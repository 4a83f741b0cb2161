"""The structural options of docs/morphology.md: each at its default keeps today's model bit
for bit, each set changes the model as intended, and bad values are refused in one line."""

from __future__ import annotations

import hashlib
import math
from pathlib import Path

import mujoco
import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from selfright import presets
from selfright.errors import InputError
from selfright.geometry.morphology import STRUCTURE_OPTIONS, from_toml_dict, to_toml_dict
from selfright.geometry.shape import (
    N_PHI,
    N_PSI,
    N_ROUND,
    body_hull_points,
    body_profile,
    shape_points,
    total_com,
    wing_mass_properties,
    wing_roll,
    wing_roll_rate,
)
from selfright.models.falling import wing_kinetic_energy
from selfright.sim.model import ModelIndex, build_model, model_hash, to_mjcf
from selfright.sim.rollout import run_trials
from selfright.sim.trial import TrialSpec
from selfright.trials.spec import Variation
from selfright.units import DEG

ROOT = Path(__file__).resolve().parents[1]
ROBOT = presets.get("robot-83g")
PRESETS = ("robot-83g", "robot-100g", "cockroach", "study-planar-robot")
EXAMPLES = sorted((ROOT / "examples" / "morphologies").glob("*.toml"))
WITH_OPTIONS = {"robot-83g-oblique-rounded-front.toml", "robot-100g-oblique-rounded-front.toml"}
"""Example files that set a structural option (docs/roll.md): no model of before the options."""

GOLDEN_MUJOCO = "4.0.0"
GOLDEN_MJCF = {
    "robot-83g": "a03424024a66e421c3a7e292ec5d8808a00200d3f757a4565897343434852650",
    "robot-100g": "435be5afb2f20f96397585898bdcfc3269a96b52664a82f1b2697e97d2634451",
    "cockroach": "866b1c1c20fe66ffc0ac17ec83d49b6950fd6649b8d5bce4111c9dc125325367",
    "study-planar-robot": "f26db4ea8dfa7f90eb91c3b524559852eb9661321787282c6e105b1e7588e022",
    "robot-100g-front-halves.toml": "d7e11d89c3c07df2ef4de792847d6f5d8cd98697d36a19f94a1430cf2c956a92",
    "robot-100g-oblique-axis.toml": "2828cc67c9c92c0462f86fe53a060877d24c503fad30c0702d9735ea6efb9ccb",
    "robot-100g-oblique-joint-fit.toml": "78c409c87c991a45fdb9928d3fae81dd996df6d00c3cb114ff542ca8fc1e402f",
    "robot-100g-oblique-tilted.toml": "342cebb649fe09aeb346a4509562fbaf8c097b2bb11620a949441dd070ea5090",
    "robot-100g-pitch-then-roll.toml": "0a96d18ca1e5f163f9cb412d1e88a96a7f4fc0f0afbb215289e0c3679bf86228",
    "robot-100g-rim-roll-pivot.toml": "5423f108dda311e7d117a79b4002955828f7c6bd53ba46c6cb39bcaded89b560",
    "robot-83g-front-halves.toml": "0a469ca05a7598cdbddc831042cf648956a67a9eb45a81b57bfe47c61f9d6df9",
    "robot-83g-oblique-axis.toml": "6e1e1342890ddcdd1a1952252ba9fe50284eb8d7c14a6c1eb4ab950356a340f6",
    "robot-83g-oblique-joint-fit.toml": "65155f4bd87b4096351e54d32ebd86b720cbac39541d7e2f57c403135224c024",
    "robot-83g-oblique-tilted.toml": "f2e3dfdeadc470fb402c7987a1d4b9d97d658e88c76268afcf8f8924df35c680",
    "robot-83g-pitch-then-roll.toml": "3b3c0425ca5f630909ccdfed243b2f1ab92bc0702dd75d227fa45905fe3d9749",
    "robot-83g-rim-roll-pivot.toml": "e69362f0f4fe47dd5cfade46e1fe29a495db6a45c8658acf17d8cb8a42ecb205",
}
"""SHA-256 of the MJCF text of each preset and example morphology before the structural options
existed (MuJoCo 4.0.0)."""


def _morphologies():
    for name in PRESETS:
        yield name, presets.get(name)
    for path in EXAMPLES:
        if path.name not in WITH_OPTIONS:
            yield path.name, presets.read(path).morphology


# -- the defaults keep today's model ------------------------------------------------------------


@pytest.mark.skipif(mujoco.__version__ != GOLDEN_MUJOCO, reason="golden MJCF of another MuJoCo")
@pytest.mark.parametrize(
    "name, m", list(_morphologies()), ids=lambda v: v if isinstance(v, str) else ""
)
def test_every_preset_and_example_writes_the_mjcf_of_before_the_options(name, m):
    assert all(getattr(m, f) is None for f in STRUCTURE_OPTIONS)
    assert hashlib.sha256(to_mjcf(m).encode()).hexdigest() == GOLDEN_MJCF[name]


@pytest.mark.parametrize(
    "neutral",
    [
        {"roll_quadratic": 0.0, "roll_cubic": 0.0, "roll_quartic": 0.0},
        {"body_front_chamfer": 0.0},
        {"body_front_radius": 0.0},
    ],
)
@pytest.mark.parametrize("name", ["robot-83g", "robot-100g", "cockroach"])
def test_neutral_values_of_the_geometric_options_are_the_default_model(name, neutral):
    m = presets.get(name)
    n = m.replace(**neutral)
    assert to_mjcf(n) == to_mjcf(m) and model_hash(n) == model_hash(m)
    for th in ((0.0, 0.0), (0.3, 0.9), (1.2, 0.4)):
        assert np.array_equal(shape_points(n, *th), shape_points(m, *th))
        assert np.array_equal(total_com(n, *th), total_com(m, *th))


def test_the_defaults_are_left_out_of_a_morphology_file():
    doc = to_toml_dict(ROBOT)
    assert not any(
        k.startswith(("roll_quadratic", "wing_root", "servo_series", "body_front")) for k in doc
    )
    assert from_toml_dict(doc) == ROBOT


# -- a. the roll as a polynomial of the pitch --------------------------------------------------

POLY = dict(roll_quadratic=0.3, roll_cubic=-0.1, roll_quartic=0.05)


def test_the_roll_polynomial_is_the_coupling_and_the_landscape_pose():
    m = ROBOT.replace(**POLY)
    k = ROBOT.roll_per_pitch
    assert m.roll_coef == (0.0, k, 0.3, -0.1, 0.05)
    th = 0.8
    assert wing_roll(m, th) == pytest.approx(k * th + 0.3 * th**2 - 0.1 * th**3 + 0.05 * th**4)
    h = 1e-6
    assert wing_roll_rate(m, th) == pytest.approx(
        (wing_roll(m, th + h) - wing_roll(m, th - h)) / (2 * h), rel=1e-7
    )
    model = build_model(m)
    for e in range(model.neq):
        np.testing.assert_array_equal(model.eq_data[e, 0:5], m.roll_coef)
    # MuJoCo's joint chain at (pitch, poly(pitch)) puts the wing meshes where the landscape does.
    idx = ModelIndex.of(model)
    data = mujoco.MjData(model)
    data.qpos[0:7] = [0, 0, 0, 1, 0, 0, 0]
    ths = (25 * DEG, 62 * DEG)
    for s in range(2):
        data.qpos[idx.qpos_pitch[s]] = ths[s]
        data.qpos[idx.qpos_roll[s]] = wing_roll(m, ths[s])
    mujoco.mj_kinematics(model, data)
    pts = shape_points(m, *ths)
    n = N_PSI * N_PHI
    for s in range(2):
        g = idx.geom_wing[s]
        a, c = model.mesh_vertadr[s], model.mesh_vertnum[s]
        world = model.mesh_vert[a : a + c] @ data.geom_xmat[g].reshape(3, 3).T + data.geom_xpos[g]
        np.testing.assert_allclose(world, pts[8 + s * n : 8 + (s + 1) * n], rtol=0, atol=1e-7)


def test_in_a_trial_the_roll_follows_the_polynomial_of_the_pitch():
    """Wings of negligible mass carry no load, so the soft coupling holds to 1e-6 rad at rest;
    loaded wings keep the coupling's compliance, as the proportional roll does."""
    m = ROBOT.replace(mu=0.0, **POLY)
    spec = TrialSpec(60 * DEG, 45 * DEG, 125 * DEG, 100 * DEG, 0, Variation.none(), 1.5)
    (r,) = run_trials(m, [spec])
    assert r.error is None
    want = np.vectorize(lambda t: wing_roll(m, t))(r.wing_angle[-20:])
    np.testing.assert_allclose(r.wing_roll[-20:], want, rtol=0, atol=1e-6)
    assert abs(r.wing_roll[-1, 0] - ROBOT.roll_per_pitch * r.wing_angle[-1, 0]) > 0.05


def test_the_opening_energy_takes_the_polynomial_roll_rate():
    m = ROBOT.replace(**POLY)
    assert wing_kinetic_energy(m, 0.0, 2.0) == pytest.approx(wing_kinetic_energy(ROBOT, 0.0, 2.0))
    assert wing_kinetic_energy(m, 0.9, 2.0) != pytest.approx(wing_kinetic_energy(ROBOT, 0.9, 2.0))


# -- b. and c. the compliant root and the series spring ----------------------------------------


UPRIGHT = (1.0, 0.0, 0.0, 0.0)
NOSE_UP = (math.sqrt(0.5), 0.0, -math.sqrt(0.5), 0.0)  # B's x along the world's z


def _held(m, ctrl, quat=UPRIGHT, steps=3000):
    """The body held still in the air (a huge armature on its free joint), the wings free."""
    model = build_model(m)
    model.dof_armature[0:6] = 1e4
    data = mujoco.MjData(model)
    data.qpos[0:7] = [0, 0, 0.5, *quat]
    q0 = data.qpos[0:7].copy()
    data.ctrl[:] = ctrl
    for _ in range(steps):
        mujoco.mj_step(model, data)
        data.qpos[0:7] = q0
        data.qvel[0:6] = 0.0
    return model, data


def _joint(model, name):
    return mujoco.mj_name2id(model, mujoco.mjtObj.mjOBJ_JOINT, name)


def test_a_compliant_root_swings_under_the_wings_weight_by_its_statics():
    """Nose up, each wing hangs from its root, whose default axis is B's z: the weight swings
    the rear of each wing in toward the midline, as far as the spring lets it."""
    k = 0.05
    m = ROBOT.replace(wing_root_stiffness=k, wing_root_damping=0.002)
    model, data = _held(m, [0.0, 0.0], NOSE_UP)
    props = wing_mass_properties(ROBOT, "left")
    dx = props.com[0] - ROBOT.x_hinge
    dy = props.com[1] - ROBOT.roll_axis_y
    w = props.mass * 9.81
    q = 0.0
    for _ in range(200):  # k q = w (dx sin q + dy cos q): the weight's moment about B's z
        q = 0.5 * q + 0.5 * w * (dx * math.sin(q) + dy * math.cos(q)) / k
    got = [data.qpos[model.jnt_qposadr[_joint(model, f"root_{s}")]] for s in ("left", "right")]
    assert got[0] > 0.0 and got[1] > 0.0  # both rears swing inward: mirror images
    assert got[1] == pytest.approx(got[0], rel=1e-9)
    assert got[0] == pytest.approx(q, rel=0.02)  # the coupling's and the limit's give aside
    # Exactly: the spring balances the weight's moment about the root's axis at the pose reached.
    for side in ("left", "right"):
        j = _joint(model, f"root_{side}")
        b = model.jnt_bodyid[j]
        arm = data.xipos[b] - data.xanchor[j]
        moment = np.cross(arm, [0.0, 0.0, -model.body_mass[b] * 9.81]) @ data.xaxis[j]
        assert k * data.qpos[model.jnt_qposadr[j]] == pytest.approx(moment, rel=1e-4)
    # Upright, the weight has no moment about the vertical root axis: only the coupling's give.
    model, data = _held(m, [0.0, 0.0])
    assert abs(data.qpos[model.jnt_qposadr[_joint(model, "root_left")]]) < 0.01 * abs(q)


def test_a_series_spring_lets_the_wing_sag_below_the_servo():
    ks = 1.0
    m = ROBOT.replace(servo_series_stiffness=ks, servo_series_damping=0.002)
    model, data = _held(m, [30 * DEG, 30 * DEG])
    for side in ("left", "right"):
        j = _joint(model, f"series_{side}")
        q = data.qpos[model.jnt_qposadr[j]]
        assert q < -1e-3  # the wing's weight lowers its opening below the servo's
        mujoco.mj_forward(model, data)
        gravity = data.qfrc_bias[model.jnt_dofadr[j]]
        assert ks * q == pytest.approx(-gravity, rel=1e-3)
    assert model.dof_armature[model.jnt_dofadr[_joint(model, "pitch_left")]] == pytest.approx(1e-4)


def test_the_compliant_options_add_their_joints_and_keep_the_rest():
    m = ROBOT.replace(
        wing_root_stiffness=2.0,
        wing_root_axis=(0.0, 1.0, 1.0),
        servo_series_stiffness=3.0,
        servo_rotor_inertia=2e-4,
    )
    assert m.wing_root_axis == pytest.approx((0.0, math.sqrt(0.5), math.sqrt(0.5)))
    model = build_model(m)
    names = [model.joint(i).name for i in range(model.njnt)]
    assert names == [
        "root",
        "pitch_left",
        "series_left",
        "root_left",
        "roll_left",
        "pitch_right",
        "series_right",
        "root_right",
        "roll_right",
    ]
    assert model.jnt_stiffness[_joint(model, "series_left")] == 3.0
    assert model.jnt_stiffness[_joint(model, "root_right")] == 2.0
    np.testing.assert_allclose(
        model.jnt_axis[_joint(model, "root_right")], (0, 0.5**0.5, -(0.5**0.5))
    )
    spec = TrialSpec(70 * DEG, 70 * DEG, 125 * DEG, 125 * DEG, 0, Variation.none(), 2.0)
    (r,) = run_trials(m, [spec])
    assert r.error is None and r.metrics.outcome != "error"


# -- d. the chamfered or rounded body front -----------------------------------------------------


def _support_height(pts, com, up):
    """Height of the CoM above the ground when ``up`` (in B) points up: com . up - min p . up."""
    return float(com @ up - (pts @ up).min())


@pytest.mark.parametrize("option", ["body_front_chamfer", "body_front_radius"])
def test_a_bevelled_front_lowers_a_head_stand_on_its_front_edge(option):
    c = 0.4 * ROBOT.h_body
    m = ROBOT.replace(**{option: c})
    prof = body_profile(m)
    assert len(prof) == (6 if option == "body_front_chamfer" else 4 + 2 * N_ROUND)
    th = (70 * DEG, 70 * DEG)
    # Nose down, tipped onto the dorsal front edge: up is -(x + z) / sqrt 2 in B.
    up = -np.array([1.0, 0.0, 1.0]) / math.sqrt(2.0)
    before = _support_height(shape_points(ROBOT, *th)[:8], total_com(ROBOT, *th), up)
    after = _support_height(body_hull_points(m), total_com(m, *th), up)
    assert after < before - 0.1 * c
    # Upside down on the shell, or on the ventral face, the front edges do not matter.
    for up in (np.array([0.0, 0.0, -1.0]), np.array([0.0, 0.0, 1.0])):
        assert _support_height(shape_points(m, *th), total_com(m, *th), up) == pytest.approx(
            _support_height(shape_points(ROBOT, *th), total_com(ROBOT, *th), up)
        )


def test_the_simulated_body_is_the_landscapes_bevelled_hull():
    m = ROBOT.replace(body_front_radius=0.3 * ROBOT.h_body)
    model = build_model(m)
    g = mujoco.mj_name2id(model, mujoco.mjtObj.mjOBJ_GEOM, "body_box")
    assert model.geom_type[g] == mujoco.mjtGeom.mjGEOM_MESH
    data = mujoco.MjData(model)
    data.qpos[0:7] = [0, 0, 0, 1, 0, 0, 0]
    mujoco.mj_kinematics(model, data)
    mesh = model.geom_dataid[g]
    a, n = model.mesh_vertadr[mesh], model.mesh_vertnum[mesh]
    world = model.mesh_vert[a : a + n] @ data.geom_xmat[g].reshape(3, 3).T + data.geom_xpos[g]
    want = body_hull_points(m)
    assert len(world) == len(want)
    d = np.linalg.norm(world[:, None, :] - want[None, :, :], axis=-1).min(axis=1)
    assert d.max() < 1e-7
    np.testing.assert_array_equal(shape_points(m, 0.2, 0.3)[: len(want)], want)
    spec = TrialSpec(70 * DEG, 70 * DEG, 125 * DEG, 125 * DEG, 0, Variation.none(), 2.0)
    (r,) = run_trials(m, [spec])
    assert r.error is None and r.metrics.outcome != "error"


# -- bad input -----------------------------------------------------------------------------------


@pytest.mark.parametrize(
    "change, fragment",
    [
        ({"roll_quadratic": 5.0}, "roll_quadratic must be in [-4, 4] 1/rad"),
        ({"roll_cubic": math.nan}, "roll_cubic"),
        ({"roll_quartic": -4.5}, "roll_quartic must be in [-4, 4] 1/rad^3"),
        ({"wing_root_stiffness": 0.0}, "wing_root_stiffness must be in (0, 1e+06] N m/rad"),
        ({"wing_root_damping": 0.1}, "wing_root_damping needs wing_root_stiffness"),
        ({"wing_root_stiffness": 1.0, "wing_root_damping": -1.0}, "wing_root_damping must be in"),
        ({"wing_root_axis": (0.0, 0.0, 1.0)}, "wing_root_axis needs wing_root_stiffness"),
        (
            {"wing_root_stiffness": 1.0, "wing_root_axis": (1.0, 0.0, 0.2)},
            "wing_root_axis must be at least 30 deg from the roll axis (+x), got 11.3 deg",
        ),
        (
            {"wing_root_stiffness": 1.0, "wing_root_axis": (0.0, 1.0, 0.5)},
            "wing_root_axis must be at least 30 deg from the opening hinge, got 26.6 deg",
        ),
        (
            {"wing_root_stiffness": 1.0, "wing_root_axis": (0.0, 0.0, 0.0)},
            "wing_root_axis must be a",
        ),
        ({"servo_series_stiffness": -1.0}, "servo_series_stiffness must be in (0, 1e+06]"),
        ({"servo_series_damping": 0.1}, "servo_series_damping needs servo_series_stiffness"),
        ({"servo_rotor_inertia": 1e-4}, "servo_rotor_inertia needs servo_series_stiffness"),
        (
            {"servo_series_stiffness": 1.0, "servo_rotor_inertia": 0.0},
            "servo_rotor_inertia must be",
        ),
        ({"body_front_chamfer": 0.05}, "body_front_chamfer must be in [0, "),
        ({"body_front_radius": -0.001}, "body_front_radius must be in [0, "),
        ({"body_front_chamfer": 0.001, "body_front_radius": 0.001}, "not both"),
    ],
)
def test_bad_structural_options_are_refused_in_one_line(change, fragment):
    with pytest.raises(InputError) as info:
        ROBOT.replace(**change)
    text = str(info.value)
    assert fragment in text and "\n" not in text


def test_the_morphology_file_keys_of_the_options_carry_their_units():
    m = ROBOT.replace(
        **POLY,
        wing_root_stiffness=2.0,
        wing_root_damping=0.01,
        wing_root_axis=(0.0, 0.0, 1.0),
        servo_series_stiffness=3.0,
        servo_series_damping=0.02,
        servo_rotor_inertia=2e-4,
        body_front_chamfer=0.004,
    )
    doc = to_toml_dict(m)
    assert doc["roll_quadratic_per_rad"] == 0.3 and doc["roll_cubic_per_rad2"] == -0.1
    assert doc["roll_quartic_per_rad3"] == 0.05
    assert doc["wing_root_stiffness_N_m_per_rad"] == 2.0
    assert doc["wing_root_damping_N_m_s_per_rad"] == 0.01 and doc["wing_root_axis"] == [0, 0, 1]
    assert doc["servo_series_stiffness_N_m_per_rad"] == 3.0
    assert doc["servo_series_damping_N_m_s_per_rad"] == 0.02
    assert doc["servo_rotor_inertia_kg_m2"] == 2e-4 and doc["body_front_chamfer_m"] == 0.004
    assert from_toml_dict(doc) == m
    with pytest.raises(InputError, match="body_front_radius must be in"):
        from_toml_dict({**to_toml_dict(ROBOT), "body_front_radius_m": 1.0})
    with pytest.raises(InputError, match="wing_root_axis must be a list of 3 numbers"):
        from_toml_dict(
            {**to_toml_dict(ROBOT), "wing_root_stiffness_N_m_per_rad": 1.0, "wing_root_axis": 1.0}
        )


_OPTION_KEYS = [
    "roll_quadratic_per_rad",
    "roll_cubic_per_rad2",
    "roll_quartic_per_rad3",
    "wing_root_stiffness_N_m_per_rad",
    "wing_root_damping_N_m_s_per_rad",
    "servo_series_stiffness_N_m_per_rad",
    "servo_series_damping_N_m_s_per_rad",
    "servo_rotor_inertia_kg_m2",
    "body_front_chamfer_m",
    "body_front_radius_m",
]


@pytest.mark.parametrize("key", _OPTION_KEYS)
@pytest.mark.parametrize("value", ["stiff", math.inf])
def test_a_non_number_in_a_file_is_refused_naming_its_key(key, value):
    with pytest.raises(InputError, match=f"^{key} must be a finite"):
        from_toml_dict({**to_toml_dict(ROBOT), key: value})


@settings(max_examples=40, deadline=None)
@given(
    share=st.floats(0.0, 1.0),
    rounded=st.booleans(),
    direction=st.tuples(*[st.floats(-1.0, 1.0)] * 3).filter(lambda v: sum(x * x for x in v) > 1e-6),
)
def test_a_bevelled_body_lies_inside_its_box(share, rounded, direction):
    """The hull of a chamfered or rounded front never reaches beyond the box in any direction,
    and keeps the box's extent along x, y and z."""
    c = share * min(ROBOT.h_body / 2, ROBOT.l_body)
    m = ROBOT.replace(**{"body_front_radius" if rounded else "body_front_chamfer": c})
    pts, box = body_hull_points(m), body_hull_points(ROBOT)
    u = np.asarray(direction)
    assert (pts @ u).max() <= (box @ u).max() + 1e-15
    for axis in range(3):
        assert pts[:, axis].min() == box[:, axis].min() and pts[:, axis].max() == box[:, axis].max()


def test_a_left_right_swap_mirrors_a_trial_with_every_option_set():
    m = ROBOT.replace(
        **POLY,
        wing_root_stiffness=0.5,
        wing_root_damping=0.002,
        servo_series_stiffness=2.0,
        servo_series_damping=0.002,
        body_front_chamfer=0.004,
    )
    spec = TrialSpec(40 * DEG, 70 * DEG, 125 * 40 / 70 * DEG, 125 * DEG, 0, Variation.none(), 2.0)
    r, s = run_trials(m, [spec, spec.mirrored()], n_threads=2)
    assert r.error is None and s.error is None
    assert r.metrics.outcome == s.metrics.outcome
    wrapped = math.remainder(r.metrics.roll_body_final + s.metrics.roll_body_final, 2 * math.pi)
    assert abs(wrapped) < 0.05 * DEG
    assert r.metrics.theta_body_final == pytest.approx(s.metrics.theta_body_final, abs=0.05 * DEG)


def test_a_morphology_file_with_the_options_simulates_and_poses_the_landscape(tmp_path):
    import json

    import tomli_w
    from typer.testing import CliRunner

    from selfright.cli.app import app
    from selfright.models.landscape import robot_shape

    m = ROBOT.replace(
        name="options",
        **POLY,
        wing_root_stiffness=1.0,
        servo_series_stiffness=5.0,
        body_front_radius=0.005,
    )
    path = tmp_path / "options.toml"
    path.write_text(tomli_w.dumps(to_toml_dict(m)))
    args = ["simulate", "--morphology", str(path), "--theta-wing-deg", "60"]
    res = CliRunner().invoke(app, [*args, "--omega-wing-deg-s", "125", "--json"])
    assert res.exit_code == 0, res.output
    assert json.loads(res.stdout)["error"] is None
    # The landscape's robot is the bevelled hull with the polynomial roll.
    shape = robot_shape(m, 0.4, 0.9)
    np.testing.assert_allclose(shape.com, total_com(m, 0.4, 0.9), rtol=0, atol=1e-15)

    def rounded(points):
        return {tuple(p) for p in np.round(points, 12)}

    hull, bevelled, box = (
        rounded(shape.points),
        rounded(body_hull_points(m)),
        rounded(body_hull_points(ROBOT)),
    )
    assert bevelled & hull  # the rounded front's points are hull vertices
    assert not (box - bevelled) & hull  # the cut-off front corners are not
