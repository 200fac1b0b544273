"""Extending a run directory to a larger configuration (``--extend``) instead of refusing it.

A run directory belongs to one configuration. Some changes leave every file already made, and
every run already stored, exactly what a fresh directory of the new configuration would hold;
those, and only those, are *sound to extend*:

``experiment.runs`` increased
    A run's seed is ``(root seed, task, planner position, run number)``
    (:meth:`~subsymbolic.experiment.specs.RunSpec.seed_sequence`): runs ``1..N`` of a larger
    experiment are the runs of the smaller one.
``experiment.tasks`` increased (tasks drawn at random)
    :func:`~subsymbolic.experiment.tasks.draw_tasks` draws task after task from one Generator
    of the root seed, so the first ``N`` tasks of a larger draw are the ``N`` tasks of a smaller
    draw (checked against ``tasks.json`` before anything is written).
``experiment.task_poses`` appended to
    The tasks already listed keep their numbers and poses.
``experiment.planners`` appended to
    A planner's runs are seeded by its position in the list: planners added *after* the existing
    ones leave the existing planners' runs unchanged (inserting or reordering does not).
``experiment.far_from_goal_m``, ``experiment.arrival_heading_deg``
    Only the report uses them (the aliasing threshold, the arrival tolerances).

Anything else (the seed, the arena, the robot, the exploration, the map, the RBF networks, the
planner settings, the time limit, fewer runs, tasks or planners, ...) changes what is already
made, and is refused with the reason (:func:`mismatch_text`).

Exploration, model training and the Fig. 6 sweep use no ``experiment.*`` key, so the dataset,
the networks and ``rbf_sweep.csv`` are kept. ``model/model.json`` records the whole
configuration, so it is rewritten with the new one, and the model hash the results store records
(and every stored run carries) follows: an extended directory's files and results are then those
of a fresh directory made with the new configuration.

:func:`extend_run_directory` does it, holding the run directory's lock; the steps are ordered so
that an extension interrupted at any point is finished by running the same ``--extend`` command
again (the results store is updated first, in one transaction; ``config.toml`` is replaced last,
atomically).

Examples
--------
>>> from subsymbolic.config import load_config
>>> old = load_config(overrides=["experiment.runs=2"])
>>> new = load_config(overrides=["experiment.runs=4"])
>>> [(d.key, d.old, d.new, d.sound) for d in examine(old, new)]
[('experiment.runs', 2, 4, True)]
>>> examine(new, old)[0].reason
'fewer runs per task and planner: runs 3..4 of the directory would not belong to it'
"""

from __future__ import annotations

import json
import os
from collections.abc import Sequence
from dataclasses import dataclass
from pathlib import Path
from typing import Any, Final

from subsymbolic.config import Config, config_differences, config_to_toml
from subsymbolic.errors import InputError
from subsymbolic.experiment.layout import CONFIG_FILE, MODEL_DIR, TASKS_FILE
from subsymbolic.experiment.manifest import model_content_hash
from subsymbolic.experiment.rundir import RunDirFiles
from subsymbolic.experiment.tasks import Task, draw_tasks
from subsymbolic.io import atomic_write_json, atomic_write_text, file_kind, load_json

__all__ = [
    "EXTEND_FLAG",
    "Difference",
    "Extension",
    "examine",
    "extend_run_directory",
    "extendable",
    "mismatch_text",
]

#: The command-line flag that extends a run directory (named in the messages).
EXTEND_FLAG: Final = "--extend"

#: What ``--extend`` accepts, in words (the refusal says it).
_WHAT_EXTENDS: Final = (
    f"{EXTEND_FLAG} only adds runs, tasks or planners (a larger experiment.runs or "
    "experiment.tasks, planners appended to experiment.planners, poses appended to "
    "experiment.task_poses) or takes a new experiment.far_from_goal_m or "
    "experiment.arrival_heading_deg"
)

#: Why a key outside ``experiment`` cannot change in an existing directory, by its first part.
_SECTION_REASONS: Final = {
    "seed": "the root seed decides the exploration, the model, the tasks and every run",
    "arena": "the exploration, the model, the tasks and every run happen in the arena",
    "robot": "the exploration, the model and every run depend on the robot",
    "exploration": "the dataset, and so the model and every run, depend on it",
    "som": "the map, and so every run, depend on it",
    "rbf": "the RBF networks, Fig. 6's sweep and the RBF planner's runs depend on it",
    "planner": "the planners' choices in every run depend on it",
}

#: Why an ``experiment`` key other than the extendable ones cannot change.
_EXPERIMENT_REASONS: Final = {
    "experiment.time_limit_s": "every run ends at the time limit: the runs made used the old one",
    "experiment.min_task_separation_m": "the tasks are drawn with it: the runs made used the "
    "old tasks",
    "experiment.min_task_turn_deg": "the tasks are drawn with it: the runs made used the old "
    "tasks",
}


@dataclass(frozen=True)
class Difference:
    """One key whose value differs between a run directory's configuration and a new one.

    ``reason`` says why the directory cannot be extended over it; ``None`` when it can.
    """

    key: str
    old: Any
    new: Any
    reason: str | None

    @property
    def sound(self) -> bool:
        """Whether a run directory can be extended over this difference."""
        return self.reason is None

    def __str__(self) -> str:
        return f"{self.key} {self.old!r} (directory) -> {self.new!r} (now)"


@dataclass(frozen=True)
class Extension:
    """What :func:`extend_run_directory` did: the differences taken, the runs kept."""

    differences: tuple[Difference, ...]
    kept_runs: int

    def __str__(self) -> str:
        changes = ", ".join(f"{d.key} {d.old!r} -> {d.new!r}" for d in self.differences)
        runs = "run" if self.kept_runs == 1 else "runs"
        return f"{changes} ({self.kept_runs} {runs} kept, only the missing ones run)"


def _span(what: str, first: int, last: int) -> str:
    """``run 3`` or ``runs 3..4``."""
    return f"{what} {first}" if first == last else f"{what}s {first}..{last}"


def _reason(key: str, old: Any, new: Any, saved: Config, wanted: Config) -> str | None:
    """Why ``key`` cannot change from ``old`` to ``new`` in an existing directory (None: it can)."""
    s, w = saved.experiment, wanted.experiment
    if key == "experiment.runs":
        if new > old:
            return None
        return (f"fewer runs per task and planner: {_span('run', new + 1, old)} of the directory "
                "would not belong to it")
    if key == "experiment.tasks":
        if s.task_poses is not None or w.task_poses is not None:
            return ("with experiment.task_poses set, the tasks are those poses and "
                    "experiment.tasks is not used: leave it as it was")
        if new > old:
            return None
        return f"fewer tasks: {_span('task', new + 1, old)} of the directory would not belong to it"
    if key == "experiment.task_poses":
        if old is not None and new is not None and len(new) > len(old) and new[: len(old)] == old:
            return None
        return ("the tasks would change: the runs made used the old ones (only poses appended "
                "after the listed ones can be added)")
    if key == "experiment.planners":
        old_t, new_t = tuple(old), tuple(new)
        gone = [p for p in old_t if p not in new_t]
        if gone:
            return (f"planner(s) {', '.join(gone)} would be dropped: their runs are in the "
                    "directory")
        if new_t[: len(old_t)] == old_t:
            return None
        return ("a run's seed follows its planner's position in experiment.planners: keep the "
                f"planners {', '.join(old_t)} first, in that order, and append the new ones")
    if key in ("experiment.far_from_goal_m", "experiment.arrival_heading_deg"):
        return None  # only the report's aliasing and arrival readings use them
    if key in _EXPERIMENT_REASONS:
        return _EXPERIMENT_REASONS[key]
    section = key.split(".", 1)[0]
    return _SECTION_REASONS.get(section, "the files and runs already made depend on it")


def examine(saved: Config, wanted: Config) -> list[Difference]:
    """Every key that differs from ``saved`` (a directory's) to ``wanted``, with its verdict.

    Examples
    --------
    >>> from subsymbolic.config import load_config
    >>> d = examine(Config(), load_config(overrides=["seed=7"]))[0]
    >>> d.key, d.sound, str(d)
    ('seed', False, 'seed 20031 (directory) -> 7 (now)')
    """
    return [
        Difference(key, old, new, _reason(key, old, new, saved, wanted))
        for key, old, new in config_differences(saved, wanted)
    ]


def extendable(saved: Config, wanted: Config) -> bool:
    """Whether a directory of ``saved`` can be extended to ``wanted`` (and they differ).

    Examples
    --------
    >>> from subsymbolic.config import load_config
    >>> extendable(Config(), load_config(overrides=["experiment.runs=30"]))
    True
    >>> extendable(Config(), Config())
    False
    """
    diffs = examine(saved, wanted)
    return bool(diffs) and all(d.sound for d in diffs)


def _listed(items: Sequence[str], shown: int) -> str:
    parts = list(items[:shown])
    if len(items) > shown:
        parts.append(f"and {len(items) - shown} more")
    return ", ".join(parts)


def mismatch_text(
    saved: Config,
    wanted: Config,
    directory: str | os.PathLike[str] = "DIR",
    *,
    extend: bool = False,
    shown: int = 4,
) -> str:
    """Why a run directory refuses a configuration, the keys that differ, and how to go on.

    Without ``extend`` it names the keys (old -> new) and the ways on: ``--extend`` where every
    difference is sound to extend, else why ``--extend`` cannot help. With ``extend`` (the flag
    was given but some difference is not sound) it names the keys and why each cannot be
    extended over.

    Examples
    --------
    >>> from subsymbolic.config import load_config
    >>> print(mismatch_text(load_config(overrides=["seed=1"]), Config()))
    ... # doctest: +NORMALIZE_WHITESPACE
    run directory belongs to a different configuration: seed 1 (directory) -> 20031 (now); use a
    new run directory (e.g. runs/other), or repeat the settings the directory was made with
    (its config.toml: --config DIR/config.toml); --extend cannot help: seed: the root seed
    decides the exploration, the model, the tasks and every run
    """
    diffs = examine(saved, wanted)
    listed = _listed([str(d) for d in diffs], shown) or "the fingerprints differ"
    unsound = [d for d in diffs if not d.sound]
    why = _listed([f"{d.key}: {d.reason}" for d in unsound], shown)
    other_ways = (
        "use a new run directory (e.g. runs/other), or repeat the settings the directory was "
        f"made with (its config.toml: --config {Path(directory) / 'config.toml'})"
    )
    if extend:
        return (f"cannot extend the run directory to this configuration: {listed}; {why}; "
                f"{_WHAT_EXTENDS}; {other_ways}")
    head = f"run directory belongs to a different configuration: {listed}"
    if diffs and not unsound:
        return (f"{head}; add {EXTEND_FLAG} to extend the directory to it (the runs made are "
                f"kept, only the new ones run), or {other_ways}")
    if not diffs:
        return f"{head}; {other_ways}"
    return f"{head}; {other_ways}; {EXTEND_FLAG} cannot help: {why}"


def _model_json_text(model_dir: Path, wanted: Config) -> str | None:
    """``model.json`` as a fresh model trained for ``wanted`` would have it (None: no model)."""
    path = model_dir / "model.json"
    if file_kind(path) != "file":
        return None
    data = load_json(path)
    if not isinstance(data, dict) or not isinstance(data.get("config"), dict):
        raise InputError("not a subsymbolic model description (no configuration)", path)
    data["config"] = wanted.model_dump(mode="json")
    # exactly as subsymbolic.io.atomic_write_json spells it (Model.save writes it so)
    return json.dumps(data, indent=2, sort_keys=True)


def _extended_tasks(files: RunDirFiles, wanted: Config) -> list[Task] | None:
    """The tasks of ``wanted`` if ``tasks.json`` holds their first ones (None: no tasks yet).

    Raises
    ------
    InputError
        Naming ``tasks.json`` if it does not hold the first tasks of ``wanted``'s draw.
    """
    if not files.tasks_path.exists():
        return None
    from subsymbolic.seeding import phase_rng
    from subsymbolic.world import World

    held = files.read_tasks()
    world = World(files.read_arena(wanted), wanted.robot)
    drawn = draw_tasks(world, wanted.experiment, phase_rng(wanted.seed, "tasks"))
    if len(held) > len(drawn) or [
        Task.from_dict(t.to_dict()) for t in drawn[: len(held)]
    ] != held:
        raise InputError(
            f"cannot extend: the file's {len(held)} task(s) are not the first tasks the new "
            "configuration draws (was it edited?); use a new run directory",
            files.tasks_path,
        )
    return drawn


def extend_run_directory(
    run_dir: str | os.PathLike[str] | RunDirFiles, wanted: Config
) -> Extension:
    """Extend a run directory to ``wanted``: keep everything made, make it ``wanted``'s.

    Call it holding the directory's lock (:meth:`subsymbolic.pipeline.RunDirectory.locked`;
    ``RunDirectory(path, config, extend=True)`` does). The directory's ``config.toml`` is read
    here, under the lock. Nothing runs here: the missing runs are the experiment's to make.

    In order: (1) every difference is checked and ``tasks.json`` is checked to hold the first
    tasks of the new draw, before anything is written; (2) the results store takes the new
    fingerprint, configuration and model hash, its runs re-tagged with that hash, in one
    transaction; (3) ``model/model.json`` records the new configuration; (4) ``tasks.json``
    gets the added tasks; (5) ``config.toml`` is replaced. Each write is atomic, and an
    extension stopped between them is finished by calling this again with the same ``wanted``.

    Returns
    -------
    Extension
        The differences taken and the runs kept (no differences: nothing was to do).

    Raises
    ------
    InputError
        If a difference is not sound to extend (the message names each key and why), the tasks
        or the model are not what the directory's configuration made, or the store belongs to
        neither configuration; nothing is changed.
    """
    from subsymbolic.experiment.store import ResultsStore

    files = RunDirFiles.of(run_dir)
    saved = files.read_config()
    diffs = examine(saved, wanted)
    if not diffs:
        return Extension((), 0)
    if not all(d.sound for d in diffs):
        raise InputError(mismatch_text(saved, wanted, files.path, extend=True), files.path)
    more_tasks = any(d.key in ("experiment.tasks", "experiment.task_poses") for d in diffs)
    tasks = _extended_tasks(files, wanted) if more_tasks else None  # (else tasks.json is kept)

    model_dir = files.path / MODEL_DIR
    model_text = _model_json_text(model_dir, wanted)
    current_hash = files.model_hash() if model_text is not None else None
    new_hash = (
        None if model_text is None
        else model_content_hash(model_dir, replaced={"model.json": model_text.encode("utf-8")})
    )
    new_fp = wanted.fingerprint()
    kept = 0
    if files.store_path.exists():
        with ResultsStore.open_readonly(files.store_path) as peek:
            stored_fp, stored_model = peek.fingerprint, peek.model_hash
        if stored_fp not in (saved.fingerprint(), new_fp):
            raise InputError(
                f"cannot extend: the results store belongs to another configuration (fingerprint "
                f"{stored_fp}) than config.toml ({saved.fingerprint()})",
                files.store_path,
            )
        if stored_model is not None and stored_model not in (current_hash, new_hash):
            raise InputError(
                "cannot extend: the runs stored were made with another model than model/ holds "
                "(it was replaced or removed); put the original back or use a new run directory",
                files.store_path,
            )
        config_json = json.dumps(wanted.model_dump(mode="json"), sort_keys=True)
        with ResultsStore(files.store_path, stored_fp) as store:
            store.rebind(new_fp, config_json, new_hash)
            kept = store.count()
    # each file is recorded in the manifest as soon as it is written (a stopped extension
    # is finished by running it again)
    if model_text is not None and new_hash != current_hash:
        files.manifest.begin(MODEL_DIR)
        atomic_write_text(model_dir / "model.json", model_text)
        files.manifest.record(MODEL_DIR)
    if tasks is not None:
        entries = [t.to_dict() for t in tasks]
        if load_json(files.tasks_path) != entries:
            files.manifest.begin(TASKS_FILE)
            atomic_write_json(files.tasks_path, entries)
            files.manifest.record(TASKS_FILE)
    files.manifest.begin(CONFIG_FILE)
    atomic_write_text(files.config_path, config_to_toml(wanted))
    files.manifest.record(CONFIG_FILE)
    return Extension(tuple(diffs), kept)
