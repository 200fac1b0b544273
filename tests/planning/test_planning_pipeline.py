"""The planners on the real pipeline: simulated exploration, a trained map, trained RBF networks."""

from __future__ import annotations

import itertools

import numpy as np
import pytest
from planning_helpers import real_links

from subsymbolic.config import RbfConfig
from subsymbolic.exploration import Experience, explore_arena
from subsymbolic.perception.som import SelfOrganisingMap
from subsymbolic.planning import ActionLinks, Plan, RbfPlanner, make_planner
from subsymbolic.prediction import PerceptionPredictor


@pytest.fixture(scope="module")
def pipeline() -> tuple[Experience, SelfOrganisingMap, ActionLinks, PerceptionPredictor]:
    exp = explore_arena("lab", 400, seed=3)
    perceptions = np.unique(np.concatenate([exp.before, exp.after]), axis=0)
    som = SelfOrganisingMap(rows=10, cols=10, epochs=10, radius_start=5, random_state=1)
    som.fit(perceptions)
    links = ActionLinks.from_experience(exp.before, exp.action, exp.after, som)
    cfg = RbfConfig(
        hidden_forward=12, hidden_backward=12, hidden_left=10, hidden_right=10, max_iterations=50
    )
    predictor = PerceptionPredictor(cfg, random_state=2).fit(exp.before, exp.action, exp.after)
    return exp, som, links, predictor


def test_links_from_the_exploration(
    pipeline: tuple[Experience, SelfOrganisingMap, ActionLinks, PerceptionPredictor],
) -> None:
    exp, som, links, _ = pipeline
    assert links.n_units == som.n_units == 100
    assert links.n_observations == 400
    before = np.asarray(som.bmu(exp.before)).tolist()
    after = np.asarray(som.bmu(exp.after)).tolist()
    observed = set(zip(before, exp.action.tolist(), after, strict=True))
    assert real_links(links) == {t for t in observed if t[0] != t[2]}


def test_all_planners_on_real_perceptions(
    pipeline: tuple[Experience, SelfOrganisingMap, ActionLinks, PerceptionPredictor],
) -> None:
    exp, som, links, predictor = pipeline
    rng = np.random.default_rng(0)
    names = ("original", "neighbourhood", "rbf")
    planners = [make_planner(name, som, links, predictor) for name in names]
    rbf = planners[2]
    assert isinstance(rbf, RbfPlanner)
    rbf_links = real_links(rbf.links_)
    observed = real_links(links)
    found = dict.fromkeys(names, 0)
    for _ in range(60):
        i, j = rng.integers(0, len(exp.before), 2)
        start, goal = exp.before[i], exp.after[j]
        plans = {p.name: p.plan(start, goal, rng) for p in planners}
        for name, plan in plans.items():
            if plan is None:
                continue
            found[name] += 1
            assert isinstance(plan, Plan)
            assert (plan.start_unit, plan.goal_unit) == (som.bmu(start), som.bmu(goal))
            chain = [(s.source, s.action, s.target) for s in plan.steps]
            assert all(a[2] == b[0] for a, b in itertools.pairwise(chain))
            allowed = rbf_links if name == "rbf" else observed
            assert all(step in allowed for step in chain)
        if plans["original"] is not None:  # where the plain search succeeds, all agree on length
            assert plans["neighbourhood"] is not None and plans["rbf"] is not None
            assert plans["neighbourhood"].length == plans["original"].length
            assert plans["rbf"].length <= plans["original"].length
    # the extended planners plan at least wherever the original one does
    assert found["neighbourhood"] >= found["original"] and found["rbf"] >= found["original"]
    assert found["original"] > 0


def test_unexplored_goals_need_the_extended_planners(
    pipeline: tuple[Experience, SelfOrganisingMap, ActionLinks, PerceptionPredictor],
) -> None:
    exp, som, links, predictor = pipeline
    rng = np.random.default_rng(1)
    original, hood, rbf = (
        make_planner(name, som, links, predictor) for name in ("original", "neighbourhood", "rbf")
    )
    gaps = links.units_without_incoming()
    assert gaps.size > 0
    planned = {"neighbourhood": 0, "rbf": 0}
    for goal_unit in gaps.tolist():
        goal = som.weights_[goal_unit]  # a perception whose unit no link reaches
        start = exp.before[int(rng.integers(len(exp.before)))]
        if som.bmu(start) == goal_unit:
            continue
        assert original.plan(start, goal, rng) is None
        for planner in (hood, rbf):
            plan = planner.plan(start, goal, rng)
            if plan is not None:
                planned[planner.name] += 1
                assert plan.goal_unit == goal_unit and plan.length >= 1
                if planner is rbf:  # the last link into the gap can only be a guess
                    assert plan.steps[-1].guessed and plan.steps[-1].target == goal_unit
                else:
                    assert plan.radius >= 1
    assert planned["neighbourhood"] > 0 and planned["rbf"] > 0
