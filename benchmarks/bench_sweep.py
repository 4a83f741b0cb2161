"""Benchmark of the experiment sweeps (docs/experiments.md); prints one JSON document.

Measures, on this machine:

* the wall time of the full symmetric protocol for ``robot-83g`` (35 cells x 3 trials) and
  ``robot-100g`` (35 x 1), and of the full asymmetric protocol (100 cells x 10 trials), each
  run by :func:`selfright.experiments.runners.run_sweep` with the local runner into a fresh
  folder (the store's writes and the summary included);
* the raw stepping time of the same trials: every ``--raw-every``-th trial is replayed with
  a plain ``mj_step`` loop (its own model, initial state and precomputed commands, as many
  steps as the sweep simulated for it), the mean cost per step is multiplied by the number of
  steps of the whole sweep, and divided by the number of workers for the ideal parallel time;
* the asymmetric protocol on a Dask LocalCluster of ``--dask-workers`` single-threaded worker
  processes against the local runner on as many threads, run alternately ``--dask-repeats``
  times each in this one run (the medians, so that a machine shared with other work weighs
  on both alike). The Dask time includes starting and stopping the cluster; the start-up is
  also timed on its own, and so are the tasks' overhead (thread time per task not spent
  simulating, :class:`selfright.experiments.runners.DaskRunStats`) and the round trip of an
  empty task.

* ``asymmetric_vs_ideal`` (issue 19, point 8): the asymmetric protocol of ``robot-100g``
  (1,000 trials), as ``selfright sweep asymmetric --workers W`` runs it (the local runner on
  ``--workers`` threads, into a fresh folder), ``--asymmetric-repeats`` times, each time
  against the ideal ``W``-core stepping measured right after it: raw ``mj_step`` time per step
  (the plain loop above) x the steps the sweep took / ``W``. Each repeat's ratio, their
  median and spread; the machine's load average is printed beside them, since a machine
  shared with other work slows the sweep's ``W`` threads more than the one raw thread. The
  ratio splits into two measured factors: ``cpu_over_raw_cpu``, the sweep's CPU time (all its
  threads) over the raw loop's CPU time for as many steps (the work beside stepping), and
  ``cpu_per_worker_over_wall``, the share of the ``W`` cores the sweep had (1 when nothing
  waits and nothing else runs); the wall ratio is about their quotient.

Targets: symmetric (both masses together) < 5 s, asymmetric < 20 s, Dask at most 1.15 times
the local runner's time, the asymmetric sweep at most 1.15 times the ideal stepping.

Usage: ``python benchmarks/bench_sweep.py [--workers N] [--raw-every K] [--dask-workers N]
[--dask-repeats R] [--asymmetric-repeats R] [--only asymmetric] [--quick]``.
"""

from __future__ import annotations

import argparse
import hashlib
import json
import math
import os
import platform
import statistics
import subprocess
import sys
import tempfile
import time
from pathlib import Path
from typing import Any

import mujoco
import numpy as np

from selfright import presets
from selfright.experiments import protocols as experiments
from selfright.experiments import runners
from selfright.experiments.protocols import DEG
from selfright.sim import rollout
from selfright.sim.model import DEFAULT_OPTIONS, build_model

TARGETS_S = {"symmetric": 5.0, "asymmetric": 20.0}
DASK_OVER_LOCAL_TARGET = 1.15
IDEAL_STEPPING_TARGET = 1.15


def raw_step_time(
    config: experiments.ExperimentConfig, t_end: np.ndarray, every: int
) -> tuple[float, int]:
    """Mean wall time of one plain ``mj_step`` (s) over every ``every``-th trial, and the number
    of steps replayed. ``t_end`` (s), shape (n_trials,): how long the sweep simulated each."""
    step_s, _, steps = raw_step_times(config, t_end, every)
    return step_s, steps


def raw_step_times(
    config: experiments.ExperimentConfig, t_end: np.ndarray, every: int
) -> tuple[float, float, int]:
    """:func:`raw_step_time` with the CPU time of one step (s) beside the wall time."""
    m = config.morphology
    dt = DEFAULT_OPTIONS.timestep
    base = build_model(m, DEFAULT_OPTIONS)
    total_s, total_cpu, total_steps = 0.0, 0.0, 0
    for planned, t in list(zip(config.trials(), t_end, strict=True))[::every]:
        # The rollout's own plan (model with the trial's friction, initial state, command
        # timing), so that the replay steps exactly the trial the sweep ran.
        plan = rollout.plan_trial(m, planned.spec, DEFAULT_OPTIONS, base)
        n = int(round(t / dt))
        control = plan.commands(np.arange(n) * dt)
        data = mujoco.MjData(plan.model)
        mujoco.mj_setState(plan.model, data, plan.state0, rollout.FULLPHYSICS)
        t0, cpu0 = time.perf_counter(), time.thread_time()
        for k in range(n):
            data.ctrl[:] = control[k]
            mujoco.mj_step(plan.model, data)
        total_s += time.perf_counter() - t0
        total_cpu += time.thread_time() - cpu0
        total_steps += n
    n_steps = max(total_steps, 1)
    return total_s / n_steps, total_cpu / n_steps, total_steps


def measure(
    config: experiments.ExperimentConfig, runner: runners.Runner, raw_every: int, workers: int
) -> dict[str, object]:
    """Run ``config`` into a fresh folder and compare with raw stepping, in wall time and in
    CPU time (the sweep's process, all its threads, against the raw loop's thread)."""
    cpu0 = time.process_time()
    with tempfile.TemporaryDirectory() as d:
        res = runners.run_sweep(config, Path(d) / "sweep", runner)
    cpu = time.process_time() - cpu0
    t_end = np.asarray(res.table.column("t_end_s").to_pylist(), dtype=float)
    steps = int(np.round(t_end / DEFAULT_OPTIONS.timestep).sum())
    step_s, step_cpu, replayed = raw_step_times(config, t_end, raw_every)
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
        "cpu_s": cpu,
        "raw_step_cpu_us": step_cpu * 1e6,
        "cpu_over_raw_cpu": cpu / (step_cpu * steps),
        "cpu_per_worker_over_wall": cpu / workers / res.wall_time,
        "errors": outcomes.count("error"),
    }


def asymmetric_vs_ideal(
    workers: int, repeats: int, raw_every: int, quick: bool
) -> dict[str, object]:
    """The asymmetric sweep against ideal ``workers``-core stepping, ``repeats`` times
    (module docstring)."""
    config = asymmetric_config(quick)
    runs = []
    for _ in range(repeats):
        load = os.getloadavg()[0]
        r = measure(config, runners.LocalRunner(workers), raw_every, workers)
        runs.append({**r, "load_average_1min": [load, os.getloadavg()[0]]})
    ratios = [float(r["wall_over_raw_ideal_parallel"]) for r in runs]  # type: ignore[arg-type]
    median = statistics.median(ratios)
    return {
        "sweep": "selfright sweep asymmetric --preset robot-100g",
        "n_trials": config.n_trials,
        "workers": workers,
        "repeats": repeats,
        "wall_s": [r["wall_s"] for r in runs],
        "steps": runs[0]["steps"],
        "raw_step_us": [r["raw_step_us"] for r in runs],
        "ideal_s": [r["raw_ideal_parallel_s"] for r in runs],
        "wall_over_ideal_each": ratios,
        "wall_over_ideal_median": median,
        "wall_over_ideal_spread": max(ratios) - min(ratios),
        "cpu_over_raw_cpu_each": [r["cpu_over_raw_cpu"] for r in runs],
        "cpu_per_worker_over_wall_each": [r["cpu_per_worker_over_wall"] for r in runs],
        "load_average_1min": [r["load_average_1min"] for r in runs],
        "target": IDEAL_STEPPING_TARGET,
        "meets_target": median <= IDEAL_STEPPING_TARGET,
    }


def _noop() -> None:
    return None


def asymmetric_config(quick: bool) -> experiments.ExperimentConfig:
    """The asymmetric protocol for ``robot-100g`` (reduced with ``quick``)."""
    grid: dict[str, object] = {}
    if quick:
        grid = {"theta_left": [25 * DEG, 70 * DEG], "theta_right": [25 * DEG, 70 * DEG]}
        grid["trials_per_cell"] = 2
    return experiments.asymmetric(presets.get("robot-100g"), **grid)


def one_run(kind: str, workers: int, quick: bool) -> dict[str, object]:
    """What one fresh process measures: the asymmetric sweep with the ``local`` runner or on
    a ``dask`` LocalCluster, or the ``startup`` of an idle cluster and an empty task's round
    trip. Each run of :func:`dask_versus_local` is such a process, as each ``selfright sweep``
    is: the fork server, the imports and the settling start cold every time."""
    if kind == "startup":
        t0 = time.perf_counter()
        with runners.DaskRunner(local_workers=workers) as idle:
            start_s, n = time.perf_counter() - t0, 200
            t1 = time.perf_counter()
            idle.client.gather([idle.client.submit(_noop, pure=False) for _ in range(n)])
            noop_ms = (time.perf_counter() - t1) * workers / n * 1e3
            t2 = time.perf_counter()
        return {"start_s": start_s, "stop_s": time.perf_counter() - t2, "noop_ms": noop_ms}
    config = asymmetric_config(quick)
    runner: runners.Runner = (
        runners.LocalRunner(workers)
        if kind == "local"
        else runners.DaskRunner(local_workers=workers)
    )
    cpu0 = time.process_time()
    with tempfile.TemporaryDirectory() as d:
        res = runners.run_sweep(config, Path(d) / "sweep", runner)
    cpu = time.process_time() - cpu0
    rows = json.dumps(res.table.to_pydict(), sort_keys=True).encode()
    out: dict[str, object] = {
        "wall_s": res.wall_time,
        "cpu_s": cpu,
        "rows_sha256": hashlib.sha256(rows).hexdigest(),
    }
    stats = getattr(runner, "stats", None)
    if stats is not None:
        out["tasks"] = stats.n_tasks
        out["trials_per_task"] = math.ceil(res.table.num_rows / stats.n_tasks)
        out["per_task_overhead_ms"] = stats.per_task_overhead * 1e3
        out["task_compute_s"] = stats.compute
        out["start_and_stop_s"] = res.wall_time - stats.wall
        out["cpu_s"] = cpu + (stats.worker_cpu or 0.0)  # this process's and the workers'
    return out


def _in_fresh_process(kind: str, workers: int, quick: bool) -> dict[str, Any]:
    cmd = [sys.executable, __file__, "--one", kind, "--dask-workers", str(workers)]
    done = subprocess.run(cmd + (["--quick"] if quick else []), capture_output=True, text=True)
    if done.returncode != 0:
        raise RuntimeError(f"{kind} run failed: {done.stderr.strip().splitlines()[-1:]}")
    return json.loads(done.stdout)


def dask_versus_local(workers: int, repeats: int, quick: bool) -> dict[str, object]:
    """The asymmetric protocol with the local runner on ``workers`` threads and on a Dask
    LocalCluster of ``workers`` processes, alternately, ``repeats`` times each, each run in a
    fresh process (module docstring)."""
    local, dask = [], []
    for _ in range(repeats):
        local.append(_in_fresh_process("local", workers, quick))
        dask.append(_in_fresh_process("dask", workers, quick))
    idle = _in_fresh_process("startup", workers, quick)
    local_s, dask_s = [r["wall_s"] for r in local], [r["wall_s"] for r in dask]
    ratio = statistics.median(dask_s) / statistics.median(local_s)
    return {
        "sweep": "asymmetric_robot-100g",
        "n_trials": asymmetric_config(quick).n_trials,
        "workers": workers,
        "repeats": repeats,
        "local_wall_s": local_s,
        "dask_wall_s": dask_s,
        "local_median_s": statistics.median(local_s),
        "dask_median_s": statistics.median(dask_s),
        "dask_over_local": ratio,
        "dask_over_local_each": [d / loc for d, loc in zip(dask_s, local_s, strict=True)],
        "local_cpu_s": [r["cpu_s"] for r in local],
        "dask_cpu_s": [r["cpu_s"] for r in dask],
        "dask_cpu_over_local_cpu": statistics.median([r["cpu_s"] for r in dask])
        / statistics.median([r["cpu_s"] for r in local]),
        "dask_start_and_stop_s": [r["start_and_stop_s"] for r in dask],
        "tasks": [r["tasks"] for r in dask],
        "trials_per_task": dask[0]["trials_per_task"],
        "per_task_overhead_ms": [r["per_task_overhead_ms"] for r in dask],
        "task_compute_s": [r["task_compute_s"] for r in dask],
        "idle_cluster_start_s": idle["start_s"],
        "idle_cluster_stop_s": idle["stop_s"],
        "noop_task_round_trip_ms": idle["noop_ms"],
        "same_table": len({r["rows_sha256"] for r in local + dask}) == 1,
        "meets_target": ratio <= DASK_OVER_LOCAL_TARGET,
    }


def main(argv: list[str] | None = None) -> dict[str, object]:
    """Run the benchmark and print its JSON document."""
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--workers", type=int, default=os.cpu_count() or 1)
    parser.add_argument("--raw-every", type=int, default=10)
    parser.add_argument("--dask-workers", type=int, default=2)
    parser.add_argument("--dask-repeats", type=int, default=3)
    parser.add_argument("--asymmetric-repeats", type=int, default=3)
    parser.add_argument(
        "--only", choices=("asymmetric",), help="Only the asymmetric sweep against ideal stepping."
    )
    parser.add_argument("--quick", action="store_true", help="Reduced grids (a smoke run).")
    parser.add_argument("--one", choices=("local", "dask", "startup"), help=argparse.SUPPRESS)
    args = parser.parse_args(argv)
    if args.one:  # one measurement of dask_versus_local, in this fresh process
        doc = one_run(args.one, args.dask_workers, args.quick)
        json.dump(doc, sys.stdout)
        return doc
    w = args.workers
    ideal = asymmetric_vs_ideal(w, args.asymmetric_repeats, args.raw_every, args.quick)
    if args.only == "asymmetric":
        doc = {"benchmark": "sweep", "quick": args.quick, "asymmetric_vs_ideal": ideal}
        json.dump(doc, sys.stdout, indent=2)
        sys.stdout.write("\n")
        return doc
    m83, m100 = presets.get("robot-83g"), presets.get("robot-100g")
    grid: dict[str, object] = {}
    if args.quick:
        grid = {"theta_wing": [40 * DEG, 70 * DEG], "omega_wing": [25 * DEG, 125 * DEG]}
    configs = {
        "symmetric_robot-83g": experiments.symmetric(m83, **grid),
        "symmetric_robot-100g": experiments.symmetric(m100, **grid),
        "asymmetric_robot-100g": asymmetric_config(args.quick),
    }
    local = runners.LocalRunner(workers=w)
    results = {name: measure(cfg, local, args.raw_every, w) for name, cfg in configs.items()}
    dask = dask_versus_local(args.dask_workers, args.dask_repeats, args.quick)
    symmetric_s = (
        results["symmetric_robot-83g"]["wall_s"] + results["symmetric_robot-100g"]["wall_s"]
    )
    asymmetric_s = results["asymmetric_robot-100g"]["wall_s"]
    doc = {
        "benchmark": "sweep",
        "quick": args.quick,
        "workers": w,
        "cpu_count": os.cpu_count(),
        "load_average_1min": os.getloadavg()[0],
        "python": platform.python_version(),
        "mujoco": mujoco.__version__,
        "protocols": results,
        "symmetric_both_masses_wall_s": symmetric_s,
        "asymmetric_wall_s": asymmetric_s,
        "targets_s": TARGETS_S,
        "meets_targets": {
            "symmetric": symmetric_s < TARGETS_S["symmetric"],
            "asymmetric": asymmetric_s < TARGETS_S["asymmetric"],
            "dask": dask["meets_target"],
            "asymmetric_vs_ideal": ideal["meets_target"],
        },
        "asymmetric_vs_ideal": ideal,
        "dask_local_cluster": dask,
    }
    json.dump(doc, sys.stdout, indent=2)
    sys.stdout.write("\n")
    return doc


if __name__ == "__main__":
    main()
