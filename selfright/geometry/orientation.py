"""Frames, angle conventions and the conversions between them (docs/conventions.md).

Every model of the package takes its rotations and its angles from this module.

Frames. The body frame B has x anterior (forward), y left and z dorsal (up when the robot is
upright); the world frame W has Z up and the ground is the plane Z = 0. A rotation matrix ``R``
maps B-vectors to W-vectors, so its columns are the body axes in W and its last row is the
world-up direction seen in B, ``n = R^T Z = (x_B . Z, y_B . Z, z_B . Z)``. Quaternions are
scalar first, ``(w, x, y, z)``, as in MuJoCo; scipy's :class:`~scipy.spatial.transform.Rotation`
is scalar last unless told otherwise, so every conversion here names its order.

The angle conventions, all in rad inside the package (the table gives degrees):

* **theta_body (planar)**: the sagittal pitch; it increases as the body pitches nose-down over
  its head (:func:`sagittal_up`, :func:`theta_body_from_sagittal_up`).
* **theta_body (3D)**: the signed pitch in the body's x-z plane, ``atan2(z_B.Z, -x_B.Z)`` in
  (-180, 180] (:func:`theta_body`); it equals the planar one when the motion is planar.
* **elevation**: ``asin(a_W . Z)`` of a body axis a, in [-90, 90] (:func:`axis_elevation`).
* **(pitch, roll)**: the landscape's state, ``R = R_y(p) R_x(r)``, world-up in B
  ``n = (-sin p, cos p sin r, cos p cos r)`` (:func:`pitch_roll_matrix`, :func:`up_direction`).
* **body roll**: the landscape's roll of any orientation, ``atan2(y_B.Z, z_B.Z)`` in
  (-180, 180] (:func:`roll_body`, :func:`roll_from_up`): +-180 upside down, +90 on the right
  side (the left side up), -90 on the left side.
* **falling angle**: from nose-down vertical toward upright, in [0, 90].
* **heading**: the azimuth of x_B projected on the ground, ``atan2(x_B.Y, x_B.X)``.
* **theta_wing**: a wing's opening about its hinge, ``R_y`` (or Rodrigues' rotation about an
  oblique hinge axis, docs/roll.md), then the coupled roll ``R_x``.
* **trial variation**: ``q = q_Z(yaw) q0 q_y(pitch) q_x(roll)`` on the settled pose.

=================  ===========  ==============  ===========  ===================================
convention         upside down  on its head     upright      used by
=================  ===========  ==============  ===========  ===================================
theta_body planar  -90          0               +90          models.planar
theta_body 3D      -90          0               +90          no model yet (trials.analysis
                                                             reports the elevation)
elevation of z_B   -90          0               +90          trials.analysis (its theta_body),
                                                             report.figures
(pitch, roll)      (0, +-180),  (90, any)       (0, 0)       models.landscape, report.figures
                   (+-180, 0)                                (the torus copies)
falling angle      -            0               +90          models.falling
heading            -            -               -            trials.analysis, models.landscape,
                                                             sim.rollout
body roll          +-180        any             0            trials.analysis
                                                             (roll_body_final)
theta_wing         -            -               -            geometry.shape (rot_y or
                                                             rodrigues, rot_x)
trial variation    -            -               -            sim.rollout (MuJoCo quaternions)
=================  ===========  ==============  ===========  ===================================

The elevation of z_B reads -80 deg both for a start tilted 10 deg nose-down from upside down
and for one tilted 10 deg nose-up; the 3D theta_body tells them apart (-80 and -100). The
landscape's pitch-roll torus covers the sphere of up directions twice: ``(p, r)`` and
``(180 - p, r + 180)`` are the same state (:func:`pitch_roll_copy`). The falling angle is
theta_body itself on [0, 90] deg (:func:`falling_angle_from_theta_body`).

Arithmetic. Moving a formula changes its last bits if the order of the operations changes, so
each function keeps the exact arithmetic of the code it replaced: the body-axis rotations use
``math`` on scalars, the quaternion products and the quaternion-to-matrix conversion are MuJoCo's
own C functions (so that a pose built here equals the simulator's bit for bit; MuJoCo is imported
on first use), and scipy does the batched trial analysis.
"""

from __future__ import annotations

import math
from collections.abc import Callable
from typing import TYPE_CHECKING, Any, overload

import numpy as np
from numpy.typing import ArrayLike

from selfright.errors import InputError, check_finite_array

if TYPE_CHECKING:
    from scipy.spatial.transform import Rotation

__all__ = [
    "UPSIDE_DOWN",
    "axis_angle_quat",
    "axis_elevation",
    "falling_angle_from_theta_body",
    "heading",
    "matrix_to_quat",
    "pitch_roll_copy",
    "pitch_roll_from_theta_body",
    "pitch_roll_matrix",
    "quat_from_rotation",
    "quat_multiply",
    "quat_to_matrix",
    "quat_wxyz_to_xyzw",
    "quat_xyzw_to_wxyz",
    "rodrigues",
    "roll_body",
    "roll_from_up",
    "rot_x",
    "rot_y",
    "rot_z",
    "rotation_from_quat",
    "sagittal_up",
    "theta_body",
    "theta_body_from_falling_angle",
    "theta_body_from_pitch_roll",
    "theta_body_from_sagittal_up",
    "theta_body_from_up",
    "up_direction",
    "wrap_angle",
]

UPSIDE_DOWN = np.diag([1.0, -1.0, -1.0])
"""The body upside down with heading 0: the rotation by exactly pi about x, shape (3, 3)."""
UPSIDE_DOWN.setflags(write=False)

HALF_PI = math.pi / 2.0


# ---------------------------------------------------------------------------------------------
# Rotation matrices


def _axis_matrix(angle: ArrayLike, rows: Callable[[Any, Any], list[list[Any]]]) -> np.ndarray:
    """The matrix ``rows(cos a, sin a)``: by ``math`` for a scalar angle, else by numpy."""
    if np.ndim(angle) == 0:
        a = float(np.asarray(angle))
        return np.array(rows(math.cos(a), math.sin(a)), dtype=float)
    arr = np.asarray(angle, dtype=float)
    entries = rows(np.cos(arr), np.sin(arr))
    full = [[np.broadcast_to(e, arr.shape) for e in row] for row in entries]
    return np.stack([np.stack(row, axis=-1) for row in full], axis=-2)


def rot_x(angle: ArrayLike) -> np.ndarray:
    """Rotation by ``angle`` (rad) about the x axis (roll): (3, 3), or angle's shape + (3, 3).

    .. math:: R_x(a) = \\begin{pmatrix} 1 & 0 & 0 \\\\ 0 & \\cos a & -\\sin a \\\\
              0 & \\sin a & \\cos a \\end{pmatrix}

    Parameters
    ----------
    angle : float or array_like, shape (...)
        Rotation angle (rad); a scalar uses ``math`` (exact arithmetic), an array numpy.
    """
    return _axis_matrix(angle, lambda c, s: [[1.0, 0.0, 0.0], [0.0, c, -s], [0.0, s, c]])


def rot_y(angle: ArrayLike) -> np.ndarray:
    """Rotation by ``angle`` (rad) about the y axis (pitch): (3, 3), or angle's shape + (3, 3).

    A positive angle turns x toward -z: the nose goes down and a wing's rear end goes up.

    .. math:: R_y(a) = \\begin{pmatrix} \\cos a & 0 & \\sin a \\\\ 0 & 1 & 0 \\\\
              -\\sin a & 0 & \\cos a \\end{pmatrix}

    Parameters
    ----------
    angle : float or array_like, shape (...)
        Rotation angle (rad), as for :func:`rot_x`.
    """
    return _axis_matrix(angle, lambda c, s: [[c, 0.0, s], [0.0, 1.0, 0.0], [-s, 0.0, c]])


def rot_z(angle: ArrayLike) -> np.ndarray:
    """Rotation by ``angle`` (rad) about the z axis (yaw): (3, 3), or angle's shape + (3, 3).

    .. math:: R_z(a) = \\begin{pmatrix} \\cos a & -\\sin a & 0 \\\\ \\sin a & \\cos a & 0 \\\\
              0 & 0 & 1 \\end{pmatrix}

    Parameters
    ----------
    angle : float or array_like, shape (...)
        Rotation angle (rad), as for :func:`rot_x`.
    """
    return _axis_matrix(angle, lambda c, s: [[c, -s, 0.0], [s, c, 0.0], [0.0, 0.0, 1.0]])


def rodrigues(axis: np.ndarray, sin_angle: ArrayLike, cos_angle: ArrayLike) -> np.ndarray:
    """Rotations about unit axes, from the sine and cosine of their angles (Rodrigues' formula).

    .. math:: R = I + \\sin t\\, K + (1 - \\cos t)\\, K^2, \\qquad K v = k \\times v

    Parameters
    ----------
    axis : array_like, shape (3,) or (n, 3)
        Unit rotation axes k.
    sin_angle, cos_angle : array_like, shape (n,)
        sin t and cos t of each rotation angle t.

    Returns
    -------
    ndarray, shape (n, 3, 3)
    """
    k = np.asarray(axis, dtype=float)
    K = np.zeros(k.shape[:-1] + (3, 3))
    K[..., 0, 1], K[..., 0, 2], K[..., 1, 2] = -k[..., 2], k[..., 1], -k[..., 0]
    K[..., 1, 0], K[..., 2, 0], K[..., 2, 1] = k[..., 2], -k[..., 1], k[..., 0]
    s = np.asarray(sin_angle, dtype=float)[..., None, None]
    c = np.asarray(cos_angle, dtype=float)[..., None, None]
    return np.eye(3) + s * K + (1.0 - c) * (K @ K)


# ---------------------------------------------------------------------------------------------
# The landscape's pitch and roll


def pitch_roll_matrix(pitch: float, roll: float) -> np.ndarray:
    """The body orientation of landscape state (``pitch``, ``roll``) (rad), shape (3, 3).

    Pitch about the body's y axis, then roll about its x axis: ``R = R_y(p) R_x(r)``. Its last
    row is :func:`up_direction`; yaw does not change the landscape and is 0 here.

    Parameters
    ----------
    pitch, roll : float
        The landscape state (rad); upright is (0, 0), upside down (0, +-pi).
    """
    return rot_y(pitch) @ rot_x(roll)


def up_direction(pitch: ArrayLike, roll: ArrayLike) -> np.ndarray:
    """World-up direction in the body frame, ``n = (-sin p, cos p sin r, cos p cos r)``.

    The last row of :func:`pitch_roll_matrix`: upright (0, 0) gives +z, upside down (0, +-180
    deg) gives -z.

    Parameters
    ----------
    pitch, roll : float or array_like
        Landscape states (rad), broadcast together; the result has their shape + (3,).
    """
    p, r = np.broadcast_arrays(np.asarray(pitch, dtype=float), np.asarray(roll, dtype=float))
    cp = np.cos(p)
    return np.stack([-np.sin(p), cp * np.sin(r), cp * np.cos(r)], axis=-1)


@overload
def wrap_angle(angle: float, half_turn: float = ...) -> float: ...
@overload
def wrap_angle(angle: np.ndarray, half_turn: float = ...) -> np.ndarray: ...
def wrap_angle(angle: Any, half_turn: float = math.pi) -> Any:
    """``angle`` wrapped to [-half_turn, half_turn): ``(a + h) % 2h - h``.

    Python floats stay Python floats, arrays stay arrays.

    Parameters
    ----------
    angle : float or ndarray
        Angles, in the unit of ``half_turn``.
    half_turn : float
        Half a turn in that unit: pi for radians, 180 for the figures' degree axes.
    """
    return (angle + half_turn) % (2.0 * half_turn) - half_turn


@overload
def pitch_roll_copy(pitch: float, roll: float, half_turn: float = ...) -> tuple[float, float]: ...
@overload
def pitch_roll_copy(
    pitch: np.ndarray, roll: np.ndarray, half_turn: float = ...
) -> tuple[np.ndarray, np.ndarray]: ...
def pitch_roll_copy(pitch: Any, roll: Any, half_turn: float = math.pi) -> tuple[Any, Any]:
    """The other copy of a landscape state on the pitch-roll torus: ``(180 - p, r + 180)``.

    Both copies are the same orientation (the same :func:`up_direction`); the result is wrapped
    to [-180, 180) deg.

    Parameters
    ----------
    pitch, roll : float or ndarray
        Landscape states, in the unit of ``half_turn``, of the same shape.
    half_turn : float
        Half a turn: pi for radians, 180 for degrees.
    """
    return (
        wrap_angle(half_turn - pitch, half_turn),
        wrap_angle(roll + half_turn, half_turn),
    )


# ---------------------------------------------------------------------------------------------
# Angles of a body orientation


def theta_body_from_up(up: ArrayLike) -> np.ndarray:
    """Signed body pitch theta_body (rad) from the world-up direction in B, shape (..., 3).

    .. math:: \\theta_{body} = \\operatorname{atan2}(n_z, -n_x) \\in (-\\pi, \\pi]

    -pi/2 upside down, 0 nose-down vertical, +pi/2 upright. Ill-defined when the body lies on
    its side (n_x = n_z = 0). Returns shape (...).

    Parameters
    ----------
    up : array_like, shape (..., 3)
        World-up directions n in B (-), need not be unit vectors.
    """
    n = np.asarray(up, dtype=float)
    theta = np.arctan2(n[..., 2], -n[..., 0])
    return np.where(theta == -math.pi, math.pi, theta)  # atan2(-0.0, -1) is -pi


def roll_from_up(up: ArrayLike) -> np.ndarray:
    """Body roll (rad) from the world-up direction in B, shape (..., 3): the landscape's roll.

    .. math:: r = \\operatorname{atan2}(n_y, n_z) \\in (-\\pi, \\pi]

    For the landscape's states, ``n = (-sin p, cos p sin r, cos p cos r)`` with
    ``|p| <= pi/2``, it returns r (:func:`up_direction`). 0 upright, pi upside down (-0.0
    there gives pi too), +pi/2 on the right side (world up along +y_B, the left side up),
    -pi/2 on the left side. Ill-defined on the head or the tail (n_y = n_z = 0). Returns shape
    (...).

    Parameters
    ----------
    up : array_like, shape (..., 3)
        World-up directions n in B (-), need not be unit vectors.
    """
    n = np.asarray(up, dtype=float)
    roll = np.arctan2(n[..., 1], n[..., 2])
    return np.where(roll == -math.pi, math.pi, roll)  # atan2(-0.0, -1) is -pi


def roll_body(matrix: ArrayLike) -> np.ndarray:
    """Body roll atan2(y_B . Z, z_B . Z) (rad) of rotations (..., 3, 3), B to W.

    :func:`roll_from_up` of the matrices' last rows: the landscape's roll of any orientation
    (docs/conventions.md). Returns shape (...).

    Parameters
    ----------
    matrix : array_like, shape (..., 3, 3)
        Rotation matrices, B to W.
    """
    return roll_from_up(np.asarray(matrix, dtype=float)[..., 2, :])


def theta_body(matrix: ArrayLike) -> np.ndarray:
    """Signed body pitch theta_body = atan2(z_B . Z, -x_B . Z) (rad) of rotations (..., 3, 3).

    Unlike the elevation :func:`axis_elevation` of z_B, it tells a start tilted 10 deg
    nose-down from upside down (-80 deg) from one tilted 10 deg nose-up (-100 deg). It equals
    the planar theta_body when the motion is planar. Returns shape (...).

    Parameters
    ----------
    matrix : array_like, shape (..., 3, 3)
        Rotation matrices, B to W.
    """
    return theta_body_from_up(np.asarray(matrix, dtype=float)[..., 2, :])


def axis_elevation(matrix: ArrayLike, axis: int) -> np.ndarray:
    """Elevation (rad) of body axis ``axis`` (0 x, 1 y, 2 z) above the ground plane.

    ``asin(a_W . Z)``, computed as ``atan2(a_Z, hypot(a_X, a_Y))``, which equals it for a unit
    axis but stays accurate near +-90 deg, where ``asin`` loses half the digits. For z_B it is
    the trial analysis's theta_body (-pi/2 upside down, 0 vertical, +pi/2 upright), which cannot
    tell a nose-down tilt from a nose-up one (see :func:`theta_body`).

    Parameters
    ----------
    matrix : array_like, shape (n, 3, 3)
        Rotations, B to W.
    axis : int
        The body axis: 0 x, 1 y, 2 z.

    Returns
    -------
    ndarray, shape (n,)
    """
    a = np.asarray(matrix, dtype=float)[..., :, axis]
    return np.arctan2(a[..., 2], np.hypot(a[..., 0], a[..., 1]))


def heading(matrix: ArrayLike, undefined_below: float = 1e-9) -> float | np.ndarray:
    """Heading (rad): azimuth of the body x axis projected onto the ground.

    .. math:: \\psi = \\operatorname{atan2}(x_B \\cdot Y,\\; x_B \\cdot X) \\in (-\\pi, \\pi]

    Parameters
    ----------
    matrix : array_like, shape (3, 3) or (n, 3, 3)
        Rotations, B to W.
    undefined_below : float
        NaN where the ground projection of x_B is shorter than this (x_B vertical, where no
        heading exists); 0 never gives NaN.

    Returns
    -------
    float or ndarray, shape (n,)
        A Python float (by ``math.atan2``) for one (3, 3) matrix, else an array.
    """
    m = np.asarray(matrix, dtype=float)
    if m.ndim == 2:
        x, y = float(m[0, 0]), float(m[1, 0])
        return math.nan if math.hypot(x, y) < undefined_below else math.atan2(y, x)
    xs, ys = m[..., 0, 0], m[..., 1, 0]
    h = np.arctan2(ys, xs)
    return np.where(np.hypot(xs, ys) < undefined_below, np.nan, h)


# ---------------------------------------------------------------------------------------------
# Sagittal conventions


def sagittal_up(theta_body: ArrayLike) -> np.ndarray:
    """World-up direction in body (x, z) coordinates at planar pitch ``theta_body`` (rad).

    .. math:: u(\\theta) = (-\\cos\\theta, \\sin\\theta)

    The x and z components of :func:`up_direction` for a sagittal pose. Returns
    ``theta_body``'s shape + (2,).

    Parameters
    ----------
    theta_body : float or array_like
        Planar pitch (rad): -pi/2 upside down, 0 nose-down vertical, +pi/2 upright.
    """
    th = np.asarray(theta_body, dtype=float)
    return np.stack([-np.cos(th), np.sin(th)], axis=-1)


def theta_body_from_sagittal_up(up_x: ArrayLike, up_z: ArrayLike) -> np.ndarray:
    """Planar theta_body (rad) at which the world-up direction is (``up_x``, ``up_z``) in B.

    The inverse of :func:`sagittal_up`, ``atan2(u_z, -u_x)``; the vector need not be a unit
    one.

    Parameters
    ----------
    up_x, up_z : float or array_like
        x and z components of world up in B (-), broadcast together.
    """
    return np.arctan2(up_z, -np.asarray(up_x, dtype=float))


def theta_body_from_pitch_roll(pitch: ArrayLike, roll: ArrayLike) -> np.ndarray:
    """theta_body (rad) of the landscape state (``pitch``, ``roll``) (rad, broadcast together).

    For the sagittal states it is the planar angle: ``pi/2 - p`` at roll 0 and ``p - pi/2`` at
    roll +-pi (so upside down (0, +-pi) gives -pi/2). Elsewhere it is the signed pitch of
    :func:`theta_body`.

    Parameters
    ----------
    pitch, roll : float or array_like
        Landscape states (rad), broadcast together.
    """
    return theta_body_from_up(up_direction(pitch, roll))


def pitch_roll_from_theta_body(theta_body: ArrayLike) -> tuple[np.ndarray, np.ndarray]:
    """The landscape state (pitch, roll) (rad) of the sagittal pose ``theta_body`` (rad).

    On the landscape's half grid, pitch in [-pi/2, pi/2]: ``(pi/2 - theta, 0)`` for
    theta >= 0 and ``(theta + pi/2, -pi)`` for theta < 0, so upside down (-pi/2) is (0, -pi),
    the start of the landscape's barrier search. Shapes follow ``theta_body``.

    Parameters
    ----------
    theta_body : float or array_like
        Planar pitch (rad), finite, in (-pi, pi].
    """
    th = check_finite_array("theta_body", theta_body, "rad")
    if np.any(th <= -math.pi) or np.any(th > math.pi):
        raise InputError("theta_body must lie in (-pi, pi] rad")
    nose_up = th >= 0.0
    pitch = np.where(nose_up, HALF_PI - th, th + HALF_PI)
    roll = np.where(nose_up, 0.0, -math.pi)
    return pitch, roll


def falling_angle_from_theta_body(theta_body: ArrayLike) -> np.ndarray:
    """The falling model's angle from vertical (rad) at planar pitch ``theta_body`` (rad).

    The falling model measures its angle from nose-down vertical (0) toward upright (pi/2),
    the same way as theta_body, so the two are equal on the model's range [0, pi/2]; this
    checks the range and returns the values unchanged.

    Parameters
    ----------
    theta_body : float or array_like
        Planar pitch (rad), in [0, pi/2].
    """
    th = check_finite_array("theta_body", theta_body, "rad")
    if np.any(th < 0.0) or np.any(th > HALF_PI):
        raise InputError("theta_body must lie in [0, pi/2] rad for the falling model")
    return th


def theta_body_from_falling_angle(angle: ArrayLike) -> np.ndarray:
    """Planar theta_body (rad) of the falling model's angle from vertical (rad, [0, pi/2]).

    The inverse of :func:`falling_angle_from_theta_body` (both are the identity on the range).

    Parameters
    ----------
    angle : float or array_like
        Falling angle (rad), from nose-down vertical (0) toward upright, in [0, pi/2].
    """
    th = check_finite_array("angle", angle, "rad")
    if np.any(th < 0.0) or np.any(th > HALF_PI):
        raise InputError("angle must lie in [0, pi/2] rad (from vertical toward upright)")
    return th


# ---------------------------------------------------------------------------------------------
# Quaternions: MuJoCo's (w, x, y, z), scipy's (x, y, z, w)


def _quat_array(name: str, quat: ArrayLike) -> np.ndarray:
    q = np.ascontiguousarray(quat, dtype=float)
    if q.ndim == 0 or q.shape[-1] != 4:
        raise InputError(f"{name} must have shape (..., 4) (w, x, y, z), got {q.shape}")
    return q


def quat_to_matrix(quat: ArrayLike) -> np.ndarray:
    """Rotation matrices of unit quaternions ``(w, x, y, z)`` by MuJoCo's ``mju_quat2Mat``.

    MuJoCo's own arithmetic, so that the result equals the simulator's ``xmat`` bit for bit.
    The quaternions are taken as unit ones (not normalised).

    Parameters
    ----------
    quat : array_like, shape (..., 4)
        Unit quaternions ``(w, x, y, z)``.

    Returns
    -------
    ndarray, shape (..., 3, 3)
    """
    import mujoco

    q = _quat_array("quat", quat)
    flat = q.reshape(-1, 4)
    out = np.empty((flat.shape[0], 9))
    for qi, oi in zip(flat, out, strict=True):
        mujoco.mju_quat2Mat(oi, qi)
    return out.reshape(q.shape[:-1] + (3, 3))


def quat_multiply(a: ArrayLike, b: ArrayLike) -> np.ndarray:
    """Quaternion products ``a b`` (``(w, x, y, z)``) by MuJoCo's ``mju_mulQuat``.

    ``a b`` rotates by b first, then by a.

    Parameters
    ----------
    a, b : array_like, shape (..., 4)
        Quaternions ``(w, x, y, z)``, broadcast together.
    """
    import mujoco

    qa, qb = np.broadcast_arrays(_quat_array("a", a), _quat_array("b", b))
    fa, fb = np.ascontiguousarray(qa.reshape(-1, 4)), np.ascontiguousarray(qb.reshape(-1, 4))
    out = np.empty(fa.shape)
    for x, y, o in zip(fa, fb, out, strict=True):
        mujoco.mju_mulQuat(o, x, y)
    return out.reshape(qa.shape)


def axis_angle_quat(axis: ArrayLike, angle: ArrayLike) -> np.ndarray:
    """Unit quaternions ``(w, x, y, z)`` of rotations by ``angle`` (rad) about unit ``axis``.

    MuJoCo's ``mju_axisAngle2Quat``: ``(cos(t/2), sin(t/2) k)``, exactly (1, 0, 0, 0) at t = 0.

    Parameters
    ----------
    axis : array_like, shape (3,)
        Unit rotation axis k (not normalised here).
    angle : float or array_like, shape (...)
        Rotation angles t (rad).

    Returns
    -------
    ndarray, shape (4,) for a scalar angle, else angle's shape + (4,)
    """
    import mujoco

    k = np.ascontiguousarray(axis, dtype=float)
    if k.shape != (3,):
        raise InputError(f"axis must have 3 components (x, y, z), got shape {k.shape}")
    t = np.asarray(angle, dtype=float)
    out = np.empty((t.size, 4))
    for ti, o in zip(t.reshape(-1), out, strict=True):
        mujoco.mju_axisAngle2Quat(o, k, float(ti))
    return out.reshape(t.shape + (4,))


def quat_wxyz_to_xyzw(quat: ArrayLike) -> np.ndarray:
    """MuJoCo's scalar-first quaternions ``(w, x, y, z)`` in scalar-last order, (..., 4).

    Parameters
    ----------
    quat : array_like, shape (..., 4)
        Quaternions ``(w, x, y, z)``.
    """
    q = _quat_array("quat", quat)
    return np.concatenate([q[..., 1:], q[..., :1]], axis=-1)


def quat_xyzw_to_wxyz(quat: ArrayLike) -> np.ndarray:
    """Scalar-last quaternions ``(x, y, z, w)`` in MuJoCo's scalar-first order, (..., 4).

    Parameters
    ----------
    quat : array_like, shape (..., 4)
        Quaternions ``(x, y, z, w)``.
    """
    q = _quat_array("quat", quat)
    return np.concatenate([q[..., 3:], q[..., :3]], axis=-1)


def _rotation_class() -> type[Rotation]:
    """scipy's rotation class, imported on first use so that the command line starts fast."""
    from scipy.spatial.transform import Rotation

    return Rotation


def rotation_from_quat(quat: ArrayLike) -> Rotation:
    """scipy :class:`~scipy.spatial.transform.Rotation` of quaternions ``(w, x, y, z)``.

    Parameters
    ----------
    quat : array_like, shape (4,) or (n, 4)
        Quaternions ``(w, x, y, z)``, one rotation or n; scipy normalises them.
    """
    return _rotation_class().from_quat(quat, scalar_first=True)


def quat_from_rotation(rotation: Rotation) -> np.ndarray:
    """The quaternions ``(w, x, y, z)`` of a scipy rotation, shape (4,) or (n, 4).

    Parameters
    ----------
    rotation : scipy.spatial.transform.Rotation
        One rotation or a stack of n.
    """
    return rotation.as_quat(scalar_first=True)


def matrix_to_quat(matrix: ArrayLike) -> np.ndarray:
    """Unit quaternions ``(w, x, y, z)`` of rotation matrices (..., 3, 3), by scipy.

    The sign of each quaternion is scipy's choice; ``q`` and ``-q`` are the same rotation.
    Returns shape (..., 4).

    Parameters
    ----------
    matrix : array_like, shape (..., 3, 3)
        Rotation matrices.
    """
    m = np.asarray(matrix, dtype=float)
    if m.ndim < 2 or m.shape[-2:] != (3, 3):
        raise InputError(f"matrix must have shape (..., 3, 3), got {m.shape}")
    flat = m.reshape(-1, 3, 3)
    q = quat_from_rotation(_rotation_class().from_matrix(flat))
    return q.reshape(m.shape[:-2] + (4,))
