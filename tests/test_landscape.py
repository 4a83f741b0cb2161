"""Ellipsoid heading model (docs/heading.md) and full landscapes (docs/landscape.md)."""

from __future__ import annotations

import math

import landscape_reference as ref
import numpy as np
import pytest
from hypothesis import HealthCheck, assume, given, settings
from hypothesis import strategies as st

from selfright import presets
from selfright.errors import InputError
from selfright.geometry.shape import shape_points, total_com
from selfright.models import landscape
from selfright.models.landscape import (
    com_height,
    ellipsoid_shape,
    ellipsoid_support,
    energy_landscape,
    heading_barrier,
    heading_barrier_closed_form,
    heading_rotation,
    overturned_track,
    point_shape,
    robot_shape,
    up_direction,
)

DEG = math.pi / 180.0
A, B, C = 0.18, 0.13, 0.03  # docs/heading.md's values, taken as semi-axes (m)


@pytest.fixture(scope="module")
def ellipsoid():
    return ellipsoid_shape(A, B, C)


@pytest.fixture(scope="module")
def ellipsoid_landscape(ellipsoid):
    return energy_landscape(ellipsoid, resolution=2.0 * DEG)


# --- 5a: heading model ------------------------------------------------------------------------


def test_heading_model_end_points_are_the_spec_identities():
    res = heading_barrier(A, B, C, [0.0, math.pi])
    assert res.dz[0] == pytest.approx(B - C, abs=1e-12)  # rolling
    assert res.dz[1] == pytest.approx(A - C, abs=1e-12)  # pitching over the head


def test_numerical_heading_model_matches_the_closed_form():
    beta = np.radians(np.linspace(0.0, 360.0, 37))
    res = heading_barrier(A, B, C, beta)
    np.testing.assert_allclose(res.dz, res.dz_closed_form, atol=1e-10)
    np.testing.assert_allclose(res.t_peak, math.pi / 2, atol=1e-5)


@given(
    a=st.floats(0.02, 0.3),
    b=st.floats(0.02, 0.3),
    c=st.floats(0.005, 0.3),
    beta=st.floats(0.0, 2 * math.pi),
)
@settings(max_examples=40, deadline=None)
def test_closed_form_holds_for_any_ellipsoid(a, b, c, beta):
    res = heading_barrier(a, b, c, [beta], n_samples=721)
    assert res.dz[0] == pytest.approx(heading_barrier_closed_form(a, b, c, beta), abs=1e-9)
    assert res.dz[0] >= 0.0


@pytest.mark.parametrize("beta_deg", [0.0, 30.0, 90.0, 135.0, 180.0])
def test_a_half_turn_about_the_axis_changes_the_heading_by_beta(beta_deg):
    beta = beta_deg * DEG
    R = heading_rotation(beta, np.array([0.0, math.pi]))
    assert R[0] @ np.array([1.0, 0, 0]) == pytest.approx([1.0, 0.0, 0.0])
    assert (R[0].T @ np.array([0, 0, 1.0])) == pytest.approx([0.0, 0.0, -1.0])  # upside down
    x_end = R[1] @ np.array([1.0, 0, 0])
    assert math.atan2(x_end[1], x_end[0]) == pytest.approx(
        beta if beta <= math.pi else beta - 2 * math.pi, abs=1e-12
    )
    assert (R[1].T @ np.array([0, 0, 1.0]))[2] == pytest.approx(1.0)  # upright


def test_heading_model_rejects_bad_input():
    with pytest.raises(InputError, match="a must be"):
        heading_barrier(-1.0, B, C, [0.0])
    with pytest.raises(InputError, match="beta must"):
        heading_barrier(A, B, C, [float("nan")])
    with pytest.raises(InputError, match="beta must be in"):
        heading_barrier(A, B, C, [7.0])


# --- 5b: ellipsoid checks ---------------------------------------------------------------------


def test_ellipsoid_barrier_is_rolling_b_minus_c(ellipsoid_landscape):
    ls = ellipsoid_landscape
    assert ls.barrier == pytest.approx(B - C, abs=2e-4)
    assert ls.escape_barrier == pytest.approx(B - C, abs=2e-4)
    assert ls.ray_barrier >= ls.escape_barrier - 1e-15
    assert math.degrees(ls.heading_change) == pytest.approx(0.0, abs=1.0)
    assert ls.start[:2] == pytest.approx([0.0, -math.pi])
    assert ls.target[:2] == pytest.approx([0.0, 0.0])
    assert abs(ls.saddle[1]) == pytest.approx(math.pi / 2)  # on its side
    assert len(ls.minima) == 2


def test_ellipsoid_that_is_narrower_fore_aft_pitches_over_with_heading_180():
    # The path crosses the pole n = -x, where z hardly depends on roll; a finely sampled
    # surface keeps the facets' ripples from steering the descent lines there (with
    # n_lat = 48 the heading is 3 deg short of 180).
    ls = energy_landscape(ellipsoid_shape(B, A, C, n_lat=96, n_lon=192), resolution=3.0 * DEG)
    assert ls.barrier == pytest.approx(B - C, abs=2e-4)  # now the fore-aft semi-axis is B
    assert abs(ls.saddle[0]) == pytest.approx(math.pi / 2)  # standing on its nose or tail
    assert math.degrees(ls.heading_change) == pytest.approx(180.0, abs=1.0)


def test_pitch_only_path_gives_a_minus_c(ellipsoid, ellipsoid_landscape):
    ls = ellipsoid_landscape
    j = 0  # roll = -180 deg: pitch from upside down (0, -180) over the head to (180, -180)
    assert ls.roll[j] == pytest.approx(-math.pi)
    i0 = int(np.argmin(np.abs(ls.pitch)))
    column = ls.z_com[i0:, j]  # pitch 0 .. 178 deg
    assert column.max() - ls.z_com[i0, j] == pytest.approx(A - C, abs=2e-4)
    assert com_height(ellipsoid, math.pi, -math.pi) == pytest.approx(C, abs=1e-9)  # = upright


@pytest.mark.parametrize("beta_deg", [0.0, 45.0, 100.0, 180.0])
def test_section_at_a_fixed_axis_reproduces_the_heading_model(ellipsoid, beta_deg):
    beta = beta_deg * DEG
    t = np.linspace(0.0, math.pi, 181)
    n = heading_rotation(beta, t).transpose(0, 2, 1) @ np.array([0.0, 0.0, 1.0])
    pitch = -np.arcsin(np.clip(n[:, 0], -1, 1))
    roll = np.arctan2(n[:, 1], n[:, 2])
    z = com_height(ellipsoid, pitch, roll)
    exact = ellipsoid_support(A, B, C, n)
    # Inscribed samples (3.75 deg apart) sit at most about A (3.75 deg)^2 / 8 = 1e-4 m low.
    assert np.all(z <= exact + 1e-12)
    assert np.all(z >= exact - 2e-4)
    model = heading_barrier(A, B, C, [beta])
    assert z.max() - C == pytest.approx(model.dz[0], abs=2e-4)


def test_every_fixed_axis_path_is_at_least_the_minimax_barrier(ellipsoid_landscape):
    dz = heading_barrier(A, B, C, np.radians(np.arange(0, 361, 10))).dz
    assert np.all(dz >= ellipsoid_landscape.barrier - 2e-4)


# --- 5b: the vectorised code against the plain reference ---------------------------------------


def _random_shape(seed: int, n: int = 12) -> object:
    rng = np.random.default_rng(seed)
    pts = rng.normal(size=(n, 3)) * rng.uniform(0.5, 2.0, size=3)
    w = rng.random(n)
    return point_shape(pts, (w / w.sum()) @ pts)


@pytest.mark.parametrize("case", ["robot0", "robot45", "robot75", 1, 2, 3])
def test_vectorised_landscape_equals_the_reference_loop(case):
    if isinstance(case, str):
        th = float(case[5:]) * DEG
        shape = robot_shape(presets.get("robot-83g"), th, th, n_psi=8, n_phi=5)
    else:
        shape = _random_shape(case)
    z_ref = ref.landscape_grid(shape.points, shape.com, 10.0)
    barrier, escape, z0 = ref.barrier(z_ref)
    ls = energy_landscape(shape, resolution=10.0 * DEG, min_depth=0.0)
    np.testing.assert_allclose(ls.z_com, z_ref, atol=1e-12)
    assert ls.start[2] == pytest.approx(z0, abs=1e-12)
    assert ls.barrier == pytest.approx(barrier, abs=1e-12)
    assert ls.escape_barrier == pytest.approx(escape, abs=1e-12)


def test_hull_reduction_does_not_change_the_height():
    m = presets.get("robot-83g")
    th = 40 * DEG
    pts, com = shape_points(m, th, th), total_com(m, th, th)
    shape = robot_shape(m, th, th)
    assert len(shape.points) < len(pts)
    rng = np.random.default_rng(0)
    p, r = rng.uniform(-math.pi, math.pi, (2, 50))
    for pi, ri in zip(p, r, strict=True):
        assert com_height(shape, pi, ri) == pytest.approx(
            ref.com_height(pts, com, pi, ri), abs=1e-12
        )


@pytest.mark.parametrize("name", presets.NAMES)
@pytest.mark.parametrize(
    "resolution_deg", [pytest.param(0.25, marks=pytest.mark.slow), 1.0, 2.0, 30.0]
)
def test_tiled_grid_heights_equal_every_vertex_at_every_cell_to_the_bit(name, resolution_deg):
    # The heights from each tile's candidate vertices are the same products as over all of
    # them (docs/landscape.md), so they must agree bit for bit, not to a tolerance.
    m = presets.get(name)
    grid = landscape._sphere_grid(round(360 / resolution_deg))
    for th_l, th_r in ((0.0, 0.0), (0.5, 0.2), (m.theta_wing_max, m.theta_wing_max)):
        shape = robot_shape(m, th_l, th_r)
        assert len(shape.points) > landscape.FULL_PRODUCT_POINTS
        z = landscape._grid_heights(shape, grid)
        assert np.array_equal(z, landscape._grid_heights_all(shape, grid))


@settings(max_examples=15, deadline=None)
@given(seed=st.integers(0, 2**31 - 1), n=st.integers(40, 400), offset=st.floats(-2.0, 2.0))
def test_tiled_grid_heights_equal_every_vertex_for_random_convex_shapes(seed, n, offset):
    rng = np.random.default_rng(seed)
    pts = rng.normal(size=(n, 3)) * rng.uniform(0.01, 0.2, 3) + offset
    shape = point_shape(pts, pts.mean(axis=0))
    grid = landscape._sphere_grid(180)
    z = landscape._grid_heights(shape, grid)
    assert np.array_equal(z, landscape._grid_heights_all(shape, grid))


def test_up_direction_is_world_up_in_the_body_frame():
    rng = np.random.default_rng(3)
    for p, r in rng.uniform(-math.pi, math.pi, (20, 2)):
        n = up_direction(p, r)
        assert n == pytest.approx(ref.rotation(p, r).T @ np.array([0, 0, 1.0]), abs=1e-14)


# --- 5b: invariants over random convex shapes --------------------------------------------------

_n_points = st.integers(4, 30)
_scales = st.tuples(*[st.floats(0.1, 3.0)] * 3)


def _shape_from(seed: int, n: int, scales: tuple[float, float, float]):
    """A random convex point set with its CoM strictly inside (a positive mix of the points)."""
    rng = np.random.default_rng(seed)
    pts = rng.normal(size=(n, 3)) * np.array(scales)
    assume(np.linalg.matrix_rank(pts - pts.mean(0), tol=1e-6) == 3)
    w = rng.random(n) + 0.05
    return point_shape(pts, (w / w.sum()) @ pts)


@given(
    seed=st.integers(0, 2**32 - 1), n=_n_points, scales=_scales, depth=st.sampled_from([0.0, 1e-3])
)
@settings(max_examples=40, deadline=None, suppress_health_check=[HealthCheck.too_slow])
def test_barrier_invariants_over_random_convex_shapes(seed, n, scales, depth):
    shape = _shape_from(seed, n, scales)
    ls = energy_landscape(shape, resolution=6.0 * DEG, n_rays=90, min_depth=depth)
    assert np.all(ls.z_com >= -1e-12)
    assert ls.escape_barrier <= ls.ray_barrier + 1e-12
    assert np.all(ls.ray_peaks >= ls.escape_barrier - 1e-12)
    if ls.barrier > 0.0:
        assert ls.barrier >= ls.escape_barrier - 1e-12
    assert ls.path[-1] == pytest.approx(ls.target)
    # Neighbouring cells: each step turns the body by at most a diagonal grid step.
    n = up_direction(ls.path[:, 0], ls.path[:, 1])
    turn = np.arccos(np.clip(np.einsum("ij,ij->i", n[1:], n[:-1]), -1.0, 1.0))
    assert np.all(turn <= math.sqrt(2.0) * ls.resolution + 1e-9)
    if ls.barrier > 0.0:
        assert ls.path[0] == pytest.approx(ls.start)
        assert ls.path[:, 2].max() - ls.start[2] == pytest.approx(ls.barrier, abs=1e-12)
        assert ls.saddle[2] - ls.start[2] == pytest.approx(ls.barrier, abs=1e-12)
    else:  # it rolls down from upside down: the descent line (over merged shallow basins)
        assert ls.path[0, :2] == pytest.approx([0.0, -math.pi])
        assert np.all(np.diff(ls.path[:, 2]) <= depth + 1e-12)
    assert 0.0 <= ls.heading_change <= math.pi


@given(
    seed=st.integers(0, 2**32 - 1),
    n=_n_points,
    scales=_scales,
    p=st.floats(-math.pi, math.pi),
    r=st.floats(-math.pi, math.pi),
)
@settings(max_examples=50, deadline=None)
def test_landscape_is_periodic_and_covers_the_sphere_twice(seed, n, scales, p, r):
    shape = _shape_from(seed, n, scales)
    z = com_height(shape, p, r)
    assert z >= -1e-12
    assert com_height(shape, p + 2 * math.pi, r) == pytest.approx(z, abs=1e-12)
    assert com_height(shape, p, r - 2 * math.pi) == pytest.approx(z, abs=1e-12)
    assert com_height(shape, math.pi - p, r + math.pi) == pytest.approx(z, abs=1e-12)
    assert z == pytest.approx(ref.com_height(shape.points, shape.com, p, r), abs=1e-12)


def test_grid_landscape_holds_the_copy_symmetry():
    ls = energy_landscape(_random_shape(7), resolution=5.0 * DEG)
    n = len(ls.pitch)
    i = np.arange(n)
    copy = ls.z_com[(n // 2 - i) % n][:, (i + n // 2) % n]
    np.testing.assert_allclose(copy, ls.z_com, atol=1e-12)


# --- 5b: the winged robot ----------------------------------------------------------------------


@pytest.mark.parametrize("theta_deg", [0.0, 50.0, 75.0])
def test_symmetric_wings_give_a_roll_mirror_symmetric_landscape(theta_deg):
    th = theta_deg * DEG
    ls = energy_landscape(robot_shape(presets.get("robot-83g"), th, th), resolution=2.0 * DEG)
    n = len(ls.roll)
    mirror = ls.z_com[:, (-np.arange(n)) % n]
    np.testing.assert_allclose(mirror, ls.z_com, atol=1e-12)


def test_swapping_the_wings_mirrors_the_landscape():
    m = presets.get("robot-83g")
    a = energy_landscape(robot_shape(m, 30 * DEG, 70 * DEG), resolution=2.0 * DEG)
    b = energy_landscape(robot_shape(m, 70 * DEG, 30 * DEG), resolution=2.0 * DEG)
    n = len(a.roll)
    np.testing.assert_allclose(b.z_com, a.z_com[:, (-np.arange(n)) % n], atol=1e-12)
    assert b.barrier == pytest.approx(a.barrier, abs=1e-12)
    assert b.heading_change == pytest.approx(a.heading_change, abs=1e-9)


def test_robot_closed_wings_rest_on_the_shell_and_roll_lowers_the_open_barrier():
    # docs/morphology.md's starting body CoM, near above the shell's apex (the fitted one lies behind it).
    m = presets.get("robot-83g").replace(com_body=(-0.035, 0.0, 0.0125))
    closed = energy_landscape(robot_shape(m, 0.0, 0.0))
    # Upside down on the shell: the CoM sits about above the shell's dorsal point.
    top = m.z_rim + m.shell_height
    assert closed.start[2] == pytest.approx(top - total_com(m, 0.0, 0.0)[2], abs=5e-4)
    assert abs(closed.start[0]) < 3 * DEG
    assert closed.barrier > 0.02
    th = m.theta_wing_max
    with_roll = energy_landscape(robot_shape(m, th, th))
    no_roll = energy_landscape(robot_shape(m.replace(roll_per_pitch=0.0), th, th))
    assert with_roll.barrier < no_roll.barrier
    assert with_roll.barrier_energy == pytest.approx(m.m_total * 9.81 * with_roll.barrier)


def test_wing_angles_beyond_the_joint_limit_are_bad_input():
    m = presets.get("robot-83g")
    with pytest.raises(InputError, match="theta_L must be in"):
        robot_shape(m, 80 * DEG, 0.0)
    with pytest.raises(InputError, match="theta_R must be in"):
        robot_shape(m, 0.0, -0.1)


def test_bad_landscape_input():
    shape = _random_shape(0)
    with pytest.raises(InputError, match="resolution must divide 90"):
        energy_landscape(shape, resolution=7.0 * DEG)
    with pytest.raises(InputError, match="resolution must be a finite number"):
        energy_landscape(shape, resolution=float("nan"))
    with pytest.raises(InputError, match="resolution must be in"):
        energy_landscape(shape, resolution=45.0 * DEG)
    with pytest.raises(InputError, match="min_depth"):
        energy_landscape(shape, resolution=5.0 * DEG, min_depth=-1.0)
    with pytest.raises(InputError, match="com must lie inside"):
        point_shape(np.eye(3).tolist() + [[0, 0, 0]], [5.0, 5.0, 5.0])
    with pytest.raises(InputError, match="points must"):
        point_shape(np.array([[0.0, float("inf"), 0.0]]), [0.0, 0.0, 0.0])


def test_overturned_track_starts_on_the_shell_and_rises_as_the_wings_open():
    m = presets.get("robot-83g")
    tr = overturned_track(m, np.radians([0.0, 10.0, 20.0, 30.0]))
    assert tr.z_com[0] == pytest.approx(energy_landscape(robot_shape(m, 0, 0)).start[2], abs=1e-3)
    assert np.all(np.diff(tr.z_com) > 0.0)
    for th, p, r, z in zip(tr.theta_wing, tr.pitch, tr.roll, tr.z_com, strict=True):
        shape = robot_shape(m, th, th)
        assert com_height(shape, p, r) == pytest.approx(z, abs=1e-12)
    with pytest.raises(InputError, match="increasing"):
        overturned_track(m, [0.3, 0.1])
