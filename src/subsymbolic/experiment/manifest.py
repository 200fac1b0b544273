"""The run directory's manifest: every file a phase wrote, with its content hash, in one place.

``manifest.json`` binds a run directory's files to the run that made them. Each phase of
:class:`subsymbolic.pipeline.RunDirectory` records what it wrote (:meth:`RunManifest.record`,
one atomic write per phase); every reader of :class:`subsymbolic.experiment.rundir.RunDirFiles`
checks a file against it before using it (:meth:`RunManifest.verify`). A file that changed since
it was recorded (an exploration of another seed copied over ``dataset.npz``, an edited
``arena.toml`` or ``tasks.json``, another model in ``model/``) or one the manifest does not
record (a file copied into the directory) is refused with one line naming it and what to do.

The manifest records ``config.toml``, ``arena.toml``, ``dataset.npz``, ``model/`` (its files'
names and bytes, :func:`model_content_hash`), ``rbf_sweep.csv``, ``tasks.json`` and
``timings.json``. The results store is bound separately: its rows carry the configuration's
fingerprint and the model's hash (:mod:`subsymbolic.experiment.store`). A run directory made
before manifests existed has none: it is adopted as it is the first time a phase opens it
(:meth:`RunManifest.adopt`), and until then its files are read unchecked.

Hashes are cached by the file's identity (size, modification time, inode), so a file is hashed
once per phase, not once per read.

Examples
--------
>>> import tempfile
>>> d = Path(tempfile.mkdtemp())
>>> _ = (d / "tasks.json").write_text("[]")
>>> m = RunManifest(d)
>>> m.record("tasks.json")
>>> m.verify("tasks.json")  # unchanged: nothing happens
>>> _ = (d / "tasks.json").write_text("[1]")
>>> try:
...     m.verify("tasks.json")
... except InputError as e:
...     print(e.message)  # doctest: +ELLIPSIS
tasks.json changed after this run directory's phases wrote it (manifest.json records other...
"""

from __future__ import annotations

import hashlib
import os
from collections.abc import Mapping
from pathlib import Path
from typing import Final

from subsymbolic.errors import InputError
from subsymbolic.experiment.layout import (
    ARENA_FILE,
    CONFIG_FILE,
    DATASET_FILE,
    MANIFEST_FILE,
    MODEL_DIR,
    SWEEP_FILE,
    TASKS_FILE,
    TIMINGS_FILE,
)
from subsymbolic.io import atomic_write_json, file_kind, load_json
from subsymbolic.model_files import ModelFiles

__all__ = [
    "MANIFEST_FORMAT",
    "RECORDED",
    "RunManifest",
    "model_content_hash",
    "verify_run_model",
]

#: The ``format`` of ``manifest.json``.
MANIFEST_FORMAT: Final = "subsymbolic-manifest-1"
#: Every name the manifest records (the directories' files other than the store, lock, report).
RECORDED: Final = (
    CONFIG_FILE, ARENA_FILE, DATASET_FILE, MODEL_DIR, SWEEP_FILE, TASKS_FILE, TIMINGS_FILE
)

_HOW_CHANGED: Final = (
    "put back the file the run made, or delete it to have the phase make it again "
    "(or use a new run directory)"
)
_HOW_FOREIGN: Final = (
    "it was not made by this run directory's phases; delete it to have the phase make it, "
    "or use a new run directory"
)


def model_content_hash(
    model_dir: str | os.PathLike[str], replaced: Mapping[str, bytes] | None = None
) -> str:
    """SHA-256 over the names and bytes of a model directory's files, in name order.

    Two model directories have the same hash exactly when their files are byte-identical
    (saving is deterministic, so the same training gives the same hash). ``replaced`` gives
    the bytes some files would have (the hash the directory will have once they are written;
    a name not in the directory counts as present).

    Examples
    --------
    >>> import tempfile
    >>> d = tempfile.mkdtemp()
    >>> len(model_content_hash(d))
    64
    >>> model_content_hash(d, {"model.json": b"{}"}) == model_content_hash(d)
    False
    """
    root = Path(model_dir)
    swap = dict(replaced or {})
    h = hashlib.sha256()
    for name in ModelFiles.NAMES:
        path = root / name
        if name in swap:
            h.update(name.encode() + b"\0" + swap[name] + b"\0")
            continue
        if file_kind(path) != "file":
            continue
        h.update(name.encode() + b"\0")
        _hash_file(path, h)
        h.update(b"\0")
    return h.hexdigest()


def _hash_file(path: Path, h: hashlib._Hash) -> None:
    try:
        with open(path, "rb") as fh:
            while chunk := fh.read(1 << 20):
                h.update(chunk)
    except OSError as e:
        raise InputError(f"cannot read the file ({e.strerror or e})", path) from None


def _content_hash(path: Path) -> str:
    """``file:<sha256>`` of a file, ``dir:<model hash>`` of a directory, ``other`` else."""
    kind = file_kind(path)
    if kind == "directory":
        return "dir:" + model_content_hash(path)
    if kind == "file":
        h = hashlib.sha256()
        _hash_file(path, h)
        return "file:" + h.hexdigest()
    return "other"


def _identity(path: Path) -> tuple[int, ...] | None:
    """What changes when the file (or, for a directory, any of its model files) is rewritten."""
    try:
        st = path.stat()
    except OSError:
        return None
    ids = [st.st_ino, st.st_size, st.st_mtime_ns, int(path.is_dir())]
    if path.is_dir():
        for name in ModelFiles.NAMES:
            try:
                s = (path / name).stat()
            except OSError:
                ids += [-1]
                continue
            ids += [s.st_ino, s.st_size, s.st_mtime_ns]
    return tuple(ids)


class RunManifest:
    """``manifest.json`` of one run directory: record what the phases wrote, verify reads.

    Parameters
    ----------
    run_dir
        The run directory.
    """

    def __init__(self, run_dir: str | os.PathLike[str]) -> None:
        self.run_dir = Path(run_dir)
        self._cache: dict[str, tuple[tuple[int, ...], str]] = {}

    @property
    def path(self) -> Path:
        """``manifest.json``."""
        return self.run_dir / MANIFEST_FILE

    def exists(self) -> bool:
        """Whether the directory has a manifest (one made before manifests has none)."""
        return file_kind(self.path) != "missing"

    def entries(self) -> dict[str, str]:
        """The recorded hashes by name (``{}`` without a manifest).

        Raises
        ------
        InputError
            Naming ``manifest.json``: not a file, not JSON, another format, a bad entry.
        """
        return self._read()[0]

    def writing(self) -> frozenset[str]:
        """The names a phase announced (:meth:`begin`) and has not recorded yet."""
        return self._read()[1]

    def _read(self) -> tuple[dict[str, str], frozenset[str]]:
        if not self.exists():
            return {}, frozenset()
        data = load_json(self.path)
        files = data.get("files") if isinstance(data, dict) else None
        writing = data.get("writing", []) if isinstance(data, dict) else None
        if (
            not isinstance(data, dict)
            or data.get("format") != MANIFEST_FORMAT
            or not isinstance(files, dict)
            or not all(k in RECORDED and isinstance(v, str) for k, v in files.items())
            or not isinstance(writing, list)
            or not all(isinstance(k, str) and k in RECORDED for k in writing)
        ):
            raise InputError(
                f"not a run-directory manifest of this version (format {MANIFEST_FORMAT!r} "
                "with a 'files' object); it is this program's own file: use a new run "
                "directory",
                self.path,
            )
        return dict(files), frozenset(writing)

    def _write(self, files: Mapping[str, str], writing: frozenset[str]) -> None:
        data: dict[str, object] = {"format": MANIFEST_FORMAT, "files": dict(files)}
        if writing:
            data["writing"] = sorted(writing)
        atomic_write_json(self.path, data)

    def begin(self, *names: str) -> None:
        """Announce that a phase is about to write ``names`` (one atomic write of the manifest).

        Every file is written atomically and then recorded (:meth:`record`); a process killed
        between the two leaves a complete file that the manifest does not record yet. An
        announced name is accepted so (:meth:`verify`) until it is recorded, so the directory
        resumes instead of refusing its own file.
        """
        for name in names:
            if name not in RECORDED:
                raise ValueError(f"{name!r} is not a file the manifest records")
        files, writing = self._read()
        self._write(files, writing | frozenset(names))

    def hash_of(self, name: str) -> str:
        """The content hash of ``name`` as it is now (cached while the file is unchanged)."""
        path = self.run_dir / name
        ident = _identity(path)
        cached = self._cache.get(name)
        if ident is not None and cached is not None and cached[0] == ident:
            return cached[1]
        digest = _content_hash(path)
        if ident is not None:
            self._cache[name] = (ident, digest)
        return digest

    def record(self, *names: str) -> None:
        """Record the named files as they are now (one atomic write of the manifest).

        A name whose file is missing is dropped from the manifest.
        """
        files, writing = self._read()
        for name in names:
            if name not in RECORDED:
                raise ValueError(f"{name!r} is not a file the manifest records")
            if file_kind(self.run_dir / name) == "missing":
                files.pop(name, None)
            else:
                files[name] = self.hash_of(name)
        self._write(files, writing - frozenset(names))

    def adopt(self) -> None:
        """Give a directory without a manifest one that records its files as they are."""
        if not self.exists():
            self.record(*RECORDED)

    def verify(self, name: str) -> None:
        """Refuse ``name`` if it changed since recorded, or if the manifest does not record it
        (a name a phase announced with :meth:`begin` and has not recorded yet is accepted).

        Without a manifest (a directory made before manifests, not yet adopted) and for a
        missing file nothing is checked: the reader reports a missing file in its own words.

        Raises
        ------
        InputError
            Naming the file, saying how to proceed.
        """
        path = self.run_dir / name
        if file_kind(path) == "missing" or not self.exists():
            return
        files, writing = self._read()
        if name in writing:  # its phase was stopped between writing it and recording it
            return
        recorded = files.get(name)
        if recorded is None:
            raise InputError(f"{name} is not in this run directory's {MANIFEST_FILE}: "
                             f"{_HOW_FOREIGN}", path)
        if self.hash_of(name) != recorded:
            raise InputError(
                f"{name} changed after this run directory's phases wrote it ({MANIFEST_FILE} "
                f"records other contents); {_HOW_CHANGED}",
                path,
            )

    def verify_all(self) -> None:
        """:meth:`verify` every name the manifest records and every present file it could."""
        for name in RECORDED:
            self.verify(name)


def verify_run_model(model_dir: str | os.PathLike[str]) -> None:
    """Refuse a run directory's ``model/`` that is not the one its train phase wrote.

    For commands given a model directory (``plan``): a ``model`` folder beside a run
    directory's ``manifest.json`` is checked against it; any other model directory is the
    user's own and is not checked.

    Raises
    ------
    InputError
        Naming the model directory and how to proceed.
    """
    path = Path(model_dir).absolute()
    if path.name == MODEL_DIR and file_kind(path.parent / MANIFEST_FILE) != "missing":
        RunManifest(path.parent).verify(MODEL_DIR)
