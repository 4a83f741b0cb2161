"""``selfright calibrate``: fit robot-83g's unknown parameters to the physical robot."""

from __future__ import annotations

import os
import sys
from pathlib import Path
from typing import Annotated, Any

import typer

from selfright import presets as preset_registry
from selfright.cli.options import (
    MAX_WORKERS,
    JsonFlag,
    output_file,
    output_folder,
    writing_outputs,
)
from selfright.cli.output import json_text
from selfright.errors import MAX_TRIALS, check_positive_int, check_trial_count

_BudgetOpt = Annotated[
    int | None,
    typer.Option(
        "--budget",
        help="Evaluations of the symmetric protocol, the starting point included "
        "(default 192; 4 with --quick).",
    ),
]
_SeedOpt = Annotated[int, typer.Option("--seed", help="Seed of the designs and the fit's trials.")]
_TrialsOpt = Annotated[
    int | None,
    typer.Option(
        "--trials", help="Trials per cell of each evaluation (default 2; 1 with --quick)."
    ),
]
_OutOpt = Annotated[
    Path,
    typer.Option(
        "--out",
        help="Folder for calibration.json and the fitted preset file <preset>.toml "
        "(created if needed).",
    ),
]
_OutPresetOpt = Annotated[
    Path | None,
    typer.Option(
        "--out-preset",
        help="Write the fitted preset file (TOML, docs/presets.md) here instead "
        "(default: <out>/<preset>.toml).",
    ),
]
_WorkersOpt = Annotated[
    int | None,
    typer.Option(
        "--workers", help="Threads of the batched rollout, in [1, 256] (default: the CPU count)."
    ),
]
_QuickOpt = Annotated[
    bool,
    typer.Option(
        "--quick", help="A reduced run (3 x 2 grid, 4 evaluations) that tests the pipeline."
    ),
]


def calibrate(
    budget: _BudgetOpt = None,
    seed: _SeedOpt = 0,
    trials: _TrialsOpt = None,
    out: _OutOpt = Path("."),
    out_preset: _OutPresetOpt = None,
    workers: _WorkersOpt = None,
    quick: _QuickOpt = False,
    json_out: JsonFlag = False,
) -> None:
    """Fit robot-83g's unknown parameters to the physical robot's observations."""
    from selfright import calibration

    settings: dict[str, Any] = (
        dict(calibration.QUICK)
        if quick
        else {"budget": calibration.DEFAULT_BUDGET, "trials_per_cell": calibration.FIT_TRIALS}
    )
    if budget is not None:
        settings["budget"] = check_positive_int("--budget", budget, lo=1)
    if trials is not None:
        settings["trials_per_cell"] = check_positive_int("--trials", trials, lo=1)
    _check_trial_budget(settings)
    check_positive_int("--seed", seed, lo=0)
    n = min(os.cpu_count() or 1, MAX_WORKERS) if workers is None else workers
    n = check_positive_int("--workers", n, lo=1, hi=MAX_WORKERS)
    output_folder("--out", out)
    preset_file = output_file("--out-preset", out_preset, ".toml")
    preset_flag = "--out" if preset_file is None else "--out-preset"
    preset_file = out / f"{calibration.PRESET}.toml" if preset_file is None else preset_file
    result = calibration.calibrate(seed=seed, n_threads=n, progress=not json_out, **settings)
    text = json_text(result.to_dict())
    header = [
        f"{result.morphology.name} as fitted by `selfright calibrate` (seed {seed}); "
        "calibration.json has the observations and the design."
    ]
    outputs = [("--out", out / "calibration.json"), (preset_flag, preset_file)]
    with writing_outputs(outputs) as (json_tmp, preset_tmp):
        json_tmp.write_text(text)
        preset_registry.write(result.to_preset(), preset_tmp, header=header)
    if json_out:
        sys.stdout.write(text)
        return
    checks = (result.check or result.fit).observations()
    typer.echo(calibration.format_table(checks))
    typer.echo(
        f"criterion {result.criterion:.4g} (misfit {result.fit.misfit:.4g}; at the "
        f"start {result.start.misfit:.4g}); wrote {out / 'calibration.json'} and "
        f"{preset_file} ({result.wall_time:.1f} s)"
    )


def _check_trial_budget(settings: dict[str, Any]) -> None:
    """Refuse a calibration that plans more than :data:`selfright.errors.MAX_TRIALS` trials."""
    from selfright.experiments import protocols

    n_cells = len(settings.get("theta_wing", protocols.SYMMETRIC_THETA_WING)) * len(
        settings.get("omega_wing", protocols.SYMMETRIC_OMEGA_WING)
    )
    budget, trials = settings["budget"], settings["trials_per_cell"]
    check_trial_count(
        f"--budget {budget} evaluations x {n_cells} cells x {trials} trials per cell",
        budget * n_cells * trials,
        f"use --budget <= {max(1, MAX_TRIALS // (n_cells * trials))}",
    )
