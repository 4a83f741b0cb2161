"""The report's section on the experiments on the simulation (Li et al. 2017, Figs. 4, 5, 10-12).

:func:`sweep_section` formats sweeps that ``selfright reproduce`` has run with
:mod:`selfright.experiments.runners`, and :func:`calibration_text` the check of the calibrated
robot against the physical robot's observations; neither runs anything itself.
"""

from __future__ import annotations

import math
from collections.abc import Callable, Sequence
from dataclasses import dataclass
from functools import partial

import numpy as np
import pyarrow.compute as pc
from matplotlib.figure import Figure

from selfright.calibration import Evaluation, format_table
from selfright.calibration.asymmetric import (
    ASYMMETRIC_WEIGHTS,
    AsymmetricEvidence,
    asymmetric_observations,
    asymmetric_penalties,
)
from selfright.experiments.runners import SweepResult
from selfright.experiments.summary import SweepSummary
from selfright.report import figures, study_maps
from selfright.report.document import Headline, ReportFigure, Section
from selfright.units import DEG

POWER_PRESET = "robot-83g"
"""The preset whose symmetric sweep gives the mean actuator power headlines."""


@dataclass(frozen=True)
class SweepRun:
    """One finished sweep of the report.

    Attributes
    ----------
    experiment : str
        The protocol, ``"symmetric"`` or ``"asymmetric"``.
    preset : str
    n_trials : int
        Trials in the sweep's configuration.
    result : SweepResult
    heading_dz : ndarray or None
        The ellipsoid heading model's dz (m) at each cell's mean beta, shape of
        ``result.summary.grid("beta_mean")``, NaN where beta is not finite: needed by every
        sweep but the symmetric one (for its Fig. 11c map), None for that.
    """

    experiment: str
    preset: str
    n_trials: int
    result: SweepResult
    heading_dz: np.ndarray | None = None

    @property
    def command(self) -> str:
        """The ``selfright sweep`` command that runs (or resumes) this sweep."""
        s = self.result.summary
        return (
            f"selfright sweep {self.experiment} --preset {self.preset} "
            f"--trials {s.trials_per_cell} --out sweeps/{self.experiment}-{self.preset} --json"
        )


def p_right_boundary(summary: SweepSummary) -> dict[float, float | None]:
    """The smallest theta_wing (rad) from which a symmetric sweep always rights, per omega_wing.

    For each omega_wing, the smallest grid theta_wing such that P_right >= 0.5 there and at
    every larger theta_wing of the grid; None where no such theta exists.

    Parameters
    ----------
    summary : SweepSummary
        A symmetric sweep's per-cell aggregates (grid keys theta_wing x omega_wing).

    Returns
    -------
    dict of float to float or None
        omega_wing (rad/s) to the boundary theta_wing (rad).
    """
    thetas, omegas, p = summary.grid("p_right")
    out: dict[float, float | None] = {}
    for j, w in enumerate(omegas):
        ok = p[:, j] >= 0.5
        b = None
        for i in range(len(thetas) - 1, -1, -1):
            if not ok[i]:
                break
            b = float(thetas[i])
        out[float(w)] = b
    return out


SummaryFigure = Callable[[SweepSummary], Figure]


def _plots(run: SweepRun) -> list[tuple[SummaryFigure, str, str]]:
    """(figure function, file tag, caption) of each figure of ``run``."""
    if run.experiment == "symmetric":
        return [
            (
                study_maps.study_comparison,
                "study",
                "P_right beside the pattern that the study reports (Figs. 4a, 5a)",
            ),
            (figures.sweep_p_right_map, "p_right", "P_right (Figs. 4a, 5a)"),
            (figures.sweep_t_right_map, "t_right", "mean t_right (Figs. 4b, 5b)"),
            (
                figures.sweep_rise_fall,
                "rise_fall",
                "t_rise and t_fall against omega_wing (Figs. 4c-d, 5c-d)",
            ),
            (figures.sweep_outcome_counts, "outcomes", "outcome counts"),
        ]
    if run.heading_dz is None:
        raise ValueError(f"the {run.experiment} sweep of {run.preset} has no heading_dz")
    dz_map = partial(figures.sweep_dz_map, dz=run.heading_dz)
    return [
        (
            study_maps.study_comparison,
            "study",
            "P_right beside the pattern that the study reports (Fig. 10b)",
        ),
        (figures.sweep_p_right_map, "p_right", "P_right (Fig. 10b)"),
        (
            figures.sweep_outcome_map,
            "outcome_map",
            "outcome map: the counts of the four outcomes in each cell beside P_right "
            "(docs/roll.md)",
        ),
        (figures.sweep_beta_map, "beta", "mean heading change beta (Fig. 12c)"),
        (dz_map, "dz", "dz of the ellipsoid heading model at the mean beta (Fig. 11c)"),
        (figures.sweep_outcome_counts, "outcomes", "outcome counts"),
    ]


def _sweep_figures(run: SweepRun) -> list[ReportFigure]:
    s = run.result.summary
    return [
        ReportFigure(
            f"{run.experiment}_{run.preset}_{tag}.png",
            f"{caption}, {run.experiment} protocol, {run.preset}",
            partial(draw, s),
        )
        for draw, tag, caption in _plots(run)
    ]


def _symmetric_headlines(run: SweepRun) -> list[Headline]:
    """The P_right boundary at 25 and 125 deg/s, and for :data:`POWER_PRESET` the power."""
    headlines = [
        Headline(
            f"P_right boundary, symmetric, {run.preset}, {w / DEG:.0f} deg/s",
            "never rights on the grid" if b is None else f"rights from {b / DEG:.0f} deg",
            run.command,
        )
        for w, b in p_right_boundary(run.result.summary).items()
        if math.isclose(w, 25 * DEG) or math.isclose(w, 125 * DEG)
    ]
    if run.preset == POWER_PRESET:
        table = run.result.table
        for w in (25.0, 125.0):
            rows = pc.equal(table["omega_left_deg_s"], w)
            power = pc.mean(pc.filter(table["mean_power_W"], rows)).as_py()
            headlines.append(
                Headline(
                    f"mean actuator power during opening, {run.preset}, {w:g} deg/s "
                    "(mean over the theta_wing grid)",
                    "n/a" if power is None else f"{power * 1e3:.3g} mW",
                    run.command,
                )
            )
    return headlines


def _asymmetric_headlines(run: SweepRun) -> list[Headline]:
    """Mean P_right and mean beta over the small and over the large openings."""
    s = run.result.summary
    x0, x1, p = s.grid("p_right")
    _, _, beta = s.grid("beta_mean")
    small = np.logical_and.outer(x0 <= 40 * DEG + 1e-9, x1 <= 40 * DEG + 1e-9)
    large = np.logical_and.outer(x0 >= 55 * DEG - 1e-9, x1 >= 55 * DEG - 1e-9)
    headlines = []
    for label, mask in (
        ("small openings (both <= 40 deg)", small),
        ("large openings (both >= 55 deg)", large),
    ):
        pm = float(np.nanmean(p[mask])) if np.isfinite(p[mask]).any() else math.nan
        bm = float(np.nanmean(beta[mask])) / DEG if np.isfinite(beta[mask]).any() else math.nan
        headlines.append(
            Headline(
                f"asymmetric {run.preset}, {label}: mean P_right, mean beta",
                f"{pm:.2f}, " + ("n/a" if math.isnan(bm) else f"{bm:.0f} deg"),
                run.command,
            )
        )
    return headlines


def _note(run: SweepRun) -> str:
    s = run.result.summary
    errors = s.values("outcome:error").sum()
    return (
        f"- {run.experiment}, {run.preset}: {run.n_trials} trials "
        f"({s.trials_per_cell} per cell), {int(errors)} errors, "
        f"{run.result.wall_time:.1f} s on 2 threads."
    )


def calibration_text(
    evaluation: Evaluation,
    trials_per_cell: int,
    fitted: Sequence[str],
    *,
    preset: str = "robot-83g",
    asymmetric: AsymmetricEvidence | None = None,
) -> str:
    """The subsection checking the physical robot's observations on the calibrated preset.

    Parameters
    ----------
    evaluation : Evaluation
        The observations evaluated on the symmetric protocol (root seed 0).
    trials_per_cell : int
        Trials per cell of that protocol, >= 1.
    fitted : sequence of str
        Names of the fitted parameters.
    preset : str
        The calibrated preset.
    asymmetric : AsymmetricEvidence, optional
        The heavier twin's asymmetric sweep, whose observations join the table.

    Returns
    -------
    str
        The subsection (Markdown), headed ``### Calibration of <preset>``.
    """
    asym_rows = [] if asymmetric is None else asymmetric_observations(asymmetric)
    asym_note = ""
    if asymmetric is not None:
        pen = asymmetric_penalties(asymmetric)
        j_asym = sum(w * pen[k] for k, w in ASYMMETRIC_WEIGHTS.items())
        asym_note = (
            f" The rows from `both openings > 50 deg` on are the asymmetric observations, "
            f"judged on the {asymmetric.summary.preset} asymmetric sweep above "
            f"({asymmetric.summary.trials_per_cell} trials per cell, root seed 0); their "
            f"misfit is {j_asym:.4g}."
        )
    return "\n".join(
        [
            f"### Calibration of {preset}",
            "",
            f"The fitted parameters ({', '.join(fitted)}) are stored in the preset file "
            f"`selfright/presets/{preset}.toml`, each marked `fitted`; they were fitted by "
            "`selfright calibrate --joint` (budget 128, seed 0) to the symmetric observations "
            "of robot-83g and the asymmetric observations of robot-100g together, on "
            "independent trials (root seed 1); robot-100g is robot-83g with 17 g more at the "
            "body's CoM and shares them (docs/calibration.md). Every other value is a "
            "prediction. The table checks every observation of the physical robot on the "
            f"protocols' own trials (symmetric: {trials_per_cell} trial(s) per cell, root seed "
            "0); a row that is not met is a disagreement of the model with the robot, reported "
            "as it is.",
            "",
            format_table([*evaluation.observations(), *asym_rows]),
            "",
            f"Observation misfit of the symmetric protocol J_obs = {evaluation.misfit:.4g} "
            "(0 when every weighted observation is met)." + asym_note,
        ]
    )


def sweep_section(runs: Sequence[SweepRun], calibration: str) -> Section:
    """The section: per sweep its maps and headlines, the runs' notes, then ``calibration``.

    Parameters
    ----------
    runs : sequence of SweepRun
        The finished sweeps, in the report's order.
    calibration : str
        The calibration subsection (:func:`calibration_text`), appended to the text.
    """
    report_figures: list[ReportFigure] = []
    headlines: list[Headline] = []
    for run in runs:
        report_figures += _sweep_figures(run)
        if run.experiment == "symmetric":
            headlines += _symmetric_headlines(run)
        else:
            headlines += _asymmetric_headlines(run)
    text = (
        "Each sweep is stored under `sweeps/` as `trials.parquet` (one row per trial, with its "
        "seed, the MuJoCo release and the model hash) and `summary.json`.\n\n"
        + "\n".join(_note(run) for run in runs)
        + "\n\n"
        + calibration
    )
    return Section(
        title="Experiments on the simulation",
        text=text,
        figures=tuple(report_figures),
        headlines=tuple(headlines),
    )
