"""The report's section on the falling-phase model (Li et al. 2017, Figs. 7b-c).

:func:`falling_section` formats results that ``selfright reproduce`` has computed with
:mod:`selfright.models.falling`; it computes nothing itself.
"""

from __future__ import annotations

from collections.abc import Mapping, Sequence
from dataclasses import dataclass
from functools import partial

from selfright.models.falling import FallCurve, FallingModel, FallResult, OpeningPower
from selfright.report import figures
from selfright.report.document import Headline, ReportFigure, Section


@dataclass(frozen=True)
class FallingFindings:
    """The falling-model results the section shows.

    Attributes
    ----------
    name : str
        The preset.
    model : FallingModel
        Its pendulum.
    curves : Sequence[FallCurve]
        t_fall against omega0 at theta0 = 0, one curve per integrator (Fig. 7b).
    family : Sequence[FallCurve]
        t_fall against omega0, one curve per theta0 (Fig. 7c).
    exact, euler : FallResult
        The fall from theta0 = 0 at omega0 = 1 rad/s, exact and by forward Euler (dt = 1 ms).
    omega0_for_0_2_s : float
        omega0 (rad/s) that gives t_fall = 0.2 s from theta0 = 0.
    powers : Mapping[float, OpeningPower]
        The model's opening power to theta_wing = 60 deg, by opening speed (deg/s, the
        headline's label).
    """

    name: str
    model: FallingModel
    curves: Sequence[FallCurve]
    family: Sequence[FallCurve]
    exact: FallResult
    euler: FallResult
    omega0_for_0_2_s: float
    powers: Mapping[float, OpeningPower]


def _falling_text(f: FallingFindings) -> str:
    m, p25, p125 = f.model, f.powers[25.0], f.powers[125.0]
    return (
        f"k = m g L_pivot / (I_pitch + m L_pivot^2) = {f.model.k:.4g} 1/s^2 for {f.name} "
        f"(L_pivot = {m.L_pivot:g} m, I_pitch = {m.I_pitch:g} kg m^2). The exact quadrature and "
        "the adaptive integrator agree to better than 1e-6 s; forward Euler converges to them "
        f"at first order (at omega0 = 1 rad/s: exact {f.exact.t_fall:.4f} s, Euler with "
        f"dt = 1 ms {f.euler.t_fall:.4f} s).\n\n"
        "The opening power is a model estimate (kinetic energy of the thin-shell wings at the "
        "cruise speed of the trapezoidal profile, supplied during the acceleration ramp, plus "
        "the work lifting the robot's CoM along its quasi-statically tracked resting state); "
        "the simulation measures the actuator power directly. At theta_wing = 60 deg the lift "
        f"work is {p25.lift_work * 1e3:.3g} mJ and the wings' kinetic energy "
        f"{p25.kinetic_energy * 1e3:.3g} mJ at 25 deg/s and "
        f"{p125.kinetic_energy * 1e3:.3g} mJ at 125 deg/s: lifting dominates."
    )


def _falling_headlines(f: FallingFindings) -> list[Headline]:
    name = f.name
    headlines = [
        Headline(
            f"t_fall, {name}, theta0 = 0, omega0 = 1 rad/s (exact)",
            f"{f.exact.t_fall:.4g} s",
            f"selfright fall --preset {name} --omega0-rad-s 1 --json",
        ),
        Headline(
            f"omega0 giving t_fall = 0.2 s, {name}, theta0 = 0",
            f"{f.omega0_for_0_2_s:.4g} rad/s",
            f"selfright fall --preset {name} --t-fall-s 0.2 --json",
        ),
    ]
    for w, p in f.powers.items():
        headlines.append(
            Headline(
                f"opening power (model), {name}, 60 deg at {w:g} deg/s",
                f"mean {p.mean_power * 1e3:.3g} mW, peak {p.peak_power * 1e3:.3g} mW",
                f"selfright opening-power --preset {name} --theta-wing-deg 60 "
                f"--omega-wing-deg-s {w:g} --json",
            )
        )
    return headlines


def falling_section(f: FallingFindings) -> Section:
    """The section: Figs. 7b and 7c, the pendulum constant, Euler's error and opening power.

    Parameters
    ----------
    f : FallingFindings
        The falling-model results to show.
    """
    report_figures = (
        ReportFigure(
            "fig7b_fall_time.png",
            f"t_fall against omega0, entire passive fall, {f.name} (Fig. 7b)",
            partial(figures.fall_time_omega, f.curves),
        ),
        ReportFigure(
            "fig7c_fall_family.png",
            f"t_fall against omega0 for several theta0, {f.name} (Fig. 7c)",
            partial(figures.fall_time_theta0_family, f.family),
        ),
    )
    return Section(
        title="Falling-phase model",
        text=_falling_text(f),
        figures=report_figures,
        headlines=tuple(_falling_headlines(f)),
    )
