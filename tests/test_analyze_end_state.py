"""Named thresholds and the end state (docs/trials.md): a success tilted on its wings is its own
case, beside an outcome that does not change."""

from __future__ import annotations

import json
import math

import numpy as np
import pytest
from bad_input import assert_one_error_line
from scipy.spatial.transform import Rotation
from typer.testing import CliRunner

from selfright.cli.app import app
from selfright.trials import analysis
from selfright.trials.analysis import PoseSeries, Thresholds, analyse, classify_end_state
from selfright.trials.orientation_series import write_orientation_csv

runner = CliRunner()


def pitch_over(final_deg: float, roll_deg: float = 0.0) -> PoseSeries:
    """From upside down (theta_body -90 deg), pitch over the head to theta_body = final_deg,
    then a roll about the fore-aft axis of roll_deg."""
    t = np.linspace(0.0, 2.0, 401)
    s = np.clip((t - 0.2) / 1.2, 0.0, 1.0)
    pitch = math.radians(180.0 - (90.0 - final_deg)) * s  # 0 .. 180 - (90 - final)
    rot = (
        Rotation.from_euler("x", 180, degrees=True)
        * Rotation.from_rotvec(np.outer(-pitch, [0.0, 1.0, 0.0]))
        * Rotation.from_euler("x", roll_deg * s[:, None], degrees=True)
    )
    return PoseSeries(t, np.zeros((len(t), 3)), rot.as_quat(scalar_first=True), 0.2, 0.8)


def test_the_thresholds_are_named_with_the_study_values():
    assert analysis.THETA_FALL_DEFAULT == math.radians(85.0)
    assert analysis.UPRIGHT_CONE_DEFAULT == math.radians(30.0)
    assert Thresholds().theta_fall == analysis.THETA_FALL_DEFAULT
    assert Thresholds().upright == analysis.UPRIGHT_CONE_DEFAULT


def test_a_success_tilted_on_its_wings_has_its_own_end_state():
    tilted = analyse(pitch_over(70.0))
    assert tilted.outcome == "success" and tilted.p_right == 1.0  # the outcome is unchanged
    assert tilted.end_state == "tilted_on_wings"
    assert tilted.t_rise is not None and tilted.t_fall is None and tilted.t_right is None
    assert math.degrees(tilted.theta_body_final) == pytest.approx(70.0, abs=1e-9)
    upright = analyse(pitch_over(90.0))
    assert upright.end_state == "upright" and upright.t_fall is not None
    # With the end of the fall at 65 deg the tilted trial's fall ends: t_fall is defined.
    low = analyse(pitch_over(70.0), Thresholds(theta_fall=math.radians(65.0)))
    assert low.end_state == "upright" and low.t_fall is not None
    assert low.t_right == pytest.approx(low.t_rise + low.t_fall)


def test_every_outcome_maps_to_one_end_state():
    on_side = pitch_over(90.0, roll_deg=90.0)
    assert analyse(on_side).outcome == "under_righting"  # rolls onto its side on the way
    assert classify_end_state(on_side.quat) == "on_side"
    overturned = pitch_over(-60.0)
    assert analyse(overturned).outcome == "failure"
    assert analyse(overturned).end_state == "not_righted"
    errored = analysis.TrialMetrics.errored("diverged")
    assert errored.end_state is None and errored.to_json()["end_state"] is None
    assert set(analysis.END_STATES) == {"upright", "tilted_on_wings", "on_side", "not_righted"}
    assert analysis.JSON_KEYS[-1] == "end_state"


def test_analyze_takes_the_thresholds_in_degrees(tmp_path):
    series = pitch_over(70.0)
    path = write_orientation_csv(tmp_path / "imu.csv", series.t, series.quat)
    base = ["analyze", "--orientation", str(path), "--t-open-start-s", "0.2", "--json"]
    doc = json.loads(runner.invoke(app, base).stdout)
    assert doc["end_state"] == "tilted_on_wings" and doc["t_fall_s"] is None
    doc = json.loads(runner.invoke(app, [*base, "--theta-fall-deg", "65"]).stdout)
    assert doc["end_state"] == "upright" and doc["t_fall_s"] is not None
    doc = json.loads(runner.invoke(app, [*base, "--upright-cone-deg", "10"]).stdout)
    assert doc["outcome"] == "failure" and doc["end_state"] == "not_righted"
    for flag, value, fragment in (
        ("--theta-fall-deg", "95", "--theta-fall-deg must be in (0, 90] deg"),
        ("--upright-cone-deg", "90", "--upright-cone-deg must be in (0, 90) deg"),
    ):
        res = runner.invoke(app, [*base, flag, value])
        assert_one_error_line(res.exit_code, res.stderr, fragment)
