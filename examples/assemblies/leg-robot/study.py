"""The leg-assisted winged robot's study (docs/leg-robot.md): landscape barriers, the paper's
open-loop protocol over wing and leg amplitudes, the feedback policies, and a frame strip.

Usage (from the repository root)::

    python examples/assemblies/leg-robot/study.py --trials 5 --threads 2 --out docs/figures/leg-robot

It writes ``barriers.png``, ``p_right.png``, ``roll-strip.png`` (if offscreen rendering works)
and ``study.json`` (every number of the figures) into ``--out``. The computing is in
:mod:`selfright.experiments.leg_robot` and :mod:`selfright.sim.attempts`, the drawing in
:mod:`selfright.report.leg_robot_figures`.
"""

from __future__ import annotations

import argparse
import json
import time
from pathlib import Path

import numpy as np

from selfright.experiments.leg_robot import landscape_barriers, p_right_table, protocol_grid
from selfright.geometry.assembly import load_assembly
from selfright.presets import ASSUMED_VARIATION
from selfright.report import leg_robot_figures as figures
from selfright.sim.attempts import AttemptController, AttemptPolicy, run_attempts, summary
from selfright.sim.imu import ImuModel
from selfright.sim.robot_assembly import robot_of_assembly
from selfright.sim.schedule import read_schedule
from selfright.units import DEG

HERE = Path(__file__).resolve().parent
WINGS = ("pitch_left", "pitch_right")


def policies(robot, n_trials: int, threads: int) -> dict:
    """The four feedback policies on wings 83 deg, leg 30 deg, a noisy IMU with latency."""
    imu = ImuModel(
        rate=56.0,
        latency=0.02,
        orientation_noise=1.0 * DEG,
        gyro_noise=2.0 * DEG,
        gyro_bias=1.0 * DEG,
    )
    out = {}
    for kind in ("repeat", "alternate", "escalate", "random-phase"):
        c = AttemptController(
            read_schedule(HERE / "schedules" / "attempt-wing83.toml"),
            period=2.0,
            max_attempts=5,
            max_time=10.0,
            background=read_schedule(HERE / "schedules" / "leg30.toml"),
            first_delay=0.4,
            policy=AttemptPolicy(kind),
            imu=imu,
        )
        trials = run_attempts(
            robot, c, range(n_trials), variation=ASSUMED_VARIATION, n_threads=threads
        )
        out[kind] = summary(trials)
    return out


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__)
    parser.add_argument("--trials", type=int, default=5)
    parser.add_argument("--threads", type=int, default=2)
    parser.add_argument("--out", type=Path, default=Path("docs/figures/leg-robot"))
    args = parser.parse_args()
    args.out.mkdir(parents=True, exist_ok=True)
    asm = load_assembly(HERE / "leg-robot.toml")
    robot = robot_of_assembly(asm)
    t0 = time.perf_counter()
    barriers = landscape_barriers(asm, WINGS, np.arange(0.0, 91.0, 5.0) * DEG, fixed={"leg": 0.0})
    figures.barrier_figure(barriers).savefig(args.out / "barriers.png", dpi=110)
    t1 = time.perf_counter()
    wing_amps = np.array([60.0, 72.0, 83.0]) * DEG
    leg_amps = np.array([0.0, 15.0, 30.0, 45.0]) * DEG
    grid = protocol_grid(
        robot,
        wing_amps,
        leg_amps,
        n_trials=args.trials,
        variation=ASSUMED_VARIATION,
        n_threads=args.threads,
    )
    table = p_right_table(grid)
    figures.p_right_figure(table).savefig(args.out / "p_right.png", dpi=110)
    t2 = time.perf_counter()
    doc = {
        "trials_per_cell": args.trials,
        "barriers_mJ": {
            f"{w / DEG:g}": {"pitch": 1e3 * p, "roll": 1e3 * r, "minimax": 1e3 * b}
            for w, p, r, b in zip(
                barriers.wing, barriers.pitch, barriers.roll, barriers.barrier, strict=True
            )
        },
        "protocol": {f"wing {w / DEG:g} leg {g / DEG:g}": v for (w, g), v in sorted(table.items())},
        "errors": [t.error for t in grid if t.error is not None],
        "policies_wing83_leg30": policies(robot, args.trials * 2, args.threads),
        "wall_s": {"landscape": t1 - t0, "protocol": t2 - t1, "policies": time.perf_counter() - t2},
    }
    doc["strip"] = strip(robot, grid, args)
    (args.out / "study.json").write_text(json.dumps(doc, indent=1, default=float) + "\n")
    print(json.dumps(doc, indent=1, default=float))


def strip(robot, grid, args) -> str:
    """A frame strip of the first roll success, if offscreen rendering works here."""
    from selfright.sim.attempts import cycling_protocol
    from selfright.sim.render import check_gl
    from selfright.sim.render_robot import render_robot_frames
    from selfright.sim.rollout import run_trials
    from selfright.sim.trial import TrialSpec

    reason = check_gl()
    if reason is not None:
        return f"not rendered: {reason}"
    rolls = [t for t in grid if t.mode == "roll"]
    if not rolls:
        return "not rendered: no roll success"
    t = rolls[0]
    s = cycling_protocol(
        WINGS, "leg", wing_amplitude=t.wing_amplitude, leg_amplitude=t.leg_amplitude
    )
    result = run_trials(robot, [TrialSpec.scheduled(s, t.seed, ASSUMED_VARIATION, duration=10.0)])[
        0
    ]
    from selfright.experiments.leg_robot import UPRIGHT_CONE
    from selfright.sim.imu import dorsal_up

    first = (0.4 if t.leg_amplitude > 0 else 0.0) + 2.0 * (t.righting_attempt - 1)
    series = result.series
    up = (dorsal_up(series.quat) >= np.cos(UPRIGHT_CONE)) & (series.t >= first)
    t_up = float(series.t[int(np.argmax(up))])
    times = np.linspace(first, t_up + 0.2, 6)
    frames = render_robot_frames(robot, result, times, width=240, height=180)
    figures.strip_figure(frames, times).savefig(args.out / "roll-strip.png", dpi=100)
    return (
        f"wings {t.wing_amplitude / DEG:g} deg, leg {t.leg_amplitude / DEG:g} deg, seed {t.seed}, "
        f"attempt {t.righting_attempt}"
    )


if __name__ == "__main__":
    main()
