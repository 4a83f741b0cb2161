"""The search across wing-joint structures (docs/calibration.md): every structure's starting
point first, deterministic under a seed, a killed search resumed from its log to the same
trace as an uninterrupted run, the time budget, each structure's bookkeeping, one real tiny
joint search through the pipeline and the CLI, the best structure's robustness table (logged,
resumed, passed over by the search's replay), its bad input (one line, exit 2, no file) and
the missing extra."""

from __future__ import annotations

import json
import sys
from dataclasses import dataclass
from pathlib import Path

import numpy as np
import pytest
from bad_input import assert_one_error_line, listing
from typer.testing import CliRunner

from selfright import presets
from selfright.calibration import joint
from selfright.calibration.parameters import OBLIQUE_AXIS, PITCH_THEN_ROLL, ParameterSet
from selfright.calibration.robustness import ROBUSTNESS_STAGE
from selfright.calibration.search import convergence
from selfright.calibration.search_log import LOG_NAME, SearchLog
from selfright.calibration.structure_search import (
    StructureSearch,
    calibrate_structures,
    optuna_package,
    same_search_space,
    structure_robustness,
)
from selfright.cli.app import app
from selfright.errors import InputError
from selfright.experiments.runners import LocalRunner
from selfright.report.search_figure import structure_convergence_figure

pytest.importorskip("optuna")
ROOT = Path(__file__).resolve().parents[1]
OBLIQUE = str(ROOT / "examples" / "morphologies" / "robot-83g-oblique-axis.toml")
FRONT = str(ROOT / "examples" / "morphologies" / "robot-83g-front-halves.toml")
ROUNDED = str(ROOT / "examples" / "morphologies" / "robot-83g-oblique-rounded-front.toml")


@dataclass(frozen=True)
class _Scored:
    misfit: float


class _Bowl:
    """A cheap problem: the squared scaled distance of a structure's point to its own centre;
    counts the evaluations."""

    def __init__(self, name: str, parameters: ParameterSet, centre: float) -> None:
        self.base = presets.get("robot-83g").replace(name=name)
        self.parameters = parameters
        self.centre = centre
        self.calls = 0

    def evaluate(self, x):
        self.calls += 1
        return _Scored(float(np.sum((self.parameters.to_scaled(x) - self.centre) ** 2)))


def _bowls():
    # b and c share a parameter set, so their starting points are the same point
    return [
        _Bowl("a", PITCH_THEN_ROLL, 0.3),
        _Bowl("b", OBLIQUE_AXIS, 0.7),
        _Bowl("c", OBLIQUE_AXIS, 0.6),
    ]


def _search(budget, seed=2, **kw):
    return StructureSearch(budget, **kw).search_structures(_bowls(), seed=seed)


def test_each_structures_start_comes_first_and_the_same_seed_gives_the_same_trace():
    a, b = _search(30), _search(30)
    assert a.history == b.history and a.stopped == b.stopped == "budget"
    assert len(a.history) == 30 and a.labels == ("a", "b", "c")
    for k, problem in enumerate(_bowls()):
        ps = problem.parameters
        assert a.history[k].stage == k
        assert np.allclose(a.history[k].u, np.clip(ps.to_scaled(ps.start), 0.0, 1.0))
    other = _search(30, seed=3)
    assert other.history[:3] == a.history[:3] and other.history[3:] != a.history[3:]
    u = np.concatenate([c.u for c in a.history])
    assert np.all((u >= 0.0) & (u <= 1.0))


def test_a_killed_search_resumes_to_the_uninterrupted_trace(tmp_path):
    whole = _search(40)
    log = tmp_path / LOG_NAME
    first = _search(15, log=log)  # the kill: stopped after 15 evaluations
    assert first.history == whole.history[:15]
    lines = log.read_text().splitlines()
    assert len(lines) == 16  # the header and one line per evaluation
    log.write_text("\n".join(lines[:-2]) + "\n" + lines[-2][:25])  # and a write cut short
    bowls = _bowls()
    resumed = StructureSearch(40, log=log).search_structures(bowls, seed=2)
    assert resumed.history == whole.history
    assert sum(b.calls for b in bowls) == 40 - 13  # the 13 complete entries are read back
    assert len(log.read_text().splitlines()) == 41


def test_a_log_of_another_search_is_refused(tmp_path):
    log = tmp_path / LOG_NAME
    _search(4, log=log)
    with pytest.raises(InputError, match="log of another search"):
        _search(4, seed=5, log=log)
    with pytest.raises(InputError, match="log of another search"):
        StructureSearch(4, log=log).search_structures(_bowls()[:2], seed=2)


def test_the_time_budget_and_the_bookkeeping():
    trace = _search(50, time_budget=1e-9)
    assert trace.stopped == "time" and len(trace.history) == 1
    trace = _search(25)
    counts = [len(trace.of(k).history) for k in range(3)]
    assert sum(counts) == 25 and min(counts) >= 1
    k = trace.best_structure()
    best = min(trace.history, key=lambda c: c.criterion)
    assert best.stage == k and best in trace.of(k).history
    for s in range(3):  # each structure keeps its starting point's and its best evaluation
        own = trace.of(s)
        kept = [i for i, e in enumerate(own.evaluations) if e is not None]
        assert kept == sorted({0, own.best()})
    with pytest.raises(InputError, match="distinct names"):
        StructureSearch(3).search_structures([_bowls()[0], _bowls()[0]], seed=0)


def test_the_convergence_figure_draws_each_structure_and_the_best_overall():
    trace = _search(20)
    curve = convergence(trace.history)
    fig = structure_convergence_figure(curve, trace.labels)
    labels = [line.get_label() for line in fig.axes[0].get_lines()]
    assert "best overall" in labels and "a: best J" in labels
    overall = fig.axes[0].get_lines()[0]
    assert list(overall.get_ydata())[-1] == pytest.approx(curve.best_criterion[-1])


def test_a_tiny_joint_search_across_structures_through_the_pipeline(tmp_path):
    bases = [presets.get("robot-83g"), presets.read(OBLIQUE).morphology]
    problems = [
        joint.joint_problem(b, grid=joint.quick_grid(), check=False, runner=LocalRunner())
        for b in bases
    ]
    search = StructureSearch(3, log=tmp_path / LOG_NAME)
    found = calibrate_structures(problems, search, seed=0)
    assert len(found.trace.history) == 3 and found.result.stopped == "budget"
    rows = found.summary()
    assert [r["evaluations"] for r in rows] == [len(found.trace.of(k).history) for k in (0, 1)]
    assert [r["best"] for r in rows].count(True) == 1
    doc = found.to_dict()
    assert doc["structure"] == problems[found.best].parameters.name
    assert doc["structures"]["best"] == bases[found.best].name
    assert doc["search"]["settings"]["budget"] == 3
    assert doc["search"]["evaluations"] == rows[found.best]["evaluations"]
    again = calibrate_structures(problems, search, seed=0)  # all read back from the log
    assert again.trace.history == found.trace.history


def test_calibrate_search_optuna_writes_the_best_structure_and_resumes(tmp_path):
    out = tmp_path / "fit"
    args = ["calibrate", "--joint", "--quick", "--search", "optuna", "--budget", "3"]
    args += ["--structure", "robot-83g", "--structure", OBLIQUE, "--out", str(out), "--json"]
    args += ["--no-robustness"]  # the table's own test follows
    r = CliRunner().invoke(app, args)
    assert r.exit_code == 0, r.output
    doc = json.loads(r.stdout)
    summary = doc["structures"]["summary"]
    assert [s["structure"] for s in summary] == ["robot-83g", "robot-83g-oblique-axis"]
    assert sum(s["evaluations"] for s in summary) == 3
    assert (out / "convergence.png").stat().st_size > 0
    log = (out / LOG_NAME).read_text()
    assert len(log.splitlines()) == 4
    best = doc["structures"]["best"]
    assert (out / f"{best}.toml").exists() and (
        out / f"{best.replace('83g', '100g')}.toml"
    ).exists()
    r = CliRunner().invoke(app, args)  # a rerun reads every evaluation back
    assert r.exit_code == 0, r.output
    assert (out / LOG_NAME).read_text() == log
    assert json.loads(r.stdout)["structures"]["convergence"] == doc["structures"]["convergence"]


def test_the_best_structures_robustness_table_is_logged_resumed_and_passed_over(tmp_path):
    log = tmp_path / LOG_NAME
    bowls = _bowls()
    search = StructureSearch(12, log=log)
    trace = search.search_structures(bowls, seed=2)
    k = trace.best_structure()
    table = structure_robustness(trace, bowls, search=search, seed=2)
    d = len(bowls[k].parameters.parameters)
    assert len(table.rows) == d and bowls[k].calls == len(trace.of(k).history) + _points(table)
    assert [r.name for r in table.rows] == [p.name for p in bowls[k].parameters.parameters]
    assert table.misfit == min(c.misfit for c in trace.of(k).history)
    opened = SearchLog.open(log, search.header([(b.base.name, b.parameters) for b in bowls], 2))
    extra = [(c, s) for c, s in zip(opened.entries, opened.structures, strict=True) if c.stage < 0]
    assert len(extra) == _points(table) and opened.entries[:12] == list(trace.history)
    assert {c.stage for c, _ in extra} == {ROBUSTNESS_STAGE} and {s for _, s in extra} == {
        trace.labels[k]
    }
    again = _bowls()  # a rerun reads the table back: the same, nothing evaluated
    assert structure_robustness(trace, again, search=search, seed=2) == table
    assert sum(b.calls for b in again) == 0
    # the search's replay passes over the table's points: a longer search resumes as if
    # they were not there, to the uninterrupted trace
    longer, whole = _bowls(), _search(20)
    resumed = StructureSearch(20, log=log).search_structures(longer, seed=2)
    assert resumed.history == whole.history and sum(b.calls for b in longer) == 20 - 12


def test_the_robustness_table_is_the_same_under_the_same_seed(tmp_path):
    tables = []
    for name in ("one", "two"):
        bowls = _bowls()
        search = StructureSearch(10, log=tmp_path / name / LOG_NAME)
        trace = search.search_structures(bowls, seed=4)
        tables.append(structure_robustness(trace, bowls, search=search, seed=4))
    assert tables[0] == tables[1]
    bowls = _bowls()  # without a log, the same table too
    trace = StructureSearch(10).search_structures(bowls, seed=4)
    assert structure_robustness(trace, bowls, search=StructureSearch(10), seed=4) == tables[0]


def _points(table):
    return sum((r.below is not None) + (r.above is not None) for r in table.rows)


def test_another_structures_robustness_points_are_not_read_back(tmp_path):
    # b and c share a parameter set and a starting point, so their neighbours are one set of
    # points: b's misfits there are not c's
    bowls, other = _bowls(), _bowls()
    search = StructureSearch(3, log=tmp_path / LOG_NAME)  # the three starting points only
    trace = search.search_structures(bowls, seed=0)
    of_b = structure_robustness(trace, bowls, search=search, seed=0, structure=1)
    of_c = structure_robustness(trace, other, search=search, seed=0, structure=2)
    assert [r.value for r in of_b.rows] == [r.value for r in of_c.rows]
    assert other[2].calls == _points(of_c) > 0 and of_b.rows != of_c.rows


def test_calibrate_search_optuna_adds_the_robustness_table_to_a_finished_search(tmp_path):
    # a log written without the table (as by a search that predates it), then the same
    # command with it: every search evaluation is read back, only the neighbours evaluated
    out = tmp_path / "fit"
    args = ["calibrate", "--joint", "--quick", "--search", "optuna", "--budget", "2"]
    args += ["--structure", "robot-83g", "--structure", OBLIQUE, "--out", str(out), "--json"]
    r = CliRunner().invoke(app, [*args, "--no-robustness"])
    assert r.exit_code == 0, r.output
    assert "robustness" not in json.loads(r.stdout)
    before = (out / LOG_NAME).read_text().splitlines()
    assert len(before) == 3
    for line in before[1:]:  # the search's lines as they were before the table
        assert set(json.loads(line)) == {"stage", "u", "x", "misfit", "criterion"}
    r = CliRunner().invoke(app, args)
    assert r.exit_code == 0, r.output
    doc = json.loads(r.stdout)
    table = doc["robustness"]
    after = (out / LOG_NAME).read_text().splitlines()
    assert after[:3] == before  # the header as it was, no search evaluation repeated
    added = [json.loads(line) for line in after[3:]]
    n = sum(
        (row["misfit_below"] is not None) + (row["misfit_above"] is not None)
        for row in table["rows"]
    )
    assert len(added) == n > 0
    assert {e["stage"] for e in added} == {ROBUSTNESS_STAGE}
    assert {e["structure"] for e in added} == {doc["structures"]["best"]}
    (best,) = [row for row in doc["structures"]["summary"] if row["best"]]
    assert table["step_scaled"] == 0.05 and table["misfit"] == best["best_misfit"]
    r = CliRunner().invoke(app, args[:-1])  # once more: all read back, the same table printed
    assert r.exit_code == 0, r.output
    assert (out / LOG_NAME).read_text().splitlines() == after
    assert json.loads((out / "calibration.json").read_text())["robustness"] == table
    assert "robustness: misfit" in r.stdout


def test_robots_that_differ_only_in_fitted_fields_are_one_structure():
    oblique, front, rounded = (presets.read(f).morphology for f in (OBLIQUE, FRONT, ROUNDED))
    assert same_search_space(oblique, front)  # the hinge's axis and pivot are both fitted
    assert not same_search_space(oblique, rounded)  # another parameter set
    assert not same_search_space(presets.get("robot-83g"), presets.get("robot-100g"))


@pytest.mark.parametrize(
    ("extra", "fragment"),
    [
        (
            ["--joint", "--search", "optuna", "--structure", OBLIQUE, "--structure", FRONT],
            "are one structure to the search",
        ),
        (["--search", "optuna", "--structure", "robot-83g"], "--search optuna needs --joint"),
        (["--joint", "--search", "optuna"], "--search optuna needs --structure"),
        (["--joint", "--structure", "robot-83g"], "--structure needs --search optuna"),
        (
            ["--joint", "--search", "optuna", "--structure", OBLIQUE, "--structure", OBLIQUE],
            f"--structure {OBLIQUE} is given twice",
        ),
        (
            ["--joint", "--search", "optuna", "--structure", "robot-83g", "--budget", "0"],
            "--budget must be an integer >= 1",
        ),
        (
            ["--joint", "--search", "optuna", "--structure", "robot-83g"]
            + ["--time-budget-min", "0"],
            "--time-budget-min must be > 0",
        ),
        (
            ["--joint", "--search", "optuna", "--structure", "robot-83g", "--population", "6"],
            "--population needs --search cmaes",
        ),
        (
            ["--joint", "--search", "optuna", "--structure", "robot-83g", "--sigma", "0.1"],
            "--sigma needs --search cmaes, not optuna",
        ),
        (
            ["--joint", "--search", "optuna", "--structure", "robot-83g", "--start-from-base"],
            "--start-from-base needs --search cmaes, not optuna",
        ),
        (["--no-robustness"], "--no-robustness needs --search cmaes or optuna"),
        (
            ["--joint", "--search", "optuna", "--structure", "robot-83g", "--preset", "robot-83g"],
            "not --preset or --morphology",
        ),
        (
            ["--joint", "--search", "optuna", "--structure", "no-such-robot.toml"],
            "no-such-robot.toml",
        ),
    ],
)
def test_bad_structure_search_flags_are_one_line_exit_2_and_no_file(
    tmp_path, monkeypatch, extra, fragment
):
    monkeypatch.chdir(tmp_path)
    r = CliRunner().invoke(app, ["calibrate", "--quick", "--out", "cal", *extra])
    assert_one_error_line(r.exit_code, r.stderr, fragment)
    assert listing(tmp_path) == []


def test_a_missing_optuna_is_one_line_naming_the_extra(tmp_path, monkeypatch):
    monkeypatch.setitem(sys.modules, "optuna", None)
    with pytest.raises(InputError, match=r"the 'search' extra: pip install 'selfright\[search\]'"):
        optuna_package()
    monkeypatch.chdir(tmp_path)
    args = ["calibrate", "--joint", "--quick", "--search", "optuna", "--structure", "robot-83g"]
    r = CliRunner().invoke(app, [*args, "--out", "cal"])
    assert_one_error_line(r.exit_code, r.stderr, "the 'search' extra")
    assert listing(tmp_path) == []
