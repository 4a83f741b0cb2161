"""``selfright landscape-scan`` (formerly ``landscape-sweep``): landscapes of an assembly over
its joint variables."""

from __future__ import annotations

import math
from pathlib import Path
from typing import TYPE_CHECKING, Annotated, Any

import typer

from selfright.cli.landscape import AssemblyOpt, check_resolution_flag
from selfright.cli.options import JsonFlag, file_in, input_file, output_folder, writing_outputs
from selfright.cli.output import emit_json, json_text
from selfright.errors import InputError, check_range

if TYPE_CHECKING:
    import numpy as np

    from selfright.models.landscape_scan import LandscapeScan

_VaryOpt = Annotated[
    list[str],
    typer.Option(
        "--vary",
        help="A joint variable and its angles (deg): NAME=START:STOP:STEP (STOP included) or "
        "NAME=V1,V2,...; repeat for a second variable.",
    ),
]
_StartOpt = Annotated[
    str,
    typer.Option(
        "--start",
        help="continue (follow the resting state from upside down), upside-down, or PITCH,ROLL "
        "(deg) for every point.",
    ),
]
_OutOpt = Annotated[
    Path, typer.Option("--out", help="Folder for scan.parquet, scan.json, barrier.png.")
]
_ResolutionOpt = Annotated[
    float,
    typer.Option("--resolution-deg", help="Landscape grid step (deg), dividing 90, in (0, 30]."),
]
_MinDepthOpt = Annotated[
    float, typer.Option("--min-depth-mm", help="Basin merging depth (mm), in [0, 1000].")
]
STEPS_MAX = 100_000
"""Most values of one ``--vary``."""


def parse_vary(item: str) -> tuple[str, np.ndarray]:
    """One ``--vary`` in the one grammar (:func:`selfright.vary.parse_vary`), in degrees:
    the joint variable's name and its values (rad).

    Parameters
    ----------
    item : str
        One ``--vary`` value, ``NAME=START:STOP:STEP`` (STOP included) or ``NAME=V1,V2,...``.
    """
    import numpy as np

    from selfright import vary

    axis = vary.parse_vary(item, values_max=STEPS_MAX, example="wing=0:90:1")
    return axis.key, np.radians(np.array(axis.values))


def parse_start(value: str) -> str | tuple[float, float]:
    """``--start``: a mode, or ``PITCH,ROLL`` (deg) as an orientation (rad).

    Parameters
    ----------
    value : str
        The flag's value.
    """
    if value in ("continue", "upside-down"):
        return value
    parts = value.split(",")
    try:
        p, r = (float(x) for x in parts)
    except ValueError:
        raise InputError(
            f"--start must be continue, upside-down or PITCH,ROLL in deg, got {value!r}"
        ) from None
    p = check_range("--start PITCH", p, -180.0, 180.0, unit="deg")
    r = check_range("--start ROLL", r, -180.0, 180.0, unit="deg")
    return math.radians(p), math.radians(r)


def landscape_scan(
    *,
    assembly: AssemblyOpt = None,
    vary: _VaryOpt = [],  # noqa: B006 (typer reads the default)
    start: _StartOpt = "continue",
    out: _OutOpt = Path("landscape-scan"),
    resolution_deg: _ResolutionOpt = 1.0,
    min_depth_mm: _MinDepthOpt = 0.01,
    json_out: JsonFlag = False,
) -> None:
    """Landscape barriers of an assembly over one or two joint variables (docs/assembly.md)."""
    from selfright.geometry.assembly import joint_values, load_assembly
    from selfright.models import landscape_scan as scan_model
    from selfright.report import figures
    from selfright.report.landscape_scan_figure import barrier_against_angle

    if assembly is None:
        raise InputError("--assembly is required")
    if not 1 <= len(vary) <= 2:
        raise InputError(f"give --vary once or twice, got {len(vary)}")
    res_deg = check_resolution_flag(resolution_deg)
    depth = check_range("--min-depth-mm", min_depth_mm, 0.0, 1e3, unit="mm") / 1e3
    mode = parse_start(start)
    output_folder("--out", out)
    input_file("--assembly", assembly)
    asm = load_assembly(assembly)
    axes = dict(parse_vary(v) for v in vary)
    if len(axes) != len(vary):
        raise InputError("each --vary must name a different variable")
    for name, vals in axes.items():
        joint_values(asm, {name: float(vals[0])})
        joint_values(asm, {name: float(vals[-1])})
    result = scan_model.landscape_scan(
        lambda v: scan_model.assembly_shape(asm, v),
        axes,
        start=mode,
        resolution=math.radians(res_deg),
        min_depth=depth,
        progress=not json_out,
        label=asm.name,
    )
    rows = scan_rows(result)
    doc = {
        "assembly": str(assembly),
        "start": result.start_mode,
        "resolution_deg": res_deg,
        "points": len(rows),
        "rows": rows,
    }
    files = [
        (f, file_in(out, name))
        for f, name in (
            ("--out", "scan.parquet"),
            ("--out", "scan.json"),
            ("--out", "barrier.png"),
        )
    ]
    with writing_outputs(files) as (table, summary, png):
        _write_table(rows, table)
        summary.write_text(json_text(doc))
        figures.save(barrier_against_angle(result), png)
    if json_out:
        emit_json({**doc, "out": str(out)})
    else:
        for row in rows:
            angles = ", ".join(f"{k} = {row[k + '_deg']:g} deg" for k in result.variables)
            typer.echo(
                f"{angles}: barrier {row['barrier_m'] * 1e3:.4g} mm, start "
                f"({row['start_pitch_deg']:.1f}, {row['start_roll_deg']:.1f}) deg"
            )
        typer.echo(f"wrote {out / 'scan.parquet'}, {out / 'scan.json'} and {out / 'barrier.png'}")


def scan_rows(result: LandscapeScan) -> list[dict[str, Any]]:
    """One row per scan point: the joint angles and the landscape's results (deg, m, J).

    Parameters
    ----------
    result : LandscapeScan
        The scan.
    """
    rows = []
    energy = result.barrier_energy
    for i in range(len(result.values)):
        row: dict[str, Any] = {
            f"{k}_deg": math.degrees(float(result.values[i, c]))
            for c, k in enumerate(result.variables)
        }
        row.update(
            start_pitch_deg=math.degrees(result.start[i, 0]),
            start_roll_deg=math.degrees(result.start[i, 1]),
            start_z_com_m=float(result.start[i, 2]),
            barrier_m=float(result.barrier[i]),
            barrier_J=float(energy[i]),
            saddle_pitch_deg=math.degrees(result.saddle[i, 0]),
            saddle_roll_deg=math.degrees(result.saddle[i, 1]),
            saddle_z_com_m=float(result.saddle[i, 2]),
            heading_change_deg=math.degrees(result.heading_change[i]),
            escape_barrier_m=float(result.escape_barrier[i]),
            ray_barrier_m=float(result.ray_barrier[i]),
        )
        rows.append(row)
    return rows


def _write_table(rows: list[dict[str, Any]], path: Path) -> None:
    import pyarrow as pa
    import pyarrow.parquet as pq

    columns = {k: [row[k] for row in rows] for k in rows[0]}
    pq.write_table(pa.table(columns), str(path))
