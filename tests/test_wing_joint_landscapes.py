"""Each wing-joint structure's quasi-static landscape against a slow opening in the simulation
(docs/roll.md): opened slowly (the larger wing at 12.5 deg/s, both wings starting and stopping
together, no variation), the simulated robot comes to rest at a minimum of the landscape of its
final wing angles, for the preset's pitch-then-roll joint and for every candidate structure."""

from __future__ import annotations

import glob
import math

import numpy as np
import pytest

from selfright import presets
from selfright.geometry import orientation
from selfright.models.landscape import energy_landscape, robot_shape, up_direction
from selfright.sim.rollout import run_trials
from selfright.sim.trial import TrialSpec
from selfright.trials.spec import Variation

DEG = math.pi / 180.0
OMEGA = 12.5 * DEG  # rad/s, the larger wing's speed
CELLS = ((25.0, 45.0), (45.0, 45.0), (25.0, 25.0))  # (theta_L, theta_R), deg
STRUCTURES = ["robot-100g", *sorted(glob.glob("examples/morphologies/robot-100g-*.toml"))]
ANGLE_TOLERANCE = 4.0  # deg: the 1-deg grid plus the contacts' soft penetration
HEIGHT_TOLERANCE = 1.5e-3  # m: MuJoCo's soft contacts sink by about a millimetre


def _slow_trials(m):
    specs = []
    for left, right in CELLS:
        big = max(left, right) * DEG
        specs.append(
            TrialSpec(
                left * DEG,
                right * DEG,
                OMEGA * left / max(left, right),
                OMEGA * right / max(left, right),
                seed=0,
                variation=Variation.none(),
                duration=big / OMEGA + 3.0,
            )
        )
    return run_trials(m, specs, n_threads=2)


def test_every_candidate_structure_is_checked():
    names = {s.rsplit("/", 1)[-1] for s in STRUCTURES}
    assert {
        "robot-100g-pitch-then-roll.toml",
        "robot-100g-oblique-axis.toml",
        "robot-100g-front-halves.toml",
        "robot-100g-rim-roll-pivot.toml",
    } <= names


@pytest.mark.parametrize("source", STRUCTURES, ids=lambda s: s.rsplit("/", 1)[-1])
def test_a_slow_opening_comes_to_rest_at_a_minimum_of_its_landscape(source):
    m = presets.get(source) if not source.endswith(".toml") else presets.read(source).morphology
    for (left, right), r in zip(CELLS, _slow_trials(m), strict=True):
        assert r.error is None
        up = orientation.quat_to_matrix(r.series.quat[-1])[2, :]
        pitch, roll = math.asin(float(np.clip(-up[0], -1, 1))), math.atan2(up[1], up[2])
        land = energy_landscape(robot_shape(m, left * DEG, right * DEG), start=(pitch, roll))
        # the landscape's start is the minimum of the basin that the simulation ended in
        rest = up_direction(land.start[0], land.start[1])
        angle = math.degrees(math.acos(float(np.clip(up @ rest, -1.0, 1.0))))
        where = f"{m.name} at ({left:g}, {right:g}) deg: simulated ({pitch / DEG:.0f}, {roll / DEG:.0f})"
        assert angle <= ANGLE_TOLERANCE, f"{where}, nearest minimum {angle:.1f} deg away"
        z_sim = float(r.series.com[-1, 2])
        assert abs(z_sim - land.start[2]) <= HEIGHT_TOLERANCE, f"{where}: CoM {z_sim:.4f} m"
