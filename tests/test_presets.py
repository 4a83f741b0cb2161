"""The preset registry: the preset files' values and provenance, their round trip, the variation
of each robot, and the MuJoCo release of the fitted presets."""

from __future__ import annotations

import dataclasses
import math
import tomllib
import warnings
from importlib import resources

import numpy as np
import pytest

from selfright import presets
from selfright.errors import InputError
from selfright.geometry.morphology import STRUCTURE_OPTIONS, Morphology
from selfright.trials.spec import Variation

DEG = math.pi / 180.0

# Golden values: the preset tables as the package defined them in Python before they became
# TOML files (selfright/presets/__init__.py), copied expression for expression; the fitted
# values are those of the joint calibration (`selfright calibrate --joint`, seed 0,
# calibration.json). The files must give these exactly.
_ROBOT_83G = {
    "name": ("robot-83g", "study"),
    "m_total": (0.083, "study"),
    "mu": (0.020 / 0.083, "study"),
    "l_body": (0.080, "assumed"),
    "w_body": (0.045, "assumed"),
    "h_body": (0.025, "assumed"),
    "L": (0.18, "study"),
    "W": (0.13, "study"),
    "eps": (0.17, "study"),
    "D": (0.13, "study"),
    "z_rim": (0.0, "assumed"),
    "x_hinge": (0.00047713302727788766, "fitted"),
    "z_hinge": (0.026867593670636417, "fitted"),
    "theta_wing_max": (75.0 * DEG, "study"),
    "roll_per_pitch": (1.0442046347260474, "fitted"),
    "roll_axis_y": (0.0010471538538113238, "fitted"),
    "com_body": ((-0.017738658993504935, 0.0, 0.011792734074406326), "fitted"),
    "inertia_body": (None, "assumed"),
    "L_pivot": (0.08, "study"),
    "I_pitch": (1.1e-4, "study"),
    "friction": (1.1964770375192164, "fitted"),
    "servo_kp": (2.9270449191331864, "fitted"),
    "servo_damping": (0.028677570509910585, "fitted"),
    "servo_torque_max": (0.18273617649450902, "fitted"),
    "wing_axis": (None, "assumed"),  # the lateral pitch axis (docs/roll.md)
    "wing_pivot": (None, "assumed"),  # the hinge point (x_hinge, 0, z_hinge)
}
_ROBOT_100G = {
    **_ROBOT_83G,
    "name": ("robot-100g", "study"),
    "m_total": (0.100, "study"),
    "mu": (0.020 / 0.100, "study"),
}
_STUDY_PLANAR_ROBOT = {
    "name": ("study-planar-robot", "study"),
    "m_total": (0.100, "study"),
    "mu": (0.20, "study"),
    "l_body": (0.10, "assumed"),
    "w_body": (0.045, "assumed"),
    "h_body": (0.025, "assumed"),
    "L": (0.18, "study"),
    "W": (0.13, "assumed"),
    "eps": (0.17, "study"),
    "D": (0.13, "study"),
    "z_rim": (0.0, "assumed"),
    "x_hinge": (0.0, "assumed"),
    "z_hinge": (0.0125, "assumed"),
    "theta_wing_max": (180.0 * DEG, "assumed"),
    "roll_per_pitch": (0.0, "assumed"),
    "roll_axis_y": (0.0, "assumed"),
    "com_body": (None, "assumed"),
    "inertia_body": (None, "assumed"),
    "L_pivot": (0.08, "study"),
    "I_pitch": (1.1e-4, "study"),
    "friction": (0.8, "assumed"),
    "servo_kp": (2.0, "assumed"),
    "servo_damping": (0.02, "assumed"),
    "servo_torque_max": (0.25, "assumed"),
    "wing_axis": (None, "assumed"),  # the lateral pitch axis (docs/roll.md)
    "wing_pivot": (None, "assumed"),  # the hinge point (x_hinge, 0, z_hinge)
}
_S = 0.05 / 0.18
_T = (0.0026 * 0.05) / (0.083 * 0.18)
_COCKROACH = {
    **_STUDY_PLANAR_ROBOT,
    "name": ("cockroach", "study"),
    "m_total": (0.0026, "assumed"),
    "mu": (0.05, "study"),
    "l_body": (0.10 * _S, "assumed"),
    "w_body": (0.045 * _S, "assumed"),
    "h_body": (0.025 * _S, "assumed"),
    "L": (0.05, "assumed"),
    "W": (0.13 * _S, "assumed"),
    "eps": (0.08, "study"),
    "D": (0.13 * _S, "assumed"),
    "z_hinge": (0.0125 * _S, "assumed"),
    "theta_wing_max": (90.0 * DEG, "study"),
    "L_pivot": (None, "assumed"),
    "I_pitch": (None, "assumed"),
    # the robot's servos scaled by dynamic similarity: torques by m L, times by sqrt(L)
    "servo_kp": (2.0 * _T, "assumed"),
    "servo_damping": (0.02 * _T * math.sqrt(_S), "assumed"),
    "servo_torque_max": (0.25 * _T, "assumed"),
}
_FITTED_VARIATION = (  # pitch, roll, yaw (rad), friction_scale, delay (s), speed_scale,
    0.020113114060631182,  # friction_part_scale (the last, assumed: the fit did not vary it)
    0.04250704105917778,
    0.0973149193550993,
    0.12779982410371302,
    0.03059001819044352,
    0.036287447940558194,
    0.0,
)
_ASSUMED_VARIATION = (2.0 * DEG, 2.0 * DEG, 5.0 * DEG, 0.1, 0.02, 0.05, 0.0)
GOLDEN = {
    "robot-83g": (_ROBOT_83G, _FITTED_VARIATION, "fitted"),
    "robot-100g": (_ROBOT_100G, _FITTED_VARIATION, "fitted"),
    "study-planar-robot": (_STUDY_PLANAR_ROBOT, _ASSUMED_VARIATION, "assumed"),
    "cockroach": (_COCKROACH, _ASSUMED_VARIATION, "assumed"),
}


def _bits(value: object) -> object:
    """A value with every float replaced by its exact hexadecimal form."""
    if isinstance(value, float):
        return ("float", value.hex())
    if isinstance(value, tuple):
        return tuple(_bits(v) for v in value)
    return value


@pytest.mark.parametrize("name", list(GOLDEN))
def test_each_preset_file_gives_the_golden_values_bit_for_bit(name):
    table, var, var_source = GOLDEN[name]
    m = presets.get(name)
    # The structural options (docs/morphology.md) are unset in every preset: today's model.
    assert all(getattr(m, f) is None for f in STRUCTURE_OPTIONS)
    assert {f.name for f in dataclasses.fields(m)} - set(STRUCTURE_OPTIONS) == set(table)
    for field, (value, _) in table.items():
        assert _bits(getattr(m, field)) == _bits(value), field
    assert presets.provenance(name) == {k: src for k, (_, src) in table.items()}
    v = presets.variation(name)
    assert _bits(dataclasses.astuple(v)) == _bits(var)
    assert presets.load(name).variation_provenance == {
        f.name: "assumed" if f.name == "friction_part_scale" else var_source
        for f in dataclasses.fields(Variation)
    }


def test_the_package_holds_one_file_per_registered_preset():
    files = {
        p.name for p in resources.files("selfright.presets").iterdir() if p.name.endswith(".toml")
    }
    assert files == {f"{n}.toml" for n in presets.NAMES}
    assert list(presets.PRESETS) == list(presets.NAMES)


@pytest.mark.parametrize("name", presets.NAMES)
def test_every_value_has_a_provenance(name):
    p = presets.load(name)
    for f in dataclasses.fields(p.morphology):
        if f.name in STRUCTURE_OPTIONS and getattr(p.morphology, f.name) is None:
            continue  # an unset structural option has no value to source
        assert p.provenance[f.name] in presets.SOURCES, f.name
    for f in dataclasses.fields(p.variation):
        assert p.variation_provenance[f.name] in presets.SOURCES, f.name


@pytest.mark.parametrize("name", presets.NAMES)
def test_a_preset_written_and_read_back_is_the_same(name, tmp_path):
    p = presets.load(name)
    text = presets.to_toml(p, {"mu": "a comment"}, ["a header line"])
    doc = tomllib.loads(text)
    back = presets.from_toml_document(doc, complete=True)
    assert back == p
    assert doc == tomllib.loads(text)  # the document is read, not consumed
    assert _bits(dataclasses.astuple(back.morphology)) == _bits(dataclasses.astuple(p.morphology))
    path = tmp_path / f"{name}.toml"
    presets.write(p, path)
    assert presets.read(path) == p
    # The packaged file itself reads the same through the user-file path.
    (tmp_path / "packaged.toml").write_text(presets.preset_text(name))
    assert presets.read(tmp_path / "packaged.toml") == p


def test_no_preset_s_fitted_values_leak_into_another():
    fitted = presets.variation("robot-83g")
    for name in ("study-planar-robot", "cockroach"):
        p = presets.load(name)
        assert p.variation != fitted
        assert p.variation == presets.ASSUMED_VARIATION
        text = presets.preset_text(name)
        assert '"fitted"' not in text and "[calibration]" not in text
        assert "fitted" not in (*p.provenance.values(), *p.variation_provenance.values())
        assert p.mujoco_version is None and p.note == ""
    # A variant of a robot keeps its variation; any other name gets the assumed values.
    m83 = presets.get("robot-83g")
    assert presets.default_variation(m83.replace(friction=0.7)) == fitted
    assert presets.default_variation(m83.replace(name="my-robot")) == presets.ASSUMED_VARIATION
    assert presets.default_variation(presets.get("cockroach")) == presets.ASSUMED_VARIATION


def test_the_assumed_variation_is_the_calibration_s_starting_point():
    from selfright import calibration as cal

    start = {p.field: p.start for p in cal.PARAMETERS if p.target == "variation"}
    assumed = dataclasses.asdict(presets.ASSUMED_VARIATION)
    assert assumed.pop("friction_part_scale") == 0.0  # not a parameter of that calibration
    assert start == assumed
    joint = {p.field: p.start for p in cal.OBLIQUE_AXIS.parameters if p.target == "variation"}
    assert {k: v for k, v in joint.items() if k != "friction_part_scale"} == assumed


def test_fitted_presets_record_their_mujoco_release_and_fit():
    for name in ("robot-83g", "robot-100g"):
        p = presets.load(name)
        assert p.mujoco_version == "4.0.0"
        assert "selfright calibrate --joint" in p.note and "budget 128" in p.note


def test_a_morphology_file_without_variation_gets_the_assumed_values(tmp_path):
    path = tmp_path / "mine.toml"
    doc = presets.to_toml(presets.load("robot-83g"))
    plain = doc[: doc.index("\n[variation]\n")].replace('"robot-83g"', '"mine"')
    path.write_text(plain)
    p = presets.read(path)
    assert p.morphology == presets.get("robot-83g").replace(name="mine")
    assert p.variation == presets.ASSUMED_VARIATION
    assert set(p.variation_provenance.values()) == {"assumed"}
    assert p.provenance == {} and p.mujoco_version is None
    # A partial table: the keys it gives, the assumed values for the others.
    path.write_text(
        plain + "[variation]\nyaw_rad = 0.1\n[provenance.variation]\nyaw_rad = 'study'\n"
    )
    p = presets.read(path)
    assert p.variation == dataclasses.replace(presets.ASSUMED_VARIATION, yaw=0.1)
    assert p.variation_provenance["yaw"] == "study"
    assert p.variation_provenance["pitch"] == "assumed"


@pytest.mark.parametrize(
    ("extra", "match"),
    [
        ("[variation]\nyaw_deg = 5.0\n", "unknown key 'yaw_deg' in \\[variation\\]"),
        ("[variation]\npitch_rad = 1.0\n", "variation pitch must be in"),
        ("[variation]\ndelay_s = 'soon'\n", "variation delay_s must be a finite number"),
        ("[provenance]\nmu = 'guessed'\n", "mu must be one of study, assumed, fitted"),
        ("[provenance]\nmu_kg = 'study'\n", "unknown key 'mu_kg' in \\[provenance\\]"),
        ("[calibration]\nrelease = '4.0.0'\n", "unknown key 'release' in \\[calibration\\]"),
        ("[calibration]\nmujoco_version = 4\n", "mujoco_version must be a non-empty string"),
        ("variation = 3\n", "variation must be a table"),
    ],
)
def test_bad_preset_tables_are_one_line_input_errors(tmp_path, extra, match):
    doc = presets.to_toml(presets.load("cockroach"))
    plain = doc[: doc.index("\n[variation]\n")]
    path = tmp_path / "bad.toml"
    path.write_text(plain + extra if not extra.startswith("variation =") else extra + plain)
    with pytest.raises(InputError, match=match) as err:
        presets.read(path)
    assert "\n" not in str(err.value)


def test_a_packaged_preset_must_be_complete():
    doc = tomllib.loads(presets.preset_text("robot-83g"))
    del doc["provenance"]["friction"]
    with pytest.raises(InputError, match="provenance.friction"):
        presets.from_toml_document(doc, complete=True)
    doc = tomllib.loads(presets.preset_text("robot-83g"))
    del doc["variation"]["delay_s"]
    with pytest.raises(InputError, match="variation.delay_s"):
        presets.from_toml_document(doc, complete=True)
    doc = tomllib.loads(presets.preset_text("robot-83g"))
    del doc["calibration"]
    with pytest.raises(InputError, match="mujoco_version"):
        presets.from_toml_document(doc, complete=True)


@pytest.mark.parametrize(
    "note",
    [
        "one line",
        "a long note with words " * 12,
        'quotes " and """ and a backslash \\ at the end of a wrapped line \\ ' * 4,
        "two  spaces,\na newline, a tab\t and unicode: theta \u03b8, 20 \u00b0C " * 3,
    ],
)
def test_notes_read_back_exactly(note):
    p = dataclasses.replace(presets.load("robot-83g"), note=note.strip())
    assert presets.from_toml_document(tomllib.loads(presets.to_toml(p))).note == note.strip()


def test_another_mujoco_release_is_reported_once(tmp_path, monkeypatch):
    import mujoco

    monkeypatch.setattr(presets, "_WARNED", set())
    text = presets.preset_text("robot-83g").replace('"4.0.0"', '"0.0.1"')
    (tmp_path / "old.toml").write_text(text)
    old = presets.read(tmp_path / "old.toml")
    assert old.mujoco_version == "0.0.1"
    with pytest.warns(presets.MujocoVersionWarning, match="calibrated with MuJoCo 0.0.1") as w:
        message = presets.warn_mujoco_mismatch(old)
    assert len(w) == 1 and mujoco.__version__ in message and "\n" not in message
    with warnings.catch_warnings():
        warnings.simplefilter("error")
        assert presets.warn_mujoco_mismatch(old) == message  # said once only
        same = dataclasses.replace(old, mujoco_version=mujoco.__version__)
        assert presets.warn_mujoco_mismatch(same) is None
        assert presets.mujoco_mismatch(presets.load("cockroach"), "1.0.0") is None
    assert presets.mujoco_mismatch(presets.load("robot-83g"), "4.0.0") is None
    assert "4.0.0" in presets.mujoco_mismatch(presets.load("robot-83g"), "4.1.0")


# ---------------------------------------------------------------------------------------------
# The study's values


def test_registry_names():
    assert set(presets.PRESETS) >= {"robot-83g", "robot-100g", "study-planar-robot", "cockroach"}


def test_robot_83g_matches_the_study():
    # Source: Li et al. 2017: 83 g, 20 g of wings, shell 18 x 13 x ~3 cm, D = 13 cm.
    m = presets.get("robot-83g")
    assert m.m_total == pytest.approx(0.083)
    assert 2 * m.m_wing == pytest.approx(0.020)
    assert m.mu == pytest.approx(0.24, abs=0.002)
    assert (m.L, m.W, m.D, m.eps) == (0.18, 0.13, 0.13, 0.17)
    assert m.shell_height == pytest.approx(0.03, abs=0.001)
    assert math.degrees(m.theta_wing_max) == pytest.approx(75.0)
    assert (m.L_pivot, m.I_pitch) == (0.08, 1.1e-4)


def test_robot_100g_differs_only_by_the_added_body_mass():
    a, b = presets.get("robot-83g"), presets.get("robot-100g")
    assert b.m_total - a.m_total == pytest.approx(0.017)
    assert b.mu == pytest.approx(0.20)
    assert b.m_wing == pytest.approx(a.m_wing)
    np.testing.assert_allclose(b.body_com, a.body_com)  # the added mass sits at the body's CoM
    differ = {f.name for f in dataclasses.fields(a) if getattr(a, f.name) != getattr(b, f.name)}
    assert differ == {"name", "m_total", "mu"}
    assert presets.variation("robot-100g") == presets.variation("robot-83g")


def test_planar_presets():
    p, c = presets.get("study-planar-robot"), presets.get("cockroach")
    assert (p.eps, p.mu, p.m_total, p.L, p.D) == (0.17, 0.20, 0.100, 0.18, 0.13)
    assert (c.eps, c.mu) == (0.08, 0.05)
    assert math.degrees(c.theta_wing_max) == pytest.approx(90.0)
    # same normalised idealisation: body and hinge scale with L
    for field in ("l_body", "h_body", "D", "z_hinge", "W"):
        assert getattr(c, field) / c.L == pytest.approx(getattr(p, field) / p.L)


def test_unknown_preset_is_a_clear_error():
    with pytest.raises(InputError, match="unknown preset 'robot-9g'.*robot-83g"):
        presets.get("robot-9g")
    with pytest.raises(InputError, match="unknown preset 'robot-9g'"):
        presets.variation("robot-9g")


def test_presets_are_frozen():
    m = presets.get("robot-83g")
    with pytest.raises(dataclasses.FrozenInstanceError):
        m.mu = 0.5  # type: ignore[misc]
    with pytest.raises(dataclasses.FrozenInstanceError):
        presets.load("robot-83g").variation = Variation.none()  # type: ignore[misc]
    assert isinstance(presets.load("robot-83g").morphology, Morphology)


# ---------------------------------------------------------------------------------------------
# The command line


def test_simulate_runs_the_variation_of_the_preset_or_of_the_file(tmp_path):
    import mujoco
    from typer.testing import CliRunner

    from selfright.cli.app import app

    runner = CliRunner()
    args = ["simulate", "--theta-left-deg", "60", "--theta-right-deg", "30"]
    args += ["--duration-s", "0.4", "--seed", "4", "--json"]
    text = presets.preset_text("robot-83g")
    files = {
        "exported": text,
        "plain": text[: text.index("\n[variation]\n")],  # no [variation]: the assumed values
        "old": text.replace('"4.0.0"', '"0.0.1"'),  # calibrated on another release
    }
    for stem, body in files.items():
        (tmp_path / f"{stem}.toml").write_text(body)
    res = {"preset": runner.invoke(app, [*args, "--preset", "robot-83g"])}
    for stem in files:
        res[stem] = runner.invoke(app, [*args, "--morphology", str(tmp_path / f"{stem}.toml")])
    assert all(r.exit_code == 0 for r in res.values()), {k: r.stderr for k, r in res.items()}
    assert res["preset"].stdout == res["exported"].stdout == res["old"].stdout
    assert res["plain"].stdout != res["preset"].stdout
    other = mujoco.__version__ != "4.0.0"
    assert res["preset"].stderr.count("warning:") == other
    old = res["old"].stderr
    assert old.count("warning:") == 1 and "calibrated with MuJoCo 0.0.1" in old
