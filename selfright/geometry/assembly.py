"""A robot from its CAD: mesh parts, a TOML assembly, its body frame and mass (docs/assembly.md).

An assembly file names the robot's parts, each a mesh (OBJ, STL or PLY, read by trimesh) with its
mass or density, an optional CoM, a pose in the CAD frame and, for a moving part, the joint that
poses it: a rotation about an axis through an origin, driven by a named variable (a wing angle).
The file declares which CAD axes point anteriorly and dorsally, so that the points reach the
landscape in the toolkit's body frame (x anterior, y left, z dorsal; docs/conventions.md) and
in metres, whatever the CAD used.
"""

from __future__ import annotations

import math
import tomllib
from collections.abc import Mapping
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np

from selfright.errors import InputError, check_finite, check_finite_array, check_range
from selfright.geometry.shape import MassProperties

UNITS = {"m": 1.0, "cm": 0.01, "mm": 0.001, "in": 0.0254}
"""Length units of an assembly file and their size in metres."""
MESH_SUFFIXES = (".obj", ".stl", ".ply")
"""Mesh formats a part may use."""
MESH_VERTICES_MAX = 2_000_000
"""Most vertices of all the parts together (each costs memory in every landscape cell block)."""
ANGLE_LIMIT_DEG = 720.0
"""Largest magnitude (deg) of a joint variable's value or range."""
_AXES = {"x": 0, "y": 1, "z": 2}


@dataclass(frozen=True)
class Joint:
    """A revolute joint of a part (docs/assembly.md); CAD frame, m.

    Attributes
    ----------
    axis : ndarray, shape (3,)
        Unit rotation axis in the CAD frame; a positive value turns right-handedly about it.
    origin : ndarray, shape (3,)
        A point on the axis in the CAD frame (m).
    variable : str
        The joint variable that drives it (for example ``"wing"``).
    scale : float
        The joint angle is ``scale * value`` (1; -1 mirrors a wing driven by the same variable).
    """

    axis: np.ndarray
    origin: np.ndarray
    variable: str
    scale: float = 1.0


@dataclass(frozen=True)
class Part:
    """One rigid part, posed in the CAD frame (docs/assembly.md); SI units.

    Attributes
    ----------
    name : str
        The part's name (its mesh's stem unless given).
    vertices : ndarray, shape (n, 3)
        The mesh's vertices after the part's pose, CAD frame (m).
    mass : float
        kg, > 0.
    com : ndarray, shape (3,)
        Centre of mass after the pose, CAD frame (m).
    inertia : ndarray, shape (3, 3)
        Inertia tensor about the part's CoM, CAD axes (kg m^2); zero for a part whose mesh
        encloses no volume (a point mass at its CoM).
    joint : Joint or None
        The joint that moves the part, or None for a part fixed to the body.
    """

    name: str
    vertices: np.ndarray
    mass: float
    com: np.ndarray
    inertia: np.ndarray
    joint: Joint | None = None


@dataclass(frozen=True)
class Variable:
    """A joint variable's default and range (deg at the file's edge, rad here).

    Attributes
    ----------
    name : str
        As the joints and ``--set`` name it.
    default, lo, hi : float
        Value when not set and the closed range of values (rad).
    """

    name: str
    default: float
    lo: float
    hi: float


@dataclass(frozen=True)
class Assembly:
    """A robot assembled from mesh parts (docs/assembly.md).

    Attributes
    ----------
    name : str
        The robot's name (the file's stem unless given).
    parts : tuple of Part
        The parts, CAD frame, m.
    body_from_cad : ndarray, shape (3, 3)
        Rotation from the CAD frame to the body frame (rows: the anterior, left and dorsal
        axes in CAD coordinates); a proper rotation (determinant +1).
    variables : dict of str to Variable
        Every joint variable, with its default and range.
    """

    name: str
    parts: tuple[Part, ...]
    body_from_cad: np.ndarray
    variables: dict[str, Variable]

    @property
    def mass(self) -> float:
        """Total mass (kg)."""
        return float(sum(p.mass for p in self.parts))

    @property
    def n_vertices(self) -> int:
        """Vertices of all the parts together."""
        return int(sum(len(p.vertices) for p in self.parts))


def axis_vector(name: str, value: object) -> np.ndarray:
    """A signed axis name (``"+x"``, ``"-z"``, ``"y"``) as a unit vector of the CAD frame.

    Parameters
    ----------
    name : str
        The key, for the error message.
    value : object
        The axis: an optional sign and one of x, y, z.
    """
    text = str(value).strip().lower()
    sign = -1.0 if text.startswith("-") else 1.0
    letter = text.lstrip("+-")
    if letter not in _AXES or len(text) - len(letter) > 1:
        raise InputError(f"{name} must be one of +x, -x, +y, -y, +z, -z, got {value!r}")
    out = np.zeros(3)
    out[_AXES[letter]] = sign
    return out


def body_frame(anterior: object, dorsal: object, left: object = None) -> np.ndarray:
    """The rotation from the CAD frame to the body frame (x anterior, y left, z dorsal).

    Parameters
    ----------
    anterior, dorsal : str
        The CAD axes that point forward and dorsally (``"+x"``, ``"-z"``), perpendicular.
    left : str or None
        The CAD axis that points to the robot's left, if the file declares it; it must make
        the frame right-handed (``left = dorsal x anterior``). None: derived so.

    Returns
    -------
    ndarray, shape (3, 3)
        Rows: the body's anterior, left and dorsal axes in CAD coordinates.
    """
    x = axis_vector("frame.anterior", anterior)
    z = axis_vector("frame.dorsal", dorsal)
    if abs(float(x @ z)) > 0.5:
        raise InputError(
            f"frame.anterior ({anterior}) and frame.dorsal ({dorsal}) must be different axes"
        )
    y = np.cross(z, x)
    if left is not None:
        given = axis_vector("frame.left", left)
        if not np.array_equal(given, y):
            raise InputError(
                f"frame.left = {left!r} makes a left-handed frame with anterior = {anterior!r} "
                f"and dorsal = {dorsal!r}; the right-handed left axis is "
                f"{_axis_name(y)} (or mirror the CAD model)"
            )
    return np.array([x, y, z])


def _axis_name(v: np.ndarray) -> str:
    k = int(np.argmax(np.abs(v)))
    return ("+" if v[k] > 0 else "-") + "xyz"[k]


def rpy_matrix(rpy: np.ndarray) -> np.ndarray:
    """``R = R_z(yaw) R_y(pitch) R_x(roll)`` of fixed-axis roll, pitch, yaw (rad).

    Parameters
    ----------
    rpy : ndarray, shape (3,)
        Roll about x, pitch about y, yaw about z (rad), applied in that order about the fixed
        CAD axes.
    """
    r, p, y = (float(a) for a in rpy)
    cr, sr, cp, sp, cy, sy = (
        math.cos(r),
        math.sin(r),
        math.cos(p),
        math.sin(p),
        math.cos(y),
        math.sin(y),
    )
    rx = np.array([[1.0, 0.0, 0.0], [0.0, cr, -sr], [0.0, sr, cr]])
    ry = np.array([[cp, 0.0, sp], [0.0, 1.0, 0.0], [-sp, 0.0, cp]])
    rz = np.array([[cy, -sy, 0.0], [sy, cy, 0.0], [0.0, 0.0, 1.0]])
    return rz @ ry @ rx


def axis_rotation(axis: np.ndarray, angle: float) -> np.ndarray:
    """The rotation by ``angle`` (rad) about the unit ``axis`` (Rodrigues), shape (3, 3).

    Parameters
    ----------
    axis : ndarray, shape (3,)
        Unit axis.
    angle : float
        Right-handed rotation angle (rad).
    """
    kx = np.array([[0.0, -axis[2], axis[1]], [axis[2], 0.0, -axis[0]], [-axis[1], axis[0], 0.0]])
    return np.eye(3) + math.sin(angle) * kx + (1.0 - math.cos(angle)) * (kx @ kx)


def read_mesh(path: Path, scale: float) -> tuple[np.ndarray, Any]:
    """Vertices (m) and the trimesh mesh of an OBJ, STL or PLY file in units of ``scale`` m.

    Parameters
    ----------
    path : Path
        The mesh file.
    scale : float
        Size of the file's length unit (m).

    Returns
    -------
    vertices : ndarray, shape (n, 3)
        In the mesh's own frame (m).
    mesh : trimesh.Trimesh
        The mesh, scaled to metres.
    """
    import trimesh

    if path.suffix.lower() not in MESH_SUFFIXES:
        raise InputError(f"part mesh {str(path)!r} must be an OBJ, STL or PLY file")
    if not path.is_file():
        raise InputError(f"part mesh {str(path)!r} does not exist")
    try:
        mesh = trimesh.load(str(path), force="mesh")
    except Exception as exc:  # trimesh raises many kinds on a damaged file
        raise InputError(f"part mesh {str(path)!r} could not be read: {exc}") from None
    if not isinstance(mesh, trimesh.Trimesh) or len(mesh.vertices) == 0:
        raise InputError(f"part mesh {str(path)!r} has no vertices")
    mesh.apply_scale(scale)
    vertices = check_finite_array(f"vertices of {path.name}", mesh.vertices, "m")
    return np.array(vertices, dtype=float), mesh


def _vector(name: str, value: object, scale: float) -> np.ndarray:
    v = check_finite_array(name, value)
    if v.shape != (3,):
        raise InputError(f"{name} must have 3 components, got shape {v.shape}")
    return np.asarray(v, dtype=float) * scale


def _mass_and_com(
    name: str, raw: Mapping[str, Any], mesh: Any, scale: float
) -> tuple[float, np.ndarray, np.ndarray]:
    """A part's mass (kg), CoM (m, mesh frame) and inertia about it (kg m^2, mesh axes)."""
    solid = bool(mesh.is_volume) and float(mesh.volume) > 0.0
    has_mass, has_density = "mass_kg" in raw, "density_kg_m3" in raw
    if has_mass == has_density:
        raise InputError(f"part {name!r} must give exactly one of mass_kg and density_kg_m3")
    if has_mass:
        mass = check_range(
            f"part {name!r} mass_kg", raw["mass_kg"], 0.0, None, lo_open=True, unit="kg"
        )
    elif not solid:
        raise InputError(
            f"part {name!r}: density_kg_m3 needs a closed mesh (watertight, outward normals); "
            "give mass_kg and com instead"
        )
    else:
        density = check_range(
            f"part {name!r} density_kg_m3",
            raw["density_kg_m3"],
            0.0,
            None,
            lo_open=True,
            unit="kg/m^3",
        )
        mass = density * float(mesh.volume)
    if "com" in raw:
        com = _vector(f"part {name!r} com", raw["com"], scale)
    elif solid:
        com = np.array(mesh.center_mass, dtype=float)
    else:
        raise InputError(
            f"part {name!r}: its mesh is not closed, so it has no solid centroid; give com"
        )
    inertia = np.zeros((3, 3))
    if solid:
        # trimesh's tensor is about the solid centroid for its density; shift it to ``com``.
        about_centroid = np.array(mesh.moment_inertia) * mass / float(mesh.mass)
        d = com - np.array(mesh.center_mass, dtype=float)
        inertia = about_centroid - mass * (np.outer(d, d) - (d @ d) * np.eye(3))
    return float(mass), com, inertia


def _joint(name: str, raw: object, scale: float, variables: set[str]) -> Joint | None:
    if raw is None:
        return None
    if not isinstance(raw, Mapping):
        raise InputError(f"part {name!r} joint must be a table {{axis, origin, variable}}")
    unknown = set(raw) - {"axis", "origin", "variable", "scale"}
    if unknown or "axis" not in raw or "variable" not in raw:
        raise InputError(
            f"part {name!r} joint takes axis, origin, variable and scale, got {sorted(raw)}"
        )
    axis = _vector(f"part {name!r} joint axis", raw["axis"], 1.0)
    norm = float(np.linalg.norm(axis))
    if norm < 1e-12:
        raise InputError(f"part {name!r} joint axis must not be zero")
    origin = _vector(f"part {name!r} joint origin", raw.get("origin", [0, 0, 0]), scale)
    variable = str(raw["variable"])
    variables.add(variable)
    k = check_range(f"part {name!r} joint scale", raw.get("scale", 1.0), -10.0, 10.0)
    return Joint(axis=axis / norm, origin=origin, variable=variable, scale=k)


def _pose(name: str, raw: object, scale: float) -> tuple[np.ndarray, np.ndarray]:
    """The part's pose (rotation (3, 3), translation (3,) m) in the CAD frame."""
    if raw is None:
        return np.eye(3), np.zeros(3)
    if not isinstance(raw, Mapping) or set(raw) - {"translation", "rpy_deg"}:
        raise InputError(f"part {name!r} pose must be a table {{translation, rpy_deg}}")
    t = _vector(f"part {name!r} pose translation", raw.get("translation", [0, 0, 0]), scale)
    rpy = _vector(f"part {name!r} pose rpy_deg", raw.get("rpy_deg", [0, 0, 0]), math.pi / 180)
    return rpy_matrix(rpy), t


def _unit(key: str, value: object) -> float:
    if value not in UNITS:
        raise InputError(f"{key} must be one of {', '.join(UNITS)}, got {value!r}")
    return UNITS[str(value)]


_PART_KEYS = {"name", "mesh", "unit", "mass_kg", "density_kg_m3", "com", "pose", "joint"}


def _part(folder: Path, raw: object, unit: float, index: int, variables: set[str]) -> Part:
    if not isinstance(raw, Mapping) or "mesh" not in raw:
        raise InputError(f"part {index + 1} must be a table with a mesh")
    unknown = sorted(set(raw) - _PART_KEYS)
    if unknown:
        raise InputError(
            f"part {index + 1} has unknown keys {unknown}; valid: {sorted(_PART_KEYS)}"
        )
    scale = _unit(f"part {index + 1} unit", raw["unit"]) if "unit" in raw else unit
    path = folder / str(raw["mesh"])
    name = str(raw.get("name", path.stem))
    vertices, mesh = read_mesh(path, scale)
    mass, com, inertia = _mass_and_com(name, raw, mesh, scale)
    rot, t = _pose(name, raw.get("pose"), scale)
    return Part(
        name=name,
        vertices=vertices @ rot.T + t,
        mass=mass,
        com=rot @ com + t,
        inertia=rot @ inertia @ rot.T,
        joint=_joint(name, raw.get("joint"), scale, variables),
    )


def _variables(raw: object, used: set[str]) -> dict[str, Variable]:
    table = raw if isinstance(raw, Mapping) else {}
    unknown = sorted(set(table) - used)
    if unknown:
        raise InputError(f"variables {unknown} drive no joint; joint variables: {sorted(used)}")
    out = {}
    lim = ANGLE_LIMIT_DEG
    for name in sorted(used):
        spec = table.get(name, {})
        if not isinstance(spec, Mapping) or set(spec) - {"default_deg", "min_deg", "max_deg"}:
            raise InputError(f"variables.{name} takes default_deg, min_deg and max_deg")
        lo = check_range(f"variables.{name}.min_deg", spec.get("min_deg", -lim), -lim, lim)
        hi = check_range(f"variables.{name}.max_deg", spec.get("max_deg", lim), lo, lim)
        default = check_range(
            f"variables.{name}.default_deg", spec.get("default_deg", 0.0), lo, hi, unit="deg"
        )
        out[name] = Variable(name, math.radians(default), math.radians(lo), math.radians(hi))
    return out


def load_assembly(path: str | Path) -> Assembly:
    """Read an assembly file (TOML, docs/assembly.md) and its meshes.

    Parameters
    ----------
    path : str or Path
        The assembly file; part meshes are found relative to its folder.
    """
    path = Path(path)
    try:
        doc = tomllib.loads(path.read_text())
    except FileNotFoundError:
        raise InputError(f"assembly file {str(path)!r} does not exist") from None
    except (OSError, UnicodeDecodeError, tomllib.TOMLDecodeError) as exc:
        raise InputError(f"assembly file {str(path)!r} could not be read: {exc}") from None
    unknown = sorted(set(doc) - {"name", "unit", "frame", "part", "variables"})
    if unknown:
        raise InputError(f"assembly file has unknown keys {unknown}")
    unit = _unit("unit", doc.get("unit", "m"))
    frame = doc.get("frame", {})
    if not isinstance(frame, Mapping) or set(frame) - {"anterior", "dorsal", "left"}:
        raise InputError("frame must be a table with anterior, dorsal and optionally left")
    rot = body_frame(frame.get("anterior", "+x"), frame.get("dorsal", "+z"), frame.get("left"))
    raw_parts = doc.get("part", [])
    if not isinstance(raw_parts, list) or not raw_parts:
        raise InputError("an assembly needs at least one [[part]]")
    used: set[str] = set()
    parts = tuple(_part(path.parent, p, unit, i, used) for i, p in enumerate(raw_parts))
    if sum(len(p.vertices) for p in parts) > MESH_VERTICES_MAX:
        raise InputError(f"the parts have more than {MESH_VERTICES_MAX} vertices; decimate them")
    return Assembly(
        name=str(doc.get("name", path.stem)),
        parts=parts,
        body_from_cad=rot,
        variables=_variables(doc.get("variables"), used),
    )


def joint_values(assembly: Assembly, values: Mapping[str, float] | None = None) -> dict[str, float]:
    """Every joint variable's value (rad): the given ones, checked, and the defaults.

    Parameters
    ----------
    assembly : Assembly
        The robot.
    values : mapping of str to float, optional
        Values (rad) by variable name, each within its variable's range.
    """
    given = dict(values or {})
    unknown = sorted(set(given) - set(assembly.variables))
    if unknown:
        names = ", ".join(sorted(assembly.variables)) or "none"
        raise InputError(f"unknown joint variable {unknown[0]!r}; this assembly has: {names}")
    out = {}
    for name, var in assembly.variables.items():
        v = given.get(name, var.default)
        v = check_finite(name, v, "rad")
        if not var.lo - 1e-12 <= v <= var.hi + 1e-12:
            raise InputError(
                f"{name} must be in [{math.degrees(var.lo):g}, {math.degrees(var.hi):g}] deg, "
                f"got {math.degrees(v):g} deg"
            )
        out[name] = v
    return out


def _part_transform(part: Part, values: Mapping[str, float]) -> tuple[np.ndarray, np.ndarray]:
    """The joint's rigid motion of ``part``: rotation (3, 3) and translation (3,), CAD frame."""
    if part.joint is None:
        return np.eye(3), np.zeros(3)
    j = part.joint
    rot = axis_rotation(j.axis, j.scale * float(values[j.variable]))
    return rot, j.origin - rot @ j.origin


def posed_points(assembly: Assembly, values: Mapping[str, float] | None = None) -> np.ndarray:
    """Every part's vertices at the joint ``values``, body frame (m), shape (n_vertices, 3).

    Parameters
    ----------
    assembly : Assembly
        The robot.
    values : mapping of str to float, optional
        Joint variables (rad); missing ones take their defaults (:func:`joint_values`).
    """
    vals = joint_values(assembly, values)
    chunks = []
    for part in assembly.parts:
        rot, t = _part_transform(part, vals)
        chunks.append(part.vertices @ rot.T + t)
    return np.concatenate(chunks) @ assembly.body_from_cad.T


def mass_properties(
    assembly: Assembly, values: Mapping[str, float] | None = None
) -> MassProperties:
    """Mass, CoM and inertia about the CoM of the posed assembly, body frame (docs/assembly.md).

    .. math:: c = \\frac{\\sum_k m_k c_k}{\\sum_k m_k}, \\qquad
              I = \\sum_k R_k I_k R_k^T + m_k (|d_k|^2 1 - d_k d_k^T), \\quad d_k = c_k - c.

    Parameters
    ----------
    assembly : Assembly
        The robot.
    values : mapping of str to float, optional
        Joint variables (rad); missing ones take their defaults.
    """
    vals = joint_values(assembly, values)
    masses, coms, tensors = [], [], []
    for part in assembly.parts:
        rot, t = _part_transform(part, vals)
        masses.append(part.mass)
        coms.append(rot @ part.com + t)
        tensors.append(rot @ part.inertia @ rot.T)
    m = np.array(masses)
    c = (m[:, None] * np.array(coms)).sum(axis=0) / m.sum()
    inertia = np.zeros((3, 3))
    for mk, ck, ik in zip(m, coms, tensors, strict=True):
        d = ck - c
        inertia += ik + mk * ((d @ d) * np.eye(3) - np.outer(d, d))
    b = assembly.body_from_cad
    return MassProperties(mass=float(m.sum()), com=b @ c, inertia=b @ inertia @ b.T)
