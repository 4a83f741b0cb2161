"""The simulated IMU (docs/attempts.md): true values without noise, seeded draws, bias."""

from __future__ import annotations

import math

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from selfright.errors import InputError
from selfright.sim.imu import ImuModel, ImuStream, dorsal_up


def _quats(n: int, seed: int = 0) -> np.ndarray:
    q = np.random.default_rng(seed).standard_normal((n, 4))
    return q / np.linalg.norm(q, axis=1, keepdims=True)


def test_zero_noise_gives_the_true_orientation_and_rates() -> None:
    q = _quats(50)
    w = np.random.default_rng(1).standard_normal((50, 3))
    mq, mw = ImuStream(ImuModel(rate=100.0), seed=3).measure(q, w)
    assert np.array_equal(mq, q) and np.array_equal(mw, w)


def test_noise_is_seeded_and_has_its_standard_deviation() -> None:
    model = ImuModel(rate=100.0, orientation_noise=math.radians(2.0), gyro_noise=0.1)
    q = np.tile([1.0, 0.0, 0.0, 0.0], (4000, 1))
    w = np.zeros((4000, 3))
    a = ImuStream(model, seed=7).measure(q, w)
    b = ImuStream(model, seed=7).measure(q, w)
    assert np.array_equal(a[0], b[0]) and np.array_equal(a[1], b[1])
    assert np.std(a[1], axis=0) == pytest.approx([0.1] * 3, rel=0.05)
    # A small rotation of angle phi about a body axis has |vector part| = sin(phi / 2).
    tilt = 2.0 * np.arcsin(np.abs(a[0][:, 1]))
    assert np.sqrt(np.mean(tilt**2)) == pytest.approx(math.radians(2.0), rel=0.05)


def test_bias_is_constant_within_a_trial_and_drawn_per_trial() -> None:
    model = ImuModel(rate=100.0, gyro_bias=0.05)
    w = np.zeros((10, 3))
    first = ImuStream(model, seed=1).measure(np.tile([1.0, 0, 0, 0], (10, 1)), w)[1]
    other = ImuStream(model, seed=2).measure(np.tile([1.0, 0, 0, 0], (10, 1)), w)[1]
    assert np.all(first == first[0]) and not np.array_equal(first[0], other[0])


@pytest.mark.parametrize(
    ("kwargs", "message"),
    [({"rate": 0.0}, "rate"), ({"rate": -5.0}, "rate"), ({"latency": -0.01}, "latency")],
)
def test_bad_imu_parameters_are_refused(kwargs: dict, message: str) -> None:
    with pytest.raises(InputError, match=message):
        ImuModel(**kwargs)


@settings(max_examples=30, deadline=None)
@given(st.floats(-math.pi, math.pi), st.floats(-math.pi, math.pi))
def test_dorsal_up_is_the_cosine_of_the_tilt(pitch: float, roll: float) -> None:
    from selfright.geometry import orientation

    q = orientation.quat_multiply(
        orientation.axis_angle_quat((0.0, 1.0, 0.0), pitch),
        orientation.axis_angle_quat((1.0, 0.0, 0.0), roll),
    )
    assert float(dorsal_up(q)) == pytest.approx(math.cos(pitch) * math.cos(roll), abs=1e-12)
