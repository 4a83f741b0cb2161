"""The grids of the planar analysis and the memory check of their size (docs/planar.md).

The wing-angle grid (:func:`theta_wing_grid`), the eps grid of a morphology map
(:func:`eps_grid`), the defaults of the planar analysis, and :func:`check_size`, which refuses an
analysis whose memory would exceed :data:`selfright.errors.MEMORY_BUDGET` (docs/inputs.md).
"""

from __future__ import annotations

import math

import numpy as np

from selfright.errors import MEMORY_BUDGET, InputError, check_memory, check_range
from selfright.geometry.shape import N_ARC
from selfright.units import DEG

DEFAULT_N_ARC = N_ARC
"""Arc samples of the wing outline (:data:`selfright.geometry.shape.N_ARC`, 160)."""
DEFAULT_STEP = 0.25 * DEG
"""Wing-angle step of the analysis (rad)."""
DEFAULT_END = 180.0 * DEG
"""Largest wing angle explored (rad), whatever the joint limit."""
DEFAULT_DZ_LIMIT = 75.0 * DEG
"""Upper end of the wing-angle range of dz_min (rad); the study's value (docs/planar.md)."""

BYTES_PER_POINT = 160
"""Peak memory (bytes) of :func:`selfright.models.planar.analyse` per wing angle and outline
point: about 130 measured (0.01 to 0.25 deg steps, 160 to 8000 arc samples), with a margin
(docs/inputs.md)."""
BYTES_PER_CELL_POINT = 16
"""Further peak memory (bytes) of :func:`selfright.models.morphology_map.morphology_map` per
(eps, mu) cell, wing angle and outline point: about 13 measured, with a margin
(docs/inputs.md)."""


def theta_wing_grid(step: float = DEFAULT_STEP, end: float = DEFAULT_END) -> np.ndarray:
    """The wing-angle grid 0, step, 2 step, ... up to ``end`` (rad), shape (n_wing,).

    Parameters
    ----------
    step : float
        Grid step (rad), in (0, end].
    end : float
        Last wing angle (rad), in (0, pi]; included when it is a whole number of steps (within
        1e-9 of a step).
    """
    n = _n_steps(step, end)
    check_memory(
        f"theta_wing_step {step / DEG:g} deg needs {n + 1:.4g} wing angles",
        8.0 * (n + 1),
        "use a larger step",
    )
    return np.minimum(np.arange(n + 1) * step, end)  # no rounding past end


def _n_steps(step: float, end: float) -> float:
    """Steps of the wing-angle grid (a float, so that a tiny step cannot overflow)."""
    end = check_range("theta_wing_end", end, 0.0, math.pi, lo_open=True, unit="rad")
    step = check_range("theta_wing_step", step, 0.0, end, lo_open=True, unit="rad")
    return math.floor(end / step + 1e-9)


def _round_up(x: float) -> float:
    """``x`` > 0 rounded up to 3 significant digits (a limit that still holds when printed)."""
    scale = 10.0 ** (math.floor(math.log10(x)) - 2)
    return math.ceil(x / scale * (1.0 - 1e-12)) * scale


def check_size(
    n_arc: int,
    step: float,
    *,
    end: float = DEFAULT_END,
    n_cells: int = 1,
    name: str = "theta_wing_step",
) -> None:
    """Refuse an analysis whose memory would exceed :data:`selfright.errors.MEMORY_BUDGET`.

    The estimate is ``n_wing * n_points * (BYTES_PER_POINT + BYTES_PER_CELL_POINT * n_cells)``
    with ``n_wing`` wing angles of ``step`` (rad) up to ``end``, ``n_points = n_arc + 5`` outline
    points and ``n_cells`` (eps, mu) cells (1 for :func:`selfright.models.planar.analyse`). The message names ``name``
    and the smallest step that fits.

    Parameters
    ----------
    n_arc : int
        Samples of the wing's arc.
    step, end : float
        Wing-angle grid (rad), as :func:`theta_wing_grid` takes it.
    n_cells : int
        (eps, mu) cells of a sweep.
    name : str
        The step's name in the message (the CLI gives its flag).
    """
    n_wing = _n_steps(step, end) + 1.0
    per_angle = (n_arc + 5.0) * (BYTES_PER_POINT + BYTES_PER_CELL_POINT * float(n_cells))
    need = n_wing * per_angle
    if need > MEMORY_BUDGET:
        fits = math.floor(MEMORY_BUDGET / per_angle) - 1
        others = "fewer arc samples" + (" or eps and mu values" if n_cells > 1 else "")
        step_min = end / fits / DEG if fits >= 1 else math.inf
        advice = (
            f"use a step >= {_round_up(step_min):.3g} deg, or {others}"
            if step_min <= end / DEG
            else f"use {others}"
        )
        count = f"{int(n_wing)}" if n_wing < 1e12 else f"{n_wing:.3g}"
        what = f"{name} {step / DEG:g} deg needs {count} wing angles x {n_arc + 5} points"
        check_memory(what + (f" x {n_cells} cells" if n_cells > 1 else ""), need, advice)


def eps_grid(eps_min: float, eps_max: float, eps_step: float) -> np.ndarray:
    """eps_min, eps_min + step, ... up to eps_max (within 1e-9 of a step), shape (n_eps,).

    Values are rounded to 12 decimals, so that 0.02 + 15 * 0.01 is 0.17.

    Parameters
    ----------
    eps_min, eps_max : float
        First and last shell height ratio (-), each in (0, 2], ``eps_max >= eps_min``.
    eps_step : float
        Step (-), > 0; at most 10000 values.
    """
    lo = check_range("eps_min", eps_min, 0.0, 2.0, lo_open=True)
    hi = check_range("eps_max", eps_max, 0.0, 2.0, lo_open=True)
    if hi < lo:
        raise InputError(f"eps_max must be >= eps_min = {lo:g}, got {hi:g}")
    step = check_range("eps_step", eps_step, 0.0, None, lo_open=True)
    n = int(math.floor((hi - lo) / step + 1e-9)) + 1
    if n > 10_000:
        raise InputError(f"eps grid must have at most 10000 values, got {n}")
    return np.round(lo + step * np.arange(n), 12)
