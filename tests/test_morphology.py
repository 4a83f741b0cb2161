"""Morphology (docs/morphology.md): thin-shell mass properties, wing poses, validation, TOML files."""

from __future__ import annotations

import dataclasses
import math

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from selfright import presets
from selfright.errors import InputError
from selfright.geometry.morphology import from_toml_dict, read_toml, to_toml_dict, write_toml
from selfright.geometry.shape import (
    sagittal_section,
    shape_points,
    total_com,
    wing_mass_properties,
    wing_pose,
    wing_shell_mesh,
)


def hemisphere(R: float = 0.05, m_total: float = 0.1, mu: float = 0.4):
    """A shell that is a full hemisphere of radius R: L = W = 2R, eps = 1/2, D = L."""
    return presets.get("study-planar-robot").replace(
        L=2 * R, W=2 * R, eps=0.5, D=2 * R, m_total=m_total, mu=mu, l_body=R, z_rim=0.0
    )


def test_hemispherical_shell_matches_closed_form():
    # Thin hemispherical shell of radius R, mass M: CoM R/2 above the base plane; moment of
    # inertia 2/3 M R^2 about any axis through the sphere's centre (standard result).
    R = 0.05
    m = hemisphere(R)
    p = wing_mass_properties(m, "both")
    M = 2 * m.m_wing
    assert p.mass == pytest.approx(M)
    np.testing.assert_allclose(p.com, [-R, 0.0, R / 2], atol=1e-9 * R)
    I_centre = 2.0 / 3.0 * M * R**2
    expected = np.diag([I_centre - M * (R / 2) ** 2, I_centre - M * (R / 2) ** 2, I_centre])
    np.testing.assert_allclose(p.inertia, expected, rtol=1e-8, atol=1e-9 * I_centre)


def test_each_wing_is_the_mirror_of_the_other():
    m = presets.get("robot-83g")
    left, right = wing_mass_properties(m, "left"), wing_mass_properties(m, "right")
    mirror = np.diag([1.0, -1.0, 1.0])
    np.testing.assert_allclose(right.com, mirror @ left.com, atol=1e-12)
    np.testing.assert_allclose(right.inertia, mirror @ left.inertia @ mirror, atol=1e-15)
    assert left.com[1] > 0


def test_shell_mesh_lies_on_the_ellipsoid_and_in_its_bounds():
    m = presets.get("robot-83g")
    v, tris = wing_shell_mesh(m, "left")
    a, b, c, xc = m.L / 2, m.W / 2, m.shell_height, m.shell_centre_x
    r = ((v[:, 0] - xc) / a) ** 2 + (v[:, 1] / b) ** 2 + ((v[:, 2] - m.z_rim) / c) ** 2
    np.testing.assert_allclose(r, 1.0, atol=1e-12)
    assert v[:, 0].min() == pytest.approx(-m.D)
    assert v[:, 0].max() == pytest.approx(0.0, abs=1e-12)
    assert np.all(v[:, 1] >= -1e-15) and np.all(v[:, 2] >= m.z_rim - 1e-15)
    assert tris.max() < len(v)


@settings(max_examples=50, deadline=None)
@given(theta=st.floats(0.0, math.radians(75)))
def test_wing_pose_is_rigid_fixes_the_hinge_and_mirrors(theta):
    m = presets.get("robot-83g")
    R_l, t_l = wing_pose(m, "left", theta)
    R_r, t_r = wing_pose(m, "right", theta)
    for R in (R_l, R_r):
        np.testing.assert_allclose(R @ R.T, np.eye(3), atol=1e-12)
        assert np.linalg.det(R) == pytest.approx(1.0)
    # The roll pivot moves only by the pitch about the hinge axis.
    hinge = np.array([m.x_hinge, 0.0, m.z_hinge])
    pivot = np.array([m.x_hinge, m.roll_axis_y, m.z_hinge])
    c, s = math.cos(theta), math.sin(theta)
    R_pitch = np.array([[c, 0.0, s], [0.0, 1.0, 0.0], [-s, 0.0, c]])
    np.testing.assert_allclose(R_l @ pivot + t_l, hinge + R_pitch @ (pivot - hinge), atol=1e-12)
    # With the roll axis through the hinge, the hinge point is fixed.
    R0, t0 = wing_pose(m.replace(roll_axis_y=0.0), "left", theta)
    np.testing.assert_allclose(R0 @ hinge + t0, hinge, atol=1e-12)
    S = np.diag([1.0, -1.0, 1.0])
    np.testing.assert_allclose(R_r, S @ R_l @ S, atol=1e-12)
    np.testing.assert_allclose(t_r, S @ t_l, atol=1e-12)


def test_opening_lifts_the_rear_end_and_the_outer_rim():
    m = presets.get("robot-83g")
    theta = math.radians(40)
    rear = np.array([-m.D, 0.0, m.z_rim])
    rim_left = np.array([m.shell_centre_x, m.W / 2, m.z_rim])
    R, t = wing_pose(m, "left", theta)
    assert (R @ rear + t)[2] > rear[2] + 0.05
    # roll alone (pitch removed) lifts the outer rim: compare with a roll-free morphology
    R0, t0 = wing_pose(m.replace(roll_per_pitch=0.0), "left", theta)
    assert (R @ rim_left + t)[2] > (R0 @ rim_left + t0)[2]


def test_total_com_symmetric_wings_stays_on_the_sagittal_plane():
    m = presets.get("robot-83g")
    for theta in (0.0, 0.5, 1.2):
        assert abs(total_com(m, theta, theta)[1]) < 1e-12
    c_left, c_right = total_com(m, 1.2, 0.0), total_com(m, 0.0, 1.2)
    assert abs(c_left[1]) > 1e-5  # one wing open: the CoM leaves the sagittal plane...
    np.testing.assert_allclose(c_right, c_left * [1, -1, 1], atol=1e-15)  # ...as a mirror pair


def test_total_com_is_mass_weighted():
    m = presets.get("robot-83g")
    p = wing_mass_properties(m, "both")
    expected = (m.m_body * m.body_com + p.mass * p.com) / m.m_total
    np.testing.assert_allclose(total_com(m, 0.0, 0.0), expected, atol=1e-15)


def test_shape_points_contains_body_and_both_wings():
    m = presets.get("robot-83g")
    pts = shape_points(m, 0.3, 0.6, n_psi=10, n_phi=5)
    assert pts.shape == (8 + 2 * 50, 3)
    assert np.all(np.isfinite(pts))


def test_sagittal_section_of_the_planar_preset():
    m = presets.get("study-planar-robot")
    s = sagittal_section(m, n_arc=64)
    assert s.wing.shape == (65, 2)
    np.testing.assert_allclose(s.wing[0], [-m.D, m.z_rim], atol=1e-12)
    assert s.wing[:, 0].max() == pytest.approx(0.0, abs=1e-12)
    assert s.wing[:, 1].max() == pytest.approx(m.shell_height, rel=1e-3)
    np.testing.assert_allclose(s.com_body, [-0.05, 0.0125])
    assert s.m_body + s.m_wings == pytest.approx(m.m_total)


# --- validation (docs/inputs.md) ---------------------------------------------------------------------

BAD_VALUES = [
    ("m_total", 0.0),
    ("m_total", -1.0),
    ("mu", 1.0),
    ("mu", -0.1),
    ("eps", 0.0),
    ("eps", -0.2),
    ("l_body", 0.0),
    ("L", -0.1),
    ("D", 0.5),  # beyond L
    ("theta_wing_max", 0.0),
    ("theta_wing_max", 4.0),
    ("friction", 0.0),
    ("servo_torque_max", -1.0),
    ("L_pivot", 0.0),
    ("com_body", (0.01, 0.0, 0.01)),  # ahead of the body box
    ("inertia_body", (1.0, -1.0, 1.0)),
]


@pytest.mark.parametrize(("field", "value"), BAD_VALUES)
def test_bad_field_is_a_one_line_error_naming_it(field, value):
    m = presets.get("robot-83g")
    with pytest.raises(InputError) as exc:
        m.replace(**{field: value})
    msg = str(exc.value)
    assert "\n" not in msg
    assert field in msg


@settings(max_examples=60, deadline=None)
@given(
    field=st.sampled_from(
        [
            f.name
            for f in dataclasses.fields(presets.get("robot-83g"))
            if f.name not in ("name", "com_body", "inertia_body")
        ]
    ),
    value=st.sampled_from([math.nan, math.inf, -math.inf]),
)
def test_non_finite_values_are_rejected_everywhere(field, value):
    with pytest.raises(InputError, match=field):
        presets.get("robot-83g").replace(**{field: value})


def test_wing_pose_rejects_angles_beyond_the_joint_limit():
    m = presets.get("robot-83g")
    with pytest.raises(InputError, match="theta_L"):
        wing_pose(m, "left", math.radians(80))
    with pytest.raises(InputError, match="theta_R"):
        wing_pose(m, "right", -0.1)


# --- morphology files (docs/inputs.md) ---------------------------------------------------------------


@pytest.mark.parametrize("name", list(presets.PRESETS))
def test_toml_round_trip(tmp_path, name):
    m = presets.get(name)
    path = tmp_path / f"{name}.toml"
    write_toml(m, path)
    back = read_toml(path)
    for f in dataclasses.fields(m):
        a, b = getattr(m, f.name), getattr(back, f.name)
        if isinstance(a, float):
            assert b == pytest.approx(a, rel=1e-15, abs=1e-18)
        else:
            assert a == b


def test_toml_keys_carry_units():
    keys = to_toml_dict(presets.get("robot-83g"))
    assert "l_body_m" in keys and "m_total_kg" in keys and "theta_wing_max_deg" in keys
    assert keys["theta_wing_max_deg"] == pytest.approx(75.0)


def test_bad_morphology_files(tmp_path):
    data = to_toml_dict(presets.get("robot-83g"))
    with pytest.raises(InputError, match="unknown key 'l_body'"):
        from_toml_dict({**data, "l_body": 1.0})
    missing = {k: v for k, v in data.items() if k != "h_body_m"}
    with pytest.raises(InputError, match="h_body_m"):
        from_toml_dict(missing)
    with pytest.raises(InputError, match="mu"):
        from_toml_dict({**data, "mu": 1.5})
    bad = tmp_path / "bad.toml"
    bad.write_text("l_body_m = = 3")
    with pytest.raises(InputError, match="not valid TOML"):
        read_toml(bad)
    with pytest.raises(InputError, match="does not exist"):
        read_toml(tmp_path / "missing.toml")
