"""Command-line options of the Gymnasium path: ``--env ID``, ``--env-arg key=value``,
``--wrapper module:Class``, ``--obs-key NAME``, ``--actions 0,1,2``."""

from __future__ import annotations

from typing import Annotated, Any

import typer

from subsymbolic.errors import InputError

EnvOpt = Annotated[
    str | None,
    typer.Option(
        "--env",
        help="A Gymnasium environment id with Discrete actions (e.g. MountainCar-v0, "
        "MiniGrid-FourRooms-v0, subsymbolic/SonarRobot-v0), instead of the built-in world.",
    ),
]
EnvArgOpt = Annotated[
    list[str] | None,
    typer.Option(
        "--env-arg",
        help="A keyword argument of gymnasium.make: key=value (value read as TOML); repeatable.",
    ),
]

WrapperOpt = Annotated[
    list[str] | None,
    typer.Option(
        "--wrapper",
        help="A Gymnasium wrapper module:Class applied after make, e.g. "
        "minigrid.wrappers:ImgObsWrapper; repeatable, applied in order.",
    ),
]
ObsKeyOpt = Annotated[
    str | None,
    typer.Option(
        "--obs-key",
        help="The entry of a Dict observation to use (e.g. image); or flatten the whole Dict "
        "with --wrapper gymnasium.wrappers:FlattenObservation.",
    ),
]
ActionsOpt = Annotated[
    str | None,
    typer.Option(
        "--actions",
        help="The environment's action ids to explore with, e.g. 0,1,2 (Minigrid's left, right, "
        "forward), or all (every action of its Discrete(n) space; the default with --env).",
    ),
]


def env_spec(
    env: str,
    env_arg: list[str] | None = None,
    wrapper: list[str] | None = None,
    obs_key: str | None = None,
    actions: str | None = None,
) -> Any:
    """The :class:`~subsymbolic.gym.EnvSpec` of the command line's environment options."""
    from subsymbolic.gym import EnvSpec

    return EnvSpec(
        env,
        parse_env_args(env_arg),
        tuple(wrapper or ()),
        obs_key,
        None if actions is None else parse_actions(actions),
    )


def parse_actions(text: str) -> tuple[int, ...] | None:
    """``--actions``: ``"all"`` -> ``None`` (every action of the space), else the ids.

    Examples
    --------
    >>> parse_actions("all"), parse_actions("0,1,2")
    (None, (0, 1, 2))
    """
    from subsymbolic.gym import parse_action_subset

    return None if text.strip().lower() == "all" else parse_action_subset(text)


def parse_env_args(items: list[str] | None) -> dict[str, Any]:
    """``["time_limit_s=300", "arena=office"]`` -> ``{"time_limit_s": 300, "arena": "office"}``.

    Examples
    --------
    >>> parse_env_args(["time_limit_s=300", "start=near_wall"])
    {'time_limit_s': 300, 'start': 'near_wall'}
    """
    from subsymbolic.config import parse_override

    out: dict[str, Any] = {}
    for item in items or []:
        if "=" not in item:
            raise InputError(f"{item!r} is not of the form key=value", "--env-arg")
        try:
            key, value = parse_override(item)
        except InputError as e:
            raise InputError(e.message, "--env-arg") from None
        if "." in key:
            raise InputError(f"{item!r}: the key must be a plain name", "--env-arg")
        out[key] = value
    return out


def parse_numbers(text: str, option: str) -> tuple[float, ...]:
    """Comma-separated finite numbers (an observation or a pose).

    Examples
    --------
    >>> parse_numbers("-0.25, 0", "--goal")
    (-0.25, 0.0)
    """
    import math

    from subsymbolic.model_files import MAX_READING

    try:
        values = tuple(float(v) for v in text.split(","))
    except ValueError:
        raise InputError(f"expected comma-separated numbers, got {text!r}", option) from None
    if not values or not all(math.isfinite(v) for v in values):
        raise InputError(f"expected comma-separated finite numbers, got {text!r}", option)
    if any(abs(v) > MAX_READING for v in values):  # the bound of every reading the model has
        raise InputError(f"the numbers must be within +-{MAX_READING:.0e}, got {text!r}", option)
    return values


def check_dataset_env(
    experience: Any, env_id: str, no_rbf: bool, path: Any = None, config: Any = None
) -> bool:
    """Refuse a dataset not gathered from ``env_id``; return ``no_rbf``, set (and said) where
    an action has too few triples for its RBF network (:func:`subsymbolic.gym.rbf_shortfall`)."""
    from subsymbolic.cli._common import say
    from subsymbolic.gym import dataset_env, rbf_shortfall

    try:
        spec, _ = dataset_env(experience)
    except InputError as e:
        raise InputError(e.message, path) from None
    if spec.env_id != env_id:
        raise InputError(f"the dataset was gathered from {spec.env_id!r}, not {env_id!r}",
                         "--env")
    reason = None if no_rbf else rbf_shortfall(experience, config)
    if reason is not None:
        say(f"training without the RBF predictors (one network per action): {reason}")
        return True
    return no_rbf


def plan_env(
    model_dir: Any,
    env_id: str,
    env_args: list[str] | None,
    planner: str,
    start: str | None,
    goal: str,
    seed: int,
    episodes: int,
    max_actions: int | None,
    json_out: Any,
) -> None:
    """``subsymbolic plan --env``: the planner against random actions on the same episodes."""
    import math

    from subsymbolic.cli._common import check_count, parse_pose, say
    from subsymbolic.gym import SONAR_ENV_ID, compare_with_random, dataset_env
    from subsymbolic.io import atomic_write_json
    from subsymbolic.model import Model

    check_count(episodes, "--episodes")
    check_count(max_actions, "--max-actions")
    model = Model.load(model_dir)
    try:
        spec, _ = dataset_env(model.experience)
    except InputError as e:
        raise InputError(e.message, model_dir) from None
    if spec.env_id != env_id:
        raise InputError(f"the model was trained on {spec.env_id!r}, not {env_id!r}", "--env")
    kwargs = parse_env_args(env_args) if env_args else None
    if env_id == SONAR_ENV_ID:
        goal_pose = parse_pose(goal, "goal")
        start_pose = parse_pose(start, "start") if start is not None else None
        result = compare_with_random(
            model, planner, goal_pose=goal_pose, start_pose=start_pose, episodes=episodes,
            seed=seed, max_actions=max_actions, env_kwargs=kwargs,
        )
    else:
        if start is not None:
            raise InputError(
                f"{env_id} has no pose to start from: episodes start from its reset", "--start"
            )
        result = compare_with_random(
            model, planner, parse_numbers(goal, "--goal"), episodes=episodes, seed=seed,
            max_actions=max_actions, env_kwargs=kwargs,
        )
    s = result.summary()
    n = s["episodes"]

    def line(who: str, key: str) -> str:
        mean = s[f"{key}_mean_actions"]
        after = "" if math.isnan(mean) else f", after {mean:.1f} actions on average"
        env_ok = round(s[f"{key}_env_success_pct"] * n / 100)
        return (f"{who}: reached the goal unit in {s[f'{key}_goal_unit_pct']:.1f} % of the "
                f"episodes{after}; reached the environment's own goal in {env_ok} of {n}")

    say(f"{spec.describe()}, {n} episodes from the same start states, each ending at the goal "
        "unit (the paper's criterion) or when the environment ends it:")
    say("  " + line(planner, "planner"))
    say("  " + line("random actions", "random"))
    ended = (s["planner_env_ended"], s["random_env_ended"])
    if any(ended):
        say(f"  the environment ended {ended[0]} of the {planner} episodes and {ended[1]} of "
            "the random ones itself (its goal or its time limit)")
    if json_out is not None:
        atomic_write_json(json_out, result.to_dict())
