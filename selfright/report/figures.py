"""One function per figure of the study (and of the extensions), each taking result objects.

Figures never compute physics: they take the results of the analyses and return a matplotlib
:class:`~matplotlib.figure.Figure`, so that tests can check a figure's data without pixels.
Axes are labelled in degrees and centimetres (docs/conventions.md: degrees only at the edges).
"""

from __future__ import annotations

from collections.abc import Callable, Mapping, Sequence
from pathlib import Path
from typing import TYPE_CHECKING, Any

import matplotlib

matplotlib.use("Agg")

import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402
import numpy.typing as npt  # noqa: E402
from matplotlib import patheffects  # noqa: E402
from matplotlib.axes import Axes  # noqa: E402
from matplotlib.backends.backend_agg import (  # noqa: E402
    FigureCanvasAgg,
    RendererAgg,
    get_hinting_flag,
)
from matplotlib.figure import Figure  # noqa: E402
from matplotlib.font_manager import FontProperties  # noqa: E402
from matplotlib.mathtext import MathTextParser  # noqa: E402

from selfright import deprecation  # noqa: E402
from selfright.atomic import staged  # noqa: E402
from selfright.geometry.orientation import pitch_roll_copy, wrap_angle  # noqa: E402

if TYPE_CHECKING:
    from selfright.experiments.summary import SweepSummary
    from selfright.geometry.morphology import Morphology
    from selfright.models.falling import FallCurve
    from selfright.models.landscape import BarrierGrid, HeadingBarrier, Landscape
    from selfright.models.planar import MorphologyMap, PlanarResult, SideView
    from selfright.trials.analysis import PoseSeries

CONTACT_COLOURS = {"wing": "tab:blue", "body": "tab:orange", "body+wing": "tab:green"}


_MATH_TEXT = MathTextParser("path")
"""The one math text parser of every figure :func:`save` draws: it keeps the last parsed
expressions, so a label such as ``$P_\\mathrm{right}$`` is parsed once, not once per drawing
pass of each figure (``bbox_inches="tight"`` draws a figure twice)."""


_TEXT_EXTENTS: dict[tuple[object, ...], tuple[float, float, float]] = {}
"""Width, height and descent (pixels) of plain text by (text, font, dpi, hinting), and
(``"font"``, font, dpi) -> a font's ascent, descent and line gap (pixels), shared by the
renderers of :func:`save` as :data:`_MATH_TEXT` is: text is measured once per process, not
once per drawing pass and text object."""
_TEXT_EXTENTS_MAX = 8192


def _remember_extent(
    key: tuple[object, ...], measure: Callable[[], tuple[float, float, float]]
) -> tuple[float, float, float]:
    extent = _TEXT_EXTENTS.get(key)
    if extent is None:
        if len(_TEXT_EXTENTS) >= _TEXT_EXTENTS_MAX:
            _TEXT_EXTENTS.clear()
        extent = _TEXT_EXTENTS[key] = measure()
    return extent


def _font_height_metrics(prop: FontProperties, dpi: float) -> tuple[float, float, float]:
    """A font's (ascent, descent, line gap) in pixels, from its OS/2 or hhea table: what
    matplotlib's text layout reads from the font for each text object it lays out."""
    from matplotlib.font_manager import fontManager, get_font

    font: Any = get_font(fontManager._find_fonts_by_props(prop))
    for table_name, gap_key, ascent_key, descent_key in (
        ("OS/2", "sTypoLineGap", "sTypoAscender", "sTypoDescender"),
        ("hhea", "lineGap", "ascent", "descent"),
    ):
        table = font.get_sfnt_table(table_name)
        if table is None:
            continue
        fontsize = prop.get_size_in_points()
        scale = 1 / font.get_sfnt_table("head")["unitsPerEm"] * fontsize * dpi / 72
        return table[ascent_key] * scale, -table[descent_key] * scale, table[gap_key] * scale
    raise LookupError("no OS/2 or hhea table")


class _SharedTextRenderer(RendererAgg):
    """The Agg renderer with the shared math text parser :data:`_MATH_TEXT` and the shared
    plain text extents :data:`_TEXT_EXTENTS`; it draws the same pixels."""

    def __init__(self, width: float, height: float, dpi: float) -> None:
        super().__init__(width, height, dpi)
        self.mathtext_parser = _MATH_TEXT

    def get_text_width_height_descent(
        self, s: str, prop: FontProperties, ismath: bool | str
    ) -> tuple[float, float, float]:
        if ismath:  # math text: the shared parser keeps it
            return super().get_text_width_height_descent(s, prop, ismath)
        key = (s, prop.copy(), self.dpi, get_hinting_flag())
        return _remember_extent(
            key,
            lambda: super(_SharedTextRenderer, self).get_text_width_height_descent(s, prop, ismath),
        )

    def _get_font_height_metrics(
        self, prop: FontProperties
    ) -> tuple[float | None, float | None, float | None]:
        # matplotlib's text layout asks the renderer first (matplotlib/text.py, _get_layout)
        try:
            return _remember_extent(
                ("font", prop.copy(), self.dpi), lambda: _font_height_metrics(prop, self.dpi)
            )
        except LookupError:  # matplotlib then measures "lp" instead
            return None, None, None


class _Canvas(FigureCanvasAgg):
    """The Agg canvas, drawing with :class:`_SharedTextRenderer` (a new one when the size in
    pixels or the resolution changes, as matplotlib's own)."""

    _renderer_key: tuple[int, int, float] | None = None

    def get_renderer(self) -> RendererAgg:
        w, h = self.get_width_height(physical=True)
        key = w, h, self.figure.dpi
        if self._renderer_key != key:
            self.renderer = _SharedTextRenderer(w, h, self.figure.dpi)
            self._renderer_key = key
        return self.renderer


def save(fig: Figure, path: str | Path, dpi: int = 120) -> Path:
    """Save ``fig`` as PNG at ``path`` (written whole, then renamed) and close it.

    It is drawn on an Agg canvas whose renderer keeps text measurements for every figure of
    the process (:data:`_MATH_TEXT`, :data:`_TEXT_EXTENTS`): the same pixels as matplotlib's
    own, with text measured once (docs/reproducing.md).

    Parameters
    ----------
    fig : Figure
        Closed afterwards, even on an error.
    path : str or path
        The PNG file; missing folders above it are made.
    dpi : int
        Resolution (dots per inch).

    Returns
    -------
    Path
        ``path``.
    """
    path = Path(path)
    path.parent.mkdir(parents=True, exist_ok=True)
    try:
        _Canvas(fig)
        with staged(path) as tmp:
            fig.savefig(tmp, dpi=dpi, bbox_inches="tight", format="png")
    finally:
        plt.close(fig)
    return path


def _plain(text: str) -> str:
    """``text`` (a morphology's name) shown as it is: a ``$`` would start matplotlib's math
    text, which may fail to parse, so every one is escaped."""
    return text.replace("$", r"\$")


def _deg(x: npt.ArrayLike) -> np.ndarray:
    return np.degrees(np.asarray(x, dtype=float))


# ---------------------------------------------------------------------------------------------
# Planar quasi-static analysis (docs/planar.md): side views, Fig. 8f, Fig. 8g, Fig. 9.


def _hinge(views: Sequence[SideView]) -> np.ndarray | None:
    """The wing's hinge (m, body x-z): the fixed point of the rotation that takes the wing of
    one view to that of another (:func:`selfright.models.planar.side_views` turns one outline
    about the hinge); None with fewer than two distinct wing angles."""
    for a, b in zip(views[:-1], views[1:], strict=True):
        turn = b.theta_wing - a.theta_wing
        if abs(np.sin(turn)) < 1e-6 or a.wing.shape != b.wing.shape:
            continue
        c, s = np.cos(turn), np.sin(turn)
        rot = np.array([[c, s], [-s, c]])  # a positive wing angle lifts the rear end
        shift = np.mean(b.wing - a.wing @ rot.T, axis=0)
        return np.asarray(np.linalg.solve(np.eye(2) - rot, shift))
    return None


def side_view(views: Sequence[SideView], title: str = "") -> Figure:
    """Sagittal outlines at chosen wing angles: body, wing, hinge, their hull and the CoM (cm).

    The body is a filled box and each thin shell (wing) an outline over it, so that the body
    and the hinge stay visible; the hinge is found from the views themselves
    (:func:`_hinge`), so it is drawn when the views have two wing angles or more.

    Parameters
    ----------
    views : sequence of selfright.models.planar.SideView
        One panel each, from :func:`selfright.models.planar.side_views`.
    title : str
        The figure's title; empty for none.
    """
    n = max(len(views), 1)
    fig, axes = plt.subplots(1, n, figsize=(3.2 * n, 3.2), squeeze=False, constrained_layout=True)
    hinge = _hinge(views)
    for ax, v in zip(axes[0], views, strict=False):
        body = np.vstack([v.body, v.body[:1]]) * 100.0
        ax.fill(body[:, 0], body[:, 1], color=CONTACT_COLOURS["body"], alpha=0.45, label="body")
        ax.plot(body[:, 0], body[:, 1], color=CONTACT_COLOURS["body"], lw=1.0)
        wing = np.vstack([v.wing, v.wing[:1]]) * 100.0
        ax.plot(wing[:, 0], wing[:, 1], color=CONTACT_COLOURS["wing"], lw=1.6, label="wing")
        hull = np.vstack([v.hull, v.hull[:1]]) * 100.0
        ax.plot(hull[:, 0], hull[:, 1], "k--", lw=0.8, zorder=1.5, label="hull")
        if hinge is not None:
            ax.plot(*(hinge * 100.0), "o", ms=6, mfc="white", mec="k", mew=1.2, label="hinge")
        ax.plot(v.com[0] * 100.0, v.com[1] * 100.0, "k+", ms=10, mew=2, label="CoM")
        ax.set_aspect("equal")
        ax.set_title(rf"$\theta_\mathrm{{wing}}$ = {float(_deg(v.theta_wing)):g} deg", fontsize=9)
        ax.set_xlabel("x (cm)")
    axes[0][0].set_ylabel("z (cm)")
    if views:
        handles, labels = axes[0][0].get_legend_handles_labels()
        fig.legend(handles, labels, loc="outside lower center", ncol=5, fontsize=8)
    if title:
        fig.suptitle(_plain(title))
    return fig


def _path_line(x: np.ndarray, y: np.ndarray, jump: float = 20.0) -> tuple[np.ndarray, ...]:
    """Break a line (deg) where it jumps by more than ``jump`` (a fall to a new state)."""
    breaks = np.flatnonzero(np.abs(np.diff(y)) > jump) + 1
    return np.insert(x, breaks, np.nan), np.insert(y, breaks, np.nan)


def stable_state_map(result: PlanarResult) -> Figure:
    """Fig. 8f: every stable theta_body against theta_wing, coloured by contact, with the
    quasi-static path drawn over it; the legend sits beside the axes, off the branches.

    Parameters
    ----------
    result : selfright.models.planar.PlanarResult
    """
    from selfright.models.planar import CONTACTS

    fig, ax = plt.subplots(figsize=(7.2, 4.5), constrained_layout=True)
    st = result.states
    tw = _deg(result.theta_wing)
    for code, name in enumerate(CONTACTS):
        sel = st.contact == code
        ax.scatter(
            tw[st.wing_index[sel]],
            _deg(st.theta_body[sel]),
            s=2,
            color=CONTACT_COLOURS[name],
            label=name,
            rasterized=True,
        )
    px, py = _path_line(tw, _deg(result.path.theta_body))
    ax.plot(px, py, "k-", lw=1.5, label="quasi-static path")
    if result.theta_req is not None:
        ax.axvline(
            float(_deg(result.theta_req)),
            color="k",
            ls=":",
            lw=1.0,
            label=rf"$\theta_\mathrm{{req}}$ = {float(_deg(result.theta_req)):.2f} deg",
        )
    ax.set_xlabel(r"$\theta_\mathrm{wing}$ (deg)")
    ax.set_ylabel(r"$\theta_\mathrm{body}$ (deg)")
    ax.set_xlim(tw[0], tw[-1])
    ax.set_ylim(-180.0, 180.0)
    ax.set_yticks(np.arange(-180, 181, 45))
    ax.legend(fontsize=7, markerscale=4, loc="upper left", bbox_to_anchor=(1.01, 1.0))
    ax.set_title(f"{_plain(result.name)}: stable states (Fig. 8f)")
    return fig


def com_height_curves(result: PlanarResult) -> Figure:
    """Fig. 8g: z_overturn, z_right, z_req and dz = z_req - z_overturn against theta_wing.

    Parameters
    ----------
    result : selfright.models.planar.PlanarResult
    """
    fig, ax = plt.subplots(figsize=(6.0, 4.5))
    tw = _deg(result.theta_wing)
    for values, style, label in (
        (result.z_overturn, "C0-", r"$z_\mathrm{overturn}$"),
        (result.z_right, "C2-", r"$z_\mathrm{right}$"),
        (result.z_req, "C3-", r"$z_\mathrm{req}$"),
        (result.dz, "k--", r"$\Delta z = z_\mathrm{req} - z_\mathrm{overturn}$"),
    ):
        ax.plot(tw, np.asarray(values) * 100.0, style, lw=1.3, label=label)
    ax.axvline(
        float(_deg(result.dz_limit)),
        color="0.6",
        ls=":",
        lw=1.0,
        label=rf"$\Delta z_\mathrm{{min}}$ range end ({float(_deg(result.dz_limit)):g} deg)",
    )
    if result.theta_req is not None:
        ax.axvline(
            float(_deg(result.theta_req)),
            color="k",
            ls=":",
            lw=1.0,
            label=rf"$\theta_\mathrm{{req}}$ = {float(_deg(result.theta_req)):.2f} deg",
        )
    ax.set_xlabel(r"$\theta_\mathrm{wing}$ (deg)")
    ax.set_ylabel("CoM height (cm)")
    ax.set_xlim(tw[0], tw[-1])
    ax.set_ylim(bottom=0.0)
    ax.legend(fontsize=7)
    ax.set_title(f"{_plain(result.name)}: CoM heights (Fig. 8g)")
    return fig


def morphology_map(fig9: MorphologyMap, marks: Mapping[str, Morphology] | None = None) -> Figure:
    """Fig. 9: theta_req (a) and dz_min, dz_shell (b, normalised by L) against eps, one line
    per mu, with named morphologies marked.

    The legend of mu sits beside the panels, off the curves. A mu whose path rights at no eps
    has no theta_req curve, and panel (a) names it.

    Parameters
    ----------
    fig9 : selfright.models.morphology_map.MorphologyMap
        The morphology map drawn.
    marks : mapping of str to Morphology
        Marked at their value in the map when their (eps, mu) is a grid cell, else with a
        vertical line at their eps.
    """
    fig, (ax_a, ax_b) = plt.subplots(1, 2, figsize=(12.0, 4.3), constrained_layout=True)
    colours = plt.cm.viridis(np.linspace(0.0, 0.9, max(len(fig9.mu), 1)))
    no_req = []
    for j, (mu, colour) in enumerate(zip(fig9.mu, colours, strict=True)):
        if np.isfinite(fig9.theta_req[:, j]).any():
            ax_a.plot(fig9.eps, _deg(fig9.theta_req[:, j]), "-", color=colour)
        else:
            no_req.append(f"{mu:g}")
        ax_b.plot(fig9.eps, fig9.dz_min_over_L[:, j], "-", color=colour, label=f"{mu:g}")
        ax_b.plot(fig9.eps, fig9.dz_shell_over_L[:, j], "--", color=colour)
    if no_req:
        ax_a.text(
            0.02,
            0.02,
            rf"no curve for $\mu$ = {', '.join(no_req)}: it never rights within the wing range",
            transform=ax_a.transAxes,
            fontsize=8,
            va="bottom",
            gid="absent curves",
            bbox={"facecolor": "white", "edgecolor": "0.7", "alpha": 0.9},
        )
    for name, m in (marks or {}).items():
        at_eps = np.flatnonzero(np.isclose(fig9.eps, m.eps, rtol=0.0, atol=1e-9))
        at_mu = np.flatnonzero(np.isclose(fig9.mu, m.mu, rtol=0.0, atol=1e-9))
        if at_eps.size and at_mu.size:
            i, j = int(at_eps[0]), int(at_mu[0])
            for ax, y in ((ax_a, _deg(fig9.theta_req[i, j])), (ax_b, fig9.dz_min_over_L[i, j])):
                ax.plot(m.eps, y, "k*", ms=11)
                ax.annotate(
                    _plain(name), (m.eps, y), xytext=(5, 5), textcoords="offset points", fontsize=8
                )
        else:
            for ax in (ax_a, ax_b):
                ax.axvline(m.eps, color="0.5", ls=":", lw=1.0)
                ax.annotate(
                    _plain(name),
                    (m.eps, 0.98),
                    xycoords=("data", "axes fraction"),
                    rotation=90,
                    va="top",
                    fontsize=8,
                )
    ax_a.set_xlabel(r"$\varepsilon$ (shell height / L)")
    ax_a.set_ylabel(r"$\theta_\mathrm{req}$ (deg)")
    ax_a.set_title(r"(a) wing opening needed to right quasi-statically")
    ax_b.set_xlabel(r"$\varepsilon$ (shell height / L)")
    ax_b.set_ylabel(r"$\Delta z$ / L")
    ax_b.set_title(
        rf"(b) $\Delta z_\mathrm{{min}}$ (solid, 0 to "
        rf"{float(_deg(fig9.dz_limit)):g} deg) and "
        r"$\Delta z_\mathrm{shell}$ (dashed)"
    )
    ax_b.set_ylim(bottom=0.0)
    fig.legend(
        *ax_b.get_legend_handles_labels(), title=r"$\mu$", fontsize=7, loc="outside right upper"
    )
    fig.suptitle(f"Morphology map of {_plain(fig9.name)} (Fig. 9)")
    return fig


def theta_body_series(series_list: Sequence[PoseSeries], labels: Sequence[str]) -> Figure:
    """Fig. 3c: theta_body(t) of a set of trials (docs/trials.md).

    Parameters
    ----------
    series_list : sequence of selfright.trials.analysis.PoseSeries
        The trials; time is shown from each one's opening start.
    labels : sequence of str
        One legend label per trial.
    """
    from selfright.errors import InputError
    from selfright.trials.analysis import theta_body

    if len(series_list) != len(labels):
        raise InputError(
            f"labels must have one label per series ({len(series_list)}), got {len(labels)}"
        )
    fig, ax = plt.subplots(figsize=(6.0, 4.0))
    for series, label in zip(series_list, labels, strict=True):
        if series.error is not None:
            continue  # an unhealthy trial has no meaningful pose
        ax.plot(series.t - series.t_open_start, _deg(theta_body(series.quat)), label=label)
    ax.axhline(0.0, color="0.6", lw=0.8, ls="--")
    ax.axhline(90.0, color="0.6", lw=0.8, ls=":")
    ax.set_xlabel("time from opening start (s)")
    ax.set_ylabel("theta_body (deg)")
    ax.set_ylim(-100.0, 100.0)
    if labels:
        ax.legend(fontsize="small")
    ax.set_title("Body pitch during righting (Fig. 3c)")
    return fig


# ---------------------------------------------------------------------------------------------
# Experiment sweeps (docs/protocols.md): maps over the grid of a store.SweepSummary.

_SWEEP_AXIS_LABELS = {
    "theta_wing": r"$\theta_\mathrm{wing}$ (deg)",
    "omega_wing": r"$\omega_\mathrm{wing}$ (deg/s)",
    "theta_left": r"$\theta_L$ (deg)",
    "theta_right": r"$\theta_R$ (deg)",
}
SWEEP_OUTCOMES = ("success", "over_righting", "under_righting", "failure", "slid", "error")
"""The outcomes the sweep figures draw, in their order; ``slid`` (docs/terrain.md) only where
some trial slid (:func:`drawn_outcomes`)."""


def drawn_outcomes(summary: SweepSummary) -> tuple[str, ...]:
    """:data:`SWEEP_OUTCOMES` that a sweep's figures draw: ``slid``, an outcome on a slope
    only (:data:`selfright.experiments.summary.SLOPE_ONLY_OUTCOMES`), only where a trial of
    the sweep slid, so that a level sweep's figures are unchanged.

    Parameters
    ----------
    summary : selfright.experiments.summary.SweepSummary
    """
    from selfright.experiments.summary import SLOPE_ONLY_OUTCOMES

    return tuple(
        k
        for k in SWEEP_OUTCOMES
        if k not in SLOPE_ONLY_OUTCOMES or np.nansum(summary.values(f"outcome:{k}")) > 0
    )


def _sweep_axis(summary: SweepSummary, key: str) -> np.ndarray:
    """A grid key's sorted values in its unit: degrees for angles, else its SI unit
    (:func:`selfright.experiments.protocols.grid_factor`)."""
    from selfright.experiments.protocols import grid_factor

    x = summary.axis(key)
    return x / grid_factor(key) if grid_factor(key) == 1.0 else _deg(x)


def _cell_edges(x: np.ndarray) -> np.ndarray:
    """Edges of cells centred on the sorted values ``x`` (shape (n,) -> (n + 1,))."""
    x = np.asarray(x, dtype=float)
    if x.size == 1:
        return np.array([x[0] - 2.5, x[0] + 2.5])
    mid = (x[:-1] + x[1:]) / 2.0
    return np.concatenate([[2 * x[0] - mid[0]], mid, [2 * x[-1] - mid[-1]]])


MISSING_HATCH = "///"
"""The hatching of a map's cell that has no value (:func:`mark_missing`)."""


def mark_missing(ax: Axes, x: np.ndarray, y: np.ndarray, z: np.ndarray, *, label: str) -> None:
    """Mark each cell of ``z`` without a value one way: grey, hatched and labelled ``label``.

    Every marked cell's patch and label carry the gid ``"missing <i> <j>"``.

    Parameters
    ----------
    ax : Axes
    x, y : ndarray, shape (n1,) and (n0,)
        Cell centres along the horizontal and the vertical axis (deg).
    z : ndarray, shape (n0, n1)
        The map's values; NaN where the cell has none.
    label : str
        What a missing value means there, e.g. ``"no success"``.
    """
    from matplotlib.patches import Rectangle

    xe, ye = _cell_edges(x), _cell_edges(y)
    for i, j in zip(*np.nonzero(~np.isfinite(z)), strict=True):
        rect = Rectangle(
            (xe[j], ye[i]),
            xe[j + 1] - xe[j],
            ye[i + 1] - ye[i],
            facecolor="0.93",
            edgecolor="0.6",
            hatch=MISSING_HATCH,
            lw=0.0,
            gid=f"missing {i} {j}",
        )
        ax.add_patch(rect)
        text = ax.text(x[j], y[i], label.replace(" ", "\n"), ha="center", va="center")
        text.set(fontsize=6.5, color="0.25", gid=f"missing {i} {j}")
        text.set_path_effects([patheffects.withStroke(linewidth=2.5, foreground="white")])


def data_limits(z: np.ndarray, pad: float = 1.0) -> tuple[float, float] | tuple[None, None]:
    """The colour limits of a map that follow its data: its finite minimum and maximum, or
    those -+ ``pad`` when they are equal; (None, None) when no value is finite.

    Parameters
    ----------
    z : ndarray
        The map's values, NaN where a cell has none.
    pad : float
        Half the span (in z's unit) of the limits when every finite value is the same.
    """
    finite = np.asarray(z, dtype=float)[np.isfinite(z)]
    if finite.size == 0:
        return None, None
    lo, hi = float(finite.min()), float(finite.max())
    return (lo - pad, hi + pad) if lo == hi else (lo, hi)


def _sweep_map(
    ax: Axes,
    summary: SweepSummary,
    z: np.ndarray,
    label: str,
    cmap: str,
    fmt: str,
    vmin: float | None = None,
    vmax: float | None = None,
    *,
    missing: str = "no success",
) -> None:
    """Draw ``z`` (shape (n0, n1)) over the grid: second grid key on x, first on y; cells
    without a value are marked by :func:`mark_missing` with ``missing``."""
    k0, k1 = summary.grid_keys
    y, x = _sweep_axis(summary, k0), _sweep_axis(summary, k1)
    mesh = ax.pcolormesh(
        _cell_edges(x),
        _cell_edges(y),
        np.ma.masked_invalid(z),
        cmap=cmap,
        vmin=vmin,
        vmax=vmax,
        shading="flat",
    )
    for i, yi in enumerate(y):
        for j, xj in enumerate(x):
            if not np.isfinite(z[i, j]):
                continue
            ax.text(
                xj,
                yi,
                format(z[i, j], fmt),
                ha="center",
                va="center",
                fontsize=7,
                path_effects=[patheffects.withStroke(linewidth=2, foreground="white")],
            )
    mark_missing(ax, x, y, z, label=missing)
    ax.set_xticks(x)
    ax.set_yticks(y)
    ax.set_xlabel(_SWEEP_AXIS_LABELS.get(k1, k1))
    ax.set_ylabel(_SWEEP_AXIS_LABELS.get(k0, k0))
    ax.figure.colorbar(mesh, ax=ax, label=label)


def sweep_p_right_map(summary: SweepSummary) -> Figure:
    """Righting probability over the grid (Figs. 4a, 5a; Fig. 10b for the asymmetric sweep).

    Parameters
    ----------
    summary : selfright.experiments.summary.SweepSummary
        A sweep's per-cell aggregates; its ``p_right`` is drawn.
    """
    fig, ax = plt.subplots(figsize=(5.5, 4.2))
    _, _, z = summary.grid("p_right")
    _sweep_map(
        ax, summary, z, r"$P_\mathrm{right}$", "viridis", ".2f", 0.0, 1.0, missing="errors only"
    )
    ax.set_title(
        f"{_plain(summary.preset)}: {summary.experiment} sweep, "
        f"{summary.trials_per_cell} trials/cell"
    )
    return fig


def sweep_t_right_map(summary: SweepSummary) -> Figure:
    """Mean righting time t_right (s) over the grid, righted trials only (Figs. 4b, 5b).

    Parameters
    ----------
    summary : selfright.experiments.summary.SweepSummary
        A sweep's per-cell aggregates; its ``t_right_mean`` is drawn.
    """
    fig, ax = plt.subplots(figsize=(5.5, 4.2))
    _, _, z = summary.grid("t_right_mean")
    _sweep_map(ax, summary, z, r"mean $t_\mathrm{right}$ (s)", "magma_r", ".2f")
    ax.set_title(f"{_plain(summary.preset)}: mean righting time")
    return fig


def sweep_beta_map(summary: SweepSummary) -> Figure:
    """Mean heading change beta (deg) over the grid (Fig. 12c).

    The colour scale spans the data's range (:func:`data_limits`), so that cells whose beta
    differs by a few degrees differ in colour; a cell where no trial passed vertical (so none
    righted) is marked "no success".

    Parameters
    ----------
    summary : selfright.experiments.summary.SweepSummary
        A sweep's per-cell aggregates; its ``beta_mean`` (rad) is drawn.
    """
    fig, ax = plt.subplots(figsize=(5.5, 4.2))
    _, _, z = summary.grid("beta_mean")
    beta = _deg(z)
    lo, hi = data_limits(beta)
    _sweep_map(ax, summary, beta, r"mean $\beta$ (deg)", "cividis", ".0f", lo, hi)
    ax.set_title(f"{_plain(summary.preset)}: mean heading change")
    return fig


def sweep_dz_map(summary: SweepSummary, dz: np.ndarray) -> Figure:
    """Barrier dz (cm) of the ellipsoid heading model at each cell's mean beta (Fig. 11c).

    Parameters
    ----------
    summary : selfright.experiments.summary.SweepSummary
        A sweep's per-cell aggregates, for the grid and the title.
    dz : ndarray, shape (n0, n1)
        Barrier (m) on the grid of ``summary.grid("beta_mean")`` (n0, n1: values of the first
        and second grid key): :func:`selfright.models.landscape.heading_barrier` at the cells'
        finite mean beta, NaN elsewhere.
    """
    from selfright.errors import InputError

    _, _, beta = summary.grid("beta_mean")
    dz = np.asarray(dz, dtype=float)
    if dz.shape != beta.shape:
        raise InputError(f"dz must have the sweep grid's shape {beta.shape}, got {dz.shape}")
    fig, ax = plt.subplots(figsize=(5.5, 4.2))
    _sweep_map(ax, summary, dz * 100.0, r"$\Delta z$ at mean $\beta$ (cm)", "plasma", ".1f")
    ax.set_title(f"{_plain(summary.preset)}: heading-model barrier")
    return fig


def sweep_outcome_counts(summary: SweepSummary) -> Figure:
    """Number of trials of each outcome in each cell, one map per outcome (docs/protocols.md).

    Parameters
    ----------
    summary : selfright.experiments.summary.SweepSummary
        A sweep's per-cell aggregates; its ``outcome:NAME`` counts are drawn.
    """
    outcomes = drawn_outcomes(summary)
    fig, axes = plt.subplots(
        1, len(outcomes), figsize=(4.0 * len(outcomes), 3.6), constrained_layout=True
    )
    for ax, outcome in zip(axes, outcomes, strict=True):
        _, _, z = summary.grid(f"outcome:{outcome}")
        n = float(summary.trials_per_cell)
        _sweep_map(ax, summary, z, "trials", "Blues", ".0f", 0.0, n, missing="no trials")
        ax.set_title(outcome.replace("_", "-"))
    fig.suptitle(f"{_plain(summary.preset)}: {summary.experiment} sweep outcomes")
    return fig


OUTCOME_COLOURS = {
    "success": "tab:green",
    "over_righting": "tab:orange",
    "under_righting": "tab:purple",
    "failure": "tab:red",
    "slid": "tab:brown",
    "error": "0.4",
}
"""The colour of each outcome in the line figure (:func:`sweep_p_right_line`), the outcome
map's ``slid`` marks and the terrain figures (docs/terrain.md)."""


def sweep_p_right_line(summary: SweepSummary) -> Figure:
    """P_right against the one parameter of a one-axis sweep, above the outcome counts
    (docs/experiments.md).

    Top: P_right per value, a line through the cells with a value (cells whose trials all
    failed to simulate are left out). Bottom: each value's trials stacked by outcome. The
    P_right line carries the gid ``"p_right"`` and each bar ``"<outcome> <i>"``.

    Parameters
    ----------
    summary : selfright.experiments.summary.SweepSummary
        A sweep's per-cell aggregates over one grid key.
    """
    (key,) = summary.grid_keys
    x = _sweep_axis(summary, key)
    _, p = summary.line("p_right")
    fig, (ax_p, ax_n) = plt.subplots(2, 1, figsize=(6.0, 5.6), sharex=True, constrained_layout=True)
    ok = np.isfinite(p)
    (line,) = ax_p.plot(x[ok], p[ok], "o-", color="tab:blue")
    line.set_gid("p_right")
    ax_p.set(ylim=(-0.05, 1.05), ylabel=r"$P_\mathrm{right}$")
    ax_p.grid(alpha=0.3)
    width = 0.8 * float(np.min(np.diff(x))) if len(x) > 1 else 1.0
    bottom = np.zeros(len(x))
    for outcome in drawn_outcomes(summary):
        _, n = summary.line(f"outcome:{outcome}")
        n = np.nan_to_num(n)
        bars = ax_n.bar(
            x, n, width, bottom=bottom, color=OUTCOME_COLOURS[outcome],
            label=outcome.replace("_", "-"),
        )  # fmt: skip
        for i, bar in enumerate(bars):
            bar.set_gid(f"{outcome} {i}")
        bottom += n
    ax_n.set(xlabel=_SWEEP_AXIS_LABELS.get(key, key), ylabel="trials")
    ax_n.set_xticks(x)
    ax_n.legend(fontsize=7, loc="upper left", bbox_to_anchor=(1.01, 1.0))
    fig.suptitle(
        f"{_plain(summary.preset)}: {summary.experiment} sweep, "
        f"{summary.trials_per_cell} trials/cell"
    )
    return fig


OUTCOME_GLYPH = (
    # (outcome, colour, quadrant (column, row) of the cell glyph: 0 left/bottom, 1 right/top)
    ("success", "tab:green", (0, 1)),
    ("over_righting", "tab:orange", (1, 1)),
    ("under_righting", "tab:purple", (0, 0)),
    ("failure", "tab:red", (1, 0)),
)
"""The four outcomes of the outcome map (:func:`sweep_outcome_map`), their colours and places."""


def sweep_outcome_map(summary: SweepSummary) -> Figure:
    """The outcome map beside the P_right map (docs/roll.md; Fig. 10b for P_right).

    Left: P_right per cell (as :func:`sweep_p_right_map`). Right: each cell is a 2 x 2 glyph
    of the four outcomes (success top left, over-righting top right, under-righting bottom
    left, failure bottom right, :data:`OUTCOME_GLYPH`), each quadrant shaded in its outcome's
    colour by its share of the cell's trials (errors included in the total) and labelled with
    its count; a cross marks a cell with error trials. Every quadrant's rectangle and label
    carry the gid ``"<outcome> <i> <j>"`` and every cross ``"error <i> <j>"`` (i, j: the
    cell's indices along the first and second grid key), so that the figure's data can be read
    back without pixels.

    Parameters
    ----------
    summary : selfright.experiments.summary.SweepSummary
        A sweep's per-cell aggregates.
    """
    wide = max(len(summary.axis(k)) for k in summary.grid_keys) > 6
    size = (13.0, 5.4) if wide else (11.5, 4.6)
    fig, (ax_p, ax_o) = plt.subplots(1, 2, figsize=size, constrained_layout=True)
    _, _, p_right = summary.grid("p_right")
    _sweep_map(
        ax_p,
        summary,
        p_right,
        r"$P_\mathrm{right}$",
        "viridis",
        ".2f",
        0.0,
        1.0,
        missing="errors only",
    )
    ax_p.set_title(r"$P_\mathrm{right}$")
    _outcome_glyphs(ax_o, summary)
    fig.suptitle(
        f"{summary.preset}: {summary.experiment} sweep, {summary.trials_per_cell} trials/cell"
    )
    return fig


def _outcome_glyphs(ax: Axes, summary: SweepSummary) -> None:
    """The right panel of :func:`sweep_outcome_map`: one 2 x 2 outcome glyph per cell."""
    from matplotlib.artist import Artist
    from matplotlib.patches import Patch, Rectangle

    k0, k1 = summary.grid_keys
    y, x = _sweep_axis(summary, k0), _sweep_axis(summary, k1)
    ye, xe = _cell_edges(y), _cell_edges(x)
    _, _, n = summary.grid("n_trials")
    _, _, errors = summary.grid("outcome:error")
    _, _, slid = summary.grid("outcome:slid")
    counts = {name: summary.grid(f"outcome:{name}")[2] for name, _, _ in OUTCOME_GLYPH}
    size = float(np.clip(72.0 / max(n.shape), 5.0, 9.0))  # labels fit the quadrants
    halo = [patheffects.withStroke(linewidth=2, foreground="white")]
    for i, j in np.ndindex(n.shape):
        w, h = (xe[j + 1] - xe[j]) / 2.0, (ye[i + 1] - ye[i]) / 2.0
        for name, colour, (col, row) in OUTCOME_GLYPH:
            c = counts[name][i, j]
            share = float(c / n[i, j]) if np.isfinite(c) and n[i, j] > 0 else 0.0
            x0, y0 = xe[j] + col * w, ye[i] + row * h
            rect = Rectangle((x0, y0), w, h, facecolor=colour, alpha=share, lw=0)
            rect.set_gid(f"{name} {i} {j}")
            ax.add_patch(rect)
            if c > 0:
                label = ax.text(x0 + w / 2, y0 + h / 2, f"{c:.0f}", ha="center", va="center")
                label.set(fontsize=size, gid=f"{name} {i} {j}", path_effects=halo)
        if errors[i, j] > 0:
            (mark,) = ax.plot(x[j], y[i], "kx", ms=size * 0.8, mew=1.0)
            mark.set_gid(f"error {i} {j}")
        if slid[i, j] > 0:  # in the failure quadrant: a robot that slid is still overturned
            x0, y0 = xe[j] + 1.5 * w, ye[i] + 0.5 * h
            (mark,) = ax.plot(x0, y0 - 0.25 * h, "v", color=OUTCOME_COLOURS["slid"], ms=size * 0.7)
            mark.set_gid(f"slid {i} {j}")
    mid_x, mid_y = (xe[:-1] + xe[1:]) / 2.0, (ye[:-1] + ye[1:]) / 2.0
    ax.vlines(mid_x, ye[0], ye[-1], colors="0.8", lw=0.5)  # the quadrants of each glyph
    ax.hlines(mid_y, xe[0], xe[-1], colors="0.8", lw=0.5)
    ax.vlines(xe, ye[0], ye[-1], colors="0.35", lw=1.0)  # the cells
    ax.hlines(ye, xe[0], xe[-1], colors="0.35", lw=1.0)
    ax.set(xlim=(xe[0], xe[-1]), ylim=(ye[0], ye[-1]), xticks=x, yticks=y)
    ax.set_xlabel(_SWEEP_AXIS_LABELS.get(k1, k1))
    ax.set_ylabel(_SWEEP_AXIS_LABELS.get(k0, k0))
    ax.set_title("outcomes: trials per cell")
    place = {(0, 1): "top left", (1, 1): "top right", (0, 0): "bottom left", (1, 0): "bottom right"}
    handles: list[Artist] = [
        Patch(facecolor=colour, label=f"{name.replace('_', '-')} ({place[where]})")
        for name, colour, where in OUTCOME_GLYPH
    ]
    if np.nansum(errors) > 0:
        handles += ax.plot([], [], "kx", label="error trials in the cell")
    if np.nansum(slid) > 0:
        handles += ax.plot(
            [], [], "v", color=OUTCOME_COLOURS["slid"], label="slid trials in the cell"
        )
    ax.legend(handles=handles, loc="upper left", bbox_to_anchor=(1.01, 1.0), fontsize=7)


def sweep_rise_fall(summary: SweepSummary) -> Figure:
    """Mean t_rise and t_fall against omega_wing, one curve per theta_wing (Figs. 4c-d, 5c-d).

    Each panel carries the dashed reference curve :math:`t = C / \\omega_\\mathrm{wing}`, C the
    least-squares fit to all of that panel's points, named in the legend with its C. A
    theta_wing without any righted trial has no curve and no legend entry; the panel names it
    instead. The legend sits beside the panels, off the data.

    Parameters
    ----------
    summary : selfright.experiments.summary.SweepSummary
        A symmetric sweep's per-cell aggregates (grid keys theta_wing x omega_wing); its
        ``t_rise_mean`` and ``t_fall_mean`` (s) are drawn.
    """
    from selfright.errors import InputError

    if tuple(summary.grid_keys) != ("theta_wing", "omega_wing"):
        raise InputError("sweep_rise_fall needs a symmetric sweep (theta_wing x omega_wing)")
    thetas, omegas, _ = summary.grid("t_rise_mean")
    w = _deg(omegas)
    fig, axes = plt.subplots(1, 2, figsize=(11, 4.2), sharex=True, constrained_layout=True)
    colours = plt.cm.viridis(np.linspace(0.0, 0.9, len(thetas)))
    for ax, quantity, name in zip(
        axes,
        ("t_rise_mean", "t_fall_mean"),
        (r"$t_\mathrm{rise}$", r"$t_\mathrm{fall}$"),
        strict=True,
    ):
        _, _, z = summary.grid(quantity)
        absent = []
        for theta, row, colour in zip(_deg(thetas), z, colours, strict=True):
            if not np.isfinite(row).any():
                absent.append(f"{theta:.0f}")
                continue
            ax.plot(w, row, "o-", color=colour, label=f"{theta:.0f} deg")
        ww = np.broadcast_to(w, z.shape)
        ok = np.isfinite(z)
        if ok.any():
            c = np.sum(z[ok] / ww[ok]) / np.sum(1.0 / ww[ok] ** 2)
            fine = np.linspace(w.min(), w.max(), 200)
            ax.plot(fine, c / fine, "k--", lw=1, label=rf"fit $C/\omega$, C = {c:.0f} deg")
        ax.set_xlabel(_SWEEP_AXIS_LABELS["omega_wing"])
        ax.set_ylabel(f"mean {name} (s)")
        title = f"{_plain(summary.preset)}: {name}"
        if absent:
            title += "\nno righted trial at " + r"$\theta_\mathrm{wing}$ = "
            title += ", ".join(absent) + " deg: no curve"
        ax.set_title(title, fontsize=10)
        ax.legend(
            title=r"$\theta_\mathrm{wing}$",
            fontsize=7,
            loc="upper left",
            bbox_to_anchor=(1.01, 1.0),
            borderaxespad=0.0,
        )
    return fig


# ---------------------------------------------------------------------------------------------
# Falling model (docs/falling.md) and energy landscapes (docs/landscape.md)


def fall_time_omega(curves: Sequence[FallCurve]) -> Figure:
    """Fig. 7b: t_fall against omega0 for the entire passive fall, one line per integrator.

    Parameters
    ----------
    curves : sequence of selfright.models.falling.FallCurve
        One per integrator (:data:`selfright.models.falling.METHODS`), t_fall (s) over omega0
        (rad/s); the title lists their theta0 (0 for the entire fall).
    """
    fig, ax = plt.subplots(figsize=(5.5, 4.0))
    styles = {"exact": "k-", "accurate": "C0--", "euler": "C3:"}
    for c in curves:
        label = c.method if c.dt is None else f"{c.method} (dt = {c.dt * 1e3:g} ms)"
        ax.plot(c.omega0, c.t_fall, styles.get(c.method, "-"), lw=1.5, label=label)
    theta0 = {round(float(_deg(c.theta0)), 6) for c in curves}
    ax.set_xlabel(r"$\omega_0$ (rad/s)")
    ax.set_ylabel(r"$t_\mathrm{fall}$ (s)")
    ax.set_title(
        r"Falling time (Fig. 7b), $\theta_0$ = "
        + ", ".join(f"{t:g}" for t in sorted(theta0))
        + " deg"
    )
    ax.set_ylim(bottom=0.0)
    ax.legend()
    return fig


def fall_time_theta0_family(curves: Sequence[FallCurve]) -> Figure:
    """Fig. 7c: t_fall against omega0, one curve per initial angle theta0 (partial falls).

    Parameters
    ----------
    curves : sequence of selfright.models.falling.FallCurve
        One per theta0, t_fall (s) over omega0 (rad/s).
    """
    fig, ax = plt.subplots(figsize=(5.5, 4.0))
    colours = plt.cm.viridis(np.linspace(0.0, 0.9, max(len(curves), 1)))
    for c, colour in zip(curves, colours, strict=False):
        ax.plot(c.omega0, c.t_fall, color=colour, label=f"{float(_deg(c.theta0)):g} deg")
    ax.set_xlabel(r"$\omega_0$ (rad/s)")
    ax.set_ylabel(r"$t_\mathrm{fall}$ (s)")
    ax.set_title("Falling time over the initial angle (Fig. 7c)")
    ax.set_ylim(bottom=0.0)
    ax.legend(title=r"$\theta_0$")
    return fig


def heading_barrier_curve(result: HeadingBarrier) -> Figure:
    """Fig. 11b: the ellipsoid's barrier dz (cm) against the heading change beta (deg).

    Parameters
    ----------
    result : selfright.models.landscape.HeadingBarrier
        The heading model over beta: support-function and closed-form dz (m).
    """
    fig, ax = plt.subplots(figsize=(5.5, 4.0))
    beta = _deg(result.beta)
    ax.plot(beta, result.dz_closed_form * 100.0, "k-", lw=1, label="closed form")
    ax.plot(beta, result.dz * 100.0, "C1o", ms=3, label="support function")
    ax.axhline((result.a - result.c) * 100.0, color="0.6", lw=0.8, ls="--")
    ax.axhline((result.b - result.c) * 100.0, color="0.6", lw=0.8, ls="--")
    ax.set_xlabel(r"heading change $\beta$ (deg)")
    ax.set_ylabel(r"$\Delta z$ (cm)")
    ax.set_title(
        f"Ellipsoid heading model (Fig. 11b): semi-axes {result.a * 100:g}, "
        f"{result.b * 100:g}, {result.c * 100:g} cm",
        fontsize=9,
    )
    ax.legend()
    return fig


def _broken(p: np.ndarray, r: np.ndarray, jump: float) -> tuple[np.ndarray, np.ndarray]:
    """Insert NaNs where a torus path wraps, so that it is not drawn across the map."""
    cut = np.flatnonzero((np.abs(np.diff(p)) > jump) | (np.abs(np.diff(r)) > jump)) + 1
    return np.insert(p, cut, np.nan), np.insert(r, cut, np.nan)


def _continuous_copy(p: np.ndarray, r: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Draw each path point at whichever of its two torus copies is nearer the previous one."""
    out_p, out_r = p.copy(), r.copy()

    def wrap(x: float) -> float:
        return wrap_angle(x, 180.0)

    for k in range(1, p.size):
        cands = ((wrap(p[k]), wrap(r[k])), pitch_roll_copy(float(p[k]), float(r[k]), 180.0))
        out_p[k], out_r[k] = min(
            cands, key=lambda c: abs(wrap(c[0] - out_p[k - 1])) + abs(wrap(c[1] - out_r[k - 1]))
        )
    return out_p, out_r


BASIN_LINK_CELLS = 5.0
"""Grid cells within which neighbouring minima of a landscape map are one basin: a valley's
minima step by about three cells where it runs obliquely to the grid."""


def minimum_groups(minima: np.ndarray, link: float) -> list[np.ndarray]:
    """The landscape's minima grouped into valleys: chains of minima whose orientations lie
    within ``link`` (rad) of a neighbour in the chain (single linkage on the sphere of up
    directions), each group's indices sorted by height, lowest first.

    A flat valley of the landscape holds many grid minima of nearly one height along an arc
    (docs/landscape.md); each group is one resting basin for the figure.

    Parameters
    ----------
    minima : ndarray, shape (k, 3)
        (pitch, roll, z_com) of each minimum (rad, rad, m).
    link : float
        Largest angle (rad) between neighbouring minima of one group.

    Returns
    -------
    list of ndarray of int
        One array per group, ordered by each group's lowest height.
    """
    from selfright.geometry.orientation import up_direction

    minima = np.asarray(minima, dtype=float).reshape(-1, 3)
    up = up_direction(minima[:, 0], minima[:, 1])
    near = (up @ up.T) >= np.cos(link)
    group = np.arange(len(minima))
    for _ in range(len(minima)):  # spread the smallest index over each connected set
        new = np.min(np.where(near, group[None, :], len(minima)), axis=1)
        if np.array_equal(new, group):
            break
        group = new
    groups = [np.flatnonzero(group == g) for g in np.unique(group)]
    groups = [g[np.argsort(minima[g, 2], kind="stable")] for g in groups]
    return sorted(groups, key=lambda g: float(minima[g[0], 2]))


def _convention_note(ls: Landscape) -> str:
    """How the figure's (pitch, roll) reads in theta_body (docs/conventions.md)."""
    from selfright.geometry.orientation import theta_body_from_pitch_roll

    def theta(point: np.ndarray) -> float:
        return float(_deg(theta_body_from_pitch_roll(point[0], point[1])))

    return (
        r"$R = R_y(\mathrm{pitch})\,R_x(\mathrm{roll})$: upright (0, 0); upside down "
        r"(0, $\pm$180), where $\theta_\mathrm{body}$ = -90 deg."
        "\n"
        r"At roll 0 $\theta_\mathrm{body}$ = 90 - pitch, at roll $\pm$180 "
        r"$\theta_\mathrm{body}$ = pitch - 90 (docs/conventions.md)."
        "\n"
        rf"$\theta_\mathrm{{body}}$: start {theta(ls.start):.0f}, saddle {theta(ls.saddle):.0f}, "
        rf"upright {theta(ls.target):.0f} deg"
    )


def landscape_map(ls: Landscape) -> Figure:
    """Heat map of the CoM height over pitch and roll with the basins, saddle and path (docs/landscape.md).

    Every orientation appears twice on the torus, at (p, r) and (180 - p, r + 180); the
    basins are drawn at both, the path through whichever copy keeps it continuous. The grid's
    minima along one flat valley are one basin (:func:`minimum_groups`, linked within
    :data:`BASIN_LINK_CELLS` grid cells), marked once at its lowest minimum. A note under the axes says how (pitch, roll)
    relates to theta_body and gives the start's, the saddle's and the target's theta_body.

    Parameters
    ----------
    ls : selfright.models.landscape.Landscape
        The landscape: CoM height (m) over the pitch x roll grid, its minima, saddle and path.
    """
    fig, ax = plt.subplots(figsize=(6.4, 5.8), constrained_layout=True)
    res = float(_deg(ls.resolution))
    extent = (-180.0 - res / 2, 180.0 - res / 2, -180.0 - res / 2, 180.0 - res / 2)
    im = ax.imshow(
        ls.z_com.T * 100.0,
        origin="lower",
        extent=extent,
        cmap="viridis",
        aspect="equal",
        interpolation="nearest",
    )
    fig.colorbar(im, ax=ax, label=r"$z_\mathrm{CoM}$ (cm)")

    def both(p: np.ndarray, r: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        pc, rc = pitch_roll_copy(p, r, 180.0)
        return np.concatenate([p, pc]), np.concatenate([r, rc])

    groups = minimum_groups(ls.minima, BASIN_LINK_CELLS * float(ls.resolution))
    lowest = ls.minima[[int(g[0]) for g in groups]].reshape(-1, 3)
    mp, mr = both(_deg(lowest[:, 0]), _deg(lowest[:, 1]))
    (basins,) = ax.plot(
        mp,
        mr,
        "wD",
        ms=5,
        mec="k",
        mew=0.6,
        label=f"basins ({len(groups)}, of {len(ls.minima)} grid minima)",
    )
    basins.set_gid("basins")
    pp, pr = _broken(*_continuous_copy(_deg(ls.path[:, 0]), _deg(ls.path[:, 1])), 3.0 * res)
    ax.plot(pp, pr, "r-", lw=1.2, label="path")
    for point, marker, size, name in (
        (ls.start, "wo", 10, "start"),  # larger, so that a saddle beside it leaves it seen
        (ls.target, "ws", 7, "upright"),
        (ls.saddle, "rX", 7, "saddle"),
    ):
        bp, br = both(_deg(point[:1]), _deg(point[1:2]))
        ax.plot(bp, br, marker, ms=size, mec="k", label=name)
    ax.set_xlim(extent[0], extent[1])
    ax.set_ylim(extent[2], extent[3])
    ax.set_xlabel("pitch (deg)")
    ax.set_ylabel("roll (deg)")
    ax.set_title(
        f"{_plain(ls.label)}\nbarrier {ls.barrier * 1e3:.3g} mm, heading change "
        f"{float(_deg(ls.heading_change)):.0f} deg",
        fontsize=9,
    )
    ax.legend(loc="upper left", bbox_to_anchor=(0.0, -0.11), ncol=3, fontsize=7, frameon=False)
    fig.text(0.5, 0.0, _convention_note(ls), ha="center", va="top", fontsize=7, gid="convention")
    return fig


def _centred_edges(x: np.ndarray) -> np.ndarray:
    """Cell edges around sorted centres ``x`` (deg), shape (n,) -> (n + 1,)."""
    if x.size == 1:
        return np.array([x[0] - 1.0, x[0] + 1.0])
    mid = (x[:-1] + x[1:]) / 2.0
    return np.concatenate([[2.0 * x[0] - mid[0]], mid, [2.0 * x[-1] - mid[-1]]])


def landscape_barrier_map(grid: BarrierGrid) -> Figure:
    """The landscape barrier (mm) and the path's heading change over theta_L x theta_R.

    Parameters
    ----------
    grid : selfright.models.landscape.BarrierGrid
        Barrier (m) and heading change (rad) over the wing openings theta_L x theta_R (rad).
    """
    fig, axes = plt.subplots(1, 2, figsize=(11.0, 4.4), constrained_layout=True)
    tl, tr = _deg(grid.theta_L), _deg(grid.theta_R)
    edges_l, edges_r = _centred_edges(tl), _centred_edges(tr)
    panels = (
        (grid.barrier * 1e3, "barrier to upright (mm)", "magma_r"),
        (_deg(grid.heading_change), "heading change along the path (deg)", "cividis"),
    )
    for ax, (data, label, cmap) in zip(axes, panels, strict=True):
        mesh = ax.pcolormesh(edges_r, edges_l, data, cmap=cmap, shading="flat")
        fig.colorbar(mesh, ax=ax, label=label)
        ax.set_xlabel(r"$\theta_R$ (deg)")
        ax.set_ylabel(r"$\theta_L$ (deg)")
        ax.set_aspect("equal")
    axes[0].set_title(
        f"{_plain(grid.label)}: landscape barrier ({float(_deg(grid.resolution)):g} deg grid)"
    )
    axes[1].set_title(f"{_plain(grid.label)}: heading change")
    return fig


def __getattr__(name: str) -> object:
    """The deprecated ``morphology_sweep``: warn, then give :func:`morphology_map`."""
    return deprecation.forward(
        __name__, name, {"morphology_sweep": "selfright.report.figures.morphology_map"}
    )
