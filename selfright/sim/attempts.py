"""Attempts until righted: a feedback controller on a simulated IMU (docs/attempts.md).

A trial under an :class:`AttemptController` runs this loop, decided anew at every IMU sample
that reaches the controller (:mod:`selfright.sim.imu`):

1. **Detect** that the robot is overturned: the measured dorsal axis lies within
   ``overturned_cone`` of straight down. The ``background`` motions (a leg that keeps
   swinging) start then; the first attempt ``first_delay`` later.
2. **Attempt**: run the ``attempt`` schedule (one wing open-close cycle, say) from the
   attempt's start, as the policy adapts it (:class:`AttemptPolicy`).
3. **Settle**: after the attempt's motions end, wait until every measured gyro axis stays
   below ``settle_rate`` for ``settle_window``, or until the attempt's ``period`` has passed
   since it started, whichever comes first.
4. **Check**: upright (the measured dorsal axis within ``upright_cone`` of +Z) ends the trial
   as righted; else the next attempt starts at once, up to ``max_attempts`` attempts and as
   long as ``max_time`` has not passed since the first attempt started.

The trials of a batch run together through ``mujoco.rollout`` in segments of one IMU period
(the first segment ends at the first sample's delivery): each segment's commands come from
each trial's own controller state, so a trial does not depend on the batch. Every step's
commands are kept, so that the recordings (:class:`~selfright.sim.trial.TrialResult`) show
what the servos were told.

Angles in rad, times in s, energies in J.
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from dataclasses import dataclass, field, fields
from typing import Any

import mujoco
import mujoco.rollout
import numpy as np

from selfright.errors import InputError, check_positive_int, check_range
from selfright.sim.imu import ImuModel, ImuStream, dorsal_up
from selfright.sim.model import DEFAULT_OPTIONS, SimOptions, build_model, model_hash
from selfright.sim.rollout import (
    FRAME_RATE,
    FULLPHYSICS,
    RobotLike,
    TrialPlan,
    _health,
    _healthy,
    _penetration_corners,
    _record,
    _robot,
    plan_trial,
    settle,
)
from selfright.sim.schedule import (
    Cycle,
    Hold,
    Schedule,
    Timing,
    sequence_commands,
    sequence_window,
)
from selfright.sim.trial import TrialResult, TrialSpec
from selfright.trials.spec import Variation
from selfright.units import DEG

POLICIES = ("repeat", "alternate", "escalate", "random-phase")
"""The attempt policies (docs/attempts.md)."""
POLICY_STREAM = 0xA77E
"""Second entropy word of the random-phase policy's stream: ``default_rng([seed, it])``."""


@dataclass(frozen=True)
class AttemptPolicy:
    """How each attempt differs from the last (docs/attempts.md).

    * ``repeat``: every attempt is the attempt schedule as it is;
    * ``alternate``: odd attempts (1st, 3rd, ...) scale the second of ``variables`` by
      ``1 - asymmetry``, even ones the first: the larger opening alternates between sides;
    * ``escalate``: attempt k (from 0) scales the angles of ``variables`` by
      ``min(1, start_scale + k step_scale)``;
    * ``random-phase``: each attempt's motions of ``variables`` start ``U(0, phase_window)``
      late, drawn per attempt and variable from the trial's seed (the phase between those
      appendages and the others, the background's included, varies).

    Attributes
    ----------
    kind : str
        One of :data:`POLICIES`.
    variables : tuple of str
        The servo variables the policy changes; empty: the robot's two openings
        (``alternate``) or every variable of the attempt (the others).
    asymmetry : float
        ``alternate``: in (0, 1].
    start_scale, step_scale : float
        ``escalate``: the first attempt's scale in (0, 1] and its increase per attempt, >= 0.
    phase_window : float
        ``random-phase``: s, in [0, 10].
    """

    kind: str = "repeat"
    variables: tuple[str, ...] = ()
    asymmetry: float = 0.5
    start_scale: float = 0.6
    step_scale: float = 0.2
    phase_window: float = 0.4

    def __post_init__(self) -> None:
        if self.kind not in POLICIES:
            raise InputError(f"policy must be one of {', '.join(POLICIES)}, got {self.kind!r}")
        check_range("policy asymmetry", self.asymmetry, 0.0, 1.0, lo_open=True)
        check_range("policy start_scale", self.start_scale, 0.0, 1.0, lo_open=True)
        check_range("policy step_scale", self.step_scale, 0.0, 1.0)
        check_range("policy phase_window", self.phase_window, 0.0, 10.0, unit="s")
        if self.kind == "alternate" and len(self.variables) not in (0, 2):
            raise InputError("policy alternate takes two variables (left, right)")


@dataclass(frozen=True)
class AttemptController:
    """An attempt controller: what an attempt is, how it repeats, and its IMU (docs/attempts.md).

    Attributes
    ----------
    attempt : Schedule
        One attempt's motions, timed from the attempt's start.
    period : float
        The longest an attempt lasts, its motions and its settling wait together (s), > 0.
    max_attempts : int
        N, >= 1.
    max_time : float
        T: no attempt starts later than this after the first one started (s), > 0.
    background : Schedule or None
        Motions that run from the moment the robot is found overturned, whatever the
        attempts do (a swinging leg); their variables must differ from the attempt's.
    first_delay : float
        From detection to the first attempt (s), >= 0.
    policy : AttemptPolicy
    imu : ImuModel
    settle_rate : float
        Settled: every measured gyro axis below this (rad/s), >= 0 (0: never settled early).
    settle_window : float
        ... for this long (s), >= 0.
    overturned_cone, upright_cone : float
        Cones of the measured dorsal axis about -Z and +Z (rad), in (0, pi/2].
    """

    attempt: Schedule
    period: float
    max_attempts: int = 5
    max_time: float = 10.0
    background: Schedule | None = None
    first_delay: float = 0.0
    policy: AttemptPolicy = AttemptPolicy()
    imu: ImuModel = ImuModel()
    settle_rate: float = 0.2
    settle_window: float = 0.2
    overturned_cone: float = 60.0 * DEG
    upright_cone: float = 30.0 * DEG

    def __post_init__(self) -> None:
        if not isinstance(self.attempt, Schedule) or not self.attempt.motions:
            raise InputError("the attempt must be a schedule that moves at least one variable")
        check_range("period", self.period, 0.0, 600.0, lo_open=True, unit="s")
        check_positive_int("max_attempts", self.max_attempts, lo=1, hi=1000)
        check_range("max_time", self.max_time, 0.0, 3600.0, lo_open=True, unit="s")
        check_range("first_delay", self.first_delay, 0.0, 600.0, unit="s")
        check_range("settle_rate", self.settle_rate, 0.0, 100.0, unit="rad/s")
        check_range("settle_window", self.settle_window, 0.0, 60.0, unit="s")
        for name in ("overturned_cone", "upright_cone"):
            check_range(name, getattr(self, name), 0.0, math.pi / 2, lo_open=True, unit="rad")
        if self.background is not None:
            shared = set(self.background.variables) & set(self.attempt.variables)
            if shared:
                raise InputError(f"background and attempt both move {sorted(shared)[0]}")

    @property
    def horizon(self) -> float:
        """The longest a trial can run after detection (s)."""
        return self.first_delay + self.max_time + self.period

    def combined(self) -> Schedule:
        """The attempt's and the background's motions as one schedule (for checks and plans)."""
        motions = self.attempt.motions + (
            () if self.background is None else self.background.motions
        )
        return Schedule(motions, self.attempt.variation, name=self.attempt.name)


@dataclass(frozen=True)
class AttemptRecord:
    """One attempt of a trial (docs/attempts.md).

    Attributes
    ----------
    index : int
        From 1.
    t_start, t_end : float
        Its start and the moment it was judged (s from the trial's start).
    settled : bool
        Judged on settling (else at the end of its period).
    righted : bool
        The robot was upright when judged.
    amplitude_scales : dict of str to float
        The policy's scale of each attempt variable.
    delays : dict of str to float
        The policy's extra delay of each attempt variable (s).
    """

    index: int
    t_start: float
    t_end: float
    settled: bool
    righted: bool
    amplitude_scales: dict[str, float]
    delays: dict[str, float]

    def to_json(self) -> dict[str, Any]:
        """The record with degrees nowhere and times in s (JSON-ready)."""
        return {
            "index": self.index,
            "t_start_s": self.t_start,
            "t_end_s": self.t_end,
            "settled": self.settled,
            "righted": self.righted,
            "amplitude_scales": dict(self.amplitude_scales),
            "delays_s": dict(self.delays),
        }


@dataclass(frozen=True)
class AttemptTrial:
    """A trial under an attempt controller: its attempts and outcome (docs/attempts.md).

    Attributes
    ----------
    seed : int
    attempts : tuple of AttemptRecord
    righted : bool
    attempts_to_right : int or None
        The index of the attempt that righted the robot.
    time_to_right : float or None
        From the first attempt's start to the judgement of the righting attempt (s).
    t_detect : float or None
        When the controller found the robot overturned (s); None: never.
    actuator_work : float
        Integral of ``sum |torque x joint speed|`` over every servo (J).
    mode : str or None
        How the righting attempt turned the body (:func:`righting_mode`): ``roll`` or
        ``pitch``; None without righting.
    result : TrialResult
        The recordings; its spec's schedule is the controller's combined schedule, its
        ``wing_command`` what the controller commanded.
    """

    seed: int
    attempts: tuple[AttemptRecord, ...]
    righted: bool
    attempts_to_right: int | None
    time_to_right: float | None
    t_detect: float | None
    actuator_work: float
    mode: str | None
    result: TrialResult = field(repr=False)

    @property
    def error(self) -> str | None:
        """The trial's health error, or None."""
        return self.result.error

    def to_json(self) -> dict[str, Any]:
        """The trial's outputs (JSON-ready; times in s, work in J)."""
        return {
            "seed": self.seed,
            "righted": self.righted,
            "attempts_to_right": self.attempts_to_right,
            "time_to_right_s": self.time_to_right,
            "t_detect_s": self.t_detect,
            "n_attempts": len(self.attempts),
            "actuator_work_J": self.actuator_work,
            "mode": self.mode,
            "error": self.error,
            "attempts": [a.to_json() for a in self.attempts],
        }


def righting_mode(turn: np.ndarray) -> str:
    """``roll`` or ``pitch``: the body axis about which the body turned most (docs/attempts.md).

    ``turn`` is the body's rotation integrated along its path, in its own frame: the integral
    of the body-frame angular velocity (:func:`body_turn` for a pose series). A roll turns
    more about the fore-aft axis x_B than about the lateral axis y_B, a pitch the other way;
    a pitch up and back down cancels, and a yaw about the dorsal axis counts for neither.

    Parameters
    ----------
    turn : array_like, shape (3,)
        Integrated body-frame rotation (rad).
    """
    v = np.asarray(turn, dtype=float)
    return "roll" if abs(v[0]) >= abs(v[1]) else "pitch"


def body_turn(quat: np.ndarray) -> np.ndarray:
    """The body-frame rotation integrated along a pose series, shape (3,) (rad).

    The sum over consecutive samples of the rotation vector of ``q_i^-1 q_(i+1)``: the
    integral of the body-frame angular velocity, to the samples' resolution.

    Parameters
    ----------
    quat : array_like, shape (n, 4)
        Scalar-first orientations, n >= 1.
    """
    q = np.asarray(quat, dtype=float).reshape(-1, 4)
    if len(q) < 2:
        return np.zeros(3)
    a, b = q[:-1], q[1:]
    w = np.sum(a * b, axis=1)  # scalar part of conj(a) b
    v = a[:, :1] * b[:, 1:] - b[:, :1] * a[:, 1:] - np.cross(a[:, 1:], b[:, 1:])
    sign = np.where(w < 0, -1.0, 1.0)[:, None]
    w, v = np.abs(w), v * sign
    norm = np.linalg.norm(v, axis=1)
    angle = 2.0 * np.arctan2(norm, w)
    with np.errstate(invalid="ignore", divide="ignore"):
        scale = np.where(norm > 1e-15, angle / np.where(norm > 1e-15, norm, 1.0), 2.0)
    return (v * scale[:, None]).sum(axis=0)


def check_controller(m: RobotLike, controller: AttemptController, options: SimOptions) -> None:
    """Check a controller against a robot: its variables, policy variables and angle ranges.

    Parameters
    ----------
    m : Morphology or Robot
    controller : AttemptController
    options : SimOptions

    Raises
    ------
    InputError
        One line naming the variable.
    """
    from selfright.sim.schedule import check_schedule

    robot = _robot(m, options)
    ranges = {s.joint: s.ctrl_range for s in robot.servos}
    check_schedule(controller.combined(), ranges)
    for v in controller.policy.variables:
        if v not in ranges:
            raise InputError(
                f"policy variable {v!r} names no servo variable of the robot "
                f"(has: {', '.join(sorted(ranges))})"
            )


def _policy_variables(robot: Any, controller: AttemptController) -> tuple[str, ...]:
    policy = controller.policy
    if policy.variables:
        return policy.variables
    if policy.kind == "alternate":
        return tuple(robot.servo(name).joint for name in robot.openings)
    return controller.attempt.variables


def attempt_timings(
    controller: AttemptController,
    *,
    variables: tuple[str, ...],
    base: dict[str, Timing],
    k: int,
    rng: np.random.Generator,
) -> dict[str, Timing]:
    """Each attempt variable's timing in attempt ``k`` (from 0) under the policy.

    Parameters
    ----------
    controller : AttemptController
    variables : tuple of str
        The variables the policy changes.
    base : dict of str to Timing
        The trial's own timing of each variable (its variation, docs/schedules.md).
    k : int
    rng : numpy.random.Generator
        The random-phase stream (drawn from only by that policy, one value per variable of
        ``variables`` per attempt, in their order).
    """
    policy = controller.policy
    scale = dict.fromkeys(controller.attempt.variables, 1.0)
    delay = dict.fromkeys(controller.attempt.variables, 0.0)
    if policy.kind == "alternate":
        lesser = variables[1] if k % 2 == 0 else variables[0]
        scale[lesser] = 1.0 - policy.asymmetry
    elif policy.kind == "escalate":
        for v in variables:
            scale[v] = min(1.0, policy.start_scale + k * policy.step_scale)
    elif policy.kind == "random-phase":
        for v, u in zip(
            variables, rng.uniform(0.0, policy.phase_window, len(variables)), strict=True
        ):
            delay[v] = float(u)
    out = {}
    for v in controller.attempt.variables:
        own = base.get(v, Timing())
        out[v] = Timing(
            own.delay + delay.get(v, 0.0), own.speed_scale, own.amplitude_scale * scale.get(v, 1.0)
        )
    return out


def check_controller_variables(robot: Any, controller: AttemptController) -> None:
    """Check that the policy's variables are moved by the attempt (one line naming them).

    Parameters
    ----------
    robot : Robot
    controller : AttemptController
    """
    moved = controller.attempt.variables
    for v in _policy_variables(robot, controller):
        if v not in moved:
            raise InputError(
                f"policy variable {v!r} is not moved by the attempt (moves: {', '.join(moved)})"
            )


@dataclass(frozen=True)
class _CommandedPlan(TrialPlan):
    """A trial plan whose commands are the ones a controller gave, step by step."""

    table: np.ndarray = field(default_factory=lambda: np.zeros((1, 0)))  # (n_steps, nu) rad
    dt: float = 0.001  # s

    def controls(self, t: np.ndarray) -> np.ndarray:
        """Every actuator's command (rad) at times ``t`` (s), shape (n, nu): the step's.

        Parameters
        ----------
        t : ndarray, shape (n,)
        """
        k = np.clip(np.round(np.asarray(t) / self.dt).astype(int), 0, len(self.table) - 1)
        return self.table[k]


@dataclass(frozen=True)
class _Steps:
    """The step counts of a batch under a controller."""

    dt: float  # s
    sample: int  # steps per IMU sample
    latency: int  # steps of latency
    every: int  # steps per recorded frame


@dataclass
class _Controlled:
    """One trial while its batch runs: the plan, the controller's state and the recordings."""

    plan: TrialPlan
    controller: AttemptController
    imu: ImuStream
    rng: np.random.Generator
    variables: tuple[str, ...]
    current: np.ndarray
    phase: str = "detect"  # detect, wait, attempt, done
    t_detect: float | None = None
    t_first: float | None = None
    t_attempt: float = 0.0
    t_motion_end: float = 0.0
    calm_since: float | None = None
    timings: dict[str, Timing] = field(default_factory=dict)
    turn: np.ndarray = field(default_factory=lambda: np.zeros(3))  # rad, body frame
    upright_seen: bool = False
    records: list[AttemptRecord] = field(default_factory=list)
    mode: str | None = None
    work: float = 0.0
    error: str | None = None
    samples: list[tuple[np.ndarray, np.ndarray]] = field(default_factory=list)
    tables: list[np.ndarray] = field(default_factory=list)
    frames: list[np.ndarray] = field(default_factory=list)
    sensors: list[np.ndarray] = field(default_factory=list)
    _torque_cols: np.ndarray = field(default_factory=lambda: np.zeros(0, dtype=int))  # sensordata
    _dofs: np.ndarray = field(default_factory=lambda: np.zeros(0, dtype=int))  # state columns

    @property
    def done(self) -> bool:
        return self.phase == "done"

    def measure(self, states: np.ndarray) -> None:
        """Take IMU samples of true states (n, nstate), in order."""
        nq = self.plan.model.nq
        q, w = self.imu.measure(states[:, 4:8], states[:, 1 + nq + 3 : 1 + nq + 6])
        self.samples.extend(zip(q, w, strict=True))

    def start_attempt(self, t: float) -> None:
        c = self.controller
        k = len(self.records)
        self.timings = attempt_timings(
            c, variables=self.variables, base=self.plan.timings, k=k, rng=self.rng
        )
        ends = [
            sequence_window(c.attempt.sequence(v), self.timings[v])[1] for v in c.attempt.variables
        ]
        moving = [e for e in ends if e is not None]
        self.t_attempt, self.phase, self.calm_since = t, "attempt", None
        self.turn, self.upright_seen = np.zeros(3), False
        self.t_motion_end = t + (max(moving) if moving else 0.0)
        self.t_first = t if self.t_first is None else self.t_first

    def decide(self, t: float, ts: float) -> None:
        """The controller's step at time ``t`` with the sample taken at ``ts`` (s)."""
        c = self.controller
        q, w = self.samples[-1]
        up = float(dorsal_up(q))
        if self.phase == "detect":
            if up <= -math.cos(c.overturned_cone):
                self.t_detect, self.phase = t, "wait"
            elif t >= c.max_time:
                self.phase = "done"
                return
        if self.phase == "wait":
            assert self.t_detect is not None
            if t >= self.t_detect + c.first_delay - 1e-9:
                self.start_attempt(t)
            return
        if self.phase != "attempt":
            return
        calm = bool(np.all(np.abs(w) < c.settle_rate))
        self.calm_since = (self.calm_since if self.calm_since is not None else ts) if calm else None
        settled = (
            self.calm_since is not None
            and ts >= self.t_motion_end
            and ts - max(self.calm_since, self.t_motion_end) >= c.settle_window - 1e-9
        )
        if settled or t >= self.t_attempt + c.period - 1e-9:
            self.judge(t, settled, up >= math.cos(c.upright_cone))

    def judge(self, t: float, settled: bool, righted: bool) -> None:
        """End the current attempt at ``t``: record it, then stop or start the next."""
        c = self.controller
        scales = {v: tm.amplitude_scale for v, tm in self.timings.items()}
        base = self.plan.timings
        delays = {v: tm.delay - base.get(v, Timing()).delay for v, tm in self.timings.items()}
        index = len(self.records) + 1
        self.records.append(
            AttemptRecord(index, self.t_attempt, t, settled, righted, scales, delays)
        )
        assert self.t_first is not None
        if righted:
            self.mode = righting_mode(self.turn)
            self.phase = "done"
        elif index < c.max_attempts and t < self.t_first + c.max_time - 1e-9:
            self.start_attempt(t)
        else:
            self.phase = "done"

    def segment_controls(self, t: np.ndarray) -> np.ndarray:
        """The commands (n, nu) of the steps at times ``t`` (s) from the controller's state."""
        c = self.controller
        out = np.zeros((len(t), self.plan.model.nu))
        for v, a in self.plan.servo_actuators:
            if c.background is not None and v in c.background.variables:
                if self.t_detect is not None:
                    seq = c.background.sequence(v)
                    out[:, a] = sequence_commands(seq, t - self.t_detect, self.plan.timings[v])
            elif self.phase == "attempt" and v in self.timings:
                seq = c.attempt.sequence(v)
                out[:, a] = sequence_commands(seq, t - self.t_attempt, self.timings[v])
        return out

    def record(
        self,
        out: np.ndarray,
        sens: np.ndarray,
        healthy: bool,
        k0: int,
        control: np.ndarray,
        steps: _Steps,
        corners: np.ndarray,
    ) -> None:
        """Keep a segment from step ``k0``: states ``out`` (n, nstate), sensors ``sens``
        (n, nsensordata) under ``control`` (n, nu); take its IMU samples, add its work."""
        model, dt, every = self.plan.model, steps.dt, steps.every
        n = len(out)
        state0 = self.current
        err = None if healthy else _health(model, corners, out, k0 * dt, dt)
        k = k0 + np.arange(n)
        # Work: sensors of a step belong to the state it starts from.
        before = np.vstack([state0[None], out[:-1]])
        self.work += dt * float(np.abs(sens[:, self._torque_cols] * before[:, self._dofs]).sum())
        if self.phase == "attempt" and not self.upright_seen:
            # The mode's turn: body rates integrated from the attempt's start to upright.
            up = dorsal_up(out[:, 4:8]) >= math.cos(self.controller.upright_cone)
            last = int(np.argmax(up)) + 1 if np.any(up) else n
            nq = model.nq
            self.turn += dt * before[:last, 1 + nq + 3 : 1 + nq + 6].sum(axis=0)
            self.upright_seen = bool(np.any(up))
        self.tables.append(control)
        self.sensors.append(sens[k % every == 0])
        self.frames.append(out[(k + 1) % every == 0])
        taken = (k + 1) % steps.sample == 0
        if err is None and np.any(taken):
            self.measure(out[taken])
        self.current = out[-1].copy()
        if err is not None:
            self.error, self.phase = err, "done"

    def result(self, mhash: str, steps: _Steps, corners: np.ndarray) -> AttemptTrial:
        """The trial's outputs and recordings; ``corners`` (k, 3) are the base geom's points
        in B (m)."""
        model = self.plan.model
        end = sum(len(t) for t in self.tables)
        if self.tables and end % steps.every != 0:
            self.frames.append(self.current[None])
        table = np.vstack(self.tables) if self.tables else np.zeros((1, model.nu))
        states = np.vstack([self.plan.state0[None]] + self.frames)
        sensors = np.vstack(self.sensors + [_final_sensors(model, states[-1], table[-1])])
        last = self.records[-1].t_end if self.records else 0.0
        t_start = self.t_first if self.t_first is not None else 0.0
        plan = _CommandedPlan(
            **{f.name: getattr(self.plan, f.name) for f in fields(TrialPlan)},
            table=table,
            dt=steps.dt,
        )
        plan = _replace_window(plan, t_start, max(t_start, min(self.t_motion_end, last)))
        at_rest = bool(self.records and self.records[-1].settled)
        res = _record(plan, states, sensors, self.error, at_rest, mhash, corners)
        righted = bool(self.records and self.records[-1].righted) and self.error is None
        return AttemptTrial(
            seed=self.plan.spec.seed,
            attempts=tuple(self.records),
            righted=righted,
            attempts_to_right=len(self.records) if righted else None,
            time_to_right=last - t_start if righted else None,
            t_detect=self.t_detect,
            actuator_work=self.work,
            mode=self.mode if righted else None,
            result=res,
        )


def _replace_window(plan: _CommandedPlan, t_start: float, t_end: float) -> _CommandedPlan:
    from dataclasses import replace

    return replace(plan, t_open_start=t_start, t_open_end=t_end)


def _final_sensors(model: mujoco.MjModel, state: np.ndarray, ctrl: np.ndarray) -> np.ndarray:
    """The model's sensors (1, nsensordata) at one state under ``ctrl``."""
    data = mujoco.MjData(model)
    mujoco.mj_setState(model, data, state, FULLPHYSICS)
    data.ctrl[:] = ctrl
    mujoco.mj_forward(model, data)
    return data.sensordata[None].copy()


def _servo_columns(model: mujoco.MjModel) -> tuple[np.ndarray, np.ndarray]:
    """Sensordata columns of every actuator's force sensor, and the state columns of the
    joint speeds they act on (each actuator once)."""
    cols, dofs = [], []
    for a in range(model.nu):
        for i in range(model.nsensor):
            if (
                model.sensor_type[i] == mujoco.mjtSensor.mjSENS_ACTUATORFRC
                and model.sensor_objid[i] == a
            ):
                cols.append(int(model.sensor_adr[i]))
                joint = int(model.actuator_trnid[a, 0])
                dofs.append(1 + model.nq + int(model.jnt_dofadr[joint]))
                break
    return np.array(cols, dtype=int), np.array(dofs, dtype=int)


def _start(
    m: RobotLike,
    controller: AttemptController,
    seed: int,
    variation: Variation,
    options: SimOptions,
    base: mujoco.MjModel,
) -> _Controlled:
    """A trial of ``controller`` before its first segment: plan, IMU sample at t = 0."""
    spec = TrialSpec.scheduled(controller.combined(), seed, variation, controller.horizon)
    plan = plan_trial(m, spec, options, base)
    cols, dofs = _servo_columns(plan.model)
    trial = _Controlled(
        plan=plan,
        controller=controller,
        imu=ImuStream(controller.imu, seed),
        rng=np.random.default_rng([seed, POLICY_STREAM]),
        variables=_policy_variables(_robot(m, options), controller),
        current=plan.state0.copy(),
        _torque_cols=cols,
        _dofs=dofs,
    )
    trial.measure(plan.state0[None])
    return trial


def run_attempts(
    m: RobotLike,
    controller: AttemptController,
    seeds: Sequence[int],
    *,
    variation: Variation,
    n_threads: int = 1,
    frame_rate: float = FRAME_RATE,
    options: SimOptions = DEFAULT_OPTIONS,
) -> list[AttemptTrial]:
    """Run trials under an attempt controller, batched through ``mujoco.rollout`` (docs/attempts.md).

    Parameters
    ----------
    m : Morphology or Robot
        The robot (docs/robots.md).
    controller : AttemptController
        Its schedules' variables must be servo variables of ``m``, within their ranges; the
        policy's variables must be moved by the attempt.
    seeds : sequence of int
        One trial per seed: its variation, its IMU's noise and bias, its policy's draws.
    variation : Variation
        The trials' variation (docs/simulation.md).
    n_threads : int
        Rollout threads, >= 1.
    frame_rate : float
        Recording rate (frames/s), in [100, 1 / timestep].
    options : SimOptions

    Returns
    -------
    list of AttemptTrial
        In the order of ``seeds``; a trial depends only on its own seed, never on the batch
        or ``n_threads``.
    """
    n_threads = check_positive_int("n_threads", n_threads, lo=1, hi=256)
    dt = options.timestep
    frame_rate = check_range("frame_rate", frame_rate, 100.0, 1.0 / dt, unit="frames/s")
    robot = _robot(m, options)
    check_controller(robot, controller, options)
    check_controller_variables(robot, controller)
    seeds = [check_positive_int("seed", s, lo=0) for s in seeds]
    if not seeds:
        return []
    steps = _Steps(
        dt=dt,
        sample=max(1, int(round(1.0 / (controller.imu.rate * dt)))),
        latency=int(round(controller.imu.latency / dt)),
        every=max(1, int(round(1.0 / (frame_rate * dt)))),
    )
    base = build_model(m, options)
    trials = [_start(m, controller, s, variation, options, base) for s in seeds]
    error = settle(m, options).error
    if error is not None:
        for tr in trials:
            tr.error, tr.phase = error, "done"
    corners = _penetration_corners(m, options)
    if error is None:
        _run_controlled(base, trials, steps, corners, n_threads)
    mhash = model_hash(m, options)
    return [tr.result(mhash, steps, corners) for tr in trials]


def _run_controlled(
    base: mujoco.MjModel,
    trials: list[_Controlled],
    steps: _Steps,
    corners: np.ndarray,
    n_threads: int,
) -> None:
    """Run every trial to its end, one IMU period per segment, all at once per segment.

    The controller decides at the steps where a sample arrives (``latency + i sample``);
    each decision uses the latest sample that has arrived.
    """
    dt = steps.dt
    datas = [mujoco.MjData(base) for _ in range(n_threads)]
    active = list(trials)
    k = 0
    with mujoco.rollout.Rollout(nthread=n_threads if n_threads > 1 else 0) as pool:
        while active:
            if k >= steps.latency and (k - steps.latency) % steps.sample == 0:
                ts = (k - steps.latency) * dt
                for tr in active:
                    tr.decide(k * dt, ts)
                active = [tr for tr in active if not tr.done]
                if not active:
                    break
            k1 = steps.latency if k < steps.latency else k + steps.sample
            t = np.arange(k, k1) * dt
            control = np.stack([tr.segment_controls(t) for tr in active])
            state0 = np.stack([tr.current for tr in active])
            out, sens = pool.rollout([tr.plan.model for tr in active], datas, state0, control)
            healthy = _healthy(base, corners, out, k * dt, dt)
            for j, tr in enumerate(active):
                tr.record(out[j], sens[j], bool(healthy[j]), k, control[j], steps, corners)
            active = [tr for tr in active if not tr.done]
            k = k1


def open_close(amplitude: float, frequency: float) -> Cycle:
    """One open-close cycle ``0 -> amplitude -> 0`` at ``frequency`` (docs/attempts.md).

    Parameters
    ----------
    amplitude : float
        rad, >= 0.
    frequency : float
        Hz: the cycle lasts ``1 / frequency``.
    """
    half = 0.5 * amplitude
    return Cycle(half, frequency, phase=-math.pi / 2, offset=half, count=1.0)


def cycling_protocol(
    wings: Sequence[str],
    leg: str | None,
    *,
    wing_amplitude: float,
    leg_amplitude: float,
    openings: int = 5,
    period: float = 2.0,
    wing_frequency: float = 2.0,
    leg_frequency: float = 2.5,
) -> Schedule:
    """The leg-assisted robot's open-loop protocol as one schedule (docs/leg-robot.md).

    Each wing variable opens and closes (:func:`open_close` at ``wing_frequency``) once per
    ``period``, ``openings`` times; the leg swings ``leg_amplitude sin(2 pi f t)`` from the
    start for the whole trial; with the leg moving, the first opening waits one leg cycle.

    Parameters
    ----------
    wings : sequence of str
        The wing variables.
    leg : str or None
        The leg variable (None: no leg).
    wing_amplitude, leg_amplitude : float
        rad, >= 0.
    openings : int
        >= 1.
    period : float
        s, at least one wing cycle.
    wing_frequency, leg_frequency : float
        Hz.
    """
    check_positive_int("openings", openings, lo=1, hi=1000)
    cycle = 1.0 / wing_frequency
    check_range("period", period, cycle, 600.0, unit="s")
    moving = leg is not None and leg_amplitude > 0
    delay = 1.0 / leg_frequency if moving else 0.0
    attempt: tuple[Cycle | Hold, ...] = (open_close(wing_amplitude, wing_frequency),)
    if period > cycle:
        attempt += (Hold(period - cycle),)
    first = (Hold(delay),) if delay > 0 else ()
    wing_seq = first + attempt * (openings - 1) + attempt[:1]
    motions = [(w, wing_seq) for w in wings]
    if moving:
        assert leg is not None
        count = (delay + openings * period) * leg_frequency
        motions.append((leg, (Cycle(leg_amplitude, leg_frequency, count=count),)))
    name = f"wings {wing_amplitude / DEG:g} deg, leg {leg_amplitude / DEG:g} deg"
    return Schedule(tuple(motions), name=name)


def summary(trials: Sequence[AttemptTrial]) -> dict[str, Any]:
    """A batch's summary (docs/attempts.md): counts, P_right, means over the righted trials.

    ``p_right`` is the fraction of healthy trials righted; ``p_right_per_attempt`` the mean,
    over healthy trials, of righting attempts (0 or 1) divided by the trial's attempts (the
    leg-assisted robot's study's self-righting probability, docs/leg-robot.md).

    Parameters
    ----------
    trials : sequence of AttemptTrial
    """
    ok = [t for t in trials if t.error is None]
    righted = [t for t in ok if t.righted]
    per_attempt = [(1.0 if t.righted else 0.0) / max(1, len(t.attempts)) for t in ok]

    def mean(values: list[float]) -> float | None:
        return float(np.mean(values)) if values else None

    return {
        "n_trials": len(trials),
        "n_errors": len(trials) - len(ok),
        "n_righted": len(righted),
        "p_right": len(righted) / len(ok) if ok else None,
        "p_right_per_attempt": mean(per_attempt),
        "mean_attempts_to_right": mean([float(t.attempts_to_right or 0) for t in righted]),
        "mean_time_to_right_s": mean([float(t.time_to_right or 0.0) for t in righted]),
        "mean_actuator_work_J": mean([t.actuator_work for t in ok]),
        "n_roll": sum(t.mode == "roll" for t in righted),
        "n_pitch": sum(t.mode == "pitch" for t in righted),
    }
