"""The report's section on the path of small asymmetric trials (Li et al. 2017, Figs. 10-12;
docs/trials.md, docs/roll.md).

:func:`asymmetric_path_section` formats the per-cell measures of
:func:`selfright.experiments.opening_energy.cell_rows` beside the study's description of its
asymmetric trials, with a rendered frame strip; it computes nothing.
"""

from __future__ import annotations

import math
from collections.abc import Mapping, Sequence
from dataclasses import dataclass

from selfright.report.document import ReportFigure, Section
from selfright.units import DEG

STUDY_DESCRIPTION = (
    "The study describes its asymmetric trials so: failed trials settled into a nearly "
    "vertical stationary orientation (theta_body about 0) with the wings open; the body "
    '"usually first contacted the ground ... on the edge of its side"; and the heading '
    "change beta of the small openings was often under 90 deg, a turn about an oblique axis "
    "(Figs. 11a, 12c)."
)


@dataclass(frozen=True)
class AsymmetricPathFindings:
    """The computed results of the section.

    Attributes
    ----------
    preset : str
    rows : sequence of mapping
        :func:`~selfright.experiments.opening_energy.cell_rows` of the small asymmetric cells.
    trials_per_cell : int
    command : str
        The sweep command whose trials these are.
    strip : ReportFigure or str
        The rendered frame strip, or the one-line reason why there is none.
    """

    preset: str
    rows: Sequence[Mapping[str, object]]
    trials_per_cell: int
    command: str
    strip: ReportFigure | str


def _num(x: object, scale: float = 1.0, fmt: str = ".2f") -> str:
    """``x / scale`` formatted, ``-`` for a NaN."""
    v = float(x)  # type: ignore[arg-type]
    return "-" if math.isnan(v) else format(v / scale, fmt)


def _contacts(counts: object) -> str:
    """First-contact counts as ``region n`` pairs, ``-`` for none."""
    assert isinstance(counts, Mapping)
    return ", ".join(f"{k} {v}" for k, v in sorted(counts.items())) or "-"


def path_table(rows: Sequence[Mapping[str, object]]) -> str:
    """The Markdown table of the per-cell path measures (energies in mJ, angles in deg).

    Parameters
    ----------
    rows : sequence of mapping
        :func:`~selfright.experiments.opening_energy.cell_rows`.
    """
    lines = [
        "| theta_L / theta_R (deg) | n | P_right | KE at opening end (mJ) | barrier left (mJ) "
        "| minimax barrier (mJ) | pitch / roll ray (mJ) | KE > barrier left | rose by pitch "
        "| turn axis (deg) | first contact | highest CoM (cm) | final theta_body (deg) |",
        "|---|---|---|---|---|---|---|---|---|---|---|---|---|",
    ]
    for r in rows:
        lines.append(
            f"| {_num(r['theta_left'], DEG, '.0f')} / {_num(r['theta_right'], DEG, '.0f')} "
            f"| {r['n']} | {_num(r['p_right'])} | {_num(r['kinetic'], 1e-3)} "
            f"| {_num(r['remaining'], 1e-3)} | {_num(r['minimax'], 1e-3)} "
            f"| {_num(r['pitch'], 1e-3)} / {_num(r['roll'], 1e-3)} | {_num(r['over_remaining'])} "
            f"| {_num(r['rise_pitch'])} | {_num(r['turn_axis'], DEG, '.0f')} "
            f"| {_contacts(r['first_contact'])} | {_num(r['peak_com'], 1e-2)} "
            f"| {_num(r['theta_final'], DEG, '.0f')} |"
        )
    return "\n".join(lines)


def asymmetric_path_section(findings: AsymmetricPathFindings) -> Section:
    """The section: the study's description, the table of path measures, the frame strip.

    Parameters
    ----------
    findings : AsymmetricPathFindings
    """
    f = findings
    strip_note = "" if isinstance(f.strip, ReportFigure) else f"\n\nNo frame strip: {f.strip}."
    text = (
        f"{STUDY_DESCRIPTION}\n\n"
        f"The table measures the same on the small asymmetric cells (both openings <= 40 deg, "
        f"unequal) of the asymmetric sweep of {f.preset} above ({f.trials_per_cell} trial(s) "
        f"per cell, the sweep's own seeds; `{f.command}`), trial by trial rerun to read their "
        "energy series (docs/trials.md, docs/roll.md). KE is the total kinetic energy at the "
        "end of opening; the minimax barrier is that of the landscape at the cell's final "
        "opening (m g dz from the upside-down basin), the barrier left is m g times the "
        "minimax path's saddle height less the CoM height at the end of opening, and the "
        "pitch and roll rays are the landscape's first peaks over the head and over a side; "
        "rose by pitch is the share of trials whose rotation from the opening start to the "
        "highest CoM is a pitch. The turn axis (the study's beta/2) and the first contact "
        "exist only for trials that pass vertical (a dash otherwise); the final theta_body is "
        "the cell's median.\n\n" + path_table(f.rows) + strip_note
    )
    figures = (f.strip,) if isinstance(f.strip, ReportFigure) else ()
    return Section(
        title=f"The path of small asymmetric trials, {f.preset}", text=text, figures=figures
    )
