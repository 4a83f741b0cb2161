"""Bad input values at the command line and in the library (docs/inputs.md).

Each kind of bad value runs through the command line and must give exit code 2, one stderr line
that starts with ``error:`` and names the parameter, nothing on stdout, and no file left behind:
the listing of the test's folder, hidden files included, is compared before and after. The
kinds are values outside a physical range (which used to give ``null``, ``inf`` or a wrong
answer with exit 0), sizes beyond the memory or trial budgets (which used to allocate hundreds
of GiB or run forever), opening times outside the recording, tracked markers in the wrong
units, numbers of data files beyond their bound (which overflowed in the fits), JSON nested too
deep (a RecursionError), and click's own usage errors (which printed a boxed message). Library tests check that the size checks fire before any allocation, and that
``mu = 0`` (wings of negligible mass) simulates.
"""

from __future__ import annotations

import dataclasses
import json
import math
import os
import subprocess
import sys
import time
import tracemalloc
from pathlib import Path

import numpy as np
import pytest
import tomli_w
from bad_input import assert_one_error_line, listing
from hypothesis import given, settings
from hypothesis import strategies as st
from scipy.spatial.transform import Rotation
from typer.testing import CliRunner

from selfright import presets
from selfright.cli.app import app
from selfright.errors import MAX_TRIALS, MEMORY_BUDGET, InputError
from selfright.geometry import morphology
from selfright.models import falling, landscape, planar
from selfright.trials import dlt, pixel_tracks
from selfright.trials.analysis import PoseSeries
from selfright.trials.orientation_series import write_orientation_csv
from selfright.trials.tracking import (
    body_markers,
    virtual_markers,
    write_marker_definition,
    write_xyzpts,
)

runner = CliRunner()
DOCS = Path(__file__).resolve().parents[1] / "docs"
ROBOT = presets.get("robot-83g")
SIM = ["--theta-wing-deg", "60", "--omega-wing-deg-s", "125"]


def _morphology_file(folder: Path, name: str, **keys: object) -> Path:
    """robot-83g as a morphology file with ``keys`` (file keys, file units) changed."""
    data = morphology.to_toml_dict(ROBOT)
    data.update(keys)
    path = folder / name
    path.write_text(tomli_w.dumps(data))
    return path


def _recording(folder: Path) -> None:
    """A tracked righting in ``folder``: t.csv (m, 100 frames/s, 1.5 s), its definition
    t.json, and the same markers in mm as mm.csv (declared as m by t.json)."""
    fps, n = 100.0, 151
    t = np.arange(n) / fps
    s = np.clip((t - 0.3) / 0.9, 0.0, 1.0)
    phi = math.pi * (1.0 - np.cos(math.pi * s)) / 2.0
    rot = Rotation.from_euler("x", 180, degrees=True) * Rotation.from_rotvec(
        np.outer(-phi, [0.0, 1.0, 0.0])
    )
    position = np.column_stack([0.05 * s, 0.0 * s, 0.02 + 0.03 * np.sin(math.pi * s)])
    series = PoseSeries(
        t=t,
        position=position,
        quat=rot.as_quat(scalar_first=True),
        t_open_start=0.3,
        t_open_end=0.9,
    )
    body = body_markers(ROBOT)
    world = virtual_markers(series, body, noise_std=0.0, seed=0)
    write_xyzpts(folder / "t.csv", world, list(body))
    write_xyzpts(folder / "mm.csv", world * 1e3, list(body))
    write_marker_definition(folder / "t.json", body)
    write_marker_definition(folder / "t_mm.json", {k: v * 1e3 for k, v in body.items()})
    swapped = dict(zip(body, [body["pt4"], body["pt1"], body["pt2"], body["pt3"]], strict=True))
    write_marker_definition(folder / "swapped.json", swapped)


def _data_files(folder: Path) -> None:
    """Data files with one number beyond the bound of data values (1e9), beside good ones.

    big.csv: t.csv with 1e308 coordinates in frames 6 to 8; deep.json: a marker definition
    nested 100000 levels; imu.csv and imu_t.csv: an orientation series and one with a time of
    1e300 s; cam1.csv, cam2.csv, dlt.csv: pixel tracks of two cameras and their DLT
    coefficients, with pix_big.csv (a pixel at 1e300 px) and dlt_big.csv (L4 = 1e300).
    """
    lines = (folder / "t.csv").read_text().splitlines()
    for k in (6, 7, 8):
        lines[k] = ",".join("1e308" for _ in lines[k].split(","))
    (folder / "big.csv").write_text("\n".join(lines) + "\n")
    deep = 100_000
    (folder / "deep.json").write_text('{"units": "m", "markers": ' + "[" * deep + "]" * deep + "}")
    t = np.arange(20) / 100.0
    quat = np.tile([1.0, 0.0, 0.0, 0.0], (20, 1))
    write_orientation_csv(folder / "imu.csv", t, quat)
    t_big = t.copy()
    t_big[-1] = 1e300
    write_orientation_csv(folder / "imu_t.csv", t_big, quat)
    cameras = np.stack(
        [
            dlt.pinhole_dlt([400.0, -500.0, 250.0], [0.0, 0.0, 30.0], 2000.0),
            dlt.pinhole_dlt([-450.0, -400.0, 300.0], [0.0, 0.0, 30.0], 2000.0),
        ]
    )
    x = np.random.default_rng(0).uniform(-50.0, 50.0, (12, 3, 3))
    uv = dlt.project(cameras, x)
    for c in range(2):
        pixel_tracks.write_dlc_csv(folder / f"cam{c + 1}.csv", uv[c])
    pixel_tracks.write_dlt_csv(folder / "dlt.csv", cameras)
    uv[1, 3, 0, 0] = 1e300
    pixel_tracks.write_dlc_csv(folder / "pix_big.csv", uv[1])
    big = cameras.copy()
    big[0, 3] = 1e300
    pixel_tracks.write_dlt_csv(folder / "dlt_big.csv", big)


ANALYZE = ["analyze", "--markers", "t.csv", "--marker-def", "t.json", "--fps", "100"]
RECONSTRUCT = ["reconstruct", "--camera", "cam1.csv", "--camera", "cam2.csv", "--dlt", "dlt.csv"]
RECONSTRUCT += ["-o", "out.csv"]


# -- every kind: (arguments, fragment of the message) -----------------------------------------
# Arguments name files relative to the test's folder; "@file.toml" is a morphology file made
# by _FILES.

_FILES = {
    "@m_total.toml": {"m_total_kg": 1e300},
    "@l_body.toml": {"l_body_m": 1e300},
    "@tiny_w_body.toml": {"w_body_m": 1e-300},
    "@z_hinge.toml": {"z_hinge_m": -1e300},
    "@servo_kp.toml": {"servo_kp_N_m_per_rad": 1e300},
    "@servo_damping.toml": {"servo_damping_N_m_s_per_rad": 1e300},
    "@servo_torque.toml": {"servo_torque_max_N_m": 1e300},
    "@I_pitch.toml": {"I_pitch_kg_m2": 1e300},
    "@L_pivot.toml": {"L_pivot_m": 1e300},
    "@inertia_body.toml": {"inertia_body_kg_m2": [1e300, 1.0, 1.0]},
}

KINDS: dict[str, tuple[list[str], str]] = {
    # sizes beyond the memory budget, refused with the estimate
    "landscape grid 0.001 deg": (
        ["landscape", "--preset", "robot-83g", "--resolution-deg", "0.001"],
        "--resolution-deg 0.001 deg needs a 360000 x 180001 grid (about 18.9 TiB); the memory "
        "budget is 4 GiB: use a resolution >= 0.07075 deg",
    ),
    "landscape grid 0.05 deg": (
        ["landscape", "--ellipsoid-cm", "18", "13", "3", "--resolution-deg", "0.05"],
        "needs a 7200 x 3601 grid",
    ),
    "statics step 1e-9 deg": (
        ["statics", "--preset", "robot-83g", "--step-deg", "1e-9"],
        "--step-deg 1e-09 deg needs 180000000000 wing angles x 165 points (about 4.64 PiB)",
    ),
    "statics arc samples": (
        ["statics", "--preset", "robot-83g", "--n-arc", "100000"],
        "721 wing angles x 100005 points (about 11.8 GiB); the memory budget is 4 GiB",
    ),
    "statics-map eps grid": (
        ["statics-map", "--eps-step", "1e-4", "--step-deg", "0.01"],
        "x 16806 cells (about 744 GiB)",
    ),
    "statics-map arc samples": (
        ["statics-map", "--n-arc", "20000"],
        "x 20005 points x 174 cells",
    ),
    # trial counts and workers
    "sweep trials": (
        ["sweep", "symmetric", "--out", "out", "--trials", "1000000000"],
        "35 cells x 1000000000 trials per cell = 35000000000 trials; the limit is 1000000",
    ),
    "sweep grid x trials": (
        [
            "sweep",
            "symmetric",
            "--out",
            "out",
            "--theta-deg",
            ",".join(str(40 + i) for i in range(20)),
            "--omega-deg-s",
            ",".join(str(10 + i) for i in range(50)),
            "--trials",
            "1001",
        ],
        "1000 cells x 1001 trials per cell",
    ),
    "sweep workers": (
        ["sweep", "symmetric", "--out", "out", "--trials", "1", "--workers", "100000"],
        "--workers must be an integer in [1, 256]",
    ),
    "sweep dask workers": (
        ["sweep", "symmetric", "--out", "out", "--trials", "1", "--dask-local", "100000"],
        "--dask-local must be an integer in [1, 256]",
    ),
    "calibrate budget": (
        ["calibrate", "--budget", "1000000000", "--out", "cal"],
        "--budget 1000000000 evaluations x 35 cells x 2 trials per cell",
    ),
    "calibrate quick budget": (
        ["calibrate", "--quick", "--budget", "1000000", "--out", "cal"],
        "x 6 cells x 1 trials per cell = 6000000 trials",
    ),
    "simulate duration": (
        ["simulate", "--preset", "robot-83g", *SIM, "--duration-s", "1e6"],
        "--duration-s must be in (0, 600] s",
    ),
    "sweep hold": (
        ["sweep", "symmetric", "--out", "out", "--hold-s", "1e6"],
        "--hold-s must be in (0, 60] s",
    ),
    "Euler steps": (
        ["fall", "--preset", "robot-83g", "--method", "euler", "--dt-s", "1e-9"],
        "dt must be >=",
    ),
    # values outside their physical range (these gave null, inf or a wrong answer)
    "opening speed": (
        ["opening-power", "--preset", "robot-83g", "--omega-wing-deg-s", "1e300"],
        "--omega-wing-deg-s must be in (0, 5000] deg/s, got 1e+300",
    ),
    "heading semi-axis": (
        ["heading", "--beta-deg", "90", "--a-cm", "1e300"],
        "--a-cm must be in [0.01, 1000] cm, got 1e+300",
    ),
    "heading tiny semi-axis": (
        ["heading", "--beta-deg", "90", "--c-cm", "1e-300"],
        "--c-cm must be in [0.01, 1000] cm",
    ),
    "ellipsoid 1e300": (
        ["landscape", "--ellipsoid-cm", "1e300", "13", "3"],
        "--ellipsoid-cm must be in [0.01, 1000] cm, got 1e+300",
    ),
    "ellipsoid 1e20": (
        ["landscape", "--ellipsoid-cm", "1e20", "13", "3"],
        "--ellipsoid-cm must be in [0.01, 1000] cm, got 1e+20",
    ),
    "basin depth": (
        ["landscape", "--preset", "robot-83g", "--min-depth-mm", "1e300"],
        "--min-depth-mm must be in [0, 1000] mm",
    ),
    "sweep opening speed": (
        ["sweep", "symmetric", "--out", "out", "--omega-deg-s", "125,1e300"],
        "--omega-deg-s grid values must be in (0, 5000] deg/s",
    ),
    "simulate opening speed": (
        [
            "simulate",
            "--preset",
            "robot-83g",
            "--theta-wing-deg",
            "60",
            "--omega-wing-deg-s",
            "1e300",
        ],
        "--omega-wing-deg-s must be in (0, 5000] deg/s",
    ),
    "marker noise": (
        ["simulate", "--preset", "robot-83g", *SIM, "--marker-noise-mm", "1e300"],
        "--marker-noise-mm must be in [0, 100] mm",
    ),
    "initial pitch rate": (
        ["fall", "--preset", "robot-83g", "--omega0-rad-s", "1e300"],
        "--omega0-rad-s must be in [-1000, 1000] rad/s",
    ),
    # analysis of a tracked trial
    "frame rate 1e300": ([*ANALYZE[:-1], "1e300"], "fps must be in (0, 1e+06] frames/s"),
    "opening start after the recording": (
        [*ANALYZE, "--t-open-start-s", "100"],
        "t_open_start must be in [0, 1.5] s, got 100",
    ),
    "opening start before the recording": (
        [*ANALYZE, "--t-open-start-s", "-1"],
        "t_open_start must be in [0, 1.5] s, got -1",
    ),
    "opening end after the recording": (
        [*ANALYZE, "--t-open-start-s", "0.3", "--t-open-end-s", "100"],
        "t_open_end must be in [0.3, 1.5] s, got 100",
    ),
    "omega window": ([*ANALYZE, "--omega-window-s", "1e300"], "--omega-window-s must be in"),
    "mm data declared as m": (
        ["analyze", "--markers", "mm.csv", "--marker-def", "t.json", "--fps", "100"],
        "1000 times the marker definition's: likely mm data declared as m",
    ),
    "m data declared as mm": (
        ["analyze", "--markers", "t.csv", "--marker-def", "t_mm.json", "--fps", "100"],
        "0.001 times the marker definition's: likely m data declared as mm",
    ),
    "markers that do not fit their definition": (
        ["analyze", "--markers", "t.csv", "--marker-def", "swapped.json", "--fps", "100"],
        "the markers do not",
    ),
    # data files: every number within the bound of data values, JSON within its depth
    "markers near the float limit": (
        ["analyze", "--markers", "big.csv", "--marker-def", "t.json", "--fps", "100"],
        "xyzpts line 7, column pt1_X must be in [-1e+09, 1e+09] (the bound of data values",
    ),
    "marker definition nested too deep": (
        ["analyze", "--markers", "t.csv", "--marker-def", "deep.json", "--fps", "100"],
        "marker definition deep.json nests arrays and objects 100001 levels deep; at most 32",
    ),
    "orientation time near the float limit": (
        ["analyze", "--orientation", "imu_t.csv"],
        "orientation file imu_t.csv sample 20 must be in [-1e+09, 1e+09]",
    ),
    "pixel near the float limit": (
        [*RECONSTRUCT[:4], "pix_big.csv", *RECONSTRUCT[5:]],
        "must be in [-1e+09, 1e+09] (the bound of data values, docs/inputs.md), got 1e+300",
    ),
    "DLT coefficient near the float limit": (
        [*RECONSTRUCT[:6], "dlt_big.csv", *RECONSTRUCT[7:]],
        "DLT coefficient file dlt_big.csv line 5, column 1 must be in [-1e+09, 1e+09]",
    ),
    # morphology files: every field has a physical range
    "mass 1e300": (
        ["statics", "--morphology", "@m_total.toml"],
        "m_total must be in [0.0001, 100] kg",
    ),
    "length 1e300": (
        ["statics", "--morphology", "@l_body.toml"],
        "l_body must be in [0.001, 10] m",
    ),
    "length 1e-300": (["landscape", "--morphology", "@tiny_w_body.toml"], "w_body must be in"),
    "hinge position": (
        ["statics", "--morphology", "@z_hinge.toml"],
        "z_hinge must be in [-10, 10] m",
    ),
    "servo stiffness": (
        ["simulate", "--morphology", "@servo_kp.toml", *SIM],
        "servo_kp must be in",
    ),
    "servo damping": (
        ["simulate", "--morphology", "@servo_damping.toml", *SIM],
        "servo_damping must",
    ),
    "servo torque": (["simulate", "--morphology", "@servo_torque.toml", *SIM], "servo_torque_max"),
    "pitch inertia": (["fall", "--morphology", "@I_pitch.toml"], "I_pitch must be in (0, 100]"),
    "pivot distance": (["fall", "--morphology", "@L_pivot.toml"], "L_pivot must be in"),
    "body inertia": (["statics", "--morphology", "@inertia_body.toml"], "inertia_body_xx must be"),
}


@pytest.mark.parametrize("kind", list(KINDS))
def test_a_bad_value_exits_2_with_one_line_and_leaves_no_file(tmp_path, monkeypatch, kind):
    args, fragment = KINDS[kind]
    monkeypatch.chdir(tmp_path)
    if args[0] in ("analyze", "reconstruct"):
        _recording(tmp_path)
        _data_files(tmp_path)
    for name, keys in _FILES.items():
        if name in args:
            args = [
                str(_morphology_file(tmp_path, name[1:], **keys)) if a == name else a for a in args
            ]
    before = listing(tmp_path)
    started = time.perf_counter()
    res = runner.invoke(app, [*args, "--json"])
    assert_one_error_line(res.exit_code, res.stderr, fragment)
    assert res.stdout == "", res.stdout
    assert listing(tmp_path) == before
    assert time.perf_counter() - started < 20.0  # refused up front, not after the work


# -- click's own usage errors: one line for every command, not a boxed message -----------------
# (arguments, fragment); these take no --json: an option short of values would take it as one.

PARSER_KINDS: dict[str, tuple[list[str], str]] = {
    "option given too few values": (
        ["landscape", "--ellipsoid-cm", "18", "13"],
        "Option '--ellipsoid-cm' requires 3 arguments.",
    ),
    "option without its value": (["heading", "--beta-deg"], "Option '--beta-deg' requires"),
    "non-numeric value": (["heading", "--beta-deg", "x"], "Invalid value for '--beta-deg'"),
    "unknown command": (
        ["nosuch"],
        "No such command 'nosuch'. Valid commands: presets, reproduce, sweep,",
    ),
    "misspelt command": (["landscap"], "No such command 'landscap'. Did you mean 'landscape'"),
    "unknown top-level flag": (["--nosuch"], "No such option: --nosuch"),
    "unknown top-level flag before a command": (["--nosuch", "statics"], "No such option"),
    "unknown flag of a command": (["statics", "--nosuch"], "No such option: --nosuch"),
    "missing argument": (["sweep"], "Missing argument 'experiment'."),
    "extra argument": (["statics", "extra"], "Got unexpected extra argument(s) (extra)"),
}


@pytest.mark.parametrize("kind", list(PARSER_KINDS))
def test_a_usage_error_exits_2_with_one_line(tmp_path, monkeypatch, kind):
    args, fragment = PARSER_KINDS[kind]
    monkeypatch.chdir(tmp_path)
    res = runner.invoke(app, args)
    assert_one_error_line(res.exit_code, res.stderr, fragment)
    assert res.stdout == "", res.stdout
    assert listing(tmp_path) == []
    assert not set(res.stderr) & set("╭│╰"), res.stderr  # no boxed message


def test_a_usage_error_of_the_installed_command_is_one_line(tmp_path):
    """The entry point itself (not only the test runner) prints the one line."""
    script = "from selfright.cli import main; main()"
    for args, fragment in (
        PARSER_KINDS["option given too few values"],
        PARSER_KINDS["unknown command"],
    ):
        res = subprocess.run(
            [sys.executable, "-c", script, *args],
            capture_output=True,
            text=True,
            cwd=tmp_path,
            env={**os.environ, "COLUMNS": "80"},
            timeout=120,
        )
        assert_one_error_line(res.returncode, res.stderr, fragment)
        assert res.stdout == ""


def test_there_are_at_least_30_kinds():
    assert len(KINDS) >= 30


def test_the_fixtures_of_the_bad_cases_are_good(tmp_path, monkeypatch):
    """The same commands with good values succeed, so each refusal is the bad value's."""
    monkeypatch.chdir(tmp_path)
    _recording(tmp_path)
    _data_files(tmp_path)
    res = runner.invoke(app, [*ANALYZE, "--t-open-start-s", "0.3", "--json"])
    assert res.exit_code == 0, res.stderr
    assert '"outcome": "success"' in res.stdout
    res = runner.invoke(app, ["analyze", "--orientation", "imu.csv", "--json"])
    assert res.exit_code == 0, res.stderr
    res = runner.invoke(app, [*RECONSTRUCT, "--json"])
    assert res.exit_code == 0, res.stderr
    good = _morphology_file(tmp_path, "good.toml")
    res = runner.invoke(app, ["statics", "--morphology", str(good), "--step-deg", "2", "--json"])
    assert res.exit_code == 0, res.stderr
    res = runner.invoke(app, ["heading", "--beta-deg", "90", "--a-cm", "1000", "--json"])
    assert res.exit_code == 0 and '"dz_m": 7.' in res.stdout  # sqrt(10^2 + 0.13^2) / sqrt 2


# -- library: sizes are refused before anything is allocated ----------------------------------


def _refused_within_budget(call, *args, **kwargs) -> str:
    """Run ``call``: it must raise InputError within 1 s of this process's CPU time (wall time
    would count other processes on a loaded machine), having allocated under 64 MiB."""
    tracemalloc.start()
    started = time.process_time()
    try:
        with pytest.raises(InputError) as info:
            call(*args, **kwargs)
        peak = tracemalloc.get_traced_memory()[1]
    finally:
        tracemalloc.stop()
    assert time.process_time() - started < 1.0
    assert peak < 64 * 2**20
    message = str(info.value)
    assert "\n" not in message
    return message


def test_the_landscape_grid_is_refused_before_allocation():
    shape = landscape.ellipsoid_shape(0.18, 0.13, 0.03)
    message = _refused_within_budget(
        landscape.energy_landscape, shape, resolution=math.radians(0.001)
    )
    assert message.startswith("resolution 0.001 deg needs a 360000 x 180001 grid")
    assert "use a resolution >= 0.07075 deg (90/1272)" in message
    # the advice holds: the finest grid it names fits, one step finer does not
    assert landscape.landscape_memory(4 * 1272, 360) <= MEMORY_BUDGET
    assert landscape.landscape_memory(4 * 1273, 360) > MEMORY_BUDGET
    assert landscape.check_resolution(math.radians(90 / 1272)) == 4 * 1272
    message = _refused_within_budget(landscape.check_resolution, 1e-300)
    assert "more than 1e308 bytes" in message


def test_the_planar_grids_are_refused_before_allocation():
    message = _refused_within_budget(planar.analyse, ROBOT, step=math.radians(1e-9))
    assert "1e-09 deg needs 180000000000 wing angles" in message
    message = _refused_within_budget(planar.theta_wing_grid, 1e-300)
    assert message.startswith("theta_wing_step 5.72958e-299 deg needs 3.142e+300 wing angles")
    eps = planar.eps_grid(0.02, 0.3, 0.001)
    message = _refused_within_budget(
        planar.morphology_map,
        ROBOT,
        eps_values=eps,
        mu_values=[0.1, 0.2, 0.3],
        step=math.radians(0.01),
    )
    assert "x 843 cells" in message
    # the advised step fits the budget
    planar.check_size(160, math.radians(0.00122))
    with pytest.raises(InputError):
        planar.check_size(160, math.radians(0.00121))


def test_the_landscape_shapes_and_falling_curves_are_bounded():
    _refused_within_budget(landscape.ellipsoid_shape, 0.1, 0.1, 0.1, n_lat=100_000, n_lon=100_000)
    _refused_within_budget(landscape.robot_shape, ROBOT, 0.0, 0.0, n_psi=10**6, n_phi=10**6)
    model = falling.falling_model(ROBOT)
    message = _refused_within_budget(falling.fall_time_curve, model, np.ones(200_001))
    assert "200001 falls exceeds the limit of 100000" in message
    message = _refused_within_budget(
        falling.fall_time_family,
        model,
        np.linspace(0.1, 1, 20),
        np.zeros(20),
        method="euler",
        dt=1e-6,
    )
    assert "Euler falls of this curve need about" in message


def test_a_sweep_beyond_the_trial_budget_is_refused_before_its_plan():
    from selfright.experiments import protocols

    started = time.perf_counter()
    with pytest.raises(InputError, match=f"the limit is {MAX_TRIALS}"):
        protocols.asymmetric(presets.get("robot-100g"), trials_per_cell=10**9)
    assert time.perf_counter() - started < 1.0
    config = protocols.asymmetric(presets.get("robot-100g"), trials_per_cell=MAX_TRIALS // 100)
    assert config.n_trials == MAX_TRIALS


# -- ranges, with random values ----------------------------------------------------------------

_outside_semi_axis = st.one_of(
    st.floats(max_value=0.99e-4, allow_nan=False),
    st.floats(min_value=10.0001, allow_nan=False),
    st.sampled_from([math.nan, math.inf, -math.inf]),
)


@settings(max_examples=60, deadline=None)
@given(a=_outside_semi_axis)
def test_a_semi_axis_outside_its_range_is_refused(a):
    with pytest.raises(InputError) as info:
        landscape.heading_barrier(a, 0.13, 0.03, [math.pi / 2])
    message = str(info.value)
    assert message.startswith("a must be") and "\n" not in message


@settings(max_examples=30, deadline=None)
@given(a=st.floats(1e-4, 10.0), b=st.floats(1e-4, 10.0), c=st.floats(1e-4, 10.0))
def test_inside_its_range_the_heading_barrier_is_finite_and_exact(a, b, c):
    res = landscape.heading_barrier(a, b, c, [math.pi / 2], n_samples=361)
    assert np.isfinite(res.dz[0]) and res.dz[0] >= 0.0
    assert res.dz[0] == pytest.approx(res.dz_closed_form[0], rel=1e-6, abs=1e-12)


_fields = [f for f, (lo, hi, *_) in morphology.RANGES.items() if hi is not None]


@settings(max_examples=80, deadline=None)
@given(
    field=st.sampled_from(_fields),
    value=st.one_of(st.floats(min_value=1e6 + 1.0), st.floats(max_value=-10.0001)),
)
def test_every_morphology_field_has_a_finite_upper_and_lower_bound(field, value):
    lo, hi, *_ = morphology.RANGES[field]
    assert lo is not None and hi is not None
    with pytest.raises(InputError, match=f"^{field} must be"):
        ROBOT.replace(**{field: value})


def test_every_morphology_range_is_stated_in_the_inputs_page():
    text = (DOCS / "inputs.md").read_text()
    text = text[text.index("## Morphology") : text.index("**Wings of negligible mass.**")]
    assert "| `inertia_body` (each component) | kg m^2 | (0, 100] |" in text
    for field, (lo, hi, lo_open, hi_open, _unit) in morphology.RANGES.items():
        interval = f"{'(' if lo_open else '['}{lo:g}, {hi:g}{')' if hi_open else ']'}"
        if field == "theta_wing_max":
            interval = "(0, pi]"
        row = next(line for line in text.splitlines() if f"`{field}`" in line)
        assert interval in row, (field, interval, row)


# -- wings of negligible mass ------------------------------------------------------------------


def test_mu_0_simulates_and_sweeps(tmp_path):
    """mu = 0 used to crash inside MuJoCo ('inertia must have positive eigenvalues')."""
    path = _morphology_file(tmp_path, "mu0.toml", mu=0.0)
    res = runner.invoke(app, ["simulate", "--morphology", str(path), *SIM, "--json"])
    assert res.exit_code == 0, res.stderr
    metrics = json.loads(res.stdout)
    assert metrics["error"] is None and metrics["outcome"] != "error"
    out = tmp_path / "sweep"
    args = ["sweep", "symmetric", "--morphology", str(path), "--out", str(out)]
    res = runner.invoke(app, [*args, "--trials", "1", "--theta-deg", "70", "--json"])
    assert res.exit_code == 0, res.stderr
    cells = json.loads(res.stdout)["cells"]
    assert len(cells) == 5 and all(c["outcomes"]["error"] == 0 for c in cells)
    assert sum(c["outcomes"]["success"] for c in cells) >= 4  # 5 of 5 when written


def test_the_wing_floor_leaves_ordinary_wings_alone():
    from selfright.sim.model import WING_MASS_FLOOR, build_model

    model = build_model(ROBOT)
    assert np.all(model.dof_armature == 0.0)
    np.testing.assert_allclose(model.body_mass[2:], ROBOT.m_wing)
    light = build_model(dataclasses.replace(ROBOT, name="light", mu=0.0))
    np.testing.assert_allclose(light.body_mass[2:], WING_MASS_FLOOR * ROBOT.m_total)
    assert np.all(light.dof_armature[6:] > 0.0) and np.all(light.dof_armature[:6] == 0.0)
