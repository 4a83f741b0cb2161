"""One evaluation of a parameter set: the symmetric protocol run through the batched rollout,
aggregated, and scored against the physical robot's observations (docs/calibration.md)."""

from __future__ import annotations

import time
from collections.abc import Mapping, Sequence
from dataclasses import dataclass, replace

from selfright.calibration.motion import TrialMotion, trial_motion
from selfright.calibration.observations import (
    WEIGHTS,
    ObservationCheck,
    SymmetricTargets,
    observations,
    penalties,
)
from selfright.experiments import protocols as experiments
from selfright.experiments.protocols import SymmetricConfig
from selfright.experiments.runners import result_rows
from selfright.experiments.store import rows_to_table
from selfright.experiments.summary import SweepSummary, summarise
from selfright.geometry.morphology import Morphology
from selfright.sim.rollout import run_trials
from selfright.sim.trial import TrialResult
from selfright.trials.spec import Variation

FIT_ROOT_SEED = 1
"""The fit's trials use root seed ``FIT_ROOT_SEED + seed``, so that the protocol's own sweep
(root seed 0) is an independent check of the fitted model."""
FIT_TRIALS = 2
"""Trials per cell of each evaluation of the fit (2: the SD of t_right is defined)."""


@dataclass(frozen=True)
class Evaluation:
    """One run of the symmetric protocol for a parameter set, and its misfit.

    Attributes
    ----------
    summary : SweepSummary
        Per-cell aggregates of the run (P_right, mean times, SDs).
    motions : tuple of TrialMotion
        Each trial's postures and servo tracking, in the protocol's trial order.
    penalties : mapping of str to float
        Penalty p_k (-) of each key of
        :data:`~selfright.calibration.observations.WEIGHTS`.
    misfit : float
        J_obs, the weighted sum of the penalties (-).
    wall_time : float
        Time the evaluation took (s).
    targets : SymmetricTargets or None
        The observations' numbers; None: the study's.
    """

    summary: SweepSummary
    motions: tuple[TrialMotion, ...]
    penalties: Mapping[str, float]
    misfit: float  # J_obs
    wall_time: float  # s
    targets: SymmetricTargets | None = None

    def observations(self) -> list[ObservationCheck]:
        """:func:`~selfright.calibration.observations.observations` of this evaluation."""
        return observations(self.summary, self.motions, self.targets)

    def to_dict(self) -> dict[str, object]:
        """JSON-ready: the misfit, penalties, observation table and the per-cell summary."""
        return {
            "misfit": self.misfit,
            "penalties": dict(self.penalties),
            "observations": [c.to_dict() for c in self.observations()],
            "summary": self.summary.to_dict(),
            "wall_time_s": self.wall_time,
        }


def evaluate(
    m: Morphology,
    variation: Variation,
    *,
    trials_per_cell: int = FIT_TRIALS,
    root_seed: int = FIT_ROOT_SEED,
    theta_wing: Sequence[float] | None = None,
    omega_wing: Sequence[float] | None = None,
    n_threads: int = 1,
    weights: Mapping[str, float] = WEIGHTS,
    targets: SymmetricTargets | None = None,
) -> Evaluation:
    """Run the symmetric protocol for ``m`` and ``variation`` and score it (docs/calibration.md).

    The result depends only on the arguments, not on ``n_threads``.

    Parameters
    ----------
    m : Morphology
        The robot, with the parameter set applied.
    variation : Variation
        Trial-to-trial variation of the simulation.
    trials_per_cell : int
        Trials per cell of the grid, >= 1.
    root_seed : int
        Root seed of the trials' seeds.
    theta_wing, omega_wing : sequence of float, optional
        Grids of openings (rad) and speeds (rad/s); default the protocol's 7 x 5.
    n_threads : int
        Threads of the batched rollout.
    weights : mapping of str to float
        Weight w_k of each penalty in the misfit.
    targets : SymmetricTargets, optional
        The observations' numbers; default the study's robot-83g.
    """
    t0 = time.perf_counter()
    config = experiments.symmetric(
        m,
        trials_per_cell=trials_per_cell,
        root_seed=root_seed,
        theta_wing=theta_wing,
        omega_wing=omega_wing,
        variation=variation,
    )
    results = run_trials(m, [p.spec for p in config.trials()], n_threads=n_threads)
    scored = evaluate_results(config, results, weights=weights, targets=targets)
    return replace(scored, wall_time=time.perf_counter() - t0)


def evaluate_results(
    config: SymmetricConfig,
    results: Sequence[TrialResult],
    *,
    weights: Mapping[str, float] = WEIGHTS,
    targets: SymmetricTargets | None = None,
) -> Evaluation:
    """Score trials of the symmetric protocol ``config`` that are already simulated.

    :func:`evaluate` runs the trials and scores them here; a caller that has the same trials
    from elsewhere (the protocol's own sweep, in ``selfright reproduce``) scores them without
    running them again, with the same result (docs/calibration.md).

    Parameters
    ----------
    config : SymmetricConfig
        The protocol the trials ran (its morphology with the parameter set applied).
    results : sequence of TrialResult
        The results of ``config.trials()``, in that order.
    weights : mapping of str to float
        Weight w_k of each penalty in the misfit.
    targets : SymmetricTargets, optional
        The observations' numbers; default the study's robot-83g.
    """
    t0 = time.perf_counter()
    m = config.morphology
    if not isinstance(m, Morphology):
        raise TypeError(f"the calibration scores a parametric robot, not {type(m).__name__}")
    planned = config.trials()
    rows = result_rows(m, config.experiment, planned, results)
    summary = summarise(rows_to_table(rows), config)
    motions = tuple(trial_motion(r, m, p.cell.index) for p, r in zip(planned, results, strict=True))
    pen = penalties(summary, motions, targets)
    misfit = float(sum(w * pen[k] for k, w in weights.items()))
    return Evaluation(summary, motions, pen, misfit, time.perf_counter() - t0, targets)
