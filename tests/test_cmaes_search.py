"""The CMA-ES search of the calibration (docs/calibration.md): deterministic under a seed,
inside the fit ranges, resumed from a truncated log to the same trace as an uninterrupted run,
its budgets, the robustness table, one real tiny joint calibration through the pipeline, and
the CLI's bad input (one line, exit 2, no file)."""

from __future__ import annotations

import json
from dataclasses import dataclass

import numpy as np
import pytest
from bad_input import assert_one_error_line, listing
from typer.testing import CliRunner

from selfright import presets
from selfright.calibration import joint, pipeline
from selfright.calibration.cmaes_search import CmaesSearch, default_population
from selfright.calibration.parameters import OBLIQUE_AXIS, PITCH_THEN_ROLL
from selfright.calibration.robustness import ROBUSTNESS_STAGE, robustness
from selfright.calibration.search import convergence
from selfright.calibration.search_log import LOG_NAME, SearchLog
from selfright.cli.app import app
from selfright.errors import InputError
from selfright.experiments.runners import LocalRunner
from selfright.report.search_figure import convergence_figure

pytest.importorskip("cmaes")
cli = CliRunner()
PS = PITCH_THEN_ROLL
TARGET = np.linspace(0.1, 0.9, len(PS.parameters))  # the bowl's minimum, scaled


@dataclass(frozen=True)
class _Scored:
    misfit: float


class _Bowl:
    """A cheap objective: the squared scaled distance to TARGET; counts its calls and records
    the points it saw (SI)."""

    def __init__(self) -> None:
        self.points: list[np.ndarray] = []

    def __call__(self, x):
        self.points.append(np.asarray(x, dtype=float))
        return _Scored(float(np.sum((PS.to_scaled(x) - TARGET) ** 2)))


def _search(budget, **kw):
    return CmaesSearch(budget, **kw).search(_Bowl(), PS, seed=3, description="t")


def test_the_same_seed_gives_the_same_trace_and_another_seed_another():
    a, b = _search(40), _search(40)
    assert a.history == b.history and a.stopped == b.stopped == "budget"
    other = CmaesSearch(40).search(_Bowl(), PS, seed=4, description="t")
    assert other.history[0] == a.history[0]  # both start at the starting point
    assert other.history[1:] != a.history[1:]


def test_every_point_lies_in_the_fit_ranges_and_the_search_descends():
    bowl = _Bowl()
    trace = CmaesSearch(120, sigma=0.6).search(bowl, PS, seed=0, description="t")
    x = np.array(bowl.points)
    assert np.all(x >= PS.lo) and np.all(x <= PS.hi)
    u = np.array([h.u for h in trace.history])
    assert np.all((u >= 0.0) & (u <= 1.0))
    assert np.allclose(trace.history[0].x, PS.start)
    curve = convergence(trace.history)
    assert np.all(np.diff(curve.best_criterion) <= 0.0)
    assert curve.best_criterion[-1] < curve.best_criterion[0]
    # the starting point's evaluation and the best one's are kept, the others not
    kept = [i for i, e in enumerate(trace.evaluations) if e is not None]
    assert kept == sorted({0, trace.best()})


def test_a_truncated_log_resumes_to_the_uninterrupted_trace(tmp_path):
    whole = _search(50)
    log = tmp_path / LOG_NAME
    CmaesSearch(50, log=log).search(_Bowl(), PS, seed=3, description="t")
    lines = log.read_text().splitlines(keepends=True)
    assert len(lines) == 51  # the header and one line per candidate
    log.write_text("".join(lines[:18]) + lines[18][:25])  # a kill mid-write after 17 of them
    bowl = _Bowl()
    resumed = CmaesSearch(50, log=log).search(bowl, PS, seed=3, description="t")
    assert resumed.history == whole.history
    assert len(bowl.points) == 50 - 17  # only the candidates after the log's are evaluated
    assert len(log.read_text().splitlines()) == 51
    extended = CmaesSearch(60, log=log).search(_Bowl(), PS, seed=3, description="t")
    assert extended.history[:50] == whole.history and len(extended.history) == 60


def test_a_log_of_another_search_is_refused(tmp_path):
    log = tmp_path / LOG_NAME
    CmaesSearch(5, log=log).search(_Bowl(), PS, seed=3, description="t")
    for search, ps, seed in (
        (CmaesSearch(5, log=log), PS, 4),
        (CmaesSearch(5, log=log, population_size=5), PS, 3),
        (CmaesSearch(5, log=log, context={"grid": "other"}), PS, 3),
        (CmaesSearch(5, log=log), OBLIQUE_AXIS, 3),
    ):
        with pytest.raises(InputError, match="log of another search"):
            search.search(_Bowl(), ps, seed=seed, description="t")
    text = log.read_text().splitlines()
    log.write_text("\n".join([text[0], '{"stage": 0}', *text[2:]]) + "\n")
    with pytest.raises(InputError, match="line 2 is not a search log entry"):
        CmaesSearch(5, log=log).search(_Bowl(), PS, seed=3, description="t")


def test_the_budgets_and_settings():
    assert default_population(16) == 12
    assert len(_search(1).history) == 1
    assert _search(13).stopped == "budget"
    timed = CmaesSearch(500, time_budget=1e-9).search(_Bowl(), PS, seed=3, description="t")
    assert timed.stopped == "time" and len(timed.history) == 1
    s = CmaesSearch(10, population_size=4).settings()
    assert s["population_size"] == 4 and s["budget"] == 10 and s["sigma0"] == 0.2
    for bad in ({"budget": 0}, {"budget": 3, "population_size": 3}, {"budget": 3, "sigma": 0}):
        with pytest.raises(InputError):
            CmaesSearch(**bad)
    with pytest.raises(InputError, match="time_budget"):
        CmaesSearch(3, time_budget=0.0)


def test_a_given_start_is_where_the_search_starts_and_the_prior_stays_put(tmp_path):
    start = PS.from_scaled(TARGET)
    trace = _search(30, start=tuple(start))
    assert np.allclose(trace.history[0].x, start, rtol=0, atol=1e-15)
    assert np.allclose(trace.history[0].u, TARGET, rtol=0, atol=1e-12)
    # the prior is centred on the parameter set's starting values, not on the given start
    assert trace.history[0].criterion == pytest.approx(
        trace.history[0].misfit + 0.5 * PS.prior(TARGET), abs=1e-12
    )
    assert PS.prior(TARGET) > 0.01
    assert _search(30, start=tuple(start)).history == trace.history  # deterministic
    assert _search(30).history[0].x != trace.history[0].x
    # a start outside the ranges is clipped into them
    outside = np.where(np.arange(len(PS.parameters)) % 2 == 0, PS.hi + 1.0, PS.lo - 1.0)
    clipped = _search(1, start=tuple(outside)).history[0]
    assert np.allclose(clipped.x, np.where(np.arange(len(outside)) % 2 == 0, PS.hi, PS.lo))
    # the log records the start, and a log of another start is refused
    log = tmp_path / LOG_NAME
    CmaesSearch(5, start=tuple(start), log=log).search(_Bowl(), PS, seed=3, description="t")
    assert json.loads(log.read_text().splitlines()[0])["start"] == list(start)
    with pytest.raises(InputError, match="log of another search"):
        CmaesSearch(5, log=log).search(_Bowl(), PS, seed=3, description="t")
    assert CmaesSearch(5, start=tuple(start)).settings()["start"] == list(start)
    assert "start" not in CmaesSearch(5).settings()


def test_a_bad_start_is_refused():
    with pytest.raises(InputError, match="start must have 16 values"):
        _search(3, start=(0.0, 1.0))
    for bad in ((), (float("nan"),) * 16, (float("inf"),) * 16):
        with pytest.raises(InputError, match="start must be one or more finite values"):
            CmaesSearch(3, start=bad)


def test_the_robustness_table_steps_each_field_inside_its_range(tmp_path):
    trace = _search(30)
    best = trace.history[trace.best()]
    bowl = _Bowl()
    table = robustness(bowl, PS, best, step=0.05)
    inside = sum(0.0 <= u + s <= 1.0 for u in best.u for s in (-0.05, 0.05))
    assert len(bowl.points) == inside
    for i, r in enumerate(table.rows):
        assert r.step == pytest.approx(0.05 * (PS.hi[i] - PS.lo[i]))
        d2 = best.misfit - (best.u[i] - TARGET[i]) ** 2
        if r.above is not None:
            assert r.above == pytest.approx(d2 + (best.u[i] + 0.05 - TARGET[i]) ** 2)
    assert "robustness" in table.format() and table.to_dict()["step_scaled"] == 0.05
    log = SearchLog.open(tmp_path / LOG_NAME, {"t": 1})
    robustness(_Bowl(), PS, best, log=log)
    again = _Bowl()
    robustness(again, PS, best, log=SearchLog.open(tmp_path / LOG_NAME, {"t": 1}))
    assert again.points == []  # read back from the log
    assert {c.stage for c in log.logged.values()} == {ROBUSTNESS_STAGE}


def test_the_convergence_figure_draws_the_best_so_far():
    curve = convergence(_search(20).history)
    fig = convergence_figure({"pitch-then-roll": curve})
    line = fig.axes[0].get_lines()[1]
    assert list(line.get_ydata())[-1] == pytest.approx(curve.best_criterion[-1])


def test_a_tiny_joint_calibration_runs_cmaes_through_the_pipeline(tmp_path):
    base = presets.get("robot-83g")
    problem = joint.JointFit(
        base, PS, joint.quick_grid(), joint.FIT_ROOT_SEED, LocalRunner(), checked=False
    )
    search = CmaesSearch(4, population_size=4, log=tmp_path / LOG_NAME)
    result = pipeline.run_calibration(problem, search, seed=0)
    assert len(result.history) == 4 and result.stopped == "budget"
    doc = result.to_dict()
    assert doc["search"]["settings"]["population_size"] == 4
    assert doc["search"]["fit_misfit"] == result.fit.misfit
    assert doc["search"]["check_misfit"] is None
    assert len(doc["search"]["convergence"]["best_criterion"]) == 4
    again = pipeline.run_calibration(problem, search, seed=0)  # all read back from the log
    assert again.history == result.history and again.fit.misfit == result.fit.misfit


def test_calibrate_search_cmaes_writes_the_log_and_the_convergence(tmp_path):
    out = tmp_path / "fit"
    args = ["calibrate", "--joint", "--quick", "--search", "cmaes", "--budget", "3"]
    args += ["--population", "4", "--no-robustness", "--out", str(out), "--json"]
    r = cli.invoke(app, args)
    assert r.exit_code == 0, r.output
    doc = json.loads(r.stdout)
    assert doc["design"]["evaluations"] == 3 and doc["search"]["settings"]["budget"] == 3
    assert (out / "convergence.png").stat().st_size > 0
    assert len((out / LOG_NAME).read_text().splitlines()) == 4


def test_calibrate_start_from_base_starts_at_the_base_robots_own_values(tmp_path):
    out = tmp_path / "fit"
    args = ["calibrate", "--joint", "--quick", "--search", "cmaes", "--budget", "1"]
    args += ["--start-from-base", "--sigma", "0.05", "--no-robustness", "--out", str(out)]
    r = cli.invoke(app, [*args, "--json"])
    assert r.exit_code == 0, r.output
    doc = json.loads(r.stdout)
    base = presets.load("robot-83g")
    own = PS.values_of(base.morphology, base.variation)
    assert doc["search"]["settings"]["start"] == pytest.approx(list(own), rel=0, abs=0)
    assert doc["search"]["settings"]["sigma0"] == 0.05
    header = json.loads((out / LOG_NAME).read_text().splitlines()[0])
    assert header["start"] == list(own) and header["sigma0"] == 0.05
    first = json.loads((out / LOG_NAME).read_text().splitlines()[1])
    assert np.allclose(first["x"], np.clip(own, PS.lo, PS.hi), rtol=0, atol=1e-15)
    assert not np.allclose(first["x"], PS.start)


@pytest.mark.parametrize(
    ("extra", "fragment"),
    [
        (["--search", "cmaes", "--budget", "0"], "--budget must be an integer >= 1"),
        (["--search", "cmaes", "--time-budget-min", "0"], "--time-budget-min must be > 0"),
        (["--search", "cmaes", "--time-budget-min", "-1"], "--time-budget-min must be > 0"),
        (["--search", "annealing"], "unknown --search 'annealing'"),
        (["--time-budget-min", "5"], "--time-budget-min needs --search cmaes"),
        (["--search", "cmaes", "--population", "3"], "--population must be an integer"),
        (["--search", "cmaes", "--sigma", "0"], "--sigma must be in (0, 1]"),
        (["--search", "cmaes", "--sigma", "1.5"], "--sigma must be in (0, 1]"),
        (["--sigma", "0.1"], "--sigma needs --search cmaes"),
        (["--start-from-base"], "--start-from-base needs --search cmaes"),
    ],
)
def test_bad_search_flags_are_one_line_exit_2_and_no_file(tmp_path, monkeypatch, extra, fragment):
    monkeypatch.chdir(tmp_path)
    r = CliRunner().invoke(app, ["calibrate", "--joint", "--quick", "--out", "cal", *extra])
    assert_one_error_line(r.exit_code, r.stderr, fragment)
    assert listing(tmp_path) == []
