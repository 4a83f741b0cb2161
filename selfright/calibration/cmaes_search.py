"""A global search of the calibration (docs/calibration.md): CMA-ES (the ``cmaes`` package) in
the scaled unit box of a structure's fit ranges, a
:class:`~selfright.calibration.search.SearchStrategy` beside the staged Sobol search.

It starts at the parameters' starting point, or at a given point such as the base robot's own
values, with a step size of :data:`SIGMA0` (a fraction of each parameter's range), lets
``cmaes`` keep its samples inside the box, and minimises the criterion J of
:func:`~selfright.calibration.search.score`. It is deterministic under its seed, stops at its
budget of evaluations, at its time budget or when CMA-ES converges, and, given a log
(:mod:`~selfright.calibration.search_log`), resumes a killed search where it stopped.
"""

from __future__ import annotations

import time
from collections.abc import Callable, Mapping
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import numpy as np
import numpy.typing as npt

from selfright.calibration.parameters import ParameterSet
from selfright.calibration.search import (
    Candidate,
    E,
    OutOfTime,
    SearchTrace,
    score,
    tracked_run,
)
from selfright.calibration.search_log import SearchLog
from selfright.errors import InputError, check_positive_int, check_range

SIGMA0 = 0.2
"""CMA-ES's initial step size, in scaled units (a fifth of each parameter's range)."""

Array = npt.NDArray[np.float64]


def cmaes_package() -> Any:
    """The ``cmaes`` package, or a one-line :class:`InputError` that names its extra."""
    try:
        import cmaes
    except ImportError:
        raise InputError(
            "the CMA-ES search needs the 'search' extra: pip install 'selfright[search]'"
        ) from None
    return cmaes


def default_population(d: int) -> int:
    """CMA-ES's default population for ``d`` parameters: 4 + floor(3 ln d).

    Parameters
    ----------
    d : int
        Parameters searched, >= 1.
    """
    return 4 + int(np.floor(3.0 * np.log(check_positive_int("d", d, lo=1))))


@dataclass(frozen=True)
class CmaesSearch:
    """CMA-ES over the scaled unit box (docs/calibration.md), a
    :class:`~selfright.calibration.search.SearchStrategy`.

    Attributes
    ----------
    budget : int
        Evaluations at most, the starting point included (>= 1).
    population_size : int or None
        Candidates per generation (>= 4: CMA-ES recombines the better half, at least 2); None: :func:`default_population`.
    sigma : float
        Initial step size in scaled units, in (0, 1].
    start : tuple of float or None
        Where the search starts (SI, the parameter set's order), clipped into the fit ranges;
        None: the set's starting values. The criterion's prior stays centred on the set's
        starting values either way (docs/calibration.md).
    time_budget : float or None
        Start no evaluation after this much time (s) has passed (the starting point is always
        evaluated); None: no limit.
    log : Path or None
        The search's log (:mod:`~selfright.calibration.search_log`): each evaluation is
        appended, and the candidates it already holds are read back, not evaluated again.
    context : mapping
        JSON-ready: what the objective is (the problem's robot, grids, seeds), kept in the
        log's header so that a log of another problem is refused.
    """

    budget: int
    population_size: int | None = None
    sigma: float = SIGMA0
    start: tuple[float, ...] | None = None  # SI, the parameter set's order
    time_budget: float | None = None  # s
    log: Path | None = None
    context: Mapping[str, object] = field(default_factory=dict)

    def __post_init__(self) -> None:
        check_positive_int("budget", self.budget, lo=1)
        if self.population_size is not None:
            check_positive_int("population_size", self.population_size, lo=4)
        check_range("sigma", self.sigma, 0.0, 1.0, lo_open=True)
        if self.start is not None:
            values = tuple(float(v) for v in self.start)
            if not values or not all(np.isfinite(values)):
                raise InputError("start must be one or more finite values (SI)")
            object.__setattr__(self, "start", values)
        if self.time_budget is not None:
            check_range("time_budget", self.time_budget, 0.0, None, lo_open=True, unit="s")

    def method(self) -> str:
        """The search in words, for ``calibration.json``."""
        origin = "the starting point" if self.start is None else "the given start"
        return (
            f"CMA-ES in the unit box of the fit ranges, from {origin}; stops at the "
            "budget, the time budget or convergence"
        )

    def settings(self) -> dict[str, object]:
        """Population, step size, budgets and the ``cmaes`` release, JSON-ready."""
        return {
            "population_size": self.population_size,
            "sigma0": self.sigma,
            **({} if self.start is None else {"start": list(self.start)}),
            "budget": self.budget,
            "time_budget_s": self.time_budget,
            "cmaes_version": cmaes_package().__version__,
            "log": None if self.log is None else self.log.name,
        }

    def header(self, parameters: ParameterSet, seed: int) -> dict[str, object]:
        """The log's header: what must match for a log to be resumed.

        Parameters
        ----------
        parameters : ParameterSet
            The parameters searched.
        seed : int
            The search's seed.
        """
        d = len(parameters.parameters)
        return {
            "search": "cmaes",
            "seed": seed,
            "population_size": self.population_size or default_population(d),
            "sigma0": self.sigma,
            "structure": parameters.name,
            "parameters": [[p.name, p.lo, p.hi, p.start] for p in parameters.parameters],
            "context": dict(self.context),
            **({} if self.start is None else {"start": list(self.start)}),
        }

    def search(
        self,
        evaluate: Callable[[Array], E],
        parameters: ParameterSet,
        *,
        seed: int,
        description: str,
        progress: bool = False,
    ) -> SearchTrace[E]:
        """Search ``parameters`` with CMA-ES for the lowest criterion of ``evaluate``.

        Parameters
        ----------
        evaluate : callable
            The evaluation of parameters x (SI, ``parameters`` order); it has a ``misfit``.
        parameters : ParameterSet
            The parameters, their bounds and starting values.
        seed : int
            Seed of CMA-ES's samples, >= 0.
        description : str
            The progress bar's label.
        progress : bool
            Draw a progress bar on a terminal.

        Returns
        -------
        SearchTrace
            ``stopped`` is ``"budget"``, ``"time"`` or ``"converged"``. Only the starting
            point's and the best candidate's evaluations are kept; the others, and those read
            back from the log, are None.
        """
        seed = check_positive_int("seed", seed, lo=0)
        if self.start is not None and len(self.start) != len(parameters.parameters):
            raise InputError(
                f"start must have {len(parameters.parameters)} values, one per parameter of "
                f"{parameters.name}, got {len(self.start)}"
            )
        log = None if self.log is None else SearchLog.open(self.log, self.header(parameters, seed))
        run = _Run(self, evaluate, parameters, log, time.monotonic())
        stopped = tracked_run(
            lambda points: run.generations(seed, points), self.budget, description, progress
        )
        return SearchTrace(tuple(run.history), tuple(run.evaluations), stopped)


@dataclass
class _Run:
    """One run of :class:`CmaesSearch`: the candidates so far and their kept evaluations."""

    search: CmaesSearch
    evaluate: Callable[[Array], Any]
    parameters: ParameterSet
    log: SearchLog | None
    t0: float
    history: list[Candidate] = field(default_factory=list)
    evaluations: list[Any] = field(default_factory=list)
    best: int | None = None  # index of the lowest criterion so far, the first of equals

    def candidate(self, u: Array, stage: int) -> Candidate:
        """The candidate of ``u``: read back from the log, else evaluated (and logged)."""
        key = tuple(map(float, u))
        c = None if self.log is None else self.log.logged.get(key)
        ev = None
        if c is None:
            limit = self.search.time_budget
            if limit is not None and self.history and time.monotonic() - self.t0 >= limit:
                raise OutOfTime
            c, ev = score(self.evaluate, self.parameters, np.asarray(key), stage)
            if self.log is not None:
                self.log.append(c)
        best = self.best
        if best is None or c.criterion < self.history[best].criterion:
            if best is not None and best > 0:
                self.evaluations[best] = None  # a superseded best: not kept
            self.best = len(self.history)
        if self.history and self.best != len(self.history):
            ev = None  # neither the starting point nor the best so far: not kept
        self.history.append(c)
        self.evaluations.append(ev)
        return c

    def generations(self, seed: int, ticks: Any) -> str:
        """Ask, evaluate and tell until the budget is spent or CMA-ES converges."""
        cma = cmaes_package().CMA
        p = self.parameters
        d = len(p.parameters)
        u0 = np.clip(p.to_scaled(p.start if self.search.start is None else self.search.start), 0, 1)
        next(ticks, None)
        self.candidate(u0, 0)
        opt = cma(
            mean=u0,
            sigma=self.search.sigma,
            bounds=np.tile([0.0, 1.0], (d, 1)),
            seed=seed,
            population_size=self.search.population_size or default_population(d),
        )
        generation = 0
        while True:
            generation += 1
            told = []
            for _ in range(opt.population_size):
                if len(self.history) >= self.search.budget:
                    return "budget"
                next(ticks, None)
                u = opt.ask()
                told.append((u, self.candidate(u, generation).criterion))
            opt.tell(told)
            if opt.should_stop():
                return "converged"
