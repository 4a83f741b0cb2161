"""The report's section on terrain: slopes, compliant and rough ground (docs/terrain.md).

:func:`terrain_section` formats results that ``selfright reproduce`` has computed: a small
terrain sweep (:mod:`selfright.experiments.terrain_sweep`), the symmetric protocol on a
compliant and a rough ground against the rigid plane, and the landscape's barriers along each
facing's routes on the slope (:mod:`selfright.models.landscape_slope`). It computes nothing
itself. The report's grid is small, to stay quick; docs/terrain.md gives the full sweep's
command and findings.
"""

from __future__ import annotations

import math
from collections.abc import Mapping
from dataclasses import dataclass
from functools import partial

import numpy as np

from selfright.experiments.summary import SweepSummary
from selfright.experiments.terrain_sweep import TerrainSweepResult
from selfright.report.document import Headline, ReportFigure, Section
from selfright.report.terrain_figure import FACING, terrain_p_right_figure

FULL_COMMAND = "selfright sweep terrain --preset robot-83g --trials 10 --out results/terrain"
"""The full terrain sweep of docs/terrain.md (slopes 0 to 30 deg, three directions)."""


@dataclass(frozen=True)
class TerrainFindings:
    """The terrain results the section shows (docs/terrain.md).

    Attributes
    ----------
    sweep : TerrainSweepResult
        The report's small terrain sweep.
    grounds : Mapping[str, SweepSummary]
        The symmetric protocol on level grounds, by label (the rigid plane first), each over
        the same openings at one speed.
    barriers : Mapping[float, float]
        The landscape's barrier (m) on the sweep's steepest slope, by downhill direction
        (rad): the smallest barrier of its routes (an upper bound of the minimax barrier).
    barrier_routes : Mapping[float, str]
        The route of each of :attr:`barriers`.
    barrier_level : float
        The level landscape's minimax barrier (m).
    """

    sweep: TerrainSweepResult
    grounds: Mapping[str, SweepSummary]
    barriers: Mapping[float, float]
    barrier_routes: Mapping[float, str]
    barrier_level: float  # m


def _facing(d: float) -> str:
    return FACING.get(round(math.degrees(d), 6), f"slope_dir {math.degrees(d):g} deg")


def _deg_or(x: float, none: str = "above the grid") -> str:
    return f"{math.degrees(x):g} deg" if math.isfinite(x) else none


def _facing_rows(f: TerrainFindings) -> tuple[list[str], list[tuple[float, float, float, float]]]:
    """Table lines per direction on the steepest slope, and (direction, barrier, P_right,
    boundary) for the comparison."""
    s = f.sweep
    p = s.p_right_by_opening()[-1]  # (n_dirs, n_theta) on the steepest slope
    b = s.boundary_opening()[-1, :, -1]  # at the fastest speed
    slope = math.degrees(s.slopes[-1])
    lines = [
        f"| facing ({slope:g} deg) | landscape barrier (mm) | route | P_right (all openings) "
        "| boundary opening |",
        "|---|---|---|---|---|",
    ]
    rows = []
    for j, d in enumerate(s.slope_dirs):
        pooled = float(np.mean(p[j]))
        barrier = f.barriers.get(d, math.nan)
        lines.append(
            f"| {_facing(d)} | {barrier * 1e3:.1f} | {f.barrier_routes.get(d, '-')} | "
            f"{pooled:.2f} | {_deg_or(float(b[j]))} |"
        )
        rows.append((d, barrier, pooled, float(b[j])))
    return lines, rows


def _agreement(rows: list[tuple[float, float, float, float]]) -> str:
    """Whether the facings' order by barrier (lowest first) is their order by P_right."""
    by_barrier = [r[0] for r in sorted(rows, key=lambda r: r[1])]
    by_p = [r[0] for r in sorted(rows, key=lambda r: -r[2])]
    best = _facing(by_p[0])
    if by_barrier == by_p:
        return (
            f"The landscape orders the facings as the simulation does: {best} has the lowest "
            "barrier and the highest P_right."
        )
    return (
        f"The landscape's order of the facings by barrier ({', '.join(map(_facing, by_barrier))}) "
        f"differs from the simulation's by P_right ({', '.join(map(_facing, by_p))}): the "
        "quasi-static barrier leaves out the dynamics of the opening and the fall."
    )


def _ground_lines(f: TerrainFindings) -> list[str]:
    theta = next(iter(f.grounds.values())).axis("theta_wing")
    head = " | ".join(f"P_right {math.degrees(t):g} deg" for t in theta)
    heads = " | ".join(f"t_right {math.degrees(t):g} deg (s)" for t in theta)
    lines = [f"| ground | {head} | {heads} |", "|---|" + "---|" * (2 * len(theta))]
    for label, summary in f.grounds.items():
        _, _, p = summary.grid("p_right")
        _, _, t = summary.grid("t_right_mean")
        ps = " | ".join("-" if not np.isfinite(x) else f"{x:.2f}" for x in p[:, -1])
        ts = " | ".join("-" if not np.isfinite(x) else f"{x:.3f}" for x in t[:, -1])
        lines.append(f"| {label} | {ps} | {ts} |")
    return lines


def _terrain_text(f: TerrainFindings, lines: list[str], agreement: str) -> str:
    s = f.sweep
    omega = math.degrees(s.omega_wing[-1])
    b = s.boundary_opening()[:, :, -1]
    moves = "; ".join(
        f"{_facing(d)}: "
        + ", ".join(
            f"{_deg_or(float(b[i, j]), 'none')} at {math.degrees(a):g} deg"
            for i, a in enumerate(s.slopes)
        )
        for j, d in enumerate(s.slope_dirs)
    )
    return "\n".join(
        [
            f"{s.preset} opening both wings at {omega:g} deg/s, {s.trials_per_cell} "
            f"trial{'s' if s.trials_per_cell > 1 else ''} per cell with its own variation, "
            "on slopes of "
            + ", ".join(f"{math.degrees(a):g}" for a in s.slopes)
            + " deg (a small grid; the full sweep, its findings and figures are in "
            f"docs/terrain.md: `{FULL_COMMAND}`). The boundary opening (the smallest opening "
            f"with P_right >= 0.5) moves with slope: {moves}.",
            "",
            *lines,
            "",
            agreement
            + f" The level landscape's minimax barrier is {f.barrier_level * 1e3:.1f} mm.",
            "",
            "Compliant and rough level ground against the rigid plane, at the same openings, "
            "speed and seeds:",
            "",
            *_ground_lines(f),
        ]
    )


def terrain_section(f: TerrainFindings) -> Section:
    """The section: P_right on a slope by facing, the boundary opening, the landscape's
    barriers against the simulation, compliance and roughness.

    Parameters
    ----------
    f : TerrainFindings
        The terrain results to show.
    """
    lines, rows = _facing_rows(f)
    best = max(rows, key=lambda r: r[2])
    slope = math.degrees(f.sweep.slopes[-1])
    figure = ReportFigure(
        "terrain_p_right_slope.png",
        f"P_right against slope, facing downhill, across and uphill, {f.sweep.preset}",
        partial(terrain_p_right_figure, f.sweep),
    )
    headline = Headline(
        f"facing that rights best on a {slope:g} deg slope, {f.sweep.preset}",
        f"{_facing(best[0])} (P_right {best[2]:.2f})",
        FULL_COMMAND,
    )
    return Section(
        title="Terrain",
        text=_terrain_text(f, lines, _agreement(rows)),
        figures=(figure,),
        headlines=(headline,),
    )
