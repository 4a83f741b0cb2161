"""Benchmark of ``selfright reproduce`` (docs/reproducing.md): the cold wall time of the full
run and of ``--quick``, each a fresh process writing into a fresh folder, with the CPU time of
the process and its children, each step's times (the report's "Time taken"), the load average
before and after, and the targets. Prints one JSON document.

The targets are under 30 s for the full run and under 10 s for ``--quick`` on 2 cores. With
``--old DIR`` (a checkout of an earlier version, e.g. from ``git archive``) the same runs of the
earlier code, on the same interpreter, alternate with the new ones, and the document gives
the ratios new / old of one run: on a machine shared with other work only that ratio compares.
Without it, the figure to compare with is the reference of the unchanged code: 84 s for the
full run and 30 to 50 s for ``--quick`` on a quiet machine; measured on 2026-12-24 on 2 shared
cores (load 2 to 5), 97.8 s wall and 95.9 s CPU (full) and 55.1 s wall and 34.6 s CPU
(``--quick``).

    python benchmarks/bench_reproduce.py [--quick-only] [--old DIR]
"""

from __future__ import annotations

import argparse
import json
import os
import platform
import resource
import subprocess
import sys
import tempfile
import time
from pathlib import Path

TARGET_S = {"full": 30.0, "quick": 10.0}
REFERENCE_S = {"full": 84.0, "quick": 40.0}
"""The unchanged code's wall times on a quiet machine (the quick run: 30 to 50 s)."""


def _load() -> list[float]:
    return [round(x, 2) for x in os.getloadavg()]


def _children_cpu() -> float:
    usage = resource.getrusage(resource.RUSAGE_CHILDREN)
    return usage.ru_utime + usage.ru_stime


def _run(quick: bool, source: Path | None) -> dict[str, object]:
    """One cold run of ``selfright reproduce [--quick] --json`` into a fresh folder: its wall
    and CPU times, and the step times it reports (the earlier code reports none)."""
    env = {**os.environ, "CI": "1"}
    if source is not None:
        env["PYTHONPATH"] = os.pathsep.join(filter(None, [str(source), env.get("PYTHONPATH")]))
    with tempfile.TemporaryDirectory(prefix="bench-reproduce-") as tmp:
        argv = [sys.executable, "-m", "selfright", "reproduce", "--out", f"{tmp}/report"]
        argv += ["--json", *(["--quick"] if quick else [])]
        cpu0, load = _children_cpu(), _load()
        started = time.perf_counter()
        out = subprocess.run(argv, capture_output=True, text=True, env=env, cwd=tmp, check=True)
        wall = time.perf_counter() - started
        cpu = _children_cpu() - cpu0
    timings = json.loads(out.stdout).get("timings", {})
    steps = {
        s["step"]: {"wall_s": s["wall_s"], "cpu_s": s["cpu_s"]} for s in timings.get("steps", [])
    }
    return {
        "wall_s": round(wall, 2),
        "cpu_s": round(cpu, 2),
        "load_before": load,
        "load_after": _load(),
        "workers": timings.get("workers", 1),
        "steps": steps,
    }


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--quick-only", action="store_true", help="time --quick only")
    parser.add_argument("--old", type=Path, help="a checkout of the earlier code to time too")
    args = parser.parse_args()
    modes = ["quick"] if args.quick_only else ["quick", "full"]
    doc: dict[str, object] = {
        "benchmark": "reproduce",
        "python": platform.python_version(),
        "cpus": os.cpu_count(),
        "target_s": {m: TARGET_S[m] for m in modes},
        "reference_s": {m: REFERENCE_S[m] for m in modes},
    }
    for mode in modes:
        if args.old is not None:
            doc[f"{mode}_old"] = old = _run(mode == "quick", args.old.resolve())
        doc[mode] = new = _run(mode == "quick", None)
        doc[f"{mode}_within_target"] = float(new["wall_s"]) < TARGET_S[mode]  # type: ignore[arg-type]
        if args.old is not None:
            doc[f"{mode}_new_over_old"] = {
                k: round(float(new[k]) / float(old[k]), 3)  # type: ignore[arg-type]
                for k in ("wall_s", "cpu_s")
            }
    sys.stdout.write(json.dumps(doc, indent=2) + "\n")


if __name__ == "__main__":
    main()
