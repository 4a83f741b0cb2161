"""The joint calibration (docs/calibration.md): the asymmetric observations on constructed
summaries (hand-computed penalties), the oblique-axis parameters against their closed form, the
heavier twin, the per-part friction of the trial variation, the signed start posture, the
runner independence of an evaluation (local threads and a real Dask LocalCluster), and the
``calibrate --joint`` command."""

from __future__ import annotations

import dataclasses
import json
import math
import tomllib

import mujoco
import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st
from typer.testing import CliRunner

from selfright import presets
from selfright.calibration import asymmetric as asym
from selfright.calibration import joint
from selfright.calibration.parameters import (
    BODY_FRONT_RADIUS,
    OBLIQUE_AXIS,
    OBLIQUE_ROUNDED_FRONT,
    PITCH_THEN_ROLL,
    SHELL_REAR_VERTEX,
    axis_angles,
    oblique_axis,
    parameter_set,
)
from selfright.cli.app import app
from selfright.errors import InputError
from selfright.experiments.protocols import DEG
from selfright.experiments.runners import LocalRunner
from selfright.experiments.summary import OUTCOME_KEYS, CellSummary, SweepSummary
from selfright.sim.rollout import plan_trial
from selfright.sim.trial import TrialSpec
from selfright.trials.spec import Variation

THETA = (25.0, 45.0, 65.0)  # deg
OBLIQUE_FILE = "examples/morphologies/robot-83g-oblique-axis.toml"
ROUNDED_FRONT_FILE = "examples/morphologies/robot-83g-oblique-rounded-front.toml"
cli = CliRunner()


def _summary(p):
    """An asymmetric summary on THETA x THETA from a (3, 3) list of P_right (left, right)."""
    cells = []
    for i, a in enumerate(THETA):
        for j, b in enumerate(THETA):
            cells.append(
                CellSummary(
                    keys=(("theta_left", a * DEG), ("theta_right", b * DEG)),
                    n_trials=2,
                    p_right=p[i][j],
                    t_right_mean=None,
                    t_right_sd=None,
                    t_rise_mean=None,
                    t_fall_mean=None,
                    beta_mean=None,
                    outcomes=dict.fromkeys(OUTCOME_KEYS, 0),
                )
            )
    return SweepSummary("asymmetric", "robot-100g", 2, ("theta_left", "theta_right"), tuple(cells))


def _trials(outcomes):
    return [asym.AsymmetricTrial(i, o, math.pi - 0.3, -0.5) for i, o in enumerate(outcomes)]


# The study's pattern: small symmetric 0, small asymmetric 0.5, large 1, intermediate cells
# along the boundary; one trial on a side.
P_STUDY = [[0.0, 0.5, 0.9], [0.5, 0.0, 0.9], [0.9, 0.9, 1.0]]
# The pitch-then-roll presets' pattern: nothing small rights.
P_PRESET = [[0.0, 0.0, 1.0], [0.0, 0.0, 1.0], [1.0, 1.0, 1.0]]


def test_the_study_pattern_meets_every_weighted_asymmetric_observation():
    ev = asym.AsymmetricEvidence.of(_summary(P_STUDY), _trials(["under_righting", "success"]))
    pen = asym.asymmetric_penalties(ev)
    assert set(pen) == set(asym.ASYMMETRIC_WEIGHTS)
    assert all(v == 0.0 for v in pen.values())
    rows = {c.key: c for c in asym.asymmetric_observations(ev)}
    assert all(rows[k].met for k in pen if k != "asym_errors")
    # (65, 65) is the only large cell of this grid (both > 50 deg)
    assert rows["asym_large"].value == 1.0 and rows["asym_large"].detail == "mean of 1 cells"
    assert rows["asym_helps"].value == pytest.approx(0.5)
    assert rows["asym_helps"].detail == "2 of 2 asymmetric cells"


def test_the_preset_pattern_misses_the_asymmetric_finding_by_hand_computed_amounts():
    ev = asym.AsymmetricEvidence.of(_summary(P_PRESET), _trials(["failure"] * 4))
    pen = asym.asymmetric_penalties(ev)
    # small asymmetric: |0 - 0.5| = 0.5, 0.3 beyond the 0.2 tolerance, in units of 0.2
    assert pen["asym_small_asymmetric"] == pytest.approx(1.5)
    # asymmetric - symmetric = 0 against the 0.5 - 0 - 0.2 = 0.3 needed
    assert pen["asym_helps"] == pytest.approx(1.5)
    assert pen["asym_side_outcomes"] == 1.0
    assert pen["asym_small_symmetric"] == 0.0 and pen["asym_large"] == 0.0
    rows = {c.key: c for c in asym.asymmetric_observations(ev)}
    assert rows["asym_small_asymmetric"].margin == pytest.approx(-0.3)
    assert rows["asym_side_outcomes"].met is False
    # the failures of the asymmetric cells 1, 2 and 3 end 0.3 rad away from upside down
    assert rows["asym_failure_roll"].value == pytest.approx(0.3)


def test_asymmetric_evidence_refuses_a_symmetric_summary():
    s = dataclasses.replace(_summary(P_STUDY), grid_keys=("theta_wing", "omega_wing"))
    with pytest.raises(InputError, match="asymmetric-protocol summary"):
        asym.AsymmetricEvidence.of(s, [])


def test_targets_are_validated():
    with pytest.raises(InputError, match="p_large"):
        asym.AsymmetricTargets(p_large=1.5)


def test_the_oblique_axis_of_the_candidate_file_is_the_closed_form_of_its_angles():
    # examples/morphologies: the axis (-0.640, 0.763, 0.087) normalised, swept 40 deg rearward
    # at its outer end and tilted 5 deg dorsally
    m = presets.read(OBLIQUE_FILE).morphology
    assert np.allclose(oblique_axis(40 * DEG, 5 * DEG), m.wing_axis, atol=2e-4)
    sweep, tilt = axis_angles(m.wing_axis)
    assert sweep == pytest.approx(40 * DEG, abs=2e-4) and tilt == pytest.approx(5 * DEG, abs=2e-4)


@given(st.floats(-80, 80), st.floats(-60, 60))
@settings(max_examples=50, deadline=None)
def test_axis_angles_invert_oblique_axis(sweep_deg, tilt_deg):
    a = oblique_axis(sweep_deg * DEG, tilt_deg * DEG)
    assert np.linalg.norm(a) == pytest.approx(1.0, abs=1e-12)
    s, t = axis_angles(a)
    assert s == pytest.approx(sweep_deg * DEG, abs=1e-9) and t == pytest.approx(
        tilt_deg * DEG, abs=1e-9
    )


def test_the_structure_picks_its_parameters_and_they_apply_and_read_back():
    base = presets.read(OBLIQUE_FILE).morphology
    assert parameter_set(base) is OBLIQUE_AXIS
    assert parameter_set(presets.get("robot-83g")) is PITCH_THEN_ROLL
    x = OBLIQUE_AXIS.from_scaled(np.linspace(0.1, 0.9, len(OBLIQUE_AXIS.parameters)))
    m, var = OBLIQUE_AXIS.apply(x, base)
    assert m.roll_per_pitch == 0.0
    assert m.wing_pivot == (m.x_hinge, m.wing_pivot[1], m.z_hinge)
    assert np.allclose(OBLIQUE_AXIS.values_of(m, var), x, rtol=0, atol=1e-12)
    bad = x.copy()
    bad[0] = 70 * DEG  # the sweep's range is 20 to 60 deg
    with pytest.raises(InputError, match=r"wing_axis_sweep must be in \[0.349"):
        OBLIQUE_AXIS.apply(bad, base)


def test_a_rounded_front_adds_its_radius_to_the_oblique_axis_parameters():
    # docs/roll.md: the rounded-front candidate fits the oblique axis's parameters, unchanged
    # and in their order, then the front's radius and the shells' rear vertex
    base = presets.read(ROUNDED_FRONT_FILE).morphology
    assert base.body_front_radius == 0.005
    assert parameter_set(base) is OBLIQUE_ROUNDED_FRONT
    assert OBLIQUE_ROUNDED_FRONT.parameters == (
        *OBLIQUE_AXIS.parameters,
        BODY_FRONT_RADIUS,
        SHELL_REAR_VERTEX,
    )
    assert parameter_set(presets.read(OBLIQUE_FILE).morphology) is OBLIQUE_AXIS
    d = len(OBLIQUE_ROUNDED_FRONT.parameters)
    x = OBLIQUE_ROUNDED_FRONT.from_scaled(np.linspace(0.1, 0.9, d))
    m, var = OBLIQUE_ROUNDED_FRONT.apply(x, base)
    m_axis, var_axis = OBLIQUE_AXIS.apply(x[:-2], base)
    assert m == m_axis.replace(body_front_radius=x[-2], D=x[-1]) and var == var_axis
    assert np.allclose(OBLIQUE_ROUNDED_FRONT.values_of(m, var), x, rtol=0, atol=1e-12)
    square = base.replace(body_front_radius=None)
    assert OBLIQUE_ROUNDED_FRONT.values_of(square, var)[-2] == 0.0
    bad = x.copy()
    bad[-2] = 0.013  # at most h_body / 2
    with pytest.raises(InputError, match=r"body_front_radius must be in \[0, 0.0125\]"):
        OBLIQUE_ROUNDED_FRONT.apply(bad, base)


def test_the_heavier_twin_of_robot_83g_is_robot_100g():
    light, heavy = presets.get("robot-83g"), presets.get("robot-100g")
    twin = joint.heavier(light)
    assert twin.name == "robot-100g"
    assert twin.m_total == pytest.approx(heavy.m_total, rel=1e-15)
    assert twin.mu * twin.m_total == pytest.approx(light.mu * light.m_total, rel=1e-15)
    assert twin.replace(mu=heavy.mu) == heavy
    assert joint.heavier(light.replace(name="mine")).name == "mine-heavier"


def test_part_friction_scales_each_part_and_sets_the_ground_to_the_smallest():
    m = presets.get("robot-83g")
    v = dataclasses.replace(presets.variation("robot-83g"), friction_part_scale=0.3)
    spec = TrialSpec(45 * DEG, 45 * DEG, 125 * DEG, 125 * DEG, seed=5, variation=v)
    plan = plan_trial(m, spec)
    sample = v.draw(5)
    mu = m.friction * sample.friction_scale
    ids = {
        n: mujoco.mj_name2id(plan.model, mujoco.mjtObj.mjOBJ_GEOM, n)
        for n in ("body_box", "wing_left", "wing_right", "ground")
    }
    parts = [plan.model.geom_friction[ids[n], 0] for n in ("body_box", "wing_left", "wing_right")]
    assert np.allclose(parts, [mu * f for f in sample.friction_part_scale], rtol=1e-12)
    assert plan.model.geom_friction[ids["ground"], 0] == min(parts)
    assert len(set(sample.friction_part_scale)) == 3
    # without part frictions the draw of the other fields is the one before the field existed
    v0 = dataclasses.replace(v, friction_part_scale=0.0)
    u = np.random.default_rng(5).uniform(-1.0, 1.0, size=8)
    assert (
        v0.draw(5).pitch == v0.pitch * u[0]
        and v0.draw(5).speed_scale[1] == 1 + v0.speed_scale * u[7]
    )
    assert v0.draw(5).friction_part_scale == (1.0, 1.0, 1.0)
    with pytest.raises(InputError, match=r"friction_part_scale must be in \[0, 0.5\]"):
        Variation(0, 0, 0, 0, 0, 0, 0.6)


def test_the_signed_start_tells_a_nose_up_start_from_a_nose_down_one():
    # The first calibration put the body CoM 2 cm behind the box centre, (-6.0, 0, 0.82) cm:
    # it settles at an elevation of about -85 deg but tilted nose-up (signed -95 deg), the
    # opposite of the robot's -80 deg. The joint calibration's CoM, ahead of the centre,
    # settles tilted toward the head (docs/calibration.md).
    first = presets.get("robot-83g").replace(
        com_body=(-0.05999392256978899, 0.0, 0.0082212663278915),
        x_hinge=0.0068187774657271815,
        z_hinge=0.02888725813217461,
    )
    grid = joint.quick_grid()
    runner = LocalRunner(2)
    nose_up = joint.evaluate_joint(first, Variation.none(), grid=grid, runner=runner)
    nose_down = joint.evaluate_joint(
        presets.get("robot-83g"), Variation.none(), grid=grid, runner=runner
    )
    up, down = nose_up.symmetric.motions[0], nose_down.symmetric.motions[0]
    for mo in (up, down):
        assert -90 * DEG < mo.theta_body_start < -80 * DEG  # the elevation cannot tell
    assert -100 * DEG < up.theta_body_start_signed < -90 * DEG
    assert -90 * DEG < down.theta_body_start_signed < -80 * DEG
    assert up.theta_body_start_signed == pytest.approx(-math.pi - up.theta_body_start, abs=1e-6)


def test_an_evaluation_does_not_depend_on_the_runner():
    pytest.importorskip("distributed")
    from selfright.experiments.runners import DaskRunner

    pr = presets.read(OBLIQUE_FILE)
    grid = joint.quick_grid()
    one = joint.evaluate_joint(pr.morphology, pr.variation, grid=grid, runner=LocalRunner(1))
    two = joint.evaluate_joint(pr.morphology, pr.variation, grid=grid, runner=LocalRunner(2))
    with DaskRunner(local_workers=2) as dask:
        third = joint.evaluate_joint(pr.morphology, pr.variation, grid=grid, runner=dask)
    for ev in (two, third):
        assert ev.misfit == one.misfit
        assert ev.asymmetric_penalties == one.asymmetric_penalties
        assert ev.symmetric.penalties == one.symmetric.penalties
        assert [t.roll_final for t in ev.asymmetric.trials] == [
            t.roll_final for t in one.asymmetric.trials
        ]


def test_calibrate_joint_quick_writes_both_fitted_presets(tmp_path):
    out = tmp_path / "fit"
    r = cli.invoke(
        app,
        [
            "calibrate",
            "--joint",
            "--quick",
            "--morphology",
            OBLIQUE_FILE,
            "--out",
            str(out),
            "--json",
        ],
    )
    assert r.exit_code == 0, r.output
    doc = json.loads(r.stdout)
    assert doc["structure"] == "oblique-axis"
    assert doc["presets"] == ["robot-83g-oblique-axis", "robot-100g-oblique-axis"]
    assert doc["design"]["evaluations"] <= joint.JOINT_QUICK_BUDGET
    assert doc["design"]["stopped"] in ("budget", "stalled")
    keys = [o["key"] for o in doc["observations"]]
    assert "start" in keys and "asym_helps" in keys
    light = presets.read(out / "robot-83g-oblique-axis.toml")
    heavy = presets.read(out / "robot-100g-oblique-axis.toml")
    assert heavy.morphology.m_total == pytest.approx(light.morphology.m_total + joint.ADDED_MASS)
    assert light.variation == heavy.variation
    assert light.provenance["wing_axis"] == "fitted" and light.provenance["L"] == "study"
    text = tomllib.loads((out / "robot-83g-oblique-axis.toml").read_text())
    assert text["calibration"]["mujoco_version"] == mujoco.__version__


def test_calibrate_refuses_joint_options_without_joint(tmp_path):
    r = cli.invoke(app, ["calibrate", "--dask-local", "2", "--out", str(tmp_path / "x")])
    assert r.exit_code == 2
    assert "need --joint" in r.output
    r = cli.invoke(app, ["calibrate", "--check-only", "--out", str(tmp_path / "x")])
    assert r.exit_code == 2 and "--check-only needs --joint" in r.output
    r = cli.invoke(app, ["calibrate", "--morphology", OBLIQUE_FILE, "--out", str(tmp_path / "x")])
    assert r.exit_code == 2 and "selfright calibrate --joint" in r.output
    assert not (tmp_path / "x").exists()


def test_calibrate_reads_an_observation_file_and_refuses_a_bad_one(tmp_path):
    from selfright.calibration.observation_file import read_observations

    obs = read_observations("examples/observations/robot-83g.toml")
    assert obs.symmetric == cal_targets() and obs.asymmetric == asym.AsymmetricTargets()
    assert obs.joint_grid() == joint.JointGrid()
    bad = tmp_path / "bad.toml"
    bad.write_text("[symmetric]\nnever_theta_deg = 40\nalways_tehta_deg = 60\n")
    r = cli.invoke(app, ["calibrate", "--observations", str(bad), "--out", str(tmp_path / "x")])
    assert r.exit_code == 2 and "unknown key 'always_tehta_deg'" in r.output
    only_sym = tmp_path / "sym.toml"
    only_sym.write_text("[symmetric]\nnever_theta_deg = 35\n")
    r = cli.invoke(
        app, ["calibrate", "--joint", "--observations", str(only_sym), "--out", str(tmp_path / "x")]
    )
    assert r.exit_code == 2 and "has no [asymmetric] table" in r.output
    assert not (tmp_path / "x").exists()


def test_a_quick_symmetric_calibration_of_own_observations_uses_their_numbers(tmp_path):
    own = tmp_path / "mine.toml"
    own.write_text("[symmetric]\nnever_theta_deg = 45\nalways_theta_deg = 65\n")
    out = tmp_path / "fit"
    r = cli.invoke(
        app,
        ["calibrate", "--quick", "--observations", str(own), "--out", str(out), "--json"],
    )
    assert r.exit_code == 0, r.output
    rows = {o["key"]: o for o in json.loads(r.stdout)["observations"]}
    assert rows["never"]["observation"].startswith("theta_wing <= 45 deg")
    assert rows["always"]["observation"].startswith("theta_wing >= 65 deg")
    assert presets.read(out / "robot-83g.toml").provenance["friction"] == "fitted"


def cal_targets():
    from selfright.calibration.observations import SymmetricTargets

    return SymmetricTargets()


def _symmetric_cell(theta, p, success, t_right):
    outcomes = dict.fromkeys(OUTCOME_KEYS, 0)
    outcomes["success"], outcomes["failure"] = success, 2 - success
    return CellSummary(
        keys=(("theta_wing", theta * DEG), ("omega_wing", 125 * DEG)),
        n_trials=2,
        p_right=p,
        t_right_mean=t_right,
        t_right_sd=None,
        t_rise_mean=None,
        t_fall_mean=None,
        beta_mean=None,
        outcomes=outcomes,
    )


def test_righted_cells_without_righting_times_are_penalised():
    # a model that rights but never reaches the end of the fall has no t_right: its time
    # trends cannot be judged, and that must not pass for a fit
    from selfright import calibration as cal

    cells = (
        _symmetric_cell(40, 0.0, 0, None),
        _symmetric_cell(50, 0.5, 1, None),
        _symmetric_cell(60, 1.0, 2, 1.2),
        _symmetric_cell(70, 1.0, 2, None),
    )
    s = SweepSummary("symmetric", "robot-83g", 2, ("theta_wing", "omega_wing"), cells)
    pen = cal.penalties(s)
    assert pen["times_defined"] == pytest.approx(2 / 3)
    row = next(c for c in cal.observations(s) if c.key == "times_defined")
    assert row.met is False and row.detail == "2 of 3 cells"


def test_own_symmetric_targets_change_the_bands_and_the_words():
    from selfright import calibration as cal
    from selfright.calibration.observations import SymmetricTargets

    cells = (_symmetric_cell(40, 0.0, 0, None), _symmetric_cell(50, 0.5, 1, 1.5))
    s = SweepSummary("symmetric", "mine", 2, ("theta_wing", "omega_wing"), cells)
    assert cal.penalties(s)["never"] == 0.0
    mine = SymmetricTargets(never_theta=50 * DEG, always_theta=80 * DEG)
    assert cal.penalties(s, targets=mine)["never"] == pytest.approx(0.25)  # mean of 0 and 0.5
    row = cal.observations(s, targets=mine)[0]
    assert row.observation.startswith("theta_wing <= 50 deg")
    with pytest.raises(InputError, match="always_theta must be greater than never_theta"):
        SymmetricTargets(never_theta=60 * DEG, always_theta=50 * DEG)


def test_the_boundary_cells_and_their_intermediate_share_by_hand():
    # P over (theta_L, theta_R) in THETA x THETA; the cells with a neighbour of another P are
    # the boundary: all but (25, 25) and (65, 65), 7 cells, of which only (45, 45) is in between
    p = [[0.0, 0.0, 1.0], [0.0, 0.5, 1.0], [1.0, 1.0, 1.0]]
    ev = asym.AsymmetricEvidence.of(_summary(p), _trials(["failure"]))
    assert "asym_boundary_varies" not in asym.asymmetric_penalties(ev)  # reported only
    row = next(c for c in asym.asymmetric_observations(ev) if c.key == "asym_boundary_varies")
    assert row.detail == "1 of 7 cells" and row.met is False
    assert row.value == pytest.approx(1 / 7) and row.margin == pytest.approx(1 / 7 - 0.5)
    # a boundary of (65, 65) and its two neighbours, two of the three in between, meets it
    p = [[0.5, 0.5, 0.5], [0.5, 0.5, 0.5], [0.5, 0.5, 1.0]]
    ev = asym.AsymmetricEvidence.of(_summary(p), _trials(["failure"]))
    row = next(c for c in asym.asymmetric_observations(ev) if c.key == "asym_boundary_varies")
    assert row.met is True and row.detail == "2 of 3 cells"
