"""The symmetric calibration (``selfright calibrate``, docs/calibration.md): the pitch-then-roll
parameters fitted so that the robot's symmetric protocol meets the symmetric observations (the
study's, or a robot's own from an observation file), as a configuration of the calibration
pipeline (:mod:`~selfright.calibration.pipeline`); it writes ``calibration.json`` and a preset
file.
"""

from __future__ import annotations

from collections.abc import Mapping, Sequence
from dataclasses import dataclass

import numpy.typing as npt

from selfright import presets as preset_registry
from selfright.calibration.evaluation import FIT_ROOT_SEED, FIT_TRIALS, Evaluation, evaluate
from selfright.calibration.observations import WEIGHTS, SymmetricTargets
from selfright.calibration.parameters import (
    PITCH_THEN_ROLL,
    PRESET,
    PRIOR_WEIGHT,
    ParameterSet,
    fitted_document,
)
from selfright.calibration.pipeline import (
    CalibrationProblem,
    CalibrationResult,
    points_document,
    run_calibration,
)
from selfright.calibration.search import DEFAULT_BUDGET, SearchStrategy, StagedSearch
from selfright.errors import InputError, check_positive_int
from selfright.experiments import protocols as experiments
from selfright.geometry.morphology import Morphology
from selfright.units import DEG

QUICK: Mapping[str, object] = {
    "budget": 4,
    "trials_per_cell": 1,
    "theta_wing": (40.0 * DEG, 55.0 * DEG, 70.0 * DEG),
    "omega_wing": (25.0 * DEG, 125.0 * DEG),
    "check_trials": 1,
}
"""A reduced calibration for tests and CI (``selfright calibrate --quick``): 4 evaluations of a
3 x 2 grid with one trial per cell; it runs the whole pipeline but fits nothing meaningful."""


@dataclass(frozen=True)
class SymmetricFit(CalibrationProblem[Evaluation]):
    """The symmetric calibration's problem: the symmetric protocol on one grid, scored against
    the symmetric observations (docs/calibration.md).

    Attributes
    ----------
    base : Morphology
        The robot whose other fields are kept.
    trials_per_cell : int
        Trials per cell of each evaluation of the fit.
    root_seed : int
        Root seed of the fit's trials.
    theta_wing, omega_wing : tuple of float
        The grid (rad, rad/s).
    n_threads : int
        Rollout threads.
    targets : SymmetricTargets or None
        The observations' numbers; None: the study's robot-83g.
    check_trials : int or None
        Trials per cell of the check on the protocol's own trials (root seed 0); None skips it.
    parameters : ParameterSet
        The parameters fitted: the pitch-then-roll set.
    """

    base: Morphology
    trials_per_cell: int
    root_seed: int
    theta_wing: tuple[float, ...]  # rad
    omega_wing: tuple[float, ...]  # rad/s
    n_threads: int = 1
    targets: SymmetricTargets | None = None
    check_trials: int | None = None
    parameters: ParameterSet = PITCH_THEN_ROLL

    def label(self) -> str:
        """The progress bar's label."""
        return f"calibrate {self.base.name}"

    def evaluate(self, x: npt.ArrayLike) -> Evaluation:
        """The symmetric protocol of parameters ``x`` (SI) on the fit's trials.

        Parameters
        ----------
        x : array_like, shape (d,)
            The parameters (SI).
        """
        return self._evaluate(x, self.trials_per_cell, self.root_seed)

    def check(self, x: npt.ArrayLike) -> Evaluation | None:
        """The symmetric protocol of ``x`` on its own trials (root seed 0), on the same grid.

        Parameters
        ----------
        x : array_like, shape (d,)
            The parameters (SI).
        """
        return None if self.check_trials is None else self._evaluate(x, self.check_trials, 0)

    def _evaluate(self, x: npt.ArrayLike, trials_per_cell: int, root_seed: int) -> Evaluation:
        m, var = self.parameters.apply(x, self.base)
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

    def document(self, result: CalibrationResult[Evaluation]) -> dict[str, object]:
        """The entries of ``calibration.json`` before its wall time and releases.

        Parameters
        ----------
        result : CalibrationResult
            The finished calibration.
        """
        check, fit = result.check, result.fit
        return {
            "preset": result.morphology.name,
            "fitted": fitted_document(self.parameters.parameters, result.x),
            "objective": self._objective_doc(result),
            "observations": [c.to_dict() for c in (check or fit).observations()],
            "observations_of": (
                "check: the fitted model on the protocol's trials "
                f"({self.check_trials} per cell, root seed 0)"
                if check is not None
                else "fit: the best evaluation of the search"
            ),
            "fit_observations": [c.to_dict() for c in fit.observations()],
            "design": self._search_doc(result),
            "check": None
            if check is None
            else {
                "trials_per_cell": self.check_trials,
                "root_seed": 0,
                "summary": check.summary.to_dict(),
            },
            "fit_summary": fit.summary.to_dict(),
        }

    def _objective_doc(self, result: CalibrationResult[Evaluation]) -> dict[str, object]:
        check, fit, start = result.check, result.fit, result.start
        return {
            "formula": "J = sum_k w_k p_k + lambda * mean((u - u0)^2); see docs/calibration.md",
            "weights": dict(WEIGHTS),
            "prior_weight": PRIOR_WEIGHT,
            "criterion": result.criterion,
            "misfit": fit.misfit,
            "prior": result.criterion - fit.misfit,
            "penalties": dict(fit.penalties),
            "start_misfit": start.misfit,
            "start_penalties": dict(start.penalties),
            "check_misfit": None if check is None else check.misfit,
            "check_penalties": None if check is None else dict(check.penalties),
        }

    def _search_doc(self, result: CalibrationResult[Evaluation]) -> dict[str, object]:
        return {
            "method": result.search.method(),
            "budget": result.budget,
            **result.search.settings(),
            "seed": result.seed,
            "trials_per_cell": self.trials_per_cell,
            "root_seed": self.root_seed,
            "theta_wing_deg": [experiments.grid_deg(t) for t in self.theta_wing],
            "omega_wing_deg_s": [experiments.grid_deg(w) for w in self.omega_wing],
            "best_index": result.best_index(),
            "points": points_document([p.name for p in self.parameters.parameters], result.history),
        }

    def presets(
        self, result: CalibrationResult[Evaluation], base: preset_registry.Preset | None
    ) -> tuple[preset_registry.Preset, ...]:
        """The fitted preset (docs/presets.md): the fitted values with provenance ``fitted``,
        the others with that of ``base`` (default: the preset calibrated; none for another
        morphology), this MuJoCo release, and a note on the objective, the search and the
        budget.

        Parameters
        ----------
        result : CalibrationResult
            The finished calibration.
        base : Preset or None
            The preset or morphology file that was calibrated.
        """
        if base is None and result.morphology.name == PRESET:
            base = preset_registry.load(PRESET)
        provenance = {} if base is None else dict(base.provenance)
        var_provenance = {} if base is None else dict(base.variation_provenance)
        for p in self.parameters.parameters:
            if p.target == "variation":
                var_provenance[p.field] = "fitted"
            else:
                provenance["com_body" if p.field.startswith("com_body") else p.field] = "fitted"
        n_theta, n_omega = len(self.theta_wing), len(self.omega_wing)
        note = (
            f"Fitted by `selfright calibrate` to the physical robot's observations of the "
            f"symmetric protocol (docs/calibration.md): J = sum_k w_k p_k + {PRIOR_WEIGHT:g} * "
            f"mean((u - u0)^2), criterion {result.criterion:.6g} (misfit "
            f"{result.fit.misfit:.6g}, at the start {result.start.misfit:.6g}); the starting "
            f"point, a scrambled Sobol design and Sobol designs in shrinking boxes, budget "
            f"{result.budget} evaluations of {n_theta} x {n_omega} cells x "
            f"{self.trials_per_cell} trials (root seed {self.root_seed}), seed {result.seed}. "
            "The values marked study or assumed were held fixed."
        )
        preset = preset_registry.Preset(
            morphology=result.morphology,
            variation=result.variation,
            provenance=provenance,
            variation_provenance=var_provenance,
            mujoco_version=result.mujoco_version,
            note=note,
        )
        return (preset,)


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
    search: SearchStrategy | None = None,
) -> CalibrationResult[Evaluation]:
    """Fit :data:`~selfright.calibration.parameters.PARAMETERS` to the physical robot's
    symmetric observations (docs/calibration.md): :func:`run_calibration` of a
    :class:`SymmetricFit`.

    Parameters
    ----------
    base : Morphology
        The morphology whose other fields are kept (default: the ``robot-83g`` preset).
    budget : int
        Evaluations of the symmetric protocol, the starting point included (>= 1).
    seed : int
        Seeds the search and the fit's trials (root seed ``FIT_ROOT_SEED + seed``).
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
    search : SearchStrategy, optional
        How the parameters are searched; default a
        :class:`~selfright.calibration.search.StagedSearch` of ``budget``.

    Returns
    -------
    CalibrationResult
    """
    base = preset_registry.get(PRESET) if base is None else base
    _check_base(base)
    budget = check_positive_int("budget", budget, lo=1)
    seed = check_positive_int("seed", seed, lo=0)
    trials_per_cell = check_positive_int("trials_per_cell", trials_per_cell, lo=1)
    n_threads = check_positive_int("n_threads", n_threads, lo=1, hi=256)
    if check_trials is not None:
        check_trials = check_positive_int("check_trials", check_trials, lo=1)
    grid = experiments.symmetric(base, theta_wing=theta_wing, omega_wing=omega_wing)
    problem = SymmetricFit(
        base,
        trials_per_cell,
        FIT_ROOT_SEED + seed,
        grid.theta_wing,
        grid.omega_wing,
        n_threads=n_threads,
        targets=targets,
        check_trials=check_trials,
    )
    search = StagedSearch(budget) if search is None else search
    return run_calibration(problem, search, seed=seed, progress=progress)
