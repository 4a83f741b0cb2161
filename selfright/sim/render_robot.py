"""Offscreen frames of any robot's trial: an assembly's robot as well as the study's
(docs/robots.md, docs/simulation.md).

:func:`selfright.sim.render.render_frames` frames a morphology's robot by its length; this
module frames a robot's description by the extent of its collision points, on the same
OpenGL backend (:func:`selfright.sim.render.gl_backend`) and camera.
"""

from __future__ import annotations

from collections.abc import Sequence

import mujoco
import numpy as np

from selfright.errors import check_positive_int
from selfright.sim.model import DEFAULT_OPTIONS, SimOptions, build_model
from selfright.sim.render import _camera, _renderer, _tilt_scene, ground_tilt
from selfright.sim.robot import Robot
from selfright.sim.trial import TrialResult


def render_robot_frames(
    robot: Robot,
    result: TrialResult,
    times: Sequence[float],
    *,
    width: int = 320,
    height: int = 240,
    options: SimOptions = DEFAULT_OPTIONS,
) -> list[np.ndarray]:
    """Render a robot's trial at ``times`` (s; each picks the nearest recorded frame).

    Parameters
    ----------
    robot : Robot
        The robot the trial ran on.
    result : TrialResult
    times : sequence of float
    width, height : int
        Pixels, at most 1280 x 960.
    options : SimOptions

    Returns
    -------
    list of ndarray
        RGB images, each of shape (height, width, 3), uint8.

    Raises
    ------
    selfright.sim.render.RenderError
        If no OpenGL context can be created (one line).
    """
    width = check_positive_int("width", width, lo=16, hi=1280)
    height = check_positive_int("height", height, lo=16, hi=960)
    t = result.series.t
    idx = np.clip(np.searchsorted(t, np.asarray(times, dtype=float)), 0, len(t) - 1)
    model = build_model(robot, options)
    data = mujoco.MjData(model)
    base = mujoco.mj_name2id(model, mujoco.mjtObj.mjOBJ_BODY, robot.base.name)
    points = robot.closed_points()
    distance = 2.5 * float(np.ptp(points[:, :2], axis=0).max())
    renderer = _renderer(model, height, width)
    tilt = ground_tilt(options.ground)
    frames = []
    try:
        for k in idx:
            data.qpos[:] = result.qpos[k]
            mujoco.mj_kinematics(model, data)
            mujoco.mj_comPos(model, data)
            lookat = np.array([*data.subtree_com[base][:2], 0.03])
            renderer.update_scene(data, camera=_camera(model, lookat, distance))
            if not options.ground.is_level:  # drawn tilted, as render_frames draws it
                _tilt_scene(renderer.scene, tilt, lookat)
            frames.append(renderer.render().copy())
    finally:
        renderer.close()
    return frames
