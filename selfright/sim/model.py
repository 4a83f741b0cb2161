"""The MuJoCo model of the winged robot, generated as MJCF from a morphology (SPEC 6).

The model is written as MJCF text (meshes inline, no side files) so that the exact model of
every result can be stored, hashed (:func:`model_hash`) and opened in MuJoCo's viewer
(``selfright export-mjcf``).

Structure, in the body frame B of SPEC 1 (x anterior, y left, z dorsal, origin at the
anterior-ventral edge of the body box):

* ``body``: the body box with a free joint; mass ``m_body`` at ``m.body_com`` with the
  principal inertia ``m.body_inertia`` (axes along B).
* ``wing_left`` and ``wing_right``: each a mesh geom built from the points of its half-shell
  (:func:`selfright.morphology.wing_shell_mesh`); MuJoCo collides and draws the convex hull of
  those points. Each wing body has its origin at B's origin and two hinges applied in order,
  which is MuJoCo's joint composition: first the pitch hinge about +y through
  H = (x_hinge, 0, z_hinge) (outer), then the roll hinge about +x (left) or -x (right) through
  P = (x_hinge, +-roll_axis_y, z_hinge), carried by the pitch (inner). This is the transform of
  :func:`selfright.morphology.wing_pose`. The roll follows the pitch through an equality
  constraint ``roll = roll_per_pitch * pitch``, so one servo drives both, as the robot's
  linkage did. Mass properties are the thin-shell ones of
  :func:`selfright.morphology.wing_mass_properties`, set explicitly (``inertiafromgeom`` is off:
  MuJoCo never infers inertia from a mesh here).
* Servos: a position actuator on each pitch hinge with ``kp = servo_kp``, force limited to
  ``+-servo_torque_max``, joint damping ``servo_damping`` on the pitch hinge, joint range
  ``[0, theta_wing_max]``.
* Contacts: only robot-ground pairs. Robot geoms have ``contype=2, conaffinity=1``, the ground
  ``contype=1, conaffinity=2``, so wings never touch the body or each other.
* Ground: the plane Z = 0; every geom has sliding friction ``m.friction`` (MuJoCo takes the
  larger of the two geoms' coefficients), ``condim=3``.
* Sensors (:data:`SENSORS`): the whole-robot CoM, potential energy, each part's velocities
  and principal axes (for the kinetic energy, :func:`kinetic_energy`), servo torques and the
  ground contacts of the body and of each wing, recorded inside the batched rollout.

Solver settings (:class:`SimOptions`): time step 1 ms, the ``implicitfast`` integrator (joint
damping and actuator velocity terms implicit), the Newton solver with an elliptic friction
cone, at most 100 iterations to a tolerance of 1e-10, contact ``solref = (0.005, 1)`` (a stiff,
critically damped contact for the rigid ground of the study) and the equality constraints of
the roll coupling at ``solref = (0.004, 1)``. Energy computation is enabled, so that
``mjData.energy`` holds the potential and kinetic energy (SPEC 6).
"""

from __future__ import annotations

import copy
import hashlib
from dataclasses import dataclass
from functools import lru_cache

import mujoco
import numpy as np

from selfright.errors import InputError, check_positive_int, check_range
from selfright.geometry.morphology import (
    G,
    Morphology,
    wing_mass_properties,
    wing_shell_mesh,
)

SIDES = ("left", "right")
"""Wing order of the model: actuators, pitch joints and controls are (left, right)."""


@dataclass(frozen=True)
class SimOptions:
    """Numerical settings of the model (SPEC 6). Defaults are the toolkit's choice.

    Attributes
    ----------
    timestep : float
        Integration step (s).
    n_psi, n_phi : int
        Samples of each wing's half-shell along it and around it; the collision hull is the
        convex hull of these ``n_psi * n_phi`` points. The speed effect of SPEC 8 is sensitive
        to this resolution.
    contact_solref : tuple of float
        MuJoCo contact ``solref`` (time constant in s, damping ratio).
    coupling_solref : tuple of float
        ``solref`` of the roll-pitch coupling constraint.
    iterations : int
        Maximum solver iterations per step.
    tolerance : float
        Solver tolerance.
    """

    timestep: float = 0.001
    n_psi: int = 32
    n_phi: int = 12
    contact_solref: tuple[float, float] = (0.005, 1.0)
    coupling_solref: tuple[float, float] = (0.004, 1.0)
    iterations: int = 100
    tolerance: float = 1e-10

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


DEFAULT_OPTIONS = SimOptions()


def _num(x: float) -> str:
    """A float as the shortest text that reads back exactly (stable for hashing)."""
    return repr(float(x))


def _vec(v: np.ndarray | tuple[float, ...]) -> str:
    return " ".join(_num(x) for x in np.asarray(v, dtype=float).ravel())


def wing_hull_points(m: Morphology, side: str, options: SimOptions = DEFAULT_OPTIONS) -> np.ndarray:
    """The points of one wing whose convex hull is its collision geometry, in B at theta = 0.

    Returns
    -------
    ndarray, shape (n_psi * n_phi, 3)
        Metres.
    """
    verts, _ = wing_shell_mesh(m, side, options.n_psi, options.n_phi)
    return verts


def to_mjcf(m: Morphology, options: SimOptions = DEFAULT_OPTIONS) -> str:
    """MJCF text of the model of ``m`` (SPEC 6), meshes inline.

    The text is a pure function of ``m`` and ``options`` (floats written with ``repr``), so
    :func:`model_hash` identifies the model.

    Parameters
    ----------
    m : Morphology
    options : SimOptions

    Returns
    -------
    str
        A complete MJCF document; ``mujoco.MjModel.from_xml_string`` compiles it.
    """
    return _mjcf_cached(m, options)


@lru_cache(maxsize=128)
def _mjcf_cached(m: Morphology, o: SimOptions) -> str:
    mu = _num(m.friction)
    friction = f"{mu} 0.005 0.0001"
    lb, wb, hb = m.l_body, m.w_body, m.h_body
    H = np.array([m.x_hinge, 0.0, m.z_hinge])
    c_solref = _vec(o.contact_solref)
    extent = max(m.L, m.W, lb) * 4.0
    lines = [
        f'<mujoco model="selfright {m.name}">',
        '  <compiler angle="radian" inertiafromgeom="false" autolimits="true"/>',
        f'  <option timestep="{_num(o.timestep)}" gravity="0 0 {_num(-G)}" '
        f'integrator="implicitfast" solver="Newton" cone="elliptic" '
        f'iterations="{o.iterations}" ls_iterations="50" tolerance="{_num(o.tolerance)}">',
        '    <flag energy="enable"/>',
        "  </option>",
        f'  <statistic extent="{_num(extent)}" center="0 0 0.03"/>',
        '  <visual><global offwidth="1280" offheight="960"/><quality shadowsize="2048"/>'
        '<headlight ambient="0.35 0.35 0.35" diffuse="0.45 0.45 0.45" specular="0.1 0.1 0.1"/>'
        "</visual>",
        "  <asset>",
        '    <texture name="sky" type="skybox" builtin="gradient" rgb1="0.75 0.82 0.92" '
        'rgb2="0.98 0.98 0.98" width="64" height="64"/>',
        '    <texture name="grid" type="2d" builtin="checker" rgb1="0.9 0.9 0.86" '
        'rgb2="0.75 0.75 0.72" width="256" height="256"/>',
        '    <material name="ground" texture="grid" texrepeat="20 20" reflectance="0.05"/>',
    ]
    for side in SIDES:
        points = _vec(wing_hull_points(m, side, o))
        lines.append(f'    <mesh name="shell_{side}" vertex="{points}"/>')
    lines += [
        "  </asset>",
        "  <default>",
        f'    <geom condim="3" friction="{friction}" solref="{c_solref}"/>',
        "  </default>",
        "  <worldbody>",
        '    <light name="sun" pos="0 0 1.5" dir="0 0 -1" directional="true" '
        'diffuse="0.8 0.8 0.8"/>',
        f'    <geom name="ground" type="plane" size="0 0 {_num(extent)}" material="ground" '
        'contype="1" conaffinity="2"/>',
        f'    <body name="body" pos="0 0 {_num(3 * hb)}">',
        '      <freejoint name="root"/>',
        f'      <inertial pos="{_vec(m.body_com)}" mass="{_num(m.m_body)}" '
        f'diaginertia="{_vec(m.body_inertia)}"/>',
        f'      <geom name="body_box" type="box" size="{_vec((lb / 2, wb / 2, hb / 2))}" '
        f'pos="{_vec((-lb / 2, 0.0, hb / 2))}" contype="2" conaffinity="1" '
        'rgba="0.25 0.25 0.3 1"/>',
        # Markers of B's axes for rendering only (no mass, no contacts).
        f'      <site name="nose" pos="0 0 {_num(hb / 2)}" size="{_num(hb / 5)}" '
        'rgba="0.9 0.2 0.1 1"/>',
    ]
    rgba = {"left": "0.85 0.55 0.15 0.9", "right": "0.2 0.5 0.85 0.9"}
    for side in SIDES:
        sgn = 1.0 if side == "left" else -1.0
        props = wing_mass_properties(m, side)
        I = props.inertia
        P = np.array([m.x_hinge, sgn * m.roll_axis_y, m.z_hinge])
        full = (I[0, 0], I[1, 1], I[2, 2], I[0, 1], I[0, 2], I[1, 2])
        lines += [
            f'      <body name="wing_{side}">',
            f'        <inertial pos="{_vec(props.com)}" mass="{_num(props.mass)}" '
            f'fullinertia="{_vec(full)}"/>',
            f'        <joint name="pitch_{side}" type="hinge" pos="{_vec(H)}" axis="0 1 0" '
            f'range="0 {_num(m.theta_wing_max)}" damping="{_num(m.servo_damping)}"/>',
            f'        <joint name="roll_{side}" type="hinge" pos="{_vec(P)}" '
            f'axis="{_vec((sgn, 0.0, 0.0))}"/>',
            f'        <geom name="wing_{side}" type="mesh" mesh="shell_{side}" contype="2" '
            f'conaffinity="1" rgba="{rgba[side]}"/>',
            "      </body>",
        ]
    lines += [
        "    </body>",
        "  </worldbody>",
        "  <equality>",
    ]
    for side in SIDES:
        lines.append(
            f'    <joint name="coupling_{side}" joint1="roll_{side}" joint2="pitch_{side}" '
            f'polycoef="0 {_num(m.roll_per_pitch)} 0 0 0" solref="{_vec(o.coupling_solref)}"/>'
        )
    lines += ["  </equality>", "  <actuator>"]
    for side in SIDES:
        lines.append(
            f'    <position name="servo_{side}" joint="pitch_{side}" kp="{_num(m.servo_kp)}" '
            f'forcerange="{_num(-m.servo_torque_max)} {_num(m.servo_torque_max)}" '
            f'ctrlrange="0 {_num(m.theta_wing_max)}"/>'
        )
    # Recorded at every step inside the batched rollout (see SENSORS for the layout).
    lines += [
        "  </actuator>",
        "  <sensor>",
        '    <subtreecom name="com" body="body"/>',
        '    <e_potential name="potential"/>',
        # Kinetic energy from each part's CoM velocity, angular velocity and principal axes
        # (kinetic_energy): the e_kinetic sensor lags one step behind the state while stepping.
        *(
            line
            for b in ("body", "wing_left", "wing_right")
            for line in (
                f'    <framelinvel name="v_{b}" objtype="body" objname="{b}"/>',
                f'    <frameangvel name="w_{b}" objtype="body" objname="{b}"/>',
                f'    <framequat name="q_{b}" objtype="body" objname="{b}"/>',
            )
        ),
        *(f'    <actuatorfrc name="torque_{s}" actuator="servo_{s}"/>' for s in SIDES),
        *(
            f'    <contact name="touch_{g}" geom1="{g}" geom2="ground" data="found" num="1"/>'
            for g in ("body_box", "wing_left", "wing_right")
        ),
        "  </sensor>",
        "</mujoco>",
        "",
    ]
    return "\n".join(lines)


def build_model(m: Morphology, options: SimOptions = DEFAULT_OPTIONS) -> mujoco.MjModel:
    """Compile the MuJoCo model of ``m`` (SPEC 6) from :func:`to_mjcf`.

    Returns a fresh copy each time (compiled models are cached), so callers may modify it.
    """
    return copy.copy(_compiled(m, options))


@lru_cache(maxsize=32)
def _compiled(m: Morphology, options: SimOptions) -> mujoco.MjModel:
    return mujoco.MjModel.from_xml_string(to_mjcf(m, options))


def model_hash(m: Morphology, options: SimOptions = DEFAULT_OPTIONS) -> str:
    """SHA-256 (hex) of the MJCF text of ``m``: identifies the model in the results store."""
    return hashlib.sha256(to_mjcf(m, options).encode()).hexdigest()


SENSORS = {
    "com": slice(0, 3),  # m, whole-robot CoM in W
    "potential": slice(3, 4),  # J, gravitational potential energy (Z = 0 reference)
    # For (body, left wing, right wing): CoM velocity in W (m/s), angular velocity in W
    # (rad/s) and the orientation of the principal axes (quaternion), 10 values each.
    "parts": slice(4, 34),
    "torque": slice(34, 36),  # N m, servo torques (left, right)
    "contact": slice(36, 39),  # -, ground contacts found: (body, left wing, right wing)
}
"""Layout of ``mjData.sensordata`` of the model."""


def kinetic_energy(model: mujoco.MjModel, sensordata: np.ndarray) -> np.ndarray:
    """Kinetic energy (J) from the model's part sensors, shape (n,) for (n, nsensordata).

    .. math:: T = \\sum_b \\tfrac{1}{2} m_b |v_b|^2
              + \\tfrac{1}{2} (R_b^T\\omega_b)^T I_b (R_b^T\\omega_b)

    with each part's CoM velocity v_b, angular velocity omega_b and principal axes R_b.
    """
    parts = np.asarray(sensordata)[:, SENSORS["parts"]].reshape(-1, 3, 10)
    bodies = [
        mujoco.mj_name2id(model, mujoco.mjtObj.mjOBJ_BODY, b)
        for b in ("body", "wing_left", "wing_right")
    ]
    v, w, q = parts[..., 0:3], parts[..., 3:6], parts[..., 6:10]
    # Angular velocity in the principal frame: rotate by the conjugate quaternion.
    qw, qv = q[..., :1], q[..., 1:]
    t = 2.0 * np.cross(-qv, w)
    w_local = w + qw * t + np.cross(-qv, t)
    lin = 0.5 * (model.body_mass[bodies] * (v**2).sum(-1)).sum(-1)
    rot = 0.5 * (model.body_inertia[bodies] * w_local**2).sum(-1).sum(-1)
    return lin + rot


@dataclass(frozen=True)
class ModelIndex:
    """Addresses in a compiled model (ids and qpos/qvel offsets), looked up once."""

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
        def jid(name: str) -> int:
            return mujoco.mj_name2id(model, mujoco.mjtObj.mjOBJ_JOINT, name)

        def gid(name: str) -> int:
            return mujoco.mj_name2id(model, mujoco.mjtObj.mjOBJ_GEOM, name)

        def bid(name: str) -> int:
            return mujoco.mj_name2id(model, mujoco.mjtObj.mjOBJ_BODY, name)

        return cls(
            body=bid("body"),
            wing=(bid("wing_left"), bid("wing_right")),
            geom_body=gid("body_box"),
            geom_wing=(gid("wing_left"), gid("wing_right")),
            geom_ground=gid("ground"),
            qpos_pitch=tuple(int(model.jnt_qposadr[jid(f"pitch_{s}")]) for s in SIDES),
            qpos_roll=tuple(int(model.jnt_qposadr[jid(f"roll_{s}")]) for s in SIDES),
            dof_pitch=tuple(int(model.jnt_dofadr[jid(f"pitch_{s}")]) for s in SIDES),
        )
