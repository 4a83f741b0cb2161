"""The preset registry: named robots and animals, each one TOML file in this package.

A preset file ``selfright/presets/<name>.toml`` (docs/presets.md) is a morphology file
(docs/morphology.md: the morphology at the top level, the unit in every key name) with three
tables more:

* ``[variation]``: the robot's trial-to-trial variation (docs/simulation.md), SI units in the
  key names (:data:`selfright.trials.spec.VARIATION_TOML_KEYS`);
* ``[calibration]``: for a preset with fitted values, ``mujoco_version``, the MuJoCo release it
  was calibrated with, and ``note``, what the fit was made on;
* ``[provenance]`` and ``[provenance.variation]``: where each value comes from, by key:

  - ``study``: given by Li, Kessens, Fearing & Full (2017);
  - ``assumed``: chosen where the study is silent (the starting values of the calibration
    included);
  - ``fitted``: calibrated to the physical robot's observations (``selfright calibrate``).

  A key that the morphology leaves out (``inertia_body_kg_m2``, for example) has a provenance
  too: it is that of the default used in its place.

:func:`read` reads such a file, or a plain morphology file: without a ``[variation]`` table it
takes the assumed starting values :data:`ASSUMED_VARIATION`. :func:`to_toml` writes one;
``selfright calibrate`` writes its result this way.
"""

from __future__ import annotations

import json
import textwrap
import tomllib
import warnings
from collections.abc import Callable, Mapping, Sequence
from dataclasses import dataclass, field, fields
from functools import cache
from importlib import resources
from pathlib import Path

from selfright.errors import InputError, check_choice
from selfright.geometry.morphology import (
    _TOML_KEYS,
    STRUCTURE_OPTIONS,
    Morphology,
    from_toml_dict,
    to_toml_dict,
)
from selfright.trials.spec import (
    VARIATION_TOML_KEYS,
    Variation,
    variation_from_toml_dict,
    variation_to_toml_dict,
)
from selfright.units import DEG

Source = str  # "study" | "assumed" | "fitted"

SOURCES: tuple[Source, ...] = ("study", "assumed", "fitted")
"""The provenances a value can have (module docstring)."""

NAMES: tuple[str, ...] = ("robot-83g", "robot-100g", "study-planar-robot", "cockroach")
"""The presets, in the order the CLI lists them; each is the file ``<name>.toml`` here."""

ASSUMED_VARIATION = Variation(
    pitch=2.0 * DEG,  # rad
    roll=2.0 * DEG,  # rad
    yaw=5.0 * DEG,  # rad
    friction_scale=0.1,  # -
    delay=0.02,  # s
    speed_scale=0.05,  # -
    friction_part_scale=0.0,  # -
)
"""The assumed starting values of the trial-to-trial variation (docs/simulation.md): 2, 2 and
5 deg of initial pitch, roll and yaw, 10 % friction, a servo delay of up to 0.02 s and 5 % servo
speed. A morphology file without a ``[variation]`` table gets them; the presets without fitted
values (``study-planar-robot``, ``cockroach``) state them in their files."""

_MORPHOLOGY_KEYS = {"name": "name", **{key: name for name, (key, _) in _TOML_KEYS.items()}}
_VARIATION_FIELDS = {key: name for name, key in VARIATION_TOML_KEYS.items()}
_CALIBRATION_KEYS = ("mujoco_version", "note")


@dataclass(frozen=True)
class Preset:
    """A preset, or a morphology file, as read (module docstring).

    Attributes
    ----------
    morphology : Morphology
        SI values.
    variation : Variation
        The trial-to-trial variation (SI), :data:`ASSUMED_VARIATION` where the file gives none.
    provenance : mapping of str to str
        Source (:data:`SOURCES`) of each :class:`Morphology` field, by field name; a file may
        leave some out.
    variation_provenance : mapping of str to str
        Source of each :class:`~selfright.trials.spec.Variation` field, by field name.
    mujoco_version : str or None
        The MuJoCo release the fitted values were calibrated with; None if nothing is fitted.
    note : str
        What the calibration was made on ("" if nothing is fitted).
    """

    morphology: Morphology
    variation: Variation
    provenance: Mapping[str, Source] = field(default_factory=dict, hash=False)
    variation_provenance: Mapping[str, Source] = field(default_factory=dict, hash=False)
    mujoco_version: str | None = None
    note: str = ""

    @property
    def name(self) -> str:
        """The morphology's name."""
        return self.morphology.name


# ---------------------------------------------------------------------------------------------
# Reading


def _table(doc: dict[str, object], key: str, source: str) -> dict[str, object] | None:
    value = doc.pop(key, None)
    if value is not None and not isinstance(value, dict):
        raise InputError(f"{source}: {key} must be a table ([{key}])")
    return value


def _sources(
    table: Mapping[str, object], names: Mapping[str, str], where: str, source: str
) -> dict[str, Source]:
    out = {}
    for key, src in table.items():
        if key not in names:
            raise InputError(
                f"{source}: unknown key {key!r} in [{where}]; valid keys: " + ", ".join(names)
            )
        if src not in SOURCES:
            raise InputError(
                f"{source}: [{where}] {key} must be one of {', '.join(SOURCES)}, got {src!r}"
            )
        out[names[key]] = str(src)
    return out


def _calibration(table: Mapping[str, object] | None, source: str) -> tuple[str | None, str]:
    table = {} if table is None else table
    for key, value in table.items():
        if key not in _CALIBRATION_KEYS:
            raise InputError(
                f"{source}: unknown key {key!r} in [calibration]; valid keys: "
                + ", ".join(_CALIBRATION_KEYS)
            )
        if not isinstance(value, str) or not value:
            raise InputError(f"{source}: [calibration] {key} must be a non-empty string")
    version = table.get("mujoco_version")
    return (None if version is None else str(version)), str(table.get("note", ""))


def _check_complete(p: Preset, variation_keys: set[str], source: str) -> None:
    """A packaged preset gives its whole variation and every value's provenance."""
    morph_key = {name: key for key, name in _MORPHOLOGY_KEYS.items()}
    missing = [f"variation.{k}" for f, k in VARIATION_TOML_KEYS.items() if f not in variation_keys]
    missing += [
        f"provenance.{morph_key[f.name]}"
        for f in fields(Morphology)
        if f.name not in p.provenance
        and not (f.name in STRUCTURE_OPTIONS and getattr(p.morphology, f.name) is None)
    ]
    missing += [
        f"provenance.variation.{k}"
        for f, k in VARIATION_TOML_KEYS.items()
        if f not in p.variation_provenance
    ]
    if missing:
        raise InputError(f"{source}: a preset file must give {missing[0]}")
    fitted = "fitted" in (*p.provenance.values(), *p.variation_provenance.values())
    if fitted and p.mujoco_version is None:
        raise InputError(f"{source}: fitted values need [calibration] mujoco_version")


def from_toml_document(
    doc: Mapping[str, object], source: str = "morphology file", *, complete: bool = False
) -> Preset:
    """Build and validate a preset from a parsed preset or morphology file.

    Parameters
    ----------
    doc : mapping
        The file's TOML document (module docstring).
    source : str
        Names the file in error messages.
    complete : bool
        Require what a packaged preset gives: the whole ``[variation]`` table, the provenance of
        every value, and ``[calibration] mujoco_version`` if any value is fitted.

    Raises
    ------
    InputError
        On an unknown key or table, a value out of range, or a missing value.
    """
    rest = dict(doc)
    var_table = _table(rest, "variation", source)
    calibration = _table(rest, "calibration", source)
    prov_table = dict(_table(rest, "provenance", source) or {})  # the caller's doc is kept
    var_prov_table = _table(prov_table, "variation", "[provenance] of " + source) or {}
    morphology = from_toml_dict(rest, source=source)
    variation = variation_from_toml_dict(var_table or {}, ASSUMED_VARIATION, source=source)
    var_prov = _sources(var_prov_table, _VARIATION_FIELDS, "provenance.variation", source)
    given = {_VARIATION_FIELDS[k] for k in var_table or {}}
    if not complete:  # values the file leaves out are the assumed starting values
        for name in VARIATION_TOML_KEYS:
            if name not in given:
                var_prov.setdefault(name, "assumed")
    version, note = _calibration(calibration, source)
    preset = Preset(
        morphology=morphology,
        variation=variation,
        provenance=_sources(prov_table, _MORPHOLOGY_KEYS, "provenance", source),
        variation_provenance=var_prov,
        mujoco_version=version,
        note=note,
    )
    if complete:
        _check_complete(preset, given, source)
    return preset


def read(path: str | Path) -> Preset:
    """Read and validate a preset file or a morphology file (module docstring).

    Parameters
    ----------
    path : str or Path
        A TOML file: a morphology, optionally with the preset tables.
    """
    p = Path(path)
    try:
        doc = tomllib.loads(p.read_text())
    except FileNotFoundError:
        raise InputError(f"morphology file {str(p)!r} does not exist") from None
    except (tomllib.TOMLDecodeError, UnicodeDecodeError) as exc:
        raise InputError(f"morphology file {str(p)!r} is not valid TOML: {exc}") from None
    return from_toml_document(doc, source=str(p))


def preset_text(name: str) -> str:
    """The text of the packaged file of preset ``name``, comments included.

    Parameters
    ----------
    name : str
        One of :data:`NAMES`.
    """
    check_choice("preset", name, NAMES)
    return resources.files(__name__).joinpath(f"{name}.toml").read_text(encoding="utf-8")


@cache
def load(name: str) -> Preset:
    """The packaged preset ``name``; raises :class:`~selfright.errors.InputError` if unknown.

    Parameters
    ----------
    name : str
        One of :data:`NAMES`.
    """
    doc = tomllib.loads(preset_text(name))
    preset = from_toml_document(doc, source=f"preset file {name}.toml", complete=True)
    if preset.name != name:
        raise InputError(f"preset file {name}.toml: name must be {name!r}, got {preset.name!r}")
    return preset


def get(name: str) -> Morphology:
    """The morphology of preset ``name``; raises :class:`~selfright.errors.InputError` if
    unknown.

    Parameters
    ----------
    name : str
        One of :data:`NAMES`.
    """
    return load(name).morphology


def variation(name: str) -> Variation:
    """The trial-to-trial variation of preset ``name`` (docs/simulation.md).

    Parameters
    ----------
    name : str
        One of :data:`NAMES`.
    """
    return load(name).variation


def provenance(name: str) -> dict[str, Source]:
    """Where each field of preset ``name``'s morphology comes from: "study", "assumed" or
    "fitted".

    Parameters
    ----------
    name : str
        One of :data:`NAMES`.
    """
    return dict(load(name).provenance)


def parameter_table(name: str) -> dict[str, dict[str, object]]:
    """Every parameter of preset ``name`` with its provenance, as ``selfright presets`` lists it.

    Parameters
    ----------
    name : str
        One of :data:`NAMES`.

    Returns
    -------
    dict
        By key, ``{"value": ..., "source": ...}``: the morphology's file keys (docs/morphology.md,
        the unit in each key name; ``name`` left out), ``m_body_kg`` and ``m_wing_kg``, then
        ``variation.<key>`` for each key of the ``[variation]`` table. The source is one of
        :data:`SOURCES`, or ``"derived"`` for a value computed from the others.
    """
    p = load(name)
    m = p.morphology
    rows: dict[str, dict[str, object]] = {
        key: {"value": value, "source": p.provenance.get(_MORPHOLOGY_KEYS.get(key, key), "derived")}
        for key, value in to_toml_dict(m).items()
        if key != "name"
    }
    rows["m_body_kg"] = {"value": m.m_body, "source": "derived"}
    rows["m_wing_kg"] = {"value": m.m_wing, "source": "derived"}
    for field_name, key in VARIATION_TOML_KEYS.items():
        rows[f"variation.{key}"] = {
            "value": getattr(p.variation, field_name),
            "source": p.variation_provenance[field_name],
        }
    return rows


def default_variation(m: Morphology) -> Variation:
    """The variation of the preset that ``m`` is named after (variants made with
    :meth:`Morphology.replace` keep it), else :data:`ASSUMED_VARIATION`.

    Parameters
    ----------
    m : Morphology
        Any morphology; only its ``name`` is used.
    """
    return variation(m.name) if m.name in NAMES else ASSUMED_VARIATION


def _constructor(name: str) -> Callable[[], Morphology]:
    def build() -> Morphology:
        return get(name)

    build.__doc__ = f"The ``{name}`` preset (``selfright/presets/{name}.toml``)."
    return build


PRESETS: dict[str, Callable[[], Morphology]] = {name: _constructor(name) for name in NAMES}
"""Named constructors of the presets, the CLI's ``--preset`` choices."""


# ---------------------------------------------------------------------------------------------
# Writing


def _toml_value(value: object) -> str:
    if isinstance(value, str):
        return json.dumps(value, ensure_ascii=False).replace("\x7f", "\\u007f")
    if isinstance(value, (list, tuple)):
        return "[" + ", ".join(_toml_value(v) for v in value) + "]"
    return repr(float(value))  # type: ignore[arg-type]


def _toml_lines(table: Mapping[str, object], comments: Mapping[str, str], prefix: str) -> list[str]:
    out = []
    for key, value in table.items():
        comment = comments.get(prefix + key)
        line = f"{key} = {_toml_value(value)}"
        out.append(line if comment is None else f"{line}  # {comment}")
    return out


def _note_lines(note: str) -> list[str]:
    """``note = ...``, wrapped as a multi-line string that reads back to ``note`` exactly."""
    lines = textwrap.wrap(note, 92, break_long_words=False, break_on_hyphens=False)
    if len(lines) < 2 or note != " ".join(note.split()) or " ".join(lines) != note:
        return [f"note = {_toml_value(note)}"]
    body = [_toml_value(line)[1:-1] for line in lines]
    return ['note = """\\', *(f"{b} \\" for b in body[:-1]), f'{body[-1]}"""']


def to_toml(
    preset: Preset, comments: Mapping[str, str] | None = None, header: Sequence[str] = ()
) -> str:
    """The text of ``preset``'s file, which :func:`read` reads back to ``preset`` exactly.

    Floats are written with ``repr``, so they read back bit for bit.

    Parameters
    ----------
    preset : Preset
        The preset, or a morphology file's contents.
    comments : mapping of str to str, optional
        A comment for the line of a key: ``"m_total_kg"`` at the top level,
        ``"variation.pitch_rad"``, ``"provenance.mu"`` or ``"provenance.variation.yaw_rad"``.
    header : sequence of str
        Comment lines at the top of the file.
    """
    notes = dict(comments or {})
    morph_key = {name: key for key, name in _MORPHOLOGY_KEYS.items()}
    out = [f"# {h}".rstrip() for h in header]
    out += [""] if out else []
    out += _toml_lines(to_toml_dict(preset.morphology), notes, "")
    out += ["", "[variation]", "# Half-widths of uniform distributions (docs/simulation.md)."]
    out += _toml_lines(variation_to_toml_dict(preset.variation), notes, "variation.")
    if preset.mujoco_version is not None or preset.note:
        out += ["", "[calibration]"]
        if preset.mujoco_version is not None:
            out.append(f"mujoco_version = {_toml_value(preset.mujoco_version)}")
        if preset.note:
            out += _note_lines(preset.note)
    out += ["", "[provenance]", f"# One of: {', '.join(SOURCES)} (docs/presets.md)."]
    prov = {morph_key[f.name]: preset.provenance.get(f.name) for f in fields(Morphology)}
    out += _toml_lines({k: v for k, v in prov.items() if v is not None}, notes, "provenance.")
    out += ["", "[provenance.variation]"]
    var_prov = {VARIATION_TOML_KEYS[f]: s for f, s in preset.variation_provenance.items()}
    out += _toml_lines(
        {k: var_prov[k] for k in VARIATION_TOML_KEYS.values() if k in var_prov},
        notes,
        "provenance.variation.",
    )
    return "\n".join(out) + "\n"


def write(
    preset: Preset,
    path: str | Path,
    comments: Mapping[str, str] | None = None,
    header: Sequence[str] = (),
) -> None:
    """Write ``preset`` as a preset file (:func:`to_toml`), atomically.

    Parameters
    ----------
    preset : Preset
        The preset to write.
    path : str or Path
        The file; replaced whole, or left as it was on failure.
    comments, header
        Line comments and header lines, as for :func:`to_toml`.
    """
    from selfright.atomic import write_atomic

    write_atomic(Path(path), to_toml(preset, comments, header))


# ---------------------------------------------------------------------------------------------
# The MuJoCo release


class MujocoVersionWarning(UserWarning):
    """A preset's fitted values are used with another MuJoCo release than their calibration's."""


_WARNED: set[tuple[str, str, str]] = set()


def mujoco_mismatch(preset: Preset, running: str | None = None) -> str | None:
    """Why ``preset`` may not reproduce its calibration on MuJoCo ``running``, or None if it
    was calibrated on that release or has no fitted values.

    Parameters
    ----------
    preset : Preset
        The preset, with the release of its calibration.
    running : str, optional
        The MuJoCo release to compare with; default the imported one.
    """
    if preset.mujoco_version is None:
        return None
    if running is None:
        import mujoco

        running = mujoco.__version__
    if running == preset.mujoco_version:
        return None
    return (
        f"preset {preset.name!r} was calibrated with MuJoCo {preset.mujoco_version}, but this "
        f"run uses MuJoCo {running}: its fitted values may not reproduce the calibration "
        "(the results record the release)"
    )


def warn_mujoco_mismatch(preset: Preset, running: str | None = None) -> str | None:
    """:func:`mujoco_mismatch`, issued once per process and release pair as a
    :class:`MujocoVersionWarning`; returns the message (None if the releases agree).

    Parameters
    ----------
    preset, running
        As for :func:`mujoco_mismatch`.
    """
    if running is None:
        import mujoco

        running = mujoco.__version__
    message = mujoco_mismatch(preset, running)
    key = (preset.name, str(preset.mujoco_version), running)
    if message is not None and key not in _WARNED:
        _WARNED.add(key)
        warnings.warn(message, MujocoVersionWarning, stacklevel=2)
    return message
