"""The figure of a design map: one measure over one or two morphology fields (docs/design.md).

Like the study's Fig. 9 (theta_req over eps x mu), with the base design marked. Lengths are
drawn in centimetres and angles in degrees (docs/conventions.md).
"""

from __future__ import annotations

import math
from typing import TYPE_CHECKING

import numpy as np
from matplotlib.figure import Figure

from selfright.report import figures

if TYPE_CHECKING:
    from selfright.experiments.design import DesignMap

import matplotlib.pyplot as plt  # noqa: E402  (after figures, which selects the Agg backend)


def display_values(dm: DesignMap) -> np.ndarray:
    """The map's values as drawn: lengths (m) in cm, others as stored; NaN where undefined.

    Parameters
    ----------
    dm : DesignMap
        A finished design map.
    """
    scale = 100.0 if dm.column.endswith("_m") else 1.0
    return np.asarray(dm.values, dtype=float) * scale


def design_map_figure(dm: DesignMap) -> Figure:
    """The design map: a line over one field, or a coloured grid over two, base design marked.

    Parameters
    ----------
    dm : DesignMap
        A finished design map (:func:`selfright.experiments.design.run_design`).
    """
    from selfright.experiments.design import MEASURE_LABELS

    z = display_values(dm)
    label = MEASURE_LABELS[dm.measure]
    fig, ax = plt.subplots(figsize=(6.0, 4.4), constrained_layout=True)
    if len(dm.axes) == 1:
        x = np.asarray(dm.axes[0].values, dtype=float)
        order = np.argsort(x)
        ax.plot(x[order], z[order], "o-", color="tab:blue", ms=3)
        ax.set_xlabel(dm.axes[0].key)
        ax.set_ylabel(label)
        if math.isfinite(dm.base[0]):
            ax.axvline(dm.base[0], color="k", ls=":", lw=1.0)
            ax.annotate(
                f"base ({figures._plain(dm.name)})",
                (dm.base[0], 0.98),
                xycoords=("data", "axes fraction"),
                rotation=90,
                va="top",
                fontsize=8,
            )
    else:
        y = np.asarray(dm.axes[0].values, dtype=float)
        x = np.asarray(dm.axes[1].values, dtype=float)
        oy, ox = np.argsort(y), np.argsort(x)
        y, x, z = y[oy], x[ox], z[oy][:, ox]
        mesh = ax.pcolormesh(
            _edges(x), _edges(y), np.ma.masked_invalid(z), cmap="viridis", shading="flat"
        )
        fig.colorbar(mesh, ax=ax, label=label)
        ax.set_xlabel(dm.axes[1].key)
        ax.set_ylabel(dm.axes[0].key)
        by, bx = dm.base
        if math.isfinite(bx) and math.isfinite(by):
            ax.plot(bx, by, "w*", ms=14, mec="k", label=f"base ({figures._plain(dm.name)})")
            ax.legend(loc="best", fontsize=8)
    ax.set_title(f"Design map of {figures._plain(dm.name)}: {label}")
    return fig


def _edges(x: np.ndarray) -> np.ndarray:
    """Cell edges around the sorted centres ``x`` (n,) -> (n + 1,), for any spacing."""
    if x.size == 1:
        half = 0.5 * max(abs(float(x[0])), 1.0) * 0.1
        return np.array([x[0] - half, x[0] + half])
    mid = (x[:-1] + x[1:]) / 2.0
    return np.concatenate([[2 * x[0] - mid[0]], mid, [2 * x[-1] - mid[-1]]])
