"""Offscreen rendering (SPEC 6): a real frame, the robot visible in it, and a real MP4."""

import os

os.environ.setdefault("MUJOCO_GL", "osmesa")

import math  # noqa: E402

import mujoco  # noqa: E402
import numpy as np  # noqa: E402
import pytest  # noqa: E402

from selfright import presets  # noqa: E402
from selfright.sim import render  # noqa: E402
from selfright.sim import rollout as R  # noqa: E402
from selfright.sim.model import ModelIndex, build_model  # noqa: E402

DEG = math.pi / 180.0
ROBOT = presets.get("robot-83g")


@pytest.fixture(scope="module")
def gl():
    reason = render.check_gl()
    if reason is not None:
        print(f"no OpenGL backend for offscreen rendering: {reason}")
        pytest.skip(f"no OpenGL backend: {reason}")


@pytest.fixture(scope="module")
def trial_result():
    spec = R.TrialSpec(60 * DEG, 60 * DEG, 125 * DEG, 125 * DEG, 0, R.Variation.none(), 0.6)
    return R.run_trials(ROBOT, [spec])[0]


def test_rendered_frame_shows_the_robot(gl, trial_result):
    t = [0.0, 0.45]
    frames = render.render_frames(ROBOT, trial_result, t, width=160, height=120)
    ids = render.render_frames(ROBOT, trial_result, t, width=160, height=120, segmentation=True)
    model = build_model(ROBOT)
    idx = ModelIndex.of(model)
    robot = [idx.geom_body, *idx.geom_wing]
    for rgb, seg in zip(frames, ids, strict=True):
        assert rgb.shape == (120, 160, 3) and rgb.dtype == np.uint8
        assert rgb.reshape(-1, 3).std(axis=0).mean() > 10.0  # not blank
        is_geom = seg[..., 1] == int(mujoco.mjtObj.mjOBJ_GEOM)
        on_robot = is_geom & np.isin(seg[..., 0], robot)
        assert on_robot.mean() > 0.01  # the robot covers part of the image
        # ... and it looks different from the ground around it.
        ground = is_geom & (seg[..., 0] == idx.geom_ground)
        assert np.abs(rgb[on_robot].mean(0) - rgb[ground].mean(0)).max() > 20
    # The robot moved between the two frames.
    assert np.abs(frames[0].astype(int) - frames[1]).mean() > 1.0


def test_png_and_strip(gl, trial_result, tmp_path):
    frames = render.render_frames(ROBOT, trial_result, [0.0, 0.3, 0.6], width=96, height=64)
    strip = render.frame_strip(frames, gap=4)
    assert strip.shape == (64, 3 * 96 + 2 * 4, 3)
    path = render.write_png(tmp_path / "strip.png", strip)
    import imageio.v3 as iio

    assert np.array_equal(iio.imread(path), strip)
    assert sorted(p.name for p in tmp_path.iterdir()) == ["strip.png"]


def test_mp4_video(gl, trial_result, tmp_path):
    path = render.write_video(
        tmp_path / "trial.mp4", ROBOT, trial_result, fps=25, width=160, height=120
    )
    data = path.read_bytes()
    assert data[4:8] == b"ftyp"  # an ISO media (MP4) file
    import imageio.v2 as iio

    reader = iio.get_reader(path, format="FFMPEG")
    try:
        frames = [f for f in reader]
    finally:
        reader.close()
    assert len(frames) == len(render.video_times(trial_result, 25))
    assert frames[0].shape == (120, 160, 3)
    assert [p.name for p in tmp_path.iterdir()] == ["trial.mp4"]


def test_bad_render_input(trial_result, tmp_path):
    from selfright.errors import InputError

    with pytest.raises(InputError):
        render.write_video(tmp_path / "x.avi", ROBOT, trial_result)
    with pytest.raises(InputError):
        render.write_png(tmp_path / "missing" / "x.png", np.zeros((4, 4, 3), np.uint8))
    with pytest.raises(InputError):
        render.render_frames(ROBOT, trial_result, width=5000)
    assert list(tmp_path.iterdir()) == []
