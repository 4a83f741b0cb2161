"""The package's layers: data flows one way, and a lower layer never imports a higher one.

The order is the README's architecture diagram: infrastructure (errors, atomic files, progress
bars), then geometry, models, trials, presets, sim, experiments, calibration, report and cli.
Imports inside functions count as much as those at the top of a module.
"""

from __future__ import annotations

import ast
from pathlib import Path

import pytest

PACKAGE = Path(__file__).resolve().parents[1] / "selfright"

LAYERS = [
    {"errors", "atomic", "deprecation", "file_safety", "progress", "units", "vary"},
    {"geometry"},
    {"models"},
    {"trials"},
    {"presets"},
    {"sim"},
    {"experiments"},
    {"calibration"},
    {"report"},
    {"cli"},
]


def _layer(part: str) -> int:
    for i, names in enumerate(LAYERS):
        if part in names:
            return i
    raise AssertionError(f"selfright.{part} is in no layer: add it to LAYERS and the README")


def _imported_parts(path: Path) -> set[str]:
    """The first component under ``selfright`` of every module that ``path`` imports."""
    parts: set[str] = set()
    for node in ast.walk(ast.parse(path.read_text())):
        if isinstance(node, ast.ImportFrom) and node.module and node.level == 0:
            names = node.module.split(".")
            if names[0] != "selfright":
                continue
            if len(names) > 1:
                parts.add(names[1])
            else:
                parts.update(alias.name for alias in node.names)
        elif isinstance(node, ast.Import):
            for alias in node.names:
                names = alias.name.split(".")
                if names[0] == "selfright" and len(names) > 1:
                    parts.add(names[1])
    return parts


MODULES = sorted(
    p
    for p in PACKAGE.rglob("*.py")
    if p.parent != PACKAGE or p.stem not in ("__init__", "__main__")
)


@pytest.mark.parametrize("path", MODULES, ids=lambda p: str(p.relative_to(PACKAGE)))
def test_no_module_imports_a_higher_layer(path: Path) -> None:
    own = path.relative_to(PACKAGE).parts[0].removesuffix(".py")
    level = _layer(own)
    higher = sorted(p for p in _imported_parts(path) if _layer(p) > level)
    assert not higher, f"{path.relative_to(PACKAGE)} (layer {own}) imports {higher}"


def test_every_subpackage_has_a_layer() -> None:
    for child in PACKAGE.iterdir():
        if child.name.startswith("_") or child.name == "py.typed":
            continue
        _layer(child.name.removesuffix(".py"))


def test_the_layer_check_catches_an_upward_import(tmp_path: Path) -> None:
    bad = tmp_path / "bad.py"
    bad.write_text("def f():\n    from selfright.report import figures\n")
    assert "report" in _imported_parts(bad)
    assert _layer("report") > _layer("sim")
