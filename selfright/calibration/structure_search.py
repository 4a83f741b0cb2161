"""The global search across wing-joint structures (docs/calibration.md): Optuna's TPE sampler
over a categorical choice among calibration problems (one per structure, each a base robot with
its own :class:`~selfright.calibration.parameters.ParameterSet`) and, for the structure chosen,
its parameters in their scaled unit box.

Each structure's starting point is evaluated first; then the sampler proposes the structure
and its point together, one trial at a time, and is told the criterion J of
:func:`~selfright.calibration.search.score` for that structure's problem. It is deterministic
under its seed, stops at its budget of evaluations or its time budget, and, given a log
(:mod:`~selfright.calibration.search_log`), resumes a killed search: the sampler is asked
again and told the logged criterion of each point it proposes, without evaluating it. The best
structure then goes through :func:`~selfright.calibration.pipeline.run_calibration` (best,
apply, check), so its result is the one every calibration returns, and
:func:`structure_robustness` gives its robustness table, logged into the same log under the
stage :data:`~selfright.calibration.robustness.ROBUSTNESS_STAGE`, which the search's replay
passes over.
"""

from __future__ import annotations

import time
import warnings
from collections.abc import Callable, Mapping, Sequence
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any, Generic

import numpy as np
import numpy.typing as npt

from selfright.calibration.parameters import ParameterSet, parameter_set
from selfright.calibration.pipeline import CalibrationProblem, CalibrationResult, run_calibration
from selfright.calibration.robustness import ROBUSTNESS_STAGE, RobustnessTable, robustness
from selfright.calibration.search import (
    Candidate,
    E,
    OutOfTime,
    SearchTrace,
    best_index,
    convergence,
    score,
    tracked_run,
)
from selfright.calibration.search_log import SearchLog
from selfright.errors import InputError, check_positive_int, check_range
from selfright.geometry.morphology import Morphology

STRUCTURE = "structure"
"""The name of the sampler's categorical parameter: the structure's label."""
STARTUP_TRIALS = 10
"""Trials that the TPE sampler draws at random before it models the good and bad ones (the
starting points, enqueued first, count among them)."""

Array = npt.NDArray[np.float64]


def optuna_package() -> Any:
    """The ``optuna`` package, or a one-line :class:`InputError` that names its extra."""
    try:
        import optuna
    except ImportError:
        raise InputError(
            "the search across structures needs the 'search' extra: pip install 'selfright[search]'"
        ) from None
    return optuna


def same_search_space(a: Morphology, b: Morphology) -> bool:
    """Whether robots ``a`` and ``b`` are one structure to the search: the same parameter set
    (:func:`~selfright.calibration.parameters.parameter_set`), and every field in which they
    differ, other than the name, is fitted, so that each point gives both the same robot.

    Parameters
    ----------
    a, b : Morphology
        Two base robots.
    """
    ps = parameter_set(a)
    if parameter_set(b) != ps:
        return False
    fitted_a, var_a = ps.apply(ps.start, a)
    fitted_b, var_b = ps.apply(ps.start, b.replace(name=a.name))
    return fitted_a == fitted_b and var_a == var_b


@dataclass(frozen=True)
class StructureTrace(Generic[E]):
    """What a search across structures did: every candidate in the order evaluated, its
    evaluation where kept, and why it stopped.

    Attributes
    ----------
    labels : tuple of str
        The structures' labels (their base robots' names), in the order given.
    history : tuple of Candidate
        Every evaluated candidate; its ``stage`` is the index of its structure in ``labels``.
    evaluations : tuple
        The evaluation of each candidate; kept (not None) for each structure's starting point
        and best candidate only.
    stopped : str
        ``"budget"`` or ``"time"``.
    """

    labels: tuple[str, ...]
    history: tuple[Candidate, ...]
    evaluations: tuple[E | None, ...]
    stopped: str

    def of(self, k: int) -> SearchTrace[E]:
        """Structure ``k``'s own trace: its candidates in order, its starting point first.

        Parameters
        ----------
        k : int
            The structure's index in :attr:`labels`.
        """
        index = [i for i, c in enumerate(self.history) if c.stage == k]
        return SearchTrace(
            tuple(self.history[i] for i in index),
            tuple(self.evaluations[i] for i in index),
            self.stopped,
        )

    def best_structure(self) -> int:
        """Index in :attr:`labels` of the structure of the lowest criterion overall."""
        return self.history[best_index(self.history)].stage


@dataclass(frozen=True)
class StructureSearch:
    """Optuna's TPE sampler across structures (docs/calibration.md).

    Attributes
    ----------
    budget : int
        Evaluations at most, all structures together, the starting points included (>= 1).
    time_budget : float or None
        Start no evaluation after this much time (s) has passed (the first is always
        evaluated); None: no limit.
    log : Path or None
        The search's log (:mod:`~selfright.calibration.search_log`): each evaluation is
        appended, and the sampler's proposals that it holds are read back, not evaluated.
    context : mapping
        JSON-ready: what the objective is (the robots, grids, seeds), kept in the log's header
        so that a log of another problem is refused.
    """

    budget: int
    time_budget: float | None = None  # s
    log: Path | None = None
    context: Mapping[str, object] = field(default_factory=dict)

    def __post_init__(self) -> None:
        check_positive_int("budget", self.budget, lo=1)
        if self.time_budget is not None:
            check_range("time_budget", self.time_budget, 0.0, None, lo_open=True, unit="s")

    def method(self) -> str:
        """The search in words, for ``calibration.json``."""
        return (
            "Optuna TPE (multivariate, grouped) across wing-joint structures, the structure a "
            "categorical choice and its parameters in the unit box of its fit ranges; every "
            "structure's starting point first; stops at the budget or the time budget"
        )

    def settings(self) -> dict[str, object]:
        """Budgets, the sampler and the ``optuna`` release, JSON-ready."""
        return {
            "sampler": "TPESampler(multivariate=True, group=True)",
            "n_startup_trials": STARTUP_TRIALS,
            "budget": self.budget,
            "time_budget_s": self.time_budget,
            "optuna_version": optuna_package().__version__,
            "log": None if self.log is None else self.log.name,
        }

    def header(
        self, structures: Sequence[tuple[str, ParameterSet]], seed: int
    ) -> dict[str, object]:
        """The log's header: what must match for a log to be resumed.

        Parameters
        ----------
        structures : sequence of (str, ParameterSet)
            Each structure's label and parameters, in order.
        seed : int
            The search's seed.
        """
        return {
            "search": "optuna-structures",
            "seed": seed,
            "n_startup_trials": STARTUP_TRIALS,
            "structures": [
                {
                    "label": label,
                    "parameter_set": ps.name,
                    "parameters": [[p.name, p.lo, p.hi, p.start] for p in ps.parameters],
                }
                for label, ps in structures
            ],
            "context": dict(self.context),
        }

    def search_structures(
        self,
        problems: Sequence[CalibrationProblem[E]],
        *,
        seed: int,
        progress: bool = False,
    ) -> StructureTrace[E]:
        """Search across ``problems`` (one per structure) for the lowest criterion.

        Parameters
        ----------
        problems : sequence of CalibrationProblem
            One per structure, each with its base robot (whose name labels it) and parameters;
            the names must differ.
        seed : int
            Seed of the sampler, >= 0.
        progress : bool
            Draw a progress bar on a terminal.
        """
        seed = check_positive_int("seed", seed, lo=0)
        labels = tuple(p.base.name for p in problems)
        if not labels or len(set(labels)) != len(labels):
            raise InputError("the structures must be one or more robots of distinct names")
        structures = [(p.base.name, p.parameters) for p in problems]
        log = None if self.log is None else SearchLog.open(self.log, self.header(structures, seed))
        run = _Run(self, problems, labels, log, time.monotonic())
        stopped = tracked_run(
            lambda points: run.trials(seed, points),
            self.budget,
            "search across structures",
            progress,
        )
        return StructureTrace(labels, tuple(run.history), tuple(run.evaluations), stopped)


def _name(label: str, parameter: str) -> str:
    """The sampler's name of a structure's parameter: each structure's space its own."""
    return f"{label}:{parameter}"


@dataclass
class _Run(Generic[E]):
    """One run of :class:`StructureSearch`: the candidates so far and their kept evaluations."""

    search: StructureSearch
    problems: Sequence[CalibrationProblem[E]]
    labels: tuple[str, ...]
    log: SearchLog | None
    t0: float
    history: list[Candidate] = field(default_factory=list)
    evaluations: list[E | None] = field(default_factory=list)
    best: dict[int, int] = field(default_factory=dict)  # structure -> index of its best
    first: dict[int, int] = field(default_factory=dict)  # structure -> index of its start
    logged: dict[tuple[int, tuple[float, ...]], Candidate] = field(default_factory=dict)

    def __post_init__(self) -> None:
        # structures of one parameter set share their starting point: key by structure too
        for c in [] if self.log is None else self.log.entries:
            if c.stage >= 0:  # not the robustness table's points (ROBUSTNESS_STAGE)
                self.logged[c.stage, c.u] = c

    def candidate(self, k: int, u: Array) -> Candidate:
        """Structure ``k``'s candidate at ``u``: read back from the log, else evaluated."""
        key = tuple(map(float, u))
        c = self.logged.get((k, key))
        ev = None
        if c is None:
            limit = self.search.time_budget
            if limit is not None and self.history and time.monotonic() - self.t0 >= limit:
                raise OutOfTime
            problem = self.problems[k]
            evaluate: Callable[[Array], E] = problem.evaluate
            c, ev = score(evaluate, problem.parameters, np.asarray(key), k)
            if self.log is not None:
                self.log.append(c)
            self.logged[k, key] = c
        i = len(self.history)
        self.first.setdefault(k, i)
        best = self.best.get(k)
        if best is None or c.criterion < self.history[best].criterion:
            if best is not None and best != self.first[k]:
                self.evaluations[best] = None  # a superseded best: not kept
            self.best[k] = i
        elif i != self.first[k]:
            ev = None  # neither the structure's start nor its best: not kept
        self.history.append(c)
        self.evaluations.append(ev)
        return c

    def trials(self, seed: int, ticks: Any) -> str:
        """Ask the sampler, evaluate and tell it, one trial at a time, until the budget."""
        optuna = optuna_package()
        optuna.logging.set_verbosity(optuna.logging.WARNING)
        with warnings.catch_warnings():
            warnings.simplefilter("ignore", optuna.exceptions.ExperimentalWarning)
            sampler = optuna.samplers.TPESampler(
                seed=seed, multivariate=True, group=True, n_startup_trials=STARTUP_TRIALS
            )
        study = optuna.create_study(direction="minimize", sampler=sampler)
        for label, problem in zip(self.labels, self.problems, strict=True):
            ps = problem.parameters
            u0 = np.clip(ps.to_scaled(ps.start), 0.0, 1.0)
            params = {
                _name(label, p.name): float(v) for p, v in zip(ps.parameters, u0, strict=True)
            }
            study.enqueue_trial({STRUCTURE: label, **params})
        while len(self.history) < self.search.budget:
            next(ticks, None)
            trial = study.ask()
            label = trial.suggest_categorical(STRUCTURE, self.labels)
            k = self.labels.index(label)
            ps = self.problems[k].parameters
            u = np.array(
                [trial.suggest_float(_name(label, p.name), 0.0, 1.0) for p in ps.parameters]
            )
            study.tell(trial, self.candidate(k, u).criterion)
        return "budget"


# ---------------------------------------------------------------------------------------------
# The best structure through the pipeline


@dataclass(frozen=True)
class _Found:
    """A :class:`~selfright.calibration.search.SearchStrategy` that returns one structure's
    share of a finished search across structures, for the pipeline to take its best, apply it
    and check it; its words and budget are the search's."""

    across: StructureSearch
    trace: SearchTrace[Any]

    @property
    def budget(self) -> int:
        """The search's budget of evaluations, all structures together."""
        return self.across.budget

    def method(self) -> str:
        """The search in words."""
        return self.across.method()

    def settings(self) -> dict[str, object]:
        """The search's settings."""
        return self.across.settings()

    def search(
        self,
        evaluate: Callable[[Array], E],
        parameters: ParameterSet,
        *,
        seed: int,
        description: str,
        progress: bool = False,
    ) -> SearchTrace[E]:
        """The structure's trace, as searched already (nothing is evaluated).

        Parameters
        ----------
        evaluate : callable
            Unused: the structure's evaluations are done.
        parameters : ParameterSet
            Unused.
        seed : int
            Unused.
        description : str
            Unused.
        progress : bool
            Unused.
        """
        return self.trace


@dataclass(frozen=True)
class StructureCalibration(Generic[E]):
    """A finished calibration across structures (docs/calibration.md): the best structure's
    result (checked on the other half of the seeds) and the whole search.

    Attributes
    ----------
    result : CalibrationResult
        The best structure's calibration, through
        :func:`~selfright.calibration.pipeline.run_calibration`.
    trace : StructureTrace
        Every structure's evaluations.
    problems : tuple of CalibrationProblem
        One per structure, in the order of ``trace.labels``.
    wall_time : float
        Time the search and the best structure's check took together (s).
    """

    result: CalibrationResult[E]
    trace: StructureTrace[E]
    problems: tuple[CalibrationProblem[E], ...]
    wall_time: float  # s

    @property
    def best(self) -> int:
        """Index of the best structure."""
        return self.trace.best_structure()

    def summary(self) -> list[dict[str, object]]:
        """Each structure's evaluations, its best criterion and misfit at the fit, and, for
        the best structure, its misfit on the check (None for the others), JSON-ready."""
        rows = []
        check = self.result.check
        for k, (label, problem) in enumerate(zip(self.trace.labels, self.problems, strict=True)):
            h = self.trace.of(k).history
            b = None if not h else h[best_index(h)]
            rows.append(
                {
                    "structure": label,
                    "parameter_set": problem.parameters.name,
                    "evaluations": len(h),
                    "best_criterion": None if b is None else b.criterion,
                    "best_misfit": None if b is None else b.misfit,
                    "start_misfit": None if not h else h[0].misfit,
                    "best": k == self.best,
                    "check_misfit": check.misfit if k == self.best and check else None,
                }
            )
        return rows

    def to_dict(self) -> dict[str, object]:
        """The ``calibration.json`` document: the best structure's, with the ``structures``
        entry (each structure's summary and the whole search's convergence, whose ``stage`` is
        the structure's index)."""
        return {
            **self.result.to_dict(),
            "wall_time_s": self.wall_time,
            "structures": {
                "labels": list(self.trace.labels),
                "best": self.trace.labels[self.best],
                "evaluations": len(self.trace.history),
                "stopped": self.trace.stopped,
                "summary": self.summary(),
                "convergence": convergence(self.trace.history).to_dict(),
            },
        }


def calibrate_structures(
    problems: Sequence[CalibrationProblem[E]],
    search: StructureSearch,
    *,
    seed: int,
    progress: bool = False,
) -> StructureCalibration[E]:
    """Search across ``problems`` (one per structure) with ``search``, then take the best
    structure through the pipeline: its best candidate applied and checked
    (docs/calibration.md).

    Parameters
    ----------
    problems : sequence of CalibrationProblem
        One per structure, of distinct base robots' names.
    search : StructureSearch
        The search, its budgets and log.
    seed : int
        Seed of the sampler (the problems carry their own fit seeds).
    progress : bool
        Draw a progress bar on a terminal.
    """
    t0 = time.perf_counter()
    trace = search.search_structures(problems, seed=seed, progress=progress)
    k = trace.best_structure()
    result = run_calibration(problems[k], _Found(search, trace.of(k)), seed=seed)
    return StructureCalibration(result, trace, tuple(problems), time.perf_counter() - t0)


# ---------------------------------------------------------------------------------------------
# The best structure's robustness table


@dataclass
class _StructurePoints:
    """The points of one structure in a search log, for
    :func:`~selfright.calibration.robustness.robustness` to read back and append to: the
    structure's own search points and its robustness points (labelled with the structure, so
    that those of another structure at the same scaled point are never taken for its own)."""

    log: SearchLog
    k: int  # the structure's index
    label: str
    logged: dict[tuple[float, ...], Candidate] = field(default_factory=dict)

    def __post_init__(self) -> None:
        for c, label in zip(self.log.entries, self.log.structures, strict=True):
            if c.stage == self.k or (c.stage == ROBUSTNESS_STAGE and label == self.label):
                self.logged[c.u] = c

    def append(self, candidate: Candidate) -> None:
        """Append ``candidate`` to the log, labelled with the structure.

        Parameters
        ----------
        candidate : Candidate
            A neighbouring point just evaluated.
        """
        self.log.append(candidate, structure=self.label)
        self.logged[candidate.u] = candidate


def structure_robustness(
    trace: StructureTrace[E],
    problems: Sequence[CalibrationProblem[E]],
    *,
    search: StructureSearch,
    seed: int,
    structure: int | None = None,
    progress: bool = False,
) -> RobustnessTable:
    """The best structure's robustness table (docs/calibration.md): the misfit one step either
    way of each of its fitted parameters around its best point, on its fit's trials
    (:func:`~selfright.calibration.robustness.robustness`). Given ``search``'s log, each point
    is read back from it where it holds it, else evaluated and appended with the stage
    :data:`~selfright.calibration.robustness.ROBUSTNESS_STAGE` and the structure's label, so
    that a rerun resumes them and the search's replay passes over them.

    Parameters
    ----------
    trace : StructureTrace
        The finished search across structures (:attr:`StructureCalibration.trace`).
    problems : sequence of CalibrationProblem
        Its problems, one per structure, in the order of ``trace.labels``.
    search : StructureSearch
        The search, whose log (if any) holds the points.
    seed : int
        The search's seed (it names the log's header).
    structure : int, optional
        The index of the structure whose table is made; default the best.
    progress : bool
        Draw a progress bar on a terminal.
    """
    k = trace.best_structure() if structure is None else structure
    problem = problems[k]
    points = None
    if search.log is not None:
        structures = [(p.base.name, p.parameters) for p in problems]
        log = SearchLog.open(search.log, search.header(structures, seed))
        points = _StructurePoints(log, k, trace.labels[k])
    own = trace.of(k).history
    best = own[best_index(own)]  # the pipeline's best, for the best structure
    evaluate: Callable[[Array], Any] = problem.evaluate
    return robustness(evaluate, problem.parameters, best, log=points, progress=progress)
