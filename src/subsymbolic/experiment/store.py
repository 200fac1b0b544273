"""The results store of a run directory: an embedded SQLite database committed run by run.

An experiment writes each finished run into ``results.sqlite`` in one transaction, so a killed
experiment loses at most the runs that were still in flight, and a restarted one asks
:meth:`ResultsStore.completed_keys` what is already done and runs only the rest; no run is lost
or repeated (a second insert of the same ``(task, planner, run)`` is refused).

The columns of the ``runs`` table are the run schema, :class:`subsymbolic.agent.RunRecord`, through
:mod:`subsymbolic.experiment.schema`; a store made before a column existed gets it (empty, or
filled from the JSON ``extra`` column where older stores kept it) when opened for writing.

The database is in WAL mode (readers such as a report never block the writer) with
``synchronous=NORMAL``: a committed run survives the experiment being killed (the commit is in
the operating system's hands before :meth:`ResultsStore.add` returns), and no commit waits for
the disk (an ``fsync`` per run, several milliseconds each on a busy disk, held the experiment's
parent, and with it the workers waiting for new runs). An operating-system crash or power loss
may roll back the last commits; the database stays consistent, and a resumed experiment makes
those runs again, with identical results. A ``meta`` table holds the configuration fingerprint:
a store is opened only by the configuration that created it, so results of two configurations
are never mixed.

Only one experiment may work in a run directory at a time: :meth:`ResultsStore.lock` (the same as
:func:`subsymbolic.experiment.lock.acquire_lock`).
"""

from __future__ import annotations

import contextlib
import os
import sqlite3
from collections.abc import Iterator, Mapping, Sequence
from pathlib import Path
from typing import TYPE_CHECKING, Any, Final

from subsymbolic.errors import InputError, SubsymbolicError
from subsymbolic.experiment import export
from subsymbolic.experiment.layout import RESULTS_FILE
from subsymbolic.experiment.lock import RunDirLock, acquire_lock, utc_now
from subsymbolic.experiment.schema import (
    FLOAT_FIELDS,
    INT_FIELDS,
    MODEL_HASH_FIELD,
    migrate_sql,
    missing_columns,
    result_from_row,
    row_from_result,
    runs_table_sql,
)
from subsymbolic.experiment.specs import RunSpec
from subsymbolic.io import file_kind

if TYPE_CHECKING:
    from subsymbolic.config import ExperimentConfig

__all__ = ["SCHEMA_VERSION", "DuplicateRunError", "ResultsStore"]

#: Version of the database layout; a store with another version is refused. (Columns added to
#: the run schema do not change it: older stores of this version get them when opened.)
SCHEMA_VERSION: Final = 1

_META_SQL: Final = "CREATE TABLE meta (key TEXT PRIMARY KEY, value TEXT NOT NULL)"


class DuplicateRunError(SubsymbolicError, ValueError):
    """A run that is already in the store was added again (runs are never repeated)."""


def _db_path(path: str | os.PathLike[str]) -> Path:
    """The database file of ``path``: itself, or ``results.sqlite`` inside a run directory."""
    p = Path(path)
    kind = file_kind(p)  # (an inaccessible path is an InputError, not an OSError)
    if kind == "directory" or (kind == "missing" and not p.suffix):
        return p / RESULTS_FILE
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
                interrupted = (
                    "; it was being extended (--extend) from this configuration and that was "
                    "interrupted: run the same command with --extend again to finish"
                    if meta.get("extended_from") == fingerprint
                    else ""
                )
                raise InputError(
                    "run directory belongs to a different configuration (fingerprint "
                    f"{stored} in the store, {fingerprint} now); use a new run directory "
                    f"or the original configuration{interrupted}",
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
        try:
            self._add_missing_columns()
        except BaseException:
            self.close()
            raise

    def _add_missing_columns(self) -> None:
        """Bring a store made before some columns of the run schema existed up to date.

        ``model_hash`` is added empty; an optional field of :class:`~subsymbolic.agent.RunRecord`
        is added as its column and its values moved there from ``extra`` (where stores kept it
        before it had a column), all in one transaction: the runs read back unchanged.
        """
        present = {str(r[1]) for r in self._query("PRAGMA table_info(runs)")}
        statements = []
        if MODEL_HASH_FIELD not in present:
            statements.append(
                f"ALTER TABLE runs ADD COLUMN {MODEL_HASH_FIELD} TEXT NOT NULL DEFAULT ''"
            )
        for column in missing_columns(present):
            statements.extend(migrate_sql(column))
        if statements:
            with self._transaction() as conn:
                for statement in statements:
                    conn.execute(statement)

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
                synchronous = "NORMAL"  # see the module notes: safe in WAL mode
                if str(mode).lower() != "wal":  # pragma: no cover - e.g. some network file systems
                    conn.execute("PRAGMA journal_mode = DELETE")
                    synchronous = "FULL"  # a rollback journal needs it to stay consistent
                conn.execute(f"PRAGMA synchronous = {synchronous}")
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
            # the runs table's declared columns decode (a damaged schema is refused here, for
            # readers too, not only when a writer reads the columns to bring them up to date)
            conn.execute("PRAGMA table_info(runs)").fetchall()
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
        from subsymbolic._version import __version__

        meta = {
            "schema_version": str(SCHEMA_VERSION),
            "fingerprint": fingerprint,
            "created_utc": utc_now(),
            "package_version": __version__,
        }
        if config_json is not None:
            meta["config_json"] = config_json
        with self._transaction() as conn:
            conn.execute(_META_SQL)
            conn.execute(runs_table_sql())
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
            A run result dict with at least the fields of
            :data:`~subsymbolic.experiment.schema.RESULT_FIELDS`; further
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
        row = row_from_result(result)
        if not row[MODEL_HASH_FIELD] and self._model_hash is not None:
            row[MODEL_HASH_FIELD] = self._model_hash
        row["committed_utc"] = utc_now()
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

    def rebind(self, fingerprint: str, config_json: str, model_hash: str | None = None) -> None:
        """Make the store belong to an extended configuration (``--extend``), in one transaction.

        The fingerprint and the configuration JSON become ``fingerprint`` and ``config_json``;
        with ``model_hash``, the recorded model hash becomes it and every stored run that carried
        the old one carries it (the model directory is about to be rewritten with the extended
        configuration in its ``model.json``). The runs are otherwise kept as they are. The
        previous fingerprint is kept as ``extended_from`` (with ``extended_utc``), so a run of
        the previous configuration is told that an extension was interrupted.

        Which configurations may extend which is
        :func:`subsymbolic.experiment.extend.extend_run_directory`'s to check.

        Examples
        --------
        >>> import tempfile
        >>> d = tempfile.mkdtemp()
        >>> with ResultsStore(d, fingerprint="old") as store:
        ...     store.bind_model("a" * 64)
        ...     store.rebind("new", "{}", "b" * 64)
        >>> with ResultsStore(d, fingerprint="new") as store:
        ...     store.model_hash[:1], store.meta["extended_from"]
        ('b', 'old')
        """
        self._writable()
        if not isinstance(fingerprint, str) or not fingerprint:
            raise ValueError("fingerprint must be a non-empty string")
        before = self._meta["fingerprint"]
        old_model = self._meta.get(MODEL_HASH_FIELD)
        changes = {"fingerprint": fingerprint, "config_json": config_json}
        if before != fingerprint:
            changes.update(extended_from=before, extended_utc=utc_now())
        if model_hash is not None and old_model is not None:
            changes[MODEL_HASH_FIELD] = model_hash
        with self._transaction() as conn:
            conn.executemany(
                "INSERT OR REPLACE INTO meta (key, value) VALUES (?, ?)", changes.items()
            )
            if MODEL_HASH_FIELD in changes and old_model != model_hash:
                conn.execute(
                    f"UPDATE runs SET {MODEL_HASH_FIELD} = ? WHERE {MODEL_HASH_FIELD} = ?",
                    (model_hash, old_model),
                )
        self._meta.update(changes)
        if self._model_hash is not None and MODEL_HASH_FIELD in changes:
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
                results.append(result_from_row(row))
            except (TypeError, ValueError, IndexError, OverflowError, RecursionError) as e:
                raise InputError(
                    f"malformed run in the results database (row {i}: {type(e).__name__}: {e})",
                    self.path,
                ) from None
        return results

    # -- export --------------------------------------------------------------------------------

    def to_csv(self, path: str | os.PathLike[str], experiment: ExperimentConfig) -> Path:
        """Export all results to CSV, atomically (:func:`subsymbolic.experiment.export.write_csv`;
        ``experiment`` gives the tolerances of its ``arrived`` column).

        Examples
        --------
        >>> import tempfile, pathlib
        >>> from subsymbolic.config import ExperimentConfig
        >>> d = pathlib.Path(tempfile.mkdtemp())
        >>> with ResultsStore(d, fingerprint="abc123") as store:
        ...     out = store.to_csv(d / "results.csv", ExperimentConfig())
        ...     parquet = store.to_parquet(d / "results.parquet", ExperimentConfig())
        >>> out.read_text().split(",")[:3], parquet.name
        (['task', 'planner', 'run'], 'results.parquet')
        """
        return export.write_csv(self.results(), path, experiment)

    def to_parquet(self, path: str | os.PathLike[str], experiment: ExperimentConfig) -> Path:
        """Export all results to Parquet, atomically; the configuration fingerprint goes in the
        schema metadata (:func:`subsymbolic.experiment.export.write_parquet`; needs pyarrow;
        ``experiment`` gives the tolerances of its ``arrived`` column; example:
        :meth:`to_csv`'s).
        """
        return export.write_parquet(self.results(), path, self.fingerprint, experiment)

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

    def __exit__(self, *exc_info: object) -> None:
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
