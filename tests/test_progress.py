"""Progress bars (docs/cli.md): labelled times, counts in the work's unit, named steps, and
quiet off a terminal, under --json and in CI."""

from __future__ import annotations

import io
import os
import subprocess
import sys

from rich.console import Console
from rich.progress import Progress
from typer.testing import CliRunner

from selfright import progress
from selfright.cli.app import app


def _render(columns, description="sweep symmetric robot-83g", total=175, done=96) -> str:
    out = io.StringIO()
    console = Console(file=out, force_terminal=True, width=140, color_system=None)
    with Progress(*columns, console=console, auto_refresh=False) as bar:
        task = bar.add_task(description, total=total)
        bar.advance(task, done)
        bar.refresh()
    return out.getvalue()


def test_the_bar_names_its_unit_and_both_times():
    text = _render(progress._columns("trials", show_left=True))
    assert "96/175 trials" in text
    assert "elapsed 0:00:0" in text and " left " in text
    assert text.index("elapsed") < text.index("left")


def test_named_steps_show_no_time_left():
    text = _render(progress._columns("steps", show_left=False), "reproduce: planar (1/6)", 6, 0)
    assert "reproduce: planar (1/6)" in text and "0/6 steps" in text and "left" not in text


def test_bars_are_quiet_off_a_terminal_and_in_ci(monkeypatch):
    items = [1, 2, 3]
    assert list(progress.track(items, "x", unit="trials", weight=lambda i: i)) == items
    assert list(progress.steps([("a", 1), ("b", 2)], "x")) == [("a", 1), ("b", 2)]
    monkeypatch.setenv("CI", "true")
    monkeypatch.setattr(sys.stderr, "isatty", lambda: True, raising=False)
    assert not progress.enabled_on_terminal(True)
    monkeypatch.delenv("CI")
    assert progress.enabled_on_terminal(True) and not progress.enabled_on_terminal(False)


def test_help_shows_no_bool_type_on_plain_flags():
    runner = CliRunner()
    for command in ([], ["sweep"], ["design"], ["statics"], ["reproduce"]):
        res = runner.invoke(app, [*command, "--help"], env={"COLUMNS": "100"})
        assert res.exit_code == 0
        assert "<bool>" not in res.stdout, command
    res = runner.invoke(app, ["statics", "--help"], env={"COLUMNS": "100"})
    assert "<float>" in res.stdout  # options that take a value keep their type


def test_simulate_help_says_when_omega_is_required():
    res = CliRunner().invoke(app, ["simulate", "--help"], env={"COLUMNS": "200"})
    text = " ".join(res.stdout.replace("│", " ").split())
    assert "required with --theta-wing-deg" in text and "125 if not given" in text


def test_presets_table_keeps_every_name_at_80_columns():
    env = {**os.environ, "COLUMNS": "80"}
    out = subprocess.run(
        [sys.executable, "-m", "selfright", "presets"], capture_output=True, text=True, env=env
    ).stdout
    assert max(len(line) for line in out.splitlines()) <= 80
    for name in ("robot-83g", "robot-100g", "study-planar-robot", "cockroach"):
        assert name in out
    assert "…" not in out


def test_statics_window_defaults_to_the_joint_limit():
    import json

    from selfright import presets
    from selfright.models import planar

    runner = CliRunner()
    m = presets.get("cockroach")  # a 90 deg joint
    doc = json.loads(runner.invoke(app, ["statics", "--preset", "cockroach", "--json"]).stdout)
    assert doc["dz_min_m"] == planar.analyse(m, dz_limit=m.theta_wing_max).dz_min
    text = runner.invoke(app, ["statics", "--preset", "cockroach"]).stdout
    assert "0 to 90 deg" in text
    study = runner.invoke(app, ["statics", "--preset", "cockroach", "--dz-limit-deg", "75"])
    assert "0 to 75 deg" in study.stdout
