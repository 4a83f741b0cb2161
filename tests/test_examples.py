"""Every script of ``examples/`` runs on its small inputs and checks its own result.

Each script asserts what it demonstrates (a trend, an agreement), so a run that exits 0 is a
pass; the scripts that write files are given a temporary folder.
"""

from __future__ import annotations

import os
import subprocess
import sys
from pathlib import Path

import pytest

EXAMPLES = sorted((Path(__file__).resolve().parents[1] / "examples").glob("*.py"))


def test_there_are_examples() -> None:
    assert 3 <= len(EXAMPLES) <= 5, [p.name for p in EXAMPLES]


@pytest.mark.parametrize("script", EXAMPLES, ids=lambda p: p.name)
def test_example_runs(script: Path, tmp_path: Path) -> None:
    done = subprocess.run(
        [sys.executable, str(script), str(tmp_path / "out")],
        cwd=tmp_path,
        env={**os.environ, "MPLBACKEND": "Agg"},
        capture_output=True,
        text=True,
        timeout=300,
    )
    assert done.returncode == 0, f"{script.name} failed:\n{done.stdout}\n{done.stderr}"
    assert done.stdout.strip(), f"{script.name} printed nothing"


def test_a_stale_results_folder_is_one_line_that_names_the_fix(tmp_path: Path) -> None:
    from selfright import presets
    from selfright.experiments import protocols
    from selfright.experiments.runners import LocalRunner, run_sweep

    other = protocols.symmetric(
        presets.get("robot-83g"), trials_per_cell=1, theta_wing=[0.7], omega_wing=[2.0]
    )
    run_sweep(other, tmp_path / "out" / "sweep", LocalRunner(workers=1))
    script = next(p for p in EXAMPLES if p.name == "symmetric_sweep.py")
    done = subprocess.run(
        [sys.executable, str(script), str(tmp_path / "out")],
        cwd=tmp_path,
        env={**os.environ, "MPLBACKEND": "Agg"},
        capture_output=True,
        text=True,
        timeout=300,
    )
    assert done.returncode == 2
    assert "Traceback" not in done.stderr and len(done.stderr.strip().splitlines()) == 1
    assert "remove that folder or give another" in done.stderr
    assert done.stdout.startswith("writing into")
