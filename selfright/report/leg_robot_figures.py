"""Figures of the leg-assisted winged robot (docs/leg-robot.md), one function per figure.

Each takes the result objects of :mod:`selfright.experiments.leg_robot` and returns a
matplotlib Figure; nothing here simulates.
"""

from __future__ import annotations

from collections.abc import Mapping, Sequence
from typing import Any

import numpy as np

from selfright.experiments.leg_robot import LegBarriers
from selfright.units import DEG


def barrier_figure(barriers: LegBarriers) -> Any:
    """The pitch and roll barriers (mJ) against wing opening (deg), as the paper's Figure 7.

    Parameters
    ----------
    barriers : LegBarriers
    """
    import matplotlib.pyplot as plt

    fig, ax = plt.subplots(figsize=(5.0, 3.4), layout="constrained")
    w = barriers.wing / DEG
    ax.plot(w, 1e3 * barriers.pitch, "o-", color="tab:blue", ms=3, label="pitch barrier")
    ax.plot(w, 1e3 * barriers.roll, "o-", color="tab:red", ms=3, label="roll barrier")
    ax.plot(w, 1e3 * barriers.barrier, ":", color="0.3", label="minimax barrier to upright")
    ax.set_xlabel("wing opening (deg)")
    ax.set_ylabel("potential energy barrier (mJ)")
    ax.set_ylim(bottom=0)
    ax.legend(frameon=False, fontsize=8)
    ax.set_title("Leg-assisted robot: barriers as the wings open", fontsize=9)
    return fig


def p_right_figure(table: Mapping[tuple[float, float], Mapping[str, float]]) -> Any:
    """P_right per attempt against leg amplitude, one line per wing amplitude, and the modes.

    Parameters
    ----------
    table : mapping
        :func:`~selfright.experiments.leg_robot.p_right_table`.
    """
    import matplotlib.pyplot as plt

    wings = sorted({w for w, _ in table})
    legs = sorted({g for _, g in table})
    fig, (ax, bx) = plt.subplots(1, 2, figsize=(8.0, 3.4), layout="constrained")
    colours = plt.get_cmap("viridis")(np.linspace(0.1, 0.8, len(wings)))
    for w, c in zip(wings, colours, strict=True):
        p = [table[(w, g)]["p_right_per_attempt"] for g in legs]
        ax.plot(np.array(legs) / DEG, p, "o-", color=c, label=f"wings {w / DEG:.0f} deg")
    ax.set_xlabel("leg amplitude (deg)")
    ax.set_ylabel("P_right per attempt")
    ax.set_ylim(-0.03, 1.03)
    ax.legend(frameon=False, fontsize=8)
    labels = [f"{w / DEG:.0f}/{g / DEG:.0f}" for w in wings for g in legs]
    roll = [table[(w, g)]["n_roll"] for w in wings for g in legs]
    pitch = [table[(w, g)]["n_pitch"] for w in wings for g in legs]
    x = np.arange(len(labels))
    bx.bar(x, roll, color="tab:red", label="roll")
    bx.bar(x, pitch, bottom=roll, color="tab:blue", label="pitch")
    bx.set_xticks(x, labels, rotation=90, fontsize=7)
    bx.set_xlabel("wing / leg amplitude (deg)")
    bx.set_ylabel("righted trials")
    bx.legend(frameon=False, fontsize=8)
    return fig


def strip_figure(frames: Sequence[np.ndarray], times: Sequence[float]) -> Any:
    """A frame strip of one trial, each frame titled with its time (s).

    Parameters
    ----------
    frames : sequence of ndarray
        RGB images (h, w, 3), uint8.
    times : sequence of float
        Their times (s).
    """
    import matplotlib.pyplot as plt

    fig, axes = plt.subplots(1, len(frames), figsize=(1.8 * len(frames), 1.8), layout="constrained")
    for ax, f, t in zip(np.atleast_1d(axes), frames, times, strict=True):
        ax.imshow(f)
        ax.set_axis_off()
        ax.set_title(f"{t:.2f} s", fontsize=8)
    return fig
