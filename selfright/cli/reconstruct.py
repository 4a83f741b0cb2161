"""``selfright reconstruct``: 3D points from the pixel tracks of two or more calibrated cameras."""

from __future__ import annotations

from pathlib import Path
from typing import Annotated

import typer

from selfright.cli.options import JsonFlag, input_file, output_file, writing_outputs
from selfright.cli.output import echo_rows, emit_json
from selfright.errors import InputError, check_choice

UNITS = {"mm": 1e-3, "m": 1.0}
"""Length units of a DLT calibration that ``--units`` accepts, in metres per unit."""

_CameraOpt = Annotated[
    list[Path],
    typer.Option(
        "--camera",
        help="Pixel tracks of one camera (DeepLabCut CSV), once per camera in the order of the "
        "--dlt columns; with --format dltdv, an xypts.csv holding its cameras.",
    ),
]
_DltOpt = Annotated[
    Path,
    typer.Option(
        "--dlt", help="DLT coefficients: a CSV of 11 rows, one column per camera (header optional)."
    ),
]
_FormatOpt = Annotated[
    str, typer.Option("--format", help="Pixel-track format: dlc (DeepLabCut) or dltdv (xypts).")
]
_PointsOpt = Annotated[
    str | None,
    typer.Option(
        "--points",
        help="Point names, comma-separated: the columns' names (files without a header), or "
        "the DeepLabCut body parts to keep, in this order.",
    ),
]
_UnitsOpt = Annotated[
    str, typer.Option("--units", help="Length unit of the DLT calibration: mm or m.")
]
_MedianOpt = Annotated[
    int,
    typer.Option(
        "--median-filter", help="Odd window (frames) of a median filter on the 3D points; 1: none."
    ),
]
_LikelihoodOpt = Annotated[
    float,
    typer.Option(
        "--min-likelihood",
        help="DeepLabCut likelihood, in [0, 1], below which a pixel is taken as not seen.",
    ),
]
_OutputOpt = Annotated[
    Path, typer.Option("-o", "--output", help="xyzpts.csv to write (metres), for `analyze`.")
]


def reconstruct(
    camera: _CameraOpt,
    dlt: _DltOpt,
    output: _OutputOpt,
    *,
    fmt: _FormatOpt = "dlc",
    points: _PointsOpt = None,
    units: _UnitsOpt = "mm",
    median_filter: _MedianOpt = 1,
    min_likelihood: _LikelihoodOpt = 0.0,
    json_out: JsonFlag = False,
) -> None:
    """Triangulate pixel tracks by DLT; write an xyzpts.csv in metres that `analyze` reads."""
    from selfright.trials import dlt as dlt_model
    from selfright.trials import pixel_tracks
    from selfright.trials.tracking import write_xyzpts

    check_choice("--format", fmt, pixel_tracks.FORMATS)
    check_choice("--units", units, UNITS)
    names = None if points is None else [p.strip() for p in points.split(",")]
    for flag, path in [("--dlt", dlt), *(("--camera", c) for c in camera)]:
        input_file(flag, path)
    out = output_file("-o", output, ".csv")
    assert out is not None
    coefficients = dlt_model.check_dlt(pixel_tracks.read_dlt_csv(dlt))
    tracks = pixel_tracks.read_camera_files(camera, fmt, names, min_likelihood)
    if tracks.pixels.shape[0] != coefficients.shape[0]:
        raise InputError(
            f"--camera gives {tracks.pixels.shape[0]} camera(s), --dlt has coefficients of "
            f"{coefficients.shape[0]}; give one camera per column, in order"
        )
    result = dlt_model.reconstruct(tracks.pixels, coefficients, median_filter)
    with writing_outputs([("-o", out)]) as (tmp,):
        write_xyzpts(tmp, result.points * UNITS[units], tracks.names, min_markers=1)
    doc = _summary(result, tracks.names)
    if json_out:
        emit_json(doc)
    else:
        echo_rows((k, ", ".join(v) if isinstance(v, list) else _text(v)) for k, v in doc.items())
        typer.echo(f"wrote {out}")


def _text(value: object) -> str:
    if value is None:
        return "-"
    return f"{value:.4g}" if isinstance(value, float) else str(value)


def _summary(result: object, names: tuple[str, ...]) -> dict[str, object]:
    """The JSON of ``reconstruct``: frames, points, complete frames and the residuals (px)."""
    import numpy as np

    from selfright.trials.dlt import Reconstruction

    assert isinstance(result, Reconstruction)
    residual = result.residual_px[np.isfinite(result.residual_px)]
    complete = np.all(np.isfinite(result.points), axis=(1, 2))
    return {
        "frames": int(result.points.shape[0]),
        "points": list(names),
        "frames_complete": int(complete.sum()),
        "median_residual_px": float(np.median(residual)) if residual.size else None,
        "max_residual_px": float(np.max(residual)) if residual.size else None,
    }
