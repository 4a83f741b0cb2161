"""The symmetric protocol over slope angle and downhill direction (docs/terrain.md).

A terrain sweep runs the symmetric protocol (docs/protocols.md) of one robot on each ground of
a grid of slopes x downhill directions, every other property of the ground (friction,
compliance, roughness) the base ground's. Its folder ``DIR`` holds ``terrain.json`` (the grid
and the base configuration) and one ordinary sweep folder per ground (``slope-15_dir-90``,
written by :func:`selfright.experiments.runners.run_sweep`), so every part resumes as a sweep
does and a finished folder is read back with :func:`read_terrain_sweep`. On a level ground the
direction is moot: slope 0 is one part (``slope-0``), shared by every direction, and on a level
base ground it is exactly the level symmetric sweep.

A trial's seed depends on its cell and index only (:func:`~selfright.experiments.protocols.trial_seed`),
so every ground runs the same trial-to-trial variation: the grounds are compared with common
random numbers.
"""

from __future__ import annotations

import dataclasses
import json
import math
import time
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from selfright.errors import InputError, check_trial_count, parse_json_object
from selfright.experiments.protocols import SymmetricConfig, config_document
from selfright.experiments.runners import Runner, run_sweep
from selfright.experiments.summary import SweepSummary, read_summary
from selfright.file_safety import folder_lock, publish_text
from selfright.geometry.ground import SLOPE_MAX, Ground
from selfright.units import DEG

TERRAIN_SLOPES = tuple(d * DEG for d in range(0, 31, 5))
"""Slopes of the default terrain sweep (rad): 0, 5, ..., 30 deg (docs/terrain.md)."""
TERRAIN_DIRECTIONS = (0.0, 90.0 * DEG, 180.0 * DEG)
"""Downhill directions of the default terrain sweep (rad): facing downhill, across, uphill."""
TERRAIN_JSON = "terrain.json"
"""The terrain sweep's document in its folder: the grid and the base configuration."""
BOUNDARY_P = 0.5
"""P_right at and above which an opening rights (:meth:`TerrainSweepResult.boundary_opening`)."""


def _axis(name: str, values: object, lo: float, hi: float) -> tuple[float, ...]:
    """A grid axis in [lo, hi) (rad), distinct finite numbers, sorted."""
    if isinstance(values, (str, bytes)) or not isinstance(values, (tuple, list)) or not values:
        raise InputError(f"{name} must be a non-empty sequence of angles in rad")
    out = []
    for v in values:
        if isinstance(v, bool) or not isinstance(v, (int, float)) or not math.isfinite(v):
            raise InputError(f"{name} values must be finite numbers, got {v!r}")
        if not lo <= float(v) < hi:
            raise InputError(
                f"{name} values must be in [{math.degrees(lo):g}, {math.degrees(hi):g}) deg, "
                f"got {math.degrees(float(v)):.6g} deg"
            )
        out.append(float(v))
    if len(set(out)) != len(out):
        raise InputError(f"{name} values must be distinct")
    return tuple(sorted(out))


@dataclass(frozen=True)
class TerrainPart:
    """One ground of a terrain sweep and the sweep that runs on it.

    Attributes
    ----------
    slope : float
        Slope (rad).
    slope_dir : float
        Downhill direction from the robot's initial heading (rad); 0 at slope 0.
    folder : str
        The part's sweep folder, relative to the terrain sweep's.
    config : SymmetricConfig
        The symmetric protocol on this ground.
    """

    slope: float  # rad
    slope_dir: float  # rad
    folder: str
    config: SymmetricConfig


@dataclass(frozen=True)
class TerrainSweep:
    """The symmetric protocol of :attr:`base` on every ground of slopes x directions.

    Attributes
    ----------
    base : SymmetricConfig
        The protocol (robot, openings, speeds, trials, seed, variation, hold) and the base
        ground, whose slope must be 0: its friction, compliance and roughness are every
        part's.
    slopes : tuple of float
        Slopes (rad), distinct, in [0, 60 deg); sorted.
    slope_dirs : tuple of float
        Downhill directions (rad), distinct, in [0, 360 deg); sorted (docs/terrain.md:
        0 facing downhill, 90 deg across, 180 deg uphill).
    """

    base: SymmetricConfig
    slopes: tuple[float, ...] = TERRAIN_SLOPES  # rad
    slope_dirs: tuple[float, ...] = TERRAIN_DIRECTIONS  # rad

    def __post_init__(self) -> None:
        if not isinstance(self.base, SymmetricConfig):
            raise InputError("a terrain sweep's base must be a SymmetricConfig")
        if not self.base.ground.is_level:
            raise InputError(
                "a terrain sweep's base ground must be level: the sweep sets the slope"
            )
        object.__setattr__(self, "slopes", _axis("slopes", self.slopes, 0.0, SLOPE_MAX))
        object.__setattr__(
            self, "slope_dirs", _axis("slope_dirs", self.slope_dirs, 0.0, 2.0 * math.pi)
        )
        n_parts = len(self.parts())
        check_trial_count(
            f"{n_parts} grounds x {self.base.n_trials} trials",
            n_parts * self.base.n_trials,
            "use fewer slopes, directions, cells or trials per cell",
        )

    def ground(self, slope: float, slope_dir: float) -> Ground:
        """The ground of one part: the base ground on this slope (direction 0 at slope 0).

        Parameters
        ----------
        slope, slope_dir : float
            Slope and downhill direction (rad).
        """
        return dataclasses.replace(
            self.base.ground, slope=slope, slope_dir=slope_dir if slope > 0.0 else 0.0
        )

    def parts(self) -> tuple[TerrainPart, ...]:
        """Each distinct ground's part, slopes outer and directions inner (one at slope 0)."""
        out = []
        for s in self.slopes:
            for d in self.slope_dirs if s > 0.0 else (0.0,):
                name = f"slope-{math.degrees(s):g}" + (f"_dir-{math.degrees(d):g}" if s else "")
                ground = self.ground(s, d)
                config = dataclasses.replace(self.base, ground=ground)
                out.append(TerrainPart(s, d if s > 0.0 else 0.0, name, config))
        return tuple(out)

    def part(self, slope: float, slope_dir: float) -> TerrainPart:
        """The part of ``(slope, slope_dir)``.

        Parameters
        ----------
        slope, slope_dir : float
            Slope and downhill direction of the grid (rad).
        """
        d = slope_dir if slope > 0.0 else 0.0
        for p in self.parts():
            if p.slope == slope and p.slope_dir == d:
                return p
        raise InputError("no such ground in the terrain sweep")

    @property
    def n_trials(self) -> int:
        """Trials of the whole terrain sweep (slope 0 counted once)."""
        return len(self.parts()) * self.base.n_trials

    def document(self) -> dict[str, object]:
        """``terrain.json``: the grid (deg) and the base sweep's configuration document."""
        return {
            "experiment": "terrain",
            "slopes_deg": [round(math.degrees(s), 9) for s in self.slopes],
            "slope_dirs_deg": [round(math.degrees(d), 9) for d in self.slope_dirs],
            "base": config_document(self.base),
            "parts": [p.folder for p in self.parts()],
        }


@dataclass(frozen=True)
class TerrainSweepResult:
    """A finished terrain sweep: every part's summary on the grid (docs/terrain.md).

    Attributes
    ----------
    preset : str
        The robot's name.
    slopes, slope_dirs : tuple of float
        The grid (rad).
    theta_wing, omega_wing : tuple of float
        The symmetric protocol's openings (rad) and speeds (rad/s).
    trials_per_cell : int
    summaries : tuple of tuple of SweepSummary
        ``summaries[i][j]``: the sweep on slope i, direction j (slope 0: the same one for
        every direction).
    """

    preset: str
    slopes: tuple[float, ...]  # rad
    slope_dirs: tuple[float, ...]  # rad
    theta_wing: tuple[float, ...]  # rad
    omega_wing: tuple[float, ...]  # rad/s
    trials_per_cell: int  # -
    summaries: tuple[tuple[SweepSummary, ...], ...]

    def grid(self, quantity: str) -> np.ndarray:
        """``quantity`` of every cell, shape (n_slopes, n_directions, n_theta, n_omega), NaN
        where undefined.

        Parameters
        ----------
        quantity : str
            As :meth:`SweepSummary.values` takes it: ``p_right``, ``t_right_mean``,
            ``outcome:slid``, ...
        """
        return np.array([[s.grid(quantity)[2] for s in row] for row in self.summaries], dtype=float)

    def p_right_by_opening(self) -> np.ndarray:
        """P_right of each opening over every speed, shape (n_slopes, n_directions,
        n_theta): the fraction of all of its trials that righted."""
        success = self.grid("outcome:success")
        n = self.grid("n_trials")
        return np.nansum(success, axis=3) / np.nansum(n, axis=3)

    def boundary_opening(self) -> np.ndarray:
        """The smallest opening of the grid (rad) whose P_right is at least
        :data:`BOUNDARY_P` at each speed, shape (n_slopes, n_directions, n_omega); NaN where
        no opening of the grid rights that often."""
        p = self.grid("p_right")
        theta = np.asarray(self.theta_wing)
        ok = p >= BOUNDARY_P
        first = np.argmax(ok, axis=2)
        out = theta[first]
        return np.where(ok.any(axis=2), out, np.nan)

    def outcome_fractions(self, outcomes: tuple[str, ...]) -> np.ndarray:
        """The fraction of all trials of each ground with each outcome, shape
        (n_slopes, n_directions, len(outcomes)).

        Parameters
        ----------
        outcomes : tuple of str
            Outcome names (:data:`selfright.experiments.summary.OUTCOME_KEYS`).
        """
        n = np.nansum(self.grid("n_trials"), axis=(2, 3))
        counts = [np.nansum(self.grid(f"outcome:{k}"), axis=(2, 3)) for k in outcomes]
        return np.stack(counts, axis=-1) / n[..., None]


@dataclass(frozen=True)
class TerrainRun:
    """A run of a terrain sweep: its result and how much of it this run computed.

    Attributes
    ----------
    result : TerrainSweepResult
    directory : Path
    n_computed, n_reused : int
        Trials simulated by this run and trials found stored.
    wall_time : float
        Duration of this run (s).
    """

    result: TerrainSweepResult
    directory: Path
    n_computed: int  # -
    n_reused: int  # -
    wall_time: float  # s


def _check_folder(out: Path, text: str) -> None:
    """Refuse a folder that holds another terrain sweep, or a sweep or design of its own."""
    held = out / TERRAIN_JSON
    if held.exists():
        if held.read_text() != text:
            raise InputError(
                f"{out} holds another terrain sweep ({TERRAIN_JSON} differs); "
                "choose another --out or the same grid and protocol"
            )
    elif out.exists() and any((out / f).exists() for f in ("config.json", "design.json")):
        raise InputError(f"{out} holds a sweep or design folder, not a terrain sweep")


def run_terrain_sweep(
    sweep: TerrainSweep,
    out: str | Path,
    runner: Runner | None = None,
    progress: bool = False,
) -> TerrainRun:
    """Run (or resume) ``sweep`` into ``out``: ``terrain.json`` and one sweep folder per
    ground, each run by :func:`~selfright.experiments.runners.run_sweep` (docs/terrain.md).

    Parameters
    ----------
    sweep : TerrainSweep
    out : str or Path
        The terrain sweep's folder; a folder of the same sweep is resumed, one of another
        refused (:class:`InputError`).
    runner : Runner or None
        As :func:`~selfright.experiments.runners.run_sweep` takes it.
    progress : bool
        Draw each part's progress bar.
    """
    t0 = time.perf_counter()
    out = Path(out)
    text = json.dumps(sweep.document(), indent=2, sort_keys=True) + "\n"
    _check_folder(out, text)
    n_computed = n_reused = 0
    with folder_lock(out, "terrain sweep"):
        if not (out / TERRAIN_JSON).exists():
            publish_text(out / TERRAIN_JSON, text)
        for part in sweep.parts():
            done = run_sweep(part.config, out / part.folder, runner=runner, progress=progress)
            n_computed += done.n_computed
            n_reused += done.n_reused
    result = read_terrain_sweep(out)
    return TerrainRun(result, out, n_computed, n_reused, time.perf_counter() - t0)


def read_terrain_sweep(directory: str | Path) -> TerrainSweepResult:
    """The result of a finished terrain sweep folder.

    Parameters
    ----------
    directory : str or Path
        A folder :func:`run_terrain_sweep` wrote; an unfinished one raises
        :class:`InputError`.
    """
    folder = Path(directory)
    path = folder / TERRAIN_JSON
    if not path.exists():
        raise InputError(f"{folder} holds no terrain sweep ({TERRAIN_JSON})")
    doc = parse_json_object(path.read_text(), f"terrain sweep {path}")
    try:
        slopes = tuple(float(s) * DEG for s in doc["slopes_deg"])
        dirs = tuple(float(d) * DEG for d in doc["slope_dirs_deg"])
        base = doc["base"]
        grid = base["grid_deg"]
        theta = tuple(float(x) * DEG for x in grid["theta_wing"])
        omega = tuple(float(x) * DEG for x in grid["omega_wing"])
        preset, trials = str(base["preset"]), int(base["trials_per_cell"])
    except (KeyError, TypeError, ValueError) as exc:
        raise InputError(f"{path} is not a terrain sweep document ({exc})") from None
    rows = []
    for s in slopes:
        row = []
        for d in dirs:
            name = f"slope-{math.degrees(s):g}" + (f"_dir-{math.degrees(d):g}" if s else "")
            if not (folder / name / "summary.json").exists():
                raise InputError(
                    f"{folder} holds an unfinished terrain sweep ({name}); run it again to finish"
                )
            row.append(read_summary(folder / name))
        rows.append(tuple(row))
    return TerrainSweepResult(preset, slopes, dirs, theta, omega, trials, tuple(rows))


def run_grounds(
    base: SymmetricConfig,
    grounds: dict[str, Ground],
    out: str | Path,
    runner: Runner | None = None,
) -> dict[str, SweepSummary]:
    """The symmetric protocol of ``base`` on each of ``grounds``, one sweep folder each
    (``out/<label>``, resumable as any sweep): compliant or rough ground against the rigid
    plane, for instance (docs/terrain.md).

    Parameters
    ----------
    base : SymmetricConfig
        The protocol; its own ground is replaced by each of ``grounds``.
    grounds : dict of str to Ground
        Each ground by its label, a folder name.
    out : str or Path
        The folder of the sweep folders.
    runner : Runner or None
        As :func:`~selfright.experiments.runners.run_sweep` takes it.

    Returns
    -------
    dict of str to SweepSummary
        Each ground's summary, by label.
    """
    out = Path(out)
    return {
        label: run_sweep(dataclasses.replace(base, ground=g), out / label, runner=runner).summary
        for label, g in grounds.items()
    }
