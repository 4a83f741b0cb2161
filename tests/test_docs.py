"""The documentation cannot rot: the site builds, its code runs, and the API reference is whole.

* The site builds in MkDocs' strict mode, reads offline and renders its lists and math:
  ``tests/test_docs_site.py``.
* Every ```` ```python ```` block of the README and of ``docs/**/*.md`` runs, and every
  ```` ```bash ```` block of the pages in :data:`BASH_PAGES`, each page's blocks in order in one
  temporary folder, with this environment's ``selfright`` first on ``PATH``. Markers on the line
  before a block (docs/architecture.md): ``<!-- docs-test: skip (reason) -->`` leaves it out,
  ``<!-- docs-test: gl -->`` needs an OpenGL backend (skipped without one, except in CI), and
  ``<!-- docs-test: output -->`` before a ```` ```text ```` block makes it the expected output of
  the block before: each of its lines must appear in that output (``...`` alone skips lines, a
  line ending in ``...`` matches the start of a line).
* Every module of the package is on a page of the API reference (``docs/api/*.md``).
"""

from __future__ import annotations

import os
import pkgutil
import re
import shutil
import subprocess
import sys
from dataclasses import dataclass
from pathlib import Path

import pytest

import selfright

ROOT = Path(__file__).resolve().parents[1]
DOCS = ROOT / "docs"
BASH_PAGES = (
    "index.md",
    "getting-started.md",
    "conventions.md",
    "morphology.md",
    "presets.md",
    "heading.md",
    "simulation.md",
    "protocols.md",
    "reproducing.md",
    "tutorials/designer.md",
    "tutorials/biomechanist.md",
    "tutorials/dask.md",
    "tutorials/cad-robot.md",
)
"""Pages whose bash blocks run (every page's python blocks run)."""
BLOCK_TIMEOUT = 300.0  # s

_FENCE = re.compile(
    r"^(?P<indent>[ ]*)```(?P<lang>[\w-]*)[^\n]*\n(?P<body>.*?)^(?P=indent)```[ ]*$", re.M | re.S
)
_MARK = re.compile(r"^<!-- docs-test: (?P<mark>skip|gl|output)\b[^>]*-->$")


@dataclass(frozen=True)
class Block:
    """A fenced code block of a page: its language, text, marker and line number."""

    lang: str
    body: str
    mark: str | None
    line: int


def code_blocks(text: str) -> list[Block]:
    """The fenced blocks of a Markdown text, with the marker on the line before each."""
    out = []
    for match in _FENCE.finditer(text):
        before = text[: match.start()].rstrip("\n").rsplit("\n", 1)[-1].strip()
        mark = _MARK.match(before)
        body = "\n".join(
            line.removeprefix(match.group("indent"))
            for line in match.group("body").rstrip("\n").split("\n")
        )
        line = text.count("\n", 0, match.start()) + 1
        out.append(Block(match.group("lang"), body, mark.group("mark") if mark else None, line))
    return out


def missing_lines(expected: str, output: str) -> list[str]:
    """The lines of ``expected`` (a shown output) that ``output`` lacks (module docstring)."""
    actual = [line.rstrip() for line in output.splitlines()]
    missing = []
    for line in (line.rstrip() for line in expected.splitlines()):
        if line == "...":
            continue
        if line.endswith("..."):
            if not any(a.startswith(line[:-3]) for a in actual):
                missing.append(line)
        elif line not in actual:
            missing.append(line)
    return missing


def _name(path: Path) -> str:
    return path.relative_to(ROOT).as_posix()


def _page(path: Path) -> str:
    """The page's path in the site (``tutorials/dask.md``); the README is ``README.md``."""
    return path.relative_to(DOCS).as_posix() if path.is_relative_to(DOCS) else path.name


def _pages() -> list[Path]:
    """The README and the pages with a block to run."""
    pages = [ROOT / "README.md", *sorted(DOCS.rglob("*.md"))]
    return [p for p in pages if any(_runs(_page(p), b) for b in code_blocks(p.read_text()))]


def _gl_reason() -> str | None:
    """Why rendering cannot work here (None if it can); asked in a child process, since the
    probe binds MuJoCo's GL context for the process that asks."""
    code = "from selfright.sim import render; r = render.check_gl(); print(r or '')"
    done = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True)
    return done.stdout.strip() or None


def _environment() -> dict[str, str]:
    env = dict(os.environ)
    env["PATH"] = str(Path(sys.executable).parent) + os.pathsep + env.get("PATH", "")
    env["MPLBACKEND"] = "Agg"
    env.pop("COLUMNS", None)
    return env


def _run(block: Block, cwd: Path, env: dict[str, str]) -> subprocess.CompletedProcess[str]:
    if block.lang == "python":  # from a file, which worker processes can import as __main__
        script = cwd.parent / f"{cwd.name}-block-{block.line}.py"
        script.write_text(block.body + "\n")
        command = [sys.executable, str(script)]
    else:
        command = ["bash", "-e", "-o", "pipefail", "-s"]
    return subprocess.run(
        command,
        input=None if block.lang == "python" else block.body + "\n",
        cwd=cwd,
        env=env,
        capture_output=True,
        text=True,
        timeout=BLOCK_TIMEOUT,
    )


def _runs(page: str, block: Block) -> bool:
    if block.mark == "skip":
        return False
    return block.lang == "python" or (block.lang == "bash" and page in BASH_PAGES)


@pytest.mark.parametrize("path", _pages(), ids=_name)
def test_code_blocks_run(path: Path, tmp_path: Path) -> None:
    page = _page(path)
    blocks = code_blocks(path.read_text())
    env = _environment()
    gl_reason: str | None = None
    last: subprocess.CompletedProcess[str] | None = None
    skipped = []
    for block in blocks:
        where = f"{_name(path)}:{block.line}"
        if block.mark == "output":
            if last is None:
                continue  # the block it belongs to did not run
            missing = missing_lines(block.body, last.stdout + last.stderr)
            assert not missing, (
                f"{where}: the shown output has lines that the command did not print:\n"
                + "\n".join(missing)
                + f"\n--- it printed:\n{last.stdout}{last.stderr}"
            )
            continue
        last = None
        if not _runs(page, block):
            continue
        if block.mark == "gl":
            gl_reason = gl_reason or _gl_reason()
            if gl_reason is not None:
                if os.environ.get("CI", "").strip().lower() in ("true", "1", "yes"):
                    pytest.fail(f"{where}: in CI, where rendering must work: {gl_reason}")
                skipped.append(where)
                continue
        if not (tmp_path / "examples").exists():  # pages run from a clone's root read examples/
            shutil.copytree(ROOT / "examples", tmp_path / "examples")
        done = _run(block, tmp_path, env)
        assert done.returncode == 0, (
            f"{where}: the {block.lang} block failed (exit code {done.returncode}):\n"
            f"{block.body}\n--- stdout:\n{done.stdout}\n--- stderr:\n{done.stderr}"
        )
        last = done
    if skipped:
        pytest.skip(f"no OpenGL backend ({gl_reason}); not run: {', '.join(skipped)}")


def test_code_block_extraction() -> None:
    text = (
        "Intro\n\n<!-- docs-test: skip (long) -->\n```bash\nselfright reproduce\n```\n\n"
        "* item\n\n  ```python\n  print(1)\n  ```\n\n<!-- docs-test: output -->\n"
        "```text\n1\n...\n```\n"
    )
    blocks = code_blocks(text)
    assert [(b.lang, b.body, b.mark, b.line) for b in blocks] == [
        ("bash", "selfright reproduce", "skip", 4),
        ("python", "print(1)", None, 10),
        ("text", "1\n...", "output", 15),
    ]


def test_missing_lines() -> None:
    output = "outcome  success\np_right  1\nwrote trial.mp4 (3 MB)\n"
    assert missing_lines("outcome  success\n...\nwrote trial.mp4 ...", output) == []
    assert missing_lines("outcome  failure\np_right  1", output) == ["outcome  failure"]
    assert missing_lines("wrote figs...", output) == ["wrote figs..."]


def test_getting_started_gives_the_readmes_two_commands() -> None:
    readme = code_blocks((ROOT / "README.md").read_text())
    page = {b.body for b in code_blocks((DOCS / "getting-started.md").read_text())}
    two = [b.body for b in readme if b.lang == "bash" and b.body.startswith("python3 -m venv")]
    assert len(two) == 2 and all(command in page for command in two), two


def test_every_module_is_in_the_api_reference() -> None:
    on_pages = set()
    for page in (DOCS / "api").glob("*.md"):
        on_pages.update(re.findall(r"^::: ([\w.]+)", page.read_text(), re.M))
    modules = {"selfright"} | {
        m.name
        for m in pkgutil.walk_packages(selfright.__path__, "selfright.")
        if not m.name.startswith("selfright.cli.") and m.name != "selfright.__main__"
    }
    cli_shared = {"selfright.cli.app", "selfright.cli.options", "selfright.cli.output"}
    missing = sorted((modules | cli_shared) - on_pages)
    assert not missing, f"modules on no page of docs/api/: {', '.join(missing)}"
