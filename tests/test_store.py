"""The results store (docs/experiments.md): rows, part files, consolidation, the configuration check and
the per-cell aggregates, on tables constructed by hand."""

from __future__ import annotations

import hashlib
import json
import math
import os
import subprocess
import sys

import numpy as np
import pyarrow.parquet as pq
import pytest

from selfright import presets
from selfright.errors import InputError
from selfright.experiments import protocols as experiments
from selfright.experiments import store
from selfright.experiments.protocols import DEG
from selfright.trials.analysis import TrialMetrics

M83 = presets.get("robot-83g")


def _config(thetas=(40, 60), trials=4, **kw):
    return experiments.symmetric(
        M83,
        theta_wing=[t * DEG for t in thetas],
        omega_wing=[25 * DEG],
        trials_per_cell=trials,
        **kw,
    )


def _metrics(outcome, p=None, t_rise=None, t_fall=None, t_right=None, beta_deg=None):
    return TrialMetrics(
        outcome,
        p,
        t_rise,
        t_fall,
        t_right,
        None if beta_deg is None else beta_deg * DEG,
        2.0,
        0.3,
        80 * DEG if outcome == "success" else -40 * DEG,
        0.06,
        "diverged" if outcome == "error" else None,
    )


# Cell 0 (theta 40) and cell 1 (theta 60): four trials each.
_CELL_METRICS = [
    [
        _metrics("success", 1.0, 0.7, 0.3, 1.0, 170.0),
        _metrics("success", 1.0, 0.8, 0.4, 1.2, 180.0),
        _metrics("over_righting", 0.5, beta_deg=160.0),
        _metrics("error"),
    ],
    [
        _metrics("failure", 0.0),
        _metrics("under_righting", 0.5),
        _metrics("failure", 0.0),
        _metrics("success", 1.0, 1.5, 0.5, 2.0, 90.0),
    ],
]


def _rows(config, metrics=_CELL_METRICS):
    """Rows of every trial of ``config``, with the release and model hash it records."""
    doc = experiments.config_document(config)
    rows = []
    for t in config.trials():
        m = metrics[t.cell.index][t.trial]
        rows.append(
            store.trial_row(
                t,
                experiment=config.experiment,
                preset=config.preset,
                metrics=m,
                mujoco_version=doc["mujoco_version"],
                model_hash=doc["model_hash"],
            )
        )
    return rows


def test_rows_carry_parameters_seed_metrics_in_column_units():
    cfg = _config()
    rows = _rows(cfg)
    r = rows[0]
    assert set(r) == set(store.SCHEMA.names)
    assert (r["theta_left_deg"], r["theta_right_deg"]) == (40.0, 40.0)
    assert (r["omega_left_deg_s"], r["omega_right_deg_s"]) == (25.0, 25.0)
    assert r["seed"] == cfg.trials()[0].seed and r["trial"] == 0 and r["cell"] == 0
    assert r["beta_deg"] == pytest.approx(170.0, rel=1e-12)
    assert r["theta_body_final_deg"] == pytest.approx(80.0, rel=1e-12)
    assert r["t_right_s"] == 1.0 and r["mean_power_W"] == 0.3
    assert rows[3]["outcome"] == "error" and rows[3]["p_right"] is None
    assert rows[3]["error"] == "diverged" and rows[2]["t_right_s"] is None
    table = store.rows_to_table(rows)
    assert table.schema == store.SCHEMA and table.num_rows == 8


def test_trial_row_by_position_warns_and_gives_the_same_row():
    cfg = _config()
    t = cfg.trials()[0]
    m = _metrics("success", 0.1)
    keywords = store.trial_row(
        t, experiment="symmetric", preset="robot-83g", metrics=m, mujoco_version="v", model_hash="h"
    )
    with pytest.warns(DeprecationWarning, match="keyword-only"):
        positional = store.trial_row(t, "symmetric", "robot-83g", m, "v", "h")
    assert positional == keywords


def test_aggregation_arithmetic_by_hand():
    cfg = _config()
    table = store.rows_to_table(_rows(cfg)[::-1])  # any row order
    s = store.summarise(table, cfg)
    c0, c1 = s.cells
    # Cell 0: scores 1, 1, 0.5 (the error is excluded): 2.5 / 3.
    assert c0.n_trials == 4
    assert c0.p_right == pytest.approx(2.5 / 3, rel=1e-12)
    assert c0.t_right_mean == pytest.approx(1.1, rel=1e-12)
    # Sample SD of (1.0, 1.2): sqrt((0.1^2 + 0.1^2) / 1) = 0.1 * sqrt(2).
    assert c0.t_right_sd == pytest.approx(0.1 * math.sqrt(2), rel=1e-12)
    assert c0.t_rise_mean == pytest.approx(0.75, rel=1e-12)
    assert c0.t_fall_mean == pytest.approx(0.35, rel=1e-12)
    assert c0.beta_mean == pytest.approx(170.0 * DEG, rel=1e-12)  # (170 + 180 + 160) / 3
    assert dict(c0.outcomes) == {
        "success": 2,
        "over_righting": 1,
        "under_righting": 0,
        "failure": 0,
        "error": 1,
    }
    # Cell 1: scores 0, 0.5, 0, 1: 1.5 / 4; one righted trial, so no SD.
    assert c1.p_right == pytest.approx(0.375, rel=1e-12)
    assert c1.t_right_mean == pytest.approx(2.0, rel=1e-12) and c1.t_right_sd is None
    assert c1.beta_mean == pytest.approx(90 * DEG, rel=1e-12)
    assert dict(c1.outcomes) == {
        "success": 1,
        "over_righting": 0,
        "under_righting": 1,
        "failure": 2,
        "error": 0,
    }


def test_cells_without_rows_or_without_righting_have_null_aggregates():
    cfg = _config(thetas=(40, 60, 70))
    s = store.summarise(store.rows_to_table(_rows(_config())[:4]), cfg)
    assert [c.n_trials for c in s.cells] == [4, 0, 0]
    empty = s.cells[2]
    assert empty.p_right is None and empty.t_right_mean is None and empty.beta_mean is None
    assert sum(empty.outcomes.values()) == 0
    only_errors = [[_metrics("error")] * 4, [_metrics("failure", 0.0)] * 4]
    s2 = store.summarise(store.rows_to_table(_rows(_config(), only_errors)), _config())
    assert s2.cells[0].p_right is None and s2.cells[1].p_right == 0.0
    assert s2.cells[1].t_right_mean is None and s2.cells[1].t_right_sd is None


def test_summary_json_document_and_round_trip():
    cfg = _config()
    s = store.summarise(store.rows_to_table(_rows(cfg)), cfg)
    doc = s.to_dict()
    assert {"experiment", "preset", "trials_per_cell", "cells"} <= set(doc)
    assert (doc["experiment"], doc["preset"], doc["trials_per_cell"]) == (
        "symmetric",
        "robot-83g",
        4,
    )
    cell = doc["cells"][0]
    assert cell["theta_wing_deg"] == 40.0 and cell["omega_wing_deg_s"] == 25.0
    assert set(cell) == {
        "theta_wing_deg",
        "omega_wing_deg_s",
        "n_trials",
        "p_right",
        "t_right_mean_s",
        "t_right_sd_s",
        "t_rise_mean_s",
        "t_fall_mean_s",
        "beta_mean_deg",
        "outcomes",
    }
    assert cell["beta_mean_deg"] == pytest.approx(170.0, rel=1e-12)
    assert doc["cells"][1]["t_right_sd_s"] is None
    text = json.dumps(doc, allow_nan=False)
    back = store.SweepSummary.from_dict(json.loads(text))
    assert back.grid_keys == ("theta_wing", "omega_wing")
    for a, b in zip(back.cells, s.cells, strict=True):
        assert a.p_right == b.p_right and a.t_right_sd == b.t_right_sd
        assert a.key("theta_wing") == pytest.approx(b.key("theta_wing"), rel=1e-12)
        assert dict(a.outcomes) == dict(b.outcomes)


def test_summary_grid_places_each_cell():
    cfg = experiments.symmetric(
        M83,
        theta_wing=[60 * DEG, 40 * DEG],
        omega_wing=[125 * DEG, 25 * DEG, 50 * DEG],
        trials_per_cell=1,
    )
    rows = []
    for t in cfg.trials():
        # p_right encodes the cell: theta (deg) + omega (deg/s) / 1000.
        p = t.cell.theta_left / DEG + t.cell.omega_left / DEG / 1000
        rows.append(
            store.trial_row(
                t,
                experiment="symmetric",
                preset="robot-83g",
                metrics=_metrics("failure", p),
                mujoco_version="v",
                model_hash="h",
            )
        )
    s = store.summarise(store.rows_to_table(rows), cfg)
    x0, x1, z = s.grid("p_right")
    np.testing.assert_allclose(x0 / DEG, [40, 60])
    np.testing.assert_allclose(x1 / DEG, [25, 50, 125])
    np.testing.assert_allclose(z, x0[:, None] / DEG + x1[None, :] / DEG / 1000, rtol=1e-12)
    _, _, counts = s.grid("outcome:failure")
    assert np.all(counts == 1)
    with pytest.raises(InputError, match="unknown summary quantity"):
        s.grid("speed")


def test_parts_consolidate_to_one_sorted_row_per_trial(tmp_path):
    cfg = _config()
    rows = _rows(cfg)
    st = store.ResultsStore.open(tmp_path / "sweep", cfg)
    assert not (tmp_path / "sweep").exists()  # open only checks
    with st.lock():
        st.create()
        st.append(rows[5:])
        st.append(rows[:5][::-1])
        assert sorted(p.name for p in st.parts_dir.iterdir()) == [
            "part-0000.parquet",
            "part-0000.parquet.sha256",
            "part-0001.parquet",
            "part-0001.parquet.sha256",
        ]
        assert st.finished_keys() == {t.key for t in cfg.trials()}
        table = st.consolidate()
        assert table.equals(store.rows_to_table(rows))
        assert not st.parts_dir.exists()
        assert pq.read_table(st.table_path).equals(table)
        assert store.read_table(st.directory).equals(table)
        # A kill between writing trials.parquet and removing the parts leaves both: still no
        # duplicate.
        st.create()
        st.append(rows[:3])
        assert st.consolidate().equals(table)
        assert not st.parts_dir.exists()


def _sha256sum(path):
    """The checksum line that ``sha256sum`` prints for ``path``."""
    return f"{hashlib.sha256(path.read_bytes()).hexdigest()}  {path.name}\n"


def test_every_file_carries_its_checksum_and_fingerprint(tmp_path):
    cfg = _config()
    rows = _rows(cfg)
    st = store.ResultsStore.open(tmp_path / "s", cfg)
    with st.lock():
        st.create()
        part = st.append(rows)
        assert (st.parts_dir / "part-0000.parquet.sha256").read_text() == _sha256sum(part)
        meta = pq.read_schema(part).metadata
        assert meta[b"selfright.fingerprint"].decode() == st.fingerprint
        st.consolidate()
    assert (st.directory / "trials.parquet.sha256").read_text() == _sha256sum(st.table_path)
    assert pq.read_schema(st.table_path).metadata[b"selfright.fingerprint"].decode() == (
        st.fingerprint
    )
    assert json.loads(st.config_path.read_text())["fingerprint"] == st.fingerprint
    assert not st.parts_dir.exists()  # the parts went, with their checksum files


def test_an_incomplete_sweep_is_not_consolidated(tmp_path):
    cfg = _config()
    st = store.ResultsStore.open(tmp_path / "s", cfg)
    with st.lock():
        st.create()
        st.append(_rows(cfg)[:7])
        with pytest.raises(RuntimeError, match="1 trials"):
            st.consolidate()
    assert not st.table_path.exists()


def test_writes_need_the_lock(tmp_path):
    cfg = _config()
    st = store.ResultsStore.open(tmp_path / "s", cfg)
    with pytest.raises(RuntimeError, match="lock"):
        st.create()
    with st.lock():
        st.create()
    with pytest.raises(RuntimeError, match="lock"):
        st.append(_rows(cfg)[:1])


def test_temporaries_of_ended_processes_are_removed_and_others_kept(tmp_path):
    cfg = _config()
    st = store.ResultsStore.open(tmp_path / "s", cfg)
    with st.lock():
        st.create()
        st.append(_rows(cfg)[:2])
    ended = subprocess.run(
        [sys.executable, "-c", "import os; print(os.getpid())"],
        capture_output=True,
        text=True,
        check=True,
    )
    dead = st.parts_dir / f".part-0001.parquet.{int(ended.stdout)}-0123abcd.tmp"
    alive = st.parts_dir / f".part-0001.parquet.{os.getppid()}-4567cdef.tmp"
    config_tmp = st.directory / f".config.json.{int(ended.stdout)}-89abcdef.tmp"
    for f in (dead, alive, config_tmp):
        f.write_bytes(b"PAR1 truncated")
    assert len(st.finished_keys()) == 2  # temporaries are never read
    with st.lock():
        st.create()
    assert not dead.exists() and not config_tmp.exists()
    assert alive.exists()  # another process's file: left alone


def test_a_folder_of_another_configuration_is_refused(tmp_path):
    cfg = _config()
    st = store.ResultsStore.open(tmp_path / "s", cfg)
    with st.lock():
        st.create()
        st.append(_rows(cfg)[:2])
    store.ResultsStore.open(tmp_path / "s", _config())
    before = sorted(p.name for p in (tmp_path / "s").rglob("*"))
    with pytest.raises(InputError) as info:
        store.ResultsStore.open(tmp_path / "s", _config(trials=3, root_seed=9))
    msg = str(info.value)
    assert "\n" not in msg and "different sweep configuration" in msg
    assert "root_seed" in msg and "trials_per_cell" in msg
    assert sorted(p.name for p in (tmp_path / "s").rglob("*")) == before


def test_files_and_foreign_folders_are_refused(tmp_path):
    cfg = _config()
    f = tmp_path / "file"
    f.write_text("x")
    with pytest.raises(InputError, match="is an existing file"):
        store.ResultsStore.open(f, cfg)
    d = tmp_path / "orphan"
    d.mkdir()
    (d / "trials.parquet").write_bytes(b"")
    with pytest.raises(InputError, match="without a config.json"):
        store.ResultsStore.open(d, cfg)
    bad = tmp_path / "bad"
    bad.mkdir()
    (bad / "config.json").write_text("{not json")
    with pytest.raises(InputError, match="unreadable config.json"):
        store.ResultsStore.open(bad, cfg)
    other = tmp_path / "other"
    other.mkdir()
    (other / "notes.txt").write_text("an unrelated file")
    store.ResultsStore.open(other, cfg)  # a folder without sweep files is fine


def test_unknown_outcomes_in_a_table_are_refused():
    cfg = _config()
    rows = _rows(cfg)
    rows[0]["outcome"] = "flipped"
    with pytest.raises(InputError, match="outcome must be one of"):
        store.summarise(store.rows_to_table(rows), cfg)


# ---------------------------------------------------------------------------------------------
# Sweep figures (docs/experiments.md) take a summary: their data must be the summary's.


def _grid_summary():
    cfg = experiments.symmetric(
        M83,
        theta_wing=[40 * DEG, 60 * DEG],
        omega_wing=[25 * DEG, 50 * DEG, 125 * DEG],
        trials_per_cell=1,
    )
    rows = []
    for t in cfg.trials():
        th, w = t.cell.theta_left / DEG, t.cell.omega_left / DEG
        # t_rise = 20 deg / omega exactly, so the 1/omega fit has C = 20 deg.
        m = _metrics("success", th / 100, 20.0 / w, th / 1000, 20.0 / w + th / 1000, th + 100)
        rows.append(
            store.trial_row(
                t,
                experiment="symmetric",
                preset="robot-83g",
                metrics=m,
                mujoco_version="v",
                model_hash="h",
            )
        )
    return store.summarise(store.rows_to_table(rows), cfg)


def test_sweep_maps_draw_the_summary_grid(tmp_path):
    from selfright.report import figures

    s = _grid_summary()
    for fn, quantity, scale in (
        (figures.sweep_p_right_map, "p_right", 1.0),
        (figures.sweep_t_right_map, "t_right_mean", 1.0),
        (figures.sweep_beta_map, "beta_mean", 1 / DEG),
    ):
        fig = fn(s)
        mesh = fig.axes[0].collections[0]
        np.testing.assert_allclose(
            np.asarray(mesh.get_array()).reshape(2, 3), s.grid(quantity)[2] * scale, rtol=1e-12
        )
        assert "deg/s" in fig.axes[0].get_xlabel() and "deg" in fig.axes[0].get_ylabel()
        figures.save(fig, tmp_path / f"{quantity}.png")
    assert sorted(p.name for p in tmp_path.iterdir()) == [
        "beta_mean.png",
        "p_right.png",
        "t_right_mean.png",
    ]


def test_sweep_dz_map_plots_the_given_barrier_in_cm():
    from selfright.report import figures

    s = _grid_summary()
    dz = np.array([[0.01, 0.02, 0.03], [0.04, 0.05, 0.06]])
    fig = figures.sweep_dz_map(s, dz)
    np.testing.assert_allclose(
        np.asarray(fig.axes[0].collections[0].get_array()).reshape(2, 3), dz * 100, rtol=1e-12
    )
    with pytest.raises(InputError, match=r"dz must have the sweep grid's shape \(2, 3\)"):
        figures.sweep_dz_map(s, dz[:, :2])


def test_outcome_counts_and_rise_fall_figures():
    from selfright.report import figures

    s = _grid_summary()
    fig = figures.sweep_outcome_counts(s)
    panels = [ax for ax in fig.axes if ax.get_title()]
    assert [ax.get_title() for ax in panels] == [
        "success",
        "over-righting",
        "under-righting",
        "failure",
        "error",
    ]
    np.testing.assert_array_equal(
        np.asarray(panels[0].collections[0].get_array()).reshape(2, 3), np.ones((2, 3))
    )
    fig = figures.sweep_rise_fall(s)
    rise = fig.axes[0]
    ref = [ln for ln in rise.get_lines() if ln.get_linestyle() == "--"][0]
    x, y = ref.get_data()
    np.testing.assert_allclose(y, 20.0 / x, rtol=1e-9)  # the fitted C is 20 deg
    curves = [ln for ln in rise.get_lines() if ln.get_linestyle() == "-"]
    assert len(curves) == 2
    np.testing.assert_allclose(curves[0].get_ydata(), 20.0 / np.array([25, 50, 125]), rtol=1e-12)
    cfg = experiments.asymmetric(
        presets.get("robot-100g"), theta_left=[30 * DEG], theta_right=[30 * DEG], trials_per_cell=1
    )
    with pytest.raises(InputError, match="needs a symmetric sweep"):
        figures.sweep_rise_fall(store.summarise(store.rows_to_table([]), cfg))
