"""Write the meshes of the example assembly ``two-wing.toml`` (small text OBJ files).

The robot is drawn in a CAD frame whose z axis points ventrally (as much CAD of robots is), in
millimetres: a body shell (a flattened ellipsoid, 120 x 80 x 30 mm), two wing plates lying on its
back and hinged near its front, and a battery pack inside. Run ``python make_meshes.py`` in this
folder to write them again; the files are committed, so the assembly loads without running it.
"""

from __future__ import annotations

from pathlib import Path

import numpy as np
import trimesh

HERE = Path(__file__).resolve().parent


def write_obj(mesh: trimesh.Trimesh, name: str) -> None:
    """Write ``mesh`` as a plain OBJ (vertices rounded to 0.01 mm, no normals)."""
    lines = [f"# {name}: written by make_meshes.py, millimetres"]
    lines += [f"v {x:.2f} {y:.2f} {z:.2f}" for x, y, z in np.round(mesh.vertices, 2)]
    lines += [f"f {a + 1} {b + 1} {c + 1}" for a, b, c in mesh.faces]
    (HERE / name).write_text("\n".join(lines) + "\n")


def main() -> None:
    shell = trimesh.creation.icosphere(subdivisions=2)
    shell.apply_scale([60.0, 40.0, 15.0])  # semi-axes, mm
    write_obj(shell, "body.obj")
    # Wing plates, 110 x 36 x 3 mm, on the back (CAD z negative is dorsal).
    for name, y in (("wing_left.obj", -20.0), ("wing_right.obj", 20.0)):
        plate = trimesh.creation.box(extents=[110.0, 36.0, 3.0])
        plate.apply_translation([-2.0, y, -17.0])
        write_obj(plate, name)
    battery = trimesh.creation.box(extents=[40.0, 30.0, 10.0])
    write_obj(battery, "battery.obj")


if __name__ == "__main__":
    main()
