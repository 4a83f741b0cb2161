"""The application itself (docs/cli.md): start-up without heavy modules, and ``--version``.

Each check of what the start loads runs in a fresh interpreter, since this test session has long
imported scipy and MuJoCo. ``selfright --help`` and ``--version`` load no numpy either, nor does
any command's ``--help``; the benchmark of the start is ``benchmarks/bench_start.py``.
"""

from __future__ import annotations

import json
import os
import subprocess
import sys
from importlib import metadata

import pytest

import selfright

HEAVY = (
    "scipy",
    "mujoco",
    "matplotlib",
    "pyarrow",
    "dask",
    "trimesh",
    "h5py",
    "pandas",
    "optuna",
    "cmaes",
    "sqlalchemy",
)
START_FREE = ("numpy", *HEAVY)
"""What the start (``import selfright``, the application, ``--help``, ``--version``) never loads."""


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


_START = f"""
import contextlib, io, json, sys
loaded = {{}}

def note(step):
    loaded[step] = [m for m in {START_FREE!r} if m in sys.modules]

import selfright
note("import selfright")
from selfright.cli.app import app
note("import selfright.cli.app")
for args in [["--help"], ["--version"], *[[name, "--help"] for name in sys.argv[1:]]]:
    with contextlib.redirect_stdout(io.StringIO()):
        try:
            app(args, prog_name="selfright")
        except SystemExit as exc:
            assert exc.code == 0, (args, exc.code)
    note("selfright " + " ".join(args))
outside = sorted({{m.split(".")[0] for m in sys.modules}} - set(sys.stdlib_module_names))
print(json.dumps({{"loaded": loaded, "modules": outside,
                  "selfright": sorted(m for m in sys.modules if m.startswith("selfright"))}}))
"""


def test_the_start_and_every_help_load_no_numpy():
    import typer.main

    from selfright.cli.app import app

    names = sorted(typer.main.get_command(app).commands)  # type: ignore[attr-defined]
    res = _fresh(_START, *names)
    assert res.returncode == 0, res.stderr
    report = json.loads(res.stdout)
    steps = ["import selfright", "import selfright.cli.app", "selfright --help"]
    steps += ["selfright --version", *[f"selfright {name} --help" for name in names]]
    assert list(report["loaded"]) == steps
    loading = {step: found for step, found in report["loaded"].items() if found}
    assert not loading, (
        f"the start loaded {loading}; the packages it loaded: {report['modules']}; the "
        f"toolkit's modules: {report['selfright']}"
    )


def test_help_uses_typer_renderer_without_rich_markdown_and_the_real_modules_stay_importable():
    res = _fresh(
        "import contextlib, io, sys\n"
        "from selfright.cli.app import app\n"
        "with contextlib.redirect_stdout(io.StringIO()) as out:\n"
        "    try:\n"
        "        app(['--help'], prog_name='selfright')\n"
        "    except SystemExit:\n"
        "        pass\n"
        "assert 'typer.rich_utils' in sys.modules and 'Commands' in out.getvalue()\n"
        "print(sorted(m for m in ('rich.markdown', 'rich.traceback') if m in sys.modules))\n"
        "from rich.markdown import Markdown\n"
        "from rich.traceback import Traceback\n"
        "print(Markdown.__module__, Traceback.__module__)\n"
    )
    assert res.returncode == 0, res.stderr
    assert res.stdout.splitlines() == ["[]", "rich.markdown rich.traceback"]


def test_the_values_written_out_for_help_agree_with_the_library():
    from selfright import presets
    from selfright.cli import options, statics
    from selfright.geometry import shape

    assert options.PRESET_NAMES == presets.NAMES == tuple(presets.PRESETS)
    assert statics.N_ARC == shape.N_ARC


def test_the_package_names_load_on_first_use():
    res = _fresh(
        "import sys, selfright\n"
        "assert 'numpy' not in sys.modules\n"
        "from selfright import PRESETS, InputError, Morphology, preset\n"
        "assert preset('robot-83g') == PRESETS['robot-83g']()\n"
        "assert isinstance(preset('robot-83g'), Morphology) and issubclass(InputError, ValueError)\n"
        "assert {'Morphology', 'PRESETS', 'preset', 'InputError'} <= set(dir(selfright))\n"
        "try:\n"
        "    selfright.no_such_name\n"
        "except AttributeError as exc:\n"
        "    print(exc)\n"
    )
    assert res.returncode == 0, res.stderr
    assert res.stdout == "module 'selfright' has no attribute 'no_such_name'\n"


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
