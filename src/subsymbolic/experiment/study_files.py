"""The study directory's on-disk format, and finding the studies beside a run directory.

A study directory (written by :mod:`subsymbolic.studies.study`)::

    study.json                 the index: design (base, conditions, seeds) and finished cells
    cells/c01-.../seed-S/      one run directory per condition and seed
    selection/<condition>/     (hypothesis) the run directory whose sweep chose its sizes
    study.csv, study.md, study.html, study_summary.json, figures/study.png
    hypothesis.csv, hypothesis.md, hypothesis.html, figures/hypothesis.png  (hypothesis only)

:class:`StudyFiles` names every file once; :func:`read_index` validates ``study.json`` wherever
it is read; :func:`find_studies` lists the studies of a run directory's arena for its report.
This module sits below the report (which links the studies) and below the studies themselves.

Examples
--------
>>> files = StudyFiles("runs/study")
>>> files.index.name, files.csv.name, files.figure.parts[-2:]
('study.json', 'study.csv', ('figures', 'study.png'))
"""

from __future__ import annotations

import hashlib
import os
from dataclasses import dataclass
from pathlib import Path
from typing import Any, ClassVar, Final

from subsymbolic.errors import InputError
from subsymbolic.experiment.layout import ARENA_FILE, GUARD_FILE, LOCK_FILE
from subsymbolic.io import file_kind, load_json

__all__ = ["StudyFiles", "StudyInfo", "file_sha256", "find_studies", "read_index"]


@dataclass(frozen=True)
class StudyFiles:
    """The files of the study directory at ``root``."""

    root: Path

    #: ``format`` and ``version`` of ``study.json``.
    FORMAT: ClassVar[str] = "subsymbolic-study"
    VERSION: ClassVar[int] = 1
    INDEX: ClassVar[str] = "study.json"
    CELLS_DIR: ClassVar[str] = "cells"
    #: The hypothesis study's per-condition network-size selections (made before its index).
    SELECTION_DIR: ClassVar[str] = "selection"

    def __init__(self, root: str | os.PathLike[str]) -> None:
        object.__setattr__(self, "root", Path(root))

    @property
    def index(self) -> Path:
        """``study.json``."""
        return self.root / self.INDEX

    @property
    def cells(self) -> Path:
        """``cells/``: one run directory per condition and seed below it."""
        return self.root / self.CELLS_DIR

    @property
    def selection(self) -> Path:
        """``selection/``: one run directory per condition whose sweep chose its sizes."""
        return self.root / self.SELECTION_DIR

    @property
    def csv(self) -> Path:
        """``study.csv``: one row per condition, seed and planner."""
        return self.root / "study.csv"

    @property
    def markdown(self) -> Path:
        """``study.md``."""
        return self.root / "study.md"

    @property
    def html(self) -> Path:
        """``study.html`` (self-contained)."""
        return self.root / "study.html"

    @property
    def summary(self) -> Path:
        """``study_summary.json``: the report's sentences on where the paper's level is met."""
        return self.root / "study_summary.json"

    @property
    def figures(self) -> Path:
        """``figures/``."""
        return self.root / "figures"

    @property
    def figure(self) -> Path:
        """``figures/study.png`` (with its PDF and CSV)."""
        return self.figures / "study.png"

    def hypothesis(self, suffix: str) -> Path:
        """The hypothesis page's files: ``hypothesis.csv``/``.md``/``.html``, or ``.png``
        (in ``figures/``)."""
        if suffix == ".png":
            return self.figures / "hypothesis.png"
        return self.root / f"hypothesis{suffix}"

    def is_ours(self, name: str) -> bool:
        """A file a study directory may hold before its ``study.json`` exists (lock, guard,
        the index's temporary file)."""
        return name in (LOCK_FILE, GUARD_FILE, self.SELECTION_DIR) or (
            name.startswith(f".{self.INDEX}.") and name.endswith(".tmp")
        )


def file_sha256(path: Path) -> str:
    """The SHA-256 of a file's bytes, in hex."""
    return hashlib.sha256(path.read_bytes()).hexdigest()


#: How deep ``study.json`` may nest (a configuration and its overrides need a handful of levels).
MAX_INDEX_DEPTH: Final = 32


def _depth(value: Any) -> int:
    """How deeply lists and objects nest in ``value`` (iteratively: no recursion limit)."""
    deepest, stack = 0, [(value, 0)]
    while stack:
        item, depth = stack.pop()
        deepest = max(deepest, depth)
        if depth > MAX_INDEX_DEPTH:
            break
        if isinstance(item, dict):
            stack.extend((v, depth + 1) for v in item.values())
        elif isinstance(item, list):
            stack.extend((v, depth + 1) for v in item)
    return deepest


def read_index(path: Path) -> dict[str, Any]:
    """``study.json`` at ``path``, checked: nesting depth, format, version, and a design with
    base, conditions and seeds of the right types (the values themselves are checked by the
    study that opens it, naming this file).

    Raises
    ------
    InputError
        Naming the file.
    """
    data = load_json(path)
    if _depth(data) > MAX_INDEX_DEPTH:
        raise InputError(
            f"study index nested more than {MAX_INDEX_DEPTH} levels deep (it is this program's "
            "own file: was it edited by hand?)",
            path,
        )
    if (
        not isinstance(data, dict)
        or data.get("format") != StudyFiles.FORMAT
        or not isinstance(data.get("design"), dict)
        or not isinstance(data.get("cells"), dict)
    ):
        raise InputError(f"not a study index (expected format {StudyFiles.FORMAT!r})", path)
    version = data.get("version")
    if type(version) is not int or version != StudyFiles.VERSION:
        raise InputError(
            f"unsupported study index version {version!r} (this version reads "
            f"{StudyFiles.VERSION})",
            path,
        )
    design = data["design"]
    if not isinstance(design.get("base"), dict):
        raise InputError("malformed study index (no base configuration)", path)
    if not isinstance(design.get("conditions"), list) or not isinstance(design.get("seeds"), list):
        raise InputError("malformed study index (conditions and seeds must be lists)", path)
    return data


@dataclass(frozen=True)
class StudyInfo:
    """A study found by :func:`find_studies`: where it is and what its files are."""

    path: Path
    arenas: tuple[str, ...]
    conditions: int
    seeds: int
    cells_done: int
    csv: Path | None
    markdown: Path | None
    html: Path | None
    figure: Path | None

    @property
    def complete(self) -> bool:
        """Every cell finished."""
        return self.cells_done == self.conditions * self.seeds

    @classmethod
    def from_index(cls, root: Path, data: dict[str, Any]) -> StudyInfo:
        """What :func:`read_index`'s ``data`` says of the study at ``root``."""
        files = StudyFiles(root)
        design = data["design"]
        arenas = {str(design["base"].get("arena", ""))}
        for cond in design["conditions"]:
            for pair in cond.get("overrides", []) if isinstance(cond, dict) else []:
                if isinstance(pair, list) and len(pair) == 2 and pair[0] == "arena":
                    arenas.add(str(pair[1]))
        done = sum(1 for v in data["cells"].values() if isinstance(v, dict) and v.get("done"))

        def exists(p: Path) -> Path | None:
            return p if p.is_file() else None

        return cls(
            path=root,
            arenas=tuple(sorted(arenas)),
            conditions=len(design["conditions"]),
            seeds=len(design["seeds"]),
            cells_done=done,
            csv=exists(files.csv),
            markdown=exists(files.markdown),
            html=exists(files.html),
            figure=exists(files.figure),
        )


def find_studies(run_dir: str | os.PathLike[str]) -> list[StudyInfo]:
    """Studies of the same arena as ``run_dir``, found next to it (for the paper report).

    Looks at the directories beside ``run_dir`` (its parent's sub-directories) and inside it for a
    ``study.json``; a study is of the same arena when one of its cells' ``arena.toml`` has the same
    bytes as ``run_dir/arena.toml`` (the index records their hashes). Unreadable or foreign
    directories are skipped silently.

    Returns
    -------
    list of StudyInfo
        Sorted by path; ``figure``/``html`` are None until the study's report is written.

    Examples
    --------
    >>> import tempfile
    >>> find_studies(tempfile.mkdtemp())
    []
    """
    root = Path(run_dir)
    arena = root / ARENA_FILE
    if file_kind(arena) != "file":
        return []
    try:
        target = file_sha256(arena)
    except OSError:
        return []
    candidates: list[Path] = []
    for base in (root.parent, root):
        try:
            candidates += [p for p in base.iterdir() if p.is_dir() and p != root]
        except OSError:
            continue
    found = []
    for path in sorted(set(candidates)):
        index = StudyFiles(path).index
        if not index.is_file():
            continue
        try:
            data = read_index(index)
            hashes = data.get("arenas")
            if not isinstance(hashes, list) or target not in hashes:
                continue
            found.append(StudyInfo.from_index(path, data))
        except (InputError, OSError, ValueError):
            continue
    return found
