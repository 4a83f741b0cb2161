"""A plain-Python reference of the planar quasi-static analysis (docs/planar.md).

It shares nothing with :mod:`selfright.planar` but the definitions: per wing angle and per point
it loops in plain Python (``math``, lists), with its own hull (Andrew's monotone chain in the
ordinary (x, z) lexicographic order), its own rotation, its own contact test (every outline
point within a tolerance of the resting line) and its own barrier formula (over every point, not
only the hull's local maxima). The fast code must agree with it to 1e-9; the benchmark times it.

The tolerances are the documented ones of :mod:`selfright.planar`, written out again here.
"""

from __future__ import annotations

import math

TOL_CROSS = 1e-12  # collinear hull points: |cross| <= TOL_CROSS * scale^2
TOL_LINE = 1e-9  # a point lies on a resting line: distance <= TOL_LINE * scale
TOL_FOOT = 1e-12  # the CoM's foot is strictly inside an edge: s in (TOL_FOOT, 1 - TOL_FOOT)
TOL_ANGLE = 1e-12  # rad, angular distances this close to 2 pi count as 0
TWO_PI = 2.0 * math.pi
CONTACTS = ("wing", "body", "body+wing")


def monotone_chain(pts: list[tuple[float, float]], tol: float) -> list[int]:
    """Indices of the convex hull's vertices, counter-clockwise, collinear points dropped."""
    order = sorted(range(len(pts)), key=lambda i: (pts[i][0], pts[i][1], i))

    def cross(o: int, a: int, b: int) -> float:
        return (pts[a][0] - pts[o][0]) * (pts[b][1] - pts[o][1]) - (pts[a][1] - pts[o][1]) * (
            pts[b][0] - pts[o][0]
        )

    lower: list[int] = []
    for i in order:
        while len(lower) >= 2 and cross(lower[-2], lower[-1], i) <= tol:
            lower.pop()
        lower.append(i)
    upper: list[int] = []
    for i in reversed(order):
        while len(upper) >= 2 and cross(upper[-2], upper[-1], i) <= tol:
            upper.pop()
        upper.append(i)
    return lower[:-1] + upper[:-1]


def outline_points(section, theta_wing: float) -> tuple[list, list, tuple[float, float]]:
    """Body points, rotated wing points and the whole robot's CoM at ``theta_wing``."""
    hx, hz = float(section.hinge[0]), float(section.hinge[1])
    c, s = math.cos(theta_wing), math.sin(theta_wing)

    def rot(x: float, z: float) -> tuple[float, float]:
        rx, rz = x - hx, z - hz
        return (hx + rx * c + rz * s, hz - rx * s + rz * c)

    body = [(float(x), float(z)) for x, z in section.body]
    wing = [rot(float(x), float(z)) for x, z in section.wing]
    wx, wz = rot(float(section.com_wing[0]), float(section.com_wing[1]))
    mb, mw = float(section.m_body), float(section.m_wings)
    m = mb + mw
    com = (
        (mb * float(section.com_body[0]) + mw * wx) / m,
        (mb * float(section.com_body[1]) + mw * wz) / m,
    )
    return body, wing, com


def height(pts: list, com: tuple[float, float], theta: float) -> float:
    """CoM height at body pitch ``theta``: max over points of u(theta) . (c - p)."""
    ux, uz = -math.cos(theta), math.sin(theta)
    return max(ux * (com[0] - x) + uz * (com[1] - z) for x, z in pts)


def stable_states(body: list, wing: list, com: tuple[float, float], scale: float) -> list[dict]:
    """Every hull edge on which the CoM's foot lies strictly inside, in hull order."""
    pts = body + wing
    hull = monotone_chain(pts, TOL_CROSS * scale * scale)
    tol_line = TOL_LINE * scale
    out = []
    for k in range(len(hull)):
        ax, az = pts[hull[k]]
        bx, bz = pts[hull[(k + 1) % len(hull)]]
        ex, ez = bx - ax, bz - az
        e2 = ex * ex + ez * ez
        s = ((com[0] - ax) * ex + (com[1] - az) * ez) / e2
        if not (TOL_FOOT < s < 1.0 - TOL_FOOT):
            continue
        el = math.sqrt(e2)
        nx, nz = ez / el, -ex / el  # outward normal of a counter-clockwise hull

        def on_line(p: tuple[float, float]) -> bool:
            return abs(nx * (p[0] - ax) + nz * (p[1] - az)) <= tol_line  # noqa: B023

        body_on = any(on_line(p) for p in body)
        wing_on = any(on_line(p) for p in wing)
        contact = 2 if (body_on and wing_on) else (1 if body_on else 0)
        out.append(
            {
                "theta": math.atan2(ex, ez),
                "height": nx * (ax - com[0]) + nz * (az - com[1]),
                "contact": contact,
                "upright": on_line(body[0]) and on_line(body[1]),
            }
        )
    return out


def analyse(section, theta_wing: list[float], dz_limit: float) -> dict:
    """The whole analysis over the wing-angle grid ``theta_wing`` (rad), in plain Python."""
    scale = float(section.L)
    theta_prev = -math.pi / 2.0
    righted = False
    out: dict[str, list] = {
        k: []
        for k in (
            "states",
            "theta_body",
            "com_height",
            "contact",
            "upright",
            "z_overturn",
            "z_right",
            "z_req",
            "dz",
        )
    }
    for t in theta_wing:
        body, wing, com = outline_points(section, t)
        pts = body + wing
        states = stable_states(body, wing, com, scale)
        out["states"].append(states)
        # Descend the CoM height from the previous orientation.
        ux, uz = -math.cos(theta_prev), math.sin(theta_prev)
        best, best_h = 0, -math.inf
        for i, (x, z) in enumerate(pts):
            h = ux * (com[0] - x) + uz * (com[1] - z)
            if h > best_h:
                best, best_h = i, h
        px, pz = pts[best]
        slope = math.sin(theta_prev) * (com[0] - px) + math.cos(theta_prev) * (com[1] - pz)
        direction = 1.0 if slope <= 0.0 else -1.0
        chosen, chosen_d = None, math.inf
        for st in states:
            d = (direction * (st["theta"] - theta_prev)) % TWO_PI
            if d > TWO_PI - TOL_ANGLE:
                d = 0.0
            if d < chosen_d:
                chosen, chosen_d = st, d
        theta_prev = chosen["theta"]
        z_over = chosen["height"]
        z_right = max(com[1] - z for _, z in pts)
        righted = righted or chosen["upright"]
        if not righted:
            a = chosen["theta"]
            span = (math.pi / 2.0 - a) % TWO_PI
            if span > TWO_PI - TOL_ANGLE:
                span = 0.0
            z_req = max(height(pts, com, a), z_right)
            for x, z in pts:
                vx, vz = com[0] - x, com[1] - z
                if (math.atan2(vz, -vx) - a) % TWO_PI <= span:
                    z_req = max(z_req, math.hypot(vx, vz))
        out["theta_body"].append(chosen["theta"])
        out["com_height"].append(z_over)
        out["contact"].append(chosen["contact"])
        out["upright"].append(chosen["upright"])
        out["z_right"].append(z_right)
        if righted:  # no overturned state is left, and no barrier
            out["z_overturn"].append(math.nan)
            out["z_req"].append(math.nan)
            out["dz"].append(0.0)
        else:
            out["z_overturn"].append(z_over)
            out["z_req"].append(z_req)
            out["dz"].append(z_req - z_over)
    theta_req = None
    for t, up in zip(theta_wing, out["upright"], strict=True):
        if up:
            theta_req = t
            break
    limited = [dz for t, dz in zip(theta_wing, out["dz"], strict=True) if t <= dz_limit + TOL_ANGLE]
    out["theta_req"] = theta_req  # type: ignore[assignment]
    out["dz_min"] = min(limited)  # type: ignore[assignment]
    out["dz_shell"] = out["dz"][0]  # type: ignore[assignment]
    return out
