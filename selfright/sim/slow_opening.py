"""Very slow openings in the 3D simulation against the planar quasi-static analysis (docs/planar.md, docs/simulation.md).

At a very slow opening the robot's motion is nearly quasi-static until it tips, so the smallest
wing opening at which the simulation rights should approach the quasi-static requirement. The
planar analysis (:func:`selfright.models.planar.analyse`) takes the sagittal section, which carries no
wing roll (docs/planar.md); the simulation has the full 3D shape with its coupled roll. The comparison
is a finding of the report, not a test target: the two models are never forced to agree.

Method. Symmetric trials without variation open to each target angle at ``omega`` (5 deg/s by
default) and hold it for ``hold`` s. Targets run over a coarse grid (5 deg steps up to the joint
limit); between the last coarse target that fails and the first that rights, a fine grid at
``resolution`` finds the boundary. "Rights" means the outcome ``success``.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from selfright.errors import check_range
from selfright.geometry.morphology import Morphology
from selfright.sim.rollout import run_trials
from selfright.sim.trial import TrialResult, TrialSpec
from selfright.trials.spec import Variation
from selfright.units import DEG


@dataclass(frozen=True)
class SlowOpeningComparison:
    """Smallest righting opening at a slow speed, simulated and planar (docs/planar.md, docs/simulation.md).

    Attributes
    ----------
    name : str
        Morphology name.
    roll_per_pitch : float
        The morphology's wing roll ratio.
    omega : float
        Opening speed of the simulated trials (rad/s).
    resolution : float
        Resolution of the simulated boundary (rad).
    theta_sim : float or None
        Smallest simulated target opening that rights (rad), to ``resolution``; None if none
        up to the joint limit rights.
    theta_planar : float or None
        The planar analysis' theta_req (rad); None if it never rights up to 180 deg.
    theta_vertical : float or None
        Wing angle (rad) when the body passed vertical in the trial opened to the joint limit
        (the tipping angle of the slow opening); None if it never did.
    thetas : tuple of float
        Every simulated target (rad), sorted.
    outcomes : tuple of str
        The outcome at each target.
    theta_body_final : tuple of float or None
        Final theta_body at each target (rad); None where the trial has none (as
        :attr:`~selfright.trials.analysis.TrialMetrics.theta_body_final`).
    """

    name: str
    roll_per_pitch: float
    omega: float
    resolution: float
    theta_sim: float | None
    theta_planar: float | None
    theta_vertical: float | None
    thetas: tuple[float, ...]
    outcomes: tuple[str, ...]
    theta_body_final: tuple[float | None, ...]


def compare_slow_opening(
    m: Morphology,
    *,
    omega: float = 5.0 * DEG,
    resolution: float = 1.0 * DEG,
    theta_min: float = 20.0 * DEG,
    hold: float = 1.5,
    n_threads: int = 1,
) -> SlowOpeningComparison:
    """Compare the simulated slow-opening boundary with the planar theta_req (module docstring).

    Parameters
    ----------
    m : Morphology
    omega : float
        Opening speed (rad/s), in (0, 5] rad/s.
    resolution : float
        Fine-grid step (rad), in [0.1, 5] deg.
    theta_min : float
        Smallest target tried (rad).
    hold : float
        Time simulated after the opening ends, at most (s).
    n_threads : int
        Rollout threads.
    """
    from selfright.models import planar

    omega = check_range("omega", omega, 0.0, 5.0, lo_open=True, unit="rad/s")
    resolution = check_range("resolution", resolution, 0.1 * DEG, 5.0 * DEG, unit="rad")
    theta_min = check_range("theta_min", theta_min, 0.0, m.theta_wing_max, lo_open=True, unit="rad")
    hold = check_range("hold", hold, 0.1, 60.0, unit="s")
    results: dict[float, TrialResult] = {}

    def run(targets: list[float]) -> None:
        todo = [t for t in targets if t not in results]
        specs = [TrialSpec(t, t, omega, omega, 0, Variation.none(), t / omega + hold) for t in todo]
        for t, r in zip(todo, run_trials(m, specs, n_threads=n_threads), strict=True):
            results[t] = r

    coarse = sorted({*np.arange(theta_min, m.theta_wing_max, 5.0 * DEG).tolist(), m.theta_wing_max})
    run(coarse)
    rights = [results[t].metrics.outcome == "success" for t in coarse]
    theta_sim = None
    if any(rights):
        k = rights.index(True)
        hi = coarse[k]
        lo = coarse[k - 1] if k > 0 else None
        if lo is not None:
            fine = np.arange(lo + resolution, hi - 0.5 * resolution, resolution).tolist()
            run(fine)
            theta_sim = next(t for t in [*fine, hi] if results[t].metrics.outcome == "success")
        else:
            theta_sim = hi
    top = results[m.theta_wing_max]
    theta_vertical = None
    if top.metrics.t_vertical is not None:
        theta_vertical = float(
            np.interp(top.metrics.t_vertical, top.series.t, top.wing_angle.mean(axis=1))
        )
    thetas = tuple(sorted(results))
    return SlowOpeningComparison(
        name=m.name,
        roll_per_pitch=m.roll_per_pitch,
        omega=omega,
        resolution=resolution,
        theta_sim=theta_sim,
        theta_planar=planar.analyse(m).theta_req,
        theta_vertical=theta_vertical,
        thetas=thetas,
        outcomes=tuple(results[t].metrics.outcome for t in thetas),
        theta_body_final=tuple(results[t].metrics.theta_body_final for t in thetas),
    )
