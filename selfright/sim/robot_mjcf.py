"""A robot from MuJoCo's own MJCF, or a URDF through MuJoCo's loader (docs/robots.md).

MuJoCo reads the file (``mujoco.MjSpec.from_file``) and compiles it; the compiled model at
``qpos0`` is then read into the toolkit's :class:`~selfright.sim.robot.Robot`: each body a
link (frames turned to the base's axes), each hinge a joint, each colliding geom a box or a
convex mesh, each position actuator a servo, joint equalities couplings and connect equalities
loops. :func:`~selfright.sim.model.robot_spec` then builds the model as for any robot, with the
ground, the contacts, the solver settings and the sensors that the rollout reads, so an MJCF
robot runs through the one simulation path. What the description cannot hold is refused with
one line naming the element: slide and ball joints, tendons, actuators other than position
servos, other equalities, and more than one root body.
"""

from __future__ import annotations

import math
import tomllib
from collections.abc import Mapping
from dataclasses import replace
from pathlib import Path
from typing import Any

import mujoco
import numpy as np

from selfright.errors import InputError, check_range
from selfright.sim.robot import Connect, Coupling, Geom, Inertial, Joint, Link, Robot, Servo

SOURCE_SUFFIXES = (".xml", ".urdf")
"""Files MuJoCo's loader reads as a robot: MJCF and URDF."""
_PRIMITIVE_SAMPLES = 12  # points around a sphere's, capsule's or cylinder's circles


def _compiled(path: Path, key: str) -> tuple[str, mujoco.MjModel]:
    """The file's model name and compiled model."""
    if path.suffix.lower() not in SOURCE_SUFFIXES:
        raise InputError(f"{key} {str(path)!r} must be an MJCF (.xml) or URDF (.urdf) file")
    if not path.is_file():
        raise InputError(f"{key} {str(path)!r} does not exist")
    try:
        spec = mujoco.MjSpec.from_file(str(path))
        # A URDF's root link is fixed to the world, which would fuse it into the world body;
        # it is the floating base here.
        spec.compiler.fusestatic = False
        return spec.modelname or path.stem, spec.compile()
    except ValueError as exc:
        first = str(exc).strip().splitlines()[0] if str(exc).strip() else "unknown error"
        raise InputError(f"{key} {str(path)!r} could not be read by MuJoCo: {first}") from None


def robot_of_mjcf(
    path: str | Path,
    openings: tuple[str, str],
    *,
    servos: Mapping[str, tuple[float, float]] | None = None,
    friction: float | None = None,
    key: str = "mjcf",
) -> Robot:
    """The simulator's description of an MJCF or URDF robot (docs/robots.md).

    Parameters
    ----------
    path : str or Path
        The file (``.xml`` or ``.urdf``); its meshes are found as MuJoCo finds them.
    openings : (str, str)
        What a trial's left and right openings command: each an actuator's name, or a hinge's
        (its actuator, or a servo of ``servos``).
    servos : dict of str to (float, float), optional
        ``joint -> (kp N m/rad, torque limit N m)``: position servos to add on hinges without
        an actuator (a URDF has none).
    friction : float, optional
        Sliding friction of every geom; else each geom's own from the file.
    key : str
        The input key that named the file, for error messages.
    """
    name, model = _compiled(Path(path), key)
    data = mujoco.MjData(model)
    mujoco.mj_kinematics(model, data)
    base = _root_body(model, key)
    r0 = data.xmat[base].reshape(3, 3)
    links = [_link(model, data, b, base, r0, key) for b in range(base, model.nbody)]
    if not links[0].geoms:
        raise InputError(f"{key} body {links[0].name!r}: the base needs a colliding geom")
    servo_list, openings_named = _servos(model, openings, servos or {}, key)
    links = _add_actuator_damping(model, links)
    geoms = [g for link in links for g in link.geoms]
    mu = friction if friction is not None else geoms[0].friction
    assert mu is not None
    links = [_own_friction(link, mu, friction is not None) for link in links]
    points = np.vstack([g.points() for g in geoms])

    def opening_geom(servo: Servo) -> str:
        for link in links:
            if any(j.name == servo.joint for j in link.joints) and link.geoms:
                return link.geoms[0].name
        return links[0].geoms[0].name

    first = {s.name: s for s in servo_list}
    return Robot(
        name=f"selfright {name}",
        links=tuple(links),
        servos=tuple(servo_list),
        couplings=_couplings(model),
        openings=openings_named,
        friction=mu,
        friction_parts=(
            links[0].geoms[0].name,
            opening_geom(first[openings_named[0]]),
            opening_geom(first[openings_named[1]]),
        ),
        penetration_geom=links[0].geoms[0].name,
        extent=4.0 * float(np.max(np.ptp(points, axis=0))),
        loops=_loops(model, data, r0, key),
    )


def _root_body(model: mujoco.MjModel, key: str) -> int:
    roots = [b for b in range(1, model.nbody) if model.body_parentid[b] == 0]
    if len(roots) != 1 or roots[0] != 1:
        names = [model.body(b).name for b in roots]
        raise InputError(f"{key}: the robot needs exactly one root body (its base), got {names}")
    if model.ntendon:
        raise InputError(f"{key} tendon {model.tendon(0).name!r}: tendons are not taken")
    n = int(model.body_jntnum[1])
    adr = int(model.body_jntadr[1])
    if n > 1 or (n == 1 and model.jnt_type[adr] != mujoco.mjtJoint.mjJNT_FREE):
        raise InputError(
            f"{key} body {model.body(1).name!r}: the base may carry only a free joint "
            "(the simulator floats it on one)"
        )
    return 1


def _name(model: mujoco.MjModel, obj: Any, i: int, prefix: str) -> str:
    name = mujoco.mj_id2name(model, obj, i)
    return name if name else f"{prefix}{i}"


def _components(r: np.ndarray, principal: np.ndarray) -> np.ndarray:
    """Inertia ``r diag(principal) r^T`` as principal moments (3,) or 6 components."""
    if np.allclose(r, np.eye(3), atol=1e-12):
        return np.asarray(principal, dtype=float).copy()
    i = r @ np.diag(principal) @ r.T
    return np.array([i[0, 0], i[1, 1], i[2, 2], i[0, 1], i[0, 2], i[1, 2]])


def _link(
    model: mujoco.MjModel, data: mujoco.MjData, b: int, base: int, r0: np.ndarray, key: str
) -> Link:
    """Body ``b`` at ``qpos0`` as a link whose axes are the base's."""
    name = _name(model, mujoco.mjtObj.mjOBJ_BODY, b, "body")
    origin = data.xpos[b]
    joints = []
    for j in range(model.body_jntadr[b], model.body_jntadr[b] + model.body_jntnum[b]):
        if b == base:
            continue
        jname = _name(model, mujoco.mjtObj.mjOBJ_JOINT, j, "joint")
        if model.jnt_type[j] != mujoco.mjtJoint.mjJNT_HINGE:
            raise InputError(f"{key} joint {jname!r}: only hinge joints are taken")
        dof, adr = int(model.jnt_dofadr[j]), int(model.jnt_qposadr[j])
        lo, hi = (float(x) for x in model.jnt_range[j])
        joints.append(
            Joint(
                name=jname,
                pos=r0.T @ (data.xanchor[j] - origin),
                axis=r0.T @ data.xaxis[j],
                range=(lo, hi) if model.jnt_limited[j] else None,
                damping=float(model.dof_damping[dof]),
                armature=float(model.dof_armature[dof]),
                stiffness=float(model.jnt_stiffness[j]),
                springref=float(model.qpos_spring[adr]),
            )
        )
    rot = r0.T @ data.ximat[b].reshape(3, 3)
    inertial = Inertial(
        float(model.body_mass[b]),
        r0.T @ (data.xipos[b] - origin),
        _components(rot, model.body_inertia[b]),
    )
    geoms = tuple(
        _geom(model, data, g, origin, r0, key)
        for g in range(model.body_geomadr[b], model.body_geomadr[b] + model.body_geomnum[b])
        if model.geom_contype[g] or model.geom_conaffinity[g]
    )
    parent = (
        None
        if b == base
        else _name(model, mujoco.mjtObj.mjOBJ_BODY, model.body_parentid[b], "body")
    )
    if b == base:
        height = float(np.ptp(np.vstack([g.points() for g in geoms])[:, 2])) if geoms else 0.1
        pos = np.array([0.0, 0.0, 3 * height])
    else:
        pos = r0.T @ (origin - data.xpos[model.body_parentid[b]])
    return Link(name, parent, tuple(joints), inertial, geoms, pos=pos)


def _geom(
    model: mujoco.MjModel,
    data: mujoco.MjData,
    g: int,
    origin: np.ndarray,
    r0: np.ndarray,
    key: str,
) -> Geom:
    """A colliding geom as a box (axis-aligned with the base) or a convex mesh."""
    name = _name(model, mujoco.mjtObj.mjOBJ_GEOM, g, "geom")
    rot = r0.T @ data.geom_xmat[g].reshape(3, 3)
    pos = r0.T @ (data.geom_xpos[g] - origin)
    size = model.geom_size[g]
    rgba = tuple(float(c) for c in model.geom_rgba[g])
    friction = float(model.geom_friction[g, 0])
    t = mujoco.mjtGeom
    kind = int(model.geom_type[g])
    perm = np.abs(np.round(rot))
    if kind == t.mjGEOM_BOX and np.allclose(np.abs(rot), perm, atol=1e-12):
        return Geom(name, "box", size=perm @ size, pos=pos, rgba=rgba, friction=friction)  # type: ignore[arg-type]
    if kind == t.mjGEOM_BOX:
        local = np.array([[x, y, z] for x in (-1, 1) for y in (-1, 1) for z in (-1, 1)]) * size
    elif kind == t.mjGEOM_MESH:
        m = int(model.geom_dataid[g])
        adr, n = int(model.mesh_vertadr[m]), int(model.mesh_vertnum[m])
        local = np.array(model.mesh_vert[adr : adr + n], dtype=float)
    elif kind in (t.mjGEOM_SPHERE, t.mjGEOM_ELLIPSOID, t.mjGEOM_CAPSULE, t.mjGEOM_CYLINDER):
        local = _primitive_points(kind, size)
    else:
        raise InputError(
            f"{key} geom {name!r}: a {t(kind).name.removeprefix('mjGEOM_').lower()} cannot "
            "collide in the simulator (box, mesh, sphere, ellipsoid, capsule, cylinder)"
        )
    vertices = pos + local @ rot.T
    return Geom(name, "mesh", vertices=vertices, rgba=rgba, friction=friction)  # type: ignore[arg-type]


def _primitive_points(kind: int, size: np.ndarray) -> np.ndarray:
    """Points on a primitive whose hull stands in for it (m, geom frame): circles of
    :data:`_PRIMITIVE_SAMPLES` points at latitudes of 30 deg, and the poles."""
    t = mujoco.mjtGeom
    n = _PRIMITIVE_SAMPLES
    a = 2 * math.pi * np.arange(n) / n
    ring = np.c_[np.cos(a), np.sin(a), np.zeros(n)]
    if kind == t.mjGEOM_CYLINDER:
        r, h = size[0], size[1]
        return np.vstack([ring * r + [0, 0, -h], ring * r + [0, 0, h]])
    lat = np.radians([-60.0, -30.0, 0.0, 30.0, 60.0])
    sphere = np.vstack(
        [ring * math.cos(la) + [0, 0, math.sin(la)] for la in lat] + [[[0, 0, -1], [0, 0, 1]]]
    )
    if kind == t.mjGEOM_SPHERE:
        return sphere * size[0]
    if kind == t.mjGEOM_ELLIPSOID:
        return sphere * size
    r, h = size[0], size[1]  # capsule: two hemispheres at +-h
    return np.vstack([p * r + [0, 0, h if p[2] >= 0 else -h] for p in sphere])


def _servos(
    model: mujoco.MjModel,
    openings: tuple[str, str],
    extra: Mapping[str, tuple[float, float]],
    key: str,
) -> tuple[list[Servo], tuple[str, str]]:
    """The file's position actuators and the servos of ``extra``; the openings' servo names."""
    out = []
    for a in range(model.nu):
        name = _name(model, mujoco.mjtObj.mjOBJ_ACTUATOR, a, "actuator")
        kp = float(model.actuator_gainprm[a, 0])
        position = (
            model.actuator_trntype[a] == mujoco.mjtTrn.mjTRN_JOINT
            and model.actuator_gaintype[a] == mujoco.mjtGain.mjGAIN_FIXED
            and model.actuator_biastype[a] == mujoco.mjtBias.mjBIAS_AFFINE
            and model.actuator_biasprm[a, 1] == -kp
            and model.actuator_biasprm[a, 0] == 0.0
            and model.actuator_gear[a, 0] == 1.0
            and model.actuator_dyntype[a] == mujoco.mjtDyn.mjDYN_NONE
        )
        if not position:
            raise InputError(
                f"{key} actuator {name!r}: only position actuators on a hinge (a servo, gear 1) "
                "are taken"
            )
        joint = _name(model, mujoco.mjtObj.mjOBJ_JOINT, model.actuator_trnid[a, 0], "joint")
        out.append(_servo(model, name, joint, kp, a, key))
    by_joint = {s.joint: s.name for s in out}
    for joint, (kp, torque) in extra.items():
        if mujoco.mj_name2id(model, mujoco.mjtObj.mjOBJ_JOINT, joint) < 0:
            raise InputError(f"servo.{joint}: the file has no joint {joint!r}")
        if joint in by_joint:
            raise InputError(f"servo.{joint}: joint {joint!r} has an actuator in the file already")
        out.append(_servo(model, f"servo_{joint}", joint, kp, None, f"servo.{joint}", torque))
        by_joint[joint] = f"servo_{joint}"
    names = {s.name for s in out}
    chosen = []
    for side, what in zip(("left", "right"), openings, strict=True):
        if what in names:
            chosen.append(what)
        elif what in by_joint:
            chosen.append(by_joint[what])
        else:
            raise InputError(
                f"trial.{side} = {what!r} names no actuator nor actuated joint; actuators: "
                f"{', '.join(sorted(names)) or 'none'} (a joint without one needs [servo.<joint>])"
            )
    return out, (chosen[0], chosen[1])


def _servo(
    model: mujoco.MjModel,
    name: str,
    joint: str,
    kp: float,
    a: int | None,
    key: str,
    torque: float | None = None,
) -> Servo:
    j = mujoco.mj_name2id(model, mujoco.mjtObj.mjOBJ_JOINT, joint)
    if a is not None and model.actuator_ctrllimited[a]:
        ctrl = tuple(float(x) for x in model.actuator_ctrlrange[a])
    elif model.jnt_limited[j]:
        ctrl = tuple(float(x) for x in model.jnt_range[j])
    else:
        raise InputError(f"{key}: the servo of joint {joint!r} needs a ctrlrange or joint range")
    if torque is None:
        assert a is not None
        limited = bool(model.actuator_forcelimited[a])
        torque = float(np.max(np.abs(model.actuator_forcerange[a]))) if limited else math.inf
    return Servo(name, joint, kp, torque, (ctrl[0], ctrl[1]), f"torque_{name}")


def _add_actuator_damping(model: mujoco.MjModel, links: list[Link]) -> list[Link]:
    """A position actuator's ``kv`` as its joint's damping (the servo's damping)."""
    kv = {}
    for a in range(model.nu):
        joint = _name(model, mujoco.mjtObj.mjOBJ_JOINT, model.actuator_trnid[a, 0], "joint")
        kv[joint] = -float(model.actuator_biasprm[a, 2])
    out = []
    for link in links:
        joints = tuple(
            replace(j, damping=j.damping + kv[j.name]) if kv.get(j.name, 0.0) != 0.0 else j
            for j in link.joints
        )
        out.append(replace(link, joints=joints))
    return out


def _own_friction(link: Link, mu: float, forced: bool) -> Link:
    """Geoms keep a friction of their own only where it differs from the robot's."""
    geoms = tuple(
        replace(g, friction=None if forced or g.friction == mu else g.friction) for g in link.geoms
    )
    return replace(link, geoms=geoms)


def _couplings(model: mujoco.MjModel) -> tuple[Coupling, ...]:
    out = []
    for e in range(model.neq):
        if model.eq_type[e] != mujoco.mjtEq.mjEQ_JOINT:
            continue
        name = _name(model, mujoco.mjtObj.mjOBJ_EQUALITY, e, "equality")
        joint = _name(model, mujoco.mjtObj.mjOBJ_JOINT, model.eq_obj1id[e], "joint")
        driver = _name(model, mujoco.mjtObj.mjOBJ_JOINT, model.eq_obj2id[e], "joint")
        a, b, c, d, f = (float(x) for x in model.eq_data[e, 0:5])
        out.append(Coupling(name, joint, driver, (a, b, c, d, f)))
    return tuple(out)


def _loops(
    model: mujoco.MjModel, data: mujoco.MjData, r0: np.ndarray, key: str
) -> tuple[Connect, ...]:
    """Body ``connect`` equalities as loops, the anchor turned to the base's axes."""
    out = []
    for e in range(model.neq):
        name = _name(model, mujoco.mjtObj.mjOBJ_EQUALITY, e, "equality")
        if model.eq_type[e] == mujoco.mjtEq.mjEQ_JOINT:
            continue
        if (
            model.eq_type[e] != mujoco.mjtEq.mjEQ_CONNECT
            or model.eq_objtype[e] != mujoco.mjtObj.mjOBJ_BODY
        ):
            raise InputError(
                f"{key} equality {name!r}: only joint and body connect equalities are taken"
            )
        b1, b2 = int(model.eq_obj1id[e]), int(model.eq_obj2id[e])
        anchor = r0.T @ data.xmat[b1].reshape(3, 3) @ model.eq_data[e, 0:3]
        out.append(Connect(name, model.body(b1).name, model.body(b2).name, anchor))
    return tuple(out)


# ---------------------------------------------------------------------------------------------
# The robot file: an assembly, or an MJCF or URDF source


_SOURCE_KEYS = {"name", "source", "trial", "servo", "contact", "variation"}


def load_robot(path: str | Path) -> tuple[Robot, dict[str, Any] | None]:
    """The robot of a robot file (TOML) and its ``[variation]`` table (docs/robots.md).

    A file with a ``[source]`` table (``mjcf = "robot.xml"`` or ``urdf = "robot.urdf"``,
    relative to the file) is read by :func:`robot_of_mjcf` with ``[trial] left, right``
    naming actuators or joints, ``[servo.<joint>]`` servos on joints without an actuator and
    an optional ``[contact] friction``; any other file is an assembly
    (:func:`~selfright.sim.robot_assembly.robot_of_assembly`).

    Parameters
    ----------
    path : str or Path
    """
    from selfright.geometry.assembly import load_assembly
    from selfright.sim.robot_assembly import robot_of_assembly

    path = Path(path)
    try:
        doc = tomllib.loads(path.read_text())
    except (OSError, UnicodeDecodeError, tomllib.TOMLDecodeError):
        doc = {}
    if "source" not in doc:
        asm = load_assembly(path)
        return robot_of_assembly(asm), asm.variation
    unknown = sorted(set(doc) - _SOURCE_KEYS)
    if unknown:
        raise InputError(
            f"robot file has unknown keys {unknown}; with [source]: {sorted(_SOURCE_KEYS)}"
        )
    source = doc["source"]
    if not isinstance(source, Mapping) or len(source) != 1 or set(source) - {"mjcf", "urdf"}:
        raise InputError('source must be a table with one of mjcf = "FILE" or urdf = "FILE"')
    ((kind, file),) = source.items()
    trial = doc.get("trial")
    if not isinstance(trial, Mapping) or set(trial) != {"left", "right"}:
        raise InputError(
            "trial: a robot from a source needs [trial] left and right (actuators or joints)"
        )
    servos = {}
    for joint, spec in (doc.get("servo") or {}).items():
        if not isinstance(spec, Mapping) or set(spec) != {"kp_n_m_per_rad", "torque_max_n_m"}:
            raise InputError(f"servo.{joint} takes kp_n_m_per_rad and torque_max_n_m")
        kp = check_range(
            f"servo.{joint}.kp_n_m_per_rad", spec["kp_n_m_per_rad"], 0.0, None, lo_open=True
        )
        tm = check_range(
            f"servo.{joint}.torque_max_n_m", spec["torque_max_n_m"], 0.0, None, lo_open=True
        )
        servos[str(joint)] = (kp, tm)
    contact = doc.get("contact") or {}
    if not isinstance(contact, Mapping) or set(contact) - {"friction"}:
        raise InputError("contact: a robot from a source takes friction only")
    friction = contact.get("friction")
    if friction is not None:
        friction = check_range("contact.friction", friction, 0.0, 10.0, lo_open=True)
    robot = robot_of_mjcf(
        path.parent / str(file),
        (str(trial["left"]), str(trial["right"])),
        servos=servos,
        friction=friction,
        key=f"source.{kind}",
    )
    variation = doc.get("variation")
    if variation is not None and not isinstance(variation, Mapping):
        raise InputError("variation must be a table (the keys of a morphology file's)")
    return robot, None if variation is None else dict(variation)
