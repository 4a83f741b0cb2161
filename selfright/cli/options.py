"""Options and checks that several commands share: the robot to use and the output paths.

Every output path follows one rule (README, "The command line"): it is checked before any
work is done; missing folders on its way are made when it is written, and removed again if
the write fails; an OS error is one line naming the flag; and file names made from a
morphology's name are sanitised (:func:`file_stem`) so that they stay in the folder asked for.
"""

from __future__ import annotations

import hashlib
import os
import re
import tempfile
from collections.abc import Iterator, Sequence
from contextlib import contextmanager
from pathlib import Path
from typing import TYPE_CHECKING, Annotated, Any

import typer

from selfright.atomic import staged_files, written_folders
from selfright.errors import InputError, check_positive_int
from selfright.file_safety import STAGING_ROOM, staged_target

if TYPE_CHECKING:
    from selfright import presets as preset_registry
    from selfright.experiments.runners import Runner
    from selfright.geometry.ground import Ground
    from selfright.geometry.morphology import Morphology
    from selfright.sim.schedule import Schedule
    from selfright.trials.spec import Variation

PRESET_NAMES = ("robot-83g", "robot-100g", "study-planar-robot", "cockroach")
"""The presets that ``--help`` lists, :data:`selfright.presets.NAMES` in its order, written out
so that the help does not import the registry, which loads numpy (docs/cli.md); a test checks
that the two agree."""


def _hide_flag_types() -> None:
    """Show no value type (``<bool>``) for plain on/off flags in ``--help``: they take no
    value. Typer has no setting for it, so its option class's type display is wrapped once."""
    from typer.core import TyperOption

    shown = TyperOption.display_type_rich
    if getattr(shown, "_selfright_flags_hidden", False):
        return

    def display_type_rich(self: TyperOption, ctx: object) -> str | None:
        if getattr(self, "is_flag", False) and not getattr(self, "count", False):
            return None
        return shown(self, ctx)  # type: ignore[arg-type]

    display_type_rich._selfright_flags_hidden = True  # type: ignore[attr-defined]
    TyperOption.display_type_rich = display_type_rich  # type: ignore[method-assign]


_hide_flag_types()

JsonFlag = Annotated[bool, typer.Option("--json", help="Print one JSON document on stdout.")]
PresetOpt = Annotated[
    str | None,
    typer.Option("--preset", help=f"Preset name: {', '.join(PRESET_NAMES)}."),
]
MorphologyOpt = Annotated[
    Path | None,
    typer.Option("--morphology", help="Morphology file (TOML, units in the key names)."),
]
RobotAssemblyOpt = Annotated[
    Path | None,
    typer.Option(
        "--assembly",
        help="Robot assembly file (TOML with servo, trial and contact tables, or a "
        "[source] table naming an MJCF or URDF file; docs/robots.md) in place of --preset "
        "or --morphology.",
    ),
]
ScheduleOpt = Annotated[
    Path | None,
    typer.Option(
        "--schedule",
        help="Motion schedule file (TOML, docs/schedules.md): the commands of every servo "
        "variable, in place of the opening flags.",
    ),
]
NoVariationOpt = Annotated[
    bool,
    typer.Option(
        "--no-variation",
        help="Zero trial-to-trial variation (default: the preset's own; for --morphology, "
        "its variation table, else the assumed starting values).",
    ),
]

VariationOpt = Annotated[
    list[str] | None,
    typer.Option(
        "--variation",
        help="Set one source of trial-to-trial variation, as KEY=VALUE with the key of a "
        "morphology file's variation table (pitch_rad, roll_rad, yaw_rad, friction_scale, "
        "delay_s, speed_scale, friction_part_scale), on top of the default or of "
        "--no-variation; repeatable.",
    ),
]


def chosen_variation(
    chosen: preset_registry.Preset | Variation, no_variation: bool, settings: list[str] | None
) -> Variation:
    """The trial-to-trial variation that ``--no-variation`` and ``--variation`` choose.

    The base is the preset's (or file's) own variation, or none with ``no_variation``; each
    ``KEY=VALUE`` of ``settings`` then replaces one source, so ``--no-variation --variation
    pitch_rad=0.035`` varies the start pitch alone (docs/simulation.md).

    Parameters
    ----------
    chosen : Preset or Variation
        The preset or morphology file of the command, or the variation of its robot.
    no_variation : bool
        The value of ``--no-variation``.
    settings : list of str or None
        The values of ``--variation``.
    """
    from selfright.trials.spec import VARIATION_TOML_KEYS, Variation, variation_from_toml_dict

    own = chosen if isinstance(chosen, Variation) else chosen.variation
    base = Variation.none() if no_variation else own
    table: dict[str, object] = {}
    for text in settings or ():
        key, eq, value = text.partition("=")
        key = key.strip()
        try:
            number = float(value)
        except ValueError:
            number = None
        if not eq or number is None:
            raise InputError(
                f"--variation must be KEY=VALUE with a number, got {text!r}; valid keys: "
                + ", ".join(VARIATION_TOML_KEYS.values())
            )
        if key in table:
            raise InputError(f"--variation sets {key} twice")
        table[key] = number
    return variation_from_toml_dict(table, base, source="--variation")


WorkersOpt = Annotated[
    int | None,
    typer.Option(
        "--workers", help="Threads of the local runner, in [1, 256] (default: the CPU count)."
    ),
]
SchedulerOpt = Annotated[
    str | None,
    typer.Option("--scheduler", help="Run on the Dask scheduler at tcp://HOST:PORT."),
]
DaskLocalOpt = Annotated[
    int | None,
    typer.Option("--dask-local", help="Run on a local Dask cluster of N worker processes."),
]


def load_preset(
    preset: str | None, morphology: Path | None, default: str | None = None
) -> preset_registry.Preset:
    """The preset named by ``--preset``, or the file ``--morphology`` (a morphology or preset
    file; without a ``[variation]`` table it gets the assumed starting values, docs/presets.md).

    Parameters
    ----------
    preset : str or None
        The value of ``--preset``: a name of :data:`selfright.presets.PRESETS`.
    morphology : Path or None
        The value of ``--morphology``: a TOML file. Giving both options is an error.
    default : str, optional
        The preset used when neither option is given; None: one of them is required.
    """
    from selfright import presets as preset_registry

    if preset is not None and morphology is not None:
        raise InputError("give either --preset or --morphology, not both")
    if morphology is not None:
        input_file("--morphology", morphology)
        return preset_registry.read(morphology)
    name = preset if preset is not None else default
    if name is None:
        raise InputError(
            f"--preset or --morphology is required; presets: {', '.join(preset_registry.PRESETS)}"
        )
    return preset_registry.load(name)


def load_morphology(
    preset: str | None, morphology: Path | None, default: str | None = None
) -> Morphology:
    """The morphology named by ``--preset`` or read from ``--morphology``.

    Parameters
    ----------
    preset, morphology, default
        As for :func:`load_preset`.
    """
    return load_preset(preset, morphology, default).morphology


def warn_mujoco_release(p: preset_registry.Preset) -> None:
    """Say once on stderr if ``p`` was calibrated with another MuJoCo release than this one.

    Parameters
    ----------
    p : Preset
        Its recorded MuJoCo release is compared with the installed one.
    """
    from selfright import presets as preset_registry

    message = preset_registry.mujoco_mismatch(p)
    if message is not None:
        typer.echo(f"warning: {message}", err=True)


EXTRAS = {
    "video": ("imageio", "imageio_ffmpeg"),
    "dask": ("dask", "distributed"),
    "hdf5": ("h5py",),
    "decompose": ("coacd",),
    "search": ("cmaes", "optuna"),
}
"""The optional extras of the toolkit and the modules each installs (docs/cli.md)."""


def require_extra(extra: str, needs: str, modules: Sequence[str] | None = None) -> None:
    """Fail at once, before any work, if a module of the optional ``extra`` is missing.

    The modules are looked up without being imported, so the check costs next to nothing.

    Parameters
    ----------
    extra : str
        A key of :data:`EXTRAS`, as ``pip install 'selfright[EXTRA]'`` names it.
    needs : str
        What needs it, the start of the one-line error (``"video output needs"``).
    modules : sequence of str, optional
        The modules needed (default: all of the extra's).

    Raises
    ------
    InputError
        ``<needs> the '<extra>' extra: pip install 'selfright[<extra>]'`` if one is missing.
    """
    import importlib.util

    def importable(name: str) -> bool:
        try:
            return importlib.util.find_spec(name) is not None
        except (ImportError, ValueError):  # a module set to None, or one without a spec
            return False

    if not all(importable(name) for name in (EXTRAS[extra] if modules is None else modules)):
        raise InputError(f"{needs} the '{extra}' extra: pip install 'selfright[{extra}]'")


MAX_WORKERS = 256
"""The most threads that ``--workers`` may ask for (the batched rollout's limit)."""


def runner_from_flags(scheduler: str | None, dask_local: int | None, workers: int | None) -> Runner:
    """The local runner, or a Dask one with ``--scheduler`` or ``--dask-local``, checked.

    Parameters
    ----------
    scheduler : str or None
        ``--scheduler``: the address ``tcp://HOST:PORT`` of a running Dask scheduler.
    dask_local : int or None
        ``--dask-local``: worker processes of a local Dask cluster.
    workers : int or None
        ``--workers``: threads of the local runner; None: the CPU count.
    """
    from selfright.experiments import runners

    if scheduler is not None and dask_local is not None:
        raise InputError("give either --scheduler or --dask-local, not both")
    dask = scheduler is not None or dask_local is not None
    if dask and workers is not None:
        raise InputError(
            "--workers sets the local runner's threads; Dask runs one thread per "
            "worker, so do not give it with --scheduler or --dask-local"
        )
    if dask_local is not None:
        check_positive_int("--dask-local", dask_local, lo=1, hi=MAX_WORKERS)
    if dask:
        require_extra("dask", "Dask sweeps need")
        return runners.DaskRunner(scheduler=scheduler, local_workers=dask_local)
    n = min(os.cpu_count() or 1, MAX_WORKERS) if workers is None else workers
    return runners.LocalRunner(workers=check_positive_int("--workers", n, lo=1, hi=MAX_WORKERS))


NAME_MAX = 255
"""Bytes of one file or folder name that common file systems allow (ext4, XFS, APFS, NTFS)."""

PATH_MAX = 4096
"""Bytes of a whole path that Linux allows."""

_STAGING_ROOM = 2 * STAGING_ROOM + 12
"""Bytes of a file name that staging needs: the hidden ``.<stem>.<pid>-<random>.tmp<suffix>``
name of :mod:`selfright.file_safety`, staged once more by some writers, and
``<stem>.markers.json``."""

STEM_MAX = 80
"""Characters of a file stem made from a morphology's name (:func:`file_stem`)."""


def output_file(flag: str, path: Path | None, suffix: str | None) -> Path | None:
    """Check an output file flag before any work is done, so that bad paths fail early.

    The rule of every output path (README, "The command line"): missing folders on the way
    are made when the output is written, the nearest existing one must be a folder this
    process can write into, and the target itself must not be a folder or a special file.

    Parameters
    ----------
    flag : str
        The option, as error messages name it (``"--video"``).
    path : Path or None
        The option's value; None (not given) is returned as it is.
    suffix : str or None
        The lower-case suffix the file must have (``".mp4"``); None: any.
    """
    if path is None:
        return None
    if suffix is not None and path.suffix.lower() != suffix:
        raise InputError(f"{flag} must name a {suffix} file, got {str(path)!r}")
    _check_names(flag, path, NAME_MAX - _STAGING_ROOM)
    if path.is_dir():
        raise InputError(f"{flag} must name a file, got the folder {str(path)!r}")
    if path.exists() and not path.is_file():
        raise InputError(f"{flag} must name a regular file, got the special file {str(path)!r}")
    _check_writable_folder(flag, path.parent)
    return path


def output_folder(flag: str, path: Path | None) -> Path | None:
    """Check an output folder flag before any work is done (the rule of :func:`output_file`).

    Parameters
    ----------
    flag : str
        The option, as error messages name it (``"--plot-dir"``).
    path : Path or None
        The option's value: an existing folder this process can write into, or one to be made
        (with any missing folders above it) when the output is written; None (not given) is
        returned as it is.
    """
    if path is None:
        return None
    _check_names(flag, path, NAME_MAX)
    if path.exists() and not path.is_dir():
        raise InputError(f"{flag} must be a folder, but {str(path)!r} is an existing file")
    _check_writable_folder(flag, path)
    return path


def check_plot_folder(plot_dir: Path | None) -> None:
    """``--plot-dir`` must be a folder that can be written, or be creatable (:func:`output_folder`).

    Parameters
    ----------
    plot_dir : Path or None
        The value of ``--plot-dir``; None: not given, nothing to check.
    """
    output_folder("--plot-dir", plot_dir)


def input_file(flag: str, path: Path | None) -> Path | None:
    """An input file flag must not name a folder (a missing file is reported by its reader).

    Parameters
    ----------
    flag : str
        The option, as error messages name it (``"--morphology"``).
    path : Path or None
        The option's value; returned as it is.
    """
    if path is not None:
        _check_names(flag, path, NAME_MAX)
        if path.is_dir():
            raise InputError(f"{flag} must name a file, got the folder {str(path)!r}")
    return path


def _check_names(flag: str, path: Path, name_max: int) -> None:
    """Every name in ``path`` fits the file system, the last one with ``name_max`` bytes."""
    if len(os.fsencode(str(path.absolute()))) > PATH_MAX - _STAGING_ROOM:
        raise InputError(f"{flag}: the path must be shorter than {PATH_MAX - _STAGING_ROOM} bytes")
    *folders, last = path.parts or (".",)
    for part in folders:
        if len(os.fsencode(part)) > NAME_MAX:
            raise InputError(
                f"{flag}: a folder name must be at most {NAME_MAX} bytes, got "
                f"{len(os.fsencode(part))} ({part[:20]}...)"
            )
    if len(os.fsencode(last)) > name_max:
        raise InputError(
            f"{flag}: the name must be at most {name_max} bytes, got "
            f"{len(os.fsencode(last))} ({last[:20]}...)"
        )


def _check_writable_folder(flag: str, folder: Path) -> None:
    """The nearest existing folder of ``folder`` (itself or above) is one this process can
    write into: a probe file is made there and removed."""
    existing = folder
    while not existing.exists() and existing.parent != existing:
        existing = existing.parent
    if not existing.is_dir():
        raise InputError(f"{flag}: {str(existing)!r} is a file, not a folder")
    try:
        fd, probe = tempfile.mkstemp(prefix=".selfright-probe-", dir=existing)
    except OSError as exc:
        raise InputError(
            f"{flag}: cannot write into the folder {str(existing)!r}: {_reason(exc)}"
        ) from None
    os.close(fd)
    os.unlink(probe)


def _reason(exc: OSError) -> str:
    return " ".join(str(exc.strerror or exc).split())


@contextmanager
def writing_outputs(outputs: Sequence[tuple[str, Path]]) -> Iterator[list[Path]]:
    """Write the files of ``(flag, path)`` pairs whole, all or none (:mod:`selfright.atomic`).

    Missing folders are made first, and removed again if the write fails. Yields one
    temporary path per file, to be written in the block. An OS error (a full disk, a file
    size limit) becomes a one-line :class:`InputError` naming the flag and the file.

    Parameters
    ----------
    outputs : sequence of (str, Path)
        Each output's option (``"--out-preset"``) and file, checked before (:func:`output_file`).
    """
    paths = [path for _, path in outputs]
    try:
        with written_folders([p.parent for p in paths]), staged_files(paths) as tmps:
            yield tmps
    except OSError as exc:
        flag, path = _output_of(exc, outputs)
        raise InputError(f"{flag}: could not write {str(path)!r}: {_reason(exc)}") from None


def _output_of(exc: OSError, outputs: Sequence[tuple[str, Path]]) -> tuple[str, Path]:
    """The ``(flag, path)`` pair whose file (or staging file) the OS error names."""
    if exc.filename is not None:
        name = Path(os.fsdecode(exc.filename))
        for flag, path in outputs:
            if name.parent == path.parent and _names_or_stages(name.name, path.name):
                return flag, path
    return outputs[0]


def _names_or_stages(name: str, target: str) -> bool:
    """Whether the file name ``name`` is ``target`` or one of its staging files (staged once
    or twice, :func:`selfright.file_safety.staged_target`)."""
    for _ in range(3):
        if name == target:
            return True
        staged = staged_target(name)
        if staged is None:
            return False
        name = staged
    return False


@contextmanager
def os_errors_of(flag: str, path: Path) -> Iterator[None]:
    """Report an OS error while a library call writes the output of ``flag`` as one line.

    Parameters
    ----------
    flag : str
        The option whose output the block writes.
    path : Path
        The file (or folder) it writes, named in the message.
    """
    try:
        yield
    except OSError as exc:
        raise InputError(f"{flag}: could not write {str(path)!r}: {_reason(exc)}") from None


def file_stem(name: str) -> str:
    """A morphology's name made safe for a file name: letters, digits, ``. _ -`` only.

    Anything else (a path separator, ``..``, spaces, ``$``) becomes ``_``, so the name can
    never leave the folder it is written into; a name longer than :data:`STEM_MAX` is cut
    and ends with 8 hex digits of its hash, so different long names stay different.

    Parameters
    ----------
    name : str
        The morphology's name, any text.
    """
    stem = re.sub(r"[^A-Za-z0-9._-]+", "_", name).strip("._") or "morphology"
    if len(stem) > STEM_MAX:
        digest = hashlib.sha256(name.encode()).hexdigest()[:8]
        stem = f"{stem[: STEM_MAX - 9].rstrip('._')}-{digest}"
    return stem


def file_in(folder: Path, name: str) -> Path:
    """``folder / name`` for a file name made by the toolkit; a name that holds a folder
    (``/``, ``..``) is refused, so no output lands outside ``folder``.

    Parameters
    ----------
    folder : Path
        The output folder.
    name : str
        A bare file name (no folder part).
    """
    if name in ("", ".", "..") or Path(name).name != name or "/" in name or os.sep in name:
        raise InputError(f"output file name {name!r} must not contain a folder")
    return folder / name


def load_schedule(path: Path) -> Schedule:
    """Read ``--schedule`` (docs/schedules.md).

    Parameters
    ----------
    path : Path
    """
    from selfright.sim.schedule import read_schedule

    input_file("--schedule", path)
    return read_schedule(path)


GroundFileOpt = Annotated[
    Path | None,
    typer.Option(
        "--ground",
        help="Ground file (TOML with a [ground] table: slope, friction, compliance, "
        "roughness; docs/terrain.md). Level, rigid ground if not given.",
    ),
]
SlopeDegOpt = Annotated[
    float | None,
    typer.Option("--slope-deg", help="Slope of the ground (deg), in [0, 60); overrides --ground."),
]
SlopeDirDegOpt = Annotated[
    float | None,
    typer.Option(
        "--slope-dir-deg",
        help="Downhill direction from the robot's initial heading (deg, counter-clockwise "
        "from above): 0 faces downhill, 90 across, 180 uphill; overrides --ground.",
    ),
]
GroundStiffnessOpt = Annotated[
    float | None,
    typer.Option(
        "--ground-stiffness-n-per-m",
        help="Compliant ground: its stiffness under the robot (N/m), > 0; overrides --ground.",
    ),
]
GroundFrictionOpt = Annotated[
    float | None,
    typer.Option(
        "--ground-friction",
        help="Sliding friction of the ground contacts, in (0, 10]; the robot's own if not "
        "given; overrides --ground.",
    ),
]


def chosen_ground(
    path: Path | None,
    *,
    slope_deg: float | None = None,
    slope_dir_deg: float | None = None,
    stiffness_n_per_m: float | None = None,
    friction: float | None = None,
) -> Ground:
    """The ground of ``--ground`` and the flags that override its keys (docs/terrain.md).

    Parameters
    ----------
    path : Path or None
        A TOML file with a ``[ground]`` table (:func:`selfright.geometry.ground.load_ground`);
        None: the level, rigid ground.
    slope_deg, slope_dir_deg : float or None
        ``--slope-deg`` and ``--slope-dir-deg`` (deg).
    stiffness_n_per_m : float or None
        ``--ground-stiffness-n-per-m`` (N/m).
    friction : float or None
        ``--ground-friction``.

    Returns
    -------
    Ground
    """
    import dataclasses
    import math

    from selfright.geometry.ground import LEVEL_GROUND, load_ground

    ground = LEVEL_GROUND if path is None else load_ground(input_file("--ground", path) or path)
    changes: dict[str, Any] = {}
    if slope_deg is not None:
        changes["slope"] = math.radians(slope_deg)
    if slope_dir_deg is not None:
        changes["slope_dir"] = math.radians(slope_dir_deg)
    if stiffness_n_per_m is not None:
        changes["stiffness"] = stiffness_n_per_m
    if friction is not None:
        changes["friction"] = friction
    return dataclasses.replace(ground, **changes) if changes else ground
