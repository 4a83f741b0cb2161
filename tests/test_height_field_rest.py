"""The resting pose on a height field (docs/landscape.md, "On a slope")."""

from __future__ import annotations

import math

import numpy as np
import pytest
from hypothesis import example, given, settings
from hypothesis import strategies as st
from scipy.spatial import ConvexHull

from selfright.errors import InputError
from selfright.geometry.orientation import rot_x, rot_y
from selfright.models.height_field_rest import height_field, resting_pose

GRID = np.linspace(-1.0, 1.0, 201)  # spacing 0.01 m


def _box_points(a: float, b: float, c: float, n: int = 7) -> np.ndarray:
    g = np.linspace(-1.0, 1.0, n)
    pts = []
    for u in g:
        for v in g:
            for s in (-1.0, 1.0):
                pts += [[s * a, u * b, v * c], [u * a, s * b, v * c], [u * a, v * b, s * c]]
    return np.unique(np.array(pts), axis=0)


def _plane(slope: float) -> object:
    x, _ = np.meshgrid(GRID, GRID)
    return height_field(-math.tan(slope) * x, 0.01)


def test_box_on_flat_ground_rests_on_its_bottom_face() -> None:
    pts = _box_points(0.05, 0.04, 0.03)
    pose = resting_pose(pts, np.zeros(3), ground=_plane(0.0), rotation=rot_x(0.3) @ rot_y(0.2))
    assert pose.com[2] == pytest.approx(0.03, abs=1e-9)
    assert len(pose.contacts) >= 4 and pose.pivots >= 1


@settings(max_examples=6, deadline=None)
@given(a=st.floats(0.02, 0.06), c=st.floats(0.02, 0.06))
def test_box_on_a_plane_tips_at_the_closed_form_slope(a: float, c: float) -> None:
    """Below tan(slope) = a / c the box rests on its face, its z axis along the plane's normal;
    above it the box tips off that face (and rests on another or rolls off the grid)."""
    tip = math.atan(a / c)
    pts = _box_points(a, 0.04, c)
    below = tip * 0.97
    pose = resting_pose(pts, np.zeros(3), ground=_plane(below), rotation=rot_y(0.01))
    normal = np.array([math.sin(below), 0.0, math.cos(below)])
    assert pose.rotation[:, 2] @ normal == pytest.approx(1.0, abs=1e-9)
    above = tip * 1.03
    if above < math.radians(75.0):
        normal = np.array([math.sin(above), 0.0, math.cos(above)])
        try:
            pose = resting_pose(pts, np.zeros(3), ground=_plane(above), rotation=rot_y(0.01))
        except InputError:
            return
        assert pose.rotation[:, 2] @ normal < 0.5


@settings(max_examples=8, deadline=None)
@given(seed=st.integers(0, 2**31 - 1), rms=st.floats(0.0005, 0.005))
@example(seed=256, rms=0.0011331187529733933)  # a pivot end resting just inside the tolerance
def test_rest_on_rough_ground_is_a_stable_contact(seed: int, rms: float) -> None:
    """On a random height field the pose found touches without penetrating, the CoM's
    vertical line passes inside the contacts' support polygon, and the CoM fell."""
    rng = np.random.default_rng(seed)
    ground = height_field(rng.normal(0.0, rms, (201, 201)), 0.01)
    pts = _box_points(0.05, 0.04, 0.03)
    start = rot_x(rng.uniform(-0.4, 0.4)) @ rot_y(rng.uniform(-0.4, 0.4))
    pose = resting_pose(pts, np.zeros(3), ground=ground, rotation=start)
    gap = ground.at(pose.points[:, 0], pose.points[:, 1]) - pose.points[:, 2]
    assert gap.max() <= 1e-9
    hull = ConvexHull(pose.contacts[:, :2])
    assert np.all(hull.equations[:, :2] @ pose.com[:2] + hull.equations[:, 2] < 0.0)
    world = pts @ start.T
    first = float((ground.at(world[:, 0], world[:, 1]) - world[:, 2]).max())
    assert pose.com[2] <= first + 1e-12


@pytest.mark.parametrize(
    ("heights", "spacing"),
    [(np.zeros(3), 0.01), (np.zeros((3, 3)), 0.0), (np.full((3, 3), np.nan), 0.01)],
)
def test_bad_height_field(heights: np.ndarray, spacing: float) -> None:
    with pytest.raises(InputError):
        height_field(heights, spacing)
