"""One shape source (docs/morphology.md): the planar section, the landscape and the simulation
take their geometry from one parametrisation of the shell with one sampling."""

from __future__ import annotations

import inspect
import math

import mujoco
import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st
from scipy.spatial import ConvexHull, cKDTree

from selfright import presets
from selfright.geometry.shape import (
    N_ARC,
    N_PHI,
    N_PSI,
    body_box_corners,
    sagittal_section,
    shape_points,
    shell_surface,
    wing_mass_properties,
    wing_pose,
    wing_shell_mesh,
)
from selfright.models import landscape, planar
from selfright.sim.model import SIDES, ModelIndex, SimOptions, build_model, model_spec

PRESETS = tuple(presets.PRESETS)
# Every term of the wing transform: an offset roll axis and a different roll ratio.
VARIANT = presets.get("robot-83g").replace(name="variant", roll_per_pitch=0.7, roll_axis_y=0.012)
MORPHS = {name: presets.get(name) for name in PRESETS} | {"variant": VARIANT}
MODELS: dict[str, mujoco.MjModel] = {}
# MuJoCo stores mesh vertices in single precision (relative rounding 2**-24 of each coordinate,
# once as given and once after it moves the mesh to its principal frame): a few float32 steps of
# the robot's size bound every difference that rounding can make.
FLOAT32 = float(np.finfo(np.float32).eps)


def _model(name: str) -> mujoco.MjModel:
    if name not in MODELS:
        MODELS[name] = build_model(MORPHS[name])
    return MODELS[name]


def _tolerance(m) -> float:
    """Metres: four float32 steps of the robot's largest coordinate."""
    return 4.0 * FLOAT32 * float(np.abs(shape_points(m, 0.0, 0.0)).max())


# ---------------------------------------------------------------------------------------------
# One sampling, defined once


def test_every_consumer_defaults_to_the_one_sampling():
    assert (SimOptions().n_psi, SimOptions().n_phi) == (N_PSI, N_PHI) == (32, 12)
    for func in (wing_shell_mesh, shape_points, landscape.robot_shape):
        params = inspect.signature(func).parameters
        assert (params["n_psi"].default, params["n_phi"].default) == (N_PSI, N_PHI), func
    assert planar.DEFAULT_N_ARC == N_ARC == 160
    assert inspect.signature(sagittal_section).parameters["n_arc"].default == N_ARC


@pytest.mark.parametrize("name", PRESETS)
def test_the_landscape_shape_is_the_default_shape_points(name):
    m = MORPHS[name]
    th = (0.4 * m.theta_wing_max, 0.7 * m.theta_wing_max)
    shown = landscape.robot_shape(m, *th)
    pts = shape_points(m, *th)
    assert pts.shape == (8 + 2 * N_PSI * N_PHI, 3)
    hull = pts[ConvexHull(pts).vertices]
    assert sorted(map(tuple, shown.points)) == sorted(map(tuple, hull))


@pytest.mark.parametrize("name", sorted(MORPHS))
def test_shape_points_are_the_box_and_the_posed_wing_meshes(name):
    m = MORPHS[name]
    th = (0.3 * m.theta_wing_max, 0.8 * m.theta_wing_max)
    pts = shape_points(m, *th, n_psi=9, n_phi=4)
    assert np.array_equal(pts[:8], body_box_corners(m))
    for s, side in enumerate(SIDES):
        v, _ = wing_shell_mesh(m, side, 9, 4)
        R, t = wing_pose(m, side, th[s])
        assert np.array_equal(pts[8 + 36 * s : 8 + 36 * (s + 1)], v @ R.T + t)


# ---------------------------------------------------------------------------------------------
# The planar section is the dorsal ridge of the same shell


@pytest.mark.parametrize("name", PRESETS)
def test_sagittal_arc_is_the_dorsal_ridge_of_the_3d_shell(name):
    m = MORPHS[name]
    section = sagittal_section(m)
    assert section.wing.shape == (N_ARC + 1, 2)
    psi0 = math.acos(float(np.clip((m.D - m.L / 2) / (m.L / 2), -1.0, 1.0)))
    ridge = shell_surface(m, "left", np.linspace(math.pi, psi0, N_ARC), [math.pi / 2])[:, 0]
    assert np.array_equal(section.wing[:-1], ridge[:, [0, 2]])
    assert np.abs(ridge[:, 1]).max() < 1e-15 * m.W  # on the sagittal plane
    # At the 3D sampling, the arc is the last phi row of the collision mesh, rear vertex first.
    coarse = sagittal_section(m, N_PSI)
    verts, _ = wing_shell_mesh(m, "left")
    mesh_ridge = verts.reshape(N_PSI, N_PHI, 3)[::-1, -1]
    np.testing.assert_allclose(coarse.wing[:-1], mesh_ridge[:, [0, 2]], rtol=0, atol=1e-15)
    for side in SIDES:
        v, _ = wing_shell_mesh(m, side)
        np.testing.assert_array_equal(
            v.reshape(N_PSI, N_PHI, 3)[:, -1, [0, 2]], mesh_ridge[::-1, [0, 2]]
        )


def test_the_mesh_and_the_mass_properties_describe_one_surface():
    """A fine triangulation's area and area centroid converge to the thin-shell quadrature."""
    m = MORPHS["robot-83g"]
    v, tris = wing_shell_mesh(m, "left", 241, 121)
    a, b, c = v[tris[:, 0]], v[tris[:, 1]], v[tris[:, 2]]
    area = 0.5 * np.linalg.norm(np.cross(b - a, c - a), axis=1)
    centroid = (area[:, None] * (a + b + c) / 3.0).sum(0) / area.sum()
    props = wing_mass_properties(m, "left")
    np.testing.assert_allclose(centroid, props.com, rtol=0, atol=1e-5 * m.L)


# ---------------------------------------------------------------------------------------------
# The landscape's hull is the simulated collision hull


def _simulated_hull_points(name: str, theta_l: float, theta_r: float):
    """The compiled model's collision geometry in B at the wing angles.

    Returns the box corners (8, 3), each wing's mesh vertices (n, 3) and the vertices of each
    wing's convex hull as MuJoCo collides it (its mesh graph), all in metres.
    """
    m, model = MORPHS[name], _model(name)
    idx = ModelIndex.of(model)
    data = mujoco.MjData(model)
    data.qpos[0:7] = (0.0, 0.0, 0.0, 1.0, 0.0, 0.0, 0.0)  # B = W
    for s, th in enumerate((theta_l, theta_r)):
        data.qpos[idx.qpos_pitch[s]] = th
        data.qpos[idx.qpos_roll[s]] = m.roll_per_pitch * th
    mujoco.mj_kinematics(model, data)
    g = idx.geom_body
    signs = np.array([[x, y, z] for x in (-1, 1) for y in (-1, 1) for z in (-1, 1)], float)
    box = (signs * model.geom_size[g]) @ data.geom_xmat[g].reshape(3, 3).T + data.geom_xpos[g]
    meshes, hulls = [], []
    for g in idx.geom_wing:
        mesh = model.geom_dataid[g]
        start, n = model.mesh_vertadr[mesh], model.mesh_vertnum[mesh]
        local = model.mesh_vert[start : start + n].astype(float)
        verts = local @ data.geom_xmat[g].reshape(3, 3).T + data.geom_xpos[g]
        graph = model.mesh_graph[model.mesh_graphadr[mesh] :]
        numvert = graph[0]
        meshes.append(verts)
        hulls.append(verts[graph[2 + numvert : 2 + 2 * numvert]])  # vert_globalid
    return box, meshes, hulls


def _check_same_hull(name: str, theta_l: float, theta_r: float, as_sets: bool) -> None:
    m = MORPHS[name]
    tol = _tolerance(m)
    box, meshes, hulls = _simulated_hull_points(name, theta_l, theta_r)
    pts = shape_points(m, theta_l, theta_r)
    # The sampled points: the same points in the same order, to float32 storage.
    corners = pts[:8]
    np.testing.assert_allclose(
        box[np.lexsort(box.T)], corners[np.lexsort(corners.T)], rtol=0, atol=1e-15
    )
    for s in range(2):
        wing = pts[8 + s * N_PSI * N_PHI : 8 + (s + 1) * N_PSI * N_PHI]
        assert np.abs(meshes[s] - wing).max() < tol
    # The hulls: the landscape's vertices against those MuJoCo collides (box and mesh graphs).
    land = landscape.robot_shape(m, theta_l, theta_r).points
    sim = np.vstack([box, *hulls])
    sim = sim[ConvexHull(sim).vertices]
    for a, b in ((land, sim), (sim, land)):
        hull = ConvexHull(b)
        outside = a @ hull.equations[:, :3].T + hull.equations[:, 3]
        assert outside.max() < tol  # every vertex of one hull lies in the other
        if as_sets:
            assert cKDTree(b).query(a)[0].max() < tol  # ... and is a vertex of it


@pytest.mark.parametrize("name", sorted(MORPHS))
@pytest.mark.parametrize("angles_deg", [(25.0, 45.0), (45.0, 45.0), (10.0, 70.0)])
def test_landscape_hull_is_the_simulated_collision_hull(name, angles_deg):
    m = MORPHS[name]
    th = [min(math.radians(a), m.theta_wing_max) for a in angles_deg]
    _check_same_hull(name, *th, as_sets=True)


@pytest.mark.parametrize("name", sorted(MORPHS))
def test_landscape_hull_is_the_simulated_collision_hull_with_a_wing_closed(name):
    """With a wing closed, the shell's cut at x = 0 lies in the body box's front face.

    The cut's points inside that face are vertices of one hull or not depending on float32
    rounding, so the hulls are compared as polytopes (each one's vertices in the other).
    """
    m = MORPHS[name]
    _check_same_hull(name, 0.0, 0.0, as_sets=False)
    _check_same_hull(name, m.theta_wing_max, 0.0, as_sets=False)


@settings(max_examples=20, deadline=None)
@given(
    name=st.sampled_from(sorted(MORPHS)),
    fl=st.floats(0.02, 1.0),
    fr=st.floats(0.02, 1.0),
)
def test_landscape_hull_is_the_simulated_collision_hull_at_any_opening(name, fl, fr):
    m = MORPHS[name]
    _check_same_hull(name, fl * m.theta_wing_max, fr * m.theta_wing_max, as_sets=True)


def test_the_model_meshes_are_the_shell_samples_in_single_precision():
    """The MjSpec meshes hold the shell points themselves, rounded once to float32."""
    m = MORPHS["variant"]
    spec = model_spec(m)
    for side in SIDES:
        verts, _ = wing_shell_mesh(m, side)
        given_ = np.asarray(spec.mesh(f"shell_{side}").uservert, dtype=np.float32)
        assert len(verts) == N_PSI * N_PHI
        assert np.array_equal(given_, verts.astype(np.float32).ravel())
