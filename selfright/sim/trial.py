"""The simulator's trial: what one trial asks for and what it gives back (docs/simulation.md).

* :class:`TrialSpec`: one trial's wing commands (or motion schedule), seed, variation and
  duration.
* :class:`TrialResult`: a simulated trial's recordings and metrics.

Values are SI (rad, rad/s, s). The trial-to-trial variation they carry is
:class:`~selfright.trials.spec.Variation`.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field
from typing import TYPE_CHECKING

import numpy as np

from selfright.errors import InputError, check_positive_int, check_range
from selfright.geometry.morphology import Morphology
from selfright.sim.schedule import Schedule
from selfright.trials.spec import Variation, VariationSample

if TYPE_CHECKING:
    from selfright.trials import analysis as trial


@dataclass(frozen=True)
class TrialSpec:
    """One simulated trial (docs/simulation.md). Angles in rad, speeds in rad/s, times in s.

    Attributes
    ----------
    theta_left, theta_right : float
        Final opening of the left and right wing (rad), in [0, pi]; at most the morphology's
        ``theta_wing_max`` (:meth:`check_for`).
    omega_left, omega_right : float
        Mean opening speed of each wing (rad/s), in (0, 100]; a wing with ``theta = 0`` may
        have speed 0.
    seed : int
        Seed of the trial's variation draw (:meth:`Variation.draw`), >= 0.
    variation : Variation
        Magnitudes of the trial-to-trial variation.
    duration : float
        Time simulated after the opening starts (s), in (0, 600]; at most: the trial stops
        earlier once at rest.
    schedule : Schedule or None
        The commands of every servo variable (docs/schedules.md) in place of the two
        openings; the wing angles and speeds must then be 0. None: the study's opening
        (:func:`~selfright.sim.schedule.opening_schedule` of the wing angles and speeds).
    """

    theta_left: float
    theta_right: float
    omega_left: float
    omega_right: float
    seed: int
    variation: Variation
    duration: float = 3.0
    schedule: Schedule | None = None

    def __post_init__(self) -> None:
        for side, theta, omega in (
            ("left", self.theta_left, self.omega_left),
            ("right", self.theta_right, self.omega_right),
        ):
            theta = check_range(f"theta_{side}", theta, 0.0, math.pi, unit="rad")
            check_range(f"omega_{side}", omega, 0.0, 100.0, lo_open=theta > 0.0, unit="rad/s")
        check_positive_int("seed", self.seed, lo=0)
        if not isinstance(self.variation, Variation):
            raise InputError("variation must be a Variation")
        check_range("duration", self.duration, 0.0, 600.0, lo_open=True, unit="s")
        if self.schedule is not None:
            if not isinstance(self.schedule, Schedule):
                raise InputError("schedule must be a Schedule")
            if (self.theta_left, self.theta_right, self.omega_left, self.omega_right) != (0,) * 4:
                raise InputError("theta and omega must be 0 in a trial with a schedule")

    @classmethod
    def scheduled(
        cls, schedule: Schedule, seed: int, variation: Variation, duration: float = 3.0
    ) -> TrialSpec:
        """A trial that runs ``schedule`` (docs/schedules.md).

        Parameters
        ----------
        schedule : Schedule
        seed : int
        variation : Variation
        duration : float
            Time simulated after the first motion starts (s).
        """
        return cls(0.0, 0.0, 0.0, 0.0, seed, variation, duration, schedule)

    def check_for(self, m: Morphology) -> None:
        """Check the wing angles against the joint limit of ``m`` (docs/morphology.md).

        Parameters
        ----------
        m : Morphology
            Its ``theta_wing_max`` (rad) bounds ``theta_left`` and ``theta_right``.
        """
        for side, theta in (("left", self.theta_left), ("right", self.theta_right)):
            check_range(f"theta_{side}", theta, 0.0, m.theta_wing_max, unit="rad")

    def mirrored(self) -> TrialSpec:
        """The same trial with the left and right wings swapped (a schedule is kept: it names
        variables, not sides)."""
        return TrialSpec(
            self.theta_right,
            self.theta_left,
            self.omega_right,
            self.omega_left,
            self.seed,
            self.variation,
            self.duration,
            self.schedule,
        )


@dataclass(frozen=True)
class TrialResult:
    """A simulated trial (docs/simulation.md): its spec, pose series, metrics and recordings.

    Attributes
    ----------
    spec : TrialSpec
    series : trial.PoseSeries
        Frames at ``t`` (n,): body origin position (n, 3) in W, quaternion (n, 4) wxyz, CoM
        (n, 3), kinetic and potential energy (n,) in J, actuator power (n,) in W, the command
        window and the health error.
    metrics : trial.TrialMetrics
        :func:`selfright.trials.analysis.analyse` of ``series``.
    sample : VariationSample
        The drawn variation.
    wing_angle : ndarray, shape (n, 2)
        Pitch of the (left, right) wing (rad).
    wing_roll : ndarray, shape (n, 2)
        Roll of the (left, right) wing (rad).
    wing_command : ndarray, shape (n, 2)
        Commanded pitch (rad).
    torque : ndarray, shape (n, 2)
        Servo torques (N m).
    contact : ndarray of bool, shape (n, 3)
        Ground contact of (body, left wing, right wing).
    qpos : ndarray, shape (n, nq)
        Full MuJoCo positions, for rendering.
    at_rest : bool
        Whether the trial ended at rest (else at the time limit or on an error).
    model_hash : str
        SHA-256 of the model's MJCF (without the trial's friction scale).
    """

    spec: TrialSpec
    series: trial.PoseSeries
    metrics: trial.TrialMetrics
    sample: VariationSample
    wing_angle: np.ndarray
    wing_roll: np.ndarray
    wing_command: np.ndarray
    torque: np.ndarray
    contact: np.ndarray
    qpos: np.ndarray = field(repr=False)
    at_rest: bool
    model_hash: str

    @property
    def error(self) -> str | None:
        """The health error, or None for a healthy trial."""
        return self.series.error
