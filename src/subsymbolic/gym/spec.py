"""Which Gymnasium environment, made how: :class:`EnvSpec` and the :class:`GymEnv` it makes.

An environment is used *as it comes*: ``gymnasium.make(env_id, **kwargs)``, then each wrapper of
``wrappers`` (``"module:Class"``, e.g. ``"minigrid.wrappers:ImgObsWrapper"``) in order, then

* the observation: a Box of any shape is flattened (``ravel``), a ``Discrete(n)`` becomes a one-hot
  vector of ``n``, and a ``Dict`` needs ``obs_key`` (the entry to use; or Gymnasium's own
  ``gymnasium.wrappers:FlattenObservation`` as a wrapper);
* the actions: ``actions`` (env action ids, e.g. ``(0, 1, 2)``: Minigrid's left, right and
  forward) chooses those explored; their position in ``actions`` is the action id of the dataset,
  so the dataset's ids ``0..k-1`` stand for the environment's ``actions[0..k-1]``.

Any number of discrete actions is used (the dataset records ``n_actions``; the action-links and
the RBF predictor, one network per action, take the dataset's): all of a ``Discrete(n)`` space, or
the subset ``actions`` (``--actions``; at least two, to plan with). Action names come from the
environment (Minigrid's ``Actions`` enum, Atari's
``get_action_meanings()``, a short table for Gymnasium's classic-control tasks, else ``action
<id>``), and readings are in metres only for the sonar robot.

Examples
--------
>>> spec = EnvSpec("MountainCar-v0")
>>> env = spec.make()
>>> env.n_actions, env.action_names, env.obs_dim, env.step_limit
(3, ('push left', 'no push', 'push right'), 2, 200)
>>> env.close()
>>> EnvSpec.from_metadata(spec.to_metadata()) == spec
True
"""

from __future__ import annotations

import importlib
from collections.abc import Mapping, Sequence
from dataclasses import dataclass, field
from typing import Any

import numpy as np
from numpy.typing import NDArray

from subsymbolic.actions import ACTION_NAMES
from subsymbolic.errors import InputError
from subsymbolic.gym.env_args import check_env_kwargs
from subsymbolic.world import ENV_ID

__all__ = [
    "DEFAULT_EPISODE_STEPS",
    "SONAR_ENV_ID",
    "EnvSpec",
    "GymEnv",
    "parse_action_subset",
]

#: The sonar robot's Gymnasium id (registered by :mod:`subsymbolic.world`).
SONAR_ENV_ID = ENV_ID

#: Most actions a dataset holds (its action ids are ``int8``).
_MAX_ACTIONS = 127

#: Episode length when the environment sets none (the sonar robot has no step limit).
DEFAULT_EPISODE_STEPS = 200

#: Action names of Gymnasium's classic-control tasks (from their documentation), by id prefix.
_KNOWN_ACTION_NAMES: dict[str, tuple[str, ...]] = {
    "MountainCar-": ("push left", "no push", "push right"),
    "Acrobot-": ("torque -1", "torque 0", "torque +1"),
    "CartPole-": ("push left", "push right"),
    "LunarLander-": ("nothing", "left engine", "main engine", "right engine"),
}

#: Environment-id prefixes that need a package imported before ``gymnasium.make``.
_PROVIDERS: dict[str, tuple[str, str]] = {
    "MiniGrid-": ("minigrid", "pip install 'subsymbolic[benchmarks]'"),
    "BabyAI-": ("minigrid", "pip install 'subsymbolic[benchmarks]'"),
}


def parse_action_subset(text: str) -> tuple[int, ...]:
    """``"0,1,2"`` -> ``(0, 1, 2)``: distinct non-negative env action ids.

    Examples
    --------
    >>> parse_action_subset("2, 0,1")
    (2, 0, 1)
    """
    try:
        ids = tuple(int(v) for v in text.split(","))
    except ValueError:
        raise InputError(f"expected comma-separated action ids, got {text!r}",
                         "--actions") from None
    if not ids or min(ids) < 0 or len(set(ids)) != len(ids):
        raise InputError(f"expected distinct action ids >= 0, got {text!r}", "--actions")
    return ids


def _load_wrapper(ref: str) -> Any:
    module_name, sep, attr = ref.partition(":")
    if not sep or not module_name or not attr:
        raise InputError(f"{ref!r} is not of the form module:Class", "--wrapper")
    try:
        module = importlib.import_module(module_name)
    except ImportError as e:
        raise InputError(f"cannot import {module_name!r} for wrapper {ref!r}: {e}",
                         "--wrapper") from None
    obj: Any = module
    for part in attr.split("."):
        obj = getattr(obj, part, None)
        if obj is None:
            raise InputError(f"{module_name!r} has no {attr!r}", "--wrapper")
    if not callable(obj):
        raise InputError(f"{ref!r} is not a wrapper class", "--wrapper")
    return obj


def _make_raw(env_id: str, kwargs: Mapping[str, Any]) -> Any:
    import gymnasium

    for prefix, (package, install) in _PROVIDERS.items():
        if env_id.startswith(prefix) and env_id not in gymnasium.registry:
            try:
                importlib.import_module(package)
            except ImportError:
                raise InputError(
                    f"{env_id} needs the {package} package: {install}", "--env"
                ) from None
    checked = check_env_kwargs(env_id, kwargs)  # before the environment sees them
    try:
        return gymnasium.make(env_id, **checked)
    except (gymnasium.error.Error, TypeError, ValueError, ImportError) as e:
        message = str(e).strip().splitlines()[0] if str(e).strip() else type(e).__name__
        raise InputError(f"cannot make Gymnasium environment {env_id!r}: {message}",
                         "--env") from None


def _env_action_names(env: Any, env_id: str, n: int) -> tuple[str, ...]:
    if env_id == SONAR_ENV_ID:
        return ACTION_NAMES
    for prefix, names in _KNOWN_ACTION_NAMES.items():
        if env_id.startswith(prefix) and len(names) == n:
            return names
    base = env.unwrapped
    enum = getattr(base, "actions", None)  # Minigrid: an IntEnum of its actions
    try:
        names = tuple(str(enum(i).name) for i in range(n))  # type: ignore[misc]
        if len(set(names)) == n:
            return names
    except (TypeError, ValueError):
        pass
    meanings = getattr(base, "get_action_meanings", None)  # Atari
    if callable(meanings):
        got = meanings()
        if isinstance(got, Sequence) and len(got) == n:
            return tuple(str(v).lower() for v in got)
    return tuple(f"action {i}" for i in range(n))


@dataclass(frozen=True)
class EnvSpec:
    """How to make the environment: id, ``make`` arguments, wrappers, observation, actions.

    Parameters
    ----------
    env_id
        A registered Gymnasium id.
    kwargs
        Keyword arguments of ``gymnasium.make``.
    wrappers
        ``"module:Class"`` wrappers applied in order (each called with the env).
    obs_key
        The entry of a ``Dict`` observation to use.
    actions
        The environment's action ids to explore with (``None``: all of them).
    """

    env_id: str
    kwargs: Mapping[str, Any] = field(default_factory=dict)
    wrappers: tuple[str, ...] = ()
    obs_key: str | None = None
    actions: tuple[int, ...] | None = None

    def __post_init__(self) -> None:
        object.__setattr__(self, "kwargs", dict(self.kwargs))
        object.__setattr__(self, "wrappers", tuple(self.wrappers))
        if self.actions is not None:
            object.__setattr__(self, "actions", tuple(int(a) for a in self.actions))

    def __hash__(self) -> int:
        return hash((self.env_id, self.wrappers, self.obs_key, self.actions))

    def make(self) -> GymEnv:
        """The environment, checked (:class:`InputError` for what the method cannot use)."""
        return GymEnv(self)

    def to_metadata(self) -> dict[str, Any]:
        """JSON-able form (dataset metadata ``env_id``, ``env_kwargs``, ``env_wrappers``, ...)."""
        return {
            "env_id": self.env_id,
            "env_kwargs": dict(self.kwargs),
            "env_wrappers": list(self.wrappers),
            "env_obs_key": self.obs_key,
            "env_actions": None if self.actions is None else list(self.actions),
        }

    @classmethod
    def from_metadata(cls, meta: Mapping[str, Any]) -> EnvSpec:
        """Inverse of :meth:`to_metadata`; :class:`InputError` for a dataset not from an env."""
        env_id = meta.get("env_id")
        if not isinstance(env_id, str):
            raise InputError(
                "the data were not gathered from a Gymnasium environment "
                "(explore with `subsymbolic explore --env ID`)"
            )
        kwargs = meta.get("env_kwargs") or {}
        wrappers = meta.get("env_wrappers") or []
        obs_key = meta.get("env_obs_key")
        actions = meta.get("env_actions")
        if not isinstance(kwargs, dict):
            raise InputError("the dataset's env_kwargs must be a JSON object")
        if not isinstance(wrappers, list) or not all(isinstance(w, str) for w in wrappers):
            raise InputError("the dataset's env_wrappers must be a list of module:Class names")
        if obs_key is not None and not isinstance(obs_key, str):
            raise InputError("the dataset's env_obs_key must be a name")
        if actions is not None and (
            not isinstance(actions, list)
            or not all(isinstance(a, int) and not isinstance(a, bool) for a in actions)
        ):
            raise InputError("the dataset's env_actions must be a list of action ids")
        return cls(env_id, kwargs, tuple(wrappers), obs_key,
                   None if actions is None else tuple(actions))

    def describe(self) -> str:
        """One line: the id, its wrappers, observation entry and actions.

        Examples
        --------
        >>> EnvSpec("MiniGrid-Empty-8x8-v0", wrappers=("minigrid.wrappers:ImgObsWrapper",),
        ...         actions=(0, 1, 2)).describe()
        'MiniGrid-Empty-8x8-v0 + minigrid.wrappers:ImgObsWrapper, actions 0,1,2'
        """
        parts = [self.env_id + "".join(f" + {w}" for w in self.wrappers)]
        if self.obs_key is not None:
            parts.append(f"observation {self.obs_key!r}")
        if self.actions is not None:
            parts.append("actions " + ",".join(str(a) for a in self.actions))
        return ", ".join(parts)


class GymEnv:
    """A made environment seen as the method sees it: 1-D float observations, ids ``0..k-1``.

    Attributes
    ----------
    spec
        The :class:`EnvSpec` it was made from.
    env
        The Gymnasium environment (wrappers applied).
    n_actions
        Actions used (``k``).
    env_actions
        The environment's id of each used action.
    action_names
        Names of the used actions, in dataset-id order.
    obs_dim
        Length of the flattened observation.
    step_limit
        The environment's own step limit (Minigrid's ``max_steps``, a ``TimeLimit``), or ``None``.
    """

    def __init__(self, spec: EnvSpec) -> None:
        from gymnasium import spaces

        self.spec = spec
        env = _make_raw(spec.env_id, spec.kwargs)
        try:
            for ref in spec.wrappers:
                wrapper = _load_wrapper(ref)
                try:
                    env = wrapper(env)
                except Exception as e:  # a wrapper that refuses this env, in its own words
                    raise InputError(f"wrapper {ref} refused {spec.env_id}: {e}",
                                     "--wrapper") from None
            self.env = env
            space = env.observation_space
            if isinstance(space, spaces.Dict):
                keys = ", ".join(str(k) for k in space.spaces)
                if spec.obs_key is None:
                    raise InputError(
                        f"{spec.env_id} has Dict observations ({keys}); choose one with "
                        "--obs-key NAME, or flatten with --wrapper "
                        "gymnasium.wrappers:FlattenObservation", "--obs-key")
                if spec.obs_key not in space.spaces:
                    raise InputError(f"{spec.env_id}'s observations have no {spec.obs_key!r} "
                                     f"(they have {keys})", "--obs-key")
                space = space.spaces[spec.obs_key]
            elif spec.obs_key is not None:
                raise InputError(f"{spec.env_id}'s observations are not a Dict", "--obs-key")
            if isinstance(space, spaces.Box):
                self._one_hot = 0
                self.obs_dim = int(np.prod(space.shape)) if space.shape else 1
            elif isinstance(space, spaces.Discrete) and int(space.start) == 0:
                self._one_hot = int(space.n)
                self.obs_dim = int(space.n)
            else:
                raise InputError(f"{spec.env_id} has observation space {space}; the method "
                                 "needs a Box (any shape) or Discrete(n)", "--env")
            if self.obs_dim < 1:
                raise InputError(f"{spec.env_id} observes nothing ({space})", "--env")
            act = env.action_space
            if not isinstance(act, spaces.Discrete) or int(act.start) != 0:
                raise InputError(f"{spec.env_id} has action space {act}; the method needs "
                                 "Discrete(n)", "--env")
            n_env = int(act.n)
            used = tuple(range(n_env)) if spec.actions is None else spec.actions
            if any(a >= n_env for a in used):
                raise InputError(f"{spec.env_id} has actions 0..{n_env - 1}; "
                                 f"{max(used)} is not one of them", "--actions")
            if len(used) > _MAX_ACTIONS:
                raise InputError(
                    f"{spec.env_id} has {len(used)} actions; a dataset holds at most "
                    f"{_MAX_ACTIONS}: choose some with --actions (e.g. --actions 0,1,2)",
                    "--actions")
            if len(used) < 2:
                raise InputError("at least two actions are needed to plan", "--actions")
            names = _env_action_names(env, spec.env_id, n_env)
            self.env_actions: tuple[int, ...] = used
            self.action_names: tuple[str, ...] = tuple(names[a] for a in used)
            self.n_actions = len(used)
            base = env.unwrapped
            limit = getattr(base, "max_steps", None)
            if not isinstance(limit, int | np.integer) or limit < 1:
                limit = getattr(env.spec, "max_episode_steps", None)
            self.step_limit: int | None = None if limit is None else int(limit)
        except BaseException:
            env.close()
            raise

    @property
    def unwrapped(self) -> Any:
        """The innermost environment (Minigrid's grid, the sonar robot's world)."""
        return self.env.unwrapped

    @property
    def episode_steps(self) -> int:
        """Actions per episode: :attr:`step_limit`, else :data:`DEFAULT_EPISODE_STEPS`."""
        return self.step_limit if self.step_limit is not None else DEFAULT_EPISODE_STEPS

    def observe(self, obs: Any) -> NDArray[np.float64]:
        """An observation of the (wrapped) environment as the flat float vector of the method."""
        if self.spec.obs_key is not None:
            obs = obs[self.spec.obs_key]
        if self._one_hot:
            out = np.zeros(self._one_hot)
            out[int(obs)] = 1.0
            return out
        return np.asarray(obs, dtype=np.float64).reshape(-1)

    def wrapped_observation(self, raw: Any) -> NDArray[np.float64]:
        """An observation of the *unwrapped* environment through the wrappers' ``observation``
        methods (innermost first), then :meth:`observe` (for goal perceptions made inside)."""
        import gymnasium

        chain: list[Any] = []
        env = self.env
        while isinstance(env, gymnasium.Wrapper):
            if isinstance(env, gymnasium.ObservationWrapper):
                chain.append(env)
            env = env.env
        for wrapper in reversed(chain):
            raw = wrapper.observation(raw)
        return self.observe(raw)

    def reset(
        self, seed: int, options: Mapping[str, Any] | None = None
    ) -> tuple[NDArray[np.float64], dict[str, Any]]:
        """``reset(seed=seed, options=options)``; the observation as a flat vector."""
        if options:
            obs, info = self.env.reset(seed=int(seed), options=dict(options))
        else:
            obs, info = self.env.reset(seed=int(seed))
        return self.observe(obs), dict(info)

    def step(self, action: int) -> tuple[NDArray[np.float64], float, bool, bool, dict[str, Any]]:
        """Execute the used action ``action`` (a dataset id ``0..k-1``)."""
        obs, reward, terminated, truncated, info = self.env.step(self.env_actions[int(action)])
        return self.observe(obs), float(reward), bool(terminated), bool(truncated), dict(info)

    def close(self) -> None:
        """Close the environment."""
        self.env.close()

    def __enter__(self) -> GymEnv:
        return self

    def __exit__(self, *exc: object) -> None:
        self.close()
