"""The study's experiment protocols as named, seeded grids of trials (docs/protocols.md).

An experiment is a frozen configuration (:class:`SymmetricConfig`, :class:`AsymmetricConfig`)
built by a named constructor of the registry :data:`EXPERIMENTS`, of a :class:`Morphology` or
of an assembly's robot (:class:`AssemblyRobot`); a schedule sweep
(:mod:`selfright.experiments.schedule_sweep`) is one more configuration of the same kind. It
expands into cells (one opening command of both wings) and trials (a cell, a trial index and a
seed).

Seeds. Each trial's seed is derived from the root seed and the trial's key alone,

.. math:: \\mathrm{seed} = \\lfloor \\mathrm{SHA256}(\\mathrm{key} \\,|\\, \\mathrm{root})_{0..7}
          / 2 \\rfloor,

where the key names the experiment, the robot, the cell's grid values (in their units,
:func:`grid_factor`: degrees for angles; six decimals) and the trial index. A trial's result therefore depends on nothing else: not on the
batch it runs in, the order of the grid, the number of workers, nor on Python's per-process
``hash``. Seeds lie in [0, 2**63) so that they fit a signed 64-bit Parquet column.

Duration. A trial simulates its opening (theta / omega of the slower wing) plus ``hold``
seconds at most (:data:`HOLD`); it stops earlier once at rest (docs/simulation.md).

Fingerprint. :func:`config_document` lists everything a result depends on (experiment,
morphology, grid, trials, root seed, variation, hold time, MuJoCo release, model hash, and the
selfright release and a digest of the simulation's source); the results store refuses to mix
results of two documents whose :func:`fingerprint` differ.
"""

from __future__ import annotations

import ast
import dataclasses
import hashlib
import importlib
import json
import math
import numbers
from collections.abc import Callable, Sequence
from dataclasses import dataclass
from pathlib import Path
from typing import ClassVar

import mujoco

from selfright import presets
from selfright.errors import (
    MAX_TRIALS,
    InputError,
    check_choice,
    check_positive_int,
    check_trial_count,
)
from selfright.geometry.ground import LEVEL_GROUND, Ground, ground_document
from selfright.geometry.morphology import Morphology, to_toml_dict
from selfright.models.opening import actuation_time, asymmetric_speeds
from selfright.sim.model import model_hash, options_on
from selfright.sim.robot import Robot
from selfright.sim.trial import TrialSpec
from selfright.trials.spec import Variation
from selfright.units import DEG

SYMMETRIC_THETA_WING = tuple(d * DEG for d in range(40, 71, 5))
"""Symmetric protocol's openings theta_wing (rad): 40, 45, ..., 70 deg (docs/protocols.md)."""
SYMMETRIC_OMEGA_WING = tuple(d * DEG for d in (25, 50, 75, 100, 125))
"""Symmetric protocol's opening speeds omega_wing (rad/s): 25, 50, ..., 125 deg/s (docs/protocols.md)."""
SYMMETRIC_TRIALS = {"robot-83g": 3, "robot-100g": 1}
"""Trials per cell of the study's symmetric sweeps; any other morphology gets 3 (docs/protocols.md)."""
ASYMMETRIC_THETA = tuple(d * DEG for d in range(25, 71, 5))
"""Asymmetric protocol's openings theta_L and theta_R (rad): 25, 30, ..., 70 deg (docs/protocols.md)."""
ASYMMETRIC_TRIALS = 10
"""Trials per cell of the asymmetric protocol (docs/protocols.md)."""
DEFAULT_PRESET = {"symmetric": "robot-83g", "asymmetric": "robot-100g"}
"""The study's morphology for each protocol (docs/protocols.md)."""
HOLD = 1.5
"""Simulated time after the nominal end of the opening, at most (s). A trial stops earlier
once at rest (docs/simulation.md); 1.5 s covers the fall and the rocking after impact (assumed)."""


RESULT_MODULES = (
    "selfright.geometry.morphology",
    "selfright.geometry.shape",
    "selfright.geometry.orientation",
    "selfright.trials.analysis",
    "selfright.trials.righting_path",
    "selfright.sim.model",
    "selfright.sim.robot",
    "selfright.models.opening",
    "selfright.sim.rollout",
    "selfright.trials.spec",
    "selfright.sim.trial",
)
"""The modules whose code computes a trial's result."""


def _code_without_docstrings(source: str) -> bytes:
    """The syntax tree of ``source`` with its docstrings removed, as text: comments, layout
    and documentation do not change results, so they do not change the digest either."""
    tree = ast.parse(source)
    for node in ast.walk(tree):
        body = getattr(node, "body", None)
        if (
            isinstance(node, (ast.Module, ast.ClassDef, ast.FunctionDef, ast.AsyncFunctionDef))
            and body
            and isinstance(body[0], ast.Expr)
            and isinstance(body[0].value, ast.Constant)
            and isinstance(body[0].value.value, str)
        ):
            node.body = body[1:] or [ast.Pass()]
    return ast.dump(tree).encode()


def _source_digest() -> str:
    h = hashlib.sha256()
    for name in RESULT_MODULES:
        path = getattr(importlib.import_module(name), "__file__", None)
        h.update(name.encode())
        if path and path.endswith(".py"):
            h.update(_code_without_docstrings(Path(path).read_text()))
        else:
            h.update(b"?")
    return h.hexdigest()


CODE_DIGEST = _source_digest()
"""SHA-256 of the code of :data:`RESULT_MODULES` as imported (their syntax trees without
docstrings): results computed by other code are never mixed with these (the fingerprint and
the Dask workers' check carry it)."""


@dataclass(frozen=True, eq=False)
class AssemblyRobot:
    """An assembly file's robot as a sweep runs it (docs/experiments.md, docs/robots.md).

    It stands in a configuration where a :class:`Morphology` would: the trials simulate
    :attr:`robot`, the rows and the configuration name it :attr:`name`, and the configuration
    document holds :attr:`digest` and the model hash in place of the morphology table.

    Attributes
    ----------
    name : str
        The assembly's name (the rows' ``preset``).
    robot : Robot
        The simulator's description (:func:`selfright.sim.robot_assembly.robot_of_assembly`).
    digest : str
        SHA-256 (hex) of the assembly file's text.
    variation : Variation
        The file's own ``[variation]`` (the assumed values where it has none).
    """

    name: str
    robot: Robot
    digest: str
    variation: Variation

    def opening_max(self, side: int) -> float:
        """The upper end of an opening's command range (rad).

        Parameters
        ----------
        side : int
            0 for the left opening, 1 for the right.
        """
        return float(self.robot.opening_range(side)[1])


SweepRobot = Morphology | AssemblyRobot
"""What a sweep configuration runs: the study's parametric robot or an assembly's."""


def assembly_robot(path: str | Path) -> AssemblyRobot:
    """Read an assembly file as the :class:`AssemblyRobot` that sweeps and designs run.

    Parameters
    ----------
    path : str or Path
        An assembly file with ``[servo]``, ``[trial]`` and ``[contact]`` tables
        (docs/robots.md); bad input raises :class:`InputError` (one line, naming the key).
    """
    from selfright.geometry.assembly import load_assembly
    from selfright.sim.robot_assembly import robot_of_assembly
    from selfright.trials.spec import variation_from_toml_dict

    p = Path(path)
    asm = load_assembly(p)
    robot = robot_of_assembly(asm)
    own = variation_from_toml_dict(asm.variation or {}, presets.ASSUMED_VARIATION, source=str(p))
    digest = hashlib.sha256(p.read_bytes()).hexdigest()
    return AssemblyRobot(asm.name, robot, digest, own)


def sim_robot(robot: SweepRobot | Robot) -> Morphology | Robot:
    """What the simulator runs for ``robot``: the morphology, or the assembly's description.

    Parameters
    ----------
    robot : Morphology, AssemblyRobot or Robot
    """
    return robot.robot if isinstance(robot, AssemblyRobot) else robot


def theta_max(robot: SweepRobot, side: int | None = None) -> float:
    """The largest opening of ``robot`` (rad): ``theta_wing_max``, or the upper end of an
    assembly opening's command range (``side`` None: the smaller of the two).

    Parameters
    ----------
    robot : Morphology or AssemblyRobot
    side : int or None
        0 for the left opening, 1 for the right, None for both.
    """
    if isinstance(robot, Morphology):
        return robot.theta_wing_max
    if side is None:
        return min(robot.opening_max(0), robot.opening_max(1))
    return robot.opening_max(side)


def _default_variation(morphology: SweepRobot) -> Variation:
    if isinstance(morphology, AssemblyRobot):
        return morphology.variation
    return presets.default_variation(morphology)


@dataclass(frozen=True)
class Cell:
    """One cell of an experiment grid: the opening command of both wings (docs/simulation.md, docs/protocols.md).

    Attributes
    ----------
    index : int
        Position in the experiment's cell order, from 0.
    theta_left, theta_right : float
        Final opening of the left and right wing (rad).
    omega_left, omega_right : float
        Mean opening speed of the left and right wing (rad/s).
    keys : tuple of (str, float)
        The cell's grid coordinates in SI: ``(("theta_wing", rad), ("omega_wing", rad/s))``
        for the symmetric protocol, ``(("theta_left", rad), ("theta_right", rad))`` for the
        asymmetric one.
    """

    index: int  # -, position in the experiment's cell order
    theta_left: float  # rad, final opening of the left wing
    theta_right: float  # rad
    omega_left: float  # rad/s, mean opening speed of the left wing
    omega_right: float  # rad/s
    keys: tuple[tuple[str, float], ...]  # grid coordinates (rad, rad/s)


@dataclass(frozen=True)
class PlannedTrial:
    """One trial of an experiment: its cell, index within the cell, key, seed and spec.

    Attributes
    ----------
    cell : Cell
    trial : int
        Index within the cell, from 0.
    key : str
        Canonical trial key (:func:`trial_key`).
    seed : int
        The trial's seed (:func:`trial_seed`), in [0, 2**63).
    spec : TrialSpec
        What the simulation runs: the cell's command, the seed, the variation and the duration
        (opening plus ``hold``).
    """

    cell: Cell
    trial: int  # -, index within the cell, 0-based
    key: str  # canonical trial key (see the module docstring)
    seed: int  # -, in [0, 2**63)
    spec: TrialSpec


class ExperimentConfig:
    """Behaviour shared by the experiment configurations (docs/protocols.md)."""

    experiment: ClassVar[str]
    grid_keys: ClassVar[tuple[str, ...]]
    morphology: SweepRobot
    trials_per_cell: int
    root_seed: int
    variation: Variation
    hold: float
    ground: Ground

    def cells(self) -> tuple[Cell, ...]:
        """The grid's cells in their canonical order."""
        raise NotImplementedError

    @property
    def preset(self) -> str:
        """Name of the robot (a preset's name, the one a morphology file gives, or the
        assembly's)."""
        return self.morphology.name

    @property
    def robot(self) -> Morphology | Robot:
        """What the trials simulate (:func:`sim_robot` of :attr:`morphology`)."""
        return sim_robot(self.morphology)

    def trials(self) -> tuple[PlannedTrial, ...]:
        """Every trial, ordered by (cell, trial index); the seeds follow :func:`trial_seed`."""
        out = []
        for cell in self.cells():
            for i in range(self.trials_per_cell):
                key = trial_key(self.experiment, self.preset, cell.keys, i)
                seed = trial_seed(key, self.root_seed)
                spec = self.trial_spec(cell, seed)
                out.append(PlannedTrial(cell=cell, trial=i, key=key, seed=seed, spec=spec))
        return tuple(out)

    def trial_spec(self, cell: Cell, seed: int) -> TrialSpec:
        """What the simulation runs for a trial of ``cell`` with ``seed``: the cell's opening
        for ``opening + hold`` seconds at most.

        Parameters
        ----------
        cell : Cell
        seed : int
        """
        opening = max(
            actuation_time(cell.theta_left, cell.omega_left),
            actuation_time(cell.theta_right, cell.omega_right),
        )
        return TrialSpec(
            theta_left=cell.theta_left,
            theta_right=cell.theta_right,
            omega_left=cell.omega_left,
            omega_right=cell.omega_right,
            seed=seed,
            variation=self.variation,
            duration=opening + self.hold,
        )

    def grid(self) -> dict[str, tuple[float, ...]]:
        """The grid's axes by key name (SI: rad or rad/s), in the order of :attr:`grid_keys`."""
        return {k: getattr(self, k) for k in self.grid_keys}

    def grid_document(self) -> dict[str, object]:
        """The grid's entries of the configuration document: ``grid_deg`` (each axis in
        degrees) and ``cells`` (each cell's theta_L, theta_R, omega_L, omega_R in degrees)."""
        return {
            "grid_deg": {k: [grid_deg(x) for x in v] for k, v in self.grid().items()},
            "cells": [
                [
                    grid_deg(c.theta_left),
                    grid_deg(c.theta_right),
                    grid_deg(c.omega_left),
                    grid_deg(c.omega_right),
                ]
                for c in self.cells()
            ],
        }

    @property
    def n_trials(self) -> int:
        """Number of trials of the whole experiment."""
        return len(self.cells()) * self.trials_per_cell

    def _check_common(self) -> None:
        if not isinstance(self.morphology, (Morphology, AssemblyRobot)):
            raise InputError("morphology must be a selfright Morphology or an AssemblyRobot")
        if self.variation is None:  # the preset's own (selfright.presets.default_variation)
            object.__setattr__(self, "variation", _default_variation(self.morphology))
        check_positive_int("trials_per_cell", self.trials_per_cell, lo=1)
        check_positive_int("root_seed", self.root_seed, lo=0)
        if not isinstance(self.variation, Variation):
            raise InputError("variation must be a selfright.trials.spec.Variation")
        if not isinstance(self.ground, Ground):
            raise InputError("ground must be a selfright.geometry.ground.Ground")
        if (
            isinstance(self.hold, bool)
            or not isinstance(self.hold, numbers.Real)
            or not 0.0 < self.hold <= 60.0
        ):
            raise InputError(f"hold must be a number in (0, 60] s, got {self.hold!r}")

    def _check_trial_budget(self) -> None:
        """Refuse a plan of more than :data:`selfright.errors.MAX_TRIALS` trials, before the
        cells and trials are built (docs/inputs.md)."""
        n_cells = math.prod(len(v) for v in self.grid().values())
        check_trial_count(
            f"{n_cells} cells x {self.trials_per_cell} trials per cell",
            n_cells * self.trials_per_cell,
            f"use at most {max(1, MAX_TRIALS // n_cells)} trials per cell or a smaller grid",
        )


@dataclass(frozen=True)
class SymmetricConfig(ExperimentConfig):
    """The symmetric protocol (docs/protocols.md): both wings open to theta_wing at omega_wing.

    Cells run over ``theta_wing`` (outer) x ``omega_wing`` (inner).

    Attributes
    ----------
    morphology : Morphology or AssemblyRobot
        The robot (an assembly's: its openings' command ranges bound the grid).
    theta_wing : tuple of float
        Openings of both wings (rad), distinct, in (0, ``morphology.theta_wing_max``].
    omega_wing : tuple of float
        Mean opening speeds (rad/s), distinct, > 0.
    trials_per_cell : int
        Trials in each cell, >= 1.
    root_seed : int
        Root of every trial's seed (:func:`trial_seed`), >= 0.
    variation : Variation, optional
        Trial-to-trial variation; None (default): the preset's own
        (:func:`selfright.presets.default_variation`).
    hold : float
        Simulated time after the opening ends, at most (s), in (0, 60].
    ground : Ground
        The ground of every trial (docs/terrain.md); level by default.
    """

    experiment: ClassVar[str] = "symmetric"
    grid_keys: ClassVar[tuple[str, str]] = ("theta_wing", "omega_wing")

    morphology: SweepRobot
    theta_wing: tuple[float, ...] = SYMMETRIC_THETA_WING  # rad
    omega_wing: tuple[float, ...] = SYMMETRIC_OMEGA_WING  # rad/s
    trials_per_cell: int = 3  # -
    root_seed: int = 0  # -
    variation: Variation = None  # type: ignore[assignment]  # None: the preset's own
    hold: float = HOLD  # s, simulated time after the opening ends, at most
    ground: Ground = LEVEL_GROUND  # the ground of every trial (docs/terrain.md)

    def __post_init__(self) -> None:
        self._check_common()
        object.__setattr__(
            self,
            "theta_wing",
            check_grid("theta_wing", self.theta_wing, 0.0, theta_max(self.morphology), unit="rad"),
        )
        object.__setattr__(
            self, "omega_wing", check_grid("omega_wing", self.omega_wing, 0.0, None, unit="rad/s")
        )
        self._check_trial_budget()

    def cells(self) -> tuple[Cell, ...]:
        """The cells, theta_wing outer and omega_wing inner."""
        out: list[Cell] = []
        for theta in self.theta_wing:
            for omega in self.omega_wing:
                out.append(
                    Cell(
                        index=len(out),
                        theta_left=theta,
                        theta_right=theta,
                        omega_left=omega,
                        omega_right=omega,
                        keys=(("theta_wing", theta), ("omega_wing", omega)),
                    )
                )
        return tuple(out)


@dataclass(frozen=True)
class AsymmetricConfig(ExperimentConfig):
    """The asymmetric protocol (docs/simulation.md, docs/protocols.md): the wings open to theta_L and theta_R.

    Both wings start and stop together and the larger opening moves at 125 deg/s, as
    :func:`selfright.models.opening.asymmetric_speeds` computes. Cells run over ``theta_left``
    (outer) x ``theta_right`` (inner).

    Attributes
    ----------
    morphology : Morphology or AssemblyRobot
        The robot (an assembly's: its openings' command ranges bound the grid).
    theta_left, theta_right : tuple of float
        Openings of the left and right wing (rad), distinct, in
        (0, ``morphology.theta_wing_max``].
    trials_per_cell : int
        Trials in each cell, >= 1.
    root_seed : int
        Root of every trial's seed (:func:`trial_seed`), >= 0.
    variation : Variation, optional
        Trial-to-trial variation; None (default): the preset's own
        (:func:`selfright.presets.default_variation`).
    hold : float
        Simulated time after the opening ends, at most (s), in (0, 60].
    ground : Ground
        The ground of every trial (docs/terrain.md); level by default.
    """

    experiment: ClassVar[str] = "asymmetric"
    grid_keys: ClassVar[tuple[str, str]] = ("theta_left", "theta_right")

    morphology: SweepRobot
    theta_left: tuple[float, ...] = ASYMMETRIC_THETA  # rad
    theta_right: tuple[float, ...] = ASYMMETRIC_THETA  # rad
    trials_per_cell: int = ASYMMETRIC_TRIALS  # -
    root_seed: int = 0  # -
    variation: Variation = None  # type: ignore[assignment]  # None: the preset's own
    hold: float = HOLD  # s, simulated time after the opening ends, at most
    ground: Ground = LEVEL_GROUND  # the ground of every trial (docs/terrain.md)

    def __post_init__(self) -> None:
        self._check_common()
        for side, name in enumerate(("theta_left", "theta_right")):
            hi = theta_max(self.morphology, side)
            object.__setattr__(
                self, name, check_grid(name, getattr(self, name), 0.0, hi, unit="rad")
            )
        self._check_trial_budget()

    def cells(self) -> tuple[Cell, ...]:
        """The cells, theta_left outer and theta_right inner."""
        out: list[Cell] = []
        for tl in self.theta_left:
            for tr in self.theta_right:
                wl, wr = asymmetric_speeds(tl, tr)
                out.append(
                    Cell(
                        index=len(out),
                        theta_left=tl,
                        theta_right=tr,
                        omega_left=float(wl),
                        omega_right=float(wr),
                        keys=(("theta_left", tl), ("theta_right", tr)),
                    )
                )
        return tuple(out)


def check_grid(
    name: str, values: object, lo: float, hi: float | None, *, unit: str
) -> tuple[float, ...]:
    """Return a grid axis as a tuple of floats after checking it (docs/inputs.md).

    The axis must be a non-empty sequence of distinct finite numbers in ``(lo, hi]``;
    anything else (an empty or malformed grid) raises :class:`InputError` naming ``name``.

    Parameters
    ----------
    name : str
        The axis, as error messages name it (``"theta_wing"``).
    values : object
        The axis given (rad or rad/s).
    lo : float
        Exclusive lower bound.
    hi : float or None
        Inclusive upper bound (with a relative slack of 1e-12); None: no upper bound.
    unit : str
        Unit of the values, for error messages (``"rad"``).
    """
    if isinstance(values, (str, bytes)) or not isinstance(values, Sequence):
        raise InputError(f"{name} grid must be a sequence of numbers in {unit}")
    if len(values) == 0:
        raise InputError(f"{name} grid must not be empty")
    out = []
    rng = f"in ({lo:g}, {hi:g}] {unit}" if hi is not None else f"> {lo:g} {unit}"
    for v in values:
        if isinstance(v, bool) or not isinstance(v, numbers.Real) or not math.isfinite(v):
            raise InputError(f"{name} grid values must be finite numbers {rng}, got {v!r}")
        x = float(v)
        # A relative slack of 1e-12 lets a limit given in degrees survive the conversion to rad.
        if x <= lo or (hi is not None and x > hi * (1.0 + 1e-12)):
            raise InputError(f"{name} grid values must be {rng}, got {x:g}")
        out.append(x)
    keys = [_key_value(x) for x in out]
    if len(set(keys)) != len(keys):
        raise InputError(f"{name} grid values must be distinct, got a repeated value")
    return tuple(out)


def grid_deg(x: float) -> float:
    """A grid coordinate in degrees (or deg/s), rounded to 1e-9 so that the conversion does
    not show in tables (125 deg/s, not 125.00000000000001).

    Parameters
    ----------
    x : float
        The coordinate (rad or rad/s).
    """
    return round(x / DEG, 9)


def grid_factor(key: str) -> float:
    """SI units per unit of grid key ``key``'s values in tables and keys (docs/experiments.md).

    The protocols' keys (``theta_*``, ``omega_*``) and keys whose name ends in ``_deg`` or
    ``_deg_s`` are in degrees (pi/180 rad per unit); any other key is in the SI unit its suffix
    names (``_s``, ``_hz``, ``count``, ``friction``): 1.

    Parameters
    ----------
    key : str
        A grid key: ``theta_wing``, ``wing.0.to_deg``, ``all.1.delay_s``, ...
    """
    if "." not in key and key.split("_")[0] in ("theta", "omega"):
        return DEG
    return DEG if key.endswith(("_deg", "_deg_s")) else 1.0


def grid_value(key: str, x: float) -> float:
    """A grid coordinate in its key's unit (:func:`grid_factor`), rounded to 1e-9; for the
    protocols' keys the same as :func:`grid_deg`.

    Parameters
    ----------
    key : str
        The grid key.
    x : float
        The coordinate (SI).
    """
    return round(x / grid_factor(key), 9)


def _key_value(x: float, key: str = "theta") -> str:
    """A grid coordinate as it appears in trial keys: in its key's unit (degrees or deg/s for
    the protocols' keys) with six decimals."""
    return f"{x / grid_factor(key):.6f}"


def trial_key(experiment: str, preset: str, keys: Sequence[tuple[str, float]], trial: int) -> str:
    """The canonical key of one trial, e.g. ``symmetric/robot-83g/theta_wing=40.000000/...``.

    Grid coordinates (SI) appear in their key's unit (:func:`grid_factor`: degrees for angles
    and angular speeds) with six decimals, so a value that went through a degree-radian round
    trip keeps its key.

    Parameters
    ----------
    experiment : str
        The protocol (``"symmetric"``, ``"asymmetric"``).
    preset : str
        Name of the morphology.
    keys : sequence of (str, float)
        The cell's grid coordinates (:attr:`Cell.keys`), SI.
    trial : int
        Index within the cell.
    """
    parts = [experiment, preset, *(f"{k}={_key_value(v, k)}" for k, v in keys), f"trial={trial}"]
    return "/".join(parts)


def trial_seed(key: str, root_seed: int) -> int:
    """The seed of the trial with ``key`` under ``root_seed`` (module docstring), in [0, 2**63).

    Parameters
    ----------
    key : str
        The trial's key (:func:`trial_key`).
    root_seed : int
        The experiment's root seed, >= 0.
    """
    check_positive_int("root_seed", root_seed, lo=0)
    digest = hashlib.sha256(f"{key}|root_seed={int(root_seed)}".encode()).digest()
    return int.from_bytes(digest[:8], "little") >> 1


def config_document(config: ExperimentConfig) -> dict[str, object]:
    """Everything a sweep's results depend on, as a JSON-ready dict (docs/protocols.md).

    Lengths, masses and angles of the morphology appear with their units in the key names, the
    grid in degrees, the variation as its fields. An assembly's robot appears as its name and
    the SHA-256 of its file (``assembly``) in place of the morphology table; the model hash
    covers everything else it simulates.

    Parameters
    ----------
    config : ExperimentConfig
        A :class:`SymmetricConfig`, :class:`AsymmetricConfig` or a schedule sweep.
    """
    doc: dict[str, object] = {
        "experiment": config.experiment,
        "preset": config.preset,
        **robot_document(config.morphology),
        **config.grid_document(),
        "trials_per_cell": config.trials_per_cell,
        "root_seed": config.root_seed,
        "variation": _plain(dataclasses.asdict(config.variation)),
        "hold_s": float(config.hold),
        "mujoco_version": mujoco.__version__,
        "model_hash": model_hash(config.robot, options_on(config.ground)),
        "selfright_version": _release(),
        "code_digest": CODE_DIGEST,
    }
    if config.ground != LEVEL_GROUND:
        # Only off the level ground, so that a level sweep's document is unchanged.
        doc["ground"] = ground_document(config.ground)
    return doc


@dataclass(frozen=True)
class GroundedRobot:
    """A sweep's robot on its ground, as a batch of trials carries it (docs/terrain.md).

    Attributes
    ----------
    robot : Morphology, AssemblyRobot or Robot
    ground : Ground
    """

    robot: SweepRobot | Robot
    ground: Ground

    @property
    def name(self) -> str:
        """The robot's name (the rows' ``preset``)."""
        return self.robot.name


def batch_robot(config: ExperimentConfig) -> SweepRobot | GroundedRobot:
    """What a batch of ``config``'s trials carries: the robot, on its ground if not level.

    Parameters
    ----------
    config : ExperimentConfig
    """
    if config.ground == LEVEL_GROUND:
        return config.morphology
    return GroundedRobot(config.morphology, config.ground)


def robot_document(robot: SweepRobot) -> dict[str, object]:
    """The robot's entry of a configuration document: ``morphology`` (the morphology file's
    table) or ``assembly`` (its name and file digest).

    Parameters
    ----------
    robot : Morphology or AssemblyRobot
    """
    if isinstance(robot, AssemblyRobot):
        return {"assembly": {"name": robot.name, "sha256": robot.digest}}
    return {"morphology": to_toml_dict(robot)}


def _release() -> str:
    from importlib import metadata

    try:
        return metadata.version("selfright")
    except metadata.PackageNotFoundError:
        return "unknown"


def _plain(obj: object) -> object:
    if isinstance(obj, dict):
        return {str(k): _plain(v) for k, v in obj.items()}
    if isinstance(obj, (list, tuple)):
        return [_plain(v) for v in obj]
    if isinstance(obj, float) or hasattr(obj, "dtype"):
        return float(obj)  # type: ignore[arg-type]
    return obj


def fingerprint(document: dict[str, object]) -> str:
    """SHA-256 (hex) of a configuration document in canonical JSON (sorted keys, repr floats).

    Parameters
    ----------
    document : dict
        A document of :func:`config_document`; it must hold finite numbers only.
    """
    text = json.dumps(document, sort_keys=True, separators=(",", ":"), allow_nan=False)
    return hashlib.sha256(text.encode()).hexdigest()


def symmetric(
    morphology: SweepRobot,
    *,
    trials_per_cell: int | None = None,
    root_seed: int = 0,
    theta_wing: Sequence[float] | None = None,
    omega_wing: Sequence[float] | None = None,
    variation: Variation | None = None,
    hold: float = HOLD,
    ground: Ground = LEVEL_GROUND,
) -> SymmetricConfig:
    """The symmetric protocol for ``morphology`` (docs/protocols.md).

    Parameters
    ----------
    morphology : Morphology or AssemblyRobot
    trials_per_cell : int, optional
        Trials in each cell, >= 1. Default: 3 (1 for ``robot-100g``, :data:`SYMMETRIC_TRIALS`).
    root_seed : int
        Root of every trial's seed, >= 0.
    theta_wing : sequence of float, optional
        Openings (rad). Default: :data:`SYMMETRIC_THETA_WING`.
    omega_wing : sequence of float, optional
        Mean opening speeds (rad/s). Default: :data:`SYMMETRIC_OMEGA_WING`.
    variation : Variation, optional
        Default: that of the preset the morphology is named after
        (:func:`selfright.presets.default_variation`).
    hold : float
        Simulated time after the opening ends, at most (s), in (0, 60].
    ground : Ground
        The ground of every trial (docs/terrain.md).
    """
    trials = (
        SYMMETRIC_TRIALS.get(morphology.name, 3) if trials_per_cell is None else trials_per_cell
    )
    return SymmetricConfig(
        morphology=morphology,
        theta_wing=SYMMETRIC_THETA_WING if theta_wing is None else tuple(theta_wing),
        omega_wing=SYMMETRIC_OMEGA_WING if omega_wing is None else tuple(omega_wing),
        trials_per_cell=trials,
        root_seed=root_seed,
        variation=_default_variation(morphology) if variation is None else variation,
        hold=hold,
        ground=ground,
    )


def asymmetric(
    morphology: SweepRobot,
    *,
    trials_per_cell: int | None = None,
    root_seed: int = 0,
    theta_left: Sequence[float] | None = None,
    theta_right: Sequence[float] | None = None,
    variation: Variation | None = None,
    hold: float = HOLD,
    ground: Ground = LEVEL_GROUND,
) -> AsymmetricConfig:
    """The asymmetric protocol for ``morphology`` (docs/protocols.md); the study used ``robot-100g``.

    Parameters
    ----------
    morphology : Morphology or AssemblyRobot
    trials_per_cell : int, optional
        Trials in each cell, >= 1. Default: :data:`ASYMMETRIC_TRIALS`.
    root_seed : int
        Root of every trial's seed, >= 0.
    theta_left, theta_right : sequence of float, optional
        Openings of the left and right wing (rad). Default: :data:`ASYMMETRIC_THETA`.
    variation : Variation, optional
        Default: that of the preset the morphology is named after
        (:func:`selfright.presets.default_variation`).
    hold : float
        Simulated time after the opening ends, at most (s), in (0, 60].
    ground : Ground
        The ground of every trial (docs/terrain.md).
    """
    return AsymmetricConfig(
        morphology=morphology,
        theta_left=ASYMMETRIC_THETA if theta_left is None else tuple(theta_left),
        theta_right=ASYMMETRIC_THETA if theta_right is None else tuple(theta_right),
        trials_per_cell=ASYMMETRIC_TRIALS if trials_per_cell is None else trials_per_cell,
        root_seed=root_seed,
        variation=_default_variation(morphology) if variation is None else variation,
        hold=hold,
        ground=ground,
    )


EXPERIMENTS: dict[str, Callable[..., ExperimentConfig]] = {
    "symmetric": symmetric,
    "asymmetric": asymmetric,
}
"""Named constructors of the protocols, the CLI's ``sweep`` choices."""


def get(name: str, morphology: SweepRobot, **options: object) -> ExperimentConfig:
    """The experiment called ``name`` for ``morphology``; unknown names raise InputError.

    Parameters
    ----------
    name : str
        A key of :data:`EXPERIMENTS`.
    morphology : Morphology or AssemblyRobot
    **options
        Keyword arguments of the protocol's constructor (:func:`symmetric`,
        :func:`asymmetric`).
    """
    check_choice("experiment", name, EXPERIMENTS)
    return EXPERIMENTS[name](morphology, **options)
