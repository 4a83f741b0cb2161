"""The report's terrain section (docs/terrain.md): its facing table, the landscape's agreement
with the simulation, the compliance and roughness table, and its figure."""

from __future__ import annotations

import dataclasses

import pytest

from selfright import presets
from selfright.experiments.protocols import SymmetricConfig
from selfright.experiments.terrain_sweep import TerrainSweep, run_terrain_sweep
from selfright.report import document
from selfright.report.terrain_section import FULL_COMMAND, TerrainFindings, terrain_section
from selfright.units import DEG


@pytest.fixture(scope="module")
def result(tmp_path_factory):
    base = SymmetricConfig(
        presets.get("robot-83g"),
        theta_wing=(45 * DEG, 70 * DEG),
        omega_wing=(125 * DEG,),
        trials_per_cell=1,
        hold=0.6,
    )
    sweep = TerrainSweep(base, slopes=(0.0, 20 * DEG), slope_dirs=(0.0, 180 * DEG))
    return run_terrain_sweep(sweep, tmp_path_factory.mktemp("t") / "run").result


def _findings(result, barriers):
    return TerrainFindings(
        sweep=result,
        grounds={"rigid": result.summaries[0][0], "other": result.summaries[0][0]},
        barriers=dict(zip(result.slope_dirs, barriers, strict=True)),
        barrier_routes=dict.fromkeys(result.slope_dirs, "over-head"),
        barrier_level=0.0144,
    )


def test_section_tables_and_headline(result, tmp_path):
    p = result.p_right_by_opening()[-1].mean(axis=1)
    s = terrain_section(_findings(result, (0.008, 0.029)))
    assert s.title == "Terrain"
    assert f"| facing downhill | 8.0 | over-head | {p[0]:.2f} |" in s.text
    assert f"| facing uphill | 29.0 | over-head | {p[1]:.2f} |" in s.text
    assert "| ground | P_right 45 deg | P_right 70 deg |" in s.text
    assert "minimax barrier is 14.4 mm" in s.text and FULL_COMMAND in s.text
    (headline,) = s.headlines
    assert headline.command == FULL_COMMAND and "20 deg slope" in headline.quantity
    assert [p.name for p in document.save_figures(s, tmp_path)] == ["terrain_p_right_slope.png"]


def test_agreement_reads_the_order_of_barrier_and_p_right(result):
    p = result.p_right_by_opening()[-1].mean(axis=1)
    agree = (0.008, 0.029) if p[0] >= p[1] else (0.029, 0.008)
    assert (
        "orders the facings as the simulation does"
        in terrain_section(_findings(result, agree)).text
    )
    if p[0] != p[1]:
        text = terrain_section(_findings(result, agree[::-1])).text
        assert "differs from the simulation's" in text


def test_a_missing_t_right_is_a_dash(result):
    summary = result.summaries[0][0]
    empty = dataclasses.replace(
        summary, cells=tuple(dataclasses.replace(c, t_right_mean=None) for c in summary.cells)
    )
    f = dataclasses.replace(_findings(result, (0.01, 0.02)), grounds={"rigid": empty})
    row = next(line for line in terrain_section(f).text.splitlines() if line.startswith("| rigid"))
    assert row.endswith("| - | - |")


def test_the_report_builds_the_terrain_section_last():
    from selfright.report.reproduce import STEPS, _terrain_step

    assert STEPS[-1] == ("terrain", _terrain_step)
