"""A robot designer's study: does a lighter wing help the study's robot right itself?

The calibrated robot (robot-83g) against a variant with 12.5 g of wings instead of 20 g, through
the planar analysis (theta_req), the 3D landscape (the barrier with both wings at 45 deg) and a
few simulated trials at 50 deg and 125 deg/s (docs/tutorials/designer.md does the same from the
command line).

Run: python examples/designer_study.py
"""

from __future__ import annotations

import math

from selfright import Morphology, presets
from selfright.models import landscape, planar
from selfright.sim.rollout import run_trials
from selfright.sim.trial import TrialSpec

DEG = math.pi / 180.0


def study(name: str, m: Morphology, trials: int = 3) -> dict[str, float]:
    """theta_req (deg), the landscape barrier at 45 deg (mm) and the simulated P_right."""
    statics = planar.analyse(m, step=1.0 * DEG)
    shape = landscape.robot_shape(m, 45.0 * DEG, 45.0 * DEG)
    barrier = landscape.energy_landscape(shape, resolution=2.0 * DEG).barrier
    variation = presets.variation("robot-83g")  # the robot's own trial-to-trial variation
    theta, omega = 50.0 * DEG, 125.0 * DEG
    specs = [TrialSpec(theta, theta, omega, omega, seed, variation) for seed in range(trials)]
    results = run_trials(m, specs, n_threads=2)
    p_right = sum(r.metrics.p_right or 0.0 for r in results) / trials
    row = {
        # theta_req is None where the robot never rights in the plane, even at 180 deg
        "theta_req_deg": math.inf if statics.theta_req is None else statics.theta_req / DEG,
        "barrier_mm": barrier * 1e3,
        "p_right": p_right,
    }
    print(f"{name:<14}" + "".join(f"{value:>16.3g}" for value in row.values()))
    return row


def main() -> None:
    robot = presets.get("robot-83g")
    lighter = robot.replace(name="lighter-wings", mu=0.0125 / robot.m_total)
    print(f"{'':<14}{'theta_req (deg)':>16}{'barrier (mm)':>16}{'P_right':>16}")
    base = study("robot-83g", robot)
    variant = study("lighter wings", lighter)
    # Lighter wings lift the CoM less as they open: a lower quasi-static requirement.
    assert variant["theta_req_deg"] < base["theta_req_deg"]


if __name__ == "__main__":
    main()
