"""Public functions with five or more parameters take them by keyword (docs/architecture.md).

A call such as ``trial_row(a, b, c, d, e, f, g, h)`` cannot be read without the signature, and
reordering its parameters would silently change results. Every public function or method with
five or more parameters (``self`` and ``cls`` not counted) therefore marks the later ones
keyword-only, with at most the first few natural positional ones before the ``*``.
"""

from __future__ import annotations

import ast
from pathlib import Path

import pytest

PACKAGE = Path(__file__).resolve().parents[1] / "selfright"

POSITIONAL_MAX = 4
"""Positional parameters a public function with five or more parameters may keep."""


def _public_functions(path: Path) -> list[tuple[str, ast.FunctionDef | ast.AsyncFunctionDef]]:
    tree = ast.parse(path.read_text())
    found: list[tuple[str, ast.FunctionDef | ast.AsyncFunctionDef]] = []

    def visit(body: list[ast.stmt], prefix: str) -> None:
        for node in body:
            if isinstance(node, (ast.FunctionDef, ast.AsyncFunctionDef)):
                if not node.name.startswith("_") or node.name == "__init__":
                    found.append((prefix + node.name, node))
            elif isinstance(node, ast.ClassDef) and not node.name.startswith("_"):
                visit(node.body, prefix + node.name + ".")

    visit(tree.body, "")
    return found


def _violations(path: Path) -> list[str]:
    bad = []
    for name, fn in _public_functions(path):
        if any(isinstance(d, ast.Name) and d.id in ("overload",) for d in fn.decorator_list):
            continue
        a = fn.args
        positional = [p.arg for p in (*a.posonlyargs, *a.args) if p.arg not in ("self", "cls")]
        total = len(positional) + len(a.kwonlyargs)
        if total >= 5 and len(positional) > POSITIONAL_MAX:
            bad.append(f"{name} ({len(positional)} positional of {total})")
    return bad


MODULES = sorted(PACKAGE.rglob("*.py"))


@pytest.mark.parametrize("path", MODULES, ids=lambda p: str(p.relative_to(PACKAGE)))
def test_public_functions_with_five_or_more_parameters_are_keyword_only(path: Path) -> None:
    bad = _violations(path)
    assert not bad, (
        f"{path.relative_to(PACKAGE)}: make these keyword-only after the first few: {bad}"
    )
