"""Progress bars with an estimated time left, on a terminal only (docs/cli.md).

They stay quiet in ``--json`` mode, when stderr is not a terminal, and in CI (``CI`` set).
"""

from __future__ import annotations

import os
import sys
from collections.abc import Iterable, Iterator
from typing import TypeVar

T = TypeVar("T")


def enabled_on_terminal(requested: bool = True) -> bool:
    """Whether a progress bar should be drawn: requested, stderr a terminal, not in CI.

    Parameters
    ----------
    requested : bool
        Whether the caller asks for one (False in ``--json`` mode).
    """
    return requested and sys.stderr.isatty() and not os.environ.get("CI")


def track(
    items: Iterable[T], description: str, total: int | None = None, enabled: bool = True
) -> Iterator[T]:
    """Iterate over ``items``, with a rich progress bar and time left where it is enabled.

    Parameters
    ----------
    items : iterable
        What to iterate over; yielded unchanged.
    description : str
        Label of the bar.
    total : int, optional
        Number of items; default ``len(items)`` where it has one, else an open-ended bar.
    enabled : bool
        Whether a bar is requested (:func:`enabled_on_terminal` decides).
    """
    if not enabled_on_terminal(enabled):
        yield from items
        return
    from rich.console import Console
    from rich.progress import (
        BarColumn,
        MofNCompleteColumn,
        Progress,
        TextColumn,
        TimeElapsedColumn,
        TimeRemainingColumn,
    )

    if total is None and hasattr(items, "__len__"):
        total = len(items)  # type: ignore[arg-type]
    columns = (
        TextColumn("{task.description}"),
        BarColumn(),
        MofNCompleteColumn(),
        TimeElapsedColumn(),
        TextColumn("left"),
        TimeRemainingColumn(),
    )
    with Progress(*columns, console=Console(stderr=True), transient=True) as bar:
        task = bar.add_task(description, total=total)
        for item in items:
            yield item
            bar.advance(task)
