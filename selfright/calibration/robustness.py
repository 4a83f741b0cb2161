"""How robust a fit is (docs/calibration.md): the misfit at the neighbouring values of each
fitted parameter, one step either way around the best point with the others held, on the
fit's trials. In this model small changes often flip outcomes, and the table shows where.
"""

from __future__ import annotations

from collections.abc import Callable, Mapping, Sequence
from dataclasses import dataclass
from typing import Protocol

import numpy as np
import numpy.typing as npt

from selfright import progress as progress_bars
from selfright.calibration.parameters import ParameterSet
from selfright.calibration.search import Candidate, Scored, score
from selfright.errors import check_range

ROBUSTNESS_STEP = 0.05
"""The step of the neighbouring values, in scaled units (5 % of each parameter's range)."""
ROBUSTNESS_STAGE = -1
"""The ``stage`` of the neighbouring points in a search log."""

Array = npt.NDArray[np.float64]


class PointLog(Protocol):
    """Where the neighbouring points are read back from and appended to: a
    :class:`~selfright.calibration.search_log.SearchLog`, or a view of one that holds one
    structure's points only (:mod:`~selfright.calibration.structure_search`)."""

    @property
    def logged(self) -> Mapping[tuple[float, ...], Candidate]:
        """The candidates that can be read back, by their scaled point."""
        ...

    def append(self, candidate: Candidate) -> None:
        """Keep ``candidate``, just evaluated.

        Parameters
        ----------
        candidate : Candidate
            A neighbouring point just evaluated.
        """
        ...


@dataclass(frozen=True)
class NeighbourMisfits:
    """The misfit one step below and above one parameter's fitted value.

    Attributes
    ----------
    name, unit : str
        The parameter and its SI unit.
    value : float
        Its fitted value (``unit``).
    step : float
        The step in ``unit``: :data:`ROBUSTNESS_STEP` of its range.
    below, above : float or None
        J_obs (-) at ``value - step`` and ``value + step``; None where that leaves the range.
    """

    name: str
    unit: str
    value: float
    step: float
    below: float | None
    above: float | None

    def worst(self) -> float | None:
        """The larger of the two neighbouring misfits (-); None if neither is in range."""
        values = [v for v in (self.below, self.above) if v is not None]
        return max(values) if values else None


@dataclass(frozen=True)
class RobustnessTable:
    """The neighbouring misfits of every fitted parameter around the best point.

    Attributes
    ----------
    misfit : float
        J_obs at the best point (-).
    step : float
        The step in scaled units.
    rows : tuple of NeighbourMisfits
        One per parameter, in the parameter set's order.
    """

    misfit: float
    step: float
    rows: tuple[NeighbourMisfits, ...]

    def to_dict(self) -> dict[str, object]:
        """JSON-ready: the best misfit, the step and each parameter's row (SI)."""
        return {
            "misfit": self.misfit,
            "step_scaled": self.step,
            "rows": [
                {
                    "name": r.name,
                    "unit": r.unit,
                    "value": r.value,
                    "step": r.step,
                    "misfit_below": r.below,
                    "misfit_above": r.above,
                }
                for r in self.rows
            ],
        }

    def format(self) -> str:
        """The table as text: each parameter's value, step and the two neighbouring misfits."""

        def cell(v: float | None) -> str:
            return "-" if v is None else f"{v:.4g}"

        lines = [
            f"robustness: misfit {self.misfit:.4g} at the fit; one step of {self.step:g} of "
            "each range either way",
            f"{'parameter':<30} {'value':>11} {'step':>10} {'below':>9} {'above':>9}",
        ]
        for r in self.rows:
            lines.append(
                f"{r.name:<30} {r.value:>11.4g} {r.step:>10.3g} {cell(r.below):>9} "
                f"{cell(r.above):>9}"
            )
        return "\n".join(lines)


def robustness(
    evaluate: Callable[[Array], Scored],
    parameters: ParameterSet,
    best: Candidate,
    *,
    step: float = ROBUSTNESS_STEP,
    log: PointLog | None = None,
    progress: bool = False,
) -> RobustnessTable:
    """The misfit one ``step`` (scaled) below and above each parameter of ``best``, the others
    held (docs/calibration.md): 2 d evaluations at most, fewer at the ranges' ends.

    Parameters
    ----------
    evaluate : callable
        The evaluation of parameters x (SI, ``parameters`` order): the search's objective.
    parameters : ParameterSet
        The parameters fitted.
    best : Candidate
        The fit.
    step : float
        The step in scaled units, in (0, 0.5].
    log : PointLog, optional
        A search log (or a view of one): points it holds are read back, new ones appended.
    progress : bool
        Draw a progress bar on a terminal.
    """
    step = check_range("step", step, 0.0, 0.5, lo_open=True)
    u0 = np.asarray(best.u, dtype=float)
    points = _neighbours(u0, step)
    misfits: dict[tuple[int, int], float] = {}
    for (i, sign), u in progress_bars.track(points, "robustness", enabled=progress, unit="points"):
        misfits[(i, sign)] = _misfit(evaluate, parameters, u, log)
    span = parameters.hi - parameters.lo
    rows = tuple(
        NeighbourMisfits(
            p.name,
            p.unit,
            float(best.x[i]),
            float(step * span[i]),
            misfits.get((i, -1)),
            misfits.get((i, 1)),
        )
        for i, p in enumerate(parameters.parameters)
    )
    return RobustnessTable(best.misfit, step, rows)


def _neighbours(u0: Array, step: float) -> Sequence[tuple[tuple[int, int], Array]]:
    """The points one step below and above ``u0`` along each axis that stay in [0, 1]."""
    out = []
    for i in range(u0.size):
        for sign in (-1, 1):
            u = u0.copy()
            u[i] += sign * step
            if 0.0 <= u[i] <= 1.0:
                out.append(((i, sign), u))
    return out


def _misfit(
    evaluate: Callable[[Array], Scored], parameters: ParameterSet, u: Array, log: PointLog | None
) -> float:
    """J_obs at ``u``: read back from ``log`` where it holds it, else evaluated (and logged)."""
    key = tuple(map(float, u))
    if log is not None and key in log.logged:
        return log.logged[key].misfit
    c, _ = score(evaluate, parameters, np.asarray(key), ROBUSTNESS_STAGE)
    if log is not None:
        log.append(c)
    return c.misfit
