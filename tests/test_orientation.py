"""The orientation conventions and the conversions between them (docs/conventions.md)."""

from __future__ import annotations

import math

import mujoco
import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st
from hypothesis.extra import numpy as hnp
from scipy.spatial.transform import Rotation

from selfright.errors import InputError
from selfright.geometry import orientation as o
from selfright.models import planar
from selfright.trials import analysis

DEG = math.pi / 180.0
ANGLES = st.floats(-2.0 * math.pi, 2.0 * math.pi, allow_nan=False)
PITCH_ROLL = st.floats(-math.pi, math.pi, allow_nan=False)
THETA_BODY = st.floats(-math.pi, math.pi, allow_nan=False).filter(lambda x: x > -math.pi)
QUATS = hnp.arrays(np.float64, 4, elements=st.floats(-1.0, 1.0)).filter(
    lambda q: np.linalg.norm(q) > 0.1
)
# Matrices and up vectors built from unit inputs: exact up to a few ulps.
TOL = 1e-12


def unit(q: np.ndarray) -> np.ndarray:
    return q / np.linalg.norm(q)


def assert_rotation(R: np.ndarray) -> None:
    R = np.asarray(R)
    eye = np.broadcast_to(np.eye(3), R.shape)
    np.testing.assert_allclose(np.swapaxes(R, -1, -2) @ R, eye, atol=TOL)
    np.testing.assert_allclose(np.linalg.det(R), 1.0, atol=TOL)


def tilted_from_upside_down(nose_up: float) -> np.ndarray:
    """Upside down, nose forward, then pitched nose-up by ``nose_up`` (rad) in the world."""
    return o.UPSIDE_DOWN @ o.rot_y(nose_up)


# ---------------------------------------------------------------------------------------------
# Rotation matrices


@settings(max_examples=60, deadline=None)
@given(ANGLES)
def test_body_axis_rotations_are_orthonormal_with_det_one(a):
    for rot in (o.rot_x, o.rot_y, o.rot_z):
        assert_rotation(rot(a))
    for rot in (o.rot_x, o.rot_y, o.rot_z):
        batch = rot(np.array([a, a / 2.0, -a]))
        assert batch.shape == (3, 3, 3)
        assert_rotation(batch)
        np.testing.assert_allclose(batch[0], rot(a), atol=1e-15)


def test_body_axis_rotations_turn_the_axes_the_right_way():
    """Golden values: a quarter turn about x takes y to z, about y takes z to x (nose down)."""
    x, y, z = np.eye(3)
    np.testing.assert_allclose(o.rot_x(math.pi / 2) @ y, z, atol=1e-15)
    np.testing.assert_allclose(o.rot_y(math.pi / 2) @ z, x, atol=1e-15)
    np.testing.assert_allclose(o.rot_y(math.pi / 2) @ x, -z, atol=1e-15)  # nose down
    np.testing.assert_allclose(o.rot_z(math.pi / 2) @ x, y, atol=1e-15)
    np.testing.assert_allclose(o.rot_x(math.pi), o.UPSIDE_DOWN, atol=1e-15)


@settings(max_examples=60, deadline=None)
@given(QUATS, ANGLES)
def test_rodrigues_is_the_axis_angle_rotation(q, t):
    k = unit(q[:3]) if np.linalg.norm(q[:3]) > 0.1 else np.array([0.0, 0.0, 1.0])
    R = o.rodrigues(k, np.array([math.sin(t)]), np.array([math.cos(t)]))[0]
    assert_rotation(R)
    np.testing.assert_allclose(R, Rotation.from_rotvec(t * k).as_matrix(), atol=TOL)
    many = o.rodrigues(np.stack([k, k]), np.full(2, math.sin(t)), np.full(2, math.cos(t)))
    np.testing.assert_array_equal(many[1], R)


# ---------------------------------------------------------------------------------------------
# Quaternions


@settings(max_examples=80, deadline=None)
@given(QUATS)
def test_quaternion_matrix_round_trips_in_both_orders(q):
    q = unit(q)
    R = o.quat_to_matrix(q)
    assert_rotation(R)
    np.testing.assert_allclose(R, Rotation.from_quat(q, scalar_first=True).as_matrix(), atol=TOL)
    back = o.matrix_to_quat(R)
    assert min(np.abs(back - q).max(), np.abs(back + q).max()) < TOL  # q and -q: one rotation
    xyzw = o.quat_wxyz_to_xyzw(q)
    np.testing.assert_array_equal(xyzw, [q[1], q[2], q[3], q[0]])
    np.testing.assert_array_equal(o.quat_xyzw_to_wxyz(xyzw), q)
    np.testing.assert_allclose(Rotation.from_quat(xyzw).as_matrix(), R, atol=TOL)  # scalar last
    np.testing.assert_allclose(o.rotation_from_quat(q).as_matrix(), R, atol=TOL)
    np.testing.assert_allclose(o.quat_from_rotation(o.rotation_from_quat(q)) @ q, 1.0, atol=TOL)


@settings(max_examples=40, deadline=None)
@given(QUATS)
def test_quaternion_matrix_is_mujocos_arithmetic_bit_for_bit(q):
    q = unit(q)
    out = np.empty(9)
    mujoco.mju_quat2Mat(out, q)
    np.testing.assert_array_equal(o.quat_to_matrix(q), out.reshape(3, 3))
    batch = o.quat_to_matrix(np.stack([q, -q, q]))
    assert batch.shape == (3, 3, 3)
    np.testing.assert_array_equal(batch[2], out.reshape(3, 3))


@settings(max_examples=60, deadline=None)
@given(QUATS, QUATS)
def test_quaternion_product_composes_b_first(a, b):
    a, b = unit(a), unit(b)
    ab = o.quat_multiply(a, b)
    np.testing.assert_allclose(
        o.quat_to_matrix(ab), o.quat_to_matrix(a) @ o.quat_to_matrix(b), atol=TOL
    )
    out = np.empty(4)
    mujoco.mju_mulQuat(out, a, b)
    np.testing.assert_array_equal(ab, out)
    assert o.quat_multiply(a, np.stack([b, b])).shape == (2, 4)


@settings(max_examples=60, deadline=None)
@given(ANGLES)
def test_axis_angle_quaternions_match_the_body_axis_rotations(t):
    for axis, rot in (((1.0, 0.0, 0.0), o.rot_x), ((0.0, 1.0, 0.0), o.rot_y), ((0, 0, 1), o.rot_z)):
        q = o.axis_angle_quat(axis, t)
        assert q.shape == (4,)
        np.testing.assert_allclose(np.linalg.norm(q), 1.0, atol=TOL)
        np.testing.assert_allclose(o.quat_to_matrix(q), rot(t), atol=TOL)
    np.testing.assert_array_equal(o.axis_angle_quat((0.0, 0.0, -1.0), 0.0), [1.0, 0.0, 0.0, 0.0])
    assert o.axis_angle_quat((1.0, 0.0, 0.0), np.zeros((2, 3))).shape == (2, 3, 4)


def test_quaternion_shapes_are_checked():
    with pytest.raises(InputError, match="quat must have shape"):
        o.quat_to_matrix([1.0, 0.0, 0.0])
    with pytest.raises(InputError, match="axis must have 3 components"):
        o.axis_angle_quat((1.0, 0.0), 0.5)
    with pytest.raises(InputError, match="matrix must have shape"):
        o.matrix_to_quat(np.eye(2))


# ---------------------------------------------------------------------------------------------
# The landscape's pitch and roll


def test_upright_and_upside_down_up_vectors():
    np.testing.assert_array_equal(o.up_direction(0.0, 0.0), [0.0, 0.0, 1.0])
    for roll in (math.pi, -math.pi):
        np.testing.assert_allclose(o.up_direction(0.0, roll), [0.0, 0.0, -1.0], atol=1e-15)
        np.testing.assert_allclose(o.up_direction(roll, 0.0), [0.0, 0.0, -1.0], atol=1e-15)
    # Golden value from the formula n = (-sin p, cos p sin r, cos p cos r) at (30, 60) deg.
    np.testing.assert_allclose(
        o.up_direction(30 * DEG, 60 * DEG), [-0.5, 0.75, math.sqrt(3.0) / 4.0], atol=1e-15
    )


@settings(max_examples=100, deadline=None)
@given(PITCH_ROLL, PITCH_ROLL)
def test_the_torus_covers_the_sphere_twice(p, r):
    n = o.up_direction(p, r)
    np.testing.assert_allclose(np.linalg.norm(n), 1.0, atol=TOL)
    np.testing.assert_allclose(o.up_direction(math.pi - p, r + math.pi), n, atol=TOL)
    pc, rc = o.pitch_roll_copy(p, r)
    assert -math.pi <= pc < math.pi and -math.pi <= rc < math.pi
    np.testing.assert_allclose(o.up_direction(pc, rc), n, atol=TOL)
    pd, rd = o.pitch_roll_copy(p * 180.0 / math.pi, r * 180.0 / math.pi, 180.0)  # degrees
    np.testing.assert_allclose([pd * DEG, rd * DEG], [pc, rc], atol=1e-9)


@settings(max_examples=60, deadline=None)
@given(PITCH_ROLL, PITCH_ROLL)
def test_up_direction_is_the_last_row_of_the_pitch_roll_rotation(p, r):
    R = o.pitch_roll_matrix(p, r)
    assert_rotation(R)
    np.testing.assert_allclose(R[2], o.up_direction(p, r), atol=TOL)
    np.testing.assert_allclose(R.T @ [0.0, 0.0, 1.0], o.up_direction(p, r), atol=TOL)


def test_wrap_angle_keeps_python_floats_and_the_half_open_range():
    w = o.wrap_angle(3.5 * math.pi)
    assert type(w) is float
    assert w == pytest.approx(-0.5 * math.pi)
    assert o.wrap_angle(math.pi) == -math.pi
    np.testing.assert_allclose(o.wrap_angle(np.array([190.0, -190.0]), 180.0), [-170.0, 170.0])


# ---------------------------------------------------------------------------------------------
# theta_body, elevation, heading


def test_theta_body_of_known_poses():
    assert o.theta_body(o.UPSIDE_DOWN) == pytest.approx(-90 * DEG, abs=1e-15)
    assert o.theta_body(o.rot_y(math.pi / 2)) == pytest.approx(0.0, abs=1e-15)  # on its head
    assert o.theta_body(np.eye(3)) == pytest.approx(90 * DEG, abs=1e-15)
    assert o.theta_body(o.rot_y(-math.pi / 2)) == pytest.approx(180 * DEG, abs=1e-15)  # on its tail


def test_theta_body_tells_nose_up_from_nose_down_where_the_elevation_cannot():
    up, down = tilted_from_upside_down(10 * DEG), tilted_from_upside_down(-10 * DEG)
    assert up[2, 0] > 0.0 > down[2, 0]  # x_B . Z: the nose is up in one, down in the other
    assert o.theta_body(up) == pytest.approx(-100 * DEG, abs=1e-12)
    assert o.theta_body(down) == pytest.approx(-80 * DEG, abs=1e-12)
    both = o.axis_elevation(np.stack([up, down]), 2)
    np.testing.assert_allclose(both, [-80 * DEG, -80 * DEG], atol=1e-12)


@settings(max_examples=60, deadline=None)
@given(QUATS)
def test_trial_theta_body_is_the_elevation_of_the_dorsal_axis(q):
    q = unit(q)
    R = o.quat_to_matrix(q)
    elevation = o.axis_elevation(Rotation.from_quat(q, scalar_first=True).as_matrix()[None], 2)
    np.testing.assert_array_equal(analysis.theta_body(q[None]), elevation)
    np.testing.assert_allclose(elevation[0], math.asin(np.clip(R[2, 2], -1, 1)), atol=1e-7)
    theta = o.theta_body(R)
    assert -math.pi < theta <= math.pi
    np.testing.assert_allclose(theta, o.theta_body_from_up(R.T @ [0.0, 0.0, 1.0]), atol=TOL)


@settings(max_examples=60, deadline=None)
@given(PITCH_ROLL, st.floats(-1.4, 1.4))
def test_heading_is_the_azimuth_of_the_fore_aft_axis(psi, tilt):
    R = o.rot_z(psi) @ o.rot_y(tilt)
    expected = math.atan2(math.sin(psi), math.cos(psi))
    assert o.heading(R) == pytest.approx(expected, abs=1e-12)
    np.testing.assert_allclose(o.heading(np.stack([R, R])), [expected, expected], atol=1e-12)


def test_heading_is_undefined_where_the_fore_aft_axis_is_vertical():
    on_its_head = o.rot_y(math.pi / 2)
    assert math.isnan(o.heading(on_its_head))
    assert np.isnan(o.heading(on_its_head[None])).all()
    assert not math.isnan(o.heading(on_its_head, undefined_below=0.0))


# ---------------------------------------------------------------------------------------------
# Conversions between the conventions


@settings(max_examples=100, deadline=None)
@given(THETA_BODY)
def test_planar_theta_body_and_landscape_pitch_roll_convert_both_ways(theta):
    p, r = o.pitch_roll_from_theta_body(theta)
    assert -math.pi / 2 <= p <= math.pi / 2 and r in (0.0, -math.pi)
    back = o.theta_body_from_pitch_roll(p, r)
    assert abs(o.wrap_angle(float(back - theta))) < 1e-12
    n = o.up_direction(p, r)
    np.testing.assert_allclose(n[[0, 2]], o.sagittal_up(theta), atol=TOL)
    np.testing.assert_allclose(n[1], 0.0, atol=1e-15)
    u = o.sagittal_up(theta)
    assert abs(o.wrap_angle(float(o.theta_body_from_sagittal_up(u[0], u[1]) - theta))) < 1e-12


def test_sagittal_landscape_states_have_the_table_angles():
    p = np.linspace(-math.pi / 2, math.pi / 2, 7)
    np.testing.assert_allclose(o.theta_body_from_pitch_roll(p, 0.0), math.pi / 2 - p, atol=TOL)
    np.testing.assert_allclose(
        o.theta_body_from_pitch_roll(p[1:-1], math.pi), p[1:-1] - math.pi / 2
    )
    assert o.theta_body_from_pitch_roll(0.0, -math.pi) == pytest.approx(-math.pi / 2)
    p0, r0 = o.pitch_roll_from_theta_body(-math.pi / 2)
    assert (float(p0), float(r0)) == (0.0, -math.pi)  # the landscape's upside-down start
    with pytest.raises(InputError, match="theta_body must lie in"):
        o.pitch_roll_from_theta_body(4.0)


@settings(max_examples=60, deadline=None)
@given(st.floats(0.0, math.pi / 2))
def test_falling_angle_and_planar_theta_body_invert_each_other(theta):
    phi = o.falling_angle_from_theta_body(theta)
    assert o.theta_body_from_falling_angle(phi) == theta
    batch = np.array([0.0, theta, math.pi / 2])
    np.testing.assert_array_equal(
        o.theta_body_from_falling_angle(o.falling_angle_from_theta_body(batch)), batch
    )


def test_falling_angle_rejects_poses_outside_the_fall():
    with pytest.raises(InputError, match="theta_body must lie in \\[0, pi/2\\]"):
        o.falling_angle_from_theta_body(-0.1)  # before vertical: still rising
    with pytest.raises(InputError, match="angle must lie in \\[0, pi/2\\]"):
        o.theta_body_from_falling_angle(2.0)


def test_planar_com_height_uses_the_sagittal_up_direction():
    """Cross-model check: h(theta) of a unit square about its centre, from u(theta)."""
    square = np.array([[-0.5, -0.5], [0.5, -0.5], [0.5, 0.5], [-0.5, 0.5]])
    theta = np.array([-90.0, -45.0, 0.0, 30.0, 90.0]) * DEG
    expected = (o.sagittal_up(theta) @ (-square).T).max(axis=-1)
    np.testing.assert_array_equal(planar.com_height(square, [0.0, 0.0], theta), expected)
    np.testing.assert_allclose(expected[[0, 2, 4]], 0.5, atol=1e-15)  # flat on a side
    np.testing.assert_allclose(expected[1], math.sqrt(0.5), atol=1e-15)  # on a corner
