"""IMU orientation series (docs/tracking.md): CSV, Parquet and MATLAB v7.3 files, the mounting
rotation, and ``selfright analyze --orientation`` on simulated trials."""

from __future__ import annotations

import json
import math

import h5py
import numpy as np
import pyarrow as pa
import pyarrow.parquet as pq
import pytest
from bad_input import assert_one_error_line, listing
from scipy.spatial.transform import Rotation
from typer.testing import CliRunner

from selfright import presets
from selfright.cli.app import app
from selfright.errors import InputError
from selfright.sim import rollout
from selfright.sim.trial import TrialSpec
from selfright.trials import orientation_series as imu
from selfright.trials.spec import Variation

runner = CliRunner()
DEG = math.pi / 180.0
# IMU frame to body frame: the IMU mounted rolled 180 deg and yawed 30 deg (reads about
# identity with the robot upside down and heading 30 deg off).
MOUNT_EULER_DEG = (180.0, 0.0, 30.0)
ORIENTATION_KEYS = (
    "outcome",
    "p_right",
    "t_rise_s",
    "t_fall_s",
    "t_right_s",
    "beta_deg",
    "omega_body_vertical_rad_s",
    "theta_body_final_deg",
    "roll_body_final_deg",
    "end_state",
)


@pytest.fixture(scope="module")
def trial():
    spec = TrialSpec(60 * DEG, 45 * DEG, 125 * DEG, 94 * DEG, 2, Variation.none(), 1.5)
    result = rollout.run_trials(presets.get("robot-83g"), [spec])[0]
    assert result.metrics.outcome == "success"
    return result


def _imu_quat(series) -> np.ndarray:
    """What an IMU mounted by MOUNT_EULER_DEG reads: R_WI = R_WB R_BI, scalar first."""
    mount = Rotation.from_euler("ZYX", MOUNT_EULER_DEG[::-1], degrees=True)
    rot = Rotation.from_quat(series.quat, scalar_first=True) * mount
    return rot.as_quat(scalar_first=True)


def _analyze(path, series, *extra):
    t0 = float(series.t[0])
    args = [
        "analyze",
        "--orientation",
        str(path),
        "--mount-euler-deg",
        ",".join(f"{a:g}" for a in MOUNT_EULER_DEG),
        "--t-open-start-s",
        repr(series.t_open_start - t0),
        "--t-open-end-s",
        repr(series.t_open_end - t0),
        "--json",
        *extra,
    ]
    res = runner.invoke(app, args)
    assert res.exit_code == 0, res.stderr
    return json.loads(res.stdout)


def _assert_same_metrics(doc, want):
    for key in ORIENTATION_KEYS:
        if want[key] is None or isinstance(want[key], str):
            assert doc[key] == want[key], key
        else:
            assert doc[key] == pytest.approx(want[key], abs=1e-7), key
    assert doc["mean_power_W"] is None  # an orientation series has no actuator power


def test_a_csv_with_a_known_mounting_gives_the_simulated_metrics(trial, tmp_path):
    series = trial.series
    path = imu.write_orientation_csv(tmp_path / "imu.csv", series.t, _imu_quat(series))
    doc = _analyze(path, series)
    metric_keys = list(trial.metrics.to_json())  # the keys of analyze --markers, first
    assert list(doc)[: len(metric_keys)] == metric_keys
    assert doc["samples"] == len(series.t) and doc["not_computed"] == ["mean_power_W"]
    _assert_same_metrics(doc, trial.metrics.to_json())
    # Scalar last, with the servo commands beside the quaternion.
    q = _imu_quat(series)
    lines = ["time,qx,qy,qz,qw,servo_left,servo_right"]
    lines += [
        ",".join(repr(float(v)) for v in (t, *qi[1:], qi[0], 0.1, 0.2))
        for t, qi in zip(series.t, q, strict=True)
    ]
    (tmp_path / "last.csv").write_text("\n".join(lines) + "\n")
    doc = _analyze(tmp_path / "last.csv", series, "--quat-order", "xyzw", "--time-column", "time")
    _assert_same_metrics(doc, trial.metrics.to_json())


def test_parquet_gives_the_simulated_metrics(trial, tmp_path):
    series = trial.series
    q = _imu_quat(series)
    table = pa.table({"t": series.t, "qw": q[:, 0], "qx": q[:, 1], "qy": q[:, 2], "qz": q[:, 3]})
    pq.write_table(table, tmp_path / "imu.parquet")
    _assert_same_metrics(_analyze(tmp_path / "imu.parquet", series), trial.metrics.to_json())


def _write_matlab_v73(path, series, q):
    """A MATLAB v7.3 file as a ROS-bag conversion writes it: quat (6, N) = t, x, y, z, w, unix."""
    with h5py.File(path, "w", userblock_size=512) as f:
        quat = np.vstack([series.t, q[:, 1], q[:, 2], q[:, 3], q[:, 0], 1.7e9 + series.t])
        f.create_dataset("quat", data=quat).attrs["MATLAB_class"] = np.bytes_("double")
        f.create_dataset("servo", data=np.zeros((3, 10))).attrs["MATLAB_class"] = np.bytes_(
            "double"
        )
    header = b"MATLAB 7.3 MAT-file, Platform: GLNXA64, Created on: Mon Jan  1 00:00:00 2024 HDF5 schema 1.00 ."
    with open(path, "r+b") as f:
        f.write(header.ljust(116, b" ") + b"\x00" * 8 + b"\x00\x02IM")


def test_a_matlab_v73_file_gives_the_simulated_metrics(trial, tmp_path):
    series = trial.series
    path = tmp_path / "imu.mat"
    _write_matlab_v73(path, series, _imu_quat(series))
    assert path.read_bytes()[:10] == b"MATLAB 7.3"
    doc = _analyze(path, series, "--quat-order", "xyzw", "--dataset", "quat", "--time-column", "0")
    _assert_same_metrics(doc, trial.metrics.to_json())


def test_the_mounting_decides_the_outcome():
    # An IMU that reads identity throughout, mounted rolled 180 deg: the robot lies upside down
    # and never rights. Without the mounting the same file reads as upright all along.
    t = np.linspace(0.0, 1.0, 61)
    reading = imu.OrientationSeries(t, np.tile([1.0, 0.0, 0.0, 0.0], (61, 1)))
    upside_down = imu.body_pose_series(reading, imu.mount_from_euler(math.pi, 0.0, 0.0))
    from selfright.trials.analysis import analyse

    assert analyse(upside_down).outcome == "failure"
    assert analyse(upside_down).theta_body_final == pytest.approx(-math.pi / 2)
    assert analyse(imu.body_pose_series(reading)).end_state == "upright"


def test_mount_from_euler_is_yaw_pitch_roll():
    # Golden: roll 90 deg maps the IMU y axis onto body z; yaw 90 deg then maps IMU x onto body y.
    q = imu.mount_from_euler(math.pi / 2, 0.0, math.pi / 2)
    rot = Rotation.from_quat(q, scalar_first=True)
    np.testing.assert_allclose(rot.apply([0.0, 1.0, 0.0]), [0.0, 0.0, 1.0], atol=1e-12)
    np.testing.assert_allclose(rot.apply([1.0, 0.0, 0.0]), [0.0, 1.0, 0.0], atol=1e-12)


def _csv(tmp_path, name, header, rows):
    path = tmp_path / name
    path.write_text("\n".join([header, *rows]) + "\n")
    return path


def test_bad_orientation_input_exits_2_with_one_line(tmp_path):
    ok = ["0,1,0,0,0", "0.1,1,0,0,0", "0.2,1,0,0,0"]
    good = _csv(tmp_path, "good.csv", "t,qw,qx,qy,qz", ok)
    cases = {
        "not unit": (
            [str(_csv(tmp_path, "norm.csv", "t,qw,qx,qy,qz", [*ok, "0.3,2,0,0,0"]))],
            "sample 4 has norm 2",
        ),
        "order contradicts names": ([str(good), "--quat-order", "xyzw"], "order wxyz"),
        "time column": ([str(good), "--time-column", "time"], "no time column 'time'"),
        "time goes back": (
            [str(_csv(tmp_path, "back.csv", "t,qw,qx,qy,qz", [*ok, "0.1,1,0,0,0"]))],
            "time must increase strictly",
        ),
        "text cell": (
            [str(_csv(tmp_path, "text.csv", "t,qw,qx,qy,qz", [*ok, "0.3,one,0,0,0"]))],
            "non-numeric cell 'one'",
        ),
        "suffix": ([str(_csv(tmp_path, "imu.txt", "t", ok))], "must end in one of"),
        "mount not unit": ([str(good), "--mount-quat", "1,1,0,0"], "unit length"),
        "both mounts": (
            [str(good), "--mount-quat", "1,0,0,0", "--mount-euler-deg", "0,0,0"],
            "not both",
        ),
        "mount euler count": ([str(good), "--mount-euler-deg", "0,0"], "3 comma-separated"),
        "opening beyond": ([str(good), "--t-open-start-s", "5"], "t_open_start must be in"),
        "with markers": ([str(good), "--fps", "100"], "not both"),
    }
    with h5py.File(tmp_path / "imu.h5", "w") as f:
        f.create_dataset("orientation", data=np.tile([[0.0], [1.0], [0.0], [0.0], [0.0]], 5))
    cases["unknown dataset"] = (
        [str(tmp_path / "imu.h5")],
        "no dataset 'quat' (datasets: orientation)",
    )
    (tmp_path / "old.mat").write_bytes(b"MATLAB 5.0 MAT-file" + b"\x00" * 200)
    cases["not hdf5"] = ([str(tmp_path / "old.mat")], "saved with -v7.3")
    before = listing(tmp_path)
    for name, (argv, fragment) in cases.items():
        res = runner.invoke(app, ["analyze", "--orientation", *argv])
        assert_one_error_line(res.exit_code, res.stderr, fragment)
        assert listing(tmp_path) == before, name
    with pytest.raises(InputError, match="quaternion order"):
        imu.read_orientation(good, quat_order="zyxw")


def test_the_table_output_says_what_an_orientation_series_cannot_give(tmp_path):
    t = np.linspace(0.0, 1.0, 61)
    path = imu.write_orientation_csv(tmp_path / "imu.csv", t, np.tile([1.0, 0, 0, 0], (61, 1)))
    res = runner.invoke(app, ["analyze", "--orientation", str(path)])
    assert res.exit_code == 0, res.stderr
    assert "not computed" in res.stdout and "mean_power_W" in res.stdout
    assert "61 over 1 s (60/s)" in res.stdout
