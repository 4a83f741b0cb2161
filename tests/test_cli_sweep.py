"""``selfright sweep`` (docs/protocols.md, docs/inputs.md): JSON summary, bad input, and resume after SIGKILL."""

from __future__ import annotations

import json
import os
import signal
import subprocess
import sys
import time
from dataclasses import fields

import pyarrow.parquet as pq
import pytest
from bad_input import listing
from typer.testing import CliRunner

from selfright.cli.app import app
from selfright.trials.spec import Variation

runner = CliRunner()

SMALL = ["--theta-deg", "40,70", "--omega-deg-s", "125", "--trials", "2", "--hold-s", "0.3"]


def test_sweep_json_prints_the_summary_it_writes(tmp_path):
    out = tmp_path / "s"
    res = runner.invoke(
        app,
        [
            "sweep",
            "symmetric",
            "--preset",
            "robot-83g",
            *SMALL,
            "--workers",
            "2",
            "--out",
            str(out),
            "--json",
        ],
    )
    assert res.exit_code == 0, res.stderr
    doc = json.loads(res.stdout)
    run = doc.pop("run")
    assert (run["n_computed"], run["n_reused"]) == (4, 0)
    assert doc == json.loads((out / "summary.json").read_text())
    assert [(c["theta_wing_deg"], c["omega_wing_deg_s"]) for c in doc["cells"]] == [
        (40.0, 125.0),
        (70.0, 125.0),
    ]
    assert all(c["n_trials"] == 2 for c in doc["cells"])
    table = pq.read_table(out / "trials.parquet")
    assert table.num_rows == 4
    assert set(table.column("theta_left_deg").to_pylist()) == {40.0, 70.0}
    # A finished sweep run again reuses everything.
    res = runner.invoke(app, ["sweep", "symmetric", *SMALL, "--out", str(out), "--json"])
    again = json.loads(res.stdout)
    assert (again.pop("run")["n_computed"], again) == (0, doc)


def test_sweep_without_json_reports_the_files(tmp_path):
    res = runner.invoke(
        app,
        [
            "sweep",
            "asymmetric",
            "--theta-deg",
            "30,60",
            "--trials",
            "1",
            "--hold-s",
            "0.3",
            "--no-variation",
            "--out",
            str(tmp_path / "a"),
        ],
    )
    assert res.exit_code == 0, res.stderr
    assert "trials.parquet" in res.stdout and "4 trials run" in res.stdout
    summary = json.loads((tmp_path / "a" / "summary.json").read_text())
    assert summary["preset"] == "robot-100g"
    assert [(c["theta_left_deg"], c["theta_right_deg"]) for c in summary["cells"]] == [
        (30.0, 30.0),
        (30.0, 60.0),
        (60.0, 30.0),
        (60.0, 60.0),
    ]


@pytest.mark.parametrize(
    "args, expected",
    [
        (["flip"], "unknown experiment 'flip'"),
        (["symmetric", "--trials", "0"], "--trials must be an integer >= 1"),
        (["symmetric", "--trials", "many"], "--trials"),
        (["symmetric", "--workers", "0"], "--workers must be an integer in [1, 256]"),
        (["symmetric", "--seed", "-1"], "--seed must be an integer >= 0"),
        (["symmetric", "--hold-s", "0"], "--hold-s must be in (0, 60] s"),
        (["symmetric", "--preset", "nope"], "unknown preset 'nope'"),
        (["symmetric", "--scheduler", "localhost:8786"], "scheduler must be an address tcp://"),
        (["symmetric", "--scheduler", "tcp://a:1", "--dask-local", "2"], "not both"),
        (["symmetric", "--workers", "2", "--dask-local", "2"], "--workers sets the local runner"),
        (["symmetric", "--dask-local", "0"], "--dask-local must be an integer in [1, 256]"),
        (["symmetric", "--theta-deg", ""], "--theta-deg grid must not be empty"),
        (["symmetric", "--theta-deg", "40,,50"], "--theta-deg must be comma-separated numbers"),
        (["symmetric", "--theta-deg", "forty"], "--theta-deg must be comma-separated numbers"),
        (["symmetric", "--theta-deg", "40,80"], "--theta-deg grid values must be in (0, 75] deg"),
        (["symmetric", "--theta-deg", "50,50"], "--theta-deg grid values must be distinct"),
        (["symmetric", "--theta-deg", "nan"], "--theta-deg grid values must be finite"),
        (["symmetric", "--omega-deg-s", "25,0"], "--omega-deg-s grid values must be in (0, 5000]"),
        (["asymmetric", "--omega-deg-s", "25"], "--omega-deg-s applies to the symmetric"),
        (["symmetric", "--variation", "pitch=0.01"], "unknown key 'pitch'"),
        (["symmetric", "--variation", "pitch_rad"], "--variation must be KEY=VALUE"),
        (["symmetric", "--variation", "pitch_rad=x"], "--variation must be KEY=VALUE"),
        (["symmetric", "--variation", "pitch_rad=0.5"], "variation pitch must be in [0, 0.17"),
        (["symmetric", "--variation", "delay_s=-1"], "variation delay must be in [0, 0.5] s"),
        (
            ["symmetric", "--variation", "roll_rad=0", "--variation", "roll_rad=0.01"],
            "--variation sets roll_rad twice",
        ),
    ],
)
def test_bad_input_exits_2_with_one_line_and_no_files(tmp_path, args, expected):
    out = tmp_path / "s"
    res = runner.invoke(app, ["sweep", *args, "--out", str(out)])
    assert res.exit_code == 2
    assert res.stderr.startswith("error: ") and res.stderr.strip().count("\n") == 0
    assert expected in res.stderr
    assert "Traceback" not in res.stderr
    assert list(tmp_path.iterdir()) == []


def test_variation_flag_sets_one_source_on_top_of_no_variation(tmp_path):
    """``--no-variation --variation pitch_rad=V`` varies the start pitch alone: the stored
    configuration says so, the trials differ, and the sweep is the same when run again."""
    args = ["sweep", "asymmetric", "--preset", "robot-100g", "--theta-deg", "45", "--trials", "2"]
    args += ["--hold-s", "0.3", "--no-variation"]
    tables = []
    for name in ("a", "b"):
        out = tmp_path / name
        res = runner.invoke(app, [*args, "--variation", "pitch_rad=0.05", "--out", str(out)])
        assert res.exit_code == 0, res.stderr
        tables.append(pq.read_table(out / "trials.parquet"))
    doc = json.loads((tmp_path / "a" / "config.json").read_text())["config"]["variation"]
    assert doc == {f.name: 0.0 for f in fields(Variation)} | {"pitch": 0.05}
    assert tables[0].equals(tables[1])
    assert len(set(tables[0].column("theta_body_start_deg").to_pylist())) == 2


def test_unreachable_scheduler_exits_2_quickly(tmp_path):
    t0 = time.perf_counter()
    res = runner.invoke(
        app,
        [
            "sweep",
            "symmetric",
            *SMALL,
            "--scheduler",
            "tcp://127.0.0.1:1",
            "--out",
            str(tmp_path / "s"),
        ],
    )
    assert res.exit_code == 2
    assert "scheduler tcp://127.0.0.1:1 is unreachable" in res.stderr
    assert res.stderr.strip().count("\n") == 0
    assert time.perf_counter() - t0 < 15.0
    assert list(tmp_path.iterdir()) == []


def test_out_that_is_a_file_or_another_sweep_is_refused(tmp_path):
    f = tmp_path / "file.txt"
    f.write_text("keep me")
    res = runner.invoke(app, ["sweep", "symmetric", *SMALL, "--out", str(f)])
    assert res.exit_code == 2 and "is an existing file" in res.stderr
    assert f.read_text() == "keep me"
    out = tmp_path / "s"
    assert runner.invoke(app, ["sweep", "symmetric", *SMALL, "--out", str(out)]).exit_code == 0
    before = {p: p.stat().st_mtime_ns for p in out.rglob("*")}
    res = runner.invoke(app, ["sweep", "symmetric", *SMALL, "--seed", "5", "--out", str(out)])
    assert res.exit_code == 2
    assert "different sweep configuration (differs in: root_seed)" in res.stderr
    assert res.stderr.strip().count("\n") == 0
    res = runner.invoke(
        app, ["sweep", "symmetric", *SMALL, "--preset", "robot-100g", "--out", str(out)]
    )
    assert res.exit_code == 2 and "model_hash" in res.stderr and "morphology" in res.stderr
    assert {p: p.stat().st_mtime_ns for p in out.rglob("*")} == before


def test_resume_after_sigkill_finishes_without_recomputing(tmp_path):
    # 16 trials on one thread, 8 per batch: two part files, about a second apart.
    grid = [
        "--theta-deg",
        "40,50,60,70",
        "--omega-deg-s",
        "125",
        "--trials",
        "4",
        "--hold-s",
        "0.3",
    ]
    killed = tmp_path / "killed"
    cmd = [
        sys.executable,
        "-m",
        "selfright",
        "sweep",
        "symmetric",
        *grid,
        "--workers",
        "1",
        "--out",
        str(killed),
    ]
    proc = subprocess.Popen(cmd, stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL)
    try:
        deadline = time.monotonic() + 120.0
        while not list((killed / "parts").glob("part-*.parquet")):
            assert proc.poll() is None, "the sweep ended before it could be killed"
            assert time.monotonic() < deadline
            time.sleep(0.01)
        os.kill(proc.pid, signal.SIGKILL)
    finally:
        proc.wait()
    assert proc.returncode == -signal.SIGKILL
    assert not (killed / "trials.parquet").exists()
    parts = sorted((killed / "parts").glob("part-*.parquet"))
    done = sum(pq.read_table(p).num_rows for p in parts)
    assert done == 8

    rerun = subprocess.run([*cmd, "--json"], capture_output=True, text=True, check=False)
    assert rerun.returncode == 0, rerun.stderr
    run = json.loads(rerun.stdout)["run"]
    assert (run["n_reused"], run["n_computed"]) == (8, 8)

    fresh = tmp_path / "fresh"
    res = runner.invoke(app, ["sweep", "symmetric", *grid, "--workers", "2", "--out", str(fresh)])
    assert res.exit_code == 0, res.stderr
    a, b = pq.read_table(killed / "trials.parquet"), pq.read_table(fresh / "trials.parquet")
    assert a.num_rows == 16 and len(set(a.column("trial_key").to_pylist())) == 16
    assert a.equals(b)
    assert (killed / "summary.json").read_text() == (fresh / "summary.json").read_text()
    assert listing(killed) == listing(fresh)
