"""Benchmark of the command line's start (docs/cli.md): the median wall time of N runs of
``selfright --help`` and of ``selfright --version``, each a fresh process, beside the bare
interpreter's start in the same run. Prints one JSON document.

The target is under 0.3 s for each: the command line imports no heavy module (scipy, MuJoCo,
matplotlib, pyarrow, dask, trimesh, h5py) before a command that uses it runs, and the version
comes from the package metadata.

    python benchmarks/bench_start.py [--runs 10]
"""

from __future__ import annotations

import argparse
import json
import os
import platform
import statistics
import subprocess
import sys
import time
from pathlib import Path

TARGET_S = 0.3
HEAVY = ("scipy", "mujoco", "matplotlib", "pyarrow", "dask", "trimesh", "h5py", "pandas")


def _command() -> list[str]:
    """The installed ``selfright`` script beside this interpreter, else ``python -m selfright``."""
    script = Path(sys.executable).with_name("selfright")
    return [str(script)] if script.exists() else [sys.executable, "-m", "selfright"]


def _median_start(argv: list[str], runs: int) -> float:
    """Median wall time (s) of ``runs`` fresh runs of ``argv``, output discarded."""
    times = []
    env = {**os.environ, "COLUMNS": "100"}
    for _ in range(runs):
        started = time.perf_counter()
        subprocess.run(
            argv, stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL, env=env, check=True
        )
        times.append(time.perf_counter() - started)
    return statistics.median(times)


def _heavy_modules_at_start() -> list[str]:
    """The heavy modules that importing the command line loads, in a fresh interpreter."""
    script = f"import sys, selfright.cli.app; print(*[m for m in {HEAVY!r} if m in sys.modules])"
    out = subprocess.run([sys.executable, "-c", script], capture_output=True, text=True, check=True)
    return out.stdout.split()


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--runs", type=int, default=10, help="fresh runs of each command")
    runs = parser.parse_args().runs
    command = _command()
    _median_start([*command, "--version"], 1)  # warm the file cache once
    doc = {
        "benchmark": "start",
        "python": platform.python_version(),
        "machine": platform.machine(),
        "cpus": os.cpu_count(),
        "runs": runs,
        "target_s": TARGET_S,
        "interpreter_s": _median_start([sys.executable, "-c", "pass"], runs),
        "help_s": _median_start([*command, "--help"], runs),
        "version_s": _median_start([*command, "--version"], runs),
        "heavy_modules_at_start": _heavy_modules_at_start(),
    }
    doc["within_target"] = max(doc["help_s"], doc["version_s"]) < TARGET_S
    sys.stdout.write(json.dumps(doc, indent=2) + "\n")


if __name__ == "__main__":
    main()
