"""Mesh parts and TOML assemblies (selfright.geometry.assembly, docs/assembly.md)."""

from __future__ import annotations

import math
from pathlib import Path

import numpy as np
import pytest
import trimesh
from hypothesis import given, settings
from hypothesis import strategies as st

from selfright.errors import InputError
from selfright.geometry.assembly import (
    axis_rotation,
    body_frame,
    load_assembly,
    mass_properties,
    posed_points,
)
from selfright.models.landscape import DEG, energy_landscape
from selfright.models.landscape_scan import assembly_shape

EXAMPLE = Path(__file__).resolve().parents[1] / "examples" / "assemblies" / "two-wing.toml"

# Two boxes stacked dorso-ventrally, 2A x 2B long and wide, heights H1 (ventral) and H2, in m.
A, B, H1, H2, M1, M2 = 0.09, 0.05, 0.02, 0.01, 0.3, 0.1


def _write_box(folder: Path, name: str, extents, centre, fmt: str = "obj", scale: float = 1.0):
    box = trimesh.creation.box(extents=np.array(extents) / scale)
    box.apply_translation(np.array(centre) / scale)
    box.export(folder / f"{name}.{fmt}")


def _two_boxes(folder: Path, unit: str = "m", scale: float = 1.0, dorsal: str = "+z") -> Path:
    """The two boxes, z dorsal (or as ``dorsal`` says) in the file's unit."""
    sign = 1.0 if dorsal == "+z" else -1.0
    _write_box(folder, "low", [2 * A, 2 * B, H1], [0, 0, sign * H1 / 2], scale=scale)
    _write_box(folder, "high", [2 * A, 2 * B, H2], [0, 0, sign * (H1 + H2 / 2)], "stl", scale)
    path = folder / "boxes.toml"
    path.write_text(
        f'unit = "{unit}"\n[frame]\nanterior = "+x"\ndorsal = "{dorsal}"\n'
        f'[[part]]\nmesh = "low.obj"\nmass_kg = {M1}\n'
        f'[[part]]\nmesh = "high.stl"\nmass_kg = {M2}\n'
    )
    return path


def test_two_boxes_mass_properties_match_the_closed_form(tmp_path: Path) -> None:
    asm = load_assembly(_two_boxes(tmp_path))
    props = mass_properties(asm)
    zc = (M1 * H1 / 2 + M2 * (H1 + H2 / 2)) / (M1 + M2)
    assert props.mass == pytest.approx(M1 + M2)
    np.testing.assert_allclose(props.com, [0.0, 0.0, zc], atol=1e-12)
    # Each box (2A, 2B, H) about its centre, then the parallel-axis shift along z.
    ixx = iyy = izz = 0.0
    for m, h, z in ((M1, H1, H1 / 2), (M2, H2, H1 + H2 / 2)):
        d = z - zc
        ixx += m * ((2 * B) ** 2 + h**2) / 12 + m * d**2
        iyy += m * ((2 * A) ** 2 + h**2) / 12 + m * d**2
        izz += m * ((2 * A) ** 2 + (2 * B) ** 2) / 12
    # OBJ and STL store the vertices to about 8 digits.
    np.testing.assert_allclose(props.inertia, np.diag([ixx, iyy, izz]), rtol=1e-6, atol=1e-15)


def test_two_boxes_barrier_matches_the_closed_form(tmp_path: Path) -> None:
    """Upside down on the dorsal face, it rolls over a long edge: sqrt(B^2 + (H - zc)^2) - (H - zc)
    while the heavy ventral box keeps zc below H / 2."""
    shape = assembly_shape(load_assembly(_two_boxes(tmp_path)))
    ls = energy_landscape(shape, resolution=1.0 * DEG)
    zc = (M1 * H1 / 2 + M2 * (H1 + H2 / 2)) / (M1 + M2)
    top = H1 + H2 - zc
    assert zc < top
    assert ls.start[2] == pytest.approx(top, abs=1e-8)  # OBJ keeps 8 digits
    expected = math.hypot(B, top) - top
    assert ls.barrier == pytest.approx(expected, abs=2e-5)  # the 1-deg grid misses the edge top
    assert ls.barrier <= expected + 1e-8


def test_a_flipped_frame_shifts_the_landscape_by_180_deg_in_roll(tmp_path: Path) -> None:
    up = tmp_path / "up"
    down = tmp_path / "down"
    up.mkdir()
    down.mkdir()
    ls_up = energy_landscape(assembly_shape(load_assembly(_two_boxes(up))), resolution=2.0 * DEG)
    flipped = load_assembly(_two_boxes(down, dorsal="-z"))
    ls_down = energy_landscape(assembly_shape(flipped), resolution=2.0 * DEG)
    n = len(ls_up.roll)
    # z axis ventral and the points drawn upside down: the same body, so the same landscape.
    np.testing.assert_allclose(ls_down.z_com, ls_up.z_com, atol=1e-12)
    # Reading the ventral-z file as if z were dorsal turns the body over: roll shifts 180 deg.
    naive = tmp_path / "naive"
    naive.mkdir()
    text = _two_boxes(down, dorsal="-z").read_text().replace('dorsal = "-z"', 'dorsal = "+z"')
    for f in down.glob("*.*"):
        (naive / f.name).write_bytes(f.read_bytes())
    (naive / "boxes.toml").write_text(text)
    ls_naive = energy_landscape(
        assembly_shape(load_assembly(naive / "boxes.toml")), resolution=2.0 * DEG
    )
    np.testing.assert_allclose(ls_naive.z_com, np.roll(ls_up.z_com, n // 2, axis=1), atol=1e-12)


@pytest.mark.parametrize(("unit", "scale"), [("mm", 1e-3), ("cm", 1e-2), ("in", 0.0254)])
def test_units_convert_to_metres(tmp_path: Path, unit: str, scale: float) -> None:
    (tmp_path / "m").mkdir()
    ref = load_assembly(_two_boxes(tmp_path / "m"))
    other = tmp_path / unit
    other.mkdir()
    asm = load_assembly(_two_boxes(other, unit=unit, scale=scale))
    np.testing.assert_allclose(posed_points(asm), posed_points(ref), atol=1e-9)
    a, b = mass_properties(asm), mass_properties(ref)
    np.testing.assert_allclose(a.com, b.com, atol=1e-9)
    np.testing.assert_allclose(a.inertia, b.inertia, rtol=1e-6, atol=1e-15)


def test_density_gives_the_mass_of_the_solid(tmp_path: Path) -> None:
    _write_box(tmp_path, "plate", [0.1, 0.05, 0.004], [0, 0, 0], scale=1e-3)
    path = tmp_path / "plate.toml"
    path.write_text('unit = "mm"\n[[part]]\nmesh = "plate.obj"\ndensity_kg_m3 = 1200\n')
    assert load_assembly(path).mass == pytest.approx(1200 * 0.1 * 0.05 * 0.004, rel=1e-6)


@given(st.sampled_from(["+x", "-x", "+y", "-y", "+z", "-z"]), st.sampled_from(["x", "y", "z"]))
@settings(max_examples=40, deadline=None)
def test_every_declared_frame_is_a_proper_rotation(anterior: str, dorsal_axis: str) -> None:
    if anterior[1] == dorsal_axis:
        with pytest.raises(InputError, match="different axes"):
            body_frame(anterior, "+" + dorsal_axis)
        return
    for dorsal in ("+" + dorsal_axis, "-" + dorsal_axis):
        rot = body_frame(anterior, dorsal)
        assert np.linalg.det(rot) == pytest.approx(1.0)
        np.testing.assert_allclose(rot @ rot.T, np.eye(3), atol=1e-15)


def test_a_left_handed_frame_is_refused() -> None:
    assert np.array_equal(body_frame("+x", "-z", "-y")[1], [0.0, -1.0, 0.0])
    with pytest.raises(InputError, match="left-handed"):
        body_frame("+x", "-z", "+y")


@given(
    st.lists(st.floats(-1, 1), min_size=3, max_size=3).filter(lambda v: np.linalg.norm(v) > 0.1),
    st.floats(-2 * math.pi, 2 * math.pi),
)
@settings(max_examples=50, deadline=None)
def test_joint_rotations_are_rigid(axis: list[float], angle: float) -> None:
    u = np.array(axis) / np.linalg.norm(axis)
    rot = axis_rotation(u, angle)
    np.testing.assert_allclose(rot @ rot.T, np.eye(3), atol=1e-12)
    np.testing.assert_allclose(rot @ u, u, atol=1e-12)


def test_the_example_assembly_loads_and_its_wings_open() -> None:
    asm = load_assembly(EXAMPLE)
    assert asm.name == "two-wing example"
    assert [p.name for p in asm.parts] == ["body", "battery", "left wing", "right wing"]
    assert set(asm.variables) == {"wing"}
    assert 0.1 < asm.mass < 0.13
    closed, opened = posed_points(asm), posed_points(asm, {"wing": 60 * DEG})
    assert closed[:, 2].max() < 0.025  # folded wings lie on the back (body z dorsal)
    assert opened[:, 2].max() > 0.08  # the rear ends lift dorsally
    ls = energy_landscape(assembly_shape(asm), resolution=2.0 * DEG)
    assert ls.barrier > 0.0
    with pytest.raises(InputError, match="wing must be in"):
        posed_points(asm, {"wing": 120 * DEG})
    with pytest.raises(InputError, match="unknown joint variable"):
        posed_points(asm, {"tail": 0.0})


@pytest.mark.parametrize(
    ("text", "fragment"),
    [
        ('unit = "furlong"\n[[part]]\nmesh = "a.obj"\nmass_kg = 1', "unit must be one of"),
        ('[[part]]\nmesh = "a.obj"', "exactly one of mass_kg"),
        ('[[part]]\nmesh = "missing.obj"\nmass_kg = 1', "does not exist"),
        ('[[part]]\nmesh = "a.txt"\nmass_kg = 1', "OBJ, STL or PLY"),
        ('[[part]]\nmesh = "a.obj"\nmass_kg = -1', "mass_kg must be > 0 kg"),
        ('[[part]]\nmesh = "a.obj"\nmass_kg = 1\ncolour = 3', "unknown keys"),
        ("", "at least one [[part]]"),
        ('[frame]\nanterior = "+q"\n[[part]]\nmesh = "a.obj"\nmass_kg = 1', "frame.anterior"),
    ],
)
def test_bad_assembly_files_give_one_line_errors(tmp_path: Path, text: str, fragment: str) -> None:
    _write_box(tmp_path, "a", [0.1, 0.1, 0.1], [0, 0, 0])
    path = tmp_path / "bad.toml"
    path.write_text(text)
    with pytest.raises(InputError, match=None) as info:
        load_assembly(path)
    assert fragment in str(info.value)
    assert "\n" not in str(info.value)
