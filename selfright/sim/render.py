"""Offscreen rendering of simulated trials: PNG frames, frame strips and MP4 videos.

Rendering uses MuJoCo's OpenGL renderer without a display (docs/simulation.md). Videos are
real H.264 MP4 files written by imageio-ffmpeg. Every file is written to a temporary name in
its folder and renamed when complete, so a failure leaves no partial file.

The OpenGL backend (docs/simulation.md#rendering). MuJoCo's Python bindings read
``MUJOCO_GL`` once, when ``mujoco`` is imported (its ``rendering.classic.gl_context`` module
binds ``GLContext`` to the EGL, OSMesa or GLFW class then), and ``mujoco.Renderer`` creates a
context of that class. The EGL and OSMesa modules also fix PyOpenGL's platform for the whole
process, so a backend that fails to load cannot be followed by another one in the same
process. Hence:

* ``MUJOCO_GL`` set by the user is used as it is, never probed or replaced; if it cannot
  create a context, :class:`RenderError` says that the value came from the environment.
* ``MUJOCO_GL`` unset: on the first render, each backend of :data:`GL_BACKENDS` (EGL, then
  OSMesa; GLFW too when ``DISPLAY`` or ``WAYLAND_DISPLAY`` names a display) is probed in a
  short child process that renders one 16 x 16 frame. A child process also survives a driver
  that crashes instead of raising. The first backend that works is written to
  ``MUJOCO_GL`` (so child processes inherit it) and MuJoCo's context module is re-read from
  it, before any context is created in this process. The choice is cached for the process.
* If no backend works, :class:`RenderError` gives one line: each backend tried with its
  short failure reason, and the Debian packages that provide them.

:func:`gl_backend` names the backend in use; callers record it beside what they render.

The camera follows the robot's CoM from the front-left, looking slightly down.
"""

from __future__ import annotations

import importlib
import math
import os
import subprocess
import sys
import threading
from collections.abc import Mapping, Sequence
from dataclasses import dataclass
from pathlib import Path
from types import ModuleType
from typing import TYPE_CHECKING

import mujoco
import numpy as np

from selfright.atomic import staged
from selfright.errors import InputError, check_positive_int, check_range
from selfright.geometry.ground import Ground
from selfright.geometry.morphology import Morphology
from selfright.sim.model import DEFAULT_OPTIONS, ModelIndex, SimOptions, build_model
from selfright.sim.trial import TrialResult

if TYPE_CHECKING:
    from selfright.sim.robot import Robot

WIDTH, HEIGHT = 480, 360
"""Default image size (pixels)."""

GL_BACKENDS = ("egl", "osmesa")
"""Offscreen backends tried, in order, when ``MUJOCO_GL`` is unset (GLFW follows them when a
display exists)."""

GL_PACKAGES = {"egl": ("libegl1", "libgl1-mesa-dri"), "osmesa": ("libosmesa6",)}
"""Debian packages that provide each backend."""

_DISPLAY_BACKEND = "glfw"
_PROBE_TIMEOUT_S = 60.0
_REASON_CHARS = 140
_TINY_MODEL = (
    '<mujoco><visual><global offwidth="16" offheight="16"/></visual>'
    '<worldbody><geom type="sphere" size="1"/></worldbody></mujoco>'
)
# Runs in a child process with MUJOCO_GL set: exit 0 if one frame renders, else print why.
_PROBE_CODE = """
import sys
try:
    import mujoco
    model = mujoco.MjModel.from_xml_string(sys.argv[1])
    data = mujoco.MjData(model)
    mujoco.mj_forward(model, data)
    renderer = mujoco.Renderer(model, 16, 16)
    renderer.update_scene(data)
    renderer.render()
    renderer.close()
except BaseException as exc:
    print(f"{type(exc).__name__}: {exc}")
    sys.exit(1)
"""


class RenderError(RuntimeError):
    """No OpenGL context could be created for offscreen rendering (one-line message)."""


@dataclass(frozen=True)
class _Choice:
    """The backend this process renders with, or why there is none."""

    backend: str | None
    origin: str  # "set in the environment" or "chosen by selfright"
    error: str | None = None


_choice: _Choice | None = None
_choice_lock = threading.Lock()


def _short_reason(text: str) -> str:
    """The first line of a failure, without MuJoCo's wrapper prefix, cut to one short line."""
    lines = [line.strip() for line in text.strip().splitlines() if line.strip()]
    reason = " ".join(lines[0].split()) if lines else "failed without a message"
    reason = reason.replace("Ensure that 'glfw' and 'pyopengl' are installed.", "").strip()
    head, sep, tail = reason.partition("Failed to import OpenGL backend")
    if sep:
        reason = head + tail.split("): ", 1)[-1]
    if len(reason) > _REASON_CHARS:
        reason = reason[: _REASON_CHARS - 3].rstrip() + "..."
    return reason


def _install_hint(backends: Sequence[str]) -> str:
    """Which Debian packages provide ``backends``, e.g. "install the Debian package
    libosmesa6 (OSMesa)"; empty when none of them has a package."""
    known = [b for b in backends if b in GL_PACKAGES]
    parts = [f"{' and '.join(GL_PACKAGES[b])} ({'EGL' if b == 'egl' else 'OSMesa'})" for b in known]
    if not parts:
        return ""
    noun = "package" if sum(len(GL_PACKAGES[b]) for b in known) == 1 else "packages"
    return f"install the Debian {noun} " + " or ".join(parts)


def _tried(failures: Sequence[str]) -> str:
    """ "tried 1 backend, and it failed: egl: ..." or "tried 2 backends, and each failed: ..."."""
    if len(failures) == 1:
        return "tried 1 backend, and it failed: " + failures[0]
    return f"tried {len(failures)} backends, and each failed: " + "; ".join(failures)


def probe_gl_backend(
    backend: str, env: Mapping[str, str] | None = None, timeout_s: float = _PROBE_TIMEOUT_S
) -> str | None:
    """Why ``backend`` cannot render here (a short reason), or None if it can.

    Renders one 16 x 16 frame in a child process with ``MUJOCO_GL=backend``.

    Parameters
    ----------
    backend : str
        A ``MUJOCO_GL`` value: ``"egl"``, ``"osmesa"`` or ``"glfw"``.
    env : mapping, optional
        Environment of the child process (default: this process's); ``MUJOCO_GL`` is replaced.
    timeout_s : float
        Time (s) after which the backend counts as failed.
    """
    child_env = dict(os.environ if env is None else env)
    child_env["MUJOCO_GL"] = backend
    try:
        done = subprocess.run(
            [sys.executable, "-c", _PROBE_CODE, _TINY_MODEL],
            env=child_env,
            capture_output=True,
            text=True,
            timeout=timeout_s,
            check=False,
        )
    except subprocess.TimeoutExpired:
        return f"no frame within {timeout_s:g} s"
    except OSError as exc:
        return _short_reason(f"{type(exc).__name__}: {exc}")
    if done.returncode == 0:
        return None
    if done.returncode < 0:
        return f"the probe crashed (signal {-done.returncode})"
    if done.stdout.strip():
        return _short_reason(done.stdout)
    return _short_reason(done.stderr.strip().splitlines()[-1] if done.stderr.strip() else "")


def select_gl_backend(
    backends: Sequence[str] | None = None, env: Mapping[str, str] | None = None
) -> str:
    """The first backend of ``backends`` that renders here (probed in child processes).

    Parameters
    ----------
    backends : sequence of str, optional
        ``MUJOCO_GL`` values to try in order. Default: :data:`GL_BACKENDS`, then ``"glfw"``
        if ``env`` names a display (``DISPLAY`` or ``WAYLAND_DISPLAY``).
    env : mapping, optional
        Environment of the probes (default: this process's).

    Raises
    ------
    RenderError
        If none works: one line with each backend's failure and the packages to install.
    """
    env = os.environ if env is None else env
    if backends is None:
        display = env.get("DISPLAY") or env.get("WAYLAND_DISPLAY")
        backends = (*GL_BACKENDS, _DISPLAY_BACKEND) if display else GL_BACKENDS
    failures = []
    for backend in backends:
        reason = probe_gl_backend(backend, env)
        if reason is None:
            return backend
        failures.append(f"{backend}: {reason}")
    hint = _install_hint(backends)
    raise RenderError(
        f"no OpenGL backend for offscreen rendering (MUJOCO_GL unset; {_tried(failures)})"
        + (f"; {hint}" if hint else "")
    )


def _context_module() -> ModuleType:
    """MuJoCo's module whose ``GLContext`` ``mujoco.Renderer`` instantiates."""
    module: ModuleType = sys.modules[mujoco.Renderer.__module__].gl_context
    return module


def _bind(backend: str) -> None:
    """Make ``mujoco.Renderer`` create ``backend`` contexts in this process.

    MuJoCo binds its context class when ``mujoco`` is imported; with another class bound, the
    context module is re-read with ``MUJOCO_GL=backend``. PyOpenGL's platform cannot change
    once EGL or OSMesa has loaded, so switching away from those is refused.
    """
    module = _context_module()
    bound = getattr(module, "GLContext", None)
    bound_name = getattr(bound, "__module__", "").rpartition(".")[2]
    if bound_name == backend:
        return
    if bound_name in GL_PACKAGES:
        raise RenderError(
            f"MuJoCo was imported with the {bound_name} backend and cannot switch to {backend} "
            f"in this process; set MUJOCO_GL={backend} before importing mujoco"
        )
    os.environ["MUJOCO_GL"] = backend
    importlib.reload(module)


def _choose() -> _Choice:
    user = os.environ.get("MUJOCO_GL", "").strip().lower()
    if user:
        origin = "set in the environment"
        if user in ("disable", "disabled", "off", "false", "0"):
            return _Choice(None, origin, f"MUJOCO_GL={user!r} ({origin}) disables rendering")
        try:
            if user in (*GL_BACKENDS, _DISPLAY_BACKEND):
                _bind(user)
        except RenderError as exc:
            return _Choice(None, origin, str(exc))
        return _Choice(user, origin)
    origin = "chosen by selfright"
    try:
        backend = select_gl_backend()
        os.environ["MUJOCO_GL"] = backend  # child processes inherit the working choice
        _bind(backend)
    except RenderError as exc:
        return _Choice(None, origin, str(exc))
    return _Choice(backend, origin)


def gl_backend() -> str:
    """The OpenGL backend this process renders with (a ``MUJOCO_GL`` value, e.g. ``"egl"``).

    Chosen on the first call, as the module docstring describes, and cached for the process.

    Raises
    ------
    RenderError
        If no backend works (the same one-line message on every call).
    """
    global _choice
    with _choice_lock:
        if _choice is None:
            _choice = _choose()
        choice = _choice
    if choice.backend is None:
        raise RenderError(choice.error)
    return choice.backend


def _renderer(model: mujoco.MjModel, height: int, width: int) -> mujoco.Renderer:
    """A ``mujoco.Renderer`` on the chosen backend, or a one-line :class:`RenderError`."""
    backend = gl_backend()
    try:
        return mujoco.Renderer(model, height, width)
    except Exception as exc:  # noqa: BLE001 - any backend failure means "no GL here"
        origin = _choice.origin if _choice is not None else "set in the environment"
        advice = [_install_hint([backend])]
        if origin == "set in the environment":
            advice.append("or unset MUJOCO_GL to let selfright choose")
        raise RenderError(
            f"cannot create an OpenGL context with MUJOCO_GL={backend!r} ({origin}): "
            + _short_reason(f"{type(exc).__name__}: {exc}")
            + "".join(f"; {a}" for a in advice if a)
        ) from exc


def check_gl() -> str | None:
    """Why offscreen rendering is impossible here (one line), or None if a context works."""
    model = mujoco.MjModel.from_xml_string(_TINY_MODEL)
    try:
        renderer = _renderer(model, 16, 16)
    except RenderError as exc:
        return str(exc)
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


def ground_tilt(ground: Ground) -> np.ndarray:
    """The rotation (3, 3) that takes the ground's frame to the true world frame: it turns
    the slope's gravity :meth:`~selfright.geometry.ground.Ground.gravity` to straight down,
    so that a rendering shows the ground tilted by its slope (docs/terrain.md). The identity
    on level ground.

    Parameters
    ----------
    ground : Ground
    """
    if ground.is_level:
        return np.eye(3)
    up = -np.asarray(ground.gravity(1.0))  # true vertical in the ground's frame, unit
    axis = np.cross(up, (0.0, 0.0, 1.0))
    axis /= np.linalg.norm(axis)
    k = np.array([[0.0, -axis[2], axis[1]], [axis[2], 0.0, -axis[0]], [-axis[1], axis[0], 0.0]])
    a = ground.slope
    return np.eye(3) + math.sin(a) * k + (1.0 - math.cos(a)) * (k @ k)


def _tilt_scene(scene: mujoco.MjvScene, tilt: np.ndarray, centre: np.ndarray) -> None:
    """Turn every geom of ``scene`` by ``tilt`` about ``centre`` (m), in place."""
    for i in range(scene.ngeom):
        g = scene.geoms[i]
        g.pos[:] = centre + tilt @ (np.asarray(g.pos) - centre)
        g.mat[:] = tilt @ np.asarray(g.mat).reshape(3, 3)


def render_frames(
    m: Morphology,
    result: TrialResult,
    *,
    times: Sequence[float] | np.ndarray | None = None,
    width: int = WIDTH,
    height: int = HEIGHT,
    options: SimOptions = DEFAULT_OPTIONS,
    segmentation: bool = False,
) -> list[np.ndarray]:
    """Render a trial's recorded poses on the backend of :func:`gl_backend`.

    Parameters
    ----------
    m : Morphology
        The morphology the trial ran on.
    result : TrialResult
    times : sequence of float or ndarray of shape (n,), optional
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
        If no OpenGL context can be created (one line: the backends tried, why each failed,
        the packages to install).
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
    renderer = _renderer(model, height, width)
    if segmentation:
        renderer.enable_segmentation_rendering()
    frames = []
    distance = 2.2 * max(m.L, m.W)
    tilt = ground_tilt(options.ground)
    try:
        for k in idx_frames:
            data.qpos[:] = result.qpos[k]
            mujoco.mj_kinematics(model, data)
            mujoco.mj_comPos(model, data)
            lookat = np.array([*data.subtree_com[body][:2], 0.03])
            cam = _camera(model, lookat, distance)
            renderer.update_scene(data, camera=cam)
            if not options.ground.is_level:  # the trial runs in the ground's frame
                _tilt_scene(renderer.scene, tilt, lookat)
            frames.append(renderer.render().copy())
    finally:
        renderer.close()
    return frames


def frame_strip(frames: Sequence[np.ndarray], gap: int = 4) -> np.ndarray:
    """Frames side by side with white gaps, for the report, shape (h, n*w + (n-1)*gap, 3).

    Parameters
    ----------
    frames : sequence of ndarray
        n >= 1 RGB images, each of shape (h, w, 3) uint8, all of the same height h.
    gap : int
        Width (pixels) of the white gap between neighbours, >= 0.
    """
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


FRAME_EVENTS = ("start", "rise", "vertical", "impact", "rest")
"""The events of a trial that a frame strip shows (:func:`event_times`)."""


def event_times(result: TrialResult) -> dict[str, float]:
    """The times (s, on the series' clock) of a trial's events, for a frame strip.

    In the order of :data:`FRAME_EVENTS`, from the trial's metrics (docs/trials.md): ``start``,
    the opening start; ``rise``, halfway from it to vertical (the opening's middle when the
    body never passes vertical); ``vertical``, the first pass of theta_body through 0
    (``t_vertical``); ``impact``, the end of the fall, ``t_vertical + t_fall`` (theta_body at
    85 deg, the shell landing); ``rest``, the last recorded time. An event the trial does not
    reach is left out.

    Parameters
    ----------
    result : TrialResult
        The trial; its ``series`` and ``metrics``.

    Returns
    -------
    dict of str to float
        Event name to time (s), each within the recorded times.
    """
    t, metrics = result.series.t, result.metrics
    t0 = min(max(float(result.series.t_open_start), float(t[0])), float(t[-1]))
    t_vert = metrics.t_vertical
    rise_end = t_vert if t_vert is not None else float(result.series.t_open_end)
    times = {"start": t0, "rise": t0 + 0.5 * (rise_end - t0)}
    if t_vert is not None:
        times["vertical"] = float(t_vert)
        if metrics.t_fall is not None:
            times["impact"] = float(t_vert) + float(metrics.t_fall)
    times["rest"] = float(t[-1])
    return {name: min(max(x, float(t[0])), float(t[-1])) for name, x in times.items()}


def _check_target(path: Path, suffix: str) -> Path:
    path = Path(path)
    if path.suffix.lower() != suffix:
        raise InputError(f"output file {str(path)!r} must end in {suffix}")
    if not path.parent.is_dir():
        raise InputError(f"folder of {str(path)!r} does not exist")
    return path


def write_png(path: str | Path, image: np.ndarray) -> Path:
    """Write an RGB image as PNG, atomically.

    Parameters
    ----------
    path : str or path
        Output ``.png`` file; its folder must exist.
    image : ndarray, shape (h, w, 3)
        RGB pixels, converted to uint8.

    Returns
    -------
    Path
        ``path``.

    Raises
    ------
    RenderError
        If imageio (the ``video`` extra) is not installed.
    """
    try:
        import imageio.v3 as iio
    except ModuleNotFoundError:
        raise RenderError(
            "PNG frames need the 'video' extra: pip install 'selfright[video]'"
        ) from None

    path = _check_target(Path(path), ".png")
    with staged(path) as tmp:
        iio.imwrite(tmp, np.asarray(image, dtype=np.uint8), extension=".png")
    return path


def video_times(result: TrialResult, fps: float = 50.0, speed: float = 1.0) -> np.ndarray:
    """Times (s) of the video frames of a trial played at ``speed`` times real time.

    Parameters
    ----------
    result : TrialResult
        The trial; its recorded times ``result.series.t`` span the video.
    fps : float
        Video frame rate (frames/s), in [1, 240].
    speed : float
        Playback speed relative to real time, in [0.01, 100].

    Returns
    -------
    ndarray, shape (n_frames,)
        From the first recorded time to the last, ``speed / fps`` apart.
    """
    fps = check_range("fps", fps, 1.0, 240.0, unit="frames/s")
    speed = check_range("speed", speed, 0.01, 100.0)
    t = result.series.t
    return np.arange(t[0], t[-1] + 1e-12, speed / fps)


def write_video(
    path: str | Path,
    m: Morphology | Robot,
    result: TrialResult,
    *,
    fps: float = 50.0,
    speed: float = 1.0,
    width: int = WIDTH,
    height: int = HEIGHT,
    options: SimOptions = DEFAULT_OPTIONS,
) -> Path:
    """Render a trial to an MP4 video (H.264, yuv420p), atomically.

    Parameters
    ----------
    path : str or path
        Output ``.mp4`` file; its folder must exist.
    m : Morphology or Robot
        The morphology the trial ran on, or any robot's description (an assembly's,
        rendered by :func:`selfright.sim.render_robot.render_robot_frames`).
    result : TrialResult
    fps : float
        Video frame rate (frames/s), in [1, 240].
    speed : float
        Playback speed relative to real time (0.25 = four times slower), in [0.01, 100].
    width, height : int
        Pixels, at most 1280 x 960; even numbers are best for H.264 (odd ones are rounded up
        by the encoder).
    options : SimOptions
        The options the trial ran with.

    Returns
    -------
    Path
        ``path``.
    """
    try:
        import imageio.v2 as iio
        import imageio_ffmpeg  # noqa: F401 - the encoder behind the FFMPEG writer
    except ModuleNotFoundError:
        raise RenderError(
            "video output needs the 'video' extra: pip install 'selfright[video]'"
        ) from None

    path = _check_target(Path(path), ".mp4")
    times = video_times(result, fps, speed)
    if isinstance(m, Morphology):
        frames = render_frames(m, result, times=times, width=width, height=height, options=options)
    else:
        from selfright.sim.render_robot import render_robot_frames

        frames = render_robot_frames(
            m, result, list(times), width=width, height=height, options=options
        )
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
