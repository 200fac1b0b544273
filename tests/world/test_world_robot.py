"""Motion, reflex, time model, poses, and the never-overlap guarantee."""

from __future__ import annotations

import math
from pathlib import Path

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st
from world_helpers import NOISE_FREE, WIDE_ROOM, WILD, disc_overlap, write_arena

from subsymbolic.actions import Action
from subsymbolic.angles import wrap_angle
from subsymbolic.config import ExplorationConfig, MotionConfig, RobotConfig
from subsymbolic.errors import InputError
from subsymbolic.world import StepOutcome, World, load_arena

ARENAS = {name: load_arena(name) for name in ("lab", "office")}


def _lab(robot: RobotConfig | None = None) -> World:
    return World(ARENAS["lab"], robot)


def _angle_deg(a: float, b: float) -> float:
    return math.degrees(wrap_angle(a - b))


# ------------------------------------------------------------------------------------------
# Actions in open space


def test_forward_backward_in_open_space() -> None:
    world = _lab(NOISE_FREE)
    rng = np.random.default_rng(0)
    world.set_pose((2.0, 1.5, math.radians(30)))
    out = world.step(Action.FORWARD, rng)
    assert isinstance(out, StepOutcome) and not out.reflex
    np.testing.assert_allclose(out.pose[:2], [2.0 + 0.5 * math.cos(math.radians(30)),
                                              1.5 + 0.5 * math.sin(math.radians(30))])
    assert out.duration_s == pytest.approx(0.5 / 0.2 + 1.0)
    out = world.step(Action.BACKWARD, rng)
    np.testing.assert_allclose(out.pose, [2.0, 1.5, math.radians(30)], atol=1e-12)


@pytest.mark.parametrize(("action", "sign"), [(Action.LEFT, 1), (Action.RIGHT, -1)])
def test_turn_changes_heading_by_40_degrees(action: Action, sign: int) -> None:
    exact = _lab(NOISE_FREE)
    exact.set_pose((2.0, 1.5, 0.5))
    out = exact.step(action, np.random.default_rng(0))
    assert _angle_deg(out.pose[2], 0.5) == pytest.approx(sign * 40.0)
    np.testing.assert_array_equal(out.pose[:2], [2.0, 1.5])  # turning in place
    assert out.duration_s == pytest.approx(40.0 / 30.0 + 1.0)
    noisy = _lab()
    motion = MotionConfig()
    rng = np.random.default_rng(1)
    turns = []
    # 5000 samples: the SD's standard error is ~1 %, so a 5 % tolerance catches a noise model
    # that is off by 10 % or more
    for _ in range(5000):
        noisy.set_pose((2.0, 1.5, 0.5))
        turns.append(_angle_deg(noisy.step(action, rng).pose[2], 0.5))
    assert np.mean(turns) == pytest.approx(sign * motion.turn_deg, abs=0.1)
    expected_sd = motion.rotation_noise_fraction * motion.turn_deg
    assert np.std(turns) == pytest.approx(expected_sd, rel=0.05)


def test_translation_noise() -> None:
    world = _lab()
    rng = np.random.default_rng(2)
    motion = MotionConfig()
    dist, drift = [], []
    for _ in range(5000):
        world.set_pose((1.5, 1.75, 0.0))
        out = world.step(Action.FORWARD, rng)
        dist.append(math.hypot(out.pose[0] - 1.5, out.pose[1] - 1.75))
        drift.append(math.degrees(out.pose[2]))
    assert np.mean(dist) == pytest.approx(motion.forward_m, abs=0.002)
    expected_sd = motion.translation_noise_fraction * motion.forward_m
    assert np.std(dist) == pytest.approx(expected_sd, rel=0.05)
    assert np.std(drift) == pytest.approx(motion.translation_heading_noise_deg, rel=0.05)


# ------------------------------------------------------------------------------------------
# Reflex


def test_reflex_stops_short_of_a_wall_and_backs_off() -> None:
    world = _lab(NOISE_FREE)
    rng = np.random.default_rng(0)
    world.set_pose((3.5, 1.0, 0.0))  # body surface 0.8 m from the right-hand wall
    out = world.step(Action.FORWARD, rng)
    assert not out.reflex and out.pose[0] == pytest.approx(4.0)  # 0.3 m left, above 0.2
    out = world.step(Action.FORWARD, rng)
    # stops with 0.20 m to go (x = 4.1), then reverses 0.10 m
    assert out.reflex
    assert out.pose[0] == pytest.approx(4.0)
    assert out.duration_s == pytest.approx((0.1 + 0.1) / 0.2 + 1.0)


def test_reflex_when_already_too_close() -> None:
    world = _lab(NOISE_FREE)
    rng = np.random.default_rng(0)
    world.set_pose((4.2, 1.0, 0.0))  # 0.1 m gap ahead
    out = world.step(Action.FORWARD, rng)
    assert out.reflex and out.pose[0] == pytest.approx(4.1)
    world.set_pose((4.2, 1.0, math.pi))  # same place, backing into the wall
    out = world.step(Action.BACKWARD, rng)
    assert out.reflex and out.pose[0] == pytest.approx(4.1)
    world.set_pose((4.2, 1.0, 0.0))  # backing away from the wall is fine
    out = world.step(Action.BACKWARD, rng)
    assert not out.reflex and out.pose[0] == pytest.approx(3.7)


def test_reflex_reversal_is_collision_checked(tmp_path: Path) -> None:
    # a room only 0.62 m deep: 1 cm behind the robot, 21 cm ahead
    text = """
[[walls]]
points = [[0, 0], [2, 0], [2, 0.62], [0, 0.62]]
closed = true
[task_area]
points = [[0.5, 0.25], [1.5, 0.25], [1.5, 0.37], [0.5, 0.37]]
"""
    world = World(load_arena(write_arena(tmp_path, text)), NOISE_FREE)
    world.set_pose((1.0, 0.21, math.pi / 2))
    out = world.step(Action.FORWARD, np.random.default_rng(0))
    # forward 1 cm to the 0.20 m reflex distance, then the 0.10 m reversal is cut to the 2 cm
    # that are free behind
    assert out.reflex
    assert out.pose[1] == pytest.approx(0.2, abs=1e-5)
    assert disc_overlap(world.arena, out.pose[0], out.pose[1], 0.2) is None
    assert out.duration_s == pytest.approx((0.01 + 0.02) / 0.2 + 1.0, abs=1e-4)


def test_rotation_reflex_turns_back_10_degrees() -> None:
    world = _lab(NOISE_FREE)
    rng = np.random.default_rng(0)
    # 0.15 m from the right-hand wall; turning right from 60 deg swings the front towards it:
    # the front free run 0.15 / cos(heading) drops below 0.2 m past 41.4 deg
    world.set_pose((4.15, 1.5, math.radians(60)))
    out = world.step(Action.RIGHT, rng)
    assert out.reflex
    assert math.degrees(out.pose[2]) == pytest.approx(40.0 + 10.0)
    assert out.duration_s == pytest.approx((20.0 + 10.0) / 30.0 + 1.0)
    # turning left, away from the wall: no reflex
    world.set_pose((4.15, 1.5, math.radians(60)))
    out = world.step(Action.LEFT, rng)
    assert not out.reflex and math.degrees(out.pose[2]) == pytest.approx(100.0)
    # far from everything the reflex never fires during a turn
    world.set_pose((2.0, 1.7, 0.0))
    assert not any(world.step(Action.LEFT, rng).reflex for _ in range(9))


# ------------------------------------------------------------------------------------------
# Never overlapping


def _drive(world: World, actions: list[int], rng: np.random.Generator) -> None:
    r = world.robot.radius_m
    for a in actions:
        out = world.step(a, rng)
        problem = disc_overlap(world.arena, out.pose[0], out.pose[1], r)
        assert problem is None, problem
        assert out.duration_s >= world.robot.motion.step_overhead_s
        assert -math.pi <= out.pose[2] < math.pi


@settings(max_examples=200, deadline=None)
@given(
    arena=st.sampled_from(sorted(ARENAS)),
    wild=st.booleans(),
    seed=st.integers(0, 2**32 - 1),
    actions=st.lists(st.integers(0, 3), min_size=1, max_size=120),
)
def test_disc_never_overlaps(arena: str, wild: bool, seed: int, actions: list[int]) -> None:
    world = World(ARENAS[arena], WILD if wild else None)
    rng = np.random.default_rng(seed)
    world.set_pose(world.random_pose_near_wall(rng, 0.0, 0.6))
    _drive(world, actions, rng)


@pytest.mark.parametrize("arena", sorted(ARENAS))
def test_long_random_walk_never_overlaps(arena: str) -> None:
    world = World(ARENAS[arena], WILD)
    rng = np.random.default_rng(99)
    world.set_pose(world.random_pose_near_wall(rng, 0.2, 0.4))
    # biased to forward/backward so the robot keeps pressing against walls
    _drive(world, list(rng.choice(4, size=1500, p=[0.4, 0.3, 0.15, 0.15])), rng)


def test_thin_wall_cannot_be_tunnelled(tmp_path: Path) -> None:
    text = """
[[walls]]
points = [[0, 0], [10, 0], [10, 3], [0, 3]]
closed = true
[[walls]]
name = "thin partition"
points = [[5, 0], [5, 3]]
[task_area]
points = [[1, 1], [2, 1], [2, 2], [1, 2]]
"""
    robot = NOISE_FREE.model_copy(
        update={"motion": NOISE_FREE.motion.model_copy(
            update={"forward_m": 3.0, "reflex_distance_m": 0.0, "reflex_back_m": 0.0})}
    )
    world = World(load_arena(write_arena(tmp_path, text)), robot)
    world.set_pose((4.0, 1.5, 0.0))
    out = world.step(Action.FORWARD, np.random.default_rng(0))
    assert out.reflex
    assert out.pose[0] <= 5.0 - 0.2 and out.pose[0] == pytest.approx(4.8, abs=1e-5)


# ------------------------------------------------------------------------------------------
# Poses and queries


def test_set_pose_validation() -> None:
    world = _lab()
    with pytest.raises(InputError, match="does not fit"):
        world.set_pose((0.1, 1.0, 0.0))  # overlapping the left wall
    with pytest.raises(InputError, match="does not fit"):
        world.set_pose((0.25, 0.65, 0.0))  # inside the cabinet
    with pytest.raises(InputError, match="three finite numbers"):
        world.set_pose((1.0, 1.0))
    with pytest.raises(InputError, match="three finite numbers"):
        world.set_pose((1.0, math.nan, 0.0))
    world.set_pose((2.0, 2.0, 3 * math.pi))
    assert world.pose[2] == pytest.approx(-math.pi)
    pose = world.pose
    pose[0] = 99.0  # a copy
    assert world.pose[0] == 2.0


def test_is_free_and_distance() -> None:
    world = _lab()
    assert world.is_free(2.0, 2.0)
    assert not world.is_free(4.35, 2.0)
    assert not world.is_free(0.25, 0.65)  # inside the cabinet: far from its edges but solid
    assert world.distance_to_nearest_wall(4.0, 1.7) == pytest.approx(0.5)
    assert world.distance_to_nearest_wall(0.3, 1.45) == pytest.approx(-0.2)  # bin centre
    assert world.distance_to_nearest_wall(0.25, 0.65) < 0  # inside the cabinet
    assert world.in_exploration_region(2.0, 2.0) and not world.in_exploration_region(5.0, 2.0)


@pytest.mark.parametrize("arena", sorted(ARENAS))
def test_random_pose_near_wall(arena: str) -> None:
    world = World(ARENAS[arena])
    rng = np.random.default_rng(5)
    for _ in range(200):
        x, y, h = world.random_pose_near_wall(rng, 0.5, 1.5)
        assert world.is_free(x, y) and world.in_exploration_region(x, y)
        assert 0.5 <= world.distance_to_nearest_wall(x, y) <= 1.5
        assert disc_overlap(world.arena, x, y, 0.2) is None
        assert -math.pi <= h < math.pi
    # a band below the radius is raised to it
    x, y, _ = world.random_pose_near_wall(rng, 0.0, 0.21)
    assert 0.2 <= world.distance_to_nearest_wall(x, y) <= 0.21
    with pytest.raises(InputError):
        world.random_pose_near_wall(rng, 1.0, 0.5)
    with pytest.raises(InputError, match="radius"):
        world.random_pose_near_wall(rng, 0.0, 0.1)
    with pytest.raises(InputError, match="no free pose"):
        world.random_pose_near_wall(rng, 40.0, 50.0)


@pytest.mark.parametrize("arena", sorted(ARENAS))
def test_random_pose_in_task_area(arena: str) -> None:
    world = World(ARENAS[arena])
    rng = np.random.default_rng(6)
    task = world.arena.task_polygon()
    from world_helpers import inside_polygon

    for _ in range(200):
        x, y, _ = world.random_pose_in_task_area(rng)
        assert world.is_free(x, y) and inside_polygon(x, y, [tuple(p) for p in task])
        assert world.in_task_area(x, y)
    # points on a grid: in_task_area agrees with the oracle
    for x in np.linspace(-1, 8, 37):
        for y in np.linspace(-1, 7, 33):
            assert world.in_task_area(x, y) == inside_polygon(x, y, [tuple(p) for p in task])


def test_task_area_too_small_for_the_robot(tmp_path: Path) -> None:
    text = WIDE_ROOM.replace("[[14, 0.5], [16, 0.5], [16, 2], [14, 2]]",
                             "[[14, 0.05], [16, 0.05], [16, 0.15], [14, 0.15]]")
    with pytest.raises(InputError, match="no place where the robot"):
        World(load_arena(write_arena(tmp_path, text)))


def test_determinism() -> None:
    def run(seed: int) -> tuple[np.ndarray, np.ndarray]:
        world = World("office")
        rng = np.random.default_rng(seed)
        world.set_pose(world.random_pose_near_wall(rng, 0.5, 1.5))
        poses, readings = [], []
        for a in rng.integers(0, 4, 300):
            poses.append(world.step(int(a), rng).pose)
            readings.append(world.sense(rng))
        return np.array(poses), np.array(readings)

    p1, r1 = run(42)
    p2, r2 = run(42)
    p3, _ = run(43)
    np.testing.assert_array_equal(p1, p2)
    np.testing.assert_array_equal(r1, r2)
    assert not np.array_equal(p1, p3)


def test_step_rejects_unknown_actions() -> None:
    world = _lab()
    rng = np.random.default_rng(0)
    for bad in (4, -1, 1.5):
        with pytest.raises(InputError, match="unknown action"):
            world.step(bad, rng)  # type: ignore[arg-type]
    world.step(np.int64(2), rng)


def test_reset_rule_is_usable() -> None:
    world = _lab()
    far = ExplorationConfig().far_from_wall_m
    world.set_pose((2.3, 1.75, 0.0))  # the middle of the room
    assert world.wandered_off(far)
    world.set_pose((3.8, 0.6, 0.0))
    assert not world.wandered_off(far)
