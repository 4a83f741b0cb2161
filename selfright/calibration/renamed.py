"""The calibration's names of the previous release, kept for one release
(docs/calibration.md): each still works, with a :class:`DeprecationWarning` that names its
replacement. The search's samples are no longer called a design, so that "design" means only
the ``design`` command's design maps.
"""

from __future__ import annotations

from collections.abc import Callable, Sequence
from typing import TYPE_CHECKING, Any

import numpy.typing as npt

from selfright import deprecation

if TYPE_CHECKING:
    from selfright.calibration.parameters import ParameterSet
    from selfright.calibration.search import Array, Candidate


def _global_design(n: int, seed: int, start: npt.ArrayLike | None = None) -> Array:
    """The previous release's :func:`~selfright.calibration.search.global_samples`."""
    from selfright.calibration import search

    return search.global_samples(n, seed, start)


def _local_design(centre: npt.ArrayLike, half_width: float, n: int, seed: int, stage: int) -> Array:
    """The previous release's :func:`~selfright.calibration.search.local_samples`, with its
    positional arguments."""
    from selfright.calibration import search

    return search.local_samples(centre, half_width, n=n, seed=seed, stage=stage)


def _designed_search(
    evaluate: Callable[[Array], Any],
    parameters: ParameterSet,
    sizes: Sequence[int],
    seed: int,
    description: str,
    progress: bool = False,
    stall: float | None = None,
) -> tuple[list[Candidate], list[Any], str]:
    """The previous release's :func:`~selfright.calibration.search.staged_search`, with its
    positional arguments and its (history, evaluations, stopped) lists."""
    from selfright.calibration import search

    trace = search.staged_search(
        evaluate,
        parameters,
        sizes=sizes,
        seed=seed,
        description=description,
        progress=progress,
        stall=stall,
    )
    return list(trace.history), list(trace.evaluations), trace.stopped


_SEARCH = {
    "DesignPoint": "selfright.calibration.search.Candidate",
    "global_design": "selfright.calibration.search.global_samples",
    "local_design": "selfright.calibration.search.local_samples",
    "designed_search": "selfright.calibration.search.staged_search",
}
_WRAPPERS: dict[str, Callable[..., Any]] = {
    "global_design": _global_design,
    "local_design": _local_design,
    "designed_search": _designed_search,
}
RENAMED: dict[str, dict[str, str]] = {
    "selfright.calibration": {k: v for k, v in _SEARCH.items() if k != "designed_search"},
    "selfright.calibration.search": {
        **_SEARCH,
        "QUICK": "selfright.calibration.symmetric.QUICK",
        "calibrate": "selfright.calibration.symmetric.calibrate",
        "CalibrationResult": "selfright.calibration.pipeline.CalibrationResult",
    },
    "selfright.calibration.joint": {
        "check_grid": "selfright.calibration.joint.check_joint_grid",
        "JointCalibrationResult": "selfright.calibration.pipeline.CalibrationResult",
    },
}
"""Each module's previous names, and the name that replaces each."""


def forward(module: str, name: str) -> object:
    """``module``'s previous name ``name``, with a :class:`DeprecationWarning`; an
    :class:`AttributeError` for a name it never had (a module's ``__getattr__``).

    Parameters
    ----------
    module : str
        The module's dotted name.
    name : str
        The attribute asked for.
    """
    return deprecation.forward(module, name, RENAMED.get(module, {}), _WRAPPERS)
