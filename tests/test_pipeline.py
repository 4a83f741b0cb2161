"""The calibration pipeline (docs/calibration.md): any problem, any search strategy, one result;
the staged search as one strategy; the previous release's names."""

from __future__ import annotations

import pathlib
import warnings
from dataclasses import dataclass

import numpy as np
import pytest

from selfright import calibration as cal
from selfright import presets
from selfright.calibration import joint, pipeline, search
from selfright.calibration.parameters import PITCH_THEN_ROLL


@dataclass(frozen=True)
class _Scored:
    misfit: float


@dataclass(frozen=True)
class _Bowl(pipeline.CalibrationProblem[_Scored]):
    """A problem without a protocol: the misfit is the squared distance to a point."""

    base: object
    target: tuple[float, ...]
    parameters: object = PITCH_THEN_ROLL

    def label(self):
        return "bowl"

    def evaluate(self, x):
        return _Scored(float(np.sum((np.asarray(x) - self.target) ** 2)))

    def check(self, x):
        return None

    def fitted(self, x):
        m, var = self.parameters.apply(x, self.base)
        return (m,), var

    def document(self, result):
        return {"best": result.best_index(), "n": len(result.history)}

    def presets(self, result, base):
        return ()


@dataclass(frozen=True)
class _StartOnly:
    """The smallest search strategy: the starting point, and nothing else."""

    budget: int = 1

    def method(self):
        return "the starting point"

    def settings(self):
        return {}

    def search(self, evaluate, parameters, *, seed, description, progress=False):
        u = parameters.to_scaled(parameters.start)
        candidate, ev = search.score(evaluate, parameters, u, 0)
        return search.SearchTrace((candidate,), (ev,), "budget")


def _bowl():
    return _Bowl(presets.get("robot-83g"), tuple(PITCH_THEN_ROLL.start))


def test_the_pipeline_runs_any_problem_with_any_strategy():
    one = pipeline.run_calibration(_bowl(), _StartOnly(), seed=0)
    assert one.criterion == pytest.approx(0.0, abs=1e-30)  # x round-trips through u
    assert one.stopped == "budget" and one.budget == 1
    assert one.to_dict()["best"] == 0 and one.to_presets() == ()
    assert np.allclose(one.x, PITCH_THEN_ROLL.start)
    staged = pipeline.run_calibration(_bowl(), search.StagedSearch(9), seed=3)
    assert len(staged.history) == 9 and staged.search.sizes == tuple(search.stage_sizes(9))
    assert staged.criterion == min(h.criterion for h in staged.history)
    assert staged.criterion == pytest.approx(0.0, abs=1e-30)
    assert staged.fit is staged.start  # the starting point is the bowl's bottom


def test_the_staged_search_stops_when_it_stalls_and_is_seeded():
    a = search.StagedSearch(12, stall=0.01).search(
        _bowl().evaluate, PITCH_THEN_ROLL, seed=1, description="x"
    )
    assert a.stopped == "stalled" and len(a.history) < 12
    b = search.staged_search(
        _bowl().evaluate, PITCH_THEN_ROLL, sizes=search.stage_sizes(12), seed=1, description="x"
    )
    assert b.stopped == "budget" and len(b.history) == 12
    assert [h.u for h in b.history[: len(a.history)]] == [h.u for h in a.history]
    assert "stops when a stage lowers" in search.StagedSearch(3, 0.01).method()
    assert search.StagedSearch(3).settings() == {
        "stages": [1, 1, 1],
        "local_half_widths": [0.2, 0.1],
    }


def test_the_previous_names_warn_and_forward():
    with pytest.warns(DeprecationWarning, match="global_samples"):
        old = cal.global_design(5, 2)
    assert np.array_equal(old, cal.global_samples(5, 2))
    with pytest.warns(DeprecationWarning, match="local_samples"):
        old = cal.local_design(np.full(16, 0.5), 0.1, 4, 2, 1)
    assert np.array_equal(old, cal.local_samples(np.full(16, 0.5), 0.1, n=4, seed=2, stage=1))
    with pytest.warns(DeprecationWarning, match="Candidate"):
        assert cal.DesignPoint is cal.Candidate
    with pytest.warns(DeprecationWarning, match="check_joint_grid"):
        assert joint.check_grid() == joint.check_joint_grid()
    with pytest.warns(DeprecationWarning, match="pipeline.CalibrationResult"):
        assert joint.JointCalibrationResult is cal.CalibrationResult
    with pytest.warns(DeprecationWarning, match="symmetric.calibrate"):
        assert search.calibrate is cal.calibrate
    with pytest.warns(DeprecationWarning, match="staged_search"):
        history, evaluations, stopped = search.designed_search(
            _bowl().evaluate, PITCH_THEN_ROLL, [2], 0, "x"
        )
    assert len(history) == len(evaluations) == 2 and stopped == "budget"
    with pytest.raises(AttributeError):
        _ = cal.no_such_name
    with warnings.catch_warnings():
        warnings.simplefilter("error")
        assert cal.Candidate is search.Candidate  # the new names do not warn


def test_the_calibration_has_no_override_exemption():
    root = pathlib.Path(cal.__file__).parent
    for f in root.glob("*.py"):
        assert "ignore[override]" not in f.read_text(), f.name
