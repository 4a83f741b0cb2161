"""The calibration's parameter search, a pluggable strategy (docs/calibration.md): a
:class:`SearchStrategy` takes the evaluation of parameters and the parameter set, and returns
every evaluated :class:`Candidate` with its evaluation. :class:`StagedSearch` is the staged
Sobol search: the starting point and a scrambled Sobol sample over the bounds, then Sobol
samples in shrinking boxes around the best candidate, until the budget of evaluations is spent
or a stage stalls.
"""

from __future__ import annotations

import math
from collections.abc import Callable, Iterator, Sequence
from dataclasses import dataclass
from typing import Generic, Protocol, TypeVar

import numpy as np
import numpy.typing as npt
from scipy.stats import qmc

from selfright import progress as progress_bars
from selfright.calibration.parameters import PRIOR_WEIGHT, START, ParameterSet, to_scaled
from selfright.errors import check_positive_int

DEFAULT_BUDGET = 192
"""Evaluations of a calibration at its default budget: one evaluation of the full protocol with
2 trials per cell takes about 1.5 to 2 s on 2 cores, so the calibration takes about 5 to 7
minutes."""
LOCAL_HALF_WIDTHS = (0.2, 0.1, 0.05)
"""Half-widths of the refinement boxes, in scaled units (fractions of each parameter's range)."""
GLOBAL_FRACTION = 1.0 / 3.0
"""Share of the budget for the global stage (the starting point included)."""

Array = npt.NDArray[np.float64]

# ---------------------------------------------------------------------------------------------
# The samples of the staged search


def global_samples(n: int, seed: int, start: npt.ArrayLike | None = None) -> Array:
    """The global stage's points in scaled units: the starting point, then the first ``n - 1``
    points of a scrambled Sobol sequence seeded by ``seed``.

    Parameters
    ----------
    n : int
        Points, >= 1.
    seed : int
        Seed of the Sobol scrambling, >= 0.
    start : array_like, shape (d,), optional
        The starting point in scaled units; default that of
        :data:`~selfright.calibration.parameters.PARAMETERS`.

    Returns
    -------
    ndarray, shape (n, d)
        In [0, 1].
    """
    n = check_positive_int("n", n, lo=1)
    seed = check_positive_int("seed", seed, lo=0)
    u0 = to_scaled(START) if start is None else np.asarray(start, dtype=float)
    d = u0.size
    pts = [u0[None]]
    if n > 1:
        sobol = qmc.Sobol(d, scramble=True, seed=np.random.default_rng([seed, 0]))
        pts.append(sobol.random_base2(max(0, math.ceil(math.log2(n - 1))))[: n - 1])
    return np.vstack(pts)


def local_samples(
    centre: npt.ArrayLike, half_width: float, *, n: int, seed: int, stage: int
) -> Array:
    """``n`` scrambled Sobol points in the box of ``half_width`` (scaled units) around
    ``centre``, the box shifted to lie inside [0, 1]^d (seeded by ``seed`` and ``stage``).

    Parameters
    ----------
    centre : array_like, shape (d,)
        Centre of the box (scaled units).
    half_width : float
        Half-width of the box (scaled units), at most 0.5.
    n : int
        Points, >= 1.
    seed, stage : int
        Seed of the Sobol scrambling, with the stage's number so that stages differ.

    Returns
    -------
    ndarray, shape (n, d)
    """
    n = check_positive_int("n", n, lo=1)
    c = np.asarray(centre, dtype=float)
    h = min(float(half_width), 0.5)
    lo = np.clip(c - h, 0.0, 1.0 - 2.0 * h)
    sobol = qmc.Sobol(c.size, scramble=True, seed=np.random.default_rng([seed, stage]))
    s = sobol.random_base2(math.ceil(math.log2(n)))[:n]
    return np.clip(lo + 2.0 * h * s, 0.0, 1.0)


def stage_sizes(budget: int) -> list[int]:
    """Evaluations of each stage for ``budget``: the global stage, then one per half-width of
    :data:`LOCAL_HALF_WIDTHS` (fewer stages for a small budget).

    Parameters
    ----------
    budget : int
        Evaluations in all, the starting point included, >= 1.
    """
    budget = check_positive_int("budget", budget, lo=1)
    n_global = max(1, math.ceil(budget * GLOBAL_FRACTION))
    rest = budget - n_global
    n_local = min(len(LOCAL_HALF_WIDTHS), rest)
    sizes = [n_global]
    for i in range(n_local):
        sizes.append(rest // n_local + (1 if i < rest % n_local else 0))
    return sizes


# ---------------------------------------------------------------------------------------------
# What every search strategy shares: candidates, their criterion and the trace


@dataclass(frozen=True)
class Candidate:
    """One evaluated candidate of the search.

    Attributes
    ----------
    stage : int
        The strategy's round: for :class:`StagedSearch` 0 for the global stage, 1, 2, ... for
        the refinement rounds.
    u : tuple of float
        Scaled parameters (-), in the parameter set's order.
    x : tuple of float
        The same parameters in SI.
    misfit : float
        J_obs (-).
    criterion : float
        J = J_obs + lambda * prior (-), which the search minimises.
    """

    stage: int  # -, the strategy's round
    u: tuple[float, ...]  # scaled parameters
    x: tuple[float, ...]  # SI parameters
    misfit: float  # J_obs
    criterion: float  # J = J_obs + lambda * prior


class Scored(Protocol):
    """An evaluation as the search sees it: its misfit."""

    @property
    def misfit(self) -> float: ...


E = TypeVar("E", bound=Scored)


def score(
    evaluate: Callable[[Array], E], parameters: ParameterSet, u: Array, stage: int
) -> tuple[Candidate, E]:
    """Evaluate the scaled point ``u`` and score it: the candidate, with its criterion
    J = J_obs + lambda * prior (docs/calibration.md), and its evaluation.

    Parameters
    ----------
    evaluate : callable
        The evaluation of parameters x (SI, ``parameters`` order); it has a ``misfit``.
    parameters : ParameterSet
        The parameters, their bounds and starting values.
    u : ndarray, shape (d,)
        The point in scaled units.
    stage : int
        The strategy's round that proposed it.
    """
    x = parameters.from_scaled(u)
    ev = evaluate(x)
    crit = ev.misfit + PRIOR_WEIGHT * parameters.prior(u)
    return Candidate(stage, tuple(map(float, u)), tuple(map(float, x)), ev.misfit, crit), ev


@dataclass(frozen=True)
class SearchTrace(Generic[E]):
    """What a search did: every candidate in the order evaluated, its evaluation, and why it
    stopped.

    Attributes
    ----------
    history : tuple of Candidate
        Every evaluated candidate; the first is the starting point.
    evaluations : tuple
        The evaluation of each candidate of ``history``; None where the strategy did not keep
        it (:class:`~selfright.calibration.cmaes_search.CmaesSearch` keeps the starting
        point's and the best one's), and the pipeline evaluates it again if it needs it.
    stopped : str
        Why the search stopped: ``"budget"`` or ``"stalled"`` for :class:`StagedSearch`.
    """

    history: tuple[Candidate, ...]
    evaluations: tuple[E | None, ...]
    stopped: str

    def best(self) -> int:
        """Index of the candidate of the lowest criterion (:func:`best_index`)."""
        return best_index(self.history)


def best_index(history: Sequence[Candidate]) -> int:
    """Index of the candidate of the lowest criterion, the first of equals.

    Parameters
    ----------
    history : sequence of Candidate
        The candidates, at least one.
    """
    return min(range(len(history)), key=lambda i: history[i].criterion)


@dataclass(frozen=True)
class ConvergenceCurve:
    """The convergence of a search (docs/calibration.md): each candidate's criterion in the
    order evaluated, and the best so far.

    Attributes
    ----------
    criterion : tuple of float
        J of each candidate (-), shape (n,).
    best_criterion : tuple of float
        The lowest J up to and including each candidate (-), shape (n,).
    best_misfit : tuple of float
        J_obs of that best candidate (-), shape (n,).
    stage : tuple of int
        The strategy's round of each candidate, shape (n,).
    """

    criterion: tuple[float, ...]
    best_criterion: tuple[float, ...]
    best_misfit: tuple[float, ...]
    stage: tuple[int, ...]

    def to_dict(self) -> dict[str, object]:
        """JSON-ready: the four series."""
        return {
            "criterion": list(self.criterion),
            "best_criterion": list(self.best_criterion),
            "best_misfit": list(self.best_misfit),
            "stage": list(self.stage),
        }


def convergence(history: Sequence[Candidate]) -> ConvergenceCurve:
    """The convergence curve of ``history``: the best criterion so far after each candidate.

    Parameters
    ----------
    history : sequence of Candidate
        The candidates in the order evaluated.
    """
    best: list[float] = []
    best_misfit: list[float] = []
    for h in history:
        if not best or h.criterion < best[-1]:
            best.append(h.criterion)
            best_misfit.append(h.misfit)
        else:
            best.append(best[-1])
            best_misfit.append(best_misfit[-1])
    return ConvergenceCurve(
        tuple(h.criterion for h in history),
        tuple(best),
        tuple(best_misfit),
        tuple(h.stage for h in history),
    )


class SearchStrategy(Protocol):
    """The seam of the calibration's search (docs/calibration.md): anything with a ``budget``,
    words for its ``method`` and its ``settings``, and a :meth:`search` that proposes points,
    scores each with :func:`score` and returns the :class:`SearchTrace`.
    :class:`StagedSearch` is one.
    """

    @property
    def budget(self) -> int:
        """Evaluations at most, the starting point included."""
        ...

    def method(self) -> str:
        """The search in words, for ``calibration.json``."""
        ...

    def settings(self) -> dict[str, object]:
        """The strategy's own settings, JSON-ready, for ``calibration.json``."""
        ...

    def search(
        self,
        evaluate: Callable[[Array], E],
        parameters: ParameterSet,
        *,
        seed: int,
        description: str,
        progress: bool = False,
    ) -> SearchTrace[E]:
        """Search ``parameters`` for the lowest criterion of ``evaluate``.

        Parameters
        ----------
        evaluate : callable
            The evaluation of parameters x (SI, ``parameters`` order); it has a ``misfit``.
        parameters : ParameterSet
            The parameters, their bounds and starting values.
        seed : int
            Seed of the strategy's samples.
        description : str
            The progress bar's label.
        progress : bool
            Draw a progress bar on a terminal.
        """
        ...


# ---------------------------------------------------------------------------------------------
# The staged Sobol search


@dataclass(frozen=True)
class StagedSearch:
    """The staged Sobol search (docs/calibration.md), a :class:`SearchStrategy`.

    Attributes
    ----------
    budget : int
        Evaluations at most, the starting point included (>= 1), split by :func:`stage_sizes`.
    stall : float or None
        Stop after a refinement stage, other than the last, that lowers the best criterion by
        less than this share of it; None: spend the whole budget.
    """

    budget: int
    stall: float | None = None

    def __post_init__(self) -> None:
        check_positive_int("budget", self.budget, lo=1)

    @property
    def sizes(self) -> tuple[int, ...]:
        """Evaluations of each stage (:func:`stage_sizes`)."""
        return tuple(stage_sizes(self.budget))

    def method(self) -> str:
        """The search in words, for ``calibration.json`` (the words of the files that earlier
        releases wrote)."""
        if self.stall is None:
            return (
                "starting point + scrambled Sobol design over the bounds, then scrambled Sobol "
                "designs in shrinking boxes around the best point"
            )
        return (
            "starting point + scrambled Sobol design over the bounds, then Sobol designs in "
            "shrinking boxes around the best point; stops when a stage lowers the best "
            f"criterion by less than {self.stall:g} of it"
        )

    def settings(self) -> dict[str, object]:
        """The stages' sizes and the refinement boxes' half-widths."""
        return {
            "stages": list(self.sizes),
            "local_half_widths": list(LOCAL_HALF_WIDTHS[: len(self.sizes) - 1]),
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
        """:func:`staged_search` with this budget and stall tolerance.

        Parameters
        ----------
        evaluate : callable
            The evaluation of parameters x (SI, ``parameters`` order); it has a ``misfit``.
        parameters : ParameterSet
            The parameters, their bounds and starting values.
        seed : int
            Seed of the samples.
        description : str
            The progress bar's label.
        progress : bool
            Draw a progress bar on a terminal.
        """
        return staged_search(
            evaluate,
            parameters,
            sizes=self.sizes,
            seed=seed,
            description=description,
            progress=progress,
            stall=self.stall,
        )


def staged_search(
    evaluate: Callable[[Array], E],
    parameters: ParameterSet,
    *,
    sizes: Sequence[int],
    seed: int,
    description: str,
    progress: bool = False,
    stall: float | None = None,
) -> SearchTrace[E]:
    """The staged Sobol search (docs/calibration.md): the starting point and a global Sobol
    sample, then a Sobol sample in a shrinking box around the best candidate so far for each
    further stage of ``sizes``.

    Parameters
    ----------
    evaluate : callable
        The evaluation of parameters x (SI, ``parameters`` order); it has a ``misfit``.
    parameters : ParameterSet
        The parameters, their bounds and starting values.
    sizes : sequence of int
        Evaluations of each stage (:func:`stage_sizes`).
    seed : int
        Seed of the samples.
    description : str
        The progress bar's label.
    progress : bool
        Draw a progress bar on a terminal.
    stall : float, optional
        Stop after a refinement stage, other than the last, that lowers the best criterion
        by less than this share of it; None: spend the whole budget.

    Returns
    -------
    SearchTrace
        ``stopped`` is ``"budget"`` or ``"stalled"``.
    """
    history: list[Candidate] = []
    evaluations: list[E] = []
    stopped = ["budget"]

    def points() -> Iterator[tuple[int, Array]]:
        for u in global_samples(sizes[0], seed, parameters.to_scaled(parameters.start)):
            yield 0, u
        before = min(d.criterion for d in history)
        for stage, (n, h) in enumerate(zip(sizes[1:], LOCAL_HALF_WIDTHS, strict=False), 1):
            best = min(history, key=lambda d: d.criterion)
            for u in local_samples(best.u, h, n=n, seed=seed, stage=stage):
                yield stage, u
            after = min(d.criterion for d in history)
            last = stage == len(sizes) - 1 or stage == len(LOCAL_HALF_WIDTHS)
            if stall is not None and not last and before - after < stall * abs(before):
                stopped[0] = "stalled"
                return
            before = after

    for stage, u in progress_bars.track(points(), description, total=sum(sizes), enabled=progress):
        candidate, ev = score(evaluate, parameters, u, stage)
        history.append(candidate)
        evaluations.append(ev)
    return SearchTrace(tuple(history), tuple(evaluations), stopped[0])


class OutOfTime(Exception):
    """A search's time budget is spent (raised by its run, caught by :func:`tracked_run`)."""


def tracked_run(
    run: Callable[[Iterator[int]], str], budget: int, description: str, progress: bool
) -> str:
    """How a budgeted search stopped: ``run`` given a progress bar's iterator over ``budget``
    points, ``"time"`` where it raised :class:`OutOfTime`; the bar is closed either way.

    Parameters
    ----------
    run : callable
        The search's loop; returns why it stopped (``"budget"``, ``"converged"``, ...).
    budget : int
        Points at most, the bar's total.
    description : str
        The bar's label.
    progress : bool
        Draw the bar on a terminal.
    """
    bar = progress_bars.track(
        range(budget), description, total=budget, enabled=progress, unit="points"
    )
    try:
        return run(iter(bar))
    except OutOfTime:
        return "time"
    finally:
        close = getattr(bar, "close", None)
        if close is not None:
            close()


# ---------------------------------------------------------------------------------------------
# Names of the previous release


def __getattr__(name: str) -> object:
    """The previous release's names of this module, with a :class:`DeprecationWarning`."""
    from selfright.calibration import renamed

    return renamed.forward(__name__, name)
