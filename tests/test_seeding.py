"""Every seed of the package comes from subsymbolic.seeding, and the derivations never change."""

from __future__ import annotations

import numpy as np

from subsymbolic import seeding
from subsymbolic.experiment.specs import RunSpec
from subsymbolic.studies.design import study_seeds


def _words(ss: np.random.SeedSequence) -> list[int]:
    return ss.generate_state(4).tolist()


def test_derivations_are_the_documented_seed_sequences() -> None:
    # spelled out literally: a change here changes every result of every run directory
    root = 20031
    assert _words(seeding.exploration_seed(root)) == _words(np.random.SeedSequence(root))
    for phase, key in (("som", 1), ("rbf", 2), ("tasks", 3)):
        want = np.random.SeedSequence(root, spawn_key=(key,))
        assert _words(seeding.phase_seed(root, phase)) == _words(want)
    want = np.random.SeedSequence(root, spawn_key=(4, 2, 17))
    assert _words(seeding.run_seed(root, 4, 2, 17)) == _words(want)
    word = int(np.random.SeedSequence(root, spawn_key=(9, 3)).generate_state(1, np.uint32)[0])
    assert seeding.study_seed(root, 3) == word


def test_callers_use_the_seeding_module() -> None:
    planners = ("original", "neighbourhood", "rbf")
    ss = RunSpec(2, "rbf", 5).seed_sequence(7, planners)
    assert _words(ss) == _words(seeding.run_seed(7, 2, 2, 5))
    seeds = study_seeds(20031, 4)
    assert seeds[0] == 20031
    assert seeds[1:] == [seeding.study_seed(20031, i) for i in (1, 2, 3)]  # no repeat here


def test_key_families_never_meet() -> None:
    keys = [seeding.exploration_seed(1).spawn_key]
    keys += [seeding.phase_seed(1, p).spawn_key for p in seeding.PHASES]
    keys += [(seeding.STUDY_SPAWN_KEY, i) for i in range(1, 4)]
    keys += [seeding.run_seed(1, t, p, r).spawn_key for t in (1, 2) for p in (0, 1) for r in (1, 2)]
    assert len(set(keys)) == len(keys)
    assert len({len(k) for k in keys}) == 4  # each family has its own key length
    assert seeding.STUDY_SPAWN_KEY not in seeding.PHASES.values()
