"""The counted planners: the transition model, value iteration against NumPy and by hand, plans."""

from __future__ import annotations

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st
from planning_helpers import TablePredictor, grid_som

from subsymbolic.config import CountedPlannerConfig, PlannerConfig
from subsymbolic.errors import InputError
from subsymbolic.planning import ActionLinks, OriginalPlanner, make_planner, scent
from subsymbolic.planning.counted import (
    CountedKnownPlanner,
    CountedPlanner,
    TransitionModel,
    UncountedPlanner,
    solve_values,
)


def triples_links(triples: list[tuple[int, int, int, int]], n_units: int, n_actions: int = 4):
    """Links from ``(unit, action, next unit, times)`` rows."""
    rows = [(u, a, v) for u, a, v, k in triples for _ in range(k)]
    if not rows:
        return ActionLinks.from_units([], [], [], n_units, n_actions)
    b, a, f = zip(*rows, strict=True)
    return ActionLinks.from_units(b, a, f, n_units, n_actions)


def numpy_values(
    links: ActionLinks, goal: int, prior: float, dead_end: float, *, use_counts: bool = True
) -> np.ndarray:
    """Value iteration written plainly: a dense ``P[u, a, v]`` and Jacobi sweeps to convergence."""
    n, n_a = links.n_units, links.n_actions
    w = np.zeros((n, n_a, n))
    for u, a, v, c in zip(links.source, links.action, links.target, links.count, strict=True):
        w[u, a, v] += c if use_counts else 1
    stay = np.zeros((n, n_a))
    if use_counts:
        for u, a, c in zip(links.self_unit, links.self_action, links.self_count, strict=True):
            stay[u, a] += c
    moved = w.sum(axis=2)
    total = moved + stay + prior
    avail = moved > 0
    P = np.where(avail[..., None], w / np.where(total > 0, total, 1)[..., None], 0.0)
    for u in range(n):
        P[u, :, u] += np.where(avail[u], (stay[u] + prior) / np.where(total[u] > 0, total[u], 1), 0)
    V = np.zeros(n)
    for _ in range(1_000_000):
        Q = 1.0 + P @ V
        Q[~avail] = np.inf
        new = np.minimum(dead_end, Q.min(axis=1))
        new[goal] = 0.0
        if np.max(np.abs(new - V)) < 1e-12:
            return new
        V = new
    raise AssertionError("plain value iteration did not converge")


# ------------------------------------------------------------------------- the hand-solved MDP

# Unit 0: action 0 went to unit 1 three times; action 1 went to the goal 2 once and to the dead
# end 3 once. Unit 1: action 0 reached the goal three times and stayed once.
HAND = [(0, 0, 1, 3), (1, 0, 2, 3), (1, 0, 1, 1), (0, 1, 2, 1), (0, 1, 3, 1)]


def test_hand_solved_mdp() -> None:
    links = triples_links(HAND, 4)
    model = TransitionModel(links, prior=1.0)
    # P(2 | 1, 0) = 3 / (4 + 1), P(1 | 1, 0) = (1 + 1) / 5
    assert model.probabilities(1, 0) == pytest.approx({1: 0.4, 2: 0.6})
    assert model.probabilities(0, 1) == pytest.approx({0: 1 / 3, 2: 1 / 3, 3: 1 / 3})
    values, reached, _ = solve_values(model, 2, dead_end_cost=100.0, tol=1e-12)
    # V(1) = 1 / 0.6; Q(0, 0) = 4/3 + V(1); Q(0, 1) = (1 + (0 + 100) / 3) / (2 / 3) = 51.5
    v1 = 5 / 3
    assert values.tolist() == pytest.approx([4 / 3 + v1, v1, 0.0, 100.0])
    assert reached.tolist() == [True, True, True, False]
    planner = CountedPlanner(grid_som(1, 4), links)
    assert planner.q_values(2, 0).tolist() == pytest.approx([4 / 3 + v1, 51.5, np.inf, np.inf])
    plan = planner.plan_units(0, 2, np.random.default_rng(0))
    assert plan is not None
    assert [(s.source, s.action, s.target, s.guessed) for s in plan.steps] == [
        (0, 0, 1, False),
        (1, 0, 2, False),
    ]
    # the paper's planner takes the one-action gamble instead
    plan = OriginalPlanner(grid_som(1, 4), links).plan_units(0, 2, np.random.default_rng(0))
    assert plan is not None and plan.actions == (1,)


def test_prior_zero_is_the_deterministic_shortest_path_on_single_outcomes() -> None:
    links = triples_links([(0, 0, 1, 1), (1, 2, 2, 1), (2, 3, 3, 1), (0, 1, 3, 1)], 4)
    values, _, _ = solve_values(TransitionModel(links, prior=0.0), 3)
    assert values.tolist() == pytest.approx([1.0, 2.0, 1.0, 0.0])


def test_a_dead_end_risk_is_charged_not_forbidden() -> None:
    # the only way to the goal risks the dead end 2: a finite value, and a plan
    links = triples_links([(0, 0, 1, 1), (0, 0, 2, 1)], 3)
    values, _, _ = solve_values(TransitionModel(links, prior=0.0), 1, dead_end_cost=10.0)
    assert values.tolist() == pytest.approx([1 + 0.5 * 10.0, 0.0, 10.0])
    plan = CountedPlanner(grid_som(1, 3), links, prior=0.0, dead_end_cost=10.0).plan_units(
        0, 1, np.random.default_rng(0)
    )
    assert plan is not None and plan.actions == (0,)


# ------------------------------------------------------------------- against NumPy, generated


@st.composite
def sparse_mdps(draw: st.DrawFn) -> tuple[ActionLinks, int, float, float]:
    n = draw(st.integers(2, 9))
    n_a = draw(st.integers(1, 4))
    unit = st.integers(0, n - 1)
    rows = draw(
        st.lists(st.tuples(unit, st.integers(0, n_a - 1), unit, st.integers(1, 4)), max_size=30)
    )
    goal = draw(unit)
    prior = draw(st.sampled_from([0.0, 0.5, 1.0, 3.0]))
    dead_end = draw(st.sampled_from([4.0, 100.0]))
    return triples_links(rows, n, n_a), goal, prior, dead_end


@settings(max_examples=150, deadline=None)
@given(sparse_mdps(), st.booleans())
def test_values_match_plain_numpy_value_iteration(
    mdp: tuple[ActionLinks, int, float, float], use_counts: bool
) -> None:
    links, goal, prior, dead_end = mdp
    model = TransitionModel(links, prior, use_counts=use_counts)
    values, reached, _ = solve_values(model, goal, dead_end_cost=dead_end, tol=1e-13)
    expected = numpy_values(links, goal, prior, dead_end, use_counts=use_counts)
    np.testing.assert_allclose(values, expected, rtol=1e-7, atol=1e-7)
    assert np.all(values[~reached] == dead_end) and values[goal] == 0.0
    # and the planner acts greedily on them
    som = grid_som(1, links.n_units)
    planner = CountedPlanner(som, links, prior=prior, use_counts=use_counts, dead_end_cost=dead_end)
    for start in range(links.n_units):
        plan = planner.plan_units(start, goal, np.random.default_rng(start))
        if plan is None:
            assert not reached[start] or not np.isfinite(planner.q_values(goal, start)).any()
            continue
        q = planner.q_values(goal, start)
        assert q[plan.first_action] == pytest.approx(q.min())
        assert plan.steps[0].source == start
        for a, b in zip(plan.steps, plan.steps[1:], strict=False):
            assert a.target == b.source


@settings(max_examples=100, deadline=None)
@given(sparse_mdps(), st.booleans())
def test_the_paper_scent_is_the_optimistic_limit(
    mdp: tuple[ActionLinks, int, float, float], single: bool
) -> None:
    """Scent steps bound the expected actions below; with one outcome per pair and no prior they
    are the expected actions."""
    links, goal, prior, _ = mdp
    if single:  # keep one outcome per (unit, action) pair, drop the self-links
        first: dict[tuple[int, int], int] = {}
        for u, a, v in zip(links.source.tolist(), links.action.tolist(), links.target.tolist(),
                           strict=True):
            first.setdefault((u, a), v)
        rows = [(u, a, v, 1) for (u, a), v in first.items()]
        links, prior = triples_links(rows, links.n_units, links.n_actions), 0.0
    steps = scent(links.in_indptr, links.in_source, links.n_units, [goal]).astype(float)
    values, reached, _ = solve_values(
        TransitionModel(links, prior), goal, dead_end_cost=1000.0, tol=1e-12
    )
    assert np.array_equal(reached, steps >= 0)
    assert np.all(values[reached] >= steps[reached] - 1e-9)
    if single:
        np.testing.assert_allclose(values[reached], steps[reached], atol=1e-9)


# ------------------------------------------------------------------------- model and variants


def test_uncounted_ignores_counts_and_self_links() -> None:
    links = triples_links([(0, 0, 1, 9), (0, 0, 2, 1), (0, 0, 0, 5)], 3)
    counted = TransitionModel(links, prior=1.0)
    assert counted.probabilities(0, 0) == pytest.approx({0: 6 / 16, 1: 9 / 16, 2: 1 / 16})
    flat = TransitionModel(links, prior=1.0, use_counts=False)
    assert flat.probabilities(0, 0) == pytest.approx({0: 1 / 3, 1: 1 / 3, 2: 1 / 3})
    assert UncountedPlanner(grid_som(1, 3), links).use_counts is False


def test_unobserved_pairs_filled_from_the_predictor_or_left_out() -> None:
    som = grid_som(1, 4)
    # only 0 -0-> 1 was observed; the backward networks say action 2 leads into u from u - 1
    links = triples_links([(0, 0, 1, 2)], 4)
    table = np.tile(np.arange(4), (4, 1))
    table[2] = (np.arange(4) - 1) % 4
    predictor = TablePredictor(som, table)
    filled = CountedPlanner(som, links, predictor)
    plan = filled.plan_units(1, 3, np.random.default_rng(0))
    assert plan is not None and plan.actions == (2, 2)
    assert all(s.guessed for s in plan.steps)
    # the observed pair (0, 0) keeps its observation only (no guesses added to it)
    assert filled.model.probabilities(0, 0) == pytest.approx({0: 1 / 3, 1: 2 / 3})
    assert filled.model.guessed[0 * 4 + 2] and not filled.model.guessed[0 * 4 + 0]
    known = CountedKnownPlanner(som, links, predictor)
    assert known.unobserved == "omit" and known.plan_units(1, 3, np.random.default_rng(0)) is None
    assert CountedPlanner(som, links, predictor, unobserved="omit").plan_units(
        1, 3, np.random.default_rng(0)
    ) is None
    # without a predictor nothing is filled
    assert CountedPlanner(som, links).plan_units(1, 3, np.random.default_rng(0)) is None


def test_ties_between_actions_are_broken_by_the_generator() -> None:
    links = triples_links([(0, 0, 1, 1), (0, 1, 1, 1)], 2)
    planner = CountedPlanner(grid_som(1, 2), links)
    firsts = {planner.plan_units(0, 1, np.random.default_rng(s)).first_action for s in range(40)}
    assert firsts == {0, 1}
    again = [planner.plan_units(0, 1, np.random.default_rng(7)).first_action for _ in range(3)]
    assert len(set(again)) == 1


def test_start_is_goal_plans_the_way_back() -> None:
    links = triples_links([(0, 0, 1, 1), (1, 1, 0, 1)], 2)
    plan = CountedPlanner(grid_som(1, 2), links).plan_units(0, 0, np.random.default_rng(0))
    assert plan is not None and plan.actions == (0, 1) and plan.steps[-1].target == 0


def test_make_planner_reads_the_counted_options() -> None:
    links = triples_links(HAND, 4)
    cfg = PlannerConfig(
        counted=CountedPlannerConfig(prior=0.0, dead_end_cost=7.0, unobserved="omit")
    )
    planner = make_planner("counted", grid_som(1, 4), links, config=cfg)
    assert isinstance(planner, CountedPlanner) and planner.name == "counted"
    assert planner.dead_end_cost == 7.0 and planner.unobserved == "omit"
    values, _ = planner.values(2)
    assert values[1] == pytest.approx(4 / 3)  # prior 0: P(2 | 1, 0) = 3 / 4
    assert make_planner("counted_known", grid_som(1, 4), links).name == "counted_known"
    assert make_planner("uncounted", grid_som(1, 4), links).name == "uncounted"


def test_bad_arguments_are_refused() -> None:
    links = triples_links(HAND, 4)
    with pytest.raises(InputError, match="prior"):
        TransitionModel(links, prior=-1.0)
    with pytest.raises(InputError, match="unobserved"):
        CountedPlanner(grid_som(1, 4), links, unobserved="guess")  # type: ignore[arg-type]
    with pytest.raises(InputError, match="dead_end_cost"):
        CountedPlanner(grid_som(1, 4), links, dead_end_cost=0.0)
    with pytest.raises(InputError, match="goal unit 9"):
        solve_values(TransitionModel(links), 9)


def test_the_agent_loop_runs_it_on_a_trained_model(tiny_model_dir) -> None:
    from subsymbolic.agent import run_episode
    from subsymbolic.model import Model
    from subsymbolic.world import World

    model = Model.load(tiny_model_dir)
    world = World("lab", model.config.robot)
    for name in ("counted", "counted_known", "uncounted"):
        planner = model.planner(name)
        rec = run_episode(
            world, model.som, planner, (3.0, 1.0, 0.0), (3.4, 1.5, 1.0),
            np.random.default_rng(1), time_limit_s=30.0,
        )
        assert rec.planner == name and rec.reason in ("goal", "no-plan", "timeout")
        assert rec.actions == len(rec.actions_taken) and rec.plans >= min(rec.actions, 1)


def test_adding_planners_keeps_the_paper_planners_runs(tiny_model_dir) -> None:
    """A run's seed holds its planner's position: appended planners leave earlier runs alone."""
    from subsymbolic.experiment.runner import RunContext, run_one
    from subsymbolic.experiment.specs import RunSpec
    from subsymbolic.experiment.tasks import Task
    from subsymbolic.model import Model

    model = Model.load(tiny_model_dir)
    tasks = (Task(1, (3.0, 1.0, 0.0), (3.4, 1.5, 1.0)),)
    paper = model.config.model_copy(
        update={"experiment": model.config.experiment.model_copy(update={"time_limit_s": 30.0})}
    )
    extended = paper.model_copy(
        update={
            "experiment": paper.experiment.model_copy(
                update={"planners": (*paper.experiment.planners, "counted", "uncounted")}
            )
        }
    )
    a, b = RunContext(paper, model, tasks), RunContext(extended, model, tasks)
    for name in paper.experiment.planners:
        for run in (1, 2):
            ra, rb = run_one(a, RunSpec(1, name, run)), run_one(b, RunSpec(1, name, run))
            ra.pop("wall_s"), rb.pop("wall_s")
            assert ra == rb
    counted = run_one(b, RunSpec(1, "counted", 1))
    assert counted["planner"] == "counted" and counted["actions"] == len(counted["actions_taken"])


# ------------------------------------------------------------------------------ as estimators


@pytest.mark.parametrize("cls", [CountedPlanner, CountedKnownPlanner, UncountedPlanner])
def test_the_counted_section_is_the_constructors_parameters(cls: type[CountedPlanner]) -> None:
    import inspect

    options = CountedPlannerConfig().model_dump()
    params = inspect.signature(cls).parameters
    assert {name: params[name].default for name in options} == options  # one owner: the config
    planner = cls(grid_som(1, 4), triples_links(HAND, 4), **PlannerConfig().counted.model_dump())
    assert {k: v for k, v in planner.get_params().items() if k in options} == options | (
        {"unobserved": "omit"} if cls is CountedKnownPlanner else {}
    )


@pytest.mark.parametrize("cls", [CountedPlanner, CountedKnownPlanner, UncountedPlanner])
def test_a_counted_planner_rebuilt_from_its_params_plans_the_same(
    cls: type[CountedPlanner],
) -> None:
    links = triples_links(HAND, 4)
    planner = cls(
        grid_som(1, 4), links, prior=0.5, dead_end_cost=9.0, tolerance=1e-9, cache_goals=2
    )
    params = planner.get_params()
    assert params["use_counts"] is (cls is not UncountedPlanner)
    twin = cls(**params)
    assert twin.get_params() == params
    for goal in range(4):
        np.testing.assert_array_equal(twin.values(goal)[0], planner.values(goal)[0])
        for start in range(4):
            got = twin.plan_units(start, goal, np.random.default_rng(start))
            assert got == planner.plan_units(start, goal, np.random.default_rng(start))


def test_set_params_on_a_counted_planner_solves_anew() -> None:
    links = triples_links(HAND, 4)
    planner = CountedPlanner(grid_som(1, 4), links)
    assert planner.values(2)[0][1] != pytest.approx(4 / 3)
    assert planner.set_params(prior=0.0, unobserved="omit") is planner
    assert planner.prior == 0.0
    assert planner.values(2)[0][1] == pytest.approx(4 / 3)  # prior 0: P(2 | 1, 0) = 3 / 4
    with pytest.raises(InputError, match="invalid parameter 'tol' for CountedPlanner"):
        planner.set_params(tol=1e-3)
    with pytest.raises(InputError, match="dead_end_cost"):
        planner.set_params(dead_end_cost=-1.0)
    assert planner.dead_end_cost == 100.0 and planner.unobserved == "omit"
