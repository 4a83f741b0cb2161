"""Benchmark of the simulated trials (docs/simulation.md): prints one JSON document.

* ``one_trial_wall_s``: wall time of one trial that runs its full 3 s (60 deg at 25 deg/s,
  which is still moving at the time limit), settling cached beforehand.
* ``batch``: 200 trials (a symmetric grid with robot-83g's variation) on 2 threads: wall time
  and trials/s.
* ``per_step_ratio_batch_vs_raw``: the batch's thread-time per simulated step (wall time x
  threads / steps) over the time of one raw step: MuJoCo's C loop
  ``mj_step(model, data, nstep)`` along the same trials (same models, initial states and
  lengths; a subset of the batch). It includes everything ``run_trials`` does: controls,
  segmentation, health checks and recording. Target <= 1.3.
* ``per_step_ratio_batch_1thread_vs_raw``: the same for that subset run as a one-thread batch
  (no thread contention on a shared machine).
* ``per_step_ratio_python_loop_vs_raw``: a plain Python loop of ``mj_step`` with the controls
  set each step (``python_rollout`` of ``tests/rollout_reference.py``) over raw stepping, on
  the 3-s trial; and the one-thread batch against that loop (the loop records nothing).

Usage: ``python benchmarks/bench_sim.py [--trials N] [--threads T]``.
"""

from __future__ import annotations

import argparse
import json
import math
import os
import platform
import sys
import time
from pathlib import Path

import mujoco
import numpy as np

sys.path.insert(0, str(Path(__file__).resolve().parents[1] / "tests"))

from rollout_reference import python_rollout

from selfright import presets
from selfright.sim import rollout as R
from selfright.sim.model import build_model
from selfright.sim.trial import TrialResult, TrialSpec
from selfright.trials.spec import Variation

DEG = math.pi / 180.0


def _steps(results: list[TrialResult]) -> int:
    return sum(int(round(r.series.t[-1] / 1e-3)) for r in results)


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__)
    parser.add_argument("--trials", type=int, default=200)
    parser.add_argument("--threads", type=int, default=2)
    args = parser.parse_args()
    m = presets.get("robot-83g")
    R.settle(m)  # cached: the benchmark times the trials, not the one-off settling

    one = TrialSpec(60 * DEG, 60 * DEG, 25 * DEG, 25 * DEG, 0, Variation.none(), 3.0)
    t0 = time.perf_counter()
    single = R.run_trials(m, [one])[0]
    one_wall = time.perf_counter() - t0

    thetas = np.linspace(40, 70, 7) * DEG
    omegas = np.linspace(25, 125, 5) * DEG
    cells = [(th, w) for th in thetas for w in omegas]
    specs = [
        TrialSpec(th, th, w, w, k, presets.variation("robot-83g"), th / w + 1.5)
        for k, (th, w) in enumerate(cells[i % len(cells)] for i in range(args.trials))
    ]
    t0 = time.perf_counter()
    batch = R.run_trials(m, specs, n_threads=args.threads)
    batch_wall = time.perf_counter() - t0
    batch_steps = _steps(batch)

    sub = specs[: max(10, args.trials // 10)]
    t0 = time.perf_counter()
    sub_results = R.run_trials(m, sub, n_threads=1)
    sub_wall = time.perf_counter() - t0
    sub_steps = _steps(sub_results)

    # Raw stepping: MuJoCo's own C loop, mj_step(model, data, nstep), along the same trials
    # (same models, initial states and durations), the command held over 10-step chunks so
    # that Python is called once per 10 steps.
    chunk = 10
    raw_time, raw_steps = 0.0, 0
    for spec, res in zip(sub, sub_results, strict=True):
        plan = R.plan_trial(m, spec)
        model = plan.model
        data = mujoco.MjData(model)
        n = int(round(res.series.t[-1] / 1e-3))
        ctrl = plan.commands(np.arange(0, n, chunk) * 1e-3)
        mujoco.mj_setState(model, data, plan.state0, R.FULLPHYSICS)
        t0 = time.perf_counter()
        for c in ctrl:
            data.ctrl[:] = c
            mujoco.mj_step(model, data, nstep=chunk)
        raw_time += time.perf_counter() - t0
        raw_steps += len(ctrl) * chunk
    raw_step = raw_time / raw_steps

    plan = R.plan_trial(m, one)
    model = build_model(m)
    data = mujoco.MjData(model)
    ctrl = plan.commands(np.arange(3000) * 1e-3)
    t0 = time.perf_counter()
    python_rollout(model, data, plan.state0, ctrl)
    loop_step = (time.perf_counter() - t0) / 3000
    mujoco.mj_setState(model, data, plan.state0, R.FULLPHYSICS)
    t0 = time.perf_counter()
    for c in ctrl[::chunk]:
        data.ctrl[:] = c
        mujoco.mj_step(model, data, nstep=chunk)
    raw_one = (time.perf_counter() - t0) / 3000

    doc = {
        "benchmark": "bench_sim",
        "mujoco": mujoco.__version__,
        "machine": {"cpus": os.cpu_count(), "python": platform.python_version()},
        "one_trial_wall_s": one_wall,
        "one_trial_simulated_s": float(single.series.t[-1]),
        "batch": {
            "trials": len(specs),
            "threads": args.threads,
            "wall_s": batch_wall,
            "trials_per_s": len(specs) / batch_wall,
            "simulated_steps": batch_steps,
            "errors": sum(r.error is not None for r in batch),
        },
        "raw_mj_step_us": raw_step * 1e6,
        "batch_thread_time_per_step_us": batch_wall * args.threads / batch_steps * 1e6,
        "per_step_ratio_batch_vs_raw": batch_wall * args.threads / batch_steps / raw_step,
        "per_step_ratio_batch_1thread_vs_raw": sub_wall / sub_steps / raw_step,
        "per_step_ratio_python_loop_vs_raw": loop_step / raw_one,
        "per_step_ratio_batch_1thread_vs_python_loop": (sub_wall / sub_steps / raw_step)
        / (loop_step / raw_one),
        "target_ratio_batch_vs_raw": 1.3,
    }
    print(json.dumps(doc, indent=2))


if __name__ == "__main__":
    main()
