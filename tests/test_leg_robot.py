"""The leg-assisted winged robot (docs/leg-robot.md): its assembly, barriers and tables."""

from __future__ import annotations

import math
from pathlib import Path

import numpy as np
import pytest

from selfright.experiments.leg_robot import (
    ProtocolTrial,
    landscape_barriers,
    p_right_table,
)
from selfright.geometry.assembly import load_assembly, mass_properties
from selfright.geometry.morphology import G
from selfright.units import DEG

ROBOT = (
    Path(__file__).resolve().parents[1] / "examples" / "assemblies" / "leg-robot" / "leg-robot.toml"
)


def test_the_robot_has_the_published_masses_and_size() -> None:
    asm = load_assembly(ROBOT)
    assert asm.mass == pytest.approx(0.260, abs=1e-9)  # Table 1
    points = np.vstack([p.vertices for p in asm.parts])
    extent = points.max(axis=0) - points.min(axis=0)
    assert extent[0] == pytest.approx(0.260, abs=2e-3) and extent[1] == pytest.approx(
        0.220, abs=2e-3
    )


def test_closed_barriers_match_the_ellipsoid_closed_form() -> None:
    """Closed: pitching onto the head tip (x = a) and rolling onto the rim (y = b) from the dome
    top (z = c) raise the CoM by the distances from it; 3-deg grid, 2 %."""
    asm = load_assembly(ROBOT)
    com = mass_properties(asm, {}).com
    b = landscape_barriers(asm, ("pitch_left", "pitch_right"), [0.0], fixed={"leg": 0.0})
    rest = 0.0215 - com[2]
    mg = asm.mass * G
    assert b.pitch[0] == pytest.approx(mg * (0.130 - com[0] - rest), rel=0.02)
    assert b.roll[0] == pytest.approx(mg * (0.110 - rest), rel=0.02)


def test_wing_opening_lowers_the_roll_barrier_more_than_the_pitch_barrier() -> None:
    asm = load_assembly(ROBOT)
    b = landscape_barriers(asm, ("pitch_left", "pitch_right"), [80 * DEG], fixed={"leg": 0.0})
    assert b.roll[0] < 0.3 * b.pitch[0]


def test_p_right_table_is_the_papers_per_attempt_probability() -> None:
    w, g = 83 * DEG, 30 * DEG
    trials = [
        ProtocolTrial(w, g, 0, 1, 1, "roll", 1.4, None),
        ProtocolTrial(w, g, 1, 4, 4, "pitch", 1.4, None),
        ProtocolTrial(w, g, 2, None, 5, None, 1.4, None),
        ProtocolTrial(w, g, 3, None, 5, None, 1.4, "simulation diverged"),
    ]
    row = p_right_table(trials)[(w, g)]
    assert row["n"] == 3 and row["p_right"] == pytest.approx(2 / 3)
    assert row["p_right_per_attempt"] == pytest.approx((1 + 0.25 + 0) / 3)
    assert (row["n_roll"], row["n_pitch"]) == (1, 1)


def test_figures_draw_the_results() -> None:
    from selfright.experiments.leg_robot import LegBarriers
    from selfright.report import leg_robot_figures as figures

    wing = np.array([0.0, 0.5])
    fig = figures.barrier_figure(LegBarriers(wing, wing + 0.2, wing + 0.1, wing, wing))
    assert len(fig.axes[0].lines) == 3
    table = {
        (w, g): {"p_right_per_attempt": 0.5, "n_roll": 1.0, "n_pitch": 2.0}
        for w in (1.0, 1.2)
        for g in (0.0, 0.5)
    }
    fig = figures.p_right_figure(table)
    assert len(fig.axes[0].lines) == 2
    frames = [np.zeros((8, 8, 3), dtype=np.uint8)] * 2
    assert len(figures.strip_figure(frames, [0.0, math.pi]).axes) == 2
