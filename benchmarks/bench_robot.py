"""Benchmark of robots simulated from assembly files (docs/robots.md): prints one JSON document.

Two questions, each answered by ratios taken within this one run:

* ``per_step``: for each assembly (the exported ``robot-83g`` assembly, written by
  ``selfright presets --export-assembly``, and the two-wing example of
  ``examples/assemblies/two-wing.toml``), the thread time per simulated step of a one-thread
  batch of ``run_trials`` (a symmetric grid, the assembly's variation) over the time of one
  raw step: MuJoCo's C loop ``mj_step(model, data, nstep)`` along the same trials (the
  rollout's own models, initial states and lengths; the command held over 10-step chunks, as
  in ``bench_sim.py``). It includes everything ``run_trials`` does: planning, controls,
  segmentation, health checks, recording and analysis. The preset's own ratio is given
  beside it. Target <= 1.3.
* ``sweep``: the symmetric protocol's trials (35 cells x 3 trials, the same grid and seeds)
  of the exported ``robot-83g`` assembly against those of the preset itself, through the
  local runner's batches (:class:`selfright.experiments.runners.LocalRunner`, the store left
  out: it is the same for both), alternately ``--repeats`` times each; the ratio of the
  medians. The outcomes and metrics of the two must be the same, bit for bit. Target <= 1.1.

The two-wing example names one variable for both wings and no servos; where its file has no
``[trial]`` table, the benchmark runs a copy with one servo variable per wing (``[servo]``,
``[trial]`` and ``[contact]`` tables added, the parts unchanged).

Usage: ``python benchmarks/bench_robot.py [--trials N] [--workers W] [--repeats R]``.
"""

from __future__ import annotations

import argparse
import json
import math
import os
import platform
import shutil
import statistics
import subprocess
import sys
import tempfile
import time
from collections.abc import Sequence
from pathlib import Path

import mujoco
import numpy as np

from selfright import presets
from selfright.experiments import protocols as experiments
from selfright.experiments import runners
from selfright.geometry.assembly import load_assembly
from selfright.sim import rollout as R
from selfright.sim.model import DEFAULT_OPTIONS, build_model
from selfright.sim.robot import Robot
from selfright.sim.robot_assembly import robot_of_assembly
from selfright.sim.trial import TrialResult, TrialSpec
from selfright.trials.spec import Variation

DEG = math.pi / 180.0
ROOT = Path(__file__).resolve().parents[1]
PER_STEP_TARGET = 1.3
SWEEP_TARGET = 1.1
TWO_WING_SERVOS = """
[variables.wing_left]
min_deg = 0
max_deg = 90

[variables.wing_right]
min_deg = 0
max_deg = 90

[servo.wing_left]
kp_n_m_per_rad = 3.0
torque_max_n_m = 0.2
damping_n_m_s_per_rad = 0.03

[servo.wing_right]
kp_n_m_per_rad = 3.0
torque_max_n_m = 0.2
damping_n_m_s_per_rad = 0.03

[trial]
left = "wing_left"
right = "wing_right"

[contact]
friction = 1.0
"""


def two_wing(folder: Path) -> Path:
    """The two-wing example, made simulable in ``folder`` if its file is not (module docstring)."""
    source = ROOT / "examples" / "assemblies" / "two-wing.toml"
    text = source.read_text()
    if "[trial]" in text:
        return source
    for mesh in source.parent.glob("*.obj"):
        shutil.copy(mesh, folder / mesh.name)
    start = text.index("[variables.wing]")
    end = text.index("[[part]]")
    text = text[:start] + TWO_WING_SERVOS.lstrip() + "\n" + text[end:]
    left, right = text.split('name = "right wing"')
    left = left.replace('variable = "wing"', 'variable = "wing_left"')
    right = right.replace('variable = "wing"', 'variable = "wing_right"')
    path = folder / "two-wing.toml"
    path.write_text(left + 'name = "right wing"' + right)
    return path


def exported(name: str, folder: Path) -> Path:
    """Preset ``name`` written as an assembly into ``folder`` by
    ``selfright presets --export-assembly``."""
    script = Path(sys.executable).with_name("selfright")
    command = [str(script)] if script.exists() else [sys.executable, "-m", "selfright"]
    argv = [*command, "presets", "--export-assembly", name, str(folder)]
    subprocess.run(argv, check=True, capture_output=True)
    return folder / f"{name}.toml"


def _steps(results: Sequence[TrialResult]) -> int:
    return sum(int(round(r.series.t[-1] / DEFAULT_OPTIONS.timestep)) for r in results)


def grid_specs(theta_max: float, variation: Variation, n: int) -> list[TrialSpec]:
    """``n`` symmetric trials over openings up to ``theta_max`` (rad) and 25-125 deg/s."""
    thetas = np.linspace(40 * DEG, min(70 * DEG, theta_max), 7)
    omegas = np.linspace(25, 125, 5) * DEG
    cells = [(th, w) for th in thetas for w in omegas]
    return [
        TrialSpec(th, th, w, w, k, variation, th / w + 1.5)
        for k, (th, w) in enumerate(cells[i % len(cells)] for i in range(n))
    ]


def raw_step_time(m: R.RobotLike, specs: Sequence[TrialSpec], results: Sequence[TrialResult]):
    """Mean time (s) of one raw ``mj_step`` along the trials (10-step C loops)."""
    chunk, dt = 10, DEFAULT_OPTIONS.timestep
    base = build_model(m)
    total, steps = 0.0, 0
    for spec, res in zip(specs, results, strict=True):
        plan = R.plan_trial(m, spec, DEFAULT_OPTIONS, base)
        data = mujoco.MjData(plan.model)
        n = int(round(res.series.t[-1] / dt))
        ctrl = plan.controls(np.arange(0, n, chunk) * dt)
        mujoco.mj_setState(plan.model, data, plan.state0, R.FULLPHYSICS)
        t0 = time.perf_counter()
        for c in ctrl:
            data.ctrl[:] = c
            mujoco.mj_step(plan.model, data, nstep=chunk)
        total += time.perf_counter() - t0
        steps += len(ctrl) * chunk
    return total / steps


def per_step(m: R.RobotLike, variation: Variation, n: int) -> dict[str, object]:
    """One-thread batch against raw stepping for robot ``m`` (module docstring)."""
    theta_max = m.opening_range(0)[1] if isinstance(m, Robot) else m.theta_wing_max
    specs = grid_specs(theta_max, variation, n)
    R.settle(m)
    R.run_trials(m, specs[:2])  # compiled and settled: the batch is timed, not the set-up
    t0 = time.perf_counter()
    results = R.run_trials(m, specs, n_threads=1)
    wall = time.perf_counter() - t0
    steps = _steps(results)
    raw = raw_step_time(m, specs, results)
    ratio = wall / steps / raw
    return {
        "trials": len(specs),
        "steps": steps,
        "batch_wall_s": wall,
        "batch_per_step_us": wall / steps * 1e6,
        "raw_mj_step_us": raw * 1e6,
        "ratio_batch_1thread_vs_raw": ratio,
        "target": PER_STEP_TARGET,
        "meets_target": ratio <= PER_STEP_TARGET,
        "errors": sum(r.error is not None for r in results),
    }


def _robot_batch(
    robot: Robot, experiment: str, trials: Sequence[experiments.PlannedTrial], n_threads: int
) -> list[runners.Row]:
    results = R.run_trials(robot, [t.spec for t in trials], n_threads=n_threads)
    return runners.result_rows(robot, experiment, trials, results)  # type: ignore[arg-type]


def _timed_sweep(m: R.RobotLike, config: experiments.ExperimentConfig, workers: int):
    runner = runners.LocalRunner(workers)
    pending = config.trials()
    size = runner.batch_size(len(pending))
    batches = [pending[i : i + size] for i in range(0, len(pending), size)]
    function = runners.run_batch if not isinstance(m, Robot) else _robot_batch
    t0 = time.perf_counter()
    rows = [r for b in runner.run(m, config.experiment, batches, function) for r in b]  # type: ignore[arg-type]
    wall = time.perf_counter() - t0
    keep = ("outcome", "t_right_s", "beta_deg", "mean_power_W", "t_end_s", "at_rest")
    key = sorted((r["cell"], r["trial"], *(r.get(k) for k in keep)) for r in rows)
    return wall, key


def sweep(asm_path: Path, workers: int, repeats: int) -> dict[str, object]:
    """The exported robot-83g against the preset, same symmetric sweep (module docstring)."""
    m = presets.get("robot-83g")
    robot = robot_of_assembly(load_assembly(asm_path))
    config = experiments.symmetric(m)
    for x in (m, robot):  # compiled and settled once per process, as a sweep's first batch
        R.run_trials(x, [config.trials()[0].spec])
    preset_s, assembly_s, same = [], [], True
    for _ in range(repeats):
        wall_p, rows_p = _timed_sweep(m, config, workers)
        wall_a, rows_a = _timed_sweep(robot, config, workers)
        preset_s.append(wall_p)
        assembly_s.append(wall_a)
        same &= rows_p == rows_a
    ratio = statistics.median(assembly_s) / statistics.median(preset_s)
    return {
        "sweep": "symmetric robot-83g",
        "n_trials": config.n_trials,
        "workers": workers,
        "repeats": repeats,
        "preset_wall_s": preset_s,
        "assembly_wall_s": assembly_s,
        "assembly_over_preset": ratio,
        "assembly_over_preset_each": [a / p for a, p in zip(assembly_s, preset_s, strict=True)],
        "same_rows": same,
        "target": SWEEP_TARGET,
        "meets_target": ratio <= SWEEP_TARGET,
    }


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--trials", type=int, default=40, help="trials of each per-step batch")
    parser.add_argument("--workers", type=int, default=2, help="threads of the sweep runner")
    parser.add_argument("--repeats", type=int, default=3, help="runs of each sweep")
    args = parser.parse_args()
    with tempfile.TemporaryDirectory() as d:
        folder = Path(d)
        (folder / "83g").mkdir()
        (folder / "two-wing").mkdir()
        asm83 = exported("robot-83g", folder / "83g")
        tw = two_wing(folder / "two-wing")
        var83 = presets.variation("robot-83g")
        robot83 = robot_of_assembly(load_assembly(asm83))
        robot_tw = robot_of_assembly(load_assembly(tw))
        per = {
            "robot-83g_preset": per_step(presets.get("robot-83g"), var83, args.trials),
            "robot-83g_assembly": per_step(robot83, var83, args.trials),
            "two-wing_assembly": per_step(robot_tw, presets.ASSUMED_VARIATION, args.trials),
        }
        sw = sweep(asm83, args.workers, args.repeats)
    doc = {
        "benchmark": "robot",
        "mujoco": mujoco.__version__,
        "machine": {"cpus": os.cpu_count(), "python": platform.python_version()},
        "load_average_1min": os.getloadavg()[0],
        "per_step": per,
        "sweep": sw,
        "meets_targets": {
            "per_step": all(p["meets_target"] for k, p in per.items() if "assembly" in k),
            "sweep": sw["meets_target"],
        },
    }
    print(json.dumps(doc, indent=2))


if __name__ == "__main__":
    main()
