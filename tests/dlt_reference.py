"""Plain reference of the DLT triangulation (docs/tracking.md): one point, one frame at a time.

A loop over frames and points that builds each point's equations from the views that saw it and
solves them with ``numpy.linalg.lstsq``, for tests and benchmarks/bench_tracking.py to check
:func:`selfright.trials.dlt.triangulate` against.
"""

from __future__ import annotations

import math

import numpy as np


def triangulate_point(uv: np.ndarray, coefficients: np.ndarray) -> tuple[np.ndarray, float]:
    """One point from its views: (X, Y, Z) and the RMS reprojection residual (px).

    ``uv`` has shape (n_cameras, 2) with NaN for a camera that did not see the point;
    ``coefficients`` shape (n_cameras, 11). Fewer than 2 views give NaN.
    """
    rows, rhs, used = [], [], []
    for c, (u, v) in enumerate(uv):
        if not (math.isfinite(u) and math.isfinite(v)):
            continue
        L = coefficients[c]
        rows.append([L[0] - u * L[8], L[1] - u * L[9], L[2] - u * L[10]])
        rows.append([L[4] - v * L[8], L[5] - v * L[9], L[6] - v * L[10]])
        rhs += [u - L[3], v - L[7]]
        used.append(c)
    if len(used) < 2:
        return np.full(3, np.nan), math.nan
    x = np.linalg.lstsq(np.array(rows), np.array(rhs), rcond=None)[0]
    squares = []
    for c in used:
        L = coefficients[c]
        d = L[8] * x[0] + L[9] * x[1] + L[10] * x[2] + 1.0
        u = (L[0] * x[0] + L[1] * x[1] + L[2] * x[2] + L[3]) / d
        v = (L[4] * x[0] + L[5] * x[1] + L[6] * x[2] + L[7]) / d
        squares.append((u - uv[c, 0]) ** 2 + (v - uv[c, 1]) ** 2)
    return x, math.sqrt(sum(squares) / len(squares))


def triangulate(pixels: np.ndarray, coefficients: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Every point of every frame: points (n_frames, n_points, 3), residual (n_frames, n_points).

    ``pixels`` has shape (n_cameras, n_frames, n_points, 2).
    """
    n_frames, n_points = pixels.shape[1:3]
    points = np.full((n_frames, n_points, 3), np.nan)
    residual = np.full((n_frames, n_points), np.nan)
    for f in range(n_frames):
        for p in range(n_points):
            points[f, p], residual[f, p] = triangulate_point(pixels[:, f, p], coefficients)
    return points, residual
