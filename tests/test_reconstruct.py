"""Pixel-track readers and ``selfright reconstruct`` (docs/tracking.md), with the round trip
simulate -> project -> reconstruct -> analyze."""

from __future__ import annotations

import json
import math
import re

import numpy as np
import pytest
from bad_input import assert_one_error_line, listing
from hypothesis import given, settings
from hypothesis import strategies as st
from typer.testing import CliRunner

from selfright.cli.app import app
from selfright.errors import InputError
from selfright.trials import dlt, pixel_tracks, tracking

runner = CliRunner()
CAMERAS = np.stack(
    [
        dlt.pinhole_dlt([400.0, -500.0, 250.0], [0.0, 0.0, 30.0], 2000.0),
        dlt.pinhole_dlt([-450.0, -400.0, 300.0], [0.0, 0.0, 30.0], 2000.0),
    ]
)


def _pixels(n_frames: int = 12, n_points: int = 3, seed: int = 0) -> tuple[np.ndarray, np.ndarray]:
    rng = np.random.default_rng(seed)
    x = rng.uniform(-50.0, 50.0, (n_frames, n_points, 3))
    return x, dlt.project(CAMERAS, x)


def test_headerless_dlc_files_round_trip_with_names(tmp_path):
    _, uv = _pixels()
    uv[0, 3, 1] = np.nan
    path = pixel_tracks.write_dlc_csv(tmp_path / "cam1.csv", uv[0])
    names, got = pixel_tracks.read_dlc_csv(path, ["HEAD", "MID", "END"])
    assert names == ("HEAD", "MID", "END")
    np.testing.assert_array_equal(got, uv[0])
    assert pixel_tracks.read_dlc_csv(path)[0] == ("pt1", "pt2", "pt3")


pixel = st.one_of(st.floats(-1e4, 1e4), st.just(math.nan))


@settings(max_examples=40, deadline=None)
@given(
    values=st.lists(st.lists(pixel, min_size=4, max_size=4), min_size=1, max_size=6),
    names=st.lists(
        st.from_regex(r"[A-Za-z][A-Za-z0-9_]{0,5}", fullmatch=True),
        min_size=2,
        max_size=2,
        unique=True,
    ),
)
def test_any_pixels_round_trip_through_a_headerless_dlc_file(tmp_path_factory, values, names):
    uv = np.array(values).reshape(len(values), 2, 2)
    path = pixel_tracks.write_dlc_csv(tmp_path_factory.mktemp("dlc") / "cam.csv", uv)
    got_names, got = pixel_tracks.read_dlc_csv(path, names)
    assert got_names == tuple(names)
    np.testing.assert_array_equal(got, uv)


def test_a_dlc_file_with_its_header_rows_and_likelihoods(tmp_path):
    lines = [
        "scorer,net,net,net,net,net,net",
        "bodyparts,head,head,head,tail,tail,tail",
        "coords,x,y,likelihood,x,y,likelihood",
        "0,10.5,20.0,0.99,30.0,40.0,0.2",
        "1,11.5,21.0,0.95,31.0,41.0,0.9",
    ]
    path = tmp_path / "cam.csv"
    path.write_text("\n".join(lines) + "\n")
    names, uv = pixel_tracks.read_dlc_csv(path, min_likelihood=0.5)
    assert names == ("head", "tail")
    np.testing.assert_array_equal(uv[1], [[11.5, 21.0], [31.0, 41.0]])
    assert np.isnan(uv[0, 1]).all()  # likelihood 0.2 < 0.5: not seen
    names, uv = pixel_tracks.read_dlc_csv(path, ["tail"])
    assert names == ("tail",) and uv.shape == (2, 1, 2) and uv[0, 0, 0] == 30.0
    with pytest.raises(InputError, match="no body part 'leg'"):
        pixel_tracks.read_dlc_csv(path, ["leg"])


def test_a_dltdv_xypts_file_holds_every_camera(tmp_path):
    _, uv = _pixels(n_frames=5, n_points=2)
    header = ",".join(f"pt{p + 1}_cam{c + 1}_{a}" for p in range(2) for c in range(2) for a in "XY")
    rows = [
        ",".join(repr(float(uv[c, f, p, a])) for p in range(2) for c in range(2) for a in (0, 1))
        for f in range(5)
    ]
    path = tmp_path / "xypts.csv"
    path.write_text("\n".join([header, *rows]) + "\n")
    names, got = pixel_tracks.read_dltdv_xypts(path)
    assert names == ("pt1", "pt2")
    np.testing.assert_array_equal(got, uv)
    tracks = pixel_tracks.read_camera_files([path], "dltdv", ["A", "B"])
    assert tracks.names == ("A", "B") and tracks.pixels.shape == (2, 5, 2, 2)
    with pytest.raises(InputError, match="use the format dltdv"):
        pixel_tracks.read_dlc_csv(path)


def test_dlt_coefficient_files_round_trip(tmp_path):
    path = pixel_tracks.write_dlt_csv(tmp_path / "dlt.csv", CAMERAS)
    np.testing.assert_array_equal(pixel_tracks.read_dlt_csv(path), CAMERAS)
    (tmp_path / "t.csv").write_text("\n".join(",".join(["1"] * 11) for _ in range(2)) + "\n")
    with pytest.raises(InputError, match="one column per camera"):
        pixel_tracks.read_dlt_csv(tmp_path / "t.csv")


def _files(tmp_path, uv, names=None):
    cams = [pixel_tracks.write_dlc_csv(tmp_path / f"cam{c + 1}.csv", uv[c]) for c in range(2)]
    return cams, pixel_tracks.write_dlt_csv(tmp_path / "dlt.csv", CAMERAS)


def test_reconstruct_writes_an_xyzpts_file_in_metres_and_its_summary(tmp_path):
    x, uv = _pixels()
    uv[1, 2, 0] = np.nan  # a missing view: point 1 of frame 2 has one camera only
    (c1, c2), d = _files(tmp_path, uv)
    out = tmp_path / "xyz.csv"
    args = ["reconstruct", "--camera", str(c1), "--camera", str(c2), "--dlt", str(d)]
    res = runner.invoke(app, [*args, "--points", "a,b,c", "-o", str(out), "--json"])
    assert res.exit_code == 0, res.stderr
    doc = json.loads(res.stdout)
    assert list(doc) == [
        "frames",
        "points",
        "frames_complete",
        "median_residual_px",
        "max_residual_px",
    ]
    assert doc["frames"] == 12 and doc["points"] == ["a", "b", "c"] and doc["frames_complete"] == 11
    assert doc["max_residual_px"] < 1e-8
    names, xyz = tracking.read_xyzpts(out)
    assert names == ("a", "b", "c")
    mask = np.isfinite(xyz)
    np.testing.assert_allclose(xyz[mask], (x * 1e-3)[mask], atol=1e-12)
    assert np.isnan(xyz[2, 0]).all()
    res = runner.invoke(app, [*args, "--units", "m", "--median-filter", "3", "-o", str(out)])
    assert res.exit_code == 0 and "frames_complete" in res.stdout


def _bad(tmp_path, uv):
    (c1, c2), d = _files(tmp_path, uv)
    return ["reconstruct", "--camera", str(c1), "--camera", str(c2), "--dlt", str(d)]


def test_bad_pixel_and_dlt_files_exit_2_with_one_line_and_no_output(tmp_path):
    _, uv = _pixels()
    args = _bad(tmp_path, uv)
    out = ["-o", str(tmp_path / "out.csv")]
    before = listing(tmp_path)
    cases = []
    (tmp_path / "odd.csv").write_text("1,2,3\n4,5,6\n")
    cases.append(([*args[:2], str(tmp_path / "odd.csv"), *args[3:]], "2 (u, v) per point"))
    (tmp_path / "text.csv").write_text("1,2\n4,x\n")
    cases.append(([*args[:2], str(tmp_path / "text.csv"), *args[3:]], "non-numeric cell 'x'"))
    short = pixel_tracks.write_dlc_csv(tmp_path / "short.csv", uv[1, :-1])
    cases.append(([*args[:4], str(short), *args[5:]], "camera file 2 has 11 frames"))
    singular = pixel_tracks.write_dlt_csv(tmp_path / "sing.csv", np.stack([CAMERAS[0], CAMERAS[0]]))
    cases.append(([*args[:-1], str(singular)], "same centre"))
    zeros = pixel_tracks.write_dlt_csv(tmp_path / "zero.csv", np.zeros((2, 11)))
    cases.append(([*args[:-1], str(zeros)], "camera 1 are singular"))
    cases.append(([*args[:3], *args[5:]], "--camera gives 1 camera(s)"))
    cases.append(([*args, "--points", "a,b"], "3 point(s), but 2 point name(s)"))
    cases.append(([*args, "--median-filter", "4"], "must be odd"))
    cases.append(([*args, "--units", "cm"], "--units"))
    cases.append(([*args, "--format", "xyz"], "--format"))
    before = listing(tmp_path)
    for argv, fragment in cases:
        res = runner.invoke(app, [*argv, *out])
        assert_one_error_line(res.exit_code, res.stderr, fragment)
        assert listing(tmp_path) == before


def test_simulate_project_reconstruct_analyze_gives_the_simulated_metrics(tmp_path):
    markers = tmp_path / "sim.csv"
    res = runner.invoke(
        app,
        [
            "simulate",
            "--preset",
            "robot-83g",
            "--theta-wing-deg",
            "70",
            "--omega-wing-deg-s",
            "125",
            "--duration-s",
            "2",
            "--markers-csv",
            str(markers),
        ],
    )
    assert res.exit_code == 0, res.stderr
    rows = dict(line.split(None, 1) for line in res.stdout.splitlines() if " " in line)
    opening = re.search(r"--t-open-start-s (\S+) --t-open-end-s (\S+)", res.stdout)
    assert opening is not None
    names, xyz = tracking.read_xyzpts(markers)
    rng = np.random.default_rng(5)
    uv = dlt.project(CAMERAS, xyz * 1e3) + rng.normal(0.0, 0.05, (2, *xyz.shape[:2], 2))
    (c1, c2), d = _files(tmp_path, uv)
    out = tmp_path / "xyz.csv"
    res = runner.invoke(
        app,
        [
            "reconstruct",
            "--camera",
            str(c1),
            "--camera",
            str(c2),
            "--dlt",
            str(d),
            "--points",
            ",".join(names),
            "-o",
            str(out),
            "--json",
        ],
    )
    assert res.exit_code == 0, res.stderr
    assert json.loads(res.stdout)["frames_complete"] == len(xyz)
    res = runner.invoke(
        app,
        [
            "analyze",
            "--markers",
            str(out),
            "--marker-def",
            str(tmp_path / "sim.markers.json"),
            "--fps",
            "100",
            "--t-open-start-s",
            opening[1],
            "--t-open-end-s",
            opening[2],
            "--json",
        ],
    )
    assert res.exit_code == 0, res.stderr
    got = json.loads(res.stdout)
    assert got["outcome"] == rows["outcome"] == "success"
    assert got["end_state"] == rows["end_state"]
    # 100 frames/s markers against the simulation's samples, 0.05 px of noise (about 0.02 mm):
    # the tolerances of the marker round trip (tests/test_sim_markers.py).
    for key, tol in (
        ("t_rise_s", 2e-3),
        ("t_fall_s", 2e-3),
        ("t_right_s", 2e-3),
        ("beta_deg", 0.2),
    ):
        assert got[key] == pytest.approx(float(rows[key]), abs=tol), key
    assert got["omega_body_vertical_rad_s"] == pytest.approx(
        float(rows["omega_body_vertical_rad_s"]), rel=0.02
    )
    assert got["theta_body_final_deg"] == pytest.approx(
        float(rows["theta_body_final_deg"]), abs=0.1
    )
