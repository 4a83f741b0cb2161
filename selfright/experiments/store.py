"""The results store of a sweep: one Parquet row per trial, resumable (docs/experiments.md).

A sweep folder ``DIR`` holds:

* ``config.json``: the sweep's configuration document and its fingerprint
  (:func:`selfright.experiments.protocols.config_document`). A folder holding another
  configuration is refused, so results of two configurations are never mixed; the one
  exception is the same sweep with more trials per cell (:func:`extends`), which reuses the
  finished trials and lists the fingerprints it grew from under ``reused_fingerprints``. It
  is the first file a sweep writes.
* ``parts/part-XXXX.parquet``: finished trials, one file per finished batch. A resumed sweep
  skips every trial found there.
* ``trials.parquet``: every trial, one row each, sorted by (cell, trial), written once the
  sweep is complete; the part files are then removed. Rows are deduplicated by trial key, so
  a kill between writing this file and removing the parts loses or doubles nothing.
* ``summary.json``: the per-cell aggregates of :func:`summarise` (:meth:`SweepSummary.to_dict`);
  ``t_right_sd_s`` is the sample standard deviation over the cell's righted trials, null with
  fewer than two of them.
* ``.lock``: the file that the folder's lock is taken on (:meth:`ResultsStore.lock`); one
  sweep writes to a folder at a time, and a second one is refused.
* ``quarantine/``: damaged or foreign files, moved aside (never deleted) when a sweep opens
  the folder; their trials are recomputed.

Every file is written to a staging file that only its process uses and renamed into place
(the one staging policy of :mod:`selfright.file_safety`), so that a killed sweep leaves only
whole files behind. Every Parquet file ``F`` has a checksum
file ``F.sha256`` beside it (the SHA-256 of its bytes, in the format of ``sha256sum``),
written before ``F`` itself, and carries the fingerprint of its configuration in its
key-value metadata; its rows are checked against the configuration's trials (cell, index,
seed, grid values, MuJoCo release, model) before they are used.

Columns are in the units their names give (degrees at this edge, docs/conventions.md); a
metric that is undefined for a trial (for example t_right of a trial that did not right) is
null.
"""

from __future__ import annotations

import errno
import json
import math
import re
import warnings
from collections.abc import Iterator, Mapping, Sequence
from contextlib import contextmanager
from pathlib import Path
from typing import Any

import numpy as np
import pyarrow as pa
import pyarrow.parquet as pq

from selfright import deprecation, file_safety
from selfright.errors import InputError, parse_json_object
from selfright.experiments.protocols import (
    DEG,
    ExperimentConfig,
    PlannedTrial,
    config_document,
    fingerprint,
    grid_deg,
)

# The summaries and the names that moved to file safety stay importable from here, so that
# ``store.summarise`` and ``store.SweepSummary`` keep working (docs/experiments.md).
from selfright.experiments.summary import OUTCOME_KEYS as OUTCOME_KEYS
from selfright.experiments.summary import OUTCOMES as OUTCOMES
from selfright.experiments.summary import CellSummary as CellSummary
from selfright.experiments.summary import SweepSummary as SweepSummary
from selfright.experiments.summary import json_key as json_key
from selfright.experiments.summary import read_summary as read_summary
from selfright.experiments.summary import summarise as summarise
from selfright.file_safety import CHECKSUM_SUFFIX as CHECKSUM_SUFFIX
from selfright.file_safety import LOCK_FILE as LOCK_FILE
from selfright.file_safety import QUARANTINE as QUARANTINE
from selfright.file_safety import checksum_matches, one_line, publish, write_checksum
from selfright.file_safety import folder_lock as folder_lock

METRIC_COLUMNS = (
    # (column, TrialMetrics field, factor from SI to the column's unit)
    ("p_right", "p_right", 1.0),
    ("t_rise_s", "t_rise", 1.0),
    ("t_fall_s", "t_fall", 1.0),
    ("t_right_s", "t_right", 1.0),
    ("beta_deg", "beta", 1.0 / DEG),
    ("omega_body_vertical_rad_s", "omega_body_vertical", 1.0),
    ("mean_power_W", "mean_power", 1.0),
    ("theta_body_final_deg", "theta_body_final", 1.0 / DEG),
    ("peak_com_height_m", "peak_com_height", 1.0),
    ("kinetic_injected_J", "kinetic_injected", 1.0),
    ("theta_body_start_deg", "theta_body_start", 1.0 / DEG),
    ("roll_body_final_deg", "roll_body_final", 1.0 / DEG),
    ("t_peak_com_s", "t_peak_com", 1.0),
    ("rise_axis_deg", "rise_axis_angle", 1.0 / DEG),
    ("turn_axis_deg", "turn_axis_angle", 1.0 / DEG),
    ("t_first_contact_s", "t_first_contact", 1.0),
)
"""The metric columns: (column, ``TrialMetrics`` field, factor from SI to the column's unit).
:data:`SCHEMA` and :func:`trial_row` are both made from it, so a new metric is one entry."""

TEXT_METRIC_COLUMNS = (
    # (column, TrialMetrics field)
    ("righting_mode", "righting_mode"),
    ("first_contact", "first_contact"),
)
"""The metrics that are words (docs/trials.md): (column, ``TrialMetrics`` field), null where
undefined; they follow the metric columns of :data:`METRIC_COLUMNS`."""

SCHEMA = pa.schema(
    [
        ("experiment", pa.string()),
        ("preset", pa.string()),
        ("cell", pa.int32()),
        ("trial", pa.int32()),
        ("trial_key", pa.string()),
        ("seed", pa.int64()),
        ("theta_left_deg", pa.float64()),
        ("theta_right_deg", pa.float64()),
        ("omega_left_deg_s", pa.float64()),
        ("omega_right_deg_s", pa.float64()),
        ("outcome", pa.string()),
        *((name, pa.float64()) for name, _, _ in METRIC_COLUMNS),
        *((name, pa.string()) for name, _ in TEXT_METRIC_COLUMNS),
        ("error", pa.string()),
        ("t_end_s", pa.float64()),
        ("at_rest", pa.bool_()),
        ("mujoco_version", pa.string()),
        ("model_hash", pa.string()),
    ]
)
"""Columns of ``trials.parquet`` and of every part file."""

_PART = re.compile(r"^part-(\d{4,})\.parquet$")
_META_FINGERPRINT = b"selfright.fingerprint"


_TRIAL_ROW_FIELDS = (
    "experiment",
    "preset",
    "metrics",
    "mujoco_version",
    "model_hash",
    "t_end",
    "at_rest",
)


def trial_row(planned: PlannedTrial, *args: Any, **fields: Any) -> dict[str, object]:
    """One row of the table for a finished trial (columns of :data:`SCHEMA`).

    Every parameter after ``planned`` is keyword-only:
    ``trial_row(planned, experiment=..., preset=..., metrics=..., mujoco_version=...,
    model_hash=...)``. Passing them by position, in the order below, is deprecated: it still
    works for one release, with a :class:`DeprecationWarning`.

    Parameters
    ----------
    planned : PlannedTrial
        The trial: its cell, index, key and seed.
    *args
        Deprecated: the keyword-only parameters by position.
    **fields
        The keyword-only parameters that follow.

    Other Parameters
    ----------------
    experiment : str
        The experiment's name.
    preset : str
        The morphology's name.
    metrics : TrialMetrics
        The trial's outcome and metrics (:class:`selfright.trials.analysis.TrialMetrics`).
    mujoco_version : str
        The MuJoCo release that simulated it.
    model_hash : str
        The hash of the model it ran on.
    t_end : float or None
        Simulated time at which the trial stopped, from the end of settling (s).
    at_rest : bool or None
        Whether it stopped at rest, rather than at its time limit or on an error.
    """
    if args:
        if len(args) > len(_TRIAL_ROW_FIELDS):
            raise TypeError(f"trial_row takes at most {1 + len(_TRIAL_ROW_FIELDS)} arguments")
        doubled = sorted(set(_TRIAL_ROW_FIELDS[: len(args)]) & set(fields))
        if doubled:
            raise TypeError(f"trial_row got {doubled[0]!r} both by position and by name")
        warnings.warn(
            "trial_row's parameters after the trial are keyword-only; passing them by "
            "position is deprecated and stops working in the next release",
            DeprecationWarning,
            stacklevel=2,
        )
        fields = {**dict(zip(_TRIAL_ROW_FIELDS, args, strict=False)), **fields}
    return _trial_row(planned, **fields)


def _trial_row(
    planned: PlannedTrial,
    *,
    experiment: str,
    preset: str,
    metrics: object,
    mujoco_version: str,
    model_hash: str,
    t_end: float | None = None,
    at_rest: bool | None = None,
) -> dict[str, object]:
    row: dict[str, object] = {
        **_identity(planned, experiment, preset),
        "outcome": str(metrics.outcome),  # type: ignore[attr-defined]
        "error": _text_or_none(getattr(metrics, "error", None)),
        "t_end_s": None if t_end is None else float(t_end),
        "at_rest": None if at_rest is None else bool(at_rest),
        "mujoco_version": mujoco_version,
        "model_hash": model_hash,
    }
    for column, attr, factor in METRIC_COLUMNS:
        value = getattr(metrics, attr, None)
        row[column] = None if value is None or not math.isfinite(value) else float(value) * factor
    for column, attr in TEXT_METRIC_COLUMNS:
        row[column] = _text_or_none(getattr(metrics, attr, None))
    return row


def _text_or_none(value: object) -> str | None:
    if value is None or (isinstance(value, str) and not value):
        return None
    return str(value)


def rows_to_table(rows: Sequence[Mapping[str, object]]) -> pa.Table:
    """Rows as a table of :data:`SCHEMA`.

    Parameters
    ----------
    rows : sequence of mappings
        Dicts keyed by the schema's columns (:func:`trial_row`).
    """
    return pa.Table.from_pylist(list(rows), schema=SCHEMA)


def sort_table(table: pa.Table) -> pa.Table:
    """Rows sorted by (cell, trial), the canonical order of the results table.

    Parameters
    ----------
    table : pyarrow.Table
        Rows of :data:`SCHEMA`, in any order.
    """
    return table.sort_by([("cell", "ascending"), ("trial", "ascending")])


class StoreRepairWarning(UserWarning):
    """A file of a sweep folder was damaged or foreign and has been moved to ``quarantine/``;
    its trials are recomputed (docs/experiments.md)."""


class ResultsStore:
    """A sweep folder (module docstring) bound to one experiment configuration.

    Construct it with :meth:`open`, which checks the folder without writing anything. Writing
    (:meth:`create`, :meth:`append`, :meth:`consolidate`, :meth:`write_summary`) needs the
    folder's lock: use the store inside ``with store.lock():``.

    Parameters
    ----------
    directory : Path
        The sweep folder.
    config : ExperimentConfig
        The sweep whose trials the folder holds.
    """

    def __init__(self, directory: Path, config: ExperimentConfig):
        self.directory = Path(directory)
        self.config = config
        self.document = config_document(config)
        self.fingerprint = fingerprint(self.document)
        self._trials = config.trials()
        self._planned = {t.key: t for t in self._trials}
        self._locked = False
        self._reused: tuple[str, ...] = ()  # fingerprints of the smaller sweeps it extends

    @property
    def planned(self) -> tuple[PlannedTrial, ...]:
        """Every trial of the configuration, ordered by (cell, trial index): its
        ``trials()``, planned once for the store and the sweep that runs into it."""
        return self._trials

    @property
    def parts_dir(self) -> Path:
        """Folder of the part files."""
        return self.directory / "parts"

    @property
    def table_path(self) -> Path:
        """The consolidated table, ``trials.parquet``."""
        return self.directory / "trials.parquet"

    @property
    def summary_path(self) -> Path:
        """The per-cell aggregates, ``summary.json``."""
        return self.directory / "summary.json"

    @property
    def config_path(self) -> Path:
        """The configuration document, ``config.json``."""
        return self.directory / "config.json"

    @property
    def lock_path(self) -> Path:
        """The file that the folder's lock is taken on, ``.lock``."""
        return self.directory / LOCK_FILE

    @property
    def quarantine_dir(self) -> Path:
        """Where damaged and foreign files are moved, ``quarantine/``."""
        return self.directory / QUARANTINE

    @classmethod
    def open(cls, directory: str | Path, config: ExperimentConfig) -> ResultsStore:
        """Check that ``directory`` is new, empty of sweep files, or holds ``config``'s sweep.

        Raises :class:`InputError` (one line) if ``directory`` is an existing file, holds an
        unreadable ``config.json``, or holds the results of a configuration with another
        fingerprint. Writes nothing.

        Parameters
        ----------
        directory : str or Path
            The sweep folder.
        config : ExperimentConfig
            The sweep.
        """
        store = cls(Path(directory), config)
        store._check_folder()
        return store

    def _check_folder(self) -> None:
        d = self.directory
        if d.exists() and not d.is_dir():
            raise InputError(f"out must be a folder, but {d} is an existing file")
        if not d.exists():
            return
        if self.config_path.exists():
            try:
                held = parse_json_object(self.config_path.read_text(), str(self.config_path))
                held_fp, held_doc = held["fingerprint"], held["config"]
            except (OSError, ValueError, KeyError, TypeError):
                raise InputError(
                    f"out folder {d} holds an unreadable config.json; use another folder"
                ) from None
            reused = held.get("reused_fingerprints", [])
            reused = reused if isinstance(reused, list) else []
            if held_fp == self.fingerprint:
                self._reused = tuple(str(f) for f in reused)
                return
            if not extends(held_doc, self.document):
                raise InputError(
                    f"out folder {d} holds results of a different sweep "
                    f"configuration (differs in: {_differences(held_doc, self.document)})"
                    f"{_hint(held_doc, self.document)}; use another folder"
                )
            self._reused = (str(held_fp), *(str(f) for f in reused))
            return
        # No config.json: a first run that stopped before writing it left the folder as it
        # was, or with files of this configuration only (each file names its fingerprint).
        for path in self._data_files():
            if _held_fingerprint(path) != self.fingerprint:
                raise InputError(
                    f"out folder {d} holds sweep results without a config.json; use another folder"
                )

    @contextmanager
    def lock(self) -> Iterator[ResultsStore]:
        """Hold the folder's lock (creating the folder) for the block: one sweep at a time.

        The lock is an OS lock (``flock``) on ``DIR/.lock``, released when the block ends or
        the process dies, however it dies. Raises :class:`InputError` if another process
        holds it. The folder is checked again once the lock is held.
        """
        with folder_lock(self.directory, "sweep"):
            try:
                self._locked = True
                self._check_folder()
                yield self
            finally:
                self._locked = False

    @property
    def accepted_fingerprints(self) -> frozenset[str]:
        """The fingerprints whose stored trials this configuration uses: its own and those of
        the sweeps with fewer trials per cell that it extends (docs/experiments.md)."""
        return frozenset((self.fingerprint, *self._reused))

    @property
    def extending(self) -> bool:
        """Whether the folder's ``config.json`` holds a sweep with fewer trials per cell, which
        this configuration extends (``config.json`` is rewritten by :meth:`create`)."""
        if not self.config_path.exists() or not self._reused:
            return False
        try:
            held = parse_json_object(self.config_path.read_text(), str(self.config_path))
        except (OSError, ValueError):
            return False
        return isinstance(held, dict) and held.get("fingerprint") != self.fingerprint

    @property
    def locked(self) -> bool:
        """Whether this store holds its folder's lock."""
        return self._locked

    def _require_lock(self) -> None:
        if not self._locked:
            raise RuntimeError("the results store is written only while its lock is held")

    def create(self) -> None:
        """Write ``config.json`` (kept if already there), the first file of a sweep folder.

        A folder whose first write failed so holds nothing that a later run could not repair.
        Staging files that no running write uses are removed
        (:func:`selfright.file_safety.remove_stale_staging`); those of a running process are
        left alone.
        """
        self._require_lock()
        if not self.config_path.exists() or self.extending:
            doc: dict[str, object] = {"fingerprint": self.fingerprint, "config": self.document}
            if self._reused:
                doc["reused_fingerprints"] = list(self._reused)
            text = json.dumps(doc, indent=2, sort_keys=True) + "\n"
            file_safety.publish_text(self.config_path, text)
        for folder in (self.directory, self.parts_dir):
            file_safety.remove_stale_staging(folder)

    def _data_files(self) -> list[Path]:
        """``trials.parquet`` (if there) and the part files, in that order."""
        parts = part_files(self.parts_dir)
        return ([self.table_path] if self.table_path.exists() else []) + parts

    def _stored(self) -> list[tuple[Path, pa.Table]]:
        """Every stored file that passes :meth:`_problem`, with its rows; the others are
        moved to ``quarantine/`` (while the lock is held) and reported."""
        out = []
        for path in self._data_files():
            table, problem = self._read_checked(path)
            if table is not None:
                out.append((path, table))
            else:
                self._quarantine(path, str(problem))
        return out

    def _read_checked(self, path: Path) -> tuple[pa.Table | None, str | None]:
        """The rows of ``path`` and None, or None and why they may not be used."""
        table, unusable = _read_verified(path)
        if table is None:
            return None, unusable
        try:
            meta = table.schema.metadata or {}
            table = table.replace_schema_metadata(None)
            problem = self._problem(table, meta)
        except Exception as exc:  # any error of decoding its values
            return None, f"damaged ({one_line(exc)})"
        return (None, problem) if problem else (table, None)

    def _problem(self, table: pa.Table, meta: Mapping[bytes, bytes]) -> str | None:
        """Why ``table`` (with its file's key-value metadata) may not be used, or None."""
        if not table.schema.equals(SCHEMA):
            return "foreign (its columns are not those of this release)"
        held_fp = meta.get(_META_FINGERPRINT)
        if held_fp is None or held_fp.decode(errors="replace") not in self.accepted_fingerprints:
            return "foreign (it belongs to another sweep configuration)"
        mismatch = _row_mismatch(table, self._planned, self.document)
        return None if mismatch is None else f"foreign ({mismatch})"

    def _quarantine(self, path: Path, problem: str) -> None:
        name = path.relative_to(self.directory)
        if not self._locked:
            warnings.warn(
                f"{name} in {self.directory} is {problem}; its trials are not used",
                StoreRepairWarning,
                stacklevel=4,
            )
            return
        target = file_safety.quarantine(self.directory, path)
        warnings.warn(
            f"{name} in {self.directory} is {problem}; moved to "
            f"{target.relative_to(self.directory)}, its trials are recomputed",
            StoreRepairWarning,
            stacklevel=4,
        )

    def finished_keys(self) -> set[str]:
        """Keys of the trials stored whole and of this configuration (in ``trials.parquet``
        or in part files); damaged and foreign files are quarantined (:meth:`_quarantine`)."""
        keys: set[str] = set()
        for _, t in self._stored():
            keys.update(t.column("trial_key").to_pylist())
        return keys

    def append(self, rows: Sequence[Mapping[str, object]]) -> Path:
        """Persist finished trials as the next part file (whole or not at all), with the
        configuration's fingerprint and its checksum file.

        Parameters
        ----------
        rows : sequence of mappings
            Rows of finished trials (:func:`trial_row`).
        """
        self._require_lock()
        path = next_part_path(self.parts_dir)
        write_checked_table(path, rows_to_table(rows), self.fingerprint)
        return path

    def consolidate(self) -> pa.Table:
        """Write every stored trial to ``trials.parquet`` (sorted, one row per key) and remove
        the part files; a complete ``trials.parquet`` without parts is left as it is.

        Raises :class:`RuntimeError` if a trial of the configuration is missing, so that an
        incomplete table is never written.
        """
        self._require_lock()
        stored = self._stored()
        tables = [t for _, t in stored]
        table = pa.concat_tables(tables) if tables else rows_to_table([])
        keys = table.column("trial_key").to_pylist()
        first: dict[str, int] = {}
        for i, k in enumerate(keys):
            first.setdefault(k, i)
        missing = set(self._planned) - set(first)
        if missing:
            raise RuntimeError(f"{len(missing)} trials of the sweep are not stored yet")
        if [p for p, _ in stored] != [self.table_path]:
            table = sort_table(table.take(sorted(first.values())))
            write_checked_table(self.table_path, table, self.fingerprint)
        remove_part_files(self.parts_dir)
        return table

    def write_summary(self, summary: SweepSummary) -> Path:
        """Write ``summary.json`` (whole or not at all).

        Parameters
        ----------
        summary : SweepSummary
            The per-cell aggregates of the sweep.
        """
        self._require_lock()
        text = json.dumps(summary.to_dict(), indent=2, allow_nan=False) + "\n"
        file_safety.publish_text(self.summary_path, text)
        return self.summary_path


def part_files(parts_dir: Path) -> list[Path]:
    """The part files ``part-XXXX.parquet`` in ``parts_dir``, in order (none if it is missing).

    Parameters
    ----------
    parts_dir : Path
        The ``parts/`` folder of a results folder.
    """
    if not parts_dir.is_dir():
        return []
    return sorted(p for p in parts_dir.iterdir() if _PART.match(p.name))


def next_part_path(parts_dir: Path) -> Path:
    """The name of the next part file in ``parts_dir`` (made if missing): one number past the
    highest there.

    Parameters
    ----------
    parts_dir : Path
        The ``parts/`` folder of a results folder.
    """
    parts_dir.mkdir(exist_ok=True)
    taken = [int(m.group(1)) for p in parts_dir.iterdir() if (m := _PART.match(p.name))]
    return parts_dir / f"part-{1 + max(taken, default=-1):04d}.parquet"


def remove_part_files(parts_dir: Path) -> None:
    """Remove the part files, their checksum files (also those of parts that a kill left
    unrenamed) and ``parts_dir`` itself once empty.

    Parameters
    ----------
    parts_dir : Path
        The ``parts/`` folder of a results folder.
    """
    if not parts_dir.is_dir():
        return
    for p in parts_dir.iterdir():
        if _PART.match(p.name.removesuffix(CHECKSUM_SUFFIX)):
            p.unlink()
    if not any(parts_dir.iterdir()):
        parts_dir.rmdir()


def write_checked_table(path: Path, table: pa.Table, config_fingerprint: str) -> None:
    """Write ``table`` whole to ``path``, with ``config_fingerprint`` in its metadata and its
    checksum file beside it (the module docstring's rule for every Parquet file).

    Parameters
    ----------
    path : Path
        The Parquet file.
    table : pyarrow.Table
        The rows.
    config_fingerprint : str
        The fingerprint of the configuration the rows belong to.

    Notes
    -----
    The checksum file comes first: a kill between the two leaves a checksum without its file
    (ignored, and replaced by the next write), never a file without its checksum.
    """
    meta = {_META_FINGERPRINT: config_fingerprint.encode()}

    def write(tmp: Path) -> None:
        pq.write_table(table.replace_schema_metadata(meta), tmp)
        write_checksum(path, tmp.read_bytes())

    publish(path, write)


def _read_verified(path: Path) -> tuple[pa.Table | None, str]:
    """The table of ``path``, key-value metadata kept, its bytes verified against their
    checksum file, and ``""``; or None and why it may not be used."""
    try:
        data = path.read_bytes()
        matches = checksum_matches(path, data)
        if matches is None:
            return None, "foreign (it has no checksum file)"
        if not matches:
            return None, "damaged (its bytes do not match their checksum)"
        return parquet_table(data), ""
    except Exception as exc:  # any error of the reader or of decoding its values
        return None, f"damaged ({one_line(exc)})"


def read_checked_table(path: Path, fingerprints: frozenset[str]) -> tuple[pa.Table | None, str]:
    """The rows of a Parquet file written by :func:`write_checked_table`, checked: its bytes
    match its checksum and it names one of ``fingerprints``.

    Parameters
    ----------
    path : Path
        The Parquet file.
    fingerprints : frozenset of str
        The configuration fingerprints whose rows may be used.

    Returns
    -------
    (pyarrow.Table or None, str)
        The rows (metadata removed) and ``""``; or None and why they may not be used.
    """
    table, problem = _read_verified(path)
    if table is None:
        return None, problem
    held_fp = (table.schema.metadata or {}).get(_META_FINGERPRINT)
    if held_fp is None or held_fp.decode(errors="replace") not in fingerprints:
        return None, "foreign (it belongs to another configuration)"
    return table.replace_schema_metadata(None), ""


def quarantine_file(directory: Path, path: Path, problem: str) -> Path:
    """Move a damaged or foreign ``path`` (and its checksum file) to ``directory/quarantine``
    and warn (:class:`StoreRepairWarning`); the folder's lock must be held.

    Parameters
    ----------
    directory : Path
        The results folder.
    path : Path
        The file, inside ``directory``.
    problem : str
        What is wrong with it, for the warning.
    """
    target = file_safety.quarantine(directory, path)
    warnings.warn(
        f"{path.relative_to(directory)} in {directory} is {problem}; moved to "
        f"{target.relative_to(directory)}, its results are recomputed",
        StoreRepairWarning,
        stacklevel=3,
    )
    return target


def parquet_table(data: bytes) -> pa.Table:
    """The table held by the Parquet bytes ``data``, decoded on the calling thread from a copy
    that Arrow owns.

    Reading from a buffer that wraps a Python object lets a worker of pyarrow's thread pool
    hold its last reference; released while the interpreter exits, it takes the GIL, the
    worker thread is ended inside a C++ destructor, and the process aborts ("terminate called
    without an active exception", exit code -6) after all its work is done, about one run in
    a few hundred. An Arrow-owned copy is released without the GIL, and ``use_threads=False``
    keeps every reference on this thread. The tables of a sweep are small, so the copy and the
    one thread cost nothing measurable.

    Parameters
    ----------
    data : bytes
        The content of a Parquet file.
    """
    owned = pa.allocate_buffer(len(data))
    np.frombuffer(owned, dtype=np.uint8)[:] = np.frombuffer(data, dtype=np.uint8)
    return pq.read_table(pa.BufferReader(owned), use_threads=False)


def read_table(directory: str | Path) -> pa.Table:
    """``DIR/trials.parquet`` of a finished sweep, its checksum verified where it has one.

    Raises :class:`InputError` if the file is damaged (running the sweep again repairs it).

    Parameters
    ----------
    directory : str or Path
        The sweep folder.
    """
    path = Path(directory) / "trials.parquet"
    if not path.is_file():
        raise FileNotFoundError(errno.ENOENT, "no finished sweep there", str(path))
    data = path.read_bytes()
    if checksum_matches(path, data) is False:
        raise InputError(f"{path} is damaged (checksum mismatch); run its sweep again")
    try:
        table = parquet_table(data)
    except Exception as exc:  # any reader error: the file is not whole Parquet
        raise InputError(f"{path} is damaged ({one_line(exc)}); run its sweep again") from None
    return table.replace_schema_metadata(None)


def _identity(planned: PlannedTrial, experiment: str, preset: str) -> dict[str, object]:
    """The columns that name a trial: what the configuration fixes, before it runs."""
    c = planned.cell
    return {
        "experiment": experiment,
        "preset": preset,
        "cell": c.index,
        "trial": planned.trial,
        "trial_key": planned.key,
        "seed": planned.seed,
        "theta_left_deg": grid_deg(c.theta_left),
        "theta_right_deg": grid_deg(c.theta_right),
        "omega_left_deg_s": grid_deg(c.omega_left),
        "omega_right_deg_s": grid_deg(c.omega_right),
    }


def _row_mismatch(
    table: pa.Table, planned: Mapping[str, PlannedTrial], document: Mapping[str, object]
) -> str | None:
    """The first way in which ``table``'s rows disagree with the configuration, or None.

    Every row must be a planned trial with that trial's cell, index, seed and grid values,
    computed with the configuration's MuJoCo release and model, and have a known outcome.
    """
    cols = {name: table.column(name).to_pylist() for name in table.column_names}
    experiment, preset = str(document["experiment"]), str(document["preset"])
    fixed = {k: document[k] for k in ("mujoco_version", "model_hash")}
    for i, key in enumerate(cols["trial_key"]):
        p = planned.get(key)
        if p is None:
            return f"row {i} is trial {key!r}, which the configuration does not plan"
        for name, want in {**_identity(p, experiment, preset), **fixed}.items():
            if cols[name][i] != want:
                return f"trial {key} has {name} {cols[name][i]!r}, the configuration's is {want!r}"
        if cols["outcome"][i] not in OUTCOME_KEYS:
            return f"trial {key} has the unknown outcome {cols['outcome'][i]!r}"
    return None


def _held_fingerprint(path: Path) -> str | None:
    """The configuration fingerprint that a stored Parquet file names, or None."""
    try:
        meta = pq.read_schema(path).metadata or {}
    except Exception:  # any reader error: the file names no fingerprint
        return None
    held = meta.get(_META_FINGERPRINT)
    return None if held is None else held.decode(errors="replace")


EXTENDABLE_KEYS = frozenset({"trials_per_cell"})
"""The keys of a configuration document that may grow when a sweep is run again: each trial's
key and seed do not depend on them, so the finished trials stay valid (docs/experiments.md)."""


def extends(held: object, new: object) -> bool:
    """Whether the configuration document ``new`` extends ``held``: the same sweep with more
    trials per cell, and nothing else changed (docs/experiments.md).

    Parameters
    ----------
    held, new : dict
        Configuration documents (:func:`selfright.experiments.protocols.config_document`),
        the folder's and the one to run.
    """
    if not isinstance(held, dict) or not isinstance(new, dict):
        return False
    keys = {k for k in set(held) | set(new) if held.get(k) != new.get(k)}
    if not keys or keys - EXTENDABLE_KEYS:
        return False
    before, after = held.get("trials_per_cell"), new.get("trials_per_cell")
    return isinstance(before, int) and isinstance(after, int) and after > before


def _hint(held: object, new: object) -> str:
    """Why a change of the trial count alone is refused: a sweep only grows."""
    if not isinstance(held, dict) or not isinstance(new, dict):
        return ""
    before, after = held.get("trials_per_cell"), new.get("trials_per_cell")
    if isinstance(before, int) and isinstance(after, int) and after < before:
        return f"; it holds {before} trials per cell, and a sweep can grow but not shrink"
    return ""


def _differences(held: object, new: object) -> str:
    if not isinstance(held, dict) or not isinstance(new, dict):
        return "config"
    keys = sorted(k for k in set(held) | set(new) if held.get(k) != new.get(k))
    return ", ".join(keys) if keys else "fingerprint"


_MOVED = {"publish_text": "selfright.file_safety.publish_text"}
"""Names that moved to :mod:`selfright.file_safety`, still here (deprecated) for one release."""


def __getattr__(name: str) -> object:
    return deprecation.forward(__name__, name, _MOVED)
