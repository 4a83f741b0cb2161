"""Sweeps over the parameters of a motion schedule (docs/experiments.md, docs/schedules.md).

A schedule sweep runs one robot (a morphology or an assembly's) under a base schedule whose
fields are replaced, cell by cell, by the values of one or two grid axes. Each axis names one
field of one motion by a key of the grammar

* ``VARIABLE.K.FIELD``: motion ``K`` (from 0) of that variable;
* ``all.K.FIELD``: motion ``K`` of every variable that has one with that field;

``FIELD`` one of the schedule file's keys (:data:`FIELDS`), the values in its file unit
(degrees, deg/s, s, Hz, periods). The axes are read by the one ``--vary`` grammar
(:func:`selfright.vary.parse_vary`). Each trial runs its cell's schedule for the schedule's
span plus ``hold`` seconds at most, and the sweep runs through the same runners, results store,
resume, extension and Dask path as the study's protocols (:func:`~selfright.experiments.runners.run_sweep`).
The cells' theta and omega columns are 0; their grid coordinates are their keys.
"""

from __future__ import annotations

import dataclasses
import hashlib
import itertools
from collections.abc import Mapping, Sequence
from dataclasses import dataclass, field
from typing import ClassVar

from selfright.errors import InputError
from selfright.experiments.protocols import (
    HOLD,
    Cell,
    ExperimentConfig,
    SweepRobot,
    grid_factor,
    grid_value,
    sim_robot,
)
from selfright.geometry.ground import LEVEL_GROUND, Ground
from selfright.geometry.morphology import Morphology
from selfright.sim.robot import Robot
from selfright.sim.schedule import (
    Cycle,
    Hold,
    Motion,
    Ramp,
    Schedule,
    check_schedule,
    schedule_span,
    schedule_text,
)
from selfright.sim.trial import TrialSpec
from selfright.trials.spec import Variation
from selfright.vary import VaryAxis, parse_vary

FIELDS: dict[str, dict[type, str]] = {
    "to_deg": {Ramp: "angle", Hold: "angle"},
    "speed_deg_s": {Ramp: "speed"},
    "delay_s": {Ramp: "delay", Cycle: "delay"},
    "amplitude_deg": {Cycle: "amplitude"},
    "frequency_hz": {Cycle: "frequency"},
    "phase_deg": {Cycle: "phase"},
    "offset_deg": {Cycle: "offset"},
    "count": {Cycle: "count"},
    "duration_s": {Hold: "duration"},
}
"""Each schedule-file key a sweep may vary, and the motion attribute it sets by kind."""
ALL = "all"
"""The variable part of a key that names motion K of every variable."""
MAX_AXES = 2
"""The most axes of a schedule sweep."""


def schedule_keys(schedule: Schedule) -> tuple[str, ...]:
    """Every key a sweep of ``schedule`` may vary: ``VARIABLE.K.FIELD`` for each motion's
    fields, then ``all.K.FIELD`` where some variable's motion K has that field.

    Parameters
    ----------
    schedule : Schedule
    """
    own, shared = [], []
    for variable, seq in schedule.motions:
        for k, m in enumerate(seq):
            for name, kinds in FIELDS.items():
                if type(m) in kinds:
                    own.append(f"{variable}.{k}.{name}")
                    if f"{ALL}.{k}.{name}" not in shared:
                        shared.append(f"{ALL}.{k}.{name}")
    return (*own, *shared)


def key_targets(schedule: Schedule, key: str, flag: str = "--vary") -> tuple[tuple[str, int], ...]:
    """The (variable, motion index) pairs that ``key`` sets, checked (docs/cli.md).

    Parameters
    ----------
    schedule : Schedule
        The base schedule.
    key : str
        ``VARIABLE.K.FIELD`` or ``all.K.FIELD``.
    flag : str
        The flag, for messages.
    """
    valid = ", ".join(schedule_keys(schedule))
    variable, dot, rest = key.partition(".")
    index, dot2, name = rest.partition(".")
    if not (dot and dot2) or name not in FIELDS or not index.isdigit():
        raise InputError(
            f"{flag} {key}: unknown schedule key; give VARIABLE.K.FIELD or all.K.FIELD, "
            f"FIELD one of {', '.join(FIELDS)}; valid keys: {valid}"
        )
    k = int(index)
    if variable == ALL:
        pairs = [(v, k) for v, seq in schedule.motions if k < len(seq)]
        if not pairs:
            most = max(len(seq) for _, seq in schedule.motions)
            raise InputError(
                f"{flag} {key}: motion index {k} is out of range (no variable has more than "
                f"{most} motions, K from 0); valid keys: {valid}"
            )
    else:
        if variable not in schedule.variables:
            raise InputError(
                f"{flag} {key}: the schedule moves no variable {variable!r} (has "
                f"{', '.join(schedule.variables)}); valid keys: {valid}"
            )
        n = len(schedule.sequence(variable))
        if k >= n:
            raise InputError(
                f"{flag} {key}: motion index {k} is out of range (motion.{variable} has "
                f"{n} motion{'s' if n != 1 else ''}, K from 0 to {n - 1})"
            )
        pairs = [(variable, k)]
    kinds = FIELDS[name]
    pairs = [(v, i) for v, i in pairs if type(schedule.sequence(v)[i]) in kinds]
    if not pairs:
        raise InputError(f"{flag} {key}: no such motion has the field {name}; valid keys: {valid}")
    return tuple(pairs)


def with_values(schedule: Schedule, values: Sequence[tuple[str, float]]) -> Schedule:
    """``schedule`` with the fields that ``values`` name set (each in its file unit).

    Parameters
    ----------
    schedule : Schedule
        The base schedule.
    values : sequence of (str, float)
        ``(key, value)`` pairs; keys as :func:`key_targets` reads them.
    """
    motions = {v: list(seq) for v, seq in schedule.motions}
    for key, value in values:
        name = key.rsplit(".", 1)[1]
        for variable, k in key_targets(schedule, key):
            m: Motion = motions[variable][k]
            motions[variable][k] = dataclasses.replace(
                m,
                **{FIELDS[name][type(m)]: value * grid_factor(key)},  # type: ignore[arg-type]
            )
    where = ", ".join(f"{k}={v:g}" for k, v in values)
    try:
        return Schedule(
            tuple((v, tuple(seq)) for v, seq in motions.items()),
            schedule.variation,
            schedule.name,
        )
    except InputError as exc:
        raise InputError(f"--vary {where}: {exc}") from None


def parse_schedule_axis(text: str, flag: str = "--vary") -> VaryAxis:
    """A schedule-sweep axis in the one ``--vary`` grammar (:func:`selfright.vary.parse_vary`).

    Parameters
    ----------
    text : str
        ``KEY=START:STOP:STEP`` or ``KEY=V1,V2,...``.
    flag : str
        The flag, for messages.
    """
    return parse_vary(text, flag, values_max=10_000, example="pitch_left.0.to_deg=40:70:10")


def _servo_ranges(robot: Morphology | Robot) -> dict[str, tuple[float, float]]:
    from selfright.sim.model import robot_of

    r = robot if isinstance(robot, Robot) else robot_of(robot)
    return {s.joint: s.ctrl_range for s in r.servos}


@dataclass(frozen=True)
class ScheduleConfig(ExperimentConfig):
    """A sweep of schedule parameters (module docstring; docs/experiments.md).

    Cells run over the axes in order, the first outer.

    Attributes
    ----------
    morphology : Morphology or AssemblyRobot
        The robot.
    schedule : Schedule
        The base schedule; its variables are the robot's servo joints.
    axes : tuple of VaryAxis
        At most two, distinct keys (module docstring), values in the field's file unit. No
        axis: one cell, the base schedule.
    trials_per_cell : int
        Trials in each cell, >= 1.
    root_seed : int
        Root of every trial's seed, >= 0.
    variation : Variation, optional
        Trial-to-trial variation; None: the robot's own.
    hold : float
        Simulated time after the schedule's span, at most (s), in (0, 60].
    schedule_source : str
        The schedule as its file reads (recorded in the configuration document, so that a
        changed schedule is another configuration); empty: :func:`schedule_text` of it.
    ground : Ground
        The ground of every trial (docs/terrain.md).
    """

    experiment: ClassVar[str] = "schedule"
    grid_keys: ClassVar[tuple[str, ...]] = ()  # set per configuration: the axes' keys

    morphology: SweepRobot
    schedule: Schedule
    axes: tuple[VaryAxis, ...] = ()
    trials_per_cell: int = 3  # -
    root_seed: int = 0  # -
    variation: Variation = None  # type: ignore[assignment]  # None: the robot's own
    hold: float = HOLD  # s, simulated time after the schedule ends, at most
    schedule_source: str = ""
    ground: Ground = LEVEL_GROUND  # the ground of every trial (docs/terrain.md)
    _schedules: tuple[Schedule, ...] = field(default=(), init=False, repr=False, compare=False)

    def __post_init__(self) -> None:
        self._check_common()
        if not isinstance(self.schedule, Schedule):
            raise InputError("schedule must be a selfright Schedule")
        if len(self.axes) > MAX_AXES:
            raise InputError(f"--vary may be given at most {MAX_AXES} times, got {len(self.axes)}")
        keys = tuple(a.key for a in self.axes)
        if len(set(keys)) != len(keys):
            raise InputError(f"--vary: the keys must differ, got {', '.join(keys)}")
        for key in keys:
            key_targets(self.schedule, key)
        object.__setattr__(self, "grid_keys", keys)
        if not self.schedule_source:
            object.__setattr__(self, "schedule_source", schedule_text(self.schedule))
        self._check_trial_budget()
        ranges = _servo_ranges(self.robot)
        schedules = []
        for combo in itertools.product(*(a.values for a in self.axes)):
            pairs = tuple(zip(keys, combo, strict=True))
            s = with_values(self.schedule, pairs)
            try:
                check_schedule(s, ranges)
            except InputError as exc:
                where = ", ".join(f"{k}={v:g}" for k, v in pairs)
                raise InputError(f"--vary {where}: {exc}" if pairs else str(exc)) from None
            if schedule_span(s) + self.hold > 600.0:
                raise InputError(
                    f"--vary {', '.join(f'{k}={v:g}' for k, v in pairs)}: the schedule lasts "
                    f"{schedule_span(s):g} s; with --hold-s at most 600 s"
                )
            schedules.append(s)
        object.__setattr__(self, "_schedules", tuple(schedules))

    def grid(self) -> dict[str, tuple[float, ...]]:
        """The axes by key (SI: rad, rad/s, s, Hz or periods), in the order of the axes."""
        return {a.key: tuple(v * grid_factor(a.key) for v in a.values) for a in self.axes}

    def cells(self) -> tuple[Cell, ...]:
        """The cells, the first axis outer; theta and omega are 0, the keys in SI."""
        out: list[Cell] = []
        for combo in itertools.product(*self.grid().values()):
            out.append(
                Cell(
                    index=len(out),
                    theta_left=0.0,
                    theta_right=0.0,
                    omega_left=0.0,
                    omega_right=0.0,
                    keys=tuple(zip(self.grid_keys, combo, strict=True)),
                )
            )
        return tuple(out)

    def cell_schedule(self, cell: Cell) -> Schedule:
        """The schedule of ``cell``: the base schedule with its grid values.

        Parameters
        ----------
        cell : Cell
        """
        return self._schedules[cell.index]

    def trial_spec(self, cell: Cell, seed: int) -> TrialSpec:
        """A trial of ``cell``: its schedule for its span plus :attr:`hold` at most.

        Parameters
        ----------
        cell : Cell
        seed : int
        """
        s = self.cell_schedule(cell)
        return TrialSpec.scheduled(s, seed, self.variation, schedule_span(s) + self.hold)

    def grid_document(self) -> dict[str, object]:
        """The grid's entries of the configuration document: ``grid`` (each axis in its
        key's unit), ``cells`` (each cell's values) and ``schedule`` (the base schedule's
        name, text and its SHA-256)."""
        return {
            "grid": {a.key: list(a.values) for a in self.axes},
            "cells": [[grid_value(k, v) for k, v in c.keys] for c in self.cells()],
            "schedule": {
                "name": self.schedule.name,
                "text": self.schedule_source,
                "sha256": hashlib.sha256(self.schedule_source.encode()).hexdigest(),
            },
        }


def schedule_sweep(
    morphology: SweepRobot,
    schedule: Schedule,
    axes: Sequence[VaryAxis],
    *,
    trials_per_cell: int | None = None,
    root_seed: int = 0,
    variation: Variation | None = None,
    hold: float = HOLD,
    schedule_source: str = "",
) -> ScheduleConfig:
    """The sweep of ``schedule``'s parameters on ``morphology`` (module docstring).

    Parameters
    ----------
    morphology : Morphology or AssemblyRobot
    schedule : Schedule
    axes : sequence of VaryAxis
        One or two axes (:func:`parse_schedule_axis`).
    trials_per_cell : int, optional
        Default 3.
    root_seed : int
    variation : Variation, optional
        Default: the robot's own.
    hold : float
        Simulated time after the schedule's span, at most (s).
    schedule_source : str
        The schedule file's text, recorded in the configuration document.
    """
    return ScheduleConfig(
        morphology=morphology,
        schedule=schedule,
        axes=tuple(axes),
        trials_per_cell=3 if trials_per_cell is None else trials_per_cell,
        root_seed=root_seed,
        variation=variation,  # type: ignore[arg-type]
        hold=hold,
        schedule_source=schedule_source,
    )


def schedule_ranges(morphology: SweepRobot) -> Mapping[str, tuple[float, float]]:
    """Each servo variable of ``morphology`` and its command range (rad).

    Parameters
    ----------
    morphology : Morphology or AssemblyRobot
    """
    return _servo_ranges(sim_robot(morphology))
