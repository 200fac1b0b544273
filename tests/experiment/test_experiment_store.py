"""The SQLite results store: round trip, resume, refusals, corruption, the lock, export, SIGKILL."""

from __future__ import annotations

import csv
import json
import math
import os
import random
import signal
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

from subsymbolic.config import ExperimentConfig
from subsymbolic.errors import InputError
from subsymbolic.experiment.executors import Execution, run_pending
from subsymbolic.experiment.layout import LOCK_FILE as LOCK_FILENAME
from subsymbolic.experiment.layout import RESULTS_FILE as DEFAULT_FILENAME
from subsymbolic.experiment.schema import COLUMNS, OPTIONAL_FIELDS, RESULT_FIELDS
from subsymbolic.experiment.specs import RunSpec, experiment_specs
from subsymbolic.experiment.store import DuplicateRunError, ResultsStore, acquire_lock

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


def test_plain_lists_are_stored_as_the_same_lists_in_other_forms() -> None:
    """A run's own result (plain lists of floats and ints) gives the cells that the same values
    in NumPy, tuple or integer form give; bools and short poses are refused either way."""
    from subsymbolic.experiment.schema import row_from_result

    r = fake_result(RunSpec(2, "rbf", 3), 1, PLANNERS)
    r["units"] = [3, 4, 4]
    other = dict(
        r,
        trajectory=np.array(r["trajectory"]),
        actions_taken=tuple(np.int64(a) for a in r["actions_taken"]),
        radii=np.array(r["radii"], dtype=np.int32),
        units=[np.int64(u) for u in r["units"]],
    )
    assert row_from_result(r) == row_from_result(other)
    whole = dict(r, trajectory=[[1, 2, 3], *r["trajectory"][1:]])  # ints are taken as floats
    assert row_from_result(whole)["trajectory"].startswith("[[1.0,2.0,3.0]")
    for change in ({"units": [1, True]}, {"radii": [False]}, {"trajectory": [[0.0, 1.0, True]]},
                   {"trajectory": [[0.0, 1.0]]}, {"trajectory": [[0.0, 1.0, "x"]]}):
        with pytest.raises(TypeError):
            row_from_result(dict(r, **change))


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


# -- the schema: typed columns from RunRecord, older stores brought up to date -------------------

#: The ``runs`` table as stores made earlier (same schema version) had it: ``goal_unit``,
#: ``start_unit``, ``reflexes``, the guess counts and ``units`` lived in the JSON ``extra``.
_OLDER_RUNS_TABLE = """
CREATE TABLE meta (key TEXT PRIMARY KEY, value TEXT NOT NULL);
CREATE TABLE runs (
    task INTEGER NOT NULL CHECK (task >= 1), planner TEXT NOT NULL,
    run INTEGER NOT NULL CHECK (run >= 1), complete INTEGER NOT NULL CHECK (complete IN (0, 1)),
    reason TEXT NOT NULL, actions INTEGER NOT NULL, sim_time_s REAL, final_distance_m REAL,
    final_heading_error_deg REAL, guesses INTEGER NOT NULL, plans INTEGER NOT NULL,
    max_radius INTEGER NOT NULL, wall_s REAL, trajectory TEXT NOT NULL,
    actions_taken TEXT NOT NULL, radii TEXT NOT NULL, extra TEXT NOT NULL DEFAULT '{}',
    committed_utc TEXT NOT NULL, PRIMARY KEY (task, planner, run)
);
"""


def _record_fields(r: dict[str, Any], i: int) -> dict[str, Any]:
    """``r`` with the optional RunRecord fields a real run records."""
    return {**r, "goal_unit": i + 3, "start_unit": i, "reflexes": i % 2, "guess_plans": i,
            "missing_paths": 1, "link_predictions": r["actions"], "link_matches": 0,
            "guess_link_matches": 0, "units": [i, i + 1]}


def _older_store(path: Path, results: list[dict[str, Any]]) -> Path:
    db = path / DEFAULT_FILENAME
    with sqlite3.connect(db) as conn:
        conn.executescript(_OLDER_RUNS_TABLE)
        conn.executemany("INSERT INTO meta VALUES (?, ?)",
                         [("schema_version", "1"), ("fingerprint", FINGERPRINT)])
        for r in results:
            extra = {k: v for k, v in r.items() if k not in RESULT_FIELDS}
            conn.execute(
                f"INSERT INTO runs ({', '.join(RESULT_FIELDS)}, extra, committed_utc) "
                f"VALUES ({', '.join('?' * (len(RESULT_FIELDS) + 2))})",
                [json.dumps(r[f]) if isinstance(r[f], list) else r[f] for f in RESULT_FIELDS]
                + [json.dumps(extra), "2026-12-16T12:00:00+00:00"],
            )
    conn.close()
    return db


def test_every_record_field_is_a_typed_column(tmp_path: Path) -> None:
    from dataclasses import fields

    from subsymbolic.agent import RunRecord

    names = [c.name for c in COLUMNS]
    assert names == ["task", "planner", "run", *[f.name for f in fields(RunRecord)][1:]]
    assert {"goal_unit", "start_unit", "reflexes", "units"} <= set(OPTIONAL_FIELDS)
    results = [_record_fields(r, i) for i, r in enumerate(results_for(1, 2))]
    with ResultsStore(tmp_path, FINGERPRINT) as store:
        for r in results:
            store.add(r)
        assert canonical(store.results()) == canonical(sorted(results, key=sort_key))
    with sqlite3.connect(tmp_path / DEFAULT_FILENAME) as conn:
        row = conn.execute("SELECT goal_unit, typeof(goal_unit), units, extra FROM runs "
                           "ORDER BY task, planner, run").fetchone()
    conn.close()
    first = sorted(results, key=sort_key)[0]
    units = json.dumps(first["units"], separators=(",", ":"))
    assert row[:3] == (first["goal_unit"], "integer", units)
    assert json.loads(row[3]) == {"start_pose": first["start_pose"]}  # only the unknown field


def test_exports_take_their_types_from_the_record(tmp_path: Path) -> None:
    pa = pytest.importorskip("pyarrow")
    import pyarrow.parquet as pq

    results = [_record_fields(r, i) for i, r in enumerate(results_for(1, 2))]
    with ResultsStore(tmp_path, FINGERPRINT) as store:
        for r in results:
            store.add(r)
        schema = pq.read_table(store.to_parquet(tmp_path / "r.parquet", ExperimentConfig())).schema
        text = store.to_csv(tmp_path / "r.csv", ExperimentConfig()).read_text()
    kinds = {c.name: c.kind for c in COLUMNS}
    want = {"int": pa.int64(), "float": pa.float64(), "bool": pa.bool_(), "str": pa.string(),
            "int_list": pa.string(), "trajectory": pa.string()}
    for name, kind in kinds.items():
        assert schema.field(name).type == want[kind], name
    header, first = text.splitlines()[:2]
    assert header.split(",")[: len(RESULT_FIELDS)] == list(RESULT_FIELDS)
    assert ",true," in first or ",false," in first  # booleans spelled as in every CSV written


@pytest.mark.parametrize("change", [{"goal_unit": "3"}, {"units": [1.5]}, {"reflexes": -1}])
def test_typed_optional_columns_refuse_bad_values(tmp_path: Path, change: dict[str, Any]) -> None:
    r = results_for(1, 1)[0]
    with ResultsStore(tmp_path, FINGERPRINT) as store:
        with pytest.raises((TypeError, ValueError), match=next(iter(change))):
            store.add({**r, **change})
        assert store.count() == 0


def test_a_store_without_the_newer_columns_reads_back_unchanged(tmp_path: Path) -> None:
    results = sorted((_record_fields(r, i) for i, r in enumerate(results_for(1, 2))),
                     key=sort_key)
    results[0] = {k: v for k, v in results[0].items() if k != "units"}  # one lacks a field
    db = _older_store(tmp_path, results)
    with ResultsStore.open_readonly(tmp_path) as store:  # read-only: nothing changes on disk
        assert canonical(store.results()) == canonical(results)
    with sqlite3.connect(db) as conn:
        assert "goal_unit" not in {r[1] for r in conn.execute("PRAGMA table_info(runs)")}
    conn.close()
    with ResultsStore(tmp_path, FINGERPRINT) as store:  # writable: columns added and filled
        assert canonical(store.results()) == canonical(results)
        store.add(_record_fields(results_for(2, 1)[-1], 9))
    with sqlite3.connect(db) as conn:
        got = conn.execute("SELECT goal_unit, units, extra FROM runs ORDER BY task, planner, run")
        rows = got.fetchall()
    conn.close()
    units = json.dumps(results[1]["units"], separators=(",", ":"))
    assert rows[0][1] is None and rows[1][:2] == (results[1]["goal_unit"], units)
    assert all(set(json.loads(extra)) == {"start_pose"} for *_, extra in rows)


# -- export ---------------------------------------------------------------------------------------


def test_csv_export(tmp_path: Path) -> None:
    with ResultsStore(tmp_path, FINGERPRINT) as store:
        for r in results_for(1, 2):
            store.add(r)
        expected = store.results()
        out = store.to_csv(tmp_path / "out" / "results.csv", ExperimentConfig())
    with out.open(newline="") as fh:
        rows = list(csv.DictReader(fh))
    assert list(rows[0])[:3] == ["task", "planner", "run"]
    assert "start_pose" in rows[0]
    assert len(rows) == len(expected)
    for row, r in zip(rows, expected, strict=True):
        assert int(row["task"]) == r["task"] and row["planner"] == r["planner"]
        assert row["complete"] == ("true" if r["complete"] else "false")  # one CSV spelling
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
        out = store.to_parquet(tmp_path / "results.parquet", ExperimentConfig())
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
            store.to_parquet(tmp_path / "results.parquet", ExperimentConfig())
    assert not (tmp_path / "results.parquet").exists()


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
        made = run_pending(fake_run, payload, specs, store, execution=Execution("serial"))
        resumed = store.results()
        assert store.count() == total
    assert made == total - len(done_before)
    with ResultsStore(clean_dir, FINGERPRINT) as store:
        assert run_pending(fake_run, payload, specs, store, execution=Execution("serial")) == total
        uninterrupted = store.results()
    assert canonical(resumed) == canonical(uninterrupted)
    assert len({(r["task"], r["planner"], r["run"]) for r in resumed}) == total


def test_a_writer_commits_without_waiting_for_the_disk_and_reads_back(tmp_path: Path) -> None:
    """WAL mode with synchronous=NORMAL: a commit is durable against a killed process (the
    SIGKILL test above) without an fsync per run; a closed store is one file again."""
    r = fake_result(RunSpec(1, "rbf", 1), 1, PLANNERS)
    with ResultsStore(tmp_path, FINGERPRINT) as store:
        conn = store._conn
        assert str(conn.execute("PRAGMA journal_mode").fetchone()[0]).lower() == "wal"
        assert conn.execute("PRAGMA synchronous").fetchone()[0] == 1  # NORMAL
        store.add(r)
    with ResultsStore.open_readonly(tmp_path) as store:
        assert canonical(store.results()) == canonical([r])
    assert sorted(p.name for p in tmp_path.iterdir()) == [DEFAULT_FILENAME]


def test_path_may_be_a_new_run_directory(tmp_path: Path) -> None:
    with ResultsStore(tmp_path / "runs" / "new", FINGERPRINT) as store:
        assert store.path == tmp_path / "runs" / "new" / DEFAULT_FILENAME
    with ResultsStore(tmp_path / "elsewhere.db", FINGERPRINT) as store:
        assert store.path == tmp_path / "elsewhere.db"
    assert store.path.is_file()


def test_a_store_whose_schema_does_not_decode_is_refused_by_readers_too(tmp_path: Path) -> None:
    # found by the byte-flip fuzzer: a damaged column declaration was refused when opened for
    # writing (the columns are read to bring them up to date) but read by export
    from cli_helpers import invoke_bad

    with ResultsStore(tmp_path, FINGERPRINT) as store:
        store.add(fake_result(RunSpec(1, "original", 1), 1, PLANNERS))
    db = tmp_path / "results.sqlite"
    raw = bytearray(db.read_bytes())
    at = raw.index(b"NOT NULL")
    raw[at + 2] = 0xFF  # "NO\xffNULL": the schema text is no longer UTF-8
    db.write_bytes(bytes(raw))
    with pytest.raises(InputError, match="results database"):
        ResultsStore.open_readonly(tmp_path).close()
    with pytest.raises(InputError, match="results database"):
        ResultsStore(tmp_path, FINGERPRINT).close()
    invoke_bad(["export", str(tmp_path), "--out", str(tmp_path / "x.csv")], "results database")
    assert not (tmp_path / "x.csv").exists()
