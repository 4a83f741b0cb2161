"""Benchmark of the planar analysis (docs/planar.md): the full Fig. 9 morphology map, fast code against
the plain Python reference (tests/planar_reference.py), on one core. Prints one JSON document.

The map is 29 eps x 6 mu cells of ``study-planar-robot``, each analysed over theta_wing = 0 to
180 deg in 0.25 deg steps (721 wing angles). The reference takes about a second per cell, so it
is timed on a subset of cells spread over the grid and scaled to all 174; the JSON says so.

    python benchmarks/bench_planar.py [--repeats 3] [--reference-cells 6]
"""

from __future__ import annotations

import os

for _var in ("OMP_NUM_THREADS", "OPENBLAS_NUM_THREADS", "MKL_NUM_THREADS"):
    os.environ.setdefault(_var, "1")

import argparse  # noqa: E402
import json  # noqa: E402
import math  # noqa: E402
import statistics  # noqa: E402
import sys  # noqa: E402
import time  # noqa: E402
from pathlib import Path  # noqa: E402

import numpy as np  # noqa: E402

sys.path.insert(0, str(Path(__file__).resolve().parents[1] / "tests"))

import planar_reference as reference  # noqa: E402

from selfright import presets  # noqa: E402
from selfright.geometry import shape  # noqa: E402
from selfright.geometry.shape import sagittal_section  # noqa: E402
from selfright.models import planar  # noqa: E402


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--repeats", type=int, default=3, help="timed runs of the fast map")
    parser.add_argument(
        "--reference-cells",
        type=int,
        default=6,
        help="cells timed with the plain reference (scaled to the full grid)",
    )
    args = parser.parse_args()
    if hasattr(os, "sched_setaffinity"):
        os.sched_setaffinity(0, {sorted(os.sched_getaffinity(0))[0]})  # one core

    m = presets.get("study-planar-robot")
    eps = planar.eps_grid(*planar.MAP_EPS)
    mus = np.asarray(planar.MAP_MU)
    grid = planar.theta_wing_grid()
    # Warm imports and caches.
    planar.morphology_map(m, eps_values=eps[:2], mu_values=mus[:2], step=5 * math.pi / 180)

    # The wing's thin-shell mass properties are cached by shape: clear the cache so that every
    # timed run pays for them.
    clear = shape._wing_mass_properties_cached.cache_clear
    fast_times, fast_cpu = [], []
    for _ in range(args.repeats):
        clear()
        t0, c0 = time.perf_counter(), time.process_time()
        fig9 = planar.morphology_map(m)
        fast_times.append(time.perf_counter() - t0)
        fast_cpu.append(time.process_time() - c0)
    clear()
    t0 = time.perf_counter()
    for e in eps:
        sagittal_section(m.replace(eps=float(e)), planar.DEFAULT_N_ARC)
    section_time = time.perf_counter() - t0

    # Reference cells spread over the grid: eps from both ends and the middle, mu extremes.
    n = max(1, args.reference_cells)
    picks = [
        (i, j)
        for i in np.linspace(0, len(eps) - 1, (n + 1) // 2).round().astype(int)
        for j in (0, len(mus) - 1)
    ][:n]
    ref_times, worst = [], 0.0
    for i, j in picks:
        cell = m.replace(eps=float(eps[i]), mu=float(mus[j]))
        section = sagittal_section(cell, planar.DEFAULT_N_ARC)
        t0 = time.perf_counter()
        rr = reference.analyse(section, list(grid), planar.DEFAULT_DZ_LIMIT)
        ref_times.append(time.perf_counter() - t0)
        want = math.nan if rr["theta_req"] is None else rr["theta_req"]
        same_nan = math.isnan(want) == math.isnan(fig9.theta_req[i, j])
        worst = max(
            worst,
            0.0
            if math.isnan(want) and same_nan
            else (math.inf if not same_nan else abs(want - fig9.theta_req[i, j])),
            abs(rr["dz_min"] - fig9.dz_min[i, j]),
            abs(rr["dz_shell"] - fig9.dz_shell[i, j]),
        )
    n_cells = len(eps) * len(mus)
    ref_full = statistics.mean(ref_times) * n_cells
    fast = min(fast_times)
    doc = {
        "benchmark": "planar Fig. 9 sweep (docs/planar.md)",
        "grid": {
            "eps": [float(eps[0]), float(eps[-1]), len(eps)],
            "mu": mus.tolist(),
            "theta_wing_deg": [0.0, 180.0, 0.25],
            "n_wing_angles": len(grid),
            "n_arc": planar.DEFAULT_N_ARC,
            "cells": n_cells,
        },
        "cores": 1,
        "fast_sweep_s": fast,
        "fast_sweep_runs_s": fast_times,
        "fast_sweep_median_s": statistics.median(fast_times),
        "fast_sweep_cpu_s": min(fast_cpu),
        "of_which_sagittal_sections_s": section_time,
        "reference_per_cell_s": ref_times,
        "reference_cells_timed": [[float(eps[i]), float(mus[j])] for i, j in picks],
        "reference_scaled": True,
        "reference_sweep_estimate_s": ref_full,
        "ratio_reference_over_fast": ref_full / fast,
        "target": {"fast_sweep_s": "< 1", "ratio": ">= 50"},
        "max_abs_difference_on_timed_cells": worst,
        "load_average_1min": os.getloadavg()[0] if hasattr(os, "getloadavg") else None,
        "numpy": np.__version__,
        "note": "the machine's cores are shared, so the times are indicative; *_sweep_* keys time "
        "the morphology map (names kept so that runs compare)",
    }
    sys.stdout.write(json.dumps(doc, indent=2) + "\n")


if __name__ == "__main__":
    main()
