"""How much of ``selfright reproduce`` is MuJoCo stepping (docs/reproducing.md): the floor
under its wall time on a given number of cores. Prints one JSON document.

The report is built once in this process, its steps in turn (``workers=1``). Every batched
rollout call (``mujoco.rollout``) is counted, step by step of the report, and a reservoir of
up to ``--samples`` rolled-out trials per step and model is kept (a copy of the model, the
start state and the controls). Afterwards each kept trial is rolled out again on one thread,
and its thread time per MuJoCo step, times the step's count, gives the step's stepping CPU
time. The rest of each step's CPU time is Python work: planning, analysis, landscapes,
recording, and the figures, which are timed on their own.

With ``stepping`` the stepping CPU time of the whole report, no run on ``cores`` cores can
take less than ``stepping / cores``, however the other work is arranged; the document gives
that floor beside the CPU time that the other work may take within each target. The
instrumentation wraps the real rollout, which still does all the work; the report it writes is
the ordinary one.

    python benchmarks/bench_reproduce_floor.py [--quick] [--cores N] [--samples K]
"""

from __future__ import annotations

import argparse
import copy
import json
import os
import random
import tempfile
import time
from collections import defaultdict
from dataclasses import dataclass, field
from typing import Any

import mujoco
import mujoco.rollout
import numpy as np

TARGET_S = {"full": 30.0, "quick": 10.0}
"""The wall-time targets of the report on 2 cores (docs/reproducing.md)."""


@dataclass
class StepCounter:
    """Counts the MuJoCo steps of every batched rollout, per label, and keeps a reservoir of
    up to ``samples`` rolled-out trials per (label, model size) to time them afterwards."""

    samples: int = 20
    seed: int = 0
    label: str = "-"
    steps: dict[tuple[str, str], int] = field(default_factory=lambda: defaultdict(int))
    kept: dict[tuple[str, str], list[Any]] = field(default_factory=lambda: defaultdict(list))
    seen: dict[tuple[str, str], int] = field(default_factory=lambda: defaultdict(int))
    on: bool = True

    def __post_init__(self) -> None:
        self._rng = random.Random(self.seed)

    def record(self, models: Any, initial_state: Any, control: Any, nstep: int | None) -> None:
        """Count one rollout call: ``initial_state`` (nbatch, nstate) for ``nstep`` steps or as
        many as ``control`` (nbatch, nstep, nu) gives."""
        if not self.on:
            return
        models = list(models) if isinstance(models, (list, tuple)) else [models]
        state = np.atleast_2d(np.asarray(initial_state, dtype=float))
        ctrl = None if control is None else np.asarray(control, dtype=float)
        n = nstep if nstep is not None else (0 if ctrl is None else ctrl.shape[-2])
        m = models[0]
        key = (self.label, f"nq={m.nq} nv={m.nv} ngeom={m.ngeom} nu={m.nu} nhfield={m.nhfield}")
        self.steps[key] += state.shape[0] * n
        for j in range(state.shape[0]):
            self.seen[key] += 1
            slot = len(self.kept[key])
            if slot >= self.samples:
                slot = self._rng.randrange(self.seen[key])
                if slot >= self.samples:
                    continue
            c = None if ctrl is None else (ctrl[j] if ctrl.ndim == 3 else ctrl)
            item = (copy.deepcopy(models[min(j, len(models) - 1)]), state[j].copy(), c, n)
            if slot < len(self.kept[key]):
                self.kept[key][slot] = item
            else:
                self.kept[key].append(item)

    def step_times(self) -> dict[tuple[str, str], float]:
        """CPU time (s) per MuJoCo step of each (label, model), from its kept trials rolled
        out again on this thread."""
        self.on = False
        out = {}
        for key, items in self.kept.items():
            cpu, n_steps = 0.0, 0
            for model, state, ctrl, n in items:
                data = mujoco.MjData(model)
                t = time.thread_time()
                if ctrl is None:
                    mujoco.rollout.rollout(model, data, state[None], nstep=n)
                else:
                    mujoco.rollout.rollout(model, data, state[None], ctrl[None])
                cpu += time.thread_time() - t
                n_steps += n
            out[key] = cpu / max(n_steps, 1)
        return out


def _instrument(
    counter: StepCounter, figure_cpu: dict[str, float], step_cpu: dict[str, float]
) -> Any:
    """Wrap the rollout, the report's steps and its figure saving; returns the undo."""
    from selfright.report import document
    from selfright.report import reproduce as rep

    rollout_method = mujoco.rollout.Rollout.rollout
    steps, save_figures = rep.STEPS, document.save_figures

    def counted(
        self: Any, model: Any, data: Any, initial_state: Any, control: Any = None, **kw: Any
    ) -> Any:
        counter.record(model, initial_state, control, kw.get("nstep"))
        return rollout_method(self, model, data, initial_state, control, **kw)

    def labelled(name: str, step: Any) -> Any:
        def run(folder: Any, quick: bool) -> Any:
            counter.label = name
            t = time.process_time()
            section = step(folder, quick)
            step_cpu[name] = time.process_time() - t
            return section

        return run

    def timed_figures(section: Any, folder: Any) -> Any:
        t = time.process_time()
        out = save_figures(section, folder)
        figure_cpu[counter.label] = figure_cpu.get(counter.label, 0.0) + time.process_time() - t
        return out

    mujoco.rollout.Rollout.rollout = counted
    rep.STEPS = tuple((name, labelled(name, step)) for name, step in steps)
    document.save_figures = timed_figures

    def undo() -> None:
        mujoco.rollout.Rollout.rollout = rollout_method
        rep.STEPS, document.save_figures = steps, save_figures

    return undo


def measure(quick: bool, cores: int, samples: int) -> dict[str, object]:
    """The report's CPU time, per step, split into MuJoCo stepping, figures and the rest."""
    from selfright.report import reproduce as rep

    counter = StepCounter(samples=samples)
    figure_cpu: dict[str, float] = {}
    step_cpu: dict[str, float] = {}
    undo = _instrument(counter, figure_cpu, step_cpu)
    try:
        with tempfile.TemporaryDirectory(prefix="bench-floor-") as tmp:
            cpu0, t0 = time.process_time(), time.perf_counter()
            rep.reproduce(f"{tmp}/report", quick=quick, progress=False, workers=1)
            cpu, wall = time.process_time() - cpu0, time.perf_counter() - t0
    finally:
        undo()
    per_step = counter.step_times()
    stepping: dict[str, float] = defaultdict(float)
    n_steps: dict[str, int] = defaultdict(int)
    for key, n in counter.steps.items():
        stepping[key[0]] += n * per_step[key]
        n_steps[key[0]] += n
    rows = {
        name: {
            "cpu_s": round(step_cpu.get(name, 0.0) + figure_cpu.get(name, 0.0), 2),
            "figures_cpu_s": round(figure_cpu.get(name, 0.0), 2),
            "mujoco_steps": n_steps.get(name, 0),
            "stepping_cpu_s": round(stepping.get(name, 0.0), 2),
        }
        for name, _ in rep.STEPS
    }
    total = sum(stepping.values())
    target = TARGET_S["quick" if quick else "full"]
    return {
        "run": "quick" if quick else "full",
        "steps": rows,
        "cpu_s": round(cpu, 2),
        "wall_s_one_process": round(wall, 2),
        "stepping_cpu_s": round(total, 2),
        "figures_cpu_s": round(sum(figure_cpu.values()), 2),
        "other_cpu_s": round(cpu - total - sum(figure_cpu.values()), 2),
        "ns_per_step": {f"{k[0]} ({k[1]})": round(v * 1e9) for k, v in per_step.items()},
        "cores": cores,
        "floor_wall_s": round(total / cores, 2),
        "target_s": target,
        "cpu_left_within_target_s": round(cores * target - total, 2),
    }


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--quick", action="store_true", help="measure reproduce --quick")
    parser.add_argument("--cores", type=int, default=2, help="cores of the floor (default 2)")
    parser.add_argument("--samples", type=int, default=20, help="trials timed per step")
    args = parser.parse_args()
    load = [round(x, 2) for x in os.getloadavg()]
    doc = measure(args.quick, args.cores, args.samples)
    doc["load_before"] = load
    doc["load_after"] = [round(x, 2) for x in os.getloadavg()]
    doc["mujoco"] = mujoco.__version__
    print(json.dumps(doc, indent=2))


if __name__ == "__main__":
    main()
