"""``selfright analyze``: tracked-trial analysis at the command line (docs/trials.md, docs/inputs.md)."""

from __future__ import annotations

import json
import math
import subprocess
import sys

import numpy as np
import pytest
from scipy.spatial.transform import Rotation
from typer.testing import CliRunner

from selfright.cli.app import app
from selfright.trials.analysis import JSON_KEYS, PoseSeries, analyse
from selfright.trials.tracking import virtual_markers, write_marker_definition, write_xyzpts

runner = CliRunner()
MARKERS = {
    "pt1": [0.0, 0.02, 0.025],
    "pt2": [0.0, -0.02, 0.025],
    "pt3": [-0.08, 0.02, 0.025],
    "pt4": [-0.08, -0.02, 0.0],
}


def righting(fps: float = 100.0) -> PoseSeries:
    """Upside down at rest, then a pitch over the head with a 30 deg yaw, from t = 0.4 s."""
    t = np.arange(201) / fps
    s = np.clip((t - 0.4) / 1.0, 0.0, 1.0)
    rot = (
        Rotation.from_euler("z", 30.0 * np.clip(2 * s, 0, 1)[:, None], degrees=True)
        * Rotation.from_euler("x", 180, degrees=True)
        * Rotation.from_rotvec(np.outer(-math.pi * s, [0.0, 1.0, 0.0]))
    )
    return PoseSeries(
        t=t,
        position=np.zeros((len(t), 3)),
        quat=rot.as_quat(scalar_first=True),
        t_open_start=0.1,
        t_open_end=0.6,
    )


@pytest.fixture
def trial_files(tmp_path):
    series = righting()
    world = virtual_markers(series, MARKERS)
    world[50, :2] = np.nan  # one unfittable frame
    csv = write_xyzpts(tmp_path / "trial.csv", world, list(MARKERS))
    definition = write_marker_definition(tmp_path / "trial.markers.json", MARKERS)
    return series, csv, definition


def test_json_output_has_exactly_the_metric_keys_and_the_library_values(trial_files):
    series, csv, definition = trial_files
    res = runner.invoke(
        app,
        [
            "analyze",
            "--markers",
            str(csv),
            "--marker-def",
            str(definition),
            "--fps",
            "100",
            "--t-open-start-s",
            "0.1",
            "--json",
        ],
    )
    assert res.exit_code == 0, res.stderr
    doc = json.loads(res.stdout)
    assert list(doc)[: len(JSON_KEYS)] == list(JSON_KEYS)
    # Then every number of the plain output: the rigid fit's frames and its RMS residual.
    assert doc["frames_fitted"] == 200 and doc["frames_total"] == 201
    assert doc["unfitted_frames"] == [50] and doc["body_frame"] == "rigid"
    assert 0.0 <= doc["rms_residual_median_m"] <= doc["rms_residual_max_m"] < 1e-6
    direct = analyse(series).to_json()
    assert doc["outcome"] == "success"
    for key in ("t_rise_s", "t_fall_s", "t_right_s", "beta_deg", "theta_body_final_deg"):
        assert doc[key] == pytest.approx(direct[key], abs=1e-9), key
    assert doc["beta_deg"] == pytest.approx(150.0, abs=1e-6)
    assert doc["mean_power_W"] is None  # markers carry no actuator power


def test_the_opening_start_defaults_to_the_first_frame(trial_files):
    _, csv, definition = trial_files
    res = runner.invoke(
        app,
        [
            "analyze",
            "--markers",
            str(csv),
            "--marker-def",
            str(definition),
            "--fps",
            "100",
            "--json",
        ],
    )
    assert res.exit_code == 0
    assert json.loads(res.stdout)["t_rise_s"] == pytest.approx(0.9, abs=1e-9)


def test_table_output_names_the_outcome_and_the_unfitted_frames(trial_files):
    _, csv, definition = trial_files
    res = runner.invoke(
        app, ["analyze", "--markers", str(csv), "--marker-def", str(definition), "--fps", "100"]
    )
    assert res.exit_code == 0
    lines = dict(
        line.split(None, 1)
        for line in res.stdout.splitlines()
        if line.split()[0] in ("outcome", "beta_deg")
    )
    assert lines["outcome"].strip() == "success"
    assert float(lines["beta_deg"]) == pytest.approx(150.0, abs=0.1)
    assert any(
        line.startswith("unfitted frames") and line.rstrip().endswith("50")
        for line in res.stdout.splitlines()
    )


def test_python_dash_m_analyze_runs_in_a_subprocess(trial_files):
    _, csv, definition = trial_files
    proc = subprocess.run(
        [
            sys.executable,
            "-m",
            "selfright",
            "analyze",
            "--markers",
            str(csv),
            "--marker-def",
            str(definition),
            "--fps",
            "100",
            "--json",
        ],
        capture_output=True,
        text=True,
        check=False,
    )
    assert proc.returncode == 0, proc.stderr
    assert json.loads(proc.stdout)["outcome"] == "success"


HEADER = ",".join(f"pt{i}_{a}" for i in (1, 2, 3) for a in "XYZ")
ROW = ",".join(["0.1"] * 9)
GOOD_DEF = json.dumps({"units": "m", "markers": {k: MARKERS[k] for k in ("pt1", "pt2", "pt3")}})
CASES = {
    "missing column": (
        HEADER.replace(",pt2_Y", "") + "\n" + ",".join(["0"] * 8) + "\n",
        GOOD_DEF,
        "100",
        "lacks column pt2_Y",
    ),
    "too few markers": ("pt1_X,pt1_Y,pt1_Z\n0,0,0\n", GOOD_DEF, "100", "1 marker(s)"),
    "non-numeric cell": (
        HEADER + "\n" + ROW.replace("0.1", "x1", 1) + "\n",
        GOOD_DEF,
        "100",
        "non-numeric cell 'x1'",
    ),
    "empty file": ("", GOOD_DEF, "100", "is empty"),
    "unknown marker": (
        HEADER.replace("pt2", "ptX") + "\n" + ROW + "\n",
        GOOD_DEF,
        "100",
        "marker ptX is not in the marker definition",
    ),
    "zero fps": (HEADER + "\n" + ROW + "\n", GOOD_DEF, "0", "fps must be in (0, 1e+06]"),
    "negative fps": (HEADER + "\n" + ROW + "\n", GOOD_DEF, "-100", "fps must be in (0, 1e+06]"),
    "nan fps": (HEADER + "\n" + ROW + "\n", GOOD_DEF, "nan", "fps must be a finite number"),
    "inf fps": (HEADER + "\n" + ROW + "\n", GOOD_DEF, "inf", "fps must be a finite number"),
    "bad definition": (HEADER + "\n" + ROW + "\n", "{", "100", "not valid JSON"),
    "collinear definition": (
        HEADER + "\n" + ROW + "\n",
        json.dumps(
            {"units": "m", "markers": {"pt1": [0, 0, 0], "pt2": [1, 0, 0], "pt3": [2, 0, 0]}}
        ),
        "100",
        "lie on one line",
    ),
}


@pytest.mark.parametrize("case", list(CASES))
def test_malformed_input_exits_2_with_one_line_and_no_output(tmp_path, case):
    text, definition, fps, fragment = CASES[case]
    (tmp_path / "x.csv").write_text(text)
    (tmp_path / "m.json").write_text(definition)
    res = runner.invoke(
        app,
        [
            "analyze",
            "--markers",
            str(tmp_path / "x.csv"),
            "--marker-def",
            str(tmp_path / "m.json"),
            "--fps",
            fps,
            "--json",
        ],
    )
    assert res.exit_code == 2
    assert res.stdout == ""
    message = res.stderr.strip()
    assert message.startswith("error: ") and "\n" not in message
    assert fragment in message
    assert sorted(p.name for p in tmp_path.iterdir()) == ["m.json", "x.csv"]


def test_a_missing_file_exits_2_in_a_subprocess_without_traceback(tmp_path):
    (tmp_path / "m.json").write_text(GOOD_DEF)
    proc = subprocess.run(
        [
            sys.executable,
            "-m",
            "selfright",
            "analyze",
            "--markers",
            str(tmp_path / "absent.csv"),
            "--marker-def",
            str(tmp_path / "m.json"),
            "--fps",
            "100",
        ],
        capture_output=True,
        text=True,
        check=False,
    )
    assert proc.returncode == 2
    assert "Traceback" not in proc.stderr
    assert proc.stderr.startswith("error: xyzpts file not found")
    assert proc.stderr.strip().count("\n") == 0
