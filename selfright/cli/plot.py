"""``selfright plot``: every figure of a sweep or design folder, and a short summary."""

from __future__ import annotations

from pathlib import Path
from typing import TYPE_CHECKING, Annotated, Any

import typer

from selfright.cli.options import JsonFlag, os_errors_of, output_folder
from selfright.cli.output import emit_json
from selfright.errors import InputError, parse_json

if TYPE_CHECKING:
    from selfright.report.folder_summary import FolderPlots

_DirArg = Annotated[
    Path,
    typer.Argument(help="A finished sweep folder (selfright sweep, terrain too) or design folder."),
]
_PlotOutOpt = Annotated[
    Path | None,
    typer.Option("--out", help="Folder for the figures and summary (default: DIR itself)."),
]


def plot(folder: _DirArg, out: _PlotOutOpt = None, json_out: JsonFlag = False) -> None:
    """Draw every figure of a sweep or design folder and write summary.md and summary.html."""
    from selfright.report import folder_summary

    if not folder.is_dir():
        raise InputError(f"DIR must be a sweep or design folder, got {str(folder)!r}")
    target = folder if out is None else out
    output_folder("--out", target)
    plots = _folder_plots(folder)
    with os_errors_of("--out", target):
        target.mkdir(parents=True, exist_ok=True)
        paths = folder_summary.write_plots(plots, target)
    if json_out:
        emit_json({"folder": str(folder), "files": [str(p) for p in paths]})
        return
    for p in paths:
        typer.echo(f"wrote {p}")


def _folder_plots(folder: Path) -> FolderPlots:
    """The :class:`~selfright.report.folder_summary.FolderPlots` of a finished folder."""
    from selfright.report import folder_summary

    if (folder / "terrain.json").exists():
        from selfright.experiments.terrain_sweep import read_terrain_sweep

        return folder_summary.terrain_plots(read_terrain_sweep(folder))
    if (folder / "design.json").exists():
        from selfright.experiments.design import read_design

        if not (folder / "design.parquet").exists():
            raise InputError(f"{folder} holds an unfinished design map; run it again to finish")
        return folder_summary.design_plots(read_design(folder))
    if (folder / "config.json").exists():
        from selfright.experiments.summary import read_summary

        if not (folder / "summary.json").exists():
            raise InputError(f"{folder} holds an unfinished sweep; run it again to finish")
        try:
            text = (folder / "config.json").read_text()
            held: Any = parse_json(text, f"sweep configuration {folder / 'config.json'}")
            document = held["config"]
            summary = read_summary(folder)
        except (ValueError, KeyError, TypeError) as exc:
            raise InputError(f"{folder} holds an unreadable sweep ({exc})") from None
        return folder_summary.sweep_plots(summary, document)
    raise InputError(
        f"{folder} is neither a sweep folder (config.json or terrain.json) nor a design "
        "folder (design.json)"
    )
