"""One root seed decides everything: every seed of the package is derived here.

The spawn keys of :class:`numpy.random.SeedSequence` are the namespace; their lengths keep the
families apart, so no two derivations can meet:

============================  =========================================  ======================
what                          seed                                       function
============================  =========================================  ======================
exploration                   ``SeedSequence(root)`` (no spawn key)      :func:`exploration_rng`
a phase (som, rbf, tasks)     ``SeedSequence(root, spawn_key=``          :func:`phase_rng`
                              ``(phase,))``
a study's seed ``i >= 1``     first 32-bit word of                       :func:`study_seed`
                              ``SeedSequence(root, spawn_key=(9, i))``
a run                         ``SeedSequence(root, spawn_key=``          :func:`run_seed`
                              ``(task, planner_index, run))``
a Gymnasium episode ``e``     first 32-bit word of                       :func:`episode_env_seed`
(the environment's reset)     ``SeedSequence(root, spawn_key=(e,))``
its planner / random policy   ``SeedSequence(root, spawn_key=(e, k))``   :func:`episode_rng`
``subsymbolic plan``'s run    ``SeedSequence(seed)``, its ``--seed``       :func:`plan_rng`
============================  =========================================  ======================

The Gymnasium runner (:mod:`subsymbolic.gym`) is rooted at its own ``--seed``, never at an
experiment's, so its keys may share lengths with the phases' and studies' without meeting them.
``subsymbolic benchmark`` explores and trains from its root seed and roots its episodes at the
first word of ``SeedSequence(root, spawn_key=(10,))``
(:func:`subsymbolic.studies.benchmark.episodes_root`).

Exploration draws from the root itself, so ``subsymbolic explore --seed S`` makes the same
dataset as an experiment with seed ``S``. A run's seed depends on its identity only (see
:meth:`subsymbolic.experiment.specs.RunSpec.seed_sequence`), so no result depends on the order in
which work is done or on which worker does it.
"""

from __future__ import annotations

import numpy as np

__all__ = [
    "PHASES",
    "STUDY_SPAWN_KEY",
    "episode_env_seed",
    "episode_rng",
    "exploration_rng",
    "exploration_seed",
    "phase_rng",
    "phase_seed",
    "plan_rng",
    "run_seed",
    "study_seed",
]

#: Spawn keys of the phases (one-element keys never collide with the longer keys below).
PHASES: dict[str, int] = {"som": 1, "rbf": 2, "tasks": 3}
#: First element of the two-element spawn keys that derive a study's seeds.
STUDY_SPAWN_KEY = 9

assert STUDY_SPAWN_KEY not in PHASES.values()


def exploration_seed(root_seed: int) -> np.random.SeedSequence:
    """The SeedSequence of the exploration: the root seed itself, without a spawn key.

    Examples
    --------
    >>> exploration_seed(5).spawn_key
    ()
    """
    return np.random.SeedSequence(int(root_seed))


def exploration_rng(root_seed: int) -> np.random.Generator:
    """A fresh Generator for the exploration (:func:`exploration_seed`).

    Examples
    --------
    >>> exploration_rng(3).random() == np.random.default_rng(np.random.SeedSequence(3)).random()
    True
    """
    return np.random.default_rng(exploration_seed(root_seed))


def phase_seed(root_seed: int, phase: str) -> np.random.SeedSequence:
    """The SeedSequence of one phase of the experiment rooted at ``root_seed``.

    Examples
    --------
    >>> phase_seed(1, "tasks").spawn_key
    (3,)
    """
    return np.random.SeedSequence(int(root_seed), spawn_key=(PHASES[phase],))


def phase_rng(root_seed: int, phase: str) -> np.random.Generator:
    """A fresh Generator for one phase.

    Examples
    --------
    >>> a = phase_rng(1, "som").random(); b = phase_rng(1, "som").random()
    >>> a == b
    True
    """
    return np.random.default_rng(phase_seed(root_seed, phase))


def run_seed(root_seed: int, task: int, planner_index: int, run: int) -> np.random.SeedSequence:
    """The SeedSequence of one run: ``SeedSequence(root, spawn_key=(task, planner_index, run))``.

    Examples
    --------
    >>> run_seed(20031, 2, 1, 5).spawn_key
    (2, 1, 5)
    """
    key = (int(task), int(planner_index), int(run))
    return np.random.SeedSequence(int(root_seed), spawn_key=key)


def study_seed(root_seed: int, i: int) -> int:
    """Candidate ``i >= 1`` for a study's seeds: the first 32-bit word of ``(STUDY_SPAWN_KEY, i)``.

    :func:`subsymbolic.experiment.study.study_seeds` takes the root seed itself first, then
    these in order, skipping repeats.

    Examples
    --------
    >>> study_seed(20031, 1) == study_seed(20031, 1) != study_seed(20031, 2)
    True
    """
    ss = np.random.SeedSequence(int(root_seed), spawn_key=(STUDY_SPAWN_KEY, int(i)))
    return int(ss.generate_state(1, dtype=np.uint32)[0])


def episode_env_seed(root_seed: int, episode: int) -> int:
    """The seed a Gymnasium episode resets its environment with (both policies share it).

    Examples
    --------
    >>> episode_env_seed(7, 0) == episode_env_seed(7, 0) != episode_env_seed(7, 1)
    True
    """
    ss = np.random.SeedSequence(int(root_seed), spawn_key=(int(episode),))
    return int(ss.generate_state(1)[0])


def episode_rng(root_seed: int, episode: int, policy: int) -> np.random.Generator:
    """The Generator of one policy (1: the planner, 2: random actions) in a Gymnasium episode.

    Examples
    --------
    >>> episode_rng(7, 0, 1).random() == episode_rng(7, 0, 1).random()
    True
    """
    return np.random.default_rng(
        np.random.SeedSequence(int(root_seed), spawn_key=(int(episode), int(policy)))
    )


def plan_rng(seed: int) -> np.random.Generator:
    """The Generator of the one run ``subsymbolic plan --seed S`` makes: ``SeedSequence(S)``.

    Rooted at its own ``--seed``, like the Gymnasium runner, never at an experiment's.

    Examples
    --------
    >>> plan_rng(3).random() == np.random.default_rng(3).random()
    True
    """
    return np.random.default_rng(np.random.SeedSequence(int(seed)))
