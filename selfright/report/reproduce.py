"""``selfright reproduce``: every figure of the study, and a report with the headline numbers.

The report is built in the steps of :data:`STEPS`, one per section. Each step computes its
results through the library (the models, the simulation, the sweeps and the calibration check:
the one place in :mod:`selfright.report` that runs them) and hands them to its section builder
(:mod:`~selfright.report.planar_section` and its siblings), which formats them without
computing anything. :mod:`selfright.report.document` then draws the figures and writes
``report.md`` and ``report.html``.
"""

from __future__ import annotations

import math
from collections.abc import Callable
from dataclasses import asdict
from pathlib import Path

import numpy as np

from selfright import calibration, presets
from selfright.calibration.joint import asymmetric_evidence
from selfright.experiments import protocols, runners
from selfright.geometry.morphology import Morphology
from selfright.models import falling, landscape, planar
from selfright.progress import steps
from selfright.report import document
from selfright.report.document import ReportFigure, Section
from selfright.report.falling_section import FallingFindings, falling_section
from selfright.report.landscape_section import (
    WING_ROLL_ANGLES_DEG,
    LandscapeFindings,
    WingRollRow,
    landscape_section,
)
from selfright.report.planar_section import PlanarFindings, planar_section, side_view_angles
from selfright.report.simulation_section import SimulationFindings, simulation_section
from selfright.report.sweep_section import SweepRun, calibration_text, sweep_section
from selfright.sim import render, rollout
from selfright.sim.slow_opening import compare_slow_opening
from selfright.sim.trial import TrialResult, TrialSpec
from selfright.trials.analysis import theta_body
from selfright.trials.spec import Variation
from selfright.units import DEG

Step = Callable[[Path, bool], Section]
"""A step of the report: ``step(folder, quick)`` computes a section's results, writing any
stored data (sweeps) or rendered image into ``folder``, and returns the formatted section."""

PLANAR_PRESETS = ("study-planar-robot", "cockroach", "robot-83g", "robot-100g")
"""The presets of the planar section, in the report's order."""

ROBOT = "robot-83g"
"""The robot of the falling, landscape and simulation sections and of the calibration check."""

SWEEP_RUNS = (
    # (experiment, preset); --quick runs one trial per cell and a coarser asymmetric grid
    ("symmetric", "robot-83g"),
    ("symmetric", "robot-100g"),
    ("asymmetric", "robot-100g"),
)

HEADING_SEMI_AXES = (0.18, 0.13, 0.03)
"""Semi-axes (m) of the study's ellipsoid heading model (Fig. 11b)."""


def _planar_step(folder: Path, quick: bool) -> Section:
    step = (1.0 if quick else 0.25) * DEG
    morphologies = {name: presets.get(name) for name in PLANAR_PRESETS}
    results = {name: planar.analyse(m, step=step) for name, m in morphologies.items()}
    views = {
        name: planar.side_views(morphologies[name], np.radians(side_view_angles(res)))
        for name, res in results.items()
    }
    eps = planar.eps_grid(*planar.MAP_EPS[:2], 0.04 if quick else planar.MAP_EPS[2])
    fig9 = planar.morphology_map(morphologies["study-planar-robot"], eps_values=eps, step=step)
    marks = {name: morphologies[name] for name in ("study-planar-robot", "cockroach")}
    return planar_section(PlanarFindings(step, morphologies, results, views, fig9, marks))


def _falling_step(folder: Path, quick: bool) -> Section:
    m = presets.get(ROBOT)
    model = falling.falling_model(m)
    omega = np.linspace(0.05, 10.0, 40 if quick else 200)
    curves = [
        falling.fall_time_curve(model, omega, 0.0, method="exact"),
        falling.fall_time_curve(model, omega, 0.0, method="accurate"),
        falling.fall_time_curve(model, omega, 0.0, method="euler", dt=1e-3),
    ]
    findings = FallingFindings(
        name=ROBOT,
        model=model,
        curves=curves,
        family=falling.fall_time_family(model, omega, np.radians([0, 10, 20, 30, 45, 60])),
        exact=falling.fall_time(model, 0.0, 1.0, method="exact"),
        euler=falling.fall_time(model, 0.0, 1.0, method="euler", dt=1e-3),
        omega0_for_0_2_s=falling.omega0_for_fall_time(model, 0.2),
        powers={
            w: falling.opening_power(m, math.radians(60.0), math.radians(w)) for w in (25.0, 125.0)
        },
    )
    return falling_section(findings)


def _landscape_step(folder: Path, quick: bool) -> Section:
    a, b, c = HEADING_SEMI_AXES
    heading = landscape.heading_barrier(a, b, c, np.radians(np.arange(0.0, 181.0, 5.0)))
    ellipsoid = landscape.energy_landscape(
        landscape.ellipsoid_shape(a, b, c), resolution=math.radians(2.0)
    )
    m = presets.get(ROBOT)
    flat = m.replace(roll_per_pitch=0.0)
    rows = []
    for theta in WING_ROLL_ANGLES_DEG:
        t = math.radians(theta)
        rows.append(
            WingRollRow(
                theta,
                landscape.energy_landscape(landscape.robot_shape(m, t, t)),
                landscape.energy_landscape(landscape.robot_shape(flat, t, t)),
            )
        )
    n_grid, res = (4, 2.0) if quick else (19, 1.0)
    thetas = np.linspace(0.0, m.theta_wing_max, n_grid)
    grid = landscape.barrier_grid(m, thetas, thetas, resolution=math.radians(res))
    return landscape_section(LandscapeFindings(heading, ellipsoid, ROBOT, m, rows, grid))


def _symmetric_spec(theta: int, omega: int) -> TrialSpec:
    """Both wings to ``theta`` (deg) at ``omega`` (deg/s), seed 0, no variation; the trial lasts
    the opening plus 1.5 s."""
    return TrialSpec(
        theta * DEG, theta * DEG, omega * DEG, omega * DEG, 0, Variation.none(), theta / omega + 1.5
    )


def _frame_strip(out: Path, m: Morphology, trial: TrialResult, label: str) -> tuple[str, str] | str:
    """Render a frame of ``trial`` at each of its events (start, rise, vertical, impact, rest;
    :func:`selfright.sim.render.event_times`) into ``out/sim_frames.png``.

    Returns
    -------
    (str, str) or str
        The figure's (file name, caption), the caption naming the OpenGL backend; or, where
        nothing can be rendered, the one-line reason, which the report prints instead.
    """
    events = render.event_times(trial)
    times = list(events.values())
    try:
        frames = render.render_frames(m, trial, times=times, width=320, height=240)
        render.write_png(out / "sim_frames.png", render.frame_strip(frames))
        backend = render.gl_backend()
    except render.RenderError as exc:
        return str(exc)
    caption = (
        f"Rendered frames of a righting trial, {label}, at its events: "
        + ", ".join(f"{name} t = {t:.2f} s" for name, t in events.items())
        + f" (OpenGL backend {backend})"
    )
    return "sim_frames.png", caption


def _simulation_step(folder: Path, quick: bool) -> Section:
    m = presets.get(ROBOT)
    presets.warn_mujoco_mismatch(presets.load(ROBOT))
    thetas = (40, 50, 55, 60, 70) if quick else tuple(range(40, 80, 5))
    omegas = (25, 125)
    cells = [(t, w) for w in omegas for t in thetas]
    trials = rollout.run_trials(m, [_symmetric_spec(t, w) for t, w in cells], n_threads=2)
    fig_thetas = (40, 55, 70) if quick else (40, 50, 55, 60, 70)
    fig_trials = rollout.run_trials(m, [_symmetric_spec(t, 75) for t in fig_thetas], n_threads=2)
    righting = rollout.run_trials(m, [_symmetric_spec(60, 125)])[0]
    strip = _frame_strip(folder, m, righting, f"{ROBOT}, 60 deg at 125 deg/s")
    res = 2.5 * DEG if quick else 1.0 * DEG
    slow = {
        k: compare_slow_opening(
            m.replace(roll_per_pitch=k),
            resolution=res,
            theta_min=(45 if quick else 20) * DEG,
            n_threads=2,
        )
        for k in (m.roll_per_pitch, 0.0)
    }
    settled = rollout.settle(m)
    findings = SimulationFindings(
        name=ROBOT,
        morphology=m,
        thetas=thetas,
        omegas=omegas,
        scan=dict(zip(cells, trials, strict=True)),
        fig3c=dict(zip(fig_thetas, fig_trials, strict=True)),
        righting=righting,
        frame_strip=strip if isinstance(strip, str) else ReportFigure(*strip),
        slow=slow,
        slow_resolution=res,
        theta_body_settled=float(theta_body(settled.state[4:8][None])[0]),
    )
    return simulation_section(findings)


def _sweep_run(folder: Path, experiment: str, name: str, quick: bool) -> SweepRun:
    m = presets.get(name)
    presets.warn_mujoco_mismatch(presets.load(name))
    options: dict[str, object] = {}
    if quick:
        options["trials_per_cell"] = 1
        if experiment == "asymmetric":
            options["theta_left"] = options["theta_right"] = tuple(
                x * DEG for x in (25.0, 40.0, 55.0, 70.0)
            )
    config = protocols.get(experiment, m, **options)
    result = runners.run_sweep(
        config, folder / "sweeps" / f"{experiment}-{name}", runners.LocalRunner(workers=2)
    )
    dz = None
    if experiment != "symmetric":
        _, _, beta = result.summary.grid("beta_mean")
        dz = np.full(beta.shape, np.nan)
        finite = np.isfinite(beta)
        if finite.any():
            dz[finite] = landscape.heading_barrier(*HEADING_SEMI_AXES, beta[finite]).dz
    return SweepRun(experiment, name, config.n_trials, result, dz)


EXPLORER_PRESET = "robot-100g"
"""The robot of the report's interactive landscape explorer (the study's asymmetric robot)."""


def _explorer_step(folder: Path, quick: bool) -> Section:
    """The interactive landscape explorer of :data:`EXPLORER_PRESET`, one offline HTML file."""
    from selfright.report import explorer

    m = presets.get(EXPLORER_PRESET)
    step = (15.0 if quick else 5.0) * DEG
    data = explorer.explorer_data(m, step, explorer.RESOLUTION)
    name = f"explorer-{EXPLORER_PRESET}.html"
    explorer.write_explorer(data, folder / name)
    text = (
        f"[The landscape explorer of {EXPLORER_PRESET}]({name}) is one HTML file that works "
        "offline: sliders set theta_L and theta_R (every "
        f"{step / DEG:g} deg from 0 to {m.theta_wing_max / DEG:g} deg), and it shows the "
        "pitch-roll landscape with the start, the saddle, the minimax path and the barrier, "
        "beside a 3D view of the robot at those angles (docs/landscape.md). It is written "
        f"by `selfright explore --preset {EXPLORER_PRESET} -o {name}`."
    )
    return Section("Interactive landscape explorer", text)


def _sweep_step(folder: Path, quick: bool) -> Section:
    runs = [_sweep_run(folder, experiment, name, quick) for experiment, name in SWEEP_RUNS]
    trials = 1 if quick else 3
    evaluation = calibration.evaluate(
        presets.get(ROBOT),
        presets.variation(ROBOT),
        trials_per_cell=trials,
        root_seed=0,
        n_threads=2,
    )
    fitted = [p.name for p in calibration.parameter_set(presets.get(ROBOT)).parameters]
    asym = next(r for r in runs if r.experiment == "asymmetric")
    evidence = asymmetric_evidence(asym.result.summary, asym.result.table.to_pylist())
    return sweep_section(
        runs, calibration_text(evaluation, trials, fitted, preset=ROBOT, asymmetric=evidence)
    )


STEPS: tuple[tuple[str, Step], ...] = (
    ("planar", _planar_step),
    ("falling", _falling_step),
    ("landscape", _landscape_step),
    ("explorer", _explorer_step),
    ("simulation", _simulation_step),
    ("experiments", _sweep_step),
)
"""The report's steps, in the order of its sections."""


def reproduce(out: str | Path, quick: bool = False, progress: bool = True) -> dict[str, object]:
    """Build every section into ``out`` and write ``report.md`` and ``report.html``.

    The work is done in a temporary folder beside ``out`` and moved into place at the end
    (:func:`selfright.report.document.staged_folder`), so an interrupted run leaves no
    half-written report.

    Parameters
    ----------
    out : str or Path
        The report folder (created if needed).
    quick : bool
        Reduced grids and trials, for a check of the whole pipeline.
    progress : bool
        Show a progress bar over the named steps on a terminal.

    Returns
    -------
    dict
        ``{"out": str, "headlines": [{"quantity", "value", "command"}, ...],
        "figures": [file names], "explorer": file name}``.
    """
    out = Path(out)
    sections: list[Section] = []
    with document.staged_folder(out) as work:
        for _, step in steps(STEPS, description="reproduce", enabled=progress):
            section = step(work, quick)
            document.save_figures(section, work)
            sections.append(section)
        document.write_report(work, sections, quick)
    return {
        "out": str(out),
        "headlines": [asdict(h) for s in sections for h in s.headlines],
        "figures": [f.file_name for s in sections for f in s.figures],
        "explorer": f"explorer-{EXPLORER_PRESET}.html",
    }
