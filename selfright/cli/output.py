"""What the commands print: one JSON document, or aligned ``key  value`` lines."""

from __future__ import annotations

import json
import math
import sys
from collections.abc import Iterable
from typing import Any

import typer


def jsonable(obj: Any) -> Any:
    """``obj`` with numpy values as Python ones, tuples as lists and non-finite floats as None.

    Parameters
    ----------
    obj : object
        Nested dicts, lists, tuples, numpy arrays and scalars, and plain values; dict keys
        become strings.
    """
    import numpy as np  # on first use: the command line starts without numpy (docs/cli.md)

    def plain(obj: Any) -> Any:
        if isinstance(obj, dict):
            return {str(k): plain(v) for k, v in obj.items()}
        if isinstance(obj, (list, tuple)):
            return [plain(v) for v in obj]
        if isinstance(obj, np.ndarray):
            return plain(obj.tolist())
        if isinstance(obj, (np.floating, float)):
            x = float(obj)
            return x if math.isfinite(x) else None
        if isinstance(obj, np.integer):
            return int(obj)
        if isinstance(obj, np.bool_):
            return bool(obj)
        return obj

    return plain(obj)


def json_text(obj: Any) -> str:
    """``obj`` as one indented JSON document with a final newline (non-finite numbers: null).

    Parameters
    ----------
    obj : object
        Anything :func:`jsonable` takes.
    """
    return json.dumps(jsonable(obj), indent=2, allow_nan=False) + "\n"


def emit_json(obj: Any) -> None:
    """Print ``obj`` as one JSON document (non-finite numbers become null).

    Parameters
    ----------
    obj : object
        Anything :func:`jsonable` takes; written to stdout as :func:`json_text` gives it.
    """
    sys.stdout.write(json_text(obj))


def echo_rows(rows: Iterable[tuple[str, str]]) -> None:
    """Print ``(key, text)`` pairs as lines ``key  text``, the keys padded to one width.

    Parameters
    ----------
    rows : iterable of (str, str)
        At least one pair.
    """
    rows = list(rows)
    width = max(len(key) for key, _ in rows)
    for key, text in rows:
        typer.echo(f"{key:<{width}}  {text}")
