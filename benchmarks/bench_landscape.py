"""Benchmark of the pitch-roll landscape (docs/landscape.md); prints one JSON document.

* One 1-deg landscape of robot-83g with its barrier (target < 0.1 s), at closed wings (the most
  hull vertices) and at 60 deg. The grid is the periodic 360 x 360 torus, i.e. the 361 x 361
  closed grid without its duplicated last row and column; the computation runs on its half
  (181 x 360, every orientation once).
* A 19 x 19 theta_L x theta_R barrier grid (target < 30 s) at 1-deg landscapes.
* The plain per-orientation reference loop (tests/landscape_reference.py), timed on a random
  subset of the orientations and scaled to the full torus grid, and its Dijkstra barrier search
  on the full 1-deg torus, both against the vectorised code in the same run.

Usage: ``python benchmarks/bench_landscape.py [--quick]`` (quick: fewer repeats, a 7 x 7 grid).
"""

from __future__ import annotations

import json
import math
import platform
import statistics
import sys
import time
from pathlib import Path

import numpy as np

sys.path.insert(0, str(Path(__file__).resolve().parent.parent / "tests"))

import landscape_reference as ref

from selfright import presets
from selfright.geometry.shape import shape_points, total_com
from selfright.models.landscape import barrier_grid, energy_landscape, robot_shape

DEG = math.pi / 180.0


def _times(fn, repeats: int) -> list[float]:
    out = []
    for _ in range(repeats):
        start = time.perf_counter()
        fn()
        out.append(time.perf_counter() - start)
    return out


def main(quick: bool = False) -> dict[str, object]:
    m = presets.get("robot-83g")
    repeats = 3 if quick else 10
    doc: dict[str, object] = {
        "benchmark": "landscape",
        "python": platform.python_version(),
        "numpy": np.__version__,
        "cpu_count": __import__("os").cpu_count(),
        "note": "shared machine: timings are indicative",
    }
    singles = []
    for theta_deg in (0.0, 60.0):
        th = theta_deg * DEG
        shape_s = _times(lambda th=th: robot_shape(m, th, th), repeats)
        shape = robot_shape(m, th, th)
        energy_landscape(shape)  # warm the grid caches
        land_s = _times(lambda shape=shape: energy_landscape(shape), repeats)
        ls = energy_landscape(shape)
        singles.append(
            {
                "wings_deg": [theta_deg, theta_deg],
                "orientations": int(ls.z_com.size),
                "hull_vertices": int(len(shape.points)),
                "landscape_s_min": min(land_s),
                "landscape_s_median": statistics.median(land_s),
                "shape_s_median": statistics.median(shape_s),
                "barrier_m": ls.barrier,
                "escape_barrier_m": ls.escape_barrier,
                "ray_barrier_m": ls.ray_barrier,
                "target_s": 0.1,
            }
        )
    doc["landscape_1deg"] = singles

    n = 7 if quick else 19
    thetas = np.linspace(0.0, m.theta_wing_max, n)
    start = time.perf_counter()
    grid = barrier_grid(m, thetas, thetas, 1.0 * DEG)
    doc["barrier_grid"] = {
        "shape": [n, n],
        "resolution_deg": 1.0,
        "seconds": time.perf_counter() - start,
        "target_s": 30.0,
        "barrier_mm_min": float(np.min(grid.barrier) * 1e3),
        "barrier_mm_max": float(np.max(grid.barrier) * 1e3),
    }

    # The plain reference: every raw point rotated per orientation (no hull), on a subset.
    th = 60.0 * DEG
    pts, com = shape_points(m, th, th), total_com(m, th, th)
    rng = np.random.default_rng(0)
    subset = 500 if quick else 3000
    cells = rng.integers(0, 360, size=(subset, 2))
    angles = -math.pi + cells * DEG
    start = time.perf_counter()
    for p, r in angles:
        ref.com_height(pts, com, p, r)
    per = (time.perf_counter() - start) / subset
    fast = singles[1]["landscape_s_min"]
    ls = energy_landscape(robot_shape(m, th, th))
    start = time.perf_counter()
    ref.minimax(ls.z_com, (180, 0))
    dijkstra_s = time.perf_counter() - start
    doc["reference"] = {
        "method": "per-orientation loop over all raw points, timed on a random subset and "
        "scaled to the 360 x 360 grid; Dijkstra (heapq) minimax on the full grid",
        "orientations_timed": subset,
        "seconds_per_orientation": per,
        "landscape_scaled_s": per * 360 * 360,
        "dijkstra_barrier_s": dijkstra_s,
        "total_s": per * 360 * 360 + dijkstra_s,
        "ratio_to_vectorised": (per * 360 * 360 + dijkstra_s) / fast,
    }
    return doc


if __name__ == "__main__":
    print(json.dumps(main(quick="--quick" in sys.argv), indent=2))
