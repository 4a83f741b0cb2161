"""``selfright reproduce``: every figure, and a report with the headline numbers (SPEC 9).

The report is assembled from sections, one per capability, listed in :data:`SECTIONS`. Each
section computes its results through the library, saves its figures with
:mod:`selfright.figures`, and returns its headline numbers, each with the command that computes
it.
"""

from __future__ import annotations

import base64
import re
import shutil
import tempfile
from collections.abc import Callable
from dataclasses import dataclass, field
from pathlib import Path
from typing import TYPE_CHECKING

if TYPE_CHECKING:
    from selfright.geometry.morphology import Morphology
    from selfright.trials.spec import TrialResult


@dataclass(frozen=True)
class Headline:
    """One number of the report's headline table, with the command that computes it."""

    quantity: str
    value: str
    command: str


@dataclass
class Section:
    """A part of the report: its text, figures (file name, caption) and headline numbers."""

    title: str
    text: str = ""
    figures: list[tuple[str, str]] = field(default_factory=list)
    headlines: list[Headline] = field(default_factory=list)


SectionBuilder = Callable[[Path, bool], Section]


def _planar_headlines(res: object, name: str) -> list[Headline]:
    """theta_req, dz_min, dz_shell and dz_shell / dz_min of one planar result (SPEC 3, 9)."""
    import math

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


def _planar_section(out: Path, quick: bool) -> Section:
    import math

    import numpy as np

    from selfright import presets
    from selfright.models import planar
    from selfright.report import figures

    section = Section(title="Planar quasi-static analysis (SPEC 3)")
    step = (1.0 if quick else 0.25) * math.pi / 180.0
    results = {}
    for name in ("study-planar-robot", "cockroach", "robot-83g", "robot-100g"):
        m = presets.get(name)
        res = results[name] = planar.analyse(m, step=step)
        angles = [0.0, 45.0, 90.0] + (
            [] if res.theta_req is None else [round(math.degrees(res.theta_req), 2)]
        )
        for fig, stem, caption in (
            (
                figures.side_view(planar.side_views(m, np.radians(angles)), title=name),
                "side",
                "Sagittal section at several wing angles",
            ),
            (figures.stable_state_map(res), "fig8f", "Stable state map (Fig. 8f)"),
            (figures.com_height_curves(res), "fig8g", "CoM-height curves (Fig. 8g)"),
        ):
            fname = f"{stem}_{name}.png"
            figures.save(fig, out / fname)
            section.figures.append((fname, f"{caption}, {name}"))
        section.headlines.extend(_planar_headlines(res, name))
    m = presets.get("study-planar-robot")
    eps = planar.eps_grid(*planar.SWEEP_EPS[:2], 0.04 if quick else planar.SWEEP_EPS[2])
    sweep = planar.sweep_eps_mu(m, eps, step=step)
    marks = {n: presets.get(n) for n in ("study-planar-robot", "cockroach")}
    fname = "fig9_sweep.png"
    figures.save(figures.morphology_sweep(sweep, marks), out / fname)
    section.figures.append((fname, "theta_req, dz_min and dz_shell over eps and mu (Fig. 9)"))
    never = [f"{u:g}" for j, u in enumerate(sweep.mu) if np.isnan(sweep.theta_req[:, j]).all()]
    tr = np.where(np.isnan(sweep.theta_req), np.inf, sweep.theta_req)  # never: beyond 180 deg
    with np.errstate(invalid="ignore"):
        down_eps = bool(np.all((np.diff(tr, axis=0) <= 0) | np.isinf(tr[1:])))
        up_mu = bool(np.all(np.diff(tr, axis=1) >= 0))
    trend = (
        " and ".join(
            [w for w, ok in (("falls with eps", down_eps), ("rises with mu", up_mu)) if ok]
        )
        or "is not monotonic in eps or mu"
    )
    robot = results["robot-83g"]
    limit = presets.get("robot-83g").theta_wing_max
    beyond = robot.theta_req is None or robot.theta_req > limit
    section.text = (
        "Each preset's sagittal section (body rectangle plus both wings as one rigid truncated "
        "half-ellipse) is analysed from theta_wing = 0 to 180 deg in steps of "
        f"{math.degrees(step):g} deg with {planar.DEFAULT_N_ARC} arc samples (at the default "
        "0.25 deg step, theta_req moves by at most one step when the arc sampling doubles, over "
        "every preset and every cell of the sweep). The 3D robot presets' section "
        "carries no wing roll (pitch only): robot-83g needs theta_req = "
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
        f"In the sweep theta_req {trend}"
        + (f"; with mu = {', '.join(never)} the path never rights up to 180 deg" if never else "")
        + ". The cockroach is the same normalised shape, so it is marked at its (eps, mu) cell."
    )
    return section


SECTIONS: list[tuple[str, SectionBuilder]] = [
    ("planar", _planar_section),
]
"""The report's sections, in order; each later capability appends its own."""


def reproduce(out: str | Path, quick: bool = False, progress: bool = True) -> dict[str, object]:
    """Build every section into ``out`` and write ``report.md`` and ``report.html``.

    The work is done in a temporary folder beside ``out`` and moved into place at the end, so
    an interrupted run leaves no half-written report.

    Returns
    -------
    dict
        ``{"out": str, "headlines": [{"quantity", "value", "command"}, ...],
        "figures": [file names]}``.
    """
    from selfright.progress import track

    out = Path(out)
    out.parent.mkdir(parents=True, exist_ok=True)
    work = Path(tempfile.mkdtemp(prefix=".selfright-report-", dir=out.parent))
    try:
        sections = [
            builder(work, quick)
            for _, builder in track(SECTIONS, description="reproduce", enabled=progress)
        ]
        (work / "report.md").write_text(_markdown(sections, quick))
        (work / "report.html").write_text(_html(work / "report.md", work))
        out.mkdir(exist_ok=True)
        for item in work.iterdir():
            target = out / item.name
            if target.is_dir():
                shutil.rmtree(target)
            item.replace(target)
    finally:
        shutil.rmtree(work, ignore_errors=True)
    return {
        "out": str(out),
        "headlines": [h.__dict__ for s in sections for h in s.headlines],
        "figures": [f for s in sections for f, _ in s.figures],
    }


def _markdown(sections: list[Section], quick: bool) -> str:
    lines = ["# selfright report", ""]
    if quick:
        lines += ["*Quick run (`selfright reproduce --quick`): reduced grids and trials.*", ""]
    lines += ["## Headline numbers", "", "| quantity | value | command |", "|---|---|---|"]
    for s in sections:
        for h in s.headlines:
            lines.append(f"| {h.quantity} | {h.value} | `{h.command}` |")
    lines.append("")
    for s in sections:
        lines += [f"## {s.title}", ""]
        if s.text:
            lines += [s.text.strip(), ""]
        for fname, caption in s.figures:
            lines += [f"![{caption}]({fname})", "", f"*{caption}*", ""]
    return "\n".join(lines)


def _html(md_path: Path, folder: Path) -> str:
    import markdown

    body = markdown.markdown(md_path.read_text(), extensions=["tables"])

    def inline(match: re.Match[str]) -> str:
        src = match.group(1)
        data = base64.b64encode((folder / src).read_bytes()).decode()
        return f'src="data:image/png;base64,{data}"'

    body = re.sub(r'src="([^"]+\.png)"', inline, body)
    style = (
        "body{font-family:sans-serif;max-width:60em;margin:auto}"
        "table{border-collapse:collapse}td,th{border:1px solid #999;padding:2px 6px}"
        "img{max-width:100%}"
    )
    return (
        f"<!DOCTYPE html><html><head><meta charset='utf-8'><title>selfright report</title>"
        f"<style>{style}</style></head><body>{body}</body></html>\n"
    )


# ---------------------------------------------------------------------------------------------
# Falling model (SPEC 4) and energy landscapes (SPEC 5)


def _falling_section(out: Path, quick: bool) -> Section:
    import math

    import numpy as np

    from selfright import presets
    from selfright.models import falling
    from selfright.report import figures

    name = "robot-83g"
    m = presets.get(name)
    model = falling.falling_model(m)
    section = Section(title="Falling-phase model (SPEC 4)")
    omega = np.linspace(0.05, 10.0, 40 if quick else 200)
    curves = [
        falling.fall_time_curve(model, omega, 0.0, "exact"),
        falling.fall_time_curve(model, omega, 0.0, "accurate"),
        falling.fall_time_curve(model, omega, 0.0, "euler", dt=1e-3),
    ]
    figures.save(figures.fall_time_omega(curves), out / "fig7b_fall_time.png")
    section.figures.append(
        ("fig7b_fall_time.png", f"t_fall against omega0, entire passive fall, {name} (Fig. 7b)")
    )
    family = falling.fall_time_family(model, omega, np.radians([0, 10, 20, 30, 45, 60]))
    figures.save(figures.fall_time_theta0_family(family), out / "fig7c_fall_family.png")
    section.figures.append(
        ("fig7c_fall_family.png", f"t_fall against omega0 for several theta0, {name} (Fig. 7c)")
    )
    exact = falling.fall_time(model, 0.0, 1.0, "exact")
    euler = falling.fall_time(model, 0.0, 1.0, "euler", 1e-3)
    w02 = falling.omega0_for_fall_time(model, 0.2)
    powers = {
        w: falling.opening_power(m, math.radians(60.0), math.radians(w)) for w in (25.0, 125.0)
    }
    section.text = (
        f"k = m g L_pivot / (I_pitch + m L_pivot^2) = {model.k:.4g} 1/s^2 for {name} "
        f"(L_pivot = {m.L_pivot:g} m, I_pitch = {m.I_pitch:g} kg m^2). The exact quadrature and "
        "the adaptive integrator agree to better than 1e-6 s; forward Euler converges to them "
        f"at first order (at omega0 = 1 rad/s: exact {exact.t_fall:.4f} s, Euler with "
        f"dt = 1 ms {euler.t_fall:.4f} s).\n\n"
        "The opening power is a model estimate (kinetic energy of the thin-shell wings at the "
        "cruise speed of the trapezoidal profile, supplied during the acceleration ramp, plus "
        "the work lifting the robot's CoM along its quasi-statically tracked resting state); "
        "the simulation measures the actuator power directly. At theta_wing = 60 deg the lift "
        f"work is {powers[25.0].lift_work * 1e3:.3g} mJ and the wings' kinetic energy "
        f"{powers[25.0].kinetic_energy * 1e3:.3g} mJ at 25 deg/s and "
        f"{powers[125.0].kinetic_energy * 1e3:.3g} mJ at 125 deg/s: lifting dominates."
    )
    section.headlines += [
        Headline(
            f"t_fall, {name}, theta0 = 0, omega0 = 1 rad/s (exact)",
            f"{exact.t_fall:.4g} s",
            f"selfright fall --preset {name} --omega0-rad-s 1 --json",
        ),
        Headline(
            f"omega0 giving t_fall = 0.2 s, {name}, theta0 = 0",
            f"{w02:.4g} rad/s",
            f"selfright fall --preset {name} --t-fall-s 0.2 --json",
        ),
    ]
    for w, p in powers.items():
        section.headlines.append(
            Headline(
                f"opening power (model), {name}, 60 deg at {w:g} deg/s",
                f"mean {p.mean_power * 1e3:.3g} mW, peak {p.peak_power * 1e3:.3g} mW",
                f"selfright opening-power --preset {name} --theta-wing-deg 60 "
                f"--omega-wing-deg-s {w:g} --json",
            )
        )
    return section


def _landscape_section(out: Path, quick: bool) -> Section:
    import math

    import numpy as np

    from selfright import presets
    from selfright.models import landscape
    from selfright.report import figures

    section = Section(title="Energy landscapes in 3D (SPEC 5)")
    a, b, c = 0.18, 0.13, 0.03
    heading = landscape.heading_barrier(a, b, c, np.radians(np.arange(0.0, 181.0, 5.0)))
    figures.save(figures.heading_barrier_curve(heading), out / "fig11b_heading_model.png")
    section.figures.append(
        ("fig11b_heading_model.png", "Ellipsoid heading model: dz against beta (Fig. 11b)")
    )
    section.headlines.append(
        Headline(
            "heading model dz(0 deg), dz(180 deg), semi-axes 18, 13, 3 cm",
            f"{heading.dz[0] * 100:.4g} cm, {heading.dz[-1] * 100:.4g} cm",
            "selfright heading --beta-deg 0 --beta-deg 180 --json",
        )
    )
    ell = landscape.energy_landscape(landscape.ellipsoid_shape(a, b, c), math.radians(2.0))

    name = "robot-83g"
    m = presets.get(name)
    flat = m.replace(roll_per_pitch=0.0)
    for theta, morph, tag in ((0.0, m, ""), (75.0, m, ""), (75.0, flat, "_no_roll")):
        t = math.radians(theta)
        ls = landscape.energy_landscape(landscape.robot_shape(morph, t, t))
        fname = f"landscape_{name}_{theta:g}deg{tag}.png"
        figures.save(figures.landscape_map(ls), out / fname)
        roll = "without wing roll" if tag else f"roll_per_pitch = {morph.roll_per_pitch:g}"
        section.figures.append((fname, f"Landscape of {name}, both wings at {theta:g} deg, {roll}"))

    rows = [
        "| theta_wing (deg) | barrier with roll (mm) | barrier without roll (mm) "
        "| heading change with roll (deg) |",
        "|---|---|---|---|",
    ]
    compare = {}
    for theta in (0.0, 30.0, 45.0, 55.0, 60.0, 75.0):
        t = math.radians(theta)
        with_roll = landscape.energy_landscape(landscape.robot_shape(m, t, t))
        no_roll = landscape.energy_landscape(landscape.robot_shape(flat, t, t))
        compare[theta] = (with_roll.barrier, no_roll.barrier)
        rows.append(
            f"| {theta:g} | {with_roll.barrier * 1e3:.3g} | {no_roll.barrier * 1e3:.3g} "
            f"| {math.degrees(with_roll.heading_change):.0f} |"
        )
    for theta in (0.0, 75.0):
        cmd = (
            f"selfright landscape --preset {name} --theta-left-deg {theta:g} "
            f"--theta-right-deg {theta:g} --json"
        )
        section.headlines.append(
            Headline(
                f"landscape barrier, {name}, both wings at {theta:g} deg",
                f"{compare[theta][0] * 1e3:.3g} mm",
                cmd,
            )
        )
    section.headlines.append(
        Headline(
            f"landscape barrier, {name}, both wings at 75 deg, without wing roll",
            f"{compare[75.0][1] * 1e3:.3g} mm",
            f"selfright landscape --preset {name} --theta-left-deg 75 --theta-right-deg 75 "
            "--roll-per-pitch 0 --json",
        )
    )

    n_grid, res = (4, 2.0) if quick else (19, 1.0)
    thetas = np.linspace(0.0, m.theta_wing_max, n_grid)
    grid = landscape.barrier_grid(m, thetas, thetas, math.radians(res))
    figures.save(figures.landscape_barrier_map(grid), out / "landscape_barrier_grid.png")
    section.figures.append(
        (
            "landscape_barrier_grid.png",
            f"Landscape barrier of {name} over theta_L x theta_R "
            f"({n_grid} x {n_grid} wing angles, {res:g} deg landscapes)",
        )
    )
    i, j = np.unravel_index(int(np.argmin(grid.barrier)), grid.barrier.shape)
    section.headlines.append(
        Headline(
            f"lowest landscape barrier over theta_L x theta_R, {name}",
            f"{grid.barrier[i, j] * 1e3:.3g} mm at ({math.degrees(thetas[i]):.3g}, "
            f"{math.degrees(thetas[j]):.3g}) deg",
            f"selfright landscape --preset {name} --theta-left-deg {math.degrees(thetas[i]):.4g} "
            f"--theta-right-deg {math.degrees(thetas[j]):.4g} --resolution-deg {res:g} --json",
        )
    )

    section.text = "\n".join(
        [
            "The heading model takes a, b, c as semi-axes, as SPEC 5a names them (its identities "
            "dz(180 deg) = a - c and dz(0) = b - c hold only for semi-axes), with the study's values "
            "18, 13 and 3 cm; dz scales with the three lengths, so the curve's shape is the same for "
            "a robot-sized ellipsoid (9, 6.5, 3 cm). The numerical maximum of the support function "
            "along each rotation matches the closed form "
            "dz = sqrt(a^2 sin^2(beta/2) + b^2 cos^2(beta/2)) - c.",
            "",
            f"Check of the full landscape on the same ellipsoid (sampled surface, 2 deg grid): "
            f"barrier to upright {ell.barrier * 100:.4g} cm (b - c = {(b - c) * 100:.4g} cm), "
            f"heading change {math.degrees(ell.heading_change):.0f} deg (rolling).",
            "",
            "**Wing roll (SPEC 3.8).** The landscape barrier of robot-83g from its upside-down basin "
            "to upright, with the preset's roll coupling and with the wings pitching only:",
            "",
            *rows,
            "",
            "The 'upside-down basin' is where the robot placed upside down with the wings already at "
            "theta_wing comes to rest, which for wide openings is a state pitched past vertical. "
            "Basins shallower than 10 um (facets of the sampled shell) are merged into their "
            "neighbours. The escape barrier and the ray estimate are in the JSON of "
            "`selfright landscape`.",
        ]
    )
    return section


SECTIONS.extend([("falling", _falling_section), ("landscape", _landscape_section)])


# ---------------------------------------------------------------------------------------------
# 3D simulation (SPEC 6)


def _simulation_section(out: Path, quick: bool) -> Section:
    import math

    import numpy as np

    from selfright import presets
    from selfright.report import figures
    from selfright.sim import rollout
    from selfright.sim.slow_opening import compare_slow_opening
    from selfright.trials.spec import TrialSpec, Variation

    name = "robot-83g"
    m = presets.get(name)
    presets.warn_mujoco_mismatch(presets.load(name))
    deg = math.pi / 180.0
    none = Variation.none()
    section = Section(title="3D dynamic simulation (SPEC 6)")

    def spec(theta: float, omega: float) -> TrialSpec:
        return TrialSpec(
            theta * deg, theta * deg, omega * deg, omega * deg, 0, none, theta / omega + 1.5
        )

    # Symmetric scan without variation (SPEC 8's starting values): outcome per cell.
    thetas = (40, 50, 55, 60, 70) if quick else tuple(range(40, 80, 5))
    omegas = (25, 125)
    scan = rollout.run_trials(m, [spec(t, w) for w in omegas for t in thetas], n_threads=2)
    cell = {
        (t, w): r for (w, t), r in zip([(w, t) for w in omegas for t in thetas], scan, strict=True)
    }
    rows = [
        "| theta_wing (deg) | " + " | ".join(f"{w} deg/s" for w in omegas) + " |",
        "|---|" + "---|" * len(omegas),
    ]
    for t in thetas:
        cells = []
        for w in omegas:
            mt = cell[(t, w)].metrics
            extra = (
                f", t_right {mt.t_right:.2f} s"
                if mt.t_right is not None
                else f", rests at theta_body {math.degrees(mt.theta_body_final):.0f} deg"
            )
            cells.append(f"{mt.outcome}{extra}")
        rows.append(f"| {t} | " + " | ".join(cells) + " |")
    boundary = {
        w: next((t for t in thetas if cell[(t, w)].metrics.outcome == "success"), None)
        for w in omegas
    }

    # Fig. 3c: theta_body(t) at a few wing angles, 75 deg/s.
    fig_thetas = (40, 55, 70) if quick else (40, 50, 55, 60, 70)
    fig_trials = rollout.run_trials(m, [spec(t, 75) for t in fig_thetas], n_threads=2)
    figures.save(
        figures.theta_body_series([r.series for r in fig_trials], [f"{t} deg" for t in fig_thetas]),
        out / "fig3c_theta_body.png",
    )
    section.figures.append(
        (
            "fig3c_theta_body.png",
            f"theta_body(t), {name}, symmetric opening at 75 deg/s, no variation (Fig. 3c)",
        )
    )

    # Servo tracking and power of a righting trial; its rendered frame strip.
    right = rollout.run_trials(m, [spec(60, 125)])[0]
    opening = (right.series.t >= right.series.t_open_start) & (
        right.series.t <= right.series.t_open_end
    )
    lag = float(np.max(right.wing_command[opening] - right.wing_angle[opening]))
    torque = float(np.max(np.abs(right.torque)))
    strip = _frame_strip(out, m, right, f"{name}, 60 deg at 125 deg/s")
    strip_note = ""
    if isinstance(strip, str):
        strip_note = f"\n\n**No frame strip of this trial:** {strip}."
    else:
        section.figures.append(strip)

    # Very slow openings against the planar quasi-static analysis.
    res = 2.5 * deg if quick else 1.0 * deg
    slow = {
        k: compare_slow_opening(
            m.replace(roll_per_pitch=k),
            resolution=res,
            theta_min=(45 if quick else 20) * deg,
            n_threads=2,
        )
        for k in (m.roll_per_pitch, 0.0)
    }

    def fmt(x: float | None) -> str:
        return "none up to 75 deg" if x is None else f"{math.degrees(x):.1f} deg"

    slow_rows = [
        "| roll_per_pitch | simulation, smallest righting theta_wing at 5 deg/s "
        "| wing angle at vertical (opening to 75 deg) | planar theta_req (pitch only) |",
        "|---|---|---|---|",
    ]
    for k, c in slow.items():
        slow_rows.append(
            f"| {k:g} | {fmt(c.theta_sim)} | {fmt(c.theta_vertical)} "
            f"| {fmt(c.theta_planar) if c.theta_planar is not None else 'never'} |"
        )

    failed = [r for r in scan if r.metrics.outcome == "failure"]
    failed_text = ""
    if failed:
        parts = ("the body", "the left wing", "the right wing")
        touching = sorted(
            {
                " and ".join(p for p, c in zip(parts, r.contact[-1], strict=True) if c)
                for r in failed
            }
        )
        finals = [math.degrees(r.metrics.theta_body_final) for r in failed]
        failed_text = (
            f"Failed trials come to rest touching the ground with "
            f"{' or '.join(touching)}, at theta_body {min(finals):.0f} to "
            f"{max(finals):.0f} deg: still pitched back, not near vertical "
            "(0 deg) as the study describes its failed trials."
        )

    settled = rollout.settle(m)
    from selfright.trials.analysis import theta_body

    theta0 = math.degrees(float(theta_body(settled.state[4:8][None])[0]))
    section.text = "\n".join(
        [
            "The robot is a MuJoCo model generated from the morphology (`selfright export-mjcf`): "
            "the body box with a free joint, two wings made of the convex hulls of their half-shell "
            "points on a pitch hinge and a roll hinge coupled by an equality constraint, thin-shell "
            "inertias, position servos with torque limits and hinge damping, contacts with the "
            "ground only. Time step 1 ms, implicitfast integrator, Newton solver, elliptic friction "
            "cone. Each trial settles upside down (damped release, then free), opens the wings with "
            "a trapezoidal command and runs until at rest or its time limit; batches run through "
            "`mujoco.rollout`.",
            "",
            f"Settled pose of {name}: theta_body = {theta0:.1f} deg (the study's trials started near "
            "-80 deg). Servo tracking at 60 deg and 125 deg/s: largest lag behind the command "
            f"{math.degrees(lag):.2f} deg, largest torque {torque:.3f} N m of the "
            f"{m.servo_torque_max:g} N m limit; mean positive power over the opening "
            f"{right.metrics.mean_power * 1e3:.0f} mW.{strip_note}",
            "",
            f"**Symmetric scan without variation** ({name}, SPEC 8 starting values). SPEC 8's "
            "exploration found righting from about 55 deg at 25 deg/s and about 48 deg at "
            "125 deg/s; this model:",
            "",
            *rows,
            "",
            failed_text,
            "",
            "**Slow opening against the planar analysis (SPEC 3.8).** The planar section carries "
            "no roll; the simulation has the full 3D shape:",
            "",
            *slow_rows,
            "",
            f"Resolution of the simulated boundary: {math.degrees(res):g} deg.",
        ]
    )
    for w in omegas:
        b = boundary[w]
        section.headlines.append(
            Headline(
                f"simulated righting boundary, {name}, {w} deg/s, no variation",
                "none up to 75 deg"
                if b is None
                else f"rights from {b} deg (grid {thetas[0]}...{thetas[-1]} deg)",
                f"selfright simulate --preset {name} --theta-wing-deg {b or 75} "
                f"--omega-wing-deg-s {w} --no-variation --json",
            )
        )
    for k, c in slow.items():
        source = (
            f"--preset {name}"
            if k == m.roll_per_pitch
            else f"--morphology FILE.toml (from `selfright presets --export {name}` with "
            f"roll_per_pitch = {k:g})"
        )
        theta_cmd = math.degrees(c.theta_sim) if c.theta_sim is not None else 75.0
        section.headlines.append(
            Headline(
                f"slowest opening (5 deg/s): smallest righting theta_wing, {name}, "
                f"roll_per_pitch = {k:g} (planar theta_req {fmt(c.theta_planar)})",
                fmt(c.theta_sim),
                f"selfright simulate {source} --theta-wing-deg {theta_cmd:.3g} "
                f"--omega-wing-deg-s 5 --duration-s {theta_cmd / 5 + 1.5:.3g} --no-variation --json",
            )
        )
    for w in omegas:
        r = cell[(60, w)] if (60, w) in cell else None
        if r is not None and r.metrics.mean_power is not None:
            section.headlines.append(
                Headline(
                    f"opening power (simulation), {name}, 60 deg at {w} deg/s",
                    f"mean positive {r.metrics.mean_power * 1e3:.3g} mW",
                    f"selfright simulate --preset {name} --theta-wing-deg 60 --omega-wing-deg-s {w} "
                    "--no-variation --json",
                )
            )
    return section


SECTIONS.append(("simulation", _simulation_section))


def _frame_strip(out: Path, m: Morphology, trial: TrialResult, label: str) -> tuple[str, str] | str:
    """Render six frames of ``trial`` into ``out/sim_frames.png``.

    Returns
    -------
    (str, str) or str
        The figure's (file name, caption), the caption naming the OpenGL backend; or, where
        nothing can be rendered, the one-line reason, which the report prints instead.
    """
    import numpy as np

    from selfright.sim import render

    times = np.linspace(0.0, float(trial.series.t[-1]), 6)
    try:
        frames = render.render_frames(m, trial, times, width=320, height=240)
        render.write_png(out / "sim_frames.png", render.frame_strip(frames))
        backend = render.gl_backend()
    except render.RenderError as exc:
        return str(exc)
    caption = (
        f"Rendered frames of a righting trial, {label}, at t = "
        + ", ".join(f"{t:.2f}" for t in times)
        + f" s (OpenGL backend {backend})"
    )
    return "sim_frames.png", caption


# ---------------------------------------------------------------------------------------------
# Experiments (SPEC 8)

SWEEP_RUNS = (
    # (experiment, preset); --quick runs one trial per cell and a coarser asymmetric grid
    ("symmetric", "robot-83g"),
    ("symmetric", "robot-100g"),
    ("asymmetric", "robot-100g"),
)


def p_right_boundary(summary: object) -> dict[float, float | None]:
    """The smallest theta_wing (rad) from which a symmetric sweep always rights, per omega_wing.

    For each omega_wing, the smallest grid theta_wing such that P_right >= 0.5 there and at
    every larger theta_wing of the grid; None where no such theta exists.
    """
    thetas, omegas, p = summary.grid("p_right")  # type: ignore[attr-defined]
    out: dict[float, float | None] = {}
    for j, w in enumerate(omegas):
        ok = p[:, j] >= 0.5
        b = None
        for i in range(len(thetas) - 1, -1, -1):
            if not ok[i]:
                break
            b = float(thetas[i])
        out[float(w)] = b
    return out


def _sweep_section(out: Path, quick: bool) -> Section:
    import math

    import numpy as np
    import pyarrow.compute as pc

    from selfright import presets
    from selfright.experiments import protocols as experiments
    from selfright.experiments import runners
    from selfright.models import landscape
    from selfright.report import figures

    section = Section(title="Experiments on the simulation (SPEC 8)")
    deg = math.pi / 180.0
    notes = []
    for experiment, name in SWEEP_RUNS:
        m = presets.get(name)
        presets.warn_mujoco_mismatch(presets.load(name))
        options: dict[str, object] = {}
        if quick:
            options["trials_per_cell"] = 1
            if experiment == "asymmetric":
                options["theta_left"] = options["theta_right"] = tuple(
                    x * deg for x in (25.0, 40.0, 55.0, 70.0)
                )
        config = experiments.get(experiment, m, **options)
        folder = out / "sweeps" / f"{experiment}-{name}"
        result = runners.run_sweep(config, folder, runners.LocalRunner(workers=2))
        s = result.summary
        cmd = (
            f"selfright sweep {experiment} --preset {name} --trials {s.trials_per_cell} "
            f"--out sweeps/{experiment}-{name} --json"
        )
        stem = f"{experiment}_{name}"
        if experiment == "symmetric":
            plots = [
                (figures.sweep_p_right_map, "p_right", "P_right (Figs. 4a, 5a)"),
                (figures.sweep_t_right_map, "t_right", "mean t_right (Figs. 4b, 5b)"),
                (
                    figures.sweep_rise_fall,
                    "rise_fall",
                    "t_rise and t_fall against omega_wing (Figs. 4c-d, 5c-d)",
                ),
                (figures.sweep_outcome_counts, "outcomes", "outcome counts"),
            ]
        else:
            x0, x1, beta = s.grid("beta_mean")
            dz = np.full(beta.shape, np.nan)
            finite = np.isfinite(beta)
            if finite.any():
                hb = landscape.heading_barrier(0.18, 0.13, 0.03, beta[finite])
                dz[finite] = hb.dz
            plots = [
                (figures.sweep_p_right_map, "p_right", "P_right (Fig. 10b)"),
                (figures.sweep_beta_map, "beta", "mean heading change beta (Fig. 12c)"),
                (
                    lambda summ, dz=dz: figures.sweep_dz_map(summ, dz),
                    "dz",
                    "dz of the ellipsoid heading model at the mean beta (Fig. 11c)",
                ),
                (figures.sweep_outcome_counts, "outcomes", "outcome counts"),
            ]
        for fn, tag, caption in plots:
            fname = f"{stem}_{tag}.png"
            figures.save(fn(s), out / fname)
            section.figures.append((fname, f"{caption}, {experiment} protocol, {name}"))
        table = result.table
        if experiment == "symmetric":
            for w, b in p_right_boundary(s).items():
                if math.isclose(w, 25 * deg) or math.isclose(w, 125 * deg):
                    section.headlines.append(
                        Headline(
                            f"P_right boundary, symmetric, {name}, {w / deg:.0f} deg/s",
                            "never rights on the grid"
                            if b is None
                            else f"rights from {b / deg:.0f} deg",
                            cmd,
                        )
                    )
            if name == "robot-83g":
                for w in (25.0, 125.0):
                    rows = pc.equal(table["omega_left_deg_s"], w)
                    power = pc.mean(pc.filter(table["mean_power_W"], rows)).as_py()
                    section.headlines.append(
                        Headline(
                            f"mean actuator power during opening, {name}, {w:g} deg/s "
                            "(mean over the theta_wing grid)",
                            "n/a" if power is None else f"{power * 1e3:.3g} mW",
                            cmd,
                        )
                    )
        else:
            x0, x1, p = s.grid("p_right")
            _, _, beta = s.grid("beta_mean")
            small = np.logical_and.outer(x0 <= 40 * deg + 1e-9, x1 <= 40 * deg + 1e-9)
            large = np.logical_and.outer(x0 >= 55 * deg - 1e-9, x1 >= 55 * deg - 1e-9)
            for label, mask in (
                ("small openings (both <= 40 deg)", small),
                ("large openings (both >= 55 deg)", large),
            ):
                pm = float(np.nanmean(p[mask])) if np.isfinite(p[mask]).any() else math.nan
                bm = (
                    float(np.nanmean(beta[mask])) / deg
                    if np.isfinite(beta[mask]).any()
                    else math.nan
                )
                section.headlines.append(
                    Headline(
                        f"asymmetric {name}, {label}: mean P_right, mean beta",
                        f"{pm:.2f}, " + ("n/a" if math.isnan(bm) else f"{bm:.0f} deg"),
                        cmd,
                    )
                )
        errors = s.values("outcome:error").sum()
        notes.append(
            f"- {experiment}, {name}: {config.n_trials} trials "
            f"({s.trials_per_cell} per cell), {int(errors)} errors, "
            f"{result.wall_time:.1f} s on 2 threads."
        )
    section.text = (
        "Each sweep is stored under `sweeps/` as `trials.parquet` (one row per trial, with its "
        "seed, the MuJoCo release and the model hash) and `summary.json`.\n\n"
        + "\n".join(notes)
        + "\n\n"
        + _calibration_text(quick)
    )
    return section


def _calibration_text(quick: bool) -> str:
    """SPEC 8's observations of the robot, checked on the calibrated robot-83g."""
    from selfright import presets
    from selfright.calibration import calibrate

    m = presets.get("robot-83g")
    trials = 1 if quick else 3
    ev = calibrate.evaluate(
        m, presets.variation("robot-83g"), trials_per_cell=trials, root_seed=0, n_threads=2
    )
    fitted = [p.name for p in calibrate.PARAMETERS]
    return "\n".join(
        [
            "### Calibration of robot-83g (SPEC 8)",
            "",
            f"The fitted parameters ({', '.join(fitted)}) are stored in the preset file "
            "`selfright/presets/robot-83g.toml`, each marked `fitted`; they were fitted by `selfright calibrate` (budget 192, seed 0) on independent trials (root seed "
            "1). robot-100g shares them. Every other value is a prediction. The table checks every "
            f"observation of the physical robot on the symmetric protocol ({trials} trial(s) per "
            "cell, root seed 0); a row that is not met is a disagreement of the model with the "
            "robot, reported as it is.",
            "",
            calibrate.format_table(ev.observations()),
            "",
            f"Observation misfit J_obs = {ev.misfit:.4g} (0 when every weighted observation is met).",
        ]
    )


SECTIONS.append(("experiments", _sweep_section))
