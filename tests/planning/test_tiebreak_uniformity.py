"""Ties between equally strong links are broken uniformly (chi-square over many climbs).

The statistic is computed here from the plans alone, independently of the kernel's random stream:
a biased tie-break (always the first link, a modulo bias, a skew towards low unit ids) makes the
counts of the branches taken depart from uniform and fails these tests.
"""

from __future__ import annotations

import numpy as np
import pytest
from planning_helpers import grid_som
from scipy.stats import chisquare

from subsymbolic.perception.som import SelfOrganisingMap
from subsymbolic.planning import ActionLinks
from subsymbolic.planning.planners import OriginalPlanner


def _fan(k: int, depth2: int = 1) -> tuple[SelfOrganisingMap, ActionLinks, int]:
    """Start 0 -> k middle units -> (depth2 units each) -> goal: k * depth2 equal shortest paths."""
    src: list[int] = []
    act: list[int] = []
    dst: list[int] = []
    goal = 1 + k + k * depth2
    nxt = 1 + k
    for i in range(k):
        mid = 1 + i
        src.append(0)
        act.append(i % 4)
        dst.append(mid)
        for _ in range(depth2):
            src += [mid, nxt]
            act += [0, 1]
            dst += [nxt, goal]
            nxt += 1
    n = goal + 1
    return grid_som(1, n), ActionLinks.from_units(src, act, dst, n_units=n), goal


@pytest.mark.parametrize("k", [2, 3, 5, 7])
def test_first_step_ties_are_uniform(k: int) -> None:
    som, links, goal = _fan(k)
    planner = OriginalPlanner(som, links)
    draws = 700 * k
    counts = np.zeros(k, dtype=np.int64)
    for seed in range(draws):
        plan = planner.plan_units(0, goal, np.random.default_rng(seed))
        assert plan is not None and plan.length == 3
        counts[plan.steps[0].target - 1] += 1
    assert counts.sum() == draws
    # p < 1e-4 would reject uniformity; a fair tie-break fails this once in 10,000 runs.
    assert chisquare(counts).pvalue > 1e-4, counts.tolist()
    # and every branch is taken a fair share of times (not only the first)
    assert counts.min() > 0.8 * draws / k


def test_ties_at_every_step_are_uniform_over_whole_paths() -> None:
    """With ties at two successive steps every one of the 3 x 3 paths is equally likely."""
    som, links, goal = _fan(3, depth2=3)
    planner = OriginalPlanner(som, links)
    draws = 6300
    counts: dict[tuple[int, ...], int] = {}
    for seed in range(draws):
        plan = planner.plan_units(0, goal, np.random.default_rng(10_000 + seed))
        assert plan is not None
        key = tuple(step.target for step in plan.steps)
        counts[key] = counts.get(key, 0) + 1
    assert len(counts) == 9
    observed = np.array(sorted(counts.values()))
    assert chisquare(observed).pvalue > 1e-4, counts
