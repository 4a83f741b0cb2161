"""Offscreen rendering: backend choice, a real frame, the robot visible in it, a real MP4.

Tests that render take the ``gl_backend`` fixture (tests/conftest.py): in CI they fail when no
backend works, elsewhere they skip with the reason. The forced failures below run in child
processes whose environment sets ``PYOPENGL_PLATFORM`` to a platform that does not exist:
MuJoCo's EGL and OSMesa modules then refuse to load, as they would with the libraries missing,
and GLFW is not tried because the environment names no display.
"""

import json
import math
import os
import subprocess
import sys

import mujoco
import numpy as np
import pytest

from selfright import presets
from selfright.sim import render
from selfright.sim import rollout as R
from selfright.sim.model import ModelIndex, build_model
from selfright.sim.trial import TrialSpec
from selfright.trials import analysis as trial
from selfright.trials.spec import Variation

DEG = math.pi / 180.0
ROBOT = presets.get("robot-83g")
PACKAGES = ("libegl1", "libgl1-mesa-dri", "libosmesa6")


def _env(**changes):
    """This process's environment without a display or ``MUJOCO_GL``, with ``changes``."""
    env = {
        k: v
        for k, v in os.environ.items()
        if k not in ("MUJOCO_GL", "PYOPENGL_PLATFORM", "DISPLAY", "WAYLAND_DISPLAY")
    }
    env.update(changes)
    return env


NO_GL_ENV = _env(PYOPENGL_PLATFORM="no-such-platform")
"""An environment in which every backend fails."""


@pytest.fixture(scope="module")
def trial_result():
    spec = TrialSpec(60 * DEG, 60 * DEG, 125 * DEG, 125 * DEG, 0, Variation.none(), 0.6)
    return R.run_trials(ROBOT, [spec])[0]


def test_rendered_frame_shows_the_robot(gl_backend, trial_result):
    t = [0.0, 0.45]
    frames = render.render_frames(ROBOT, trial_result, times=t, width=160, height=120)
    ids = render.render_frames(
        ROBOT, trial_result, times=t, width=160, height=120, segmentation=True
    )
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


def test_png_and_strip(gl_backend, trial_result, tmp_path):
    frames = render.render_frames(ROBOT, trial_result, times=[0.0, 0.3, 0.6], width=96, height=64)
    strip = render.frame_strip(frames, gap=4)
    assert strip.shape == (64, 3 * 96 + 2 * 4, 3)
    path = render.write_png(tmp_path / "strip.png", strip)
    import imageio.v3 as iio

    assert np.array_equal(iio.imread(path), strip)
    assert sorted(p.name for p in tmp_path.iterdir()) == ["strip.png"]


def test_mp4_video(gl_backend, trial_result, tmp_path):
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


# ---------------------------------------------------------------------------------------------
# Choosing the OpenGL backend


def test_selection_returns_the_first_backend_that_renders(gl_backend):
    env = _env()
    chosen = render.select_gl_backend(env=env)
    assert chosen in render.GL_BACKENDS
    assert render.probe_gl_backend(chosen, env) is None
    # Nothing earlier in the order works here, so the order EGL, then OSMesa is kept.
    earlier = render.GL_BACKENDS[: render.GL_BACKENDS.index(chosen)]
    assert all(render.probe_gl_backend(b, env) is not None for b in earlier)


def test_selection_falls_back_to_osmesa_when_egl_fails(gl_unavailable):
    osmesa = render.probe_gl_backend("osmesa", _env())
    if osmesa is not None:
        gl_unavailable(f"no fallback to test: osmesa failed: {osmesa} (Debian package libosmesa6)")
    # glvnd's libEGL (Debian libegl1) finds no vendor library, so EGL fails to initialise.
    env = _env(__EGL_VENDOR_LIBRARY_FILENAMES=os.devnull)
    reason = render.probe_gl_backend("egl", env)
    if reason is None:
        pytest.skip("this libEGL ignores __EGL_VENDOR_LIBRARY_FILENAMES")
    assert "\n" not in reason and len(reason) <= 140
    assert render.select_gl_backend(env=env) == "osmesa"


def test_no_working_backend_is_one_line_naming_the_backends_and_packages():
    with pytest.raises(render.RenderError) as caught:
        render.select_gl_backend(env=NO_GL_ENV)
    message = str(caught.value)
    assert "\n" not in message
    assert message.startswith("no OpenGL backend for offscreen rendering (MUJOCO_GL unset;")
    assert "egl: " in message and "osmesa: " in message
    assert message.count("PYOPENGL_PLATFORM") == 2  # each backend's own reason is kept
    assert all(p in message for p in PACKAGES)


def _run_python(code, env):
    return subprocess.run(
        [sys.executable, "-c", code], env=env, capture_output=True, text=True, timeout=120
    )


def test_without_a_backend_rendering_raises_the_one_line_error():
    code = "from selfright.sim import render\nprint(render.check_gl())\nrender.gl_backend()\n"
    proc = _run_python(code, NO_GL_ENV)
    assert proc.returncode == 1
    first = proc.stdout.strip()
    assert "\n" not in first and first.startswith("no OpenGL backend")
    assert all(p in first for p in PACKAGES)
    assert proc.stderr.strip().splitlines()[-1] == f"selfright.sim.render.RenderError: {first}"


def test_a_failing_user_set_backend_is_reported_as_set_by_the_user():
    env = dict(NO_GL_ENV, MUJOCO_GL="osmesa")
    proc = _run_python("from selfright.sim import render\nprint(render.check_gl())", env)
    assert proc.returncode == 0, proc.stderr
    message = proc.stdout.strip()
    assert "\n" not in message
    assert message.startswith("cannot create an OpenGL context with MUJOCO_GL='osmesa'")
    assert "(set in the environment)" in message and "libosmesa6" in message
    assert "unset MUJOCO_GL" in message


def test_a_working_user_set_backend_is_used_without_probing(gl_backend):
    env = _env(MUJOCO_GL=gl_backend)
    code = (
        "from selfright.sim import render\n"
        "render.probe_gl_backend = None  # a probe would fail here\n"
        "print(render.gl_backend(), render.check_gl())\n"
    )
    proc = _run_python(code, env)
    assert proc.returncode == 0, proc.stderr
    assert proc.stdout.split() == [gl_backend, "None"]


def test_auto_selection_in_a_fresh_process_renders_and_exports_its_choice(gl_backend):
    code = (
        "import os\n"
        "from selfright.sim import render\n"
        "print(render.gl_backend(), render.check_gl(), os.environ['MUJOCO_GL'])\n"
    )
    proc = _run_python(code, _env())
    assert proc.returncode == 0, proc.stderr
    chosen, reason, exported = proc.stdout.split()
    assert chosen in render.GL_BACKENDS and reason == "None" and exported == chosen


# ---------------------------------------------------------------------------------------------
# `selfright simulate` with and without a backend

SIMULATE = [
    sys.executable,
    "-m",
    "selfright",
    "simulate",
    "--preset",
    "robot-83g",
    "--duration-s",
    "0.3",
    "--no-variation",
    "--theta-wing-deg",
    "50",
    "--omega-wing-deg-s",
    "125",
]


def test_simulate_without_a_backend_still_writes_the_markers_and_metrics(tmp_path):
    outputs = ["--video", "v.mp4", "--png", "f.png", "--markers-csv", "m.csv", "--json"]
    proc = subprocess.run(
        [*SIMULATE, *outputs],
        cwd=tmp_path,
        env=NO_GL_ENV,
        capture_output=True,
        text=True,
        timeout=300,
    )
    assert proc.returncode == 2, proc.stderr
    error = proc.stderr.strip()
    assert "\n" not in error and error.startswith("error: no OpenGL backend")
    assert all(p in error for p in PACKAGES)
    doc = json.loads(proc.stdout)
    assert tuple(doc) == (*trial.JSON_KEYS, "gl_backend")
    assert doc["gl_backend"] is None and doc["outcome"] in trial.OUTCOMES
    assert sorted(p.name for p in tmp_path.iterdir()) == ["m.csv", "m.markers.json"]
    assert (tmp_path / "m.csv").read_text().count("\n") > 10


def test_simulate_names_its_backend_in_the_json(gl_backend, tmp_path):
    proc = subprocess.run(
        [*SIMULATE, "--png", "f.png", "--json"],
        cwd=tmp_path,
        env=_env(MUJOCO_GL=gl_backend),
        capture_output=True,
        text=True,
        timeout=300,
    )
    assert proc.returncode == 0, proc.stderr
    doc = json.loads(proc.stdout)
    assert tuple(doc) == (*trial.JSON_KEYS, "gl_backend") and doc["gl_backend"] == gl_backend
    assert (tmp_path / "f.png").read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"


# ---------------------------------------------------------------------------------------------
# The report's frame strip (`selfright reproduce`)

STRIP = (
    "import pathlib, sys\n"
    "from selfright import presets\n"
    "from selfright.report.reproduce import _frame_strip\n"
    "from selfright.sim.rollout import run_trials\n"
    "from selfright.sim.trial import TrialSpec\n"
    "from selfright.trials.spec import Variation\n"
    "m = presets.get('robot-83g')\n"
    "spec = TrialSpec(1.0, 1.0, 2.0, 2.0, 0, Variation.none(), 0.2)\n"
    "print(repr(_frame_strip(pathlib.Path(sys.argv[1]), m, run_trials(m, [spec])[0], 'x')))\n"
)


def _strip(tmp_path, env):
    proc = subprocess.run(
        [sys.executable, "-c", STRIP, str(tmp_path)],
        env=env,
        capture_output=True,
        text=True,
        timeout=300,
    )
    assert proc.returncode == 0, proc.stderr
    return eval(proc.stdout)  # the repr of a str or of a (str, str) tuple


def test_report_frame_strip_names_its_backend(gl_backend, tmp_path):
    fname, caption = _strip(tmp_path, _env(MUJOCO_GL=gl_backend))
    assert fname == "sim_frames.png" and caption.endswith(f"(OpenGL backend {gl_backend})")
    assert [p.name for p in tmp_path.iterdir()] == ["sim_frames.png"]


def test_report_without_a_backend_gets_the_reason_instead_of_the_strip(tmp_path):
    reason = _strip(tmp_path, NO_GL_ENV)
    assert isinstance(reason, str) and "\n" not in reason
    assert reason.startswith("no OpenGL backend") and all(p in reason for p in PACKAGES)
    assert list(tmp_path.iterdir()) == []


def test_ground_tilt_turns_the_slope_gravity_straight_down():
    from selfright.geometry.ground import Ground

    assert np.array_equal(render.ground_tilt(Ground()), np.eye(3))
    for slope_deg, dir_deg in ((20.0, 0.0), (20.0, 90.0), (35.0, 180.0), (10.0, 247.0)):
        ground = Ground(slope=math.radians(slope_deg), slope_dir=math.radians(dir_deg))
        r = render.ground_tilt(ground)
        assert np.allclose(r @ r.T, np.eye(3)) and np.isclose(np.linalg.det(r), 1.0)
        assert np.allclose(r @ np.asarray(ground.gravity(1.0)), (0.0, 0.0, -1.0))
        downhill = np.array([*ground.downhill, 0.0])
        assert np.isclose((r @ downhill)[2], -math.sin(ground.slope))  # downhill points down
        assert np.isclose((r @ (0.0, 0.0, 1.0))[2], math.cos(ground.slope))


def test_a_slope_renders_its_ground_tilted(gl_backend):
    from selfright.geometry.ground import Ground
    from selfright.sim.model import SimOptions

    m = presets.get("robot-83g")
    spec = TrialSpec(1.0, 1.0, 2.0, 2.0, 0, Variation.none(), 0.3)
    frames = {}
    for name, ground in (("level", Ground()), ("slope", Ground(slope=math.radians(25.0)))):
        options = SimOptions(ground=ground)
        result = R.run_trials(m, [spec], options=options)[0]
        frames[name] = render.render_frames(
            m, result, times=[0.0], width=64, height=48, options=options
        )[0]
    assert frames["level"].shape == frames["slope"].shape
    assert not np.array_equal(frames["level"], frames["slope"])
