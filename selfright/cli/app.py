"""The ``selfright`` command line: a thin shell over the library.

Every computing command takes ``--json`` and then prints one JSON document and nothing else on
stdout. Bad input prints ``error: <one line>`` on stderr and exits with code 2. Each command
group lives in its own module; this one holds the application, its error handling and the
order in which ``selfright --help`` lists the commands.

The command line starts without numpy and its heavy dependencies (scipy, MuJoCo, matplotlib,
pyarrow, dask, trimesh, h5py): each command imports what it uses when it runs (docs/cli.md).
"""

from __future__ import annotations

import functools
import importlib
import inspect
import os
import sys
from collections.abc import Callable, Sequence
from typing import TYPE_CHECKING, Annotated, Any, NoReturn

import typer
from typer.core import TyperCommand, TyperGroup

from selfright.cli import (
    analyze,
    attempts,
    calibrate,
    design,
    explore,
    falling,
    landscape,
    landscape_scan,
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
    from typer._click.exceptions import ClickException as _ClickException
    from typer._click.exceptions import UsageError as _UsageError
else:
    # Typer carries its own copy of click and exports none of its usage errors (bad value,
    # unknown option) but ``typer.BadParameter``, which derives from their base classes.
    _UsageError = typer.BadParameter.__mro__[1]
    _ClickException = typer.BadParameter.__mro__[2]


class _Deferred(type):
    """The type of a stand-in class that imports its real class when first called or asked for
    an attribute (:func:`_import_help_renderer`)."""

    _where: tuple[str, str]

    def _real(cls) -> Any:
        module, name = cls._where
        return getattr(importlib.import_module(module), name)

    def __call__(cls, *args: Any, **kwargs: Any) -> Any:
        return cls._real()(*args, **kwargs)

    def __getattr__(cls, attr: str) -> Any:
        if attr.startswith("__"):
            raise AttributeError(attr)
        return getattr(cls._real(), attr)


_UNUSED_BY_HELP = {"rich.markdown": "Markdown", "rich.traceback": "Traceback"}
"""The modules that typer's help renderer imports but whose class ``--help`` in rich markup
mode never uses: Markdown (markdown mode only) and Traceback (pretty exceptions, turned off)."""


def _import_help_renderer() -> None:
    """Import typer's help renderer (``typer.rich_utils``) without rich's Markdown and traceback
    modules, which with markdown-it and pygments are about a third of ``--help``'s start.

    While it is imported, each of :data:`_UNUSED_BY_HELP` not yet loaded is a stand-in module
    whose class imports the real one when first used; the stand-ins leave ``sys.modules`` at
    once, so any later import gets the real modules. The help text is the same (docs/cli.md).
    A typer release that needs more of these modules imports them whole.
    """
    if "typer.rich_utils" in sys.modules:
        return
    import types

    stand_ins = {}
    for module, name in _UNUSED_BY_HELP.items():
        if module not in sys.modules:
            stand_in = types.ModuleType(module)
            setattr(stand_in, name, _Deferred(name, (), {"_where": (module, name)}))
            stand_ins[module] = stand_in
    sys.modules.update(stand_ins)
    try:
        importlib.import_module("typer.rich_utils")
    except ImportError:
        pass  # typer's own import in format_help then loads the real modules
    finally:
        for module, stand_in in stand_ins.items():
            if sys.modules.get(module) is stand_in:
                del sys.modules[module]


class _Command(TyperCommand):
    """A command whose ``--help`` imports the help renderer lightly (:func:`_import_help_renderer`)."""

    def format_help(self, ctx: Any, formatter: Any) -> None:
        _import_help_renderer()
        super().format_help(ctx, formatter)


class _Group(TyperGroup):
    """Turns bad input into a one-line message and exit code 2.

    The library's :class:`InputError`, click's usage errors (a non-numeric value for a numeric
    flag, an option given too few values, a missing option, an unknown command or flag) and
    an OS error (a file that cannot be read or written, which would otherwise be a traceback)
    are each reported as ``error: <message>``, without click's boxed, multi-line usage text.
    A closed stdout (``selfright --help | head -1``) ends the command quietly. Its ``--help``
    imports the help renderer lightly (:func:`_import_help_renderer`).
    """

    def format_help(self, ctx: Any, formatter: Any) -> None:
        _import_help_renderer()
        super().format_help(ctx, formatter)

    def invoke(self, ctx: Any) -> Any:
        try:
            return super().invoke(ctx)
        except InputError as exc:
            typer.echo(f"error: {exc}", err=True)
            ctx.exit(2)
        except BrokenPipeError:
            raise  # a closed stdout is no error of the input: main ends quietly
        except OSError as exc:  # a file the checks of the flags could not foresee
            typer.echo(f"error: {_os_error_line(exc)}", err=True)
            ctx.exit(2)

    def resolve_command(self, ctx: Any, args: list[str]) -> Any:
        try:
            return super().resolve_command(ctx, args)
        except _UsageError as exc:
            if exc.message.startswith("No such command"):
                exc.message += f" Valid commands: {', '.join(self.list_commands(ctx))}."
            raise

    def main(
        self,
        args: Sequence[str] | None = None,
        prog_name: str | None = None,
        complete_var: str | None = None,
        standalone_mode: bool = True,
        windows_expand_args: bool = True,
        **extra: Any,
    ) -> Any:
        given = (args, prog_name, complete_var)
        if not standalone_mode:
            return super().main(*given, False, windows_expand_args, **extra)
        try:
            code = super().main(*given, False, windows_expand_args, **extra)
            sys.stdout.flush()  # a closed stdout shows here, not at the interpreter's exit
        except BrokenPipeError:
            _quiet_exit()
        except _ClickException as exc:
            if type(exc).__name__ != "NoArgsIsHelpError":  # its help is already printed
                typer.echo(f"error: {' '.join(exc.format_message().split())}", err=True)
            sys.exit(2)
        except typer.Abort:
            typer.echo("error: aborted", err=True)
            sys.exit(1)
        sys.exit(code if isinstance(code, int) else 0)


def _quiet_exit() -> NoReturn:
    """End after stdout was closed by its reader: no message, and no second error when the
    interpreter flushes stdout at exit (exit code 1, as Python's documentation advises)."""
    try:
        devnull = os.open(os.devnull, os.O_WRONLY)
        os.dup2(devnull, sys.stdout.fileno())
    except (OSError, ValueError):  # a stdout without a file descriptor (a test's capture)
        pass
    sys.exit(1)


def _os_error_line(exc: OSError) -> str:
    """An OS error as one line: the file it names (if any) and the reason."""
    reason = " ".join((exc.strerror or str(exc) or type(exc).__name__).split())
    if exc.filename is None:
        return reason
    return f"{os.fsdecode(exc.filename)!r}: {reason}"


def version_line() -> str:
    """The toolkit's version and the MuJoCo release, from the installed packages' metadata.

    Reading the metadata instead of the modules keeps ``selfright --version`` from importing
    MuJoCo (docs/cli.md). A toolkit run from a source tree without installed metadata gives
    ``selfright.__version__``.
    """
    from importlib import metadata

    import selfright

    try:
        toolkit = metadata.version("selfright")
    except metadata.PackageNotFoundError:
        toolkit = selfright.__version__
    try:
        mujoco = f"MuJoCo {metadata.version('mujoco')}"
    except metadata.PackageNotFoundError:
        mujoco = "MuJoCo not installed"
    return f"selfright {toolkit}, {mujoco}"


def _print_version(value: bool) -> None:
    if value:
        typer.echo(version_line())
        raise typer.Exit()


_VersionFlag = Annotated[
    bool,
    typer.Option(
        "--version",
        help="Print the toolkit's version and the MuJoCo release, and exit.",
        is_eager=True,
        callback=_print_version,
    ),
]


app = typer.Typer(
    cls=_Group,
    help="Mechanics of ground self-righting with wings (planar statics, falling, landscapes, "
    "MuJoCo experiments).",
    no_args_is_help=True,
    pretty_exceptions_enable=False,
    add_completion=False,
)


@app.callback()
def _options(version: _VersionFlag = False) -> None:
    """The options of ``selfright`` itself, before the command."""


def _help_text(command: Callable[..., None]) -> str:
    """The docstring of ``command`` with each paragraph on one line, as ``--help`` shows it.

    Typer keeps the line breaks inside the paragraphs after the first, which then break the
    lines of ``--help`` in the middle; the paragraphs themselves stay apart.
    """
    paragraphs = inspect.cleandoc(command.__doc__ or "").split("\n\n")
    return "\n\n".join(" ".join(p.split()) for p in paragraphs)


def _command(command: Callable[..., None], name: str | None = None, hidden: bool = False) -> None:
    """Register ``command`` (under ``name``; None: the function's name) with its help text."""
    app.command(name, cls=_Command, help=_help_text(command), hidden=hidden)(command)


_command(presets.presets)
_command(reproduce.reproduce)
_command(sweep.sweep)
_command(design.design)
_command(plot.plot)
_command(analyze.analyze)
_command(reconstruct.reconstruct)
_command(simulate.simulate)
_command(attempts.attempts)
_command(simulate.export_mjcf, "export-mjcf")
_command(falling.fall)
_command(falling.opening_power, "opening-power")
_command(landscape.heading)
_command(landscape.landscape)
_command(landscape_scan.landscape_scan, "landscape-scan")
_command(explore.explore)
_command(statics.statics)
_command(statics.statics_map, "statics-map")
_command(calibrate.calibrate)


def _renamed(old: str, new: str, command: Callable[..., None]) -> None:
    """Register ``command`` under its previous name ``old`` for one release (docs/cli.md):
    hidden from the list, it runs the command after a one-line notice on stderr."""

    @functools.wraps(command)
    def run(*args: Any, **kwargs: Any) -> None:
        typer.echo(f"warning: 'selfright {old}' is deprecated; use 'selfright {new}'", err=True)
        command(*args, **kwargs)

    _command(run, old, hidden=True)


_renamed("landscape-sweep", "landscape-scan", landscape_scan.landscape_scan)
_renamed("statics-sweep", "statics-map", statics.statics_map)


def main() -> None:
    """Entry point of the ``selfright`` command."""
    app()
