"""The figure of a landscape scan: barrier against joint angle (docs/assembly.md)."""

from __future__ import annotations

from typing import TYPE_CHECKING

import numpy as np

if TYPE_CHECKING:
    from matplotlib.figure import Figure

    from selfright.models.landscape_scan import LandscapeScan


def barrier_against_angle(scan: LandscapeScan) -> Figure:
    """Barrier to upright and escape barrier (mm) against the first varied joint angle (deg).

    For two variables, one line per value of the second.

    Parameters
    ----------
    scan : selfright.models.landscape_scan.LandscapeScan
        The scan's results.
    """
    import matplotlib.pyplot as plt

    fig, ax = plt.subplots(figsize=(6.0, 4.0))
    x = np.degrees(scan.values[:, 0])
    if len(scan.variables) == 1:
        ax.plot(x, scan.barrier * 1e3, "-", label="barrier to upright")
        ax.plot(x, scan.escape_barrier * 1e3, "--", label="escape barrier")
    else:
        second = np.degrees(scan.values[:, 1])
        for v in np.unique(second):
            keep = second == v
            ax.plot(
                x[keep], scan.barrier[keep] * 1e3, "-", label=f"{scan.variables[1]} = {v:g} deg"
            )
    ax.set_xlabel(f"{scan.variables[0]} (deg)")
    ax.set_ylabel("barrier (mm of CoM rise)")
    ax.set_title(f"{scan.label} (start: {scan.start_mode})", fontsize=9)
    ax.grid(alpha=0.3)
    ax.legend(fontsize=7)
    return fig
