"""Sensitivity studies: the whole pipeline for every condition and seed, resumable, on any executor.

A *condition* is a named set of configuration overrides (``{"som.rows": 15, "som.cols": 15}``);
a study runs the whole pipeline -- explore, train, draw the tasks, every run of the experiment --
once for every condition and every seed, each *cell* (condition, seed) in its own
:class:`~subsymbolic.pipeline.RunDirectory`, and reads the results back as plain records.

Layout of a study directory::

    study.json                 the study's index: its design and which cells are finished
    cells/c01-.../seed-S/      one run directory per condition and seed (see subsymbolic.pipeline)
    study.csv, study.md, study.html, figures/study.png   (subsymbolic.report.study_report)

Seeds
-----
Each seed is the root seed of one cell's pipeline (``Config.seed``). :func:`study_seeds` derives
``n`` of them from the study's root seed: the first *is* the root seed (so a condition that
changes nothing gives exactly ``subsymbolic reproduce``'s run of that seed), and seed ``i >= 1``
is the first 32-bit word of ``SeedSequence(root, spawn_key=(STUDY_SPAWN_KEY, i))``. That key is
two elements long, so it never meets the one-element phase keys of :mod:`subsymbolic.seeding` nor
the three-element run keys.

Executors and resuming
----------------------
A cell is the unit of work: :func:`run_all` (serial, local processes or Dask) hands each pending
cell to a worker, which runs the cell's phases in the cell's directory (the runs of one cell
serially), so the cells' directories must be reachable from the workers (always true locally;
a shared file system on a remote cluster). What a cell computes depends on its configuration
only, so every executor gives identical results. The client writes ``study.json`` atomically
after each finished cell. A study killed at any moment and started again finds finished cells in
the index and everything else in the cells' own run directories (each phase and each committed
run is kept), so nothing is lost and nothing is done twice.

Examples
--------
>>> from subsymbolic.config import Config
>>> conds = grid([parse_vary("som.rows,som.cols=10,10;15,15")])
>>> [c.name for c in conds]
['som.rows=10, som.cols=10', 'som.rows=15, som.cols=15']
>>> # study = Study("runs/study", Config(), conds, study_seeds(20031, 3))
>>> # study.run(executor="processes"); records = study.results()
"""

from __future__ import annotations

import hashlib
import itertools
import json
import math
import os
import re
import tomllib
from collections.abc import Callable, Iterable, Mapping, Sequence
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any, cast

import numpy as np

from subsymbolic.config import Config, config_from_dict
from subsymbolic.errors import InputError
from subsymbolic.experiment.executors import EXECUTORS, ExecutorName, run_all
from subsymbolic.experiment.rundir import RunDirFiles
from subsymbolic.experiment.specs import RunSpec
from subsymbolic.io import atomic_write_json, file_kind, load_json
from subsymbolic.seeding import STUDY_SPAWN_KEY, study_seed

__all__ = [
    "INDEX_NAME",
    "STUDY_SPAWN_KEY",
    "Cell",
    "Condition",
    "Factor",
    "Study",
    "StudyInfo",
    "check_executor",
    "find_studies",
    "grid",
    "parse_vary",
    "study_seeds",
]

#: The study's index file, inside the study directory.
INDEX_NAME = "study.json"
#: Format tag and version of ``study.json``.
INDEX_FORMAT = "subsymbolic-study"
INDEX_VERSION = 1
#: The most cells (conditions x seeds) one study may have.
MAX_CELLS = 10_000
#: Spelling of the planner field of the RunSpec that carries a cell to a worker.
_CELL_PLANNER = "cell"

Progress = Callable[[int, int], None]


# -- seeds ----------------------------------------------------------------------------------------


def study_seeds(root_seed: int, n: int) -> list[int]:
    """``n`` distinct root seeds for a study's cells, derived from ``root_seed``.

    The first is ``root_seed`` itself; then :func:`subsymbolic.seeding.study_seed` ``(root_seed,
    i)`` for ``i = 1, 2, ...`` (the first 32-bit word of ``SeedSequence(root_seed,
    spawn_key=(STUDY_SPAWN_KEY, i))``), repeats skipped.

    Examples
    --------
    >>> s = study_seeds(20031, 3)
    >>> s[0], len(set(s)), s == study_seeds(20031, 3)
    (20031, 3, True)
    """
    if isinstance(root_seed, bool) or not isinstance(root_seed, int) or root_seed < 0:
        raise InputError(
            f"the root seed must be a non-negative integer, got {root_seed!r}", "--seed"
        )
    if isinstance(n, bool) or not isinstance(n, int) or not 1 <= n <= MAX_CELLS:
        raise InputError(f"the number of seeds must be 1..{MAX_CELLS}, got {n!r}", "--seeds")
    seeds = [int(root_seed)]
    i = 1
    while len(seeds) < n:
        value = study_seed(root_seed, i)
        if value not in seeds:
            seeds.append(value)
        i += 1
    return seeds


# -- conditions -----------------------------------------------------------------------------------


def _plain_value(value: Any, where: str) -> Any:
    """A JSON-able copy of an override value (TOML scalars and lists)."""
    if isinstance(value, bool | int | float | str) or value is None:
        if isinstance(value, float) and not math.isfinite(value):
            raise InputError(f"{where}: value {value!r} is not finite")
        return value
    if isinstance(value, list | tuple):
        return [_plain_value(v, where) for v in value]
    raise InputError(f"{where}: value {value!r} is not a number, string, boolean or list")


def _check_key(key: str, where: str) -> str:
    if not isinstance(key, str) or not key or any(not p.isidentifier() for p in key.split(".")):
        raise InputError(f"{where}: {key!r} is not a configuration key like som.rows")
    if key == "seed":
        raise InputError(f"{where}: the seed is not a condition; give the seeds with --seeds")
    return key


def _value_text(value: Any) -> str:
    if isinstance(value, str):
        return value
    return json.dumps(value)


@dataclass(frozen=True)
class Condition:
    """A named set of configuration overrides: one column of a study.

    Parameters
    ----------
    name
        A label, unique within the study.
    overrides
        Dotted configuration keys and their values (``{"som.rows": 15}``), applied to the study's
        base configuration. A mapping is accepted and stored as a tuple of pairs.
    levels
        Optional coordinates of the condition in the study's design, ``(factor, level)`` pairs
        such as ``(("som.rows, som.cols", "15, 15"),)``; tables and the figure group by them. With
        none, the figure puts the conditions side by side by name.

    Examples
    --------
    >>> c = Condition("big map", {"som.rows": 40, "som.cols": 40})
    >>> c.overrides
    (('som.rows', 40), ('som.cols', 40))
    """

    name: str
    overrides: tuple[tuple[str, Any], ...] | Mapping[str, Any] = ()
    levels: tuple[tuple[str, str], ...] = ()

    def __post_init__(self) -> None:
        if not isinstance(self.name, str) or not self.name.strip():
            raise InputError(f"a study condition needs a non-empty name, got {self.name!r}")
        pairs = (
            list(self.overrides.items())
            if isinstance(self.overrides, Mapping)
            else list(self.overrides)
        )
        where = f"condition {self.name!r}"
        clean: list[tuple[str, Any]] = []
        for item in pairs:
            if not isinstance(item, tuple | list) or len(item) != 2:
                raise InputError(f"{where}: overrides must be (key, value) pairs, got {item!r}")
            key = _check_key(item[0], where)
            if key in (k for k, _ in clean):
                raise InputError(f"{where}: key {key!r} is set twice")
            clean.append((key, _plain_value(item[1], where)))
        object.__setattr__(self, "overrides", tuple(clean))
        levels = tuple((str(f), str(v)) for f, v in self.levels)
        object.__setattr__(self, "levels", levels)

    def pairs(self) -> tuple[tuple[str, Any], ...]:
        """The overrides as ``(key, value)`` pairs, in order."""
        return cast(tuple[tuple[str, Any], ...], self.overrides)

    def as_dict(self) -> dict[str, Any]:
        """The overrides as a dict."""
        return dict(self.pairs())

    def to_json(self) -> dict[str, Any]:
        """A JSON-able description (as stored in ``study.json``)."""
        return {
            "name": self.name,
            "overrides": [[k, v] for k, v in self.pairs()],
            "levels": [list(lv) for lv in self.levels],
        }

    @classmethod
    def from_json(cls, data: Any) -> Condition:
        """Read :meth:`to_json`'s form back."""
        if not isinstance(data, dict):
            raise InputError("a condition must be a JSON object")
        overrides = data.get("overrides", [])
        levels = data.get("levels", [])
        if not isinstance(overrides, list) or not isinstance(levels, list):
            raise InputError("a condition's overrides and levels must be lists")
        return cls(
            str(data.get("name", "")),
            tuple((p[0], p[1]) for p in overrides if isinstance(p, list) and len(p) == 2),
            tuple((lv[0], lv[1]) for lv in levels if isinstance(lv, list) and len(lv) == 2),
        )


@dataclass(frozen=True)
class Factor:
    """One varied setting: one or more keys that change together, and their levels.

    Examples
    --------
    >>> f = Factor(("som.rows", "som.cols"), ((10, 10), (15, 15)))
    >>> f.label, f.level_label(1)
    ('som.rows, som.cols', '15, 15')
    """

    keys: tuple[str, ...]
    levels: tuple[tuple[Any, ...], ...]

    def __post_init__(self) -> None:
        where = f"--vary {','.join(self.keys)}"
        if not self.keys:
            raise InputError(f"{where}: no key given")
        for key in self.keys:
            _check_key(key, where)
        if len(set(self.keys)) != len(self.keys):
            raise InputError(f"{where}: a key is named twice")
        if not self.levels:
            raise InputError(f"{where}: no values given")
        clean = []
        for level in self.levels:
            if len(level) != len(self.keys):
                raise InputError(
                    f"{where}: a level has {len(level)} values for {len(self.keys)} keys"
                )
            clean.append(tuple(_plain_value(v, where) for v in level))
        texts = [json.dumps(lv) for lv in clean]
        if len(set(texts)) != len(texts):
            raise InputError(f"{where}: a value is given twice")
        object.__setattr__(self, "levels", tuple(clean))

    @property
    def label(self) -> str:
        """The keys, as a column or axis label."""
        return ", ".join(self.keys)

    def level_label(self, i: int) -> str:
        """Level ``i``'s values, as text."""
        return ", ".join(_value_text(v) for v in self.levels[i])


def _parse_value(text: str) -> Any:
    """A value as TOML (``15``, ``0.5``, ``true``, ``"x"``, ``[1, 2]``), else the bare word."""
    raw = text.strip()
    try:
        return tomllib.loads(f"v = {raw}")["v"]
    except tomllib.TOMLDecodeError:
        return raw


def parse_vary(text: str) -> Factor:
    """Parse one ``--vary`` option.

    ``KEY=V1,V2,...`` varies one key. ``KEY1,KEY2=A1,A2;B1,B2`` varies several keys together
    (paired): levels are separated by ``;`` and each has one value per key, or one value for all
    keys (``som.rows,som.cols=10;15``). With one key, ``;`` may separate levels too (for values
    that contain commas, such as lists). Values are read as TOML, else as bare words.

    Raises
    ------
    InputError
        Naming ``--vary`` and what is wrong.

    Examples
    --------
    >>> parse_vary("som.rows=10,15").levels
    ((10,), (15,))
    >>> parse_vary("som.rows,som.cols=10,10;15,15").levels
    ((10, 10), (15, 15))
    >>> parse_vary("som.rows,som.cols=10;15").levels
    ((10, 10), (15, 15))
    """
    example = "e.g. --vary som.rows=10,15 or --vary 'som.rows,som.cols=10,10;15,15'"
    if "=" not in text:
        raise InputError(f"{text!r} is not KEY=VALUES ({example})", "--vary")
    keys_text, values_text = text.split("=", 1)
    keys = tuple(k.strip() for k in keys_text.split(","))
    if not all(keys):
        raise InputError(f"{text!r} has an empty key ({example})", "--vary")
    for key in keys:
        if any(not p.isidentifier() for p in key.split(".")):
            raise InputError(
                f"{text!r}: {key!r} is not a configuration key like som.rows", "--vary"
            )
    if not values_text.strip():
        raise InputError(f"{text!r} gives no values ({example})", "--vary")
    if len(keys) == 1:
        parts = values_text.split(";") if ";" in values_text else values_text.split(",")
        if any(not p.strip() for p in parts):
            raise InputError(f"{text!r} has an empty value ({example})", "--vary")
        levels = tuple((_parse_value(p),) for p in parts)
    else:
        groups = values_text.split(";")
        levels_list = []
        for group in groups:
            values = [v.strip() for v in group.split(",")]
            if any(not v for v in values):
                raise InputError(f"{text!r} has an empty value ({example})", "--vary")
            if len(values) == 1:
                values = values * len(keys)
            if len(values) != len(keys):
                raise InputError(
                    f"{text!r}: level {group.strip()!r} has {len(values)} values for "
                    f"{len(keys)} keys (separate levels with ';', one value per key or one for "
                    f"all: {example})",
                    "--vary",
                )
            levels_list.append(tuple(_parse_value(v) for v in values))
        levels = tuple(levels_list)
    try:
        return Factor(keys, levels)
    except InputError as e:
        raise InputError(f"{text!r}: {e.message.split(': ', 1)[-1]}", "--vary") from None


def grid(factors: Sequence[Factor]) -> list[Condition]:
    """Every combination of the factors' levels, as conditions (the last factor varies fastest).

    No factor gives one condition, ``"base"``, that overrides nothing.

    Examples
    --------
    >>> cs = grid([parse_vary("som.rows=10,15"), parse_vary("exploration.steps=900,2823")])
    >>> len(cs), cs[1].name
    (4, 'som.rows=10, exploration.steps=2823')
    """
    if not factors:
        return [Condition("base")]
    seen: set[str] = set()
    for f in factors:
        for key in f.keys:
            if key in seen:
                raise InputError(f"key {key!r} is varied twice", "--vary")
            seen.add(key)
    conditions = []
    for idx in itertools.product(*(range(len(f.levels)) for f in factors)):
        overrides: list[tuple[str, Any]] = []
        levels: list[tuple[str, str]] = []
        for f, i in zip(factors, idx, strict=True):
            overrides += list(zip(f.keys, f.levels[i], strict=True))
            levels.append((f.label, f.level_label(i)))
        name = ", ".join(f"{k}={_value_text(v)}" for k, v in overrides)
        conditions.append(Condition(name, tuple(overrides), tuple(levels)))
    return conditions


# -- configurations -------------------------------------------------------------------------------


def _apply(base: dict[str, Any], condition: Condition) -> dict[str, Any]:
    """``base`` (a configuration tree) with the condition's overrides set; keys must exist."""
    tree = json.loads(json.dumps(base))
    where = f"condition {condition.name!r}"
    for key, value in condition.pairs():
        node = tree
        parts = key.split(".")
        for depth, part in enumerate(parts):
            if not isinstance(node, dict) or part not in node:
                known = ", ".join(sorted(node)) if isinstance(node, dict) else ""
                section = ".".join(parts[:depth]) or "the configuration"
                raise InputError(
                    f"{where}: unknown configuration key {key!r} ({section} has: {known})"
                )
            if depth == len(parts) - 1:
                if isinstance(node[part], dict):
                    raise InputError(f"{where}: {key!r} is a section, not a value")
                node[part] = value
            else:
                node = node[part]
    return tree


def _slug(text: str, limit: int = 60) -> str:
    slug = re.sub(r"[^A-Za-z0-9._-]+", "-", text).strip("-.")
    return slug[:limit].rstrip("-.") or "base"


def _file_sha256(path: Path) -> str:
    return hashlib.sha256(path.read_bytes()).hexdigest()


@dataclass(frozen=True)
class Cell:
    """One condition at one seed: one run directory of the study."""

    condition_index: int
    seed_index: int
    condition: Condition
    seed: int
    config: Config
    path: Path

    @property
    def files(self) -> RunDirFiles:
        """The cell's run directory: its layout and readers."""
        return RunDirFiles(self.path)

    @property
    def key(self) -> str:
        """``c01-.../seed-S``: the cell's directory relative to ``cells/``, its key in the index."""
        return f"{self.path.parent.name}/{self.path.name}"

    @property
    def spec(self) -> RunSpec:
        """The RunSpec that carries this cell through :func:`run_all` (condition, ``cell``, seed
        index, both from 1)."""
        return RunSpec(self.condition_index + 1, _CELL_PLANNER, self.seed_index + 1)


@dataclass(frozen=True)
class _Payload:
    """What every worker of a study gets once: the cells and what to do in each."""

    cells: dict[RunSpec, tuple[str, Config]]
    sweep_sizes: tuple[int, ...] | None
    reports: bool


def _run_cell(payload: _Payload, spec: RunSpec) -> dict[str, Any]:
    """Run one cell's whole pipeline in its run directory (the executors' run function)."""
    from subsymbolic.pipeline import RunDirectory

    path, config = payload.cells[spec]
    rd = RunDirectory(path, config)
    rd.train()
    if payload.sweep_sizes is not None:
        rd.sweep(payload.sweep_sizes)
    rd.tasks()
    made = rd.experiment(executor="serial")
    if payload.reports:
        rd.report()
    return {"key": spec.key, "made": made, "runs": rd.count()}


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


class Study:
    """A sensitivity study: every condition at every seed, each a whole pipeline run.

    Parameters
    ----------
    path
        The study directory (created by :meth:`run`).
    base_config
        The configuration every condition starts from; its ``seed`` is the study's root seed
        (recorded, but each cell's own seed comes from ``seeds``).
    conditions
        The conditions, with distinct names (see :func:`grid`).
    seeds
        Distinct non-negative root seeds, one pipeline per condition and seed
        (see :func:`study_seeds`).

    Raises
    ------
    InputError
        Before anything is written: a condition's key is unknown, a value is invalid for the
        configuration (pydantic validation of every cell), an arena cannot be read, or the
        directory holds a different study.
    """

    def __init__(
        self,
        path: str | os.PathLike[str],
        base_config: Config,
        conditions: Sequence[Condition],
        seeds: Sequence[int],
    ) -> None:
        self.path = Path(path)
        kind = file_kind(self.path)
        if kind not in ("missing", "directory"):
            raise InputError("study directory is a file, not a directory", self.path)
        self.base_config = base_config
        self.conditions = tuple(conditions)
        if not self.conditions:
            raise InputError("a study needs at least one condition")
        names = [c.name for c in self.conditions]
        if len(set(names)) != len(names):
            dup = next(n for n in names if names.count(n) > 1)
            raise InputError(f"condition name {dup!r} is used twice")
        self.seeds = tuple(seeds)
        if not self.seeds:
            raise InputError("a study needs at least one seed", "--seeds")
        for s in self.seeds:
            if isinstance(s, bool) or not isinstance(s, int | np.integer) or s < 0:
                raise InputError(f"seeds must be non-negative integers, got {s!r}", "--seeds")
        self.seeds = tuple(int(s) for s in self.seeds)
        if len(set(self.seeds)) != len(self.seeds):
            raise InputError("seeds must be distinct", "--seeds")
        if len(self.conditions) * len(self.seeds) > MAX_CELLS:
            raise InputError(
                f"{len(self.conditions)} conditions x {len(self.seeds)} seeds is more than "
                f"{MAX_CELLS} cells"
            )
        self.cells = self._make_cells()
        self._check_arenas()
        self._check_index()

    # -- construction ----------------------------------------------------------------------------
    def _make_cells(self) -> list[Cell]:
        base = self.base_config.model_dump(mode="json")
        cells = []
        width = max(2, len(str(len(self.conditions))))
        for ci, cond in enumerate(self.conditions):
            tree = _apply(base, cond)
            folder = f"c{ci + 1:0{width}d}-{_slug(cond.name)}"
            for si, seed in enumerate(self.seeds):
                tree["seed"] = seed
                config = config_from_dict(tree, f"study condition {cond.name!r}")
                path = self.path / "cells" / folder / f"seed-{seed}"
                cells.append(Cell(ci, si, cond, seed, config, path))
        return cells

    def _check_arenas(self) -> None:
        from subsymbolic.world import load_arena

        checked: set[str] = set()
        for cell in self.cells:
            if cell.config.arena in checked or cell.files.arena_path.exists():
                continue
            load_arena(cell.config.arena)
            checked.add(cell.config.arena)

    def design(self) -> dict[str, Any]:
        """The study's design as stored in ``study.json`` (base, conditions, seeds)."""
        return {
            "base": self.base_config.model_dump(mode="json"),
            "conditions": [c.to_json() for c in self.conditions],
            "seeds": list(self.seeds),
        }

    @property
    def index_path(self) -> Path:
        """``study.json``."""
        return self.path / INDEX_NAME

    def _read_index(self) -> dict[str, Any] | None:
        if not self.index_path.exists():
            return None
        data = load_json(self.index_path)
        if (
            not isinstance(data, dict)
            or data.get("format") != INDEX_FORMAT
            or not isinstance(data.get("design"), dict)
            or not isinstance(data.get("cells"), dict)
        ):
            raise InputError(
                f"not a study index (expected format {INDEX_FORMAT!r})", self.index_path
            )
        return data

    def _check_index(self) -> None:
        data = self._read_index()
        if data is None:
            if self.path.is_dir() and any(
                not _ours(p.name) for p in self.path.iterdir()
            ):
                raise InputError(
                    "directory exists and is not a study (no study.json); use a new directory",
                    self.path,
                )
            return
        stored, mine = data["design"], self.design()
        differs = [
            what
            for what in ("conditions", "seeds")
            if _canonical(stored.get(what)) != _canonical(mine[what])
        ]
        base = stored.get("base")
        # compared as validated configurations, as run directories compare theirs
        if not isinstance(base, dict) or (
            config_from_dict(base, self.index_path).fingerprint()
            != self.base_config.fingerprint()
        ):
            differs.insert(0, "base configuration")
        if differs:
            raise InputError(
                "study directory holds a different study (its design in study.json differs: "
                f"{', '.join(differs)}); use a new directory, or the same options (or none, "
                "to resume it as it is)",
                self.index_path,
            )

    @classmethod
    def open(cls, path: str | os.PathLike[str]) -> Study:
        """The study in ``path``, as its ``study.json`` describes it."""
        root = Path(path)
        index = root / INDEX_NAME
        if file_kind(index) != "file":
            raise InputError("not a study directory (no study.json); run `subsymbolic study`", root)
        data = load_json(index)
        design = data.get("design") if isinstance(data, dict) else None
        if not isinstance(design, dict) or not isinstance(design.get("base"), dict):
            raise InputError(f"not a study index (expected format {INDEX_FORMAT!r})", index)
        base = config_from_dict(design["base"], index)
        raw_conditions = design.get("conditions")
        raw_seeds = design.get("seeds")
        if not isinstance(raw_conditions, list) or not isinstance(raw_seeds, list):
            raise InputError("malformed study index (conditions and seeds must be lists)", index)
        try:
            conditions = [Condition.from_json(c) for c in raw_conditions]
        except InputError as e:
            raise InputError(f"malformed study index ({e})", index) from None
        return cls(root, base, conditions, raw_seeds)

    # -- the index -------------------------------------------------------------------------------
    def done(self) -> set[str]:
        """Keys of the cells the index records as finished."""
        data = self._read_index()
        if data is None:
            return set()
        return {k for k, v in data["cells"].items() if isinstance(v, dict) and v.get("done")}

    def _write_index(self, cells: Mapping[str, Any]) -> None:
        atomic_write_json(
            self.index_path,
            {
                "format": INDEX_FORMAT,
                "version": INDEX_VERSION,
                "design": self.design(),
                "arenas": sorted(self._arena_hashes()),
                "cells": dict(cells),
            },
        )

    def _arena_hashes(self) -> set[str]:
        out = set()
        for cell in self.cells:
            arena = cell.files.arena_path
            if arena.exists():
                out.add(_file_sha256(arena))
        return out

    # -- running ---------------------------------------------------------------------------------
    def run(
        self,
        *,
        executor: ExecutorName | None = None,
        workers: int | None = None,
        scheduler: str | None = None,
        progress: Progress | None = None,
        sweep_sizes: tuple[int, ...] | None = None,
        reports: bool = False,
        retries: int = 2,
    ) -> int:
        """Run every cell not yet finished; returns how many cells were finished now.

        Parameters
        ----------
        executor, workers, scheduler, retries
            As for :func:`~subsymbolic.experiment.executors.run_all`; one cell is one unit of
            work (its runs are made serially in the worker).
        progress
            Called as ``progress(done, total)`` with cells finished (including earlier ones).
        sweep_sizes
            Also make each cell's Fig. 6 sweep with these hidden-unit counts (default: not).
        reports
            Also write each cell's ``report.md``/``report.html`` with its figures (default: not).
        """
        from subsymbolic.experiment.store import acquire_lock
        from subsymbolic.pipeline import RunDirectory

        check_executor(executor, scheduler)
        self.path.mkdir(parents=True, exist_ok=True)
        with acquire_lock(self.path):
            self._check_index()
            data = self._read_index()
            status: dict[str, Any] = dict(data["cells"]) if data is not None else {}
            self._write_index(status)
            # Refuse a cell directory of another configuration before anything else is written.
            for cell in self.cells:
                if cell.files.config_path.exists():
                    RunDirectory(cell.path, cell.config)
            for cell in self.cells:
                if not cell.files.config_path.exists():
                    RunDirectory(cell.path, cell.config)
            self._write_index(status)  # now with the arenas' hashes
            finished = self.done()
            todo = [c for c in self.cells if c.key not in finished]
            total = len(self.cells)
            already = total - len(todo)
            if progress is not None:
                progress(already, total)
            if not todo:
                return 0
            payload = _Payload(
                {c.spec: (str(c.path.resolve()), c.config) for c in todo}, sweep_sizes, reports
            )
            by_spec = {c.spec: c for c in todo}
            made = 0
            for spec, result in run_all(
                _run_cell,
                payload,
                [c.spec for c in todo],
                executor=executor,
                workers=workers,
                scheduler=scheduler,
                retries=retries,
                progress=None
                if progress is None
                else (lambda done, _n: progress(already + done, total)),
            ):
                cell = by_spec[spec]
                status[cell.key] = {
                    "done": True,
                    "runs": int(result.get("runs", 0)),
                    "made": int(result.get("made", 0)),
                }
                self._write_index(status)
                made += 1
            return made

    # -- results ---------------------------------------------------------------------------------
    def factor_keys(self) -> list[str]:
        """Every configuration key a condition overrides, in first-seen order."""
        keys: list[str] = []
        for cond in self.conditions:
            for key, _ in cond.pairs():
                if key not in keys:
                    keys.append(key)
        return keys

    def results(self) -> list[dict[str, Any]]:
        """One record per cell and planner: what ``study.csv`` holds.

        Each record: ``condition`` (name), ``condition_index`` (from 1), one field per
        overridden key (the cell's value), ``seed``, ``seed_index`` (from 1), ``planner``,
        ``n`` (runs), ``failures``, ``failure_rate_pct``, ``no_plan``, ``timeout`` (end reasons
        of the failures), ``n_complete``, ``mean_actions`` and ``sd_actions`` (over the complete
        runs; NaN where fewer than one / two), ``runs_expected`` and ``run_dir`` (relative to the
        study). Cells without results yet give records with ``n == 0``.
        """
        from subsymbolic.experiment.store import ResultsStore

        keys = self.factor_keys()
        out = []
        for cell in self.cells:
            store = cell.files.store_path
            runs: list[dict[str, Any]] = []
            if store.exists():
                with ResultsStore.open_readonly(store) as s:
                    runs = s.results()
            exp = cell.config.experiment
            for planner in exp.planners:
                mine = [r for r in runs if r["planner"] == planner]
                actions = np.array([float(r["actions"]) for r in mine if r["complete"]])
                failures = sum(1 for r in mine if not r["complete"])
                record: dict[str, Any] = {
                    "condition": cell.condition.name,
                    "condition_index": cell.condition_index + 1,
                }
                dumped = cell.config.model_dump(mode="json")
                for key in keys:
                    record[key] = _lookup(dumped, key)
                record.update(
                    seed=cell.seed,
                    seed_index=cell.seed_index + 1,
                    planner=planner,
                    n=len(mine),
                    failures=failures,
                    failure_rate_pct=100.0 * failures / len(mine) if mine else math.nan,
                    no_plan=sum(1 for r in mine if r["reason"] == "no-plan"),
                    timeout=sum(1 for r in mine if r["reason"] == "timeout"),
                    n_complete=len(actions),
                    mean_actions=float(actions.mean()) if len(actions) else math.nan,
                    sd_actions=float(actions.std(ddof=1)) if len(actions) > 1 else math.nan,
                    runs_expected=exp.tasks * exp.runs,
                    run_dir=str(cell.path.relative_to(self.path)),
                )
                out.append(record)
        return out

    def info(self) -> StudyInfo:
        """Where the study's files are and how far it got."""
        return _info(self.path, self.done(), self)


def check_executor(executor: str | None, scheduler: str | None) -> None:
    """Refuse an unknown executor, or a scheduler with a non-Dask one, before any work.

    Examples
    --------
    >>> check_executor("processes", None)
    """
    if executor is not None and executor not in EXECUTORS:
        raise InputError(f"unknown executor {executor!r}; choose one of {EXECUTORS}", "--executor")
    if scheduler is not None and executor not in (None, "dask"):
        raise InputError(
            f"a Dask scheduler was given, but the executor is {executor!r}", "--scheduler"
        )


def _ours(name: str) -> bool:
    """A file a study directory may hold before its ``study.json`` exists (lock, temporaries)."""
    from subsymbolic.experiment.store import LOCK_FILENAME

    return name in (LOCK_FILENAME, f".{LOCK_FILENAME}.guard") or (
        name.startswith(f".{INDEX_NAME}.") and name.endswith(".tmp")
    )


def _lookup(tree: Mapping[str, Any], key: str) -> Any:
    node: Any = tree
    for part in key.split("."):
        node = node[part]
    return node


def _canonical(obj: Any) -> str:
    return json.dumps(obj, sort_keys=True, separators=(",", ":"))


def _info(path: Path, done: set[str], study: Study) -> StudyInfo:
    def exists(p: Path) -> Path | None:
        return p if p.is_file() else None

    arenas = tuple(sorted({c.config.arena for c in study.cells}))
    return StudyInfo(
        path=path,
        arenas=arenas,
        conditions=len(study.conditions),
        seeds=len(study.seeds),
        cells_done=len(done & {c.key for c in study.cells}),
        csv=exists(path / "study.csv"),
        markdown=exists(path / "study.md"),
        html=exists(path / "study.html"),
        figure=exists(path / "figures" / "study.png"),
    )


def find_studies(run_dir: str | os.PathLike[str]) -> list[StudyInfo]:
    """Studies of the same arena as ``run_dir``, found next to it (for the paper report).

    Looks at the directories beside ``run_dir`` (its parent's sub-directories) and inside it for a
    ``study.json``; a study is of the same arena when one of its cells' ``arena.toml`` has the same
    bytes as ``run_dir/arena.toml``. Unreadable or foreign directories are skipped silently.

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
    arena = RunDirFiles(root).arena_path
    if not arena.is_file():
        return []
    try:
        target = _file_sha256(arena)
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
        index = path / INDEX_NAME
        if not index.is_file():
            continue
        try:
            data = load_json(index)
            hashes = data.get("arenas") if isinstance(data, dict) else None
            if not isinstance(hashes, list) or target not in hashes:
                continue
            study = Study.open(path)
            found.append(study.info())
        except (InputError, OSError, ValueError):
            continue
    return found


def summarise(records: Iterable[Mapping[str, Any]]) -> list[dict[str, Any]]:
    """Aggregate :meth:`Study.results` records over seeds: one record per condition and planner.

    Each: ``condition``, ``condition_index``, ``planner``, ``seeds`` (with runs), ``n`` and
    ``failures`` (pooled), ``pooled_rate_pct``, ``rate_mean_pct``, ``rate_low_pct``,
    ``rate_high_pct`` (95 % interval of the mean over seeds: Student t with ``seeds - 1`` degrees
    of freedom; with one seed, the Wilson interval of the pooled runs), ``rate_by_seed``,
    ``actions_mean``, ``actions_low``, ``actions_high`` (mean over seeds of each seed's mean
    actions of complete runs, t interval; one seed: normal interval from the runs' SD) and
    ``actions_by_seed``.

    Examples
    --------
    >>> rs = [{"condition": "a", "condition_index": 1, "planner": "rbf", "n": 10,
    ...        "failures": f, "failure_rate_pct": 10.0 * f, "n_complete": 10 - f,
    ...        "mean_actions": 5.0, "sd_actions": 1.0} for f in (2, 4)]
    >>> s = summarise(rs)[0]
    >>> s["rate_mean_pct"], s["pooled_rate_pct"], s["seeds"]
    (30.0, 30.0, 2)
    """
    from scipy import stats as sst

    from subsymbolic.experiment.stats import Z_95, wilson_interval

    groups: dict[tuple[int, str], list[Mapping[str, Any]]] = {}
    for r in records:
        groups.setdefault((int(r["condition_index"]), str(r["planner"])), []).append(r)
    out = []
    for (ci, planner), rows in sorted(groups.items(), key=lambda kv: kv[0][0]):
        with_runs = [r for r in rows if int(r["n"]) > 0]
        n = sum(int(r["n"]) for r in with_runs)
        failures = sum(int(r["failures"]) for r in with_runs)
        rates = np.array([float(r["failure_rate_pct"]) for r in with_runs])
        acts = np.array(
            [float(r["mean_actions"]) for r in with_runs if int(r["n_complete"]) > 0]
        )
        k = len(rates)
        if k >= 2:
            half = float(sst.t.ppf(0.975, k - 1) * rates.std(ddof=1) / math.sqrt(k))
            rate_mean = float(rates.mean())
            low, high = max(0.0, rate_mean - half), min(100.0, rate_mean + half)
        elif k == 1:
            rate_mean = float(rates[0])
            lo, hi = wilson_interval(failures, n)
            low, high = 100.0 * lo, 100.0 * hi
        else:
            rate_mean = low = high = math.nan
        if len(acts) >= 2:
            a_mean = float(acts.mean())
            t = float(sst.t.ppf(0.975, len(acts) - 1))
            a_half = t * float(acts.std(ddof=1)) / math.sqrt(len(acts))
        elif len(acts) == 1:
            only = next(r for r in with_runs if int(r["n_complete"]) > 0)
            a_mean = float(acts[0])
            sd = float(only.get("sd_actions", math.nan))
            nc = int(only["n_complete"])
            a_half = Z_95 * sd / math.sqrt(nc) if math.isfinite(sd) and nc > 1 else math.nan
        else:
            a_mean = a_half = math.nan
        out.append(
            {
                "condition": rows[0]["condition"],
                "condition_index": ci,
                "planner": planner,
                "seeds": k,
                "n": n,
                "failures": failures,
                "pooled_rate_pct": 100.0 * failures / n if n else math.nan,
                "rate_mean_pct": rate_mean,
                "rate_low_pct": low,
                "rate_high_pct": high,
                "rate_by_seed": [float(v) for v in rates],
                "actions_mean": a_mean,
                "actions_low": max(0.0, a_mean - a_half) if math.isfinite(a_half) else math.nan,
                "actions_high": a_mean + a_half if math.isfinite(a_half) else math.nan,
                "actions_by_seed": [float(v) for v in acts],
            }
        )
    return out


@dataclass(frozen=True)
class PaperLevel:
    """The paper's level for one planner, pooled over its five tasks (22 runs each)."""

    planner: str
    rate_pct: float
    rate_low_pct: float
    rate_high_pct: float
    actions_mean: float
    actions_low: float
    actions_high: float
    runs: int = field(default=110)


def paper_levels() -> dict[str, PaperLevel]:
    """The paper's failure rate (Table 1) and mean actions (Table 2), pooled over its tasks.

    Failures per task are ``round(22 * rate)``; the rate's interval is the Wilson 95 % interval of
    the pooled count. The actions' mean is weighted by each task's complete runs, its SD combines
    the within-task SDs and the spread of the task means (law of total variance), and its
    interval is the normal 95 % interval of that mean.

    Examples
    --------
    >>> p = paper_levels()["original"]
    >>> round(p.rate_pct, 1), p.runs
    (45.5, 110)
    """
    from subsymbolic.experiment.stats import (
        PAPER_ACTIONS,
        PAPER_FAILURE_RATE,
        Z_95,
        wilson_interval,
    )

    runs_per_task = 22
    planners = list(next(iter(PAPER_FAILURE_RATE.values())))
    out = {}
    for p in planners:
        fails = [round(runs_per_task * PAPER_FAILURE_RATE[t][p] / 100) for t in PAPER_FAILURE_RATE]
        n = runs_per_task * len(fails)
        lo, hi = wilson_interval(sum(fails), n)
        counts = np.array([runs_per_task - f for f in fails], dtype=float)
        means = np.array([PAPER_ACTIONS[t][p][0] for t in PAPER_ACTIONS])
        sds = np.array([PAPER_ACTIONS[t][p][1] for t in PAPER_ACTIONS])
        total = counts.sum()
        mean = float((counts * means).sum() / total)
        var = float(((counts - 1) * sds**2).sum() + (counts * (means - mean) ** 2).sum()) / (
            total - 1
        )
        half = Z_95 * math.sqrt(var / total)
        out[p] = PaperLevel(
            p, 100.0 * sum(fails) / n, 100.0 * lo, 100.0 * hi, mean, mean - half, mean + half, n
        )
    return out
