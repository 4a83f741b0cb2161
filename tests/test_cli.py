"""The CLI shell (docs/inputs.md): presets, morphology files, JSON output, error handling."""

from __future__ import annotations

import json
import subprocess
import sys

import pytest
from typer.testing import CliRunner

from selfright import presets
from selfright.cli.app import app

runner = CliRunner()


def test_presets_json_lists_every_preset_with_sources():
    res = runner.invoke(app, ["presets", "--json"])
    assert res.exit_code == 0
    data = json.loads(res.stdout)
    assert set(data) == set(presets.PRESETS)
    row = data["robot-83g"]
    assert row["m_total_kg"] == {"value": 0.083, "source": "study"}
    assert row["l_body_m"]["source"] == "assumed"
    assert row["x_hinge_m"]["source"] == "fitted"  # docs/protocols.md calibration
    assert row["theta_wing_max_deg"]["value"] == pytest.approx(75.0)


def test_presets_table():
    res = runner.invoke(app, ["presets"])
    assert res.exit_code == 0
    assert "robot-100g" in res.stdout


def test_presets_export_round_trip(tmp_path):
    out = tmp_path / "robot.toml"
    res = runner.invoke(app, ["presets", "--export", "robot-83g", "-o", str(out)])
    assert res.exit_code == 0
    back = presets.read(out)  # what --morphology reads
    assert back.morphology == presets.get("robot-83g")
    assert back.variation == presets.variation("robot-83g")
    assert back.provenance == presets.provenance("robot-83g")
    assert back.mujoco_version == "4.0.0"
    assert "[variation]" in out.read_text() and "[provenance]" in out.read_text()


def test_unknown_preset_export_exits_2_without_a_file(tmp_path):
    out = tmp_path / "x.toml"
    res = runner.invoke(app, ["presets", "--export", "nope", "-o", str(out)])
    assert res.exit_code == 2
    assert res.stderr.strip().count("\n") == 0
    assert "unknown preset 'nope'" in res.stderr
    assert not out.exists()
    assert list(tmp_path.iterdir()) == []


def test_python_dash_m_works_like_the_command():
    proc = subprocess.run(
        [sys.executable, "-m", "selfright", "presets", "--json"],
        capture_output=True,
        text=True,
        check=False,
    )
    assert proc.returncode == 0
    assert set(json.loads(proc.stdout)) == set(presets.PRESETS)


def test_bad_input_at_the_cli_has_no_traceback():
    proc = subprocess.run(
        [sys.executable, "-m", "selfright", "presets", "--export", "nope"],
        capture_output=True,
        text=True,
        check=False,
    )
    assert proc.returncode == 2
    assert "Traceback" not in proc.stderr
    assert proc.stderr.startswith("error: unknown preset")
