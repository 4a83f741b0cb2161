"""The kinetic energy at the end of opening against the landscape's barrier, per trial
(docs/trials.md, docs/roll.md).

The study's robot rights when the wings' push carries the body over the barrier of its
pitch-roll landscape. This module sets, for each simulated trial of a
:class:`~selfright.geometry.morphology.Morphology`, the body's kinetic energy at the end of
opening beside the landscape's barriers at the trial's final wing opening, together with the
path measures of :class:`~selfright.trials.analysis.TrialMetrics` (rotation axes, first contact,
highest CoM). It computes only; :mod:`selfright.report.asymmetric_path_section` formats it.

* :func:`kinetic_at`: the series' total kinetic energy at one instant;
* :func:`rise_direction`: ``pitch`` or ``roll``, the rotation from the opening start to the
  highest CoM (defined for failed trials too, which never pass vertical);
* :func:`opening_barriers`: the minimax, pitch-ray and roll-ray barriers (J) of the landscape at
  one wing opening;
* :func:`path_energies`: all of it per trial; :func:`cell_rows` per cell.

Angles in rad, energies in J, lengths in m.
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from dataclasses import dataclass

import numpy as np

from selfright.experiments.leg_robot import ray_barriers
from selfright.geometry.morphology import G, Morphology
from selfright.geometry.orientation import quat_to_matrix
from selfright.models import landscape
from selfright.sim.trial import TrialResult
from selfright.trials.analysis import P_RIGHT, PoseSeries
from selfright.trials.righting_path import righting_mode, rotation_axis_angle
from selfright.units import DEG

RESOLUTION = 2.0 * DEG
"""Grid step (rad) of the landscapes of :func:`path_energies`."""


@dataclass(frozen=True)
class OpeningBarriers:
    """The barriers of the landscape at one wing opening (docs/landscape.md, docs/leg-robot.md).

    Attributes
    ----------
    minimax : float
        The minimax barrier from the upside-down basin to upright, ``m g dz`` (J).
    saddle_height : float
        CoM height at the minimax path's highest point (m).
    pitch, roll : float
        The first peak over the head (ray of polar angle 0) and the lowest first peak over a
        side (rays within +-[45, 135] deg), J; inf where the rays stay in the basin.
    """

    minimax: float  # J
    saddle_height: float  # m
    pitch: float  # J
    roll: float  # J


@dataclass(frozen=True)
class PathEnergy:
    """One trial's kinetic energy at the end of opening, its barriers and path measures.

    Attributes
    ----------
    theta_left, theta_right : float
        Final openings (rad).
    seed : int
    outcome : str
    kinetic_open_end : float or None
        Total kinetic energy (body and wings) at ``t_open_end`` (J); None without an energy
        series.
    remaining : float or None
        What is left of the minimax barrier at ``t_open_end``: ``m g`` times the saddle's CoM
        height less the CoM height then (J); None without a CoM series.
    barriers : OpeningBarriers
        Of the landscape at (theta_left, theta_right).
    rise_direction : str or None
        ``pitch`` or ``roll`` of the rotation from the opening start to the highest CoM
        (:func:`rise_direction`); None where that axis is undefined.
    rise_axis_angle, turn_axis_angle : float or None
        From the trial's metrics (rad; docs/trials.md).
    first_contact : str or None
        From the trial's metrics.
    peak_com_height : float or None
        Highest CoM height from the opening start (m).
    theta_body_final : float or None
        Final theta_body (rad).
    """

    theta_left: float  # rad
    theta_right: float  # rad
    seed: int
    outcome: str
    kinetic_open_end: float | None  # J
    remaining: float | None  # J
    barriers: OpeningBarriers
    rise_direction: str | None
    rise_axis_angle: float | None  # rad
    turn_axis_angle: float | None  # rad
    first_contact: str | None
    peak_com_height: float | None  # m
    theta_body_final: float | None  # rad


def kinetic_at(series: PoseSeries, t: float) -> float | None:
    """The total kinetic energy (J) at time ``t`` (s), linear between samples.

    Parameters
    ----------
    series : PoseSeries
        With a ``kinetic`` series; None is returned without one.
    t : float
        On the series' clock, clipped to its span.
    """
    if series.kinetic is None:
        return None
    return float(np.interp(t, series.t, series.kinetic))


def rise_direction(result: TrialResult) -> str | None:
    """``pitch`` or ``roll``: the rotation from the opening start to the highest CoM, classed
    as :func:`~selfright.trials.righting_path.righting_mode` classes a success (docs/trials.md).

    Parameters
    ----------
    result : TrialResult
        None is returned where the trial has no highest CoM or the axis is undefined.
    """
    s, t_peak = result.series, result.metrics.t_peak_com
    if t_peak is None:
        return None
    i0 = min(int(np.searchsorted(s.t, s.t_open_start)), len(s.t) - 1)
    i1 = min(int(np.searchsorted(s.t, s.t_open_start + t_peak)), len(s.t) - 1)
    start, end = quat_to_matrix(s.quat[[i0, i1]])
    angle = rotation_axis_angle(start, end)
    return None if angle is None else righting_mode(angle)


def opening_barriers(
    m: Morphology, theta_left: float, theta_right: float, resolution: float = RESOLUTION
) -> OpeningBarriers:
    """The landscape's barriers (J) at one wing opening (docs/landscape.md).

    Parameters
    ----------
    m : Morphology
    theta_left, theta_right : float
        Openings (rad).
    resolution : float
        The landscape's grid step (rad).
    """
    ls = landscape.energy_landscape(
        landscape.robot_shape(m, theta_left, theta_right), resolution=resolution
    )
    pitch, roll = ray_barriers(ls)
    return OpeningBarriers(ls.barrier_energy, float(ls.saddle[2]), pitch, roll)


def path_energies(
    m: Morphology, results: Sequence[TrialResult], resolution: float = RESOLUTION
) -> list[PathEnergy]:
    """Each trial's kinetic energy at the end of opening beside its landscape's barriers.

    Parameters
    ----------
    m : Morphology
        The robot the trials ran on.
    results : sequence of TrialResult
        Trials of openings (not schedules); one landscape is computed per distinct opening.
    resolution : float
        The landscapes' grid step (rad).
    """
    cache: dict[tuple[float, float], OpeningBarriers] = {}
    out = []
    for r in results:
        key = (float(r.spec.theta_left), float(r.spec.theta_right))
        if key not in cache:
            cache[key] = opening_barriers(m, *key, resolution)
        mt, s = r.metrics, r.series
        z = None if s.com is None else float(np.interp(s.t_open_end, s.t, s.com[:, 2]))
        out.append(
            PathEnergy(
                *key,
                seed=int(r.spec.seed),
                outcome=mt.outcome,
                kinetic_open_end=kinetic_at(s, float(s.t_open_end)),
                remaining=None if z is None else m.m_total * G * (cache[key].saddle_height - z),
                barriers=cache[key],
                rise_direction=rise_direction(r),
                rise_axis_angle=mt.rise_axis_angle,
                turn_axis_angle=mt.turn_axis_angle,
                first_contact=mt.first_contact,
                peak_com_height=mt.peak_com_height,
                theta_body_final=mt.theta_body_final,
            )
        )
    return out


def _mean(values: Sequence[float | None]) -> float:
    """The mean of the values that are not None; NaN if there are none."""
    xs = [float(v) for v in values if v is not None]
    return float(np.mean(xs)) if xs else math.nan


def cell_rows(trials: Sequence[PathEnergy]) -> list[dict[str, object]]:
    """Per (theta_left, theta_right) cell, in order of first appearance.

    Each row: ``theta_left``, ``theta_right`` (rad), ``n``, ``p_right`` (the mean of the
    outcomes' scores, :data:`~selfright.trials.analysis.P_RIGHT`; errors left out), ``kinetic`` (mean kinetic
    energy at the end of opening, J), ``remaining`` (mean, J), ``minimax``, ``pitch``, ``roll``
    (the barriers, J),
    ``over_remaining`` (the share of trials whose kinetic energy exceeds what is left of the
    barrier), ``rise_pitch`` (the share that rose by pitch), ``rise_axis``, ``turn_axis``
    (means, rad), ``first_contact`` (counts by region), ``peak_com`` (mean, m) and
    ``theta_final`` (median, rad).

    Parameters
    ----------
    trials : sequence of PathEnergy
    """
    cells: dict[tuple[float, float], list[PathEnergy]] = {}
    for t in trials:
        cells.setdefault((t.theta_left, t.theta_right), []).append(t)
    rows: list[dict[str, object]] = []
    for (tl, tr), ts in cells.items():
        contacts: dict[str, int] = {}
        for t in ts:
            if t.first_contact is not None:
                contacts[t.first_contact] = contacts.get(t.first_contact, 0) + 1
        over = [
            t.kinetic_open_end > t.remaining
            for t in ts
            if t.kinetic_open_end is not None and t.remaining is not None
        ]
        finals = [t.theta_body_final for t in ts if t.theta_body_final is not None]
        b = ts[0].barriers
        rows.append(
            {
                "theta_left": tl,
                "theta_right": tr,
                "n": len(ts),
                "p_right": _mean([P_RIGHT.get(t.outcome) for t in ts]),
                "kinetic": _mean([t.kinetic_open_end for t in ts]),
                "remaining": _mean([t.remaining for t in ts]),
                "minimax": b.minimax,
                "pitch": b.pitch,
                "roll": b.roll,
                "over_remaining": float(np.mean(over)) if over else math.nan,
                "rise_pitch": _mean([float(t.rise_direction == "pitch") for t in ts]),
                "rise_axis": _mean([t.rise_axis_angle for t in ts]),
                "turn_axis": _mean([t.turn_axis_angle for t in ts]),
                "first_contact": contacts,
                "peak_com": _mean([t.peak_com_height for t in ts]),
                "theta_final": float(np.median(finals)) if finals else math.nan,
            }
        )
    return rows
