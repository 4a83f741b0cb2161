"""Options and checks that several commands share: the robot to use and the output paths."""

from __future__ import annotations

import re
from pathlib import Path
from typing import Annotated

import typer

from selfright import presets as preset_registry
from selfright.errors import InputError
from selfright.geometry.morphology import Morphology

JsonFlag = Annotated[bool, typer.Option("--json", help="Print one JSON document on stdout.")]
PresetOpt = Annotated[
    str | None,
    typer.Option("--preset", help=f"Preset name: {', '.join(preset_registry.PRESETS)}."),
]
MorphologyOpt = Annotated[
    Path | None,
    typer.Option("--morphology", help="Morphology file (TOML, units in the key names)."),
]
NoVariationOpt = Annotated[
    bool,
    typer.Option(
        "--no-variation",
        help="Zero trial-to-trial variation (default: the preset's own; for --morphology, "
        "the file's [variation] table, else the assumed starting values).",
    ),
]


def load_preset(
    preset: str | None, morphology: Path | None, default: str | None = None
) -> preset_registry.Preset:
    """The preset named by ``--preset``, or the file ``--morphology`` (a morphology or preset
    file; without a ``[variation]`` table it gets the assumed starting values, docs/presets.md)."""
    if preset is not None and morphology is not None:
        raise InputError("give either --preset or --morphology, not both")
    if morphology is not None:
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
    """The morphology named by ``--preset`` or read from ``--morphology`` (SPEC 9)."""
    return load_preset(preset, morphology, default).morphology


def warn_mujoco_release(p: preset_registry.Preset) -> None:
    """Say once on stderr if ``p`` was calibrated with another MuJoCo release than this one."""
    message = preset_registry.mujoco_mismatch(p)
    if message is not None:
        typer.echo(f"warning: {message}", err=True)


def output_file(flag: str, path: Path | None, suffix: str | None) -> Path | None:
    """Check an output file flag before any work is done, so that bad paths fail early."""
    if path is None:
        return None
    if suffix is not None and path.suffix.lower() != suffix:
        raise InputError(f"{flag} must name a {suffix} file, got {str(path)!r}")
    if not path.parent.is_dir():
        raise InputError(f"{flag}: folder {str(path.parent)!r} does not exist")
    return path


def check_plot_folder(plot_dir: Path | None) -> None:
    """``--plot-dir`` must not name an existing file (the folder is created when needed)."""
    if plot_dir is not None and plot_dir.exists() and not plot_dir.is_dir():
        raise InputError(f"--plot-dir must be a folder, got the file {str(plot_dir)!r}")


def file_stem(name: str) -> str:
    """A morphology's name made safe for a file name."""
    return re.sub(r"[^A-Za-z0-9._-]+", "_", name).strip("._") or "morphology"
