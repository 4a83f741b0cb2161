"""Coarse-to-fine refinement of the barrier (selfright.models.landscape_refine)."""

from __future__ import annotations

import numpy as np
import pytest

from selfright.errors import InputError
from selfright.models.landscape import DEG, energy_landscape, point_shape
from selfright.models.landscape_refine import refine_stages, refined_barrier


def _small_shape():
    """An irregular convex body of 20 points with an off-centre CoM (m); its 0.5-deg landscape
    has a shallow basin beside the saddle that a 1-deg grid does not resolve."""
    rng = np.random.default_rng(3)
    pts = rng.normal(size=(14, 3)) * [0.09, 0.06, 0.02]
    ends = [[0.1, 0, 0], [-0.1, 0, 0], [0, 0.07, 0], [0, -0.07, 0], [0, 0, 0.03], [0, 0, -0.025]]
    return point_shape(np.vstack([pts, ends]), np.array([0.01, 0.004, -0.003]))


@pytest.mark.parametrize(("fine", "coarse"), [(0.5, 1.0), (0.5, 3.0), (0.25, 2.0), (0.25, 6.0)])
def test_refined_barrier_matches_a_brute_force_fine_grid(fine: float, coarse: float) -> None:
    shape = _small_shape()
    brute = energy_landscape(shape, resolution=fine * DEG)
    rb = refined_barrier(shape, resolution=fine * DEG, coarse_resolution=coarse * DEG)
    assert rb.converged
    assert rb.barrier == pytest.approx(brute.barrier, abs=1e-12)
    np.testing.assert_allclose(rb.start, brute.start, atol=1e-12)
    assert rb.saddle[2] == pytest.approx(brute.saddle[2], abs=1e-12)
    assert rb.cells < 0.2 * brute.z_com.size / 2  # far fewer cells than the half grid


def test_refined_barrier_converges() -> None:
    """On the 8-neighbour grid the barrier's error is at most about R h (R: the hull's radius
    about the CoM, the landscape's Lipschitz bound); the refined values settle accordingly."""
    shape = _small_shape()
    radius = float(np.linalg.norm(shape.points - shape.com, axis=1).max())
    finest = refined_barrier(shape, resolution=0.01 * DEG, coarse_resolution=1.0 * DEG).barrier
    for h in (0.5, 0.2, 0.1, 0.05):
        b = refined_barrier(shape, resolution=h * DEG, coarse_resolution=1.0 * DEG).barrier
        assert abs(b - finest) <= 2.0 * radius * h * DEG


def test_stage_factors_multiply_to_the_ratio() -> None:
    for ratio in (1, 2, 20, 24, 400, 1000, 23):
        stages = refine_stages(ratio)
        assert int(np.prod(stages)) == ratio
        assert all(f <= 20 for f in stages) or ratio == 23


@pytest.mark.parametrize(
    ("fine", "fragment"),
    [(0.3, "must divide the coarse resolution"), (1e-6, "resolution must be in"), (2.0, "in [")],
)
def test_bad_refinements_are_refused(fine: float, fragment: str) -> None:
    with pytest.raises(InputError) as info:
        refined_barrier(_small_shape(), resolution=fine * DEG, coarse_resolution=1.0 * DEG)
    assert fragment in str(info.value)
