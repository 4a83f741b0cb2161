"""MkDocs hook: the parts of the site that are generated from the package when it is built.

So that they cannot drift from the code, these are never written by hand:

* the figures ``img/*.png``, drawn by :mod:`selfright.report.diagrams` (they are added to the
  site as generated files; nothing is written into ``docs/``);
* the morphology field table (from :data:`selfright.geometry.morphology.RANGES`, the TOML keys
  and the comments of the :class:`~selfright.geometry.morphology.Morphology` dataclass);
* each preset's table (from its packaged TOML file: values, provenance and comments);
* the CLI reference (from the Typer application itself: every command, argument and option
  with its help, default and type);
* the architecture, from the README's section of that name.

A page asks for a part with an HTML comment on a line of its own, ``<!-- selfright:NAME ARG -->``;
an unknown name fails the build.
"""

from __future__ import annotations

import ast
import io
import math
import re
import tokenize
from collections.abc import Callable
from dataclasses import MISSING, fields
from pathlib import Path
from typing import Any

from mkdocs.structure.files import File, Files

_MARKER = re.compile(r"^<!-- selfright:(?P<name>[a-z-]+)(?: (?P<arg>[^>]*?))? -->$", re.M)

# Valid values of the fields that selfright.geometry.morphology.RANGES does not cover (its
# validate() checks them); a field in neither place fails the build.
_OTHER_RANGES = {
    "name": "non-empty string",
    "com_body": "inside the body box; none: the box centre",
    "inertia_body": "each component in (0, 100] kg m^2; none: the uniform box's",
    "wing_axis": "any nonzero direction, normalised on construction; none: +y",
    "wing_pivot": "x and z in [-L, L], y in [-W/2, W/2]; none: (x_hinge, 0, z_hinge)",
    "wing_root_axis": "nonzero, at least 30 deg from +x and the opening hinge; none: +z",
    "body_front_chamfer": "[0, min(h_body / 2, l_body)] m, not with body_front_radius; none: square",
    "body_front_radius": "[0, min(h_body / 2, l_body)] m, not with body_front_chamfer; none: square",
}
# The figures of the site: file name -> (drawing function, preset drawn).
_FIGURES = {
    "conventions.png": ("conventions_figure", "robot-83g"),
    "pitch-roll.png": ("pitch_roll_figure", "robot-83g"),
    "morphology-robot-83g.png": ("morphology_figure", "robot-83g"),
    "morphology-study-planar-robot.png": ("morphology_figure", "study-planar-robot"),
}


# ---------------------------------------------------------------------------------------------
# Figures


def on_files(files: Files, config: Any) -> Files:
    """Add the figures drawn by :mod:`selfright.report.diagrams` to the site."""
    from selfright import preset
    from selfright.report import diagrams
    from selfright.report.figures import plt

    for name, (function, preset_name) in _FIGURES.items():
        fig = getattr(diagrams, function)(preset(preset_name))
        buffer = io.BytesIO()
        fig.savefig(buffer, format="png", dpi=110, bbox_inches="tight")
        plt.close(fig)
        files.append(File.generated(config, f"img/{name}", content=buffer.getvalue()))
    return files


# ---------------------------------------------------------------------------------------------
# The morphology fields


def _field_comments(path: Path, class_name: str) -> dict[str, tuple[str, str]]:
    """By field of dataclass ``class_name`` in ``path``: (its line comment, the block comment
    on the lines just above it, if any)."""
    source = path.read_text()
    comments = {
        tok.start[0]: tok.string.lstrip("#").strip()
        for tok in tokenize.generate_tokens(io.StringIO(source).readline)
        if tok.type == tokenize.COMMENT
    }
    lines = source.splitlines()
    tree = ast.parse(source)
    cls = next(n for n in tree.body if isinstance(n, ast.ClassDef) and n.name == class_name)
    out = {}
    for node in cls.body:
        if isinstance(node, ast.AnnAssign) and isinstance(node.target, ast.Name):
            row = node.lineno
            block = []
            above = row - 1
            while above in comments and lines[above - 1].strip().startswith("#"):
                block.insert(0, comments[above])
                above -= 1
            out[node.target.id] = (comments.get(row, ""), " ".join(block))
    return out


def _interval(lo: float | None, hi: float | None, lo_open: bool, hi_open: bool) -> str:
    def show(x: float) -> str:
        if x == math.pi:
            return "pi"
        return f"{x:g}"

    if lo is None and hi is None:
        return "any finite value"
    left = "-inf" if lo is None else show(lo)
    right = "inf" if hi is None else show(hi)
    lb = "(" if lo is None or lo_open else "["
    rb = ")" if hi is None or hi_open else "]"
    return f"{lb}{left}, {right}{rb}"


def morphology_fields(_: str | None) -> str:
    """The table of every :class:`Morphology` field: file key, unit, meaning, valid range."""
    from selfright.geometry import morphology

    comments = _field_comments(Path(morphology.__file__), "Morphology")
    rows = [
        "| field<br>key in a file | unit | meaning | valid values | default |",
        "|---|---|---|---|---|",
    ]
    for f in fields(morphology.Morphology):
        line, block = comments.get(f.name, ("", ""))
        unit, _, meaning = line.partition(",") if "," in line else ("", "", line)
        meaning = (meaning.strip() + (" " + block if block else "")).strip()
        if f.name in morphology.RANGES:
            lo, hi, lo_open, hi_open, _unit = morphology.RANGES[f.name]
            valid = _interval(lo, hi, lo_open, hi_open)
            if f.name == "theta_wing_max":
                valid = "(0, 180] deg in a file, (0, pi] rad in the dataclass"
        elif f.name in _OTHER_RANGES:
            valid = _OTHER_RANGES[f.name]
        else:
            raise ValueError(f"no valid range known for Morphology.{f.name}: add it to the hook")
        key = "name" if f.name == "name" else morphology._TOML_KEYS[f.name][0]
        default = "required" if f.default is MISSING else f"`{f.default!r}`"
        if f.name == "name":
            unit, meaning = "-", "what the robot or animal is called"
        rows.append(
            f"| `{f.name}`<br>`{key}` | {unit.strip() or '-'} | {_cell(meaning)} | {_cell(valid)} "
            f"| {default} |"
        )
    return "\n".join(rows)


def _cell(text: str) -> str:
    return text.replace("|", "\\|")


# ---------------------------------------------------------------------------------------------
# The presets


def _file_comments(text: str) -> dict[str, str]:
    """By ``table.key`` (top-level keys bare): the comment on the key's line in a TOML file."""
    out, table = {}, ""
    for line in text.splitlines():
        head = re.match(r"^\[([^\]]+)\]", line)
        if head:
            table = head.group(1) + "."
            continue
        m = re.match(r"^([A-Za-z0-9_]+)\s*=[^#]*#\s*(.+)$", line)
        if m:
            out[table + m.group(1)] = m.group(2).strip()
    return out


def _value(value: object) -> str:
    if isinstance(value, (list, tuple)):
        return "(" + ", ".join(f"{float(v):.6g}" for v in value) + ")"
    if isinstance(value, float):
        return f"{value:.6g}"
    return str(value)


def preset_table(name: str | None) -> str:
    """Every value of preset ``name`` with its source and the comment of its file's line."""
    from selfright import presets

    if name is None:
        raise ValueError("selfright:preset needs a preset name")
    comments = _file_comments(presets.preset_text(name))
    rows = ["| key | value | source | note |", "|---|---|---|---|"]
    for key, row in presets.parameter_table(name).items():
        note = comments.get(key, "") or comments.get(f"provenance.{key}", "")
        rows.append(f"| `{key}` | {_value(row['value'])} | {row['source']} | {_cell(note)} |")
    p = presets.load(name)
    if p.mujoco_version is not None:
        rows += ["", f"Calibrated with MuJoCo {p.mujoco_version}: {p.note}"]
    return "\n".join(rows)


def preset_list(_: str | None) -> str:
    """One row per preset: its name and the first comment line of its file."""
    from selfright import presets

    rows = ["| preset | what it is |", "|---|---|"]
    for name in presets.NAMES:
        header = []
        for line in presets.preset_text(name).splitlines():
            if not line.startswith("#"):
                break
            header.append(line.lstrip("# "))
        first = " ".join(header).split(": ", 1)[-1]
        sentence = first.split(". ", 1)[0].rstrip(".") + "."
        rows.append(f"| [`{name}`](#{name}) | {_cell(sentence)} |")
    return "\n".join(rows)


def preset_file(name: str | None) -> str:
    """The packaged file of preset ``name``, as ``selfright presets --export`` writes it."""
    from selfright import presets

    if name is None:
        raise ValueError("selfright:preset-file needs a preset name")
    return "```toml\n" + presets.preset_text(name).rstrip() + "\n```"


# ---------------------------------------------------------------------------------------------
# The CLI reference


def _command_section(name: str, command: Any, parent: Any) -> list[str]:
    from typer import _click as click

    ctx = click.Context(command, info_name=name, parent=parent)
    usage = " ".join(["selfright", name, *command.collect_usage_pieces(ctx)])
    out = [f"## `selfright {name}`", "", (command.help or "").strip(), "", "```text", usage, "```"]
    rows = [(p.get_help_record(ctx), p) for p in command.params]
    rows = [(r, p) for r, p in rows if r is not None]
    if rows:
        out += ["", "| argument or option | description |", "|---|---|"]
        for (flags, text), _param in rows:
            out.append(f"| `{flags}` | {_cell(' '.join(text.split()))} |")
    return out + [""]


def cli_reference(_: str | None) -> str:
    """Every command of ``selfright``, in the order of ``selfright --help``."""
    import typer.main
    from typer import _click as click

    from selfright.cli.app import app

    root = typer.main.get_command(app)
    ctx = click.Context(root, info_name="selfright")
    out = []
    for name in root.list_commands(ctx):
        out += _command_section(name, root.get_command(ctx, name), ctx)
    return "\n".join(out)


def readme_section(heading: str | None) -> str:
    """The README's section ``## heading``, without its heading, as the README has it."""
    if heading is None:
        raise ValueError("selfright:readme-section needs a heading")
    readme = (Path(__file__).resolve().parents[2] / "README.md").read_text()
    match = re.search(rf"^## {re.escape(heading)}\n(.*?)(?=^## |\Z)", readme, re.M | re.S)
    if match is None:
        raise ValueError(f"README.md has no section '## {heading}'")
    return match.group(1).strip()


_GENERATORS: dict[str, Callable[[str | None], str]] = {
    "readme-section": readme_section,
    "morphology-fields": morphology_fields,
    "preset": preset_table,
    "preset-list": preset_list,
    "preset-file": preset_file,
    "cli": cli_reference,
}


def on_page_markdown(markdown: str, page: Any, config: Any, files: Files) -> str:
    """Replace each ``<!-- selfright:NAME ARG -->`` line by its generated Markdown."""

    def generate(match: re.Match[str]) -> str:
        name = match.group("name")
        if name not in _GENERATORS:
            raise ValueError(f"{page.file.src_path}: unknown generated part {name!r}")
        return _GENERATORS[name](match.group("arg"))

    return _MARKER.sub(generate, markdown)
