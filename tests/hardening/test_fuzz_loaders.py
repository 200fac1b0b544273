"""Property-based corruption of every file a user can give subsymbolic.

The files: an arena TOML, a configuration TOML, an exploration dataset (``.npz``), each file of a
model directory (``model.json``, ``dataset.npz``, ``som.npz``, ``links.npz``, ``rbf.npz``), a real
robot's CSV log, and a run directory's ``config.toml``, ``tasks.json``, ``timings.json`` and
``results.sqlite`` (see ``conftest.py``: valid base files, built once per session).

The contract checked: a corrupted file ends in :class:`~subsymbolic.errors.InputError` from the API,
never in another exception; every few refused cases also go through the CLI, which must exit with
code 2 and print one line, no traceback (``fuzz_helpers.expect_refused``). Where a corruption may
leave a valid file (a truncated TOML that ends at a line break, a flipped digit) the file is
either refused or loaded, and an ``.npz`` that loads must hold exactly the original arrays (its
members are checksummed).
"""

from __future__ import annotations

import copy
import datetime as dt
import json
import math
import tomllib
import typing
from collections.abc import Callable, Iterator
from typing import Any

import numpy as np
import pytest
import tomli_w
from fuzz_helpers import (
    CASES,
    EXAMPLES,
    INVALID_UTF8,
    Target,
    arrays_equal,
    expect_refused,
    expect_refused_or_valid,
    flipped,
    npz_with,
    sqlite_cells,
    sqlite_with,
    totals,
    truncated,
    with_bytes_inserted,
)
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

from subsymbolic.actions import N_ACTIONS
from subsymbolic.io import load_npz

FUZZ = settings(
    deadline=None,
    derandomize=True,
    database=None,
    suppress_health_check=[HealthCheck.too_slow, HealthCheck.data_too_large],
)

NPZ_KINDS = (
    "dataset.npz",
    "model/dataset.npz",
    "model/som.npz",
    "model/links.npz",
    "model/rbf.npz",
)
JSON_KINDS = ("model/model.json", "run/tasks.json", "run/timings.json")
TOML_KINDS = ("arena.toml", "config.toml", "run/config.toml")
TEXT_KINDS = (*TOML_KINDS, *JSON_KINDS, "log.csv")
ALL_KINDS = (*NPZ_KINDS, *TEXT_KINDS, "run/results.sqlite")
#: Arrays that hold UTF-8 JSON text, and the file types they are in.
TEXT_ARRAYS = {
    "dataset.npz": "metadata_json",
    "model/dataset.npz": "metadata_json",
    "model/rbf.npz": "rbf_config_json",
}


def counted(name: str) -> None:
    EXAMPLES[name] += 1


def same_arrays(target: Target) -> Callable[[object], bool]:
    """For an ``.npz`` that loaded after a corruption: it must hold exactly the original arrays."""
    return lambda _loaded: arrays_equal(load_npz(target.path), target.arrays())


# ------------------------------------------------------------------------ truncation, byte flips


@pytest.mark.parametrize("kind", ALL_KINDS)
@settings(FUZZ, max_examples=14)
@given(data=st.data())
def test_truncated_file(targets: dict[str, Target], kind: str, data: st.DataObject) -> None:
    """Cut at a random offset: an archive or JSON document is always refused; a TOML/CSV file cut
    at a line break or an SQLite file cut at a page boundary may still be valid."""
    counted("truncated")
    target = targets[kind]
    at = data.draw(st.integers(0, len(target.original) - 1), label="offset")
    cut = truncated(target.original, at)
    if target.is_npz or target.is_json:
        expect_refused(target, cut)
    else:
        expect_refused_or_valid(target, cut)


@pytest.mark.parametrize("kind", ALL_KINDS)
@settings(FUZZ, max_examples=14)
@given(data=st.data())
def test_flipped_bytes(targets: dict[str, Target], kind: str, data: st.DataObject) -> None:
    """One to four bytes XOR-ed at random places: refused, or (a flip in a field nobody reads, a
    digit in a text file) loaded; an archive that loads holds the original arrays."""
    counted("flipped")
    target = targets[kind]
    n = len(target.original)
    flips = data.draw(
        st.lists(st.tuples(st.integers(0, n - 1), st.integers(1, 255)), min_size=1, max_size=4),
        label="flips",
    )
    oracle = same_arrays(target) if target.is_npz else None
    expect_refused_or_valid(target, flipped(target.original, flips), oracle)


# ------------------------------------------------------------------------------------ encodings


def _with_note(kind: str, text: str) -> str:
    """The valid text of ``kind`` with a harmless non-ASCII note (so that latin-1 differs)."""
    note = "café, 25 °C, Zürich"
    if kind in TOML_KINDS:
        return f"{text}\n# note: {note}\n"
    if kind == "log.csv":
        return f"# {note}\n{text}"
    doc = json.loads(text)
    if kind == "run/tasks.json":
        doc[0]["note"] = note
    else:
        doc["note"] = note
    return json.dumps(doc, ensure_ascii=False)


@pytest.mark.parametrize("kind", TEXT_KINDS)
@settings(FUZZ, max_examples=8)
@given(
    encoding=st.sampled_from(["utf-16", "utf-16-le", "utf-16-be", "utf-32", "latin-1", "cp1252"])
)
def test_text_file_in_another_encoding(
    targets: dict[str, Target], kind: str, encoding: str
) -> None:
    """The same text (with a non-ASCII note) encoded as UTF-16/32 or latin-1 is refused; as UTF-8
    it loads."""
    counted("encoding")
    target = targets[kind]
    text = _with_note(kind, target.original.decode("utf-8"))
    assert expect_refused_or_valid(target, text.encode("utf-8")), "the UTF-8 version must load"
    expect_refused(target, text.encode(encoding))


@pytest.mark.parametrize("kind", TEXT_KINDS)
@settings(FUZZ, max_examples=12)
@given(at=st.integers(0, 1 << 20), bad=st.sampled_from(INVALID_UTF8))
def test_text_file_with_invalid_utf8(
    targets: dict[str, Target], kind: str, at: int, bad: bytes
) -> None:
    """Bytes that are not UTF-8, put in anywhere, are refused."""
    counted("invalid_utf8")
    target = targets[kind]
    expect_refused(target, with_bytes_inserted(target.original, at, bad))


@pytest.mark.parametrize("kind", sorted(TEXT_ARRAYS))
@settings(FUZZ, max_examples=12)
@given(data=st.data())
def test_json_array_in_another_encoding(
    targets: dict[str, Target], kind: str, data: st.DataObject
) -> None:
    """The JSON text stored inside an ``.npz`` (dataset metadata, RBF configuration) in UTF-16/32,
    latin-1 or with invalid UTF-8 bytes is refused."""
    counted("json_array_encoding")
    target = targets[kind]
    arrays = target.arrays()
    name = TEXT_ARRAYS[kind]
    doc = json.loads(arrays[name].tobytes().decode("utf-8"))
    # (the RBF configuration refuses unknown keys anyway, so it gets no non-ASCII note)
    hows = ["utf-16", "utf-32", "insert"] + (["latin-1"] if name == "metadata_json" else [])
    how = data.draw(st.sampled_from(hows), label="how")
    if how == "insert":
        at = data.draw(st.integers(0, 1 << 16), label="at")
        bad = data.draw(st.sampled_from(INVALID_UTF8), label="bytes")
        raw = with_bytes_inserted(json.dumps(doc).encode(), at, bad)
    elif how == "latin-1":
        doc["note"] = "café"
        raw = json.dumps(doc, ensure_ascii=False).encode("latin-1")
    else:
        raw = json.dumps(doc).encode(how)
    expect_refused(target, npz_with(arrays, **{name: np.frombuffer(raw, dtype=np.uint8)}))


# ------------------------------------------------------------------- arrays: shapes and dtypes


def _other_shapes(shape: tuple[int, ...], text: bool) -> st.SearchStrategy[tuple[int, ...]]:
    if text:  # a JSON text array: a different length could still be valid JSON; change ndim
        n = shape[0]
        return st.sampled_from([(), (1, n), (n, 1)])
    grow = st.tuples(st.integers(0, len(shape)), st.integers(1, 3)).map(
        lambda p: (*shape[: p[0]], p[1], *shape[p[0] :])
    )
    options = [grow]
    if shape:
        options.append(st.integers(0, len(shape) - 1).map(lambda i: shape[:i] + shape[i + 1 :]))
        options.append(
            st.tuples(st.integers(0, len(shape) - 1), st.integers(-3, 3).filter(bool)).map(
                lambda p: (*shape[: p[0]], max(0, shape[p[0]] + p[1]), *shape[p[0] + 1 :])
            )
        )
    return st.one_of(options).filter(lambda s: s != shape)


def _resized(old: np.ndarray, shape: tuple[int, ...]) -> np.ndarray:
    if old.size == 0 or math.prod(shape) == 0:
        return np.zeros(shape, dtype=old.dtype)
    return np.resize(old, shape)


@pytest.mark.parametrize("kind", NPZ_KINDS)
@settings(FUZZ, max_examples=14)
@given(data=st.data())
def test_array_of_another_shape(targets: dict[str, Target], kind: str, data: st.DataObject) -> None:
    """Any array rewritten with another shape (a dimension more, one less, a size changed) is
    refused: each array's shape is checked on its own or against the others."""
    counted("shape")
    target = targets[kind]
    arrays = target.arrays()
    name = data.draw(st.sampled_from(sorted(arrays)), label="array")
    old = arrays[name]
    shape = data.draw(_other_shapes(old.shape, text=name == TEXT_ARRAYS.get(kind)), label="shape")
    expect_refused(target, npz_with(arrays, **{name: _resized(old, shape)}))


#: Dtypes no numeric (or boolean) array accepts.
NOT_NUMBERS = ("U16", "S16", "complex128", "datetime64[s]", "timedelta64[s]", "V8", "f8,i4")
#: Dtypes a string array (the map's ``neighbourhood`` and ``init``) does not accept.
NOT_STRINGS = ("int64", "float64", "bool", "S16", "complex128")
#: Dtypes a JSON text array (uint8) does not accept.
NOT_BYTES = ("int8", "uint16", "int64", "float64", "bool", "U16", "S1")


def _retyped(old: np.ndarray, dtype: str) -> np.ndarray:
    target = np.dtype(dtype)
    if target.kind in "US" and old.dtype.kind in "biufU":
        return old.astype(target)
    if target.kind == "c" and old.dtype.kind in "biuf":
        return old.astype(target)
    if target.kind in "biuf" and old.dtype.kind in "biuf":
        return old.astype(target)
    return np.zeros(old.shape, dtype=target)


@pytest.mark.parametrize("kind", NPZ_KINDS)
@settings(FUZZ, max_examples=14)
@given(data=st.data())
def test_array_of_a_wrong_dtype(targets: dict[str, Target], kind: str, data: st.DataObject) -> None:
    """Numbers stored as text, complex numbers, dates, raw bytes or records; a string stored as a
    number; JSON text stored as anything but bytes: refused (same shape, only the dtype wrong)."""
    counted("dtype")
    target = targets[kind]
    arrays = target.arrays()
    name = data.draw(st.sampled_from(sorted(arrays)), label="array")
    old = arrays[name]
    choices: tuple[str, ...]
    if name == TEXT_ARRAYS.get(kind):
        choices = NOT_BYTES
    elif old.dtype.kind == "U":
        choices = NOT_STRINGS
    else:
        choices = NOT_NUMBERS
    dtype = data.draw(st.sampled_from(choices), label="dtype")
    expect_refused(target, npz_with(arrays, **{name: _retyped(old, dtype)}))


def _float_arrays(arrays: dict[str, np.ndarray]) -> list[str]:
    return sorted(n for n, a in arrays.items() if a.dtype.kind == "f" and a.size)


@pytest.mark.parametrize("kind", [k for k in NPZ_KINDS if k != "model/links.npz"])
@settings(FUZZ, max_examples=14)
@given(data=st.data())
def test_array_with_nan_or_inf(targets: dict[str, Target], kind: str, data: st.DataObject) -> None:
    """A NaN or an infinity in any real-valued array is refused (the map's recorded quantisation
    error may be NaN, "not measured", but not infinite)."""
    counted("non_finite")
    target = targets[kind]
    arrays = target.arrays()
    name = data.draw(st.sampled_from(_float_arrays(arrays)), label="array")
    values = [math.inf, -math.inf]
    if name != "quantisation_error":
        values.append(math.nan)
    value = data.draw(st.sampled_from(values), label="value")
    arr = arrays[name].copy()
    arr.flat[data.draw(st.integers(0, arr.size - 1), label="index")] = value
    expect_refused(target, npz_with(arrays, **{name: arr}))


INT64 = (-(2**63), 2**63 - 1)


def _outside(lo: int, hi: int) -> st.SearchStrategy[int]:
    """int64 values outside ``lo..hi``."""
    options = []
    if lo > INT64[0]:
        options.append(st.integers(INT64[0], lo - 1))
    if hi < INT64[1]:
        options.append(st.integers(hi + 1, INT64[1]))
    return st.one_of(options)


def _bad_integers(
    name: str, arrays: dict[str, np.ndarray], n_units: int
) -> st.SearchStrategy[int] | None:
    """int64 values that put an element of the integer array ``name`` out of its range (None:
    an array without one, e.g. booleans)."""
    prefix, base = "", name
    if name.startswith("net") and name[3:4].isdigit():
        prefix, base = name.split("_", 1)[0] + "_", name.split("_", 1)[1]
    arr = arrays[name]
    if arr.dtype.kind not in "biu" or not arr.size:
        return None
    first = int(arr.flat[0])
    unequal = st.integers(*INT64).filter(lambda v: v != first)
    rules: dict[str, Callable[[], st.SearchStrategy[int]]] = {
        "action": lambda: _outside(0, N_ACTIONS - 1),
        "self_action": lambda: _outside(0, N_ACTIONS - 1),
        "reset": lambda: _outside(0, 1),
        "source": lambda: _outside(0, n_units - 1),
        "target": lambda: _outside(0, n_units - 1),
        "self_unit": lambda: _outside(0, n_units - 1),
        "count": lambda: st.integers(INT64[0], -1),
        "self_count": lambda: st.integers(INT64[0], -1),
        "grid_shape": lambda: unequal,  # rows * cols no longer the number of weight vectors
        "epochs": lambda: st.integers(INT64[0], 0),
        "rbf_format_version": lambda: unequal,
        "n_features": lambda: unequal,
        "split_sizes": lambda: st.integers(INT64[0], 0),
        "bias": lambda: unequal,  # not 0/1, or not what the configuration says
        "n_iterations": lambda: unequal,  # not the length of the training curves
        "best_iteration": lambda: _outside(0, int(arrays[f"{prefix}n_iterations"])),
        "stop_code": lambda: _outside(1, 5),
    }
    rule = rules.get(base)
    return None if rule is None else rule()


@pytest.mark.parametrize("kind", NPZ_KINDS)
@settings(FUZZ, max_examples=14)
@given(data=st.data())
def test_integer_out_of_range(targets: dict[str, Target], kind: str, data: st.DataObject) -> None:
    """Negative or huge sizes and counts, unit and action ids off the map, unknown stop codes, a
    format version or sensor count that is not the file's: refused."""
    counted("integers")
    target = targets[kind]
    arrays = target.arrays()
    n_units = int(np.prod(targets["model/som.npz"].arrays()["grid_shape"]))
    names = sorted(n for n in arrays if _bad_integers(n, arrays, n_units) is not None)
    name = data.draw(st.sampled_from(names), label="array")
    bad = _bad_integers(name, arrays, n_units)
    assert bad is not None
    arr = arrays[name].astype(np.int64)
    i = data.draw(st.integers(0, arr.size - 1), label="index")
    arr.flat[i] = data.draw(bad.filter(lambda v: v != int(arr.flat[i])), label="value")
    expect_refused(target, npz_with(arrays, **{name: arr}))


# ----------------------------------------------------------------------------- TOML structure


def _tables(tree: Any, path: tuple[Any, ...] = ()) -> Iterator[tuple[Any, ...]]:
    """Paths of every table (dict) in a TOML/JSON tree, arrays of tables included."""
    if isinstance(tree, dict):
        yield path
        for key, value in tree.items():
            yield from _tables(value, (*path, key))
    elif isinstance(tree, list):
        for i, value in enumerate(tree):
            if isinstance(value, dict):
                yield from _tables(value, (*path, i))


def _leaves(tree: Any, path: tuple[Any, ...] = ()) -> Iterator[tuple[tuple[Any, ...], Any]]:
    """``(path, value)`` of every value that is not a table (arrays count as values)."""
    if isinstance(tree, dict):
        for key, value in tree.items():
            yield from _leaves(value, (*path, key))
    elif isinstance(tree, list) and tree and all(isinstance(v, dict) for v in tree):
        for i, value in enumerate(tree):
            yield from _leaves(value, (*path, i))
    else:
        yield path, tree


def _get(tree: Any, path: tuple[Any, ...]) -> Any:
    for key in path:
        tree = tree[key]
    return tree


def _set(tree: Any, path: tuple[Any, ...], value: Any) -> Any:
    out = copy.deepcopy(tree)
    _get(out, path[:-1])[path[-1]] = value
    return out


def _numbers(tree: Any) -> list[tuple[tuple[Any, ...], Any]]:
    """Every number in the tree (inside arrays too), as ``(path, value)``."""
    found = []

    def walk(node: Any, path: tuple[Any, ...]) -> None:
        if isinstance(node, dict):
            for k, v in node.items():
                walk(v, (*path, k))
        elif isinstance(node, list):
            for i, v in enumerate(node):
                walk(v, (*path, i))
        elif isinstance(node, int | float) and not isinstance(node, bool):
            found.append((path, node))

    walk(tree, ())
    return found


#: Key names that no section knows, hostile ones included.
ODD_KEYS = st.one_of(
    st.sampled_from(["output_dir", "../../etc", "a\nb", "[/x]", "", " ", "seed ", "SEED", "é"]),
    st.text(st.characters(codec="utf-8", exclude_categories=["Cs"]), min_size=1, max_size=12),
)
SCALARS = st.one_of(
    st.integers(*INT64),
    st.floats(allow_nan=True),
    st.booleans(),
    st.text(max_size=8),
    st.lists(st.integers(0, 9), max_size=3),
)
#: Values of a type no field of an arena or a configuration accepts.
WRONG_TYPES = st.sampled_from(
    [{"x": 1}, [{"x": 1}], dt.datetime(1979, 5, 27, 7, 32), dt.date(1979, 5, 27), dt.time(7, 32)]
)


def _toml_tree(target: Target) -> dict[str, Any]:
    return tomllib.loads(target.original.decode("utf-8"))


@pytest.mark.parametrize("kind", TOML_KINDS)
@settings(FUZZ, max_examples=20)
@given(data=st.data())
def test_toml_unknown_key(targets: dict[str, Target], kind: str, data: st.DataObject) -> None:
    """A key no section knows (``output_dir``, a key with a line break, ...), anywhere: refused."""
    counted("toml_unknown_key")
    target = targets[kind]
    tree = _toml_tree(target)
    where = data.draw(st.sampled_from(list(_tables(tree))), label="table")
    table = _get(tree, where)
    key = data.draw(ODD_KEYS.filter(lambda k: k not in table), label="key")
    value = data.draw(SCALARS, label="value")
    bad = _set(tree, (*where, key), value) if where else {**tree, key: value}
    expect_refused(target, tomli_w.dumps(bad).encode("utf-8"))


@pytest.mark.parametrize("kind", TOML_KINDS)
@settings(FUZZ, max_examples=20)
@given(data=st.data())
def test_toml_wrong_type(targets: dict[str, Target], kind: str, data: st.DataObject) -> None:
    """Any value or section replaced by a table, an array of tables or a date/time: refused."""
    counted("toml_wrong_type")
    target = targets[kind]
    tree = _toml_tree(target)
    paths = [p for p, _ in _leaves(tree)] + [p for p in _tables(tree) if p]
    path = data.draw(st.sampled_from(sorted(paths, key=repr)), label="path")
    value = data.draw(WRONG_TYPES.filter(lambda v: v != _get(tree, path)), label="value")
    expect_refused(target, tomli_w.dumps(_set(tree, path, value)).encode("utf-8"))


@pytest.mark.parametrize("kind", TOML_KINDS)
@settings(FUZZ, max_examples=20)
@given(data=st.data())
def test_toml_non_finite_or_negative(
    targets: dict[str, Target], kind: str, data: st.DataObject
) -> None:
    """Any number replaced by NaN or an infinity, any integer by a negative one: refused."""
    counted("toml_number")
    target = targets[kind]
    tree = _toml_tree(target)
    path, old = data.draw(st.sampled_from(_numbers(tree)), label="number")
    if isinstance(old, int):
        value: Any = data.draw(
            st.one_of(st.integers(INT64[0], -1), st.sampled_from([math.nan, math.inf, -math.inf])),
            label="value",
        )
    else:
        value = data.draw(st.sampled_from([math.nan, math.inf, -math.inf]), label="value")
    expect_refused(target, tomli_w.dumps(_set(tree, path, value)).encode("utf-8"))


# --------------------------------------------------------------------------------- JSON structure


#: JSON values of a type no configuration field accepts.
JSON_WRONG = st.sampled_from([{"x": 1}, [[["x"]]]])


@settings(FUZZ, max_examples=40)
@given(data=st.data())
def test_model_json_bad_configuration(targets: dict[str, Target], data: st.DataObject) -> None:
    """``model.json``: an unknown key, a wrong type or a non-finite number in its configuration,
    or a wrong format, version or ``has_rbf``: refused."""
    counted("model_json")
    target = targets["model/model.json"]
    meta = json.loads(target.original)
    how = data.draw(st.sampled_from(["unknown", "type", "number", "header"]), label="how")
    if how == "unknown":
        where = data.draw(st.sampled_from(list(_tables(meta["config"]))), label="table")
        key = data.draw(ODD_KEYS.filter(lambda k: k not in _get(meta["config"], where)))
        bad = _set(meta, ("config", *where, key), data.draw(SCALARS, label="value"))
    elif how == "type":
        paths = [p for p, _ in _leaves(meta["config"])] + [p for p in _tables(meta["config"]) if p]
        path = data.draw(st.sampled_from(sorted(paths, key=repr)), label="path")
        bad = _set(meta, ("config", *path), data.draw(JSON_WRONG, label="value"))
    elif how == "number":
        path, _ = data.draw(st.sampled_from(_numbers(meta["config"])), label="number")
        value: Any = data.draw(st.sampled_from([math.nan, math.inf, -math.inf, -1]), label="value")
        if isinstance(_get(meta["config"], path), float) and value == -1:
            value = math.nan  # a negative float can be valid (a pose); -1 is for integers
        bad = _set(meta, ("config", *path), value)
    else:
        key, value = data.draw(
            st.sampled_from(
                [
                    ("format", "something-else"),
                    ("format", None),
                    ("format_version", 2),
                    ("format_version", "1"),
                    ("format_version", None),
                    ("has_rbf", "yes"),
                    ("has_rbf", 1.5),
                    ("config", None),
                    ("config", [1, 2]),
                ]
            ),
            label="field",
        )
        bad = {**meta, key: value}
    expect_refused(target, json.dumps(bad).encode("utf-8"))


@settings(FUZZ, max_examples=40)
@given(data=st.data())
def test_tasks_json_malformed(targets: dict[str, Target], data: st.DataObject) -> None:
    """``tasks.json``: an entry of the wrong type, a missing field, a pose that is not three
    finite numbers, a task number that is not one of 1..n: refused."""
    counted("tasks_json")
    target = targets["run/tasks.json"]
    tasks = json.loads(target.original)
    i = data.draw(st.integers(0, len(tasks) - 1), label="entry")
    how = data.draw(st.sampled_from(["entry", "missing", "pose", "coordinate", "number", "top"]))
    if how == "entry":
        bad: Any = _set(tasks, (i,), data.draw(st.sampled_from(["x", 3, None, [1, 2], True])))
    elif how == "missing":
        key = data.draw(st.sampled_from(["task", "start", "goal"]))
        bad = _set(tasks, (i,), {k: v for k, v in tasks[i].items() if k != key})
    elif how == "pose":
        key = data.draw(st.sampled_from(["start", "goal"]))
        value: Any = data.draw(st.sampled_from(["x", {"x": 1}, [1.0, 2.0], 5, None]))
        bad = _set(tasks, (i, key), value)
    elif how == "coordinate":
        key = data.draw(st.sampled_from(["start", "goal"]))
        j = data.draw(st.integers(0, 2))
        value = data.draw(st.sampled_from([math.nan, math.inf, -math.inf, "x", None, [1]]))
        bad = _set(tasks, (i, key, j), value)
    elif how == "number":
        value = data.draw(st.sampled_from([0, -1, len(tasks) + 1, 10**30, "x", None, math.inf]))
        bad = _set(tasks, (i, "task"), value)
    else:
        bad = data.draw(st.sampled_from([[], {}, "x", 3, None, {"tasks": tasks}]))
    expect_refused(target, json.dumps(bad).encode("utf-8"))


@settings(FUZZ, max_examples=25)
@given(
    key=st.sampled_from(["explore_s", "train_s", "experiment_s", "sim_time_s"]),
    value=st.sampled_from(["x", [1], {"a": 1}, -1.0, math.nan, math.inf, True, None]),
)
def test_timings_json_malformed(targets: dict[str, Target], key: str, value: Any) -> None:
    """``timings.json``: a duration that is not a non-negative finite number is refused (the
    experiment adds to ``experiment_s``)."""
    counted("timings_json")
    target = targets["run/timings.json"]
    doc = json.loads(target.original)
    expect_refused(target, json.dumps({**doc, key: value}).encode("utf-8"))


# -------------------------------------------------------------------------------------- CSV log


def _csv_rows(target: Target) -> tuple[list[str], list[list[str]]]:
    lines = target.original.decode("utf-8").splitlines()
    comments = [ln for ln in lines if ln.startswith("#") or not ln.strip()]
    rows = [ln.split(",") for ln in lines if ln not in comments]
    return comments, rows


@settings(FUZZ, max_examples=50)
@given(data=st.data())
def test_csv_log_malformed(targets: dict[str, Target], data: st.DataObject) -> None:
    """A robot log with a range that is not a finite non-negative number, an unknown action, a
    bad pose or duration, an unknown, duplicate or missing column, or a ragged row: refused."""
    counted("csv")
    target = targets["log.csv"]
    comments, rows = _csv_rows(target)
    header = rows[0]
    col = {name: i for i, name in enumerate(header)}
    how = data.draw(st.sampled_from(["range", "action", "pose", "duration", "header", "ragged"]))
    r = data.draw(st.integers(1, len(rows) - 2), label="row")  # not the last row (empty action)
    bad = [list(row) for row in rows]
    if how == "range":
        c = data.draw(st.integers(0, 15), label="sensor")
        bad[r][col[f"r{c}"]] = data.draw(
            st.sampled_from(
                ["x", "nan", "inf", "-inf", "-1", "-0.5", "1e400", "", "0x10", "1,5", "--1"]
            )
        )
    elif how == "action":
        bad[r][col["action"]] = data.draw(st.sampled_from(["jump", "4", "-1", "forwards", "0.0"]))
    elif how == "pose":
        name = data.draw(st.sampled_from(["x_m", "y_m", "heading_deg"]))
        bad[r][col[name]] = data.draw(st.sampled_from(["x", "nan", "inf", "1e999"]))
    elif how == "duration":
        bad[r][col["duration_s"]] = data.draw(st.sampled_from(["x", "-1", "inf", "nan"]))
    elif how == "header":
        c = data.draw(st.integers(0, len(header) - 1), label="column")
        bad[0][c] = data.draw(
            st.sampled_from(["r99", "speed", "r0", "action ", "R1", ""]).filter(
                lambda name: name.strip() != header[c]
            )
        )
        if bad[0][c] == "":
            bad[0][c] = "unnamed"
    else:
        bad[r] = bad[r][:-1] if data.draw(st.booleans(), label="shorter") else [*bad[r], "1.0"]
    text = "\n".join([*comments, *(",".join(row) for row in bad)]) + "\n"
    expect_refused(target, text.encode("utf-8"))


# -------------------------------------------------------------------------------- results store

#: Values no run result may hold, per column (stored as they are: CHECK constraints ignored).
BAD_CELLS: dict[str, tuple[Any, ...]] = {
    "task": (0, -1, 1.5, "one", b"\x00"),
    "run": (0, -7, 2.5, "x", b"\x01"),
    "planner": ("bad name!", "", "9lives", b"\xff"),
    "complete": (2, -1, 0.5, "yes"),
    "reason": ("flying", "", 3),
    "actions": (-1, 1.5, "x", b"\x00"),
    "guesses": (-1, 2.5, "many"),
    "plans": (-3, 0.25, "x"),
    "max_radius": (-1, 0.5, "x"),
    "sim_time_s": ("x", b"\x00"),
    "final_distance_m": ("far", b"\x00"),
    "final_heading_error_deg": ("x",),
    "wall_s": ("x",),
    "trajectory": ("x", "{}", "[[1, 2]]", '[["a", 1, 2]]', "[" * 5000, '"x"'),
    "actions_taken": ("x", "[1.5]", "[true]", '"x"', "{}"),
    "radii": ('["x"]', '{"a": 1}', "[", "null"),
    "extra": ("[1]", "x", '{"task": 9}', '{"trajectory": []}', "3"),
}


@settings(FUZZ, max_examples=50)
@given(data=st.data())
def test_results_store_forged_cell(
    targets: dict[str, Target], data: st.DataObject, tmp_path_factory: pytest.TempPathFactory
) -> None:
    """A ``results.sqlite`` whose row holds a value ``add`` would never store (a wrong type, a
    number out of range, text that is not the JSON it should be): reading it is refused."""
    counted("sqlite")
    target = targets["run/results.sqlite"]
    cells = [(c, r) for c, r in sqlite_cells(target.path) if c in BAD_CELLS]
    column, rowid = data.draw(st.sampled_from(cells), label="cell")
    value = data.draw(st.sampled_from(BAD_CELLS[column]), label="value")
    scratch = tmp_path_factory.getbasetemp() / "sqlite_scratch" / "results.sqlite"
    forged = sqlite_with(
        target.original, scratch, f"UPDATE runs SET {column} = ? WHERE rowid = ?", (value, rowid)
    )
    expect_refused(target, forged)


def test_results_store_complete_contradicting_reason(
    targets: dict[str, Target], tmp_path_factory: pytest.TempPathFactory
) -> None:
    """``complete`` flipped so that it contradicts ``reason`` (a goal reached, but incomplete):
    refused, as ``add`` refuses it."""
    target = targets["run/results.sqlite"]
    scratch = tmp_path_factory.getbasetemp() / "sqlite_scratch2" / "results.sqlite"
    forged = sqlite_with(target.original, scratch, "UPDATE runs SET complete = 1 - complete")
    error = expect_refused(target, forged)
    assert "contradicts" in error.message


def test_results_store_extra_column_is_ignored(
    targets: dict[str, Target], tmp_path_factory: pytest.TempPathFactory
) -> None:
    """An unknown column (a later version's) does not change what is read."""
    target = targets["run/results.sqlite"]
    scratch = tmp_path_factory.getbasetemp() / "sqlite_scratch3" / "results.sqlite"
    with target.installed(target.original):
        results, keys = typing.cast(tuple[list[Any], set[Any]], target.load())
    forged = sqlite_with(target.original, scratch, "ALTER TABLE runs ADD COLUMN later TEXT")
    with target.installed(forged):
        results_after, keys_after = typing.cast(tuple[list[Any], set[Any]], target.load())
    assert keys_after == keys and len(results) == 6
    assert json.dumps(results_after) == json.dumps(results)  # (NaN written alike)


# ---------------------------------------------------------------------------------- the count

#: Smallest number of cases the fuzz tests above must have tried when they all ran.
CASE_FLOOR = 1000
_FUZZ_TESTS = (
    "truncated",
    "flipped",
    "encoding",
    "invalid_utf8",
    "json_array_encoding",
    "shape",
    "dtype",
    "non_finite",
    "integers",
    "toml_unknown_key",
    "toml_wrong_type",
    "toml_number",
    "model_json",
    "tasks_json",
    "timings_json",
    "csv",
    "sqlite",
)


def test_zz_enough_cases_were_tried() -> None:
    """When every fuzz test of this module ran, at least :data:`CASE_FLOOR` cases were tried and
    every file type was refused at least once, through the CLI too where it has a command."""
    if not all(EXAMPLES[name] for name in _FUZZ_TESTS):
        pytest.skip("only part of the fuzz tests ran (selection); the floor applies to all")
    counts = totals()
    tried = sum(v.get("refused", 0) + v.get("accepted", 0) for v in counts.values())
    assert tried >= CASE_FLOOR, counts
    for kind in ALL_KINDS:
        assert counts[kind].get("refused", 0) > 0, kind
        if kind != "run/timings.json":
            assert counts[kind].get("cli", 0) > 0, kind
    assert sum(CASES.values()) > 0
