"""Every figure that applies to a sweep or design folder, and its short summary (docs/experiments.md).

``selfright plot DIR`` reads a finished folder, of any morphology, and hands its results to
:func:`sweep_plots` or :func:`design_plots`; :func:`write_plots` draws the figures into the
output folder and writes ``summary.md`` and ``summary.html`` (the figures inlined). The per-cell
table of :func:`cell_table` is also what ``selfright sweep`` prints on a terminal.

Figures by kind of folder:

* a symmetric sweep (theta_wing x omega_wing): P_right, mean t_right, t_rise and t_fall
  against omega_wing, the outcome counts;
* an asymmetric sweep (theta_L x theta_R): P_right, the outcome map, the mean heading change,
  the ellipsoid heading model's dz at the mean heading change (semi-axes L, W and eps L of the
  sweep's morphology, as the study's Fig. 11c), the outcome counts;
* a schedule sweep (docs/experiments.md) over one parameter: P_right against it above the
  outcome counts; over two: the P_right map and the outcome counts (an asymmetric or symmetric
  sweep of an assembly: as above, without the ellipsoid heading model, which needs a
  morphology's L, W and eps);
* a design map: the map with the base design marked;
* a terrain sweep (docs/terrain.md): P_right against slope, the boundary opening against
  slope, every ground's P_right map and the outcomes (:func:`terrain_plots`).
"""

from __future__ import annotations

import math
from collections.abc import Mapping, Sequence
from dataclasses import dataclass
from functools import partial
from pathlib import Path
from typing import TYPE_CHECKING

import numpy as np

from selfright.atomic import write_atomic
from selfright.report.document import ReportFigure
from selfright.units import DEG

if TYPE_CHECKING:
    from selfright.experiments.design import DesignMap
    from selfright.experiments.summary import SweepSummary
    from selfright.experiments.terrain_sweep import TerrainSweepResult

SUMMARY_MD = "summary.md"
SUMMARY_HTML = "summary.html"


@dataclass(frozen=True)
class FolderPlots:
    """The figures and summary of one results folder.

    Attributes
    ----------
    title : str
        The summary's heading.
    text : str
        Its body (Markdown): what the folder holds and the per-cell (or per-point) table.
    figures : tuple of ReportFigure
        The figures, each with its file name and caption.
    """

    title: str
    text: str
    figures: tuple[ReportFigure, ...]


def _fmt(value: object, spec: str) -> str:
    if value is None or (isinstance(value, float) and not math.isfinite(value)):
        return "-"
    return format(value, spec)


def cell_table(summary: SweepSummary) -> tuple[list[str], list[list[str]]]:
    """The per-cell table of a sweep: header and rows of text (degrees, seconds).

    Columns: the grid keys (in their units: deg or deg/s for angles), trials, P_right, mean t_right (s), mean beta
    (deg), and the count of successes and errors.

    Parameters
    ----------
    summary : SweepSummary
        A sweep's per-cell aggregates.
    """
    from selfright.experiments.protocols import grid_factor
    from selfright.experiments.summary import json_key

    header = [json_key(k) for k in summary.grid_keys]
    header += ["n_trials", "p_right", "t_right_mean_s", "beta_mean_deg", "success", "error"]
    rows = []
    for c in summary.cells:
        row = [f"{c.key(k) / grid_factor(k):g}" for k in summary.grid_keys]
        row += [
            str(c.n_trials),
            _fmt(c.p_right, ".2f"),
            _fmt(c.t_right_mean, ".3f"),
            _fmt(None if c.beta_mean is None else c.beta_mean / DEG, ".1f"),
            str(c.outcomes.get("success", 0)),
            str(c.outcomes.get("error", 0)),
        ]
        rows.append(row)
    return header, rows


def text_table(header: Sequence[str], rows: Sequence[Sequence[str]]) -> str:
    """A table as aligned plain-text lines, right-aligned columns.

    Parameters
    ----------
    header : sequence of str
    rows : sequence of sequences of str
        Each as long as ``header``.
    """
    widths = [max(len(h), *(len(r[i]) for r in rows)) for i, h in enumerate(header)]
    lines = ["  ".join(f"{h:>{w}}" for h, w in zip(header, widths, strict=True))]
    lines += ["  ".join(f"{c:>{w}}" for c, w in zip(r, widths, strict=True)) for r in rows]
    return "\n".join(lines)


def _markdown_table(header: Sequence[str], rows: Sequence[Sequence[str]]) -> list[str]:
    lines = ["| " + " | ".join(header) + " |", "|" + "---|" * len(header)]
    return lines + ["| " + " | ".join(r) + " |" for r in rows]


def heading_semi_axes(morphology: Mapping[str, object]) -> tuple[float, float, float]:
    """The heading model's ellipsoid (a, b, c) of a morphology document: L, W and eps L (m),
    as the study's Fig. 11 takes the robot's shell (18, 13 and 3 cm).

    Parameters
    ----------
    morphology : mapping
        A morphology-file dict (``L_m``, ``W_m``, ``eps``), as ``config.json`` holds it.
    """
    L, W, eps = (float(morphology[k]) for k in ("L_m", "W_m", "eps"))  # type: ignore[arg-type]
    return L, W, eps * L


def heading_dz(summary: SweepSummary, semi_axes: tuple[float, float, float]) -> np.ndarray:
    """The heading model's dz (m) at each cell's mean beta, NaN where beta is undefined.

    Parameters
    ----------
    summary : SweepSummary
        An asymmetric sweep's aggregates.
    semi_axes : (float, float, float)
        The ellipsoid's (a, b, c) (m), :func:`heading_semi_axes`.
    """
    from selfright.models import landscape

    _, _, beta = summary.grid("beta_mean")
    dz = np.full(beta.shape, np.nan)
    finite = np.isfinite(beta)
    if finite.any():
        dz[finite] = landscape.heading_barrier(*semi_axes, beta[finite]).dz
    return dz


def sweep_plots(summary: SweepSummary, document: Mapping[str, object]) -> FolderPlots:
    """The figures and summary of a finished sweep folder.

    Parameters
    ----------
    summary : SweepSummary
        The folder's ``summary.json``.
    document : mapping
        The folder's configuration document (``config.json``'s ``config``).
    """
    stem = f"{summary.experiment}_{_stem(summary.preset)}"
    plots = _sweep_figures(summary, document)
    figs = tuple(
        ReportFigure(f"{stem}_{tag}.png", caption, partial(draw, summary))
        for draw, tag, caption in plots
    )
    header, rows = cell_table(summary)
    n = sum(c.n_trials for c in summary.cells)
    page = "docs/experiments.md" if summary.experiment == "schedule" else "docs/protocols.md"
    text = "\n".join(
        [
            f"The {summary.experiment} sweep of {summary.preset}: {len(summary.cells)} cells, "
            f"{summary.trials_per_cell} trials per cell, {n} trials "
            f"({page}).",
            "",
            *_markdown_table(header, rows),
        ]
    )
    return FolderPlots(f"Sweep: {summary.experiment}, {summary.preset}", text, figs)


def _sweep_figures(summary: SweepSummary, document: Mapping[str, object]) -> list[tuple]:
    """The (draw, tag, caption) of each figure of a sweep, by its grid keys."""
    from selfright.report import figures

    keys = tuple(summary.grid_keys)
    if keys == ("theta_wing", "omega_wing"):
        return [
            (figures.sweep_p_right_map, "p_right", "P_right (Figs. 4a, 5a)"),
            (figures.sweep_t_right_map, "t_right", "mean t_right (Figs. 4b, 5b)"),
            (figures.sweep_rise_fall, "rise_fall", "t_rise and t_fall against omega_wing"),
            (figures.sweep_outcome_counts, "outcomes", "outcome counts"),
        ]
    if len(keys) == 1:
        return [(figures.sweep_p_right_line, "p_right", f"P_right and outcomes against {keys[0]}")]
    if keys != ("theta_left", "theta_right"):
        return [
            (figures.sweep_p_right_map, "p_right", f"P_right over {keys[0]} x {keys[1]}"),
            (figures.sweep_outcome_counts, "outcomes", "outcome counts"),
        ]
    plots: list[tuple] = [
        (figures.sweep_p_right_map, "p_right", "P_right (Fig. 10b)"),
        (figures.sweep_outcome_map, "outcome_map", "outcome map beside P_right"),
        (figures.sweep_beta_map, "beta", "mean heading change beta (Fig. 12c)"),
    ]
    morphology = document.get("morphology")
    if isinstance(morphology, Mapping):
        dz = heading_dz(summary, heading_semi_axes(morphology))
        plots.append(
            (
                partial(figures.sweep_dz_map, dz=dz),
                "dz",
                "dz of the ellipsoid heading model at the mean beta (Fig. 11c)",
            )
        )
    return plots + [(figures.sweep_outcome_counts, "outcomes", "outcome counts")]


def design_plots(dm: DesignMap) -> FolderPlots:
    """The figure and summary of a finished design folder.

    Parameters
    ----------
    dm : DesignMap
        The folder's map (:func:`selfright.experiments.design.read_design`).
    """
    from selfright.report.design_figure import design_map_figure

    records = dm.records()
    header = list(records[0])
    rows = [[_fmt(r[k], ".6g") for k in header] for r in records]
    fields = " x ".join(a.key for a in dm.axes)
    base = ", ".join(f"{a.key} = {v:g}" for a, v in zip(dm.axes, dm.base, strict=True))
    text = "\n".join(
        [
            f"The design map of {dm.name}: {dm.column} over {fields}, {len(records)} designs; "
            f"the base design has {base} (docs/design.md).",
            "",
            *_markdown_table(header, rows),
        ]
    )
    fig = ReportFigure(
        "design_map.png", f"{dm.column} over {fields}", partial(design_map_figure, dm)
    )
    return FolderPlots(f"Design map: {dm.name}", text, (fig,))


def terrain_plots(result: TerrainSweepResult) -> FolderPlots:
    """The figures and summary of a finished terrain sweep folder (docs/terrain.md).

    Parameters
    ----------
    result : TerrainSweepResult
        The folder's result (:func:`selfright.experiments.terrain_sweep.read_terrain_sweep`).
    """
    from selfright.report import terrain_figure as tf

    p = result.p_right_by_opening()
    boundary = result.boundary_opening()
    header = ["slope_deg", "slope_dir_deg"]
    header += [f"p_right {math.degrees(t):g} deg" for t in result.theta_wing]
    header += [f"boundary_deg {math.degrees(w):g} deg/s" for w in result.omega_wing]
    rows = []
    for i, j in np.ndindex(p.shape[:2]):
        row = [f"{math.degrees(result.slopes[i]):g}", f"{math.degrees(result.slope_dirs[j]):g}"]
        row += [_fmt(float(x), ".2f") for x in p[i, j]]
        row += [_fmt(math.degrees(float(x)), ".0f") for x in boundary[i, j]]
        rows.append(row)
    n = result.trials_per_cell * len(result.theta_wing) * len(result.omega_wing)
    text = "\n".join(
        [
            f"The terrain sweep of {result.preset}: the symmetric protocol on "
            f"{len(result.slopes)} slopes x {len(result.slope_dirs)} downhill directions, "
            f"{n} trials per ground (docs/terrain.md). P_right of each opening over every "
            "speed; the boundary is the smallest opening with P_right >= 0.5 at that speed "
            "(- : none of the grid).",
            "",
            *_markdown_table(header, rows),
        ]
    )
    stem = f"terrain_{_stem(result.preset)}"
    plots = (
        (tf.terrain_p_right_figure, "p_right_slope", "P_right against slope"),
        (tf.terrain_boundary_figure, "boundary", "the boundary opening against slope"),
        (tf.terrain_p_right_maps, "p_right_maps", "P_right maps by slope and direction"),
        (tf.terrain_outcomes_figure, "outcomes", "outcomes on a slope"),
    )
    figs = tuple(
        ReportFigure(f"{stem}_{tag}.png", caption, partial(draw, result))
        for draw, tag, caption in plots
    )
    return FolderPlots(f"Terrain sweep: {result.preset}", text, figs)


def write_plots(plots: FolderPlots, out: Path) -> list[Path]:
    """Draw every figure into ``out`` and write ``summary.md`` and ``summary.html`` there.

    Each file is written whole (a temporary file renamed into place).

    Parameters
    ----------
    plots : FolderPlots
        What to write.
    out : Path
        An existing folder.

    Returns
    -------
    list of Path
        The figures, then ``summary.md`` and ``summary.html``.
    """
    from selfright.report import document, figures

    paths = [figures.save(f.draw(), out / f.file_name) for f in plots.figures if f.draw is not None]
    lines = [f"# {plots.title}", "", plots.text.strip(), ""]
    for f in plots.figures:
        lines += [f"![{f.caption}]({f.file_name})", "", f"*{f.caption}*", ""]
    text = "\n".join(lines)
    paths.append(write_atomic(out / SUMMARY_MD, text))
    paths.append(write_atomic(out / SUMMARY_HTML, document.html(text, out)))
    return paths


def _stem(name: str) -> str:
    import re

    return re.sub(r"[^A-Za-z0-9._-]+", "_", name).strip("._") or "morphology"
