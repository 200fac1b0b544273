"""Run identities: keys, order of the experiment, seeds that depend on identity only."""

from __future__ import annotations

import numpy as np
import pytest
from hypothesis import given
from hypothesis import strategies as st

from subsymbolic.experiment.specs import RunSpec, experiment_specs, pending_specs

PLANNERS = ("original", "neighbourhood", "rbf")


def test_key_and_parse() -> None:
    spec = RunSpec(1, "original", 7)
    assert spec.key == "t1-original-r07"
    assert RunSpec(12, "rbf", 123).key == "t12-rbf-r123"
    assert RunSpec.from_key(spec.key) == spec
    with pytest.raises(ValueError, match="not a run key"):
        RunSpec.from_key("task1-original-7")


@given(
    task=st.integers(1, 10**6),
    run=st.integers(1, 10**6),
    planner=st.from_regex(r"[A-Za-z_][A-Za-z0-9_]{0,12}", fullmatch=True),
)
def test_key_round_trip(task: int, run: int, planner: str) -> None:
    spec = RunSpec(task, planner, run)
    assert RunSpec.from_key(spec.key) == spec


@pytest.mark.parametrize(
    ("args", "error"),
    [
        ((0, "rbf", 1), ValueError),
        ((1, "rbf", 0), ValueError),
        ((1.0, "rbf", 1), TypeError),
        ((True, "rbf", 1), TypeError),
        ((1, "a-b", 1), ValueError),
        ((1, "", 1), ValueError),
    ],
)
def test_invalid_specs(args: tuple, error: type) -> None:
    with pytest.raises(error):
        RunSpec(*args)


def test_numpy_ints_become_ints() -> None:
    spec = RunSpec(np.int64(2), "rbf", np.int32(3))  # type: ignore[arg-type]
    assert type(spec.task) is int and type(spec.run) is int
    assert spec == RunSpec(2, "rbf", 3) and hash(spec) == hash(RunSpec(2, "rbf", 3))


def test_planner_index() -> None:
    assert RunSpec(1, "rbf", 1).planner_index(PLANNERS) == 2
    with pytest.raises(ValueError, match="t1-rbf-r01"):
        RunSpec(1, "rbf", 1).planner_index(("original",))


def test_experiment_order_is_sequences_of_one_run_per_planner() -> None:
    specs = experiment_specs(5, 22, PLANNERS)
    assert len(specs) == len(set(specs)) == 5 * 22 * 3
    for i in range(0, len(specs), 3):
        sequence = specs[i : i + 3]
        assert [s.planner for s in sequence] == list(PLANNERS)
        assert len({(s.task, s.run) for s in sequence}) == 1
    # run-major: the first round covers every task once
    assert [(s.task, s.run) for s in specs[::3][:5]] == [(t, 1) for t in range(1, 6)]
    assert specs[-1] == RunSpec(5, "rbf", 22)


@pytest.mark.parametrize(
    ("n_tasks", "n_runs", "planners"),
    [(0, 1, PLANNERS), (1, 0, PLANNERS), (1, 1, ()), (1, 1, ("rbf", "rbf"))],
)
def test_experiment_specs_rejects_bad_grids(n_tasks: int, n_runs: int, planners: tuple) -> None:
    with pytest.raises(ValueError):
        experiment_specs(n_tasks, n_runs, planners)


def test_seed_sequence_is_identity_only() -> None:
    spec = RunSpec(3, "neighbourhood", 4)
    ss = spec.seed_sequence(99, PLANNERS)
    assert ss.entropy == 99 and ss.spawn_key == (3, 1, 4)
    expected = np.random.default_rng(np.random.SeedSequence(99, spawn_key=(3, 1, 4))).random(4)
    np.testing.assert_array_equal(spec.rng(99, PLANNERS).random(4), expected)


def test_every_run_gets_its_own_stream() -> None:
    specs = experiment_specs(3, 4, PLANNERS)
    draws = {s: s.rng(5, PLANNERS).integers(0, 2**63) for s in specs}
    assert len(set(draws.values())) == len(specs)
    assert draws[specs[0]] != specs[0].rng(6, PLANNERS).integers(0, 2**63)


def test_seed_rejects_bad_root() -> None:
    with pytest.raises(ValueError):
        RunSpec(1, "rbf", 1).seed_sequence(-1, PLANNERS)
    with pytest.raises(TypeError):
        RunSpec(1, "rbf", 1).seed_sequence(1.5, PLANNERS)  # type: ignore[arg-type]


def test_pending_specs_keeps_order() -> None:
    specs = experiment_specs(2, 2, PLANNERS)
    done = {specs[0], specs[4], specs[7]}
    pending = pending_specs(specs, done)
    assert pending == [s for i, s in enumerate(specs) if i not in (0, 4, 7)]
    assert pending_specs(specs, list(done)) == pending
