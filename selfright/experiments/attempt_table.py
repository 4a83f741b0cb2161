"""Attempt trials as a table: one row per attempt (docs/attempts.md).

A trial under the attempt controller (:class:`~selfright.sim.attempts.AttemptTrial`) has a
list of attempts. The table holds **one row per attempt**, each with its trial's columns
repeated, so that P_right per attempt, the outcome of attempt k or the time spent waiting are
plain group-bys; a trial that made no attempt (never found overturned, or an error before its
first) has one row with the attempt columns null. Times in s, work in J, scales and delays as
the policy gave them.

:func:`write_attempt_table` writes it as one Parquet file by the store's rule
(:func:`selfright.experiments.store.write_checked_table`: a checksum file beside it, the
fingerprint of the controller's document in its metadata, written whole or not at all).
"""

from __future__ import annotations

import json
from collections.abc import Mapping, Sequence
from pathlib import Path
from typing import Any

import pyarrow as pa

from selfright.experiments.protocols import fingerprint
from selfright.experiments.store import write_checked_table
from selfright.sim.attempts import AttemptTrial

SCHEMA = pa.schema(
    [
        ("seed", pa.int64()),
        ("righted", pa.bool_()),
        ("attempts_to_right", pa.int64()),
        ("time_to_right_s", pa.float64()),
        ("t_detect_s", pa.float64()),
        ("actuator_work_J", pa.float64()),
        ("mode", pa.string()),
        ("error", pa.string()),
        ("attempt", pa.int64()),
        ("attempt_t_start_s", pa.float64()),
        ("attempt_t_end_s", pa.float64()),
        ("attempt_settled", pa.bool_()),
        ("attempt_righted", pa.bool_()),
        ("attempt_scales", pa.string()),
        ("attempt_delays_s", pa.string()),
    ]
)
"""The columns, in order; scales and delays are JSON objects by variable."""


def attempt_rows(trials: Sequence[AttemptTrial]) -> list[dict[str, Any]]:
    """One row per attempt of every trial, in the trials' order (the module docstring).

    Parameters
    ----------
    trials : sequence of AttemptTrial
    """
    rows = []
    for t in trials:
        head = {
            "seed": t.seed,
            "righted": t.righted,
            "attempts_to_right": t.attempts_to_right,
            "time_to_right_s": t.time_to_right,
            "t_detect_s": t.t_detect,
            "actuator_work_J": t.actuator_work,
            "mode": t.mode,
            "error": t.error,
        }
        blank = dict.fromkeys(SCHEMA.names[len(head) :])
        if not t.attempts:
            rows.append({**head, **blank})
        for a in t.attempts:
            rows.append(
                {
                    **head,
                    "attempt": a.index,
                    "attempt_t_start_s": a.t_start,
                    "attempt_t_end_s": a.t_end,
                    "attempt_settled": a.settled,
                    "attempt_righted": a.righted,
                    "attempt_scales": json.dumps(a.amplitude_scales, sort_keys=True),
                    "attempt_delays_s": json.dumps(a.delays, sort_keys=True),
                }
            )
    return rows


def attempt_table(trials: Sequence[AttemptTrial]) -> pa.Table:
    """:func:`attempt_rows` as a table of :data:`SCHEMA`.

    Parameters
    ----------
    trials : sequence of AttemptTrial
    """
    return pa.Table.from_pylist(attempt_rows(trials), schema=SCHEMA)


def write_attempt_table(
    path: Path, trials: Sequence[AttemptTrial], config: Mapping[str, object]
) -> None:
    """Write the attempt table to ``path`` (Parquet), checksum first (the module docstring).

    Parameters
    ----------
    path : Path
        Missing folders on the way are made.
    trials : sequence of AttemptTrial
    config : mapping
        The controller's document (finite numbers only); its fingerprint goes into the file's
        metadata.
    """
    path = Path(path)
    path.parent.mkdir(parents=True, exist_ok=True)
    write_checked_table(path, attempt_table(trials), fingerprint(dict(config)))
