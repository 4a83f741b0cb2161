"""A Fig. 9-style morphology map: how the quasi-static requirement depends on shape and mass.

The planar analysis (docs/planar.md) of the study's planar robot over shell heights eps and wing
mass ratios mu, on a coarse grid, with the cockroach marked; it prints theta_req for each cell
and writes the figure (the study's Fig. 9).

Run: python examples/fig9_map.py [OUTPUT_FOLDER]  (default ./example-output)
"""

from __future__ import annotations

import math
import sys
from pathlib import Path

import numpy as np

from selfright import preset
from selfright.models import planar
from selfright.report import figures


def main(out: Path) -> None:
    print("writing into", out)
    robot = preset("study-planar-robot")
    fig9 = planar.morphology_map(
        robot,
        eps_values=np.array([0.06, 0.10, 0.14, 0.18, 0.22]),
        mu_values=np.array([0.05, 0.2, 0.4]),
        step=math.radians(1.0),  # a coarse wing-angle grid; the study's figure uses 0.25 deg
    )
    print("theta_req (deg) of study-planar-robot, by eps (rows) and mu (columns)")
    print("  eps  " + "".join(f"{mu:>9.2f}" for mu in fig9.mu))
    for eps, row in zip(fig9.eps, fig9.theta_req, strict=True):
        cells = "".join(
            f"{'never':>9}" if math.isnan(t) else f"{math.degrees(t):9.1f}" for t in row
        )
        print(f"  {eps:.2f} {cells}")
    # The requirement falls with a taller shell and rises with heavier wings (Fig. 9a).
    assert np.nanmin(fig9.theta_req[-1]) < np.nanmin(fig9.theta_req[0])
    out.mkdir(parents=True, exist_ok=True)
    fig = figures.morphology_map(fig9, marks={"cockroach": preset("cockroach")})
    print("wrote", figures.save(fig, out / "fig9_map.png"))


if __name__ == "__main__":
    main(Path(sys.argv[1]) if len(sys.argv) > 1 else Path("example-output"))
