"""Angle units: the one place that defines the degree (docs/conventions.md).

The library computes in radians; degrees appear only at its edges (CLI flags, figure axes,
report tables), where a value in degrees is multiplied by :data:`DEG` on the way in and
divided by it on the way out.
"""

from __future__ import annotations

import math

DEG = math.pi / 180.0
"""One degree in radians."""
