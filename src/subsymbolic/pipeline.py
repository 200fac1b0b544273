"""A run directory and the phases that fill it: explore, train, sweep, tasks, experiment, report.

A run directory is self-contained::

    config.toml      the resolved configuration (its fingerprint guards the directory)
    arena.toml       a copy of the arena file, so the directory needs nothing outside it
    dataset.npz      the exploration triples
    model/           map, action-links, RBF networks (see subsymbolic.model)
    rbf_sweep.csv    Fig. 6 data (validation RMS against hidden units)
    tasks.json       the tasks
    results.sqlite   one row per finished run, committed run by run
    timings.json     seconds per phase
    manifest.json    what each phase wrote, with its content hash (checked by every reader)
    figures/         PNG + PDF (+ CSV) of every figure
    report.md, report.html

Each phase skips work whose output is already there, so ``reproduce`` started again on the same
directory resumes where it stopped; a directory made with another configuration is refused,
unless it is a larger experiment of the same settings and ``extend`` is asked for
(:mod:`subsymbolic.experiment.extend`).

The phase order is this module's: :meth:`RunDirectory.reproduce` runs them in order (explore,
train, the Fig. 6 sweep, tasks, experiment, report), and the CLI, the studies and a script all
call it; each phase can also be run alone, and runs the phases it needs first.

Examples
--------
>>> # rd = RunDirectory("runs/paper", Config()); rd.reproduce()
>>> # or phase by phase: rd.explore(); rd.train(); rd.tasks(); rd.experiment(); rd.report()
"""

from __future__ import annotations

import contextlib
import json
import os
import threading
import time
from collections.abc import Callable, Iterator, Mapping, Sequence
from concurrent.futures import ThreadPoolExecutor, wait
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np

from subsymbolic.config import Config, config_from_dict, config_to_toml
from subsymbolic.errors import InputError
from subsymbolic.experiment.executors import Execution
from subsymbolic.experiment.extend import Extension, extend_run_directory, extendable
from subsymbolic.experiment.layout import (
    ARENA_FILE,
    CONFIG_FILE,
    DATASET_FILE,
    MODEL_DIR,
    SWEEP_FILE,
    TASKS_FILE,
    TIMINGS_FILE,
)
from subsymbolic.experiment.lock import RunDirLock, acquire_lock
from subsymbolic.experiment.manifest import model_content_hash
from subsymbolic.experiment.rundir import RunDirFiles
from subsymbolic.experiment.store import ResultsStore
from subsymbolic.experiment.tasks import Task, draw_tasks
from subsymbolic.exploration import Experience, explore_arena
from subsymbolic.io import (
    atomic_write_bytes,
    atomic_write_json,
    atomic_write_text,
    file_kind,
    read_toml,
)
from subsymbolic.model import Model, train_model
from subsymbolic.prediction.predictor import PerceptionPredictor
from subsymbolic.prediction.sweep import TRAINED_COLUMNS
from subsymbolic.presets import SWEEP_SIZES  # Fig. 6: the one list of sizes
from subsymbolic.seeding import phase_rng
from subsymbolic.world import Arena, World, load_arena

Progress = Callable[[int, int], None]


@dataclass(frozen=True)
class PhaseProgress:
    """Where :meth:`RunDirectory.reproduce` reports each phase's progress (any may be None).

    ``explore``, ``sweep`` and ``experiment`` are called as ``(done, total)``; ``train`` and
    ``report`` get the name of each step as it starts.
    """

    explore: Progress | None = None
    train: Callable[[str], None] | None = None
    sweep: Progress | None = None
    experiment: Progress | None = None
    report: Callable[[str], None] | None = None


@contextlib.contextmanager
def _tidy_on_failure(folder: Path) -> Iterator[None]:
    """Remove ``folder`` again if the block made it and failed before putting anything in it."""
    existed = folder.exists()
    try:
        yield
    except BaseException:
        if not existed:
            with contextlib.suppress(OSError):
                folder.rmdir()  # only if empty
        raise


def mismatch_message(
    saved: Config,
    wanted: Config,
    shown: int = 4,
    directory: str | os.PathLike[str] = "DIR",
    *,
    extend: bool = False,
) -> str:
    """Why a run directory refuses a configuration: the keys that differ, and what to do.

    Where every difference is sound to extend it says ``--extend``, else why ``--extend`` cannot
    help; with ``extend`` (given, but refused) why each key cannot be extended over
    (:func:`subsymbolic.experiment.extend.mismatch_text`).

    Examples
    --------
    >>> from subsymbolic.config import load_config
    >>> print(mismatch_message(load_config(overrides=["experiment.runs=10"]), Config()))
    ... # doctest: +NORMALIZE_WHITESPACE
    run directory belongs to a different configuration: experiment.runs 10 (directory) -> 22
    (now); add --extend to extend the directory to it (the runs made are kept, only the new ones
    run), or use a new run directory (e.g. runs/other), or repeat the settings the directory
    was made with (its config.toml: --config DIR/config.toml)
    """
    from subsymbolic.experiment.extend import mismatch_text

    return mismatch_text(saved, wanted, directory, extend=extend, shown=shown)


def sweep_table(
    experience: Experience,
    config: Config,
    sizes: Sequence[int] = SWEEP_SIZES,
    *,
    seed: int | None = None,
    progress: Progress | None = None,
    fitted: PerceptionPredictor | None = None,
    kept: Mapping[tuple[int, int], Mapping[str, Any]] | None = None,
    on_row: Callable[[dict[str, Any]], None] | None = None,
) -> dict[str, np.ndarray]:
    """Fig. 6's table for ``experience``: ``reproduce``'s sweep phase and ``rbf sweep``.

    The networks are drawn from the RBF phase's Generator of ``seed`` (default: the
    configuration's), trained with ``config.rbf``; ``progress(done, total)`` after each network.
    ``fitted`` (the model's predictor, trained from the same experience, configuration and seed)
    gives the networks of the configured sizes without training them again; the table is the
    same with or without it (see :func:`~subsymbolic.prediction.sweep_hidden_units`), as it is
    with ``kept`` (the cells an interrupted sweep finished; ``on_row`` is told each new one).
    """
    from subsymbolic.prediction import sweep_hidden_units

    root = config.seed if seed is None else seed
    return sweep_hidden_units(
        experience.before,
        experience.action,
        experience.after,
        sizes=sizes,
        config=config.rbf,
        random_state=phase_rng(root, "rbf"),
        progress=None if progress is None else (lambda done, total, _label: progress(done, total)),
        fitted=fitted,
        kept=kept,
        on_row=on_row,
    )


class RunDirectory(RunDirFiles):
    """The files of one experiment, and the phases that make them.

    The layout and the readers are :class:`~subsymbolic.experiment.rundir.RunDirFiles`'s (the
    paths, ``read_tasks``, ``read_timings``, ...); this adds the phases that write the files.

    Parameters
    ----------
    path
        The directory (created if missing).
    config
        The configuration. For an existing directory it must have the same fingerprint as the
        directory's ``config.toml`` (else :class:`InputError`, nothing changed); ``None`` reads
        the directory's own configuration.
    extend
        Accept a ``config`` the directory can be extended to (more runs, tasks or planners;
        :mod:`subsymbolic.experiment.extend`): the directory is made ``config``'s at once, under
        its lock, keeping every run made; :attr:`extension` says what changed. A difference
        that is not sound to extend is still refused, naming the key and why.
    training_curves
        Record every epoch's training RMS of the RBF networks when this directory trains its
        model (Fig. 7's curves, :func:`~subsymbolic.model.train_model`). False, for a directory
        whose own Fig. 7 nobody draws (a reproduction's further explorations), computes it for
        the kept weights only: a third less RBF training, and the same model otherwise (the
        same weights, validation curves, runs and results).
    """

    def __init__(
        self,
        path: str | os.PathLike[str],
        config: Config | None = None,
        *,
        extend: bool = False,
        training_curves: bool = True,
    ) -> None:
        self.path = Path(path)
        self.training_curves = training_curves
        if file_kind(self.path) not in ("missing", "directory"):
            raise InputError("run directory is a file, not a directory", self.path)
        saved = self._saved_config()
        if config is None:
            if saved is None:
                raise InputError(
                    "not a run directory (no config.toml); run `subsymbolic reproduce --out` first",
                    self.path,
                )
            config = saved
        elif saved is not None and saved.fingerprint() != config.fingerprint():
            if not (extend and extendable(saved, config)):
                raise InputError(
                    mismatch_message(saved, config, directory=self.path, extend=extend), self.path
                )
        self.config = config
        #: What ``extend=True`` changed (None: the directory was not extended).
        self.extension: Extension | None = None
        self._lock: RunDirLock | None = None
        self._precompiler: Any = None  # kernels compiled beside exploration (cold cache only)
        arena = load_arena(config.arena) if not self.arena_path.exists() else None
        self.path.mkdir(parents=True, exist_ok=True)
        if saved is not None:
            self.manifest.adopt()  # a directory made before manifests: its files as they are
        written = []
        if arena is not None and arena.source is not None:
            atomic_write_bytes(self.arena_path, Path(arena.source).read_bytes())
            written.append(ARENA_FILE)
        if saved is None:
            atomic_write_text(self.config_path, config_to_toml(config))
            written.append(CONFIG_FILE)
        if written:
            self.manifest.record(*written)
        if saved is not None and saved.fingerprint() != config.fingerprint():  # extend: checked
            with self.locked():  # config.toml is read again, and rewritten, under the lock
                self.extension = extend_run_directory(self, config)

    # -- paths -----------------------------------------------------------------------------------
    def _saved_config(self) -> Config | None:
        if not self.config_path.exists():
            return None
        saved = config_from_dict(read_toml(self.config_path), self.config_path)
        self.manifest.verify(CONFIG_FILE)  # after the content's own checks, as every reader
        return saved

    # -- the lock and the model's identity -------------------------------------------------------
    @contextlib.contextmanager
    def locked(self) -> Iterator[RunDirLock]:
        """Hold the run directory's lock for the block (re-entrant within this object).

        Take it before the phases that write (explore, train, sweep, experiment): a second
        experiment on the same directory is then refused at once, before it does any work.

        Raises
        ------
        InputError
            If another experiment holds the directory.
        """
        if self._lock is not None and self._lock.held:
            yield self._lock
            return
        with acquire_lock(self.path) as lock:
            self._lock = lock
            try:
                yield lock
            finally:
                self._lock = None

    def model_hash(self) -> str:
        """SHA-256 of the model directory's files (names and bytes): the model's identity.

        Two model directories have the same hash exactly when their files are byte-identical
        (saving is deterministic, so the same training gives the same hash).
        """
        digest = self.manifest.hash_of(MODEL_DIR)  # hashed once per phase (the manifest's cache)
        if digest.startswith("dir:"):
            return digest.removeprefix("dir:")
        return model_content_hash(self.model_dir)

    # -- timings ---------------------------------------------------------------------------------
    def timings(self) -> dict[str, Any]:
        """Seconds per phase recorded so far (``{}`` if none)."""
        data = self.read_timings()
        return {} if data is None else data

    def _record(self, *written: str, **values: Any) -> None:
        """Record the files a phase ``written`` in the manifest, then add ``values`` to
        ``timings.json`` (recorded too): the phase's work is kept even if the timings are not
        the directory's own."""
        if written:
            self.manifest.record(*written)
        data = self.timings()
        data.update(values)
        self.manifest.begin(TIMINGS_FILE)
        atomic_write_json(self.timings_path, data)
        self.manifest.record(TIMINGS_FILE)

    # -- phases ----------------------------------------------------------------------------------
    def arena(self) -> Arena:
        """The arena, read from the run directory's own copy."""
        return self.read_arena(self.config)

    def world(self) -> World:
        """The configured arena and robot."""
        return World(self.arena(), self.config.robot)

    def explore(self, progress: Progress | None = None) -> Experience:
        """Explore (or load the dataset already explored)."""
        if self.dataset_path.exists():
            kept = self.read_dataset()
            if progress:  # a kept phase shows as done, not as a bar frozen at 0
                progress(kept.n_samples, kept.n_samples)
            return kept
        cfg = self.config
        t0 = time.perf_counter()
        from subsymbolic import _precompile

        # with a cold Numba cache, compile the training kernels on the other core meanwhile
        self._precompiler = _precompile.start()
        done = [0]

        def advance(n: int) -> None:
            done[0] += n
            if progress:
                progress(done[0], cfg.exploration.steps)

        experience = explore_arena(
            str(self.arena_path) if self.arena_path.exists() else cfg.arena,
            cfg.exploration.steps,
            seed=cfg.seed,
            robot=cfg.robot,
            config=cfg.exploration,
            progress=advance,
        )
        self.manifest.begin(DATASET_FILE)
        experience.save(self.dataset_path)
        self._record(DATASET_FILE, explore_s=time.perf_counter() - t0)
        return experience

    def _kernels_ready(self, stage: str | None = None) -> None:
        """Wait until the helper compiling kernels beside this process (cold cache only, see
        :mod:`subsymbolic._precompile`) reached ``stage`` (None: finished), so that the next
        step loads its kernels instead of compiling them."""
        if self._precompiler is not None:
            self._precompiler.wait(stage)
            if stage is None:
                self._precompiler = None

    def train(self, progress: Callable[[str], None] | None = None) -> Model:
        """Train the map, links and RBF networks (or load the model already trained)."""
        kind = file_kind(self.model_dir)
        if kind not in ("missing", "directory") or (
            kind == "directory" and any(self.model_dir.iterdir())
        ):  # a model made (or anything else there: refused, never replaced, before training)
            return self.read_model()
        experience = self.explore()
        t0 = time.perf_counter()
        from subsymbolic._precompile import MAP_STAGE, RBF_STAGE

        def stage(name: str) -> None:
            if name in (MAP_STAGE, RBF_STAGE):  # the helper compiled them meanwhile: load them
                self._kernels_ready(name)
            if progress:
                progress(name)

        model = train_model(
            experience, self.config, training_curve=self.training_curves, progress=stage
        )
        self.manifest.begin(MODEL_DIR)
        model.save(self.model_dir)
        self._record(MODEL_DIR, train_s=time.perf_counter() - t0)
        return model

    def sweep(self, sizes: tuple[int, ...] = SWEEP_SIZES, progress: Progress | None = None) -> Path:
        """Fig. 6's data: validation RMS of networks of several sizes, per action."""
        if self.sweep_path.exists():
            if progress:  # kept: shown as done
                progress(len(sizes) * 4, len(sizes) * 4)
            return self.sweep_path
        from subsymbolic.report.rbf_figures import sweep_csv_text

        experience = self.explore()
        t0 = time.perf_counter()
        # the model's own networks are the sweep's cells of the configured sizes: reuse them
        model_file = self.model_dir / "model.json"
        fitted = self.read_model().predictor if model_file.exists() else None
        # every finished network is recorded at once: a killed sweep resumes with the rest
        identity = self.sweep_identity(self.config, tuple(sizes))
        kept = self.read_sweep_partial(identity)
        rows = [{"action": a, "n_hidden": h, **r} for (a, h), r in kept.items()]

        def finished(row: dict[str, Any]) -> None:
            rows.append({k: row[k] for k in ("action", "n_hidden", *TRAINED_COLUMNS)})
            self.write_sweep_partial(identity, rows)

        table = sweep_table(
            experience, self.config, sizes, progress=progress, fitted=fitted, kept=kept,
            on_row=finished,
        )
        # the table only: the report draws Fig. 6 from it (drawing it here too was work twice)
        self.manifest.begin(SWEEP_FILE)
        atomic_write_text(self.sweep_path, sweep_csv_text(table))
        self.sweep_partial_path.unlink(missing_ok=True)
        self._record(SWEEP_FILE, sweep_s=time.perf_counter() - t0)
        return self.sweep_path

    def tasks(self) -> list[Task]:
        """The experiment's tasks (drawn once, then read back).

        ``tasks.json`` holds headings in degrees, which need not convert back to the drawn
        radians bit for bit; where the file holds exactly the configuration's own draw, the draw
        is used, so a resumed (or extended) experiment runs the very tasks a fresh one runs.
        """
        self._kernels_ready()  # the task checks and the planners load the helper's kernels
        if self.tasks_path.exists():
            tasks = self.read_tasks(self.config)
            with contextlib.suppress(InputError):  # no draw (bad task_poses): the file's tasks
                drawn = self._draw_tasks()
                if [Task.from_dict(t.to_dict()) for t in drawn] == tasks:
                    return drawn
            return tasks
        tasks = self._draw_tasks()
        self.manifest.begin(TASKS_FILE)
        atomic_write_json(self.tasks_path, [t.to_dict() for t in tasks])
        self.manifest.record(TASKS_FILE)
        return tasks

    def _draw_tasks(self) -> list[Task]:
        return draw_tasks(
            self.world(), self.config.experiment, phase_rng(self.config.seed, "tasks")
        )

    def experiment(
        self,
        *,
        execution: Execution | None = None,
        progress: Progress | None = None,
    ) -> int:
        """Run every missing run, committing each to ``results.sqlite``; returns runs made now.

        ``execution`` says where the runs run
        (:class:`~subsymbolic.experiment.executors.Execution`; default: local worker processes,
        one per free core).
        """
        from subsymbolic.experiment.runner import RunContext, run_experiment

        execution = Execution() if execution is None else execution

        with self.locked():
            self.verify()  # every file the phases wrote is still theirs (hashed once here)
            model = self.train()
            model_hash = self.model_hash()
            tasks = self.tasks()
            context = RunContext(self.config, model, tuple(tasks), arena=self.arena())
            config_json = json.dumps(self.config.model_dump(mode="json"), sort_keys=True)
            with ResultsStore(self.store_path, self.config.fingerprint(), config_json) as store:
                store.bind_model(model_hash)
                if progress:  # runs already in the store show as done, also when none is left
                    progress(store.count(), len(context.specs()))
                t0 = time.perf_counter()
                made = run_experiment(
                    store,
                    context,
                    execution=execution,
                    progress=progress,
                )
                elapsed = time.perf_counter() - t0
                runs, sim = store.count(), store.total("sim_time_s")
        if made:
            prev = self.timings()
            self._record(
                experiment_s=float(prev.get("experiment_s", 0.0)) + elapsed,
                runs=runs,
                sim_time_s=sim,
                executor=execution.name,
                workers=execution.workers,
            )
        return made

    def count(self) -> int:
        """How many runs are in the results store."""
        if not self.store_path.exists():
            return 0
        with ResultsStore.open_readonly(self.store_path) as store:
            return store.count()

    def results(self) -> list[dict[str, Any]]:
        """Every finished run (read only)."""
        if not self.store_path.exists():
            return []
        return self.read_results(self.config)

    def report(
        self, progress: Callable[[str], None] | None = None, *, step_throughs: bool = False
    ) -> tuple[Path, Path]:
        """Write ``report.md`` and ``report.html`` with every table and figure.

        ``progress(step)`` is told the name of each step as it starts.
        """
        from subsymbolic.report.report import write_report

        self.verify()  # the report shows what the phases made, not files put there since
        t0 = time.perf_counter()
        with _tidy_on_failure(self.figures_dir):
            paths = write_report(self.path, progress=progress, step_throughs=step_throughs)
        self._record(report_s=time.perf_counter() - t0)
        return paths

    def reproduce(
        self,
        *,
        sweep_sizes: Sequence[int] | None = SWEEP_SIZES,
        report: bool = True,
        execution: Execution | None = None,
        progress: PhaseProgress | None = None,
        beside: Callable[[], object] | None = None,
    ) -> int:
        """Every phase in order: explore, train, the Fig. 6 sweep (unless ``sweep_sizes`` is
        None), tasks, experiment (where ``execution`` says, as for :meth:`experiment`), and the
        report (unless ``report`` is False).

        Finished phases and runs are kept, so this resumes an interrupted directory. The lock
        is held from the first phase, so a second experiment on the directory is refused at
        once, not after it explored, trained and swept. Returns the runs made now.

        ``beside`` is further work that shares nothing with this directory's phases (the other
        explorations of a :class:`~subsymbolic.studies.reproduction.Reproduction`), run after
        the experiment. With a sweep, the tasks, the experiment and then ``beside`` run in this
        thread while the sweep trains its networks in another: each fills the cores the other
        leaves idle (the sweep's last networks, each on one core; the start and the end of a
        pool of worker processes). Where ``execution`` chooses nothing
        (:attr:`~subsymbolic.experiment.executors.Execution.chosen`), the experiment beside the
        sweep runs in this process (``beside`` still gets ``execution``): the sweep's threads
        keep the cores busy, and a pool's start would cost more than its workers gain. Nothing
        computed depends on where or in which order: every phase draws from its own random
        stream.
        """
        p = progress or PhaseProgress()
        made = 0
        sweeping = sweep_sizes is not None and not self.sweep_path.exists()
        runs_execution = execution
        if sweeping and (execution is None or not execution.chosen):
            # beside the sweep, whose threads fill the cores: a pool of worker processes would
            # cost more CPU starting (its fork server, the workers' kernels) than it gains
            runs_execution = Execution("serial")

        def tasks_and_runs() -> None:
            nonlocal made
            self.tasks()
            made = self.experiment(execution=runs_execution, progress=p.experiment)
            if beside is not None:
                beside()

        with self.locked():
            self.explore(p.explore)
            self.train(p.train)
            if sweep_sizes is not None:
                # the runs and the further work in this thread, the sweep in another
                self._sweep_beside(tuple(sweep_sizes), p.sweep, tasks_and_runs)
            else:
                tasks_and_runs()
        if report:
            self.report(p.report)
        return made

    def _sweep_beside(
        self, sizes: tuple[int, ...], progress: Progress | None, work: Callable[[], object]
    ) -> None:
        """:meth:`sweep` in a thread of its own while ``work`` runs in this one.

        When ``work`` fails or is interrupted (Ctrl-C reaches this thread only), the sweep stops
        at its next finished network -- every finished one is kept, as for a killed sweep -- and
        the error goes on once it has; an error of the sweep goes on once ``work`` is done.
        """
        stop = threading.Event()

        def watched(done: int, total: int) -> None:
            if stop.is_set():
                raise _Stopped
            if progress is not None:
                progress(done, total)

        with ThreadPoolExecutor(max_workers=1, thread_name_prefix="subsymbolic-sweep") as pool:
            swept = pool.submit(self.sweep, sizes, watched)
            try:
                self._kernels_ready()  # cold cache: the work's processes load the helper's kernels
                work()
                swept.result()
            except BaseException:
                stop.set()
                # the networks in training finish, then this error goes on (not the sweep's
                # own _Stopped, nor a second Ctrl-C that cut this wait short)
                with contextlib.suppress(BaseException):
                    wait([swept])
                raise


class _Stopped(Exception):
    """Raised in the sweep's thread to stop it (:meth:`RunDirectory._sweep_beside`)."""
