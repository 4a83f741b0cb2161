"""Convex hulls of many point sets at once, and their edges (docs/planar.md).

The CoM height of a rigid planar shape is the support function of its convex hull, so the planar
analysis needs the section's hull at every wing angle of every shell shape: one stack scan over
all of them at once. :func:`hull_batch` is Andrew's monotone chain for any point sets;
:func:`hull_wing_body` is Graham's scan for a convex wing and the body, which pops almost
nothing; :func:`hull_edges` lists every hull's edges.
"""

from __future__ import annotations

import math
from typing import TYPE_CHECKING

import numpy as np

from selfright.geometry.orientation import theta_body_from_sagittal_up

if TYPE_CHECKING:
    from selfright.models.section_outline import SectionOutlines

TOL_CROSS = 1e-12
"""Hull points with |cross product| <= TOL_CROSS * L^2 count as collinear and are dropped."""

_TWO_PI = 2.0 * math.pi
_SHEAR = 2.0**-10  # sort key x + _SHEAR * z: a sheared frame with no ties but duplicates
_POP_BLOCK = 16  # stack levels tested at once in a cascade of hull pops
_POP_BLOCK_MAX = 32  # and at most this many (the block doubles while pops go on)
_POP_SINGLE = 4  # pops done level by level before testing blocks of levels


def hull_batch(x: np.ndarray, z: np.ndarray, tol: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Convex hulls of B point sets at once (Andrew's monotone chain, vectorised over B).

    Parameters
    ----------
    x, z : ndarray, shape (B, N)
        The points (m).
    tol : ndarray, shape (B,)
        A point whose cross product with the two below it on the chain is <= tol is dropped
        (collinear or coincident points).

    Returns
    -------
    idx : ndarray of int, shape (B, H_max)
        Point indices of each hull, counter-clockwise; entries past ``count`` are 0.
    count : ndarray of int, shape (B,)
    """
    N = x.shape[1]
    # A sheared lexicographic order: the chain is affine-invariant (the shear has det 1), and
    # the key has ties only for coincident points, which the chain drops either way.
    order = np.argsort(x + _SHEAR * z, axis=1, kind="stable")
    seq = np.concatenate([order, order[:, -2::-1]], axis=1)  # lower chain, then upper chain
    return _stack_scan(x, z, seq, tol, reset=N)


def hull_wing_body(
    geom: SectionOutlines, theta: np.ndarray, x: np.ndarray, z: np.ndarray
) -> tuple[np.ndarray, np.ndarray] | None:
    """Hulls of body plus wing at every wing angle by Graham's scan, shapes as :func:`hull_batch`.

    The wing outline is a strictly convex polygon, so its vertices are already in angular
    order around its centroid O, and rotating the wing about the hinge only shifts those
    angles by -theta_wing. Only the four body corners need sorting in, and the scan then pops
    almost nothing. It starts from the point furthest from the hinge, which is the same wing
    vertex at every wing angle and always on the hull. Returns None (use :func:`hull_batch`)
    unless every wing outline is strictly convex with a unique furthest vertex beyond every
    body corner.

    Parameters
    ----------
    geom : SectionOutlines
        The G outlines.
    theta : ndarray, shape (T,)
        Wing angles (rad).
    x, z : ndarray, shape (G * T, 4 + n_w)
        The points by row g * T + t, body corners first
        (:meth:`selfright.models.section_outline.SectionOutlines.points`), m.
    """
    G, T, m = len(geom.hinge), len(theta), geom.wing.shape[1]
    w = geom.wing
    area = 0.5 * np.sum(
        w[:, :, 0] * np.roll(w[:, :, 1], -1, 1) - np.roll(w[:, :, 0], -1, 1) * w[:, :, 1], axis=1
    )
    if not (np.all(area > 0) or np.all(area < 0)):
        return None
    ccw = np.arange(m) if area[0] > 0 else np.arange(m)[::-1]
    wc = w[:, ccw]  # (G, m, 2) counter-clockwise
    prv, nxt = np.roll(wc, 1, axis=1), np.roll(wc, -1, axis=1)
    turn = (wc[..., 0] - prv[..., 0]) * (nxt[..., 1] - prv[..., 1]) - (wc[..., 1] - prv[..., 1]) * (
        nxt[..., 0] - prv[..., 0]
    )
    if np.any(turn <= (TOL_CROSS * geom.scale**2)[:, None]):
        return None
    far_w = np.hypot(*(wc - geom.hinge[:, None, :]).transpose(2, 0, 1))  # (G, m)
    far_b = np.hypot(*(geom.body - geom.hinge[:, None, :]).transpose(2, 0, 1)).max(axis=1)
    j0 = far_w.argmax(axis=1)
    top2 = np.sort(far_w, axis=1)[:, -2:]
    if np.any(top2[:, 1] <= np.maximum(top2[:, 0], far_b) * (1.0 + 1e-9)):
        return None
    order = ccw[(j0[:, None] + np.arange(m)) % m]  # (G, m): counter-clockwise from the start
    wc = np.take_along_axis(w, order[..., None], axis=1)
    o0 = wc.mean(axis=1)  # (G, 2), strictly inside a strictly convex polygon
    ang = np.arctan2(wc[..., 1] - o0[:, None, 1], wc[..., 0] - o0[:, None, 0])
    rel = np.mod(ang - ang[:, :1], _TWO_PI)
    if np.any(np.diff(rel, axis=1) <= 0):
        return None
    c, s = np.cos(theta)[None, :], np.sin(theta)[None, :]
    hx, hz = geom.hinge[:, 0, None], geom.hinge[:, 1, None]
    rx, rz = o0[:, 0, None] - hx, o0[:, 1, None] - hz
    ox, oz = hx + rx * c + rz * s, hz - rx * s + rz * c  # (G, T): O at each wing angle
    ang0 = ang[:, :1] - theta[None, :]  # angle of the start vertex about O, (G, T)
    ac = np.mod(
        np.arctan2(
            geom.body[:, None, :, 1] - oz[..., None], geom.body[:, None, :, 0] - ox[..., None]
        )
        - ang0[..., None],
        _TWO_PI,
    )  # (G, T, 4)
    rank = np.stack([np.searchsorted(rel[g], ac[g], side="right") for g in range(G)])
    B, L = G * T, m + 4
    ac, rank = ac.reshape(B, 4), rank.reshape(B, 4)
    corner_order = np.argsort(ac, axis=1, kind="stable")
    corner_pos = np.take_along_axis(rank, corner_order, 1) + np.arange(4)
    hist = np.bincount(
        (np.arange(B)[:, None] * (m + 1) + rank).ravel(), minlength=B * (m + 1)
    ).reshape(B, m + 1)
    wing_pos = np.arange(m) + np.cumsum(hist, axis=1)[:, :m]
    rows = np.arange(B)[:, None]
    seq = np.empty((B, L + 1), dtype=np.intp)
    seq[rows, wing_pos] = np.repeat(4 + order, T, axis=0)
    seq[rows, corner_pos] = corner_order
    seq[:, L] = seq[:, 0]  # close the loop on the start
    return _stack_scan(x, z, seq, TOL_CROSS * np.repeat(geom.scale, T) ** 2)


def _stack_scan(
    x: np.ndarray, z: np.ndarray, seq: np.ndarray, tol: np.ndarray, reset: int | None = None
) -> tuple[np.ndarray, np.ndarray]:
    """The stack scan shared by the monotone chain and Graham's scan, vectorised over rows.

    Pushes the points ``seq[:, k]`` (indices into x, z; shape (B, K)) in turn, first popping
    every top point that does not make a strict left turn (cross product <= tol). From column
    ``reset`` on, the stack below is kept (the monotone chain's upper pass). The last point
    pushed repeats the first, so the hull has ``top - 1`` vertices.
    """
    B, K = seq.shape
    ids = np.ascontiguousarray(seq.T)  # (K, B)
    flat_ids = ids + (np.arange(B) * x.shape[1])[None, :]  # into x.ravel(), level-major
    xs, zs = x.ravel()[flat_ids], z.ravel()[flat_ids]
    scan = _Scan(x, z, tol, K)
    rows = np.arange(B)
    # The two top entries of every stack, kept apart so that the common no-pop case needs no
    # gather (o below a); buffers are reused because temporaries dominate at this size.
    ox, oz, ax, az = np.zeros(B), np.zeros(B), np.zeros(B), np.zeros(B)
    b1, b2, b3 = np.empty(B), np.empty(B), np.empty(B)
    ok = np.empty(B, dtype=bool)
    top, floor = scan.top, scan.floor
    for k in range(K):
        if k == reset:
            floor = scan.floor = top + 1
        px, pz = xs[k], zs[k]
        np.subtract(ax, ox, out=b1)
        np.subtract(pz, oz, out=b2)
        b1 *= b2
        np.subtract(az, oz, out=b2)
        np.subtract(px, ox, out=b3)
        b2 *= b3
        b1 -= b2
        np.less_equal(b1, tol, out=ok)
        if k < 2 or reset is not None:  # without a reset every stack holds 2 from k = 2 on
            ok &= top >= floor
        cand = np.flatnonzero(ok)
        if cand.size:
            scan.pop(cand, px, pz, (ox, oz, ax, az))
        scan.stack[top * B + rows] = ids[k]
        # The pushed point becomes the top: its column of xs, zs is not read again, so the
        # pops of later columns may overwrite it.
        ox, ax = ax, px
        oz, az = az, pz
        top += 1
    count = top - 1
    h_max = int(count.max())
    idx = scan.stack.reshape(K, B)[:h_max].T.copy()
    idx[np.arange(h_max)[None, :] >= count[:, None]] = 0
    return idx, count


class _Scan:
    """The stacks of :func:`_stack_scan`, one per row, and the pops of its cascades.

    ``stack`` is level-major (entry (level, row) at ``level * B + row``), ``top`` (B,) the
    height of each stack and ``floor`` (B,) the lowest height a pop may leave.
    """

    def __init__(self, x: np.ndarray, z: np.ndarray, tol: np.ndarray, levels: int):
        B = len(x)
        self.x, self.z, self.tol = x, z, tol
        self.xf, self.zf = x.ravel(), z.ravel()
        self.stack = np.zeros(levels * B, dtype=np.intp)
        self.top = np.zeros(B, dtype=np.intp)
        self.floor = np.full(B, 2, dtype=np.intp)

    def pop(
        self,
        cand: np.ndarray,
        px: np.ndarray,
        pz: np.ndarray,
        tops: tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray],
    ) -> None:
        """Pop the stacks ``cand`` until the point (px, pz) (B,) makes a strict left turn.

        ``tops`` are the buffers (ox, oz, ax, az) (B,) of the two top entries (o below a),
        updated in place.
        """
        x, z, tol, stack, top, floor = self.x, self.z, self.tol, self.stack, self.top, self.floor
        ox, oz, ax, az = tops
        B = len(top)
        for _ in range(_POP_SINGLE):  # most cascades are short: pop level by level
            if not cand.size:
                return
            top[cand] -= 1
            ax[cand], az[cand] = ox[cand], oz[cand]
            below = stack[np.maximum(top[cand] - 2, 0) * B + cand]
            ox[cand], oz[cand] = x[cand, below], z[cand, below]
            cand = cand[top[cand] >= floor[cand]]
            if not cand.size:
                return
            cr = (ax[cand] - ox[cand]) * (pz[cand] - oz[cand]) - (az[cand] - oz[cand]) * (
                px[cand] - ox[cand]
            )
            cand = cand[cr <= tol[cand]]
        if cand.size:
            self.pop_deep(cand, px, pz, tops)

    def pop_deep(
        self,
        deep: np.ndarray,
        px: np.ndarray,
        pz: np.ndarray,
        tops: tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray],
    ) -> None:
        """A long cascade (a nearly straight outline can pop the whole stack) of the stacks
        ``deep``: test _POP_BLOCK levels at once; the stack below the top does not change
        meanwhile. Arguments as :meth:`pop`."""
        xf, zf, tol, stack, top, floor = (
            self.xf,
            self.zf,
            self.tol,
            self.stack,
            self.top,
            self.floor,
        )
        ox, oz, ax, az = tops
        B, N = self.x.shape
        top[deep] -= 1
        cand = deep[top[deep] >= floor[deep]]
        width = _POP_BLOCK
        while cand.size:
            level = top[cand, None] - np.arange(width)  # (n, width): the top if popping
            cells = cand[:, None]
            ia = np.take(stack, np.maximum(level - 1, 0) * B + cells) + cells * N
            io = np.take(stack, np.maximum(level - 2, 0) * B + cells) + cells * N
            a_x, a_z = np.take(xf, ia), np.take(zf, ia)
            o_x, o_z = np.take(xf, io), np.take(zf, io)
            cr = (a_x - o_x) * (pz[cells] - o_z) - (a_z - o_z) * (px[cells] - o_x)
            pops = (cr <= tol[cells]) & (level >= floor[cells])
            full = pops.all(axis=1)
            top[cand] -= np.where(full, width, pops.argmin(axis=1))
            cand = cand[full]
            width = min(2 * width, _POP_BLOCK_MAX)
        a = stack[(top[deep] - 1) * B + deep] + deep * N
        o = stack[np.maximum(top[deep] - 2, 0) * B + deep] + deep * N
        ax[deep], az[deep], ox[deep], oz[deep] = xf[a], zf[a], xf[o], zf[o]


def hull_edges(
    x: np.ndarray, z: np.ndarray, idx: np.ndarray, count: np.ndarray
) -> dict[str, np.ndarray]:
    """Every hull edge of B point sets, padded: arrays of shape (B, H_max).

    Keys: ``valid``; ``ia``, ``ib`` (point indices of the start and end, counter-clockwise);
    ``ax``, ``az``, ``bx``, ``bz`` (their coordinates, m); ``ex``, ``ez``, ``e2`` (edge vector
    and squared length, 1 where not valid); ``count`` (B,).

    Parameters
    ----------
    x, z : ndarray, shape (B, N)
        The points (m).
    idx, count : ndarray of int, shapes (B, H_max) and (B,)
        The hulls, as :func:`hull_batch` returns them.
    """
    B, H = idx.shape
    valid = np.arange(H)[None, :] < count[:, None]
    flat_idx = idx + (np.arange(B) * x.shape[1])[:, None]  # into x.ravel()
    ax, az = x.ravel()[flat_idx], z.ravel()[flat_idx]
    ib, bx, bz = (cyclic_next(a, count) for a in (idx, ax, az))
    ex, ez = bx - ax, bz - az
    e2 = ex * ex
    e2 += ez * ez
    e2[~valid] = 1.0
    return {
        "valid": valid,
        "ia": idx,
        "ib": ib,
        "ax": ax,
        "az": az,
        "bx": bx,
        "bz": bz,
        "ex": ex,
        "ez": ez,
        "e2": e2,
        "count": count,
    }


def cyclic_next(a: np.ndarray, count: np.ndarray) -> np.ndarray:
    """Each row of ``a`` (B, H) moved one column left, cyclically over its ``count`` entries.

    Parameters
    ----------
    a : ndarray, shape (B, H)
        Values per hull vertex or edge, padded past ``count``.
    count : ndarray of int, shape (B,)
        Entries of each row, >= 1.
    """
    out = np.empty_like(a)
    out[:, :-1] = a[:, 1:]
    out[:, -1] = a[:, -1]  # padding stays finite (a garbage value could be NaN)
    out[np.arange(len(a)), count - 1] = a[:, 0]
    return out


def edge_frame(
    ax: np.ndarray, az: np.ndarray, bx: np.ndarray, bz: np.ndarray
) -> tuple[np.ndarray, ...]:
    """Edge vector, squared length, outward unit normal and resting theta_body (u = -n).

    Parameters
    ----------
    ax, az, bx, bz : ndarray
        Start and end of each counter-clockwise hull edge (m), one shape.

    Returns
    -------
    tuple of ndarray
        ex, ez (m), e2 (m^2; 1 for a zero-length edge), nx, nz (-) and theta_body (rad), each
        of the input shape.
    """
    ex, ez = bx - ax, bz - az
    e2 = ex * ex + ez * ez
    e2 = np.where(e2 > 0.0, e2, 1.0)
    el = np.sqrt(e2)
    # u = -n is along (-ez, ex); its theta_body is atan2(ex, ez) (the double negation is exact).
    return ex, ez, e2, ez / el, -ex / el, theta_body_from_sagittal_up(-ez, ex)
