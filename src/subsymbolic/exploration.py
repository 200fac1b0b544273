"""The exploration phase: random actions, perception-action-perception triples.

The robot executes actions drawn uniformly from its four primitive actions and records, for each,
the perception before it, the action and the perception after it (paper, section 4.2). When it
wanders off (outside the arena's exploration region, or farther than
:attr:`~subsymbolic.config.ExplorationConfig.far_from_wall_m` from every wall) it is moved to a
random pose 0.5–1.5 m from the closest wall before its next action, as the paper's experimenters
did 16 times in 2823 actions.

The result is an :class:`~subsymbolic.experience.Experience` (the dataset format lives in
:mod:`subsymbolic.experience`, a real robot's CSV log parser in :mod:`subsymbolic.robot_log`;
their public names are importable from here too).
"""

from __future__ import annotations

import dataclasses
from collections.abc import Callable, Sequence
from typing import Any

import numpy as np

from subsymbolic._version import __version__
from subsymbolic.actions import N_ACTIONS
from subsymbolic.config import Config, ExplorationConfig, RobotConfig
from subsymbolic.errors import InputError
from subsymbolic.experience import ARRAY_NAMES, FORMAT_NAME, FORMAT_VERSION, SOURCES, Experience
from subsymbolic.protocols import ExplorableWorld
from subsymbolic.robot_log import MAX_CSV_BYTES
from subsymbolic.seeding import exploration_rng
from subsymbolic.world import World, load_arena

__all__ = [
    "ARRAY_NAMES",
    "FORMAT_NAME",
    "FORMAT_VERSION",
    "MAX_CSV_BYTES",
    "SOURCES",
    "Experience",
    "ExplorableWorld",
    "explore",
    "explore_arena",
]


def _pose_tuple(pose: np.ndarray | Sequence[float]) -> tuple[float, float, float]:
    arr = np.asarray(pose, dtype=np.float64).reshape(-1)
    if arr.shape != (3,):
        raise ValueError(f"a pose is three numbers (x_m, y_m, heading_rad), got {pose!r}")
    return float(arr[0]), float(arr[1]), float(arr[2])


def _sense(world: ExplorableWorld, rng: np.random.Generator, n_sensors: int | None) -> np.ndarray:
    reading = np.asarray(world.sense(rng), dtype=np.float64)
    if reading.ndim != 1 or (n_sensors is not None and reading.shape[0] != n_sensors):
        raise RuntimeError(f"world.sense returned shape {reading.shape}, expected ({n_sensors},)")
    return reading


def explore(
    world: ExplorableWorld,
    steps: int,
    rng: np.random.Generator,
    *,
    config: ExplorationConfig | None = None,
    start_pose: np.ndarray | tuple[float, float, float] | None = None,
    progress: Callable[[int], object] | None = None,
) -> Experience:
    """Let the robot execute ``steps`` random actions and record the triples.

    Actions are drawn uniformly from the four. Before each action, if the robot is outside the
    exploration region or farther than ``config.far_from_wall_m`` from every wall, it is moved to
    ``world.random_pose_near_wall(rng, config.reset_min_m, config.reset_max_m)`` (a *reset*,
    flagged in ``Experience.reset`` and counted in ``metadata["resets"]``) and senses anew.
    Otherwise the perception after action ``i`` is the perception before action ``i + 1``: the
    robot senses once per step, as a real robot does.

    Parameters
    ----------
    world
        The simulated world (:class:`subsymbolic.world.World`); its pose is changed.
    steps
        Number of actions (triples), at least 1.
    rng
        The only source of randomness (actions, resets, sensor and motion noise).
    config
        Reset rule; the defaults are the paper's. ``config.steps`` is not used (``steps`` is).
    start_pose
        ``(x_m, y_m, heading_rad)`` to start from; by default a random pose near a wall is drawn
        (not counted as a reset).
    progress
        Called with ``1`` after every step (e.g. ``lambda n: bar.advance(task, n)``).

    Returns
    -------
    Experience
        ``steps`` triples with ``metadata["source"] == "simulation"`` and ``seed`` None (see
        :func:`explore_arena` for a seeded run).

    Examples
    --------
    >>> import numpy as np
    >>> from subsymbolic.world import World, load_arena
    >>> world = World(load_arena("lab"))
    >>> exp = explore(world, 20, np.random.default_rng(0))
    >>> exp.n_samples, exp.n_sensors
    (20, 16)
    """
    if isinstance(steps, bool) or not isinstance(steps, int | np.integer) or steps < 1:
        raise ValueError(f"steps must be an integer >= 1, got {steps!r}")
    steps = int(steps)
    cfg = config if config is not None else ExplorationConfig.model_validate({})

    if start_pose is None:
        start_pose = world.random_pose_near_wall(rng, cfg.reset_min_m, cfg.reset_max_m)
    world.set_pose(_pose_tuple(start_pose))

    before: list[np.ndarray] = []
    after: list[np.ndarray] = []
    action = np.empty(steps, dtype=np.int8)
    pose_before = np.empty((steps, 3), dtype=np.float64)
    pose_after = np.empty((steps, 3), dtype=np.float64)
    reset = np.zeros(steps, dtype=bool)
    duration_s = np.empty(steps, dtype=np.float64)
    reflexes = 0
    n_sensors: int | None = None

    perception: np.ndarray | None = None
    for i in range(steps):
        pose = np.asarray(world.pose, dtype=np.float64)
        x, y = float(pose[0]), float(pose[1])
        if (
            not world.in_exploration_region(x, y)
            or world.distance_to_nearest_wall(x, y) > cfg.far_from_wall_m
        ):
            world.set_pose(
                _pose_tuple(world.random_pose_near_wall(rng, cfg.reset_min_m, cfg.reset_max_m))
            )
            pose = np.asarray(world.pose, dtype=np.float64)
            reset[i] = True
            perception = None
        if perception is None:
            perception = _sense(world, rng, n_sensors)
            n_sensors = perception.shape[0]
        a = int(rng.integers(N_ACTIONS))
        outcome = world.step(a, rng)
        sensed = _sense(world, rng, n_sensors)
        before.append(perception)
        action[i] = a
        after.append(sensed)
        pose_before[i] = pose
        pose_after[i] = np.asarray(outcome.pose, dtype=np.float64)
        duration_s[i] = float(outcome.duration_s)
        reflexes += bool(outcome.reflex)
        perception = sensed
        if progress is not None:
            progress(1)

    metadata: dict[str, Any] = {
        "format": FORMAT_NAME,
        "format_version": FORMAT_VERSION,
        "source": "simulation",
        "arena": world.arena.name,
        "robot": world.robot.model_dump(mode="json"),
        "exploration": cfg.model_dump(mode="json", exclude={"steps"}),
        "seed": None,
        "steps": steps,
        "resets": int(reset.sum()),
        "reflexes": int(reflexes),
        "n_sensors": n_sensors,
        "version": __version__,
    }
    suite = getattr(world, "sensors", None)
    if suite is not None and hasattr(suite, "modalities"):
        metadata["modalities"] = [m.as_dict() for m in suite.modalities]
    return Experience(
        before=np.stack(before),
        action=action,
        after=np.stack(after),
        pose_before=pose_before,
        pose_after=pose_after,
        reset=reset,
        duration_s=duration_s,
        metadata=metadata,
    )


def explore_arena(
    arena: str | Config,
    steps: int | None = None,
    seed: int | None = None,
    robot: RobotConfig | None = None,
    config: ExplorationConfig | None = None,
    *,
    progress: Callable[[int], object] | None = None,
) -> Experience:
    """Build the world of ``arena`` and explore it with a Generator seeded by ``seed``.

    The Generator is ``np.random.default_rng(np.random.SeedSequence(seed))``, so the same seed
    gives identical arrays (and a byte-identical saved file).

    Parameters
    ----------
    arena
        Arena name (``"lab"``) or path to an arena TOML file; or a whole
        :class:`~subsymbolic.config.Config`, whose arena, steps, seed, robot and exploration
        settings are the defaults of the other parameters.
    steps
        Number of actions, at least 1 (default: the configuration's, the paper's 2823).
    seed
        Non-negative integer seed; recorded in ``metadata["seed"]`` (default: the
        configuration's root seed).
    robot, config
        Robot and exploration settings (defaults: the configuration's, or the paper's).
    progress
        As in :func:`explore`.

    Examples
    --------
    >>> exp = explore_arena("lab", 50, seed=1)
    >>> exp.metadata["arena"], exp.metadata["seed"], len(exp)
    ('lab', 1, 50)
    >>> from subsymbolic.config import load_config
    >>> len(explore_arena(load_config(overrides=["exploration.steps=40"])))
    40
    """
    whole = arena if isinstance(arena, Config) else Config()
    if isinstance(arena, Config):
        arena = whole.arena
        robot = whole.robot if robot is None else robot
        config = whole.exploration if config is None else config
    steps = (config or whole.exploration).steps if steps is None else steps
    seed = whole.seed if seed is None else seed
    if isinstance(seed, bool) or not isinstance(seed, int | np.integer) or seed < 0:
        raise InputError(f"seed must be a non-negative integer, got {seed!r}")
    world = World(load_arena(arena), robot)
    rng = exploration_rng(seed)
    exp = explore(world, steps, rng, config=config, progress=progress)
    meta = dict(exp.metadata)
    meta["seed"] = int(seed)
    return dataclasses.replace(exp, metadata=meta)
