"""Calibration of a robot preset to the physical robot's observations (docs/calibration.md).

The parameters that the study does not give (:mod:`~selfright.calibration.parameters`) are
fitted by one pipeline (:mod:`~selfright.calibration.pipeline`): a problem, the observations
over the protocols that it runs, and a search strategy (:mod:`~selfright.calibration.search`,
by default the seeded staged Sobol search; :mod:`~selfright.calibration.cmaes_search` is the
global CMA-ES search, resumable from its log, :mod:`~selfright.calibration.search_log`, and
:mod:`~selfright.calibration.structure_search` the search across wing-joint structures), which
give one result that writes
``calibration.json`` and the fitted preset files. The symmetric calibration
(:mod:`~selfright.calibration.symmetric`) fits the simulated symmetric protocol
(:mod:`~selfright.calibration.evaluation`) to the robot's observations
(:mod:`~selfright.calibration.observations`, measured on each trial by
:mod:`~selfright.calibration.motion`); the joint calibration
(:mod:`~selfright.calibration.joint`) fits a robot and its heavier twin together, adding the
asymmetric protocol's observations (:mod:`~selfright.calibration.asymmetric`). A robot's own
observations come from a TOML file (:mod:`~selfright.calibration.observation_file`). How robust a
fit is, the misfits at each parameter's neighbouring values, is
:mod:`~selfright.calibration.robustness`. The previous
release's names are kept for one release (:mod:`~selfright.calibration.renamed`).
"""

from selfright.calibration.cmaes_search import SIGMA0, CmaesSearch
from selfright.calibration.evaluation import (
    FIT_ROOT_SEED,
    FIT_TRIALS,
    Evaluation,
    evaluate,
    evaluate_results,
)
from selfright.calibration.motion import REBOUND, TrialMotion, trial_motion
from selfright.calibration.observations import (
    ALWAYS_THETA,
    ANGLE_RESOLUTION,
    BOUNDARY_SHIFT,
    END_THETA,
    FAILURE_VERTICAL,
    NEVER_THETA,
    OBSERVATIONS,
    OSCILLATION_FRACTION,
    POSTURE_TOLERANCE,
    RISE_TOLERANCE,
    SD_LIMIT,
    SERVO_ANGLE_TOLERANCE,
    SERVO_SATURATION_TOLERANCE,
    SERVO_SPEED_TOLERANCE,
    START_THETA,
    WEIGHTS,
    Observation,
    ObservationCheck,
    boundary,
    format_table,
    objective,
    observations,
    penalties,
)
from selfright.calibration.parameters import (
    OBLIQUE_AXIS,
    OBLIQUE_ROUNDED_FRONT,
    PARAMETERS,
    PITCH_THEN_ROLL,
    PRESET,
    PRIOR_WEIGHT,
    START,
    FittedParameter,
    ParameterSet,
    apply,
    from_scaled,
    parameter_set,
    prior,
    to_scaled,
    values_of,
)
from selfright.calibration.pipeline import (
    CalibrationProblem,
    CalibrationResult,
    run_calibration,
)
from selfright.calibration.robustness import ROBUSTNESS_STEP, RobustnessTable, robustness
from selfright.calibration.search import (
    DEFAULT_BUDGET,
    GLOBAL_FRACTION,
    LOCAL_HALF_WIDTHS,
    Candidate,
    ConvergenceCurve,
    SearchStrategy,
    SearchTrace,
    StagedSearch,
    convergence,
    global_samples,
    local_samples,
    stage_sizes,
    staged_search,
)
from selfright.calibration.search_log import SearchLog
from selfright.calibration.structure_search import (
    StructureSearch,
    calibrate_structures,
    structure_robustness,
)
from selfright.calibration.symmetric import QUICK, SymmetricFit, calibrate

__all__ = [
    "ALWAYS_THETA",
    "ANGLE_RESOLUTION",
    "BOUNDARY_SHIFT",
    "DEFAULT_BUDGET",
    "END_THETA",
    "FAILURE_VERTICAL",
    "FIT_ROOT_SEED",
    "FIT_TRIALS",
    "GLOBAL_FRACTION",
    "LOCAL_HALF_WIDTHS",
    "NEVER_THETA",
    "OBSERVATIONS",
    "OSCILLATION_FRACTION",
    "OBLIQUE_AXIS",
    "OBLIQUE_ROUNDED_FRONT",
    "PARAMETERS",
    "PITCH_THEN_ROLL",
    "POSTURE_TOLERANCE",
    "PRESET",
    "PRIOR_WEIGHT",
    "QUICK",
    "REBOUND",
    "ROBUSTNESS_STEP",
    "RISE_TOLERANCE",
    "SD_LIMIT",
    "SERVO_ANGLE_TOLERANCE",
    "SERVO_SATURATION_TOLERANCE",
    "SIGMA0",
    "SERVO_SPEED_TOLERANCE",
    "START",
    "START_THETA",
    "WEIGHTS",
    "CalibrationProblem",
    "CalibrationResult",
    "Candidate",
    "CmaesSearch",
    "ConvergenceCurve",
    "Evaluation",
    "FittedParameter",
    "ParameterSet",
    "Observation",
    "ObservationCheck",
    "RobustnessTable",
    "SearchLog",
    "StructureSearch",
    "calibrate_structures",
    "SearchStrategy",
    "SearchTrace",
    "StagedSearch",
    "SymmetricFit",
    "TrialMotion",
    "apply",
    "boundary",
    "calibrate",
    "convergence",
    "evaluate",
    "evaluate_results",
    "format_table",
    "from_scaled",
    "global_samples",
    "local_samples",
    "objective",
    "observations",
    "parameter_set",
    "penalties",
    "prior",
    "robustness",
    "run_calibration",
    "stage_sizes",
    "staged_search",
    "structure_robustness",
    "to_scaled",
    "trial_motion",
    "values_of",
]


def __getattr__(name: str) -> object:
    """The previous release's names of this package, with a :class:`DeprecationWarning`."""
    from selfright.calibration import renamed

    return renamed.forward(__name__, name)
