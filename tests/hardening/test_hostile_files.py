"""Hostile files: pickles, memory and zip bombs, oversized or deeply nested text, odd paths, and
configurations that try to write outside their run directory.

Every ``.npz`` loader (``load_npz``, ``Experience.load``, ``PerceptionPredictor.load``, each
``.npz`` of a model directory through ``Model.load``, and the CLI commands that read them) must
refuse such a file with :class:`~subsymbolic.errors.InputError` / exit code 2 *without* running
its payload or allocating what it declares.
"""

from __future__ import annotations

import contextlib
import functools
import json
import os
import pickle
import shutil
import tomllib
import tracemalloc
import typing
from collections.abc import Callable, Iterator
from pathlib import Path
from typing import Any

import numpy as np
import pytest
from fuzz_helpers import (
    assert_cli_refused,
    forge_sizes,
    npy_bytes,
    npy_header,
    npz_members,
    record,
    zip_bomb,
    zip_bytes,
)

from subsymbolic.config import Config, config_to_toml, load_config
from subsymbolic.errors import InputError
from subsymbolic.experiment.executors import Execution
from subsymbolic.exploration import MAX_CSV_BYTES, Experience, explore_arena
from subsymbolic.io import MAX_JSON_BYTES, MAX_NPZ_BYTES, load_json, load_npz, read_toml
from subsymbolic.model import Model
from subsymbolic.pipeline import RunDirectory
from subsymbolic.prediction import PerceptionPredictor
from subsymbolic.world import load_arena
from subsymbolic.world.arena import MAX_ARENA_BYTES

#: Most memory (bytes) a refused hostile file may make a loader allocate.
SMALL_PEAK = 16 << 20
#: A micro configuration: the whole pipeline in well under a second.
MICRO = [
    "exploration.steps=80",
    "som.rows=4",
    "som.cols=4",
    "som.epochs=3",
    "som.radius_start=2",
    "som.learning_rate_step=0.3",
    "rbf.hidden_forward=3",
    "rbf.hidden_backward=3",
    "rbf.hidden_left=3",
    "rbf.hidden_right=3",
    "rbf.max_iterations=20",
    "experiment.tasks=1",
    "experiment.runs=1",
    'experiment.planners=["original"]',
    "experiment.time_limit_s=20",
]


@contextlib.contextmanager
def peak_memory() -> Iterator[list[int]]:
    """Measure the peak of traced allocations inside the block (``result[0]``, bytes)."""
    out = [0]
    tracemalloc.start()
    try:
        yield out
    finally:
        out[0] = tracemalloc.get_traced_memory()[1]
        tracemalloc.stop()


def refused(kind: str, call: Callable[[], object], *fragments: str) -> InputError:
    """``call()`` must raise InputError whose message holds every fragment; counted."""
    with pytest.raises(InputError) as info:
        call()
    for fragment in fragments:
        assert fragment in str(info.value), str(info.value)
    record(_category(kind), "refused")
    return info.value


def _category(kind: str) -> str:
    """``"hostile: pickle"`` for ``"pickle (Model.load som.npz)"``: the counts are per kind."""
    return f"hostile: {kind.split(' (')[0]}"


def cli_refused(kind: str, argv: list[str], *fragments: str) -> str:
    """:func:`~fuzz_helpers.assert_cli_refused`, counted."""
    line = assert_cli_refused(argv, *fragments)
    record(_category(kind), "cli")
    return line


@pytest.fixture(scope="module")
def small_dataset(tmp_path_factory: pytest.TempPathFactory) -> Path:
    path = tmp_path_factory.mktemp("hostile") / "dataset.npz"
    explore_arena("lab", 30, seed=2).save(path)
    return path


@pytest.fixture
def model_copy(tmp_path: Path, tiny_model_dir: Path) -> Path:
    return Path(shutil.copytree(tiny_model_dir, tmp_path / "model"))


# ------------------------------------------------------------------------------ where .npz go

#: The ``.npz`` positions a user can fill: (label, file name inside a model directory or None).
NPZ_POSITIONS = (
    ("load_npz", None),
    ("Experience.load", None),
    ("PerceptionPredictor.load", None),
    ("Model.load dataset.npz", "dataset.npz"),
    ("Model.load som.npz", "som.npz"),
    ("Model.load links.npz", "links.npz"),
    ("Model.load rbf.npz", "rbf.npz"),
)


def _load_at(
    position: str, member: str | None, data: bytes, tmp: Path, model: Path
) -> Callable[[], object]:
    """Write ``data`` where ``position`` reads it; the call that reads it."""
    if member is not None:
        (model / member).write_bytes(data)
        return lambda: Model.load(model)
    path = tmp / "hostile.npz"
    path.write_bytes(data)
    if position == "load_npz":
        return lambda: load_npz(path)
    if position == "Experience.load":
        return lambda: Experience.load(path)
    return lambda: PerceptionPredictor.load(path, n_features=16)


def _cli_commands(path: Path, model: Path, out: Path) -> list[list[str]]:
    """CLI commands that read the ``.npz`` ``path`` (a dataset) or the model directory."""
    return [
        ["dataset", "info", str(path)],
        ["train", str(path), "--out", str(out / "model")],
        ["arena", "show", "lab", "--dataset", str(path), "--out", str(out / "a.png")],
        ["map", "show", str(model), "--out", str(out / "m.png")],
    ]


# ------------------------------------------------------------------------------------ pickles


class _Trap:
    """Unpickling this creates the directory ``marker``: proof that a payload ran."""

    def __init__(self, marker: Path) -> None:
        self.marker = str(marker)

    def __reduce__(self) -> tuple[Any, tuple[str]]:
        return (os.mkdir, (self.marker,))


def _object_array(marker: Path) -> np.ndarray:
    arr = np.empty(3, dtype=object)
    arr[:] = [_Trap(marker), 1, "x"]
    return arr


def _pickle_variants(marker: Path, valid: dict[str, np.ndarray], name: str) -> dict[str, bytes]:
    """Archives that each carry the trap in a different way, in place of array ``name``."""
    members = npz_members(valid)
    raw = pickle.dumps(_object_array(marker), protocol=3)
    record_obj = np.zeros(2, dtype=[("a", "<f8"), ("b", "O")])
    record_obj["b"][0] = _Trap(marker)
    return {
        "object array": zip_bytes(
            {**members, f"{name}.npy": npy_bytes(_object_array(marker), allow_pickle=True)}
        ),
        "record with an object field": zip_bytes(
            {**members, f"{name}.npy": npy_bytes(record_obj, allow_pickle=True)}
        ),
        "raw pickle as a member": zip_bytes({**members, f"{name}.npy": raw}),
        "pickle member without .npy": zip_bytes({**members, "payload": raw}),
        "a bare pickle, no archive": raw,
    }


def test_the_trap_runs_when_unpickled(tmp_path: Path, small_dataset: Path) -> None:
    """The payloads are real: plain unpickling, or NumPy with ``allow_pickle=True``, runs them."""
    marker = tmp_path / "ran"
    pickle.loads(pickle.dumps(_Trap(marker), protocol=3))
    assert marker.is_dir()
    marker.rmdir()
    valid = load_npz(small_dataset)
    archive = _pickle_variants(marker, valid, "action")["object array"]
    (tmp_path / "p.npz").write_bytes(archive)
    with np.load(tmp_path / "p.npz", allow_pickle=True) as npz:
        npz["action"]
    assert marker.is_dir()


@pytest.mark.parametrize(("position", "member"), NPZ_POSITIONS)
def test_pickles_are_refused_unexecuted(
    tmp_path: Path, model_copy: Path, small_dataset: Path, position: str, member: str | None
) -> None:
    """Every way of smuggling a pickle into every ``.npz`` a user gives is refused, and the
    payload never runs (no marker appears)."""
    marker = tmp_path / "payload-ran"
    source = model_copy / member if member else small_dataset
    if position == "PerceptionPredictor.load":
        source = model_copy / "rbf.npz"
    valid = load_npz(source)
    name = sorted(valid)[0]
    for label, data in _pickle_variants(marker, valid, name).items():
        call = _load_at(position, member, data, tmp_path, model_copy)
        error = refused(f"pickle ({position})", call)
        assert not marker.exists(), f"{label}: the payload ran"
        assert str(error.path).endswith(".npz"), (label, str(error))


def test_pickles_through_the_cli(tmp_path: Path, model_copy: Path, small_dataset: Path) -> None:
    """The CLI commands reading a dataset or a model refuse a pickle: exit 2, one line, and the
    payload never runs."""
    marker = tmp_path / "payload-ran"
    hostile = tmp_path / "hostile.npz"
    variants = _pickle_variants(marker, load_npz(small_dataset), "action")
    som_variant = _pickle_variants(marker, load_npz(model_copy / "som.npz"), "weights")
    (model_copy / "som.npz").write_bytes(som_variant["object array"])
    out = tmp_path / "out"
    for data in variants.values():
        hostile.write_bytes(data)
        for argv in _cli_commands(hostile, model_copy, out):
            cli_refused("pickle", argv)
            assert not marker.exists()
    assert not (out / "model").exists()


# -------------------------------------------------------------------------------- memory bombs


def _bomb(shape: tuple[int, ...], data: bytes = b"\0" * 128, name: str = "before") -> bytes:
    return zip_bytes({f"{name}.npy": npy_header(shape) + data})


@pytest.mark.parametrize(("position", "member"), NPZ_POSITIONS)
def test_memory_bomb_refused_before_allocation(
    tmp_path: Path, model_copy: Path, position: str, member: str | None
) -> None:
    """An array header declaring ``(10**12, 16)`` float64 (128 TB) over a few bytes of data is
    refused naming the limit, and nothing near that size is allocated."""
    call = _load_at(position, member, _bomb((10**12, 16)), tmp_path, model_copy)
    with peak_memory() as peak:
        refused(
            f"memory bomb ({position})",
            call,
            f"limit of {MAX_NPZ_BYTES} bytes",
            "128000000000000 bytes",
        )
    assert peak[0] < SMALL_PEAK, peak[0]


FORGED = {
    "declared but absent": (_bomb((64 << 20,)), "declares 536870912 bytes"),
    "negative size": (_bomb((-1, 16)), "negative size"),
    "absurd dimensions": (_bomb((2**40, 2**40, 2**40)), f"limit of {MAX_NPZ_BYTES}"),
    "forged member size": (
        forge_sizes(_bomb((64 << 20,)), "before.npy", (64 << 20) * 8 + 128),
        "truncated or forged",
    ),
}


@pytest.mark.parametrize("label", sorted(FORGED))
def test_forged_headers_refused_before_allocation(tmp_path: Path, label: str) -> None:
    """Headers that lie about the data behind them (more than the member holds, a forged
    uncompressed size in the zip directory, a negative size, absurd dimensions) are refused
    before the array is allocated."""
    archive, fragment = FORGED[label]
    path = tmp_path / "forged.npz"
    path.write_bytes(archive)
    with peak_memory() as peak:
        refused(f"forged header ({label})", lambda: load_npz(path), fragment)
        refused(f"forged header ({label})", lambda: Experience.load(path), fragment)
    assert peak[0] < SMALL_PEAK, (label, peak[0])


def test_sizes_adding_up_past_the_limit(tmp_path: Path) -> None:
    """The limit is on all arrays together: two arrays each within it, over it together."""
    path = tmp_path / "two.npz"
    path.write_bytes(zip_bytes(npz_members({"a": np.zeros(75), "b": np.zeros(75)})))
    assert set(load_npz(path, max_bytes=1200)) == {"a", "b"}
    refused(
        "sizes adding up",
        lambda: load_npz(path, max_bytes=1000),
        "1200 bytes",
        "limit of 1000 bytes",
    )


def test_header_with_code_is_not_evaluated(tmp_path: Path) -> None:
    """An ``.npy`` header is a Python literal; one holding a call is refused, never run."""
    marker = tmp_path / "evaluated"
    text = (
        f"{{'descr': __import__('os').mkdir({str(marker)!r}), 'fortran_order': False, "
        "'shape': (2,)}"
    )
    header = text.encode().ljust(118) + b"\n"
    raw = b"\x93NUMPY\x01\x00" + len(header).to_bytes(2, "little") + header + b"\0" * 16
    path = tmp_path / "code.npz"
    path.write_bytes(zip_bytes({"before.npy": raw}))
    refused("header with code", lambda: load_npz(path), "corrupt")
    assert not marker.exists()


def test_memory_bomb_through_the_cli(tmp_path: Path, model_copy: Path) -> None:
    """``dataset info`` and friends refuse the bomb with one line naming the limit."""
    path = tmp_path / "bomb.npz"
    path.write_bytes(_bomb((10**12, 16)))
    (model_copy / "links.npz").write_bytes(_bomb((10**12, 16), name="source"))
    for argv in _cli_commands(path, model_copy, tmp_path / "out"):
        cli_refused("memory bomb", argv, f"limit of {MAX_NPZ_BYTES} bytes")


# ----------------------------------------------------------------------------------- zip bombs


def test_zip_bomb_over_the_limit(tmp_path: Path) -> None:
    """64 kB of deflated zeros behind a sane header declaring 2 GiB of float64: refused by the
    declared size, naming the limit, without inflating the data."""
    archive = zip_bomb("before.npy", npy_header((2**28,)), 64 << 20)
    assert len(archive) < 200_000  # it is a bomb: about 1000:1
    path = tmp_path / "bomb.npz"
    path.write_bytes(archive)
    with peak_memory() as peak:
        refused("zip bomb", lambda: load_npz(path), f"limit of {MAX_NPZ_BYTES} bytes")
        refused("zip bomb", lambda: Experience.load(path), f"limit of {MAX_NPZ_BYTES} bytes")
    assert peak[0] < SMALL_PEAK, peak[0]
    cli_refused("zip bomb", ["dataset", "info", str(path)], f"limit of {MAX_NPZ_BYTES} bytes")


def test_zip_bomb_with_a_consistent_header(tmp_path: Path) -> None:
    """A consistent 64 MiB array of zeros (64 kB on disk) is refused by a smaller limit, named
    in the message, before it is inflated; within the limit it loads."""
    archive = zip_bomb("before.npy", npy_header((8 << 20,)), 64 << 20)
    path = tmp_path / "zeros.npz"
    path.write_bytes(archive)
    with peak_memory() as peak:
        refused("zip bomb", lambda: load_npz(path, max_bytes=16 << 20), f"limit of {16 << 20}")
    assert peak[0] < SMALL_PEAK, peak[0]
    small = tmp_path / "small.npz"
    small.write_bytes(zip_bomb("before.npy", npy_header((1 << 17,)), 1 << 20))
    assert load_npz(small)["before"].shape == (1 << 17,)


def test_zip_bomb_in_a_member_that_is_not_an_array(tmp_path: Path, small_dataset: Path) -> None:
    """Extra members are not arrays and would be inflated whole by NumPy: refused unread."""
    archive = zip_bomb("junk.bin", b"", 64 << 20, npz_members(load_npz(small_dataset)))
    path = tmp_path / "extra.npz"
    path.write_bytes(archive)
    with peak_memory() as peak:
        refused("zip bomb (extra member)", lambda: load_npz(path), "'junk.bin' is not an array")
        refused("zip bomb (extra member)", lambda: Experience.load(path), "not an array")
    assert peak[0] < SMALL_PEAK, peak[0]


# --------------------------------------------------------------------- oversized or nested text


def _sparse(path: Path, size: int) -> Path:
    """A file of ``size`` bytes that takes no disk space (all zeros)."""
    with open(path, "wb") as fh:
        fh.truncate(size)
    return path


def test_oversized_text_files(tmp_path: Path, model_copy: Path, tiny_config: Config) -> None:
    """TOML and JSON files over 64 MiB (an arena over 4 MiB), and a CSV log over 1 GiB, are
    refused naming the limit, without being read."""
    big_toml = _sparse(tmp_path / "big.toml", MAX_JSON_BYTES + 1)
    big_csv = _sparse(tmp_path / "big.csv", MAX_CSV_BYTES + 1)
    run = tmp_path / "run"
    run.mkdir()
    (run / "config.toml").write_text(config_to_toml(tiny_config), encoding="utf-8")
    limit = f"limit of {MAX_JSON_BYTES} bytes"
    with peak_memory() as peak:
        refused("oversized", lambda: load_arena(big_toml), f"limit of {MAX_ARENA_BYTES} bytes")
        refused("oversized", lambda: load_config(big_toml), limit)
        refused("oversized", lambda: read_toml(big_toml), limit)
        refused("oversized", lambda: Experience.from_csv(big_csv), f"limit of {MAX_CSV_BYTES}")
        _sparse(model_copy / "model.json", MAX_JSON_BYTES + 1)
        refused("oversized", lambda: Model.load(model_copy), limit)
        _sparse(run / "tasks.json", MAX_JSON_BYTES + 1)
        refused("oversized", lambda: RunDirectory(run).tasks(), limit)
        _sparse(run / "timings.json", MAX_JSON_BYTES + 1)
        refused("oversized", lambda: RunDirectory(run).timings(), limit)
        _sparse(run / "config.toml", MAX_JSON_BYTES + 1)
        refused("oversized", lambda: RunDirectory(run), limit)
    assert peak[0] < SMALL_PEAK, peak[0]
    cli_refused("oversized", ["config", "show", str(big_toml)], limit)
    argv = ["import-log", str(big_csv), "--out", str(tmp_path / "o.npz")]
    cli_refused("oversized", argv, f"limit of {MAX_CSV_BYTES}")


def test_size_limit_holds_for_files_that_report_size_zero(tmp_path: Path) -> None:
    """``/proc`` files report size 0; the limit is enforced while reading, not from the size."""
    maps = Path("/proc/self/maps")
    if not maps.is_file() or maps.stat().st_size != 0:
        pytest.skip("needs Linux /proc")
    refused("size 0 but large", lambda: read_toml(maps, max_bytes=64), "limit of 64 bytes")
    refused("size 0 but large", lambda: load_json(maps, max_bytes=64), "limit of 64 bytes")


def _deep_json(depth: int) -> str:
    return "[" * depth + "]" * depth


@pytest.mark.parametrize(
    ("label", "text", "fragment"),
    [
        ("nested too deeply", _deep_json(100_000), "nested too deeply"),
        ("a 5000-digit integer", '{"a": ' + "9" * 5000 + "}", "invalid JSON"),
        ("a lone surrogate", '{"a": "\\ud800"}', "not valid Unicode"),
        ("a NUL", '{"a": 1}\x00', "invalid JSON"),
    ],
)
def test_hostile_json(
    tmp_path: Path, model_copy: Path, tiny_config: Config, label: str, text: str, fragment: str
) -> None:
    """JSON that is valid-looking but breaks decoders (recursion, huge integers, surrogates):
    refused in every JSON file a user gives, and in the JSON stored inside an ``.npz``."""
    path = tmp_path / "h.json"
    path.write_text(text, encoding="utf-8")
    refused(f"json ({label})", lambda: load_json(path), fragment)
    (model_copy / "model.json").write_text(text, encoding="utf-8")
    refused(f"json ({label})", lambda: Model.load(model_copy), fragment)
    run = tmp_path / "run"
    RunDirectory(run, load_config(overrides=MICRO))
    for name in ("tasks.json", "timings.json"):
        (run / name).write_text(text, encoding="utf-8")
    refused(f"json ({label})", lambda: RunDirectory(run).tasks(), fragment)
    refused(f"json ({label})", lambda: RunDirectory(run).timings(), fragment)
    # inside an .npz: the dataset's metadata and the RBF configuration
    raw = np.frombuffer(text.encode("utf-8"), dtype=np.uint8)
    arrays = load_npz(model_copy / "dataset.npz")
    arrays["metadata_json"] = raw
    data = tmp_path / "d.npz"
    data.write_bytes(zip_bytes(npz_members(arrays)))
    refused(f"json in npz ({label})", lambda: Experience.load(data), fragment)
    arrays = load_npz(model_copy / "rbf.npz")
    arrays["rbf_config_json"] = raw
    rbf = tmp_path / "r.npz"
    rbf.write_bytes(zip_bytes(npz_members(arrays)))
    refused(f"json in npz ({label})", lambda: PerceptionPredictor.load(rbf), fragment)


@pytest.mark.parametrize(
    ("label", "text"),
    [
        ("nested arrays", "a = " + "[" * 5000 + "]" * 5000),
        ("nested tables", "a = " + "{b = " * 3000 + "1" + "}" * 3000),
        ("a 5000-digit integer", "seed = " + "9" * 5000),
        ("a NUL", "seed = 1\x00"),
        ("a lone surrogate escape", 'arena = "\\ud800"'),
    ],
)
def test_hostile_toml(tmp_path: Path, tiny_config: Config, label: str, text: str) -> None:
    """TOML that breaks parsers (recursion, huge integers, control characters, surrogates):
    refused as an arena, a configuration and a run directory's configuration."""
    path = tmp_path / "h.toml"
    path.write_text(text, encoding="utf-8")
    refused(f"toml ({label})", lambda: load_arena(path), "invalid TOML")
    refused(f"toml ({label})", lambda: load_config(path), "invalid TOML")
    run = tmp_path / "run"
    run.mkdir()
    (run / "config.toml").write_text(text, encoding="utf-8")
    refused(f"toml ({label})", lambda: RunDirectory(run), "invalid TOML")
    cli_refused("toml", ["config", "show", str(path)], "invalid TOML")


def test_arena_too_large_to_validate(tmp_path: Path) -> None:
    """An arena whose validation would compare tens of millions of edge pairs (a 5000-point task
    area in a 6000-point wall) is refused by its point budget before any geometry is computed;
    a polygon over 1000 points likewise."""
    import math

    def ring(n: int, r: float) -> list[list[float]]:
        return [
            [5 + r * math.cos(2 * math.pi * k / n), 5 + r * math.sin(2 * math.pi * k / n)]
            for k in range(n)
        ]

    doc = {
        "walls": [{"points": ring(6_000, 4.9), "closed": True}],
        "task_area": {"points": ring(5_000, 3.0)},
    }
    import tomli_w

    path = tmp_path / "huge.toml"
    path.write_text(tomli_w.dumps(doc), encoding="utf-8")
    with peak_memory() as peak:
        refused("arena too large", lambda: load_arena(path), "limit of 10000")
    assert peak[0] < 64 << 20, peak[0]
    doc = {
        "walls": [{"points": ring(4, 7.0), "closed": True}],
        "task_area": {"points": ring(1_001, 3.0)},
    }
    path.write_text(tomli_w.dumps(doc), encoding="utf-8")
    refused("arena too large", lambda: load_arena(path), "at most 1000")


# --------------------------------------------------------------------------------------- paths


def _odd_paths(tmp: Path, valid: Path) -> dict[str, tuple[Path, str]]:
    """Paths where a file is expected that are not regular files: (path, expected fragment)."""
    (tmp / "a-directory").mkdir()
    (tmp / "dangling").symlink_to(tmp / "nothing-here")
    (tmp / "loop-a").symlink_to(tmp / "loop-b")
    (tmp / "loop-b").symlink_to(tmp / "loop-a")
    (tmp / "to-directory").symlink_to(tmp / "a-directory")
    os.mkfifo(tmp / "fifo")
    return {
        "directory": (tmp / "a-directory", "not a regular file"),
        "dangling symlink": (tmp / "dangling", "file not found"),
        "symlink loop": (tmp / "loop-a", "cannot access the path"),
        "symlink to a directory": (tmp / "to-directory", "not a regular file"),
        "fifo": (tmp / "fifo", "not a regular file"),
        "name too long": (tmp / ("x" * 300), "cannot access the path"),
        "through a file": (valid / "inside", "file not found"),
    }


FILE_LOADERS: dict[str, Callable[[Path], object]] = {
    "load_arena": load_arena,
    "load_config": load_config,
    "read_toml": read_toml,
    "load_json": load_json,
    "load_npz": load_npz,
    "Experience.load": Experience.load,
    "Experience.from_csv": Experience.from_csv,
    "PerceptionPredictor.load": PerceptionPredictor.load,
}


@pytest.mark.parametrize("loader", sorted(FILE_LOADERS))
def test_paths_that_are_not_files(tmp_path: Path, small_dataset: Path, loader: str) -> None:
    """A directory, a FIFO (which must not block), a dangling symlink, a loop of symlinks, a
    symlink to a directory, a name too long: one clear error each."""
    for label, (path, fragment) in _odd_paths(tmp_path, small_dataset).items():
        error = refused(f"path ({label})", functools.partial(FILE_LOADERS[loader], path), fragment)
        assert error.path is not None, (loader, label)


def test_nul_in_a_path(tmp_path: Path) -> None:
    """A NUL character cannot be in a file name: one clear error, not a ``ValueError``."""
    for loader in FILE_LOADERS.values():
        refused("path (NUL)", functools.partial(loader, tmp_path / "a\x00b"), "NUL character")
    refused("path (NUL)", lambda: load_arena(str(tmp_path / "a\x00b.toml")), "NUL character")


def test_symlink_to_a_valid_file_is_followed(tmp_path: Path, small_dataset: Path) -> None:
    """Symbolic links to regular files are ordinary input (they are followed)."""
    link = tmp_path / "link.npz"
    link.symlink_to(small_dataset)
    assert len(Experience.load(link)) == 30


def test_directory_loaders_refuse_odd_paths(
    tmp_path: Path, small_dataset: Path, model_copy: Path
) -> None:
    """``Model.load`` and ``RunDirectory`` refuse files, FIFOs and loops where a directory is
    expected; the CLI too."""
    (tmp_path / "loop-a").symlink_to(tmp_path / "loop-b")
    (tmp_path / "loop-b").symlink_to(tmp_path / "loop-a")
    os.mkfifo(tmp_path / "fifo")
    refused("dir path", lambda: Model.load(small_dataset), "not a directory")
    refused("dir path", lambda: Model.load(tmp_path / "fifo"), "not a directory")
    refused("dir path", lambda: Model.load(tmp_path / "loop-a"), "cannot access the path")
    refused("dir path", lambda: Model.load(tmp_path / "none"), "model directory not found")
    refused("dir path", lambda: RunDirectory(small_dataset), "is a file, not a directory")
    refused("dir path", lambda: RunDirectory(tmp_path / "fifo"), "is a file, not a directory")
    refused("dir path", lambda: RunDirectory(tmp_path / "loop-a"), "cannot access the path")
    (model_copy / "som.npz").unlink()
    (model_copy / "som.npz").mkdir()
    refused("dir path", lambda: Model.load(model_copy), "som.npz", "not a regular file")
    argv = ["map", "show", str(small_dataset), "--out", str(tmp_path / "m.png")]
    cli_refused("path", argv, "not a directory")
    cli_refused("path", ["dataset", "info", str(tmp_path)], "not a regular file")
    cli_refused("path", ["config", "show", str(tmp_path / "fifo")], "not a regular file")
    cli_refused("path", ["report", str(tmp_path / "loop-a")])


def test_cli_error_line_is_literal(tmp_path: Path) -> None:
    """Brackets, line breaks and terminal escapes in a message (from a file name or a key) are
    printed literally on one line, not read as markup (which used to crash the error printer)
    nor sent to the terminal."""
    odd = tmp_path / "[/x] [bold]y.toml"
    argv = ["config", "show", str(odd)]
    line = cli_refused("cli message", argv, "[/x] [bold]y.toml", "file not found")
    assert line.startswith("error: ")
    bad_key = tmp_path / "key.toml"
    bad_key.write_text('"a\\nb\\u2028c" = 1\n', encoding="utf-8")
    cli_refused("cli message", ["config", "show", str(bad_key)], "a\\nb\\u2028c")
    escape = tmp_path / "\x1b[2Jclear.toml"  # a terminal escape sequence in a file name
    line = cli_refused("cli message", ["config", "show", str(escape)], "\\x1b[2Jclear.toml")
    assert "\x1b" not in line


# ------------------------------------------------------------------------- no escape from runs


def _fields(model: type[Any], prefix: str = "") -> Iterator[tuple[str, Any]]:
    """``(dotted name, annotation)`` of every leaf field of a pydantic model."""
    from pydantic import BaseModel

    for name, info in model.model_fields.items():
        annotation = info.annotation
        if isinstance(annotation, type) and issubclass(annotation, BaseModel):
            yield from _fields(annotation, f"{prefix}{name}.")
        else:
            yield f"{prefix}{name}", annotation


def _holds_free_text(annotation: Any) -> bool:
    """Can a value of this type be an arbitrary string or path (a ``Literal`` cannot)?"""
    if annotation in (str, Path, os.PathLike):
        return True
    if typing.get_origin(annotation) is typing.Literal:
        return False
    return any(_holds_free_text(a) for a in typing.get_args(annotation))


def test_no_configuration_key_names_an_output_path() -> None:
    """The run directory's layout is fixed (``subsymbolic.pipeline``): no configuration value is
    a path that is written to. The only values that can hold free text are ``arena``, an arena
    name or a TOML file that is read, and ``experiment.planners``, names looked up in the planner
    registry (an unknown one is refused)."""
    fields = dict(_fields(Config))
    assert len(fields) > 50
    assert {name for name, annotation in fields.items() if _holds_free_text(annotation)} == {
        "arena",
        "experiment.planners",
    }


def _nested(dotted: str, value: str) -> dict[str, Any]:
    keys = dotted.split(".")
    tree: dict[str, Any] = {keys[-1]: value}
    for key in reversed(keys[:-1]):
        tree = {key: tree}
    return tree


@pytest.mark.parametrize(
    ("key", "value"),
    [
        ("output_dir", "../../etc"),
        ("out", "/tmp/elsewhere"),
        ("experiment.output_dir", "../../etc"),
        ("report.path", "../x.html"),
        ("figures_dir", "/etc"),
    ],
)
def test_output_keys_are_refused(tmp_path: Path, tiny_config: Config, key: str, value: str) -> None:
    """Keys that would name an output path are unknown keys: refused by ``load_config``, by a run
    directory whose ``config.toml`` holds one, by ``config show`` and by ``--set``; nothing is
    written for them."""
    import tomli_w

    path = tmp_path / "c.toml"
    path.write_text(tomli_w.dumps(_nested(key, value)), encoding="utf-8")
    refused("output key", lambda: load_config(path), "Extra inputs are not permitted")
    tree = tomllib.loads(config_to_toml(tiny_config))
    section, _, name = key.rpartition(".")
    (tree.setdefault(section, {}) if section else tree)[name] = value
    run = tmp_path / "run"
    run.mkdir()
    (run / "config.toml").write_text(tomli_w.dumps(tree), encoding="utf-8")
    refused("output key", lambda: RunDirectory(run), "Extra inputs are not permitted")
    assert sorted(p.name for p in run.iterdir()) == ["config.toml"]
    cli_refused("output key", ["config", "show", str(path)], "Extra inputs")
    cli_refused(
        "output key", ["config", "show", "--set", f'{key}="{value}"'], "unknown configuration key"
    )


def _listing(root: Path) -> dict[str, bytes | None]:
    """Every path under ``root`` (links not followed) with the content of regular files."""
    out: dict[str, bytes | None] = {}
    for p in sorted(root.rglob("*")):
        out[str(p.relative_to(root))] = (
            p.read_bytes() if p.is_file() and not p.is_symlink() else None
        )
    return out


def test_run_directory_writes_only_inside_itself(tmp_path: Path) -> None:
    """Every phase of a run (explore, train, tasks, experiment) writes under the run directory
    and nowhere else in its parent."""
    parent = tmp_path / "parent"
    parent.mkdir()
    (parent / "neighbour.txt").write_text("untouched", encoding="utf-8")
    before = _listing(parent)
    rd = RunDirectory(parent / "run", load_config(overrides=MICRO))
    rd.explore()
    rd.train()
    rd.tasks()
    assert rd.experiment(execution=Execution("serial")) == 1
    after = _listing(parent)
    new = set(after) - set(before)
    assert {k: v for k, v in after.items() if k in before} == before
    assert new and all(k == "run" or k.startswith("run/") for k in new), sorted(new)
    assert all((parent / k).resolve().is_relative_to((parent / "run").resolve()) for k in new)


def test_links_planted_in_a_run_directory_do_not_redirect_writes(tmp_path: Path) -> None:
    """Outputs that are symbolic links pointing outside the run directory (planted there, or
    left dangling) are replaced by regular files, or refused (the results store, and a
    ``timings.json`` no phase wrote); what they point to is never written."""
    parent = tmp_path / "parent"
    run = parent / "run"
    run.mkdir(parents=True)
    outside = parent / "outside.json"
    outside.write_text('{"sweep_s": 1.0}', encoding="utf-8")
    for name, target in (
        ("config.toml", "escaped-config.toml"),
        ("arena.toml", "escaped.toml"),
        ("tasks.json", "escaped-tasks.json"),
        ("timings.json", "outside.json"),
    ):
        (run / name).symlink_to(Path("..") / target)
    rd = RunDirectory(run, load_config(overrides=MICRO))
    # a timings.json no phase wrote is not the directory's (issue 24): refused, naming it
    refused("planted link", rd.explore, "timings.json is not in this run directory's manifest")
    (run / "timings.json").unlink()
    rd.explore()  # the exploration was kept: it is not made again
    rd.tasks()
    # SQLite would follow a dangling link and create the store outside: refused instead
    (run / "results.sqlite").symlink_to(Path("..") / "escaped.sqlite")
    refused(
        "planted link",
        lambda: rd.experiment(execution=Execution("serial")),
        "dangling symbolic link",
    )
    assert sorted(p.name for p in parent.iterdir()) == ["outside.json", "run"]
    assert outside.read_text(encoding="utf-8") == '{"sweep_s": 1.0}'
    for name in ("config.toml", "arena.toml", "tasks.json", "timings.json"):
        assert (run / name).is_file() and not (run / name).is_symlink(), name
    assert "sweep_s" not in json.loads((run / "timings.json").read_text(encoding="utf-8"))
