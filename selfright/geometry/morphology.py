"""The one morphology description that every model uses (docs/morphology.md).

A :class:`Morphology` is a frozen dataclass in SI units, with its valid ranges (:data:`RANGES`),
its validation and its TOML files. Its shape (the body box and the wing shells, their sampling,
poses and mass properties) is :mod:`selfright.geometry.shape`, which the planar analysis, the
landscape and the simulation all take their geometry from.

Geometry conventions (docs/conventions.md), body frame B: x anterior, y left, z dorsal, origin at
the anterior-ventral edge of the body box. The body box spans x in [-l_body, 0], y in
[-w_body/2, w_body/2] and z in [0, h_body]; the shell is the dorsal half (z >= z_rim) of an
ellipsoid with semi-axes (L/2, W/2, eps*L), centred at (L/2 - D, 0, z_rim) and truncated by the
plane x = 0; the left wing is its y >= 0 half, the right wing its y <= 0 half.
"""

from __future__ import annotations

import dataclasses
import math
import tomllib
from dataclasses import dataclass, fields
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
        return dataclasses.replace(self, **changes)  # type: ignore[arg-type]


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
        box_lo = (-m.l_body, -m.w_body / 2, 0.0)
        box_hi = (0.0, m.w_body / 2, m.h_body)
        for axis, v, a, b in zip("xyz", m.com_body, box_lo, box_hi, strict=True):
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
