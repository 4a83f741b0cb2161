"""Benchmark of the DLT reconstruction (docs/tracking.md): 4,000 frames x 7 points x 2 cameras,
the batched triangulation against the plain per-point loop (tests/dlt_reference.py) in the same
run, on one core. Prints one JSON document.

The recording is synthetic: 7 points moving in a 0.2 m volume seen by two pinhole cameras
calibrated in mm, with 0.5 px of pixel noise and 2% of the views missing, as DeepLabCut tracks
at 2,000 frames/s look. The target is under 0.2 s for the batched reconstruction.

    python benchmarks/bench_tracking.py [--repeats 5] [--frames 4000]
"""

from __future__ import annotations

import os

for _var in ("OMP_NUM_THREADS", "OPENBLAS_NUM_THREADS", "MKL_NUM_THREADS"):
    os.environ.setdefault(_var, "1")

import argparse  # noqa: E402
import json  # noqa: E402
import statistics  # noqa: E402
import sys  # noqa: E402
import time  # noqa: E402
from pathlib import Path  # noqa: E402

import numpy as np  # noqa: E402

sys.path.insert(0, str(Path(__file__).resolve().parents[1] / "tests"))

import dlt_reference as reference  # noqa: E402

from selfright.trials import dlt  # noqa: E402

N_POINTS = 7
TARGET_S = 0.2


def recording(n_frames: int, seed: int = 0) -> tuple[np.ndarray, np.ndarray]:
    """Pixels (2, n_frames, 7, 2) and DLT coefficients (2, 11) of a synthetic recording."""
    rng = np.random.default_rng(seed)
    cameras = np.stack(
        [
            dlt.pinhole_dlt([400.0, -500.0, 250.0], [0.0, 0.0, 30.0], 2000.0),
            dlt.pinhole_dlt([-450.0, -400.0, 300.0], [0.0, 0.0, 30.0], 2000.0),
        ]
    )
    t = np.arange(n_frames)[:, None] / 2000.0
    phase = rng.uniform(0.0, 2 * np.pi, (1, N_POINTS, 3))
    points = 80.0 * np.sin(2 * np.pi * 1.5 * t[..., None] + phase) + [0.0, 0.0, 40.0]
    pixels = dlt.project(cameras, points) + rng.normal(0.0, 0.5, (2, n_frames, N_POINTS, 2))
    pixels[rng.random(pixels.shape[:3]) < 0.02] = np.nan
    return pixels, cameras


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--repeats", type=int, default=5, help="timed runs of the fast code")
    parser.add_argument("--frames", type=int, default=4000, help="frames of the recording")
    args = parser.parse_args()
    if hasattr(os, "sched_setaffinity"):
        os.sched_setaffinity(0, {sorted(os.sched_getaffinity(0))[0]})  # one core

    pixels, cameras = recording(args.frames)
    dlt.reconstruct(pixels[:, :10], cameras)  # warm imports
    fast_times, fast_cpu = [], []
    for _ in range(args.repeats):
        t0, c0 = time.perf_counter(), time.process_time()
        fast = dlt.reconstruct(pixels, cameras)
        fast_times.append(time.perf_counter() - t0)
        fast_cpu.append(time.process_time() - c0)
    t0 = time.perf_counter()
    ref_points, ref_residual = reference.triangulate(pixels, cameras)
    ref_time = time.perf_counter() - t0
    t0 = time.perf_counter()
    dlt.reconstruct(pixels, cameras, median_window=5)
    filtered_time = time.perf_counter() - t0

    both = np.isfinite(ref_points) & np.isfinite(fast.points)
    best = min(fast_times)
    doc = {
        "benchmark": "DLT reconstruction (docs/tracking.md)",
        "frames": args.frames,
        "points": N_POINTS,
        "cameras": 2,
        "cores": 1,
        "fast_s": best,
        "fast_runs_s": fast_times,
        "fast_median_s": statistics.median(fast_times),
        "fast_cpu_s": min(fast_cpu),
        "fast_with_median_filter_5_s": filtered_time,
        "reference_loop_s": ref_time,
        "ratio_reference_over_fast": ref_time / best,
        "target": {"fast_s": f"< {TARGET_S}"},
        "under_target": best < TARGET_S,
        "same_points_triangulated": bool(
            np.array_equal(np.isfinite(ref_points), np.isfinite(fast.points))
        ),
        "max_abs_difference_mm": float(np.max(np.abs(ref_points[both] - fast.points[both]))),
        "max_abs_difference_residual_px": float(np.nanmax(np.abs(ref_residual - fast.residual_px))),
        "load_average_1min": os.getloadavg()[0] if hasattr(os, "getloadavg") else None,
        "numpy": np.__version__,
        "note": "the machine's cores are shared, so the times are indicative",
    }
    sys.stdout.write(json.dumps(doc, indent=2) + "\n")


if __name__ == "__main__":
    main()
