"""``selfright reproduce``: every figure and the report, with its headline numbers."""

from __future__ import annotations

from pathlib import Path
from typing import Annotated

import typer

from selfright.cli.options import JsonFlag
from selfright.cli.output import emit_json

_QuickOpt = Annotated[bool, typer.Option("--quick", help="Reduced run for CI (about a minute).")]
_OutOpt = Annotated[Path, typer.Option("--out", help="Output folder.")]


def reproduce(
    quick: _QuickOpt = False, out: _OutOpt = Path("selfright-report"), json_out: JsonFlag = False
) -> None:
    """Regenerate every figure and the report with its headline numbers (SPEC 9)."""
    from selfright.report.reproduce import reproduce as run_reproduce

    result = run_reproduce(out, quick=quick, progress=not json_out)
    if json_out:
        emit_json(result)
    else:
        typer.echo(f"wrote {out / 'report.md'} and {out / 'report.html'}")
