"""Motion schedules: what every actuated joint of a robot is commanded over a trial
(docs/schedules.md).

A :class:`Schedule` gives each joint variable (the joint a servo drives) a sequence of motions,
run one after another from the closed pose (0 rad):

* :class:`Ramp`: to an angle at a mean speed, after a delay, with the study's trapezoidal
  speed profile (:func:`selfright.models.opening.opening_angle`); the study's opening is one.
* :class:`Cycle`: ``offset + amplitude sin(2 pi f tau + phase)`` for ``count`` periods, after a
  delay: open-fold attempts, oscillating legs.
* :class:`Hold`: an angle (or the angle reached) for a time.

A variable without motions is commanded 0. Every command is clamped by MuJoCo to the servo's
command range; :func:`check_schedule` refuses motions that leave it.

Per-trial variation of timing and amplitude (:class:`ScheduleVariation`) is drawn from the
trial's seed in a stream of its own, so that the trial's other draws
(:class:`~selfright.trials.spec.Variation`) do not change. The trial's own servo delay and
speed scale of its left and right openings apply to the motions of those two variables, as they
do to the study's opening.

Angles in rad, speeds in rad/s, frequencies in Hz, times in s.
"""

from __future__ import annotations

import math
import tomllib
from collections.abc import Iterator, Mapping, Sequence
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np

from selfright.errors import InputError, check_finite, check_range
from selfright.models.opening import RAMP_FRACTION, opening_angle
from selfright.units import DEG

SCHEDULE_STREAM = 0x5C4ED
"""Second entropy word of the schedule variation's random stream: ``default_rng([seed, it])``."""


@dataclass(frozen=True)
class Ramp:
    """Move to ``angle`` at the mean speed ``speed`` after ``delay`` (docs/schedules.md).

    Attributes
    ----------
    angle : float
        Target (rad).
    speed : float
        Mean speed (rad/s), in (0, 100]; any value when the ramp does not move.
    delay : float
        Wait before the ramp starts (s), in [0, 600].
    """

    angle: float
    speed: float
    delay: float = 0.0


@dataclass(frozen=True)
class Cycle:
    """``offset + amplitude sin(2 pi frequency tau + phase)`` for ``count`` periods, after
    ``delay`` (docs/schedules.md). Before it starts and after it ends the command holds its
    first and last value.

    Attributes
    ----------
    amplitude : float
        rad, >= 0.
    frequency : float
        Hz, in (0, 1000].
    phase : float
        rad.
    offset : float
        rad.
    count : float
        Periods, in (0, 10000]; need not be whole.
    delay : float
        s, in [0, 600].
    """

    amplitude: float
    frequency: float
    phase: float = 0.0
    offset: float = 0.0
    count: float = 1.0
    delay: float = 0.0


@dataclass(frozen=True)
class Hold:
    """Hold ``angle`` (None: the angle reached) for ``duration`` (docs/schedules.md).

    Attributes
    ----------
    duration : float
        s, in [0, 600].
    angle : float or None
        rad.
    """

    duration: float
    angle: float | None = None


Motion = Ramp | Cycle | Hold
"""One motion of a joint variable's sequence."""


@dataclass(frozen=True)
class ScheduleVariation:
    """Per-trial variation of a schedule, drawn for each variable (docs/schedules.md). Each is
    the half-width of a uniform distribution.

    Attributes
    ----------
    delay : float
        Extra start delay of each variable's sequence, U(0, delay) (s), in [0, 0.5].
    speed_scale : float
        Each variable's motions run U(1 - s, 1 + s) times as fast (-), in [0, 0.5].
    amplitude_scale : float
        Each variable's angles (ramp and hold targets, cycle amplitudes and offsets) are
        multiplied by U(1 - a, 1 + a) (-), in [0, 0.5].
    """

    delay: float = 0.0
    speed_scale: float = 0.0
    amplitude_scale: float = 0.0

    def __post_init__(self) -> None:
        check_range("schedule variation delay_s", self.delay, 0.0, 0.5, unit="s")
        check_range("schedule variation speed_scale", self.speed_scale, 0.0, 0.5)
        check_range("schedule variation amplitude_scale", self.amplitude_scale, 0.0, 0.5)

    @property
    def is_none(self) -> bool:
        """Whether nothing varies."""
        return self.delay == 0.0 and self.speed_scale == 0.0 and self.amplitude_scale == 0.0


@dataclass(frozen=True)
class Timing:
    """How one variable's sequence runs in one trial: drawn variation applied.

    Attributes
    ----------
    delay : float
        Start of the sequence (s).
    speed_scale : float
        Its motions run this many times as fast (-).
    amplitude_scale : float
        Its angles are multiplied by this (-).
    """

    delay: float = 0.0
    speed_scale: float = 1.0
    amplitude_scale: float = 1.0


@dataclass(frozen=True)
class Schedule:
    """Motions of each joint variable over a trial (docs/schedules.md).

    Attributes
    ----------
    motions : tuple of (str, tuple of Motion)
        Each variable's name and its sequence, in the file's order.
    variation : ScheduleVariation
    name : str
        A label for tables and reports.
    """

    motions: tuple[tuple[str, tuple[Motion, ...]], ...]
    variation: ScheduleVariation = ScheduleVariation()
    name: str = "schedule"

    def __post_init__(self) -> None:
        names = [v for v, _ in self.motions]
        if len(set(names)) != len(names):
            raise InputError(f"schedule motion: a variable is listed twice in {names}")
        for variable, seq in self.motions:
            for k, motion in enumerate(seq):
                _check_motion(f"motion.{variable}[{k}]", motion)

    @property
    def variables(self) -> tuple[str, ...]:
        """The variables the schedule moves, in its order."""
        return tuple(v for v, _ in self.motions)

    def sequence(self, variable: str) -> tuple[Motion, ...]:
        """The motions of ``variable`` (empty if it has none).

        Parameters
        ----------
        variable : str
        """
        return dict(self.motions).get(variable, ())

    def timings(self, seed: int) -> dict[str, Timing]:
        """Each variable's drawn :class:`Timing` for the trial with ``seed``.

        Parameters
        ----------
        seed : int
            The trial's seed, >= 0.
        """
        v = self.variation
        if v.is_none:
            return {name: Timing() for name in self.variables}
        u = np.random.default_rng([seed, SCHEDULE_STREAM]).uniform(
            -1.0, 1.0, size=(len(self.motions), 3)
        )
        return {
            name: Timing(
                delay=float(v.delay * 0.5 * (1.0 + row[0])),
                speed_scale=float(1.0 + v.speed_scale * row[1]),
                amplitude_scale=float(1.0 + v.amplitude_scale * row[2]),
            )
            for name, row in zip(self.variables, u, strict=True)
        }


def _check_motion(where: str, m: object) -> None:
    """Check one motion's values (SI); the message names its place in the schedule."""
    if isinstance(m, Ramp):
        check_finite(f"schedule {where} angle", m.angle, "rad")
        check_range(f"schedule {where} speed", m.speed, 0.0, 100.0, unit="rad/s")
        check_range(f"schedule {where} delay", m.delay, 0.0, 600.0, unit="s")
    elif isinstance(m, Cycle):
        check_range(f"schedule {where} amplitude", m.amplitude, 0.0, 10.0, unit="rad")
        check_range(
            f"schedule {where} frequency", m.frequency, 0.0, 1000.0, lo_open=True, unit="Hz"
        )
        check_finite(f"schedule {where} phase", m.phase, "rad")
        check_finite(f"schedule {where} offset", m.offset, "rad")
        check_range(f"schedule {where} count", m.count, 0.0, 1e4, lo_open=True)
        check_range(f"schedule {where} delay", m.delay, 0.0, 600.0, unit="s")
    elif isinstance(m, Hold):
        check_range(f"schedule {where} duration", m.duration, 0.0, 600.0, unit="s")
        if m.angle is not None:
            check_finite(f"schedule {where} angle", m.angle, "rad")
    else:
        raise InputError(f"schedule {where} must be a Ramp, Cycle or Hold")


# ---------------------------------------------------------------------------------------------
# Evaluation


@dataclass(frozen=True)
class _Piece:
    """One motion placed in time: its command over ``t`` and its end."""

    start: float
    end: float
    angle_end: float
    moves: bool


def _place(m: Motion, start: float, angle: float, timing: Timing) -> _Piece:
    """Where motion ``m`` starts and ends (s) when the previous ends at ``start``, at ``angle``."""
    s, a = timing.speed_scale, timing.amplitude_scale
    if isinstance(m, Ramp):
        t0 = start + m.delay / s
        d = m.angle * a - angle
        end = t0 if d == 0.0 else t0 + abs(d) / (m.speed * s)
        return _Piece(t0, end, m.angle * a, d != 0.0)
    if isinstance(m, Cycle):
        t0 = start + m.delay / s
        end = t0 + m.count / (m.frequency * s)
        last = m.offset * a + m.amplitude * a * math.sin(2.0 * math.pi * m.count + m.phase)
        return _Piece(t0, end, last, m.amplitude > 0.0 or m.offset * a != angle)
    held = angle if m.angle is None else m.angle * a
    return _Piece(start, start + m.duration / s, held, held != angle)


def _command(m: Motion, t: np.ndarray, piece: _Piece, angle: float, timing: Timing) -> np.ndarray:
    """The command (rad) of motion ``m`` at times ``t``, from ``angle`` at its start."""
    s, a = timing.speed_scale, timing.amplitude_scale
    if isinstance(m, Ramp):
        d = m.angle * a - angle
        if d == 0.0:
            return np.full_like(t, angle)
        x = opening_angle(t, abs(d), m.speed * s, t_start=piece.start, ramp_fraction=RAMP_FRACTION)
        return angle + x if d > 0.0 else angle - x
    if isinstance(m, Cycle):
        tau = np.clip(t - piece.start, 0.0, piece.end - piece.start)
        return m.offset * a + m.amplitude * a * np.sin(
            2.0 * math.pi * m.frequency * s * tau + m.phase
        )
    return np.full_like(t, piece.angle_end)


def _pieces(motions: Sequence[Motion], timing: Timing) -> Iterator[tuple[Motion, _Piece, float]]:
    """Each motion of a sequence placed in time, one after another from 0 rad at
    ``timing.delay``, with the angle it starts from."""
    start, angle = timing.delay, 0.0
    for m in motions:
        piece = _place(m, start, angle, timing)
        yield m, piece, angle
        start, angle = piece.end, piece.angle_end


def sequence_window(
    motions: Sequence[Motion], timing: Timing = Timing()
) -> tuple[float | None, float | None]:
    """When one variable's sequence first and last moves its command (s).

    Parameters
    ----------
    motions : sequence of Motion
    timing : Timing

    Returns
    -------
    t_first, t_last : float or None
        Start of the first and end of the last motion that moves the command; None when none
        does.
    """
    first = last = None
    for _, piece, _ in _pieces(motions, timing):
        if piece.moves:
            first = piece.start if first is None else first
            last = piece.end
    return first, last


def sequence_end(motions: Sequence[Motion], timing: Timing = Timing()) -> float:
    """When one variable's sequence ends (s): the end of its last motion, holds included.

    Parameters
    ----------
    motions : sequence of Motion
    timing : Timing
    """
    end = timing.delay
    for _, piece, _ in _pieces(motions, timing):
        end = piece.end
    return end


def schedule_span(schedule: Schedule) -> float:
    """When the last motion of ``schedule`` ends, without variation (s), from 0.

    Parameters
    ----------
    schedule : Schedule
    """
    return max((sequence_end(seq) for _, seq in schedule.motions), default=0.0)


def sequence_commands(
    motions: Sequence[Motion], t: np.ndarray, timing: Timing = Timing()
) -> np.ndarray:
    """One variable's commands (rad) at times ``t`` (s), shape (n,).

    Parameters
    ----------
    motions : sequence of Motion
        Run one after another from 0 rad at ``timing.delay``; each holds its last value
        until the next starts, and the last holds it to the end.
    t : ndarray, shape (n,)
    timing : Timing
    """
    t = np.asarray(t, dtype=float)
    out = np.zeros_like(t)
    for m, piece, angle in _pieces(motions, timing):
        out = np.where(t >= piece.start, _command(m, t, piece, angle, timing), out)
    return out


def check_schedule(schedule: Schedule, ranges: Mapping[str, tuple[float, float]]) -> None:
    """Check that ``schedule`` names only known variables and stays within their ranges.

    Parameters
    ----------
    schedule : Schedule
    ranges : mapping of str to (float, float)
        Each commandable variable's command range (rad).
    """
    for variable, seq in schedule.motions:
        if variable not in ranges:
            known = ", ".join(ranges) or "none"
            raise InputError(
                f"schedule motion.{variable} names no servo variable of the robot (has: {known})"
            )
        lo, hi = ranges[variable]
        angle = 0.0
        for k, m in enumerate(seq):
            for key, value in _extremes(m, angle):
                if not lo - 1e-12 <= value <= hi + 1e-12:
                    raise InputError(
                        f"schedule motion.{variable}[{k}] {key} reaches {value / DEG:.6g} deg, "
                        f"outside the joint's range [{lo / DEG:.6g}, {hi / DEG:.6g}] deg"
                    )
            if isinstance(m, Ramp) and m.angle != angle and m.speed == 0.0:
                raise InputError(
                    f"schedule motion.{variable}[{k}] speed_deg_s must be > 0 for a ramp that moves"
                )
            angle = _place(m, 0.0, angle, Timing()).angle_end


def _extremes(m: Motion, angle: float) -> list[tuple[str, float]]:
    """The extreme commands of a motion and the key that sets each."""
    if isinstance(m, Ramp):
        return [("to_deg", m.angle)]
    if isinstance(m, Cycle):
        return [
            ("offset_deg - amplitude_deg", m.offset - m.amplitude),
            ("offset_deg + amplitude_deg", m.offset + m.amplitude),
        ]
    return [] if m.angle is None else [("to_deg", m.angle)]


# ---------------------------------------------------------------------------------------------
# Files

_MOTION_KEYS = {
    "ramp": {"kind", "to_deg", "speed_deg_s", "delay_s"},
    "cycle": {
        "kind",
        "amplitude_deg",
        "frequency_hz",
        "phase_deg",
        "offset_deg",
        "count",
        "delay_s",
    },
    "hold": {"kind", "duration_s", "to_deg"},
}
_VARIATION_KEYS = {
    "delay_s": "delay",
    "speed_scale": "speed_scale",
    "amplitude_scale": "amplitude_scale",
}


def _number(
    where: str,
    raw: Mapping[str, Any],
    key: str,
    default: float | None = None,
    **bounds: Any,
) -> float:
    """``raw[key]`` checked in the file's unit (the key's suffix), or ``default``."""
    if key not in raw:
        if default is None:
            raise InputError(f"schedule {where} needs {key}")
        return default
    return check_range(f"schedule {where} {key}", raw[key], **bounds)


def _motion(where: str, raw: object) -> Motion:
    """One motion table of a schedule file."""
    if not isinstance(raw, dict):
        raise InputError(f"schedule {where} must be a table with kind = ramp, cycle or hold")
    kind = raw.get("kind")
    if kind not in _MOTION_KEYS:
        raise InputError(f"schedule {where} kind must be one of ramp, cycle, hold, got {kind!r}")
    unknown = sorted(set(raw) - _MOTION_KEYS[kind])
    if unknown:
        raise InputError(f"schedule {where} has unknown key {unknown[0]!r} for a {kind}")
    if kind == "ramp":
        return Ramp(
            _number(where, raw, "to_deg", unit="deg") * DEG,
            _number(where, raw, "speed_deg_s", lo=0.0, hi=5729.0, lo_open=True, unit="deg/s") * DEG,
            _number(where, raw, "delay_s", 0.0, lo=0.0, hi=600.0, unit="s"),
        )
    if kind == "cycle":
        return Cycle(
            _number(where, raw, "amplitude_deg", lo=0.0, hi=570.0, unit="deg") * DEG,
            _number(where, raw, "frequency_hz", lo=0.0, hi=1000.0, lo_open=True, unit="Hz"),
            _number(where, raw, "phase_deg", 0.0, unit="deg") * DEG,
            _number(where, raw, "offset_deg", 0.0, unit="deg") * DEG,
            _number(where, raw, "count", 1.0, lo=0.0, hi=1e4, lo_open=True),
            _number(where, raw, "delay_s", 0.0, lo=0.0, hi=600.0, unit="s"),
        )
    held = _number(where, raw, "to_deg", unit="deg") * DEG if "to_deg" in raw else None
    return Hold(_number(where, raw, "duration_s", lo=0.0, hi=600.0, unit="s"), held)


def schedule_from_dict(doc: Mapping[str, Any], name: str = "schedule") -> Schedule:
    """A schedule from a parsed schedule file (docs/schedules.md).

    Parameters
    ----------
    doc : mapping
        The file's tables: ``name`` (optional), ``[variation]`` (optional) and
        ``[motion.<variable>]`` (one motion) or ``[[motion.<variable>]]`` (a sequence).
    name : str
        The name when the file gives none.
    """
    unknown = sorted(set(doc) - {"name", "motion", "variation"})
    if unknown:
        raise InputError(f"schedule has unknown key {unknown[0]!r} (has name, motion, variation)")
    motion = doc.get("motion")
    if not isinstance(motion, dict) or not motion:
        raise InputError("schedule motion must name at least one variable: [[motion.<variable>]]")
    motions = []
    for variable, raw in motion.items():
        seq = raw if isinstance(raw, list) else [raw]
        if not seq:
            raise InputError(f"schedule motion.{variable} has no motion")
        motions.append(
            (variable, tuple(_motion(f"motion.{variable}[{k}]", r) for k, r in enumerate(seq)))
        )
    raw_var = doc.get("variation", {})
    if not isinstance(raw_var, dict):
        raise InputError("schedule variation must be a table")
    bad = sorted(set(raw_var) - set(_VARIATION_KEYS))
    if bad:
        raise InputError(
            f"schedule variation has unknown key {bad[0]!r} (has {', '.join(_VARIATION_KEYS)})"
        )
    variation = ScheduleVariation(
        **{
            field: check_finite(f"schedule variation {key}", raw_var[key])
            for key, field in _VARIATION_KEYS.items()
            if key in raw_var
        }
    )
    label = doc.get("name", name)
    if not isinstance(label, str) or not label:
        raise InputError("schedule name must be a non-empty string")
    return Schedule(tuple(motions), variation, label)


def read_schedule(path: str | Path) -> Schedule:
    """Read a schedule file (TOML, docs/schedules.md).

    Parameters
    ----------
    path : str or Path
    """
    p = Path(path)
    try:
        doc = tomllib.loads(p.read_text())
    except FileNotFoundError:
        raise InputError(f"schedule file not found: {p}") from None
    except (OSError, UnicodeDecodeError, tomllib.TOMLDecodeError) as exc:
        raise InputError(f"schedule file {p} cannot be read: {exc}") from None
    return schedule_from_dict(doc, p.stem)


def _deg(x: float) -> str:
    return repr(float(x / DEG))


def schedule_text(schedule: Schedule) -> str:
    """The schedule as a schedule file (TOML) that :func:`read_schedule` reads back.

    Parameters
    ----------
    schedule : Schedule
    """
    lines = [f"name = {schedule.name!r}", ""]
    v = schedule.variation
    if not v.is_none:
        lines += ["[variation]"]
        lines += [f"{key} = {getattr(v, field)!r}" for key, field in _VARIATION_KEYS.items()]
        lines += [""]
    for variable, seq in schedule.motions:
        for m in seq:
            lines += [f"[[motion.{variable}]]"] + _motion_lines(m) + [""]
    return "\n".join(lines)


def _motion_lines(m: Motion) -> list[str]:
    if isinstance(m, Ramp):
        return [
            'kind = "ramp"',
            f"to_deg = {_deg(m.angle)}",
            f"speed_deg_s = {_deg(m.speed)}",
            f"delay_s = {m.delay!r}",
        ]
    if isinstance(m, Cycle):
        return [
            'kind = "cycle"',
            f"amplitude_deg = {_deg(m.amplitude)}",
            f"frequency_hz = {m.frequency!r}",
            f"phase_deg = {_deg(m.phase)}",
            f"offset_deg = {_deg(m.offset)}",
            f"count = {m.count!r}",
            f"delay_s = {m.delay!r}",
        ]
    out = ['kind = "hold"', f"duration_s = {m.duration!r}"]
    return out if m.angle is None else out + [f"to_deg = {_deg(m.angle)}"]


def opening_schedule(
    variables: tuple[str, str], theta: tuple[float, float], omega: tuple[float, float]
) -> Schedule:
    """The study's opening as a schedule: each of two variables ramps to its opening.

    Both protocols of the study (symmetric: equal openings; asymmetric: a larger and a
    smaller one, docs/protocols.md) are this schedule; the simulator runs them through it.

    Parameters
    ----------
    variables : (str, str)
        The left and right opening variables.
    theta : (float, float)
        Each opening (rad), >= 0.
    omega : (float, float)
        Each mean speed (rad/s).
    """
    return Schedule(
        tuple((v, (Ramp(th, w),)) for v, th, w in zip(variables, theta, omega, strict=True)),
        name="opening",
    )
