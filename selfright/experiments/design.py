"""Design maps: one measure of self-righting over one or two morphology fields (docs/design.md).

A design map varies one or two fields of a base morphology, named as in a morphology file
(``eps``, ``mu``, ``m_total_kg``, ``theta_wing_max_deg``, ...), over a grid, and computes one
measure at every grid point:

* ``theta_req`` and ``dz_min``: the planar quasi-static analysis (docs/planar.md), dz_min over
  0 to the point's own ``theta_wing_max`` unless a limit is given;
* ``barrier``: the 3D landscape's minimax barrier from upside down to upright
  (docs/landscape.md), with both wings at the given opening;
* ``p_right``: the righting probability of simulated trials of the symmetric protocol at the
  given opening and speed (docs/protocols.md), exactly the P_right that ``selfright sweep``
  gives for that cell.

An assembly's robot has design maps of its own (``p_right`` over its friction and the
parameters of a schedule, :mod:`selfright.experiments.assembly_design`); they share this
module's store, runner and figures.

The study's Fig. 9 is the map of theta_req over eps x mu. A design folder ``DIR`` is
resumable like a sweep folder (docs/experiments.md): ``design.json`` holds the configuration
and its fingerprint, ``parts/`` the finished points, ``design.parquet`` every point once the
map is complete; files carry the fingerprint and a checksum, and a folder of another
configuration is refused.
"""

from __future__ import annotations

import dataclasses
import json
import math
import time
from collections.abc import Iterator, Sequence
from contextlib import ExitStack
from dataclasses import dataclass, fields
from pathlib import Path
from typing import Any

import numpy as np
import pyarrow as pa

from selfright import presets
from selfright.errors import (
    InputError,
    check_choice,
    check_positive_int,
    check_range,
    parse_json_object,
)
from selfright.experiments import protocols
from selfright.experiments.runners import DaskRunner, LocalRunner, Runner, run_batch
from selfright.experiments.store import (
    next_part_path,
    part_files,
    quarantine_file,
    read_checked_table,
    remove_part_files,
    rows_to_table,
    write_checked_table,
)
from selfright.experiments.summary import summarise
from selfright.file_safety import folder_lock, publish_text
from selfright.geometry.ground import LEVEL_GROUND, Ground, ground_document
from selfright.geometry.morphology import Morphology, to_toml_dict
from selfright.geometry.shape import N_ARC
from selfright.trials.spec import Variation
from selfright.units import DEG
from selfright.vary import VaryAxis, parse_vary

MEASURES = {
    "theta_req": "theta_req_deg",
    "dz_min": "dz_min_m",
    "barrier": "barrier_m",
    "p_right": "p_right",
}
"""Each measure of a design map and its column (unit in the name) in ``design.parquet``."""
MEASURE_LABELS = {
    "theta_req": "theta_req (deg)",
    "dz_min": "dz_min (cm)",
    "barrier": "landscape barrier (cm)",
    "p_right": "P_right",
}
"""Axis labels of the measures in figures (lengths in cm)."""
MAX_POINTS = 10_000
"""The most grid points of one design map (docs/inputs.md)."""
OMEGA_WING = 125.0 * DEG
"""Default opening speed of the ``p_right`` measure (rad/s): the protocol's fastest."""
TRIALS = 3
"""Default trials per point of the ``p_right`` measure."""
RESOLUTION = 2.0 * DEG
"""Default landscape grid step of the ``barrier`` measure (rad)."""
PLANAR_STEP = 0.25 * DEG
"""Wing-angle step of the planar measures (rad), the ``statics`` default."""


def design_keys(m: Morphology) -> dict[str, tuple[str, float]]:
    """The morphology-file keys a design map may vary: key -> (field, factor to SI).

    Every scalar field of the morphology file (docs/inputs.md) but ``name``; the factor is
    pi/180 for a key in degrees (``_deg``), else 1.

    Parameters
    ----------
    m : Morphology
        The base design; fields it leaves unset (``L_pivot``, ``I_pitch``) are included.
    """
    probe = m.replace(
        L_pivot=m.L_pivot if m.L_pivot is not None else 0.05,
        I_pitch=m.I_pitch if m.I_pitch is not None else 1e-4,
    )
    doc = to_toml_dict(probe)
    names = [
        f.name for f in fields(probe) if f.name != "name" and getattr(probe, f.name) is not None
    ]
    keys = [k for k in doc if k != "name"]
    out = {}
    for name, key in zip(names, keys, strict=True):
        if not isinstance(doc[key], list):
            out[key] = (name, DEG if key.endswith("_deg") else 1.0)
    return out


GROUND_KEYS = {
    "slope_deg": ("slope", DEG),
    "slope_dir_deg": ("slope_dir", DEG),
    "ground_friction": ("friction", 1.0),
    "ground_stiffness_n_per_m": ("stiffness", 1.0),
}
"""The ground's keys a ``p_right`` design map may vary: key -> (:class:`Ground` field, factor
to SI) (docs/terrain.md)."""


DesignAxis = VaryAxis
"""One varied field of a design map: its morphology-file key and its grid, in the unit of the
key's name (degrees for ``_deg`` keys)."""


def parse_axis(text: str, flag: str = "--vary") -> DesignAxis:
    """A design field in the one ``--vary`` grammar (:func:`selfright.vary.parse_vary`):
    ``FIELD=START:STOP:STEP`` (STOP included within 1e-9 of a step) or ``FIELD=V1,V2,...``.

    Values are rounded to 12 decimals, as the eps grid of ``statics-map`` is, so that
    ``0.02:0.30:0.01`` gives the same values there and here.

    Parameters
    ----------
    text : str
        The flag's value.
    flag : str
        The flag, for messages.
    """
    return parse_vary(text, flag, values_max=MAX_POINTS, example="eps=0.02:0.30:0.01")


@dataclass(frozen=True)
class DesignPoint:
    """One grid point of a design map.

    Attributes
    ----------
    index : int
        Position in the map's point order (first axis outer), from 0.
    values : tuple of float
        The varied fields' values, in the units of their keys, in the order of the axes.
    morphology : Morphology
        The base design with those values.
    ground : Ground
        The base ground with those values (docs/terrain.md).
    """

    index: int
    values: tuple[float, ...]
    morphology: Morphology
    ground: Ground = LEVEL_GROUND


@dataclass(frozen=True)
class DesignConfig:
    """A design map: base design, axes, measure and the measure's settings (docs/design.md).

    Attributes
    ----------
    morphology : Morphology
        The base design.
    axes : tuple of DesignAxis
        One or two varied fields, distinct.
    measure : str
        A key of :data:`MEASURES`.
    n_arc : int
        Arc samples of the planar measures.
    dz_limit : float or None
        Upper end of dz_min's wing-angle range (rad); None: each point's theta_wing_max.
    resolution : float
        Landscape grid step of ``barrier`` (rad).
    theta_wing : float or None
        Opening of both wings for ``barrier`` and ``p_right`` (rad); None: each point's
        theta_wing_max.
    omega_wing : float
        Opening speed of ``p_right`` (rad/s).
    trials_per_cell : int
        Trials per point of ``p_right``.
    root_seed : int
        Root seed of ``p_right``'s trials (docs/protocols.md).
    variation : Variation or None
        Trial-to-trial variation of ``p_right``; None: the base design's preset's own.
    hold : float
        Simulated time after the opening, at most (s).
    ground : Ground
        The base ground of ``p_right``'s trials (docs/terrain.md); its slope, direction,
        friction and stiffness may be varied (:data:`GROUND_KEYS`).
    """

    morphology: Morphology
    axes: tuple[DesignAxis, ...]
    measure: str
    n_arc: int = N_ARC  # -
    dz_limit: float | None = None  # rad; None: each point's theta_wing_max
    resolution: float = RESOLUTION  # rad
    theta_wing: float | None = None  # rad; None: each point's theta_wing_max
    omega_wing: float = OMEGA_WING  # rad/s
    trials_per_cell: int = TRIALS  # -
    root_seed: int = 0  # -
    variation: Variation | None = None  # None: the preset's own
    hold: float = protocols.HOLD  # s
    ground: Ground = LEVEL_GROUND

    def __post_init__(self) -> None:
        check_choice("--measure", self.measure, MEASURES)
        if not 1 <= len(self.axes) <= 2:
            raise InputError(f"--vary must be given once or twice, got {len(self.axes)}")
        keys = design_keys(self.morphology)
        if self.ground != LEVEL_GROUND and self.measure != "p_right":
            raise InputError("--ground and the ground flags go with --measure p_right only")
        for axis in self.axes:
            if axis.key in GROUND_KEYS:
                if self.measure != "p_right":
                    raise InputError(
                        f"--vary {axis.key}: the ground varies with --measure p_right only"
                    )
                continue
            if axis.key not in keys:
                raise InputError(
                    f"--vary: unknown field {axis.key!r}; valid fields (morphology-file "
                    f"keys): {', '.join(keys)}"
                )
        if len(self.axes) == 2 and self.axes[0].key == self.axes[1].key:
            raise InputError(f"--vary: the two fields must differ, got {self.axes[0].key} twice")
        n = math.prod(len(a.values) for a in self.axes)
        if n > MAX_POINTS:
            raise InputError(f"--vary: at most {MAX_POINTS} grid points, got {n}")
        check_positive_int("--trials", self.trials_per_cell, lo=1)
        check_positive_int("--seed", self.root_seed, lo=0)
        check_range("--omega-wing-deg-s", self.omega_wing / DEG, 0.0, 5000.0, lo_open=True)
        if self.variation is None:
            object.__setattr__(self, "variation", presets.default_variation(self.morphology))

    @property
    def column(self) -> str:
        """The measure's column in ``design.parquet`` (unit in its name)."""
        return MEASURES[self.measure]

    def points(self) -> tuple[DesignPoint, ...]:
        """Every grid point (first axis outer), each design checked before any is computed."""
        keys = design_keys(self.morphology)
        grids = [a.values for a in self.axes]
        combos = (
            [(v,) for v in grids[0]]
            if len(grids) == 1
            else [(u, v) for u in grids[0] for v in grids[1]]
        )
        out = []
        for i, combo in enumerate(combos):
            changes: dict[str, float] = {}
            ground_changes: dict[str, Any] = {}
            for axis, v in zip(self.axes, combo, strict=True):
                if axis.key in GROUND_KEYS:
                    name, factor = GROUND_KEYS[axis.key]
                    ground_changes[name] = v * factor
                    continue
                name, factor = keys[axis.key]
                changes[name] = v * factor
            try:
                m = self.morphology.replace(**changes) if changes else self.morphology
                ground = dataclasses.replace(self.ground, **ground_changes)
            except InputError as exc:
                where = ", ".join(f"{a.key}={v:g}" for a, v in zip(self.axes, combo, strict=True))
                raise InputError(f"--vary {where}: {exc}") from None
            self._check_opening(m, combo)
            out.append(DesignPoint(i, tuple(combo), m, ground))
        return tuple(out)

    def _check_opening(self, m: Morphology, combo: Sequence[float]) -> None:
        if self.measure in ("barrier", "p_right") and self.theta_wing is not None:
            if self.theta_wing > m.theta_wing_max * (1.0 + 1e-12) or self.theta_wing <= 0.0:
                where = ", ".join(f"{a.key}={v:g}" for a, v in zip(self.axes, combo, strict=True))
                raise InputError(
                    f"--theta-deg must be in (0, theta_wing_max] = (0, "
                    f"{m.theta_wing_max / DEG:g}] deg at {where}, got {self.theta_wing / DEG:g}"
                )
        if self.measure == "dz_min" and self.dz_limit is not None:
            check_range("--dz-limit-deg", self.dz_limit / DEG, 0.0, 180.0, unit="deg")

    def base_values(self) -> tuple[float, ...]:
        """The base design's values of the varied fields, in their keys' units (NaN for an
        optional field it leaves unset)."""
        doc = to_toml_dict(self.morphology)
        for key, (name, factor) in GROUND_KEYS.items():
            value = getattr(self.ground, name)
            if value is not None:
                doc[key] = value / factor
        return tuple(float(doc[a.key]) if a.key in doc else math.nan for a in self.axes)  # type: ignore[arg-type]


AnyDesign = Any
"""A :class:`DesignConfig` or an
:class:`~selfright.experiments.assembly_design.AssemblyDesignConfig`."""


def _assembly_design(config: object) -> bool:
    from selfright.experiments.assembly_design import AssemblyDesignConfig

    return isinstance(config, AssemblyDesignConfig)


def design_document(config: AnyDesign) -> dict[str, object]:
    """Everything a design map's values depend on, as a JSON-ready dict.

    Parameters
    ----------
    config : DesignConfig or AssemblyDesignConfig
        The design map.
    """
    if _assembly_design(config):
        return dict(config.document())
    doc: dict[str, object] = {
        "measure": config.measure,
        "morphology": to_toml_dict(config.morphology),
        "axes": [{"key": a.key, "values": list(a.values)} for a in config.axes],
        "selfright_version": protocols._release(),
    }
    if config.measure in ("theta_req", "dz_min"):
        doc["planar"] = {
            "n_arc": config.n_arc,
            "step_deg": PLANAR_STEP / DEG,
            "dz_limit_deg": None if config.dz_limit is None else config.dz_limit / DEG,
        }
    if config.measure in ("barrier", "p_right"):
        doc["theta_wing_deg"] = None if config.theta_wing is None else config.theta_wing / DEG
    if config.measure == "barrier":
        doc["resolution_deg"] = config.resolution / DEG
    if config.measure == "p_right":
        point = protocols_config(config, config.points()[0])
        sweep_doc = protocols.config_document(point)
        doc["simulation"] = {
            k: sweep_doc[k]
            for k in ("trials_per_cell", "root_seed", "variation", "hold_s", "mujoco_version")
        }
        doc["simulation"]["omega_wing_deg_s"] = config.omega_wing / DEG  # type: ignore[index]
        doc["simulation"]["code_digest"] = protocols.CODE_DIGEST  # type: ignore[index]
        if config.ground != LEVEL_GROUND:
            doc["ground"] = ground_document(config.ground)
    return doc


def protocols_config(config: DesignConfig, point: DesignPoint) -> protocols.SymmetricConfig:
    """The one-cell symmetric sweep whose P_right is the ``p_right`` measure at ``point``.

    Parameters
    ----------
    config : DesignConfig
        The design map.
    point : DesignPoint
        One of its points.
    """
    m = point.morphology
    theta = m.theta_wing_max if config.theta_wing is None else config.theta_wing
    return protocols.symmetric(
        m,
        trials_per_cell=config.trials_per_cell,
        root_seed=config.root_seed,
        theta_wing=(theta,),
        omega_wing=(config.omega_wing,),
        variation=config.variation,
        hold=config.hold,
        ground=point.ground,
    )


def measure_point(config: AnyDesign, point: Any, n_threads: int = 1) -> float | None:
    """The measure of ``config`` at ``point``, in the unit of :attr:`DesignConfig.column`.

    theta_req in degrees (None where the path never rights up to 180 deg), dz_min and the
    barrier in metres, P_right in [0, 1] (None if every trial failed to simulate).

    Parameters
    ----------
    config : DesignConfig or AssemblyDesignConfig
        The design map.
    point : DesignPoint or AssemblyPoint
        One of its points.
    n_threads : int
        Threads of the batched rollout (``p_right`` only).
    """
    if _assembly_design(config):
        one = config.point_config(point)
        rows = run_batch(one.morphology, one.experiment, one.trials(), n_threads=n_threads)
        return summarise(rows_to_table(rows), one).cells[0].p_right
    m = point.morphology
    if config.measure in ("theta_req", "dz_min"):
        from selfright.models import planar

        limit = m.theta_wing_max if config.dz_limit is None else config.dz_limit
        res = planar.analyse(m, n_arc=config.n_arc, step=PLANAR_STEP, dz_limit=limit)
        if config.measure == "dz_min":
            return float(res.dz_min)
        return None if res.theta_req is None else round(math.degrees(res.theta_req), 9)
    if config.measure == "barrier":
        from selfright.models import landscape

        theta = m.theta_wing_max if config.theta_wing is None else config.theta_wing
        shape = landscape.robot_shape(m, theta, theta)
        return float(landscape.energy_landscape(shape, resolution=config.resolution).barrier)
    sweep = protocols_config(config, point)
    robot = protocols.batch_robot(sweep)
    rows = run_batch(robot, sweep.experiment, sweep.trials(), n_threads=n_threads)
    return summarise(rows_to_table(rows), sweep).cells[0].p_right


@dataclass(frozen=True)
class DesignMap:
    """A finished design map (docs/design.md).

    Attributes
    ----------
    measure : str
        A key of :data:`MEASURES`.
    axes : tuple of DesignAxis
        The varied fields.
    values : ndarray, shape (n0,) or (n0, n1)
        The measure on the grid, in the unit of :data:`MEASURES`' column; NaN where undefined.
    base : tuple of float
        The base design's values of the varied fields (NaN for an unset one).
    name : str
        The base design's name.
    """

    measure: str
    axes: tuple[DesignAxis, ...]
    values: np.ndarray
    base: tuple[float, ...]
    name: str

    @property
    def column(self) -> str:
        """The measure's column name (unit in the name)."""
        return MEASURES[self.measure]

    def records(self) -> list[dict[str, object]]:
        """One dict per grid point, first axis outer: the fields under their keys and the
        measure under :attr:`column` (None where undefined)."""
        out = []
        flat = self.values.reshape(-1)
        grids = [a.values for a in self.axes]
        combos = (
            [(v,) for v in grids[0]]
            if len(grids) == 1
            else [(u, v) for u in grids[0] for v in grids[1]]
        )
        for combo, value in zip(combos, flat, strict=True):
            rec: dict[str, object] = {a.key: v for a, v in zip(self.axes, combo, strict=True)}
            rec[self.column] = None if not math.isfinite(value) else float(value)
            out.append(rec)
        return out


@dataclass(frozen=True)
class DesignResult:
    """A design map run: the map, and how much of it this run computed.

    Attributes
    ----------
    design : DesignMap
    directory : Path
    n_computed, n_reused : int
        Points computed by this run, and found in the folder.
    wall_time : float
        Duration of this run (s).
    """

    design: DesignMap
    directory: Path
    n_computed: int
    n_reused: int
    wall_time: float


def _schema(config: AnyDesign) -> pa.Schema:
    return pa.schema(
        [("point", pa.int32())]
        + [(a.key, pa.float64()) for a in config.axes]
        + [(config.column, pa.float64())]
    )


class DesignStore:
    """A design folder (module docstring) bound to one design configuration.

    It is built from the results store's public parts (docs/experiments.md): the checked
    Parquet tables (:func:`~selfright.experiments.store.write_checked_table`,
    :func:`~selfright.experiments.store.read_checked_table`), the part files
    (:func:`~selfright.experiments.store.next_part_path` and its siblings), quarantine
    (:func:`~selfright.experiments.store.quarantine_file`), and the lock and staging files of
    :mod:`selfright.file_safety`; only its schema and its configuration check are its own.

    Parameters
    ----------
    directory : Path
        The folder.
    config : DesignConfig
        The design map.
    """

    CONFIG = "design.json"
    TABLE = "design.parquet"

    def __init__(self, directory: Path, config: AnyDesign):
        self.directory = Path(directory)
        self.config = config
        self.points = config.points()
        self.document = design_document(config)
        self.fingerprint = protocols.fingerprint(self.document)
        self.schema = _schema(config)

    def check(self) -> None:
        """Refuse an existing file, a sweep folder, or a folder of another design map."""
        d = self.directory
        if d.exists() and not d.is_dir():
            raise InputError(f"--out must be a folder, but {d} is an existing file")
        if (d / "config.json").exists():
            raise InputError(f"--out folder {d} holds a sweep; use another folder")
        path = d / self.CONFIG
        if not path.exists():
            return
        try:
            held = parse_json_object(path.read_text(), str(path))
            held_fp, held_doc = held["fingerprint"], held["config"]
        except (OSError, ValueError, KeyError, TypeError):
            raise InputError(f"--out folder {d} holds an unreadable {self.CONFIG}") from None
        if held_fp != self.fingerprint:
            keys = sorted(
                k
                for k in set(held_doc) | set(self.document)
                if held_doc.get(k) != self.document.get(k)
            )
            raise InputError(
                f"--out folder {d} holds another design map (differs in: "
                f"{', '.join(keys) or 'fingerprint'}); use another folder"
            )

    def _files(self) -> list[Path]:
        table = self.directory / self.TABLE
        return ([table] if table.exists() else []) + part_files(self.directory / "parts")

    def stored(self) -> dict[int, float | None]:
        """The finished points' values by index; damaged or foreign files are quarantined."""
        out: dict[int, float | None] = {}
        accepted = frozenset({self.fingerprint})
        for path in self._files():
            table, problem = read_checked_table(path, accepted)
            if table is not None and not table.schema.equals(self.schema):
                table, problem = None, "foreign (its columns are not this map's)"
            if table is None:
                quarantine_file(self.directory, path, problem)
                continue
            for row in table.to_pylist():
                point = self.points[int(row["point"])]
                if tuple(row[a.key] for a in self.config.axes) == point.values:
                    out[point.index] = row[self.config.column]
        return out

    def create(self) -> None:
        """Write ``design.json`` (kept if already there), the folder's first file."""
        path = self.directory / self.CONFIG
        if not path.exists():
            doc = {"fingerprint": self.fingerprint, "config": self.document}
            publish_text(path, json.dumps(doc, indent=2, sort_keys=True) + "\n")

    def append(self, rows: Sequence[dict[str, object]]) -> None:
        """Persist finished points as the next part file.

        Parameters
        ----------
        rows : sequence of dict
            ``{"point": index, key: value, ..., column: value}`` per point.
        """
        path = next_part_path(self.directory / "parts")
        write_checked_table(
            path, pa.Table.from_pylist(list(rows), schema=self.schema), self.fingerprint
        )

    def consolidate(self, values: dict[int, float | None]) -> None:
        """Write ``design.parquet`` with every point, then remove the part files.

        Parameters
        ----------
        values : dict of int to float or None
            Every point's value.
        """
        rows = [self.row(p, values[p.index]) for p in self.points]
        table = pa.Table.from_pylist(rows, schema=self.schema)
        write_checked_table(self.directory / self.TABLE, table, self.fingerprint)
        remove_part_files(self.directory / "parts")

    def row(self, point: DesignPoint, value: float | None) -> dict[str, object]:
        """The table row of ``point`` with its ``value``.

        Parameters
        ----------
        point : DesignPoint
        value : float or None
        """
        row: dict[str, object] = {"point": point.index}
        row.update({a.key: v for a, v in zip(self.config.axes, point.values, strict=True)})
        row[self.config.column] = value
        return row


def design_map(config: AnyDesign, values: dict[int, float | None]) -> DesignMap:
    """The :class:`DesignMap` of ``config`` from every point's value.

    Parameters
    ----------
    config : DesignConfig or AssemblyDesignConfig
    values : dict of int to float or None
        Every point's value by index.
    """
    shape = tuple(len(a.values) for a in config.axes)
    flat = [math.nan if values[i] is None else float(values[i]) for i in range(math.prod(shape))]  # type: ignore[arg-type]
    return DesignMap(
        measure=config.measure,
        axes=config.axes,
        values=np.array(flat, dtype=float).reshape(shape),
        base=config.base_values(),
        name=config.name if _assembly_design(config) else config.morphology.name,
    )


def _evaluate(
    config: AnyDesign, pending: Sequence[Any], runner: Runner
) -> Iterator[tuple[Any, float | None]]:
    """Each pending point with its value, as it finishes: on Dask one task per point."""
    if isinstance(runner, DaskRunner):
        from distributed import as_completed

        client = runner.client
        futures = {client.submit(measure_point, config, p, 1, pure=False): p for p in pending}
        for fut in as_completed(list(futures)):
            yield futures[fut], fut.result()
        return
    threads = runner.workers if isinstance(runner, LocalRunner) else 1
    for p in pending:
        yield p, measure_point(config, p, n_threads=threads)


def run_design(
    config: AnyDesign,
    out: str | Path,
    runner: Runner | None = None,
    progress: bool = False,
) -> DesignResult:
    """Run (or resume) the design map ``config`` into the folder ``out`` (docs/design.md).

    Every grid point is checked, and the folder too, before anything is computed or written;
    the folder's lock is held for the run; each finished point is stored at once (every 8
    points for the fast measures), so an interrupted map resumes where it stopped.

    Parameters
    ----------
    config : DesignConfig or AssemblyDesignConfig
        The design map.
    out : str or Path
        The design folder.
    runner : Runner or None
        A :class:`~selfright.experiments.runners.LocalRunner` (default: one thread) or a
        :class:`~selfright.experiments.runners.DaskRunner`.
    progress : bool
        Draw a progress bar with the time left (on a terminal, not in CI).
    """
    from selfright.progress import track

    t0 = time.perf_counter()
    runner = LocalRunner() if runner is None else runner
    store = DesignStore(Path(out), config)
    store.check()
    with ExitStack() as stack:
        if store.directory.exists():
            stack.enter_context(folder_lock(store.directory, "design map"))
            store.check()
            values = store.stored()
            pending = [p for p in store.points if p.index not in values]
            if pending:
                stack.enter_context(runner)
        else:
            stack.enter_context(runner)  # a bad scheduler stops here, before any file
            stack.enter_context(folder_lock(store.directory, "design map"))
            values, pending = {}, list(store.points)
        store.create()
        flush = 1 if config.measure == "p_right" else 8
        buffer: list[dict[str, object]] = []
        label = f"design {config.measure}"
        for p, value in track(
            _evaluate(config, pending, runner), label, total=len(pending), enabled=progress
        ):
            values[p.index] = value
            buffer.append(store.row(p, value))
            if len(buffer) >= flush:
                store.append(buffer)
                buffer = []
        if buffer:
            store.append(buffer)
        store.consolidate(values)
    return DesignResult(
        design=design_map(config, values),
        directory=store.directory,
        n_computed=len(pending),
        n_reused=len(store.points) - len(pending),
        wall_time=time.perf_counter() - t0,
    )


def read_design(directory: str | Path) -> DesignMap:
    """The finished design map in ``directory`` (``design.json`` and ``design.parquet``).

    Parameters
    ----------
    directory : str or Path
        A design folder.
    """
    d = Path(directory)
    try:
        doc = parse_json_object((d / DesignStore.CONFIG).read_text(), str(d / DesignStore.CONFIG))[
            "config"
        ]
    except (OSError, ValueError, KeyError, TypeError):
        raise InputError(f"{d} holds no readable {DesignStore.CONFIG}") from None
    axes = tuple(DesignAxis(a["key"], tuple(a["values"])) for a in doc["axes"])
    measure = str(doc["measure"])
    table, problem = read_checked_table(d / DesignStore.TABLE, frozenset({_held(d)}))
    if table is None:
        raise InputError(f"{d / DesignStore.TABLE} is {problem}; run its design map again")
    column = MEASURES[measure]
    values = dict(
        zip(table.column("point").to_pylist(), table.column(column).to_pylist(), strict=True)
    )
    shape = tuple(len(a.values) for a in axes)
    flat = [
        math.nan if values.get(i) is None else float(values[i]) for i in range(math.prod(shape))
    ]
    if "assembly" in doc:  # an assembly's map: its base values and name are recorded
        base = tuple(math.nan if v is None else float(v) for v in doc["base_values"])
        name = str(doc["assembly"]["name"])
    else:
        morph: dict[str, Any] = dict(doc["morphology"])
        base = tuple(float(morph[a.key]) if a.key in morph else math.nan for a in axes)
        name = str(morph.get("name", ""))
    return DesignMap(measure, axes, np.array(flat).reshape(shape), base, name)


def _held(directory: Path) -> str:
    return str(
        parse_json_object(
            (directory / DesignStore.CONFIG).read_text(), str(directory / DesignStore.CONFIG)
        )["fingerprint"]
    )
