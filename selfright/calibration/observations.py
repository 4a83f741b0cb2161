"""The physical robot's observations of the symmetric protocol, one object each: what it measures
on an evaluation, its penalty in the misfit, and its row of the observation table.

The penalties, the table's margins and the tolerances are defined in docs/calibration.md.
"""

from __future__ import annotations

import math
from abc import ABC, abstractmethod
from collections.abc import Mapping, Sequence
from dataclasses import dataclass
from typing import ClassVar, Generic, TypeVar

import numpy as np
import numpy.typing as npt

from selfright.calibration.motion import REBOUND, TrialMotion
from selfright.errors import InputError, check_range
from selfright.experiments.summary import CellSummary, SweepSummary
from selfright.units import DEG

NEVER_THETA = 40.0 * DEG
"""At or below this opening (rad) the robot never righted."""
ALWAYS_THETA = 60.0 * DEG
"""At or above this opening (rad) the robot always righted."""
BOUNDARY_SHIFT = 5.0 * DEG
"""The smallest shift (rad) of the P_right boundary from the slowest to the fastest opening that
counts as "the boundary moves": one step of the protocol's theta grid."""
RISE_TOLERANCE = 0.15
"""Relative spread that "nearly proportional to 1/omega" and "hardly depends on theta" allow."""
START_THETA = -80.0 * DEG
"""Initial theta_body of the righted trials (rad), "near -80 deg"."""
END_THETA = 90.0 * DEG
"""Final theta_body of the righted trials (rad)."""
POSTURE_TOLERANCE = 5.0 * DEG
"""What "near" a posture allows (rad)."""
SD_LIMIT = 0.1
"""Upper limit of the SD of t_right in a cell (s)."""
SERVO_ANGLE_TOLERANCE = 2.0 * DEG
"""Final wing-angle error (rad) that still counts as reaching the commanded angle."""
SERVO_SPEED_TOLERANCE = 0.05
"""Relative opening-speed error that still counts as reaching the commanded speed."""
SERVO_SATURATION_TOLERANCE = 0.05
"""Fraction of the opening at the torque limit that still counts as strong enough."""
OSCILLATION_FRACTION = 0.25
"""Fraction of righted trials that rebound on impact that counts as "often" (reported only)."""
ANGLE_RESOLUTION = 1e-9
"""Angles (rad) are compared to this resolution, so grid arithmetic in degrees does not decide
an observation by round-off."""
FAILURE_VERTICAL = 20.0 * DEG
"""|theta_body| (rad) of a failed trial's final posture that counts as "nearly vertical"."""


@dataclass(frozen=True)
class SymmetricTargets:
    """The numbers of the symmetric observations (docs/calibration.md); the defaults are the
    study's robot-83g. The tolerances of the method (what "near" or "nearly" allows) stay
    those of the module's constants.

    Attributes
    ----------
    never_theta : float
        At or below this opening the robot never righted (rad).
    always_theta : float
        At or above this opening it always righted (rad).
    start_theta : float
        Signed theta_body at which righted trials started (rad).
    end_theta : float
        theta_body at which righted trials ended (rad).
    sd_limit : float
        Upper limit of the SD of t_right in a cell (s).
    failure_theta : float
        theta_body at which failed trials settled (rad): 0, nearly vertical.
    """

    never_theta: float = NEVER_THETA  # rad
    always_theta: float = ALWAYS_THETA  # rad
    start_theta: float = START_THETA  # rad
    end_theta: float = END_THETA  # rad
    sd_limit: float = SD_LIMIT  # s
    failure_theta: float = 0.0  # rad

    def __post_init__(self) -> None:
        check_range("never_theta", self.never_theta, 0.0, math.pi, unit="rad")
        check_range("always_theta", self.always_theta, 0.0, math.pi, unit="rad")
        if self.always_theta <= self.never_theta:
            raise InputError(
                f"always_theta must be greater than never_theta ({self.never_theta:g} rad), "
                f"got {self.always_theta:g}"
            )
        check_range("start_theta", self.start_theta, -math.pi, math.pi, unit="rad")
        check_range("end_theta", self.end_theta, -math.pi, math.pi, unit="rad")
        check_range("sd_limit", self.sd_limit, 0.0, 10.0, lo_open=True, unit="s")
        check_range("failure_theta", self.failure_theta, -math.pi, math.pi, unit="rad")


WEIGHTS: Mapping[str, float] = {
    "never": 5.0,
    "always": 5.0,
    "faster": 1.0,
    "boundary_moves": 1.0,
    "times_defined": 5.0,
    "t_right_omega": 5.0,
    "t_right_theta": 5.0,
    "t_rise_inv_omega": 1.0,
    "t_rise_theta": 1.0,
    "t_fall_omega": 5.0,
    "t_fall_theta": 5.0,
    "start": 1.0,
    "end": 1.0,
    "sd": 1.0,
    "failure_posture": 5.0,
    "servo_angle": 1.0,
    "servo_speed": 1.0,
    "servo_torque": 1.0,
    "errors": 5.0,
}
"""Weight w_k of each penalty in the misfit J_obs. The P_right bands and the time trends carry
more weight: one wrong cell of a band costs 1, and the trends' penalties are relative rises.
The failure posture weighs as a band: failed trials resting on average 40 deg from vertical
(20 deg outside the band) cost as much as one wrong cell of ``never`` (docs/calibration.md)."""

Array = npt.NDArray[np.float64]

# ---------------------------------------------------------------------------------------------
# Grid arithmetic


def _pairs(z: Array, axis: int) -> list[tuple[float, float]]:
    """Consecutive pairs (prev, next) of defined values along ``axis`` of a grid."""
    zz = z if axis == 1 else z.T
    out: list[tuple[float, float]] = []
    for row in zz:
        v = row[np.isfinite(row)]
        out.extend(zip(v[:-1].tolist(), v[1:].tolist(), strict=True))
    return out


def _edges(x: Array) -> Array:
    """Grid-cell edges of sorted centres x (n >= 2), shape (n + 1,)."""
    mid = 0.5 * (x[1:] + x[:-1])
    return np.concatenate([[x[0] - (mid[0] - x[0])], mid, [x[-1] + (x[-1] - mid[-1])]])


def boundary(summary: SweepSummary) -> tuple[Array, Array]:
    """The P_right boundary theta*(omega) of a symmetric summary (docs/calibration.md).

    Parameters
    ----------
    summary : SweepSummary
        Per-cell aggregates of the symmetric protocol on its theta_wing x omega_wing grid.

    Returns
    -------
    omega : ndarray, shape (n_omega,)
        rad/s.
    theta_star : ndarray, shape (n_omega,)
        rad; NaN with fewer than two openings. Cells without a defined P count as 0.5.
    """
    theta, omega, p = summary.grid("p_right")
    if theta.size < 2:
        return omega, np.full(omega.size, np.nan)
    e = _edges(theta)
    w = np.diff(e)
    p = np.where(np.isfinite(p), p, 0.5)
    return omega, e[0] + ((1.0 - p) * w[:, None]).sum(axis=0)


def _snap(x: float) -> float:
    """An angle (rad) rounded to :data:`ANGLE_RESOLUTION`."""
    return round(x / ANGLE_RESOLUTION) * ANGLE_RESOLUTION


def _boundary_shift(theta_star: Array) -> tuple[float | None, float]:
    """The boundary's excess shift theta*(omega_1) - theta*(omega_n) - BOUNDARY_SHIFT and the
    summed rises of theta* (rad), rounded to :data:`ANGLE_RESOLUTION` so that a shift of
    exactly one grid step counts as one; the excess is None with fewer than two speeds."""
    if theta_star.size < 2 or not np.all(np.isfinite(theta_star)):
        return None, 0.0
    excess = _snap(float(theta_star[0] - theta_star[-1]) - BOUNDARY_SHIFT)
    rises = _snap(float(np.sum(np.maximum(0.0, np.diff(theta_star)))))
    return excess, rises


def _mean_of(z: Array) -> float | None:
    """Mean of the defined values of ``z``; None if there are none."""
    z = z[np.isfinite(z)]
    return float(z.mean()) if z.size else None


def _worst(motions: Sequence[TrialMotion], attr: str) -> float | None:
    """Largest defined ``attr`` of the trials; None if there is none."""
    vals = [getattr(mo, attr) for mo in motions if getattr(mo, attr) is not None]
    return float(max(vals)) if vals else None


def _excess(value: float | None, tolerance: float) -> float:
    """Relative excess of ``value`` over ``tolerance``, 0 within it or when undefined."""
    return 0.0 if value is None else max(0.0, value - tolerance) / tolerance


# ---------------------------------------------------------------------------------------------
# What the observations are judged on, and the rows they give


@dataclass(frozen=True)
class Evidence:
    """A symmetric-protocol evaluation as the observations see it.

    Attributes
    ----------
    summary : SweepSummary
        Per-cell aggregates of the symmetric protocol.
    theta : ndarray, shape (n_theta,)
        The opening grid (rad).
    omega : ndarray, shape (n_omega,)
        The speed grid (rad/s).
    p : ndarray, shape (n_theta, n_omega)
        P_right (-); NaN where undefined.
    motions : tuple of TrialMotion
        Per-trial postures and servo tracking; empty without motion data.
    targets : SymmetricTargets
        The observations' numbers.
    """

    summary: SweepSummary
    theta: Array  # rad, the opening grid, shape (n_theta,)
    omega: Array  # rad/s, the speed grid, shape (n_omega,)
    p: Array  # -, P_right, shape (n_theta, n_omega); NaN where undefined
    motions: tuple[TrialMotion, ...]
    targets: SymmetricTargets = SymmetricTargets()

    @classmethod
    def of(
        cls,
        summary: SweepSummary,
        motions: Sequence[TrialMotion],
        targets: SymmetricTargets | None = None,
    ) -> Evidence:
        """The evidence of ``summary`` and ``motions``.

        Parameters
        ----------
        summary : SweepSummary
            Per-cell aggregates; :class:`InputError` if not on the symmetric protocol's
            theta_wing x omega_wing grid.
        motions : sequence of TrialMotion
            Per-trial motion measures, possibly empty.
        targets : SymmetricTargets, optional
            The observations' numbers; default the study's.
        """
        if tuple(summary.grid_keys) != ("theta_wing", "omega_wing"):
            raise InputError(
                "calibration needs a symmetric-protocol summary "
                f"(grid theta_wing x omega_wing), got {summary.grid_keys}"
            )
        theta, omega, p = summary.grid("p_right")
        return cls(summary, theta, omega, p, tuple(motions), targets or SymmetricTargets())

    def never_band(self) -> npt.NDArray[np.bool_]:
        """Openings at or below ``targets.never_theta``, shape (n_theta,)."""
        return self.theta <= self.targets.never_theta + ANGLE_RESOLUTION

    def always_band(self) -> npt.NDArray[np.bool_]:
        """Openings at or above ``targets.always_theta``, shape (n_theta,)."""
        return self.theta >= self.targets.always_theta - ANGLE_RESOLUTION

    def righted(self) -> list[TrialMotion]:
        """The trials that righted."""
        return [mo for mo in self.motions if mo.outcome == "success"]


@dataclass(frozen=True)
class ObservationCheck:
    """One row of the observation table (docs/calibration.md).

    Attributes
    ----------
    key : str
        The observation's key (of :data:`WEIGHTS` for a weighted one).
    observation : str
        The physical robot's observation, in words.
    criterion : str
        How the model is tested.
    value : float or None
        The model's value (``unit``); None where it cannot be evaluated.
    unit : {"rad", "s", "-"}
        Unit of ``value`` and ``margin`` (SI).
    met : bool or None
        Whether the observation is met; None where it cannot be evaluated (for example the
        SD of t_right with one trial per cell).
    margin : float or None
        By how much it is met (> 0) or missed (< 0), in ``unit``.
    detail : str
        What the value is, with counts.
    weighted : bool
        Whether the observation enters the objective.
    """

    key: str
    observation: str  # the physical robot's observation, in words
    criterion: str  # how the model is tested
    value: float | None
    unit: str  # "rad", "s" or "-"
    met: bool | None
    margin: float | None
    detail: str  # what the value is, counts
    weighted: bool

    def to_dict(self) -> dict[str, object]:
        """The row for JSON and report tables: angles in degrees."""
        f = 1.0 / DEG if self.unit == "rad" else 1.0
        unit = "deg" if self.unit == "rad" else self.unit

        def conv(x: float | None) -> float | None:
            return None if x is None or not math.isfinite(x) else float(x) * f

        return {
            "key": self.key,
            "observation": self.observation,
            "criterion": self.criterion,
            "value": conv(self.value),
            "unit": unit,
            "met": self.met,
            "margin": conv(self.margin),
            "detail": self.detail,
            "weighted": self.weighted,
        }


E = TypeVar("E")
"""The evidence type that an observation is judged on: :class:`Evidence` for the symmetric
protocol, :class:`~selfright.calibration.asymmetric.AsymmetricEvidence` for the asymmetric one;
another protocol brings its own (docs/calibration.md)."""


@dataclass(frozen=True)
class Observation(ABC, Generic[E]):
    """One observation of the physical robot: what it measures on an evaluation and its row of
    the observation table. On its own it is reported only; :class:`WeightedObservation` adds
    the penalty that enters the misfit. It is generic in the evidence type ``E`` it is judged
    on, so that each protocol's observations are typed by their own evidence.

    Attributes
    ----------
    key : str
        Key of the table row (and of :data:`WEIGHTS` for a weighted observation).
    text : str
        The observation, in words.
    """

    key: str  # key of the table row (and of WEIGHTS for a weighted observation)
    text: str  # the observation, in words

    weighted: ClassVar[bool] = False

    @abstractmethod
    def measure(self, ev: E) -> object:
        """The quantity of ``ev`` that the observation is judged on (SI).

        Parameters
        ----------
        ev : E
            The evaluation as the observations of its protocol see it (for the symmetric
            protocol an :class:`Evidence`: its P_right grid, its summary's mean times and SDs,
            and its trials' motions).
        """

    @abstractmethod
    def check(self, ev: E) -> ObservationCheck:
        """The observation's row for ``ev``.

        Parameters
        ----------
        ev : E
            The evaluation, as for :meth:`measure`.
        """

    def _row(
        self,
        criterion: str,
        value: float | None,
        unit: str,
        met: bool | None,
        margin: float | None,
        detail: str,
    ) -> ObservationCheck:
        return ObservationCheck(
            self.key, self.text, criterion, value, unit, met, margin, detail, self.weighted
        )

    def _unevaluated(self, criterion: str, unit: str, detail: str) -> ObservationCheck:
        return self._row(criterion, None, unit, None, None, detail)


@dataclass(frozen=True)
class WeightedObservation(Observation[E]):
    """An observation that enters the misfit with the weight ``WEIGHTS[key]``.

    Attributes
    ----------
    key, text : str
        As for :class:`Observation`.
    """

    weighted: ClassVar[bool] = True

    @abstractmethod
    def penalty(self, ev: E) -> float:
        """The penalty p_k >= 0 (-), zero when the observation is met (docs/calibration.md).

        Parameters
        ----------
        ev : E
            The evaluation, as for :meth:`measure`.
        """


# ---------------------------------------------------------------------------------------------
# The P_right pattern


@dataclass(frozen=True)
class BandMeasure:
    """The P_right of a band of openings where the robot never (always) righted.

    Attributes
    ----------
    present : bool
        Whether the grid has an opening in the band.
    shortfall : float or None
        Mean P (mean 1 - P) over the band's defined cells (-); None if none is defined.
    edge : float or None
        Lowest righting (highest failing) opening at any speed (rad); None if there is none.
    """

    present: bool  # the grid has an opening in the band
    shortfall: float | None  # -, mean P (mean 1 - P) over the band's defined cells
    edge: float | None  # rad, lowest righting (highest failing) opening at any speed


@dataclass(frozen=True)
class NeverRights(WeightedObservation[Evidence]):
    """At or below :data:`NEVER_THETA` the robot never righted.

    Attributes
    ----------
    key, text : str
        As for :class:`Observation`.
    """

    def measure(self, ev: Evidence) -> BandMeasure:
        """The band's mean P_right and the lowest opening that rights.

        Parameters
        ----------
        ev : Evidence
            The evaluation; its P_right grid is used.
        """
        band = ev.never_band()
        rights = np.isfinite(ev.p) & (ev.p > 0.0)
        edge = float(ev.theta[rights.any(axis=1)].min()) if rights.any() else None
        return BandMeasure(bool(band.any()), _mean_of(ev.p[band]), edge)

    def penalty(self, ev: Evidence) -> float:
        """Mean P_right over the band's cells (-); 0 without a defined cell.

        Parameters
        ----------
        ev : Evidence
            The evaluation; its P_right grid is used.
        """
        return self.measure(ev).shortfall or 0.0

    def check(self, ev: Evidence) -> ObservationCheck:
        """The row: the lowest righting opening and its margin below the band's edge.

        Parameters
        ----------
        ev : Evidence
            The evaluation; its P_right grid is used.
        """
        ms = self.measure(ev)
        never = ev.targets.never_theta / DEG
        if not ms.present:
            return self._unevaluated(
                "P_right = 0 in every cell", "rad", f"no cell at or below {never:g} deg"
            )
        fr = ms.edge
        return self._row(
            f"P_right = 0 in every cell with theta_wing <= {never:g} deg; margin: lowest "
            f"righting theta_wing - {never:g} deg",
            fr,
            "rad",
            None if ms.shortfall is None else ms.shortfall == 0.0,
            None if fr is None else fr - ev.targets.never_theta,
            "lowest theta_wing with P_right > 0 at any speed"
            if fr is not None
            else "the model never rights on this grid",
        )


@dataclass(frozen=True)
class AlwaysRights(WeightedObservation[Evidence]):
    """At or above :data:`ALWAYS_THETA` the robot always righted.

    Attributes
    ----------
    key, text : str
        As for :class:`Observation`.
    """

    def measure(self, ev: Evidence) -> BandMeasure:
        """The band's mean 1 - P_right and the highest opening that fails.

        Parameters
        ----------
        ev : Evidence
            The evaluation; its P_right grid is used.
        """
        band = ev.always_band()
        fails = np.isfinite(ev.p) & (ev.p < 1.0)
        edge = float(ev.theta[fails.any(axis=1)].max()) if fails.any() else None
        mean_p = _mean_of(ev.p[band])
        return BandMeasure(bool(band.any()), None if mean_p is None else 1.0 - mean_p, edge)

    def penalty(self, ev: Evidence) -> float:
        """1 - mean P_right over the band's cells (-); 0 without a defined cell.

        Parameters
        ----------
        ev : Evidence
            The evaluation; its P_right grid is used.
        """
        return self.measure(ev).shortfall or 0.0

    def check(self, ev: Evidence) -> ObservationCheck:
        """The row: the highest failing opening and its margin above the band's edge.

        Parameters
        ----------
        ev : Evidence
            The evaluation; its P_right grid is used.
        """
        ms = self.measure(ev)
        always = ev.targets.always_theta / DEG
        if not ms.present:
            return self._unevaluated(
                "P_right = 1 in every cell", "rad", f"no cell at or above {always:g} deg"
            )
        lf = ms.edge
        return self._row(
            f"P_right = 1 in every cell with theta_wing >= {always:g} deg; margin: {always:g} "
            "deg - highest "
            "theta_wing that fails",
            lf,
            "rad",
            None if ms.shortfall is None else ms.shortfall == 0.0,
            None if lf is None else ev.targets.always_theta - lf,
            "highest theta_wing with P_right < 1 at any speed"
            if lf is not None
            else "the model rights in every cell",
        )


@dataclass(frozen=True)
class FasterRights(WeightedObservation[Evidence]):
    """Between the bands the robot righted at faster openings and failed at slower ones.

    Attributes
    ----------
    key, text : str
        As for :class:`Observation`.
    """

    def measure(self, ev: Evidence) -> tuple[float | None, float | None]:
        """The summed drops of P_right as omega grows and the largest gain from the slowest to
        the fastest opening (-), over the openings between the bands; None without such an
        opening or with one speed (the gain also without a defined pair).

        Parameters
        ----------
        ev : Evidence
            The evaluation; its P_right grid is used.
        """
        band = ~ev.never_band() & ~ev.always_band()
        if not (band.any() and ev.omega.size >= 2):
            return None, None
        drops = float(sum(max(0.0, a - b) for a, b in _pairs(ev.p[band], axis=1)))
        g = ev.p[band][:, -1] - ev.p[band][:, 0]
        g = g[np.isfinite(g)]
        return drops, (float(g.max()) if g.size else None)

    def penalty(self, ev: Evidence) -> float:
        """The summed drops of P_right as omega grows (-).

        Parameters
        ----------
        ev : Evidence
            The evaluation; its P_right grid is used.
        """
        return self.measure(ev)[0] or 0.0

    def check(self, ev: Evidence) -> ObservationCheck:
        """The row: the largest gain, or minus the summed drops when P_right ever falls.

        Parameters
        ----------
        ev : Evidence
            The evaluation; its P_right grid is used.
        """
        measured_drops, gain = self.measure(ev)
        crit = (
            "P_right never falls as omega_wing grows, and rises from slowest to fastest at "
            "some theta_wing"
        )
        if gain is None:
            return self._unevaluated(
                crit,
                "-",
                f"no opening strictly between {ev.targets.never_theta / DEG:g} and "
                f"{ev.targets.always_theta / DEG:g} deg, or one speed",
            )
        drops = measured_drops or 0.0
        return self._row(
            crit,
            gain,
            "-",
            gain > 0.0 and drops == 0.0,
            gain if drops == 0.0 else -drops,
            f"largest P_right gain from slowest to fastest opening; P_right drops by {drops:g} "
            "in total as omega_wing grows",
        )


@dataclass(frozen=True)
class BoundaryMoves(WeightedObservation[Evidence]):
    """The boundary between failing and righting moves to smaller openings as omega grows.

    Attributes
    ----------
    key, text : str
        As for :class:`Observation`.
    """

    def measure(self, ev: Evidence) -> tuple[Array, float | None, float]:
        """theta* (rad, shape (n_omega,)), its excess shift over :data:`BOUNDARY_SHIFT` (rad,
        None with fewer than two speeds) and its summed rises (rad).

        Parameters
        ----------
        ev : Evidence
            The evaluation; its summary's P_right grid gives :func:`boundary`.
        """
        theta_star = boundary(ev.summary)[1]
        return (theta_star, *_boundary_shift(theta_star))

    def penalty(self, ev: Evidence) -> float:
        """The missing shift plus the summed rises of theta*, over :data:`BOUNDARY_SHIFT` (-).

        Parameters
        ----------
        ev : Evidence
            The evaluation, as for :meth:`measure`.
        """
        _, excess, rises = self.measure(ev)
        return 0.0 if excess is None else (max(0.0, -excess) + rises) / BOUNDARY_SHIFT

    def check(self, ev: Evidence) -> ObservationCheck:
        """The row: theta*(slowest) - theta*(fastest), its margin over the required shift.

        Parameters
        ----------
        ev : Evidence
            The evaluation, as for :meth:`measure`.
        """
        ts, excess, rises = self.measure(ev)
        crit = (
            "boundary theta* (50% crossing of P_right) falls by >= 5 deg from slowest to "
            "fastest opening, never rising"
        )
        if excess is None:
            return self._unevaluated(crit, "rad", "needs two openings and two speeds")
        margin = excess if rises == 0.0 else min(excess, -rises)
        return self._row(
            crit,
            excess + BOUNDARY_SHIFT,
            "rad",
            margin >= 0.0,
            margin,
            "theta*(slowest) - theta*(fastest); theta* = "
            + ", ".join(f"{v / DEG:.1f}" for v in ts)
            + " deg from slowest to fastest",
        )


# ---------------------------------------------------------------------------------------------
# The timing


@dataclass(frozen=True)
class TimeTrend(WeightedObservation[Evidence]):
    """A mean time (t_right or t_fall) falls along one axis of the grid.

    Attributes
    ----------
    key, text : str
        As for :class:`Observation`.
    quantity : {"t_right", "t_fall"}
        The time whose per-cell mean is judged.
    axis : {0, 1}
        1: along omega_wing at each theta_wing; 0: along theta_wing at each omega_wing.
    """

    quantity: str  # "t_right" or "t_fall"
    axis: int  # 1: along omega_wing at each theta_wing; 0: along theta_wing at each omega_wing

    def measure(self, ev: Evidence) -> list[tuple[float, float]]:
        """Consecutive pairs (prev, next) of defined mean times (s) along the axis.

        Parameters
        ----------
        ev : Evidence
            The evaluation; its summary's mean ``quantity`` per cell is used.
        """
        return _pairs(ev.summary.grid(f"{self.quantity}_mean")[2], axis=self.axis)

    def penalty(self, ev: Evidence) -> float:
        """Sum of the relative rises max(0, next / prev - 1) of the pairs (-).

        Parameters
        ----------
        ev : Evidence
            The evaluation, as for :meth:`measure`.
        """
        return float(sum(max(0.0, b / a - 1.0) for a, b in self.measure(ev)))

    def check(self, ev: Evidence) -> ObservationCheck:
        """The row: the smallest relative decrease over the pairs.

        Parameters
        ----------
        ev : Evidence
            The evaluation, as for :meth:`measure`.
        """
        pairs = self.measure(ev)
        along = "omega_wing" if self.axis == 1 else "theta_wing"
        if not pairs:
            return self._unevaluated(
                f"mean time falls at every step of {along}",
                "-",
                "no two neighbouring cells righted",
            )
        dec = [(a - b) / a for a, b in pairs]
        worst = float(min(dec))
        n_bad = sum(d <= 0.0 for d in dec)
        return self._row(
            f"mean time falls at every step of {along} (relative decrease > 0)",
            worst,
            "-",
            worst > 0.0,
            worst,
            f"smallest relative decrease over {len(dec)} neighbouring pairs; {n_bad} do not fall",
        )


@dataclass(frozen=True)
class RiseInverseOmega(WeightedObservation[Evidence]):
    """t_rise is nearly proportional to 1/omega_wing.

    Attributes
    ----------
    key, text : str
        As for :class:`Observation`.
    """

    def measure(self, ev: Evidence) -> list[float]:
        """The coefficient of variation of t_rise * omega across speeds (-), one per opening
        that rights at two speeds or more.

        Parameters
        ----------
        ev : Evidence
            The evaluation; its summary's mean t_rise per cell is used.
        """
        rise = ev.summary.grid("t_rise_mean")[2]
        cv = []
        for row in rise * ev.omega[None, :]:
            v = row[np.isfinite(row)]
            if v.size >= 2:
                cv.append(float(v.std() / v.mean()))
        return cv

    def penalty(self, ev: Evidence) -> float:
        """Mean relative excess of the coefficients over :data:`RISE_TOLERANCE` (-).

        Parameters
        ----------
        ev : Evidence
            The evaluation, as for :meth:`measure`.
        """
        cv = self.measure(ev)
        return float(np.mean([_excess(c, RISE_TOLERANCE) for c in cv])) if cv else 0.0

    def check(self, ev: Evidence) -> ObservationCheck:
        """The row: the largest coefficient of variation.

        Parameters
        ----------
        ev : Evidence
            The evaluation, as for :meth:`measure`.
        """
        cv = self.measure(ev)
        if not cv:
            return self._unevaluated(
                "needs two righting speeds", "-", "no opening rights at two speeds"
            )
        v = max(cv)
        return self._row(
            f"coefficient of variation of t_rise * omega_wing across speeds <= {RISE_TOLERANCE:g}"
            " at each theta_wing",
            v,
            "-",
            v <= RISE_TOLERANCE,
            RISE_TOLERANCE - v,
            f"largest over {len(cv)} openings",
        )


@dataclass(frozen=True)
class RiseTheta(WeightedObservation[Evidence]):
    """t_rise hardly depends on theta_wing.

    Attributes
    ----------
    key, text : str
        As for :class:`Observation`.
    """

    def measure(self, ev: Evidence) -> list[float]:
        """(max - min) / mean of t_rise across openings (-), one per speed that rights at two
        openings or more.

        Parameters
        ----------
        ev : Evidence
            The evaluation; its summary's mean t_rise per cell is used.
        """
        rise = ev.summary.grid("t_rise_mean")[2]
        spread = []
        for col in rise.T:
            v = col[np.isfinite(col)]
            if v.size >= 2:
                spread.append(float((v.max() - v.min()) / v.mean()))
        return spread

    def penalty(self, ev: Evidence) -> float:
        """Mean relative excess of the spreads over :data:`RISE_TOLERANCE` (-).

        Parameters
        ----------
        ev : Evidence
            The evaluation, as for :meth:`measure`.
        """
        spread = self.measure(ev)
        return float(np.mean([_excess(r, RISE_TOLERANCE) for r in spread])) if spread else 0.0

    def check(self, ev: Evidence) -> ObservationCheck:
        """The row: the largest spread.

        Parameters
        ----------
        ev : Evidence
            The evaluation, as for :meth:`measure`.
        """
        spread = self.measure(ev)
        if not spread:
            return self._unevaluated(
                "needs two righting openings", "-", "no speed rights at two openings"
            )
        v = max(spread)
        return self._row(
            f"(max - min) / mean of t_rise across theta_wing <= {RISE_TOLERANCE:g} at each "
            "omega_wing",
            v,
            "-",
            v <= RISE_TOLERANCE,
            RISE_TOLERANCE - v,
            f"largest over {len(spread)} speeds",
        )


@dataclass(frozen=True)
class Repeatable(WeightedObservation[Evidence]):
    """The trials were highly repeatable: the SD of t_right stays under :data:`SD_LIMIT`.

    Attributes
    ----------
    key, text : str
        As for :class:`Observation`.
    """

    def measure(self, ev: Evidence) -> Array:
        """The defined SDs of t_right (s), one per cell with two righted trials or more.

        Parameters
        ----------
        ev : Evidence
            The evaluation; its summary's SD of t_right per cell is used.
        """
        sd = ev.summary.values("t_right_sd")
        return sd[np.isfinite(sd)]

    def penalty(self, ev: Evidence) -> float:
        """Sum over the cells of the relative excess of the SD over :data:`SD_LIMIT` (-).

        Parameters
        ----------
        ev : Evidence
            The evaluation, as for :meth:`measure`.
        """
        return float(sum(_excess(s, ev.targets.sd_limit) for s in self.measure(ev)))

    def check(self, ev: Evidence) -> ObservationCheck:
        """The row: the largest SD.

        Parameters
        ----------
        ev : Evidence
            The evaluation, as for :meth:`measure`.
        """
        sd = self.measure(ev)
        if not sd.size:
            return self._unevaluated(
                "needs >= 2 righted trials in a cell", "s", "no cell with two righted trials"
            )
        v = float(sd.max())
        limit = ev.targets.sd_limit
        n_bad = int(np.sum(sd >= limit))
        return self._row(
            f"largest SD of t_right over the cells < {limit:g} s",
            v,
            "s",
            v < limit,
            limit - v,
            f"{sd.size} cells with >= 2 righted trials; {n_bad} at or above {limit:g} s",
        )


def _righted(cell: CellSummary) -> bool:
    """Whether a trial of ``cell`` righted: a success among its outcome counts, or, for a
    summary without counts, a P_right above 0."""
    if any(cell.outcomes.values()):
        return cell.outcomes.get("success", 0) > 0
    return cell.p_right is not None and cell.p_right > 0.0


@dataclass(frozen=True)
class TimesDefined(WeightedObservation[Evidence]):
    """Every cell where the robot righted has a righting time: the study measured t_right,
    t_rise and t_fall of every successful trial, which ended lying on its back's opposite
    (theta_body +90 deg). A model whose righted trials never reach the end of the fall
    (theta_body 85 deg) has no times, and its time trends cannot be judged; this observation
    keeps that from passing for a fit (docs/calibration.md).

    Attributes
    ----------
    key, text : str
        As for :class:`~selfright.calibration.observations.Observation`.
    """

    def measure(self, ev: Evidence) -> tuple[int, int]:
        """The cells with a righted trial but no mean t_right, and the cells with a righted
        trial.

        Parameters
        ----------
        ev : Evidence
            The evaluation; its summary's cells are used.
        """
        righted = [c for c in ev.summary.cells if _righted(c)]
        return sum(c.t_right_mean is None for c in righted), len(righted)

    def penalty(self, ev: Evidence) -> float:
        """The share of the cells with a righted trial that have no t_right (-).

        Parameters
        ----------
        ev : Evidence
            The evaluation.
        """
        missing, n = self.measure(ev)
        return missing / n if n else 0.0

    def check(self, ev: Evidence) -> ObservationCheck:
        """The row: that share, met at 0.

        Parameters
        ----------
        ev : Evidence
            The evaluation.
        """
        missing, n = self.measure(ev)
        crit = "every cell with a righted trial has a mean t_right; value: share without"
        if not n:
            return self._unevaluated(crit, "-", "no cell righted")
        share = missing / n
        margin = -share if missing else 0.0
        return self._row(crit, share, "-", missing == 0, margin, f"{missing} of {n} cells")


# ---------------------------------------------------------------------------------------------
# The postures and the servos


@dataclass(frozen=True)
class Posture(WeightedObservation[Evidence]):
    """The righted trials start (end) near a body posture.

    Attributes
    ----------
    key, text : str
        As for :class:`Observation`.
    target : float
        The posture's theta_body (rad).
    attr : {"theta_body_start_signed", "theta_body_final"}
        The :class:`TrialMotion` field judged.
    """

    target: float  # rad, theta_body
    attr: str  # TrialMotion field: "theta_body_start_signed" or "theta_body_final"

    def measure(self, ev: Evidence) -> tuple[float | None, list[float]]:
        """The mean posture of the righted trials (rad; None without motion data) and each
        righted trial's posture.

        Parameters
        ----------
        ev : Evidence
            The evaluation; its righted trials' motions are used.
        """
        vals = [getattr(mo, self.attr) for mo in ev.righted()]
        if not vals or any(v is None for v in vals):
            return None, vals
        return float(np.mean(vals)), vals

    def penalty(self, ev: Evidence) -> float:
        """Relative excess of |mean - target| over :data:`POSTURE_TOLERANCE` (-).

        Parameters
        ----------
        ev : Evidence
            The evaluation, as for :meth:`measure`.
        """
        mean, _ = self.measure(ev)
        return 0.0 if mean is None else _excess(abs(mean - self.target), POSTURE_TOLERANCE)

    def check(self, ev: Evidence) -> ObservationCheck:
        """The row: the mean posture and its margin within the tolerance.

        Parameters
        ----------
        ev : Evidence
            The evaluation, as for :meth:`measure`.
        """
        mean, vals = self.measure(ev)
        crit = (
            f"|mean theta_body - ({self.target / DEG:+.0f} deg)| <= {POSTURE_TOLERANCE / DEG:g} deg"
        )
        if mean is None:
            return self._unevaluated(crit, "rad", "no righted trial with motion data")
        margin = POSTURE_TOLERANCE - abs(mean - self.target)
        return self._row(
            crit,
            mean,
            "rad",
            margin >= 0.0,
            margin,
            f"mean over {len(vals)} righted trials, range {min(vals) / DEG:.1f} to "
            f"{max(vals) / DEG:.1f} deg",
        )


@dataclass(frozen=True)
class Oscillation(Observation[Evidence]):
    """The righted trials often oscillated on impact before settling (reported only: the study
    does not quantify it).

    Attributes
    ----------
    key, text : str
        As for :class:`Observation`.
    """

    def measure(self, ev: Evidence) -> list[bool]:
        """Whether each righted trial with motion data rebounded.

        Parameters
        ----------
        ev : Evidence
            The evaluation; its righted trials' motions are used.
        """
        return [mo.rebounded for mo in ev.righted() if mo.rebounded is not None]

    def check(self, ev: Evidence) -> ObservationCheck:
        """The row: the share of righted trials that rebound.

        Parameters
        ----------
        ev : Evidence
            The evaluation, as for :meth:`measure`.
        """
        reb = self.measure(ev)
        crit = (
            f"share of righted trials whose theta_body drops >= {REBOUND / DEG:g} deg below its "
            f"final value after reaching 85 deg >= {OSCILLATION_FRACTION:g} (reported only)"
        )
        if not reb:
            return self._unevaluated(crit, "-", "no righted trial with motion data")
        v = float(np.mean(reb))
        return self._row(
            crit,
            v,
            "-",
            v >= OSCILLATION_FRACTION,
            v - OSCILLATION_FRACTION,
            f"{sum(reb)} of {len(reb)} righted trials rebound",
        )


@dataclass(frozen=True)
class FailurePosture(WeightedObservation[Evidence]):
    """The failed trials settled nearly vertical: within :data:`FAILURE_VERTICAL` of
    theta_body = ``target`` (0 for the study's robot; docs/calibration.md).

    The study's description of every failed trial, and the one observation that says where
    the rising phase goes; its penalty is the failed trials' mean distance from the band, so
    that a search can reduce it trial by trial.

    Attributes
    ----------
    key, text : str
        As for :class:`Observation`.
    target : float
        The posture's theta_body (rad).
    """

    target: float = 0.0  # rad, theta_body

    def measure(self, ev: Evidence) -> list[float]:
        """The final theta_body (rad) of each failed trial with motion data.

        Parameters
        ----------
        ev : Evidence
            The evaluation; its failed trials' motions are used.
        """
        return [
            mo.theta_body_final
            for mo in ev.motions
            if mo.outcome == "failure" and mo.theta_body_final is not None
        ]

    def penalty(self, ev: Evidence) -> float:
        """Mean over the failed trials of max(0, |theta_body_final - target| - 20 deg) / 20 deg
        (-).

        0 without failed trials (the P_right bands judge whether there should be some).

        Parameters
        ----------
        ev : Evidence
            The evaluation, as for :meth:`measure`.
        """
        fail = self.measure(ev)
        if not fail:
            return 0.0
        return float(np.mean([_excess(abs(v - self.target), FAILURE_VERTICAL) for v in fail]))

    def check(self, ev: Evidence) -> ObservationCheck:
        """The row: the failed trials' mean final theta_body; met when every one is within
        the band, the margin that of the farthest.

        Parameters
        ----------
        ev : Evidence
            The evaluation, as for :meth:`measure`.
        """
        fail = self.measure(ev)
        band, target = FAILURE_VERTICAL / DEG, self.target / DEG
        crit = (
            f"every failed trial's |final theta_body - ({target:+.0f} deg)| <= {band:g} deg; "
            f"penalty their mean distance outside the band / {band:g} deg"
        )
        if not fail:
            return self._unevaluated(crit, "rad", "no failed trial with motion data")
        v = float(np.mean(fail))
        margin = FAILURE_VERTICAL - max(abs(x - self.target) for x in fail)
        outside = sum(abs(x - self.target) > FAILURE_VERTICAL for x in fail)
        return self._row(
            crit,
            v,
            "rad",
            margin >= 0.0,
            margin,
            f"mean over {len(fail)} failed trials, range {min(fail) / DEG:.1f} to "
            f"{max(fail) / DEG:.1f} deg; {outside} outside the band",
        )


@dataclass(frozen=True)
class ServoTracking(WeightedObservation[Evidence]):
    """The worst trial's servo tracking stays within a tolerance.

    Attributes
    ----------
    key, text : str
        As for :class:`Observation`.
    attr : {"angle_error", "speed_error", "saturation"}
        The :class:`TrialMotion` field judged.
    tolerance : float
        Largest value that meets the observation, in ``unit``.
    unit : {"rad", "-"}
        Unit of the field.
    criterion : str
        The criterion, in words, for the table.
    """

    attr: str  # TrialMotion field
    tolerance: float  # in unit
    unit: str  # "rad" or "-"
    criterion: str

    def measure(self, ev: Evidence) -> tuple[float | None, int]:
        """The worst trial's value (in unit; None without motion data) and the trial count.

        Parameters
        ----------
        ev : Evidence
            The evaluation; every trial's motion is used.
        """
        n = sum(getattr(mo, self.attr) is not None for mo in ev.motions)
        return _worst(ev.motions, self.attr), n

    def penalty(self, ev: Evidence) -> float:
        """Relative excess of the worst trial's value over ``tolerance`` (-).

        Parameters
        ----------
        ev : Evidence
            The evaluation, as for :meth:`measure`.
        """
        return _excess(self.measure(ev)[0], self.tolerance)

    def check(self, ev: Evidence) -> ObservationCheck:
        """The row: the worst trial's value and its margin within ``tolerance``.

        Parameters
        ----------
        ev : Evidence
            The evaluation, as for :meth:`measure`.
        """
        v, n = self.measure(ev)
        return self._row(
            self.criterion,
            v,
            self.unit,
            None if v is None else v <= self.tolerance,
            None if v is None else self.tolerance - v,
            f"worst of {n} trials" if n else "no motion data",
        )


# ---------------------------------------------------------------------------------------------
# The table, the penalties and the misfit


def symmetric_observations(
    targets: SymmetricTargets | None = None,
) -> tuple[Observation[Evidence], ...]:
    """The physical robot's observations of the symmetric protocol, in the table's order, with
    ``targets``' numbers in their words (docs/calibration.md).

    Parameters
    ----------
    targets : SymmetricTargets, optional
        The observations' numbers; default the study's robot-83g.
    """
    t = SymmetricTargets() if targets is None else targets
    never, always = t.never_theta / DEG, t.always_theta / DEG
    return (
        NeverRights("never", f"theta_wing <= {never:g} deg: never righted (25-125 deg/s)"),
        AlwaysRights("always", f"theta_wing >= {always:g} deg: always righted, even at 25 deg/s"),
        FasterRights(
            "faster",
            f"{never:g} < theta_wing < {always:g} deg: righted at faster openings, failed at "
            "slower ones",
        ),
        BoundaryMoves(
            "boundary_moves", "the boundary moves to smaller theta_wing as omega_wing grows"
        ),
        TimesDefined("times_defined", "every righted trial had its righting times measured"),
        TimeTrend("t_right_omega", "t_right fell with omega_wing at each theta_wing", "t_right", 1),
        TimeTrend("t_right_theta", "t_right fell with theta_wing at each omega_wing", "t_right", 0),
        RiseInverseOmega("t_rise_inv_omega", "t_rise nearly proportional to 1/omega_wing"),
        RiseTheta("t_rise_theta", "t_rise hardly depended on theta_wing"),
        TimeTrend("t_fall_omega", "t_fall fell with omega_wing", "t_fall", 1),
        TimeTrend("t_fall_theta", "t_fall fell with theta_wing", "t_fall", 0),
        Posture(
            "start",
            f"successful trials started near theta_body = {t.start_theta / DEG:g} deg, tilted "
            "toward the head",
            t.start_theta,
            "theta_body_start_signed",
        ),
        Posture(
            "end",
            f"successful trials ended at theta_body = {t.end_theta / DEG:+g} deg",
            t.end_theta,
            "theta_body_final",
        ),
        Oscillation("oscillation", "successful trials often oscillated on impact before settling"),
        FailurePosture(
            "failure_posture",
            f"failed trials settled nearly vertical (theta_body about {t.failure_theta / DEG:g} "
            "deg; the study's description)",
            t.failure_theta,
        ),
        Repeatable("sd", f"trials were highly repeatable: SD of t_right < {t.sd_limit:g} s"),
        ServoTracking(
            "servo_angle",
            "the wings reached their commanded angles",
            "angle_error",
            SERVO_ANGLE_TOLERANCE,
            "rad",
            f"worst final |wing angle - commanded| <= {SERVO_ANGLE_TOLERANCE / DEG:g} deg",
        ),
        ServoTracking(
            "servo_speed",
            "the wings reached their commanded speeds",
            "speed_error",
            SERVO_SPEED_TOLERANCE,
            "-",
            f"worst |achieved / commanded opening speed - 1| <= {SERVO_SPEED_TOLERANCE:g}",
        ),
        ServoTracking(
            "servo_torque",
            "the servos were strong enough",
            "saturation",
            SERVO_SATURATION_TOLERANCE,
            "-",
            f"worst share of the opening at the torque limit <= {SERVO_SATURATION_TOLERANCE:g}",
        ),
    )


OBSERVATIONS: tuple[Observation[Evidence], ...] = symmetric_observations()
"""The physical robot's observations of the symmetric protocol, in the table's order."""

WEIGHTED: tuple[WeightedObservation[Evidence], ...] = tuple(
    o for o in OBSERVATIONS if isinstance(o, WeightedObservation)
)
"""The observations that enter the misfit."""


def _error_share(ev: Evidence) -> float:
    """The share of trials that failed to simulate (-): the misfit's ``errors`` penalty."""
    n_trials = int(sum(c.n_trials for c in ev.summary.cells))
    n_errors = int(sum(c.outcomes.get("error", 0) for c in ev.summary.cells))
    return n_errors / n_trials if n_trials else 0.0


def penalties(
    summary: SweepSummary,
    motions: Sequence[TrialMotion] = (),
    targets: SymmetricTargets | None = None,
) -> dict[str, float]:
    """The per-observation penalties p_k of a symmetric-protocol evaluation (docs/calibration.md).

    Parameters
    ----------
    summary : SweepSummary
        The symmetric protocol's per-cell aggregates (any sub-grid of theta x omega).
    motions : sequence of TrialMotion
        The trials' postures and servo tracking; without them, the posture and servo penalties
        are 0.
    targets : SymmetricTargets, optional
        The observations' numbers; default the study's.

    Returns
    -------
    dict
        One non-negative, dimensionless value for each key of :data:`WEIGHTS`.
    """
    ev = Evidence.of(summary, motions, targets)
    out = dict.fromkeys(WEIGHTS, 0.0)
    for o in symmetric_observations(targets):
        if isinstance(o, WeightedObservation):
            out[o.key] = o.penalty(ev)
    out["errors"] = _error_share(ev)
    return out


def objective(
    summary: SweepSummary,
    motions: Sequence[TrialMotion] = (),
    weights: Mapping[str, float] = WEIGHTS,
) -> float:
    """The misfit J_obs = sum_k w_k p_k of an evaluation (docs/calibration.md); 0 when every
    weighted observation is met.

    Parameters
    ----------
    summary, motions
        The evaluation, as for :func:`penalties`.
    weights : mapping of str to float
        Weight w_k of each penalty key (a subset of :data:`WEIGHTS`' keys); a key left out
        does not count.
    """
    pen = penalties(summary, motions)
    unknown = set(weights) - set(pen)
    if unknown:
        raise InputError(f"unknown penalty {sorted(unknown)[0]!r}; valid: {', '.join(pen)}")
    return float(sum(w * pen[k] for k, w in weights.items()))


def observations(
    summary: SweepSummary,
    motions: Sequence[TrialMotion] = (),
    targets: SymmetricTargets | None = None,
) -> list[ObservationCheck]:
    """The observation table of a symmetric-protocol evaluation.

    Parameters
    ----------
    summary : SweepSummary
        Per-cell aggregates of the symmetric protocol (any sub-grid).
    motions : sequence of TrialMotion
        Per-trial postures and servo tracking; without them those rows are not evaluated.
    targets : SymmetricTargets, optional
        The observations' numbers; default the study's.

    Returns
    -------
    list of ObservationCheck
        One row per entry of :data:`OBSERVATIONS`, in its order.
    """
    ev = Evidence.of(summary, motions, targets)
    return [o.check(ev) for o in symmetric_observations(targets)]


def format_table(checks: Sequence[ObservationCheck]) -> str:
    """The observation table as Markdown (angles in degrees).

    Parameters
    ----------
    checks : sequence of ObservationCheck
        The rows, as :func:`observations` gives them.
    """
    lines = ["| observation | model | met | margin | detail |", "|---|---|---|---|---|"]
    for c in checks:
        d = c.to_dict()
        unit = "" if d["unit"] == "-" else f" {d['unit']}"
        val = "n/a" if d["value"] is None else f"{d['value']:.3g}{unit}"
        mar = "n/a" if d["margin"] is None else f"{d['margin']:+.3g}{unit}"
        met = {True: "met", False: "not met", None: "not evaluated"}[c.met]
        if not c.weighted:
            met += " (reported only)"
        lines.append(f"| {c.observation} | {val} | {met} | {mar} | {c.detail} |")
    return "\n".join(lines)
