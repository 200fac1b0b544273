"""Episodes of a planner, of random actions and of the oracle in a Gymnasium environment.

:func:`run_env_episode` perceives, plans between map units, executes the first action and repeats.
Two criteria are recorded side by side:

* the **environment's own success** (:func:`env_success`, by a stated rule: ``terminated`` with a
  positive reward -- Minigrid --, ``info["is_success"]``, or any termination where the
  environment only terminates at its goal -- MountainCar, Acrobot, the sonar robot with a goal);
* the **paper's criterion**: the observation's map unit is the goal perception's
  (``goal_unit_reached``, with the step it first happened) -- under perceptual aliasing that is
  not the same as being there.

With ``stop_at_goal_unit`` (``subsymbolic plan --env``) an episode ends at the goal unit as in the
paper; otherwise (``subsymbolic benchmark``) it runs until the environment ends it or the step
limit, and at the goal unit the planner takes the goal's completing action where one is known
(Minigrid's ``forward`` into the goal tile) -- once per arrival: if it leaves the agent on the goal
unit (an aliased perception facing a wall), a random action follows -- and a random one
otherwise. A planner without a plan
ends its episode (``no-plan``), as in the paper.

:func:`compare_with_random` runs a planner and random actions on the same episodes.
"""

from __future__ import annotations

import math
from collections.abc import Mapping, Sequence
from dataclasses import asdict, dataclass, field
from typing import Any, Literal

import numpy as np
from numpy.typing import ArrayLike, NDArray

from subsymbolic.errors import InputError
from subsymbolic.gym.explore import dataset_env
from subsymbolic.gym.goals import GoalSpec
from subsymbolic.gym.oracle import minigrid_shortest_path
from subsymbolic.gym.scaling import ObservationScaling
from subsymbolic.gym.spec import SONAR_ENV_ID, EnvSpec, GymEnv
from subsymbolic.seeding import episode_env_seed, episode_rng

__all__ = [
    "SUCCESS_RULES",
    "EnvComparison",
    "EnvEpisode",
    "compare_with_random",
    "default_success_rule",
    "env_success",
    "run_env_episode",
]

SuccessRule = Literal["auto", "positive-reward", "terminated", "is-success"]
#: How an environment says its goal was reached.
SUCCESS_RULES: tuple[str, ...] = ("auto", "positive-reward", "terminated", "is-success")

#: Environments that terminate only at their goal (their reward is negative at every step).
_TERMINATE_AT_GOAL = ("MountainCar-", "Acrobot-", SONAR_ENV_ID)


def default_success_rule(env_id: str) -> SuccessRule:
    """The rule for ``env_id``: ``terminated`` for environments that end only at their goal
    (MountainCar, Acrobot, the sonar robot with a goal pose), else ``auto``.

    Examples
    --------
    >>> default_success_rule("MountainCar-v0"), default_success_rule("MiniGrid-Empty-8x8-v0")
    ('terminated', 'auto')
    """
    return "terminated" if env_id.startswith(_TERMINATE_AT_GOAL) else "auto"


def env_success(rule: str, terminated: bool, reward: float, info: Mapping[str, Any]) -> bool:
    """Whether a step reached the environment's goal, by ``rule``.

    ``auto``: ``info["is_success"]`` where the environment reports it, else terminated with a
    positive reward.

    Examples
    --------
    >>> env_success("auto", True, 0.82, {}), env_success("auto", True, 0.0, {})
    (True, False)
    >>> env_success("terminated", True, -1.0, {}), env_success("is-success", False, 0, {})
    (True, False)
    """
    if rule == "terminated":
        return bool(terminated)
    if rule == "positive-reward":
        return bool(terminated) and reward > 0
    if rule == "is-success":
        return bool(info.get("is_success", False))
    if rule != "auto":
        raise InputError(f"unknown success rule {rule!r}; choose one of {SUCCESS_RULES}",
                         "--success")
    if "is_success" in info:
        return bool(info["is_success"])
    return bool(terminated) and reward > 0


@dataclass
class EnvEpisode:
    """One episode of a planner, of random actions or of the oracle.

    ``reason`` is ``env-success``, ``env-terminated`` (ended without its goal),
    ``env-truncated`` (the environment's step or time limit), ``step-limit`` (ours),
    ``no-plan`` or ``goal-unit`` (stopped at the goal unit, ``stop_at_goal_unit``).
    ``optimal`` is the shortest episode length where the oracle knows it.
    """

    policy: str
    success: bool
    goal_unit_reached: bool
    goal_unit_step: int
    reason: str
    actions: int
    optimal: int | None = None
    reward: float = 0.0
    plans: int = 0
    guesses: int = 0
    start_unit: int = -1
    goal_unit: int = -1
    actions_taken: list[int] = field(default_factory=list)

    @property
    def spl(self) -> float | None:
        """Success weighted by path length: ``success * optimal / max(actions, optimal)``
        (Anderson et al. 2018); ``None`` where the optimal length is unknown."""
        if self.optimal is None:
            return None
        if not self.success:
            return 0.0
        return self.optimal / max(self.actions, self.optimal, 1)

    def to_dict(self) -> dict[str, Any]:
        """A JSON-able dict (with ``spl``)."""
        return {**asdict(self), "spl": self.spl}


def run_env_episode(
    genv: GymEnv,
    som: Any,
    policy: Any,
    scaling: ObservationScaling,
    goal: ArrayLike | GoalSpec,
    rng: np.random.Generator,
    *,
    env_seed: int,
    max_actions: int,
    reset_options: Mapping[str, Any] | None = None,
    success_rule: str = "auto",
    stop_at_goal_unit: bool = False,
    goal_action: int | None = None,
    with_optimal: bool = False,
) -> EnvEpisode:
    """One episode (see the module docstring).

    Parameters
    ----------
    genv
        The environment (:meth:`EnvSpec.make`).
    som
        The trained map.
    policy
        A planner, ``None`` (random actions) or ``"oracle"`` (Minigrid's shortest path over the
        true state, replanned at every step).
    scaling
        The dataset's observation scaling.
    goal
        The goal observation (environment units), or a per-episode :class:`GoalSpec`.
    rng
        The policy's Generator.
    env_seed
        The reset seed (the same for every policy of one episode: the same start state).
    max_actions
        Our step limit (the environment's own ends the episode as ``env-truncated``).
    reset_options
        Options of the reset (a pose goal of the sonar robot).
    success_rule
        :func:`env_success`'s rule.
    stop_at_goal_unit
        End at the goal unit (the paper's criterion) instead of running on.
    goal_action
        The action (dataset id) a planner takes at the goal unit, else a random one.
    with_optimal
        Compute the oracle's shortest length at the start (Minigrid only).
    """
    obs, _ = genv.reset(env_seed, reset_options)
    if isinstance(goal, GoalSpec):
        goal_obs: NDArray[np.float64] = goal.episode_observation(genv)
    else:
        goal_obs = np.asarray(goal, dtype=np.float64)
    goal_x = scaling.apply(goal_obs)
    goal_unit = int(som.bmu(goal_x))
    optimal = None
    if with_optimal:
        path = minigrid_shortest_path(genv)
        optimal = None if path is None else len(path)
    k = genv.n_actions
    name = "random" if policy is None else "oracle" if policy == "oracle" else str(policy.name)
    taken: list[int] = []
    plans = guesses = 0
    start_unit = goal_step = -1
    success, reward = False, 0.0
    reason = "step-limit"
    unit = -1
    while True:
        last_unit, unit = unit, int(som.bmu(scaling.apply(obs)))
        if start_unit < 0:
            start_unit = unit
        if unit == goal_unit and goal_step < 0:
            goal_step = len(taken)
            if stop_at_goal_unit:
                reason = "goal-unit"
                break
        if len(taken) >= max_actions:
            reason = "step-limit"
            break
        if policy is None:
            action = int(rng.integers(k))
        elif policy == "oracle":
            route = minigrid_shortest_path(genv)
            if not route:
                reason = "no-plan"
                break
            action = route[0]
        elif unit == goal_unit:  # the completing action once per arrival, else a random one
            tried = goal_action is not None and bool(taken) and taken[-1] == goal_action \
                and last_unit == goal_unit
            action = goal_action if goal_action is not None and not tried \
                else int(rng.integers(k))
        else:
            plan = policy.plan_units(unit, goal_unit, rng)
            plans += 1
            if plan is None or plan.first_action is None or not 0 <= plan.first_action < k:
                reason = "no-plan"
                break
            guesses += int(plan.first_is_guess)
            action = int(plan.first_action)
        obs, r, terminated, truncated, info = genv.step(action)
        taken.append(action)
        reward += r
        if env_success(success_rule, terminated, r, info):
            success, reason = True, "env-success"
        elif terminated or truncated:
            reason = "env-terminated" if terminated else "env-truncated"
        else:
            continue
        if goal_step < 0 and int(som.bmu(scaling.apply(obs))) == goal_unit:
            goal_step = len(taken)
        break
    return EnvEpisode(
        policy=name,
        success=success,
        goal_unit_reached=goal_step >= 0,
        goal_unit_step=goal_step,
        reason=reason,
        actions=len(taken),
        optimal=optimal,
        reward=reward,
        plans=plans,
        guesses=guesses,
        start_unit=start_unit,
        goal_unit=goal_unit,
        actions_taken=[genv.env_actions[a] for a in taken],
    )


def _pct(flags: Sequence[bool]) -> float:
    return 100.0 * sum(flags) / max(len(flags), 1)


def _mean(values: Sequence[int]) -> float:
    return float(np.mean(values)) if values else math.nan


@dataclass
class EnvComparison:
    """A planner against random actions over the same episodes (``subsymbolic plan --env``)."""

    env_id: str
    planner: str
    episodes: list[EnvEpisode]
    random: list[EnvEpisode]

    def summary(self) -> dict[str, Any]:
        """Per policy: goal unit reached (%), mean actions to it, the environment's success (%)
        and how many episodes the environment ended (terminated or truncated)."""
        out: dict[str, Any] = {"env_id": self.env_id, "planner": self.planner,
                               "episodes": len(self.episodes)}
        for key, eps in (("planner", self.episodes), ("random", self.random)):
            out[f"{key}_goal_unit_pct"] = _pct([e.goal_unit_reached for e in eps])
            out[f"{key}_mean_actions"] = _mean(
                [e.goal_unit_step for e in eps if e.goal_unit_reached])
            out[f"{key}_env_success_pct"] = _pct([e.success for e in eps])
            out[f"{key}_env_ended"] = sum(e.reason.startswith("env-") for e in eps)
        return out

    def to_dict(self) -> dict[str, Any]:
        """Summary plus every episode, JSON-able."""
        return {
            **self.summary(),
            "planner_episodes": [e.to_dict() for e in self.episodes],
            "random_episodes": [e.to_dict() for e in self.random],
        }


def compare_with_random(
    model: Any,
    planner: str,
    goal_observation: ArrayLike | None = None,
    *,
    goal_pose: Sequence[float] | None = None,
    start_pose: Sequence[float] | None = None,
    episodes: int = 20,
    seed: int = 0,
    max_actions: int | None = None,
    env_kwargs: Mapping[str, Any] | None = None,
    success_rule: str | None = None,
) -> EnvComparison:
    """Run ``planner`` and random actions on the same ``episodes`` of the model's environment;
    each episode ends at the goal unit (the paper's criterion), or when the environment ends it.

    Episode ``e`` resets the environment with :func:`~subsymbolic.seeding.episode_env_seed`
    ``(seed, e)`` for both (the same start state); the planner's Generator is
    :func:`~subsymbolic.seeding.episode_rng` ``(seed, e, 1)`` and the random actions' ``(e, 2)``.

    Parameters
    ----------
    model
        A :class:`~subsymbolic.model.Model` trained on a dataset of
        :func:`~subsymbolic.gym.explore.explore_env`.
    planner
        A planner name (``subsymbolic planners``).
    goal_observation, goal_pose
        The goal: an observation in the environment's units (after its observation entry and
        flattening), or a pose (``x_m, y_m, heading_rad``; environments with one).
    start_pose
        Start every episode here (environments with a pose); default: the environment's reset.
    episodes
        Number of episodes.
    seed
        Root seed of the comparison.
    max_actions
        Actions per episode (default: the environment's step limit, else 200).
    env_kwargs
        ``gymnasium.make`` arguments (default: the dataset's).
    success_rule
        :func:`env_success`'s rule (default: :func:`default_success_rule`).
    """
    spec, scaling = dataset_env(model.experience)
    if env_kwargs is not None:
        spec = EnvSpec(spec.env_id, env_kwargs, spec.wrappers, spec.obs_key, spec.actions)
    if episodes < 1:
        raise InputError(f"episodes must be at least 1, got {episodes}", "--episodes")
    if (goal_observation is None) == (goal_pose is None):
        raise InputError("give the goal as an observation or as a pose (one of them)", "--goal")
    with spec.make() as genv:
        if genv.obs_dim != len(scaling.offset):
            raise InputError(
                f"{spec.env_id} observes {genv.obs_dim} values but the model was trained on "
                f"{len(scaling.offset)}", "--env"
            )
        if goal_pose is not None:
            x, y, heading_rad = (float(v) for v in goal_pose)
            goal_spec = GoalSpec("pose", (x, y, math.degrees(heading_rad)))
        else:
            assert goal_observation is not None
            values = np.asarray(goal_observation, dtype=np.float64).reshape(-1)
            if not np.all(np.isfinite(values)):
                raise InputError("the goal must be finite numbers (an observation)", "--goal")
            goal_spec = GoalSpec("obs", tuple(float(v) for v in values))
        goal = goal_spec.fixed_observation(genv, seed)
        assert goal is not None
        options = goal_spec.reset_options() or {}
        if start_pose is not None:
            options["pose"] = tuple(float(v) for v in start_pose)
        limit = int(max_actions) if max_actions is not None else genv.episode_steps
        rule = success_rule or default_success_rule(spec.env_id)
        the_planner = model.planner(planner)
        mine: list[EnvEpisode] = []
        rand: list[EnvEpisode] = []
        for e in range(int(episodes)):
            env_seed = episode_env_seed(seed, e)
            for policy, which, out in ((the_planner, 1, mine), (None, 2, rand)):
                out.append(run_env_episode(
                    genv, model.som, policy, scaling, goal, episode_rng(seed, e, which),
                    env_seed=env_seed, max_actions=limit, reset_options=options or None,
                    success_rule=rule, stop_at_goal_unit=True,
                ))
    return EnvComparison(spec.env_id, planner, mine, rand)
