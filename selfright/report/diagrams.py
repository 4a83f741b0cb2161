"""Labelled drawings of the conventions and of a morphology, for docs/conventions.md and
docs/morphology.md.

The drawings are made from the package's own geometry (:mod:`selfright.geometry.shape`) and
angle conventions (:mod:`selfright.geometry.orientation`), so that they show what the models
compute and cannot drift from it: the documentation site draws them when it is built. Like
:mod:`selfright.report.figures`, each function returns a matplotlib
:class:`~matplotlib.figure.Figure`; lengths are drawn in cm and angles labelled in degrees.
"""

from __future__ import annotations

import math
from typing import Any

import matplotlib

matplotlib.use("Agg")

import numpy as np  # noqa: E402
from matplotlib.axes import Axes  # noqa: E402
from matplotlib.figure import Figure  # noqa: E402
from matplotlib.patches import Arc  # noqa: E402

from selfright.geometry.morphology import Morphology  # noqa: E402
from selfright.geometry.orientation import (  # noqa: E402
    heading,
    rot_z,
    sagittal_up,
    theta_body_from_pitch_roll,
)
from selfright.geometry.shape import sagittal_section, shell_surface, total_com  # noqa: E402

CM = 100.0  # drawing units per metre
_ARROW = {"arrowstyle": "->", "lw": 1.4}
_DIM = {"arrowstyle": "<->", "lw": 0.9, "color": "0.25"}


def _wing_outline(m: Morphology, theta_wing: float) -> np.ndarray:
    """The sagittal wing outline (cm, body x-z) opened by ``theta_wing`` (rad) about the hinge.

    The planar rotation of docs/planar.md: a positive angle lifts the wing's rear end.
    """
    sec = sagittal_section(m)
    c, s = math.cos(theta_wing), math.sin(theta_wing)
    rel = sec.wing - sec.hinge
    turned = np.column_stack([rel[:, 0] * c + rel[:, 1] * s, -rel[:, 0] * s + rel[:, 1] * c])
    return (turned + sec.hinge) * CM


def _closed(points: np.ndarray) -> np.ndarray:
    return np.vstack([points, points[:1]])


def _to_world(points: np.ndarray, theta_body: float) -> np.ndarray:
    """Body (x, z) points to world (X, Z) at planar pitch ``theta_body`` (rad)."""
    up = sagittal_up(theta_body)  # world Z seen in B
    across = np.array([up[1], -up[0]])  # world X seen in B
    return np.column_stack([points @ across, points @ up])


def _body_frame_panel(ax: Axes, m: Morphology, theta_wing: float) -> None:
    sec = sagittal_section(m)
    ax.fill(*_closed(sec.body * CM).T, color="tab:orange", alpha=0.35, label="body box")
    ax.plot(*_wing_outline(m, 0.0).T, color="tab:blue", ls="--", lw=1.0, label="wing, folded")
    ax.plot(*_wing_outline(m, theta_wing).T, color="tab:blue", lw=1.6, label="wing, opened")
    hx, hz = sec.hinge * CM
    ax.plot(hx, hz, "ko", ms=4)
    r = 0.35 * m.L * CM
    ax.add_patch(Arc((hx, hz), 2 * r, 2 * r, theta1=180.0 - math.degrees(theta_wing), theta2=180.0))
    mid = math.pi - theta_wing / 2.0
    ax.text(hx + 1.1 * r * math.cos(mid), hz + 1.1 * r * math.sin(mid), "theta_wing", ha="right")
    ax.text(hx + 0.4, hz, "hinge", fontsize=8, va="center")
    arrow = 0.2 * m.L * CM
    ax.annotate("", (arrow, 0.0), (0.0, 0.0), arrowprops=_ARROW)
    ax.text(arrow + 0.3, 0.0, "x_B\n(anterior)", fontsize=8, va="center")
    ax.annotate("", (0.0, arrow), (0.0, 0.0), arrowprops=_ARROW)
    ax.text(-0.3, arrow + 0.3, "z_B (dorsal)", fontsize=8, ha="right")
    ax.text(0.3, -0.8, "origin of B; y_B out of the page (left)", fontsize=7)
    ax.set_xlim(-m.D * CM - 1.0, 0.45 * m.L * CM)
    ax.set_ylim(-2.0, max(_wing_outline(m, theta_wing)[:, 1].max(), arrow) + 1.0)
    ax.set_title("Body frame B and the wing angle")
    ax.legend(loc="lower left", fontsize=7)


def _theta_body_panel(ax: Axes, m: Morphology) -> None:
    sec = sagittal_section(m)
    poses = ((-90.0, "upside down"), (0.0, "on its head"), (90.0, "upright"))
    left = 0.0
    for deg, label in poses:
        th = math.radians(deg)
        body = _to_world(sec.body * CM, th)
        wing = _to_world(_wing_outline(m, 0.0), th)
        both = np.vstack([body, wing])
        shift = np.array([left - both[:, 0].min(), -both[:, 1].min()])
        left += np.ptp(both[:, 0]) + 0.25 * m.L * CM
        ax.fill(*_closed(body + shift).T, color="tab:orange", alpha=0.35)
        ax.plot(*(wing + shift).T, color="tab:blue", lw=1.4)
        nose = _to_world(np.array([[0.0, 0.0], [0.15 * m.L * CM, 0.0]]), th) + shift
        ax.annotate("", nose[1], nose[0], arrowprops=_ARROW)
        top = max((body + shift)[:, 1].max(), (wing + shift)[:, 1].max())
        ax.text(
            shift[0] + wing[:, 0].mean(),
            top + 1.0,
            f"{deg:+.0f} deg\n{label}".replace("+0 ", "0 "),
            ha="center",
        )
    ax.axhline(0.0, color="0.3", lw=1.0)
    ax.text(0.0, -2.0, "ground Z = 0; arrows: x_B (the nose)", fontsize=8)
    ax.set_ylim(-3.0, 0.75 * m.L * CM + 3.0)
    ax.set_xlim(-1.0, left)
    ax.set_title("theta_body (planar), in the world frame")


def _landscape_panel(ax: Axes, fig: Figure) -> None:
    deg = np.linspace(-180.0, 180.0, 181)
    pitch, roll = np.meshgrid(np.radians(deg), np.radians(deg), indexing="ij")
    theta = np.degrees(theta_body_from_pitch_roll(pitch, roll))
    mesh = ax.pcolormesh(
        deg, deg, theta.T, cmap="twilight_shifted", vmin=-180.0, vmax=180.0, shading="nearest"
    )
    fig.colorbar(mesh, ax=ax, label="theta_body (deg)")
    marks = (
        ((0.0, 0.0), "upright", (5.0, 8.0)),
        ((180.0, 180.0), "upright (copy)", (95.0, 160.0)),
        ((0.0, 180.0), "upside down", (5.0, 160.0)),
        ((180.0, 0.0), "upside down\n(copy)", (120.0, 12.0)),
    )
    for (p, r), label, at in marks:
        for pp, rr in {(p, r), (p, -r), (-p, r), (-p, -r)}:
            ax.plot(pp, rr, "ko", ms=4)
        ax.text(*at, label, fontsize=8)
    for p, label in ((90.0, "on its head (any roll)"), (-90.0, "tail down (any roll)")):
        ax.axvline(p, color="k", lw=0.8, ls="--")
        ax.text(p + 3.0, -170.0, label, fontsize=8, rotation=90)
    ax.set_xlabel("pitch p (deg)")
    ax.set_ylabel("roll r (deg)")
    ax.set_title("Landscape state (p, r): R = R_y(p) R_x(r)")


def _heading_panel(ax: Axes, m: Morphology, yaw: float) -> None:
    R = rot_z(yaw)
    rim = shell_surface(m, "left", np.linspace(0.0, math.pi, 60), np.array([0.0]))[:, 0]
    outline = np.vstack([rim, rim[::-1] * np.array([1.0, -1.0, 1.0])]) * CM
    outline[:, 0] -= (m.L / 2.0 - m.D) * CM  # centre the shell on the origin
    top = outline @ R.T
    ax.fill(top[:, 0], top[:, 1], color="tab:blue", alpha=0.25)
    x_b = R @ np.array([0.6 * m.L * CM, 0.0, 0.0])
    ax.annotate("", x_b[:2], (0.0, 0.0), arrowprops=_ARROW)
    ax.text(x_b[0], x_b[1] + 0.6, "x_B projected", fontsize=8)
    ax.annotate("", (0.6 * m.L * CM, 0.0), (0.0, 0.0), arrowprops={**_ARROW, "color": "0.5"})
    ax.text(0.62 * m.L * CM, 0.0, "X", color="0.4", va="center")
    ax.annotate("", (0.0, 0.4 * m.L * CM), (0.0, 0.0), arrowprops={**_ARROW, "color": "0.5"})
    ax.text(0.4, 0.4 * m.L * CM, "Y", color="0.4")
    psi_deg = math.degrees(float(heading(R)))
    ax.add_patch(Arc((0.0, 0.0), 0.7 * m.L * CM, 0.7 * m.L * CM, theta1=0.0, theta2=psi_deg))
    ax.text(0.38 * m.L * CM, 0.12 * m.L * CM, f"heading = {psi_deg:.0f} deg", fontsize=8)
    lim = 0.75 * m.L * CM
    ax.set_xlim(-lim, lim)
    ax.set_ylim(-lim, lim)
    ax.set_title("Heading: azimuth of x_B on the ground (top view)")


def conventions_figure(m: Morphology, theta_wing: float = math.radians(45.0)) -> Figure:
    """The frames and angle conventions of docs/conventions.md, drawn on ``m``'s shape.

    Four panels: the body frame B with the wing angle (``m``'s sagittal section, one wing
    state folded and one opened by ``theta_wing``); theta_body at -90, 0 and +90 deg in the
    world frame; the landscape's (pitch, roll) torus coloured by its theta_body
    (:func:`~selfright.geometry.orientation.theta_body_from_pitch_roll`), with upright, upside
    down and their second copies marked; and the heading in a top view.

    Parameters
    ----------
    m : Morphology
        The robot to draw.
    theta_wing : float
        The opening (rad) drawn in the first panel.

    Returns
    -------
    Figure
    """
    fig = Figure(figsize=(12.0, 9.0), layout="constrained")
    axes = fig.subplots(2, 2)
    _body_frame_panel(axes[0, 0], m, theta_wing)
    _theta_body_panel(axes[0, 1], m)
    _landscape_panel(axes[1, 0], fig)
    _heading_panel(axes[1, 1], m, math.radians(30.0))
    for ax in (axes[0, 0], axes[0, 1], axes[1, 1]):
        ax.set_aspect("equal")
        ax.set_xlabel("cm")
    axes[1, 0].set_aspect("equal")
    return fig


PITCH_ROLL_POSES = (-90.0, -45.0, 0.0, 45.0, 90.0)
"""The pitches (deg) of the sagittal states that :func:`pitch_roll_figure` draws, at roll 0
and at roll 180 deg."""


def _pose_panel(ax: Axes, m: Morphology, pitch_deg: float, roll_deg: float) -> None:
    """The side view of the landscape state (pitch, roll) (deg, sagittal: roll 0 or 180) in
    the world frame, resting on the ground, titled with the state and its theta_body."""
    theta = float(theta_body_from_pitch_roll(math.radians(pitch_deg), math.radians(roll_deg)))
    sec = sagittal_section(m)
    body, wing = _to_world(sec.body * CM, theta), _to_world(_wing_outline(m, 0.0), theta)
    both = np.vstack([body, wing])
    shift = np.array([-(both[:, 0].max() + both[:, 0].min()) / 2.0, -both[:, 1].min()])
    ax.fill(*_closed(body + shift).T, color="tab:orange", alpha=0.45)
    ax.plot(*_closed(body + shift).T, color="tab:orange", lw=0.8)
    ax.plot(*(wing + shift).T, color="tab:blue", lw=1.5)
    nose = _to_world(np.array([[0.0, 0.0], [0.25 * m.L * CM, 0.0]]), theta) + shift
    ax.annotate("", nose[1], nose[0], arrowprops=_ARROW)
    half = 0.75 * m.L * CM
    ax.axhline(0.0, color="0.3", lw=1.0)
    ax.set(xlim=(-half, half), ylim=(-0.45 * half, 1.6 * half), xticks=[], yticks=[])
    ax.set_aspect("equal")
    shown = f"{math.degrees(theta):+.0f}" if abs(math.degrees(theta)) >= 0.5 else "0"
    ax.set_title(f"(p, r) = ({pitch_deg:.0f}, {roll_deg:.0f})\ntheta_body = {shown}", fontsize=8)


def pitch_roll_figure(m: Morphology) -> Figure:
    """How the landscape's (pitch, roll) relates to theta_body (docs/conventions.md).

    Left: the (pitch, roll) torus coloured by theta_body
    (:func:`~selfright.geometry.orientation.theta_body_from_pitch_roll`), with its two
    sagittal lines, roll 0 (theta_body = 90 - p) and roll +-180 deg (theta_body = p - 90), and
    the states drawn on the right marked. Right: ``m``'s side view at each of those states
    (:data:`PITCH_ROLL_POSES` at roll 0 and at roll 180 deg), its nose arrowed.

    Parameters
    ----------
    m : Morphology
        The robot to draw.

    Returns
    -------
    Figure
    """
    fig = Figure(figsize=(13.0, 5.2), layout="constrained")
    halves: Any = fig.subfigures(1, 2, width_ratios=[1.0, 1.55])
    left, right = halves[0], halves[1]
    ax = left.subplots()
    deg = np.linspace(-180.0, 180.0, 181)
    pitch, roll = np.meshgrid(np.radians(deg), np.radians(deg), indexing="ij")
    theta = np.degrees(theta_body_from_pitch_roll(pitch, roll))
    mesh = ax.pcolormesh(
        deg, deg, theta.T, cmap="twilight_shifted", vmin=-180.0, vmax=180.0, shading="nearest"
    )
    left.colorbar(mesh, ax=ax, label="theta_body (deg)", shrink=0.75)
    for r, colour, text in (
        (0.0, "k", "roll 0: theta_body = 90 - pitch"),
        (177.0, "k", "roll +-180: theta_body = pitch - 90"),
        (-177.0, "k", None),
    ):
        ax.axhline(r, color=colour, lw=2.0)
        if text:
            ax.text(-172.0, r - 8.0, text, fontsize=8, va="top", color="white" if r else "k")
    for p in PITCH_ROLL_POSES:
        for r in (0.0, 177.0):
            ax.plot(p, r, "o", ms=6, mfc="white", mec="k")
    ax.set(xlim=(-180.0, 180.0), ylim=(-180.0, 180.0), xticks=np.arange(-180, 181, 90))
    ax.set_yticks(np.arange(-180, 181, 45))
    ax.set_aspect("equal")
    ax.set_xlabel("pitch p (deg)")
    ax.set_ylabel("roll r (deg)")
    ax.set_title("(p, r), R = R_y(p) R_x(r), coloured by theta_body", fontsize=9)
    poses = right.subplots(2, len(PITCH_ROLL_POSES))
    for row, roll_deg in zip(poses, (0.0, 180.0), strict=True):
        for pose_ax, pitch_deg in zip(row, PITCH_ROLL_POSES, strict=True):
            _pose_panel(pose_ax, m, pitch_deg, roll_deg)
    right.suptitle("The same states as side views (arrow: the nose, x_B)", fontsize=9)
    return fig


def _dimension(ax: Axes, a: tuple[float, float], b: tuple[float, float], label: str) -> None:
    """A dimension line from ``a`` to ``b`` (cm) with ``label`` at its middle."""
    ax.annotate("", b, a, arrowprops=_DIM)
    mid = ((a[0] + b[0]) / 2.0, (a[1] + b[1]) / 2.0)
    ax.text(*mid, label, fontsize=8, ha="center", va="bottom", color="0.15", backgroundcolor="w")


def _side_panel(ax: Axes, m: Morphology) -> None:
    sec = sagittal_section(m)
    xc, a, c, zr = (m.L / 2.0 - m.D) * CM, m.L / 2.0 * CM, m.eps * m.L * CM, m.z_rim * CM
    t = np.linspace(0.0, math.pi, 200)
    ax.plot(xc + a * np.cos(t), zr + c * np.sin(t), color="0.6", ls=":", lw=1.0)
    ax.fill(*_closed(sec.body * CM).T, color="tab:orange", alpha=0.35, label="body box")
    ax.plot(*(sec.wing * CM).T, color="tab:blue", lw=1.6, label="shell (both wings)")
    ax.axhline(zr, color="tab:blue", lw=0.6, ls="--")
    ax.axvline(0.0, color="0.5", lw=0.6, ls="--")
    com = total_com(m, 0.0, 0.0) * CM
    hinge = sec.hinge * CM
    ax.plot(*hinge, "ks", ms=5, label="hinge (x_hinge, z_hinge)")
    ax.plot(*(sec.com_body * CM), "o", color="tab:orange", ms=6, label="body CoM")
    ax.plot(com[0], com[2], "kx", ms=8, mew=2, label="CoM, wings folded")
    low = min(0.0, zr) - 1.5
    _dimension(ax, (-m.l_body * CM, low), (0.0, low), "l_body")
    _dimension(ax, (-m.D * CM, low - 1.5), (0.0, low - 1.5), "D")
    _dimension(ax, (xc - a, low - 3.0), (xc + a, low - 3.0), "L (ellipsoid)")
    _dimension(ax, (xc, zr), (xc, zr + c), "eps L")
    _dimension(ax, (-m.l_body * CM - 1.0, 0.0), (-m.l_body * CM - 1.0, m.h_body * CM), "h_body")
    ax.text(xc + a + 0.3, zr, "z_rim", fontsize=8, va="center", color="tab:blue")
    ax.text(0.2, zr + c + 0.5, "cut at x = 0", fontsize=8, color="0.4")
    ax.set_xlim(xc - a - 1.5, max(xc + a, hinge[0]) + 2.5)
    ax.set_ylim(low - 4.5, max(zr + c, hinge[1]) + 2.0)
    ax.set_title(f"Side view (x-z plane of B), {m.name}")
    ax.set_xlabel("x (cm, anterior)")
    ax.set_ylabel("z (cm, dorsal)")
    ax.legend(loc="upper left", bbox_to_anchor=(0.0, -0.18), ncols=3, fontsize=7)


def _top_panel(ax: Axes, m: Morphology) -> None:
    psi = np.linspace(0.0, math.pi, 200)
    rim = shell_surface(m, "left", psi, np.array([0.0]))[:, 0] * CM
    for sgn, colour, label in ((1.0, "tab:blue", "left wing (y > 0)"), (-1.0, "tab:cyan", "right")):
        keep = rim[:, 0] <= 1e-9
        ax.plot(rim[keep, 0], sgn * rim[keep, 1], color=colour, lw=1.6, label=label)
        ax.plot(rim[~keep, 0], sgn * rim[~keep, 1], color="0.6", ls=":", lw=1.0)
    lb, wb = m.l_body * CM, m.w_body * CM
    box = np.array([[-lb, -wb / 2], [0.0, -wb / 2], [0.0, wb / 2], [-lb, wb / 2]])
    ax.fill(*_closed(box).T, color="tab:orange", alpha=0.35, label="body box")
    ax.axhline(0.0, color="0.5", lw=0.6, ls="--")
    xc = (m.L / 2.0 - m.D) * CM
    _dimension(ax, (xc, -m.W / 2 * CM), (xc, m.W / 2 * CM), "W")
    _dimension(ax, (-lb - 1.0, -wb / 2), (-lb - 1.0, wb / 2), "w_body")
    if m.roll_axis_y:
        y = m.roll_axis_y * CM
        ax.plot([m.x_hinge * CM - 4.0, m.x_hinge * CM + 1.0], [y, y], color="k", lw=0.8)
        ax.text(m.x_hinge * CM + 1.2, y, "roll axis (y = roll_axis_y)", fontsize=7, va="center")
    ax.set_title("Top view (x-y plane of B)")
    ax.set_xlabel("x (cm, anterior)")
    ax.set_ylabel("y (cm, left)")
    ax.set_xlim(-m.D * CM - 2.0, (m.L - m.D) * CM + 1.0)
    ax.legend(loc="upper left", bbox_to_anchor=(0.0, -0.12), ncols=3, fontsize=7)


def morphology_figure(m: Morphology) -> Figure:
    """A labelled drawing of ``m``'s morphology fields (docs/morphology.md).

    A side view (the sagittal section: body box, shell, the full ellipsoid dotted, the rim
    plane ``z_rim``, the hinge, the body CoM and the robot's CoM with the wings folded) with
    the lengths ``l_body``, ``h_body``, ``D``, ``L`` and ``eps * L``, and a top view with
    ``W``, ``w_body`` and the wings' roll axis.

    Parameters
    ----------
    m : Morphology
        The robot to draw.

    Returns
    -------
    Figure
    """
    fig = Figure(figsize=(9.0, 10.0), layout="constrained")
    side, top = fig.subplots(2, 1)
    _side_panel(side, m)
    _top_panel(top, m)
    for ax in (side, top):
        ax.set_aspect("equal")
    return fig
