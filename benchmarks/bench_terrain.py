"""Benchmark of the models on a slope against level ground; prints one JSON document.

* The planar analysis of robot-83g (docs/planar.md, "On a slope") at the default grid on a
  15 deg slope, facing downhill, against the level analysis: times and their ratio.
* The landscape of robot-83g at 1 deg (docs/landscape.md, "On a slope"): the level landscape
  against the level landscape plus its routes on a 15 deg slope.

:func:`step_cost_ratio` times two callables the same way; the simulation on a height field
against the plane (per step) is to be measured with it once the simulator takes a ground.

Usage: ``python benchmarks/bench_terrain.py [--quick]`` (quick: fewer repeats).
"""

from __future__ import annotations

import json
import math
import platform
import sys
import time
from collections.abc import Callable

from selfright import presets
from selfright.models import planar
from selfright.models.landscape import energy_landscape, robot_shape
from selfright.models.landscape_slope import slope_landscape

SLOPE = math.radians(15.0)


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


def main(quick: bool = False) -> dict[str, object]:
    m = presets.get("robot-83g")
    repeats = 2 if quick else 5
    t_planar = _best(lambda: planar.analyse(m), repeats)
    t_planar_slope = _best(lambda: planar.analyse(m, slope=SLOPE), repeats)
    shape = robot_shape(m, 0.0, 0.0)
    t_land = _best(lambda: energy_landscape(shape), repeats)
    t_land_slope = _best(lambda: slope_landscape(shape, slope=SLOPE), repeats)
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
    }


if __name__ == "__main__":
    print(json.dumps(main(quick="--quick" in sys.argv), indent=2))
