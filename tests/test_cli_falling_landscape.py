"""The `fall`, `opening-power`, `heading` and `landscape` commands (docs/falling.md, docs/landscape.md, docs/inputs.md)."""

from __future__ import annotations

import json
import math
import subprocess
import sys

import pytest
from typer.testing import CliRunner

from selfright import presets
from selfright.cli.app import app
from selfright.models.falling import fall_time, falling_model

runner = CliRunner()


def _json(args: list[str]):
    res = runner.invoke(app, [*args, "--json"])
    assert res.exit_code == 0, res.stderr
    return json.loads(res.stdout)


def _bad(args: list[str], flag: str) -> str:
    res = runner.invoke(app, args)
    assert res.exit_code == 2
    err = res.stderr.strip()
    assert err.startswith("error: ") and "\n" not in err, err
    assert "Traceback" not in res.output
    assert flag in err
    return err


# --- fall ------------------------------------------------------------------------------------


@pytest.mark.parametrize("method", ["exact", "accurate", "euler"])
def test_fall_json_matches_the_library(method):
    doc = _json(
        [
            "fall",
            "--preset",
            "robot-83g",
            "--theta0-deg",
            "10",
            "--omega0-rad-s",
            "2",
            "--method",
            method,
            "--dt-s",
            "0.0005",
        ]
    )
    model = falling_model(presets.get("robot-83g"))
    expected = fall_time(model, math.radians(10), 2.0, method=method, dt=5e-4).t_fall
    assert doc["t_fall_s"] == pytest.approx(expected, rel=1e-12)
    assert doc["method"] == method and doc["theta0_deg"] == 10 and doc["omega0_rad_s"] == 2
    assert doc["falls"] is True and doc["explanation"] == ""


def test_fall_that_never_happens_gives_null_and_a_reason():
    doc = _json(["fall", "--preset", "robot-83g", "--omega0-rad-s", "0"])
    assert doc["t_fall_s"] is None and doc["falls"] is False
    assert "unstable equilibrium" in doc["explanation"]
    text = runner.invoke(app, ["fall", "--preset", "robot-83g", "--omega0-rad-s", "0"])
    assert text.exit_code == 0 and "never falls" in text.stdout


def test_fall_inverse_round_trip():
    doc = _json(["fall", "--preset", "robot-100g", "--t-fall-s", "0.25", "--theta0-deg", "5"])
    assert doc["inverse"] is True
    back = _json(
        [
            "fall",
            "--preset",
            "robot-100g",
            "--theta0-deg",
            "5",
            "--omega0-rad-s",
            repr(doc["omega0_rad_s"]),
        ]
    )
    assert back["t_fall_s"] == pytest.approx(0.25, abs=1e-10)


def test_fall_bad_input_exits_2_with_one_line():
    _bad(["fall", "--preset", "cockroach"], "L_pivot")
    _bad(["fall", "--preset", "robot-83g", "--theta0-deg", "95"], "--theta0-deg")
    _bad(["fall", "--preset", "robot-83g", "--omega0-rad-s", "nan"], "--omega0-rad-s")
    _bad(["fall", "--preset", "robot-83g", "--method", "rk4"], "--method")
    _bad(["fall", "--preset", "robot-83g", "--dt-s", "0"], "--dt-s")
    _bad(["fall", "--preset", "robot-83g", "--theta0-deg", "30", "--t-fall-s", "10"], "t_fall")
    _bad(["fall"], "--preset")


# --- opening-power ----------------------------------------------------------------------------


def test_opening_power_json():
    doc = _json(
        [
            "opening-power",
            "--preset",
            "robot-83g",
            "--theta-wing-deg",
            "40",
            "--omega-wing-deg-s",
            "50",
        ]
    )
    assert doc["duration_s"] == pytest.approx(0.8)
    assert doc["mean_power_W"] == pytest.approx(
        (doc["kinetic_energy_J"] + doc["lift_work_J"]) / doc["duration_s"]
    )
    _bad(["opening-power", "--preset", "robot-83g", "--theta-wing-deg", "80"], "--theta-wing-deg")


# --- heading ---------------------------------------------------------------------------------


def test_heading_single_and_several_betas():
    one = _json(["heading", "--beta-deg", "180"])
    assert one["dz_m"] == pytest.approx(0.18 - 0.03) and one["beta_deg"] == 180
    many = _json(
        [
            "heading",
            "--beta-deg",
            "0",
            "--beta-deg",
            "90",
            "--a-cm",
            "9",
            "--b-cm",
            "6.5",
            "--c-cm",
            "3",
        ]
    )
    assert [row["beta_deg"] for row in many] == [0, 90]
    assert many[0]["dz_m"] == pytest.approx(0.065 - 0.03)
    assert many[1]["dz_m"] == pytest.approx(many[1]["dz_closed_form_m"], abs=1e-10)


def test_heading_bad_input():
    _bad(["heading", "--beta-deg", "400"], "--beta-deg")
    _bad(["heading", "--beta-deg", "10", "--c-cm", "-1"], "--c-cm")


def test_heading_by_subprocess():
    proc = subprocess.run(
        [sys.executable, "-m", "selfright", "heading", "--beta-deg", "0", "--json"],
        capture_output=True,
        text=True,
        check=False,
    )
    assert proc.returncode == 0, proc.stderr
    assert json.loads(proc.stdout)["dz_m"] == pytest.approx(0.10)


# --- landscape ---------------------------------------------------------------------------------

KEYS = {
    "barrier_m",
    "barrier_J",
    "start_pitch_deg",
    "start_roll_deg",
    "saddle_pitch_deg",
    "saddle_roll_deg",
    "heading_change_deg",
    "ray_barrier_m",
}


def test_landscape_of_the_ellipsoid_is_the_rolling_barrier(tmp_path):
    doc = _json(
        [
            "landscape",
            "--ellipsoid-cm",
            "18",
            "13",
            "3",
            "--resolution-deg",
            "3",
            "--plot-dir",
            str(tmp_path),
        ]
    )
    assert KEYS <= set(doc)
    assert doc["barrier_m"] == pytest.approx(0.10, abs=3e-4)
    assert doc["barrier_J"] == pytest.approx(doc["barrier_m"] * 9.81)  # unit mass
    assert doc["start_roll_deg"] == pytest.approx(-180.0)
    assert [p.name for p in tmp_path.iterdir()] == [doc["plot"].split("/")[-1]]
    assert doc["plot"].endswith(".png")


def test_landscape_of_the_robot_with_and_without_roll():
    args = [
        "landscape",
        "--preset",
        "robot-83g",
        "--theta-left-deg",
        "60",
        "--theta-right-deg",
        "60",
        "--resolution-deg",
        "2",
    ]
    # At 60 deg the calibrated robot's roll opens a path to upright that pitch alone lacks.
    with_roll = _json(args)
    no_roll = _json([*args, "--roll-per-pitch", "0"])
    assert with_roll["roll_per_pitch"] == presets.get("robot-83g").roll_per_pitch
    assert no_roll["roll_per_pitch"] == 0.0
    assert with_roll["barrier_m"] < no_roll["barrier_m"]
    assert with_roll["ray_barrier_m"] >= with_roll["escape_barrier_m"]
    m = presets.get("robot-83g")
    assert with_roll["barrier_J"] == pytest.approx(m.m_total * 9.81 * with_roll["barrier_m"])


def test_landscape_text_output():
    res = runner.invoke(app, ["landscape", "--preset", "robot-83g", "--resolution-deg", "5"])
    assert res.exit_code == 0 and "barrier_m" in res.stdout


@pytest.mark.parametrize(
    ("args", "flag"),
    [
        (["--preset", "robot-83g", "--theta-left-deg", "80"], "--theta-left-deg"),
        (["--preset", "robot-83g", "--theta-right-deg", "-1"], "--theta-right-deg"),
        (["--preset", "robot-83g", "--resolution-deg", "7"], "--resolution-deg"),
        (["--preset", "robot-83g", "--resolution-deg", "nan"], "--resolution-deg"),
        (["--preset", "robot-83g", "--roll-per-pitch", "3"], "--roll-per-pitch"),
        (["--preset", "nope"], "preset"),
        (["--ellipsoid-cm", "18", "13", "0"], "--ellipsoid-cm"),
        (["--ellipsoid-cm", "18", "13", "3", "--preset", "robot-83g"], "not both"),
    ],
)
def test_landscape_bad_input_exits_2_and_writes_nothing(tmp_path, args, flag):
    plots = tmp_path / "plots"
    _bad(["landscape", *args, "--plot-dir", str(plots)], flag)
    assert not plots.exists() or list(plots.iterdir()) == []


def test_landscape_plot_dir_that_is_a_file(tmp_path):
    f = tmp_path / "file"
    f.write_text("x")
    _bad(["landscape", "--preset", "robot-83g", "--plot-dir", str(f)], "--plot-dir")
    assert f.read_text() == "x"


def test_landscape_by_subprocess_bad_input():
    proc = subprocess.run(
        [
            sys.executable,
            "-m",
            "selfright",
            "landscape",
            "--preset",
            "robot-83g",
            "--theta-left-deg",
            "90",
        ],
        capture_output=True,
        text=True,
        check=False,
    )
    assert proc.returncode == 2
    assert proc.stderr.strip().count("\n") == 0 and "--theta-left-deg" in proc.stderr
    assert proc.stdout == ""
