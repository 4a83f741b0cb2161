"""Deprecated: landscapes over joint variables are scans now, :mod:`selfright.models.landscape_scan`.

The names of this module forward to their new names there for one release, each with a
:class:`DeprecationWarning` (docs/changelog.md): ``landscape_sweep`` is
:func:`~selfright.models.landscape_scan.landscape_scan`, ``LandscapeSweep``
:class:`~selfright.models.landscape_scan.LandscapeScan`, ``sweep_values``
:func:`~selfright.models.landscape_scan.scan_values` and ``SWEEP_POINTS_MAX``
:data:`~selfright.models.landscape_scan.SCAN_POINTS_MAX`.
"""

from __future__ import annotations

import warnings

from selfright.models import landscape_scan

_RENAMED = {
    "landscape_sweep": "landscape_scan",
    "LandscapeSweep": "LandscapeScan",
    "sweep_values": "scan_values",
    "SWEEP_POINTS_MAX": "SCAN_POINTS_MAX",
    "assembly_shape": "assembly_shape",
    "START_MODES": "START_MODES",
}


def __getattr__(name: str) -> object:
    """The renamed names, with a :class:`DeprecationWarning`."""
    if name not in _RENAMED:
        raise AttributeError(f"module {__name__!r} has no attribute {name!r}")
    new = _RENAMED[name]
    warnings.warn(
        f"selfright.models.landscape_sweep.{name} is deprecated; use "
        f"selfright.models.landscape_scan.{new}",
        DeprecationWarning,
        stacklevel=2,
    )
    return getattr(landscape_scan, new)
