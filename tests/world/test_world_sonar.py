"""Sonar model: ranges, known geometry, incidence loss, noise, agreement with an oracle."""

from __future__ import annotations

import math
from pathlib import Path

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st
from world_helpers import NOISE_FREE, WIDE_ROOM, oracle_ranges, write_arena

from subsymbolic.config import RobotConfig, SonarConfig
from subsymbolic.world import World, load_arena

LAB = World(load_arena("lab"))
OFFICE = World(load_arena("office"))


@pytest.fixture
def wide(tmp_path: Path) -> World:
    return World(load_arena(write_arena(tmp_path, WIDE_ROOM)), NOISE_FREE)


def test_ring_layout() -> None:
    ring = LAB.sonars
    assert LAB.n_sonars == 16
    np.testing.assert_allclose(np.degrees(ring.mount_rad), np.arange(16) * 22.5)
    assert ring.ray_offsets_rad.shape == (7,)
    np.testing.assert_allclose(np.degrees(ring.ray_offsets_rad[[0, -1]]), [-12.5, 12.5])


def test_facing_a_wall_reads_distance_from_body_surface(wide: World) -> None:
    # centre 1.0 m above the bottom wall, facing it: the body surface is 0.8 m from it
    wide.set_pose((15.0, 1.0, -math.pi / 2))
    r = wide.true_ranges()
    assert r[0] == pytest.approx(0.8, abs=1e-12)
    # pointing up, sideways and back: nothing within the 5 m maximum range
    assert r[4] == r[8] == r[12] == 5.0
    # sonar 1 at -67.5 deg: its cone's nearest ray is 10 deg off the wall normal
    origin_height = 1.0 - 0.2 * math.sin(math.radians(67.5))
    assert r[1] == pytest.approx(origin_height / math.cos(math.radians(10.0)), abs=1e-12)


def test_known_distances_in_lab() -> None:
    world = World(load_arena("lab"), NOISE_FREE)
    world.set_pose((3.5, 1.0, 0.0))
    r = world.true_ranges()
    assert r[0] == pytest.approx(4.5 - 3.5 - 0.2)  # right-hand wall
    assert r[4] == pytest.approx(3.5 - 1.0 - 0.2)  # top wall
    assert r[12] == pytest.approx(1.0 - 0.2)  # bottom wall


def test_steep_incidence_loses_the_echo(tmp_path: Path) -> None:
    path = write_arena(tmp_path, WIDE_ROOM)
    # sonar 0's axis 75 deg from the bottom wall's normal: all rays 62.5..87.5 deg, beyond 60
    pose = (15.0, 1.0, math.radians(-15.0))
    strict = World(load_arena(path), NOISE_FREE)
    strict.set_pose(pose)
    assert strict.true_ranges()[0] == 5.0
    lenient_cfg = NOISE_FREE.model_copy(
        update={"sonar": NOISE_FREE.sonar.model_copy(update={"max_incidence_deg": 89.0})}
    )
    lenient = World(load_arena(path), lenient_cfg)
    lenient.set_pose(pose)
    # now the steepest-but-nearest ray (27.5 deg below horizontal) returns an echo
    origin_height = 1.0 - 0.2 * math.sin(math.radians(15.0))
    expected = origin_height / math.sin(math.radians(27.5))
    assert lenient.true_ranges()[0] == pytest.approx(expected, abs=1e-9)


def test_min_range_clips_close_echoes(wide: World) -> None:
    wide.set_pose((15.0, 0.25, -math.pi / 2))  # body surface 5 cm from the wall
    r = wide.true_ranges()
    assert r[0] == pytest.approx(0.15)
    assert wide.sense(np.random.default_rng(0))[0] == pytest.approx(0.15)


@settings(max_examples=60, deadline=None)
@given(seed=st.integers(0, 2**32 - 1), office=st.booleans())
def test_readings_within_range(seed: int, office: bool) -> None:
    world = OFFICE if office else LAB
    rng = np.random.default_rng(seed)
    world.set_pose(world.random_pose_near_wall(rng, 0.0, 3.0))
    cfg = world.robot.sonar
    for r in (world.sense(rng), world.true_ranges()):
        assert r.shape == (16,) and r.dtype == np.float64
        assert np.all(r >= cfg.min_range_m) and np.all(r <= cfg.max_range_m)


@settings(max_examples=40, deadline=None)
@given(seed=st.integers(0, 2**32 - 1), office=st.booleans())
def test_kernel_matches_brute_force_oracle(seed: int, office: bool) -> None:
    world = OFFICE if office else LAB
    rng = np.random.default_rng(seed)
    pose = world.random_pose_near_wall(rng, 0.0, 3.0)
    world.set_pose(pose)
    np.testing.assert_allclose(
        world.true_ranges(), oracle_ranges(world.arena, world.robot, pose), atol=1e-9
    )


def test_oracle_agreement_with_other_ring_shapes() -> None:
    cfg = RobotConfig(sonar=SonarConfig(count=8, rays_per_cone=1, cone_width_deg=40.0))
    world = World(load_arena("office"), cfg)
    rng = np.random.default_rng(3)
    for _ in range(20):
        pose = world.random_pose_near_wall(rng, 0.0, 2.0)
        world.set_pose(pose)
        np.testing.assert_allclose(world.true_ranges(), oracle_ranges(world.arena, cfg, pose),
                                   atol=1e-9)
    assert world.true_ranges().shape == (8,)


def test_noise_statistics(wide: World) -> None:
    world = World(wide.arena)  # default noise: sd 0.01 m + 1 % of the range
    world.set_pose((15.0, 1.2, -math.pi / 2))
    true = world.true_ranges()[0]
    assert true == pytest.approx(1.0)
    rng = np.random.default_rng(7)
    samples = np.array([world.sense(rng)[0] for _ in range(4000)])
    assert samples.mean() == pytest.approx(true, abs=0.002)
    assert samples.std() == pytest.approx(0.01 + 0.01 * true, rel=0.08)
    # no-echo sonars read exactly the maximum range, without noise
    assert np.all([world.sense(rng)[8] == 5.0 for _ in range(50)])


def test_sense_uses_only_the_given_generator() -> None:
    LAB.set_pose((3.0, 1.0, 0.3))
    a = LAB.sense(np.random.default_rng(11))
    b = LAB.sense(np.random.default_rng(11))
    c = LAB.sense(np.random.default_rng(12))
    np.testing.assert_array_equal(a, b)
    assert not np.array_equal(a, c)
