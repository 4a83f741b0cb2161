"""benchmarks/bench_terrain.py: the per-step cost of a height field against the plane
(docs/terrain.md), timed the same way for both."""

from __future__ import annotations

import importlib.util
import math
import sys
import time
from pathlib import Path

import numpy as np
import pytest

from selfright.geometry.ground import LEVEL_GROUND, Ground, generated_height_field

_PATH = Path(__file__).resolve().parents[1] / "benchmarks" / "bench_terrain.py"


@pytest.fixture(scope="module")
def bench():
    spec = importlib.util.spec_from_file_location("bench_terrain", _PATH)
    assert spec is not None and spec.loader is not None
    module = importlib.util.module_from_spec(spec)
    sys.modules["bench_terrain"] = module
    spec.loader.exec_module(module)
    return module


def test_step_cost_ratio_divides_per_step_times(bench):
    calls = []

    def fast():
        calls.append("fast")

    def slow():
        calls.append("slow")
        time.sleep(0.004)

    out = bench.step_cost_ratio(fast, slow, steps=4, repeats=2)
    assert calls == ["fast", "fast", "slow", "slow"]
    assert out["candidate_s_per_step"] >= 0.001
    assert out["ratio"] == pytest.approx(out["candidate_s_per_step"] / out["reference_s_per_step"])
    assert out["ratio"] > 1.0


SMALL_FIELD = Ground(roughness=generated_height_field(0.002, 0.02, seed=1, size=0.3, spacing=0.02))


def test_the_two_runs_simulate_the_same_steps_on_their_grounds(bench):
    plane = bench.trial_steps(LEVEL_GROUND, 40)()
    rough = bench.trial_steps(SMALL_FIELD, 40)()
    # rollout's (states, sensordata), one batch of 40 steps each
    assert plane[0].shape[:2] == rough[0].shape[:2] == (1, 40)
    assert np.all(np.isfinite(plane[0])) and np.all(np.isfinite(rough[0]))
    out = bench.height_field_step_cost(steps=20, repeats=1, rough=SMALL_FIELD)
    assert set(out) == {"reference_s_per_step", "candidate_s_per_step", "ratio"}
    assert math.isfinite(out["ratio"]) and out["ratio"] > 0.0
