"""``selfright reproduce``: every figure and the report, with its headline numbers."""

from __future__ import annotations

from pathlib import Path
from typing import Annotated

import typer

from selfright.cli.options import JsonFlag, os_errors_of, output_folder
from selfright.cli.output import emit_json

_QuickOpt = Annotated[
    bool,
    typer.Option(
        "--quick",
        help="Reduced grids and trials, for a check of the whole pipeline (about 20 s on 2 cores).",
    ),
]
_OutOpt = Annotated[Path, typer.Option("--out", help="Output folder (created if needed).")]


def reproduce(
    quick: _QuickOpt = False, out: _OutOpt = Path("selfright-report"), json_out: JsonFlag = False
) -> None:
    """Regenerate every figure and the report with its headline numbers.

    Without `--json`, it then prints the report's headline numbers and the observation table
    of the calibration check (the numbers of report.md), and the files written.
    """
    output_folder("--out", out)  # before the imports, which take seconds
    from selfright.report.reproduce import reproduce as run_reproduce

    with os_errors_of("--out", out):
        result = run_reproduce(out, quick=quick, progress=not json_out)
    if json_out:
        emit_json(result)
        return
    from selfright.report.document import REPORT_HTML, REPORT_MD, text_summary

    summary = text_summary((out / REPORT_MD).read_text())
    if summary:
        typer.echo(summary + "\n")
    typer.echo(f"wrote {out / REPORT_MD} and {out / REPORT_HTML}")
