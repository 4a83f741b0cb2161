"""What ``selfright reproduce`` prints (docs/reproducing.md): the report's headline numbers and
its observation table as plain text, the numbers of report.md; ``--json`` prints the document
alone. The report itself is stubbed here (the full run is the slow test of test_report.py)."""

from __future__ import annotations

import json
from pathlib import Path

import pytest
from typer.testing import CliRunner

from selfright.cli.app import app
from selfright.report import document
from selfright.report.document import Headline, Section

runner = CliRunner()

_CALIBRATION = "\n".join(
    [
        "Intro.",
        "",
        "### Calibration of robot-83g",
        "",
        "Text.",
        "",
        "| observation | model | met | margin | detail |",
        "|---|---|---|---|---|",
        "| theta_req < 60 deg | 52.3 deg | met | +7.7 deg | `a` |",
        "| P_right(60, 125) > 0.8 | 0.667 | not met | -0.133 | 3 trials |",
        "",
        "Observation misfit J_obs = 0.25.",
    ]
)
SECTIONS = [
    Section(
        "Planar statics",
        "No table here.\n\n| a | b |\n|---|---|\n| 1 | 2 |",
        headlines=(Headline("theta_req, robot-83g", "52.3 deg", "selfright statics --json"),),
    ),
    Section(
        "Experiments",
        _CALIBRATION,
        headlines=(Headline("P_right at 60 deg", "0.667", "selfright sweep symmetric"),),
    ),
]


def test_text_summary_has_both_tables_in_plain_columns():
    text = document.text_summary(document.markdown(SECTIONS, quick=True))
    lines = text.splitlines()
    assert lines[:5] == [
        "Headline numbers",
        "----------------",
        "quantity              value",
        "theta_req, robot-83g  52.3 deg",
        "P_right at 60 deg     0.667",
    ]
    assert "selfright statics" not in text  # the commands stay in report.md
    start = lines.index("Calibration of robot-83g")
    assert lines[start + 2].split() == ["observation", "model", "met", "margin", "detail"]
    assert lines[start + 4].split("  ")[0] == "P_right(60, 125) > 0.8"
    assert "not met" in lines[start + 4] and "-0.133" in lines[start + 4]
    assert "|" not in text and "`" not in text
    assert "| a | b |" not in text and len(lines) == start + 5


def test_text_summary_wraps_a_long_cell_within_its_column():
    long = "a quantity with a rather long name that needs more than one line"
    section = Section("S", headlines=(Headline(long, "1.5 mm", "selfright x"),))
    lines = document.text_summary(document.markdown([section], quick=False)).splitlines()
    assert lines[3].endswith("  1.5 mm") and lines[4].startswith("  ")
    first = lines[3].removesuffix("1.5 mm").strip()
    assert " ".join([first, *(line.strip() for line in lines[4:])]) == long


def test_text_summary_of_no_tables_is_empty():
    assert document.text_summary("# selfright report\n\nNothing.\n") == ""


@pytest.fixture
def stub_report(monkeypatch):
    """``reproduce`` that writes report.md of :data:`SECTIONS` at once."""
    from selfright.report import reproduce

    def run(out: Path, quick: bool = False, progress: bool = True) -> dict[str, object]:
        out.mkdir(parents=True, exist_ok=True)
        (out / document.REPORT_MD).write_text(document.markdown(SECTIONS, quick))
        return {"out": str(out), "headlines": [], "figures": [], "explorer": "e.html"}

    monkeypatch.setattr(reproduce, "reproduce", run)


def test_reproduce_prints_the_tables_and_the_files(tmp_path, stub_report):
    out = tmp_path / "report"
    res = runner.invoke(app, ["reproduce", "--quick", "--out", str(out)])
    assert res.exit_code == 0, res.output
    md = (out / document.REPORT_MD).read_text()
    assert res.stdout == (
        document.text_summary(md)
        + "\n\n"
        + f"wrote {out / 'report.md'} and {out / 'report.html'}\n"
    )
    assert "52.3 deg" in res.stdout and "P_right(60, 125) > 0.8" in res.stdout


def test_reproduce_json_prints_the_document_alone(tmp_path, stub_report):
    res = runner.invoke(app, ["reproduce", "--quick", "--out", str(tmp_path / "r"), "--json"])
    assert res.exit_code == 0, res.output
    assert json.loads(res.stdout)["explorer"] == "e.html"
