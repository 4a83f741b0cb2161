"""The path a trial takes (docs/trials.md): rotation axis, righting mode, first body contact and
the highest CoM, on constructed pose series whose axes are known, and on MuJoCo trials."""

from __future__ import annotations

import dataclasses
import math
import warnings

import numpy as np
import pyarrow as pa
import pytest
from hypothesis import given
from hypothesis import strategies as st
from scipy.spatial.transform import Rotation

from selfright import presets
from selfright.errors import InputError
from selfright.experiments import protocols as experiments
from selfright.experiments import store
from selfright.geometry.assembly import load_assembly
from selfright.sim.model import robot_of
from selfright.sim.robot import Robot
from selfright.sim.robot_assembly import robot_of_assembly, write_assembly
from selfright.sim.rollout import run_trials
from selfright.sim.trial import TrialSpec
from selfright.trials import righting_path
from selfright.trials.analysis import JSON_KEYS, PoseSeries, Thresholds, TrialMetrics, analyse
from selfright.trials.analysis import heading as heading_of

DEG = math.pi / 180.0
UPSIDE_DOWN = Rotation.from_euler("x", 180.0, degrees=True)  # z_B = -Z, heading 0
T = np.linspace(0.0, 2.0, 2001)
FINE = Thresholds(parallel=0.01 * DEG)
# The study's body box: 18 x 13 x 3 cm, B's origin at its front-bottom edge.
HALF = np.array([0.09, 0.065, 0.015])
BOX = np.array([-0.09, 0.0, 0.015]) + HALF * np.array(
    [[x, y, z] for x in (-1, 1) for y in (-1, 1) for z in (-1, 1)]
)


def half_turn(axis_angle: float, yaw: float = 0.0, t: np.ndarray = T) -> Rotation:
    """Upside down at heading ``yaw``, then turned by pi about the horizontal axis at
    ``axis_angle`` from the fore-aft axis, from t = 0.5 s to 1.5 s."""
    phi = math.pi * np.clip((t - 0.5) / 1.0, 0.0, 1.0)
    u = np.array([math.cos(axis_angle + yaw), math.sin(axis_angle + yaw), 0.0])
    return Rotation.from_rotvec(np.outer(phi, u)) * Rotation.from_euler("z", yaw) * UPSIDE_DOWN


def series_of(rot: Rotation, t: np.ndarray = T, position: np.ndarray | None = None) -> PoseSeries:
    return PoseSeries(
        t=t,
        position=np.zeros((len(t), 3)) if position is None else position,
        quat=rot.as_quat(scalar_first=True),
        t_open_start=0.2,
        t_open_end=0.8,
    )


def folded(a: float) -> float:
    """The angle between two lines, one at ``a`` from the other, in [0, pi/2]."""
    a = a % math.pi
    return min(a, math.pi - a)


# -- rotation axis and mode --------------------------------------------------------------------


def test_a_pitch_over_the_head_has_its_axis_lateral_and_is_a_pitch():
    m = analyse(series_of(half_turn(90 * DEG)), FINE)
    assert m.outcome == "success"
    assert math.degrees(m.rise_axis_angle) == pytest.approx(90.0, abs=1e-9)
    assert math.degrees(m.turn_axis_angle) == pytest.approx(90.0, abs=1e-9)
    assert m.righting_mode == "pitch" and math.degrees(m.beta) == pytest.approx(180.0, abs=1e-6)


def test_a_roll_over_the_side_has_its_axis_fore_aft_and_is_a_roll():
    m = analyse(series_of(half_turn(0.0)), FINE)
    assert m.outcome == "success"
    assert m.rise_axis_angle == pytest.approx(0.0, abs=1e-9)
    assert m.turn_axis_angle == pytest.approx(0.0, abs=1e-9)
    assert m.righting_mode == "roll" and m.beta == pytest.approx(0.0, abs=1e-9)


@given(a=st.floats(0.0, math.pi), yaw=st.floats(-math.pi, math.pi))
def test_the_axis_angle_is_half_the_heading_change_of_a_half_turn(a, yaw):
    """beta = 2 alpha (docs/heading.md): the half turn reflects the fore-aft axis in the axis."""
    rot = half_turn(a, yaw, np.array([0.0, 1.0, 1.5]))
    m = rot.as_matrix()
    alpha = righting_path.rotation_axis_angle(m[0], m[2])
    assert alpha == pytest.approx(folded(a), abs=1e-7)
    assert righting_path.rotation_axis_angle(m[0], m[1]) == pytest.approx(folded(a), abs=1e-7)
    h0, h1 = heading_of(rot[[0, 2]].as_quat(scalar_first=True))
    beta = abs(math.atan2(math.sin(h1 - h0), math.cos(h1 - h0)))
    assert beta == pytest.approx(2 * alpha, abs=1e-7)
    if abs(folded(a) - righting_path.MODE_SPLIT) > 1e-6:
        want = "pitch" if folded(a) > righting_path.MODE_SPLIT else "roll"
        assert righting_path.righting_mode(alpha) == want


@given(a=st.floats(1 * DEG, 89 * DEG))
def test_analyse_gives_the_axis_of_an_oblique_half_turn_and_beta_twice_it(a):
    m = analyse(series_of(half_turn(a, 0.3)), FINE)
    assert m.outcome == "success"
    assert m.rise_axis_angle == pytest.approx(a, abs=1e-9)
    assert m.turn_axis_angle == pytest.approx(a, abs=1e-9)
    # beta is read where the fore-aft axis is within 0.01 deg of horizontal, just before the
    # end of the half turn.
    assert m.beta == pytest.approx(2 * a, abs=0.05 * DEG)
    assert m.righting_mode == ("pitch" if a >= 45 * DEG else "roll")


def test_the_mode_needs_a_success_and_the_axes_a_rise():
    stuck = Rotation.from_rotvec(np.outer(80 * DEG * np.clip(T - 0.5, 0, 1), [0.0, 1.0, 0.0]))
    on_head = analyse(series_of(stuck * UPSIDE_DOWN))
    assert on_head.outcome == "failure" and on_head.righting_mode is None
    # Never vertical: 80 deg from upside down is theta_body -10 deg.
    assert on_head.rise_axis_angle is None and on_head.turn_axis_angle is None
    on_side = Rotation.from_rotvec(np.outer(100 * DEG * np.clip(T - 0.5, 0, 1), [1.0, 0, 0]))
    m = analyse(series_of(on_side * UPSIDE_DOWN))
    assert m.outcome == "under_righting" and m.righting_mode is None
    assert m.rise_axis_angle == pytest.approx(0.0, abs=1e-9)
    doc = TrialMetrics.errored("diverged").to_json()
    for key in JSON_KEYS[JSON_KEYS.index("peak_com_height_m") : JSON_KEYS.index("error")]:
        assert doc[key] is None, key


def test_degenerate_axes_and_bad_input():
    eye = np.eye(3)
    assert righting_path.rotation_axis_angle(eye, eye) is None
    yawed = Rotation.from_euler("z", 1.0).as_matrix()
    assert righting_path.rotation_axis_angle(eye, yawed) is None  # about the vertical only
    nose_down = Rotation.from_euler("y", 90, degrees=True).as_matrix()
    assert righting_path.rotation_axis_angle(nose_down, eye) is None  # no fore-aft heading
    with pytest.raises(InputError, match="axis_angle"):
        righting_path.righting_mode(2.0)
    with pytest.raises(InputError, match="start"):
        righting_path.rotation_axis_angle(np.eye(2), eye)
    with pytest.raises(InputError, match="body_points"):
        righting_path.contact_region(eye, [[0.0, 0.0, 0.0]])


# -- first contact -----------------------------------------------------------------------------


@pytest.mark.parametrize(
    "rotation, region",
    [
        (Rotation.identity(), "ventral"),
        (Rotation.from_euler("x", 12, degrees=True), "ventral"),  # below atan(hz/hy) = 13 deg
        (Rotation.from_euler("x", -14, degrees=True), "left_side"),  # left side down
        (Rotation.from_euler("x", 40, degrees=True), "right_side"),
        (Rotation.from_euler("y", 60, degrees=True), "head"),  # nose down
        (Rotation.from_euler("y", -60, degrees=True), "tail"),
        (UPSIDE_DOWN, "dorsal"),
    ],
)
def test_the_region_is_the_box_face_that_lies_flattest(rotation, region):
    assert righting_path.contact_region(rotation.as_matrix(), BOX) == region


def test_the_first_contact_comes_from_the_flags_or_from_the_pose():
    t = np.linspace(0.0, 1.0, 11)
    rot = np.repeat(Rotation.from_euler("y", 60, degrees=True).as_matrix()[None], 11, axis=0)
    # The lowest corner (the nose's) at height 0.1 - 0.1 t: on the ground from t = 1.
    lowest = float(np.min(rot[0, 2] @ BOX.T))
    position = np.zeros((11, 3))
    position[:, 2] = 0.1 - 0.1 * t - lowest
    flags = t >= 0.45
    got = righting_path.first_contact(t, position, rot, t_from=0.2, body_points=BOX, contact=flags)
    assert got == (pytest.approx(0.5), "head")
    got = righting_path.first_contact(t, position, rot, t_from=0.2, body_points=BOX)
    assert got == (pytest.approx(1.0), "head")  # within CONTACT_HEIGHT of the ground
    no = righting_path.first_contact(t, position + 1.0, rot, t_from=0.0, body_points=BOX)
    assert no == (None, None)


def test_analyse_reads_the_first_contact_after_vertical_only_with_the_body_shape():
    series = series_of(half_turn(90 * DEG))
    assert analyse(series).first_contact is None
    # theta_body passes 0 at t = 1.0 s; at 1.1 s the body is still steeply nose-down, and at
    # 1.48 s 3.6 deg short of upright.
    m = analyse(series, body_points=BOX, body_contact=series.t >= 1.1)
    assert m.first_contact == "head"
    assert m.t_first_contact == pytest.approx(1.1 - series.t_open_start)
    m = analyse(series, body_points=BOX, body_contact=series.t >= 1.48)
    assert m.first_contact == "ventral"
    flags = series.t >= 0.7  # before vertical: does not count
    assert analyse(series, body_points=BOX, body_contact=flags).t_first_contact == pytest.approx(
        1.0 - series.t_open_start, abs=1e-3
    )
    with pytest.raises(InputError, match="body_contact"):
        analyse(series, body_points=BOX, body_contact=flags[:-1])


def test_the_highest_com_and_its_time():
    series = series_of(half_turn(90 * DEG))
    z = 0.02 + 0.03 * np.sin(math.pi * np.clip(T - 0.5, 0.0, 1.0))
    with_com = dataclasses.replace(series, com=np.c_[np.zeros((len(T), 2)), z])
    m = analyse(with_com)
    assert m.peak_com_height == pytest.approx(0.05, abs=1e-12)
    assert m.t_peak_com == pytest.approx(1.0 - 0.2, abs=1e-9)
    assert analyse(series).t_peak_com is None


# -- MuJoCo trials and the store -----------------------------------------------------------------


def _flipped(robot: Robot) -> Robot:
    """The same robot described in a CAD frame turned by 180 deg about x (dorsal = CAD -z)."""
    f = np.diag([1.0, -1.0, -1.0])

    def link(lk):
        inertial = lk.inertial
        i = inertial.inertia  # (Ixx, Iyy, Izz, Ixy, Ixz, Iyz): Ixy and Ixz change sign
        turned = np.array([i[0], i[1], i[2], -i[3], -i[4], i[5]]) if len(i) == 6 else i
        geoms = tuple(
            dataclasses.replace(
                g,
                pos=f @ g.pos,
                vertices=None if g.vertices is None else g.vertices @ f,
            )
            for g in lk.geoms
        )
        joints = tuple(dataclasses.replace(j, pos=f @ j.pos, axis=f @ j.axis) for j in lk.joints)
        inertial = dataclasses.replace(inertial, com=f @ inertial.com, inertia=turned)
        return dataclasses.replace(lk, geoms=geoms, joints=joints, inertial=inertial)

    return dataclasses.replace(robot, links=tuple(link(lk) for lk in robot.links))


def test_robot_83g_rights_by_pitch_and_lands_on_its_head_in_any_cad_frame(tmp_path):
    """docs/presets.md: robot-83g rights at 70 deg and 125 deg/s. Its assembly, written in a
    CAD frame whose z axis points ventrally, is judged in the base body's frame of its
    [frame] table: the same outcome and path."""
    chosen = presets.load("robot-83g")
    spec = TrialSpec(70 * DEG, 70 * DEG, 125 * DEG, 125 * DEG, 1, chosen.variation, 2.0)
    path = write_assembly(_flipped(robot_of(chosen.morphology)), tmp_path, "robot")
    path.write_text(path.read_text().replace('dorsal = "+z"', 'dorsal = "-z"'))
    robot = robot_of_assembly(load_assembly(path))
    (a,) = run_trials(chosen.morphology, [spec])
    (b,) = run_trials(robot, [spec])
    m = a.metrics
    assert m.outcome == "success" and m.righting_mode == "pitch"
    assert math.degrees(m.turn_axis_angle) > 80.0 and math.degrees(m.rise_axis_angle) > 80.0
    assert m.beta == pytest.approx(2 * m.turn_axis_angle, abs=1 * DEG)
    assert m.first_contact == "head" and m.t_rise < m.t_first_contact < m.t_right
    assert 0.0 < m.t_peak_com < m.t_right and m.peak_com_height > a.series.com[0, 2]
    doc, other = m.to_json(), b.metrics.to_json()
    assert tuple(doc) == JSON_KEYS and set(doc) == set(other)
    # To rounding: the turned inertia tensors are turned back from their components.
    for key, value in doc.items():
        if isinstance(value, float):
            assert math.isfinite(value) and other[key] == pytest.approx(value, abs=1e-6), key
        else:
            assert other[key] == value, key


def test_store_rows_carry_the_path_and_files_of_other_columns_are_recomputed(tmp_path):
    cfg = experiments.symmetric(
        presets.get("robot-83g"),
        theta_wing=[40 * DEG],
        omega_wing=[25 * DEG],
        trials_per_cell=1,
    )
    (planned,) = cfg.trials()
    m = analyse(series_of(half_turn(90 * DEG)), body_points=BOX, body_contact=T >= 1.48)
    doc = experiments.config_document(cfg)
    row = store.trial_row(
        planned,
        experiment=cfg.experiment,
        preset=cfg.preset,
        metrics=m,
        mujoco_version=doc["mujoco_version"],
        model_hash=doc["model_hash"],
    )
    assert row["righting_mode"] == "pitch" and row["first_contact"] == "ventral"
    assert row["rise_axis_deg"] == pytest.approx(90.0) and row["turn_axis_deg"] == pytest.approx(
        90.0
    )
    assert row["t_first_contact_s"] == pytest.approx(1.28) and row["t_peak_com_s"] is None
    table = store.rows_to_table([row])
    assert table.schema == store.SCHEMA
    # The code of these columns is in the configuration's code digest: a folder of code
    # before them is another configuration. A part file without them under this
    # configuration's fingerprint is foreign to the schema: moved aside and recomputed.
    assert "selfright.trials.righting_path" in experiments.RESULT_MODULES
    new = {c for c, _, _ in store.METRIC_COLUMNS[-4:]} | {c for c, _ in store.TEXT_METRIC_COLUMNS}
    old = table.select([c for c in table.column_names if c not in new])
    st = store.ResultsStore.open(tmp_path / "s", cfg)
    with st.lock():
        st.create()
        st.parts_dir.mkdir(parents=True, exist_ok=True)
        store.write_checked_table(st.parts_dir / "part-0000.parquet", old, st.fingerprint)
        with warnings.catch_warnings(record=True) as caught:
            warnings.simplefilter("always")
            assert st.finished_keys() == set()
        assert any("columns are not those of this release" in str(w.message) for w in caught)
        st.append([row])
        assert st.finished_keys() == {planned.key}
    assert isinstance(old, pa.Table) and (st.directory / "quarantine").is_dir()


@given(
    st.lists(st.tuples(*(st.floats(-3.0, 3.0) for _ in range(3))), min_size=1, max_size=4),
    st.tuples(*(st.floats(-3.0, 3.0) for _ in range(3))),
)
def test_the_axis_angles_of_several_ends_are_each_pair_s_bit_for_bit(ends, start):
    """rotation_axis_angles converts all the rotations at once and gives, to the last bit, what
    rotation_axis_angle gives for each end on its own."""
    rs = Rotation.from_rotvec(start).as_matrix()
    re = Rotation.from_rotvec(np.array(ends)).as_matrix()
    assert righting_path.rotation_axis_angles(rs, re) == [
        righting_path.rotation_axis_angle(rs, r) for r in re
    ]


def test_the_axis_angles_of_several_ends_check_their_shape():
    with pytest.raises(InputError, match="ends"):
        righting_path.rotation_axis_angles(np.eye(3), np.eye(3))
    with pytest.raises(InputError, match="ends"):
        righting_path.rotation_axis_angles(np.eye(3), np.full((1, 3, 3), np.nan))
