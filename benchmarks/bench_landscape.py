"""Benchmark of the pitch-roll landscape (docs/landscape.md); prints one JSON document.

* One 1-deg landscape of robot-83g with its barrier (target < 0.1 s), at closed wings (the most
  hull vertices) and at 60 deg. The grid is the periodic 360 x 360 torus, i.e. the 361 x 361
  closed grid without its duplicated last row and column; the computation runs on its half
  (181 x 360, every orientation once).
* A 19 x 19 theta_L x theta_R barrier grid (target < 30 s) at 1-deg landscapes, and a 7 x 7 one
  with the grid heights from each tile's candidate vertices against every hull vertex at every
  cell, interleaved (CPU time, the speed-up, and that the barriers agree to the bit).
* The plain per-orientation reference loop (tests/landscape_reference.py), timed on a random
  subset of the orientations and scaled to the full torus grid, and its Dijkstra barrier search
  on the full 1-deg torus, both against the vectorised code in the same run.

* An assembly of mesh parts with about 9,000 vertices (written as OBJ files to a temporary
  folder): one 1-deg landscape (target < 0.1 s), a 201-angle wing sweep with continuation
  (target < 30 s on 2 cores) and the barrier refined to an effective 0.05 deg (target: under 10
  times the 1-deg landscape).

Usage: ``python benchmarks/bench_landscape.py [--quick]`` (quick: fewer repeats, a 7 x 7 grid,
a 21-angle sweep).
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
from selfright.geometry.assembly import load_assembly
from selfright.geometry.shape import shape_points, total_com
from selfright.models import landscape
from selfright.models.landscape import barrier_grid, energy_landscape, robot_shape
from selfright.models.landscape_refine import refined_barrier
from selfright.models.landscape_scan import assembly_shape, landscape_scan

DEG = math.pi / 180.0


def _times(fn, repeats: int) -> list[float]:
    out = []
    for _ in range(repeats):
        start = time.perf_counter()
        fn()
        out.append(time.perf_counter() - start)
    return out


def _tiled_against_full_product(m, repeats: int) -> dict[str, object]:
    """A 7 x 7 barrier grid at 1 deg with the tiled grid heights and with every hull vertex at
    every cell, interleaved in one run (CPU seconds), and whether the barriers agree to the bit."""
    thetas = np.linspace(0.0, m.theta_wing_max, 7)
    tiled = landscape._grid_heights
    times: dict[str, list[float]] = {"tiled": [], "full_product": []}
    grids = {}
    try:
        for _ in range(repeats):
            for name, fn in (("full_product", landscape._grid_heights_all), ("tiled", tiled)):
                landscape._grid_heights = fn
                start = time.process_time()
                grids[name] = barrier_grid(m, thetas, thetas, resolution=1.0 * DEG)
                times[name].append(time.process_time() - start)
    finally:
        landscape._grid_heights = tiled
    a, b = grids["tiled"], grids["full_product"]
    fields = ("barrier", "escape_barrier", "ray_barrier", "heading_change")
    return {
        "shape": [7, 7],
        "cpu_s_tiled_min": min(times["tiled"]),
        "cpu_s_full_product_min": min(times["full_product"]),
        "speed_up": min(times["full_product"]) / min(times["tiled"]),
        "bit_identical": all(np.array_equal(getattr(a, f), getattr(b, f)) for f in fields),
    }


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
    grid = barrier_grid(m, thetas, thetas, resolution=1.0 * DEG)
    doc["barrier_grid"] = {
        "shape": [n, n],
        "resolution_deg": 1.0,
        "seconds": time.perf_counter() - start,
        "target_s": 30.0,
        "barrier_mm_min": float(np.min(grid.barrier) * 1e3),
        "barrier_mm_max": float(np.max(grid.barrier) * 1e3),
    }
    doc["barrier_grid_heights"] = _tiled_against_full_product(m, 2 if quick else 3)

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
    doc["assembly"] = _assembly_benchmarks(repeats, 21 if quick else 201)
    return doc


def _write_assembly(folder: Path) -> Path:
    """A winged robot of mesh parts, about 9,000 vertices, in mm with its z axis ventral."""
    import trimesh

    def save(mesh: trimesh.Trimesh, name: str) -> None:
        mesh.export(folder / f"{name}.obj")

    shell = trimesh.creation.icosphere(subdivisions=4)
    shell.apply_scale([60.0, 40.0, 15.0])
    save(shell, "shell")
    parts = ['[[part]]\nmesh = "shell.obj"\nmass_kg = 0.05\n']
    motor = trimesh.creation.icosphere(subdivisions=4)
    motor.apply_scale([12.0, 12.0, 6.0])
    save(motor, "motor")
    parts.append('[[part]]\nmesh = "motor.obj"\nmass_kg = 0.02\n')
    inner = [
        ("battery", [40, 30, 10], [-10, 0, 3], 0.025),
        ("board", [50, 35, 2], [5, 0, -4], 0.01),
    ]
    for name, ext, at, mass in inner:
        box = trimesh.creation.box(extents=ext)
        box = box.subdivide().subdivide().subdivide()
        box.apply_translation(at)
        save(box, name)
        parts.append(f'[[part]]\nmesh = "{name}.obj"\nmass_kg = {mass}\n')
    for name, y in (("wing_left", -20.0), ("wing_right", 20.0)):
        plate = trimesh.creation.box(extents=[110.0, 36.0, 3.0]).subdivide().subdivide()
        plate = plate.subdivide().subdivide()
        plate.apply_translation([-2.0, y, -17.0])
        save(plate, name)
        parts.append(
            f'[[part]]\nmesh = "{name}.obj"\nmass_kg = 0.012\njoint = {{axis = [0, -1, 0], '
            'origin = [50, 0, -17], variable = "wing"}\n'
        )
    path = folder / "robot.toml"
    header = 'unit = "mm"\n[frame]\nanterior = "+x"\ndorsal = "-z"\n'
    path.write_text(header + "[variables.wing]\nmin_deg = 0\nmax_deg = 90\n" + "".join(parts))
    return path


def _assembly_benchmarks(repeats: int, n_angles: int) -> dict[str, object]:
    import tempfile

    with tempfile.TemporaryDirectory() as tmp:
        asm = load_assembly(_write_assembly(Path(tmp)))
    shape = assembly_shape(asm, {"wing": 30.0 * DEG})
    energy_landscape(shape)
    land_s = _times(lambda: energy_landscape(shape), repeats)
    shape_s = _times(lambda: assembly_shape(asm, {"wing": 30.0 * DEG}), repeats)
    refine_s = _times(
        lambda: refined_barrier(shape, resolution=0.05 * DEG, coarse_resolution=1.0 * DEG),
        max(1, repeats // 3),
    )
    rb = refined_barrier(shape, resolution=0.05 * DEG, coarse_resolution=1.0 * DEG)
    start = time.perf_counter()
    sweep = landscape_scan(
        lambda v: assembly_shape(asm, v), {"wing": np.radians(np.linspace(0.0, 90.0, n_angles))}
    )
    sweep_s = time.perf_counter() - start
    return {
        "vertices": asm.n_vertices,
        "hull_vertices": int(len(shape.points)),
        "landscape_1deg_s_median": statistics.median(land_s),
        "landscape_1deg_s_min": min(land_s),
        "landscape_target_s": 0.1,
        "assembly_shape_s_median": statistics.median(shape_s),
        "refined_0p05deg_s_median": statistics.median(refine_s),
        "refined_to_landscape_ratio": statistics.median(refine_s) / statistics.median(land_s),
        "refined_target_ratio": 10.0,
        "refined_cells": rb.cells,
        "barrier_1deg_m": rb.coarse.barrier,
        "barrier_0p05deg_m": rb.barrier,
        "sweep_angles": n_angles,
        "sweep_continue_s": sweep_s,
        "sweep_target_s": 30.0 if n_angles == 201 else None,
        "sweep_barrier_mm_range": [
            float(sweep.barrier.min() * 1e3),
            float(sweep.barrier.max() * 1e3),
        ],
    }


if __name__ == "__main__":
    print(json.dumps(main(quick="--quick" in sys.argv), indent=2))
