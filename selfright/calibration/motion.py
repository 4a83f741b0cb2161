"""The postures and servo tracking of one simulated trial that the calibration's observations are
judged on (docs/calibration.md)."""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from selfright.geometry import orientation
from selfright.geometry.morphology import Morphology
from selfright.sim.trial import TrialResult
from selfright.trials import analysis as trial_analysis
from selfright.units import DEG

REBOUND = 2.0 * DEG
"""A drop of theta_body (rad) below its final value, after it first reached 85 deg, that counts
as a rebound on impact."""


@dataclass(frozen=True)
class TrialMotion:
    """Postures and servo tracking of one trial. SI units; None where undefined (an error
    trial).

    Attributes
    ----------
    cell : int
        Cell index in the protocol.
    outcome : str
        The trial's outcome (:data:`selfright.experiments.store.OUTCOME_KEYS`).
    theta_body_start, theta_body_final : float or None
        theta_body at the opening's start and the final posture (rad).
    rebounded : bool or None
        Whether theta_body dropped by :data:`REBOUND` below its final value after first
        reaching 85 deg; None unless the trial righted.
    angle_error : float or None
        Worst wing's final ``|angle - target|`` (rad).
    speed_error : float or None
        Worst wing's ``|achieved / commanded opening speed - 1|`` (-).
    saturation : float or None
        Worst wing's fraction of the opening at the torque limit (-), in [0, 1].
    theta_body_start_signed : float or None
        The signed theta_body at the opening's start (rad,
        :func:`selfright.geometry.orientation.theta_body`): -80 deg is tilted 10 deg nose-down
        from upside down, -100 deg nose-up.
    """

    cell: int  # -, cell index in the protocol
    outcome: str  # the trial's outcome (selfright.experiments.store.OUTCOME_KEYS)
    theta_body_start: float | None  # rad, at the opening start
    theta_body_final: float | None  # rad, final posture
    rebounded: bool | None  # theta_body dropped by REBOUND after first reaching 85 deg
    angle_error: float | None  # rad, worst wing's |final angle - target|
    speed_error: float | None  # -, worst wing's |achieved / commanded opening speed - 1|
    saturation: float | None  # -, worst wing's fraction of the opening at the torque limit
    theta_body_start_signed: float | None = None  # rad, signed pitch at the opening start


def _servo_tracking(result: TrialResult, m: Morphology) -> tuple[float, float, float]:
    """The worst wing's final angle error (rad), opening-speed error (-) and saturation (-)."""
    t = result.series.t
    spec, sample = result.spec, result.sample
    angle_err, speed_err, sat = 0.0, 0.0, 0.0
    for i, (theta, omega) in enumerate(
        ((spec.theta_left, spec.omega_left), (spec.theta_right, spec.omega_right))
    ):
        if theta <= 0.0:
            continue
        t0 = sample.delay[i]
        t1 = t0 + theta / (omega * sample.speed_scale[i])
        ang, cmd = result.wing_angle[:, i], result.wing_command[:, i]
        angle_err = max(angle_err, abs(float(ang[-1]) - theta))
        ta, tb = t0 + 0.1 * (t1 - t0), t0 + 0.9 * (t1 - t0)
        d_cmd = float(np.interp(tb, t, cmd) - np.interp(ta, t, cmd))
        d_ang = float(np.interp(tb, t, ang) - np.interp(ta, t, ang))
        speed_err = max(speed_err, abs(d_ang / d_cmd - 1.0))
        window = (t >= t0) & (t <= t1)
        if window.any():
            limit = 0.99 * m.servo_torque_max
            sat = max(sat, float(np.mean(np.abs(result.torque[window, i]) >= limit)))
    return angle_err, speed_err, sat


def _rebounded(result: TrialResult) -> bool:
    """Whether theta_body drops by :data:`REBOUND` below its final value after it first
    reached 85 deg (False if it never did)."""
    theta_b = trial_analysis.theta_body(result.series.quat)
    reached = np.nonzero(theta_b >= 85.0 * DEG)[0]
    if not reached.size:
        return False
    after = theta_b[reached[0] :]
    return bool(np.any(after < float(theta_b[-1]) - REBOUND))


def trial_motion(result: TrialResult, m: Morphology, cell: int) -> TrialMotion:
    """Measure :class:`TrialMotion` of a simulated trial.

    The achieved opening speed is the wing's angle change between 10% and 90% of its command
    window divided by the command's change over the same window; the saturation is the share of
    the frames of the command window with ``|torque| >= 0.99 servo_torque_max``.

    Parameters
    ----------
    result : TrialResult
        The simulated trial, with its wing angle, command and torque series.
    m : Morphology
        The robot simulated (its ``servo_torque_max``).
    cell : int
        The trial's cell index in the protocol.
    """
    metrics = result.metrics
    if result.error is not None:
        return TrialMotion(cell, "error", None, None, None, None, None, None)
    angle_err, speed_err, sat = _servo_tracking(result, m)
    rebounded = _rebounded(result) if metrics.outcome == "success" else None
    return TrialMotion(
        cell,
        metrics.outcome,
        metrics.theta_body_start,
        metrics.theta_body_final,
        rebounded,
        angle_err,
        speed_err,
        sat,
        _signed_start(result),
    )


def _signed_start(result: TrialResult) -> float:
    """The signed theta_body (rad) at the opening's start, interpolated as the trial analysis
    interpolates its elevation (docs/calibration.md)."""
    t = result.series.t
    t_start = min(max(result.series.t_open_start, float(t[0])), float(t[-1]))
    signed = orientation.theta_body(orientation.quat_to_matrix(result.series.quat))
    return float(np.interp(t_start, t, np.unwrap(signed)))
