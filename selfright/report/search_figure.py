"""The convergence of a calibration's search (docs/calibration.md): each candidate's criterion
and the best so far against the evaluation number, one line per search (a structure)."""

from __future__ import annotations

from collections.abc import Mapping, Sequence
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


def structure_convergence_figure(
    curve: ConvergenceCurve, labels: Sequence[str], title: str = ""
) -> Figure:
    """The convergence of a search across structures (docs/calibration.md): against the
    evaluation number of the whole search, each structure's best criterion J so far (from its
    first evaluation on) with its candidates as dots, and the best J overall in grey (a log
    scale where every J > 0 and they span more than a factor of 10).

    Parameters
    ----------
    curve : ConvergenceCurve
        The whole search's curve, whose ``stage`` is each candidate's structure index, shape
        (n,).
    labels : sequence of str
        The structures' labels, by index.
    title : str
        The figure's title.
    """
    fig, ax = plt.subplots(figsize=(6.4, 4.0))
    n = np.arange(1, len(curve.criterion) + 1)
    j = np.asarray(curve.criterion, dtype=float)
    stage = np.asarray(curve.stage, dtype=int)
    ax.step(
        n, curve.best_criterion, where="post", color="k", lw=3.0, alpha=0.3, label="best overall"
    )
    for k, label in enumerate(labels):
        mine = stage == k
        if not mine.any():
            continue
        colour = f"C{k % 10}"
        first = int(np.argmax(mine))
        best = np.minimum.accumulate(np.where(mine, j, np.inf)[first:])
        ax.plot(n[mine], j[mine], ".", color=colour, alpha=0.5, ms=4)
        ax.step(n[first:], best, where="post", color=colour, lw=1.0, label=f"{label}: best J")
    if j.size and j.min() > 0 and j.max() > 10.0 * j.min():
        ax.set_yscale("log")
    ax.set_xlabel("evaluation (all structures)")
    ax.set_ylabel("criterion J (-)")
    ax.set_title(title or "convergence of the search across structures")
    ax.grid(True, alpha=0.3)
    ax.legend(fontsize=7)
    fig.tight_layout()
    return fig
