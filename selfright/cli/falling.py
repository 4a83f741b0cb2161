"""``selfright fall`` and ``selfright opening-power``: the reduced-order falling model."""

from __future__ import annotations

import math
from typing import Annotated, Any

import typer

from selfright.cli.options import JsonFlag, MorphologyOpt, PresetOpt, load_morphology
from selfright.cli.output import echo_rows, emit_json
from selfright.errors import check_choice, check_finite_result, check_range

_Theta0Opt = Annotated[
    float,
    typer.Option(
        "--theta0-deg",
        help="Initial body angle from vertical toward upright (deg), in [0, 90].",
    ),
]
_Omega0Opt = Annotated[
    float,
    typer.Option(
        "--omega0-rad-s",
        help="Initial pitch rate (rad/s), in [-1000, 1000]; negative turns back toward vertical.",
    ),
]
_MethodOpt = Annotated[
    str,
    typer.Option(
        "--method",
        help="Integrator: euler (the study's), accurate (adaptive RK with an event) "
        "or exact (quadrature).",
    ),
]
_DtOpt = Annotated[float, typer.Option("--dt-s", help="Euler time step (s), in (0, 0.1].")]
_TFallOpt = Annotated[
    float | None,
    typer.Option(
        "--t-fall-s",
        help="Solve the inverse instead: the omega0 (>= 0) that gives this "
        "measured t_fall (s), from --theta0-deg.",
    ),
]
_ThetaWingOpt = Annotated[
    float,
    typer.Option("--theta-wing-deg", help="Opening of both wings (deg), in (0, theta_wing_max]."),
]
_OmegaWingOpt = Annotated[
    float,
    typer.Option(
        "--omega-wing-deg-s", help="Commanded (average) opening speed (deg/s), in (0, 5000]."
    ),
]


def fall(
    *,
    preset: PresetOpt = None,
    morphology: MorphologyOpt = None,
    theta0_deg: _Theta0Opt = 0.0,
    omega0_rad_s: _Omega0Opt = 1.0,
    method: _MethodOpt = "exact",
    dt_s: _DtOpt = 1e-4,
    t_fall_s: _TFallOpt = None,
    json_out: JsonFlag = False,
) -> None:
    """Falling time of the reduced-order falling model, or its inverse."""
    from selfright.models import falling

    theta0 = math.radians(check_range("--theta0-deg", theta0_deg, 0.0, 90.0, unit="deg"))
    omega0 = check_range("--omega0-rad-s", omega0_rad_s, -1e3, 1e3, unit="rad/s")
    check_choice("--method", method, falling.METHODS)
    dt = check_range("--dt-s", dt_s, 0.0, 0.1, lo_open=True, unit="s")
    m = load_morphology(preset, morphology)
    model = falling.falling_model(m)
    doc: dict[str, Any]
    if t_fall_s is not None:
        t_fall = check_range("--t-fall-s", t_fall_s, 0.0, None, lo_open=True, unit="s")
        doc = {
            "morphology": m.name,
            "method": "exact",
            "inverse": True,
            "theta0_deg": theta0_deg,
            "t_fall_s": t_fall,
            "omega0_rad_s": falling.omega0_for_fall_time(model, t_fall, theta0),
            "k_per_s2": model.k,
        }
    else:
        res = falling.fall_time(model, theta0, omega0, method=method, dt=dt)
        doc = {
            "morphology": m.name,
            "method": method,
            "theta0_deg": theta0_deg,
            "omega0_rad_s": omega0,
            "t_fall_s": res.t_fall if res.falls else None,
            "falls": res.falls,
            "explanation": res.explanation,
            "k_per_s2": model.k,
            "dt_s": dt if method == "euler" else None,
        }
    for key in ("t_fall_s", "omega0_rad_s", "k_per_s2"):
        check_finite_result(key, doc[key])
    if json_out:
        emit_json(doc)
    else:
        typer.echo(_fall_line(doc))


def _fall_line(doc: dict[str, Any]) -> str:
    """The one line that ``fall`` prints without ``--json``."""
    if doc.get("inverse"):
        return (
            f"omega0 = {doc['omega0_rad_s']:.6g} rad/s gives t_fall = {doc['t_fall_s']:g} s "
            f"from theta0 = {doc['theta0_deg']:g} deg ({doc['morphology']})"
        )
    if doc["falls"]:
        return (
            f"t_fall = {doc['t_fall_s']:.6g} s ({doc['method']}, {doc['morphology']}, theta0 = "
            f"{doc['theta0_deg']:g} deg, omega0 = {doc['omega0_rad_s']:g} rad/s)"
        )
    return f"never falls: {doc['explanation']}"


def opening_power(
    *,
    preset: PresetOpt = None,
    morphology: MorphologyOpt = None,
    theta_wing_deg: _ThetaWingOpt = 60.0,
    omega_wing_deg_s: _OmegaWingOpt = 125.0,
    json_out: JsonFlag = False,
) -> None:
    """Mechanical power a symmetric opening needs, from inertia and kinematics."""
    from selfright.models import falling

    m = load_morphology(preset, morphology)
    theta = check_range(
        "--theta-wing-deg",
        theta_wing_deg,
        0.0,
        math.degrees(m.theta_wing_max),
        lo_open=True,
        unit="deg",
    )
    omega = check_range(
        "--omega-wing-deg-s", omega_wing_deg_s, 0.0, 5000.0, lo_open=True, unit="deg/s"
    )
    p = falling.opening_power(m, math.radians(theta), math.radians(omega))
    doc = {
        "morphology": m.name,
        "theta_wing_deg": theta,
        "omega_wing_deg_s": omega,
        "duration_s": p.duration,
        "t_accel_s": p.t_accel,
        "omega_peak_deg_s": math.degrees(p.omega_peak),
        "kinetic_energy_J": p.kinetic_energy,
        "lift_work_J": p.lift_work,
        "kinetic_power_W": p.kinetic_power,
        "lift_power_W": p.lift_power,
        "mean_power_W": p.mean_power,
        "peak_power_W": p.peak_power,
    }
    for key, value in doc.items():
        check_finite_result(key, value)
    if json_out:
        emit_json(doc)
    else:
        echo_rows(
            (key, f"{value:.4g}" if isinstance(value, float) else f"{value}")
            for key, value in doc.items()
        )
