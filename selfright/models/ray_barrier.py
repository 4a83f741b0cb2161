"""Ray barriers in the convention of the study's research group (docs/landscape.md, "Rays").

The group's code works in a CAD frame whose z axis points ventrally, so that upside down is
(pitch, roll) = (0, 0), the middle of the [-180, 180]^2 square; it casts rays from the start
to the square's edge, without wrap-around, and takes as a ray's barrier its first peak whose
prominence exceeds a threshold, or the height at the ray's end if there is none. The lowest
over all rays is the ray barrier. The toolkit's own estimate (``Landscape.ray_barrier``) and its
exact minimax barrier are documented beside it.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np
from scipy.signal import find_peaks

from selfright.errors import check_positive_int, check_range
from selfright.geometry.orientation import wrap_angle
from selfright.models.landscape import Landscape

PROMINENCE_MAX = 1.0
"""Largest prominence threshold (m) of :func:`lab_ray_barrier`."""


@dataclass(frozen=True)
class LabRayBarrier:
    """The ray barrier in the group's convention (docs/landscape.md). Angles rad, lengths m.

    Attributes
    ----------
    barrier : float
        The lowest ray barrier above the start, m.
    angles : ndarray, shape (n_rays,)
        Direction of each ray in the lab (pitch, roll) plane, from the +pitch axis (rad).
    peaks : ndarray, shape (n_rays,)
        Each ray's barrier above the start (m).
    stopped : ndarray of bool, shape (n_rays,)
        True where a prominent peak ended the ray, False where it ran to the square's edge.
    origin : ndarray, shape (2,)
        The start in the lab convention (pitch, roll_lab = roll + 180 deg, wrapped) (rad).
    prominence : float
        The threshold (m).
    """

    barrier: float
    angles: np.ndarray
    peaks: np.ndarray
    stopped: np.ndarray
    origin: np.ndarray
    prominence: float


def lab_roll(roll: np.ndarray | float) -> np.ndarray:
    """Roll in the group's convention (rad): the toolkit's roll shifted by 180 deg, wrapped.

    Parameters
    ----------
    roll : float or ndarray
        The toolkit's roll (rad).
    """
    return np.asarray(wrap_angle(np.asarray(roll, dtype=float) + math.pi))


def lab_ray_barrier(ls: Landscape, n_rays: int = 360, prominence: float = 1e-4) -> LabRayBarrier:
    """Rays from the start to the edge of the lab square, first prominent peak each.

    Each ray is sampled every half grid cell from the start (its lab coordinates) until it
    leaves [-180, 180]^2, reading the nearest cell of ``ls.z_com``. A peak of the height
    profile counts if its topographic prominence (:func:`scipy.signal.find_peaks`) is at least
    ``prominence``; the ray's barrier is the first such peak above the start, else the height
    at the ray's end above the start.

    Parameters
    ----------
    ls : Landscape
        The landscape and its start.
    n_rays : int
        Rays, evenly spread over the directions, in [1, 100000].
    prominence : float
        Least prominence of a peak that stops a ray (m), in [0, :data:`PROMINENCE_MAX`].
    """
    n_rays = check_positive_int("n_rays", n_rays, lo=1, hi=100_000)
    prominence = check_range("prominence", prominence, 0.0, PROMINENCE_MAX, unit="m")
    n = len(ls.pitch)
    res = ls.resolution
    p0, r0, z0 = float(ls.start[0]), float(lab_roll(ls.start[1])), float(ls.start[2])
    angles = 2.0 * math.pi * np.arange(n_rays) / n_rays
    t = 0.5 * res * np.arange(4 * n + 1)
    peaks, stopped = np.empty(n_rays), np.zeros(n_rays, dtype=bool)
    for k, a in enumerate(angles):
        p = p0 + t * math.cos(a)
        r = r0 + t * math.sin(a)
        inside = (np.abs(p) <= math.pi) & (np.abs(r) <= math.pi)
        stop = int(np.argmin(inside)) if not inside.all() else len(t)
        p, r = p[:stop], r[:stop] - math.pi  # back to the toolkit's roll
        i = np.rint((p + math.pi) / res).astype(int) % n
        j = np.rint((r + math.pi) / res).astype(int) % n
        profile = ls.z_com[i, j] - z0
        found, _ = find_peaks(profile, prominence=prominence if prominence > 0 else None)
        if found.size:
            peaks[k], stopped[k] = float(profile[found[0]]), True
        else:
            peaks[k] = float(profile[-1])
    return LabRayBarrier(
        barrier=float(peaks.min()),
        angles=angles,
        peaks=peaks,
        stopped=stopped,
        origin=np.array([p0, r0]),
        prominence=prominence,
    )
