"""The robot as the simulator sees it: one articulated description (docs/robots.md).

A :class:`Robot` is a tree of rigid :class:`Link` s, the first of which (the base) floats on a
free joint; every other link hangs on its parent through hinge :class:`Joint` s, applied in
order (MuJoCo's joint composition: the first is the outermost). Each link has explicit mass
properties and :class:`Geom` s (boxes and convex meshes) that collide with the ground only.
:class:`Servo` s drive joints to commanded angles, :class:`Coupling` s tie a joint to another
(``q = c0 + c1 p + c2 p^2 + c3 p^3 + c4 p^4``, a MuJoCo joint equality), :class:`Connect` s
close kinematic loops (a MuJoCo connect equality), and
:attr:`Robot.openings` names the two servos that a trial's left and right openings command.

Two producers make one: :func:`description_of` for the study's parametric two-wing
:class:`~selfright.geometry.morphology.Morphology`, and an assembly file's reader. The MuJoCo model
is built from the description only (:func:`selfright.sim.model.robot_spec`), so both reach one
simulator. Every quantity is SI: metres, kilograms, seconds, radians, N m.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field
from functools import lru_cache

import numpy as np

from selfright.geometry.morphology import SERVO_ROTOR_INERTIA, Morphology
from selfright.geometry.shape import (
    body_hull_mesh,
    wing_hinge,
    wing_mass_properties,
    wing_shell_mesh,
)

GEOM_KINDS = ("box", "mesh")
"""Collision shapes of a link: a box (``size`` its half-sizes) or the convex hull of a mesh's
vertices."""


@dataclass(frozen=True, eq=False)
class Inertial:
    """A link's mass properties in its frame (docs/robots.md).

    Attributes
    ----------
    mass : float
        kg, > 0.
    com : ndarray, shape (3,)
        Centre of mass (m).
    inertia : ndarray, shape (3,) or (6,)
        About the CoM (kg m^2): principal moments along the link's axes (3,), or the full
        tensor as (Ixx, Iyy, Izz, Ixy, Ixz, Iyz) (6,).
    """

    mass: float
    com: np.ndarray
    inertia: np.ndarray


@dataclass(frozen=True, eq=False)
class Joint:
    """A hinge of a link on its parent, in the link's frame (docs/robots.md).

    Attributes
    ----------
    name : str
        The joint's name in the model.
    pos : ndarray, shape (3,)
        A point on the axis (m).
    axis : ndarray, shape (3,)
        Unit axis; positive angles turn right-handedly about it.
    range : tuple of float or None
        Joint limits (rad), or None for none.
    damping : float
        Viscous joint damping (N m s/rad).
    armature : float
        Rotor inertia added to the joint (kg m^2).
    stiffness : float
        A passive spring towards ``springref`` (N m/rad); 0: none.
    springref : float
        The spring's rest angle (rad).
    """

    name: str
    pos: np.ndarray
    axis: np.ndarray
    range: tuple[float, float] | None = None
    damping: float = 0.0
    armature: float = 0.0
    stiffness: float = 0.0
    springref: float = 0.0


@dataclass(frozen=True, eq=False)
class Geom:
    """A collision shape of a link, in the link's frame (docs/robots.md).

    Attributes
    ----------
    name : str
        The geom's name (its ground-contact sensor is ``touch_<name>``).
    kind : {"box", "mesh"}
        See :data:`GEOM_KINDS`.
    size : ndarray, shape (3,)
        Half-sizes of a box (m); unused for a mesh.
    pos : ndarray, shape (3,)
        Centre of a box (m); a mesh's vertices are given in the link's frame.
    vertices : ndarray, shape (n, 3) or None
        A mesh's vertices (m); MuJoCo collides with their convex hull.
    faces : ndarray, shape (k, 3) or None
        The mesh's triangles (vertex indices), for writing it to a file; MuJoCo takes the
        hull of the vertices whatever they are.
    rgba : tuple of float
        Colour for the viewer and renderings.
    friction : float or None
        Sliding friction coefficient of this geom; None: the robot's :attr:`Robot.friction`.
    """

    name: str
    kind: str
    size: np.ndarray = field(default_factory=lambda: np.zeros(3))
    pos: np.ndarray = field(default_factory=lambda: np.zeros(3))
    vertices: np.ndarray | None = None
    faces: np.ndarray | None = None
    rgba: tuple[float, float, float, float] = (0.6, 0.6, 0.6, 1.0)
    friction: float | None = None

    def points(self) -> np.ndarray:
        """The points whose convex hull is the geom, in its link's frame (m), shape (n, 3)."""
        if self.kind == "mesh":
            assert self.vertices is not None
            return self.vertices
        signs = np.array([[x, y, z] for x in (-1, 1) for y in (-1, 1) for z in (-1, 1)])
        return self.pos + signs * self.size


@dataclass(frozen=True, eq=False)
class Site:
    """A marker for renderings only (no mass, no contacts).

    Attributes
    ----------
    name : str
    pos, size : ndarray, shape (3,)
        Centre and half-sizes (m).
    rgba : tuple of float
        Colour.
    """

    name: str
    pos: np.ndarray
    size: np.ndarray
    rgba: tuple[float, float, float, float]


@dataclass(frozen=True, eq=False)
class Link:
    """A rigid body of the robot (docs/robots.md).

    Attributes
    ----------
    name : str
        The body's name in the model (its sensors are ``v_``, ``w_`` and ``q_<name>``).
    parent : str or None
        The link it hangs on; None for the base, which floats on a free joint.
    joints : tuple of Joint
        Hinges on the parent, outermost first; empty: fixed to the parent.
    inertial : Inertial
    geoms : tuple of Geom
    sites : tuple of Site
    pos : ndarray, shape (3,)
        The link frame's origin in its parent's frame at zero joint angles (m); the base's is
        its initial position.
    """

    name: str
    parent: str | None
    joints: tuple[Joint, ...]
    inertial: Inertial
    geoms: tuple[Geom, ...] = ()
    sites: tuple[Site, ...] = ()
    pos: np.ndarray = field(default_factory=lambda: np.zeros(3))


@dataclass(frozen=True, eq=False)
class Servo:
    """A position servo on a joint (docs/robots.md).

    The torque is ``clip(kp (u - q), -torque_max, torque_max)`` for the command ``u`` (rad);
    the servo's damping is the joint's :attr:`Joint.damping`.

    Attributes
    ----------
    name : str
        The actuator's name.
    joint : str
        The joint it drives.
    kp : float
        Stiffness (N m/rad).
    torque_max : float
        Torque limit (N m); ``inf``: none (an MJCF actuator without ``forcerange``).
    ctrl_range : tuple of float
        Range of commands (rad).
    torque_sensor : str
        Name of the sensor that records its torque.
    """

    name: str
    joint: str
    kp: float
    torque_max: float
    ctrl_range: tuple[float, float]
    torque_sensor: str


@dataclass(frozen=True, eq=False)
class Coupling:
    """``q_joint = sum_k coef[k] q_driver^k`` (k = 0..4), a MuJoCo joint equality.

    Attributes
    ----------
    name : str
    joint, driver : str
        The driven and the driving joint.
    coef : tuple of float
        Five polynomial coefficients (rad^(1-k)), the most MuJoCo's joint equality takes.
    """

    name: str
    joint: str
    driver: str
    coef: tuple[float, float, float, float, float]


@dataclass(frozen=True, eq=False)
class Connect:
    """A closed loop: a point of ``body2`` held at a point of ``body1``, a MuJoCo ``connect``
    equality (docs/robots.md).

    Attributes
    ----------
    name : str
    body1, body2 : str
        The two links.
    anchor : ndarray, shape (3,)
        The point in ``body1``'s frame (m); MuJoCo finds it in ``body2``'s frame at zero joint
        angles, where the loop must be closed.
    """

    name: str
    body1: str
    body2: str
    anchor: np.ndarray


@dataclass(frozen=True, eq=False)
class Robot:
    """The one description of a robot that the simulator builds its model from (docs/robots.md).

    Attributes
    ----------
    name : str
        The model's name.
    links : tuple of Link
        The base first, then each link after its parent.
    servos : tuple of Servo
    couplings : tuple of Coupling
    openings : tuple of str
        The servos that a trial's left and right openings command, (left, right).
    friction : float
        Sliding friction coefficient of every geom without its own (MuJoCo takes the larger of
        two geoms' coefficients in a contact).
    friction_parts : tuple of str
        The geoms whose friction a trial's ``friction_part_scale`` scales: (body, left, right).
    penetration_geom : str
        The base geom whose corners must never sink more than the rollout's limit below the
        ground (docs/simulation.md).
    extent : float
        Size of the scene (m): the ground's half-size and the viewer's zoom.
    contact_solref : tuple of float or None
        MuJoCo ``solref`` (time constant s, damping ratio) of every contact of this robot,
        with :data:`CONTACT_SOLIMP` (:func:`contact_solref`); None: the simulation options'.
    loops : tuple of Connect
        Closed kinematic loops (a four-bar linkage), each a ``connect`` equality.
    """

    name: str
    links: tuple[Link, ...]
    servos: tuple[Servo, ...]
    couplings: tuple[Coupling, ...]
    openings: tuple[str, str]
    friction: float
    friction_parts: tuple[str, str, str]
    penetration_geom: str
    extent: float
    contact_solref: tuple[float, float] | None = None
    loops: tuple[Connect, ...] = ()

    @property
    def base(self) -> Link:
        """The floating base link."""
        return self.links[0]

    @property
    def contact_geoms(self) -> tuple[str, ...]:
        """Every geom's name, link by link: the order of the ground-contact sensors."""
        return tuple(g.name for link in self.links for g in link.geoms)

    def servo(self, name: str) -> Servo:
        """The servo named ``name`` (``KeyError`` if none).

        Parameters
        ----------
        name : str
        """
        for s in self.servos:
            if s.name == name:
                return s
        raise KeyError(name)

    def geom(self, name: str) -> Geom:
        """The geom named ``name`` (``KeyError`` if none).

        Parameters
        ----------
        name : str
        """
        for link in self.links:
            for g in link.geoms:
                if g.name == name:
                    return g
        raise KeyError(name)

    def opening_range(self, side: int) -> tuple[float, float]:
        """The command range (rad) of an opening.

        Parameters
        ----------
        side : int
            0 for the left opening, 1 for the right.
        """
        return self.servo(self.openings[side]).ctrl_range

    def closed_points(self) -> np.ndarray:
        """Every collision point at zero joint angles, in the base frame (m), shape (n, 3).

        A link's frame sits at its :attr:`Link.pos` in its parent's at zero joint angles
        (links carry no rotation of their own).
        """
        origin = {self.base.name: np.zeros(3)}
        chunks = []
        for link in self.links:
            if link.parent is not None:
                origin[link.name] = origin[link.parent] + link.pos
            chunks += [g.points() + origin[link.name] for g in link.geoms]
        return np.vstack(chunks)


CONTACT_DMAX = 0.95
"""Impedance ``d`` of a contact given by its stiffness: MuJoCo's default ``solimp[1]``, here at
every penetration (:data:`CONTACT_SOLIMP`)."""
CONTACT_SOLIMP = (CONTACT_DMAX, CONTACT_DMAX, 0.001, 0.5, 2.0)
"""MuJoCo ``solimp`` of a contact given by its stiffness: a constant impedance, so that the
contact is a linear spring at every depth."""


CONTACTS_AT_REST = 4
"""Contacts of a robot resting on the ground that :func:`contact_solref` assumes: a face on
the ground (MuJoCo's box-plane collision gives its 4 corners)."""


def contact_solref(
    stiffness: float, damping_ratio: float, mass: float, contacts: int = CONTACTS_AT_REST
) -> tuple[float, float]:
    """MuJoCo ``solref`` of a ground contact of stiffness ``k`` (N/m) under ``mass`` (kg).

    In MuJoCo's soft constraints a contact at rest satisfies ``(1 - d) a0 + d a_ref = 0`` row
    by row, with ``a_ref = -k' r``, ``k' = 1 / (d tau^2 zeta^2)`` at a constant impedance
    ``d`` (:data:`CONTACT_SOLIMP`), and the impedance's approximate inverse mass ``1 / m`` of
    the body. A body of mass ``m`` resting on ``n`` contacts carries ``m g / n`` on each, so
    it sinks by ``r = (1 - d) g tau^2 zeta^2 / n``; setting that to the spring's ``m g / k``
    gives

    .. math:: \\tau = \\frac{1}{\\zeta} \\sqrt{\\frac{n m}{k (1 - d)}}

    The effective mass is the robot's total mass, resting on :data:`CONTACTS_AT_REST`
    contacts; on other numbers of contacts the sink scales by ``n / contacts``, and MuJoCo's
    approximate inverse mass (taken at the reference pose) makes it good to about 10 %
    (tests/test_robot.py; docs/robots.md).

    Parameters
    ----------
    stiffness : float
        k (N/m), > 0: the ground's stiffness under the resting robot.
    damping_ratio : float
        zeta, MuJoCo's damping ratio (1: critical), > 0.
    mass : float
        m (kg), > 0: the effective mass.
    contacts : int
        n, the contacts that carry it.

    Returns
    -------
    (float, float)
        ``(tau, zeta)``: the time constant (s) and the damping ratio.
    """
    tau = math.sqrt(contacts * mass / (stiffness * (1.0 - CONTACT_DMAX))) / damping_ratio
    return tau, damping_ratio


# ---------------------------------------------------------------------------------------------
# The parametric two-wing robot of the study

SIDES = ("left", "right")
_WING_RGBA = {"left": (0.85, 0.55, 0.15, 0.9), "right": (0.2, 0.5, 0.85, 0.9)}
WING_MASS_FLOOR = 1e-6
"""Smallest wing mass in the model, as a fraction of the body mass. MuJoCo needs a positive mass
and inertia on a body with joints, so a lighter wing (``mu = 0`` included: wings of negligible
mass) gets this mass, with its shell's inertia, in the model only (docs/inputs.md)."""
WING_ARMATURE = 20.0
"""Armature of the hinges of a wing at :data:`WING_MASS_FLOOR`, in units of
``servo_kp * timestep**2`` (kg m^2): a joint-space inertia that keeps the explicit servo
stable (its natural frequency times the step is 0.22) without adding mass, so the body feels
only the wings' shape. Without it such a wing diverges within 0.1 s."""


def description_of(m: Morphology, *, n_psi: int, n_phi: int, timestep: float) -> Robot:
    """The study's parametric two-wing robot as a :class:`Robot` (cached; docs/simulation.md).

    The structure is that of :mod:`selfright.sim.model`'s docstring: the body box on a free
    joint, two wing shells each on a pitch hinge (outer) and a roll hinge coupled to it
    (``roll = poly(pitch)``, :attr:`Morphology.roll_coef`), a position servo per pitch hinge.
    The structural options add to each wing's chain (docs/morphology.md): a spring hinge
    ``series_<side>`` after the pitch hinge for ``servo_series_stiffness``, and a spring hinge
    ``root_<side>`` about ``wing_root_axis`` before the roll hinge for ``wing_root_stiffness``; a chamfered or rounded
    body front makes the body's geom the hull of its points (a mesh, still named
    ``body_box``).

    Parameters
    ----------
    m : Morphology
    n_psi, n_phi : int
        Samples of each wing's half-shell (its collision hull's vertices).
    timestep : float
        The model's time step (s): it sets the armature of negligible wings.
    """
    return _description_cached(m, n_psi, n_phi, timestep)


@lru_cache(maxsize=64)
def _description_cached(m: Morphology, n_psi: int, n_phi: int, timestep: float) -> Robot:
    hb = m.h_body
    base = Link(
        name="body",
        parent=None,
        joints=(),
        inertial=Inertial(m.m_body, np.asarray(m.body_com), np.asarray(m.body_inertia)),
        geoms=(_body_geom(m),),
        # A marker of B's nose for rendering only.
        sites=(
            Site(
                "nose",
                np.array([0.0, 0.0, hb / 2]),
                np.array([hb / 5, 0.005, 0.005]),
                (0.9, 0.2, 0.1, 1.0),
            ),
        ),
        pos=np.array([0.0, 0.0, 3 * hb]),
    )
    links = [base] + [_wing_link(m, side, n_psi, n_phi, timestep) for side in SIDES]
    servos = tuple(
        Servo(
            name=f"servo_{side}",
            joint=f"pitch_{side}",
            kp=m.servo_kp,
            torque_max=m.servo_torque_max,
            ctrl_range=(0.0, m.theta_wing_max),
            torque_sensor=f"torque_{side}",
        )
        for side in SIDES
    )
    couplings = tuple(
        Coupling(f"coupling_{s}", f"roll_{s}", f"pitch_{s}", m.roll_coef) for s in SIDES
    )
    return Robot(
        name=f"selfright {m.name}",
        links=tuple(links),
        servos=servos,
        couplings=couplings,
        openings=("servo_left", "servo_right"),
        friction=m.friction,
        friction_parts=("body_box", "wing_left", "wing_right"),
        penetration_geom="body_box",
        extent=max(m.L, m.W, m.l_body) * 4.0,
    )


def _body_geom(m: Morphology) -> Geom:
    """The body's collision shape: its box, or the hull of a chamfered or rounded front."""
    lb, wb, hb = m.l_body, m.w_body, m.h_body
    rgba = (0.25, 0.25, 0.3, 1.0)
    if m.front_bevel > 0.0:
        verts, faces = body_hull_mesh(m)
        return Geom(name="body_box", kind="mesh", vertices=verts, faces=faces, rgba=rgba)
    return Geom(
        name="body_box",
        kind="box",
        size=np.array([lb / 2, wb / 2, hb / 2]),
        pos=np.array([-lb / 2, 0.0, hb / 2]),
        rgba=rgba,
    )


def _wing_joints(m: Morphology, side: str, armature: float) -> tuple[Joint, ...]:
    """The wing's hinges, outermost first: pitch (the servo's), the series spring, the
    compliant root, the coupled roll (docs/morphology.md)."""
    sgn = 1.0 if side == "left" else -1.0
    hinge_axis, hinge_pivot = wing_hinge(m, side)
    roll_pivot = np.array([m.x_hinge, sgn * m.roll_axis_y, m.z_hinge])
    roll_axis = np.array([sgn, 0.0, 0.0])
    series = m.servo_series_stiffness is not None
    rotor = m.servo_rotor_inertia if m.servo_rotor_inertia is not None else SERVO_ROTOR_INERTIA
    joints = [
        Joint(
            name=f"pitch_{side}",
            pos=hinge_pivot,
            axis=hinge_axis,
            range=(0.0, m.theta_wing_max),
            damping=m.servo_damping,
            armature=armature + rotor if series else armature,
        )
    ]
    if m.servo_series_stiffness is not None:
        joints.append(
            Joint(
                name=f"series_{side}",
                pos=hinge_pivot,
                axis=hinge_axis,
                damping=m.servo_series_damping or 0.0,
                armature=armature,
                stiffness=m.servo_series_stiffness,
            )
        )
    if m.wing_root_stiffness is not None:
        u = (0.0, 0.0, 1.0) if m.wing_root_axis is None else m.wing_root_axis
        root_axis = np.array(u) if sgn > 0.0 else np.array([0.0 - u[0], u[1], 0.0 - u[2]])
        joints.append(
            Joint(
                name=f"root_{side}",
                pos=roll_pivot,
                axis=root_axis,
                damping=m.wing_root_damping or 0.0,
                armature=armature,
                stiffness=m.wing_root_stiffness,
            )
        )
    joints.append(Joint(name=f"roll_{side}", pos=roll_pivot, axis=roll_axis, armature=armature))
    return tuple(joints)


def _wing_link(m: Morphology, side: str, n_psi: int, n_phi: int, timestep: float) -> Link:
    """One wing: thin-shell inertia (floored for negligible wings), pitch then roll hinge."""
    floor = WING_MASS_FLOOR * m.m_body
    negligible = m.m_wing < floor
    props = wing_mass_properties(m.replace(mu=2.0 * floor / m.m_total) if negligible else m, side)
    i = props.inertia
    armature = WING_ARMATURE * m.servo_kp * timestep**2 if negligible else 0.0
    verts, faces = wing_shell_mesh(m, side, n_psi, n_phi)
    return Link(
        name=f"wing_{side}",
        parent="body",
        joints=_wing_joints(m, side, armature),
        inertial=Inertial(
            props.mass,
            np.asarray(props.com),
            np.array([i[0, 0], i[1, 1], i[2, 2], i[0, 1], i[0, 2], i[1, 2]]),
        ),
        geoms=(
            Geom(
                name=f"wing_{side}",
                kind="mesh",
                vertices=verts,
                faces=faces,
                rgba=_WING_RGBA[side],
            ),
        ),
    )
