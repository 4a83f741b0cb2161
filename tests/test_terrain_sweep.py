"""``selfright sweep terrain`` and :mod:`selfright.experiments.terrain_sweep` (docs/terrain.md):
the symmetric protocol on every slope x direction, one resumable sweep folder per ground."""

from __future__ import annotations

import json
import math

import numpy as np
import pytest
from bad_input import assert_one_error_line, listing
from typer.testing import CliRunner

from selfright import presets
from selfright.cli.app import app
from selfright.errors import InputError
from selfright.experiments.protocols import SymmetricConfig
from selfright.experiments.summary import read_summary
from selfright.experiments.terrain_sweep import (
    TerrainSweep,
    read_terrain_sweep,
    run_grounds,
    run_terrain_sweep,
)
from selfright.geometry.ground import Ground
from selfright.units import DEG

runner = CliRunner()

TINY = [
    "--slopes-deg", "0,20", "--slope-dirs-deg", "0,180", "--theta-deg", "45,70",
    "--omega-deg-s", "125", "--trials", "1", "--hold-s", "0.6",
]  # fmt: skip


@pytest.fixture(scope="module")
def terrain(tmp_path_factory):
    out = tmp_path_factory.mktemp("terrain") / "run"
    res = runner.invoke(app, ["sweep", "terrain", *TINY, "--out", str(out), "--json"])
    assert res.exit_code == 0, res.stderr
    return out, json.loads(res.stdout)


def test_a_tiny_terrain_sweep_writes_one_sweep_per_ground(terrain):
    out, doc = terrain
    assert sorted(p.name for p in out.iterdir() if p.is_dir()) == [
        "slope-0",
        "slope-20_dir-0",
        "slope-20_dir-180",
    ]
    assert doc["experiment"] == "terrain" and doc["run"]["n_computed"] == 6
    grounds = [(g["slope_deg"], g["slope_dir_deg"]) for g in doc["grounds"]]
    assert grounds == [(0.0, 0.0), (0.0, 180.0), (20.0, 0.0), (20.0, 180.0)]
    # every part is an ordinary sweep on its ground; slope 0 is the level sweep itself
    config = json.loads((out / "slope-20_dir-180" / "config.json").read_text())["config"]
    assert config["ground"]["slope_deg"] == pytest.approx(20.0)
    assert config["ground"]["slope_dir_deg"] == pytest.approx(180.0)
    assert "ground" not in json.loads((out / "slope-0" / "config.json").read_text())["config"]


def test_slope_zero_is_the_level_symmetric_sweep(terrain, tmp_path):
    out, _ = terrain
    level = tmp_path / "level"
    args = ["sweep", "symmetric", *TINY[4:], "--out", str(level), "--json"]
    assert runner.invoke(app, args).exit_code == 0
    assert read_summary(level).to_dict() == read_summary(out / "slope-0").to_dict()


def test_the_same_command_resumes_and_another_grid_is_refused(terrain):
    out, _ = terrain
    res = runner.invoke(app, ["sweep", "terrain", *TINY, "--out", str(out), "--json"])
    assert res.exit_code == 0, res.stderr
    run = json.loads(res.stdout)["run"]
    assert (run["n_computed"], run["n_reused"]) == (0, 6)
    other = [*TINY]
    other[1] = "0,25"
    res = runner.invoke(app, ["sweep", "terrain", *other, "--out", str(out)])
    assert_one_error_line(res.exit_code, res.stderr, "holds another terrain sweep")


def test_plot_draws_the_terrain_figures(terrain, tmp_path):
    out, _ = terrain
    res = runner.invoke(app, ["plot", str(out), "--out", str(tmp_path), "--json"])
    assert res.exit_code == 0, res.stderr
    names = sorted(p.rsplit("/", 1)[-1] for p in json.loads(res.stdout)["files"])
    assert names == [
        "summary.html",
        "summary.md",
        "terrain_robot-83g_boundary.png",
        "terrain_robot-83g_outcomes.png",
        "terrain_robot-83g_p_right_maps.png",
        "terrain_robot-83g_p_right_slope.png",
    ]
    assert "| 20 | 180 |" in (tmp_path / "summary.md").read_text()


def test_the_result_and_its_figures_carry_the_data(terrain):
    from selfright.report import terrain_figure as tf

    out, doc = terrain
    result = read_terrain_sweep(out)
    p = result.p_right_by_opening()
    assert p.shape == (2, 2, 2)
    assert p[0, 0].tolist() == p[0, 1].tolist()  # slope 0: one sweep for both directions
    by_ground = [g["p_right_by_theta"] for g in doc["grounds"]]
    assert np.allclose(p.reshape(4, 2), by_ground)
    fig = tf.terrain_p_right_figure(result)
    line = next(a for ax in fig.axes for a in ax.lines if a.get_gid() == "p_right 1 0")
    assert np.allclose(line.get_ydata(), p[:, 1, 0])
    b = result.boundary_opening()
    fig = tf.terrain_boundary_figure(result)
    line = next(a for ax in fig.axes for a in ax.lines if a.get_gid() == "boundary 0 0")
    assert np.allclose(line.get_ydata(), np.degrees(b[:, 0, 0]), equal_nan=True)
    fractions = result.outcome_fractions(("success", "slid", "error"))
    assert np.all(fractions.sum(axis=-1) <= 1.0 + 1e-12)


def test_boundary_opening_is_the_smallest_opening_that_rights(terrain):
    result = read_terrain_sweep(terrain[0])
    p = result.grid("p_right")
    b = result.boundary_opening()
    theta = np.asarray(result.theta_wing)
    for idx in np.ndindex(b.shape):
        i, j, m = idx
        ok = p[i, j, :, m] >= 0.5
        assert (math.isnan(b[idx]) and not ok.any()) or b[idx] == theta[np.argmax(ok)]


@pytest.mark.parametrize(
    ("args", "fragment"),
    [
        (["terrain", "--slopes-deg", "0,60"], "must be in [0, 60) deg"),
        (["terrain", "--slopes-deg", "0,x"], "values must be numbers"),
        (["terrain", "--slope-dirs-deg", "0,0"], "values must be distinct"),
        (["terrain", "--slope-dirs-deg", "0,360"], "must be in [0, 360) deg"),
        (["terrain", "--slope-deg", "10"], "not --slope-deg"),
        (["terrain", "--slope-dir-deg", "90"], "not --slope-dir-deg"),
        (["terrain", "--ground-stiffness-n-per-m", "0"], "stiffness"),
        (["symmetric", "--slopes-deg", "0,10"], "--slopes-deg goes with sweep terrain only"),
        (["asymmetric", "--slope-dirs-deg", "0"], "--slope-dirs-deg goes with sweep terrain"),
    ],
)
def test_bad_terrain_input_is_one_line_and_no_files(tmp_path, args, fragment):
    out = tmp_path / "out"
    res = runner.invoke(app, ["sweep", *args, "--out", str(out)])
    assert_one_error_line(res.exit_code, res.stderr, fragment)
    assert listing(tmp_path) == []


def test_a_sloped_base_ground_is_refused(tmp_path):
    ground = tmp_path / "ground.toml"
    ground.write_text("[ground]\nslope_deg = 10\n")
    out = tmp_path / "out"
    res = runner.invoke(app, ["sweep", "terrain", "--ground", str(ground), "--out", str(out)])
    assert_one_error_line(res.exit_code, res.stderr, "--ground must be level")
    assert not out.exists()
    base = SymmetricConfig(presets.get("robot-83g"), ground=Ground(slope=0.1))
    with pytest.raises(InputError, match="base ground must be level"):
        TerrainSweep(base)


def test_parts_share_slope_zero_and_keep_the_base_ground():
    base = SymmetricConfig(
        presets.get("robot-83g"), theta_wing=(60 * DEG,), ground=Ground(friction=0.4)
    )
    sweep = TerrainSweep(base, slopes=(10 * DEG, 0.0), slope_dirs=(90 * DEG, 0.0))
    assert sweep.slopes == (0.0, 10 * DEG) and sweep.slope_dirs == (0.0, 90 * DEG)
    parts = sweep.parts()
    assert [p.folder for p in parts] == ["slope-0", "slope-10_dir-0", "slope-10_dir-90"]
    assert all(p.config.ground.friction == 0.4 for p in parts)
    assert sweep.part(0.0, 90 * DEG).folder == "slope-0"
    assert sweep.n_trials == 3 * base.n_trials


def test_run_grounds_and_an_unfinished_folder(tmp_path):
    base = SymmetricConfig(
        presets.get("robot-83g"),
        theta_wing=(70 * DEG,),
        omega_wing=(125 * DEG,),
        trials_per_cell=1,
        hold=0.6,
    )
    summaries = run_grounds(base, {"soft": Ground(stiffness=1e5, damping_ratio=4.0)}, tmp_path)
    assert list(summaries) == ["soft"] and summaries["soft"].cells[0].n_trials == 1
    sweep = TerrainSweep(base, slopes=(0.0,), slope_dirs=(0.0,))
    run = run_terrain_sweep(sweep, tmp_path / "t")
    assert run.n_computed == 1
    (tmp_path / "t" / "slope-0" / "summary.json").unlink()
    with pytest.raises(InputError, match="unfinished terrain sweep"):
        read_terrain_sweep(tmp_path / "t")
    with pytest.raises(InputError, match="holds no terrain sweep"):
        read_terrain_sweep(tmp_path)
