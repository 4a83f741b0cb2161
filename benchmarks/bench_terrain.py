"""Benchmark of the models on a slope against level ground; prints one JSON document.

* The planar analysis of robot-83g (docs/planar.md, "On a slope") at the default grid on a
  15 deg slope, facing downhill, against the level analysis: times and their ratio.
* The landscape of robot-83g at 1 deg (docs/landscape.md, "On a slope"): the level landscape
  against the level landscape plus its routes on a 15 deg slope.

* The simulation of one trial of robot-83g (70 deg at 125 deg/s, no variation) on a
  generated height field (RMS 2 mm, correlation length 2 cm, seed 1; docs/terrain.md) against
  the same trial on the plane: the same number of steps of MuJoCo's rollout from each
  ground's settled start, timed per step (:func:`step_cost_ratio`), and their ratio.

Usage: ``python benchmarks/bench_terrain.py [--quick]`` (quick: fewer repeats).
"""

from __future__ import annotations

import json
import math
import platform
import sys
import time
from collections.abc import Callable

import mujoco
import numpy as np
from mujoco import rollout

from selfright import presets
from selfright.geometry.ground import LEVEL_GROUND, Ground, generated_height_field
from selfright.models import planar
from selfright.models.landscape import energy_landscape, robot_shape
from selfright.models.landscape_slope import slope_landscape

SLOPE = math.radians(15.0)
ROUGH = Ground(roughness=generated_height_field(0.002, 0.02, seed=1))
"""The height field of the per-step comparison: RMS 2 mm, correlation length 2 cm, seed 1."""
STEPS = 2000
"""Simulation steps of each timed run (2 s at the default 1 ms step)."""


def _best(fn: Callable[[], object], repeats: int) -> float:
    """The fastest of ``repeats`` calls of ``fn`` (s)."""
    out = []
    for _ in range(repeats):
        start = time.perf_counter()
        fn()
        out.append(time.perf_counter() - start)
    return min(out)


def step_cost_ratio(
    reference: Callable[[], object],
    candidate: Callable[[], object],
    *,
    steps: int,
    repeats: int = 3,
) -> dict[str, float]:
    """Per-step times of two runs of ``steps`` steps each (s) and their ratio, best of
    ``repeats``: for example a trial on a height field against the same trial on the plane.

    Parameters
    ----------
    reference, candidate : callable
        Each runs ``steps`` simulation steps.
    steps : int
        Steps per call, > 0.
    repeats : int
        Calls of each, > 0.
    """
    t_ref = _best(reference, repeats) / steps
    t_new = _best(candidate, repeats) / steps
    return {"reference_s_per_step": t_ref, "candidate_s_per_step": t_new, "ratio": t_new / t_ref}


def trial_steps(ground: Ground, steps: int = STEPS) -> Callable[[], object]:
    """A call that simulates ``steps`` steps of one trial of robot-83g on ``ground``: 70 deg
    at 125 deg/s without variation, from the ground's settled start, in one rollout.

    Parameters
    ----------
    ground : Ground
    steps : int
        Steps of the rollout, > 0.
    """
    from selfright.sim.model import SimOptions
    from selfright.sim.rollout import plan_trial
    from selfright.sim.trial import TrialSpec
    from selfright.trials.spec import Variation

    opening, speed = math.radians(70.0), math.radians(125.0)
    spec = TrialSpec(opening, opening, speed, speed, 0, Variation.none(), 2.0)
    plan = plan_trial(presets.get("robot-83g"), spec, SimOptions(ground=ground))
    t = np.arange(steps) * plan.model.opt.timestep
    control = plan.controls(t)[None]
    data = mujoco.MjData(plan.model)
    state0 = plan.state0[None]
    return lambda: rollout.rollout(plan.model, data, state0, control)


def height_field_step_cost(
    steps: int = STEPS, repeats: int = 3, rough: Ground = ROUGH
) -> dict[str, float]:
    """:func:`step_cost_ratio` of a trial on a height field against the plane.

    Parameters
    ----------
    rough : Ground
        The ground with the height field (default :data:`ROUGH`).
    steps : int
        Steps per run, > 0.
    repeats : int
        Runs of each, > 0 (the fastest counts).
    """
    return step_cost_ratio(
        trial_steps(LEVEL_GROUND, steps), trial_steps(rough, steps), steps=steps, repeats=repeats
    )


def main(quick: bool = False) -> dict[str, object]:
    m = presets.get("robot-83g")
    repeats = 2 if quick else 5
    t_planar = _best(lambda: planar.analyse(m), repeats)
    t_planar_slope = _best(lambda: planar.analyse(m, slope=SLOPE), repeats)
    shape = robot_shape(m, 0.0, 0.0)
    t_land = _best(lambda: energy_landscape(shape), repeats)
    t_land_slope = _best(lambda: slope_landscape(shape, slope=SLOPE), repeats)
    steps = STEPS // 4 if quick else STEPS
    sim = height_field_step_cost(steps, repeats)
    return {
        "benchmark": "terrain",
        "python": platform.python_version(),
        "repeats": repeats,
        "slope_deg": 15.0,
        "planar_level_s": t_planar,
        "planar_slope_s": t_planar_slope,
        "planar_slope_over_level": t_planar_slope / t_planar,
        "landscape_level_s": t_land,
        "landscape_slope_s": t_land_slope,
        "landscape_slope_over_level": t_land_slope / t_land,
        "sim_steps": steps,
        "sim_plane_s_per_step": sim["reference_s_per_step"],
        "sim_height_field_s_per_step": sim["candidate_s_per_step"],
        "sim_height_field_over_plane": sim["ratio"],
    }


if __name__ == "__main__":
    print(json.dumps(main(quick="--quick" in sys.argv), indent=2))
