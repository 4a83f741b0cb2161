"""Stable states, the quasi-static path and the curves of Fig. 8g, batched (docs/planar.md).

:func:`solve` takes G section outlines x K mass distributions at T wing angles. It keeps the hull
edges on which some CoM can rest and the vertices that can be local maxima of h, finds every
stable state exactly, follows the quasi-static path, and gives z_overturn, z_right, z_req, dz and
the scalars theta_req, dz_min and dz_shell. :func:`selfright.models.planar.analyse_section` and
:func:`selfright.models.morphology_map.morphology_map` call it.
"""

from __future__ import annotations

import dataclasses
import math
from dataclasses import dataclass
from typing import NotRequired, TypedDict

import numpy as np

from selfright.errors import InputError
from selfright.geometry.orientation import theta_body_from_sagittal_up
from selfright.models.convex_hull import (
    TOL_CROSS,
    cyclic_next,
    edge_frame,
    hull_batch,
    hull_edges,
    hull_wing_body,
)
from selfright.models.section_outline import SectionMasses, SectionOutlines

CONTACTS = ("wing", "body", "body+wing")
"""Contact classes; the ``contact`` arrays hold indices into this tuple."""

TOL_LINE = 1e-9
"""A point within TOL_LINE * L of a resting line touches the ground."""
TOL_FOOT = 1e-12
"""The CoM's foot is strictly inside an edge when its parameter is in (TOL_FOOT, 1 - TOL_FOOT)."""
TOL_ANGLE = 1e-12
"""Angular distances (rad) within this of 2 pi count as 0 (the same state)."""

_TWO_PI = 2.0 * math.pi
_GEOMETRY_CHUNK = 16  # shell shapes per batch (bounds memory)


@dataclass(frozen=True)
class StableStates:
    """Every stable state at every wing angle (docs/planar.md, Fig. 8f), one row per state.

    Rows are ordered by wing angle, then by theta_body.

    Attributes
    ----------
    wing_index : ndarray of int, shape (n_states,)
        Index into the result's ``theta_wing`` grid.
    theta_body : ndarray, shape (n_states,)
        Body pitch (rad) in (-pi, pi].
    com_height : ndarray, shape (n_states,)
        CoM height above the ground (m).
    contact : ndarray of int, shape (n_states,)
        Index into :data:`CONTACTS`.
    upright : ndarray of bool, shape (n_states,)
        Whether the state rests on the body's underside.
    """

    wing_index: np.ndarray
    theta_body: np.ndarray
    com_height: np.ndarray
    contact: np.ndarray
    upright: np.ndarray

    def at(self, k: int) -> StableStates:
        """The stable states at wing-angle index ``k``.

        Parameters
        ----------
        k : int
            Index into the result's ``theta_wing`` grid.
        """
        sel = self.wing_index == k
        return StableStates(*(getattr(self, f.name)[sel] for f in dataclasses.fields(self)))

    @property
    def contact_names(self) -> list[str]:
        """The contact class of every state, by name."""
        return [CONTACTS[i] for i in self.contact]


@dataclass(frozen=True)
class QuasiStaticPath:
    """The tracked stable state at each wing angle (docs/planar.md).

    Attributes
    ----------
    theta_body : ndarray, shape (n_wing,)
        Body pitch (rad) in (-pi, pi].
    com_height : ndarray, shape (n_wing,)
        CoM height above the ground (m).
    contact : ndarray of int, shape (n_wing,)
        Index into :data:`CONTACTS`.
    upright : ndarray of bool, shape (n_wing,)
        Whether the state rests on the body's underside.
    """

    theta_body: np.ndarray
    com_height: np.ndarray
    contact: np.ndarray
    upright: np.ndarray


class Solution(TypedDict):
    """What :func:`solve` returns: curves (G, K, T), scalars (G, K), states and paths."""

    z_overturn: np.ndarray
    z_right: np.ndarray
    z_req: np.ndarray
    dz: np.ndarray
    theta_req: np.ndarray
    dz_min: np.ndarray
    dz_shell: np.ndarray
    states: NotRequired[list[StableStates]]
    path: NotRequired[list[QuasiStaticPath]]


def solve(
    geom: SectionOutlines,
    masses: SectionMasses,
    *,
    theta: np.ndarray,
    dz_limit: float,
    keep_states: bool,
    progress: bool = False,
    chunk: int = _GEOMETRY_CHUNK,
) -> Solution:
    """Stable states, paths, curves and scalars of G geometries x K mass distributions.

    Returns arrays of shape (G, K, T) for the curves, (G, K) for the scalars and, with
    ``keep_states``, lists (over G * K, geometry-major) of :class:`StableStates` and
    :class:`QuasiStaticPath`.

    Parameters
    ----------
    geom : SectionOutlines
        G outlines.
    masses : SectionMasses
        K mass distributions for each outline.
    theta : ndarray, shape (T,)
        Wing-angle grid (rad), from 0, increasing.
    dz_limit : float
        Upper end (rad) of the range of dz_min.
    keep_states : bool
        Also return every stable state and the path (``states``, ``path``).
    progress : bool
        Show a progress bar over the chunks of outlines (on a terminal only).
    chunk : int
        Outlines prepared at once (bounds memory).
    """
    G, K, T = len(geom.hinge), masses.m_body.shape[1], len(theta)
    p = _prepare_chunks(geom, masses, theta, progress, chunk)
    com = p["com"]  # (G, K, T, 2)
    com_rows = com.transpose(0, 2, 1, 3).reshape(G * T, K, 2)  # by row g * T + t
    ok_s, packed_s = _stable_states(p, com_rows)
    peaks = _local_maxima(p, com_rows)
    slot = _path_slots(packed_s["theta"], peaks.packed_theta, G)
    p_theta, p_height = packed_s["theta"].ravel()[slot], packed_s["height"].ravel()[slot]
    p_contact, p_up = packed_s["contact"].ravel()[slot], packed_s["upright"].ravel()[slot]
    righted = np.maximum.accumulate(p_up, axis=-1)
    z_right = com[..., 1] - p["z_min"][:, None, :]
    z_req = np.maximum(np.maximum(p_height, z_right), _peak_above(peaks, p_theta))
    z_over = np.where(righted, np.nan, p_height)
    dz = np.where(righted, 0.0, z_req - p_height)
    z_req = np.where(righted, np.nan, z_req)

    first = np.argmax(righted, axis=-1)
    theta_req = np.where(righted.any(axis=-1), theta[first], np.nan)
    limited = theta <= dz_limit + TOL_ANGLE
    out: Solution = {
        "z_overturn": z_over,
        "z_right": z_right,
        "z_req": z_req,
        "dz": dz,
        "theta_req": theta_req,
        "dz_min": dz[..., limited].min(axis=-1),
        "dz_shell": dz[..., 0],
    }
    if keep_states:
        out["states"] = _state_records(ok_s, packed_s, G)
        out["path"] = [
            QuasiStaticPath(
                theta_body=p_theta[gi, k],
                com_height=p_height[gi, k],
                contact=p_contact[gi, k].astype(int),
                upright=p_up[gi, k].astype(bool),
            )
            for gi in range(G)
            for k in range(K)
        ]
    return out


def _prepare_chunks(
    geom: SectionOutlines, masses: SectionMasses, theta: np.ndarray, progress: bool, chunk: int
) -> dict[str, np.ndarray]:
    """:func:`_prepare` over the geometries in chunks of ``chunk`` (bounds memory), joined."""
    from selfright.progress import track

    starts = range(0, len(geom.hinge), chunk)
    parts = [
        _prepare(geom.take(slice(i, i + chunk)), masses.take(slice(i, i + chunk)), theta)
        for i in track(starts, description="planar analysis", enabled=progress)
    ]
    return _concat(parts, len(theta), chunk)


def _com_segment(com: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """A segment (ends a, b) within ``delta`` of all K CoMs of each row: com (B, K, 2).

    The ends are the CoMs furthest apart along the line through the first and last one, so
    that CoMs on a line (mu varied) give delta = 0 up to rounding.
    """
    d = com[:, -1] - com[:, 0]
    proj = ((com - com[:, :1]) * d[:, None]).sum(-1)
    rows = np.arange(len(com))
    a, b = com[rows, proj.argmin(1)], com[rows, proj.argmax(1)]
    ab = b - a
    ab2 = np.maximum((ab**2).sum(-1), 1e-300)
    lam = np.clip(((com - a[:, None]) * ab[:, None]).sum(-1) / ab2[:, None], 0.0, 1.0)
    off = com - (a[:, None] + lam[..., None] * ab[:, None])
    return a, b, np.sqrt((off**2).sum(-1).max(axis=1))


def _prepare(
    geom: SectionOutlines, masses: SectionMasses, theta: np.ndarray
) -> dict[str, np.ndarray]:
    """Hulls of G geometries at T wing angles, reduced to what the K CoMs can use.

    An edge is kept if the foot of some CoM near the segment through the K CoMs can lie
    inside it (a stable state), and the vertex after an edge if it can be a local maximum of
    h; both tests are loose, the exact ones follow per CoM. Kept edges and vertices are flat
    arrays with their row (g * T + t): ``e_*`` for edges, ``p_*`` for vertices (with the edges
    before and after them); ``z_min`` (G, T) is the lowest point and ``com`` (G, K, T, 2).
    """
    G, T = len(geom.hinge), len(theta)
    x3, z3 = geom.points(theta)
    N = x3.shape[2]
    B = G * T
    x, z = x3.reshape(B, N), z3.reshape(B, N)
    scale = np.repeat(geom.scale, T)
    hull = hull_wing_body(geom, theta, x, z)
    if hull is None:
        hull = hull_batch(x, z, TOL_CROSS * scale**2)
    e = hull_edges(x, z, *hull)
    com = masses.com(geom, theta)  # (G, K, T, 2)
    ca, cb, delta = _com_segment(com.transpose(0, 2, 1, 3).reshape(B, -1, 2))
    s_a, s_b = _foot(ca, e), _foot(cb, e)
    slack = (delta + 1e-9 * scale)[:, None] / np.sqrt(e["e2"])
    s_lo = np.minimum(s_a, s_b)
    s_lo -= slack
    s_hi = np.maximum(s_a, s_b, out=s_a)
    s_hi += slack
    valid = e["valid"]

    # Kept edges, flat.
    H = valid.shape[1]
    flat = np.flatnonzero(valid & (s_hi > TOL_FOOT) & (s_lo < 1.0 - TOL_FOOT))
    rows = flat // H
    ax, az, bx, bz, ia, ib = (e[key].ravel()[flat] for key in ("ax", "az", "bx", "bz", "ia", "ib"))
    ex, ez, e2, nx, nz, th = edge_frame(ax, az, bx, bz)
    contact, upright = _edge_contacts(
        x, z, rows, (ax, az), (nx, nz), wing_end=(ia >= 4) | (ib >= 4), tol=TOL_LINE * scale[rows]
    )
    out = {
        "e_row": rows,
        "e_ax": ax,
        "e_az": az,
        "e_ex": ex,
        "e_ez": ez,
        "e_e2": e2,
        "e_nx": nx,
        "e_nz": nz,
        "e_theta": th,
        "e_contact": contact,
        "e_upright": upright,
    }

    # Kept vertices (the end of edge k), flat, with edges k and k + 1.
    flat = np.flatnonzero(valid & (s_lo < 1.0 + 1e-9) & (cyclic_next(s_hi, e["count"]) > -1e-9))
    rows, cols = flat // H, flat % H
    following = rows * H + np.where(cols + 1 < e["count"][rows], cols + 1, 0)
    out["p_row"] = rows
    for key in ("ax", "az", "ex", "ez", "e2"):
        out[f"p_{key}"] = e[key].ravel()[flat]
    out["p_x"], out["p_z"] = e["bx"].ravel()[flat], e["bz"].ravel()[flat]
    for key in ("ex", "ez", "e2"):
        out[f"p_q{key}"] = e[key].ravel()[following]
    out["z_min"], out["com"] = z.min(axis=1).reshape(G, T), com
    return out


def _edge_contacts(
    x: np.ndarray,
    z: np.ndarray,
    rows: np.ndarray,
    start: tuple[np.ndarray, np.ndarray],
    normal: tuple[np.ndarray, np.ndarray],
    wing_end: np.ndarray,
    tol: np.ndarray,
) -> tuple[np.ndarray, np.ndarray]:
    """Contact class and uprightness of hull edges, from the outlines on their resting lines.

    ``x``, ``z`` (B, 4 + n_w) are the points (body corners first); each edge (n,) lies in row
    ``rows``, starts at ``start`` (ax, az) with outward unit normal ``normal`` (nx, nz), and
    ``wing_end`` says whether an end is a wing point. A point within ``tol`` (n,) of the line
    touches the ground. Returns the index into :data:`CONTACTS` and whether both ventral body
    corners touch (upright), shapes (n,).
    """
    ax, az = start
    nx, nz = normal
    on_body = [np.abs(nx * (x[rows, c] - ax) + nz * (z[rows, c] - az)) <= tol for c in range(4)]
    body_on = on_body[0] | on_body[1] | on_body[2] | on_body[3]
    wing_on = wing_end
    # An edge between two body corners touches the wing if a wing point reaches its line; on
    # an axis-aligned side that is the wing's extreme coordinate.
    bb = ~wing_on
    for along, other, a_along, coord in ((nx, nz, ax, x[:, 4:]), (nz, nx, az, z[:, 4:])):
        for sign, extreme in ((1.0, coord.max(axis=1)), (-1.0, coord.min(axis=1))):
            side = bb & (along == sign) & (other == 0.0)
            wing_on |= side & (np.abs(extreme[rows] - a_along) <= tol)
            bb &= ~side
    for i in np.flatnonzero(bb):  # any other body-body edge: test every wing point
        r = rows[i]
        d = nx[i] * (x[r, 4:] - ax[i]) + nz[i] * (z[r, 4:] - az[i])
        wing_on[i] = bool((np.abs(d) <= tol[i]).any())
    contact = np.where(body_on & wing_on, 2, np.where(body_on, 1, 0))
    return contact, on_body[0] & on_body[1]


def _foot(c: np.ndarray, e: dict[str, np.ndarray]) -> np.ndarray:
    """Parameter of the foot of point ``c[b]`` (B, 2) on every hull edge of row b, (B, H)."""
    s = c[:, 0, None] - e["ax"]
    s *= e["ex"]
    t = c[:, 1, None] - e["az"]
    t *= e["ez"]
    s += t
    s /= e["e2"]
    return s


def _concat(parts: list[dict[str, np.ndarray]], T: int, chunk: int) -> dict[str, np.ndarray]:
    """Join prepared chunks: flat arrays end to end (rows offset), the rest along geometry."""
    out = {}
    for key in parts[0]:
        arrs = [p[key] for p in parts]
        if key.endswith("_row"):
            arrs = [a + i * chunk * T for i, a in enumerate(arrs)]
        out[key] = np.concatenate(arrs, axis=0)
    return out


def _pack(
    rows: np.ndarray, mask: np.ndarray, B: int, values: dict[str, np.ndarray]
) -> tuple[np.ndarray, dict[str, np.ndarray]]:
    """Pack flat entries (sorted by row) that ``mask`` (n, K) keeps into (K, B, S) arrays.

    Empty slots repeat the row's first entry, so that minima and maxima over a row need no
    mask; returns the validity (K, B, S) and the packed values.
    """
    K = mask.shape[1]
    counts = np.stack([np.bincount(rows[mask[:, k]], minlength=B) for k in range(K)])
    S = max(int(counts.max()), 1)
    ok = np.zeros((K, B, S), dtype=bool)
    packed = {key: np.zeros((K, B, S), dtype=v.dtype) for key, v in values.items()}
    # Every value with a 0 appended (index n), the source of the slots of empty rows.
    padded = {
        key: np.concatenate([v, np.zeros((1,) + v.shape[1:], dtype=v.dtype)])
        for key, v in values.items()
    }
    for k in range(K):
        sel = np.flatnonzero(mask[:, k])
        r = rows[sel]
        starts = np.concatenate([[0], np.cumsum(counts[k])[:-1]])
        slot = np.arange(sel.size) - starts[r]
        ok[k, r, slot] = True
        # Source entry of every slot: the row's first kept entry unless filled, and for a
        # row without any the appended 0 (index n).
        first = np.full(B, len(rows))
        first[r[::-1]] = sel[::-1]
        src = np.repeat(first, S).reshape(B, S)
        src[r, slot] = sel
        for key, v in padded.items():
            packed[key][k] = (v[:, k] if v.ndim == 2 else v)[src]
    return ok, packed


def _by_config(a: np.ndarray, G: int) -> np.ndarray:
    """Packed (K, B, S) arrays, B = G * T, as (G, K, T, S)."""
    K, B = a.shape[:2]
    return a.reshape(K, G, B // G, -1).transpose(1, 0, 2, 3)


def _stable_states(
    p: dict[str, np.ndarray], com_rows: np.ndarray
) -> tuple[np.ndarray, dict[str, np.ndarray]]:
    """The exact stable states of every CoM on the kept edges, packed per row and CoM.

    ``com_rows`` (B, K, 2) are the CoMs by row (g * T + t). Returns the validity (K, B, S) and
    the packed ``theta`` (rad), ``height`` (m), ``contact`` and ``upright`` of each state.
    """
    B = len(com_rows)
    rows = p["e_row"]
    cx, cz = com_rows[rows, :, 0], com_rows[rows, :, 1]  # (n_kept, K)
    ax, az = p["e_ax"][:, None], p["e_az"][:, None]
    s = ((cx - ax) * p["e_ex"][:, None] + (cz - az) * p["e_ez"][:, None]) / p["e_e2"][:, None]
    stable = (s > TOL_FOOT) & (s < 1.0 - TOL_FOOT)
    height = p["e_nx"][:, None] * (ax - cx) + p["e_nz"][:, None] * (az - cz)
    ok_s, packed_s = _pack(
        rows,
        stable,
        B,
        {
            "theta": p["e_theta"],
            "height": height,
            "contact": p["e_contact"],
            "upright": p["e_upright"],
        },
    )
    if not ok_s.any(axis=-1).all():
        raise InputError("the shape has a wing angle without any stable state (degenerate)")
    return ok_s, packed_s


@dataclass(frozen=True)
class _Peaks:
    """The local maxima of h of every CoM among the kept vertices (:func:`_local_maxima`)."""

    rows: np.ndarray  # (n_vertices,) row (g * T + t) of each kept vertex
    flat: np.ndarray  # (n_peaks,) flat indices into (n_vertices, K) of the local maxima
    vx: np.ndarray  # (n_peaks,) m, v = c - p at each local maximum
    vz: np.ndarray  # (n_peaks,) m
    theta: np.ndarray  # (n_peaks,) rad, balance angle of each local maximum
    packed_theta: np.ndarray  # (K, B, S_p) rad, the balance angles packed per row
    shape: tuple[int, int]  # (n_vertices, K)


def _local_maxima(p: dict[str, np.ndarray], com_rows: np.ndarray) -> _Peaks:
    """Local maxima of h, exactly, per CoM: ``com_rows`` (B, K, 2) as in :func:`_stable_states`.

    The vertex after edge k is one when the CoM's foot on edge k lies before its end and the
    foot on edge k + 1 after its start.
    """
    rows = p["p_row"]
    cx, cz = com_rows[rows, :, 0], com_rows[rows, :, 1]  # (n_vertices, K)
    s_in = (
        (cx - p["p_ax"][:, None]) * p["p_ex"][:, None]
        + (cz - p["p_az"][:, None]) * p["p_ez"][:, None]
    ) / p["p_e2"][:, None]
    vx, vz = cx - p["p_x"][:, None], cz - p["p_z"][:, None]
    s_out = (vx * p["p_qex"][:, None] + vz * p["p_qez"][:, None]) / p["p_qe2"][:, None]
    is_peak = (s_in < 1.0) & (s_out > 0.0)
    # Balance angles and radii only where the vertex is a local maximum (few of them).
    pk = np.flatnonzero(is_peak)  # into the (n_vertices, K) arrays, flat
    pk_vx, pk_vz = vx.ravel()[pk], vz.ravel()[pk]
    pk_theta = np.zeros(vx.shape)
    # The balance angle: theta_body with the world-up direction along v = c - p.
    pk_theta.ravel()[pk] = pk_theta_sel = theta_body_from_sagittal_up(pk_vx, pk_vz)
    _, packed = _pack(rows, is_peak, len(com_rows), {"theta": pk_theta})
    return _Peaks(
        rows=rows,
        flat=pk,
        vx=pk_vx,
        vz=pk_vz,
        theta=pk_theta_sel,
        packed_theta=packed["theta"],
        shape=(vx.shape[0], vx.shape[1]),
    )


def _path_slots(th_s: np.ndarray, th_p: np.ndarray, G: int) -> np.ndarray:
    """The quasi-static path: the flat index into the packed states of each tracked state.

    ``th_s`` (K, B, S_s) and ``th_p`` (K, B, S_p) are the packed balance angles of the stable
    states and of the local maxima (rad), B = G * T. Returns shape (G, K, T).

    All configurations at once, wing angle after wing angle. Descending h from the previous
    orientation ends in the stable state of the basin that contains it: the one reached, going
    up or down, before the nearest local maximum on that side (docs/planar.md). Wing angle
    first, configurations k-major (k * G + g), so that each step reads contiguous memory.
    """
    K, B, S_s = th_s.shape
    T = B // G
    th_s_t = np.ascontiguousarray(th_s.reshape(K * G, T, S_s).transpose(1, 0, 2))
    th_p_t = np.ascontiguousarray(th_p.reshape(K * G, T, th_p.shape[-1]).transpose(1, 0, 2))
    configs = np.arange(K * G)
    choice = np.empty((T, K * G), dtype=np.intp)
    prev = np.full(K * G, -math.pi / 2.0)
    for t in range(T):
        q = prev[:, None]
        ths = th_s_t[t]
        up = np.mod(ths - q, _TWO_PI)
        up[up > _TWO_PI - TOL_ANGLE] = 0.0
        down = np.where(up > 0.0, _TWO_PI - up, 0.0)
        pu = np.mod(th_p_t[t] - q, _TWO_PI)
        peak_up, peak_down = pu.min(-1, keepdims=True), _TWO_PI - pu.max(-1, keepdims=True)
        # The basin's state first, then every other state by angular distance (a fall back
        # for degenerate shapes only); padded slots repeat a row's first state.
        in_basin = (up < peak_up) | (down < peak_down)
        dist = np.minimum(up, down) + np.where(in_basin, 0.0, 10.0)
        j = np.argmin(dist, axis=-1)
        choice[t] = j
        prev = ths[configs, j]
    return (
        np.arange(K * B).reshape(K, G, T) * S_s + choice.reshape(T, K, G).transpose(1, 2, 0)
    ).transpose(1, 0, 2)


def _peak_above(peaks: _Peaks, p_theta: np.ndarray) -> np.ndarray:
    """The highest local maximum of h met rolling nose-down from the path to upright (m).

    ``p_theta`` (G, K, T) is the path's theta_body (rad). Only local maxima of h can exceed
    the end values of z_req, so z_req = max(h(a), h(pi/2), this); -inf where there is none.
    """
    G, K, T = p_theta.shape
    B = G * T
    span = np.mod(math.pi / 2.0 - p_theta, _TWO_PI)
    span[span > _TWO_PI - TOL_ANGLE] = 0.0
    rows, pk = peaks.rows, peaks.flat
    at = rows[pk // K] * K + pk % K  # the entries of pk in (G, T, K) arrays, flat
    inside = (
        np.mod(peaks.theta - p_theta.transpose(0, 2, 1).reshape(B * K)[at], _TWO_PI)
        <= span.transpose(0, 2, 1).reshape(B * K)[at]
    )
    value = np.full(peaks.shape, -np.inf)
    value.ravel()[pk[inside]] = np.hypot(peaks.vx[inside], peaks.vz[inside])
    peak: np.ndarray = np.full((B, K), -np.inf)
    if rows.size:
        starts = np.flatnonzero(np.r_[True, rows[1:] != rows[:-1]])
        peak[rows[starts]] = np.maximum.reduceat(value, starts, axis=0)
    return peak.reshape(G, T, K).transpose(0, 2, 1)


def _state_records(ok_s: np.ndarray, packed_s: dict[str, np.ndarray], G: int) -> list[StableStates]:
    """The packed stable states (K, B, S) of :func:`_stable_states` as one
    :class:`StableStates` per configuration (G * K, geometry-major)."""
    ok = _by_config(ok_s, G)
    th_s, h_s = _by_config(packed_s["theta"], G), _by_config(packed_s["height"], G)
    ct_s, up_s = _by_config(packed_s["contact"], G), _by_config(packed_s["upright"], G)
    states = []
    for gi in range(G):
        for k in range(ok.shape[1]):
            sel = ok[gi, k]
            wing_index = np.nonzero(sel)[0]
            th = th_s[gi, k][sel]
            order = np.lexsort((th, wing_index))
            states.append(
                StableStates(
                    wing_index=wing_index[order],
                    theta_body=th[order],
                    com_height=h_s[gi, k][sel][order],
                    contact=ct_s[gi, k][sel][order].astype(int),
                    upright=up_s[gi, k][sel][order].astype(bool),
                )
            )
    return states
