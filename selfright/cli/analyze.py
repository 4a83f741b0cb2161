"""``selfright analyze``: the outcome and metrics of a tracked trial."""

from __future__ import annotations

from pathlib import Path
from typing import TYPE_CHECKING, Annotated

import numpy as np
import typer

from selfright.cli.options import JsonFlag, input_file
from selfright.cli.output import echo_rows, emit_json
from selfright.errors import check_finite_result, check_range

if TYPE_CHECKING:
    from selfright.trials.analysis import TrialMetrics
    from selfright.trials.tracking import TrackedTrial

_MarkersOpt = Annotated[
    Path,
    typer.Option(
        "--markers", help="DLTdv-style xyzpts.csv: pt1_X,pt1_Y,pt1_Z,... one row per frame."
    ),
]
_MarkerDefOpt = Annotated[
    Path,
    typer.Option(
        "--marker-def", help="Marker definition JSON: each marker's position in the body frame."
    ),
]
_FpsOpt = Annotated[
    float, typer.Option("--fps", help="Frame rate of the CSV (frames/s), in (0, 1e6].")
]
_TOpenStartOpt = Annotated[
    float | None,
    typer.Option(
        "--t-open-start-s",
        help="Start of wing opening (s from the first frame; default 0), within the recording.",
    ),
]
_TOpenEndOpt = Annotated[
    float | None,
    typer.Option(
        "--t-open-end-s",
        help="End of wing opening (s from the first frame; default: the start), from the "
        "start to the last frame.",
    ),
]
_OmegaWindowOpt = Annotated[
    float,
    typer.Option(
        "--omega-window-s",
        help="Half-width (s), in [0, 1], of a least-squares fit for omega_body at "
        "vertical, against marker noise; 0 for finite differences.",
    ),
]


def analyze(
    markers: _MarkersOpt,
    marker_def: _MarkerDefOpt,
    fps: _FpsOpt,
    t_open_start_s: _TOpenStartOpt = None,
    t_open_end_s: _TOpenEndOpt = None,
    omega_window_s: _OmegaWindowOpt = 0.0,
    json_out: JsonFlag = False,
) -> None:
    """Analyse a tracked trial: rigid fit of the markers, outcome and metrics."""
    from selfright.trials.analysis import analyse
    from selfright.trials.tracking import read_tracking

    window = check_range("--omega-window-s", omega_window_s, 0.0, 1.0, unit="s")
    input_file("--markers", markers)
    input_file("--marker-def", marker_def)
    tracked = read_tracking(
        markers, marker_def, fps, t_open_start=t_open_start_s, t_open_end=t_open_end_s
    )
    metrics = analyse(tracked.series, omega_window=window)
    for key, value in metrics.to_json().items():
        check_finite_result(key, value)
    if json_out:
        emit_json(metrics.to_json())
    else:
        echo_rows(_rows(tracked, metrics))


def _rows(tracked: TrackedTrial, metrics: TrialMetrics) -> list[tuple[str, str]]:
    """The metrics, then how many frames the rigid fit used and its residuals."""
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
    return rows
