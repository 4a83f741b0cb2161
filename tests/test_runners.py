"""Sweep execution (docs/experiments.md): the local and Dask runners give one table, bit for bit, and a
sweep resumes without recomputing finished trials. Real MuJoCo rollouts on a reduced grid
(fast openings, a short hold)."""

from __future__ import annotations

import time

import pyarrow.parquet as pq
import pytest

from selfright import presets
from selfright.errors import InputError
from selfright.experiments import protocols as experiments
from selfright.experiments import runners, store
from selfright.experiments.protocols import DEG
from selfright.sim.rollout import run_trials

M83 = presets.get("robot-83g")


def _config(**kw):
    kw.setdefault("trials_per_cell", 2)
    return experiments.symmetric(
        M83, theta_wing=[40 * DEG, 55 * DEG, 70 * DEG], omega_wing=[125 * DEG], hold=0.3, **kw
    )


@pytest.fixture(scope="module")
def reference(tmp_path_factory):
    """The reduced sweep on one thread, one trial per batch."""
    out = tmp_path_factory.mktemp("ref") / "sweep"
    return runners.run_sweep(_config(), out, runners.LocalRunner(workers=1, batch=1))


def test_the_reference_sweep_is_complete_and_sorted(reference):
    t = reference.table
    assert t.num_rows == 6 and reference.n_computed == 6 and reference.n_reused == 0
    assert t.column("cell").to_pylist() == [0, 0, 1, 1, 2, 2]
    assert t.column("trial").to_pylist() == [0, 1] * 3
    assert len(set(t.column("trial_key").to_pylist())) == 6
    assert pq.read_table(reference.directory / "trials.parquet").equals(t)
    assert store.read_summary(reference.directory).to_dict() == reference.summary.to_dict()
    assert not (reference.directory / "parts").exists()
    assert set(t.column("mujoco_version").to_pylist()) == {
        experiments.config_document(_config())["mujoco_version"]
    }


def test_rows_are_the_rollouts_metrics(reference):
    planned = _config().trials()
    results = run_trials(M83, [p.spec for p in planned], n_threads=2)
    rows = reference.table.to_pylist()
    for p, r, row in zip(planned, results, rows, strict=True):
        assert row["trial_key"] == p.key and row["seed"] == p.seed
        assert row["outcome"] == r.metrics.outcome
        assert row["model_hash"] == r.model_hash
        for column, attr, factor in store.METRIC_COLUMNS:
            v = getattr(r.metrics, attr)
            assert row[column] == (None if v is None else v * factor)


@pytest.mark.parametrize(
    "runner",
    [runners.LocalRunner(workers=2), runners.LocalRunner(workers=2, batch=4)],
    ids=["2-threads", "2-threads-batch-4"],
)
def test_local_table_does_not_depend_on_workers_or_batches(reference, runner, tmp_path):
    res = runners.run_sweep(_config(), tmp_path / "s", runner)
    assert res.table.equals(reference.table)
    assert res.summary.to_dict() == reference.summary.to_dict()


@pytest.mark.parametrize("n", [1, 2, 5, 17, 105, 1000])
@pytest.mark.parametrize("workers", [1, 2, 3])
def test_local_batches_keep_every_trial_in_order_and_shrink_at_the_end(n, workers):
    runner = runners.LocalRunner(workers=workers)
    given = [list(range(i, min(i + 8, n))) for i in range(0, n, 8)]
    cut = runner.batches(given)
    assert [t for b in cut for t in b] == list(range(n))
    if workers == 1:
        assert cut == given
        return
    sizes = [len(b) for b in cut]
    assert max(sizes) <= runners.LOCAL_BATCH_MAX and sizes == sorted(sizes, reverse=True)
    assert min(sizes[:-1], default=runners.LOCAL_BATCH_MIN) >= runners.LOCAL_BATCH_MIN
    assert len(cut) >= min(n // runners.LOCAL_BATCH_MIN, runners.TASKS_PER_THREAD * workers)
    assert runners.LocalRunner(workers=workers, batch=3).batches(given) == given


def test_a_failing_batch_stops_the_local_workers():
    calls = []

    def fails(morphology, experiment, trials, n_threads):
        calls.append(n_threads)
        raise RuntimeError("batch failed")

    batches = [[p] for p in _config().trials()]
    with pytest.raises(RuntimeError, match="batch failed"):
        list(runners.LocalRunner(workers=2, batch=1).run(M83, "symmetric", batches, fails))
    assert set(calls) == {1} and len(calls) <= len(batches)


@pytest.mark.slow
@pytest.mark.parametrize("n_workers", [1, 3])
def test_dask_table_does_not_depend_on_the_number_of_workers(reference, tmp_path, n_workers):
    runner = runners.DaskRunner(local_workers=n_workers, batch=1 if n_workers == 3 else None)
    res = runners.run_sweep(_config(), tmp_path / "s", runner)
    assert res.table.equals(reference.table)


def test_dask_local_cluster_gives_the_local_table(reference, tmp_path):
    with pytest.raises(RuntimeError, match="not connected"):
        runners.DaskRunner(local_workers=2).batch_size(6)
    res = runners.run_sweep(_config(), tmp_path / "s", runners.DaskRunner(local_workers=2))
    assert res.table.equals(reference.table)
    assert (tmp_path / "s" / "summary.json").read_text() == (
        reference.directory / "summary.json"
    ).read_text()


class _StopsAfter:
    """A runner that is interrupted (as by Ctrl-C) after ``n`` batches of ``inner``."""

    def __init__(self, inner: runners.LocalRunner, n: int):
        self.inner, self.n = inner, n

    def batch_size(self, n_pending: int) -> int:
        return self.inner.batch_size(n_pending)

    def __enter__(self):
        return self

    def __exit__(self, *exc):
        return None

    def run(self, morphology, experiment, batches):
        for i, rows in enumerate(self.inner.run(morphology, experiment, batches)):
            if i == self.n:
                raise KeyboardInterrupt
            yield rows


def test_an_interrupted_sweep_resumes_without_recomputing(reference, tmp_path):
    out = tmp_path / "s"
    with pytest.raises(KeyboardInterrupt):
        runners.run_sweep(_config(), out, _StopsAfter(runners.LocalRunner(1, batch=2), 2))
    parts = sorted((out / "parts").glob("part-*.parquet"))
    assert len(parts) == 2 and not (out / "trials.parquet").exists()
    stored = store.ResultsStore.open(out, _config())
    assert len(stored.finished_keys()) == 4
    res = runners.run_sweep(_config(), out, runners.LocalRunner(workers=2))
    assert (res.n_reused, res.n_computed) == (4, 2)
    assert res.table.equals(reference.table)
    again = runners.run_sweep(_config(), out)
    assert (again.n_reused, again.n_computed) == (6, 0)
    assert again.table.equals(reference.table)


def test_a_folder_of_another_sweep_is_refused_untouched(reference):
    before = {p: p.stat().st_mtime_ns for p in reference.directory.rglob("*")}
    with pytest.raises(InputError, match="differs in: root_seed"):
        runners.run_sweep(_config(root_seed=1), reference.directory)
    with pytest.raises(InputError, match="differs in: cells, grid_deg"):
        runners.run_sweep(
            experiments.symmetric(
                M83, theta_wing=[40 * DEG], trials_per_cell=2, omega_wing=[125 * DEG], hold=0.3
            ),
            reference.directory,
        )
    assert {p: p.stat().st_mtime_ns for p in reference.directory.rglob("*")} == before


@pytest.mark.parametrize(
    "address",
    [
        "127.0.0.1:8786",
        "tcp://host",
        "tcp://host:0",
        "tcp://host:70000",
        "http://host:8786",
        "tcp://:8786",
        "tcp://a b:1",
        "",
    ],
)
def test_malformed_scheduler_addresses_are_refused(address):
    with pytest.raises(InputError, match="scheduler must be an address tcp://HOST:PORT"):
        runners.DaskRunner(scheduler=address)


def test_an_unreachable_scheduler_is_refused_quickly_and_writes_nothing(tmp_path):
    t0 = time.perf_counter()
    with pytest.raises(InputError, match="scheduler tcp://127.0.0.1:1 is unreachable"):
        runners.run_sweep(
            _config(),
            tmp_path / "s",
            runners.DaskRunner(scheduler="tcp://127.0.0.1:1", connect_timeout=1.0),
        )
    assert time.perf_counter() - t0 < 10.0
    assert not (tmp_path / "s").exists()


def test_runner_arguments_are_checked():
    with pytest.raises(InputError, match=r"workers must be an integer in \[1, 256\]"):
        runners.LocalRunner(workers=0)
    with pytest.raises(InputError, match="not both or neither"):
        runners.DaskRunner()
    with pytest.raises(InputError, match="not both or neither"):
        runners.DaskRunner(scheduler="tcp://a:1", local_workers=2)
    with pytest.raises(InputError, match=r"dask_local must be an integer in \[1, 256\]"):
        runners.DaskRunner(local_workers=0)


class _OtherModel(_StopsAfter):
    """A runner whose rows claim another model, as a worker running other code would."""

    def run(self, morphology, experiment, batches):
        for rows in self.inner.run(morphology, experiment, batches):
            yield [{**r, "model_hash": "0" * 64} for r in rows]


def test_rows_of_another_model_are_never_stored(tmp_path):
    out = tmp_path / "s"
    with pytest.raises(RuntimeError, match="model_hash 0000"):
        runners.run_sweep(_config(), out, _OtherModel(runners.LocalRunner(1, batch=3), 0))
    assert not list(out.glob("parts/*")) and (out / "config.json").exists()
