"""Benchmark of the attempt controller (docs/attempts.md): prints one JSON document.

The leg-assisted winged robot (``examples/assemblies/leg-robot``, docs/leg-robot.md) runs the
same trials (seeds, variation) two ways, on the same threads:

* ``open_loop``: ``run_trials`` of the paper's protocol schedule (wings 83 deg, leg 45 deg,
  five openings in 10 s), commands precomputed, segments of 0.25 s;
* ``controlled``: ``run_attempts`` of the attempt controller that runs the same protocol in
  attempts (one wing open-close cycle per 2-s period, the leg as background, up to five
  attempts), deciding at every IMU sample (56 Hz: a segment of 18 steps).

Each reports wall time, simulated steps and the wall time per step; ``per_step_ratio`` is the
controller's over the open loop's (the cost of deciding at the IMU rate). ``estimate_1000``
scales the controlled run's wall time per trial of 10 s to 1,000 trials; ``--full`` runs the
1,000 trials instead and reports the measured time.

Usage: ``python benchmarks/bench_attempts.py [--trials N] [--threads T] [--full]``.
"""

from __future__ import annotations

import argparse
import json
import os
import platform
import time
from pathlib import Path

import mujoco

from selfright.geometry.assembly import load_assembly
from selfright.presets import ASSUMED_VARIATION
from selfright.sim import rollout as R
from selfright.sim.attempts import AttemptController, run_attempts, summary
from selfright.sim.imu import ImuModel
from selfright.sim.robot_assembly import robot_of_assembly
from selfright.sim.schedule import read_schedule
from selfright.sim.trial import TrialSpec

HERE = Path(__file__).resolve().parents[1] / "examples" / "assemblies" / "leg-robot"


def _controller(settle_rate: float) -> AttemptController:
    return AttemptController(
        read_schedule(HERE / "schedules" / "attempt-wing83.toml"),
        period=2.0,
        max_attempts=5,
        max_time=10.0,
        background=read_schedule(HERE / "schedules" / "leg45.toml"),
        first_delay=0.4,
        imu=ImuModel(rate=56.0),
        settle_rate=settle_rate,
    )


def _steps_of(t_end: list[float], dt: float) -> int:
    return int(sum(round(t / dt) for t in t_end))


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__)
    parser.add_argument("--trials", type=int, default=40)
    parser.add_argument("--threads", type=int, default=2)
    parser.add_argument("--full", action="store_true", help="run 1,000 controlled trials")
    args = parser.parse_args()
    robot = robot_of_assembly(load_assembly(HERE / "leg-robot.toml"))
    R.settle(robot)  # cached: the benchmark times the trials, not the one-off settling
    dt = 1e-3
    seeds = list(range(args.trials))
    protocol = read_schedule(HERE / "schedules" / "protocol-wing83-leg45.toml")
    specs = [TrialSpec.scheduled(protocol, s, ASSUMED_VARIATION, duration=10.0) for s in seeds]
    t0 = time.perf_counter()
    open_loop = R.run_trials(robot, specs, n_threads=args.threads)
    open_wall = time.perf_counter() - t0
    open_steps = _steps_of([float(r.series.t[-1]) for r in open_loop], dt)
    # Settling never ends an attempt early here, so that both runs simulate the same protocol.
    controller = _controller(settle_rate=0.0)
    t0 = time.perf_counter()
    controlled = run_attempts(
        robot, controller, seeds, variation=ASSUMED_VARIATION, n_threads=args.threads
    )
    ctrl_wall = time.perf_counter() - t0
    ctrl_steps = _steps_of([float(r.result.series.t[-1]) for r in controlled], dt)
    per_trial_10s = ctrl_wall / ctrl_steps * round(10.0 / dt)
    doc = {
        "benchmark": "bench_attempts",
        "mujoco": mujoco.__version__,
        "machine": {"cpus": os.cpu_count(), "python": platform.python_version()},
        "threads": args.threads,
        "trials": args.trials,
        "open_loop": {
            "wall_s": open_wall,
            "steps": open_steps,
            "wall_per_step_us": 1e6 * open_wall / open_steps,
        },
        "controlled": {
            "wall_s": ctrl_wall,
            "steps": ctrl_steps,
            "wall_per_step_us": 1e6 * ctrl_wall / ctrl_steps,
            "summary": summary(controlled),
        },
        "per_step_ratio": (ctrl_wall / ctrl_steps) / (open_wall / open_steps),
        "estimate_1000": {
            "trials_of_10_s": 1000,
            "wall_s": 1000 * per_trial_10s,
            "from": f"{args.trials} measured trials, wall time per simulated step x 10,000 steps",
        },
    }
    if args.full:
        t0 = time.perf_counter()
        run_attempts(
            robot, controller, range(1000), variation=ASSUMED_VARIATION, n_threads=args.threads
        )
        doc["measured_1000"] = {"wall_s": time.perf_counter() - t0}
    print(json.dumps(doc, indent=2))


if __name__ == "__main__":
    main()
