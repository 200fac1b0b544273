"""The RBF planner's controls: random guesses from the run's stream, and the oracle's true ones."""

from __future__ import annotations

import math

import numpy as np
import pytest
from planning_helpers import TablePredictor, grid_som
from scipy.stats import chisquare

from subsymbolic.errors import InputError
from subsymbolic.experience import Experience
from subsymbolic.perception.som import SelfOrganisingMap
from subsymbolic.planning import ActionLinks, RbfPlanner, make_planner
from subsymbolic.planning.controls import OracleGuessPlanner, RandomGuessPlanner
from subsymbolic.planning.guesses import OracleGuesses, RandomGuesses, undo_action
from subsymbolic.world.robot import World


def chain(n_units: int) -> ActionLinks:
    """0 -> 1 -> 2 observed (action 0); nothing else."""
    return ActionLinks.from_units([0, 1], [0, 0], [1, 2], n_units)


# ------------------------------------------------------------------------------ random guesses


def test_random_guesses_are_the_runs_first_draw_and_reproducible() -> None:
    som = grid_som(1, 10)
    planner = RandomGuessPlanner(som, chain(10))
    assert (planner.guess_sources_ == -1).all()  # nothing before the first run

    planner.plan_units(0, 7, np.random.default_rng(11))
    first = planner.guess_sources_.copy()
    expected = RandomGuesses(10).guesses(np.arange(10), 4, np.random.default_rng(11))
    units = np.arange(10)[:, None]
    assert np.array_equal(first, np.where(expected != units, expected, -1))

    planner.plan_units(0, 7, np.random.default_rng(11))  # the same seed: the same guesses
    assert np.array_equal(planner.guess_sources_, first)
    planner.plan_units(0, 7, np.random.default_rng(12))  # another seed: others
    assert not np.array_equal(planner.guess_sources_, first)


def test_random_guesses_stay_fixed_within_a_run() -> None:
    planner = RandomGuessPlanner(grid_som(1, 10), chain(10))
    run = np.random.default_rng(5)
    planner.plan_units(0, 7, run)
    table = planner.guess_sources_.copy()
    for _ in range(5):  # replans of one run (same Generator) keep its guesses
        planner.plan_units(3, 8, run)
        assert np.array_equal(planner.guess_sources_, table)


def test_random_guess_runs_are_independent_of_what_ran_before() -> None:
    a = RandomGuessPlanner(grid_som(1, 10), chain(10))
    b = RandomGuessPlanner(grid_som(1, 10), chain(10))
    a.plan_units(0, 7, np.random.default_rng(1))
    plan_a = a.plan_units(0, 9, np.random.default_rng(2))
    plan_b = b.plan_units(0, 9, np.random.default_rng(2))
    assert plan_a == plan_b
    assert np.array_equal(a.guess_sources_, b.guess_sources_)


def test_random_guesses_are_uniform_over_the_units() -> None:
    n_units, draws = 12, []
    source = RandomGuesses(n_units)
    for seed in range(300):
        draws.append(source.guesses(np.arange(n_units), 4, np.random.default_rng(seed)))
    counts = np.bincount(np.concatenate(draws).ravel(), minlength=n_units)
    assert counts.sum() == 300 * n_units * 4
    assert chisquare(counts).pvalue > 1e-3
    # and every (unit, action) cell sees every source
    cell = np.array([d[3, 2] for d in draws])
    assert chisquare(np.bincount(cell, minlength=n_units)).pvalue > 1e-3


def test_random_planner_uses_its_guesses_where_the_known_links_stall() -> None:
    planner = RandomGuessPlanner(grid_som(1, 10), chain(10))
    for seed in range(40):
        plan = planner.plan_units(0, 9, np.random.default_rng(seed))
        table = planner.guess_sources_
        if plan is None:
            continue
        assert plan.used_guess
        for step in plan.steps:
            known = (step.source, step.action, step.target) in {(0, 0, 1), (1, 0, 2)}
            assert known or table[step.target, step.action] == step.source


def test_random_guesses_need_the_generator() -> None:
    with pytest.raises(InputError, match="Generator"):
        RandomGuesses(4).guesses(np.arange(4), 4, None)


# ------------------------------------------------------------------------------ oracle guesses


def oracle_setup() -> tuple[World, SelfOrganisingMap, Experience, list[np.ndarray]]:
    """A map whose unit ``i`` is the noise-free perception at pose ``poses[i]`` in the lab.

    Pose 1 is pose 0 moved 0.5 m forward; pose 2 is pose 1 turned 40 deg to the right; pose 3 is
    elsewhere; the exploration holds one forward step from pose 0 to pose 1, and one right turn
    from pose 1 to pose 2.
    """
    world = World("lab")
    poses = [
        np.array([3.0, 1.0, 0.0]),
        np.array([3.5, 1.0, 0.0]),
        np.array([3.5, 1.0, -math.radians(40.0)]),
        np.array([2.0, 2.5, math.pi / 2]),
    ]
    perceptions = []
    for pose in poses:
        world.set_pose(pose)
        perceptions.append(world.true_perception())
    som = grid_som(1, 4, np.stack(perceptions))
    exp = Experience(
        before=np.stack([perceptions[0], perceptions[1]]),
        action=np.array([0, 3]),
        after=np.stack([perceptions[1], perceptions[2]]),
        pose_before=np.stack([poses[0], poses[1]]),
        pose_after=np.stack([poses[1], poses[2]]),
        reset=np.array([False, False]),
        duration_s=np.array([3.5, 2.3]),
        metadata={"source": "simulation"},
    )
    return world, som, exp, poses


def test_undo_action_stands_where_the_action_started() -> None:
    pose = np.array([1.0, 2.0, math.pi / 2])
    assert np.allclose(undo_action(pose, 0, 0.5, 0.5, 40.0), [1.0, 1.5, math.pi / 2])
    assert np.allclose(undo_action(pose, 1, 0.5, 0.5, 40.0), [1.0, 2.5, math.pi / 2])
    assert np.allclose(undo_action(pose, 2, 0.5, 0.5, 40.0)[2], math.radians(50.0))
    assert np.allclose(undo_action(pose, 3, 0.5, 0.5, 40.0)[2], math.radians(130.0))


def test_oracle_guess_is_the_true_outcomes_unit() -> None:
    world, som, exp, poses = oracle_setup()
    before = world.pose
    oracle = OracleGuesses(som, world, exp, 4)
    assert np.array_equal(world.pose, before)  # the world's pose is given back
    table = oracle.table_
    assert table[1, 0] == 0  # forward into unit 1 came from 0.5 m behind it: unit 0
    assert table[0, 1] == 1  # backward into unit 0 came from 0.5 m ahead of it: unit 1
    assert table[2, 3] == 1  # a right turn into unit 2 came from facing 40 deg left: unit 1
    assert table[1, 2] == 2  # a left turn into unit 1 came from facing 40 deg right: unit 2
    assert (table[3] == -1).all()  # no exploration pose maps to unit 3: no guess
    assert oracle.poses_per_unit_.tolist() == [1, 1, 1, 0]
    # every guess is the unit of the noise-free perception at the undone pose
    motion = world.robot.motion
    for unit in range(3):
        for action in range(4):
            undone = undo_action(poses[unit], action, motion.forward_m, motion.backward_m,
                                 motion.turn_deg)
            if table[unit, action] >= 0:
                world.set_pose(undone)
                assert table[unit, action] == int(som.bmu(world.true_perception()))


def test_oracle_leaves_out_undone_poses_the_robot_does_not_fit() -> None:
    world = World("lab")
    pose = np.array([3.0, 0.5, math.pi / 2])  # facing north; 0.5 m back is y = 0: the wall
    assert world.is_free(3.0, 0.5) and not world.is_free(3.0, 0.0)
    world.set_pose(pose)
    p = world.true_perception()
    som = grid_som(1, 2, np.stack([p, p + 1.0]))
    exp = Experience(
        before=p[None, :], action=np.array([0]), after=p[None, :], pose_before=pose[None, :],
        pose_after=pose[None, :], reset=np.array([False]), duration_s=np.array([3.5]),
    )
    assert OracleGuesses(som, world, exp, 4).table_[0, 0] == -1


def test_oracle_planner_plans_over_the_true_guesses() -> None:
    world, som, exp, _ = oracle_setup()
    links = ActionLinks.from_units([2], [0], [3], 4)  # unit 1 is unreached by known links
    planner = OracleGuessPlanner(som, links, world, exp)
    plan = planner.plan_units(0, 1, np.random.default_rng(0))
    assert plan is not None
    assert [(s.source, s.action, s.target, s.guessed) for s in plan.steps] == [(0, 0, 1, True)]
    assert planner.guess_sources_[1, 0] == 0


def test_oracle_needs_a_simulated_exploration_and_the_world() -> None:
    world, som, exp, _ = oracle_setup()
    csv = Experience(**{**exp.arrays(), "metadata": {"source": "csv"}})
    with pytest.raises(InputError, match="simulator"):
        OracleGuesses(som, world, csv, 4)
    with pytest.raises(InputError, match="world"):
        make_planner("rbf_oracle", som, chain(4))
    built = make_planner("rbf_oracle", som, chain(4), world=world, experience=exp)
    assert isinstance(built, OracleGuessPlanner) and built.name == "rbf_oracle"
    assert make_planner("rbf_random", som, chain(4)).name == "rbf_random"


def test_controls_share_the_rbf_planners_search() -> None:
    """With the predictor's guesses as the oracle's table, rbf and the oracle plan alike."""
    world, som, exp, _ = oracle_setup()
    links = ActionLinks.from_units([2], [0], [3], 4)
    oracle = OracleGuessPlanner(som, links, world, exp)
    table = np.tile(np.arange(4), (4, 1))
    known = oracle.oracle_.table_ >= 0
    table.T[known] = oracle.oracle_.table_[known]
    rbf = RbfPlanner(som, links, TablePredictor(som, table))
    assert np.array_equal(rbf.guess_sources_, oracle.guess_sources_)
    for start in range(4):
        for goal in range(4):
            assert rbf.plan_units(start, goal, np.random.default_rng(3)) == oracle.plan_units(
                start, goal, np.random.default_rng(3)
            )
