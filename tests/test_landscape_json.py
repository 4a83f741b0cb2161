"""``selfright landscape --json``: beside the landscape's (pitch, roll), the start's, the
saddle's and the target's signed theta_body and body roll (docs/conventions.md)."""

from __future__ import annotations

import json
import math

import pytest
from typer.testing import CliRunner

from selfright.cli.app import app
from selfright.geometry.orientation import roll_from_up, theta_body_from_up, up_direction

runner = CliRunner()


def test_the_json_adds_theta_body_and_body_roll_for_start_saddle_and_target():
    args = ["landscape", "--ellipsoid-cm", "18", "13", "3", "--resolution-deg", "5", "--json"]
    res = runner.invoke(app, args)
    assert res.exit_code == 0, res.stderr
    doc = json.loads(res.stdout)
    for name in ("start", "saddle", "target"):
        up = up_direction(
            math.radians(doc[f"{name}_pitch_deg"]), math.radians(doc[f"{name}_roll_deg"])
        )
        assert doc[f"{name}_theta_body_deg"] == pytest.approx(
            math.degrees(float(theta_body_from_up(up))), abs=1e-9
        )
        assert doc[f"{name}_roll_body_deg"] == pytest.approx(
            math.degrees(float(roll_from_up(up))), abs=1e-9
        )
    # The ellipsoid starts upside down: roll -180 on the landscape, theta_body -90.
    assert doc["start_roll_deg"] == pytest.approx(-180.0)
    assert doc["start_theta_body_deg"] == pytest.approx(-90.0)
    assert abs(doc["start_roll_body_deg"]) == pytest.approx(180.0)
    assert doc["target_theta_body_deg"] == pytest.approx(90.0)
    assert doc["target_roll_body_deg"] == pytest.approx(0.0)
