"""The model directory's on-disk format: its file names and format version, in one place.

:class:`ModelFiles` names the files of a model directory (``subsymbolic.model.Model.save``
writes them, ``Model.load`` reads them, the output policy and the run directory's model hash list
them). It imports nothing heavy, so the output policy can ask it before a command loads NumPy.
:class:`FileName` declares one file of a directory once, with its name and its meaning; every
class naming a directory's files (this one, ``StudyFiles``) is a :class:`DirectoryFiles` built of
them.

Examples
--------
>>> files = ModelFiles("model")
>>> files.manifest.name, files.som.name
('model.json', 'som.npz')
>>> ModelFiles.manifest
FileName('model.json')
>>> ModelFiles.NAMES
('model.json', 'dataset.npz', 'som.npz', 'links.npz', 'rbf.npz')
"""

from __future__ import annotations

import json
import os
import stat
from dataclasses import dataclass
from pathlib import Path
from typing import Any, ClassVar, final, overload

__all__ = ["MAX_READING", "DirectoryFiles", "FileName", "ModelFiles"]

#: The largest magnitude of a reading the model is trained on, and of a map weight a model
#: directory's reader accepts (``subsymbolic.model.train_model`` refuses a dataset beyond it, so
#: it never writes a model its readers refuse: squares and sums of such values stay finite).
MAX_READING = 1e12


@dataclass(frozen=True, init=False)
class DirectoryFiles:
    """The files of the directory at ``root``: the base of every class naming a directory's files.

    A subclass declares each file once, as a :class:`FileName` class attribute.

    Parameters
    ----------
    root
        The directory (it need not exist to name its paths).
    """

    root: Path

    def __init__(self, root: str | os.PathLike[str]) -> None:
        object.__setattr__(self, "root", Path(root))


@final
class FileName:
    """One file (or sub-directory) of a directory, declared once: its name and its meaning.

    A class attribute of a :class:`DirectoryFiles`: read on an instance it is the path
    ``instance.root / name``; read on the class it is this declaration, whose :attr:`name` is the
    bare name (relative to the root) for code that lists or compares names.

    Parameters
    ----------
    name
        The name, relative to the directory (``figures/study.png`` for one below it).
    doc
        What the file holds, for the documentation (its docstring is the name, then this).
    directory
        Whether it is a sub-directory (shown with a trailing ``/``).

    Examples
    --------
    >>> class Files(DirectoryFiles):
    ...     table = FileName("table.csv", "one row per run")
    >>> Files("out").table.as_posix(), Files.table.name
    ('out/table.csv', 'table.csv')
    >>> print(Files.table.__doc__)
    ``table.csv`` — one row per run.
    """

    def __init__(self, name: str, doc: str = "", *, directory: bool = False) -> None:
        self.name = name
        self.directory = directory
        shown = f"``{name}/``" if directory else f"``{name}``"
        # not "name: doc": Napoleon reads an attribute's "x: y" first line as "type: text"
        self.__doc__ = f"{shown} — {doc}." if doc else f"{shown}."

    def child(self, name: str, doc: str = "") -> FileName:
        """The file ``name`` inside this sub-directory.

        Examples
        --------
        >>> FileName("figures", directory=True).child("study.png").name
        'figures/study.png'
        """
        return FileName(f"{self.name}/{name}", doc)

    def __repr__(self) -> str:
        return f"{type(self).__name__}({self.name!r})"

    @overload
    def __get__(self, instance: None, owner: type[Any] | None = None) -> FileName: ...

    @overload
    def __get__(self, instance: DirectoryFiles, owner: type[Any] | None = None) -> Path: ...

    def __get__(
        self, instance: DirectoryFiles | None, owner: type[Any] | None = None
    ) -> FileName | Path:
        return self if instance is None else instance.root / self.name


@dataclass(frozen=True, init=False)
class ModelFiles(DirectoryFiles):
    """The files of the model directory at ``root``."""

    #: The ``format`` field of ``model.json``.
    FORMAT: ClassVar[str] = "subsymbolic-model"
    #: The ``format_version`` this package writes and reads.
    FORMAT_VERSION: ClassVar[int] = 1

    manifest = FileName("model.json", "format, configuration, summaries")
    dataset = FileName("dataset.npz", "the exploration the model was trained on")
    som = FileName("som.npz", "the map")
    links = FileName("links.npz", "the action-links with their counts")
    rbf = FileName("rbf.npz", "the networks and their training curves (NaN: not recorded)")

    #: Every file a model directory may hold (``rbf.npz`` only for a model with its predictor).
    NAMES: ClassVar[tuple[str, ...]] = tuple(f.name for f in (manifest, dataset, som, links, rbf))

    def state(self) -> tuple[bool, list[str]]:
        """``(is_ours, foreign)`` of an existing directory: may a new model replace it?

        ``foreign`` lists every entry this package does not write there: another name, and
        also one of :data:`NAMES` that is not a regular file (a directory, a symbolic link, a
        device). ``is_ours`` is whether ``model.json`` is this package's manifest. A model
        directory is replaced only when it is ours and ``foreign`` is empty (or when empty).

        Raises
        ------
        OSError
            If the directory cannot be listed.

        Examples
        --------
        >>> import tempfile
        >>> d = Path(tempfile.mkdtemp())
        >>> (d / "som.npz").mkdir()
        >>> ModelFiles(d).state()
        (False, ['som.npz (a directory)'])
        """
        foreign: list[str] = []
        regular: set[str] = set()
        for name in sorted(os.listdir(self.root)):
            if name not in self.NAMES:
                foreign.append(name)
                continue
            mode = os.lstat(self.root / name).st_mode
            if stat.S_ISREG(mode):
                regular.add(name)
            elif stat.S_ISLNK(mode):
                foreign.append(f"{name} (a symbolic link)")
            elif stat.S_ISDIR(mode):
                foreign.append(f"{name} (a directory)")
            else:
                foreign.append(f"{name} (not a regular file)")
        ours = False
        manifest = self.manifest
        if manifest.name in regular:
            try:
                small = manifest.stat().st_size < (1 << 26)
                doc = json.loads(manifest.read_bytes().decode("utf-8")) if small else None
            except (OSError, UnicodeDecodeError, ValueError, RecursionError):
                doc = None
            ours = isinstance(doc, dict) and doc.get("format") == self.FORMAT
        return ours, foreign
