"""A tracked trial, end to end: markers of your own, the files, the rigid fit and the analysis.

A biomechanist's marker set (five markers on the body, in mm) is placed along a simulated trial
of robot-83g as a camera would see it (100 frames/s, 0.5 mm of noise, one marker hidden for
0.2 s), written as a DLTdv-style xyzpts CSV and a marker definition, read back, fitted and
analysed like real tracking data (docs/tutorials/biomechanist.md). The tracked metrics agree
with the simulation's own.

Run: python examples/tracked_trial.py [OUTPUT_FOLDER]  (default ./example-output)
"""

from __future__ import annotations

import math
import sys
from pathlib import Path

import numpy as np

from selfright import presets
from selfright.sim.rollout import run_trials
from selfright.sim.trial import TrialSpec
from selfright.trials import analysis, tracking

DEG = math.pi / 180.0
FPS = 100.0  # frames/s, the study's camera
MARKERS_MM = {  # on the body box of robot-83g, in the body frame B (docs/conventions.md)
    "head_left": (-5.0, 20.0, 25.0),
    "head_right": (-5.0, -20.0, 25.0),
    "mid": (-40.0, 0.0, 25.0),
    "tail_left": (-75.0, 20.0, 20.0),
    "tail_right": (-75.0, -20.0, 5.0),
}


def main(out: Path) -> None:
    print("writing into", out)
    m = presets.get("robot-83g")
    spec = TrialSpec(60 * DEG, 60 * DEG, 125 * DEG, 125 * DEG, 1, presets.variation("robot-83g"))
    (result,) = run_trials(m, [spec])
    camera = analysis.resample(result.series, FPS)
    body = {name: np.array(p) / 1000.0 for name, p in MARKERS_MM.items()}
    world = tracking.virtual_markers(camera, body, noise_std=0.0005, seed=7)
    world[40:60, 2, :] = np.nan  # "mid" hidden behind a wing for 20 frames

    out.mkdir(parents=True, exist_ok=True)
    csv = tracking.write_xyzpts(out / "trial_xyzpts.csv", world, list(body))
    definition = out / "trial.markers.json"
    definition.write_text(
        '{"format": "selfright-markers/1", "units": "mm", "xyzpts_units": "m", "markers": {'
        + ", ".join(f'"{k}": {list(v)}' for k, v in MARKERS_MM.items())
        + "}}\n"
    )

    t0 = float(camera.t[0])
    trial = tracking.read_tracking(
        csv,
        definition,
        FPS,
        t_open_start=camera.t_open_start - t0,
        t_open_end=camera.t_open_end - t0,
    )
    tracked = analysis.analyse(trial.series)
    simulated = result.metrics
    print(
        f"fitted {int(trial.fit.fitted.sum())} of {len(trial.fit.fitted)} frames, "
        f"median residual {1000 * float(np.nanmedian(trial.fit.rms_residual)):.2f} mm"
    )
    print(f"{'':<10}{'outcome':>10}{'t_rise (s)':>12}{'t_fall (s)':>12}{'beta (deg)':>12}")
    for name, x in (("simulated", simulated), ("tracked", tracked)):
        print(f"{name:<10}{x.outcome:>10}{x.t_rise:12.3f}{x.t_fall:12.3f}{x.beta / DEG:12.1f}")
    assert tracked.outcome == simulated.outcome == "success"
    assert abs(tracked.t_right - simulated.t_right) < 0.03  # s, a few frames at 100 frames/s


if __name__ == "__main__":
    main(Path(sys.argv[1]) if len(sys.argv) > 1 else Path("example-output"))
