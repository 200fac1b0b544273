"""The SQLite results store: round trip, resume, refusals, corruption, the lock, export, SIGKILL."""

from __future__ import annotations

import csv
import json
import math
import os
import random
import signal
import socket
import sqlite3
import subprocess
import sys
import tempfile
import time
from pathlib import Path
from typing import Any

import numpy as np
import pytest
from experiment_fakes import FINGERPRINT, PLANNERS, fake_result
from hypothesis import given, settings
from hypothesis import strategies as st

from subsymbolic.errors import InputError
from subsymbolic.experiment.executors import run_pending
from subsymbolic.experiment.specs import RunSpec, experiment_specs
from subsymbolic.experiment.store import (
    DEFAULT_FILENAME,
    LOCK_FILENAME,
    DuplicateRunError,
    ResultsStore,
    acquire_lock,
)

FAKES = Path(__file__).with_name("experiment_fakes.py")


def results_for(n_tasks: int, n_runs: int, seed: int = 1234) -> list[dict[str, Any]]:
    return [fake_result(s, seed, PLANNERS) for s in experiment_specs(n_tasks, n_runs, PLANNERS)]


def canonical(results: list[dict[str, Any]]) -> str:
    """JSON text that tells ints and floats apart; NaN == NaN, and 0.0 == -0.0 as for floats.

    (SQLite keeps no sign of a zero REAL.)
    """

    def fix(v: Any) -> Any:
        if isinstance(v, float) and v == 0.0:
            return 0.0
        if isinstance(v, list):
            return [fix(x) for x in v]
        if isinstance(v, dict):
            return {k: fix(x) for k, x in v.items()}
        return v

    return json.dumps(fix(results), sort_keys=True)


def sort_key(r: dict[str, Any]) -> tuple[int, str, int]:
    return (r["task"], r["planner"], r["run"])


# -- round trip and resume ------------------------------------------------------------------------


def test_round_trip_ordered_by_key(tmp_path: Path) -> None:
    expected = results_for(2, 3)
    shuffled = expected[:]
    random.Random(0).shuffle(shuffled)
    with ResultsStore(tmp_path, FINGERPRINT, '{"a": 1}') as store:
        for r in shuffled:
            store.add(r)
        assert store.count() == len(expected)
        got = store.results()
    assert store.path == tmp_path / DEFAULT_FILENAME
    assert canonical(got) == canonical(sorted(expected, key=sort_key))
    # extra fields come back too
    assert all("start_pose" in r for r in got)


def test_numpy_values_nan_and_extra_fields_normalised(tmp_path: Path) -> None:
    spec = RunSpec(1, "rbf", 1)
    r = fake_result(spec, 1, PLANNERS)
    r.update(
        actions=np.int64(3),
        complete=np.bool_(r["complete"]),
        final_distance_m=float("nan"),
        sim_time_s=np.float32(2.5),
        wall_s=7,
        trajectory=np.zeros((2, 3)),
        actions_taken=np.array([0, 1, 2]),
        radii=(1, 2),
        note={"depth": np.int32(4)},
    )
    with ResultsStore(tmp_path, FINGERPRINT) as store:
        store.add(r)
        (got,) = store.results()
    assert got["actions"] == 3 and type(got["actions"]) is int
    assert got["complete"] is bool(r["complete"])
    assert math.isnan(got["final_distance_m"])
    assert got["sim_time_s"] == 2.5 and got["wall_s"] == 7.0 and type(got["wall_s"]) is float
    assert got["trajectory"] == [[0.0, 0.0, 0.0], [0.0, 0.0, 0.0]]
    assert got["actions_taken"] == [0, 1, 2] and got["radii"] == [1, 2]
    assert got["note"] == {"depth": 4}


finite_or_not = st.floats(allow_nan=True, allow_infinity=True, width=64)


@settings(max_examples=40, deadline=None)
@given(
    task=st.integers(1, 10_000),
    run=st.integers(1, 10_000),
    planner=st.sampled_from(PLANNERS),
    complete=st.booleans(),
    ints=st.lists(st.integers(0, 2**62), min_size=4, max_size=4),
    floats=st.lists(finite_or_not, min_size=4, max_size=4),
    trajectory=st.lists(st.lists(finite_or_not, min_size=3, max_size=3), max_size=5),
    taken=st.lists(st.integers(0, 3), max_size=8),
    radii=st.lists(st.integers(0, 30), max_size=8),
)
def test_round_trip_property(
    task: int,
    run: int,
    planner: str,
    complete: bool,
    ints: list[int],
    floats: list[float],
    trajectory: list[list[float]],
    taken: list[int],
    radii: list[int],
) -> None:
    r = {
        "task": task,
        "planner": planner,
        "run": run,
        "complete": complete,
        "reason": "goal" if complete else "timeout",
        "actions": ints[0],
        "guesses": ints[1],
        "plans": ints[2],
        "max_radius": ints[3],
        "sim_time_s": floats[0],
        "final_distance_m": floats[1],
        "final_heading_error_deg": floats[2],
        "wall_s": floats[3],
        "trajectory": trajectory,
        "actions_taken": taken,
        "radii": radii,
    }
    with tempfile.TemporaryDirectory() as d, ResultsStore(d, FINGERPRINT) as store:
        store.add(r)
        assert canonical(store.results()) == canonical([r])


def test_resume_semantics(tmp_path: Path) -> None:
    specs = experiment_specs(2, 2, PLANNERS)
    first, rest = specs[:5], specs[5:]
    with ResultsStore(tmp_path, FINGERPRINT) as store:
        for s in first:
            store.add(fake_result(s, 1, PLANNERS))
    with ResultsStore(tmp_path, FINGERPRINT) as store:
        assert store.completed_keys() == set(first)
        assert store.count() == 5
        for s in rest:
            store.add(fake_result(s, 1, PLANNERS))
        assert store.completed_keys() == set(specs)


def test_duplicate_refused_and_store_unchanged(tmp_path: Path) -> None:
    r = fake_result(RunSpec(1, "original", 1), 1, PLANNERS)
    with ResultsStore(tmp_path, FINGERPRINT) as store:
        store.add(r)
        changed = dict(r, actions=r["actions"] + 1)
        with pytest.raises(DuplicateRunError, match="t1-original-r01"):
            store.add(changed)
        assert store.count() == 1
        assert store.results()[0]["actions"] == r["actions"]
    with ResultsStore(tmp_path, FINGERPRINT) as store, pytest.raises(DuplicateRunError):
        store.add(r)


@pytest.mark.parametrize(
    ("change", "error"),
    [
        ({"reason": "lost"}, ValueError),
        ({"complete": True, "reason": "timeout"}, ValueError),
        ({"complete": 1}, TypeError),
        ({"actions": 2.5}, TypeError),
        ({"actions": -1}, ValueError),
        ({"sim_time_s": "fast"}, TypeError),
        ({"trajectory": [[0.0, 1.0]]}, TypeError),
        ({"radii": [0.5]}, TypeError),
        ({"task": 0}, ValueError),
        ({"extra": object()}, TypeError),
    ],
)
def test_malformed_result_refused(tmp_path: Path, change: dict[str, Any], error: type) -> None:
    r = fake_result(RunSpec(1, "rbf", 2), 1, PLANNERS)
    r.update(change)
    with ResultsStore(tmp_path, FINGERPRINT) as store:
        with pytest.raises(error):
            store.add(r)
        assert store.count() == 0


def test_missing_field_refused(tmp_path: Path) -> None:
    r = fake_result(RunSpec(1, "rbf", 2), 1, PLANNERS)
    del r["radii"]
    with ResultsStore(tmp_path, FINGERPRINT) as store, pytest.raises(ValueError, match="radii"):
        store.add(r)


# -- refusals: other configuration, corrupt files -------------------------------------------------


def test_fingerprint_mismatch_refused_and_untouched(tmp_path: Path) -> None:
    with ResultsStore(tmp_path, FINGERPRINT, '{"x": 1}') as store:
        store.add(fake_result(RunSpec(1, "rbf", 1), 1, PLANNERS))
    db = tmp_path / DEFAULT_FILENAME
    before, mtime = db.read_bytes(), db.stat().st_mtime_ns
    with pytest.raises(InputError, match="different configuration") as info:
        ResultsStore(tmp_path, "another-fingerprint", '{"x": 2}')
    assert info.value.path == str(db)
    assert db.read_bytes() == before
    assert db.stat().st_mtime_ns == mtime
    with ResultsStore(tmp_path, FINGERPRINT) as store:
        assert store.count() == 1
        assert store.config_json == '{"x": 1}'
        assert store.fingerprint == FINGERPRINT


def test_garbage_file_refused(tmp_path: Path) -> None:
    db = tmp_path / "results.sqlite"
    db.write_bytes(b"this is not an SQLite database at all\n" * 50)
    before = db.read_bytes()
    with pytest.raises(InputError) as info:
        ResultsStore(db, FINGERPRINT)
    assert info.value.path == str(db)
    assert db.read_bytes() == before


def test_truncated_database_refused(tmp_path: Path) -> None:
    with ResultsStore(tmp_path, FINGERPRINT) as store:
        for r in results_for(3, 6):
            store.add(r)
    db = tmp_path / DEFAULT_FILENAME
    con = sqlite3.connect(db)
    con.execute("PRAGMA wal_checkpoint(TRUNCATE)")
    con.close()
    data = db.read_bytes()
    assert len(data) > 8192
    db.write_bytes(data[: len(data) // 2])
    for wal in tmp_path.glob(f"{DEFAULT_FILENAME}-*"):
        wal.unlink()
    with pytest.raises(InputError, match="corrupt") as info:
        ResultsStore(db, FINGERPRINT)
    assert info.value.path == str(db)


def test_foreign_sqlite_file_refused(tmp_path: Path) -> None:
    db = tmp_path / "other.sqlite"
    con = sqlite3.connect(db)
    con.execute("CREATE TABLE things (a INTEGER)")
    con.commit()
    con.close()
    with pytest.raises(InputError, match="not a subsymbolic results store"):
        ResultsStore(db, FINGERPRINT)


def test_empty_file_becomes_a_store(tmp_path: Path) -> None:
    db = tmp_path / "results.sqlite"
    db.touch()
    with ResultsStore(db, FINGERPRINT) as store:
        store.add(fake_result(RunSpec(1, "rbf", 1), 1, PLANNERS))
        assert store.count() == 1


def test_read_only_store(tmp_path: Path) -> None:
    with ResultsStore(tmp_path, FINGERPRINT, "{}") as store:
        store.add(fake_result(RunSpec(2, "rbf", 1), 1, PLANNERS))
    with ResultsStore.open_readonly(tmp_path) as ro:
        assert ro.fingerprint == FINGERPRINT
        assert ro.meta["schema_version"] == "1"
        assert ro.count() == 1
        with pytest.raises(PermissionError):
            ro.add(fake_result(RunSpec(2, "rbf", 2), 1, PLANNERS))
    with pytest.raises(InputError, match="not found"):
        ResultsStore.open_readonly(tmp_path / "nowhere")


# -- export ---------------------------------------------------------------------------------------


def test_csv_export(tmp_path: Path) -> None:
    with ResultsStore(tmp_path, FINGERPRINT) as store:
        for r in results_for(1, 2):
            store.add(r)
        expected = store.results()
        out = store.to_csv(tmp_path / "out" / "results.csv")
    with out.open(newline="") as fh:
        rows = list(csv.DictReader(fh))
    assert list(rows[0])[:3] == ["task", "planner", "run"]
    assert "start_pose" in rows[0]
    assert len(rows) == len(expected)
    for row, r in zip(rows, expected, strict=True):
        assert int(row["task"]) == r["task"] and row["planner"] == r["planner"]
        assert row["complete"] == str(r["complete"])
        assert float(row["sim_time_s"]) == r["sim_time_s"]  # exact: repr round trip
        assert json.loads(row["trajectory"]) == r["trajectory"]
        assert json.loads(row["start_pose"]) == r["start_pose"]
    assert not list(out.parent.glob(".*.tmp"))


def test_parquet_export(tmp_path: Path) -> None:
    pq = pytest.importorskip("pyarrow.parquet")
    with ResultsStore(tmp_path, FINGERPRINT) as store:
        for r in results_for(1, 2):
            store.add(r)
        expected = store.results()
        out = store.to_parquet(tmp_path / "results.parquet")
    table = pq.read_table(out)
    assert table.schema.metadata[b"subsymbolic.fingerprint"] == FINGERPRINT.encode()
    assert str(table.schema.field("complete").type) == "bool"
    rows = table.to_pylist()
    for row, r in zip(rows, expected, strict=True):
        for name in ("task", "planner", "run", "complete", "reason", "actions", "wall_s"):
            assert row[name] == r[name]
        assert json.loads(row["trajectory"]) == r["trajectory"]
        assert json.loads(row["start_pose"]) == r["start_pose"]


def test_parquet_without_pyarrow(tmp_path: Path, monkeypatch: pytest.MonkeyPatch) -> None:
    monkeypatch.setitem(sys.modules, "pyarrow", None)
    monkeypatch.setitem(sys.modules, "pyarrow.parquet", None)
    with ResultsStore(tmp_path, FINGERPRINT) as store:
        with pytest.raises(InputError, match=r"subsymbolic\[parquet\]"):
            store.to_parquet(tmp_path / "results.parquet")
    assert not (tmp_path / "results.parquet").exists()


# -- the run-directory lock -----------------------------------------------------------------------


def dead_pid() -> int:
    proc = subprocess.run(
        [sys.executable, "-c", "import os; print(os.getpid())"],
        capture_output=True,
        text=True,
        check=True,
    )
    return int(proc.stdout)


def test_lock_contention_in_process(tmp_path: Path) -> None:
    with ResultsStore.lock(tmp_path) as lock:
        assert (tmp_path / LOCK_FILENAME).exists()
        with pytest.raises(InputError, match=f"PID {os.getpid()}"):
            acquire_lock(tmp_path)
        assert lock.held
    assert not (tmp_path / LOCK_FILENAME).exists()
    acquire_lock(tmp_path).release()


def test_lock_contention_across_processes(tmp_path: Path) -> None:
    code = (
        "import sys\n"
        "from subsymbolic.errors import InputError\n"
        "from subsymbolic.experiment.store import acquire_lock\n"
        "try:\n"
        "    acquire_lock(sys.argv[1])\n"
        "except InputError as e:\n"
        "    print(e); sys.exit(2)\n"
    )
    with acquire_lock(tmp_path):
        proc = subprocess.run(
            [sys.executable, "-c", code, str(tmp_path)], capture_output=True, text=True
        )
    assert proc.returncode == 2, proc.stderr
    assert f"PID {os.getpid()}" in proc.stdout
    assert "in use" in proc.stdout


def write_lock(run_dir: Path, **info: Any) -> Path:
    path = run_dir / LOCK_FILENAME
    path.write_text(json.dumps(info))
    return path


def test_stale_lock_of_dead_process_recovered(tmp_path: Path) -> None:
    pid = dead_pid()
    path = write_lock(tmp_path, pid=pid, host=socket.gethostname(), created_utc="then")
    with acquire_lock(tmp_path) as lock:
        info = json.loads(path.read_text())
        assert info["pid"] == os.getpid() == lock.pid
    assert not path.exists()


def test_stale_lock_with_reused_pid_recovered(tmp_path: Path) -> None:
    import psutil

    started = psutil.Process().create_time()
    write_lock(tmp_path, pid=os.getpid(), host=socket.gethostname(), process_start=started - 500)
    with acquire_lock(tmp_path) as lock:
        assert lock.held


def test_lock_from_other_host_refused(tmp_path: Path) -> None:
    write_lock(tmp_path, pid=dead_pid(), host="some-other-host.invalid")
    with pytest.raises(InputError, match="another host"):
        acquire_lock(tmp_path)


def test_unreadable_lock_refused(tmp_path: Path) -> None:
    (tmp_path / LOCK_FILENAME).write_bytes(b"\xff\xfe garbage")
    with pytest.raises(InputError, match="unreadable lock file") as info:
        acquire_lock(tmp_path)
    assert info.value.path == str(tmp_path / LOCK_FILENAME)


def test_release_leaves_a_lock_that_is_not_ours(tmp_path: Path) -> None:
    lock = acquire_lock(tmp_path)
    other = write_lock(tmp_path, pid=1, host="elsewhere.invalid")
    lock.release()
    assert other.exists()


# -- SIGKILL midway, then resume ------------------------------------------------------------------


def test_sigkill_midway_then_resume_runs_each_exactly_once(tmp_path: Path) -> None:
    n_tasks, n_runs = 3, 6
    specs = experiment_specs(n_tasks, n_runs, PLANNERS)
    total, gate_after = len(specs), 40
    killed_dir, clean_dir = tmp_path / "killed", tmp_path / "clean"
    proc = subprocess.Popen(
        [
            sys.executable,
            str(FAKES),
            str(killed_dir),
            str(n_tasks),
            str(n_runs),
            "0.02",
            str(gate_after),
        ],
        stdout=subprocess.PIPE,
        stderr=subprocess.PIPE,
    )
    try:
        deadline = time.monotonic() + 120  # a guard against hanging, not a timing assertion
        count = 0
        while count < 5 and proc.poll() is None and time.monotonic() < deadline:
            time.sleep(0.01)
            if (killed_dir / DEFAULT_FILENAME).exists():
                try:
                    with ResultsStore.open_readonly(killed_dir) as ro:
                        count = ro.count()
                except InputError:  # caught while the store is being created
                    count = 0
        assert proc.poll() is None, proc.stderr.read() if proc.stderr else ""
        os.kill(proc.pid, signal.SIGKILL)
    finally:
        proc.kill()
        proc.wait()
    assert proc.returncode == -signal.SIGKILL
    assert (killed_dir / LOCK_FILENAME).exists()  # left behind by the killed process

    with ResultsStore.open_readonly(killed_dir) as ro:
        done_before = ro.completed_keys()
    assert 5 <= len(done_before) <= gate_after < total
    assert done_before == set(specs[: len(done_before)])  # serial: a prefix of the order

    from experiment_fakes import experiment_payload, fake_run

    payload = experiment_payload(n_tasks, n_runs)
    with acquire_lock(killed_dir), ResultsStore(killed_dir, FINGERPRINT) as store:
        made = run_pending(fake_run, payload, specs, store, executor="serial")
        resumed = store.results()
        assert store.count() == total
    assert made == total - len(done_before)
    with ResultsStore(clean_dir, FINGERPRINT) as store:
        assert run_pending(fake_run, payload, specs, store, executor="serial") == total
        uninterrupted = store.results()
    assert canonical(resumed) == canonical(uninterrupted)
    assert len({(r["task"], r["planner"], r["run"]) for r in resumed}) == total


def test_path_may_be_a_new_run_directory(tmp_path: Path) -> None:
    with ResultsStore(tmp_path / "runs" / "new", FINGERPRINT) as store:
        assert store.path == tmp_path / "runs" / "new" / DEFAULT_FILENAME
    with ResultsStore(tmp_path / "elsewhere.db", FINGERPRINT) as store:
        assert store.path == tmp_path / "elsewhere.db"
    assert store.path.is_file()
