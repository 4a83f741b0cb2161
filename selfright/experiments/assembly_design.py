"""Design maps of an assembly's robot: P_right over schedule parameters and friction (docs/design.md).

An assembly design map varies one or two of

* ``friction``: the assembly's ``[contact] friction`` (the coefficient of every part without
  its own);
* a parameter of the base schedule, by the schedule sweep's keys ``VARIABLE.K.FIELD`` and
  ``all.K.FIELD`` (:mod:`selfright.experiments.schedule_sweep`), in the field's file unit;

and computes ``p_right`` at every point: the P_right of the one-cell sweep at that point, the
schedule sweep's (with ``--schedule``) or the symmetric protocol's at one opening and speed
(without). With friction unchanged it is exactly the P_right that ``selfright sweep schedule``
or ``selfright sweep symmetric --assembly`` gives for that cell. The folder is a design folder
(:mod:`selfright.experiments.design`): the same store, resume and figures.
"""

from __future__ import annotations

import dataclasses
import itertools
import math
from dataclasses import dataclass

from selfright.errors import InputError, check_positive_int, check_range
from selfright.experiments import protocols
from selfright.experiments.protocols import AssemblyRobot, ExperimentConfig
from selfright.experiments.schedule_sweep import (
    FIELDS,
    ScheduleConfig,
    key_targets,
    schedule_keys,
    schedule_sweep,
)
from selfright.sim.schedule import Schedule, schedule_text
from selfright.trials.spec import Variation
from selfright.units import DEG
from selfright.vary import VaryAxis

FRICTION = "friction"
"""The key of the assembly's ``[contact] friction``."""
MEASURES = ("p_right",)
"""The measures of an assembly design map."""


@dataclass(frozen=True)
class AssemblyPoint:
    """One grid point of an assembly design map.

    Attributes
    ----------
    index : int
        Position in the map's point order (first axis outer), from 0.
    values : tuple of float
        The varied keys' values, in their units, in the order of the axes.
    """

    index: int
    values: tuple[float, ...]


@dataclass(frozen=True)
class AssemblyDesignConfig:
    """A design map of an assembly's robot (module docstring; docs/design.md).

    Attributes
    ----------
    robot : AssemblyRobot
        The base design.
    axes : tuple of VaryAxis
        One or two distinct keys: ``friction`` or schedule parameters.
    measure : str
        ``p_right``.
    schedule : Schedule or None
        The base schedule; None: the symmetric opening ``theta_wing`` at ``omega_wing``.
    schedule_source : str
        The schedule file's text, recorded in the configuration.
    theta_wing : float or None
        Opening of both openings without a schedule (rad); None: the smaller opening range's
        upper end.
    omega_wing : float
        Opening speed without a schedule (rad/s).
    trials_per_cell : int
        Trials per point.
    root_seed : int
        Root seed of the trials (docs/protocols.md).
    variation : Variation or None
        Trial-to-trial variation; None: the assembly's own.
    hold : float
        Simulated time after the opening or the schedule, at most (s).
    """

    robot: AssemblyRobot
    axes: tuple[VaryAxis, ...]
    measure: str = "p_right"
    schedule: Schedule | None = None
    schedule_source: str = ""
    theta_wing: float | None = None  # rad; None: the openings' largest common opening
    omega_wing: float = 125.0 * DEG  # rad/s
    trials_per_cell: int = 3  # -
    root_seed: int = 0  # -
    variation: Variation | None = None  # None: the assembly's own
    hold: float = protocols.HOLD  # s

    def __post_init__(self) -> None:
        if self.measure not in MEASURES:
            raise InputError(
                f"--measure {self.measure!r} is not one for an assembly; valid: "
                f"{', '.join(MEASURES)}"
            )
        if not 1 <= len(self.axes) <= 2:
            raise InputError(f"--vary must be given once or twice, got {len(self.axes)}")
        keys = [a.key for a in self.axes]
        if len(set(keys)) != len(keys):
            raise InputError(f"--vary: the two keys must differ, got {keys[0]} twice")
        for key in keys:
            self._check_key(key)
        check_positive_int("--trials", self.trials_per_cell, lo=1)
        check_positive_int("--seed", self.root_seed, lo=0)
        check_range("--omega-wing-deg-s", self.omega_wing / DEG, 0.0, 5000.0, lo_open=True)
        if self.variation is None:
            object.__setattr__(self, "variation", self.robot.variation)
        if self.schedule is not None and not self.schedule_source:
            object.__setattr__(self, "schedule_source", schedule_text(self.schedule))

    def _check_key(self, key: str) -> None:
        if key == FRICTION:
            return
        if self.schedule is None:
            raise InputError(
                f"--vary: unknown key {key!r}; without --schedule an assembly design varies "
                f"{FRICTION} only"
            )
        if "." not in key:
            valid = ", ".join((FRICTION, *schedule_keys(self.schedule)))
            raise InputError(f"--vary: unknown key {key!r}; valid keys: {valid}")
        key_targets(self.schedule, key)

    @property
    def column(self) -> str:
        """The measure's column in ``design.parquet``."""
        return "p_right"

    @property
    def name(self) -> str:
        """The base design's name: the assembly's."""
        return self.robot.name

    def points(self) -> tuple[AssemblyPoint, ...]:
        """Every grid point (first axis outer), each checked before any is computed."""
        out = []
        for i, combo in enumerate(itertools.product(*(a.values for a in self.axes))):
            point = AssemblyPoint(i, tuple(combo))
            self.point_config(point)
            out.append(point)
        return tuple(out)

    def point_config(self, point: AssemblyPoint) -> ExperimentConfig:
        """The one-cell sweep whose P_right is the measure at ``point``.

        Parameters
        ----------
        point : AssemblyPoint
        """
        values = dict(zip((a.key for a in self.axes), point.values, strict=True))
        robot = self.robot
        if FRICTION in values:
            f = check_range(f"--vary {FRICTION}", values.pop(FRICTION), 0.0, 10.0, lo_open=True)
            robot = dataclasses.replace(robot, robot=dataclasses.replace(robot.robot, friction=f))
        if self.schedule is not None:
            return schedule_sweep(
                robot,
                self.schedule,
                [VaryAxis(k, (v,)) for k, v in values.items()],
                trials_per_cell=self.trials_per_cell,
                root_seed=self.root_seed,
                variation=self.variation,
                hold=self.hold,
                schedule_source=self.schedule_source,
            )
        theta = protocols.theta_max(robot) if self.theta_wing is None else self.theta_wing
        return protocols.symmetric(
            robot,
            trials_per_cell=self.trials_per_cell,
            root_seed=self.root_seed,
            theta_wing=(theta,),
            omega_wing=(self.omega_wing,),
            variation=self.variation,
            hold=self.hold,
        )

    def base_values(self) -> tuple[float, ...]:
        """The base design's values of the varied keys, in their units."""
        return tuple(self._base_value(a.key) for a in self.axes)

    def _base_value(self, key: str) -> float:
        if key == FRICTION:
            return float(self.robot.robot.friction)
        assert self.schedule is not None
        variable, k = key_targets(self.schedule, key)[0]
        name = key.rsplit(".", 1)[1]
        motion = self.schedule.sequence(variable)[k]
        value = getattr(motion, FIELDS[name][type(motion)])
        return math.nan if value is None else round(value / protocols.grid_factor(key), 9)

    def document(self) -> dict[str, object]:
        """Everything the map's values depend on, as a JSON-ready dict."""
        first = self.point_config(self.points()[0])
        sweep_doc = protocols.config_document(first)
        simulation = {
            k: sweep_doc[k]
            for k in ("trials_per_cell", "root_seed", "variation", "hold_s", "mujoco_version")
        }
        simulation["code_digest"] = protocols.CODE_DIGEST
        doc: dict[str, object] = {
            "measure": self.measure,
            **protocols.robot_document(self.robot),
            "axes": [{"key": a.key, "values": list(a.values)} for a in self.axes],
            "base_values": [None if math.isnan(v) else v for v in self.base_values()],
            "selfright_version": protocols._release(),
            "simulation": simulation,
        }
        if isinstance(first, ScheduleConfig):
            doc["schedule"] = first.grid_document()["schedule"]
        else:
            theta = first.grid()["theta_wing"][0]
            doc["theta_wing_deg"] = protocols.grid_deg(theta)
            simulation["omega_wing_deg_s"] = self.omega_wing / DEG
        return doc
