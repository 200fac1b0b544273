"""The method on Gymnasium environments: exploration, training, planning against random actions."""

from __future__ import annotations

import json
import math
from pathlib import Path

import numpy as np
import pytest

from cli_helpers import invoke_bad, invoke_ok
from subsymbolic.config import load_config
from subsymbolic.errors import InputError
from subsymbolic.exploration import Experience
from subsymbolic.gym import (
    SONAR_ENV_ID,
    EnvSpec,
    ObservationScaling,
    compare_with_random,
    dataset_env,
    explore_env,
    train_env_model,
)

SMALL_MAP = ["som.rows=10", "som.cols=10", "som.radius_start=5", "som.epochs=20",
             "som.learning_rate_step=0.05"]


#: The README's demonstration: 2823 random actions (the paper's number), a 15x15 map.
DEMO_MAP = ["som.rows=15", "som.cols=15", "som.radius_start=7.5"]
#: At rest at about the highest position the random exploration reaches (-0.24): only a swing
#: gets there.
DEMO_GOAL = [-0.25, 0.0]


@pytest.fixture(scope="module")
def car_model():  # type: ignore[no-untyped-def]
    """MountainCar-v0 as in the README's demonstration (an RBF network for each of its three
    actions)."""
    exp = explore_env("MountainCar-v0", 2823, seed=20031)
    return train_env_model(exp, load_config(overrides=DEMO_MAP))


def test_exploration_records_episodes_scaled_and_reproducibly() -> None:
    a = explore_env("MountainCar-v0", 450, seed=3)
    b = explore_env("MountainCar-v0", 450, seed=3)
    c = explore_env("MountainCar-v0", 450, seed=4)
    assert a.n_samples == 450 and a.n_sensors == 2
    assert np.array_equal(a.before, b.before) and np.array_equal(a.action, b.action)
    assert not np.array_equal(a.before, c.before)
    meta = a.metadata
    assert meta["env_id"] == "MountainCar-v0" and meta["n_actions"] == 3
    assert meta["action_names"] == ["push left", "no push", "push right"]
    assert meta["reading_unit"] == "" and meta["env_step_limit"] == 200
    assert set(np.unique(a.action).tolist()) == {0, 1, 2}
    # MountainCar truncates at 200 steps: resets before steps 200 and 400
    assert np.flatnonzero(a.reset).tolist() == [200, 400] and meta["episodes"] == 3
    # chained where no reset happened, scaled to [0, 1] over the exploration
    chained = ~a.reset[1:]
    assert np.array_equal(a.after[:-1][chained], a.before[1:][chained])
    both = np.concatenate([a.before, a.after])
    assert both.min(axis=0) == pytest.approx([0, 0]) and both.max(axis=0) == pytest.approx([1, 1])
    assert not meta["poses_known"] and np.all(a.pose_before == 0)
    spec, scaling = dataset_env(a)
    assert spec == EnvSpec("MountainCar-v0")
    raw = scaling.apply([-0.5, 0.0])
    assert np.all(np.isfinite(raw)) and raw.shape == (2,)


def test_dataset_round_trip_keeps_the_environment(tmp_path: Path) -> None:
    exp = explore_env("CartPole-v1", 60, seed=1)
    loaded = Experience.load(exp.save(tmp_path / "cart.npz"))
    assert dataset_env(loaded)[0].env_id == "CartPole-v1"
    assert ObservationScaling.from_metadata(loaded.metadata["scaling"]) == dataset_env(exp)[1]


@pytest.mark.parametrize(
    ("env_id", "problem"),
    [
        ("NoSuchEnv-v0", "cannot make Gymnasium environment"),
        ("Pendulum-v1", "needs Discrete(n)"),
        ("Blackjack-v1", "needs a Box (any shape) or Discrete(n)"),
    ],
)
def test_unusable_environments_are_refused(env_id: str, problem: str) -> None:
    with pytest.raises(InputError, match=problem.replace("(", r"\(").replace(")", r"\)")):
        EnvSpec(env_id).make()


def test_a_planner_against_random_actions_on_the_same_episodes(car_model) -> None:  # type: ignore[no-untyped-def]
    assert car_model.predictor is not None and car_model.predictor.n_actions_ == 3
    assert car_model.links.n_actions == 3
    result = compare_with_random(car_model, "counted", DEMO_GOAL, episodes=6, seed=2)
    s = result.summary()
    assert s["episodes"] == 6 and len(result.random) == 6
    for mine, rand in zip(result.episodes, result.random, strict=True):
        assert mine.start_unit == rand.start_unit  # the same start states
        assert mine.goal_unit == rand.goal_unit
        assert mine.policy == "counted" and rand.policy == "random"
        assert mine.actions == len(mine.actions_taken) <= 200
        assert mine.goal_unit_reached == (mine.reason == "goal-unit")
        assert not mine.success  # the flag (0.5) is not reached on the way to -0.25
    again = compare_with_random(car_model, "counted", DEMO_GOAL, episodes=6, seed=2)
    assert again.to_dict() == result.to_dict()
    # MountainCar needs a swing to get there: planning over the counted links beats random actions
    assert s["planner_goal_unit_pct"] > s["random_goal_unit_pct"]
    rbf = compare_with_random(car_model, "rbf", DEMO_GOAL, episodes=2, seed=2)
    assert [e.policy for e in rbf.episodes] == ["rbf", "rbf"]
    assert all(a in (0, 1, 2) for e in rbf.episodes for a in e.actions_taken)
    with pytest.raises(InputError, match="2 finite numbers"):
        compare_with_random(car_model, "counted", [0.0, 0.0, 0.0], episodes=1)


def test_sonar_robot_through_gymnasium_with_goal_poses(tiny_config) -> None:  # type: ignore[no-untyped-def]
    exp = explore_env(SONAR_ENV_ID, 400, seed=2, env_kwargs={"time_limit_s": 40.0})
    assert exp.metadata["poses_known"] and np.any(exp.pose_before != 0)
    assert exp.n_sensors == 16 and dataset_env(exp)[1] == ObservationScaling.identity(16)
    assert exp.metadata["reading_unit"] == "m"
    assert float(exp.before.max()) > 1.0  # ranges in metres, as the paper's map takes them
    model = train_env_model(exp, tiny_config)
    assert model.predictor is not None  # four actions: the RBF networks are trained
    result = compare_with_random(
        model, "neighbourhood", goal_pose=(3.4, 1.5, math.radians(30)),
        start_pose=(3.0, 1.0, 0.0), episodes=2, seed=0,
    )
    for ep in (*result.episodes, *result.random):
        assert ep.reason in ("goal-unit", "env-success", "no-plan", "env-truncated", "step-limit")
        assert ep.start_unit == result.episodes[0].start_unit


def test_command_line_explore_train_plan(tmp_path: Path) -> None:
    data, model, out = tmp_path / "car.npz", tmp_path / "model", tmp_path / "cmp.json"
    invoke_ok(["explore", "--env", "MountainCar-v0", "--steps", "800", "--seed", "1", "-o",
               str(data)])
    sets = [a for o in SMALL_MAP for a in ("--set", o)]
    text = invoke_ok(["train", str(data), "--env", "MountainCar-v0", "-o", str(model), *sets])
    assert "without the RBF predictors" in text
    assert "(scaled readings)" in text and "error 0." in text  # no metres for unitless readings
    text = invoke_ok(["plan", str(model), "--env", "MountainCar-v0", "--goal=-0.3,0",
                      "--planner", "counted", "--episodes", "3", "--json", str(out)])
    assert "counted: reached the goal unit in" in text and "random actions: reached" in text
    assert "reached the environment's own goal in" in text and "0 and 0" not in text
    saved = json.loads(out.read_text())
    assert saved["episodes"] == 3 and len(saved["random_episodes"]) == 3
    invoke_bad(["plan", str(model), "--env", "CartPole-v1", "--goal", "0,0,0,0"],
               "--env", "trained on 'MountainCar-v0'")
    invoke_bad(["plan", str(model), "--env", "MountainCar-v0", "--goal", "1,x"], "--goal")
    invoke_bad(["plan", str(model), "--env", "MountainCar-v0", "--goal", "0,0", "--start",
                "1,1,0"], "--start", "no pose")
    invoke_bad(["explore", "--env", "MountainCar-v0", "--arena", "lab", "-o",
                str(tmp_path / "x.npz")], "--arena", "not both")
    invoke_bad(["train", str(data), "--env", "CartPole-v1", "-o", str(tmp_path / "m2")],
               "gathered from 'MountainCar-v0'")
    invoke_bad(["explore", "--env", "Pendulum-v1", "-o", str(tmp_path / "p.npz")],
               "--env", "Discrete(n)")
    invoke_bad(["plan", str(model), "--env", "MountainCar-v0", "--goal=0,0", "--plot",
                str(tmp_path / "p.png")], "--plot", "not used with --env")
    paper = tmp_path / "paper.npz"
    invoke_ok(["explore", "--steps", "30", "-o", str(paper)])
    invoke_bad(["train", str(paper), "--env", "MountainCar-v0", "-o", str(tmp_path / "m3")],
               str(paper), "not gathered from a Gymnasium environment")
    assert not (tmp_path / "m3").exists() and not (tmp_path / "p.png").exists()
    assert not (tmp_path / "x.npz").exists() and not (tmp_path / "p.npz").exists()
