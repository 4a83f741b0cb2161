"""Assembly files and the simulator's robot description, both ways (docs/robots.md).

:func:`robot_of_assembly` turns an assembly (docs/assembly.md) into the :class:`Robot` that
the simulator builds its model from; :func:`write_assembly` writes a description (the study's
parametric robot included) as an assembly file with its meshes, so that a preset can be
edited as CAD and read back: every number is written with 17 significant digits, and the
robot read back simulates as the one written.
"""

from __future__ import annotations

import math
from pathlib import Path

import numpy as np

from selfright.errors import InputError
from selfright.geometry.assembly import Assembly, Part, inertia_components
from selfright.geometry.decompose import convex_pieces
from selfright.sim.robot import (
    Connect,
    Coupling,
    Geom,
    Inertial,
    Joint,
    Link,
    Robot,
    Servo,
    contact_solref,
)


def _base_index(asm: Assembly) -> int:
    for i, p in enumerate(asm.parts):
        if not p.joints and p.parent is None:
            return i
    raise InputError(
        "part: an assembly needs a base part (one without joint and parent) to be simulated"
    )


def _rotate(b: np.ndarray, v: np.ndarray) -> np.ndarray:
    """``b @ v`` for vectors or ``v @ b.T`` for rows, skipping the identity (bit for bit)."""
    if np.array_equal(b, np.eye(3)):
        return v
    return v @ b.T if v.ndim == 2 else b @ v


def _inertial(part: Part, b: np.ndarray) -> Inertial:
    if part.inertia_given is not None and np.array_equal(b, np.eye(3)):
        inertia = part.inertia_given
    else:
        inertia = inertia_components(b @ part.inertia @ b.T)
    if part.joints and float(np.max(inertia[:3])) <= 0.0:
        raise InputError(
            f"part {part.name!r} inertia_kg_m2: a moving part needs a positive inertia "
            "(its mesh encloses no volume; give inertia_kg_m2)"
        )
    return Inertial(part.mass, _rotate(b, part.com), inertia)


def _geoms(part: Part, b: np.ndarray, name: str) -> tuple[Geom, ...]:
    if part.collision == "none":
        return ()
    rgba = part.rgba or (0.6, 0.6, 0.6, 1.0)
    if part.box is not None:
        corners = _rotate(b, part.vertices)
        lo, hi = corners.min(axis=0), corners.max(axis=0)
        aligned = np.all((corners == lo) | (corners == hi))
        if aligned:
            size = np.abs(b) @ part.box[0] if not np.array_equal(b, np.eye(3)) else part.box[0]
            return (
                Geom(
                    name=name,
                    kind="box",
                    size=size / 2,
                    pos=_rotate(b, part.box[1]),
                    rgba=rgba,
                    friction=part.friction,
                ),
            )
        vertices = corners
    elif part.collision == "decompose":
        return _pieces(part, b, name, rgba)
    else:
        assert part.hull_vertices is not None
        vertices = _rotate(b, part.hull_vertices)
    return (Geom(name=name, kind="mesh", vertices=vertices, rgba=rgba, friction=part.friction),)


def _pieces(
    part: Part, b: np.ndarray, name: str, rgba: tuple[float, float, float, float]
) -> tuple[Geom, ...]:
    """``collision = "decompose"``: one mesh geom per convex piece, named ``<part>``,
    ``<part>:1``, ``<part>:2``, ... (the first keeps the part's name; docs/robots.md)."""
    assert part.faces is not None and part.decompose is not None
    pieces = convex_pieces(
        part.vertices, part.faces, part.decompose, key=f"part {part.name!r} collision"
    )
    return tuple(
        Geom(
            name=name if k == 0 else f"{name}:{k}",
            kind="mesh",
            vertices=_rotate(b, v),
            rgba=rgba,
            friction=part.friction,
        )
        for k, v in enumerate(pieces)
    )


def _loops(asm: Assembly) -> tuple[Connect, ...]:
    """``[[loop]]`` as connect equalities, the anchor in ``body1``'s frame (the body frame:
    an assembly's links have their frames at the base's origin at zero angles)."""
    return tuple(
        Connect(f"loop_{n}", loop.body1, loop.body2, _rotate(asm.body_from_cad, loop.anchor))
        for n, loop in enumerate(asm.loops, start=1)
    )


def _joint_names(asm: Assembly) -> dict[tuple[int, int], str]:
    """Each (part, joint) index pair's name: the joint's own, its variable's for the first
    joint of a variable, else ``<variable>@<part>``."""
    names: dict[tuple[int, int], str] = {}
    taken: set[str] = set()
    for i, p in enumerate(asm.parts):
        for k, j in enumerate(p.joints):
            name = j.name or (j.variable if j.variable not in taken else f"{j.variable}@{p.name}")
            if name in taken:
                raise InputError(f"part {p.name!r} joint name {name!r} is used twice")
            taken.add(name)
            names[i, k] = name
    return names


def robot_of_assembly(asm: Assembly) -> Robot:
    """The simulator's description of an assembly (docs/robots.md).

    Parts become links (the base: the first part without joint and parent), joints hinges in
    the body frame, ``[servo.<variable>]`` position servos on each variable's first joint,
    further joints of a variable and coupled variables joint equalities, ``[[loop]]`` connect
    equalities, ``[trial]`` the openings and ``[contact] friction`` the robot's friction; a
    part with ``collision = "decompose"`` collides through its mesh's convex pieces.

    Parameters
    ----------
    asm : Assembly
        Read by :func:`selfright.geometry.assembly.load_assembly`; it needs ``[servo]``,
        ``[trial]`` and ``[contact]`` tables (bad input: one line naming the key).
    """
    if asm.openings is None:
        raise InputError("trial: an assembly needs [trial] left and right to be simulated")
    if asm.friction is None:
        raise InputError("contact.friction: an assembly needs it to be simulated")
    base_i = _base_index(asm)
    names = _joint_names(asm)
    first: dict[str, tuple[str, float, int]] = {}
    for (i, k), name in names.items():
        j = asm.parts[i].joints[k]
        first.setdefault(j.variable, (name, j.scale, i))
    order = [base_i] + [i for i in range(len(asm.parts)) if i != base_i]
    links = [_link(asm, i, base_i, names, first) for i in order]
    servos = tuple(_servo(asm, v, first) for v in asm.servos)
    couplings = _couplings(asm, names, first)
    points = np.vstack([g.points() for link in links for g in link.geoms])
    geom_of = {asm.parts[i].name: links[n].geoms for n, i in enumerate(order)}
    base_geoms = links[0].geoms
    if not base_geoms:
        raise InputError(f"part {asm.parts[base_i].name!r} collision: the base needs a shape")

    def opening_geom(variable: str) -> str:
        g = geom_of[asm.parts[first[variable][2]].name]
        return g[0].name if g else base_geoms[0].name

    left, right = asm.openings
    mass = sum(link.inertial.mass for link in links)
    solref = None if asm.contact_stiffness is None else contact_solref(*asm.contact_stiffness, mass)
    return Robot(
        name=f"selfright {asm.name}",
        links=tuple(links),
        servos=servos,
        couplings=couplings,
        openings=(f"servo_{left}", f"servo_{right}"),
        friction=asm.friction,
        friction_parts=(base_geoms[0].name, opening_geom(left), opening_geom(right)),
        penetration_geom=base_geoms[0].name,
        extent=4.0 * float(np.max(np.ptp(points, axis=0))),
        contact_solref=solref,
        loops=_loops(asm),
    )


def _link(
    asm: Assembly,
    i: int,
    base_i: int,
    names: dict[tuple[int, int], str],
    first: dict[str, tuple[str, float, int]],
) -> Link:
    part, b = asm.parts[i], asm.body_from_cad
    joints = []
    for k, j in enumerate(part.joints):
        var = asm.variables[j.variable]
        servo = asm.servos.get(j.variable)
        primary = first[j.variable][0] == names[i, k]
        lim = None
        if var.limited:
            lo, hi = (
                sorted((j.scale * var.lo, j.scale * var.hi))
                if j.scale != 1.0
                else (
                    var.lo,
                    var.hi,
                )
            )
            lim = (lo, hi)
        damping = j.damping + (servo.damping if servo is not None and primary else 0.0)
        joints.append(
            Joint(
                name=names[i, k],
                pos=_rotate(b, j.origin),
                axis=_rotate(b, j.axis),
                range=lim,
                damping=damping,
                armature=j.armature,
                stiffness=j.stiffness,
                springref=j.springref,
            )
        )
    geoms = _geoms(part, b, part.name)
    if i == base_i:
        height = float(np.ptp(np.vstack([g.points() for g in geoms])[:, 2])) if geoms else 0.1
        return Link(
            part.name, None, (), _inertial(part, b), geoms, pos=np.array([0.0, 0.0, 3 * height])
        )
    parent = part.parent or asm.parts[base_i].name
    return Link(part.name, parent, tuple(joints), _inertial(part, b), geoms)


def _servo(asm: Assembly, variable: str, first: dict[str, tuple[str, float, int]]) -> Servo:
    joint, scale, _ = first[variable]
    if scale != 1.0:
        raise InputError(f"servo.{variable}: the first joint of {variable!r} must have scale 1")
    s, var = asm.servos[variable], asm.variables[variable]
    return Servo(
        name=f"servo_{variable}",
        joint=joint,
        kp=s.kp,
        torque_max=s.torque_max,
        ctrl_range=(var.lo, var.hi),
        torque_sensor=f"torque_{variable}",
    )


def _couplings(
    asm: Assembly, names: dict[tuple[int, int], str], first: dict[str, tuple[str, float, int]]
) -> tuple[Coupling, ...]:
    """Joint equalities: a variable's further joints follow its first; a coupled variable's
    first joint follows its driver's first, ``q = s_v sum_k c_k (p / s_d)^k``."""
    out = []
    for (i, k), name in names.items():
        j = asm.parts[i].joints[k]
        lead, s_lead, _ = first[j.variable]
        if lead != name:
            out.append(Coupling(f"coupling_{name}", name, lead, (0.0, j.scale / s_lead, 0, 0, 0)))
            continue
        var = asm.variables[j.variable]
        if var.coupled_to is None:
            continue
        driver, s_d, _ = first[var.coupled_to]
        c = var.coef
        coef = (
            c
            if s_lead == 1.0 and s_d == 1.0
            else tuple(s_lead * ck / s_d**n for n, ck in enumerate(c))
        )
        a, b1, c2, d3, e4 = (float(x) for x in coef)
        out.append(Coupling(f"coupling_{j.variable}", name, driver, (a, b1, c2, d3, e4)))
    return tuple(out)


# ---------------------------------------------------------------------------------------------
# Writing a description as an assembly file


def _num(x: float) -> str:
    return repr(float(x))


def _vec(v: np.ndarray | tuple[float, ...]) -> str:
    return "[" + ", ".join(_num(x) for x in v) + "]"


def _obj_text(geom: Geom) -> str:
    assert geom.vertices is not None
    lines = [f"v {_num(x)} {_num(y)} {_num(z)}" for x, y, z in geom.vertices]
    if geom.faces is not None:
        lines += [f"f {a + 1} {b + 1} {c + 1}" for a, b, c in geom.faces]
    return "\n".join(lines) + "\n"


def assembly_text(
    robot: Robot, stem: str, variation: dict[str, float] | None = None
) -> tuple[str, dict[str, Geom]]:
    """The assembly file (TOML) of a description and the meshes it names (docs/robots.md).

    Each servo's joint becomes a variable of that name with the servo's command range as its
    limits; a coupled joint a variable ``coupled_to`` its driver; the openings ``[trial]``.

    Parameters
    ----------
    robot : Robot
        A description whose links hang on the base with their frames at its origin, each with
        at most one geom, every coupling driven by a servo's joint.
    stem : str
        Prefix of the mesh files' names.
    variation : dict of str to float, optional
        A ``[variation]`` table to write (the keys of a morphology file's).

    Returns
    -------
    text : str
        The file.
    meshes : dict of str to Geom
        Mesh file name (relative to the file) to the geom to write there.
    """
    servo_of = {s.joint: s for s in robot.servos}
    out = [f"name = {robot.name.removeprefix('selfright ')!r}", 'unit = "m"', ""]
    out += ["[frame]", 'anterior = "+x"', 'dorsal = "+z"', "", "[contact]"]
    out += [f"friction = {_num(robot.friction)}", ""]
    left, right = (robot.servo(n).joint for n in robot.openings)
    out += ["[trial]", f"left = {left!r}", f"right = {right!r}", ""]
    if variation:
        out += ["[variation]"] + [f"{k} = {_num(v)}" for k, v in variation.items()] + [""]
    for s in robot.servos:
        lo, hi = s.ctrl_range
        damping = next(j.damping for link in robot.links for j in link.joints if j.name == s.joint)
        out += [f"[variables.{s.joint}]", f"min_deg = {_num(math.degrees(lo))}"]
        out += [f"max_deg = {_num(math.degrees(hi))}", ""]
        out += [f"[servo.{s.joint}]", f"kp_n_m_per_rad = {_num(s.kp)}"]
        out += [f"torque_max_n_m = {_num(s.torque_max)}"]
        out += [f"damping_n_m_s_per_rad = {_num(damping)}", ""]
    for c in robot.couplings:
        out += [f"[variables.{c.joint}]", f"coupled_to = {c.driver!r}", f"coef = {_vec(c.coef)}"]
        out.append("")
    meshes: dict[str, Geom] = {}
    for link in robot.links:
        out += _part_lines(link, stem, meshes, servo_of, robot.base.name)
    return "\n".join(out), meshes


def _part_lines(
    link: Link,
    stem: str,
    meshes: dict[str, Geom],
    servo_of: dict[str, Servo],
    base: str,
) -> list[str]:
    if len(link.geoms) > 1 or np.any(link.pos != 0.0) and link.parent is not None:
        raise InputError(f"link {link.name!r}: only one geom per link at the base's origin")
    out = ["[[part]]", f"name = {link.name!r}"]
    if link.geoms:
        g = link.geoms[0]
        if g.kind == "box":
            out.append(f"box = {{size = {_vec(2 * g.size)}, center = {_vec(g.pos)}}}")
        else:
            file = f"{stem}-{link.name}.obj"
            meshes[file] = g
            out.append(f"mesh = {file!r}")
        out.append(f"rgba = {_vec(g.rgba)}")
        if g.friction is not None:
            out.append(f"friction = {_num(g.friction)}")
    else:
        out.append("box = {size = [0.001, 0.001, 0.001]}")
        out.append('collision = "none"')
    i = link.inertial
    out += [f"mass_kg = {_num(i.mass)}", f"com = {_vec(i.com)}"]
    out.append(f"inertia_kg_m2 = {_vec(i.inertia)}")
    if link.joints:
        out.append("joints = [")
        for j in link.joints:
            fields = [f"name = {j.name!r}", f"variable = {j.name!r}"]
            fields += [f"axis = {_vec(j.axis)}", f"origin = {_vec(j.pos)}"]
            if j.name not in servo_of and j.damping != 0.0:
                fields.append(f"damping_n_m_s_per_rad = {_num(j.damping)}")
            for key, unit in (("stiffness", "n_m_per_rad"), ("armature", "kg_m2")):
                if getattr(j, key) != 0.0:
                    fields.append(f"{key}_{unit} = {_num(getattr(j, key))}")
            if j.springref != 0.0:
                fields.append(f"springref_deg = {_num(math.degrees(j.springref))}")
            out.append("    {" + ", ".join(fields) + "},")
        out.append("]")
    if link.parent is not None and link.parent != base:
        out.append(f"parent = {link.parent!r}")
    out.append("")
    return out


def assembly_files(
    robot: Robot, stem: str, variation: dict[str, float] | None = None
) -> dict[str, str]:
    """The files of a description as an assembly: ``<stem>.toml`` and its OBJ meshes.

    Parameters
    ----------
    robot : Robot
        See :func:`assembly_text`.
    stem : str
        The file's stem; meshes are ``<stem>-<link>.obj``.
    variation : dict of str to float, optional
        A ``[variation]`` table to write.

    Returns
    -------
    dict of str to str
        File name to text, the assembly file first.
    """
    text, meshes = assembly_text(robot, stem, variation)
    return {f"{stem}.toml": text} | {file: _obj_text(g) for file, g in meshes.items()}


def write_assembly(
    robot: Robot, folder: Path, stem: str, variation: dict[str, float] | None = None
) -> Path:
    """Write :func:`assembly_files` into ``folder`` (created if missing).

    Parameters
    ----------
    robot : Robot
        See :func:`assembly_text`.
    folder : Path
    stem : str
        The file's stem.
    variation : dict of str to float, optional
        A ``[variation]`` table to write.

    Returns
    -------
    Path
        The assembly file.
    """
    folder.mkdir(parents=True, exist_ok=True)
    for file, text in assembly_files(robot, stem, variation).items():
        (folder / file).write_text(text)
    return folder / f"{stem}.toml"
