"""The report's section on the planar quasi-static analysis (Li et al. 2017, Figs. 8f-g, 9).

:func:`planar_section` formats results that ``selfright reproduce`` has computed with
:mod:`selfright.models.planar`; it computes nothing itself.
"""

from __future__ import annotations

import math
from collections.abc import Mapping, Sequence
from dataclasses import dataclass
from functools import partial

import numpy as np

from selfright import deprecation
from selfright.geometry.morphology import Morphology
from selfright.models.planar import DEFAULT_N_ARC, MorphologyMap, PlanarResult, SideView
from selfright.report import figures
from selfright.report.document import Headline, ReportFigure, Section

ROBOT = "robot-83g"
"""The 3D robot preset whose planar numbers the section's text discusses."""


@dataclass(frozen=True)
class PlanarFindings:
    """The planar results the section shows.

    Attributes
    ----------
    step : float
        theta_wing step of every analysis (rad).
    morphologies : Mapping[str, Morphology]
        The analysed presets by name, in the report's order; includes :data:`ROBOT`.
    results : Mapping[str, PlanarResult]
        :func:`selfright.models.planar.analyse` of each preset, same keys.
    side_views : Mapping[str, Sequence[SideView]]
        :func:`selfright.models.planar.side_views` of each preset, same keys.
    morphology_map : MorphologyMap
        The (eps, mu) morphology map of Fig. 9.
    map_marks : Mapping[str, Morphology]
        The presets marked on the map's figure.
    """

    step: float
    morphologies: Mapping[str, Morphology]
    results: Mapping[str, PlanarResult]
    side_views: Mapping[str, Sequence[SideView]]
    morphology_map: MorphologyMap
    map_marks: Mapping[str, Morphology]


def side_view_angles(result: PlanarResult) -> list[float]:
    """Wing angles (deg) of a preset's side-view figure: 0, 45, 90 and theta_req if any.

    Parameters
    ----------
    result : PlanarResult
        The preset's planar analysis; its ``theta_req`` (rad) is added, rounded to 0.01 deg.
    """
    angles = [0.0, 45.0, 90.0]
    if result.theta_req is not None:
        angles.append(round(math.degrees(result.theta_req), 2))
    return angles


def planar_headlines(res: PlanarResult, name: str) -> list[Headline]:
    """theta_req, dz_min, dz_shell and dz_shell / dz_min of one planar result.

    Parameters
    ----------
    res : PlanarResult
        The preset's planar analysis.
    name : str
        The preset, named in the rows and in their ``selfright statics`` command.
    """
    cmd = f"selfright statics --preset {name} --json"
    tr = res.theta_req
    theta = "never (up to 180 deg)" if tr is None else f"{math.degrees(tr):.2f} deg"
    ratio = res.dz_shell / res.dz_min if res.dz_min > 0 else math.inf
    return [
        Headline(f"theta_req, {name} (planar, pitch only)", theta, cmd),
        Headline(
            f"dz_min (0-{math.degrees(res.dz_limit):g} deg), {name}",
            f"{res.dz_min * 100:.3g} cm = {res.dz_min_over_L:.4f} L",
            cmd,
        ),
        Headline(
            f"dz_shell, {name}", f"{res.dz_shell * 100:.3g} cm = {res.dz_shell_over_L:.4f} L", cmd
        ),
        Headline(
            f"dz_shell / dz_min, {name}",
            "inf (no barrier left)" if math.isinf(ratio) else f"{ratio:.3g}",
            cmd,
        ),
    ]


def _preset_figures(f: PlanarFindings, name: str) -> list[ReportFigure]:
    res = f.results[name]
    return [
        ReportFigure(
            f"side_{name}.png",
            f"Sagittal section at several wing angles, {name}",
            partial(figures.side_view, f.side_views[name], title=name),
        ),
        ReportFigure(
            f"fig8f_{name}.png",
            f"Stable state map (Fig. 8f), {name}",
            partial(figures.stable_state_map, res),
        ),
        ReportFigure(
            f"fig8g_{name}.png",
            f"CoM-height curves (Fig. 8g), {name}",
            partial(figures.com_height_curves, res),
        ),
    ]


def map_trend(fig9: MorphologyMap) -> tuple[str, list[str]]:
    """How theta_req moves over the morphology map, and the mu values (text) that never right.

    A cell that never rights up to 180 deg counts as theta_req beyond 180 deg.

    Parameters
    ----------
    fig9 : MorphologyMap
        The (eps, mu) map; its ``theta_req`` (rad, NaN: never) has shape (n_eps, n_mu).

    Returns
    -------
    (trend, never) : tuple of str and list of str
        The trend in words (``"falls with eps and rises with mu"``), and the mu values,
        formatted, whose whole column never rights.
    """
    never = [f"{u:g}" for j, u in enumerate(fig9.mu) if np.isnan(fig9.theta_req[:, j]).all()]
    tr = np.where(np.isnan(fig9.theta_req), np.inf, fig9.theta_req)
    with np.errstate(invalid="ignore"):
        down_eps = bool(np.all((np.diff(tr, axis=0) <= 0) | np.isinf(tr[1:])))
        up_mu = bool(np.all(np.diff(tr, axis=1) >= 0))
    trend = (
        " and ".join(
            [w for w, ok in (("falls with eps", down_eps), ("rises with mu", up_mu)) if ok]
        )
        or "is not monotonic in eps or mu"
    )
    return trend, never


def _planar_text(f: PlanarFindings) -> str:
    trend, never = map_trend(f.morphology_map)
    robot = f.results[ROBOT]
    limit = f.morphologies[ROBOT].theta_wing_max
    beyond = robot.theta_req is None or robot.theta_req > limit
    return (
        "Each preset's sagittal section (body rectangle plus both wings as one rigid truncated "
        "half-ellipse) is analysed from theta_wing = 0 to 180 deg in steps of "
        f"{math.degrees(f.step):g} deg with {DEFAULT_N_ARC} arc samples (at the default "
        "0.25 deg step, theta_req moves by at most one step when the arc sampling doubles, over "
        "every preset and every cell of the morphology map). The 3D robot presets' section "
        f"carries no wing roll (pitch only): {ROBOT} needs theta_req = "
        + ("never" if robot.theta_req is None else f"{math.degrees(robot.theta_req):.1f} deg")
        + (
            f", beyond its {math.degrees(limit):g} deg joint limit, so in the plane it cannot "
            "right at any opening it can reach"
            if beyond
            else ", within its joint limit"
        )
        + ". Its dz_min over 0-75 deg is "
        f"{robot.dz_min * 100:.2g} cm. What the 3D landscape and the simulation add over this "
        "number is the contribution of wing roll.\n\n"
        f"In the morphology map theta_req {trend}"
        + (f"; with mu = {', '.join(never)} the path never rights up to 180 deg" if never else "")
        + ". The cockroach is the same normalised shape, so it is marked at its (eps, mu) cell."
    )


def planar_section(f: PlanarFindings) -> Section:
    """The section: per preset a side view, Figs. 8f and 8g and four headlines; then Fig. 9.

    Parameters
    ----------
    f : PlanarFindings
        The planar results to show.
    """
    report_figures: list[ReportFigure] = []
    headlines: list[Headline] = []
    for name in f.results:
        report_figures += _preset_figures(f, name)
        headlines += planar_headlines(f.results[name], name)
    report_figures.append(
        ReportFigure(
            "fig9_map.png",
            "theta_req, dz_min and dz_shell over eps and mu (Fig. 9)",
            partial(figures.morphology_map, f.morphology_map, f.map_marks),
        )
    )
    return Section(
        title="Planar quasi-static analysis",
        text=_planar_text(f),
        figures=tuple(report_figures),
        headlines=tuple(headlines),
    )


def __getattr__(name: str) -> object:
    """The deprecated ``sweep_trend``: warn, then give :func:`map_trend`."""
    return deprecation.forward(
        __name__, name, {"sweep_trend": "selfright.report.planar_section.map_trend"}
    )
