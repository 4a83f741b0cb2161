"""The numbers a tutorial quotes come from one run of its own commands (docs/tutorials/).

A tutorial that simulates a trial and then analyses it quotes the opening's start and end
times twice: in the output of ``simulate`` and in the ``analyze`` commands (and the Python
call) that follow. Both must be the same run's numbers.
"""

from __future__ import annotations

import re
from pathlib import Path

import pytest

TUTORIALS = sorted((Path(__file__).resolve().parents[1] / "docs" / "tutorials").glob("*.md"))

_START = re.compile(r"(?:--t-open-start-s |t_open_start=)([0-9.e+-]+)")
_END = re.compile(r"(?:--t-open-end-s |t_open_end=)([0-9.e+-]+)")


@pytest.mark.parametrize("page", TUTORIALS, ids=lambda p: p.name)
def test_every_quoted_opening_time_is_the_same_run(page: Path) -> None:
    text = page.read_text()
    starts, ends = set(_START.findall(text)), set(_END.findall(text))
    assert len(starts) <= 1, f"{page.name} quotes opening starts from different runs: {starts}"
    assert len(ends) <= 1, f"{page.name} quotes opening ends from different runs: {ends}"


def test_the_biomechanist_tutorial_quotes_opening_times() -> None:
    text = next(p for p in TUTORIALS if p.name == "biomechanist.md").read_text()
    assert len(_START.findall(text)) >= 3 and len(_END.findall(text)) >= 3
