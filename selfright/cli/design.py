"""``selfright design``: a design map of one measure over one or two morphology fields, or of
an assembly's P_right over its friction and the parameters of a schedule."""

from __future__ import annotations

import math
from pathlib import Path
from typing import TYPE_CHECKING, Annotated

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
from selfright.errors import InputError, check_positive_int, check_range

if TYPE_CHECKING:
    from selfright.experiments.assembly_design import AssemblyDesignConfig
    from selfright.experiments.design import DesignConfig, DesignResult
    from selfright.geometry.ground import Ground
    from selfright.presets import Preset
    from selfright.trials.spec import Variation
    from selfright.vary import VaryAxis

DESIGN_FIGURE = "design_map.png"
"""The map figure's file name in the design folder."""

_VaryOpt = Annotated[
    list[str],
    typer.Option(
        "--vary",
        help="A morphology field to vary, by its morphology-file key, as FIELD=START:STOP:STEP "
        "(STOP included) or FIELD=V1,V2,...: e.g. eps=0.02:0.30:0.01, m_total_kg=0.08:0.2:0.02, "
        "theta_wing_max_deg=60,75,90. With --assembly: friction, or a --schedule parameter "
        "VARIABLE.K.FIELD or all.K.FIELD (as for sweep schedule). Give it once or twice.",
    ),
]
_MeasureOpt = Annotated[
    str,
    typer.Option(
        "--measure",
        help="theta_req or dz_min (planar analysis), barrier (3D landscape) or p_right "
        "(simulated symmetric trials).",
    ),
]
_OutOpt = Annotated[
    Path, typer.Option("--out", help="Design folder; a folder holding this map is resumed.")
]
_ThetaDegOpt = Annotated[
    float | None,
    typer.Option(
        "--theta-deg",
        help="Opening of both wings (deg) for barrier and p_right; default: each design's "
        "theta_wing_max.",
    ),
]
_OmegaOpt = Annotated[
    float,
    typer.Option("--omega-wing-deg-s", help="Opening speed (deg/s) for p_right, in (0, 5000]."),
]
_TrialsOpt = Annotated[int, typer.Option("--trials", help="Trials per design for p_right, >= 1.")]
_SeedOpt = Annotated[int, typer.Option("--seed", help="Root seed of p_right's trials.")]
_HoldOpt = Annotated[
    float,
    typer.Option("--hold-s", help="Simulated time after the opening ends, at most (s), p_right."),
]
_DzLimitOpt = Annotated[
    float | None,
    typer.Option(
        "--dz-limit-deg",
        help="dz_min over 0 to this wing angle (deg), in [0, 180]; default: each design's "
        "theta_wing_max.",
    ),
]
_ResolutionOpt = Annotated[
    float,
    typer.Option(
        "--resolution-deg", help="Landscape grid step (deg) for barrier, dividing 90, <= 30."
    ),
]


def design(
    vary: _VaryOpt,
    measure: _MeasureOpt,
    out: _OutOpt,
    *,
    preset: PresetOpt = None,
    morphology: MorphologyOpt = None,
    theta_deg: _ThetaDegOpt = None,
    omega_wing_deg_s: _OmegaOpt = 125.0,
    trials: _TrialsOpt = 3,
    seed: _SeedOpt = 0,
    hold_s: _HoldOpt = 1.5,
    no_variation: NoVariationOpt = False,
    variation: VariationOpt = None,
    dz_limit_deg: _DzLimitOpt = None,
    resolution_deg: _ResolutionOpt = 2.0,
    workers: WorkersOpt = None,
    scheduler: SchedulerOpt = None,
    dask_local: DaskLocalOpt = None,
    json_out: JsonFlag = False,
    assembly: RobotAssemblyOpt = None,
    schedule: ScheduleOpt = None,
    ground: GroundFileOpt = None,
    slope_deg: SlopeDegOpt = None,
    slope_dir_deg: SlopeDirDegOpt = None,
    ground_stiffness_n_per_m: GroundStiffnessOpt = None,
    ground_friction: GroundFrictionOpt = None,
) -> None:
    """Map theta_req, dz_min, the landscape barrier or P_right over one or two design fields.

    With `--measure p_right`, `--ground` and the ground flags set the base ground, and
    `--vary` also takes slope_deg, slope_dir_deg, ground_friction and
    ground_stiffness_n_per_m (docs/terrain.md).
    """
    from selfright.experiments import design as designs

    output_folder("--out", out)
    config: DesignConfig | AssemblyDesignConfig
    if assembly is not None:
        for flag, value in (("--preset", preset), ("--morphology", morphology)):
            if value is not None:
                raise InputError(f"--assembly does not go with {flag}")
        if any(g is not None for g in (ground, slope_deg, slope_dir_deg, ground_friction)):
            raise InputError("--assembly design maps take no ground flags")
        if ground_stiffness_n_per_m is not None:
            raise InputError("--assembly design maps take no ground flags")
        run = (theta_deg, omega_wing_deg_s, trials, seed, hold_s)
        config = _assembly_config(assembly, schedule, vary, measure, run, no_variation, variation)
    else:
        if schedule is not None:
            raise InputError("--schedule goes with --assembly in a design map")
        chosen = load_preset(preset, morphology, default="study-planar-robot")
        terrain = chosen_ground(
            ground,
            slope_deg=slope_deg,
            slope_dir_deg=slope_dir_deg,
            stiffness_n_per_m=ground_stiffness_n_per_m,
            friction=ground_friction,
        )
        config = _config(
            chosen, vary, measure, theta_deg, omega_wing_deg_s, trials, seed, hold_s,
            chosen_variation(chosen, no_variation, variation), dz_limit_deg, resolution_deg,
            terrain,
        )  # fmt: skip
    runner = runner_from_flags(scheduler, dask_local, workers)
    if measure == "p_right" and assembly is None:
        warn_mujoco_release(chosen)
    try:
        result = designs.run_design(config, out, runner=runner, progress=not json_out)
    except KeyboardInterrupt:
        typer.echo(
            f"interrupted; finished points are kept in {out}: run the same command again to resume",
            err=True,
        )
        raise typer.Exit(130) from None
    _write_figure(result)
    if json_out:
        emit_json(result.design.records())
        return
    _print_table(result)


def _config(
    chosen: Preset,
    vary: list[str],
    measure: str,
    theta_deg: float | None,
    omega_wing_deg_s: float,
    trials: int,
    seed: int,
    hold_s: float,
    variation: Variation,
    dz_limit_deg: float | None,
    resolution_deg: float,
    ground: Ground,
) -> DesignConfig:
    """The design map of the flags, checked (every design point too) before any work."""
    from selfright.experiments import design as designs
    from selfright.models.landscape import check_resolution

    axes = _run_flags(vary, "FIELD", theta_deg, omega_wing_deg_s, trials, hold_s)
    check_range("--resolution-deg", resolution_deg, 0.0, 30.0, lo_open=True, unit="deg")
    check_resolution(math.radians(resolution_deg), name="--resolution-deg")
    if dz_limit_deg is not None:
        check_range("--dz-limit-deg", dz_limit_deg, 0.0, 180.0, unit="deg")
    config = designs.DesignConfig(
        morphology=chosen.morphology,
        axes=axes,
        measure=measure,
        dz_limit=None if dz_limit_deg is None else math.radians(dz_limit_deg),
        resolution=math.radians(resolution_deg),
        theta_wing=None if theta_deg is None else math.radians(theta_deg),
        omega_wing=math.radians(omega_wing_deg_s),
        trials_per_cell=trials,
        root_seed=seed,
        variation=variation,
        hold=hold_s,
        ground=ground,
    )
    config.points()  # every design validated now, before the folder is touched
    return config


def _run_flags(
    vary: list[str],
    key: str,
    theta_deg: float | None,
    omega_wing_deg_s: float,
    trials: int,
    hold_s: float,
) -> tuple[VaryAxis, ...]:
    """The ``--vary`` axes, after checking them and the flags of the trials and the opening."""
    from selfright.experiments import design as designs

    if not vary:
        raise InputError(f"--vary is required: {key}=START:STOP:STEP or {key}=V1,V2,...")
    axes = tuple(designs.parse_axis(v) for v in vary)
    check_positive_int("--trials", trials, lo=1)
    check_range("--hold-s", hold_s, 0.0, 60.0, lo_open=True, unit="s")
    check_range("--omega-wing-deg-s", omega_wing_deg_s, 0.0, 5000.0, lo_open=True, unit="deg/s")
    if theta_deg is not None:
        check_range("--theta-deg", theta_deg, 0.0, 180.0, lo_open=True, unit="deg")
    return axes


def _assembly_config(
    assembly: Path,
    schedule: Path | None,
    vary: list[str],
    measure: str,
    run: tuple[float | None, float, int, int, float],
    no_variation: bool,
    variation: list[str] | None,
) -> AssemblyDesignConfig:
    """The assembly design map of the flags, checked (every point too) before any work;
    ``run`` is (theta_deg, omega_wing_deg_s, trials, seed, hold_s)."""
    from selfright.experiments.assembly_design import AssemblyDesignConfig
    from selfright.experiments.protocols import assembly_robot

    theta_deg, omega_wing_deg_s, trials, seed, hold_s = run
    axes = _run_flags(vary, "KEY", theta_deg, omega_wing_deg_s, trials, hold_s)
    input_file("--assembly", assembly)
    robot = assembly_robot(assembly)
    base = None if schedule is None else load_schedule(schedule)
    config = AssemblyDesignConfig(
        robot=robot,
        axes=axes,
        measure=measure,
        schedule=base,
        schedule_source="" if schedule is None else schedule.read_text(),
        theta_wing=None if theta_deg is None else math.radians(theta_deg),
        omega_wing=math.radians(omega_wing_deg_s),
        trials_per_cell=trials,
        root_seed=seed,
        variation=chosen_variation(robot.variation, no_variation, variation),
        hold=hold_s,
    )
    config.points()  # every design validated now, before the folder is touched
    return config


def _write_figure(result: DesignResult) -> None:
    from selfright.cli.options import writing_outputs
    from selfright.report import figures
    from selfright.report.design_figure import design_map_figure

    target = result.directory / DESIGN_FIGURE
    with writing_outputs([("--out", target)]) as (tmp,):
        figures.save(design_map_figure(result.design), tmp)


def _print_table(result: DesignResult) -> None:
    records = result.design.records()
    keys = list(records[0])
    widths = [max(len(k), 10) for k in keys]
    typer.echo("  ".join(f"{k:>{w}}" for k, w in zip(keys, widths, strict=True)))
    for rec in records:
        cells = ["-" if rec[k] is None else f"{rec[k]:.6g}" for k in keys]
        typer.echo("  ".join(f"{c:>{w}}" for c, w in zip(cells, widths, strict=True)))
    typer.echo(
        f"wrote {result.directory / 'design.parquet'} and {result.directory / DESIGN_FIGURE} "
        f"({result.n_computed} points computed, {result.n_reused} reused, "
        f"{result.wall_time:.1f} s)"
    )
