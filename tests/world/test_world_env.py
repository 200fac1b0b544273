"""The Gymnasium environment."""

from __future__ import annotations

import math
import subprocess
import sys
import warnings

import gymnasium
import numpy as np
import pytest
from gymnasium.utils.env_checker import check_env
from world_helpers import NOISE_FREE

from subsymbolic.errors import InputError
from subsymbolic.world import ENV_ID, SonarRobotEnv, World


@pytest.mark.parametrize("arena", ["lab", "office"])
def test_check_env_passes(arena: str) -> None:
    with warnings.catch_warnings(record=True) as caught:
        warnings.simplefilter("always")
        check_env(SonarRobotEnv(arena))
    assert not [w for w in caught if "render" not in str(w.message)], [
        str(w.message) for w in caught
    ]


def test_check_env_through_make() -> None:
    env = gymnasium.make(ENV_ID, render_mode="rgb_array")
    check_env(env.unwrapped)
    assert isinstance(env.unwrapped.world, World)  # type: ignore[attr-defined]
    env.close()


def test_make_works_after_importing_the_package() -> None:
    code = (
        "import gymnasium, subsymbolic\n"
        f"env = gymnasium.make({ENV_ID!r}, arena='office')\n"
        "obs, info = env.reset(seed=1)\n"
        "print(obs.shape, env.unwrapped.world.arena.name)\n"
    )
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True,
                         timeout=240, check=True)
    assert out.stdout.strip() == "(16,) office"


def test_importing_the_package_leaves_gymnasium_unloaded_until_it_is_imported() -> None:
    code = (
        "import sys, subsymbolic, subsymbolic.world\n"
        "print('gymnasium' in sys.modules)\n"
        "import gymnasium\n"
        f"print({ENV_ID!r} in gymnasium.registry)\n"
        f"env = gymnasium.make({ENV_ID!r}, arena='office')\n"
        "print(env.unwrapped.world.arena.name)\n"
    )
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True,
                         timeout=240, check=True)
    assert out.stdout.split() == ["False", "True", "office"]


def test_spaces_and_info() -> None:
    env = SonarRobotEnv("lab")
    assert env.action_space == gymnasium.spaces.Discrete(4)
    assert env.observation_space.shape == (16,) and env.observation_space.dtype == np.float32
    assert float(env.observation_space.high[0]) == 5.0
    obs, info = env.reset(seed=3)
    assert obs.dtype == np.float32 and env.observation_space.contains(obs)
    assert set(info) == {"pose", "reflex", "duration_s", "time_s"}
    x, y, _ = info["pose"]
    assert env.world.is_free(x, y)
    total = 0.0
    for _ in range(20):
        obs, reward, terminated, truncated, info = env.step(env.action_space.sample())
        total += info["duration_s"]
        assert reward == 0.0 and not terminated and not truncated
        assert env.observation_space.contains(obs)
    assert info["time_s"] == pytest.approx(total)


def test_reset_is_seeded_and_places_the_robot() -> None:
    env = SonarRobotEnv("lab")
    a, ia = env.reset(seed=10)
    b, ib = env.reset(seed=10)
    np.testing.assert_array_equal(a, b)
    np.testing.assert_array_equal(ia["pose"], ib["pose"])
    _, info = env.reset(seed=1, options={"pose": (3.0, 1.0, math.pi / 2)})
    np.testing.assert_allclose(info["pose"], [3.0, 1.0, math.pi / 2])
    _, info = env.reset(seed=1, options={"start": "near_wall"})
    d = env.world.distance_to_nearest_wall(info["pose"][0], info["pose"][1])
    assert 0.5 <= d <= 1.5


def test_goal_reward_and_termination() -> None:
    env = SonarRobotEnv("lab", NOISE_FREE, goal_tolerance_m=0.05, goal_tolerance_deg=5.0)
    _, info = env.reset(seed=0, options={"pose": (3.0, 1.0, 0.0), "goal": (3.5, 1.0, 0.0)})
    assert info["goal_distance_m"] == pytest.approx(0.5)
    _, reward, terminated, _, info = env.step(2)  # turning left does not reach the goal
    assert reward == -1.0 and not terminated
    env.step(3)
    _, reward, terminated, _, info = env.step(0)  # forward 0.5 m lands on the goal
    assert terminated and reward == -1.0 and info["goal_distance_m"] == pytest.approx(0.0)


def test_time_limit_truncates() -> None:
    env = SonarRobotEnv("lab", time_limit_s=10.0)
    env.reset(seed=0)
    steps = 0
    truncated = False
    while not truncated:
        _, _, _, truncated, info = env.step(2)
        steps += 1
    assert info["time_s"] >= 10.0 and steps == 5  # about 2.33 s per turn


def test_bad_options_and_arguments() -> None:
    env = SonarRobotEnv("lab")
    with pytest.raises(InputError, match="unknown reset option"):
        env.reset(options={"posture": (1, 2, 3)})
    with pytest.raises(InputError, match="three finite numbers"):
        env.reset(options={"pose": (1.0, 2.0)})
    with pytest.raises(InputError, match=r"^options\.pose: the robot .* does not fit"):
        env.reset(options={"pose": (0.0, 0.0, 0.0)})
    with pytest.raises(InputError, match=r"^options\.pose: pose must be three finite"):
        env.reset(options={"pose": (1.0, 2.0)})
    with pytest.raises(InputError, match="start"):
        SonarRobotEnv("lab", start="anywhere")  # type: ignore[arg-type]
    with pytest.raises(InputError, match="render_mode"):
        SonarRobotEnv("lab", render_mode="human")
    env.reset(seed=0)
    with pytest.raises(InputError, match="invalid action"):
        env.step(7)


def test_render_rgb_array() -> None:
    env = SonarRobotEnv("office", render_mode="rgb_array")
    env.reset(seed=0, options={"goal": (6.0, 1.0, 0.0)})
    env.step(0)
    image = env.render()
    assert image is not None and image.ndim == 3 and image.shape[2] == 3
    assert image.dtype == np.uint8 and image.std() > 0
    assert SonarRobotEnv("lab").render() is None
