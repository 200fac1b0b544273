"""Gymnasium environments as they come: wrappers, Dict observations, action subsets, names,
the environment's own success, goal perceptions and the shortest-path oracle (Minigrid)."""

from __future__ import annotations

import numpy as np
import pytest

from subsymbolic.config import load_config
from subsymbolic.errors import InputError
from subsymbolic.gym import (
    EnvSpec,
    GoalSpec,
    env_success,
    explore_env,
    minigrid_shortest_path,
    oracle_reason,
    rbf_shortfall,
    run_env_episode,
    train_env_model,
)
from subsymbolic.gym.scaling import ObservationScaling
from subsymbolic.planning import RbfPlanner

pytest.importorskip("minigrid")

IMG = ("minigrid.wrappers:ImgObsWrapper",)
EMPTY5 = EnvSpec("MiniGrid-Empty-5x5-v0", wrappers=IMG, actions=(0, 1, 2))


def test_minigrid_through_a_wrapper_with_three_of_its_seven_actions() -> None:
    with EMPTY5.make() as env:
        assert env.action_names == ("left", "right", "forward")
        assert env.obs_dim == 7 * 7 * 3 and env.step_limit == 100
        obs, _ = env.reset(0)
        assert obs.shape == (147,) and obs.dtype == np.float64
        obs2, _, _, _, _ = env.step(2)  # dataset id 2 is the environment's forward (2)
        assert not np.array_equal(obs, obs2)
    exp = explore_env(EMPTY5, 120, seed=1)
    meta = exp.metadata
    assert meta["action_names"] == ["left", "right", "forward"] and meta["env_actions"] == [0, 1, 2]
    assert set(np.unique(exp.action).tolist()) == {0, 1, 2}
    assert EnvSpec.from_metadata(meta) == EMPTY5


def test_all_seven_minigrid_actions_get_a_network_each_and_the_rbf_planner_runs() -> None:
    spec = EnvSpec("MiniGrid-Empty-5x5-v0", wrappers=IMG)  # every action of its Discrete(7)
    names = ("left", "right", "forward", "pickup", "drop", "toggle", "done")
    with spec.make() as env:
        assert env.n_actions == 7 and env.action_names == names
    exp = explore_env(spec, 700, seed=4)
    assert exp.n_actions == 7 and exp.action_names == names
    assert exp.metadata["env_actions"] is None and set(exp.action.tolist()) == set(range(7))
    cfg = load_config(overrides=["som.rows=6", "som.cols=6", "som.radius_start=3",
                                 "som.epochs=10", "rbf.hidden_forward=6",
                                 "rbf.max_iterations=60"])
    assert rbf_shortfall(exp, cfg) is None
    assert "fewer than its network's 250 hidden units" in str(rbf_shortfall(exp, load_config()))
    model = train_env_model(exp, cfg, seed=4)
    assert model.predictor is not None and model.predictor.n_actions_ == 7
    assert model.links.n_actions == 7
    assert [row["action"] for row in model.summary()["rbf"]] == list(names)
    planner = model.planner("rbf")
    assert isinstance(planner, RbfPlanner) and planner.guess_sources_.shape == (36, 7)
    scaling = ObservationScaling.from_metadata(exp.metadata["scaling"])
    with spec.make() as env:
        ep = run_env_episode(env, model.som, planner, scaling, GoalSpec.parse("minigrid"),
                             np.random.default_rng(0), env_seed=5, max_actions=30,
                             goal_action=2, with_optimal=True)
    assert ep.policy == "rbf" and ep.actions <= 30 and ep.plans >= 1
    assert all(0 <= a < 7 for a in ep.actions_taken)


def test_a_subset_maps_dataset_ids_onto_the_environments_actions() -> None:
    spec = EnvSpec("MiniGrid-Empty-5x5-v0", wrappers=IMG, actions=(2, 1))
    with spec.make() as env:
        assert env.action_names == ("forward", "right") and env.env_actions == (2, 1)
        env.reset(0)
        env.step(1)  # "right": the agent turns from east to south
        assert int(env.unwrapped.agent_dir) == 1


def test_dict_observations_take_an_entry_or_a_flattening_wrapper() -> None:
    with EnvSpec("MiniGrid-Empty-5x5-v0", obs_key="image", actions=(0, 1, 2)).make() as env:
        assert env.obs_dim == 147
    with pytest.raises(InputError, match=r"Dict observations .*--obs-key") as info:
        EnvSpec("MiniGrid-Empty-5x5-v0", actions=(0, 1, 2)).make()
    assert "\n" not in info.value.message
    with pytest.raises(InputError, match="have no 'colour'"):
        EnvSpec("MiniGrid-Empty-5x5-v0", obs_key="colour", actions=(0, 1)).make()


@pytest.mark.parametrize(
    ("spec", "problem"),
    [
        (EnvSpec("MiniGrid-Empty-5x5-v0", wrappers=IMG, actions=(2,)), "at least two actions"),
        (EnvSpec("MiniGrid-Empty-5x5-v0", wrappers=IMG, actions=(0, 9)), "9 is not one"),
        (EnvSpec("MountainCar-v0", wrappers=("nosuchmodule:Wrap",)), "cannot import"),
        (EnvSpec("MountainCar-v0", wrappers=("gymnasium.wrappers",)), "module:Class"),
        (EnvSpec("MountainCar-v0", wrappers=("gymnasium.wrappers:NoSuch",)), "has no"),
        (EnvSpec("MountainCar-v0", obs_key="image"), "not a Dict"),
    ],
)
def test_unusable_settings_are_refused_in_one_line(spec: EnvSpec, problem: str) -> None:
    with pytest.raises(InputError, match=problem) as info:
        spec.make()
    assert "\n" not in info.value.message


def test_discrete_observations_become_one_hot() -> None:
    with EnvSpec("FrozenLake-v1").make() as env:
        obs, _ = env.reset(0)
        assert env.obs_dim == 16 and obs.sum() == 1 and obs[0] == 1
        assert env.action_names == ("action 0", "action 1", "action 2", "action 3")


def test_the_oracle_takes_a_shortest_path_and_the_goal_perception_faces_the_goal() -> None:
    with EMPTY5.make() as env:
        env.reset(3)
        base = env.unwrapped
        path = minigrid_shortest_path(env)
        assert path is not None and len(path) == 5  # 2 forward, turn, 2 forward (into the goal)
        goal = GoalSpec.parse("minigrid").episode_observation(env)
        assert (int(base.agent_pos[0]), int(base.agent_pos[1])) == (1, 1)  # put back
        for a in path[:-1]:
            obs, *_ = env.step(a)
        assert np.array_equal(obs, goal)  # the oracle's last perception is the goal's
        _, reward, terminated, _, info = env.step(path[-1])
        assert terminated and reward > 0 and env_success("auto", terminated, reward, info)
        assert minigrid_shortest_path(env) == []
    with EnvSpec("MountainCar-v0").make() as car:
        assert "no oracle" in str(oracle_reason(car))
    with EnvSpec("subsymbolic/SonarRobot-v0").make() as robot:
        assert "noisy" in str(oracle_reason(robot))


def test_success_is_the_environments_and_the_goal_unit_is_recorded_beside_it() -> None:
    exp = explore_env(EMPTY5, 300, seed=2)
    model = train_env_model(exp, load_config(overrides=["som.rows=6", "som.cols=6",
                                                        "som.radius_start=3",
                                                        "som.epochs=10"]), seed=2)
    scaling = ObservationScaling.from_metadata(exp.metadata["scaling"])
    goal = GoalSpec.parse("minigrid")
    with EMPTY5.make() as env:
        oracle = run_env_episode(env, model.som, "oracle", scaling, goal,
                                 np.random.default_rng(0), env_seed=5, max_actions=100,
                                 goal_action=2, with_optimal=True)
        assert oracle.success and oracle.reason == "env-success" and oracle.spl == 1.0
        assert oracle.goal_unit_reached and oracle.goal_unit_step == oracle.actions - 1
        walk = run_env_episode(env, model.som, None, scaling, goal, np.random.default_rng(0),
                               env_seed=5, max_actions=3, with_optimal=True)
        assert walk.reason == "step-limit" and walk.actions == 3
        assert walk.spl == 0.0 and walk.optimal == oracle.optimal
        plan = run_env_episode(env, model.som, model.planner("counted"), scaling, goal,
                               np.random.default_rng(0), env_seed=5, max_actions=100,
                               goal_action=2, with_optimal=True)
        assert plan.policy == "counted" and plan.actions <= 100
        assert plan.success == (plan.reason == "env-success")
        assert all(a in (0, 1, 2) for a in plan.actions_taken)


def test_success_rules() -> None:
    assert env_success("auto", False, 0.0, {"is_success": True})
    assert not env_success("auto", True, 1.0, {"is_success": False})
    assert env_success("positive-reward", True, 0.5, {})
    assert not env_success("positive-reward", True, -1.0, {})
    with pytest.raises(InputError, match="unknown success rule"):
        env_success("often", True, 1.0, {})


def test_goal_specs_parse_and_refuse_in_one_line() -> None:
    assert GoalSpec.parse("pose:3.8,1.5,270").reset_options() == {
        "goal": (3.8, 1.5, pytest.approx(np.radians(270)))}
    assert str(GoalSpec.parse("obs:-1,0,1")) == "obs:-1,0,1"
    for bad in ("nowhere", "pose:1,2", "obs:1,x", "obs:nan"):
        with pytest.raises(InputError):
            GoalSpec.parse(bad)
    with EnvSpec("MountainCar-v0").make() as car, pytest.raises(InputError, match="2 finite"):
        GoalSpec.parse("obs:1,2,3").fixed_observation(car, 0)
