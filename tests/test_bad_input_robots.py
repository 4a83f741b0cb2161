"""Bad robot files at the command line (docs/robots.md): one line naming the key, exit 2, no file.

Each kind is a robot file that ``simulate --assembly`` must refuse before any trial runs: an
actuator on a fixed part or on a variable that moves no joint, an assembly without a base part,
a coupling cycle, a mesh that CoACD cannot decompose, a loop naming no part, and an MJCF joint
that the description cannot hold. As in tests/test_bad_input_values.py, the listing of the
test's folder, hidden files included, is the same before and after.
"""

from __future__ import annotations

from pathlib import Path

import pytest
from bad_input import assert_one_error_line, listing
from test_robot import _BASE
from typer.testing import CliRunner

from selfright.cli.app import app

runner = CliRunner()

GOOD = _BASE  # a good two-flap box robot (tests/test_robot.py)

PLATE = "v 0 0 0\nv 0.1 0 0\nv 0.1 0.1 0\nv 0 0.1 0\nf 1 2 3\nf 1 3 4\nf 1 3 2\nf 1 4 3\n"

MJCF = """<mujoco><worldbody><body name="base"><freejoint/>
<geom type="box" size="0.05 0.025 0.01" mass="0.08"/>
<body name="flap"><joint name="slider" type="slide" axis="1 0 0"/>
<geom type="box" size="0.01 0.01 0.001" mass="0.005"/></body></body></worldbody></mujoco>
"""

CYCLE = (
    '[variables.c]\ncoupled_to = "d"\n[variables.d]\ncoupled_to = "c"\n'
    '[[part]]\nname = "x"\nbox = {size = [0.01, 0.01, 0.01]}\nmass_kg = 0.001\n'
    'joints = [{axis = [1, 0, 0], variable = "c"}, {axis = [0, 1, 0], variable = "d"}]\n'
)

KINDS: dict[str, tuple[str, str]] = {
    "actuator on a fixed part": (
        GOOD + "[servo.body]\nkp_n_m_per_rad = 1.0\ntorque_max_n_m = 0.1\n",
        "servo.body: part 'body' is fixed (it has no joint)",
    ),
    "actuator on a variable that moves no joint": (
        GOOD.replace("[servo.b]", "[servo.q]"),
        "servo.q: no joint variable 'q'",
    ),
    "actuator on a joint of scale 0": (
        GOOD.replace('variable = "a"}', 'variable = "a", scale = 0.0}'),
        "servo.a: the first joint of 'a' must have scale 1",
    ),
    "assembly without a base part": (
        GOOD.replace(
            "mass_kg = 0.08\n", 'mass_kg = 0.08\njoint = {axis = [0, 0, 1], variable = "z"}\n'
        ),
        "part: an assembly needs a base part",
    ),
    "coupling cycle": (GOOD + CYCLE, "coupling cycle"),
    "mesh CoACD cannot decompose": (
        GOOD + '[[part]]\nname = "plate"\nmesh = "plate.obj"\nmass_kg = 0.001\n'
        'com = [0.05, 0.05, 0]\ncollision = "decompose"\n',
        "part 'plate' collision",
    ),
    "loop naming no part": (
        GOOD + '[[loop]]\nbody1 = "wa"\nbody2 = "nosuch"\nanchor = [0, 0, 0]\n',
        "loop 1 body2 = 'nosuch' names no part",
    ),
    "decompose table without decompose": (
        GOOD.replace("mass_kg = 0.08\n", "mass_kg = 0.08\ndecompose = {threshold = 0.1}\n"),
        "part 'body' decompose must be a table",
    ),
    "MJCF joint the description cannot hold": (
        '[source]\nmjcf = "robot.xml"\n[trial]\nleft = "slider"\nright = "slider"\n',
        "source.mjcf joint 'slider': only hinge joints are taken",
    ),
    "MJCF source that does not exist": (
        '[source]\nmjcf = "none.xml"\n[trial]\nleft = "a"\nright = "b"\n',
        "source.mjcf",
    ),
}


@pytest.mark.parametrize("kind", list(KINDS))
def test_a_bad_robot_file_exits_2_with_one_line_and_leaves_no_file(tmp_path, monkeypatch, kind):
    text, fragment = KINDS[kind]
    folder = tmp_path / "work"
    folder.mkdir()
    monkeypatch.chdir(folder)
    monkeypatch.setenv("XDG_CACHE_HOME", str(tmp_path / "cache"))
    (folder / "plate.obj").write_text(PLATE)
    (folder / "robot.xml").write_text(MJCF)
    (folder / "robot.toml").write_text(text)
    before = listing(folder)
    args = ["simulate", "--assembly", "robot.toml", "--theta-wing-deg", "30"]
    res = runner.invoke(app, [*args, "--omega-wing-deg-s", "100", "--json"])
    assert_one_error_line(res.exit_code, res.stderr, fragment)
    assert res.stdout == "", res.stdout
    assert listing(folder) == before
    assert not (tmp_path / "cache").exists()


def test_the_good_robot_file_simulates(tmp_path, monkeypatch):
    """The fixture without its bad edit runs, so each refusal is the edit's."""
    monkeypatch.chdir(tmp_path)
    Path("robot.toml").write_text(GOOD)
    args = ["simulate", "--assembly", "robot.toml", "--theta-wing-deg", "30"]
    res = runner.invoke(app, [*args, "--omega-wing-deg-s", "100", "--json"])
    assert res.exit_code == 0, res.stderr
