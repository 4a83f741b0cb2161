"""The path a trial takes: its rotation axis, righting mode and first body contact (docs/trials.md).

Pure functions of poses, shared by :func:`selfright.trials.analysis.analyse` for simulated and
tracked trials alike, for any robot: the poses are those of the base body's frame B (x
anterior, y left, z dorsal; for an assembly, the frame its ``[frame]`` table names,
docs/robots.md). Rotations are 3 x 3 matrices mapping B-vectors to W-vectors (W: Z up, the
ground the plane Z = 0).

* :func:`rotation_axis_angle`: the angle between the ground-plane axis of the rotation from one
  pose to another and the first pose's fore-aft axis, the study's beta/2 (Fig. 11a,
  docs/heading.md);
* :func:`rotation_axis_angles`: the same from one pose to several, in one conversion;
* :func:`righting_mode`: ``pitch`` (over the head) or ``roll`` (over a side) from that angle;
* :func:`contact_region` and :func:`first_contact`: the region of the base body's box that
  touches the ground first after the body passes vertical.
"""

from __future__ import annotations

import math

import numpy as np
from scipy.spatial.transform import Rotation

from selfright.errors import InputError
from selfright.trials import rotations

RIGHTING_MODES = ("pitch", "roll")
"""Every value :func:`righting_mode` returns (docs/trials.md)."""

MODE_SPLIT = math.radians(45.0)
"""Rotation-axis angle (rad) that splits a pitch from a roll (:func:`righting_mode`): the axis
is as far from the fore-aft axis as from the lateral one, and a half turn about it changes the
heading by 90 deg, halfway between a roll (0) and a pitch over the head (180)."""

FIRST_CONTACTS = ("ventral", "dorsal", "head", "tail", "left_side", "right_side")
"""Every value :func:`contact_region` returns: the face of the base body's box that lies
flattest on the ground (docs/trials.md)."""

CONTACT_HEIGHT = 1e-3
"""Lowest body point height (m) that counts as touching the ground, where no contact flags are
recorded (:func:`first_contact`)."""

_AXIS_EPS = 1e-9
_REGIONS = (("tail", "head"), ("right_side", "left_side"), ("ventral", "dorsal"))


def _matrix(name: str, value: object) -> np.ndarray:
    r = np.asarray(value, dtype=float)
    if r.shape != (3, 3) or not np.all(np.isfinite(r)):
        raise InputError(f"{name} must be a finite 3 x 3 rotation matrix, got shape {r.shape}")
    return r


def rotation_axis_angle(start: object, end: object) -> float | None:
    """Angle (rad) between the ground-plane rotation axis from ``start`` to ``end`` and the
    start's fore-aft axis, in [0, pi/2] (docs/trials.md, docs/heading.md).

    The rotation taking the body from ``start`` to ``end`` is :math:`R_e R_s^T` in W; its axis
    :math:`u` (from its rotation vector) is projected onto the ground, and the fore-aft axis
    :math:`x_B` of ``start`` too. Both are lines, so the angle is

    .. math:: \\alpha = \\arctan \\frac{|u_h \\times x_h|}{|u_h \\cdot x_h|} \\in [0, \\pi/2].

    A half turn about a horizontal axis at :math:`\\alpha` from the fore-aft axis, from a pose
    with :math:`x_B` horizontal, changes the heading by :math:`\\beta = 2\\alpha`: the fore-aft
    axis is reflected in the rotation axis. So :math:`\\alpha` is the study's beta/2 of the
    ellipsoid model (Fig. 11a): :math:`\\pi/2` for a pitch over the head (rotation about the
    lateral axis), 0 for a roll over the side (about the fore-aft axis).

    Parameters
    ----------
    start, end : array_like, shape (3, 3)
        Rotation matrices of the two poses, B to W.

    Returns
    -------
    float or None
        None where the angle does not exist: no rotation, a rotation about the vertical only
        (its axis projects to less than 1e-9), or a vertical fore-aft axis at ``start``.
    """
    rs, re = _matrix("start", start), _matrix("end", end)
    return _axis_angle(Rotation.from_matrix(re @ rs.T).as_rotvec(), rs)


def rotation_axis_angles(start: object, ends: object) -> list[float | None]:
    """:func:`rotation_axis_angle` from ``start`` to each of ``ends``, with one conversion of
    all the rotations to rotation vectors (docs/trials.md).

    Parameters
    ----------
    start : array_like, shape (3, 3)
        Rotation matrix of the first pose, B to W.
    ends : array_like, shape (k, 3, 3)
        Rotation matrices of the other poses, B to W.

    Returns
    -------
    list of (float or None), length k
        Each angle (rad) in [0, pi/2], or None where it does not exist.
    """
    rs = _matrix("start", start)
    re = np.asarray(ends, dtype=float)
    if re.ndim != 3 or re.shape[1:] != (3, 3) or not np.all(np.isfinite(re)):
        raise InputError(f"ends must be finite 3 x 3 rotation matrices, got shape {re.shape}")
    rotvecs = rotations.matrix_rotvecs(np.stack([r @ rs.T for r in re]))
    return [_axis_angle(v, rs) for v in rotvecs]


def _axis_angle(rotvec: np.ndarray, rs: np.ndarray) -> float | None:
    """The angle of :func:`rotation_axis_angle` from the rotation vector (3,) of the relative
    rotation and the start's matrix ``rs`` (3, 3)."""
    u, x = rotvec[:2], rs[:2, 0]
    nu, nx = float(np.hypot(*u)), float(np.hypot(*x))
    if nu < _AXIS_EPS or nx < _AXIS_EPS:
        return None
    # atan2 of the cross and dot products: as precise near 0 and pi/2 as anywhere (arccos of
    # the normalised dot product loses half the digits near 0).
    return math.atan2(abs(float(u[0] * x[1] - u[1] * x[0])), abs(float(u @ x)))


def righting_mode(axis_angle: float) -> str:
    """``pitch`` (over the head) or ``roll`` (over a side) of a rotation-axis angle (docs/trials.md).

    ``pitch`` where the angle to the fore-aft axis is at least :data:`MODE_SPLIT` (45 deg),
    so that the axis lies nearer the lateral axis; ``roll`` below it.

    Parameters
    ----------
    axis_angle : float
        :func:`rotation_axis_angle` (rad), in [0, pi/2].
    """
    if not 0.0 <= axis_angle <= math.pi / 2 + 1e-12:
        raise InputError(f"axis_angle must be in [0, pi/2] rad, got {axis_angle!r}")
    return "pitch" if axis_angle >= MODE_SPLIT else "roll"


def _body_points(body_points: object) -> np.ndarray:
    p = np.asarray(body_points, dtype=float)
    if p.ndim != 2 or p.shape[1] != 3 or p.shape[0] < 2 or not np.all(np.isfinite(p)):
        raise InputError(f"body_points must be finite with shape (k, 3), k >= 2, got {p.shape}")
    return p


def contact_region(rotation: object, body_points: object) -> str:
    """The face of the base body's box that lies flattest on the ground (docs/trials.md).

    With :math:`d = -R^T Z` the downward direction in B and :math:`h` the half-sizes of the
    box that bounds ``body_points`` (the base geom's corners or vertices), the face with
    normal :math:`\\pm e_k` spans heights :math:`2 \\sum_{j \\ne k} h_j |d_j|` across it, so the
    flattest face is the one of axis :math:`k = \\operatorname{argmax}_k h_k |d_k|`, on the side of
    :math:`\\operatorname{sign} d_k`; it holds the lowest corner. A flat body tilted sideways
    by more than :math:`\\arctan(h_z / h_y)` therefore touches with the edge of its side
    (``left_side`` or ``right_side``), one pitched nose-down by more than
    :math:`\\arctan(h_z / h_x)` with its front (``head``).

    Parameters
    ----------
    rotation : array_like, shape (3, 3)
        The body's rotation matrix, B to W.
    body_points : array_like, shape (k, 3)
        Points of the base body's collision shape in B (m).

    Returns
    -------
    str
        One of :data:`FIRST_CONTACTS`.
    """
    r = _matrix("rotation", rotation)
    p = _body_points(body_points)
    down = -r[2, :]
    half = (p.max(axis=0) - p.min(axis=0)) / 2.0
    k = int(np.argmax(half * np.abs(down)))
    return _REGIONS[k][int(down[k] > 0.0)]


def first_contact(
    t: np.ndarray,
    position: np.ndarray,
    rotation: np.ndarray,
    *,
    t_from: float,
    body_points: object,
    contact: np.ndarray | None = None,
) -> tuple[float | None, str | None]:
    """The first recorded frame at or after ``t_from`` at which the base body touches the
    ground, and the region it touches with (docs/trials.md).

    The body touches where its contact flag is set, or, without flags, where its lowest point
    (``body_points`` placed by the pose) lies at most :data:`CONTACT_HEIGHT` above Z = 0. The
    region is :func:`contact_region` at that frame.

    Parameters
    ----------
    t : ndarray, shape (n,)
        Frame times (s).
    position : ndarray, shape (n, 3)
        Origin of B in W (m).
    rotation : ndarray, shape (n, 3, 3)
        Rotation matrices, B to W.
    t_from : float
        The first time that counts (s): the trial's t_vertical.
    body_points : array_like, shape (k, 3)
        Points of the base body's collision shape in B (m).
    contact : ndarray of bool, shape (n,), optional
        The base body's ground contact at each frame, if recorded.

    Returns
    -------
    (float or None, str or None)
        The frame's time (s) and one of :data:`FIRST_CONTACTS`; (None, None) if the body does
        not touch the ground from ``t_from`` on.
    """
    p = _body_points(body_points)
    if contact is not None:
        touching = np.asarray(contact, dtype=bool)
    else:
        lowest = position[:, 2] + np.min(rotation[:, 2, :] @ p.T, axis=1)
        touching = lowest <= CONTACT_HEIGHT
    hits = np.nonzero(touching & (t >= t_from))[0]
    if hits.size == 0:
        return None, None
    i = int(hits[0])
    return float(t[i]), contact_region(rotation[i], p)
