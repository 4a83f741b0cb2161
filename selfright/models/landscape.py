"""Potential-energy landscapes of a rigid shape on flat ground (docs/landscape.md).

A body resting on flat ground touches it with its lowest point, so its CoM height is the
support function of the body in the world-up direction n seen in the body frame. Two models:

* the study's ellipsoid heading model (Li, Kessens, Fearing & Full 2017, Fig. 11): the barrier
  dz(beta) along a half turn about a horizontal axis that changes the heading by beta,
  numerically (:func:`heading_barrier`) and in closed form;
* the full pitch-roll landscape of any shape (:func:`energy_landscape`),

  .. math:: z_{CoM}(p, r) = n \\cdot c - \\min_i n \\cdot p_i, \\qquad
            n = (-\\sin p, \\cos p \\sin r, \\cos p \\cos r),

  with its basins, the exact minimax barrier from upside down to upright, the escape barrier,
  the ray-casting estimate and the heading change along the path; :func:`barrier_grid` maps the
  barriers over (theta_L, theta_R).

See docs/landscape.md for the derivations, the grid and the definitions of the barriers.
"""

from __future__ import annotations

import heapq
import math
from collections.abc import Sequence
from dataclasses import dataclass
from functools import lru_cache

import numpy as np
from scipy.optimize import minimize_scalar
from scipy.spatial import ConvexHull, QhullError

from selfright.errors import (
    MEMORY_BUDGET,
    InputError,
    check_finite,
    check_finite_array,
    check_memory,
    check_positive_int,
    check_range,
)
from selfright.geometry.morphology import G, Morphology
from selfright.geometry.orientation import (
    UPSIDE_DOWN,
    heading,
    pitch_roll_matrix,
    rodrigues,
    up_direction,
    wrap_angle,
)
from selfright.geometry.shape import N_PHI, N_PSI, shape_points, total_com
from selfright.units import DEG

SEMI_AXIS_RANGE = (1e-4, 10.0)
"""Valid range (m) of an ellipsoid's semi-axes, closed (docs/inputs.md): 0.1 mm to 10 m, the
scales of animals and robots. Far outside it the heights overflow or lose every digit of the
barrier (a semi-axis of 1e20 cm gave a barrier of 0)."""
MIN_DEPTH_MAX = 1.0
"""Largest ``min_depth`` (m) of :func:`energy_landscape` (docs/inputs.md)."""
N_SAMPLES_MAX = 1_000_000
"""Most rotation samples of :func:`heading_barrier` (docs/inputs.md)."""
BYTES_PER_CELL = 320
"""Peak memory (bytes) of :func:`energy_landscape` per cell of its half grid: about 280
measured (0.25 and 0.125 deg grids), with a margin (docs/inputs.md)."""
BYTES_PER_RAY_SAMPLE = 80
"""Memory (bytes) of the ray-casting estimate per ray and sample along it."""
BYTES_PER_SHAPE_POINT = 200
"""Memory (bytes) per sampled surface point while a shape's hull is built."""
TILE_ANGLE = 8.0 * DEG
"""Pitch extent (rad) of a tile of grid cells whose heights :func:`_grid_heights` computes from
the few hull vertices that can be lowest anywhere on it (the roll extent is twice this; at most
16 x 32 cells, at least 2 x 4)."""
FULL_PRODUCT_POINTS = 32
"""Hull vertices up to which :func:`_grid_heights` takes every vertex at every cell."""

# ---------------------------------------------------------------------------------------------
# The ellipsoid heading model


@dataclass(frozen=True)
class HeadingBarrier:
    """dz(beta) of the ellipsoid heading model (docs/landscape.md); lengths in m, angles in rad.

    Attributes
    ----------
    a, b, c : float
        Semi-axes (fore-aft, lateral, dorso-ventral), m.
    beta : ndarray, shape (n,)
        Heading changes, rad.
    dz : ndarray, shape (n,)
        Maximum CoM rise along the rotation, from the support function (numerical), m.
    dz_closed_form : ndarray, shape (n,)
        The closed form (docs/landscape.md), m.
    t_peak : ndarray, shape (n,)
        Rotation angle about the axis at which the CoM is highest, rad.
    """

    a: float
    b: float
    c: float
    beta: np.ndarray
    dz: np.ndarray
    dz_closed_form: np.ndarray
    t_peak: np.ndarray


def ellipsoid_support(a: float, b: float, c: float, n: np.ndarray) -> np.ndarray:
    """Support function ``h(n) = sqrt(a^2 n_x^2 + b^2 n_y^2 + c^2 n_z^2)`` (m).

    The height of the centre of an ellipsoid resting on the ground with world up ``n``.

    Parameters
    ----------
    a, b, c : float
        Semi-axes along x, y and z of the body frame (m).
    n : array_like, shape (..., 3)
        Unit directions in the body frame; the result has shape (...).
    """
    n = np.asarray(n, dtype=float)
    return np.sqrt((a * n[..., 0]) ** 2 + (b * n[..., 1]) ** 2 + (c * n[..., 2]) ** 2)


def heading_rotation(beta: float, t: np.ndarray) -> np.ndarray:
    """Body orientations ``R(t) = R_u(t) R_x(pi)`` of the heading model (docs/landscape.md).

    The body starts upside down with heading 0 and turns by ``t`` about the horizontal world
    axis ``u`` at ``beta / 2`` from its initial fore-aft axis. Returns the world-from-body
    rotations, shape (n, 3, 3).

    Parameters
    ----------
    beta : float
        Heading change of the half turn (rad).
    t : float or array_like, shape (n,)
        Rotation angles about ``u`` (rad); pi completes the half turn.
    """
    t = np.atleast_1d(np.asarray(t, dtype=float))
    u = np.array([math.cos(beta / 2.0), math.sin(beta / 2.0), 0.0])
    return rodrigues(u, np.sin(t), np.cos(t)) @ UPSIDE_DOWN


def _check_semi_axes(a: float, b: float, c: float) -> tuple[float, float, float]:
    lo, hi = SEMI_AXIS_RANGE
    return (
        check_range("a", a, lo, hi, unit="m"),
        check_range("b", b, lo, hi, unit="m"),
        check_range("c", c, lo, hi, unit="m"),
    )


def heading_barrier_closed_form(a: float, b: float, c: float, beta: np.ndarray) -> np.ndarray:
    """Closed-form dz(beta) (m) of the heading model (docs/landscape.md).

    Parameters
    ----------
    a, b, c : float
        Semi-axes (fore-aft, lateral, dorso-ventral) of the ellipsoid (m); not checked.
    beta : array_like, shape (n,)
        Heading changes (rad); the result has the same shape.
    """
    beta = np.asarray(beta, dtype=float)
    top = np.sqrt((a * np.sin(beta / 2.0)) ** 2 + (b * np.cos(beta / 2.0)) ** 2)
    return np.maximum(top, c) - c


def heading_barrier(
    a: float, b: float, c: float, beta: Sequence[float] | np.ndarray, *, n_samples: int = 361
) -> HeadingBarrier:
    """dz(beta) of the ellipsoid heading model, from the support function (the study's Fig. 11).

    For each beta the CoM height ``h(R(t)^T Z)`` is sampled at ``n_samples`` rotation angles
    ``t`` in [0, 180] deg, and the highest sample is refined by a bounded scalar search.

    Parameters
    ----------
    a, b, c : float
        Semi-axes (m), in :data:`SEMI_AXIS_RANGE` (docs/landscape.md on why the study's values
        are semi-axes).
    beta : array_like, shape (n,)
        Heading changes (rad), in [0, 2 pi].
    n_samples : int
        Samples of the rotation, in [3, :data:`N_SAMPLES_MAX`].
    """
    a, b, c = _check_semi_axes(a, b, c)
    betas = np.atleast_1d(check_finite_array("beta", beta, "rad")).astype(float)
    if betas.ndim != 1:
        raise InputError("beta must be a 1-D array of heading changes in rad")
    for x in betas:
        check_range("beta", x, 0.0, 2.0 * math.pi, unit="rad")
    n_samples = check_positive_int("n_samples", n_samples, lo=3, hi=N_SAMPLES_MAX)
    t = np.linspace(0.0, math.pi, n_samples)
    Z = np.array([0.0, 0.0, 1.0])
    dz = np.empty(betas.size)
    t_peak = np.empty(betas.size)
    for k, bt in enumerate(betas):

        def height(tt: np.ndarray, bt: float = bt) -> np.ndarray:
            n = heading_rotation(bt, tt).transpose(0, 2, 1) @ Z
            return ellipsoid_support(a, b, c, n)

        z = height(t)
        i = int(np.argmax(z))
        lo, hi = t[max(i - 1, 0)], t[min(i + 1, n_samples - 1)]
        best = minimize_scalar(
            lambda x: -height(np.array([x]))[0],
            bounds=(lo, hi),
            method="bounded",
            options={"xatol": 1e-12},
        )
        zb = -float(best.fun)
        if zb >= z[i]:
            dz[k], t_peak[k] = zb - c, float(best.x)
        else:
            dz[k], t_peak[k] = float(z[i]) - c, float(t[i])
    return HeadingBarrier(
        a=a,
        b=b,
        c=c,
        beta=betas,
        dz=dz,
        dz_closed_form=heading_barrier_closed_form(a, b, c, betas),
        t_peak=t_peak,
    )


# ---------------------------------------------------------------------------------------------
# Shapes


@dataclass(frozen=True)
class Shape:
    """A rigid shape for the landscape (docs/landscape.md).

    Attributes
    ----------
    points : ndarray, shape (n, 3)
        Vertices of the convex hull in the body frame (m).
    com : ndarray, shape (3,)
        Centre of mass in the body frame (m), inside the hull.
    mass : float
        Total mass (kg).
    label : str
        What the shape is, for figures and reports.
    """

    points: np.ndarray
    com: np.ndarray
    mass: float
    label: str = "shape"


def hull_vertices(points: np.ndarray) -> np.ndarray:
    """The vertices of the convex hull of ``points``, shape (k, 3).

    A flat or degenerate point set has no 3D hull; it is returned whole, which gives the same
    support function.

    Parameters
    ----------
    points : ndarray, shape (n, 3)
        Points (m).
    """
    try:
        return points[ConvexHull(points).vertices]
    except (QhullError, ValueError):
        return points


def point_shape(
    points: np.ndarray, com: np.ndarray, mass: float = 1.0, label: str = "points"
) -> Shape:
    """A :class:`Shape` from any point set and its CoM; only the hull's vertices are kept.

    Parameters
    ----------
    points : array_like, shape (n, 3)
        Surface points in the body frame (m), finite, n >= 1.
    com : array_like, shape (3,)
        Centre of mass in the body frame (m), inside the points' convex hull (else the CoM
        could sit below the ground).
    mass : float
        Total mass (kg), > 0.
    label : str
        What the shape is, for figures and reports.
    """
    pts = check_finite_array("points", points, "m")
    if pts.ndim != 2 or pts.shape[1] != 3 or pts.shape[0] < 1:
        raise InputError(f"points must have shape (n, 3) in m, got shape {pts.shape}")
    c = check_finite_array("com", com, "m")
    if c.shape != (3,):
        raise InputError(f"com must have 3 components (x, y, z) in m, got shape {c.shape}")
    mass = check_range("mass", mass, 0.0, None, lo_open=True, unit="kg")
    scale = float(np.ptp(pts, axis=0).max()) if pts.shape[0] > 1 else 0.0
    try:
        hull = ConvexHull(pts)
    except (QhullError, ValueError):
        hull = None
    if hull is not None:
        outside = hull.equations[:, :3] @ c + hull.equations[:, 3]
        if outside.max() > 1e-9 * max(scale, 1e-12):
            raise InputError("com must lie inside the convex hull of the points")
        verts = pts[hull.vertices]
    else:
        verts = pts
    return Shape(points=verts, com=c, mass=mass, label=label)


def robot_shape(
    m: Morphology, theta_L: float, theta_R: float, *, n_psi: int = N_PSI, n_phi: int = N_PHI
) -> Shape:
    """The robot at wing angles ``theta_L``, ``theta_R`` (rad) as a :class:`Shape`.

    The points are :func:`~selfright.geometry.shape.shape_points` (body box and both wing
    shells, ``n_psi`` x ``n_phi`` samples each; by default the simulation's own sampling, so
    that the landscape's hull is the simulated robot's collision hull), the CoM
    :func:`~selfright.geometry.shape.total_com`.

    Parameters
    ----------
    m : Morphology
        The robot.
    theta_L, theta_R : float
        Opening angles of the left and right wings (rad), each in [0, ``m.theta_wing_max``].
    n_psi, n_phi : int
        Samples of each wing shell along and around it, each >= 1.
    """
    for name, th in (("theta_L", theta_L), ("theta_R", theta_R)):
        check_range(name, th, 0.0, m.theta_wing_max, unit="rad")
    n_psi = check_positive_int("n_psi", n_psi, lo=1)
    n_phi = check_positive_int("n_phi", n_phi, lo=1)
    check_memory(
        f"n_psi = {n_psi} by n_phi = {n_phi} needs {2 * n_psi * n_phi} wing points",
        BYTES_PER_SHAPE_POINT * 2.0 * n_psi * n_phi,
        "use fewer samples",
    )
    pts = shape_points(m, theta_L, theta_R, n_psi=n_psi, n_phi=n_phi)
    label = f"{m.name}, theta_L = {theta_L / DEG:g} deg, theta_R = {theta_R / DEG:g} deg"
    return Shape(
        points=hull_vertices(pts), com=total_com(m, theta_L, theta_R), mass=m.m_total, label=label
    )


def ellipsoid_shape(
    a: float, b: float, c: float, *, mass: float = 1.0, n_lat: int = 48, n_lon: int = 96
) -> Shape:
    """A uniform ellipsoid with semi-axes a, b, c (m) centred on its CoM, as a sampled surface.

    The surface is sampled on a latitude-longitude grid of ``n_lat + 1`` x ``n_lon`` points
    that contains the six ends of the axes.

    Parameters
    ----------
    a, b, c : float
        Semi-axes along x, y and z (m), each in :data:`SEMI_AXIS_RANGE`.
    mass : float
        Total mass (kg), > 0.
    n_lat : int
        Latitude intervals from pole to pole, even, >= 2.
    n_lon : int
        Longitudes, a multiple of 4, >= 4.
    """
    a, b, c = _check_semi_axes(a, b, c)
    n_lat = check_positive_int("n_lat", n_lat, lo=2)
    n_lon = check_positive_int("n_lon", n_lon, lo=4)
    if n_lat % 2 or n_lon % 4:
        raise InputError("n_lat must be even and n_lon a multiple of 4")
    check_memory(
        f"n_lat = {n_lat} by n_lon = {n_lon} needs {(n_lat + 1) * n_lon} surface points",
        BYTES_PER_SHAPE_POINT * (n_lat + 1.0) * n_lon,
        "use fewer samples",
    )
    u = np.linspace(0.0, math.pi, n_lat + 1)
    v = 2.0 * math.pi * np.arange(n_lon) / n_lon
    U, V = np.meshgrid(u, v, indexing="ij")
    pts = np.stack(
        [a * np.sin(U) * np.cos(V), b * np.sin(U) * np.sin(V), c * np.cos(U)], -1
    ).reshape(-1, 3)
    pts = np.unique(np.round(pts, 15), axis=0)
    return Shape(
        points=hull_vertices(pts),
        com=np.zeros(3),
        mass=check_range("mass", mass, 0.0, None, lo_open=True, unit="kg"),
        label=f"ellipsoid {2 * a * 100:g} x {2 * b * 100:g} x {2 * c * 100:g} cm",
    )


# ---------------------------------------------------------------------------------------------
# The landscape of any shape


def com_height(shape: Shape, pitch: np.ndarray, roll: np.ndarray) -> np.ndarray:
    """CoM height above the ground (m), ``z = n.c - min_i n.p_i`` (docs/landscape.md).

    Parameters
    ----------
    shape : Shape
        The body resting on the ground.
    pitch, roll : float or array_like
        Landscape states (rad), broadcast together; the result has their shape.
    """
    n = up_direction(pitch, roll)
    flat = n.reshape(-1, 3)
    z = flat @ shape.com - (flat @ shape.points.T).min(axis=1)
    return z.reshape(n.shape[:-1])


@dataclass(frozen=True)
class Landscape:
    """The pitch-roll potential-energy landscape of a shape and its barriers (docs/landscape.md).

    Angles in rad, lengths in m, energies in J.

    Attributes
    ----------
    pitch, roll : ndarray, shape (n,)
        Grid on [-pi, pi), ``n = 2 pi / resolution``.
    z_com : ndarray, shape (n, n)
        CoM height, indexed ``[pitch, roll]``.
    mass : float
        kg.
    resolution : float
        Grid step, rad.
    minima : ndarray, shape (k, 3)
        The resting orientations (pitch, roll, z_com): the minimum of each basin, each
        orientation once (pitch in [-pi/2, pi/2]).
    start, target : ndarray, shape (3,)
        (pitch, roll, z_com) of the upside-down basin's minimum and of the upright basin's.
    saddle : ndarray, shape (3,)
        The highest orientation on the path (pitch, roll, z_com).
    path : ndarray, shape (q, 3)
        (pitch, roll, z_com) along the path from ``start`` to ``target`` through neighbouring
        cells: up the steepest-descent line to each pass and down the other side. When the
        upside-down orientation drains to upright (barrier 0), the path is instead its
        descent line from (0, -180) deg to ``target``.
    barrier : float
        Minimax height from the upside-down basin to the upright basin minus the start
        minimum's height, m (0 when they are one basin).
    escape_barrier : float
        Minimax height from the start minimum into any other basin minus the start height, m
        (inf when there is no other basin).
    ray_barrier : float
        The ray-casting estimate, m (inf when no ray leaves the basin).
    ray_angles, ray_peaks : ndarray, shape (n_rays,)
        Direction of each ray in the (pitch, roll) plane (rad, from the +pitch axis) and its
        first peak above the start (m, inf when it stays in the basin).
    heading_change : float
        Heading change along the path, in [0, pi] rad.
    min_depth : float
        Basins shallower than this (m) were merged into the basin they spill into.
    label : str
    """

    pitch: np.ndarray
    roll: np.ndarray
    z_com: np.ndarray
    mass: float
    resolution: float
    minima: np.ndarray
    start: np.ndarray
    target: np.ndarray
    saddle: np.ndarray
    path: np.ndarray
    barrier: float
    escape_barrier: float
    ray_barrier: float
    ray_angles: np.ndarray
    ray_peaks: np.ndarray
    heading_change: float
    min_depth: float
    label: str = ""

    @property
    def energy(self) -> np.ndarray:
        """Potential energy ``m g z_CoM`` (J), shape (n, n)."""
        return self.mass * G * self.z_com

    @property
    def barrier_energy(self) -> float:
        """The barrier to upright as energy, ``m g barrier`` (J)."""
        return self.mass * G * self.barrier


@dataclass(frozen=True)
class _SphereGrid:
    """The half grid p in [-90, 90] deg x r in [-180, 180) and its 8-neighbour graph."""

    n: int  # cells per full turn
    rows: int  # n / 2 + 1 pitch rows
    pitch: np.ndarray  # (rows,) rad
    roll: np.ndarray  # (n,) rad
    up: np.ndarray  # (rows * n, 3) world-up direction in the body frame
    edge_u: np.ndarray  # (E,) node indices of each undirected edge
    edge_v: np.ndarray  # (E,)
    neighbours: np.ndarray  # (rows * n, 8) node indices, rows * n where there is none


def _grid_size(resolution: float) -> int:
    res = check_range("resolution", resolution, 0.0, 30.0 * DEG, lo_open=True, unit="rad")
    q = 90.0 * DEG / res
    if not q < 1e15:  # far past any memory budget, where q has no exact integer value
        return 4 * int(min(q, 1e300))
    if abs(q - round(q)) > 1e-6:
        raise InputError(
            f"resolution must divide 90 deg (e.g. 1, 2, 3, 5 deg), got {res / DEG:g} deg"
        )
    return 4 * round(q)


def _count(n: int) -> str:
    return str(n) if n < 10**12 else f"{float(n):.3g}" if n < 10**300 else "1e300+"


def landscape_memory(n: int, n_rays: int) -> float:
    """Estimated peak memory (bytes) of :func:`energy_landscape` (docs/inputs.md).

    Parameters
    ----------
    n : int
        Cells per turn of the grid (``n / 2 + 1`` pitch rows of the half grid).
    n_rays : int
        Rays of the ray-casting estimate.
    """
    return BYTES_PER_CELL * (n // 2 + 1.0) * n + BYTES_PER_RAY_SAMPLE * float(n_rays) * (n + 1)


def check_resolution(resolution: float, n_rays: int = 360, name: str = "resolution") -> int:
    """The cells per turn of the landscape grid of step ``resolution`` (rad), checked.

    The step must lie in (0, 30] deg and divide 90 deg, and the grid's memory
    (:func:`landscape_memory`) must fit :data:`selfright.errors.MEMORY_BUDGET`; else
    :class:`InputError`, naming ``name`` and the finest step that fits.

    Parameters
    ----------
    resolution : float
        Grid step (rad).
    n_rays : int
        Rays of the ray-casting estimate, >= 1.
    name : str
        The parameter's name in the message (the CLI gives its flag).
    """
    n = _grid_size(resolution)
    if landscape_memory(n, n_rays) > MEMORY_BUDGET:
        # The finest grid n = 4 q that fits: the positive root of landscape_memory(4 q) = budget.
        qa = 8.0 * BYTES_PER_CELL
        qb = 4.0 * BYTES_PER_CELL + 4.0 * BYTES_PER_RAY_SAMPLE * n_rays
        qc = BYTES_PER_RAY_SAMPLE * float(n_rays) - MEMORY_BUDGET
        q = max(1, int((-qb + math.sqrt(max(qb * qb - 4.0 * qa * qc, 0.0))) / (2.0 * qa)))
        while q > 1 and landscape_memory(4 * q, n_rays) > MEMORY_BUDGET:
            q -= 1
        check_memory(
            f"{name} {resolution / DEG:g} deg needs a {_count(n)} x {_count(n // 2 + 1)} grid",
            landscape_memory(n, n_rays),
            f"use a resolution >= {90.0 / q:.4g} deg (90/{q})",
        )
    return n


@lru_cache(maxsize=8)
def _sphere_grid(n: int) -> _SphereGrid:
    res = 2.0 * math.pi / n
    rows = n // 2 + 1
    pitch = -math.pi / 2.0 + res * np.arange(rows)
    roll = -math.pi + res * np.arange(n)
    P, R = np.meshgrid(pitch, roll, indexing="ij")
    up = up_direction(P, R)
    up[0] = (1.0, 0.0, 0.0)  # the poles exactly: p = -90 deg
    up[-1] = (-1.0, 0.0, 0.0)  # p = +90 deg
    up = up.reshape(-1, 3)
    N = rows * n
    idx = np.arange(N).reshape(rows, n)
    us, vs = [idx.ravel()], [np.roll(idx, -1, axis=1).ravel()]
    for dj in (-1, 0, 1):
        us.append(idx[:-1].ravel())
        vs.append(np.roll(idx, -dj, axis=1)[1:].ravel())
    nb = np.full((rows, n, 8), N, dtype=np.int64)
    k = 0
    for di in (-1, 0, 1):
        for dj in (-1, 0, 1):
            if di == 0 and dj == 0:
                continue
            shifted = np.roll(idx, -dj, axis=1)
            if di == -1:
                nb[1:, :, k] = shifted[:-1]
            elif di == 1:
                nb[:-1, :, k] = shifted[1:]
            else:
                nb[:, :, k] = shifted
            k += 1
    arrays = dict(
        pitch=pitch,
        roll=roll,
        up=up,
        edge_u=np.concatenate(us),
        edge_v=np.concatenate(vs),
        neighbours=nb.reshape(N, 8),
    )
    for arr in arrays.values():
        arr.setflags(write=False)
    return _SphereGrid(n=n, rows=rows, **arrays)


@dataclass(frozen=True)
class _Tiles:
    """The half grid cut into tiles of nearby cells, for :func:`_grid_heights`."""

    cells: np.ndarray  # (T, m) node indices of each tile, padded by repeating its first cell
    centre: np.ndarray  # (T, 3) a direction near all of the tile's
    reach: np.ndarray  # (T,) an upper bound of |u - centre| over the tile's directions u


@lru_cache(maxsize=8)
def _tiles(n: int) -> _Tiles:
    grid = _sphere_grid(n)
    # At most 16 x 32 cells, so that a tile's products stay small on fine grids.
    tr = min(max(2, round(TILE_ANGLE / (2.0 * math.pi / n))), 16)
    tc = 2 * tr
    idx = np.arange(grid.rows * n).reshape(grid.rows, n)
    tiles = []
    for i in range(0, grid.rows, tr):
        for j in range(0, n, tc):
            block = idx[i : i + tr, j : j + tc].ravel()
            tiles.append(np.concatenate([block, np.full(tr * tc - block.size, block[0])]))
    cells = np.array(tiles, dtype=np.int64)
    up = grid.up[cells]
    centre = up.mean(axis=1)
    reach = np.linalg.norm(up - centre[:, None, :], axis=2).max(axis=1) * (1.0 + 1e-9) + 1e-15
    for arr in (cells, centre, reach):
        arr.setflags(write=False)
    return _Tiles(cells=cells, centre=centre, reach=reach)


def _grid_heights(shape: Shape, grid: _SphereGrid) -> np.ndarray:
    """z_CoM at every cell of ``grid``, shape (N,) (docs/landscape.md).

    The lowest point along a direction is a hull vertex, and along the directions of a tile
    of nearby cells only the vertices near the lowest one along its centre can be lowest
    (:func:`_tile_candidates`). Each cell's height is the minimum over those candidates of the
    same products as over all the vertices, so the result is the same to the bit.
    """
    pts = np.ascontiguousarray(shape.points.T)
    if pts.shape[1] <= FULL_PRODUCT_POINTS:
        return _grid_heights_all(shape, grid)
    tiles = _tiles(grid.n)
    cand, count = _tile_candidates(pts, tiles.centre, tiles.reach)
    low = np.empty(len(grid.up))
    m = tiles.cells.shape[1]
    width = 2
    while True:
        sel = np.flatnonzero((count <= width) & (count > (width // 2 if width > 2 else 0)))
        # Blocks of ~512 kB of products stay in cache.
        per = max(1, (1 << 16) // (m * width))
        for s in range(0, sel.size, per):
            t = sel[s : s + per]
            # (t, width, 3) @ (t, 3, m): one matrix product per tile, of the same 3-term dot
            # products as over all the vertices; the minimum over the short axis is then
            # elementwise over rows.
            cells = tiles.cells[t]
            up_t = np.ascontiguousarray(grid.up[cells].transpose(0, 2, 1))
            low[cells] = np.min(pts.T[cand[t, :width]] @ up_t, axis=1)
        if width >= cand.shape[1]:
            break
        width *= 2
    return grid.up @ shape.com - low


def _tile_candidates(
    pts: np.ndarray, centre: np.ndarray, reach: np.ndarray
) -> tuple[np.ndarray, np.ndarray]:
    """The hull vertices that can be lowest along some direction of each tile.

    For ``q`` the lowest vertex along the tile's centre ``d`` and ``u`` any of its directions,
    ``(p - q).u >= (p - q).d - |p - q| |u - d|``, so only a vertex with
    ``(p - q).d <= (|p - o| + |q - o|) reach`` (``o`` the vertices' centroid) can lie as low
    as ``q`` along ``u``; a margin covers the rounding. ``pts`` (3, k); ``centre`` (t, 3) and
    ``reach`` (t,) as in :class:`_Tiles`. Returns the candidates (t, c), each row padded with
    its ``q``, and their numbers (t,).
    """
    k = pts.shape[1]
    dist = np.linalg.norm(pts.T - pts.mean(axis=1), axis=1)
    tol = 1e-7 * max(float(np.abs(pts).max()), 1e-300)
    # Rows (d, -reach) times columns (p, |p - o|): p.d - |p - o| reach in one product.
    lifted = np.vstack([pts, dist])
    q = np.empty(len(centre), dtype=np.int64)
    hits = []
    per = max(1, (1 << 16) // k)  # ~512 kB blocks stay in cache
    for s in range(0, len(centre), per):
        d = centre[s : s + per]
        along = d @ pts
        qs = np.argmin(along, axis=1)
        rows = np.arange(len(qs))
        thr = along[rows, qs] + dist[qs] * reach[s : s + per] + tol
        low = np.column_stack([d, -reach[s : s + per]]) @ lifted
        ti, pi = np.nonzero(low <= thr[:, None])
        q[s : s + per] = qs
        hits.append((ti + s, pi))
    ti = np.concatenate([h[0] for h in hits])
    pi = np.concatenate([h[1] for h in hits])
    count = np.bincount(ti, minlength=len(q))
    start = np.concatenate([[0], np.cumsum(count)[:-1]])
    width = 2
    while width < count.max():
        width *= 2
    cand = np.repeat(q[:, None], width, axis=1)
    cand[ti, np.arange(ti.size) - start[ti]] = pi
    return cand, count


def _grid_heights_all(shape: Shape, grid: _SphereGrid) -> np.ndarray:
    """z_CoM at every cell of ``grid``, shape (N,), over every hull vertex at every cell."""
    up = grid.up
    pts = np.ascontiguousarray(shape.points.T)
    # Blocks of ~512 kB stay in cache; the whole product at once is several times slower.
    rows = max(16, (1 << 16) // pts.shape[1])
    low = np.empty(len(up))
    for s in range(0, len(up), rows):
        np.min(up[s : s + rows] @ pts, axis=1, out=low[s : s + rows])
    return up @ shape.com - low


def _descent(z: np.ndarray, grid: _SphereGrid) -> tuple[np.ndarray, np.ndarray]:
    """Steepest descent on the grid: one step and the local minimum reached, shapes (N,).

    A cell steps to its lowest neighbour when that is strictly lower; a pole (one
    orientation) steps to the lowest cell of its adjacent row.
    """
    N, n = z.size, grid.n
    zx = np.append(z, np.inf)
    zn = zx[grid.neighbours]
    k = np.argmin(zn, axis=1)
    rows = np.arange(N)
    best = grid.neighbours[rows, k]
    step = np.where(zn[rows, k] < z, best, rows)
    for pole, ring in ((slice(0, n), slice(n, 2 * n)), (slice(N - n, N), slice(N - 2 * n, N - n))):
        j = int(np.argmin(z[ring]))
        first = rows[pole][0]
        step[pole] = rows[ring][j] if z[ring][j] < z[first] else first
    root = step
    for _ in range(64):
        nxt = root[root]
        if np.array_equal(nxt, root):
            break
        root = nxt
    return step, root


class _Components:
    """Union-find over basin labels."""

    def __init__(self, n: int):
        self.parent = list(range(n))

    def find(self, a: int) -> int:
        parent = self.parent
        while parent[a] != a:
            parent[a] = parent[parent[a]]
            a = parent[a]
        return a


def _basin_graph(
    z: np.ndarray, grid: _SphereGrid, label: np.ndarray, n_basins: int
) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
    """The lowest pass between each pair of adjacent basins.

    Returns basin pairs ``a``, ``b`` (shapes (P,)), the pass height ``h`` (P,) and the grid edge
    ``(P, 2)`` (cell in ``a``, cell in ``b``) that realises it.
    """
    eu, ev = grid.edge_u, grid.edge_v
    la, lb = label[eu], label[ev]
    cross = la != lb
    eu, ev, la, lb = eu[cross], ev[cross], la[cross], lb[cross]
    h = np.maximum(z[eu], z[ev])
    swap = la > lb
    a, b = np.where(swap, lb, la), np.where(swap, la, lb)
    cu, cv = np.where(swap, ev, eu), np.where(swap, eu, ev)
    key = a.astype(np.int64) * n_basins + b
    # Among equally low passes prefer the one with the lowest foot: the steepest way across.
    order = np.lexsort((np.minimum(z[eu], z[ev]), h, key))
    key, h, a, b, cu, cv = key[order], h[order], a[order], b[order], cu[order], cv[order]
    first = np.ones(key.size, dtype=bool)
    first[1:] = key[1:] != key[:-1]
    return a[first], b[first], h[first], np.column_stack([cu[first], cv[first]])


def _merge_shallow(
    zmin: np.ndarray, a: np.ndarray, b: np.ndarray, h: np.ndarray, depth: float
) -> np.ndarray:
    """Persistence merging: the identity of each basin after merging the shallow ones.

    Passes are taken from the lowest up (Kruskal); when two groups of basins first meet, the
    one with the higher minimum is shallow if the pass is at most ``depth`` above its
    minimum, and is then identified with the other. Returns, for each basin, the label of the
    (deep) basin it belongs to.
    """
    B = zmin.size
    conn = _Components(B)
    ident = _Components(B)
    lowest = list(range(B))  # each connected group's lowest basin
    for k in np.argsort(h, kind="stable"):
        ra, rb = conn.find(int(a[k])), conn.find(int(b[k]))
        if ra == rb:
            continue
        la, lb = lowest[ra], lowest[rb]
        hi, lo = (la, lb) if (zmin[la], la) > (zmin[lb], lb) else (lb, la)
        if h[k] - zmin[hi] <= depth:
            ident.parent[ident.find(hi)] = ident.find(lo)
        conn.parent[ra] = rb
        lowest[rb] = lo
    return np.array([ident.find(i) for i in range(B)], dtype=np.int64)


def _bottleneck(
    B: int, a: np.ndarray, b: np.ndarray, h: np.ndarray, source: int, floor: float
) -> tuple[np.ndarray, np.ndarray]:
    """Minimax height from basin ``source`` to every basin over the passes (Dijkstra).

    Returns the heights (B,) and, for each basin, the index of the pass it is entered by
    (-1 for the source and unreachable basins).
    """
    adj: list[list[tuple[int, int]]] = [[] for _ in range(B)]
    for k, (u, v) in enumerate(zip(a.tolist(), b.tolist(), strict=True)):
        adj[u].append((v, k))
        adj[v].append((u, k))
    best = np.full(B, np.inf)
    via = np.full(B, -1, dtype=np.int64)
    best[source] = floor
    heap = [(floor, source)]
    done = np.zeros(B, dtype=bool)
    hl = h.tolist()
    while heap:
        d, u = heapq.heappop(heap)
        if done[u]:
            continue
        done[u] = True
        for v, k in adj[u]:
            nd = max(d, hl[k])
            if nd < best[v]:
                best[v] = nd
                via[v] = k
                heapq.heappush(heap, (nd, v))
    return best, via


def _descent_line(step: np.ndarray, cell: int) -> list[int]:
    """Cells from ``cell`` down its steepest-descent line to the minimum."""
    line = [cell]
    while step[line[-1]] != line[-1]:
        line.append(int(step[line[-1]]))
    return line


def _heading_change(up: np.ndarray, start_pitch: float, start_roll: float) -> float:
    """Heading change (rad, [0, pi]) along up directions ``up`` (shape (q, 3)), no spin."""
    R = pitch_roll_matrix(start_pitch, start_roll)
    h0 = float(heading(R, undefined_below=0.0))
    if len(up) > 1:
        a, b = up[:-1], up[1:]
        axis = np.cross(b, a)  # the rotation taking b to a, about a horizontal axis
        s = np.linalg.norm(axis, axis=1)
        c = np.einsum("ij,ij->i", a, b)
        keep = s > 1e-15
        Q = rodrigues(axis[keep] / s[keep, None], s[keep], c[keep])
        for q in Q:
            R = R @ q
    h1 = float(heading(R, undefined_below=0.0))
    return abs(wrap_angle(h1 - h0))


@lru_cache(maxsize=8)
def _ray_offsets(n: int, n_rays: int) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Rays in torus index steps: angles (n_rays,), pitch and roll offsets (n_rays, n + 1)."""
    angles = 2.0 * math.pi * np.arange(n_rays) / n_rays
    steps = 0.5 * np.arange(n + 1)  # half a cell per sample, out to 180 deg
    dI = np.rint(np.outer(np.cos(angles), steps)).astype(np.int64)
    dJ = np.rint(np.outer(np.sin(angles), steps)).astype(np.int64)
    for arr in (angles, dI, dJ):
        arr.setflags(write=False)
    return angles, dI, dJ


def _ray_cells(n: int, n_rays: int, i0: int, j0: int) -> tuple[np.ndarray, np.ndarray]:
    """Half-grid nodes along rays from half-grid cell (i0, j0), shape (n_rays, n + 1)."""
    angles, dI, dJ = _ray_offsets(n, n_rays)
    I = (i0 + n // 4 + dI) % n  # torus pitch index: p = -180 deg + I res
    J = (j0 + dJ) % n
    inside = (I >= n // 4) & (I <= 3 * n // 4)
    # Pitch outside [-90, 90] deg: the copy (180 - p, r + 180).
    Ic = np.where(inside, I, (n // 2 - I) % n)
    Jc = np.where(inside, J, (J + n // 2) % n)
    return angles, (Ic - n // 4) * n + Jc


def energy_landscape(
    shape: Shape,
    *,
    resolution: float = 1.0 * DEG,
    n_rays: int = 360,
    min_depth: float = 1e-5,
    start: tuple[float, float] | None = None,
) -> Landscape:
    """The pitch-roll landscape of ``shape``, its minima and its barriers (docs/landscape.md).

    Parameters
    ----------
    shape : Shape
        The body: its hull's points and CoM.
    resolution : float
        Grid step (rad), dividing 90 deg, at most 30 deg; the grid's memory must fit
        :data:`selfright.errors.MEMORY_BUDGET` (:func:`check_resolution`).
    n_rays : int
        Rays of the ray-casting estimate, evenly spread over the directions of the plane.
    min_depth : float
        Basins whose minimum lies at most this far (m) below the pass into a deeper basin are
        merged into it (persistence), so that the shallow basins that the facets of a sampled
        shell form (micrometres deep at the default sampling) are not counted as resting
        states. 0 keeps every grid minimum (exact plateaus are merged even then); at most
        :data:`MIN_DEPTH_MAX`.
    start : (float, float) or None
        The orientation (pitch, roll) (rad) whose basin is the start: the basin of the grid
        cell nearest it. None: upside down, (0, -180) deg.

    Returns
    -------
    Landscape
    """
    n_rays = check_positive_int("n_rays", n_rays, lo=1)
    n = check_resolution(resolution, n_rays)
    min_depth = check_range("min_depth", min_depth, 0.0, MIN_DEPTH_MAX, unit="m")
    grid = _sphere_grid(n)
    node = (n // 4) * n if start is None else _nearest_node(grid, start)
    return _landscape_on_grid(shape, grid, _grid_heights(shape, grid), n_rays, min_depth, node)


def _nearest_node(grid: _SphereGrid, orientation: tuple[float, float]) -> int:
    """The half-grid cell nearest the orientation ``(pitch, roll)`` (rad), checked finite."""
    if len(orientation) != 2:
        raise InputError("start must be an orientation (pitch, roll) in rad")
    p = check_finite("start pitch", orientation[0], "rad")
    r = check_finite("start roll", orientation[1], "rad")
    return int(np.argmax(grid.up @ up_direction(p, r)))


def _landscape_on_grid(
    shape: Shape, grid: _SphereGrid, z: np.ndarray, n_rays: int, min_depth: float, node: int
) -> Landscape:
    """:func:`energy_landscape` from the heights ``z`` (N,) on ``grid``, starting in the basin
    of half-grid cell ``node``."""
    n = grid.n
    bs = _basins(z, grid, min_depth)
    s_basin = int(bs.rep[bs.label[node]])
    t_basin = int(bs.rep[bs.label[(n // 4) * n + n // 2]])  # basin of (0, 0)
    z0 = float(bs.zmin[s_basin])
    height, via = _bottleneck(bs.roots.size, bs.a, bs.b, bs.h, s_basin, z0)
    other = bs.ident != bs.ident[s_basin]
    escape = float(height[other].min()) - z0 if other.any() else math.inf
    if s_basin == t_basin:
        # Placed at the start, it rolls to upright without a barrier: the path is its descent
        # line, continued over any merged shallow basin to the basin's lowest minimum.
        barrier = 0.0
        line = _descent_line(bs.step, node)
        nodes = line + _basin_path(bs, via, s_basin, int(bs.label[line[-1]]))[::-1][1:]
    else:
        barrier = float(height[t_basin]) - z0
        nodes = _basin_path(bs, via, s_basin, t_basin)
    nodes_arr = np.array(nodes)
    path = _triples(grid, z, nodes_arr)
    first = int(nodes_arr[0])
    heading = _heading_change(
        grid.up[nodes_arr], float(grid.pitch[first // n]), float(grid.roll[first % n])
    )
    angles, peaks = _ray_peaks(z, n, bs.label, other, int(bs.roots[s_basin]), n_rays, z0)
    return Landscape(
        pitch=-math.pi + 2.0 * math.pi * np.arange(n) / n,
        roll=grid.roll.copy(),
        z_com=_full_torus(z, grid),
        mass=shape.mass,
        resolution=2.0 * math.pi / n,
        minima=_triples(grid, z, bs.roots[np.unique(bs.rep)]),
        start=_triples(grid, z, bs.roots[[s_basin]])[0],
        target=_triples(grid, z, bs.roots[[t_basin]])[0],
        saddle=path[int(np.argmax(path[:, 2]))],
        path=path,
        barrier=barrier,
        escape_barrier=escape,
        ray_barrier=float(peaks.min()),
        ray_angles=angles,
        ray_peaks=peaks,
        heading_change=heading,
        min_depth=min_depth,
        label=shape.label,
    )


@dataclass(frozen=True)
class _Basins:
    """The basins of a landscape on the half grid (N cells) and the passes between them."""

    step: np.ndarray  # (N,) the next cell down the steepest-descent line (itself at a minimum)
    roots: np.ndarray  # (n_basins,) the minimum's cell of each basin
    label: np.ndarray  # (N,) the basin of each cell
    zmin: np.ndarray  # (n_basins,) m, each basin's minimum
    a: np.ndarray  # (P,) the basins of each pass, a < b
    b: np.ndarray  # (P,)
    h: np.ndarray  # (P,) m, the pass height
    cells: np.ndarray  # (P, 2) the pass's grid edge (cell in a, cell in b)
    ident: np.ndarray  # (n_basins,) the deep basin each belongs to after merging
    rep: np.ndarray  # (n_basins,) the lowest member of that deep basin


def _basins(z: np.ndarray, grid: _SphereGrid, min_depth: float) -> _Basins:
    """Basins of the heights ``z`` (N,) by steepest descent, with the shallow ones merged."""
    tol = 1e-12 * max(float(np.abs(z).max()), 1e-300)
    step, root = _descent(z, grid)
    roots, label = np.unique(root, return_inverse=True)
    B = roots.size
    zmin = z[roots]
    a, b, h, cells = _basin_graph(z, grid, label, B)
    ident = _merge_shallow(zmin, a, b, h, max(min_depth, tol))
    # Each deep basin is represented by its lowest member.
    rep = np.empty(B, dtype=np.int64)
    for g in np.unique(ident):
        members = np.flatnonzero(ident == g)
        rep[members] = members[np.argmin(zmin[members])]
    return _Basins(step, roots, label, zmin, a, b, h, cells, ident, rep)


def _basin_path(bs: _Basins, via: np.ndarray, source: int, target: int) -> list[int]:
    """Cells from basin ``source``'s minimum to ``target``'s: up each pass, down beyond.

    ``via`` (n_basins,) is the pass by which each basin is entered (:func:`_bottleneck`).
    """
    chain = []
    basin = target
    while basin != source:
        k = int(via[basin])
        chain.append(k)
        basin = int(bs.a[k]) if int(bs.b[k]) == basin else int(bs.b[k])
    nodes = [int(bs.roots[source])]
    for k in reversed(chain):
        x, y = (int(bs.cells[k, 0]), int(bs.cells[k, 1]))
        if int(bs.label[x]) != basin:
            x, y = y, x
        nodes.extend(_descent_line(bs.step, x)[::-1][1:])
        nodes.extend(_descent_line(bs.step, y))
        basin = int(bs.label[y])
    if nodes[-1] != int(bs.roots[target]):
        raise RuntimeError("landscape path reconstruction failed")
    return nodes


def _triples(grid: _SphereGrid, z: np.ndarray, idx: np.ndarray) -> np.ndarray:
    """(pitch, roll, z_com) of the half-grid cells ``idx`` (q,), shape (q, 3)."""
    return np.column_stack([grid.pitch[idx // grid.n], grid.roll[idx % grid.n], z[idx]])


def _ray_peaks(
    z: np.ndarray,
    n: int,
    label: np.ndarray,
    other: np.ndarray,
    s_cell: int,
    n_rays: int,
    z0: float,
) -> tuple[np.ndarray, np.ndarray]:
    """The ray-casting estimate from the start minimum's cell ``s_cell``: angles and peaks.

    A ray's peak is the highest cell it meets before it first enters a basin ``other`` (a
    bool mask over the basins) than the start's, minus the start height ``z0`` (m); inf for a
    ray that stays in the basin. ``z`` (N,) and ``label`` (N,) are on the half grid of ``n``
    cells per turn; the results have shape (n_rays,).
    """
    angles, ray = _ray_cells(n, n_rays, s_cell // n, s_cell % n)
    zc = np.maximum.accumulate(z[ray], axis=1)
    leaves = other[label[ray]]
    first = np.argmax(leaves, axis=1)
    peaks = np.where(leaves.any(axis=1), zc[np.arange(n_rays), first] - z0, np.inf)
    return angles, peaks


def _full_torus(z: np.ndarray, grid: _SphereGrid) -> np.ndarray:
    """The heights on the full torus (n, n), rows p in [-180, 180), from the half grid's ``z``
    by the copy map (p, r) -> (180 - p, r + 180), for display."""
    n = grid.n
    I = np.arange(n)
    inside = (I >= n // 4) & (I <= 3 * n // 4)
    Ic = np.where(inside, I, (n // 2 - I) % n) - n // 4
    zg = z.reshape(grid.rows, n)
    return np.where(inside[:, None], zg[Ic], zg[Ic][:, (np.arange(n) + n // 2) % n])


# ---------------------------------------------------------------------------------------------
# Barrier over the wing angles, and the tracked overturned state


@dataclass(frozen=True)
class BarrierGrid:
    """Landscape barriers over a theta_L x theta_R grid (docs/landscape.md). Angles rad, lengths m.

    Attributes
    ----------
    theta_L, theta_R : ndarray, shapes (nL,), (nR,)
        Wing angles of the grid's rows and columns (rad).
    barrier, escape_barrier, ray_barrier, heading_change : ndarray, shape (nL, nR)
        As in :class:`Landscape`, for the robot at each pair of wing angles.
    resolution : float
        Landscape grid step (rad).
    label : str
        The morphology's name.
    """

    theta_L: np.ndarray
    theta_R: np.ndarray
    barrier: np.ndarray
    escape_barrier: np.ndarray
    ray_barrier: np.ndarray
    heading_change: np.ndarray
    resolution: float
    label: str = ""


def barrier_grid(
    m: Morphology,
    theta_L: Sequence[float] | np.ndarray,
    theta_R: Sequence[float] | np.ndarray,
    *,
    resolution: float = 2.0 * DEG,
    progress: bool = False,
) -> BarrierGrid:
    """The landscape barrier of ``m`` at every (theta_L, theta_R) (rad) (docs/landscape.md).

    Each cell is one :func:`energy_landscape` of :func:`robot_shape`.

    Parameters
    ----------
    m : Morphology
        The robot.
    theta_L, theta_R : array_like, shapes (nL,), (nR,)
        Wing angles of the left and right wings (rad), each in [0, ``m.theta_wing_max``].
    resolution : float
        Landscape grid step (rad), as for :func:`energy_landscape`.
    progress : bool
        Show a progress bar on the terminal (:func:`selfright.progress.track`).
    """
    from selfright.progress import track

    tl = np.atleast_1d(check_finite_array("theta_L", theta_L, "rad"))
    tr = np.atleast_1d(check_finite_array("theta_R", theta_R, "rad"))
    if tl.ndim != 1 or tr.ndim != 1:
        raise InputError("theta_L and theta_R must be 1-D grids of wing angles in rad")
    for name, arr in (("theta_L", tl), ("theta_R", tr)):
        for x in arr:
            check_range(name, x, 0.0, m.theta_wing_max, unit="rad")
    _grid_size(resolution)
    out = {k: np.empty((tl.size, tr.size)) for k in ("b", "e", "r", "h")}
    cells = [(i, j) for i in range(tl.size) for j in range(tr.size)]
    for i, j in track(cells, description="barrier grid", enabled=progress):
        ls = energy_landscape(robot_shape(m, float(tl[i]), float(tr[j])), resolution=resolution)
        out["b"][i, j] = ls.barrier
        out["e"][i, j] = ls.escape_barrier
        out["r"][i, j] = ls.ray_barrier
        out["h"][i, j] = ls.heading_change
    return BarrierGrid(
        theta_L=tl,
        theta_R=tr,
        barrier=out["b"],
        escape_barrier=out["e"],
        ray_barrier=out["r"],
        heading_change=out["h"],
        resolution=resolution,
        label=m.name,
    )


@dataclass(frozen=True)
class OverturnedTrack:
    """The overturned resting state followed as both wings open (docs/landscape.md).

    Attributes
    ----------
    theta_wing : ndarray, shape (k,)
        Wing angles (rad), both wings.
    pitch, roll : ndarray, shape (k,)
        Orientation of the tracked resting state (rad).
    z_com : ndarray, shape (k,)
        Its CoM height (m).
    """

    theta_wing: np.ndarray
    pitch: np.ndarray
    roll: np.ndarray
    z_com: np.ndarray


def overturned_track(
    m: Morphology, theta_wing: Sequence[float] | np.ndarray, resolution: float = 2.0 * DEG
) -> OverturnedTrack:
    """Follow the resting state from upside down as both wings open through ``theta_wing``.

    At each wing angle (rad, increasing, within [0, theta_wing_max]) the robot drains by
    steepest descent on the landscape grid from its previous orientation (from the basin of
    (0, -180) at the first angle); the minimum is then refined off the grid by a Nelder-Mead
    search on :func:`com_height`. When a resting state vanishes the robot falls into the next
    basin and is followed there.

    Parameters
    ----------
    m : Morphology
        The robot.
    theta_wing : array_like, shape (k,)
        Wing angles of both wings (rad), increasing, each in [0, ``m.theta_wing_max``].
    resolution : float
        Step of the landscape grid (rad), in (0, 30] deg and dividing 90 deg.
    """
    th = np.atleast_1d(check_finite_array("theta_wing", theta_wing, "rad"))
    if th.ndim != 1 or np.any(np.diff(th) < 0):
        raise InputError("theta_wing must be a 1-D increasing sequence of wing angles in rad")
    for x in th:
        check_range("theta_wing", x, 0.0, m.theta_wing_max, unit="rad")
    n = _grid_size(resolution)
    grid = _sphere_grid(n)
    node = (n // 4) * n  # (0, -180)
    pitch, roll = 0.0, -math.pi
    out = np.empty((th.size, 3))
    for k, t in enumerate(th):
        shape = robot_shape(m, float(t), float(t))
        z = _grid_heights(shape, grid)
        if k > 0:
            # Start from the grid cell nearest the previous refined orientation.
            dots = grid.up @ up_direction(pitch, roll)
            node = int(np.argmax(dots))
        out[k] = _settle(shape, grid, z, node)
        pitch, roll = float(out[k, 0]), float(out[k, 1])
    return OverturnedTrack(theta_wing=th, pitch=out[:, 0], roll=out[:, 1], z_com=out[:, 2])


def _settle(shape: Shape, grid: _SphereGrid, z: np.ndarray, node: int) -> np.ndarray:
    """The resting state (pitch, roll, z_com) that half-grid cell ``node`` drains into.

    Steepest descent on the grid heights ``z`` (N,), then a Nelder-Mead search on
    :func:`com_height` from the minimum's cell, which is kept if the search does worse.
    """
    from scipy.optimize import minimize

    n = grid.n
    res = 2.0 * math.pi / n
    node = int(_descent(z, grid)[1][node])
    p0, r0 = grid.pitch[node // n], grid.roll[node % n]

    def height(x: np.ndarray, pts: np.ndarray = shape.points, c: np.ndarray = shape.com) -> float:
        cp = math.cos(x[0])
        n = np.array([-math.sin(x[0]), cp * math.sin(x[1]), cp * math.cos(x[1])])
        return float(n @ c - (pts @ n).min())

    simplex = np.array([[p0, r0], [p0 + res, r0], [p0, r0 + res]])
    best = minimize(
        height,
        np.array([p0, r0]),
        method="Nelder-Mead",
        options={"initial_simplex": simplex, "xatol": 1e-9, "fatol": 1e-13},
    )
    pitch, roll = float(best.x[0]), float(best.x[1])
    zb = float(best.fun)
    if zb > z[node]:  # the search cannot do worse than the grid cell
        pitch, roll, zb = float(p0), float(r0), float(z[node])
    return np.array([pitch, roll, zb])


def resting_landscape(
    shape: Shape,
    *,
    previous: tuple[float, float] | None = None,
    resolution: float = 1.0 * DEG,
    n_rays: int = 360,
    min_depth: float = 1e-5,
) -> tuple[np.ndarray, Landscape]:
    """Where ``shape`` comes to rest from ``previous``, and its landscape from there.

    The resting state is found as :func:`overturned_track` finds it at each wing angle:
    steepest descent on the grid from the cell nearest ``previous``, refined off the grid by a
    Nelder-Mead search; the landscape (:func:`energy_landscape`) starts in the basin of that
    cell. The grid heights are computed once for both (docs/landscape.md, "Start states").

    Parameters
    ----------
    shape : Shape
        The body.
    previous : (float, float) or None
        The orientation (pitch, roll) (rad) it is released in; None: upside down, exactly the
        grid cell (0, -180) deg.
    resolution : float
        Grid step (rad), as for :func:`energy_landscape`.
    n_rays : int
        Rays of the ray-casting estimate.
    min_depth : float
        Basin merging depth (m), as for :func:`energy_landscape`.

    Returns
    -------
    rest : ndarray, shape (3,)
        (pitch, roll, z_com) of the resting state (rad, rad, m).
    landscape : Landscape
    """
    n_rays = check_positive_int("n_rays", n_rays, lo=1)
    n = check_resolution(resolution, n_rays)
    min_depth = check_range("min_depth", min_depth, 0.0, MIN_DEPTH_MAX, unit="m")
    grid = _sphere_grid(n)
    node = (n // 4) * n if previous is None else _nearest_node(grid, previous)
    z = _grid_heights(shape, grid)
    rest = _settle(shape, grid, z, node)
    return rest, _landscape_on_grid(shape, grid, z, n_rays, min_depth, node)
