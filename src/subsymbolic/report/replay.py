"""Replaying a stored run: the same run made again, with the plan of every step recorded.

A stored run has its trajectory, the map unit of every perception and the actions taken, but not
the plans. :func:`replay_run` makes the run again -- its Generator comes from the experiment's
root seed and the run's identity only (:meth:`~subsymbolic.experiment.specs.RunSpec.rng`, as
:func:`~subsymbolic.experiment.runner.run_one` makes it) -- with the ``on_step`` hook of
:func:`~subsymbolic.agent.run_episode` recording each plan, and refuses to go on unless the
replay gives the stored record exactly. The step-throughs drawn from a replay:
:mod:`subsymbolic.report.animation`.

Examples
--------
>>> # replay = replay_run("runs/paper", task=1, planner="rbf", run=1); len(replay.plans)
"""

from __future__ import annotations

import os
from collections.abc import Mapping, Sequence
from dataclasses import dataclass, fields
from pathlib import Path
from typing import Any

import numpy as np

from subsymbolic.agent import RunRecord, run_episode
from subsymbolic.config import Config
from subsymbolic.errors import InputError
from subsymbolic.experiment.rundir import RunDirFiles
from subsymbolic.experiment.runner import RunContext
from subsymbolic.experiment.specs import RunSpec
from subsymbolic.experiment.success import arrived
from subsymbolic.experiment.tasks import Task
from subsymbolic.planning.planners import Plan
from subsymbolic.world import World

__all__ = ["UNREPEATABLE", "RunReplay", "replay", "replay_run"]

#: Fields of a stored run that a replay need not repeat: the wall-clock time it took.
UNREPEATABLE = frozenset({"wall_s"})


@dataclass(frozen=True)
class RunReplay:
    """A stored run made again, with the plan of every step.

    Attributes
    ----------
    spec
        The run's identity.
    record
        The stored run (the results store's row).
    plans
        The plan made at each step (``None`` where the planner found none): one per executed
        action, and one more for a run that ended for want of a plan.
    task
        The task (start and goal poses).
    config
        The run directory's configuration.
    world
        A world of the run's arena and robot (for the sonar cones; not the replay's own).
    som, links
        The trained map and its action-links.
    """

    spec: RunSpec
    record: dict[str, Any]
    plans: tuple[Plan | None, ...]
    task: Task
    config: Config
    world: World
    som: Any
    links: Any

    @property
    def trajectory(self) -> np.ndarray:
        """``(steps + 1, 3)`` poses, the start first."""
        return np.asarray(self.record["trajectory"], dtype=np.float64).reshape(-1, 3)

    @property
    def arrived(self) -> bool:
        """Whether the run arrived (:func:`subsymbolic.experiment.success.arrived`)."""
        return arrived(self.record, self.config.experiment)


def _stored_run(results: Sequence[Mapping[str, Any]], spec: RunSpec,
                store: Path) -> dict[str, Any]:
    for row in results:
        if (int(row["task"]), str(row["planner"]), int(row["run"])) == (
                spec.task, spec.planner, spec.run):
            return dict(row)
    raise InputError(f"run {spec.key} is not in the results store (is the experiment done?)",
                     store)


def _differences(replayed: RunRecord, stored: Mapping[str, Any]) -> list[str]:
    """The fields in which a replay differs from the stored run (optional ones missing there
    are not compared)."""
    made = replayed.to_dict()
    out = []
    for f in fields(RunRecord):
        if f.name in UNREPEATABLE or (f.metadata["optional"] and stored.get(f.name) is None):
            continue
        if made[f.name] != stored.get(f.name):
            out.append(f.name)
    return out


def replay_run(run_dir: str | os.PathLike[str] | RunDirFiles, task: int, planner: str,
               run: int) -> RunReplay:
    """Make a stored run of a run directory again, recording each plan (:func:`replay`).

    Parameters
    ----------
    run_dir
        The run directory (configuration, tasks, model and results store).
    task, planner, run
        The run's identity (tasks and runs numbered from 1).

    Returns
    -------
    RunReplay

    Raises
    ------
    InputError
        When the run is not stored, or the replay differs from it (naming the fields).

    Examples
    --------
    >>> # replay = replay_run("runs/paper", 1, "rbf", 1); len(replay.plans)
    """
    files = RunDirFiles.of(run_dir)
    config = files.read_config()
    tasks = files.read_tasks(config)
    planners = tuple(config.experiment.planners)
    if planner not in planners:
        raise InputError(f"planner {planner!r} is not one of this experiment's {planners}",
                         files.config_path)
    if not 1 <= task <= len(tasks):
        raise InputError(f"task {task} is not one of this experiment's 1..{len(tasks)}",
                         files.tasks_path)
    spec = RunSpec(task, planner, run)
    stored = _stored_run(files.read_results(config), spec, files.store_path)
    try:
        context = RunContext(config, files.read_model(), tuple(tasks),
                             arena=files.read_arena(config))
        return replay(context, stored)
    except InputError as e:
        raise InputError(e.message, files.store_path) from None


def replay(context: RunContext, stored: Mapping[str, Any]) -> RunReplay:
    """Make the stored run ``stored`` (a results-store row) again, recording each plan.

    The run's Generator is :meth:`~subsymbolic.experiment.specs.RunSpec.rng` of the root seed
    and the run's identity, its world and planner those of ``context`` (the run directory's
    configuration, tasks, model and arena; its planners are built once, for every run it
    replays), as :func:`~subsymbolic.experiment.runner.run_one` makes them.

    Raises
    ------
    InputError
        When the replay differs from the stored run in any field but ``wall_s`` (naming them):
        a step-through of another run than the one stored would mislead.
    """
    spec = RunSpec(int(stored["task"]), str(stored["planner"]), int(stored["run"]))
    config, model = context.config, context.model
    plans: list[Plan | None] = []
    the_task = context.tasks[spec.task - 1]
    replayed = run_episode(
        context.world(), model.som, context.planner(spec.planner), the_task.start,
        the_task.goal, spec.rng(config.seed, config.experiment.planners),
        time_limit_s=config.experiment.time_limit_s,
        on_step=lambda _unit, plan: plans.append(plan),
    )
    differ = _differences(replayed, stored)
    if differ:
        raise InputError(
            f"replaying run {spec.key} did not give the stored run (it differs in "
            f"{', '.join(differ)}): the code or the files changed since it was made")
    return RunReplay(spec, dict(stored), tuple(plans), the_task, config,
                     World(context.world().arena, config.robot), model.som, model.links)
