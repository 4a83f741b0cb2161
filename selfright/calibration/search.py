"""The designed search of the calibration: the starting point and a scrambled Sobol design over
the bounds, then Sobol designs in shrinking boxes around the best point, until the budget of
evaluations is spent; its result, ``calibration.json`` and the fitted preset
(docs/calibration.md)."""

from __future__ import annotations

import math
import time
from collections.abc import Callable, Iterator, Mapping, Sequence
from dataclasses import dataclass, field
from typing import Protocol, TypeVar

import mujoco
import numpy as np
import numpy.typing as npt
from scipy.stats import qmc

from selfright import presets as preset_registry
from selfright import progress as progress_bars
from selfright.calibration.evaluation import FIT_ROOT_SEED, FIT_TRIALS, Evaluation, evaluate
from selfright.calibration.observations import WEIGHTS, SymmetricTargets
from selfright.calibration.parameters import (
    PARAMETERS,
    PITCH_THEN_ROLL,
    PRESET,
    PRIOR_WEIGHT,
    START,
    ParameterSet,
    apply,
    fitted_document,
    to_scaled,
)
from selfright.errors import InputError, check_positive_int
from selfright.experiments import protocols as experiments
from selfright.experiments.protocols import DEG
from selfright.geometry.morphology import Morphology
from selfright.trials.spec import Variation

DEFAULT_BUDGET = 192
"""Evaluations of a calibration at its default budget: one evaluation of the full protocol with
2 trials per cell takes about 1.5 to 2 s on 2 cores, so the calibration takes about 5 to 7
minutes."""
LOCAL_HALF_WIDTHS = (0.2, 0.1, 0.05)
"""Half-widths of the refinement boxes, in scaled units (fractions of each parameter's range)."""
GLOBAL_FRACTION = 1.0 / 3.0
"""Share of the budget for the global design (the starting point included)."""
QUICK: Mapping[str, object] = {
    "budget": 4,
    "trials_per_cell": 1,
    "theta_wing": (40.0 * DEG, 55.0 * DEG, 70.0 * DEG),
    "omega_wing": (25.0 * DEG, 125.0 * DEG),
    "check_trials": 1,
}
"""A reduced calibration for tests and CI (``selfright calibrate --quick``): 4 evaluations of a
3 x 2 grid with one trial per cell; it runs the whole pipeline but fits nothing meaningful."""

Array = npt.NDArray[np.float64]

# ---------------------------------------------------------------------------------------------
# The designs


def global_design(n: int, seed: int, start: npt.ArrayLike | None = None) -> Array:
    """The global stage's points in scaled units: the starting point, then the first ``n - 1``
    points of a scrambled Sobol sequence seeded by ``seed``.

    Parameters
    ----------
    n : int
        Points, >= 1.
    seed : int
        Seed of the Sobol scrambling, >= 0.
    start : array_like, shape (d,), optional
        The starting point in scaled units; default that of :data:`PARAMETERS`.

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


def local_design(centre: npt.ArrayLike, half_width: float, n: int, seed: int, stage: int) -> Array:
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
    """Evaluations of each stage for ``budget``: the global design, then one per half-width of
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
# The result


@dataclass(frozen=True)
class DesignPoint:
    """One evaluated point of the search.

    Attributes
    ----------
    stage : int
        0 for the global design, 1, 2, ... for the refinement rounds.
    u : tuple of float
        Scaled parameters (-), in :data:`~selfright.calibration.parameters.PARAMETERS` order.
    x : tuple of float
        The same parameters in SI.
    misfit : float
        J_obs (-).
    criterion : float
        J = J_obs + lambda * prior (-), which the search minimises.
    """

    stage: int  # -, 0 global, 1.. refinement rounds
    u: tuple[float, ...]  # scaled parameters
    x: tuple[float, ...]  # SI parameters
    misfit: float  # J_obs
    criterion: float  # J = J_obs + lambda * prior


@dataclass(frozen=True)
class CalibrationResult:
    """A finished calibration (docs/calibration.md).

    Attributes
    ----------
    morphology : Morphology
        The fitted morphology.
    variation : Variation
        The fitted trial variation.
    x : tuple of float
        The fitted parameters (SI), in :data:`~selfright.calibration.parameters.PARAMETERS`
        order.
    fit, start : Evaluation
        The evaluations of the best point and of the starting point.
    criterion : float
        J at the best point (-).
    check : Evaluation or None
        The fitted model on the protocol's own trials (root seed 0); None if skipped.
    history : tuple of DesignPoint
        Every evaluated point, in order.
    budget, seed, trials_per_cell : int
        The search's settings, as :func:`calibrate` took them.
    root_seed : int
        Root seed of the fit's trials, ``FIT_ROOT_SEED + seed``.
    check_trials : int or None
        Trials per cell of the check.
    theta_wing, omega_wing : tuple of float
        The grid (rad, rad/s).
    stages : tuple of int
        Evaluations of each stage (:func:`stage_sizes`).
    wall_time : float
        Time the calibration took (s).
    mujoco_version : str
        The MuJoCo release that ran it.
    """

    morphology: Morphology  # fitted
    variation: Variation  # fitted
    x: tuple[float, ...]  # fitted parameters (SI, PARAMETERS order)
    fit: Evaluation  # the best point's evaluation
    start: Evaluation  # the starting point's evaluation
    criterion: float  # J at the best point
    check: Evaluation | None  # the fitted model on the protocol's own trials
    history: tuple[DesignPoint, ...]
    budget: int
    seed: int
    trials_per_cell: int
    root_seed: int
    check_trials: int | None
    theta_wing: tuple[float, ...]  # rad
    omega_wing: tuple[float, ...]  # rad/s
    stages: tuple[int, ...]
    wall_time: float  # s
    mujoco_version: str = field(default=mujoco.__version__)

    def to_dict(self) -> dict[str, object]:
        """The ``calibration.json`` document (SI values with their units; tables in degrees)."""
        fitted = fitted_document(PARAMETERS, self.x)
        obs = (self.check or self.fit).observations()
        return {
            "preset": self.morphology.name,
            "fitted": fitted,
            "objective": self._objective_doc(),
            "observations": [c.to_dict() for c in obs],
            "observations_of": (
                "check: the fitted model on the protocol's trials "
                f"({self.check_trials} per cell, root seed 0)"
                if self.check is not None
                else "fit: the best evaluation of the search"
            ),
            "fit_observations": [c.to_dict() for c in self.fit.observations()],
            "design": self._design_doc(),
            "check": None
            if self.check is None
            else {
                "trials_per_cell": self.check_trials,
                "root_seed": 0,
                "summary": self.check.summary.to_dict(),
            },
            "fit_summary": self.fit.summary.to_dict(),
            "wall_time_s": self.wall_time,
            "mujoco_version": self.mujoco_version,
            "selfright_version": experiments._release(),
        }

    def _objective_doc(self) -> dict[str, object]:
        """The ``objective`` entry of :meth:`to_dict`."""
        return {
            "formula": "J = sum_k w_k p_k + lambda * mean((u - u0)^2); see docs/calibration.md",
            "weights": dict(WEIGHTS),
            "prior_weight": PRIOR_WEIGHT,
            "criterion": self.criterion,
            "misfit": self.fit.misfit,
            "prior": self.criterion - self.fit.misfit,
            "penalties": dict(self.fit.penalties),
            "start_misfit": self.start.misfit,
            "start_penalties": dict(self.start.penalties),
            "check_misfit": None if self.check is None else self.check.misfit,
            "check_penalties": None if self.check is None else dict(self.check.penalties),
        }

    def _design_doc(self) -> dict[str, object]:
        """The ``design`` entry of :meth:`to_dict`: the settings and every evaluated point."""
        best = min(range(len(self.history)), key=lambda i: self.history[i].criterion)
        return {
            "method": "starting point + scrambled Sobol design over the bounds, then "
            "scrambled Sobol designs in shrinking boxes around the best point",
            "budget": self.budget,
            "stages": list(self.stages),
            "local_half_widths": list(LOCAL_HALF_WIDTHS[: len(self.stages) - 1]),
            "seed": self.seed,
            "trials_per_cell": self.trials_per_cell,
            "root_seed": self.root_seed,
            "theta_wing_deg": [experiments.grid_deg(t) for t in self.theta_wing],
            "omega_wing_deg_s": [experiments.grid_deg(w) for w in self.omega_wing],
            "best_index": best,
            "points": [
                {
                    "stage": h.stage,
                    "x": dict(zip((p.name for p in PARAMETERS), h.x, strict=True)),
                    "misfit": h.misfit,
                    "criterion": h.criterion,
                }
                for h in self.history
            ],
        }

    def to_preset(self, base: preset_registry.Preset | None = None) -> preset_registry.Preset:
        """The fitted preset (docs/presets.md): the fitted values with provenance ``fitted``,
        the others with that of ``base`` (default: the preset calibrated; none for another
        morphology), this MuJoCo release, and a note on the objective, the design and the
        budget.

        Parameters
        ----------
        base : Preset, optional
            The preset or morphology file that was calibrated.
        """
        if base is None and self.morphology.name == PRESET:
            base = preset_registry.load(PRESET)
        provenance = {} if base is None else dict(base.provenance)
        var_provenance = {} if base is None else dict(base.variation_provenance)
        for p in PARAMETERS:
            if p.target == "variation":
                var_provenance[p.field] = "fitted"
            else:
                provenance["com_body" if p.field.startswith("com_body") else p.field] = "fitted"
        n_theta, n_omega = len(self.theta_wing), len(self.omega_wing)
        note = (
            f"Fitted by `selfright calibrate` to the physical robot's observations of the "
            f"symmetric protocol (docs/calibration.md): J = sum_k w_k p_k + {PRIOR_WEIGHT:g} * "
            f"mean((u - u0)^2), criterion {self.criterion:.6g} (misfit {self.fit.misfit:.6g}, "
            f"at the start {self.start.misfit:.6g}); the starting point, a scrambled Sobol "
            f"design and Sobol designs in shrinking boxes, budget {self.budget} evaluations of "
            f"{n_theta} x {n_omega} cells x {self.trials_per_cell} trials (root seed "
            f"{self.root_seed}), seed {self.seed}. The values marked study or assumed were "
            "held fixed."
        )
        return preset_registry.Preset(
            morphology=self.morphology,
            variation=self.variation,
            provenance=provenance,
            variation_provenance=var_provenance,
            mujoco_version=self.mujoco_version,
            note=note,
        )


# ---------------------------------------------------------------------------------------------
# The search


@dataclass(frozen=True)
class _FitSettings:
    """What every evaluation of one calibration shares: all but the parameters."""

    base: Morphology
    trials_per_cell: int
    root_seed: int
    theta_wing: tuple[float, ...]  # rad
    omega_wing: tuple[float, ...]  # rad/s
    n_threads: int
    targets: SymmetricTargets | None = None

    def search(
        self, sizes: Sequence[int], seed: int, progress: bool
    ) -> tuple[list[DesignPoint], list[Evaluation]]:
        """:func:`designed_search` of this calibration, on the fit's trials."""
        history, evaluations, _ = designed_search(
            lambda x: self.evaluate(x, self.trials_per_cell, self.root_seed),
            PITCH_THEN_ROLL,
            sizes,
            seed,
            f"calibrate {self.base.name}",
            progress,
        )
        return history, evaluations

    def evaluate(self, x: npt.ArrayLike, trials_per_cell: int, root_seed: int) -> Evaluation:
        """:func:`evaluate` of parameters ``x`` (SI) on this calibration's grid."""
        m, var = apply(x, self.base)
        return evaluate(
            m,
            var,
            trials_per_cell=trials_per_cell,
            root_seed=root_seed,
            theta_wing=self.theta_wing,
            omega_wing=self.omega_wing,
            n_threads=self.n_threads,
            targets=self.targets,
        )


class _Scored(Protocol):
    """An evaluation as the search sees it: its misfit."""

    @property
    def misfit(self) -> float: ...


E = TypeVar("E", bound=_Scored)


def designed_search(
    evaluate: Callable[[Array], E],
    parameters: ParameterSet,
    sizes: Sequence[int],
    seed: int,
    description: str,
    progress: bool = False,
    stall: float | None = None,
) -> tuple[list[DesignPoint], list[E], str]:
    """The designed search (docs/calibration.md): the starting point and a global Sobol design,
    then a Sobol design in a shrinking box around the best point so far for each further stage
    of ``sizes``.

    Parameters
    ----------
    evaluate : callable
        The evaluation of parameters x (SI, ``parameters`` order); it has a ``misfit``.
    parameters : ParameterSet
        The parameters, their bounds and starting values.
    sizes : sequence of int
        Evaluations of each stage (:func:`stage_sizes`).
    seed : int
        Seed of the designs.
    description : str
        The progress bar's label.
    progress : bool
        Draw a progress bar on a terminal.
    stall : float, optional
        Stop after a refinement stage, other than the last, that lowers the best criterion
        by less than this share of it; None: spend the whole budget.

    Returns
    -------
    history : list of DesignPoint
    evaluations : list
        The evaluation of each point of ``history``.
    stopped : {"budget", "stalled"}
    """
    history: list[DesignPoint] = []
    evaluations: list[E] = []
    stopped = ["budget"]

    def points() -> Iterator[tuple[int, Array]]:
        for u in global_design(sizes[0], seed, parameters.to_scaled(parameters.start)):
            yield 0, u
        before = min(d.criterion for d in history)
        for stage, (n, h) in enumerate(zip(sizes[1:], LOCAL_HALF_WIDTHS, strict=False), 1):
            best = min(history, key=lambda d: d.criterion)
            for u in local_design(best.u, h, n, seed, stage):
                yield stage, u
            after = min(d.criterion for d in history)
            last = stage == len(sizes) - 1 or stage == len(LOCAL_HALF_WIDTHS)
            if stall is not None and not last and before - after < stall * abs(before):
                stopped[0] = "stalled"
                return
            before = after

    for stage, u in progress_bars.track(points(), description, total=sum(sizes), enabled=progress):
        x = parameters.from_scaled(u)
        ev = evaluate(x)
        crit = ev.misfit + PRIOR_WEIGHT * parameters.prior(u)
        history.append(
            DesignPoint(stage, tuple(map(float, u)), tuple(map(float, x)), ev.misfit, crit)
        )
        evaluations.append(ev)
    return history, evaluations, stopped[0]


def _check_base(base: object) -> None:
    """Refuse a base that is not a morphology, or one with an oblique wing joint."""
    if not isinstance(base, Morphology):
        raise InputError("base must be a selfright Morphology")
    if base.wing_axis is not None:
        raise InputError(
            "the symmetric calibration fits the pitch-then-roll wing joint; a morphology with "
            "wing_axis is fitted by the joint calibration (selfright calibrate --joint)"
        )


def calibrate(
    base: Morphology | None = None,
    *,
    budget: int = DEFAULT_BUDGET,
    seed: int = 0,
    trials_per_cell: int = FIT_TRIALS,
    theta_wing: Sequence[float] | None = None,
    omega_wing: Sequence[float] | None = None,
    check_trials: int | None = experiments.SYMMETRIC_TRIALS[PRESET],
    n_threads: int = 1,
    progress: bool = False,
    targets: SymmetricTargets | None = None,
) -> CalibrationResult:
    """Fit :data:`~selfright.calibration.parameters.PARAMETERS` to the physical robot's
    observations (docs/calibration.md).

    Parameters
    ----------
    base : Morphology
        The morphology whose other fields are kept (default: the ``robot-83g`` preset).
    budget : int
        Evaluations of the symmetric protocol, the starting point included (>= 1).
    seed : int
        Seeds the designs and the fit's trials (root seed ``FIT_ROOT_SEED + seed``).
    trials_per_cell : int
        Trials per cell of each evaluation.
    theta_wing, omega_wing : sequence of float
        The grid (rad, rad/s); default the protocol's.
    check_trials : int or None
        After the fit, run the fitted model on the protocol's own trials (root seed 0) with
        this many trials per cell, on the same grid; None skips it.
    n_threads : int
        Rollout threads.
    progress : bool
        Draw a progress bar on a terminal.
    targets : SymmetricTargets, optional
        The observations' numbers (docs/calibration.md); default the study's robot-83g.

    Returns
    -------
    CalibrationResult
    """
    t_start = time.perf_counter()
    base = preset_registry.get(PRESET) if base is None else base
    _check_base(base)
    budget = check_positive_int("budget", budget, lo=1)
    seed = check_positive_int("seed", seed, lo=0)
    trials_per_cell = check_positive_int("trials_per_cell", trials_per_cell, lo=1)
    n_threads = check_positive_int("n_threads", n_threads, lo=1, hi=256)
    if check_trials is not None:
        check_trials = check_positive_int("check_trials", check_trials, lo=1)
    grid = experiments.symmetric(base, theta_wing=theta_wing, omega_wing=omega_wing)
    root = FIT_ROOT_SEED + seed
    fit = _FitSettings(
        base, trials_per_cell, root, grid.theta_wing, grid.omega_wing, n_threads, targets
    )
    sizes = stage_sizes(budget)
    history, evaluations = fit.search(sizes, seed, progress)
    best = min(range(len(history)), key=lambda i: history[i].criterion)
    m_fit, var_fit = apply(history[best].x, base)
    check = None if check_trials is None else fit.evaluate(history[best].x, check_trials, 0)
    return CalibrationResult(
        morphology=m_fit,
        variation=var_fit,
        x=history[best].x,
        fit=evaluations[best],
        start=evaluations[0],
        criterion=history[best].criterion,
        check=check,
        history=tuple(history),
        budget=budget,
        seed=seed,
        trials_per_cell=trials_per_cell,
        root_seed=fit.root_seed,
        check_trials=check_trials,
        theta_wing=grid.theta_wing,
        omega_wing=grid.omega_wing,
        stages=tuple(sizes),
        wall_time=time.perf_counter() - t_start,
    )
