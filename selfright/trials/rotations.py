"""Rotation arithmetic of the trial analysis on plain arrays (docs/trials.md).

The analysis of a trial converts its orientations once, slerps a few poses between samples
and turns relative rotations into rotation vectors. scipy's
:class:`~scipy.spatial.transform.Rotation` does each in compiled kernels that take a few
microseconds, behind some 20 us of dispatch per call (the array API's type promotion), which
a sweep of a thousand trials pays tens of thousands of times. These functions call, for NumPy
arrays, the kernels that the class itself calls, in the same order and with the same
normalisations, so that every number is the class's, bit for bit; with a scipy release that
lacks them they use the class itself (:data:`COMPILED`).

Quaternions here are scipy's: scalar last ``(x, y, z, w)``, normalised, shape (n, 4).
"""

from __future__ import annotations

import numpy as np
from scipy.spatial.transform import Rotation

try:  # the kernels behind Rotation for NumPy input (scipy >= 1.17)
    from scipy.spatial.transform import _rotation_cy as _cy
except ImportError:  # pragma: no cover - another scipy layout
    _cy = None

_KERNELS = ("from_quat", "compose_quat", "inv", "as_rotvec", "from_rotvec", "as_matrix")
COMPILED: bool = _cy is not None and all(hasattr(_cy, k) for k in (*_KERNELS, "from_matrix"))
"""Whether scipy's compiled rotation kernels are called directly (else the class)."""


def unit_quat(quat_wxyz: np.ndarray) -> np.ndarray:
    """The normalised quaternions, scalar last, of ``quat_wxyz`` (n, 4), scalar first: those of
    ``Rotation.from_quat(quat_wxyz, scalar_first=True)``.

    Parameters
    ----------
    quat_wxyz : ndarray, shape (n, 4)
        Orientations ``(w, x, y, z)``, not necessarily normalised.
    """
    q = np.asarray(quat_wxyz, dtype=float)
    if not COMPILED:
        return Rotation.from_quat(q, scalar_first=True).as_quat()
    return np.asarray(_cy.from_quat(q, normalize=True, copy=True, scalar_first=True))


def matrices(quat: np.ndarray) -> np.ndarray:
    """Rotation matrices (n, 3, 3) of unit quaternions ``quat`` (n, 4), scalar last: those of
    ``Rotation.as_matrix``.

    Parameters
    ----------
    quat : ndarray, shape (n, 4)
    """
    if not COMPILED:
        return Rotation(quat, normalize=False).as_matrix()
    return np.asarray(_cy.as_matrix(np.asarray(quat, dtype=float)))


def _normalised(quat: np.ndarray) -> np.ndarray:
    """``Rotation(quat).as_quat()`` of a product of unit quaternions (n, 4)."""
    return np.asarray(_cy.from_quat(np.asarray(quat), normalize=True, copy=False))


def slerp_between(quat: np.ndarray, i: np.ndarray, frac: np.ndarray) -> np.ndarray:
    """The rotations a fraction ``frac`` (k,) of the way from sample ``i`` (k,) to sample
    ``i + 1`` of ``quat`` (n, 4), unit and scalar last, by spherical linear interpolation,
    as quaternions (k, 4):

    .. math:: q_i \\, \\exp\\big(f \\log(q_i^{-1} q_{i+1})\\big)

    the numbers of ``a * Rotation.from_rotvec((a.inv() * b).as_rotvec() * frac[:, None])``
    with ``a`` and ``b`` the rotations of samples ``i`` and ``i + 1``.

    Parameters
    ----------
    quat : ndarray, shape (n, 4)
    i : ndarray of int, shape (k,)
        Sample indices, in [0, n - 2].
    frac : ndarray, shape (k,)
        Fractions, in [0, 1].
    """
    a, b = quat[i], quat[i + 1]
    if not COMPILED:
        ra = Rotation(a, normalize=False)
        rel = ra.inv() * Rotation(b, normalize=False)
        return (ra * Rotation.from_rotvec(rel.as_rotvec() * frac[:, None])).as_quat()
    rel = _normalised(_cy.compose_quat(np.asarray(_cy.inv(a)), b))
    step = np.asarray(_cy.from_rotvec(np.asarray(_cy.as_rotvec(rel)) * frac[:, None]))
    return _normalised(_cy.compose_quat(a, step))


def matrix_rotvecs(matrix: np.ndarray) -> np.ndarray:
    """Rotation vectors (k, 3) (rad) of rotation matrices ``matrix`` (k, 3, 3): those of
    ``Rotation.from_matrix(matrix).as_rotvec()``.

    Parameters
    ----------
    matrix : ndarray, shape (k, 3, 3)
    """
    m = np.asarray(matrix, dtype=float)
    if not COMPILED:
        return Rotation.from_matrix(m).as_rotvec()
    return np.asarray(_cy.as_rotvec(np.asarray(_cy.from_matrix(m, assume_valid=False))))
