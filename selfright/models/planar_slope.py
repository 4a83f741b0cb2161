"""The planar quasi-static analysis on a slope (Kessens' sloped case; docs/planar.md, "On a slope").

The section rests on a straight ground line inclined by the slope; ``theta_body`` is measured
against the ground normal, as on level ground. Seen in the body frame, the slope turns gravity:
the world-up direction is :math:`r\\,u(\\theta + \\alpha_s)` with the signed in-plane slope
:math:`\\alpha_s` and scale :math:`r` of :func:`sagittal_slope` (:math:`\\alpha_s = +\\alpha`
facing downhill, :math:`-\\alpha` facing uphill). A hull edge is a stable state when the
gravity line through the CoM meets the ground inside the edge. Rolling nose-down pivots about
one hull vertex at a time and, without slipping, moves the contact along the slope by the hull
edges it rolls over, so the potential along the roll is

.. math:: P(\\theta) = r\\,\\big[u(\\theta + \\alpha_s)\\cdot(c - p_j) - X_j \\sin\\alpha_s\\big],

with :math:`p_j` the pivot and :math:`X_j` the hull length rolled over from the tracked state.
:func:`solve_slope` gives the stable states, the quasi-static path and the curves of
:func:`selfright.models.stable_states.solve`, one section at a time.
"""

from __future__ import annotations

import math

import numpy as np

from selfright.errors import InputError, check_finite
from selfright.geometry.orientation import theta_body_from_sagittal_up
from selfright.geometry.shape import SagittalSection
from selfright.models.convex_hull import TOL_CROSS, edge_frame, hull_batch
from selfright.models.section_outline import SectionMasses, SectionOutlines
from selfright.models.stable_states import (
    TOL_ANGLE,
    TOL_FOOT,
    TOL_LINE,
    QuasiStaticPath,
    StableStates,
)

SLOPE_MAX = math.radians(60.0)
"""Slopes are in [0, SLOPE_MAX) rad (60 deg, open), the range of the ground description."""

_TWO_PI = 2.0 * math.pi


def check_slope(slope: float, slope_dir: float = 0.0) -> tuple[float, float]:
    """The slope (rad) in [0, 60 deg) and the downhill direction (rad, finite), checked.

    Parameters
    ----------
    slope : float
        Slope angle (rad).
    slope_dir : float
        Downhill direction relative to the robot's initial heading (rad): 0 facing downhill,
        pi uphill, pi/2 across.
    """
    check_finite("slope", slope, "rad")
    if not 0.0 <= float(slope) < SLOPE_MAX:
        raise InputError(f"slope must be in [0, 60) deg, got {math.degrees(slope):g} deg")
    return float(slope), float(check_finite("slope_dir", slope_dir, "rad"))


def sagittal_slope(slope: float, slope_dir: float) -> tuple[float, float]:
    """The slope seen in the sagittal plane: signed angle alpha_s (rad) and gravity scale r (-).

    World up is :math:`\\cos\\alpha\\, n - \\sin\\alpha\\cos\\phi\\, f + \\sin\\alpha\\sin\\phi\\,
    l` with ground normal n, initial heading f and its left l; its sagittal part is
    :math:`r\\,u(\\theta + \\alpha_s)`, :math:`\\alpha_s = \\operatorname{atan2}(\\sin\\alpha
    \\cos\\phi, \\cos\\alpha)`. The lateral part does no work in the plane (docs/planar.md).

    Parameters
    ----------
    slope, slope_dir : float
        As :func:`check_slope` (rad).
    """
    along = math.sin(slope) * math.cos(slope_dir)
    normal = math.cos(slope)
    return math.atan2(along, normal), math.hypot(along, normal)


def _cross(ax: np.ndarray, az: np.ndarray, bx: np.ndarray, bz: np.ndarray) -> np.ndarray:
    return ax * bz - az * bx


def slope_edges(hx: np.ndarray, hz: np.ndarray, c: np.ndarray, sa: float) -> dict[str, np.ndarray]:
    """The hull's edges on a slope and whether each holds the CoM (docs/planar.md).

    Edge k runs from vertex k to vertex k + 1 (counter-clockwise). Returns, shapes (n,):
    ``theta`` (resting theta_body, rad), ``nx``, ``nz`` (outward unit normal), ``length`` (m),
    ``stable`` (the gravity line through the CoM meets the edge strictly inside) and
    ``height`` (the CoM's height above vertex k along true vertical, in units of r, m).

    Parameters
    ----------
    hx, hz : ndarray, shape (n,)
        The hull's vertices, counter-clockwise (m).
    c : ndarray, shape (2,)
        CoM (m).
    sa : float
        Signed in-plane slope alpha_s (rad, :func:`sagittal_slope`).
    """
    bx, bz = np.roll(hx, -1), np.roll(hz, -1)
    ex, ez, _, nx, nz, th = edge_frame(hx, hz, bx, bz)
    upx, upz = -np.cos(th + sa), np.sin(th + sa)
    # The gravity line c + lam up meets the edge's line at p[k] + t e.
    t = _cross(c[0] - hx, c[1] - hz, upx, upz) / _cross(ex, ez, upx, upz)
    return {
        "theta": th,
        "nx": nx,
        "nz": nz,
        "length": np.hypot(ex, ez),
        "stable": (t > TOL_FOOT) & (t < 1.0 - TOL_FOOT),
        "height": upx * (c[0] - hx) + upz * (c[1] - hz),
    }


def _tracked_edge(
    hx: np.ndarray, hz: np.ndarray, c: np.ndarray, e: dict[str, np.ndarray], prev: float, sa: float
) -> int | None:
    """The stable edge the robot settles on from orientation ``prev`` (rad); None: none.

    It pivots about its lowest vertex j at ``prev`` and rolls downhill in theta: increasing
    theta pivots about p[j] onto edges j - 1, j - 2, ..., decreasing onto edges j, j + 1, ...
    """
    n = len(hx)
    ux, uz = -math.cos(prev), math.sin(prev)
    j = int(np.argmax(ux * (c[0] - hx) + uz * (c[1] - hz)))
    slope = math.sin(prev + sa) * (c[0] - hx[j]) + math.cos(prev + sa) * (c[1] - hz[j])
    order = (j - 1 - np.arange(n)) % n if slope <= 0.0 else (j + np.arange(n)) % n
    hit = e["stable"][order]
    return int(order[int(np.argmax(hit))]) if hit.any() else None


def _roll_barrier(
    hx: np.ndarray, hz: np.ndarray, c: np.ndarray, e: dict[str, np.ndarray], k: int, sa: float
) -> tuple[float, float, float]:
    """(z_overturn, z_right, z_req) (in units of r, m) rolling nose-down from edge ``k`` to
    theta = +90 deg, the contact moving along the slope (module docstring)."""
    n, th = len(hx), e["theta"]
    a = float(th[k])
    b = a + (math.pi / 2.0 - a) % _TWO_PI
    order = (k - np.arange(n)) % n  # the pivots p[k], p[k - 1], ... in turn
    width = (th[(order - 1) % n] - th[order]) % _TWO_PI
    lo = a + np.cumsum(width) - width
    keep = lo <= b + TOL_ANGLE
    order, lo = order[keep], lo[keep]
    hi = np.minimum(lo + width[keep], b)
    rolled = np.concatenate([[0.0], np.cumsum(e["length"][order[1:]])])
    vx, vz = c[0] - hx[order], c[1] - hz[order]
    radius, bal = np.hypot(vx, vz), theta_body_from_sagittal_up(vx, vz)
    shift = -math.sin(sa) * rolled

    def pot(theta: np.ndarray) -> np.ndarray:
        return radius * np.cos(theta + sa - bal) + shift

    peak = lo + (bal - sa - lo) % _TWO_PI
    inner = np.where(peak <= hi, radius + shift, -np.inf)
    z_req = float(max(pot(lo).max(), pot(hi).max(), inner.max()))
    return float(pot(lo[:1])[0]), float(pot(hi[-1:])[-1]), z_req


def _on_line(
    x: np.ndarray, z: np.ndarray, ax: float, az: float, nx: float, nz: float, tol: float
) -> np.ndarray:
    return np.abs(nx * (x - ax) + nz * (z - az)) <= tol


def _row(
    x: np.ndarray,
    z: np.ndarray,
    hull: np.ndarray,
    c: np.ndarray,
    prev: float,
    sa: float,
    tol: float,
) -> tuple[dict[str, np.ndarray], dict[str, float]]:
    """One wing angle: the stable states and the tracked state with its curves (units of r)."""
    hx, hz = x[hull], z[hull]
    e = slope_edges(hx, hz, c, sa)
    ks = np.flatnonzero(e["stable"])
    contact, upright = np.zeros(len(ks), dtype=int), np.zeros(len(ks), dtype=bool)
    for i, edge in enumerate(ks):
        on = _on_line(x, z, hx[edge], hz[edge], e["nx"][edge], e["nz"][edge], tol)
        body, wing = bool(on[:4].any()), bool(on[4:].any())
        contact[i] = 2 if body and wing else (1 if body else 0)
        upright[i] = bool(on[0] and on[1])
    states = {
        "theta": e["theta"][ks],
        "height": e["height"][ks],
        "contact": contact,
        "upright": upright,
    }
    k = _tracked_edge(hx, hz, c, e, prev, sa)
    if k is None:
        nan = math.nan
        track = {"theta": nan, "height": nan, "contact": -1, "upright": 0.0}
        return states, track | {"z_overturn": nan, "z_right": nan, "z_req": nan}
    i = int(np.flatnonzero(ks == k)[0])
    z_over, z_right, z_req = _roll_barrier(hx, hz, c, e, k, sa)
    track = {
        "theta": float(e["theta"][k]),
        "height": float(e["height"][k]),
        "contact": float(contact[i]),
        "upright": float(upright[i]),
        "z_overturn": z_over,
        "z_right": z_right,
        "z_req": z_req,
    }
    return states, track


def solve_slope(
    section: SagittalSection,
    theta: np.ndarray,
    *,
    slope: float,
    slope_dir: float,
    dz_limit: float,
) -> dict[str, object]:
    """Stable states, path, curves and scalars of one section on a slope (docs/planar.md).

    Returns the keys of :func:`selfright.models.stable_states.solve` for one geometry and one
    mass distribution: curves of shape (T,), scalars as floats (NaN where undefined), and
    ``states`` (:class:`StableStates`) and ``path`` (:class:`QuasiStaticPath`). A wing angle
    at which no hull edge holds the CoM's gravity line (the robot rolls down the slope) has a
    NaN path entry and curves.

    Parameters
    ----------
    section : SagittalSection
        The robot's section.
    theta : ndarray, shape (T,)
        Wing-angle grid (rad), from 0, increasing.
    slope, slope_dir : float
        Slope and downhill direction (rad, :func:`check_slope`).
    dz_limit : float
        Upper end (rad) of the range of dz_min.
    """
    slope, slope_dir = check_slope(slope, slope_dir)
    sa, r = sagittal_slope(slope, slope_dir)
    geom = SectionOutlines.stack([section])
    x3, z3 = geom.points(theta)
    x, z = x3[0], z3[0]
    idx, count = hull_batch(x, z, np.full(len(theta), TOL_CROSS * float(section.L) ** 2))
    com = SectionMasses.stack([[section]]).com(geom, theta)[0, 0]
    tol = TOL_LINE * float(section.L)
    prev = -math.pi / 2.0
    rows, tracks = [], []
    for t in range(len(theta)):
        states, track = _row(x[t], z[t], idx[t, : count[t]], com[t], prev, sa, tol)
        rows.append(states)
        tracks.append(track)
        if not math.isnan(track["theta"]):
            prev = track["theta"]
    return _assemble(rows, tracks, theta, r, dz_limit)


def _assemble(
    rows: list[dict[str, np.ndarray]],
    tracks: list[dict[str, float]],
    theta: np.ndarray,
    r: float,
    dz_limit: float,
) -> dict[str, object]:
    """The per-wing-angle results of :func:`solve_slope` as its curves, scalars and records."""
    col = {key: np.array([tr[key] for tr in tracks]) for key in tracks[0]}
    upright = col["upright"] > 0.5
    righted = np.maximum.accumulate(upright)
    z_over, z_req = r * col["z_overturn"], r * col["z_req"]
    dz = np.where(righted, 0.0, z_req - z_over)
    first = int(np.argmax(righted))
    limited = theta <= dz_limit + TOL_ANGLE
    dz_lim = dz[limited]
    wing_index = np.concatenate([np.full(len(s["theta"]), t) for t, s in enumerate(rows)])
    order = np.lexsort((np.concatenate([s["theta"] for s in rows]), wing_index))
    states = StableStates(
        wing_index=wing_index[order].astype(int),
        theta_body=np.concatenate([s["theta"] for s in rows])[order],
        com_height=r * np.concatenate([s["height"] for s in rows])[order],
        contact=np.concatenate([s["contact"] for s in rows])[order].astype(int),
        upright=np.concatenate([s["upright"] for s in rows])[order].astype(bool),
    )
    return {
        "z_overturn": np.where(righted, np.nan, z_over),
        "z_right": r * col["z_right"],
        "z_req": np.where(righted, np.nan, z_req),
        "dz": dz,
        "theta_req": float(theta[first]) if righted.any() else math.nan,
        "dz_min": float(np.nanmin(dz_lim)) if np.isfinite(dz_lim).any() else math.nan,
        "dz_shell": float(dz[0]),
        "states": states,
        "path": QuasiStaticPath(
            theta_body=col["theta"],
            com_height=r * col["height"],
            contact=col["contact"].astype(int),
            upright=upright,
        ),
    }
