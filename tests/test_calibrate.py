"""Calibration (docs/calibration.md): penalties and the observation table on constructed summaries
(hand-computed values), the seeded design and its bounds, the CLI's bad input, and a small
real calibration that runs the whole pipeline."""

from __future__ import annotations

import json
import math
import subprocess
import sys
import tomllib

import numpy as np
import pytest
from typer.testing import CliRunner

from selfright import calibration as cal
from selfright import presets
from selfright.cli.app import app
from selfright.errors import InputError
from selfright.experiments.protocols import DEG
from selfright.experiments.summary import OUTCOME_KEYS, CellSummary, SweepSummary

THETA = (40.0, 50.0, 60.0)  # deg
OMEGA = (25.0, 125.0)  # deg/s
cli = CliRunner()


def _summary(p, t_right=None, t_rise=None, t_fall=None, sd=None, errors=None, n=3):
    """A symmetric summary on THETA x OMEGA from (3, 2) lists (None: undefined)."""
    grid = (len(THETA), len(OMEGA))
    blank = np.full(grid, None, dtype=object).tolist()
    t_right, t_rise, t_fall, sd = (blank if v is None else v for v in (t_right, t_rise, t_fall, sd))
    cells = []
    for i, th in enumerate(THETA):
        for j, om in enumerate(OMEGA):
            outcomes = dict.fromkeys(OUTCOME_KEYS, 0)
            outcomes["error"] = 0 if errors is None else errors[i][j]
            cells.append(
                CellSummary(
                    keys=(("theta_wing", th * DEG), ("omega_wing", om * DEG)),
                    n_trials=n,
                    p_right=p[i][j],
                    t_right_mean=t_right[i][j],
                    t_right_sd=sd[i][j],
                    t_rise_mean=t_rise[i][j],
                    t_fall_mean=t_fall[i][j],
                    beta_mean=None,
                    outcomes=outcomes,
                )
            )
    return SweepSummary("symmetric", "robot-83g", n, ("theta_wing", "omega_wing"), tuple(cells))


# An ideal pattern: never at 40, always at 60, 50 deg rights at the fast speed only; times fall
# with both axes; t_rise = 50 deg / omega exactly.
P_IDEAL = [[0.0, 0.0], [0.0, 1.0], [1.0, 1.0]]
RISE = [[None, None], [None, 50 / 125], [50 / 25, 50 / 125]]
FALL = [[None, None], [None, 0.30], [0.40, 0.25]]
RIGHT = [[None, None], [None, 50 / 125 + 0.30], [2.40, 50 / 125 + 0.25]]
SD = [[None, None], [None, 0.02], [0.03, 0.01]]


def _motion(
    cell=4, outcome="success", start=-80.0, end=90.0, angle=0.5, speed=0.01, sat=0.0, rebounded=True
):
    # The start is signed (tilted toward the head); its elevation reads the same either way.
    return cal.TrialMotion(
        cell,
        outcome,
        -90.0 * DEG + abs(start + 90.0) * DEG,
        end * DEG,
        rebounded if outcome == "success" else None,
        angle * DEG,
        speed,
        sat,
        start * DEG,
    )


MOTIONS = (_motion(), _motion(start=-82.0), _motion(outcome="failure", end=-12.0, rebounded=None))


def test_the_ideal_pattern_has_zero_misfit_and_meets_every_weighted_observation():
    s = _summary(P_IDEAL, RIGHT, RISE, FALL, SD)
    pen = cal.penalties(s, MOTIONS)
    assert set(pen) == set(cal.WEIGHTS)
    assert all(v == 0.0 for v in pen.values()), pen
    assert cal.objective(s, MOTIONS) == 0.0
    rows = {r.key: r for r in cal.observations(s, MOTIONS)}
    assert all(r.met for r in rows.values() if r.weighted), [
        r.key for r in rows.values() if r.weighted and not r.met
    ]
    # Margins, by hand: first righting theta 50 deg (10 deg above 40); the highest failing
    # theta 50 deg (10 deg below 60); boundary 55 -> 45 deg, a shift of 10 deg (5 deg margin).
    assert rows["never"].value == pytest.approx(50 * DEG)
    assert rows["never"].margin == pytest.approx(10 * DEG)
    assert rows["always"].margin == pytest.approx(10 * DEG)
    assert rows["boundary_moves"].value == pytest.approx(10 * DEG)
    assert rows["boundary_moves"].margin == pytest.approx(5 * DEG)
    # t_right along omega at 60 deg: 2.40 -> 0.65, the only pair: relative decrease 0.729.
    assert rows["t_right_omega"].margin == pytest.approx((2.40 - 0.65) / 2.40)
    # Along theta at 125 deg/s: 0.70 -> 0.65.
    assert rows["t_right_theta"].value == pytest.approx(0.05 / 0.70)
    assert rows["t_rise_inv_omega"].value == pytest.approx(0.0, abs=1e-12)
    assert rows["sd"].value == pytest.approx(0.03)
    assert rows["start"].value == pytest.approx(-81 * DEG)
    assert rows["start"].margin == pytest.approx(4 * DEG)
    # The failed trial rests at -12 deg, nearly vertical: 8 deg inside the band.
    assert rows["failure_posture"].met is True and rows["failure_posture"].weighted
    assert rows["failure_posture"].margin == pytest.approx(8 * DEG)
    assert rows["oscillation"].value == 1.0


def test_the_failure_posture_is_the_failed_trials_mean_distance_from_the_band():
    s = _summary(P_IDEAL, RIGHT, RISE, FALL, SD)

    def fail(end):
        return _motion(outcome="failure", end=end, rebounded=None)

    ok = (_motion(), _motion(start=-82.0))
    pen = cal.penalties(s, (*ok, fail(-30.0), fail(50.0), fail(5.0)))
    assert pen["failure_posture"] == pytest.approx((10 / 20 + 30 / 20 + 0.0) / 3)
    # Failures on both sides of the band do not cancel, as their mean posture would.
    assert cal.penalties(s, (*ok, fail(-40.0), fail(40.0)))["failure_posture"] == pytest.approx(1.0)
    # A step toward vertical lowers it: a search can follow it.
    assert (
        cal.penalties(s, (*ok, fail(-39.0)))["failure_posture"]
        > cal.penalties(s, (*ok, fail(-35.0)))["failure_posture"]
    )
    assert cal.penalties(s, ok)["failure_posture"] == 0.0  # no failed trial: nothing to judge
    assert cal.objective(s, (*ok, fail(-40.0))) == pytest.approx(cal.WEIGHTS["failure_posture"])
    rows = {r.key: r for r in cal.observations(s, (*ok, fail(-30.0), fail(50.0), fail(5.0)))}
    row = rows["failure_posture"]
    assert row.weighted and row.met is False
    assert row.margin == pytest.approx(-30 * DEG) and row.value == pytest.approx(25 / 3 * DEG)
    assert "2 outside the band" in row.detail


def test_penalties_of_violations_match_hand_computed_values():
    p = [[0.0, 0.5], [1.0, 0.0], [0.5, 1.0]]
    right = [[None, None], [2.0, None], [2.0, 2.2]]
    rise = [[None, None], [1.0, None], [2.0, 0.6]]
    fall = [[None, None], [0.3, None], [0.2, 0.25]]
    sd = [[None, None], [None, None], [0.15, 0.05]]
    motions = (_motion(start=-88.0, angle=3.0, speed=0.1, sat=0.2), _motion(end=80.0))
    s = _summary(p, right, rise, fall, sd, errors=[[1, 0], [0, 0], [0, 0]])
    pen = cal.penalties(s, motions)
    assert pen["never"] == pytest.approx(0.25)  # mean P at 40 deg
    assert pen["always"] == pytest.approx(0.25)  # mean 1 - P at 60 deg
    assert pen["faster"] == pytest.approx(1.0)  # P drops 1 -> 0 at 50 deg
    # theta*: edges 35, 45, 55, 65 deg; at 25 deg/s 35 + 10 (1 + 0 + 0.5) = 50; at 125 deg/s
    # 35 + 10 (0.5 + 1 + 0) = 50: no shift, so (5 - 0) / 5 = 1.
    assert pen["boundary_moves"] == pytest.approx(1.0)
    assert pen["t_right_omega"] == pytest.approx(0.1)  # 2.0 -> 2.2 at 60 deg
    assert pen["t_right_theta"] == pytest.approx(0.0)  # 2.0 -> 2.0 at 25 deg/s is no rise
    assert pen["t_fall_omega"] == pytest.approx(0.25)  # 0.20 -> 0.25 at 60 deg
    assert pen["t_fall_theta"] == pytest.approx(0.0)  # 0.3 -> 0.2 falls
    # t_rise * omega at 60 deg: 50 and 75 (deg): CV = 12.5 / 62.5 = 0.2.
    assert pen["t_rise_inv_omega"] == pytest.approx((0.2 - 0.15) / 0.15)
    # t_rise across theta at 25 deg/s: 1.0, 2.0: (2 - 1) / 1.5.
    assert pen["t_rise_theta"] == pytest.approx((1.0 / 1.5 - 0.15) / 0.15)
    assert pen["sd"] == pytest.approx(0.5)
    assert pen["start"] == 0.0  # mean -84 deg: within 5 deg of -80
    assert pen["end"] == pytest.approx(0.0, abs=1e-12)  # mean 85 deg: at the tolerance
    assert pen["servo_angle"] == pytest.approx(0.5)
    assert pen["servo_speed"] == pytest.approx(1.0)
    assert pen["servo_torque"] == pytest.approx(3.0)
    assert pen["errors"] == pytest.approx(1 / 18)
    assert cal.objective(s, motions) == pytest.approx(
        sum(cal.WEIGHTS[k] * v for k, v in pen.items())
    )
    assert cal.objective(s, motions, {"sd": 2.0}) == pytest.approx(1.0)
    far = (_motion(start=-89.0),)
    assert cal.penalties(s, far)["start"] == pytest.approx(0.8)  # (9 - 5) / 5
    rows = {r.key: r for r in cal.observations(s, motions)}
    # It already rights at 40 deg and still fails at 60 deg: both margins are 0 deg.
    assert rows["never"].met is False and rows["never"].margin == pytest.approx(0.0)
    assert rows["always"].met is False and rows["always"].margin == pytest.approx(0.0)
    assert rows["faster"].met is False and rows["faster"].margin == pytest.approx(-1.0)
    assert rows["boundary_moves"].met is False
    assert rows["boundary_moves"].margin == pytest.approx(-5 * DEG)
    assert rows["t_right_omega"].met is False
    assert rows["t_right_omega"].margin == pytest.approx(-0.1)
    assert rows["sd"].met is False and rows["sd"].margin == pytest.approx(-0.05)
    assert rows["servo_torque"].met is False
    assert rows["servo_torque"].margin == pytest.approx(-0.15)


def test_a_reversed_boundary_is_penalised_for_its_shift_and_its_rise():
    # Righting at 50 deg only when slow: theta* 45 deg at 25 deg/s, 55 deg at 125 deg/s.
    s = _summary([[0.0, 0.0], [1.0, 0.0], [1.0, 1.0]])
    om, ts = cal.boundary(s)
    assert np.allclose(ts, [45 * DEG, 55 * DEG]) and np.allclose(om, np.array(OMEGA) * DEG)
    # (5 - (-10)) / 5 + 10 / 5
    assert cal.penalties(s)["boundary_moves"] == pytest.approx(5.0)


def test_observations_without_enough_data_are_not_evaluated():
    s = _summary(P_IDEAL, n=1)
    rows = {r.key: r for r in cal.observations(s)}
    for key in ("sd", "start", "servo_angle", "t_rise_inv_omega", "t_right_omega"):
        assert rows[key].met is None and rows[key].value is None, key
    assert rows["never"].met is True
    assert [r.key for r in cal.observations(s)][:2] == ["never", "always"]
    doc = rows["never"].to_dict()
    assert doc["unit"] == "deg" and doc["value"] == pytest.approx(50.0)
    table = cal.format_table(cal.observations(s))
    assert "not evaluated" in table and table.count("\n") == len(rows) + 1


def test_bands_of_error_cells_are_not_evaluated_and_errors_are_penalised():
    p = [[None, None], [0.0, 1.0], [None, None]]
    s = _summary(p, errors=[[3, 3], [0, 0], [3, 3]])
    rows = {r.key: r for r in cal.observations(s)}
    assert rows["never"].met is None and rows["always"].met is None
    pen = cal.penalties(s)
    assert pen["errors"] == pytest.approx(12 / 18)
    assert pen["never"] == 0.0 and pen["always"] == 0.0


def test_asymmetric_summaries_are_refused():
    s = SweepSummary("asymmetric", "robot-100g", 1, ("theta_left", "theta_right"), ())
    with pytest.raises(InputError, match="symmetric"):
        cal.penalties(s)


def test_the_global_samples_are_seeded_start_at_the_start_and_stay_in_bounds():
    a, b = cal.global_samples(9, 3), cal.global_samples(9, 3)
    assert np.array_equal(a, b)
    assert not np.array_equal(a, cal.global_samples(9, 4))
    assert a.shape == (9, len(cal.PARAMETERS))
    assert np.array_equal(a[0], cal.to_scaled(cal.START))
    assert np.all((a >= 0.0) & (a <= 1.0))
    assert len({tuple(r) for r in a}) == 9
    loc = cal.local_samples(np.full(a.shape[1], 0.95), 0.1, n=8, seed=3, stage=1)
    assert np.array_equal(
        loc, cal.local_samples(np.full(a.shape[1], 0.95), 0.1, n=8, seed=3, stage=1)
    )
    assert np.all((loc >= 0.8 - 1e-12) & (loc <= 1.0))  # the box is shifted inside [0, 1]
    x = cal.from_scaled(np.array([-1.0, 2.0] * 8))
    lo = np.array([p.lo for p in cal.PARAMETERS])
    hi = np.array([p.hi for p in cal.PARAMETERS])
    assert np.all((x >= lo) & (x <= hi))
    assert cal.stage_sizes(96) == [32, 22, 21, 21]
    assert cal.stage_sizes(2) == [1, 1] and cal.stage_sizes(1) == [1]
    assert all(sum(cal.stage_sizes(n)) == n for n in range(1, 40))


def test_parameters_start_at_spec_2_and_round_trip():
    for p in cal.PARAMETERS:
        assert p.lo <= p.start <= p.hi, p.name
    base = presets.get("robot-83g")
    m, var = cal.apply(cal.START, base)
    # the assumed starting values.
    assert (m.x_hinge, m.z_hinge, m.roll_per_pitch, m.roll_axis_y) == (0.005, 0.025, 1.0, 0.0)
    assert tuple(m.body_com) == (-0.035, 0.0, 0.0125)
    assert (m.m_total, m.L, m.D) == (base.m_total, base.L, base.D)
    assert var.pitch == pytest.approx(2 * DEG) and var.delay == 0.02
    x = cal.from_scaled(cal.global_samples(5, 0)[3])
    assert np.allclose(cal.values_of(*cal.apply(x, base)), x, rtol=0, atol=1e-15)
    bad = cal.START.copy()
    bad[0] = 3.0
    with pytest.raises(InputError, match="roll_per_pitch"):
        cal.apply(bad, base)
    with pytest.raises(InputError, match="x must have"):
        cal.apply(cal.START[:3], base)


def test_trial_motion_detects_a_servo_too_weak_to_follow():
    from selfright.sim.rollout import run_trials
    from selfright.sim.trial import TrialSpec
    from selfright.trials.spec import Variation

    base = presets.get("robot-83g")
    spec = TrialSpec(60 * DEG, 60 * DEG, 125 * DEG, 125 * DEG, 0, Variation.none(), duration=0.8)
    (strong,) = run_trials(base, [spec])
    weak_m = base.replace(servo_torque_max=0.02)
    (weak,) = run_trials(weak_m, [spec])
    s = cal.trial_motion(strong, base, 0)
    w = cal.trial_motion(weak, weak_m, 0)
    assert s.speed_error < cal.SERVO_SPEED_TOLERANCE and s.saturation == 0.0
    assert s.angle_error < cal.SERVO_ANGLE_TOLERANCE
    # An independent look at the weak servo: it saturates and lags far behind its command.
    lag = np.max(np.abs(weak.wing_command - weak.wing_angle))
    assert lag > 10 * DEG
    assert w.saturation > 0.5 and w.speed_error > 0.2
    assert s.theta_body_start == strong.metrics.theta_body_start


@pytest.fixture(scope="module")
def tiny():
    """A real calibration: 4 evaluations of a 2-cell grid, one trial per cell."""
    return cal.calibrate(
        budget=4,
        seed=2,
        trials_per_cell=1,
        theta_wing=(40 * DEG, 70 * DEG),
        omega_wing=(125 * DEG,),
        check_trials=1,
        n_threads=2,
    )


def test_a_tiny_calibration_is_complete_bounded_and_consistent(tiny):
    assert len(tiny.history) == 4 and list(tiny.search.sizes) == cal.stage_sizes(4)
    assert np.allclose(tiny.history[0].x, cal.START)
    lo = np.array([p.lo for p in cal.PARAMETERS])
    hi = np.array([p.hi for p in cal.PARAMETERS])
    for h in tiny.history:
        assert np.all((np.array(h.x) >= lo) & (np.array(h.x) <= hi))
        assert h.criterion == pytest.approx(h.misfit + cal.PRIOR_WEIGHT * cal.prior(h.u))
    assert tiny.criterion == min(h.criterion for h in tiny.history)
    assert np.allclose(cal.values_of(tiny.morphology, tiny.variation), tiny.x)
    assert tiny.fit.misfit == pytest.approx(cal.objective(tiny.fit.summary, tiny.fit.motions))
    # docs/calibration.md: the starting values never right at 40 deg and always at 70 deg.
    assert tiny.start.penalties["never"] == 0.0 and tiny.start.penalties["always"] == 0.0
    assert tiny.check is not None and tiny.check.summary.trials_per_cell == 1
    doc = json.loads(json.dumps(tiny.to_dict(), allow_nan=False))
    assert set(doc["fitted"]) == {p.name for p in cal.PARAMETERS}
    assert doc["fitted"]["x_hinge"]["unit"] == "m"
    assert doc["design"]["budget"] == 4 and len(doc["design"]["points"]) == 4
    assert doc["mujoco_version"] and doc["objective"]["criterion"] == tiny.criterion


def test_the_tiny_calibration_writes_a_complete_preset(tiny, tmp_path):
    p = tiny.to_preset()
    assert p.morphology == tiny.morphology and p.variation == tiny.variation
    assert p.mujoco_version == tiny.mujoco_version
    fields = {q.field for q in cal.PARAMETERS if q.target == "morphology"}
    fields = {"com_body" if f.startswith("com_body") else f for f in fields}
    assert {k for k, v in p.provenance.items() if v == "fitted"} == fields
    var_fields = {q.field for q in cal.PARAMETERS if q.target == "variation"}
    assert {k for k, v in p.variation_provenance.items() if v == "fitted"} == var_fields
    # the part frictions are not a parameter of this structure: they keep the preset's value
    assert p.variation_provenance["friction_part_scale"] == "assumed"
    assert p.variation.friction_part_scale == 0.0
    presets.write(p, tmp_path / "fit.toml")
    assert presets.read(tmp_path / "fit.toml") == p
    doc = tomllib.loads((tmp_path / "fit.toml").read_text())
    assert presets.from_toml_document(doc, complete=True) == p  # as complete as a packaged one


def test_the_tiny_calibration_is_deterministic(tiny):
    again = cal.calibrate(
        budget=4,
        seed=2,
        trials_per_cell=1,
        theta_wing=(40 * DEG, 70 * DEG),
        omega_wing=(125 * DEG,),
        check_trials=None,
        n_threads=1,
    )
    assert [h.x for h in again.history] == [h.x for h in tiny.history]
    assert [h.misfit for h in again.history] == [h.misfit for h in tiny.history]
    assert again.check is None


@pytest.mark.parametrize(
    "args, flag",
    [
        (["--budget", "0"], "--budget"),
        (["--trials", "0"], "--trials"),
        (["--seed", "-1"], "--seed"),
        (["--workers", "0"], "--workers"),
        (["--budget", "many"], "--budget"),
    ],
)
def test_cli_bad_input_exits_2_with_one_line(tmp_path, args, flag):
    out = tmp_path / "c"
    res = cli.invoke(app, ["calibrate", *args, "--out", str(out)])
    assert res.exit_code == 2
    lines = res.stderr.strip().splitlines()
    assert len(lines) == 1 and lines[0].startswith("error:") and flag in lines[0]
    assert not out.exists()


def test_cli_refuses_a_file_as_out(tmp_path):
    f = tmp_path / "taken"
    f.write_text("x")
    res = cli.invoke(app, ["calibrate", "--quick", "--out", str(f)])
    assert res.exit_code == 2 and "--out" in res.stderr and f.read_text() == "x"


def test_cli_bad_input_in_a_subprocess(tmp_path):
    res = subprocess.run(
        [
            sys.executable,
            "-m",
            "selfright",
            "calibrate",
            "--budget",
            "-3",
            "--out",
            str(tmp_path / "c"),
        ],
        capture_output=True,
        text=True,
        timeout=120,
    )
    assert res.returncode == 2 and "Traceback" not in res.stderr
    assert res.stderr.strip().count("\n") == 0 and "--budget" in res.stderr
    assert not (tmp_path / "c").exists()


def test_cli_quick_json_is_the_file_it_writes(tmp_path):
    out = tmp_path / "c"
    res = cli.invoke(
        app,
        ["calibrate", "--quick", "--budget", "2", "--workers", "2", "--out", str(out), "--json"],
    )
    assert res.exit_code == 0, res.stderr
    doc = json.loads(res.stdout)
    assert doc == json.loads((out / "calibration.json").read_text())
    assert doc["design"]["budget"] == 2 and doc["design"]["trials_per_cell"] == 1
    assert doc["design"]["theta_wing_deg"] == [40.0, 55.0, 70.0]
    assert [o["key"] for o in doc["observations"]][:2] == ["never", "always"]
    for p in cal.PARAMETERS:
        v = doc["fitted"][p.name]
        assert p.lo <= v["value"] <= p.hi and v["bounds"] == [p.lo, p.hi]
    assert not math.isnan(doc["objective"]["misfit"])
    assert sorted(x.name for x in out.iterdir()) == ["calibration.json", "robot-83g.toml"]
    # The preset file: the fitted values of calibration.json, marked fitted, with the release.
    import mujoco

    fitted = presets.read(out / "robot-83g.toml")
    assert fitted.mujoco_version == doc["mujoco_version"] == mujoco.__version__
    assert fitted.variation.delay == doc["fitted"]["variation_delay"]["value"]
    assert fitted.morphology.friction == doc["fitted"]["friction"]["value"]
    assert fitted.provenance["friction"] == fitted.variation_provenance["delay"] == "fitted"
    assert fitted.provenance["L"] == "study" and "budget 2 " in fitted.note


def test_cli_text_output_prints_the_observation_table(tmp_path):
    res = cli.invoke(app, ["calibrate", "--quick", "--budget", "1", "--out", str(tmp_path)])
    assert res.exit_code == 0, res.stderr
    assert res.stdout.startswith("| observation | model | met | margin | detail |")
    assert "theta_wing <= 40 deg: never righted" in res.stdout
    assert "wrote" in res.stdout and (tmp_path / "calibration.json").exists()
    doc = json.loads((tmp_path / "calibration.json").read_text())
    assert doc["design"]["stages"] == [1] and doc["design"]["points"][0]["stage"] == 0


def test_the_failure_posture_takes_its_target_from_an_observation_file(tmp_path):
    from selfright.calibration.observation_file import read_observations

    own = tmp_path / "mine.toml"
    own.write_text("[symmetric]\nfailure_theta_deg = -30\n")
    targets = read_observations(own).symmetric
    assert targets.failure_theta == pytest.approx(-30 * DEG)
    s = _summary(P_IDEAL, RIGHT, RISE, FALL, SD)
    fail = _motion(outcome="failure", end=-45.0, rebounded=None)
    assert cal.penalties(s, (fail,), targets)["failure_posture"] == 0.0  # 15 deg from -30
    assert cal.penalties(s, (fail,))["failure_posture"] == pytest.approx(25 / 20)
    rows = {r.key: r for r in cal.observations(s, (fail,), targets)}
    assert "theta_body about -30 deg" in rows["failure_posture"].observation
    assert rows["failure_posture"].margin == pytest.approx(5 * DEG)
    own.write_text("[symmetric]\nfailure_theta_deg = 400\n")
    with pytest.raises(InputError, match="^failure_theta must be in"):
        read_observations(own)


def test_scoring_trials_run_elsewhere_is_the_evaluation():
    """``evaluate_results`` on the protocol's trials, run apart (as the report's sweep runs
    them), gives ``evaluate``'s summary, penalties and misfit exactly."""
    from selfright.experiments import protocols
    from selfright.sim.rollout import run_trials

    m, var = presets.get("robot-83g"), presets.variation("robot-83g")
    grid = {"theta_wing": (45 * DEG, 60 * DEG), "omega_wing": (125 * DEG,)}
    whole = cal.evaluate(m, var, trials_per_cell=1, root_seed=0, **grid)
    config = protocols.symmetric(m, trials_per_cell=1, root_seed=0, variation=var, **grid)
    results = [run_trials(m, [p.spec])[0] for p in config.trials()]
    scored = cal.evaluate_results(config, results)
    assert scored.summary == whole.summary and scored.misfit == whole.misfit
    assert dict(scored.penalties) == dict(whole.penalties)
