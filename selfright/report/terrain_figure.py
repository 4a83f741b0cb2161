"""P_right against slope, facing downhill, across and uphill (docs/terrain.md).

The figure takes finished ``p_right`` design maps over ``slope_deg`` (first axis) and
``slope_dir_deg`` (second axis), one map per opening, as ``selfright design --vary
slope_deg=... --vary slope_dir_deg=0,90,180 --measure p_right`` writes them; it draws one panel
per direction and one line per opening. Angles are in degrees (docs/conventions.md).

The figures of a terrain sweep (``selfright sweep terrain``,
:class:`~selfright.experiments.terrain_sweep.TerrainSweepResult`) take its result:
P_right against slope (:func:`terrain_p_right_figure`), the boundary opening against slope
(:func:`terrain_boundary_figure`), every ground's P_right map (:func:`terrain_p_right_maps`)
and the outcomes (:func:`terrain_outcomes_figure`).
"""

from __future__ import annotations

from collections.abc import Mapping
from typing import TYPE_CHECKING, cast

import numpy as np
from matplotlib.figure import Figure

from selfright.errors import InputError
from selfright.report import figures  # noqa: F401  (selects the Agg backend)

if TYPE_CHECKING:
    from matplotlib.axes import Axes

    from selfright.experiments.design import DesignMap
    from selfright.experiments.terrain_sweep import TerrainSweepResult

import matplotlib.pyplot as plt  # noqa: E402  (after figures, which selects the Agg backend)

FACING = {0.0: "facing downhill", 90.0: "across the slope", 180.0: "facing uphill"}
"""Panel titles by ``slope_dir_deg`` (docs/terrain.md)."""


def p_right_slope_figure(maps: Mapping[float, DesignMap], *, trials: int | None = None) -> Figure:
    """P_right against slope, one panel per downhill direction, one line per opening.

    Parameters
    ----------
    maps : mapping of float to DesignMap
        Opening theta_wing (deg) -> its ``p_right`` map over ``slope_deg`` x
        ``slope_dir_deg``, values shape (n_slopes, n_directions).
    trials : int, optional
        Trials per point, for the title.

    Returns
    -------
    matplotlib.figure.Figure
    """
    if not maps:
        raise InputError("p_right_slope_figure needs at least one design map")
    first = next(iter(maps.values()))
    keys = tuple(a.key for a in first.axes)
    if keys != ("slope_deg", "slope_dir_deg") or first.measure != "p_right":
        raise InputError("the maps must be p_right over slope_deg x slope_dir_deg")
    slopes = np.asarray(first.axes[0].values, dtype=float)
    directions = list(first.axes[1].values)
    fig, axes = plt.subplots(
        1, len(directions), figsize=(4.0 * len(directions), 3.4), sharey=True, squeeze=False
    )
    for j, (ax, d) in enumerate(zip(axes[0], directions, strict=True)):
        for theta, dm in sorted(maps.items()):
            ax.plot(slopes, np.asarray(dm.values)[:, j], marker="o", label=f"{theta:g} deg")
        ax.set_title(FACING.get(float(d), f"slope_dir {d:g} deg"))
        ax.set_xlabel("slope (deg)")
        ax.set_ylim(-0.05, 1.05)
        ax.grid(alpha=0.3)
    axes[0][0].set_ylabel("P_right")
    axes[0][-1].legend(title="theta_wing", fontsize=8)
    note = "" if trials is None else f", {trials} {'trial' if trials == 1 else 'trials'} per point"
    fig.suptitle(f"{first.name}: P_right on a slope{note}")
    fig.tight_layout()
    return fig


def _facing_axes(n: int, height: float = 3.4) -> tuple[Figure, np.ndarray]:
    fig, axes = plt.subplots(1, n, figsize=(4.0 * n, height), sharey=True, squeeze=False)
    return fig, axes[0]


def _facing(d: float) -> str:
    deg = round(float(np.degrees(d)), 6)
    return FACING.get(deg, f"slope_dir {deg:g} deg")


def terrain_p_right_figure(result: TerrainSweepResult) -> Figure:
    """P_right against slope of a terrain sweep, one panel per downhill direction, one line per
    opening, each point over every speed of the sweep (docs/terrain.md).

    Each line carries the gid ``"p_right <j> <k>"`` (direction j, opening k).

    Parameters
    ----------
    result : TerrainSweepResult
        A finished terrain sweep (:func:`selfright.experiments.terrain_sweep.read_terrain_sweep`).
    """
    p = result.p_right_by_opening()
    slopes = np.degrees(result.slopes)
    fig, axes = _facing_axes(len(result.slope_dirs))
    colours = plt.get_cmap("viridis")(np.linspace(0.0, 0.9, len(result.theta_wing)))
    for j, (ax, d) in enumerate(zip(axes, result.slope_dirs, strict=True)):
        for k, theta in enumerate(result.theta_wing):
            (line,) = ax.plot(
                slopes, p[:, j, k], "o-", color=colours[k], label=f"{np.degrees(theta):g} deg"
            )
            line.set_gid(f"p_right {j} {k}")
        ax.set(title=_facing(d), xlabel="slope (deg)", ylim=(-0.05, 1.05))
        ax.grid(alpha=0.3)
    axes[0].set_ylabel(r"$P_\mathrm{right}$ (all speeds)")
    axes[-1].legend(
        title=r"$\theta_\mathrm{wing}$", fontsize=7, loc="upper left", bbox_to_anchor=(1.01, 1.0)
    )
    n = result.trials_per_cell * len(result.omega_wing)
    fig.suptitle(
        f"{result.preset}: P_right on a slope, {n} {'trial' if n == 1 else 'trials'} per point"
    )
    fig.tight_layout()
    return fig


def terrain_boundary_figure(result: TerrainSweepResult) -> Figure:
    """The boundary opening against slope, one panel per downhill direction, one line per
    speed (docs/terrain.md): the smallest opening of the grid with P_right >= 0.5
    (:meth:`~selfright.experiments.terrain_sweep.TerrainSweepResult.boundary_opening`).
    A slope where no opening of the grid rights that often is drawn as a triangle above the
    grid. Each line carries the gid ``"boundary <j> <m>"`` (direction j, speed m).

    Parameters
    ----------
    result : TerrainSweepResult
    """
    b = np.degrees(result.boundary_opening())
    slopes = np.degrees(result.slopes)
    top = float(np.degrees(max(result.theta_wing))) + 5.0
    fig, axes = _facing_axes(len(result.slope_dirs))
    colours = plt.get_cmap("plasma")(np.linspace(0.0, 0.85, len(result.omega_wing)))
    for j, (ax, d) in enumerate(zip(axes, result.slope_dirs, strict=True)):
        for m, omega in enumerate(result.omega_wing):
            (line,) = ax.plot(
                slopes, b[:, j, m], "o-", color=colours[m], label=f"{np.degrees(omega):g} deg/s"
            )
            line.set_gid(f"boundary {j} {m}")
            above = ~np.isfinite(b[:, j, m])
            ax.plot(slopes[above], np.full(above.sum(), top), "^", color=colours[m], ms=5)
        ax.axhline(top, color="0.6", lw=0.8, ls="--")
        ax.set(title=_facing(d), xlabel="slope (deg)")
        ax.grid(alpha=0.3)
    axes[0].set_ylabel(r"boundary $\theta_\mathrm{wing}$ (deg)")
    axes[0].text(0.02, 0.97, "triangles: above the grid", transform=axes[0].transAxes,
                 va="top", fontsize=7)  # fmt: skip
    axes[-1].legend(
        title=r"$\omega_\mathrm{wing}$", fontsize=7, loc="upper left", bbox_to_anchor=(1.01, 1.0)
    )
    fig.suptitle(f"{result.preset}: smallest opening with P_right >= 0.5")
    fig.tight_layout()
    return fig


def terrain_p_right_maps(result: TerrainSweepResult) -> Figure:
    """The P_right map (theta_wing x omega_wing) of every ground: one row per downhill
    direction, one column per slope (docs/terrain.md). Each image carries the gid
    ``"map <i> <j>"`` (slope i, direction j).

    Parameters
    ----------
    result : TerrainSweepResult
    """
    p = result.grid("p_right")
    n_s, n_d = len(result.slopes), len(result.slope_dirs)
    fig, axes = plt.subplots(
        n_d, n_s, figsize=(1.9 * n_s + 1.2, 2.0 * n_d + 0.6), sharex=True, sharey=True,
        squeeze=False, constrained_layout=True,
    )  # fmt: skip
    theta, omega = np.degrees(result.theta_wing), np.degrees(result.omega_wing)
    image = None
    for i, j in np.ndindex(n_s, n_d):
        ax = cast("Axes", axes[j, i])
        image = ax.imshow(
            p[i, j], origin="lower", cmap="viridis", vmin=0.0, vmax=1.0, aspect="auto",
            extent=(-0.5, len(omega) - 0.5, -0.5, len(theta) - 0.5),
        )  # fmt: skip
        image.set_gid(f"map {i} {j}")
        ax.set_xticks(range(len(omega)), [f"{w:g}" for w in omega], fontsize=6)
        ax.set_yticks(range(len(theta)), [f"{t:g}" for t in theta], fontsize=6)
        if j == 0:
            ax.set_title(f"{np.degrees(result.slopes[i]):g} deg", fontsize=8)
        if i == 0:
            ax.set_ylabel(f"{_facing(result.slope_dirs[j])}\n" + r"$\theta_\mathrm{wing}$ (deg)",
                          fontsize=7)  # fmt: skip
        if j == n_d - 1:
            ax.set_xlabel(r"$\omega_\mathrm{wing}$ (deg/s)", fontsize=7)
    if image is not None:
        fig.colorbar(image, ax=axes, shrink=0.8, label=r"$P_\mathrm{right}$")
    fig.suptitle(
        f"{result.preset}: P_right maps by slope (columns) and direction (rows), "
        f"{result.trials_per_cell} trials per cell"
    )
    return fig


def terrain_outcomes_figure(result: TerrainSweepResult) -> Figure:
    """Each ground's trials by outcome (fractions, stacked) against slope, one panel per
    downhill direction, in the outcome colours of :data:`selfright.report.figures.OUTCOME_COLOURS`
    (``slid`` included). Each bar carries the gid ``"<outcome> <i> <j>"``.

    Parameters
    ----------
    result : TerrainSweepResult
    """
    from selfright.report.figures import OUTCOME_COLOURS, SWEEP_OUTCOMES

    f = result.outcome_fractions(SWEEP_OUTCOMES)
    slopes = np.degrees(result.slopes)
    width = 0.8 * float(np.min(np.diff(slopes))) if len(slopes) > 1 else 1.0
    fig, axes = _facing_axes(len(result.slope_dirs))
    for j, (ax, d) in enumerate(zip(axes, result.slope_dirs, strict=True)):
        bottom = np.zeros(len(slopes))
        for k, outcome in enumerate(SWEEP_OUTCOMES):
            bars = ax.bar(slopes, f[:, j, k], width, bottom=bottom,
                          color=OUTCOME_COLOURS[outcome], label=outcome.replace("_", "-"))  # fmt: skip
            for i, bar in enumerate(bars):
                bar.set_gid(f"{outcome} {i} {j}")
            bottom += f[:, j, k]
        ax.set(title=_facing(d), xlabel="slope (deg)", ylim=(0.0, 1.0), xticks=slopes)
    axes[0].set_ylabel("fraction of trials")
    axes[-1].legend(fontsize=7, loc="upper left", bbox_to_anchor=(1.01, 1.0))
    fig.suptitle(f"{result.preset}: outcomes on a slope")
    fig.tight_layout()
    return fig
