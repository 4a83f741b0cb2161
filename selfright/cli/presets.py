"""``selfright presets``: the presets with their parameters and provenance, or one preset file."""

from __future__ import annotations

import sys
from pathlib import Path
from typing import Annotated

import typer

from selfright.cli.options import (
    JsonFlag,
    MorphologyOpt,
    load_preset,
    output_file,
    output_folder,
    writing_outputs,
)
from selfright.cli.output import emit_json
from selfright.errors import InputError, check_choice

_ExportOpt = Annotated[
    str | None,
    typer.Option(
        "--export",
        help="Write this preset's file (TOML: morphology, variation, provenance), "
        "which --morphology reads.",
    ),
]
_ExportAssemblyOpt = Annotated[
    tuple[str, Path] | None,
    typer.Option(
        "--export-assembly",
        help="NAME DIR: write preset NAME (or, with --morphology, that file named NAME) as "
        "an assembly, DIR/NAME.toml and its OBJ meshes, which simulate --assembly reads "
        "(docs/robots.md).",
    ),
]
_OutputOpt = Annotated[
    Path | None, typer.Option("-o", "--output", help="File for --export (default: stdout).")
]


def presets(
    *,
    json_out: JsonFlag = False,
    export: _ExportOpt = None,
    output: _OutputOpt = None,
    export_assembly: _ExportAssemblyOpt = None,
    morphology: MorphologyOpt = None,
) -> None:
    """List the presets with all their parameters and their provenance."""
    from selfright import presets as preset_registry

    if export_assembly is not None:
        _export_assembly(*export_assembly, morphology)
        return
    if morphology is not None:
        raise InputError("--morphology goes with --export-assembly")
    if export is not None:
        text = preset_registry.preset_text(export)
        if output is None:
            sys.stdout.write(text)
            return
        output_file("-o", output, None)
        with writing_outputs([("-o", output)]) as (tmp,):
            tmp.write_text(text)
        return
    rows = {name: preset_registry.parameter_table(name) for name in preset_registry.PRESETS}
    if json_out:
        emit_json(rows)
    else:
        _print_table(rows)


def _export_assembly(name: str, folder: Path, morphology: Path | None) -> None:
    """Write a preset or a morphology file as an assembly (``--export-assembly``)."""
    from selfright import presets as preset_registry
    from selfright.sim.model import robot_of
    from selfright.sim.robot_assembly import assembly_files
    from selfright.trials.spec import variation_to_toml_dict

    if morphology is None:
        check_choice("--export-assembly NAME", name, preset_registry.NAMES)
    elif not name or any(c in name for c in "/\\") or name.startswith("."):
        raise InputError(f"--export-assembly NAME must be a plain file stem, got {name!r}")
    chosen = load_preset(None if morphology else name, morphology)
    output_folder("--export-assembly DIR", folder)
    files = assembly_files(
        robot_of(chosen.morphology), name, variation_to_toml_dict(chosen.variation)
    )
    outputs = [("--export-assembly DIR", folder / file) for file in files]
    with writing_outputs(outputs) as tmps:
        for tmp, text in zip(tmps, files.values(), strict=True):
            tmp.write_text(text)
    typer.echo(f"wrote {folder / next(iter(files))}")


def _cell(entry: dict[str, object]) -> tuple[str, str]:
    """A parameter's value (``4g``, lists comma-separated) and its source."""
    v = entry["value"]
    text = ", ".join(f"{x:.4g}" for x in v) if isinstance(v, list) else f"{v:.4g}"
    return text, str(entry["source"])


def _print_table(rows: dict[str, dict[str, dict[str, object]]]) -> None:
    """One column per preset, one row per parameter: ``value (source)``; on a terminal too
    narrow for that, one table per preset, so that no name is ever cut."""
    from rich.console import Console
    from rich.table import Table

    console = Console()
    keys = list(dict.fromkeys(k for r in rows.values() for k in r))
    # Each preset column needs its name and a value with its source on two lines.
    need = max(len(k) for k in keys) + 4 + sum(max(len(n), 14) + 3 for n in rows)
    if console.width < need:
        for name, r in rows.items():
            table = Table(title=f"{name} (SI; angles in deg)")
            for column in ("parameter", "value", "source"):
                table.add_column(column, no_wrap=column != "value", overflow="fold")
            for key in keys:
                table.add_row(key, *(_cell(r[key]) if key in r else ("-", "")))
            console.print(table)
        return
    table = Table(title="selfright presets (SI; angles in deg)")
    table.add_column("parameter", no_wrap=True)
    for name in rows:
        table.add_column(name, no_wrap=False, min_width=len(name))
    for key in keys:
        cells = []
        for r in rows.values():
            if key in r:
                text, source = _cell(r[key])
                cells.append(f"{text} ({source})")
            else:
                cells.append("-")
        table.add_row(key, *cells)
    console.print(table)
