"""selfright: mechanics of ground self-righting with wings.

Planar quasi-static analysis (SPEC 3), falling model (SPEC 4), energy landscapes (SPEC 5),
MuJoCo simulation (SPEC 6), trial analysis (SPEC 7) and experiments (SPEC 8) over one
morphology description (SPEC 2).
"""

from selfright.errors import InputError
from selfright.geometry.morphology import Morphology
from selfright.presets import PRESETS
from selfright.presets import get as preset

__all__ = ["InputError", "Morphology", "PRESETS", "preset"]
__version__ = "0.1.0"  # the one version source: pyproject.toml reads it from here
