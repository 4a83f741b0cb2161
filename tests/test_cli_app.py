"""The application itself (docs/cli.md): start-up without heavy modules, and ``--version``.

Each check runs in a fresh interpreter, since this test session has long imported scipy and
MuJoCo.
"""

from __future__ import annotations

import json
import os
import subprocess
import sys
from importlib import metadata

import pytest

import selfright

HEAVY = ("scipy", "mujoco", "matplotlib", "pyarrow", "dask", "trimesh", "h5py", "pandas")


def _fresh(script: str, *args: str) -> subprocess.CompletedProcess[str]:
    """Run ``script`` in a fresh interpreter with ``args``; its text output is captured."""
    return subprocess.run(
        [sys.executable, "-c", script, *args],
        capture_output=True,
        text=True,
        env={**os.environ, "COLUMNS": "100"},
        timeout=120,
    )


_LOADED = f"""
import json, sys
from selfright.cli.app import app
after_import = [m for m in {HEAVY!r} if m in sys.modules]
try:
    app(sys.argv[1:], prog_name="selfright")
except SystemExit as exc:
    code = exc.code
print(json.dumps({{"import": after_import, "code": code,
                  "run": [m for m in {HEAVY!r} if m in sys.modules]}}), file=sys.stderr)
"""


def test_the_command_line_starts_without_its_heavy_modules():
    res = _fresh(_LOADED, "--help")
    report = json.loads(res.stderr.strip().splitlines()[-1])
    assert report == {"import": [], "code": 0, "run": []}, res.stderr
    assert "Usage: selfright [OPTIONS] COMMAND [ARGS]..." in res.stdout
    assert "--version" in res.stdout and "statics-map" in res.stdout


def test_version_gives_the_toolkit_and_the_mujoco_release_without_importing_mujoco():
    res = _fresh(_LOADED, "--version")
    report = json.loads(res.stderr.strip().splitlines()[-1])
    assert report == {"import": [], "code": 0, "run": []}, res.stderr
    expected = f"selfright {selfright.__version__}, MuJoCo {metadata.version('mujoco')}"
    assert res.stdout == expected + "\n"
    assert metadata.version("selfright") == selfright.__version__
    res = subprocess.run(
        [sys.executable, "-m", "selfright", "--version"], capture_output=True, text=True
    )
    assert (res.returncode, res.stdout, res.stderr) == (0, expected + "\n", "")


@pytest.mark.parametrize(
    ("old", "new"), [("landscape-sweep", "landscape-scan"), ("statics-sweep", "statics-map")]
)
def test_a_renamed_command_runs_under_its_old_name_with_a_notice(old, new):
    from typer.testing import CliRunner

    from selfright.cli.app import app

    runner = CliRunner()
    listed = runner.invoke(app, ["--help"]).output
    assert new in listed and old not in listed
    args = ["--eps-min", "0.1", "--eps-max", "0.12", "--mu", "0.2", "--json"]
    if old == "statics-sweep":
        before, after = runner.invoke(app, [old, *args]), runner.invoke(app, [new, *args])
        assert before.exit_code == after.exit_code == 0
        assert before.stdout == after.stdout
        assert f"'selfright {old}' is deprecated; use 'selfright {new}'" in before.stderr
    else:
        result = runner.invoke(app, [old, "--help"])
        assert result.exit_code == 0 and "joint variables" in result.output


def test_the_old_landscape_sweep_names_warn_and_forward():
    from selfright.models import landscape_scan, landscape_sweep

    with pytest.warns(DeprecationWarning, match="landscape_scan.landscape_scan"):
        assert landscape_sweep.landscape_sweep is landscape_scan.landscape_scan
    with pytest.warns(DeprecationWarning, match="LandscapeScan"):
        assert landscape_sweep.LandscapeSweep is landscape_scan.LandscapeScan
