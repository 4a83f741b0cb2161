"""The joint calibration of a robot and its heavier twin (docs/calibration.md): one set of shared
parameters, fitted so that the lighter robot's symmetric protocol meets the symmetric
observations and the heavier one's asymmetric protocol (the same robot with mass added to its
body at the body's CoM) meets the asymmetric observations. Every evaluation runs through the
sweep runner (:mod:`selfright.experiments.runners`), so a calibration runs on a Dask cluster
as a sweep does.
"""

from __future__ import annotations

import math
import time
from collections.abc import Mapping, Sequence
from dataclasses import dataclass

import numpy as np
import numpy.typing as npt

from selfright import presets as preset_registry
from selfright.calibration.asymmetric import (
    ASYMMETRIC_WEIGHTS,
    AsymmetricEvidence,
    AsymmetricTargets,
    AsymmetricTrial,
    asymmetric_observations,
    asymmetric_penalties,
)
from selfright.calibration.evaluation import FIT_ROOT_SEED, FIT_TRIALS, Evaluation
from selfright.calibration.motion import TrialMotion, trial_motion
from selfright.calibration.observations import (
    WEIGHTS,
    ObservationCheck,
    SymmetricTargets,
    penalties,
)
from selfright.calibration.parameters import (
    PRIOR_WEIGHT,
    ParameterSet,
    fitted_document,
    parameter_set,
)
from selfright.calibration.pipeline import (
    CalibrationProblem,
    CalibrationResult,
    points_document,
    run_calibration,
)
from selfright.calibration.search import SearchStrategy, StagedSearch
from selfright.errors import InputError, check_positive_int, check_range
from selfright.experiments import protocols as experiments
from selfright.experiments.protocols import ExperimentConfig, PlannedTrial
from selfright.experiments.runners import LocalRunner, Row, Runner, result_rows
from selfright.experiments.store import rows_to_table
from selfright.experiments.summary import SweepSummary, summarise
from selfright.geometry.morphology import Morphology
from selfright.sim.rollout import run_trials
from selfright.trials.spec import Variation
from selfright.units import DEG

ADDED_MASS = 0.017
"""Mass added to the lighter robot's body at the body's CoM to make the heavier one (kg):
robot-100g is robot-83g with 17 g more (Li, Kessens, Fearing & Full 2017, sec. 3)."""
ASYMMETRIC_FIT_THETA = tuple(t * DEG for t in (25.0, 35.0, 45.0, 55.0, 65.0))
"""The openings of each wing in the fit's asymmetric grid (rad): every other opening of the
study's grid, with small (<= 45 deg) and large (> 50 deg) cells on and off the diagonal."""
ASYMMETRIC_FIT_TRIALS = 4
"""Trials per cell of the fit's asymmetric grid."""
JOINT_BUDGET = 128
"""Evaluations of a joint calibration at its default budget (each runs both protocols)."""
STALL_TOLERANCE = 0.01
"""A refinement stage that lowers the best criterion by less than this share stops the
search: it has stalled."""
JOINT_QUICK_BUDGET = 3
"""Evaluations of a quick joint calibration (``selfright calibrate --joint --quick``)."""

Array = npt.NDArray[np.float64]


def quick_grid() -> JointGrid:
    """The grids of a quick joint calibration, which runs the whole pipeline and fits nothing
    meaningful (``selfright calibrate --joint --quick``, tests): symmetric 40 and 60 deg at
    125 deg/s, asymmetric 25, 45 and 65 deg, one trial per cell."""
    return JointGrid(
        (40.0 * DEG, 60.0 * DEG), (125.0 * DEG,), 1, (25.0 * DEG, 45.0 * DEG, 65.0 * DEG), 1
    )


def heavier(m: Morphology, added_mass: float = ADDED_MASS, name: str | None = None) -> Morphology:
    """``m`` with ``added_mass`` added to its body at the body's CoM (the wings unchanged).

    Parameters
    ----------
    m : Morphology
        The lighter robot.
    added_mass : float
        Mass added (kg), in [0, 1].
    name : str, optional
        The heavier robot's name; default ``m.name`` with ``83g`` replaced by ``100g`` where it
        has it, else ``<name>-heavier``.
    """
    added_mass = check_range("added_mass", added_mass, 0.0, 1.0, unit="kg")
    if name is None:
        name = m.name.replace("83g", "100g") if "83g" in m.name else f"{m.name}-heavier"
    total = m.m_total + added_mass
    return m.replace(name=name, m_total=total, mu=m.mu * m.m_total / total)


def motion_batch(
    morphology: Morphology, experiment: str, trials: Sequence[PlannedTrial], n_threads: int = 1
) -> list[Row]:
    """Simulate ``trials`` in one batched rollout: each row of the results table with the
    trial's :class:`~selfright.calibration.motion.TrialMotion` under the key ``"motion"``
    (a :data:`~selfright.experiments.runners.BatchFunction`).

    Parameters
    ----------
    morphology : Morphology
        The robot.
    experiment : str
        The experiment's name, as the rows record it.
    trials : sequence of PlannedTrial
        The trials.
    n_threads : int
        Threads of the batched rollout, >= 1.
    """
    results = run_trials(morphology, [t.spec for t in trials], n_threads=n_threads)
    rows = result_rows(morphology, experiment, trials, results)
    for row, t, r in zip(rows, trials, results, strict=True):
        row["motion"] = trial_motion(r, morphology, t.cell.index)
    return rows


def run_protocol(
    config: ExperimentConfig, runner: Runner
) -> tuple[SweepSummary, list[Row], list[TrialMotion]]:
    """Run every trial of ``config`` through ``runner`` (nothing is stored): the summary, the
    rows in the protocol's trial order, and their motions.

    Parameters
    ----------
    config : ExperimentConfig
        The protocol.
    runner : Runner
        A :class:`~selfright.experiments.runners.LocalRunner` or a connected
        :class:`~selfright.experiments.runners.DaskRunner`.
    """
    planned = config.trials()
    size = runner.batch_size(len(planned))
    batches = [planned[i : i + size] for i in range(0, len(planned), size)]
    by_key: dict[str, Row] = {}
    for rows in runner.run(config.morphology, config.experiment, batches, motion_batch):
        for row in rows:
            by_key[str(row["trial_key"])] = row
    ordered = [by_key[p.key] for p in planned]
    motions = [r.pop("motion") for r in ordered]
    summary = summarise(rows_to_table(ordered), config)
    return summary, ordered, motions  # type: ignore[return-value]


@dataclass(frozen=True)
class JointEvaluation:
    """One evaluation of the joint calibration: the lighter robot's symmetric protocol and the
    heavier one's asymmetric protocol, and their misfit.

    Attributes
    ----------
    symmetric : Evaluation
        The symmetric protocol and its penalties (the symmetric observations).
    asymmetric : AsymmetricEvidence
        The asymmetric protocol as its observations see it.
    asymmetric_penalties : dict of str to float
        Penalty (-) of each key of
        :data:`~selfright.calibration.asymmetric.ASYMMETRIC_WEIGHTS`.
    misfit : float
        J_obs of both protocols: the weighted sum of every penalty (-).
    wall_time : float
        Time the evaluation took (s).
    """

    symmetric: Evaluation
    asymmetric: AsymmetricEvidence
    asymmetric_penalties: dict[str, float]
    misfit: float  # -
    wall_time: float  # s

    def observations(self) -> list[ObservationCheck]:
        """Every observation's row: the symmetric ones, then the asymmetric ones."""
        return [*self.symmetric.observations(), *asymmetric_observations(self.asymmetric)]

    def to_dict(self) -> dict[str, object]:
        """JSON-ready: the misfit, both protocols' penalties, the table and the summaries."""
        return {
            "misfit": self.misfit,
            "penalties": {**self.symmetric.penalties, **self.asymmetric_penalties},
            "observations": [c.to_dict() for c in self.observations()],
            "symmetric_summary": self.symmetric.summary.to_dict(),
            "asymmetric_summary": self.asymmetric.summary.to_dict(),
            "wall_time_s": self.wall_time,
        }


@dataclass(frozen=True)
class JointGrid:
    """The grids and trial counts of a joint evaluation.

    Attributes
    ----------
    theta_wing, omega_wing : tuple of float
        The symmetric grid (rad, rad/s).
    trials_per_cell : int
        Trials per cell of the symmetric grid.
    asymmetric_theta : tuple of float
        The openings of each wing in the asymmetric grid (rad).
    asymmetric_trials : int
        Trials per cell of the asymmetric grid.
    """

    theta_wing: tuple[float, ...] = experiments.SYMMETRIC_THETA_WING
    omega_wing: tuple[float, ...] = experiments.SYMMETRIC_OMEGA_WING
    trials_per_cell: int = FIT_TRIALS
    asymmetric_theta: tuple[float, ...] = ASYMMETRIC_FIT_THETA
    asymmetric_trials: int = ASYMMETRIC_FIT_TRIALS

    def n_trials(self) -> int:
        """Trials of one evaluation."""
        n_sym = len(self.theta_wing) * len(self.omega_wing) * self.trials_per_cell
        return n_sym + len(self.asymmetric_theta) ** 2 * self.asymmetric_trials


def evaluate_joint(
    m: Morphology,
    variation: Variation,
    *,
    grid: JointGrid | None = None,
    root_seed: int = FIT_ROOT_SEED,
    runner: Runner | None = None,
    added_mass: float = ADDED_MASS,
    targets: AsymmetricTargets | None = None,
    symmetric_targets: SymmetricTargets | None = None,
) -> JointEvaluation:
    """Run ``m``'s symmetric protocol and its heavier twin's asymmetric protocol, and score
    both against the observations (docs/calibration.md).

    The result depends only on the arguments, not on the runner or its workers.

    Parameters
    ----------
    m : Morphology
        The lighter robot, with the parameter set applied.
    variation : Variation
        Trial-to-trial variation of both robots.
    grid : JointGrid, optional
        Grids and trial counts; default the fit's.
    root_seed : int
        Root seed of both protocols' trials.
    runner : Runner, optional
        Where the trials run; default one local thread.
    added_mass : float
        Mass added to make the heavier twin (kg).
    targets : AsymmetricTargets, optional
        The asymmetric observations' numbers; default the study's.
    symmetric_targets : SymmetricTargets, optional
        The symmetric observations' numbers; default the study's.
    """
    t0 = time.perf_counter()
    grid = JointGrid() if grid is None else grid
    runner = LocalRunner() if runner is None else runner
    sym = experiments.symmetric(
        m,
        trials_per_cell=grid.trials_per_cell,
        root_seed=root_seed,
        theta_wing=grid.theta_wing,
        omega_wing=grid.omega_wing,
        variation=variation,
    )
    asym = experiments.asymmetric(
        heavier(m, added_mass),
        trials_per_cell=grid.asymmetric_trials,
        root_seed=root_seed,
        theta_left=grid.asymmetric_theta,
        theta_right=grid.asymmetric_theta,
        variation=variation,
    )
    sym_summary, _, sym_motions = run_protocol(sym, runner)
    asym_summary, asym_rows, _ = run_protocol(asym, runner)
    evidence = asymmetric_evidence(asym_summary, asym_rows, targets)
    sym_pen = penalties(sym_summary, sym_motions, symmetric_targets)
    asym_pen = asymmetric_penalties(evidence)
    misfit = float(
        sum(w * sym_pen[k] for k, w in WEIGHTS.items())
        + sum(w * asym_pen[k] for k, w in ASYMMETRIC_WEIGHTS.items())
    )
    sym_misfit = float(sum(w * sym_pen[k] for k, w in WEIGHTS.items()))
    wall = time.perf_counter() - t0
    symmetric = Evaluation(
        sym_summary, tuple(sym_motions), sym_pen, sym_misfit, wall, symmetric_targets
    )
    return JointEvaluation(symmetric, evidence, asym_pen, misfit, wall)


def asymmetric_evidence(
    summary: SweepSummary,
    rows: Sequence[Mapping[str, object]],
    targets: AsymmetricTargets | None = None,
) -> AsymmetricEvidence:
    """The asymmetric observations' evidence of a finished asymmetric sweep: its summary and
    its rows (``trials.parquet`` as ``table.to_pylist()``).

    Parameters
    ----------
    summary : SweepSummary
        The sweep's per-cell aggregates.
    rows : sequence of mappings
        Its trials, with the columns ``cell``, ``outcome``, ``roll_body_final_deg`` and
        ``theta_body_final_deg``.
    targets : AsymmetricTargets, optional
        The observations' numbers; default the study's.
    """
    trials = [
        AsymmetricTrial(
            int(r["cell"]),  # type: ignore[call-overload]
            str(r["outcome"]),
            _float_or_none(r.get("roll_body_final_deg"), DEG),
            _float_or_none(r.get("theta_body_final_deg"), DEG),
        )
        for r in rows
    ]
    return AsymmetricEvidence.of(summary, trials, targets)


def _float_or_none(value: object, scale: float) -> float | None:
    """``value * scale`` as a float, None for a missing or non-finite value."""
    if value is None:
        return None
    x = float(value)  # type: ignore[arg-type]
    return x * scale if math.isfinite(x) else None


def check_joint_grid(grid: JointGrid | None = None) -> JointGrid:
    """The grids of a joint check: ``grid``'s symmetric openings and speeds (default the
    protocol's) with 3 trials per cell, and the study's asymmetric grid, theta_L, theta_R in
    {25, 30, ..., 70} deg with 10 trials per cell.

    Parameters
    ----------
    grid : JointGrid, optional
        The fit's grids, whose symmetric openings and speeds the check keeps.
    """
    grid = JointGrid() if grid is None else grid
    return JointGrid(
        grid.theta_wing,
        grid.omega_wing,
        experiments.SYMMETRIC_TRIALS.get("robot-83g", 3),
        experiments.ASYMMETRIC_THETA,
        experiments.ASYMMETRIC_TRIALS,
    )


# ---------------------------------------------------------------------------------------------
# The joint calibration, a configuration of the pipeline


@dataclass(frozen=True)
class JointFit(CalibrationProblem[JointEvaluation]):
    """The joint calibration's problem: the lighter robot's symmetric protocol and its heavier
    twin's asymmetric protocol, scored against both protocols' observations
    (docs/calibration.md).

    Attributes
    ----------
    base : Morphology
        The lighter robot; its other fields are kept.
    parameters : ParameterSet
        The structure's parameters (:func:`~selfright.calibration.parameters.parameter_set`).
    grid : JointGrid
        The fit's grids and trial counts.
    root_seed : int
        Root seed of the fit's trials.
    runner : Runner
        Where the trials run.
    added_mass : float
        Mass that makes the heavier twin (kg).
    targets, symmetric_targets : AsymmetricTargets, SymmetricTargets or None
        The observations' numbers; None: the study's.
    checked : bool
        Whether :meth:`check` runs the protocols' own trials (:func:`check_joint_grid`).
    """

    base: Morphology
    parameters: ParameterSet
    grid: JointGrid
    root_seed: int
    runner: Runner
    added_mass: float = ADDED_MASS
    targets: AsymmetricTargets | None = None
    symmetric_targets: SymmetricTargets | None = None
    checked: bool = True

    def label(self) -> str:
        """The progress bar's label."""
        return f"calibrate {self.base.name} jointly"

    def evaluate(self, x: npt.ArrayLike) -> JointEvaluation:
        """Both protocols of parameters ``x`` (SI) on the fit's trials.

        Parameters
        ----------
        x : array_like, shape (d,)
            The parameters (SI).
        """
        return self._evaluate(x, self.root_seed, self.grid)

    def check(self, x: npt.ArrayLike) -> JointEvaluation | None:
        """Both protocols of ``x`` on their own trials (root seed 0, :func:`check_joint_grid`);
        None unless :attr:`checked`.

        Parameters
        ----------
        x : array_like, shape (d,)
            The parameters (SI).
        """
        return self._evaluate(x, 0, check_joint_grid(self.grid)) if self.checked else None

    def _evaluate(self, x: npt.ArrayLike, root_seed: int, grid: JointGrid) -> JointEvaluation:
        m, var = self.parameters.apply(x, self.base)
        return evaluate_joint(
            m,
            var,
            grid=grid,
            root_seed=root_seed,
            runner=self.runner,
            added_mass=self.added_mass,
            targets=self.targets,
            symmetric_targets=self.symmetric_targets,
        )

    def fitted(self, x: npt.ArrayLike) -> tuple[tuple[Morphology, ...], Variation]:
        """The lighter robot with ``x`` applied and its heavier twin, and their variation.

        Parameters
        ----------
        x : array_like, shape (d,)
            The parameters (SI).
        """
        (m,), var = super().fitted(x)
        return (m, heavier(m, self.added_mass)), var

    def document(self, result: CalibrationResult[JointEvaluation]) -> dict[str, object]:
        """The entries of ``calibration.json`` before its wall time and releases.

        Parameters
        ----------
        result : CalibrationResult
            The finished calibration.
        """
        check, fit = result.check, result.fit
        return {
            "structure": self.parameters.name,
            "presets": [m.name for m in result.morphologies],
            "fitted": fitted_document(self.parameters.parameters, result.x),
            "objective": {
                "formula": "J = sum_k w_k p_k (symmetric and asymmetric observations) + "
                "lambda * mean((u - u0)^2); see docs/calibration.md",
                "weights": {**WEIGHTS, **ASYMMETRIC_WEIGHTS},
                "prior_weight": PRIOR_WEIGHT,
                "criterion": result.criterion,
                "misfit": fit.misfit,
                "start_misfit": result.start.misfit,
                "check_misfit": None if check is None else check.misfit,
            },
            "observations": [c.to_dict() for c in (check or fit).observations()],
            "observations_of": "check: the protocols' own trials (root seed 0)"
            if check is not None
            else "fit: the best evaluation of the search",
            "fit": fit.to_dict(),
            "design": self._search_doc(result),
        }

    def _search_doc(self, result: CalibrationResult[JointEvaluation]) -> dict[str, object]:
        g = self.grid
        return {
            "method": result.search.method(),
            "budget": result.budget,
            "evaluations": len(result.history),
            "stopped": result.stopped,
            "seed": result.seed,
            "symmetric_grid": {
                "theta_wing_deg": [experiments.grid_deg(t) for t in g.theta_wing],
                "omega_wing_deg_s": [experiments.grid_deg(w) for w in g.omega_wing],
                "trials_per_cell": g.trials_per_cell,
            },
            "asymmetric_grid": {
                "theta_deg": [experiments.grid_deg(t) for t in g.asymmetric_theta],
                "trials_per_cell": g.asymmetric_trials,
            },
            "points": points_document([p.name for p in self.parameters.parameters], result.history),
        }

    def presets(
        self, result: CalibrationResult[JointEvaluation], base: preset_registry.Preset | None
    ) -> tuple[preset_registry.Preset, ...]:
        """The fitted lighter and heavier presets (docs/presets.md): the fitted values with
        provenance ``fitted``, the rest as ``base`` gave them.

        Parameters
        ----------
        result : CalibrationResult
            The finished calibration.
        base : Preset or None
            The preset or file calibrated, whose provenance the others keep.
        """
        ps = self.parameters
        fields_fitted = {
            "com_body"
            if p.field.startswith("com_body")
            else "wing_axis"
            if p.field.startswith("wing_axis")
            else "wing_pivot"
            if p.field == "wing_pivot_y"
            else p.field
            for p in ps.parameters
            if p.target == "morphology"
        }
        var_fitted = {p.field for p in ps.parameters if p.target == "variation"}
        note = (
            f"Fitted by `selfright calibrate --joint` ({ps.name} wing joint) to "
            "the physical robot's observations of the symmetric protocol (the lighter robot) "
            "and of the asymmetric protocol (the heavier one, 17 g more at the body's CoM), "
            f"with one set of shared parameters (docs/calibration.md): criterion "
            f"{result.criterion:.6g} (misfit {result.fit.misfit:.6g}, at the start "
            f"{result.start.misfit:.6g}), {len(result.history)} evaluations (budget "
            f"{result.budget}, stopped: {result.stopped}), seed {result.seed}. The values "
            "marked study or assumed were held fixed."
        )
        out = []
        for m in result.morphologies:
            prov: dict[str, str] = {} if base is None else dict(base.provenance)
            prov.update(dict.fromkeys(fields_fitted, "fitted"))
            if "roll_per_pitch" in prov and ps.name == "oblique-axis":
                prov["roll_per_pitch"] = "assumed"  # 0: the oblique hinge gives the roll
            var_prov: dict[str, str] = {} if base is None else dict(base.variation_provenance)
            var_prov.update(dict.fromkeys(var_fitted, "fitted"))
            out.append(
                preset_registry.Preset(
                    morphology=m,
                    variation=result.variation,
                    provenance=prov,
                    variation_provenance=var_prov,
                    mujoco_version=result.mujoco_version,
                    note=note,
                )
            )
        return tuple(out)


def calibrate_joint(
    base: Morphology,
    *,
    budget: int = JOINT_BUDGET,
    seed: int = 0,
    grid: JointGrid | None = None,
    check: bool = True,
    runner: Runner | None = None,
    progress: bool = False,
    added_mass: float = ADDED_MASS,
    targets: AsymmetricTargets | None = None,
    symmetric_targets: SymmetricTargets | None = None,
    search: SearchStrategy | None = None,
) -> CalibrationResult[JointEvaluation]:
    """Fit the parameters of ``base``'s wing-joint structure
    (:func:`~selfright.calibration.parameters.parameter_set`) to the symmetric observations of
    ``base`` and the asymmetric observations of its heavier twin together
    (docs/calibration.md): :func:`~selfright.calibration.pipeline.run_calibration` of a
    :class:`JointFit`.

    Parameters
    ----------
    base : Morphology
        The lighter robot; its other fields are kept, and its twin has :data:`ADDED_MASS`
        more.
    budget : int
        Evaluations at most, the starting point included (>= 1).
    seed : int
        Seeds the search and the fit's trials (root seed ``FIT_ROOT_SEED + seed``).
    grid : JointGrid, optional
        The fit's grids and trial counts.
    check : bool
        After the fit, run the fitted model on the protocols' own trials (root seed 0): the
        symmetric grid with 3 trials per cell, the study's asymmetric grid with 10.
    runner : Runner, optional
        Where the trials run (default one local thread); a
        :class:`~selfright.experiments.runners.DaskRunner` must be connected.
    progress : bool
        Draw a progress bar on a terminal.
    added_mass : float
        Mass that makes the heavier twin (kg).
    targets, symmetric_targets : AsymmetricTargets, SymmetricTargets, optional
        The observations' numbers (an observation file's); default the study's.
    search : SearchStrategy, optional
        How the parameters are searched; default a
        :class:`~selfright.calibration.search.StagedSearch` of ``budget`` that stops when a
        stage stalls (:data:`STALL_TOLERANCE`).
    """
    budget = check_positive_int("budget", budget, lo=1)
    problem = joint_problem(
        base,
        seed=seed,
        grid=grid,
        check=check,
        runner=runner,
        added_mass=added_mass,
        targets=targets,
        symmetric_targets=symmetric_targets,
    )
    search = StagedSearch(budget, STALL_TOLERANCE) if search is None else search
    return run_calibration(problem, search, seed=seed, progress=progress)


def joint_problem(
    base: Morphology,
    *,
    seed: int = 0,
    grid: JointGrid | None = None,
    check: bool = True,
    runner: Runner | None = None,
    added_mass: float = ADDED_MASS,
    targets: AsymmetricTargets | None = None,
    symmetric_targets: SymmetricTargets | None = None,
) -> JointFit:
    """The :class:`JointFit` of ``base``'s wing-joint structure that :func:`calibrate_joint`
    searches, for a search of its own (docs/calibration.md: the search across structures
    holds one per structure).

    Parameters
    ----------
    base : Morphology
        The lighter robot; its structure picks the parameters
        (:func:`~selfright.calibration.parameters.parameter_set`).
    seed : int
        Seeds the fit's trials (root seed ``FIT_ROOT_SEED + seed``), >= 0.
    grid : JointGrid, optional
        The fit's grids and trial counts.
    check : bool
        Whether the problem's check runs the protocols' own trials (root seed 0).
    runner : Runner, optional
        Where the trials run (default one local thread).
    added_mass : float
        Mass that makes the heavier twin (kg).
    targets, symmetric_targets : AsymmetricTargets, SymmetricTargets, optional
        The observations' numbers; default the study's.
    """
    if not isinstance(base, Morphology):
        raise InputError("base must be a selfright Morphology")
    seed = check_positive_int("seed", seed, lo=0)
    return JointFit(
        base,
        parameter_set(base),
        JointGrid() if grid is None else grid,
        FIT_ROOT_SEED + seed,
        LocalRunner() if runner is None else runner,
        added_mass,
        targets,
        symmetric_targets,
        check,
    )


# ---------------------------------------------------------------------------------------------
# Names of the previous release


def __getattr__(name: str) -> object:
    """The previous release's names of this module, with a :class:`DeprecationWarning`."""
    from selfright.calibration import renamed

    return renamed.forward(__name__, name)
