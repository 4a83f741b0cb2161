"""A missing optional extra fails at once (docs/cli.md): one line naming the extra, exit code 2,
before any trial runs or any file is written.

A module is made missing by setting it to None in ``sys.modules``, which is what an import (and
the look-up of its spec) then finds; the work that must not start is replaced by a function
that fails the test if it is called.
"""

from __future__ import annotations

import sys

import pytest
from typer.testing import CliRunner

from selfright.cli.app import app

runner = CliRunner()


def _never(*args: object, **kwargs: object) -> None:
    raise AssertionError("the work started before the missing extra was reported")


@pytest.fixture
def no_work(monkeypatch):
    """Every entry point of a command's work fails the test if it is called."""
    from selfright.experiments import design, runners
    from selfright.sim import rollout
    from selfright.trials import orientation_series

    monkeypatch.setattr(rollout, "run_trials", _never)
    monkeypatch.setattr(runners, "run_sweep", _never)
    monkeypatch.setattr(runners.DaskRunner, "__enter__", _never)
    monkeypatch.setattr(design, "run_design", _never)
    monkeypatch.setattr(orientation_series, "read_orientation", _never)


def _missing(monkeypatch, *modules: str) -> None:
    for name in modules:
        monkeypatch.setitem(sys.modules, name, None)


def _fails_naming(res, extra: str) -> None:
    assert res.exit_code == 2, res.output
    assert res.stdout == ""
    lines = res.stderr.strip().splitlines()
    assert len(lines) == 1, res.stderr
    assert lines[0].startswith("error: ")
    assert f"the '{extra}' extra: pip install 'selfright[{extra}]'" in lines[0]


@pytest.mark.parametrize(
    ("flag", "name", "module"),
    [
        ("--video", "trial.mp4", "imageio"),
        ("--video", "trial.mp4", "imageio_ffmpeg"),
        ("--png", "trial.png", "imageio"),
    ],
)
def test_simulate_render_without_video_extra(monkeypatch, tmp_path, no_work, flag, name, module):
    _missing(monkeypatch, module)
    out = tmp_path / name
    res = runner.invoke(app, ["simulate", "--preset", "robot-83g", flag, str(out)])
    _fails_naming(res, "video")
    assert not out.exists()


def test_simulate_png_needs_no_encoder(monkeypatch):
    from selfright.cli.options import require_extra

    _missing(monkeypatch, "imageio_ffmpeg")
    require_extra("video", "PNG frames need", ["imageio"])  # no error: imageio is there
    with pytest.raises(Exception, match=r"selfright\[video\]"):
        require_extra("video", "video output needs")


DASK_COMMANDS = {
    "sweep": ["sweep", "symmetric", "--out", "{out}"],
    "design": ["design", "--vary", "eps=0.5:0.6:0.1", "--measure", "theta_req", "--out", "{out}"],
    "calibrate": ["calibrate", "--joint", "--quick", "--out", "{out}"],
}


@pytest.mark.parametrize("command", sorted(DASK_COMMANDS))
@pytest.mark.parametrize("dask_flag", [["--dask-local", "2"], ["--scheduler", "tcp://h:8786"]])
@pytest.mark.parametrize("module", ["dask", "distributed"])
def test_dask_flags_without_dask_extra(monkeypatch, tmp_path, no_work, command, dask_flag, module):
    _missing(monkeypatch, module)
    out = tmp_path / "out"
    args = [a.format(out=out) for a in DASK_COMMANDS[command]] + dask_flag
    res = runner.invoke(app, args)
    _fails_naming(res, "dask")
    assert not out.exists() or not any(out.iterdir())


def test_analyze_mat_without_h5py(monkeypatch, tmp_path, no_work):
    _missing(monkeypatch, "h5py")
    path = tmp_path / "imu.mat"
    path.write_bytes(b"not read")
    res = runner.invoke(app, ["analyze", "--orientation", str(path)])
    _fails_naming(res, "hdf5")


def test_analyze_csv_needs_no_h5py(monkeypatch, tmp_path):
    _missing(monkeypatch, "h5py")
    path = tmp_path / "imu.csv"
    path.write_text("t,w,x,y,z\n")
    res = runner.invoke(app, ["analyze", "--orientation", str(path)])
    assert "selfright[hdf5]" not in res.output
