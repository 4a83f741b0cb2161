"""selfright: mechanics of ground self-righting with wings.

Planar quasi-static analysis (docs/planar.md), falling model (docs/falling.md), energy landscapes (docs/landscape.md),
MuJoCo simulation (docs/simulation.md), trial analysis (docs/trials.md) and experiments (docs/protocols.md) over one
morphology description (docs/morphology.md).
"""

from selfright.errors import InputError
from selfright.geometry.morphology import Morphology
from selfright.presets import PRESETS
from selfright.presets import get as preset

__all__ = ["InputError", "Morphology", "PRESETS", "preset"]
__version__ = "0.1.0"  # the one version source: pyproject.toml reads it from here
