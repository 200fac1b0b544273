"""Scent diffusion and climbing, against networkx shortest paths on random multigraphs."""

from __future__ import annotations

import networkx as nx
import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st
from planning_helpers import real_links

from subsymbolic.errors import InputError
from subsymbolic.planning import ActionLinks, Searcher, climb, scent


@st.composite
def graphs(draw: st.DrawFn) -> ActionLinks:
    """Random directed multigraphs (parallel links with different actions, self-loops too)."""
    n_units = draw(st.integers(1, 25))
    n = draw(st.integers(0, 3 * n_units))
    unit = st.integers(0, n_units - 1)
    before = draw(st.lists(unit, min_size=n, max_size=n))
    actions = draw(st.lists(st.integers(0, 3), min_size=n, max_size=n))
    after = draw(st.lists(unit, min_size=n, max_size=n))
    return ActionLinks.from_units(before, actions, after, n_units)


def digraph(links: ActionLinks) -> nx.MultiDiGraph:
    g = nx.MultiDiGraph()
    g.add_nodes_from(range(links.n_units))
    for s, a, t in zip(links.source, links.action, links.target, strict=True):
        g.add_edge(int(s), int(t), action=int(a))
    return g


def distances_to(g: nx.MultiDiGraph, goals: list[int]) -> dict[int, int]:
    """Shortest path length from every unit to the goal set (networkx, on the reversed graph)."""
    rev = g.reverse(copy=True)
    rev.add_node("goal")
    for goal in goals:
        rev.add_edge("goal", goal)
    lengths = nx.single_source_shortest_path_length(rev, "goal")
    return {int(u): d - 1 for u, d in lengths.items() if u != "goal"}


def is_real_path(links: ActionLinks, path: list[tuple[int, int, int]]) -> bool:
    real = real_links(links)
    chained = all(path[i][2] == path[i + 1][0] for i in range(len(path) - 1))
    return chained and all(step in real for step in path)


def climb_links(
    links: ActionLinks, steps: np.ndarray, start: int, seed: int, length: int | None = None
) -> list[tuple[int, int, int]] | None:
    return climb(
        steps, links.out_indptr, links.out_target, links.out_action, start,
        np.random.default_rng(seed), length=length,
    )


@settings(max_examples=200, deadline=None)
@given(graphs(), st.data())
def test_full_scent_is_the_shortest_path_length(links: ActionLinks, data: st.DataObject) -> None:
    goals = data.draw(
        st.lists(st.integers(0, links.n_units - 1), min_size=1, max_size=3), label="goals"
    )
    steps = scent(links.in_indptr, links.in_source, links.n_units, goals)
    dist = distances_to(digraph(links), goals)
    assert steps.dtype == np.int32 and steps.shape == (links.n_units,)
    for u in range(links.n_units):
        assert steps[u] == dist.get(u, -1)
    for start in range(links.n_units):
        path = climb_links(links, steps, start, seed=start)
        if start not in dist:
            assert path is None
            continue
        assert path is not None and len(path) == dist[start]
        assert is_real_path(links, path)
        if path:
            assert path[0][0] == start and path[-1][2] in goals
        else:
            assert start in goals


@settings(max_examples=200, deadline=None)
@given(graphs(), st.data())
def test_spread_stops_after_reaching_a_start(links: ActionLinks, data: st.DataObject) -> None:
    unit = st.integers(0, links.n_units - 1)
    goals = data.draw(st.lists(unit, min_size=1, max_size=3), label="goals")
    stops = data.draw(st.lists(unit, min_size=1, max_size=3), label="stops")
    g = digraph(links)
    dist = distances_to(g, goals)

    def path_length_from(s: int) -> int | None:  # shortest path of at least one link
        if s not in goals:
            return dist.get(s)
        after = [dist[t] + 1 for t in g.successors(s) if t in dist]
        return min(after) if after else None

    reachable = [d for s in stops if (d := path_length_from(s)) is not None]
    steps = scent(links.in_indptr, links.in_source, links.n_units, goals, stop_units=stops)
    limit = min(reachable) if reachable else max(dist.values())
    # exactly the units within the first successful iteration are scented, with exact lengths
    for u in range(links.n_units):
        expected = dist[u] if u in dist and dist[u] <= limit else -1
        assert steps[u] == expected
    searcher = Searcher.from_links(links)
    hit = searcher.spread(goals, stops)
    np.testing.assert_array_equal(searcher.steps, steps)
    assert hit == (min(reachable) if reachable else -1)
    if hit > 0:
        best = searcher.best_starts(stops, hit)
        assert sorted(best.tolist()) == sorted({s for s in stops if path_length_from(s) == hit})
        for s in best.tolist():
            path = searcher.climb(s, hit, np.random.default_rng(s))
            assert path is not None and len(path) == hit
            hops = [
                (int(links.source[j]), int(links.action[j]), int(links.target[j])) for j in path
            ]
            assert hops[0][0] == s and hops[-1][2] in goals and is_real_path(links, hops)
    searcher.clear()
    assert np.all(searcher.steps == -1)


@settings(max_examples=200, deadline=None)
@given(graphs(), st.data())
def test_searcher_path_matches_scent_and_climb(links: ActionLinks, data: st.DataObject) -> None:
    unit = st.integers(0, links.n_units - 1)
    start = data.draw(unit, label="start")
    goal = data.draw(unit, label="goal")
    seed = data.draw(st.integers(0, 2**32 - 1), label="seed")
    searcher = Searcher.from_links(links)
    ids = searcher.path(start, goal, np.random.default_rng(seed))
    n = links.n_units
    work = searcher._work  # the work buffers are left clean: steps, fwd = -1, good = 0
    assert np.all(work[: 2 * n] == -1) and np.all(work[2 * n : 3 * n] == 0)
    dist = distances_to(digraph(links), [goal])
    if start not in dist:
        assert ids is None
        return
    assert ids is not None and len(ids) == dist[start]
    steps = scent(links.in_indptr, links.in_source, links.n_units, [goal], stop_units=[start])
    expected = climb_links(links, steps, start, seed)
    got = [(int(links.source[j]), int(links.action[j]), int(links.target[j])) for j in ids]
    assert got == expected


def test_meeting_in_the_middle_gives_the_plain_plan_on_larger_graphs() -> None:
    """Searcher.path against scent + climb on bigger random graphs with many equal routes."""
    rng = np.random.default_rng(12)
    compared = 0
    for _ in range(30):
        n = int(rng.integers(50, 400))
        m = int(rng.integers(n, 5 * n))
        links = ActionLinks.from_units(
            rng.integers(0, n, m), rng.integers(0, 4, m), rng.integers(0, n, m), n
        )
        searcher = Searcher.from_links(links)
        for _ in range(40):
            start, goal = (int(u) for u in rng.integers(0, n, 2))
            seed = int(rng.integers(2**32))
            ids = searcher.path(start, goal, np.random.default_rng(seed))
            steps = scent(links.in_indptr, links.in_source, n, [goal], stop_units=[start])
            expected = climb_links(links, steps, start, seed)
            if expected is None:
                assert ids is None
                continue
            assert ids is not None
            got = [(int(links.source[j]), int(links.action[j]), int(links.target[j])) for j in ids]
            assert got == expected
            compared += len(got) > 2
    assert compared > 100  # most comparisons are of paths long enough to meet in the middle


def test_searcher_rejects_inconsistent_indexes() -> None:
    links = ActionLinks.from_units([0, 1], [0, 0], [1, 2], n_units=3)
    with pytest.raises(InputError, match="different numbers of links"):
        Searcher(3, links.in_indptr, links.in_source, [0, 1, 1, 1], [1])
    with pytest.raises(InputError, match="at least 1"):
        Searcher(0, [0], [], [0], [])
    with pytest.raises(InputError, match="outside"):
        Searcher(3, links.in_indptr, [0, 5], links.out_indptr, links.out_target)
    with pytest.raises(InputError, match="goal 3 is outside"):
        Searcher.from_links(links).path(0, 3, np.random.default_rng(0))


def two_routes() -> ActionLinks:
    # 0 -> 1 -> 3 and 0 -> 2 -> 3 (plus a parallel link 0 -> 1 with another action)
    return ActionLinks.from_units([0, 0, 0, 1, 2], [0, 1, 2, 3, 3], [1, 1, 2, 3, 3], n_units=4)


def test_ties_are_broken_by_the_generator() -> None:
    links = two_routes()
    steps = scent(links.in_indptr, links.in_source, 4, [3], stop_units=[0])
    plans = {tuple(climb_links(links, steps, 0, seed) or []) for seed in range(40)}
    assert plans == {
        ((0, 0, 1), (1, 3, 3)),
        ((0, 1, 1), (1, 3, 3)),
        ((0, 2, 2), (2, 3, 3)),
    }
    for seed in range(10):
        assert climb_links(links, steps, 0, seed) == climb_links(links, steps, 0, seed)
    searcher = Searcher.from_links(links)
    by_seed = [searcher.path(0, 3, np.random.default_rng(s)) for s in range(10)]
    again = [searcher.path(0, 3, np.random.default_rng(s)) for s in range(10)]
    assert [p.tolist() for p in by_seed] == [p.tolist() for p in again]  # type: ignore[union-attr]
    assert len({tuple(p.tolist()) for p in by_seed}) > 1  # type: ignore[union-attr]


def test_every_climb_takes_exactly_one_draw() -> None:
    links = two_routes()
    steps = scent(links.in_indptr, links.in_source, 4, [3])
    searcher = Searcher.from_links(links)
    calls = [
        lambda r: climb(steps, links.out_indptr, links.out_target, links.out_action, 0, r),
        lambda r: climb(steps, links.out_indptr, links.out_target, links.out_action, 3, r),
        lambda r: climb(
            scent(links.in_indptr, links.in_source, 4, [0]),
            links.out_indptr, links.out_target, links.out_action, 3, r,
        ),  # unreachable
        lambda r: searcher.path(0, 3, r),
        lambda r: searcher.path(3, 0, r),  # no path
        lambda r: searcher.path(2, 2, r),
    ]
    for call in calls:
        rng = np.random.default_rng(5)
        call(rng)
        reference = np.random.default_rng(5)
        reference.random()
        assert rng.random() == reference.random()


def test_start_at_goal_and_climbing_out_of_a_goal() -> None:
    links = ActionLinks.from_units([0, 1], [0, 1], [1, 0], n_units=3)  # a 2-cycle
    steps = scent(links.in_indptr, links.in_source, 3, [0])
    assert climb_links(links, steps, 0, 0) == []
    assert climb_links(links, steps, 2, 0) is None
    # with a stop unit that is also the goal, the scent goes on until a link leaves it
    steps = scent(links.in_indptr, links.in_source, 3, [0], stop_units=[0])
    assert steps.tolist() == [0, 1, -1]
    assert climb_links(links, steps, 0, 0, length=2) == [(0, 0, 1), (1, 1, 0)]
    searcher = Searcher.from_links(links)
    assert searcher.path(0, 0, np.random.default_rng(0)).tolist() == []  # type: ignore[union-attr]
    assert searcher.spread([0], [0]) == 2


def test_empty_graph_and_isolated_goal() -> None:
    links = ActionLinks.from_units([], [], [], n_units=5)
    steps = scent(links.in_indptr, links.in_source, 5, [2], stop_units=[1])
    assert steps.tolist() == [-1, -1, 0, -1, -1]
    assert Searcher.from_links(links).path(1, 2, np.random.default_rng(0)) is None


def test_input_validation() -> None:
    links = two_routes()
    with pytest.raises(InputError, match="outside"):
        scent(links.in_indptr, links.in_source, 4, [4])
    with pytest.raises(InputError, match="outside"):
        scent(links.in_indptr, links.in_source, 4, [0], stop_units=[-1])
    with pytest.raises(InputError, match="n_units \\+ 1"):
        scent(links.in_indptr, links.in_source, 5, [0])
    with pytest.raises(InputError, match="CSR"):
        scent(links.in_indptr[::-1], links.in_source, 4, [0])
    with pytest.raises(InputError, match="integers"):
        scent(links.in_indptr, links.in_source, 4, [0.5])
    steps = scent(links.in_indptr, links.in_source, 4, [3])
    with pytest.raises(InputError, match="start unit 7"):
        climb(steps, links.out_indptr, links.out_target, links.out_action, 7,
              np.random.default_rng(0))
    with pytest.raises(InputError, match="differ in length"):
        climb(steps, links.out_indptr, links.out_target, links.out_action[:2], 0,
              np.random.default_rng(0))
    # a length the scent does not support gives no path
    assert climb(steps, links.out_indptr, links.out_target, links.out_action, 0,
                 np.random.default_rng(0), length=3) is None


# ------------------------------------------------------------------------------ staged search


def test_staged_searcher_validates_and_leaves_its_buffers_clean() -> None:
    from subsymbolic.planning.diffusion import StagedSearcher

    known = ActionLinks.from_units([0, 2, 3], [0, 0, 1], [1, 3, 4], n_units=5)
    links = known.with_extra([[1, 1, 2], [4, 3, 0]])
    guess = np.full((5, 4), -1)
    guess[2, 1] = 1  # 1 -> 2 (backward)
    guess[0, 3] = 4  # 4 -> 0 (right)
    s = StagedSearcher(links, guess)
    for seed in range(3):  # repeated searches: the same plan, one draw each
        rng = np.random.default_rng(seed)
        ids = s.path(0, 4, rng)
        assert ids is not None and s.last_stages == 1
        assert [(int(links.source[j]), int(links.target[j])) for j in ids] == [
            (0, 1), (1, 2), (2, 3), (3, 4)]
        assert rng.bit_generator.state == _after_one_draw(seed)
    assert s.path(4, 0, np.random.default_rng(0)).tolist() == [int(np.flatnonzero(
        (links.source == 4) & (links.target == 0))[0])]
    assert s.path(4, 4, np.random.default_rng(0)).size == 0 and s.last_stages == 0
    with pytest.raises(InputError, match="shape"):
        StagedSearcher(links, guess[:3])
    with pytest.raises(InputError, match="outside"):
        StagedSearcher(links, np.full((5, 4), 7))
    with pytest.raises(InputError, match="integers"):
        StagedSearcher(links, np.zeros((5, 4)))
    with pytest.raises(InputError, match="outside"):
        s.path(0, 5, np.random.default_rng(0))


def _after_one_draw(seed: int) -> dict:
    rng = np.random.default_rng(seed)
    rng.random()
    return rng.bit_generator.state


@settings(max_examples=60, deadline=None)
@given(st.lists(st.integers(0, 40), min_size=1, max_size=200))
def test_stable_order_is_numpys_stable_argsort(values: list[int]) -> None:
    """The staged search's counting sort orders seeds exactly as ``argsort(kind="stable")``."""
    from subsymbolic.planning._bfs_kernels import stable_order

    lv = np.array(values, dtype=np.int32)
    expected = np.argsort(lv, kind="stable")
    np.testing.assert_array_equal(stable_order(lv), expected)


def test_a_pickled_or_copied_searcher_plans_as_the_original() -> None:
    # the searcher's index and work arrays are views into two packed buffers the kernels write
    # through; a copy must keep them views of its own buffers, or it reads stale paths
    import copy
    import pickle

    rng = np.random.default_rng(5)
    n = 40
    links = ActionLinks.from_units(rng.integers(0, n, 160), rng.integers(0, 4, 160),
                                   rng.integers(0, n, 160), n_units=n)
    original = Searcher.from_links(links)
    original.path(0, 1, np.random.default_rng(0))  # a used searcher: its buffers hold a path
    original.spread([3])
    copies = [pickle.loads(pickle.dumps(original)), copy.deepcopy(original)]
    for twin in copies:
        assert np.shares_memory(twin.steps, twin._work)
        assert np.shares_memory(twin.in_source, twin._graph)
        assert not np.shares_memory(twin._work, original._work)
        np.testing.assert_array_equal(twin.steps, original.steps)  # the last spread is kept
    queries = [(int(a), int(b)) for a, b in rng.integers(0, n, (60, 2))]
    expected = [original.path(a, b, np.random.default_rng(i)) for i, (a, b) in enumerate(queries)]
    for twin in copies:
        for i, (a, b) in enumerate(queries):
            got = twin.path(a, b, np.random.default_rng(i))
            want = expected[i]
            assert (got is None) == (want is None), (a, b)
            if got is not None and want is not None:
                np.testing.assert_array_equal(got, want)


@settings(max_examples=60, deadline=None)
@given(graphs(), st.data())
def test_the_counted_lower_bound_is_the_scent_of_the_shared_bfs(
    links: ActionLinks, data: st.DataObject
) -> None:
    """The counted planners' lower bound runs on the same BFS levels as the scent: the same
    distances (networkx), and the reached units in order of distance."""
    from subsymbolic.planning._bfs_kernels import lower_bound

    goal = data.draw(st.integers(0, links.n_units - 1))
    n = links.n_units
    order = np.empty(n, dtype=np.int64)
    dist = np.empty(n, dtype=np.int64)
    reached = lower_bound(
        goal, np.asarray(links.in_indptr, np.int64), np.asarray(links.in_source, np.int32),
        order, dist,
    )
    expected = distances_to(digraph(links), [goal])
    assert {u: int(dist[u]) for u in range(n) if dist[u] >= 0} == expected
    assert sorted(order[:reached].tolist()) == sorted(expected)
    assert np.all(np.diff(dist[order[:reached]]) >= 0)
    np.testing.assert_array_equal(dist, scent(links.in_indptr, links.in_source, n, goal))
