"""The asymmetric outcome map (docs/roll.md): its data, read back from the figure's artists
(no pixels), against a hand-built sweep summary; and its place in the report's sweep section."""

from __future__ import annotations

import math

import matplotlib.pyplot as plt
import numpy as np
import pytest
from matplotlib.patches import Rectangle

from selfright.experiments.summary import CellSummary, SweepSummary
from selfright.report import figures
from selfright.report.sweep_section import SweepRun, _plots

DEG = math.pi / 180.0
NAMES = ("success", "over_righting", "under_righting", "failure")
# theta_L (rows) x theta_R (columns), 4 trials per cell: (success, over, under, failure, error).
COUNTS = {
    (25, 25): (0, 0, 0, 4, 0),
    (25, 45): (1, 1, 1, 1, 0),
    (25, 65): (0, 0, 3, 0, 1),
    (45, 25): (2, 0, 0, 2, 0),
    (45, 45): (4, 0, 0, 0, 0),
    (45, 65): (0, 2, 0, 1, 1),
}


def _summary() -> SweepSummary:
    cells = []
    for (a, b), c in COUNTS.items():
        outcomes = dict(zip((*NAMES, "error"), c, strict=True))
        scored = c[0] + 0.5 * (c[1] + c[2])
        cells.append(
            CellSummary(
                keys=(("theta_left", a * DEG), ("theta_right", b * DEG)),
                n_trials=4,
                p_right=scored / (4 - c[4]),
                t_right_mean=None,
                t_right_sd=None,
                t_rise_mean=None,
                t_fall_mean=None,
                beta_mean=None,
                outcomes=outcomes,
            )
        )
    return SweepSummary("asymmetric", "robot-100g", 4, ("theta_left", "theta_right"), tuple(cells))


def _by_gid(artists) -> dict[str, object]:
    return {a.get_gid(): a for a in artists if a.get_gid() is not None}


def test_outcome_map_shows_every_cells_four_counts_beside_p_right(tmp_path):
    s = _summary()
    fig = figures.sweep_outcome_map(s)
    ax_p, ax_o = (ax for ax in fig.axes if ax.get_title())
    np.testing.assert_allclose(
        np.asarray(ax_p.collections[0].get_array()).reshape(2, 3), s.grid("p_right")[2]
    )
    rects = _by_gid(p for p in ax_o.patches if isinstance(p, Rectangle))
    labels = _by_gid(ax_o.texts)
    assert len(rects) == 4 * len(COUNTS)
    thetas = (25, 45)
    for (a, b), c in COUNTS.items():
        i, j = thetas.index(a), (25, 45, 65).index(b)
        for name, (col, row), count in zip(
            NAMES, ((0, 1), (1, 1), (0, 0), (1, 0)), c[:4], strict=True
        ):
            gid = f"{name} {i} {j}"
            rect = rects[gid]
            assert rect.get_alpha() == pytest.approx(count / 4)
            # The quadrant of the cell: cells are 20 deg wide, centred on the grid values.
            assert rect.get_x() == pytest.approx(b - 10 + 10 * col)
            assert rect.get_y() == pytest.approx(a - 10 + 10 * row)
            assert rect.get_width() == pytest.approx(10) and rect.get_height() == pytest.approx(10)
            if count:
                assert labels[gid].get_text() == str(count)
            else:
                assert gid not in labels
    crosses = {ln.get_gid() for ln in ax_o.get_lines() if ln.get_gid()}
    assert crosses == {"error 0 2", "error 1 2"}
    legend = [t.get_text() for t in ax_o.get_legend().get_texts()]
    assert legend[:4] == [
        "success (top left)",
        "over-righting (top right)",
        "under-righting (bottom left)",
        "failure (bottom right)",
    ]
    assert "4 trials/cell" in fig.get_suptitle()
    assert figures.save(fig, tmp_path / "outcome_map.png").stat().st_size > 0


def test_outcome_map_sits_beside_the_asymmetric_p_right_map_in_the_report():
    # The figure list needs only the protocol and the heading model's dz, not a sweep result.
    run = SweepRun("asymmetric", "robot-100g", 24, None, np.zeros((2, 3)))  # type: ignore[arg-type]
    tags = [tag for _, tag, _ in _plots(run)]
    assert tags[:3] == ["study", "p_right", "outcome_map"]
    assert _plots(run)[2][0] is figures.sweep_outcome_map


# ---------------------------------------------------------------------------------------------
# Figures that show their data (docs/protocols.md, docs/planar.md, docs/landscape.md)


def _grid_summary(keys, a, b, **fields) -> SweepSummary:
    """One trial per cell over a x b (deg); ``fields`` give arrays (len(a), len(b)), NaN for
    None."""
    cells = []
    for i, x in enumerate(a):
        for j, y in enumerate(b):
            values = {k: (None if np.isnan(v[i][j]) else float(v[i][j])) for k, v in fields.items()}
            base = dict.fromkeys(
                ("p_right", "t_right_mean", "t_right_sd", "t_rise_mean", "t_fall_mean", "beta_mean")
            )
            cells.append(
                CellSummary(
                    keys=((keys[0], x * DEG), (keys[1], y * DEG)),
                    n_trials=1,
                    **{**base, **values},
                    outcomes=dict.fromkeys((*NAMES, "error"), 0),
                )
            )
    return SweepSummary("sweep", "robot-100g", 1, keys, tuple(cells))


def _outside(fig, legend, ax) -> bool:
    """Whether ``legend`` lies wholly outside ``ax`` on the drawn figure."""
    fig.canvas.draw()
    box, frame = legend.get_window_extent(), ax.get_window_extent()
    return not box.overlaps(frame)


def test_the_beta_maps_colour_scale_is_the_datas_range_and_no_success_is_marked_one_way():
    nan = np.nan
    beta = np.radians([[nan, nan, 173.0], [nan, 179.0, 174.0], [172.0, 176.0, 180.0]])
    s = _grid_summary(("theta_left", "theta_right"), (25, 40, 55), (25, 40, 55), beta_mean=beta)
    fig = figures.sweep_beta_map(s)
    ax = fig.axes[0]
    mesh = ax.collections[0]
    assert mesh.get_clim() == pytest.approx((172.0, 180.0))
    marked = _by_gid(p for p in ax.patches if isinstance(p, Rectangle))
    assert set(marked) == {"missing 0 0", "missing 0 1", "missing 1 0"}
    assert all(r.get_hatch() == figures.MISSING_HATCH for r in marked.values())
    labels = _by_gid(ax.texts)
    assert {labels[g].get_text() for g in marked} == {"no\nsuccess"}
    assert "-" not in [t.get_text() for t in ax.texts]  # one way only
    assert figures.data_limits(np.full((2, 2), 5.0)) == (4.0, 6.0)


def test_the_study_map_marks_unreported_cells_as_the_model_map_marks_missing_ones():
    from selfright.report.study_maps import study_comparison

    s = _grid_summary(
        ("theta_left", "theta_right"),
        (25, 50),
        (25, 50),
        p_right=np.array([[0.0, 0.5], [1.0, np.nan]]),
    )
    fig = study_comparison(s)
    study, model = (ax for ax in fig.axes if ax.get_title())
    assert {g for g in _by_gid(study.patches)} == {"missing 0 1", "missing 1 0", "missing 1 1"}
    assert _by_gid(study.texts)["missing 1 1"].get_text() == "not\nreported"
    assert set(_by_gid(model.patches)) == {"missing 1 1"}
    assert _by_gid(model.texts)["missing 1 1"].get_text() == "errors\nonly"


def test_rise_fall_names_a_missing_curve_in_the_panel_and_labels_the_fit():
    nan = np.nan
    rise = np.array([[nan, nan], [1.0, 0.5], [0.9, 0.45]])
    fall = np.array([[nan, nan], [0.3, 0.28], [0.25, 0.24]])
    s = _grid_summary(
        ("theta_wing", "omega_wing"), (40, 50, 60), (25, 125), t_rise_mean=rise, t_fall_mean=fall
    )
    fig = figures.sweep_rise_fall(s)
    for ax in fig.axes:
        labels = [t.get_text() for t in ax.get_legend().get_texts()]
        assert labels[:2] == ["50 deg", "60 deg"] and labels[2].startswith("fit $C/\\omega$")
        assert "40 deg: no curve" in ax.get_title()
        assert _outside(fig, ax.get_legend(), ax)
        assert len(ax.get_lines()) == 3  # two curves and the fit


def test_side_views_draw_the_shell_as_an_outline_over_the_body_and_the_hinge():
    from selfright import presets
    from selfright.models.planar import sagittal_section, side_views

    m = presets.get("robot-100g")
    views = side_views(m, np.radians([0.0, 45.0, 90.0]))
    fig = figures.side_view(views)
    hinge = sagittal_section(m).hinge * 100.0
    for ax, v in zip(fig.axes, views, strict=True):
        filled = [p for p in ax.patches]
        assert len(filled) == 1  # the body box only: the shell is not filled
        np.testing.assert_allclose(filled[0].get_xy()[:4], v.body * 100.0)
        lines = {ln.get_label(): ln for ln in ax.get_lines()}
        np.testing.assert_allclose(lines["wing"].get_xydata()[:-1], v.wing * 100.0)
        np.testing.assert_allclose(lines["hinge"].get_xydata()[0], hinge, atol=1e-9)


def test_the_stable_state_legend_sits_off_the_branches():
    from selfright import presets
    from selfright.models import planar

    res = planar.analyse(presets.get("study-planar-robot"), step=np.radians(5.0))
    fig = figures.stable_state_map(res)
    assert _outside(fig, fig.axes[0].get_legend(), fig.axes[0])


def test_fig9_names_a_mu_without_a_curve_and_keeps_its_legend_off_the_curves():
    from selfright.models.morphology_map import MorphologyMap

    eps, mu = np.array([0.1, 0.2, 0.3]), np.array([0.1, 0.5])
    req = np.radians([[100.0, np.nan], [90.0, np.nan], [80.0, np.nan]])
    dz = np.full((3, 2), 0.01)
    fig9 = MorphologyMap("s", 0.1, eps, mu, req, dz, 2 * dz, np.radians(75.0))
    fig = figures.morphology_map(fig9)
    ax_a, ax_b = fig.axes[:2]
    assert len(ax_a.get_lines()) == 1  # mu = 0.1 only
    note = _by_gid(ax_a.texts)["absent curves"].get_text()
    assert "= 0.5" in note and "0.1" not in note
    (legend,) = fig.legends
    assert [t.get_text() for t in legend.get_texts()] == ["0.1", "0.5"]
    assert _outside(fig, legend, ax_a) and _outside(fig, legend, ax_b)


def test_minima_along_a_valley_are_one_basin_marked_at_its_lowest():
    arc = [(np.radians(p), 0.0, 0.03 + 1e-5 * k) for k, p in enumerate(range(60, 70))]
    minima = np.array([(0.0, 0.0, 0.02), *arc, (0.0, np.radians(100.0), 0.04)])
    groups = figures.minimum_groups(minima, np.radians(3.0))
    assert [g.tolist() for g in groups] == [[0], list(range(1, 11)), [11]]


def test_the_landscape_map_marks_basins_and_says_how_pitch_roll_relate_to_theta_body():
    from selfright.geometry.orientation import theta_body_from_pitch_roll
    from selfright.models import landscape

    shape = landscape.ellipsoid_shape(0.09, 0.065, 0.015)
    ls = landscape.energy_landscape(shape, resolution=np.radians(5.0))
    fig = figures.landscape_map(ls)
    ax = fig.axes[0]
    basins = _by_gid(ax.get_lines())["basins"]
    groups = figures.minimum_groups(ls.minima, figures.BASIN_LINK_CELLS * ls.resolution)
    lowest = np.degrees(ls.minima[[g[0] for g in groups], :2])
    assert len(basins.get_xdata()) == 2 * len(groups)  # each at both torus copies
    np.testing.assert_allclose(basins.get_xdata()[: len(groups)], lowest[:, 0])
    note = _by_gid(fig.texts)["convention"].get_text()
    start = np.degrees(theta_body_from_pitch_roll(ls.start[0], ls.start[1]))
    assert "90 - pitch" in note and "pitch - 90" in note and f"start {start:.0f}" in note
    assert _outside(fig, ax.get_legend(), ax)


def test_the_pitch_roll_drawing_gives_each_states_theta_body():
    from selfright import presets
    from selfright.report.diagrams import PITCH_ROLL_POSES, pitch_roll_figure

    fig = pitch_roll_figure(presets.get("robot-83g"))
    titles = [ax.get_title() for ax in fig.axes if ax.get_title().startswith("(p, r) = (")]
    assert len(titles) == 2 * len(PITCH_ROLL_POSES)
    assert "(p, r) = (0, 0)\ntheta_body = +90" in titles
    assert "(p, r) = (0, 180)\ntheta_body = -90" in titles
    assert "(p, r) = (45, 180)\ntheta_body = -45" in titles


def test_the_frame_strip_times_are_the_trials_events():
    from types import SimpleNamespace

    from selfright.sim.render import FRAME_EVENTS, event_times

    series = SimpleNamespace(t=np.linspace(0.0, 2.0, 201), t_open_start=0.1, t_open_end=0.6)
    metrics = SimpleNamespace(t_vertical=0.5, t_fall=0.3)
    times = event_times(SimpleNamespace(series=series, metrics=metrics))  # type: ignore[arg-type]
    assert list(times) == list(FRAME_EVENTS)
    assert times == pytest.approx(
        {"start": 0.1, "rise": 0.3, "vertical": 0.5, "impact": 0.8, "rest": 2.0}
    )
    never = SimpleNamespace(t_vertical=None, t_fall=None)
    times = event_times(SimpleNamespace(series=series, metrics=never))  # type: ignore[arg-type]
    assert times == pytest.approx({"start": 0.1, "rise": 0.35, "rest": 2.0})


def test_save_draws_the_pixels_of_plain_savefig(tmp_path):
    """figures.save shares text measurements between its figures (docs/reproducing.md); the
    pixels are those of matplotlib's own savefig, math text, ticks and layout included."""
    from PIL import Image

    def draw():
        fig, (ax, bx) = plt.subplots(1, 2, figsize=(5.0, 2.5), constrained_layout=True)
        for a in (ax, bx):
            a.plot([0.0, 1.0, 2.0], [1.0, -0.5, 3.0], label=r"$P_\mathrm{right}$")
            a.set_xlabel(r"$\theta_\mathrm{wing}$ (deg)")
            a.set_title("outcomes: trials per cell", fontsize=8)
            a.legend()
        fig.suptitle("robot-83g: symmetric sweep")
        return fig

    reference = tmp_path / "reference.png"
    fig = draw()
    fig.savefig(reference, dpi=120, bbox_inches="tight", format="png")
    plt.close(fig)
    first, again = (
        figures.save(draw(), tmp_path / "a.png"),
        figures.save(draw(), tmp_path / "b.png"),
    )
    want = np.asarray(Image.open(reference))
    for path in (first, again):
        assert np.array_equal(np.asarray(Image.open(path)), want)
