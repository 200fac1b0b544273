"""Atomic writes and safe loading of ``.npz`` / JSON files.

Writes go to a temporary file in the destination folder, are flushed to disk, then renamed over the
target, so a reader (or a process killed mid-write) sees either the old file or the new one, never a
half-written one. ``.npz`` files are read with ``allow_pickle=False`` and every array header is
checked against a size limit *before* its data is allocated.
"""

from __future__ import annotations

import contextlib
import contextvars
import csv
import ctypes
import errno
import functools
import io
import json
import os
import shutil
import stat
import sys
import tempfile
import zipfile
from collections.abc import Callable, Iterable, Iterator, Mapping, Sequence
from pathlib import Path
from typing import Any

import numpy as np

from subsymbolic.errors import InputError

#: Largest total size of the arrays in one ``.npz`` file we agree to load (bytes).
MAX_NPZ_BYTES = 1 << 30
#: Most arrays in one ``.npz`` file we agree to load (ours hold a few dozen).
MAX_NPZ_MEMBERS = 4096
#: Largest JSON file we agree to read (bytes).
MAX_JSON_BYTES = 64 << 20


def _current_umask() -> int:
    mask = os.umask(0o022)
    os.umask(mask)
    return mask


#: Permissions of written files: what ``open()`` gives (0666 less the umask), not mkstemp's 0600.
_FILE_MODE = 0o666 & ~_current_umask()


def _fsync_dir(path: Path) -> None:
    with contextlib.suppress(OSError):
        fd = os.open(path, os.O_RDONLY)
        try:
            os.fsync(fd)
        finally:
            os.close(fd)


class WriteError(InputError):
    """An output could not be written (read-only, no space, in the way, ...); nothing changed.

    Raised by the atomic writers of this module for any ``OSError``; the message names the
    output the caller gave (never a temporary file) and says why in plain words
    (:func:`subsymbolic.errors.os_error_message`). The original error is ``__cause__``.
    """

    def __init__(self, error: OSError, path: str | os.PathLike[str]) -> None:
        from subsymbolic.errors import os_error_message

        self.errno = error.errno
        super().__init__(f"cannot write ({os_error_message(error)})", path)


def _make_parent(target: Path) -> None:
    try:
        target.parent.mkdir(parents=True, exist_ok=True)
    except FileExistsError:  # a regular file where a folder should be
        raise WriteError(
            OSError(errno.ENOTDIR, "Not a directory", str(target.parent)), target
        ) from None


#: The writes deferred by the :func:`write_group` block of this context: ``(temporary file,
#: target)`` pairs; None outside a block. Held by the block's context, not by the process: a
#: thread of its own, or a forked renderer (see below), writes outside it.
_GROUP: contextvars.ContextVar[list[tuple[str, Path]] | None] = contextvars.ContextVar(
    "write_group", default=None)


@contextlib.contextmanager
def write_group() -> Iterator[None]:
    """Make the atomic writes inside the block all happen, or none.

    :func:`atomic_write_bytes` (and the functions built on it) called inside the block write and
    sync their temporary files as usual but rename them over their targets only when the block
    ends without an error; on an error every temporary file is removed and no target changes
    (a figure's PNG, PDF and CSV are replaced together or not at all). Code inside the block must
    not read back what it wrote there.

    Examples
    --------
    >>> import tempfile, pathlib
    >>> d = pathlib.Path(tempfile.mkdtemp())
    >>> try:
    ...     with write_group():
    ...         _ = atomic_write_text(d / "a.txt", "a")
    ...         raise RuntimeError("disk trouble")
    ... except RuntimeError:
    ...     pass
    >>> (d / "a.txt").exists()
    False
    """
    if _GROUP.get() is not None:  # nested: the outer group decides
        yield
        return
    group: list[tuple[str, Path]] = []
    token = _GROUP.set(group)
    try:
        yield
    except BaseException:
        _GROUP.reset(token)
        for tmp, _ in group:
            with contextlib.suppress(OSError):
                os.unlink(tmp)
        raise
    _GROUP.reset(token)
    for i, (tmp, target) in enumerate(group):
        try:
            os.replace(tmp, target)
        except OSError as e:
            for later, _ in group[i:]:
                with contextlib.suppress(OSError):
                    os.unlink(later)
            raise WriteError(e, target) from e
        _fsync_dir(target.parent)


def _forget_group_in_child() -> None:
    """A forked child (a figure renderer) renames its own files: it is in no group."""
    _GROUP.set(None)


if hasattr(os, "register_at_fork"):
    os.register_at_fork(after_in_child=_forget_group_in_child)


def atomic_write_bytes(path: str | os.PathLike[str], data: bytes) -> Path:
    """Write ``data`` to ``path`` atomically (temporary file, fsync, rename).

    Raises
    ------
    WriteError
        For any ``OSError`` (an :class:`~subsymbolic.errors.InputError` naming ``path``); the
        target is unchanged and no temporary file is left.
    """
    target = Path(path)
    _make_parent(target)
    try:
        fd, tmp = tempfile.mkstemp(prefix=f".{target.name}.", suffix=".tmp", dir=target.parent)
    except OSError as e:
        raise WriteError(e, target) from e
    try:
        with os.fdopen(fd, "wb") as fh:
            os.fchmod(fh.fileno(), _FILE_MODE)
            fh.write(data)
            fh.flush()
            os.fsync(fh.fileno())
        group = _GROUP.get()
        if group is not None:
            group.append((tmp, target))
            return target
        os.replace(tmp, target)
    except BaseException as e:
        with contextlib.suppress(OSError):
            os.unlink(tmp)
        if isinstance(e, OSError):
            raise WriteError(e, target) from e
        raise
    _fsync_dir(target.parent)
    return target


def atomic_write_text(path: str | os.PathLike[str], text: str) -> Path:
    """Write UTF-8 ``text`` to ``path`` atomically."""
    return atomic_write_bytes(path, text.encode("utf-8"))


def csv_cell(value: Any) -> str:
    """One CSV cell, spelled the same by every CSV file the package writes.

    ``None`` and NaN are empty cells, booleans ``true``/``false``, other floats their shortest
    round-tripping ``repr``, lists, tuples and dicts compact JSON, NumPy scalars as their Python
    value.

    Examples
    --------
    >>> [csv_cell(v) for v in (None, float("nan"), True, 0.1, 3, [1, 2], "a")]
    ['', '', 'true', '0.1', '3', '[1,2]', 'a']
    """
    if isinstance(value, np.generic):
        value = value.item()
    if value is None:
        return ""
    if isinstance(value, bool):
        return "true" if value else "false"
    if isinstance(value, float):
        return "" if value != value else repr(value)
    if isinstance(value, list | tuple | dict):
        return json.dumps(value, separators=(",", ":"), allow_nan=True, default=_json_default)
    return str(value)


def csv_text(header: Sequence[str], rows: Iterable[Sequence[Any]]) -> str:
    """A CSV table (``\\n`` line ends, cells by :func:`csv_cell`) as text.

    Examples
    --------
    >>> print(csv_text(["a", "ok"], [[1.5, True], [None, False]]), end="")
    a,ok
    1.5,true
    ,false
    """
    buf = io.StringIO()
    writer = csv.writer(buf, lineterminator="\n")
    writer.writerow(header)
    for row in rows:
        writer.writerow([csv_cell(v) for v in row])
    return buf.getvalue()


def atomic_write_csv(
    path: str | os.PathLike[str], header: Sequence[str], rows: Iterable[Sequence[Any]]
) -> Path:
    """Write a CSV table (:func:`csv_text`) to ``path`` atomically."""
    return atomic_write_text(path, csv_text(header, rows))


def atomic_write_json(path: str | os.PathLike[str], obj: Any) -> Path:
    """Write ``obj`` as indented JSON to ``path`` atomically."""
    return atomic_write_text(path, json.dumps(obj, indent=2, sort_keys=True, default=_json_default))


def _json_default(obj: Any) -> Any:
    if isinstance(obj, np.generic):
        return obj.item()
    if isinstance(obj, np.ndarray):
        return obj.tolist()
    if isinstance(obj, Path):
        return str(obj)
    raise TypeError(f"not JSON serialisable: {type(obj).__name__}")


def atomic_save_npz(
    path: str | os.PathLike[str], arrays: Mapping[str, np.ndarray], compressed: bool = True
) -> Path:
    """Save ``arrays`` as an ``.npz`` file atomically; object arrays are refused."""
    for name, arr in arrays.items():
        if np.asarray(arr).dtype.hasobject:
            raise ValueError(f"array {name!r} has dtype object; refusing to write a pickle")
    return atomic_write_bytes(path, npz_bytes(arrays, compressed=compressed))


def npz_bytes(arrays: Mapping[str, np.ndarray], compressed: bool = True) -> bytes:
    """The ``.npz`` archive of ``arrays`` as bytes, identical for identical arrays.

    ``np.savez`` stamps each member with the current time; here every member gets a fixed date
    (1980-01-01) and fixed attributes, so the same arrays always give byte-identical files.
    Object arrays are refused.
    """
    buf = io.BytesIO()
    method = zipfile.ZIP_DEFLATED if compressed else zipfile.ZIP_STORED
    with zipfile.ZipFile(buf, mode="w", compression=method) as zf:
        for name, value in arrays.items():
            info = zipfile.ZipInfo(f"{name}.npy", date_time=(1980, 1, 1, 0, 0, 0))
            info.compress_type = method
            info.create_system = 3
            info.external_attr = 0o644 << 16
            with zf.open(info, "w", force_zip64=True) as fh:
                np.lib.format.write_array(fh, np.asarray(value), allow_pickle=False)
    return buf.getvalue()


def save_npz_with_metadata(
    path: str | os.PathLike[str], arrays: Mapping[str, np.ndarray], metadata: Mapping[str, Any]
) -> Path:
    """Save arrays plus a JSON metadata document (stored as a uint8 array ``metadata_json``)."""
    payload = dict(arrays)
    text = json.dumps(metadata, sort_keys=True, default=_json_default)
    payload["metadata_json"] = np.frombuffer(text.encode("utf-8"), dtype=np.uint8)
    return atomic_save_npz(path, payload)


_AT_FDCWD = -100
_RENAME_EXCHANGE = 2


@functools.cache
def _renameat2() -> Any:
    """The C library's ``renameat2`` (Linux), or None where there is none."""
    if not sys.platform.startswith("linux"):
        return None
    try:
        fn = ctypes.CDLL(None, use_errno=True).renameat2
    except (OSError, AttributeError):
        return None
    fn.argtypes = (ctypes.c_int, ctypes.c_char_p, ctypes.c_int, ctypes.c_char_p, ctypes.c_uint)
    fn.restype = ctypes.c_int
    return fn


def _exchange(a: Path, b: Path) -> bool:
    """Swap the existing paths ``a`` and ``b`` in one atomic step.

    Returns False, having changed nothing, where the system or the file system cannot.
    """
    renameat2 = _renameat2()
    if renameat2 is None:
        return False
    if renameat2(_AT_FDCWD, os.fsencode(a), _AT_FDCWD, os.fsencode(b), _RENAME_EXCHANGE) == 0:
        return True
    err = ctypes.get_errno()
    if err in (errno.EINVAL, errno.ENOSYS, errno.EOPNOTSUPP):
        return False
    raise OSError(err, os.strerror(err), str(a), None, str(b))


@contextlib.contextmanager
def atomic_directory(path: str | os.PathLike[str]) -> Iterator[Path]:
    """Build a directory in a temporary sibling, then swap it in place of ``path``.

    Yields the temporary directory to write into. On success the new directory takes the place of
    the old one (if any) in one atomic exchange (Linux ``renameat2(RENAME_EXCHANGE)``) and the old
    one is removed: killed at any point, ``path`` holds the complete old directory or the complete
    new one (or, where there was none, nothing), never a half-written one. Where the exchange is
    not available the old directory is first moved aside to ``.NAME.old-PID``, so there is a brief
    moment in which ``path`` is missing.
    """
    target = Path(path)
    _make_parent(target)
    try:
        tmp = Path(tempfile.mkdtemp(prefix=f".{target.name}.", suffix=".tmp", dir=target.parent))
        os.chmod(tmp, 0o777 & ~_current_umask())
    except OSError as e:
        raise WriteError(e, target) from e
    token = _GROUP.set(None)  # the files inside are renamed into the folder at once
    try:
        yield tmp
        if target.exists() and _exchange(tmp, target):
            _fsync_dir(target.parent)
            # ``tmp`` now holds the old directory (or file).
            if tmp.is_dir() and not tmp.is_symlink():
                shutil.rmtree(tmp, ignore_errors=True)
            else:
                tmp.unlink(missing_ok=True)
            return
        old: Path | None = None
        if target.exists():
            old = target.parent / f".{target.name}.old-{os.getpid()}"
            if old.exists():
                shutil.rmtree(old)
            os.replace(target, old)
        os.replace(tmp, target)
        _fsync_dir(target.parent)
        if old is not None:
            shutil.rmtree(old, ignore_errors=True)
    except BaseException as e:
        shutil.rmtree(tmp, ignore_errors=True)
        if isinstance(e, OSError):
            raise WriteError(e, target) from e
        cause = e.__cause__
        if isinstance(e, WriteError) and isinstance(cause, OSError) and _inside(e.path, tmp):
            # a file of the directory being built: the user's path is the directory's
            raise WriteError(cause, target) from cause
        raise
    finally:
        _GROUP.reset(token)


def _inside(path: str | None, folder: Path) -> bool:
    """Whether ``path`` names ``folder`` or something in it."""
    if path is None:
        return False
    try:
        Path(path).absolute().relative_to(folder.absolute())
    except ValueError:
        return False
    return True


def file_kind(path: str | os.PathLike[str]) -> str:
    """What ``path`` is: ``"missing"``, ``"file"`` (regular), ``"directory"`` or ``"other"``.

    Symbolic links are followed (a dangling one is ``"missing"``). A path that cannot be examined
    at all (a name too long, a loop of links, no permission, a NUL character) raises
    :class:`~subsymbolic.errors.InputError` instead of ``OSError`` / ``ValueError``.

    Examples
    --------
    >>> file_kind("/no/such/file"), file_kind("/")
    ('missing', 'directory')
    """
    try:
        mode = os.stat(path).st_mode
    except (FileNotFoundError, NotADirectoryError):
        return "missing"
    except ValueError:  # an embedded NUL character
        raise InputError("the path contains a NUL character", path) from None
    except OSError as e:
        raise InputError(f"cannot access the path ({e.strerror or e})", path) from None
    if stat.S_ISREG(mode):
        return "file"
    return "directory" if stat.S_ISDIR(mode) else "other"


def _check_file(p: Path) -> None:
    kind = file_kind(p)
    if kind == "missing":
        raise InputError("file not found", p)
    if kind != "file":
        raise InputError("not a regular file", p)


def read_limited(path: str | os.PathLike[str], max_bytes: int) -> bytes:
    """The bytes of a regular file, refused with :class:`InputError` if there are more than
    ``max_bytes``.

    The limit is enforced while reading, not only from the size the file system reports, so a file
    that grows or reports size 0 (``/proc`` files) cannot exhaust memory.

    Examples
    --------
    >>> import tempfile, pathlib
    >>> f = pathlib.Path(tempfile.mkdtemp()) / "a.txt"
    >>> _ = f.write_bytes(b"abc")
    >>> read_limited(f, 10)
    b'abc'
    """
    p = Path(path)
    _check_file(p)
    too_big = f"file is larger than the limit of {max_bytes} bytes"
    try:
        if p.stat().st_size > max_bytes:
            raise InputError(too_big, p)
        chunks: list[bytes] = []
        left = max_bytes + 1
        with open(p, "rb") as fh:
            while left > 0 and (chunk := fh.read(min(left, 1 << 20))):
                chunks.append(chunk)
                left -= len(chunk)
    except OSError as e:
        raise InputError(f"cannot read the file ({e.strerror or e})", p) from None
    if left <= 0:
        raise InputError(too_big, p)
    return b"".join(chunks)


def parse_json(data: bytes | str, path: str | os.PathLike[str] | None = None) -> Any:
    """Decode UTF-8 JSON, every failure an :class:`InputError` naming ``path``.

    Besides syntax errors this refuses invalid UTF-8, nesting too deep to decode, integers too
    long to convert and strings that are not valid Unicode (lone surrogate escapes).

    Examples
    --------
    >>> parse_json(b'{"a": [1, 2]}')
    {'a': [1, 2]}
    """
    try:
        text = data.decode("utf-8") if isinstance(data, bytes) else data
    except UnicodeDecodeError as e:
        raise InputError(f"not UTF-8 text ({e})", path) from None
    try:
        obj = json.loads(text)
        json.dumps(obj, ensure_ascii=False).encode("utf-8")
    except json.JSONDecodeError as e:
        raise InputError(
            f"invalid JSON at line {e.lineno}, column {e.colno}: {e.msg}", path
        ) from None
    except UnicodeEncodeError:
        raise InputError("invalid JSON: a string is not valid Unicode", path) from None
    except RecursionError:
        raise InputError("invalid JSON: nested too deeply", path) from None
    except ValueError as e:  # e.g. an integer of more than 4300 digits
        raise InputError(f"invalid JSON ({e})", path) from None
    return obj


#: Largest ratio of uncompressed to compressed size deflate can reach (about 1032:1), with margin.
_MAX_DEFLATE_RATIO = 1100


def _read_npy_header(
    zf: zipfile.ZipFile, info: zipfile.ZipInfo
) -> tuple[tuple[int, ...], np.dtype, int]:
    """Shape, dtype and header length of one ``.npy`` member, without reading its data."""
    with zf.open(info) as fh:
        version = np.lib.format.read_magic(fh)
        if version == (1, 0):
            shape, _, dtype = np.lib.format.read_array_header_1_0(fh)
        elif version in ((2, 0), (3, 0)):
            shape, _, dtype = np.lib.format.read_array_header_2_0(fh)
        else:  # pragma: no cover - numpy raises before this for unknown versions
            raise ValueError(f"unsupported .npy version {version}")
        header_bytes = fh.tell()
    return tuple(int(s) for s in shape), np.dtype(dtype), header_bytes


def _check_member_size(
    info: zipfile.ZipInfo, name: str, data_bytes: int, header_bytes: int, p: Path
) -> None:
    """Refuse a member that cannot hold the array its header declares (before allocating it)."""
    if info.compress_type not in (zipfile.ZIP_STORED, zipfile.ZIP_DEFLATED):
        raise InputError(f"array {name!r} uses an unsupported compression method", p)
    possible = info.compress_size
    if info.compress_type == zipfile.ZIP_DEFLATED:
        possible = _MAX_DEFLATE_RATIO * info.compress_size + 1024
    if info.file_size > possible or data_bytes > info.file_size - header_bytes:
        held = max(0, min(info.file_size, possible) - header_bytes)
        raise InputError(
            f"array {name!r} declares {data_bytes} bytes but its member holds at most {held}; "
            "truncated or forged",
            p,
        )


def _zip_entry_count(p: Path) -> int | None:
    """The entry count an archive's end record declares, read before its directory is parsed.

    None where it cannot be read this cheaply (no end record in the last 64 KiB, ZIP64): the
    full parse then checks the count.
    """
    try:
        with open(p, "rb") as fh:
            fh.seek(0, os.SEEK_END)
            size = fh.tell()
            fh.seek(max(0, size - (1 << 16) - 22))
            tail = fh.read()
    except OSError:
        return None
    at = tail.rfind(b"PK\x05\x06")
    if at < 0 or len(tail) < at + 22:
        return None
    count = int.from_bytes(tail[at + 10 : at + 12], "little")
    return None if count == 0xFFFF else count


def load_npz(
    path: str | os.PathLike[str],
    max_bytes: int = MAX_NPZ_BYTES,
    check_headers: Callable[[dict[str, tuple[tuple[int, ...], np.dtype]]], None] | None = None,
) -> dict[str, np.ndarray]:
    """Load every array of an ``.npz`` file safely.

    Object arrays (pickles) are refused without being unpickled, and the declared sizes of all
    arrays are checked against ``max_bytes`` before any data is read. ``check_headers`` is given
    every array's declared ``(shape, dtype)`` by name, also before any member is decompressed:
    a reader that knows how its arrays' shapes agree refuses a file whose headers already
    disagree (a small archive declaring large arrays of mismatched shapes) without inflating
    it. Any failure raises :class:`~subsymbolic.errors.InputError` naming the file.
    """
    p = Path(path)
    _check_file(p)
    declared = _zip_entry_count(p)
    if declared is not None and declared > MAX_NPZ_MEMBERS:
        raise InputError(
            f"{declared} members, more than the {MAX_NPZ_MEMBERS} arrays a file may hold", p
        )
    try:
        with zipfile.ZipFile(p) as zf:
            infos = zf.infolist()
            if not infos:
                raise InputError("not an .npz archive (no arrays in it)", p)
            if len(infos) > MAX_NPZ_MEMBERS:
                raise InputError(
                    f"{len(infos)} members, more than the {MAX_NPZ_MEMBERS} arrays a file may hold",
                    p,
                )
            total = 0
            headers: dict[str, tuple[tuple[int, ...], np.dtype]] = {}
            for info in infos:
                if not info.filename.endswith(".npy"):
                    # np.load would hand it back as raw bytes, unchecked and fully decompressed
                    raise InputError(f"member {info.filename!r} is not an array (.npy)", p)
                name = info.filename[:-4]
                shape, dtype, header_bytes = _read_npy_header(zf, info)
                if dtype.hasobject:
                    raise InputError(f"array {name!r} holds Python objects (a pickle); refused", p)
                if any(s < 0 for s in shape):
                    raise InputError(f"array {name!r} has a negative size", p)
                size = int(np.prod(shape, dtype=object)) * dtype.itemsize
                total += size
                if total > max_bytes:
                    raise InputError(
                        f"arrays declare {total} bytes, over the limit of {max_bytes} bytes", p
                    )
                _check_member_size(info, name, size, header_bytes, p)
                headers[name] = (tuple(int(v) for v in shape), dtype)
            if check_headers is not None:
                check_headers(headers)
        with np.load(p, allow_pickle=False) as npz:
            return {name: npz[name] for name in npz.files}
    except InputError:
        raise
    except (zipfile.BadZipFile, zipfile.LargeZipFile, EOFError, OSError, ValueError, KeyError) as e:
        raise InputError(f"corrupt or truncated .npz file ({type(e).__name__}: {e})", p) from None
    except Exception as e:  # zlib.error and friends from corrupted members
        raise InputError(f"cannot read .npz file ({type(e).__name__}: {e})", p) from None


def split_metadata(arrays: dict[str, np.ndarray], path: str | os.PathLike[str]) -> dict[str, Any]:
    """Pop and decode the ``metadata_json`` array written by :func:`save_npz_with_metadata`."""
    raw = arrays.pop("metadata_json", None)
    if raw is None:
        raise InputError("missing metadata (array 'metadata_json')", path)
    if raw.dtype != np.uint8 or raw.ndim != 1:
        raise InputError("metadata array 'metadata_json' must be 1-D uint8", path)
    try:
        meta = parse_json(raw.tobytes(), path)
    except InputError as e:
        raise InputError(f"metadata is not valid UTF-8 JSON ({e.message})", path) from None
    if not isinstance(meta, dict):
        raise InputError("metadata must be a JSON object", path)
    return meta


def load_json(path: str | os.PathLike[str], max_bytes: int = MAX_JSON_BYTES) -> Any:
    """Read a JSON file, with a size limit and errors as :class:`InputError`."""
    p = Path(path)
    return parse_json(read_limited(p, max_bytes), p)


def read_toml(path: str | os.PathLike[str], max_bytes: int = MAX_JSON_BYTES) -> dict[str, Any]:
    """Read a TOML file, with errors as :class:`InputError` naming the file."""
    import tomllib

    p = Path(path)
    data = read_limited(p, max_bytes)
    try:
        return tomllib.loads(data.decode("utf-8"))
    except UnicodeDecodeError as e:
        raise InputError(f"not UTF-8 text ({e})", p) from None
    except RecursionError:
        raise InputError("invalid TOML: nested too deeply", p) from None
    except ValueError as e:  # TOMLDecodeError, or an integer of more than 4300 digits
        raise InputError(f"invalid TOML: {e}", p) from None
