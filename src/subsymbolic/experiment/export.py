"""Export run results as CSV or Parquet, with the column types of the run schema.

The columns are :data:`~subsymbolic.experiment.schema.RESULT_FIELDS` in order, then every further
field of the runs (optional columns, ``model_hash``, extra fields) in name order, then
``arrived``: whether the run ended at the goal pose under the experiment's tolerances
(:func:`subsymbolic.experiment.success.arrived`; derived, not stored). The types come from
:class:`subsymbolic.agent.RunRecord` through :mod:`subsymbolic.experiment.schema`; list fields
are JSON text. Both writers are atomic.
"""

from __future__ import annotations

import os
from collections.abc import Sequence
from pathlib import Path
from typing import Any

from subsymbolic.config import ExperimentConfig
from subsymbolic.errors import InputError
from subsymbolic.experiment.schema import COLUMNS, RESULT_FIELDS, dumps
from subsymbolic.experiment.success import arrived
from subsymbolic.io import atomic_write_bytes, atomic_write_csv

__all__ = ["ARRIVED", "export_columns", "write_csv", "write_parquet"]

#: The derived column of the export: :func:`~subsymbolic.experiment.success.arrived`.
ARRIVED = "arrived"


def export_columns(results: Sequence[dict[str, Any]]) -> list[str]:
    """The export's stored columns: the required fields, then the others present, by name
    (the writers add :data:`ARRIVED` after them).

    Examples
    --------
    >>> export_columns([{"task": 1, "units": [], "zz": 1}])[-2:]
    ['units', 'zz']
    """
    others = sorted({k for r in results for k in r} - set(RESULT_FIELDS) - {ARRIVED})
    return [*RESULT_FIELDS, *others]


def write_csv(
    results: Sequence[dict[str, Any]],
    path: str | os.PathLike[str],
    experiment: ExperimentConfig,
) -> Path:
    """Write ``results`` as CSV (:func:`subsymbolic.io.csv_text`: booleans ``true``/``false``,
    NaN and missing fields empty, lists JSON), with the :data:`ARRIVED` column last
    (``experiment``'s ``far_from_goal_m`` and ``arrival_heading_deg``).

    Examples
    --------
    >>> import tempfile, pathlib
    >>> out = write_csv([], pathlib.Path(tempfile.mkdtemp()) / "results.csv", ExperimentConfig())
    >>> out.read_text().strip().split(",")[:3], out.read_text().strip().split(",")[-1]
    (['task', 'planner', 'run'], 'arrived')
    """
    columns = export_columns(results)
    return atomic_write_csv(
        path,
        [*columns, ARRIVED],
        ([*(r.get(c) for c in columns), arrived(r, experiment)] for r in results),
    )


def _arrow_types(pa: Any) -> dict[str, Any]:
    """The Arrow type of every schema column; ``None`` for list columns (JSON text)."""
    by_kind = {"str": pa.string(), "bool": pa.bool_(), "int": pa.int64(), "float": pa.float64()}
    return {c.name: by_kind.get(c.kind) for c in COLUMNS}


def write_parquet(
    results: Sequence[dict[str, Any]],
    path: str | os.PathLike[str],
    fingerprint: str,
    experiment: ExperimentConfig,
) -> Path:
    """Write ``results`` as Parquet, with the boolean :data:`ARRIVED` column last
    (``experiment``'s tolerances); ``fingerprint`` goes in the schema metadata
    (``subsymbolic.fingerprint``). Needs ``pyarrow`` (the ``parquet`` extra).

    Raises
    ------
    InputError
        If pyarrow is not installed.
    """
    try:
        import pyarrow as pa
        import pyarrow.parquet as pq
    except ImportError:
        raise InputError(
            "Parquet export needs pyarrow: pip install 'subsymbolic[parquet]'", path
        ) from None
    columns = export_columns(results)
    types_ = _arrow_types(pa)

    def as_json(values: list[Any]) -> Any:
        return pa.array([None if v is None else dumps(v) for v in values], pa.string())

    arrays = []
    for c in columns:
        values = [r.get(c) for r in results]
        if c in types_ and types_[c] is None:
            arrays.append(as_json(values))
        elif c in types_:
            arrays.append(pa.array(values, type=types_[c]))
        elif any(isinstance(v, list | dict) for v in values):
            arrays.append(as_json(values))
        else:
            try:
                arrays.append(pa.array(values))
            except (pa.ArrowInvalid, pa.ArrowTypeError):
                arrays.append(as_json(values))
    arrays.append(pa.array([arrived(r, experiment) for r in results], type=pa.bool_()))
    table = pa.Table.from_arrays(arrays, names=[*columns, ARRIVED])
    table = table.replace_schema_metadata({"subsymbolic.fingerprint": fingerprint})
    sink = pa.BufferOutputStream()
    pq.write_table(table, sink)
    return atomic_write_bytes(path, sink.getvalue().to_pybytes())
