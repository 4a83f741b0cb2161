"""Every command's ``--help`` is plain text (docs/cli.md): no reStructuredText markup.

The command docstrings and option help strings are what ``--help`` and the generated CLI
reference show, so the markup of the library's docstrings (double backticks, roles, directives)
must not reach them, and a paragraph must not break its lines in the middle.
"""

from __future__ import annotations

import re

import pytest
import typer.main
from typer.testing import CliRunner

from selfright.cli.app import app

runner = CliRunner()
_ROOT = typer.main.get_command(app)
# Every registered command, the hidden (deprecated) names included.
_COMMANDS = sorted(_ROOT.commands)  # type: ignore[attr-defined]
_RST = re.compile(r"``|:(?:func|mod|class|meth|data|attr|obj|ref):|^\s*\.\. ", re.M)


def _texts(name: str) -> list[str]:
    """The help text of command ``name`` and of each of its parameters."""
    command = _ROOT.commands[name]  # type: ignore[attr-defined]
    params = [getattr(p, "help", None) or "" for p in command.params]
    return [command.help or "", *params]


def test_every_command_is_covered():
    assert {"simulate", "reproduce", "landscape-sweep", "statics-sweep"} <= set(_COMMANDS)


@pytest.mark.parametrize("name", ["", *_COMMANDS])
def test_help_exits_zero_without_markup(name):
    args = [name, "--help"] if name else ["--help"]
    res = runner.invoke(app, args, terminal_width=100)
    assert res.exit_code == 0, res.output
    assert not _RST.search(res.output), res.output


@pytest.mark.parametrize("name", _COMMANDS)
def test_help_strings_have_no_markup_or_broken_lines(name):
    for text in _texts(name):
        assert not _RST.search(text), text
        for paragraph in text.split("\n\n"):
            assert "\n" not in paragraph.strip(), paragraph
