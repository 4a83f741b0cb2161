"""``selfright simulate`` and ``selfright export-mjcf``: one MuJoCo trial, or the model itself."""

from __future__ import annotations

import math
from pathlib import Path
from typing import TYPE_CHECKING, Annotated, Any

import typer

from selfright.cli.options import (
    GroundFileOpt,
    GroundFrictionOpt,
    GroundStiffnessOpt,
    JsonFlag,
    MorphologyOpt,
    NoVariationOpt,
    PresetOpt,
    RobotAssemblyOpt,
    ScheduleOpt,
    SlopeDegOpt,
    SlopeDirDegOpt,
    VariationOpt,
    chosen_ground,
    chosen_variation,
    load_morphology,
    load_preset,
    load_schedule,
    output_file,
    require_extra,
    warn_mujoco_release,
    writing_outputs,
)
from selfright.cli.output import echo_rows, emit_json
from selfright.errors import InputError, check_finite_result, check_positive_int, check_range

if TYPE_CHECKING:
    from selfright.geometry.morphology import Morphology
    from selfright.sim.markers import VirtualTracking
    from selfright.sim.model import SimOptions
    from selfright.sim.robot import Robot
    from selfright.sim.trial import TrialResult, TrialSpec
    from selfright.trials.spec import Variation

_ThetaWingOpt = Annotated[
    float | None,
    typer.Option(
        "--theta-wing-deg",
        help="Symmetric opening of both wings (deg); needs --omega-wing-deg-s.",
    ),
]
_OmegaWingOpt = Annotated[
    float | None,
    typer.Option(
        "--omega-wing-deg-s",
        help="Average opening speed (deg/s), in (0, 5000]: required with --theta-wing-deg; "
        "with --theta-left-deg and --theta-right-deg, the speed of the larger opening, "
        "125 if not given.",
    ),
]
_ThetaLeftOpt = Annotated[
    float | None, typer.Option("--theta-left-deg", help="Asymmetric opening: left wing (deg).")
]
_ThetaRightOpt = Annotated[
    float | None,
    typer.Option("--theta-right-deg", help="Asymmetric opening: right wing (deg)."),
]
_SeedOpt = Annotated[int, typer.Option("--seed", help="Seed of the trial's variation.")]
_DurationOpt = Annotated[
    float,
    typer.Option("--duration-s", help="Simulated time after the opening starts, at most (s)."),
]
_VideoOpt = Annotated[Path | None, typer.Option("--video", help="Write an MP4 video of the trial.")]
_PngOpt = Annotated[Path | None, typer.Option("--png", help="Write a PNG of the final frame.")]
_MarkersCsvOpt = Annotated[
    Path | None,
    typer.Option(
        "--markers-csv",
        help="Write virtual body markers (xyzpts CSV at 100 frames/s) and "
        "<stem>.markers.json beside it, for `selfright analyze`.",
    ),
]
_MarkerNoiseOpt = Annotated[
    float,
    typer.Option("--marker-noise-mm", help="Gaussian noise on each marker coordinate (mm)."),
]
_MjcfOutputOpt = Annotated[Path, typer.Option("-o", "--output", help="MJCF file to write (.xml).")]


def simulate(
    *,
    preset: PresetOpt = None,
    morphology: MorphologyOpt = None,
    theta_wing_deg: _ThetaWingOpt = None,
    omega_wing_deg_s: _OmegaWingOpt = None,
    theta_left_deg: _ThetaLeftOpt = None,
    theta_right_deg: _ThetaRightOpt = None,
    seed: _SeedOpt = 0,
    no_variation: NoVariationOpt = False,
    variation: VariationOpt = None,
    duration_s: _DurationOpt = 3.0,
    video: _VideoOpt = None,
    png: _PngOpt = None,
    markers_csv: _MarkersCsvOpt = None,
    marker_noise_mm: _MarkerNoiseOpt = 0.0,
    json_out: JsonFlag = False,
    assembly: RobotAssemblyOpt = None,
    schedule: ScheduleOpt = None,
    ground: GroundFileOpt = None,
    slope_deg: SlopeDegOpt = None,
    slope_dir_deg: SlopeDirDegOpt = None,
    ground_stiffness_n_per_m: GroundStiffnessOpt = None,
    ground_friction: GroundFrictionOpt = None,
) -> None:
    """Simulate one self-righting trial in MuJoCo; print its metrics.

    `--ground` and its flags set the ground (docs/terrain.md); renderings show it level.

    With `--video` or `--png` the output gains `gl_backend`, the OpenGL backend used (null
    if none works). Where none works, the metrics and `--markers-csv` are still written,
    and the command then exits with code 2 and a one-line error naming the backends tried
    and the packages to install. Without the `video` extra, `--video` and `--png` fail at
    once, before the trial runs.
    """
    _check_render_extra(video, png)
    from selfright.sim.model import options_on
    from selfright.sim.rollout import run_trials

    flags = (theta_wing_deg, omega_wing_deg_s, theta_left_deg, theta_right_deg)
    if schedule is not None and any(f is not None for f in flags):
        raise InputError("--schedule goes without the opening flags (--theta-*, --omega-*)")
    terrain = {"slope_deg": slope_deg, "slope_dir_deg": slope_dir_deg}
    terrain |= {"stiffness_n_per_m": ground_stiffness_n_per_m, "friction": ground_friction}
    options = options_on(chosen_ground(ground, **terrain))
    if assembly is not None:
        others = (preset, morphology, markers_csv)
        trial = (seed, no_variation, variation, duration_s, json_out)
        return _simulate_assembly(
            assembly, others, flags, trial, schedule, options, renders=(video, png)
        )
    chosen = load_preset(preset, morphology)
    m = chosen.morphology
    if schedule is None:
        thetas, omegas = _opening(m.theta_wing_max, *flags)
    _check_trial_flags(seed, duration_s)
    noise = check_range("--marker-noise-mm", marker_noise_mm, 0.0, 100.0, unit="mm") * 1e-3
    video = output_file("--video", video, ".mp4")
    png = output_file("--png", png, ".png")
    markers_csv = output_file("--markers-csv", markers_csv, ".csv")
    if markers_csv is not None:
        from selfright.sim.markers import marker_definition_path

        output_file("--markers-csv", marker_definition_path(markers_csv), None)
    var = chosen_variation(chosen, no_variation, variation)
    opening = None if schedule is not None else (*thetas, *omegas)
    spec = _trial_spec(opening, schedule, seed, var, duration_s)
    warn_mujoco_release(chosen)
    result = run_trials(m, [spec], options=options)[0]
    for key, value in result.metrics.to_json().items():
        check_finite_result(key, value)
    _write_outputs(
        m, result, markers=(markers_csv, noise, seed), renders=(video, png), json_out=json_out
    )


def _write_outputs(
    m: Morphology,
    result: TrialResult,
    *,
    markers: tuple[Path | None, float, int],
    renders: tuple[Path | None, Path | None],
    json_out: bool,
) -> None:
    """The trial's markers (CSV, noise in m, seed), renderings (video, PNG) and metrics.

    The markers are written first and the rendering last, so that a machine without a
    working OpenGL backend still gets the metrics and the markers (then exit code 2).
    """
    markers_csv, noise, seed = markers
    video, png = renders
    vt = None
    if markers_csv is not None:
        from selfright.sim.markers import virtual_tracking

        vt = virtual_tracking(m, result, noise_std=noise, seed=seed)
        _write_markers(vt, markers_csv)
    doc = result.metrics.to_json()
    render_error = None
    if video is not None or png is not None:
        doc["gl_backend"], render_error = _write_renders(m, result, video, png)
    if json_out:
        emit_json(doc)
    else:
        written = [] if render_error is not None else [p for p in (video, png) if p is not None]
        _print_trial(doc, written, markers_csv, vt)
    if render_error is not None:
        typer.echo(f"error: {render_error}", err=True)
        raise typer.Exit(2)


def export_mjcf(
    output: _MjcfOutputOpt,
    preset: PresetOpt = None,
    morphology: MorphologyOpt = None,
    assembly: RobotAssemblyOpt = None,
) -> None:
    """Write the MuJoCo model of a morphology or an assembly as one MJCF file, meshes inline."""
    from selfright.sim.model import to_mjcf

    robot: Morphology | Robot
    if assembly is not None:
        from selfright.cli.options import input_file
        from selfright.geometry.assembly import load_assembly
        from selfright.sim.robot_assembly import robot_of_assembly

        for flag, value in (("--preset", preset), ("--morphology", morphology)):
            if value is not None:
                raise InputError(f"--assembly does not go with {flag}")
        input_file("--assembly", assembly)
        robot = robot_of_assembly(load_assembly(assembly))
    else:
        robot = load_morphology(preset, morphology)
    path = output_file("-o", output, ".xml")
    assert path is not None
    text = to_mjcf(robot)
    with writing_outputs([("-o", path)]) as (tmp,):
        tmp.write_text(text)
    typer.echo(f"wrote {path}")


def _simulate_assembly(
    path: Path,
    others: tuple[object, ...],
    opening_flags: tuple[float | None, ...],
    trial: tuple[int, bool, list[str] | None, float, bool],
    schedule: Path | None,
    options: SimOptions,
    *,
    renders: tuple[Path | None, Path | None] = (None, None),
) -> None:
    """``simulate --assembly``: one trial of an assembly's robot (docs/robots.md).

    ``others`` are the flags that do not go with it; ``trial`` is (seed, no_variation,
    variation, duration_s, json_out); ``schedule`` replaces the opening flags; ``options``
    carry the ground; ``renders`` are ``--video`` and ``--png``, rendered by
    :mod:`selfright.sim.render_robot`.
    """
    from selfright.cli.options import input_file
    from selfright.presets import ASSUMED_VARIATION
    from selfright.sim.robot_mjcf import load_robot
    from selfright.sim.rollout import run_trials
    from selfright.trials.spec import variation_from_toml_dict

    seed, no_variation, variation, duration_s, json_out = trial
    flags = ("--preset", "--morphology", "--markers-csv")
    for flag, value in zip(flags, others, strict=True):
        if value is not None:
            raise InputError(f"--assembly does not go with {flag}")
    input_file("--assembly", path)
    video = output_file("--video", renders[0], ".mp4")
    png = output_file("--png", renders[1], ".png")
    robot, own_variation = load_robot(path)
    _check_trial_flags(seed, duration_s)
    own = variation_from_toml_dict(own_variation or {}, ASSUMED_VARIATION, source=str(path))
    var = chosen_variation(own, no_variation, variation)
    opening = None if schedule is not None else _assembly_opening(robot, opening_flags)
    spec = _trial_spec(opening, schedule, seed, var, duration_s)
    result = run_trials(robot, [spec], options=options)[0]
    for key, value in result.metrics.to_json().items():
        check_finite_result(key, value)
    doc = result.metrics.to_json()
    render_error = None
    if video is not None or png is not None:
        doc["gl_backend"], render_error = _write_renders(robot, result, video, png)
    if json_out:
        emit_json(doc)
    else:
        written = [] if render_error is not None else [p for p in (video, png) if p is not None]
        _print_trial(doc, written, None, None)
    if render_error is not None:
        typer.echo(f"error: {render_error}", err=True)
        raise typer.Exit(2)


def _trial_spec(
    opening: tuple[float, ...] | None,
    schedule: Path | None,
    seed: int,
    variation: Variation,
    duration_s: float,
) -> TrialSpec:
    """The trial of the opening (theta_L, theta_R, omega_L, omega_R) or of ``--schedule``."""
    from selfright.sim.trial import TrialSpec

    if opening is None:
        assert schedule is not None
        return TrialSpec.scheduled(load_schedule(schedule), seed, variation, duration_s)
    theta_left, theta_right, omega_left, omega_right = opening
    return TrialSpec(theta_left, theta_right, omega_left, omega_right, seed, variation, duration_s)


def _check_trial_flags(seed: int, duration_s: float) -> None:
    """``--seed`` and ``--duration-s``, checked."""
    check_positive_int("--seed", seed, lo=0)
    check_range("--duration-s", duration_s, 0.0, 600.0, lo_open=True, unit="s")


def _assembly_opening(robot: Robot, opening_flags: tuple[float | None, ...]) -> tuple[float, ...]:
    """The opening flags of ``simulate --assembly``, checked against the robot's openings:
    (theta_L, theta_R, omega_L, omega_R) in rad and rad/s."""
    thetas, omegas = _opening(robot.opening_range(0)[1], *opening_flags)
    if robot.opening_range(1)[1] < thetas[1]:
        check_range(
            "--theta-right-deg",
            math.degrees(thetas[1]),
            0.0,
            math.degrees(robot.opening_range(1)[1]),
            unit="deg",
        )
    return (*thetas, *omegas)


def _opening(
    theta_max: float,
    theta_wing_deg: float | None,
    omega_wing_deg_s: float | None,
    theta_left_deg: float | None,
    theta_right_deg: float | None,
) -> tuple[tuple[float, float], tuple[float, float]]:
    """The opening flags, checked against the largest opening ``theta_max`` (rad):
    ((theta_L, theta_R) rad, (omega_L, omega_R) rad/s)."""
    from selfright.models import opening

    max_deg = math.degrees(theta_max)
    if (theta_wing_deg is not None) == (theta_left_deg is not None or theta_right_deg is not None):
        raise InputError(
            "give either --theta-wing-deg with --omega-wing-deg-s (symmetric) or "
            "--theta-left-deg with --theta-right-deg (asymmetric)"
        )
    if theta_wing_deg is not None:
        if omega_wing_deg_s is None:
            raise InputError("--omega-wing-deg-s is required with --theta-wing-deg")
        th = check_range("--theta-wing-deg", theta_wing_deg, 0.0, max_deg, unit="deg")
        w = _omega_flag(omega_wing_deg_s)
        return (math.radians(th),) * 2, (math.radians(w),) * 2
    if theta_left_deg is None or theta_right_deg is None:
        raise InputError("--theta-left-deg and --theta-right-deg go together")
    tl = check_range("--theta-left-deg", theta_left_deg, 0.0, max_deg, unit="deg")
    tr = check_range("--theta-right-deg", theta_right_deg, 0.0, max_deg, unit="deg")
    if tl == 0.0 and tr == 0.0:
        raise InputError("--theta-left-deg and --theta-right-deg must not both be 0 deg")
    w = 125.0 if omega_wing_deg_s is None else _omega_flag(omega_wing_deg_s)
    thetas = (math.radians(tl), math.radians(tr))
    return thetas, opening.asymmetric_speeds(*thetas, omega_max=math.radians(w))


def _omega_flag(omega_wing_deg_s: float) -> float:
    """``--omega-wing-deg-s``, checked (deg/s)."""
    return check_range(
        "--omega-wing-deg-s", omega_wing_deg_s, 0.0, 5000.0, lo_open=True, unit="deg/s"
    )


def _write_markers(vt: VirtualTracking, markers_csv: Path) -> None:
    """Write a virtual tracking's CSV and its marker definition beside it, both or neither."""
    from selfright.sim.markers import marker_definition_path, write_virtual_tracking

    outputs = [
        ("--markers-csv", markers_csv),
        ("--markers-csv", marker_definition_path(markers_csv)),
    ]
    with writing_outputs(outputs) as (csv_tmp, definition_tmp):
        write_virtual_tracking(vt, csv_tmp, definition_tmp)


def _check_render_extra(video: Path | None, png: Path | None) -> None:
    """``--video`` needs imageio and its FFmpeg encoder, ``--png`` imageio (the ``video``
    extra): fail at once, before the trial runs, if they are missing."""
    if video is not None:
        require_extra("video", "video output needs")
    if png is not None:
        require_extra("video", "PNG frames need", ["imageio"])


def _write_renders(
    m: Morphology | Robot, result: TrialResult, video: Path | None, png: Path | None
) -> tuple[str | None, str | None]:
    """Write ``--video`` and ``--png``, both or neither; a robot that is not a morphology (an
    assembly's) is rendered by :mod:`selfright.sim.render_robot`.

    Returns
    -------
    (str or None, str or None)
        The OpenGL backend used (``gl_backend`` in the JSON) and None; or None and the
        one-line reason why nothing could be rendered (the backends tried, the packages).
    """
    from selfright.geometry.morphology import Morphology
    from selfright.sim import render

    outputs = [(flag, p) for flag, p in (("--video", video), ("--png", png)) if p is not None]
    try:
        with writing_outputs(outputs) as tmps:
            if video is not None:
                render.write_video(tmps[0], m, result)
            if png is not None:
                last = [float(result.series.t[-1])]
                if isinstance(m, Morphology):
                    frame = render.render_frames(m, result, times=last)[0]
                else:
                    from selfright.sim.render_robot import render_robot_frames

                    frame = render_robot_frames(
                        m, result, last, width=render.WIDTH, height=render.HEIGHT
                    )[0]
                render.write_png(tmps[-1], frame)
        return render.gl_backend(), None
    except render.RenderError as exc:
        return None, str(exc)


def _print_trial(
    doc: dict[str, Any], written: list[Path], markers_csv: Path | None, vt: VirtualTracking | None
) -> None:
    """The metrics as ``key  value`` lines, how to analyse the markers, and the files written."""
    from selfright.sim.markers import marker_definition_path

    echo_rows(
        (key, "-" if value is None else f"{value:.4g}" if isinstance(value, float) else str(value))
        for key, value in doc.items()
    )
    if markers_csv is not None and vt is not None:
        written = [*written, markers_csv, marker_definition_path(markers_csv)]
        typer.echo(
            f"analyse the markers with: selfright analyze --markers {markers_csv} "
            f"--marker-def {marker_definition_path(markers_csv)} --fps {vt.fps:g} "
            f"--t-open-start-s {vt.t_open_start:.6g} --t-open-end-s {vt.t_open_end:.6g}"
        )
    for p in written:
        typer.echo(f"wrote {p}")
