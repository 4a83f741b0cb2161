"""The simulation's CLI (docs/simulation.md, docs/inputs.md): simulate, export-mjcf, bad input."""

import json
import subprocess
import sys

import mujoco
import pytest
from typer.testing import CliRunner

from selfright.cli.app import app
from selfright.trials import analysis as trial

runner = CliRunner()
SHORT = ["--preset", "robot-83g", "--duration-s", "0.5", "--no-variation"]


def test_simulate_json_has_exactly_the_metric_keys():
    res = runner.invoke(
        app, ["simulate", *SHORT, "--theta-wing-deg", "60", "--omega-wing-deg-s", "125", "--json"]
    )
    assert res.exit_code == 0, res.stderr
    doc = json.loads(res.stdout)
    assert tuple(doc) == trial.JSON_KEYS
    assert doc["outcome"] in trial.OUTCOMES and doc["error"] is None


def test_simulate_asymmetric_and_seeded():
    args = [
        "simulate",
        "--preset",
        "robot-83g",
        "--duration-s",
        "0.4",
        "--theta-left-deg",
        "60",
        "--theta-right-deg",
        "30",
        "--json",
    ]
    a = json.loads(runner.invoke(app, [*args, "--seed", "4"]).stdout)
    b = json.loads(runner.invoke(app, [*args, "--seed", "4"]).stdout)
    c = json.loads(runner.invoke(app, [*args, "--seed", "5"]).stdout)
    assert a == b and a["mean_power_W"] != c["mean_power_W"]


def test_simulate_markers_are_read_by_analyze(tmp_path):
    csv = tmp_path / "trial.csv"
    res = runner.invoke(
        app,
        [
            "simulate",
            "--preset",
            "robot-83g",
            "--duration-s",
            "1.2",
            "--theta-wing-deg",
            "60",
            "--omega-wing-deg-s",
            "125",
            "--markers-csv",
            str(csv),
        ],
    )
    assert res.exit_code == 0, res.stderr
    definition = tmp_path / "trial.markers.json"
    assert sorted(p.name for p in tmp_path.iterdir()) == ["trial.csv", "trial.markers.json"]
    hint = next(line for line in res.stdout.splitlines() if "selfright analyze" in line)
    args = hint.split("selfright ", 1)[1].split()
    got = json.loads(runner.invoke(app, [*args, "--json"]).stdout)
    sim = json.loads(
        runner.invoke(
            app,
            [
                "simulate",
                "--preset",
                "robot-83g",
                "--duration-s",
                "1.2",
                "--theta-wing-deg",
                "60",
                "--omega-wing-deg-s",
                "125",
                "--json",
            ],
        ).stdout
    )
    assert str(definition) in args
    assert got["outcome"] == sim["outcome"] == "success"
    assert got["t_right_s"] == pytest.approx(sim["t_right_s"], abs=3e-3)


def test_simulate_writes_video_and_png(tmp_path, gl_backend):
    res = runner.invoke(
        app,
        [
            "simulate",
            "--preset",
            "robot-83g",
            "--duration-s",
            "0.2",
            "--theta-wing-deg",
            "50",
            "--omega-wing-deg-s",
            "125",
            "--video",
            str(tmp_path / "v.mp4"),
            "--png",
            str(tmp_path / "f.png"),
        ],
    )
    assert res.exit_code == 0, res.stderr
    assert sorted(p.name for p in tmp_path.iterdir()) == ["f.png", "v.mp4"]
    assert (tmp_path / "v.mp4").read_bytes()[4:8] == b"ftyp"
    assert (tmp_path / "f.png").read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"


@pytest.mark.parametrize(
    "args, flag",
    [
        (["--theta-wing-deg", "80", "--omega-wing-deg-s", "50"], "--theta-wing-deg"),
        (["--theta-wing-deg", "-5", "--omega-wing-deg-s", "50"], "--theta-wing-deg"),
        (["--theta-wing-deg", "nan", "--omega-wing-deg-s", "50"], "--theta-wing-deg"),
        (["--theta-wing-deg", "50", "--omega-wing-deg-s", "0"], "--omega-wing-deg-s"),
        (["--theta-wing-deg", "50", "--omega-wing-deg-s", "-10"], "--omega-wing-deg-s"),
        (["--theta-wing-deg", "50", "--omega-wing-deg-s", "inf"], "--omega-wing-deg-s"),
        (["--theta-left-deg", "80", "--theta-right-deg", "20"], "--theta-left-deg"),
        (["--theta-left-deg", "30", "--theta-right-deg", "nan"], "--theta-right-deg"),
        (
            ["--theta-wing-deg", "50", "--omega-wing-deg-s", "50", "--duration-s", "0"],
            "--duration-s",
        ),
        (
            ["--theta-wing-deg", "50", "--omega-wing-deg-s", "50", "--duration-s", "-1"],
            "--duration-s",
        ),
        (["--theta-wing-deg", "50"], "--omega-wing-deg-s"),
        (
            ["--theta-wing-deg", "50", "--omega-wing-deg-s", "50", "--theta-left-deg", "40"],
            "--theta-wing-deg",
        ),
        (["--theta-wing-deg", "50", "--omega-wing-deg-s", "50", "--seed", "-3"], "--seed"),
    ],
)
def test_simulate_bad_input_exits_2_without_files(tmp_path, args, flag):
    outputs = [
        "--video",
        str(tmp_path / "v.mp4"),
        "--markers-csv",
        str(tmp_path / "m.csv"),
        "--png",
        str(tmp_path / "f.png"),
    ]
    res = runner.invoke(app, ["simulate", "--preset", "robot-83g", *args, *outputs])
    assert res.exit_code == 2
    assert res.stderr.strip().count("\n") == 0 and res.stderr.startswith("error: ")
    assert flag in res.stderr
    assert "Traceback" not in res.stderr
    assert list(tmp_path.iterdir()) == []


def test_unknown_preset_exits_2(tmp_path):
    res = runner.invoke(
        app,
        [
            "simulate",
            "--preset",
            "nope",
            "--theta-wing-deg",
            "50",
            "--omega-wing-deg-s",
            "50",
            "--markers-csv",
            str(tmp_path / "m.csv"),
        ],
    )
    assert res.exit_code == 2 and "unknown preset 'nope'" in res.stderr
    assert list(tmp_path.iterdir()) == []


def test_bad_output_path_exits_2_before_simulating(tmp_path):
    res = runner.invoke(
        app,
        [
            "simulate",
            *SHORT,
            "--theta-wing-deg",
            "50",
            "--omega-wing-deg-s",
            "50",
            "--video",
            str(tmp_path / ("v" * 300 + ".mp4")),  # a missing folder would be made
        ],
    )
    assert res.exit_code == 2 and "--video" in res.stderr
    res = runner.invoke(
        app,
        [
            "simulate",
            *SHORT,
            "--theta-wing-deg",
            "50",
            "--omega-wing-deg-s",
            "50",
            "--video",
            str(tmp_path / "v.avi"),
        ],
    )
    assert res.exit_code == 2 and ".mp4" in res.stderr
    assert list(tmp_path.iterdir()) == []


def test_export_mjcf_loads_in_mujoco(tmp_path):
    out = tmp_path / "robot.xml"
    res = runner.invoke(app, ["export-mjcf", "--preset", "robot-100g", "-o", str(out)])
    assert res.exit_code == 0, res.stderr
    model = mujoco.MjModel.from_xml_path(str(out))
    assert model.nmesh == 2 and model.nu == 2
    assert model.body_subtreemass[1] == pytest.approx(0.100)
    assert [p.name for p in tmp_path.iterdir()] == ["robot.xml"]
    res = runner.invoke(app, ["export-mjcf", "--preset", "nope", "-o", str(tmp_path / "x.xml")])
    assert res.exit_code == 2 and not (tmp_path / "x.xml").exists()


def test_python_dash_m_simulate():
    proc = subprocess.run(
        [
            sys.executable,
            "-m",
            "selfright",
            "simulate",
            "--preset",
            "robot-83g",
            "--theta-wing-deg",
            "55",
            "--omega-wing-deg-s",
            "125",
            "--duration-s",
            "0.3",
            "--json",
        ],
        capture_output=True,
        text=True,
        check=False,
    )
    assert proc.returncode == 0, proc.stderr
    assert tuple(json.loads(proc.stdout)) == trial.JSON_KEYS
    bad = subprocess.run(
        [
            sys.executable,
            "-m",
            "selfright",
            "simulate",
            "--preset",
            "robot-83g",
            "--theta-wing-deg",
            "90",
            "--omega-wing-deg-s",
            "125",
        ],
        capture_output=True,
        text=True,
        check=False,
    )
    assert bad.returncode == 2 and bad.stderr.count("\n") == 1


def test_simulate_assembly_writes_video_and_png(tmp_path, gl_backend):
    """An assembly's robot renders through selfright.sim.render_robot (docs/robots.md)."""
    res = runner.invoke(
        app,
        [
            "simulate",
            "--assembly",
            "examples/assemblies/leg-robot/leg-robot.toml",
            "--schedule",
            "examples/assemblies/leg-robot/schedules/protocol-wing83-leg0.toml",
            "--duration-s",
            "0.3",
            "--video",
            str(tmp_path / "v.mp4"),
            "--png",
            str(tmp_path / "f.png"),
            "--json",
        ],
    )
    assert res.exit_code == 0, res.stderr
    assert json.loads(res.stdout)["gl_backend"] == gl_backend
    assert sorted(p.name for p in tmp_path.iterdir()) == ["f.png", "v.mp4"]
    assert (tmp_path / "v.mp4").read_bytes()[4:8] == b"ftyp"
    import imageio.v3 as iio

    frame = iio.imread(tmp_path / "f.png")
    assert frame.shape == (360, 480, 3) and frame.reshape(-1, 3).std(axis=0).mean() > 10.0


def test_simulate_assembly_png_refuses_a_bad_target_before_the_trial(tmp_path):
    res = runner.invoke(
        app,
        [
            "simulate",
            "--assembly",
            "examples/assemblies/leg-robot/leg-robot.toml",
            "--schedule",
            "examples/assemblies/leg-robot/schedules/protocol-wing83-leg0.toml",
            "--png",
            str(tmp_path / "f.jpg"),
        ],
    )
    assert res.exit_code == 2 and "--png" in res.stderr
    assert list(tmp_path.iterdir()) == []
