"""The 11-parameter DLT (docs/tracking.md): projection, triangulation, residuals, filtering."""

from __future__ import annotations

import math

import dlt_reference
import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from selfright.errors import InputError
from selfright.trials import dlt

# Two cameras about 0.6 m from a 0.2 m working volume, calibrated in mm, 2000 px focal length.
CAMERAS = np.stack(
    [
        dlt.pinhole_dlt([400.0, -500.0, 250.0], [0.0, 0.0, 30.0], 2000.0),
        dlt.pinhole_dlt([-450.0, -400.0, 300.0], [0.0, 0.0, 30.0], 2000.0),
    ]
)
THIRD = dlt.pinhole_dlt([0.0, 600.0, 350.0], [0.0, 0.0, 30.0], 1800.0)


def test_dlt_projection_is_the_pinhole_projection():
    # Golden: a camera at (0, -1, 0) looking along +Y with f = 1000 px maps (X, Y, Z) to
    # u = u0 + f X / (Y + 1), v = v0 - f Z / (Y + 1) (image v downwards, world Z up).
    L = dlt.pinhole_dlt([0.0, -1.0, 0.0], [0.0, 1.0, 0.0], 1000.0, (500.0, 400.0))
    uv = dlt.project(L[None], np.array([[0.2, 1.0, 0.1], [-0.3, 0.5, -0.2]]))[0]
    np.testing.assert_allclose(uv, [[600.0, 350.0], [300.0, 400.0 + 200.0 / 1.5]], rtol=1e-12)
    # The camera matrix of the coefficients is the same up to scale.
    P = dlt.camera_matrix(L)
    assert P.shape == (3, 4) and P[2, 3] == 1.0


points = st.lists(st.floats(-100.0, 100.0), min_size=3, max_size=3)


@settings(max_examples=60, deadline=None)
@given(x=points)
def test_noise_free_views_triangulate_exactly(x):
    uv = dlt.project(CAMERAS, np.array(x)[None, None])
    got = dlt.triangulate(uv, CAMERAS)
    np.testing.assert_allclose(got.points[0, 0], x, atol=1e-8)
    assert got.residual_px[0, 0] < 1e-8 and got.n_views[0, 0] == 2


def test_the_fast_triangulation_equals_the_per_point_reference():
    rng = np.random.default_rng(3)
    L = np.stack([*CAMERAS, THIRD])
    x = rng.uniform(-80.0, 80.0, (40, 5, 3))
    uv = dlt.project(L, x) + rng.normal(0.0, 0.5, (3, 40, 5, 2))
    uv[0, ::3, 1] = np.nan  # camera 1 misses point 1 in every third frame
    uv[1:, 5, 2] = np.nan  # point 2 of frame 5 seen by camera 1 only
    got = dlt.triangulate(uv, L)
    want_points, want_residual = dlt_reference.triangulate(uv, L)
    np.testing.assert_allclose(got.points, want_points, rtol=1e-9, atol=1e-9)
    np.testing.assert_allclose(got.residual_px, want_residual, rtol=1e-7, atol=1e-9)
    assert np.isnan(got.points[5, 2]).all() and got.n_views[5, 2] == 1
    assert got.n_views[0, 1] == 2 and np.isfinite(got.points[0, 1]).all()


def _jacobian(x: np.ndarray, L: np.ndarray) -> np.ndarray:
    """d X / d (u, v) of the triangulation at the noise-free pixels of ``x``: (3, 2 n_cameras)."""
    uv = dlt.project(L, x[None, None])
    J = np.empty((3, uv.size))
    h = 1e-4
    for k in range(uv.size):
        d = np.zeros(uv.size)
        d[k] = h
        plus = dlt.triangulate(uv + d.reshape(uv.shape), L).points[0, 0]
        minus = dlt.triangulate(uv - d.reshape(uv.shape), L).points[0, 0]
        J[:, k] = (plus - minus) / (2 * h)
    return J


def test_position_error_under_pixel_noise_is_the_propagated_noise():
    # Pixel noise sigma propagates to the position error by the Jacobian of the solution:
    # E|dX|^2 = sigma^2 tr(J J^T). With 2 cameras, 4 equations fix 3 unknowns, so the residual
    # has 1 degree of freedom: E sum of squared reprojection errors = sigma^2, and the RMS
    # over the 2 views has E residual^2 = sigma^2 / 2 (to first order).
    sigma, n = 0.5, 4000
    x = np.array([20.0, -10.0, 40.0])
    rng = np.random.default_rng(7)
    clean = dlt.project(CAMERAS, np.broadcast_to(x, (n, 1, 3)))
    got = dlt.triangulate(clean + rng.normal(0.0, sigma, clean.shape), CAMERAS)
    err2 = np.sum((got.points[:, 0] - x) ** 2, axis=1)
    J = _jacobian(x, CAMERAS)
    predicted = sigma**2 * np.trace(J @ J.T)
    assert np.mean(err2) == pytest.approx(predicted, rel=0.08)
    assert np.mean(got.residual_px**2) == pytest.approx(sigma**2 / 2, rel=0.08)
    assert math.sqrt(predicted) < 1.0  # mm: the set-up resolves the body's markers


def test_fewer_than_two_views_and_inf_pixels():
    uv = dlt.project(CAMERAS, np.zeros((2, 1, 3)))
    uv[1, 0] = np.nan
    got = dlt.triangulate(uv, CAMERAS)
    assert np.isfinite(got.points[1]).all() and np.isnan(got.points[0]).all()
    assert np.isnan(got.residual_px[0, 0]) and got.n_views[0, 0] == 1
    uv[0, 1, 0, 0] = np.inf
    with pytest.raises(InputError, match="finite or NaN"):
        dlt.triangulate(uv, CAMERAS)
    with pytest.raises(InputError, match="one camera per set"):
        dlt.triangulate(uv[:1], CAMERAS)


@pytest.mark.parametrize(
    "coefficients, fragment",
    [
        (np.zeros((2, 11)), "camera 1 are singular"),
        (np.stack([CAMERAS[0], np.r_[CAMERAS[0][:8], 0.0, 0.0, 0.0]]), "camera 2 are singular"),
        (np.stack([CAMERAS[0], 2 * CAMERAS[0] - CAMERAS[0]]), "same centre"),
        (CAMERAS[:1], "two or more cameras"),
        (np.ones((2, 10)), "shape (n_cameras >= 2, 11)"),
        (np.full((2, 11), np.nan), "finite"),
    ],
)
def test_bad_dlt_coefficients_are_refused(coefficients, fragment):
    with pytest.raises(InputError, match=None) as info:
        dlt.check_dlt(coefficients)
    assert fragment in str(info.value)


def test_median_filter_removes_a_spike_and_keeps_gaps():
    x = np.linspace(0.0, 1.0, 21)[:, None, None] * np.ones((1, 2, 3))
    x[10, 0, 2] += 5.0
    x[4, 1] = np.nan
    got = dlt.median_filter(x, 5)
    assert got[10, 0, 2] == pytest.approx(0.55)  # the spike is gone: 0.4 0.45 5.5 0.55 0.6
    assert np.isnan(got[4, 1]).all()  # the gap stays a gap
    np.testing.assert_allclose(got[13:19, 0], x[13:19, 0])  # a straight line is kept
    assert got[0, 0, 0] == pytest.approx(0.05)  # 3 frames at the start: (0, 0.05, 0.1)
    np.testing.assert_array_equal(dlt.median_filter(x, 1), x)
    with pytest.raises(InputError, match="odd"):
        dlt.median_filter(x, 4)
    with pytest.raises(InputError, match="median filter window"):
        dlt.median_filter(x, 0)


def test_reconstruct_filters_the_points_not_the_residuals():
    rng = np.random.default_rng(0)
    x = np.cumsum(rng.normal(0.0, 0.1, (30, 2, 3)), axis=0)
    uv = dlt.project(CAMERAS, x) + rng.normal(0.0, 0.3, (2, 30, 2, 2))
    raw = dlt.reconstruct(uv, CAMERAS)
    filtered = dlt.reconstruct(uv, CAMERAS, 3)
    np.testing.assert_array_equal(raw.residual_px, filtered.residual_px)
    np.testing.assert_allclose(filtered.points, dlt.median_filter(raw.points, 3))


def test_a_camera_matrix_with_the_origin_in_its_focal_plane_is_refused():
    with pytest.raises(InputError, match="focal plane"):
        dlt.dlt_from_camera_matrix(np.array([[1.0, 0, 0, 0], [0, 1, 0, 0], [0, 0, 1, 0]]))
