"""Planar quasi-static analysis of self-righting (Kessens' framework; docs/planar.md).

The robot is its sagittal section (:func:`selfright.geometry.shape.sagittal_section`): the body
rectangle and both wings as one rigid truncated half-ellipse that turns about the hinge by
theta_wing. At each wing angle the CoM height is the support function of the section's convex
hull,

.. math:: h(\\theta) = \\max_i\\, u(\\theta)\\cdot(c - p_i), \\qquad u(\\theta) = (-\\cos\\theta,
   \\sin\\theta),

whose minima are the stable states (the study's Fig. 8f). A quasi-static path follows the state
that the robot rests in as the wings open, and gives the curves z_overturn, z_right, z_req and
dz (Fig. 8g) and the scalars theta_req, dz_min and dz_shell; :func:`sweep_eps_mu` maps them
over eps and mu (Fig. 9). See docs/planar.md for the model and the choices it makes.

Everything is batched over wing angles, shell shapes and mass ratios; the hulls are one stack
scan over all rows at once.
"""

from __future__ import annotations

import dataclasses
import math
from dataclasses import dataclass
from typing import NotRequired, TypedDict

import numpy as np
from numpy.typing import ArrayLike

from selfright.errors import (
    MEMORY_BUDGET,
    InputError,
    check_finite_array,
    check_memory,
    check_positive_int,
    check_range,
)
from selfright.geometry.morphology import Morphology
from selfright.geometry.orientation import sagittal_up, theta_body_from_sagittal_up
from selfright.geometry.shape import N_ARC, SagittalSection, sagittal_section

DEG = math.pi / 180.0

DEFAULT_N_ARC = N_ARC
"""Arc samples of the wing outline (:data:`selfright.geometry.shape.N_ARC`, 160)."""
DEFAULT_STEP = 0.25 * DEG
"""Wing-angle step of the analysis (rad)."""
DEFAULT_END = 180.0 * DEG
"""Largest wing angle explored (rad), whatever the joint limit."""
DEFAULT_DZ_LIMIT = 75.0 * DEG
"""Upper end of the wing-angle range of dz_min (rad); the study's value (docs/planar.md)."""
SWEEP_EPS = (0.02, 0.30, 0.01)
"""Default eps grid of the morphology sweep: (min, max, step) (the study's Fig. 9)."""
SWEEP_MU = (0.05, 0.1, 0.2, 0.3, 0.4, 0.5)
"""Default mu values of the morphology sweep (the study's Fig. 9)."""

CONTACTS = ("wing", "body", "body+wing")
"""Contact classes; the ``contact`` arrays hold indices into this tuple."""

TOL_CROSS = 1e-12
"""Hull points with |cross product| <= TOL_CROSS * L^2 count as collinear and are dropped."""
TOL_LINE = 1e-9
"""A point within TOL_LINE * L of a resting line touches the ground."""
TOL_FOOT = 1e-12
"""The CoM's foot is strictly inside an edge when its parameter is in (TOL_FOOT, 1 - TOL_FOOT)."""
TOL_ANGLE = 1e-12
"""Angular distances (rad) within this of 2 pi count as 0 (the same state)."""

_TWO_PI = 2.0 * math.pi
_SHEAR = 2.0**-10  # sort key x + _SHEAR * z: a sheared frame with no ties but duplicates
_GEOMETRY_CHUNK = 16  # shell shapes per batch in the sweep (bounds memory)
BYTES_PER_POINT = 160
"""Peak memory (bytes) of :func:`analyse` per wing angle and outline point: about 130 measured
(0.01 to 0.25 deg steps, 160 to 8000 arc samples), with a margin (docs/inputs.md)."""
BYTES_PER_CELL_POINT = 16
"""Further peak memory (bytes) of :func:`sweep_eps_mu` per (eps, mu) cell, wing angle and outline
point: about 13 measured, with a margin (docs/inputs.md)."""
_POP_BLOCK = 16  # stack levels tested at once in a cascade of hull pops
_POP_BLOCK_MAX = 32  # and at most this many (the block doubles while pops go on)
_POP_SINGLE = 4  # pops done level by level before testing blocks of levels


# ---------------------------------------------------------------------------------------------
# Result objects


@dataclass(frozen=True)
class StableStates:
    """Every stable state at every wing angle (docs/planar.md, Fig. 8f), one row per state.

    Rows are ordered by wing angle, then by theta_body.

    Attributes
    ----------
    wing_index : ndarray of int, shape (n_states,)
        Index into the result's ``theta_wing`` grid.
    theta_body : ndarray, shape (n_states,)
        Body pitch (rad) in (-pi, pi].
    com_height : ndarray, shape (n_states,)
        CoM height above the ground (m).
    contact : ndarray of int, shape (n_states,)
        Index into :data:`CONTACTS`.
    upright : ndarray of bool, shape (n_states,)
        Whether the state rests on the body's underside.
    """

    wing_index: np.ndarray
    theta_body: np.ndarray
    com_height: np.ndarray
    contact: np.ndarray
    upright: np.ndarray

    def at(self, k: int) -> StableStates:
        """The stable states at wing-angle index ``k``.

        Parameters
        ----------
        k : int
            Index into the result's ``theta_wing`` grid.
        """
        sel = self.wing_index == k
        return StableStates(*(getattr(self, f.name)[sel] for f in dataclasses.fields(self)))

    @property
    def contact_names(self) -> list[str]:
        """The contact class of every state, by name."""
        return [CONTACTS[i] for i in self.contact]


@dataclass(frozen=True)
class QuasiStaticPath:
    """The tracked stable state at each wing angle (docs/planar.md).

    Attributes
    ----------
    theta_body : ndarray, shape (n_wing,)
        Body pitch (rad) in (-pi, pi].
    com_height : ndarray, shape (n_wing,)
        CoM height above the ground (m).
    contact : ndarray of int, shape (n_wing,)
        Index into :data:`CONTACTS`.
    upright : ndarray of bool, shape (n_wing,)
        Whether the state rests on the body's underside.
    """

    theta_body: np.ndarray
    com_height: np.ndarray
    contact: np.ndarray
    upright: np.ndarray


@dataclass(frozen=True)
class PlanarResult:
    """The planar quasi-static analysis of one morphology (docs/planar.md). SI units, rad.

    Attributes
    ----------
    name : str
        The morphology's name.
    L : float
        Shell length (m), for the normalised values.
    eps, mu : float
        The morphology's shell height ratio and wing mass ratio.
    theta_wing : ndarray, shape (n_wing,)
        The wing-angle grid (rad), from 0.
    states : StableStates
        Every stable state at every wing angle.
    path : QuasiStaticPath
        The quasi-static path.
    z_overturn, z_right, z_req, dz : ndarray, shape (n_wing,)
        The CoM-height curves (m) of the study's Fig. 8g; after righting ``z_overturn`` and
        ``z_req`` are NaN and ``dz`` is 0.
    theta_req : float or None
        Smallest wing angle (rad) at which the path falls to upright; None if it never does.
    dz_min, dz_shell : float
        Minimum of dz over 0 <= theta_wing <= dz_limit, and dz at theta_wing = 0 (m).
    dz_limit : float
        Upper end of the dz_min range (rad).
    n_arc : int
        Arc samples of the wing outline.
    """

    name: str
    L: float
    eps: float
    mu: float
    theta_wing: np.ndarray
    states: StableStates
    path: QuasiStaticPath
    z_overturn: np.ndarray
    z_right: np.ndarray
    z_req: np.ndarray
    dz: np.ndarray
    theta_req: float | None
    dz_min: float
    dz_shell: float
    dz_limit: float
    n_arc: int

    @property
    def dz_min_over_L(self) -> float:
        """dz_min / L (-)."""
        return self.dz_min / self.L

    @property
    def dz_shell_over_L(self) -> float:
        """dz_shell / L (-)."""
        return self.dz_shell / self.L

    @property
    def righted(self) -> np.ndarray:
        """Whether the path has righted at each wing angle, shape (n_wing,)."""
        return np.maximum.accumulate(self.path.upright)


@dataclass(frozen=True)
class MorphologySweep:
    """theta_req, dz_min and dz_shell over eps and mu (the study's Fig. 9).

    Attributes
    ----------
    name : str
        The morphology varied.
    L : float
        Its shell length (m), the same for every cell.
    eps : ndarray, shape (n_eps,)
        Shell height ratios (-), increasing.
    mu : ndarray, shape (n_mu,)
        Wing mass ratios (-).
    theta_req : ndarray, shape (n_eps, n_mu)
        Wing angle needed to right (rad); NaN where the path never rights up to the end of
        the grid.
    dz_min, dz_shell : ndarray, shape (n_eps, n_mu)
        As in :class:`PlanarResult` (m).
    dz_limit : float
        Upper end of the dz_min range (rad).
    """

    name: str
    L: float
    eps: np.ndarray
    mu: np.ndarray
    theta_req: np.ndarray
    dz_min: np.ndarray
    dz_shell: np.ndarray
    dz_limit: float

    @property
    def dz_min_over_L(self) -> np.ndarray:
        """dz_min / L, shape (n_eps, n_mu)."""
        return self.dz_min / self.L

    @property
    def dz_shell_over_L(self) -> np.ndarray:
        """dz_shell / L, shape (n_eps, n_mu)."""
        return self.dz_shell / self.L

    def rows(self) -> list[dict[str, float | None]]:
        """One record per (eps, mu) cell, eps-major: eps, mu, theta_req (rad or None), dz_min,
        dz_shell (m)."""
        out: list[dict[str, float | None]] = []
        for i, e in enumerate(self.eps):
            for j, u in enumerate(self.mu):
                tr = self.theta_req[i, j]
                out.append(
                    {
                        "eps": float(e),
                        "mu": float(u),
                        "theta_req": None if math.isnan(tr) else float(tr),
                        "dz_min": float(self.dz_min[i, j]),
                        "dz_shell": float(self.dz_shell[i, j]),
                    }
                )
        return out


@dataclass(frozen=True)
class SideView:
    """The outlines at one wing angle, in body (x, z) coordinates (m), for a side view.

    Attributes
    ----------
    theta_wing : float
        Wing angle (rad).
    body : ndarray, shape (4, 2)
        Body rectangle, a closed polygon (first point not repeated).
    wing : ndarray, shape (n_arc + 1, 2)
        Wing outline, a closed polygon.
    hull : ndarray, shape (n_hull, 2)
        Convex hull of both, counter-clockwise.
    com : ndarray, shape (2,)
        CoM of the whole section.
    """

    theta_wing: float
    body: np.ndarray
    wing: np.ndarray
    hull: np.ndarray
    com: np.ndarray


# ---------------------------------------------------------------------------------------------
# Public functions


def theta_wing_grid(step: float = DEFAULT_STEP, end: float = DEFAULT_END) -> np.ndarray:
    """The wing-angle grid 0, step, 2 step, ... up to ``end`` (rad), shape (n_wing,).

    Parameters
    ----------
    step : float
        Grid step (rad), in (0, end].
    end : float
        Last wing angle (rad), in (0, pi]; included when it is a whole number of steps (within
        1e-9 of a step).
    """
    n = _n_steps(step, end)
    check_memory(
        f"theta_wing_step {step / DEG:g} deg needs {n + 1:.4g} wing angles",
        8.0 * (n + 1),
        "use a larger step",
    )
    return np.minimum(np.arange(n + 1) * step, end)  # no rounding past end


def _n_steps(step: float, end: float) -> float:
    """Steps of the wing-angle grid (a float, so that a tiny step cannot overflow)."""
    end = check_range("theta_wing_end", end, 0.0, math.pi, lo_open=True, unit="rad")
    step = check_range("theta_wing_step", step, 0.0, end, lo_open=True, unit="rad")
    return math.floor(end / step + 1e-9)


def _round_up(x: float) -> float:
    """``x`` > 0 rounded up to 3 significant digits (a limit that still holds when printed)."""
    scale = 10.0 ** (math.floor(math.log10(x)) - 2)
    return math.ceil(x / scale * (1.0 - 1e-12)) * scale


def check_size(
    n_arc: int,
    step: float,
    end: float = DEFAULT_END,
    n_cells: int = 1,
    name: str = "theta_wing_step",
) -> None:
    """Refuse an analysis whose memory would exceed :data:`selfright.errors.MEMORY_BUDGET`.

    The estimate is ``n_wing * n_points * (BYTES_PER_POINT + BYTES_PER_CELL_POINT * n_cells)``
    with ``n_wing`` wing angles of ``step`` (rad) up to ``end``, ``n_points = n_arc + 5`` outline
    points and ``n_cells`` (eps, mu) cells (1 for :func:`analyse`). The message names ``name``
    and the smallest step that fits.

    Parameters
    ----------
    n_arc : int
        Samples of the wing's arc.
    step, end : float
        Wing-angle grid (rad), as :func:`theta_wing_grid` takes it.
    n_cells : int
        (eps, mu) cells of a sweep.
    name : str
        The step's name in the message (the CLI gives its flag).
    """
    n_wing = _n_steps(step, end) + 1.0
    per_angle = (n_arc + 5.0) * (BYTES_PER_POINT + BYTES_PER_CELL_POINT * float(n_cells))
    need = n_wing * per_angle
    if need > MEMORY_BUDGET:
        fits = math.floor(MEMORY_BUDGET / per_angle) - 1
        others = "fewer arc samples" + (" or eps and mu values" if n_cells > 1 else "")
        step_min = end / fits / DEG if fits >= 1 else math.inf
        advice = (
            f"use a step >= {_round_up(step_min):.3g} deg, or {others}"
            if step_min <= end / DEG
            else f"use {others}"
        )
        count = f"{int(n_wing)}" if n_wing < 1e12 else f"{n_wing:.3g}"
        what = f"{name} {step / DEG:g} deg needs {count} wing angles x {n_arc + 5} points"
        check_memory(what + (f" x {n_cells} cells" if n_cells > 1 else ""), need, advice)


def eps_grid(eps_min: float, eps_max: float, eps_step: float) -> np.ndarray:
    """eps_min, eps_min + step, ... up to eps_max (within 1e-9 of a step), shape (n_eps,).

    Values are rounded to 12 decimals, so that 0.02 + 15 * 0.01 is 0.17.

    Parameters
    ----------
    eps_min, eps_max : float
        First and last shell height ratio (-), each in (0, 2], ``eps_max >= eps_min``.
    eps_step : float
        Step (-), > 0; at most 10000 values.
    """
    lo = check_range("eps_min", eps_min, 0.0, 2.0, lo_open=True)
    hi = check_range("eps_max", eps_max, 0.0, 2.0, lo_open=True)
    if hi < lo:
        raise InputError(f"eps_max must be >= eps_min = {lo:g}, got {hi:g}")
    step = check_range("eps_step", eps_step, 0.0, None, lo_open=True)
    n = int(math.floor((hi - lo) / step + 1e-9)) + 1
    if n > 10_000:
        raise InputError(f"eps grid must have at most 10000 values, got {n}")
    return np.round(lo + step * np.arange(n), 12)


def analyse(
    m: Morphology,
    n_arc: int = DEFAULT_N_ARC,
    step: float = DEFAULT_STEP,
    end: float = DEFAULT_END,
    dz_limit: float = DEFAULT_DZ_LIMIT,
) -> PlanarResult:
    """The planar quasi-static analysis of ``m`` (docs/planar.md).

    Parameters
    ----------
    m : Morphology
        Any morphology; a 3D robot's section carries no wing roll (pitch only).
    n_arc : int
        Samples of the wing's elliptical arc (>= 3).
    step, end : float
        Wing-angle grid (rad): 0 to ``end`` (at most pi) by ``step``.
    dz_limit : float
        Upper end (rad) of the range of dz_min, in [0, end].
    """
    n_arc = check_positive_int("n_arc", n_arc, lo=3, hi=100_000)
    check_size(n_arc, step, end)
    return analyse_section(
        sagittal_section(m, n_arc),
        theta_wing_grid(step, end),
        dz_limit,
        name=m.name,
        eps=m.eps,
        mu=m.mu,
        n_arc=n_arc,
    )


def analyse_section(
    section: SagittalSection,
    theta_wing: np.ndarray | None = None,
    dz_limit: float = DEFAULT_DZ_LIMIT,
    name: str = "section",
    eps: float = math.nan,
    mu: float = math.nan,
    n_arc: int | None = None,
) -> PlanarResult:
    """The analysis of a given sagittal section (docs/planar.md), for example a bare rectangle.

    The body's underside is the segment ``body[0]``-``body[1]``.

    Parameters
    ----------
    section : SagittalSection
        The outlines and masses.
    theta_wing : ndarray, shape (n_wing,), optional
        Wing-angle grid (rad), from 0, strictly increasing; default :func:`theta_wing_grid`.
    dz_limit : float
        Upper end (rad) of the range of dz_min, in [0, ``theta_wing[-1]``].
    name : str
        Name of the result.
    eps, mu : float
        Shell height and wing mass ratios recorded in the result; NaN when unknown.
    n_arc : int, optional
        Arc samples recorded in the result; default ``len(section.wing) - 1``.
    """
    _check_section(section)
    grid = _check_grid(theta_wing)
    dz_limit = check_range("dz_limit", dz_limit, 0.0, float(grid[-1]) + 1e-12, unit="rad")
    geom = _Geometry.stack([section])
    masses = _Masses.stack([[section]])
    out = _solve(geom, masses, grid, dz_limit, keep_states=True)
    return PlanarResult(
        name=name,
        L=float(section.L),
        eps=float(eps),
        mu=float(mu),
        theta_wing=grid,
        states=out["states"][0],
        path=out["path"][0],
        z_overturn=out["z_overturn"][0, 0],
        z_right=out["z_right"][0, 0],
        z_req=out["z_req"][0, 0],
        dz=out["dz"][0, 0],
        theta_req=_optional(out["theta_req"][0, 0]),
        dz_min=float(out["dz_min"][0, 0]),
        dz_shell=float(out["dz_shell"][0, 0]),
        dz_limit=dz_limit,
        n_arc=int(n_arc if n_arc is not None else len(section.wing) - 1),
    )


def sweep_eps_mu(
    m: Morphology,
    eps_values: ArrayLike | None = None,
    mu_values: ArrayLike | None = None,
    n_arc: int = DEFAULT_N_ARC,
    step: float = DEFAULT_STEP,
    end: float = DEFAULT_END,
    dz_limit: float = DEFAULT_DZ_LIMIT,
    progress: bool = False,
) -> MorphologySweep:
    """theta_req, dz_min and dz_shell of ``m`` with eps and mu varied (the study's Fig. 9).

    Each cell is ``m.replace(eps=e, mu=u)`` (m_total fixed). mu only moves the CoM, so each
    shell shape's hulls are computed once and shared by every mu.

    Parameters
    ----------
    m : Morphology
        The morphology varied.
    eps_values : array, shape (n_eps,)
        Strictly increasing; default 0.02 to 0.30 by 0.01.
    mu_values : array, shape (n_mu,)
        Distinct values in [0, 1); default 0.05, 0.1, 0.2, 0.3, 0.4, 0.5.
    n_arc, step, end, dz_limit
        As for :func:`analyse`.
    progress : bool
        Show a progress bar over the shell shapes (on a terminal only).
    """
    eps = eps_grid(*SWEEP_EPS) if eps_values is None else _check_values("eps", eps_values)
    mus = np.asarray(SWEEP_MU) if mu_values is None else _check_values("mu", mu_values)
    if np.any(np.diff(eps) <= 0):
        raise InputError("eps values must be strictly increasing")
    if len(np.unique(mus)) != len(mus):
        raise InputError("mu values must be distinct")
    n_arc = check_positive_int("n_arc", n_arc, lo=3, hi=100_000)
    check_size(n_arc, step, end, n_cells=len(eps) * len(mus))
    grid = theta_wing_grid(step, end)
    dz_limit = check_range("dz_limit", dz_limit, 0.0, float(grid[-1]) + 1e-12, unit="rad")
    # Validate every cell before computing any (each replace checks eps and mu).
    cells = [[m.replace(eps=float(e), mu=float(u)) for u in mus] for e in eps]
    sections = []
    for row in cells:
        base = sagittal_section(row[0], n_arc)
        # The outline and the wing CoM do not depend on mu: only the masses change.
        sections.append(
            [base]
            + [
                dataclasses.replace(
                    base, m_body=c.m_body, m_wings=2.0 * c.m_wing, com_body=c.body_com[[0, 2]]
                )
                for c in row[1:]
            ]
        )
    out = _solve(
        _Geometry.stack([row[0] for row in sections]),
        _Masses.stack(sections),
        grid,
        dz_limit,
        keep_states=False,
        progress=progress,
    )
    theta_req, dz_min, dz_shell = out["theta_req"], out["dz_min"], out["dz_shell"]
    return MorphologySweep(
        name=m.name,
        L=m.L,
        eps=eps,
        mu=mus,
        theta_req=theta_req,
        dz_min=dz_min,
        dz_shell=dz_shell,
        dz_limit=dz_limit,
    )


def side_views(
    m: Morphology | SagittalSection, theta_wing: object, n_arc: int = DEFAULT_N_ARC
) -> list[SideView]:
    """Body, wing, hull and CoM at the wing angles ``theta_wing``, for plots.

    Parameters
    ----------
    m : Morphology or SagittalSection
        The robot, or its section as given.
    theta_wing : float or array_like
        Wing angles (rad), any shape (flattened), each in [0, pi].
    n_arc : int
        Arc samples of the section made from a morphology, in [3, 100000].
    """
    section = (
        _check_section(m)
        if isinstance(m, SagittalSection)
        else sagittal_section(m, check_positive_int("n_arc", n_arc, lo=3, hi=100_000))
    )
    angles = check_finite_array("theta_wing", theta_wing, unit="rad").ravel()
    for a in angles:
        check_range("theta_wing", a, 0.0, math.pi, unit="rad")
    geom = _Geometry.stack([section])
    x, z = geom.points(angles)
    idx, count = _hull_batch(x[0], z[0], np.full(len(angles), TOL_CROSS * geom.scale[0] ** 2))
    com = _Masses.stack([[section]]).com(geom, angles)[0, 0]
    views = []
    for k, a in enumerate(angles):
        pts = np.column_stack([x[0, k], z[0, k]])
        views.append(
            SideView(
                theta_wing=float(a),
                body=pts[:4].copy(),
                wing=pts[4:].copy(),
                hull=pts[idx[k, : count[k]]],
                com=com[k].copy(),
            )
        )
    return views


def com_height(points: object, com: object, theta_body: object) -> np.ndarray:
    """CoM height h(theta) of a rigid planar shape resting on flat ground (docs/planar.md).

    Parameters
    ----------
    points : array, shape (n, 2)
        Outline points in body (x, z) coordinates (m).
    com : array, shape (2,)
        CoM (m).
    theta_body : array, any shape
        Body pitch (rad).

    Returns
    -------
    ndarray, the shape of ``theta_body``
        :math:`\\max_i u(\\theta) \\cdot (c - p_i)` (m).
    """
    p = _check_points(points)
    c = check_finite_array("com", com, unit="m").reshape(-1)
    if c.shape != (2,):
        raise InputError("com must have 2 components (x, z) in m")
    th = check_finite_array("theta_body", theta_body, unit="rad")
    v = c - p
    u = sagittal_up(th)
    return (u @ v.T).max(axis=-1)


def shape_stable_states(points: object, com: object) -> tuple[np.ndarray, np.ndarray]:
    """Stable states of a rigid planar shape (docs/planar.md), by the same code as :func:`analyse`.

    Parameters
    ----------
    points : array, shape (n, 2)
        Outline points (m); their hull must have a positive area.
    com : array, shape (2,)
        CoM (m), inside the hull.

    Returns
    -------
    theta_body : ndarray, shape (n_states,)
        rad, ascending.
    com_height : ndarray, shape (n_states,)
        m.
    """
    p = _check_points(points)
    c = check_finite_array("com", com, unit="m").reshape(-1)
    if c.shape != (2,):
        raise InputError("com must have 2 components (x, z) in m")
    scale = float(np.ptp(p, axis=0).max())
    if scale <= 0.0:
        raise InputError("points must span a polygon of positive area")
    x, z = p[None, :, 0], p[None, :, 1]
    e = _hull_edges(x, z, *_hull_batch(x, z, np.array([TOL_CROSS * scale**2])))
    if int(e["valid"].sum()) < 3:
        raise InputError("points must span a polygon of positive area")
    ok = e["valid"][0]
    ax, az, bx, bz = e["ax"][0, ok], e["az"][0, ok], e["bx"][0, ok], e["bz"][0, ok]
    ex, ez, e2, nx, nz, theta = _edge_frame(ax, az, bx, bz)
    foot = ((c[0] - ax) * ex + (c[1] - az) * ez) / e2
    stable = (foot > TOL_FOOT) & (foot < 1.0 - TOL_FOOT)
    th = theta[stable]
    h = (nx * (ax - c[0]) + nz * (az - c[1]))[stable]
    order = np.argsort(th)
    return th[order], h[order]


# ---------------------------------------------------------------------------------------------
# Validation


def _optional(x: float) -> float | None:
    return None if math.isnan(x) else float(x)


def _check_grid(theta_wing: np.ndarray | None) -> np.ndarray:
    if theta_wing is None:
        return theta_wing_grid()
    grid = check_finite_array("theta_wing", theta_wing, unit="rad")
    if grid.ndim != 1:
        raise InputError("theta_wing must be a 1-D array of wing angles in rad")
    if grid[0] != 0.0:
        raise InputError(f"theta_wing must start at 0 rad, got {grid[0]:g}")
    if np.any(np.diff(grid) <= 0):
        raise InputError("theta_wing must increase strictly")
    if grid[-1] > math.pi:
        raise InputError(f"theta_wing must be in [0, pi] rad, got {grid[-1]:g}")
    return grid


def _check_section(section: SagittalSection) -> SagittalSection:
    for name, shape in (
        ("body", (4, 2)),
        ("wing", None),
        ("hinge", (2,)),
        ("com_body", (2,)),
        ("com_wing", (2,)),
    ):
        arr = check_finite_array(f"section.{name}", getattr(section, name), unit="m")
        if shape is not None and arr.shape != shape:
            raise InputError(f"section.{name} must have shape {shape}, got {arr.shape}")
        if shape is None and (arr.ndim != 2 or arr.shape[0] < 1 or arr.shape[1] != 2):
            raise InputError(f"section.wing must have shape (n, 2), got {arr.shape}")
    mb = check_range("section.m_body", section.m_body, 0.0, None, unit="kg")
    mw = check_range("section.m_wings", section.m_wings, 0.0, None, unit="kg")
    if mb + mw <= 0.0:
        raise InputError("section.m_body + section.m_wings must be > 0 kg")
    check_range("section.L", section.L, 0.0, None, lo_open=True, unit="m")
    return section


def _check_values(name: str, values: object) -> np.ndarray:
    arr = check_finite_array(name, values)
    if arr.ndim != 1:
        raise InputError(f"{name} values must be a 1-D list")
    return arr.astype(float)


def _check_points(points: object) -> np.ndarray:
    p = check_finite_array("points", points, unit="m")
    if p.ndim != 2 or p.shape[1] != 2 or p.shape[0] < 3:
        raise InputError("points must have shape (n, 2) with n >= 3, in m")
    return p


# ---------------------------------------------------------------------------------------------
# Batched core


@dataclass(frozen=True)
class _Geometry:
    """Outlines of G sections with the same point count, stacked."""

    body: np.ndarray  # (G, 4, 2) m
    wing: np.ndarray  # (G, n_w, 2) m
    hinge: np.ndarray  # (G, 2) m
    scale: np.ndarray  # (G,) m, the tolerances' length scale (L)

    @staticmethod
    def stack(sections: list[SagittalSection]) -> _Geometry:
        return _Geometry(
            body=np.stack([np.asarray(s.body, float) for s in sections]),
            wing=np.stack([np.asarray(s.wing, float) for s in sections]),
            hinge=np.stack([np.asarray(s.hinge, float) for s in sections]),
            scale=np.array([float(s.L) for s in sections]),
        )

    def take(self, rows: slice) -> _Geometry:
        """The geometries ``rows`` of the stack."""
        return _Geometry(
            body=self.body[rows],
            wing=self.wing[rows],
            hinge=self.hinge[rows],
            scale=self.scale[rows],
        )

    def points(self, theta: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """x and z of every point, body first, at each wing angle: shapes (G, T, 4 + n_w)."""
        c, s = np.cos(theta)[None, :, None], np.sin(theta)[None, :, None]
        hx, hz = self.hinge[:, 0, None, None], self.hinge[:, 1, None, None]
        rx = (self.wing[:, :, 0] - self.hinge[:, 0, None])[:, None, :]
        rz = (self.wing[:, :, 1] - self.hinge[:, 1, None])[:, None, :]
        G, T, n = len(self.hinge), len(theta), self.wing.shape[1]
        x, z = np.empty((G, T, 4 + n)), np.empty((G, T, 4 + n))
        x[:, :, :4], z[:, :, :4] = self.body[:, None, :, 0], self.body[:, None, :, 1]
        # In place, in the order of hx + rx c + rz s and hz - rx s + rz c.
        wx, wz, term = x[:, :, 4:], z[:, :, 4:], np.empty((G, T, n))
        np.multiply(rx, c, out=wx)
        np.add(hx, wx, out=wx)
        wx += np.multiply(rz, s, out=term)
        np.multiply(rx, s, out=wz)
        np.subtract(hz, wz, out=wz)
        wz += np.multiply(rz, c, out=term)
        return x, z


@dataclass(frozen=True)
class _Masses:
    """K mass distributions per geometry: body and wing CoMs (at theta_wing = 0) and masses."""

    com_body: np.ndarray  # (G, K, 2) m
    com_wing: np.ndarray  # (G, K, 2) m
    m_body: np.ndarray  # (G, K) kg
    m_wings: np.ndarray  # (G, K) kg

    @staticmethod
    def stack(sections: list[list[SagittalSection]]) -> _Masses:
        return _Masses(
            com_body=np.array([[np.asarray(s.com_body, float) for s in row] for row in sections]),
            com_wing=np.array([[np.asarray(s.com_wing, float) for s in row] for row in sections]),
            m_body=np.array([[float(s.m_body) for s in row] for row in sections]),
            m_wings=np.array([[float(s.m_wings) for s in row] for row in sections]),
        )

    def take(self, rows: slice) -> _Masses:
        """The mass distributions of the geometries ``rows``."""
        return _Masses(
            com_body=self.com_body[rows],
            com_wing=self.com_wing[rows],
            m_body=self.m_body[rows],
            m_wings=self.m_wings[rows],
        )

    def com(self, geom: _Geometry, theta: np.ndarray) -> np.ndarray:
        """Whole-robot CoM at each wing angle, shape (G, K, T, 2)."""
        c, s = np.cos(theta)[None, None, :], np.sin(theta)[None, None, :]
        hx, hz = geom.hinge[:, None, None, 0], geom.hinge[:, None, None, 1]
        rx = (self.com_wing[..., 0] - geom.hinge[:, None, 0])[..., None]
        rz = (self.com_wing[..., 1] - geom.hinge[:, None, 1])[..., None]
        wx = hx + rx * c + rz * s
        wz = hz - rx * s + rz * c
        mb, mw = self.m_body[..., None], self.m_wings[..., None]
        m = mb + mw
        cx = (mb * self.com_body[..., 0, None] + mw * wx) / m
        cz = (mb * self.com_body[..., 1, None] + mw * wz) / m
        return np.stack([cx, cz], axis=-1)


def _hull_batch(x: np.ndarray, z: np.ndarray, tol: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Convex hulls of B point sets at once (Andrew's monotone chain, vectorised over B).

    Parameters
    ----------
    x, z : ndarray, shape (B, N)
    tol : ndarray, shape (B,)
        A point whose cross product with the two below it on the chain is <= tol is dropped
        (collinear or coincident points).

    Returns
    -------
    idx : ndarray of int, shape (B, H_max)
        Point indices of each hull, counter-clockwise; entries past ``count`` are 0.
    count : ndarray of int, shape (B,)
    """
    N = x.shape[1]
    # A sheared lexicographic order: the chain is affine-invariant (the shear has det 1), and
    # the key has ties only for coincident points, which the chain drops either way.
    order = np.argsort(x + _SHEAR * z, axis=1, kind="stable")
    seq = np.concatenate([order, order[:, -2::-1]], axis=1)  # lower chain, then upper chain
    return _stack_scan(x, z, seq, tol, reset=N)


def _hull_wing_body(
    geom: _Geometry, theta: np.ndarray, x: np.ndarray, z: np.ndarray
) -> tuple[np.ndarray, np.ndarray] | None:
    """Hulls of body plus wing at every wing angle by Graham's scan, shapes as :func:`_hull_batch`.

    The wing outline is a strictly convex polygon, so its vertices are already in angular
    order around its centroid O, and rotating the wing about the hinge only shifts those
    angles by -theta_wing. Only the four body corners need sorting in, and the scan then pops
    almost nothing. It starts from the point furthest from the hinge, which is the same wing
    vertex at every wing angle and always on the hull. ``x``, ``z`` (G * T, 4 + n_w) are the
    points (:meth:`_Geometry.points`). Returns None (use :func:`_hull_batch`) unless every
    wing outline is strictly convex with a unique furthest vertex beyond every body corner.
    """
    G, T, m = len(geom.hinge), len(theta), geom.wing.shape[1]
    w = geom.wing
    area = 0.5 * np.sum(
        w[:, :, 0] * np.roll(w[:, :, 1], -1, 1) - np.roll(w[:, :, 0], -1, 1) * w[:, :, 1], axis=1
    )
    if not (np.all(area > 0) or np.all(area < 0)):
        return None
    ccw = np.arange(m) if area[0] > 0 else np.arange(m)[::-1]
    wc = w[:, ccw]  # (G, m, 2) counter-clockwise
    prv, nxt = np.roll(wc, 1, axis=1), np.roll(wc, -1, axis=1)
    turn = (wc[..., 0] - prv[..., 0]) * (nxt[..., 1] - prv[..., 1]) - (wc[..., 1] - prv[..., 1]) * (
        nxt[..., 0] - prv[..., 0]
    )
    if np.any(turn <= (TOL_CROSS * geom.scale**2)[:, None]):
        return None
    far_w = np.hypot(*(wc - geom.hinge[:, None, :]).transpose(2, 0, 1))  # (G, m)
    far_b = np.hypot(*(geom.body - geom.hinge[:, None, :]).transpose(2, 0, 1)).max(axis=1)
    j0 = far_w.argmax(axis=1)
    top2 = np.sort(far_w, axis=1)[:, -2:]
    if np.any(top2[:, 1] <= np.maximum(top2[:, 0], far_b) * (1.0 + 1e-9)):
        return None
    order = ccw[(j0[:, None] + np.arange(m)) % m]  # (G, m): counter-clockwise from the start
    wc = np.take_along_axis(w, order[..., None], axis=1)
    o0 = wc.mean(axis=1)  # (G, 2), strictly inside a strictly convex polygon
    ang = np.arctan2(wc[..., 1] - o0[:, None, 1], wc[..., 0] - o0[:, None, 0])
    rel = np.mod(ang - ang[:, :1], _TWO_PI)
    if np.any(np.diff(rel, axis=1) <= 0):
        return None
    c, s = np.cos(theta)[None, :], np.sin(theta)[None, :]
    hx, hz = geom.hinge[:, 0, None], geom.hinge[:, 1, None]
    rx, rz = o0[:, 0, None] - hx, o0[:, 1, None] - hz
    ox, oz = hx + rx * c + rz * s, hz - rx * s + rz * c  # (G, T): O at each wing angle
    ang0 = ang[:, :1] - theta[None, :]  # angle of the start vertex about O, (G, T)
    ac = np.mod(
        np.arctan2(
            geom.body[:, None, :, 1] - oz[..., None], geom.body[:, None, :, 0] - ox[..., None]
        )
        - ang0[..., None],
        _TWO_PI,
    )  # (G, T, 4)
    rank = np.stack([np.searchsorted(rel[g], ac[g], side="right") for g in range(G)])
    B, L = G * T, m + 4
    ac, rank = ac.reshape(B, 4), rank.reshape(B, 4)
    corner_order = np.argsort(ac, axis=1, kind="stable")
    corner_pos = np.take_along_axis(rank, corner_order, 1) + np.arange(4)
    hist = np.bincount(
        (np.arange(B)[:, None] * (m + 1) + rank).ravel(), minlength=B * (m + 1)
    ).reshape(B, m + 1)
    wing_pos = np.arange(m) + np.cumsum(hist, axis=1)[:, :m]
    rows = np.arange(B)[:, None]
    seq = np.empty((B, L + 1), dtype=np.intp)
    seq[rows, wing_pos] = np.repeat(4 + order, T, axis=0)
    seq[rows, corner_pos] = corner_order
    seq[:, L] = seq[:, 0]  # close the loop on the start
    return _stack_scan(x, z, seq, TOL_CROSS * np.repeat(geom.scale, T) ** 2)


def _stack_scan(
    x: np.ndarray, z: np.ndarray, seq: np.ndarray, tol: np.ndarray, reset: int | None = None
) -> tuple[np.ndarray, np.ndarray]:
    """The stack scan shared by the monotone chain and Graham's scan, vectorised over rows.

    Pushes the points ``seq[:, k]`` (indices into x, z; shape (B, K)) in turn, first popping
    every top point that does not make a strict left turn (cross product <= tol). From column
    ``reset`` on, the stack below is kept (the monotone chain's upper pass). The last point
    pushed repeats the first, so the hull has ``top - 1`` vertices.
    """
    B, K = seq.shape
    ids = np.ascontiguousarray(seq.T)  # (K, B)
    flat_ids = ids + (np.arange(B) * x.shape[1])[None, :]  # into x.ravel(), level-major
    xs, zs = x.ravel()[flat_ids], z.ravel()[flat_ids]
    scan = _Scan(x, z, tol, K)
    rows = np.arange(B)
    # The two top entries of every stack, kept apart so that the common no-pop case needs no
    # gather (o below a); buffers are reused because temporaries dominate at this size.
    ox, oz, ax, az = np.zeros(B), np.zeros(B), np.zeros(B), np.zeros(B)
    b1, b2, b3 = np.empty(B), np.empty(B), np.empty(B)
    ok = np.empty(B, dtype=bool)
    top, floor = scan.top, scan.floor
    for k in range(K):
        if k == reset:
            floor = scan.floor = top + 1
        px, pz = xs[k], zs[k]
        np.subtract(ax, ox, out=b1)
        np.subtract(pz, oz, out=b2)
        b1 *= b2
        np.subtract(az, oz, out=b2)
        np.subtract(px, ox, out=b3)
        b2 *= b3
        b1 -= b2
        np.less_equal(b1, tol, out=ok)
        if k < 2 or reset is not None:  # without a reset every stack holds 2 from k = 2 on
            ok &= top >= floor
        cand = np.flatnonzero(ok)
        if cand.size:
            scan.pop(cand, px, pz, (ox, oz, ax, az))
        scan.stack[top * B + rows] = ids[k]
        # The pushed point becomes the top: its column of xs, zs is not read again, so the
        # pops of later columns may overwrite it.
        ox, ax = ax, px
        oz, az = az, pz
        top += 1
    count = top - 1
    h_max = int(count.max())
    idx = scan.stack.reshape(K, B)[:h_max].T.copy()
    idx[np.arange(h_max)[None, :] >= count[:, None]] = 0
    return idx, count


class _Scan:
    """The stacks of :func:`_stack_scan`, one per row, and the pops of its cascades.

    ``stack`` is level-major (entry (level, row) at ``level * B + row``), ``top`` (B,) the
    height of each stack and ``floor`` (B,) the lowest height a pop may leave.
    """

    def __init__(self, x: np.ndarray, z: np.ndarray, tol: np.ndarray, levels: int):
        B = len(x)
        self.x, self.z, self.tol = x, z, tol
        self.xf, self.zf = x.ravel(), z.ravel()
        self.stack = np.zeros(levels * B, dtype=np.intp)
        self.top = np.zeros(B, dtype=np.intp)
        self.floor = np.full(B, 2, dtype=np.intp)

    def pop(
        self,
        cand: np.ndarray,
        px: np.ndarray,
        pz: np.ndarray,
        tops: tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray],
    ) -> None:
        """Pop the stacks ``cand`` until the point (px, pz) (B,) makes a strict left turn.

        ``tops`` are the buffers (ox, oz, ax, az) (B,) of the two top entries (o below a),
        updated in place.
        """
        x, z, tol, stack, top, floor = self.x, self.z, self.tol, self.stack, self.top, self.floor
        ox, oz, ax, az = tops
        B = len(top)
        for _ in range(_POP_SINGLE):  # most cascades are short: pop level by level
            if not cand.size:
                return
            top[cand] -= 1
            ax[cand], az[cand] = ox[cand], oz[cand]
            below = stack[np.maximum(top[cand] - 2, 0) * B + cand]
            ox[cand], oz[cand] = x[cand, below], z[cand, below]
            cand = cand[top[cand] >= floor[cand]]
            if not cand.size:
                return
            cr = (ax[cand] - ox[cand]) * (pz[cand] - oz[cand]) - (az[cand] - oz[cand]) * (
                px[cand] - ox[cand]
            )
            cand = cand[cr <= tol[cand]]
        if cand.size:
            self.pop_deep(cand, px, pz, tops)

    def pop_deep(
        self,
        deep: np.ndarray,
        px: np.ndarray,
        pz: np.ndarray,
        tops: tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray],
    ) -> None:
        """A long cascade (a nearly straight outline can pop the whole stack) of the stacks
        ``deep``: test _POP_BLOCK levels at once; the stack below the top does not change
        meanwhile. Arguments as :meth:`pop`."""
        xf, zf, tol, stack, top, floor = (
            self.xf,
            self.zf,
            self.tol,
            self.stack,
            self.top,
            self.floor,
        )
        ox, oz, ax, az = tops
        B, N = self.x.shape
        top[deep] -= 1
        cand = deep[top[deep] >= floor[deep]]
        width = _POP_BLOCK
        while cand.size:
            level = top[cand, None] - np.arange(width)  # (n, width): the top if popping
            cells = cand[:, None]
            ia = np.take(stack, np.maximum(level - 1, 0) * B + cells) + cells * N
            io = np.take(stack, np.maximum(level - 2, 0) * B + cells) + cells * N
            a_x, a_z = np.take(xf, ia), np.take(zf, ia)
            o_x, o_z = np.take(xf, io), np.take(zf, io)
            cr = (a_x - o_x) * (pz[cells] - o_z) - (a_z - o_z) * (px[cells] - o_x)
            pops = (cr <= tol[cells]) & (level >= floor[cells])
            full = pops.all(axis=1)
            top[cand] -= np.where(full, width, pops.argmin(axis=1))
            cand = cand[full]
            width = min(2 * width, _POP_BLOCK_MAX)
        a = stack[(top[deep] - 1) * B + deep] + deep * N
        o = stack[np.maximum(top[deep] - 2, 0) * B + deep] + deep * N
        ax[deep], az[deep], ox[deep], oz[deep] = xf[a], zf[a], xf[o], zf[o]


def _hull_edges(
    x: np.ndarray, z: np.ndarray, idx: np.ndarray, count: np.ndarray
) -> dict[str, np.ndarray]:
    """Every hull edge of B point sets, padded: arrays of shape (B, H_max).

    Keys: ``valid``; ``ia``, ``ib`` (point indices of the start and end, counter-clockwise);
    ``ax``, ``az``, ``bx``, ``bz`` (their coordinates, m); ``ex``, ``ez``, ``e2`` (edge vector
    and squared length, 1 where not valid); ``count`` (B,).
    """
    B, H = idx.shape
    valid = np.arange(H)[None, :] < count[:, None]
    flat_idx = idx + (np.arange(B) * x.shape[1])[:, None]  # into x.ravel()
    ax, az = x.ravel()[flat_idx], z.ravel()[flat_idx]
    ib, bx, bz = (_following(a, count) for a in (idx, ax, az))
    ex, ez = bx - ax, bz - az
    e2 = ex * ex
    e2 += ez * ez
    e2[~valid] = 1.0
    return {
        "valid": valid,
        "ia": idx,
        "ib": ib,
        "ax": ax,
        "az": az,
        "bx": bx,
        "bz": bz,
        "ex": ex,
        "ez": ez,
        "e2": e2,
        "count": count,
    }


def _following(a: np.ndarray, count: np.ndarray) -> np.ndarray:
    """Each row of ``a`` (B, H) moved one column left, cyclically over its ``count`` entries."""
    out = np.empty_like(a)
    out[:, :-1] = a[:, 1:]
    out[:, -1] = a[:, -1]  # padding stays finite (a garbage value could be NaN)
    out[np.arange(len(a)), count - 1] = a[:, 0]
    return out


def _edge_frame(
    ax: np.ndarray, az: np.ndarray, bx: np.ndarray, bz: np.ndarray
) -> tuple[np.ndarray, ...]:
    """Edge vector, squared length, outward unit normal and resting theta_body (u = -n)."""
    ex, ez = bx - ax, bz - az
    e2 = ex * ex + ez * ez
    e2 = np.where(e2 > 0.0, e2, 1.0)
    el = np.sqrt(e2)
    # u = -n is along (-ez, ex); its theta_body is atan2(ex, ez) (the double negation is exact).
    return ex, ez, e2, ez / el, -ex / el, theta_body_from_sagittal_up(-ez, ex)


def _com_segment(com: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """A segment (ends a, b) within ``delta`` of all K CoMs of each row: com (B, K, 2).

    The ends are the CoMs furthest apart along the line through the first and last one, so
    that CoMs on a line (mu varied) give delta = 0 up to rounding.
    """
    d = com[:, -1] - com[:, 0]
    proj = ((com - com[:, :1]) * d[:, None]).sum(-1)
    rows = np.arange(len(com))
    a, b = com[rows, proj.argmin(1)], com[rows, proj.argmax(1)]
    ab = b - a
    ab2 = np.maximum((ab**2).sum(-1), 1e-300)
    lam = np.clip(((com - a[:, None]) * ab[:, None]).sum(-1) / ab2[:, None], 0.0, 1.0)
    off = com - (a[:, None] + lam[..., None] * ab[:, None])
    return a, b, np.sqrt((off**2).sum(-1).max(axis=1))


def _prepare(geom: _Geometry, masses: _Masses, theta: np.ndarray) -> dict[str, np.ndarray]:
    """Hulls of G geometries at T wing angles, reduced to what the K CoMs can use.

    An edge is kept if the foot of some CoM near the segment through the K CoMs can lie
    inside it (a stable state), and the vertex after an edge if it can be a local maximum of
    h; both tests are loose, the exact ones follow per CoM. Kept edges and vertices are flat
    arrays with their row (g * T + t): ``e_*`` for edges, ``p_*`` for vertices (with the edges
    before and after them); ``z_min`` (G, T) is the lowest point and ``com`` (G, K, T, 2).
    """
    G, T = len(geom.hinge), len(theta)
    x3, z3 = geom.points(theta)
    N = x3.shape[2]
    B = G * T
    x, z = x3.reshape(B, N), z3.reshape(B, N)
    scale = np.repeat(geom.scale, T)
    hull = _hull_wing_body(geom, theta, x, z)
    if hull is None:
        hull = _hull_batch(x, z, TOL_CROSS * scale**2)
    e = _hull_edges(x, z, *hull)
    com = masses.com(geom, theta)  # (G, K, T, 2)
    ca, cb, delta = _com_segment(com.transpose(0, 2, 1, 3).reshape(B, -1, 2))
    s_a, s_b = _foot(ca, e), _foot(cb, e)
    slack = (delta + 1e-9 * scale)[:, None] / np.sqrt(e["e2"])
    s_lo = np.minimum(s_a, s_b)
    s_lo -= slack
    s_hi = np.maximum(s_a, s_b, out=s_a)
    s_hi += slack
    valid = e["valid"]

    # Kept edges, flat.
    H = valid.shape[1]
    flat = np.flatnonzero(valid & (s_hi > TOL_FOOT) & (s_lo < 1.0 - TOL_FOOT))
    rows = flat // H
    ax, az, bx, bz, ia, ib = (e[key].ravel()[flat] for key in ("ax", "az", "bx", "bz", "ia", "ib"))
    ex, ez, e2, nx, nz, th = _edge_frame(ax, az, bx, bz)
    contact, upright = _edge_contacts(
        x, z, rows, (ax, az), (nx, nz), wing_end=(ia >= 4) | (ib >= 4), tol=TOL_LINE * scale[rows]
    )
    out = {
        "e_row": rows,
        "e_ax": ax,
        "e_az": az,
        "e_ex": ex,
        "e_ez": ez,
        "e_e2": e2,
        "e_nx": nx,
        "e_nz": nz,
        "e_theta": th,
        "e_contact": contact,
        "e_upright": upright,
    }

    # Kept vertices (the end of edge k), flat, with edges k and k + 1.
    flat = np.flatnonzero(valid & (s_lo < 1.0 + 1e-9) & (_following(s_hi, e["count"]) > -1e-9))
    rows, cols = flat // H, flat % H
    following = rows * H + np.where(cols + 1 < e["count"][rows], cols + 1, 0)
    out["p_row"] = rows
    for key in ("ax", "az", "ex", "ez", "e2"):
        out[f"p_{key}"] = e[key].ravel()[flat]
    out["p_x"], out["p_z"] = e["bx"].ravel()[flat], e["bz"].ravel()[flat]
    for key in ("ex", "ez", "e2"):
        out[f"p_q{key}"] = e[key].ravel()[following]
    out["z_min"], out["com"] = z.min(axis=1).reshape(G, T), com
    return out


def _edge_contacts(
    x: np.ndarray,
    z: np.ndarray,
    rows: np.ndarray,
    start: tuple[np.ndarray, np.ndarray],
    normal: tuple[np.ndarray, np.ndarray],
    wing_end: np.ndarray,
    tol: np.ndarray,
) -> tuple[np.ndarray, np.ndarray]:
    """Contact class and uprightness of hull edges, from the outlines on their resting lines.

    ``x``, ``z`` (B, 4 + n_w) are the points (body corners first); each edge (n,) lies in row
    ``rows``, starts at ``start`` (ax, az) with outward unit normal ``normal`` (nx, nz), and
    ``wing_end`` says whether an end is a wing point. A point within ``tol`` (n,) of the line
    touches the ground. Returns the index into :data:`CONTACTS` and whether both ventral body
    corners touch (upright), shapes (n,).
    """
    ax, az = start
    nx, nz = normal
    on_body = [np.abs(nx * (x[rows, c] - ax) + nz * (z[rows, c] - az)) <= tol for c in range(4)]
    body_on = on_body[0] | on_body[1] | on_body[2] | on_body[3]
    wing_on = wing_end
    # An edge between two body corners touches the wing if a wing point reaches its line; on
    # an axis-aligned side that is the wing's extreme coordinate.
    bb = ~wing_on
    for along, other, a_along, coord in ((nx, nz, ax, x[:, 4:]), (nz, nx, az, z[:, 4:])):
        for sign, extreme in ((1.0, coord.max(axis=1)), (-1.0, coord.min(axis=1))):
            side = bb & (along == sign) & (other == 0.0)
            wing_on |= side & (np.abs(extreme[rows] - a_along) <= tol)
            bb &= ~side
    for i in np.flatnonzero(bb):  # any other body-body edge: test every wing point
        r = rows[i]
        d = nx[i] * (x[r, 4:] - ax[i]) + nz[i] * (z[r, 4:] - az[i])
        wing_on[i] = bool((np.abs(d) <= tol[i]).any())
    contact = np.where(body_on & wing_on, 2, np.where(body_on, 1, 0))
    return contact, on_body[0] & on_body[1]


def _foot(c: np.ndarray, e: dict[str, np.ndarray]) -> np.ndarray:
    """Parameter of the foot of point ``c[b]`` (B, 2) on every hull edge of row b, (B, H)."""
    s = c[:, 0, None] - e["ax"]
    s *= e["ex"]
    t = c[:, 1, None] - e["az"]
    t *= e["ez"]
    s += t
    s /= e["e2"]
    return s


def _concat(parts: list[dict[str, np.ndarray]], T: int, chunk: int) -> dict[str, np.ndarray]:
    """Join prepared chunks: flat arrays end to end (rows offset), the rest along geometry."""
    out = {}
    for key in parts[0]:
        arrs = [p[key] for p in parts]
        if key.endswith("_row"):
            arrs = [a + i * chunk * T for i, a in enumerate(arrs)]
        out[key] = np.concatenate(arrs, axis=0)
    return out


def _pack(
    rows: np.ndarray, mask: np.ndarray, B: int, values: dict[str, np.ndarray]
) -> tuple[np.ndarray, dict[str, np.ndarray]]:
    """Pack flat entries (sorted by row) that ``mask`` (n, K) keeps into (K, B, S) arrays.

    Empty slots repeat the row's first entry, so that minima and maxima over a row need no
    mask; returns the validity (K, B, S) and the packed values.
    """
    K = mask.shape[1]
    counts = np.stack([np.bincount(rows[mask[:, k]], minlength=B) for k in range(K)])
    S = max(int(counts.max()), 1)
    ok = np.zeros((K, B, S), dtype=bool)
    packed = {key: np.zeros((K, B, S), dtype=v.dtype) for key, v in values.items()}
    # Every value with a 0 appended (index n), the source of the slots of empty rows.
    padded = {
        key: np.concatenate([v, np.zeros((1,) + v.shape[1:], dtype=v.dtype)])
        for key, v in values.items()
    }
    for k in range(K):
        sel = np.flatnonzero(mask[:, k])
        r = rows[sel]
        starts = np.concatenate([[0], np.cumsum(counts[k])[:-1]])
        slot = np.arange(sel.size) - starts[r]
        ok[k, r, slot] = True
        # Source entry of every slot: the row's first kept entry unless filled, and for a
        # row without any the appended 0 (index n).
        first = np.full(B, len(rows))
        first[r[::-1]] = sel[::-1]
        src = np.repeat(first, S).reshape(B, S)
        src[r, slot] = sel
        for key, v in padded.items():
            packed[key][k] = (v[:, k] if v.ndim == 2 else v)[src]
    return ok, packed


class _Solution(TypedDict):
    """What :func:`_solve` returns: curves (G, K, T), scalars (G, K), states and paths."""

    z_overturn: np.ndarray
    z_right: np.ndarray
    z_req: np.ndarray
    dz: np.ndarray
    theta_req: np.ndarray
    dz_min: np.ndarray
    dz_shell: np.ndarray
    states: NotRequired[list[StableStates]]
    path: NotRequired[list[QuasiStaticPath]]


def _solve(
    geom: _Geometry,
    masses: _Masses,
    theta: np.ndarray,
    dz_limit: float,
    keep_states: bool,
    progress: bool = False,
    chunk: int = _GEOMETRY_CHUNK,
) -> _Solution:
    """Stable states, paths, curves and scalars of G geometries x K mass distributions.

    Returns arrays of shape (G, K, T) for the curves, (G, K) for the scalars and, with
    ``keep_states``, lists (over G * K, geometry-major) of :class:`StableStates` and
    :class:`QuasiStaticPath`.
    """
    G, K, T = len(geom.hinge), masses.m_body.shape[1], len(theta)
    p = _prepare_chunks(geom, masses, theta, progress, chunk)
    com = p["com"]  # (G, K, T, 2)
    com_rows = com.transpose(0, 2, 1, 3).reshape(G * T, K, 2)  # by row g * T + t
    ok_s, packed_s = _stable_states(p, com_rows)
    peaks = _local_maxima(p, com_rows)
    slot = _path_slots(packed_s["theta"], peaks.packed_theta, G)
    p_theta, p_height = packed_s["theta"].ravel()[slot], packed_s["height"].ravel()[slot]
    p_contact, p_up = packed_s["contact"].ravel()[slot], packed_s["upright"].ravel()[slot]
    righted = np.maximum.accumulate(p_up, axis=-1)
    z_right = com[..., 1] - p["z_min"][:, None, :]
    z_req = np.maximum(np.maximum(p_height, z_right), _peak_above(peaks, p_theta))
    z_over = np.where(righted, np.nan, p_height)
    dz = np.where(righted, 0.0, z_req - p_height)
    z_req = np.where(righted, np.nan, z_req)

    first = np.argmax(righted, axis=-1)
    theta_req = np.where(righted.any(axis=-1), theta[first], np.nan)
    limited = theta <= dz_limit + TOL_ANGLE
    out: _Solution = {
        "z_overturn": z_over,
        "z_right": z_right,
        "z_req": z_req,
        "dz": dz,
        "theta_req": theta_req,
        "dz_min": dz[..., limited].min(axis=-1),
        "dz_shell": dz[..., 0],
    }
    if keep_states:
        out["states"] = _state_records(ok_s, packed_s, G)
        out["path"] = [
            QuasiStaticPath(
                theta_body=p_theta[gi, k],
                com_height=p_height[gi, k],
                contact=p_contact[gi, k].astype(int),
                upright=p_up[gi, k].astype(bool),
            )
            for gi in range(G)
            for k in range(K)
        ]
    return out


def _prepare_chunks(
    geom: _Geometry, masses: _Masses, theta: np.ndarray, progress: bool, chunk: int
) -> dict[str, np.ndarray]:
    """:func:`_prepare` over the geometries in chunks of ``chunk`` (bounds memory), joined."""
    from selfright.progress import track

    starts = range(0, len(geom.hinge), chunk)
    parts = [
        _prepare(geom.take(slice(i, i + chunk)), masses.take(slice(i, i + chunk)), theta)
        for i in track(starts, description="planar analysis", enabled=progress)
    ]
    return _concat(parts, len(theta), chunk)


def _by_config(a: np.ndarray, G: int) -> np.ndarray:
    """Packed (K, B, S) arrays, B = G * T, as (G, K, T, S)."""
    K, B = a.shape[:2]
    return a.reshape(K, G, B // G, -1).transpose(1, 0, 2, 3)


def _stable_states(
    p: dict[str, np.ndarray], com_rows: np.ndarray
) -> tuple[np.ndarray, dict[str, np.ndarray]]:
    """The exact stable states of every CoM on the kept edges, packed per row and CoM.

    ``com_rows`` (B, K, 2) are the CoMs by row (g * T + t). Returns the validity (K, B, S) and
    the packed ``theta`` (rad), ``height`` (m), ``contact`` and ``upright`` of each state.
    """
    B = len(com_rows)
    rows = p["e_row"]
    cx, cz = com_rows[rows, :, 0], com_rows[rows, :, 1]  # (n_kept, K)
    ax, az = p["e_ax"][:, None], p["e_az"][:, None]
    s = ((cx - ax) * p["e_ex"][:, None] + (cz - az) * p["e_ez"][:, None]) / p["e_e2"][:, None]
    stable = (s > TOL_FOOT) & (s < 1.0 - TOL_FOOT)
    height = p["e_nx"][:, None] * (ax - cx) + p["e_nz"][:, None] * (az - cz)
    ok_s, packed_s = _pack(
        rows,
        stable,
        B,
        {
            "theta": p["e_theta"],
            "height": height,
            "contact": p["e_contact"],
            "upright": p["e_upright"],
        },
    )
    if not ok_s.any(axis=-1).all():
        raise InputError("the shape has a wing angle without any stable state (degenerate)")
    return ok_s, packed_s


@dataclass(frozen=True)
class _Peaks:
    """The local maxima of h of every CoM among the kept vertices (:func:`_local_maxima`)."""

    rows: np.ndarray  # (n_vertices,) row (g * T + t) of each kept vertex
    flat: np.ndarray  # (n_peaks,) flat indices into (n_vertices, K) of the local maxima
    vx: np.ndarray  # (n_peaks,) m, v = c - p at each local maximum
    vz: np.ndarray  # (n_peaks,) m
    theta: np.ndarray  # (n_peaks,) rad, balance angle of each local maximum
    packed_theta: np.ndarray  # (K, B, S_p) rad, the balance angles packed per row
    shape: tuple[int, int]  # (n_vertices, K)


def _local_maxima(p: dict[str, np.ndarray], com_rows: np.ndarray) -> _Peaks:
    """Local maxima of h, exactly, per CoM: ``com_rows`` (B, K, 2) as in :func:`_stable_states`.

    The vertex after edge k is one when the CoM's foot on edge k lies before its end and the
    foot on edge k + 1 after its start.
    """
    rows = p["p_row"]
    cx, cz = com_rows[rows, :, 0], com_rows[rows, :, 1]  # (n_vertices, K)
    s_in = (
        (cx - p["p_ax"][:, None]) * p["p_ex"][:, None]
        + (cz - p["p_az"][:, None]) * p["p_ez"][:, None]
    ) / p["p_e2"][:, None]
    vx, vz = cx - p["p_x"][:, None], cz - p["p_z"][:, None]
    s_out = (vx * p["p_qex"][:, None] + vz * p["p_qez"][:, None]) / p["p_qe2"][:, None]
    is_peak = (s_in < 1.0) & (s_out > 0.0)
    # Balance angles and radii only where the vertex is a local maximum (few of them).
    pk = np.flatnonzero(is_peak)  # into the (n_vertices, K) arrays, flat
    pk_vx, pk_vz = vx.ravel()[pk], vz.ravel()[pk]
    pk_theta = np.zeros(vx.shape)
    # The balance angle: theta_body with the world-up direction along v = c - p.
    pk_theta.ravel()[pk] = pk_theta_sel = theta_body_from_sagittal_up(pk_vx, pk_vz)
    _, packed = _pack(rows, is_peak, len(com_rows), {"theta": pk_theta})
    return _Peaks(
        rows=rows,
        flat=pk,
        vx=pk_vx,
        vz=pk_vz,
        theta=pk_theta_sel,
        packed_theta=packed["theta"],
        shape=(vx.shape[0], vx.shape[1]),
    )


def _path_slots(th_s: np.ndarray, th_p: np.ndarray, G: int) -> np.ndarray:
    """The quasi-static path: the flat index into the packed states of each tracked state.

    ``th_s`` (K, B, S_s) and ``th_p`` (K, B, S_p) are the packed balance angles of the stable
    states and of the local maxima (rad), B = G * T. Returns shape (G, K, T).

    All configurations at once, wing angle after wing angle. Descending h from the previous
    orientation ends in the stable state of the basin that contains it: the one reached, going
    up or down, before the nearest local maximum on that side (docs/planar.md). Wing angle
    first, configurations k-major (k * G + g), so that each step reads contiguous memory.
    """
    K, B, S_s = th_s.shape
    T = B // G
    th_s_t = np.ascontiguousarray(th_s.reshape(K * G, T, S_s).transpose(1, 0, 2))
    th_p_t = np.ascontiguousarray(th_p.reshape(K * G, T, th_p.shape[-1]).transpose(1, 0, 2))
    configs = np.arange(K * G)
    choice = np.empty((T, K * G), dtype=np.intp)
    prev = np.full(K * G, -math.pi / 2.0)
    for t in range(T):
        q = prev[:, None]
        ths = th_s_t[t]
        up = np.mod(ths - q, _TWO_PI)
        up[up > _TWO_PI - TOL_ANGLE] = 0.0
        down = np.where(up > 0.0, _TWO_PI - up, 0.0)
        pu = np.mod(th_p_t[t] - q, _TWO_PI)
        peak_up, peak_down = pu.min(-1, keepdims=True), _TWO_PI - pu.max(-1, keepdims=True)
        # The basin's state first, then every other state by angular distance (a fall back
        # for degenerate shapes only); padded slots repeat a row's first state.
        in_basin = (up < peak_up) | (down < peak_down)
        dist = np.minimum(up, down) + np.where(in_basin, 0.0, 10.0)
        j = np.argmin(dist, axis=-1)
        choice[t] = j
        prev = ths[configs, j]
    return (
        np.arange(K * B).reshape(K, G, T) * S_s + choice.reshape(T, K, G).transpose(1, 2, 0)
    ).transpose(1, 0, 2)


def _peak_above(peaks: _Peaks, p_theta: np.ndarray) -> np.ndarray:
    """The highest local maximum of h met rolling nose-down from the path to upright (m).

    ``p_theta`` (G, K, T) is the path's theta_body (rad). Only local maxima of h can exceed
    the end values of z_req, so z_req = max(h(a), h(pi/2), this); -inf where there is none.
    """
    G, K, T = p_theta.shape
    B = G * T
    span = np.mod(math.pi / 2.0 - p_theta, _TWO_PI)
    span[span > _TWO_PI - TOL_ANGLE] = 0.0
    rows, pk = peaks.rows, peaks.flat
    at = rows[pk // K] * K + pk % K  # the entries of pk in (G, T, K) arrays, flat
    inside = (
        np.mod(peaks.theta - p_theta.transpose(0, 2, 1).reshape(B * K)[at], _TWO_PI)
        <= span.transpose(0, 2, 1).reshape(B * K)[at]
    )
    value = np.full(peaks.shape, -np.inf)
    value.ravel()[pk[inside]] = np.hypot(peaks.vx[inside], peaks.vz[inside])
    peak: np.ndarray = np.full((B, K), -np.inf)
    if rows.size:
        starts = np.flatnonzero(np.r_[True, rows[1:] != rows[:-1]])
        peak[rows[starts]] = np.maximum.reduceat(value, starts, axis=0)
    return peak.reshape(G, T, K).transpose(0, 2, 1)


def _state_records(ok_s: np.ndarray, packed_s: dict[str, np.ndarray], G: int) -> list[StableStates]:
    """The packed stable states (K, B, S) of :func:`_stable_states` as one
    :class:`StableStates` per configuration (G * K, geometry-major)."""
    ok = _by_config(ok_s, G)
    th_s, h_s = _by_config(packed_s["theta"], G), _by_config(packed_s["height"], G)
    ct_s, up_s = _by_config(packed_s["contact"], G), _by_config(packed_s["upright"], G)
    states = []
    for gi in range(G):
        for k in range(ok.shape[1]):
            sel = ok[gi, k]
            wing_index = np.nonzero(sel)[0]
            th = th_s[gi, k][sel]
            order = np.lexsort((th, wing_index))
            states.append(
                StableStates(
                    wing_index=wing_index[order],
                    theta_body=th[order],
                    com_height=h_s[gi, k][sel][order],
                    contact=ct_s[gi, k][sel][order].astype(int),
                    upright=up_s[gi, k][sel][order].astype(bool),
                )
            )
    return states
