"""The run directory: its layout (every file name, once) and the readers of its files.

One experiment lives in one directory::

    config.toml      the configuration (its fingerprint binds every other file)
    arena.toml       the run directory's own copy of the arena file
    dataset.npz      the exploration's triples
    model/           the trained map, links and RBF networks
    rbf_sweep.csv    Fig. 6's table (validation RMS per action and size), optional
    tasks.json       the drawn tasks (headings in degrees)
    results.sqlite   one row per finished run (subsymbolic.experiment.store)
    timings.json     seconds per phase, optional
    manifest.json    every file above a phase wrote, with its content hash
                     (subsymbolic.experiment.manifest: a changed or foreign file is refused)
    experiment.lock  held while an experiment writes
    figures/         every figure of the report (PNG, PDF, CSV)
    explorations/    the other explorations of ``reproduce`` (a study directory), optional
    report.md, report.html

:class:`RunDirFiles` names every path and reads every file back with the same rules wherever
it is read: bad content raises one :class:`~subsymbolic.errors.InputError` naming the file. The
phases that *write* the files are :class:`subsymbolic.pipeline.RunDirectory`'s.

Examples
--------
>>> import tempfile
>>> files = RunDirFiles(tempfile.mkdtemp())
>>> files.tasks_path.name, files.store_path.name, files.figures_dir.name
('tasks.json', 'results.sqlite', 'figures')
>>> files.read_timings() is None  # optional: None without timings.json
True
>>> try:
...     files.read_tasks()
... except InputError as e:
...     print(Path(e.path).name, "-", e.message)
tasks.json - tasks file not found (run `subsymbolic experiment` on this directory first)
"""

from __future__ import annotations

import csv
import functools
import hashlib
import math
import os
from collections.abc import Mapping, Sequence
from pathlib import Path
from typing import TYPE_CHECKING, Any

import numpy as np

from subsymbolic.actions import ACTION_NAMES
from subsymbolic.config import Config, load_config
from subsymbolic.errors import InputError
from subsymbolic.experiment.layout import (
    ARENA_FILE,
    CONFIG_FILE,
    DATASET_FILE,
    EXPLORATIONS_DIR,
    FIGURES_DIR,
    LOCK_FILE,
    MODEL_DIR,
    REPORT_HTML_FILE,
    REPORT_MD_FILE,
    RESULTS_FILE,
    SWEEP_FILE,
    SWEEP_PARTIAL_FILE,
    SWEEP_PARTIAL_FORMAT,
    TASKS_FILE,
    TIMINGS_FILE,
)
from subsymbolic.experiment.manifest import RunManifest, model_content_hash
from subsymbolic.experiment.store import ResultsStore
from subsymbolic.experiment.study_files import StudyFiles, read_index
from subsymbolic.experiment.tasks import Task
from subsymbolic.io import file_kind, load_json

if TYPE_CHECKING:
    from subsymbolic.experience import Experience
    from subsymbolic.model import Model
    from subsymbolic.world import Arena

__all__ = [
    "SWEEP_COLUMNS",
    "RunDirFiles",
]

#: Columns of ``rbf_sweep.csv`` a reader needs (written by ``subsymbolic rbf sweep``).
SWEEP_COLUMNS: tuple[str, ...] = ("action", "n_hidden", "val_rms")
_SWEEP_INT = ("action", "n_hidden", "n_train", "n_val", "iterations", "best_iteration", "knn_k")
_SWEEP_FLOAT = ("val_rms", "train_rms", "mean_val_rms", "no_change_val_rms", "knn_val_rms")
_SWEEP_BOOL = ("skipped", "configured")
_TRUE = ("true", "1", "yes")
_FALSE = ("false", "0", "no", "")

_HINT_EXPERIMENT = "run `subsymbolic experiment` on this directory first"


def _is_number(value: object) -> bool:
    return isinstance(value, int | float) and not isinstance(value, bool)


def _check_task_entry(i: int, item: Mapping[str, Any], path: Path) -> None:
    """Refuse a task entry whose number or poses are not what :meth:`Task.to_dict` writes.

    The number is a JSON integer, each pose three finite JSON numbers (no strings, no
    booleans); where the poses may be is :meth:`RunDirFiles._check_poses`'s.
    """
    number = item.get("task")
    if not isinstance(number, int) or isinstance(number, bool) or not 0 < number < 10**9:
        raise InputError(f"task entry {i}: 'task' must be a whole number 1..n", path)
    for what in ("start", "goal"):
        pose = item.get(what)
        if (
            not isinstance(pose, list)
            or len(pose) != 3
            or not all(_is_number(v) and math.isfinite(v) for v in pose)
        ):
            raise InputError(
                f"task entry {i}: {what!r} must be three finite numbers x_m, y_m, heading_deg",
                path,
            )


class RunDirFiles:
    """The paths of one run directory and the readers of its files.

    Reading never writes, converts or locks anything (the results store is opened read-only).
    Every reader checks its file against the directory's manifest first
    (:class:`~subsymbolic.experiment.manifest.RunManifest`): a file changed since the phase that
    wrote it, or one no phase wrote, is refused naming it.

    Parameters
    ----------
    path
        The run directory (it need not exist to name its paths).
    """

    def __init__(self, path: str | os.PathLike[str]) -> None:
        self.path = Path(path)

    @classmethod
    def of(cls, run_dir: str | os.PathLike[str] | RunDirFiles) -> RunDirFiles:
        """``run_dir`` itself if it is a :class:`RunDirFiles`, else the files of that path."""
        return run_dir if isinstance(run_dir, RunDirFiles) else cls(run_dir)

    def __repr__(self) -> str:
        return f"{type(self).__name__}({str(self.path)!r})"

    @functools.cached_property
    def manifest(self) -> RunManifest:
        """The directory's :class:`~subsymbolic.experiment.manifest.RunManifest`."""
        return RunManifest(self.path)

    def verify(self) -> None:
        """Check every file the manifest records (``export`` reads the directory this way)."""
        self.manifest.verify_all()

    # -- the layout --------------------------------------------------------------------------------
    @property
    def config_path(self) -> Path:
        """``config.toml``."""
        return self.path / CONFIG_FILE

    @property
    def arena_path(self) -> Path:
        """``arena.toml``: the run directory's own copy of the arena file."""
        return self.path / ARENA_FILE

    @property
    def dataset_path(self) -> Path:
        """``dataset.npz``."""
        return self.path / DATASET_FILE

    @property
    def model_dir(self) -> Path:
        """``model/``."""
        return self.path / MODEL_DIR

    @property
    def sweep_path(self) -> Path:
        """``rbf_sweep.csv``."""
        return self.path / SWEEP_FILE

    @property
    def sweep_partial_path(self) -> Path:
        """``rbf_sweep.partial.json``."""
        return self.path / SWEEP_PARTIAL_FILE

    @property
    def tasks_path(self) -> Path:
        """``tasks.json``."""
        return self.path / TASKS_FILE

    @property
    def store_path(self) -> Path:
        """``results.sqlite``."""
        return self.path / RESULTS_FILE

    @property
    def timings_path(self) -> Path:
        """``timings.json``."""
        return self.path / TIMINGS_FILE

    @property
    def lock_path(self) -> Path:
        """``experiment.lock``."""
        return self.path / LOCK_FILE

    @property
    def figures_dir(self) -> Path:
        """``figures/``."""
        return self.path / FIGURES_DIR

    @property
    def explorations_dir(self) -> Path:
        """``explorations/``: the study of the other explorations ``reproduce`` makes."""
        return self.path / EXPLORATIONS_DIR

    @property
    def report_md_path(self) -> Path:
        """``report.md``."""
        return self.path / REPORT_MD_FILE

    @property
    def report_html_path(self) -> Path:
        """``report.html``."""
        return self.path / REPORT_HTML_FILE

    # -- reading -----------------------------------------------------------------------------------
    def require_directory(self) -> Path:
        """The directory; :class:`InputError` if it is not one."""
        if not self.path.is_dir():
            raise InputError("run directory not found", self.path)
        return self.path

    @staticmethod
    def _require(path: Path, what: str, hint: str, *, directory: bool = False) -> Path:
        ok = path.is_dir() if directory else path.is_file()
        if not ok:
            raise InputError(f"{what} not found ({hint})", path)
        return path

    def read_config(self) -> Config:
        """The configuration, from ``config.toml``."""
        hint = "not a run directory? make one with `subsymbolic reproduce`"
        config = load_config(self._require(self.config_path, "configuration", hint))
        self.manifest.verify(CONFIG_FILE)  # after the content's own checks, as every reader
        return config

    def read_tasks(self, config: Config | None = None) -> list[Task]:
        """The tasks, numbered ``1..n``, in order, each pose checked against the arena.

        Parameters
        ----------
        config
            The directory's configuration (default: read from ``config.toml``): its arena and
            robot decide where a pose may be.

        Raises
        ------
        InputError
            Naming ``tasks.json``: missing, changed since written, not a non-empty JSON list,
            an entry that is not a task (the entry's index in the message), a pose that is not
            three finite numbers, one outside the arena or where the robot does not fit, or
            numbers that are not ``1..n``.
        """
        path = self._require(self.tasks_path, "tasks file", _HINT_EXPERIMENT)
        data = load_json(path)
        if not isinstance(data, list) or not data:
            raise InputError("tasks file must be a non-empty JSON list of tasks", path)
        tasks = []
        for i, item in enumerate(data):
            if not isinstance(item, Mapping):
                raise InputError(f"task entry {i} is not a JSON object", path)
            _check_task_entry(i, item, path)
            try:
                task = Task.from_dict(dict(item))
            except (TypeError, KeyError, ValueError, IndexError) as e:
                raise InputError(
                    f"malformed task entry {i} ({type(e).__name__}: {e})", path
                ) from None
            if not all(math.isfinite(v) for v in (*task.start, *task.goal)):
                raise InputError(f"task entry {i} has a pose that is not finite", path)
            tasks.append(task)
        numbers = sorted(t.number for t in tasks)
        if numbers != list(range(1, len(tasks) + 1)):
            shown = numbers if len(numbers) <= 20 else [*numbers[:20], "..."]
            raise InputError(f"tasks must be numbered 1..{len(tasks)}, got {shown}", path)
        self.manifest.verify(TASKS_FILE)
        self._check_poses(tasks, config if config is not None else self.read_config())
        return sorted(tasks, key=lambda t: t.number)

    def _check_poses(self, tasks: Sequence[Task], config: Config) -> None:
        """Refuse a task whose start or goal the robot cannot stand on (as for the config's)."""
        from subsymbolic.experiment.tasks import check_pose
        from subsymbolic.world import World

        world = World(self.read_arena(config), config.robot)
        for t in tasks:
            for what, pose in (("start", t.start), ("goal", t.goal)):
                check_pose(world, pose, f"task {t.number}: {what}", self.tasks_path)

    def read_results(self, config: Config) -> list[dict[str, Any]]:
        """Every finished run, from ``results.sqlite`` opened read-only.

        Raises
        ------
        InputError
            Naming the store: missing, or made for another configuration than ``config``.
        """
        path = self._require(self.store_path, "results store", _HINT_EXPERIMENT)
        with ResultsStore.open_readonly(path) as store:
            if store.fingerprint != config.fingerprint():
                raise InputError(
                    f"results store belongs to another configuration (fingerprint "
                    f"{store.fingerprint}, config.toml gives {config.fingerprint()})",
                    path,
                )
            return store.results()

    def read_explorations(self, config: Config) -> dict[int, list[dict[str, Any]]]:
        """The finished runs of the other explorations (``explorations/``), by their seed.

        Only the explorations whose cell is finished count, and each must be this run
        directory's configuration with another seed; none (no ``explorations/``): ``{}``.

        Raises
        ------
        InputError
            Naming the file: a malformed index, or an exploration of another configuration.
        """
        files = StudyFiles(self.explorations_dir)
        if file_kind(files.index) != "file":
            return {}
        data = read_index(files.index)
        mine = config.model_dump(mode="json")
        out: dict[int, list[dict[str, Any]]] = {}
        for key, status in sorted(data["cells"].items()):
            if not (isinstance(status, dict) and status.get("done")):
                continue
            cell = RunDirFiles(files.cells / key)
            cell_config = load_config(cell.config_path)
            theirs = cell_config.model_dump(mode="json")
            if {**theirs, "seed": 0} != {**mine, "seed": 0}:
                raise InputError(
                    "an exploration of another configuration than the run directory's (only the "
                    "seed may differ); remove explorations/ to make them again",
                    cell.config_path,
                )
            out[cell_config.seed] = cell.read_results(cell_config)
        return out

    def read_timings(self) -> dict[str, Any] | None:
        """Seconds per phase from ``timings.json``; ``None`` without the file.

        Raises
        ------
        InputError
            Naming the file: not a JSON object, or a ``*_s`` value that is not a finite,
            non-negative number.
        """
        path = self.timings_path
        if not path.exists():
            return None
        data = load_json(path)
        if not isinstance(data, dict):
            raise InputError("timings must be a JSON object", path)
        for key, value in data.items():
            seconds = isinstance(value, int | float) and not isinstance(value, bool)
            if key.endswith("_s") and not (seconds and math.isfinite(value) and value >= 0):
                raise InputError(
                    f"timing {key!r} must be a non-negative number of seconds, got {value!r}", path
                )
        self.manifest.verify(TIMINGS_FILE)
        return data

    def read_dataset(self) -> Experience:
        """The exploration, from ``dataset.npz``.

        Raises
        ------
        InputError
            Naming the file: missing, changed since the explore phase wrote it, or not a
            dataset.
        """
        from subsymbolic.experience import Experience

        path = self._require(self.dataset_path, "dataset", "run `subsymbolic reproduce` first")
        experience = Experience.load(path)
        self.manifest.verify(DATASET_FILE)
        return experience

    def read_sweep(self) -> dict[str, np.ndarray] | None:
        """``rbf_sweep.csv`` as columns; ``None`` without the file.

        The columns are the table :func:`subsymbolic.report.rbf_figures.plot_sweep` takes.

        Integer columns (``action``, ``n_hidden``, ...) as int64, RMS columns as float (empty:
        NaN), ``skipped`` and ``configured`` as bool, any other column as strings.

        Raises
        ------
        InputError
            Naming the file: unreadable, no rows, a needed column missing, a bad value, or an
            action id outside ``0..3``.
        """
        path = self.sweep_path
        if not path.exists():
            return None
        if not path.is_file():
            raise InputError("not a regular file", path)
        try:
            with open(path, newline="", encoding="utf-8") as fh:
                rows = list(csv.DictReader(fh))
        except (OSError, UnicodeDecodeError, csv.Error) as e:
            raise InputError(f"cannot read the RBF sweep table ({e})", path) from None
        if not rows:
            raise InputError("the RBF sweep table has no rows", path)
        missing = [c for c in SWEEP_COLUMNS if c not in rows[0]]
        if missing:
            raise InputError(f"the RBF sweep table lacks column(s) {', '.join(missing)}", path)
        table: dict[str, np.ndarray] = {}
        for name in rows[0]:
            cells = [(r.get(name) or "").strip() for r in rows]
            try:
                if name in _SWEEP_INT:
                    table[name] = np.array([int(float(c)) for c in cells], dtype=np.int64)
                elif name in _SWEEP_FLOAT:
                    table[name] = np.array([float(c) if c else math.nan for c in cells])
                elif name in _SWEEP_BOOL:
                    if any(c.lower() not in _TRUE + _FALSE for c in cells):
                        raise ValueError(f"{name!r} must be true or false")
                    table[name] = np.array([c.lower() in _TRUE for c in cells], dtype=bool)
                else:
                    table[name] = np.array(cells)
            except ValueError as e:
                raise InputError(
                    f"bad value in column {name!r} of the RBF sweep table ({e})", path
                ) from None
        if np.any((table["action"] < 0) | (table["action"] >= len(ACTION_NAMES))):
            raise InputError(f"column 'action' must hold ids 0..{len(ACTION_NAMES) - 1}", path)
        self.manifest.verify(SWEEP_FILE)
        return table

    def sweep_identity(self, config: Config, sizes: tuple[int, ...]) -> dict[str, Any]:
        """What a Fig. 6 sweep of this directory depends on: the dataset's bytes, the RBF
        settings, the root seed and the sizes (an interrupted sweep's networks are kept only for
        a sweep of the same identity)."""
        self.manifest.verify(DATASET_FILE)
        digest = hashlib.sha256(self.dataset_path.read_bytes()).hexdigest()
        return {
            "dataset_sha256": digest,
            "rbf": config.rbf.model_dump(mode="json"),
            "seed": int(config.seed),
            "sizes": [int(s) for s in sizes],
        }

    def read_sweep_partial(self, identity: Mapping[str, Any]) -> dict[tuple[int, int], Any]:
        """The networks an interrupted sweep of ``identity`` finished, by ``(action, n_hidden)``.

        The file is this program's own record of work in progress: one that is missing, not a
        regular file, unreadable, malformed or of another identity gives ``{}`` (the sweep then
        trains those networks again, which gives the same table).
        """
        path = self.sweep_partial_path
        if file_kind(path) != "file":
            return {}
        try:
            data = load_json(path, max_bytes=1 << 20)
            if not isinstance(data, dict) or data.get("format") != SWEEP_PARTIAL_FORMAT:
                return {}
            if data.get("identity") != dict(identity):
                return {}
            kept: dict[tuple[int, int], Any] = {}
            for row in data["rows"]:
                kept[(int(row["action"]), int(row["n_hidden"]))] = {
                    key: row[key] for key in row if key not in ("action", "n_hidden")
                }
            return kept
        except (InputError, KeyError, TypeError, ValueError):
            return {}

    def write_sweep_partial(
        self, identity: Mapping[str, Any], rows: Sequence[Mapping[str, Any]]
    ) -> None:
        """Record (atomically) the rows of the networks a running sweep finished so far."""
        from subsymbolic.io import atomic_write_json

        atomic_write_json(
            self.sweep_partial_path,
            {"format": SWEEP_PARTIAL_FORMAT, "identity": dict(identity),
             "rows": [dict(r) for r in rows]},
        )

    def read_model(self) -> Model:
        """The trained model from ``model/``.

        Raises
        ------
        InputError
            Naming the directory: missing, not a directory, a file of it that cannot be
            loaded, or files other than those the train phase wrote.
        """
        from subsymbolic.model import Model

        if file_kind(self.model_dir) not in ("missing", "directory"):
            self.manifest.verify(MODEL_DIR)  # recorded as a directory: says what happened
            raise InputError("the model must be a directory (`subsymbolic train` writes one)",
                             self.model_dir)
        path = self._require(self.model_dir, "model directory", _HINT_EXPERIMENT, directory=True)
        try:
            model = Model.load(path)
        except InputError:
            raise
        except (ValueError, KeyError, TypeError, OSError) as e:
            raise InputError(f"cannot load the model ({type(e).__name__}: {e})", path) from None
        self.manifest.verify(MODEL_DIR)
        return model

    def read_arena(self, config: Config) -> Arena:
        """The arena: the directory's own copy, else the one ``config`` names."""
        from subsymbolic.world import load_arena

        if not self.arena_path.exists():
            return load_arena(config.arena)
        arena = load_arena(self.arena_path)
        self.manifest.verify(ARENA_FILE)
        return arena

    def model_hash(self) -> str | None:
        """:func:`model_content_hash` of ``model/``; ``None`` if there is no model directory."""
        if not self.model_dir.is_dir():
            return None
        self.manifest.verify(MODEL_DIR)
        return model_content_hash(self.model_dir)
