"""Design maps (selfright design, docs/design.md): grids, measures, the folder, and Fig. 9."""

from __future__ import annotations

import json
import math

import pyarrow.parquet as pq
import pytest
from bad_input import assert_one_error_line, listing
from hypothesis import given, settings
from hypothesis import strategies as st
from typer.testing import CliRunner

from selfright import presets
from selfright.cli.app import app
from selfright.errors import InputError
from selfright.experiments import design

runner = CliRunner()
DEG = math.pi / 180.0


@given(
    lo=st.floats(0.0, 1.0),
    n=st.integers(1, 40),
    step=st.sampled_from([0.01, 0.02, 0.05, 0.1, 0.25]),
)
@settings(max_examples=60, deadline=None)
def test_range_grids_include_their_stop_and_match_the_eps_grid_rule(lo, n, step):
    lo = round(lo, 3)
    hi = lo + (n - 1) * step
    axis = design.parse_axis(f"eps={lo}:{hi}:{step}")
    assert len(axis.values) == n
    assert axis.values[0] == round(lo, 12)
    assert abs(axis.values[-1] - hi) < 1e-9


@pytest.mark.parametrize(
    ("text", "fragment"),
    [
        ("eps", "KEY=START:STOP:STEP or KEY=V1,V2,..."),
        ("eps=0.3:0.1:0.1", "STOP must be >= START"),
        ("eps=0.1:0.3:0", "STEP must be > 0"),
        ("eps=0.1,0.1", "distinct"),
        ("eps=a,b", "must be numbers"),
        ("eps=0:1:1e-9", "at most 10000"),
    ],
)
def test_bad_axes_are_refused_in_one_line(text, fragment):
    with pytest.raises(InputError, match=fragment):
        design.parse_axis(text)


def test_fields_are_the_morphology_file_keys_and_are_validated():
    m = presets.get("robot-83g")
    keys = design.design_keys(m)
    assert keys["theta_wing_max_deg"] == ("theta_wing_max", DEG)
    assert keys["m_total_kg"] == ("m_total", 1.0) and "com_body_m" not in keys
    with pytest.raises(InputError, match="unknown field 'm_total'"):
        design.DesignConfig(m, (design.DesignAxis("m_total", (0.1,)),), "theta_req")
    cfg = design.DesignConfig(m, (design.DesignAxis("D_m", (0.1, 0.5)),), "theta_req")
    with pytest.raises(InputError, match=r"--vary D_m=0.5: D must be in \(0, L\]"):
        cfg.points()
    cfg = design.DesignConfig(
        m, (design.DesignAxis("theta_wing_max_deg", (60.0, 90.0)),), "p_right"
    )
    assert [p.morphology.theta_wing_max for p in cfg.points()] == [60 * DEG, 90 * DEG]


def _invoke(args):
    return runner.invoke(app, ["design", *args])


def test_design_over_eps_and_mu_reproduces_statics_map_exactly(tmp_path):
    sweep = runner.invoke(
        app,
        ["statics-map", "--eps-min", "0.02", "--eps-max", "0.30", "--eps-step", "0.07"]
        + ["--mu", "0.05,0.2,0.4", "--step-deg", "1", "--json"],
    )
    assert sweep.exit_code == 0, sweep.stderr
    res = _invoke(
        ["--vary", "eps=0.02:0.30:0.07", "--vary", "mu=0.05,0.2,0.4", "--measure", "theta_req"]
        + ["--out", str(tmp_path / "d"), "--json"]
    )
    # design's planar step is statics' default (0.25 deg); compare at the same step
    assert res.exit_code == 0, res.stderr
    rows = json.loads(res.stdout)
    fine = runner.invoke(
        app,
        ["statics-map", "--eps-min", "0.02", "--eps-max", "0.30", "--eps-step", "0.07"]
        + ["--mu", "0.05,0.2,0.4", "--json"],
    )
    want = json.loads(fine.stdout)
    assert len(rows) == len(want) == 15
    assert [(r["eps"], r["mu"], r["theta_req_deg"]) for r in rows] == [
        (w["eps"], w["mu"], w["theta_req_deg"]) for w in want
    ]
    assert json.loads(sweep.stdout) != want  # the comparison can tell steps apart
    dz = _invoke(
        ["--vary", "eps=0.02:0.30:0.07", "--vary", "mu=0.05,0.2,0.4", "--measure", "dz_min"]
        + ["--out", str(tmp_path / "z"), "--json"]
    )
    assert [r["dz_min_m"] for r in json.loads(dz.stdout)] == [w["dz_min_m"] for w in want]
    table = pq.read_table(tmp_path / "d" / "design.parquet")
    assert table.column_names == ["point", "eps", "mu", "theta_req_deg"]
    assert (tmp_path / "d" / "design_map.png").read_bytes()[:4] == b"\x89PNG"


def test_design_resumes_and_refuses_another_map(tmp_path):
    out = tmp_path / "d"
    args = ["--preset", "robot-83g", "--vary", "m_total_kg=0.07,0.1", "--measure", "barrier"]
    args += ["--resolution-deg", "10", "--out", str(out), "--json"]
    first = _invoke(args)
    assert first.exit_code == 0, first.stderr
    again = _invoke(args)
    assert again.stdout == first.stdout
    plain = _invoke(args[:-1])
    assert "0 points computed, 2 reused" in plain.stdout
    before = listing(tmp_path)
    other = _invoke([*args[:-3], "--resolution-deg", "5", "--out", str(out)][2:] + args[:2])
    assert_one_error_line(other.exit_code, other.stderr, "holds another design map")
    assert listing(tmp_path) == before


def test_p_right_is_the_sweeps_p_right_of_that_cell(tmp_path):
    m_args = ["--preset", "robot-83g", "--trials", "2", "--hold-s", "0.4", "--seed", "3"]
    res = _invoke(
        [*m_args, "--vary", "mu=0.2,0.24096385542168675", "--measure", "p_right"]
        + ["--theta-deg", "55", "--omega-wing-deg-s", "25", "--out", str(tmp_path / "d")]
        + ["--json", "--workers", "2"]
    )
    assert res.exit_code == 0, res.stderr
    rows = json.loads(res.stdout)
    sweep = runner.invoke(
        app,
        ["sweep", "symmetric", *m_args, "--theta-deg", "55", "--omega-deg-s", "25"]
        + ["--out", str(tmp_path / "s"), "--json"],
    )
    assert sweep.exit_code == 0, sweep.stderr
    assert rows[1]["p_right"] == json.loads(sweep.stdout)["cells"][0]["p_right"]
    assert set(rows[0]) == {"mu", "p_right"}


@pytest.mark.parametrize(
    ("args", "fragment"),
    [
        (["--vary", "eps=0.1,0.2", "--measure", "speed"], "--measure"),
        (["--vary", "mass=1,2", "--measure", "theta_req"], "unknown field 'mass'"),
        (["--measure", "theta_req"], "--vary"),
        (["--vary", "eps=0.1", "--vary", "eps=0.2", "--measure", "dz_min"], "must differ"),
        (
            ["--vary", "eps=0.1", "--vary", "mu=0.1", "--vary", "L_m=0.1", "--measure", "dz_min"],
            "once or twice",
        ),
        (["--vary", "eps=0.1,3", "--measure", "theta_req"], "eps=3: eps must be in"),
        (
            ["--preset", "robot-83g", "--vary", "eps=0.1", "--measure", "p_right"]
            + ["--theta-deg", "80"],
            "--theta-deg must be in (0, theta_wing_max]",
        ),
        (["--vary", "eps=0.1", "--measure", "barrier", "--resolution-deg", "7"], "divide 90"),
    ],
)
def test_design_refuses_bad_input_and_writes_nothing(tmp_path, args, fragment):
    res = _invoke([*args, "--out", str(tmp_path / "d")])
    assert_one_error_line(res.exit_code, res.stderr, fragment)
    assert listing(tmp_path) == []


def test_plot_redraws_a_design_folder(tmp_path):
    out = tmp_path / "d"
    res = _invoke(["--vary", "eps=0.1:0.2:0.05", "--measure", "theta_req", "--out", str(out)])
    assert res.exit_code == 0, res.stderr
    res = runner.invoke(app, ["plot", str(out), "--out", str(tmp_path / "p"), "--json"])
    assert res.exit_code == 0, res.stderr
    names = sorted(p.name for p in (tmp_path / "p").iterdir())
    assert names == ["design_map.png", "summary.html", "summary.md"]
    md = (tmp_path / "p" / "summary.md").read_text()
    assert "| eps | theta_req_deg |" in md and "the base design has eps = 0.17" in md
