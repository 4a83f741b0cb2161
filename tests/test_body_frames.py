"""Body frames built from tracked points (docs/tracking.md): midline and 3-point frames, extras."""

from __future__ import annotations

import json
import math

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st
from scipy.spatial.transform import Rotation
from typer.testing import CliRunner

from selfright.cli.app import app
from selfright.errors import InputError
from selfright.trials.analysis import PoseSeries, analyse
from selfright.trials.body_frames import MidlineFrame, PointsFrame, frame_poses
from selfright.trials.tracking import read_marker_definition, read_tracking, write_xyzpts

runner = CliRunner()
DEG = math.pi / 180.0
# A cockroach-sized body in B (m): head and abdomen tip low on the midline, the mid point on
# the back of the thorax, 6 mm above the head-to-tail chord.
COCKROACH = {"HEAD": [0.025, 0.0, 0.003], "MID": [0.0, 0.0, 0.009], "END": [-0.025, 0.0, 0.003]}
# The definition docs/tracking.md gives for such a cockroach.
COCKROACH_DEFINITION = {
    "format": "selfright-markers/1",
    "xyzpts_units": "mm",
    "frame": {
        "type": "midline",
        "anterior": "HEAD",
        "posterior": "END",
        "mid": "MID",
        "dorsal": "mid",
    },
    "extra": ["L1", "L2", "L3", "R1", "R2", "R3"],
}


def righting(fps: float = 200.0) -> PoseSeries:
    """Upside down, then a roll onto the right side and over to upright with a 20 deg yaw."""
    t = np.arange(int(1.5 * fps) + 1) / fps
    s = np.clip((t - 0.3) / 0.8, 0.0, 1.0)
    rot = (
        Rotation.from_euler("z", 20.0 * s[:, None], degrees=True)
        * Rotation.from_rotvec(np.outer(math.pi * (1 - s), [1.0, 0.0, 0.0]))
        * Rotation.from_euler("y", -10.0 * np.sin(math.pi * s)[:, None], degrees=True)
    )
    position = np.column_stack([0.02 * s, 0.0 * s, 0.01 + 0.005 * np.sin(math.pi * s)])
    return PoseSeries(t, position, rot.as_quat(scalar_first=True), 0.3, 0.8)


def _points(
    series: PoseSeries, body: dict, legs: int = 6, seed: int = 0
) -> tuple[list, np.ndarray]:
    """World positions of the body points and of legs that swing about the body."""
    rot = series.rotation
    world = [rot.apply(np.asarray(b)) + series.position for b in body.values()]
    rng = np.random.default_rng(seed)
    for _ in range(legs):
        world.append(series.position + rng.normal(0.0, 0.01, (len(series.t), 3)))
    names = [*body, *COCKROACH_DEFINITION["extra"][:legs]]
    return names, np.stack(world, axis=1)


def _angle(q_a, q_b):
    a = Rotation.from_quat(q_a, scalar_first=True)
    b = Rotation.from_quat(q_b, scalar_first=True)
    return (a.inv() * b).magnitude()


def test_a_midline_with_a_dorsal_mid_point_recovers_the_pose_and_the_metrics():
    series = righting()
    names, world = _points(series, COCKROACH)
    quat, position, fitted = frame_poses(world, names, MidlineFrame("HEAD", "END", "MID", "mid"))
    assert fitted.all()
    assert np.max(_angle(quat, series.quat)) < 1e-9
    np.testing.assert_allclose(position, world[:, 1], atol=1e-15)  # the origin: the mid point
    assert np.all(np.sum(quat[1:] * quat[:-1], axis=1) > 0.0)  # sign-continuous


def test_a_midline_with_the_vertical_sees_pitch_and_heading_but_not_roll():
    series = righting()
    names, world = _points(series, COCKROACH, legs=0)
    quat, _, fitted = frame_poses(world, names, MidlineFrame("HEAD", "END"))
    assert fitted.all()
    got = Rotation.from_quat(quat, scalar_first=True).as_matrix()
    truth = series.rotation.as_matrix()
    chord = np.array(COCKROACH["HEAD"]) - COCKROACH["END"]
    np.testing.assert_allclose(got[:, :, 0], truth @ (chord / np.linalg.norm(chord)), atol=1e-12)
    assert np.all(got[:, 2, 2] > 0.0)  # the dorsal axis is taken up, even upside down


@settings(max_examples=40, deadline=None)
@given(
    q=st.lists(st.floats(-1.0, 1.0), min_size=4, max_size=4).filter(
        lambda q: np.linalg.norm(q) > 0.1
    ),
    p=st.lists(st.floats(-1.0, 1.0), min_size=3, max_size=3),
)
def test_three_points_fix_the_frame_exactly(q, p):
    q = np.asarray(q) / np.linalg.norm(q)
    rot = Rotation.from_quat(q, scalar_first=True)
    body = np.array([[0.0, 0.0, 0.0], [0.03, 0.0, 0.0], [0.01, 0.02, 0.0]])
    world = (rot.apply(body) + p)[None]
    quat, position, fitted = frame_poses(world, ["A", "B", "C"], PointsFrame("A", "B", "C"))
    assert fitted[0] and _angle(quat, q[None])[0] < 1e-9
    np.testing.assert_allclose(position[0], p, atol=1e-12)


def test_degenerate_frames_are_not_fitted():
    head, end = [0.0, 0.0, 0.05], [0.0, 0.0, 0.0]  # a vertical chord: no heading
    world = np.array([[head, end, [0.0, 0.0, 0.02]], [[0.05, 0, 0], end, [np.nan] * 3]])
    _, _, fitted = frame_poses(world, ["H", "E", "M"], MidlineFrame("H", "E"))
    assert fitted.tolist() == [False, True]
    _, _, fitted = frame_poses(world, ["H", "E", "M"], MidlineFrame("H", "E", "M", "mid"))
    assert fitted.tolist() == [False, False]  # mid on the chord; mid missing
    with pytest.raises(InputError, match="needs a mid point"):
        MidlineFrame("H", "E", None, "mid")
    with pytest.raises(InputError, match="distinct"):
        PointsFrame("A", "A", "B")


def test_the_cockroach_definition_drives_analyze_with_legs_as_extras(tmp_path):
    series = righting()
    names, world = _points(series, COCKROACH)
    csv = write_xyzpts(tmp_path / "roach.csv", world * 1e3, names)
    definition = tmp_path / "roach.json"
    definition.write_text(json.dumps(COCKROACH_DEFINITION))
    parsed = read_marker_definition(definition)
    assert parsed.frame == MidlineFrame("HEAD", "END", "MID", "mid")
    assert parsed.extra == tuple(COCKROACH_DEFINITION["extra"]) and parsed.xyzpts_scale == 1e-3
    tracked = read_tracking(csv, definition, 200.0, t_open_start=0.3, t_open_end=0.8)
    assert tracked.body_frame == "midline" and tracked.unfitted_frames == ()
    got, want = analyse(tracked.series).to_json(), analyse(series).to_json()
    assert got["outcome"] == want["outcome"] == "success"
    for key in ("t_rise_s", "t_fall_s", "beta_deg", "omega_body_vertical_rad_s"):
        assert got[key] == pytest.approx(want[key], abs=1e-6), key
    args = ["analyze", "--markers", str(csv), "--marker-def", str(definition), "--fps", "200"]
    res = runner.invoke(app, [*args, "--t-open-start-s", "0.3"])
    assert res.exit_code == 0, res.stderr
    assert "midline, built from points" in res.stdout


@pytest.mark.parametrize(
    "change, fragment",
    [
        ({"markers": {"HEAD": [0, 0, 0]}}, "both 'markers' and 'frame'"),
        ({"frame": {"type": "spine", "anterior": "HEAD"}}, "type one of midline, points"),
        ({"frame": {"type": "midline", "anterior": "HEAD", "tail": "END"}}, "unknown key 'tail'"),
        (
            {"frame": {"type": "midline", "anterior": "HEAD", "posterior": "END", "dorsal": "mid"}},
            "needs a mid point",
        ),
        ({"frame": {"type": "points", "origin": "HEAD", "anterior": "MID"}}, "left must name"),
        ({"extra": ["L1", "HEAD"]}, "both a frame point and an extra point"),
        ({"extra": "L1"}, "list of point names"),
        ({"xyzpts_units": "inch"}, "xyzpts_units must be one of"),
    ],
)
def test_bad_frame_definitions_are_refused(tmp_path, change, fragment):
    path = tmp_path / "d.json"
    path.write_text(json.dumps({**COCKROACH_DEFINITION, **change}))
    with pytest.raises(InputError) as info:
        read_marker_definition(path)
    assert fragment in str(info.value)


def test_an_unlisted_tracked_point_is_refused(tmp_path):
    series = righting()
    names, world = _points(series, COCKROACH, legs=1)
    names[-1] = "LEG"
    csv = write_xyzpts(tmp_path / "roach.csv", world * 1e3, names)
    definition = tmp_path / "roach.json"
    definition.write_text(json.dumps(COCKROACH_DEFINITION))
    with pytest.raises(InputError, match="point LEG of the xyzpts file is neither"):
        read_tracking(csv, definition, 200.0)


def test_extras_beside_a_rigid_marker_set_take_no_part(tmp_path):
    series = righting()
    body = {"a": [0.02, 0.01, 0.005], "b": [0.02, -0.01, 0.005], "c": [-0.02, 0.0, 0.008]}
    names, world = _points(series, body, legs=2)
    csv = write_xyzpts(tmp_path / "t.csv", world, names)
    definition = tmp_path / "t.json"
    definition.write_text(json.dumps({"units": "m", "markers": body, "extra": names[3:]}))
    tracked = read_tracking(csv, definition, 200.0)
    assert tracked.body_frame == "rigid"
    assert np.max(_angle(tracked.series.quat, series.quat)) < 1e-9
