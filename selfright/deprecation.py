"""Previous names kept for one release: the one way a module forwards them (docs/changelog.md).

A module whose public names changed keeps a table of its previous names, each mapped to the
dotted name of its replacement, and forwards them from its ``__getattr__``::

    _RENAMED = {"sweep_values": "selfright.models.landscape_scan.scan_values"}

    def __getattr__(name: str) -> object:
        return deprecation.forward(__name__, name, _RENAMED)

Every previous name then warns the same way, with a :class:`DeprecationWarning` that names its
replacement, and a name the module never had is an :class:`AttributeError` as usual.
"""

from __future__ import annotations

import importlib
import warnings
from collections.abc import Mapping


def forward(
    module: str,
    name: str,
    renamed: Mapping[str, str],
    wrappers: Mapping[str, object] | None = None,
) -> object:
    """``module``'s previous name ``name``, with a :class:`DeprecationWarning` (a module's
    ``__getattr__``).

    Parameters
    ----------
    module : str
        The module's dotted name (its ``__name__``).
    name : str
        The attribute asked for.
    renamed : mapping of str to str
        Each previous name and the dotted name of what replaces it.
    wrappers : mapping of str to object, optional
        What to give for a previous name instead of its replacement itself (a function that
        keeps the previous signature, say).

    Raises
    ------
    AttributeError
        For a name that ``module`` never had.
    """
    new = renamed.get(name)
    if new is None:
        raise AttributeError(f"module {module!r} has no attribute {name!r}")
    warnings.warn(
        f"{module}.{name} is deprecated and will be removed in the next release; use {new}",
        DeprecationWarning,
        stacklevel=3,
    )
    if wrappers is not None and name in wrappers:
        return wrappers[name]
    where, _, attr = new.rpartition(".")
    # A string import, so that a lower layer may forward to a name that moved to a higher one.
    return getattr(importlib.import_module(where), attr)
