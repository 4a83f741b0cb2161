"""Benchmark of one search evaluation of the joint calibration (docs/calibration.md); prints
one JSON document.

Measures, on this machine, the wall time of the joint objective for one parameter point: the
symmetric protocol of the lighter robot (7 x 5 cells, 2 trials each) and the asymmetric
protocol of its heavier twin (5 x 5 cells, 4 trials each), 170 trials run through the sweep
runner with ``--workers`` threads and scored against both protocols' observations
(:meth:`selfright.calibration.joint.JointFit.evaluate`). The point is the structure's starting
point (``--structure``: the presets' pitch-then-roll joint or the oblique axis); the first
evaluation warms the model cache and is not counted, the median of ``--repeats`` after it is
reported with the evaluations per hour it allows. The misfit is printed too: every repeat must
give the same one (common random numbers).

Usage: ``python benchmarks/bench_calibrate.py [--workers N] [--repeats R]
[--structure pitch-then-roll|oblique-axis] [--quick]``.
"""

from __future__ import annotations

import argparse
import json
import os
import platform
import statistics
import sys
import time
from pathlib import Path

import mujoco

from selfright import presets
from selfright.calibration import joint
from selfright.calibration.parameters import parameter_set
from selfright.experiments.runners import LocalRunner

ROOT = Path(__file__).resolve().parents[1]
STRUCTURES = {
    "pitch-then-roll": None,  # the preset robot-83g
    "oblique-axis": ROOT / "examples" / "morphologies" / "robot-83g-oblique-axis.toml",
}


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--workers", type=int, default=os.cpu_count() or 1)
    parser.add_argument("--repeats", type=int, default=3, help="timed evaluations")
    parser.add_argument("--structure", choices=sorted(STRUCTURES), default="pitch-then-roll")
    parser.add_argument("--quick", action="store_true", help="the quick grids (a smoke test)")
    args = parser.parse_args()
    path = STRUCTURES[args.structure]
    base = presets.get("robot-83g") if path is None else presets.read(path).morphology
    grid = joint.quick_grid() if args.quick else joint.JointGrid()
    ps = parameter_set(base)
    problem = joint.JointFit(
        base, ps, grid, joint.FIT_ROOT_SEED, LocalRunner(args.workers), checked=False
    )
    problem.evaluate(ps.start)  # warm-up
    times, misfits = [], set()
    for _ in range(args.repeats):
        t0 = time.perf_counter()
        ev = problem.evaluate(ps.start)
        times.append(time.perf_counter() - t0)
        misfits.add(ev.misfit)
    median = statistics.median(times)
    doc = {
        "benchmark": "calibrate",
        "what": "one evaluation of the joint objective (JointFit.evaluate)",
        "structure": args.structure,
        "trials": grid.n_trials(),
        "workers": args.workers,
        "repeats": args.repeats,
        "evaluation_s": median,
        "evaluation_times_s": times,
        "evaluations_per_hour": 3600.0 / median,
        "misfit": sorted(misfits),
        "deterministic": len(misfits) == 1,
        "python": platform.python_version(),
        "machine": platform.machine(),
        "cpus": os.cpu_count(),
        "mujoco_version": mujoco.__version__,
    }
    sys.stdout.write(json.dumps(doc, indent=2) + "\n")


if __name__ == "__main__":
    main()
