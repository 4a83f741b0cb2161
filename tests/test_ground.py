"""The ground description and the simulation on terrain (docs/terrain.md)."""

from __future__ import annotations

import math

import mujoco
import numpy as np
import pytest
from typer.testing import CliRunner

from selfright import presets
from selfright.cli.app import app
from selfright.errors import InputError
from selfright.geometry.ground import (
    Ground,
    HeightField,
    generated_height_field,
    ground_from_toml_dict,
    height_field_from_file,
    load_ground,
)
from selfright.geometry.morphology import G
from selfright.sim.model import SimOptions, build_model, model_hash
from selfright.sim.robot import Geom, Inertial, Link, Robot
from selfright.sim.rollout import run_trials
from selfright.sim.trial import TrialSpec
from selfright.trials.spec import Variation

BLOCK_MASS = 0.1  # kg
BLOCK_HALF = np.array([0.02, 0.02, 0.01])  # m, half-sizes


def _block(friction: float) -> Robot:
    """A free box resting on the ground: no joints, no servos."""
    geom = Geom(name="block", kind="box", size=BLOCK_HALF, pos=np.array([0.0, 0.0, BLOCK_HALF[2]]))
    inertia = BLOCK_MASS / 3.0 * np.array(
        [BLOCK_HALF[1] ** 2 + BLOCK_HALF[2] ** 2, BLOCK_HALF[0] ** 2 + BLOCK_HALF[2] ** 2,
         BLOCK_HALF[0] ** 2 + BLOCK_HALF[1] ** 2]
    )  # fmt: skip
    base = Link(
        name="body",
        parent=None,
        joints=(),
        inertial=Inertial(BLOCK_MASS, np.array([0.0, 0.0, BLOCK_HALF[2]]), inertia),
        geoms=(geom,),
        pos=np.zeros(3),
    )
    return Robot(
        name="block",
        links=(base,),
        servos=(),
        couplings=(),
        openings=("", ""),
        friction=friction,
        friction_parts=("block", "block", "block"),
        penetration_geom="block",
        extent=0.5,
    )


def _slide(robot: Robot, ground: Ground, duration: float = 1.0) -> tuple[float, float]:
    """Downhill travel (m) of the block after ``duration`` s from rest, and its final height."""
    model = build_model(robot, SimOptions(ground=ground))
    data = mujoco.MjData(model)
    mujoco.mj_step(model, data, int(round(duration / model.opt.timestep)))
    dx, dy = ground.downhill
    return float(data.qpos[0] * dx + data.qpos[1] * dy), float(data.qpos[2])


# ---------------------------------------------------------------------------------------------
# The description


def test_default_ground_is_todays_model():
    m = presets.get("robot-83g")
    assert SimOptions(ground=Ground()) == SimOptions()
    assert model_hash(m, SimOptions(ground=Ground())) == model_hash(m)
    assert np.array_equal(build_model(m).opt.gravity, [0.0, 0.0, -G])


def test_tilted_gravity_points_downhill():
    g = Ground(slope=math.radians(20.0), slope_dir=math.radians(90.0))
    gx, gy, gz = g.gravity(G)
    assert gx == pytest.approx(0.0, abs=1e-12)
    assert gy == pytest.approx(G * math.sin(math.radians(20.0)))
    assert gz == pytest.approx(-G * math.cos(math.radians(20.0)))


@pytest.mark.parametrize(
    ("make", "match"),
    [
        (lambda: Ground(slope=math.radians(60.0)), "slope_deg"),
        (lambda: Ground(slope=-0.1), "slope_deg"),
        (lambda: Ground(stiffness=0.0), "stiffness"),
        (lambda: Ground(stiffness=-5.0), "stiffness"),
        (lambda: generated_height_field(-0.001, 0.01, seed=0), "rms_m"),
        (lambda: generated_height_field(0.001, 0.0, seed=0), "correlation_length_m"),
        (lambda: HeightField(np.array([[0.0, np.nan], [0.0, 0.0]]), 0.01), "NaN"),
        (lambda: HeightField(np.zeros(5), 0.01), "2-D"),
    ],
)
def test_bad_ground_is_an_input_error(make, match):
    with pytest.raises(InputError, match=match):
        make()


def test_toml_table_and_files(tmp_path):
    np.save(tmp_path / "h.npy", np.zeros((4, 5)))
    (tmp_path / "g.toml").write_text(
        "[ground]\nslope_deg = 15\nslope_dir_deg = 180\nfriction = 0.6\n"
        "stiffness_n_per_m = 5e4\ndamping_ratio = 2\n"
        '[ground.roughness]\nfile = "h.npy"\nspacing_m = 0.01\n'
    )
    g = load_ground(tmp_path / "g.toml")
    assert g.slope == pytest.approx(math.radians(15.0))
    assert g.slope_dir == pytest.approx(math.pi)
    assert (g.friction, g.stiffness, g.damping_ratio) == (0.6, 5e4, 2.0)
    assert g.roughness is not None and g.roughness.size == pytest.approx((0.04, 0.03))
    with pytest.raises(InputError, match="unknown key"):
        ground_from_toml_dict({"slope": 3})
    np.savetxt(tmp_path / "bad.csv", np.array([[0.0, 1.0], [np.nan, 0.0]]), delimiter=",")
    with pytest.raises(InputError, match="NaN"):
        height_field_from_file(tmp_path / "bad.csv", spacing=0.01)
    np.save(tmp_path / "flat.npy", np.zeros(7))
    with pytest.raises(InputError, match="2-D"):
        height_field_from_file(tmp_path / "flat.npy", spacing=0.01)


def test_generated_height_field_is_seeded_with_its_rms():
    a = generated_height_field(0.002, 0.02, seed=3, size=0.2, spacing=0.005)
    b = generated_height_field(0.002, 0.02, seed=3, size=0.2, spacing=0.005)
    c = generated_height_field(0.002, 0.02, seed=4, size=0.2, spacing=0.005)
    assert a == b and hash(a) == hash(b) and a != c
    assert a.rms == pytest.approx(0.002)
    assert abs(float(a.heights.mean())) < 1e-12


@pytest.mark.parametrize(
    "args",
    [
        ["--slope-deg", "60"],
        ["--slope-deg", "-1"],
        ["--ground-stiffness-n-per-m", "0"],
    ],
)
def test_cli_bad_ground_is_one_line_exit_2(args):
    base = ["simulate", "--preset", "robot-83g", "--theta-wing-deg", "60"]
    out = CliRunner().invoke(app, [*base, "--omega-wing-deg-s", "100", *args])
    assert out.exit_code == 2, out.output
    assert len(out.output.strip().splitlines()) == 1


def test_cli_bad_height_field_file_is_one_line_exit_2(tmp_path):
    np.save(tmp_path / "h.npy", np.full((3, 3), np.nan))
    (tmp_path / "g.toml").write_text(
        '[ground]\n[ground.roughness]\nfile = "h.npy"\nspacing_m = 0.01\n'
    )
    base = ["simulate", "--preset", "robot-83g", "--theta-wing-deg", "60"]
    out = CliRunner().invoke(
        app, [*base, "--omega-wing-deg-s", "100", "--ground", str(tmp_path / "g.toml")]
    )
    assert out.exit_code == 2 and "NaN" in out.output
    assert len(out.output.strip().splitlines()) == 1


# ---------------------------------------------------------------------------------------------
# The simulation on terrain

MU = 0.5  # tan(26.57 deg)


def test_block_holds_below_the_friction_angle_and_slides_above():
    """tan(alpha) < mu holds (creep below 0.5 mm in 1 s); tan(alpha) > mu slides with the
    acceleration g (sin alpha - mu' cos alpha) of an effective friction mu' within 2 % of mu
    (MuJoCo's soft friction cone gives a little less than mu)."""
    block = _block(MU)
    for deg in (10.0, 20.0, 24.0):
        travel, _ = _slide(block, Ground(slope=math.radians(deg), slope_dir=0.7))
        assert abs(travel) < 5e-4, deg
    for deg in (30.0, 35.0):
        a = math.radians(deg)
        travel, _ = _slide(block, Ground(slope=a, slope_dir=2.0), duration=0.5)
        mu_effective = (math.sin(a) - 2.0 * travel / (G * 0.5**2)) / math.cos(a)
        assert mu_effective == pytest.approx(MU, rel=0.02), deg


def test_ground_friction_replaces_the_robots():
    travel, _ = _slide(_block(0.9), Ground(slope=math.radians(30.0), friction=0.3), 0.5)
    assert travel > 0.05


def test_compliant_ground_sinks_a_resting_block_by_mg_over_k():
    k = 2000.0
    _, z = _slide(_block(MU), Ground(stiffness=k), duration=3.0)
    assert -z == pytest.approx(BLOCK_MASS * G / k, rel=0.1)


def _spec(seed: int = 0, variation: Variation | None = None) -> TrialSpec:
    return TrialSpec(
        theta_left=math.radians(70.0),
        theta_right=math.radians(70.0),
        omega_left=math.radians(125.0),
        omega_right=math.radians(125.0),
        seed=seed,
        variation=Variation.none() if variation is None else variation,
        duration=2.0,
    )


def test_preset_on_a_zero_slope_equals_todays_run():
    m = presets.get("robot-83g")
    spec = _spec(1, presets.variation("robot-83g"))
    today = run_trials(m, [spec])[0]
    level = run_trials(m, [spec], options=SimOptions(ground=Ground(slope=0.0, slope_dir=1.0)))[0]
    assert np.array_equal(today.qpos, level.qpos)
    assert today.metrics == level.metrics


def test_rough_ground_run_is_finite_and_deterministic():
    m = presets.get("robot-83g")
    field = generated_height_field(0.001, 0.03, seed=5, size=0.4, spacing=0.01)
    options = SimOptions(ground=Ground(roughness=field))
    a = run_trials(m, [_spec(2)], options=options)[0]
    b = run_trials(m, [_spec(2)], options=options)[0]
    assert a.metrics.error is None
    assert np.all(np.isfinite(a.qpos))
    assert np.array_equal(a.qpos, b.qpos)


def test_overturned_robot_on_a_slippery_slope_slid():
    m = presets.get("robot-83g")
    spec = TrialSpec(
        theta_left=math.radians(5.0),
        theta_right=math.radians(5.0),
        omega_left=math.radians(125.0),
        omega_right=math.radians(125.0),
        seed=0,
        variation=Variation.none(),
        duration=1.5,
    )
    ground = Ground(slope=math.radians(30.0), friction=0.2)
    result = run_trials(m, [spec], options=SimOptions(ground=ground))[0]
    assert result.metrics.outcome == "slid"
    assert result.metrics.p_right == 0.0


# ---------------------------------------------------------------------------------------------
# Sweeps and design maps on terrain


def test_sweep_records_its_ground_and_resumes_only_on_it(tmp_path):
    from selfright.experiments import protocols
    from selfright.experiments.runners import LocalRunner, run_sweep

    m = presets.get("robot-83g")
    level = protocols.symmetric(m, trials_per_cell=1, theta_wing=[1.0], omega_wing=[2.0])
    assert "ground" not in protocols.config_document(level)
    assert protocols.batch_robot(level) is m
    ground = Ground(slope=math.radians(10.0))
    sloped = protocols.symmetric(
        m, trials_per_cell=1, theta_wing=[1.0], omega_wing=[2.0], ground=ground
    )
    doc = protocols.config_document(sloped)
    assert doc["ground"]["slope_deg"] == pytest.approx(10.0)  # type: ignore[index]
    assert doc["model_hash"] != protocols.config_document(level)["model_hash"]
    run_sweep(sloped, tmp_path / "s", LocalRunner(workers=1), progress=False)
    with pytest.raises(InputError):
        run_sweep(level, tmp_path / "s", LocalRunner(workers=1), progress=False)


def test_design_varies_slope_and_direction(tmp_path):
    from selfright.experiments import design
    from selfright.experiments.design import DesignConfig, parse_axis

    config = DesignConfig(
        morphology=presets.get("robot-83g"),
        axes=(parse_axis("slope_deg=0,20"), parse_axis("slope_dir_deg=0,180")),
        measure="p_right",
        theta_wing=math.radians(60.0),
        trials_per_cell=1,
    )
    points = config.points()
    assert [p.ground.slope for p in points] == pytest.approx(
        [0.0, 0.0, math.radians(20.0), math.radians(20.0)]
    )
    assert points[0].ground == Ground()
    assert design.protocols_config(config, points[3]).ground == points[3].ground
    with pytest.raises(InputError, match="p_right"):
        DesignConfig(
            morphology=presets.get("robot-83g"),
            axes=(parse_axis("slope_deg=0,20"),),
            measure="theta_req",
        )
