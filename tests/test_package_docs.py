"""Every package docstring is a map of its modules (docs/architecture.md).

A reader who opens ``selfright/<package>/__init__.py`` (or the API reference built from it)
finds every module of the package named there, by its dotted name (``selfright.sim.model``); a module added without a line in that map
fails this test.
"""

from __future__ import annotations

import ast
import re
from pathlib import Path

import pytest

PACKAGE = Path(__file__).resolve().parents[1] / "selfright"

PACKAGES = sorted([PACKAGE, *(p.parent for p in PACKAGE.glob("*/__init__.py"))])


def _modules(package: Path) -> list[str]:
    names = [p.stem for p in package.glob("*.py") if p.stem not in ("__init__", "__main__")]
    return sorted(names)


@pytest.mark.parametrize(
    "package", PACKAGES, ids=lambda p: p.relative_to(PACKAGE.parent).as_posix()
)
def test_the_package_docstring_names_every_module(package: Path) -> None:
    doc = ast.get_docstring(ast.parse((package / "__init__.py").read_text())) or ""
    dotted = ".".join(package.relative_to(PACKAGE.parent).parts)
    missing = [m for m in _modules(package) if not re.search(rf"\b{re.escape(dotted)}\.{m}\b", doc)]
    assert not missing, f"{package.name}/__init__.py: the docstring does not name {missing}"
