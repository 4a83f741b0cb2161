"""Sweep execution, locally or on Dask distributed, behind one interface (SPEC 8).

A runner takes batches of planned trials and yields the finished rows of each batch as it
completes:

* :class:`LocalRunner` (the default) runs one batch at a time through the simulation's native
  batched rollout on ``workers`` threads;
* :class:`DaskRunner` sends batches to a Dask cluster: a running one at a ``tcp://HOST:PORT``
  scheduler address, or a :class:`distributed.LocalCluster` of ``local_workers`` processes
  with one thread each that it starts and stops itself.

:func:`run_sweep` ties a runner to the results store: it skips the trials already stored,
persists every finished batch at once, and consolidates the table when the sweep is complete.
Each trial's result depends only on its seed (SPEC 6), and the table is sorted by (cell,
trial), so every runner gives the same table, bit for bit, whatever the number of workers and
however the batches are cut.
"""

from __future__ import annotations

import math
import re
import time
from collections.abc import Iterator, Sequence
from dataclasses import dataclass
from pathlib import Path
from typing import TYPE_CHECKING, Protocol

import mujoco
import pyarrow as pa

from selfright import progress as progress_bars
from selfright.errors import InputError, check_positive_int, check_range
from selfright.experiments.protocols import (
    CODE_DIGEST,
    ExperimentConfig,
    PlannedTrial,
    config_document,
)
from selfright.experiments.store import ResultsStore, SweepSummary, summarise, trial_row
from selfright.geometry.morphology import Morphology
from selfright.sim.rollout import run_trials

if TYPE_CHECKING:
    from distributed import Client, LocalCluster

Row = dict[str, object]


def run_batch(
    morphology: Morphology, experiment: str, trials: Sequence[PlannedTrial], n_threads: int = 1
) -> list[Row]:
    """Simulate ``trials`` in one batched rollout and return their table rows.

    The rows record the MuJoCo release and the model hash of the process that ran them.
    """
    results = run_trials(morphology, [t.spec for t in trials], n_threads=n_threads)
    return [
        trial_row(
            t,
            experiment,
            morphology.name,
            r.metrics,
            mujoco.__version__,
            r.model_hash,
            t_end=float(r.series.t[-1]),
            at_rest=r.at_rest,
        )
        for t, r in zip(trials, results, strict=True)
    ]


class Runner(Protocol):
    """What :func:`run_sweep` needs from an executor."""

    def batch_size(self, n_pending: int) -> int:
        """Trials per batch for a sweep with ``n_pending`` trials to go."""
        ...

    def __enter__(self) -> Runner: ...

    def __exit__(self, *exc: object) -> None: ...

    def run(
        self, morphology: Morphology, experiment: str, batches: Sequence[Sequence[PlannedTrial]]
    ) -> Iterator[list[Row]]:
        """Yield the rows of each batch as it finishes (in any order)."""
        ...


@dataclass(frozen=True)
class LocalRunner:
    """Batches run one after another on ``workers`` threads of the batched rollout."""

    workers: int = 1  # -, threads of the rollout
    batch: int | None = None  # -, trials per batch; None: 8 per worker

    def __post_init__(self) -> None:
        check_positive_int("workers", self.workers, lo=1)
        if self.batch is not None:
            check_positive_int("batch", self.batch, lo=1)

    def batch_size(self, n_pending: int) -> int:
        """``batch``, or 8 trials per worker: few enough to persist often, enough to keep
        every thread busy."""
        return self.batch if self.batch is not None else 8 * self.workers

    def __enter__(self) -> LocalRunner:
        return self

    def __exit__(self, *exc: object) -> None:
        return None

    def run(
        self, morphology: Morphology, experiment: str, batches: Sequence[Sequence[PlannedTrial]]
    ) -> Iterator[list[Row]]:
        """Yield each batch's rows in turn."""
        for b in batches:
            yield run_batch(morphology, experiment, b, n_threads=self.workers)


_ADDRESS = re.compile(r"^tcp://(?P<host>\[[0-9A-Fa-f:.]+\]|[A-Za-z0-9_.-]+):(?P<port>\d{1,5})$")


def check_scheduler_address(address: object) -> str:
    """Return ``address`` if it has the form ``tcp://HOST:PORT`` (port in [1, 65535])."""
    text = str(address)
    match = _ADDRESS.match(text) if isinstance(address, str) else None
    if match is None or not 1 <= int(match.group("port")) <= 65535:
        raise InputError(
            f"scheduler must be an address tcp://HOST:PORT with PORT in [1, 65535], got {text!r}"
        )
    return text


class DaskRunner:
    """Batches run as Dask tasks, one thread each (SPEC 8).

    Give ``scheduler`` (``tcp://HOST:PORT`` of a running scheduler) or ``local_workers`` (start
    a LocalCluster of that many single-threaded worker processes). Use it as a context manager:
    entering connects, and raises :class:`InputError` if no scheduler answers within
    ``connect_timeout`` seconds or its workers run another MuJoCo release.
    """

    def __init__(
        self,
        scheduler: str | None = None,
        local_workers: int | None = None,
        batch: int | None = None,
        connect_timeout: float = 3.0,
    ):
        if (scheduler is None) == (local_workers is None):
            raise InputError(
                "give either scheduler (tcp://HOST:PORT) or local_workers, not both or neither"
            )
        self.scheduler = None if scheduler is None else check_scheduler_address(scheduler)
        self.local_workers = (
            None if local_workers is None else check_positive_int("dask_local", local_workers, lo=1)
        )
        self.batch = None if batch is None else check_positive_int("batch", batch, lo=1)
        self.connect_timeout = check_range(
            "connect_timeout", connect_timeout, 0.0, None, lo_open=True, unit="s"
        )
        self._client: Client | None = None
        self._cluster: LocalCluster | None = None

    def __enter__(self) -> DaskRunner:
        import logging

        try:
            from distributed import Client, LocalCluster
        except ModuleNotFoundError:
            raise InputError(
                "Dask sweeps need the 'dask' extra: pip install 'selfright[dask]'"
            ) from None

        if self.local_workers is not None:
            self._cluster = LocalCluster(
                n_workers=self.local_workers,
                threads_per_worker=1,
                processes=True,
                dashboard_address=None,
                silence_logs=logging.ERROR,
            )
            self._client = Client(self._cluster)
        else:
            try:
                self._client = Client(self.scheduler, timeout=f"{self.connect_timeout}s")
            except (OSError, TimeoutError) as exc:
                raise InputError(
                    f"scheduler {self.scheduler} is unreachable: no Dask scheduler "
                    f"answered within {self.connect_timeout:g} s "
                    f"({type(exc).__name__})"
                ) from None
        try:
            self._check_workers()
        except BaseException:
            self.__exit__()
            raise
        return self

    def _check_workers(self) -> None:
        if self._client is None:
            raise RuntimeError("DaskRunner is not connected; use it in a with block")
        found = self._client.run(_provenance)
        where = f"scheduler {self.scheduler}" if self.scheduler else "local cluster"
        if not found:
            raise InputError(f"{where} has no workers")
        for version, digest in found.values():
            if version != mujoco.__version__:
                raise InputError(
                    f"{where} workers run MuJoCo {version}, this sweep needs "
                    f"MuJoCo {mujoco.__version__}"
                )
            if digest != CODE_DIGEST:
                raise InputError(
                    f"{where} workers run other selfright simulation code than "
                    "this process (source digest differs); results would not mix"
                )

    def __exit__(self, *exc: object) -> None:
        if self._client is not None:
            self._client.close()
            self._client = None
        if self._cluster is not None:
            self._cluster.close()
            self._cluster = None

    @property
    def n_workers(self) -> int:
        """Number of workers of the connected cluster."""
        if self._client is None:
            raise RuntimeError("DaskRunner is not connected; use it in a with block")
        return max(1, len(self._client.scheduler_info(n_workers=-1)["workers"]))

    def batch_size(self, n_pending: int) -> int:
        """``batch``, or about four batches per worker (at most 16 trials each)."""
        if self.batch is not None:
            return self.batch
        return max(1, min(16, math.ceil(n_pending / (4 * self.n_workers))))

    def run(
        self, morphology: Morphology, experiment: str, batches: Sequence[Sequence[PlannedTrial]]
    ) -> Iterator[list[Row]]:
        """Submit every batch and yield their rows as they finish."""
        from distributed import as_completed

        if self._client is None:
            raise RuntimeError("DaskRunner is not connected; use it in a with block")
        [m] = self._client.scatter([morphology], broadcast=True)
        futures = [
            self._client.submit(run_batch, m, experiment, list(b), 1, pure=False) for b in batches
        ]
        try:
            for fut in as_completed(futures):
                yield fut.result()
        finally:
            for fut in futures:
                fut.cancel()


def _provenance() -> tuple[str, str]:
    from selfright.experiments.protocols import CODE_DIGEST as digest

    return mujoco.__version__, digest


def _check_provenance(rows: Sequence[Row], document: dict[str, object]) -> None:
    """Refuse rows computed by another MuJoCo release or model (a cluster running other code)."""
    for key in ("mujoco_version", "model_hash"):
        found = {r[key] for r in rows} - {document[key]}
        if found:
            raise RuntimeError(
                f"a worker computed trials with {key} {sorted(found, key=str)[0]}, "
                f"this sweep needs {document[key]}; they were not stored"
            )


@dataclass(frozen=True)
class SweepResult:
    """A finished sweep: its summary and table, and how much of it this run computed."""

    summary: SweepSummary
    table: pa.Table
    directory: Path
    n_computed: int  # -, trials simulated by this run
    n_reused: int  # -, trials found in the store and not recomputed
    wall_time: float  # s, of this run


def run_sweep(
    config: ExperimentConfig,
    out: str | Path,
    runner: Runner | None = None,
    progress: bool = False,
) -> SweepResult:
    """Run (or resume) the sweep ``config`` into the folder ``out`` (SPEC 8).

    The folder is checked before anything is written, and the runner is connected before the
    folder is created, so bad input (a file, a folder of another configuration, an
    unreachable scheduler) raises :class:`InputError` and leaves nothing behind. Trials already
    stored are skipped; each finished batch is persisted at once; once every trial is stored,
    ``trials.parquet`` and ``summary.json`` are written.

    Parameters
    ----------
    config : the experiment.
    out : the sweep folder.
    runner : a :class:`LocalRunner` (default, one worker) or a :class:`DaskRunner`.
    progress : draw a progress bar with the time left (on a terminal, not in CI).
    """
    t0 = time.perf_counter()
    runner = LocalRunner() if runner is None else runner
    document = config_document(config)
    store = ResultsStore.open(out, document)
    finished = store.finished_keys() if store.directory.exists() else set()
    planned = config.trials()
    pending = [t for t in planned if t.key not in finished]
    n_done = 0
    if not pending:
        store.create()
    else:
        with runner:
            store.create()
            size = runner.batch_size(len(pending))
            batches = [pending[i : i + size] for i in range(0, len(pending), size)]
            rows_iter = runner.run(config.morphology, config.experiment, batches)
            desc = f"sweep {config.experiment} {config.preset}"
            for rows in progress_bars.track(rows_iter, desc, total=len(batches), enabled=progress):
                _check_provenance(rows, document)
                store.append(rows)
                n_done += len(rows)
    table = store.consolidate(config)
    summary = summarise(table, config)
    store.write_summary(summary)
    return SweepResult(
        summary=summary,
        table=table,
        directory=store.directory,
        n_computed=n_done,
        n_reused=len(planned) - len(pending),
        wall_time=time.perf_counter() - t0,
    )
