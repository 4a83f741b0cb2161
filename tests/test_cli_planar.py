"""The ``statics`` and ``statics-map`` commands (docs/planar.md, docs/inputs.md): JSON, plots, bad input."""

from __future__ import annotations

import json
import math
import subprocess
import sys

import numpy as np
import pytest
from typer.testing import CliRunner

from selfright import presets
from selfright.cli.app import app
from selfright.geometry.morphology import write_toml
from selfright.models import planar

runner = CliRunner()
DEG = math.pi / 180.0
STATICS_KEYS = {
    "preset",
    "eps",
    "mu",
    "theta_req_deg",
    "dz_min_m",
    "dz_shell_m",
    "dz_min_over_L",
    "dz_shell_over_L",
}
FAST = ["--step-deg", "2", "--n-arc", "40"]


def run_json(args: list[str]) -> object:
    res = runner.invoke(app, args)
    assert res.exit_code == 0, res.stderr
    return json.loads(res.stdout)  # the whole of stdout is one JSON document


def test_statics_json_has_exactly_the_keys_and_the_library_values():
    doc = run_json(["statics", "--preset", "study-planar-robot", "--json"])
    assert set(doc) == STATICS_KEYS
    m = presets.get("study-planar-robot")
    res = planar.analyse(m, dz_limit=m.theta_wing_max)  # the CLI's window: the joint limit
    assert doc["preset"] == "study-planar-robot"
    assert (doc["eps"], doc["mu"]) == (0.17, 0.2)
    assert doc["theta_req_deg"] == pytest.approx(math.degrees(res.theta_req), abs=1e-9)
    assert doc["dz_min_m"] == pytest.approx(res.dz_min, abs=1e-15)
    assert doc["dz_shell_m"] == pytest.approx(res.dz_shell, abs=1e-15)
    assert doc["dz_min_over_L"] == pytest.approx(res.dz_min / 0.18)
    assert doc["dz_shell_over_L"] == pytest.approx(res.dz_shell / 0.18)


def test_statics_overrides_and_null_theta_req():
    doc = run_json(
        [
            "statics",
            "--preset",
            "study-planar-robot",
            "--eps",
            "0.1",
            "--mu",
            "0.5",
            "--json",
            *FAST,
        ]
    )
    m = presets.get("study-planar-robot").replace(eps=0.1, mu=0.5)
    res = planar.analyse(m, n_arc=40, step=2 * DEG)
    assert (doc["eps"], doc["mu"]) == (0.1, 0.5)
    assert res.theta_req is None and doc["theta_req_deg"] is None  # never rights up to 180
    assert doc["dz_shell_m"] == pytest.approx(res.dz_shell, abs=1e-15)


def test_statics_reads_a_morphology_file(tmp_path):
    path = tmp_path / "robot.toml"
    write_toml(presets.get("robot-100g"), path)
    a = run_json(["statics", "--morphology", str(path), "--json", *FAST])
    b = run_json(["statics", "--preset", "robot-100g", "--json", *FAST])
    assert a == b


def test_statics_writes_its_plots(tmp_path):
    out = tmp_path / "plots"
    res = runner.invoke(app, ["statics", "--preset", "cockroach", "--plot-dir", str(out), *FAST])
    assert res.exit_code == 0, res.stderr
    assert "theta_req" in res.stdout
    names = sorted(p.name for p in out.iterdir())
    assert names == [
        "cockroach_com_heights.png",
        "cockroach_side_view.png",
        "cockroach_stable_states.png",
    ]
    assert all((out / n).read_bytes()[:8] == b"\x89PNG\r\n\x1a\n" for n in names)


def test_statics_map_json_and_plot(tmp_path):
    out = tmp_path / "plots"
    rows = run_json(
        [
            "statics-map",
            "--eps-min",
            "0.1",
            "--eps-max",
            "0.2",
            "--eps-step",
            "0.05",
            "--mu",
            "0.1,0.5",
            "--json",
            "--plot-dir",
            str(out),
            *FAST,
        ]
    )
    assert [(r["eps"], r["mu"]) for r in rows] == [
        (0.1, 0.1),
        (0.1, 0.5),
        (0.15, 0.1),
        (0.15, 0.5),
        (0.2, 0.1),
        (0.2, 0.5),
    ]
    assert all(set(r) == {"eps", "mu", "theta_req_deg", "dz_min_m", "dz_shell_m"} for r in rows)
    m = presets.get("study-planar-robot")  # the CLI's dz_min window: its joint limit
    fig9 = planar.morphology_map(
        m,
        eps_values=[0.1, 0.15, 0.2],
        mu_values=[0.1, 0.5],
        n_arc=40,
        step=2 * DEG,
        dz_limit=m.theta_wing_max,
    )
    got = np.array([np.nan if r["theta_req_deg"] is None else r["theta_req_deg"] for r in rows])
    np.testing.assert_allclose(got, np.degrees(fig9.theta_req).ravel(), atol=1e-9)
    np.testing.assert_allclose([r["dz_min_m"] for r in rows], fig9.dz_min.ravel(), atol=1e-15)
    assert [p.name for p in out.iterdir()] == ["study-planar-robot_fig9_map.png"]


def test_statics_map_default_grid_has_29_eps_and_6_mu():
    rows = run_json(["statics-map", "--json", "--step-deg", "10", "--n-arc", "12"])
    assert len(rows) == 29 * 6
    assert sorted({r["mu"] for r in rows}) == [0.05, 0.1, 0.2, 0.3, 0.4, 0.5]
    assert min(r["eps"] for r in rows) == 0.02 and max(r["eps"] for r in rows) == 0.3


def test_python_dash_m_statics():
    proc = subprocess.run(
        [sys.executable, "-m", "selfright", "statics", "--preset", "robot-83g", "--json", *FAST],
        capture_output=True,
        text=True,
        check=False,
    )
    assert proc.returncode == 0, proc.stderr
    doc = json.loads(proc.stdout)
    assert set(doc) == STATICS_KEYS and doc["preset"] == "robot-83g"


def test_python_dash_m_bad_input_exits_2_without_traceback():
    proc = subprocess.run(
        [sys.executable, "-m", "selfright", "statics-map", "--eps-step", "0", "--json"],
        capture_output=True,
        text=True,
        check=False,
    )
    assert proc.returncode == 2
    assert proc.stdout == ""
    assert proc.stderr.strip().startswith("error: --eps-step")
    assert "Traceback" not in proc.stderr and proc.stderr.strip().count("\n") == 0


STATICS_BAD = [
    (["--preset", "nope"], "unknown preset 'nope'"),
    ([], "--preset or --morphology is required"),
    (["--preset", "cockroach", "--morphology", "x.toml"], "not both"),
    (["--morphology", "missing.toml"], "does not exist"),
    (["--preset", "cockroach", "--eps", "0"], "--eps must be in (0, 2]"),
    (["--preset", "cockroach", "--eps", "-0.1"], "--eps must be in (0, 2]"),
    (["--preset", "cockroach", "--eps", "nan"], "--eps must be a finite number"),
    (["--preset", "cockroach", "--mu", "1"], "--mu must be in [0, 1)"),
    (["--preset", "cockroach", "--mu", "-0.2"], "--mu must be in [0, 1)"),
    (["--preset", "cockroach", "--mu", "inf"], "--mu must be a finite number"),
    (["--preset", "cockroach", "--mu", "abc"], "--mu"),
    (["--preset", "cockroach", "--n-arc", "2"], "--n-arc must be an integer in [3, 100000]"),
    (["--preset", "cockroach", "--n-arc", "x"], "--n-arc"),
    (["--preset", "cockroach", "--step-deg", "0"], "--step-deg must be in (0, 180]"),
    (["--preset", "cockroach", "--step-deg", "nan"], "--step-deg"),
    (["--preset", "cockroach", "--dz-limit-deg", "200"], "--dz-limit-deg must be in [0, 180]"),
    (["--preset", "cockroach", "--dz-limit-deg", "-1"], "--dz-limit-deg must be in [0, 180]"),
]
SWEEP_BAD = [
    (["--preset", "nope"], "unknown preset 'nope'"),
    (["--eps-min", "0"], "--eps-min must be in (0, 2]"),
    (["--eps-min", "nan"], "--eps-min must be a finite number"),
    (["--eps-max", "inf"], "--eps-max must be a finite number"),
    (["--eps-min", "0.3", "--eps-max", "0.2"], "--eps-max must be >= --eps-min"),
    (["--eps-step", "0"], "--eps-step must be > 0"),
    (["--eps-step", "-0.01"], "--eps-step must be > 0"),
    (["--eps-step", "1e-9"], "eps grid must have at most 10000 values"),
    (["--mu", ""], "--mu must be comma-separated numbers"),
    (["--mu", "a,b"], "--mu must be comma-separated numbers"),
    (["--mu", "0.1,,0.2"], "--mu must be comma-separated numbers"),
    (["--mu", "0.1,1.5"], "--mu must be in [0, 1), got 1.5"),
    (["--mu", "0.1,nan"], "--mu must be a finite number"),
    (["--mu", "0.1,0.1"], "mu values must be distinct"),
    (["--n-arc", "0"], "--n-arc"),
    (["--step-deg", "-2"], "--step-deg must be in (0, 180]"),
    (["--dz-limit-deg", "nan"], "--dz-limit-deg"),
]


@pytest.mark.parametrize(
    "command, args, message",
    [("statics", a, m) for a, m in STATICS_BAD] + [("statics-map", a, m) for a, m in SWEEP_BAD],
)
def test_bad_input_exits_2_with_one_line_and_no_files(tmp_path, command, args, message):
    out = tmp_path / "plots"
    res = runner.invoke(app, [command, *args, "--plot-dir", str(out), "--json"])
    assert res.exit_code == 2, res.stdout
    assert res.stdout == ""
    err = res.stderr.strip()
    assert err.startswith("error: ") and err.count("\n") == 0
    assert message in err
    assert "Traceback" not in err
    assert not out.exists() or list(out.iterdir()) == []


def test_plot_dir_that_is_a_file_is_refused(tmp_path):
    target = tmp_path / "plots"
    target.write_text("not a folder")
    for command in (["statics", "--preset", "cockroach"], ["statics-map"]):
        res = runner.invoke(app, [*command, "--plot-dir", str(target), *FAST])
        assert res.exit_code == 2
        assert "--plot-dir must be a folder" in res.stderr
    assert target.read_text() == "not a folder"
    assert [p.name for p in tmp_path.iterdir()] == ["plots"]
