"""P_right against slope, facing downhill, across and uphill (docs/terrain.md).

The figure takes finished ``p_right`` design maps over ``slope_deg`` (first axis) and
``slope_dir_deg`` (second axis), one map per opening, as ``selfright design --vary
slope_deg=... --vary slope_dir_deg=0,90,180 --measure p_right`` writes them; it draws one panel
per direction and one line per opening. Angles are in degrees (docs/conventions.md).
"""

from __future__ import annotations

from collections.abc import Mapping
from typing import TYPE_CHECKING

import numpy as np
from matplotlib.figure import Figure

from selfright.errors import InputError
from selfright.report import figures  # noqa: F401  (selects the Agg backend)

if TYPE_CHECKING:
    from selfright.experiments.design import DesignMap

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
    note = "" if trials is None else f", {trials} trials per point"
    fig.suptitle(f"{first.name}: P_right on a slope{note}")
    fig.tight_layout()
    return fig
