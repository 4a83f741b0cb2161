"""selfright: mechanics of ground self-righting with wings.

Planar quasi-static analysis (docs/planar.md), falling model (docs/falling.md), energy landscapes (docs/landscape.md),
MuJoCo simulation (docs/simulation.md), trial analysis (docs/trials.md) and experiments (docs/protocols.md) over one
morphology description (docs/morphology.md). The subpackages are the layers of docs/architecture.md; above them all
sit the infrastructure modules:

* :mod:`selfright.errors`: the one-line :class:`InputError` and the checks of every input;
* :mod:`selfright.atomic`: whole-or-nothing output files and folders;
* :mod:`selfright.deprecation`: previous names forwarded for one release, with a warning;
* :mod:`selfright.file_safety`: staging files, checksums, the folder lock and quarantine;
* :mod:`selfright.progress`: progress bars, quiet in ``--json`` mode and in CI;
* :mod:`selfright.units`: the degree, the one angle-unit constant;
* :mod:`selfright.vary`: the one ``--vary`` grammar of the command line.

The names below are imported when first used, so that ``import selfright`` (and the command
line's start, docs/cli.md) does not load numpy.
"""

from __future__ import annotations

import importlib
from typing import TYPE_CHECKING

from selfright.errors import InputError

if TYPE_CHECKING:
    from selfright.geometry.morphology import Morphology
    from selfright.presets import PRESETS
    from selfright.presets import get as preset

__all__ = ["InputError", "Morphology", "PRESETS", "preset"]
__version__ = "0.1.0"  # the one version source: pyproject.toml reads it from here

_LAZY = {
    "Morphology": ("selfright.geometry.morphology", "Morphology"),
    "PRESETS": ("selfright.presets", "PRESETS"),
    "preset": ("selfright.presets", "get"),
}
"""The package's names that load numpy: each one's module and name there."""


def __getattr__(name: str) -> object:
    if name not in _LAZY:
        raise AttributeError(f"module {__name__!r} has no attribute {name!r}")
    module, attr = _LAZY[name]
    value = getattr(importlib.import_module(module), attr)
    globals()[name] = value
    return value


def __dir__() -> list[str]:
    return sorted({*globals(), *_LAZY})
