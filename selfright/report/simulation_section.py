"""The report's section on the 3D dynamic simulation (Li et al. 2017, Fig. 3c).

:func:`simulation_section` formats trials that ``selfright reproduce`` has simulated with
:mod:`selfright.sim` (docs/simulation.md); it runs nothing itself.
"""

from __future__ import annotations

import math
from collections.abc import Mapping, Sequence
from dataclasses import dataclass
from functools import partial

import numpy as np

from selfright.geometry.morphology import Morphology
from selfright.report import figures
from selfright.report.document import Headline, ReportFigure, Section
from selfright.sim.slow_opening import SlowOpeningComparison
from selfright.sim.trial import TrialResult
from selfright.trials.analysis import TrialMetrics

_MODEL_TEXT = (
    "The robot is a MuJoCo model generated from the morphology (`selfright export-mjcf`): "
    "the body box with a free joint, two wings made of the convex hulls of their half-shell "
    "points on a pitch hinge and a roll hinge coupled by an equality constraint, thin-shell "
    "inertias, position servos with torque limits and hinge damping, contacts with the "
    "ground only. Time step 1 ms, implicitfast integrator, Newton solver, elliptic friction "
    "cone. Each trial settles upside down (damped release, then free), opens the wings with "
    "a trapezoidal command and runs until at rest or its time limit; batches run through "
    "`mujoco.rollout`."
)


@dataclass(frozen=True)
class SimulationFindings:
    """The simulated trials the section shows, all symmetric and without variation.

    Attributes
    ----------
    name : str
        The robot preset.
    morphology : Morphology
    thetas : tuple of int
        Wing angles of the scan (deg), ascending: the table's rows.
    omegas : tuple of int
        Opening speeds of the scan (deg/s): the table's columns.
    scan : Mapping[tuple[int, int], TrialResult]
        The scan's trial at each (theta_wing deg, omega_wing deg/s).
    fig3c : Mapping[int, TrialResult]
        Trials at 75 deg/s by wing angle (deg), for Fig. 3c.
    righting : TrialResult
        The trial at 60 deg and 125 deg/s whose servo tracking the text reports.
    frame_strip : ReportFigure or str
        The rendered frames of ``righting``, or the one-line reason why there are none.
    slow : Mapping[float, SlowOpeningComparison]
        Very slow openings against the planar analysis, by roll_per_pitch; the first key is
        the preset's own.
    slow_resolution : float
        Resolution of the simulated boundary of ``slow`` (rad).
    theta_body_settled : float
        theta_body of the settled upside-down pose (rad).
    """

    name: str
    morphology: Morphology
    thetas: tuple[int, ...]
    omegas: tuple[int, ...]
    scan: Mapping[tuple[int, int], TrialResult]
    fig3c: Mapping[int, TrialResult]
    righting: TrialResult
    frame_strip: ReportFigure | str
    slow: Mapping[float, SlowOpeningComparison]
    slow_resolution: float
    theta_body_settled: float


def _angle_text(x: float | None) -> str:
    return "none up to 75 deg" if x is None else f"{math.degrees(x):.1f} deg"


def _degrees_text(x: float | None, spec: str) -> str:
    return "n/a" if x is None else format(math.degrees(x), spec)


def righting_boundary(f: SimulationFindings) -> dict[int, int | None]:
    """Per opening speed (deg/s), the smallest scanned wing angle (deg) that rights, or None.

    Parameters
    ----------
    f : SimulationFindings
        Its ``scan``; a trial rights when its outcome is ``success``.
    """
    return {
        w: next((t for t in f.thetas if f.scan[(t, w)].metrics.outcome == "success"), None)
        for w in f.omegas
    }


def servo_tracking(trial: TrialResult) -> tuple[float, float]:
    """The largest lag (rad) of the wings behind their command while opening, and the largest
    servo torque (N m) of the whole trial.

    Parameters
    ----------
    trial : TrialResult
        A simulated trial; the lag is taken over ``[t_open_start, t_open_end]``.
    """
    t = trial.series.t
    opening = (t >= trial.series.t_open_start) & (t <= trial.series.t_open_end)
    lag = float(np.max(trial.wing_command[opening] - trial.wing_angle[opening]))
    return lag, float(np.max(np.abs(trial.torque)))


def _scan_cell(mt: TrialMetrics) -> str:
    extra = (
        f", t_right {mt.t_right:.2f} s"
        if mt.t_right is not None
        else f", rests at theta_body {_degrees_text(mt.theta_body_final, '.0f')} deg"
    )
    return f"{mt.outcome}{extra}"


def _scan_table(f: SimulationFindings) -> list[str]:
    rows = [
        "| theta_wing (deg) | " + " | ".join(f"{w} deg/s" for w in f.omegas) + " |",
        "|---|" + "---|" * len(f.omegas),
    ]
    for t in f.thetas:
        cells = [_scan_cell(f.scan[(t, w)].metrics) for w in f.omegas]
        rows.append(f"| {t} | " + " | ".join(cells) + " |")
    return rows


def _failed_text(trials: Sequence[TrialResult]) -> str:
    """Where the failed trials come to rest, or "" if none failed."""
    failed = [r for r in trials if r.metrics.outcome == "failure"]
    if not failed:
        return ""
    parts = ("the body", "the left wing", "the right wing")
    touching = sorted(
        {" and ".join(p for p, c in zip(parts, r.contact[-1], strict=True) if c) for r in failed}
    )
    finals = [
        math.degrees(r.metrics.theta_body_final)
        for r in failed
        if r.metrics.theta_body_final is not None
    ]
    at = f", at theta_body {min(finals):.0f} to {max(finals):.0f} deg" if finals else ""
    return (
        f"Failed trials come to rest touching the ground with {' or '.join(touching)}{at}: "
        "still pitched back, not near vertical (0 deg) as the study describes its failed trials."
    )


def _slow_table(slow: Mapping[float, SlowOpeningComparison]) -> list[str]:
    rows = [
        "| roll_per_pitch | simulation, smallest righting theta_wing at 5 deg/s "
        "| wing angle at vertical (opening to 75 deg) | planar theta_req (pitch only) |",
        "|---|---|---|---|",
    ]
    for k, c in slow.items():
        planar = _angle_text(c.theta_planar) if c.theta_planar is not None else "never"
        rows.append(
            f"| {k:g} | {_angle_text(c.theta_sim)} | {_angle_text(c.theta_vertical)} | {planar} |"
        )
    return rows


def _simulation_text(f: SimulationFindings) -> str:
    m, name = f.morphology, f.name
    lag, torque = servo_tracking(f.righting)
    power = f.righting.metrics.mean_power
    strip_note = ""
    if isinstance(f.frame_strip, str):
        strip_note = f"\n\n**No frame strip of this trial:** {f.frame_strip}."
    return "\n".join(
        [
            _MODEL_TEXT,
            "",
            f"Settled pose of {name}: theta_body = {math.degrees(f.theta_body_settled):.1f} deg "
            "(the study's trials started near -80 deg). Servo tracking at 60 deg and 125 deg/s: "
            f"largest lag behind the command {math.degrees(lag):.2f} deg, largest torque "
            f"{torque:.3f} N m of the {m.servo_torque_max:g} N m limit; mean positive power over "
            f"the opening {'n/a' if power is None else format(power * 1e3, '.0f')} mW."
            f"{strip_note}",
            "",
            f"**Symmetric scan without variation** ({name}, docs/protocols.md starting values). docs/protocols.md's "
            "exploration found righting from about 55 deg at 25 deg/s and about 48 deg at "
            "125 deg/s; this model:",
            "",
            *_scan_table(f),
            "",
            _failed_text(list(f.scan.values())),
            "",
            "**Slow opening against the planar analysis.** The planar section carries "
            "no roll; the simulation has the full 3D shape:",
            "",
            *_slow_table(f.slow),
            "",
            f"Resolution of the simulated boundary: {math.degrees(f.slow_resolution):g} deg.",
        ]
    )


def _slow_headline(f: SimulationFindings, k: float, c: SlowOpeningComparison) -> Headline:
    source = (
        f"--preset {f.name}"
        if k == f.morphology.roll_per_pitch
        else f"--morphology FILE.toml (FILE.toml: selfright presets --export {f.name} with "
        f"roll_per_pitch = {k:g})"
    )
    theta_cmd = math.degrees(c.theta_sim) if c.theta_sim is not None else 75.0
    return Headline(
        f"slowest opening (5 deg/s): smallest righting theta_wing, {f.name}, "
        f"roll_per_pitch = {k:g} (planar theta_req {_angle_text(c.theta_planar)})",
        _angle_text(c.theta_sim),
        f"selfright simulate {source} --theta-wing-deg {theta_cmd:.3g} "
        f"--omega-wing-deg-s 5 --duration-s {theta_cmd / 5 + 1.5:.3g} --no-variation --json",
    )


def _simulation_headlines(f: SimulationFindings) -> list[Headline]:
    name, thetas = f.name, f.thetas
    headlines = [
        Headline(
            f"simulated righting boundary, {name}, {w} deg/s, no variation",
            "none up to 75 deg"
            if b is None
            else f"rights from {b} deg (grid {thetas[0]}...{thetas[-1]} deg)",
            f"selfright simulate --preset {name} --theta-wing-deg {b or 75} "
            f"--omega-wing-deg-s {w} --no-variation --json",
        )
        for w, b in righting_boundary(f).items()
    ]
    headlines += [_slow_headline(f, k, c) for k, c in f.slow.items()]
    for w in f.omegas:
        r = f.scan.get((60, w))
        if r is not None and r.metrics.mean_power is not None:
            headlines.append(
                Headline(
                    f"opening power (simulation), {name}, 60 deg at {w} deg/s",
                    f"mean positive {r.metrics.mean_power * 1e3:.3g} mW",
                    f"selfright simulate --preset {name} --theta-wing-deg 60 --omega-wing-deg-s {w} "
                    "--no-variation --json",
                )
            )
    return headlines


def simulation_section(f: SimulationFindings) -> Section:
    """The section: the model, Fig. 3c, the frame strip, the scan and the slow openings.

    Parameters
    ----------
    f : SimulationFindings
        The simulated trials to show.
    """
    labels = [f"{t} deg" for t in f.fig3c]
    report_figures = [
        ReportFigure(
            "fig3c_theta_body.png",
            f"theta_body(t), {f.name}, symmetric opening at 75 deg/s, no variation (Fig. 3c)",
            partial(figures.theta_body_series, [r.series for r in f.fig3c.values()], labels),
        )
    ]
    if not isinstance(f.frame_strip, str):
        report_figures.append(f.frame_strip)
    return Section(
        title="3D dynamic simulation",
        text=_simulation_text(f),
        figures=tuple(report_figures),
        headlines=tuple(_simulation_headlines(f)),
    )
