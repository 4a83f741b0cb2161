"""The physical robot's observations of the asymmetric protocol (robot-100g, Li, Kessens, Fearing &
Full 2017, Fig. 10), one object each: what it measures on an evaluation, its penalty in the
misfit and its row of the observation table (docs/calibration.md).

The cells are split by the openings (theta_L, theta_R): *small* with both at or below
``small_theta`` (45 deg), *large* with both above ``large_theta`` (50 deg), and *symmetric* with
theta_L = theta_R. The targets are data (:class:`AsymmetricTargets`), so that another robot's
observations can be stated in a file.
"""

from __future__ import annotations

from abc import abstractmethod
from collections.abc import Mapping, Sequence
from dataclasses import dataclass, fields

import numpy as np
import numpy.typing as npt

from selfright.calibration.observations import (
    ANGLE_RESOLUTION,
    Observation,
    ObservationCheck,
    WeightedObservation,
)
from selfright.errors import InputError, check_range
from selfright.experiments.summary import SweepSummary
from selfright.units import DEG

Array = npt.NDArray[np.float64]


@dataclass(frozen=True)
class AsymmetricTargets:
    """The numbers of the asymmetric observations (docs/calibration.md); the defaults are the
    study's robot-100g.

    Attributes
    ----------
    small_theta : float
        Both openings at or below it make a *small* cell (rad).
    large_theta : float
        Both openings above it make a *large* cell (rad).
    p_large : float
        Mean P_right of the large cells that the robot reached, at least (-).
    p_small_symmetric : float
        Mean P_right of the small symmetric cells, "about" (-).
    p_small_asymmetric : float
        Mean P_right of the small asymmetric cells, "about" (-).
    p_tolerance : float
        What "about" a P_right allows (-); also the unit of the P_right penalties.
    """

    small_theta: float = 45.0 * DEG  # rad
    large_theta: float = 50.0 * DEG  # rad
    p_large: float = 0.8  # -
    p_small_symmetric: float = 0.0  # -
    p_small_asymmetric: float = 0.5  # -
    p_tolerance: float = 0.2  # -

    def __post_init__(self) -> None:
        check_range("small_theta", self.small_theta, 0.0, 90.0 * DEG, unit="rad")
        check_range("large_theta", self.large_theta, 0.0, 90.0 * DEG, unit="rad")
        for f in fields(self)[2:]:
            check_range(f.name, getattr(self, f.name), 0.0, 1.0)
        if self.p_tolerance <= 0.0:
            raise InputError(f"p_tolerance must be in (0, 1], got {self.p_tolerance!r}")


ASYMMETRIC_WEIGHTS: Mapping[str, float] = {
    "asym_large": 5.0,
    "asym_small_symmetric": 5.0,
    "asym_small_asymmetric": 5.0,
    "asym_helps": 5.0,
    "asym_side_outcomes": 1.0,
    "asym_errors": 5.0,
}
"""Weight of each asymmetric penalty in the misfit; the P_right pattern carries the weight of
the symmetric protocol's P_right bands (docs/calibration.md)."""


@dataclass(frozen=True)
class AsymmetricTrial:
    """One asymmetric trial as the observations see it.

    Attributes
    ----------
    cell : int
        Cell index in the protocol.
    outcome : str
        The trial's outcome.
    roll_final : float or None
        Final body roll (rad), +-pi upside down (docs/roll.md).
    theta_final : float or None
        Final theta_body (rad).
    """

    cell: int
    outcome: str
    roll_final: float | None  # rad
    theta_final: float | None  # rad


@dataclass(frozen=True)
class AsymmetricEvidence:
    """An asymmetric-protocol evaluation as the observations see it.

    Attributes
    ----------
    summary : SweepSummary
        Per-cell aggregates on the theta_left x theta_right grid.
    left, right : ndarray, shape (n_cells,)
        Each cell's openings (rad).
    p : ndarray, shape (n_cells,)
        Each cell's P_right (-); NaN where undefined.
    trials : tuple of AsymmetricTrial
        Each trial's outcome and final posture.
    targets : AsymmetricTargets
        The observations' numbers.
    """

    summary: SweepSummary
    left: Array  # rad
    right: Array  # rad
    p: Array  # -
    trials: tuple[AsymmetricTrial, ...]
    targets: AsymmetricTargets

    @classmethod
    def of(
        cls,
        summary: SweepSummary,
        trials: Sequence[AsymmetricTrial],
        targets: AsymmetricTargets | None = None,
    ) -> AsymmetricEvidence:
        """The evidence of ``summary`` and ``trials``.

        Parameters
        ----------
        summary : SweepSummary
            Per-cell aggregates; :class:`InputError` unless on theta_left x theta_right.
        trials : sequence of AsymmetricTrial
            Each trial's outcome and final posture.
        targets : AsymmetricTargets, optional
            Default: the study's.
        """
        if tuple(summary.grid_keys) != ("theta_left", "theta_right"):
            raise InputError(
                "the asymmetric observations need an asymmetric-protocol summary "
                f"(grid theta_left x theta_right), got {summary.grid_keys}"
            )
        keys = [dict(c.keys) for c in summary.cells]
        left = np.array([k["theta_left"] for k in keys])
        right = np.array([k["theta_right"] for k in keys])
        p = np.array([np.nan if c.p_right is None else c.p_right for c in summary.cells])
        return cls(summary, left, right, p, tuple(trials), targets or AsymmetricTargets())

    def small(self) -> npt.NDArray[np.bool_]:
        """Cells with both openings at or below ``small_theta``."""
        lim = self.targets.small_theta + ANGLE_RESOLUTION
        return (self.left <= lim) & (self.right <= lim)

    def large(self) -> npt.NDArray[np.bool_]:
        """Cells with both openings above ``large_theta``."""
        lim = self.targets.large_theta + ANGLE_RESOLUTION
        return (self.left > lim) & (self.right > lim)

    def symmetric(self) -> npt.NDArray[np.bool_]:
        """Cells with theta_L = theta_R."""
        return np.abs(self.left - self.right) <= ANGLE_RESOLUTION

    def mean_p(self, cells: npt.NDArray[np.bool_]) -> float | None:
        """Mean P_right over the defined ``cells`` (-); None if none is defined.

        Parameters
        ----------
        cells : ndarray of bool, shape (n_cells,)
            The cells to average.
        """
        z = self.p[cells]
        z = z[np.isfinite(z)]
        return float(z.mean()) if z.size else None


@dataclass(frozen=True)
class _PBand(WeightedObservation[AsymmetricEvidence]):
    """An observation on the mean P_right of a set of cells."""

    @abstractmethod
    def cells(self, ev: AsymmetricEvidence) -> npt.NDArray[np.bool_]:
        """The cells the observation is about."""

    @abstractmethod
    def judge(self, ev: AsymmetricEvidence, p: float) -> tuple[bool, float, float]:
        """(met, margin (-), penalty (-)) of a mean P_right ``p``."""

    @abstractmethod
    def criterion(self, ev: AsymmetricEvidence) -> str:
        """The test, in words."""

    def measure(self, ev: AsymmetricEvidence) -> float | None:
        """Mean P_right over the observation's cells (-).

        Parameters
        ----------
        ev : AsymmetricEvidence
            The evaluation.
        """
        return ev.mean_p(self.cells(ev))

    def penalty(self, ev: AsymmetricEvidence) -> float:
        """The penalty (-): the miss in units of ``p_tolerance``; 0 without a defined cell.

        Parameters
        ----------
        ev : AsymmetricEvidence
            The evaluation.
        """
        p = self.measure(ev)
        return 0.0 if p is None else self.judge(ev, p)[2]

    def check(self, ev: AsymmetricEvidence) -> ObservationCheck:
        """The row: the mean P_right, met or not, and the margin.

        Parameters
        ----------
        ev : AsymmetricEvidence
            The evaluation.
        """
        p = self.measure(ev)
        n = int(self.cells(ev).sum())
        if p is None:
            return self._unevaluated(self.criterion(ev), "-", f"no defined cell of {n}")
        met, margin, _ = self.judge(ev, p)
        return self._row(self.criterion(ev), p, "-", met, margin, f"mean of {n} cells")


@dataclass(frozen=True)
class LargeRights(_PBand):
    """Both openings above ``large_theta``: P_right usually above ``p_large``.

    Attributes
    ----------
    key, text : str
        As for :class:`~selfright.calibration.observations.Observation`.
    """

    def cells(self, ev: AsymmetricEvidence) -> npt.NDArray[np.bool_]:
        """The large cells.

        Parameters
        ----------
        ev : AsymmetricEvidence
            The evaluation.
        """
        return ev.large()

    def judge(self, ev: AsymmetricEvidence, p: float) -> tuple[bool, float, float]:
        """Met at or above ``p_large``.

        Parameters
        ----------
        ev : AsymmetricEvidence
            The evaluation (its targets).
        p : float
            The mean P_right (-).
        """
        t = ev.targets
        return p >= t.p_large, p - t.p_large, max(0.0, t.p_large - p) / t.p_tolerance

    def criterion(self, ev: AsymmetricEvidence) -> str:
        """The test, in words.

        Parameters
        ----------
        ev : AsymmetricEvidence
            The evaluation (its targets).
        """
        t = ev.targets
        return (
            f"mean P_right >= {t.p_large:g} over the cells with both openings > "
            f"{t.large_theta / DEG:g} deg"
        )


@dataclass(frozen=True)
class SmallBand(_PBand):
    """Both openings at or below ``small_theta``, symmetric or asymmetric: P_right about its
    target.

    Attributes
    ----------
    key, text : str
        As for :class:`~selfright.calibration.observations.Observation`.
    symmetric : bool
        The symmetric cells (theta_L = theta_R) or the asymmetric ones.
    """

    symmetric: bool = False

    def cells(self, ev: AsymmetricEvidence) -> npt.NDArray[np.bool_]:
        """The small symmetric (or asymmetric) cells.

        Parameters
        ----------
        ev : AsymmetricEvidence
            The evaluation.
        """
        same = ev.symmetric()
        return ev.small() & (same if self.symmetric else ~same)

    def _target(self, ev: AsymmetricEvidence) -> float:
        t = ev.targets
        return t.p_small_symmetric if self.symmetric else t.p_small_asymmetric

    def judge(self, ev: AsymmetricEvidence, p: float) -> tuple[bool, float, float]:
        """Met within ``p_tolerance`` of the target.

        Parameters
        ----------
        ev : AsymmetricEvidence
            The evaluation (its targets).
        p : float
            The mean P_right (-).
        """
        tol = ev.targets.p_tolerance
        margin = tol - abs(p - self._target(ev))
        return margin >= 0.0, margin, max(0.0, -margin) / tol

    def criterion(self, ev: AsymmetricEvidence) -> str:
        """The test, in words.

        Parameters
        ----------
        ev : AsymmetricEvidence
            The evaluation (its targets).
        """
        t = ev.targets
        kind = "symmetric" if self.symmetric else "asymmetric"
        return (
            f"mean P_right within {t.p_tolerance:g} of {self._target(ev):g} over the {kind} "
            f"cells with both openings <= {t.small_theta / DEG:g} deg"
        )


@dataclass(frozen=True)
class AsymmetryHelps(WeightedObservation[AsymmetricEvidence]):
    """Small openings: asymmetric ones right more often than symmetric ones, by about the
    targets' difference.

    Attributes
    ----------
    key, text : str
        As for :class:`~selfright.calibration.observations.Observation`.
    """

    def measure(self, ev: AsymmetricEvidence) -> tuple[float | None, int, int]:
        """The difference of the mean P_right, small asymmetric minus small symmetric (-), and
        how many small asymmetric cells exceed the symmetric mean, of how many.

        Parameters
        ----------
        ev : AsymmetricEvidence
            The evaluation.
        """
        same = ev.symmetric()
        sym, asym = ev.mean_p(ev.small() & same), ev.mean_p(ev.small() & ~same)
        if sym is None or asym is None:
            return None, 0, 0
        p_asym = ev.p[ev.small() & ~same]
        p_asym = p_asym[np.isfinite(p_asym)]
        return asym - sym, int((p_asym > sym).sum()), int(p_asym.size)

    def _needed(self, ev: AsymmetricEvidence) -> float:
        t = ev.targets
        return t.p_small_asymmetric - t.p_small_symmetric - t.p_tolerance

    def penalty(self, ev: AsymmetricEvidence) -> float:
        """The shortfall of the difference below its target less ``p_tolerance``, in units of
        ``p_tolerance`` (-).

        Parameters
        ----------
        ev : AsymmetricEvidence
            The evaluation.
        """
        d = self.measure(ev)[0]
        return 0.0 if d is None else max(0.0, self._needed(ev) - d) / ev.targets.p_tolerance

    def check(self, ev: AsymmetricEvidence) -> ObservationCheck:
        """The row: the difference, met or not, and its margin.

        Parameters
        ----------
        ev : AsymmetricEvidence
            The evaluation.
        """
        d, n_up, n = self.measure(ev)
        crit = (
            f"small cells: mean P_right asymmetric - symmetric >= {self._needed(ev):g}; "
            "detail: asymmetric cells above the symmetric mean"
        )
        if d is None:
            return self._unevaluated(crit, "-", "no small symmetric or asymmetric cell")
        need = self._needed(ev)
        return self._row(crit, d, "-", d >= need, d - need, f"{n_up} of {n} asymmetric cells")


@dataclass(frozen=True)
class SideOutcomes(WeightedObservation[AsymmetricEvidence]):
    """Under-righting and over-righting were seen: some trials end on a side.

    Attributes
    ----------
    key, text : str
        As for :class:`~selfright.calibration.observations.Observation`.
    """

    def measure(self, ev: AsymmetricEvidence) -> tuple[int, int, int]:
        """The under-righted and over-righted trials, and the trials.

        Parameters
        ----------
        ev : AsymmetricEvidence
            The evaluation.
        """
        under = sum(t.outcome == "under_righting" for t in ev.trials)
        over = sum(t.outcome == "over_righting" for t in ev.trials)
        return under, over, len(ev.trials)

    def penalty(self, ev: AsymmetricEvidence) -> float:
        """1 if no trial ends on a side, else 0 (-).

        Parameters
        ----------
        ev : AsymmetricEvidence
            The evaluation.
        """
        under, over, _ = self.measure(ev)
        return 0.0 if under + over else 1.0

    def check(self, ev: AsymmetricEvidence) -> ObservationCheck:
        """The row: the share of trials that end on a side.

        Parameters
        ----------
        ev : AsymmetricEvidence
            The evaluation.
        """
        under, over, n = self.measure(ev)
        share = (under + over) / n if n else 0.0
        return self._row(
            "some trials end under- or over-righted (on a side); value: their share; margin: "
            "(their count - 1) / trials",
            share,
            "-",
            under + over > 0,
            (under + over - 1) / n if n else None,
            f"{under} under-righted, {over} over-righted of {n} trials",
        )


@dataclass(frozen=True)
class BoundaryVaries(Observation[AsymmetricEvidence]):
    """Near the righting boundary the outcome varied from trial to trial: the study ran 10
    trials per asymmetric cell because it saw large trial-to-trial variation there, and its
    Fig. 10b has intermediate P_right along the boundary. Reported, not fitted: the fit's 4
    trials per cell resolve it poorly (docs/calibration.md).

    Attributes
    ----------
    key, text : str
        As for :class:`~selfright.calibration.observations.Observation`.
    share : float
        The share of the boundary cells with an intermediate P_right that meets it (-).
    """

    share: float = 0.5  # -, of the boundary cells that must be intermediate

    def measure(self, ev: AsymmetricEvidence) -> tuple[int, int]:
        """The boundary cells with 0 < P_right < 1, and the boundary cells: those with a
        neighbour on the grid (one step in theta_L or theta_R) of another P_right.

        Parameters
        ----------
        ev : AsymmetricEvidence
            The evaluation.
        """
        lefts, rights = np.unique(ev.left), np.unique(ev.right)
        grid = np.full((lefts.size, rights.size), np.nan)
        for a, b, p in zip(ev.left, ev.right, ev.p, strict=True):
            grid[np.searchsorted(lefts, a), np.searchsorted(rights, b)] = p
        boundary = intermediate = 0
        for i in range(lefts.size):
            for j in range(rights.size):
                p = grid[i, j]
                if not np.isfinite(p):
                    continue
                near = [
                    grid[k, m]
                    for k, m in ((i - 1, j), (i + 1, j), (i, j - 1), (i, j + 1))
                    if 0 <= k < lefts.size and 0 <= m < rights.size
                ]
                if any(np.isfinite(q) and q != p for q in near):
                    boundary += 1
                    intermediate += int(0.0 < p < 1.0)
        return intermediate, boundary

    def check(self, ev: AsymmetricEvidence) -> ObservationCheck:
        """The row: the intermediate share of the boundary cells.

        Parameters
        ----------
        ev : AsymmetricEvidence
            The evaluation.
        """
        k, n = self.measure(ev)
        crit = (
            f"at least {self.share:g} of the cells at the righting boundary have "
            "0 < P_right < 1; value: that share (reported)"
        )
        if not n:
            return self._unevaluated(crit, "-", "no boundary on this grid")
        v = k / n
        return self._row(crit, v, "-", bool(v >= self.share), v - self.share, f"{k} of {n} cells")


@dataclass(frozen=True)
class FailureRoll(Observation[AsymmetricEvidence]):
    """Failed trials settled slightly pitched up and slightly rolled (reported only).

    Attributes
    ----------
    key, text : str
        As for :class:`~selfright.calibration.observations.Observation`.
    """

    def measure(self, ev: AsymmetricEvidence) -> tuple[float | None, float | None, int]:
        """Median roll away from upside down (rad) and median theta_body (rad) of the failed
        trials of the asymmetric cells, and their count.

        Parameters
        ----------
        ev : AsymmetricEvidence
            The evaluation.
        """
        asym = set(np.nonzero(~ev.symmetric())[0].tolist())  # cell indices: summary order
        fails = [
            t
            for t in ev.trials
            if t.outcome == "failure"
            and t.cell in asym
            and t.roll_final is not None
            and t.theta_final is not None
        ]
        if not fails:
            return None, None, 0
        roll = [np.pi - abs(float(t.roll_final)) for t in fails]  # type: ignore[arg-type]
        theta = [float(t.theta_final) for t in fails]  # type: ignore[arg-type]
        return float(np.median(roll)), float(np.median(theta)), len(fails)

    def check(self, ev: AsymmetricEvidence) -> ObservationCheck:
        """The row: the failures' median roll away from upside down, and their theta_body.

        Parameters
        ----------
        ev : AsymmetricEvidence
            The evaluation.
        """
        roll, theta, n = self.measure(ev)
        crit = "failures of asymmetric cells: roll away from upside down (median), reported"
        if roll is None or theta is None:
            return self._unevaluated(crit, "rad", "no failed asymmetric trial")
        return self._row(
            crit,
            roll,
            "rad",
            None,
            None,
            f"{n} failures; median theta_body {theta / DEG:.0f} deg",
        )


ASYMMETRIC_OBSERVATIONS: tuple[Observation[AsymmetricEvidence], ...] = (
    LargeRights(
        "asym_large", "both openings > 50 deg: P_right usually above 0.8, whatever the asymmetry"
    ),
    SmallBand("asym_small_symmetric", "both openings <= 45 deg, symmetric: P_right about 0", True),
    SmallBand(
        "asym_small_asymmetric", "both openings <= 45 deg, asymmetric: P_right about 0.5", False
    ),
    AsymmetryHelps(
        "asym_helps", "small openings: asymmetric opening consistently gave a higher P_right"
    ),
    SideOutcomes(
        "asym_side_outcomes", "four outcomes were seen: some trials under- or over-righted"
    ),
    BoundaryVaries(
        "asym_boundary_varies",
        "near the boundary the outcome varied from trial to trial (intermediate P_right)",
    ),
    FailureRoll("asym_failure_roll", "failures settled slightly pitched up and slightly rolled"),
)
"""The physical robot's observations of the asymmetric protocol, in the table's order."""


def _error_share(ev: AsymmetricEvidence) -> float:
    n = len(ev.trials)
    return sum(t.outcome == "error" for t in ev.trials) / n if n else 0.0


def asymmetric_penalties(ev: AsymmetricEvidence) -> dict[str, float]:
    """The penalty (-) of each key of :data:`ASYMMETRIC_WEIGHTS` (docs/calibration.md).

    Parameters
    ----------
    ev : AsymmetricEvidence
        The evaluation.
    """
    out = dict.fromkeys(ASYMMETRIC_WEIGHTS, 0.0)
    for o in ASYMMETRIC_OBSERVATIONS:
        if isinstance(o, WeightedObservation):
            out[o.key] = o.penalty(ev)
    out["asym_errors"] = _error_share(ev)
    return out


def asymmetric_observations(ev: AsymmetricEvidence) -> list[ObservationCheck]:
    """The rows of :data:`ASYMMETRIC_OBSERVATIONS` for ``ev``, in order.

    Parameters
    ----------
    ev : AsymmetricEvidence
        The evaluation.
    """
    return [o.check(ev) for o in ASYMMETRIC_OBSERVATIONS]
