"""``selfright reproduce``: every figure of the study, and a report with the headline numbers.

The report is built in the steps of :data:`STEPS`, one per section. Each step computes its
results through the library (the models, the simulation, the sweeps and the calibration check:
the one place in :mod:`selfright.report` that runs them) and hands them to its section builder
(:mod:`~selfright.report.planar_section` and its siblings), which formats them without
computing anything. :mod:`selfright.report.document` then draws the figures and writes
``report.md`` and ``report.html``.

The steps run on two processes where the platform allows (:mod:`selfright.report.step_pool`),
and trials that several parts of the report need run once: the sweeps keep the results that
the calibration check and the path of small asymmetric trials reuse (:func:`run_cache`). Each
step is timed, and the report ends with the table of the times; nothing else depends on them.
"""

from __future__ import annotations

import math
import os
import time
from collections.abc import Callable, Hashable, Iterator, Sequence
from contextlib import contextmanager
from dataclasses import asdict, dataclass, field, replace
from pathlib import Path

import numpy as np

from selfright import calibration, presets
from selfright.calibration.joint import asymmetric_evidence
from selfright.experiments import opening_energy, protocols, runners
from selfright.experiments.protocols import PlannedTrial
from selfright.geometry.morphology import Morphology
from selfright.models import falling, landscape, planar
from selfright.report import document, step_pool
from selfright.report.asymmetric_path_section import (
    AsymmetricPathFindings,
    asymmetric_path_section,
)
from selfright.report.document import ReportFigure, Section
from selfright.report.falling_section import FallingFindings, falling_section
from selfright.report.landscape_section import (
    WING_ROLL_ANGLES_DEG,
    LandscapeFindings,
    WingRollRow,
    landscape_section,
)
from selfright.report.leg_robot_section import LegRobotFindings, leg_robot_section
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

Kept = dict[str, tuple[TrialSpec, TrialResult]]
"""Simulated trials kept for reuse: trial key -> (its spec, its result)."""

_RUN_CACHE: dict[Hashable, object] | None = None


@contextmanager
def run_cache() -> Iterator[None]:
    """Within one run of :func:`reproduce`, let steps share what they computed.

    A step stores results that a later step needs (:func:`_remember`), and the later step
    takes them instead of computing them again (:func:`_recall`), where both run in the same
    process (``STEP_AFTER``). Outside a run, nothing is kept and every step computes all it
    needs, so that each step stands alone.
    """
    global _RUN_CACHE
    _RUN_CACHE = {}
    try:
        yield
    finally:
        _RUN_CACHE = None


def _remember(key: Hashable, value: object) -> None:
    if _RUN_CACHE is not None:
        _RUN_CACHE[key] = value


def _recall(key: Hashable) -> object | None:
    return None if _RUN_CACHE is None else _RUN_CACHE.get(key)


def _reuse_or_run(
    m: rollout.RobotLike, planned: Sequence[PlannedTrial], kept: Kept
) -> list[TrialResult]:
    """The results of ``planned``: those in ``kept`` where every one is there with the same
    spec, else all of them simulated now (two threads; the results do not depend on them)."""
    if all(p.key in kept and kept[p.key][0] == p.spec for p in planned):
        return [kept[p.key][1] for p in planned]
    return rollout.run_trials(m, [p.spec for p in planned], n_threads=2)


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


def _frame_strip(
    out: Path,
    m: Morphology,
    trial: TrialResult,
    label: str,
    *,
    file_name: str = "sim_frames.png",
    events: dict[str, float] | None = None,
    what: str = "a righting trial",
) -> tuple[str, str] | str:
    """Render a frame of ``trial`` at each of its events (default: start, rise, vertical,
    impact, rest; :func:`selfright.sim.render.event_times`) into ``out/file_name``.

    Returns
    -------
    (str, str) or str
        The figure's (file name, caption), the caption naming the OpenGL backend; or, where
        nothing can be rendered, the one-line reason, which the report prints instead.
    """
    events = render.event_times(trial) if events is None else events
    times = list(events.values())
    try:
        frames = render.render_frames(m, trial, times=times, width=320, height=240)
        render.write_png(out / file_name, render.frame_strip(frames))
        backend = render.gl_backend()
    except render.RenderError as exc:
        return str(exc)
    caption = (
        f"Rendered frames of {what}, {label}, at its events: "
        + ", ".join(f"{name} t = {t:.2f} s" for name, t in events.items())
        + f" (OpenGL backend {backend})"
    )
    return file_name, caption


def _simulation_step(folder: Path, quick: bool) -> Section:
    m = presets.get(ROBOT)
    presets.warn_mujoco_mismatch(presets.load(ROBOT))
    thetas = (40, 50, 55, 60, 70) if quick else tuple(range(40, 80, 5))
    omegas = (25, 125)
    cells = [(t, w) for w in omegas for t in thetas]
    trials = rollout.run_trials(m, [_symmetric_spec(t, w) for t, w in cells], n_threads=2)
    fig_thetas = (40, 55, 70) if quick else (40, 50, 55, 60, 70)
    fig_trials = rollout.run_trials(m, [_symmetric_spec(t, 75) for t in fig_thetas], n_threads=2)
    righting = dict(zip(cells, trials, strict=True))[(60, 125)]  # a cell of the scan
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


def _sweep_options(experiment: str, quick: bool) -> dict[str, object]:
    """The protocol options of the report's sweeps: with ``quick``, one trial per cell and a
    coarser asymmetric grid."""
    options: dict[str, object] = {}
    if quick:
        options["trials_per_cell"] = 1
        if experiment == "asymmetric":
            options["theta_left"] = options["theta_right"] = tuple(
                x * DEG for x in (25.0, 40.0, 55.0, 70.0)
            )
    return options


@dataclass
class _KeepingRunner:
    """A local runner on two threads (:class:`~selfright.experiments.runners.LocalRunner`)
    that keeps the results of the trials whose keys are in ``keys`` (every trial where None)
    for the steps that reuse them; it computes the same rows."""

    keys: frozenset[str] | None
    kept: Kept = field(default_factory=dict)
    local: runners.LocalRunner = field(default_factory=lambda: runners.LocalRunner(workers=2))

    def batch_size(self, n_pending: int) -> int:
        """The local runner's batch size (:meth:`LocalRunner.batch_size`)."""
        return self.local.batch_size(n_pending)

    def __enter__(self) -> _KeepingRunner:
        return self

    def __exit__(self, *exc: object) -> None:
        return None

    def run(
        self,
        morphology: object,
        experiment: str,
        batches: Sequence[Sequence[PlannedTrial]],
        batch_function: runners.BatchFunction = runners.run_batch,
    ) -> Iterator[list[runners.Row]]:
        """The local runner's batches, each run by :meth:`_batch`."""
        return self.local.run(morphology, experiment, batches, self._batch)  # type: ignore[arg-type]

    def _batch(
        self, m: object, experiment: str, trials: Sequence[PlannedTrial], n_threads: int
    ) -> list[runners.Row]:
        if not isinstance(m, Morphology):  # the report's sweeps are of presets on level ground
            return runners.run_batch(m, experiment, trials, n_threads)  # type: ignore[arg-type]
        results = rollout.run_trials(m, [t.spec for t in trials], n_threads=n_threads)
        for t, r in zip(trials, results, strict=True):
            if self.keys is None or t.key in self.keys:
                self.kept[t.key] = (t.spec, r)
        return runners.result_rows(m, experiment, trials, results)


def _sweep_config(experiment: str, name: str, quick: bool) -> protocols.ExperimentConfig:
    m = presets.get(name)
    presets.warn_mujoco_mismatch(presets.load(name))
    return protocols.get(experiment, m, **_sweep_options(experiment, quick))


def _sweep_run(
    folder: Path, config: protocols.ExperimentConfig, runner: _KeepingRunner
) -> SweepRun:
    name = config.preset
    result = runners.run_sweep(config, folder / "sweeps" / f"{config.experiment}-{name}", runner)
    dz = None
    if config.experiment != "symmetric":
        _, _, beta = result.summary.grid("beta_mean")
        dz = np.full(beta.shape, np.nan)
        finite = np.isfinite(beta)
        if finite.any():
            dz[finite] = landscape.heading_barrier(*HEADING_SEMI_AXES, beta[finite]).dz
    return SweepRun(config.experiment, name, config.n_trials, result, dz)


def _calibration_protocol(quick: bool) -> protocols.SymmetricConfig:
    """The symmetric protocol of the calibration check: :func:`calibration.evaluate`'s
    trials of :data:`ROBOT`, root seed 0 (the same trials as the report's sweep of it)."""
    return protocols.symmetric(
        presets.get(ROBOT),
        trials_per_cell=1 if quick else 3,
        root_seed=0,
        variation=presets.variation(ROBOT),
    )


def _kept_keys(config: protocols.ExperimentConfig, quick: bool) -> frozenset[str] | None:
    """The trials of a report sweep that other parts of the report reuse: every trial of the
    calibration check's robot, and the asymmetric robot's small cells and frame strip."""
    if config.experiment == "symmetric" and config.preset == ROBOT:
        return None
    if config.experiment == "asymmetric" and config.preset == ASYMMETRIC_PRESET:
        return frozenset(p.key for p in [*_path_trials(config), _strip_trial(config)])
    return frozenset()


def _calibration_evaluation(kept: Kept, quick: bool) -> calibration.Evaluation:
    """The calibration check of :data:`ROBOT`, scored on its sweep's trials where they are
    the check's (``kept``), else on trials run now (docs/calibration.md)."""
    config = _calibration_protocol(quick)
    results = _reuse_or_run(presets.get(ROBOT), config.trials(), kept)
    return calibration.evaluate_results(config, results)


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
    runs, kept = [], {}
    for experiment, name in SWEEP_RUNS:
        config = _sweep_config(experiment, name, quick)
        runner = _KeepingRunner(_kept_keys(config, quick))
        runs.append(_sweep_run(folder, config, runner))
        kept[experiment, name] = runner.kept
        _remember(("trials", config), runner.kept)
    evaluation = _calibration_evaluation(kept.get(("symmetric", ROBOT), {}), quick)
    fitted = [p.name for p in calibration.parameter_set(presets.get(ROBOT)).parameters]
    asym = next(r for r in runs if r.experiment == "asymmetric")
    evidence = asymmetric_evidence(asym.result.summary, asym.result.table.to_pylist())
    text = calibration_text(
        evaluation, evaluation.summary.trials_per_cell, fitted, preset=ROBOT, asymmetric=evidence
    )
    return sweep_section(runs, text)


ASYMMETRIC_PRESET = "robot-100g"
"""The robot of the asymmetric sweep, whose small asymmetric cells the path section measures."""

STRIP_OPENING_DEG = (25.0, 45.0)
"""The (theta_L, theta_R) cell (deg) of the asymmetric frame strip: a small asymmetric one."""


def _strip_trial(config: protocols.ExperimentConfig) -> PlannedTrial:
    """Trial 0 of the :data:`STRIP_OPENING_DEG` cell of ``config``'s sweep (the same key and
    seed as in the sweep, where the sweep has the cell)."""
    tl, tr = (x * DEG for x in STRIP_OPENING_DEG)
    return protocols.get(
        "asymmetric", config.morphology, theta_left=(tl,), theta_right=(tr,), trials_per_cell=1
    ).trials()[0]


def _path_trials(config: protocols.ExperimentConfig) -> list[PlannedTrial]:
    """The trials of the small asymmetric cells of ``config``: both openings <= 40 deg,
    unequal."""
    return [
        p
        for p in config.trials()
        if p.cell.theta_left != p.cell.theta_right
        and max(p.cell.theta_left, p.cell.theta_right) <= 40 * DEG + 1e-9
    ]


def _asymmetric_strip(
    folder: Path, config: protocols.ExperimentConfig, kept: Kept
) -> ReportFigure | str:
    """The frame strip of :func:`_strip_trial` (reused from ``kept`` where it is there), at its
    events and its first body contact."""
    m = presets.get(ASYMMETRIC_PRESET)
    trial = _reuse_or_run(m, [_strip_trial(config)], kept)[0]
    events = render.event_times(trial)
    if trial.metrics.t_first_contact is not None:
        events["first contact"] = float(trial.series.t_open_start) + trial.metrics.t_first_contact
        events = dict(sorted(events.items(), key=lambda kv: kv[1]))
    label = (
        f"{ASYMMETRIC_PRESET}, {STRIP_OPENING_DEG[0]:g} / {STRIP_OPENING_DEG[1]:g} deg, "
        f"trial 0 of the asymmetric sweep (outcome {trial.metrics.outcome}, final theta_body "
        f"{(trial.metrics.theta_body_final or math.nan) / DEG:.0f} deg)"
    )
    strip = _frame_strip(
        folder,
        m,
        trial,
        label,
        file_name="asymmetric_frames.png",
        events=events,
        what="a small asymmetric trial",
    )
    return strip if isinstance(strip, str) else ReportFigure(*strip)


def _asymmetric_path_step(folder: Path, quick: bool) -> Section:
    """The path measures of the small asymmetric cells of the report's asymmetric sweep."""
    m = presets.get(ASYMMETRIC_PRESET)
    config = protocols.get("asymmetric", m, **_sweep_options("asymmetric", quick))
    kept = _recall(("trials", config))  # the trials of section 6's sweep, in the same run
    kept = kept if isinstance(kept, dict) else {}
    results = _reuse_or_run(config.robot, _path_trials(config), kept)
    rows = opening_energy.cell_rows(opening_energy.path_energies(m, results))
    command = (
        f"selfright sweep asymmetric --preset {ASYMMETRIC_PRESET} "
        f"--trials {config.trials_per_cell} --out sweeps/asymmetric-{ASYMMETRIC_PRESET} --json"
    )
    findings = AsymmetricPathFindings(
        ASYMMETRIC_PRESET,
        rows,
        config.trials_per_cell,
        command,
        _asymmetric_strip(folder, config, kept),
    )
    return asymmetric_path_section(findings)


LEG_ROBOT_FILE = (
    Path(__file__).resolve().parents[2] / "examples/assemblies/leg-robot/leg-robot.toml"
)
"""The leg-assisted robot's assembly (docs/leg-robot.md), in the source tree."""

LEG_WINGS = ("pitch_left", "pitch_right")


def _leg_robot_step(folder: Path, quick: bool) -> Section:
    """The leg-assisted robot: its barriers, and the open-loop protocol on a small grid
    (--quick: wings 72 and 83 deg x leg 0 and 45 deg, one trial each)."""
    from selfright.experiments import leg_robot
    from selfright.geometry.assembly import load_assembly
    from selfright.sim.robot_assembly import robot_of_assembly

    if not LEG_ROBOT_FILE.is_file():
        return leg_robot_section(
            "the leg robot's assembly (examples/assemblies/leg-robot) is not in this installation"
        )
    asm = load_assembly(LEG_ROBOT_FILE)
    angles = [float(a) * DEG for a in np.arange(0.0, 91.0, 10.0 if quick else 5.0)]
    barriers = leg_robot.landscape_barriers(asm, LEG_WINGS, angles, fixed={"leg": 0.0})
    wings = (72.0, 83.0) if quick else (60.0, 72.0, 83.0)
    legs = (0.0, 45.0) if quick else (0.0, 15.0, 30.0, 45.0)
    n = 1 if quick else 5
    grid = leg_robot.protocol_grid(
        robot_of_assembly(asm),
        [w * DEG for w in wings],
        [g * DEG for g in legs],
        n_trials=n,
        variation=presets.ASSUMED_VARIATION,
        n_threads=2,
    )
    errors = sum(t.error is not None for t in grid)
    return leg_robot_section(LegRobotFindings(barriers, leg_robot.p_right_table(grid), n, errors))


def _terrain_step(folder: Path, quick: bool) -> Section:
    """A small terrain sweep, level compliant and rough ground, and the landscape's barriers
    on the slope (docs/terrain.md); the full sweep is the page's."""
    import dataclasses

    from selfright.experiments.terrain_sweep import TerrainSweep, run_grounds, run_terrain_sweep
    from selfright.geometry.ground import Ground, generated_height_field
    from selfright.models.landscape_slope import slope_routes
    from selfright.report.terrain_section import TerrainFindings, terrain_section

    m = presets.get(ROBOT)
    openings = (40.0, 70.0) if quick else (40.0, 55.0, 70.0)
    base = protocols.SymmetricConfig(
        m,
        theta_wing=tuple(t * DEG for t in openings),
        omega_wing=(125.0 * DEG,),
        trials_per_cell=1,
    )
    directions = (0.0, 180.0) if quick else (0.0, 90.0, 180.0)
    sweep = TerrainSweep(
        base, slopes=(0.0, 15.0 * DEG), slope_dirs=tuple(d * DEG for d in directions)
    )
    runner = runners.LocalRunner(workers=2)
    result = run_terrain_sweep(sweep, folder / "terrain", runner=runner).result
    rough = generated_height_field(0.002, 0.02, seed=1, size=0.4, spacing=0.01)
    ground_base = dataclasses.replace(base, theta_wing=(70.0 * DEG,)) if quick else base
    level = {"rigid (the study's)": Ground()}
    if not quick:  # compliance changes little (docs/terrain.md); the quick report skips it
        level["compliant, k = 3e4 N/m, zeta = 4"] = Ground(stiffness=3e4, damping_ratio=4.0)
    level["rough, RMS 2 mm, l = 2 cm, 1 cm grid"] = Ground(roughness=rough)
    grounds = run_grounds(ground_base, level, folder / "terrain-grounds", runner=runner)
    shape = landscape.robot_shape(m, 0.0, 0.0)
    flat = landscape.energy_landscape(shape, resolution=(3.0 if quick else 2.0) * DEG)
    routes = {
        d: slope_routes(shape, flat, slope=sweep.slopes[-1], slope_dir=d) for d in sweep.slope_dirs
    }
    findings = TerrainFindings(
        sweep=result,
        grounds=grounds,
        barriers={d: r.barrier for d, r in routes.items()},
        barrier_routes={d: r.best_route for d, r in routes.items()},
        barrier_level=flat.barrier,
    )
    return terrain_section(findings)


STEPS: tuple[tuple[str, Step], ...] = (
    ("planar", _planar_step),
    ("falling", _falling_step),
    ("landscape", _landscape_step),
    ("explorer", _explorer_step),
    ("simulation", _simulation_step),
    ("experiments", _sweep_step),
    ("asymmetric path", _asymmetric_path_step),
    ("leg robot", _leg_robot_step),
    ("terrain", _terrain_step),
)
"""The report's steps, in the order of its sections."""

STEP_AFTER = {"asymmetric path": "experiments"}
"""Step -> the step whose results it reuses (:func:`run_cache`): the two run in one process,
in this order."""

STEP_CPU_S = {
    # (full run, --quick), measured on 2 shared cores; only the order of the steps depends on it
    "planar": (5.5, 5.0),
    "falling": (1.3, 0.9),
    "landscape": (12.0, 2.4),
    "explorer": (1.5, 0.3),
    "simulation": (5.5, 4.0),
    "experiments": (41.0, 14.0),
    "asymmetric path": (1.0, 1.0),
    "leg robot": (13.0, 1.5),
    "terrain": (3.5, 2.0),
}
"""Estimated CPU time (s) of each step, its figures drawn: the costliest start first; a step
not listed counts :data:`STEP_CPU_DEFAULT_S`."""
STEP_CPU_DEFAULT_S = 3.0

REPORT_WORKERS = 2
"""Processes that share the steps (at most the cores this process may use)."""


def _workers() -> int:
    cores = len(os.sched_getaffinity(0)) if hasattr(os, "sched_getaffinity") else os.cpu_count()
    return max(1, min(REPORT_WORKERS, cores or 1))


def _section_job(step: Step, folder: Path, quick: bool) -> Callable[[], Section]:
    """A job that runs ``step`` and draws its figures into ``folder``; the section it returns
    holds no drawing functions (they would not pickle, and the figures are drawn)."""

    def job() -> Section:
        section = step(folder, quick)
        document.save_figures(section, folder)
        return replace(section, figures=tuple(replace(f, draw=None) for f in section.figures))

    return job


def _timing_section(times: Sequence[step_pool.StepTime], wall: float, workers: int) -> Section:
    text = (
        "How long each step took, its figures drawn (wall-clock and CPU time of the process "
        "that ran it; the steps share the processes, so their wall times overlap). The times "
        "depend on the machine and its load, and nothing else in the report depends on "
        "them.\n\n" + step_pool.timing_table(times, wall, workers)
    )
    return Section("Time taken", text)


def reproduce(
    out: str | Path, quick: bool = False, progress: bool = True, workers: int | None = None
) -> dict[str, object]:
    """Build every section into ``out`` and write ``report.md`` and ``report.html``.

    The work is done in a temporary folder beside ``out`` and moved into place at the end
    (:func:`selfright.report.document.staged_folder`), so an interrupted run leaves no
    half-written report. The steps run on ``workers`` processes where the platform allows
    (:func:`selfright.report.step_pool.run_jobs`); the report does not depend on how many.
    Its last section, "Time taken", gives each step's wall and CPU time.

    Parameters
    ----------
    out : str or Path
        The report folder (created if needed).
    quick : bool
        Reduced grids and trials, for a check of the whole pipeline.
    progress : bool
        Show a progress bar over the named steps on a terminal.
    workers : int, optional
        Processes that share the steps; default :data:`REPORT_WORKERS`, at most the cores
        available; 1 runs them in turn in this process.

    Returns
    -------
    dict
        ``{"out": str, "headlines": [{"quantity", "value", "command"}, ...],
        "figures": [file names], "explorer": file name, "timings": {"steps": [{"step",
        "wall_s", "cpu_s", "process"}, ...], "wall_s": whole run, "workers": int}}``; the
        timings vary from run to run, everything else does not.
    """
    t0 = time.perf_counter()
    out = Path(out)
    n = _workers() if workers is None else max(1, workers)
    with document.staged_folder(out) as work, run_cache():
        jobs = [(name, _section_job(step, work, quick)) for name, step in STEPS]
        done = step_pool.run_jobs(
            jobs, workers=n, after=STEP_AFTER, cost=lambda s: _cost(s, quick), progress=progress
        )
        sections = [section for section, _ in done]
        times = [t for _, t in done]
        wall = time.perf_counter() - t0
        document.write_report(work, [*sections, _timing_section(times, wall, n)], quick)
    return {
        "out": str(out),
        "headlines": [asdict(h) for s in sections for h in s.headlines],
        "figures": [f.file_name for s in sections for f in s.figures],
        "explorer": f"explorer-{EXPLORER_PRESET}.html",
        "timings": {
            "steps": [
                {"step": t.name, "wall_s": t.wall, "cpu_s": t.cpu, "process": t.process}
                for t in times
            ],
            "wall_s": time.perf_counter() - t0,
            "workers": n,
        },
    }


def _cost(name: str, quick: bool) -> float:
    full, reduced = STEP_CPU_S.get(name, (STEP_CPU_DEFAULT_S, STEP_CPU_DEFAULT_S))
    return reduced if quick else full
