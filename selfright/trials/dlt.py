"""The 11-parameter DLT: camera models, projection and least-squares triangulation (docs/tracking.md).

A camera calibrated by the direct linear transformation maps a world point ``(X, Y, Z)`` to the
pixel ``(u, v)`` by 11 coefficients ``L1 ... L11``:

.. math:: u = \\frac{L_1 X + L_2 Y + L_3 Z + L_4}{L_9 X + L_{10} Y + L_{11} Z + 1}, \\quad
          v = \\frac{L_5 X + L_6 Y + L_7 Z + L_8}{L_9 X + L_{10} Y + L_{11} Z + 1}

that is the 3 x 4 camera matrix ``P = [[L1 L2 L3 L4], [L5 L6 L7 L8], [L9 L10 L11 1]]`` scaled so
that ``P[2, 3] = 1``. The world unit is the calibration's (DLTdv calibrations are usually in mm).
A point seen by two or more cameras is triangulated by linear least squares, as DLTdv does:
each view gives two equations linear in ``(X, Y, Z)``, and the normal equations of all views
are solved for every point and frame at once. The reprojection residual of a point is the RMS,
over the views that saw it, of the distance (px) between the observed pixel and the reprojected
one.
"""

from __future__ import annotations

import warnings
from dataclasses import dataclass

import numpy as np

from selfright.errors import InputError, check_data_bound, check_positive_int, check_range

N_COEFFICIENTS = 11
"""Coefficients per camera of the DLT."""

SINGULAR_RTOL = 1e-9
"""Smallest ``|det M| / |M|^3`` (M the left 3 x 3 block of the camera matrix, Frobenius norm)
of a camera that is not singular; also the smallest distance between two camera centres, as a
fraction of the largest centre distance from the origin, for two cameras to be distinct."""

MEDIAN_FILTER_MAX = 1001
"""Longest median-filter window (frames)."""


@dataclass(frozen=True, eq=False)  # holds arrays, so == is identity
class Reconstruction:
    """Triangulated points of a multi-camera recording (docs/tracking.md).

    Attributes
    ----------
    points : ndarray, shape (n_frames, n_points, 3)
        World positions, in the unit of the DLT calibration; NaN where fewer than 2 cameras saw
        the point or the views do not fix it.
    residual_px : ndarray, shape (n_frames, n_points)
        RMS reprojection residual over the views used (px); NaN where ``points`` is.
    n_views : ndarray of int, shape (n_frames, n_points)
        Cameras that saw each point in each frame (finite u and v).
    """

    points: np.ndarray  # (n_frames, n_points, 3) calibration unit, NaN where not triangulated
    residual_px: np.ndarray  # (n_frames, n_points) px, RMS over the views used
    n_views: np.ndarray  # (n_frames, n_points) int, cameras with finite (u, v)


def camera_matrix(coefficients: object) -> np.ndarray:
    """The 3 x 4 camera matrix(es) of DLT coefficients (module docstring).

    Parameters
    ----------
    coefficients : array_like, shape (11,) or (n_cameras, 11)
        ``L1 ... L11`` of each camera.

    Returns
    -------
    ndarray, shape (3, 4) or (n_cameras, 3, 4)
        With ``P[2, 3] = 1``.
    """
    L = np.asarray(coefficients, dtype=float)
    if L.shape[-1:] != (N_COEFFICIENTS,):
        raise InputError(f"DLT coefficients must have 11 per camera, got shape {L.shape}")
    ones = np.ones(L.shape[:-1] + (1,))
    return np.concatenate([L, ones], axis=-1).reshape(L.shape[:-1] + (3, 4))


def dlt_from_camera_matrix(projection: object) -> np.ndarray:
    """The 11 DLT coefficients of a 3 x 4 camera matrix ``P ~ K [R | t]`` (module docstring).

    Parameters
    ----------
    projection : array_like, shape (3, 4)
        The camera matrix, to any scale; ``P[2, 3]`` (the world origin's depth) must not be 0.

    Returns
    -------
    ndarray, shape (11,)
        ``P.ravel()[:11] / P[2, 3]``.
    """
    P = np.asarray(projection, dtype=float)
    if P.shape != (3, 4) or not np.all(np.isfinite(P)):
        raise InputError(f"projection must be a finite 3 x 4 matrix, got shape {P.shape}")
    if abs(P[2, 3]) <= SINGULAR_RTOL * np.linalg.norm(P):
        raise InputError(
            "projection has P[2, 3] = 0 (the world origin in the camera's focal plane); "
            "move the world origin in front of the camera"
        )
    return P.ravel()[:N_COEFFICIENTS] / P[2, 3]


def check_dlt(coefficients: object) -> np.ndarray:
    """Validated DLT coefficients of two or more cameras (docs/tracking.md).

    Parameters
    ----------
    coefficients : array_like, shape (n_cameras, 11)
        ``L1 ... L11`` of each camera, n_cameras >= 2.

    Returns
    -------
    ndarray, shape (n_cameras, 11)
        The coefficients as floats.

    Raises
    ------
    InputError
        A wrong shape, a non-finite coefficient or one beyond
        :data:`~selfright.errors.DATA_MAX` (docs/inputs.md), a singular camera (its left 3 x 3 block of the
        camera matrix has ``|det| <= SINGULAR_RTOL |M|^3``), or two cameras at the same centre.
    """
    L = np.asarray(coefficients, dtype=float)
    if L.ndim != 2 or L.shape[1] != N_COEFFICIENTS or L.shape[0] < 2:
        raise InputError(
            f"DLT coefficients must have shape (n_cameras >= 2, 11), got {L.shape}; "
            "triangulation needs two or more cameras"
        )
    if not np.all(np.isfinite(L)):
        raise InputError("DLT coefficients must be finite numbers")
    check_data_bound("DLT coefficients", L)
    P = camera_matrix(L)
    M = P[:, :, :3]
    det = np.linalg.det(M)
    scale = np.linalg.norm(M, axis=(1, 2)) ** 3
    for c in range(L.shape[0]):
        if not abs(det[c]) > SINGULAR_RTOL * scale[c]:
            raise InputError(
                f"DLT coefficients of camera {c + 1} are singular (L1-L3, L5-L7, L9-L11 "
                "linearly dependent): not a camera calibration"
            )
    centres = -np.linalg.solve(M, P[:, :, 3:])[:, :, 0]
    reach = max(float(np.max(np.linalg.norm(centres, axis=1))), 1.0)
    for a in range(len(centres)):
        for b in range(a + 1, len(centres)):
            if np.linalg.norm(centres[a] - centres[b]) <= SINGULAR_RTOL * reach:
                raise InputError(
                    f"DLT coefficients of cameras {a + 1} and {b + 1} put both at the same "
                    "centre; triangulation needs cameras at different places"
                )
    return L


def project(coefficients: object, points: object) -> np.ndarray:
    """Pixels of world points in each camera (module docstring).

    Parameters
    ----------
    coefficients : array_like, shape (n_cameras, 11)
        DLT coefficients.
    points : array_like, shape (..., 3)
        World points (calibration unit); NaN gives NaN pixels.

    Returns
    -------
    ndarray, shape (n_cameras, ..., 2)
        ``(u, v)`` in px.
    """
    L = np.atleast_2d(np.asarray(coefficients, dtype=float))
    X = np.asarray(points, dtype=float)
    if X.shape[-1:] != (3,):
        raise InputError(f"points must have shape (..., 3), got {X.shape}")
    P = camera_matrix(L)
    h = np.einsum("cij,...j->c...i", P[:, :, :3], X) + P[:, :, 3].reshape(
        (len(L),) + (1,) * (X.ndim - 1) + (3,)
    )
    with np.errstate(divide="ignore", invalid="ignore"):
        return h[..., :2] / h[..., 2:3]


def triangulate(pixels: object, coefficients: object) -> Reconstruction:
    """Least-squares triangulation of every point and frame from two or more cameras.

    For camera c with coefficients L and pixel (u, v), the two equations

    .. math:: (L_1 - u L_9) X + (L_2 - u L_{10}) Y + (L_3 - u L_{11}) Z = u - L_4

    (and the same with ``L5 ... L8`` and v) of every camera that saw the point are solved by
    their normal equations. A view with a NaN in u or v is left out; a point with fewer than 2
    views, or whose views do not fix it (a point on the line through two camera centres), is
    NaN (docs/tracking.md).

    Parameters
    ----------
    pixels : array_like, shape (n_cameras, n_frames, n_points, 2)
        Observed ``(u, v)`` (px), NaN where a camera did not see the point.
    coefficients : array_like, shape (n_cameras, 11)
        DLT coefficients (:func:`check_dlt`).

    Returns
    -------
    Reconstruction
    """
    L = check_dlt(coefficients)
    uv = np.asarray(pixels, dtype=float)
    if uv.ndim != 4 or uv.shape[0] != L.shape[0] or uv.shape[3] != 2:
        raise InputError(
            f"pixels must have shape ({L.shape[0]}, n_frames, n_points, 2), one camera per "
            f"set of DLT coefficients, got {uv.shape}"
        )
    if np.any(np.isinf(uv)):
        raise InputError("pixels must be finite or NaN (not seen), got inf")
    check_data_bound("pixels", uv)
    seen = np.all(np.isfinite(uv), axis=3)  # (C, F, P)
    u = np.where(seen, uv[..., 0], 0.0)[..., None]
    v = np.where(seen, uv[..., 1], 0.0)[..., None]
    w = seen[..., None].astype(float)
    shape = (L.shape[0], 1, 1, 3)
    a_u = (L[:, 0:3].reshape(shape) - u * L[:, 8:11].reshape(shape)) * w
    a_v = (L[:, 4:7].reshape(shape) - v * L[:, 8:11].reshape(shape)) * w
    b_u = (u[..., 0] - L[:, 3, None, None]) * w[..., 0]
    b_v = (v[..., 0] - L[:, 7, None, None]) * w[..., 0]
    normal = np.einsum("cfpi,cfpj->fpij", a_u, a_u) + np.einsum("cfpi,cfpj->fpij", a_v, a_v)
    rhs = np.einsum("cfpi,cfp->fpi", a_u, b_u) + np.einsum("cfpi,cfp->fpi", a_v, b_v)
    n_views = seen.sum(axis=0)
    det = np.linalg.det(normal)
    trace = np.trace(normal, axis1=2, axis2=3)
    solvable = (n_views >= 2) & (det > SINGULAR_RTOL * (trace / 3.0) ** 3)
    points = np.full(normal.shape[:2] + (3,), np.nan)
    points[solvable] = np.linalg.solve(normal[solvable], rhs[solvable][..., None])[..., 0]
    residual = reprojection_residual(uv, L, points)
    return Reconstruction(points, residual, n_views)


def reprojection_residual(
    pixels: np.ndarray, coefficients: np.ndarray, points: np.ndarray
) -> np.ndarray:
    """RMS over the cameras that saw each point of the reprojection error (px).

    Parameters
    ----------
    pixels : ndarray, shape (n_cameras, n_frames, n_points, 2)
        Observed ``(u, v)`` (px), NaN where not seen.
    coefficients : ndarray, shape (n_cameras, 11)
        DLT coefficients.
    points : ndarray, shape (n_frames, n_points, 3)
        World points (calibration unit), NaN where not triangulated.

    Returns
    -------
    ndarray, shape (n_frames, n_points)
        ``sqrt(mean over the views of |project(X) - (u, v)|^2)``; NaN where ``points`` is NaN.
    """
    error = np.sum((project(coefficients, points) - pixels) ** 2, axis=3)  # (C, F, P)
    seen = np.isfinite(error)
    with np.errstate(invalid="ignore", divide="ignore"):
        mean = np.where(seen, error, 0.0).sum(axis=0) / seen.sum(axis=0)
    out: np.ndarray = np.sqrt(mean)
    out[~np.all(np.isfinite(points), axis=2)] = np.nan
    return out


def median_filter(points: object, window: int) -> np.ndarray:
    """Running median of each coordinate over ``window`` frames, NaN-aware (docs/tracking.md).

    The median at frame k is taken over the finite values of frames ``k - window // 2`` to
    ``k + window // 2`` (fewer at the ends); a frame that is NaN stays NaN, so that gaps are not
    filled.

    Parameters
    ----------
    points : array_like, shape (n_frames, ...)
        The series, frames first.
    window : int
        Odd window length (frames), in [1, :data:`MEDIAN_FILTER_MAX`]; 1 leaves the series as
        it is.

    Returns
    -------
    ndarray, the shape of ``points``
    """
    window = check_positive_int("median filter window", window, lo=1, hi=MEDIAN_FILTER_MAX)
    if window % 2 == 0:
        raise InputError(f"median filter window must be odd (frames), got {window}")
    x = np.asarray(points, dtype=float)
    if window == 1 or x.shape[0] == 0:
        return x.copy()
    half = window // 2
    pad = np.full((half,) + x.shape[1:], np.nan)
    padded = np.concatenate([pad, x, pad], axis=0)
    windows = np.lib.stride_tricks.sliding_window_view(padded, window, axis=0)
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", RuntimeWarning)  # an all-NaN window: NaN
        out: np.ndarray = np.nanmedian(windows, axis=-1)
    out[np.isnan(x)] = np.nan
    return out


def reconstruct(pixels: object, coefficients: object, median_window: int = 1) -> Reconstruction:
    """Triangulate a recording, then median-filter the points (docs/tracking.md).

    Parameters
    ----------
    pixels : array_like, shape (n_cameras, n_frames, n_points, 2)
        Observed ``(u, v)`` (px), NaN where not seen.
    coefficients : array_like, shape (n_cameras, 11)
        DLT coefficients.
    median_window : int
        Odd window (frames) of :func:`median_filter` on the world points; 1: no filter.

    Returns
    -------
    Reconstruction
        ``points`` filtered; ``residual_px`` that of the unfiltered triangulation.
    """
    check_positive_int("median filter window", median_window, lo=1, hi=MEDIAN_FILTER_MAX)
    raw = triangulate(pixels, coefficients)
    if median_window == 1:
        return raw
    return Reconstruction(median_filter(raw.points, median_window), raw.residual_px, raw.n_views)


def pinhole_dlt(
    position: object,
    target: object,
    focal_length_px: float,
    principal_point_px: tuple[float, float] = (640.0, 512.0),
) -> np.ndarray:
    """DLT coefficients of an ideal pinhole camera that looks from ``position`` at ``target``.

    The camera matrix is ``P = K [R | -R c]`` with ``K = [[f, 0, u0], [0, f, v0], [0, 0, 1]]``
    and the camera's z axis along ``target - position``, its x axis horizontal (image u to the
    right, v downwards), as virtual cameras of a simulated trial or a test need
    (docs/tracking.md).

    Parameters
    ----------
    position, target : array_like, shape (3,)
        Camera centre c and the point it looks at (calibration unit, world frame, Z up). The
        viewing direction must not be vertical.
    focal_length_px : float
        Focal length f (px), > 0.
    principal_point_px : (float, float)
        Principal point (u0, v0) (px).

    Returns
    -------
    ndarray, shape (11,)
    """
    c = np.asarray(position, dtype=float)
    look = np.asarray(target, dtype=float) - c
    f = check_range("focal_length_px", focal_length_px, 0.0, None, lo_open=True, unit="px")
    if c.shape != (3,) or look.shape != (3,) or not np.all(np.isfinite(look)):
        raise InputError("position and target must be 3 finite coordinates each")
    z = look / np.linalg.norm(look)
    x = np.cross(z, [0.0, 0.0, 1.0])
    if np.linalg.norm(x) < 1e-6:
        raise InputError("the camera must not look straight up or down (its x axis is horizontal)")
    x /= np.linalg.norm(x)
    R = np.stack([x, np.cross(z, x), z])
    u0, v0 = principal_point_px
    K = np.array([[f, 0.0, u0], [0.0, f, v0], [0.0, 0.0, 1.0]])
    return dlt_from_camera_matrix(K @ np.hstack([R, (-R @ c)[:, None]]))
