"""The analysis' rotation arithmetic gives scipy's Rotation numbers, bit for bit."""

import numpy as np
import pytest
from scipy.spatial.transform import Rotation

from selfright.trials import rotations


def _quat(n: int, seed: int) -> np.ndarray:
    rng = np.random.default_rng(seed)
    q = rng.normal(size=(n, 4)) * rng.uniform(0.5, 2.0, size=(n, 1))
    q[0] = (1.0, 0.0, 0.0, 0.0)  # identity, and a half turn
    q[1] = (0.0, 1.0, 0.0, 0.0)
    return q


@pytest.mark.parametrize("seed", range(5))
def test_unit_quat_and_matrices_are_scipys(seed: int) -> None:
    q = _quat(50, seed)
    rot = Rotation.from_quat(q, scalar_first=True)
    unit = rotations.unit_quat(q)
    assert unit.tobytes() == rot.as_quat().tobytes()
    assert rotations.matrices(unit).tobytes() == rot.as_matrix().tobytes()


@pytest.mark.parametrize("seed", range(5))
def test_slerp_is_scipys(seed: int) -> None:
    rng = np.random.default_rng(100 + seed)
    rot = Rotation.from_quat(_quat(40, seed), scalar_first=True)
    i = rng.integers(0, 39, size=7)
    frac = rng.uniform(0.0, 1.0, size=7)
    frac[:2] = (0.0, 1.0)
    a = rot[i]
    want = a * Rotation.from_rotvec((a.inv() * rot[i + 1]).as_rotvec() * frac[:, None])
    got = rotations.slerp_between(rot.as_quat(), i, frac)
    assert got.tobytes() == want.as_quat().tobytes()


def test_matrix_rotvecs_are_scipys() -> None:
    m = Rotation.from_quat(_quat(30, 7)).as_matrix()
    want = Rotation.from_matrix(m).as_rotvec()
    assert rotations.matrix_rotvecs(m).tobytes() == want.tobytes()


def test_class_fallback_gives_the_same(monkeypatch: pytest.MonkeyPatch) -> None:
    q, i, frac = _quat(20, 3), np.array([0, 4, 18]), np.array([0.3, 0.7, 1.0])

    def each() -> list[np.ndarray]:
        unit = rotations.unit_quat(q)
        m = rotations.matrices(unit)
        return [unit, m, rotations.slerp_between(unit, i, frac), rotations.matrix_rotvecs(m)]

    fast = each()
    monkeypatch.setattr(rotations, "COMPILED", False)
    for a, b in zip(fast, each(), strict=True):
        assert a.tobytes() == b.tobytes()
