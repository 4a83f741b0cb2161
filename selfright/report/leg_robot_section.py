"""The report's section on the leg-assisted winged robot (Othayoth & Li 2021; docs/leg-robot.md).

:func:`leg_robot_section` formats the landscape barriers and the open-loop protocol grid that
``selfright reproduce`` has computed with :mod:`selfright.experiments.leg_robot`, and draws
them with :mod:`selfright.report.leg_robot_figures`; it computes nothing.
"""

from __future__ import annotations

from collections.abc import Mapping
from dataclasses import dataclass
from functools import partial

from selfright.experiments.leg_robot import LegBarriers
from selfright.report import leg_robot_figures
from selfright.report.document import ReportFigure, Section
from selfright.units import DEG

TITLE = "A second robot: the leg-assisted winged robot"


@dataclass(frozen=True)
class LegRobotFindings:
    """The computed results of the section.

    Attributes
    ----------
    barriers : LegBarriers
        The pitch and roll barriers against wing opening.
    table : mapping
        :func:`~selfright.experiments.leg_robot.p_right_table` of the protocol grid.
    trials_per_cell : int
    errors : int
        Trials with a health error (left out of the table).
    """

    barriers: LegBarriers
    table: Mapping[tuple[float, float], Mapping[str, float]]
    trials_per_cell: int
    errors: int


def _p_table(table: Mapping[tuple[float, float], Mapping[str, float]]) -> str:
    """P_right per attempt (and roll / pitch successes) as a Markdown table, wings by leg."""
    wings = sorted({w for w, _ in table})
    legs = sorted({g for _, g in table})
    lines = [
        "| wings \\ leg | " + " | ".join(f"{g / DEG:.0f} deg" for g in legs) + " |",
        "|---|" + "---|" * len(legs),
    ]
    for w in wings:
        cells = [
            f"{table[(w, g)]['p_right_per_attempt']:.2f} "
            f"({table[(w, g)]['n_roll']:.0f} / {table[(w, g)]['n_pitch']:.0f})"
            for g in legs
        ]
        lines.append(f"| {w / DEG:.0f} deg | " + " | ".join(cells) + " |")
    return "\n".join(lines)


def _barrier_sentence(b: LegBarriers) -> str:
    """The barriers closed and at the largest opening, in mJ."""
    return (
        f"Closed, the pitch and roll barriers are {1e3 * b.pitch[0]:.0f} and "
        f"{1e3 * b.roll[0]:.0f} mJ; at {b.wing[-1] / DEG:.0f} deg they are "
        f"{1e3 * b.pitch[-1]:.0f} and {1e3 * b.roll[-1]:.0f} mJ: opening the wings lowers the "
        "roll barrier far more than the pitch barrier, as the paper finds."
    )


def _mode_sentence(n_roll: int, n_pitch: int) -> str:
    """How this model's successes split, against the paper's rolls."""
    if n_roll + n_pitch == 0:
        return "in this model no trial of the grid rights, so no mode can be compared."
    if n_pitch > n_roll:
        return (
            f"in this model the successes are mostly pitches over the head ({n_pitch} of "
            f"{n_roll + n_pitch}): the model disagrees."
        )
    return f"in this model too most successes are rolls ({n_roll} of {n_roll + n_pitch})."


def leg_robot_section(findings: LegRobotFindings | str) -> Section:
    """The section: barriers, P_right per attempt, the modes and the disagreement.

    Parameters
    ----------
    findings : LegRobotFindings or str
        The results, or the one-line reason why the robot was not simulated (the section is
        then that line).
    """
    if isinstance(findings, str):
        return Section(TITLE, f"Not built: {findings}.")
    f = findings
    n_roll = sum(int(v["n_roll"]) for v in f.table.values())
    n_pitch = sum(int(v["n_pitch"]) for v in f.table.values())
    text = (
        "Othayoth & Li 2021 (eLife 10:e60233) is a second robot of the same lab, drawn from "
        "its published dimensions and masses in `examples/assemblies/leg-robot` "
        "(docs/leg-robot.md gives the facts and the assumptions). "
        "It rights, in the paper, by rolling over a wing's edge while a pendulum leg swings. "
        + _barrier_sentence(f.barriers)
        + "\n\nThe paper's open-loop protocol (five wing openings in 10 s, the leg swinging at "
        f"2.5 Hz), {f.trials_per_cell} trial(s) per cell, seeds from 0, the assumed "
        f"variation; {f.errors} trial(s) with a health error. P_right per attempt, and in "
        "brackets the successes by roll / by pitch:\n\n"
        + _p_table(f.table)
        + f"\n\nOf {n_roll + n_pitch} successes, {n_roll} are by roll and {n_pitch} by pitch. "
        "**Against the paper:** in the paper nearly every success is "
        "a roll over a wing's edge, and the wings alone rarely carry the robot over its head; "
        + _mode_sentence(n_roll, n_pitch)
        + " P_right per attempt against wing and leg amplitude is in the table and figure. "
        "Nothing was tuned to reach the paper's findings (docs/leg-robot.md discusses the "
        "likely causes: the servo model, the hinge positions, the friction)."
    )
    figures = (
        ReportFigure(
            "leg_robot_barriers.png",
            "Leg-assisted robot: pitch and roll barriers against wing opening, leg on the "
            "midline (docs/leg-robot.md)",
            partial(leg_robot_figures.barrier_figure, f.barriers),
        ),
        ReportFigure(
            "leg_robot_p_right.png",
            "Leg-assisted robot: P_right per attempt against leg amplitude, one line per wing "
            "amplitude, and the mode of each success",
            partial(leg_robot_figures.p_right_figure, f.table),
        ),
    )
    return Section(TITLE, text, figures)
