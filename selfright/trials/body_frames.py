"""Body frames built from a few tracked points, for bodies that bend (docs/tracking.md).

For an animal, a rigid marker set is the wrong model: the body bends and the legs move. Its body
frame B (x anterior, y left, z dorsal; docs/conventions.md) is built instead, frame by frame,
from named points:

* :class:`MidlineFrame`: ``x_B`` points from the posterior point to the anterior one. ``z_B`` is
  the part perpendicular to ``x_B`` of the world vertical (``dorsal="vertical"``: the body is
  taken dorsal side up, so that only its pitch and heading are seen) or of the vector from the
  chord to a mid point marked on the back (``dorsal="mid"``: the back arches above the
  head-to-tail chord, so that roll and an overturned body are seen too). The origin is the mid
  point if one is named, else the middle of the chord.
* :class:`PointsFrame`: any 3 points not on one line. ``x_B`` points from ``origin`` to
  ``anterior``, ``z_B`` along ``(anterior - origin) x (left - origin)``, so that ``left`` lies on
  the +y side; the origin is ``origin``.

In both, ``y_B = z_B x x_B``. A frame with a point missing (NaN), or whose axes are not defined
(the chord vertical, the mid point on the chord, the 3 points on one line, each to within
:data:`DEGENERATE_RTOL`), is not fitted.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from selfright.errors import InputError, check_choice
from selfright.geometry import orientation

FRAME_TYPES = ("midline", "points")
"""The ``type`` values of a marker definition's ``frame`` (docs/tracking.md)."""

DORSAL = ("vertical", "mid")
"""Where a midline frame's dorsal axis comes from."""

DEGENERATE_RTOL = 0.02
"""Smallest length of the unnormalised z axis, as a fraction of its scale (the chord length,
or the vertical's unit length), for a frame to be fitted: the chord more than about 1.1 deg
from vertical, the mid point more than 2% of the chord off it."""


@dataclass(frozen=True)
class MidlineFrame:
    """A body frame from 2 or 3 midline points and the world vertical (module docstring).

    Attributes
    ----------
    anterior, posterior : str
        Names of the front (head) and rear (abdomen tip) points of the midline.
    mid : str or None
        Name of a mid point (the back of the thorax): the origin, and with ``dorsal="mid"``
        the dorsal direction.
    dorsal : {"vertical", "mid"}
        Where ``z_B`` comes from.
    """

    anterior: str
    posterior: str
    mid: str | None = None
    dorsal: str = "vertical"

    def __post_init__(self) -> None:
        check_choice("frame dorsal", self.dorsal, DORSAL)
        if self.dorsal == "mid" and self.mid is None:
            raise InputError('frame dorsal "mid" needs a mid point: give the frame key "mid"')
        used = self.points
        if len(set(used)) != len(used):
            raise InputError(f"frame points must be distinct, got {', '.join(used)}")

    @property
    def points(self) -> tuple[str, ...]:
        """The names of the points the frame is built from."""
        return (self.anterior, self.posterior) + (() if self.mid is None else (self.mid,))


@dataclass(frozen=True)
class PointsFrame:
    """A body frame from any 3 points not on one line (module docstring).

    Attributes
    ----------
    origin : str
        Name of the point at the origin of B.
    anterior : str
        Name of a point on the +x_B axis.
    left : str
        Name of a point on the +y_B side of the x_B axis, in the x-y plane of B.
    """

    origin: str
    anterior: str
    left: str

    def __post_init__(self) -> None:
        used = self.points
        if len(set(used)) != len(used):
            raise InputError(f"frame points must be distinct, got {', '.join(used)}")

    @property
    def points(self) -> tuple[str, ...]:
        """The names of the points the frame is built from."""
        return (self.origin, self.anterior, self.left)


BodyFrame = MidlineFrame | PointsFrame
"""A body frame built from points."""


def _unit(v: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    n = np.linalg.norm(v, axis=-1)
    with np.errstate(invalid="ignore", divide="ignore"):
        return v / n[..., None], n


def frame_poses(
    markers_world: object, names: tuple[str, ...] | list[str], frame: BodyFrame
) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """The body pose of every frame from the frame's points (module docstring).

    Parameters
    ----------
    markers_world : array_like, shape (n_frames, n_markers, 3)
        Tracked points in W (m), NaN where missing.
    names : sequence of str, length n_markers
        Their names; the frame's points must be among them.
    frame : MidlineFrame or PointsFrame
        How B is built.

    Returns
    -------
    quat : ndarray, shape (n_frames, 4)
        B to W, scalar first, sign-continuous from frame to frame; NaN where not fitted.
    position : ndarray, shape (n_frames, 3)
        Origin of B in W (m); NaN where not fitted.
    fitted : ndarray of bool, shape (n_frames,)
    """
    world = np.asarray(markers_world, dtype=float)
    names = list(names)
    missing = [p for p in frame.points if p not in names]
    if missing:
        raise InputError(f"the frame point {missing[0]} is not among the tracked points")
    pts = [world[:, names.index(p)] for p in frame.points]
    if isinstance(frame, MidlineFrame):
        x, chord = _unit(pts[0] - pts[1])
        if frame.dorsal == "mid":
            d, scale = pts[2] - pts[1], chord
        else:
            d, scale = np.broadcast_to([0.0, 0.0, 1.0], x.shape), np.ones(len(x))
        z_raw = d - np.sum(d * x, axis=1)[:, None] * x
        origin = pts[2] if frame.mid is not None else (pts[0] + pts[1]) / 2.0
    else:
        x, _ = _unit(pts[1] - pts[0])
        side = pts[2] - pts[0]
        z_raw = np.cross(x, side)
        scale = np.linalg.norm(side, axis=1)
        origin = pts[0]
    z, length = _unit(z_raw)
    with np.errstate(invalid="ignore"):
        fitted = np.isfinite(length) & (length > DEGENERATE_RTOL * scale)
    matrix = np.stack([x, np.cross(z, x), z], axis=2)  # columns: x_B, y_B, z_B in W
    quat = np.full((len(world), 4), np.nan)
    position = np.full((len(world), 3), np.nan)
    if fitted.any():
        q = orientation.matrix_to_quat(matrix[fitted])
        flip = np.concatenate([[1.0], np.sign(np.sum(q[1:] * q[:-1], axis=1))])
        quat[fitted] = q * np.cumprod(np.where(flip == 0.0, 1.0, flip))[:, None]
        position[fitted] = origin[fitted]
    return quat, position, fitted
