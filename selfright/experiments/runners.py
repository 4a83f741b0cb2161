"""Sweep execution, locally or on Dask distributed, behind one interface (docs/experiments.md).

A runner takes batches of planned trials and yields the finished rows of each batch as it
completes:

* :class:`LocalRunner` (the default) runs one batch at a time through the simulation's native
  batched rollout on ``workers`` threads;
* :class:`DaskRunner` sends batches to a Dask cluster: a running one at a ``tcp://HOST:PORT``
  scheduler address, or a :class:`distributed.LocalCluster` of ``local_workers`` processes
  with one thread each that it starts and stops itself. Each task carries everything it needs
  (the morphology and its trials), so a task lost with its worker is simply run again.

:func:`run_sweep` ties a runner to the results store: it takes the folder's lock, skips the
trials already stored, persists every finished batch at once, and consolidates the table when
the sweep is complete. Each trial's result depends only on its seed (docs/simulation.md), and
the table is sorted by (cell, trial), so every runner gives the same table, bit for bit,
whatever the number of workers and however the batches are cut.
"""

from __future__ import annotations

import concurrent.futures
import importlib.util
import math
import multiprocessing
import re
import threading
import time
from collections.abc import Callable, Iterator, Sequence
from contextlib import ExitStack
from dataclasses import dataclass
from pathlib import Path
from typing import TYPE_CHECKING, Any, Protocol

import mujoco
import pyarrow as pa

from selfright import progress as progress_bars
from selfright.errors import InputError, check_positive_int, check_range
from selfright.experiments.protocols import (
    CODE_DIGEST,
    ExperimentConfig,
    GroundedRobot,
    PlannedTrial,
    SweepRobot,
    batch_robot,
    sim_robot,
)
from selfright.experiments.store import ResultsStore, trial_row
from selfright.experiments.summary import SweepSummary, summarise
from selfright.sim.model import DEFAULT_OPTIONS, options_on
from selfright.sim.robot import Robot
from selfright.sim.rollout import run_trials
from selfright.sim.trial import TrialResult

if TYPE_CHECKING:
    from distributed import Client, LocalCluster

Row = dict[str, object]
BatchFunction = Callable[[Any, str, Sequence[PlannedTrial], int], list[Row]]
"""What runs one batch: ``(robot, experiment, trials, n_threads) -> rows``, the robot a
:class:`~selfright.geometry.morphology.Morphology` or an
:class:`~selfright.experiments.protocols.AssemblyRobot`; a module-level function, so that a
Dask task can carry it (:func:`run_batch` for a sweep)."""


def run_batch(
    morphology: SweepRobot | Robot | GroundedRobot,
    experiment: str,
    trials: Sequence[PlannedTrial],
    n_threads: int = 1,
) -> list[Row]:
    """Simulate ``trials`` in one batched rollout and return their table rows.

    The rows record the MuJoCo release and the model hash of the process that ran them.

    Parameters
    ----------
    morphology : Morphology, AssemblyRobot, Robot or GroundedRobot
        The robot the trials simulate, on its ground if a :class:`GroundedRobot`
        (docs/terrain.md); its ``name`` is the rows' ``preset``.
    experiment : str
        The experiment's name, as the rows record it.
    trials : sequence of PlannedTrial
        The trials, in the order of the rows returned.
    n_threads : int
        Threads of the batched rollout, >= 1.
    """
    options = DEFAULT_OPTIONS
    if isinstance(morphology, GroundedRobot):
        options = options_on(morphology.ground)
        morphology = morphology.robot
    results = run_trials(
        sim_robot(morphology), [t.spec for t in trials], n_threads=n_threads, options=options
    )
    return result_rows(morphology, experiment, trials, results)


def result_rows(
    morphology: SweepRobot | Robot,
    experiment: str,
    trials: Sequence[PlannedTrial],
    results: Sequence[TrialResult],
) -> list[Row]:
    """The table rows of simulated ``trials``, with this process's MuJoCo release.

    Parameters
    ----------
    morphology : Morphology, AssemblyRobot or Robot
        The robot the trials simulated; its ``name`` is the rows' ``preset``.
    experiment : str
        The experiment's name, as the rows record it.
    trials : sequence of PlannedTrial
        The trials.
    results : sequence of TrialResult
        Their results, in the same order.
    """
    return [
        trial_row(
            t,
            experiment=experiment,
            preset=morphology.name,
            metrics=r.metrics,
            mujoco_version=mujoco.__version__,
            model_hash=r.model_hash,
            t_end=float(r.series.t[-1]),
            at_rest=r.at_rest,
        )
        for t, r in zip(trials, results, strict=True)
    ]


class Runner(Protocol):
    """What :func:`run_sweep` needs from an executor."""

    def batch_size(self, n_pending: int) -> int:
        """Trials per batch for a sweep with ``n_pending`` trials to go.

        Parameters
        ----------
        n_pending : int
            Trials of the sweep not stored yet.
        """
        ...

    def __enter__(self) -> Runner: ...

    def __exit__(self, *exc: object) -> None: ...

    def run(
        self,
        morphology: SweepRobot | GroundedRobot,
        experiment: str,
        batches: Sequence[Sequence[PlannedTrial]],
        batch_function: BatchFunction = ...,
    ) -> Iterator[list[Row]]:
        """Yield the rows of each batch as it finishes (in any order).

        Parameters
        ----------
        morphology : Morphology or AssemblyRobot
            The robot the trials simulate.
        experiment : str
            The experiment's name, as the rows record it.
        batches : sequence of sequences of PlannedTrial
            The batches, each run in one batched rollout.
        batch_function : BatchFunction
            What runs a batch (default :func:`run_batch`).
        """
        ...


LOCAL_BATCH_MAX = 16
"""The most trials in one batch of the local runner on several workers: at about 25 ms a trial,
some 0.4 s, fifty times the cost of storing the batch (one part file)."""
LOCAL_BATCH_MIN = 2
"""The fewest trials in one batch of the local runner on several workers (the last ones)."""


@dataclass(frozen=True)
class LocalRunner:
    """Batches run on ``workers`` threads of this process (docs/experiments.md).

    One worker runs the batches one after another. Several workers each run whole batches,
    one at a time, each batch a one-thread batched rollout: MuJoCo releases the interpreter
    while it steps, so the Python work of one batch (planning, health checks, recording,
    analysis) overlaps the stepping of the others, and no thread waits for the slowest trial
    of a shared segment. Without a fixed ``batch``, the batches shrink towards the end of the
    sweep (:meth:`batches`), so that the workers finish together.

    Attributes
    ----------
    workers : int
        Threads, in [1, 256].
    batch : int or None
        Trials per batch; None: 8 for one worker, else :meth:`batches` chooses.
    """

    workers: int = 1  # -, threads
    batch: int | None = None  # -, trials per batch; None: chosen (see the class docstring)

    def __post_init__(self) -> None:
        check_positive_int("workers", self.workers, lo=1, hi=256)
        if self.batch is not None:
            check_positive_int("batch", self.batch, lo=1)

    def batch_size(self, n_pending: int) -> int:
        """``batch``, or 8 trials for one worker and at most :data:`LOCAL_BATCH_MAX` for
        several, :data:`TASKS_PER_THREAD` batches per worker at least when the trials allow:
        few enough to persist often, enough to keep every thread busy.

        Parameters
        ----------
        n_pending : int
            Trials of the sweep not stored yet.
        """
        if self.batch is not None:
            return self.batch
        if self.workers == 1:
            return 8
        return self._guided(n_pending)

    def _guided(self, n_left: int) -> int:
        per_thread = math.ceil(n_left / (TASKS_PER_THREAD * self.workers))
        return max(1, min(n_left, max(LOCAL_BATCH_MIN, min(LOCAL_BATCH_MAX, per_thread))))

    def batches(self, batches: Sequence[Sequence[PlannedTrial]]) -> list[list[PlannedTrial]]:
        """The batches that :meth:`run` runs: ``batches`` as they are for one worker or a fixed
        ``batch``; else their trials, in order, cut anew so that each batch holds about
        1 / :data:`TASKS_PER_THREAD` of a worker's share of the trials still to come,
        between :data:`LOCAL_BATCH_MIN` and :data:`LOCAL_BATCH_MAX`.

        Parameters
        ----------
        batches : sequence of sequences of PlannedTrial
            The batches of :func:`run_sweep`.
        """
        if self.workers == 1 or self.batch is not None:
            return [list(b) for b in batches]
        trials = [t for b in batches for t in b]
        out, i = [], 0
        while i < len(trials):
            size = self._guided(len(trials) - i)
            out.append(trials[i : i + size])
            i += size
        return out

    def __enter__(self) -> LocalRunner:
        return self

    def __exit__(self, *exc: object) -> None:
        return None

    def run(
        self,
        morphology: SweepRobot | GroundedRobot,
        experiment: str,
        batches: Sequence[Sequence[PlannedTrial]],
        batch_function: BatchFunction = run_batch,
    ) -> Iterator[list[Row]]:
        """Yield the rows of each batch of :meth:`batches` as it finishes: in turn for one
        worker, else in the order they finish.

        Parameters
        ----------
        morphology : Morphology or AssemblyRobot
            The robot the trials simulate.
        experiment : str
            The experiment's name, as the rows record it.
        batches : sequence of sequences of PlannedTrial
            The trials, in batches; each batch runs in one batched rollout on one thread.
        batch_function : BatchFunction
            What runs a batch (default :func:`run_batch`).
        """
        units = self.batches(batches)
        if self.workers == 1 or len(units) == 1:
            for b in units:
                yield batch_function(morphology, experiment, b, self.workers)
            return
        _compile_and_settle(morphology)
        pool = concurrent.futures.ThreadPoolExecutor(self.workers, thread_name_prefix="selfright")
        try:
            futures = [pool.submit(batch_function, morphology, experiment, b, 1) for b in units]
            for fut in concurrent.futures.as_completed(futures):
                yield fut.result()
        finally:
            pool.shutdown(wait=True, cancel_futures=True)


def _compile_and_settle(m: object) -> None:
    """Compile and settle ``m`` once in this thread (both are cached), so that the worker
    threads do not all do it at once."""
    from selfright.geometry.morphology import Morphology
    from selfright.sim.model import model_hash
    from selfright.sim.rollout import settle

    options = DEFAULT_OPTIONS
    if isinstance(m, GroundedRobot):
        options = options_on(m.ground)
        m = m.robot
    robot = sim_robot(m) if isinstance(m, SweepRobot) else m
    if isinstance(robot, Morphology | Robot):
        settle(robot, options)
        model_hash(robot, options)


_ADDRESS = re.compile(r"^tcp://(?P<host>\[[0-9A-Fa-f:.]+\]|[A-Za-z0-9_.-]+):(?P<port>\d{1,5})$")


def check_scheduler_address(address: object) -> str:
    """Return ``address`` if it has the form ``tcp://HOST:PORT`` (port in [1, 65535]).

    Parameters
    ----------
    address : object
        The scheduler address to check; anything else raises :class:`InputError`.
    """
    text = str(address)
    match = _ADDRESS.match(text) if isinstance(address, str) else None
    if match is None or not 1 <= int(match.group("port")) <= 65535:
        raise InputError(
            f"scheduler must be an address tcp://HOST:PORT with PORT in [1, 65535], got {text!r}"
        )
    return text


class WorkerLostError(RuntimeError):
    """A batch could not be computed on the Dask cluster: the workers that ran it died more
    often than the scheduler allows (``distributed.scheduler.allowed-failures``)."""


TASK_TRIALS_MAX = 32
"""The most trials in one Dask task. At about 25 ms a trial, a task of 32 lasts about 0.8 s,
some hundred times the scheduler's overhead per task (``benchmarks/bench_sweep.py``)."""
TASKS_PER_THREAD = 4
"""Tasks per worker thread, at least, when the trials allow: the tasks that end last then
leave the other threads idle for a small part of the sweep."""


@dataclass(frozen=True)
class DaskRunStats:
    """How one :meth:`DaskRunner.run` spent its time (for ``benchmarks/bench_sweep.py``).

    Attributes
    ----------
    n_tasks : int
        Tasks computed (the reruns of lost tasks not counted).
    threads : int
        Worker threads of the cluster.
    wall : float
        Time from the first submission to the last result (s).
    compute : float
        The tasks' own time in :func:`run_batch`, summed (s).
    worker_cpu : float or None
        CPU time of the worker processes so far (s); None for a run that stopped early.
    """

    n_tasks: int  # -
    threads: int  # -
    wall: float  # s
    compute: float  # s
    worker_cpu: float | None = None  # s

    @property
    def per_task_overhead(self) -> float:
        """Thread time per task that was not spent simulating (s): scheduling, transfers,
        the first task's imports and settling on each worker, and idle threads at the end."""
        return max(0.0, self.wall * self.threads - self.compute) / max(self.n_tasks, 1)


class DaskRunner:
    """Batches run as Dask tasks, one thread each (docs/experiments.md).

    Use it as a context manager: entering connects, and raises :class:`InputError` if no Dask
    scheduler answers within ``connect_timeout`` (whatever else listens there) or its workers
    run another MuJoCo release or other simulation code.

    Parameters
    ----------
    scheduler : str or None
        ``tcp://HOST:PORT`` of a running scheduler; give it or ``local_workers``.
    local_workers : int or None
        Start a LocalCluster of that many single-threaded worker processes (from a fork
        server where the platform has one), in [1, 256].
    batch : int or None
        Trials per task; None: :meth:`batch_size` chooses.
    connect_timeout : float
        How long to wait for the scheduler's answer (s), in (0, 60].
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
            None
            if local_workers is None
            else check_positive_int("dask_local", local_workers, lo=1, hi=256)
        )
        self.batch = None if batch is None else check_positive_int("batch", batch, lo=1)
        self.connect_timeout = check_range(
            "connect_timeout", connect_timeout, 0.0, 60.0, lo_open=True, unit="s"
        )
        self.stats: DaskRunStats | None = None
        self._client: Client | None = None
        self._cluster: LocalCluster | None = None
        self._settings = ExitStack()

    def __enter__(self) -> DaskRunner:
        if importlib.util.find_spec("distributed") is None:
            raise InputError("Dask sweeps need the 'dask' extra: pip install 'selfright[dask]'")
        try:
            if self.local_workers is not None:
                self._start_local_cluster(self.local_workers)
            else:
                self._connect(str(self.scheduler))
            self._check_workers()
        except BaseException:
            self.__exit__()
            raise
        return self

    def _start_local_cluster(self, n_workers: int) -> None:
        forked = _start_fork_server()  # first: it imports while this process goes on
        import logging

        import dask
        from distributed import Client, LocalCluster

        if forked:
            method = {"distributed.worker.multiprocessing-method": "forkserver"}
            self._settings.enter_context(dask.config.set(method))
        self._cluster = LocalCluster(
            n_workers=n_workers,
            threads_per_worker=1,
            processes=True,
            dashboard_address=None,
            # The scheduler serves HTTP even without a dashboard, by default on port 8787;
            # a free port spares a second cluster the warning that 8787 is taken.
            scheduler_kwargs={"dashboard_address": "127.0.0.1:0"},
            silence_logs=logging.ERROR,
        )
        self._client = Client(self._cluster)

    def _connect(self, address: str) -> None:
        from distributed import Client

        problem = probe_scheduler(address, self.connect_timeout)
        if problem is not None:
            raise InputError(
                f"scheduler {address} is unreachable: no Dask scheduler answered within "
                f"{self.connect_timeout:g} s" + (f" ({problem})" if problem else "")
            )
        try:
            self._client = Client(address, timeout=f"{self.connect_timeout}s")
        except (OSError, TimeoutError) as exc:
            raise InputError(
                f"scheduler {address} is unreachable: no Dask scheduler answered within "
                f"{self.connect_timeout:g} s ({type(exc).__name__})"
            ) from None

    def _check_workers(self) -> None:
        found = self._connected().run(_provenance)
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
        self._settings.close()

    def _connected(self) -> Client:
        if self._client is None:
            raise RuntimeError("DaskRunner is not connected; use it in a with block")
        return self._client

    @property
    def client(self) -> Client:
        """The connected :class:`distributed.Client`."""
        return self._connected()

    @property
    def threads(self) -> int:
        """Worker threads of the connected cluster (at least 1)."""
        workers = self._connected().scheduler_info(n_workers=-1)["workers"]
        return max(1, sum(int(w.get("nthreads", 1)) for w in workers.values()))

    def batch_size(self, n_pending: int) -> int:
        """``batch``, or :data:`TASKS_PER_THREAD` tasks per worker thread of at most
        :data:`TASK_TRIALS_MAX` trials each.

        Parameters
        ----------
        n_pending : int
            Trials of the sweep not stored yet.
        """
        if self.batch is not None:
            return self.batch
        per_task = math.ceil(n_pending / (TASKS_PER_THREAD * self.threads))
        return max(1, min(TASK_TRIALS_MAX, per_task))

    def run(
        self,
        morphology: SweepRobot | GroundedRobot,
        experiment: str,
        batches: Sequence[Sequence[PlannedTrial]],
        batch_function: BatchFunction = run_batch,
    ) -> Iterator[list[Row]]:
        """Submit every batch, the morphology inside each task, and yield their rows as they
        finish. Tasks lost with a worker are run again by the scheduler; a task whose workers
        died too often raises :class:`WorkerLostError`.

        Parameters
        ----------
        morphology : Morphology or AssemblyRobot
            The robot the trials simulate; each task carries it.
        experiment : str
            The experiment's name, as the rows record it.
        batches : sequence of sequences of PlannedTrial
            The batches, one task each.
        batch_function : BatchFunction
            What runs a batch on one thread (default :func:`run_batch`).
        """
        from distributed import KilledWorker, as_completed

        client = self._connected()
        threads, self.stats = self.threads, None
        futures = {
            client.submit(
                _run_task, batch_function, morphology, experiment, list(b), pure=False
            ): len(b)
            for b in batches
        }
        t0, compute, n_done = time.perf_counter(), 0.0, 0
        try:
            for fut in as_completed(list(futures)):
                try:
                    rows, seconds = fut.result()
                except KilledWorker:
                    raise WorkerLostError(
                        f"a task of {futures[fut]} trials was lost with its worker too "
                        "often; the finished trials are kept"
                    ) from None
                compute, n_done = compute + seconds, n_done + 1
                del futures[fut]
                fut.release()
                yield rows
            wall = time.perf_counter() - t0
            cpu = sum(client.run(time.process_time).values())
            self.stats = DaskRunStats(n_done, threads, wall, compute, cpu)
        finally:
            for fut in futures:
                fut.cancel()
            if self.stats is None or self.stats.n_tasks != n_done:
                self.stats = DaskRunStats(n_done, threads, time.perf_counter() - t0, compute)


def _start_fork_server() -> bool:
    """Start the fork server that a local cluster's workers are forked from; False where the
    platform has none.

    The server imports this module (and so MuJoCo, the simulation and the store) once, so that
    a worker starts, or restarts after it was killed, in a fraction of the time a fresh
    interpreter takes to import them, and without forking this multi-threaded process. It
    imports while this process goes on (importing Dask, starting the scheduler). A server
    already running is used as it is.
    """
    if "forkserver" not in multiprocessing.get_all_start_methods():
        return False
    from multiprocessing import forkserver

    multiprocessing.get_context("forkserver").set_forkserver_preload(["distributed", __name__])
    forkserver.ensure_running()
    return True


def _run_task(
    batch_function: BatchFunction,
    morphology: SweepRobot,
    experiment: str,
    trials: Sequence[PlannedTrial],
) -> tuple[list[Row], float]:
    """One Dask task: ``batch_function`` on one thread, and its duration (s)."""
    t0 = time.perf_counter()
    rows = batch_function(morphology, experiment, trials, 1)
    return rows, time.perf_counter() - t0


def probe_scheduler(address: str, timeout: float) -> str | None:
    """Ask ``address`` who it is; None if a Dask scheduler answered within ``timeout``.

    Otherwise the reason, in a few words: the error that ended the connection, the empty
    string if nothing answered in time (nothing listens, or a server of another kind accepts
    and stays silent), or that the answer was not a scheduler's. The wait is bounded whatever
    listens there, which the client's own connect timeout is not.

    Parameters
    ----------
    address : str
        ``tcp://HOST:PORT``.
    timeout : float
        The longest wait for the answer (s).
    """
    outcome: list[str | None] = [""]

    def ask() -> None:
        import asyncio

        try:
            reply = asyncio.run(asyncio.wait_for(_identity(address, timeout), timeout))
        except TimeoutError:
            outcome[0] = ""
        except Exception as exc:  # refused, reset, or bytes that are not Dask's protocol
            outcome[0] = type(exc).__name__
        else:
            is_scheduler = isinstance(reply, dict) and reply.get("type") == "Scheduler"
            outcome[0] = None if is_scheduler else "the server there is not a Dask scheduler"

    thread = threading.Thread(target=ask, name="selfright-probe-scheduler", daemon=True)
    thread.start()
    thread.join(timeout + 1.0)
    return "" if thread.is_alive() else outcome[0]


async def _identity(address: str, timeout: float) -> Any:
    from distributed.comm import connect

    comm = await connect(address, timeout=timeout)
    try:
        await comm.write({"op": "identity", "reply": True})
        return await comm.read()
    finally:
        comm.abort()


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
    """A finished sweep: its summary and table, and how much of it this run computed.

    Attributes
    ----------
    summary : SweepSummary
        The per-cell aggregates (``summary.json``).
    table : pyarrow.Table
        Every trial, sorted by (cell, trial) (``trials.parquet``).
    directory : Path
        The sweep folder.
    n_computed : int
        Trials simulated by this run.
    n_reused : int
        Trials found in the store and not computed again.
    wall_time : float
        Duration of this run (s).
    """

    summary: SweepSummary
    table: pa.Table
    directory: Path
    n_computed: int  # -
    n_reused: int  # -
    wall_time: float  # s


def run_sweep(
    config: ExperimentConfig,
    out: str | Path,
    runner: Runner | None = None,
    progress: bool = False,
) -> SweepResult:
    """Run (or resume) the sweep ``config`` into the folder ``out`` (docs/experiments.md).

    The folder is checked before anything is written, and, for a new folder, the runner is
    connected before the folder is created, so bad input (a file, a folder of another
    configuration, an unreachable scheduler) raises :class:`InputError` and leaves nothing
    behind. The folder's lock is held for the whole run: a second sweep into it raises
    :class:`InputError` and changes nothing. Damaged and foreign files are quarantined
    (:class:`~selfright.experiments.store.StoreRepairWarning`); trials already stored are
    skipped; each finished batch is persisted at once; once every trial is stored,
    ``trials.parquet`` and ``summary.json`` are written.

    Parameters
    ----------
    config : ExperimentConfig
        The experiment.
    out : str or Path
        The sweep folder.
    runner : Runner or None
        A :class:`LocalRunner` (default: one worker) or a :class:`DaskRunner`.
    progress : bool
        Draw a progress bar with the time left (on a terminal, not in CI).
    """
    t0 = time.perf_counter()
    runner = LocalRunner() if runner is None else runner
    store = ResultsStore.open(out, config)
    planned = store.planned
    with ExitStack() as stack:
        if store.directory.exists():
            stack.enter_context(store.lock())  # a second sweep stops here, before any work
            pending = _pending(store, planned)
            if pending:
                stack.enter_context(runner)
        else:
            stack.enter_context(runner)
            stack.enter_context(store.lock())
            pending = _pending(store, planned)
        store.create()
        n_done = _compute(store, runner, config, pending, progress) if pending else 0
        table = store.consolidate()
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


def _pending(store: ResultsStore, planned: Sequence[PlannedTrial]) -> list[PlannedTrial]:
    finished = store.finished_keys()
    return [t for t in planned if t.key not in finished]


def _compute(
    store: ResultsStore,
    runner: Runner,
    config: ExperimentConfig,
    pending: Sequence[PlannedTrial],
    progress: bool,
) -> int:
    """Run ``pending`` in batches and store each batch as it finishes; the trials computed."""
    size = runner.batch_size(len(pending))
    batches = [pending[i : i + size] for i in range(0, len(pending), size)]
    rows_iter = runner.run(batch_robot(config), config.experiment, batches)
    desc = f"sweep {config.experiment} {config.preset}"
    n_done = 0
    for rows in progress_bars.track(
        rows_iter, desc, total=len(pending), enabled=progress, unit="trials", weight=len
    ):
        _check_provenance(rows, store.document)
        store.append(rows)
        n_done += len(rows)
    return n_done
