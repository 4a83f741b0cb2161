"""The one morphology description that every model uses (docs/morphology.md).

A :class:`Morphology` is a frozen dataclass in SI units, with its valid ranges (:data:`RANGES`),
its validation and its TOML files. Its shape (the body box and the wing shells, their sampling,
poses and mass properties) is :mod:`selfright.geometry.shape`, which the planar analysis, the
landscape and the simulation all take their geometry from.

Geometry conventions (docs/conventions.md), body frame B: x anterior, y left, z dorsal, origin at
the anterior-ventral edge of the body box. The body box spans x in [-l_body, 0], y in
[-w_body/2, w_body/2] and z in [0, h_body]; the shell is the dorsal half (z >= z_rim) of an
ellipsoid with semi-axes (L/2, W/2, eps*L), centred at (L/2 - D, 0, z_rim) and truncated by the
plane x = 0; the left wing is its y >= 0 half, the right wing its y <= 0 half. Each wing opens
about a hinge, by default the lateral axis through (x_hinge, 0, z_hinge); ``wing_axis`` and
``wing_pivot`` move and tilt it (docs/roll.md).
"""

from __future__ import annotations

import dataclasses
import math
import tomllib
from dataclasses import dataclass, fields
from pathlib import Path

import numpy as np

from selfright.errors import InputError, check_finite, check_range
from selfright.units import DEG

G = 9.81
"""Gravitational acceleration (m/s^2), docs/falling.md."""


@dataclass(frozen=True)
class Morphology:
    """A winged self-righting robot or animal (docs/morphology.md). All values SI.

    Derived masses: ``m_wing = mu * m_total / 2`` for each wing and
    ``m_body = (1 - mu) * m_total``. Lengths and points are in the body frame B (x anterior,
    y left, z dorsal, origin at the anterior-ventral edge of the body box; docs/conventions.md).
    The ranges are :data:`RANGES`; construction and :meth:`replace` validate every field and
    raise :class:`~selfright.errors.InputError` naming the first bad one.

    Attributes
    ----------
    name : str
        What the robot or animal is called; non-empty.
    m_total : float
        Total mass, body plus both wings (kg), in [1e-4, 100].
    mu : float
        Wing mass fraction ``m_wings / m_total`` (-), in [0, 1).
    l_body, w_body, h_body : float
        Body box length along x, width along y and height along z (m), each in [1e-3, 10].
    L, W : float
        Full length along x and full width along y of the shell's ellipsoid (m), each in
        [1e-3, 10].
    eps : float
        Shell height above its rim over ``L`` (-), in (0, 2]; ``eps * L`` is the z semi-axis.
    D : float
        x distance from the origin back to the shell's rear vertex (m), in (0, L].
    z_rim : float
        z of the shell's rim plane (m), in [-10, 10].
    x_hinge, z_hinge : float
        x and z of the wings' hinge axis (m), each in [-10, 10].
    theta_wing_max : float
        Joint limit of each wing's opening (rad), in (0, pi].
    roll_per_pitch : float
        Wing roll per unit of wing pitch (-), in [-2, 2]; 0: the wings only pitch (docs/roll.md).
    roll_axis_y : float
        Lateral offset of each wing's roll axis from the sagittal plane (m), in [-10, 10].
    com_body : tuple of 3 float or None
        Body CoM ``(x, y, z)`` in B (m), inside the body box; None: the box centre.
    inertia_body : tuple of 3 float or None
        Principal inertia ``(Ixx, Iyy, Izz)`` of the body about its CoM (kg m^2), each in
        (0, 100]; None: the uniform box's.
    L_pivot : float or None
        CoM-to-pivot distance of the falling model (m), in [1e-3, 10]; None: the falling
        model cannot be used (docs/falling.md).
    I_pitch : float or None
        Pitch inertia about the CoM for the falling model (kg m^2), in (0, 100]; None as for
        ``L_pivot``.
    friction : float
        Sliding friction coefficient against the ground (-), in (0, 10] (docs/simulation.md).
    servo_kp : float
        Position-servo stiffness of each wing hinge (N m/rad), in (0, 1e6].
    servo_damping : float
        Hinge damping (N m s/rad), in [0, 1e3].
    servo_torque_max : float
        Servo torque limit (N m), in (0, 1e6].
    wing_axis : tuple of 3 float or None
        Direction in B of the left wing's opening hinge (-), any nonzero vector, normalised on
        construction; the right wing's is its mirror image. None: +y, the lateral pitch axis
        (docs/roll.md).
    wing_pivot : tuple of 3 float or None
        A point in B on the left wing's hinge (m), x and z in [-L, L], y in [-W/2, W/2];
        None: ``(x_hinge, 0, z_hinge)``.
    roll_quadratic, roll_cubic, roll_quartic : float or None
        Coefficients c2 (1/rad), c3 (1/rad^2) and c4 (1/rad^3) of the wing's roll as a
        polynomial of its pitch, ``roll = roll_per_pitch theta + c2 theta^2 + c3 theta^3 +
        c4 theta^4``, each in [-4, 4]; None: 0, a roll proportional to the pitch
        (docs/morphology.md).
    wing_root_stiffness : float or None
        Stiffness of a passive hinge at each wing's root, between the servo's joint and the
        shell (N m/rad), in (0, 1e6]; None: a rigid root.
    wing_root_damping : float or None
        Damping of that hinge (N m s/rad), in [0, 1e3]; None: 0.
    wing_root_axis : tuple of 3 float or None
        Direction in B of the left wing's root hinge at theta = 0 (-), normalised on
        construction, at least :data:`ROOT_AXIS_MIN_ANGLE` from the roll axis (+x) and from
        the opening hinge; the right wing's is its mirror image. None: +z, the wing swings
        sideways on its root. Both need ``wing_root_stiffness``.
    servo_series_stiffness : float or None
        Stiffness of a spring in series between each servo and its wing's opening (N m/rad),
        in (0, 1e6]; None: a rigid servo (docs/morphology.md).
    servo_series_damping : float or None
        Damping across that spring (N m s/rad), in [0, 1e3]; None: 0.
    servo_rotor_inertia : float or None
        Inertia of the servo's output that the spring separates from the wing (kg m^2), in
        (0, 1]; None: :data:`SERVO_ROTOR_INERTIA`. Both need ``servo_series_stiffness``.
    body_front_chamfer, body_front_radius : float or None
        A 45-degree chamfer of the given leg length, or a rounding of the given radius, of the
        body box's dorsal and ventral front edges (m), in [0, min(h_body / 2, l_body)]; at
        most one of them; None: square edges.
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
    L_pivot: float | None = None  # m, CoM-to-pivot distance of the falling model (docs/falling.md)
    I_pitch: float | None = None  # kg m^2, pitch inertia about the CoM (docs/falling.md)
    friction: float = 0.8  # -, sliding friction coefficient against the ground (docs/simulation.md)
    servo_kp: float = 2.0  # N m / rad, position-servo stiffness (docs/simulation.md)
    servo_damping: float = 0.02  # N m s / rad, hinge damping (docs/simulation.md)
    servo_torque_max: float = 0.25  # N m, servo torque limit (docs/simulation.md)
    # The wing joint's opening hinge (docs/roll.md), the left wing's; the right wing's is its
    # mirror image (geometry.shape.wing_hinge). wing_axis: its direction in B, normalised on
    # construction; None is +y, the lateral pitch axis. wing_pivot: a point on it in B, x and z
    # within [-L, L], y within [-W/2, W/2]; None is (x_hinge, 0, z_hinge).
    wing_axis: tuple[float, float, float] | None = None  # -, unit vector in B
    wing_pivot: tuple[float, float, float] | None = None  # m, point in B
    # The structural options (docs/morphology.md): unset (None), the rigid wing with a roll
    # proportional to its pitch and the square body box of the study's model.
    roll_quadratic: float | None = None  # 1/rad, c2 of the roll's polynomial of the pitch
    roll_cubic: float | None = None  # 1/rad^2, c3 of the roll's polynomial of the pitch
    roll_quartic: float | None = None  # 1/rad^3, c4 of the roll's polynomial of the pitch
    wing_root_stiffness: float | None = None  # N m/rad, passive hinge at each wing's root
    wing_root_damping: float | None = None  # N m s/rad, of that hinge; none: 0
    wing_root_axis: tuple[float, float, float] | None = None  # -, unit vector in B; none: +z
    servo_series_stiffness: float | None = None  # N m/rad, spring between servo and wing
    servo_series_damping: float | None = None  # N m s/rad, across that spring; none: 0
    servo_rotor_inertia: float | None = None  # kg m^2, the servo's output; none: 1e-4
    body_front_chamfer: float | None = None  # m, leg of the front edges' 45-degree chamfer
    body_front_radius: float | None = None  # m, radius of the front edges' rounding

    def __post_init__(self) -> None:
        if self.wing_axis is not None:
            object.__setattr__(self, "wing_axis", unit_wing_axis(self.wing_axis))
        if self.wing_pivot is not None:
            object.__setattr__(self, "wing_pivot", _vector3("wing_pivot", self.wing_pivot, "m"))
        if self.wing_root_axis is not None:
            object.__setattr__(
                self, "wing_root_axis", _unit_vector("wing_root_axis", self.wing_root_axis)
            )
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

    @property
    def roll_coef(self) -> tuple[float, float, float, float, float]:
        """Coefficients (c0 .. c4) of the wing's roll as a polynomial of its pitch (rad^(1-k)).

        ``c0 = 0`` (the closed wing is the shell), ``c1 = roll_per_pitch``, and c2 .. c4 the
        structural options (0 when None): what MuJoCo's joint equality takes
        (docs/morphology.md).
        """
        c2, c3, c4 = (0.0 if v is None else v for v in self._roll_higher)
        return (0.0, self.roll_per_pitch, c2, c3, c4)

    @property
    def _roll_higher(self) -> tuple[float | None, float | None, float | None]:
        return (self.roll_quadratic, self.roll_cubic, self.roll_quartic)

    @property
    def roll_is_linear(self) -> bool:
        """Whether the roll is ``roll_per_pitch * theta`` (no higher coefficient is nonzero)."""
        return not any(self._roll_higher)

    @property
    def front_bevel(self) -> float:
        """Length (m) of the body front edges' chamfer or rounding; 0: square edges."""
        v = (
            self.body_front_chamfer
            if self.body_front_chamfer is not None
            else self.body_front_radius
        )
        return 0.0 if v is None else float(v)

    def replace(self, **changes: object) -> Morphology:
        """Return a validated copy with ``changes`` applied (``dataclasses.replace``)."""
        return dataclasses.replace(self, **changes)  # type: ignore[arg-type]


# Valid ranges: (lower, upper, lower open, upper open, unit). Used for validation and docs
# (docs/morphology.md, docs/inputs.md). The bounds are physical: 0.1 g to 100 kg, 1 mm to 10 m,
# which keeps every model's arithmetic far from overflow and from the floor of MuJoCo's masses.
_LENGTH = (1e-3, 10.0, False, False, "m")
_POSITION = (-10.0, 10.0, False, False, "m")
RANGES: dict[str, tuple[float | None, float | None, bool, bool, str]] = {
    "m_total": (1e-4, 100.0, False, False, "kg"),
    "mu": (0.0, 1.0, False, True, ""),
    "l_body": _LENGTH,
    "w_body": _LENGTH,
    "h_body": _LENGTH,
    "L": _LENGTH,
    "W": _LENGTH,
    "eps": (0.0, 2.0, True, False, ""),
    "D": (0.0, 10.0, True, False, "m"),
    "z_rim": _POSITION,
    "x_hinge": _POSITION,
    "z_hinge": _POSITION,
    "theta_wing_max": (0.0, math.pi, True, False, "rad"),
    "roll_per_pitch": (-2.0, 2.0, False, False, ""),
    "roll_axis_y": _POSITION,
    "L_pivot": _LENGTH,
    "I_pitch": (0.0, 100.0, True, False, "kg m^2"),
    "friction": (0.0, 10.0, True, False, ""),
    "servo_kp": (0.0, 1e6, True, False, "N m/rad"),
    "servo_damping": (0.0, 1e3, False, False, "N m s/rad"),
    "servo_torque_max": (0.0, 1e6, True, False, "N m"),
    "roll_quadratic": (-4.0, 4.0, False, False, "1/rad"),
    "roll_cubic": (-4.0, 4.0, False, False, "1/rad^2"),
    "roll_quartic": (-4.0, 4.0, False, False, "1/rad^3"),
    "wing_root_stiffness": (0.0, 1e6, True, False, "N m/rad"),
    "wing_root_damping": (0.0, 1e3, False, False, "N m s/rad"),
    "servo_series_stiffness": (0.0, 1e6, True, False, "N m/rad"),
    "servo_series_damping": (0.0, 1e3, False, False, "N m s/rad"),
    "servo_rotor_inertia": (0.0, 1.0, True, False, "kg m^2"),
}
STRUCTURE_OPTIONS = (
    "roll_quadratic",
    "roll_cubic",
    "roll_quartic",
    "wing_root_stiffness",
    "wing_root_damping",
    "wing_root_axis",
    "servo_series_stiffness",
    "servo_series_damping",
    "servo_rotor_inertia",
    "body_front_chamfer",
    "body_front_radius",
)
"""The structural options (docs/morphology.md): each None by default, which keeps the rigid
wing with a roll proportional to its pitch and the square body box, bit for bit."""
SERVO_ROTOR_INERTIA = 1e-4
"""Inertia of the servo's output (kg m^2) with a series spring and no ``servo_rotor_inertia``:
of the order of a hobby servo's rotor seen through its gears (docs/morphology.md). With the
default ``servo_kp`` its position loop's natural frequency times the 1 ms step is 0.14."""
_NONE_ALLOWED = {"L_pivot", "I_pitch", *STRUCTURE_OPTIONS}
ROOT_AXIS_MIN_ANGLE = 30.0 * DEG
"""Smallest angle (rad) between a wing's root hinge and its roll or opening hinge. The hinges
are on one body: on a shared axis their joint-space inertia is singular, and near one the
motion in which they turn against each other has almost no inertia, which the explicit spring
cannot follow at the 1 ms step (docs/morphology.md)."""
INERTIA_BODY_MAX = 100.0
"""Largest principal inertia of the body (kg m^2) that ``inertia_body`` may give."""


def validate(m: Morphology) -> None:
    """Check every field of ``m`` (docs/inputs.md); raise :class:`InputError` naming the first bad one.

    Parameters
    ----------
    m : Morphology
        The morphology to check against :data:`RANGES` and the cross-field rules.
    """
    if not isinstance(m.name, str) or not m.name:
        raise InputError("name must be a non-empty string")
    for name, (lo, hi, lo_open, hi_open, unit) in RANGES.items():
        value = getattr(m, name)
        if value is None and name in _NONE_ALLOWED:
            continue
        check_range(name, value, lo, hi, lo_open=lo_open, hi_open=hi_open, unit=unit)
    if m.D > m.L:
        raise InputError(f"D must be in (0, L] = (0, {m.L:g}] m, got {m.D:g}")
    _validate_structure(m)
    if m.com_body is not None:
        if len(m.com_body) != 3:
            raise InputError("com_body must have 3 components (x, y, z) in m")
        box_lo = (-m.l_body, -m.w_body / 2, 0.0)
        box_hi = (0.0, m.w_body / 2, m.h_body)
        for axis, v, a, b in zip("xyz", m.com_body, box_lo, box_hi, strict=True):
            check_range(f"com_body_{axis}", v, a, b, unit="m")
    if m.wing_pivot is not None:
        pivot_lo = (-m.L, -m.W / 2, -m.L)
        pivot_hi = (m.L, m.W / 2, m.L)
        for axis, v, a, b in zip("xyz", m.wing_pivot, pivot_lo, pivot_hi, strict=True):
            check_range(f"wing_pivot_{axis}", v, a, b, unit="m")
    if m.inertia_body is not None:
        if len(m.inertia_body) != 3:
            raise InputError("inertia_body must have 3 components (Ixx, Iyy, Izz) in kg m^2")
        for axis, v in zip(("xx", "yy", "zz"), m.inertia_body, strict=True):
            check_range(
                f"inertia_body_{axis}", v, 0.0, INERTIA_BODY_MAX, lo_open=True, unit="kg m^2"
            )


def _validate_structure(m: Morphology) -> None:
    """The structural options' cross-field rules (docs/morphology.md)."""
    for needs, given in (
        ("wing_root_stiffness", "wing_root_damping"),
        ("wing_root_stiffness", "wing_root_axis"),
        ("servo_series_stiffness", "servo_series_damping"),
        ("servo_series_stiffness", "servo_rotor_inertia"),
    ):
        if getattr(m, given) is not None and getattr(m, needs) is None:
            raise InputError(f"{given} needs {needs} (N m/rad, in (0, 1e6])")
    if m.wing_root_axis is not None:
        hinge = (0.0, 1.0, 0.0) if m.wing_axis is None else m.wing_axis
        for other, name in (((1.0, 0.0, 0.0), "the roll axis (+x)"), (hinge, "the opening hinge")):
            cos = abs(sum(a * b for a, b in zip(m.wing_root_axis, other, strict=True)))
            if cos > math.cos(ROOT_AXIS_MIN_ANGLE):
                raise InputError(
                    f"wing_root_axis must be at least {ROOT_AXIS_MIN_ANGLE / DEG:g} deg from "
                    f"{name}, got {math.degrees(math.acos(min(cos, 1.0))):.3g} deg"
                )
    if m.body_front_chamfer is not None and m.body_front_radius is not None:
        raise InputError("give body_front_chamfer or body_front_radius, not both")
    top = min(m.h_body / 2.0, m.l_body)
    for name in ("body_front_chamfer", "body_front_radius"):
        if getattr(m, name) is not None:
            check_range(name, getattr(m, name), 0.0, top, unit="m")


def _vector3(name: str, value: object, unit: str = "") -> tuple[float, float, float]:
    """``value`` as a tuple of 3 finite floats; :class:`InputError` naming ``name`` if not."""
    try:
        items = list(value)  # type: ignore[call-overload]
    except TypeError:
        raise InputError(f"{name} must have 3 components (x, y, z), got {value!r}") from None
    if len(items) != 3:
        raise InputError(f"{name} must have 3 components (x, y, z), got {len(items)}")
    x, y, z = (check_finite(f"{name}_{a}", v, unit) for a, v in zip("xyz", items, strict=True))
    return x, y, z


WING_AXIS_MIN_NORM = 1e-9
"""The shortest wing_axis accepted before it is normalised (docs/roll.md)."""


def unit_wing_axis(axis: object) -> tuple[float, float, float]:
    """The wing hinge's direction ``axis`` (3 finite components) scaled to unit length.

    An axis already within 1e-12 of unit length is kept as given, so that normalising is
    idempotent and a morphology file's values read back unchanged (docs/roll.md).

    Parameters
    ----------
    axis : sequence of 3 float
        Direction ``(x, y, z)`` in the body frame B, any length of at least
        :data:`WING_AXIS_MIN_NORM`.

    Raises
    ------
    InputError
        If ``axis`` does not have 3 finite components or is shorter than
        :data:`WING_AXIS_MIN_NORM`.
    """
    return _unit_vector("wing_axis", axis)


def _unit_vector(name: str, axis: object) -> tuple[float, float, float]:
    """``axis`` scaled to unit length, kept as given within 1e-12 of it (:func:`unit_wing_axis`)."""
    x, y, z = _vector3(name, axis)
    norm = math.sqrt(x * x + y * y + z * z)
    if not norm >= WING_AXIS_MIN_NORM:
        raise InputError(
            f"{name} must be a nonzero direction (norm >= {WING_AXIS_MIN_NORM:g}), "
            f"got norm {norm:g}"
        )
    if abs(norm - 1.0) <= 1e-12:
        return x, y, z
    return x / norm, y / norm, z / norm


# ---------------------------------------------------------------------------------------------
# Morphology files (docs/inputs.md): TOML with the unit in every key name.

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
    "theta_wing_max": ("theta_wing_max_deg", DEG),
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
    "wing_axis": ("wing_axis", 1.0),
    "wing_pivot": ("wing_pivot_m", 1.0),
    "roll_quadratic": ("roll_quadratic_per_rad", 1.0),
    "roll_cubic": ("roll_cubic_per_rad2", 1.0),
    "roll_quartic": ("roll_quartic_per_rad3", 1.0),
    "wing_root_stiffness": ("wing_root_stiffness_N_m_per_rad", 1.0),
    "wing_root_damping": ("wing_root_damping_N_m_s_per_rad", 1.0),
    "wing_root_axis": ("wing_root_axis", 1.0),
    "servo_series_stiffness": ("servo_series_stiffness_N_m_per_rad", 1.0),
    "servo_series_damping": ("servo_series_damping_N_m_s_per_rad", 1.0),
    "servo_rotor_inertia": ("servo_rotor_inertia_kg_m2", 1.0),
    "body_front_chamfer": ("body_front_chamfer_m", 1.0),
    "body_front_radius": ("body_front_radius_m", 1.0),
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
    "wing_axis",
    "wing_pivot",
    *STRUCTURE_OPTIONS,
}


def to_toml_dict(m: Morphology) -> dict[str, object]:
    """The morphology as a TOML-ready dict, units in the key names (docs/inputs.md).

    Parameters
    ----------
    m : Morphology
        The morphology; fields that are None are left out, ``theta_wing_max`` goes in deg.
    """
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
    """Write ``m`` as a morphology file that :func:`read_toml` reads back.

    Parameters
    ----------
    m : Morphology
        The morphology to write.
    path : str or Path
        The TOML file to write; it is replaced if it exists.
    """
    import tomli_w

    Path(path).write_text(tomli_w.dumps(to_toml_dict(m)))


def from_toml_dict(data: dict[str, object], source: str = "morphology file") -> Morphology:
    """Build and validate a morphology from a dict with unit-suffixed keys.

    Parameters
    ----------
    data : dict
        A parsed morphology file: ``name`` and the unit-suffixed keys of docs/inputs.md
        (``m_total_kg``, ``theta_wing_max_deg``, ...); optional keys may be left out.
    source : str
        Where ``data`` came from, named in error messages; its stem is the default ``name``.

    Raises
    ------
    InputError
        On an unknown or missing key, or a value that is not finite or out of range.
    """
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
        if name in ("com_body", "inertia_body", "wing_axis", "wing_pivot", "wing_root_axis"):
            if not isinstance(value, list) or len(value) != 3:
                raise InputError(f"{source}: {key} must be a list of 3 numbers")
            kwargs[name] = tuple(check_finite(key, v) * factor for v in value)
        else:
            kwargs[name] = check_finite(key, value) * factor
    return Morphology(**kwargs)  # type: ignore[arg-type]


def read_toml(path: str | Path) -> Morphology:
    """Read and validate a morphology file (docs/inputs.md).

    Parameters
    ----------
    path : str or Path
        A TOML morphology file in the format of :func:`from_toml_dict`.
    """
    p = Path(path)
    try:
        data = tomllib.loads(p.read_text())
    except FileNotFoundError:
        raise InputError(f"morphology file {str(p)!r} does not exist") from None
    except (tomllib.TOMLDecodeError, UnicodeDecodeError) as exc:
        raise InputError(f"morphology file {str(p)!r} is not valid TOML: {exc}") from None
    return from_toml_dict(data, source=str(p))
