"""``selfright explore``: an interactive landscape explorer in one offline HTML file."""

from __future__ import annotations

import math
from pathlib import Path
from typing import Annotated

import typer

from selfright.cli.options import (
    JsonFlag,
    MorphologyOpt,
    PresetOpt,
    load_morphology,
    output_file,
    writing_outputs,
)
from selfright.cli.output import emit_json
from selfright.errors import check_range

_OutOpt = Annotated[
    Path, typer.Option("-o", "--out", help="The HTML file to write (one file, works offline).")
]
_StepOpt = Annotated[
    float,
    typer.Option(
        "--step-deg", help="Wing-angle step of the sliders (deg), from 0 to theta_wing_max."
    ),
]
_ResolutionOpt = Annotated[
    float,
    typer.Option(
        "--resolution-deg",
        help="Landscape grid step (deg), dividing 90 deg, at most 30 (5: a page of about 2 MB).",
    ),
]


def explore(
    *,
    out: _OutOpt = Path("explorer.html"),
    preset: PresetOpt = None,
    morphology: MorphologyOpt = None,
    step_deg: _StepOpt = 5.0,
    resolution_deg: _ResolutionOpt = 5.0,
    json_out: JsonFlag = False,
) -> None:
    """Write an interactive landscape explorer: wing-angle sliders, heat map and 3D shape."""
    from selfright.models.landscape import check_resolution
    from selfright.report import explorer

    m = load_morphology(preset, morphology)
    output_file("--out", out, ".html")
    limit = math.degrees(m.theta_wing_max)
    step = math.radians(check_range("--step-deg", step_deg, 0.0, limit, lo_open=True, unit="deg"))
    check_range("--resolution-deg", resolution_deg, 0.0, 30.0, lo_open=True, unit="deg")
    resolution = math.radians(resolution_deg)
    check_resolution(resolution, name="--resolution-deg")
    data = explorer.explorer_data(m, step, resolution, progress=not json_out)
    with writing_outputs([("--out", out)]) as (tmp,):
        explorer.write_explorer(data, tmp)
    if json_out:
        emit_json(
            {
                "out": str(out),
                "name": m.name,
                "theta_deg": [math.degrees(t) for t in data.theta],
                "resolution_deg": resolution_deg,
                "bytes": out.stat().st_size,
            }
        )
    else:
        typer.echo(
            f"wrote {out} ({out.stat().st_size / 1e6:.1f} MB, {data.theta.size} x "
            f"{data.theta.size} wing angles)"
        )
