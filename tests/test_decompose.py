"""Convex decomposition of a part's mesh (selfright.geometry.decompose, docs/robots.md).

A U-channel's convex hull is a filled block. A ball dropped into the channel rests on its inner
floor when the channel collides through CoACD's pieces, and on top of the block through its
hull; on flat ground the two rest at the same height (the lowest point of any shape is a hull
vertex). The CoACD runs are small (three pieces, low resolution) and take about a second.
"""

from __future__ import annotations

from pathlib import Path

import mujoco
import numpy as np
import pytest

from selfright.errors import InputError
from selfright.geometry.assembly import load_assembly
from selfright.geometry.decompose import DecomposeOptions, cache_folder, convex_pieces
from selfright.sim.model import robot_spec
from selfright.sim.robot_assembly import robot_of_assembly

coacd = pytest.importorskip("coacd", reason="CoACD is not installed (the decompose extra)")

A, T, H, L = 0.05, 0.01, 0.06, 0.1  # half-width, wall, height and length of the channel (m)
R_BALL = 0.01  # m


def u_channel() -> tuple[np.ndarray, np.ndarray]:
    """A closed U-channel, open towards +z, its floor on z = 0: vertices (m) and faces."""
    profile = np.array(
        [(-A, 0), (A, 0), (A, H), (A - T, H), (A - T, T), (-A + T, T), (-A + T, H), (-A, H)]
    )
    caps = np.array([[0, 1, 4], [0, 4, 5], [1, 2, 3], [1, 3, 4], [0, 5, 6], [0, 6, 7]])
    n = len(profile)
    ends = [np.c_[profile[:, 0], np.full(n, y), profile[:, 1]] for y in (-L / 2, L / 2)]
    faces = [*caps.tolist(), *(caps[:, ::-1] + n).tolist()]
    for i in range(n):
        j = (i + 1) % n
        faces += [[i, j + n, j], [i, i + n, j + n]]
    return np.vstack(ends), np.array(faces)


def _obj(path: Path, vertices: np.ndarray, faces: np.ndarray) -> None:
    lines = [f"v {x!r} {y!r} {z!r}" for x, y, z in vertices.tolist()]
    lines += [f"f {a + 1} {b + 1} {c + 1}" for a, b, c in faces.tolist()]
    path.write_text("\n".join(lines) + "\n")


def _robot_file(tmp_path: Path, collision: str) -> Path:
    _obj(tmp_path / "channel.obj", *u_channel())
    flap = 'box = {size = [0.01, 0.01, 0.002]}\nmass_kg = 0.001\ncollision = "none"\n'
    text = f"""
[contact]
friction = 0.8
[trial]
left = "a"
right = "b"
[servo.a]
kp_n_m_per_rad = 0.0001
torque_max_n_m = 0.001
[servo.b]
kp_n_m_per_rad = 0.0001
torque_max_n_m = 0.001
[[part]]
name = "channel"
mesh = "channel.obj"
mass_kg = 0.2
collision = "{collision}"
{"decompose = {threshold = 0.05, max_pieces = 3, resolution = 500}" if collision == "decompose" else ""}
[[part]]
name = "fa"
{flap}joint = {{axis = [0, 1, 0], variable = "a"}}
[[part]]
name = "fb"
{flap}joint = {{axis = [0, 1, 0], variable = "b"}}
"""
    path = tmp_path / f"{collision}.toml"
    path.write_text(text)
    return path


@pytest.fixture(autouse=True)
def _own_cache(tmp_path, monkeypatch):
    monkeypatch.setenv("XDG_CACHE_HOME", str(tmp_path / "cache"))


def _rest(tmp_path: Path, collision: str) -> tuple[float, float, int]:
    """The channel's and the ball's resting heights (m), the channel's geoms."""
    robot = robot_of_assembly(load_assembly(_robot_file(tmp_path, collision)))
    spec = robot_spec(robot)
    ball = spec.worldbody.add_body(name="ball", pos=[0.0, 0.0, 0.3])
    ball.add_freejoint()
    ball.explicitinertial = True
    ball.mass, ball.inertia = 0.005, [2e-7, 2e-7, 2e-7]
    # The ball touches the robot's geoms (contype 2, conaffinity 1), not the ground.
    ball.add_geom(type=mujoco.mjtGeom.mjGEOM_SPHERE, size=[R_BALL, 0, 0], contype=1, conaffinity=2)
    model = spec.compile()
    data = mujoco.MjData(model)
    data.qpos[0:3] = (0.0, 0.0, 0.001)  # the channel just above the ground, upright
    mujoco.mj_forward(model, data)
    mujoco.mj_step(model, data, 1500)
    channel = len(robot.links[0].geoms)
    return float(data.body("channel").xpos[2]), float(data.body("ball").xpos[2]), channel


def test_a_ball_rests_inside_the_decomposed_channel_and_on_its_hull(tmp_path):
    z_hull, ball_hull, n_hull = _rest(tmp_path, "hull")
    z_dec, ball_dec, n_dec = _rest(tmp_path, "decompose")
    assert n_hull == 1 and n_dec >= 3
    assert ball_hull == pytest.approx(H + R_BALL, abs=1e-3)  # on top of the filled hull
    assert ball_dec == pytest.approx(T + R_BALL, abs=1e-3)  # on the channel's inner floor
    assert z_dec == pytest.approx(z_hull, abs=2e-4)  # flat ground: the same resting height
    assert abs(z_hull) < 1e-3


def test_pieces_are_cached_by_mesh_hash(tmp_path, monkeypatch):
    v, f = u_channel()
    options = DecomposeOptions(threshold=0.05, max_pieces=3, resolution=500)
    first = convex_pieces(v, f, options, key="part 'channel' collision")
    assert len(list(cache_folder().glob("*.npz"))) == 1

    def fails(*args, **kwargs):
        raise RuntimeError("the C++ core failed")

    monkeypatch.setattr(coacd, "run_coacd", fails)
    again = convex_pieces(v, f, options, key="part 'channel' collision")
    assert len(again) == len(first)
    for a, b in zip(first, again, strict=True):
        np.testing.assert_array_equal(a, b)
    # Other parameters are another key: CoACD runs again, and its failure is one line.
    with pytest.raises(InputError, match=r"^part 'channel' collision: CoACD cannot decompose"):
        convex_pieces(v, f, DecomposeOptions(max_pieces=2), key="part 'channel' collision")


def test_a_flat_mesh_cannot_be_decomposed(tmp_path):
    v = np.array([[0, 0, 0], [1, 0, 0], [1, 1, 0], [0, 1, 0.0]])
    f = np.array([[0, 1, 2], [0, 2, 3], [0, 2, 1], [0, 3, 2]])
    with pytest.raises(InputError, match=r"^part 'plate' collision: CoACD cannot decompose"):
        convex_pieces(v, f, DecomposeOptions(), key="part 'plate' collision")


def test_without_coacd_the_part_names_the_extra(tmp_path, monkeypatch):
    import sys

    monkeypatch.setitem(sys.modules, "coacd", None)
    asm = load_assembly(_robot_file(tmp_path, "decompose"))
    with pytest.raises(InputError) as info:
        robot_of_assembly(asm)
    message = str(info.value)
    assert message.startswith("part 'channel' collision = 'decompose' needs CoACD")
    assert "selfright[decompose]" in message and "\n" not in message
