"""The report's steps on a pool of processes (docs/reproducing.md): the groups and their order,
the same values in the same order on a pool as in turn, and the table of the steps' times at
the end of the report (stubbed steps; the real ones are the slow test of test_report.py)."""

from __future__ import annotations

import os
import re
from pathlib import Path

import pytest

from selfright.report import reproduce as rep
from selfright.report import step_pool
from selfright.report.document import Headline, ReportFigure, Section
from selfright.report.step_pool import StepTime


def test_groups_keep_a_reusing_step_behind_its_source_and_start_the_costliest():
    cost = {"a": 1.0, "b": 5.0, "c": 2.0, "d": 4.5}.__getitem__
    groups = step_pool.job_groups(["a", "b", "c", "d"], {"c": "a", "d": "missing"}, cost)
    assert groups == [["b"], ["d"], ["a", "c"]]
    # a chain stays in one process, in the report's order
    assert step_pool.job_groups(["a", "b", "c"], {"b": "a", "c": "b"}, cost) == [["a", "b", "c"]]


def _jobs() -> list[tuple[str, step_pool.Job[tuple[str, int]]]]:
    return [(name, lambda name=name: (name, os.getpid())) for name in ("x", "y", "z")]


@pytest.mark.skipif(not step_pool.can_fork(), reason="no fork on this platform")
def test_a_pool_gives_the_values_in_the_jobs_order_with_their_processes():
    done = step_pool.run_jobs(_jobs(), workers=2, after={"z": "x"}, cost=lambda n: 1.0)
    assert [value[0] for value, _ in done] == ["x", "y", "z"]
    assert [t.name for _, t in done] == ["x", "y", "z"]
    pids = {value[1] for value, _ in done}
    assert os.getpid() not in pids and 1 <= len(pids) <= 2  # a free process takes the next
    by_name = {t.name: t for _, t in done}
    assert by_name["x"].process == by_name["z"].process
    assert {t.process for _, t in done} == set(range(1, len(pids) + 1))
    assert all(t.wall >= 0.0 and t.cpu >= 0.0 for _, t in done)


def test_one_worker_runs_every_job_here_in_turn():
    done = step_pool.run_jobs(_jobs(), workers=1)
    assert [value for value, _ in done] == [(n, os.getpid()) for n in ("x", "y", "z")]
    assert {t.process for _, t in done} == {0}


def test_an_error_in_a_pooled_job_reaches_the_caller():
    def fails() -> int:
        raise ValueError("no such cell")

    with pytest.raises(ValueError, match="no such cell"):
        step_pool.run_jobs([("a", lambda: 1), ("b", fails)], workers=2)


def test_timing_table_lists_each_step_then_the_whole_run():
    times = [StepTime("planar", 1.23, 1.0, 1), StepTime("leg robot", 10.0, 19.5, 2)]
    lines = step_pool.timing_table(times, 12.34, 2).splitlines()
    assert lines[:4] == [
        "| step | wall (s) | CPU (s) | process |",
        "|---|---|---|---|",
        "| planar | 1.2 | 1.0 | 1 |",
        "| leg robot | 10.0 | 19.5 | 2 |",
    ]
    assert lines[5].startswith("The whole run took 12.3 s of wall-clock time on 2 processes")
    assert "20.5 s of CPU time in its steps" in lines[5]


def _stub_step(name: str):
    def step(folder: Path, quick: bool) -> Section:
        (folder / f"{name}.png").write_bytes(b"\x89PNG\r\n\x1a\n")
        figure = ReportFigure(f"{name}.png", f"{name} figure")
        return Section(name.title(), f"Text of {name}.", (figure,), (Headline(name, "1", "c"),))

    return step


@pytest.mark.parametrize("workers", [1, 2])
def test_reproduce_ends_with_the_time_of_every_step(tmp_path, monkeypatch, workers):
    steps = tuple((name, _stub_step(name)) for name in ("one", "two", "terrain"))
    monkeypatch.setattr(rep, "STEPS", steps)
    result = rep.reproduce(tmp_path / "r", quick=True, progress=False, workers=workers)
    md = (tmp_path / "r" / "report.md").read_text()
    body, timing = md.split("\n## Time taken\n")
    assert body.index("## One") < body.index("## Two") < body.index("## Terrain")
    rows = [line for line in timing.splitlines() if re.match(r"\| (one|two|terrain) \|", line)]
    assert [row.split(" | ")[0] for row in rows] == ["| one", "| two", "| terrain"]
    assert (
        "The whole run took" in timing and "Time taken" in (tmp_path / "r/report.html").read_text()
    )
    timings = result["timings"]
    assert isinstance(timings, dict) and timings["workers"] == workers
    assert [s["step"] for s in timings["steps"]] == ["one", "two", "terrain"]
    assert result["figures"] == ["one.png", "two.png", "terrain.png"]
    assert [h["quantity"] for h in result["headlines"]] == ["one", "two", "terrain"]
