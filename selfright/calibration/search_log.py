"""The log of a resumable search (docs/calibration.md): one JSON line per evaluated candidate,
appended and flushed to disk as each evaluation ends, after a header line that names the
search. A killed search resumes from it: the candidates it holds are read back instead of
evaluated again, and since CMA-ES is deterministic given the values it is told, replaying
them rebuilds its state exactly.

A kill during a write leaves at most a partial last line; it is dropped when the log is
opened again. A log of another search (another seed, structure, population or problem) is
refused with a one-line error rather than mixed in.
"""

from __future__ import annotations

import json
import math
import os
from collections.abc import Mapping
from dataclasses import dataclass, field
from pathlib import Path

from selfright.calibration.search import Candidate
from selfright.errors import InputError

LOG_NAME = "search-log.jsonl"
"""The log's file name in a calibration's ``--out`` folder."""
LOG_FORMAT = "selfright search log 1"
"""The first line's ``format``: the version of the log's layout."""


def _line(document: Mapping[str, object]) -> str:
    return json.dumps(document, sort_keys=True, separators=(",", ":"), allow_nan=False) + "\n"


def _candidate(entry: object, path: Path, number: int) -> Candidate:
    """The candidate of a log line, or a one-line :class:`InputError` naming the line."""
    try:
        assert isinstance(entry, dict)
        c = Candidate(
            int(entry["stage"]),
            tuple(float(v) for v in entry["u"]),
            tuple(float(v) for v in entry["x"]),
            float(entry["misfit"]),
            float(entry["criterion"]),
        )
    except (AssertionError, KeyError, TypeError, ValueError):
        raise InputError(f"{path} line {number} is not a search log entry") from None
    if not all(math.isfinite(v) for v in (*c.u, *c.x, c.misfit, c.criterion)):
        raise InputError(f"{path} line {number} holds a value that is not finite")
    return c


@dataclass
class SearchLog:
    """An open search log: the candidates it held when opened, by their scaled point, and the
    file that each new one is appended to.

    Attributes
    ----------
    path : Path
        The log file (:data:`LOG_NAME` in a calibration's folder).
    header : dict
        What the log belongs to: the search's settings, seed, parameters and problem.
    logged : dict of tuple to Candidate
        The candidates read back, by their scaled point ``u``.
    entries : list of Candidate
        Every candidate of the log in order, those read back and those appended since (a
        search whose points can repeat across its rounds, as the search across structures
        does across structures that share a starting point, keys them itself).
    structures : list of str or None
        The structure's label that each entry of :attr:`entries` was logged with (the
        search across structures labels its robustness points so); None where none was.
    """

    path: Path
    header: dict[str, object]
    logged: dict[tuple[float, ...], Candidate] = field(default_factory=dict)
    entries: list[Candidate] = field(default_factory=list)
    structures: list[str | None] = field(default_factory=list)

    @classmethod
    def open(cls, path: str | Path, header: Mapping[str, object]) -> SearchLog:
        """Open the log at ``path`` for ``header``'s search: read what it holds, or start it.

        Parameters
        ----------
        path : str or Path
            The log file; its folder is made if missing.
        header : mapping
            JSON-ready: what the search is. An existing log must have been written with
            the same header, else :class:`InputError`.
        """
        path = Path(path)
        want = json.loads(_line({"format": LOG_FORMAT, **header}))
        log = cls(path, dict(header))
        if not path.exists():
            path.parent.mkdir(parents=True, exist_ok=True)
            with path.open("w") as f:
                f.write(_line(want))
            return log
        text = path.read_text()
        lines = text.split("\n")
        complete, partial = lines[:-1], lines[-1]
        if partial:  # a write that a kill cut short: drop it
            path.write_text("".join(s + "\n" for s in complete))
        if not complete:
            raise InputError(f"{path} is empty; remove it to start the search afresh")
        try:
            got = json.loads(complete[0])
        except ValueError:
            got = None
        if got != want:
            raise InputError(
                f"{path} is the log of another search (seed, structure, population or "
                "problem differ); remove it or give another --out"
            )
        for number, line in enumerate(complete[1:], 2):
            try:
                entry = json.loads(line)
            except ValueError:
                raise InputError(f"{path} line {number} is not JSON") from None
            c = _candidate(entry, path, number)
            log.logged[c.u] = c
            log.entries.append(c)
            label = entry.get("structure")
            log.structures.append(label if isinstance(label, str) else None)
        return log

    def append(self, candidate: Candidate, *, structure: str | None = None) -> None:
        """Append ``candidate`` and flush it to disk before returning.

        Parameters
        ----------
        candidate : Candidate
            A candidate just evaluated.
        structure : str, optional
            The label of the structure it belongs to, kept in its line where given.
        """
        entry: dict[str, object] = {
            "stage": candidate.stage,
            "u": list(candidate.u),
            "x": list(candidate.x),
            "misfit": candidate.misfit,
            "criterion": candidate.criterion,
        }
        if structure is not None:
            entry["structure"] = structure
        with self.path.open("a") as f:
            f.write(_line(entry))
            f.flush()
            os.fsync(f.fileno())
        self.logged[candidate.u] = candidate
        self.entries.append(candidate)
        self.structures.append(structure)
