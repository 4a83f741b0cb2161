"""Tracked trials: marker files, the rigid fit, and virtual markers (docs/trials.md).

A tracked trial is two files and a frame rate:

* **xyzpts CSV**, as DLTdv writes it: a header row ``pt1_X,pt1_Y,pt1_Z,pt2_X,...`` and one row
  per frame of 3D marker positions in the world frame W (Z up, the ground at Z = 0). An empty cell
  or ``NaN`` means the marker was not seen in that frame. A marker's name is its column prefix
  (``pt1``); every marker needs all three columns, and at least 3 markers are needed.
* **Marker definition**, a JSON file that gives each marker's position in the body frame B
  (docs/conventions.md)::

      {
        "format": "selfright-markers/1",
        "units": "m",
        "xyzpts_units": "m",
        "markers": {"pt1": [x, y, z], "pt2": [x, y, z], "pt3": [x, y, z]}
      }

  ``units`` (required) is the unit of the marker positions, one of ``m``, ``cm``, ``mm``;
  ``xyzpts_units`` (optional, default: ``units``) is the unit of the xyzpts coordinates, that is
  of the DLT calibration. ``format`` and ``description`` are optional; other keys are refused, to
  catch typos. At least 3 markers, not all on one line, are required. Every marker of the CSV must
  be defined or listed under ``"extra"`` (tracked points that take no part in the fit); defined
  markers absent from the CSV are unused. For a body that bends, ``"frame"`` replaces
  ``"markers"``: a midline or 3-point body frame built from named points
  (:mod:`selfright.trials.body_frames`, docs/tracking.md), with ``xyzpts_units`` required.
* **Frame rate** ``fps`` (frames/s). Frame k is at time ``t_first_frame + k / fps``
  (``t_first_frame`` = 0 s by default). The opening starts at ``t_open_start``, by default the first
  frame, and ends at ``t_open_end``, by default when it starts: tracked data carry no actuator
  power, so the opening's end is only needed to window simulated quantities.

Each frame's pose is the least-squares rigid fit (Kabsch) of the body-frame marker positions to
the observed ones, by :meth:`scipy.spatial.transform.Rotation.align_vectors` on the centred point
sets. Markers with any NaN coordinate are dropped from that frame. A frame with fewer than 3
markers, or with its markers on one line, cannot be fitted; it is reported. With
``gaps="interpolate"`` (default) an unfitted frame between two fitted ones gets the slerp of
their orientations (the shorter rotation between them, so a gap must be short beside the
rotation rate) and the linear interpolation of their positions, and unfitted frames before
the first or after the last fitted frame are dropped (no extrapolation); with ``gaps="drop"``
every unfitted frame is dropped.

The writers (:func:`write_xyzpts`, :func:`write_marker_definition`) and
:func:`virtual_markers` let a simulated trial produce the same files, so that the round trip
simulate, write, read, fit, analyse gives the metrics of the simulated state. Files are written
atomically: to a temporary file in the same folder, then renamed; nothing is left on error.
"""

from __future__ import annotations

import csv
import io
import json
import math
import re
import warnings
from collections.abc import Mapping, Sequence
from dataclasses import dataclass
from pathlib import Path

import numpy as np
from scipy.spatial.transform import Rotation, Slerp

from selfright.atomic import write_atomic
from selfright.errors import (
    DATA_MAX,
    InputError,
    check_choice,
    check_data_bound,
    check_finite,
    check_range,
    parse_json,
)
from selfright.geometry import orientation
from selfright.geometry.morphology import Morphology
from selfright.trials.analysis import PoseSeries
from selfright.trials.body_frames import (
    FRAME_TYPES,
    BodyFrame,
    MidlineFrame,
    PointsFrame,
    frame_poses,
)

UNITS = {"m": 1.0, "cm": 0.01, "mm": 0.001}
"""Length units the marker definition accepts, in metres per unit."""

FORMAT = "selfright-markers/1"
"""The ``format`` tag the marker-definition writer puts in its files."""

GAPS = ("interpolate", "drop")
"""What to do with frames that cannot be fitted."""

FPS_MAX = 1e6
"""Highest frame rate (frames/s) accepted, a high-speed camera's (docs/inputs.md)."""

SCALE_TOLERANCE = 2.0
"""Largest factor between the tracked inter-marker distances (median over frames) and the
marker definition's, either way, before the units are called wrong (docs/inputs.md)."""

RMS_MAX_FRACTION = 0.25
"""Largest median RMS residual of the rigid fit, as a fraction of the marker set's size (the
RMS distance of the defined markers from their centroid), before the markers are called a
mismatch of the definition (docs/inputs.md)."""

_UNIT_MISTAKES = {
    3: "mm data declared as m",
    2: "cm data declared as m",
    1: "mm data declared as cm",
    -1: "cm data declared as mm",
    -2: "m data declared as cm",
    -3: "m data declared as mm",
}
"""The unit mistake that makes the tracked distances 10**k times the definition's."""

_DEFINITION_KEYS = ("format", "description", "units", "xyzpts_units", "markers", "frame", "extra")
_FRAME_KEYS = {
    "midline": ("type", "anterior", "posterior", "mid", "dorsal"),
    "points": ("type", "origin", "anterior", "left"),
}
_COLUMN = re.compile(r"^(?P<name>.+)_(?P<axis>[XYZ])$")
_NAME = re.compile(r"^[A-Za-z0-9][A-Za-z0-9_.\-]*$")
_COLLINEAR_RTOL = 1e-6


@dataclass(frozen=True, eq=False)  # holds arrays, so == is identity
class MarkerDefinition:
    """Marker positions in the body frame (docs/trials.md), read from a marker-definition file.

    Attributes
    ----------
    body_positions : dict of str to ndarray, shape (3,)
        Each marker's position in B (m), in file order; empty for a definition by ``frame``.
    xyzpts_scale : float
        Metres per unit of the xyzpts coordinates (the file's ``xyzpts_units``): 1, 0.01 or
        0.001.
    frame : MidlineFrame or PointsFrame or None
        The body frame built from points (docs/tracking.md), instead of a rigid fit.
    extra : tuple of str
        Tracked points that take no part in the pose (legs, wings).
    """

    body_positions: dict[str, np.ndarray]  # m, each (3,), in B, in file order
    xyzpts_scale: float = 1.0  # m per unit of the xyzpts coordinates
    frame: BodyFrame | None = None  # a body frame from points instead of a rigid fit
    extra: tuple[str, ...] = ()  # tracked points that take no part in the pose


@dataclass(frozen=True, eq=False)  # holds arrays, so == is identity
class RigidFit:
    """Per-frame least-squares rigid fits of body markers to observed ones.

    Unfitted frames hold NaN in ``quat``, ``position`` and ``rms_residual``.

    Attributes
    ----------
    quat : ndarray, shape (n_frames, 4)
        Body orientation, B to W, scalar first (w, x, y, z).
    position : ndarray, shape (n_frames, 3)
        Body-frame origin in W (m).
    rms_residual : ndarray, shape (n_frames,)
        ``sqrt(mean over markers of |fit - observed|^2)`` (m).
    n_markers_used : ndarray of int, shape (n_frames,)
        Markers with three finite coordinates in each frame.
    fitted : ndarray of bool, shape (n_frames,)
        Whether each frame could be fitted (3 or more markers, not on one line).
    """

    quat: np.ndarray  # (n_frames, 4) -, B to W, scalar first; NaN where unfitted
    position: np.ndarray  # (n_frames, 3) m, body origin in W; NaN where unfitted
    rms_residual: np.ndarray  # (n_frames,) m, sqrt(mean over markers of |fit - observed|^2)
    n_markers_used: np.ndarray  # (n_frames,) int, markers with finite coordinates
    fitted: np.ndarray  # (n_frames,) bool

    @property
    def unfitted_frames(self) -> tuple[int, ...]:
        """Indices of the frames that could not be fitted."""
        return tuple(int(i) for i in np.nonzero(~self.fitted)[0])


@dataclass(frozen=True, eq=False)  # holds arrays, so == is identity
class TrackedTrial:
    """A tracked trial's pose series and its fit report (docs/trials.md).

    Attributes
    ----------
    series : PoseSeries
        The pose of every kept frame, for :func:`selfright.trials.analysis.analyse`.
    fit : RigidFit
        The fit of every frame of the file.
    frames : ndarray of int, shape (n,)
        The file frame of each sample of ``series``.
    interpolated_frames : tuple of int
        Unfitted frames whose pose was interpolated (``gaps="interpolate"``).
    dropped_frames : tuple of int
        Unfitted frames left out of ``series``.
    body_frame : str
        How the poses were found: ``rigid`` (the Kabsch fit), or a frame built from points,
        ``midline`` or ``points`` (docs/tracking.md); for the latter ``fit.rms_residual`` is 0.
    """

    series: PoseSeries  # the pose of every kept frame, for trial.analyse
    fit: RigidFit  # per-frame fit of every frame of the file
    frames: np.ndarray  # (n,) int, the file frame of each series sample
    interpolated_frames: tuple[int, ...]  # unfitted frames whose pose was interpolated
    dropped_frames: tuple[int, ...]  # unfitted frames left out of the series
    body_frame: str = "rigid"  # "rigid" (Kabsch fit), "midline" or "points" (docs/tracking.md)

    @property
    def unfitted_frames(self) -> tuple[int, ...]:
        """Indices of the frames that could not be fitted."""
        return self.fit.unfitted_frames


def _read_text(path: str | Path, what: str) -> tuple[Path, str]:
    path = Path(path)
    try:
        return path, path.read_text(encoding="utf-8-sig")
    except FileNotFoundError:
        raise InputError(f"{what} not found: {path}") from None
    except IsADirectoryError:
        raise InputError(f"{what} {path} is a folder, not a file") from None
    except (OSError, UnicodeDecodeError) as exc:
        raise InputError(f"{what} {path} cannot be read as text ({type(exc).__name__})") from None


def read_xyzpts(path: str | Path, *, min_markers: int = 3) -> tuple[tuple[str, ...], np.ndarray]:
    """Read a DLTdv-style ``xyzpts.csv`` (docs/trials.md).

    Parameters
    ----------
    path : path
        The CSV file: header ``<name>_X,<name>_Y,<name>_Z,...`` and one row per frame.
    min_markers : int
        Fewest markers the file may hold: 3 for a rigid fit, 2 for a midline body frame
        (docs/tracking.md).

    Returns
    -------
    names : tuple of str
        Marker names in order of first appearance in the header.
    positions : ndarray, shape (n_frames, n_markers, 3)
        Coordinates in the file's units; NaN where a cell is empty or ``NaN``.

    Raises
    ------
    InputError
        Empty file, no data rows, a header column not of the form ``<name>_X|Y|Z``, a duplicated
        or missing column, fewer than ``min_markers`` markers, a row with the wrong number of cells, a blank
        row between frames, or a non-numeric or infinite cell, or one beyond
        :data:`~selfright.errors.DATA_MAX` (docs/inputs.md).
    """
    path, text = _read_text(path, "xyzpts file")
    rows = list(csv.reader(io.StringIO(text)))
    while rows and not any(cell.strip() for cell in rows[-1]):
        rows.pop()
    if not rows:
        raise InputError(f"xyzpts file {path.name} is empty")
    header = [cell.strip() for cell in rows[0]]
    columns: dict[str, dict[str, int]] = {}
    for j, cell in enumerate(header):
        match = _COLUMN.match(cell)
        if match is None:
            raise InputError(
                f"xyzpts header column {j + 1} {cell!r} is not of the form "
                "<marker>_X, <marker>_Y or <marker>_Z"
            )
        axes = columns.setdefault(match["name"], {})
        if match["axis"] in axes:
            raise InputError(f"xyzpts header has column {cell} twice")
        axes[match["axis"]] = j
    for name, axes in columns.items():
        for axis in "XYZ":
            if axis not in axes:
                raise InputError(f"xyzpts header lacks column {name}_{axis}")
    if len(columns) < min_markers:
        raise InputError(
            f"xyzpts file has {len(columns)} marker(s); a "
            f"{'rigid fit' if min_markers >= 3 else 'body frame'} needs at least {min_markers}"
        )
    data = rows[1:]
    if not data:
        raise InputError(f"xyzpts file {path.name} has a header but no data rows")
    names = tuple(columns)
    index = np.array([[columns[n][a] for a in "XYZ"] for n in names])
    out = np.empty((len(data), len(header)))
    for k, row in enumerate(data):
        line = k + 2
        if len(row) != len(header):
            if not any(cell.strip() for cell in row):
                raise InputError(f"xyzpts line {line} is blank; every frame needs a row")
            raise InputError(
                f"xyzpts line {line} has {len(row)} cells, the header has {len(header)}"
            )
        for j, cell in enumerate(row):
            out[k, j] = _cell(cell, line, header[j])
    return names, out[:, index]


def _cell(cell: str, line: int, column: str) -> float:
    text = cell.strip()
    if not text:
        return math.nan
    try:
        x = float(text)
    except ValueError:
        raise InputError(
            f"xyzpts line {line}, column {column}: non-numeric cell {text[:20]!r}"
        ) from None
    if math.isinf(x):
        raise InputError(f"xyzpts line {line}, column {column}: infinite value {text!r}")
    if abs(x) > DATA_MAX:
        check_data_bound(f"xyzpts line {line}, column {column}", x)
    return x


def _unit(data: Mapping[str, object], key: str, default: str | None) -> float:
    unit = data.get(key, default)
    if unit is None:
        raise InputError(f"marker definition lacks the key {key!r} (one of {', '.join(UNITS)})")
    if not isinstance(unit, str) or unit not in UNITS:
        raise InputError(f"marker definition {key} must be one of {', '.join(UNITS)}, got {unit!r}")
    return UNITS[unit]


def _body_positions(value: object, where: str) -> dict[str, np.ndarray]:
    """Validated marker positions (3 or more, finite, not collinear) as a name -> (3,) dict."""
    if not isinstance(value, Mapping) or not value:
        raise InputError(f"{where} must map marker names to [x, y, z] positions")
    out: dict[str, np.ndarray] = {}
    for name, pos in value.items():
        if not isinstance(name, str) or not _NAME.match(name):
            raise InputError(
                f"{where}: marker name {name!r} must be letters, digits, '_', '.' "
                "or '-', starting with a letter or digit"
            )
        if isinstance(pos, (str, bytes)) or not isinstance(pos, (Sequence, np.ndarray)):
            raise InputError(f"{where}: marker {name} must be [x, y, z], got {pos!r}")
        if len(pos) != 3:
            raise InputError(f"{where}: marker {name} must have 3 coordinates, got {len(pos)}")
        out[name] = check_data_bound(
            f"{where}: marker {name} coordinate",
            [check_finite(f"{where}: marker {name} coordinate", x) for x in pos],
        )
    if len(out) < 3:
        raise InputError(f"{where} has {len(out)} marker(s); a rigid fit needs at least 3")
    if _collinear(np.array(list(out.values()))):
        raise InputError(
            f"{where}: the markers lie on one line; a rigid fit needs 3 markers not on one line"
        )
    return out


def _collinear(points: np.ndarray) -> bool:
    centred = points - points.mean(axis=0)
    s = np.linalg.svd(centred, compute_uv=False)
    return bool(s[0] <= 0.0 or s[1] <= _COLLINEAR_RTOL * s[0])


def read_marker_definition(path: str | Path) -> MarkerDefinition:
    """Read a marker-definition JSON file (format in the module docstring).

    Parameters
    ----------
    path : str or path
        The JSON file.

    Returns
    -------
    MarkerDefinition
        Body-frame positions in metres and the scale of the xyzpts coordinates (m per unit).

    Raises
    ------
    InputError
        Not JSON, JSON nested deeper than :data:`~selfright.errors.JSON_MAX_DEPTH`, not an
        object, an unknown key, a missing or unknown unit, fewer than 3 markers, a position that
        is not 3 finite numbers within :data:`~selfright.errors.DATA_MAX`, or all markers on one
        line; a ``frame`` with
        an unknown type or key, or beside ``markers``; an ``extra`` point also defined.
    """
    path, text = _read_text(path, "marker definition")
    if not text.strip():
        raise InputError(f"marker definition {path.name} is empty")
    data = parse_json(text, f"marker definition {path.name}")
    if not isinstance(data, dict):
        raise InputError(f"marker definition {path.name} must be a JSON object")
    unknown = sorted(set(data) - set(_DEFINITION_KEYS))
    if unknown:
        raise InputError(
            f"marker definition has unknown key {unknown[0]!r}; valid keys: "
            f"{', '.join(_DEFINITION_KEYS)}"
        )
    extra = _extra(data.get("extra", []))
    if "frame" in data:
        return _frame_definition(data, extra)
    scale = _unit(data, "units", None)
    units = data["units"]
    xyz_scale = _unit(data, "xyzpts_units", units)
    if "markers" not in data:
        raise InputError("marker definition lacks the key 'markers' (or a 'frame')")
    positions = _body_positions(data["markers"], "marker definition markers")
    both = [n for n in extra if n in positions]
    if both:
        raise InputError(f"marker definition: {both[0]} is both a marker and an extra point")
    return MarkerDefinition({k: v * scale for k, v in positions.items()}, xyz_scale, None, extra)


def _extra(value: object) -> tuple[str, ...]:
    """The definition's ``extra`` list: unique point names."""
    if isinstance(value, (str, bytes)) or not isinstance(value, Sequence):
        raise InputError("marker definition extra must be a list of point names")
    for name in value:
        if not isinstance(name, str) or not _NAME.match(name):
            raise InputError(
                f"marker definition extra: point name {name!r} must be letters, digits, '_', "
                "'.' or '-', starting with a letter or digit"
            )
    if len(set(value)) != len(value):
        raise InputError("marker definition extra lists a point twice")
    return tuple(value)


def _frame_definition(data: Mapping[str, object], extra: tuple[str, ...]) -> MarkerDefinition:
    """A definition by ``frame`` (docs/tracking.md): a midline or a 3-point body frame."""
    if "markers" in data:
        raise InputError("marker definition gives both 'markers' and 'frame'; give one")
    if "units" not in data and "xyzpts_units" not in data:
        raise InputError(
            f"marker definition lacks the key 'xyzpts_units' (one of {', '.join(UNITS)})"
        )
    if "units" in data:
        _unit(data, "units", None)
    units = data.get("units")
    xyz_scale = _unit(data, "xyzpts_units", units if isinstance(units, str) else None)
    spec = data["frame"]
    if not isinstance(spec, Mapping) or spec.get("type") not in FRAME_TYPES:
        raise InputError(
            f"marker definition frame must be an object with type one of {', '.join(FRAME_TYPES)}"
        )
    kind = str(spec["type"])
    unknown = sorted(set(spec) - set(_FRAME_KEYS[kind]))
    if unknown:
        raise InputError(
            f"marker definition frame has unknown key {unknown[0]!r}; valid keys for "
            f"{kind}: {', '.join(_FRAME_KEYS[kind])}"
        )
    for key in _FRAME_KEYS[kind][1:]:
        value = spec.get(key)
        if key in ("mid", "dorsal") and value is None:
            continue
        if not isinstance(value, str) or (key != "dorsal" and not _NAME.match(value)):
            raise InputError(f"marker definition frame {key} must name a tracked point")
    frame: BodyFrame
    if kind == "midline":
        frame = MidlineFrame(
            spec["anterior"], spec["posterior"], spec.get("mid"), spec.get("dorsal", "vertical")
        )
    else:
        frame = PointsFrame(spec["origin"], spec["anterior"], spec["left"])
    both = [n for n in extra if n in frame.points]
    if both:
        raise InputError(f"marker definition: {both[0]} is both a frame point and an extra point")
    return MarkerDefinition({}, xyz_scale, frame, extra)


def fit_rigid(markers_world: object, markers_body: object) -> RigidFit:
    """Least-squares rigid fit (Kabsch) of body markers to observed markers, frame by frame.

    For each frame, with the markers whose three coordinates are finite,

    .. math:: \\min_{R, p} \\sum_i |R b_i + p - w_i|^2,

    solved by :meth:`~scipy.spatial.transform.Rotation.align_vectors` on the point sets centred
    on their centroids, then ``p = mean(w) - R mean(b)``.

    Parameters
    ----------
    markers_world : array_like, shape (n_frames, n_markers, 3)
        Observed positions in W (m), NaN where missing.
    markers_body : array_like, shape (n_markers, 3)
        The same markers in B (m).

    Returns
    -------
    RigidFit
        A frame with fewer than 3 finite markers, or with them on one line in B, is unfitted.
    """
    world = np.asarray(markers_world, dtype=float)
    body = np.asarray(markers_body, dtype=float)
    if world.ndim != 3 or world.shape[2] != 3:
        raise InputError(
            f"markers_world must have shape (n_frames, n_markers, 3), got {world.shape}"
        )
    if body.shape != (world.shape[1], 3):
        raise InputError(f"markers_body must have shape ({world.shape[1]}, 3), got {body.shape}")
    if not np.all(np.isfinite(body)):
        raise InputError("markers_body must contain only finite numbers")
    if np.any(np.isinf(world)):
        raise InputError("markers_world must be finite or NaN (missing), got inf")
    check_data_bound("markers_body", body)
    check_data_bound("markers_world", world)
    n_frames = world.shape[0]
    quat = np.full((n_frames, 4), np.nan)
    position = np.full((n_frames, 3), np.nan)
    rms = np.full(n_frames, np.nan)
    used = np.all(np.isfinite(world), axis=2)
    fitted = np.zeros(n_frames, dtype=bool)
    previous = None
    degenerate: dict[bytes, bool] = {}  # per set of visible markers: too few or on one line
    for f in range(n_frames):
        valid = used[f]
        key = valid.tobytes()
        if key not in degenerate:
            degenerate[key] = bool(valid.sum() < 3 or _collinear(body[valid]))
        if degenerate[key]:
            continue
        b, w = body[valid], world[f, valid]
        cb, cw = b.mean(axis=0), w.mean(axis=0)
        with warnings.catch_warnings():
            # A poorly defined rotation (observed points nearly on a line) shows in the residual.
            warnings.simplefilter("ignore", UserWarning)
            rot, _ = Rotation.align_vectors(w - cw, b - cb)
        q = orientation.quat_from_rotation(rot)
        if previous is not None and np.dot(q, previous) < 0.0:
            q = -q  # keep the quaternion sign continuous from frame to frame
        previous = q
        p = cw - rot.apply(cb)
        quat[f], position[f] = q, p
        rms[f] = math.sqrt(float(np.mean(np.sum((rot.apply(b) + p - w) ** 2, axis=1))))
        fitted[f] = True
    return RigidFit(quat, position, rms, used.sum(axis=1), fitted)


def pose_series_from_markers(
    markers_world: object,
    names: Sequence[str],
    body_positions: Mapping[str, object],
    fps: float,
    *,
    t_open_start: float | None = None,
    t_open_end: float | None = None,
    t_first_frame: float = 0.0,
    gaps: str = "interpolate",
) -> TrackedTrial:
    """Fit every frame of a marker trajectory and return the trial's pose series (docs/trials.md).

    Parameters
    ----------
    markers_world : array_like, shape (n_frames, n_markers, 3)
        Observed marker positions in W (m), NaN where missing.
    names : sequence of str, length n_markers
        Marker names, each a key of ``body_positions``.
    body_positions : mapping of str to (3,) array_like
        Marker positions in B (m).
    fps : float
        Frame rate (frames/s), in (0, :data:`FPS_MAX`].
    t_open_start, t_open_end : float, optional
        Opening interval (s, on the frames' time base), within the recording: from the first to
        the last frame. Defaults: the first frame; the start.
    t_first_frame : float
        Time of frame 0 (s).
    gaps : {"interpolate", "drop"}
        What to do with unfitted frames (module docstring).

    Returns
    -------
    TrackedTrial
        Markers that do not match the definition (:func:`check_marker_scale`) raise
        :class:`InputError`, naming the likely unit mistake.
    """
    world, names, fps, t_first = _checked_tracks(markers_world, names, fps, t_first_frame, gaps)
    unknown = [n for n in names if n not in body_positions]
    if unknown:
        raise InputError(
            f"marker {unknown[0]} is not in the marker definition (defined: "
            f"{', '.join(body_positions)})"
        )
    body = np.array([np.asarray(body_positions[n], dtype=float) for n in names])
    fit = fit_rigid(world, body)
    _check_fitted_frames(fit, "3 or more markers not on one line")
    check_marker_scale(world, body, fit)
    return _tracked_trial(fit, fps, t_first, t_open_start, t_open_end, gaps, "rigid")


def _checked_tracks(
    markers_world: object, names: Sequence[str], fps: float, t_first_frame: float, gaps: str
) -> tuple[np.ndarray, tuple[str, ...], float, float]:
    """The tracked positions as an array of shape (n_frames, n_names, 3), the names, the frame
    rate and the time of frame 0, each checked (:class:`InputError` otherwise)."""
    fps = check_range("fps", fps, 0.0, FPS_MAX, lo_open=True, unit="frames/s")
    t_first = check_finite("t_first_frame", t_first_frame, "s")
    check_choice("gaps", gaps, GAPS)
    world = np.asarray(markers_world, dtype=float)
    names = tuple(names)
    if world.ndim != 3 or world.shape[1:] != (len(names), 3):
        raise InputError(
            f"markers_world must have shape (n_frames, {len(names)}, 3), got {world.shape}"
        )
    return world, names, fps, t_first


def _check_fitted_frames(fit: RigidFit, what: str) -> None:
    good = int(np.count_nonzero(fit.fitted))
    if good < 2:
        raise InputError(
            f"only {good} frame(s) have {what}; the trial needs at least 2 fitted frames"
        )


def _tracked_trial(
    fit: RigidFit,
    fps: float,
    t_first: float,
    t_open_start: float | None,
    t_open_end: float | None,
    gaps: str,
    body_frame: str,
) -> TrackedTrial:
    """The pose series of the fitted frames, gaps interpolated or dropped (module docstring)."""
    good = np.nonzero(fit.fitted)[0]
    t_all = t_first + np.arange(len(fit.fitted)) / fps
    start, end = _opening_times(t_open_start, t_open_end, float(t_all[0]), float(t_all[-1]))
    if gaps == "interpolate":
        frames = np.arange(good[0], good[-1] + 1)
    else:
        frames = good
    unfitted = set(fit.unfitted_frames)
    interpolated = tuple(int(f) for f in frames if f in unfitted)
    dropped = tuple(sorted(unfitted - set(interpolated)))
    t = t_all[frames]
    rot = Slerp(t_all[good], orientation.rotation_from_quat(fit.quat[good]))(t)
    quat = orientation.quat_from_rotation(rot)
    quat[np.isin(frames, good)] = fit.quat[frames[np.isin(frames, good)]]
    position = np.column_stack([np.interp(t, t_all[good], fit.position[good, j]) for j in range(3)])
    series = PoseSeries(t=t, position=position, quat=quat, t_open_start=start, t_open_end=end)
    return TrackedTrial(series, fit, frames, interpolated, dropped, body_frame)


def pose_series_from_frame(
    markers_world: object,
    names: Sequence[str],
    frame: BodyFrame,
    fps: float,
    *,
    t_open_start: float | None = None,
    t_open_end: float | None = None,
    t_first_frame: float = 0.0,
    gaps: str = "interpolate",
) -> TrackedTrial:
    """The pose series of a body frame built from tracked points (docs/tracking.md).

    Parameters
    ----------
    markers_world : array_like, shape (n_frames, n_markers, 3)
        Tracked points in W (m), NaN where missing.
    names : sequence of str, length n_markers
        Their names; the frame's points must be among them, other points are ignored.
    frame : MidlineFrame or PointsFrame
        How the body frame is built (:mod:`selfright.trials.body_frames`).
    fps : float
        Frame rate (frames/s), in (0, :data:`FPS_MAX`].
    t_open_start, t_open_end : float, optional
        Opening interval (s), as for :func:`pose_series_from_markers`.
    t_first_frame : float
        Time of frame 0 (s).
    gaps : {"interpolate", "drop"}
        What to do with unfitted frames (module docstring).

    Returns
    -------
    TrackedTrial
        ``fit.rms_residual`` is 0 in every fitted frame: a frame built from points has no
        residual.
    """
    world, names, fps, t_first = _checked_tracks(markers_world, names, fps, t_first_frame, gaps)
    if np.any(np.isinf(world)):
        raise InputError("markers_world must be finite or NaN (missing), got inf")
    quat, position, fitted = frame_poses(world, names, frame)
    index = [names.index(p) for p in frame.points]
    used = np.all(np.isfinite(world[:, index]), axis=2).sum(axis=1)
    rms = np.where(fitted, 0.0, np.nan)
    fit = RigidFit(quat, position, rms, used, fitted)
    kind = "midline" if isinstance(frame, MidlineFrame) else "points"
    _check_fitted_frames(fit, f"the {kind} frame's points ({', '.join(frame.points)}) defined")
    return _tracked_trial(fit, fps, t_first, t_open_start, t_open_end, gaps, kind)


def _opening_times(
    t_open_start: float | None, t_open_end: float | None, t_first: float, t_last: float
) -> tuple[float, float]:
    """The opening interval (s), checked to lie within the recording [t_first, t_last]."""
    start = t_first
    if t_open_start is not None:
        start = check_range("t_open_start", t_open_start, t_first, t_last, unit="s")
    if t_open_end is None:
        return start, start
    return start, check_range("t_open_end", t_open_end, start, t_last, unit="s")


def check_marker_scale(world: np.ndarray, body: np.ndarray, fit: RigidFit) -> None:
    """Refuse tracked markers whose scale or fit does not match their definition.

    Parameters
    ----------
    world : ndarray, shape (n_frames, n_markers, 3)
        Observed positions (m, as declared), NaN where missing.
    body : ndarray, shape (n_markers, 3)
        The definition's positions in B (m).
    fit : RigidFit
        :func:`fit_rigid` of the two.

    Raises
    ------
    InputError
        If the median tracked distance between two markers is more than
        :data:`SCALE_TOLERANCE` times the defined one (or less than its inverse), naming the
        likely unit mistake when the factor is near a power of ten (1000: mm data declared
        as m); or if the median RMS residual exceeds :data:`RMS_MAX_FRACTION` of the marker
        set's size.
    """
    i, j = np.triu_indices(body.shape[0], k=1)
    defined = np.linalg.norm(body[i] - body[j], axis=1)
    keep = defined > 0.0
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", RuntimeWarning)  # a pair never seen together: NaN
        tracked = np.nanmedian(np.linalg.norm(world[:, i] - world[:, j], axis=2), axis=0)
    ratios = tracked[keep] / defined[keep]
    ratios = ratios[np.isfinite(ratios)]
    factor = float(np.median(ratios)) if ratios.size else 1.0
    if not 1.0 / SCALE_TOLERANCE <= factor <= SCALE_TOLERANCE:
        k = round(math.log10(factor)) if factor > 0.0 else 0
        likely = _UNIT_MISTAKES.get(k) if abs(math.log10(max(factor, 1e-300)) - k) < 0.2 else None
        hint = f"likely {likely}" if likely else "the markers do not match the definition"
        raise InputError(
            f"the tracked distances between markers are {factor:.4g} times the marker "
            f"definition's: {hint}; check units and xyzpts_units in the marker definition"
        )
    size = math.sqrt(float(np.mean(np.sum((body - body.mean(axis=0)) ** 2, axis=1))))
    rms = float(np.median(fit.rms_residual[fit.fitted]))
    if rms > RMS_MAX_FRACTION * size:
        raise InputError(
            f"the rigid fit's median RMS residual, {rms * 1e3:.4g} mm, is "
            f"{100 * rms / size:.3g}% of the marker set's size ({size * 1e3:.4g} mm), more than "
            f"{100 * RMS_MAX_FRACTION:g}%: the markers do not move as the marker definition "
            "says (marker names, positions or units)"
        )


def read_tracking(
    xyzpts_path: str | Path,
    marker_definition_path: str | Path,
    fps: float,
    *,
    t_open_start: float | None = None,
    t_open_end: float | None = None,
    t_first_frame: float = 0.0,
    gaps: str = "interpolate",
) -> TrackedTrial:
    """Read a tracked trial from its files and fit its poses (docs/trials.md).

    The xyzpts coordinates are scaled to metres by the definition's ``xyzpts_units``.

    Parameters
    ----------
    xyzpts_path : str or path
        The DLTdv-style marker CSV (module docstring), coordinates in W.
    marker_definition_path : str or path
        The marker-definition JSON (module docstring), positions in B.
    fps : float
        Frame rate (frames/s), in (0, :data:`FPS_MAX`].
    t_open_start, t_open_end : float, optional
        Opening interval (s, on the frames' time base), within the recording. Defaults: the
        first frame; the start.
    t_first_frame : float
        Time of frame 0 (s).
    gaps : {"interpolate", "drop"}
        What to do with unfitted frames (module docstring).

    Returns
    -------
    TrackedTrial
        As :func:`pose_series_from_markers` returns it.
    """
    fps = check_range("fps", fps, 0.0, FPS_MAX, lo_open=True, unit="frames/s")
    names, positions = read_xyzpts(xyzpts_path, min_markers=1)
    definition = read_marker_definition(marker_definition_path)
    defined = definition.frame.points if definition.frame else tuple(definition.body_positions)
    undefined = [n for n in names if n not in defined and n not in definition.extra]
    if undefined and definition.frame is not None:
        raise InputError(
            f"point {undefined[0]} of the xyzpts file is neither a frame point nor an extra "
            "point of the marker definition"
        )
    keep = [i for i, n in enumerate(names) if n not in definition.extra]
    names = tuple(names[i] for i in keep)
    positions = positions[:, keep]
    if definition.frame is not None:
        return pose_series_from_frame(
            positions * definition.xyzpts_scale,
            names,
            definition.frame,
            fps,
            t_open_start=t_open_start,
            t_open_end=t_open_end,
            t_first_frame=t_first_frame,
            gaps=gaps,
        )
    if len(names) < 3:
        raise InputError(f"xyzpts file has {len(names)} marker(s); a rigid fit needs at least 3")
    return pose_series_from_markers(
        positions * definition.xyzpts_scale,
        names,
        definition.body_positions,
        fps,
        t_open_start=t_open_start,
        t_open_end=t_open_end,
        t_first_frame=t_first_frame,
        gaps=gaps,
    )


def virtual_markers(
    series: PoseSeries,
    body_positions: Mapping[str, object],
    noise_std: float = 0.0,
    seed: int = 0,
) -> np.ndarray:
    """World positions of body-fixed markers along a pose series, with optional noise (docs/trials.md).

    .. math:: w_{k,i} = R_k b_i + p_k + \\epsilon_{k,i}, \\quad
              \\epsilon \\sim \\mathcal{N}(0, \\sigma^2 I_3)

    Parameters
    ----------
    series : PoseSeries
        The trial, one marker frame per sample (see :func:`selfright.trials.analysis.resample` for a
        camera's frame rate).
    body_positions : mapping of str to (3,) array_like
        Marker positions in B (m); 3 or more, not on one line.
    noise_std : float
        Standard deviation sigma of the Gaussian noise on each coordinate (m), >= 0.
    seed : int
        Seed of the noise generator (``numpy.random.default_rng``).

    Returns
    -------
    ndarray, shape (n_frames, n_markers, 3)
        In the order of ``body_positions``.
    """
    sigma = check_range("noise_std", noise_std, 0.0, None, unit="m")
    if series.error is not None:
        raise InputError("cannot place markers along a series with a health error")
    body = np.array(list(_body_positions(body_positions, "body_positions").values()))
    rot = series.rotation
    markers = np.stack([rot.apply(b) for b in body], axis=1) + series.position[:, None, :]
    if sigma > 0.0:
        markers = markers + np.random.default_rng(seed).normal(0.0, sigma, markers.shape)
    return markers


def _write_atomic(path: str | Path, text: str) -> Path:
    path = Path(path)
    if not path.parent.is_dir():
        raise InputError(f"cannot write {path.name}: folder {path.parent} does not exist")
    try:
        return write_atomic(path, text)
    except OSError as exc:
        raise InputError(f"cannot write {path}: {exc.strerror}") from None


def _format(x: float) -> str:
    return "NaN" if math.isnan(x) else repr(float(x))


def write_xyzpts(
    path: str | Path,
    marker_positions_world: object,
    names: Sequence[str],
    *,
    min_markers: int = 3,
) -> Path:
    """Write marker trajectories as a DLTdv-style ``xyzpts.csv`` (docs/trials.md), atomically.

    Parameters
    ----------
    path : path
        The CSV file to write.
    marker_positions_world : array_like, shape (n_frames, n_markers, 3)
        Positions in W (m); NaN for a missing marker, written as ``NaN``.
    names : sequence of str, length n_markers
        Unique marker names (letters, digits, ``_ . -``), ``min_markers`` or more.
    min_markers : int
        Fewest markers: 3 for a rigid fit, fewer for points a body frame is built from
        (docs/tracking.md).

    Returns
    -------
    Path
        ``path``. Floats are written with ``repr``, so reading back gives the same numbers.
    """
    pos = np.asarray(marker_positions_world, dtype=float)
    names = tuple(names)
    if pos.ndim != 3 or pos.shape[2] != 3 or pos.shape[0] < 1:
        raise InputError(
            f"marker_positions_world must have shape (n_frames, n_markers, 3) "
            f"with n_frames >= 1, got {pos.shape}"
        )
    if pos.shape[1] != len(names):
        raise InputError(f"names must have one name per marker ({pos.shape[1]}), got {len(names)}")
    if len(names) < min_markers:
        raise InputError(
            f"names has {len(names)} marker(s); a rigid fit needs at least {min_markers}"
        )
    for name in names:
        if not isinstance(name, str) or not _NAME.match(name):
            raise InputError(
                f"marker name {name!r} must be letters, digits, '_', '.' or '-', "
                "starting with a letter or digit"
            )
    if len(set(names)) != len(names):
        raise InputError("names must be unique")
    if np.any(np.isinf(pos)):
        raise InputError("marker_positions_world must be finite or NaN (missing), got inf")
    lines = [",".join(f"{n}_{a}" for n in names for a in "XYZ")]
    lines += [",".join(_format(x) for x in frame.ravel()) for frame in pos]
    return _write_atomic(path, "\n".join(lines) + "\n")


def write_marker_definition(path: str | Path, body_positions: Mapping[str, object]) -> Path:
    """Write a marker-definition JSON file (module docstring), in metres, atomically.

    Parameters
    ----------
    path : path
        The JSON file to write.
    body_positions : mapping of str to (3,) array_like
        Marker positions in B (m): 3 or more, finite, not on one line.
    """
    positions = _body_positions(body_positions, "body_positions")
    doc = {
        "format": FORMAT,
        "units": "m",
        "xyzpts_units": "m",
        "markers": {k: [float(x) for x in v] for k, v in positions.items()},
    }
    return _write_atomic(path, json.dumps(doc, indent=2) + "\n")


def body_markers(m: Morphology) -> dict[str, np.ndarray]:
    """Four markers on the body box of morphology ``m``, in B (m), not on one plane.

    Three on the dorsal face of the box (front left, front right, rear left) and one at the rear
    right of its ventral face, named ``pt1`` to ``pt4``: a marker set for virtual tracking that
    the wings never carry.

    Parameters
    ----------
    m : Morphology
        Its body box (``l_body``, ``w_body``, ``h_body``, m) places the markers.
    """
    if not isinstance(m, Morphology):
        raise InputError(f"m must be a Morphology, got {type(m).__name__}")
    l, w, h = m.l_body, m.w_body / 2.0, m.h_body
    return {
        "pt1": np.array([0.0, w, h]),
        "pt2": np.array([0.0, -w, h]),
        "pt3": np.array([-l, w, h]),
        "pt4": np.array([-l, -w, 0.0]),
    }
