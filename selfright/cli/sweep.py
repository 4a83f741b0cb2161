"""``selfright sweep``: run or resume an experiment sweep into a results folder."""

from __future__ import annotations

import dataclasses
import math
from collections.abc import Iterator
from contextlib import contextmanager
from pathlib import Path
from typing import TYPE_CHECKING, Annotated, Any

import typer

from selfright.cli.options import (
    DaskLocalOpt,
    GroundFileOpt,
    GroundFrictionOpt,
    GroundStiffnessOpt,
    JsonFlag,
    MorphologyOpt,
    NoVariationOpt,
    PresetOpt,
    RobotAssemblyOpt,
    ScheduleOpt,
    SchedulerOpt,
    SlopeDegOpt,
    SlopeDirDegOpt,
    VariationOpt,
    WorkersOpt,
    chosen_ground,
    chosen_variation,
    input_file,
    load_preset,
    load_schedule,
    output_folder,
    runner_from_flags,
    warn_mujoco_release,
)
from selfright.cli.output import emit_json
from selfright.errors import InputError, check_choice, check_positive_int, check_range

if TYPE_CHECKING:
    from selfright.experiments.protocols import ExperimentConfig, SweepRobot
    from selfright.experiments.runners import SweepResult
    from selfright.trials.spec import Variation

_ExperimentArg = Annotated[
    str,
    typer.Argument(
        help="Experiment: symmetric or asymmetric (the study's protocols), schedule "
        "(a grid over one or two parameters of --schedule), or terrain (the symmetric "
        "protocol on every ground of --slopes-deg x --slope-dirs-deg)."
    ),
]
_OutOpt = Annotated[
    Path, typer.Option("--out", help="Sweep folder; a folder holding this sweep is resumed.")
]
_TrialsOpt = Annotated[
    int | None,
    typer.Option("--trials", help="Trials per cell (default: the protocol's, docs/protocols.md)."),
]
_SeedOpt = Annotated[int, typer.Option("--seed", help="Root seed of the trials' seeds.")]
_ThetaDegOpt = Annotated[
    str | None,
    typer.Option(
        "--theta-deg",
        help="Wing openings (deg, comma-separated): theta_wing (symmetric) or "
        "theta_L and theta_R (asymmetric). Default: the protocol's grid.",
    ),
]
_OmegaDegSOpt = Annotated[
    str | None,
    typer.Option(
        "--omega-deg-s",
        help="Opening speeds (deg/s, comma-separated), each in (0, 5000], symmetric only.",
    ),
]
_HoldSOpt = Annotated[
    float | None,
    typer.Option(
        "--hold-s",
        help="Simulated time after the opening (or the schedule) ends, at most (s; default 1.5).",
    ),
]
_VaryOpt = Annotated[
    list[str] | None,
    typer.Option(
        "--vary",
        help="sweep schedule: a schedule parameter and its grid, KEY=START:STOP:STEP or "
        "KEY=V1,V2,...; KEY is VARIABLE.K.FIELD (motion K, from 0, of that variable) or "
        "all.K.FIELD (motion K of every variable), FIELD a schedule-file key "
        "(to_deg, speed_deg_s, delay_s, amplitude_deg, frequency_hz, phase_deg, offset_deg, "
        "count, duration_s), values in its unit. Once or twice.",
    ),
]

_SlopesDegOpt = Annotated[
    str | None,
    typer.Option(
        "--slopes-deg",
        help="sweep terrain: slopes (deg, in [0, 60)), START:STOP:STEP or V1,V2,... "
        "(default 0:30:5).",
    ),
]
_SlopeDirsDegOpt = Annotated[
    str | None,
    typer.Option(
        "--slope-dirs-deg",
        help="sweep terrain: downhill directions (deg, in [0, 360); 0 facing downhill, "
        "90 across, 180 uphill), START:STOP:STEP or V1,V2,... (default 0,90,180).",
    ),
]
_TERRAIN_FLAGS = ("--slopes-deg", "--slope-dirs-deg")


def sweep(
    experiment: _ExperimentArg,
    out: _OutOpt,
    *,
    preset: PresetOpt = None,
    morphology: MorphologyOpt = None,
    assembly: RobotAssemblyOpt = None,
    schedule: ScheduleOpt = None,
    vary: _VaryOpt = None,
    trials: _TrialsOpt = None,
    seed: _SeedOpt = 0,
    workers: WorkersOpt = None,
    scheduler: SchedulerOpt = None,
    dask_local: DaskLocalOpt = None,
    theta_deg: _ThetaDegOpt = None,
    omega_deg_s: _OmegaDegSOpt = None,
    hold_s: _HoldSOpt = None,
    no_variation: NoVariationOpt = False,
    variation: VariationOpt = None,
    json_out: JsonFlag = False,
    ground: GroundFileOpt = None,
    slope_deg: SlopeDegOpt = None,
    slope_dir_deg: SlopeDirDegOpt = None,
    ground_stiffness_n_per_m: GroundStiffnessOpt = None,
    ground_friction: GroundFrictionOpt = None,
    slopes_deg: _SlopesDegOpt = None,
    slope_dirs_deg: _SlopeDirsDegOpt = None,
) -> None:
    """Run or resume an experiment sweep into a results folder.

    `--ground` and the slope, stiffness and friction flags set the ground of every trial
    (docs/terrain.md); the folder's configuration records it, so a sweep resumes only on
    the same ground. `sweep terrain` runs the symmetric protocol on every slope and downhill
    direction of `--slopes-deg` x `--slope-dirs-deg`, one sweep folder per ground.
    """
    from selfright.experiments import protocols as experiments
    from selfright.experiments import runners

    check_choice("experiment", experiment, (*experiments.EXPERIMENTS, "schedule", "terrain"))
    _check_terrain_flags(experiment, slopes_deg, slope_dirs_deg, slope_deg, slope_dir_deg)
    output_folder("--out", out)
    terrain_grid = (
        (slopes_deg or "0:30:5", slope_dirs_deg or "0,90,180") if experiment == "terrain" else None
    )
    experiment = "symmetric" if experiment == "terrain" else experiment
    robot, own, chosen = _robot(experiment, preset, morphology, assembly)
    var = chosen_variation(own, no_variation, variation)
    if experiment == "schedule":
        if theta_deg is not None or omega_deg_s is not None:
            raise InputError("sweep schedule goes without --theta-deg and --omega-deg-s")
        config = _schedule_config(robot, schedule, vary or [], trials, seed, hold_s, var)
    else:
        if schedule is not None or vary:
            raise InputError("--schedule and --vary go with sweep schedule only")
        options = _protocol_options(experiment, robot, trials, seed, hold_s, theta_deg, omega_deg_s)
        options["variation"] = var
        config = experiments.get(experiment, robot, **options)
    terrain = chosen_ground(
        ground,
        slope_deg=slope_deg,
        slope_dir_deg=slope_dir_deg,
        stiffness_n_per_m=ground_stiffness_n_per_m,
        friction=ground_friction,
    )
    if terrain != config.ground:
        config = dataclasses.replace(config, ground=terrain)  # type: ignore[type-var]
    terrain_sweep = None if terrain_grid is None else _terrain_sweep(config, *terrain_grid)
    runner = runner_from_flags(scheduler, dask_local, workers)
    if chosen is not None:
        warn_mujoco_release(chosen)
    if terrain_sweep is not None:
        from selfright.experiments.terrain_sweep import run_terrain_sweep

        run = _run(run_terrain_sweep, terrain_sweep, out, runner, json_out)
        _print_terrain(run, out, json_out)
    else:
        _print_result(_run(runners.run_sweep, config, out, runner, json_out), out, json_out)


def _check_terrain_flags(
    experiment: str,
    slopes_deg: str | None,
    slope_dirs_deg: str | None,
    slope_deg: float | None,
    slope_dir_deg: float | None,
) -> None:
    """``--slopes-deg`` and ``--slope-dirs-deg`` go with ``sweep terrain`` only, which sets
    the slope itself."""
    if experiment != "terrain":
        for flag, value in zip(_TERRAIN_FLAGS, (slopes_deg, slope_dirs_deg), strict=True):
            if value is not None:
                raise InputError(f"{flag} goes with sweep terrain only")
        return
    for flag, given in (("--slope-deg", slope_deg), ("--slope-dir-deg", slope_dir_deg)):
        if given is not None:
            raise InputError(
                f"sweep terrain sets the slope: give --slopes-deg and --slope-dirs-deg, not {flag}"
            )


def _terrain_sweep(config: ExperimentConfig, slopes: str, dirs: str) -> Any:
    """The terrain sweep of the symmetric ``config`` over the flags' grids (deg), checked."""
    from selfright.experiments.terrain_sweep import TerrainSweep
    from selfright.units import DEG
    from selfright.vary import parse_vary

    axes = []
    for flag, text in zip(_TERRAIN_FLAGS, (slopes, dirs), strict=True):
        axis = parse_vary(f"{flag[2:]}={text}", flag, values_max=360, example="0:30:5")
        axes.append(tuple(v * DEG for v in axis.values))
    if not config.ground.is_level:
        raise InputError("sweep terrain sets the slope: --ground must be level (no slope_deg)")
    return TerrainSweep(config, slopes=axes[0], slope_dirs=axes[1])  # type: ignore[arg-type]


def _run(run: Any, config: Any, out: Path, runner: Any, json_out: bool) -> Any:
    """Run the sweep; an interrupt or a lost worker leaves the folder to resume."""
    from selfright.experiments import runners

    with _repairs_as_warning_lines():
        try:
            return run(config, out, runner=runner, progress=not json_out)
        except KeyboardInterrupt:
            typer.echo(
                f"interrupted; finished trials are kept in {out}: "
                "run the same command again to resume",
                err=True,
            )
            raise typer.Exit(130) from None
        except runners.WorkerLostError as exc:
            typer.echo(f"error: {exc} in {out}; run the same command again to resume", err=True)
            raise typer.Exit(1) from None


def _robot(
    experiment: str, preset: str | None, morphology: Path | None, assembly: Path | None
) -> tuple[SweepRobot, Any, Any]:
    """The robot of ``--preset``, ``--morphology`` or ``--assembly``, its own variation (or
    preset) for :func:`chosen_variation`, and the preset whose MuJoCo release to check."""
    from selfright.experiments import protocols as experiments

    if assembly is None:
        default = experiments.DEFAULT_PRESET.get(experiment, "robot-83g")
        chosen = load_preset(preset, morphology, default=default)
        return chosen.morphology, chosen, chosen
    for flag, value in (("--preset", preset), ("--morphology", morphology)):
        if value is not None:
            raise InputError(f"--assembly does not go with {flag}")
    input_file("--assembly", assembly)
    robot = experiments.assembly_robot(assembly)
    return robot, robot.variation, None


def _schedule_config(
    robot: SweepRobot,
    schedule: Path | None,
    vary: list[str],
    trials: int | None,
    seed: int,
    hold_s: float | None,
    variation: Variation,
) -> ExperimentConfig:
    """The schedule sweep of the flags, checked (every cell's schedule too) before any work."""
    from selfright.experiments import schedule_sweep as sweeps
    from selfright.experiments.protocols import HOLD

    if schedule is None:
        raise InputError("sweep schedule needs --schedule FILE")
    if not vary:
        raise InputError("sweep schedule needs --vary KEY=START:STOP:STEP (once or twice)")
    if len(vary) > sweeps.MAX_AXES:
        raise InputError(f"--vary may be given at most {sweeps.MAX_AXES} times, got {len(vary)}")
    if trials is not None:
        check_positive_int("--trials", trials, lo=1)
    check_positive_int("--seed", seed, lo=0)
    if hold_s is not None:
        check_range("--hold-s", hold_s, 0.0, 60.0, lo_open=True, unit="s")
    base = load_schedule(schedule)
    axes = [sweeps.parse_schedule_axis(v) for v in vary]
    return sweeps.schedule_sweep(
        robot,
        base,
        axes,
        trials_per_cell=trials,
        root_seed=seed,
        variation=variation,
        hold=HOLD if hold_s is None else hold_s,
        schedule_source=schedule.read_text(),
    )


@contextmanager
def _repairs_as_warning_lines() -> Iterator[None]:
    """Show each repair of the results store (a damaged or foreign file moved aside) as one
    ``warning:`` line on stderr, as it happens."""
    import warnings

    from selfright.experiments.store import StoreRepairWarning

    with warnings.catch_warnings():
        shown = warnings.showwarning

        def show(message: Warning | str, category: type[Warning], *args: Any, **kw: Any) -> None:
            if issubclass(category, StoreRepairWarning):
                typer.echo(f"warning: {message}", err=True)
            else:
                shown(message, category, *args, **kw)

        warnings.simplefilter("always", StoreRepairWarning)
        warnings.showwarning = show
        yield


def _grid_flag(flag: str, text: str, hi: float | None, unit: str) -> tuple[float, ...]:
    """A comma-separated grid flag in degrees, checked, as a tuple of radians."""
    from selfright.experiments.protocols import check_grid
    from selfright.units import DEG

    try:
        values = [float(v) for v in text.split(",")] if text.strip() else []
    except ValueError:
        raise InputError(
            f"{flag} must be comma-separated numbers in {unit}, got {text!r}"
        ) from None
    return tuple(x * DEG for x in check_grid(flag, values, 0.0, hi, unit=unit))


def _protocol_options(
    experiment: str,
    robot: SweepRobot,
    trials: int | None,
    seed: int,
    hold_s: float | None,
    theta_deg: str | None,
    omega_deg_s: str | None,
) -> dict[str, Any]:
    """The grid and run flags as keyword arguments of
    :func:`selfright.experiments.protocols.get`, checked (the variation is set apart)."""
    if trials is not None:
        check_positive_int("--trials", trials, lo=1)
    check_positive_int("--seed", seed, lo=0)
    if hold_s is not None:
        check_range("--hold-s", hold_s, 0.0, 60.0, lo_open=True, unit="s")
    from selfright.experiments.protocols import theta_max

    theta_max_deg = math.degrees(theta_max(robot))
    options: dict[str, Any] = {"trials_per_cell": trials, "root_seed": seed}
    if hold_s is not None:
        options["hold"] = hold_s
    thetas = (
        None if theta_deg is None else _grid_flag("--theta-deg", theta_deg, theta_max_deg, "deg")
    )
    if experiment == "symmetric":
        options["theta_wing"] = thetas
        options["omega_wing"] = (
            None
            if omega_deg_s is None
            else _grid_flag("--omega-deg-s", omega_deg_s, 5000.0, "deg/s")
        )
    else:
        if omega_deg_s is not None:
            raise InputError(
                "--omega-deg-s applies to the symmetric experiment only; the "
                "asymmetric protocol opens the larger wing at 125 deg/s"
            )
        options["theta_left"] = options["theta_right"] = thetas
    return options


def _print_result(result: SweepResult, out: Path, json_out: bool) -> None:
    if json_out:
        doc = result.summary.to_dict()
        doc["run"] = {
            "out": str(result.directory),
            "n_computed": result.n_computed,
            "n_reused": result.n_reused,
            "wall_time_s": result.wall_time,
            "n_trials": result.table.num_rows,
        }
        emit_json(doc)
    else:
        from selfright.report.folder_summary import cell_table, text_table

        typer.echo(text_table(*cell_table(result.summary)))
        typer.echo(
            f"see every figure of the sweep: selfright plot {out}",
        )
        typer.echo(
            f"wrote {out / 'trials.parquet'} and {out / 'summary.json'} "
            f"({result.n_computed} trials run, {result.n_reused} reused, "
            f"{result.wall_time:.1f} s)"
        )


def _print_terrain(run: Any, out: Path, json_out: bool) -> None:
    """The terrain sweep's table (one row per ground) or its JSON document."""
    from selfright.experiments.summary import OUTCOME_KEYS

    result = run.result
    p = result.p_right_by_opening()
    fractions = result.outcome_fractions(OUTCOME_KEYS)
    rows = []
    for i, s in enumerate(result.slopes):
        for j, d in enumerate(result.slope_dirs):
            n = result.summaries[i][j]
            row: dict[str, Any] = {
                "slope_deg": round(math.degrees(s), 9),
                "slope_dir_deg": round(math.degrees(d), 9),
                "n_trials": sum(c.n_trials for c in n.cells),
                "p_right": float(fractions[i, j, 0]),
                "p_right_by_theta": [float(x) for x in p[i, j]],
            }
            row.update({k: float(fractions[i, j, m]) for m, k in enumerate(OUTCOME_KEYS)})
            rows.append(row)
    if json_out:
        emit_json(
            {
                "experiment": "terrain",
                "preset": result.preset,
                "theta_wing_deg": [round(math.degrees(t), 9) for t in result.theta_wing],
                "grounds": rows,
                "run": {
                    "out": str(run.directory),
                    "n_computed": run.n_computed,
                    "n_reused": run.n_reused,
                    "wall_time_s": run.wall_time,
                },
            }
        )
        return
    from selfright.report.folder_summary import text_table

    header = ["slope_deg", "slope_dir_deg", "n_trials", "p_right", "slid_frac", "error_frac"]
    table = [
        [f"{r['slope_deg']:g}", f"{r['slope_dir_deg']:g}", str(r["n_trials"])]
        + [f"{r[k]:.2f}" for k in ("p_right", "slid", "error")]
        for r in rows
    ]
    typer.echo(text_table(header, table))
    typer.echo(f"see every figure of the terrain sweep: selfright plot {out}")
    typer.echo(
        f"wrote {out} ({run.n_computed} trials run, {run.n_reused} reused, {run.wall_time:.1f} s)"
    )
