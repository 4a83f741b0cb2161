"""The study's reported P_right pattern on a sweep's grid (docs/calibration.md): each cell's
value from the observations' numbers, and the comparison figure."""

from __future__ import annotations

import math

import matplotlib

matplotlib.use("Agg")

import numpy as np
import pytest

from selfright.experiments.summary import OUTCOME_KEYS, CellSummary, SweepSummary
from selfright.report.study_maps import study_comparison, study_pattern

DEG = math.pi / 180.0


def _summary(keys, a, b, p=0.5):
    cells = tuple(
        CellSummary(
            keys=((keys[0], x * DEG), (keys[1], y * DEG)),
            n_trials=1,
            p_right=p,
            t_right_mean=None,
            t_right_sd=None,
            t_rise_mean=None,
            t_fall_mean=None,
            beta_mean=None,
            outcomes=dict.fromkeys(OUTCOME_KEYS, 0),
        )
        for x in a
        for y in b
    )
    return SweepSummary("sweep", "robot-100g", 1, keys, cells)


def test_the_symmetric_pattern_is_never_at_40_always_at_60_and_speed_dependent_between():
    s = _summary(("theta_wing", "omega_wing"), (40, 45, 55, 60, 70), (25, 125))
    values, labels = study_pattern(s)
    assert values[:, 0].tolist()[0] == 0.0 and values[3, 1] == 1.0 and values[4, 0] == 1.0
    assert np.isnan(values[1:3]).all() and (labels[1:3] == "speed").all()


def test_the_asymmetric_pattern_separates_small_symmetric_small_asymmetric_and_large():
    s = _summary(("theta_left", "theta_right"), (25, 45, 50, 55), (25, 45, 50, 55))
    values, labels = study_pattern(s)
    assert labels[0, 0] == "~0" and labels[1, 1] == "~0" and values[0, 0] == 0.0
    assert labels[0, 1] == "~0.5" and labels[1, 0] == "~0.5" and values[0, 1] == 0.5
    assert labels[3, 3] == ">0.8" and values[3, 3] == pytest.approx(0.9)
    # 50 deg is neither small (<= 45) nor large (> 50): nothing is reported there
    assert labels[2, 2] == "-" and labels[0, 3] == "-" and np.isnan(values[2, :]).all()


def test_the_comparison_figure_has_the_study_panel_and_the_model_panel():
    fig = study_comparison(_summary(("theta_left", "theta_right"), (25, 45, 65), (25, 45, 65)))
    titles = [ax.get_title() for ax in fig.axes]
    assert titles[0].startswith("reported by the study")
    assert any("this model" in t for t in titles)
