"""The planar quasi-static analysis (docs/planar.md): closed forms, the study's analytic forms, a plain
reference implementation, convergence in the arc sampling, random convex shapes, validation."""

from __future__ import annotations

import math

import numpy as np
import planar_reference as ref
import pytest
from hypothesis import HealthCheck, assume, given, settings
from hypothesis import strategies as st
from scipy.spatial import ConvexHull

from selfright import presets
from selfright.errors import InputError
from selfright.geometry.shape import SagittalSection, sagittal_section
from selfright.models import convex_hull, planar, section_outline
from selfright.report import figures

PRESETS = ("study-planar-robot", "cockroach", "robot-83g", "robot-100g")
DEG = math.pi / 180.0


@pytest.fixture(scope="module")
def results() -> dict[str, planar.PlanarResult]:
    return {name: planar.analyse(presets.get(name)) for name in PRESETS}


def rotate(section: SagittalSection, p: np.ndarray, t: np.ndarray) -> np.ndarray:
    """Point ``p`` of the wing at wing angles ``t``: shape (n_t, 2) (docs/planar.md rotation)."""
    hx, hz = section.hinge
    rx, rz = p[0] - hx, p[1] - hz
    return np.stack(
        [hx + rx * np.cos(t) + rz * np.sin(t), hz - rx * np.sin(t) + rz * np.cos(t)], axis=-1
    )


# ---------------------------------------------------------------------------------------------
# Closed form: a bare rectangle (its wing degenerate, inside the body at the hinge)


def rectangle(wing: str, l: float = 0.10, h: float = 0.04) -> tuple[SagittalSection, np.ndarray]:
    hinge = np.array([-0.04, 0.022])
    if wing == "square":  # a strictly convex wing: the Graham-scan path
        wing_pts = hinge + 1e-4 * np.array([[-1.0, -1.0], [1.0, -1.0], [1.0, 1.0], [-1.0, 1.0]])
    else:  # every wing point at the hinge: the general monotone-chain path
        wing_pts = np.repeat(hinge[None, :], 4, axis=0)
    com_body = np.array([-0.06, 0.015])
    section = SagittalSection(
        body=np.array([[-l, 0.0], [0.0, 0.0], [0.0, h], [-l, h]]),
        wing=wing_pts,
        hinge=hinge,
        com_body=com_body,
        com_wing=hinge.copy(),
        m_body=1.0,
        m_wings=0.25,
        L=l,
    )
    return section, (1.0 * com_body + 0.25 * hinge) / 1.25


@pytest.mark.parametrize("wing", ["square", "point"])
def test_bare_rectangle_matches_its_closed_form(wing):
    l, h = 0.10, 0.04
    section, c = rectangle(wing, l, h)
    res = planar.analyse_section(section, planar.theta_wing_grid(5 * DEG), name="rectangle")
    # Resting on each face: upside down (top), nose down (front), upright, tail down (rear).
    want_theta = np.array([-90.0, 0.0, 90.0, 180.0]) * DEG
    want_h = np.array([h - c[1], -c[0], c[1], l + c[0]])
    for k in range(len(res.theta_wing)):
        s = res.states.at(k)
        np.testing.assert_allclose(s.theta_body, want_theta, atol=1e-12)
        np.testing.assert_allclose(s.com_height, want_h, atol=1e-12)
        assert s.contact_names == ["body"] * 4
        assert list(s.upright) == [False, False, True, False]
    # It never leaves its back: the path stays upside down, and the barrier is the roll over
    # the front-top corner and then the front-bottom corner.
    np.testing.assert_allclose(res.path.theta_body, -90.0 * DEG, atol=1e-12)
    assert res.theta_req is None
    z_req = max(math.hypot(c[0], c[1] - h), math.hypot(c[0], c[1]))
    np.testing.assert_allclose(res.z_overturn, h - c[1], atol=1e-12)
    np.testing.assert_allclose(res.z_right, c[1], atol=1e-12)
    np.testing.assert_allclose(res.z_req, z_req, atol=1e-12)
    assert res.dz_min == pytest.approx(z_req - (h - c[1]), abs=1e-12)
    assert res.dz_shell == pytest.approx(z_req - (h - c[1]), abs=1e-12)
    assert res.dz_min_over_L == pytest.approx(res.dz_min / l)


# ---------------------------------------------------------------------------------------------
# The plain-Python reference


def assert_matches_reference(res: planar.PlanarResult, rr: dict) -> None:
    if rr["theta_req"] is None:
        assert res.theta_req is None
    else:
        assert res.theta_req == pytest.approx(rr["theta_req"], abs=1e-9)
    for key in ("z_overturn", "z_right", "z_req", "dz"):
        np.testing.assert_allclose(getattr(res, key), rr[key], atol=1e-9, rtol=0, err_msg=key)
    assert res.dz_min == pytest.approx(rr["dz_min"], abs=1e-9)
    assert res.dz_shell == pytest.approx(rr["dz_shell"], abs=1e-9)
    np.testing.assert_allclose(res.path.theta_body, rr["theta_body"], atol=1e-9, rtol=0)
    np.testing.assert_allclose(res.path.com_height, rr["com_height"], atol=1e-9, rtol=0)
    assert list(res.path.contact) == rr["contact"]
    assert list(res.path.upright) == rr["upright"]
    for k, states in enumerate(rr["states"]):
        mine = res.states.at(k)
        theirs = sorted(states, key=lambda s: s["theta"])
        assert len(mine.theta_body) == len(theirs), k
        np.testing.assert_allclose(mine.theta_body, [s["theta"] for s in theirs], atol=1e-9)
        np.testing.assert_allclose(mine.com_height, [s["height"] for s in theirs], atol=1e-9)
        assert list(mine.contact) == [s["contact"] for s in theirs]
        assert list(mine.upright) == [s["upright"] for s in theirs]


@pytest.mark.parametrize("name", PRESETS)
def test_fast_code_equals_the_plain_reference(name, results):
    res = results[name]
    section = sagittal_section(presets.get(name), planar.DEFAULT_N_ARC)
    rr = ref.analyse(section, list(res.theta_wing), planar.DEFAULT_DZ_LIMIT)
    assert_matches_reference(res, rr)


@pytest.mark.parametrize("wing", ["square", "point"])
def test_reference_agrees_on_the_rectangle(wing):
    section, _ = rectangle(wing)
    grid = planar.theta_wing_grid(15 * DEG)
    res = planar.analyse_section(section, grid)
    assert_matches_reference(res, ref.analyse(section, list(grid), planar.DEFAULT_DZ_LIMIT))


def test_map_cells_equal_the_reference_and_single_analyses():
    m = presets.get("study-planar-robot")
    eps, mus = np.array([0.05, 0.12, 0.17, 0.26]), np.array([0.05, 0.3, 0.5])
    step = 2 * DEG
    fig9 = planar.morphology_map(m, eps_values=eps, mu_values=mus, n_arc=48, step=step)
    grid = planar.theta_wing_grid(step)
    for i, e in enumerate(eps):
        for j, u in enumerate(mus):
            cell = m.replace(eps=float(e), mu=float(u))
            rr = ref.analyse(sagittal_section(cell, 48), list(grid), planar.DEFAULT_DZ_LIMIT)
            want = math.nan if rr["theta_req"] is None else rr["theta_req"]
            np.testing.assert_allclose(fig9.theta_req[i, j], want, atol=1e-9)
            assert fig9.dz_min[i, j] == pytest.approx(rr["dz_min"], abs=1e-9)
            assert fig9.dz_shell[i, j] == pytest.approx(rr["dz_shell"], abs=1e-9)
            one = planar.analyse(cell, n_arc=48, step=step)
            assert one.dz_min == pytest.approx(fig9.dz_min[i, j], abs=1e-12)


# ---------------------------------------------------------------------------------------------
# The study's analytic forms (docs/planar.md numerical notes)


@pytest.mark.parametrize("name", PRESETS)
def test_analytic_z_right_and_z_req(name, results):
    m, res = presets.get(name), results[name]
    s = sagittal_section(m, planar.DEFAULT_N_ARC)
    t = res.theta_wing
    com = (s.m_body * s.com_body + s.m_wings * rotate(s, s.com_wing, t)) / (s.m_body + s.m_wings)
    # z_right is the mass-weighted CoM height while no wing point reaches below the underside.
    wing_low = np.stack([rotate(s, p, t)[:, 1] for p in s.wing]).min(axis=0)
    above = wing_low >= -1e-12
    assert above[t <= 90 * DEG].all()
    np.testing.assert_allclose(res.z_right[above], com[above, 1], atol=1e-12, rtol=0)
    assert np.all(res.z_right[~above] > com[~above, 1])
    # z_req is the larger distance from the CoM to the front-bottom body corner and to the front
    # wing tip (the arc's end at the cut), before righting and within the joint range. Where the
    # body stands taller than the shell (the cockroach), its top-front corner is a third pivot:
    # it counts where it is a vertex of the hull (found with scipy).
    tip = rotate(s, s.wing[-2], t)
    wing = np.stack([rotate(s, p, t) for p in s.wing], axis=1)  # (n_t, n_wing, 2)
    top_front = np.zeros(len(t))
    applies = (t <= 75 * DEG) & ~res.righted
    applies[1::3] = False  # every third wing angle is enough
    for k in np.flatnonzero(applies):
        if 2 in ConvexHull(np.vstack([s.body, wing[k]])).vertices:
            top_front[k] = math.hypot(com[k, 0], com[k, 1] - m.h_body)
    assert applies.sum() > 100
    analytic = np.maximum.reduce(
        [np.hypot(com[:, 0], com[:, 1]), np.hypot(*(com - tip).T), top_front]
    )
    np.testing.assert_allclose(res.z_req[applies], analytic[applies], atol=1e-12, rtol=0)


# ---------------------------------------------------------------------------------------------
# Arc sampling


@pytest.mark.parametrize("name", PRESETS)
def test_theta_req_converges_when_the_arc_sampling_doubles(name, results):
    fine = planar.analyse(presets.get(name), n_arc=2 * planar.DEFAULT_N_ARC)
    coarse = results[name]
    assert (fine.theta_req is None) == (coarse.theta_req is None)
    if fine.theta_req is not None:
        assert abs(fine.theta_req - coarse.theta_req) < 0.5 * DEG
    assert abs(fine.dz_min - coarse.dz_min) < 1e-3 * coarse.L


@pytest.mark.slow
def test_theta_req_converges_over_the_whole_fig9_map():
    m = presets.get("study-planar-robot")
    coarse = planar.morphology_map(m)
    fine = planar.morphology_map(m, n_arc=2 * planar.DEFAULT_N_ARC)
    np.testing.assert_array_equal(np.isnan(coarse.theta_req), np.isnan(fine.theta_req))
    assert np.nanmax(np.abs(coarse.theta_req - fine.theta_req)) < 0.5 * DEG


# ---------------------------------------------------------------------------------------------
# Invariants over every preset


@pytest.mark.parametrize("name", PRESETS)
def test_invariants(name, results):
    res = results[name]
    st_, path = res.states, res.path
    assert np.all(st_.com_height > 0)
    assert np.all((st_.theta_body > -math.pi) & (st_.theta_body <= math.pi))
    np.testing.assert_allclose(st_.theta_body[st_.upright], math.pi / 2, atol=1e-9)
    assert np.all(np.bincount(st_.wing_index, minlength=len(res.theta_wing)) >= 1)
    for k in range(0, len(res.theta_wing), 7):  # the path rests in one of the stable states
        here = st_.at(k)
        assert np.min(np.abs(here.theta_body - path.theta_body[k])) == 0.0
    pre = ~res.righted
    assert np.all(res.dz[pre] >= 0) and np.all(res.dz[~pre] == 0)
    assert np.all(res.z_req[pre] >= res.z_overturn[pre])
    assert np.all(np.isfinite(res.z_right))
    assert res.dz_shell == res.dz[0]
    limited = res.theta_wing <= res.dz_limit + 1e-12
    assert res.dz_min == res.dz[limited].min()
    if res.theta_req is not None:
        k = int(np.argmax(path.upright))
        assert res.theta_req == res.theta_wing[k]
        assert path.contact[k] in (1, 2)  # the body rests on the ground


def test_mu_moves_only_the_com():
    m = presets.get("study-planar-robot")
    a, b = planar.analyse(m, step=3 * DEG), planar.analyse(m.replace(mu=0.0), step=3 * DEG)
    # With massless wings the CoM stays at the body's centre, so upright its height is h/2.
    np.testing.assert_allclose(b.z_right[b.theta_wing <= 90 * DEG], m.h_body / 2, atol=1e-12)
    assert not np.allclose(a.z_right, b.z_right)


# ---------------------------------------------------------------------------------------------
# Random convex shapes (Hypothesis)

coords = st.floats(-1.0, 1.0, allow_nan=False, allow_infinity=False)
point_sets = st.lists(st.tuples(coords, coords), min_size=3, max_size=25)
weights = st.lists(st.floats(0.01, 1.0), min_size=25, max_size=25)


@settings(max_examples=120, deadline=None, suppress_health_check=[HealthCheck.too_slow])
@given(point_sets, weights)
def test_random_shapes_rest_in_local_minima(pts, w):
    p = np.array(pts)
    assume(ConvexHull(p, qhull_options="QJ").volume > 0.05)
    hull = ConvexHull(p)
    assume(hull.volume > 0.05)
    wv = np.array(w[: len(p)])
    c = (wv[:, None] * p).sum(0) / wv.sum()
    theta, height = planar.shape_stable_states(p, c)
    assert theta.size >= 1
    np.testing.assert_allclose(planar.com_height(p, c, theta), height, atol=1e-12)
    for d in (1e-7, -1e-7):
        assert np.all(planar.com_height(p, c, theta + d) >= height - 1e-13)
    # Every minimum of h on a fine grid lies next to a stable state.
    grid = np.linspace(-math.pi, math.pi, 4001)[:-1]
    hg = planar.com_height(p, c, grid)
    is_min = (hg < np.roll(hg, 1) - 1e-12) & (hg < np.roll(hg, -1) - 1e-12)
    step = grid[1] - grid[0]
    for g in grid[is_min]:
        gap = np.abs(np.mod(theta - g + math.pi, 2 * math.pi) - math.pi)
        assert gap.min() <= 2 * step


def boundary_distance(q: np.ndarray, poly: np.ndarray) -> np.ndarray:
    """Distance of each point q (n, 2) to the boundary of the closed polygon ``poly``."""
    a, b = poly, np.roll(poly, -1, axis=0)
    ab = b - a
    lam = np.clip(((q[:, None] - a) * ab).sum(-1) / np.maximum((ab**2).sum(-1), 1e-300), 0, 1)
    return np.linalg.norm(q[:, None] - (a + lam[..., None] * ab), axis=-1).min(axis=1)


@settings(max_examples=120, deadline=None)
@given(point_sets)
def test_batched_hull_equals_scipy(pts):
    p = np.array(pts)
    assume(ConvexHull(p, qhull_options="QJ").volume > 1e-3)
    scale = float(np.ptp(p, axis=0).max())
    idx, count = convex_hull.hull_batch(
        p[None, :, 0], p[None, :, 1], np.array([convex_hull.TOL_CROSS * scale**2])
    )
    mine = p[idx[0, : count[0]]]
    theirs = p[ConvexHull(p).vertices]
    # The same polygon, up to points that coincide or are collinear within the tolerances.
    assert boundary_distance(mine, theirs).max() <= 1e-9 * scale
    assert boundary_distance(theirs, mine).max() <= 1e-9 * scale
    # Counter-clockwise: positive signed area.
    area = 0.5 * np.sum(mine[:, 0] * np.roll(mine[:, 1], -1) - np.roll(mine[:, 0], -1) * mine[:, 1])
    assert area > 0


@pytest.mark.parametrize("name", PRESETS)
def test_graham_scan_on_the_wing_equals_the_monotone_chain(name):
    s = sagittal_section(presets.get(name), planar.DEFAULT_N_ARC)
    geom = section_outline.SectionOutlines.stack([s])
    grid = planar.theta_wing_grid(DEG)
    x, z = geom.points(grid)
    x, z = x[0], z[0]
    tol = np.full(len(grid), planar.TOL_CROSS * s.L**2)
    fast = convex_hull.hull_wing_body(geom, grid, x, z)
    assert fast is not None
    slow = convex_hull.hull_batch(x, z, tol)
    np.testing.assert_array_equal(fast[1], slow[1])

    def corners(h: tuple[np.ndarray, np.ndarray], k: int) -> set[tuple[float, float]]:
        return {(round(x[k, i], 12), round(z[k, i], 12)) for i in h[0][k, : h[1][k]]}

    for k in range(len(grid)):
        assert corners(fast, k) == corners(slow, k)


@settings(max_examples=15, deadline=None)
@given(st.floats(0.03, 0.3), st.floats(0.0, 0.6), st.floats(0.004, 0.02))
def test_random_morphologies_keep_the_invariants(eps, mu, z_hinge):
    m = presets.get("study-planar-robot").replace(eps=eps, mu=mu, z_hinge=z_hinge)
    res = planar.analyse(m, n_arc=40, step=4 * DEG)
    for k in range(len(res.theta_wing)):
        assert np.min(np.abs(res.states.at(k).theta_body - res.path.theta_body[k])) == 0.0
    assert np.all(res.dz[~res.righted] >= 0)
    assert res.dz_min >= 0 and res.dz_shell >= res.dz_min


# ---------------------------------------------------------------------------------------------
# Side views and figure data


def test_side_views_enclose_every_point():
    m = presets.get("robot-83g")
    for v in planar.side_views(m, np.array([0.0, 40.0, 75.0, 150.0]) * DEG):
        pts = np.vstack([v.body, v.wing, v.com[None]])
        h = v.hull
        e = np.roll(h, -1, axis=0) - h
        cross = e[None, :, 0] * (pts[:, None, 1] - h[None, :, 1]) - e[None, :, 1] * (
            pts[:, None, 0] - h[None, :, 0]
        )
        assert np.all(cross >= -1e-12)
        assert v.body.shape == (4, 2) and v.wing.shape == (planar.DEFAULT_N_ARC + 1, 2)


def test_figures_show_the_results(results):
    res = results["study-planar-robot"]
    fig = figures.stable_state_map(res)
    ax = fig.axes[0]
    shown = sum(len(c.get_offsets()) for c in ax.collections)
    assert shown == len(res.states.theta_body)
    path_line = [ln for ln in ax.lines if ln.get_label() == "quasi-static path"][0]
    y = path_line.get_ydata()
    np.testing.assert_allclose(y[np.isfinite(y)], np.degrees(res.path.theta_body))
    fig = figures.com_height_curves(res)
    lines = {ln.get_label(): ln for ln in fig.axes[0].lines}
    np.testing.assert_allclose(lines[r"$z_\mathrm{right}$"].get_ydata(), res.z_right * 100)
    fig9 = planar.morphology_map(
        presets.get("study-planar-robot"),
        eps_values=[0.08, 0.17],
        mu_values=[0.05, 0.2],
        n_arc=40,
        step=2 * DEG,
    )
    marks = {n: presets.get(n) for n in ("study-planar-robot", "cockroach")}
    fig = figures.morphology_map(fig9, marks)
    stars = [ln for ln in fig.axes[0].lines if ln.get_marker() == "*"]
    ys = sorted(float(s.get_ydata()[0]) for s in stars)
    want = sorted([math.degrees(fig9.theta_req[1, 1]), math.degrees(fig9.theta_req[0, 0])])
    np.testing.assert_allclose(ys, want)
    fig = figures.side_view(planar.side_views(presets.get("cockroach"), [0.0, 1.0]))
    assert len(fig.axes) == 2


def test_map_rows_are_eps_major_with_none_for_never():
    fig9 = planar.morphology_map(
        presets.get("study-planar-robot"),
        eps_values=[0.1, 0.2],
        mu_values=[0.1, 0.5],
        n_arc=40,
        step=3 * DEG,
    )
    rows = fig9.rows()
    assert [(r["eps"], r["mu"]) for r in rows] == [(0.1, 0.1), (0.1, 0.5), (0.2, 0.1), (0.2, 0.5)]
    assert rows[1]["theta_req"] is None  # mu = 0.5 never rights within 180 deg
    assert rows[0]["theta_req"] == pytest.approx(fig9.theta_req[0, 0])


# ---------------------------------------------------------------------------------------------
# Bad input (docs/inputs.md)


def one_line_error(fn, *args, match: str, **kwargs) -> None:
    with pytest.raises(InputError, match=match) as info:
        fn(*args, **kwargs)
    assert "\n" not in str(info.value)


@pytest.mark.parametrize(
    "kwargs, match",
    [
        ({"n_arc": 2}, "n_arc"),
        ({"n_arc": 1.5}, "n_arc"),
        ({"n_arc": "64"}, "n_arc"),
        ({"step": 0.0}, "theta_wing_step"),
        ({"step": -1.0}, "theta_wing_step"),
        ({"step": math.nan}, "theta_wing_step"),
        ({"end": 4.0}, "theta_wing_end"),
        ({"end": math.inf}, "theta_wing_end"),
        ({"dz_limit": -0.1}, "dz_limit"),
        ({"dz_limit": 3.5}, "dz_limit"),
        ({"dz_limit": math.nan}, "dz_limit"),
    ],
)
def test_analyse_rejects_bad_input(kwargs, match):
    one_line_error(planar.analyse, presets.get("cockroach"), match=match, **kwargs)


@pytest.mark.parametrize(
    "eps, mu, match",
    [
        ([], None, "eps must not be empty"),
        ([0.1, math.nan], None, "eps"),
        ([0.0, 0.1], None, "eps must be in"),
        ([-0.1], None, "eps must be in"),
        ([0.2, 0.1], None, "strictly increasing"),
        ([[0.1, 0.2]], None, "1-D"),
        (None, [], "mu must not be empty"),
        (None, [0.1, 1.0], "mu must be in"),
        (None, [-0.01], "mu must be in"),
        (None, [0.1, 0.1], "distinct"),
        (None, ["a"], "mu"),
        (None, [math.inf], "mu"),
    ],
)
def test_map_rejects_bad_grids(eps, mu, match):
    one_line_error(
        planar.morphology_map,
        presets.get("study-planar-robot"),
        eps_values=eps,
        mu_values=mu,
        match=match,
    )


@settings(max_examples=40, deadline=None)
@given(st.one_of(st.floats(max_value=-1e-300), st.floats(min_value=1.0), st.just(math.nan)))
def test_any_mu_outside_the_unit_interval_is_refused(mu):
    one_line_error(
        planar.morphology_map,
        presets.get("study-planar-robot"),
        eps_values=[0.1],
        mu_values=[mu],
        match="mu",
    )


@pytest.mark.parametrize(
    "args, match",
    [
        ((0.0, 0.3, 0.01), "eps_min"),
        ((0.1, 0.05, 0.01), "eps_max must be >= eps_min"),
        ((0.02, 0.3, 0.0), "eps_step"),
        ((0.02, 0.3, -0.01), "eps_step"),
        ((math.nan, 0.3, 0.01), "eps_min"),
        ((0.02, 0.3, 1e-7), "at most 10000"),
    ],
)
def test_eps_grid_rejects_bad_input(args, match):
    one_line_error(planar.eps_grid, *args, match=match)


def test_eps_grid_values():
    g = planar.eps_grid(*planar.MAP_EPS)
    assert len(g) == 29 and g[0] == 0.02 and g[-1] == 0.3 and 0.17 in g


@pytest.mark.parametrize(
    "grid, match",
    [
        ([0.1, 0.2], "start at 0"),
        ([0.0, 0.2, 0.1], "increase strictly"),
        ([0.0, 4.0], r"\[0, pi\]"),
        ([0.0, math.nan], "theta_wing"),
        ([], "theta_wing"),
    ],
)
def test_analyse_section_rejects_bad_grids(grid, match):
    section, _ = rectangle("square")
    one_line_error(planar.analyse_section, section, grid, match=match)


def test_analyse_section_rejects_bad_sections():
    import dataclasses

    section, _ = rectangle("square")
    for change, match in (
        ({"body": section.body[:3]}, "section.body must have shape"),
        ({"m_body": 0.0, "m_wings": 0.0}, "must be > 0 kg"),
        ({"m_wings": -1.0}, "section.m_wings"),
        ({"L": 0.0}, "section.L"),
        ({"com_body": np.array([math.nan, 0.0])}, "section.com_body"),
    ):
        one_line_error(planar.analyse_section, dataclasses.replace(section, **change), match=match)


def test_shape_functions_reject_bad_input():
    one_line_error(planar.shape_stable_states, [[0, 0], [1, 0]], [0, 0], match="points")
    one_line_error(
        planar.shape_stable_states, [[0, 0], [1, 0], [2, 0]], [0.5, 0], match="positive area"
    )
    one_line_error(planar.shape_stable_states, [[0, 0], [1, 0], [0, 1]], [0.1], match="com")
    one_line_error(
        planar.com_height, [[0, 0], [1, 0], [0, math.nan]], [0.1, 0.1], 0.0, match="points"
    )
    one_line_error(planar.side_views, presets.get("cockroach"), [0.0, 3.5], match="theta_wing")
    one_line_error(planar.side_views, presets.get("cockroach"), [], match="theta_wing")


# ---------------------------------------------------------------------------------------------
# The module split and the deprecated names (docs/planar.md)


def test_the_split_modules_are_re_exported_by_planar():
    from selfright.models import morphology_map, planar_grid, stable_states

    assert planar.morphology_map is morphology_map.morphology_map
    assert planar.MorphologyMap is morphology_map.MorphologyMap
    assert planar.StableStates is stable_states.StableStates
    assert planar.check_size is planar_grid.check_size
    assert planar.TOL_CROSS == convex_hull.TOL_CROSS
    assert all(hasattr(planar, name) for name in planar.__all__)


@pytest.mark.parametrize(
    "old, new",
    [
        ("sweep_eps_mu", None),
        ("MorphologySweep", "MorphologyMap"),
        ("SWEEP_EPS", "MAP_EPS"),
        ("SWEEP_MU", "MAP_MU"),
    ],
)
def test_the_old_map_names_warn_and_forward(old, new):
    with pytest.warns(DeprecationWarning, match=old):
        value = getattr(planar, old)
    if new is not None:
        assert value is getattr(planar, new)
    with pytest.raises(AttributeError):
        planar.no_such_name  # noqa: B018


def test_the_old_sweep_function_keeps_its_positional_parameters():
    m = presets.get("study-planar-robot")
    with pytest.warns(DeprecationWarning, match="morphology_map"):
        old = planar.sweep_eps_mu(m, [0.1, 0.2], [0.1, 0.3], 40, 5 * DEG)
    new = planar.morphology_map(
        m, eps_values=[0.1, 0.2], mu_values=[0.1, 0.3], n_arc=40, step=5 * DEG
    )
    np.testing.assert_array_equal(old.theta_req, new.theta_req)
    np.testing.assert_array_equal(old.dz_min, new.dz_min)


def test_the_old_report_names_warn_and_forward():
    from selfright.report import planar_section

    with pytest.warns(DeprecationWarning, match="morphology_map"):
        assert figures.morphology_sweep is figures.morphology_map
    with pytest.warns(DeprecationWarning, match="map_trend"):
        assert planar_section.sweep_trend is planar_section.map_trend


def test_many_parameters_are_keyword_only():
    import inspect

    for fn, positional in (
        (planar.analyse, 1),
        (planar.analyse_section, 2),
        (planar.morphology_map, 1),
        (planar.check_size, 2),
    ):
        params = list(inspect.signature(fn).parameters.values())
        kinds = [p.kind for p in params]
        assert kinds[:positional] == [inspect.Parameter.POSITIONAL_OR_KEYWORD] * positional
        assert set(kinds[positional:]) == {inspect.Parameter.KEYWORD_ONLY}
