"""The landscape on a slope (docs/landscape.md, "On a slope")."""

from __future__ import annotations

import math

import numpy as np
import pytest
from hypothesis import assume, given, settings
from hypothesis import strategies as st
from scipy.spatial import ConvexHull

from selfright.errors import InputError
from selfright.geometry.orientation import rot_x
from selfright.models import landscape as ls_model
from selfright.models.landscape_slope import (
    ROUTES,
    facet_rests,
    rolling_heights,
    slope_landscape,
    tilt_route,
)

RES = math.radians(2.0)


def _box(a: float, b: float, c: float) -> ls_model.Shape:
    pts = [[sx * a, sy * b, sz * c] for sx in (-1, 1) for sy in (-1, 1) for sz in (-1, 1)]
    return ls_model.point_shape(np.array(pts), np.zeros(3))


def _first_step_climbs(shape: ls_model.Shape, slope: float, direction: float) -> bool:
    """Tilting the upright body a little toward ``direction`` (rad) raises its CoM."""
    axis = np.array([-math.sin(direction), math.cos(direction), 0.0])
    rot = tilt_route(np.eye(3), axis, np.array([0.0, 1e-4]))
    z = rolling_heights(shape, rot, slope=slope, slope_dir=direction)
    return bool(z[1] > z[0])


def test_zero_slope_keeps_the_level_landscape() -> None:
    shape = ls_model.ellipsoid_shape(0.04, 0.03, 0.015)
    level = ls_model.energy_landscape(shape, resolution=RES)
    sl = slope_landscape(shape, slope=0.0, resolution=RES)
    assert sl.level.barrier == level.barrier
    assert np.array_equal(sl.level.z_com, level.z_com)
    assert np.array_equal(sl.level.path, level.path)
    path = sl.routes[-1]
    assert path.name == "level-path"
    assert np.allclose(path.z_com, level.path[:, 2], atol=1e-12)
    assert path.barrier == pytest.approx(level.barrier, abs=1e-12)


@pytest.mark.parametrize("alpha_deg", [5.0, 20.0, 40.0])
def test_cube_routes_match_the_planar_closed_form(alpha_deg: float) -> None:
    """A cube (side s) upside down: over the head downhill, over the tail uphill (the planar
    square's closed forms with the rolling contact), and across the slope cos(a) times the
    level barrier, both ways."""
    s, a = 0.1, math.radians(alpha_deg)
    r2 = s / math.sqrt(2.0)
    sl = slope_landscape(_box(s / 2, s / 2, s / 2), slope=a, resolution=math.radians(1.0))
    got = {r.name: r.barrier for r in sl.routes}
    assert got["over-head"] == pytest.approx(r2 * (1 - math.cos(math.pi / 4 - a)), rel=1e-9)
    up = r2 + s * math.sin(a) - r2 * math.cos(math.pi / 4 + a)
    assert got["over-tail"] == pytest.approx(up, rel=1e-9)
    across = math.cos(a) * (r2 - s / 2)
    assert got["roll-minus-y"] == pytest.approx(across, rel=1e-9)
    assert got["roll-plus-y"] == pytest.approx(across, rel=1e-9)
    assert sl.best_route == "over-head"


@settings(max_examples=40, deadline=None)
@given(
    a=st.floats(0.01, 0.2),
    b=st.floats(0.01, 0.2),
    c=st.floats(0.01, 0.2),
    across=st.booleans(),
)
def test_box_tips_at_the_closed_form_slope(a: float, b: float, c: float, across: bool) -> None:
    """A box resting on a face tips at tan(slope) = (half its width along the slope) / (CoM
    height): by the exact contact test and by the first rolling step of the model."""
    half = b if across else a
    tip = math.atan(half / c)
    if tip >= math.radians(59.0):
        return
    box, direction = _box(a, b, c), (math.pi / 2 if across else 0.0)
    for factor, rests in ((1.0 - 1e-3, True), (1.0 + 1e-3, False)):
        slope = tip * factor
        assert facet_rests(box, np.eye(3), slope=slope, slope_dir=direction) == rests
        assert _first_step_climbs(box, slope, direction) == rests


def _ray_exit(poly: np.ndarray, origin: np.ndarray, d: np.ndarray) -> float:
    """Distance from ``origin`` (inside the convex polygon) along unit ``d`` to its boundary."""
    best = math.inf
    for p, q in zip(poly, np.roll(poly, -1, axis=0), strict=True):
        e = q - p
        den = d[0] * e[1] - d[1] * e[0]
        if abs(den) < 1e-15:
            continue
        w = p - origin
        t = (w[0] * e[1] - w[1] * e[0]) / den
        u = (w[0] * d[1] - w[1] * d[0]) / den
        if t > 0 and -1e-12 <= u <= 1 + 1e-12:
            best = min(best, t)
    return best


@settings(max_examples=40, deadline=None)
@given(
    seed=st.integers(0, 2**31 - 1),
    direction=st.floats(-math.pi, math.pi),
    fraction=st.floats(0.05, 0.95),
)
def test_sampled_polyhedron_rests_on_its_facet_below_the_tipping_angle(
    seed: int, direction: float, fraction: float
) -> None:
    """Random points above a random convex facet (z = 0): on a slope below the facet's
    tipping angle toward the downhill direction the body rests on it, above it does not."""
    rng = np.random.default_rng(seed)
    ang = np.sort(rng.uniform(0.0, 2 * math.pi, 7))
    rad = rng.uniform(0.05, 0.1, 7)
    facet = np.column_stack([rad * np.cos(ang), rad * np.sin(ang)])
    top = np.column_stack([rng.uniform(-0.04, 0.04, (30, 2)), rng.uniform(0.01, 0.06, 30)])
    pts = np.vstack([np.column_stack([facet, np.zeros(7)]), top])
    # The CoM above the facet's convex hull: between its vertices' mean and a vertex.
    hull = facet[ConvexHull(facet).vertices]
    middle = hull.mean(axis=0)
    com = np.array([*(middle + fraction * (hull[0] - middle)), float(rng.uniform(0.002, 0.008))])
    try:
        shape = ls_model.point_shape(pts, com)
    except InputError:  # the CoM above the facet but outside the body's hull: not a body
        assume(False)
    d = np.array([math.cos(direction), math.sin(direction)])
    tip = math.atan(_ray_exit(hull, com[:2], d) / com[2])
    if tip >= math.radians(59.0) or tip < 1e-3:
        return
    assert facet_rests(shape, np.eye(3), slope=0.99 * tip, slope_dir=direction)
    assert not facet_rests(shape, np.eye(3), slope=1.01 * tip, slope_dir=direction)


def test_upside_down_on_a_slope_flips_the_heading_over_the_head() -> None:
    """Pitching over the head turns the heading by 180 deg; rolling over the side keeps it."""
    start = rot_x(math.pi)
    head = tilt_route(start, np.array([0.0, 1.0, 0.0]), np.array([math.pi]))[0]
    side = tilt_route(start, np.array([1.0, 0.0, 0.0]), np.array([math.pi]))[0]
    assert head[:, 0] @ np.array([1.0, 0.0, 0.0]) == pytest.approx(-1.0)
    assert side[:, 0] @ np.array([1.0, 0.0, 0.0]) == pytest.approx(1.0)


@pytest.mark.parametrize("slope", [-0.01, math.radians(60.0), math.nan])
def test_bad_slope(slope: float) -> None:
    with pytest.raises(InputError):
        slope_landscape(_box(0.05, 0.04, 0.02), slope=slope, resolution=RES)


def test_landscape_cli_on_a_slope() -> None:
    import json

    from typer.testing import CliRunner

    from selfright.cli.app import app

    runner = CliRunner()
    base = ["landscape", "--preset", "robot-83g", "--resolution-deg", "5", "--json"]
    level = json.loads(runner.invoke(app, base).stdout)
    res = runner.invoke(app, [*base, "--slope-deg", "15", "--slope-dir-deg", "90"])
    assert res.exit_code == 0, res.stderr
    doc = json.loads(res.stdout)
    assert {k: v for k, v in doc.items() if not k.startswith("slope_")} == level
    assert doc["slope_dir_deg"] == 90.0 and doc["slope_best_route"] in (
        "over-head",
        "over-tail",
        "roll-minus-y",
        "roll-plus-y",
        "level-path",
    )
    routes = [f"slope_barrier_{r.replace('-', '_')}_m" for r in (*ROUTES, "level-path")]
    assert doc["slope_barrier_m"] == min(doc[k] for k in routes)
    for bad in (["--slope-deg", "75"], ["--slope-dir-deg", "10"]):
        res = runner.invoke(app, [*base, *bad])
        assert res.exit_code == 2, bad
        assert len(res.stderr.strip().splitlines()) == 1
