"""One root seed decides everything.

Exploration draws from ``SeedSequence(root)`` itself (so ``subsymbolic explore --seed S`` makes the
same dataset as an experiment with seed ``S``); every later phase draws from its own
``SeedSequence(root, spawn_key=(phase,))``, and each
run from ``SeedSequence(root, spawn_key=(task, planner_index, run))`` (see
:meth:`subsymbolic.experiment.specs.RunSpec.seed_sequence`), so no result depends on the order in
which work is done or on which worker does it.
"""

from __future__ import annotations

import numpy as np

#: Spawn keys of the phases (one-element keys never collide with the three-element run keys).
PHASES: dict[str, int] = {"som": 1, "rbf": 2, "tasks": 3}


def phase_seed(root_seed: int, phase: str) -> np.random.SeedSequence:
    """The SeedSequence of one phase of the experiment rooted at ``root_seed``."""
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
