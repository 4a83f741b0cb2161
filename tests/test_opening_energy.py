"""The kinetic energy at the end of opening against the landscape's barriers (docs/trials.md)."""

from __future__ import annotations

import math

import numpy as np
import pytest

from selfright import presets
from selfright.experiments import opening_energy as oe
from selfright.geometry.morphology import G
from selfright.models import landscape
from selfright.sim import rollout
from selfright.sim.trial import TrialSpec
from selfright.trials.analysis import PoseSeries
from selfright.trials.spec import Variation
from selfright.units import DEG

ROBOT = presets.get("robot-100g")


@pytest.fixture(scope="module")
def trials():
    specs = [
        TrialSpec(25 * DEG, 45 * DEG, 125 * DEG * 25 / 45, 125 * DEG, 0, Variation.none(), 0.8),
        TrialSpec(45 * DEG, 25 * DEG, 125 * DEG, 125 * DEG * 25 / 45, 0, Variation.none(), 0.8),
    ]
    return rollout.run_trials(ROBOT, specs)


def test_kinetic_at_interpolates_the_series() -> None:
    s = PoseSeries(
        t=np.array([0.0, 1.0, 2.0]),
        position=np.zeros((3, 3)),
        quat=np.tile([1.0, 0, 0, 0], (3, 1)),
        t_open_start=0.0,
        t_open_end=1.5,
        kinetic=np.array([0.0, 2.0, 4.0]),
    )
    assert oe.kinetic_at(s, 1.5) == pytest.approx(3.0)
    assert oe.kinetic_at(PoseSeries(s.t, s.position, s.quat, 0.0, 1.5), 1.5) is None


def test_barriers_are_the_landscapes(trials) -> None:
    b = oe.opening_barriers(ROBOT, 25 * DEG, 45 * DEG)
    ls = landscape.energy_landscape(
        landscape.robot_shape(ROBOT, 25 * DEG, 45 * DEG), resolution=oe.RESOLUTION
    )
    assert b.minimax == pytest.approx(ROBOT.m_total * G * ls.barrier)
    assert b.saddle_height == ls.saddle[2]
    assert 0.0 <= b.pitch and 0.0 <= b.roll


def test_path_energies_read_each_trial_at_its_opening_end(trials) -> None:
    got = oe.path_energies(ROBOT, trials)
    for r, p in zip(trials, got, strict=True):
        s = r.series
        assert p.kinetic_open_end == pytest.approx(np.interp(s.t_open_end, s.t, s.kinetic))
        z = np.interp(s.t_open_end, s.t, s.com[:, 2])
        assert p.remaining == pytest.approx(ROBOT.m_total * G * (p.barriers.saddle_height - z))
        assert p.outcome == r.metrics.outcome and p.first_contact == r.metrics.first_contact
        assert p.rise_direction in ("pitch", "roll")
    # the mirrored openings share one landscape's barriers up to the grid
    assert got[0].barriers.minimax == pytest.approx(got[1].barriers.minimax, abs=2e-4)
    rows = oe.cell_rows([*got, got[0]])
    assert [r["n"] for r in rows] == [2, 1]
    assert rows[0]["kinetic"] == pytest.approx(got[0].kinetic_open_end)
    assert math.isfinite(float(rows[0]["peak_com"]))  # type: ignore[arg-type]
