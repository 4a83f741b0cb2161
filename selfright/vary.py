"""One grammar for ``--vary``: a named quantity and the values it takes (docs/cli.md).

Every command that varies something over a grid reads its ``--vary`` values with
:func:`parse_vary`, so that one grammar serves them all:

* ``KEY=START:STOP:STEP``: from START to STOP in steps of STEP, STOP included when it lies
  within 1e-9 of a step;
* ``KEY=V1,V2,...``: the listed values, distinct.

KEY names the quantity; what it may be is the command's business: a morphology-file key for
``design`` (``eps``, ``m_total_kg``, ``theta_wing_max_deg``), a joint variable of an assembly
for ``landscape-scan`` (``wing``, in degrees). Values are in the unit of the key's name
(degrees for ``_deg`` keys and for joint angles) and are rounded to 12 decimals, so that a
range such as ``0.02:0.30:0.01`` gives the same values in every command.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from selfright.errors import InputError

DECIMALS = 12
"""Decimals kept of every value of a range (``0.1 * 3`` is 0.3, not 0.30000000000000004)."""

VALUES_MAX = 100_000
"""Most values of one ``--vary`` unless a command sets fewer."""


@dataclass(frozen=True)
class VaryAxis:
    """One varied quantity of a grid.

    Attributes
    ----------
    key : str
        The quantity's name, as the command knows it.
    values : tuple of float
        Its values, distinct, in the unit of the key's name.
    """

    key: str
    values: tuple[float, ...]


def parse_vary(
    text: str,
    flag: str = "--vary",
    *,
    values_max: int = VALUES_MAX,
    example: str = "eps=0.1:0.3:0.05",
) -> VaryAxis:
    """Read ``KEY=START:STOP:STEP`` or ``KEY=V1,V2,...``.

    Parameters
    ----------
    text : str
        The flag's value.
    flag : str
        The flag, for messages.
    values_max : int
        Most values the command accepts.
    example : str
        An example of the grammar for the command, for messages.

    Raises
    ------
    InputError
        A value that is not a number or not finite, a STEP <= 0, a STOP below START, repeated
        values, or more than ``values_max`` of them.
    """
    key, eq, spec = text.partition("=")
    key, spec = key.strip(), spec.strip()
    if not eq or not key or not spec:
        raise InputError(
            f"{flag} must be KEY=START:STOP:STEP or KEY=V1,V2,... (e.g. {example}), got {text!r}"
        )
    try:
        numbers = [float(v) for v in spec.replace(":", ",").split(",")]
    except ValueError:
        raise InputError(
            f"{flag} {key}: values must be numbers, START:STOP:STEP or V1,V2,..., got {spec!r}"
        ) from None
    if ":" in spec:
        if len(numbers) != 3 or "," in spec:
            raise InputError(f"{flag} {key}: give START:STOP:STEP, three numbers, got {spec!r}")
        values = _range(flag, key, *numbers, values_max=values_max)
    else:
        values = numbers
    if any(not math.isfinite(v) for v in values):
        raise InputError(f"{flag} {key}: values must be finite numbers, got {spec!r}")
    if len(set(values)) != len(values):
        raise InputError(f"{flag} {key}: values must be distinct")
    if len(values) > values_max:
        raise InputError(f"{flag} {key}: at most {values_max} values, got {len(values)}")
    return VaryAxis(key, tuple(values))


def _range(
    flag: str, key: str, lo: float, hi: float, step: float, *, values_max: int
) -> list[float]:
    if not (math.isfinite(lo) and math.isfinite(hi) and math.isfinite(step)):
        raise InputError(f"{flag} {key}: START, STOP and STEP must be finite numbers")
    if step <= 0.0:
        raise InputError(f"{flag} {key}: STEP must be > 0, got {step:g}")
    if hi < lo:
        raise InputError(f"{flag} {key}: STOP must be >= START = {lo:g}, got {hi:g}")
    n = int(math.floor((hi - lo) / step + 1e-9)) + 1
    if n > values_max:
        raise InputError(f"{flag} {key}: at most {values_max} values, got {n}")
    return [float(v) for v in np.round(lo + step * np.arange(n), DECIMALS)]
