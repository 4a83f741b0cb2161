"""The attempt controller (docs/attempts.md): seeded, stops when righted, latency, bad input."""

from __future__ import annotations

import json
import math
from pathlib import Path

import numpy as np
import pytest

from selfright import presets
from selfright.errors import InputError
from selfright.sim.attempts import (
    AttemptController,
    AttemptPolicy,
    cycling_protocol,
    righting_mode,
    run_attempts,
)
from selfright.sim.imu import ImuModel
from selfright.sim.schedule import Hold, Ramp, Schedule, read_schedule
from selfright.trials.spec import Variation
from selfright.units import DEG

LEG_ROBOT = Path(__file__).resolve().parents[1] / "examples" / "assemblies" / "leg-robot"


def _opening(theta_deg: float) -> Schedule:
    seq = (Ramp(theta_deg * DEG, 125 * DEG), Hold(0.5), Ramp(0.0, 125 * DEG))
    return Schedule((("pitch_left", seq), ("pitch_right", seq)), name=f"open {theta_deg:g}")


def test_a_robot_that_rights_on_its_first_attempt_stops_there() -> None:
    c = AttemptController(_opening(70.0), period=3.0, max_attempts=4)
    (trial,) = run_attempts(presets.get("robot-83g"), c, [0], variation=Variation.none())
    assert trial.error is None and trial.righted
    assert trial.attempts_to_right == 1 and len(trial.attempts) == 1
    assert trial.attempts[0].righted
    # The trial ends at the judgement: nothing is simulated after it.
    assert trial.result.series.t[-1] == pytest.approx(trial.attempts[0].t_end, abs=1e-9)
    assert trial.time_to_right == pytest.approx(trial.attempts[0].t_end - trial.attempts[0].t_start)
    assert trial.actuator_work > 0
    assert trial.result.metrics.outcome == "success"


def _noisy(policy: AttemptPolicy) -> AttemptController:
    imu = ImuModel(rate=50.0, latency=0.02, orientation_noise=0.02, gyro_noise=0.05, gyro_bias=0.02)
    return AttemptController(_opening(25.0), period=1.2, max_attempts=2, policy=policy, imu=imu)


def test_the_controller_is_deterministic_under_a_seed_and_batch_free() -> None:
    m = presets.get("robot-83g")
    c = _noisy(AttemptPolicy("random-phase", phase_window=0.2))
    var = presets.variation("robot-83g")
    a = run_attempts(m, c, [4, 5], variation=var)
    b = run_attempts(m, c, [5], variation=var, n_threads=2)
    assert a[1].to_json() == b[0].to_json()
    assert np.array_equal(a[1].result.qpos, b[0].result.qpos)
    delays = [r.delays["pitch_left"] for r in a[1].attempts]
    assert all(0.0 <= d <= 0.2 for d in delays) and len(set(delays)) == len(delays)


def test_latency_delays_detection_by_the_set_amount() -> None:
    m = presets.get("robot-83g")
    out = []
    for latency in (0.0, 0.05):
        c = AttemptController(
            _opening(20.0), period=0.6, max_attempts=1, imu=ImuModel(100.0, latency)
        )
        (trial,) = run_attempts(m, c, [0], variation=Variation.none())
        out.append(trial)
    assert out[0].t_detect == pytest.approx(0.0, abs=1e-12)
    assert out[1].t_detect - out[0].t_detect == pytest.approx(0.05, abs=1e-9)
    assert out[1].attempts[0].t_start == pytest.approx(0.05, abs=1e-9)


def test_policies_scale_the_attempts() -> None:
    from selfright.sim.attempts import attempt_timings

    rng = np.random.default_rng(0)
    c = AttemptController(_opening(60.0), period=2.0, policy=AttemptPolicy("alternate"))
    lr = ("pitch_left", "pitch_right")
    first = attempt_timings(c, variables=lr, base={}, k=0, rng=rng)
    second = attempt_timings(c, variables=lr, base={}, k=1, rng=rng)
    assert (first["pitch_left"].amplitude_scale, first["pitch_right"].amplitude_scale) == (1, 0.5)
    assert (second["pitch_left"].amplitude_scale, second["pitch_right"].amplitude_scale) == (0.5, 1)
    c = AttemptController(_opening(60.0), period=2.0, policy=AttemptPolicy("escalate"))
    scales = [
        attempt_timings(c, variables=lr, base={}, k=k, rng=rng)["pitch_left"].amplitude_scale
        for k in range(4)
    ]
    assert scales == pytest.approx([0.6, 0.8, 1.0, 1.0])


def test_righting_mode_names_the_axis_turned_about() -> None:
    from selfright.geometry import orientation
    from selfright.sim.attempts import body_turn

    down = orientation.axis_angle_quat((1.0, 0.0, 0.0), math.pi)

    def path(axis: tuple[float, float, float], angles: np.ndarray) -> np.ndarray:
        return np.array(
            [orientation.quat_multiply(down, orientation.axis_angle_quat(axis, a)) for a in angles]
        )

    roll = path((1.0, 0.0, 0.0), np.linspace(0.0, math.pi, 50))
    assert body_turn(roll) == pytest.approx([math.pi, 0.0, 0.0], abs=1e-9)
    assert righting_mode(body_turn(roll)) == "roll"
    # A pitch up and back down, then a roll: the pitch cancels.
    pitch_back = path((0.0, 1.0, 0.0), np.r_[np.linspace(0, 1.0, 20), np.linspace(1.0, 0, 20)])
    assert righting_mode(body_turn(np.vstack([pitch_back, roll]))) == "roll"
    assert righting_mode(body_turn(path((0.0, 1.0, 0.0), np.linspace(0, 3.0, 40)))) == "pitch"


@pytest.mark.parametrize(
    ("kwargs", "message"),
    [
        ({"max_attempts": 0}, "max_attempts"),
        ({"period": 0.0}, "period"),
        ({"attempt": Schedule(())}, "at least one variable"),
    ],
)
def test_bad_controllers_are_refused(kwargs: dict, message: str) -> None:
    with pytest.raises(InputError, match=message):
        AttemptController(**{"attempt": _opening(30.0), "period": 2.0, **kwargs})
    with pytest.raises(InputError, match="two variables"):
        AttemptPolicy("alternate", ("pitch_left",))


def test_a_policy_that_names_an_unknown_variable_is_refused() -> None:
    c = AttemptController(
        _opening(30.0), period=2.0, policy=AttemptPolicy("escalate", ("pitch_lft",))
    )
    with pytest.raises(InputError, match="pitch_lft"):
        run_attempts(presets.get("robot-83g"), c, [0], variation=Variation.none())


def test_the_protocol_files_are_the_protocol() -> None:
    for w in (60, 72, 83):
        for leg in (0, 15, 30, 45):
            s = cycling_protocol(
                ("pitch_left", "pitch_right"),
                "leg",
                wing_amplitude=w * DEG,
                leg_amplitude=leg * DEG,
            )
            assert read_schedule(LEG_ROBOT / "schedules" / f"protocol-wing{w}-leg{leg}.toml") == s


# ---------------------------------------------------------------------------------------------
# The command line


def _cli(*args: str):
    from typer.testing import CliRunner

    from selfright.cli.app import app

    return CliRunner().invoke(app, list(args))


ATTEMPT = str(LEG_ROBOT / "schedules" / "attempt-wing83.toml")
ROBOT = str(LEG_ROBOT / "leg-robot.toml")


@pytest.mark.parametrize(
    ("flags", "message"),
    [
        (["--attempts", "0"], "--attempts"),
        (["--imu-rate-hz", "0"], "--imu-rate-hz"),
        (["--imu-rate-hz", "-10"], "--imu-rate-hz"),
        (["--imu-latency-s", "-0.1"], "--imu-latency-s"),
        (["--policy", "escalate", "--policy-var", "pitch_lft"], "pitch_lft"),
        (["--policy", "sideways"], "policy"),
    ],
)
def test_bad_input_is_one_line_and_exit_2(flags: list[str], message: str) -> None:
    res = _cli("attempts", "--assembly", ROBOT, "--attempt", ATTEMPT, *flags)
    assert res.exit_code == 2, res.output
    lines = res.stderr.strip().splitlines()
    assert len(lines) == 1 and lines[0].startswith("error:") and message in lines[0]


def test_the_command_prints_every_attempt() -> None:
    res = _cli(
        "attempts",
        "--assembly",
        ROBOT,
        "--attempt",
        ATTEMPT,
        "--attempts",
        "1",
        "--period-s",
        "1.0",
        "--no-variation",
        "--json",
    )
    assert res.exit_code == 0, res.output
    doc = json.loads(res.stdout)
    (trial,) = doc["trials"]
    assert len(trial["attempts"]) == 1 and doc["summary"]["n_trials"] == 1
    assert set(trial) >= {"attempts_to_right", "time_to_right_s", "actuator_work_J", "mode"}


def test_the_attempt_table_has_one_row_per_attempt(tmp_path: Path) -> None:
    import pyarrow.parquet as pq

    from selfright.experiments.attempt_table import SCHEMA, write_attempt_table

    c = AttemptController(_opening(20.0), period=0.6, max_attempts=2)
    trials = run_attempts(presets.get("robot-83g"), c, [0, 1], variation=Variation.none())
    path = tmp_path / "new" / "attempts.parquet"
    write_attempt_table(path, trials, {"policy": "repeat"})
    table = pq.read_table(path)
    assert table.schema.names == SCHEMA.names
    assert table.num_rows == sum(len(t.attempts) for t in trials) == 4
    assert table.column("attempt").to_pylist() == [1, 2, 1, 2]
    assert (path.parent / "attempts.parquet.sha256").exists()
