"""The report document: sections, the headline table, figures, ``report.md`` and ``report.html``.

A report is a sequence of :class:`Section` values, each with its text, its figures and its
headline numbers (every number with the command that computes it). :func:`markdown` lays the
sections out under one headline table; :func:`html` turns that Markdown into one self-contained
page with every figure inlined. :func:`staged_folder` builds the whole report folder beside its
target and moves it into place at the end, so an interrupted run leaves no half-written report.
"""

from __future__ import annotations

import base64
import re
import shutil
import tempfile
from collections.abc import Callable, Iterator, Sequence
from contextlib import contextmanager
from dataclasses import dataclass
from pathlib import Path

from matplotlib.figure import Figure

from selfright.atomic import write_atomic
from selfright.report import figures

REPORT_MD = "report.md"
REPORT_HTML = "report.html"

_HTML_STYLE = (
    "body{font-family:sans-serif;max-width:60em;margin:auto}"
    "table{border-collapse:collapse}td,th{border:1px solid #999;padding:2px 6px}"
    "img{max-width:100%}"
)


@dataclass(frozen=True)
class Headline:
    """One number of the report's headline table, with the command that computes it."""

    quantity: str
    value: str  # formatted, with its unit (degrees, cm, mm, mW: the report is an edge)
    command: str  # the `selfright` command line that gives the same number


@dataclass(frozen=True)
class ReportFigure:
    """One figure of the report: its PNG file in the report folder and its caption.

    ``draw`` makes the matplotlib figure from result objects when the report is written; it
    is None for an image that the step which made it has already written (the rendered frame
    strip of the simulation).
    """

    file_name: str
    caption: str
    draw: Callable[[], Figure] | None = None


@dataclass(frozen=True)
class Section:
    """A part of the report: its title, text (Markdown), figures and headline numbers."""

    title: str
    text: str = ""
    figures: tuple[ReportFigure, ...] = ()
    headlines: tuple[Headline, ...] = ()


def save_figures(section: Section, folder: Path) -> list[Path]:
    """Draw every figure of ``section`` that has a ``draw`` and save it into ``folder``.

    Each figure is drawn, written whole and closed before the next one is drawn.
    """
    return [
        figures.save(fig.draw(), folder / fig.file_name)
        for fig in section.figures
        if fig.draw is not None
    ]


def markdown(sections: Sequence[Section], quick: bool) -> str:
    """The report as Markdown: the headline table of every section, then each section."""
    lines = ["# selfright report", ""]
    if quick:
        lines += ["*Quick run (`selfright reproduce --quick`): reduced grids and trials.*", ""]
    lines += ["## Headline numbers", "", "| quantity | value | command |", "|---|---|---|"]
    for s in sections:
        for h in s.headlines:
            lines.append(f"| {h.quantity} | {h.value} | `{h.command}` |")
    lines.append("")
    for s in sections:
        lines += [f"## {s.title}", ""]
        if s.text:
            lines += [s.text.strip(), ""]
        for fig in s.figures:
            lines += [f"![{fig.caption}]({fig.file_name})", "", f"*{fig.caption}*", ""]
    return "\n".join(lines)


def html(markdown_text: str, folder: Path) -> str:
    """One HTML page of ``markdown_text``, each PNG it links (in ``folder``) inlined."""
    import markdown as markdown_lib

    body = markdown_lib.markdown(markdown_text, extensions=["tables"])

    def inline(match: re.Match[str]) -> str:
        data = base64.b64encode((folder / match.group(1)).read_bytes()).decode()
        return f'src="data:image/png;base64,{data}"'

    body = re.sub(r'src="([^"]+\.png)"', inline, body)
    return (
        f"<!DOCTYPE html><html><head><meta charset='utf-8'><title>selfright report</title>"
        f"<style>{_HTML_STYLE}</style></head><body>{body}</body></html>\n"
    )


def write_report(folder: Path, sections: Sequence[Section], quick: bool) -> tuple[Path, Path]:
    """Write ``report.md`` and ``report.html`` of ``sections`` into ``folder``.

    The figures must be in ``folder`` already (:func:`save_figures`): the HTML inlines them.
    """
    text = markdown(sections, quick)
    md_path = write_atomic(folder / REPORT_MD, text)
    return md_path, write_atomic(folder / REPORT_HTML, html(text, folder))


@contextmanager
def staged_folder(out: Path) -> Iterator[Path]:
    """Yield a new temporary folder beside ``out``; on success, move its contents into ``out``.

    Entries of ``out`` with the same names are replaced (folders as a whole); others are
    kept. On an error nothing in ``out`` changes. The temporary folder is removed either way.
    """
    out.parent.mkdir(parents=True, exist_ok=True)
    work = Path(tempfile.mkdtemp(prefix=".selfright-report-", dir=out.parent))
    try:
        yield work
        out.mkdir(exist_ok=True)
        for item in work.iterdir():
            target = out / item.name
            if target.is_dir():
                shutil.rmtree(target)
            item.replace(target)
    finally:
        shutil.rmtree(work, ignore_errors=True)
