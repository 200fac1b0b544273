"""The sensor suite: infrared ring, colour camera, their configuration, appearance and the env.

Expected readings are worked out by hand from the geometry (a wall at a known distance, a coloured
panel straight ahead, an absorbing surface the infrared does not see).
"""

from __future__ import annotations

import math
import warnings
from pathlib import Path
from typing import Any

import numpy as np
import pytest
from gymnasium.utils.env_checker import check_env
from world_helpers import write_arena

from subsymbolic.config import RobotConfig, load_config
from subsymbolic.errors import InputError
from subsymbolic.world import SonarRobotEnv, World, load_arena
from subsymbolic.world import _kernels as kernels
from subsymbolic.world.arena import DEFAULT_COLOUR, arena_from_dict
from subsymbolic.world.sensors import SensorSuite

FULL = ["sonar", "ir", "camera"]


def robot(modalities: list[str] | None = None, **sections: Any) -> RobotConfig:
    """A robot with the given modalities and ``sensors`` sub-sections."""
    tree: dict[str, Any] = {"sensors": {"modalities": modalities or FULL, **sections}}
    return RobotConfig.model_validate(tree)


def room(front: dict[str, Any] | None = None, objects: list[dict[str, Any]] | None = None,
         split_front: bool = False) -> dict[str, Any]:
    """A 4 m x 4 m room; ``front`` gives the look of the wall at x = 4 (a wall of its own)."""
    walls: list[dict[str, Any]] = [
        {"points": [[4, 0], [0, 0], [0, 4], [4, 4]]},
    ]
    pts = [[4, 0], [4, 2], [4, 4]] if split_front else [[4, 0], [4, 4]]
    walls.append({"points": pts, **(front or {})})
    return {
        "walls": walls,
        "objects": objects or [],
        "task_area": {"points": [[1, 1], [3, 1], [3, 3], [1, 3]]},
    }


def world_in(tree: dict[str, Any], modalities: list[str] | None = None) -> World:
    return World(arena_from_dict(tree), robot(modalities))


# ------------------------------------------------------------------------------------------
# Infrared


def test_ir_reads_a_white_wall_at_its_distance() -> None:
    world = world_in(room())
    world.set_pose((3.5, 2.0, 0.0))  # body surface 0.3 m from the wall at x = 4
    ir = world.true_perception()[16:32]
    scale = world.robot.sensors.ir.scale
    assert ir[0] == pytest.approx(0.3 * scale, abs=1e-12)
    # sensors facing away see nothing within 0.8 m: exactly the maximum
    assert ir[8] == 0.8 * scale


def test_ir_apparent_distance_follows_reflectance() -> None:
    # reflectance 1/4 returns a quarter of the light: the wall seems twice as far away
    world = world_in(room(front={"ir_reflectance": 0.25}))
    world.set_pose((3.7, 2.0, 0.0))  # 0.1 m away
    scale = world.robot.sensors.ir.scale
    assert world.true_perception()[16] == pytest.approx(0.2 * scale, abs=1e-12)


def test_ir_does_not_see_an_absorbing_surface() -> None:
    world = world_in(room(front={"ir_reflectance": 0.0}))
    world.set_pose((3.6, 2.0, 0.0))
    p = world.true_perception()
    assert p[16] == 0.8 * world.robot.sensors.ir.scale  # no return at all
    assert p[0] == pytest.approx(0.2, abs=1e-12)        # the sonar still hears the wall


def test_absorbing_object_hides_the_wall_behind_it() -> None:
    post = {"kind": "circle", "centre": [3.9, 2.0], "radius_m": 0.05, "ir_reflectance": 0.0}
    bare = world_in(room())
    bare.set_pose((3.4, 2.0, 0.0))
    scale = bare.robot.sensors.ir.scale
    assert bare.true_perception()[16] == pytest.approx(0.4 * scale, abs=1e-12)
    world = world_in(room(objects=[post]))
    world.set_pose((3.4, 2.0, 0.0))
    # the whole beam (+-3 deg: 0.013 m to either side at the post, 0.25 m ahead) stops on the
    # black post, so the white wall 0.4 m away is not seen: no return
    assert world.true_perception()[16] == 0.8 * scale
    assert world.true_perception()[0] == pytest.approx(0.25, abs=1e-12)  # the sonar hears it


def test_ir_noise_and_clipping() -> None:
    world = world_in(room())
    world.set_pose((3.5, 2.0, 0.0))
    cfg = world.robot.sensors.ir
    readings = np.array([world.sense(np.random.default_rng(k))[16] for k in range(300)])
    assert readings.std() > 0.0
    assert readings.mean() == pytest.approx(0.3 * cfg.scale, abs=0.01 * cfg.scale)
    assert readings.min() >= cfg.min_range_m * cfg.scale
    assert readings.max() <= cfg.max_range_m * cfg.scale


# ------------------------------------------------------------------------------------------
# Camera


def test_camera_sees_the_coloured_panel_ahead_with_distance_shading() -> None:
    world = world_in(room(front={"colour": [1.0, 0.5, 0.0]}))
    world.set_pose((2.0, 2.0, 0.0))
    cam = world.true_perception()[32:]
    assert cam.shape == (24,)
    c = world.robot.sensors.camera
    for k in range(8):
        angle = math.radians(30.0 - (k + 0.5) * 7.5)  # column 0 is the leftmost
        t = 1.8 / math.cos(angle)  # from the camera on the body surface at x = 2.2
        shade = 1.0 / (1.0 + t / c.shading_m)
        np.testing.assert_allclose(cam[3 * k : 3 * k + 3], np.array([1.0, 0.5, 0.0]) * shade
                                   * c.scale, rtol=1e-9, atol=1e-12)


def test_camera_columns_run_left_to_right() -> None:
    # the front wall in two segments: y in 0..2 is blue (right of the robot), 2..4 red (left)
    world = world_in(room(front={"colour": ["#0000ff", "#ff0000"]}, split_front=True))
    world.set_pose((2.0, 2.0, 0.0))
    cam = world.true_perception()[32:].reshape(8, 3)
    assert np.all(cam[:4, 0] > 0) and np.all(cam[:4, 2] == 0)  # left half: red
    assert np.all(cam[4:, 2] > 0) and np.all(cam[4:, 0] == 0)  # right half: blue


def test_camera_reads_black_when_it_sees_nothing() -> None:
    short = robot(camera={"max_range_m": 0.5})
    world = World("lab", short)
    world.set_pose((3.0, 1.0, 0.0))  # 1.3 m from the wall ahead, farther than 0.5 m
    assert np.all(world.true_perception()[32:] == 0.0)
    world.set_pose((4.0, 1.0, 0.0))  # 0.3 m from it: seen
    assert np.all(world.true_perception()[32:] > 0.0)


def test_default_colour_applies() -> None:
    world = world_in(room())
    world.set_pose((2.0, 2.0, 0.0))
    cam = world.true_perception()[32:].reshape(8, 3)
    ratio = cam / np.asarray(DEFAULT_COLOUR)
    np.testing.assert_allclose(ratio[:, 0], ratio[:, 1])
    np.testing.assert_allclose(ratio[:, 0], ratio[:, 2])


# ------------------------------------------------------------------------------------------
# The suite and the random stream


def test_default_suite_is_the_sonar_ring_bit_for_bit() -> None:
    world = World("lab")
    assert world.sensors.names == ("sonar",) and world.n_sensors == 16
    rng_a, rng_b = np.random.default_rng(7), np.random.default_rng(7)
    for pose in [(3.0, 1.0, 0.3), (3.9, 0.6, -2.0), (2.8, 1.7, 1.0)]:
        world.set_pose(pose)
        ours = world.sense(rng_a)
        z = rng_b.standard_normal(16)
        theirs = np.empty(16)
        s = world.sonars
        kernels.sonar_readings(pose[0], pose[1], world.pose[2], s.mount_dir, s.ray_dir,
                         world.geometry.segments, world.geometry.circles, s.params, z, theirs)
        assert np.array_equal(ours, theirs)
    assert rng_a.bit_generator.state == rng_b.bit_generator.state


@pytest.mark.parametrize("modalities", [["sonar"], ["ir"], ["camera"], ["sonar", "camera"], FULL])
def test_sense_draws_one_normal_per_reading(modalities: list[str]) -> None:
    world = World("rich", robot(modalities))
    rng = np.random.default_rng(3)
    p = world.sense(rng)
    ref = np.random.default_rng(3)
    ref.standard_normal(world.n_sensors)
    assert p.shape == (world.n_sensors,)
    assert rng.bit_generator.state == ref.bit_generator.state


def test_layout_names_and_bounds() -> None:
    suite = SensorSuite(robot(["camera", "sonar", "ir"]))
    assert suite.names == ("sonar", "ir", "camera")
    assert suite.size == 16 + 16 + 24
    names = suite.column_names()
    assert names[0] == "r0" and names[16] == "ir0" and names[32:35] == ["cam0_r", "cam0_g",
                                                                        "cam0_b"]
    assert suite.high.tolist() == [5.0] * 56  # every modality spans the sonar's 5 units
    world = World("rich", robot())
    rng = np.random.default_rng(0)
    for _ in range(50):
        world.set_pose(world.random_pose_in_task_area(rng))
        p = world.sense(rng)
        assert np.all(p >= suite.low - 1e-12) and np.all(p <= suite.high + 1e-12)


# ------------------------------------------------------------------------------------------
# Configuration


@pytest.mark.parametrize(
    ("override", "needle"),
    [
        ('robot.sensors.modalities=["sonar", "sonar"]', "listed twice"),
        ('robot.sensors.modalities=["sonar", "lidar"]', "modalities"),
        ("robot.sensors.modalities=[]", "modalities"),
        ("robot.sensors.ir.min_range_m=0.9", "min_range_m must be smaller"),
        ("robot.sensors.ir.count=0", "count"),
        ("robot.sensors.camera.fov_deg=0", "fov_deg"),
        ("robot.sensors.camera.columns=0", "columns"),
        ("robot.sensors.camera.scale=-1", "scale"),
        ("robot.sensors.radar=1", "radar"),
    ],
)
def test_bad_sensor_configuration_is_refused(override: str, needle: str) -> None:
    with pytest.raises(InputError, match=needle):
        load_config(overrides=[override])


def test_default_configuration_is_sonar_only() -> None:
    assert load_config().robot.sensors.modalities == ("sonar",)


# ------------------------------------------------------------------------------------------
# Arena appearance


def test_appearance_defaults_and_per_segment_values() -> None:
    lab = load_arena("lab")
    looks = lab.segment_looks()
    assert looks.shape == (lab.segments().shape[0], 4)
    assert np.all(looks[:, :3] == DEFAULT_COLOUR) and np.all(looks[:, 3] == 1.0)
    tree = room(front={"colour": ["#ff0000", [0, 1, 0]], "ir_reflectance": [0.2, 0.9]},
                split_front=True)
    arena = arena_from_dict(tree)
    front = arena.walls[1].segment_looks()
    np.testing.assert_allclose(front, [[1, 0, 0, 0.2], [0, 1, 0, 0.9]])


@pytest.mark.parametrize(
    ("front", "needle"),
    [
        ({"colour": "red"}, "not '#rrggbb'"),
        ({"colour": "#12345"}, "not '#rrggbb'"),
        ({"colour": [1.5, 0, 0]}, "less than or equal to 1"),
        ({"colour": [0.5, 0.5]}, "colour"),
        ({"colour": ["#ff0000", "#00ff00", "#0000ff"]}, "lists 3 values but the wall has 1"),
        ({"ir_reflectance": -0.1}, "greater than or equal to 0"),
        ({"ir_reflectance": 1.2}, "less than or equal to 1"),
        ({"ir_reflectance": [0.5, 0.5]}, "lists 2 values"),
        ({"ir_reflectance": "shiny"}, "ir_reflectance"),
    ],
)
def test_bad_appearance_is_refused(front: dict[str, Any], needle: str) -> None:
    with pytest.raises(InputError, match=needle) as info:
        arena_from_dict(room(front=front), "mine.toml")
    assert str(info.value).startswith("mine.toml: invalid arena: walls.1")


def test_bad_object_appearance_is_refused() -> None:
    obj = {"kind": "circle", "centre": [0.5, 0.5], "radius_m": 0.2, "colour": [0, 0, 2]}
    with pytest.raises(InputError, match=r"objects\.0\.circle\.colour"):
        arena_from_dict(room(objects=[obj]), "mine.toml")


def test_appearance_in_a_toml_file(tmp_path: Path) -> None:
    path = write_arena(tmp_path, """
[[walls]]
points = [[0, 0], [4, 0], [4, 4], [0, 4]]
closed = true
colour = ["#ff0000", "#00ff00", "#0000ff", "#ffffff"]
ir_reflectance = 0.5
[[objects]]
kind = "polygon"
points = [[0, 0], [0.5, 0], [0.5, 0.5]]
colour = "#808080"
ir_reflectance = 0
[task_area]
points = [[1, 1], [3, 1], [3, 3], [1, 3]]
""")
    arena = load_arena(path)
    looks = arena.segment_looks()
    assert looks.shape == (7, 4)
    np.testing.assert_allclose(looks[3], [1, 1, 1, 0.5])
    np.testing.assert_allclose(looks[4:, 3], 0.0)


def test_rich_arena_shares_the_lab_footprint_and_task_area() -> None:
    lab, rich = load_arena("lab"), load_arena("rich")
    assert rich.bounds() == lab.bounds()
    np.testing.assert_array_equal(rich.task_polygon(), lab.task_polygon())
    assert len(rich.objects) > len(lab.objects)
    looks = rich.segment_looks()
    assert len({tuple(c) for c in looks[:, :3]}) >= 10  # many distinct colours
    assert (looks[:, 3] == 0.0).any() and (looks[:, 3] == 1.0).any()


# ------------------------------------------------------------------------------------------
# Gymnasium


@pytest.mark.parametrize("arena", ["lab", "rich"])
def test_env_with_the_full_suite_passes_check_env(arena: str) -> None:
    env = SonarRobotEnv(arena, robot())
    assert env.observation_space.shape == (56,)
    with warnings.catch_warnings(record=True) as caught:
        warnings.simplefilter("always")
        check_env(env)
    assert not [w for w in caught if "render" not in str(w.message)], [
        str(w.message) for w in caught
    ]
    obs, _ = env.reset(seed=0)
    assert env.observation_space.contains(obs)


def test_env_sensors_option_through_make() -> None:
    import gymnasium

    env = gymnasium.make("subsymbolic/SonarRobot-v0", arena="rich", sensors=["sonar", "camera"])
    assert env.observation_space.shape == (40,)
    obs, _ = env.reset(seed=1)
    assert env.observation_space.contains(obs)
    env.close()
    with pytest.raises(InputError, match="sensors"):
        SonarRobotEnv("lab", sensors=["lidar"])


def test_joined_panels_are_the_same_surfaces() -> None:
    # rich's 32 wall panels are joined into 4 walls for the sonar and the motion: same readings
    # and the same motion as against the panels one by one (to rounding)
    world = World("rich")
    geo = world.geometry
    assert geo.segments.shape[0] < geo.look_segments.shape[0]
    s = world.sonars
    rng = np.random.default_rng(11)
    mp = world._mp
    for _ in range(200):
        x, y, h = world.random_pose_near_wall(rng, 0.2, 1.5)
        joined, panels = np.empty(16), np.empty(16)
        for segs, out in ((geo.segments, joined), (geo.look_segments, panels)):
            kernels.sonar_readings(x, y, h, s.mount_dir, s.ray_dir, segs, geo.circles, s.params,
                             np.zeros(0), out)
        np.testing.assert_allclose(joined, panels, rtol=0, atol=1e-9)
        a, z = int(rng.integers(4)), rng.standard_normal(3)
        one = kernels.step_kernel(x, y, h, a, z, mp, geo.segments, geo.circles, geo.poly_xy,
                            geo.poly_start)
        two = kernels.step_kernel(x, y, h, a, z, mp, geo.look_segments, geo.circles, geo.poly_xy,
                            geo.poly_start)
        np.testing.assert_allclose(one[:4], two[:4], rtol=0, atol=1e-9)
        assert one[4] == two[4]


def test_lab_walls_are_not_joined() -> None:
    geo = World("lab").geometry
    assert np.array_equal(geo.segments, geo.look_segments)
