"""Exploring a Gymnasium environment at random, and training the model on what it saw.

:func:`explore_env` gathers perception-action-perception triples with random actions, uniform over
the used actions, resetting whenever an episode ends (or after ``episode_steps``); the
observations are scaled per dimension to ``[0, 1]`` over the exploration
(:class:`~subsymbolic.gym.scaling.ObservationScaling`, kept in the dataset's metadata beside the
:class:`~subsymbolic.gym.spec.EnvSpec`), except for the sonar robot, whose ranges in metres the
paper's map uses as they are. :func:`train_env_model` is :func:`subsymbolic.model.train_model`
with one RBF network per used action, where every action has the triples its network needs
(:func:`rbf_shortfall` says why not).
"""

from __future__ import annotations

import math
from collections.abc import Callable, Mapping
from typing import Any

import numpy as np

from subsymbolic._version import __version__
from subsymbolic.errors import InputError
from subsymbolic.experience import Experience
from subsymbolic.gym.scaling import ObservationScaling
from subsymbolic.gym.spec import SONAR_ENV_ID, EnvSpec
from subsymbolic.seeding import exploration_rng

__all__ = [
    "action_names_of",
    "as_spec",
    "dataset_env",
    "explore_env",
    "rbf_shortfall",
    "reading_unit",
    "train_env_model",
]


def as_spec(env: EnvSpec | str, kwargs: Mapping[str, Any] | None = None) -> EnvSpec:
    """An :class:`EnvSpec` from a spec or a bare id (with ``make`` arguments)."""
    if isinstance(env, EnvSpec):
        return env if kwargs is None else EnvSpec(
            env.env_id, kwargs, env.wrappers, env.obs_key, env.actions
        )
    return EnvSpec(str(env), kwargs or {})


def _pose(info: Mapping[str, Any]) -> np.ndarray:
    pose = info.get("pose")
    if pose is None:
        return np.zeros(3)
    arr = np.asarray(pose, dtype=np.float64).reshape(-1)
    return arr[:3] if arr.size >= 3 and np.all(np.isfinite(arr[:3])) else np.zeros(3)


def explore_env(
    env: EnvSpec | str,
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
    env
        An :class:`EnvSpec` (id, wrappers, observation entry, action subset) or a bare id
        (``"MountainCar-v0"``, ``"subsymbolic/SonarRobot-v0"``, ...).
    steps
        Number of actions (triples).
    seed
        Root seed: the actions and every episode's reset seed come from
        ``SeedSequence(seed)``.
    env_kwargs
        Keyword arguments of ``gymnasium.make`` (replacing the spec's).
    episode_steps
        Reset after this many actions of an episode (``None``: when the environment ends it, or
        after :data:`~subsymbolic.gym.spec.DEFAULT_EPISODE_STEPS` for one without a step limit).
    scale
        Min-max scale the observations to ``[0, 1]`` (``None``: all but the sonar robot).
    progress
        Called with ``1`` after every step.

    Returns
    -------
    Experience
        Dataset action ``i`` is the environment's ``env_actions[i]``. ``metadata`` holds the
        spec (``env_id``, ``env_kwargs``, ``env_wrappers``, ``env_obs_key``, ``env_actions``),
        ``n_actions``, ``action_names``, ``reading_unit`` (``"m"`` for the sonar robot, ``""``
        for scaled readings), ``scaling``, ``poses_known``, ``episodes``, ``resets``, ``seed``,
        ``steps`` and ``env_step_limit``.

    Examples
    --------
    >>> exp = explore_env("MountainCar-v0", 50, seed=1)
    >>> exp.n_samples, exp.n_sensors, exp.metadata["action_names"]
    (50, 2, ['push left', 'no push', 'push right'])
    """
    if isinstance(steps, bool) or not isinstance(steps, int | np.integer) or steps < 1:
        raise InputError(f"steps must be an integer >= 1, got {steps!r}", "--steps")
    if episode_steps is not None and episode_steps < 1:
        raise InputError(f"episode_steps must be at least 1, got {episode_steps}")
    spec = as_spec(env, env_kwargs)
    genv = spec.make()
    try:
        rng = exploration_rng(seed)
        n_actions = genv.n_actions
        limit = episode_steps
        if limit is None and genv.step_limit is None:
            limit = genv.episode_steps
        steps = int(steps)
        before = np.empty((steps, genv.obs_dim))
        after = np.empty_like(before)
        action = rng.integers(n_actions, size=steps)
        pose_b, pose_a = np.zeros((steps, 3)), np.zeros((steps, 3))
        reset = np.zeros(steps, dtype=bool)
        duration = np.ones(steps)
        poses_known = False
        obs, info = genv.reset(int(rng.integers(2**31)))
        episodes, in_episode = 1, 0
        for i in range(steps):
            before[i] = obs
            pose_b[i] = _pose(info)
            poses_known = poses_known or "pose" in info
            obs, _, terminated, truncated, info = genv.step(int(action[i]))
            after[i] = obs
            pose_a[i] = _pose(info)
            duration[i] = float(info.get("duration_s", 1.0))
            in_episode += 1
            if terminated or truncated or (limit is not None and in_episode >= limit):
                if i + 1 < steps:
                    obs, info = genv.reset(int(rng.integers(2**31)))
                    reset[i + 1] = True
                    episodes += 1
                    in_episode = 0
            if progress is not None:
                progress(1)
        names, step_limit = genv.action_names, genv.step_limit
    finally:
        genv.close()
    if not (np.all(np.isfinite(before)) and np.all(np.isfinite(after))):
        raise InputError(f"{spec.env_id} produced a NaN or infinite observation", "--env")
    if scale is None:
        scale = spec.env_id != SONAR_ENV_ID
    both = np.concatenate([before, after])
    if scale:
        scaling = ObservationScaling.fit(both)
    else:
        if both.min() < 0:
            raise InputError(
                f"{spec.env_id} has negative observations; explore it with scaling", "--env"
            )
        scaling = ObservationScaling.identity(both.shape[1])
    before, after = scaling.apply(before), scaling.apply(after)
    np.clip(before, 0.0, None, out=before)  # float rounding of the min-max scaling
    np.clip(after, 0.0, None, out=after)
    metadata = {
        "source": "simulation",
        **spec.to_metadata(),
        "n_actions": n_actions,
        "action_names": list(names),
        "reading_unit": "" if scale else ("m" if spec.env_id == SONAR_ENV_ID else ""),
        "scaling": scaling.to_metadata(),
        "poses_known": bool(poses_known),
        "episodes": episodes,
        "resets": int(reset.sum()),
        "seed": int(seed),
        "steps": steps,
        "env_step_limit": step_limit,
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


def dataset_env(experience: Experience) -> tuple[EnvSpec, ObservationScaling]:
    """The :class:`EnvSpec` and the scaling of a dataset from :func:`explore_env`;
    :class:`InputError` for any other dataset."""
    meta = experience.metadata
    spec = EnvSpec.from_metadata(meta)
    scaling = ObservationScaling.from_metadata(meta.get("scaling"))
    if len(scaling.offset) != experience.n_sensors:
        raise InputError("the dataset's observation scaling does not match its observations")
    return spec, scaling


def action_names_of(experience: Experience) -> tuple[str, ...]:
    """The names of a dataset's action ids: the environment's where it came from one, else the
    sonar robot's (``forward``, ``backward``, ``left``, ``right``);
    :attr:`~subsymbolic.experience.Experience.action_names`.

    Examples
    --------
    >>> action_names_of(explore_env("CartPole-v1", 5, seed=0))
    ('push left', 'push right')
    """
    return experience.action_names


def reading_unit(experience: Experience) -> str:
    """The unit of a dataset's readings: ``"m"`` (the sonar robot, a robot's log) or ``""``
    (observations of an environment scaled to [0, 1], without a unit)."""
    meta = experience.metadata
    if "reading_unit" in meta and isinstance(meta["reading_unit"], str):
        return str(meta["reading_unit"])
    if isinstance(meta.get("env_id"), str) and meta.get("env_id") != SONAR_ENV_ID:
        return ""
    return "m"


def rbf_shortfall(experience: Experience, config: Any = None) -> str | None:
    """Why the RBF predictor cannot be trained on ``experience`` (``None``: it can).

    The predictor is one network per action of the dataset, sized by
    :meth:`~subsymbolic.config.RbfConfig.hidden_units`; each action's triples are split
    ``round(validation_fraction * n)`` for validation (at least 2) and the rest for training,
    from which the network draws its centres (at least as many as its hidden units).

    Parameters
    ----------
    experience
        The dataset.
    config
        A :class:`~subsymbolic.config.Config` (default: the paper's sizes).

    Examples
    --------
    >>> print(rbf_shortfall(explore_env("MountainCar-v0", 300, seed=1)))
    action 'push left' has 97 triples: 87 for training, fewer than its network's 250 hidden units
    """
    from subsymbolic.config import Config

    rbf = (config if config is not None else Config()).rbf
    hidden = rbf.hidden_units(experience.n_actions)
    names = experience.action_names
    for a, n in enumerate(experience.action_counts().tolist()):
        n_val = math.floor(rbf.validation_fraction * n + 0.5)
        if n_val < 2:
            return (f"action {names[a]!r} has {n} triples, too few for a validation split "
                    "of at least 2")
        if n - n_val < hidden[a]:
            return (f"action {names[a]!r} has {n} triples: {n - n_val} for training, fewer "
                    f"than its network's {hidden[a]} hidden units")
    return None


def train_env_model(experience: Experience, config: Any = None, **kwargs: Any) -> Any:
    """:func:`subsymbolic.model.train_model` with one RBF network per action of the dataset,
    or without them where :func:`rbf_shortfall` gives a reason (too few triples of an action).

    Examples
    --------
    >>> model = train_env_model(explore_env("MountainCar-v0", 60, seed=1))
    >>> model.predictor is None, model.links.n_actions
    (True, 3)
    """
    from subsymbolic.model import train_model

    with_rbf = kwargs.pop("with_rbf", True)
    if with_rbf and rbf_shortfall(experience, config) is not None:
        with_rbf = False
    return train_model(experience, config, with_rbf=with_rbf, **kwargs)
