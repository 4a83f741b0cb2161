"""benchmarks/bench_reproduce_floor.py: counting the MuJoCo steps of batched rollouts and timing
a reservoir of them (docs/reproducing.md)."""

from __future__ import annotations

import importlib.util
import sys
from pathlib import Path

import mujoco
import mujoco.rollout
import numpy as np
import pytest

_PATH = Path(__file__).resolve().parents[1] / "benchmarks" / "bench_reproduce_floor.py"

_PENDULUM = """
<mujoco><worldbody><body><joint name="hinge" type="hinge" axis="0 1 0"/>
<geom type="capsule" fromto="0 0 0 0 0 -0.1" size="0.01"/></body></worldbody>
<actuator><motor joint="hinge"/></actuator></mujoco>
"""


@pytest.fixture(scope="module")
def bench():
    spec = importlib.util.spec_from_file_location("bench_reproduce_floor", _PATH)
    assert spec is not None and spec.loader is not None
    module = importlib.util.module_from_spec(spec)
    sys.modules["bench_reproduce_floor"] = module
    spec.loader.exec_module(module)
    return module


def _start(model: mujoco.MjModel, n: int) -> np.ndarray:
    data = mujoco.MjData(model)
    size = mujoco.mj_stateSize(model, mujoco.mjtState.mjSTATE_FULLPHYSICS)
    state = np.empty((n, size))
    for i in range(n):
        data.qpos[0] = 0.1 * (i + 1)
        mujoco.mj_getState(model, data, state[i], mujoco.mjtState.mjSTATE_FULLPHYSICS)
    return state


def test_the_counter_counts_every_step_of_every_trial_and_keeps_at_most_its_samples(bench):
    model = mujoco.MjModel.from_xml_string(_PENDULUM)
    counter = bench.StepCounter(samples=3, label="pendulum")
    state = _start(model, 5)
    counter.record([model] * 5, state, np.zeros((5, 40, 1)), None)
    counter.record(model, state[:2], None, 25)
    (key,) = counter.steps
    assert key[0] == "pendulum"
    assert counter.steps[key] == 5 * 40 + 2 * 25
    assert len(counter.kept[key]) == 3
    assert counter.seen[key] == 7


def test_step_times_roll_out_the_kept_trials_again_and_stop_counting(bench):
    model = mujoco.MjModel.from_xml_string(_PENDULUM)
    counter = bench.StepCounter(samples=4, label="pendulum")
    counter.record([model] * 2, _start(model, 2), np.zeros((2, 500, 1)), None)
    times = counter.step_times()
    (per_step,) = times.values()
    assert 0.0 < per_step < 1e-3  # a pendulum's step is microseconds
    counter.record(model, _start(model, 1), None, 10)
    assert sum(counter.steps.values()) == 1000  # counting is off once timed


def test_the_instrumented_rollout_is_undone(bench):
    before = mujoco.rollout.Rollout.rollout
    undo = bench._instrument(bench.StepCounter(), {}, {})
    assert mujoco.rollout.Rollout.rollout is not before
    undo()
    assert mujoco.rollout.Rollout.rollout is before
