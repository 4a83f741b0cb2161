"""The ``selfright`` command line: a thin shell over the library (SPEC 9).

Every computing command takes ``--json`` and then prints one JSON document and nothing else on
stdout. Bad input prints ``error: <one line>`` on stderr and exits with code 2.
"""

from __future__ import annotations

import json
import math
import sys
from pathlib import Path
from typing import Annotated, Any

import numpy as np
import typer
from typer.core import TyperGroup

from selfright import presets as preset_registry
from selfright.atomic import write_atomic
from selfright.errors import InputError
from selfright.geometry.morphology import Morphology, to_toml_dict
from selfright.geometry.shape import N_ARC
from selfright.trials.spec import VARIATION_TOML_KEYS

# Typer carries its own copy of click; its usage errors (bad value, unknown option) derive
# from the base class of the public ``typer.BadParameter``.
_UsageError = typer.BadParameter.__mro__[1]


class _Group(TyperGroup):
    """Turns bad input into a one-line message and exit code 2 (SPEC 9).

    Both the library's :class:`InputError` and click's own usage errors of a subcommand (a
    non-numeric value for a numeric flag, a missing option) are reported as
    ``error: <message>``, without click's multi-line usage text.
    """

    def invoke(self, ctx: Any) -> Any:
        try:
            return super().invoke(ctx)
        except InputError as exc:
            typer.echo(f"error: {exc}", err=True)
            ctx.exit(2)
        except _UsageError as exc:
            if exc.ctx is None or exc.ctx is ctx:
                raise  # errors of the top-level command keep the usage text
            typer.echo(f"error: {' '.join(exc.format_message().split())}", err=True)
            ctx.exit(2)


app = typer.Typer(
    cls=_Group,
    help="Mechanics of ground self-righting with wings (planar statics, falling, landscapes, "
    "MuJoCo experiments).",
    no_args_is_help=True,
    pretty_exceptions_enable=False,
    add_completion=False,
)

JsonFlag = Annotated[bool, typer.Option("--json", help="Print one JSON document on stdout.")]
PresetOpt = Annotated[
    str | None,
    typer.Option("--preset", help=f"Preset name: {', '.join(preset_registry.PRESETS)}."),
]
MorphologyOpt = Annotated[
    Path | None,
    typer.Option("--morphology", help="Morphology file (TOML, units in the key names)."),
]


def _jsonable(obj: Any) -> Any:
    if isinstance(obj, dict):
        return {str(k): _jsonable(v) for k, v in obj.items()}
    if isinstance(obj, (list, tuple)):
        return [_jsonable(v) for v in obj]
    if isinstance(obj, np.ndarray):
        return _jsonable(obj.tolist())
    if isinstance(obj, (np.floating, float)):
        x = float(obj)
        return x if math.isfinite(x) else None
    if isinstance(obj, np.integer):
        return int(obj)
    if isinstance(obj, np.bool_):
        return bool(obj)
    return obj


def emit_json(obj: Any) -> None:
    """Print ``obj`` as one JSON document (non-finite numbers become null)."""
    sys.stdout.write(json.dumps(_jsonable(obj), indent=2, allow_nan=False) + "\n")


def load_preset(
    preset: str | None, morphology: Path | None, default: str | None = None
) -> preset_registry.Preset:
    """The preset named by ``--preset``, or the file ``--morphology`` (a morphology or preset
    file; without a ``[variation]`` table it gets the assumed starting values, docs/presets.md)."""
    if preset is not None and morphology is not None:
        raise InputError("give either --preset or --morphology, not both")
    if morphology is not None:
        return preset_registry.read(morphology)
    name = preset if preset is not None else default
    if name is None:
        raise InputError(
            f"--preset or --morphology is required; presets: {', '.join(preset_registry.PRESETS)}"
        )
    return preset_registry.load(name)


def load_morphology(
    preset: str | None, morphology: Path | None, default: str | None = None
) -> Morphology:
    """The morphology named by ``--preset`` or read from ``--morphology`` (SPEC 9)."""
    return load_preset(preset, morphology, default).morphology


def warn_mujoco_release(p: preset_registry.Preset) -> None:
    """Say once on stderr if ``p`` was calibrated with another MuJoCo release than this one."""
    message = preset_registry.mujoco_mismatch(p)
    if message is not None:
        typer.echo(f"warning: {message}", err=True)


@app.command()
def presets(
    json_out: JsonFlag = False,
    export: Annotated[
        str | None,
        typer.Option(
            "--export",
            help="Write this preset's file (TOML: morphology, variation, provenance), "
            "which --morphology reads.",
        ),
    ] = None,
    output: Annotated[
        Path | None, typer.Option("-o", "--output", help="File for --export (default: stdout).")
    ] = None,
) -> None:
    """List the presets with all their parameters and their provenance (SPEC 2)."""
    if export is not None:
        text = preset_registry.preset_text(export)
        if output is None:
            sys.stdout.write(text)
        else:
            write_atomic(output, text)
        return
    rows = {}
    for name in preset_registry.PRESETS:
        m = preset_registry.get(name)
        src = preset_registry.provenance(name)
        rows[name] = {
            key: {"value": value, "source": src.get(_field_of(key), "derived")}
            for key, value in to_toml_dict(m).items()
            if key != "name"
        }
        rows[name]["m_body_kg"] = {"value": m.m_body, "source": "derived"}
        rows[name]["m_wing_kg"] = {"value": m.m_wing, "source": "derived"}
        p = preset_registry.load(name)
        for field, key in VARIATION_TOML_KEYS.items():
            rows[name][f"variation.{key}"] = {
                "value": getattr(p.variation, field),
                "source": p.variation_provenance[field],
            }
    if json_out:
        emit_json(rows)
        return
    from rich.console import Console
    from rich.table import Table

    table = Table(title="selfright presets (SI; angles in deg)")
    table.add_column("parameter")
    for name in rows:
        table.add_column(name)
    keys = list(dict.fromkeys(k for r in rows.values() for k in r))
    for key in keys:
        cells = []
        for r in rows.values():
            if key in r:
                v = r[key]["value"]
                text = ", ".join(f"{x:.4g}" for x in v) if isinstance(v, list) else f"{v:.4g}"
                cells.append(f"{text} ({r[key]['source']})")
            else:
                cells.append("-")
        table.add_row(key, *cells)
    Console().print(table)


def _field_of(toml_key: str) -> str:
    from selfright.geometry.morphology import _TOML_KEYS

    for name, (key, _) in _TOML_KEYS.items():
        if key == toml_key:
            return name
    return toml_key


@app.command()
def reproduce(
    quick: Annotated[
        bool, typer.Option("--quick", help="Reduced run for CI (about a minute).")
    ] = False,
    out: Annotated[Path, typer.Option("--out", help="Output folder.")] = Path("selfright-report"),
    json_out: JsonFlag = False,
) -> None:
    """Regenerate every figure and the report with its headline numbers (SPEC 9)."""
    from selfright.report.reproduce import reproduce as run_reproduce

    result = run_reproduce(out, quick=quick, progress=not json_out)
    if json_out:
        emit_json(result)
    else:
        typer.echo(f"wrote {out / 'report.md'} and {out / 'report.html'}")


def _grid_flag(flag: str, text: str, hi: float | None, unit: str) -> tuple[float, ...]:
    """A comma-separated grid flag in degrees, checked, as a tuple of radians (SPEC 9)."""
    from selfright.experiments.protocols import DEG, check_grid

    try:
        values = [float(v) for v in text.split(",")] if text.strip() else []
    except ValueError:
        raise InputError(
            f"{flag} must be comma-separated numbers in {unit}, got {text!r}"
        ) from None
    return tuple(x * DEG for x in check_grid(flag, values, 0.0, hi, unit))


@app.command()
def sweep(
    experiment: Annotated[str, typer.Argument(help="Experiment: symmetric or asymmetric.")],
    out: Annotated[
        Path, typer.Option("--out", help="Sweep folder; a folder holding this sweep is resumed.")
    ],
    preset: PresetOpt = None,
    morphology: MorphologyOpt = None,
    trials: Annotated[
        int | None,
        typer.Option("--trials", help="Trials per cell (default: the protocol's, SPEC 8)."),
    ] = None,
    seed: Annotated[int, typer.Option("--seed", help="Root seed of the trials' seeds.")] = 0,
    workers: Annotated[
        int | None,
        typer.Option("--workers", help="Threads of the local runner (default: the CPU count)."),
    ] = None,
    scheduler: Annotated[
        str | None,
        typer.Option("--scheduler", help="Run on the Dask scheduler at tcp://HOST:PORT."),
    ] = None,
    dask_local: Annotated[
        int | None,
        typer.Option("--dask-local", help="Run on a local Dask cluster of N worker processes."),
    ] = None,
    theta_deg: Annotated[
        str | None,
        typer.Option(
            "--theta-deg",
            help="Wing openings (deg, comma-separated): theta_wing (symmetric) or "
            "theta_L and theta_R (asymmetric). Default: the protocol's grid.",
        ),
    ] = None,
    omega_deg_s: Annotated[
        str | None,
        typer.Option(
            "--omega-deg-s", help="Opening speeds (deg/s, comma-separated), symmetric only."
        ),
    ] = None,
    hold_s: Annotated[
        float | None,
        typer.Option(
            "--hold-s", help="Simulated time after the opening ends, at most (s; default 1.5)."
        ),
    ] = None,
    no_variation: Annotated[
        bool,
        typer.Option(
            "--no-variation",
            help="Zero trial-to-trial variation (default: the preset's own; for --morphology, "
            "the file's [variation] table, else the assumed starting values).",
        ),
    ] = False,
    json_out: JsonFlag = False,
) -> None:
    """Run or resume an experiment sweep into a results folder (SPEC 8)."""
    import os

    from selfright.errors import check_choice, check_positive_int, check_range
    from selfright.experiments import protocols as experiments
    from selfright.experiments import runners
    from selfright.trials.spec import Variation

    check_choice("experiment", experiment, experiments.EXPERIMENTS)
    chosen = load_preset(preset, morphology, default=experiments.DEFAULT_PRESET[experiment])
    m = chosen.morphology
    if trials is not None:
        check_positive_int("--trials", trials, lo=1)
    check_positive_int("--seed", seed, lo=0)
    if hold_s is not None:
        check_range("--hold-s", hold_s, 0.0, 60.0, lo_open=True, unit="s")
    theta_max_deg = math.degrees(m.theta_wing_max)
    options: dict[str, Any] = {"trials_per_cell": trials, "root_seed": seed}
    if hold_s is not None:
        options["hold"] = hold_s
    options["variation"] = Variation.none() if no_variation else chosen.variation
    thetas = (
        None if theta_deg is None else _grid_flag("--theta-deg", theta_deg, theta_max_deg, "deg")
    )
    if experiment == "symmetric":
        options["theta_wing"] = thetas
        options["omega_wing"] = (
            None if omega_deg_s is None else _grid_flag("--omega-deg-s", omega_deg_s, None, "deg/s")
        )
    else:
        if omega_deg_s is not None:
            raise InputError(
                "--omega-deg-s applies to the symmetric experiment only; the "
                "asymmetric protocol opens the larger wing at 125 deg/s"
            )
        options["theta_left"] = options["theta_right"] = thetas
    config = experiments.get(experiment, m, **options)
    if scheduler is not None and dask_local is not None:
        raise InputError("give either --scheduler or --dask-local, not both")
    dask = scheduler is not None or dask_local is not None
    if dask and workers is not None:
        raise InputError(
            "--workers sets the local runner's threads; Dask runs one thread per "
            "worker, so do not give it with --scheduler or --dask-local"
        )
    if dask_local is not None:
        check_positive_int("--dask-local", dask_local, lo=1)
    if dask:
        runner: runners.Runner = runners.DaskRunner(scheduler=scheduler, local_workers=dask_local)
    else:
        n = (os.cpu_count() or 1) if workers is None else workers
        runner = runners.LocalRunner(workers=check_positive_int("--workers", n, lo=1))
    warn_mujoco_release(chosen)
    try:
        result = runners.run_sweep(config, out, runner=runner, progress=not json_out)
    except KeyboardInterrupt:
        typer.echo(
            f"interrupted; finished trials are kept in {out}: run the same command again to resume",
            err=True,
        )
        raise typer.Exit(130) from None
    if json_out:
        doc = result.summary.to_dict()
        doc["run"] = {
            "out": str(result.directory),
            "n_computed": result.n_computed,
            "n_reused": result.n_reused,
            "wall_time_s": result.wall_time,
        }
        emit_json(doc)
    else:
        typer.echo(
            f"wrote {out / 'trials.parquet'} and {out / 'summary.json'} "
            f"({result.n_computed} trials run, {result.n_reused} reused, "
            f"{result.wall_time:.1f} s)"
        )


@app.command()
def analyze(
    markers: Annotated[
        Path,
        typer.Option(
            "--markers", help="DLTdv-style xyzpts.csv: pt1_X,pt1_Y,pt1_Z,... one row per frame."
        ),
    ],
    marker_def: Annotated[
        Path,
        typer.Option(
            "--marker-def", help="Marker definition JSON: each marker's position in the body frame."
        ),
    ],
    fps: Annotated[float, typer.Option("--fps", help="Frame rate of the CSV (frames/s).")],
    t_open_start_s: Annotated[
        float | None,
        typer.Option(
            "--t-open-start-s", help="Start of wing opening (s from the first frame; default 0)."
        ),
    ] = None,
    t_open_end_s: Annotated[
        float | None,
        typer.Option(
            "--t-open-end-s",
            help="End of wing opening (s from the first frame; default: the start).",
        ),
    ] = None,
    omega_window_s: Annotated[
        float,
        typer.Option(
            "--omega-window-s",
            help="Half-width (s) of a least-squares fit for omega_body at "
            "vertical, against marker noise; 0 for finite differences.",
        ),
    ] = 0.0,
    json_out: JsonFlag = False,
) -> None:
    """Analyse a tracked trial: rigid fit of the markers, outcome and metrics (SPEC 7)."""
    from selfright.trials.analysis import analyse
    from selfright.trials.tracking import read_tracking

    tracked = read_tracking(
        markers, marker_def, fps, t_open_start=t_open_start_s, t_open_end=t_open_end_s
    )
    metrics = analyse(tracked.series, omega_window=omega_window_s)
    if json_out:
        emit_json(metrics.to_json())
        return
    unfitted = tracked.unfitted_frames
    rms = tracked.fit.rms_residual[tracked.fit.fitted]
    rows = [
        (key, "-" if value is None else f"{value:.4g}" if isinstance(value, float) else str(value))
        for key, value in metrics.to_json().items()
    ]
    rows.append(
        (
            "frames fitted",
            f"{int(tracked.fit.fitted.sum())} of {len(tracked.fit.fitted)}"
            f" ({len(tracked.interpolated_frames)} interpolated, "
            f"{len(tracked.dropped_frames)} dropped)",
        )
    )
    if unfitted:
        shown = ", ".join(str(f) for f in unfitted[:10]) + (", ..." if len(unfitted) > 10 else "")
        rows.append(("unfitted frames", shown))
    rows.append(
        (
            "RMS residual (mm)",
            f"median {1e3 * float(np.median(rms)):.3g}, max {1e3 * float(np.max(rms)):.3g}",
        )
    )
    width = max(len(k) for k, _ in rows)
    for key, text in rows:
        typer.echo(f"{key:<{width}}  {text}")


def _output_file(flag: str, path: Path | None, suffix: str | None) -> Path | None:
    """Check an output file flag before any work is done, so that bad paths fail early."""
    if path is None:
        return None
    if suffix is not None and path.suffix.lower() != suffix:
        raise InputError(f"{flag} must name a {suffix} file, got {str(path)!r}")
    if not path.parent.is_dir():
        raise InputError(f"{flag}: folder {str(path.parent)!r} does not exist")
    return path


def _staged(path: Path) -> Path:
    return path.with_name(f".{path.stem}.staged{path.suffix}")


def _write_markers(vt: Any, markers_csv: Path) -> None:
    """Write a virtual tracking's CSV and its marker definition beside it, both or neither."""
    from selfright.sim.markers import marker_definition_path, write_virtual_tracking

    final_def = marker_definition_path(markers_csv)
    staged = [(_staged(markers_csv), markers_csv), (_staged(final_def), final_def)]
    try:
        write_virtual_tracking(vt, staged[0][0], staged[1][0])
        for tmp, final in staged:
            tmp.replace(final)
    finally:
        for tmp, _ in staged:
            tmp.unlink(missing_ok=True)


def _write_renders(
    m: Morphology, result: Any, video: Path | None, png: Path | None
) -> tuple[str | None, str | None]:
    """Write ``--video`` and ``--png``, both or neither.

    Returns
    -------
    (str or None, str or None)
        The OpenGL backend used (``gl_backend`` in the JSON) and None; or None and the
        one-line reason why nothing could be rendered (the backends tried, the packages).
    """
    from selfright.sim import render

    staged: list[tuple[Path, Path]] = []
    try:
        if video is not None:
            staged.append((render.write_video(_staged(video), m, result), video))
        if png is not None:
            frame = render.render_frames(m, result, [float(result.series.t[-1])])[0]
            staged.append((render.write_png(_staged(png), frame), png))
        for tmp, final in staged:
            tmp.replace(final)
        staged = []
        return render.gl_backend(), None
    except render.RenderError as exc:
        return None, str(exc)
    finally:
        for tmp, _ in staged:
            tmp.unlink(missing_ok=True)


@app.command()
def simulate(
    preset: PresetOpt = None,
    morphology: MorphologyOpt = None,
    theta_wing_deg: Annotated[
        float | None,
        typer.Option("--theta-wing-deg", help="Symmetric opening of both wings (deg)."),
    ] = None,
    omega_wing_deg_s: Annotated[
        float | None,
        typer.Option(
            "--omega-wing-deg-s",
            help="Average opening speed (deg/s); with --theta-left-deg and "
            "--theta-right-deg, the speed of the larger opening (default 125).",
        ),
    ] = None,
    theta_left_deg: Annotated[
        float | None, typer.Option("--theta-left-deg", help="Asymmetric opening: left wing (deg).")
    ] = None,
    theta_right_deg: Annotated[
        float | None,
        typer.Option("--theta-right-deg", help="Asymmetric opening: right wing (deg)."),
    ] = None,
    seed: Annotated[int, typer.Option("--seed", help="Seed of the trial's variation.")] = 0,
    no_variation: Annotated[
        bool,
        typer.Option(
            "--no-variation",
            help="Zero trial-to-trial variation (default: the preset's own; for --morphology, "
            "the file's [variation] table, else the assumed starting values).",
        ),
    ] = False,
    duration_s: Annotated[
        float,
        typer.Option("--duration-s", help="Simulated time after the opening starts, at most (s)."),
    ] = 3.0,
    video: Annotated[
        Path | None, typer.Option("--video", help="Write an MP4 video of the trial.")
    ] = None,
    png: Annotated[
        Path | None, typer.Option("--png", help="Write a PNG of the final frame.")
    ] = None,
    markers_csv: Annotated[
        Path | None,
        typer.Option(
            "--markers-csv",
            help="Write virtual body markers (xyzpts CSV at 100 frames/s) and "
            "<stem>.markers.json beside it, for `selfright analyze`.",
        ),
    ] = None,
    marker_noise_mm: Annotated[
        float,
        typer.Option("--marker-noise-mm", help="Gaussian noise on each marker coordinate (mm)."),
    ] = 0.0,
    json_out: JsonFlag = False,
) -> None:
    """Simulate one self-righting trial in MuJoCo (SPEC 6); print its metrics (SPEC 7).

    With ``--video`` or ``--png`` the output gains ``gl_backend``, the OpenGL backend used
    (null if none works). Where none works, the metrics and ``--markers-csv`` are still
    written, and the command then exits with code 2 and a one-line error naming the backends
    tried and the packages to install.
    """
    from selfright.errors import check_positive_int, check_range
    from selfright.models import opening
    from selfright.sim.rollout import run_trials
    from selfright.trials.spec import TrialSpec, Variation

    chosen = load_preset(preset, morphology)
    m = chosen.morphology
    max_deg = math.degrees(m.theta_wing_max)
    symmetric = theta_wing_deg is not None
    if symmetric == (theta_left_deg is not None or theta_right_deg is not None):
        raise InputError(
            "give either --theta-wing-deg with --omega-wing-deg-s (symmetric) or "
            "--theta-left-deg with --theta-right-deg (asymmetric)"
        )
    if symmetric:
        if omega_wing_deg_s is None:
            raise InputError("--omega-wing-deg-s is required with --theta-wing-deg")
        th = check_range("--theta-wing-deg", theta_wing_deg, 0.0, max_deg, unit="deg")
        w = check_range(
            "--omega-wing-deg-s", omega_wing_deg_s, 0.0, 5000.0, lo_open=True, unit="deg/s"
        )
        thetas, omegas = (math.radians(th),) * 2, (math.radians(w),) * 2
    else:
        if theta_left_deg is None or theta_right_deg is None:
            raise InputError("--theta-left-deg and --theta-right-deg go together")
        tl = check_range("--theta-left-deg", theta_left_deg, 0.0, max_deg, unit="deg")
        tr = check_range("--theta-right-deg", theta_right_deg, 0.0, max_deg, unit="deg")
        if tl == 0.0 and tr == 0.0:
            raise InputError("--theta-left-deg and --theta-right-deg must not both be 0 deg")
        w = (
            125.0
            if omega_wing_deg_s is None
            else check_range(
                "--omega-wing-deg-s", omega_wing_deg_s, 0.0, 5000.0, lo_open=True, unit="deg/s"
            )
        )
        thetas = (math.radians(tl), math.radians(tr))
        omegas = opening.asymmetric_speeds(*thetas, omega_max=math.radians(w))
    check_positive_int("--seed", seed, lo=0)
    check_range("--duration-s", duration_s, 0.0, 600.0, lo_open=True, unit="s")
    noise = check_range("--marker-noise-mm", marker_noise_mm, 0.0, 100.0, unit="mm") * 1e-3
    video = _output_file("--video", video, ".mp4")
    png = _output_file("--png", png, ".png")
    markers_csv = _output_file("--markers-csv", markers_csv, ".csv")

    spec = TrialSpec(
        thetas[0],
        thetas[1],
        omegas[0],
        omegas[1],
        seed,
        Variation.none() if no_variation else chosen.variation,
        duration_s,
    )
    warn_mujoco_release(chosen)
    result = run_trials(m, [spec])[0]

    # The markers are written first and the rendering last, so that a machine without a
    # working OpenGL backend still gets the metrics and the markers (then exit code 2).
    if markers_csv is not None:
        from selfright.sim.markers import marker_definition_path, virtual_tracking

        vt = virtual_tracking(m, result, noise_std=noise, seed=seed)
        _write_markers(vt, markers_csv)
    doc = result.metrics.to_json()
    render_error = None
    if video is not None or png is not None:
        doc["gl_backend"], render_error = _write_renders(m, result, video, png)
    if json_out:
        emit_json(doc)
    else:
        width = max(len(k) for k in doc)
        for key, value in doc.items():
            text = "-" if value is None else f"{value:.4g}" if isinstance(value, float) else value
            typer.echo(f"{key:<{width}}  {text}")
        written = [] if render_error is not None else [p for p in (video, png) if p is not None]
        if markers_csv is not None:
            written += [markers_csv, marker_definition_path(markers_csv)]
            typer.echo(
                f"analyse the markers with: selfright analyze --markers {markers_csv} "
                f"--marker-def {marker_definition_path(markers_csv)} --fps {vt.fps:g} "
                f"--t-open-start-s {vt.t_open_start:.6g} --t-open-end-s {vt.t_open_end:.6g}"
            )
        for p in written:
            typer.echo(f"wrote {p}")
    if render_error is not None:
        typer.echo(f"error: {render_error}", err=True)
        raise typer.Exit(2)


@app.command("export-mjcf")
def export_mjcf(
    output: Annotated[Path, typer.Option("-o", "--output", help="MJCF file to write (.xml).")],
    preset: PresetOpt = None,
    morphology: MorphologyOpt = None,
) -> None:
    """Write the MuJoCo model of a morphology as one MJCF file, meshes inline (SPEC 6)."""
    from selfright.sim.model import to_mjcf

    m = load_morphology(preset, morphology)
    path = _output_file("-o", output, ".xml")
    assert path is not None
    write_atomic(path, to_mjcf(m))
    typer.echo(f"wrote {path}")


@app.command()
def fall(
    preset: PresetOpt = None,
    morphology: MorphologyOpt = None,
    theta0_deg: Annotated[
        float,
        typer.Option(
            "--theta0-deg",
            help="Initial body angle from vertical toward upright (deg), in [0, 90].",
        ),
    ] = 0.0,
    omega0_rad_s: Annotated[
        float,
        typer.Option(
            "--omega0-rad-s",
            help="Initial pitch rate (rad/s), in [-1000, 1000]; negative turns "
            "back toward vertical.",
        ),
    ] = 1.0,
    method: Annotated[
        str,
        typer.Option(
            "--method",
            help="Integrator: euler (the study's), accurate (adaptive RK with an event) "
            "or exact (quadrature).",
        ),
    ] = "exact",
    dt_s: Annotated[float, typer.Option("--dt-s", help="Euler time step (s), in (0, 0.1].")] = 1e-4,
    t_fall_s: Annotated[
        float | None,
        typer.Option(
            "--t-fall-s",
            help="Solve the inverse instead: the omega0 (>= 0) that gives this "
            "measured t_fall (s), from --theta0-deg.",
        ),
    ] = None,
    json_out: JsonFlag = False,
) -> None:
    """Falling time of the reduced-order falling model, or its inverse (SPEC 4)."""
    from selfright.errors import check_choice, check_range
    from selfright.models import falling

    theta0 = math.radians(check_range("--theta0-deg", theta0_deg, 0.0, 90.0, unit="deg"))
    omega0 = check_range("--omega0-rad-s", omega0_rad_s, -1e3, 1e3, unit="rad/s")
    check_choice("--method", method, falling.METHODS)
    dt = check_range("--dt-s", dt_s, 0.0, 0.1, lo_open=True, unit="s")
    m = load_morphology(preset, morphology)
    model = falling.falling_model(m)
    if t_fall_s is not None:
        t_fall = check_range("--t-fall-s", t_fall_s, 0.0, None, lo_open=True, unit="s")
        w = falling.omega0_for_fall_time(model, t_fall, theta0)
        doc: dict[str, Any] = {
            "morphology": m.name,
            "method": "exact",
            "inverse": True,
            "theta0_deg": theta0_deg,
            "t_fall_s": t_fall,
            "omega0_rad_s": w,
            "k_per_s2": model.k,
        }
    else:
        res = falling.fall_time(model, theta0, omega0, method, dt)
        doc = {
            "morphology": m.name,
            "method": method,
            "theta0_deg": theta0_deg,
            "omega0_rad_s": omega0,
            "t_fall_s": res.t_fall if res.falls else None,
            "falls": res.falls,
            "explanation": res.explanation,
            "k_per_s2": model.k,
            "dt_s": dt if method == "euler" else None,
        }
    if json_out:
        emit_json(doc)
        return
    if doc.get("inverse"):
        typer.echo(
            f"omega0 = {doc['omega0_rad_s']:.6g} rad/s gives t_fall = {t_fall:g} s "
            f"from theta0 = {theta0_deg:g} deg ({m.name})"
        )
    elif doc["falls"]:
        typer.echo(
            f"t_fall = {doc['t_fall_s']:.6g} s ({method}, {m.name}, theta0 = "
            f"{theta0_deg:g} deg, omega0 = {omega0:g} rad/s)"
        )
    else:
        typer.echo(f"never falls: {doc['explanation']}")


@app.command("opening-power")
def opening_power(
    preset: PresetOpt = None,
    morphology: MorphologyOpt = None,
    theta_wing_deg: Annotated[
        float,
        typer.Option(
            "--theta-wing-deg", help="Opening of both wings (deg), in (0, theta_wing_max]."
        ),
    ] = 60.0,
    omega_wing_deg_s: Annotated[
        float,
        typer.Option("--omega-wing-deg-s", help="Commanded (average) opening speed (deg/s), > 0."),
    ] = 125.0,
    json_out: JsonFlag = False,
) -> None:
    """Mechanical power a symmetric opening needs, from inertia and kinematics (SPEC 4)."""
    from selfright.errors import check_range
    from selfright.models import falling

    m = load_morphology(preset, morphology)
    theta = check_range(
        "--theta-wing-deg",
        theta_wing_deg,
        0.0,
        math.degrees(m.theta_wing_max),
        lo_open=True,
        unit="deg",
    )
    omega = check_range(
        "--omega-wing-deg-s", omega_wing_deg_s, 0.0, None, lo_open=True, unit="deg/s"
    )
    p = falling.opening_power(m, math.radians(theta), math.radians(omega))
    doc = {
        "morphology": m.name,
        "theta_wing_deg": theta,
        "omega_wing_deg_s": omega,
        "duration_s": p.duration,
        "t_accel_s": p.t_accel,
        "omega_peak_deg_s": math.degrees(p.omega_peak),
        "kinetic_energy_J": p.kinetic_energy,
        "lift_work_J": p.lift_work,
        "kinetic_power_W": p.kinetic_power,
        "lift_power_W": p.lift_power,
        "mean_power_W": p.mean_power,
        "peak_power_W": p.peak_power,
    }
    if json_out:
        emit_json(doc)
        return
    width = max(len(k) for k in doc)
    for key, value in doc.items():
        typer.echo(
            f"{key:<{width}}  {value:.4g}"
            if isinstance(value, float)
            else f"{key:<{width}}  {value}"
        )


@app.command()
def heading(
    beta_deg: Annotated[
        list[float],
        typer.Option(
            "--beta-deg", help="Heading change (deg), in [0, 360]; repeat the flag for several."
        ),
    ],
    a_cm: Annotated[
        float, typer.Option("--a-cm", help="Fore-aft semi-axis (cm), > 0 (the study's value).")
    ] = 18.0,
    b_cm: Annotated[
        float, typer.Option("--b-cm", help="Lateral semi-axis (cm), > 0 (the study's value).")
    ] = 13.0,
    c_cm: Annotated[
        float, typer.Option("--c-cm", help="Dorso-ventral semi-axis (cm), > 0 (the study's value).")
    ] = 3.0,
    json_out: JsonFlag = False,
) -> None:
    """Barrier dz(beta) of the ellipsoid heading model (SPEC 5a, Fig. 11b)."""
    from selfright.errors import check_range
    from selfright.models import landscape as ls_model

    a, b, c = (
        check_range(flag, v, 0.0, None, lo_open=True, unit="cm") / 100.0
        for flag, v in (("--a-cm", a_cm), ("--b-cm", b_cm), ("--c-cm", c_cm))
    )
    betas = [check_range("--beta-deg", x, 0.0, 360.0, unit="deg") for x in beta_deg]
    res = ls_model.heading_barrier(a, b, c, np.radians(betas))
    rows = [
        {
            "beta_deg": bd,
            "dz_m": float(dz),
            "dz_closed_form_m": float(cf),
            "a_m": a,
            "b_m": b,
            "c_m": c,
        }
        for bd, dz, cf in zip(betas, res.dz, res.dz_closed_form, strict=True)
    ]
    if json_out:
        emit_json(rows[0] if len(rows) == 1 else rows)
        return
    for row in rows:
        typer.echo(
            f"beta = {row['beta_deg']:g} deg: dz = {row['dz_m'] * 100:.4g} cm "
            f"(closed form {row['dz_closed_form_m'] * 100:.4g} cm)"
        )


@app.command()
def landscape(
    preset: PresetOpt = None,
    morphology: MorphologyOpt = None,
    theta_left_deg: Annotated[
        float | None,
        typer.Option(
            "--theta-left-deg", help="Left wing opening (deg), in [0, theta_wing_max]; default 0."
        ),
    ] = None,
    theta_right_deg: Annotated[
        float | None,
        typer.Option(
            "--theta-right-deg", help="Right wing opening (deg), in [0, theta_wing_max]; default 0."
        ),
    ] = None,
    ellipsoid_cm: Annotated[
        tuple[float, float, float] | None,
        typer.Option(
            "--ellipsoid-cm", help="Use an ellipsoid with semi-axes A B C (cm) instead of a robot."
        ),
    ] = None,
    roll_per_pitch: Annotated[
        float | None,
        typer.Option(
            "--roll-per-pitch",
            help="Override the wings' roll/pitch coupling, in [-2, 2] (0: pitch only).",
        ),
    ] = None,
    resolution_deg: Annotated[
        float, typer.Option("--resolution-deg", help="Pitch/roll grid step (deg), dividing 90.")
    ] = 1.0,
    min_depth_mm: Annotated[
        float,
        typer.Option(
            "--min-depth-mm", help="Merge basins shallower than this (mm) into their neighbour."
        ),
    ] = 0.01,
    plot_dir: Annotated[
        Path | None, typer.Option("--plot-dir", help="Write the heat map (PNG) into this folder.")
    ] = None,
    json_out: JsonFlag = False,
) -> None:
    """Pitch-roll potential-energy landscape and its barrier to upright (SPEC 5b)."""
    from selfright.errors import check_range
    from selfright.models import landscape as ls_model
    from selfright.report import figures

    res_deg = check_range("--resolution-deg", resolution_deg, 0.0, 30.0, lo_open=True, unit="deg")
    if abs(90.0 / res_deg - round(90.0 / res_deg)) > 1e-6:
        raise InputError(f"--resolution-deg must divide 90 (e.g. 1, 2, 3, 5), got {res_deg:g}")
    depth = check_range("--min-depth-mm", min_depth_mm, 0.0, None, unit="mm") / 1e3
    if plot_dir is not None and plot_dir.exists() and not plot_dir.is_dir():
        raise InputError(f"--plot-dir must be a folder, got the file {str(plot_dir)!r}")
    if ellipsoid_cm is not None:
        if any(
            x is not None
            for x in (preset, morphology, theta_left_deg, theta_right_deg, roll_per_pitch)
        ):
            raise InputError(
                "give either --ellipsoid-cm or a robot (--preset/--morphology "
                "with --theta-left-deg/--theta-right-deg), not both"
            )
        a, b, c = (
            check_range("--ellipsoid-cm", v, 0.0, None, lo_open=True, unit="cm") / 100.0
            for v in ellipsoid_cm
        )
        shape = ls_model.ellipsoid_shape(a, b, c)
        stem = f"landscape_ellipsoid_{a * 100:g}_{b * 100:g}_{c * 100:g}cm"
        source: dict[str, Any] = {"ellipsoid_semi_axes_m": [a, b, c]}
    else:
        m = load_morphology(preset, morphology)
        if roll_per_pitch is not None:
            m = m.replace(roll_per_pitch=check_range("--roll-per-pitch", roll_per_pitch, -2.0, 2.0))
        limit = math.degrees(m.theta_wing_max)
        tl = check_range("--theta-left-deg", theta_left_deg or 0.0, 0.0, limit, unit="deg")
        tr = check_range("--theta-right-deg", theta_right_deg or 0.0, 0.0, limit, unit="deg")
        shape = ls_model.robot_shape(m, math.radians(tl), math.radians(tr))
        stem = f"landscape_{m.name}_L{tl:g}_R{tr:g}_k{m.roll_per_pitch:g}"
        source = {
            "morphology": m.name,
            "theta_left_deg": tl,
            "theta_right_deg": tr,
            "roll_per_pitch": m.roll_per_pitch,
        }
    ls = ls_model.energy_landscape(shape, math.radians(res_deg), min_depth=depth)
    doc: dict[str, Any] = {
        **source,
        "resolution_deg": res_deg,
        "barrier_m": ls.barrier,
        "barrier_J": ls.barrier_energy,
        "escape_barrier_m": ls.escape_barrier,
        "ray_barrier_m": ls.ray_barrier,
        "start_pitch_deg": math.degrees(ls.start[0]),
        "start_roll_deg": math.degrees(ls.start[1]),
        "start_z_com_m": ls.start[2],
        "saddle_pitch_deg": math.degrees(ls.saddle[0]),
        "saddle_roll_deg": math.degrees(ls.saddle[1]),
        "target_pitch_deg": math.degrees(ls.target[0]),
        "target_roll_deg": math.degrees(ls.target[1]),
        "heading_change_deg": math.degrees(ls.heading_change),
        "path_length": len(ls.path),
        "n_minima": len(ls.minima),
        "min_depth_m": depth,
    }
    if plot_dir is not None:
        doc["plot"] = str(figures.save(figures.landscape_map(ls), plot_dir / f"{stem}.png"))
    if json_out:
        emit_json(doc)
        return
    width = max(len(k) for k in doc)
    for key, value in doc.items():
        text = f"{value:.6g}" if isinstance(value, float) else str(value)
        typer.echo(f"{key:<{width}}  {text}")


def _planar_grid_flags(
    n_arc: int, step_deg: float, dz_limit_deg: float
) -> tuple[int, float, float]:
    """The planar analysis' grid flags, checked: (n_arc, step rad, dz_limit rad)."""
    from selfright.errors import check_positive_int, check_range

    n = check_positive_int("--n-arc", n_arc, lo=3, hi=100_000)
    step = check_range("--step-deg", step_deg, 0.0, 180.0, lo_open=True, unit="deg")
    limit = check_range("--dz-limit-deg", dz_limit_deg, 0.0, 180.0, unit="deg")
    return n, math.radians(step), math.radians(limit)


def _plot_folder(plot_dir: Path | None) -> None:
    if plot_dir is not None and plot_dir.exists() and not plot_dir.is_dir():
        raise InputError(f"--plot-dir must be a folder, got the file {str(plot_dir)!r}")


def _file_stem(name: str) -> str:
    import re

    return re.sub(r"[^A-Za-z0-9._-]+", "_", name).strip("._") or "morphology"


_N_ARC_HELP = "Samples of the wing's elliptical arc, >= 3."
_STEP_HELP = "Wing-angle step (deg), in (0, 180]; the analysis runs from 0 to 180 deg."
_DZ_LIMIT_HELP = "dz_min is the minimum of dz over 0 to this wing angle (deg), in [0, 180]."


@app.command()
def statics(
    preset: PresetOpt = None,
    morphology: MorphologyOpt = None,
    eps: Annotated[
        float | None, typer.Option("--eps", help="Override the shell height / L, in (0, 2].")
    ] = None,
    mu: Annotated[
        float | None, typer.Option("--mu", help="Override the wing mass ratio, in [0, 1).")
    ] = None,
    n_arc: Annotated[int, typer.Option("--n-arc", help=_N_ARC_HELP)] = N_ARC,
    step_deg: Annotated[float, typer.Option("--step-deg", help=_STEP_HELP)] = 0.25,
    dz_limit_deg: Annotated[float, typer.Option("--dz-limit-deg", help=_DZ_LIMIT_HELP)] = 75.0,
    plot_dir: Annotated[
        Path | None,
        typer.Option(
            "--plot-dir",
            help="Write the side views, the stable-state map (Fig. 8f) and the "
            "CoM-height curves (Fig. 8g) as PNG into this folder.",
        ),
    ] = None,
    json_out: JsonFlag = False,
) -> None:
    """Planar quasi-static analysis: theta_req, dz_min and dz_shell (SPEC 3)."""
    from selfright.errors import check_range
    from selfright.models import planar
    from selfright.report import figures

    m = load_morphology(preset, morphology)
    n, step, limit = _planar_grid_flags(n_arc, step_deg, dz_limit_deg)
    _plot_folder(plot_dir)
    changes: dict[str, float] = {}
    if eps is not None:
        changes["eps"] = check_range("--eps", eps, 0.0, 2.0, lo_open=True)
    if mu is not None:
        changes["mu"] = check_range("--mu", mu, 0.0, 1.0, hi_open=True)
    m = m.replace(**changes) if changes else m
    res = planar.analyse(m, n_arc=n, step=step, dz_limit=limit)
    doc = {
        "preset": m.name,
        "eps": m.eps,
        "mu": m.mu,
        "theta_req_deg": (
            None
            if res.theta_req is None  # grid angles: drop rounding noise
            else round(math.degrees(res.theta_req), 9)
        ),
        "dz_min_m": res.dz_min,
        "dz_shell_m": res.dz_shell,
        "dz_min_over_L": res.dz_min_over_L,
        "dz_shell_over_L": res.dz_shell_over_L,
    }
    if plot_dir is not None:
        angles = [0.0, 30.0, 60.0, 90.0]
        if res.theta_req is not None:
            angles.append(round(math.degrees(res.theta_req), 2))
        stem = _file_stem(m.name)
        figs = {
            f"{stem}_side_view.png": figures.side_view(
                planar.side_views(m, np.radians(angles), n_arc=n), title=m.name
            ),
            f"{stem}_stable_states.png": figures.stable_state_map(res),
            f"{stem}_com_heights.png": figures.com_height_curves(res),
        }
        for fname, fig in figs.items():
            figures.save(fig, plot_dir / fname)
    if json_out:
        emit_json(doc)
        return
    tr = doc["theta_req_deg"]
    typer.echo(f"{m.name}: eps = {m.eps:g}, mu = {m.mu:g}")
    typer.echo("  theta_req = " + ("never (up to 180 deg)" if tr is None else f"{tr:.2f} deg"))
    typer.echo(
        f"  dz_min    = {res.dz_min * 100:.4g} cm ({res.dz_min_over_L:.4g} L), "
        f"0 to {dz_limit_deg:g} deg"
    )
    typer.echo(f"  dz_shell  = {res.dz_shell * 100:.4g} cm ({res.dz_shell_over_L:.4g} L)")


@app.command("statics-sweep")
def statics_sweep(
    preset: PresetOpt = None,
    morphology: MorphologyOpt = None,
    eps_min: Annotated[float, typer.Option("--eps-min", help="Smallest eps, in (0, 2].")] = 0.02,
    eps_max: Annotated[float, typer.Option("--eps-max", help="Largest eps, in (0, 2].")] = 0.30,
    eps_step: Annotated[float, typer.Option("--eps-step", help="eps step, > 0.")] = 0.01,
    mu: Annotated[
        str, typer.Option("--mu", help="Comma-separated wing mass ratios, each in [0, 1).")
    ] = "0.05,0.1,0.2,0.3,0.4,0.5",
    n_arc: Annotated[int, typer.Option("--n-arc", help=_N_ARC_HELP)] = N_ARC,
    step_deg: Annotated[float, typer.Option("--step-deg", help=_STEP_HELP)] = 0.25,
    dz_limit_deg: Annotated[float, typer.Option("--dz-limit-deg", help=_DZ_LIMIT_HELP)] = 75.0,
    plot_dir: Annotated[
        Path | None,
        typer.Option("--plot-dir", help="Write the sweep figure (Fig. 9) as PNG into this folder."),
    ] = None,
    json_out: JsonFlag = False,
) -> None:
    """theta_req, dz_min and dz_shell over eps and mu (SPEC 3.7, Fig. 9).

    Varies eps and mu of study-planar-robot (or of --preset/--morphology), m_total fixed.
    """
    from selfright.errors import check_range
    from selfright.models import planar
    from selfright.report import figures

    m = load_morphology(preset, morphology, default="study-planar-robot")
    lo = check_range("--eps-min", eps_min, 0.0, 2.0, lo_open=True)
    hi = check_range("--eps-max", eps_max, 0.0, 2.0, lo_open=True)
    if hi < lo:
        raise InputError(f"--eps-max must be >= --eps-min = {lo:g}, got {hi:g}")
    step = check_range("--eps-step", eps_step, 0.0, None, lo_open=True)
    eps_values = planar.eps_grid(lo, hi, step)
    try:
        mu_values = [float(v) for v in mu.split(",")]
    except ValueError:
        raise InputError(f"--mu must be comma-separated numbers in [0, 1), got {mu!r}") from None
    for v in mu_values:
        check_range("--mu", v, 0.0, 1.0, hi_open=True)
    n, wing_step, limit = _planar_grid_flags(n_arc, step_deg, dz_limit_deg)
    _plot_folder(plot_dir)
    sweep = planar.sweep_eps_mu(
        m, eps_values, mu_values, n_arc=n, step=wing_step, dz_limit=limit, progress=not json_out
    )
    rows = [
        {
            "eps": r["eps"],
            "mu": r["mu"],
            "theta_req_deg": (
                None if r["theta_req"] is None else round(math.degrees(r["theta_req"]), 9)
            ),
            "dz_min_m": r["dz_min"],
            "dz_shell_m": r["dz_shell"],
        }
        for r in sweep.rows()
    ]
    if plot_dir is not None:
        marks = {m.name: m}
        if m.name == "study-planar-robot":  # the cockroach is the same normalised shape
            marks["cockroach"] = preset_registry.get("cockroach")
        figures.save(
            figures.morphology_sweep(sweep, marks),
            plot_dir / f"{_file_stem(m.name)}_fig9_sweep.png",
        )
    if json_out:
        emit_json(rows)
        return
    typer.echo(f"{'eps':>6} {'mu':>5} {'theta_req (deg)':>16} {'dz_min/L':>9} {'dz_shell/L':>10}")
    for r in rows:
        tr = "never" if r["theta_req_deg"] is None else f"{r['theta_req_deg']:.2f}"
        typer.echo(
            f"{r['eps']:6.3g} {r['mu']:5.3g} {tr:>16} {r['dz_min_m'] / m.L:9.4f} "
            f"{r['dz_shell_m'] / m.L:10.4f}"
        )


@app.command()
def calibrate(
    budget: Annotated[
        int | None,
        typer.Option(
            "--budget",
            help="Evaluations of the symmetric protocol, the starting point included "
            "(default 192; 4 with --quick).",
        ),
    ] = None,
    seed: Annotated[
        int, typer.Option("--seed", help="Seed of the designs and the fit's trials.")
    ] = 0,
    trials: Annotated[
        int | None,
        typer.Option(
            "--trials", help="Trials per cell of each evaluation (default 2; 1 with --quick)."
        ),
    ] = None,
    out: Annotated[
        Path,
        typer.Option(
            "--out",
            help="Folder for calibration.json and the fitted preset file <preset>.toml "
            "(created if needed).",
        ),
    ] = Path("."),
    out_preset: Annotated[
        Path | None,
        typer.Option(
            "--out-preset",
            help="Write the fitted preset file (TOML, docs/presets.md) here instead "
            "(default: <out>/<preset>.toml).",
        ),
    ] = None,
    workers: Annotated[
        int | None,
        typer.Option("--workers", help="Threads of the batched rollout (default: the CPU count)."),
    ] = None,
    quick: Annotated[
        bool,
        typer.Option(
            "--quick", help="A reduced run (3 x 2 grid, 4 evaluations) that tests the pipeline."
        ),
    ] = False,
    json_out: JsonFlag = False,
) -> None:
    """Fit robot-83g's unknown parameters to the physical robot's observations (SPEC 8)."""
    import os

    from selfright.calibration import calibrate as calibration
    from selfright.errors import check_positive_int

    settings: dict[str, Any] = (
        dict(calibration.QUICK)
        if quick
        else {"budget": calibration.DEFAULT_BUDGET, "trials_per_cell": calibration.FIT_TRIALS}
    )
    if budget is not None:
        settings["budget"] = check_positive_int("--budget", budget, lo=1)
    if trials is not None:
        settings["trials_per_cell"] = check_positive_int("--trials", trials, lo=1)
    check_positive_int("--seed", seed, lo=0)
    n = (os.cpu_count() or 1) if workers is None else workers
    n = check_positive_int("--workers", n, lo=1, hi=256)
    if out.exists() and not out.is_dir():
        raise InputError(f"--out must be a folder, but {out} is an existing file")
    preset_file = _output_file("--out-preset", out_preset, ".toml")
    preset_file = out / f"{calibration.PRESET}.toml" if preset_file is None else preset_file
    result = calibration.calibrate(seed=seed, n_threads=n, progress=not json_out, **settings)
    doc = result.to_dict()
    out.mkdir(parents=True, exist_ok=True)
    text = json.dumps(_jsonable(doc), indent=2, allow_nan=False) + "\n"
    write_atomic(out / "calibration.json", text)
    header = [
        f"{result.morphology.name} as fitted by `selfright calibrate` (seed {seed}); "
        "calibration.json has the observations and the design."
    ]
    preset_registry.write(result.to_preset(), preset_file, header=header)
    if json_out:
        sys.stdout.write(text)
        return
    checks = (result.check or result.fit).observations()
    typer.echo(calibration.format_table(checks))
    typer.echo(
        f"criterion {result.criterion:.4g} (misfit {result.fit.misfit:.4g}; at the "
        f"start {result.start.misfit:.4g}); wrote {out / 'calibration.json'} and "
        f"{preset_file} ({result.wall_time:.1f} s)"
    )


def main() -> None:
    """Entry point of the ``selfright`` command."""
    app()
