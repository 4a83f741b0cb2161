"""Offscreen rendering of simulated trials: PNG frames, frame strips and MP4 videos (SPEC 6).

Rendering uses MuJoCo's OpenGL renderer without a display, through the backend named by
``MUJOCO_GL`` (``osmesa`` by default, set by :mod:`selfright.sim`; ``egl`` on a GPU). Videos
are real H.264 MP4 files written by imageio-ffmpeg. Every file is written to a temporary name
in its folder and renamed when complete, so a failure leaves no partial file.

The camera follows the robot's CoM from the front-left, looking slightly down.
"""

from __future__ import annotations

import os
from collections.abc import Sequence
from pathlib import Path

import mujoco
import numpy as np

from selfright.atomic import staged
from selfright.errors import InputError, check_positive_int, check_range
from selfright.geometry.morphology import Morphology
from selfright.sim.model import DEFAULT_OPTIONS, ModelIndex, SimOptions, build_model
from selfright.sim.rollout import TrialResult

WIDTH, HEIGHT = 480, 360
"""Default image size (pixels)."""


class RenderError(RuntimeError):
    """No OpenGL context could be created for offscreen rendering."""


def gl_backend() -> str:
    """The OpenGL backend MuJoCo uses in this process (the ``MUJOCO_GL`` value)."""
    return os.environ.get("MUJOCO_GL", "")


def check_gl() -> str | None:
    """Why offscreen rendering is impossible here, or None if a context can be created."""
    model = mujoco.MjModel.from_xml_string(
        '<mujoco><visual><global offwidth="16" offheight="16"/></visual>'
        '<worldbody><geom type="sphere" size="1"/></worldbody></mujoco>'
    )
    try:
        renderer = mujoco.Renderer(model, 16, 16)
    except Exception as exc:  # noqa: BLE001 - any backend failure means "no GL here"
        return f"MUJOCO_GL={gl_backend()!r}: {type(exc).__name__}: {exc}"
    renderer.close()
    return None


def _camera(model: mujoco.MjModel, lookat: np.ndarray, distance: float) -> mujoco.MjvCamera:
    cam = mujoco.MjvCamera()
    cam.type = mujoco.mjtCamera.mjCAMERA_FREE
    cam.lookat[:] = lookat
    cam.distance = distance
    cam.azimuth = 125.0
    cam.elevation = -20.0
    return cam


def render_frames(
    m: Morphology,
    result: TrialResult,
    times: Sequence[float] | None = None,
    width: int = WIDTH,
    height: int = HEIGHT,
    options: SimOptions = DEFAULT_OPTIONS,
    segmentation: bool = False,
) -> list[np.ndarray]:
    """Render a trial's recorded poses (SPEC 6).

    Parameters
    ----------
    m : Morphology
        The morphology the trial ran on.
    result : TrialResult
    times : sequence of float, optional
        Times (s) to render; each picks the nearest recorded frame. Default: every frame.
    width, height : int
        Image size in pixels, at most 1280 x 960.
    options : SimOptions
        The options the trial ran with.
    segmentation : bool
        Render object ids instead of colours.

    Returns
    -------
    list of ndarray
        Each of shape (height, width, 3), uint8; with ``segmentation``, (height, width, 2)
        int32 holding (object id, ``mjtObj`` type) per pixel, -1 for the background.

    Raises
    ------
    RenderError
        If no OpenGL context can be created.
    """
    width = check_positive_int("width", width, lo=16, hi=1280)
    height = check_positive_int("height", height, lo=16, hi=960)
    t = result.series.t
    if times is None:
        idx_frames = np.arange(len(t))
    else:
        ts = np.asarray(times, dtype=float)
        if ts.ndim != 1 or not np.all(np.isfinite(ts)):
            raise InputError("times must be a 1D sequence of finite numbers (s)")
        idx_frames = np.clip(np.searchsorted(t, ts), 0, len(t) - 1)
    model = build_model(m, options)
    data = mujoco.MjData(model)
    body = ModelIndex.of(model).body
    try:
        renderer = mujoco.Renderer(model, height, width)
    except Exception as exc:  # noqa: BLE001
        raise RenderError(
            f"cannot create an OpenGL context (MUJOCO_GL={gl_backend()!r}): {exc}"
        ) from exc
    if segmentation:
        renderer.enable_segmentation_rendering()
    frames = []
    distance = 2.2 * max(m.L, m.W)
    try:
        for k in idx_frames:
            data.qpos[:] = result.qpos[k]
            mujoco.mj_kinematics(model, data)
            mujoco.mj_comPos(model, data)
            cam = _camera(model, np.array([*data.subtree_com[body][:2], 0.03]), distance)
            renderer.update_scene(data, camera=cam)
            frames.append(renderer.render().copy())
    finally:
        renderer.close()
    return frames


def frame_strip(frames: Sequence[np.ndarray], gap: int = 4) -> np.ndarray:
    """Frames side by side with white gaps, for the report, shape (h, n*w + (n-1)*gap, 3)."""
    if not frames:
        raise InputError("frames must not be empty")
    h = frames[0].shape[0]
    spacer = np.full((h, gap, 3), 255, dtype=np.uint8)
    parts: list[np.ndarray] = []
    for f in frames:
        if parts:
            parts.append(spacer)
        parts.append(f)
    return np.concatenate(parts, axis=1)


def _check_target(path: Path, suffix: str) -> Path:
    path = Path(path)
    if path.suffix.lower() != suffix:
        raise InputError(f"output file {str(path)!r} must end in {suffix}")
    if not path.parent.is_dir():
        raise InputError(f"folder of {str(path)!r} does not exist")
    return path


def write_png(path: str | Path, image: np.ndarray) -> Path:
    """Write an RGB image (h, w, 3) uint8 as PNG, atomically."""
    import imageio.v3 as iio

    path = _check_target(Path(path), ".png")
    with staged(path) as tmp:
        iio.imwrite(tmp, np.asarray(image, dtype=np.uint8), extension=".png")
    return path


def video_times(result: TrialResult, fps: float = 50.0, speed: float = 1.0) -> np.ndarray:
    """Times (s) of the video frames of a trial played at ``speed`` times real time."""
    fps = check_range("fps", fps, 1.0, 240.0, unit="frames/s")
    speed = check_range("speed", speed, 0.01, 100.0)
    t = result.series.t
    return np.arange(t[0], t[-1] + 1e-12, speed / fps)


def write_video(
    path: str | Path,
    m: Morphology,
    result: TrialResult,
    fps: float = 50.0,
    speed: float = 1.0,
    width: int = WIDTH,
    height: int = HEIGHT,
    options: SimOptions = DEFAULT_OPTIONS,
) -> Path:
    """Render a trial to an MP4 video (H.264, yuv420p), atomically (SPEC 6).

    Parameters
    ----------
    path : path
        Output ``.mp4`` file; its folder must exist.
    fps : float
        Video frame rate (frames/s).
    speed : float
        Playback speed relative to real time (0.25 = four times slower).
    width, height : int
        Pixels; even numbers are best for H.264 (odd ones are rounded up by the encoder).
    """
    import imageio.v2 as iio

    path = _check_target(Path(path), ".mp4")
    frames = render_frames(m, result, video_times(result, fps, speed), width, height, options)
    with staged(path) as tmp:
        writer = iio.get_writer(
            tmp,
            format="FFMPEG",
            mode="I",
            fps=fps,
            codec="libx264",
            pixelformat="yuv420p",
            macro_block_size=8,
        )
        try:
            for f in frames:
                writer.append_data(f)
        finally:
            writer.close()
    return path
