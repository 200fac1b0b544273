"""Tests of subsymbolic.exploration: the exploration phase (explore, explore_arena)."""

from __future__ import annotations

import dataclasses
import math
from collections.abc import Sequence
from pathlib import Path
from typing import Any

import numpy as np
import pytest
from hypothesis import HealthCheck

from experience_helpers import assert_same
from subsymbolic import __version__
from subsymbolic.actions import Action
from subsymbolic.config import ExplorationConfig, RobotConfig
from subsymbolic.errors import InputError
from subsymbolic.exploration import Experience, explore

FIXTURES = Path(__file__).parent / "fixtures" / "exploration"
FIXTURE_CHECK = HealthCheck.function_scoped_fixture


def exploration_config(**values: Any) -> ExplorationConfig:
    return ExplorationConfig.model_validate(values)


DEFAULT_ROBOT = RobotConfig.model_validate({})

# --------------------------------------------------------------------------------------------
# A small stand-in world: a square room with 16 ideal sonars (independent of subsymbolic.world)
# --------------------------------------------------------------------------------------------


@dataclasses.dataclass(frozen=True)
class FakeArena:
    name: str = "box"


@dataclasses.dataclass(frozen=True)
class FakeOutcome:
    pose: np.ndarray
    duration_s: float
    reflex: bool


class FakeWorld:
    """A ``side_m`` square walled room; the exploration region leaves out a strip on the right."""

    def __init__(self, side_m: float = 6.0, region_max_x_m: float = 5.0) -> None:
        self.side_m = side_m
        self.region_max_x_m = region_max_x_m
        self.arena = FakeArena()
        self.robot = DEFAULT_ROBOT
        self._pose = np.array([1.0, 1.0, 0.0])
        self.sense_calls = 0

    @property
    def pose(self) -> np.ndarray:
        return self._pose.copy()

    def set_pose(self, pose: Sequence[float]) -> None:
        self._pose = np.asarray(pose, dtype=float).copy()

    def wall_distance(self, x: float, y: float) -> float:
        return float(min(x, self.side_m - x, y, self.side_m - y))

    def distance_to_nearest_wall(self, x: float, y: float) -> float:
        return self.wall_distance(x, y)

    def in_exploration_region(self, x: float, y: float) -> bool:
        return 0.0 <= x <= self.region_max_x_m and 0.0 <= y <= self.side_m

    def sense(self, rng: np.random.Generator) -> np.ndarray:
        self.sense_calls += 1
        x, y, h = self._pose
        angles = h + np.arange(16) * 2 * np.pi / 16
        c, s = np.cos(angles), np.sin(angles)
        with np.errstate(divide="ignore"):
            tx = np.where(c > 0, (self.side_m - x) / c, np.where(c < 0, -x / c, np.inf))
            ty = np.where(s > 0, (self.side_m - y) / s, np.where(s < 0, -y / s, np.inf))
        ranges = np.minimum(tx, ty) + rng.normal(0.0, 0.01, 16)
        return np.clip(ranges, 0.15, 5.0)

    def step(self, action: int, rng: np.random.Generator) -> FakeOutcome:
        x, y, h = self._pose
        reflex = False
        if action in (Action.FORWARD, Action.BACKWARD):
            d = 0.5 * (1 if action == Action.FORWARD else -1) * (1 + rng.normal(0, 0.05))
            nx, ny = x + d * math.cos(h), y + d * math.sin(h)
            if self.wall_distance(nx, ny) < 0.2:
                nx, ny, reflex = x, y, True
            x, y, duration = nx, ny, abs(d) / 0.2 + 1.0
        else:
            turn = math.radians(40.0) * (1 if action == Action.LEFT else -1)
            h = (h + turn * (1 + rng.normal(0, 0.05))) % (2 * math.pi)
            duration = 40.0 / 30.0 + 1.0
        self._pose = np.array([x, y, h])
        return FakeOutcome(self.pose, duration, reflex)

    def random_pose_near_wall(
        self, rng: np.random.Generator, min_m: float, max_m: float
    ) -> np.ndarray:
        d = rng.uniform(min_m, max_m)
        wall = rng.integers(3)  # left, bottom, top: never the strip outside the region
        if wall == 0:
            x, y = d, rng.uniform(d, self.side_m - d)
        else:
            x, y = rng.uniform(d, self.region_max_x_m), d if wall == 1 else self.side_m - d
        return np.array([x, y, rng.uniform(0, 2 * math.pi)])


def fake_explore(steps: int, seed: int, **kwargs: Any) -> tuple[Experience, FakeWorld]:
    world = FakeWorld()
    exp = explore(world, steps, np.random.default_rng(seed), **kwargs)
    return exp, world



# --------------------------------------------------------------------------------------------
# explore() on the fake world
# --------------------------------------------------------------------------------------------


def test_explore_shapes_and_metadata() -> None:
    exp, _ = fake_explore(300, seed=2)
    assert exp.before.shape == exp.after.shape == (300, 16)
    assert exp.pose_before.shape == (300, 3)
    meta = exp.metadata
    assert meta["source"] == "simulation" and meta["arena"] == "box"
    assert meta["robot"] == DEFAULT_ROBOT.model_dump(mode="json")
    assert meta["steps"] == 300 and meta["resets"] == exp.n_resets
    assert meta["seed"] is None and meta["version"] == __version__
    assert "steps" not in meta["exploration"]
    assert meta["exploration"]["far_from_wall_m"] == exploration_config().far_from_wall_m


def test_explore_chains_perceptions_and_resets_by_the_rule() -> None:
    cfg = exploration_config(far_from_wall_m=1.2, reset_max_m=1.1)
    exp, world = fake_explore(1500, seed=4, config=cfg)
    assert exp.n_resets > 5  # the 6 m room's centre is 3 m from every wall
    # one sense per step, plus the first perception and one after every later reset
    assert world.sense_calls == 1500 + 1 + exp.n_resets - int(exp.reset[0])

    for i in range(1, len(exp)):
        x, y, _ = exp.pose_after[i - 1]
        wandered = world.wall_distance(x, y) > 1.2 or x > world.region_max_x_m
        assert exp.reset[i] == wandered, i
        if not exp.reset[i]:
            np.testing.assert_array_equal(exp.before[i], exp.after[i - 1])
            np.testing.assert_array_equal(exp.pose_before[i], exp.pose_after[i - 1])
        else:
            d = world.wall_distance(*exp.pose_before[i, :2])
            assert cfg.reset_min_m <= d <= cfg.reset_max_m
    assert all(
        world.wall_distance(x, y) <= 1.2 and x <= world.region_max_x_m
        for x, y in exp.pose_before[:, :2]
    )
    durations = {round(d, 6) for d in exp.duration_s[exp.action >= 2]}
    assert durations == {round(40 / 30 + 1, 6)}


def test_explore_actions_are_uniform() -> None:
    exp, _ = fake_explore(4000, seed=8)
    fractions = exp.action_counts() / len(exp)
    assert ((fractions > 0.22) & (fractions < 0.28)).all(), fractions


def test_explore_is_deterministic() -> None:
    a, _ = fake_explore(200, seed=21)
    b, _ = fake_explore(200, seed=21)
    c, _ = fake_explore(200, seed=22)
    assert_same(a, b)
    assert not np.array_equal(a.before, c.before)


def test_explore_start_pose_and_progress() -> None:
    calls: list[int] = []
    exp, _ = fake_explore(25, seed=3, start_pose=(3.0, 3.0, 0.0), progress=calls.append)
    assert calls == [1] * 25
    assert exp.reset[0]  # the room's centre is far from every wall: reset before action 0
    near, _ = fake_explore(5, seed=3, start_pose=(0.5, 3.0, 0.0))
    assert not near.reset[0]
    np.testing.assert_array_equal(near.pose_before[0], [0.5, 3.0, 0.0])


@pytest.mark.parametrize("steps", [0, -3, 2.5, True])
def test_explore_rejects_bad_steps(steps: Any) -> None:
    with pytest.raises(ValueError, match="steps must be an integer >= 1"):
        explore(FakeWorld(), steps, np.random.default_rng(0))


def test_explore_rejects_inconsistent_sensor_count() -> None:
    class Shrinking(FakeWorld):
        def sense(self, rng: np.random.Generator) -> np.ndarray:
            out = super().sense(rng)
            return out if self.sense_calls == 1 else out[:8]

    with pytest.raises(RuntimeError, match=r"world\.sense returned shape"):
        explore(Shrinking(), 3, np.random.default_rng(0))


# --------------------------------------------------------------------------------------------
# explore() on the real world (subsymbolic.world): a broken import fails these, never skips them
# --------------------------------------------------------------------------------------------


@pytest.fixture(scope="module")
def lab_experience() -> Experience:
    from subsymbolic.exploration import explore_arena

    return explore_arena("lab", 2823, seed=1)


def test_lab_exploration_like_the_paper(lab_experience: Experience) -> None:
    exp = lab_experience
    robot = DEFAULT_ROBOT
    assert len(exp) == 2823 and exp.n_sensors == robot.sonar.count
    for arr in (exp.before, exp.after):
        assert arr.min() >= robot.sonar.min_range_m
        assert arr.max() <= robot.sonar.max_range_m
    fractions = exp.action_counts() / len(exp)
    assert ((fractions >= 0.20) & (fractions <= 0.30)).all(), fractions
    assert exp.metadata["arena"] == "lab" and exp.metadata["seed"] == 1
    assert exp.metadata["resets"] == exp.n_resets
    assert np.isfinite(exp.pose_before).all() and (exp.duration_s > 0).all()
    chained = ~exp.reset[1:]
    np.testing.assert_array_equal(exp.before[1:][chained], exp.after[:-1][chained])


def test_lab_exploration_is_byte_identical(lab_experience: Experience, tmp_path: Path) -> None:
    from subsymbolic.exploration import explore_arena

    again = explore_arena("lab", 2823, seed=1)
    assert lab_experience.save(tmp_path / "a.npz").read_bytes() == again.save(
        tmp_path / "b.npz").read_bytes()


def test_real_world_explore_reset_rule() -> None:
    from subsymbolic.world import World, load_arena

    world = World(load_arena("lab"))
    cfg = exploration_config()
    exp = explore(world, 400, np.random.default_rng(5), config=cfg)
    for i in range(1, len(exp)):
        x, y, _ = exp.pose_after[i - 1]
        wandered = (not world.in_exploration_region(x, y)
                    or world.distance_to_nearest_wall(x, y) > cfg.far_from_wall_m)
        assert exp.reset[i] == wandered


def test_explore_arena_rejects_negative_seed() -> None:
    from subsymbolic.exploration import explore_arena

    with pytest.raises(InputError, match="seed must be a non-negative integer"):
        explore_arena("lab", 10, seed=-1)


def test_dataset_names_stay_importable_from_exploration() -> None:
    """Scripts written before the split (README, docs) import these from subsymbolic.exploration."""
    import subsymbolic.exploration as exploration
    from subsymbolic import experience, protocols, robot_log

    assert exploration.Experience is experience.Experience
    assert exploration.ARRAY_NAMES == experience.ARRAY_NAMES
    assert (exploration.FORMAT_NAME, exploration.FORMAT_VERSION) == (
        "subsymbolic.experience",
        1,
    )
    assert exploration.MAX_CSV_BYTES == robot_log.MAX_CSV_BYTES == 64 << 20
    assert exploration.ExplorableWorld is protocols.ExplorableWorld
    assert set(exploration.__all__) >= {"Experience", "explore", "explore_arena", "MAX_CSV_BYTES"}
