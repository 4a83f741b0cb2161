"""``selfright statics`` and ``selfright statics-map`` (formerly ``statics-sweep``): the planar
quasi-static analysis."""

from __future__ import annotations

import math
from pathlib import Path
from typing import TYPE_CHECKING, Annotated, Any

import typer

from selfright.cli.options import (
    JsonFlag,
    MorphologyOpt,
    PresetOpt,
    check_plot_folder,
    file_in,
    file_stem,
    load_morphology,
    writing_outputs,
)
from selfright.cli.output import emit_json
from selfright.errors import InputError, check_finite_result, check_positive_int, check_range

if TYPE_CHECKING:
    import numpy as np

    from selfright.geometry.morphology import Morphology
    from selfright.models.planar import PlanarResult

N_ARC = 160
"""The default of ``--n-arc``: :data:`selfright.geometry.shape.N_ARC`, written out so that
``--help`` does not load numpy (docs/cli.md); a test checks that the two agree."""

_NArcOpt = Annotated[
    int, typer.Option("--n-arc", help="Samples of the wing's elliptical arc, >= 3.")
]
_StepDegOpt = Annotated[
    float,
    typer.Option(
        "--step-deg",
        help="Wing-angle step (deg), in (0, 180]; the analysis runs from 0 to 180 deg.",
    ),
]
_DzLimitDegOpt = Annotated[
    float | None,
    typer.Option(
        "--dz-limit-deg",
        help="dz_min is the minimum of dz over 0 to this wing angle (deg), in [0, 180]; "
        "default: the morphology's joint limit theta_wing_max.",
        show_default=False,
    ),
]
_EpsOpt = Annotated[
    float | None, typer.Option("--eps", help="Override the shell height / L, in (0, 2].")
]
_MuOpt = Annotated[
    float | None, typer.Option("--mu", help="Override the wing mass ratio, in [0, 1).")
]
_StaticsPlotDirOpt = Annotated[
    Path | None,
    typer.Option(
        "--plot-dir",
        help="Write the side views, the stable-state map (Fig. 8f) and the "
        "CoM-height curves (Fig. 8g) as PNG into this folder.",
    ),
]
_SlopeDegOpt = Annotated[
    float | None,
    typer.Option(
        "--slope-deg",
        help="Ground slope (deg), in [0, 60): the analysis on a slope (docs/planar.md, "
        "'On a slope'); default: level ground.",
        show_default=False,
    ),
]
_FacingOpt = Annotated[
    str | None,
    typer.Option(
        "--facing",
        help="With --slope-deg: the robot's initial heading, downhill (the default) or uphill.",
        show_default=False,
    ),
]
_SlopeDirDegOpt = Annotated[
    float | None,
    typer.Option(
        "--slope-dir-deg",
        help="With --slope-deg: the downhill direction relative to the robot's initial "
        "heading (deg): 0 facing downhill, 180 uphill; instead of --facing.",
        show_default=False,
    ),
]
_EpsMinOpt = Annotated[float, typer.Option("--eps-min", help="Smallest eps, in (0, 2].")]
_EpsMaxOpt = Annotated[float, typer.Option("--eps-max", help="Largest eps, in (0, 2].")]
_EpsStepOpt = Annotated[float, typer.Option("--eps-step", help="eps step, > 0.")]
_MuListOpt = Annotated[
    str, typer.Option("--mu", help="Comma-separated wing mass ratios, each in [0, 1).")
]
_MapPlotDirOpt = Annotated[
    Path | None,
    typer.Option("--plot-dir", help="Write the morphology map (Fig. 9) as PNG into this folder."),
]


def statics(
    *,
    preset: PresetOpt = None,
    morphology: MorphologyOpt = None,
    eps: _EpsOpt = None,
    mu: _MuOpt = None,
    n_arc: _NArcOpt = N_ARC,
    step_deg: _StepDegOpt = 0.25,
    dz_limit_deg: _DzLimitDegOpt = None,
    plot_dir: _StaticsPlotDirOpt = None,
    slope_deg: _SlopeDegOpt = None,
    facing: _FacingOpt = None,
    slope_dir_deg: _SlopeDirDegOpt = None,
    json_out: JsonFlag = False,
) -> None:
    """Planar quasi-static analysis: theta_req, dz_min and dz_shell, on a slope if given."""
    from selfright.models import planar

    slope = _slope_flags(slope_deg, facing, slope_dir_deg)
    m = load_morphology(preset, morphology)
    dz_limit_deg = _dz_limit_deg(m, dz_limit_deg)
    n, step, limit = _grid_flags(n_arc, step_deg, dz_limit_deg)
    planar.check_size(n, step, name="--step-deg")
    check_plot_folder(plot_dir)
    changes: dict[str, float] = {}
    if eps is not None:
        changes["eps"] = check_range("--eps", eps, 0.0, 2.0, lo_open=True)
    if mu is not None:
        changes["mu"] = check_range("--mu", mu, 0.0, 1.0, hi_open=True)
    m = m.replace(**changes) if changes else m
    if slope is not None:
        res = planar.analyse(
            m, n_arc=n, step=step, dz_limit=limit, slope=slope[0], slope_dir=slope[1]
        )
        _sloped_report(m, res, dz_limit_deg, slope, json_out)
        if plot_dir is not None:
            _statics_plots(m, res, n, plot_dir)
        return
    res = planar.analyse(m, n_arc=n, step=step, dz_limit=limit)
    for key in ("dz_min", "dz_shell", "dz_min_over_L", "dz_shell_over_L"):
        check_finite_result(key, getattr(res, key))
    doc = {
        "preset": m.name,
        "eps": m.eps,
        "mu": m.mu,
        "theta_req_deg": _theta_req_deg(res.theta_req),
        "dz_min_m": res.dz_min,
        "dz_shell_m": res.dz_shell,
        "dz_min_over_L": res.dz_min_over_L,
        "dz_shell_over_L": res.dz_shell_over_L,
    }
    if plot_dir is not None:
        _statics_plots(m, res, n, plot_dir)
    if json_out:
        emit_json(doc)
        return
    tr = doc["theta_req_deg"]
    typer.echo(f"{m.name}: eps = {m.eps:g}, mu = {m.mu:g}")
    typer.echo("  theta_req = " + ("never (up to 180 deg)" if tr is None else f"{tr:.2f} deg"))
    typer.echo(
        f"  dz_min    = {res.dz_min * 100:.4g} cm ({res.dz_min_over_L:.4g} L), "
        f"0 to {dz_limit_deg:g} deg"
    )
    typer.echo(f"  dz_shell  = {res.dz_shell * 100:.4g} cm ({res.dz_shell_over_L:.4g} L)")


def statics_map(
    *,
    preset: PresetOpt = None,
    morphology: MorphologyOpt = None,
    eps_min: _EpsMinOpt = 0.02,
    eps_max: _EpsMaxOpt = 0.30,
    eps_step: _EpsStepOpt = 0.01,
    mu: _MuListOpt = "0.05,0.1,0.2,0.3,0.4,0.5",
    n_arc: _NArcOpt = N_ARC,
    step_deg: _StepDegOpt = 0.25,
    dz_limit_deg: _DzLimitDegOpt = None,
    plot_dir: _MapPlotDirOpt = None,
    json_out: JsonFlag = False,
) -> None:
    """theta_req, dz_min and dz_shell over eps and mu (docs/planar.md, Fig. 9).

    Varies eps and mu of study-planar-robot (or of --preset/--morphology), m_total fixed.
    """
    from selfright import presets as preset_registry
    from selfright.models import planar
    from selfright.report import figures

    m = load_morphology(preset, morphology, default="study-planar-robot")
    lo = check_range("--eps-min", eps_min, 0.0, 2.0, lo_open=True)
    hi = check_range("--eps-max", eps_max, 0.0, 2.0, lo_open=True)
    if hi < lo:
        raise InputError(f"--eps-max must be >= --eps-min = {lo:g}, got {hi:g}")
    step = check_range("--eps-step", eps_step, 0.0, None, lo_open=True)
    eps_values = planar.eps_grid(lo, hi, step)
    mu_values = _mu_list(mu)
    n, wing_step, limit = _grid_flags(n_arc, step_deg, _dz_limit_deg(m, dz_limit_deg))
    planar.check_size(n, wing_step, n_cells=len(eps_values) * len(mu_values), name="--step-deg")
    check_plot_folder(plot_dir)
    fig9 = planar.morphology_map(
        m,
        eps_values=eps_values,
        mu_values=mu_values,
        n_arc=n,
        step=wing_step,
        dz_limit=limit,
        progress=not json_out,
    )
    rows: list[dict[str, Any]] = [
        {
            "eps": r["eps"],
            "mu": r["mu"],
            "theta_req_deg": _theta_req_deg(r["theta_req"]),
            "dz_min_m": r["dz_min"],
            "dz_shell_m": r["dz_shell"],
        }
        for r in fig9.rows()
    ]
    for row in rows:
        check_finite_result("dz_min_m", row["dz_min_m"])
        check_finite_result("dz_shell_m", row["dz_shell_m"])
    if plot_dir is not None:
        marks = {m.name: m}
        if m.name == "study-planar-robot":  # the cockroach is the same normalised shape
            marks["cockroach"] = preset_registry.get("cockroach")
        target = file_in(plot_dir, f"{file_stem(m.name)}_fig9_map.png")
        with writing_outputs([("--plot-dir", target)]) as (tmp,):
            figures.save(figures.morphology_map(fig9, marks), tmp)
    if json_out:
        emit_json(rows)
        return
    typer.echo(f"{'eps':>6} {'mu':>5} {'theta_req (deg)':>16} {'dz_min/L':>9} {'dz_shell/L':>10}")
    for r in rows:
        tr = "never" if r["theta_req_deg"] is None else f"{r['theta_req_deg']:.2f}"
        typer.echo(
            f"{r['eps']:6.3g} {r['mu']:5.3g} {tr:>16} {r['dz_min_m'] / m.L:9.4f} "
            f"{r['dz_shell_m'] / m.L:10.4f}"
        )


def _slope_flags(
    slope_deg: float | None, facing: str | None, slope_dir_deg: float | None
) -> tuple[float, float] | None:
    """``--slope-deg``, ``--facing`` and ``--slope-dir-deg``, checked: (slope, slope_dir) in
    rad, or None on level ground (no ``--slope-deg``)."""
    if slope_deg is None:
        if facing is not None or slope_dir_deg is not None:
            raise InputError("--facing and --slope-dir-deg need --slope-deg")
        return None
    slope = check_range("--slope-deg", slope_deg, 0.0, 60.0, hi_open=True, unit="deg")
    if facing is not None and slope_dir_deg is not None:
        raise InputError("give --facing or --slope-dir-deg, not both")
    if facing is not None:
        if facing not in ("downhill", "uphill"):
            raise InputError(f"--facing must be downhill or uphill, got {facing!r}")
        slope_dir_deg = 0.0 if facing == "downhill" else 180.0
    direction = check_range(
        "--slope-dir-deg",
        0.0 if slope_dir_deg is None else slope_dir_deg,
        -360.0,
        360.0,
        unit="deg",
    )
    return math.radians(slope), math.radians(direction)


def _finite_or_none(x: float | None) -> float | None:
    return None if x is None or not math.isfinite(x) else float(x)


def _sloped_report(
    m: Morphology,
    res: PlanarResult,
    dz_limit_deg: float,
    slope: tuple[float, float],
    json_out: bool,
) -> None:
    """The statics on a slope: JSON, or lines; a value that does not exist is null/never."""
    doc: dict[str, Any] = {
        "preset": m.name,
        "eps": m.eps,
        "mu": m.mu,
        "slope_deg": round(math.degrees(slope[0]), 9),
        "slope_dir_deg": round(math.degrees(slope[1]), 9),
        "theta_req_deg": _theta_req_deg(res.theta_req),
        "dz_min_m": _finite_or_none(res.dz_min),
        "dz_shell_m": _finite_or_none(res.dz_shell),
        "dz_min_over_L": _finite_or_none(res.dz_min_over_L),
        "dz_shell_over_L": _finite_or_none(res.dz_shell_over_L),
    }
    if json_out:
        emit_json(doc)
        return
    tr = doc["theta_req_deg"]
    typer.echo(
        f"{m.name}: eps = {m.eps:g}, mu = {m.mu:g}, slope = {doc['slope_deg']:g} deg, "
        f"downhill at {doc['slope_dir_deg']:g} deg from the heading"
    )
    typer.echo("  theta_req = " + ("never (up to 180 deg)" if tr is None else f"{tr:.2f} deg"))
    for key, label in (("dz_min", "dz_min   "), ("dz_shell", "dz_shell ")):
        v = doc[f"{key}_m"]
        text = "none (no resting state)" if v is None else f"{v * 100:.4g} cm ({v / m.L:.4g} L)"
        extra = f", 0 to {dz_limit_deg:g} deg" if key == "dz_min" and v is not None else ""
        typer.echo(f"  {label} = {text}{extra}")


def _dz_limit_deg(m: Morphology, dz_limit_deg: float | None) -> float:
    """``--dz-limit-deg``, or by default the morphology's joint limit (deg)."""
    return math.degrees(m.theta_wing_max) if dz_limit_deg is None else dz_limit_deg


def _grid_flags(n_arc: int, step_deg: float, dz_limit_deg: float) -> tuple[int, float, float]:
    """The planar analysis' grid flags, checked: (n_arc, step rad, dz_limit rad)."""
    n = check_positive_int("--n-arc", n_arc, lo=3, hi=100_000)
    step = check_range("--step-deg", step_deg, 0.0, 180.0, lo_open=True, unit="deg")
    limit = check_range("--dz-limit-deg", dz_limit_deg, 0.0, 180.0, unit="deg")
    return n, math.radians(step), math.radians(limit)


def _mu_list(text: str) -> np.ndarray:
    """``--mu`` of ``statics-map``, checked: the wing mass ratios, shape (n_mu,)."""
    import numpy as np

    try:
        values = [float(v) for v in text.split(",")]
    except ValueError:
        raise InputError(f"--mu must be comma-separated numbers in [0, 1), got {text!r}") from None
    for v in values:
        check_range("--mu", v, 0.0, 1.0, hi_open=True)
    return np.array(values)


def _theta_req_deg(theta_req: float | None) -> float | None:
    """theta_req in degrees, rounded to drop the rounding noise of the grid's angles."""
    return None if theta_req is None else round(math.degrees(theta_req), 9)


def _statics_plots(m: Morphology, res: PlanarResult, n_arc: int, plot_dir: Path) -> None:
    """The side views, the stable-state map (Fig. 8f) and the CoM-height curves (Fig. 8g)."""
    import numpy as np

    from selfright.models import planar
    from selfright.report import figures

    angles = [0.0, 30.0, 60.0, 90.0]
    if res.theta_req is not None:
        angles.append(round(math.degrees(res.theta_req), 2))
    stem = file_stem(m.name)
    figs = {
        f"{stem}_side_view.png": figures.side_view(
            planar.side_views(m, np.radians(angles), n_arc=n_arc), title=m.name
        ),
        f"{stem}_stable_states.png": figures.stable_state_map(res),
        f"{stem}_com_heights.png": figures.com_height_curves(res),
    }
    outputs = [("--plot-dir", file_in(plot_dir, name)) for name in figs]
    with writing_outputs(outputs) as tmps:
        for tmp, fig in zip(tmps, figs.values(), strict=True):
            figures.save(fig, tmp)
