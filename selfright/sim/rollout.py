"""Simulated trials: settle, open the wings, record, check health (docs/simulation.md).

A trial runs in three parts.

1. **Settling** (once per morphology and :class:`~selfright.sim.model.SimOptions`, cached):
   the robot is placed exactly upside down (rotated by 180 deg about x) with its shell 1 mm
   above the ground and released with the wings held closed. For the first 1.5 s a viscous
   drag on the free joint (:data:`SETTLE_DRAG`) damps the rocking of the shell, which the
   contact alone hardly damps; 0.5 s without drag follow, so that the contacts settle under
   the trial's own dynamics. The robot must then be at rest (:data:`REST_SPEED`); its
   velocities are set to zero, its heading to 0 and its position to the origin.
2. **Variation** (:class:`~selfright.trials.spec.Variation`): the settled pose is rotated by
   small pitch, roll (about the body axes) and yaw (about the vertical) angles about the CoM and
   lowered back onto the ground; friction is scaled; each servo's start is delayed and its speed
   scaled. All draws come from ``numpy.random.default_rng(seed)``.
3. **Opening**: the wings follow their trapezoidal commands
   (:func:`selfright.models.opening.opening_angle`), precomputed for every step, through
   MuJoCo's native batched rollout (``mujoco.rollout``), in segments of
   :data:`SEGMENT_DURATION`. After each segment, a trial stops when it is at rest (every body
   speed below :data:`REST_SPEED` for :data:`REST_WINDOW` after the commands ended) or when
   ``duration`` has passed since the opening started (its last segment ends there). Segments
   start from the recorded state with zero solver warm start, so a trial's trajectory depends
   only on its own spec and seed, never on the batch, its order or the number of threads.

Health: a trial whose state becomes non-finite, whose speeds or position diverge
(:data:`MAX_SPEED`, :data:`MAX_DISTANCE`), whose body sinks below the ground (a box corner
deeper than :data:`MAX_PENETRATION`), or during which MuJoCo raises a warning (the rollout
stops stepping) gets an ``error`` string; it is neither a success nor a failure.

Recordings (:class:`~selfright.sim.trial.TrialResult`) are taken every ``1 / frame_rate`` s
(200 frames/s by default, finer than the study's 100): time, body pose, wing angles and
commands, the contact state, kinetic and potential energy, servo torques and actuator power
(sum of actuator force times pitch velocity). All but the pose come from the model's sensors
(read by name, :class:`selfright.sim.model.SensorLayout`), which the rollout evaluates inside
every step; the sensors of a step belong to the state it starts from.
"""

from __future__ import annotations

import copy
import dataclasses
import math
import threading
from collections.abc import Sequence
from dataclasses import dataclass, field
from functools import lru_cache

import mujoco
import mujoco.rollout
import numpy as np

from selfright.errors import InputError, check_positive_int, check_range
from selfright.geometry import orientation
from selfright.geometry.morphology import Morphology
from selfright.sim.model import (
    DEFAULT_OPTIONS,
    PartInertia,
    SensorLayout,
    SimOptions,
    build_model,
    robot_of,
)
from selfright.sim.robot import Robot
from selfright.sim.schedule import (
    Schedule,
    Timing,
    check_schedule,
    opening_schedule,
    sequence_commands,
    sequence_window,
)
from selfright.sim.trial import TrialResult, TrialSpec
from selfright.trials import analysis as trial
from selfright.trials.spec import VariationSample

FULLPHYSICS = int(mujoco.mjtState.mjSTATE_FULLPHYSICS)

SEGMENT_DURATION = 0.25
"""Length of one batched rollout segment (s); rest is checked between segments."""
REST_SPEED = (0.005, 0.05)
"""Rest thresholds: body linear speed (m/s) and angular speed (rad/s) of every dof."""
REST_WINDOW = 0.2
"""Time (s) the robot must stay below :data:`REST_SPEED`, after the commands end, to be at rest."""
SETTLE_DRAG = (0.5, 2e-3)
"""Viscous drag on the free joint while settling: linear (N s/m) and angular (N m s/rad)."""
SETTLE_TIME = (1.5, 0.5)
"""Settling time (s) with drag, then without."""
MAX_SPEED = 50.0
"""Any joint speed above this (m/s or rad/s) is divergence."""
MAX_DISTANCE = 10.0
"""A body position farther than this from the origin (m) is divergence."""
MAX_PENETRATION = 0.005
"""A body-box corner deeper than this below the ground (m) means the body fell through it."""
FRAME_RATE = 200.0
"""Default recording rate (frames/s)."""


# ---------------------------------------------------------------------------------------------
# Settling


@dataclass(frozen=True)
class Settled:
    """The settled upside-down state of a morphology's model (docs/simulation.md).

    Attributes
    ----------
    state : ndarray, shape (nstate,)
        MuJoCo full-physics state, time 0, velocities 0.
    z_lowest : float
        Height (m) of the lowest hull point (negative: the contact's penetration).
    com_body : ndarray, shape (3,)
        Total CoM with the wings closed, in B (m).
    error : str or None
        Why settling failed (divergence, a MuJoCo warning, not at rest); every trial of the
        morphology is then an error.
    """

    state: np.ndarray
    z_lowest: float
    com_body: np.ndarray
    error: str | None = None


RobotLike = Morphology | Robot
"""What the rollout simulates: a parametric robot or any robot's description (docs/robots.md)."""


def _robot(m: RobotLike, options: SimOptions) -> Robot:
    """The description of ``m``: itself, or the parametric robot's (:func:`robot_of`)."""
    return m if isinstance(m, Robot) else robot_of(m, options)


@lru_cache(maxsize=64)
def _hull_points_closed(m: RobotLike, options: SimOptions) -> np.ndarray:
    """The collision hull's points with the joints at zero, in B (m): the landscape's points
    (cached, read-only: every trial's initial state reads them)."""
    points = _robot(m, options).closed_points()
    points.flags.writeable = False
    return points


def _penetration_corners(m: RobotLike, options: SimOptions) -> np.ndarray:
    """The points of the base geom that must stay above the ground (m), shape (n, 3)."""
    robot = _robot(m, options)
    return robot.geom(robot.penetration_geom).points()


def check_openings(m: RobotLike, spec: TrialSpec, options: SimOptions = DEFAULT_OPTIONS) -> None:
    """Check a trial's wing angles against the command ranges of ``m``'s openings.

    Parameters
    ----------
    m : Morphology or Robot
        A morphology's ``theta_wing_max`` (rad), or a description's opening servos' command
        ranges, bound ``theta_left`` and ``theta_right``.
    spec : TrialSpec
    options : SimOptions
    """
    if spec.schedule is not None:
        robot = _robot(m, options)
        check_schedule(spec.schedule, {s.joint: s.ctrl_range for s in robot.servos})
        return
    if isinstance(m, Morphology):
        spec.check_for(m)
        return
    for k, (side, theta) in enumerate((("left", spec.theta_left), ("right", spec.theta_right))):
        lo, hi = m.opening_range(k)
        check_range(f"theta_{side}", theta, lo, hi, unit="rad")


def settle(m: RobotLike, options: SimOptions = DEFAULT_OPTIONS) -> Settled:
    """Settle the robot upside down on its shell, wings closed (cached; docs/simulation.md).

    The method is that of the module docstring. A failure is reported in
    :attr:`Settled.error`, not raised.

    Parameters
    ----------
    m : Morphology or Robot
    options : SimOptions
        The model's options; each (``m``, ``options``) pair is settled once per process (a
        description by identity).
    """
    return _settle_cached(m, options)


@lru_cache(maxsize=64)
def _settle_cached(m: RobotLike, options: SimOptions) -> Settled:
    settled = _settle_on(m, options)
    ground = options.ground
    if settled.error is not None and ground.stiffness is not None:
        # The shell rocks without end on a soft contact at low damping (docs/terrain.md).
        hint = "; a compliant ground may need a larger damping_ratio (docs/terrain.md)"
        settled = dataclasses.replace(settled, error=settled.error + hint)
    if settled.error is None or ground.is_level or _NOT_AT_REST not in settled.error:
        return settled
    # Too steep to hold upside down: the trial starts from the rest on the level ground
    # and slides from t = 0 (docs/terrain.md).
    return _settle_on(
        m, dataclasses.replace(options, ground=dataclasses.replace(ground, slope=0.0))
    )


_NOT_AT_REST = "the robot did not come to rest upside down"


def _settle_on(m: RobotLike, options: SimOptions) -> Settled:
    model = build_model(m, options)
    base = mujoco.mj_name2id(model, mujoco.mjtObj.mjOBJ_BODY, _robot(m, options).base.name)
    data = mujoco.MjData(model)
    points = _hull_points_closed(m, options)
    data.qpos[:] = model.qpos0
    data.qpos[0:3] = (0.0, 0.0, float(points[:, 2].max()) + 0.001 + _ground_top(options))
    data.qpos[3:7] = orientation.axis_angle_quat((1.0, 0.0, 0.0), math.pi)
    state = np.empty(mujoco.mj_stateSize(model, FULLPHYSICS))
    mujoco.mj_getState(model, data, state, FULLPHYSICS)
    start = state.copy()
    dragged = copy.copy(model)
    dragged.dof_damping[0:3] = SETTLE_DRAG[0]
    dragged.dof_damping[3:6] = SETTLE_DRAG[1]
    dt = model.opt.timestep
    corners = _penetration_corners(m, options)
    error = None
    t0 = 0.0
    for mdl, duration in ((dragged, SETTLE_TIME[0]), (model, SETTLE_TIME[1])):
        nstep = int(round(duration / dt))
        out, _ = mujoco.rollout.rollout(mdl, data, state[None], np.zeros((1, nstep, model.nu)))
        error = _health(model, corners, out[0], t0, dt)
        if error is not None:
            if error.startswith("MuJoCo warning"):
                error += f" ({_diagnose_warning(mdl, state, np.zeros((nstep, model.nu)))})"
            break
        state = out[0, -1].copy()
        t0 += nstep * dt
    if error is None and not _at_rest(model, out[0], int(round(REST_WINDOW / dt))):
        error = _NOT_AT_REST
    if error is not None:
        start.flags.writeable = False
        return Settled(
            state=start,
            z_lowest=float("nan"),
            com_body=np.full(3, np.nan),
            error=f"settling failed: {error}",
        )
    data.qpos[:] = state[1 : 1 + model.nq]
    if options.ground.roughness is None:
        data.qpos[0:2] = 0.0
    # Heading 0: the settled pose is symmetric in y, so only a round-off yaw is removed here.
    q = data.qpos[3:7].copy()
    yaw = float(orientation.heading(orientation.quat_to_matrix(q), undefined_below=0.0))
    unyaw = orientation.axis_angle_quat((0.0, 0.0, 1.0), -yaw)
    data.qpos[3:7] = orientation.quat_multiply(unyaw, q)
    data.qvel[:] = 0.0
    data.time = 0.0
    mujoco.mj_forward(model, data)
    R = data.xmat[base].reshape(3, 3)
    z_low = float((points @ R.T + data.xpos[base])[:, 2].min())
    com = (data.subtree_com[base] - data.xpos[base]) @ R
    out_state = np.empty(mujoco.mj_stateSize(model, FULLPHYSICS))
    mujoco.mj_getState(model, data, out_state, FULLPHYSICS)
    out_state.flags.writeable = False
    return Settled(state=out_state, z_lowest=z_low, com_body=com)


def _ground_top(options: SimOptions) -> float:
    """Height (m) of the ground's highest point: 0, or a rough ground's highest sample."""
    field = options.ground.roughness
    return 0.0 if field is None else float(np.max(field.heights))


def _ground_floor(model: mujoco.MjModel) -> float:
    """Height (m) of the ground's lowest point: 0 for the plane, a height field's base."""
    ground = mujoco.mj_name2id(model, mujoco.mjtObj.mjOBJ_GEOM, "ground")
    if ground < 0 or model.geom_type[ground] != mujoco.mjtGeom.mjGEOM_HFIELD:
        return 0.0
    return float(model.geom_pos[ground, 2])


def initial_state(
    m: RobotLike, sample: VariationSample, options: SimOptions = DEFAULT_OPTIONS
) -> np.ndarray:
    """The trial's initial state: the settled pose perturbed by ``sample``.

    The pose is rotated about the CoM by ``pitch`` and ``roll`` about the body's y and x axes
    and by ``yaw`` about the vertical, then moved vertically so that its lowest point is as
    deep as in the settled pose. Velocities are zero.

    Parameters
    ----------
    m : Morphology or Robot
    sample : VariationSample
        The trial's draw; its ``pitch``, ``roll`` and ``yaw`` (rad) are used here.
    options : SimOptions

    Returns
    -------
    ndarray, shape (nstate,)
    """
    s = settle(m, options)
    state = s.state.copy()
    if s.error is not None or (sample.pitch == 0.0 and sample.roll == 0.0 and sample.yaw == 0.0):
        return state
    # State layout: time, then qpos, whose first 7 entries are the free joint (pos, quat).
    pos = state[1:4]
    q0 = state[4:8]
    c = pos + orientation.quat_to_matrix(q0) @ s.com_body
    q = orientation.quat_multiply(q0, orientation.axis_angle_quat((0.0, 1.0, 0.0), sample.pitch))
    q = orientation.quat_multiply(q, orientation.axis_angle_quat((1.0, 0.0, 0.0), sample.roll))
    q = orientation.quat_multiply(orientation.axis_angle_quat((0.0, 0.0, 1.0), sample.yaw), q)
    R = orientation.quat_to_matrix(q)
    pos = c - R @ s.com_body
    z_low = float((_hull_points_closed(m, options) @ R.T + pos)[:, 2].min())
    pos[2] += s.z_lowest - z_low
    state[1:4] = pos
    state[4:8] = q
    return state


@dataclass(frozen=True)
class TrialPlan:
    """Everything a trial needs to run: its model, initial state and commands.

    Attributes
    ----------
    spec : TrialSpec
    sample : VariationSample
    model : mujoco.MjModel
        The morphology's model, its friction scaled by the sample.
    state0 : ndarray, shape (nstate,)
        Initial full-physics state (t = 0).
    schedule : Schedule
        The commands: the spec's schedule, or the study's opening of its wing angles.
    timings : dict of str to Timing
        How each variable's motions run in this trial: the schedule's own variation, and the
        trial's servo delay and speed scale on the two openings.
    servo_actuators : tuple of (str, int)
        Each scheduled variable and the id of the actuator that drives it.
    t_open_start, t_open_end : float
        Start of the first and end of the last motion that moves a command (s).
    t_limit : float
        End of the trial at the latest: ``t_open_start + spec.duration`` (s).
    actuators : tuple of int
        Actuator ids of the (left, right) openings in :attr:`model`; every actuator without
        motions is commanded 0.
    """

    spec: TrialSpec
    sample: VariationSample
    model: mujoco.MjModel
    state0: np.ndarray
    schedule: Schedule
    timings: dict[str, Timing]
    servo_actuators: tuple[tuple[str, int], ...]
    t_open_start: float
    t_open_end: float
    t_limit: float
    actuators: tuple[int, int] = (0, 1)

    def controls(self, t: np.ndarray) -> np.ndarray:
        """Every actuator's command (rad) at times ``t`` (s), shape (n, nu).

        Parameters
        ----------
        t : ndarray, shape (n,)
            Times (s) from the start of the trial.
        """
        out = np.zeros((len(t), self.model.nu))
        for variable, a in self.servo_actuators:
            out[:, a] = sequence_commands(
                self.schedule.sequence(variable), t, self.timings[variable]
            )
        return out

    def commands(self, t: np.ndarray) -> np.ndarray:
        """Commands (rad) of the two openings at times ``t`` (s), shape (n, 2): (left, right).

        Parameters
        ----------
        t : ndarray, shape (n,)
            Times (s) from the start of the trial.
        """
        return self.controls(t)[:, list(self.actuators)]


def _scale_part_friction(
    model: mujoco.MjModel,
    friction: np.ndarray,
    factors: tuple[float, float, float],
    parts: tuple[str, str, str],
) -> None:
    """Scale each part's sliding friction by its factor, in place (docs/simulation.md).

    MuJoCo gives a contact the larger friction of its two geoms, so the ground's is set to the
    smallest part's: every ground contact then has exactly its part's friction. ``friction``
    (ngeom, 3): the geoms' friction of ``model``; ``parts`` are the robot's
    :attr:`~selfright.sim.robot.Robot.friction_parts` (body, left, right).
    """
    if factors == (1.0, 1.0, 1.0):
        return
    ids = [mujoco.mj_name2id(model, mujoco.mjtObj.mjOBJ_GEOM, name) for name in parts]
    for i, f in zip(ids, factors, strict=True):
        friction[i, 0] *= f
    ground = mujoco.mj_name2id(model, mujoco.mjtObj.mjOBJ_GEOM, "ground")
    friction[ground, 0] = min(friction[i, 0] for i in ids)


def _trial_friction(
    model: mujoco.MjModel, sample: VariationSample, parts: tuple[str, str, str]
) -> np.ndarray | None:
    """The geoms' friction (ngeom, 3) of a trial on ``model``: scaled by ``sample``
    (docs/simulation.md); None where the sample leaves it as it is."""
    if sample.friction_scale == 1.0 and sample.friction_part_scale == (1.0, 1.0, 1.0):
        return None
    friction = model.geom_friction.copy()
    friction[:, 0] *= sample.friction_scale
    _scale_part_friction(model, friction, sample.friction_part_scale, parts)
    friction.flags.writeable = False
    return friction


def plan_trial(
    m: RobotLike,
    spec: TrialSpec,
    options: SimOptions = DEFAULT_OPTIONS,
    base: mujoco.MjModel | None = None,
) -> TrialPlan:
    """Draw a trial's variation and set up its model, initial state and commands.

    Parameters
    ----------
    m : Morphology or Robot
    spec : TrialSpec
        Wing angles within ``[0, m.theta_wing_max]`` (a description: within its openings'
        command ranges, :func:`check_openings`); its ``seed`` draws the variation.
    options : SimOptions
    base : mujoco.MjModel, optional
        The compiled model of ``m`` and ``options`` (:func:`build_model`), to skip compiling
        it again; it is copied, never modified, when the friction is scaled.
    """
    check_openings(m, spec, options)
    base = build_model(m, options) if base is None else base
    plan, friction = _plan_on(m, spec, options, base)
    if friction is None:
        return plan
    model = copy.copy(base)
    model.geom_friction[:] = friction
    return dataclasses.replace(plan, model=model)


def _plan_on(
    m: RobotLike, spec: TrialSpec, options: SimOptions, base: mujoco.MjModel
) -> tuple[TrialPlan, np.ndarray | None]:
    """:func:`plan_trial` of a checked ``spec`` with ``base`` as its model, unscaled, and the
    trial's friction (:func:`_trial_friction`) beside it: a batch writes the friction into
    models that it reuses (:func:`_models_of`) instead of copying the model for each trial."""
    robot = _robot(m, options)
    sample = spec.variation.draw(spec.seed)
    friction = _trial_friction(base, sample, robot.friction_parts)
    schedule, timings = _schedule_of(robot, spec, sample)
    windows = [sequence_window(seq, timings[v]) for v, seq in schedule.motions]
    moving = [w for w in windows if w[0] is not None]
    if moving:
        t_open_start = min(float(w[0]) for w in moving)  # type: ignore[arg-type]
        t_open_end = max(float(w[1]) for w in moving)  # type: ignore[arg-type]
    else:
        t_open_start = t_open_end = min(timings[v].delay for v in schedule.variables)
    plan = TrialPlan(
        spec,
        sample,
        base,
        initial_state(m, sample, options),
        schedule,
        timings,
        _servo_actuators(base, robot, schedule),
        t_open_start,
        t_open_end,
        t_open_start + spec.duration,
        _opening_actuators(base, robot),
    )
    return plan, friction


def _schedule_of(
    robot: Robot, spec: TrialSpec, sample: VariationSample
) -> tuple[Schedule, dict[str, Timing]]:
    """A trial's schedule and each variable's timing (docs/schedules.md).

    The study's opening, when the spec has no schedule. The schedule's own variation is drawn
    first; the trial's servo delay and speed scale of each opening then apply to that
    opening's variable.
    """
    left, right = (robot.servo(name).joint for name in robot.openings)
    openings = (left, right)
    if spec.schedule is None:
        theta = (spec.theta_left, spec.theta_right)
        schedule = opening_schedule(openings, theta, (spec.omega_left, spec.omega_right))
    else:
        schedule = spec.schedule
    timings = schedule.timings(spec.seed)
    for side, variable in enumerate(openings):
        if variable in timings:
            own = timings[variable]
            timings[variable] = Timing(
                own.delay + sample.delay[side],
                own.speed_scale * sample.speed_scale[side],
                own.amplitude_scale,
            )
    return schedule, timings


def _servo_actuators(
    model: mujoco.MjModel, robot: Robot, schedule: Schedule
) -> tuple[tuple[str, int], ...]:
    """The actuator id of each scheduled variable (the servo that drives its joint)."""
    by_joint = {s.joint: s.name for s in robot.servos}
    return tuple(
        (v, mujoco.mj_name2id(model, mujoco.mjtObj.mjOBJ_ACTUATOR, by_joint[v]))
        for v in schedule.variables
    )


def _opening_actuators(model: mujoco.MjModel, robot: Robot) -> tuple[int, int]:
    """Actuator ids of the robot's (left, right) openings."""
    left, right = (
        mujoco.mj_name2id(model, mujoco.mjtObj.mjOBJ_ACTUATOR, name) for name in robot.openings
    )
    return left, right


# ---------------------------------------------------------------------------------------------
# Batched execution


def _health(
    model: mujoco.MjModel, corners: np.ndarray, states: np.ndarray, t0: float, dt: float
) -> str | None:
    """The first health problem in a segment of states (nstep, nstate), or None."""
    nq, nv = model.nq, model.nv
    t = states[:, 0]
    qpos = states[:, 1 : 1 + nq]
    qvel = states[:, 1 + nq : 1 + nq + nv]
    if not np.all(np.isfinite(states)):
        k = int(np.argmax(~np.all(np.isfinite(states), axis=1)))
        return f"simulation diverged: non-finite state at t = {t0 + (k + 1) * dt:.3f} s"
    expected = t0 + dt * np.arange(1, len(t) + 1)
    stalled = np.abs(t - expected) > 0.5 * dt
    if np.any(stalled):
        k = int(np.argmax(stalled))
        return f"MuJoCo warning: the simulation stopped at t = {expected[k]:.3f} s"
    if np.any(np.abs(qvel) > MAX_SPEED):
        k = int(np.argmax(np.any(np.abs(qvel) > MAX_SPEED, axis=1)))
        return f"simulation diverged: speed above {MAX_SPEED:g} at t = {t[k]:.3f} s"
    if np.any(np.linalg.norm(qpos[:, 0:3], axis=1) > MAX_DISTANCE):
        k = int(np.argmax(np.linalg.norm(qpos[:, 0:3], axis=1) > MAX_DISTANCE))
        return f"simulation diverged: body beyond {MAX_DISTANCE:g} m at t = {t[k]:.3f} s"
    z = _corner_heights(qpos[:, 0:7], corners)
    floor = _ground_floor(model)
    if floor != 0.0:
        z = z - floor
    if np.any(z < -MAX_PENETRATION):
        k = int(np.argmax(z < -MAX_PENETRATION))
        return f"body below the ground ({-z[k] * 1e3:.1f} mm) at t = {t[k]:.3f} s"
    return None


def _corner_heights(free: np.ndarray, corners: np.ndarray) -> np.ndarray:
    """Lowest body-box corner height (m) for free-joint poses (..., 7), shape (...)."""
    w, x, y, z = free[..., 3], free[..., 4], free[..., 5], free[..., 6]
    n = np.sqrt(w * w + x * x + y * y + z * z)
    w, x, y, z = w / n, x / n, y / n, z / n
    # Third row of the rotation matrix: world Z of each body axis.
    r20 = 2 * (x * z - w * y)
    r21 = 2 * (y * z + w * x)
    r22 = 1 - 2 * (x * x + y * y)
    heights = (
        free[..., 2:3]
        + r20[..., None] * corners[:, 0]
        + r21[..., None] * corners[:, 1]
        + r22[..., None] * corners[:, 2]
    )
    return heights.min(axis=-1)


def _healthy(
    model: mujoco.MjModel, corners: np.ndarray, out: np.ndarray, t0: float, dt: float
) -> np.ndarray:
    """Quick screen of a batch's segment (nbatch, nstep, nstate): True where all is well.

    The same tests as :func:`_health` at once, with a margin of round-off: a trial it flags is
    then examined alone by :func:`_health`, which alone decides, so the screen may only err on
    the side of flagging.
    """
    nq, nv = model.nq, model.nv
    with np.errstate(invalid="ignore", over="ignore"):
        # A sum is non-finite where any term is (or where it overflows: flagged, examined);
        # one sum per trial over its whole segment, which lies in one block of memory.
        ok = np.isfinite(out.sum(axis=(1, 2)))
        expected = t0 + dt * np.arange(1, out.shape[1] + 1)
        ok &= (np.abs(out[:, :, 0] - expected) <= 0.5 * dt).all(axis=1)
        ok &= np.abs(out[:, :, 1 + nq : 1 + nq + nv]).max(axis=(1, 2)) <= MAX_SPEED
        pos = out[:, :, 1:4]
        distance2 = np.einsum("bsi,bsi->bs", pos, pos).max(axis=1)
        ok &= distance2 <= MAX_DISTANCE**2 * (1.0 - 1e-9)
        low = _lowest_corner(out[:, :, 1:8], corners).min(axis=1) - _ground_floor(model)
        ok &= low >= -MAX_PENETRATION + 1e-9
    return ok


def _lowest_corner(free: np.ndarray, corners: np.ndarray) -> np.ndarray:
    """:func:`_corner_heights` as one matrix product (m), shape (...): equal to round-off."""
    # The quaternion's components side by side in memory, not strided by the state's length.
    w, x, y, z = np.ascontiguousarray(np.moveaxis(free[..., 3:7], -1, 0))
    n2 = w * w + x * x + y * y + z * z
    # Third row of the rotation matrix of the normalised quaternion, times |q|^2.
    r2 = np.stack([2 * (x * z - w * y), 2 * (y * z + w * x), n2 - 2 * (x * x + y * y)])
    r2 = r2.reshape(3, -1)
    # The (corners, states) products a block of states at a time, each block small enough to
    # stay in the cache: a body of a few hundred points (a mesh) would otherwise write and
    # read back an array hundreds of times the states' size.
    lowest = np.empty(r2.shape[1])
    block = max(1, LOWEST_CORNER_BLOCK // len(corners))
    for k in range(0, r2.shape[1], block):
        lowest[k : k + block] = (corners @ r2[:, k : k + block]).min(axis=0)
    return free[..., 2] + lowest.reshape(n2.shape) / n2


LOWEST_CORNER_BLOCK = 65536
"""Products of corners and states that :func:`_lowest_corner` forms at a time."""


def _at_rest(model: mujoco.MjModel, states: np.ndarray, window: int) -> bool:
    nq = model.nq
    qvel = states[-window:, 1 + nq : 1 + nq + model.nv]
    return bool(
        np.all(np.abs(qvel[:, 0:3]) < REST_SPEED[0]) and np.all(np.abs(qvel[:, 3:]) < REST_SPEED[1])
    )


def _diagnose_warning(model: mujoco.MjModel, state0: np.ndarray, control: np.ndarray) -> str:
    """Name the MuJoCo warnings of one segment by running it alone on one MjData."""
    data = mujoco.MjData(model)
    mujoco.rollout.rollout(model, data, state0[None], control[None])
    names = [
        name
        for name, w in mujoco.mjtWarning.__members__.items()
        if name != "mjNWARNING" and data.warning[int(w)].number > 0
    ]
    return ", ".join(names) if names else "unknown warning"


def run_trials(
    m: RobotLike,
    specs: Sequence[TrialSpec],
    *,
    n_threads: int = 1,
    frame_rate: float = FRAME_RATE,
    options: SimOptions = DEFAULT_OPTIONS,
) -> list[TrialResult]:
    """Run simulated trials in batches through ``mujoco.rollout`` (docs/simulation.md).

    Parameters
    ----------
    m : Morphology or Robot
        The robot: a parametric one, or any robot's description (docs/robots.md); a trial's
        left and right openings command the description's :attr:`~Robot.openings`.
    specs : sequence of TrialSpec
        Wing angles must be within ``[0, m.theta_wing_max]`` (:func:`check_openings`).
    n_threads : int
        Rollout threads (one ``MjData`` each), >= 1.
    frame_rate : float
        Recording rate (frames/s), in [100, 1 / timestep]; rounded to a whole number of steps.
    options : SimOptions

    Returns
    -------
    list of TrialResult
        In the order of ``specs``. The same spec and seed give bit-identical results whatever
        ``n_threads`` and whatever else is in the batch.
    """
    from selfright.sim.model import model_hash

    n_threads = check_positive_int("n_threads", n_threads, lo=1, hi=256)
    dt = options.timestep
    frame_rate = check_range("frame_rate", frame_rate, 100.0, 1.0 / dt, unit="frames/s")
    specs = list(specs)
    for s in specs:
        if not isinstance(s, TrialSpec):
            raise InputError("specs must be TrialSpec objects")
        check_openings(m, s, options)
    if not specs:
        return []
    base = build_model(m, options)
    mhash = model_hash(m, options)
    steps = _Steps(
        dt=dt,
        every=max(1, int(round(1.0 / (frame_rate * dt)))),
        segment=int(round(SEGMENT_DURATION / dt)),
        window=int(round(REST_WINDOW / dt)),
    )
    runs = [_RunningTrial.start(*_plan_on(m, s, options, base), steps) for s in specs]
    settled_error = settle(m, options).error
    corners = _penetration_corners(m, options)
    models = _models_of(m, options, base, len(runs))
    datas = [mujoco.MjData(base) for _ in range(n_threads)]
    if settled_error is not None:
        for run in runs:
            run.error = settled_error
    else:
        _run_batched(base, models, datas, runs, steps, corners)
    layout = _Layout.of(base, runs[0].plan.actuators)
    # The rollout's first MjData is the scratch space of the last frames' sensors, which
    # clear its warm start (_sensors).
    return [run.result(mhash, corners, layout, datas[0], models[0]) for run in runs]


MODEL_POOL = 32
"""The most models of one robot that a thread keeps for its batches (:func:`_models_of`): as
many as the largest batch of a sweep's runners (a Dask task's 32 trials), some 0.6 MB each for
the study's robots."""


def _models_of(
    m: RobotLike, options: SimOptions, base: mujoco.MjModel, n: int
) -> list[mujoco.MjModel]:
    """``n`` models of ``m`` equal to ``base`` but for their friction, which each trial writes
    into the one it runs on (:meth:`_RunningTrial.model_on`).

    The first :data:`MODEL_POOL` are this thread's, kept from batch to batch, so that a sweep
    copies the model a few times per thread rather than once per trial; a thread's batches
    run one after another, so no two use a model at once.
    """
    pool = _thread_models(m, options, threading.get_ident())
    while len(pool) < min(n, MODEL_POOL):
        pool.append(copy.copy(base))
    return pool[:n] + [copy.copy(base) for _ in range(n - len(pool))]


@lru_cache(maxsize=8)
def _thread_models(m: RobotLike, options: SimOptions, thread: int) -> list[mujoco.MjModel]:
    """The models that thread ``thread`` reuses for ``m`` and ``options`` (:func:`_models_of`)."""
    return []


@dataclass(frozen=True)
class _Steps:
    """The step counts of a batch of trials."""

    dt: float  # s, the model's time step
    every: int  # steps per recorded frame
    segment: int  # steps per rollout segment
    window: int  # steps the robot must stay still to be at rest


@dataclass
class _RunningTrial:
    """A trial while its batch runs: its plan and what has been recorded so far."""

    plan: TrialPlan
    limit: int  # steps to t_limit
    cmd_end: int  # steps to the end of the commands
    controls: np.ndarray  # (n_segments * segment, 2) rad, the commands of every step
    current: np.ndarray  # (nstate,) the state at the end of the last segment
    friction: np.ndarray | None  # (ngeom, 3) the trial's geom friction; None: the model's
    # Sensors of a frame come from the step that starts at it, so they lag the states by one
    # frame: sensordata row i of a segment belongs to the state at step k0 + i.
    frames: list[np.ndarray] = field(default_factory=list)  # (n_i, nstate) each
    sensors: list[np.ndarray] = field(default_factory=list)  # (n_i, nsensordata) each
    error: str | None = None
    at_rest: bool = False

    @staticmethod
    def start(plan: TrialPlan, friction: np.ndarray | None, steps: _Steps) -> _RunningTrial:
        """The trial of ``plan`` before its first segment; ``friction`` (ngeom, 3): its geoms'
        friction where it differs from ``plan.model``'s."""
        limit = int(math.ceil(plan.t_limit / steps.dt - 1e-9))
        seg = steps.segment
        return _RunningTrial(
            plan=plan,
            limit=limit,
            cmd_end=int(math.ceil(plan.t_open_end / steps.dt - 1e-9)),
            # Commands of every step, precomputed (padded to whole segments).
            controls=plan.controls(np.arange(seg * math.ceil(limit / seg)) * steps.dt),
            current=plan.state0.copy(),
            friction=friction,
        )

    def model_on(self, model: mujoco.MjModel) -> mujoco.MjModel:
        """``model``, a copy of the plan's model, with the trial's friction written into it."""
        friction = self.plan.model.geom_friction if self.friction is None else self.friction
        model.geom_friction[:] = friction
        return model

    def record_segment(
        self,
        model: mujoco.MjModel,
        out: np.ndarray,
        sens: np.ndarray,
        healthy: bool,
        state0: np.ndarray,
        control: np.ndarray,
        k0: int,
        steps: _Steps,
        corners: np.ndarray,
    ) -> bool:
        """Keep the frames of a segment from step ``k0``: states ``out`` (segment, nstate),
        sensors ``sens`` (segment, nsensordata), started from ``state0`` under ``control``
        (segment, 2), on ``model`` (:meth:`model_on`). Returns whether the trial goes on
        (healthy, not at rest, time left)."""
        dt, every, window = steps.dt, steps.every, steps.window
        take = min(steps.segment, self.limit - k0)
        states = out[:take]
        err = None if healthy else _health(model, corners, states, k0 * dt, dt)
        if err is not None and err.startswith("MuJoCo warning"):
            err += f" ({_diagnose_warning(model, state0, control)})"
        # Keep the frames only: steps that are multiples of every (copies, so that the
        # batch's segment arrays are freed).
        self.sensors.append(sens[(-k0) % every : take : every].copy())
        self.frames.append(states[(-k0 - 1) % every :: every].copy())
        self.current = states[-1].copy()
        end = k0 + take
        stop = err is not None or end >= self.limit
        if err is not None:
            self.error = err
        elif end - window >= self.cmd_end and take >= window and _at_rest(model, states, window):
            self.at_rest = stop = True
        if stop and end % every != 0:
            self.frames.append(states[-1:])
        return not stop

    def result(
        self,
        mhash: str,
        corners: np.ndarray,
        layout: _Layout,
        data: mujoco.MjData,
        model: mujoco.MjModel,
    ) -> TrialResult:
        """The trial's recordings (:func:`_record`); ``corners`` (k, 3) are the base geom's
        points in B (m), ``data`` and ``model`` (a copy of the plan's) are scratch space for
        the last frame's sensors."""
        states = np.vstack([self.plan.state0[None]] + self.frames)
        # The commands of every frame, once: the last frame's sensors and the record read them.
        controls = self.plan.controls(states[:, 0].copy())
        last = _sensors(self.model_on(model), states[-1], controls[-1], data)
        sensors = np.vstack(self.sensors + [last])
        return _record(
            self.plan, states, sensors, self.error, self.at_rest, mhash, corners, layout, controls
        )


def _run_batched(
    base: mujoco.MjModel,
    models: list[mujoco.MjModel],
    datas: list[mujoco.MjData],
    runs: list[_RunningTrial],
    steps: _Steps,
    corners: np.ndarray,
) -> None:
    """Run every trial of ``runs`` to its end, segment after segment, all at once per segment.

    Segments start from the recorded state with zero solver warm start, so that a trial's
    trajectory does not depend on the batch. ``models``: as many copies of ``base`` as
    ``runs`` (:func:`_models_of`), into which each segment writes its trials' friction;
    ``datas``: one ``MjData`` of ``base`` per rollout thread.
    """
    seg = steps.segment
    active = list(runs)
    n_threads = len(datas)
    with mujoco.rollout.Rollout(nthread=n_threads if n_threads > 1 else 0) as pool:
        k0 = 0
        while active:
            # A trial in its last segment runs only the steps to its time limit, in a rollout
            # of its own length: its steps do not depend on any that would follow.
            lengths = [min(seg, run.limit - k0) for run in active]
            going: set[int] = set()
            for n in sorted(set(lengths), reverse=True):
                group = [run for run, m in zip(active, lengths, strict=True) if m == n]
                going |= _run_segment(pool, base, models, datas, group, k0, n, steps, corners)
            active = [run for run in active if id(run) in going]
            k0 += seg


def _run_segment(
    pool: mujoco.rollout.Rollout,
    base: mujoco.MjModel,
    models: list[mujoco.MjModel],
    datas: list[mujoco.MjData],
    group: list[_RunningTrial],
    k0: int,
    n: int,
    steps: _Steps,
    corners: np.ndarray,
) -> set[int]:
    """Run ``n`` steps of the trials of ``group`` from step ``k0`` in one batched rollout and
    record them (:meth:`_RunningTrial.record_segment`); the ids of the trials that go on."""
    dt = steps.dt
    control = np.stack([r.controls[k0 : k0 + n] for r in group])
    state0 = np.stack([r.current for r in group])
    on = [r.model_on(mdl) for r, mdl in zip(group, models, strict=False)]
    out, sens = pool.rollout(on, datas, state0, control)
    healthy = _healthy(base, corners, out, k0 * dt, dt)
    going = set()
    for j, run in enumerate(group):
        args = (on[j], out[j], sens[j], bool(healthy[j]), state0[j], control[j], k0)
        if run.record_segment(*args, steps, corners):
            going.add(id(run))
    return going


def _sensors(
    model: mujoco.MjModel, state: np.ndarray, ctrl: np.ndarray, data: mujoco.MjData
) -> np.ndarray:
    """The sensors (1, nsensordata) of ``model`` (the trial's) at one state under the
    commands ``ctrl`` (nu,) of its time, as the rollout computes them.

    ``data`` is any ``MjData`` of the model's structure; its solver warm start is cleared, so
    that the values are those of a fresh ``MjData``.
    """
    data.qacc_warmstart[:] = 0.0
    mujoco.mj_setState(model, data, state, FULLPHYSICS)
    data.ctrl[:] = ctrl
    mujoco.mj_forward(model, data)
    return data.sensordata[None].copy()


@dataclass(frozen=True)
class _Layout:
    """What :func:`_record` reads from a model's structure, found once per batch (every
    trial's model is the batch's base model, its friction aside)."""

    sensors: SensorLayout
    torque: tuple[str, ...]  # the opening actuators' force sensors
    touch: tuple[str, ...]  # the touch sensors
    joints: np.ndarray  # (2,) the opening joints' ids
    qposadr: np.ndarray  # (2,) their qpos addresses
    dofadr: np.ndarray  # (2,) their dof addresses
    roll_qposadr: tuple[int | None, int | None]  # qpos address of each one's coupled roll
    parts: PartInertia  # what the kinetic energy reads

    @staticmethod
    def of(model: mujoco.MjModel, actuators: tuple[int, int]) -> _Layout:
        """The layout of ``model`` with the (left, right) opening ``actuators``."""
        layout = SensorLayout.of(model)
        joints = model.actuator_trnid[list(actuators), 0]
        return _Layout(
            sensors=layout,
            torque=tuple(model.sensor(int(k)).name for k in _torque_sensors(model, actuators)),
            touch=tuple(name for name in layout.columns if name.startswith("touch_")),
            joints=joints,
            qposadr=model.jnt_qposadr[joints],
            dofadr=model.jnt_dofadr[joints],
            roll_qposadr=_roll_qposadr(model, joints),
            parts=PartInertia.of(model),
        )


def _record(
    plan: TrialPlan,
    frames: np.ndarray,
    sensors: np.ndarray,
    error: str | None,
    at_rest: bool,
    mhash: str,
    corners: np.ndarray,
    layout: _Layout | None = None,
    controls: np.ndarray | None = None,
) -> TrialResult:
    """A trial's recordings from its frame states (n, nstate) and sensors (n, nsensordata).

    ``corners`` (k, 3) are the points of the base's penetration geom in B (m): with the base's
    contact sensor (the first), they give the first body contact (docs/trials.md). ``layout``:
    the model's (:meth:`_Layout.of`, found here if not given); ``controls`` (n, nu): every
    actuator's command at the frames' times (:meth:`TrialPlan.controls`, found here if not
    given)."""
    model = plan.model
    if layout is None:
        layout = _Layout.of(model, plan.actuators)
    t = frames[:, 0].copy()
    if controls is None:
        controls = plan.controls(t)
    ctrl = controls[:, list(plan.actuators)]
    nq = model.nq
    com = layout.sensors.read(sensors, "com")
    potential = layout.sensors.read(sensors, "potential")[:, 0]
    kinetic = layout.parts.kinetic_energy(sensors)
    torque = layout.sensors.read(sensors, *layout.torque)
    contact = layout.sensors.read(sensors, *layout.touch) > 0
    qpos = frames[:, 1 : 1 + nq]
    qvel = frames[:, 1 + nq : 1 + nq + model.nv]
    wing = qpos[:, layout.qposadr]
    power = (torque * qvel[:, layout.dofadr]).sum(axis=1)
    roll = np.zeros((len(qpos), 2))
    for k, adr in enumerate(layout.roll_qposadr):
        if adr is not None:
            roll[:, k] = qpos[:, adr]
    if error is None and not all(np.isfinite(x).all() for x in (kinetic, potential, power)):
        error = "simulation diverged: non-finite energy or power"
    series = trial.PoseSeries(
        t=t,
        position=qpos[:, 0:3],  # copied by the series
        quat=qpos[:, 3:7],
        t_open_start=plan.t_open_start,
        t_open_end=plan.t_open_end,
        com=com,
        kinetic=kinetic,
        potential=potential,
        power=power,
        error=error,
    )
    return TrialResult(
        spec=plan.spec,
        series=series,
        metrics=trial.analyse(
            series,
            body_points=corners,
            body_contact=contact[:, 0],
            downhill=_downhill(model),
        ),
        sample=plan.sample,
        wing_angle=wing.copy(),
        wing_roll=roll,
        wing_command=ctrl,
        torque=torque,
        contact=contact,
        qpos=qpos.copy(),
        at_rest=at_rest,
        model_hash=mhash,
    )


def _downhill(model: mujoco.MjModel) -> tuple[float, float] | None:
    """The downhill unit vector in the ground's plane (world x, y), from the model's tilted
    gravity; None on level ground (docs/terrain.md)."""
    gx, gy = float(model.opt.gravity[0]), float(model.opt.gravity[1])
    norm = math.hypot(gx, gy)
    return None if norm == 0.0 else (gx / norm, gy / norm)


def _torque_sensors(model: mujoco.MjModel, actuators: tuple[int, int]) -> list[int]:
    """The ids of the actuator-force sensors of the given actuators, in their order."""
    out = []
    for a in actuators:
        hits = [
            i
            for i in range(model.nsensor)
            if model.sensor_type[i] == mujoco.mjtSensor.mjSENS_ACTUATORFRC
            and model.sensor_objid[i] == a
        ]
        out.append(hits[0])
    return out


def _roll_qposadr(model: mujoco.MjModel, joints: np.ndarray) -> tuple[int | None, int | None]:
    """The qpos address of each opening joint's coupled roll angle: the joint that a joint
    equality ties to it, None where there is none (the recorded roll is then 0)."""
    out: list[int | None] = [None, None]
    for k, j in enumerate(joints):
        for e in range(model.neq):
            if model.eq_type[e] == mujoco.mjtEq.mjEQ_JOINT and model.eq_obj2id[e] == j:
                out[k] = int(model.jnt_qposadr[model.eq_obj1id[e]])
                break
    return out[0], out[1]
