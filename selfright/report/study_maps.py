"""The P_right maps of a sweep beside what the study reports for the same grid (Li, Kessens,
Fearing & Full 2017, Figs. 4a, 5a and 10b; docs/calibration.md).

The study's maps are not published as numbers; what it reports is the pattern that the
calibration's observations state: for the symmetric protocol, never at or below 40 deg, always
at or above 60 deg, and in between a boundary that depends on the speed; for the asymmetric
one, about 0 for small symmetric openings, about 0.5 for small asymmetric ones, above 0.8 when
both openings are large. :func:`study_pattern` turns that pattern into a map on the sweep's
grid, and :func:`study_comparison` draws it beside the sweep's own P_right.
"""

from __future__ import annotations

import matplotlib.pyplot as plt
import numpy as np
from matplotlib import patheffects
from matplotlib.figure import Figure

from selfright.calibration.asymmetric import AsymmetricTargets
from selfright.calibration.observations import ALWAYS_THETA, ANGLE_RESOLUTION, NEVER_THETA
from selfright.experiments.summary import SweepSummary
from selfright.report import figures
from selfright.units import DEG


def study_pattern(
    summary: SweepSummary, targets: AsymmetricTargets | None = None
) -> tuple[np.ndarray, np.ndarray]:
    """The study's reported P_right on ``summary``'s grid, and a label for each cell.

    Parameters
    ----------
    summary : SweepSummary
        A symmetric (theta_wing x omega_wing) or asymmetric (theta_left x theta_right) sweep.
    targets : AsymmetricTargets, optional
        The asymmetric observations' numbers; default the study's.

    Returns
    -------
    values : ndarray, shape (n0, n1)
        The reported P_right (-), NaN where the study states a trend but no value, or nothing.
    labels : ndarray of str, shape (n0, n1)
        What the cell shows: the value (``"0"``, ``"1"``, ``"~0"``, ``"~0.5"``, ``">0.8"``),
        ``"speed"`` for the speed-dependent band, ``"-"`` where nothing is reported.
    """
    k0, k1 = summary.grid_keys
    a, b = summary.axis(k0), summary.axis(k1)
    values = np.full((a.size, b.size), np.nan)
    labels = np.full((a.size, b.size), "-", dtype=object)
    eps = ANGLE_RESOLUTION
    if (k0, k1) == ("theta_wing", "omega_wing"):
        for i, th in enumerate(a):
            if th <= NEVER_THETA + eps:
                values[i], labels[i] = 0.0, "0"
            elif th >= ALWAYS_THETA - eps:
                values[i], labels[i] = 1.0, "1"
            else:
                labels[i] = "speed"
        return values, labels
    t = AsymmetricTargets() if targets is None else targets
    for i, left in enumerate(a):
        for j, right in enumerate(b):
            small = max(left, right) <= t.small_theta + eps
            if small and abs(left - right) <= eps:
                values[i, j], labels[i, j] = t.p_small_symmetric, f"~{t.p_small_symmetric:g}"
            elif small:
                values[i, j], labels[i, j] = t.p_small_asymmetric, f"~{t.p_small_asymmetric:g}"
            elif min(left, right) > t.large_theta + eps:
                values[i, j], labels[i, j] = (1.0 + t.p_large) / 2.0, f">{t.p_large:g}"
    return values, labels


def study_comparison(summary: SweepSummary) -> Figure:
    """The study's reported P_right pattern (left) beside the sweep's P_right (right).

    Parameters
    ----------
    summary : SweepSummary
        A symmetric or asymmetric sweep's per-cell aggregates.
    """
    values, labels = study_pattern(summary)
    fig, (left, right) = plt.subplots(1, 2, figsize=(10.5, 4.2))
    k0, k1 = summary.grid_keys
    y, x = summary.axis(k0) / DEG, summary.axis(k1) / DEG
    mesh = left.pcolormesh(
        figures._cell_edges(x),
        figures._cell_edges(y),
        np.ma.masked_invalid(values),
        cmap="viridis",
        vmin=0.0,
        vmax=1.0,
        shading="flat",
    )
    for i, yi in enumerate(y):
        for j, xj in enumerate(x):
            if labels[i, j] == "-":
                continue  # marked below, as every map marks a cell without a value
            left.text(
                xj,
                yi,
                labels[i, j],
                ha="center",
                va="center",
                fontsize=7,
                path_effects=[patheffects.withStroke(linewidth=2, foreground="white")],
            )
    figures.mark_missing(left, x, y, np.where(labels == "-", np.nan, 0.0), label="not reported")
    left.set_xticks(x)
    left.set_yticks(y)
    left.set_xlabel(figures._SWEEP_AXIS_LABELS.get(k1, k1))
    left.set_ylabel(figures._SWEEP_AXIS_LABELS.get(k0, k0))
    left.set_title("reported by the study (the pattern it states)")
    fig.colorbar(mesh, ax=left, label=r"$P_\mathrm{right}$")
    _, _, z = summary.grid("p_right")
    figures._sweep_map(
        right, summary, z, r"$P_\mathrm{right}$", "viridis", ".2f", 0.0, 1.0, missing="errors only"
    )
    right.set_title(
        f"{figures._plain(summary.preset)}: this model, {summary.trials_per_cell} trials/cell"
    )
    fig.tight_layout()
    return fig
