"""Benchmark of the command line's start (docs/cli.md): the median wall time of N runs of
``selfright --help`` and of ``selfright --version``, each a fresh process, against the target,
beside the bare interpreter's start in the same run. Prints one JSON document.

The target is under 0.3 s for each: the command line imports neither numpy nor a heavy module
(scipy, MuJoCo, matplotlib, pyarrow, dask, trimesh, h5py) before a command that uses it runs,
and the version comes from the package metadata. Each run's CPU time (user and system) is
reported too: on a machine that other work loads, the wall time waits for the CPU and the CPU
time is the steadier figure. One first run, not timed, writes the bytecode cache, as an
installed package has it.

    python benchmarks/bench_start.py [--runs 10]
"""

from __future__ import annotations

import argparse
import json
import os
import platform
import resource
import statistics
import subprocess
import sys
import time
from pathlib import Path

TARGET_S = 0.3
HEAVY = ("scipy", "mujoco", "matplotlib", "pyarrow", "dask", "trimesh", "h5py", "pandas")
START_FREE = ("numpy", *HEAVY)


def _command() -> list[str]:
    """The installed ``selfright`` script beside this interpreter, else ``python -m selfright``."""
    script = Path(sys.executable).with_name("selfright")
    return [str(script)] if script.exists() else [sys.executable, "-m", "selfright"]


def _children_cpu_s() -> float:
    usage = resource.getrusage(resource.RUSAGE_CHILDREN)
    return usage.ru_utime + usage.ru_stime


def _start(argv: list[str], runs: int) -> dict[str, float]:
    """Median and least wall time (s) and median CPU time (s) of ``runs`` fresh runs of
    ``argv``, output discarded."""
    env = {**os.environ, "COLUMNS": "100"}
    walls, cpus = [], []
    for _ in range(runs):
        cpu = _children_cpu_s()
        started = time.perf_counter()
        subprocess.run(
            argv, stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL, env=env, check=True
        )
        walls.append(time.perf_counter() - started)
        cpus.append(_children_cpu_s() - cpu)
    return {
        "median_s": statistics.median(walls),
        "min_s": min(walls),
        "cpu_median_s": statistics.median(cpus),
    }


def _write_bytecode(command: list[str]) -> None:
    """Run ``--help`` once with the bytecode cache written, so that no timed run compiles."""
    env = {k: v for k, v in os.environ.items() if k != "PYTHONDONTWRITEBYTECODE"}
    subprocess.run(
        [*command, "--help"], stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL, env=env
    )


def _modules_at_start() -> list[str]:
    """Numpy and the heavy modules that importing the command line and ``--help`` load, in a
    fresh interpreter."""
    script = (
        "import contextlib, io, sys\n"
        "from selfright.cli.app import app\n"
        "with contextlib.redirect_stdout(io.StringIO()):\n"
        "    try:\n"
        "        app(['--help'], prog_name='selfright')\n"
        "    except SystemExit:\n"
        "        pass\n"
        f"print(*[m for m in {START_FREE!r} if m in sys.modules])\n"
    )
    out = subprocess.run([sys.executable, "-c", script], capture_output=True, text=True, check=True)
    return out.stdout.split()


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--runs", type=int, default=10, help="fresh runs of each command")
    runs = parser.parse_args().runs
    command = _command()
    _write_bytecode(command)
    _start([*command, "--version"], 1)  # warm the file cache once
    load_before = os.getloadavg()[0]
    interpreter = _start([sys.executable, "-c", "pass"], runs)
    starts = {flag: _start([*command, f"--{flag}"], runs) for flag in ("help", "version")}
    for start in starts.values():
        start["within_target"] = start["median_s"] < TARGET_S
    doc = {
        "benchmark": "start",
        "python": platform.python_version(),
        "machine": platform.machine(),
        "cpus": os.cpu_count(),
        "load_average_1min": [load_before, os.getloadavg()[0]],
        "runs": runs,
        "target_s": TARGET_S,
        "interpreter_s": interpreter["median_s"],
        "interpreter": interpreter,
        "help_s": starts["help"]["median_s"],
        "version_s": starts["version"]["median_s"],
        "help": starts["help"],
        "version": starts["version"],
        "modules_at_start": _modules_at_start(),
    }
    doc["within_target"] = all(start["within_target"] for start in starts.values())
    sys.stdout.write(json.dumps(doc, indent=2) + "\n")


if __name__ == "__main__":
    main()
