"""The report's steps on a pool of processes, each step timed, and the table of their times.

``selfright reproduce`` builds its sections in independent steps (docs/reproducing.md). Where
the platform forks (Linux), :func:`run_jobs` runs them on a pool of forked processes, the
longest first, so that two cores share the work; elsewhere, or with one worker, it runs them
in turn in this process. A job and the jobs that reuse its results run in the same process,
one after another (``after``). Each job's value comes back whole (pickled); what a job writes
into the report folder stays there. The times (:class:`StepTime`) are measured where each job
runs and reported apart from the results, which never depend on them.
"""

from __future__ import annotations

import concurrent.futures
import multiprocessing
import os
import sys
import time
from collections.abc import Callable, Iterator, Mapping, Sequence
from dataclasses import dataclass
from typing import Generic, TypeVar, cast

from selfright.progress import steps

T = TypeVar("T")

Job = Callable[[], T]
"""One step of work: computes and returns its value (which must pickle)."""


@dataclass(frozen=True)
class StepTime:
    """How long one step took.

    Attributes
    ----------
    name : str
        The step's name.
    wall : float
        Wall-clock time from its start to its end (s).
    cpu : float
        CPU time of the process that ran it over that span, all its threads (s).
    process : int
        Which process ran it: 0 for this one (steps run in turn), else 1, 2, ... for the
        pool's processes in the order they first report.
    """

    name: str
    wall: float  # s
    cpu: float  # s, every thread of the process that ran the step
    process: int  # -, 0: this process


@dataclass(frozen=True)
class Timed(Generic[T]):
    """A job's value and its time.

    Attributes
    ----------
    value : object
        What the job returned.
    time : StepTime
        Its time, ``process`` 0 until the pool's processes are numbered.
    pid : int
        The operating system's id of the process that ran it.
    """

    value: T
    time: StepTime
    pid: int  # the operating system's id of the process that ran it


def _timed(name: str, job: Job[T]) -> Timed[T]:
    t0, c0 = time.perf_counter(), time.process_time()
    value = job()
    step = StepTime(name, time.perf_counter() - t0, time.process_time() - c0, 0)
    return Timed(value, step, os.getpid())


def job_groups(
    names: Sequence[str], after: Mapping[str, str], cost: Callable[[str], float]
) -> list[list[str]]:
    """The jobs' names in groups that each run in one process, the costliest group first.

    A name that ``after`` maps to another name present joins that name's group (in the order
    of ``names``); every other name starts a group. Groups are ordered by the sum of their
    ``cost``, largest first (ties in the order of ``names``).

    Parameters
    ----------
    names : sequence of str
        The jobs, in the report's order.
    after : mapping of str to str
        Job -> the job whose results it reuses, which must run before it in the same process.
    cost : callable
        An estimate of each job's CPU time (s), for the order only.
    """
    home: dict[str, list[str]] = {}
    groups: list[list[str]] = []
    for name in names:
        anchor = after.get(name)
        if anchor is not None and anchor in home:
            group = home[anchor]
            group.append(name)
        else:
            group = [name]
            groups.append(group)
        home[name] = group
    return sorted(groups, key=lambda g: -sum(cost(n) for n in g))


def can_fork() -> bool:
    """Whether :func:`run_jobs` can use a pool: Linux, where processes fork cheaply and
    inherit every loaded module and the jobs themselves."""
    return sys.platform.startswith("linux") and "fork" in multiprocessing.get_all_start_methods()


_FORKED: list[list[tuple[str, Job[object]]]] = []
"""The groups of the pool's run, set before its processes fork so that they inherit them
(the jobs are closures, which would not pickle)."""


def _run_group(index: int) -> list[Timed[object]]:
    return [_timed(name, job) for name, job in _FORKED[index]]


def run_jobs(
    jobs: Sequence[tuple[str, Job[T]]],
    *,
    workers: int,
    after: Mapping[str, str] | None = None,
    cost: Callable[[str], float] = lambda name: 0.0,
    progress: bool = False,
) -> list[tuple[T, StepTime]]:
    """Run named jobs, on ``workers`` forked processes where :func:`can_fork`, else in turn.

    Parameters
    ----------
    jobs : sequence of (str, callable)
        Each job's name and what it runs (no arguments).
    workers : int
        Processes of the pool; 1 runs every job in turn in this process.
    after : mapping of str to str, optional
        Job -> the job whose results it reuses (:func:`job_groups`).
    cost : callable
        An estimate of each job's CPU time (s): the costliest groups start first.
    progress : bool
        Show a progress bar over the groups on a terminal.

    Returns
    -------
    list of (value, StepTime)
        In the order of ``jobs``.
    """
    names = [name for name, _ in jobs]
    by_name = dict(jobs)
    groups = job_groups(names, after or {}, cost)
    if workers <= 1 or len(groups) <= 1 or not can_fork():
        done = [_timed(name, by_name[name]) for name, _ in steps(jobs, "reproduce", progress)]
        return [(t.value, t.time) for t in done]
    timed = {t.time.name: t for t in _pooled(groups, by_name, workers, progress)}
    processes: dict[int, int] = {}
    out = []
    for name in names:
        t = timed[name]
        k = processes.setdefault(t.pid, len(processes) + 1)
        out.append((cast(T, t.value), StepTime(name, t.time.wall, t.time.cpu, k)))
    return out


def _pooled(
    groups: Sequence[Sequence[str]],
    by_name: Mapping[str, Job[object]],
    workers: int,
    progress: bool,
) -> Iterator[Timed[object]]:
    """Every job's :class:`Timed` value, each group run in one process of a forked pool."""
    _FORKED[:] = [[(name, by_name[name]) for name in g] for g in groups]
    context = multiprocessing.get_context("fork")
    try:
        with concurrent.futures.ProcessPoolExecutor(min(workers, len(groups)), context) as pool:
            futures = [pool.submit(_run_group, k) for k in range(len(groups))]
            labels = [(" + ".join(g), f) for g, f in zip(groups, futures, strict=True)]
            try:
                for _, future in steps(labels, "reproduce", progress):
                    yield from future.result()
            except BaseException:
                pool.shutdown(cancel_futures=True)  # no group starts after an error
                raise
    finally:
        _FORKED.clear()


def timing_table(times: Sequence[StepTime], wall: float, workers: int) -> str:
    """The Markdown table of the steps' times, then the whole run's wall and CPU time.

    Parameters
    ----------
    times : sequence of StepTime
        In the report's order.
    wall : float
        The whole run's wall-clock time (s) up to the writing of the report.
    workers : int
        The processes that shared the steps.
    """
    lines = [
        "| step | wall (s) | CPU (s) | process |",
        "|---|---|---|---|",
        *(f"| {t.name} | {t.wall:.1f} | {t.cpu:.1f} | {t.process} |" for t in times),
        "",
        f"The whole run took {wall:.1f} s of wall-clock time on {workers} "
        f"{'process' if workers == 1 else 'processes'} "
        f"({sum(t.cpu for t in times):.1f} s of CPU time in its steps{_load()}).",
    ]
    return "\n".join(lines)


def _load() -> str:
    """``, load average L at the end`` (the machine's 1-minute load), where the system gives it."""
    if not hasattr(os, "getloadavg"):
        return ""
    return f", load average {os.getloadavg()[0]:.2f} at the end"
