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

from subsymbolic.errors import InputError, check_format_version
from subsymbolic.experiment.layout import ARENA_FILE, GUARD_FILE, LOCK_FILE
from subsymbolic.io import file_kind, load_json
from subsymbolic.model_files import DirectoryFiles, FileName

__all__ = ["StudyFiles", "StudyInfo", "file_sha256", "find_studies", "read_index"]


@dataclass(frozen=True, init=False)
class StudyFiles(DirectoryFiles):
    """The files of the study directory at ``root``."""

    #: ``format`` and ``version`` of ``study.json``.
    FORMAT: ClassVar[str] = "subsymbolic-study"
    VERSION: ClassVar[int] = 1

    index = FileName("study.json", "the design and the finished cells")
    cells = FileName("cells", "one run directory per condition and seed below it", directory=True)
    selection = FileName(
        "selection",
        "the hypothesis study's network-size selections (made before its index), one run "
        "directory per condition whose sweep chose its sizes",
        directory=True,
    )
    csv = FileName("study.csv", "one row per condition, seed and planner")
    markdown = FileName("study.md")
    html = FileName("study.html", "the report, self-contained")
    summary = FileName(
        "study_summary.json", "the report's sentences on where the paper's level is met"
    )
    figures = FileName("figures", directory=True)
    figure = figures.child("study.png", "the study's figure (with its PDF and CSV)")

    def hypothesis(self, suffix: str) -> Path:
        """The hypothesis page's files: ``hypothesis.csv``/``.md``/``.html``, or ``.png``
        (in ``figures/``)."""
        if suffix == ".png":
            return self.figures / "hypothesis.png"
        return self.root / f"hypothesis{suffix}"

    def is_ours(self, name: str) -> bool:
        """A file a study directory may hold before its ``study.json`` exists (lock, guard,
        the index's temporary file)."""
        cls = type(self)
        return name in (LOCK_FILE, GUARD_FILE, cls.selection.name) or (
            name.startswith(f".{cls.index.name}.") and name.endswith(".tmp")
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
    check_format_version(data.get("version"), StudyFiles.VERSION, "study index version", path)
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
