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

from selfright.atomic import write_atomic, written_folders
from selfright.errors import InputError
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
    """One number of the report's headline table, with the command that computes it.

    Attributes
    ----------
    quantity : str
        What the number is, in words.
    value : str
        The number formatted with its unit (degrees, cm, mm, mW: the report is an edge).
    command : str
        The ``selfright`` command line that gives the same number.
    """

    quantity: str
    value: str  # formatted, with its unit (degrees, cm, mm, mW: the report is an edge)
    command: str  # the `selfright` command line that gives the same number


@dataclass(frozen=True)
class ReportFigure:
    """One figure of the report: its PNG file in the report folder and its caption.

    ``draw`` makes the matplotlib figure from result objects when the report is written; it
    is None for an image that the step which made it has already written (the rendered frame
    strip of the simulation).

    Attributes
    ----------
    file_name : str
        The PNG's bare file name in the report folder.
    caption : str
        The caption (Markdown), also the image's alternative text.
    draw : callable returning Figure, optional
        Makes the figure; None for an image already written.
    """

    file_name: str
    caption: str
    draw: Callable[[], Figure] | None = None


@dataclass(frozen=True)
class Section:
    """A part of the report: its title, text (Markdown), figures and headline numbers.

    Attributes
    ----------
    title : str
        The section's heading.
    text : str
        Its body (Markdown).
    figures : tuple of ReportFigure
        Shown after the text, in order.
    headlines : tuple of Headline
        Its rows of the headline table at the top of the report.
    """

    title: str
    text: str = ""
    figures: tuple[ReportFigure, ...] = ()
    headlines: tuple[Headline, ...] = ()


def save_figures(section: Section, folder: Path) -> list[Path]:
    """Draw every figure of ``section`` that has a ``draw`` and save it into ``folder``.

    Each figure is drawn, written whole and closed before the next one is drawn.

    Parameters
    ----------
    section : Section
    folder : Path
        An existing folder, the report's (or its staging folder).

    Returns
    -------
    list of Path
        The PNG files written, in the order of ``section.figures``.
    """
    return [
        figures.save(fig.draw(), folder / fig.file_name)
        for fig in section.figures
        if fig.draw is not None
    ]


def markdown(sections: Sequence[Section], quick: bool) -> str:
    """The report as Markdown: the headline table of every section, then each section.

    Parameters
    ----------
    sections : sequence of Section
        In the report's order.
    quick : bool
        Whether the report comes from ``selfright reproduce --quick`` (reduced grids and
        trials); the report then says so at the top.
    """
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


def _table_rows(lines: Sequence[str]) -> list[list[str]]:
    """The cells of a Markdown table's lines, without its separator row and backticks."""
    rows = []
    for line in lines:
        cells = [c.strip().replace("`", "") for c in line.strip().strip("|").split("|")]
        if not all(set(c) <= set("-:") for c in cells):
            rows.append(cells)
    return rows


TEXT_COLUMN_WIDTH = 48
"""Characters of a column of :func:`text_summary`; a longer cell wraps onto more lines."""


def _plain_table(rows: Sequence[Sequence[str]], width: int = TEXT_COLUMN_WIDTH) -> list[str]:
    """Rows as lines of columns, each padded to one width and its cells wrapped at ``width``
    (a cell's further lines indented by two spaces)."""
    import textwrap

    wrapped = [
        [textwrap.wrap(c, width, subsequent_indent="  ") or [""] for c in row] for row in rows
    ]
    widths = [max(len(x) for row in wrapped for x in row[i]) for i in range(len(rows[0]))]
    lines = []
    for row in wrapped:
        for k in range(max(len(cell) for cell in row)):
            parts = [
                (c[k] if k < len(c) else "").ljust(w) for c, w in zip(row, widths, strict=True)
            ]
            lines.append("  ".join(parts).rstrip())
    return lines


def text_summary(markdown_text: str) -> str:
    """The report's headline table and its observation table as plain text, for a terminal.

    The numbers are those of ``markdown_text`` as they stand (nothing is recomputed): each
    table under the heading ``Headline numbers`` (its quantities and values; the command of
    each stays in the report) or ``Calibration of ...`` (the observation table) is laid out
    in aligned columns under its heading, without Markdown, a long cell wrapped within its
    column (:data:`TEXT_COLUMN_WIDTH`).

    Parameters
    ----------
    markdown_text : str
        The report as :func:`markdown` gives it (the text of ``report.md``).

    Returns
    -------
    str
        The tables, each under its heading, separated by blank lines; empty if there are none.
    """
    blocks: list[str] = []
    heading, table, taken = "", [], set()
    for line in [*markdown_text.splitlines(), ""]:
        if line.startswith("|"):
            table.append(line)
            continue
        wanted = heading == "Headline numbers" or heading.startswith("Calibration of ")
        if table and wanted and heading not in taken:
            taken.add(heading)
            rule = "-" * len(heading)
            rows = _table_rows(table)
            if heading == "Headline numbers":  # quantity and value; the commands stay in the file
                rows = [row[:2] for row in rows]
            blocks.append("\n".join([heading, rule, *_plain_table(rows)]))
        table = []
        if line.startswith("#"):
            heading = line.lstrip("#").strip()
    return "\n\n".join(blocks)


def html(markdown_text: str, folder: Path) -> str:
    """One HTML page of ``markdown_text``, each PNG it links (in ``folder``) inlined.

    Parameters
    ----------
    markdown_text : str
        The report as :func:`markdown` gives it.
    folder : Path
        The folder that holds the PNG files the text links by bare name.
    """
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

    Parameters
    ----------
    folder : Path
        An existing folder.
    sections : sequence of Section
        In the report's order.
    quick : bool
        As for :func:`markdown`.

    Returns
    -------
    (report_md, report_html) : tuple of Path
    """
    text = markdown(sections, quick)
    md_path = write_atomic(folder / REPORT_MD, text)
    return md_path, write_atomic(folder / REPORT_HTML, html(text, folder))


@contextmanager
def staged_folder(out: Path) -> Iterator[Path]:
    """Yield a new temporary folder beside ``out``; on success, move its contents into ``out``.

    Entries of ``out`` with the same names are replaced (folders as a whole); others are
    kept. On an error nothing in ``out`` changes, and missing folders above ``out`` that were
    made for it are removed again. The temporary folder is removed either way. An ``out``
    that is an existing file raises :class:`~selfright.errors.InputError` at once, before
    any work.

    Parameters
    ----------
    out : Path
        The report folder; it and the folders above it are made if missing.
    """
    if out.exists() and not out.is_dir():
        raise InputError(f"the report folder {str(out)!r} is an existing file, not a folder")
    with written_folders([out.parent]):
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
