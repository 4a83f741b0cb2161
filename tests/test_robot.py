"""The simulator's one robot description (selfright.sim.robot, docs/robots.md)."""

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
from selfright.geometry.assembly import load_assembly, posed_points
from selfright.geometry.shape import body_box_corners, shape_points
from selfright.sim.model import build_model, model_spec, robot_of, robot_spec, to_mjcf
from selfright.sim.robot_assembly import robot_of_assembly, write_assembly
from selfright.sim.rollout import run_trials
from selfright.sim.trial import TrialSpec

EXAMPLES = Path(__file__).resolve().parents[1] / "examples"
OBLIQUE = EXAMPLES / "morphologies" / "robot-83g-oblique-axis.toml"


def test_model_spec_is_the_description_built():
    m = presets.get("robot-83g")
    assert robot_spec(robot_of(m)).to_xml() == model_spec(m).to_xml()
    assert robot_of(m) is robot_of(m)  # cached: settling and models are cached by identity


def test_description_points_are_the_landscape_points():
    m = presets.get("robot-100g")
    robot = robot_of(m)
    points = robot.closed_points()
    np.testing.assert_array_equal(np.sort(points, 0), np.sort(shape_points(m, 0.0, 0.0), 0))
    np.testing.assert_array_equal(robot.geom(robot.penetration_geom).points(), body_box_corners(m))


def _trials(variation):
    deg = math.radians
    return [
        TrialSpec(deg(70), deg(70), deg(125), deg(125), 3, variation, 1.5),
        TrialSpec(deg(30), deg(72), deg(52), deg(125), 5, variation, 1.5),
    ]


@pytest.mark.parametrize("source", ["robot-83g", "oblique"])
def test_exported_assembly_simulates_bit_for_bit(tmp_path, source):
    """A preset (and an oblique-axis candidate) written as an assembly and read back gives
    the same trials, bit for bit: states, wing angles and rolls, contacts and metrics."""
    chosen = presets.read(OBLIQUE) if source == "oblique" else presets.load(source)
    path = write_assembly(robot_of(chosen.morphology), tmp_path, "robot")
    robot = robot_of_assembly(load_assembly(path))
    specs = _trials(chosen.variation)
    for a, b in zip(run_trials(chosen.morphology, specs), run_trials(robot, specs), strict=True):
        assert a.metrics.to_json() == b.metrics.to_json()
        for key in ("qpos", "wing_angle", "wing_roll", "torque", "contact"):
            np.testing.assert_array_equal(getattr(a, key), getattr(b, key))


def test_exported_assembly_poses_as_the_model(tmp_path):
    """The landscape's posing of the exported file (pitch, then the coupled roll) puts the
    wing vertices where MuJoCo's joints do."""
    import mujoco

    m = presets.read(OBLIQUE).morphology
    asm = load_assembly(write_assembly(robot_of(m), tmp_path, "robot"))
    theta = 0.6
    points = posed_points(asm, {"pitch_left": theta, "pitch_right": theta})
    model = build_model(m)
    data = mujoco.MjData(model)
    data.qpos[3] = 1.0
    for side in ("left", "right"):
        data.joint(f"pitch_{side}").qpos = theta
        data.joint(f"roll_{side}").qpos = m.roll_per_pitch * theta
    mujoco.mj_kinematics(model, data)
    n = len(asm.parts[1].vertices)
    wing = data.body("wing_left")
    expect = asm.parts[1].vertices @ wing.xmat.reshape(3, 3).T + wing.xpos - data.body("body").xpos
    np.testing.assert_allclose(points[8 : 8 + n], expect, atol=1e-12)


def test_cli_export_and_simulate_agree(tmp_path):
    runner = CliRunner()
    out = runner.invoke(app, ["presets", "--export-assembly", "robot-83g", str(tmp_path)])
    assert out.exit_code == 0, out.output
    opening = ["--theta-left-deg", "40", "--theta-right-deg", "70", "--seed", "2", "--json"]
    a = runner.invoke(app, ["simulate", "--preset", "robot-83g", *opening])
    b = runner.invoke(app, ["simulate", "--assembly", str(tmp_path / "robot-83g.toml"), *opening])
    assert a.exit_code == b.exit_code == 0, b.output
    assert json.loads(a.stdout) == json.loads(b.stdout)


def test_cli_exports_a_morphology_file(tmp_path):
    args = ["presets", "--export-assembly", "oblique", str(tmp_path), "--morphology", str(OBLIQUE)]
    out = CliRunner().invoke(app, args)
    assert out.exit_code == 0, out.output
    assert sorted(p.name for p in tmp_path.iterdir()) == [
        "oblique-wing_left.obj",
        "oblique-wing_right.obj",
        "oblique.toml",
    ]


def _write(tmp_path: Path, text: str) -> Path:
    path = tmp_path / "robot.toml"
    path.write_text(text)
    return path


_BASE = """
[contact]
friction = 0.8
[trial]
left = "a"
right = "b"
[servo.a]
kp_n_m_per_rad = 1.0
torque_max_n_m = 0.1
[servo.b]
kp_n_m_per_rad = 1.0
torque_max_n_m = 0.1
[variables.a]
min_deg = 0
max_deg = 90
[variables.b]
min_deg = 0
max_deg = 90
[[part]]
name = "body"
box = {size = [0.1, 0.05, 0.02], center = [-0.05, 0, 0.01]}
mass_kg = 0.08
[[part]]
name = "wa"
box = {size = [0.05, 0.02, 0.002], center = [-0.03, 0.015, 0.021]}
mass_kg = 0.005
joints = [{axis = [0, -1, 0], origin = [0, 0, 0.02], variable = "a"}]
[[part]]
name = "wb"
box = {size = [0.05, 0.02, 0.002], center = [-0.03, -0.015, 0.021]}
mass_kg = 0.005
joints = [{axis = [0, -1, 0], origin = [0, 0, 0.02], variable = "b"}]
"""


def test_box_robot_from_a_file_simulates(tmp_path):
    robot = robot_of_assembly(load_assembly(_write(tmp_path, _BASE)))
    assert [g.kind for link in robot.links for g in link.geoms] == ["box"] * 3
    spec = TrialSpec(1.2, 1.2, 2.0, 2.0, 0, presets.ASSUMED_VARIATION, 1.0)
    (result,) = run_trials(robot, [spec])
    assert result.error is None
    assert np.all(np.isfinite(result.qpos))
    assert "<equality" not in to_mjcf(robot)


def test_chained_parts_and_polynomial_coupling(tmp_path):
    """A part hanging on a moving part, and a variable coupled by a quadratic: MuJoCo's
    joint equality holds q_c = 0.5 a^2 while the servo opens a."""
    text = (
        _BASE
        + """
[variables.c]
coupled_to = "a"
coef = [0.0, 0.0, 0.5]
[[part]]
name = "tip"
parent = "wa"
box = {size = [0.01, 0.01, 0.002], center = [-0.06, 0.015, 0.021]}
mass_kg = 0.001
joints = [{axis = [1, 0, 0], origin = [-0.055, 0.015, 0.021], variable = "c"}]
"""
    )
    robot = robot_of_assembly(load_assembly(_write(tmp_path, text)))
    assert robot.couplings[0].coef == (0.0, 0.0, 0.5, 0.0, 0.0)
    assert [link.parent for link in robot.links] == [None, "body", "body", "wa"]
    spec = TrialSpec(1.0, 0.0, 2.0, 0.0, 0, presets.ASSUMED_VARIATION.none(), 1.0)
    (result,) = run_trials(robot, [spec])
    assert result.error is None
    a = result.wing_angle[-1, 0]
    model = build_model(robot)
    c = result.qpos[-1, model.jnt_qposadr[model.joint("c").id]]
    assert a == pytest.approx(1.0, abs=0.05)
    assert c == pytest.approx(0.5 * a**2, abs=1e-3)


@pytest.mark.parametrize(
    ("edit", "key"),
    [
        (
            lambda t: t.replace(
                'name = "body"\n', 'name = "body"\njoint = {axis = [0, 0, 1], variable = "z"}\n'
            ),
            "part",
        ),
        (
            lambda t: (
                t + '[variables.a2]\ncoupled_to = "b2"\n[variables.b2]\ncoupled_to = "a2"\n'
                '[[part]]\nname = "x"\nbox = {size = [0.01, 0.01, 0.01]}\nmass_kg = 0.001\n'
                'joints = [{axis = [1, 0, 0], variable = "a2"}, {axis = [0, 1, 0], variable = "b2"}]\n'
            ),
            "coupling cycle",
        ),
        (lambda t: t.replace("[servo.b]", "[servo.q]"), "servo.q"),
        (lambda t: t.replace("[contact]\nfriction = 0.8\n", ""), "contact.friction"),
    ],
)
def test_bad_robot_files_name_the_key(tmp_path, edit, key):
    with pytest.raises(InputError, match=key):
        robot_of_assembly(load_assembly(_write(tmp_path, edit(_BASE))))


def test_cli_bad_assembly_is_one_line_exit_2(tmp_path):
    path = _write(tmp_path, _BASE.replace("[contact]\nfriction = 0.8\n", ""))
    args = ["simulate", "--assembly", str(path), "--theta-wing-deg", "60"]
    out = CliRunner().invoke(app, [*args, "--omega-wing-deg-s", "100"])
    assert out.exit_code == 2
    assert "contact.friction" in out.output
    assert len(out.output.strip().splitlines()) == 1


def test_contact_stiffness_sinks_a_resting_block_by_mg_over_k(tmp_path):
    """``[contact] stiffness_n_per_m`` k: a block at rest on the ground sinks by m g / k
    (contact_solref; the effective mass is the robot's total mass)."""
    import mujoco

    from selfright.geometry.morphology import G

    text = _BASE.replace(
        "[contact]\nfriction = 0.8\n",
        "[contact]\nfriction = 0.8\nstiffness_n_per_m = 300.0\ndamping_ratio = 1.0\n",
    ).replace("mass_kg = 0.005", 'mass_kg = 0.005\ncollision = "none"')
    robot = robot_of_assembly(load_assembly(_write(tmp_path, text)))
    model = build_model(robot)
    data = mujoco.MjData(model)
    data.qpos[2] = 0.0
    mujoco.mj_step(model, data, 3000)
    mass = float(model.body_subtreemass[1])
    sink = -float(data.qpos[2])  # the box's bottom face is at z = 0 in its frame
    assert abs(float(data.qvel[2])) < 1e-3
    assert sink == pytest.approx(mass * G / 300.0, rel=0.1)


def test_passive_joint_spring_and_damper(tmp_path):
    text = (
        _BASE
        + """
[[part]]
name = "flap"
box = {size = [0.01, 0.01, 0.002], center = [-0.09, 0.0, 0.021]}
mass_kg = 0.001
joints = [
  {axis = [0, 1, 0], origin = [-0.085, 0, 0.021], variable = "flap", stiffness_n_m_per_rad = 0.02, damping_n_m_s_per_rad = 0.001, springref_deg = 10},
]
"""
    )
    robot = robot_of_assembly(load_assembly(_write(tmp_path, text)))
    model = build_model(robot)
    j = model.joint("flap")
    assert float(model.jnt_stiffness[j.id]) == 0.02
    assert float(model.dof_damping[j.dofadr[0]]) == 0.001
    assert float(model.qpos_spring[j.qposadr[0]]) == pytest.approx(math.radians(10))
    assert model.nu == 2  # no servo on a passive joint


def test_thin_shell_of_a_cube_surface():
    """A mass spread over a cube's six faces: I = 5/18 m a^2 about each axis."""
    import trimesh

    from selfright.geometry.assembly import shell_mass_properties

    cube = trimesh.creation.box(extents=[0.2, 0.2, 0.2])
    com, inertia = shell_mass_properties(np.array(cube.vertices), np.array(cube.faces), 0.3)
    np.testing.assert_allclose(com, 0.0, atol=1e-15)
    np.testing.assert_allclose(inertia, np.eye(3) * 5 / 18 * 0.3 * 0.2**2, rtol=1e-12, atol=1e-18)


def test_thin_shell_part_matches_the_wing_shell(tmp_path):
    """``shell_thickness``: a wing's shell mesh read as a thin shell has nearly the thin-shell
    mass properties of the parametric wing (its quadrature is of the smooth surface)."""
    from selfright.geometry.shape import wing_mass_properties

    m = presets.get("robot-83g")
    write_assembly(robot_of(m), tmp_path, "robot")
    ref = wing_mass_properties(m, "left")
    text = f"""
[[part]]
name = "wing"
mesh = "robot-wing_left.obj"
mass_kg = {ref.mass!r}
shell_thickness = 0.001
"""
    part = load_assembly(_write(tmp_path, text)).parts[0]
    np.testing.assert_allclose(part.com, ref.com, atol=2e-4)
    np.testing.assert_allclose(part.inertia, ref.inertia, rtol=0.05, atol=0.02 * ref.inertia.max())


def test_landscape_assemblies_are_not_robots_yet():
    """The landscape's example (no servos, trial or friction) reads as before and is refused
    by the simulator with one line naming the key."""
    asm = load_assembly(EXAMPLES / "assemblies" / "two-wing.toml")
    assert asm.servos == {} and asm.openings is None
    with pytest.raises(InputError, match=r"^trial: "):
        robot_of_assembly(asm)


def test_cli_export_bad_input_writes_nothing(tmp_path):
    runner = CliRunner()
    out = runner.invoke(app, ["presets", "--export-assembly", "no-such", str(tmp_path / "x")])
    assert out.exit_code == 2
    assert "--export-assembly NAME" in out.output
    args = [
        "presets",
        "--export-assembly",
        "../up",
        str(tmp_path / "y"),
        "--morphology",
        str(OBLIQUE),
    ]
    assert runner.invoke(app, args).exit_code == 2
    assert not list(tmp_path.iterdir())


# -- a closed loop: a four-bar linkage as a connect equality ----------------------------------

_PIVOT_A, _PIVOT_D = (0.0, 0.05), (0.05, 0.05)  # (x, z) of the crank's and follower's pivots (m)
_CRANK, _COUPLER, _FOLLOWER = 0.02, 0.05, 0.04  # link lengths (m): a Grashof crank-rocker


def _circle_point(b: np.ndarray, d: np.ndarray) -> np.ndarray:
    """The coupler's end C: at the coupler's length from B and the follower's from D (the
    branch above the line BD)."""
    u = (d - b) / np.linalg.norm(d - b)
    dist = float(np.linalg.norm(d - b))
    x = (_COUPLER**2 - _FOLLOWER**2 + dist**2) / (2 * dist)
    return b + x * u + math.sqrt(_COUPLER**2 - x**2) * np.array([-u[1], u[0]])


def _four_bar(phi: float) -> tuple[np.ndarray, np.ndarray, float]:
    """Closed-form four-bar: crank end B, coupler end C and the follower's angle (rad, from
    +x towards +z) at the crank angle ``phi``."""
    b = np.array(_PIVOT_A) + _CRANK * np.array([math.cos(phi), math.sin(phi)])
    c = _circle_point(b, np.array(_PIVOT_D))
    return b, c, math.atan2(c[1] - _PIVOT_D[1], c[0] - _PIVOT_D[0])


def _four_bar_file(tmp_path: Path) -> Path:
    b, c, _ = _four_bar(math.pi / 2)

    def xz(p) -> str:
        return f"[{float(p[0])!r}, 0.0, {float(p[1])!r}]"

    def bar(name: str, p, q, joint: str) -> str:
        mid = (np.asarray(p) + np.asarray(q)) / 2
        return (
            f'[[part]]\nname = "{name}"\nbox = {{size = [0.004, 0.004, 0.004], center = {xz(mid)}}}\n'
            f'mass_kg = 0.005\ncollision = "none"\n{joint}\n'
        )

    # Hinges about -y turn from +x towards +z: the angles of _four_bar.
    passive = "damping_n_m_s_per_rad = 0.0005"
    text = (
        _BASE.split("[servo.a]")[0].replace('"a"', '"crank"').replace('"b"', '"crank"')
        + "[servo.crank]\nkp_n_m_per_rad = 2.0\ntorque_max_n_m = 1.0\n"
        + "damping_n_m_s_per_rad = 0.01\n"
        + '[[part]]\nname = "frame"\nbox = {size = [0.1, 0.05, 0.02], center = [0.025, 0, -0.01]}\n'
        + "mass_kg = 1.0\n"
        + bar(
            "crank",
            _PIVOT_A,
            b,
            f'joint = {{axis = [0, -1, 0], origin = {xz(_PIVOT_A)}, variable = "crank"}}',
        )
        + bar(
            "coupler",
            b,
            c,
            f'parent = "crank"\njoint = {{axis = [0, -1, 0], origin = {xz(b)}, variable = "coupler", {passive}}}',
        )
        + bar(
            "follower",
            _PIVOT_D,
            c,
            f'joint = {{axis = [0, -1, 0], origin = {xz(_PIVOT_D)}, variable = "follower", {passive}}}',
        )
        + f'[[loop]]\nbody1 = "coupler"\nbody2 = "follower"\nanchor = {xz(c)}\n'
    )
    return _write(tmp_path, text)


def test_four_bar_linkage_follows_its_closed_form(tmp_path):
    """A crank driven by its servo through 120 deg moves the follower of a four-bar linkage
    (the loop closed by ``[[loop]]``, a connect equality) as the closed form says."""
    import mujoco

    robot = robot_of_assembly(load_assembly(_four_bar_file(tmp_path)))
    assert [loop.body1 for loop in robot.loops] == ["coupler"]
    model = build_model(robot)
    assert model.neq == 1 and model.eq_type[0] == mujoco.mjtEq.mjEQ_CONNECT
    data = mujoco.MjData(model)
    crank = model.jnt_qposadr[model.joint("crank").id]
    follower = model.jnt_qposadr[model.joint("follower").id]
    psi0 = _four_bar(math.pi / 2)[2]
    checked = 0
    for k in range(2500):
        data.ctrl[:] = min(1.0, k / 2000) * math.radians(120)
        mujoco.mj_step(model, data)
        if k % 250 == 249:
            expect = _four_bar(math.pi / 2 + data.qpos[crank])[2] - psi0
            assert data.qpos[follower] == pytest.approx(expect, abs=1e-3)
            checked += 1
    assert data.qpos[crank] == pytest.approx(math.radians(120), abs=0.02)
    assert checked == 10


def test_robots_without_loops_have_no_connect_equality():
    m = presets.get("robot-83g")
    assert robot_of(m).loops == ()
    assert "connect" not in to_mjcf(m)
