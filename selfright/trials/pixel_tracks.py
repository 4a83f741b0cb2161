"""Pixel tracks of calibrated cameras and their DLT coefficients: readers and writers (docs/tracking.md).

Three file kinds, as labs publish them:

* **DeepLabCut per-camera CSV** (``format="dlc"``), one file per camera. Either with no header,
  two columns ``u, v`` (px) per tracked point in a known order, one row per frame; or with
  DeepLabCut's header rows (``scorer``, optionally ``individuals``, ``bodyparts``, ``coords``),
  a frame-index column first and ``x, y, likelihood`` per body part. Cells whose likelihood is
  below ``min_likelihood`` are taken as not seen.
* **DLTdv ``xypts.csv``** (``format="dltdv"``), all cameras in one file: a header
  ``pt1_cam1_X, pt1_cam1_Y, pt1_cam2_X, ...`` and one row per frame.
* **DLT coefficients**: a CSV of 11 rows, one column per camera, optionally with one header row
  of camera names.

An empty cell or ``NaN`` is a point not seen in that frame. Every reader raises a one-line
:class:`~selfright.errors.InputError` for a malformed file.
"""

from __future__ import annotations

import csv
import io
import math
import re
from collections.abc import Sequence
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from selfright.atomic import write_atomic
from selfright.errors import DATA_MAX, InputError, check_choice, check_data_bound, check_range
from selfright.trials.dlt import N_COEFFICIENTS

FORMATS = ("dlc", "dltdv")
"""The pixel-track formats :func:`read_camera_files` reads."""

_DLTDV_COLUMN = re.compile(r"^(?P<point>.+)_cam(?P<camera>[0-9]+)_(?P<axis>[XY])$")
_NAME = re.compile(r"^[A-Za-z0-9][A-Za-z0-9_.\-]*$")


@dataclass(frozen=True, eq=False)  # holds arrays, so == is identity
class PixelTracks:
    """Tracked points of every camera of a recording (docs/tracking.md).

    Attributes
    ----------
    names : tuple of str
        Point names, in order.
    pixels : ndarray, shape (n_cameras, n_frames, n_points, 2)
        ``(u, v)`` (px), NaN where a camera did not see a point.
    """

    names: tuple[str, ...]
    pixels: np.ndarray  # (n_cameras, n_frames, n_points, 2) px, NaN where not seen


def _rows(path: str | Path, what: str) -> tuple[Path, list[list[str]]]:
    """The CSV rows of ``path``, trailing blank rows removed; refuses a missing or empty file."""
    path = Path(path)
    try:
        text = path.read_text(encoding="utf-8-sig")
    except FileNotFoundError:
        raise InputError(f"{what} not found: {path}") from None
    except IsADirectoryError:
        raise InputError(f"{what} {path} is a folder, not a file") from None
    except (OSError, UnicodeDecodeError) as exc:
        raise InputError(f"{what} {path} cannot be read as text ({type(exc).__name__})") from None
    rows = list(csv.reader(io.StringIO(text)))
    while rows and not any(cell.strip() for cell in rows[-1]):
        rows.pop()
    if not rows:
        raise InputError(f"{what} {path.name} is empty")
    return path, rows


def _number(cell: str, where: str) -> float:
    text = cell.strip()
    if not text:
        return math.nan
    try:
        x = float(text)
    except ValueError:
        raise InputError(f"{where}: non-numeric cell {text[:20]!r}") from None
    if math.isinf(x):
        raise InputError(f"{where}: infinite value {text!r}")
    if abs(x) > DATA_MAX:
        check_data_bound(where, x)
    return x


def _table(rows: list[list[str]], first_line: int, width: int, what: str) -> np.ndarray:
    """The numeric rows (lines from ``first_line``, 1-based) as an array of shape (n, width)."""
    out = np.empty((len(rows), width))
    for k, row in enumerate(rows):
        line = first_line + k
        if len(row) != width:
            if not any(cell.strip() for cell in row):
                raise InputError(f"{what} line {line} is blank; every frame needs a row")
            raise InputError(f"{what} line {line} has {len(row)} cells, expected {width}")
        for j, cell in enumerate(row):
            out[k, j] = _number(cell, f"{what} line {line}, column {j + 1}")
    return out


def _is_numeric_row(row: list[str]) -> bool:
    try:
        [float(c) for c in row if c.strip()]
    except ValueError:
        return False
    return True


def _names(points: Sequence[str] | None, count: int, what: str) -> tuple[str, ...]:
    """``points`` checked against ``count`` points, or ``pt1 ... ptN``."""
    if points is None:
        return tuple(f"pt{i + 1}" for i in range(count))
    names = tuple(points)
    for name in names:
        if not isinstance(name, str) or not _NAME.match(name):
            raise InputError(
                f"point name {name!r} must be letters, digits, '_', '.' or '-', "
                "starting with a letter or digit"
            )
    if len(set(names)) != len(names):
        raise InputError("point names must be unique")
    if len(names) != count:
        raise InputError(f"{what} has {count} point(s), but {len(names)} point name(s) are given")
    return names


def read_dlc_csv(
    path: str | Path, points: Sequence[str] | None = None, min_likelihood: float = 0.0
) -> tuple[tuple[str, ...], np.ndarray]:
    """Read one camera's DeepLabCut CSV, with or without its header rows (module docstring).

    Parameters
    ----------
    path : str or path
        The CSV file.
    points : sequence of str, optional
        Without a header: the names of the points, in column order (default ``pt1 ...``).
        With a header: the body parts to keep, in this order (default all, as in the file).
    min_likelihood : float
        With a header: cells with a likelihood below this, in [0, 1], are not seen (NaN).

    Returns
    -------
    names : tuple of str
    pixels : ndarray, shape (n_frames, n_points, 2)
        ``(u, v)`` in px, NaN where not seen.
    """
    p_min = check_range("min_likelihood", min_likelihood, 0.0, 1.0)
    path, rows = _rows(path, "DeepLabCut file")
    what = f"DeepLabCut file {path.name}"
    if rows[0] and rows[0][0].strip().lower() == "scorer":
        return _read_dlc_with_header(rows, points, p_min, what)
    if any(_DLTDV_COLUMN.match(c.strip()) for c in rows[0]):
        raise InputError(f"{what} has a DLTdv header (ptN_camK_X); use the format dltdv")
    if not _is_numeric_row(rows[0]):
        raise InputError(
            f"{what} line 1 is neither numbers nor a DeepLabCut header (scorer, bodyparts, coords)"
        )
    width = len(rows[0])
    if width % 2:
        raise InputError(
            f"{what} has {width} columns; a file without a header has 2 (u, v) per point"
        )
    table = _table(rows, 1, width, what)
    names = _names(points, width // 2, what)
    return names, table.reshape(len(rows), width // 2, 2)


def _read_dlc_with_header(
    rows: list[list[str]], points: Sequence[str] | None, p_min: float, what: str
) -> tuple[tuple[str, ...], np.ndarray]:
    """The DeepLabCut layout: header rows up to ``coords``, then index, x, y, likelihood ..."""
    labels = [row[0].strip().lower() if row else "" for row in rows[:5]]
    if "coords" not in labels or "bodyparts" not in labels:
        raise InputError(f"{what}: a DeepLabCut header needs the rows bodyparts and coords")
    n_header = labels.index("coords") + 1
    width = len(rows[0])
    for k in range(n_header):
        if len(rows[k]) != width:
            raise InputError(f"{what} line {k + 1} has {len(rows[k])} cells, expected {width}")
    parts = [c.strip() for c in rows[labels.index("bodyparts")]]
    coords = [c.strip().lower() for c in rows[n_header - 1]]
    individuals = None
    if "individuals" in labels[:n_header]:
        individuals = [c.strip() for c in rows[labels.index("individuals")]]
    columns: dict[str, dict[str, int]] = {}
    for j in range(1, width):
        name = parts[j] if individuals is None else f"{individuals[j]}_{parts[j]}"
        if coords[j] not in ("x", "y", "likelihood"):
            raise InputError(
                f"{what}: coords column {j + 1} is {coords[j]!r}, not x, y or likelihood"
            )
        columns.setdefault(name, {})[coords[j]] = j
    for name, axes in columns.items():
        if "x" not in axes or "y" not in axes:
            raise InputError(f"{what}: body part {name} lacks its x or y column")
    names = tuple(columns) if points is None else tuple(points)
    unknown = [n for n in names if n not in columns]
    if unknown:
        raise InputError(
            f"{what} has no body part {unknown[0]!r} (body parts: {', '.join(columns)})"
        )
    data = rows[n_header:]
    if not data:
        raise InputError(f"{what} has a header but no data rows")
    table = _table(data, n_header + 1, width, what)
    pixels = np.stack(
        [table[:, [columns[n]["x"], columns[n]["y"]]] for n in _names(names, len(names), what)],
        axis=1,
    )
    for i, name in enumerate(names):
        if "likelihood" in columns[name]:
            low = ~(table[:, columns[name]["likelihood"]] >= p_min)
            pixels[low, i] = np.nan
    return names, pixels


def read_dltdv_xypts(
    path: str | Path, points: Sequence[str] | None = None
) -> tuple[tuple[str, ...], np.ndarray]:
    """Read a DLTdv ``xypts.csv``: every camera's pixels (module docstring).

    Parameters
    ----------
    path : str or path
        The CSV file, header ``pt1_cam1_X, pt1_cam1_Y, ...``.
    points : sequence of str, optional
        New names of the file's points, in their order (default: the file's names).

    Returns
    -------
    names : tuple of str
    pixels : ndarray, shape (n_cameras, n_frames, n_points, 2)
        ``(u, v)`` in px, NaN where not seen.
    """
    path, rows = _rows(path, "DLTdv xypts file")
    what = f"DLTdv xypts file {path.name}"
    header = [c.strip() for c in rows[0]]
    columns: dict[str, dict[tuple[int, str], int]] = {}
    for j, cell in enumerate(header):
        match = _DLTDV_COLUMN.match(cell)
        if match is None:
            raise InputError(
                f"{what}: header column {j + 1} {cell[:30]!r} is not of the form ptN_camK_X or "
                "ptN_camK_Y"
            )
        key = (int(match["camera"]), match["axis"])
        if key in columns.setdefault(match["point"], {}):
            raise InputError(f"{what}: header has column {cell} twice")
        columns[match["point"]][key] = j
    cameras = sorted({cam for axes in columns.values() for cam, _ in axes})
    if cameras != list(range(1, len(cameras) + 1)):
        raise InputError(f"{what}: cameras must be numbered 1, 2, ...; got {cameras}")
    for point, axes in columns.items():
        for cam in cameras:
            for axis in "XY":
                if (cam, axis) not in axes:
                    raise InputError(f"{what}: header lacks column {point}_cam{cam}_{axis}")
    data = rows[1:]
    if not data:
        raise InputError(f"{what} has a header but no data rows")
    table = _table(data, 2, len(header), what)
    index = np.array(
        [[[axes[(cam, a)] for a in "XY"] for axes in columns.values()] for cam in cameras]
    )
    names = tuple(columns) if points is None else _names(points, len(columns), what)
    return names, table[:, index].transpose(1, 0, 2, 3)


def read_camera_files(
    paths: Sequence[str | Path],
    fmt: str = "dlc",
    points: Sequence[str] | None = None,
    min_likelihood: float = 0.0,
) -> PixelTracks:
    """Read the pixel tracks of every camera, in the order of ``paths`` (docs/tracking.md).

    Parameters
    ----------
    paths : sequence of path
        ``dlc``: one file per camera. ``dltdv``: one or more ``xypts.csv`` files, whose cameras
        are taken in order.
    fmt : {"dlc", "dltdv"}
        The file format (module docstring).
    points : sequence of str, optional
        Point names (:func:`read_dlc_csv`, :func:`read_dltdv_xypts`).
    min_likelihood : float
        DeepLabCut likelihood below which a cell is not seen, in [0, 1].

    Returns
    -------
    PixelTracks
        Every file must hold the same points and the same number of frames.
    """
    check_choice("format", fmt, FORMATS)
    if not paths:
        raise InputError("give at least one camera file")
    per_camera: list[np.ndarray] = []
    names: tuple[str, ...] | None = None
    for i, path in enumerate(paths):
        if fmt == "dlc":
            got, pixels = read_dlc_csv(path, points, min_likelihood)
            stack = pixels[None]
        else:
            got, stack = read_dltdv_xypts(path, points)
        if names is not None and got != names:
            raise InputError(
                f"camera file {i + 1} has the points {', '.join(got)}, camera file 1 has "
                f"{', '.join(names)}"
            )
        if per_camera and stack.shape[1] != per_camera[0].shape[1]:
            raise InputError(
                f"camera file {i + 1} has {stack.shape[1]} frames, camera file 1 has "
                f"{per_camera[0].shape[1]}; every camera needs the same frames"
            )
        names = got
        per_camera.append(stack)
    assert names is not None
    return PixelTracks(names, np.concatenate(per_camera, axis=0))


def read_dlt_csv(path: str | Path) -> np.ndarray:
    """Read DLT coefficients: 11 rows, one column per camera, optional header row (module docstring).

    Parameters
    ----------
    path : str or path
        The CSV file.

    Returns
    -------
    ndarray, shape (n_cameras, 11)
        Not yet checked for singular cameras (:func:`selfright.trials.dlt.check_dlt`).
    """
    path, rows = _rows(path, "DLT coefficient file")
    what = f"DLT coefficient file {path.name}"
    first = 0 if _is_numeric_row(rows[0]) else 1
    data = rows[first:]
    if not data:
        raise InputError(f"{what} has a header but no coefficients")
    width = len(data[0])
    if len(data) != N_COEFFICIENTS:
        hint = "; give one column per camera" if width == N_COEFFICIENTS else ""
        raise InputError(f"{what} has {len(data)} rows of coefficients, expected 11{hint}")
    table = _table(data, first + 1, width, what)
    if not np.all(np.isfinite(table)):
        raise InputError(f"{what} has an empty or NaN coefficient")
    return table.T.copy()


def _write_csv(path: str | Path, lines: list[str]) -> Path:
    path = Path(path)
    if not path.parent.is_dir():
        raise InputError(f"cannot write {path.name}: folder {path.parent} does not exist")
    return write_atomic(path, "\n".join(lines) + "\n")


def _cell(x: float) -> str:
    return "NaN" if math.isnan(x) else repr(float(x))


def write_dlc_csv(path: str | Path, pixels: object) -> Path:
    """Write one camera's pixels as a DeepLabCut CSV without header rows, atomically.

    Parameters
    ----------
    path : str or path
        The CSV file; its folder must exist.
    pixels : array_like, shape (n_frames, n_points, 2)
        ``(u, v)`` (px), NaN where not seen (written ``NaN``).

    Returns
    -------
    Path
        ``path``; floats are written with ``repr``, so reading back gives the same numbers.
    """
    uv = np.asarray(pixels, dtype=float)
    if uv.ndim != 3 or uv.shape[2] != 2 or uv.shape[0] < 1:
        raise InputError(f"pixels must have shape (n_frames >= 1, n_points, 2), got {uv.shape}")
    return _write_csv(path, [",".join(_cell(x) for x in frame.ravel()) for frame in uv])


def write_dlt_csv(path: str | Path, coefficients: object) -> Path:
    """Write DLT coefficients as 11 rows, one column per camera, with a header row, atomically.

    Parameters
    ----------
    path : str or path
        The CSV file; its folder must exist.
    coefficients : array_like, shape (n_cameras, 11)
        ``L1 ... L11`` of each camera.

    Returns
    -------
    Path
        ``path``; the header is ``cam1, cam2, ...``.
    """
    L = np.asarray(coefficients, dtype=float)
    if L.ndim != 2 or L.shape[1] != N_COEFFICIENTS:
        raise InputError(f"coefficients must have shape (n_cameras, 11), got {L.shape}")
    lines = [",".join(f"cam{c + 1}" for c in range(L.shape[0]))]
    lines += [",".join(_cell(x) for x in row) for row in L.T]
    return _write_csv(path, lines)
