"""Virtual motion capture of a simulated trial (docs/trials.md): the files ``selfright analyze`` reads.

A simulated trial's body pose is resampled at a camera's frame rate (100 frames/s, the
study's), body-fixed markers (:func:`selfright.trials.tracking.body_markers`: four corners of the body
box, not coplanar) are placed along it with optional Gaussian noise, and written as a
DLTdv-style ``xyzpts.csv`` plus its marker-definition JSON ``<stem>.markers.json`` beside it.
Frame 0 of the CSV is the first simulated sample (t = 0); the opening starts at
``t_open_start`` and ends at ``t_open_end`` (s from frame 0), which ``selfright analyze`` takes
as ``--t-open-start-s`` and ``--t-open-end-s``.
"""

from __future__ import annotations

from dataclasses import dataclass
from pathlib import Path

import numpy as np

from selfright.errors import InputError, check_range
from selfright.geometry.morphology import Morphology
from selfright.sim.trial import TrialResult
from selfright.trials import analysis as trial
from selfright.trials import tracking

CAMERA_FPS = 100.0
"""Frame rate of the virtual cameras (frames/s), the study's."""


@dataclass(frozen=True)
class VirtualTracking:
    """Virtual markers of one trial.

    Attributes
    ----------
    series : trial.PoseSeries
        The trial's pose resampled at ``fps`` (the truth the markers follow).
    markers : ndarray, shape (n_frames, n_markers, 3)
        Marker positions in W (m), noise included.
    names : tuple of str
        Marker names (``pt1`` ...).
    body_positions : dict of str to ndarray (3,)
        Marker positions in B (m).
    fps : float
        Frame rate (frames/s).
    t_open_start, t_open_end : float
        Opening window (s from frame 0).
    """

    series: trial.PoseSeries
    markers: np.ndarray
    names: tuple[str, ...]
    body_positions: dict[str, np.ndarray]
    fps: float
    t_open_start: float
    t_open_end: float


def virtual_tracking(
    m: Morphology,
    result: TrialResult,
    *,
    noise_std: float = 0.0,
    seed: int = 0,
    fps: float = CAMERA_FPS,
) -> VirtualTracking:
    """Place virtual body markers along a simulated trial (docs/trials.md).

    Parameters
    ----------
    m : Morphology
        The trial's morphology (for the marker positions on its body box).
    result : TrialResult
        A healthy trial.
    noise_std : float
        Standard deviation of the Gaussian noise on each marker coordinate (m), >= 0.
    seed : int
        Seed of the noise.
    fps : float
        Camera frame rate (frames/s).
    """
    if result.error is not None:
        raise InputError(f"cannot place markers on a trial with a health error: {result.error}")
    check_range("fps", fps, 1.0, 10000.0, unit="frames/s")
    series = trial.resample(result.series, fps)
    body = tracking.body_markers(m)
    markers = tracking.virtual_markers(series, body, noise_std=noise_std, seed=seed)
    t0 = float(series.t[0])
    return VirtualTracking(
        series, markers, tuple(body), body, fps, series.t_open_start - t0, series.t_open_end - t0
    )


def marker_definition_path(csv_path: str | Path) -> Path:
    """The marker-definition file that goes with a marker CSV: ``<stem>.markers.json``.

    Parameters
    ----------
    csv_path : str or path
        The marker CSV (``xyzpts.csv``); the definition lies in the same folder.
    """
    p = Path(csv_path)
    return p.with_name(f"{p.stem}.markers.json")


def write_virtual_tracking(
    vt: VirtualTracking, csv_path: str | Path, definition_path: str | Path | None = None
) -> tuple[Path, Path]:
    """Write the marker CSV and its definition (default ``<stem>.markers.json``), atomically.

    Parameters
    ----------
    vt : VirtualTracking
        The markers to write (positions in W, m).
    csv_path : str or path
        The DLTdv-style ``xyzpts.csv`` to write; its folder must exist.
    definition_path : str or path, optional
        The marker-definition JSON (positions in B, m). Default:
        :func:`marker_definition_path` of ``csv_path``.

    Returns
    -------
    (csv_path, definition_path) : tuple of Path
    """
    csv_path = Path(csv_path)
    if not csv_path.parent.is_dir():
        raise InputError(f"folder of {str(csv_path)!r} does not exist")
    dpath = marker_definition_path(csv_path) if definition_path is None else Path(definition_path)
    tracking.write_xyzpts(csv_path, vt.markers, vt.names)
    try:
        tracking.write_marker_definition(dpath, vt.body_positions)
    except BaseException:
        csv_path.unlink(missing_ok=True)
        raise
    return csv_path, dpath
