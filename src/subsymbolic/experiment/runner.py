"""The paper's experiment: every (task, planner, run) of a configuration, run by any executor.

:class:`RunContext` is the payload sent once to each worker (configuration, trained model,
tasks); :func:`run_one` is the run function the executors call. A run's result depends on the
context and the run's identity only, so serial, process and Dask executions agree exactly.
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass, field
from typing import Any

from subsymbolic.agent import run_episode
from subsymbolic.config import Config
from subsymbolic.experiment.executors import Execution, offset_progress, run_pending
from subsymbolic.experiment.specs import RunSpec, experiment_specs, pending_specs
from subsymbolic.experiment.store import ResultsStore
from subsymbolic.experiment.tasks import Task
from subsymbolic.model import Model
from subsymbolic.planning.planners import Planner
from subsymbolic.world import Arena, World, load_arena


@dataclass
class RunContext:
    """Everything a run needs; built once, sent once to each worker.

    ``arena`` travels with the context, so workers on other machines need no arena file; the
    world and the planners are built lazily, once per process, and not pickled.
    """

    config: Config
    model: Model
    tasks: tuple[Task, ...]
    arena: Arena | None = None
    _world: World | None = field(default=None, repr=False, compare=False)
    _planners: dict[str, Planner] = field(default_factory=dict, repr=False, compare=False)

    def __getstate__(self) -> dict[str, Any]:
        state = self.__dict__.copy()
        state["_world"] = None
        state["_planners"] = {}
        return state

    def world(self) -> World:
        """This process's world (built on first use)."""
        if self._world is None:
            arena = self.arena if self.arena is not None else load_arena(self.config.arena)
            self._world = World(arena, self.config.robot)
        return self._world

    def planner(self, name: str) -> Planner:
        """This process's planner ``name`` (built on first use; the RBF planner's guessed links
        are computed once)."""
        if name not in self._planners:
            self._planners[name] = self.model.planner(name, self.config.planner)
        return self._planners[name]

    def warm_up(self) -> None:
        """Compile (or load from Numba's cache) every kernel a run uses, here and now.

        Called before local worker processes start, so that with an empty cache the kernels are
        compiled once and cached, instead of by every worker at the same time.
        """
        import numpy as np

        rng = np.random.default_rng(0)  # its draws are thrown away: this only compiles
        world = self.world()
        task = self.tasks[0]
        world.set_pose(task.start)
        perception = world.sense(rng)
        world.step(0, rng)
        world.set_pose(task.start)
        for name in self.config.experiment.planners:
            self.planner(name).plan(perception, perception, rng)
            n = self.model.som.n_units
            self.planner(name).plan_units(0, min(1, n - 1), rng)

    def specs(self) -> list[RunSpec]:
        """All runs of the experiment, in the paper's order."""
        exp = self.config.experiment
        return experiment_specs(len(self.tasks), exp.runs, exp.planners)


def run_one(context: RunContext, spec: RunSpec) -> dict[str, Any]:
    """Make one run: the run's Generator comes from the root seed and ``spec`` only.

    Examples
    --------
    >>> # result = run_one(context, RunSpec(1, "rbf", 1)); result["complete"]
    """
    cfg = context.config
    rng = spec.rng(cfg.seed, cfg.experiment.planners)
    task = context.tasks[spec.task - 1]
    record = run_episode(
        context.world(),
        context.model.som,
        context.planner(spec.planner),
        task.start,
        task.goal,
        rng,
        time_limit_s=cfg.experiment.time_limit_s,
    )
    result = record.to_dict()
    result.update(task=spec.task, planner=spec.planner, run=spec.run)
    return result


def run_experiment(
    store: ResultsStore,
    context: RunContext,
    *,
    execution: Execution | None = None,
    retries: int = 2,
    progress: Callable[[int, int], None] | None = None,
) -> int:
    """Run every run of the experiment not yet in ``store``, committing each as it finishes.

    The resume loop is :func:`~subsymbolic.experiment.executors.run_pending`'s; this adds the
    experiment's runs, the kernels' warm-up before workers start, and progress over all runs
    (those already stored count as done). ``execution`` says where the runs run
    (:class:`~subsymbolic.experiment.executors.Execution`; default: local worker processes).

    Returns the number of runs made now (0 when the store is already complete).
    """
    specs = context.specs()
    todo = pending_specs(specs, store.completed_keys())
    execution = Execution() if execution is None else execution
    if todo and execution.name != "serial":
        context.warm_up()
    return run_pending(
        run_one,
        context,
        todo,
        store,
        execution=execution,
        retries=retries,
        progress=offset_progress(progress, len(specs) - len(todo), len(specs)),
    )


__all__ = ["RunContext", "run_experiment", "run_one"]
