"""The output policy of every command that writes, and file-system faults as one clear line.

Every command that writes a file or a directory asks :func:`check_output` first:

* a path that does not exist is created (its missing folders too);
* an existing output of the same kind that this package writes -- a model directory with its
  ``model.json``, a dataset ``.npz`` with its metadata, a PNG/PDF figure, a JSON, CSV or Parquet
  file -- is replaced (atomically, by the writer);
* anything else is refused with :class:`~subsymbolic.errors.InputError` (exit code 2) and left
  untouched: a foreign directory, a file of another kind, a device, FIFO or socket, a path under a
  regular file, the working directory (or a folder holding it), and a path inside a run directory
  that a running experiment holds. ``force=True`` lets a file of another kind be replaced; it
  never lets a directory that is not a model directory this package wrote (one holding any
  other file, a model file that is a directory or a symbolic link, or a ``model.json`` not ours),
  a special file, the working directory or a run directory in use be replaced. The writers
  inside an output directory apply the same rule (``subsymbolic.model.Model.save`` through
  ``subsymbolic.model_files.ModelFiles.state``).

File-system faults are worded by :func:`subsymbolic.errors.os_error_message` and
:func:`subsymbolic.errors.write_error` (the one place that turns an ``OSError`` into words).

Examples
--------
>>> import tempfile, pathlib
>>> d = pathlib.Path(tempfile.mkdtemp())
>>> check_output(d / "new.json", "json")
PosixPath('...new.json')
>>> _ = (d / "notes.txt").write_text("my thesis")
>>> check_output(d / "notes.txt", "json")
Traceback (most recent call last):
...
subsymbolic.errors.InputError: ...notes.txt: output exists and is not a JSON file ...
"""

from __future__ import annotations

import json
import os
import stat
import zipfile
from collections.abc import Iterable
from pathlib import Path
from typing import Final, Literal

from subsymbolic.errors import InputError, write_error
from subsymbolic.experiment.layout import CONFIG_FILE, GUARD_FILE, LOCK_FILE
from subsymbolic.model_files import ModelFiles

#: The kinds of output the package writes.
OutputKind = Literal["model", "dataset", "figure", "animation", "json", "csv", "parquet", "text"]


_KIND_WORDS: Final = {
    "model": "a model directory (with model.json)",
    "dataset": "a dataset (.npz with metadata)",
    "figure": "a figure",
    "animation": "an animation (.gif, .mp4 or .html)",
    "json": "a JSON file",
    "csv": "a CSV file",
    "parquet": "a Parquet file",
    "text": "a text file",
}

# -- what a path holds ----------------------------------------------------------------------------


def _lstat(path: Path) -> os.stat_result | None:
    try:
        return path.stat()
    except (FileNotFoundError, NotADirectoryError):
        return None
    except ValueError:
        raise InputError("the path contains a NUL character", path) from None
    except OSError as e:
        raise write_error(e, path, "cannot examine the output path") from None


def _head(path: Path, n: int) -> bytes:
    try:
        with open(path, "rb") as fh:
            return fh.read(n)
    except OSError as e:
        raise write_error(e, path, "cannot read the existing output") from None


def _tail(path: Path, n: int) -> bytes:
    try:
        with open(path, "rb") as fh:
            fh.seek(0, os.SEEK_END)
            size = fh.tell()
            fh.seek(max(0, size - n))
            return fh.read(n)
    except OSError as e:
        raise write_error(e, path, "cannot read the existing output") from None


def _is_dataset(path: Path) -> bool:
    """A ``.npz`` made by :func:`subsymbolic.io.save_npz_with_metadata` (central directory)."""
    try:
        with zipfile.ZipFile(path) as zf:
            names = zf.namelist()
    except (zipfile.BadZipFile, OSError, ValueError, EOFError):
        return False
    return "metadata_json.npy" in names and all(n.endswith(".npy") for n in names)


def _is_json(path: Path, size: int) -> bool:
    from subsymbolic.io import MAX_JSON_BYTES

    if size > MAX_JSON_BYTES:
        return False
    try:
        json.loads(_head(path, size + 1).decode("utf-8"))
    except (UnicodeDecodeError, ValueError, RecursionError):
        return False
    return True


def _is_text(path: Path, with_comma: bool) -> bool:
    head = _head(path, 1 << 16)
    if b"\0" in head:
        return False
    try:
        text = head.decode("utf-8")
    except UnicodeDecodeError as e:
        if e.start < len(head) - 4:  # not merely a character cut at the end of the sample
            return False
        text = head[: e.start].decode("utf-8")
    return not with_comma or "," in text.split("\n", 1)[0]


def _is_kind(path: Path, kind: str, size: int) -> bool:
    """Whether the regular file ``path`` is an output of ``kind`` (cheap checks only)."""
    if size == 0:
        return True  # an empty file holds nothing to lose
    suffix = path.suffix.lower()
    if kind == "dataset":
        return _is_dataset(path)
    if kind == "figure":
        head = _head(path, 8)
        if suffix == ".pdf":
            return head.startswith(b"%PDF-")
        if suffix == ".csv":
            return _is_text(path, with_comma=True)
        return head == b"\x89PNG\r\n\x1a\n"
    if kind == "animation":
        head = _head(path, 16)
        return (head[:6] in (b"GIF87a", b"GIF89a") or head[4:8] == b"ftyp"
                or head.lower().startswith(b"<!doctype html>"))
    if kind == "json":
        return _is_json(path, size)
    if kind == "csv":
        return _is_text(path, with_comma=True)
    if kind == "parquet":
        return _head(path, 4) == b"PAR1" and _tail(path, 4) == b"PAR1"
    return _is_text(path, with_comma=False)


def _model_dir_state(path: Path) -> tuple[bool, list[str]]:
    """``(is_ours, foreign_entries)`` for an existing directory given as a model output."""
    try:
        return ModelFiles(path).state()
    except OSError as e:
        raise write_error(e, path, "cannot list the existing output") from None


# -- the places that are never replaced -----------------------------------------------------------


def _absolute(path: Path) -> Path:
    return Path(os.path.abspath(path))


def _lock_in_use(lock: Path) -> bool:
    """Whether ``lock`` is an experiment lock held by a live process (or cannot be judged)."""
    from subsymbolic.experiment.lock import lock_holder

    return lock_holder(lock) is not None


def run_directory_in_use(path: str | os.PathLike[str]) -> Path | None:
    """The run directory at or above ``path`` that a running experiment holds, if any.

    Examples
    --------
    >>> import tempfile
    >>> run_directory_in_use(tempfile.mkdtemp()) is None
    True
    """
    p = _absolute(Path(path))
    for folder in (p, *p.parents):
        lock = folder / LOCK_FILE
        if os.path.lexists(lock) and _lock_in_use(lock):
            return folder
    return None


def _check_place(p: Path, what: str, busy_ok: bool = False) -> None:
    """Refuse the working directory, a folder above it, and a path under a regular file."""
    here = _absolute(Path.cwd()) if _cwd_exists() else None
    absolute = _absolute(p)
    if here is not None and (absolute == here or absolute in here.parents):
        raise InputError(
            f"refusing to write {what} over the working directory (or a folder holding it)", p
        )
    for parent in absolute.parents:
        st = _lstat(parent)
        if st is None:
            continue
        if not stat.S_ISDIR(st.st_mode):
            raise InputError(
                f"cannot write {what}: {parent} is not a directory (a file is in the way)", p
            )
        break
    busy = None if busy_ok else run_directory_in_use(p)
    if busy is not None:
        raise InputError(
            f"refusing to write {what} inside the run directory {busy}, which a running "
            "experiment holds; wait for it to end or write elsewhere",
            p,
        )


def _cwd_exists() -> bool:
    try:
        os.getcwd()
    except OSError:
        return False
    return True


def check_output(
    path: str | os.PathLike[str],
    kind: OutputKind,
    *,
    force: bool = False,
    beside: Iterable[str] = (),
    busy_ok: bool = False,
) -> Path:
    """Check that a command may write ``kind`` at ``path``; return the path.

    Parameters
    ----------
    path
        The output the user named.
    kind
        What the command writes there (see :data:`OutputKind`).
    force
        Also replace a file of another kind (never a special file, the working directory, a run
        directory in use, or a directory holding foreign files).
    beside
        Suffixes of further files written next to ``path`` with the same stem (a figure's
        ``.pdf`` and ``.csv``); each is checked as well.
    busy_ok
        Allow a path inside a run directory a running experiment holds (a run directory's own
        read-only products, such as ``export``'s default file).

    Raises
    ------
    InputError
        If the output must not be written (the policy in the module notes); nothing is changed.
    """
    p = Path(path)
    if str(p) == "":
        raise InputError("the output path is empty")
    what = _KIND_WORDS[kind]
    _check_place(p, what, busy_ok)
    targets = [p]
    for suffix in beside:
        sibling = _sibling(p, suffix)
        if sibling not in targets:
            targets.append(sibling)
    for target in targets:
        _check_target(target, kind, what, force)
    return p


def _sibling(p: Path, suffix: str) -> Path:
    """The file a figure writer puts beside ``p``: same stem, another suffix."""
    if p.suffix.lower() in ("", ".png", ".pdf", ".csv"):
        return p.with_suffix(suffix)
    return p.parent / (p.name + suffix)


def _check_target(target: Path, kind: str, what: str, force: bool) -> None:
    st = _lstat(target)
    if st is None:
        return
    mode = st.st_mode
    hint = "; choose another path" + ("" if force else " (or --force to replace it)")
    if stat.S_ISDIR(mode):
        if kind != "model":
            raise InputError(f"output exists and is a directory, not {what}; choose another path",
                             target)
        ours, foreign = _model_dir_state(target)
        if foreign:
            shown = ", ".join(repr(f) for f in foreign[:3]) + (", ..." if len(foreign) > 3 else "")
            raise InputError(
                f"output exists and is a directory holding files that are not a model's "
                f"({shown}); it is never replaced, choose another path",
                target,
            )
        if not ours and os.listdir(target):  # never replaced, also with --force
            raise InputError(
                f"output exists and is a directory that is not {what} this program wrote (its "
                "model.json is not ours); it is never replaced, choose another path",
                target,
            )
        return
    if not stat.S_ISREG(mode):
        raise InputError(
            "output exists and is not a regular file (a device, FIFO or socket); it is never "
            "replaced, choose another path",
            target,
        )
    if kind == "model":
        if st.st_size and not force:
            raise InputError(f"output exists and is a file, not {what}{hint}", target)
        return
    if not force and not _is_kind(target, kind, st.st_size):
        raise InputError(f"output exists and is not {what} this program wrote{hint}", target)


def check_run_directory(path: str | os.PathLike[str]) -> Path:
    """Check that ``path`` may be used as a run directory: missing, empty, or a run directory.

    A directory holding other files is refused (a run directory's files would be mixed into
    it), as is a regular or special file and a path under a regular file.

    Examples
    --------
    >>> import tempfile, pathlib
    >>> d = pathlib.Path(tempfile.mkdtemp())
    >>> check_run_directory(d / "run").name
    'run'
    """
    p = Path(path)
    if str(p) == "":
        raise InputError("the run directory path is empty")
    for parent in _absolute(p).parents:
        st = _lstat(parent)
        if st is None:
            continue
        if not stat.S_ISDIR(st.st_mode):
            raise InputError(
                f"cannot make the run directory: {parent} is not a directory (a file is in the "
                "way)",
                p,
            )
        break
    st = _lstat(p)
    if st is None:
        return p
    if not stat.S_ISDIR(st.st_mode):
        raise InputError("run directory exists and is not a directory", p)
    try:
        entries = os.listdir(p)
    except OSError as e:
        raise write_error(e, p, "cannot list the run directory") from None

    if set(entries) - {LOCK_FILE, GUARD_FILE} and CONFIG_FILE not in entries:
        raise InputError(
            "directory is not empty and is not a run directory (no config.toml); its files are "
            "left alone, choose a new or empty directory",
            p,
        )
    return p


__all__ = [
    "OutputKind",
    "check_output",
    "check_run_directory",
    "run_directory_in_use",
]
