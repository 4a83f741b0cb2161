"""Sweeps and designs of any robot (docs/experiments.md, docs/design.md): schedule sweeps over
one or two schedule parameters, the study's protocols on an assembly's robot, assembly design
maps and ``export-mjcf --assembly``. Real MuJoCo rollouts on small grids with a short hold;
one test runs a real Dask LocalCluster."""

from __future__ import annotations

import json
from pathlib import Path

import mujoco
import pyarrow.parquet as pq
import pytest
from bad_input import assert_one_error_line, listing
from typer.testing import CliRunner

from selfright import presets
from selfright.cli.app import app
from selfright.errors import InputError
from selfright.experiments import protocols, runners, schedule_sweep, store
from selfright.experiments.assembly_design import AssemblyDesignConfig
from selfright.experiments.design import run_design
from selfright.experiments.summary import SweepSummary, grid_key_of, json_key
from selfright.sim.schedule import read_schedule, schedule_span, schedule_text
from selfright.units import DEG
from selfright.vary import parse_vary

cli = CliRunner()
ROOT = Path(__file__).resolve().parents[1]
OPENING = ROOT / "examples" / "schedules" / "opening-70.toml"
OPEN_FOLD = ROOT / "examples" / "schedules" / "open-fold.toml"
M83 = presets.get("robot-83g")


@pytest.fixture(scope="module")
def exported(tmp_path_factory) -> Path:
    """The robot-83g preset exported as an assembly."""
    folder = tmp_path_factory.mktemp("asm")
    res = cli.invoke(app, ["presets", "--export-assembly", "robot-83g", str(folder)])
    assert res.exit_code == 0, res.output
    return folder / "robot-83g.toml"


def _config(axes: list[str], trials: int = 1, schedule: Path = OPENING, **kw):
    return schedule_sweep.schedule_sweep(
        M83,
        read_schedule(schedule),
        [parse_vary(a) for a in axes],
        trials_per_cell=trials,
        hold=0.4,
        **kw,
    )


# -- keys and cells ----------------------------------------------------------------------------


def test_keys_name_each_motion_field_and_all():
    keys = schedule_sweep.schedule_keys(read_schedule(OPEN_FOLD))
    assert "pitch_left.0.to_deg" in keys and "pitch_right.1.duration_s" in keys
    assert "all.4.speed_deg_s" in keys and "pitch_left.1.to_deg" in keys
    assert "pitch_left.1.speed_deg_s" not in keys  # motion 1 is a hold


def test_cells_replace_the_fields_and_run_the_span_plus_hold():
    c = _config(["all.0.to_deg=50,70", "pitch_left.0.speed_deg_s=60,125"])
    assert c.grid_keys == ("all.0.to_deg", "pitch_left.0.speed_deg_s")
    cells = c.cells()
    assert len(cells) == 4 and all(x.theta_left == x.omega_right == 0.0 for x in cells)
    s = c.cell_schedule(cells[1])
    left, right = s.sequence("pitch_left")[0], s.sequence("pitch_right")[0]
    assert left.angle == right.angle == 50 * DEG
    assert left.speed == 125 * DEG and right.speed == read_schedule(OPENING).motions[1][1][0].speed
    trials = c.trials()
    assert trials[0].key == (
        "schedule/robot-83g/all.0.to_deg=50.000000/pitch_left.0.speed_deg_s=60.000000/trial=0"
    )
    assert trials[0].spec.schedule == c.cell_schedule(cells[0])
    assert trials[0].spec.duration == pytest.approx(schedule_span(trials[0].spec.schedule) + 0.4)
    assert schedule_span(c.cell_schedule(cells[0])) == pytest.approx(50 / 60)


def test_grid_keys_of_any_unit_round_trip_and_the_protocols_keys_are_unchanged():
    assert (
        json_key("theta_wing") == "theta_wing_deg" and json_key("omega_wing") == "omega_wing_deg_s"
    )
    for key in ("theta_wing", "omega_left", "all.0.to_deg", "w.1.delay_s", "w.0.speed_deg_s"):
        assert grid_key_of(json_key(key)) == key
    assert protocols.grid_factor("all.0.frequency_hz") == 1.0
    assert protocols.grid_factor("w.0.speed_deg_s") == DEG
    c = _config(["all.0.delay_s=0,0.05"])
    assert [t.key.split("/")[2] for t in c.trials()] == ["all.0.delay_s=0.000000"] + [
        "all.0.delay_s=0.050000"
    ]


# -- running, resuming, extending ---------------------------------------------------------------


@pytest.fixture(scope="module")
def one_axis(tmp_path_factory):
    out = tmp_path_factory.mktemp("s1") / "sweep"
    return runners.run_sweep(_config(["all.0.to_deg=45,70"]), out)


def test_a_schedule_sweep_resumes_and_grows(one_axis, tmp_path):
    out = one_axis.directory
    assert one_axis.n_computed == 2 and one_axis.table.num_rows == 2
    assert one_axis.table.column("theta_left_deg").to_pylist() == [0.0, 0.0]
    again = runners.run_sweep(_config(["all.0.to_deg=45,70"]), out)
    assert again.n_computed == 0 and again.table.equals(one_axis.table)
    grown = runners.run_sweep(_config(["all.0.to_deg=45,70"], trials=2), out)
    assert grown.n_computed == 2 and grown.n_reused == 2
    first = [r for r in pq.read_table(out / "trials.parquet").to_pylist() if r["trial"] == 0]
    assert first == one_axis.table.to_pylist()
    doc = json.loads((out / "config.json").read_text())
    assert doc["config"]["schedule"]["text"] == schedule_text(read_schedule(OPENING))
    assert len(doc["reused_fingerprints"]) == 1
    summary = store.read_summary(out)
    assert summary.grid_keys == ("all.0.to_deg",)
    assert list(summary.axis_values("all.0.to_deg")) == pytest.approx([45.0, 70.0])


def test_a_changed_schedule_is_another_configuration(tmp_path):
    text = OPENING.read_text()
    sched = tmp_path / "s.toml"
    sched.write_text(text)
    args = ["sweep", "schedule", "--out", str(tmp_path / "out"), "--schedule", str(sched)]
    args += ["--vary", "all.0.to_deg=60", "--trials", "1", "--hold-s", "0.4", "--json"]
    assert cli.invoke(app, args).exit_code == 0
    sched.write_text(text.replace("speed_deg_s = 125.0", "speed_deg_s = 100.0"))
    res = cli.invoke(app, args)
    assert_one_error_line(res.exit_code, res.stderr, "holds results of a different sweep")
    assert "schedule" in res.stderr


def test_dask_gives_the_local_table_of_an_assembly(exported, tmp_path):
    config = schedule_sweep.schedule_sweep(
        protocols.assembly_robot(exported),
        read_schedule(OPENING),
        [parse_vary("all.0.to_deg=45,70")],
        trials_per_cell=1,
        hold=0.4,
    )
    local = runners.run_sweep(config, tmp_path / "local")
    dask = runners.run_sweep(config, tmp_path / "dask", runners.DaskRunner(local_workers=2))
    assert dask.table.equals(local.table)


# -- an assembly's robot in the study's protocols -----------------------------------------------


def test_the_exported_assembly_sweeps_as_its_preset(exported, tmp_path):
    robot = protocols.assembly_robot(exported)
    grid = {"theta_wing": [60 * DEG], "omega_wing": [125 * DEG], "trials_per_cell": 1}
    a = runners.run_sweep(protocols.symmetric(robot, hold=0.6, **grid), tmp_path / "a")
    p = runners.run_sweep(protocols.symmetric(M83, hold=0.6, **grid), tmp_path / "p")
    (ra,), (rp,) = a.table.to_pylist(), p.table.to_pylist()
    columns = ["outcome", "t_end_s", "at_rest", "seed", "trial_key", "preset"]
    for column in columns + [c for c, _, _ in store.METRIC_COLUMNS]:
        assert ra[column] == rp[column], column
    doc = json.loads((tmp_path / "a" / "config.json").read_text())["config"]
    assert "morphology" not in doc and doc["assembly"]["name"] == "robot-83g"
    assert len(doc["assembly"]["sha256"]) == 64
    with pytest.raises(InputError, match="theta_wing grid values must be in"):
        protocols.symmetric(robot, theta_wing=[80 * DEG])


def test_an_assembly_schedule_sweep_and_its_design_give_one_p_right(exported, tmp_path):
    robot = protocols.assembly_robot(exported)
    base = read_schedule(OPENING)
    sweep = schedule_sweep.schedule_sweep(
        robot, base, [parse_vary("all.0.to_deg=45,70")], trials_per_cell=1, hold=0.4
    )
    res = runners.run_sweep(sweep, tmp_path / "s")
    design = AssemblyDesignConfig(
        robot,
        (parse_vary("all.0.to_deg=45,70"), parse_vary("friction=0.5")),
        schedule=base,
        trials_per_cell=1,
        hold=0.4,
    )
    dm = run_design(design, tmp_path / "d").design
    assert dm.values[:, 0].tolist() == [c.p_right for c in res.summary.cells]
    assert dm.base == (70.0, pytest.approx(robot.robot.friction))


# -- figures, export ----------------------------------------------------------------------------


def test_plot_draws_one_and_two_axis_sweeps_and_assembly_designs(one_axis, exported, tmp_path):
    two = runners.run_sweep(
        _config(["all.0.to_deg=50,70", "all.0.speed_deg_s=125,200"]), tmp_path / "two"
    )
    res = cli.invoke(
        app,
        ["design", "--assembly", str(exported), "--vary", "friction=0.4,1.2", "--measure",
         "p_right", "--trials", "1", "--hold-s", "0.4", "--out", str(tmp_path / "d")],
    )  # fmt: skip
    assert res.exit_code == 0, res.output
    for folder, files in (
        (one_axis.directory, ["schedule_robot-83g_p_right.png"]),
        (two.directory, ["schedule_robot-83g_p_right.png", "schedule_robot-83g_outcomes.png"]),
        (tmp_path / "d", ["design_map.png"]),
    ):
        out = tmp_path / f"plots-{folder.name}"
        res = cli.invoke(app, ["plot", str(folder), "--out", str(out)])
        assert res.exit_code == 0, res.output
        for name in [*files, "summary.md", "summary.html"]:
            assert (out / name).stat().st_size > 0, name


def test_the_line_figure_carries_the_sweep_values(one_axis):
    from selfright.report import figures

    summary = SweepSummary.from_dict(one_axis.summary.to_dict())
    fig = figures.sweep_p_right_line(summary)
    (line,) = [ln for ln in fig.axes[0].get_lines() if ln.get_gid() == "p_right"]
    assert list(line.get_xdata()) == pytest.approx([45.0, 70.0])
    assert list(line.get_ydata()) == [c.p_right for c in one_axis.summary.cells]


def test_export_mjcf_writes_an_assembly_model(exported, tmp_path):
    from selfright.sim.model import to_mjcf

    out = tmp_path / "robot.xml"
    res = cli.invoke(app, ["export-mjcf", "--assembly", str(exported), "-o", str(out)])
    assert res.exit_code == 0, res.output
    assert out.read_text() == to_mjcf(protocols.assembly_robot(exported).robot)
    assert mujoco.MjModel.from_xml_path(str(out)).nu == 2


# -- bad input: one line, exit 2, no files ------------------------------------------------------

SWEEP = ["sweep", "schedule", "--out", "out", "--schedule", str(OPENING)]
BAD: dict[str, tuple[list[str], str]] = {
    "unknown key": (
        [*SWEEP, "--vary", "all.0.angle_deg=40,60"],
        "--vary all.0.angle_deg: unknown schedule key; give VARIABLE.K.FIELD or all.K.FIELD",
    ),
    "unknown variable": (
        [*SWEEP, "--vary", "tail.0.to_deg=40,60"],
        "the schedule moves no variable 'tail' (has pitch_left, pitch_right); valid keys: "
        "pitch_left.0.to_deg",
    ),
    "field of another kind": ([*SWEEP, "--vary", "all.0.frequency_hz=1,2"], "has the field"),
    "motion index out of range": (
        [*SWEEP, "--vary", "pitch_left.2.to_deg=40,60"],
        "motion index 2 is out of range (motion.pitch_left has 1 motion, K from 0 to 0)",
    ),
    "all index out of range": ([*SWEEP, "--vary", "all.3.to_deg=40"], "motion index 3 is out"),
    "three axes": (
        [
            *SWEEP,
            *("--vary", "all.0.to_deg=40"),
            *("--vary", "all.0.delay_s=0"),
            *("--vary", "all.0.speed_deg_s=100"),
        ],
        "--vary may be given at most 2 times, got 3",
    ),  # fmt: skip
    "outside the joint range": (
        [*SWEEP, "--vary", "pitch_right.0.to_deg=60,80"],
        "--vary pitch_right.0.to_deg=80: schedule motion.pitch_right[0] to_deg reaches 80 deg, "
        "outside the joint's range [0, 75] deg",
    ),
    "a speed of 0": (
        [*SWEEP, "--vary", "all.0.speed_deg_s=0,100"],
        "--vary all.0.speed_deg_s=0: schedule motion.pitch_left[0] speed_deg_s must be > 0",
    ),
    "no schedule": (
        ["sweep", "schedule", "--out", "out", "--vary", "all.0.to_deg=40"],
        "sweep schedule needs --schedule FILE",
    ),
    "no vary": ([*SWEEP], "sweep schedule needs --vary"),
    "vary in a protocol sweep": (
        ["sweep", "symmetric", "--out", "out", "--vary", "all.0.to_deg=40"],
        "--schedule and --vary go with sweep schedule only",
    ),
    "assembly with a preset": (
        ["sweep", "symmetric", "--out", "out", "--assembly", "@asm", "--preset", "robot-83g"],
        "--assembly does not go with --preset",
    ),
    "assembly opening beyond its range": (
        ["sweep", "symmetric", "--out", "out", "--assembly", "@asm", "--theta-deg", "80"],
        "--theta-deg grid values must be in (0, 75] deg, got 80",
    ),
    "design key of a morphology on an assembly": (
        [
            "design",
            "--assembly",
            "@asm",
            "--vary",
            "eps=0.1,0.2",
            "--measure",
            "p_right",
            "--out",
            "out",
        ],
        "--vary: unknown key 'eps'; without --schedule an assembly design varies friction only",
    ),  # fmt: skip
    "design measure on an assembly": (
        [
            "design",
            "--assembly",
            "@asm",
            "--vary",
            "friction=0.5",
            "--measure",
            "barrier",
            "--out",
            "out",
        ],
        "--measure 'barrier' is not one for an assembly; valid: p_right",
    ),  # fmt: skip
    "design friction of 0": (
        [
            "design",
            "--assembly",
            "@asm",
            "--vary",
            "friction=0,0.5",
            "--measure",
            "p_right",
            "--out",
            "out",
        ],
        "--vary friction must be in (0, 10]",
    ),  # fmt: skip
    "design schedule key out of range": (
        [
            "design",
            "--assembly",
            "@asm",
            "--schedule",
            str(OPENING),
            "--vary",
            "all.0.to_deg=60,90",
            "--measure",
            "p_right",
            "--out",
            "out",
        ],
        "--vary all.0.to_deg=90: schedule motion.pitch_left[0] to_deg reaches 90 deg",
    ),  # fmt: skip
    "export-mjcf with both": (
        ["export-mjcf", "--assembly", "@asm", "--preset", "robot-83g", "-o", "m.xml"],
        "--assembly does not go with --preset",
    ),
}


@pytest.mark.parametrize("kind", list(BAD))
def test_bad_input_is_one_line_exit_2_and_no_file(exported, tmp_path, monkeypatch, kind):
    args, fragment = BAD[kind]
    args = [str(exported) if a == "@asm" else a for a in args]
    monkeypatch.chdir(tmp_path)
    before = listing(tmp_path)
    res = cli.invoke(app, args)
    assert_one_error_line(res.exit_code, res.stderr, fragment)
    assert listing(tmp_path) == before
