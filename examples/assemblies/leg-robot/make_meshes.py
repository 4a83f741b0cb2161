"""Write the shell meshes of the leg-assisted winged robot (``leg-robot.toml``).

The robot is the lab's second self-righting robot (Othayoth & Li 2021, eLife 10:e60233,
"Propelling and perturbing appendages together facilitate strenuous ground self-righting").
Its head and two wings "were cut from two halves of a thin ellipsoidal shell thermo-formed
from 0.16-cm-thick polystyrene" (the paper's Materials and methods). This script draws that
shell from the published dimensions; nothing comes from the lab's own CAD files.

Frame and unit: millimetres, x anterior, y left, z dorsal (the toolkit's body frame), origin
at the centre of the ellipsoid.

Published facts used here (the paper's Table 2):
  * body length 2a = 260 mm, width 2b = 220 mm, thickness 2c = 43 mm.

Assumptions (not in the text; docs/leg-robot.md lists them all):
  * The shell is the dorsal half (z >= 0) of the ellipsoid with semi-axes a = 130, b = 110,
    c = 21.5 mm: the body's thickness 2c spans the dorsal shell and the ventral half, where the
    motors sit. (With the CoM at the centre this gives a pitch barrier m g (a - c) = 277 mJ and
    a roll barrier m g (b - c) = 226 mJ for the closed robot, close to the paper's 282 and 244 mJ.)
  * The head is the front of the shell, cut across at x = x_cut; the wings are the rest, split
    along the midline y = 0. x_cut is chosen so that the head's share of the shell's area equals
    its share of the published shell masses, 13.4 / (13.4 + 57.4) (a uniform sheet).
  * The shell's curvature is drawn with N_S x N_PHI vertices per part; the meshes are surfaces
    (open shells), and the assembly gives their masses and ``shell_thickness``.

Run ``python make_meshes.py`` in this folder to write ``head.obj``, ``wing_left.obj`` and
``wing_right.obj`` again, and print x_cut; the files are committed, so the assembly loads
without running it.
"""

from __future__ import annotations

import math
from pathlib import Path

import numpy as np

HERE = Path(__file__).resolve().parent

A_MM, B_MM, C_MM = 130.0, 110.0, 21.5  # semi-axes: half of Table 2's 260 x 220 x 43 mm
M_HEAD_G, M_WINGS_G = 13.4, 57.4  # Table 1
N_S, N_PHI = 24, 12  # vertices along x and around half a cross-section, per part


def dome_grid(s0: float, s1: float, phi0: float, phi1: float) -> tuple[np.ndarray, np.ndarray]:
    """Vertices (n, 3) and triangles (m, 3) of the dome patch x/a in [s0, s1], phi in [phi0, phi1].

    A point of the dome is (a s, b r cos(phi), c r sin(phi)) with r = sqrt(1 - s^2); phi = 0 is
    the left rim, pi/2 the crown, pi the right rim. The patch ends are kept off s = +-1 by a
    hair, so that no triangle is degenerate.
    """
    t0, t1 = math.acos(min(s1, 0.9999)), math.acos(max(s0, -0.9999))
    s = np.cos(np.linspace(t0, t1, N_S))  # denser towards the tips
    phi = np.linspace(phi0, phi1, N_PHI)
    r = np.sqrt(1.0 - s**2)[:, None]
    x = np.broadcast_to(A_MM * s[:, None], (N_S, N_PHI))
    v = np.stack([x, B_MM * r * np.cos(phi), C_MM * r * np.sin(phi)], axis=-1).reshape(-1, 3)
    faces = []
    for i in range(N_S - 1):
        for j in range(N_PHI - 1):
            k = i * N_PHI + j
            faces += [(k, k + N_PHI, k + 1), (k + 1, k + N_PHI, k + N_PHI + 1)]
    return v, np.array(faces)


def area(v: np.ndarray, f: np.ndarray) -> float:
    """Surface area (mm^2) of a triangle mesh."""
    e1, e2 = v[f[:, 1]] - v[f[:, 0]], v[f[:, 2]] - v[f[:, 0]]
    return float(0.5 * np.linalg.norm(np.cross(e1, e2), axis=1).sum())


def head_fraction(s_cut: float) -> float:
    """The head's share of the dome's area for the cut at x = a s_cut."""
    head = area(*dome_grid(s_cut, 1.0, 0.0, math.pi))
    wings = area(*dome_grid(-1.0, s_cut, 0.0, math.pi))
    return head / (head + wings)


def cut_position() -> float:
    """s_cut (= x_cut / a) where the head's share of the area is its share of the mass."""
    target = M_HEAD_G / (M_HEAD_G + M_WINGS_G)
    lo, hi = -0.9, 0.99
    for _ in range(60):  # bisection: the head's share falls as the cut moves forward
        mid = 0.5 * (lo + hi)
        lo, hi = (mid, hi) if head_fraction(mid) > target else (lo, mid)
    return 0.5 * (lo + hi)


def write_obj(v: np.ndarray, f: np.ndarray, name: str) -> None:
    """Write a plain OBJ (vertices rounded to 0.01 mm, no normals)."""
    lines = [f"# {name}: written by make_meshes.py, millimetres, x anterior, y left, z dorsal"]
    lines += [f"v {x:.2f} {y:.2f} {z:.2f}" for x, y, z in np.round(v, 2)]
    lines += [f"f {a + 1} {b + 1} {c + 1}" for a, b, c in f]
    (HERE / name).write_text("\n".join(lines) + "\n")


def main() -> None:
    s_cut = cut_position()
    write_obj(*dome_grid(s_cut, 1.0, 0.0, math.pi), "head.obj")
    write_obj(*dome_grid(-1.0, s_cut, 0.0, 0.5 * math.pi), "wing_left.obj")
    write_obj(*dome_grid(-1.0, s_cut, 0.5 * math.pi, math.pi), "wing_right.obj")
    print(f"x_cut = {A_MM * s_cut:.2f} mm (head share of the area {head_fraction(s_cut):.4f})")


if __name__ == "__main__":
    main()
