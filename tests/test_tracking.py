"""Tracked trials (docs/trials.md): marker files, the Kabsch fit, virtual markers and the round trip."""

from __future__ import annotations

import json
import math

import numpy as np
import pytest
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st
from scipy.spatial.transform import Rotation

from selfright import presets
from selfright.errors import InputError
from selfright.trials.analysis import JSON_KEYS, PoseSeries, analyse, resample
from selfright.trials.tracking import (
    body_markers,
    fit_rigid,
    pose_series_from_markers,
    read_marker_definition,
    read_tracking,
    read_xyzpts,
    virtual_markers,
    write_marker_definition,
    write_xyzpts,
)

DEG = math.pi / 180.0
MARKERS = {  # m, in B: on the body box of a robot-83g-sized body, not coplanar
    "pt1": [0.0, 0.0225, 0.025],
    "pt2": [0.0, -0.0225, 0.025],
    "pt3": [-0.08, 0.0225, 0.025],
    "pt4": [-0.08, -0.0225, 0.0],
    "pt5": [-0.04, 0.0, 0.03],
}
BODY = np.array(list(MARKERS.values()))
NAMES = list(MARKERS)


def righting_series(fps: float = 100.0, duration: float = 2.0) -> PoseSeries:
    """Upside down, yaw 40 deg and pitch over the head while sliding forward, then rest."""
    t = np.arange(int(round(duration * fps)) + 1) / fps
    s = np.clip((t - 0.5) / 1.0, 0.0, 1.0)
    phi = math.pi * (1 - np.cos(math.pi * s)) / 2
    rot = (
        Rotation.from_euler("z", 40 * DEG * np.clip(2 * s, 0, 1)[:, None])
        * Rotation.from_euler("x", 180, degrees=True)
        * Rotation.from_rotvec(np.outer(-phi, [0.0, 1.0, 0.0]))
    )
    position = np.column_stack([0.05 * s, 0.01 * s, 0.02 + 0.03 * np.sin(math.pi * s)])
    return PoseSeries(
        t=t,
        position=position,
        quat=rot.as_quat(scalar_first=True),
        t_open_start=0.3,
        t_open_end=0.9,
    )


def rotation_angle(q_a: np.ndarray, q_b: np.ndarray) -> np.ndarray:
    ra = Rotation.from_quat(q_a, scalar_first=True)
    rb = Rotation.from_quat(q_b, scalar_first=True)
    return (ra.inv() * rb).magnitude()


# -- the rigid fit ---------------------------------------------------------------------------

unit_quats = st.lists(st.floats(-1.0, 1.0), min_size=4, max_size=4).filter(
    lambda q: np.linalg.norm(q) > 0.1
)
vectors = st.lists(st.floats(-1.0, 1.0), min_size=3, max_size=3)


@settings(max_examples=60, deadline=None)
@given(q=unit_quats, p=vectors, seed=st.integers(0, 2**16))
def test_fit_recovers_a_known_pose_exactly(q, p, seed):
    q = np.asarray(q) / np.linalg.norm(q)
    body = np.random.default_rng(seed).uniform(-0.1, 0.1, (6, 3))
    world = Rotation.from_quat(q, scalar_first=True).apply(body) + p
    fit = fit_rigid(world[None], body)
    assert fit.fitted[0] and fit.n_markers_used[0] == 6
    assert rotation_angle(fit.quat, q[None])[0] < 1e-9
    np.testing.assert_allclose(fit.position[0], p, atol=1e-10)
    assert fit.rms_residual[0] < 1e-10


@settings(max_examples=30, deadline=None)
@given(q=unit_quats, drop=st.lists(st.integers(0, 4), max_size=2, unique=True))
def test_fit_with_missing_markers_is_still_exact(q, drop):
    q = np.asarray(q) / np.linalg.norm(q)
    world = Rotation.from_quat(q, scalar_first=True).apply(BODY) + [0.1, 0.2, 0.03]
    world[drop] = np.nan
    fit = fit_rigid(world[None], BODY)
    assert fit.n_markers_used[0] == 5 - len(drop)
    assert rotation_angle(fit.quat, q[None])[0] < 1e-9


def test_fit_error_under_noise_matches_the_least_squares_covariance():
    # For small errors the rotation error delta has covariance sigma^2 J^-1 with
    # J = sum_i (|b_i|^2 I - b_i b_i^T) over the centred markers, so E|delta|^2 = sigma^2 tr J^-1;
    # the residual has 3n - 6 degrees of freedom, so E rms^2 = sigma^2 (3n - 6) / n.
    sigma, n_frames = 5e-4, 2000
    rng = np.random.default_rng(1)
    truth = Rotation.random(n_frames, rng=rng)
    b = BODY - BODY.mean(axis=0)
    world = np.stack([truth.apply(x) for x in BODY], axis=1) + [0.2, 0.1, 0.05]
    world = world + rng.normal(0.0, sigma, world.shape)
    fit = fit_rigid(world, BODY)
    err = rotation_angle(fit.quat, truth.as_quat(scalar_first=True))
    J = sum(np.dot(x, x) * np.eye(3) - np.outer(x, x) for x in b)
    predicted = sigma * math.sqrt(np.trace(np.linalg.inv(J)))
    assert math.sqrt(np.mean(err**2)) == pytest.approx(predicted, rel=0.05)
    n = len(BODY)
    assert math.sqrt(np.mean(fit.rms_residual**2)) == pytest.approx(
        sigma * math.sqrt((3 * n - 6) / n), rel=0.03
    )
    assert np.max(np.linalg.norm(fit.position - [0.2, 0.1, 0.05], axis=1)) < 10 * sigma


def test_frames_with_too_few_or_collinear_markers_are_unfitted_and_reported():
    series = righting_series()
    markers = {**MARKERS, "pt6": [-0.16, 0.0225, 0.025]}  # pt1, pt3, pt6 lie on one line
    world = virtual_markers(series, markers)
    world[10, 2:] = np.nan  # pt1, pt2: 2 left
    world[11, [1, 3, 4, 5]] = np.nan  # pt1, pt3: 2 left
    world[12, [3, 4, 5]] = np.nan  # pt1, pt2, pt3: 3 left, fit possible
    world[20, [1, 3, 4]] = np.nan  # pt1, pt3, pt6 left, all on one line
    fit = fit_rigid(world, np.array(list(markers.values())))
    assert fit.unfitted_frames == (10, 11, 20)
    assert np.isnan(fit.rms_residual[[10, 11, 20]]).all()
    assert fit.fitted[12] and rotation_angle(fit.quat[12:13], series.quat[12:13])[0] < 1e-9


def test_interior_gaps_are_slerped_and_the_ends_dropped():
    # A constant-rate rotation about a fixed axis with a uniform translation: slerp and linear
    # interpolation reproduce it exactly.
    t = np.arange(50) / 100.0
    rot = Rotation.from_rotvec(
        np.outer(3.0 * t, [0.3, -0.5, 0.8] / np.linalg.norm([0.3, -0.5, 0.8]))
    )
    series = PoseSeries(
        t=t,
        position=np.outer(t, [0.1, 0.2, 0.0]),
        quat=rot.as_quat(scalar_first=True),
        t_open_start=0.0,
        t_open_end=0.0,
    )
    world = virtual_markers(series, MARKERS)
    world[[0, 1, 20, 21, 22, 49], :3] = np.nan
    tracked = pose_series_from_markers(world, NAMES, MARKERS, 100.0)
    assert tracked.unfitted_frames == (0, 1, 20, 21, 22, 49)
    assert tracked.interpolated_frames == (20, 21, 22)
    assert tracked.dropped_frames == (0, 1, 49)
    np.testing.assert_array_equal(tracked.frames, np.arange(2, 49))
    np.testing.assert_allclose(tracked.series.t, t[2:49])
    assert np.max(rotation_angle(tracked.series.quat, series.quat[2:49])) < 1e-9
    np.testing.assert_allclose(tracked.series.position, series.position[2:49], atol=1e-12)
    assert tracked.series.t_open_start == 0.0  # default: the first frame of the file
    dropped = pose_series_from_markers(world, NAMES, MARKERS, 100.0, gaps="drop")
    assert dropped.dropped_frames == (0, 1, 20, 21, 22, 49)
    assert len(dropped.series.t) == 50 - 6


def test_a_trial_with_fewer_than_two_fitted_frames_is_refused():
    world = virtual_markers(righting_series(), MARKERS)
    world[1:, 2:] = np.nan
    with pytest.raises(InputError, match="at least 2 fitted frames"):
        pose_series_from_markers(world, NAMES, MARKERS, 100.0)


# -- files -----------------------------------------------------------------------------------


def test_xyzpts_and_marker_definition_round_trip_exactly(tmp_path):
    world = virtual_markers(righting_series(), MARKERS, noise_std=1e-3, seed=3)
    world[5, 1] = np.nan
    path = write_xyzpts(tmp_path / "trial.csv", world, NAMES)
    assert path.read_text().splitlines()[0] == ",".join(f"{n}_{a}" for n in NAMES for a in "XYZ")
    names, back = read_xyzpts(path)
    assert names == tuple(NAMES)
    np.testing.assert_array_equal(back, world)  # NaN in the same places, floats bit for bit
    definition = read_marker_definition(write_marker_definition(tmp_path / "m.json", MARKERS))
    assert list(definition.body_positions) == NAMES
    np.testing.assert_array_equal(np.array(list(definition.body_positions.values())), BODY)
    assert definition.xyzpts_scale == 1.0


def test_dltdv_style_files_with_empty_cells_quotes_and_units(tmp_path):
    series = righting_series()
    world_m = virtual_markers(series, MARKERS)
    lines = ['"' + '","'.join(f"{n}_{a}" for n in NAMES for a in "XYZ") + '"']
    for k, frame in enumerate(world_m * 1000.0):  # in millimetres
        cells = [repr(float(x)) for x in frame.ravel()]
        if k == 7:
            cells[0:3] = ["", "", ""]
        if k == 8:
            cells[3:6] = ["NaN", "nan", "NaN"]
        lines.append(",".join(cells))
    (tmp_path / "xyzpts.csv").write_text("\n".join(lines) + "\n\n")
    mm = {k: [1000.0 * x for x in v] for k, v in MARKERS.items()}
    (tmp_path / "m.json").write_text(json.dumps({"units": "mm", "markers": mm}))
    tracked = read_tracking(
        tmp_path / "xyzpts.csv", tmp_path / "m.json", 100.0, t_open_start=0.3, t_open_end=0.9
    )
    assert tracked.unfitted_frames == ()
    assert tracked.fit.n_markers_used[7] == 4 and tracked.fit.n_markers_used[8] == 4
    assert np.max(rotation_angle(tracked.series.quat, series.quat)) < 1e-9
    np.testing.assert_allclose(tracked.series.position, series.position, atol=1e-12)


def test_xyzpts_units_may_differ_from_the_marker_units(tmp_path):
    series = righting_series()
    write_xyzpts(tmp_path / "x.csv", virtual_markers(series, MARKERS) * 100.0, NAMES)
    mm = {k: [1000.0 * x for x in v] for k, v in MARKERS.items()}
    (tmp_path / "m.json").write_text(
        json.dumps({"units": "mm", "xyzpts_units": "cm", "markers": mm})
    )
    tracked = read_tracking(tmp_path / "x.csv", tmp_path / "m.json", 100.0)
    np.testing.assert_allclose(tracked.series.position, series.position, atol=1e-12)


# -- the tracked round trip ------------------------------------------------------------------


def test_tracked_round_trip_gives_the_metrics_of_the_simulated_state(tmp_path):
    series = righting_series()
    direct = analyse(series)
    assert direct.outcome == "success" and direct.beta is not None
    write_xyzpts(tmp_path / "trial.csv", virtual_markers(series, MARKERS), NAMES)
    write_marker_definition(tmp_path / "trial.markers.json", MARKERS)
    tracked = read_tracking(
        tmp_path / "trial.csv",
        tmp_path / "trial.markers.json",
        100.0,
        t_open_start=series.t_open_start,
        t_open_end=series.t_open_end,
    )
    a, b = direct.to_json(), analyse(tracked.series).to_json()
    assert set(b) == set(JSON_KEYS)
    for key in JSON_KEYS:
        if isinstance(a[key], float):
            assert b[key] == pytest.approx(a[key], abs=1e-9), key
        else:
            assert b[key] == a[key], key


def test_tracked_round_trip_with_noise_and_dropouts_stays_close(tmp_path):
    fine = righting_series(fps=1000.0)
    series = resample(fine, 100.0)
    world = virtual_markers(series, MARKERS, noise_std=3e-4, seed=7)
    world[np.random.default_rng(8).random(world.shape[:2]) < 0.1] = np.nan
    world[40:43, 1:] = np.nan  # an occlusion: three frames with one marker
    write_xyzpts(tmp_path / "trial.csv", world, NAMES)
    write_marker_definition(tmp_path / "trial.markers.json", MARKERS)
    tracked = read_tracking(
        tmp_path / "trial.csv",
        tmp_path / "trial.markers.json",
        100.0,
        t_open_start=0.3,
        t_open_end=0.9,
    )
    assert {40, 41, 42} <= set(tracked.interpolated_frames)
    a, b = analyse(fine), analyse(tracked.series)
    assert b.outcome == a.outcome == "success"
    assert b.t_rise == pytest.approx(a.t_rise, abs=0.01)  # within a frame
    assert b.t_right == pytest.approx(a.t_right, abs=0.02)
    assert math.degrees(b.beta) == pytest.approx(math.degrees(a.beta), abs=1.0)
    # a finite difference amplifies the marker noise; a least-squares window of +-40 ms does not
    smoothed = analyse(tracked.series, omega_window=0.04)
    assert smoothed.omega_body_vertical == pytest.approx(a.omega_body_vertical, rel=0.03)
    assert smoothed.t_right == b.t_right


# -- virtual markers -------------------------------------------------------------------------


def test_virtual_markers_are_seeded_and_have_the_stated_noise():
    series = righting_series()
    clean = virtual_markers(series, MARKERS)
    a = virtual_markers(series, MARKERS, noise_std=1e-3, seed=5)
    np.testing.assert_array_equal(a, virtual_markers(series, MARKERS, noise_std=1e-3, seed=5))
    assert not np.array_equal(a, virtual_markers(series, MARKERS, noise_std=1e-3, seed=6))
    assert np.std(a - clean) == pytest.approx(1e-3, rel=0.05)
    # without noise, each marker keeps its distance to the others (rigid body)
    d = np.linalg.norm(clean[:, 0] - clean[:, 3], axis=1)
    np.testing.assert_allclose(d, np.linalg.norm(BODY[0] - BODY[3]), rtol=1e-12)
    with pytest.raises(InputError, match="noise_std"):
        virtual_markers(series, MARKERS, noise_std=-1.0)


@pytest.mark.parametrize("name", list(presets.PRESETS))
def test_body_markers_of_every_preset_give_an_exact_fit(name):
    markers = body_markers(presets.get(name))
    b = np.array(list(markers.values()))
    assert np.linalg.matrix_rank(b[1:] - b[0]) == 3  # not coplanar
    series = righting_series()
    tracked = pose_series_from_markers(
        virtual_markers(series, markers), list(markers), markers, 100.0
    )
    assert np.max(rotation_angle(tracked.series.quat, series.quat)) < 1e-9


# -- malformed input -------------------------------------------------------------------------

HEADER = ",".join(f"pt{i}_{a}" for i in (1, 2, 3) for a in "XYZ")
ROW = ",".join(["0.1"] * 9)
GOOD_DEF = json.dumps({"units": "m", "markers": {k: MARKERS[k] for k in ("pt1", "pt2", "pt3")}})

BAD_CSV = {
    "missing column": (
        HEADER.replace("pt2_Y,", "") + "\n" + ",".join(["0.1"] * 8) + "\n",
        "lacks column pt2_Y",
    ),
    "too few markers": (
        "pt1_X,pt1_Y,pt1_Z,pt2_X,pt2_Y,pt2_Z\n" + ",".join(["0"] * 6) + "\n",
        "2 marker(s)",
    ),
    "non-numeric cell": (
        HEADER + "\n" + ROW + "\n" + ROW.replace("0.1", "abc", 1) + "\n",
        "line 3, column pt1_X: non-numeric cell 'abc'",
    ),
    "empty file": ("", "is empty"),
    "blank file": ("\n\n", "is empty"),
    "header only": (HEADER + "\n", "no data rows"),
    "short row": (HEADER + "\n" + ROW + "\n0.1,0.2\n", "line 3 has 2 cells"),
    "blank row": (HEADER + "\n" + ROW + "\n\n" + ROW + "\n", "line 3 is blank"),
    "infinite cell": (HEADER + "\n" + ROW.replace("0.1", "inf", 1) + "\n", "infinite value"),
    "bad column": ("frame," + HEADER + "\n1," + ROW + "\n", "column 1 'frame'"),
    "duplicate column": (HEADER + ",pt1_X\n" + ROW + ",0\n", "column pt1_X twice"),
    "names not in the definition": (
        HEADER.replace("pt3", "pt9") + "\n" + ROW + "\n",
        "marker pt9 is not in the marker definition",
    ),
}

BAD_DEF = {
    "not JSON": ("{units: m", "not valid JSON"),
    "empty definition": ("", "is empty"),
    "not an object": ("[1, 2, 3]", "must be a JSON object"),
    "missing units": (json.dumps({"markers": MARKERS}), "lacks the key 'units'"),
    "unknown units": (json.dumps({"units": "in", "markers": MARKERS}), "units must be one of"),
    "unknown key": (json.dumps({"units": "m", "marker": MARKERS}), "unknown key 'marker'"),
    "missing markers": (json.dumps({"units": "m"}), "lacks the key 'markers'"),
    "two markers": (
        json.dumps({"units": "m", "markers": {"a": [0, 0, 0], "b": [1, 0, 0]}}),
        "2 marker(s)",
    ),
    "two coordinates": (
        json.dumps({"units": "m", "markers": {**MARKERS, "pt1": [0, 0]}}),
        "marker pt1 must have 3 coordinates",
    ),
    "non-numeric coordinate": (
        json.dumps({"units": "m", "markers": {**MARKERS, "pt2": [0, "x", 0]}}),
        "marker pt2 coordinate must be a finite number",
    ),
    "collinear markers": (
        json.dumps(
            {"units": "m", "markers": {"a": [0, 0, 0], "b": [0.01, 0, 0], "c": [0.03, 0, 0]}}
        ),
        "lie on one line",
    ),
}


def _check_one_line(exc: pytest.ExceptionInfo, fragment: str) -> None:
    message = str(exc.value)
    assert fragment in message
    assert "\n" not in message


@pytest.mark.parametrize("case", list(BAD_CSV))
def test_malformed_xyzpts_files_raise_one_line_errors(tmp_path, case):
    text, fragment = BAD_CSV[case]
    (tmp_path / "x.csv").write_text(text)
    (tmp_path / "m.json").write_text(GOOD_DEF)
    with pytest.raises(InputError) as exc:
        read_tracking(tmp_path / "x.csv", tmp_path / "m.json", 100.0)
    _check_one_line(exc, fragment)


@pytest.mark.parametrize("case", list(BAD_DEF))
def test_malformed_marker_definitions_raise_one_line_errors(tmp_path, case):
    text, fragment = BAD_DEF[case]
    (tmp_path / "x.csv").write_text(HEADER + "\n" + ROW + "\n")
    (tmp_path / "m.json").write_text(text)
    with pytest.raises(InputError) as exc:
        read_tracking(tmp_path / "x.csv", tmp_path / "m.json", 100.0)
    _check_one_line(exc, fragment)


def test_missing_files_raise_one_line_errors(tmp_path):
    with pytest.raises(InputError) as exc:
        read_xyzpts(tmp_path / "nope.csv")
    _check_one_line(exc, "xyzpts file not found")
    with pytest.raises(InputError) as exc:
        read_marker_definition(tmp_path)
    _check_one_line(exc, "is a folder")


@settings(
    max_examples=40, deadline=None, suppress_health_check=[HealthCheck.function_scoped_fixture]
)
@given(
    fps=st.one_of(
        st.floats(max_value=0.0), st.just(math.nan), st.just(math.inf), st.just(-math.inf)
    )
)
def test_fps_must_be_finite_and_positive(tmp_path, fps):
    (tmp_path / "x.csv").write_text(HEADER + "\n" + ROW + "\n")
    (tmp_path / "m.json").write_text(GOOD_DEF)
    with pytest.raises(InputError) as exc:
        read_tracking(tmp_path / "x.csv", tmp_path / "m.json", fps)
    _check_one_line(exc, "fps must be")


def _numeric(text: str) -> bool:
    try:
        float(text.strip())
    except ValueError:
        return False
    return True


@settings(
    max_examples=60, deadline=None, suppress_health_check=[HealthCheck.function_scoped_fixture]
)
@given(
    cell=st.text(
        alphabet=st.characters(blacklist_characters=',"\r\n', blacklist_categories=("Cs",)),
        min_size=1,
        max_size=8,
    ).filter(lambda s: s.strip() and not _numeric(s)),
    column=st.integers(0, 8),
)
def test_any_non_numeric_cell_is_named_by_line_and_column(tmp_path, cell, column):
    cells = ["0.1"] * 9
    cells[column] = cell
    (tmp_path / "x.csv").write_text(
        HEADER + "\n" + ROW + "\n" + ",".join(cells) + "\n", encoding="utf-8"
    )
    with pytest.raises(InputError) as exc:
        read_xyzpts(tmp_path / "x.csv")
    _check_one_line(exc, f"line 3, column {HEADER.split(',')[column]}: non-numeric cell")


@settings(max_examples=30, deadline=None)
@given(n=st.integers(1, 8), frame=st.floats(-1.0, 1.0))
def test_fit_rigid_validates_shapes(n, frame):
    with pytest.raises(InputError, match="markers_body"):
        fit_rigid(np.full((2, n, 3), frame), np.zeros((n + 1, 3)))


# -- atomic writes ---------------------------------------------------------------------------


@pytest.mark.parametrize(
    "positions, names, fragment",
    [
        (np.zeros((3, 4, 3)), ["a", "b", "c"], "one name per marker"),
        (np.zeros((3, 2, 3)), ["a", "b"], "at least 3"),
        (np.full((3, 3, 3), np.inf), ["a", "b", "c"], "got inf"),
        (np.zeros((3, 3, 3)), ["a", "a", "c"], "unique"),
        (np.zeros((3, 3, 3)), ["a", "b,c", "d"], "marker name 'b,c'"),
        (np.zeros((3, 3)), ["a", "b", "c"], "shape"),
    ],
)
def test_write_xyzpts_refuses_bad_input_and_leaves_no_file(tmp_path, positions, names, fragment):
    target = tmp_path / "x.csv"
    with pytest.raises(InputError) as exc:
        write_xyzpts(target, positions, names)
    _check_one_line(exc, fragment)
    assert list(tmp_path.iterdir()) == []


def test_a_failed_write_keeps_the_previous_file_and_no_temporary(tmp_path):
    target = tmp_path / "m.json"
    write_marker_definition(target, MARKERS)
    before = target.read_text()
    with pytest.raises(InputError, match="on one line"):
        write_marker_definition(target, {"a": [0, 0, 0], "b": [1, 0, 0], "c": [2, 0, 0]})
    assert target.read_text() == before
    assert [p.name for p in tmp_path.iterdir()] == ["m.json"]


def test_a_write_into_a_missing_folder_is_an_input_error(tmp_path):
    with pytest.raises(InputError) as exc:
        write_xyzpts(tmp_path / "no" / "x.csv", np.zeros((2, 3, 3)), ["a", "b", "c"])
    _check_one_line(exc, "does not exist")
    assert list(tmp_path.iterdir()) == []
