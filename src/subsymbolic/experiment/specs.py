"""The identity of one experimental run and the order in which runs are made.

A run is one attempt of one planner at one task. It is identified by :class:`RunSpec`
``(task, planner, run)``; tasks and runs are numbered from 1, as in the paper's tables, so a
run's key reads like ``t1-original-r07``.

Everything random in a run derives from the experiment's root seed and the run's identity
only (:meth:`RunSpec.seed_sequence`), never from the worker it lands on or the order runs finish
in, so serial, multi-process and cluster executions give identical results.

Order
-----
The paper ran "sequences consisting of one run of each of the planners" (section 4.3).
:func:`experiment_specs` yields them run-major: for run ``r``, for task ``t``, one run of each
planner. A sequence is therefore the planners, back to back, on one task; and an experiment
stopped early has the same number of runs of every task and planner (up to the last, unfinished
round), so the partial results are balanced, not one task complete and the others missing.
"""

from __future__ import annotations

import re
from collections.abc import Collection, Iterable, Sequence
from dataclasses import dataclass

import numpy as np

from subsymbolic.seeding import run_seed

_KEY_RE = re.compile(r"^t(?P<task>[0-9]+)-(?P<planner>.+)-r(?P<run>[0-9]+)$")
_PLANNER_RE = re.compile(r"^[A-Za-z_][A-Za-z0-9_]*$")


@dataclass(frozen=True, order=True)
class RunSpec:
    """One run of one planner at one task.

    Parameters
    ----------
    task
        Task number, from 1.
    planner
        Planner name (``"original"``, ``"neighbourhood"``, ``"rbf"``, ...): letters, digits and
        underscores.
    run
        Run number within the task and planner, from 1.

    Examples
    --------
    >>> spec = RunSpec(task=1, planner="original", run=7)
    >>> spec.key
    't1-original-r07'
    >>> RunSpec.from_key("t1-original-r07") == spec
    True
    >>> spec.planner_index(("original", "neighbourhood", "rbf"))
    0
    """

    task: int
    planner: str
    run: int

    def __post_init__(self) -> None:
        for name in ("task", "run"):
            value = getattr(self, name)
            if isinstance(value, bool) or not isinstance(value, int | np.integer):
                raise TypeError(f"RunSpec.{name} must be an int, got {type(value).__name__}")
            if value < 1:
                raise ValueError(f"RunSpec.{name} is numbered from 1, got {value}")
            object.__setattr__(self, name, int(value))
        if not isinstance(self.planner, str) or not _PLANNER_RE.match(self.planner):
            raise ValueError(
                f"RunSpec.planner must be a name of letters, digits and '_', got {self.planner!r}"
            )

    @property
    def key(self) -> str:
        """A readable unique key, ``t{task}-{planner}-r{run:02d}``."""
        return f"t{self.task}-{self.planner}-r{self.run:02d}"

    @classmethod
    def from_key(cls, key: str) -> RunSpec:
        """Parse a key made by :attr:`key` back into a :class:`RunSpec`.

        Examples
        --------
        >>> RunSpec.from_key("t3-rbf-r12")
        RunSpec(task=3, planner='rbf', run=12)
        """
        m = _KEY_RE.match(key)
        if m is None:
            raise ValueError(f"not a run key: {key!r} (expected like 't1-original-r07')")
        return cls(int(m["task"]), m["planner"], int(m["run"]))

    def planner_index(self, planners: Sequence[str]) -> int:
        """Position of this run's planner in ``planners``.

        Raises
        ------
        ValueError
            If the planner is not in ``planners``.
        """
        try:
            return list(planners).index(self.planner)
        except ValueError:
            raise ValueError(
                f"planner {self.planner!r} of run {self.key} is not one of {tuple(planners)}"
            ) from None

    def seed_sequence(self, root_seed: int, planners: Sequence[str]) -> np.random.SeedSequence:
        """The run's seed: ``SeedSequence(root_seed, spawn_key=(task, planner_index, run))``.

        It depends on the root seed and the run's identity only. Note that the planner enters
        through its position in ``planners``, so the same planner tuple must be used whenever
        an experiment is resumed or reproduced.

        Examples
        --------
        >>> spec = RunSpec(2, "rbf", 5)
        >>> ss = spec.seed_sequence(20031, ("original", "neighbourhood", "rbf"))
        >>> ss.spawn_key
        (2, 2, 5)
        """
        if isinstance(root_seed, bool) or not isinstance(root_seed, int | np.integer):
            raise TypeError(f"root_seed must be an int, got {type(root_seed).__name__}")
        if root_seed < 0:
            raise ValueError(f"root_seed must be non-negative, got {root_seed}")
        return run_seed(root_seed, self.task, self.planner_index(planners), self.run)

    def rng(self, root_seed: int, planners: Sequence[str]) -> np.random.Generator:
        """A fresh ``numpy.random.Generator`` seeded by :meth:`seed_sequence`.

        Examples
        --------
        >>> planners = ("original", "rbf")
        >>> a = RunSpec(1, "rbf", 1).rng(7, planners).random()
        >>> b = RunSpec(1, "rbf", 1).rng(7, planners).random()
        >>> a == b
        True
        """
        return np.random.default_rng(self.seed_sequence(root_seed, planners))


def experiment_specs(n_tasks: int, n_runs: int, planners: Sequence[str]) -> list[RunSpec]:
    """All runs of an experiment in the order they are made (run-major sequences).

    For run ``r`` in ``1..n_runs``, for task ``t`` in ``1..n_tasks``, one run of each planner in
    the order of ``planners``: the paper's "sequences consisting of one run of each of the
    planners".

    Parameters
    ----------
    n_tasks, n_runs
        Numbers of tasks and of runs per task and planner (at least 1 each).
    planners
        Planner names, distinct.

    Examples
    --------
    >>> [s.key for s in experiment_specs(2, 1, ("original", "rbf"))]
    ['t1-original-r01', 't1-rbf-r01', 't2-original-r01', 't2-rbf-r01']
    >>> len(experiment_specs(5, 22, ("original", "neighbourhood", "rbf")))
    330
    """
    if n_tasks < 1 or n_runs < 1:
        raise ValueError(f"n_tasks and n_runs must be at least 1, got {n_tasks} and {n_runs}")
    names = tuple(planners)
    if not names:
        raise ValueError("at least one planner is needed")
    if len(set(names)) != len(names):
        raise ValueError(f"planner names must be distinct, got {names}")
    return [
        RunSpec(task, planner, run)
        for run in range(1, n_runs + 1)
        for task in range(1, n_tasks + 1)
        for planner in names
    ]


def pending_specs(specs: Iterable[RunSpec], completed: Collection[RunSpec]) -> list[RunSpec]:
    """The runs of ``specs`` not in ``completed``, in their order (what a resume still has to do).

    Examples
    --------
    >>> specs = experiment_specs(1, 2, ("original",))
    >>> [s.key for s in pending_specs(specs, {specs[0]})]
    ['t1-original-r02']
    """
    done = completed if isinstance(completed, set | frozenset) else set(completed)
    return [s for s in specs if s not in done]
