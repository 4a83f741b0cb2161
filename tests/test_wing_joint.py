"""The wing joint's options (docs/roll.md): each against the closed form of its joint axes, in
the landscape's shape and in the compiled MuJoCo model, and the mirror symmetry of a left-right
swap in the shape and in a simulated trial.

References: Rodrigues' rotation about an axis through a point, written out here vector by vector
(independent of the package's matrices), and the hinge axes and pivots of each option written
as literals from its definition (docs/roll.md, examples/morphologies/).
"""

from __future__ import annotations

import math
from pathlib import Path

import mujoco
import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from selfright import presets
from selfright.errors import InputError
from selfright.geometry.morphology import from_toml_dict, to_toml_dict, unit_wing_axis
from selfright.geometry.shape import (
    N_PHI,
    N_PSI,
    body_box_corners,
    shape_points,
    total_com,
    wing_hinge,
    wing_pose,
    wing_shell_mesh,
)
from selfright.sim.model import ModelIndex, build_model, to_mjcf
from selfright.sim.rollout import run_trials
from selfright.sim.trial import TrialSpec
from selfright.trials.spec import Variation

DEG = math.pi / 180.0
EXAMPLES = Path(__file__).resolve().parent.parent / "examples" / "morphologies"
ROBOT = presets.get("robot-100g")


def _example(tag: str, mass: str = "100g"):
    return presets.read(EXAMPLES / f"robot-{mass}-{tag}.toml").morphology


OBLIQUE = _example("oblique-axis")
FRONT = _example("front-halves")
RIM = _example("rim-roll-pivot")
# The oblique hinge with a coupled roll on top: every term of the joint at once.
OBLIQUE_ROLL = OBLIQUE.replace(name="oblique-roll", roll_per_pitch=0.5, roll_axis_y=0.01)

_A = np.array([-0.640, 0.763, 0.087]) / math.sqrt(0.640**2 + 0.763**2 + 0.087**2)
_C30, _S30 = math.cos(30 * DEG), math.sin(30 * DEG)


_X, _Z, _K = ROBOT.x_hinge, ROBOT.z_hinge, ROBOT.roll_axis_y
# Option -> side -> (hinge axis, hinge pivot, roll pivot), from each option's definition.
EXPECTED = {
    "robot-100g": {
        "left": ((0, 1, 0), (_X, 0, _Z), (_X, _K, _Z)),
        "right": ((0, 1, 0), (_X, 0, _Z), (_X, -_K, _Z)),
    },
    "oblique": {
        "left": (_A, (0.005, 0.015, 0.032), (0.005, 0.0, 0.032)),
        "right": (_A * [-1, 1, -1], (0.005, -0.015, 0.032), (0.005, 0.0, 0.032)),
    },
    "front-halves": {
        "left": ((0, _C30, -_S30), (0.005, 0.0, 0.032), (0.005, 0.0, 0.032)),
        "right": ((0, _C30, _S30), (0.005, 0.0, 0.032), (0.005, 0.0, 0.032)),
    },
    "rim-roll-pivot": {
        "left": ((0, 1, 0), (0.005, 0.0, 0.032), (0.005, 0.065, 0.032)),
        "right": ((0, 1, 0), (0.005, 0.0, 0.032), (0.005, -0.065, 0.032)),
    },
    "oblique-roll": {
        "left": (_A, (0.005, 0.015, 0.032), (0.005, 0.01, 0.032)),
        "right": (_A * [-1, 1, -1], (0.005, -0.015, 0.032), (0.005, -0.01, 0.032)),
    },
}
OPTIONS = {
    "robot-100g": ROBOT,
    "oblique": OBLIQUE,
    "front-halves": FRONT,
    "rim-roll-pivot": RIM,
    "oblique-roll": OBLIQUE_ROLL,
}
SIDES = ("left", "right")


def _rodrigues_point(p: np.ndarray, k: np.ndarray, q: np.ndarray, angle: float) -> np.ndarray:
    """Points p (n, 3) turned by ``angle`` about the unit axis k through q (Rodrigues)."""
    v = p - q
    c, s = math.cos(angle), math.sin(angle)
    return q + v * c + np.cross(k, v) * s + np.outer(v @ k, k) * (1.0 - c)


def _closed_form(name: str, side: str, theta: float) -> np.ndarray:
    """Option ``name``'s wing points at opening theta: the coupled roll, then the hinge."""
    m = OPTIONS[name]
    axis, pivot, roll_pivot = (np.asarray(v, dtype=float) for v in EXPECTED[name][side])
    roll_axis = np.array([1.0, 0.0, 0.0]) if side == "left" else np.array([-1.0, 0.0, 0.0])
    p, _ = wing_shell_mesh(m, side)
    p = _rodrigues_point(p, roll_axis, roll_pivot, m.roll_per_pitch * theta)
    return _rodrigues_point(p, axis, pivot, theta)


# -- the hinge of each option ----------------------------------------------------------------


@pytest.mark.parametrize("name", sorted(OPTIONS))
@pytest.mark.parametrize("side", SIDES)
def test_each_option_has_its_closed_form_hinge_axis_and_pivot(name, side):
    axis, pivot = wing_hinge(OPTIONS[name], side)
    want_axis, want_pivot, _ = EXPECTED[name][side]
    np.testing.assert_allclose(axis, want_axis, rtol=0, atol=1e-15)
    np.testing.assert_allclose(pivot, want_pivot, rtol=0, atol=1e-15)
    assert np.linalg.norm(axis) == pytest.approx(1.0, abs=1e-15)


@settings(max_examples=20, deadline=None)
@given(st.sampled_from(sorted(OPTIONS)), st.floats(0.0, 1.0), st.floats(0.0, 1.0))
def test_shape_points_of_each_option_match_rodrigues_closed_form(name, fl, fr):
    """Every wing point of the landscape's shape is its closed-form image (to 1e-14 m)."""
    m = OPTIONS[name]
    th = (fl * m.theta_wing_max, fr * m.theta_wing_max)
    pts = shape_points(m, *th)
    n = N_PSI * N_PHI
    np.testing.assert_array_equal(pts[:8], body_box_corners(m))
    for s, side in enumerate(SIDES):
        block = pts[8 + s * n : 8 + (s + 1) * n]
        np.testing.assert_allclose(block, _closed_form(name, side, th[s]), rtol=0, atol=1e-14)


@pytest.mark.parametrize("name", ["oblique", "front-halves"])
def test_points_on_a_pure_hinge_stay_fixed(name):
    """Without a coupled roll the hinge line itself does not move (a revolute joint)."""
    m = OPTIONS[name]
    for side in SIDES:
        axis, pivot = wing_hinge(m, side)
        R, t = wing_pose(m, side, 0.9)
        for p in (pivot, pivot + 0.05 * axis, pivot - 0.03 * axis):
            np.testing.assert_allclose(R @ p + t, p, rtol=0, atol=1e-15)


def test_a_positive_opening_lifts_the_rear_vertex_of_every_option():
    for m in OPTIONS.values():
        rear = np.array([-m.D, 0.0, m.z_rim])
        for side in SIDES:
            R, t = wing_pose(m, side, 40 * DEG)
            assert (R @ rear + t)[2] > rear[2] + 0.01


# -- the MuJoCo model's joints ----------------------------------------------------------------


def _joint_in_body_frame(model, name: str) -> tuple[np.ndarray, np.ndarray]:
    """A joint's axis and position in B: from its wing body's frame through the body's pose."""
    j = mujoco.mj_name2id(model, mujoco.mjtObj.mjOBJ_JOINT, name)
    b = model.jnt_bodyid[j]
    R = np.empty(9)
    mujoco.mju_quat2Mat(R, model.body_quat[b])
    R = R.reshape(3, 3)
    return R @ model.jnt_axis[j], model.body_pos[b] + R @ model.jnt_pos[j]


@pytest.mark.parametrize("name", sorted(OPTIONS))
def test_the_compiled_model_hinges_are_the_options_axis_and_pivot(name):
    m = OPTIONS[name]
    model = build_model(m)
    for side in SIDES:
        want_axis, want_pivot, want_roll_pivot = EXPECTED[name][side]
        axis, pos = _joint_in_body_frame(model, f"pitch_{side}")
        np.testing.assert_allclose(axis, want_axis, rtol=0, atol=1e-12)
        # A joint's position is only defined along its axis up to a shift; MuJoCo keeps the
        # given point, so it must be the pivot itself.
        np.testing.assert_allclose(pos, want_pivot, rtol=0, atol=1e-12)
        axis, pos = _joint_in_body_frame(model, f"roll_{side}")
        np.testing.assert_allclose(axis, (1.0 if side == "left" else -1.0, 0, 0), atol=1e-12)
        np.testing.assert_allclose(pos, want_roll_pivot, rtol=0, atol=1e-12)


@pytest.mark.parametrize("name", sorted(OPTIONS))
def test_the_compiled_wing_geoms_after_kinematics_are_the_shape_points(name):
    """MuJoCo's joint chain at wing angles puts the mesh vertices where shape_points does."""
    m = OPTIONS[name]
    model = build_model(m)
    idx = ModelIndex.of(model)
    th = (25 * DEG, 62 * DEG)
    data = mujoco.MjData(model)
    data.qpos[0:7] = [0, 0, 0, 1, 0, 0, 0]  # B = W
    for s in range(2):
        data.qpos[idx.qpos_pitch[s]] = th[s]
        data.qpos[idx.qpos_roll[s]] = m.roll_per_pitch * th[s]
    mujoco.mj_kinematics(model, data)
    pts = shape_points(m, *th)
    n = N_PSI * N_PHI
    for s in range(2):
        g = idx.geom_wing[s]
        a, k = model.mesh_vertadr[s], model.mesh_vertnum[s]
        world = model.mesh_vert[a : a + k] @ data.geom_xmat[g].reshape(3, 3).T + data.geom_xpos[g]
        # MuJoCo stores mesh vertices in single precision.
        np.testing.assert_allclose(world, pts[8 + s * n : 8 + (s + 1) * n], rtol=0, atol=1e-7)


def test_the_default_joint_writes_the_lateral_axis_exactly():
    text = to_mjcf(ROBOT)
    assert 'axis="0 1 0"' in text and "-0 " not in text


# -- mirror symmetry --------------------------------------------------------------------------

_MIRROR = np.array([1.0, -1.0, 1.0])


@settings(max_examples=20, deadline=None)
@given(st.sampled_from(sorted(OPTIONS)), st.floats(0.0, 1.0), st.floats(0.0, 1.0))
def test_a_left_right_swap_mirrors_the_shape_and_the_com(name, fl, fr):
    m = OPTIONS[name]
    a, b = fl * m.theta_wing_max, fr * m.theta_wing_max
    n = N_PSI * N_PHI
    p, q = shape_points(m, a, b) * _MIRROR, shape_points(m, b, a)
    np.testing.assert_allclose(np.sort(p[:8], axis=0), np.sort(q[:8], axis=0), atol=0)
    np.testing.assert_allclose(p[8 : 8 + n], q[8 + n :], rtol=0, atol=1e-15)
    np.testing.assert_allclose(p[8 + n :], q[8 : 8 + n], rtol=0, atol=1e-15)
    np.testing.assert_allclose(total_com(m, a, b) * _MIRROR, total_com(m, b, a), atol=1e-15)


def test_equal_openings_are_symmetric_for_every_option():
    for m in OPTIONS.values():
        c = total_com(m, 50 * DEG, 50 * DEG)
        assert abs(c[1]) < 1e-15


@pytest.mark.parametrize(
    "name, theta_deg",
    [("robot-100g", (25, 35)), ("oblique", (25, 45)), ("oblique", (35, 65))],
)
def test_a_left_right_swap_mirrors_the_final_roll_and_keeps_the_outcome(name, theta_deg):
    """A short trial without variation and its mirror image: roll -> -roll, same outcome."""
    m = OPTIONS[name]
    a, b = theta_deg
    spec = TrialSpec(a * DEG, b * DEG, 125 * a / b * DEG, 125 * DEG, 0, Variation.none(), 2.0)
    r, s = run_trials(m, [spec, spec.mirrored()], n_threads=2)
    assert r.error is None and s.error is None
    assert r.metrics.outcome == s.metrics.outcome
    roll, mirrored = r.metrics.roll_body_final, s.metrics.roll_body_final
    assert abs(roll) > 2 * DEG  # the asymmetric opening does roll the body
    wrapped = math.remainder(roll + mirrored, 2 * math.pi)
    assert abs(wrapped) < 0.05 * DEG
    assert r.metrics.theta_body_final == pytest.approx(s.metrics.theta_body_final, abs=0.05 * DEG)


# -- the morphology option itself -------------------------------------------------------------


def test_wing_axis_is_normalised_and_kept_when_already_unit():
    m = ROBOT.replace(wing_axis=(0.0, 2.0, 0.0))
    assert m.wing_axis == (0.0, 1.0, 0.0)
    assert OBLIQUE.wing_axis == unit_wing_axis(OBLIQUE.wing_axis)  # idempotent
    assert OBLIQUE.replace(wing_axis=OBLIQUE.wing_axis) == OBLIQUE
    back = from_toml_dict(to_toml_dict(OBLIQUE))
    assert back == OBLIQUE and back.wing_axis == OBLIQUE.wing_axis


@pytest.mark.parametrize(
    "change, fragment",
    [
        ({"wing_axis": (0.0, 0.0, 0.0)}, "wing_axis must be a nonzero direction"),
        ({"wing_axis": (0.0, 1.0)}, "wing_axis must have 3 components"),
        ({"wing_axis": (0.0, math.nan, 1.0)}, "wing_axis_y must be a finite number"),
        ({"wing_axis": 1.0}, "wing_axis must have 3 components"),
        ({"wing_pivot": (0.0, 0.0, math.inf)}, "wing_pivot_z must be a finite number m"),
        ({"wing_pivot": (0.2, 0.0, 0.0)}, r"wing_pivot_x must be in \[-0.18, 0.18\]"),
        ({"wing_pivot": (0.0, 0.07, 0.0)}, r"wing_pivot_y must be in \[-0.065, 0.065\]"),
    ],
)
def test_bad_wing_joints_are_refused_in_one_line(change, fragment):
    with pytest.raises(InputError, match=fragment) as info:
        ROBOT.replace(**change)
    assert "\n" not in str(info.value)


def test_the_morphology_file_keys_of_the_wing_joint():
    doc = to_toml_dict(OBLIQUE)
    assert doc["wing_axis"] == list(OBLIQUE.wing_axis)
    assert doc["wing_pivot_m"] == [0.005, 0.015, 0.032]
    assert "wing_axis" not in to_toml_dict(ROBOT) and "wing_pivot_m" not in to_toml_dict(ROBOT)
    with pytest.raises(InputError, match="wing_pivot_m must be a list of 3 numbers"):
        from_toml_dict({**doc, "wing_pivot_m": [0.0, 0.0]})


@pytest.mark.parametrize("path", sorted(EXAMPLES.glob("*.toml")), ids=lambda p: p.stem)
def test_every_example_morphology_reads_and_its_twin_differs_only_in_mass(path):
    p = presets.read(path)
    assert p.name == path.stem
    assert "CANDIDATE" in path.read_text().split("\n\n")[0]
    tag = path.stem.split("-", 2)[2]
    twin = "robot-83g" if path.stem.startswith("robot-100g") else "robot-100g"
    other = presets.read(EXAMPLES / f"{twin}-{tag}.toml")
    base = presets.get(twin)
    assert other.morphology == p.morphology.replace(
        name=other.name, m_total=base.m_total, mu=base.mu
    )
    assert p.variation == other.variation  # the twins share one variation
