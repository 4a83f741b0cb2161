"""The report of `selfright reproduce`: the document, its folder, and section builders that
format given results (no simulation runs here except in the slow end-to-end test)."""

from __future__ import annotations

import base64
import math
import re
from functools import partial
from types import SimpleNamespace

import matplotlib.pyplot as plt
import numpy as np
import pytest

from selfright.models.planar import MorphologyMap
from selfright.report import document
from selfright.report.document import Headline, ReportFigure, Section
from selfright.report.planar_section import map_trend
from selfright.report.sweep_section import p_right_boundary

DEG = math.pi / 180.0


def _line_figure(y: float) -> plt.Figure:
    fig, ax = plt.subplots(figsize=(1.0, 1.0))
    ax.plot([0.0, 1.0], [y, y])
    return fig


def _sections() -> list[Section]:
    return [
        Section(
            title="First",
            text="  Some text.\n",
            figures=(ReportFigure("a.png", "Figure a", partial(_line_figure, 1.0)),),
            headlines=(Headline("q1", "1 cm", "selfright one"), Headline("q2", "2", "two")),
        ),
        Section(title="Second", headlines=(Headline("q3", "3 deg", "selfright three"),)),
    ]


def test_markdown_puts_every_headline_first_then_each_section_in_order():
    text = document.markdown(_sections(), quick=False)
    lines = text.split("\n")
    assert lines[:2] == ["# selfright report", ""]
    table = lines.index("| quantity | value | command |")
    assert lines[table + 1 : table + 5] == [
        "|---|---|---|",
        "| q1 | 1 cm | `selfright one` |",
        "| q2 | 2 | `two` |",
        "| q3 | 3 deg | `selfright three` |",
    ]
    first, second = lines.index("## First"), lines.index("## Second")
    assert table < first < second
    assert lines[first + 2 : first + 7] == [
        "Some text.",
        "",
        "![Figure a](a.png)",
        "",
        "*Figure a*",
    ]
    assert "Quick run" not in text
    assert "*Quick run (`selfright reproduce --quick`)" in document.markdown(_sections(), True)


def test_save_figures_draws_each_figure_and_skips_images_already_written(tmp_path):
    section = Section(
        title="s",
        figures=(
            ReportFigure("drawn.png", "drawn", partial(_line_figure, 2.0)),
            ReportFigure("rendered.png", "rendered"),  # written by the step that made it
        ),
    )
    assert document.save_figures(section, tmp_path) == [tmp_path / "drawn.png"]
    assert sorted(p.name for p in tmp_path.iterdir()) == ["drawn.png"]
    assert (tmp_path / "drawn.png").read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"


def test_html_inlines_every_figure_and_renders_the_tables(tmp_path):
    sections = _sections()
    for s in sections:
        document.save_figures(s, tmp_path)
    md_path, html_path = document.write_report(tmp_path, sections, quick=False)
    assert md_path.read_text() == document.markdown(sections, quick=False)
    page = html_path.read_text()
    data = base64.b64encode((tmp_path / "a.png").read_bytes()).decode()
    assert f'src="data:image/png;base64,{data}"' in page
    assert 'src="a.png"' not in page
    assert "<table>" in page and "<td>q3</td>" in page
    assert sorted(p.name for p in tmp_path.iterdir()) == ["a.png", "report.html", "report.md"]


def test_staged_folder_replaces_entries_on_success_and_changes_nothing_on_error(tmp_path):
    out = tmp_path / "report"
    out.mkdir()
    (out / "keep.txt").write_text("kept")
    (out / "old").mkdir()
    (out / "old" / "stale.txt").write_text("stale")
    with pytest.raises(RuntimeError), document.staged_folder(out) as work:
        (work / "keep.txt").write_text("half-written")
        raise RuntimeError("interrupted")
    assert (out / "keep.txt").read_text() == "kept"
    assert sorted(p.name for p in tmp_path.iterdir()) == ["report"]  # no temporary folder left
    with document.staged_folder(out) as work:
        (work / "old").mkdir()
        (work / "old" / "new.txt").write_text("new")
        (work / "report.md").write_text("# r")
    assert sorted(p.name for p in out.iterdir()) == ["keep.txt", "old", "report.md"]
    assert [p.name for p in (out / "old").iterdir()] == ["new.txt"]  # folders replaced whole
    assert sorted(p.name for p in tmp_path.iterdir()) == ["report"]


def _map(theta_req_deg: list[list[float]]) -> MorphologyMap:
    tr = np.radians(np.array(theta_req_deg, dtype=float))
    return MorphologyMap(
        name="s",
        L=0.1,
        eps=np.array([0.1, 0.2, 0.3])[: tr.shape[0]],
        mu=np.array([0.1, 0.2, 0.3])[: tr.shape[1]],
        theta_req=tr,
        dz_min=np.zeros(tr.shape),
        dz_shell=np.zeros(tr.shape),
        dz_limit=75.0 * DEG,
    )


def test_map_trend_reads_the_monotonicity_of_theta_req_over_eps_and_mu():
    # rows eps, columns mu; NaN: never rights up to 180 deg, which counts as beyond 180 deg
    assert map_trend(_map([[60, 70], [50, 65]])) == ("falls with eps and rises with mu", [])
    assert map_trend(_map([[60, np.nan], [50, np.nan]])) == (
        "falls with eps and rises with mu",
        ["0.2"],
    )
    assert map_trend(_map([[50, 70], [60, 65]])) == ("rises with mu", [])
    assert map_trend(_map([[60, 50], [70, 40]])) == ("is not monotonic in eps or mu", [])


def test_p_right_boundary_is_the_start_of_the_top_run_of_righting_cells():
    thetas = np.radians([40.0, 50.0, 60.0, 70.0])
    omegas = np.radians([25.0, 125.0])
    p = np.array([[0.0, 1.0], [1.0, 0.0], [0.5, 1.0], [1.0, 0.0]])  # rows theta, columns omega
    summary = SimpleNamespace(grid=lambda quantity: (thetas, omegas, p))
    boundary = p_right_boundary(summary)
    assert list(boundary) == [float(w) for w in omegas]
    # 25 deg/s: rights at 50, 60 and 70 deg (0.5 counts); 125 deg/s: not at 70 deg, so never
    assert boundary[float(omegas[0])] == pytest.approx(50.0 * DEG, abs=1e-12)
    assert boundary[float(omegas[1])] is None


@pytest.mark.slow
def test_quick_reproduce_writes_every_figure_it_lists_and_inlines_them(tmp_path):
    from selfright.report.reproduce import reproduce

    result = reproduce(tmp_path / "report", quick=True, progress=False)
    out = tmp_path / "report"
    names = result["figures"]
    assert isinstance(names, list) and len(names) == len(set(names)) > 30
    for name in names:
        assert (out / name).read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"
    md = (out / "report.md").read_text()
    assert all(f"]({name})" in md for name in names)
    assert not re.search(r'src="(?!data:image/png;base64,)', (out / "report.html").read_text())
    headlines = result["headlines"]
    assert isinstance(headlines, list) and all(
        set(h) == {"quantity", "value", "command"} for h in headlines
    )
    summary = document.text_summary(md)  # what `selfright reproduce` prints
    assert summary.startswith("Headline numbers\n") and "\nCalibration of robot-83g\n" in summary
    words = " ".join(summary.split())  # a long cell wraps within its column
    assert all(
        f"{h['quantity']} {h['value']}" in words for h in headlines if len(h["quantity"]) < 48
    )
    explorer_page = (out / str(result["explorer"])).read_text()
    assert "theta-left" in explorer_page and f"]({result['explorer']})" in md
    assert sorted(p.name for p in tmp_path.iterdir()) == ["report"]
