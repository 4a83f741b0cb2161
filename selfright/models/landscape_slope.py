"""The energy landscape on a slope (docs/landscape.md, "On a slope").

On a slope the CoM height depends on the heading, and a body that rolls without slipping moves
its contact along the ground, so the height depends on the path: there is no potential over
(pitch, roll) alone. The model here follows the body along routes of rotations. Each step
pivots about the body's lowest contact (the point lowest along the ground normal), which stays
fixed during the step, so the CoM's height along true vertical changes by

.. math:: \\Delta z_k = (g_{k+1} - g_k)\\cdot(c - p^*_{k+1}), \\qquad
          g_k = R_k^{\\mathsf T}\\,\\hat g, \\quad
          \\hat g = (-\\sin\\alpha\\cos\\phi,\\ -\\sin\\alpha\\sin\\phi,\\ \\cos\\alpha),

with :math:`R_k` the body orientation in the ground frame (x the robot's initial heading), the
slope :math:`\\alpha` and the downhill direction :math:`\\phi`. The routes are the four tilts
from upside down about a fixed ground axis (over the head, over the tail and the two rolls:
planar motions, in which the heading turns by 180 deg over the head or the tail and stays
over the sides) and the level landscape's minimax path, along which the heading is carried by
the smallest tilt between its cells. :func:`slope_landscape` gives their barriers;
:func:`facet_rests` is the exact quasi-static test of a resting contact on the slope.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np
from scipy.spatial import ConvexHull, QhullError

from selfright.errors import InputError, check_finite_array
from selfright.geometry.orientation import pitch_roll_matrix, rodrigues, rot_x
from selfright.models.landscape import Landscape, Shape, energy_landscape
from selfright.models.planar_slope import check_slope
from selfright.units import DEG

ROUTES = ("over-head", "over-tail", "roll-minus-y", "roll-plus-y")
"""The tilt routes from upside down: about the ground's +y axis (nose down, over the head),
about -y (over the tail), and about the initial heading +x / -x (rolling toward ground -y /
+y)."""

TOL_CONTACT = 1e-9
"""Points within TOL_CONTACT times the shape's size of the lowest one touch the ground."""


@dataclass(frozen=True)
class SlopeRoute:
    """The CoM height along one route on a slope (docs/landscape.md, "On a slope").

    Attributes
    ----------
    name : str
        One of :data:`ROUTES`, or ``"level-path"``.
    z_com : ndarray, shape (q,)
        CoM height along true vertical (m), relative to the start contact's height, along the
        route's q orientations.
    barrier : float
        The route's highest CoM height minus its lowest before it (m): from the state the body
        settles in along the route (upside down itself when it holds there).
    """

    name: str
    z_com: np.ndarray
    barrier: float


@dataclass(frozen=True)
class SlopeLandscape:
    """The landscape of a shape on a slope: the level landscape and the sloped routes.

    Attributes
    ----------
    level : Landscape
        The level landscape, as :func:`selfright.models.landscape.energy_landscape` gives it.
    slope, slope_dir : float
        Slope and downhill direction relative to the initial heading (rad).
    routes : tuple of SlopeRoute
        The tilt routes (:data:`ROUTES`) and the level path, in that order.
    barrier : float
        The smallest route barrier (m): an upper bound of the minimax barrier on the slope.
    best_route : str
        The route that gives it.
    """

    level: Landscape
    slope: float
    slope_dir: float
    routes: tuple[SlopeRoute, ...]
    barrier: float
    best_route: str


def gravity_up(slope: float, slope_dir: float) -> np.ndarray:
    """World up in the ground frame (x the initial heading, z the ground normal), shape (3,).

    Parameters
    ----------
    slope, slope_dir : float
        Slope and downhill direction, counter-clockwise from the initial heading seen from
        above (rad).
    """
    s = math.sin(slope)
    return np.array([-s * math.cos(slope_dir), -s * math.sin(slope_dir), math.cos(slope)])


def tilt_route(start: np.ndarray, axis: np.ndarray, angles: np.ndarray) -> np.ndarray:
    """Orientations ``Rot(axis, t) @ start`` (body to ground frame), shape (q, 3, 3).

    Parameters
    ----------
    start : ndarray, shape (3, 3)
        Start orientation.
    axis : ndarray, shape (3,)
        Unit axis in the ground frame (horizontal for a tilt).
    angles : ndarray, shape (q,)
        Tilt angles (rad).
    """
    q = rodrigues(np.tile(axis, (len(angles), 1)), np.sin(angles), np.cos(angles))
    return q @ start


def carried_route(pitch: np.ndarray, roll: np.ndarray, start: np.ndarray) -> np.ndarray:
    """Orientations through the up-directions of the cells (``pitch``, ``roll``), each reached
    from the one before by the smallest tilt (no turn about the ground normal): (q, 3, 3).

    Parameters
    ----------
    pitch, roll : ndarray, shape (q,)
        Landscape states (rad).
    start : ndarray, shape (3, 3)
        Orientation at the first state.
    """
    ups = np.stack([pitch_roll_matrix(p, r)[2] for p, r in zip(pitch, roll, strict=True)])
    out = np.empty((len(ups), 3, 3))
    out[0] = start
    z = np.array([0.0, 0.0, 1.0])
    for k in range(1, len(ups)):
        w = out[k - 1] @ ups[k]  # the next up-direction, seen in the ground frame
        w /= np.linalg.norm(w)
        axis = np.cross(w, z)
        s = float(np.linalg.norm(axis))
        out[k] = out[k - 1] if s < 1e-15 else rodrigues(axis / s, s, float(w @ z)) @ out[k - 1]
    return out


def rolling_heights(
    shape: Shape, rotations: np.ndarray, *, slope: float, slope_dir: float
) -> np.ndarray:
    """CoM height along true vertical along a route (m), the contact rolling (module doc).

    On level ground it is the level landscape's height ``n.c - min_i n.p_i`` at every
    orientation; on a slope, the height above the first contact plus the steps
    :math:`\\Delta z_k`, each split where the lowest point changes within it (the switch
    found by interpolating the ground normal linearly).

    Parameters
    ----------
    shape : Shape
        The body.
    rotations : ndarray, shape (q, 3, 3)
        Orientations along the route (body to ground frame).
    slope, slope_dir : float
        As :func:`gravity_up` (rad).

    Returns
    -------
    ndarray, shape (q,)
    """
    n = rotations[:, 2, :]  # ground normal in the body frame
    low = np.argmin(n @ shape.points.T, axis=1)
    pivot = shape.points[low]  # (q, 3)
    if slope == 0.0:
        return n @ shape.com - np.einsum("ij,ij->i", n, pivot)
    g = np.einsum("kji,j->ki", rotations, gravity_up(slope, slope_dir))
    # Where the lowest point changes from a to b within a step, it pivots about a up to the
    # switch, where n.(a - b) = 0 (n interpolated linearly), and about b after it.
    a, b = pivot[:-1], pivot[1:]
    f0 = np.einsum("ij,ij->i", n[:-1], a - b)
    f1 = np.einsum("ij,ij->i", n[1:], a - b)
    den = f0 - f1
    safe = np.where(den < 0.0, den, -1.0)
    lam = np.where(den < 0.0, np.clip(f0 / safe, 0.0, 1.0), 1.0)
    lever = shape.com[None, :] - (lam[:, None] * a + (1.0 - lam[:, None]) * b)
    steps = np.einsum("ij,ij->i", g[1:] - g[:-1], lever)
    z0 = float(g[0] @ (shape.com - pivot[0]))
    return z0 + np.concatenate([[0.0], np.cumsum(steps)])


def facet_rests(
    shape: Shape, rotation: np.ndarray, *, slope: float, slope_dir: float = 0.0
) -> bool:
    """Whether the body at ``rotation`` rests on the slope (docs/landscape.md, "On a slope").

    It rests when the gravity line through the CoM meets the ground strictly inside the
    convex hull of the points that touch it (within :data:`TOL_CONTACT` of the lowest);
    sliding is left to the friction of the ground description.

    Parameters
    ----------
    shape : Shape
        The body.
    rotation : ndarray, shape (3, 3)
        Orientation, body to ground frame (x the initial heading).
    slope, slope_dir : float
        Slope and downhill direction (rad).
    """
    slope, slope_dir = check_slope(slope, slope_dir)
    r = check_finite_array("rotation", rotation)
    if r.shape != (3, 3):
        raise InputError(f"rotation must have shape (3, 3), got {r.shape}")
    pts = shape.points @ r.T
    size = float(np.ptp(pts, axis=0).max())
    z_min = float(pts[:, 2].min())
    touch = pts[pts[:, 2] <= z_min + TOL_CONTACT * size, :2]
    c = r @ shape.com
    g = gravity_up(slope, slope_dir)
    foot = c[:2] - (c[2] - z_min) / g[2] * g[:2]
    if len(touch) < 3:
        return False
    try:
        hull = ConvexHull(touch)
    except (QhullError, ValueError):
        return False
    margin = hull.equations[:, :2] @ foot + hull.equations[:, 2]
    return bool(np.all(margin < -TOL_CONTACT * size))


def slope_landscape(
    shape: Shape,
    *,
    slope: float,
    slope_dir: float = 0.0,
    resolution: float = 1.0 * DEG,
    n_rays: int = 360,
    min_depth: float = 1e-5,
) -> SlopeLandscape:
    """The level landscape of ``shape`` and its routes on a slope (docs/landscape.md).

    Parameters
    ----------
    shape : Shape
        The body.
    slope, slope_dir : float
        Slope (rad, [0, 60 deg)) and downhill direction relative to the initial heading (rad:
        0 facing downhill, pi uphill, pi/2 across, toward the ground's +y).
    resolution, n_rays, min_depth
        As :func:`selfright.models.landscape.energy_landscape`; the tilt routes step by
        ``resolution`` too.
    """
    slope, slope_dir = check_slope(slope, slope_dir)
    level = energy_landscape(shape, resolution=resolution, n_rays=n_rays, min_depth=min_depth)
    return slope_routes(shape, level, slope=slope, slope_dir=slope_dir)


def slope_routes(
    shape: Shape, level: Landscape, *, slope: float, slope_dir: float = 0.0
) -> SlopeLandscape:
    """The routes of :func:`slope_landscape` from a level landscape already computed.

    Parameters
    ----------
    shape : Shape
        The body of ``level``.
    level : Landscape
        Its level landscape; the tilt routes step by its resolution.
    slope, slope_dir : float
        As :func:`slope_landscape` (rad).
    """
    slope, slope_dir = check_slope(slope, slope_dir)
    start = rot_x(math.pi)  # upside down, body x along the initial heading
    q = int(round(math.pi / level.resolution))
    angles = np.linspace(0.0, math.pi, q + 1)
    axes = {
        "over-head": (0.0, 1.0, 0.0),
        "over-tail": (0.0, -1.0, 0.0),
        "roll-minus-y": (1.0, 0.0, 0.0),
        "roll-plus-y": (-1.0, 0.0, 0.0),
    }
    routes = []
    for name in ROUTES:
        rot = tilt_route(start, np.array(axes[name]), angles)
        routes.append(_route(name, shape, rot, slope, slope_dir))
    p0, r0 = level.path[0, 0], level.path[0, 1]
    path_rot = carried_route(level.path[:, 0], level.path[:, 1], pitch_roll_matrix(p0, r0))
    routes.append(_route("level-path", shape, path_rot, slope, slope_dir))
    best = min(routes, key=lambda rt: rt.barrier)
    return SlopeLandscape(
        level=level,
        slope=slope,
        slope_dir=slope_dir,
        routes=tuple(routes),
        barrier=best.barrier,
        best_route=best.name,
    )


def _route(
    name: str, shape: Shape, rotations: np.ndarray, slope: float, slope_dir: float
) -> SlopeRoute:
    z = rolling_heights(shape, rotations, slope=slope, slope_dir=slope_dir)
    top = int(np.argmax(z))
    return SlopeRoute(name=name, z_com=z, barrier=float(z[top] - z[: top + 1].min()))
