"""The perceive -> plan -> act loop."""

from __future__ import annotations

import math
from pathlib import Path

import numpy as np
import pytest

from subsymbolic.agent import heading_error_deg, run_task
from subsymbolic.model import Model
from subsymbolic.planning.planners import Plan
from subsymbolic.world import World, load_arena


@pytest.fixture(scope="module")
def model(tiny_model_dir: Path) -> Model:
    return Model.load(tiny_model_dir)


@pytest.fixture()
def world(model: Model) -> World:
    return World(load_arena("lab"), model.config.robot)


class _NoPlan:
    name = "never"

    def plan(self, start: np.ndarray, goal: np.ndarray, rng: np.random.Generator) -> Plan | None:
        return None


class _AlwaysLeft:
    """Plans one guessed 'turn left' forever (never reaches the goal unit)."""

    name = "left"

    def __init__(self) -> None:
        self.calls = 0

    def plan(self, start: np.ndarray, goal: np.ndarray, rng: np.random.Generator) -> Plan | None:
        from subsymbolic.planning.planners import PlanStep

        self.calls += 1
        return Plan(steps=(PlanStep(0, 2, 1, True),), start_unit=0, goal_unit=1, radius=2)


class _NeverGoal:
    """A map whose goal unit is never perceived again after the goal perception."""

    def __init__(self) -> None:
        self.calls = 0

    def bmu(self, x: np.ndarray) -> int:
        self.calls += 1
        return 0 if self.calls == 1 else 1


def test_start_at_goal_completes_without_acting(model: Model, world: World) -> None:
    pose = (3.5, 1.0, 0.0)

    class SameUnit:
        def bmu(self, x: np.ndarray) -> int:
            return 5

    record = run_task(world, SameUnit(), _NoPlan(), pose, pose, np.random.default_rng(0))
    assert record.complete and record.reason == "goal"
    assert record.actions == 0 and record.plans == 0
    assert record.final_distance_m == pytest.approx(0.0)


def test_no_plan_ends_incomplete(world: World) -> None:
    record = run_task(
        world, _NeverGoal(), _NoPlan(), (3.0, 1.0, 0.0), (3.8, 1.5, 0.0), np.random.default_rng(0)
    )
    assert not record.complete and record.reason == "no-plan"
    assert record.plans == 1 and record.actions == 0
    assert record.final_distance_m == pytest.approx(math.hypot(0.8, 0.5))


def test_time_limit_applies_to_simulated_seconds(world: World) -> None:
    planner = _AlwaysLeft()
    limit = 30.0
    record = run_task(
        world,
        _NeverGoal(),
        planner,
        (3.0, 1.0, 0.0),
        (3.8, 1.5, 0.0),
        np.random.default_rng(0),
        time_limit_s=limit,
    )
    assert record.reason == "timeout" and not record.complete
    assert record.sim_time_s >= limit
    # the last action started before the limit
    per_action = record.sim_time_s / record.actions
    assert record.sim_time_s - per_action < limit + 1e-9
    assert record.actions == planner.calls == record.plans
    assert record.guesses == record.actions  # every first step was flagged a guess
    assert record.max_radius == 2 and set(record.radii) == {2}
    assert set(record.actions_taken) == {2}
    assert len(record.trajectory) == record.actions + 1


def test_same_seed_same_run(model: Model, world: World) -> None:
    planner = model.planner("neighbourhood")
    a = run_task(
        world, model.som, planner, (3.0, 1.0, 0.3), (3.8, 1.4, 2.0), np.random.default_rng(9)
    )
    b = run_task(
        world, model.som, planner, (3.0, 1.0, 0.3), (3.8, 1.4, 2.0), np.random.default_rng(9)
    )
    da, db = a.to_dict(), b.to_dict()
    da.pop("wall_s"), db.pop("wall_s")
    assert da == db


def test_heading_error_wraps() -> None:
    assert heading_error_deg(math.radians(179), math.radians(-179)) == pytest.approx(2.0)
    assert heading_error_deg(0.0, math.pi) == pytest.approx(180.0)
