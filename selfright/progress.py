"""Progress bars with an estimated time left, on a terminal only (docs/cli.md).

A bar reads ``sweep symmetric robot-83g ━━━━━╸━━━━ 96/175 trials  elapsed 0:00:36  left
0:00:29``: what runs, the count in the unit of the work (trials, points, cells, steps), and the
two times, each named. A run of named steps (:func:`steps`) shows the step it is in and no
time left, since steps differ too much in length for an estimate.

They stay quiet in ``--json`` mode, when stderr is not a terminal, and in CI (``CI`` set).
"""

from __future__ import annotations

import os
import sys
from collections.abc import Callable, Iterable, Iterator, Sequence
from typing import Any, TypeVar

T = TypeVar("T")


def enabled_on_terminal(requested: bool = True) -> bool:
    """Whether a progress bar should be drawn: requested, stderr a terminal, not in CI.

    Parameters
    ----------
    requested : bool
        Whether the caller asks for one (False in ``--json`` mode).
    """
    return requested and sys.stderr.isatty() and not os.environ.get("CI")


def _columns(unit: str, show_left: bool) -> tuple[Any, ...]:
    """The bar's columns: description, bar, ``done/total unit``, ``elapsed T``, ``left T``."""
    from rich.progress import (
        BarColumn,
        MofNCompleteColumn,
        TextColumn,
        TimeElapsedColumn,
        TimeRemainingColumn,
    )

    columns: list[Any] = [
        TextColumn("{task.description}"),
        BarColumn(),
        MofNCompleteColumn(),
    ]
    if unit:
        columns.append(TextColumn(unit))
    columns += [TextColumn(" elapsed"), TimeElapsedColumn()]
    if show_left:
        columns += [TextColumn(" left"), TimeRemainingColumn()]
    return tuple(columns)


def track(
    items: Iterable[T],
    description: str,
    *,
    total: int | None = None,
    enabled: bool = True,
    unit: str = "",
    weight: Callable[[T], int] | None = None,
) -> Iterator[T]:
    """Iterate over ``items``, with a rich progress bar and time left where it is enabled.

    Parameters
    ----------
    items : iterable
        What to iterate over; yielded unchanged.
    description : str
        Label of the bar: what runs.
    total : int, optional
        Amount of work in ``unit``; default ``len(items)`` where it has one, else an
        open-ended bar.
    enabled : bool
        Whether a bar is requested (:func:`enabled_on_terminal` decides).
    unit : str
        What the count counts (``"trials"``, ``"points"``); shown after it.
    weight : callable, optional
        The work each item stands for, in ``unit`` (a batch of 8 trials: 8); default 1.
    """
    if not enabled_on_terminal(enabled):
        yield from items
        return
    from rich.console import Console
    from rich.progress import Progress

    if total is None and hasattr(items, "__len__"):
        total = len(items)  # type: ignore[arg-type]
    columns = _columns(unit, show_left=True)
    with Progress(*columns, console=Console(stderr=True), transient=True) as bar:
        task = bar.add_task(description, total=total)
        for item in items:
            yield item
            bar.advance(task, 1 if weight is None else weight(item))


def steps(
    named: Sequence[tuple[str, T]], description: str, enabled: bool = True
) -> Iterator[tuple[str, T]]:
    """Iterate over named steps, the bar showing ``description: NAME (k/n)`` as each runs.

    No time left is shown: steps of a report differ in length by orders of magnitude, and an
    estimate from the ones done would mislead.

    Parameters
    ----------
    named : sequence of (str, object)
        Each step's name and value; yielded unchanged.
    description : str
        What runs (``"reproduce"``).
    enabled : bool
        Whether a bar is requested (:func:`enabled_on_terminal` decides).
    """
    if not enabled_on_terminal(enabled):
        yield from named
        return
    from rich.console import Console
    from rich.progress import Progress

    n = len(named)
    columns = _columns("steps", show_left=False)
    with Progress(*columns, console=Console(stderr=True), transient=True) as bar:
        task = bar.add_task(description, total=n)
        for k, (name, value) in enumerate(named):
            bar.update(task, description=f"{description}: {name} ({k + 1}/{n})")
            yield name, value
            bar.advance(task)
