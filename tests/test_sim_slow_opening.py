"""Slow openings in the simulation against the planar analysis (docs/planar.md, docs/simulation.md),
and the symmetric pattern of the protocol (docs/protocols.md). Model findings are checked against
the exploration findings that docs/calibration.md records, each with its source."""

import math

import pytest

from selfright import presets
from selfright.errors import InputError
from selfright.models import planar
from selfright.sim import rollout as R
from selfright.sim.slow_opening import compare_slow_opening
from selfright.sim.trial import TrialSpec
from selfright.trials.spec import Variation

DEG = math.pi / 180.0
ROBOT = presets.get("robot-83g")


def test_comparison_is_consistent_with_its_trials():
    c = compare_slow_opening(
        ROBOT, omega=60 * DEG, resolution=5 * DEG, theta_min=40 * DEG, hold=1.0
    )
    assert c.theta_planar == planar.analyse(ROBOT).theta_req
    assert list(c.thetas) == sorted(c.thetas) and c.thetas[-1] == ROBOT.theta_wing_max
    outcome = dict(zip(c.thetas, c.outcomes, strict=True))
    if c.theta_sim is not None:
        assert outcome[c.theta_sim] == "success"
        below = [t for t in c.thetas if t < c.theta_sim]
        assert all(outcome[t] != "success" for t in below[-1:])
    with pytest.raises(InputError):
        compare_slow_opening(ROBOT, omega=0.0)


@pytest.mark.slow
def test_slow_opening_with_and_without_roll():
    """docs/protocols.md: without roll the model never rights at <= 75 deg; the planar section (no roll)
    agrees. With roll the simulation rights below the joint limit, at an opening close to the
    wing angle at which the body tips over during a full slow opening."""
    with_roll = compare_slow_opening(ROBOT, resolution=1 * DEG, n_threads=2)
    no_roll = compare_slow_opening(
        ROBOT.replace(roll_per_pitch=0.0), resolution=1 * DEG, n_threads=2
    )
    assert no_roll.theta_sim is None
    assert no_roll.theta_planar is None or no_roll.theta_planar > ROBOT.theta_wing_max
    assert with_roll.theta_sim is not None and with_roll.theta_sim < ROBOT.theta_wing_max
    assert with_roll.theta_vertical is not None
    assert abs(with_roll.theta_vertical - with_roll.theta_sim) < 3 * DEG


@pytest.mark.slow
def test_symmetric_pattern_of_the_protocol():
    """docs/protocols.md observations of the robot, without variation: never rights at <= 40 deg, always at
    >= 60 deg even at 25 deg/s, and the boundary moves to smaller openings as the speed grows."""
    thetas = list(range(40, 76, 5))
    omegas = (25, 125)
    specs = [
        TrialSpec(t * DEG, t * DEG, w * DEG, w * DEG, 0, Variation.none(), t / w + 1.5)
        for w in omegas
        for t in thetas
    ]
    res = R.run_trials(ROBOT, specs, n_threads=2)
    ok = {
        (s.theta_left, s.omega_left): r.metrics.outcome == "success"
        for s, r in zip(specs, res, strict=True)
    }
    for w in omegas:
        assert not ok[(40 * DEG, w * DEG)]
        assert all(ok[(t * DEG, w * DEG)] for t in thetas if t >= 60)
    first = {w: min(t for t in thetas if ok[(t * DEG, w * DEG)]) for w in omegas}
    assert first[125] < first[25]
