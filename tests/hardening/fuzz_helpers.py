"""Helpers of the fuzzed-loader and hostile-file tests: targets, mutations, outcome checks, counts.

A :class:`Target` is one file a user can hand to subsymbolic (an arena TOML, a model directory's
``som.npz``, a run directory's ``tasks.json``, ...) together with the public API call that reads
it and, where one exists, a CLI command that reads it. The tests corrupt a target's valid bytes,
install them with :meth:`Target.installed` (the original is restored afterwards) and check the
outcome with :func:`expect_refused` (the file is bad: ``InputError``, nothing else) or
:func:`expect_refused_or_valid` (the corruption may have left a valid file, e.g. a flipped digit).

Every case is counted in :data:`CASES` (file type, outcome); ``conftest.py`` prints the totals.
"""

from __future__ import annotations

import contextlib
import io
import os
import shutil
import sqlite3
import zipfile
from collections import Counter
from collections.abc import Callable, Iterator, Mapping
from pathlib import Path
from typing import Any

import numpy as np
from typer.testing import CliRunner

from subsymbolic.cli import app
from subsymbolic.errors import InputError
from subsymbolic.io import npz_bytes

#: Cases tried, by ``(file type, outcome)``; outcomes "refused", "accepted" and "cli".
CASES: Counter[tuple[str, str]] = Counter()
#: Examples run, by test name (the floor check in ``test_fuzz_loaders.py`` uses it).
EXAMPLES: Counter[str] = Counter()
#: Every ``CLI_EVERY``-th refused case of a file type is also run through the CLI.
CLI_EVERY = 6

_runner = CliRunner()


def record(kind: str, outcome: str) -> None:
    """Count one case of file type ``kind``."""
    CASES[(kind, outcome)] += 1


def totals() -> dict[str, dict[str, int]]:
    """``{file type: {outcome: count}}``, sorted by file type."""
    out: dict[str, dict[str, int]] = {}
    for (kind, outcome), n in sorted(CASES.items()):
        out.setdefault(kind, {})[outcome] = n
    return out


# ------------------------------------------------------------------------------------- targets


class Target:
    """One user-supplied file, its valid content, and the calls that read it.

    Parameters
    ----------
    kind
        File type label used in the case counts (``"arena.toml"``, ``"model/som.npz"``, ...).
    path
        Where the file lives in the session's working copy.
    load
        The public API call that reads the file (and everything it depends on).
    cli
        ``argv`` of a CLI command that reads it (exit code 2 expected on bad input), or None.
    bind
        Called after each installed content and after the restore: a run directory's file
        is recorded in the directory's manifest as if its phase had written it, so that the
        readers' own checks of the content are what the case tries (the manifest's refusal of
        a changed file is ``test_issue24_rundir.py``'s).

    Attributes
    ----------
    original
        The valid bytes of the file (read at construction).
    """

    def __init__(
        self,
        kind: str,
        path: Path,
        load: Callable[[], object],
        cli: list[Any] | None = None,
        bind: Callable[[], None] | None = None,
    ) -> None:
        self.kind = kind
        self.bind = bind
        self.path = path
        self.load = load
        self.cli = None if cli is None else [str(a) for a in cli]
        self.original = path.read_bytes()

    def __repr__(self) -> str:  # short: hypothesis prints it in falsifying examples
        return f"Target({self.kind!r})"

    @property
    def is_npz(self) -> bool:
        return self.path.suffix == ".npz"

    @property
    def is_sqlite(self) -> bool:
        return self.path.suffix == ".sqlite"

    @property
    def is_json(self) -> bool:
        return self.path.suffix == ".json"

    def arrays(self) -> dict[str, np.ndarray]:
        """The arrays of a valid ``.npz`` target (a fresh copy each call)."""
        with np.load(io.BytesIO(self.original), allow_pickle=False) as npz:
            return {name: npz[name].copy() for name in npz.files}

    def _clean_sidecars(self) -> None:
        for suffix in ("-wal", "-shm", "-journal"):
            with contextlib.suppress(FileNotFoundError):
                self.path.with_name(self.path.name + suffix).unlink()

    @contextlib.contextmanager
    def installed(self, data: bytes) -> Iterator[Path]:
        """Put ``data`` in place of the file for the duration of the block, then restore it."""
        self._clean_sidecars()
        self.path.write_bytes(data)
        if self.bind is not None:
            self.bind()
        try:
            yield self.path
        finally:
            self._clean_sidecars()
            self.path.write_bytes(self.original)
            if self.bind is not None:
                self.bind()


def expect_refused(target: Target, data: bytes) -> InputError:
    """Install ``data``; the API must raise :class:`InputError` (and the CLI sample exit with 2)."""
    with target.installed(data):
        try:
            target.load()
        except InputError as error:
            _check_message(error)
            record(target.kind, "refused")
            _maybe_cli(target)
            return error
    raise AssertionError(f"{target.kind}: the corrupted file was accepted")


def expect_refused_or_valid(
    target: Target, data: bytes, same_as_original: Callable[[object], bool] | None = None
) -> bool:
    """Install ``data``; the API must raise :class:`InputError` or load it (returns True then).

    ``same_as_original`` (for files whose content is protected by checksums) must hold for what
    was loaded. Any other exception fails the test.
    """
    with target.installed(data):
        try:
            loaded = target.load()
        except InputError as error:
            _check_message(error)
            record(target.kind, "refused")
            _maybe_cli(target)
            return False
        if same_as_original is not None:
            assert same_as_original(loaded), f"{target.kind}: loaded, but differs from the original"
        record(target.kind, "accepted")
        return True


def _check_message(error: InputError) -> None:
    assert error.message.strip(), "an InputError without a message"


def _maybe_cli(target: Target) -> None:
    if target.cli is None or CASES[(target.kind, "refused")] % CLI_EVERY != 1:
        return
    assert_cli_refused(target.cli)
    record(target.kind, "cli")


def run_cli(argv: list[str]) -> tuple[int, str, str]:
    """Run the ``subsymbolic`` CLI in-process; ``(exit code, stdout, stderr)``."""
    result = _runner.invoke(app, [str(a) for a in argv])
    if result.exception is not None and not isinstance(result.exception, SystemExit):
        raise AssertionError(f"CLI {argv} raised {result.exception!r}") from result.exception
    return result.exit_code, result.stdout, result.stderr


def assert_cli_refused(argv: list[str], *fragments: str) -> str:
    """The CLI must end with exit code 2 and one line ``error: ...`` on stderr, no traceback."""
    code, out, err = run_cli(argv)
    lines = err.strip().splitlines()
    assert code == 2, f"exit code {code} for {argv}: {out}{err}"
    assert len(lines) == 1 and lines[0].startswith("error:"), err
    assert "Traceback" not in out + err
    for fragment in fragments:
        assert fragment in lines[0], lines[0]
    return lines[0]


# ----------------------------------------------------------------------------------- mutations


def truncated(data: bytes, at: int) -> bytes:
    """The first ``at`` bytes (``0 <= at < len(data)``)."""
    assert 0 <= at < len(data)
    return data[:at]


def flipped(data: bytes, flips: list[tuple[int, int]]) -> bytes:
    """``data`` with byte ``pos % len`` XOR-ed with ``mask`` (1..255) for each flip."""
    out = bytearray(data)
    for pos, mask in flips:
        out[pos % len(out)] ^= mask
    return bytes(out)


#: Byte sequences that are never valid UTF-8.
INVALID_UTF8: tuple[bytes, ...] = (
    b"\xff",  # never a UTF-8 byte
    b"\x80",  # a continuation byte on its own
    b"\xc0\xaf",  # an overlong encoding of '/'
    b"\xed\xa0\x80",  # an encoded surrogate
    b"\xe2\x82",  # a truncated three-byte sequence
    b"\xf8\x88\x80\x80\x80",  # a five-byte sequence
)


def with_bytes_inserted(data: bytes, at: int, inserted: bytes) -> bytes:
    """``inserted`` put in at offset ``at % (len + 1)``."""
    at %= len(data) + 1
    return data[:at] + inserted + data[at:]


def npz_with(arrays: Mapping[str, np.ndarray], **changes: np.ndarray | None) -> bytes:
    """The ``.npz`` bytes of ``arrays`` with some replaced (or removed, for None)."""
    out = dict(arrays)
    for name, value in changes.items():
        if value is None:
            out.pop(name, None)
        else:
            out[name] = value
    return npz_bytes(out)


def arrays_equal(a: Mapping[str, np.ndarray], b: Mapping[str, np.ndarray]) -> bool:
    """Same names, dtypes, shapes and values (NaN equal to NaN)."""
    if set(a) != set(b):
        return False
    for name in a:
        x, y = np.asarray(a[name]), np.asarray(b[name])
        if x.dtype != y.dtype or x.shape != y.shape:
            return False
        if x.dtype.kind in "fc":
            if not np.array_equal(x, y, equal_nan=True):
                return False
        elif not np.array_equal(x, y):
            return False
    return True


# ------------------------------------------------------------------------------ hostile archives


def npy_header(shape: tuple[int, ...], descr: Any = "<f8", fortran_order: bool = False) -> bytes:
    """A version-1.0 ``.npy`` header declaring ``shape`` and ``descr`` (no data)."""
    buf = io.BytesIO()
    header = {"descr": descr, "fortran_order": fortran_order, "shape": shape}
    np.lib.format.write_array_header_1_0(buf, header)
    return buf.getvalue()


def npy_bytes(array: np.ndarray, allow_pickle: bool = False) -> bytes:
    """One array as ``.npy`` bytes (``allow_pickle`` only to craft hostile files)."""
    buf = io.BytesIO()
    np.lib.format.write_array(buf, array, allow_pickle=allow_pickle)
    return buf.getvalue()


def zip_bytes(members: Mapping[str, bytes], compression: int = zipfile.ZIP_DEFLATED) -> bytes:
    """A zip archive holding ``members`` (name -> raw member bytes)."""
    buf = io.BytesIO()
    with zipfile.ZipFile(buf, "w", compression=compression) as zf:
        for name, data in members.items():
            zf.writestr(name, data)
    return buf.getvalue()


def npz_members(arrays: Mapping[str, np.ndarray]) -> dict[str, bytes]:
    """``{"name.npy": npy bytes}`` of valid arrays, to mix with hostile members."""
    return {f"{name}.npy": npy_bytes(np.asarray(value)) for name, value in arrays.items()}


def forge_sizes(archive: bytes, member: str, file_size: int) -> bytes:
    """``archive`` with ``member``'s recorded uncompressed size set to ``file_size`` (< 4 GiB),
    in its local header and its central-directory entry (CRC and data unchanged)."""
    out = bytearray(archive)
    name = member.encode()
    for signature, size_at, name_len_at, name_at in (
        (b"PK\x03\x04", 22, 26, 30),
        (b"PK\x01\x02", 24, 28, 46),
    ):
        start = 0
        while (pos := out.find(signature, start)) >= 0:
            n = int.from_bytes(out[pos + name_len_at : pos + name_len_at + 2], "little")
            if bytes(out[pos + name_at : pos + name_at + n]) == name:
                out[pos + size_at : pos + size_at + 4] = file_size.to_bytes(4, "little")
            start = pos + 4
    return bytes(out)


# ----------------------------------------------------------------------------------- run files


def copy_tree(src: Path, dst: Path) -> Path:
    """A fresh copy of the directory ``src`` at ``dst``."""
    if dst.exists():
        shutil.rmtree(dst)
    shutil.copytree(src, dst)
    return dst


def sqlite_cells(path: Path) -> list[tuple[str, int]]:
    """``(column, rowid)`` of every cell of the ``runs`` table of a results store."""
    with contextlib.closing(sqlite3.connect(path)) as conn:
        columns = [r[1] for r in conn.execute("PRAGMA table_info(runs)")]
        rowids = [r[0] for r in conn.execute("SELECT rowid FROM runs ORDER BY rowid")]
    return [(c, r) for r in rowids for c in columns]


def sqlite_with(original: bytes, scratch: Path, sql: str, params: tuple[Any, ...] = ()) -> bytes:
    """The bytes of the database ``original`` after running ``sql`` on it (CHECK constraints
    ignored, so that values no writer of subsymbolic would store can be forged)."""
    scratch.parent.mkdir(parents=True, exist_ok=True)
    for suffix in ("", "-wal", "-shm", "-journal"):
        with contextlib.suppress(FileNotFoundError):
            os.unlink(f"{scratch}{suffix}")
    scratch.write_bytes(original)
    with contextlib.closing(sqlite3.connect(scratch, isolation_level=None)) as conn:
        conn.execute("PRAGMA ignore_check_constraints = ON")
        conn.execute("PRAGMA journal_mode = DELETE")
        conn.execute(sql, params)
    return scratch.read_bytes()


def zip_bomb(
    name: str, header: bytes, zeros: int, others: Mapping[str, bytes] | None = None
) -> bytes:
    """A deflated zip member ``name`` holding ``header`` and then ``zeros`` zero bytes (which
    compress about 1000:1), after the members ``others``."""
    buf = io.BytesIO()
    with zipfile.ZipFile(buf, "w", compression=zipfile.ZIP_DEFLATED) as zf:
        for other, data in (others or {}).items():
            zf.writestr(other, data)
        info = zipfile.ZipInfo(name, date_time=(1980, 1, 1, 0, 0, 0))
        info.compress_type = zipfile.ZIP_DEFLATED
        with zf.open(info, "w", force_zip64=True) as fh:
            fh.write(header)
            chunk = bytes(1 << 22)
            for start in range(0, zeros, len(chunk)):
                fh.write(chunk[: min(len(chunk), zeros - start)])
    return buf.getvalue()
