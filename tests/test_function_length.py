"""No function in the package is longer than a screen, unless a comment says why.

A function of more than :data:`LIMIT` lines (its docstring included) must carry a comment
``# long: <reason>`` on its ``def`` line or on the line just above it.
"""

from __future__ import annotations

import ast
from pathlib import Path

PACKAGE = Path(__file__).resolve().parents[1] / "selfright"
LIMIT = 80


def long_functions(path: Path) -> list[str]:
    """Functions of ``path`` over :data:`LIMIT` lines without a ``# long:`` comment."""
    lines = path.read_text().splitlines()
    found = []
    for node in ast.walk(ast.parse("\n".join(lines))):
        if not isinstance(node, (ast.FunctionDef, ast.AsyncFunctionDef)):
            continue
        start = min([node.lineno, *(d.lineno for d in node.decorator_list)])
        length = (node.end_lineno or node.lineno) - start + 1
        around = lines[max(start - 2, 0) : node.lineno]
        if length > LIMIT and not any("# long:" in line for line in around):
            found.append(f"{path.relative_to(PACKAGE)}:{node.lineno} {node.name} ({length} lines)")
    return found


def test_no_function_is_over_a_screen() -> None:
    found = [f for p in sorted(PACKAGE.rglob("*.py")) for f in long_functions(p)]
    assert not found, "functions over 80 lines:\n" + "\n".join(found)


def test_the_length_check_finds_a_long_function(tmp_path: Path) -> None:
    body = "\n".join(f"    x{i} = {i}" for i in range(LIMIT))
    (tmp_path / "selfright").mkdir()
    bad = tmp_path / "selfright" / "bad.py"
    bad.write_text(f"def f():\n{body}\n\n\n# long: a table\ndef g():\n{body}\n")
    global PACKAGE
    saved, PACKAGE = PACKAGE, tmp_path / "selfright"
    try:
        found = long_functions(bad)
    finally:
        PACKAGE = saved
    assert [f.split()[1] for f in found] == ["f"]
