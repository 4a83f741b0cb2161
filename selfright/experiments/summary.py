"""The per-cell summaries of a sweep, ``summary.json`` (docs/experiments.md, docs/protocols.md).

:func:`summarise` aggregates a results table (:data:`selfright.experiments.store.SCHEMA`)
cell by cell into a :class:`SweepSummary`, the input of the sweep figures, the report and the
calibrations; :meth:`SweepSummary.to_dict` and :meth:`SweepSummary.from_dict` are its
``summary.json`` document. This module holds no storage: reading a summary needs neither
Parquet nor a results folder's lock.
"""

from __future__ import annotations

from collections.abc import Mapping
from dataclasses import dataclass
from pathlib import Path
from typing import TYPE_CHECKING, Any

import numpy as np

from selfright.errors import InputError, parse_json_object
from selfright.experiments.protocols import ExperimentConfig, grid_factor, grid_value
from selfright.units import DEG

if TYPE_CHECKING:
    import pyarrow as pa

OUTCOMES = ("success", "over_righting", "under_righting", "failure", "slid")
"""The outcomes of a trial that did not fail to simulate (docs/protocols.md); ``slid``, a
robot that slid downhill still overturned, only on a slope (docs/terrain.md)."""
OUTCOME_KEYS = (*OUTCOMES, "error")
"""Every outcome a row may carry: the scored ones and ``error``, a trial whose simulation
failed its health checks (docs/protocols.md, docs/simulation.md)."""
SLOPE_ONLY_OUTCOMES = ("slid",)
"""Outcomes that a ``summary.json`` cell lists only where they occur, so that a level
ground's summary is that of the toolkit before slopes (docs/terrain.md)."""


_UNIT_SUFFIX = {"theta": "_deg", "omega": "_deg_s"}


def _protocol_key(grid_key: str) -> bool:
    return "." not in grid_key and grid_key.split("_")[0] in _UNIT_SUFFIX


def json_key(grid_key: str) -> str:
    """Name of a grid key in ``summary.json``: ``theta_wing`` -> ``theta_wing_deg`` and
    ``omega_wing`` -> ``omega_wing_deg_s``; any other key (a schedule parameter such as
    ``wing.0.to_deg`` or ``all.0.delay_s``) names its unit already and is kept.

    Parameters
    ----------
    grid_key : str
        A grid key (``theta_...``, ``omega_...`` or a schedule parameter).
    """
    if _protocol_key(grid_key):
        return grid_key + _UNIT_SUFFIX[grid_key.split("_")[0]]
    return grid_key


def grid_key_of(name: str) -> str:
    """The grid key of a ``summary.json`` key: the inverse of :func:`json_key`.

    Parameters
    ----------
    name : str
        A key of ``summary.json``'s ``grid_keys``.
    """
    base = name.rsplit("_deg", 1)[0]
    return base if _protocol_key(base) and json_key(base) == name else name


@dataclass(frozen=True)
class CellSummary:
    """Aggregates of one cell's trials (docs/protocols.md). SI units; None where undefined.

    Attributes
    ----------
    keys : tuple of (str, float)
        The cell's grid coordinates (rad, rad/s).
    n_trials : int
        Rows in the cell, errors included.
    p_right : float or None
        Mean righting score over the trials that did not error.
    t_right_mean, t_rise_mean, t_fall_mean : float or None
        Means over the trials where the time is defined (those that righted, for t_right),
        errors excluded (s).
    t_right_sd : float or None
        Sample standard deviation (ddof = 1) of the same t_right values (s); None with fewer
        than two of them.
    beta_mean : float or None
        Mean heading change over the trials where it is defined (rad).
    outcomes : mapping of str to int
        Count of each of :data:`OUTCOME_KEYS`.
    """

    keys: tuple[tuple[str, float], ...]  # rad, rad/s
    n_trials: int  # -
    p_right: float | None  # -
    t_right_mean: float | None  # s
    t_right_sd: float | None  # s
    t_rise_mean: float | None  # s
    t_fall_mean: float | None  # s
    beta_mean: float | None  # rad
    outcomes: Mapping[str, int]  # count of each of OUTCOME_KEYS

    def key(self, name: str) -> float:
        """The cell's coordinate ``name`` (rad or rad/s).

        Parameters
        ----------
        name : str
            A grid key of the sweep.
        """
        return dict(self.keys)[name]


@dataclass(frozen=True)
class SweepSummary:
    """Per-cell aggregates of a sweep (docs/protocols.md), the input of the sweep figures.

    Attributes
    ----------
    experiment : str
        The experiment's name.
    preset : str
        The morphology's name.
    trials_per_cell : int
        Trials planned per cell.
    grid_keys : tuple of str
        The grid keys, one or two: ``("theta_wing", "omega_wing")`` for the symmetric
        protocol, schedule parameters (``("wing.0.to_deg",)``) for a schedule sweep.
    cells : tuple of CellSummary
        Every cell, in the experiment's cell order.
    """

    experiment: str
    preset: str
    trials_per_cell: int
    grid_keys: tuple[str, ...]  # e.g. ("theta_wing", "omega_wing")
    cells: tuple[CellSummary, ...]

    def axis_values(self, name: str) -> np.ndarray:
        """:meth:`axis` in the unit of the key (degrees for angles, :func:`grid_factor`).

        Parameters
        ----------
        name : str
            One of :attr:`grid_keys`.
        """
        return self.axis(name) / grid_factor(name)

    def line(self, quantity: str) -> tuple[np.ndarray, np.ndarray]:
        """``quantity`` along a one-key grid: ``(x, y)``, x the sorted :meth:`axis` (SI).

        Parameters
        ----------
        quantity : str
            As for :meth:`values`.
        """
        if len(self.grid_keys) != 1:
            raise InputError(f"a line needs a grid of one key, got {len(self.grid_keys)}")
        (k0,) = self.grid_keys
        x = self.axis(k0)
        y = np.full(len(x), np.nan)
        for c, v in zip(self.cells, self.values(quantity), strict=True):
            y[np.searchsorted(x, c.key(k0))] = v
        return x, y

    def axis(self, name: str) -> np.ndarray:
        """Sorted distinct values of grid key ``name`` (rad or rad/s), shape (n,).

        Parameters
        ----------
        name : str
            One of :attr:`grid_keys`.
        """
        return np.array(sorted({c.key(name) for c in self.cells}))

    def values(self, quantity: str) -> np.ndarray:
        """``quantity`` of every cell, in cell order, NaN where undefined; shape (n_cells,).

        Parameters
        ----------
        quantity : str
            A :class:`CellSummary` field (``p_right``, ``t_right_mean``, ...) or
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
        from the grid are NaN. The grid needs two keys (:meth:`line` for one).

        Parameters
        ----------
        quantity : str
            As for :meth:`values`.
        """
        if len(self.grid_keys) != 2:
            raise InputError(f"a map needs a grid of two keys, got {len(self.grid_keys)}")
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
            d: dict[str, object] = {json_key(k): grid_value(k, v) for k, v in c.keys}
            d.update(
                {
                    "n_trials": c.n_trials,
                    "p_right": c.p_right,
                    "t_right_mean_s": c.t_right_mean,
                    "t_right_sd_s": c.t_right_sd,
                    "t_rise_mean_s": c.t_rise_mean,
                    "t_fall_mean_s": c.t_fall_mean,
                    "beta_mean_deg": None if c.beta_mean is None else c.beta_mean / DEG,
                    "outcomes": {
                        k: int(c.outcomes.get(k, 0))
                        for k in OUTCOME_KEYS
                        if k not in SLOPE_ONLY_OUTCOMES or c.outcomes.get(k, 0)
                    },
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
        """Inverse of :meth:`to_dict`.

        Parameters
        ----------
        doc : mapping
            A ``summary.json`` document, as parsed from JSON.
        """
        json_keys = list(doc["grid_keys"])
        names = tuple(grid_key_of(k) for k in json_keys)
        cells = []
        for d in doc["cells"]:
            beta = d["beta_mean_deg"]
            cells.append(
                CellSummary(
                    keys=tuple(
                        (n, d[j] * grid_factor(n)) for n, j in zip(names, json_keys, strict=True)
                    ),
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


def _outcome_counts(outcome: np.ndarray) -> dict[str, int]:
    """Each outcome's count; a slope-only outcome only where it occurs
    (:data:`SLOPE_ONLY_OUTCOMES`)."""
    counts = {k: int(np.sum(outcome == k)) for k in OUTCOME_KEYS}
    return {k: n for k, n in counts.items() if n or k not in SLOPE_ONLY_OUTCOMES}


def summarise(table: pa.Table, config: ExperimentConfig) -> SweepSummary:
    """Aggregate a results table cell by cell (definitions in :class:`CellSummary`).

    Parameters
    ----------
    table : pyarrow.Table
        Rows of :data:`selfright.experiments.store.SCHEMA`, in any order.
    config : ExperimentConfig
        The sweep; its cells without rows get ``n_trials = 0`` and undefined aggregates.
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
                outcomes=_outcome_counts(outcome[rows]),
            )
        )
    return SweepSummary(
        experiment=config.experiment,
        preset=config.preset,
        trials_per_cell=config.trials_per_cell,
        grid_keys=config.grid_keys,
        cells=tuple(cells),
    )


def read_summary(directory: str | Path) -> SweepSummary:
    """``DIR/summary.json`` of a finished sweep.

    Parameters
    ----------
    directory : str or Path
        The sweep folder.
    """
    return SweepSummary.from_dict(
        parse_json_object(
            (Path(directory) / "summary.json").read_text(), str(Path(directory) / "summary.json")
        )
    )
