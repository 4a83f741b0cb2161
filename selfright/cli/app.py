"""The ``selfright`` command line: a thin shell over the library.

Every computing command takes ``--json`` and then prints one JSON document and nothing else on
stdout. Bad input prints ``error: <one line>`` on stderr and exits with code 2. Each command
group lives in its own module; this one holds the application, its error handling and the
order in which ``selfright --help`` lists the commands.
"""

from __future__ import annotations

import os
from typing import TYPE_CHECKING, Any

import typer
from typer.core import TyperGroup

from selfright.cli import (
    analyze,
    calibrate,
    design,
    explore,
    falling,
    landscape,
    landscape_sweep,
    plot,
    presets,
    reconstruct,
    reproduce,
    simulate,
    statics,
    sweep,
)
from selfright.errors import InputError

if TYPE_CHECKING:
    from typer._click.exceptions import UsageError as _UsageError
else:
    # Typer carries its own copy of click and exports none of its usage errors (bad value,
    # unknown option) but ``typer.BadParameter``, which derives from their base class.
    _UsageError = typer.BadParameter.__mro__[1]


class _Group(TyperGroup):
    """Turns bad input into a one-line message and exit code 2.

    Both the library's :class:`InputError` and click's own usage errors of a subcommand (a
    non-numeric value for a numeric flag, a missing option) are reported as
    ``error: <message>``, without click's multi-line usage text; so is an OS error (a file
    that cannot be read or written), which would otherwise be a traceback.
    """

    def invoke(self, ctx: Any) -> Any:
        try:
            return super().invoke(ctx)
        except InputError as exc:
            typer.echo(f"error: {exc}", err=True)
            ctx.exit(2)
        except OSError as exc:  # a file the checks of the flags could not foresee
            typer.echo(f"error: {_os_error_line(exc)}", err=True)
            ctx.exit(2)
        except _UsageError as exc:
            if exc.ctx is None or exc.ctx is ctx:
                raise  # errors of the top-level command keep the usage text
            typer.echo(f"error: {' '.join(exc.format_message().split())}", err=True)
            ctx.exit(2)


def _os_error_line(exc: OSError) -> str:
    """An OS error as one line: the file it names (if any) and the reason."""
    reason = " ".join((exc.strerror or str(exc) or type(exc).__name__).split())
    if exc.filename is None:
        return reason
    return f"{os.fsdecode(exc.filename)!r}: {reason}"


app = typer.Typer(
    cls=_Group,
    help="Mechanics of ground self-righting with wings (planar statics, falling, landscapes, "
    "MuJoCo experiments).",
    no_args_is_help=True,
    pretty_exceptions_enable=False,
    add_completion=False,
)

app.command()(presets.presets)
app.command()(reproduce.reproduce)
app.command()(sweep.sweep)
app.command()(design.design)
app.command()(plot.plot)
app.command()(analyze.analyze)
app.command()(reconstruct.reconstruct)
app.command()(simulate.simulate)
app.command("export-mjcf")(simulate.export_mjcf)
app.command()(falling.fall)
app.command("opening-power")(falling.opening_power)
app.command()(landscape.heading)
app.command()(landscape.landscape)
app.command("landscape-sweep")(landscape_sweep.landscape_sweep)
app.command()(explore.explore)
app.command()(statics.statics)
app.command("statics-sweep")(statics.statics_sweep)
app.command()(calibrate.calibrate)


def main() -> None:
    """Entry point of the ``selfright`` command."""
    app()
