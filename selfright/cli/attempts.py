"""``selfright attempts``: trials under the attempt controller and its simulated IMU
(docs/attempts.md)."""

from __future__ import annotations

import math
from pathlib import Path
from typing import TYPE_CHECKING, Annotated, Any

import typer

from selfright.cli.options import (
    JsonFlag,
    MorphologyOpt,
    NoVariationOpt,
    PresetOpt,
    RobotAssemblyOpt,
    VariationOpt,
    chosen_variation,
    input_file,
    load_preset,
)
from selfright.cli.output import echo_rows, emit_json
from selfright.errors import InputError, check_positive_int, check_range

if TYPE_CHECKING:
    from selfright.sim.attempts import AttemptController, AttemptTrial
    from selfright.sim.robot import Robot
    from selfright.trials.spec import Variation

_AttemptOpt = Annotated[
    Path,
    typer.Option("--attempt", help="Schedule file of one attempt, timed from its start."),
]
_BackgroundOpt = Annotated[
    Path | None,
    typer.Option(
        "--background",
        help="Schedule file of motions that run from detection on (a swinging leg).",
    ),
]
_PeriodOpt = Annotated[
    float, typer.Option("--period-s", help="Longest attempt, motions and wait (s).")
]
_AttemptsOpt = Annotated[int, typer.Option("--attempts", help="Most attempts N, >= 1.")]
_MaxTimeOpt = Annotated[
    float,
    typer.Option("--max-time-s", help="No attempt starts later than this after the first (s)."),
]
_FirstDelayOpt = Annotated[
    float, typer.Option("--first-delay-s", help="From detection to the first attempt (s).")
]
_PolicyOpt = Annotated[
    str,
    typer.Option(
        "--policy", help="repeat, alternate, escalate or random-phase (docs/attempts.md)."
    ),
]
_PolicyVarOpt = Annotated[
    list[str] | None,
    typer.Option("--policy-var", help="A servo variable the policy changes; repeatable."),
]
_AsymmetryOpt = Annotated[
    float, typer.Option("--asymmetry", help="alternate: the lesser side's scale is 1 - this.")
]
_EscalateOpt = Annotated[
    tuple[float, float],
    typer.Option("--escalate", help="escalate: the first attempt's scale and its step."),
]
_PhaseWindowOpt = Annotated[
    float, typer.Option("--phase-window-s", help="random-phase: delays drawn in U(0, this) s.")
]
_RateOpt = Annotated[float, typer.Option("--imu-rate-hz", help="IMU sample rate (Hz), > 0.")]
_LatencyOpt = Annotated[float, typer.Option("--imu-latency-s", help="IMU latency (s), >= 0.")]
_NoiseOpt = Annotated[
    float,
    typer.Option("--imu-noise-deg", help="Orientation noise per sample, s.d. per axis (deg)."),
]
_GyroNoiseOpt = Annotated[
    float, typer.Option("--imu-gyro-noise-deg-s", help="Gyro noise per sample, s.d. (deg/s).")
]
_BiasOpt = Annotated[
    float, typer.Option("--imu-bias-deg", help="Orientation bias per trial, s.d. per axis (deg).")
]
_GyroBiasOpt = Annotated[
    float, typer.Option("--imu-gyro-bias-deg-s", help="Gyro bias per trial, s.d. (deg/s).")
]
_SettleOpt = Annotated[
    tuple[float, float],
    typer.Option(
        "--settle", help="Settled: every gyro axis below RATE deg/s for WINDOW s (RATE 0: never)."
    ),
]
_TrialsOpt = Annotated[int, typer.Option("--trials", help="Trials, seeds SEED, SEED + 1, ...")]
_SeedOpt = Annotated[int, typer.Option("--seed", help="Seed of the first trial.")]
_ThreadsOpt = Annotated[int, typer.Option("--threads", help="Rollout threads.")]
_ParquetOpt = Annotated[
    Path | None,
    typer.Option(
        "--parquet", help="Also write one row per attempt to this Parquet file (docs/attempts.md)."
    ),
]


def attempts(
    *,
    attempt: _AttemptOpt,
    assembly: RobotAssemblyOpt = None,
    preset: PresetOpt = None,
    morphology: MorphologyOpt = None,
    background: _BackgroundOpt = None,
    period_s: _PeriodOpt = 2.0,
    n_attempts: _AttemptsOpt = 5,
    max_time_s: _MaxTimeOpt = 10.0,
    first_delay_s: _FirstDelayOpt = 0.0,
    policy: _PolicyOpt = "repeat",
    policy_var: _PolicyVarOpt = None,
    asymmetry: _AsymmetryOpt = 0.5,
    escalate: _EscalateOpt = (0.6, 0.2),
    phase_window_s: _PhaseWindowOpt = 0.4,
    imu_rate_hz: _RateOpt = 56.0,
    imu_latency_s: _LatencyOpt = 0.0,
    imu_noise_deg: _NoiseOpt = 0.0,
    imu_gyro_noise_deg_s: _GyroNoiseOpt = 0.0,
    imu_bias_deg: _BiasOpt = 0.0,
    imu_gyro_bias_deg_s: _GyroBiasOpt = 0.0,
    settle: _SettleOpt = (11.459155902616466, 0.2),
    trials: _TrialsOpt = 1,
    seed: _SeedOpt = 0,
    threads: _ThreadsOpt = 1,
    no_variation: NoVariationOpt = False,
    variation: VariationOpt = None,
    parquet: _ParquetOpt = None,
    json_out: JsonFlag = False,
) -> None:
    """Run trials in attempts until righted: an IMU detects the overturn, each attempt runs
    a schedule, the robot settles, the IMU checks upright; up to N attempts or T seconds.

    Prints each trial's attempts to right, time to right, actuator work (J), mode of the
    righting (roll or pitch) and the outcome of every attempt.
    """
    from selfright.cli.options import output_file
    from selfright.sim.attempts import run_attempts

    parquet = output_file("--parquet", parquet, ".parquet")
    imu = _imu_flags(
        imu_rate_hz,
        imu_latency_s,
        (imu_noise_deg, imu_gyro_noise_deg_s, imu_bias_deg, imu_gyro_bias_deg_s),
    )
    n_attempts = check_positive_int("--attempts", n_attempts, lo=1, hi=1000)
    trials = check_positive_int("--trials", trials, lo=1, hi=100000)
    seed = check_positive_int("--seed", seed, lo=0)
    threads = check_positive_int("--threads", threads, lo=1, hi=256)
    robot, own = _robot(assembly, preset, morphology)
    controller = _controller(
        attempt,
        background,
        timing=(period_s, n_attempts, max_time_s, first_delay_s),
        policy=(policy, tuple(policy_var or ()), asymmetry, escalate, phase_window_s),
        imu=imu,
        settle=settle,
    )
    var = chosen_variation(own, no_variation, variation)
    out = run_attempts(
        robot, controller, range(seed, seed + trials), variation=var, n_threads=threads
    )
    doc = _document(controller, out)
    if parquet is not None:
        from selfright.experiments.attempt_table import write_attempt_table

        write_attempt_table(parquet, out, doc["controller"])
        doc["parquet"] = str(parquet)
    if json_out:
        emit_json(doc)
        return
    echo_rows(
        (k, f"{v:.6g}" if isinstance(v, float) else str(v)) for k, v in doc["summary"].items()
    )
    for t in doc["trials"]:
        outcomes = "".join("R" if a["righted"] else "." for a in t["attempts"])
        echo_rows([(f"seed {t['seed']}", f"attempts {outcomes or '-'}  mode {t['mode']}")])


def _imu_flags(rate: float, latency: float, noise: tuple[float, float, float, float]) -> Any:
    """The IMU flags, checked: an ImuModel (SI units)."""
    from selfright.sim.imu import ImuModel

    if not math.isfinite(rate) or rate <= 0:
        raise InputError(f"--imu-rate-hz must be > 0 Hz, got {rate:g}")
    check_range("--imu-rate-hz", rate, 0.0, 10000.0, lo_open=True, unit="Hz")
    check_range("--imu-latency-s", latency, 0.0, 10.0, unit="s")
    names = ("--imu-noise-deg", "--imu-gyro-noise-deg-s", "--imu-bias-deg", "--imu-gyro-bias-deg-s")
    for name, value in zip(names, noise, strict=True):
        check_range(name, value, 0.0, 90.0, unit="deg" if name.endswith("deg") else "deg/s")
    rad = [math.radians(v) for v in noise]
    return ImuModel(rate, latency, rad[0], rad[1], rad[2], rad[3])


def _robot(
    assembly: Path | None, preset: str | None, morphology: Path | None
) -> tuple[Robot | Any, Variation | Any]:
    """The robot of ``--assembly`` (else ``--preset`` or ``--morphology``) and its variation."""
    if assembly is None:
        chosen = load_preset(preset, morphology)
        return chosen.morphology, chosen
    if preset is not None or morphology is not None:
        raise InputError("give --assembly alone, not with --preset or --morphology")
    from selfright.geometry.assembly import load_assembly
    from selfright.presets import ASSUMED_VARIATION
    from selfright.sim.robot_assembly import robot_of_assembly
    from selfright.trials.spec import variation_from_toml_dict

    input_file("--assembly", assembly)
    asm = load_assembly(assembly)
    own = variation_from_toml_dict(asm.variation or {}, ASSUMED_VARIATION, source=str(assembly))
    return robot_of_assembly(asm), own


def _controller(
    attempt: Path,
    background: Path | None,
    *,
    timing: tuple[float, int, float, float],
    policy: tuple[str, tuple[str, ...], float, tuple[float, float], float],
    imu: Any,
    settle: tuple[float, float],
) -> AttemptController:
    """The controller of the flags (their names in the messages)."""
    from selfright.cli.options import load_schedule
    from selfright.sim.attempts import AttemptController, AttemptPolicy

    period, n, max_time, first_delay = timing
    check_range("--period-s", period, 0.0, 600.0, lo_open=True, unit="s")
    check_range("--max-time-s", max_time, 0.0, 3600.0, lo_open=True, unit="s")
    check_range("--first-delay-s", first_delay, 0.0, 600.0, unit="s")
    rate = check_range("--settle RATE", settle[0], 0.0, 5000.0, unit="deg/s")
    window = check_range("--settle WINDOW", settle[1], 0.0, 60.0, unit="s")
    kind, variables, asymmetry, (start, step), window_s = policy
    input_file("--attempt", attempt)
    att = load_schedule(attempt)
    bg = None
    if background is not None:
        input_file("--background", background)
        bg = load_schedule(background)
    pol = AttemptPolicy(kind, variables, asymmetry, start, step, window_s)
    return AttemptController(
        att,
        period,
        n,
        max_time,
        background=bg,
        first_delay=first_delay,
        policy=pol,
        imu=imu,
        settle_rate=math.radians(rate),
        settle_window=window,
    )


def _document(controller: AttemptController, out: list[AttemptTrial]) -> dict[str, Any]:
    """The JSON document: the controller, a summary and every trial."""
    from selfright.sim.attempts import summary

    c = controller
    return {
        "controller": {
            "attempt": c.attempt.name,
            "background": None if c.background is None else c.background.name,
            "period_s": c.period,
            "max_attempts": c.max_attempts,
            "max_time_s": c.max_time,
            "first_delay_s": c.first_delay,
            "policy": c.policy.kind,
            "imu_rate_hz": c.imu.rate,
            "imu_latency_s": c.imu.latency,
        },
        "summary": summary(out),
        "trials": [t.to_json() for t in out],
    }
