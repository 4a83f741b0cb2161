"""The one shape of a morphology: body box, wing shells, their poses and mass (docs/morphology.md).

Every model takes its geometry from this module, from one parametrisation of the shell and one
sampling of it:

* the landscape (:func:`shape_points`) and the simulation (its collision meshes,
  :func:`wing_shell_mesh`) sample each wing's half-shell at :data:`N_PSI` x :data:`N_PHI`
  points, so that the landscape's barrier belongs to the very polytope that MuJoCo collides;
* the planar analysis (:func:`sagittal_section`) takes the dorsal ridge of the same shell
  (phi = pi/2, y = 0), sampled finer in psi (:data:`N_ARC`);
* the thin-shell mass properties (:func:`wing_mass_properties`) integrate over the same
  parametrisation.

Geometry conventions (docs/conventions.md), body frame B: x anterior, y left, z dorsal, origin at
the anterior-ventral edge of the body box.

* Body box: x in [-l_body, 0], y in [-w_body/2, w_body/2], z in [0, h_body].
* Shell: the dorsal half (z >= z_rim) of an ellipsoid with semi-axes (a, b, c) = (L/2, W/2,
  eps*L), centred at (x_c, 0, z_rim) with x_c = L/2 - D and truncated by the plane x = 0, so
  that it covers x in [-D, 0]. The left wing is its y >= 0 half, the right wing its y <= 0
  half:

  .. math:: r(\\psi, \\phi) = (x_c + a\\cos\\psi,\\; \\pm b\\sin\\psi\\cos\\phi,\\;
            z_{rim} + c\\sin\\psi\\sin\\phi),

  with psi from the cut at x = 0 (psi_0) to the rear vertex (pi) and phi from the rim (0) to
  the dorsal ridge on the sagittal plane (pi/2).
* Wing joint: the wing opens by theta about its hinge, the unit axis a through the pivot Q of
  :func:`wing_hinge` (by default the lateral axis +y through H = (x_hinge, 0, z_hinge): a
  positive angle lifts the rear end dorsally; ``Morphology.wing_axis`` and ``wing_pivot`` give
  an oblique hinge, docs/roll.md), and rolls by roll_per_pitch * theta about a fore-aft axis
  through P = (x_hinge, +-roll_axis_y, z_hinge) that turns with the wing (the hinge is the
  outer joint, roll the inner one, as in the MuJoCo model); with ``roll_quadratic``,
  ``roll_cubic`` or ``roll_quartic`` the roll is the polynomial k(theta) theta =
  roll_per_pitch theta + c2 theta^2 + c3 theta^3 + c4 theta^4 of :func:`wing_roll` (the
  simulation's joint equality). Positive roll is right-handed
  about +x for the left wing and about -x for the right wing, so that it lifts the outer rim.
  The right wing's hinge is the mirror image of the left one's in the sagittal plane. A wing
  point p at theta = 0 moves to

  .. math:: p' = Q + R_a(\\theta)\\,[P + R_{\\pm x}(k\\theta)(p - P) - Q],

  with R_a Rodrigues' rotation about a (R_y for the default hinge) and k theta the roll of
  :func:`wing_roll`.
* Body front (docs/morphology.md): ``body_front_chamfer`` or ``body_front_radius`` cut the box's
  dorsal and ventral front edges (x = 0, z = 0 and z = h_body); the body's collision shape is
  then the hull of :func:`body_hull_points`, the landscape's and the simulation's alike.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from functools import lru_cache

import numpy as np

from selfright.errors import InputError, check_range
from selfright.geometry.morphology import Morphology
from selfright.geometry.orientation import rodrigues, rot_x, rot_y

N_PSI = 32
"""Samples of each wing shell along it (psi), for the landscape and the simulation alike.

The simulation's contact dynamics, and so the calibrated model and the study's speed effect
(Li et al. 2017, Figs. 4-5), depend on this resolution; the calibration used 32.
"""
N_PHI = 12
"""Samples of each wing shell around it (phi, from the rim to the dorsal ridge)."""
N_ARC = 160
"""Samples of the sagittal section's arc (the shell's dorsal ridge, psi only).

Finer than :data:`N_PSI`: the planar analysis rolls a 2D outline whose resting heights, and so
theta_req, follow the chords of the sampled arc. At 160 samples theta_req moves by at most one
0.25 deg grid step when the sampling doubles, over every cell of the Fig. 9 sweep and every
preset (tested in the planar analysis' convergence tests); at 128 some cells move by 0.5 deg.
A 2D sample costs little; the 3D hull keeps :data:`N_PSI`, which the simulation was calibrated
with.
"""

_SIDES = ("left", "right")


def _check_side(side: str) -> float:
    """The sign of y of wing ``side``: +1 (left) or -1 (right)."""
    if side not in _SIDES:
        raise InputError(f"side must be 'left' or 'right', got {side!r}")
    return 1.0 if side == "left" else -1.0


# ---------------------------------------------------------------------------------------------
# The shell's parametrisation and its sampling


def _shell_axes(m: Morphology) -> tuple[float, float, float, float, float]:
    """(a, b, c, x_c, z_rim) of the shell (m), from the geometry key of :func:`_geometry_key`."""
    L, W, eps, D, z_rim = _geometry_key(m)
    return L / 2.0, W / 2.0, eps * L, L / 2.0 - D, z_rim


def _geometry_key(m: Morphology) -> tuple[float, ...]:
    return (m.L, m.W, m.eps, m.D, m.z_rim)


def _shell_points(
    axes: tuple[float, float, float, float, float], P: np.ndarray, F: np.ndarray, sgn: float
) -> np.ndarray:
    """r(psi, phi) of the module docstring at parameter grids ``P``, ``F`` (rad), shape (..., 3)."""
    a, b, c, xc, z_rim = axes
    s = np.sin(P)
    return np.stack([xc + a * np.cos(P), sgn * b * s * np.cos(F), z_rim + c * s * np.sin(F)], -1)


def _arc_angles(m: Morphology) -> tuple[float, float]:
    """Parametric angles psi (rad) of the shell's cut at x = 0 and of its rear vertex (pi)."""
    a, _, _, xc, _ = _shell_axes(m)
    cos0 = float(np.clip(-xc / a, -1.0, 1.0))  # x = xc + a cos(psi) = 0
    return math.acos(cos0), math.pi


def shell_surface(m: Morphology, side: str, psi: np.ndarray, phi: np.ndarray) -> np.ndarray:
    """Points r(psi, phi) of one wing's half-shell at theta = 0, in B (m).

    Parameters
    ----------
    m : Morphology
        The shell's geometry (``L``, ``W``, ``eps``, ``D``, ``z_rim``).
    side : {"left", "right"}
        Which wing: the y >= 0 half of the shell or the y <= 0 half.
    psi : ndarray, shape (n_psi,)
        Angles along the shell (rad), in [psi_0, pi] (from the cut at x = 0 to the rear vertex).
    phi : ndarray, shape (n_phi,)
        Angles around it (rad), in [0, pi/2] (from the rim to the dorsal ridge).

    Returns
    -------
    ndarray, shape (n_psi, n_phi, 3)
    """
    sgn = _check_side(side)
    P, F = np.meshgrid(np.asarray(psi, dtype=float), np.asarray(phi, dtype=float), indexing="ij")
    return _shell_points(_shell_axes(m), P, F, sgn)


# ---------------------------------------------------------------------------------------------
# Sagittal section (docs/planar.md)


@dataclass(frozen=True)
class SagittalSection:
    """The planar idealisation of a morphology (docs/planar.md), in body (x, z) coordinates (m).

    Attributes
    ----------
    body : ndarray, shape (4, 2)
        Body rectangle corners, counter-clockwise from the rear-bottom corner.
    wing : ndarray, shape (n_arc + 1, 2)
        Wing outline at theta_wing = 0: the shell's dorsal ridge from the rear vertex (x = -D)
        to the truncation at x = 0, then the truncation's rim point (0, z_rim), both wings
        together.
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


def sagittal_section(m: Morphology, n_arc: int = N_ARC) -> SagittalSection:
    """The sagittal section of ``m`` (docs/planar.md), its arc sampled at ``n_arc`` points.

    The arc is the dorsal ridge (phi = pi/2, on the sagittal plane) of the shell of
    :func:`shell_surface`, sampled uniformly in psi from the rear vertex to the cut at x = 0
    (finer than the 3D shell; see :data:`N_ARC`). The wings' CoM is that of the 3D thin shell
    (both halves), projected on the sagittal plane, so that the planar and 3D models share one
    mass distribution.

    Parameters
    ----------
    m : Morphology
        The morphology.
    n_arc : int
        Samples of the arc, >= 3.
    """
    if n_arc < 3:
        raise InputError(f"n_arc must be an integer >= 3, got {n_arc}")
    psi0, psi1 = _arc_angles(m)
    psi = np.linspace(psi1, psi0, n_arc)  # rear vertex first
    ridge = shell_surface(m, "left", psi, np.array([math.pi / 2.0]))[:, 0]
    a, _, _, xc, _ = _shell_axes(m)
    wing = np.vstack([ridge[:, [0, 2]], [[min(0.0, xc + a), m.z_rim]]])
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


# ---------------------------------------------------------------------------------------------
# 3D wing shells, their thin-shell mass properties and their poses (docs/morphology.md)


def wing_shell_mesh(
    m: Morphology, side: str, n_psi: int = N_PSI, n_phi: int = N_PHI
) -> tuple[np.ndarray, np.ndarray]:
    """A triangulated surface of one wing's half-shell at theta = 0, in B (m).

    Its vertices are the landscape's shell points (:func:`shape_points`) and the simulation's
    collision mesh alike.

    Parameters
    ----------
    m : Morphology
        The shell's geometry.
    side : {"left", "right"}
        Which wing.
    n_psi, n_phi : int
        Samples along the shell (psi, from the cut at x = 0 to the rear vertex) and around it
        (phi, from the rim to the dorsal ridge), each uniform and including both ends.

    Returns
    -------
    vertices : ndarray, shape (n_psi * n_phi, 3)
        Row ``i * n_phi + j`` is r(psi_i, phi_j).
    triangles : ndarray of int, shape (2 * (n_psi - 1) * (n_phi - 1), 3)
    """
    _check_side(side)
    psi0, psi1 = _arc_angles(m)
    psi = np.linspace(psi0, psi1, n_psi)
    phi = np.linspace(0.0, math.pi / 2.0, n_phi)
    verts = shell_surface(m, side, psi, phi).reshape(-1, 3)
    idx = np.arange(n_psi * n_phi).reshape(n_psi, n_phi)
    v00, v01 = idx[:-1, :-1].ravel(), idx[:-1, 1:].ravel()
    v10, v11 = idx[1:, :-1].ravel(), idx[1:, 1:].ravel()
    tris = np.concatenate([np.stack([v00, v10, v11], 1), np.stack([v00, v11, v01], 1)])
    return verts, tris


@dataclass(frozen=True)
class MassProperties:
    """Mass, CoM and inertia tensor about the CoM of a rigid part, in the body frame B.

    Attributes
    ----------
    mass : float
        Mass (kg).
    com : ndarray, shape (3,)
        Centre of mass in B (m).
    inertia : ndarray, shape (3, 3)
        Inertia tensor about ``com``, axes of B (kg m^2).
    """

    mass: float
    com: np.ndarray
    inertia: np.ndarray


def wing_mass_properties(m: Morphology, side: str = "both") -> MassProperties:
    """Thin-shell mass properties of one wing, or of both together, at theta = 0.

    The wing's mass is spread uniformly over its surface area. The surface integrals of the
    area, first and second moments are taken by 64 x 32 Gauss-Legendre quadrature over the
    shell's smooth parametrisation r(psi, phi) (accurate to about 1e-10 relative).

    .. math:: I = \\operatorname{tr}(S)\\,\\mathbb{1} - S, \\quad
              S = \\frac{m}{A}\\int (r - \\bar r)(r - \\bar r)^T\\,dA

    Parameters
    ----------
    m : Morphology
        The shell's geometry and ``m_wing``.
    side : {"both", "left", "right"}
        One wing, or both together (mass ``2 * m_wing``).
    """
    if side not in (*_SIDES, "both"):
        raise InputError(f"side must be 'left', 'right' or 'both', got {side!r}")
    return _wing_mass_properties_cached(_geometry_key(m), m.m_wing, side)


@lru_cache(maxsize=4)
def _gauss_legendre(n: int) -> tuple[np.ndarray, np.ndarray]:
    return np.polynomial.legendre.leggauss(n)


@lru_cache(maxsize=512)
def _wing_mass_properties_cached(
    key: tuple[float, ...], m_wing: float, side: str
) -> MassProperties:
    L, W, eps, D, z_rim = key
    axes = (L / 2.0, W / 2.0, eps * L, L / 2.0 - D, z_rim)
    a, b, c, xc, _ = axes
    psi0 = math.acos(float(np.clip(-xc / a, -1.0, 1.0)))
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
    pts = _shell_points(axes, P, F, 1.0).reshape(-1, 3)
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


def wing_hinge(m: Morphology, side: str) -> tuple[np.ndarray, np.ndarray]:
    """The opening hinge of wing ``side``: its unit axis and a point on it (pivot), in B.

    The one definition of the hinge, which :func:`wing_pose` (so the landscape) and the MuJoCo
    model's opening joint both take (docs/roll.md). The left wing's axis is
    ``m.wing_axis`` (default +y, the lateral pitch axis) and its pivot ``m.wing_pivot``
    (default H = (x_hinge, 0, z_hinge)). The right wing's hinge is their mirror image in the
    sagittal plane y -> -y: the pivot as the point (px, -py, pz) and the axis as the axial
    vector (-ax, ay, -az), so that equal openings of the two wings are mirror images of each
    other.

    Parameters
    ----------
    m : Morphology
        The morphology.
    side : {"left", "right"}
        Which wing.

    Returns
    -------
    axis : ndarray, shape (3,)
        Unit vector (-).
    pivot : ndarray, shape (3,)
        Point (m).
    """
    sgn = _check_side(side)
    axis = np.array([0.0, 1.0, 0.0]) if m.wing_axis is None else np.array(m.wing_axis)
    if m.wing_pivot is None:
        pivot = np.array([m.x_hinge, 0.0, m.z_hinge])
    else:
        pivot = np.array(m.wing_pivot)
    if sgn < 0.0:  # 0.0 - v, not -v: no negative zeros (they would change the model's text)
        axis = np.array([0.0 - axis[0], axis[1], 0.0 - axis[2]])
        pivot = np.array([pivot[0], 0.0 - pivot[1], pivot[2]])
    return axis, pivot


def wing_roll(m: Morphology, theta: float) -> float:
    """The wing's roll (rad) at opening ``theta`` (rad): the coupling's polynomial.

    .. math:: \\rho(\\theta) = k\\,\\theta + c_2\\theta^2 + c_3\\theta^3 + c_4\\theta^4

    with k = ``roll_per_pitch`` and c2 .. c4 ``roll_quadratic``, ``roll_cubic`` and
    ``roll_quartic`` (:attr:`Morphology.roll_coef`, the coefficients that the simulation's
    joint equality takes; docs/morphology.md). Without the higher terms it is ``k * theta``,
    exactly as before they existed.

    Parameters
    ----------
    m : Morphology
        The morphology.
    theta : float
        Opening angle (rad).
    """
    roll = m.roll_per_pitch * theta
    if m.roll_is_linear:
        return roll
    _, _, c2, c3, c4 = m.roll_coef
    return roll + theta * theta * (c2 + theta * (c3 + theta * c4))


def wing_roll_rate(m: Morphology, theta: float) -> float:
    """The derivative d roll / d theta (-) of :func:`wing_roll` at ``theta`` (rad).

    Parameters
    ----------
    m : Morphology
        The morphology.
    theta : float
        Opening angle (rad).
    """
    if m.roll_is_linear:
        return m.roll_per_pitch
    _, k, c2, c3, c4 = m.roll_coef
    return k + theta * (2.0 * c2 + theta * (3.0 * c3 + theta * 4.0 * c4))


def wing_pose(m: Morphology, side: str, theta: float) -> tuple[np.ndarray, np.ndarray]:
    """Rigid transform of a wing opened by ``theta`` (rad): ``p' = R @ p + t``.

    The transform of the module docstring: the turn about the hinge of :func:`wing_hinge`,
    then the coupled roll.

    Parameters
    ----------
    m : Morphology
        The morphology.
    side : {"left", "right"}
        Which wing.
    theta : float
        Opening angle (rad), in [0, ``m.theta_wing_max``].

    Returns
    -------
    R : ndarray, shape (3, 3)
    t : ndarray, shape (3,)
    """
    sgn = _check_side(side)
    theta = check_range(
        f"theta_{side[0].upper()}", theta, -1e-12, m.theta_wing_max + 1e-12, unit="rad"
    )
    axis, H = wing_hinge(m, side)
    P = np.array([m.x_hinge, sgn * m.roll_axis_y, m.z_hinge])
    if m.wing_axis is None:
        Rp = rot_y(theta)  # the lateral axis, by the exact arithmetic of rot_y
    else:
        Rp = rodrigues(axis, math.sin(theta), math.cos(theta))
    Rr = rot_x(sgn * wing_roll(m, theta))
    R = Rp @ Rr
    t = H + Rp @ (P - Rr @ P - H)
    return R, t


def body_box_corners(m: Morphology) -> np.ndarray:
    """The 8 corners of the body box in B (m), shape (8, 3).

    Parameters
    ----------
    m : Morphology
        Its ``l_body``, ``w_body`` and ``h_body`` give the box.
    """
    xs = (-m.l_body, 0.0)
    ys = (-m.w_body / 2.0, m.w_body / 2.0)
    zs = (0.0, m.h_body)
    return np.array([[x, y, z] for x in xs for y in ys for z in zs])


N_ROUND = 8
"""Segments of each rounded body front edge (``body_front_radius``): the hull's vertices lie
on the arc, so the hull is inside the rounded body by at most r (1 - cos(pi / 32)), 0.5 % of
r."""


def body_profile(m: Morphology) -> np.ndarray:
    """The body's outline in its (x, z) plane (m), counter-clockwise from the rear-bottom corner.

    The box's rectangle, its dorsal and ventral front edges (x = 0) cut by a 45-degree chamfer
    of legs ``body_front_chamfer`` or rounded with radius ``body_front_radius`` (sampled at
    :data:`N_ROUND` segments each; docs/morphology.md).

    Parameters
    ----------
    m : Morphology
        The body box and its front edges.

    Returns
    -------
    ndarray, shape (n, 2)
        4 points for square edges, 6 for a chamfer, 4 + 2 * N_ROUND for a rounding.
    """
    lb, hb, c = m.l_body, m.h_body, m.front_bevel
    if c <= 0.0:
        return np.array([[-lb, 0.0], [0.0, 0.0], [0.0, hb], [-lb, hb]])
    if m.body_front_chamfer is not None:
        front = [[-c, 0.0], [0.0, c], [0.0, hb - c], [-c, hb]]
    else:
        phi = np.linspace(0.0, math.pi / 2.0, N_ROUND + 1)
        ventral = np.c_[-c + c * np.sin(phi), c - c * np.cos(phi)]
        dorsal = np.c_[-c + c * np.cos(phi), hb - c + c * np.sin(phi)]
        front = np.vstack([ventral, dorsal]).tolist()
    return np.array([[-lb, 0.0], *front, [-lb, hb]])


def body_hull_points(m: Morphology) -> np.ndarray:
    """The points whose convex hull is the body's collision shape, in B (m), shape (n, 3).

    The box's 8 corners (:func:`body_box_corners`, in its order) without a front chamfer or
    rounding; otherwise :func:`body_profile` at y = -w_body/2, then at y = +w_body/2.

    Parameters
    ----------
    m : Morphology
        The body box and its front edges.
    """
    if m.front_bevel <= 0.0:
        return body_box_corners(m)
    xz = body_profile(m)
    half = m.w_body / 2.0
    return np.vstack([np.c_[xz[:, 0], np.full(len(xz), y), xz[:, 1]] for y in (-half, half)])


def body_hull_mesh(m: Morphology) -> tuple[np.ndarray, np.ndarray]:
    """A triangulated surface of the body's prism of :func:`body_profile` (m), in B.

    Parameters
    ----------
    m : Morphology
        The body box and its front edges.

    Returns
    -------
    vertices : ndarray, shape (2 n, 3)
        :func:`body_hull_points` for a chamfered or rounded front (the box's corners else).
    triangles : ndarray of int, shape (4 n - 4, 3)
        The two end caps (fans) and the side quads, two triangles each.
    """
    n = len(body_profile(m))
    verts = body_hull_points(m)
    if m.front_bevel <= 0.0:  # box corners, ordered x, y, z: back to the prism's order
        verts = verts[[0, 4, 5, 1, 2, 6, 7, 3]]
    i = np.arange(n)
    j = (i + 1) % n
    caps = [[0, k, k + 1] for k in range(1, n - 1)] + [
        [n, n + k + 1, n + k] for k in range(1, n - 1)
    ]
    sides = np.r_[np.c_[i, j, n + j], np.c_[i, n + j, n + i]]
    return verts, np.vstack([np.array(caps), sides]).astype(int)


def shape_points(
    m: Morphology, theta_L: float, theta_R: float, *, n_psi: int = N_PSI, n_phi: int = N_PHI
) -> np.ndarray:
    """Points whose convex hull is the robot at wing angles (theta_L, theta_R), in B (m).

    The same points as the simulation's collision geometry (its body box and its wing meshes,
    :func:`wing_shell_mesh`) at these wing angles.

    Parameters
    ----------
    m : Morphology
        The morphology.
    theta_L, theta_R : float
        Opening angles of the left and right wings (rad), each in [0, ``m.theta_wing_max``].
    n_psi, n_phi : int
        Samples of each wing shell along and around it, as in :func:`wing_shell_mesh`.

    Returns
    -------
    ndarray, shape (n_body + 2 * n_psi * n_phi, 3)
        The body's hull points (:func:`body_hull_points`: the box's 8 corners unless its front
        edges are chamfered or rounded), then the left and the right wing shells, each moved by
        :func:`wing_pose`.
    """
    parts = [body_hull_points(m)]
    for side, theta in (("left", theta_L), ("right", theta_R)):
        v, _ = wing_shell_mesh(m, side, n_psi, n_phi)
        R, t = wing_pose(m, side, theta)
        parts.append(v @ R.T + t)
    return np.vstack(parts)


def total_com(m: Morphology, theta_L: float, theta_R: float) -> np.ndarray:
    """CoM of the whole robot at wing angles (theta_L, theta_R), in B (m), shape (3,).

    Parameters
    ----------
    m : Morphology
        The morphology.
    theta_L, theta_R : float
        Opening angles of the left and right wings (rad), each in [0, ``m.theta_wing_max``].
    """
    c = m.m_body * m.body_com
    for side, theta in (("left", theta_L), ("right", theta_R)):
        props = wing_mass_properties(m, side)
        R, t = wing_pose(m, side, theta)
        c = c + props.mass * (R @ props.com + t)
    return c / m.m_total
