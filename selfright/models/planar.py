"""Planar quasi-static analysis of self-righting (Kessens' framework; docs/planar.md).

The robot is its sagittal section (:func:`selfright.geometry.shape.sagittal_section`): the body
rectangle and both wings as one rigid truncated half-ellipse that turns about the hinge by
theta_wing. At each wing angle the CoM height is the support function of the section's convex
hull,

.. math:: h(\\theta) = \\max_i\\, u(\\theta)\\cdot(c - p_i), \\qquad u(\\theta) = (-\\cos\\theta,
   \\sin\\theta),

whose minima are the stable states (the study's Fig. 8f). A quasi-static path follows the state
that the robot rests in as the wings open, and gives the curves z_overturn, z_right, z_req and
dz (Fig. 8g) and the scalars theta_req, dz_min and dz_shell; :func:`morphology_map` maps them
over eps and mu (Fig. 9). See docs/planar.md for the model and the choices it makes.

This module is the public entry point. The work is done, batched over wing angles, shell shapes
and mass ratios, by :mod:`selfright.models.planar_grid` (the grids and their memory check),
:mod:`selfright.models.section_outline` (the outlines and CoM at each wing angle),
:mod:`selfright.models.convex_hull` (the hulls, one stack scan over all rows at once),
:mod:`selfright.models.stable_states` (the stable states, the path and the curves) and
:mod:`selfright.models.morphology_map` (Fig. 9); their public names are re-exported here.

``sweep_eps_mu``, ``MorphologySweep``, ``SWEEP_EPS`` and ``SWEEP_MU`` are deprecated names of
:func:`morphology_map`, :class:`MorphologyMap`, :data:`MAP_EPS` and :data:`MAP_MU` (a sweep is
a grid of simulated trials); they warn and will be removed in the next release.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from selfright import deprecation
from selfright.errors import InputError, check_finite_array, check_positive_int, check_range
from selfright.geometry.morphology import Morphology
from selfright.geometry.orientation import sagittal_up
from selfright.geometry.shape import SagittalSection, sagittal_section
from selfright.models.convex_hull import TOL_CROSS, edge_frame, hull_batch, hull_edges
from selfright.models.morphology_map import MAP_EPS, MAP_MU, MorphologyMap, morphology_map
from selfright.models.planar_grid import (
    BYTES_PER_CELL_POINT,
    BYTES_PER_POINT,
    DEFAULT_DZ_LIMIT,
    DEFAULT_END,
    DEFAULT_N_ARC,
    DEFAULT_STEP,
    DEG,
    check_size,
    eps_grid,
    theta_wing_grid,
)
from selfright.models.planar_slope import (
    SLOPE_MAX,
    check_slope,
    sagittal_slope,
    slope_edges,
    solve_slope,
)
from selfright.models.section_outline import SectionMasses, SectionOutlines
from selfright.models.stable_states import (
    CONTACTS,
    TOL_ANGLE,
    TOL_FOOT,
    TOL_LINE,
    QuasiStaticPath,
    StableStates,
    solve,
)

__all__ = [
    "BYTES_PER_CELL_POINT",
    "BYTES_PER_POINT",
    "CONTACTS",
    "DEFAULT_DZ_LIMIT",
    "DEFAULT_END",
    "DEFAULT_N_ARC",
    "DEFAULT_STEP",
    "DEG",
    "SLOPE_MAX",
    "MAP_EPS",
    "MAP_MU",
    "TOL_ANGLE",
    "TOL_CROSS",
    "TOL_FOOT",
    "TOL_LINE",
    "MorphologyMap",
    "PlanarResult",
    "QuasiStaticPath",
    "SideView",
    "StableStates",
    "analyse",
    "analyse_section",
    "check_size",
    "check_slope",
    "com_height",
    "eps_grid",
    "morphology_map",
    "sagittal_slope",
    "shape_stable_states",
    "side_views",
    "theta_wing_grid",
]

_DEPRECATED = {
    "SWEEP_EPS": "selfright.models.planar.MAP_EPS",
    "SWEEP_MU": "selfright.models.planar.MAP_MU",
    "MorphologySweep": "selfright.models.planar.MorphologyMap",
    "sweep_eps_mu": "selfright.models.planar.morphology_map",
}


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
    slope, slope_dir : float
        Ground slope and downhill direction relative to the initial heading (rad); 0, 0 on
        level ground (docs/planar.md, "On a slope").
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
    slope: float = 0.0
    slope_dir: float = 0.0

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


def analyse(
    m: Morphology,
    *,
    n_arc: int = DEFAULT_N_ARC,
    step: float = DEFAULT_STEP,
    end: float = DEFAULT_END,
    dz_limit: float = DEFAULT_DZ_LIMIT,
    slope: float = 0.0,
    slope_dir: float = 0.0,
) -> PlanarResult:
    """The planar quasi-static analysis of ``m`` (docs/planar.md), on a slope if one is given.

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
    slope, slope_dir : float
        Ground slope (rad, in [0, 60 deg)) and downhill direction relative to the robot's
        initial heading (rad: 0 facing downhill, pi uphill); docs/planar.md, "On a slope".
        0 is level ground, computed as without a slope.
    """
    n_arc = check_positive_int("n_arc", n_arc, lo=3, hi=100_000)
    check_size(n_arc, step, end=end)
    return analyse_section(
        sagittal_section(m, n_arc),
        theta_wing_grid(step, end),
        dz_limit=dz_limit,
        name=m.name,
        eps=m.eps,
        mu=m.mu,
        n_arc=n_arc,
        slope=slope,
        slope_dir=slope_dir,
    )


def analyse_section(
    section: SagittalSection,
    theta_wing: np.ndarray | None = None,
    *,
    dz_limit: float = DEFAULT_DZ_LIMIT,
    name: str = "section",
    eps: float = math.nan,
    mu: float = math.nan,
    n_arc: int | None = None,
    slope: float = 0.0,
    slope_dir: float = 0.0,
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
    slope, slope_dir : float
        Ground slope and downhill direction (rad), as :func:`analyse`.
    """
    _check_section(section)
    grid = _check_grid(theta_wing)
    dz_limit = check_range("dz_limit", dz_limit, 0.0, float(grid[-1]) + 1e-12, unit="rad")
    slope, slope_dir = check_slope(slope, slope_dir)
    arcs = int(n_arc if n_arc is not None else len(section.wing) - 1)
    if slope != 0.0:
        return _sloped_result(
            section, grid, dz_limit, (name, float(eps), float(mu), arcs), slope, slope_dir
        )
    geom = SectionOutlines.stack([section])
    masses = SectionMasses.stack([[section]])
    out = solve(geom, masses, theta=grid, dz_limit=dz_limit, keep_states=True)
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
        n_arc=arcs,
    )


def _sloped_result(
    section: SagittalSection,
    grid: np.ndarray,
    dz_limit: float,
    labels: tuple[str, float, float, int],
    slope: float,
    slope_dir: float,
) -> PlanarResult:
    """:func:`analyse_section` on a slope (docs/planar.md, "On a slope")."""
    out = solve_slope(section, grid, slope=slope, slope_dir=slope_dir, dz_limit=dz_limit)
    name, eps, mu, n_arc = labels
    return PlanarResult(
        name=name,
        L=float(section.L),
        eps=eps,
        mu=mu,
        theta_wing=grid,
        states=out["states"],  # type: ignore[arg-type]
        path=out["path"],  # type: ignore[arg-type]
        z_overturn=out["z_overturn"],  # type: ignore[arg-type]
        z_right=out["z_right"],  # type: ignore[arg-type]
        z_req=out["z_req"],  # type: ignore[arg-type]
        dz=out["dz"],  # type: ignore[arg-type]
        theta_req=_optional(out["theta_req"]),  # type: ignore[arg-type]
        dz_min=float(out["dz_min"]),  # type: ignore[arg-type]
        dz_shell=float(out["dz_shell"]),  # type: ignore[arg-type]
        dz_limit=dz_limit,
        n_arc=n_arc,
        slope=slope,
        slope_dir=slope_dir,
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
    geom = SectionOutlines.stack([section])
    x, z = geom.points(angles)
    idx, count = hull_batch(x[0], z[0], np.full(len(angles), TOL_CROSS * geom.scale[0] ** 2))
    com = SectionMasses.stack([[section]]).com(geom, angles)[0, 0]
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


def shape_stable_states(
    points: object, com: object, *, slope: float = 0.0, slope_dir: float = 0.0
) -> tuple[np.ndarray, np.ndarray]:
    """Stable states of a rigid planar shape (docs/planar.md), by the same code as :func:`analyse`.

    Parameters
    ----------
    points : array, shape (n, 2)
        Outline points (m); their hull must have a positive area.
    com : array, shape (2,)
        CoM (m), inside the hull.
    slope, slope_dir : float
        Ground slope and downhill direction (rad), as :func:`analyse`: a state on a slope is a
        hull edge that the gravity line through the CoM meets, and its height is the CoM's
        height above the edge's start along true vertical (docs/planar.md, "On a slope").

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
    e = hull_edges(x, z, *hull_batch(x, z, np.array([TOL_CROSS * scale**2])))
    if int(e["valid"].sum()) < 3:
        raise InputError("points must span a polygon of positive area")
    ok = e["valid"][0]
    slope, slope_dir = check_slope(slope, slope_dir)
    if slope != 0.0:
        sa, r = sagittal_slope(slope, slope_dir)
        found = slope_edges(e["ax"][0, ok], e["az"][0, ok], c, sa)
        th_s, h_s = found["theta"][found["stable"]], r * found["height"][found["stable"]]
        order = np.argsort(th_s)
        return th_s[order], h_s[order]
    ax, az, bx, bz = e["ax"][0, ok], e["az"][0, ok], e["bx"][0, ok], e["bz"][0, ok]
    ex, ez, e2, nx, nz, theta = edge_frame(ax, az, bx, bz)
    foot = ((c[0] - ax) * ex + (c[1] - az) * ez) / e2
    stable = (foot > TOL_FOOT) & (foot < 1.0 - TOL_FOOT)
    th = theta[stable]
    h = (nx * (ax - c[0]) + nz * (az - c[1]))[stable]
    order = np.argsort(th)
    return th[order], h[order]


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


def _check_points(points: object) -> np.ndarray:
    p = check_finite_array("points", points, unit="m")
    if p.ndim != 2 or p.shape[1] != 2 or p.shape[0] < 3:
        raise InputError("points must have shape (n, 2) with n >= 3, in m")
    return p


_OLD_POSITIONAL = ("eps_values", "mu_values", "n_arc", "step", "end", "dz_limit", "progress")


def _sweep_eps_mu(m: Morphology, *args: object, **kwargs: object) -> MorphologyMap:
    """The deprecated ``sweep_eps_mu``: :func:`morphology_map`, whose parameters after ``m``
    it also took by position (in the order of :data:`_OLD_POSITIONAL`)."""
    if len(args) > len(_OLD_POSITIONAL):
        raise TypeError(
            f"sweep_eps_mu takes at most {len(_OLD_POSITIONAL) + 1} positional arguments"
        )
    given = dict(zip(_OLD_POSITIONAL, args, strict=False))
    return morphology_map(m, **given, **kwargs)  # type: ignore[arg-type]


def __getattr__(name: str) -> object:
    """The deprecated names (``sweep_eps_mu`` and the like): warn, then give the new object
    (the planar eps x mu grid is a morphology map; a sweep is a grid of simulated trials)."""
    return deprecation.forward(__name__, name, _DEPRECATED, {"sweep_eps_mu": _sweep_eps_mu})
