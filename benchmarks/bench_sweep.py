"""Benchmark of the experiment sweeps (SPEC 8); prints one JSON document.

Measures, on this machine:

* the wall time of the full symmetric protocol for ``robot-83g`` (35 cells x 3 trials) and
  ``robot-100g`` (35 x 1), and of the full asymmetric protocol (100 cells x 10 trials), each
  run by :func:`selfright.runners.run_sweep` with the local runner into a fresh folder (the
  store's writes and the summary included);
* the raw stepping time of the same trials: every ``--raw-every``-th trial is replayed with
  a plain ``mj_step`` loop (its own model, initial state and precomputed commands, as many
  steps as the sweep simulated for it), the mean cost per step is multiplied by the number of
  steps of the whole sweep, and divided by the number of workers for the ideal parallel time;
* the wall time of the symmetric ``robot-83g`` sweep on a Dask LocalCluster with as many
  single-threaded worker processes as the local runner has threads, over the local runner's
  (cluster start-up included), in the same run.

Targets: symmetric (both masses together) < 5 s, asymmetric < 20 s.

Usage: ``python benchmarks/bench_sweep.py [--workers N] [--raw-every K] [--quick]``.
"""

from __future__ import annotations

import argparse
import json
import os
import platform
import sys
import tempfile
import time
from pathlib import Path

import mujoco
import numpy as np

from selfright import presets
from selfright.experiments import protocols as experiments
from selfright.experiments import runners
from selfright.experiments.protocols import DEG
from selfright.sim import rollout
from selfright.sim.model import DEFAULT_OPTIONS, build_model

TARGETS_S = {"symmetric": 5.0, "asymmetric": 20.0}


def raw_step_time(
    config: experiments.ExperimentConfig, t_end: np.ndarray, every: int
) -> tuple[float, int]:
    """Mean wall time of one plain ``mj_step`` (s) over every ``every``-th trial, and the number
    of steps replayed. ``t_end`` (s), shape (n_trials,): how long the sweep simulated each."""
    m = config.morphology
    dt = DEFAULT_OPTIONS.timestep
    base = build_model(m, DEFAULT_OPTIONS)
    total_s, total_steps = 0.0, 0
    for planned, t in list(zip(config.trials(), t_end, strict=True))[::every]:
        # The rollout's own plan (model with the trial's friction, initial state, command
        # timing), so that the replay steps exactly the trial the sweep ran.
        plan = rollout.plan_trial(m, planned.spec, DEFAULT_OPTIONS, base)
        n = int(round(t / dt))
        control = plan.commands(np.arange(n) * dt)
        data = mujoco.MjData(plan.model)
        mujoco.mj_setState(plan.model, data, plan.state0, rollout.FULLPHYSICS)
        t0 = time.perf_counter()
        for k in range(n):
            data.ctrl[:] = control[k]
            mujoco.mj_step(plan.model, data)
        total_s += time.perf_counter() - t0
        total_steps += n
    return total_s / max(total_steps, 1), total_steps


def measure(
    config: experiments.ExperimentConfig, runner: runners.Runner, raw_every: int, workers: int
) -> dict[str, object]:
    """Run ``config`` into a fresh folder and compare with raw stepping."""
    with tempfile.TemporaryDirectory() as d:
        res = runners.run_sweep(config, Path(d) / "sweep", runner)
    t_end = np.asarray(res.table.column("t_end_s").to_pylist(), dtype=float)
    steps = int(np.round(t_end / DEFAULT_OPTIONS.timestep).sum())
    step_s, replayed = raw_step_time(config, t_end, raw_every)
    raw_serial = step_s * steps
    outcomes = res.table.column("outcome").to_pylist()
    return {
        "experiment": config.experiment,
        "preset": config.preset,
        "cells": len(config.cells()),
        "trials_per_cell": config.trials_per_cell,
        "n_trials": res.table.num_rows,
        "wall_s": res.wall_time,
        "simulated_s": float(t_end.sum()),
        "steps": steps,
        "raw_step_us": step_s * 1e6,
        "raw_steps_replayed": replayed,
        "raw_serial_s": raw_serial,
        "raw_ideal_parallel_s": raw_serial / workers,
        "wall_over_raw_ideal_parallel": res.wall_time / (raw_serial / workers),
        "errors": outcomes.count("error"),
    }


def main(argv: list[str] | None = None) -> dict[str, object]:
    """Run the benchmark and print its JSON document."""
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--workers", type=int, default=os.cpu_count() or 1)
    parser.add_argument("--raw-every", type=int, default=10)
    parser.add_argument("--quick", action="store_true", help="Reduced grids (a smoke run).")
    args = parser.parse_args(argv)
    w = args.workers
    m83, m100 = presets.get("robot-83g"), presets.get("robot-100g")
    grid: dict[str, object] = {}
    agrid: dict[str, object] = {}
    if args.quick:
        grid = {"theta_wing": [40 * DEG, 70 * DEG], "omega_wing": [25 * DEG, 125 * DEG]}
        agrid = {
            "theta_left": [25 * DEG, 70 * DEG],
            "theta_right": [25 * DEG, 70 * DEG],
            "trials_per_cell": 2,
        }
    configs = {
        "symmetric_robot-83g": experiments.symmetric(m83, **grid),
        "symmetric_robot-100g": experiments.symmetric(m100, **grid),
        "asymmetric_robot-100g": experiments.asymmetric(m100, **agrid),
    }
    local = runners.LocalRunner(workers=w)
    results = {name: measure(cfg, local, args.raw_every, w) for name, cfg in configs.items()}
    with tempfile.TemporaryDirectory() as d:
        dask = runners.run_sweep(
            configs["symmetric_robot-83g"], Path(d) / "sweep", runners.DaskRunner(local_workers=w)
        )
    with tempfile.TemporaryDirectory() as d:
        again = runners.run_sweep(configs["symmetric_robot-83g"], Path(d) / "sweep", local)
    symmetric_s = (
        results["symmetric_robot-83g"]["wall_s"] + results["symmetric_robot-100g"]["wall_s"]
    )
    asymmetric_s = results["asymmetric_robot-100g"]["wall_s"]
    doc = {
        "benchmark": "sweep",
        "quick": args.quick,
        "workers": w,
        "cpu_count": os.cpu_count(),
        "python": platform.python_version(),
        "mujoco": mujoco.__version__,
        "protocols": results,
        "symmetric_both_masses_wall_s": symmetric_s,
        "asymmetric_wall_s": asymmetric_s,
        "targets_s": TARGETS_S,
        "meets_targets": {
            "symmetric": symmetric_s < TARGETS_S["symmetric"],
            "asymmetric": asymmetric_s < TARGETS_S["asymmetric"],
        },
        "dask_local_cluster": {
            "sweep": "symmetric_robot-83g",
            "workers": w,
            "dask_wall_s": dask.wall_time,
            "local_wall_s": again.wall_time,
            "dask_over_local": dask.wall_time / again.wall_time,
            "same_table": dask.table.equals(again.table),
        },
    }
    json.dump(doc, sys.stdout, indent=2)
    sys.stdout.write("\n")
    return doc


if __name__ == "__main__":
    main()
