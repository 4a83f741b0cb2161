"""Plain, per-orientation reference versions of the landscape computations (docs/landscape.md).

These loops share no code with :mod:`selfright.landscape`: each orientation is built as a
rotation matrix ``R = R_y(p) R_x(r)``, every point is rotated, and the CoM height is read off
the world Z components. The minimax barrier is a Dijkstra search on the full pitch-roll torus
(8 neighbours, wrap-around in both axes), on which every cell is identified with its copy
(180 - p, r + 180) and the pole rows p = +-90 deg are one node each.
"""

from __future__ import annotations

import heapq
import math

import numpy as np


def rotation(pitch: float, roll: float) -> np.ndarray:
    """World-from-body rotation ``R_y(pitch) R_x(roll)``, shape (3, 3)."""
    cp, sp, cr, sr = math.cos(pitch), math.sin(pitch), math.cos(roll), math.sin(roll)
    Ry = np.array([[cp, 0.0, sp], [0.0, 1.0, 0.0], [-sp, 0.0, cp]])
    Rx = np.array([[1.0, 0.0, 0.0], [0.0, cr, -sr], [0.0, sr, cr]])
    return Ry @ Rx


def com_height(points: np.ndarray, com: np.ndarray, pitch: float, roll: float) -> float:
    """``(R c)_Z - min_i (R p_i)_Z`` for one orientation (m)."""
    R = rotation(pitch, roll)
    lowest = min(float((R @ p)[2]) for p in points)
    return float((R @ com)[2]) - lowest


def landscape_grid(points: np.ndarray, com: np.ndarray, resolution_deg: float) -> np.ndarray:
    """z_CoM on the torus grid [-180, 180)^2, shape (n, n) indexed [pitch, roll]."""
    n = round(360.0 / resolution_deg)
    angles = [math.radians(-180.0 + k * resolution_deg) for k in range(n)]
    z = np.empty((n, n))
    for i, p in enumerate(angles):
        for j, r in enumerate(angles):
            z[i, j] = com_height(points, com, p, r)
    return z


def _node(n: int, i: int, j: int) -> tuple[int, int]:
    """Canonical node of torus cell (i, j): the copy with p in [-90, 90] deg, poles collapsed."""
    i, j = i % n, j % n
    if not n // 4 <= i <= 3 * n // 4:
        i, j = (n // 2 - i) % n, (j + n // 2) % n
    if i in (n // 4, 3 * n // 4):
        j = 0
    return (i, j)


def _neighbours(n: int, i: int, j: int) -> set[tuple[int, int]]:
    cells = [(i, jj) for jj in range(n)] if i in (n // 4, 3 * n // 4) else [(i, j)]
    out = set()
    for ii, jj in cells:
        for di in (-1, 0, 1):
            for dj in (-1, 0, 1):
                if di or dj:
                    out.add(_node(n, ii + di, jj + dj))
    out.discard((i, j))
    return out


def minimax(z: np.ndarray, start: tuple[int, int]) -> dict[tuple[int, int], float]:
    """Minimax height from torus cell ``start`` to every node (plain Dijkstra, heapq)."""
    n = z.shape[0]
    s = _node(n, *start)
    best = {s: float(z[s])}
    heap = [(float(z[s]), s)]
    done = set()
    while heap:
        d, u = heapq.heappop(heap)
        if u in done:
            continue
        done.add(u)
        for v in _neighbours(n, *u):
            nd = max(d, float(z[v]))
            if nd < best.get(v, math.inf):
                best[v] = nd
                heapq.heappush(heap, (nd, v))
    return best


def descend(z: np.ndarray, start: tuple[int, int]) -> tuple[int, int]:
    """Follow the steepest strictly-descending neighbour from ``start`` to a local minimum."""
    n = z.shape[0]
    u = _node(n, *start)
    while True:
        v = min(sorted(_neighbours(n, *u)), key=lambda c: z[c])
        if z[v] < z[u]:
            u = v
        else:
            return u


def barrier(z: np.ndarray) -> tuple[float, float, float]:
    """(barrier to upright, escape barrier, start height) on the torus grid (m).

    The start is the minimum reached by steepest descent from (0, -180), the target that from
    (0, 0); the escape barrier is the minimax height into any cell that drains elsewhere.
    """
    n = z.shape[0]
    s = descend(z, (n // 2, 0))
    t = descend(z, (n // 2, n // 2))
    best = minimax(z, s)
    z0 = float(z[s])
    to_upright = 0.0 if t == s else best[t] - z0
    escape = math.inf
    for c in best:
        if descend(z, c) != s:
            escape = min(escape, best[c] - z0)
    return to_upright, escape, z0
