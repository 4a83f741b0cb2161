"""MJCF and URDF files as a robot's source (selfright.sim.robot_mjcf, docs/robots.md)."""

from __future__ import annotations

import json
import math
from pathlib import Path

import numpy as np
import pytest
from typer.testing import CliRunner

from selfright import presets
from selfright.cli.app import app
from selfright.errors import InputError
from selfright.geometry.assembly import inertia_tensor
from selfright.sim.model import build_model
from selfright.sim.robot_mjcf import load_robot, robot_of_mjcf
from selfright.sim.rollout import run_trials
from selfright.sim.trial import TrialSpec

# A box base and two flaps hinged on its back edges (axes along -y), each driven by a
# position actuator: the study's two-wing robot reduced to boxes.
MJCF = """
<mujoco model="flaps">
  <worldbody>
    <geom name="floor" type="plane" size="1 1 0.1"/>
    <body name="base" pos="0 0 0.1">
      <freejoint/>
      <geom name="base_box" type="box" size="0.05 0.025 0.01" pos="-0.05 0 0.01" mass="0.08"/>
      <body name="flap_left">
        <joint name="hinge_left" type="hinge" axis="0 -1 0" pos="0 0.015 0.02"
               range="0 1.5708" damping="0.002"/>
        <geom name="flap_left" type="box" size="0.025 0.01 0.001" pos="-0.03 0.015 0.021"
              mass="0.005"/>
      </body>
      <body name="flap_right">
        <joint name="hinge_right" type="hinge" axis="0 -1 0" pos="0 -0.015 0.02"
               range="0 1.5708" damping="0.002"/>
        <geom name="flap_right" type="box" size="0.025 0.01 0.001" pos="-0.03 -0.015 0.021"
              mass="0.005"/>
      </body>
    </body>
  </worldbody>
  <actuator>
    <position name="left" joint="hinge_left" kp="1" forcerange="-0.1 0.1" ctrlrange="0 1.5708"/>
    <position name="right" joint="hinge_right" kp="1" forcerange="-0.1 0.1" ctrlrange="0 1.5708"/>
  </actuator>
</mujoco>
"""

_BOX_INERTIA = "ixx='{}' iyy='{}' izz='{}' ixy='0' ixz='0' iyz='0'"


def _inertia(m: float, size: tuple[float, float, float]) -> str:
    x, y, z = (2 * s for s in size)
    return _BOX_INERTIA.format(
        m * (y * y + z * z) / 12, m * (x * x + z * z) / 12, m * (x * x + y * y) / 12
    )


def _urdf_link(name: str, mass: float, xyz: str, size: tuple[float, float, float]) -> str:
    box = " ".join(str(2 * s) for s in size)
    return f"""
  <link name="{name}">
    <inertial><origin xyz="{xyz}"/><mass value="{mass}"/><inertia {_inertia(mass, size)}/></inertial>
    <collision><origin xyz="{xyz}"/><geometry><box size="{box}"/></geometry></collision>
  </link>"""


URDF = (
    '<robot name="flaps">'
    + _urdf_link("base", 0.08, "-0.05 0 0.01", (0.05, 0.025, 0.01))
    + _urdf_link("flap_left", 0.005, "-0.03 0 0.001", (0.025, 0.01, 0.001))
    + _urdf_link("flap_right", 0.005, "-0.03 0 0.001", (0.025, 0.01, 0.001))
    + "".join(
        f"""
  <joint name="hinge_{side}" type="revolute">
    <parent link="base"/><child link="flap_{side}"/>
    <origin xyz="0 {y} 0.02"/><axis xyz="0 -1 0"/>
    <limit lower="0" upper="1.5708" effort="0.1" velocity="10"/>
  </joint>"""
        for side, y in (("left", 0.015), ("right", -0.015))
    )
    + "\n</robot>\n"
)


def _files(tmp_path: Path) -> tuple[Path, Path]:
    (tmp_path / "flaps.xml").write_text(MJCF)
    (tmp_path / "flaps.urdf").write_text(URDF)
    (tmp_path / "robot.toml").write_text(
        '[source]\nmjcf = "flaps.xml"\n[trial]\nleft = "left"\nright = "hinge_right"\n'
    )
    (tmp_path / "urdf.toml").write_text(
        '[source]\nurdf = "flaps.urdf"\n[trial]\nleft = "hinge_left"\nright = "hinge_right"\n'
        "[contact]\nfriction = 1.0\n"
        + "".join(
            f"[servo.hinge_{s}]\nkp_n_m_per_rad = 1.0\ntorque_max_n_m = 0.1\n"
            for s in ("left", "right")
        )
    )
    return tmp_path / "robot.toml", tmp_path / "urdf.toml"


def test_an_mjcf_robot_runs_a_trial_end_to_end(tmp_path):
    path, _ = _files(tmp_path)
    robot, variation = load_robot(path)
    assert variation is None
    assert [link.name for link in robot.links] == ["base", "flap_left", "flap_right"]
    assert robot.openings == ("left", "right")
    assert robot.contact_geoms == ("base_box", "flap_left", "flap_right")
    assert [g.kind for link in robot.links for g in link.geoms] == ["box"] * 3
    model = build_model(robot)
    assert model.geom("ground").id == 0 and model.nu == 2
    assert model.sensor("touch_flap_left").id > 0 and model.sensor("torque_left").id > 0
    spec = TrialSpec(1.3, 1.3, 2.0, 2.0, 1, presets.ASSUMED_VARIATION, 1.0)
    (result,) = run_trials(robot, [spec])
    assert result.error is None
    assert np.all(np.isfinite(result.qpos))
    assert result.wing_angle[:, 0].max() > 0.3  # the left actuator opened its flap
    assert result.metrics.to_json()["outcome"] in ("success", "failure")


def test_a_urdf_of_the_same_robot_gives_the_same_masses(tmp_path):
    mjcf, urdf = _files(tmp_path)
    a, _ = load_robot(mjcf)
    b, _ = load_robot(urdf)
    for la, lb in zip(a.links[1:], b.links[1:], strict=True):
        assert la.inertial.mass == pytest.approx(lb.inertial.mass, rel=1e-12)
        # Frames differ (a URDF link's is at its joint): compare in the base's frame.
        np.testing.assert_allclose(la.pos + la.inertial.com, lb.pos + lb.inertial.com, atol=1e-12)
        np.testing.assert_allclose(la.pos + la.joints[0].pos, lb.pos + lb.joints[0].pos, atol=1e-12)
    assert a.base.inertial.mass == b.base.inertial.mass
    ma, mb = build_model(a), build_model(b)
    np.testing.assert_allclose(ma.body_mass, mb.body_mass, rtol=1e-12)
    for la, lb in zip(a.links, b.links, strict=True):
        ia, ib = (inertia_tensor(link.inertial.inertia) for link in (la, lb))
        np.testing.assert_allclose(ia, ib, rtol=1e-9, atol=1e-15)
    assert [s.kp for s in b.servos] == [1.0, 1.0]
    assert b.friction == 1.0


def test_the_cli_simulates_an_mjcf_robot(tmp_path):
    path, _ = _files(tmp_path)
    args = ["simulate", "--assembly", str(path), "--theta-wing-deg", "60"]
    out = CliRunner().invoke(app, [*args, "--omega-wing-deg-s", "120", "--json"])
    assert out.exit_code == 0, out.output
    assert json.loads(out.stdout)["outcome"] in ("success", "failure", "error")


@pytest.mark.parametrize(
    ("edit", "fragment"),
    [
        (
            lambda t: t.replace(
                'type="hinge" axis="0 -1 0" pos="0 0.015', 'type="slide" axis="0 -1 0" pos="0 0.015'
            ),
            "joint 'hinge_left': only hinge",
        ),
        (
            lambda t: t.replace(
                '<position name="left" joint="hinge_left" kp="1"',
                '<motor name="left" joint="hinge_left"',
            ),
            "actuator 'left': only position",
        ),
        (
            lambda t: t.replace("<freejoint/>", '<joint name="slider" type="slide"/>'),
            "body 'base': the base may carry only a free joint",
        ),
    ],
)
def test_what_the_description_cannot_hold_is_one_line(tmp_path, edit, fragment):
    (tmp_path / "x.xml").write_text(edit(MJCF))
    with pytest.raises(InputError) as info:
        robot_of_mjcf(tmp_path / "x.xml", ("left", "right"))
    assert fragment in str(info.value) and "\n" not in str(info.value)


def test_an_opening_without_an_actuator_names_the_servo_table(tmp_path):
    _, urdf = _files(tmp_path)
    with pytest.raises(InputError, match=r"^trial.left = 'hinge_left' names no actuator"):
        robot_of_mjcf(tmp_path / "flaps.urdf", ("hinge_left", "hinge_right"))
    robot = robot_of_mjcf(tmp_path / "flaps.xml", ("left", "right"))
    assert [s.torque_max for s in robot.servos] == [0.1, 0.1]  # the actuators' force ranges
    unlimited = MJCF.replace(' forcerange="-0.1 0.1"', "")
    (tmp_path / "free.xml").write_text(unlimited)
    robot = robot_of_mjcf(tmp_path / "free.xml", ("left", "right"))
    assert all(math.isinf(s.torque_max) for s in robot.servos)
    assert build_model(robot).actuator_forcelimited.tolist() == [0, 0]
