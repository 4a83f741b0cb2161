"""Landscapes of an assembled robot, and scans over its joint variables (docs/assembly.md).

:func:`assembly_shape` turns an :class:`~selfright.geometry.assembly.Assembly` posed at its joint
values into the landscape's :class:`~selfright.models.landscape.Shape`. :func:`landscape_scan`
computes one landscape per value of one or two joint variables; its start state either follows
the resting state from the previous value (continuation, as
:func:`~selfright.models.landscape.overturned_track` does for a morphology) or is given.
"""

from __future__ import annotations

import itertools
import math
from collections.abc import Callable, Mapping, Sequence
from dataclasses import dataclass

import numpy as np

from selfright.errors import InputError, check_finite_array, check_positive_int
from selfright.geometry.assembly import Assembly, joint_values, mass_properties, posed_points
from selfright.geometry.orientation import wrap_angle
from selfright.models.landscape import Shape, point_shape, resting_landscape
from selfright.units import DEG

SCAN_POINTS_MAX = 100_000
"""Most landscapes of one scan (each a full grid; docs/assembly.md)."""
START_MODES = ("continue", "upside-down")
"""Named start states of a scan; any other start is an orientation (pitch, roll)."""


def assembly_shape(assembly: Assembly, values: Mapping[str, float] | None = None) -> Shape:
    """The assembly at joint ``values`` (rad) as a landscape :class:`Shape` (docs/assembly.md).

    The points are every part's vertices in the body frame (m), reduced to their hull; the
    CoM is the mass-weighted mean of the parts' CoMs
    (:func:`~selfright.geometry.assembly.mass_properties`).

    Parameters
    ----------
    assembly : Assembly
        The robot.
    values : mapping of str to float, optional
        Joint variables (rad); missing ones take their defaults.
    """
    # Coupled values (as joint_values returns them) follow from their drivers: drop them.
    drivers = {
        k: v
        for k, v in (values or {}).items()
        if k not in assembly.variables or assembly.variables[k].coupled_to is None
    }
    vals = joint_values(assembly, drivers)
    props = mass_properties(assembly, drivers)
    setting = ", ".join(f"{k} = {v / DEG:g} deg" for k, v in vals.items())
    label = f"{assembly.name}, {setting}" if setting else assembly.name
    return point_shape(posed_points(assembly, drivers), props.com, props.mass, label=label)


@dataclass(frozen=True)
class LandscapeScan:
    """Landscape results over a grid of joint values (docs/assembly.md). Angles rad, lengths m.

    Attributes
    ----------
    variables : tuple of str
        The varied joint variables (one or two).
    values : ndarray, shape (k, n_variables)
        Their values at each point of the scan (rad), the last variable varying fastest.
    start : ndarray, shape (k, 3)
        The resting state (pitch, roll, z_com) the robot starts from at each point.
    barrier, escape_barrier, ray_barrier, heading_change : ndarray, shape (k,)
        As in :class:`~selfright.models.landscape.Landscape` (m, m, m, rad).
    saddle : ndarray, shape (k, 3)
        (pitch, roll, z_com) of the path's highest orientation.
    mass : ndarray, shape (k,)
        Total mass (kg) at each point.
    start_mode : str
        ``"continue"``, ``"upside-down"`` or ``"orientation"``.
    resolution : float
        Landscape grid step (rad).
    label : str
        What was swept.
    """

    variables: tuple[str, ...]
    values: np.ndarray
    start: np.ndarray
    barrier: np.ndarray
    escape_barrier: np.ndarray
    ray_barrier: np.ndarray
    heading_change: np.ndarray
    saddle: np.ndarray
    mass: np.ndarray
    start_mode: str
    resolution: float
    label: str = ""

    @property
    def barrier_energy(self) -> np.ndarray:
        """The barriers as energies ``m g barrier`` (J), shape (k,)."""
        from selfright.geometry.morphology import G

        return self.mass * G * self.barrier


def scan_values(axes: Mapping[str, Sequence[float] | np.ndarray]) -> np.ndarray:
    """The grid of a scan over one or two variables, shape (k, n_variables) (rad).

    Parameters
    ----------
    axes : mapping of str to array_like
        Each variable's values (rad), a 1-D sequence of at least one finite value.
    """
    if not 1 <= len(axes) <= 2:
        raise InputError(f"a scan varies one or two joint variables, got {len(axes)}")
    columns = []
    for name, vals in axes.items():
        arr = np.atleast_1d(check_finite_array(name, vals, "rad")).astype(float)
        if arr.ndim != 1 or arr.size == 0:
            raise InputError(f"{name} must be a 1-D sequence of values in rad")
        columns.append(arr)
    k = math.prod(c.size for c in columns)
    if k > SCAN_POINTS_MAX:
        raise InputError(f"a scan has at most {SCAN_POINTS_MAX} points, got {k}")
    return np.array(list(itertools.product(*columns)), dtype=float).reshape(k, len(columns))


def _start_of(start: str | tuple[float, float]) -> tuple[str, tuple[float, float] | None]:
    if isinstance(start, str):
        if start not in START_MODES:
            raise InputError(
                f"start must be one of {', '.join(START_MODES)} or (pitch, roll), got {start!r}"
            )
        return start, None
    p, r = (float(x) for x in check_finite_array("start", start, "rad"))
    return "orientation", (p, r)


def landscape_scan(
    shape_at: Callable[[dict[str, float]], Shape],
    axes: Mapping[str, Sequence[float] | np.ndarray],
    *,
    start: str | tuple[float, float] = "continue",
    resolution: float = 1.0 * DEG,
    min_depth: float = 1e-5,
    n_rays: int = 360,
    progress: bool = False,
    label: str = "",
) -> LandscapeScan:
    """One landscape per point of a grid of joint values (docs/assembly.md, "Scans").

    With ``start="continue"`` the robot is released upside down at the first point and, at
    each later point, from the resting state of the point before (for two variables: along
    each row, and each row's first point from the previous row's first), so that it follows
    its resting state as the joints move, as
    :func:`~selfright.models.landscape.overturned_track` does. ``"upside-down"`` releases it
    at (0, -180) deg at every point, an orientation (pitch, roll) (rad) there.

    Parameters
    ----------
    shape_at : callable
        The shape at a mapping of variable name to value (rad), such as
        ``lambda v: assembly_shape(assembly, v)``.
    axes : mapping of str to array_like
        One or two variables and their values (rad), in scan order.
    start : str or (float, float)
        ``"continue"``, ``"upside-down"`` or an orientation (pitch, roll) (rad).
    resolution : float
        Landscape grid step (rad), as for :func:`~selfright.models.landscape.energy_landscape`.
    min_depth : float
        Basin merging depth (m).
    n_rays : int
        Rays of the ray-casting estimate.
    progress : bool
        Show a progress bar (:func:`selfright.progress.track`).
    label : str
        What is swept, for figures.
    """
    from selfright.progress import track

    mode, fixed = _start_of(start)
    names = tuple(axes)
    grid = scan_values(axes)
    n_rays = check_positive_int("n_rays", n_rays, lo=1)
    k = len(grid)
    row = len(np.atleast_1d(axes[names[-1]]))
    out = {key: np.empty(k) for key in ("b", "e", "r", "h", "m")}
    starts, saddles = np.empty((k, 3)), np.empty((k, 3))
    for i in track(range(k), description="landscape scan", enabled=progress):
        previous = fixed
        if mode == "continue" and i > 0:
            j = i - row if i % row == 0 else i - 1
            previous = (float(starts[j, 0]), float(starts[j, 1]))
        shape = shape_at(dict(zip(names, (float(x) for x in grid[i]), strict=True)))
        rest, ls = resting_landscape(
            shape, previous=previous, resolution=resolution, n_rays=n_rays, min_depth=min_depth
        )
        starts[i] = rest
        saddles[i] = ls.saddle
        out["b"][i], out["e"][i], out["r"][i] = ls.barrier, ls.escape_barrier, ls.ray_barrier
        out["h"][i], out["m"][i] = ls.heading_change, ls.mass
    starts[:, 1] = wrap_angle(starts[:, 1])
    return LandscapeScan(
        variables=names,
        values=grid,
        start=starts,
        barrier=out["b"],
        escape_barrier=out["e"],
        ray_barrier=out["r"],
        heading_change=out["h"],
        saddle=saddles,
        mass=out["m"],
        start_mode=mode,
        resolution=float(resolution),
        label=label,
    )
