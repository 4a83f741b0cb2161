"""A simulated inertial measurement unit: orientation and gyro samples (docs/attempts.md).

The IMU sits on the robot's base link. It samples at a fixed rate; each sample is the base's
true orientation and body-frame angular velocity, each corrupted by

* a constant **bias** drawn once per trial: a small rotation of the orientation (about the
  body axes) and an offset of each gyro axis;
* Gaussian **noise** drawn per sample: a small rotation of the orientation and an offset of
  each gyro axis;

and is delivered to the controller after a **latency**. MuJoCo's own sensors carry delay,
interval and noise but no bias, so the whole model lives here, applied to the states that the
rollout returns. Every draw comes from ``numpy.random.default_rng([seed, IMU_STREAM])``, a
stream of the trial's seed apart from its variation (docs/simulation.md), in a fixed order:
the orientation bias (3), the gyro bias (3), then per sample its orientation noise (3) and gyro
noise (3). Noise and bias of zero give the true values exactly.

Angles in rad, rates in rad/s, times in s, quaternions scalar first ``(w, x, y, z)`` mapping
body vectors to world vectors (docs/conventions.md).
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from selfright.errors import InputError, check_range
from selfright.geometry import orientation

IMU_STREAM = 0x1A0
"""Second entropy word of the IMU's random stream: ``default_rng([seed, IMU_STREAM])``."""
IMU_RATE_DEFAULT = 56.0
"""Default sample rate (Hz): the leg-assisted robot's BNO055 orientation records (docs/leg-robot.md)."""


@dataclass(frozen=True)
class ImuModel:
    """An IMU's rate, latency, noise and bias (docs/attempts.md).

    Attributes
    ----------
    rate : float
        Samples per second (Hz), > 0; the rollout rounds the period to whole time steps.
    latency : float
        Delay from a sample's instant to its delivery (s), >= 0.
    orientation_noise : float
        Standard deviation of the per-sample rotation about each body axis (rad), >= 0.
    gyro_noise : float
        Standard deviation of the per-sample offset of each gyro axis (rad/s), >= 0.
    orientation_bias : float
        Standard deviation of the per-trial constant rotation about each body axis (rad), >= 0.
    gyro_bias : float
        Standard deviation of the per-trial constant offset of each gyro axis (rad/s), >= 0.
    """

    rate: float = IMU_RATE_DEFAULT
    latency: float = 0.0
    orientation_noise: float = 0.0
    gyro_noise: float = 0.0
    orientation_bias: float = 0.0
    gyro_bias: float = 0.0

    def __post_init__(self) -> None:
        if not (isinstance(self.rate, int | float) and math.isfinite(self.rate)) or self.rate <= 0:
            raise InputError(f"imu rate must be > 0 Hz, got {self.rate!r}")
        check_range("imu rate", self.rate, 0.0, 10000.0, lo_open=True, unit="Hz")
        check_range("imu latency", self.latency, 0.0, 10.0, unit="s")
        check_range("imu orientation noise", self.orientation_noise, 0.0, math.pi / 2, unit="rad")
        check_range("imu gyro noise", self.gyro_noise, 0.0, 100.0, unit="rad/s")
        check_range("imu orientation bias", self.orientation_bias, 0.0, math.pi / 2, unit="rad")
        check_range("imu gyro bias", self.gyro_bias, 0.0, 100.0, unit="rad/s")

    @property
    def noiseless(self) -> bool:
        """Whether every noise and bias is zero (the samples are then the true values)."""
        return (
            self.orientation_noise == 0.0
            and self.gyro_noise == 0.0
            and self.orientation_bias == 0.0
            and self.gyro_bias == 0.0
        )


def _small_rotation(v: np.ndarray) -> np.ndarray:
    """The quaternion of the rotation vector ``v`` (rad), shape (..., 4)."""
    angle = np.linalg.norm(v, axis=-1, keepdims=True)
    half = 0.5 * angle
    with np.errstate(invalid="ignore", divide="ignore"):
        axis = np.where(angle > 0, v / np.where(angle > 0, angle, 1.0), 0.0)
    return np.concatenate([np.cos(half), np.sin(half) * axis], axis=-1)


def _quat_product(p: np.ndarray, q: np.ndarray) -> np.ndarray:
    """Hamilton products of quaternions (..., 4), scalar first."""
    w1, x1, y1, z1 = np.moveaxis(p, -1, 0)
    w2, x2, y2, z2 = np.moveaxis(q, -1, 0)
    return np.stack(
        [
            w1 * w2 - x1 * x2 - y1 * y2 - z1 * z2,
            w1 * x2 + x1 * w2 + y1 * z2 - z1 * y2,
            w1 * y2 - x1 * z2 + y1 * w2 + z1 * x2,
            w1 * z2 + x1 * y2 - y1 * x2 + z1 * w2,
        ],
        axis=-1,
    )


class ImuStream:
    """One trial's IMU: draws its bias at creation and its noise sample by sample.

    Parameters
    ----------
    model : ImuModel
    seed : int
        The trial's seed (>= 0).
    """

    def __init__(self, model: ImuModel, seed: int) -> None:
        self.model = model
        self._rng = np.random.default_rng([int(seed), IMU_STREAM])
        bias = self._rng.standard_normal(6)
        self.bias_rotation = model.orientation_bias * bias[:3]  # rad, rotation vector
        self.bias_gyro = model.gyro_bias * bias[3:]  # rad/s

    def measure(self, quat: np.ndarray, gyro: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """The measured samples of true orientations and body rates, in sample order.

        Parameters
        ----------
        quat : ndarray, shape (n, 4)
            True orientations of the base, scalar first.
        gyro : ndarray, shape (n, 3)
            True angular velocity of the base in its own frame (rad/s).

        Returns
        -------
        quat : ndarray, shape (n, 4)
            Measured orientations (unit, scalar first).
        gyro : ndarray, shape (n, 3)
            Measured rates (rad/s).
        """
        quat = np.asarray(quat, dtype=float).reshape(-1, 4)
        gyro = np.asarray(gyro, dtype=float).reshape(-1, 3)
        noise = self._rng.standard_normal((len(quat), 6))
        if self.model.noiseless:
            return quat.copy(), gyro.copy()
        turn = self.bias_rotation + self.model.orientation_noise * noise[:, :3]
        q = _quat_product(quat, _small_rotation(turn))  # a rotation about the body axes
        q /= np.linalg.norm(q, axis=1, keepdims=True)
        return q, gyro + self.bias_gyro + self.model.gyro_noise * noise[:, 3:]


def dorsal_up(quat: np.ndarray) -> np.ndarray:
    """``z_B . Z`` of orientations (..., 4): +1 upright, -1 upside down (docs/conventions.md).

    Parameters
    ----------
    quat : ndarray, shape (..., 4)
        Scalar-first quaternions (normalised here).
    """
    q = np.asarray(quat, dtype=float)
    q = q / np.linalg.norm(q, axis=-1, keepdims=True)
    x, y = q[..., 1], q[..., 2]
    return 1.0 - 2.0 * (x * x + y * y)


def body_axes(quat: np.ndarray) -> np.ndarray:
    """Rotation matrices (..., 3, 3) of scalar-first quaternions (..., 4).

    Parameters
    ----------
    quat : ndarray, shape (..., 4)
    """
    q = np.asarray(quat, dtype=float)
    return np.asarray(orientation.quat_to_matrix(q))
