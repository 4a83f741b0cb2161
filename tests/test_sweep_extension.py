"""Extending a sweep with more trials (docs/experiments.md): finished trials are reused, the
result equals a fresh run with the larger count, and any other change is still refused."""

from __future__ import annotations

import json

import pytest
from bad_input import assert_one_error_line, listing
from typer.testing import CliRunner

from selfright import presets
from selfright.cli.app import app
from selfright.errors import InputError
from selfright.experiments import protocols, runners, store

runner = CliRunner()
DEG = protocols.DEG


def _config(trials: int, seed: int = 0) -> protocols.SymmetricConfig:
    return protocols.symmetric(
        presets.get("robot-83g"),
        trials_per_cell=trials,
        root_seed=seed,
        theta_wing=(45 * DEG, 70 * DEG),
        omega_wing=(125 * DEG,),
        hold=0.3,
    )


def test_more_trials_reuse_the_finished_ones_and_equal_a_fresh_run(tmp_path):
    local = runners.LocalRunner(workers=2)
    first = runners.run_sweep(_config(1), tmp_path / "grown", local)
    grown = runners.run_sweep(_config(3), tmp_path / "grown", local)
    assert (first.n_computed, grown.n_computed, grown.n_reused) == (2, 4, 2)
    runners.run_sweep(_config(3), tmp_path / "fresh", local)
    for name in ("trials.parquet", "summary.json"):
        assert (tmp_path / "grown" / name).read_bytes() == (tmp_path / "fresh" / name).read_bytes()
    held = json.loads((tmp_path / "grown" / "config.json").read_text())
    assert held["config"] == json.loads((tmp_path / "fresh" / "config.json").read_text())["config"]
    assert held["reused_fingerprints"] == [store.ResultsStore(tmp_path, _config(1)).fingerprint]
    again = runners.run_sweep(_config(3), tmp_path / "grown", local)
    assert (again.n_computed, again.n_reused) == (0, 6)
    twice = runners.run_sweep(_config(4), tmp_path / "grown", local)
    assert (twice.n_computed, twice.n_reused) == (2, 6)


def test_an_interrupted_extension_resumes(tmp_path):
    runners.run_sweep(_config(1), tmp_path / "s")
    st = store.ResultsStore.open(tmp_path / "s", _config(2))
    planned = [t for t in _config(2).trials() if t.trial == 1]
    rows = runners.run_batch(presets.get("robot-83g"), "symmetric", planned[:1])
    with st.lock():
        st.create()
        st.append(rows)  # one of the two new trials stored, then the run stops
    result = runners.run_sweep(_config(2), tmp_path / "s")
    assert (result.n_computed, result.n_reused) == (1, 3)
    fresh = runners.run_sweep(_config(2), tmp_path / "f")
    assert result.table.equals(fresh.table)


def test_fewer_trials_or_another_change_are_refused(tmp_path):
    runners.run_sweep(_config(2), tmp_path / "s")
    before = listing(tmp_path)
    with pytest.raises(InputError, match="grow but not shrink"):
        store.ResultsStore.open(tmp_path / "s", _config(1))
    with pytest.raises(InputError, match=r"differs in: root_seed, trials_per_cell\)"):
        store.ResultsStore.open(tmp_path / "s", _config(3, seed=1))
    assert listing(tmp_path) == before
    assert store.extends({"trials_per_cell": 1, "a": 1}, {"trials_per_cell": 2, "a": 1})
    assert not store.extends({"trials_per_cell": 1, "a": 1}, {"trials_per_cell": 2, "a": 2})
    assert not store.extends({"trials_per_cell": 2}, {"trials_per_cell": 2})


def test_sweep_command_extends_and_prints_a_cell_table(tmp_path):
    args = ["sweep", "symmetric", "--preset", "robot-83g", "--theta-deg", "45,70"]
    args += ["--omega-deg-s", "125", "--hold-s", "0.3", "--out", str(tmp_path / "s")]
    res = runner.invoke(app, [*args, "--trials", "1"])
    assert res.exit_code == 0, res.stderr
    lines = res.stdout.splitlines()
    assert lines[0].split() == [
        "theta_wing_deg",
        "omega_wing_deg_s",
        "n_trials",
        "p_right",
        "t_right_mean_s",
        "beta_mean_deg",
        "success",
        "error",
    ]
    assert lines[1].split()[:3] == ["45", "125", "1"] and lines[2].split()[:3] == ["70", "125", "1"]
    res = runner.invoke(app, [*args, "--trials", "2", "--json"])
    doc = json.loads(res.stdout)
    assert (doc["run"]["n_computed"], doc["run"]["n_reused"], doc["run"]["n_trials"]) == (2, 2, 4)
    assert {"experiment", "preset", "trials_per_cell", "grid_keys", "cells"} <= set(doc)
    res = runner.invoke(app, [*args, "--trials", "1"])
    assert_one_error_line(res.exit_code, res.stderr, "grow but not shrink")
