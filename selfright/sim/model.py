"""The MuJoCo model of the winged robot, built with ``mujoco.MjSpec`` from a morphology.

:func:`model_spec` builds the model in MuJoCo's model-editing API, :func:`build_model` compiles
it, :func:`to_mjcf` writes it as one MJCF document (meshes inline, no side files; what
``selfright export-mjcf`` writes and MuJoCo's viewer opens) and :func:`model_hash` identifies it
in the results store (docs/simulation.md).

Structure, in the body frame B of docs/conventions.md (x anterior, y left, z dorsal, origin at
the anterior-ventral edge of the body box):

* ``body``: the body box with a free joint; mass ``m_body`` at ``m.body_com`` with the
  principal inertia ``m.body_inertia`` (axes along B).
* ``wing_left`` and ``wing_right``: each a mesh geom whose vertices are its half-shell's
  samples (:func:`selfright.geometry.shape.wing_shell_mesh`, the points the landscape uses);
  MuJoCo collides and draws their convex hull. Each wing body has its origin at B's origin and
  two hinges applied in order, which is MuJoCo's joint composition: first the opening hinge
  ``pitch_<side>`` about the axis through the pivot of
  :func:`selfright.geometry.shape.wing_hinge` (outer; by default +y through
  H = (x_hinge, 0, z_hinge), an oblique axis for ``Morphology.wing_axis``, docs/roll.md), then
  the roll hinge about +x (left) or -x (right) through P = (x_hinge, +-roll_axis_y, z_hinge),
  carried by the opening (inner). This is the transform of
  :func:`selfright.geometry.shape.wing_pose`. The roll follows the pitch
  through an equality constraint ``roll = roll_per_pitch * pitch``, so one servo drives both,
  as the robot's linkage did. Mass properties are the thin-shell ones of
  :func:`selfright.geometry.shape.wing_mass_properties`, set explicitly (``inertiafromgeom`` is
  off: MuJoCo never infers inertia from a mesh here).
* Servos: a position actuator on each pitch hinge with ``kp = servo_kp``, force limited to
  ``+-servo_torque_max``, joint damping ``servo_damping`` on the pitch hinge, joint range
  ``[0, theta_wing_max]``.
* Contacts: only robot-ground pairs, by contact bits rather than exclusions. Robot geoms have
  ``contype=2, conaffinity=1``, the ground ``contype=1, conaffinity=2``, so wings never touch
  the body or each other.
* Ground: the plane Z = 0; every geom has sliding friction ``m.friction`` (MuJoCo takes the
  larger of the two geoms' coefficients), ``condim=3``.
* Sensors, read by name (:class:`SensorLayout`): the whole-robot CoM ``com``, the potential
  energy ``potential``, each part's CoM velocity ``v_<part>``, angular velocity ``w_<part>``
  and principal axes ``q_<part>`` (for the kinetic energy, :func:`kinetic_energy`), the servo
  torques ``torque_<side>`` and the ground contacts ``touch_<geom>`` of the body and of each
  wing, recorded inside the batched rollout.

Solver settings (:class:`SimOptions`): time step 1 ms, the ``implicitfast`` integrator (joint
damping and actuator velocity terms implicit), the Newton solver with an elliptic friction
cone, at most 100 iterations to a tolerance of 1e-10, contact ``solref = (0.005, 1)`` (a stiff,
critically damped contact for the rigid ground of the study) and the equality constraints of
the roll coupling at ``solref = (0.004, 1)``. Energy computation is enabled, so that
``mjData.energy`` holds the potential and kinetic energy.
"""

from __future__ import annotations

import copy
import ctypes
import dataclasses
import hashlib
import warnings
from collections.abc import Iterator
from contextlib import contextmanager
from dataclasses import dataclass
from functools import lru_cache
from pathlib import Path

import mujoco
import numpy as np

from selfright.errors import InputError, check_positive_int, check_range
from selfright.geometry.ground import LEVEL_GROUND, Ground
from selfright.geometry.morphology import G, Morphology
from selfright.geometry.shape import N_PHI, N_PSI, wing_shell_mesh
from selfright.sim.robot import (
    CONTACT_SOLIMP,
    WING_ARMATURE,  # noqa: F401  (re-exported: part of this module's interface)
    WING_MASS_FLOOR,  # noqa: F401
    Geom,
    Link,
    Robot,
    contact_solref,
    description_of,
)

SIDES = ("left", "right")
"""Wing order of the model: actuators, pitch joints and controls are (left, right)."""
PARTS = ("body", "wing_left", "wing_right")
"""The model's rigid bodies, in the order of their kinetic-energy sensors."""
CONTACT_GEOMS = ("body_box", "wing_left", "wing_right")
"""The robot's geoms, in the order of their ground-contact sensors ``touch_<geom>``."""

_ROBOT_CONTACT = (2, 1)  # (contype, conaffinity) of robot geoms: they touch the ground only
_GROUND_CONTACT = (1, 2)  # (contype, conaffinity) of the ground


@dataclass(frozen=True)
class SimOptions:
    """Numerical settings of the model (docs/simulation.md). Defaults are the toolkit's choice.

    Attributes
    ----------
    timestep : float
        Integration step (s).
    n_psi, n_phi : int
        Samples of each wing's half-shell along it and around it; the collision hull is the
        convex hull of these ``n_psi * n_phi`` points. The defaults are the one shell sampling
        of :mod:`selfright.geometry.shape` (:data:`~selfright.geometry.shape.N_PSI` x
        :data:`~selfright.geometry.shape.N_PHI`), which the landscape uses too. The speed
        effect of the study (Li et al. 2017, Figs. 4-5) is sensitive to this resolution.
    contact_solref : tuple of float
        MuJoCo contact ``solref`` (time constant in s, damping ratio).
    coupling_solref : tuple of float
        ``solref`` of the roll-pitch coupling constraint.
    iterations : int
        Maximum solver iterations per step.
    tolerance : float
        Solver tolerance.
    ground : Ground
        The ground (docs/terrain.md): its slope tilts gravity, its friction and compliance set
        the ground contacts' parameters and its roughness replaces the plane by a height
        field; ``Ground()`` is the study's level, rigid plane.
    """

    timestep: float = 0.001
    n_psi: int = N_PSI
    n_phi: int = N_PHI
    contact_solref: tuple[float, float] = (0.005, 1.0)
    coupling_solref: tuple[float, float] = (0.004, 1.0)
    iterations: int = 100
    tolerance: float = 1e-10
    ground: Ground = LEVEL_GROUND

    def __post_init__(self) -> None:
        check_range("timestep", self.timestep, 1e-5, 0.01, unit="s")
        check_positive_int("n_psi", self.n_psi, lo=3, hi=200)
        check_positive_int("n_phi", self.n_phi, lo=3, hi=100)
        for name in ("contact_solref", "coupling_solref"):
            value = getattr(self, name)
            if len(value) != 2:
                raise InputError(f"{name} must be (time constant s, damping ratio)")
            check_range(f"{name} time constant", value[0], 2 * self.timestep, 1.0, unit="s")
            check_range(f"{name} damping ratio", value[1], 0.0, 10.0, lo_open=True)
        check_positive_int("iterations", self.iterations, lo=1, hi=10000)
        check_range("tolerance", self.tolerance, 0.0, 1e-3)
        if not isinstance(self.ground, Ground):
            raise InputError("ground must be a selfright.geometry.ground.Ground")


DEFAULT_OPTIONS = SimOptions()


def options_on(ground: Ground, options: SimOptions = DEFAULT_OPTIONS) -> SimOptions:
    """``options`` with ``ground`` (docs/terrain.md): ``options`` itself on the level ground.

    Parameters
    ----------
    ground : Ground
    options : SimOptions
    """
    if ground == options.ground:
        return options
    return dataclasses.replace(options, ground=ground)


def wing_hull_points(m: Morphology, side: str, options: SimOptions = DEFAULT_OPTIONS) -> np.ndarray:
    """The points of one wing whose convex hull is its collision geometry, in B at theta = 0.

    Parameters
    ----------
    m : Morphology
    side : {"left", "right"}
    options : SimOptions
        Its ``n_psi`` and ``n_phi`` set the sampling.

    Returns
    -------
    ndarray, shape (n_psi * n_phi, 3)
        Metres; the vertices of :func:`selfright.geometry.shape.wing_shell_mesh`.
    """
    verts, _ = wing_shell_mesh(m, side, options.n_psi, options.n_phi)
    return verts


def robot_of(m: Morphology, options: SimOptions = DEFAULT_OPTIONS) -> Robot:
    """The parametric robot of ``m`` as the simulator's one description (docs/robots.md).

    :func:`selfright.sim.robot.description_of` with the shell sampling and time step of
    ``options``; cached, so the same arguments give the same object.

    Parameters
    ----------
    m : Morphology
    options : SimOptions
    """
    return description_of(m, n_psi=options.n_psi, n_phi=options.n_phi, timestep=options.timestep)


# ---------------------------------------------------------------------------------------------
# The model, element by element


def model_spec(m: Morphology, options: SimOptions = DEFAULT_OPTIONS) -> mujoco.MjSpec:
    """The model of ``m`` as a fresh, uncompiled ``mujoco.MjSpec`` (structure: module docstring).

    The spec is :func:`robot_spec` of :func:`robot_of`: the parametric robot reaches MuJoCo
    through the same description as any other robot. It is the caller's to modify;
    :func:`build_model` compiles an unmodified one.

    Parameters
    ----------
    m : Morphology
    options : SimOptions
        Time step, solver settings and the wings' shell sampling.
    """
    return robot_spec(robot_of(m, options), options)


def robot_spec(robot: Robot, options: SimOptions = DEFAULT_OPTIONS) -> mujoco.MjSpec:
    """The MuJoCo model of a robot description as a fresh, uncompiled ``mujoco.MjSpec``.

    The one model builder of the toolkit (docs/robots.md): ground, light and solver settings of
    the module docstring, then the robot's links, joints, geoms, couplings, servos and sensors.

    Parameters
    ----------
    robot : Robot
    options : SimOptions
        Time step and solver settings.
    """
    spec = mujoco.MjSpec()
    spec.modelname = robot.name
    _set_compiler_and_options(spec, options)
    _set_visual(spec, robot.extent)
    _add_assets(spec, robot)
    _set_geom_defaults(spec, robot, options)
    bodies = {"": _add_world(spec, robot.extent, options.ground)}
    _set_ground_contact(spec, robot, options)
    for link in robot.links:
        bodies[link.name] = _add_link(bodies[link.parent or ""], link)
    _add_coupling(spec, robot, options)
    _add_loops(spec, robot, options)
    _add_servos(spec, robot)
    _add_sensors(spec, robot)
    return spec


def _set_compiler_and_options(spec: mujoco.MjSpec, o: SimOptions) -> None:
    spec.compiler.degree = False
    spec.compiler.inertiafromgeom = mujoco.mjtInertiaFromGeom.mjINERTIAFROMGEOM_FALSE
    spec.compiler.autolimits = True
    opt = spec.option
    opt.timestep = o.timestep
    # A slope tilts gravity, not the ground: world z stays the ground's normal (docs/terrain.md).
    opt.gravity = list(o.ground.gravity(G))
    opt.integrator = mujoco.mjtIntegrator.mjINT_IMPLICITFAST
    opt.solver = mujoco.mjtSolver.mjSOL_NEWTON
    opt.cone = mujoco.mjtCone.mjCONE_ELLIPTIC
    opt.iterations = o.iterations
    opt.ls_iterations = 50
    opt.tolerance = o.tolerance
    opt.enableflags |= int(mujoco.mjtEnableBit.mjENBL_ENERGY)


def _set_visual(spec: mujoco.MjSpec, extent: float) -> None:
    spec.stat.extent = extent
    spec.stat.center = [0.0, 0.0, 0.03]
    spec.visual.global_.offwidth = 1280
    spec.visual.global_.offheight = 960
    spec.visual.quality.shadowsize = 2048
    spec.visual.headlight.ambient = [0.35, 0.35, 0.35]
    spec.visual.headlight.diffuse = [0.45, 0.45, 0.45]
    spec.visual.headlight.specular = [0.1, 0.1, 0.1]


def _add_assets(spec: mujoco.MjSpec, robot: Robot) -> None:
    """Sky and ground textures, the ground material and each mesh geom's vertices."""
    spec.add_texture(
        name="sky",
        type=mujoco.mjtTexture.mjTEXTURE_SKYBOX,
        builtin=mujoco.mjtBuiltin.mjBUILTIN_GRADIENT,
        rgb1=[0.75, 0.82, 0.92],
        rgb2=[0.98, 0.98, 0.98],
        width=64,
        height=64,
    )
    spec.add_texture(
        name="grid",
        type=mujoco.mjtTexture.mjTEXTURE_2D,
        builtin=mujoco.mjtBuiltin.mjBUILTIN_CHECKER,
        rgb1=[0.9, 0.9, 0.86],
        rgb2=[0.75, 0.75, 0.72],
        width=256,
        height=256,
    )
    ground = spec.add_material(name="ground", texrepeat=[20.0, 20.0], reflectance=0.05)
    ground.textures[int(mujoco.mjtTextureRole.mjTEXROLE_RGB)] = "grid"
    for link in robot.links:
        for geom in link.geoms:
            if geom.kind == "mesh":
                assert geom.vertices is not None
                spec.add_mesh(name=_mesh_name(geom), uservert=geom.vertices.ravel())


def _mesh_name(geom: Geom) -> str:
    # The parametric wings' meshes keep their historical names (the model hash depends on them).
    return {"wing_left": "shell_left", "wing_right": "shell_right"}.get(
        geom.name, f"mesh_{geom.name}"
    )


def _set_geom_defaults(spec: mujoco.MjSpec, robot: Robot, o: SimOptions) -> None:
    """Every geom: ``condim = 3``, the robot's friction and the contact ``solref``."""
    geom = spec.default.geom
    geom.condim = 3
    geom.friction = [_robot_friction(robot, o.ground), 0.005, 0.0001]
    ground_solref = _ground_solref(robot, o)
    if robot.contact_solref is None and ground_solref is not None:
        geom.solref = list(ground_solref)
        geom.solimp = list(CONTACT_SOLIMP)
        return
    if robot.contact_solref is None:
        geom.solref = list(o.contact_solref)
        return
    if robot.contact_solref[0] < 2 * o.timestep:
        raise InputError(
            f"contact.stiffness_n_per_m: the contact's time constant "
            f"{robot.contact_solref[0]:.3g} s is below two time steps ({2 * o.timestep:g} s); "
            "make the contact softer or the time step smaller"
        )
    geom.solref = list(robot.contact_solref)
    geom.solimp = list(CONTACT_SOLIMP)


def _robot_friction(robot: Robot, ground: Ground) -> float:
    """The sliding friction of every geom without its own: the ground's, else the robot's."""
    return robot.friction if ground.friction is None else ground.friction


def _ground_solref(robot: Robot, o: SimOptions) -> tuple[float, float] | None:
    """The ``solref`` of a compliant ground (:func:`selfright.sim.robot.contact_solref` under
    the robot's total mass), or None for the stiff contact."""
    ground = o.ground
    if ground.stiffness is None:
        return None
    zeta = 1.0 if ground.damping_ratio is None else ground.damping_ratio
    mass = sum(link.inertial.mass for link in robot.links)
    solref = contact_solref(ground.stiffness, zeta, mass)
    if solref[0] < 2 * o.timestep:
        raise InputError(
            f"ground.stiffness_n_per_m: the contact's time constant {solref[0]:.3g} s is below "
            f"two time steps ({2 * o.timestep:g} s); make the ground softer or the time step "
            "smaller"
        )
    return solref


def _set_ground_contact(spec: mujoco.MjSpec, robot: Robot, o: SimOptions) -> None:
    """The ground geom's friction, ``condim`` and compliance (docs/terrain.md).

    MuJoCo gives a contact the larger friction of its two geoms (each of sliding, torsional and
    rolling) and the larger ``condim``, and the ``solmix``-weighted mean (here the plain mean)
    of their ``solref`` and ``solimp``.
    """
    ground = o.ground
    geom = spec.geom("ground")
    own = [g.friction for link in robot.links for g in link.geoms if g.friction is not None]
    friction = _robot_friction(robot, ground)
    torsion = 0.005 if ground.torsional_friction is None else ground.torsional_friction
    rolling = 0.0001 if ground.rolling_friction is None else ground.rolling_friction
    if own or ground.torsional_friction is not None or ground.rolling_friction is not None:
        # The ground takes the smallest sliding friction, so that each part's contacts have
        # its own.
        geom.friction = [min([friction, *own]), torsion, rolling]
    if ground.rolling_friction is not None:
        geom.condim = 6
    elif ground.torsional_friction is not None:
        geom.condim = 4
    solref = _ground_solref(robot, o)
    if solref is not None:
        geom.solref = list(solref)
        geom.solimp = list(CONTACT_SOLIMP)


def _add_world(spec: mujoco.MjSpec, extent: float, ground: Ground) -> mujoco.MjsBody:
    """Light and ground (a plane, or the height field of a rough ground); returns the world
    body."""
    world = spec.worldbody
    world.add_light(
        name="sun",
        pos=[0.0, 0.0, 1.5],
        dir=[0.0, 0.0, -1.0],
        type=mujoco.mjtLightType.mjLIGHT_DIRECTIONAL,
        diffuse=[0.8, 0.8, 0.8],
    )
    if ground.roughness is not None:
        _add_height_field(spec, world, ground)
        return world
    world.add_geom(
        name="ground",
        type=mujoco.mjtGeom.mjGEOM_PLANE,
        size=[0.0, 0.0, extent],
        material="ground",
        contype=_GROUND_CONTACT[0],
        conaffinity=_GROUND_CONTACT[1],
    )
    return world


def _add_height_field(spec: mujoco.MjSpec, world: mujoco.MjsBody, ground: Ground) -> None:
    """The rough ground as a MuJoCo height field named ``ground``, its surface at the field's
    heights (m): MuJoCo scales its elevations in [0, 1] by ``size[2]`` above the geom's z."""
    field = ground.roughness
    assert field is not None
    h = np.asarray(field.heights)
    lo, span = float(h.min()), float(h.max() - h.min())
    # A flat field still needs a positive elevation range.
    span = max(span, 1e-6)
    size_x, size_y = field.size
    n_y, n_x = h.shape
    spec.add_hfield(
        name="ground_heights",
        nrow=n_y,
        ncol=n_x,
        size=[size_x / 2, size_y / 2, span, max(span, 0.01)],
        userdata=((h - lo) / span).ravel().tolist(),
    )
    world.add_geom(
        name="ground",
        type=mujoco.mjtGeom.mjGEOM_HFIELD,
        hfieldname="ground_heights",
        pos=[0.0, 0.0, lo],
        material="ground",
        contype=_GROUND_CONTACT[0],
        conaffinity=_GROUND_CONTACT[1],
    )


def _add_link(parent: mujoco.MjsBody, link: Link) -> mujoco.MjsBody:
    """One link: its body, joints (a free joint for the base), mass properties, geoms, sites."""
    if link.parent is None:
        body = parent.add_body(name=link.name, pos=link.pos.tolist())
        body.add_freejoint(name="root")
    else:
        body = parent.add_body(name=link.name)
        if np.any(link.pos != 0.0):
            body.pos = link.pos.tolist()
    body.explicitinertial = True
    body.ipos = link.inertial.com
    body.mass = link.inertial.mass
    if len(link.inertial.inertia) == 3:
        body.inertia = link.inertial.inertia
    else:
        body.fullinertia = link.inertial.inertia.tolist()
    for j in link.joints:
        extra: dict[str, object] = {} if j.range is None else {"range": list(j.range)}
        for key in ("damping", "armature", "stiffness", "springref"):
            if getattr(j, key) != 0.0:
                extra[key] = getattr(j, key)
        body.add_joint(
            name=j.name,
            type=mujoco.mjtJoint.mjJNT_HINGE,
            pos=j.pos.tolist(),
            axis=j.axis.tolist(),
            **extra,
        )
    for g in link.geoms:
        _add_geom(body, g)
    for site in link.sites:
        body.add_site(name=site.name, pos=site.pos, size=site.size, rgba=list(site.rgba))
    return body


def _add_geom(body: mujoco.MjsBody, g: Geom) -> None:
    if g.kind == "box":
        geom = body.add_geom(
            name=g.name,
            type=mujoco.mjtGeom.mjGEOM_BOX,
            size=g.size.tolist(),
            pos=g.pos.tolist(),
            contype=_ROBOT_CONTACT[0],
            conaffinity=_ROBOT_CONTACT[1],
            rgba=list(g.rgba),
        )
    else:
        geom = body.add_geom(
            name=g.name,
            type=mujoco.mjtGeom.mjGEOM_MESH,
            meshname=_mesh_name(g),
            contype=_ROBOT_CONTACT[0],
            conaffinity=_ROBOT_CONTACT[1],
            rgba=list(g.rgba),
        )
    if g.friction is not None:
        geom.friction = [g.friction, 0.005, 0.0001]


def _add_coupling(spec: mujoco.MjSpec, robot: Robot, o: SimOptions) -> None:
    """Each coupling as a joint equality ``q_joint = poly(q_driver)``."""
    for c in robot.couplings:
        eq = spec.add_equality(
            name=c.name,
            type=mujoco.mjtEq.mjEQ_JOINT,
            name1=c.joint,
            name2=c.driver,
            solref=list(o.coupling_solref),
        )
        eq.data[0:5] = list(c.coef)


def _add_loops(spec: mujoco.MjSpec, robot: Robot, o: SimOptions) -> None:
    """Each closed loop as a ``connect`` equality, at the couplings' ``solref``."""
    for loop in robot.loops:
        eq = spec.add_equality(
            name=loop.name,
            type=mujoco.mjtEq.mjEQ_CONNECT,
            objtype=mujoco.mjtObj.mjOBJ_BODY,
            name1=loop.body1,
            name2=loop.body2,
            solref=list(o.coupling_solref),
        )
        eq.data[0:3] = loop.anchor.tolist()


def _add_servos(spec: mujoco.MjSpec, robot: Robot) -> None:
    """A position servo per :class:`~selfright.sim.robot.Servo` (no force limit at ``inf``)."""
    for s in robot.servos:
        limit = {} if np.isinf(s.torque_max) else {"forcerange": [-s.torque_max, s.torque_max]}
        servo = spec.add_actuator(
            name=s.name,
            trntype=mujoco.mjtTrn.mjTRN_JOINT,
            target=s.joint,
            ctrlrange=list(s.ctrl_range),
            **limit,
        )
        servo.set_to_position(kp=s.kp)


def _add_sensors(spec: mujoco.MjSpec, robot: Robot) -> None:
    """The named sensors of the module docstring, recorded at every step of the rollout."""
    S, O = mujoco.mjtSensor, mujoco.mjtObj
    base = robot.base.name
    spec.add_sensor(name="com", type=S.mjSENS_SUBTREECOM, objtype=O.mjOBJ_BODY, objname=base)
    spec.add_sensor(name="potential", type=S.mjSENS_E_POTENTIAL)
    # Kinetic energy from each part's CoM velocity, angular velocity and principal axes
    # (kinetic_energy): the e_kinetic sensor lags one step behind the state while stepping.
    for link in robot.links:
        part = link.name
        for prefix, kind in (("v", S.mjSENS_FRAMELINVEL), ("w", S.mjSENS_FRAMEANGVEL)):
            spec.add_sensor(name=f"{prefix}_{part}", type=kind, objtype=O.mjOBJ_BODY, objname=part)
        spec.add_sensor(
            name=f"q_{part}", type=S.mjSENS_FRAMEQUAT, objtype=O.mjOBJ_BODY, objname=part
        )
    for s in robot.servos:
        spec.add_sensor(
            name=s.torque_sensor,
            type=S.mjSENS_ACTUATORFRC,
            objtype=O.mjOBJ_ACTUATOR,
            objname=s.name,
        )
    for geom in robot.contact_geoms:
        # intprm: what to record (bit 0: whether a contact was found), how to reduce (none),
        # how many contacts (1).
        spec.add_sensor(
            name=f"touch_{geom}",
            type=S.mjSENS_CONTACT,
            objtype=O.mjOBJ_GEOM,
            objname=geom,
            reftype=O.mjOBJ_GEOM,
            refname="ground",
            intprm=[1, 0, 1],
        )


# ---------------------------------------------------------------------------------------------
# Compiled model, MJCF text and hash


def _spec_of(m: Morphology | Robot, options: SimOptions) -> mujoco.MjSpec:
    """:func:`model_spec` of a morphology, :func:`robot_spec` of a description."""
    return robot_spec(m, options) if isinstance(m, Robot) else model_spec(m, options)


def build_model(m: Morphology | Robot, options: SimOptions = DEFAULT_OPTIONS) -> mujoco.MjModel:
    """Compile the MuJoCo model of ``m`` from :func:`model_spec` (or :func:`robot_spec`).

    Returns a fresh copy each time (compiled models are cached), so callers may modify it.

    Parameters
    ----------
    m : Morphology or Robot
        A parametric robot, or any robot's description (docs/robots.md; cached by identity).
    options : SimOptions
    """
    return copy.copy(_compiled(m, options))


@lru_cache(maxsize=32)
def _compiled(m: Morphology | Robot, options: SimOptions) -> mujoco.MjModel:
    return _spec_of(m, options).compile()


def to_mjcf(m: Morphology | Robot, options: SimOptions = DEFAULT_OPTIONS) -> str:
    """MJCF text of the model of ``m``: ``MjSpec.to_xml`` of :func:`model_spec`, meshes inline.

    Numbers are written with 17 significant digits, so the text compiles to the same model as
    :func:`build_model`, bit for bit (MuJoCo's writer rounds to 6 digits by default).

    Parameters
    ----------
    m : Morphology or Robot
    options : SimOptions

    Returns
    -------
    str
        A complete MJCF document; ``mujoco.MjModel.from_xml_string`` compiles it.
    """
    return _mjcf_cached(m, options)


@lru_cache(maxsize=128)
def _mjcf_cached(m: Morphology | Robot, options: SimOptions) -> str:
    spec = _spec_of(m, options)
    # Write the model as built, not the compiler's results: a compiled mesh frame written back
    # as the geom's pose would be applied a second time when the text is compiled.
    spec.compiler.savecompiled = False
    with _full_precision_xml():
        return spec.to_xml()


@contextmanager
def _full_precision_xml() -> Iterator[None]:
    """Raise the precision of MuJoCo's XML writer to 17 digits (round trip) in this thread.

    MuJoCo exports the setting only as ``_mjPRIVATE__set_xml_precision`` of its library (a
    thread-local value); where the library or the symbol is missing, the text keeps MuJoCo's
    default of 6 digits and a warning says so.
    """
    library = _mujoco_library()
    if library is None:
        warnings.warn(
            f"MuJoCo {mujoco.__version__}: cannot raise the MJCF writer's precision; "
            "numbers in the MJCF text are rounded to 6 digits",
            RuntimeWarning,
            stacklevel=3,
        )
        yield
        return
    before = library._mjPRIVATE__get_xml_precision()
    library._mjPRIVATE__set_xml_precision(17)
    try:
        yield
    finally:
        library._mjPRIVATE__set_xml_precision(before)


@lru_cache(maxsize=1)
def _mujoco_library() -> ctypes.CDLL | None:
    """MuJoCo's shared library, already loaded by ``mujoco``, with its XML precision setting."""
    folder = Path(mujoco.__file__).parent
    for pattern in ("libmujoco.so*", "libmujoco*.dylib", "mujoco.dll"):
        for path in sorted(folder.glob(pattern)):
            try:
                library = ctypes.CDLL(str(path))
                library._mjPRIVATE__get_xml_precision.restype = ctypes.c_int
                library._mjPRIVATE__set_xml_precision.argtypes = [ctypes.c_int]
                library._mjPRIVATE__set_xml_precision.restype = None
            except (OSError, AttributeError):
                continue
            return library
    return None


def model_hash(m: Morphology | Robot, options: SimOptions = DEFAULT_OPTIONS) -> str:
    """SHA-256 (hex) of :func:`to_mjcf`: identifies the model in the results store.

    The text is the full-precision MJCF of the model, so two models with the same hash compile
    to the same MuJoCo model; it is a function of ``m``, ``options`` and MuJoCo's XML writer
    (the store records the MuJoCo version beside it).

    Parameters
    ----------
    m : Morphology or Robot
    options : SimOptions
    """
    return hashlib.sha256(to_mjcf(m, options).encode()).hexdigest()


# ---------------------------------------------------------------------------------------------
# Reading the model: sensors by name, ids and addresses


@dataclass(frozen=True)
class SensorLayout:
    """Where each named sensor lies in ``mjData.sensordata`` of a compiled model.

    Attributes
    ----------
    columns : dict of str to slice
        Sensor name to its columns, from the model's ``sensor_adr`` and ``sensor_dim``.
    """

    columns: dict[str, slice]

    @classmethod
    def of(cls, model: mujoco.MjModel) -> SensorLayout:
        """The layout of ``model``'s sensors.

        Parameters
        ----------
        model : mujoco.MjModel
            A compiled model (any model, not only :func:`build_model`'s).
        """
        columns = {}
        for i in range(model.nsensor):
            sensor = model.sensor(i)
            adr, dim = int(sensor.adr[0]), int(sensor.dim[0])
            columns[sensor.name] = slice(adr, adr + dim)
        return cls(columns)

    def read(self, sensordata: np.ndarray, *names: str) -> np.ndarray:
        """The named sensors' values, side by side, from ``sensordata`` (n, nsensordata).

        Parameters
        ----------
        sensordata : array_like, shape (n, nsensordata)
            Rows of ``mjData.sensordata``, one per recorded step (as ``mujoco.rollout``
            returns them); the units are each sensor's own.
        *names : str
            Sensor names (keys of :attr:`columns`); an unknown name raises ``KeyError``.

        Returns
        -------
        ndarray, shape (n, sum of the sensors' dimensions)
        """
        unknown = [name for name in names if name not in self.columns]
        if unknown:
            raise KeyError(f"no sensor named {unknown[0]!r}; sensors: {', '.join(self.columns)}")
        data = np.asarray(sensordata)
        if len(names) == 1:
            return data[:, self.columns[names[0]]]
        return np.concatenate([data[:, self.columns[name]] for name in names], axis=1)


def kinetic_energy(model: mujoco.MjModel, sensordata: np.ndarray) -> np.ndarray:
    """Kinetic energy (J) from the model's part sensors, shape (n,).

    .. math:: T = \\sum_b \\tfrac{1}{2} m_b |v_b|^2
              + \\tfrac{1}{2} (R_b^T\\omega_b)^T I_b (R_b^T\\omega_b)

    with each part's CoM velocity v_b, angular velocity omega_b and principal axes R_b
    (sensors ``v_<part>``, ``w_<part>``, ``q_<part>``).

    Parameters
    ----------
    model : mujoco.MjModel
        A model of :func:`build_model` (its bodies' masses and principal inertias are used,
        for every link with a ``v_<link>`` sensor).
    sensordata : ndarray, shape (n, nsensordata)
        The model's sensor values at n states.
    """
    return PartInertia.of(model).kinetic_energy(sensordata)


@dataclass(frozen=True, eq=False)  # holds arrays
class PartInertia:
    """What :func:`kinetic_energy` reads of a model, looked up once for many series.

    Attributes
    ----------
    columns : ndarray of int, shape (n_parts, 10)
        Each part's sensordata columns: ``v_<part>`` (m/s), ``w_<part>`` (rad/s) and
        ``q_<part>`` (its principal axes, a quaternion).
    mass : ndarray, shape (n_parts,)
        The parts' masses (kg).
    inertia : ndarray, shape (n_parts, 3)
        Their principal moments of inertia (kg m^2).
    """

    columns: np.ndarray
    mass: np.ndarray
    inertia: np.ndarray

    @classmethod
    def of(cls, model: mujoco.MjModel) -> PartInertia:
        """The parts of ``model`` (a model of :func:`build_model`): every link with a
        ``v_<link>`` sensor.

        Parameters
        ----------
        model : mujoco.MjModel
        """
        layout = SensorLayout.of(model)
        names = [name[2:] for name in layout.columns if name.startswith("v_")]
        columns = [
            np.r_[tuple(layout.columns[f"{kind}_{b}"] for kind in ("v", "w", "q"))] for b in names
        ]
        bodies = [mujoco.mj_name2id(model, mujoco.mjtObj.mjOBJ_BODY, b) for b in names]
        return cls(np.array(columns), model.body_mass[bodies], model.body_inertia[bodies])

    def kinetic_energy(self, sensordata: np.ndarray) -> np.ndarray:
        """:func:`kinetic_energy` (J), shape (n,), of the model's ``sensordata``
        (n, nsensordata).

        Parameters
        ----------
        sensordata : ndarray, shape (n, nsensordata)
        """
        parts = np.asarray(sensordata)[:, self.columns]
        v, w, q = parts[..., 0:3], parts[..., 3:6], parts[..., 6:10]
        # Angular velocity in the principal frame: rotate by the conjugate quaternion.
        qw, qv = q[..., :1], q[..., 1:]
        t = 2.0 * _cross(-qv, w)
        w_local = w + qw * t + _cross(-qv, t)
        lin = 0.5 * (self.mass * (v**2).sum(-1)).sum(-1)
        rot = 0.5 * (self.inertia * w_local**2).sum(-1).sum(-1)
        return lin + rot


def _cross(a: np.ndarray, b: np.ndarray) -> np.ndarray:
    """The cross products of 3-vectors (..., 3), as ``numpy.cross`` forms them (each
    component a difference of two products), without its set-up for general axes."""
    a0, a1, a2 = a[..., 0], a[..., 1], a[..., 2]
    b0, b1, b2 = b[..., 0], b[..., 1], b[..., 2]
    return np.stack([a1 * b2 - a2 * b1, a2 * b0 - a0 * b2, a0 * b1 - a1 * b0], axis=-1)


@dataclass(frozen=True)
class ModelIndex:
    """Addresses in a compiled model (ids and qpos/qvel offsets), looked up once.

    Attributes
    ----------
    body : int
        Id of the body ``body`` (the body box, with the free joint).
    wing : tuple of int
        Body ids of the wings (left, right).
    geom_body : int
        Geom id of the body box.
    geom_wing : tuple of int
        Geom ids of the wing shells (left, right).
    geom_ground : int
        Geom id of the ground plane.
    qpos_pitch, qpos_roll : tuple of int
        ``qpos`` addresses of the pitch and roll hinges (left, right).
    dof_pitch : tuple of int
        ``qvel`` (dof) addresses of the pitch hinges (left, right).
    """

    body: int
    wing: tuple[int, int]
    geom_body: int
    geom_wing: tuple[int, int]
    geom_ground: int
    qpos_pitch: tuple[int, int]
    qpos_roll: tuple[int, int]
    dof_pitch: tuple[int, int]

    @classmethod
    def of(cls, model: mujoco.MjModel) -> ModelIndex:
        """The addresses of ``model``.

        Parameters
        ----------
        model : mujoco.MjModel
            A model of :func:`build_model` (its elements are found by name).
        """

        def jid(name: str) -> int:
            return mujoco.mj_name2id(model, mujoco.mjtObj.mjOBJ_JOINT, name)

        def gid(name: str) -> int:
            return mujoco.mj_name2id(model, mujoco.mjtObj.mjOBJ_GEOM, name)

        def bid(name: str) -> int:
            return mujoco.mj_name2id(model, mujoco.mjtObj.mjOBJ_BODY, name)

        def per_side(address: np.ndarray, joint: str) -> tuple[int, int]:
            left, right = (int(address[jid(f"{joint}_{s}")]) for s in SIDES)
            return left, right

        return cls(
            body=bid("body"),
            wing=(bid("wing_left"), bid("wing_right")),
            geom_body=gid("body_box"),
            geom_wing=(gid("wing_left"), gid("wing_right")),
            geom_ground=gid("ground"),
            qpos_pitch=per_side(model.jnt_qposadr, "pitch"),
            qpos_roll=per_side(model.jnt_qposadr, "roll"),
            dof_pitch=per_side(model.jnt_dofadr, "pitch"),
        )
