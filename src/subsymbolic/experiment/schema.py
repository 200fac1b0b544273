"""The run schema of the results store, derived from :class:`subsymbolic.agent.RunRecord`.

A stored run is its identity (``task``, ``planner``, ``run``: :class:`RunSpec`) and the fields of
:class:`~subsymbolic.agent.RunRecord`; each field's ``metadata["kind"]`` gives its SQL column, its
validation and its export type, so a field added to ``RunRecord`` is a typed column everywhere
with no second list to edit. Fields marked ``optional`` (recorded by later versions of the runs)
are nullable columns: a run stored without one gives it back without the key.

Examples
--------
>>> RESULT_FIELDS[:4]
('task', 'planner', 'run', 'complete')
>>> [c.sql for c in COLUMNS if c.name in ("task", "goal_unit", "units")]
['task INTEGER NOT NULL CHECK (task >= 1)', 'goal_unit INTEGER', 'units TEXT']
"""

from __future__ import annotations

import contextlib
import json
import math
import sqlite3
from collections.abc import Mapping
from dataclasses import dataclass, fields
from typing import Any, Final

import numpy as np

from subsymbolic.agent import EndReason, RunRecord
from subsymbolic.experiment.specs import RunSpec

__all__ = [
    "COLUMNS",
    "FLOAT_FIELDS",
    "INT_FIELDS",
    "LIST_FIELDS",
    "MODEL_HASH_FIELD",
    "OPTIONAL_FIELDS",
    "RESULT_FIELDS",
    "Column",
    "dumps",
    "migrate_sql",
    "missing_columns",
    "plain",
    "result_from_row",
    "row_from_result",
    "runs_table_sql",
]

#: Optional column of a run: the content hash of the model that made it (set by the store).
MODEL_HASH_FIELD: Final = "model_hash"

#: SQL type of each kind of field (lists are JSON text).
_SQL_TYPE: Final = {"bool": "INTEGER", "int": "INTEGER", "float": "REAL"}


@dataclass(frozen=True)
class Column:
    """One typed column of the ``runs`` table (and of an export)."""

    name: str
    kind: str
    optional: bool = False
    minimum: int = 0

    @property
    def sql(self) -> str:
        """The column's definition in ``CREATE TABLE`` / ``ALTER TABLE ... ADD COLUMN``.

        Required columns are ``NOT NULL`` except reals (SQLite stores NaN as NULL); optional
        columns are nullable (NULL: the run was stored without the field).
        """
        out = f"{self.name} {_SQL_TYPE.get(self.kind, 'TEXT')}"
        if not self.optional and self.kind != "float":
            out += " NOT NULL"
        if self.kind == "bool":
            out += f" CHECK ({self.name} IN (0, 1))"
        elif self.kind == "int" and self.name in ("task", "run"):
            out += f" CHECK ({self.name} >= {self.minimum})"
        return out


def _record_columns() -> tuple[Column, ...]:
    record = [
        Column(f.name, f.metadata["kind"], bool(f.metadata["optional"])) for f in fields(RunRecord)
    ]
    planner, rest = record[0], record[1:]
    if planner.name != "planner":  # pragma: no cover - guards the RunRecord field order
        raise RuntimeError("RunRecord's first field must be 'planner' (part of the run key)")
    return (Column("task", "int", minimum=1), planner, Column("run", "int", minimum=1), *rest)


#: Every typed column of a run, in table (and export) order: the key, then RunRecord's fields.
COLUMNS: Final[tuple[Column, ...]] = _record_columns()
#: Every field a run result must have, in column order.
RESULT_FIELDS: Final = tuple(c.name for c in COLUMNS if not c.optional)
#: Fields a stored run may lack (stores made before runs recorded them).
OPTIONAL_FIELDS: Final = tuple(c.name for c in COLUMNS if c.optional)
#: Integer-valued scalar fields besides the key.
INT_FIELDS: Final = tuple(
    c.name for c in COLUMNS if c.kind == "int" and c.name not in ("task", "run")
)
#: Real-valued scalar fields (NaN allowed).
FLOAT_FIELDS: Final = tuple(c.name for c in COLUMNS if c.kind == "float")
#: List-valued fields, stored as JSON text.
LIST_FIELDS: Final = tuple(c.name for c in COLUMNS if c.kind in ("int_list", "trajectory"))
#: The values of the ``reason`` column (:class:`~subsymbolic.agent.EndReason`'s).
_REASONS: Final = tuple(r.value for r in EndReason)
_BY_NAME: Final = {c.name: c for c in COLUMNS}
_OWN: Final = frozenset((*_BY_NAME, MODEL_HASH_FIELD))


def runs_table_sql() -> str:
    """``CREATE TABLE runs`` with every column of :data:`COLUMNS`."""
    lines = [
        *(c.sql for c in COLUMNS),
        f"{MODEL_HASH_FIELD} TEXT NOT NULL DEFAULT ''",
        "extra TEXT NOT NULL DEFAULT '{}'",
        "committed_utc TEXT NOT NULL",
        "PRIMARY KEY (task, planner, run)",
    ]
    return "CREATE TABLE runs (\n    " + ",\n    ".join(lines) + "\n)"


def plain(value: Any) -> Any:
    """NumPy scalars and arrays (also nested in lists, tuples, dicts) as plain Python values."""
    if isinstance(value, np.ndarray):
        return plain(value.tolist())
    if isinstance(value, np.generic):
        return value.item()
    if isinstance(value, list | tuple):
        return [plain(v) for v in value]
    if isinstance(value, dict):
        return {str(k): plain(v) for k, v in value.items()}
    return value


def dumps(value: Any) -> str:
    """Compact JSON (NaN allowed): the text of list columns and of ``extra``."""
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
    if type(value) is list and set(map(type, value)) <= _INT_ONLY:
        return value  # already a list of plain ints (a run's own result): nothing to convert
    items = plain(value)
    if not isinstance(items, list) or not all(
        isinstance(v, int) and not isinstance(v, bool) for v in items
    ):
        raise TypeError(f"run {key}: field {name!r} must be a list of ints")
    return items


def _trajectory(key: str, name: str, value: Any) -> list[list[float]]:
    if (
        type(value) is list
        and all(type(p) is list and len(p) == 3 for p in value)
        and {type(c) for p in value for c in p} <= _FLOAT_ONLY
    ):
        return value  # already [x, y, heading] lists of plain floats: the general path's output
    items = plain(value)
    ok = isinstance(items, list) and all(
        isinstance(p, list)
        and len(p) == 3
        and all(isinstance(c, int | float) and not isinstance(c, bool) for c in p)
        for p in items
    )
    if not ok:
        raise TypeError(f"run {key}: field {name!r} must be a list of [x, y, heading]")
    return [[float(c) for c in p] for p in items]


#: The element types of a list that the fast paths of :func:`_int_list` and :func:`_trajectory`
#: take as they are (``bool`` is not ``int`` here: ``type(True) is bool``).
_INT_ONLY: Final = frozenset({int})
_FLOAT_ONLY: Final = frozenset({float})


def _cell(key: str, column: Column, value: Any, encode: bool = True) -> Any:
    """``value`` checked against ``column``'s kind, as the SQL cell it is stored as (``encode``
    false: a list checked but left a list, for rows read back, which need no JSON text)."""
    kind, name = column.kind, column.name
    if kind == "int":
        return _as_int(key, name, value, column.minimum)
    if kind == "float":
        return _as_float(key, name, value)
    if kind == "int_list":
        items = _int_list(key, name, value)
        return dumps(items) if encode else items
    if kind == "trajectory":
        points = _trajectory(key, name, value)
        return dumps(points) if encode else points
    if kind == "bool":
        if not isinstance(value, bool | np.bool_):
            raise TypeError(f"run {key}: field {name!r} must be a bool")
        return int(bool(value))
    if not isinstance(value, str):
        raise TypeError(f"run {key}: field {name!r} must be a string")
    return value


def row_from_result(result: Mapping[str, Any], *, encode: bool = True) -> dict[str, Any]:
    """Validate a run result and turn it into column values (``extra``: the further fields).

    ``encode`` false checks the same and leaves the lists and ``extra`` as they are (no JSON
    text): how :func:`result_from_row` checks a row it has just decoded from JSON.
    """
    missing = [f for f in RESULT_FIELDS if f not in result]
    label = "?"
    with contextlib.suppress(Exception):
        label = RunSpec(result["task"], result["planner"], result["run"]).key
    if missing:
        raise ValueError(f"run {label}: result lacks the fields {missing}")
    spec = RunSpec(result["task"], result["planner"], result["run"])
    key = spec.key
    reason = result["reason"]
    if not isinstance(reason, str) or reason not in _REASONS:
        raise ValueError(f"run {key}: reason must be one of {_REASONS}, got {reason!r}")
    row: dict[str, Any] = {"task": spec.task, "planner": spec.planner, "run": spec.run}
    for column in COLUMNS[3:]:
        value = result.get(column.name)
        if column.optional and value is None:
            row[column.name] = None
        else:
            row[column.name] = _cell(key, column, value, encode)
    if bool(row["complete"]) != (reason == EndReason.GOAL):
        raise ValueError(
            f"run {key}: complete={bool(row['complete'])} contradicts reason={reason!r}"
        )
    model_hash = result.get(MODEL_HASH_FIELD, "")
    if not isinstance(model_hash, str):
        raise TypeError(f"run {key}: field {MODEL_HASH_FIELD!r} must be a string")
    row[MODEL_HASH_FIELD] = model_hash
    if not encode:  # read back from JSON text: plain and serialisable by construction
        row["extra"] = {k: v for k, v in result.items() if k not in _OWN}
        return row
    extra = {k: plain(v) for k, v in result.items() if k not in _OWN}
    try:
        row["extra"] = dumps(extra)
    except (TypeError, ValueError) as e:
        raise TypeError(f"run {key}: extra fields are not JSON-serialisable ({e})") from None
    return row


def result_from_row(row: sqlite3.Row) -> dict[str, Any]:
    """A stored row as a run result, checked as :func:`row_from_result` checks one.

    A row that the store could not have written (edited or forged) raises ``TypeError``,
    ``ValueError`` or ``IndexError`` (a missing required column). An optional column that the
    store lacks (a store made before the column, opened read-only) is taken from ``extra``,
    where those stores kept it.
    """
    present = set(row.keys())
    extra = json.loads(row["extra"])
    if not isinstance(extra, dict):
        raise ValueError("column 'extra' must be a JSON object of further fields only")
    overlap = set(extra) & {c for c in _OWN if c in present}
    if overlap:
        raise ValueError("column 'extra' must be a JSON object of further fields only")
    out: dict[str, Any] = {}
    for column in COLUMNS:
        name = column.name
        if name not in present and column.optional:
            if name in extra:
                out[name] = extra.pop(name)
            continue
        value = row[name]
        if column.kind == "bool":
            if isinstance(value, bool) or not isinstance(value, int) or value not in (0, 1):
                raise TypeError(f"field {name!r} must be 0 or 1, got {value!r}")
            out[name] = bool(value)
        elif value is None and column.optional:
            continue
        elif column.kind == "float":
            # SQLite stores NaN as NULL; give it back as NaN.
            out[name] = math.nan if value is None else value
            if isinstance(value, int) and not isinstance(value, bool):
                out[name] = float(value)
        elif column.kind in ("int_list", "trajectory"):
            out[name] = json.loads(value)
        else:
            out[name] = value
    out.update(extra)
    if MODEL_HASH_FIELD in present and row[MODEL_HASH_FIELD]:
        out[MODEL_HASH_FIELD] = row[MODEL_HASH_FIELD]
    row_from_result(out, encode=False)
    return out


def missing_columns(present: set[str]) -> list[Column]:
    """The optional columns a ``runs`` table with columns ``present`` lacks."""
    return [c for c in COLUMNS if c.optional and c.name not in present]


def migrate_sql(column: Column) -> list[str]:
    """Statements that add ``column`` to an older store and move its values out of ``extra``.

    Stores made before a field had its own column kept it in the JSON ``extra`` column.
    """
    path = f"'$.{column.name}'"
    return [
        f"ALTER TABLE runs ADD COLUMN {column.sql}",
        f"UPDATE runs SET {column.name} = json_extract(extra, {path}), "
        f"extra = json_remove(extra, {path}) WHERE json_type(extra, {path}) IS NOT NULL",
    ]
