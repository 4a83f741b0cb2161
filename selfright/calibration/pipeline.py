"""The one calibration pipeline (docs/calibration.md): a :class:`CalibrationProblem` (the
observations over the protocols that it fits, and the robots they run on) and a
:class:`~selfright.calibration.search.SearchStrategy`; :func:`run_calibration` searches, takes
the best candidate, applies it, checks it on the protocols' own trials and returns the one
:class:`CalibrationResult`. The symmetric calibration
(:class:`~selfright.calibration.symmetric.SymmetricFit`) and the joint one
(:class:`~selfright.calibration.joint.JointFit`) are configurations of it.
"""

from __future__ import annotations

import time
from abc import ABC, abstractmethod
from collections.abc import Sequence
from dataclasses import dataclass, field
from typing import Generic, TypeVar

import mujoco
import numpy.typing as npt

from selfright import presets as preset_registry
from selfright.calibration.parameters import ParameterSet
from selfright.calibration.search import (
    Candidate,
    Scored,
    SearchStrategy,
    StagedSearch,
    best_index,
    convergence,
)
from selfright.experiments import protocols as experiments
from selfright.geometry.morphology import Morphology
from selfright.trials.spec import Variation

Ev = TypeVar("Ev", bound=Scored)


class CalibrationProblem(ABC, Generic[Ev]):
    """What a calibration fits (docs/calibration.md): its parameters, the evaluation of a
    parameter vector on the fit's trials (every protocol it runs, scored against their
    observations, of evaluation type ``Ev``), the check on the protocols' own trials, the
    fitted robots, and the calibration's documents.

    Attributes
    ----------
    base : Morphology
        The robot whose other fields are kept.
    parameters : ParameterSet
        The parameters fitted.
    """

    base: Morphology
    parameters: ParameterSet

    @abstractmethod
    def label(self) -> str:
        """The progress bar's label."""

    @abstractmethod
    def evaluate(self, x: npt.ArrayLike) -> Ev:
        """The evaluation of parameters ``x`` (SI, ``parameters`` order) on the fit's trials.

        Parameters
        ----------
        x : array_like, shape (d,)
            The parameters (SI).
        """

    @abstractmethod
    def check(self, x: npt.ArrayLike) -> Ev | None:
        """The evaluation of parameters ``x`` on the protocols' own trials (root seed 0); None
        where the calibration skips its check.

        Parameters
        ----------
        x : array_like, shape (d,)
            The parameters (SI).
        """

    def fitted(self, x: npt.ArrayLike) -> tuple[tuple[Morphology, ...], Variation]:
        """The robots of the protocols with parameters ``x`` applied (the calibrated one
        first), and their shared trial variation; by default the one robot, ``base`` with
        ``x`` applied.

        Parameters
        ----------
        x : array_like, shape (d,)
            The parameters (SI).
        """
        m, var = self.parameters.apply(x, self.base)
        return (m,), var

    @abstractmethod
    def document(self, result: CalibrationResult[Ev]) -> dict[str, object]:
        """The entries of ``calibration.json`` before its wall time and releases.

        Parameters
        ----------
        result : CalibrationResult
            The finished calibration of this problem.
        """

    @abstractmethod
    def presets(
        self, result: CalibrationResult[Ev], base: preset_registry.Preset | None
    ) -> tuple[preset_registry.Preset, ...]:
        """The fitted presets, one per robot of :meth:`fitted` (docs/presets.md).

        Parameters
        ----------
        result : CalibrationResult
            The finished calibration of this problem.
        base : Preset or None
            The preset or file calibrated, whose provenance the others keep.
        """


@dataclass(frozen=True)
class CalibrationResult(Generic[Ev]):
    """A finished calibration, of any problem and search strategy (docs/calibration.md).

    Attributes
    ----------
    problem : CalibrationProblem
        What was fitted.
    search : SearchStrategy
        How it was searched.
    morphologies : tuple of Morphology
        The fitted robots (:meth:`CalibrationProblem.fitted`), the calibrated one first.
    variation : Variation
        The fitted trial variation, shared.
    x : tuple of float
        The fitted parameters (SI), in the problem's parameter order.
    fit, start : Ev
        The evaluations of the best candidate and of the starting point.
    criterion : float
        J at the best candidate (-).
    check : Ev or None
        The fitted model on the protocols' own trials (root seed 0); None if skipped.
    history : tuple of Candidate
        Every evaluated candidate, in order.
    seed : int
        Seed of the search and of the fit's trials.
    stopped : str
        Why the search stopped.
    wall_time : float
        Time the calibration took (s).
    mujoco_version : str
        The MuJoCo release that ran it.
    """

    problem: CalibrationProblem[Ev]
    search: SearchStrategy
    morphologies: tuple[Morphology, ...]  # fitted
    variation: Variation  # fitted
    x: tuple[float, ...]  # fitted parameters (SI)
    fit: Ev  # the best candidate's evaluation
    start: Ev  # the starting point's evaluation
    criterion: float  # J at the best candidate
    check: Ev | None  # the fitted model on the protocols' own trials
    history: tuple[Candidate, ...]
    seed: int
    stopped: str
    wall_time: float  # s
    mujoco_version: str = field(default=mujoco.__version__)

    @property
    def morphology(self) -> Morphology:
        """The calibrated robot, fitted."""
        return self.morphologies[0]

    @property
    def parameters(self) -> ParameterSet:
        """The parameters fitted."""
        return self.problem.parameters

    @property
    def budget(self) -> int:
        """The search's budget of evaluations."""
        return self.search.budget

    def best_index(self) -> int:
        """Index in :attr:`history` of the best candidate."""
        return best_index(self.history)

    def to_dict(self) -> dict[str, object]:
        """The ``calibration.json`` document (SI values with their units; tables in degrees)."""
        extra = {} if isinstance(self.search, StagedSearch) else {"search": search_document(self)}
        return {
            **self.problem.document(self),
            **extra,
            "wall_time_s": self.wall_time,
            "mujoco_version": self.mujoco_version,
            "selfright_version": experiments._release(),
        }

    def to_presets(
        self, base: preset_registry.Preset | None = None
    ) -> tuple[preset_registry.Preset, ...]:
        """The fitted presets, one per fitted robot (docs/presets.md).

        Parameters
        ----------
        base : Preset, optional
            The preset or file calibrated, whose provenance the others keep.
        """
        return self.problem.presets(self, base)

    def to_preset(self, base: preset_registry.Preset | None = None) -> preset_registry.Preset:
        """The calibrated robot's fitted preset: the first of :meth:`to_presets`.

        Parameters
        ----------
        base : Preset, optional
            The preset or file calibrated.
        """
        return self.to_presets(base)[0]


def points_document(names: Sequence[str], history: Sequence[Candidate]) -> list[dict[str, object]]:
    """The ``points`` entry of ``calibration.json``: each candidate's stage, parameters (SI, by
    name), misfit and criterion.

    Parameters
    ----------
    names : sequence of str
        The parameters' names, in order.
    history : sequence of Candidate
        The candidates.
    """
    return [
        {
            "stage": h.stage,
            "x": dict(zip(names, h.x, strict=True)),
            "misfit": h.misfit,
            "criterion": h.criterion,
        }
        for h in history
    ]


def search_document(result: CalibrationResult[Ev]) -> dict[str, object]:
    """The ``search`` entry of ``calibration.json`` for a strategy other than the staged
    search (docs/calibration.md): its method and settings, the misfit at the fit and on the
    check (the other half of the seeds), the convergence curve, and the check's own document
    (its summaries).

    Parameters
    ----------
    result : CalibrationResult
        A finished calibration.
    """
    curve = convergence(result.history)
    return {
        "method": result.search.method(),
        "settings": result.search.settings(),
        "evaluations": len(result.history),
        "stopped": result.stopped,
        "seed": result.seed,
        "fit_misfit": result.fit.misfit,
        "check_misfit": None if result.check is None else result.check.misfit,
        "split": "fit: root seed 1 + seed, the fit's grids; check: root seed 0, the "
        "protocols' own grids and trial counts",
        "convergence": curve.to_dict(),
        "check": None if result.check is None else _document_of(result.check),
    }


def _document_of(evaluation: object) -> object:
    """An evaluation's own JSON document (its ``to_dict``), else its misfit alone."""
    to_dict = getattr(evaluation, "to_dict", None)
    return to_dict() if callable(to_dict) else {"misfit": getattr(evaluation, "misfit", None)}


def run_calibration(
    problem: CalibrationProblem[Ev],
    search: SearchStrategy,
    *,
    seed: int,
    progress: bool = False,
) -> CalibrationResult[Ev]:
    """The calibration pipeline (docs/calibration.md): search ``problem``'s parameters with
    ``search``, take the best candidate, apply it, check it, and return the result.

    Parameters
    ----------
    problem : CalibrationProblem
        What is fitted: the observations over the protocols, and the robots.
    search : SearchStrategy
        How the parameters are searched, e.g.
        :class:`~selfright.calibration.search.StagedSearch`.
    seed : int
        Seed of the search's samples.
    progress : bool
        Draw a progress bar on a terminal.
    """
    t0 = time.perf_counter()
    trace = search.search(
        problem.evaluate,
        problem.parameters,
        seed=seed,
        description=problem.label(),
        progress=progress,
    )
    best = trace.best()
    x = trace.history[best].x
    fit, start = trace.evaluations[best], trace.evaluations[0]
    # a strategy keeps only some evaluations (a resumed log holds misfits, not evaluations):
    # the objective is deterministic, so the others are evaluated again where needed
    fit = problem.evaluate(x) if fit is None else fit
    start = problem.evaluate(trace.history[0].x) if start is None else start
    morphologies, variation = problem.fitted(x)
    return CalibrationResult(
        problem=problem,
        search=search,
        morphologies=morphologies,
        variation=variation,
        x=x,
        fit=fit,
        start=start,
        criterion=trace.history[best].criterion,
        check=problem.check(x),
        history=trace.history,
        seed=seed,
        stopped=trace.stopped,
        wall_time=time.perf_counter() - t0,
    )
