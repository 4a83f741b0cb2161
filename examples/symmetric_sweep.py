"""The study's symmetric protocol on a small grid: P_right and t_right, and their figures.

Both wings of robot-83g open to theta_wing at omega_wing, two trials per cell, run by the local
runner into a resumable results folder (docs/protocols.md); the P_right and t_right maps are the
study's Figs. 4a-b. Run it twice: the second run finds every trial stored and computes nothing.

Run: python examples/symmetric_sweep.py [OUTPUT_FOLDER]

It writes into OUTPUT_FOLDER (default ``./example-output``): the results folder ``sweep/`` and
the two maps. A results folder of another configuration (another grid, or results of another
MuJoCo release) is never mixed with this one: the script then says so in one line and names the
fix.
"""

from __future__ import annotations

import sys
from pathlib import Path

from selfright import presets
from selfright.errors import InputError
from selfright.experiments import protocols
from selfright.experiments.runners import LocalRunner, run_sweep
from selfright.report import figures
from selfright.units import DEG


def main(out: Path) -> None:
    config = protocols.symmetric(
        presets.get("robot-83g"),
        trials_per_cell=2,
        theta_wing=[d * DEG for d in (40, 50, 60, 70)],
        omega_wing=[d * DEG for d in (25, 125)],
    )
    print("writing into", out)
    try:
        result = run_sweep(config, out / "sweep", LocalRunner(workers=2))
    except InputError as exc:
        print(
            f"error: {exc}; remove that folder or give another: {sys.argv[0]} FOLDER",
            file=sys.stderr,
        )
        raise SystemExit(2) from None
    print(f"{result.n_computed} trials run, {result.n_reused} reused")
    print(f"{'theta_wing (deg)':>17}{'omega_wing (deg/s)':>20}{'P_right':>9}{'t_right (s)':>13}")
    for cell in result.summary.cells:
        theta, omega = (v / DEG for _, v in cell.keys)
        t_right = "-" if cell.t_right_mean is None else f"{cell.t_right_mean:.2f}"
        print(f"{theta:17.0f}{omega:20.0f}{cell.p_right:9.2f}{t_right:>13}")
    # The robot's observations: never righted at 40 deg, always at 60 deg and more.
    p_right = {tuple(round(v / DEG) for _, v in c.keys): c.p_right for c in result.summary.cells}
    assert p_right[(40, 25)] == p_right[(40, 125)] == 0.0
    assert p_right[(60, 25)] == p_right[(70, 125)] == 1.0
    figures.save(figures.sweep_p_right_map(result.summary), out / "p_right.png")
    figures.save(figures.sweep_t_right_map(result.summary), out / "t_right.png")
    print("wrote", out / "p_right.png", "and", out / "t_right.png")


if __name__ == "__main__":
    main(Path(sys.argv[1]) if len(sys.argv) > 1 else Path("example-output"))
