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

import os
from dataclasses import dataclass
from pathlib import Path
from typing import ClassVar

__all__ = ["ModelFiles"]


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
