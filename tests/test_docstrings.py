"""The docstrings document what they must, and cite only what the repository holds.

* Every public function, method and class of the package documents each of its parameters in a
  numpydoc ``Parameters`` section (``Other Parameters`` too; a class may document its
  constructor's parameters, such as a dataclass's fields, under ``Attributes``), as
  python-control's docstring test does. ``self``, ``cls``, ``*args`` and ``**kwargs`` need no
  entry. The CLI's command functions are left out: their options are documented by their help
  texts, which the CLI reference shows.
* A Sphinx role that names a ``selfright`` object (``:func:`selfright.x.y```) names one that
  exists.
* Nothing cites "SPEC": the package, the README and the documentation cite the pages of
  ``docs/`` or the study's sections, equations and figures.

Every offender is listed in one assertion message.
"""

from __future__ import annotations

import importlib
import inspect
import pkgutil
import re
from collections.abc import Iterator
from pathlib import Path
from types import ModuleType

import selfright

ROOT = Path(__file__).resolve().parents[1]
# The CLI's command modules: their functions' parameters are CLI options with help texts.
CLI_COMMANDS = re.compile(r"^selfright\.cli\.(?!options$|output$)")
SECTION = re.compile(r"^(?P<indent>[ ]*)(?P<title>[A-Z][A-Za-z ]+)\n(?P=indent)-{3,}[ ]*$", re.M)
DOCUMENTING = ("Parameters", "Other Parameters")
CLASS_DOCUMENTING = (*DOCUMENTING, "Attributes")
ROLE = re.compile(r":(?:func|class|mod|data|meth|attr|exc|obj):`~?(selfright\.[\w.]+)`")


def modules() -> Iterator[ModuleType]:
    yield selfright
    for info in pkgutil.walk_packages(selfright.__path__, "selfright."):
        if info.name == "selfright.__main__" or CLI_COMMANDS.match(info.name):
            continue
        yield importlib.import_module(info.name)


def documented_names(doc: str, sections: tuple[str, ...]) -> set[str]:
    """The names that the numpydoc ``sections`` of ``doc`` document (``a, b : type`` too)."""
    doc = inspect.cleandoc(doc)
    heads = list(SECTION.finditer(doc))
    names: set[str] = set()
    for i, head in enumerate(heads):
        if head.group("title").strip() not in sections:
            continue
        end = heads[i + 1].start() if i + 1 < len(heads) else len(doc)
        indent = len(head.group("indent"))
        for line in doc[head.end() : end].splitlines():
            if not line.strip() or len(line) - len(line.lstrip()) != indent:
                continue
            entry = line.strip().split(" : ", 1)[0].rstrip(":")
            for name in entry.split(","):
                names.add(name.strip().lstrip("*"))
    return names


def required_names(func: object) -> list[str]:
    """The parameters of ``func`` that need an entry."""
    try:
        sig = inspect.signature(func)  # type: ignore[arg-type]
    except (TypeError, ValueError):
        return []
    skip = (inspect.Parameter.VAR_POSITIONAL, inspect.Parameter.VAR_KEYWORD)
    return [
        name
        for name, p in sig.parameters.items()
        if name not in ("self", "cls") and p.kind not in skip
    ]


def offence(where: str, func: object, doc: str | None, sections: tuple[str, ...]) -> str | None:
    """Why ``func``'s docstring ``doc`` fails the first rule, or None."""
    needed = required_names(func)
    if not needed:
        return None
    if not doc:
        return f"{where}: no docstring (parameters {', '.join(needed)})"
    missing = [n for n in needed if n not in documented_names(doc, sections)]
    if missing:
        return f"{where}: parameters not documented: {', '.join(missing)}"
    return None


def public_members(module: ModuleType) -> Iterator[tuple[str, object]]:
    """The public functions and classes defined in ``module``."""
    for name, obj in vars(module).items():
        if name.startswith("_") or not (inspect.isfunction(obj) or inspect.isclass(obj)):
            continue
        if getattr(obj, "__module__", None) == module.__name__:
            yield name, obj


def class_offences(path: str, cls: type) -> Iterator[str]:
    init = cls.__dict__.get("__init__")
    if init is not None or "__dataclass_fields__" in cls.__dict__:
        found = offence(path, init or cls, cls.__doc__, CLASS_DOCUMENTING)
        if found is not None:
            yield found
    for name, attr in vars(cls).items():
        if name.startswith("_"):
            continue
        func = attr.__func__ if isinstance(attr, (classmethod, staticmethod)) else attr
        if inspect.isfunction(func):
            found = offence(f"{path}.{name}", func, func.__doc__, DOCUMENTING)
            if found is not None:
                yield found


def test_every_parameter_is_documented() -> None:
    offenders = []
    for module in modules():
        for name, obj in public_members(module):
            path = f"{module.__name__}.{name}"
            if inspect.isclass(obj):
                offenders += class_offences(path, obj)
            else:
                found = offence(path, obj, obj.__doc__, DOCUMENTING)  # type: ignore[attr-defined]
                offenders += [] if found is None else [found]
    assert not offenders, f"{len(offenders)} offenders:\n" + "\n".join(offenders)


def _exists(dotted: str) -> bool:
    parts = dotted.split(".")
    for i in range(len(parts), 0, -1):
        try:
            obj: object = importlib.import_module(".".join(parts[:i]))
        except ImportError:
            continue
        for attr in parts[i:]:
            if not hasattr(obj, attr):
                annotations = getattr(obj, "__annotations__", {})
                fields = getattr(obj, "__dataclass_fields__", {})
                return attr in annotations or attr in fields
            obj = getattr(obj, attr)
        return True
    return False


def test_cross_references_name_objects_that_exist() -> None:
    broken = []
    for path in sorted((ROOT / "selfright").rglob("*.py")):
        for number, line in enumerate(path.read_text().splitlines(), 1):
            for target in ROLE.findall(line):
                if not _exists(target.rstrip(".")):
                    broken.append(f"{path.relative_to(ROOT)}:{number}: {target}")
    assert not broken, f"{len(broken)} roles name no object:\n" + "\n".join(broken)


def test_no_spec_citations() -> None:
    files = [
        ROOT / "README.md",
        *(ROOT / "docs").rglob("*.md"),
        *(ROOT / "selfright").rglob("*.py"),
    ]
    found = []
    for path in sorted(files):
        for number, line in enumerate(path.read_text().splitlines(), 1):
            if re.search(r"\bSPEC\b", line):
                found.append(f"{path.relative_to(ROOT)}:{number}: {line.strip()}")
    assert not found, f"{len(found)} lines cite SPEC:\n" + "\n".join(found)


def test_cited_pages_exist() -> None:
    cited = re.compile(r"\bdocs/([\w/-]+\.md)")
    missing = []
    for path in sorted((ROOT / "selfright").rglob("*.py")):
        for number, line in enumerate(path.read_text().splitlines(), 1):
            for page in cited.findall(line):
                if not (ROOT / "docs" / page).is_file():
                    missing.append(f"{path.relative_to(ROOT)}:{number}: docs/{page}")
    assert not missing, f"{len(missing)} citations of missing pages:\n" + "\n".join(missing)
