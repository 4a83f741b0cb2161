"""The morphology map: theta_req, dz_min and dz_shell over eps and mu (the study's Fig. 9).

Each cell of the map is the planar analysis (docs/planar.md) of the morphology with its shell
height ratio eps and wing mass ratio mu replaced. mu only moves the CoM, so each shell shape's
hulls are computed once and shared by every mu. A map is not a sweep: a sweep is a grid of
simulated MuJoCo trials (docs/experiments.md).
"""

from __future__ import annotations

import dataclasses
import math
from dataclasses import dataclass

import numpy as np
from numpy.typing import ArrayLike

from selfright.errors import InputError, check_finite_array, check_positive_int, check_range
from selfright.geometry.morphology import Morphology
from selfright.geometry.shape import sagittal_section
from selfright.models.planar_grid import (
    DEFAULT_DZ_LIMIT,
    DEFAULT_END,
    DEFAULT_N_ARC,
    DEFAULT_STEP,
    check_size,
    eps_grid,
    theta_wing_grid,
)
from selfright.models.section_outline import SectionMasses, SectionOutlines
from selfright.models.stable_states import solve

MAP_EPS = (0.02, 0.30, 0.01)
"""Default eps grid of the morphology map: (min, max, step) (the study's Fig. 9)."""
MAP_MU = (0.05, 0.1, 0.2, 0.3, 0.4, 0.5)
"""Default mu values of the morphology map (the study's Fig. 9)."""


@dataclass(frozen=True)
class MorphologyMap:
    """theta_req, dz_min and dz_shell over eps and mu (the study's Fig. 9).

    Attributes
    ----------
    name : str
        The morphology varied.
    L : float
        Its shell length (m), the same for every cell.
    eps : ndarray, shape (n_eps,)
        Shell height ratios (-), increasing.
    mu : ndarray, shape (n_mu,)
        Wing mass ratios (-).
    theta_req : ndarray, shape (n_eps, n_mu)
        Wing angle needed to right (rad); NaN where the path never rights up to the end of
        the grid.
    dz_min, dz_shell : ndarray, shape (n_eps, n_mu)
        As in :class:`selfright.models.planar.PlanarResult` (m).
    dz_limit : float
        Upper end of the dz_min range (rad).
    """

    name: str
    L: float
    eps: np.ndarray
    mu: np.ndarray
    theta_req: np.ndarray
    dz_min: np.ndarray
    dz_shell: np.ndarray
    dz_limit: float

    @property
    def dz_min_over_L(self) -> np.ndarray:
        """dz_min / L, shape (n_eps, n_mu)."""
        return self.dz_min / self.L

    @property
    def dz_shell_over_L(self) -> np.ndarray:
        """dz_shell / L, shape (n_eps, n_mu)."""
        return self.dz_shell / self.L

    def rows(self) -> list[dict[str, float | None]]:
        """One record per (eps, mu) cell, eps-major: eps, mu, theta_req (rad or None), dz_min,
        dz_shell (m)."""
        out: list[dict[str, float | None]] = []
        for i, e in enumerate(self.eps):
            for j, u in enumerate(self.mu):
                tr = self.theta_req[i, j]
                out.append(
                    {
                        "eps": float(e),
                        "mu": float(u),
                        "theta_req": None if math.isnan(tr) else float(tr),
                        "dz_min": float(self.dz_min[i, j]),
                        "dz_shell": float(self.dz_shell[i, j]),
                    }
                )
        return out


def morphology_map(
    m: Morphology,
    *,
    eps_values: ArrayLike | None = None,
    mu_values: ArrayLike | None = None,
    n_arc: int = DEFAULT_N_ARC,
    step: float = DEFAULT_STEP,
    end: float = DEFAULT_END,
    dz_limit: float = DEFAULT_DZ_LIMIT,
    progress: bool = False,
) -> MorphologyMap:
    """theta_req, dz_min and dz_shell of ``m`` with eps and mu varied (the study's Fig. 9).

    Each cell is ``m.replace(eps=e, mu=u)`` (m_total fixed). mu only moves the CoM, so each
    shell shape's hulls are computed once and shared by every mu.

    Parameters
    ----------
    m : Morphology
        The morphology varied.
    eps_values : array, shape (n_eps,)
        Strictly increasing; default 0.02 to 0.30 by 0.01.
    mu_values : array, shape (n_mu,)
        Distinct values in [0, 1); default 0.05, 0.1, 0.2, 0.3, 0.4, 0.5.
    n_arc, step, end, dz_limit
        As for :func:`selfright.models.planar.analyse`.
    progress : bool
        Show a progress bar over the shell shapes (on a terminal only).
    """
    eps = eps_grid(*MAP_EPS) if eps_values is None else _check_values("eps", eps_values)
    mus = np.asarray(MAP_MU) if mu_values is None else _check_values("mu", mu_values)
    if np.any(np.diff(eps) <= 0):
        raise InputError("eps values must be strictly increasing")
    if len(np.unique(mus)) != len(mus):
        raise InputError("mu values must be distinct")
    n_arc = check_positive_int("n_arc", n_arc, lo=3, hi=100_000)
    check_size(n_arc, step, end=end, n_cells=len(eps) * len(mus))
    grid = theta_wing_grid(step, end)
    dz_limit = check_range("dz_limit", dz_limit, 0.0, float(grid[-1]) + 1e-12, unit="rad")
    # Validate every cell before computing any (each replace checks eps and mu).
    cells = [[m.replace(eps=float(e), mu=float(u)) for u in mus] for e in eps]
    sections = []
    for row in cells:
        base = sagittal_section(row[0], n_arc)
        # The outline and the wing CoM do not depend on mu: only the masses change.
        sections.append(
            [base]
            + [
                dataclasses.replace(
                    base, m_body=c.m_body, m_wings=2.0 * c.m_wing, com_body=c.body_com[[0, 2]]
                )
                for c in row[1:]
            ]
        )
    out = solve(
        SectionOutlines.stack([row[0] for row in sections]),
        SectionMasses.stack(sections),
        theta=grid,
        dz_limit=dz_limit,
        keep_states=False,
        progress=progress,
    )
    theta_req, dz_min, dz_shell = out["theta_req"], out["dz_min"], out["dz_shell"]
    return MorphologyMap(
        name=m.name,
        L=m.L,
        eps=eps,
        mu=mus,
        theta_req=theta_req,
        dz_min=dz_min,
        dz_shell=dz_shell,
        dz_limit=dz_limit,
    )


def _check_values(name: str, values: object) -> np.ndarray:
    arr = check_finite_array(name, values)
    if arr.ndim != 1:
        raise InputError(f"{name} values must be a 1-D list")
    return arr.astype(float)
