"""The three planners: gaps in the experience, neighbourhood radii and ties, guessed links."""

from __future__ import annotations

import inspect
from collections import deque

import networkx as nx
import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st
from planning_helpers import TablePredictor, grid_som, real_links, recording_som

from subsymbolic.config import NeighbourhoodPlannerConfig, PlannerConfig, RbfPlannerConfig
from subsymbolic.errors import InputError
from subsymbolic.perception.som import SelfOrganisingMap
from subsymbolic.planning import (
    ActionLinks,
    NeighbourhoodPlanner,
    OriginalPlanner,
    Plan,
    Planner,
    PlanStep,
    RbfPlanner,
    make_planner,
)


def ring_links(n_units: int, links: list[tuple[int, int, int]]) -> ActionLinks:
    if not links:
        return ActionLinks.from_units([], [], [], n_units)
    s, a, t = zip(*links, strict=True)
    return ActionLinks.from_units(s, a, t, n_units)


def rng(seed: int = 0) -> np.random.Generator:
    return np.random.default_rng(seed)


# ------------------------------------------------------------------------------ a goal with a gap


def gap_world() -> tuple[SelfOrganisingMap, ActionLinks]:
    """A 1x8 ring: 0 -> 1 -> 2 -> 3 observed; the goal unit 4 has no incoming links."""
    som = grid_som(1, 8)
    return som, ring_links(8, [(0, 0, 1), (1, 0, 2), (2, 0, 3), (4, 0, 5)])


def test_unexplored_goal_original_fails_the_others_plan() -> None:
    som, links = gap_world()
    assert 4 in links.units_without_incoming()
    assert OriginalPlanner(som, links).plan_units(0, 4, rng()) is None

    plan = NeighbourhoodPlanner(som, links).plan_units(0, 4, rng())
    assert plan is not None and plan.radius == 1
    # the start's neighbourhood {7, 0, 1} reaches the goal's {3, 4, 5}: 1 -> 2 -> 3 is shortest
    assert plan.steps == (PlanStep(1, 0, 2, True), PlanStep(2, 0, 3, False))
    assert plan.first_is_guess and plan.n_guessed == 1 and plan.first_action == 0

    table = np.tile(np.arange(8), (4, 1))  # identity: no guess by default
    table[3, 4] = 3  # "turning right at unit 3 leads to unit 4"
    predictor = TablePredictor(som, table)
    rbf = RbfPlanner(som, links, predictor)
    plan = rbf.plan_units(0, 4, rng())
    assert plan is not None and plan.radius == 0
    assert plan.steps == (
        PlanStep(0, 0, 1, False),
        PlanStep(1, 0, 2, False),
        PlanStep(2, 0, 3, False),
        PlanStep(3, 3, 4, True),
    )
    assert not plan.first_is_guess and plan.n_guessed == 1
    assert plan.start_unit == 0 and plan.goal_unit == 4


@pytest.mark.parametrize("guess_units", ["no-incoming", "scented"])
def test_rbf_guesses_once_at_construction_and_skips_self_links(guess_units: str) -> None:
    som, links = gap_world()
    no_incoming = links.units_without_incoming()
    table = np.tile(np.arange(8), (4, 1))
    table[1, 4] = 6  # backward at 6 leads to 4
    table[2, 0] = 5  # left at 5 leads to 0
    table[3, 2] = 7  # turning right at 7 leads to 2 (unit 2 has an incoming link)
    predictor = TablePredictor(som, table)
    rbf = RbfPlanner(som, links, predictor, guess_units=guess_units)
    n_guessing = no_incoming.size if guess_units == "no-incoming" else links.n_units
    assert predictor.calls == [n_guessing] * 4  # one batched call per action
    guessed = rbf.links_.guessed
    rows = set(
        zip(
            rbf.links_.source[guessed].tolist(),
            rbf.links_.action[guessed].tolist(),
            rbf.links_.target[guessed].tolist(),
            strict=True,
        )
    )
    expected = {(6, 1, 4), (5, 2, 0)}  # identity predictions would be self-links: skipped
    if guess_units == "scented":
        expected.add((7, 3, 2))
    assert rows == expected
    assert rbf.links_.n_links == links.n_links + len(expected)
    assert int((rbf.guess_sources_ >= 0).sum()) == len(expected)
    assert rbf.links is links and links.n_guessed == 0
    for seed in range(3):
        rbf.plan_units(6, 3, rng(seed))
    assert len(predictor.calls) == 4  # replanning never calls the networks


def test_rbf_first_action_can_be_a_guess() -> None:
    som = grid_som(1, 5)
    links = ring_links(5, [(1, 0, 2)])
    table = np.tile(np.arange(5), (4, 1))
    table[2, 1] = 0  # left at 0 leads to 1 (unit 1 has no incoming links)
    plan = RbfPlanner(som, links, TablePredictor(som, table)).plan_units(0, 2, rng())
    assert plan is not None
    assert plan.steps == (PlanStep(0, 2, 1, True), PlanStep(1, 0, 2, False))
    assert plan.first_is_guess and plan.first_action == 2


# ------------------------------------------------------------------------------ neighbourhood


def test_neighbourhood_radius_grows_until_a_path_is_found() -> None:
    som = recording_som(1, 12)
    links = ring_links(12, [(2, 1, 4)])
    plan = NeighbourhoodPlanner(som, links).plan_units(0, 6, rng())
    assert plan is not None and plan.radius == 2
    assert plan.steps == (PlanStep(2, 1, 4, True),)
    assert sorted(set(som.radii)) == [1, 2]
    assert NeighbourhoodPlanner(som, links, max_radius=1).plan_units(0, 6, rng()) is None


def test_neighbourhood_stops_when_the_map_is_covered() -> None:
    som = recording_som(3, 9)  # max(rows, cols) // 2 == 4 covers the map
    links = ring_links(27, [])
    planner = NeighbourhoodPlanner(som, links)
    assert planner.radius_limit == 4
    assert planner.plan_units(0, 13, rng()) is None
    assert sorted(set(som.radii)) == [1, 2, 3, 4]
    assert NeighbourhoodPlanner(som, links, max_radius=2).radius_limit == 2
    assert NeighbourhoodPlanner(grid_som(1, 1), ring_links(1, [])).plan_units(0, 0, rng()) == Plan(
        (), 0, 0, 0
    )


def test_neighbourhood_prefers_exact_paths() -> None:
    som = grid_som(1, 12)
    links = ring_links(12, [(0, 0, 1), (1, 0, 2), (2, 0, 3), (0, 3, 11)])
    plan = NeighbourhoodPlanner(som, links).plan_units(0, 3, rng())
    assert plan is not None and plan.radius == 0 and plan.length == 3 and plan.n_guessed == 0


def test_neighbourhood_takes_the_shortest_path_first() -> None:
    # start 0, goal 10 on a 1x20 ring; radius 1 fails, radius 2 has 0 -> 5 -> 8 and 2 -> 8
    som = grid_som(1, 20)
    links = ring_links(20, [(0, 0, 5), (5, 0, 8), (2, 1, 8)])
    for seed in range(10):
        plan = NeighbourhoodPlanner(som, links).plan_units(0, 10, rng(seed))
        assert plan is not None and plan.radius == 2
        assert plan.steps == (PlanStep(2, 1, 8, True),)


def test_neighbourhood_ties_go_to_the_nearest_start_then_the_generator() -> None:
    som = grid_som(1, 20)
    nearest = ring_links(20, [(1, 2, 8), (2, 3, 12)])  # equally short; 1 is nearer to 0
    for seed in range(10):
        plan = NeighbourhoodPlanner(som, nearest).plan_units(0, 10, rng(seed))
        assert plan is not None and plan.steps == (PlanStep(1, 2, 8, True),)

    tied = ring_links(20, [(1, 2, 8), (19, 3, 12)])  # equally short, equally near
    planner = NeighbourhoodPlanner(som, tied)
    plans = [planner.plan_units(0, 10, rng(seed)) for seed in range(20)]
    assert {p.steps[0].source for p in plans if p is not None} == {1, 19}
    assert [planner.plan_units(0, 10, rng(seed)) for seed in range(20)] == plans


def test_neighbourhood_paths_have_at_least_one_link_where_neighbourhoods_overlap() -> None:
    som = grid_som(1, 10)
    links = ring_links(10, [(1, 2, 3)])  # unit 1 is in both radius-1 neighbourhoods of 0 and 2
    plan = NeighbourhoodPlanner(som, links).plan_units(0, 2, rng())
    assert plan is not None and plan.radius == 1
    assert plan.steps == (PlanStep(1, 2, 3, True),)


def test_neighbourhood_first_step_from_the_start_is_no_guess() -> None:
    som = grid_som(1, 10)
    links = ring_links(10, [(0, 1, 3)])  # from the start itself into the goal's neighbourhood
    plan = NeighbourhoodPlanner(som, links).plan_units(0, 4, rng())
    assert plan is not None and plan.radius == 1
    assert plan.steps == (PlanStep(0, 1, 3, False),) and not plan.first_is_guess


# ------------------------------------------------------------------------------ oracles


@st.composite
def worlds(draw: st.DrawFn) -> tuple[SelfOrganisingMap, ActionLinks, int, int]:
    rows = draw(st.integers(1, 4))
    cols = draw(st.integers(1, 5))
    n_units = rows * cols
    unit = st.integers(0, n_units - 1)
    n = draw(st.integers(0, 2 * n_units))
    triples = draw(st.lists(st.tuples(unit, st.integers(0, 3), unit), min_size=n, max_size=n))
    return grid_som(rows, cols), ring_links(n_units, triples), draw(unit), draw(unit)


def nx_graph(links: ActionLinks) -> nx.DiGraph:
    g = nx.DiGraph()
    g.add_nodes_from(range(links.n_units))
    g.add_edges_from(zip(links.source.tolist(), links.target.tolist(), strict=True))
    return g


@settings(max_examples=150, deadline=None)
@given(worlds(), st.integers(0, 2**16))
def test_neighbourhood_matches_a_brute_force_oracle(
    world: tuple[SelfOrganisingMap, ActionLinks, int, int], seed: int
) -> None:
    som, links, start, goal = world
    plan = NeighbourhoodPlanner(som, links).plan_units(start, goal, rng(seed))
    g = nx_graph(links)
    lengths = dict(nx.all_pairs_shortest_path_length(g))

    def at_least_one_link(s: int, t: int) -> int | None:
        if s != t:
            return lengths[s].get(t)
        around = [lengths[x][t] + 1 for x in g.successors(s) if t in lengths[x]]
        return min(around) if around else None

    if start == goal:
        assert plan == Plan((), start, goal, 0)
        return
    if goal in lengths[start]:
        assert plan is not None and plan.radius == 0 and plan.length == lengths[start][goal]
        assert plan.n_guessed == 0
        return
    expected = None
    for radius in range(1, max(som.rows, som.cols) // 2 + 1):
        pairs = [
            (d, int(som.grid_distance(start, s)), s)
            for s in som.neighbourhood(start, radius).tolist()
            for t in som.neighbourhood(goal, radius).tolist()
            if (d := at_least_one_link(s, t)) is not None
        ]
        if pairs:
            best = min(pairs)[:2]
            expected = (radius, best[0], {s for d, near, s in pairs if (d, near) == best})
            break
    if expected is None:
        assert plan is None
        return
    radius, length, first_units = expected
    assert plan is not None and (plan.radius, plan.length) == (radius, length)
    assert plan.steps[0].source in first_units
    assert plan.steps[0].guessed == (plan.steps[0].source != start)
    assert int(som.grid_distance(goal, plan.steps[-1].target)) <= radius
    real = real_links(links)
    assert all((s.source, s.action, s.target) in real for s in plan.steps)
    assert all(plan.steps[i].target == plan.steps[i + 1].source for i in range(plan.length - 1))


def lazy_rbf_distance(links: ActionLinks, table: np.ndarray, start: int, goal: int) -> int | None:
    """The paper's procedure: guess predecessors only when the scent reaches a gap."""
    real_in: dict[int, list[int]] = {u: [] for u in range(links.n_units)}
    for s, t in zip(links.source.tolist(), links.target.tolist(), strict=True):
        real_in[t].append(s)
    dist = {goal: 0}
    queue = deque([goal])
    while queue:
        u = queue.popleft()
        preds = real_in[u] or [int(table[a][u]) for a in range(table.shape[0])]
        for s in preds:
            if s != u and s not in dist:
                dist[s] = dist[u] + 1
                queue.append(s)
    return dist.get(start)


@settings(max_examples=150, deadline=None)
@given(worlds(), st.data())
def test_rbf_matches_guessing_on_demand(
    world: tuple[SelfOrganisingMap, ActionLinks, int, int], data: st.DataObject
) -> None:
    som, links, start, goal = world
    n = links.n_units
    table = np.array(
        data.draw(
            st.lists(
                st.lists(st.integers(0, n - 1), min_size=n, max_size=n), min_size=4, max_size=4
            ),
            label="table",
        )
    )
    predictor = TablePredictor(som, table)
    plan = RbfPlanner(
        som, links, predictor, only_without_known_path=False, guess_units="no-incoming"
    ).plan_units(start, goal, rng())
    expected = lazy_rbf_distance(links, table, start, goal)
    if expected is None:
        assert plan is None
        return
    assert plan is not None and plan.length == expected
    gaps = set(links.units_without_incoming().tolist())
    real = real_links(links)
    for step in plan.steps:
        if step.guessed:
            assert step.target in gaps and table[step.action][step.target] == step.source
        else:
            assert (step.source, step.action, step.target) in real
    assert plan.first_is_guess == (plan.length > 0 and plan.steps[0].guessed)


def staged_rbf_distance(
    links: ActionLinks, table: np.ndarray, start: int, goal: int
) -> tuple[int, int] | None:
    """The default reading, stage by stage: ``(distance, stages)`` or ``None``.

    Each stage is a Dijkstra search over the known links from the seeds of that stage; at a
    stall every unit scented so far and not yet guessing gets the links ``table[a][u] -> u``.
    """
    import heapq

    real_in: dict[int, list[int]] = {u: [] for u in range(links.n_units)}
    for s, t in zip(links.source.tolist(), links.target.tolist(), strict=True):
        real_in[t].append(s)
    dist: dict[int, int] = {}
    guessing: set[int] = set()
    heap = [(0, goal)]
    stages = 0
    while True:
        while heap:
            d, u = heapq.heappop(heap)
            if u in dist:
                continue
            dist[u] = d
            for s in real_in[u]:
                if s not in dist:
                    heapq.heappush(heap, (d + 1, s))
        if start in dist:
            return dist[start], stages
        new = [u for u in dist if u not in guessing]
        guessing.update(new)
        for u in new:
            for a in range(table.shape[0]):
                s = int(table[a][u])
                if s != u and s not in dist:
                    heapq.heappush(heap, (dist[u] + 1, s))
        if not heap:
            return None
        stages += 1


def random_table(data: st.DataObject, n: int) -> np.ndarray:
    return np.array(
        data.draw(
            st.lists(
                st.lists(st.integers(0, n - 1), min_size=n, max_size=n), min_size=4, max_size=4
            ),
            label="table",
        )
    )


@settings(max_examples=150, deadline=None)
@given(worlds(), st.data())
def test_rbf_default_reading_matches_a_staged_oracle(
    world: tuple[SelfOrganisingMap, ActionLinks, int, int], data: st.DataObject
) -> None:
    som, links, start, goal = world
    table = random_table(data, links.n_units)
    seed = data.draw(st.integers(0, 2**16), label="seed")
    plan = RbfPlanner(som, links, TablePredictor(som, table)).plan_units(start, goal, rng(seed))
    known = nx.single_source_shortest_path_length(nx_graph(links), start)
    real = real_links(links)
    if goal in known:  # Fig. 3: the networks are employed only without a known path
        assert plan is not None and plan.length == known[goal] and plan.n_guessed == 0
        assert plan.guess_stages == 0 and plan.known_path
        return
    expected = staged_rbf_distance(links, table, start, goal)
    if expected is None:
        assert plan is None
        return
    assert plan is not None and (plan.length, plan.guess_stages) == expected
    assert plan.n_guessed >= 1 and plan.used_guess and not plan.known_path
    assert plan.steps[0].source == start and plan.steps[-1].target == goal
    for i, step in enumerate(plan.steps):
        if i + 1 < plan.length:
            assert step.target == plan.steps[i + 1].source
        if step.guessed:
            assert table[step.action][step.target] == step.source
            assert (step.source, step.action, step.target) not in real
        else:
            assert (step.source, step.action, step.target) in real


@settings(max_examples=100, deadline=None)
@given(worlds(), st.data())
def test_rbf_no_incoming_reading_uses_known_path_when_there_is_one(
    world: tuple[SelfOrganisingMap, ActionLinks, int, int], data: st.DataObject
) -> None:
    som, links, start, goal = world
    table = random_table(data, links.n_units)
    plan = RbfPlanner(
        som, links, TablePredictor(som, table), guess_units="no-incoming"
    ).plan_units(start, goal, rng())
    known = nx.single_source_shortest_path_length(nx_graph(links), start)
    if goal in known:  # Fig. 3: the networks are employed only without a known path
        assert plan is not None and plan.length == known[goal] and plan.n_guessed == 0
    else:
        expected = lazy_rbf_distance(links, table, start, goal)
        if expected is None:
            assert plan is None
        else:
            assert plan is not None and plan.length == expected and plan.n_guessed >= 1


def staged_world() -> tuple[SelfOrganisingMap, ActionLinks, np.ndarray]:
    """A 1x10 ring: the goal 9 is reached from 7 -> 8 -> 9, the start 0 leads to 0 -> 1 -> 2 -> 3.

    Known links also 5 -> 3. The guessed links: 3 -> 8 (into a unit *with* an incoming link),
    6 -> 5 and 4 -> 0 (into units no link points to, which the scent from 9 never reaches).
    """
    som = grid_som(1, 10)
    links = ring_links(10, [(7, 0, 8), (8, 0, 9), (0, 0, 1), (1, 0, 2), (2, 0, 3), (5, 1, 3)])
    table = np.tile(np.arange(10), (4, 1))
    table[2, 8] = 3
    table[1, 5] = 6
    table[3, 0] = 4
    return som, links, table


def test_only_the_default_reading_plans_into_a_unit_with_incoming_links() -> None:
    som, links, table = staged_world()
    predictor = TablePredictor(som, table)
    literal = RbfPlanner(som, links, predictor, guess_units="no-incoming")
    assert literal.plan_units(0, 9, rng()) is None  # 3 -> 8 is never guessed: 8 has a link in
    plan = RbfPlanner(som, links, predictor).plan_units(0, 9, rng())
    assert plan is not None and plan.guess_stages == 1
    # the scent {9, 8, 7} stalls; 8's guess 3 -> 8 carries it on over the known 2 -> 3 etc.
    assert plan.steps == (
        PlanStep(0, 0, 1, False),
        PlanStep(1, 0, 2, False),
        PlanStep(2, 0, 3, False),
        PlanStep(3, 2, 8, True),
        PlanStep(8, 0, 9, False),
    )


def test_both_readings_agree_on_a_goal_without_incoming_links() -> None:
    som, links = gap_world()
    table = np.tile(np.arange(8), (4, 1))
    table[3, 4] = 3
    plans = [
        RbfPlanner(som, links, TablePredictor(som, table), guess_units=g).plan_units(0, 4, rng())
        for g in ("no-incoming", "scented")
    ]
    assert plans[0] is not None and plans[1] is not None
    assert plans[0].steps == plans[1].steps and plans[0].n_guessed == 1
    assert [p.guess_stages for p in plans] == [1, 1]


def test_known_links_are_preferred_until_the_scent_stalls() -> None:
    som = grid_som(1, 10)
    # known: 0 -> 1 -> 2 -> 3 -> 4 (the goal). guessed: 0 -> 4 would be one step
    links = ring_links(10, [(0, 0, 1), (1, 0, 2), (2, 0, 3), (3, 0, 4), (6, 0, 7)])
    table = np.tile(np.arange(10), (4, 1))
    table[1, 4] = 0
    rbf = RbfPlanner(som, links, TablePredictor(som, table))
    plan = rbf.plan_units(0, 4, rng())
    assert plan is not None and plan.length == 4 and plan.n_guessed == 0 and plan.known_path
    # without a known path: stage 0 scents 4, 3, 2, 1, 0 and stalls; all of them guess, so
    # 7 -> 0 and 9 -> 0 (left/right) carry the scent on, and 6 -> 7 is known
    table[2, 0] = 7
    table[3, 0] = 9
    table[1, 7] = 5  # a guess into 7, which is scented only in stage 1
    rbf = RbfPlanner(som, links, TablePredictor(som, table))
    plan = rbf.plan_units(6, 4, rng())
    assert plan is not None and plan.guess_stages == 1
    assert plan.steps[:2] == (PlanStep(6, 0, 7, False), PlanStep(7, 2, 0, True))
    assert plan.actions[2:] == (0, 0, 0, 0) and plan.n_guessed == 1
    # the known 0 -> 1 -> ... -> 4 is climbed, not the guessed 0 -> 4 (scent 4 steps, not 0)
    assert all(not step.guessed for step in plan.steps[2:])
    # 7 was scented in stage 1, so its guess 5 -> 7 enters only at the second stall
    plan = rbf.plan_units(5, 4, rng())
    assert plan is not None and plan.guess_stages == 2
    assert plan.steps[:2] == (PlanStep(5, 1, 7, True), PlanStep(7, 2, 0, True))


@settings(max_examples=100, deadline=None)
@given(worlds(), st.integers(0, 2**16))
def test_original_plans_are_shortest_real_paths(
    world: tuple[SelfOrganisingMap, ActionLinks, int, int], seed: int
) -> None:
    som, links, start, goal = world
    plan = OriginalPlanner(som, links).plan_units(start, goal, rng(seed))
    lengths = nx.single_source_shortest_path_length(nx_graph(links), start)
    if goal not in lengths:
        assert plan is None
        return
    assert plan is not None and plan.length == lengths[goal] and plan.n_guessed == 0
    if plan.length:
        assert plan.steps[0].source == start and plan.steps[-1].target == goal


# ------------------------------------------------------------------------------ interface


def test_plan_from_perceptions_and_input_errors() -> None:
    som, links = gap_world()
    planner = OriginalPlanner(som, links)
    plan = planner.plan(np.full(16, 0.1), np.full(16, 2.9), rng())
    assert plan is not None and (plan.start_unit, plan.goal_unit, plan.length) == (0, 3, 3)
    assert planner.plan(np.full(16, 2.0), np.full(16, 2.2), rng()) == Plan((), 2, 2, 0)
    with pytest.raises(InputError, match="1-D"):
        planner.plan(np.zeros((2, 16)), np.zeros((2, 16)), rng())
    with pytest.raises(InputError, match="goal unit 8"):
        planner.plan_units(0, 8, rng())
    with pytest.raises(InputError, match="links are over 8 units"):
        OriginalPlanner(grid_som(3, 3), links)
    with pytest.raises(InputError, match="max_radius"):
        NeighbourhoodPlanner(som, links, max_radius=0)
    with pytest.raises(InputError, match="predictor returned shape"):

        class Broken:
            def predict(self, action: int, perceptions: np.ndarray) -> np.ndarray:
                return perceptions[:, :3]

        RbfPlanner(som, links, Broken())


def test_empty_plan_properties() -> None:
    plan = Plan((), 3, 3)
    assert plan.length == 0 and plan.first_action is None and plan.actions == ()
    assert not plan.first_is_guess and plan.n_guessed == 0 and plan.radius == 0
    with pytest.raises(AttributeError):
        plan.radius = 2  # type: ignore[misc]


def test_make_planner() -> None:
    som, links = gap_world()
    predictor = TablePredictor(som, np.tile(np.arange(8), (4, 1)))
    assert isinstance(make_planner("original", som, links), OriginalPlanner)
    hood_cfg = PlannerConfig(neighbourhood=NeighbourhoodPlannerConfig(max_radius=2))
    hood = make_planner("neighbourhood", som, links, config=hood_cfg)
    assert isinstance(hood, NeighbourhoodPlanner) and hood.max_radius == 2
    rbf = make_planner("rbf", som, links, predictor)
    assert isinstance(rbf, RbfPlanner) and rbf.guess_units == "scented"
    literal_cfg = PlannerConfig(rbf=RbfPlannerConfig(guess_units="no-incoming"))
    literal = make_planner("rbf", som, links, predictor, config=literal_cfg)
    assert isinstance(literal, RbfPlanner) and literal.guess_units == "no-incoming"
    with pytest.raises(InputError, match="guess_units"):
        RbfPlanner(som, links, predictor, guess_units="everywhere")
    assert [make_planner(n, som, links, predictor).name for n in ("original", "rbf")] == [
        "original",
        "rbf",
    ]
    with pytest.raises(InputError, match="needs a perception predictor"):
        make_planner("rbf", som, links)
    with pytest.raises(InputError, match="unknown planner 'astar'"):
        make_planner("astar", som, links)


# ------------------------------------------------------------------------------ as estimators


@pytest.mark.parametrize(
    ("cls", "section"), [(NeighbourhoodPlanner, "neighbourhood"), (RbfPlanner, "rbf")]
)
def test_config_sections_are_the_constructors_parameters(cls: type, section: str) -> None:
    options = getattr(PlannerConfig(), section).model_dump()
    params = inspect.signature(cls).parameters
    # every option is a parameter of that name, whose default is the configuration's
    assert {name: params[name].default for name in options} == options


def _planners() -> tuple[
    OriginalPlanner, NeighbourhoodPlanner, NeighbourhoodPlanner, RbfPlanner, RbfPlanner
]:
    som, links = gap_world()
    table = np.tile(np.arange(8), (4, 1))
    table[3, 4] = 3
    predictor = TablePredictor(som, table)
    cfg = PlannerConfig()
    return (
        OriginalPlanner(som, links),
        NeighbourhoodPlanner(som, links, **cfg.neighbourhood.model_dump()),
        NeighbourhoodPlanner(som, links, max_radius=1),
        RbfPlanner(som, links, predictor, **cfg.rbf.model_dump()),
        RbfPlanner(som, links, predictor, only_without_known_path=False, guess_units="no-incoming"),
    )


@pytest.mark.parametrize("index", range(5))
def test_a_planner_rebuilt_from_its_params_plans_the_same(index: int) -> None:
    planners: tuple[Planner, ...] = _planners()
    planner = planners[index]
    params = planner.get_params()
    assert list(params)[:2] == ["som", "links"] and params["links"] is planner.links
    twin = type(planner)(**params)
    assert twin.get_params() == params
    for start, goal in [(0, 4), (0, 3), (6, 2), (5, 1)]:
        assert twin.plan_units(start, goal, rng(goal)) == planner.plan_units(start, goal, rng(goal))
    deep = planner.get_params(deep=True)
    assert deep["som__rows"] == 1 and deep["som__cols"] == 8 and deep["som"] is planner.som


def test_set_params_builds_the_planner_anew() -> None:
    _, _, _, rbf, literal = _planners()
    assert rbf.set_params(only_without_known_path=False, guess_units="no-incoming") is rbf
    assert rbf.get_params() == {**literal.get_params(), "predictor": rbf.predictor}
    np.testing.assert_array_equal(rbf.guess_sources_, literal.guess_sources_)  # guessed anew
    assert rbf.links_.n_links == literal.links_.n_links
    for goal in range(8):
        assert rbf.plan_units(0, goal, rng(goal)) == literal.plan_units(0, goal, rng(goal))
    hood = NeighbourhoodPlanner(*gap_world())
    assert hood.set_params(max_radius=1).radius_limit == 1


def test_set_params_refuses_bad_names_and_values_leaving_the_planner_as_it_was() -> None:
    _, hood, _, rbf, _ = _planners()
    before = (rbf.get_params(), rbf.guess_sources_)
    with pytest.raises(InputError, match="invalid parameter 'max_radius' for RbfPlanner"):
        rbf.set_params(max_radius=2)
    with pytest.raises(InputError, match="guess_units must be one of"):
        rbf.set_params(guess_units="everywhere")
    assert rbf.get_params() == before[0] and rbf.guess_sources_ is before[1]
    with pytest.raises(InputError, match="max_radius must be at least 1"):
        hood.set_params(max_radius=0)
    assert hood.max_radius is None and hood.radius_limit == 4
