"""The report's section on the path of small asymmetric trials (docs/reproducing.md)."""

from __future__ import annotations

import math

from selfright.report.asymmetric_path_section import (
    STUDY_DESCRIPTION,
    AsymmetricPathFindings,
    asymmetric_path_section,
    path_table,
)
from selfright.report.document import ReportFigure
from selfright.units import DEG

ROW = {
    "theta_left": 25 * DEG,
    "theta_right": 40 * DEG,
    "n": 2,
    "p_right": 0.5,
    "kinetic": 0.46e-3,
    "remaining": 1.82e-3,
    "minimax": 0.62e-3,
    "pitch": 0.25e-3,
    "roll": 1.49e-3,
    "over_remaining": 0.0,
    "rise_pitch": 1.0,
    "rise_axis": math.nan,
    "turn_axis": 60 * DEG,
    "first_contact": {"left_side": 1},
    "peak_com": 0.036,
    "theta_final": -44 * DEG,
}


def test_table_formats_energies_in_mj_and_angles_in_deg() -> None:
    line = path_table([ROW]).splitlines()[-1]
    assert line.startswith("| 25 / 40 | 2 | 0.50 | 0.46 | 1.82 | 0.62 | 0.25 / 1.49 | 0.00 |")
    assert "| 60 | left_side 1 | 3.60 | -44 |" in line
    nan_row = {**ROW, "turn_axis": math.nan, "first_contact": {}}
    assert "| - | - |" in path_table([nan_row])


def test_section_sits_beside_the_study_description() -> None:
    strip = ReportFigure("asymmetric_frames.png", "frames")
    s = asymmetric_path_section(AsymmetricPathFindings("robot-100g", [ROW], 1, "cmd", strip))
    assert s.text.startswith(STUDY_DESCRIPTION) and s.figures == (strip,) and not s.headlines
    s = asymmetric_path_section(AsymmetricPathFindings("robot-100g", [ROW], 1, "cmd", "no GL"))
    assert s.figures == () and s.text.endswith("No frame strip: no GL.")


def test_quick_step_measures_the_small_asymmetric_cells(tmp_path, gl_backend) -> None:
    from selfright.report.reproduce import _asymmetric_path_step

    s = _asymmetric_path_step(tmp_path, True)
    rows = [line for line in s.text.splitlines() if line.startswith("| 25 / 40 ")]
    assert len(rows) == 1 and "| 40 / 25 |" in s.text
    assert [f.file_name for f in s.figures] == ["asymmetric_frames.png"]
    assert (tmp_path / "asymmetric_frames.png").read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"
