"""The method on any Gymnasium environment with a Box observation and Discrete actions.

The paper's pipeline does not need the sonar world: it needs perception-action-perception triples.
This module gathers them from any Gymnasium environment, so the same map, action-links, RBF
predictors and planners run on a simulator or on a real robot wrapped as a Gymnasium environment:

1. :func:`explore_env` — random actions, uniform over the environment's ``Discrete(n)``
   (``n <= 4``), resetting the environment whenever an episode ends (or after
   ``episode_steps``); observations are scaled per dimension to ``[0, 1]`` over the exploration
   (:class:`ObservationScaling`, stored in the dataset's metadata), except for the sonar robot,
   whose ranges in metres the paper's map uses as they are.
2. :func:`subsymbolic.model.train_model` — unchanged (the RBF predictors need all four actions, so
   an environment with fewer is trained without them: :func:`train_env_model`).
3. :func:`run_env_episode` — perceive, plan, execute the first action, repeat, until the
   observation's map unit is the goal's (success, the paper's criterion), the environment ends
   the episode or ``max_actions`` actions are spent; ``policy=None`` acts at random instead.
4. :func:`compare_with_random` — the same episodes (same start states) for a planner and for
   random actions: success rates and actions.

The goal is an observation (:func:`goal_from_observation`), or for an environment with a pose a
pose (:func:`goal_from_pose`: the sonar robot is put there and senses).
"""

from __future__ import annotations

import math
from collections.abc import Callable, Mapping, Sequence
from dataclasses import asdict, dataclass, field
from typing import Any

import numpy as np
from numpy.typing import ArrayLike, NDArray

from subsymbolic import __version__
from subsymbolic.actions import N_ACTIONS
from subsymbolic.errors import InputError
from subsymbolic.experience import Experience
from subsymbolic.seeding import episode_env_seed, episode_rng, exploration_rng
from subsymbolic.world import ENV_ID

__all__ = [
    "SONAR_ENV_ID",
    "EnvComparison",
    "EnvEpisode",
    "ObservationScaling",
    "compare_with_random",
    "env_metadata",
    "explore_env",
    "goal_from_observation",
    "goal_from_pose",
    "make_env",
    "run_env_episode",
    "train_env_model",
]

#: The sonar robot's Gymnasium id (registered by :mod:`subsymbolic.world`).
SONAR_ENV_ID = ENV_ID

#: Episode length when the environment sets none (the sonar robot has no time limit).
DEFAULT_EPISODE_STEPS = 200


def make_env(env_id: str, kwargs: Mapping[str, Any] | None = None) -> Any:
    """``gymnasium.make(env_id, **kwargs)``, checked: a Box observation and ``Discrete(n <= 4)``.

    Raises
    ------
    InputError
        Unknown id, failing constructor, or spaces the method cannot use.
    """
    import gymnasium
    from gymnasium import spaces

    try:
        env = gymnasium.make(env_id, **dict(kwargs or {}))
    except gymnasium.error.Error as e:
        raise InputError(f"cannot make Gymnasium environment {env_id!r}: {e}", "--env") from None
    except (TypeError, ValueError, ImportError) as e:
        raise InputError(f"cannot make Gymnasium environment {env_id!r}: {e}", "--env") from None
    obs_space, act_space = env.observation_space, env.action_space
    if not isinstance(obs_space, spaces.Box) or len(obs_space.shape) != 1:
        env.close()
        raise InputError(
            f"{env_id} has observation space {obs_space}; the method needs a 1-D Box", "--env"
        )
    if not isinstance(act_space, spaces.Discrete) or int(act_space.start) != 0:
        env.close()
        raise InputError(
            f"{env_id} has action space {act_space}; the method needs Discrete(n)", "--env"
        )
    if not 2 <= int(act_space.n) <= N_ACTIONS:
        env.close()
        raise InputError(
            f"{env_id} has {int(act_space.n)} actions; the method supports 2..{N_ACTIONS}",
            "--env",
        )
    return env


@dataclass(frozen=True)
class ObservationScaling:
    """``scaled = (obs - offset) / scale``, per dimension (identity for the sonar robot).

    Examples
    --------
    >>> s = ObservationScaling.fit(np.array([[0.0, 10.0], [2.0, 30.0]]))
    >>> s.apply([1.0, 20.0]).tolist()
    [0.5, 0.5]
    >>> ObservationScaling.from_metadata(s.to_metadata()) == s
    True
    """

    offset: tuple[float, ...]
    scale: tuple[float, ...]

    @classmethod
    def identity(cls, n: int) -> ObservationScaling:
        """No scaling."""
        return cls((0.0,) * n, (1.0,) * n)

    @classmethod
    def fit(cls, observations: NDArray[np.float64]) -> ObservationScaling:
        """Min-max over the observations (a constant dimension gets scale 1)."""
        lo = observations.min(axis=0)
        span = observations.max(axis=0) - lo
        span = np.where(span > 0, span, 1.0)
        return cls(tuple(float(v) for v in lo), tuple(float(v) for v in span))

    def apply(self, obs: ArrayLike) -> NDArray[np.float64]:
        """Scale an observation (or rows of them)."""
        return (np.asarray(obs, dtype=np.float64) - np.asarray(self.offset)) / np.asarray(
            self.scale
        )

    def to_metadata(self) -> dict[str, list[float]]:
        """JSON-able form (dataset metadata)."""
        return {"offset": list(self.offset), "scale": list(self.scale)}

    @classmethod
    def from_metadata(cls, d: Any) -> ObservationScaling:
        """Inverse of :meth:`to_metadata`, validated."""
        try:
            offset = tuple(float(v) for v in d["offset"])
            scale = tuple(float(v) for v in d["scale"])
        except (TypeError, KeyError, ValueError):
            raise InputError("the dataset's observation scaling is malformed") from None
        if len(offset) != len(scale) or not all(
            math.isfinite(v) for v in (*offset, *scale)
        ) or min(scale, default=1.0) <= 0:
            raise InputError("the dataset's observation scaling is malformed")
        return cls(offset, scale)


def _pose(info: Mapping[str, Any]) -> NDArray[np.float64]:
    pose = info.get("pose")
    if pose is None:
        return np.zeros(3)
    arr = np.asarray(pose, dtype=np.float64).reshape(-1)
    return arr[:3] if arr.size >= 3 and np.all(np.isfinite(arr[:3])) else np.zeros(3)


def explore_env(
    env_id: str,
    steps: int,
    seed: int,
    *,
    env_kwargs: Mapping[str, Any] | None = None,
    episode_steps: int | None = None,
    scale: bool | None = None,
    progress: Callable[[int], object] | None = None,
) -> Experience:
    """Random actions in a Gymnasium environment, recorded as an :class:`Experience`.

    Parameters
    ----------
    env_id
        A registered Gymnasium id (``"MountainCar-v0"``, ``"subsymbolic/SonarRobot-v0"``, ...).
    steps
        Number of actions (triples).
    seed
        Root seed: the actions and every episode's reset seed come from
        ``SeedSequence(seed)``.
    env_kwargs
        Keyword arguments of ``gymnasium.make``.
    episode_steps
        Reset after this many actions of an episode (``None``: when the environment ends it, or
        after :data:`DEFAULT_EPISODE_STEPS` for an environment without a time limit).
    scale
        Min-max scale the observations to ``[0, 1]`` (``None``: all but the sonar robot).
    progress
        Called with ``1`` after every step.

    Returns
    -------
    Experience
        ``metadata`` holds ``env_id``, ``env_kwargs``, ``n_actions``, ``scaling``,
        ``poses_known`` (the environment reports ``info["pose"]``; otherwise the poses are zeros),
        ``episodes``, ``resets``, ``seed`` and ``steps``.

    Examples
    --------
    >>> exp = explore_env("MountainCar-v0", 50, seed=1)
    >>> exp.n_samples, exp.n_sensors, exp.metadata["n_actions"]
    (50, 2, 3)
    """
    if isinstance(steps, bool) or not isinstance(steps, int | np.integer) or steps < 1:
        raise InputError(f"steps must be an integer >= 1, got {steps!r}", "--steps")
    if episode_steps is not None and episode_steps < 1:
        raise InputError(f"episode_steps must be at least 1, got {episode_steps}")
    env = make_env(env_id, env_kwargs)
    try:
        rng = exploration_rng(seed)
        n_actions = int(env.action_space.n)
        limit = episode_steps
        if limit is None and getattr(env.spec, "max_episode_steps", None) is None:
            limit = DEFAULT_EPISODE_STEPS
        steps = int(steps)
        before = np.empty((steps, env.observation_space.shape[0]))
        after = np.empty_like(before)
        action = rng.integers(n_actions, size=steps)
        pose_b, pose_a = np.zeros((steps, 3)), np.zeros((steps, 3))
        reset = np.zeros(steps, dtype=bool)
        duration = np.ones(steps)
        poses_known = False
        obs, info = env.reset(seed=int(rng.integers(2**31)))
        episodes, in_episode = 1, 0
        for i in range(steps):
            before[i] = obs
            pose_b[i] = _pose(info)
            poses_known = poses_known or "pose" in info
            obs, _, terminated, truncated, info = env.step(int(action[i]))
            after[i] = obs
            pose_a[i] = _pose(info)
            duration[i] = float(info.get("duration_s", 1.0))
            in_episode += 1
            if terminated or truncated or (limit is not None and in_episode >= limit):
                if i + 1 < steps:
                    obs, info = env.reset(seed=int(rng.integers(2**31)))
                    reset[i + 1] = True
                    episodes += 1
                    in_episode = 0
            if progress is not None:
                progress(1)
    finally:
        env.close()
    if not (np.all(np.isfinite(before)) and np.all(np.isfinite(after))):
        raise InputError(f"{env_id} produced a NaN or infinite observation", "--env")
    if scale is None:
        scale = env_id != SONAR_ENV_ID
    both = np.concatenate([before, after])
    if scale:
        scaling = ObservationScaling.fit(both)
    else:
        if both.min() < 0:
            raise InputError(
                f"{env_id} has negative observations; explore it with scaling", "--env"
            )
        scaling = ObservationScaling.identity(both.shape[1])
    before, after = scaling.apply(before), scaling.apply(after)
    np.clip(before, 0.0, None, out=before)  # float rounding of the min-max scaling
    np.clip(after, 0.0, None, out=after)
    metadata = {
        "source": "simulation",
        "env_id": env_id,
        "env_kwargs": dict(env_kwargs or {}),
        "n_actions": n_actions,
        "scaling": scaling.to_metadata(),
        "poses_known": bool(poses_known),
        "episodes": episodes,
        "resets": int(reset.sum()),
        "seed": int(seed),
        "steps": steps,
        "version": __version__,
    }
    return Experience(
        before=before,
        action=action.astype(np.int8),
        after=after,
        pose_before=pose_b,
        pose_after=pose_a,
        reset=reset,
        duration_s=duration,
        metadata=metadata,
    )


def env_metadata(experience: Experience) -> tuple[str, dict[str, Any], ObservationScaling]:
    """The environment id, its ``make`` arguments and the scaling of a dataset from
    :func:`explore_env`; :class:`InputError` for any other dataset."""
    meta = experience.metadata
    env_id = meta.get("env_id")
    if not isinstance(env_id, str):
        raise InputError(
            "the data were not gathered from a Gymnasium environment "
            "(explore with `subsymbolic explore --env ID`)"
        )
    kwargs = meta.get("env_kwargs") or {}
    if not isinstance(kwargs, dict):
        raise InputError("the dataset's env_kwargs must be a JSON object")
    scaling = ObservationScaling.from_metadata(meta.get("scaling"))
    if len(scaling.offset) != experience.n_sensors:
        raise InputError("the dataset's observation scaling does not match its observations")
    return env_id, dict(kwargs), scaling


def train_env_model(experience: Experience, config: Any = None, **kwargs: Any) -> Any:
    """:func:`subsymbolic.model.train_model`, without the RBF predictors where the dataset lacks
    one of the four actions (they need all four)."""
    from subsymbolic.model import train_model

    with_rbf = kwargs.pop("with_rbf", True)
    if with_rbf and np.count_nonzero(experience.action_counts()) < N_ACTIONS:
        with_rbf = False
    return train_model(experience, config, with_rbf=with_rbf, **kwargs)


def goal_from_observation(values: Sequence[float], n: int) -> NDArray[np.float64]:
    """A goal observation from ``n`` numbers (in the environment's own units)."""
    arr = np.asarray(values, dtype=np.float64).reshape(-1)
    if arr.size != n or not np.all(np.isfinite(arr)):
        raise InputError(f"the goal must be {n} finite numbers (an observation)", "--goal")
    return arr


def goal_from_pose(env: Any, pose: Sequence[float], seed: int) -> NDArray[np.float64]:
    """The observation of an environment with a pose (the sonar robot) placed at ``pose``."""
    obs, _ = env.reset(seed=int(seed), options={"pose": tuple(float(v) for v in pose)})
    return np.asarray(obs, dtype=np.float64)


@dataclass
class EnvEpisode:
    """One episode of a planner (or of random actions) in a Gymnasium environment."""

    policy: str
    success: bool
    reason: str
    actions: int
    env_terminated: bool
    plans: int = 0
    guesses: int = 0
    start_unit: int = -1
    goal_unit: int = -1
    actions_taken: list[int] = field(default_factory=list)

    def to_dict(self) -> dict[str, Any]:
        """A JSON-able dict."""
        return asdict(self)


def _reset(env: Any, seed: int, start_pose: Sequence[float] | None) -> tuple[Any, Any]:
    if start_pose is None:
        return env.reset(seed=int(seed))
    return env.reset(seed=int(seed), options={"pose": tuple(float(v) for v in start_pose)})


def run_env_episode(
    env: Any,
    som: Any,
    policy: Any,
    scaling: ObservationScaling,
    goal_observation: ArrayLike,
    rng: np.random.Generator,
    *,
    env_seed: int,
    max_actions: int,
    start_pose: Sequence[float] | None = None,
) -> EnvEpisode:
    """Perceive, plan, execute the first action, repeat (random actions for ``policy=None``).

    Success: the observation's map unit is the goal observation's (checked before every action,
    as in the paper). The episode also ends when the environment terminates or truncates it
    (``env_terminated`` tells which), when the planner has no plan, or after ``max_actions``.
    """
    goal = scaling.apply(goal_observation)
    goal_unit = int(som.bmu(goal))
    obs, _ = _reset(env, env_seed, start_pose)
    n_actions = int(env.action_space.n)
    name = "random" if policy is None else str(policy.name)
    taken: list[int] = []
    plans = guesses = 0
    start_unit = -1
    reason, terminated = "timeout", False
    while True:
        x = scaling.apply(obs)
        unit = int(som.bmu(x))
        if start_unit < 0:
            start_unit = unit
        if unit == goal_unit:
            reason = "goal"
            break
        if len(taken) >= max_actions:
            reason = "timeout"
            break
        if policy is None:
            action = int(rng.integers(n_actions))
        else:
            plan = policy.plan(x, goal, rng)
            plans += 1
            if plan is None or plan.first_action is None:
                reason = "no-plan"
                break
            guesses += int(plan.first_is_guess)
            action = int(plan.first_action)
            if action >= n_actions:
                reason = "no-plan"
                break
        obs, _, term, trunc, _ = env.step(action)
        taken.append(action)
        if term or trunc:
            terminated = bool(term)
            x = scaling.apply(obs)
            if int(som.bmu(x)) == goal_unit:
                reason = "goal"
            else:
                reason = "env-terminated" if term else "env-truncated"
            break
    return EnvEpisode(
        policy=name,
        success=reason == "goal",
        reason=reason,
        actions=len(taken),
        env_terminated=terminated,
        plans=plans,
        guesses=guesses,
        start_unit=start_unit,
        goal_unit=goal_unit,
        actions_taken=taken,
    )


@dataclass
class EnvComparison:
    """A planner against random actions over the same episodes."""

    env_id: str
    planner: str
    episodes: list[EnvEpisode]
    random: list[EnvEpisode]

    @staticmethod
    def _rate(eps: Sequence[EnvEpisode]) -> float:
        return 100.0 * sum(e.success for e in eps) / max(len(eps), 1)

    @staticmethod
    def _actions(eps: Sequence[EnvEpisode]) -> float:
        done = [e.actions for e in eps if e.success]
        return float(np.mean(done)) if done else math.nan

    def summary(self) -> dict[str, Any]:
        """Success rate (%) and mean actions of successful episodes, planner and random."""
        return {
            "env_id": self.env_id,
            "planner": self.planner,
            "episodes": len(self.episodes),
            "planner_success_pct": self._rate(self.episodes),
            "random_success_pct": self._rate(self.random),
            "planner_mean_actions": self._actions(self.episodes),
            "random_mean_actions": self._actions(self.random),
            "planner_env_terminated": sum(e.env_terminated for e in self.episodes),
            "random_env_terminated": sum(e.env_terminated for e in self.random),
        }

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
) -> EnvComparison:
    """Run ``planner`` and random actions on the same ``episodes`` of the model's environment.

    Episode ``e`` resets the environment with a seed drawn from ``SeedSequence(seed,
    spawn_key=(e,))`` for both (so both start from the same state); the planner's Generator is
    ``SeedSequence(seed, spawn_key=(e, 1))`` and the random actions' ``(e, 2)``.

    Parameters
    ----------
    model
        A :class:`~subsymbolic.model.Model` trained on a dataset of :func:`explore_env`.
    planner
        A planner name (``subsymbolic planners``).
    goal_observation, goal_pose
        The goal: an observation in the environment's units, or a pose (environments with one).
    start_pose
        Start every episode here (environments with a pose); default: the environment's reset.
    episodes
        Number of episodes.
    seed
        Root seed of the comparison.
    max_actions
        Actions per episode (default: the environment's time limit, else 200).
    env_kwargs
        ``gymnasium.make`` arguments (default: the dataset's).
    """
    env_id, kw, scaling = env_metadata(model.experience)
    env = make_env(env_id, kw if env_kwargs is None else env_kwargs)
    try:
        n_obs = int(env.observation_space.shape[0])
        if n_obs != len(scaling.offset):
            raise InputError(
                f"{env_id} observes {n_obs} values but the model was trained on "
                f"{len(scaling.offset)}", "--env"
            )
        if episodes < 1:
            raise InputError(f"episodes must be at least 1, got {episodes}", "--episodes")
        if (goal_observation is None) == (goal_pose is None):
            raise InputError("give the goal as an observation or as a pose (one of them)", "--goal")
        if goal_pose is not None:
            goal = goal_from_pose(env, goal_pose, seed)
        else:
            assert goal_observation is not None
            goal = goal_from_observation(np.asarray(goal_observation).tolist(), n_obs)
        limit = max_actions
        if limit is None:
            limit = getattr(env.spec, "max_episode_steps", None) or DEFAULT_EPISODE_STEPS
        the_planner = model.planner(planner)
        mine: list[EnvEpisode] = []
        rand: list[EnvEpisode] = []
        for e in range(int(episodes)):
            env_seed = episode_env_seed(seed, e)
            for policy, which, out in ((the_planner, 1, mine), (None, 2, rand)):
                rng = episode_rng(seed, e, which)
                out.append(
                    run_env_episode(
                        env, model.som, policy, scaling, goal, rng,
                        env_seed=env_seed, max_actions=int(limit), start_pose=start_pose,
                    )
                )
    finally:
        env.close()
    return EnvComparison(env_id, planner, mine, rand)
