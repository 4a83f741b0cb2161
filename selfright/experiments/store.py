"""The results store of a sweep: one Parquet row per trial, resumable (SPEC 8).

A sweep folder ``DIR`` holds:

* ``config.json``: the sweep's configuration document and its fingerprint
  (:func:`selfright.experiments.config_document`). A folder holding another configuration is
  refused, so results of two configurations are never mixed.
* ``parts/part-XXXX.parquet``: finished trials, one file per finished batch, each written to a
  hidden temporary file and renamed into place, so that a killed sweep leaves only whole
  files behind. A resumed sweep skips every trial found there.
* ``trials.parquet``: every trial, one row each, sorted by (cell, trial), written once the
  sweep is complete; the part files are then removed. Rows are deduplicated by trial key, so
  a kill between writing this file and removing the parts loses or doubles nothing.
* ``summary.json``: the per-cell aggregates of :func:`summarise` (:meth:`SweepSummary.to_dict`);
  ``t_right_sd_s`` is the sample standard deviation over the cell's righted trials, null with
  fewer than two of them.

One sweep writes to a folder at a time.

Columns are in the units their names give (degrees at this edge, SPEC 1); a metric that is
undefined for a trial (for example t_right of a trial that did not right) is null.
"""

from __future__ import annotations

import json
import math
import re
from collections.abc import Mapping, Sequence
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np
import pyarrow as pa
import pyarrow.parquet as pq

from selfright.atomic import staged, write_atomic
from selfright.errors import InputError
from selfright.experiments.protocols import (
    DEG,
    ExperimentConfig,
    PlannedTrial,
    fingerprint,
    grid_deg,
)

OUTCOMES = ("success", "over_righting", "under_righting", "failure")
"""The outcomes of a trial that did not fail to simulate (SPEC 7)."""
OUTCOME_KEYS = (*OUTCOMES, "error")
"""Every outcome a row may carry: the four of SPEC 7 and ``error`` (SPEC 6 health)."""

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
)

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
        ("error", pa.string()),
        ("t_end_s", pa.float64()),
        ("at_rest", pa.bool_()),
        ("mujoco_version", pa.string()),
        ("model_hash", pa.string()),
    ]
)
"""Columns of ``trials.parquet`` and of every part file."""

_PART = re.compile(r"^part-(\d{4,})\.parquet$")


def trial_row(
    planned: PlannedTrial,
    experiment: str,
    preset: str,
    metrics: object,
    mujoco_version: str,
    model_hash: str,
    t_end: float | None = None,
    at_rest: bool | None = None,
) -> dict[str, object]:
    """One row of the table for a finished trial.

    ``metrics`` is a ``trial.TrialMetrics``; ``t_end`` (s) is the simulated time at which the
    trial stopped (from the end of settling) and ``at_rest`` whether it stopped at rest
    rather than at its time limit or on an error.
    """
    c = planned.cell
    row: dict[str, object] = {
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
    return row


def _text_or_none(value: object) -> str | None:
    if value is None or (isinstance(value, str) and not value):
        return None
    return str(value)


def rows_to_table(rows: Sequence[Mapping[str, object]]) -> pa.Table:
    """Rows (dicts keyed by :data:`SCHEMA`'s columns) as a table of that schema."""
    return pa.Table.from_pylist(list(rows), schema=SCHEMA)


def sort_table(table: pa.Table) -> pa.Table:
    """Rows sorted by (cell, trial), the canonical order of the results table."""
    return table.sort_by([("cell", "ascending"), ("trial", "ascending")])


class ResultsStore:
    """A sweep folder (module docstring) bound to one configuration document.

    Construct it with :meth:`open`, which checks the folder without writing anything; call
    :meth:`create` before the first :meth:`append`.
    """

    def __init__(self, directory: Path, document: dict[str, object]):
        self.directory = Path(directory)
        self.document = document
        self.fingerprint = fingerprint(document)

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

    @classmethod
    def open(cls, directory: str | Path, document: dict[str, object]) -> ResultsStore:
        """Check that ``directory`` is new, empty of sweep files, or holds this configuration.

        Raises :class:`InputError` (one line) if ``directory`` is an existing file, or holds
        the results of a configuration with another fingerprint. Writes nothing.
        """
        store = cls(Path(directory), document)
        d = store.directory
        if d.exists() and not d.is_dir():
            raise InputError(f"out must be a folder, but {d} is an existing file")
        if not d.exists():
            return store
        if store.config_path.exists():
            try:
                held = json.loads(store.config_path.read_text())
                held_fp, held_doc = held["fingerprint"], held["config"]
            except (OSError, ValueError, KeyError, TypeError):
                raise InputError(
                    f"out folder {d} holds an unreadable config.json; use another folder"
                ) from None
            if held_fp != store.fingerprint:
                raise InputError(
                    f"out folder {d} holds results of a different sweep "
                    f"configuration (differs in: {_differences(held_doc, document)});"
                    " use another folder"
                )
        elif store.table_path.exists() or store.parts_dir.exists():
            raise InputError(
                f"out folder {d} holds sweep results without a config.json; use another folder"
            )
        return store

    def create(self) -> None:
        """Create the folder and its ``config.json`` (kept if already there)."""
        self.parts_dir.mkdir(parents=True, exist_ok=True)
        if not self.config_path.exists():
            doc = {"fingerprint": self.fingerprint, "config": self.document}
            write_atomic(self.config_path, json.dumps(doc, indent=2, sort_keys=True) + "\n")
        for stale in self.parts_dir.glob(".*.tmp*"):
            stale.unlink(missing_ok=True)

    def _part_files(self) -> list[Path]:
        if not self.parts_dir.is_dir():
            return []
        return sorted(p for p in self.parts_dir.iterdir() if _PART.match(p.name))

    def _tables(self) -> list[pa.Table]:
        out = []
        if self.table_path.exists():
            out.append(pq.read_table(self.table_path, schema=SCHEMA))
        out.extend(pq.read_table(p, schema=SCHEMA) for p in self._part_files())
        return out

    def finished_keys(self) -> set[str]:
        """Keys of the trials already stored (in ``trials.parquet`` or in part files)."""
        keys: set[str] = set()
        for t in self._tables():
            keys.update(t.column("trial_key").to_pylist())
        return keys

    def append(self, rows: Sequence[Mapping[str, object]]) -> Path:
        """Persist finished trials as the next part file (whole or not at all)."""
        parts = self._part_files()
        index = 1 + max((int(p.stem.removeprefix("part-")) for p in parts), default=-1)
        path = self.parts_dir / f"part-{index:04d}.parquet"
        with staged(path) as tmp:
            pq.write_table(rows_to_table(rows), tmp)
        return path

    def consolidate(self, config: ExperimentConfig) -> pa.Table:
        """Write every stored trial to ``trials.parquet`` (sorted, one row per key).

        Raises :class:`RuntimeError` if a trial of ``config`` is missing, so that an
        incomplete table is never written.
        """
        tables = self._tables()
        table = pa.concat_tables(tables) if tables else rows_to_table([])
        keys = table.column("trial_key").to_pylist()
        first: dict[str, int] = {}
        for i, k in enumerate(keys):
            first.setdefault(k, i)
        table = table.take(sorted(first.values()))
        wanted = {t.key for t in config.trials()}
        missing = wanted - set(first)
        if missing:
            raise RuntimeError(f"{len(missing)} trials of the sweep are not stored yet")
        extra = set(first) - wanted
        if extra:
            raise RuntimeError(f"{len(extra)} stored trials do not belong to the sweep")
        table = sort_table(table)
        with staged(self.table_path) as tmp:
            pq.write_table(table, tmp)
        for p in self._part_files():
            p.unlink()
        if self.parts_dir.is_dir() and not any(self.parts_dir.iterdir()):
            self.parts_dir.rmdir()
        return table

    def write_summary(self, summary: SweepSummary) -> Path:
        """Write ``summary.json`` (whole or not at all)."""
        text = json.dumps(summary.to_dict(), indent=2, allow_nan=False) + "\n"
        write_atomic(self.summary_path, text)
        return self.summary_path


def read_table(directory: str | Path) -> pa.Table:
    """``DIR/trials.parquet`` of a finished sweep."""
    return pq.read_table(Path(directory) / "trials.parquet", schema=SCHEMA)


def read_summary(directory: str | Path) -> SweepSummary:
    """``DIR/summary.json`` of a finished sweep."""
    return SweepSummary.from_dict(json.loads((Path(directory) / "summary.json").read_text()))


def _differences(held: object, new: object) -> str:
    if not isinstance(held, dict) or not isinstance(new, dict):
        return "config"
    keys = sorted(k for k in set(held) | set(new) if held.get(k) != new.get(k))
    return ", ".join(keys) if keys else "fingerprint"


# ---------------------------------------------------------------------------------------------
# Aggregation (summary.json)

_UNIT_SUFFIX = {"theta": "_deg", "omega": "_deg_s"}


def json_key(grid_key: str) -> str:
    """Name of a grid key in ``summary.json``: ``theta_wing`` -> ``theta_wing_deg`` and
    ``omega_wing`` -> ``omega_wing_deg_s``."""
    return grid_key + _UNIT_SUFFIX[grid_key.split("_")[0]]


@dataclass(frozen=True)
class CellSummary:
    """Aggregates of one cell's trials (SPEC 8). SI units; None where undefined.

    * ``p_right``: mean righting score (SPEC 7) over the trials that did not error;
    * ``t_*_mean``: means over the trials where the time is defined (those that righted,
      for t_right; SPEC 7), errors excluded;
    * ``t_right_sd``: sample standard deviation (ddof = 1) of the same t_right values; None
      with fewer than two of them;
    * ``beta_mean``: mean heading change over the trials where it is defined.
    """

    keys: tuple[tuple[str, float], ...]  # grid coordinates (rad, rad/s)
    n_trials: int  # -, rows in the cell, errors included
    p_right: float | None  # -
    t_right_mean: float | None  # s
    t_right_sd: float | None  # s
    t_rise_mean: float | None  # s
    t_fall_mean: float | None  # s
    beta_mean: float | None  # rad
    outcomes: Mapping[str, int]  # count of each of OUTCOME_KEYS

    def key(self, name: str) -> float:
        """The cell's coordinate ``name`` (rad or rad/s)."""
        return dict(self.keys)[name]


@dataclass(frozen=True)
class SweepSummary:
    """Per-cell aggregates of a sweep (SPEC 8), the input of the sweep figures."""

    experiment: str
    preset: str
    trials_per_cell: int
    grid_keys: tuple[str, str]  # e.g. ("theta_wing", "omega_wing")
    cells: tuple[CellSummary, ...]

    def axis(self, name: str) -> np.ndarray:
        """Sorted distinct values of grid key ``name`` (rad or rad/s), shape (n,)."""
        return np.array(sorted({c.key(name) for c in self.cells}))

    def values(self, quantity: str) -> np.ndarray:
        """``quantity`` of every cell, in cell order, NaN where undefined; shape (n_cells,).

        ``quantity`` is a :class:`CellSummary` field (``p_right``, ``t_right_mean``, ...) or
        ``outcome:NAME`` for the count of outcome NAME.
        """
        if quantity.startswith("outcome:"):
            name = quantity.split(":", 1)[1]
            if name not in OUTCOME_KEYS:
                raise InputError(f"unknown outcome {name!r}; valid: {', '.join(OUTCOME_KEYS)}")
            return np.array([c.outcomes.get(name, 0) for c in self.cells], dtype=float)
        if quantity not in _FLOAT_FIELDS and quantity != "n_trials":
            raise InputError(
                f"unknown summary quantity {quantity!r}; valid: "
                f"{', '.join(('n_trials', *_FLOAT_FIELDS))}, outcome:NAME"
            )
        vals = [getattr(c, quantity) for c in self.cells]
        return np.array([np.nan if v is None else v for v in vals], dtype=float)

    def grid(self, quantity: str) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """``quantity`` on the grid: ``(x0, x1, Z)`` with Z of shape (len(x0), len(x1)).

        ``x0`` and ``x1`` are :meth:`axis` of the first and second grid key; cells missing
        from the grid are NaN.
        """
        k0, k1 = self.grid_keys
        x0, x1 = self.axis(k0), self.axis(k1)
        z = np.full((len(x0), len(x1)), np.nan)
        for c, v in zip(self.cells, self.values(quantity), strict=True):
            z[np.searchsorted(x0, c.key(k0)), np.searchsorted(x1, c.key(k1))] = v
        return x0, x1, z

    def to_dict(self) -> dict[str, object]:
        """The ``summary.json`` document: grid keys and times in the units of their names."""
        cells = []
        for c in self.cells:
            d: dict[str, object] = {json_key(k): grid_deg(v) for k, v in c.keys}
            d.update(
                {
                    "n_trials": c.n_trials,
                    "p_right": c.p_right,
                    "t_right_mean_s": c.t_right_mean,
                    "t_right_sd_s": c.t_right_sd,
                    "t_rise_mean_s": c.t_rise_mean,
                    "t_fall_mean_s": c.t_fall_mean,
                    "beta_mean_deg": None if c.beta_mean is None else c.beta_mean / DEG,
                    "outcomes": {k: int(c.outcomes.get(k, 0)) for k in OUTCOME_KEYS},
                }
            )
            cells.append(d)
        return {
            "experiment": self.experiment,
            "preset": self.preset,
            "trials_per_cell": self.trials_per_cell,
            "grid_keys": [json_key(k) for k in self.grid_keys],
            "cells": cells,
        }

    @classmethod
    def from_dict(cls, doc: Mapping[str, Any]) -> SweepSummary:
        """Inverse of :meth:`to_dict` (``doc`` as parsed from JSON)."""
        json_keys = list(doc["grid_keys"])
        names = tuple(k.rsplit("_deg", 1)[0] for k in json_keys)
        cells = []
        for d in doc["cells"]:
            beta = d["beta_mean_deg"]
            cells.append(
                CellSummary(
                    keys=tuple((n, d[j] * DEG) for n, j in zip(names, json_keys, strict=True)),
                    n_trials=int(d["n_trials"]),
                    p_right=d["p_right"],
                    t_right_mean=d["t_right_mean_s"],
                    t_right_sd=d["t_right_sd_s"],
                    t_rise_mean=d["t_rise_mean_s"],
                    t_fall_mean=d["t_fall_mean_s"],
                    beta_mean=None if beta is None else beta * DEG,
                    outcomes=dict(d["outcomes"]),
                )
            )
        return cls(
            experiment=str(doc["experiment"]),
            preset=str(doc["preset"]),
            trials_per_cell=int(doc["trials_per_cell"]),
            grid_keys=names,
            cells=tuple(cells),
        )


_FLOAT_FIELDS = ("p_right", "t_right_mean", "t_right_sd", "t_rise_mean", "t_fall_mean", "beta_mean")


def _mean(x: np.ndarray) -> float | None:
    x = x[np.isfinite(x)]
    return float(np.mean(x)) if x.size else None


def summarise(table: pa.Table, config: ExperimentConfig) -> SweepSummary:
    """Aggregate a results table cell by cell (definitions in :class:`CellSummary`).

    ``table`` has :data:`SCHEMA`'s columns (rows of any order); cells of ``config`` without
    rows get ``n_trials = 0`` and undefined aggregates.
    """
    cell = table.column("cell").to_numpy()
    outcome = np.array(table.column("outcome").to_pylist(), dtype=object)

    def col(name: str) -> np.ndarray:
        return table.column(name).to_numpy(zero_copy_only=False).astype(float)

    p_right, t_right, t_rise = col("p_right"), col("t_right_s"), col("t_rise_s")
    t_fall, beta = col("t_fall_s"), col("beta_deg") * DEG
    unknown = set(outcome.tolist()) - set(OUTCOME_KEYS)
    if unknown:
        raise InputError(
            f"outcome must be one of {', '.join(OUTCOME_KEYS)}, got {sorted(unknown)[0]!r}"
        )
    cells = []
    for c in config.cells():
        rows = cell == c.index
        ok = rows & (outcome != "error")
        tr = t_right[ok]
        tr = tr[np.isfinite(tr)]
        cells.append(
            CellSummary(
                keys=c.keys,
                n_trials=int(rows.sum()),
                p_right=_mean(p_right[ok]),
                t_right_mean=_mean(tr),
                t_right_sd=float(np.std(tr, ddof=1)) if tr.size >= 2 else None,
                t_rise_mean=_mean(t_rise[ok]),
                t_fall_mean=_mean(t_fall[ok]),
                beta_mean=_mean(beta[ok]),
                outcomes={k: int(np.sum(outcome[rows] == k)) for k in OUTCOME_KEYS},
            )
        )
    return SweepSummary(
        experiment=config.experiment,
        preset=config.preset,
        trials_per_cell=config.trials_per_cell,
        grid_keys=config.grid_keys,
        cells=tuple(cells),
    )
