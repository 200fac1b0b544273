"""The results store of a run directory: an embedded SQLite database committed run by run.

An experiment writes each finished run into ``results.sqlite`` in one transaction, so a killed
experiment loses at most the runs that were still in flight, and a restarted one asks
:meth:`ResultsStore.completed_keys` what is already done and runs only the rest; no run is lost
or repeated (a second insert of the same ``(task, planner, run)`` is refused).

The database is in WAL mode (readers such as a report never block the writer) with
``synchronous=FULL``. A ``meta`` table holds the configuration fingerprint: a store is opened only
by the configuration that created it, so results of two configurations are never mixed.

Only one experiment may work in a run directory at a time: :func:`acquire_lock` (or
:meth:`ResultsStore.lock`) creates ``experiment.lock`` with the owner's PID and host, and a lock
left behind by a process that is gone (killed, crashed) is recovered automatically.
"""

from __future__ import annotations

import contextlib
import csv
import datetime as _dt
import errno
import io
import json
import math
import os
import socket
import sqlite3
import stat
import types
from collections.abc import Iterator, Mapping, Sequence
from pathlib import Path
from typing import Any, Final

import numpy as np

from subsymbolic.errors import InputError, SubsymbolicError
from subsymbolic.experiment.specs import RunSpec
from subsymbolic.io import atomic_write_bytes, atomic_write_text, file_kind

#: File name of the database inside a run directory.
DEFAULT_FILENAME: Final = "results.sqlite"
#: File name of the lock inside a run directory.
LOCK_FILENAME: Final = "experiment.lock"
#: Version of the database layout; a store with another version is refused.
SCHEMA_VERSION: Final = 1

#: Why a run ended.
REASONS: Final = ("goal", "no-plan", "timeout")

#: Integer-valued scalar fields of a run result (besides the key).
INT_FIELDS: Final = ("actions", "guesses", "plans", "max_radius")
#: Real-valued scalar fields of a run result (NaN allowed).
FLOAT_FIELDS: Final = ("sim_time_s", "final_distance_m", "final_heading_error_deg", "wall_s")
#: List-valued fields, stored as JSON text.
LIST_FIELDS: Final = ("trajectory", "actions_taken", "radii")
#: Optional field (and column) of a run: the content hash of the model that made it.
MODEL_HASH_FIELD: Final = "model_hash"
#: Optional non-negative counts of a run (kept in ``extra``, so exported as columns; absent in
#: stores made before runs recorded them): see :class:`subsymbolic.agent.RunRecord`.
COUNT_FIELDS: Final = (
    "guess_plans",
    "missing_paths",
    "link_predictions",
    "link_matches",
    "guess_link_matches",
)
#: Every field a run result must have, in column order.
RESULT_FIELDS: Final = (
    "task",
    "planner",
    "run",
    "complete",
    "reason",
    "actions",
    "sim_time_s",
    "final_distance_m",
    "final_heading_error_deg",
    "guesses",
    "plans",
    "max_radius",
    "wall_s",
    *LIST_FIELDS,
)

_SCHEMA: Final = """
CREATE TABLE meta (
    key   TEXT PRIMARY KEY,
    value TEXT NOT NULL
);
CREATE TABLE runs (
    task                    INTEGER NOT NULL CHECK (task >= 1),
    planner                 TEXT    NOT NULL,
    run                     INTEGER NOT NULL CHECK (run >= 1),
    complete                INTEGER NOT NULL CHECK (complete IN (0, 1)),
    reason                  TEXT    NOT NULL,
    actions                 INTEGER NOT NULL,
    sim_time_s              REAL,
    final_distance_m        REAL,
    final_heading_error_deg REAL,
    guesses                 INTEGER NOT NULL,
    plans                   INTEGER NOT NULL,
    max_radius              INTEGER NOT NULL,
    wall_s                  REAL,
    trajectory              TEXT    NOT NULL,
    actions_taken           TEXT    NOT NULL,
    radii                   TEXT    NOT NULL,
    model_hash              TEXT    NOT NULL DEFAULT '',
    extra                   TEXT    NOT NULL DEFAULT '{}',
    committed_utc           TEXT    NOT NULL,
    PRIMARY KEY (task, planner, run)
);
"""


class DuplicateRunError(SubsymbolicError, ValueError):
    """A run that is already in the store was added again (runs are never repeated)."""


def _utc_now() -> str:
    return _dt.datetime.now(_dt.UTC).isoformat(timespec="seconds")


def _plain(value: Any) -> Any:
    """NumPy scalars and arrays (also nested in lists, tuples, dicts) as plain Python values."""
    if isinstance(value, np.ndarray):
        return _plain(value.tolist())
    if isinstance(value, np.generic):
        return value.item()
    if isinstance(value, list | tuple):
        return [_plain(v) for v in value]
    if isinstance(value, dict):
        return {str(k): _plain(v) for k, v in value.items()}
    return value


def _dumps(value: Any) -> str:
    return json.dumps(value, separators=(",", ":"), allow_nan=True)


def _as_int(key: str, name: str, value: Any, minimum: int) -> int:
    if isinstance(value, bool | np.bool_) or not isinstance(value, int | np.integer):
        raise TypeError(f"run {key}: field {name!r} must be an int, got {type(value).__name__}")
    if value < minimum:
        raise ValueError(f"run {key}: field {name!r} must be at least {minimum}, got {value}")
    return int(value)


def _as_float(key: str, name: str, value: Any) -> float:
    if isinstance(value, bool | np.bool_) or not isinstance(value, int | float | np.number):
        raise TypeError(f"run {key}: field {name!r} must be a number, got {type(value).__name__}")
    return float(value)


def _int_list(key: str, name: str, value: Any) -> list[int]:
    items = _plain(value)
    if not isinstance(items, list) or not all(
        isinstance(v, int) and not isinstance(v, bool) for v in items
    ):
        raise TypeError(f"run {key}: field {name!r} must be a list of ints")
    return items


def _trajectory(key: str, value: Any) -> list[list[float]]:
    items = _plain(value)
    ok = isinstance(items, list) and all(
        isinstance(p, list)
        and len(p) == 3
        and all(isinstance(c, int | float) and not isinstance(c, bool) for c in p)
        for p in items
    )
    if not ok:
        raise TypeError(f"run {key}: field 'trajectory' must be a list of [x, y, heading]")
    return [[float(c) for c in p] for p in items]


def _row_from_result(result: Mapping[str, Any]) -> dict[str, Any]:
    """Validate a run result and turn it into column values."""
    missing = [f for f in RESULT_FIELDS if f not in result]
    label = "?"
    with contextlib.suppress(Exception):
        label = RunSpec(result["task"], result["planner"], result["run"]).key
    if missing:
        raise ValueError(f"run {label}: result lacks the fields {missing}")
    spec = RunSpec(result["task"], result["planner"], result["run"])
    key = spec.key
    complete = result["complete"]
    if not isinstance(complete, bool | np.bool_):
        raise TypeError(f"run {key}: field 'complete' must be a bool")
    reason = result["reason"]
    if reason not in REASONS:
        raise ValueError(f"run {key}: reason must be one of {REASONS}, got {reason!r}")
    if bool(complete) != (reason == "goal"):
        raise ValueError(f"run {key}: complete={bool(complete)} contradicts reason={reason!r}")
    row: dict[str, Any] = {
        "task": spec.task,
        "planner": spec.planner,
        "run": spec.run,
        "complete": int(bool(complete)),
        "reason": reason,
    }
    for name in INT_FIELDS:
        row[name] = _as_int(key, name, result[name], 0)
    for name in FLOAT_FIELDS:
        row[name] = _as_float(key, name, result[name])
    row["trajectory"] = _dumps(_trajectory(key, result["trajectory"]))
    row["actions_taken"] = _dumps(_int_list(key, "actions_taken", result["actions_taken"]))
    row["radii"] = _dumps(_int_list(key, "radii", result["radii"]))
    model_hash = result.get(MODEL_HASH_FIELD, "")
    if not isinstance(model_hash, str):
        raise TypeError(f"run {key}: field {MODEL_HASH_FIELD!r} must be a string")
    row[MODEL_HASH_FIELD] = model_hash
    for name in COUNT_FIELDS:
        if name in result:
            _as_int(key, name, result[name], 0)
    extra = {
        k: _plain(v)
        for k, v in result.items()
        if k not in RESULT_FIELDS and k != MODEL_HASH_FIELD
    }
    try:
        row["extra"] = _dumps(extra)
    except (TypeError, ValueError) as e:
        raise TypeError(f"run {key}: extra fields are not JSON-serialisable ({e})") from None
    return row


def _result_from_row(row: sqlite3.Row) -> dict[str, Any]:
    """A stored row as a run result, checked as :meth:`ResultsStore.add` checks one.

    A row that ``add`` could not have written (edited or forged) raises ``TypeError``,
    ``ValueError`` or ``IndexError`` (a missing column).
    """
    complete = row["complete"]
    if isinstance(complete, bool) or not isinstance(complete, int) or complete not in (0, 1):
        raise TypeError(f"field 'complete' must be 0 or 1, got {complete!r}")
    out: dict[str, Any] = {
        "task": row["task"],
        "planner": row["planner"],
        "run": row["run"],
        "complete": bool(complete),
        "reason": row["reason"],
    }
    for name in INT_FIELDS:
        out[name] = row[name]
    for name in FLOAT_FIELDS:
        # SQLite stores NaN as NULL; give it back as NaN.
        value = row[name]
        out[name] = math.nan if value is None else value
        if isinstance(value, int) and not isinstance(value, bool):
            out[name] = float(value)
    for name in LIST_FIELDS:
        out[name] = json.loads(row[name])
    extra = json.loads(row["extra"])
    if not isinstance(extra, dict) or not set(extra).isdisjoint((*RESULT_FIELDS, MODEL_HASH_FIELD)):
        raise ValueError("column 'extra' must be a JSON object of further fields only")
    out.update(extra)
    if MODEL_HASH_FIELD in row.keys() and row[MODEL_HASH_FIELD]:
        out[MODEL_HASH_FIELD] = row[MODEL_HASH_FIELD]
    _row_from_result(out)
    return out


def _db_path(path: str | os.PathLike[str]) -> Path:
    """The database file of ``path``: itself, or ``results.sqlite`` inside a run directory."""
    p = Path(path)
    kind = file_kind(p)  # (an inaccessible path is an InputError, not an OSError)
    if kind == "directory" or (kind == "missing" and not p.suffix):
        return p / DEFAULT_FILENAME
    return p


class ResultsStore:
    """The SQLite results database of one run directory.

    Parameters
    ----------
    path
        The database file, or a run directory (then ``path / "results.sqlite"``): an existing
        directory, or a missing path without a file suffix. Created, with its folders, if
        missing.
    fingerprint
        The configuration fingerprint (:meth:`subsymbolic.config.Config.fingerprint`). A new store
        records it; an existing store with another fingerprint is refused with
        :class:`~subsymbolic.errors.InputError` and left untouched.
    config_json
        The resolved configuration as JSON, recorded in a new store for reference.

    Raises
    ------
    InputError
        If the file is not a results database, is corrupt, has another schema version, or belongs
        to a different configuration.

    Examples
    --------
    >>> import tempfile
    >>> d = tempfile.mkdtemp()
    >>> with ResultsStore(d, fingerprint="abc123") as store:
    ...     store.count()
    0
    """

    def __init__(
        self,
        path: str | os.PathLike[str],
        fingerprint: str,
        config_json: str | None = None,
    ) -> None:
        if not isinstance(fingerprint, str) or not fingerprint:
            raise ValueError("fingerprint must be a non-empty string")
        p = _db_path(path)
        self.path: Path = p
        self.readonly: bool = False
        if p.is_symlink() and file_kind(p) == "missing":
            # SQLite would create the database wherever the link points, outside the run directory
            raise InputError("results store is a dangling symbolic link; remove it", p)
        meta = self._inspect(p) if p.exists() else None
        if meta is not None:
            stored = meta.get("fingerprint")
            if stored != fingerprint:
                raise InputError(
                    "run directory belongs to a different configuration (fingerprint "
                    f"{stored} in the store, {fingerprint} now); use a new run directory "
                    "or the original configuration",
                    p,
                )
        else:
            p.parent.mkdir(parents=True, exist_ok=True)
        self._conn = self._connect(p, readonly=False)
        try:
            if meta is None:
                self._create(fingerprint, config_json)
                meta = self._read_meta(self._conn)
        except BaseException:
            self._conn.close()
            raise
        self._meta: dict[str, str] = meta
        self._model_hash: str | None = None
        self._add_model_hash_column()

    def _add_model_hash_column(self) -> None:
        """Give a store made before runs recorded their model the (empty) ``model_hash`` column."""
        columns = {str(r[1]) for r in self._query("PRAGMA table_info(runs)")}
        if MODEL_HASH_FIELD not in columns:
            with self._transaction() as conn:
                conn.execute(
                    f"ALTER TABLE runs ADD COLUMN {MODEL_HASH_FIELD} TEXT NOT NULL DEFAULT ''"
                )

    # -- opening -------------------------------------------------------------------------------

    @classmethod
    def open_readonly(cls, path: str | os.PathLike[str]) -> ResultsStore:
        """Open an existing store for reading only, whatever its fingerprint (for reports).

        Examples
        --------
        >>> import tempfile
        >>> d = tempfile.mkdtemp()
        >>> ResultsStore(d, fingerprint="abc123").close()
        >>> with ResultsStore.open_readonly(d) as store:
        ...     store.fingerprint
        'abc123'
        """
        p = _db_path(path)
        if not p.exists():
            raise InputError("results store not found", p)
        cls._recover_wal(p)
        meta = cls._inspect(p)
        if meta is None:
            raise InputError("empty file, not a results store", p)
        self = cls.__new__(cls)
        self.path = p
        self.readonly = True
        self._conn = cls._connect(p, readonly=True)
        self._meta = meta
        self._model_hash = None
        return self

    @staticmethod
    def _recover_wal(path: Path) -> None:
        """Replay a write-ahead log left by a killed writer before reading only.

        A read-only connection trusts the shared-memory index the dead writer left, which can lag
        behind the log's last committed run; an ordinary connection rebuilds the index from the
        log. (Nothing is recovered where the files are not writable.)
        """
        wal = path.with_name(path.name + "-wal")
        if not (wal.exists() and os.access(path, os.W_OK) and os.access(path.parent, os.W_OK)):
            return
        try:
            with contextlib.closing(sqlite3.connect(path, timeout=10)) as conn:
                conn.execute("SELECT count(*) FROM sqlite_master").fetchone()
        except sqlite3.DatabaseError:
            return  # _inspect reports what is wrong with the file

    @staticmethod
    def _connect(path: Path, readonly: bool) -> sqlite3.Connection:
        try:
            if readonly:
                conn = sqlite3.connect(f"{path.resolve().as_uri()}?mode=ro", uri=True)
            else:
                conn = sqlite3.connect(path, isolation_level=None)
            conn.row_factory = sqlite3.Row
            conn.execute("PRAGMA busy_timeout = 10000")
            if not readonly:
                mode = conn.execute("PRAGMA journal_mode = WAL").fetchone()[0]
                if str(mode).lower() != "wal":  # pragma: no cover - e.g. some network file systems
                    conn.execute("PRAGMA journal_mode = DELETE")
                conn.execute("PRAGMA synchronous = FULL")
        except sqlite3.DatabaseError as e:
            raise InputError(f"cannot open the results database ({e})", path) from None
        return conn

    @classmethod
    def _inspect(cls, path: Path) -> dict[str, str] | None:
        """Check an existing file read-only; its meta table, or None for an empty database."""
        if not path.is_file():
            raise InputError("results store path exists but is not a regular file", path)
        conn = cls._connect(path, readonly=True)
        try:
            check = conn.execute("PRAGMA quick_check").fetchone()[0]
            if check != "ok":
                raise InputError(f"results database is corrupt ({check})", path)
            tables = {
                r[0] for r in conn.execute("SELECT name FROM sqlite_master WHERE type='table'")
            }
            if not tables:
                return None
            if not {"meta", "runs"} <= tables:
                raise InputError("an SQLite file, but not a subsymbolic results store", path)
            meta = cls._read_meta(conn)
        except sqlite3.DatabaseError as e:
            raise InputError(f"corrupt or not a results database ({e})", path) from None
        finally:
            conn.close()
        version = meta.get("schema_version")
        if version != str(SCHEMA_VERSION):
            raise InputError(
                f"results store has schema version {version}, this version reads {SCHEMA_VERSION}",
                path,
            )
        if "fingerprint" not in meta:
            raise InputError("results store lacks its configuration fingerprint", path)
        return meta

    @staticmethod
    def _read_meta(conn: sqlite3.Connection) -> dict[str, str]:
        return {str(r[0]): str(r[1]) for r in conn.execute("SELECT key, value FROM meta")}

    def _create(self, fingerprint: str, config_json: str | None) -> None:
        from subsymbolic import __version__

        meta = {
            "schema_version": str(SCHEMA_VERSION),
            "fingerprint": fingerprint,
            "created_utc": _utc_now(),
            "package_version": __version__,
        }
        if config_json is not None:
            meta["config_json"] = config_json
        with self._transaction() as conn:
            for statement in _SCHEMA.split(";"):
                if statement.strip():
                    conn.execute(statement)
            conn.executemany("INSERT INTO meta (key, value) VALUES (?, ?)", meta.items())

    @contextlib.contextmanager
    def _transaction(self) -> Iterator[sqlite3.Connection]:
        conn = self._conn
        try:
            conn.execute("BEGIN IMMEDIATE")
            try:
                yield conn
            except BaseException:
                conn.execute("ROLLBACK")
                raise
            conn.execute("COMMIT")
        except sqlite3.IntegrityError:
            raise
        except sqlite3.DatabaseError as e:
            raise InputError(f"results database error ({e})", self.path) from None

    # -- properties ----------------------------------------------------------------------------

    @property
    def fingerprint(self) -> str:
        """The configuration fingerprint the store belongs to."""
        return self._meta["fingerprint"]

    @property
    def config_json(self) -> str | None:
        """The configuration JSON recorded when the store was created, if any."""
        return self._meta.get("config_json")

    @property
    def meta(self) -> dict[str, str]:
        """A copy of the ``meta`` table (schema version, fingerprint, creation time, ...)."""
        return dict(self._meta)

    # -- writing and reading -------------------------------------------------------------------

    def add(self, result: Mapping[str, Any]) -> None:
        """Commit one run result (one transaction).

        Parameters
        ----------
        result
            A run result dict with at least the fields of :data:`RESULT_FIELDS`; further
            JSON-serialisable fields are kept and returned by :meth:`results`.

        Raises
        ------
        DuplicateRunError
            If a run with the same ``(task, planner, run)`` is already stored.
        TypeError, ValueError
            If the result lacks a field or a field has the wrong type.

        Examples
        --------
        >>> import tempfile
        >>> store = ResultsStore(tempfile.mkdtemp(), fingerprint="abc123")
        >>> store.add({"task": 1, "planner": "rbf", "run": 1, "complete": True, "reason": "goal",
        ...            "actions": 3, "sim_time_s": 9.5, "final_distance_m": 0.1,
        ...            "final_heading_error_deg": 4.0, "guesses": 1, "plans": 3, "max_radius": 0,
        ...            "wall_s": 0.2, "trajectory": [[0.0, 0.0, 0.0]], "actions_taken": [0, 2, 0],
        ...            "radii": []})
        >>> sorted(s.key for s in store.completed_keys())
        ['t1-rbf-r01']
        """
        self._writable()
        row = _row_from_result(result)
        if not row[MODEL_HASH_FIELD] and self._model_hash is not None:
            row[MODEL_HASH_FIELD] = self._model_hash
        row["committed_utc"] = _utc_now()
        columns = ", ".join(row)
        marks = ", ".join("?" for _ in row)
        try:
            with self._transaction() as conn:
                conn.execute(f"INSERT INTO runs ({columns}) VALUES ({marks})", tuple(row.values()))
        except sqlite3.IntegrityError:
            key = RunSpec(row["task"], row["planner"], row["run"]).key
            raise DuplicateRunError(
                f"run {key} is already in the results store {self.path}; runs are never repeated"
            ) from None

    @property
    def model_hash(self) -> str | None:
        """The content hash of the model the store's runs were made with (None if unrecorded)."""
        return self._meta.get(MODEL_HASH_FIELD)

    def bind_model(self, model_hash: str) -> None:
        """Record the model the coming runs use; refuse a model other than the recorded one.

        The first call on a store records ``model_hash`` (its ``meta`` table); later calls, in
        this or a resumed experiment, must give the same hash, and every run added is stored
        with it. So runs of two different models are never mixed in one store.

        Raises
        ------
        InputError
            If the store's runs were made with another model; nothing is changed.

        Examples
        --------
        >>> import tempfile
        >>> d = tempfile.mkdtemp()
        >>> with ResultsStore(d, fingerprint="f") as store:
        ...     store.bind_model("a" * 64)
        >>> with ResultsStore(d, fingerprint="f") as store:
        ...     store.bind_model("b" * 64)
        Traceback (most recent call last):
        ...
        subsymbolic.errors.InputError: ...
        """
        self._writable()
        if not isinstance(model_hash, str) or not model_hash:
            raise ValueError("model_hash must be a non-empty string")
        stored = self._meta.get(MODEL_HASH_FIELD)
        if stored is not None and stored != model_hash:
            raise InputError(
                f"the runs stored here were made with another model (content hash "
                f"{stored[:12]}..., the run directory's model now {model_hash[:12]}...); the "
                "model directory was replaced: put the original back or use a new run directory",
                self.path,
            )
        if stored is None:
            with self._transaction() as conn:
                conn.execute(
                    "INSERT INTO meta (key, value) VALUES (?, ?)", (MODEL_HASH_FIELD, model_hash)
                )
            self._meta[MODEL_HASH_FIELD] = model_hash
        self._model_hash = model_hash

    def _writable(self) -> None:
        if self.readonly:
            raise PermissionError(f"results store {self.path} was opened read-only")

    def _query(self, sql: str, params: Sequence[Any] = ()) -> list[sqlite3.Row]:
        try:
            return list(self._conn.execute(sql, params))
        except sqlite3.DatabaseError as e:
            raise InputError(f"cannot read the results database ({e})", self.path) from None

    def completed_keys(self) -> set[RunSpec]:
        """The runs already stored."""
        rows = self._query("SELECT task, planner, run FROM runs")
        try:
            return {RunSpec(r[0], r[1], r[2]) for r in rows}
        except (TypeError, ValueError) as e:
            raise InputError(f"malformed run in the results database ({e})", self.path) from None

    def count(self) -> int:
        """Number of stored runs."""
        return int(self._query("SELECT COUNT(*) FROM runs")[0][0])

    def total(self, field: str) -> float:
        """Sum of a numeric field over the stored runs (NaN/NULL count as 0), without reading them.

        Examples
        --------
        >>> import tempfile
        >>> with ResultsStore(tempfile.mkdtemp(), fingerprint="f") as store:
        ...     store.total("sim_time_s")
        0.0
        """
        if field not in (*INT_FIELDS, *FLOAT_FIELDS):
            raise ValueError(f"not a numeric field: {field!r}")
        return float(self._query(f"SELECT TOTAL({field}) FROM runs")[0][0])

    def results(self) -> list[dict[str, Any]]:
        """All stored results as dicts, ordered by ``(task, planner, run)``."""
        rows = self._query("SELECT * FROM runs ORDER BY task, planner, run")
        results = []
        for i, row in enumerate(rows, start=1):
            try:
                results.append(_result_from_row(row))
            except (TypeError, ValueError, IndexError, OverflowError, RecursionError) as e:
                raise InputError(
                    f"malformed run in the results database (row {i}: {type(e).__name__}: {e})",
                    self.path,
                ) from None
        return results

    # -- export --------------------------------------------------------------------------------

    def _export_columns(self, results: list[dict[str, Any]]) -> list[str]:
        extras = sorted({k for r in results for k in r} - set(RESULT_FIELDS))
        return [*RESULT_FIELDS, *extras]

    def to_csv(self, path: str | os.PathLike[str]) -> Path:
        """Export all results to CSV (atomically); list and dict fields as JSON text.

        Examples
        --------
        >>> import tempfile, pathlib
        >>> d = pathlib.Path(tempfile.mkdtemp())
        >>> with ResultsStore(d, fingerprint="abc123") as store:
        ...     out = store.to_csv(d / "results.csv")
        >>> out.read_text().split(",")[:3]
        ['task', 'planner', 'run']
        """
        results = self.results()
        columns = self._export_columns(results)
        buf = io.StringIO()
        writer = csv.writer(buf, lineterminator="\n")
        writer.writerow(columns)
        for r in results:
            cells = []
            for c in columns:
                v = r.get(c)
                if isinstance(v, list | dict):
                    v = _dumps(v)
                elif v is None:
                    v = ""
                elif isinstance(v, float):
                    v = repr(v)
                cells.append(v)
            writer.writerow(cells)
        return atomic_write_text(path, buf.getvalue())

    def to_parquet(self, path: str | os.PathLike[str]) -> Path:
        """Export all results to Parquet (atomically); list and dict fields as JSON strings.

        Needs ``pyarrow`` (the ``parquet`` extra). The configuration fingerprint is stored in the
        file's schema metadata under ``subsymbolic.fingerprint``.

        Examples
        --------
        >>> import tempfile, pathlib
        >>> d = pathlib.Path(tempfile.mkdtemp())
        >>> with ResultsStore(d, fingerprint="abc123") as store:
        ...     store.to_parquet(d / "results.parquet").name
        'results.parquet'
        """
        try:
            import pyarrow as pa
            import pyarrow.parquet as pq
        except ImportError:
            raise InputError(
                "Parquet export needs pyarrow: pip install 'subsymbolic[parquet]'", path
            ) from None
        results = self.results()
        columns = self._export_columns(results)
        types_: dict[str, Any] = {
            "task": pa.int64(),
            "planner": pa.string(),
            "run": pa.int64(),
            "complete": pa.bool_(),
            "reason": pa.string(),
            **{n: pa.int64() for n in INT_FIELDS},
            **{n: pa.float64() for n in FLOAT_FIELDS},
            **{n: pa.string() for n in LIST_FIELDS},
        }
        arrays = []
        for c in columns:
            values = [r.get(c) for r in results]
            if c in LIST_FIELDS:
                arrays.append(pa.array([_dumps(v) for v in values], type=pa.string()))
            elif c in types_:
                arrays.append(pa.array(values, type=types_[c]))
            elif any(isinstance(v, list | dict) for v in values):
                arrays.append(
                    pa.array([None if v is None else _dumps(v) for v in values], pa.string())
                )
            else:
                try:
                    arrays.append(pa.array(values))
                except (pa.ArrowInvalid, pa.ArrowTypeError):
                    arrays.append(
                        pa.array([None if v is None else _dumps(v) for v in values], pa.string())
                    )
        table = pa.Table.from_arrays(arrays, names=columns)
        table = table.replace_schema_metadata({"subsymbolic.fingerprint": self.fingerprint})
        sink = pa.BufferOutputStream()
        pq.write_table(table, sink)
        return atomic_write_bytes(path, sink.getvalue().to_pybytes())

    # -- life cycle ----------------------------------------------------------------------------

    def close(self) -> None:
        """Close the database connection (idempotent)."""
        conn = getattr(self, "_conn", None)
        if conn is not None:
            if not getattr(self, "readonly", False):
                # back to a rollback journal: the write-ahead log is merged and its -wal / -shm
                # files removed, so a finished store is one file (the next writer turns WAL on)
                with contextlib.suppress(sqlite3.DatabaseError):
                    conn.execute("PRAGMA journal_mode = DELETE")
            conn.close()
            self._conn = None  # type: ignore[assignment]

    def __enter__(self) -> ResultsStore:
        return self

    def __exit__(
        self,
        exc_type: type[BaseException] | None,
        exc: BaseException | None,
        tb: types.TracebackType | None,
    ) -> None:
        self.close()

    def __repr__(self) -> str:
        mode = "read-only" if self.readonly else "read-write"
        return f"ResultsStore({str(self.path)!r}, fingerprint={self.fingerprint!r}, {mode})"

    @staticmethod
    def lock(run_dir: str | os.PathLike[str]) -> RunDirLock:
        """Lock ``run_dir`` for one experiment; use as a context manager.

        Same as :func:`acquire_lock`.

        Examples
        --------
        >>> import tempfile
        >>> d = tempfile.mkdtemp()
        >>> with ResultsStore.lock(d) as lock:
        ...     lock.pid == os.getpid()
        True
        """
        return acquire_lock(run_dir)


# -- the run-directory lock -----------------------------------------------------------------------


def _process_start_time(pid: int) -> float | None:
    """Start time of a live process on this host, or None if there is no such live process."""
    import psutil

    try:
        proc = psutil.Process(pid)
        if proc.status() == psutil.STATUS_ZOMBIE:
            return None
        return float(proc.create_time())
    except (psutil.NoSuchProcess, psutil.ZombieProcess):
        return None
    except psutil.AccessDenied:  # pragma: no cover - alive, but another user's
        return math.inf


class RunDirLock:
    """An exclusive lock on a run directory, held through the file ``experiment.lock``.

    Made by :func:`acquire_lock`; released by :meth:`release` or at the end of a ``with`` block.
    """

    def __init__(self, path: Path, pid: int, host: str) -> None:
        self.path = path
        self.pid = pid
        self.host = host
        self.held = True

    def release(self) -> None:
        """Remove the lock file if it is still ours (idempotent)."""
        if not self.held:
            return
        self.held = False
        info = _read_lock(self.path)
        if info is not None and info.get("pid") == self.pid and info.get("host") == self.host:
            with contextlib.suppress(FileNotFoundError):
                self.path.unlink()
            # leave no guard file behind (taken, so no one is between its checks)
            with contextlib.suppress(InputError, OSError), _guard(self.path.parent, remove=True):
                pass

    def __enter__(self) -> RunDirLock:
        return self

    def __exit__(
        self,
        exc_type: type[BaseException] | None,
        exc: BaseException | None,
        tb: types.TracebackType | None,
    ) -> None:
        self.release()

    def __repr__(self) -> str:
        return f"RunDirLock({str(self.path)!r}, pid={self.pid}, host={self.host!r})"


#: Largest lock file read (bytes): a lock is a short JSON object.
_MAX_LOCK_BYTES: Final = 4096


def _read_lock(path: Path) -> dict[str, Any] | None:
    """The lock file's content; None if it is missing; ``{}`` if it is unreadable.

    The lock is opened without following a symbolic link and without blocking (a FIFO), and
    only a regular file of at most 4 KiB is read: a link to an endless device or a FIFO in its
    place is "unreadable", never read or waited on.
    """
    flags = os.O_RDONLY | os.O_NONBLOCK | getattr(os, "O_NOFOLLOW", 0)
    try:
        fd = os.open(path, flags)
    except FileNotFoundError:
        return None
    except OSError:
        return {}
    try:
        if not stat.S_ISREG(os.fstat(fd).st_mode):
            return {}
        data = os.read(fd, _MAX_LOCK_BYTES + 1)
    except OSError:
        return {}
    finally:
        os.close(fd)
    if len(data) > _MAX_LOCK_BYTES:
        return {}
    try:
        info = json.loads(data.decode("utf-8"))
    except (UnicodeDecodeError, ValueError, RecursionError):
        return {}
    return info if isinstance(info, dict) else {}


def lock_holder(path: str | os.PathLike[str]) -> dict[str, Any] | None:
    """Who holds the lock file ``path``: its content, ``{}`` if unreadable, None if free.

    A lock left by a process that no longer runs on this host counts as free.

    Examples
    --------
    >>> import tempfile
    >>> d = tempfile.mkdtemp()
    >>> with acquire_lock(d):
    ...     lock_holder(Path(d) / LOCK_FILENAME)["pid"] == os.getpid()
    True
    >>> lock_holder(Path(d) / LOCK_FILENAME) is None
    True
    """
    info = _read_lock(Path(path))
    if info is None or (info and _is_stale(info, socket.gethostname())):
        return None
    return info


@contextlib.contextmanager
def _guard(run_dir: Path, remove: bool = False) -> Iterator[None]:
    """Serialise lock acquisition between processes (so two never both recover a stale lock).

    With ``remove`` the guard file is deleted while still held (the releasing experiment tidies
    up). A process that was waiting on a deleted guard notices that the path no longer names the
    file it holds and takes the guard again, so two processes never hold it at once.
    """
    try:
        import fcntl
    except ImportError:  # pragma: no cover - Windows: O_EXCL alone
        yield
        return
    guard = run_dir / f".{LOCK_FILENAME}.guard"
    for _ in range(100):
        with _guard_once(fcntl, guard) as current:
            if not current:
                continue  # deleted (and perhaps made anew) while we waited: take it again
            try:
                yield
            finally:
                if remove:
                    with contextlib.suppress(OSError):
                        guard.unlink()
            return
    raise InputError("the lock guard keeps being replaced; is another program deleting it?", guard)


@contextlib.contextmanager
def _guard_once(fcntl: Any, guard: Path) -> Iterator[bool]:
    """Open and flock ``guard``; yields whether the path still names the file locked."""
    flags = os.O_CREAT | os.O_RDWR | os.O_NONBLOCK | getattr(os, "O_NOFOLLOW", 0)
    try:
        fd = os.open(guard, flags, 0o644)
    except OSError as e:
        from subsymbolic.outputs import os_error_message, write_error

        if e.errno in (errno.EISDIR, errno.ELOOP, errno.ENXIO, errno.EEXIST):
            raise InputError(
                f"the lock guard is in the way ({os_error_message(e)}); remove it if no "
                "experiment is running in this run directory",
                guard,
            ) from None
        raise write_error(e, guard, "cannot create the lock guard") from None
    try:
        if not stat.S_ISREG(os.fstat(fd).st_mode):
            raise InputError(
                "the lock guard is not a regular file; remove it if no experiment is running in "
                "this run directory",
                guard,
            )
        fcntl.flock(fd, fcntl.LOCK_EX)
        try:
            now = os.stat(guard, follow_symlinks=False)
        except FileNotFoundError:
            now = None
        held = os.fstat(fd)
        yield now is not None and (now.st_ino, now.st_dev) == (held.st_ino, held.st_dev)
    finally:
        os.close(fd)  # closing releases the flock


def _is_stale(info: dict[str, Any], host: str) -> bool:
    pid = info.get("pid")
    if info.get("host") != host or not isinstance(pid, int):
        return False
    started = _process_start_time(pid)
    if started is None:
        return True
    recorded = info.get("process_start")
    # The PID is alive but belongs to a process started after the lock's owner: PID reuse.
    return (
        isinstance(recorded, int | float)
        and math.isfinite(started)
        and (abs(started - recorded) > 1.0)
    )


def acquire_lock(run_dir: str | os.PathLike[str]) -> RunDirLock:
    """Lock ``run_dir`` for one experiment.

    Creates ``run_dir/experiment.lock`` exclusively (``O_CREAT | O_EXCL``) holding the PID, host and
    start time of this process. A lock left by a process that no longer runs on this host is
    recovered; a lock held by a live process (or by a process on another host, whose liveness
    cannot be checked) is refused.

    Raises
    ------
    InputError
        If another experiment holds the directory; the message names its PID and host.

    Examples
    --------
    >>> import tempfile
    >>> lock = acquire_lock(tempfile.mkdtemp())
    >>> lock.held
    True
    >>> lock.release()
    """
    directory = Path(run_dir)
    directory.mkdir(parents=True, exist_ok=True)
    path = directory / LOCK_FILENAME
    host = socket.gethostname()
    pid = os.getpid()
    me = {
        "pid": pid,
        "host": host,
        "process_start": _process_start_time(pid),
        "created_utc": _utc_now(),
    }
    with _guard(directory):
        for _ in range(3):
            try:
                fd = os.open(path, os.O_CREAT | os.O_EXCL | os.O_WRONLY, 0o644)
            except FileExistsError:
                fd = -1
            except OSError as e:  # a read-only file system, no space for the entry, ...
                from subsymbolic.outputs import write_error

                raise write_error(e, path, "cannot create the lock file") from None
            if fd < 0:
                info = _read_lock(path)
                if info is None:  # removed meanwhile
                    continue
                if not info:
                    raise InputError(
                        "unreadable lock file (not a short regular file of JSON); remove it if "
                        "no experiment is running in this run directory",
                        path,
                    ) from None
                if _is_stale(info, host):
                    with contextlib.suppress(FileNotFoundError):
                        path.unlink()
                    continue
                where = info.get("host", "?")
                other = "" if where == host else " (another host: cannot check whether it runs)"
                raise InputError(
                    f"run directory is in use by another experiment: PID {info.get('pid', '?')} "
                    f"on {where}{other}, since {info.get('created_utc', '?')}; wait for it to end "
                    "or remove the lock file if that process is gone",
                    path,
                ) from None
            try:
                with os.fdopen(fd, "w", encoding="utf-8") as fh:
                    fh.write(json.dumps(me))
                    fh.flush()
                    os.fsync(fh.fileno())
            except BaseException as e:  # e.g. no space left: leave no empty lock behind
                with contextlib.suppress(OSError):
                    path.unlink()
                if isinstance(e, OSError):
                    from subsymbolic.outputs import write_error

                    raise write_error(e, path, "cannot write the lock file") from None
                raise
            return RunDirLock(path, pid, host)
    raise InputError("could not create the lock file (it keeps reappearing)", path)
