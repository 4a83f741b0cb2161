"""The documentation site as a reader gets it: it builds, it reads offline, its markup renders.

* The site builds in MkDocs' strict mode (a broken link, a missing page or a docstring warning
  fails), once, into a temporary folder; then every page of it is read:

  * no page loads anything from the network: no ``src`` of a script, image, frame or media
    element, no ``href`` of a ``<link>`` (style sheets, icons) and no CSS ``url()`` or
    ``@import`` is an ``http(s)://`` or protocol-relative address (links in the text, ``<a
    href>``, are fine: following one is the reader's choice);
  * no raw TeX survives: the math is MathML, written when the site is built
    (``docs/hooks/mathml.py``), so neither ``\\( \\)``, ``\\[ \\]``, ``$$`` nor an unconverted
    formula is left in a page's text (code is not looked into).

* Every list of the pages and of the README renders as a list: an item right after a paragraph's
  line, with no blank line between, would be read by Python-Markdown as more of the paragraph
  ("* With both fields left out ..." inline), so none may follow one (code fences are not looked
  into).
"""

from __future__ import annotations

import importlib.util
import os
import re
import subprocess
import sys
from html.parser import HTMLParser
from pathlib import Path
from typing import Any

import pytest

ROOT = Path(__file__).resolve().parents[1]
DOCS = ROOT / "docs"

_REMOTE = re.compile(r"^\s*(https?:)?//", re.I)
_CSS_URL = re.compile(r"""(?:url\(\s*['"]?|@import\s+['"])\s*((?:https?:)?//[^'")\s]+)""", re.I)
# Attributes that make the browser fetch something when the page is shown, by element.
_FETCHED = {
    "script": ("src",),
    "link": ("href",),
    "img": ("src", "srcset"),
    "source": ("src", "srcset"),
    "iframe": ("src",),
    "frame": ("src",),
    "embed": ("src",),
    "object": ("data",),
    "video": ("src", "poster"),
    "audio": ("src",),
    "track": ("src",),
    "input": ("src",),
    "image": ("href", "xlink:href"),
    "use": ("href", "xlink:href"),
}
_RAW_TEX = re.compile(r"\\\(|\\\)|\\\[|\\\]|\$\$|\\begin\{|\$(?=\S)[^$]*?\\[A-Za-z]+[^$]*?\$")
# A display formula that Markdown did not see as one (indented too little in a list item) is
# read as inline math between two stray dollars.
_STRAY_DOLLAR = re.compile(r"\$\s*<math\b|</math>\s*\$")
_NOT_TEXT = {"code", "pre", "script", "style", "textarea", "kbd", "samp"}

_ITEM = re.compile(r"^[ ]*([*+-]|\d+[.)])[ ]+\S")
_FENCE = re.compile(r"^[ ]*(```|~~~)")
# Lines a list may follow directly: those that Python-Markdown reads as blocks of their own.
_OWN_BLOCK = re.compile(r"^[ ]*(#|<|\||!!!|\?\?\?|[-=*_]{3,}[ ]*$|\$\$)")


class _PageScan(HTMLParser):
    """The network fetches and the raw TeX of one HTML page."""

    def __init__(self) -> None:
        super().__init__(convert_charrefs=True)
        self.fetches: list[str] = []
        self.tex: list[str] = []
        self._hidden: list[str] = []  # open elements whose text is not prose (code, scripts)
        self._style = False

    def handle_starttag(self, tag: str, attrs: list[tuple[str, str | None]]) -> None:
        for name, value in attrs:
            if value is None:
                continue
            if name in _FETCHED.get(tag, ()):
                urls = [u.strip().split(" ")[0] for u in value.split(",")]
                self.fetches += [f"<{tag} {name}={u}>" for u in urls if _REMOTE.match(u)]
            if name == "style":
                self.fetches += [f"<{tag} style: {u}>" for u in _CSS_URL.findall(value)]
        if tag in _NOT_TEXT:
            self._hidden.append(tag)
        self._style = tag == "style"

    def handle_endtag(self, tag: str) -> None:
        if tag in self._hidden:
            while self._hidden and self._hidden.pop() != tag:
                pass
        self._style = False

    def handle_data(self, data: str) -> None:
        if self._style:
            self.fetches += [f"<style>: {u}>" for u in _CSS_URL.findall(data)]
        elif not self._hidden:
            self.tex += [m.group(0) for m in _RAW_TEX.finditer(data)]


def page_problems(html: str) -> tuple[list[str], list[str]]:
    """What an HTML page fetches from the network, and the raw TeX left in its text."""
    scan = _PageScan()
    scan.feed(html)
    scan.close()
    return scan.fetches, scan.tex + [m.group(0) for m in _STRAY_DOLLAR.finditer(html)]


def css_fetches(css: str) -> list[str]:
    """The ``http(s)://`` addresses that a style sheet imports or loads with ``url()``."""
    return _CSS_URL.findall(css)


def unrendered_list_items(text: str) -> list[int]:
    """The lines (1-based) of Markdown list items that directly follow a paragraph's line."""
    found = []
    fenced = False
    autodoc = False
    block_start: str | None = None  # the first line of the current block, since a blank line
    previous = ""
    for number, line in enumerate(text.splitlines(), 1):
        if _FENCE.match(line):
            fenced = not fenced
            block_start = None
            continue
        if fenced:
            continue
        if not line.strip():
            block_start = None
            autodoc = False
            continue
        if line.startswith(":::") or autodoc:  # an API block: its options are YAML, not Markdown
            autodoc = True
            continue
        if (
            _ITEM.match(line)
            and block_start is not None
            and not _ITEM.match(block_start)
            and not _OWN_BLOCK.match(previous)
        ):
            found.append(number)
        if block_start is None or _OWN_BLOCK.match(previous):
            block_start = line
        previous = line
    return found


def _markdown_files() -> list[Path]:
    return [ROOT / "README.md", *sorted(DOCS.glob("*.md")), *sorted(DOCS.glob("*/*.md"))]


@pytest.mark.parametrize("path", _markdown_files(), ids=lambda p: p.relative_to(ROOT).as_posix())
def test_lists_follow_a_blank_line(path: Path) -> None:
    lines = unrendered_list_items(path.read_text())
    assert not lines, (
        f"{path.relative_to(ROOT)}: list items right after a paragraph's line (a blank line "
        f"must come first, or the item shows as text): lines {', '.join(map(str, lines))}"
    )


def test_unrendered_list_items() -> None:
    text = (
        "Intro line\n* not a list\n\n* a list\n* its second item\n  continued\n- third\n\n"
        "## Heading\n* fine after a heading\n\n```text\nbody\n* in a fence\n```\n"
        "Para\n1. numbered\n\n<!-- marker -->\n* after a comment\n\n| a | b |\n\n*emphasis* text\n"
        "    indented paragraph\n    * inside an item\n"
    )
    assert unrendered_list_items(text) == [2, 17, 26]


def test_page_problems() -> None:
    html = (
        '<html><head><script src="https://cdn.example/m.js"></script>'
        '<link rel="stylesheet" href="//fonts.example/css"><link href="assets/a.css">'
        "<style>@import url('https://x.example/y.css');</style></head><body>"
        '<p>See <a href="https://example.org">a site</a>; \\(x^2\\) and $$y$$.</p>'
        '<img src="img/a.png" srcset="img/a.png 1x, http://h.example/b.png 2x">'
        "<pre><code>echo $HOME \\(kept\\)</code></pre><p>costs $5 and $6, not TeX</p>"
        '<math display="block"><mi>x</mi></math><p>$\\alpha$</p>'
        "<p>$<math><mi>y</mi></math>$</p></body></html>"
    )
    fetches, tex = page_problems(html)
    assert fetches == [
        "<script src=https://cdn.example/m.js>",
        "<link href=//fonts.example/css>",
        "<style>: https://x.example/y.css>",
        "<img srcset=http://h.example/b.png>",
    ]
    assert tex == ["\\(", "\\)", "$$", "$$", "$\\alpha$", "$<math", "</math>$"]
    assert css_fetches("a{background:url(https://a.example/i.png)} b{src:url(fonts/f.woff)}") == [
        "https://a.example/i.png"
    ]


@pytest.fixture(scope="module")
def site(tmp_path_factory: pytest.TempPathFactory) -> Path:
    """The site, built once in strict mode."""
    out = tmp_path_factory.mktemp("site")
    path = str(Path(sys.executable).parent) + os.pathsep + os.environ.get("PATH", "")
    done = subprocess.run(
        [sys.executable, "-m", "mkdocs", "build", "--strict", "--site-dir", str(out)],
        cwd=ROOT,
        env={**os.environ, "PATH": path, "MPLBACKEND": "Agg", "NO_MKDOCS_2_WARNING": "1"},
        capture_output=True,
        text=True,
        timeout=600,
    )
    assert done.returncode == 0, f"mkdocs build --strict failed:\n{done.stderr[-6000:]}"
    return out


def test_site_builds_and_reads_offline(site: Path) -> None:
    assert (site / "index.html").is_file()
    assert (site / "img" / "conventions.png").is_file()
    problems = []
    pages = sorted(site.rglob("*.html"))
    for page in pages:
        fetches, tex = page_problems(page.read_text())
        name = page.relative_to(site).as_posix()
        problems += [f"{name}: loads {f}" for f in fetches]
        problems += [f"{name}: raw TeX {t!r}" for t in tex[:5]]
    for sheet in sorted(site.rglob("*.css")):
        name = sheet.relative_to(site).as_posix()
        problems += [f"{name}: loads {u}" for u in css_fetches(sheet.read_text())]
    assert not problems, "\n".join(problems)
    landscape = (site / "landscape" / "index.html").read_text()
    assert landscape.count("<math") >= 20, "docs/landscape.md's formulas are not MathML"
    api = (site / "api" / "geometry" / "index.html").read_text()
    assert '<math xmlns="http://www.w3.org/1998/Math/MathML" display="block">' in api


def _hook(name: str) -> Any:
    """A module of ``docs/hooks/``, imported from its file."""
    spec = importlib.util.spec_from_file_location(
        f"docs_hooks_{name}", DOCS / "hooks" / f"{name}.py"
    )
    assert spec is not None and spec.loader is not None
    module = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(module)
    return module


def test_math_becomes_mathml() -> None:
    mathml = _hook("mathml")
    page = (
        '<p>With <span class="arithmatex">\\(a &lt; b\\)</span>:</p>\n'
        '<div class="arithmatex">\\[p\' = \\cos t\\, n_0 \\pm k\\sin(\\theta)\\]</div>'
    )
    out = mathml.math_to_mathml(page)
    assert "arithmatex" not in out and "\\" not in out
    assert '<math xmlns="http://www.w3.org/1998/Math/MathML" display="inline">' in out
    assert '<math xmlns="http://www.w3.org/1998/Math/MathML" display="block">' in out
    assert "<mo>&lt;</mo>" in out or "<mo>&#x0003C;</mo>" in out
    assert "<mi>p</mi><mo>&#x02032;</mo>" in out  # a prime, not a superscript of one
    thin = '<mspace width="0.167em" />'
    assert f"<mi>cos</mi>{thin}<mi>t</mi>" in out  # cos t, not "cost"
    assert f"<mi>k</mi>{thin}<mi>sin</mi><mo" in out  # k sin(, with no space before "("
    assert "<mo>&#x000B1;</mo>" in out
    seed = mathml.to_mathml(
        "\\big\\lfloor \\operatorname{atan2}(y, x) \\big\\rfloor + \\mathbb{1}", display=False
    )
    assert "&#x0230A;" in seed and "<mtext>atan2</mtext><mo" in seed and "\U0001d7d9" in seed
    assert mathml.to_mathml("\\theta \\mathrel{+}= 1", display=False).count("<mo>") == 1
    with pytest.raises(ValueError, match="unknown TeX command \\\\nosuch"):
        mathml.to_mathml("\\nosuch x", display=True)


def test_docstring_lists_become_markdown_lists() -> None:
    import markdown

    rest = _hook("griffe_rest")
    docstring = (
        "Conventions:\n"
        "* Shell: the dorsal half of an ellipsoid,\n"
        "  truncated by the plane x = 0:\n\n"
        "  $$\n  r = (x_c + a\\cos\\psi, 0)\n  $$\n\n"
        "  with psi from the cut.\n"
        "* Wing joint: the wing opens by theta, with a literal block::\n\n"
        "      - not an item\n\n"
        "  and more.\n"
    )
    text = rest._lists(docstring)
    assert text.startswith("Conventions:\n\n* Shell")
    assert "\n    $$\n    r = (x_c" in text and "\n    with psi" in text
    assert "\n\n* Wing joint" in text and "\n        - not an item\n" in text
    out = markdown.markdown(text, extensions=["pymdownx.arithmatex"])
    assert out.count("<li>") == 2 and "* Wing" not in out
    first = out.split("<li>")[1]
    assert "arithmatex" in first and "with psi" in first
