"""The report's leg-robot section: its text, table and figures (docs/reproducing.md)."""

from __future__ import annotations

import numpy as np

from selfright.experiments.leg_robot import LegBarriers
from selfright.report import document
from selfright.report.leg_robot_section import LegRobotFindings, leg_robot_section
from selfright.units import DEG

BARRIERS = LegBarriers(
    wing=np.array([0.0, 90.0]) * DEG,
    pitch=np.array([0.286, 0.252]),
    roll=np.array([0.214, 0.052]),
    barrier=np.array([0.214, 0.05]),
    start_pitch=np.zeros(2),
)


def _cell(p: float, roll: int, pitch: int) -> dict[str, float]:
    return {
        "n": 1.0,
        "p_right_per_attempt": p,
        "p_right": float(roll + pitch > 0),
        "n_roll": float(roll),
        "n_pitch": float(pitch),
        "wing_reached": 1.4,
    }


def test_section_has_the_table_the_modes_and_the_disagreement(tmp_path) -> None:
    table = {
        (72 * DEG, 0.0): _cell(0.0, 0, 0),
        (72 * DEG, 45 * DEG): _cell(0.2, 1, 0),
        (83 * DEG, 0.0): _cell(0.5, 0, 1),
        (83 * DEG, 45 * DEG): _cell(1.0, 0, 1),
    }
    s = leg_robot_section(LegRobotFindings(BARRIERS, table, 1, 0))
    assert "| 83 deg | 0.50 (0 / 1) | 1.00 (0 / 1) |" in s.text
    assert "Of 3 successes, 1 are by roll and 2 by pitch" in s.text
    assert "the model disagrees" in s.text and "286 and 214 mJ" in s.text
    assert s.headlines == ()
    written = document.save_figures(s, tmp_path)
    assert [p.name for p in written] == ["leg_robot_barriers.png", "leg_robot_p_right.png"]


def test_section_says_why_it_is_missing() -> None:
    s = leg_robot_section("no assembly here")
    assert s.text == "Not built: no assembly here." and s.figures == ()


def test_quick_step_simulates_a_two_by_two_grid(tmp_path) -> None:
    from selfright.report.reproduce import STEPS, _leg_robot_step

    names = [name for name, _ in STEPS]
    assert names.index("leg robot") == names.index("asymmetric path") + 1
    s = _leg_robot_step(tmp_path, True)
    assert "| wings \\ leg | 0 deg | 45 deg |" in s.text and "| 72 deg |" in s.text
    assert "health error" in s.text and len(s.figures) == 2
