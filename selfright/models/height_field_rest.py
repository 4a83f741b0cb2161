"""The quasi-static resting pose of a rigid point set on a height field (docs/landscape.md).

On rough ground the resting state is computed, not assumed. The body is lowered onto the ground
until it touches it and then pivots, without slipping, about its contacts, the way gravity
turns it: about one contact point in the vertical plane through the CoM, about the line of two,
or, when the contacts span a polygon that the CoM's vertical line misses, about the polygon's
edge that the line lies beyond. Each pivot turns until another point of the body, off the
pivot's axis, reaches the ground, and the CoM's height falls at every pivot. The body rests when the vertical line
through the CoM passes strictly inside the contacts' support polygon (:func:`resting_pose`).
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np
from scipy.spatial import ConvexHull, QhullError

from selfright.errors import InputError, check_finite_array, check_range
from selfright.geometry.orientation import rodrigues

TOL_TOUCH = 1e-9
"""Points within TOL_TOUCH times the body's size of the ground touch it."""
PIVOT_STEP = math.radians(0.25)
"""Angular step (rad) of the search for the next contact, refined by bisection."""


@dataclass(frozen=True)
class RestingPose:
    """A resting pose on a height field (docs/landscape.md, "On a slope"). SI units.

    Attributes
    ----------
    rotation : ndarray, shape (3, 3)
        Body orientation, body to world (z up).
    points : ndarray, shape (n, 3)
        The body's points in the world (m).
    com : ndarray, shape (3,)
        The CoM in the world (m).
    contacts : ndarray, shape (k, 3)
        The points that touch the ground (m), k >= 3.
    pivots : int
        Pivots made from the first touch.
    """

    rotation: np.ndarray
    points: np.ndarray
    com: np.ndarray
    contacts: np.ndarray
    pivots: int


@dataclass(frozen=True)
class HeightField:
    """Ground heights on a regular grid centred on the origin, bilinear between nodes.

    Attributes
    ----------
    heights : ndarray, shape (ny, nx)
        Ground height (m) at x = (j - (nx - 1) / 2) spacing, y = (i - (ny - 1) / 2) spacing.
    spacing : float
        Grid spacing (m).
    """

    heights: np.ndarray
    spacing: float

    def at(self, x: np.ndarray, y: np.ndarray) -> np.ndarray:
        """Ground height (m) under the points (x, y) (m), any shape; outside the grid raises.

        Parameters
        ----------
        x, y : ndarray
            Horizontal positions (m), one shape.
        """
        ny, nx = self.heights.shape
        u = x / self.spacing + (nx - 1) / 2.0
        v = y / self.spacing + (ny - 1) / 2.0
        if u.min() < 0 or v.min() < 0 or u.max() > nx - 1 or v.max() > ny - 1:
            raise InputError("the body left the height field: give a larger grid")
        j = np.minimum(np.floor(u).astype(int), nx - 2)
        i = np.minimum(np.floor(v).astype(int), ny - 2)
        fu, fv = u - j, v - i
        h = self.heights
        return (1 - fv) * ((1 - fu) * h[i, j] + fu * h[i, j + 1]) + fv * (
            (1 - fu) * h[i + 1, j] + fu * h[i + 1, j + 1]
        )


def height_field(heights: object, spacing: float) -> HeightField:
    """A checked :class:`HeightField`: finite heights of shape (ny, nx), ny, nx >= 2.

    Parameters
    ----------
    heights : array_like, shape (ny, nx)
        Ground heights (m).
    spacing : float
        Grid spacing (m), > 0.
    """
    h = check_finite_array("heights", heights, "m")
    if h.ndim != 2 or min(h.shape) < 2:
        raise InputError(f"heights must have shape (ny, nx) with ny, nx >= 2, got {h.shape}")
    s = check_range("spacing", spacing, 0.0, None, lo_open=True, unit="m")
    return HeightField(heights=h, spacing=s)


def _gap(ground: HeightField, pts: np.ndarray) -> np.ndarray:
    """Ground height minus point height (m): > 0 below the ground; shape ``pts.shape[:-1]``."""
    return ground.at(pts[..., 0], pts[..., 1]) - pts[..., 2]


def _pivot_axis(
    contacts: np.ndarray, com: np.ndarray, tol: float
) -> tuple[np.ndarray, np.ndarray] | None:
    """The pivot (point, unit axis) along which gravity turns the body; None: it rests."""
    xy = contacts[:, :2]
    c = com[:2]
    if len(contacts) >= 3:
        try:
            hull = ConvexHull(xy)
        except (QhullError, ValueError):
            hull = None
        if hull is not None:
            margin = hull.equations[:, :2] @ c + hull.equations[:, 2]
            if np.all(margin < -tol):
                return None
            f = int(np.argmax(margin))
            a, b = contacts[hull.simplices[f, 0]], contacts[hull.simplices[f, 1]]
            return _edge_axis(a, b, com)
    d = xy - xy.mean(axis=0)
    if len(contacts) >= 2 and float(np.abs(d).max()) > tol:
        _, _, vt = np.linalg.svd(d)
        along = d @ vt[0]
        return _edge_axis(contacts[int(along.argmin())], contacts[int(along.argmax())], com)
    a = contacts[0]
    r = com[:2] - a[:2]
    norm = float(np.hypot(*r))
    if norm <= tol:
        r, norm = np.array([1.0, 0.0]), 1.0  # balanced on a point: any way down
    u = r / norm
    return a, np.array([-u[1], u[0], 0.0])


def _edge_axis(a: np.ndarray, b: np.ndarray, com: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """The axis through a and b, signed so that turning about it lowers the CoM."""
    k = (b - a) / np.linalg.norm(b - a)
    fall = np.cross(k, com - a)[2]
    return a, (k if fall <= 0.0 else -k)


def _turn(pts: np.ndarray, pivot: np.ndarray, axis: np.ndarray, angle: np.ndarray) -> np.ndarray:
    """The points turned about the line (pivot, axis) by each angle: (n_angles, n, 3)."""
    rot = rodrigues(np.tile(axis, (len(angle), 1)), np.sin(angle), np.cos(angle))
    return pivot + np.einsum("aij,nj->ani", rot, pts - pivot)


def _next_touch(
    ground: HeightField, pts: np.ndarray, pivot: np.ndarray, axis: np.ndarray, tol: float
) -> float:
    """The smallest angle (rad) about (pivot, axis) at which another point reaches the ground.

    Points on the axis (within ``100 * tol``: the pivot and the edge's other end) do not move,
    so they are left out; turned, they would change their gap by rounding alone, and one that
    rests just inside ``tol`` would stop every turn at once.
    """
    r = pts - pivot
    off_axis = np.linalg.norm(r - np.outer(r @ axis, axis), axis=1) > 100.0 * tol
    pts = pts[off_axis]
    lo = 0.0
    steps = PIVOT_STEP * np.arange(1, 73)
    while lo < 2.0 * math.pi:
        gaps = _gap(ground, _turn(pts, pivot, axis, lo + steps)).max(axis=1)
        hit = np.flatnonzero(gaps > tol)
        if hit.size:
            hi = lo + float(steps[hit[0]])
            lo = hi - PIVOT_STEP
            for _ in range(60):
                mid = 0.5 * (lo + hi)
                if _gap(ground, _turn(pts, pivot, axis, np.array([mid])))[0].max() > tol:
                    hi = mid
                else:
                    lo = mid
            return lo
        lo += float(steps[-1])
    raise InputError("the body turns a full turn without touching the ground")


def resting_pose(
    points: object,
    com: object,
    *,
    ground: HeightField,
    rotation: object | None = None,
    position: tuple[float, float] = (0.0, 0.0),
    max_pivots: int = 200,
) -> RestingPose:
    """The pose the body comes to rest in, lowered onto ``ground`` (module docstring).

    The body's sampled points are tested against the interpolated ground, so a ground peak
    between them can pass through its surface: sample the body finer than the ground's
    features.

    Parameters
    ----------
    points : array_like, shape (n, 3)
        The body's surface points in the body frame (m).
    com : array_like, shape (3,)
        Its CoM in the body frame (m).
    ground : HeightField
        The ground.
    rotation : array_like, shape (3, 3), optional
        The orientation it is lowered in (body to world); default the identity.
    position : (float, float)
        Horizontal position (m) of the CoM when it is lowered.
    max_pivots : int
        Pivots before giving up (InputError).

    Returns
    -------
    RestingPose
    """
    p = check_finite_array("points", points, "m")
    c = check_finite_array("com", com, "m")
    if p.ndim != 2 or p.shape[1] != 3 or len(p) < 3 or c.shape != (3,):
        raise InputError("points must have shape (n, 3), n >= 3, and com shape (3,), in m")
    r = np.eye(3) if rotation is None else check_finite_array("rotation", rotation)
    size = float(np.ptp(p, axis=0).max())
    tol = TOL_TOUCH * size
    shift = np.array([position[0], position[1], 0.0]) - r @ c
    shift[2] = 0.0
    world, body_com = p @ r.T + shift, r @ c + shift
    lift = float(_gap(ground, world).max())  # lowered until it touches
    world[:, 2] += lift
    body_com[2] += lift
    for k in range(max_pivots + 1):
        touching = world[np.abs(_gap(ground, world)) <= 100.0 * tol]
        found = _pivot_axis(touching, body_com, tol)
        if found is None:
            rot = _fit_rotation(p - c, world - body_com)
            return RestingPose(rot, world, body_com, touching, k)
        pivot, axis = found
        angle = _next_touch(ground, world, pivot, axis, tol)
        turned = _turn(np.vstack([world, body_com]), pivot, axis, np.array([angle]))[0]
        world, body_com = turned[:-1], turned[-1]
    raise InputError(f"no resting pose after {max_pivots} pivots: the body rolls away")


def _fit_rotation(body: np.ndarray, world: np.ndarray) -> np.ndarray:
    """The rotation taking the centred body points onto the world ones (Kabsch)."""
    u, _, vt = np.linalg.svd(world.T @ body)
    d = np.sign(np.linalg.det(u @ vt))
    return u @ np.diag([1.0, 1.0, d]) @ vt
