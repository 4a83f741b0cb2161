"""Motion schedules (docs/schedules.md): the motions' closed forms, files, variation, bad input,
and the study's opening as a schedule, bit for bit."""

from __future__ import annotations

import math

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from selfright import presets
from selfright.errors import InputError
from selfright.models.opening import RAMP_FRACTION, opening_angle
from selfright.sim.rollout import run_trials
from selfright.sim.schedule import (
    Cycle,
    Hold,
    Ramp,
    Schedule,
    ScheduleVariation,
    Timing,
    read_schedule,
    schedule_from_dict,
    schedule_text,
    sequence_commands,
    sequence_window,
)
from selfright.sim.trial import TrialSpec
from selfright.trials.spec import Variation
from selfright.units import DEG

T = np.linspace(0.0, 4.0, 4001)


def test_a_ramp_from_rest_is_the_study_opening_bit_for_bit() -> None:
    ramp = Ramp(70 * DEG, 125 * DEG)
    timing = Timing(delay=0.013, speed_scale=1.02)
    got = sequence_commands([ramp], T, timing)
    want = opening_angle(T, 70 * DEG, 125 * DEG * 1.02, t_start=0.013, ramp_fraction=RAMP_FRACTION)
    assert np.array_equal(got, want)


def test_open_hold_fold_returns_to_zero_at_the_closed_form_times() -> None:
    seq = [Ramp(1.0, 2.0), Hold(0.5), Ramp(0.0, 1.0, delay=0.25)]
    cmd = sequence_commands(seq, T)
    # open 0-0.5 s, hold to 1.0 s, wait 0.25 s, fold over 1 s: closed at 2.25 s
    assert cmd[np.searchsorted(T, 0.75)] == pytest.approx(1.0)
    assert cmd[np.searchsorted(T, 1.2)] == pytest.approx(1.0)
    assert cmd[np.searchsorted(T, 1.75)] == pytest.approx(0.5)
    assert np.all(cmd[T >= 2.25] == 0.0)
    assert sequence_window(seq) == (0.0, pytest.approx(2.25))


def test_a_cycle_is_a_sine_that_holds_its_ends() -> None:
    c = Cycle(amplitude=0.3, frequency=2.5, phase=0.2, offset=0.1, count=3, delay=0.4)
    cmd = sequence_commands([c], T)
    tau = T - 0.4
    inside = (tau >= 0) & (tau <= 1.2)
    want = 0.1 + 0.3 * np.sin(2 * math.pi * 2.5 * tau[inside] + 0.2)
    assert np.allclose(cmd[inside], want, atol=1e-12)
    assert np.all(cmd[T < 0.4] == 0.0)  # the previous angle (rest) until it starts
    assert cmd[-1] == pytest.approx(0.1 + 0.3 * math.sin(2 * math.pi * 3 + 0.2))
    assert sequence_window([c]) == (0.4, pytest.approx(1.6))


@settings(max_examples=60, deadline=None)
@given(
    a=st.floats(-2.0, 2.0),
    b=st.floats(-2.0, 2.0),
    speed=st.floats(0.1, 20.0),
    delay=st.floats(0.0, 1.0),
)
def test_a_ramp_stays_between_its_ends_and_is_monotone(
    a: float, b: float, speed: float, delay: float
) -> None:
    cmd = sequence_commands([Ramp(a, 50.0), Ramp(b, speed, delay=delay)], T)
    later = cmd[T >= abs(a) / 50.0]
    lo, hi = min(a, b), max(a, b)
    assert np.all(later >= lo - 1e-12) and np.all(later <= hi + 1e-12)
    steps = np.diff(later)
    assert np.all(steps * np.sign(b - a) >= -1e-12)


@settings(max_examples=40, deadline=None)
@given(amp=st.floats(0.0, 1.0), offset=st.floats(-1.0, 1.0), f=st.floats(0.1, 10.0))
def test_a_cycle_stays_within_offset_plus_minus_amplitude(
    amp: float, offset: float, f: float
) -> None:
    cmd = sequence_commands([Ramp(offset, 100.0), Cycle(amp, f, offset=offset, count=2)], T)
    assert np.all(np.abs(cmd[T > abs(offset) / 100.0] - offset) <= amp + 1e-12)


def test_the_variation_is_seeded_and_in_its_own_stream() -> None:
    s = Schedule(
        (("a", (Ramp(0.5, 1.0),)), ("b", (Cycle(0.2, 1.0),))),
        ScheduleVariation(delay=0.1, speed_scale=0.2, amplitude_scale=0.3),
    )
    one, again, other = s.timings(7), s.timings(7), s.timings(8)
    assert one == again and one != other
    for timing in one.values():
        assert 0.0 <= timing.delay <= 0.1
        assert 0.8 <= timing.speed_scale <= 1.2
        assert 0.7 <= timing.amplitude_scale <= 1.3
    assert Schedule(s.motions).timings(7) == {"a": Timing(), "b": Timing()}


def test_a_schedule_file_reads_back_what_it_writes(tmp_path) -> None:
    s = read_schedule("examples/schedules/open-fold.toml")
    assert s.name == "open-fold" and s.variables == ("pitch_left", "pitch_right")
    assert s.sequence("pitch_left")[1] == Hold(0.5)
    path = tmp_path / "again.toml"
    path.write_text(schedule_text(s))
    assert read_schedule(path) == s


@pytest.mark.parametrize(
    ("doc", "words"),
    [
        (
            {"motion": {"x": {"kind": "cycle", "amplitude_deg": 5, "frequency_hz": 0}}},
            "frequency_hz",
        ),
        (
            {"motion": {"x": {"kind": "cycle", "amplitude_deg": 5, "frequency_hz": -2}}},
            "frequency_hz",
        ),
        ({"motion": {"x": {"kind": "spin"}}}, "kind"),
        ({"motion": {"x": {"kind": "ramp", "to_deg": 5}}}, "speed_deg_s"),
        ({"motion": {"x": {"kind": "ramp", "to_deg": 5, "speed_deg_s": 1, "sped": 2}}}, "'sped'"),
        ({"motion": {"x": {"kind": "hold", "duration_s": -1}}}, "duration_s"),
        ({"motion": {}}, "motion"),
        ({"motions": {}}, "'motions'"),
        (
            {"motion": {"x": {"kind": "hold", "duration_s": 1}}, "variation": {"delay_s": 2}},
            "delay_s",
        ),
    ],
)
def test_bad_schedule_files_name_the_key(doc: dict, words: str) -> None:
    with pytest.raises(InputError, match=words) as info:
        schedule_from_dict(doc)
    assert "\n" not in str(info.value)


ROBOT = presets.get("robot-83g")


@pytest.mark.parametrize(
    ("motion", "words"),
    [
        ({"pitch_lft": (Ramp(0.3, 1.0),)}, "pitch_lft names no servo variable"),
        ({"pitch_left": (Cycle(40 * DEG, 2.0, offset=40 * DEG),)}, "offset_deg \\+ amplitude_deg"),
        ({"pitch_left": (Ramp(-0.1, 1.0),)}, "to_deg reaches"),
        ({"pitch_left": (Ramp(0.5, 0.0),)}, "speed_deg_s must be > 0"),
    ],
)
def test_a_schedule_the_robot_cannot_follow_is_refused(motion: dict, words: str) -> None:
    spec = TrialSpec.scheduled(Schedule(tuple(motion.items())), 0, Variation.none())
    with pytest.raises(InputError, match=words):
        run_trials(ROBOT, [spec])


def test_a_trial_with_a_schedule_has_no_opening_angles() -> None:
    with pytest.raises(InputError, match="theta and omega must be 0"):
        TrialSpec(0.5, 0.5, 1.0, 1.0, 0, Variation.none(), 3.0, Schedule((("a", (Hold(1.0),)),)))


def test_the_study_opening_as_a_schedule_is_the_same_trial_bit_for_bit() -> None:
    var = presets.variation("robot-83g")
    theta, omega = 60 * DEG, 125 * DEG
    plain = TrialSpec(theta, theta, omega, omega, 3, var, 2.0)
    schedule = Schedule(
        (("pitch_left", (Ramp(theta, omega),)), ("pitch_right", (Ramp(theta, omega),)))
    )
    a, b = run_trials(ROBOT, [plain, TrialSpec.scheduled(schedule, 3, var, 2.0)])
    assert np.array_equal(a.qpos, b.qpos)
    assert a.metrics == b.metrics


def test_an_open_fold_attempt_folds_the_wings_back() -> None:
    seq = (Ramp(30 * DEG, 125 * DEG), Hold(0.3), Ramp(0.0, 125 * DEG))
    schedule = Schedule((("pitch_left", seq), ("pitch_right", seq)))
    r = run_trials(ROBOT, [TrialSpec.scheduled(schedule, 0, Variation.none(), 2.0)])[0]
    assert r.error is None
    assert np.max(r.wing_angle) > 25 * DEG
    assert np.all(np.abs(r.wing_angle[-1]) < 2 * DEG)
    assert r.metrics.outcome == "failure"  # 30 deg cannot right robot-83g
    assert r.series.t_open_end == pytest.approx(2 * 30 / 125 + 0.3)


# ---------------------------------------------------------------------------------------------
# The command line


def _cli(*args: str):
    from typer.testing import CliRunner

    from selfright.cli.app import app

    return CliRunner().invoke(app, list(args))


def test_simulate_runs_a_schedule_on_an_assembly(tmp_path) -> None:
    import json

    res = _cli(
        "simulate",
        "--assembly",
        "examples/assemblies/two-wing-sim.toml",
        "--schedule",
        "examples/schedules/opening-70.toml",
        "--duration-s",
        "0.5",
        "--json",
    )
    # opening-70 names pitch_left/right: the two-wing robot's variables are wing_left/right
    assert res.exit_code == 2 and "wing_left, wing_right" in res.stderr
    path = tmp_path / "wings.toml"
    path.write_text(
        schedule_text(
            Schedule(
                (
                    ("wing_left", (Ramp(120 * DEG, 125 * DEG),)),
                    ("wing_right", (Ramp(120 * DEG, 125 * DEG),)),
                )
            )
        )
    )
    a = _cli(
        "simulate",
        "--assembly",
        "examples/assemblies/two-wing-sim.toml",
        "--schedule",
        str(path),
        "--duration-s",
        "1.5",
        "--no-variation",
        "--json",
    )
    b = _cli(
        "simulate",
        "--assembly",
        "examples/assemblies/two-wing-sim.toml",
        "--theta-wing-deg",
        "120",
        "--omega-wing-deg-s",
        "125",
        "--duration-s",
        "1.5",
        "--no-variation",
        "--json",
    )
    assert a.exit_code == 0, a.stderr
    assert json.loads(a.stdout) == json.loads(b.stdout)


@pytest.mark.parametrize(
    ("text", "fragment"),
    [
        ('[motion.pitch_lft]\nkind="ramp"\nto_deg=10\nspeed_deg_s=100\n', "pitch_lft names no"),
        ('[motion.pitch_left]\nkind="cycle"\namplitude_deg=10\nfrequency_hz=0\n', "frequency_hz"),
        (
            '[motion.pitch_left]\nkind="cycle"\namplitude_deg=40\noffset_deg=40\nfrequency_hz=2\n',
            "outside the joint's range [0, 75] deg",
        ),
    ],
)
def test_a_bad_schedule_at_the_cli_is_one_line_and_exit_2(
    tmp_path, text: str, fragment: str
) -> None:
    from bad_input import assert_one_error_line, listing

    path = tmp_path / "s.toml"
    path.write_text(text)
    before = listing(tmp_path)
    res = _cli(
        "simulate",
        "--preset",
        "robot-83g",
        "--schedule",
        str(path),
        "--png",
        str(tmp_path / "x.png"),
    )
    assert_one_error_line(res.exit_code, res.stderr, fragment)
    assert listing(tmp_path) == before
