"""The preset registry (SPEC 2): every default of the toolkit is defined here, once.

Each value is stored with its provenance:

* ``study``: given by Li, Kessens, Fearing & Full (2017);
* ``assumed``: chosen here where the study is silent (SPEC 2's starting values included);
* ``fitted``: calibrated to the physical robot's observed behaviour (SPEC 8).

Values are SI (m, kg, rad); comments give the unit.
"""

from __future__ import annotations

import math
from collections.abc import Callable

from selfright.errors import check_choice
from selfright.geometry.morphology import Morphology

Source = str  # "study" | "assumed" | "fitted"
Entry = tuple[object, Source]

DEG = math.pi / 180.0

_ROBOT_83G: dict[str, Entry] = {
    "name": ("robot-83g", "study"),
    "m_total": (0.083, "study"),  # kg, total mass
    "mu": (0.020 / 0.083, "study"),  # -, 20 g of wings out of 83 g (mu = 0.24)
    "l_body": (0.080, "assumed"),  # m, body box fits inside the shell
    "w_body": (0.045, "assumed"),  # m
    "h_body": (0.025, "assumed"),  # m
    "L": (0.18, "study"),  # m, shell ellipsoid length
    "W": (0.13, "study"),  # m, shell ellipsoid width
    "eps": (0.17, "study"),  # -, shell height about 3 cm / L
    "D": (0.13, "study"),  # m, rear vertex 13 cm behind the front
    "z_rim": (0.0, "assumed"),  # m
    # Fitted (SPEC 8) to the physical robot's observations of the symmetric protocol (P_right
    # never at <= 40 deg and always at >= 60 deg, the speed-dependent boundary, the trends of
    # t_right, t_rise and t_fall, start and end postures, SD of t_right < 0.1 s, servo
    # tracking) by `selfright calibrate` (selfright.calibrate: weighted per-observation
    # penalties plus a pull toward SPEC 2's starting values; starting point + scrambled Sobol
    # design + shrinking-box Sobol refinement, budget 192 evaluations of 35 cells x 2 trials,
    # seed 0). SPEC 2's starting values: x_hinge 0.5 cm, z_hinge 2.5 cm, roll_per_pitch 1,
    # roll_axis_y 0, com_body (-3.5, 0, 1.25) cm, friction 0.8, servo 2 N m/rad, 0.02 N m s/rad,
    # 0.25 N m.
    "x_hinge": (0.0068187774657271815, "fitted"),  # m, 0.68 cm ahead of the body's front face
    "z_hinge": (0.02888725813217461, "fitted"),  # m, 0.39 cm above the body's top
    "theta_wing_max": (75.0 * DEG, "study"),  # rad
    "roll_per_pitch": (0.9283849293738603, "fitted"),  # -, roll slightly less than pitch
    "roll_axis_y": (0.017507953617721797, "fitted"),  # m, roll pivots near the body's side
    # m; 2 cm behind the box centre: the start posture near -80 deg pulls it back.
    "com_body": ((-0.05999392256978899, 0.0, 0.0082212663278915), "fitted"),
    "inertia_body": (None, "assumed"),  # kg m^2, None: uniform box
    "L_pivot": (0.08, "study"),  # m, measured on the robot
    "I_pitch": (1.1e-4, "study"),  # kg m^2, measured on the robot
    "friction": (0.6497467220574618, "fitted"),  # -, sliding friction on rigid flat ground
    "servo_kp": (1.8764085505157713, "fitted"),  # N m/rad, small hobby servo
    "servo_damping": (0.02780026159137488, "fitted"),  # N m s/rad
    "servo_torque_max": (0.30746301561594014, "fitted"),  # N m, about 3.1 kg cm
}

# Shares robot-83g's table, its fitted values included (SPEC 2): only the added mass differs.
_ROBOT_100G: dict[str, Entry] = {
    **_ROBOT_83G,
    "name": ("robot-100g", "study"),
    "m_total": (0.100, "study"),  # kg, 17 g added to the body at its CoM
    "mu": (0.020 / 0.100, "study"),  # -, mu = 0.20
}

_STUDY_PLANAR_ROBOT: dict[str, Entry] = {
    "name": ("study-planar-robot", "study"),
    "m_total": (0.100, "study"),  # kg
    "mu": (0.20, "study"),  # -
    "l_body": (0.10, "assumed"),  # m, body rectangle 10 x 2.5 cm
    "w_body": (0.045, "assumed"),  # m, only used in 3D
    "h_body": (0.025, "assumed"),  # m
    "L": (0.18, "study"),  # m
    "W": (0.13, "assumed"),  # m, as the robot; only the thin-shell CoM depends on it
    "eps": (0.17, "study"),  # -
    "D": (0.13, "study"),  # m
    "z_rim": (0.0, "assumed"),  # m
    "x_hinge": (0.0, "assumed"),  # m, mid-height of the body's front face
    "z_hinge": (0.0125, "assumed"),  # m
    "theta_wing_max": (180.0 * DEG, "assumed"),  # rad, the planar analysis explores all openings
    "roll_per_pitch": (0.0, "assumed"),  # -, no roll
    "roll_axis_y": (0.0, "assumed"),  # m
    "com_body": (None, "assumed"),  # m, None: rectangle centre
    "inertia_body": (None, "assumed"),  # kg m^2, None: uniform box
    "L_pivot": (0.08, "study"),  # m, the robot's measured value
    "I_pitch": (1.1e-4, "study"),  # kg m^2, the robot's measured value
    "friction": (0.8, "assumed"),  # -
    "servo_kp": (2.0, "assumed"),  # N m/rad
    "servo_damping": (0.02, "assumed"),  # N m s/rad
    "servo_torque_max": (0.25, "assumed"),  # N m
}

# The discoid cockroach: the study's normalised idealisation (same proportions as
# study-planar-robot) at an assumed animal size of L = 5 cm and 2.6 g.
_S = 0.05 / 0.18
_COCKROACH: dict[str, Entry] = {
    **_STUDY_PLANAR_ROBOT,
    "name": ("cockroach", "study"),
    "m_total": (0.0026, "assumed"),  # kg, adult Blaberus discoidalis
    "mu": (0.05, "study"),  # -
    "l_body": (0.10 * _S, "assumed"),  # m
    "w_body": (0.045 * _S, "assumed"),  # m
    "h_body": (0.025 * _S, "assumed"),  # m
    "L": (0.05, "assumed"),  # m
    "W": (0.13 * _S, "assumed"),  # m
    "eps": (0.08, "study"),  # -
    "D": (0.13 * _S, "assumed"),  # m
    "z_hinge": (0.0125 * _S, "assumed"),  # m
    "theta_wing_max": (90.0 * DEG, "study"),  # rad, maximum wing opening about 90 deg
    "L_pivot": (None, "assumed"),  # m, not measured for the animal
    "I_pitch": (None, "assumed"),  # kg m^2, not measured for the animal
}

_TABLES: dict[str, dict[str, Entry]] = {
    "robot-83g": _ROBOT_83G,
    "robot-100g": _ROBOT_100G,
    "study-planar-robot": _STUDY_PLANAR_ROBOT,
    "cockroach": _COCKROACH,
}


def _constructor(table: dict[str, Entry]) -> Callable[[], Morphology]:
    def build() -> Morphology:
        return Morphology(**{k: v for k, (v, _) in table.items()})  # type: ignore[arg-type]

    build.__doc__ = f"The ``{table['name'][0]}`` preset (SPEC 2)."
    return build


PRESETS: dict[str, Callable[[], Morphology]] = {k: _constructor(t) for k, t in _TABLES.items()}
"""Named constructors of the presets, the CLI's ``--preset`` choices."""


def get(name: str) -> Morphology:
    """The preset called ``name``; raises :class:`~selfright.errors.InputError` if unknown."""
    check_choice("preset", name, PRESETS)
    return PRESETS[name]()


def provenance(name: str) -> dict[str, Source]:
    """Where each field of preset ``name`` comes from: "study", "assumed" or "fitted"."""
    check_choice("preset", name, PRESETS)
    return {k: src for k, (_, src) in _TABLES[name].items()}
