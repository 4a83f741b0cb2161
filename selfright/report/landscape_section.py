"""The report's section on energy landscapes in 3D (Li et al. 2017, Figs. 11b-c).

:func:`landscape_section` formats results that ``selfright reproduce`` has computed with
:mod:`selfright.models.landscape`; it computes nothing itself.
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from dataclasses import dataclass
from functools import partial

import numpy as np

from selfright.geometry.morphology import Morphology
from selfright.models.landscape import BarrierGrid, HeadingBarrier, Landscape
from selfright.report import figures
from selfright.report.document import Headline, ReportFigure, Section

WING_ROLL_ANGLES_DEG = (0.0, 30.0, 45.0, 55.0, 60.0, 75.0)
"""Both-wing angles (deg) of the wing-roll table's rows."""

MAP_WING_ANGLES_DEG = (0.0, 75.0)
"""Rows of the wing-roll table (deg) that also get a landscape map and a barrier headline."""


@dataclass(frozen=True)
class WingRollRow:
    """The robot's landscape at one symmetric wing angle, with and without its wing roll.

    Attributes
    ----------
    theta_wing_deg : float
        Opening of both wings (deg), the table's row label.
    with_roll : Landscape
        The landscape at the preset's ``roll_per_pitch``.
    without_roll : Landscape
        The landscape with ``roll_per_pitch = 0``.
    """

    theta_wing_deg: float  # deg, both wings: the table's row label
    with_roll: Landscape  # at the preset's roll_per_pitch
    without_roll: Landscape  # roll_per_pitch = 0


@dataclass(frozen=True)
class LandscapeFindings:
    """The landscape results the section shows.

    Attributes
    ----------
    heading : HeadingBarrier
        The ellipsoid heading model over beta (Fig. 11b).
    ellipsoid : Landscape
        The full landscape of the same ellipsoid, the check of the heading model.
    name : str
        The robot preset.
    morphology : Morphology
    wing_roll : Sequence[WingRollRow]
        The table's rows, at :data:`WING_ROLL_ANGLES_DEG`.
    grid : BarrierGrid
        The barrier over theta_L x theta_R.
    """

    heading: HeadingBarrier
    ellipsoid: Landscape
    name: str
    morphology: Morphology
    wing_roll: Sequence[WingRollRow]
    grid: BarrierGrid

    def row(self, theta_wing_deg: float) -> WingRollRow:
        """The row of the table at ``theta_wing_deg``.

        Parameters
        ----------
        theta_wing_deg : float
            One of :data:`WING_ROLL_ANGLES_DEG` (deg), matched exactly.
        """
        return next(r for r in self.wing_roll if r.theta_wing_deg == theta_wing_deg)


def _map_figures(f: LandscapeFindings) -> list[ReportFigure]:
    """The landscape maps: both wings at each map angle with roll, and the widest without."""
    maps = [(theta, f.row(theta).with_roll, "") for theta in MAP_WING_ANGLES_DEG]
    widest = MAP_WING_ANGLES_DEG[-1]
    maps.append((widest, f.row(widest).without_roll, "_no_roll"))
    out = []
    for theta, ls, tag in maps:
        roll = "without wing roll" if tag else f"roll_per_pitch = {f.morphology.roll_per_pitch:g}"
        out.append(
            ReportFigure(
                f"landscape_{f.name}_{theta:g}deg{tag}.png",
                f"Landscape of {f.name}, both wings at {theta:g} deg, {roll}",
                partial(figures.landscape_map, ls),
            )
        )
    return out


def _grid_figure(f: LandscapeFindings) -> ReportFigure:
    n, res = f.grid.theta_L.size, math.degrees(f.grid.resolution)
    return ReportFigure(
        "landscape_barrier_grid.png",
        f"Landscape barrier of {f.name} over theta_L x theta_R "
        f"({n} x {n} wing angles, {res:g} deg landscapes)",
        partial(figures.landscape_barrier_map, f.grid),
    )


def _landscape_headlines(f: LandscapeFindings) -> list[Headline]:
    name, heading, grid = f.name, f.heading, f.grid
    headlines = [
        Headline(
            "heading model dz(0 deg), dz(180 deg), semi-axes 18, 13, 3 cm",
            f"{heading.dz[0] * 100:.4g} cm, {heading.dz[-1] * 100:.4g} cm",
            "selfright heading --beta-deg 0 --beta-deg 180 --json",
        )
    ]
    for theta in MAP_WING_ANGLES_DEG:
        headlines.append(
            Headline(
                f"landscape barrier, {name}, both wings at {theta:g} deg",
                f"{f.row(theta).with_roll.barrier * 1e3:.3g} mm",
                f"selfright landscape --preset {name} --theta-left-deg {theta:g} "
                f"--theta-right-deg {theta:g} --json",
            )
        )
    widest = MAP_WING_ANGLES_DEG[-1]
    headlines.append(
        Headline(
            f"landscape barrier, {name}, both wings at {widest:g} deg, without wing roll",
            f"{f.row(widest).without_roll.barrier * 1e3:.3g} mm",
            f"selfright landscape --preset {name} --theta-left-deg {widest:g} "
            f"--theta-right-deg {widest:g} --roll-per-pitch 0 --json",
        )
    )
    i, j = np.unravel_index(int(np.argmin(grid.barrier)), grid.barrier.shape)
    tl, tr = math.degrees(grid.theta_L[i]), math.degrees(grid.theta_R[j])
    headlines.append(
        Headline(
            f"lowest landscape barrier over theta_L x theta_R, {name}",
            f"{grid.barrier[i, j] * 1e3:.3g} mm at ({tl:.3g}, {tr:.3g}) deg",
            f"selfright landscape --preset {name} --theta-left-deg {tl:.4g} "
            f"--theta-right-deg {tr:.4g} --resolution-deg {math.degrees(grid.resolution):g} --json",
        )
    )
    return headlines


def _wing_roll_table(rows: Sequence[WingRollRow]) -> list[str]:
    lines = [
        "| theta_wing (deg) | barrier with roll (mm) | barrier without roll (mm) "
        "| heading change with roll (deg) |",
        "|---|---|---|---|",
    ]
    for r in rows:
        lines.append(
            f"| {r.theta_wing_deg:g} | {r.with_roll.barrier * 1e3:.3g} "
            f"| {r.without_roll.barrier * 1e3:.3g} "
            f"| {math.degrees(r.with_roll.heading_change):.0f} |"
        )
    return lines


def _landscape_text(f: LandscapeFindings) -> str:
    ell, b, c = f.ellipsoid, f.heading.b, f.heading.c
    return "\n".join(
        [
            "The heading model takes a, b, c as semi-axes, as docs/heading.md names them (its identities "
            "dz(180 deg) = a - c and dz(0) = b - c hold only for semi-axes), with the study's values "
            "18, 13 and 3 cm; dz scales with the three lengths, so the curve's shape is the same for "
            "a robot-sized ellipsoid (9, 6.5, 3 cm). The numerical maximum of the support function "
            "along each rotation matches the closed form "
            "dz = sqrt(a^2 sin^2(beta/2) + b^2 cos^2(beta/2)) - c.",
            "",
            f"Check of the full landscape on the same ellipsoid (sampled surface, 2 deg grid): "
            f"barrier to upright {ell.barrier * 100:.4g} cm (b - c = {(b - c) * 100:.4g} cm), "
            f"heading change {math.degrees(ell.heading_change):.0f} deg (rolling).",
            "",
            f"**Wing roll.** The landscape barrier of {f.name} from its upside-down "
            "basin to upright, with the preset's roll coupling and with the wings pitching only:",
            "",
            *_wing_roll_table(f.wing_roll),
            "",
            "The 'upside-down basin' is where the robot placed upside down with the wings already at "
            "theta_wing comes to rest, which for wide openings is a state pitched past vertical. "
            "Basins shallower than 10 um (facets of the sampled shell) are merged into their "
            "neighbours. The escape barrier and the ray estimate are in the JSON of "
            "`selfright landscape`.",
        ]
    )


def landscape_section(f: LandscapeFindings) -> Section:
    """The section: Fig. 11b, the robot's landscape maps, the wing-roll table, the grid.

    Parameters
    ----------
    f : LandscapeFindings
        The landscape results to show.
    """
    report_figures = [
        ReportFigure(
            "fig11b_heading_model.png",
            "Ellipsoid heading model: dz against beta (Fig. 11b)",
            partial(figures.heading_barrier_curve, f.heading),
        ),
        *_map_figures(f),
        _grid_figure(f),
    ]
    return Section(
        title="Energy landscapes in 3D",
        text=_landscape_text(f),
        figures=tuple(report_figures),
        headlines=tuple(_landscape_headlines(f)),
    )
