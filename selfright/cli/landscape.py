"""``selfright heading`` and ``selfright landscape``: barriers of the 3D energy landscape."""

from __future__ import annotations

import math
from pathlib import Path
from typing import TYPE_CHECKING, Annotated, Any

import typer

from selfright.cli.options import (
    JsonFlag,
    MorphologyOpt,
    PresetOpt,
    check_plot_folder,
    file_in,
    file_stem,
    input_file,
    load_morphology,
    output_file,
    writing_outputs,
)
from selfright.cli.output import echo_rows, emit_json
from selfright.errors import InputError, check_finite_result, check_range

if TYPE_CHECKING:
    from selfright.geometry.morphology import Morphology
    from selfright.models.landscape import Landscape, Shape

_BetaOpt = Annotated[
    list[float],
    typer.Option(
        "--beta-deg", help="Heading change (deg), in [0, 360]; repeat the flag for several."
    ),
]
_ACmOpt = Annotated[
    float,
    typer.Option("--a-cm", help="Fore-aft semi-axis (cm), in [0.01, 1000] (the study's value)."),
]
_BCmOpt = Annotated[
    float,
    typer.Option("--b-cm", help="Lateral semi-axis (cm), in [0.01, 1000] (the study's value)."),
]
_CCmOpt = Annotated[
    float,
    typer.Option(
        "--c-cm", help="Dorso-ventral semi-axis (cm), in [0.01, 1000] (the study's value)."
    ),
]
_SlopeDegOpt = Annotated[
    float | None,
    typer.Option(
        "--slope-deg",
        help="Ground slope (deg), in [0, 60): add the barriers of the routes on the slope "
        "(docs/landscape.md, 'On a slope'); default: level ground only.",
        show_default=False,
    ),
]
_SlopeDirDegOpt = Annotated[
    float | None,
    typer.Option(
        "--slope-dir-deg",
        help="With --slope-deg: the downhill direction relative to the robot's initial "
        "heading (deg): 0 facing downhill (default), 180 uphill, 90 across.",
        show_default=False,
    ),
]
_ThetaLeftOpt = Annotated[
    float | None,
    typer.Option(
        "--theta-left-deg", help="Left wing opening (deg), in [0, theta_wing_max]; default 0."
    ),
]
_ThetaRightOpt = Annotated[
    float | None,
    typer.Option(
        "--theta-right-deg", help="Right wing opening (deg), in [0, theta_wing_max]; default 0."
    ),
]
_EllipsoidOpt = Annotated[
    tuple[float, float, float] | None,
    typer.Option(
        "--ellipsoid-cm",
        help="Use an ellipsoid with semi-axes A B C (cm), each in [0.01, 1000], instead of a "
        "robot.",
    ),
]
_RollPerPitchOpt = Annotated[
    float | None,
    typer.Option(
        "--roll-per-pitch",
        help="Override the wings' roll/pitch coupling, in [-2, 2] (0: pitch only).",
    ),
]
_ResolutionOpt = Annotated[
    float,
    typer.Option(
        "--resolution-deg",
        help="Pitch/roll grid step (deg), dividing 90, in (0, 30]; steps under 0.0708 "
        "exceed the memory budget.",
    ),
]
_MinDepthOpt = Annotated[
    float,
    typer.Option(
        "--min-depth-mm",
        help="Merge basins shallower than this (mm), in [0, 1000], into their neighbour.",
    ),
]
_PlotDirOpt = Annotated[
    Path | None, typer.Option("--plot-dir", help="Write the heat map (PNG) into this folder.")
]
AssemblyOpt = Annotated[
    Path | None,
    typer.Option("--assembly", help="Robot assembled from mesh parts (TOML; docs/assembly.md)."),
]
SetOpt = Annotated[
    list[str] | None,
    typer.Option(
        "--set",
        help="Joint variable of the assembly, NAME=DEG (e.g. wing=30); repeat for several.",
    ),
]
_GridOutOpt = Annotated[
    Path | None,
    typer.Option(
        "--grid-out",
        help="Write every grid cell (pitch_deg, roll_deg, z_com_m) to this Parquet file.",
    ),
]
_RefineOpt = Annotated[
    float | None,
    typer.Option(
        "--refine-deg",
        help="Also refine the barrier to this effective grid step (deg), dividing "
        "--resolution-deg, at least 0.0001 (docs/landscape.md).",
    ),
]
_LabRaysOpt = Annotated[
    float | None,
    typer.Option(
        "--lab-rays-mm",
        help="Also cast rays in the study group's convention, stopping at the first peak of "
        "at least this prominence (mm), in [0, 1000].",
    ),
]


def heading(
    beta_deg: _BetaOpt,
    *,
    a_cm: _ACmOpt = 18.0,
    b_cm: _BCmOpt = 13.0,
    c_cm: _CCmOpt = 3.0,
    json_out: JsonFlag = False,
) -> None:
    """Barrier dz(beta) of the ellipsoid heading model (docs/heading.md, Fig. 11b)."""
    import numpy as np

    from selfright.models import landscape as ls_model

    a, b, c = (
        _semi_axis_cm(flag, v) for flag, v in (("--a-cm", a_cm), ("--b-cm", b_cm), ("--c-cm", c_cm))
    )
    betas = [check_range("--beta-deg", x, 0.0, 360.0, unit="deg") for x in beta_deg]
    res = ls_model.heading_barrier(a, b, c, np.radians(betas))
    for dz in (*res.dz, *res.dz_closed_form):
        check_finite_result("dz_m", float(dz))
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


def landscape(
    *,
    preset: PresetOpt = None,
    morphology: MorphologyOpt = None,
    assembly: AssemblyOpt = None,
    set_joint: SetOpt = None,
    theta_left_deg: _ThetaLeftOpt = None,
    theta_right_deg: _ThetaRightOpt = None,
    ellipsoid_cm: _EllipsoidOpt = None,
    roll_per_pitch: _RollPerPitchOpt = None,
    resolution_deg: _ResolutionOpt = 1.0,
    min_depth_mm: _MinDepthOpt = 0.01,
    refine_deg: _RefineOpt = None,
    lab_rays_mm: _LabRaysOpt = None,
    plot_dir: _PlotDirOpt = None,
    grid_out: _GridOutOpt = None,
    slope_deg: _SlopeDegOpt = None,
    slope_dir_deg: _SlopeDirDegOpt = None,
    json_out: JsonFlag = False,
) -> None:
    """Pitch-roll potential-energy landscape and its barrier to upright (on a slope if given)."""
    from selfright.models import landscape as ls_model
    from selfright.report import figures

    slope = _slope_flags(slope_deg, slope_dir_deg)
    res_deg = check_resolution_flag(resolution_deg)
    depth = check_range("--min-depth-mm", min_depth_mm, 0.0, 1e3, unit="mm") / 1e3
    check_plot_folder(plot_dir)
    output_file("--grid-out", grid_out, ".parquet")
    robot = (preset, morphology, theta_left_deg, theta_right_deg, roll_per_pitch)
    if assembly is not None:
        if ellipsoid_cm is not None or any(x is not None for x in robot):
            raise InputError("give --assembly alone, not with --ellipsoid-cm or a robot")
        shape, stem, source = assembly_source(assembly, set_joint)
    elif set_joint:
        raise InputError("--set poses the joints of an --assembly; give --assembly")
    elif ellipsoid_cm is not None:
        if any(x is not None for x in robot):
            raise InputError(
                "give either --ellipsoid-cm or a robot (--preset/--morphology "
                "with --theta-left-deg/--theta-right-deg), not both"
            )
        shape, stem, source = _ellipsoid(ellipsoid_cm)
    else:
        m = load_morphology(preset, morphology)
        shape, stem, source = _robot(m, theta_left_deg, theta_right_deg, roll_per_pitch)
    ls = ls_model.energy_landscape(shape, resolution=math.radians(res_deg), min_depth=depth)
    doc = {**source, **_landscape_doc(ls, res_deg, depth)}
    for key in _FINITE_KEYS:
        check_finite_result(key, doc[key])
    doc.update(_extras(shape, ls, refine_deg, lab_rays_mm, depth))
    if slope is not None:
        doc.update(_slope_doc(shape, ls, slope))
    _write_outputs(ls, stem, plot_dir, grid_out, doc, figures)
    if json_out:
        emit_json({**doc, **_documented_angles(ls)})  # the plain rows keep their layout
    else:
        echo_rows(
            (key, f"{value:.6g}" if isinstance(value, float) else str(value))
            for key, value in doc.items()
        )


def _slope_flags(
    slope_deg: float | None, slope_dir_deg: float | None
) -> tuple[float, float] | None:
    """``--slope-deg`` and ``--slope-dir-deg``, checked: (slope, slope_dir) in rad, or None."""
    if slope_deg is None:
        if slope_dir_deg is not None:
            raise InputError("--slope-dir-deg needs --slope-deg")
        return None
    slope = check_range("--slope-deg", slope_deg, 0.0, 60.0, hi_open=True, unit="deg")
    direction = 0.0 if slope_dir_deg is None else slope_dir_deg
    direction = check_range("--slope-dir-deg", direction, -360.0, 360.0, unit="deg")
    return math.radians(slope), math.radians(direction)


def _slope_doc(shape: Shape, ls: Landscape, slope: tuple[float, float]) -> dict[str, Any]:
    """The route barriers on a slope (docs/landscape.md, "On a slope") as JSON keys."""
    from selfright.geometry.morphology import G
    from selfright.models.landscape_slope import slope_routes

    sl = slope_routes(shape, ls, slope=slope[0], slope_dir=slope[1])
    doc: dict[str, Any] = {
        "slope_deg": round(math.degrees(sl.slope), 9),
        "slope_dir_deg": round(math.degrees(sl.slope_dir), 9),
        "slope_barrier_m": sl.barrier,
        "slope_barrier_J": shape.mass * G * sl.barrier,
        "slope_best_route": sl.best_route,
    }
    for route in sl.routes:
        doc[f"slope_barrier_{route.name.replace('-', '_')}_m"] = route.barrier
    return doc


def check_resolution_flag(resolution_deg: float) -> float:
    """``--resolution-deg``, checked: in (0, 30], dividing 90, within the memory budget.

    Parameters
    ----------
    resolution_deg : float
        The flag's value (deg).
    """
    from selfright.models import landscape as ls_model

    res_deg = check_range("--resolution-deg", resolution_deg, 0.0, 30.0, lo_open=True, unit="deg")
    if abs(90.0 / res_deg - round(90.0 / res_deg)) > 1e-6:
        raise InputError(f"--resolution-deg must divide 90 (e.g. 1, 2, 3, 5), got {res_deg:g}")
    ls_model.check_resolution(math.radians(res_deg), name="--resolution-deg")
    return res_deg


def _extras(
    shape: Shape, ls: Landscape, refine_deg: float | None, lab_rays_mm: float | None, depth: float
) -> dict[str, Any]:
    """The keys of ``--refine-deg`` and ``--lab-rays-mm`` (none when not asked for)."""
    from selfright.geometry.morphology import G
    from selfright.models.landscape_refine import RESOLUTION_MIN, refined_barrier
    from selfright.models.ray_barrier import lab_ray_barrier

    out: dict[str, Any] = {}
    if refine_deg is not None:
        lo = math.degrees(RESOLUTION_MIN)
        hi = math.degrees(ls.resolution)
        fine = check_range("--refine-deg", refine_deg, lo, hi, unit="deg")
        if abs(hi / fine - round(hi / fine)) > 1e-6 * hi / fine:
            raise InputError(f"--refine-deg must divide --resolution-deg, got {fine:g}")
        rb = refined_barrier(
            shape,
            resolution=math.radians(fine),
            coarse_resolution=ls.resolution,
            min_depth=depth,
        )
        out.update(
            refined_resolution_deg=fine,
            refined_barrier_m=rb.barrier,
            refined_barrier_J=ls.mass * G * rb.barrier,
            refined_start_pitch_deg=math.degrees(rb.start[0]),
            refined_start_roll_deg=math.degrees(rb.start[1]),
            refined_saddle_pitch_deg=math.degrees(rb.saddle[0]),
            refined_saddle_roll_deg=math.degrees(rb.saddle[1]),
            refined_converged=rb.converged,
        )
    if lab_rays_mm is not None:
        prominence = check_range("--lab-rays-mm", lab_rays_mm, 0.0, 1e3, unit="mm") / 1e3
        lab = lab_ray_barrier(ls, prominence=prominence)
        out.update(lab_ray_barrier_m=lab.barrier, lab_ray_prominence_m=prominence)
    return out


def _write_outputs(
    ls: Landscape,
    stem: str,
    plot_dir: Path | None,
    grid_out: Path | None,
    doc: dict[str, Any],
    figures: Any,
) -> None:
    """The heat map and the grid table, all or none; their paths go into ``doc``."""
    outputs = []
    if plot_dir is not None:
        outputs.append(("--plot-dir", file_in(plot_dir, f"{stem}.png")))
    if grid_out is not None:
        outputs.append(("--grid-out", grid_out))
    if not outputs:
        return
    with writing_outputs(outputs) as tmps:
        for (flag, target), tmp in zip(outputs, tmps, strict=True):
            if flag == "--plot-dir":
                figures.save(figures.landscape_map(ls), tmp)
                doc["plot"] = str(target)
            else:
                write_grid_table(ls, tmp)
                doc["grid_out"] = str(target)


def write_grid_table(ls: Landscape, path: Path) -> None:
    """One Parquet row per cell of the landscape's torus: ``pitch_deg``, ``roll_deg``, ``z_com_m``.

    Parameters
    ----------
    ls : Landscape
        The landscape.
    path : Path
        The file to write (its folder exists).
    """
    import numpy as np
    import pyarrow as pa
    import pyarrow.parquet as pq

    P, R = np.meshgrid(np.degrees(ls.pitch), np.degrees(ls.roll), indexing="ij")
    table = pa.table(
        {
            "pitch_deg": P.ravel(),
            "roll_deg": R.ravel(),
            "z_com_m": np.asarray(ls.z_com, dtype=float).ravel(),
        }
    )
    pq.write_table(table, str(path))


def parse_settings(flag: str, settings: list[str] | None) -> dict[str, float]:
    """``NAME=DEG`` settings of joint variables: values by name, in rad.

    Parameters
    ----------
    flag : str
        The option, for messages.
    settings : list of str or None
        The flag's values.
    """
    out: dict[str, float] = {}
    for item in settings or []:
        name, sep, value = item.partition("=")
        if not sep or not name.strip():
            raise InputError(f"{flag} must be NAME=DEG (e.g. wing=30), got {item!r}")
        try:
            deg = float(value)
        except ValueError:
            raise InputError(
                f"{flag} {name.strip()} must be a number of degrees, got {value!r}"
            ) from None
        out[name.strip()] = math.radians(check_range(f"{flag} {name.strip()}", deg, unit="deg"))
    return out


def assembly_source(path: Path, settings: list[str] | None) -> tuple[Shape, str, dict[str, Any]]:
    """``--assembly`` and ``--set``, checked: the shape, the plot's stem and the source keys.

    Parameters
    ----------
    path : Path
        The assembly file.
    settings : list of str or None
        ``--set`` values, ``NAME=DEG``.
    """
    from selfright.geometry.assembly import joint_values, load_assembly
    from selfright.models.landscape_scan import assembly_shape

    input_file("--assembly", path)
    asm = load_assembly(path)
    values = joint_values(asm, parse_settings("--set", settings))
    shape = assembly_shape(asm, values)
    joints = {k: round(math.degrees(v), 9) for k, v in values.items()}
    stem = "landscape_" + file_stem(asm.name) + "".join(f"_{k}{v:g}" for k, v in joints.items())
    source = {"assembly": str(path), "assembly_name": asm.name, "joints_deg": joints}
    return shape, stem, source


def _ellipsoid(semi_axes_cm: tuple[float, float, float]) -> tuple[Shape, str, dict[str, Any]]:
    """``--ellipsoid-cm``, checked: the shape, the plot's file stem and the JSON's source keys."""
    from selfright.models import landscape as ls_model

    a, b, c = (_semi_axis_cm("--ellipsoid-cm", v) for v in semi_axes_cm)
    stem = f"landscape_ellipsoid_{a * 100:g}_{b * 100:g}_{c * 100:g}cm"
    return ls_model.ellipsoid_shape(a, b, c), stem, {"ellipsoid_semi_axes_m": [a, b, c]}


def _semi_axis_cm(flag: str, value: float) -> float:
    """A semi-axis flag (cm), checked against the landscape's range: the semi-axis in m."""
    from selfright.models.landscape import SEMI_AXIS_RANGE

    lo, hi = (100.0 * x for x in SEMI_AXIS_RANGE)
    return check_range(flag, value, lo, hi, unit="cm") / 100.0


_FINITE_KEYS = (
    "barrier_m",
    "barrier_J",
    "start_z_com_m",
    "saddle_pitch_deg",
    "heading_change_deg",
)
"""Results of ``landscape`` that are always finite (the escape and ray barriers may be
infinite: no other basin, or a ray that never leaves the start's basin)."""


def _robot(
    m: Morphology,
    theta_left_deg: float | None,
    theta_right_deg: float | None,
    roll_per_pitch: float | None,
) -> tuple[Shape, str, dict[str, Any]]:
    """The robot's flags, checked: the shape, the plot's file stem and the JSON's source keys."""
    from selfright.models import landscape as ls_model

    if roll_per_pitch is not None:
        m = m.replace(roll_per_pitch=check_range("--roll-per-pitch", roll_per_pitch, -2.0, 2.0))
    limit = math.degrees(m.theta_wing_max)
    tl = check_range("--theta-left-deg", theta_left_deg or 0.0, 0.0, limit, unit="deg")
    tr = check_range("--theta-right-deg", theta_right_deg or 0.0, 0.0, limit, unit="deg")
    shape = ls_model.robot_shape(m, math.radians(tl), math.radians(tr))
    stem = f"landscape_{file_stem(m.name)}_L{tl:g}_R{tr:g}_k{m.roll_per_pitch:g}"
    source = {
        "morphology": m.name,
        "theta_left_deg": tl,
        "theta_right_deg": tr,
        "roll_per_pitch": m.roll_per_pitch,
    }
    return shape, stem, source


def _landscape_doc(ls: Landscape, res_deg: float, depth: float) -> dict[str, Any]:
    """The landscape's numbers as the JSON keys of ``landscape`` (angles in degrees)."""
    return {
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


def _documented_angles(ls: Landscape) -> dict[str, float]:
    """The start, saddle and target in the documented convention (docs/conventions.md): the
    signed theta_body and the body roll of each landscape state (pitch, roll), in degrees."""
    from selfright.geometry.orientation import roll_from_up, theta_body_from_up, up_direction

    out: dict[str, float] = {}
    for name, point in (("start", ls.start), ("saddle", ls.saddle), ("target", ls.target)):
        up = up_direction(point[0], point[1])
        out[f"{name}_theta_body_deg"] = math.degrees(float(theta_body_from_up(up)))
        out[f"{name}_roll_body_deg"] = math.degrees(float(roll_from_up(up)))
    return out
