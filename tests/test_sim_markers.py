"""Virtual tracking round trip (docs/trials.md): simulate, write markers, read back, fit, analyse."""

import math

import pytest

from selfright import presets
from selfright.errors import InputError
from selfright.sim import markers
from selfright.sim import rollout as R
from selfright.sim.trial import TrialSpec
from selfright.trials import analysis as trial
from selfright.trials import tracking
from selfright.trials.spec import Variation

DEG = math.pi / 180.0
ROBOT = presets.get("robot-83g")


@pytest.fixture(scope="module")
def result():
    # Asymmetric, with variation: a heading change that is not exactly 180 deg.
    spec = TrialSpec(
        60 * DEG, 45 * DEG, 125 * DEG, 125 * 45 / 60 * DEG, 3, presets.variation("robot-83g"), 1.5
    )
    r = R.run_trials(ROBOT, [spec])[0]
    assert r.metrics.outcome == "success"
    return r


def _round_trip(result, tmp_path, noise):
    vt = markers.virtual_tracking(ROBOT, result, noise_std=noise, seed=1)
    csv, definition = markers.write_virtual_tracking(vt, tmp_path / "trial.csv")
    assert definition == tmp_path / "trial.markers.json"
    tracked = tracking.read_tracking(
        csv, definition, vt.fps, t_open_start=vt.t_open_start, t_open_end=vt.t_open_end
    )
    assert tracked.unfitted_frames == ()
    return trial.analyse(tracked.series), vt


def test_marker_round_trip_reproduces_the_simulated_metrics(result, tmp_path):
    got, vt = _round_trip(result, tmp_path, noise=0.0)
    want = result.metrics
    assert vt.fps == 100.0 and len(vt.names) >= 3
    assert got.outcome == want.outcome
    # 100 frames/s against the simulation's 200: crossing times agree to well under a frame.
    assert got.t_rise == pytest.approx(want.t_rise, abs=2e-3)
    assert got.t_fall == pytest.approx(want.t_fall, abs=2e-3)
    assert got.t_right == pytest.approx(want.t_right, abs=2e-3)
    assert got.beta == pytest.approx(want.beta, abs=0.2 * DEG)
    assert abs(want.beta - math.pi) > 1 * DEG  # the check is not trivially 180 deg
    assert got.omega_body_vertical == pytest.approx(want.omega_body_vertical, rel=0.02)
    assert got.theta_body_final == pytest.approx(want.theta_body_final, abs=1e-6)
    assert got.mean_power is None  # markers carry no power


def test_marker_round_trip_with_noise(result, tmp_path):
    got, _ = _round_trip(result, tmp_path, noise=0.0002)
    want = result.metrics
    assert got.outcome == want.outcome
    assert got.t_right == pytest.approx(want.t_right, abs=0.01)
    assert got.beta == pytest.approx(want.beta, abs=1.5 * DEG)


def test_no_markers_for_an_error_trial(tmp_path):
    stiff = ROBOT.replace(name="stiff", servo_kp=1e3, servo_torque_max=1e6)
    spec = TrialSpec(1.0, 1.0, 1.0, 1.0, 0, Variation.none(), 0.3)
    r = R.run_trials(stiff, [spec])[0]
    with pytest.raises(InputError, match="health error"):
        markers.virtual_tracking(stiff, r)
    assert list(tmp_path.iterdir()) == []
