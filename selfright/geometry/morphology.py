"""The one morphology description that every model uses (SPEC section 2).

A :class:`Morphology` is a frozen dataclass in SI units. The planar analysis (SPEC 3) takes its
sagittal section with :func:`sagittal_section`; the landscape (SPEC 5b) and the simulation (SPEC 6)
take it in 3D with :func:`wing_shell_mesh`, :func:`wing_pose` and :func:`shape_points`.

Geometry conventions (SPEC 1, 2), body frame B: x anterior, y left, z dorsal, origin at the
anterior-ventral edge of the body box.

* Body box: x in [-l_body, 0], y in [-w_body/2, w_body/2], z in [0, h_body].
* Shell: the dorsal half (z >= z_rim) of an ellipsoid with semi-axes (L/2, W/2, eps*L), centred
  at (L/2 - D, 0, z_rim) and truncated by the plane x = 0, so that it covers x in [-D, 0].
  The left wing is its y >= 0 half, the right wing its y <= 0 half.
* Wing joint: the wing pitches by theta about the lateral axis through the hinge
  H = (x_hinge, 0, z_hinge) (a positive angle lifts the rear end dorsally), and rolls by
  roll_per_pitch * theta about a fore-aft axis through P = (x_hinge, +-roll_axis_y, z_hinge)
  that pitches with the wing (pitch is the outer joint, roll the inner one, as in the MuJoCo
  model). Positive roll is right-handed about +x for the left wing and about -x for the right
  wing, so that it lifts the outer rim. A wing point p at theta = 0 moves to

  .. math:: p' = H + R_y(\\theta)\\,[P + R_{\\pm x}(k\\theta)(p - P) - H].
"""

from __future__ import annotations

import dataclasses
import math
import tomllib
from dataclasses import dataclass, fields
from functools import lru_cache
from pathlib import Path

import numpy as np

from selfright.errors import InputError, check_finite, check_range

G = 9.81
"""Gravitational acceleration (m/s^2), SPEC 4."""


@dataclass(frozen=True)
class Morphology:
    """A winged self-righting robot or animal (SPEC 2). All values SI.

    Derived masses: ``m_wing = mu * m_total / 2`` for each wing and
    ``m_body = (1 - mu) * m_total``.
    """

    name: str
    m_total: float  # kg, body plus both wings
    mu: float  # -, m_wings / m_total, in [0, 1)
    l_body: float  # m, body box length along x
    w_body: float  # m, body box width along y
    h_body: float  # m, body box height along z
    L: float  # m, full length of the shell's ellipsoid along x
    W: float  # m, full width of the shell's ellipsoid along y
    eps: float  # -, shell height / L
    D: float  # m, x distance from the origin back to the shell's rear vertex
    z_rim: float  # m, z of the shell's rim plane
    x_hinge: float  # m, hinge axis position along x
    z_hinge: float  # m, hinge axis position along z
    theta_wing_max: float  # rad, joint limit of each wing's opening
    roll_per_pitch: float = 0.0  # -, wing roll / wing pitch
    roll_axis_y: float = 0.0  # m, lateral offset of each wing's roll axis from the sagittal plane
    com_body: tuple[float, float, float] | None = None  # m, body CoM in B; None: box centre
    inertia_body: tuple[float, float, float] | None = None  # kg m^2, principal, about body CoM
    L_pivot: float | None = None  # m, CoM-to-pivot distance of the falling model (SPEC 4)
    I_pitch: float | None = None  # kg m^2, pitch inertia about the CoM (SPEC 4)
    friction: float = 0.8  # -, sliding friction coefficient against the ground (SPEC 6)
    servo_kp: float = 2.0  # N m / rad, position-servo stiffness (SPEC 6)
    servo_damping: float = 0.02  # N m s / rad, hinge damping (SPEC 6)
    servo_torque_max: float = 0.25  # N m, servo torque limit (SPEC 6)

    def __post_init__(self) -> None:
        validate(self)

    @property
    def m_wing(self) -> float:
        """Mass of one wing (kg)."""
        return self.mu * self.m_total / 2.0

    @property
    def m_body(self) -> float:
        """Mass of the body (kg)."""
        return (1.0 - self.mu) * self.m_total

    @property
    def body_com(self) -> np.ndarray:
        """Body CoM in B (m), shape (3,)."""
        if self.com_body is None:
            return np.array([-self.l_body / 2.0, 0.0, self.h_body / 2.0])
        return np.asarray(self.com_body, dtype=float)

    @property
    def body_inertia(self) -> np.ndarray:
        """Principal inertia of the body about its CoM (kg m^2), shape (3,)."""
        if self.inertia_body is not None:
            return np.asarray(self.inertia_body, dtype=float)
        m, a, b, c = self.m_body, self.l_body, self.w_body, self.h_body
        return m / 12.0 * np.array([b * b + c * c, a * a + c * c, a * a + b * b])

    @property
    def shell_centre_x(self) -> float:
        """x of the shell ellipsoid's centre (m): L/2 - D."""
        return self.L / 2.0 - self.D

    @property
    def shell_height(self) -> float:
        """Semi-axis of the shell along z (m): eps * L."""
        return self.eps * self.L

    def replace(self, **changes: object) -> Morphology:
        """Return a validated copy with ``changes`` applied (``dataclasses.replace``)."""
        return dataclasses.replace(self, **changes)


# Valid ranges: (lower, upper, lower open, upper open, unit). Used for validation and docs.
_LENGTH = (0.0, None, True, False, "m")
RANGES: dict[str, tuple[float | None, float | None, bool, bool, str]] = {
    "m_total": (0.0, None, True, False, "kg"),
    "mu": (0.0, 1.0, False, True, ""),
    "l_body": _LENGTH,
    "w_body": _LENGTH,
    "h_body": _LENGTH,
    "L": _LENGTH,
    "W": _LENGTH,
    "eps": (0.0, 2.0, True, False, ""),
    "D": _LENGTH,
    "z_rim": (None, None, False, False, "m"),
    "x_hinge": (None, None, False, False, "m"),
    "z_hinge": (None, None, False, False, "m"),
    "theta_wing_max": (0.0, math.pi, True, False, "rad"),
    "roll_per_pitch": (-2.0, 2.0, False, False, ""),
    "roll_axis_y": (None, None, False, False, "m"),
    "L_pivot": _LENGTH,
    "I_pitch": (0.0, None, True, False, "kg m^2"),
    "friction": (0.0, 10.0, True, False, ""),
    "servo_kp": (0.0, None, True, False, "N m/rad"),
    "servo_damping": (0.0, None, False, False, "N m s/rad"),
    "servo_torque_max": (0.0, None, True, False, "N m"),
}


def validate(m: Morphology) -> None:
    """Check every field of ``m`` (SPEC 9); raise :class:`InputError` naming the first bad one."""
    if not isinstance(m.name, str) or not m.name:
        raise InputError("name must be a non-empty string")
    for name, (lo, hi, lo_open, hi_open, unit) in RANGES.items():
        value = getattr(m, name)
        if value is None and name in ("L_pivot", "I_pitch"):
            continue
        check_range(name, value, lo, hi, lo_open=lo_open, hi_open=hi_open, unit=unit)
    if m.D > m.L:
        raise InputError(f"D must be in (0, L] = (0, {m.L:g}] m, got {m.D:g}")
    if m.com_body is not None:
        if len(m.com_body) != 3:
            raise InputError("com_body must have 3 components (x, y, z) in m")
        lo = (-m.l_body, -m.w_body / 2, 0.0)
        hi = (0.0, m.w_body / 2, m.h_body)
        for axis, v, a, b in zip("xyz", m.com_body, lo, hi, strict=True):
            check_range(f"com_body_{axis}", v, a, b, unit="m")
    if m.inertia_body is not None:
        if len(m.inertia_body) != 3:
            raise InputError("inertia_body must have 3 components (Ixx, Iyy, Izz) in kg m^2")
        for axis, v in zip(("xx", "yy", "zz"), m.inertia_body, strict=True):
            check_range(f"inertia_body_{axis}", v, 0.0, None, lo_open=True, unit="kg m^2")


# ---------------------------------------------------------------------------------------------
# Morphology files (SPEC 9): TOML with the unit in every key name.

_TOML_KEYS: dict[str, tuple[str, float]] = {
    # field: (key in the file, factor from file unit to SI)
    "m_total": ("m_total_kg", 1.0),
    "mu": ("mu", 1.0),
    "l_body": ("l_body_m", 1.0),
    "w_body": ("w_body_m", 1.0),
    "h_body": ("h_body_m", 1.0),
    "L": ("L_m", 1.0),
    "W": ("W_m", 1.0),
    "eps": ("eps", 1.0),
    "D": ("D_m", 1.0),
    "z_rim": ("z_rim_m", 1.0),
    "x_hinge": ("x_hinge_m", 1.0),
    "z_hinge": ("z_hinge_m", 1.0),
    "theta_wing_max": ("theta_wing_max_deg", math.pi / 180.0),
    "roll_per_pitch": ("roll_per_pitch", 1.0),
    "roll_axis_y": ("roll_axis_y_m", 1.0),
    "com_body": ("com_body_m", 1.0),
    "inertia_body": ("inertia_body_kg_m2", 1.0),
    "L_pivot": ("L_pivot_m", 1.0),
    "I_pitch": ("I_pitch_kg_m2", 1.0),
    "friction": ("friction", 1.0),
    "servo_kp": ("servo_kp_N_m_per_rad", 1.0),
    "servo_damping": ("servo_damping_N_m_s_per_rad", 1.0),
    "servo_torque_max": ("servo_torque_max_N_m", 1.0),
}
_OPTIONAL = {
    "roll_per_pitch",
    "roll_axis_y",
    "com_body",
    "inertia_body",
    "L_pivot",
    "I_pitch",
    "friction",
    "servo_kp",
    "servo_damping",
    "servo_torque_max",
}


def to_toml_dict(m: Morphology) -> dict[str, object]:
    """The morphology as a TOML-ready dict, units in the key names (SPEC 9)."""
    out: dict[str, object] = {"name": m.name}
    for f in fields(m):
        if f.name == "name":
            continue
        key, factor = _TOML_KEYS[f.name]
        value = getattr(m, f.name)
        if value is None:
            continue
        if isinstance(value, tuple):
            out[key] = [float(v) / factor for v in value]
        else:
            out[key] = float(value) / factor
    return out


def write_toml(m: Morphology, path: str | Path) -> None:
    """Write ``m`` as a morphology file that :func:`read_toml` reads back."""
    import tomli_w

    Path(path).write_text(tomli_w.dumps(to_toml_dict(m)))


def from_toml_dict(data: dict[str, object], source: str = "morphology file") -> Morphology:
    """Build and validate a morphology from a dict with unit-suffixed keys."""
    by_key = {key: (name, factor) for name, (key, factor) in _TOML_KEYS.items()}
    unknown = sorted(set(data) - set(by_key) - {"name"})
    if unknown:
        raise InputError(
            f"{source}: unknown key {unknown[0]!r}; valid keys: name, "
            + ", ".join(k for k, _ in _TOML_KEYS.values())
        )
    kwargs: dict[str, object] = {"name": data.get("name", Path(source).stem or "custom")}
    for name, (key, factor) in _TOML_KEYS.items():
        if key not in data:
            if name in _OPTIONAL:
                continue
            raise InputError(f"{source}: missing key {key!r}")
        value = data[key]
        if name in ("com_body", "inertia_body"):
            if not isinstance(value, list) or len(value) != 3:
                raise InputError(f"{source}: {key} must be a list of 3 numbers")
            kwargs[name] = tuple(check_finite(key, v) * factor for v in value)
        else:
            kwargs[name] = check_finite(key, value) * factor
    return Morphology(**kwargs)  # type: ignore[arg-type]


def read_toml(path: str | Path) -> Morphology:
    """Read and validate a morphology file (SPEC 9)."""
    p = Path(path)
    try:
        data = tomllib.loads(p.read_text())
    except FileNotFoundError:
        raise InputError(f"morphology file {str(p)!r} does not exist") from None
    except (tomllib.TOMLDecodeError, UnicodeDecodeError) as exc:
        raise InputError(f"morphology file {str(p)!r} is not valid TOML: {exc}") from None
    return from_toml_dict(data, source=str(p))


# ---------------------------------------------------------------------------------------------
# Sagittal section (SPEC 3)


@dataclass(frozen=True)
class SagittalSection:
    """The planar idealisation of a morphology (SPEC 3), in body (x, z) coordinates (m).

    Attributes
    ----------
    body : ndarray, shape (4, 2)
        Body rectangle corners, counter-clockwise from the rear-bottom corner.
    wing : ndarray, shape (n_arc + 2, 2)
        Wing outline at theta_wing = 0: the elliptical arc from the rear vertex (x = -D) to the
        truncation at x = 0, then the truncation's rim point (0, z_rim), both wings together.
    hinge : ndarray, shape (2,)
        Hinge point (x_hinge, z_hinge).
    com_body, com_wing : ndarray, shape (2,)
        CoMs of the body and of both wings together at theta_wing = 0.
    m_body, m_wings : float
        Masses (kg).
    L : float
        Shell length (m), for normalising.
    """

    body: np.ndarray
    wing: np.ndarray
    hinge: np.ndarray
    com_body: np.ndarray
    com_wing: np.ndarray
    m_body: float
    m_wings: float
    L: float


def sagittal_section(m: Morphology, n_arc: int = 128) -> SagittalSection:
    """The sagittal section of ``m`` (SPEC 3), with the arc sampled at ``n_arc`` points.

    The arc is sampled uniformly in the ellipse's parametric angle, from the rear vertex to the
    cut at x = 0. The wings' CoM is that of the 3D thin shell (both halves), projected on the
    sagittal plane, so that the planar and 3D models share one mass distribution.
    """
    if n_arc < 3:
        raise InputError(f"n_arc must be an integer >= 3, got {n_arc}")
    a, c, xc = m.L / 2.0, m.shell_height, m.shell_centre_x
    psi0, psi1 = _arc_angles(m)
    psi = np.linspace(psi1, psi0, n_arc)  # rear vertex first
    arc = np.column_stack([xc + a * np.cos(psi), m.z_rim + c * np.sin(psi)])
    wing = np.vstack([arc, [[min(0.0, xc + a), m.z_rim]]])
    lb, hb = m.l_body, m.h_body
    body = np.array([[-lb, 0.0], [0.0, 0.0], [0.0, hb], [-lb, hb]])
    props = wing_mass_properties(m)
    return SagittalSection(
        body=body,
        wing=wing,
        hinge=np.array([m.x_hinge, m.z_hinge]),
        com_body=m.body_com[[0, 2]],
        com_wing=props.com[[0, 2]],
        m_body=m.m_body,
        m_wings=2.0 * m.m_wing,
        L=m.L,
    )


def _arc_angles(m: Morphology) -> tuple[float, float]:
    """Parametric angles (rad) of the shell's cut at x = 0 and of its rear vertex (pi)."""
    a, xc = m.L / 2.0, m.shell_centre_x
    cos0 = float(np.clip(-xc / a, -1.0, 1.0))  # x = xc + a cos(psi) = 0
    return math.acos(cos0), math.pi


# ---------------------------------------------------------------------------------------------
# 3D wing shells, their thin-shell mass properties and their poses (SPEC 2, 5b, 6)


def wing_shell_mesh(
    m: Morphology, side: str, n_psi: int = 24, n_phi: int = 12
) -> tuple[np.ndarray, np.ndarray]:
    """A triangulated surface of one wing's half-shell at theta = 0, in B (m).

    Parameters
    ----------
    side : {"left", "right"}
    n_psi, n_phi : int
        Samples along the shell (fore-aft parametric angle) and around it (half of the
        cross-section from the sagittal plane to the rim).

    Returns
    -------
    vertices : ndarray, shape (n_psi * n_phi, 3)
    triangles : ndarray of int, shape (2 * (n_psi - 1) * (n_phi - 1), 3)
    """
    if side not in ("left", "right"):
        raise InputError(f"side must be 'left' or 'right', got {side!r}")
    a, b, c, xc = m.L / 2.0, m.W / 2.0, m.shell_height, m.shell_centre_x
    psi0, psi1 = _arc_angles(m)
    psi = np.linspace(psi0, psi1, n_psi)
    # phi = 0 at the rim (outer edge), pi/2 on the sagittal plane (dorsal ridge).
    phi = np.linspace(0.0, math.pi / 2.0, n_phi)
    sgn = 1.0 if side == "left" else -1.0
    P, F = np.meshgrid(psi, phi, indexing="ij")
    s = np.sin(P)
    verts = np.stack(
        [xc + a * np.cos(P), sgn * b * s * np.cos(F), m.z_rim + c * s * np.sin(F)], axis=-1
    ).reshape(-1, 3)
    idx = np.arange(n_psi * n_phi).reshape(n_psi, n_phi)
    v00, v01 = idx[:-1, :-1].ravel(), idx[:-1, 1:].ravel()
    v10, v11 = idx[1:, :-1].ravel(), idx[1:, 1:].ravel()
    tris = np.concatenate([np.stack([v00, v10, v11], 1), np.stack([v00, v11, v01], 1)])
    return verts, tris


@dataclass(frozen=True)
class MassProperties:
    """Mass, CoM (m, in B) and inertia tensor about the CoM (kg m^2, in B) of a rigid part."""

    mass: float
    com: np.ndarray
    inertia: np.ndarray


def wing_mass_properties(m: Morphology, side: str = "both") -> MassProperties:
    """Thin-shell mass properties of one wing, or of both together, at theta = 0 (SPEC 2).

    The wing's mass is spread uniformly over its surface area. The surface integrals of the
    area, first and second moments are taken by 64 x 32 Gauss-Legendre quadrature over the
    shell's smooth parametrisation (accurate to about 1e-10 relative).
    """
    return _wing_mass_properties_cached(_geometry_key(m), m.m_wing, side)


def _geometry_key(m: Morphology) -> tuple[float, ...]:
    return (m.L, m.W, m.eps, m.D, m.z_rim)


@lru_cache(maxsize=4)
def _gauss_legendre(n: int) -> tuple[np.ndarray, np.ndarray]:
    return np.polynomial.legendre.leggauss(n)


@lru_cache(maxsize=512)
def _wing_mass_properties_cached(
    key: tuple[float, ...], m_wing: float, side: str
) -> MassProperties:
    L, W, eps, D, z_rim = key
    a, b, c, xc = L / 2.0, W / 2.0, eps * L, L / 2.0 - D
    psi0 = math.acos(float(np.clip(-xc / a, -1.0, 1.0)))
    # Gauss-Legendre quadrature over the smooth parametrisation of the shell:
    # r(psi, phi) = (xc + a cos psi, +-b sin psi cos phi, z_rim + c sin psi sin phi).
    u, wu = _gauss_legendre(64)
    v, wv = _gauss_legendre(32)
    psi = psi0 + (math.pi - psi0) * (u + 1.0) / 2.0
    phi = (math.pi / 2.0) * (v + 1.0) / 2.0
    P, F = np.meshgrid(psi, phi, indexing="ij")
    weight = np.outer(wu, wv) * (math.pi - psi0) / 2.0 * (math.pi / 4.0)
    sp, cp, sf, cf = np.sin(P), np.cos(P), np.sin(F), np.cos(F)
    r_psi = np.stack([-a * sp, b * cp * cf, c * cp * sf], axis=-1)
    r_phi = np.stack([np.zeros_like(P), -b * sp * sf, c * sp * cf], axis=-1)
    dA = np.linalg.norm(np.cross(r_psi, r_phi), axis=-1) * weight  # same for both halves
    pts = np.stack([xc + a * cp, b * sp * cf, z_rim + c * sp * sf], axis=-1).reshape(-1, 3)
    dA = dA.ravel()
    halves = {"left": (1.0,), "right": (-1.0,), "both": (1.0, -1.0)}[side]
    area = dA.sum() * len(halves)
    mass = m_wing * len(halves)
    first = np.zeros(3)
    second = np.zeros((3, 3))
    for sgn in halves:
        q = pts * np.array([1.0, sgn, 1.0])
        first += (dA[:, None] * q).sum(0)
        second += (dA[:, None] * q).T @ q
    com = first / area
    S_c = second / area * mass - mass * np.outer(com, com)  # sum m p p^T about the CoM
    inertia = np.trace(S_c) * np.eye(3) - S_c
    return MassProperties(mass=mass, com=com, inertia=inertia)


def _rot_x(angle: float) -> np.ndarray:
    c, s = math.cos(angle), math.sin(angle)
    return np.array([[1.0, 0.0, 0.0], [0.0, c, -s], [0.0, s, c]])


def _rot_y(angle: float) -> np.ndarray:
    c, s = math.cos(angle), math.sin(angle)
    return np.array([[c, 0.0, s], [0.0, 1.0, 0.0], [-s, 0.0, c]])


def wing_pose(m: Morphology, side: str, theta: float) -> tuple[np.ndarray, np.ndarray]:
    """Rigid transform of a wing opened by ``theta`` (rad): ``p' = R @ p + t`` (SPEC 2).

    Returns
    -------
    R : ndarray, shape (3, 3)
    t : ndarray, shape (3,)
    """
    if side not in ("left", "right"):
        raise InputError(f"side must be 'left' or 'right', got {side!r}")
    theta = check_range(
        f"theta_{side[0].upper()}", theta, -1e-12, m.theta_wing_max + 1e-12, unit="rad"
    )
    sgn = 1.0 if side == "left" else -1.0
    H = np.array([m.x_hinge, 0.0, m.z_hinge])
    P = np.array([m.x_hinge, sgn * m.roll_axis_y, m.z_hinge])
    Rp = _rot_y(theta)
    Rr = _rot_x(sgn * m.roll_per_pitch * theta)
    R = Rp @ Rr
    t = H + Rp @ (P - Rr @ P - H)
    return R, t


def body_box_corners(m: Morphology) -> np.ndarray:
    """The 8 corners of the body box in B (m), shape (8, 3)."""
    xs = (-m.l_body, 0.0)
    ys = (-m.w_body / 2.0, m.w_body / 2.0)
    zs = (0.0, m.h_body)
    return np.array([[x, y, z] for x in xs for y in ys for z in zs])


def shape_points(
    m: Morphology, theta_L: float, theta_R: float, n_psi: int = 24, n_phi: int = 12
) -> np.ndarray:
    """Points whose convex hull is the robot at wing angles (theta_L, theta_R), in B (m).

    Returns an array of shape (8 + 2 * n_psi * n_phi, 3): the body box corners, then the left
    and the right wing shells, each moved by :func:`wing_pose`.
    """
    parts = [body_box_corners(m)]
    for side, theta in (("left", theta_L), ("right", theta_R)):
        v, _ = wing_shell_mesh(m, side, n_psi, n_phi)
        R, t = wing_pose(m, side, theta)
        parts.append(v @ R.T + t)
    return np.vstack(parts)


def total_com(m: Morphology, theta_L: float, theta_R: float) -> np.ndarray:
    """CoM of the whole robot at wing angles (theta_L, theta_R), in B (m), shape (3,)."""
    c = m.m_body * m.body_com
    for side, theta in (("left", theta_L), ("right", theta_R)):
        props = wing_mass_properties(m, side)
        R, t = wing_pose(m, side, theta)
        c = c + props.mass * (R @ props.com + t)
    return c / m.m_total
