"""IMU orientation series: quaternion files in, a body-pose series out (docs/tracking.md).

A robot's IMU gives its own orientation, a unit quaternion from the IMU frame I to the world
frame W, at some tens of samples per second. Three file kinds are read:

* **CSV** with a header row: a time column (s, named by ``time_column``, default ``t``) and the
  four quaternion components in the next four columns, scalar first (``wxyz``: ``t, qw, qx, qy,
  qz``) or scalar last (``xyzw``), as ``quat_order`` says. Columns after them (servo commands,
  ...) are ignored. If the four columns are named ``qw, qx, qy, qz`` (or ``w, x, y, z``) in an
  order that contradicts ``quat_order``, the file is refused.
* **Parquet**, the same columns.
* **MATLAB v7.3 / HDF5** (``.mat``, ``.h5``, ``.hdf5``; read by h5py, the ``hdf5`` extra): a 2-D
  dataset (``dataset``, default ``quat``) whose shorter axis holds the components. With
  ``time_column`` a number k (default 0), component k is the time and the next four the
  quaternion; with ``time_column`` a name, that dataset of the file holds the time and the
  first four components are the quaternion. A ROS bag converted to MATLAB often holds ``quat``
  of shape (6, N) as h5py reads it: rows t, x, y, z, w, unix time, read with
  ``quat_order="xyzw"`` and ``time_column="0"``.

The IMU is mounted on the body by a fixed rotation ``R_BI`` (IMU-frame vectors to body-frame
vectors), so the body orientation is ``R_WB = R_WI R_BI^T``. It is given as a quaternion or as
roll, pitch and yaw, ``R_BI = R_z(yaw) R_y(pitch) R_x(roll)``. An IMU that reads identity while
the robot lies upside down has ``R_BI = R_x(180 deg)``.

Every quaternion must have unit length to within :data:`UNIT_TOLERANCE` (a wrong component
order or column is caught this way) and is then normalised; time must increase strictly. The
series has no positions: the analysis gets a body fixed at the origin, so metrics that need
positions, the CoM, energies or power are undefined.
"""

from __future__ import annotations

import csv
import io
import math
from collections.abc import Sequence
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np
from scipy.spatial.transform import Rotation

from selfright.atomic import write_atomic
from selfright.errors import (
    DATA_MAX,
    InputError,
    check_choice,
    check_data_bound,
    check_range,
)
from selfright.geometry import orientation
from selfright.trials.analysis import PoseSeries

QUAT_ORDERS = ("wxyz", "xyzw")
"""Component orders of a quaternion in a file: scalar first or scalar last."""

UNIT_TOLERANCE = 1e-3
"""Largest ``| |q| - 1 |`` of a quaternion read from a file."""

SUFFIXES = {
    ".csv": "csv",
    ".parquet": "parquet",
    ".pq": "parquet",
    ".mat": "hdf5",
    ".h5": "hdf5",
    ".hdf5": "hdf5",
}
"""File suffixes and the kind of file each names."""

_COMPONENT_NAMES = ({"qw": "w", "qx": "x", "qy": "y", "qz": "z"}, {c: c for c in "wxyz"})


@dataclass(frozen=True, eq=False)  # holds arrays, so == is identity
class OrientationSeries:
    """An IMU's orientation over time, as read from a file.

    Attributes
    ----------
    t : ndarray, shape (n,)
        Sample times (s, the file's clock), strictly increasing.
    quat : ndarray, shape (n, 4)
        IMU orientation, I to W, scalar first, unit length.
    """

    t: np.ndarray  # (n,) s, the file's clock, strictly increasing
    quat: np.ndarray  # (n, 4) -, I to W, scalar first (w, x, y, z), unit


def mount_from_euler(roll: float, pitch: float, yaw: float) -> np.ndarray:
    """The mounting quaternion ``R_BI = R_z(yaw) R_y(pitch) R_x(roll)`` (module docstring).

    Parameters
    ----------
    roll, pitch, yaw : float
        Angles (rad) about the body's x, y and z axes, applied in this order.

    Returns
    -------
    ndarray, shape (4,)
        Scalar first.
    """
    angles = [
        check_range(n, a, -2 * math.pi, 2 * math.pi, unit="rad")
        for n, a in (("mount roll", roll), ("mount pitch", pitch), ("mount yaw", yaw))
    ]
    rot = Rotation.from_euler("ZYX", angles[::-1])
    return orientation.quat_from_rotation(rot)


def mount_from_quat(quat: object) -> np.ndarray:
    """A mounting quaternion, checked to have unit length (:data:`UNIT_TOLERANCE`).

    Parameters
    ----------
    quat : array_like, shape (4,)
        ``R_BI``, scalar first (w, x, y, z).

    Returns
    -------
    ndarray, shape (4,)
        Normalised.
    """
    q = np.asarray(quat, dtype=float)
    if q.shape != (4,) or not np.all(np.isfinite(q)):
        raise InputError(f"mount quaternion must be 4 finite numbers w, x, y, z, got {q.tolist()}")
    norm = float(np.linalg.norm(q))
    if abs(norm - 1.0) > UNIT_TOLERANCE:
        raise InputError(
            f"mount quaternion must have unit length (within {UNIT_TOLERANCE:g}), got norm "
            f"{norm:.6g}"
        )
    return q / norm


def _checked(t: np.ndarray, quat: np.ndarray, what: str) -> OrientationSeries:
    """Times and quaternions checked: finite, 2 or more samples, increasing, unit length."""
    if len(t) < 2:
        raise InputError(f"{what} has {len(t)} sample(s); the analysis needs at least 2")
    bad = np.nonzero(~np.all(np.isfinite(np.column_stack([t, quat])), axis=1))[0]
    if bad.size:
        raise InputError(f"{what} sample {bad[0] + 1} has an empty, NaN or infinite value")
    values = np.column_stack([t, quat])
    outside = np.nonzero(np.any(np.abs(values) > DATA_MAX, axis=1))[0]
    if outside.size:
        check_data_bound(f"{what} sample {outside[0] + 1}", values[outside[0]])
    step = np.nonzero(np.diff(t) <= 0.0)[0]
    if step.size:
        k = int(step[0]) + 1
        raise InputError(
            f"{what}: time must increase strictly, but sample {k + 1} is at {t[k]:.9g} s, "
            f"sample {k} at {t[k - 1]:.9g} s"
        )
    norm = np.linalg.norm(quat, axis=1)
    off = np.nonzero(np.abs(norm - 1.0) > UNIT_TOLERANCE)[0]
    if off.size:
        k = int(off[0])
        raise InputError(
            f"{what}: the quaternion of sample {k + 1} has norm {norm[k]:.6g}, not 1 (within "
            f"{UNIT_TOLERANCE:g}); check the quaternion columns and their order"
        )
    return OrientationSeries(t.copy(), quat / norm[:, None])


def _scalar_first(q: np.ndarray, quat_order: str) -> np.ndarray:
    return q if quat_order == "wxyz" else q[:, [3, 0, 1, 2]]


def _column_block(header: Sequence[str], time_column: str, quat_order: str, what: str) -> int:
    """Index of the time column; the quaternion is the next four, checked against their names."""
    names = [h.strip() for h in header]
    if time_column not in names:
        raise InputError(
            f"{what} has no time column {time_column!r} (columns: {', '.join(names[:12])})"
        )
    k = names.index(time_column)
    if len(names) - k - 1 < 4:
        raise InputError(f"{what} needs 4 quaternion columns after the time column {time_column!r}")
    given = [n.lower() for n in names[k + 1 : k + 5]]
    for table in _COMPONENT_NAMES:
        if all(g in table for g in given):
            order = "".join(table[g] for g in given)
            if order != quat_order:
                raise InputError(
                    f"{what}: the quaternion columns {', '.join(names[k + 1 : k + 5])} are in "
                    f"the order {order}, but the quaternion order is {quat_order}"
                )
    return k


def _read_csv(path: Path, time_column: str, quat_order: str) -> OrientationSeries:
    what = f"orientation file {path.name}"
    try:
        text = path.read_text(encoding="utf-8-sig")
    except (OSError, UnicodeDecodeError) as exc:
        raise InputError(f"{what} cannot be read as text ({type(exc).__name__})") from None
    rows = [r for r in csv.reader(io.StringIO(text)) if any(c.strip() for c in r)]
    if len(rows) < 2:
        raise InputError(f"{what} needs a header row and at least 2 rows of samples")
    k = _column_block(rows[0], time_column, quat_order, what)
    values = np.empty((len(rows) - 1, 5))
    for i, row in enumerate(rows[1:]):
        if len(row) < k + 5:
            raise InputError(f"{what} line {i + 2} has {len(row)} cells, expected {len(rows[0])}")
        for j in range(5):
            cell = row[k + j].strip()
            try:
                values[i, j] = float(cell) if cell else math.nan
            except ValueError:
                raise InputError(
                    f"{what} line {i + 2}, column {rows[0][k + j].strip()}: non-numeric cell "
                    f"{cell[:20]!r}"
                ) from None
    return _checked(values[:, 0], _scalar_first(values[:, 1:], quat_order), what)


def _read_parquet(path: Path, time_column: str, quat_order: str) -> OrientationSeries:
    import pyarrow.parquet as pq

    what = f"orientation file {path.name}"
    try:
        table = pq.read_table(path)
    except Exception as exc:  # pyarrow raises many kinds for a damaged file
        raise InputError(f"{what} cannot be read as Parquet ({type(exc).__name__})") from None
    k = _column_block(table.column_names, time_column, quat_order, what)
    try:
        values = np.column_stack(
            [table.column(k + j).to_numpy(zero_copy_only=False).astype(float) for j in range(5)]
        )
    except (TypeError, ValueError):
        raise InputError(f"{what}: the time and quaternion columns must be numbers") from None
    return _checked(values[:, 0], _scalar_first(values[:, 1:], quat_order), what)


def _h5py() -> Any:
    """The h5py module (the ``hdf5`` extra), or a one-line error naming the extra."""
    try:
        import h5py  # type: ignore[import-untyped]
    except ImportError:
        raise InputError(
            "reading MATLAB v7.3 / HDF5 files needs h5py: pip install 'selfright[hdf5]'"
        ) from None
    return h5py


def _datasets(group: object) -> list[str]:
    h5py = _h5py()

    names: list[str] = []

    def visit(name: str, obj: object) -> None:
        if isinstance(obj, h5py.Dataset):
            names.append(name)

    group.visititems(visit)  # type: ignore[attr-defined]
    return names


def _dataset(h5: object, name: str, what: str) -> np.ndarray:
    h5py = _h5py()

    obj = h5.get(name)  # type: ignore[attr-defined]
    if not isinstance(obj, h5py.Dataset):
        found = ", ".join(_datasets(h5)[:10]) or "none"
        raise InputError(f"{what} has no dataset {name!r} (datasets: {found})")
    try:
        return np.asarray(obj[()], dtype=float)
    except (TypeError, ValueError):
        raise InputError(f"{what}: dataset {name!r} does not hold numbers") from None


def _components_last(array: np.ndarray, name: str, what: str) -> np.ndarray:
    """A 2-D dataset with its shorter axis (the components) last."""
    if array.ndim != 2 or array.shape[0] == array.shape[1]:
        raise InputError(
            f"{what}: dataset {name!r} must be 2-D with components along its shorter axis, "
            f"got shape {array.shape}"
        )
    return array if array.shape[1] < array.shape[0] else array.T


def _read_hdf5(path: Path, dataset: str, time_column: str, quat_order: str) -> OrientationSeries:
    h5py = _h5py()
    what = f"orientation file {path.name}"
    try:
        h5 = h5py.File(path, "r")
    except OSError:
        raise InputError(
            f"{what} is not an HDF5 file (a MATLAB file must be saved with -v7.3)"
        ) from None
    with h5:
        data = _components_last(_dataset(h5, dataset, what), dataset, what)
        if time_column.isdigit():
            k = int(time_column)
            if k + 5 > data.shape[1]:
                raise InputError(
                    f"{what}: dataset {dataset!r} has {data.shape[1]} components; time component "
                    f"{k} needs 4 quaternion components after it"
                )
            t, q = data[:, k], data[:, k + 1 : k + 5]
        else:
            t = _dataset(h5, time_column, what).ravel()
            if data.shape[1] < 4 or len(t) != len(data):
                raise InputError(
                    f"{what}: time dataset {time_column!r} has {len(t)} samples, dataset "
                    f"{dataset!r} has {len(data)} with {data.shape[1]} components (4 needed)"
                )
            q = data[:, :4]
    return _checked(np.array(t), _scalar_first(np.array(q), quat_order), what)


def read_orientation(
    path: str | Path,
    *,
    quat_order: str = "wxyz",
    time_column: str | None = None,
    dataset: str = "quat",
) -> OrientationSeries:
    """Read an IMU orientation series from a CSV, Parquet or MATLAB v7.3 file (module docstring).

    Parameters
    ----------
    path : str or path
        The file; its suffix says its kind (:data:`SUFFIXES`).
    quat_order : {"wxyz", "xyzw"}
        Order of the quaternion components in the file.
    time_column : str, optional
        CSV and Parquet: the time column's name (default ``t``). HDF5: a component number of
        ``dataset`` or the name of a time dataset (default ``0``).
    dataset : str
        HDF5: the dataset that holds the quaternion.

    Returns
    -------
    OrientationSeries
    """
    check_choice("quaternion order", quat_order, QUAT_ORDERS)
    path = Path(path)
    kind = SUFFIXES.get(path.suffix.lower())
    if kind is None:
        raise InputError(f"orientation file {path.name} must end in one of {', '.join(SUFFIXES)}")
    if not path.exists():
        raise InputError(f"orientation file not found: {path}")
    if path.is_dir():
        raise InputError(f"orientation file {path} is a folder, not a file")
    if kind == "hdf5":
        return _read_hdf5(path, dataset, "0" if time_column is None else time_column, quat_order)
    column = "t" if time_column is None else time_column
    if kind == "csv":
        return _read_csv(path, column, quat_order)
    return _read_parquet(path, column, quat_order)


def body_pose_series(
    imu: OrientationSeries,
    mount: object | None = None,
    *,
    t_open_start: float | None = None,
    t_open_end: float | None = None,
) -> PoseSeries:
    """The body's pose series from an IMU series and its mounting (module docstring).

    Parameters
    ----------
    imu : OrientationSeries
        The IMU orientation, I to W.
    mount : array_like, shape (4,), optional
        ``R_BI``, scalar first (:func:`mount_from_euler`, :func:`mount_from_quat`); default
        identity.
    t_open_start, t_open_end : float, optional
        Opening interval (s from the first sample), within the series. Defaults: the first
        sample; the start.

    Returns
    -------
    PoseSeries
        Times from the first sample (s); ``R_WB = R_WI R_BI^T``; the position fixed at the
        origin, and no CoM, energies or power.
    """
    q_mount = np.array([1.0, 0.0, 0.0, 0.0]) if mount is None else mount_from_quat(mount)
    rot = orientation.rotation_from_quat(imu.quat) * orientation.rotation_from_quat(q_mount).inv()
    t = imu.t - imu.t[0]
    start = 0.0
    if t_open_start is not None:
        start = check_range("t_open_start", t_open_start, 0.0, float(t[-1]), unit="s")
    end = start
    if t_open_end is not None:
        end = check_range("t_open_end", t_open_end, start, float(t[-1]), unit="s")
    return PoseSeries(
        t=t,
        position=np.zeros((len(t), 3)),
        quat=orientation.quat_from_rotation(rot),
        t_open_start=start,
        t_open_end=end,
    )


def write_orientation_csv(
    path: str | Path, t: object, quat: object, quat_order: str = "wxyz"
) -> Path:
    """Write an orientation series as a CSV that :func:`read_orientation` reads, atomically.

    Parameters
    ----------
    path : str or path
        The CSV file; its folder must exist.
    t : array_like, shape (n,)
        Times (s).
    quat : array_like, shape (n, 4)
        Orientations, scalar first (w, x, y, z).
    quat_order : {"wxyz", "xyzw"}
        Column order written: ``t, qw, qx, qy, qz`` or ``t, qx, qy, qz, qw``.

    Returns
    -------
    Path
        ``path``; floats written with ``repr``, so reading back gives the same numbers.
    """
    check_choice("quaternion order", quat_order, QUAT_ORDERS)
    times = np.asarray(t, dtype=float)
    q = np.asarray(quat, dtype=float)
    if times.ndim != 1 or q.shape != (len(times), 4):
        raise InputError(f"t must have shape (n,) and quat (n, 4), got {times.shape}, {q.shape}")
    if quat_order == "xyzw":
        q = q[:, [1, 2, 3, 0]]
    names = ["t"] + ["q" + c for c in quat_order]
    lines = [",".join(names)]
    lines += [",".join(repr(float(x)) for x in (ti, *qi)) for ti, qi in zip(times, q, strict=True)]
    path = Path(path)
    if not path.parent.is_dir():
        raise InputError(f"cannot write {path.name}: folder {path.parent} does not exist")
    return write_atomic(path, "\n".join(lines) + "\n")
