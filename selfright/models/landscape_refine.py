"""The minimax barrier at a fine resolution by coarse-to-fine refinement (docs/landscape.md).

A full grid at 0.05 deg has 26 million cells; the barrier needs only two places of it: the floor
of the start basin and the saddle. :func:`refined_barrier` computes a coarse landscape, then, in
stages of at most :data:`STAGE_FACTOR_MAX` times finer, a small window around each: the floor by
steepest descent in its window, the saddle as the lowest level at which the start side and the
target side of the previous stage meet inside the window. Every fine cell lies on the fine grid
that a brute-force landscape at the same step would use, so the result is that landscape's
barrier whenever its floor and saddle lie in the windows.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np
from scipy import ndimage

from selfright.errors import (
    InputError,
    check_memory,
    check_positive_int,
    check_range,
)
from selfright.geometry.orientation import up_direction, wrap_angle
from selfright.models.landscape import Landscape, Shape, energy_landscape
from selfright.units import DEG

STAGE_FACTOR_MAX = 20
"""Largest refinement of one stage (fine cells per coarse cell along each axis)."""
RESOLUTION_MIN = 1e-4 * DEG
"""Finest effective resolution (rad) of :func:`refined_barrier`: 0.0001 deg."""
BYTES_PER_WINDOW_CELL = 200
"""Memory (bytes) per window cell: its angles, up direction, height and labels, with a margin
(the heights are computed in blocks, so the hull's size does not count)."""
WINDOW_GROWTH = (1, 2, 4)
"""Widths of the saddle window tried in turn, in units of ``window``, until the sides meet."""
_EIGHT = np.ones((3, 3), dtype=bool)


@dataclass(frozen=True)
class RefinedBarrier:
    """The barrier to upright at a fine resolution (docs/landscape.md). Angles rad, lengths m.

    Attributes
    ----------
    barrier : float
        Saddle height minus the start floor, m (0 when start and upright are one basin).
    start, target, saddle : ndarray, shape (3,)
        (pitch, roll, z_com) of the start basin's floor, the upright basin's floor and the
        saddle, on the fine grid.
    resolution : float
        The effective (finest) grid step, rad.
    stages : tuple of int
        The refinement factor of each stage.
    cells : int
        Fine cells evaluated in all the windows together.
    converged : bool
        False when a window held no crossing between the sides; the barrier is then the
        coarser stage's.
    coarse : Landscape
        The coarse landscape the refinement started from.
    """

    barrier: float
    start: np.ndarray
    target: np.ndarray
    saddle: np.ndarray
    resolution: float
    stages: tuple[int, ...]
    cells: int
    converged: bool
    coarse: Landscape


@dataclass(frozen=True)
class _Window:
    """A patch of the (pitch, roll) torus: heights ``z`` (m) on ``(2w + 1)^2`` cells of step
    ``step`` (rad) centred on ``centre`` (pitch, roll); ``side`` marks the cells of the start
    side (1) and the target side (2) below the stage's saddle level, 0 elsewhere."""

    centre: tuple[float, float]
    step: float
    w: int
    z: np.ndarray
    side: np.ndarray


def _canonical(point: np.ndarray) -> np.ndarray:
    """(pitch, roll, z) with pitch in [-90, 90] deg and roll in [-180, 180): the same
    orientation, by (p, r) = (180 - p, r + 180)."""
    p = float(wrap_angle(float(point[0])))
    r = float(point[1])
    if abs(p) > math.pi / 2:
        p, r = float(wrap_angle(math.pi - p)), r + math.pi
    return np.array([p, float(wrap_angle(r)), float(point[2])])


def refine_stages(ratio: int) -> tuple[int, ...]:
    """Stage factors of at most :data:`STAGE_FACTOR_MAX` whose product is ``ratio``.

    Parameters
    ----------
    ratio : int
        Coarse step over fine step, >= 1.
    """
    stages = []
    left = ratio
    while left > 1:
        f = next((d for d in range(min(left, STAGE_FACTOR_MAX), 1, -1) if left % d == 0), left)
        stages.append(f)
        left //= f
    return tuple(stages)


def _window_heights(shape: Shape, centre: tuple[float, float], step: float, w: int) -> np.ndarray:
    """z_CoM (m) on the window's (2w + 1, 2w + 1) cells, rows pitch, columns roll."""
    k = step * np.arange(-w, w + 1)
    P, R = np.meshgrid(centre[0] + k, centre[1] + k, indexing="ij")
    up = up_direction(P, R).reshape(-1, 3)
    pts = np.ascontiguousarray(shape.points.T)
    low = np.empty(len(up))
    rows = max(16, (1 << 16) // pts.shape[1])
    for s in range(0, len(up), rows):
        np.min(up[s : s + rows] @ pts, axis=1, out=low[s : s + rows])
    return (up @ shape.com - low).reshape(P.shape)


def _descend(z: np.ndarray, i: int, j: int) -> tuple[int, int]:
    """Steepest descent over 8 neighbours in the 2-D array ``z`` from cell (i, j)."""
    while True:
        lo_i, lo_j = max(i - 1, 0), max(j - 1, 0)
        block = z[lo_i : i + 2, lo_j : j + 2]
        a, b = np.unravel_index(int(np.argmin(block)), block.shape)
        if block[a, b] >= z[i, j]:
            return i, j
        i, j = lo_i + int(a), lo_j + int(b)


def _floor(shape: Shape, point: np.ndarray, stages: tuple[int, ...], step: float, window: int):
    """The floor (pitch, roll, z) that the coarse minimum ``point`` drains to on the fine grid,
    and the cells evaluated."""
    centre = (float(point[0]), float(point[1]))
    cells = 0
    for f in stages:
        step /= f
        w = window * f
        for _ in range(8):  # recentre while the descent ends on the window's edge
            z = _window_heights(shape, centre, step, w)
            cells += z.size
            i, j = _descend(z, w, w)
            centre = (centre[0] + (i - w) * step, centre[1] + (j - w) * step)
            if 0 < i < 2 * w and 0 < j < 2 * w:
                break
    floor = float(_window_heights(shape, centre, step, 0)[0, 0])
    return np.array([centre[0], centre[1], floor]), cells


def _torus_labels(mask: np.ndarray) -> np.ndarray:
    """8-connected component labels of ``mask`` (n, n) on the torus (wrap in both axes)."""
    lab, k = ndimage.label(mask, structure=_EIGHT)
    parent = np.arange(k + 1)

    def find(a: int) -> int:
        while parent[a] != a:
            parent[a] = parent[parent[a]]
            a = int(parent[a])
        return a

    for shift in (-1, 0, 1):
        for a, b in ((lab[0], np.roll(lab[-1], shift)), (lab[:, 0], np.roll(lab[:, -1], shift))):
            for u, v in zip(
                a[(a > 0) & (b > 0)].tolist(), b[(a > 0) & (b > 0)].tolist(), strict=True
            ):
                ru, rv = find(u), find(v)
                if ru != rv:
                    parent[max(ru, rv)] = min(ru, rv)
    roots = np.array([find(a) for a in range(k + 1)])
    return roots[lab]


def _torus_cells(ls: Landscape, point: np.ndarray) -> list[tuple[int, int]]:
    """The two torus cells of the orientation ``point``: (p, r) and (180 - p, r + 180)."""
    n = len(ls.pitch)
    i = round((float(point[0]) + math.pi) / ls.resolution) % n
    j = round((float(point[1]) + math.pi) / ls.resolution) % n
    return [(i, j), ((n // 2 - i) % n, (j + n // 2) % n)]


def _torus_sides(labels: np.ndarray, ls: Landscape) -> np.ndarray:
    """Sides (1 start, 2 target, 0 neither) from component ``labels`` (n, n) of the torus."""

    def comps(point: np.ndarray) -> list[int]:
        return [int(labels[c]) for c in _torus_cells(ls, point) if labels[c] > 0]

    side = np.zeros(labels.shape, dtype=np.int8)
    side[np.isin(labels, comps(ls.start))] = 1
    side[np.isin(labels, comps(ls.target))] = 2
    return side


def _torus_joined(z: np.ndarray, ls: Landscape, level: float) -> np.ndarray | None:
    """Component labels of ``z <= level`` on the torus if start and target share one."""
    labels = _torus_labels(z <= level)
    a = {int(labels[c]) for c in _torus_cells(ls, ls.start)} - {0}
    b = {int(labels[c]) for c in _torus_cells(ls, ls.target)} - {0}
    return labels if a & b else None


def _torus_crossing(z: np.ndarray, ls: Landscape) -> tuple[np.ndarray, np.ndarray] | None:
    """The lowest crossing from start to target over the torus heights ``z`` (n, n): the saddle
    (pitch, roll, z) and the sides below it; None when blocked cells cut every route."""
    levels = np.unique(z[np.isfinite(z)])
    if levels.size == 0 or _torus_joined(z, ls, float(levels[-1])) is None:
        return None
    lo, hi = 0, levels.size - 1
    while lo < hi:
        mid = (lo + hi) // 2
        if _torus_joined(z, ls, float(levels[mid])) is None:
            lo = mid + 1
        else:
            hi = mid
    level = float(levels[lo])
    joined = _torus_joined(z, ls, level)
    assert joined is not None
    ii, jj = np.nonzero((z == level) & (joined > 0))
    i, j = int(ii[0]), int(jj[0])
    saddle = np.array([ls.pitch[i], ls.roll[j], level])
    return saddle, _torus_sides(_torus_labels(z < level), ls)


def _coarse_candidates(ls: Landscape, window: int, delta: float, most: int) -> list:
    """Coarse crossings within ``delta`` (m) of the lowest: each found with the windows of the
    ones before blocked (both torus copies), at most ``most``; (saddle, sides) pairs."""
    z = np.array(ls.z_com, dtype=float)
    n = len(ls.pitch)
    out: list[tuple[np.ndarray, np.ndarray]] = []
    while len(out) < most:
        found = _torus_crossing(z, ls)
        if found is None or (out and found[0][2] > out[0][0][2] + delta):
            break
        out.append(found)
        k = np.arange(-window, window + 1)
        for i, j in _torus_cells(ls, found[0]):
            z[np.ix_((i + k) % n, (j + k) % n)] = np.inf
    return out


def _seeds(prev: _Window | Landscape, sides: np.ndarray, centre, step: float, f: int, w: int):
    """The previous stage's sides on the new window's cells that lie on the previous grid."""
    k = np.arange(-w, w + 1)
    on = k % f == 0
    seeds = np.zeros((2 * w + 1, 2 * w + 1), dtype=np.int8)
    if isinstance(prev, Landscape):
        n = len(prev.pitch)
        i = np.rint((centre[0] + k[on] * step + math.pi) / prev.resolution).astype(int) % n
        j = np.rint((centre[1] + k[on] * step + math.pi) / prev.resolution).astype(int) % n
        seeds[np.ix_(on, on)] = sides[np.ix_(i, j)]
        return seeds
    i = np.rint((centre[0] + k[on] * step - prev.centre[0]) / prev.step).astype(int) + prev.w
    j = np.rint((centre[1] + k[on] * step - prev.centre[1]) / prev.step).astype(int) + prev.w
    ok_i, ok_j = (i >= 0) & (i <= 2 * prev.w), (j >= 0) & (j <= 2 * prev.w)
    sub = np.zeros((on.sum(), on.sum()), dtype=np.int8)
    sub[np.ix_(ok_i, ok_j)] = sides[np.ix_(i[ok_i], j[ok_j])]
    seeds[np.ix_(on, on)] = sub
    return seeds


def _meets(z: np.ndarray, seeds: np.ndarray, level: float) -> np.ndarray | None:
    """The labels of ``z <= level`` if some component holds seeds of both sides, else None."""
    lab, _ = ndimage.label(z <= level, structure=_EIGHT)
    a = np.unique(lab[(seeds == 1) & (lab > 0)])
    b = np.unique(lab[(seeds == 2) & (lab > 0)])
    return lab if np.intersect1d(a, b).size else None


def _crossing(z: np.ndarray, seeds: np.ndarray) -> float | None:
    """The lowest level (m) at which the two sides' seeds meet in ``z``; None if they never do."""
    levels = np.unique(z)
    if _meets(z, seeds, float(levels[-1])) is None:
        return None
    lo, hi = 0, levels.size - 1
    while lo < hi:
        mid = (lo + hi) // 2
        if _meets(z, seeds, float(levels[mid])) is None:
            lo = mid + 1
        else:
            hi = mid
    return float(levels[lo])


def _saddle_stage(shape: Shape, prev, sides, centre, step: float, f: int, w: int):
    """One stage around ``centre``: the new window (with its sides) and the saddle, or None."""
    for _ in range(8):  # recentre while the saddle lies on the window's edge
        z = _window_heights(shape, centre, step, w)
        seeds = _seeds(prev, sides, centre, step, f, w)
        level = _crossing(z, seeds)
        if level is None:
            return None
        lab = _meets(z, seeds, level)
        assert lab is not None
        ii, jj = np.nonzero((z == level) & (lab > 0))
        i, j = int(ii[0]), int(jj[0])
        saddle = np.array([centre[0] + (i - w) * step, centre[1] + (j - w) * step, level])
        if 0 < i < 2 * w and 0 < j < 2 * w:
            break
        centre = (float(saddle[0]), float(saddle[1]))
    below, _ = ndimage.label(z < level, structure=_EIGHT)
    new_sides = np.zeros(z.shape, dtype=np.int8)
    for s in (1, 2):
        comps = np.unique(below[(seeds == s) & (below > 0)])
        new_sides[np.isin(below, comps) & (below > 0)] = s
    return _Window(centre, step, w, z, new_sides), saddle


def _refine_saddle(
    shape: Shape,
    ls: Landscape,
    sides: np.ndarray,
    saddle: np.ndarray,
    stages: tuple[int, ...],
    window: int,
):
    """Refine one coarse crossing through ``stages``: ((saddle, converged), cells evaluated)."""
    prev: _Window | Landscape = ls
    step, cells = ls.resolution, 0
    for f in stages:
        step /= f
        found = None
        for grow in WINDOW_GROWTH:  # a window without a crossing is widened
            found = _saddle_stage(
                shape, prev, sides, (saddle[0], saddle[1]), step, f, grow * window * f
            )
            if found is not None:
                break
        if found is None:
            return (saddle, False), cells
        window_k, saddle = found
        sides = window_k.side
        cells += window_k.z.size
        prev = window_k
    return (saddle, True), cells


def check_refinement(resolution: float, coarse_resolution: float, window: int) -> int:
    """The refinement ratio ``coarse_resolution / resolution``, checked (docs/inputs.md).

    Parameters
    ----------
    resolution : float
        Effective fine step (rad), in [:data:`RESOLUTION_MIN`, ``coarse_resolution``], dividing
        ``coarse_resolution``.
    coarse_resolution : float
        Step of the coarse landscape (rad).
    window : int
        Half-width of each window in cells of the stage before it, in [1, 50].
    """
    res = check_range("resolution", resolution, RESOLUTION_MIN, coarse_resolution, unit="rad")
    q = coarse_resolution / res
    if abs(q - round(q)) > 1e-6 * q:
        raise InputError(
            f"resolution ({res / DEG:g} deg) must divide the coarse resolution "
            f"({coarse_resolution / DEG:g} deg)"
        )
    check_positive_int("window", window, lo=1, hi=50)
    ratio = round(q)
    side = 2 * window * WINDOW_GROWTH[-1] * max(refine_stages(ratio) or (1,)) + 1
    check_memory(
        f"a refinement window of {side} x {side} cells",
        BYTES_PER_WINDOW_CELL * float(side) ** 2,
        "use a smaller window or a finer coarse resolution",
    )
    return ratio


def refined_barrier(
    shape: Shape,
    *,
    resolution: float = 0.05 * DEG,
    coarse_resolution: float = 1.0 * DEG,
    window: int = 3,
    start: tuple[float, float] | None = None,
    min_depth: float = 1e-5,
) -> RefinedBarrier:
    """The barrier to upright on a grid of step ``resolution``, by coarse-to-fine refinement.

    A coarse :func:`~selfright.models.landscape.energy_landscape` locates the start floor, the
    upright floor and the saddle; each stage then refines them in windows of ``window`` cells
    (of the stage before) on either side (docs/landscape.md, "Exact barriers at fine
    resolution"). The floors drain by steepest descent; the saddle is the lowest level at which
    the start side and the target side (the previous stage's components below its saddle)
    meet within the window. A floor or saddle on a window's edge moves the window there.

    Parameters
    ----------
    shape : Shape
        The body.
    resolution : float
        Effective fine step (rad), dividing ``coarse_resolution``, at least
        :data:`RESOLUTION_MIN`.
    coarse_resolution : float
        Step of the coarse landscape (rad), as for ``energy_landscape``.
    window : int
        Half-width of the windows in cells of the stage before, in [1, 50].
    start : (float, float) or None
        Start orientation (pitch, roll) (rad), as for ``energy_landscape``; None: upside down.
    min_depth : float
        Basin merging depth (m) of the coarse landscape.
    """
    ls = energy_landscape(shape, resolution=coarse_resolution, min_depth=min_depth, start=start)
    ratio = check_refinement(resolution, ls.resolution, window)
    stages = refine_stages(ratio)
    start_floor, n_start = _floor(shape, ls.start, stages, ls.resolution, window)
    target_floor, n_target = _floor(shape, ls.target, stages, ls.resolution, window)
    cells = n_start + n_target
    saddle, converged = np.array(ls.saddle, dtype=float), True
    if ls.barrier > 0.0:
        radius = float(np.linalg.norm(shape.points - shape.com, axis=1).max())
        best = None
        for coarse_saddle, sides in _coarse_candidates(ls, window, 0.5 * radius * ls.resolution, 4):
            found, n_cells = _refine_saddle(shape, ls, sides, coarse_saddle, stages, window)
            cells += n_cells
            if best is None or found[0][2] < best[0][2]:
                best = found
        assert best is not None
        saddle, converged = best
    barrier = max(float(saddle[2]) - float(start_floor[2]), 0.0) if ls.barrier > 0 else 0.0
    return RefinedBarrier(
        barrier=barrier,
        start=_canonical(start_floor),
        target=_canonical(target_floor),
        saddle=_canonical(saddle if ls.barrier > 0 else start_floor),
        resolution=ls.resolution / ratio,
        stages=stages,
        cells=cells,
        converged=converged,
        coarse=ls,
    )
