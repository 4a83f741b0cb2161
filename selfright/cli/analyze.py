"""``selfright analyze``: the outcome and metrics of a tracked trial or of an IMU series."""

from __future__ import annotations

import math
from pathlib import Path
from typing import TYPE_CHECKING, Annotated

import typer

from selfright.cli.options import JsonFlag, input_file, require_extra
from selfright.cli.output import echo_rows, emit_json
from selfright.errors import InputError, check_finite_result, check_range

if TYPE_CHECKING:
    import numpy as np

    from selfright.trials.analysis import PoseSeries, Thresholds, TrialMetrics
    from selfright.trials.tracking import TrackedTrial

_MarkersOpt = Annotated[
    Path | None,
    typer.Option(
        "--markers", help="DLTdv-style xyzpts.csv: pt1_X,pt1_Y,pt1_Z,... one row per frame."
    ),
]
_MarkerDefOpt = Annotated[
    Path | None,
    typer.Option(
        "--marker-def", help="Marker definition JSON: each marker's position in the body frame."
    ),
]
_FpsOpt = Annotated[
    float | None, typer.Option("--fps", help="Frame rate of the CSV (frames/s), in (0, 1e6].")
]
_TOpenStartOpt = Annotated[
    float | None,
    typer.Option(
        "--t-open-start-s",
        help="Start of wing opening (s from the first frame or sample; default 0), within the "
        "recording.",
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


_OrientationOpt = Annotated[
    Path | None,
    typer.Option(
        "--orientation",
        help="IMU orientation series instead of markers: CSV, Parquet or MATLAB v7.3 (.mat, "
        ".h5) with a time and 4 quaternion components.",
    ),
]
_QuatOrderOpt = Annotated[
    str,
    typer.Option(
        "--quat-order", help="Quaternion components in the file: wxyz (scalar first) or xyzw."
    ),
]
_TimeColumnOpt = Annotated[
    str | None,
    typer.Option(
        "--time-column",
        help="Time column (s): its name in a CSV or Parquet file (default t); in an HDF5 file, "
        "its component number in --dataset (default 0) or a dataset name.",
    ),
]
_DatasetOpt = Annotated[
    str, typer.Option("--dataset", help="HDF5 dataset that holds the quaternion (default quat).")
]
_MountEulerOpt = Annotated[
    str | None,
    typer.Option(
        "--mount-euler-deg",
        help="IMU mounting, IMU frame to body frame, as roll,pitch,yaw (deg): "
        "R = Rz(yaw) Ry(pitch) Rx(roll).",
    ),
]
_MountQuatOpt = Annotated[
    str | None,
    typer.Option("--mount-quat", help="IMU mounting, IMU frame to body frame, as w,x,y,z."),
]
_ThetaFallOpt = Annotated[
    float,
    typer.Option(
        "--theta-fall-deg",
        help="theta_body that ends the fall (deg), the study's 85; a success that settles "
        "below it has the end state tilted_on_wings.",
    ),
]
_UprightOpt = Annotated[
    float,
    typer.Option(
        "--upright-cone-deg",
        help="Success cone of the dorsal axis about the vertical (deg), the study's 30.",
    ),
]


def analyze(
    *,
    markers: _MarkersOpt = None,
    marker_def: _MarkerDefOpt = None,
    fps: _FpsOpt = None,
    orientation: _OrientationOpt = None,
    quat_order: _QuatOrderOpt = "wxyz",
    time_column: _TimeColumnOpt = None,
    dataset: _DatasetOpt = "quat",
    mount_euler_deg: _MountEulerOpt = None,
    mount_quat: _MountQuatOpt = None,
    t_open_start_s: _TOpenStartOpt = None,
    t_open_end_s: _TOpenEndOpt = None,
    omega_window_s: _OmegaWindowOpt = 0.0,
    theta_fall_deg: _ThetaFallOpt = 85.0,
    upright_cone_deg: _UprightOpt = 30.0,
    json_out: JsonFlag = False,
) -> None:
    """Analyse a tracked trial (markers) or an IMU orientation series: outcome and metrics."""
    from selfright.trials.analysis import analyse

    window = check_range("--omega-window-s", omega_window_s, 0.0, 1.0, unit="s")
    thresholds = _thresholds(theta_fall_deg, upright_cone_deg)
    tracked = None
    if orientation is not None:
        from selfright.trials.orientation_series import SUFFIXES

        if SUFFIXES.get(orientation.suffix.lower()) == "hdf5":
            require_extra("hdf5", "reading MATLAB v7.3 / HDF5 files needs")
        if markers is not None or marker_def is not None or fps is not None:
            raise InputError("give either --orientation or --markers with --marker-def, not both")
        mount = _mount(mount_euler_deg, mount_quat)
        series = _orientation_series(
            orientation, quat_order, time_column, dataset, mount, t_open_start_s, t_open_end_s
        )
    else:
        if mount_euler_deg is not None or mount_quat is not None:
            raise InputError("--mount-euler-deg and --mount-quat go with --orientation")
        tracked = _tracked(markers, marker_def, fps, t_open_start_s, t_open_end_s)
        series = tracked.series
    metrics = analyse(series, thresholds, omega_window=window)
    for key, value in metrics.to_json().items():
        check_finite_result(key, value)
    if json_out:
        extra = _tracked_json(tracked) if tracked is not None else _orientation_json(series)
        emit_json({**metrics.to_json(), **extra})
    elif tracked is not None:
        echo_rows(_rows(tracked, metrics))
    else:
        echo_rows(_orientation_rows(series, metrics))


def _thresholds(theta_fall_deg: float, upright_cone_deg: float) -> Thresholds:
    """The thresholds of ``--theta-fall-deg`` and ``--upright-cone-deg`` (deg in, rad out)."""
    from selfright.trials.analysis import Thresholds

    fall = check_range("--theta-fall-deg", theta_fall_deg, 0.0, 90.0, lo_open=True, unit="deg")
    cone = check_range(
        "--upright-cone-deg", upright_cone_deg, 0.0, 90.0, lo_open=True, hi_open=True, unit="deg"
    )
    return Thresholds(upright=math.radians(cone), theta_fall=math.radians(fall))


def _tracked(
    markers: Path | None,
    marker_def: Path | None,
    fps: float | None,
    t_open_start_s: float | None,
    t_open_end_s: float | None,
) -> TrackedTrial:
    """The rigid fit or body frame of ``--markers`` with ``--marker-def`` at ``--fps``."""
    from selfright.trials.tracking import read_tracking

    if markers is None or marker_def is None or fps is None:
        raise InputError("give --markers with --marker-def and --fps, or --orientation")
    input_file("--markers", markers)
    input_file("--marker-def", marker_def)
    return read_tracking(
        markers, marker_def, fps, t_open_start=t_open_start_s, t_open_end=t_open_end_s
    )


def _numbers(flag: str, text: str, count: int) -> list[float]:
    """``count`` comma-separated finite numbers of a flag."""
    parts = [p.strip() for p in text.split(",")]
    try:
        values = [float(p) for p in parts]
    except ValueError:
        raise InputError(f"{flag} must be {count} comma-separated numbers, got {text!r}") from None
    if len(values) != count or not all(math.isfinite(v) for v in values):
        raise InputError(f"{flag} must be {count} comma-separated finite numbers, got {text!r}")
    return values


def _mount(mount_euler_deg: str | None, mount_quat: str | None) -> np.ndarray | None:
    """The mounting quaternion (IMU to body, scalar first) of ``--mount-*``, or None."""
    from selfright.trials import orientation_series as imu

    if mount_euler_deg is not None and mount_quat is not None:
        raise InputError("give either --mount-euler-deg or --mount-quat, not both")
    if mount_euler_deg is not None:
        roll, pitch, yaw = _numbers("--mount-euler-deg", mount_euler_deg, 3)
        for name, angle in (("roll", roll), ("pitch", pitch), ("yaw", yaw)):
            check_range(f"--mount-euler-deg {name}", angle, -360.0, 360.0, unit="deg")
        return imu.mount_from_euler(math.radians(roll), math.radians(pitch), math.radians(yaw))
    if mount_quat is not None:
        return imu.mount_from_quat(_numbers("--mount-quat", mount_quat, 4))
    return None


def _orientation_series(
    path: Path,
    quat_order: str,
    time_column: str | None,
    dataset: str,
    mount: np.ndarray | None,
    t_open_start_s: float | None,
    t_open_end_s: float | None,
) -> PoseSeries:
    """The body pose series of ``--orientation`` and its mounting."""
    from selfright.trials import orientation_series as imu

    input_file("--orientation", path)
    series = imu.read_orientation(
        path, quat_order=quat_order, time_column=time_column, dataset=dataset
    )
    return imu.body_pose_series(series, mount, t_open_start=t_open_start_s, t_open_end=t_open_end_s)


def _orientation_rows(series: PoseSeries, metrics: TrialMetrics) -> list[tuple[str, str]]:
    """The metrics, the samples, and the metrics an orientation series cannot give."""
    rows = [(key, _text(value)) for key, value in metrics.to_json().items()]
    rate = (len(series.t) - 1) / float(series.t[-1] - series.t[0])
    rows.append(("samples", f"{len(series.t)} over {float(series.t[-1]):.4g} s ({rate:.4g}/s)"))
    rows.append(("not computed", "mean_power_W (an orientation series has no actuator power)"))
    return rows


def _orientation_json(series: PoseSeries) -> dict[str, object]:
    """The keys of the plain output's samples row and of what it cannot compute."""
    duration = float(series.t[-1] - series.t[0])
    return {
        "samples": len(series.t),
        "t_last_s": float(series.t[-1]),
        "sample_rate_per_s": (len(series.t) - 1) / duration,
        "not_computed": ["mean_power_W"],
    }


def _tracked_json(tracked: TrackedTrial) -> dict[str, object]:
    """The keys of the plain output's rows on the rigid fit: frames fitted and RMS residual (m)."""
    import numpy as np

    rigid = tracked.body_frame == "rigid"
    rms = tracked.fit.rms_residual[tracked.fit.fitted]
    return {
        "frames_fitted": int(tracked.fit.fitted.sum()),
        "frames_total": len(tracked.fit.fitted),
        "frames_interpolated": len(tracked.interpolated_frames),
        "frames_dropped": len(tracked.dropped_frames),
        "unfitted_frames": [int(f) for f in tracked.unfitted_frames],
        "body_frame": tracked.body_frame,
        "rms_residual_median_m": float(np.median(rms)) if rigid and rms.size else None,
        "rms_residual_max_m": float(np.max(rms)) if rigid and rms.size else None,
    }


def _text(value: object) -> str:
    if value is None:
        return "-"
    return f"{value:.4g}" if isinstance(value, float) else str(value)


def _rows(tracked: TrackedTrial, metrics: TrialMetrics) -> list[tuple[str, str]]:
    """The metrics, then how many frames the rigid fit used and its residuals."""
    import numpy as np

    unfitted = tracked.unfitted_frames
    rms = tracked.fit.rms_residual[tracked.fit.fitted]
    rows = [(key, _text(value)) for key, value in metrics.to_json().items()]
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
    if tracked.body_frame != "rigid":
        rows.append(("body frame", f"{tracked.body_frame}, built from points (no residual)"))
        return rows
    rows.append(
        (
            "RMS residual (mm)",
            f"median {1e3 * float(np.median(rms)):.3g}, max {1e3 * float(np.max(rms)):.3g}",
        )
    )
    return rows
