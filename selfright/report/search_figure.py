"""The convergence of a calibration's search (docs/calibration.md): each candidate's criterion
and the best so far against the evaluation number, one line per search (a structure)."""

from __future__ import annotations

from collections.abc import Mapping
from typing import TYPE_CHECKING

import numpy as np
from matplotlib.figure import Figure

from selfright.report import figures

if TYPE_CHECKING:
    from selfright.calibration.search import ConvergenceCurve

import matplotlib.pyplot as plt  # noqa: E402  (after figures, which selects the Agg backend)


def convergence_figure(curves: Mapping[str, ConvergenceCurve], title: str = "") -> Figure:
    """The best criterion J so far against the evaluation (log scale where all J > 0), with
    each candidate's J as dots, for each named search.

    Parameters
    ----------
    curves : mapping of str to ConvergenceCurve
        Each search's curve, by its label (the structure).
    title : str
        The figure's title.
    """
    fig, ax = plt.subplots(figsize=(6.4, 4.0))
    positive = True
    for k, (label, c) in enumerate(curves.items()):
        n = np.arange(1, len(c.criterion) + 1)
        colour = f"C{k}"
        ax.plot(n, c.criterion, ".", color=colour, alpha=0.3, ms=3)
        ax.step(n, c.best_criterion, where="post", color=colour, label=f"{label}: best J")
        ax.step(
            n,
            c.best_misfit,
            where="post",
            color=colour,
            ls="--",
            lw=0.8,
            label=f"{label}: its misfit",
        )
        positive &= bool(np.all(np.asarray(c.criterion) > 0))
    if positive and curves:
        ax.set_yscale("log")
    ax.set_xlabel("evaluation")
    ax.set_ylabel("criterion J (-)")
    ax.set_title(title or "convergence of the search")
    ax.grid(True, alpha=0.3)
    if curves:
        ax.legend(fontsize=8)
    fig.tight_layout()
    _ = figures  # the Agg backend
    return fig
