"""The model directory's on-disk format: its file names and format version, in one place.

:class:`ModelFiles` names the files of a model directory (``subsymbolic.model.Model.save``
writes them, ``Model.load`` reads them, the output policy and the run directory's model hash list
them). It imports nothing heavy, so the output policy can ask it before a command loads NumPy.

Examples
--------
>>> files = ModelFiles("model")
>>> files.manifest.name, files.som.name
('model.json', 'som.npz')
>>> ModelFiles.NAMES
('model.json', 'dataset.npz', 'som.npz', 'links.npz', 'rbf.npz')
"""

from __future__ import annotations

import json
import os
import stat
from dataclasses import dataclass
from pathlib import Path
from typing import ClassVar

__all__ = ["MAX_READING", "ModelFiles"]

#: The largest magnitude of a reading the model is trained on, and of a map weight a model
#: directory's reader accepts (``subsymbolic.model.train_model`` refuses a dataset beyond it, so
#: it never writes a model its readers refuse: squares and sums of such values stay finite).
MAX_READING = 1e12


@dataclass(frozen=True)
class ModelFiles:
    """The files of the model directory at ``root``."""

    root: Path

    #: The ``format`` field of ``model.json``.
    FORMAT: ClassVar[str] = "subsymbolic-model"
    #: The ``format_version`` this package writes and reads.
    FORMAT_VERSION: ClassVar[int] = 1
    MANIFEST: ClassVar[str] = "model.json"
    DATASET: ClassVar[str] = "dataset.npz"
    SOM: ClassVar[str] = "som.npz"
    LINKS: ClassVar[str] = "links.npz"
    RBF: ClassVar[str] = "rbf.npz"
    #: Every file a model directory may hold (``rbf.npz`` only for a model with its predictor).
    NAMES: ClassVar[tuple[str, ...]] = (MANIFEST, DATASET, SOM, LINKS, RBF)

    def __init__(self, root: str | os.PathLike[str]) -> None:
        object.__setattr__(self, "root", Path(root))

    @property
    def manifest(self) -> Path:
        """``model.json``: format, configuration, summaries."""
        return self.root / self.MANIFEST

    @property
    def dataset(self) -> Path:
        """``dataset.npz``: the exploration the model was trained on."""
        return self.root / self.DATASET

    @property
    def som(self) -> Path:
        """``som.npz``: the map."""
        return self.root / self.SOM

    @property
    def links(self) -> Path:
        """``links.npz``: the action-links with their counts."""
        return self.root / self.LINKS

    @property
    def rbf(self) -> Path:
        """``rbf.npz``: the four networks and their training curves."""
        return self.root / self.RBF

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
        if self.MANIFEST in regular:
            try:
                small = manifest.stat().st_size < (1 << 26)
                doc = json.loads(manifest.read_bytes().decode("utf-8")) if small else None
            except (OSError, UnicodeDecodeError, ValueError, RecursionError):
                doc = None
            ours = isinstance(doc, dict) and doc.get("format") == self.FORMAT
        return ours, foreign
