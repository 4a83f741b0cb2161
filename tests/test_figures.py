"""The asymmetric outcome map (docs/roll.md): its data, read back from the figure's artists
(no pixels), against a hand-built sweep summary; and its place in the report's sweep section."""

from __future__ import annotations

import math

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
