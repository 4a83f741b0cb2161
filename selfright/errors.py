"""Input validation shared by every model (docs/inputs.md).

Every bad input raises :class:`InputError` with a one-line message that names the parameter and
its valid range. The CLI turns it into ``error: <message>`` on stderr and exit code 2.

The budgets are stated here once: :data:`MEMORY_BUDGET` bounds what a grid, a step or a sample
count may allocate (checked by :func:`check_memory` before the allocation) and
:data:`MAX_TRIALS` the trials that a sweep or a calibration may plan (:func:`check_trial_count`).
Results are checked finite before they are printed (:func:`check_finite_result`).

Data files are bounded too: every number of a tracked trial's files (markers, pixel tracks, DLT
coefficients, orientation series) lies within :data:`DATA_MAX` (:func:`check_data_bound`), and
every JSON input is read by :func:`parse_json` within :data:`JSON_MAX_DEPTH` and
:data:`JSON_MAX_BYTES`.
"""

from __future__ import annotations

import json
import math
import re
from collections.abc import Iterable
from typing import TYPE_CHECKING, Any

if TYPE_CHECKING:
    import numpy as np

MEMORY_BUDGET = 4 * 2**30
"""The most memory (bytes) that one computation may plan to allocate: 4 GiB (docs/inputs.md).

A grid, a step or a sample count whose estimated memory exceeds it is refused, with the estimate,
before anything is allocated (:func:`check_memory`). The estimates are the measured peak
allocations of the planar analysis and the landscape per grid point, with a margin."""

MAX_TRIALS = 1_000_000
"""The most trials that one experiment sweep or calibration may plan (docs/inputs.md): at about
30 ms of CPU time a trial that is 8 CPU-hours, and the sweep's plan alone takes about 0.5 kB a
trial."""

DATA_MAX = 1e9
"""The largest magnitude of a number in a data file, in the file's own unit (docs/inputs.md).

It bounds marker coordinates (1e9 mm is 1000 km), pixel coordinates, DLT coefficients, times
and quaternion components, far beyond any recording, so that the squares and the products of
squares in the fits (about 1e36) stay far below the float limit (about 1.8e308): a rigid fit,
a triangulation or a quaternion norm cannot overflow into ``inf`` or ``NaN``."""

JSON_MAX_DEPTH = 32
"""The deepest nesting of arrays and objects that a JSON input file may have (docs/inputs.md);
a marker definition nests 3 levels."""

JSON_MAX_BYTES = 64 * 2**20
"""The largest JSON input file: 64 MiB (docs/inputs.md)."""


class InputError(ValueError):
    """A parameter is outside its valid range (docs/inputs.md). The message is one line.

    Parameters
    ----------
    message : str
        What is wrong, naming the parameter and its valid range; whitespace runs, newlines
        included, become single spaces.
    """

    def __init__(self, message: str):
        super().__init__(" ".join(str(message).split()))


def _describe(value: object) -> str:
    if isinstance(value, float):
        return repr(value)
    return repr(value) if isinstance(value, str) else str(value)


def check_finite(name: str, value: object, unit: str = "") -> float:
    """Return ``value`` as a float, or raise if it is not a finite real number.

    Parameters
    ----------
    name : str
        The parameter's name in the message.
    value : object
        The value to check; a bool is not a number.
    unit : str
        The value's unit, for the message.
    """
    import numpy as np  # on first use: the command line starts without numpy (docs/cli.md)

    suffix = f" {unit}" if unit else ""
    if isinstance(value, bool) or not isinstance(value, (int, float, np.integer, np.floating)):
        raise InputError(f"{name} must be a finite number{suffix}, got {_describe(value)}")
    x = float(value)
    if not math.isfinite(x):
        raise InputError(f"{name} must be a finite number{suffix}, got {_describe(x)}")
    return x


def check_range(
    name: str,
    value: object,
    lo: float | None = None,
    hi: float | None = None,
    *,
    lo_open: bool = False,
    hi_open: bool = False,
    unit: str = "",
) -> float:
    """Return ``value`` as a float after checking it lies in the stated interval.

    The message gives the valid range in interval notation, for example
    ``mu must be in [0, 1), got 1.2``.

    Parameters
    ----------
    name : str
        The parameter's name in the message.
    value : object
        The value to check (:func:`check_finite` first).
    lo, hi : float or None
        The interval's ends, in the value's unit; None for no bound.
    lo_open, hi_open : bool
        Whether each end is excluded.
    unit : str
        The value's unit, for the message.
    """
    x = check_finite(name, value, unit)
    ok = True
    if lo is not None:
        ok &= x > lo if lo_open else x >= lo
    if hi is not None:
        ok &= x < hi if hi_open else x <= hi
    if not ok:
        suffix = f" {unit}" if unit else ""
        raise InputError(f"{name} must be {_interval(lo, hi, lo_open, hi_open)}{suffix}, got {x:g}")
    return x


def _interval(lo: float | None, hi: float | None, lo_open: bool, hi_open: bool) -> str:
    if hi is None and lo is not None:
        return f"> {lo:g}" if lo_open else f">= {lo:g}"
    if lo is None and hi is not None:
        return f"< {hi:g}" if hi_open else f"<= {hi:g}"
    if lo is None and hi is None:
        return "finite"
    left = "(" if lo_open else "["
    right = ")" if hi_open else "]"
    return f"in {left}{lo:g}, {hi:g}{right}"


def check_positive_int(name: str, value: object, lo: int = 1, hi: int | None = None) -> int:
    """Return ``value`` as an int after checking ``lo <= value (<= hi)``.

    Parameters
    ----------
    name : str
        The parameter's name in the message.
    value : object
        The value to check; a bool or a float is not an integer.
    lo, hi : int
        The smallest and (None: no bound) the largest valid value.
    """
    import numpy as np

    if isinstance(value, bool) or not isinstance(value, (int, np.integer)):
        raise InputError(f"{name} must be an integer >= {lo}, got {_describe(value)}")
    n = int(value)
    if n < lo or (hi is not None and n > hi):
        rng = f">= {lo}" if hi is None else f"in [{lo}, {hi}]"
        raise InputError(f"{name} must be an integer {rng}, got {n}")
    return n


def check_choice(name: str, value: str, choices: Iterable[str]) -> str:
    """Return ``value`` if it is one of ``choices``.

    Parameters
    ----------
    name : str
        What is chosen, for the message (``unknown method 'rk9'; valid values: ...``).
    value : str
        The choice to check.
    choices : iterable of str
        The valid values, in the order the message lists them.
    """
    options = list(choices)
    if value not in options:
        raise InputError(f"unknown {name} {value!r}; valid values: {', '.join(options)}")
    return value


def check_finite_array(name: str, value: object, unit: str = "") -> np.ndarray:
    """Return ``value`` as a float array, or raise if any element is not finite.

    Parameters
    ----------
    name : str
        The parameter's name in the message.
    value : array_like
        The values to check; an empty array is refused.
    unit : str
        The values' unit, for the message.
    """
    import numpy as np

    try:
        arr = np.asarray(value, dtype=float)
    except (TypeError, ValueError):
        raise InputError(
            f"{name} must be an array of finite numbers, got non-numeric values"
        ) from None
    if arr.size == 0:
        raise InputError(f"{name} must not be empty")
    if not np.all(np.isfinite(arr)):
        suffix = f" {unit}" if unit else ""
        raise InputError(f"{name} must contain only finite numbers{suffix}, got NaN or inf")
    return arr


def format_bytes(n: float) -> str:
    """A byte count for a message, e.g. ``"483 GiB"`` (binary prefixes, 3 significant digits).

    Parameters
    ----------
    n : float
        Bytes, >= 0; beyond 1 EiB they are written as a plain number of bytes.
    """
    if not n < 2**60:
        return f"{float(n):.3g} bytes" if math.isfinite(n) else "more than 1e308 bytes"
    for unit, size in (("PiB", 2**50), ("TiB", 2**40), ("GiB", 2**30), ("MiB", 2**20)):
        if n >= size:
            return f"{n / size:.3g} {unit}"
    return f"{n / 2**10:.3g} KiB"


def check_memory(what: str, need: float, advice: str) -> None:
    """Refuse a computation whose estimated memory ``need`` exceeds :data:`MEMORY_BUDGET`.

    The message reads ``<what> (about <need>); the memory budget is 4 GiB: <advice>``, for
    example ``resolution 0.001 deg needs a 360000 x 180001 grid (about 18.9 TiB); the memory
    budget is 4 GiB: use a resolution >= 0.07075 deg (90/1272)``.

    Parameters
    ----------
    what : str
        The parameter, its value and the size it implies.
    need : float
        The estimated peak memory (bytes); NaN or inf is refused.
    advice : str
        What to use instead.
    """
    if not need <= MEMORY_BUDGET:
        raise InputError(
            f"{what} (about {format_bytes(need)}); the memory budget is "
            f"{format_bytes(MEMORY_BUDGET)}: {advice}"
        )


def check_trial_count(what: str, n_trials: int, advice: str) -> None:
    """Refuse a plan of more than :data:`MAX_TRIALS` trials, with the count and ``advice``.

    Parameters
    ----------
    what : str
        How the count arises, e.g. ``35 cells x 1000 trials per cell``.
    n_trials : int
        The planned trials.
    advice : str
        What to use instead.
    """
    if n_trials > MAX_TRIALS:
        raise InputError(f"{what} = {n_trials} trials; the limit is {MAX_TRIALS}: {advice}")


def check_finite_result(name: str, value: object) -> object:
    """Return a computed ``value`` (a number or None) if it is finite or None, else raise.

    Results are checked before they are printed, so that a computation that overflowed (inputs
    at the edge of their ranges, docs/inputs.md) is an error rather than a ``null`` or an
    ``inf`` in the output.

    Parameters
    ----------
    name : str
        The result's name (its JSON key) in the message.
    value : object
        The result; None, a bool and a str pass unchecked.
    """
    import numpy as np

    if value is None or isinstance(value, (bool, str)):
        return value
    if isinstance(value, (int, float, np.integer, np.floating)) and math.isfinite(float(value)):
        return value
    raise InputError(
        f"{name} came out as {value!r}, not a finite number: the inputs lie where the "
        "computation overflows; see the valid ranges in docs/inputs.md"
    )


def check_data_bound(name: str, values: object) -> np.ndarray:
    """Return ``values`` as a float array after checking ``|x| <= DATA_MAX`` for each number.

    NaN (a missing value) passes; ``inf`` is outside the bound. The message reads ``<name>
    must be in [-1e+09, 1e+09] (the bound of data values, docs/inputs.md), got 1e+308``.

    Parameters
    ----------
    name : str
        Where the values are (a file's line and column, or a parameter), for the message.
    values : array_like
        Numbers of a data file, in the file's unit; any shape.
    """
    import numpy as np

    arr = np.asarray(values, dtype=float)
    outside = np.abs(arr) > DATA_MAX
    if np.any(outside):
        x = float(arr[outside].flat[0])
        raise InputError(
            f"{name} must be in [{-DATA_MAX:g}, {DATA_MAX:g}] (the bound of data values, "
            f"docs/inputs.md), got {x:g}"
        )
    return arr


_JSON_STRING = re.compile(r'"(?:[^"\\]++|\\.)*+"')
_JSON_NOT_BRACKET = re.compile(r"[^\[\]{}]+")


def json_depth(text: str) -> int:
    """The deepest nesting of arrays and objects in a JSON text, without parsing it.

    Brackets inside strings do not count. The text need not be valid JSON.

    Parameters
    ----------
    text : str
        The JSON text.
    """
    brackets = _JSON_NOT_BRACKET.sub("", _JSON_STRING.sub("", text))
    if not brackets:
        return 0
    import numpy as np

    code = np.frombuffer(brackets.encode("ascii"), dtype=np.uint8)
    step = np.where((code == ord("[")) | (code == ord("{")), 1, -1)
    return int(np.cumsum(step).max(initial=0))


def parse_json(text: str, what: str, max_bytes: int = JSON_MAX_BYTES) -> object:
    """Parse a JSON input file's text within the depth and size bounds (docs/inputs.md).

    Every JSON file that the toolkit reads goes through here, so that a file nested too deep
    (which would exhaust the parser's recursion), a huge file, or invalid JSON is one
    :class:`InputError` line.

    Parameters
    ----------
    text : str
        The file's text.
    what : str
        The file, for the message (``marker definition t.json``).
    max_bytes : int
        The largest text (bytes of its UTF-8 encoding, counted as characters when that is
        smaller), :data:`JSON_MAX_BYTES` by default.
    """
    size = len(text) if len(text) > max_bytes else len(text.encode("utf-8", "surrogatepass"))
    if size > max_bytes:
        raise InputError(
            f"{what} has {format_bytes(size)} of JSON; at most {format_bytes(max_bytes)} is read"
        )
    depth = json_depth(text)
    if depth > JSON_MAX_DEPTH:
        raise InputError(
            f"{what} nests arrays and objects {depth} levels deep; at most {JSON_MAX_DEPTH} "
            "levels are read"
        )
    try:
        return json.loads(text)
    except json.JSONDecodeError as exc:
        raise InputError(
            f"{what} is not valid JSON ({exc.msg}, line {exc.lineno} column {exc.colno})"
        ) from None
    except RecursionError:  # a deeper stack than the bound allows for: refuse it all the same
        raise InputError(f"{what} nests arrays and objects too deep to be read") from None


def parse_json_object(text: str, what: str) -> dict[str, Any]:
    """:func:`parse_json` of a file that must hold one JSON object (docs/inputs.md).

    Parameters
    ----------
    text : str
        The file's text.
    what : str
        The file, for the message.
    """
    doc = parse_json(text, what)
    if not isinstance(doc, dict):
        raise InputError(f"{what} must hold a JSON object, got {type(doc).__name__}")
    return doc
