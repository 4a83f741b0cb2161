"""Sweeps over joint variables with continuation (selfright.models.landscape_scan, CLI)."""

from __future__ import annotations

import json
from pathlib import Path

import numpy as np
import pyarrow.parquet as pq
import pytest
from typer.testing import CliRunner

from selfright import presets
from selfright.cli.app import app
from selfright.geometry.orientation import wrap_angle
from selfright.models.landscape import DEG, energy_landscape, overturned_track, robot_shape
from selfright.models.landscape_scan import assembly_shape, landscape_scan
from tests.bad_input import assert_one_error_line, listing

EXAMPLE = Path(__file__).resolve().parents[1] / "examples" / "assemblies" / "two-wing.toml"


def test_continuation_over_a_preset_wing_sweep_equals_overturned_track() -> None:
    m = presets.get("robot-83g")
    th = np.radians(np.linspace(0.0, 75.0, 16))
    track = overturned_track(m, th, 2.0 * DEG)
    sweep = landscape_scan(
        lambda v: robot_shape(m, v["wing"], v["wing"]), {"wing": th}, resolution=2.0 * DEG
    )
    np.testing.assert_array_equal(sweep.start[:, 0], track.pitch)
    np.testing.assert_allclose(sweep.start[:, 1], wrap_angle(track.roll), atol=1e-12)
    np.testing.assert_array_equal(sweep.start[:, 2], track.z_com)
    # The robot leaves the overturned basin once the wings are wide: the start moves off it.
    assert abs(sweep.start[-1, 1]) < 1.0


def test_upside_down_start_equals_the_default_landscape() -> None:
    m = presets.get("robot-83g")
    th = np.radians([0.0, 40.0])
    sweep = landscape_scan(
        lambda v: robot_shape(m, v["wing"], v["wing"]),
        {"wing": th},
        start="upside-down",
        resolution=2.0 * DEG,
    )
    for k, t in enumerate(th):
        ls = energy_landscape(robot_shape(m, t, t), resolution=2.0 * DEG)
        assert sweep.barrier[k] == ls.barrier
        assert sweep.escape_barrier[k] == ls.escape_barrier
        np.testing.assert_array_equal(sweep.saddle[k], ls.saddle)


def test_two_variables_sweep_row_by_row() -> None:
    from selfright.geometry.assembly import load_assembly

    asm = load_assembly(EXAMPLE)
    sweep = landscape_scan(
        lambda v: assembly_shape(asm, {"wing": v["wing"]}),
        {"wing": np.radians([0.0, 30.0]), "dummy": np.radians([0.0, 1.0, 2.0])},
        resolution=3.0 * DEG,
    )
    assert sweep.values.shape == (6, 2)
    np.testing.assert_allclose(np.degrees(sweep.values[:, 1]), [0, 1, 2, 0, 1, 2])
    assert np.all(sweep.barrier[:3] == sweep.barrier[0])


def test_landscape_scan_cli_writes_the_table_summary_and_figure(tmp_path: Path) -> None:
    out = tmp_path / "sweep"
    res = CliRunner().invoke(
        app,
        ["landscape-scan", "--assembly", str(EXAMPLE), "--vary", "wing=0:90:30",
         "--resolution-deg", "3", "--out", str(out), "--json"],
    )  # fmt: skip
    assert res.exit_code == 0, res.output
    doc = json.loads(res.stdout)
    assert doc["points"] == 4 and doc["start"] == "continue"
    assert sorted(p.name for p in out.iterdir()) == ["barrier.png", "scan.json", "scan.parquet"]
    table = pq.read_table(out / "scan.parquet").to_pydict()
    assert table["wing_deg"] == pytest.approx([0.0, 30.0, 60.0, 90.0])
    assert table["barrier_m"] == pytest.approx([r["barrier_m"] for r in doc["rows"]])
    for key in ("start_pitch_deg", "saddle_roll_deg", "heading_change_deg", "escape_barrier_m"):
        assert len(table[key]) == 4


@pytest.mark.parametrize(
    ("args", "fragment"),
    [
        (["--vary", "wing=0:90"], "--vary wing: give START:STOP:STEP"),
        (["--vary", "wing"], "--vary must be KEY=START:STOP:STEP or KEY=V1,V2,..."),
        (["--vary", "tail=0:10:5"], "unknown joint variable"),
        (["--vary", "wing=0:120:30"], "wing must be in [0, 90] deg"),
        (["--vary", "wing=0:90:30", "--start", "sideways"], "--start must be"),
        (["--vary", "wing=0:90:0"], "STEP must be > 0"),
    ],
)
def test_bad_sweep_input_is_one_line_and_writes_nothing(
    tmp_path: Path, args: list[str], fragment: str
) -> None:
    before = listing(tmp_path)
    res = CliRunner().invoke(
        app, ["landscape-scan", "--assembly", str(EXAMPLE), "--out", str(tmp_path / "o"), *args]
    )
    assert_one_error_line(res.exit_code, res.stderr, fragment)
    assert listing(tmp_path) == before


def test_landscape_cli_takes_an_assembly_and_writes_the_grid(tmp_path: Path) -> None:
    runner = CliRunner()
    grid = tmp_path / "grid.parquet"
    res = runner.invoke(
        app,
        ["landscape", "--assembly", str(EXAMPLE), "--set", "wing=30", "--resolution-deg", "3",
         "--grid-out", str(grid), "--json"],
    )  # fmt: skip
    assert res.exit_code == 0, res.output
    doc = json.loads(res.stdout)
    preset = json.loads(
        runner.invoke(app, ["landscape", "--preset", "robot-83g", "--resolution-deg", "3",
                            "--json"]).stdout
    )  # fmt: skip
    robot_keys = {"morphology", "theta_left_deg", "theta_right_deg", "roll_per_pitch"}
    assembly_keys = {"assembly", "assembly_name", "joints_deg", "grid_out"}
    assert set(doc) - assembly_keys == set(preset) - robot_keys
    assert doc["joints_deg"] == {"wing": 30.0}
    table = pq.read_table(grid).to_pydict()
    assert len(table["z_com_m"]) == 120 * 120
    assert set(table) == {"pitch_deg", "roll_deg", "z_com_m"}
    assert min(table["z_com_m"]) == pytest.approx(doc["start_z_com_m"], abs=0.05)


def test_landscape_cli_refuses_set_without_assembly(tmp_path: Path) -> None:
    res = CliRunner().invoke(app, ["landscape", "--preset", "robot-83g", "--set", "wing=3"])
    assert_one_error_line(res.exit_code, res.stderr, "--set poses the joints of an --assembly")


def test_a_listed_vary_scans_the_same_angles_as_its_range(tmp_path: Path) -> None:
    runs = []
    for spec in ("wing=0:90:45", "wing=0,45,90"):
        res = CliRunner().invoke(
            app,
            ["landscape-scan", "--assembly", str(EXAMPLE), "--vary", spec,
             "--resolution-deg", "6", "--out", str(tmp_path / spec.replace(",", "_")), "--json"],
        )  # fmt: skip
        assert res.exit_code == 0, res.output
        runs.append(json.loads(res.stdout)["rows"])
    assert runs[0] == runs[1]
