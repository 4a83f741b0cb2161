"""``selfright calibrate``: fit robot-83g's unknown parameters to the physical robot."""

from __future__ import annotations

import hashlib
import os
import sys
from pathlib import Path
from typing import TYPE_CHECKING, Annotated, Any, NamedTuple

import typer

if TYPE_CHECKING:
    from selfright import presets as preset_registry
    from selfright.calibration.cmaes_search import CmaesSearch
    from selfright.calibration.observation_file import ObservationSet
    from selfright.calibration.parameters import ParameterSet
    from selfright.calibration.pipeline import CalibrationResult
    from selfright.calibration.robustness import RobustnessTable
    from selfright.calibration.structure_search import StructureCalibration, StructureSearch
    from selfright.experiments.runners import Runner

from selfright.cli.options import (
    MAX_WORKERS,
    DaskLocalOpt,
    JsonFlag,
    MorphologyOpt,
    PresetOpt,
    SchedulerOpt,
    load_preset,
    output_file,
    output_folder,
    require_extra,
    runner_from_flags,
    writing_outputs,
)
from selfright.cli.output import json_text
from selfright.errors import (
    MAX_TRIALS,
    InputError,
    check_choice,
    check_positive_int,
    check_range,
    check_trial_count,
)

_BudgetOpt = Annotated[
    int | None,
    typer.Option(
        "--budget",
        help="Evaluations of the symmetric protocol, the starting point included "
        "(default 192; 4 with --quick).",
    ),
]
_SeedOpt = Annotated[
    int, typer.Option("--seed", help="Seed of the search's samples and the fit's trials.")
]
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


_SearchOpt = Annotated[
    str,
    typer.Option(
        "--search",
        help="The parameter search: staged (the staged Sobol search), cmaes (CMA-ES in the "
        "fit ranges, resumable from <out>/search-log.jsonl; needs the search extra) or optuna "
        "(with --joint: Optuna's TPE across the --structure robots, resumable likewise).",
    ),
]
_StructureOpt = Annotated[
    list[str] | None,
    typer.Option(
        "--structure",
        help="With --search optuna: a candidate base robot, a preset name or a morphology "
        "file (TOML); repeat it for each structure searched.",
    ),
]
_TimeBudgetOpt = Annotated[
    float | None,
    typer.Option(
        "--time-budget-min",
        help="With --search cmaes or optuna: start no evaluation after this many minutes (> 0).",
    ),
]
_PopulationOpt = Annotated[
    int | None,
    typer.Option(
        "--population",
        help="With --search cmaes: candidates per generation, >= 4 (default 4 + 3 ln d).",
    ),
]
_SigmaOpt = Annotated[
    float | None,
    typer.Option(
        "--sigma",
        help="With --search cmaes: CMA-ES's initial step size, a fraction of each fit range, "
        "in (0, 1] (default 0.2).",
    ),
]
_StartFromBaseOpt = Annotated[
    bool,
    typer.Option(
        "--start-from-base",
        help="With --search cmaes: start at the base robot's own values of the fitted "
        "parameters (clipped into their ranges), such as an earlier fit's preset file, instead "
        "of the parameters' starting values; the prior stays centred on the latter.",
    ),
]
_NoRobustnessOpt = Annotated[
    bool,
    typer.Option(
        "--no-robustness",
        help="With --search cmaes or optuna: skip the robustness table (the misfits at each "
        "fitted parameter's neighbouring values; with optuna, the best structure's).",
    ),
]
_ObservationsOpt = Annotated[
    Path | None,
    typer.Option(
        "--observations",
        help="Your robot's observations, a TOML file (docs/calibration.md; the study's are "
        "examples/observations/robot-83g.toml); default the study's robot-83g and robot-100g.",
    ),
]
_CheckOnlyOpt = Annotated[
    bool,
    typer.Option(
        "--check-only",
        help="With --joint: fit nothing; run the base as given on the protocols' own trials "
        "(root seed 0) and print its observation table (a model-selection row).",
    ),
]
_JointOpt = Annotated[
    bool,
    typer.Option(
        "--joint",
        help="Fit the robot (symmetric observations) and its twin with 17 g more at the "
        "body's CoM (asymmetric observations) together, with one set of shared parameters "
        "(default budget 128; 3 with --quick). The wing joint of the base (--preset or "
        "--morphology, default robot-83g) picks the parameters.",
    ),
]


def calibrate(
    *,
    budget: _BudgetOpt = None,
    seed: _SeedOpt = 0,
    trials: _TrialsOpt = None,
    out: _OutOpt = Path("."),
    out_preset: _OutPresetOpt = None,
    workers: _WorkersOpt = None,
    quick: _QuickOpt = False,
    joint: _JointOpt = False,
    check_only: _CheckOnlyOpt = False,
    observations: _ObservationsOpt = None,
    search: _SearchOpt = "staged",
    time_budget_min: _TimeBudgetOpt = None,
    population: _PopulationOpt = None,
    sigma: _SigmaOpt = None,
    start_from_base: _StartFromBaseOpt = False,
    no_robustness: _NoRobustnessOpt = False,
    structure: _StructureOpt = None,
    preset: PresetOpt = None,
    morphology: MorphologyOpt = None,
    scheduler: SchedulerOpt = None,
    dask_local: DaskLocalOpt = None,
    json_out: JsonFlag = False,
) -> None:
    """Fit a robot's unknown parameters to the physical robot's observations."""
    from selfright.calibration.observation_file import read_observations

    strategy = _SearchFlags(
        search, time_budget_min, population, not no_robustness, sigma, start_from_base
    ).checked()
    obs = None if observations is None else read_observations(observations)
    if check_only and not joint:
        raise InputError("--check-only needs --joint")
    if check_only and strategy.name != "staged":
        raise InputError("--check-only fits nothing: it takes no --search")
    if strategy.name == "optuna" or structure:
        bases = _structures(strategy, structure, joint, preset, morphology)
        settings = _JointSettings(budget, seed, trials, quick, strategy)
        runner = runner_from_flags(scheduler, dask_local, workers)
        _calibrate_structures(settings, out, bases, runner, obs, json_out)
        return
    base = load_preset(preset, morphology, default="robot-83g")
    if joint:
        runner = runner_from_flags(scheduler, dask_local, workers)
        if check_only:
            _check_joint(base, runner, obs, json_out)
        else:
            _calibrate_joint(
                _JointSettings(budget, seed, trials, quick, strategy),
                out,
                base,
                runner,
                obs,
                json_out,
            )
        return
    if scheduler or dask_local:
        raise InputError(
            "--scheduler and --dask-local need --joint; the symmetric calibration runs on "
            "local threads (--workers)"
        )
    _calibrate_symmetric(
        _JointSettings(budget, seed, trials, quick, strategy),
        out,
        out_preset,
        workers,
        base,
        obs,
        json_out,
    )


def _calibrate_symmetric(
    flags: _JointSettings,
    out: Path,
    out_preset: Path | None,
    workers: int | None,
    base: preset_registry.Preset,
    obs: ObservationSet | None,
    json_out: bool,
) -> None:
    """``calibrate``: the symmetric protocol of ``base``, then calibration.json and the preset."""
    from selfright import calibration
    from selfright import presets as preset_registry
    from selfright.calibration.parameters import PITCH_THEN_ROLL

    settings: dict[str, Any] = (
        dict(calibration.QUICK)
        if flags.quick
        else {"budget": calibration.DEFAULT_BUDGET, "trials_per_cell": calibration.FIT_TRIALS}
    )
    if obs is not None and not flags.quick:
        settings.update(theta_wing=obs.theta_wing, omega_wing=obs.omega_wing)
    if flags.budget is not None:
        settings["budget"] = check_positive_int("--budget", flags.budget, lo=1)
    if flags.trials is not None:
        settings["trials_per_cell"] = check_positive_int("--trials", flags.trials, lo=1)
    _check_trial_budget(settings)
    check_positive_int("--seed", flags.seed, lo=0)
    n = min(os.cpu_count() or 1, MAX_WORKERS) if workers is None else workers
    n = check_positive_int("--workers", n, lo=1, hi=MAX_WORKERS)
    output_folder("--out", out)
    preset_file = output_file("--out-preset", out_preset, ".toml")
    preset_flag = "--out" if preset_file is None else "--out-preset"
    name = base.morphology.name
    preset_file = out / f"{name}.toml" if preset_file is None else preset_file
    context = {"calibration": "symmetric", "base": base.morphology, "obs": obs, **settings}
    search = flags.strategy.build(out, settings["budget"], context, PITCH_THEN_ROLL, base)
    result = calibration.calibrate(
        base.morphology,
        seed=flags.seed,
        n_threads=n,
        progress=not json_out,
        targets=None if obs is None else obs.symmetric,
        search=search,
        **settings,
    )
    extra = _search_outputs(result, flags.strategy, search, out, not json_out)
    text = json_text({**result.to_dict(), **extra.document})
    header = [
        f"{name} as fitted by `selfright calibrate` (seed {flags.seed}); "
        "calibration.json has the observations and the design."
    ]
    outputs = [("--out", out / "calibration.json"), (preset_flag, preset_file)]
    with writing_outputs(outputs + extra.outputs(out)) as tmps:
        tmps[0].write_text(text)
        preset_registry.write(result.to_preset(base), tmps[1], header=header)
        extra.write(tmps[2:])
    if json_out:
        sys.stdout.write(text)
        return
    checks = (result.check or result.fit).observations()
    typer.echo(calibration.format_table(checks))
    extra.echo()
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


class _SearchFlags(NamedTuple):
    """The flags of the search strategy as given (``--search`` and its options)."""

    name: str
    time_budget_min: float | None
    population: int | None
    robustness: bool
    sigma: float | None = None
    start_from_base: bool = False

    def checked(self) -> _SearchFlags:
        """These flags, checked before anything runs (one-line errors)."""
        check_choice("--search", self.name, SEARCHES)
        if self.name == "staged":
            for flag, given in (
                ("--time-budget-min", self.time_budget_min is not None),
                ("--population", self.population is not None),
                ("--sigma", self.sigma is not None),
                ("--start-from-base", self.start_from_base),
            ):
                if given:
                    raise InputError(f"{flag} needs --search cmaes")
            if not self.robustness:
                raise InputError("--no-robustness needs --search cmaes or optuna")
            return self
        if self.time_budget_min is not None:
            check_range("--time-budget-min", self.time_budget_min, 0.0, None, lo_open=True)
        if self.name == "optuna":
            for flag, given in (
                ("--population", self.population is not None),
                ("--sigma", self.sigma is not None),
                ("--start-from-base", self.start_from_base),
            ):
                if given:
                    raise InputError(f"{flag} needs --search cmaes, not optuna")
            require_extra("search", "--search optuna needs", ("optuna",))
            return self
        if self.population is not None:
            check_positive_int("--population", self.population, lo=4, hi=10_000)
        if self.sigma is not None:
            check_range("--sigma", self.sigma, 0.0, 1.0, lo_open=True)
        require_extra("search", "--search cmaes needs", ("cmaes",))
        return self

    def build(
        self,
        out: Path,
        budget: int,
        context: dict[str, object],
        parameters: ParameterSet,
        base: preset_registry.Preset,
    ) -> CmaesSearch | None:
        """The strategy of these flags for ``budget`` evaluations, logging into ``out``; None
        for the staged search (each calibration's default).

        Parameters
        ----------
        out : Path
            The calibration's folder, which holds the search's log.
        budget : int
            Evaluations at most.
        context : dict
            What the objective is; its digest goes into the log's header.
        parameters : ParameterSet
            The fitted parameters.
        base : Preset
            The base robot, whose own values of ``parameters`` ``--start-from-base`` starts at.
        """
        if self.name == "staged":
            return None
        from selfright.calibration.cmaes_search import SIGMA0, CmaesSearch
        from selfright.calibration.search_log import LOG_NAME

        digest = hashlib.sha256(repr(sorted(context.items())).encode()).hexdigest()
        minutes = self.time_budget_min
        return CmaesSearch(
            budget,
            population_size=self.population,
            sigma=SIGMA0 if self.sigma is None else self.sigma,
            start=tuple(parameters.values_of(base.morphology, base.variation))
            if self.start_from_base
            else None,
            time_budget=None if minutes is None else 60.0 * minutes,
            log=out / LOG_NAME,
            context={"problem_sha256": digest},
        )


SEARCHES = ("staged", "cmaes", "optuna")
"""The names of ``--search``."""


class _SearchOutputs(NamedTuple):
    """What a search other than the staged one adds: entries of ``calibration.json``, the
    convergence figure and the robustness table."""

    document: dict[str, object]
    figure: Any = None  # the convergence Figure, or None
    lines: tuple[str, ...] = ()

    def outputs(self, out: Path) -> list[tuple[str, Path]]:
        """The extra files, as ``(flag, path)``."""
        return [] if self.figure is None else [("--out", out / "convergence.png")]

    def write(self, tmps: list[Path]) -> None:
        """Write the extra files to their staging paths."""
        if self.figure is not None:
            from selfright.report import figures

            figures.save(self.figure, tmps[0])

    def echo(self) -> None:
        """Print the split and the robustness table."""
        for line in self.lines:
            typer.echo(line)


def _search_outputs(
    result: CalibrationResult[Any],
    flags: _SearchFlags,
    search: CmaesSearch | None,
    out: Path,
    progress: bool,
) -> _SearchOutputs:
    """The split, convergence figure and robustness table of a CMA-ES calibration; nothing
    for the staged search."""
    if search is None:
        return _SearchOutputs({})
    from selfright.calibration.robustness import robustness
    from selfright.calibration.search import convergence
    from selfright.calibration.search_log import SearchLog
    from selfright.report.search_figure import convergence_figure

    fit, check = result.fit.misfit, None if result.check is None else result.check.misfit
    lines = [
        f"misfit at the fit {fit:.4g} (root seed {getattr(result.problem, 'root_seed', '?')}); "
        "on the check "
        + ("skipped" if check is None else f"{check:.4g} (root seed 0, the check's trials)"),
        f"convergence in {out / 'convergence.png'}; the search's log, which a rerun resumes "
        f"from, is {search.log}",
    ]
    doc: dict[str, object] = {}
    if flags.robustness:
        log = (
            None
            if search.log is None
            else SearchLog.open(search.log, search.header(result.parameters, result.seed))
        )
        best = result.history[result.best_index()]
        table = robustness(
            result.problem.evaluate, result.parameters, best, log=log, progress=progress
        )
        doc["robustness"] = table.to_dict()
        lines.append(table.format())
    fig = convergence_figure({result.parameters.name: convergence(result.history)})
    return _SearchOutputs(doc, fig, tuple(lines))


class _JointSettings(NamedTuple):
    """The search flags of ``calibrate --joint`` as given (None: the default)."""

    budget: int | None
    seed: int
    trials: int | None
    quick: bool
    strategy: _SearchFlags


def _calibrate_joint(
    flags: _JointSettings,
    out: Path,
    base: preset_registry.Preset,
    runner: Runner,
    obs: ObservationSet | None,
    json_out: bool,
) -> None:
    """``calibrate --joint``: fit, then write calibration.json and both fitted presets."""
    from selfright import calibration
    from selfright import presets as preset_registry
    from selfright.calibration import joint as joint_fit
    from selfright.calibration.parameters import parameter_set

    grid, budget = _joint_grid_and_budget(flags, obs)
    output_folder("--out", out)
    context = {"calibration": "joint", "base": base.morphology, "obs": obs, "grid": grid}
    fitted = parameter_set(base.morphology)
    search = flags.strategy.build(out, budget, {**context, "check": not flags.quick}, fitted, base)
    with runner:
        result = joint_fit.calibrate_joint(
            base.morphology,
            budget=budget,
            seed=flags.seed,
            grid=grid,
            check=not flags.quick,
            runner=runner,
            progress=not json_out,
            search=search,
            **_target_options(obs),
        )
        extra = _search_outputs(result, flags.strategy, search, out, not json_out)
    light, heavy = result.to_presets(base)
    files = [out / f"{light.morphology.name}.toml", out / f"{heavy.morphology.name}.toml"]
    text = json_text({**result.to_dict(), **extra.document})
    header = [f"{light.morphology.name} as fitted by `selfright calibrate --joint`."]
    outputs = [("--out", out / "calibration.json"), ("--out", files[0]), ("--out", files[1])]
    with writing_outputs(outputs + extra.outputs(out)) as tmps:
        tmps[0].write_text(text)
        preset_registry.write(light, tmps[1], header=header)
        preset_registry.write(heavy, tmps[2], header=header)
        extra.write(tmps[3:])
    if json_out:
        sys.stdout.write(text)
        return
    checks = (result.check or result.fit).observations()
    typer.echo(calibration.format_table(checks))
    extra.echo()
    typer.echo(
        f"criterion {result.criterion:.4g} (misfit {result.fit.misfit:.4g}; at the start "
        f"{result.start.misfit:.4g}); {len(result.history)} evaluations, stopped: "
        f"{result.stopped}; wrote {out / 'calibration.json'}, {files[0]} and {files[1]} "
        f"({result.wall_time:.1f} s)"
    )


def _joint_grid_and_budget(flags: _JointSettings, obs: ObservationSet | None) -> tuple[Any, int]:
    """The fit's grids and the budget of ``calibrate --joint``, checked (one-line errors)."""
    from selfright.calibration import joint as joint_fit

    _check_asymmetric(obs)
    grid = joint_fit.quick_grid() if flags.quick else joint_fit.JointGrid()
    if obs is not None and not flags.quick:
        grid = obs.joint_grid()
    if flags.trials is not None:
        n = check_positive_int("--trials", flags.trials, lo=1)
        grid = joint_fit.JointGrid(grid.theta_wing, grid.omega_wing, n, grid.asymmetric_theta, n)
    budget = joint_fit.JOINT_QUICK_BUDGET if flags.quick else joint_fit.JOINT_BUDGET
    budget = budget if flags.budget is None else check_positive_int("--budget", flags.budget, lo=1)
    check_trial_count(
        f"--budget {budget} evaluations x {grid.n_trials()} trials",
        budget * grid.n_trials(),
        f"use --budget <= {max(1, MAX_TRIALS // grid.n_trials())}",
    )
    check_positive_int("--seed", flags.seed, lo=0)
    return grid, budget


def _check_joint(
    base: preset_registry.Preset, runner: Runner, obs: ObservationSet | None, json_out: bool
) -> None:
    """``calibrate --joint --check-only``: the observation table of ``base`` as given."""
    from selfright import calibration
    from selfright.calibration import joint as joint_fit

    _check_asymmetric(obs)
    grid = joint_fit.check_joint_grid(None if obs is None else obs.joint_grid())
    with runner:
        ev = joint_fit.evaluate_joint(
            base.morphology,
            base.variation,
            grid=grid,
            root_seed=0,
            runner=runner,
            **_target_options(obs),
        )
    if json_out:
        sys.stdout.write(json_text({"preset": base.morphology.name, **ev.to_dict()}))
        return
    typer.echo(calibration.format_table(ev.observations()))
    met = sum(c.met is True for c in ev.observations() if c.weighted)
    n = sum(c.weighted for c in ev.observations())
    typer.echo(
        f"{base.morphology.name} and its twin: misfit {ev.misfit:.4g}; {met} of {n} weighted "
        f"observations met ({ev.wall_time:.1f} s)"
    )


def _check_asymmetric(obs: ObservationSet | None) -> None:
    """Refuse an observation file without the asymmetric observations that --joint fits."""
    if obs is not None and obs.asymmetric is None:
        raise InputError(
            f"--observations {obs.source} has no [asymmetric] table; --joint needs it "
            "(docs/calibration.md)"
        )


def _target_options(obs: ObservationSet | None) -> dict[str, Any]:
    """The keyword arguments of the joint fit that ``obs`` sets."""
    if obs is None:
        return {}
    return {
        "added_mass": obs.added_mass,
        "targets": obs.asymmetric,
        "symmetric_targets": obs.symmetric,
    }


# ---------------------------------------------------------------------------------------------
# The search across structures (`--joint --search optuna --structure A --structure B ...`)


def _structures(
    strategy: _SearchFlags,
    entries: list[str] | None,
    joint: bool,
    preset: str | None,
    morphology: Path | None,
) -> list[preset_registry.Preset]:
    """The base robots of ``--structure``, each a preset name or a morphology file, checked:
    one-line errors for a flag combination that does not search across structures, and for a
    robot given twice."""
    from selfright import presets as preset_registry
    from selfright.calibration.structure_search import same_search_space

    if strategy.name != "optuna":
        raise InputError("--structure needs --search optuna")
    if not joint:
        raise InputError("--search optuna needs --joint: it searches the joint calibration")
    if preset is not None or morphology is not None:
        raise InputError(
            "--search optuna takes its robots from --structure, not --preset or --morphology"
        )
    if not entries:
        raise InputError(
            "--search optuna needs --structure, once per candidate robot (a preset name or a "
            "morphology file)"
        )
    bases: list[preset_registry.Preset] = []
    seen: dict[object, str] = {}
    names: dict[str, str] = {}
    for entry in entries:
        is_preset = entry in preset_registry.PRESETS
        key: object = entry if is_preset else Path(entry).resolve()
        if key in seen:
            raise InputError(f"--structure {entry} is given twice")
        seen[key] = entry
        base = load_preset(entry, None) if is_preset else load_preset(None, Path(entry))
        name = base.morphology.name
        if name in names:
            raise InputError(
                f"--structure {names[name]} and {entry} are both robot {name!r}; each "
                "structure needs a robot of its own name"
            )
        for other, given in zip(bases, names.values(), strict=False):
            if same_search_space(other.morphology, base.morphology):
                raise InputError(
                    f"--structure {given} and {entry} are one structure to the search: every "
                    "field in which they differ is fitted; give one of them"
                )
        names[name] = entry
        bases.append(base)
    return bases


def _calibrate_structures(
    flags: _JointSettings,
    out: Path,
    bases: list[preset_registry.Preset],
    runner: Runner,
    obs: ObservationSet | None,
    json_out: bool,
) -> None:
    """``calibrate --joint --search optuna``: search across the structures of ``bases``, then
    write calibration.json, the best structure's two fitted presets, the log and the
    convergence figure, and print the best structure's robustness table unless
    ``--no-robustness``."""
    from selfright import calibration
    from selfright import presets as preset_registry
    from selfright.calibration import joint as joint_fit
    from selfright.calibration.search import convergence
    from selfright.calibration.search_log import LOG_NAME
    from selfright.calibration.structure_search import StructureSearch, calibrate_structures
    from selfright.report import figures
    from selfright.report.search_figure import structure_convergence_figure

    grid, budget = _joint_grid_and_budget(flags, obs)
    output_folder("--out", out)
    context = {
        "calibration": "joint-structures",
        "bases": [b.morphology for b in bases],
        "obs": obs,
        "grid": grid,
        "check": not flags.quick,
    }
    digest = hashlib.sha256(repr(sorted(context.items())).encode()).hexdigest()
    minutes = flags.strategy.time_budget_min
    search = StructureSearch(
        budget,
        time_budget=None if minutes is None else 60.0 * minutes,
        log=out / LOG_NAME,
        context={"problem_sha256": digest},
    )
    with runner:
        problems = [
            joint_fit.joint_problem(
                b.morphology,
                seed=flags.seed,
                grid=grid,
                check=not flags.quick,
                runner=runner,
                **_target_options(obs),
            )
            for b in bases
        ]
        found = calibrate_structures(problems, search, seed=flags.seed, progress=not json_out)
        table = _structure_robustness(found, search, flags, progress=not json_out)
    result = found.result
    light, heavy = result.to_presets(bases[found.best])
    files = [out / f"{light.morphology.name}.toml", out / f"{heavy.morphology.name}.toml"]
    doc = found.to_dict()
    if table is not None:
        doc["robustness"] = table.to_dict()
    text = json_text(doc)
    header = [
        f"{light.morphology.name} as fitted by `selfright calibrate --joint --search optuna`, "
        "the best of the structures searched."
    ]
    outputs = [("--out", out / "calibration.json"), ("--out", files[0]), ("--out", files[1])]
    fig = structure_convergence_figure(convergence(found.trace.history), found.trace.labels)
    with writing_outputs([*outputs, ("--out", out / "convergence.png")]) as tmps:
        tmps[0].write_text(text)
        preset_registry.write(light, tmps[1], header=header)
        preset_registry.write(heavy, tmps[2], header=header)
        figures.save(fig, tmps[3])
    if json_out:
        sys.stdout.write(text)
        return
    typer.echo(calibration.format_table((result.check or result.fit).observations()))
    _echo_structures(found.summary(), result, out, search)
    if table is not None:
        typer.echo(table.format())


def _structure_robustness(
    found: StructureCalibration[Any],
    search: StructureSearch,
    flags: _JointSettings,
    *,
    progress: bool,
) -> RobustnessTable | None:
    """The best structure's robustness table, its points logged into the search's log; None
    with ``--no-robustness``."""
    from selfright.calibration.structure_search import structure_robustness

    if not flags.strategy.robustness:
        return None
    return structure_robustness(
        found.trace, found.problems, search=search, seed=flags.seed, progress=progress
    )


def _echo_structures(
    rows: list[dict[str, Any]], result: CalibrationResult[Any], out: Path, search: Any
) -> None:
    """Print each structure's line, the best one's fit against its check, and the files."""
    for row in rows:
        best = "" if row["best_criterion"] is None else f"best J {row['best_criterion']:.4g}"
        on_check = "" if row["check_misfit"] is None else f", check {row['check_misfit']:.4g}"
        mark = " (best)" if row["best"] else ""
        n = row["evaluations"]
        count = f"{n} evaluation" + ("" if n == 1 else "s")
        typer.echo(f"{row['structure']}{mark}: {count}, {best}{on_check}")
    check = result.check
    typer.echo(
        f"misfit at the fit {result.fit.misfit:.4g} (root seed "
        f"{getattr(result.problem, 'root_seed', '?')}); on the check "
        + ("skipped" if check is None else f"{check.misfit:.4g} (root seed 0, the check's trials)")
    )
    typer.echo(
        f"stopped: {result.stopped}; convergence in {out / 'convergence.png'}; the search's "
        f"log, which a rerun resumes from, is {search.log}; wrote {out / 'calibration.json'} "
        f"and the best structure's two presets"
    )
