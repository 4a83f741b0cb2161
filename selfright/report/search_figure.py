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
    """The best criterion J so far against the evaluation, with the misfit J_obs of that best
    candidate dashed and each candidate's J as dots, for each named search (a log scale where
    every J > 0 and they span more than a factor of 10).

    Parameters
    ----------
    curves : mapping of str to ConvergenceCurve
        Each search's curve, by its label (the structure).
    title : str
        The figure's title.
    """
    fig, ax = plt.subplots(figsize=(6.4, 4.0))
    values: list[float] = []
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
        values += list(c.criterion)
    if values and min(values) > 0 and max(values) > 10.0 * min(values):
        ax.set_yscale("log")
    ax.set_xlabel("evaluation")
    ax.set_ylabel("criterion J, misfit J_obs (-)")
    ax.set_title(title or "convergence of the search")
    ax.grid(True, alpha=0.3)
    if curves:
        ax.legend(fontsize=8)
    fig.tight_layout()
    _ = figures  # the Agg backend
    return fig
