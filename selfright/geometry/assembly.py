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
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import numpy as np

from selfright.errors import InputError, check_finite, check_finite_array, check_range
from selfright.geometry.decompose import DecomposeOptions
from selfright.geometry.shape import MassProperties
from selfright.units import DEG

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
    name : str or None
        The joint's name in the simulator; None: the variable's name (docs/robots.md).
    damping : float
        Viscous damping (N m s/rad); a servo's damping is that of its variable's first joint.
    stiffness : float
        A passive spring (N m/rad) towards ``springref``; 0: none.
    springref : float
        The spring's rest angle (rad).
    armature : float
        Rotor inertia added to the joint (kg m^2).
    """

    axis: np.ndarray
    origin: np.ndarray
    variable: str
    scale: float = 1.0
    name: str | None = None
    damping: float = 0.0
    stiffness: float = 0.0
    springref: float = 0.0
    armature: float = 0.0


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
        The joint that moves the part (the first of :attr:`joints`), or None for a part
        fixed to the body.
    joints : tuple of Joint
        Every joint of the part on its parent, outermost first (docs/robots.md).
    parent : str or None
        The part it hangs on (moving with it); None: the body.
    box : ndarray, shape (2, 3) or None
        A box primitive in place of a mesh: its full edge lengths and its centre after the
        pose, CAD frame (m); its corners are :attr:`vertices`.
    inertia_given : ndarray, shape (3,) or (6,) or None
        The file's explicit inertia about the CoM (kg m^2, CAD axes): principal moments, or
        (Ixx, Iyy, Izz, Ixy, Ixz, Iyz); None: :attr:`inertia` comes from the mesh.
    friction : float or None
        The part's sliding friction coefficient; None: the assembly's.
    collision : {"hull", "decompose", "none"}
        The part's collision shape in the simulator: the convex hull of its vertices, the
        convex pieces of its mesh (:mod:`selfright.geometry.decompose`), or none.
    rgba : tuple of float or None
        Colour in renderings.
    hull_vertices : ndarray, shape (n, 3) or None
        A mesh part's vertices as the file lists them (none merged), after the pose, CAD
        frame (m): the simulator's collision hull; None for a box.
    faces : ndarray, shape (k, 3) or None
        The triangles of :attr:`vertices` (vertex indices) of a part to decompose; else None.
    decompose : DecomposeOptions or None
        CoACD's parameters of a part to decompose; else None.
    """

    name: str
    vertices: np.ndarray
    mass: float
    com: np.ndarray
    inertia: np.ndarray
    joint: Joint | None = None
    joints: tuple[Joint, ...] = ()
    parent: str | None = None
    box: np.ndarray | None = None
    inertia_given: np.ndarray | None = None
    friction: float | None = None
    collision: str = "hull"
    rgba: tuple[float, float, float, float] | None = None
    hull_vertices: np.ndarray | None = None
    faces: np.ndarray | None = None
    decompose: DecomposeOptions | None = None


@dataclass(frozen=True)
class Loop:
    """A closed kinematic loop: a point of two parts held together (docs/robots.md).

    Attributes
    ----------
    body1, body2 : str
        The two parts' names.
    anchor : ndarray, shape (3,)
        The point they share, CAD frame (m), with every joint at zero: a MuJoCo ``connect``
        equality (a ball joint closing the loop).
    """

    body1: str
    body2: str
    anchor: np.ndarray


@dataclass(frozen=True)
class Variable:
    """A joint variable's default and range (deg at the file's edge, rad here).

    Attributes
    ----------
    name : str
        As the joints and ``--set`` name it.
    default, lo, hi : float
        Value when not set and the closed range of values (rad).
    limited : bool
        Whether the file gives the range (then it is the joints' limits in the simulator).
    coupled_to : str or None
        A variable that sets this one: ``value = sum_k coef[k] driver^k``; such a variable
        is never set directly (docs/robots.md).
    coef : tuple of float
        The coupling's five polynomial coefficients.
    """

    name: str
    default: float
    lo: float
    hi: float
    limited: bool = False
    coupled_to: str | None = None
    coef: tuple[float, ...] = ()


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
    servos : dict of str to Servo
        A position servo per actuated variable (docs/robots.md).
    openings : tuple of str or None
        The variables that a simulated trial's left and right openings command.
    friction : float or None
        Sliding friction coefficient of every part without its own; None: not given.
    contact_stiffness : tuple of float or None
        ``[contact]`` stiffness (N/m) and damping ratio of the ground contact; None: the
        simulator's rigid default (docs/robots.md).
    variation : dict or None
        The file's ``[variation]`` table as written (the keys of a morphology file's, read
        where a trial is made, docs/robots.md); None: none.
    loops : tuple of Loop
        The ``[[loop]]`` tables: closed loops of the simulator (docs/robots.md).
    """

    name: str
    parts: tuple[Part, ...]
    body_from_cad: np.ndarray
    variables: dict[str, Variable]
    servos: dict[str, Servo] = field(default_factory=dict)
    openings: tuple[str, str] | None = None
    friction: float | None = None
    contact_stiffness: tuple[float, float] | None = None
    variation: dict[str, Any] | None = None
    loops: tuple[Loop, ...] = ()

    @property
    def mass(self) -> float:
        """Total mass (kg)."""
        return float(sum(p.mass for p in self.parts))

    @property
    def n_vertices(self) -> int:
        """Vertices of all the parts together."""
        return int(sum(len(p.vertices) for p in self.parts))


@dataclass(frozen=True)
class Servo:
    """A position servo on a joint variable (docs/robots.md); SI units.

    Attributes
    ----------
    variable : str
        The variable it drives (through the variable's first joint).
    kp : float
        Stiffness (N m/rad), > 0.
    torque_max : float
        Torque limit (N m), > 0.
    damping : float
        Damping of the driven joint (N m s/rad), >= 0.
    """

    variable: str
    kp: float
    torque_max: float
    damping: float = 0.0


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
    if "shell_thickness" in raw:
        return _shell_mass(name, raw, mesh, scale)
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


def shell_mass_properties(
    vertices: np.ndarray, faces: np.ndarray, mass: float
) -> tuple[np.ndarray, np.ndarray]:
    """CoM and inertia about it of a mass spread uniformly over a triangle mesh's surface.

    A thin shell (docs/robots.md): with each triangle's area A_k and vertices a, b, c,

    .. math:: \\int r r^T dA = \\frac{A_k}{12}\\left(a a^T + b b^T + c c^T
              + (a + b + c)(a + b + c)^T\\right),\\quad
              I = \\operatorname{tr}(S)\\,\\mathbb{1} - S

    with S the second moment about the CoM, times ``mass`` over the total area.

    Parameters
    ----------
    vertices : ndarray, shape (n, 3)
        m.
    faces : ndarray, shape (k, 3)
        Vertex indices of the triangles.
    mass : float
        kg.

    Returns
    -------
    com : ndarray, shape (3,)
        m.
    inertia : ndarray, shape (3, 3)
        kg m^2, about the CoM.
    """
    tri = vertices[faces]
    area = 0.5 * np.linalg.norm(np.cross(tri[:, 1] - tri[:, 0], tri[:, 2] - tri[:, 0]), axis=1)
    total = float(area.sum())
    if total <= 0.0:
        raise InputError("a thin shell needs a mesh of positive area")
    com = (area[:, None] * tri.mean(axis=1)).sum(axis=0) / total
    t = tri - com
    ssum = t.sum(axis=1)
    second = np.einsum("k,kij->ij", area, np.einsum("kvi,kvj->kij", t, t)) / 12.0
    second += np.einsum("k,ki,kj->ij", area, ssum, ssum) / 12.0
    s_com = second * mass / total
    return com, np.trace(s_com) * np.eye(3) - s_com


def _shell_mass(
    name: str, raw: Mapping[str, Any], mesh: Any, scale: float
) -> tuple[float, np.ndarray, np.ndarray]:
    """``shell_thickness`` (file unit): the part is a thin shell of its mesh's surface."""
    thickness = (
        check_range(
            f"part {name!r} shell_thickness", raw["shell_thickness"], 0.0, None, lo_open=True
        )
        * scale
    )
    vertices = np.array(mesh.vertices, dtype=float)
    faces = np.array(mesh.faces, dtype=int)
    if ("mass_kg" in raw) == ("density_kg_m3" in raw):
        raise InputError(f"part {name!r} must give exactly one of mass_kg and density_kg_m3")
    if "mass_kg" in raw:
        mass = check_range(f"part {name!r} mass_kg", raw["mass_kg"], 0.0, None, lo_open=True)
    else:
        density = check_range(
            f"part {name!r} density_kg_m3", raw["density_kg_m3"], 0.0, None, lo_open=True
        )
        mass = density * float(mesh.area) * thickness
    centroid, inertia = shell_mass_properties(vertices, faces, float(mass))
    com = _vector(f"part {name!r} com", raw["com"], scale) if "com" in raw else centroid
    d = com - centroid
    return float(mass), com, inertia - mass * (np.outer(d, d) - (d @ d) * np.eye(3))


_JOINT_KEYS = {
    "axis",
    "origin",
    "variable",
    "scale",
    "name",
    "damping_n_m_s_per_rad",
    "stiffness_n_m_per_rad",
    "springref_deg",
    "armature_kg_m2",
}


def _joint(name: str, raw: object, scale: float, variables: set[str]) -> Joint | None:
    if raw is None:
        return None
    if not isinstance(raw, Mapping):
        raise InputError(f"part {name!r} joint must be a table {{axis, origin, variable}}")
    unknown = set(raw) - _JOINT_KEYS
    if unknown or "axis" not in raw or "variable" not in raw:
        raise InputError(
            f"part {name!r} joint takes axis, variable and optionally "
            f"{', '.join(sorted(_JOINT_KEYS - {'axis', 'variable'}))}, got {sorted(raw)}"
        )
    axis = _vector(f"part {name!r} joint axis", raw["axis"], 1.0)
    norm = float(np.linalg.norm(axis))
    if norm < 1e-12:
        raise InputError(f"part {name!r} joint axis must not be zero")
    origin = _vector(f"part {name!r} joint origin", raw.get("origin", [0, 0, 0]), scale)
    variable = str(raw["variable"])
    variables.add(variable)
    k = check_range(f"part {name!r} joint scale", raw.get("scale", 1.0), -10.0, 10.0)

    def nonneg(key: str, unit: str) -> float:
        return check_range(f"part {name!r} joint {key}", raw.get(key, 0.0), 0.0, None, unit=unit)

    return Joint(
        # A unit axis stays as written (bit for bit); MuJoCo normalises it again.
        axis=axis if abs(norm - 1.0) <= 1e-12 else axis / norm,
        origin=origin,
        variable=variable,
        scale=k,
        name=str(raw["name"]) if "name" in raw else None,
        damping=nonneg("damping_n_m_s_per_rad", "N m s/rad"),
        stiffness=nonneg("stiffness_n_m_per_rad", "N m/rad"),
        springref=math.radians(
            check_range(
                f"part {name!r} joint springref_deg",
                raw.get("springref_deg", 0.0),
                -ANGLE_LIMIT_DEG,
                ANGLE_LIMIT_DEG,
            )
        ),
        armature=nonneg("armature_kg_m2", "kg m^2"),
    )


def _joints(name: str, raw: Mapping[str, Any], scale: float, variables: set[str]) -> tuple:
    """The part's joints, outermost first: ``joint`` (one table) or ``joints`` (a list)."""
    if "joint" in raw and "joints" in raw:
        raise InputError(f"part {name!r} gives both joint and joints; give one")
    if "joints" not in raw:
        one = _joint(name, raw.get("joint"), scale, variables)
        return () if one is None else (one,)
    chain = raw["joints"]
    if not isinstance(chain, list) or not chain:
        raise InputError(f"part {name!r} joints must be a non-empty list of joint tables")
    out = tuple(_joint(name, j, scale, variables) for j in chain)
    return tuple(j for j in out if j is not None)


def _pose(name: str, raw: object, scale: float) -> tuple[np.ndarray, np.ndarray]:
    """The part's pose (rotation (3, 3), translation (3,) m) in the CAD frame."""
    if raw is None:
        return np.eye(3), np.zeros(3)
    if not isinstance(raw, Mapping) or set(raw) - {"translation", "rpy_deg"}:
        raise InputError(f"part {name!r} pose must be a table {{translation, rpy_deg}}")
    t = _vector(f"part {name!r} pose translation", raw.get("translation", [0, 0, 0]), scale)
    rpy = _vector(f"part {name!r} pose rpy_deg", raw.get("rpy_deg", [0, 0, 0]), DEG)
    return rpy_matrix(rpy), t


def _unit(key: str, value: object) -> float:
    if value not in UNITS:
        raise InputError(f"{key} must be one of {', '.join(UNITS)}, got {value!r}")
    return UNITS[str(value)]


_PART_KEYS = {
    "name",
    "mesh",
    "box",
    "unit",
    "mass_kg",
    "density_kg_m3",
    "com",
    "inertia_kg_m2",
    "shell_thickness",
    "pose",
    "joint",
    "joints",
    "parent",
    "friction",
    "collision",
    "decompose",
    "rgba",
}
COLLISIONS = ("hull", "decompose", "none")
"""A part's collision shape in the simulator: the convex hull of its vertices, the convex
pieces of its mesh (CoACD, :mod:`selfright.geometry.decompose`), or none."""


def _decompose_options(
    name: str, raw: Mapping[str, Any], collision: str
) -> DecomposeOptions | None:
    """The part's ``decompose = {threshold, max_pieces, resolution}`` (CoACD's parameters)."""
    table = raw.get("decompose")
    if table is None:
        return DecomposeOptions() if collision == "decompose" else None
    keys = {"threshold", "max_pieces", "resolution"}
    if collision != "decompose" or not isinstance(table, Mapping) or set(table) - keys:
        raise InputError(
            f"part {name!r} decompose must be a table of {', '.join(sorted(keys))} "
            'and needs collision = "decompose"'
        )
    try:
        return DecomposeOptions(**{k: table[k] for k in table})
    except InputError as exc:
        raise InputError(f"part {name!r} {exc}") from None


def _box_mesh(name: str, raw: object, scale: float) -> tuple[Any, np.ndarray]:
    """A ``box = {size, center}`` primitive as a closed trimesh box and its (size, centre)."""
    import trimesh

    if not isinstance(raw, Mapping) or set(raw) - {"size", "center"} or "size" not in raw:
        raise InputError(f"part {name!r} box must be a table {{size, center}}")
    size = _vector(f"part {name!r} box size", raw["size"], scale)
    if np.any(size <= 0.0):
        raise InputError(f"part {name!r} box size must be positive, got {size / scale}")
    center = _vector(f"part {name!r} box center", raw.get("center", [0, 0, 0]), scale)
    transform = np.eye(4)
    transform[:3, 3] = center
    return trimesh.creation.box(extents=size, transform=transform), np.array([size, center])


def _given_inertia(name: str, raw: Mapping[str, Any], rot: np.ndarray) -> np.ndarray | None:
    """``inertia_kg_m2`` (3 principal moments or 6 components) turned by the pose."""
    if "inertia_kg_m2" not in raw:
        return None
    v = check_finite_array(f"part {name!r} inertia_kg_m2", raw["inertia_kg_m2"], "kg m^2")
    if v.shape not in ((3,), (6,)) or np.any(v[:3] < 0.0):
        raise InputError(
            f"part {name!r} inertia_kg_m2 must be [Ixx, Iyy, Izz] or "
            "[Ixx, Iyy, Izz, Ixy, Ixz, Iyz] with non-negative moments (kg m^2)"
        )
    v = np.asarray(v, dtype=float)
    if np.array_equal(rot, np.eye(3)):
        return v
    return inertia_components(rot @ inertia_tensor(v) @ rot.T)


def inertia_tensor(v: np.ndarray) -> np.ndarray:
    """The (3, 3) tensor of principal moments (3,) or (Ixx, Iyy, Izz, Ixy, Ixz, Iyz) (6,).

    Parameters
    ----------
    v : ndarray, shape (3,) or (6,)
        kg m^2.
    """
    if len(v) == 3:
        return np.diag(v)
    xx, yy, zz, xy, xz, yz = v
    return np.array([[xx, xy, xz], [xy, yy, yz], [xz, yz, zz]])


def inertia_components(i: np.ndarray) -> np.ndarray:
    """(Ixx, Iyy, Izz, Ixy, Ixz, Iyz) of a (3, 3) tensor (kg m^2), shape (6,).

    Parameters
    ----------
    i : ndarray, shape (3, 3)
    """
    return np.array([i[0, 0], i[1, 1], i[2, 2], i[0, 1], i[0, 2], i[1, 2]])


def _part(folder: Path, raw: object, unit: float, index: int, variables: set[str]) -> Part:
    if not isinstance(raw, Mapping) or ("mesh" in raw) == ("box" in raw):
        raise InputError(f"part {index + 1} must be a table with a mesh or a box (one of them)")
    unknown = sorted(set(raw) - _PART_KEYS)
    if unknown:
        raise InputError(
            f"part {index + 1} has unknown keys {unknown}; valid: {sorted(_PART_KEYS)}"
        )
    scale = _unit(f"part {index + 1} unit", raw["unit"]) if "unit" in raw else unit
    box = raw_vertices = None
    if "mesh" in raw:
        path = folder / str(raw["mesh"])
        name = str(raw.get("name", path.stem))
        vertices, mesh = read_mesh(path, scale)
        raw_vertices = _file_vertices(path, scale)
    else:
        name = str(raw.get("name", f"part {index + 1}"))
        mesh, box = _box_mesh(name, raw["box"], scale)
        vertices = np.array(mesh.vertices, dtype=float)
    mass, com, inertia = _mass_and_com(name, raw, mesh, scale)
    rot, t = _pose(name, raw.get("pose"), scale)
    given = _given_inertia(name, raw, rot)
    if box is not None:
        box = np.array([box[0], rot @ box[1] + t])
    joints = _joints(name, raw, scale, variables)
    collision = str(raw.get("collision", "hull"))
    if collision not in COLLISIONS:
        raise InputError(f"part {name!r} collision must be one of {', '.join(COLLISIONS)}")
    decompose = _decompose_options(name, raw, collision)
    friction = raw.get("friction")
    if friction is not None:
        friction = check_range(f"part {name!r} friction", friction, 0.0, 10.0, lo_open=True)
    rgba = raw.get("rgba")
    if rgba is not None:
        rgba = tuple(float(c) for c in check_finite_array(f"part {name!r} rgba", rgba))
        if len(rgba) != 4:
            raise InputError(f"part {name!r} rgba must have 4 components")
    return Part(
        name=name,
        vertices=vertices @ rot.T + t,
        mass=mass,
        com=rot @ com + t,
        inertia=rot @ inertia @ rot.T if given is None else inertia_tensor(given),
        joint=joints[0] if joints else None,
        joints=joints,
        parent=str(raw["parent"]) if "parent" in raw else None,
        box=box,
        inertia_given=given,
        friction=friction,
        collision=collision,
        rgba=rgba,
        hull_vertices=None if raw_vertices is None else raw_vertices @ rot.T + t,
        faces=None if decompose is None else np.array(mesh.faces, dtype=np.int64),
        decompose=decompose,
    )


def _file_vertices(path: Path, scale: float) -> np.ndarray:
    """A mesh file's vertices in the file's order, none merged (m), shape (n, 3)."""
    import trimesh

    mesh: Any = trimesh.load(str(path), force="mesh", process=False)
    v = np.array(mesh.vertices, dtype=np.float64)
    return v if scale == 1.0 else v * scale


def _variables(raw: object, used: set[str]) -> dict[str, Variable]:
    table = raw if isinstance(raw, Mapping) else {}
    unknown = sorted(set(table) - used)
    if unknown:
        raise InputError(f"variables {unknown} drive no joint; joint variables: {sorted(used)}")
    out = {}
    lim = ANGLE_LIMIT_DEG
    keys = {"default_deg", "min_deg", "max_deg", "coupled_to", "coef"}
    for name in sorted(used):
        spec = table.get(name, {})
        if not isinstance(spec, Mapping) or set(spec) - keys:
            raise InputError(f"variables.{name} takes {', '.join(sorted(keys))}")
        lo = check_range(f"variables.{name}.min_deg", spec.get("min_deg", -lim), -lim, lim)
        hi = check_range(f"variables.{name}.max_deg", spec.get("max_deg", lim), lo, lim)
        default = check_range(
            f"variables.{name}.default_deg", spec.get("default_deg", 0.0), lo, hi, unit="deg"
        )
        driver, coef = _coupling(name, spec, used)
        out[name] = Variable(
            name,
            math.radians(default),
            math.radians(lo),
            math.radians(hi),
            limited="min_deg" in spec or "max_deg" in spec,
            coupled_to=driver,
            coef=coef,
        )
    _check_coupling_cycles(out)
    return out


def _coupling(
    name: str, spec: Mapping[str, Any], used: set[str]
) -> tuple[str | None, tuple[float, ...]]:
    """A variable's ``coupled_to`` and ``coef`` (up to 5 coefficients, the most MuJoCo takes)."""
    if "coupled_to" not in spec:
        if "coef" in spec:
            raise InputError(f"variables.{name}.coef needs variables.{name}.coupled_to")
        return None, ()
    driver = str(spec["coupled_to"])
    if driver not in used:
        raise InputError(
            f"variables.{name}.coupled_to names {driver!r}, which drives no joint; "
            f"joint variables: {sorted(used)}"
        )
    coef = check_finite_array(f"variables.{name}.coef", spec.get("coef", [0.0, 1.0]))
    if coef.ndim != 1 or not 1 <= len(coef) <= 5:
        raise InputError(
            f"variables.{name}.coef must list 1 to 5 polynomial coefficients "
            "(degree at most 4, MuJoCo's joint equality)"
        )
    return driver, tuple(float(c) for c in coef) + (0.0,) * (5 - len(coef))


def _check_coupling_cycles(variables: Mapping[str, Variable]) -> None:
    for start in variables:
        seen = [start]
        v = variables[start].coupled_to
        while v is not None:
            if v in seen:
                loop = " -> ".join([*seen[seen.index(v) :], v])
                raise InputError(f"variables.{start}.coupled_to: coupling cycle {loop}")
            seen.append(v)
            v = variables[v].coupled_to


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
    unknown = sorted(set(doc) - _TOP_KEYS)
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
    _check_parents(parts)
    variables = _variables(doc.get("variables"), used)
    servos = _servos(doc.get("servo"), variables, parts)
    return Assembly(
        name=str(doc.get("name", path.stem)),
        parts=parts,
        body_from_cad=rot,
        variables=variables,
        servos=servos,
        openings=_openings(doc.get("trial"), servos),
        friction=_friction(doc.get("contact")),
        contact_stiffness=_stiffness(doc.get("contact")),
        variation=_variation_table(doc.get("variation")),
        loops=_loops(doc.get("loop"), parts, unit),
    )


_TOP_KEYS = {
    "name",
    "unit",
    "frame",
    "part",
    "variables",
    "servo",
    "trial",
    "contact",
    "variation",
    "loop",
}


def _loops(raw: object, parts: tuple[Part, ...], unit: float) -> tuple[Loop, ...]:
    """``[[loop]]`` tables: ``body1``, ``body2`` (part names) and ``anchor`` (file unit)."""
    if raw is None:
        return ()
    if not isinstance(raw, list):
        raise InputError("loop must be a list of [[loop]] tables {body1, body2, anchor}")
    names = [p.name for p in parts]
    out = []
    for n, table in enumerate(raw, start=1):
        if not isinstance(table, Mapping) or set(table) != {"body1", "body2", "anchor"}:
            raise InputError(f"loop {n} must be a table {{body1, body2, anchor}}")
        for key in ("body1", "body2"):
            if table[key] not in names:
                raise InputError(
                    f"loop {n} {key} = {table[key]!r} names no part; parts: {', '.join(names)}"
                )
        if table["body1"] == table["body2"]:
            raise InputError(f"loop {n} body2 must be another part than body1")
        anchor = _vector(f"loop {n} anchor", table["anchor"], unit)
        out.append(Loop(str(table["body1"]), str(table["body2"]), anchor))
    return tuple(out)


def _variation_table(raw: object) -> dict[str, Any] | None:
    if raw is None:
        return None
    if not isinstance(raw, Mapping):
        raise InputError("variation must be a table (the keys of a morphology file's)")
    return dict(raw)


def _check_parents(parts: tuple[Part, ...]) -> None:
    seen: set[str] = set()
    for p in parts:
        if p.name in seen:
            raise InputError(f"part name {p.name!r} is used twice; give each part its own name")
        if p.parent is not None and p.parent not in seen:
            raise InputError(
                f"part {p.name!r} parent {p.parent!r} must name a part listed before it"
            )
        seen.add(p.name)


def _servos(
    raw: object, variables: Mapping[str, Variable], parts: tuple[Part, ...] = ()
) -> dict[str, Servo]:
    """``[servo.<variable>]``: kp_n_m_per_rad, torque_max_n_m, damping_n_m_s_per_rad."""
    if raw is None:
        return {}
    if not isinstance(raw, Mapping):
        raise InputError("servo must be a table of [servo.<variable>] tables")
    keys = {"kp_n_m_per_rad", "torque_max_n_m", "damping_n_m_s_per_rad"}
    out = {}
    fixed = {p.name for p in parts if not p.joints}
    for name, spec in raw.items():
        if name in fixed and name not in variables:
            raise InputError(
                f"servo.{name}: part {name!r} is fixed (it has no joint); a servo drives a "
                f"joint variable: {', '.join(sorted(variables)) or 'none'}"
            )
        if name not in variables:
            raise InputError(
                f"servo.{name}: no joint variable {name!r}; joint variables: {sorted(variables)}"
            )
        if variables[name].coupled_to is not None:
            raise InputError(
                f"servo.{name}: {name!r} is coupled to {variables[name].coupled_to!r}; "
                "a coupled variable cannot have a servo"
            )
        if (
            not isinstance(spec, Mapping)
            or set(spec) - keys
            or set(keys) - set(spec) - {"damping_n_m_s_per_rad"}
        ):
            raise InputError(f"servo.{name} takes {', '.join(sorted(keys))} (damping optional)")
        out[name] = Servo(
            variable=name,
            kp=check_range(
                f"servo.{name}.kp_n_m_per_rad",
                spec["kp_n_m_per_rad"],
                0.0,
                None,
                lo_open=True,
                unit="N m/rad",
            ),
            torque_max=check_range(
                f"servo.{name}.torque_max_n_m",
                spec["torque_max_n_m"],
                0.0,
                None,
                lo_open=True,
                unit="N m",
            ),
            damping=check_range(
                f"servo.{name}.damping_n_m_s_per_rad",
                spec.get("damping_n_m_s_per_rad", 0.0),
                0.0,
                None,
                unit="N m s/rad",
            ),
        )
    return out


def _openings(raw: object, servos: Mapping[str, Servo]) -> tuple[str, str] | None:
    """``[trial] left, right``: the servo variables a trial's two openings command."""
    if raw is None:
        return None
    if not isinstance(raw, Mapping) or set(raw) != {"left", "right"}:
        raise InputError("trial must be a table {left, right} of two servo variables")
    for side in ("left", "right"):
        if raw[side] not in servos:
            raise InputError(
                f"trial.{side} = {raw[side]!r} has no servo; servo variables: "
                f"{', '.join(sorted(servos)) or 'none'}"
            )
    return str(raw["left"]), str(raw["right"])


_CONTACT_KEYS = {"friction", "stiffness_n_per_m", "damping_ratio"}


def _friction(raw: object) -> float | None:
    if raw is None:
        return None
    if not isinstance(raw, Mapping) or set(raw) - _CONTACT_KEYS:
        raise InputError(f"contact must be a table of {', '.join(sorted(_CONTACT_KEYS))}")
    if "friction" not in raw:
        return None
    return check_range("contact.friction", raw["friction"], 0.0, 10.0, lo_open=True)


def _stiffness(raw: object) -> tuple[float, float] | None:
    """``[contact] stiffness_n_per_m`` and ``damping_ratio`` (1 if not given), or None."""
    if not isinstance(raw, Mapping) or "stiffness_n_per_m" not in raw:
        if isinstance(raw, Mapping) and "damping_ratio" in raw:
            raise InputError("contact.damping_ratio needs contact.stiffness_n_per_m")
        return None
    k = check_range(
        "contact.stiffness_n_per_m", raw["stiffness_n_per_m"], 0.0, None, lo_open=True, unit="N/m"
    )
    zeta = check_range(
        "contact.damping_ratio", raw.get("damping_ratio", 1.0), 0.0, 10.0, lo_open=True
    )
    return k, zeta


def joint_values(assembly: Assembly, values: Mapping[str, float] | None = None) -> dict[str, float]:
    """Every joint variable's value (rad): the given ones, checked, the defaults, and the
    coupled ones from their drivers (``sum_k coef[k] driver^k``).

    Parameters
    ----------
    assembly : Assembly
        The robot.
    values : mapping of str to float, optional
        Values (rad) by variable name, each within its variable's range; a coupled variable
        cannot be given.
    """
    given = dict(values or {})
    unknown = sorted(set(given) - set(assembly.variables))
    if unknown:
        names = ", ".join(sorted(assembly.variables)) or "none"
        raise InputError(f"unknown joint variable {unknown[0]!r}; this assembly has: {names}")
    out = {}
    for name, var in assembly.variables.items():
        if var.coupled_to is not None:
            if name in given:
                raise InputError(f"{name} is coupled to {var.coupled_to}; set {var.coupled_to}")
            continue
        v = given.get(name, var.default)
        v = check_finite(name, v, "rad")
        if not var.lo - 1e-12 <= v <= var.hi + 1e-12:
            raise InputError(
                f"{name} must be in [{math.degrees(var.lo):g}, {math.degrees(var.hi):g}] deg, "
                f"got {math.degrees(v):g} deg"
            )
        out[name] = v
    while len(out) < len(assembly.variables):
        for name, var in assembly.variables.items():
            if name not in out and var.coupled_to in out:
                p = out[var.coupled_to]
                out[name] = float(sum(c * p**k for k, c in enumerate(var.coef)))
    return out


def _joint_motion(j: Joint, value: float) -> tuple[np.ndarray, np.ndarray]:
    rot = axis_rotation(j.axis, j.scale * float(value))
    return rot, j.origin - rot @ j.origin


def _part_transforms(
    assembly: Assembly, values: Mapping[str, float]
) -> list[tuple[np.ndarray, np.ndarray]]:
    """Each part's rigid motion (rotation (3, 3), translation (3,)), CAD frame: its parent's,
    then its joints, outermost first (an inner joint's axis moves with the outer ones)."""
    done: dict[str, tuple[np.ndarray, np.ndarray]] = {}
    out = []
    for part in assembly.parts:
        rot, t = done[part.parent] if part.parent is not None else (np.eye(3), np.zeros(3))
        for j in part.joints:
            r, s = _joint_motion(j, values[j.variable])
            rot, t = rot @ r, rot @ s + t
        done[part.name] = (rot, t)
        out.append((rot, t))
    return out


def _part_transform(part: Part, values: Mapping[str, float]) -> tuple[np.ndarray, np.ndarray]:
    """The joint's rigid motion of ``part``: rotation (3, 3) and translation (3,), CAD frame."""
    if part.joint is None:
        return np.eye(3), np.zeros(3)
    return _joint_motion(part.joint, values[part.joint.variable])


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
    for part, (rot, t) in zip(assembly.parts, _moves(assembly, vals), strict=True):
        chunks.append(part.vertices @ rot.T + t)
    return np.concatenate(chunks) @ assembly.body_from_cad.T


def _moves(assembly: Assembly, vals: Mapping[str, float]) -> list[tuple[np.ndarray, np.ndarray]]:
    """:func:`_part_transform` of each part where no part has a parent or a chain of joints
    (the historical arithmetic, bit for bit), else :func:`_part_transforms`."""
    if all(p.parent is None and len(p.joints) <= 1 for p in assembly.parts):
        return [_part_transform(p, vals) for p in assembly.parts]
    return _part_transforms(assembly, vals)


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
    for part, (rot, t) in zip(assembly.parts, _moves(assembly, vals), strict=True):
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
