"""The perceive -> plan -> act loop."""

from __future__ import annotations

import math
from pathlib import Path
from typing import Any

import numpy as np
import pytest

from subsymbolic.agent import RunRecord, run_episode
from subsymbolic.angles import heading_difference_deg, wrap_angle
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

    record = run_episode(
        world, SameUnit(), _NoPlan(), pose, pose, np.random.default_rng(0), time_limit_s=300.0
    )
    assert record.complete and record.reason == "goal"
    assert record.actions == 0 and record.plans == 0
    assert record.final_distance_m == pytest.approx(0.0)


def test_no_plan_ends_incomplete(world: World) -> None:
    record = run_episode(
        world, _NeverGoal(), _NoPlan(), (3.0, 1.0, 0.0), (3.8, 1.5, 0.0), np.random.default_rng(0),
        time_limit_s=300.0,
    )
    assert not record.complete and record.reason == "no-plan"
    assert record.plans == 1 and record.actions == 0
    assert record.final_distance_m == pytest.approx(math.hypot(0.8, 0.5))


def test_time_limit_applies_to_simulated_seconds(world: World) -> None:
    planner = _AlwaysLeft()
    limit = 30.0
    record = run_episode(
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
    a = run_episode(
        world, model.som, planner, (3.0, 1.0, 0.3), (3.8, 1.4, 2.0), np.random.default_rng(9),
        time_limit_s=300.0,
    )
    b = run_episode(
        world, model.som, planner, (3.0, 1.0, 0.3), (3.8, 1.4, 2.0), np.random.default_rng(9),
        time_limit_s=300.0,
    )
    da, db = a.to_dict(), b.to_dict()
    da.pop("wall_s"), db.pop("wall_s")
    assert da == db


def test_heading_error_wraps() -> None:
    assert heading_difference_deg(math.radians(179), math.radians(-179)) == pytest.approx(2.0)
    assert heading_difference_deg(0.0, math.pi) == pytest.approx(180.0)
    assert heading_difference_deg(0.25, 0.25 + 4 * math.pi) == pytest.approx(0.0, abs=1e-9)
    assert wrap_angle(math.pi) == -math.pi and wrap_angle(-math.pi) == -math.pi
    assert wrap_angle(3 * math.pi / 2) == pytest.approx(-math.pi / 2)


class _ScriptedUnits:
    """A map that answers a fixed sequence of units (the first is the goal perception's)."""

    def __init__(self, units: list[int]) -> None:
        self.units = list(units)

    def bmu(self, x: np.ndarray) -> int:
        return self.units.pop(0)


class _Scripted:
    """Plans from a script: each entry is one plan (or None), whatever the perception."""

    name = "scripted"

    def __init__(self, plans: list[Plan | None]) -> None:
        self.plans = list(plans)

    def plan(self, start: np.ndarray, goal: np.ndarray, rng: np.random.Generator) -> Plan | None:
        return self.plans.pop(0)


def test_guesses_plans_and_link_reliability_are_counted(world: World) -> None:
    from subsymbolic.planning.planners import PlanStep

    known = Plan((PlanStep(3, 0, 4, False), PlanStep(4, 2, 9, False)), 3, 9)
    guess_later = Plan((PlanStep(4, 1, 5, False), PlanStep(5, 3, 9, True)), 4, 9,
                       guess_stages=1)
    guess_now = Plan((PlanStep(6, 2, 7, True), PlanStep(7, 0, 9, False)), 6, 9, guess_stages=2)
    planner = _Scripted([known, guess_later, guess_now, guess_now, None])
    # goal perception 9; then the robot is at 3, 4 (as planned), 6 (not 5), 7 (as guessed), 8
    som = _ScriptedUnits([9, 3, 4, 6, 7, 8])
    record = run_episode(world, som, planner, (3.0, 1.0, 0.0), (3.8, 1.5, 0.0),
                         np.random.default_rng(0), time_limit_s=300.0)
    assert record.reason == "no-plan" and record.actions == 4 and record.plans == 5
    assert record.units == [3, 4, 6, 7, 8] and len(record.units) == len(record.trajectory)
    assert record.guesses == 2  # the executed link itself was a guess: both guess_now
    assert record.guess_plans == 3  # guess_later used a guess further on
    assert record.missing_paths == 4  # three plans beyond the known links, and the None
    assert record.link_predictions == 4
    assert record.link_matches == 2  # 3 -> 4 and 6 -> 7 held; 4 -> 5 and 7 -> 7 did not
    assert record.guess_link_matches == 1
    assert record.actions_taken == [0, 1, 2, 2]


def test_the_counts_go_through_the_results_store(world: World, tmp_path: Path) -> None:
    from subsymbolic.experiment.schema import OPTIONAL_FIELDS as COUNT_FIELDS
    from subsymbolic.experiment.store import ResultsStore

    record = run_episode(world, _NeverGoal(), _AlwaysLeft(), (3.0, 1.0, 0.0), (3.8, 1.5, 0.0),
                      np.random.default_rng(0), time_limit_s=10.0)
    row = {"task": 1, "run": 1, **record.to_dict()}
    with ResultsStore(tmp_path, fingerprint="f") as store:
        store.add(row)
        back = store.results()[0]
        for name in (*COUNT_FIELDS, "units"):
            assert back[name] == row[name], name
        assert back["guess_plans"] == back["guesses"] == record.actions > 0
        with pytest.raises(ValueError, match="guess_plans"):
            store.add({**row, "run": 2, "guess_plans": -1})
        with pytest.raises(TypeError, match="link_matches"):
            store.add({**row, "run": 3, "link_matches": 1.5})


class _ViaPerceptions:
    """A paper planner asked through plan(perceptions) only (its own plan() is not the base
    class's, so the loop cannot ask it by unit)."""

    def __init__(self, planner: Any) -> None:
        self.inner = planner
        self.name = planner.name
        self.som = planner.som

    def plan(self, start: np.ndarray, goal: np.ndarray, rng: np.random.Generator) -> Plan | None:
        return self.inner.plan(start, goal, rng)


@pytest.mark.parametrize("name", ["original", "neighbourhood", "rbf"])
def test_planning_by_unit_is_planning_by_perception(model: Model, world: World, name: str) -> None:
    """The loop asks a paper planner for the plan between the units it found itself; that is the
    run the planner's own plan(perceptions) makes, action for action."""
    tasks = [((3.0, 1.0, 0.3), (3.8, 1.4, 2.0)), ((3.6, 0.8, -1.0), (2.9, 1.6, 0.5))]
    for seed, (start, goal) in enumerate(tasks):
        planner = model.planner(name)
        fast = run_episode(world, model.som, planner, start, goal, np.random.default_rng(seed),
                        time_limit_s=60.0)
        slow = run_episode(world, model.som, _ViaPerceptions(planner), start, goal,
                        np.random.default_rng(seed), time_limit_s=60.0)
        a, b = fast.to_dict(), slow.to_dict()
        a.pop("wall_s"), b.pop("wall_s")
        assert a == b
        assert fast.plans >= 1


def test_to_dict_is_asdict_and_a_copy() -> None:
    from dataclasses import asdict

    from subsymbolic.agent import RunRecord

    record = RunRecord("rbf", True, "goal", 1, 2.5, 0.1, 3.0, 0, 1, 0, 7, 4,
                       trajectory=[[0.0, 0.0, 0.0], [0.5, 0.0, 0.1]], actions_taken=[2],
                       radii=[0], units=[4, 7])
    out = record.to_dict()
    assert out == asdict(record) and list(out) == list(asdict(record))
    out["trajectory"][0][0] = 9.0
    out["units"].append(1)
    assert record.trajectory[0][0] == 0.0 and record.units == [4, 7]
    odd = RunRecord("rbf", True, "goal", 1, 2.5, 0.1, 3.0, 0, 1, 0, 7, 4,
                    trajectory=[(0.0, 0.0, 0.0)])  # type: ignore[list-item]
    assert odd.to_dict() == asdict(odd)  # not lists of lists: asdict's own copy


class _Corridor:
    """A world on a line: the perception is the position, every action moves +1 in 10 s."""

    def __init__(self) -> None:
        self.pose = np.zeros(3)

    def set_pose(self, pose: tuple[float, float, float]) -> None:
        self.pose = np.asarray(pose, dtype=float)

    def sense(self, rng: np.random.Generator) -> np.ndarray:
        return np.array([self.pose[0]])

    def step(self, action: int, rng: np.random.Generator) -> object:
        from types import SimpleNamespace

        self.pose = self.pose + np.array([1.0, 0.0, 0.0])
        return SimpleNamespace(pose=self.pose.copy(), duration_s=10.0, reflex=False)


class _Position:
    def bmu(self, x: np.ndarray) -> int:
        return round(float(x[0]))


@pytest.mark.parametrize(("limit", "reason"), [(20.0, "goal"), (19.0, "timeout")])
def test_a_goal_reached_exactly_at_the_time_limit_counts(limit: float, reason: str) -> None:
    # two actions of 10 s reach the goal unit at 20 s: at the limit still in time, past it not
    record = run_episode(
        _Corridor(), _Position(), _AlwaysLeft(), (0.0, 0.0, 0.0), (2.0, 0.0, 0.0),
        np.random.default_rng(0), time_limit_s=limit,
    )
    assert record.reason == reason and record.complete == (reason == "goal")
    assert record.actions == 2 and record.sim_time_s == pytest.approx(20.0)


def test_end_reasons_are_an_enum_of_the_stored_strings() -> None:
    from subsymbolic.agent import EndReason
    from subsymbolic.experiment.schema import row_from_result

    assert [r.value for r in EndReason] == ["goal", "no-plan", "timeout"]  # stored rows unchanged
    assert EndReason("timeout") is EndReason.TIMEOUT and f"{EndReason.NO_PLAN}" == "no-plan"
    record = RunRecord("original", False, EndReason.NO_PLAN, 0, 0.0, 1.0, 0.0, 0, 1, 0, 3, 4)
    row = row_from_result({"task": 1, "run": 1, **record.to_dict()})
    assert row["reason"] == "no-plan" and row["complete"] == 0
    with pytest.raises(ValueError, match=r"reason must be one of \('goal', 'no-plan', 'timeout'\)"):
        row_from_result({"task": 1, "run": 1, **record.to_dict(), "reason": "lost"})
