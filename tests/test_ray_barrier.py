"""Ray barriers in the research group's convention (selfright.models.ray_barrier)."""

from __future__ import annotations

import dataclasses
import math

import numpy as np
import pytest

from selfright.models.landscape import DEG, ellipsoid_shape, energy_landscape
from selfright.models.ray_barrier import lab_ray_barrier, lab_roll

# Semi-axes (m): a > b > c, so the cheapest way over is rolling, b - c (docs/landscape.md).
A, B, C = 0.09, 0.065, 0.03


def test_upside_down_is_the_middle_of_the_lab_square() -> None:
    assert float(lab_roll(-math.pi)) == pytest.approx(0.0)
    assert float(lab_roll(0.0)) == pytest.approx(-math.pi)


def test_lab_rays_of_an_ellipsoid_give_the_rolling_barrier() -> None:
    ls = energy_landscape(ellipsoid_shape(A, B, C), resolution=1.0 * DEG)
    lab = lab_ray_barrier(ls)
    np.testing.assert_allclose(lab.origin, [0.0, 0.0], atol=1e-12)
    assert lab.stopped.all()
    assert lab.barrier == pytest.approx(B - C, rel=2e-3)
    assert lab.barrier == pytest.approx(ls.barrier, rel=2e-3)


def test_a_small_bump_near_the_start_stops_a_ray_unless_below_the_threshold() -> None:
    """A ring of bumps 0.5 mm high 3 deg from the start, crossed by every ray: with no threshold
    each ray stops there and the lab barrier is below 1 mm; above their prominence they are
    ignored and the barrier is the ellipsoid's again (the exact minimax barrier is never fooled
    by a bump inside the start basin)."""
    ls = energy_landscape(ellipsoid_shape(A, B, C), resolution=1.0 * DEG)
    n = len(ls.pitch)
    i0, j0 = n // 2, 0  # (0, -180) on the torus
    z = np.array(ls.z_com)
    bump = 5e-4
    for di in range(-3, 4):
        for dj in range(-3, 4):
            if max(abs(di), abs(dj)) == 3:
                z[(i0 + di) % n, (j0 + dj) % n] += bump
    bumped = dataclasses.replace(ls, z_com=z)
    stopped_early = lab_ray_barrier(bumped, prominence=0.0)
    assert stopped_early.barrier < 1e-3
    ignored = lab_ray_barrier(bumped, prominence=1e-3)
    assert ignored.barrier == pytest.approx(B - C, rel=2e-3)
