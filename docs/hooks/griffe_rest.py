"""Griffe extension: the package's numpydoc docstrings, in reST, read as the site's Markdown.

numpydoc docstrings are reStructuredText; mkdocstrings renders docstrings as Markdown. This
extension rewrites, when the API pages are built and without touching the package:

* the Sphinx roles ``:func:`name```, ``:class:``, ``:mod:``, ``:data:``, ``:meth:``,
  ``:attr:`` and ``:exc:`` into links to the API reference where the name resolves to a
  public object of the package (relative to the docstring's own scope, as Sphinx resolves
  them), and into code otherwise; a leading ``~`` shows the last component only;
* ``:math:`x``` into inline math, and ``.. math::`` blocks into display math;
* a paragraph ending in ``::`` (a reST literal block follows) into one ending in ``:``;
* bullet and enumerated lists into Markdown's: what belongs to an item is indented by 4
  spaces (reST indents it to the item's text, Markdown needs 4 for a second paragraph, a
  display formula or a literal block in the item), and a blank line goes before an item that
  follows a paragraph's line (Markdown would read the item as more of the paragraph);
* a citation of a page, ``docs/conventions.md`` or ``docs/trials.md#outcome``, into a link to
  that page of the site (a page that does not exist stays text; ``tests/test_docstrings.py``
  finds it).

Nothing else is changed: a docstring that is wrong stays wrong, and the build's warnings show it.
"""

from __future__ import annotations

import re
import textwrap
from pathlib import Path
from typing import Any

import griffe

_ROLE = re.compile(r":(func|class|mod|data|meth|attr|exc|obj):`(~?)([^`]+)`")
_MATH_ROLE = re.compile(r":math:`([^`]+)`")
_MATH_BLOCK = re.compile(
    r"^(?P<indent>[ \t]*)\.\. math::[ \t]*(?P<first>.*)\n(?P<body>(?:(?P=indent)[ \t]+.*\n|[ \t]*\n)*)",
    re.M,
)
_LITERAL = re.compile(r"(\S)::$", re.M)
_ITEM = re.compile(r"^(?P<indent>[ ]*)(?P<marker>[*+-]|\d+[.)])(?P<space>[ ]+)(?=\S)")
_UNDERLINE = re.compile(r"^[ ]*(-+|=+)[ ]*$")
_DOCS = Path(__file__).resolve().parents[1]
_API_PAGES = _DOCS / "api"
_DOC_PAGE = re.compile(r"(?<![\w/`\[])docs/(?P<page>[\w/-]+\.md)(?:#(?P<anchor>[\w-]+))?")


def _paged_modules() -> set[str]:
    """The modules that the API reference renders (its ``::: module`` lines)."""
    found = set()
    for page in _API_PAGES.glob("*.md"):
        found.update(re.findall(r"^::: ([\w.]+)", page.read_text(), re.M))
    return found


_PAGED = _paged_modules()


def _lookup(scope: Any, dotted: str) -> Any | None:
    """The object that ``dotted`` names from ``scope``, or None."""
    first, *rest = dotted.split(".")
    obj = None
    node = scope
    while node is not None:  # the innermost scope that knows the first name
        if first in getattr(node, "members", {}):
            obj = node.members[first]
            break
        node = node.parent
    if obj is None:
        return None
    for name in rest:
        try:
            obj = obj.members[name]
        except (KeyError, AttributeError, griffe.AliasResolutionError):
            return None
    return obj


def _target(scope: Any, name: str) -> str | None:
    """The full path of a public object of the package that ``name`` names, or None."""
    candidates = [_lookup(scope, name)]
    if name.startswith("selfright"):
        package = scope
        while package.parent is not None:
            package = package.parent
        candidates.append(
            _lookup(package, name.removeprefix("selfright.")) if "." in name else package
        )
    for obj in candidates:
        if obj is None:
            continue
        try:
            path = obj.final_target.path if obj.is_alias else obj.path
        except (griffe.AliasResolutionError, griffe.CyclicAliasError):
            continue
        if _rendered(obj.final_target if obj.is_alias else obj):
            return path
    return None


def _rendered(obj: Any) -> bool:
    """Whether the API reference shows ``obj`` with an anchor of its own: its module is on a
    page, and it and the classes around it are public and documented."""
    node = obj
    while not node.is_module:
        if node.name.startswith("_") or not node.docstring:
            return False
        node = node.parent
    return node.path in _PAGED


def _lists(text: str) -> str:
    """reST lists as Markdown lists (module docstring); display math is not looked into."""
    out: list[str] = []
    items: list[tuple[int, int]] = []  # per open item: its text's column in reST, the shift
    block_start: str | None = None  # the first line of the current block (since a blank line)
    in_math = False
    literal: int | None = None  # in a reST literal block: the indent of the paragraph before it
    for line in text.split("\n"):
        if not line.strip():
            out.append(line)
            block_start = None
            continue
        indent = len(line) - len(line.lstrip(" "))
        while items and indent < items[-1][0]:
            items.pop()
        shift = items[-1][1] if items else 0
        if literal is not None and indent <= literal:
            literal = None
        item = None if in_math or literal is not None else _ITEM.match(line)
        if line.strip() == "$$":
            in_math = not in_math
        if literal is None and not in_math and line.endswith("::"):
            literal = indent if item is None else item.end("space")
        if item is not None:
            column = item.end("space")
            items.append((column, max(shift, indent + shift + 4 - column)))
            if block_start is not None and not (
                _ITEM.match(block_start) or _UNDERLINE.match(out[-1])
            ):
                out.append("")
        block_start = line if block_start is None else block_start
        out.append(" " * shift + line)
    return "\n".join(out)


def _rewrite(text: str, scope: Any) -> str:
    def role(match: re.Match[str]) -> str:
        tilde, name = match.group(2), match.group(3).strip()
        shown = name.rsplit(".", 1)[-1] if tilde else name
        if match.group(1) in ("func", "meth"):
            shown += "()"
        path = _target(scope, name.lstrip("."))
        return f"[`{shown}`][{path}]" if path else f"`{shown}`"

    def block(match: re.Match[str]) -> str:
        indent = match.group("indent")
        body = textwrap.dedent(match.group("first") + "\n" + textwrap.dedent(match.group("body")))
        lines = [line for line in body.strip("\n").splitlines()]
        math = "\n".join(f"{indent}{line}" for line in lines)
        return f"{indent}$$\n{math}\n{indent}$$\n\n"

    def page(match: re.Match[str]) -> str:
        if not (_DOCS / match.group("page")).is_file():
            return match.group(0)
        anchor = match.group("anchor") or ""
        return f"[{match.group(0)}](/{match.group('page')}{'#' + anchor if anchor else ''})"

    text = _DOC_PAGE.sub(page, text)
    text = _lists(_MATH_BLOCK.sub(block, text))
    text = _MATH_ROLE.sub(lambda m: f"${m.group(1)}$", text)
    text = _ROLE.sub(role, text)
    return _LITERAL.sub(r"\1:", text)


class ReSTDocstrings(griffe.Extension):
    """Rewrites every docstring of the package once it is loaded (module docstring)."""

    def on_package(self, *, pkg: griffe.Module, **kwargs: Any) -> None:
        self._visit(pkg)

    def _visit(self, obj: Any) -> None:
        if obj.is_alias:
            return
        if obj.docstring is not None:
            scope = obj if obj.is_module or obj.is_class else obj.parent
            obj.docstring.value = _rewrite(obj.docstring.value, scope)
        for member in obj.members.values():
            self._visit(member)
