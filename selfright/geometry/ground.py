"""The ground the robot rights on: slope, friction, compliance and roughness (docs/terrain.md).

One description, :class:`Ground`, used by every model: the simulation (its ground geom, its
gravity and its contacts) and the planar analysis and landscape (its :attr:`Ground.slope` and
:attr:`Ground.slope_dir`). ``Ground()`` is the study's ground: level, flat, rigid, with the
robot's own friction, and every result on it is that of the toolkit without a ground.

Conventions (docs/terrain.md, docs/conventions.md): the slope ``alpha`` is the angle between
the ground's normal and the vertical; ``slope_dir`` ``psi`` is the downhill direction measured
from the robot's initial heading (its anterior axis x_B projected on the ground),
counter-clockwise seen from above the ground: 0 faces downhill, pi/2 has downhill to the
robot's left, pi faces uphill. Heights of a rough ground are along the ground's normal.

A TOML ``[ground]`` table (:func:`ground_from_toml_dict`, :func:`load_ground`) carries units
in its key names, as a morphology file does (:data:`GROUND_TOML_KEYS`).
"""

from __future__ import annotations

import math
import tomllib
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import numpy as np

from selfright.errors import InputError, check_finite, check_positive_int, check_range

SLOPE_MAX = math.radians(60.0)
"""Steepest slope (rad, excluded): 60 deg, beyond which no robot of the study holds."""
FRICTION_MAX = 10.0
"""Largest friction coefficient accepted (sliding, torsional or rolling)."""
HEIGHT_FIELD_MAX_POINTS = 1_000_000
"""Most samples of a height field (a 1000 x 1000 grid)."""
HEIGHT_FIELD_SIZE = 1.0
"""Default side of a generated height field (m): the robot stays on it while it rights."""
HEIGHT_FIELD_SPACING = 0.005
"""Default sample spacing of a generated height field (m)."""


@dataclass(frozen=True, eq=False)
class HeightField:
    """A rough ground as heights on a regular grid centred on the origin (docs/terrain.md).

    Attributes
    ----------
    heights : ndarray, shape (n_y, n_x)
        Heights along the ground's normal (m), finite, at least 2 x 2; row ``i`` lies at
        ``y = -size_y / 2 + i * spacing``, column ``j`` at ``x = -size_x / 2 + j * spacing``.
    spacing : float
        Distance between neighbouring samples (m), > 0.
    """

    heights: np.ndarray
    spacing: float

    def __post_init__(self) -> None:
        h = np.asarray(self.heights, dtype=float)
        if h.ndim != 2 or min(h.shape) < 2:
            raise InputError(
                f"ground.roughness: a height field must be a 2-D grid of at least 2 x 2 "
                f"samples, got shape {h.shape}"
            )
        if h.size > HEIGHT_FIELD_MAX_POINTS:
            raise InputError(
                f"ground.roughness: at most {HEIGHT_FIELD_MAX_POINTS} samples, got {h.size}"
            )
        if not np.all(np.isfinite(h)):
            raise InputError("ground.roughness: the height field has NaN or infinite heights")
        check_range("ground.roughness.spacing_m", self.spacing, 0.0, None, lo_open=True, unit="m")
        h = h.copy()
        h.flags.writeable = False
        object.__setattr__(self, "heights", h)
        object.__setattr__(self, "spacing", float(self.spacing))

    @property
    def size(self) -> tuple[float, float]:
        """The field's extent (m) along x and y."""
        n_y, n_x = self.heights.shape
        return (n_x - 1) * self.spacing, (n_y - 1) * self.spacing

    @property
    def rms(self) -> float:
        """Root-mean-square height about the mean (m)."""
        return float(np.sqrt(np.mean((self.heights - self.heights.mean()) ** 2)))

    def _key(self) -> tuple[object, ...]:
        return (self.heights.shape, self.heights.tobytes(), self.spacing)

    def __eq__(self, other: object) -> bool:
        return isinstance(other, HeightField) and self._key() == other._key()

    def __hash__(self) -> int:
        return hash(self._key())


def generated_height_field(
    rms: float,
    correlation_length: float,
    *,
    seed: int,
    size: float = HEIGHT_FIELD_SIZE,
    spacing: float = HEIGHT_FIELD_SPACING,
) -> HeightField:
    """A Gaussian random height field of RMS height ``rms`` and correlation length ``l``.

    White noise from ``numpy.random.default_rng(seed)`` is filtered in Fourier space by a
    Gaussian kernel, which gives the Gaussian autocorrelation

    .. math:: C(r) = h_{rms}^2 \\exp(-r^2 / l^2),

    then shifted to zero mean and scaled to exactly ``rms`` (docs/terrain.md). The same seed
    gives the same field, bit for bit.

    Parameters
    ----------
    rms : float
        h_rms (m), >= 0; 0 gives a flat field.
    correlation_length : float
        l (m), > 0.
    seed : int
        Seed of the noise, >= 0.
    size : float
        Side of the square field (m), > 0.
    spacing : float
        Sample spacing (m), > 0, at most ``size / 2``.

    Returns
    -------
    HeightField
    """
    check_range("ground.roughness.rms_m", rms, 0.0, 0.1, unit="m")
    check_range(
        "ground.roughness.correlation_length_m", correlation_length, 0.0, None, lo_open=True
    )
    check_range("ground.roughness.size_m", size, 0.0, 10.0, lo_open=True, unit="m")
    check_range("ground.roughness.spacing_m", spacing, 0.0, size / 2, lo_open=True, unit="m")
    seed = check_positive_int("ground.roughness.seed", seed, lo=0)
    n = int(round(size / spacing)) + 1
    if n * n > HEIGHT_FIELD_MAX_POINTS:
        raise InputError(
            f"ground.roughness: size_m / spacing_m gives {n} x {n} samples, "
            f"more than {HEIGHT_FIELD_MAX_POINTS}; take a coarser spacing"
        )
    noise = np.random.default_rng(seed).standard_normal((n, n))
    k = 2.0 * np.pi * np.fft.fftfreq(n, d=spacing)
    k2 = k[:, None] ** 2 + k[None, :] ** 2
    h = np.real(np.fft.ifft2(np.fft.fft2(noise) * np.exp(-k2 * correlation_length**2 / 8.0)))
    h -= h.mean()
    current = float(np.sqrt(np.mean(h**2)))
    h = h * (rms / current) if current > 0.0 else np.zeros_like(h)
    return HeightField(h, spacing)


def height_field_from_file(
    path: str | Path, *, spacing: float, rms: float | None = None
) -> HeightField:
    """A height field read from a ``.npy`` or ``.csv`` file (heights in m) or an image.

    An image (``.png``, ``.jpg``, ...) gives grey levels, not heights: they are shifted to zero
    mean and scaled to ``rms``, which it then needs. For a ``.npy`` or ``.csv`` file, ``rms``
    rescales the heights likewise when given.

    Parameters
    ----------
    path : str or Path
        A 2-D array: rows along y, columns along x (:class:`HeightField`).
    spacing : float
        Sample spacing (m), > 0.
    rms : float, optional
        RMS height (m), >= 0.

    Returns
    -------
    HeightField
    """
    path = Path(path)
    suffix = path.suffix.lower()
    try:
        if suffix == ".npy":
            h = np.load(path, allow_pickle=False)
        elif suffix == ".csv":
            h = np.loadtxt(path, delimiter=",", ndmin=2)
        else:
            from matplotlib import image

            img = np.asarray(image.imread(path), dtype=float)
            h = img[..., :3].mean(axis=-1) if img.ndim == 3 else img
            if rms is None:
                raise InputError(f"ground.roughness.file {path.name}: an image needs rms_m")
    except (OSError, ValueError) as exc:
        if isinstance(exc, InputError):
            raise
        raise InputError(f"ground.roughness.file {path.name}: cannot read it ({exc})") from None
    h = np.asarray(h, dtype=float)
    if h.ndim != 2:
        raise InputError(
            f"ground.roughness.file {path.name}: a height field must be a 2-D array, "
            f"got shape {h.shape}"
        )
    if not np.all(np.isfinite(h)):
        raise InputError(f"ground.roughness.file {path.name}: the heights contain NaN or inf")
    if rms is not None:
        check_range("ground.roughness.rms_m", rms, 0.0, 0.1, unit="m")
        h = h - h.mean()
        current = float(np.sqrt(np.mean(h**2)))
        h = h * (rms / current) if current > 0.0 else h
    return HeightField(h, spacing)


@dataclass(frozen=True)
class Ground:
    """The ground of a trial (docs/terrain.md). SI units; ``Ground()`` is the study's ground.

    Attributes
    ----------
    slope : float
        alpha (rad), in [0, 60 deg): the angle of the ground's normal from the vertical.
    slope_dir : float
        psi (rad): the downhill direction from the robot's initial heading, counter-clockwise
        seen from above (0: facing downhill, pi/2: downhill to the left, pi: facing uphill).
    friction : float or None
        Sliding friction coefficient of the ground contacts, in (0, 10]; None: the robot's own
        (:attr:`selfright.sim.robot.Robot.friction`). A part with its own coefficient keeps it.
    torsional_friction, rolling_friction : float or None
        Torsional (m) and rolling (m) friction of the contacts, >= 0; None: none (MuJoCo's
        ``condim = 3``). Given, the ground's contacts get ``condim = 4`` or ``6``.
    stiffness : float or None
        k (N/m), > 0: the ground's stiffness under the resting robot, converted to MuJoCo's
        contact ``solref`` (:func:`selfright.sim.robot.contact_solref`); None: the stiff
        contact of the simulation options.
    damping_ratio : float or None
        zeta of the compliant contact, > 0 (1: critical); None with a stiffness: 1.
    roughness : HeightField or None
        A rough ground (a MuJoCo height field in place of the plane); None: flat.
    """

    slope: float = 0.0
    slope_dir: float = 0.0
    friction: float | None = None
    torsional_friction: float | None = None
    rolling_friction: float | None = None
    stiffness: float | None = None
    damping_ratio: float | None = None
    roughness: HeightField | None = field(default=None)

    def __post_init__(self) -> None:
        slope = check_finite("ground.slope", self.slope, "rad")
        if not 0.0 <= slope < SLOPE_MAX:
            raise InputError(
                f"ground.slope_deg must be in [0, 60) deg, got {math.degrees(slope):.6g} deg"
            )
        check_finite("ground.slope_dir", self.slope_dir, "rad")
        if self.friction is not None:
            check_range("ground.friction", self.friction, 0.0, FRICTION_MAX, lo_open=True)
        for name in ("torsional_friction", "rolling_friction"):
            value = getattr(self, name)
            if value is not None:
                check_range(f"ground.{name}", value, 0.0, FRICTION_MAX, unit="m")
        if self.stiffness is not None:
            stiffness = check_finite("ground.stiffness_n_per_m", self.stiffness, "N/m")
            if stiffness <= 0.0:
                raise InputError(
                    f"ground.stiffness_n_per_m must be > 0 N/m, got {stiffness:.6g} N/m"
                )
        if self.roughness is not None and not isinstance(self.roughness, HeightField):
            raise InputError("ground.roughness must be a HeightField")
        if self.damping_ratio is not None:
            if self.stiffness is None:
                raise InputError("ground.damping_ratio needs ground.stiffness_n_per_m")
            check_range("ground.damping_ratio", self.damping_ratio, 0.0, 10.0, lo_open=True)

    @property
    def is_level(self) -> bool:
        """Whether the ground is level (slope 0)."""
        return self.slope == 0.0

    @property
    def downhill(self) -> tuple[float, float]:
        """The downhill unit vector in the ground's plane, in the frame of the robot's initial
        heading (x along it, y to its left)."""
        return math.cos(self.slope_dir), math.sin(self.slope_dir)

    def gravity(self, g: float) -> tuple[float, float, float]:
        """Gravity (m/s^2) in the ground's frame (z along its normal, x the robot's initial
        heading): ``g (sin alpha cos psi, sin alpha sin psi, -cos alpha)``.

        Parameters
        ----------
        g : float
            Its magnitude (m/s^2).
        """
        if self.is_level:
            return 0.0, 0.0, -g
        s = math.sin(self.slope)
        dx, dy = self.downhill
        return g * s * dx, g * s * dy, -g * math.cos(self.slope)


LEVEL_GROUND = Ground()
"""The study's ground: level, flat, rigid, the robot's own friction."""

GROUND_TOML_KEYS = (
    "slope_deg",
    "slope_dir_deg",
    "friction",
    "torsional_friction",
    "rolling_friction",
    "stiffness_n_per_m",
    "damping_ratio",
    "roughness",
)
"""Keys of a ``[ground]`` table (units in the names)."""
ROUGHNESS_TOML_KEYS = ("file", "rms_m", "correlation_length_m", "seed", "size_m", "spacing_m")
"""Keys of a ``[ground.roughness]`` table."""


def _number(table: dict[str, Any], key: str, where: str) -> float | None:
    value = table.get(key)
    if value is None:
        return None
    if isinstance(value, bool) or not isinstance(value, int | float):
        raise InputError(f"{where}.{key} must be a number, got {value!r}")
    return float(value)


def _roughness_from_toml(table: Any, folder: Path) -> HeightField:
    where = "ground.roughness"
    if not isinstance(table, dict):
        raise InputError(f"{where} must be a table")
    unknown = sorted(set(table) - set(ROUGHNESS_TOML_KEYS))
    if unknown:
        raise InputError(
            f"{where}: unknown key {unknown[0]!r}; valid: {', '.join(ROUGHNESS_TOML_KEYS)}"
        )
    rms = _number(table, "rms_m", where)
    spacing = _number(table, "spacing_m", where)
    if "file" in table:
        if not isinstance(table["file"], str):
            raise InputError(f"{where}.file must be a path")
        if spacing is None:
            raise InputError(f"{where}: a height-field file needs spacing_m")
        return height_field_from_file(folder / table["file"], spacing=spacing, rms=rms)
    length = _number(table, "correlation_length_m", where)
    if rms is None or length is None:
        raise InputError(f"{where} needs a file, or rms_m and correlation_length_m")
    seed = table.get("seed", 0)
    size = _number(table, "size_m", where)
    return generated_height_field(
        rms,
        length,
        seed=seed,
        size=HEIGHT_FIELD_SIZE if size is None else size,
        spacing=HEIGHT_FIELD_SPACING if spacing is None else spacing,
    )


def ground_from_toml_dict(table: Any, folder: str | Path = ".") -> Ground:
    """A :class:`Ground` from a ``[ground]`` table's contents (docs/terrain.md).

    Parameters
    ----------
    table : dict
        Keys of :data:`GROUND_TOML_KEYS`; a ``roughness`` sub-table of
        :data:`ROUGHNESS_TOML_KEYS`.
    folder : str or Path
        The folder a height-field ``file`` is relative to.

    Returns
    -------
    Ground
    """
    if not isinstance(table, dict):
        raise InputError("ground must be a table")
    unknown = sorted(set(table) - set(GROUND_TOML_KEYS))
    if unknown:
        raise InputError(
            f"ground: unknown key {unknown[0]!r}; valid: {', '.join(GROUND_TOML_KEYS)}"
        )
    slope = _number(table, "slope_deg", "ground")
    slope_dir = _number(table, "slope_dir_deg", "ground")
    roughness = table.get("roughness")
    return Ground(
        slope=0.0 if slope is None else math.radians(slope),
        slope_dir=0.0 if slope_dir is None else math.radians(slope_dir),
        friction=_number(table, "friction", "ground"),
        torsional_friction=_number(table, "torsional_friction", "ground"),
        rolling_friction=_number(table, "rolling_friction", "ground"),
        stiffness=_number(table, "stiffness_n_per_m", "ground"),
        damping_ratio=_number(table, "damping_ratio", "ground"),
        roughness=None if roughness is None else _roughness_from_toml(roughness, Path(folder)),
    )


def load_ground(path: str | Path) -> Ground:
    """The ``[ground]`` table of a TOML file (docs/terrain.md).

    Parameters
    ----------
    path : str or Path
        A TOML file with a ``[ground]`` table; a height-field file it names is relative to it.

    Returns
    -------
    Ground
    """
    path = Path(path)
    try:
        doc = tomllib.loads(path.read_text())
    except OSError as exc:
        raise InputError(f"--ground {path.name}: cannot read it ({exc.strerror})") from None
    except tomllib.TOMLDecodeError as exc:
        raise InputError(f"--ground {path.name}: not valid TOML ({exc})") from None
    if "ground" not in doc:
        raise InputError(f"--ground {path.name}: no [ground] table")
    return ground_from_toml_dict(doc["ground"], path.parent)


def ground_document(ground: Ground) -> dict[str, object]:
    """The ground as a JSON-ready dict, units in the key names (docs/terrain.md).

    A height field appears as its shape, spacing, RMS height and the SHA-256 of its heights
    (float64, row-major), so that two documents are equal exactly when the grounds are.

    Parameters
    ----------
    ground : Ground
    """
    doc: dict[str, object] = {
        "slope_deg": math.degrees(ground.slope),
        "slope_dir_deg": math.degrees(ground.slope_dir),
        "friction": ground.friction,
        "torsional_friction": ground.torsional_friction,
        "rolling_friction": ground.rolling_friction,
        "stiffness_n_per_m": ground.stiffness,
        "damping_ratio": ground.damping_ratio,
        "roughness": None,
    }
    field = ground.roughness
    if field is not None:
        import hashlib

        heights = np.ascontiguousarray(field.heights, dtype=np.float64)
        doc["roughness"] = {
            "shape": list(heights.shape),
            "spacing_m": field.spacing,
            "rms_m": field.rms,
            "sha256": hashlib.sha256(heights.tobytes()).hexdigest(),
        }
    return doc
