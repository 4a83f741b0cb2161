"""The leg-assisted winged robot's study: landscape barriers and the open-loop protocol
(docs/leg-robot.md).

The robot is Othayoth & Li 2021 (eLife 10:e60233), drawn in
``examples/assemblies/leg-robot``. Two analyses, each returning a result object that the
figures of :mod:`selfright.report.leg_robot_figures` draw:

* :func:`landscape_barriers`: the pitch and roll barriers of the pitch-roll landscape as both
  wings open, with the paper's definitions: the pitch barrier is the first peak along the ray
  of polar angle 0 (pitching over the head) from the start minimum; the roll barrier the
  lowest first peak among the rays of polar angle within +-[45, 135] deg.
* :func:`protocol_grid`: the paper's open-loop protocol (five wing openings in 10 s, the leg
  still or swinging) over a grid of wing and leg amplitudes; each trial's attempts are the
  2-s periods from the first opening, the attempt that rights it the one during which the
  dorsal axis first enters the upright cone, and its mode the body axis it turned about
  (:func:`~selfright.sim.attempts.righting_mode` of :func:`~selfright.sim.attempts.body_turn`).

Angles in rad, energies in J, times in s.
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from dataclasses import dataclass

import numpy as np

from selfright.geometry.assembly import Assembly
from selfright.geometry.morphology import G
from selfright.models import landscape as ls_model
from selfright.models.landscape_scan import assembly_shape
from selfright.sim.attempts import body_turn, cycling_protocol, righting_mode
from selfright.sim.imu import dorsal_up
from selfright.sim.robot import Robot
from selfright.sim.rollout import run_trials
from selfright.sim.trial import TrialResult, TrialSpec
from selfright.trials.spec import Variation
from selfright.units import DEG

UPRIGHT_CONE = 30.0 * DEG
"""Upright: the dorsal axis within this of +Z (rad), the study's 30 deg (docs/trials.md)."""
ROLL_RAYS = (45.0 * DEG, 135.0 * DEG)
"""The polar angles (rad, either sign) of the rays whose lowest peak is the roll barrier."""


@dataclass(frozen=True)
class LegBarriers:
    """Pitch and roll barriers against wing opening (docs/leg-robot.md).

    Attributes
    ----------
    wing : ndarray, shape (n,)
        Wing opening (rad), both wings.
    pitch, roll : ndarray, shape (n,)
        The pitch and roll barriers (J); inf where the ray stays in the basin.
    barrier : ndarray, shape (n,)
        The minimax barrier to upright (J).
    start_pitch : ndarray, shape (n,)
        Pitch of the start minimum (rad): the metastable state's pitch as the wings open.
    """

    wing: np.ndarray
    pitch: np.ndarray
    roll: np.ndarray
    barrier: np.ndarray
    start_pitch: np.ndarray


def ray_barriers(ls: ls_model.Landscape) -> tuple[float, float]:
    """The (pitch, roll) barriers (J) of a landscape, by the paper's rays (docs/leg-robot.md).

    Parameters
    ----------
    ls : Landscape
    """
    psi = (np.asarray(ls.ray_angles) + math.pi) % (2.0 * math.pi) - math.pi  # in [-pi, pi)
    peaks = np.asarray(ls.ray_peaks) * ls.mass * G
    pitch = float(peaks[int(np.argmin(np.abs(psi)))])
    side = (np.abs(psi) >= ROLL_RAYS[0] - 1e-9) & (np.abs(psi) <= ROLL_RAYS[1] + 1e-9)
    return pitch, float(peaks[side].min())


def landscape_barriers(
    assembly: Assembly,
    wings: tuple[str, str],
    angles: Sequence[float],
    *,
    resolution: float = 3.0 * DEG,
    fixed: dict[str, float] | None = None,
) -> LegBarriers:
    """The pitch and roll barriers as both wings open to each of ``angles`` (docs/leg-robot.md).

    Parameters
    ----------
    assembly : Assembly
    wings : (str, str)
        The two wing variables, set to the same angle.
    angles : sequence of float
        Wing openings (rad).
    resolution : float
        The landscape's grid step (rad).
    fixed : dict of str to float, optional
        Other joint variables (rad), e.g. the leg at 0.
    """
    rows = []
    for a in angles:
        values = {**(fixed or {}), wings[0]: float(a), wings[1]: float(a)}
        ls = ls_model.energy_landscape(assembly_shape(assembly, values), resolution=resolution)
        pitch, roll = ray_barriers(ls)
        rows.append((float(a), pitch, roll, ls.barrier_energy, float(ls.start[0])))
    w, p, r, b, s = (np.array(c) for c in zip(*rows, strict=True))
    return LegBarriers(wing=w, pitch=p, roll=r, barrier=b, start_pitch=s)


@dataclass(frozen=True)
class ProtocolTrial:
    """One open-loop trial's attempts (docs/leg-robot.md).

    Attributes
    ----------
    wing_amplitude, leg_amplitude : float
        Commanded (rad).
    seed : int
    righting_attempt : int or None
        The attempt (from 1) during which the robot first became upright; None: never.
    attempts : int
        Attempts made: ``righting_attempt``, or all of them.
    mode : str or None
        ``roll`` or ``pitch`` for a righted trial.
    wing_reached : float
        The largest wing pitch reached (rad), either wing.
    error : str or None
    """

    wing_amplitude: float
    leg_amplitude: float
    seed: int
    righting_attempt: int | None
    attempts: int
    mode: str | None
    wing_reached: float
    error: str | None


def protocol_attempts(
    result: TrialResult, first_opening: float, period: float, openings: int
) -> tuple[int | None, int, str | None]:
    """An open-loop trial's righting attempt, attempts made and mode (docs/leg-robot.md).

    Parameters
    ----------
    result : TrialResult
    first_opening : float
        Start of the first opening (s).
    period : float
        One attempt (s).
    openings : int
        Attempts in the protocol.
    """
    t = result.series.t
    q = result.series.quat
    up = dorsal_up(q) >= math.cos(UPRIGHT_CONE)
    if not np.any(up):
        return None, openings, None
    k = int(np.argmax(up))
    index = min(openings, max(1, int((t[k] - first_opening) // period) + 1))
    start = first_opening + (index - 1) * period
    j = min(int(np.searchsorted(t, start)), k)
    return index, index, righting_mode(body_turn(q[j : k + 1]))


def protocol_grid(
    robot: Robot,
    wing_amplitudes: Sequence[float],
    leg_amplitudes: Sequence[float],
    *,
    n_trials: int,
    variation: Variation,
    n_threads: int = 1,
    wings: tuple[str, str] = ("pitch_left", "pitch_right"),
    leg: str = "leg",
) -> list[ProtocolTrial]:
    """The paper's open-loop protocol over a grid of amplitudes (docs/leg-robot.md).

    Parameters
    ----------
    robot : Robot
    wing_amplitudes, leg_amplitudes : sequence of float
        Commanded amplitudes (rad).
    n_trials : int
        Trials per cell, seeds 0 .. n_trials - 1.
    variation : Variation
    n_threads : int
    wings : (str, str)
    leg : str
    """
    specs, cells = [], []
    for wa in wing_amplitudes:
        for la in leg_amplitudes:
            s = cycling_protocol(wings, leg, wing_amplitude=wa, leg_amplitude=la)
            for seed in range(n_trials):
                specs.append(TrialSpec.scheduled(s, seed, variation, duration=10.0))
                cells.append((float(wa), float(la), seed))
    results = run_trials(robot, specs, n_threads=n_threads)
    out = []
    for (wa, la, seed), r in zip(cells, results, strict=True):
        first = 0.4 if la > 0 else 0.0
        index, made, mode = protocol_attempts(r, first, 2.0, 5)
        out.append(
            ProtocolTrial(wa, la, seed, index, made, mode, float(np.max(r.wing_angle)), r.error)
        )
    return out


def p_right_table(trials: Sequence[ProtocolTrial]) -> dict[tuple[float, float], dict[str, float]]:
    """Per (wing, leg) cell: ``p_right_per_attempt`` (the paper's: the mean over trials of
    righting attempts over attempts made), ``p_right`` (trials righted), ``n``, ``n_roll``,
    ``n_pitch`` and the mean ``wing_reached`` (rad). Trials with an error are left out.

    Parameters
    ----------
    trials : sequence of ProtocolTrial
    """
    cells: dict[tuple[float, float], list[ProtocolTrial]] = {}
    for t in trials:
        if t.error is None:
            cells.setdefault((t.wing_amplitude, t.leg_amplitude), []).append(t)
    out = {}
    for key, ts in cells.items():
        righted = [t for t in ts if t.righting_attempt is not None]
        out[key] = {
            "n": float(len(ts)),
            "p_right_per_attempt": float(
                np.mean([(t.righting_attempt is not None) / t.attempts for t in ts])
            ),
            "p_right": len(righted) / len(ts),
            "n_roll": float(sum(t.mode == "roll" for t in righted)),
            "n_pitch": float(sum(t.mode == "pitch" for t in righted)),
            "wing_reached": float(np.mean([t.wing_reached for t in ts])),
        }
    return out
