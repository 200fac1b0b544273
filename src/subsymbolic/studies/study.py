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
Each seed is the root seed of one cell's pipeline (``Config.seed``), derived from the study's
root seed by :func:`~subsymbolic.studies.design.study_seeds`; how, and why it never meets the
other seeds of a run: :mod:`subsymbolic.studies.design`.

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
>>> # study.run(execution=Execution("processes")); records = study.results()
"""

from __future__ import annotations

import json
import math
import os
from collections.abc import Callable, Mapping, Sequence
from dataclasses import dataclass
from pathlib import Path
from typing import TYPE_CHECKING, Any

import numpy as np

from subsymbolic.config import Config, config_from_dict, load_config
from subsymbolic.errors import InputError
from subsymbolic.experiment.executors import Execution, run_all
from subsymbolic.experiment.extend import extendable
from subsymbolic.experiment.lock import acquire_lock
from subsymbolic.experiment.rundir import RunDirFiles
from subsymbolic.experiment.specs import RunSpec
from subsymbolic.experiment.store import ResultsStore
from subsymbolic.experiment.study_files import StudyFiles, StudyInfo, file_sha256, read_index
from subsymbolic.io import atomic_write_json, file_kind
from subsymbolic.pipeline import RunDirectory
from subsymbolic.presets import QUICK_OVERRIDES
from subsymbolic.studies.design import (
    MAX_CELLS,
    Condition,
    apply_condition,
    grid,
    parse_vary,
    slug,
    study_seeds,
)
from subsymbolic.world import load_arena

if TYPE_CHECKING:
    from subsymbolic.report.study_report import StudyReportFiles

__all__ = ["Cell", "Study"]

#: Spelling of the planner field of the RunSpec that carries a cell to a worker.
_CELL_PLANNER = "cell"

Progress = Callable[[int, int], None]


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
    training_curves: bool = True


def _run_cell(payload: _Payload, spec: RunSpec) -> dict[str, Any]:
    """Run one cell's whole pipeline in its run directory (the executors' run function)."""
    path, config = payload.cells[spec]
    rd = RunDirectory(path, config, training_curves=payload.training_curves)
    made = rd.reproduce(
        sweep_sizes=payload.sweep_sizes, report=payload.reports, execution=Execution("serial")
    )
    return {"key": spec.key, "made": made, "runs": rd.count()}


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
        *,
        extend: bool = False,
    ) -> None:
        self.path = Path(path)
        self.extend = extend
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
            tree = apply_condition(base, cond)
            folder = f"c{ci + 1:0{width}d}-{slug(cond.name)}"
            for si, seed in enumerate(self.seeds):
                tree["seed"] = seed
                config = config_from_dict(tree, f"study condition {cond.name!r}")
                path = self.files.cells / folder / f"seed-{seed}"
                cells.append(Cell(ci, si, cond, seed, config, path))
        return cells

    def _check_arenas(self) -> None:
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
    def files(self) -> StudyFiles:
        """The study directory's files."""
        return StudyFiles(self.path)

    @property
    def index_path(self) -> Path:
        """``study.json``."""
        return self.files.index

    def _read_index(self) -> dict[str, Any] | None:
        if not self.index_path.exists():
            return None
        return read_index(self.index_path)

    def _check_index(self) -> None:
        data = self._read_index()
        if data is None:
            if self.path.is_dir() and any(
                not self.files.is_ours(p.name) for p in self.path.iterdir()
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
        saved = config_from_dict(base, self.index_path) if isinstance(base, dict) else None
        if saved is None or (
            saved.fingerprint() != self.base_config.fingerprint()
            and not (self.extend and extendable(saved, self.base_config))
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
        index = StudyFiles(root).index
        if file_kind(index) != "file":
            raise InputError("not a study directory (no study.json); run `subsymbolic study`", root)
        design = read_index(index)["design"]
        base = config_from_dict(design["base"], index)
        seeds, listed = design["seeds"], design["conditions"]
        # the counts before anything is built from them, the file named (no option was given)
        if not listed or not seeds or len(listed) * len(seeds) > MAX_CELLS:
            raise InputError(
                f"malformed study index: {len(listed)} condition(s) x {len(seeds)} seed(s); a "
                f"study has 1..{MAX_CELLS} cells (it is this program's own file: use a new "
                "study directory)",
                index,
            )
        try:
            conditions = [Condition.from_json(c) for c in listed]
            return cls(root, base, conditions, seeds)
        except InputError as e:
            if e.path == str(index):
                raise
            raise InputError(f"malformed study index: {e.message}", index) from None

    @classmethod
    def from_options(
        cls,
        path: str | os.PathLike[str],
        *,
        config: str | os.PathLike[str] | None = None,
        overrides: Sequence[str] = (),
        vary: Sequence[str] = (),
        seeds: int = 1,
        seed: int | None = None,
        arena: str | None = None,
        quick: bool = False,
        conditions: Sequence[Condition] | None = None,
    ) -> Study:
        """The study the command-line options describe (``subsymbolic study``'s options).

        ``quick`` puts :data:`subsymbolic.presets.QUICK_OVERRIDES` before ``overrides``;
        ``seed`` and ``arena`` replace the configuration's; ``vary`` are ``--vary`` factors
        crossed by :func:`~subsymbolic.studies.design.grid` (none: the base configuration
        alone), unless ``conditions`` gives them ready-made; ``seeds`` cells per condition come
        from :func:`~subsymbolic.studies.design.study_seeds`.
        """
        base = load_config(config, (list(QUICK_OVERRIDES) if quick else []) + list(overrides))
        if arena is not None:
            if not arena.strip():
                raise InputError("the arena name is empty", "--arena")
            data = base.model_dump(mode="json")
            data["arena"] = arena
            base = config_from_dict(data, "--arena")
        if seed is not None:
            data = base.model_dump(mode="json")
            data["seed"] = seed
            base = config_from_dict(data, "--seed")
        if conditions is None:
            conditions = grid([parse_vary(t) for t in vary])
        return cls(path, base, conditions, study_seeds(base.seed, seeds))

    @classmethod
    def open_or_create(
        cls, path: str | os.PathLike[str], design_given: bool, **options: Any
    ) -> Study:
        """The study in ``path`` as its ``study.json`` has it when no design option was given
        and the index exists; else :meth:`from_options` (which refuses a different study)."""
        if not design_given and StudyFiles(path).index.is_file():
            return cls.open(path)
        return cls.from_options(path, **options)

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
                "format": StudyFiles.FORMAT,
                "version": StudyFiles.VERSION,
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
                out.add(file_sha256(arena))
        return out

    # -- running ---------------------------------------------------------------------------------
    def run(
        self,
        *,
        execution: Execution | None = None,
        progress: Progress | None = None,
        sweep_sizes: tuple[int, ...] | None = None,
        reports: bool = False,
        training_curves: bool = True,
        retries: int = 2,
    ) -> int:
        """Run every cell not yet finished; returns how many cells were finished now.

        Parameters
        ----------
        execution, retries
            As for :func:`~subsymbolic.experiment.executors.run_all`; one cell is one unit of
            work (its runs are made serially in the worker).
        progress
            Called as ``progress(done, total)`` with cells finished (including earlier ones).
        sweep_sizes
            Also make each cell's Fig. 6 sweep with these hidden-unit counts (default: not).
        reports
            Also write each cell's ``report.md``/``report.html`` with its figures (default: not).
        training_curves
            Record every epoch's training RMS in each cell's RBF networks (Fig. 7's curves;
            :class:`~subsymbolic.pipeline.RunDirectory`). False: a third less RBF training, the
            same models, runs and results otherwise.
        """
        self.path.mkdir(parents=True, exist_ok=True)
        with acquire_lock(self.path):
            self._check_index()
            data = self._read_index()
            status: dict[str, Any] = dict(data["cells"]) if data is not None else {}
            if data is not None and _canonical(data["design"]["base"]) != _canonical(
                self.base_config.model_dump(mode="json")
            ):
                status = {}  # extended: every cell has runs to add (each keeps what it made)
            self._write_index(status)
            # Refuse a cell directory of another configuration before anything else is written.
            for cell in self.cells:
                if cell.files.config_path.exists():
                    RunDirectory(cell.path, cell.config, extend=self.extend)
            for cell in self.cells:
                if not cell.files.config_path.exists():
                    RunDirectory(cell.path, cell.config, extend=self.extend)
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
                {c.spec: (str(c.path.resolve()), c.config) for c in todo},
                sweep_sizes,
                reports,
                training_curves,
            )
            by_spec = {c.spec: c for c in todo}
            made = 0
            for spec, result in run_all(
                _run_cell,
                payload,
                [c.spec for c in todo],
                execution=execution,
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
        keys = self.factor_keys()
        out = []
        for cell in self.cells:
            store = cell.files.store_path
            runs: list[dict[str, Any]] = []
            if store.exists():
                cell.files.verify()  # the cell's files are those its phases wrote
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

    def runs(self) -> dict[int, list[dict[str, Any]]]:
        """Every stored run of each condition (by its index, from 1), each tagged with its
        cell's ``seed`` (the claim engine's strata are (seed, task))."""
        out: dict[int, list[dict[str, Any]]] = {}
        for cell in self.cells:
            mine = out.setdefault(cell.condition_index + 1, [])
            if cell.files.store_path.exists():
                with ResultsStore.open_readonly(cell.files.store_path) as s:
                    mine += [{**r, "seed": cell.seed} for r in s.results()]
        return out

    def write_report(self) -> StudyReportFiles:
        """Write ``study.csv``, ``study.md``, ``study.html`` and the study's figure
        (:func:`subsymbolic.report.study_report.write_study_report`)."""
        # the report package (Matplotlib with it) only when a page is written, not whenever a
        # study, or a reproduction's explorations, merely runs
        from subsymbolic.report.study_report import write_study_report

        return write_study_report(self)

    def info(self) -> StudyInfo:
        """Where the study's files are and how far it got."""
        data = self._read_index()
        if data is None:
            data = {"design": self.design(), "cells": {}}
        return StudyInfo.from_index(self.path, data)


def _lookup(tree: Mapping[str, Any], key: str) -> Any:
    node: Any = tree
    for part in key.split("."):
        node = node[part]
    return node


def _canonical(obj: Any) -> str:
    return json.dumps(obj, sort_keys=True, separators=(",", ":"))


