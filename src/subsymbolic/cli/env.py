"""Command-line options of the Gymnasium path (``--env ID``, ``--env-arg key=value``)."""

from __future__ import annotations

from typing import Annotated, Any

import typer

from subsymbolic.errors import InputError

EnvOpt = Annotated[
    str | None,
    typer.Option(
        "--env",
        help="A Gymnasium environment id (Box observation, Discrete(<=4) actions), e.g. "
        "MountainCar-v0 or subsymbolic/SonarRobot-v0, instead of the built-in world.",
    ),
]
EnvArgOpt = Annotated[
    list[str] | None,
    typer.Option(
        "--env-arg",
        help="A keyword argument of gymnasium.make: key=value (value read as TOML); repeatable.",
    ),
]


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

    try:
        values = tuple(float(v) for v in text.split(","))
    except ValueError:
        raise InputError(f"expected comma-separated numbers, got {text!r}", option) from None
    if not values or not all(math.isfinite(v) for v in values):
        raise InputError(f"expected comma-separated finite numbers, got {text!r}", option)
    return values


def check_dataset_env(experience: Any, env_id: str, no_rbf: bool, path: Any = None) -> bool:
    """Refuse a dataset not gathered from ``env_id``; return ``no_rbf``, set where the dataset
    lacks one of the four actions (the RBF predictors need all four)."""
    import numpy as np

    from subsymbolic.actions import N_ACTIONS
    from subsymbolic.cli._common import say
    from subsymbolic.gym_method import env_metadata

    try:
        recorded, _, _ = env_metadata(experience)
    except InputError as e:
        raise InputError(e.message, path) from None
    if recorded != env_id:
        raise InputError(f"the dataset was gathered from {recorded!r}, not {env_id!r}", "--env")
    if not no_rbf and np.count_nonzero(experience.action_counts()) < N_ACTIONS:
        say(f"{env_id} has fewer than {N_ACTIONS} actions: training without the RBF predictors")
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

    from subsymbolic.cli._common import parse_pose, say
    from subsymbolic.gym_method import SONAR_ENV_ID, compare_with_random, env_metadata
    from subsymbolic.io import atomic_write_json
    from subsymbolic.model import Model

    if episodes < 1:
        raise InputError(f"must be at least 1 (got {episodes})", "--episodes")
    if max_actions is not None and max_actions < 1:
        raise InputError(f"must be at least 1 (got {max_actions})", "--max-actions")
    model = Model.load(model_dir)
    try:
        recorded, _, _ = env_metadata(model.experience)
    except InputError as e:
        raise InputError(e.message, model_dir) from None
    if recorded != env_id:
        raise InputError(f"the model was trained on {recorded!r}, not {env_id!r}", "--env")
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

    def actions(v: float) -> str:
        return "-" if math.isnan(v) else f"{v:.1f}"

    say(
        f"{env_id}, {s['episodes']} episodes: {planner} reached the goal unit in "
        f"{s['planner_success_pct']:.1f} % (mean {actions(s['planner_mean_actions'])} actions), "
        f"random actions in {s['random_success_pct']:.1f} % "
        f"(mean {actions(s['random_mean_actions'])} actions); the environment itself ended "
        f"{s['planner_env_terminated']} and {s['random_env_terminated']} episodes"
    )
    if json_out is not None:
        atomic_write_json(json_out, result.to_dict())
