"""The planar analysis on a slope (docs/planar.md, "On a slope")."""

from __future__ import annotations

import math

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from selfright import preset
from selfright.errors import InputError
from selfright.geometry.shape import SagittalSection, sagittal_section
from selfright.models import planar
from selfright.models.planar_slope import solve_slope


def _rectangle(w: float, height: float) -> np.ndarray:
    return np.array([[-w / 2, 0.0], [w / 2, 0.0], [w / 2, height], [-w / 2, height]])


def _square_section(s: float) -> SagittalSection:
    """A square body with a massless wing well inside it: the hull is the square."""
    q = s / 8.0
    wing = np.array([[-q, s / 2 - q], [0.0, s / 2 - q], [0.0, s / 2 + q]])
    return SagittalSection(
        body=_rectangle(s, s),
        wing=wing,
        hinge=np.array([0.0, s / 2]),
        com_body=np.array([0.0, s / 2]),
        com_wing=np.array([0.0, s / 2]),
        m_body=1.0,
        m_wings=0.0,
        L=s,
    )


@settings(max_examples=60, deadline=None)
@given(
    w=st.floats(0.01, 1.0),
    h=st.floats(0.01, 1.0),
    facing=st.sampled_from([0.0, math.pi]),
)
def test_rectangle_tips_at_closed_form_slope(w: float, h: float, facing: float) -> None:
    """A rectangle (width w along the slope, CoM h above the face) rests on the face while
    tan(slope) < (w / 2) / h and tips beyond, facing either way."""
    tip = math.atan((w / 2) / h)
    if tip >= math.radians(59.0):
        return
    pts, com = _rectangle(w, 2 * h), np.array([0.0, h])
    for factor, rests in ((1.0 - 1e-6, True), (1.0 + 1e-6, False)):
        theta, _ = planar.shape_stable_states(pts, com, slope=tip * factor, slope_dir=facing)
        assert bool(np.any(np.abs(theta - math.pi / 2) < 1e-9)) == rests


def test_level_slope_keeps_the_level_states() -> None:
    pts, com = _rectangle(0.3, 0.2), np.array([0.02, 0.07])
    level = planar.shape_stable_states(pts, com)
    zero = planar.shape_stable_states(pts, com, slope=0.0, slope_dir=1.0)
    for a, b in zip(level, zero, strict=True):
        assert np.array_equal(a, b)


@pytest.mark.parametrize("name", ["study-planar-robot", "robot-83g"])
def test_sloped_code_at_zero_slope_matches_the_level_analysis(name: str) -> None:
    """The sloped solver run at slope 0 follows the same path as the batched level one."""
    m = preset(name)
    level = planar.analyse(m, step=math.radians(1.0))
    out = solve_slope(
        sagittal_section(m, level.n_arc),
        level.theta_wing,
        slope=0.0,
        slope_dir=0.0,
        dz_limit=level.dz_limit,
    )
    assert np.array_equal(out["path"].theta_body, level.path.theta_body)
    assert np.array_equal(out["path"].upright, level.path.upright)
    assert np.allclose(out["dz"], level.dz, atol=1e-12)
    assert np.allclose(out["z_right"], level.z_right, atol=1e-12)
    assert out["dz_min"] == pytest.approx(level.dz_min, abs=1e-12)
    assert np.array_equal(out["states"].theta_body, level.states.theta_body)


def test_default_slope_is_bit_identical() -> None:
    m = preset("study-planar-robot")
    a = planar.analyse(m, step=math.radians(1.0))
    b = planar.analyse(m, step=math.radians(1.0), slope=0.0, slope_dir=math.pi)
    assert a.theta_req == b.theta_req and a.dz_min == b.dz_min and a.dz_shell == b.dz_shell
    for key in ("dz", "z_overturn", "z_right", "z_req"):
        assert np.array_equal(getattr(a, key), getattr(b, key), equal_nan=True)
    assert np.array_equal(a.path.theta_body, b.path.theta_body)


@pytest.mark.parametrize("alpha_deg", [0.5, 10.0, 30.0])
def test_square_barrier_with_rolling_contact(alpha_deg: float) -> None:
    """A square (side s) upside down rolls over two corners to upright; rolling without
    slipping moves the contact s along the slope per face (closed forms below)."""
    s, a = 0.1, math.radians(alpha_deg)
    r2 = s / math.sqrt(2.0)
    grid = np.array([0.0, 0.1])
    down = planar.analyse_section(_square_section(s), grid, dz_limit=0.1, slope=a)
    up = planar.analyse_section(_square_section(s), grid, dz_limit=0.1, slope=a, slope_dir=math.pi)
    assert down.dz_shell == pytest.approx(r2 * (1 - math.cos(math.pi / 4 - a)), rel=1e-9)
    # Facing uphill the second corner is s sin(a) higher than the first.
    assert up.dz_shell == pytest.approx(r2 + s * math.sin(a) - r2 * math.cos(math.pi / 4 + a))


def test_facing_downhill_eases_righting() -> None:
    m = preset("study-planar-robot")
    step = math.radians(1.0)
    level = planar.analyse(m, step=step)
    down = planar.analyse(m, step=step, slope=math.radians(10.0))
    up = planar.analyse(m, step=step, slope=math.radians(10.0), slope_dir=math.pi)
    assert down.theta_req is not None and up.theta_req is not None
    assert level.theta_req is not None
    assert down.theta_req < level.theta_req < up.theta_req
    assert down.dz_shell < level.dz_shell < up.dz_shell
    assert np.all(down.dz[np.isfinite(down.dz)] >= 0.0)
    assert down.slope == math.radians(10.0) and level.slope == 0.0


def test_across_the_slope_is_level_in_the_plane() -> None:
    """Downhill at 90 deg to the heading has no sagittal component."""
    sa, r = planar.sagittal_slope(math.radians(20.0), math.pi / 2)
    assert abs(sa) < 1e-15 and r == pytest.approx(math.cos(math.radians(20.0)))


@pytest.mark.parametrize("slope", [-0.1, math.radians(60.0), math.inf, math.nan])
def test_bad_slope(slope: float) -> None:
    with pytest.raises(InputError):
        planar.analyse(preset("study-planar-robot"), slope=slope)


def test_statics_cli_on_a_slope() -> None:
    import json

    from typer.testing import CliRunner

    from selfright.cli.app import app

    runner = CliRunner()
    fast = ["statics", "--preset", "study-planar-robot", "--step-deg", "2", "--n-arc", "40"]
    res = runner.invoke(app, [*fast, "--slope-deg", "10", "--facing", "uphill", "--json"])
    assert res.exit_code == 0, res.stderr
    doc = json.loads(res.stdout)
    assert doc["slope_deg"] == 10.0 and doc["slope_dir_deg"] == 180.0
    level = json.loads(runner.invoke(app, [*fast, "--json"]).stdout)
    assert "slope_deg" not in level
    assert doc["theta_req_deg"] > level["theta_req_deg"]
    for bad in (
        ["--slope-deg", "60"],
        ["--slope-deg", "-1"],
        ["--slope-deg", "5", "--facing", "across"],
        ["--slope-deg", "5", "--facing", "uphill", "--slope-dir-deg", "0"],
        ["--facing", "uphill"],
    ):
        res = runner.invoke(app, [*fast, *bad])
        assert res.exit_code == 2, bad
        assert len(res.stderr.strip().splitlines()) == 1
