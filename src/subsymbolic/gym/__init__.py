"""The method on Gymnasium environments (floor 7: beside the model and the agent).

The paper's pipeline does not need the sonar world: it needs perception-action-perception
triples. This package gathers them from any Gymnasium environment, so the same map, action-links,
RBF predictors and planners run on a simulator, on a benchmark or on a real robot wrapped as a
Gymnasium environment:

* :mod:`~subsymbolic.gym.spec` -- :class:`EnvSpec` (id, ``make`` arguments, wrappers, the entry
  of a Dict observation, the action subset) and the :class:`GymEnv` it makes (flat float
  observations, dataset action ids -- any number of them --, the environment's action names
  and step limit);
* :mod:`~subsymbolic.gym.scaling` -- :class:`ObservationScaling` (min-max to [0, 1]);
* :mod:`~subsymbolic.gym.explore` -- :func:`explore_env` (random actions into an
  :class:`~subsymbolic.experience.Experience`), :func:`train_env_model` (one RBF network per
  action, where :func:`rbf_shortfall` finds enough triples), :func:`dataset_env`;
* :mod:`~subsymbolic.gym.goals` -- :class:`GoalSpec`: goal perceptions (an observation, a pose,
  Minigrid's cell before the goal);
* :mod:`~subsymbolic.gym.oracle` -- the shortest path over a true state where one is exposed
  (Minigrid), and why there is none elsewhere;
* :mod:`~subsymbolic.gym.episodes` -- :func:`run_env_episode` (the environment's own success
  beside the map-unit criterion) and :func:`compare_with_random`.

Examples
--------
>>> from subsymbolic.gym import explore_env
>>> explore_env("MountainCar-v0", 20, seed=1).metadata["n_actions"]
3
"""

from __future__ import annotations

from subsymbolic.gym.episodes import (
    SUCCESS_RULES,
    EnvComparison,
    EnvEpisode,
    compare_with_random,
    default_success_rule,
    env_success,
    run_env_episode,
)
from subsymbolic.gym.explore import (
    action_names_of,
    as_spec,
    dataset_env,
    explore_env,
    rbf_shortfall,
    reading_unit,
    train_env_model,
)
from subsymbolic.gym.goals import GOAL_KINDS, GoalSpec
from subsymbolic.gym.oracle import has_oracle, minigrid_shortest_path, oracle_reason
from subsymbolic.gym.scaling import ObservationScaling
from subsymbolic.gym.spec import (
    DEFAULT_EPISODE_STEPS,
    SONAR_ENV_ID,
    EnvSpec,
    GymEnv,
    parse_action_subset,
)

__all__ = [
    "DEFAULT_EPISODE_STEPS",
    "GOAL_KINDS",
    "SONAR_ENV_ID",
    "SUCCESS_RULES",
    "EnvComparison",
    "EnvEpisode",
    "EnvSpec",
    "GoalSpec",
    "GymEnv",
    "ObservationScaling",
    "action_names_of",
    "as_spec",
    "compare_with_random",
    "dataset_env",
    "default_success_rule",
    "env_success",
    "explore_env",
    "has_oracle",
    "minigrid_shortest_path",
    "oracle_reason",
    "parse_action_subset",
    "rbf_shortfall",
    "reading_unit",
    "run_env_episode",
    "train_env_model",
]
