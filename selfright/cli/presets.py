"""``selfright presets``: the presets with their parameters and provenance, or one preset file."""

from __future__ import annotations

import sys
from pathlib import Path
from typing import Annotated

import typer

from selfright import presets as preset_registry
from selfright.cli.options import JsonFlag, output_file, writing_outputs
from selfright.cli.output import emit_json

_ExportOpt = Annotated[
    str | None,
    typer.Option(
        "--export",
        help="Write this preset's file (TOML: morphology, variation, provenance), "
        "which --morphology reads.",
    ),
]
_OutputOpt = Annotated[
    Path | None, typer.Option("-o", "--output", help="File for --export (default: stdout).")
]


def presets(
    json_out: JsonFlag = False, export: _ExportOpt = None, output: _OutputOpt = None
) -> None:
    """List the presets with all their parameters and their provenance."""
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


def _print_table(rows: dict[str, dict[str, dict[str, object]]]) -> None:
    """One column per preset, one row per parameter: ``value (source)``."""
    from rich.console import Console
    from rich.table import Table

    table = Table(title="selfright presets (SI; angles in deg)")
    table.add_column("parameter")
    for name in rows:
        table.add_column(name)
    keys = list(dict.fromkeys(k for r in rows.values() for k in r))
    for key in keys:
        cells = []
        for r in rows.values():
            if key in r:
                v = r[key]["value"]
                text = ", ".join(f"{x:.4g}" for x in v) if isinstance(v, list) else f"{v:.4g}"
                cells.append(f"{text} ({r[key]['source']})")
            else:
                cells.append("-")
        table.add_row(key, *cells)
    Console().print(table)
