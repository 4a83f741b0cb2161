"""The results store and the runners under attack, for real (docs/experiments.md): two
processes into one folder, damaged, foreign and forged files, a failed first write, a Dask
cluster that loses every worker to SIGKILL, and a scheduler address where something that is
not a Dask scheduler listens. Real processes, real signals, a real LocalCluster; no mocks."""

from __future__ import annotations

import os
import resource
import shutil
import signal
import socket
import subprocess
import sys
import threading
import time
import warnings

import pyarrow as pa
import pyarrow.parquet as pq
import pytest
from bad_input import listing
from typer.testing import CliRunner

from selfright import presets
from selfright.cli.app import app
from selfright.errors import InputError
from selfright.experiments import protocols as experiments
from selfright.experiments import runners, store
from selfright.experiments.protocols import DEG

M83 = presets.get("robot-83g")

# ---------------------------------------------------------------------------------------------
# In-process sweeps: 6 short trials.


def _config(**kw):
    kw.setdefault("trials_per_cell", 2)
    return experiments.symmetric(
        M83, theta_wing=[40 * DEG, 55 * DEG, 70 * DEG], omega_wing=[125 * DEG], hold=0.3, **kw
    )


@pytest.fixture(scope="module")
def reference(tmp_path_factory):
    """The 6-trial sweep, run once, untouched."""
    out = tmp_path_factory.mktemp("ref") / "sweep"
    return runners.run_sweep(_config(), out, runners.LocalRunner(workers=2))


def _with_parts(reference, out, cuts=(0, 2, 4, 6), config=None):
    """A folder holding ``reference``'s rows in part files cut at ``cuts`` (a sweep killed
    before consolidating), without running anything."""
    cfg = _config() if config is None else config
    rows = reference.table.to_pylist()
    st = store.ResultsStore.open(out, cfg)
    with st.lock():
        st.create()
        parts = [st.append(rows[a:b]) for a, b in zip(cuts[:-1], cuts[1:], strict=True)]
    return st, parts


def _repairs(record):
    return [w for w in record if issubclass(w.category, store.StoreRepairWarning)]


def _flip(data, i):
    b = bytearray(data)
    b[i] ^= 0x01
    return bytes(b)


DAMAGES = {
    "truncated": lambda data: data[: len(data) // 2],
    "zero-bytes": lambda data: b"",
    "flipped-magic": lambda data: _flip(data, 0),
    "flipped-middle": lambda data: _flip(data, len(data) // 2),
    "flipped-footer": lambda data: _flip(data, len(data) - 12),
    "appended": lambda data: data + b"\0" * 7,
}


@pytest.mark.parametrize("damage", DAMAGES, ids=list(DAMAGES))
def test_a_damaged_part_is_quarantined_and_recomputed(reference, tmp_path, damage):
    out = tmp_path / "s"
    _, parts = _with_parts(reference, out)
    good = parts[1].read_bytes()
    parts[1].write_bytes(DAMAGES[damage](good))
    with warnings.catch_warnings(record=True) as record:
        warnings.simplefilter("always")
        res = runners.run_sweep(_config(), out, runners.LocalRunner(workers=1))
    [w] = _repairs(record)
    assert "parts/part-0001.parquet" in str(w.message) and "damaged" in str(w.message)
    assert "moved to quarantine/part-0001.parquet" in str(w.message)
    assert (res.n_reused, res.n_computed) == (4, 2)
    assert res.table.equals(reference.table)
    # Moved aside whole, with its checksum file, never deleted.
    assert (out / "quarantine" / "part-0001.parquet").read_bytes() == DAMAGES[damage](good)
    assert (out / "quarantine" / "part-0001.parquet.sha256").exists()
    assert (out / "summary.json").read_text() == (reference.directory / "summary.json").read_text()
    # The repaired folder opens cleanly.
    with warnings.catch_warnings():
        warnings.simplefilter("error", store.StoreRepairWarning)
        again = runners.run_sweep(_config(), out)
    assert (again.n_reused, again.n_computed) == (6, 0)


def test_a_checksum_file_that_is_missing_or_wrong_is_caught(reference, tmp_path):
    out = tmp_path / "s"
    _, parts = _with_parts(reference, out)
    (out / "parts" / "part-0000.parquet.sha256").unlink()
    (out / "parts" / "part-0002.parquet.sha256").write_text("0" * 64 + "  part-0002.parquet\n")
    with pytest.warns(store.StoreRepairWarning) as record:
        res = runners.run_sweep(_config(), out)
    messages = sorted(str(w.message) for w in _repairs(record))
    assert len(messages) == 2
    assert "part-0000.parquet" in messages[0] and "has no checksum file" in messages[0]
    assert "part-0002.parquet" in messages[1] and "do not match their checksum" in messages[1]
    assert (res.n_reused, res.n_computed) == (2, 4)
    assert res.table.equals(reference.table)


def test_edited_rows_are_caught_by_the_checksum(reference, tmp_path):
    out = tmp_path / "s"
    _, parts = _with_parts(reference, out)
    table = pq.read_table(parts[0])
    p = table.column("p_right").to_pylist()
    p[0] = 1.0 if p[0] != 1.0 else 0.0
    j = table.schema.get_field_index("p_right")
    pq.write_table(table.set_column(j, "p_right", pa.array(p, pa.float64())), parts[0])
    with pytest.warns(store.StoreRepairWarning, match="part-0000.parquet .* damaged"):
        res = runners.run_sweep(_config(), out)
    assert res.n_computed == 2 and res.table.equals(reference.table)


def test_a_part_copied_from_a_seed_3_sweep_is_foreign(reference, tmp_path):
    # The case: a seed-3 part merged silently gave 4 trials in one cell, 0 in another.
    seed3 = _config(root_seed=3)
    other = store.ResultsStore.open(tmp_path / "seed3", seed3)
    with other.lock():
        other.create()
        foreign = other.append(runners.run_batch(M83, "symmetric", seed3.trials()[4:6]))
    out = tmp_path / "s"
    _with_parts(reference, out, cuts=(0, 2, 4))
    shutil.copy(foreign, out / "parts" / "part-0007.parquet")
    shutil.copy(f"{foreign}.sha256", out / "parts" / "part-0007.parquet.sha256")
    with pytest.warns(store.StoreRepairWarning) as record:
        res = runners.run_sweep(_config(), out)
    [w] = _repairs(record)
    assert "part-0007.parquet" in str(w.message)
    assert "foreign (it belongs to another sweep configuration)" in str(w.message)
    assert (res.n_reused, res.n_computed) == (4, 2)
    assert res.table.equals(reference.table)
    assert [c.n_trials for c in res.summary.cells] == [2, 2, 2]
    assert (out / "quarantine" / "part-0007.parquet").read_bytes() == foreign.read_bytes()


def _forged(reference, edit):
    """``reference``'s first two rows with one edit, as a part that carries this
    configuration's fingerprint and a correct checksum: only the row check can tell."""
    rows = [dict(r) for r in reference.table.to_pylist()[:2]]
    edit(rows, _config())
    return rows


FORGERIES = {
    "seed": lambda rows, cfg: rows[1].update(seed=_config(root_seed=3).trials()[1].seed),
    "cell": lambda rows, cfg: rows[0].update(cell=1),
    "trial-index": lambda rows, cfg: rows[1].update(trial=0),
    "grid-value": lambda rows, cfg: rows[0].update(theta_left_deg=45.0),
    "unplanned-key": lambda rows, cfg: rows[0].update(trial_key=rows[0]["trial_key"] + "0"),
    "model": lambda rows, cfg: rows[0].update(model_hash="0" * 64),
    "outcome": lambda rows, cfg: rows[0].update(outcome="flipped"),
}


@pytest.mark.parametrize("forgery", FORGERIES, ids=list(FORGERIES))
def test_rows_are_checked_against_the_configuration(reference, tmp_path, forgery):
    out = tmp_path / "s"
    st, _ = _with_parts(reference, out, cuts=(2, 4, 6))
    with st.lock():
        st.append(_forged(reference, FORGERIES[forgery]))  # checksum and fingerprint: fine
    with pytest.warns(store.StoreRepairWarning) as record:
        res = runners.run_sweep(_config(), out)
    [w] = _repairs(record)
    assert "part-0002.parquet" in str(w.message) and "foreign (" in str(w.message)
    assert (res.n_reused, res.n_computed) == (4, 2)
    assert res.table.equals(reference.table)


def test_a_damaged_trials_table_is_rebuilt_from_parts_or_recomputed(reference, tmp_path):
    # Killed between writing trials.parquet and removing the parts: rebuilt from the parts.
    out = tmp_path / "parts-left"
    st, _ = _with_parts(reference, out)
    with st.lock():
        st.consolidate()
    _with_parts(reference, out)
    st.table_path.write_bytes(st.table_path.read_bytes()[:100])
    with pytest.warns(store.StoreRepairWarning, match=r"trials\.parquet .* damaged"):
        res = runners.run_sweep(_config(), out)
    assert (res.n_reused, res.n_computed) == (6, 0)
    assert res.table.equals(reference.table)
    # A finished sweep (no parts left): every trial is recomputed.
    done = tmp_path / "done"
    shutil.copytree(reference.directory, done)
    (done / "trials.parquet").write_bytes(b"")
    with pytest.raises(InputError, match="damaged"):
        store.read_table(done)
    with pytest.warns(store.StoreRepairWarning, match=r"trials\.parquet .* damaged"):
        res = runners.run_sweep(_config(), done)
    assert (res.n_reused, res.n_computed) == (0, 6)
    assert res.table.equals(reference.table)
    assert store.read_table(done).equals(reference.table)


def test_a_checksum_without_its_part_is_ignored_and_cleared(reference, tmp_path):
    # Killed between writing a part's checksum file and renaming the part into place.
    out = tmp_path / "s"
    _with_parts(reference, out, cuts=(0, 2, 4))
    (out / "parts" / "part-0002.parquet.sha256").write_text("f" * 64 + "  part-0002.parquet\n")
    with warnings.catch_warnings():
        warnings.simplefilter("error", store.StoreRepairWarning)
        res = runners.run_sweep(_config(), out)
    assert (res.n_reused, res.n_computed) == (4, 2)
    assert res.table.equals(reference.table)
    assert listing(out) == listing(reference.directory)


def test_a_half_created_folder_is_repaired(reference, tmp_path):
    # An earlier release made parts/ before config.json; a failed config write left this.
    out = tmp_path / "s"
    (out / "parts").mkdir(parents=True)
    res = runners.run_sweep(_config(), out)
    assert res.table.equals(reference.table)
    # A folder whose config.json is missing but whose parts all name this configuration.
    out2 = tmp_path / "s2"
    _with_parts(reference, out2, cuts=(0, 3))
    (out2 / "config.json").unlink()
    res = runners.run_sweep(_config(), out2)
    assert (res.n_reused, res.n_computed) == (3, 3)
    assert (out2 / "config.json").read_text() == (reference.directory / "config.json").read_text()
    # ... but not parts of another configuration.
    out3 = tmp_path / "s3"
    _with_parts(reference, out3, cuts=(0, 3), config=_config(root_seed=3))
    (out3 / "config.json").unlink()
    with pytest.raises(InputError, match="without a config.json"):
        runners.run_sweep(_config(), out3)


def test_the_lock_refuses_a_second_holder_in_another_process(reference, tmp_path):
    st = store.ResultsStore.open(tmp_path / "s", _config())
    code = (
        "import sys\n"
        "from selfright.errors import InputError\n"
        "from selfright.experiments import protocols as e, store\n"
        "from selfright import presets\n"
        "cfg = e.symmetric(presets.get('robot-83g'), theta_wing=[0.7], omega_wing=[2.0],"
        " trials_per_cell=1)\n"
        "try:\n"
        "    with store.ResultsStore.open(sys.argv[1], cfg).lock(): print('locked')\n"
        "except InputError as exc:\n"
        "    print(exc)\n"
    )
    with st.lock():
        other = subprocess.run(
            [sys.executable, "-c", code, str(st.directory)], capture_output=True, text=True
        )
        assert f"is in use by another sweep (process {os.getpid()})" in other.stdout
    free = subprocess.run(
        [sys.executable, "-c", code, str(st.directory)], capture_output=True, text=True
    )
    assert free.stdout.strip() == "locked"


# ---------------------------------------------------------------------------------------------
# Real processes of the command line.

CLI_GRID = [
    "sweep",
    "symmetric",
    "--preset",
    "robot-83g",
    "--theta-deg",
    "40,50,60,70",
    "--omega-deg-s",
    "125",
    "--trials",
    "16",
    "--hold-s",
    "0.3",
]
"""64 trials, about 30 ms each: a sweep of about two seconds on one thread."""


@pytest.fixture(scope="module")
def cli_reference(tmp_path_factory):
    """``CLI_GRID`` run once, in this process."""
    out = tmp_path_factory.mktemp("cli") / "ref"
    res = CliRunner().invoke(app, [*CLI_GRID, "--workers", "2", "--out", str(out)])
    assert res.exit_code == 0, res.stderr
    return out


def _sweep_process(out, *extra, **kw):
    cmd = [sys.executable, "-m", "selfright", *CLI_GRID, "--workers", "1", "--out", str(out)]
    return subprocess.Popen(
        [*cmd, *extra], stdout=subprocess.DEVNULL, stderr=subprocess.PIPE, text=True, **kw
    )


def _state(path):
    """Every file under ``path`` with its size and modification time."""
    return {p: (p.stat().st_size, p.stat().st_mtime_ns) for p in path.rglob("*") if p.is_file()}


def _wait_for_part(proc, out):
    deadline = time.monotonic() + 120.0
    while not list((out / "parts").glob("part-*.parquet")):
        assert proc.poll() is None, "the sweep ended before it could be stopped"
        assert time.monotonic() < deadline
        time.sleep(0.005)


def test_a_second_sweep_into_a_busy_folder_is_refused_and_harms_nothing(cli_reference, tmp_path):
    out = tmp_path / "s"
    first = _sweep_process(out)
    try:
        _wait_for_part(first, out)
        os.kill(first.pid, signal.SIGSTOP)  # frozen holding the lock: any change is the second's
        try:
            before = _state(out)
            for extra in ([], ["--seed", "0", "--json"], ["--trials", "3"]):
                second = subprocess.run(
                    [sys.executable, "-m", "selfright", *CLI_GRID, "--out", str(out), *extra],
                    capture_output=True,
                    text=True,
                    timeout=120,
                )
                assert second.returncode == 2, second.stderr
                assert second.stderr.startswith("error: ") and second.stderr.count("\n") == 1
                assert "in use by another sweep" in second.stderr or (
                    "different sweep configuration" in second.stderr
                )
                assert second.stdout == ""
            assert _state(out) == before
        finally:
            os.kill(first.pid, signal.SIGCONT)
        assert first.wait(timeout=300) == 0, first.stderr.read()
    finally:
        if first.poll() is None:
            first.kill()
            first.wait()
    assert pq.read_table(out / "trials.parquet").equals(
        pq.read_table(cli_reference / "trials.parquet")
    )
    assert (out / "summary.json").read_text() == (cli_reference / "summary.json").read_text()


def test_two_sweeps_started_together_leave_one_whole_table(cli_reference, tmp_path):
    out = tmp_path / "s"
    procs = [_sweep_process(out) for _ in range(2)]
    codes, errs = [], []
    for p in procs:
        codes.append(p.wait(timeout=300))
        errs.append(p.stderr.read())
    assert 0 in codes and set(codes) <= {0, 2}, errs
    for code, err in zip(codes, errs, strict=True):
        assert "Traceback" not in err
        if code == 2:
            assert err.startswith("error: ") and err.count("\n") == 1
            assert "in use by another sweep" in err
    assert pq.read_table(out / "trials.parquet").equals(
        pq.read_table(cli_reference / "trials.parquet")
    )
    assert not (out / "quarantine").exists() and not (out / "parts").exists()


def test_a_damaged_part_is_one_warning_line_on_the_command_line(cli_reference, tmp_path):
    out = tmp_path / "s"
    proc = _sweep_process(out)
    try:
        _wait_for_part(proc, out)
        os.kill(proc.pid, signal.SIGKILL)
    finally:
        proc.wait()
    part = sorted((out / "parts").glob("part-*.parquet"))[0]
    part.write_bytes(part.read_bytes()[:-30])
    rerun = subprocess.run(
        [sys.executable, "-m", "selfright", *CLI_GRID, "--workers", "2", "--out", str(out)],
        capture_output=True,
        text=True,
        timeout=300,
    )
    assert rerun.returncode == 0, rerun.stderr
    [line] = rerun.stderr.splitlines()
    assert line.startswith(f"warning: parts/{part.name} in {out} is damaged")
    assert line.endswith("its trials are recomputed")
    assert pq.read_table(out / "trials.parquet").equals(
        pq.read_table(cli_reference / "trials.parquet")
    )


def _file_size_limit(limit):
    def apply():
        resource.setrlimit(resource.RLIMIT_FSIZE, (limit, limit))

    return apply


def test_a_failed_first_write_leaves_a_folder_the_next_run_repairs(cli_reference, tmp_path):
    out = tmp_path / "s"
    # config.json is about 2 kB; the process may write no file larger than 1 kB.
    failed = _sweep_process(out, preexec_fn=_file_size_limit(1024))
    assert failed.wait(timeout=120) == 2
    err = failed.stderr.read()
    assert err.startswith("error: ") and err.count("\n") == 1, err
    assert "config.json" in err and "File too large" in err
    assert listing(out) == [".lock"]
    rerun = _sweep_process(out)
    assert rerun.wait(timeout=300) == 0, rerun.stderr.read()
    assert pq.read_table(out / "trials.parquet").equals(
        pq.read_table(cli_reference / "trials.parquet")
    )


# ---------------------------------------------------------------------------------------------
# Dask: a real LocalCluster whose workers die by SIGKILL.


class _KillsEveryWorker:
    """A Dask runner whose workers are all killed (SIGKILL) once the first batch is in."""

    def __init__(self, inner: runners.DaskRunner):
        self.inner = inner
        self.killed: set[int] = set()
        self.after: set[int] = set()

    def batch_size(self, n_pending):
        return self.inner.batch_size(n_pending)

    def __enter__(self):
        self.inner.__enter__()
        return self

    def __exit__(self, *exc):
        self.inner.__exit__(*exc)

    def run(self, morphology, experiment, batches):
        for i, rows in enumerate(self.inner.run(morphology, experiment, batches)):
            if i == 0:
                self.killed = set(self.inner.client.run(os.getpid).values())
                for pid in self.killed:
                    os.kill(pid, signal.SIGKILL)
            yield rows
        self.after = set(self.inner.client.run(os.getpid).values())


def test_the_loss_of_every_worker_costs_only_the_lost_tasks(reference, tmp_path):
    runner = _KillsEveryWorker(runners.DaskRunner(local_workers=1, batch=1))
    res = runners.run_sweep(_config(), tmp_path / "s", runner)
    assert len(runner.killed) == 1 and runner.after and runner.after.isdisjoint(runner.killed)
    assert res.n_computed == 6
    assert res.table.equals(reference.table)
    assert (tmp_path / "s" / "summary.json").read_text() == (
        reference.directory / "summary.json"
    ).read_text()


def test_tasks_lost_too_often_stop_the_sweep_and_keep_what_is_finished(reference, tmp_path):
    import dask

    out = tmp_path / "s"
    with dask.config.set({"distributed.scheduler.allowed-failures": 0}):
        runner = _KillsEveryWorker(runners.DaskRunner(local_workers=1, batch=1))
        with pytest.raises(runners.WorkerLostError, match="lost with its worker too often"):
            runners.run_sweep(_config(), out, runner)
    assert len(list((out / "parts").glob("part-*.parquet"))) >= 1
    res = runners.run_sweep(_config(), out, runners.LocalRunner(workers=2))
    assert res.n_reused >= 1 and res.table.equals(reference.table)


@pytest.fixture()
def silent_server():
    """A TCP server on loopback that accepts connections and never says a word."""
    server = socket.create_server(("127.0.0.1", 0))
    held = []

    def accept():
        while True:
            try:
                held.append(server.accept()[0])
            except OSError:
                return

    threading.Thread(target=accept, daemon=True).start()
    yield f"tcp://127.0.0.1:{server.getsockname()[1]}"
    server.close()
    for conn in held:
        conn.close()


def test_a_silent_server_is_no_scheduler_within_10_s(silent_server, tmp_path):
    t0 = time.perf_counter()
    with pytest.raises(InputError, match=f"scheduler {silent_server} is unreachable"):
        runners.run_sweep(_config(), tmp_path / "s", runners.DaskRunner(scheduler=silent_server))
    assert time.perf_counter() - t0 < 10.0
    assert not (tmp_path / "s").exists()
    t0 = time.perf_counter()
    res = CliRunner().invoke(
        app, ["sweep", "symmetric", "--scheduler", silent_server, "--out", str(tmp_path / "c")]
    )
    assert time.perf_counter() - t0 < 10.0
    assert res.exit_code == 2
    assert res.stderr.startswith(f"error: scheduler {silent_server} is unreachable")
    assert res.stderr.count("\n") == 1
    assert list(tmp_path.iterdir()) == []
