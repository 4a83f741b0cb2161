"""Deprecated: landscapes over joint variables are scans now, :mod:`selfright.models.landscape_scan`.

The names of this module forward to their new names there for one release, each with a
:class:`DeprecationWarning` (docs/changelog.md): ``landscape_sweep`` is
:func:`~selfright.models.landscape_scan.landscape_scan`, ``LandscapeSweep``
:class:`~selfright.models.landscape_scan.LandscapeScan`, ``sweep_values``
:func:`~selfright.models.landscape_scan.scan_values` and ``SWEEP_POINTS_MAX``
:data:`~selfright.models.landscape_scan.SCAN_POINTS_MAX`.
"""

from __future__ import annotations

from selfright import deprecation

_NEW = "selfright.models.landscape_scan."
_RENAMED = {
    "landscape_sweep": _NEW + "landscape_scan",
    "LandscapeSweep": _NEW + "LandscapeScan",
    "sweep_values": _NEW + "scan_values",
    "SWEEP_POINTS_MAX": _NEW + "SCAN_POINTS_MAX",
    "assembly_shape": _NEW + "assembly_shape",
    "START_MODES": _NEW + "START_MODES",
}


def __getattr__(name: str) -> object:
    """The renamed names, with a :class:`DeprecationWarning`."""
    return deprecation.forward(__name__, name, _RENAMED)
