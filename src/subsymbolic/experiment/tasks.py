"""Tasks: a start pose and a goal pose inside the arena's task area (paper, section 4.1)."""

from __future__ import annotations

import math
import os
from collections.abc import Sequence
from dataclasses import dataclass
from typing import TYPE_CHECKING, Any

import numpy as np

from subsymbolic.angles import heading_difference_deg
from subsymbolic.config import ExperimentConfig
from subsymbolic.errors import InputError
from subsymbolic.protocols import RobotWorld

if TYPE_CHECKING:
    from subsymbolic.world import World


@dataclass(frozen=True)
class Task:
    """Task ``number`` (1-based, as in the paper's tables): go from ``start`` to ``goal``.

    Poses are ``(x_m, y_m, heading_rad)``.
    """

    number: int
    start: tuple[float, float, float]
    goal: tuple[float, float, float]

    def to_dict(self) -> dict[str, Any]:
        """JSON-able form, headings in degrees."""
        return {
            "task": self.number,
            "start": [self.start[0], self.start[1], math.degrees(self.start[2])],
            "goal": [self.goal[0], self.goal[1], math.degrees(self.goal[2])],
        }

    @classmethod
    def from_dict(cls, d: dict[str, Any]) -> Task:
        """Inverse of :meth:`to_dict`; a malformed entry raises ``TypeError``/``KeyError``/
        ``ValueError``/``IndexError`` (an infinite task number or pose is a ``ValueError``)."""
        s, g = d["start"], d["goal"]
        try:
            task = cls(
                int(d["task"]),
                (float(s[0]), float(s[1]), math.radians(float(s[2]))),
                (float(g[0]), float(g[1]), math.radians(float(g[2]))),
            )
        except OverflowError as e:
            raise ValueError(f"task number is not finite ({e})") from None
        if not all(math.isfinite(v) for v in (*task.start, *task.goal)):
            raise ValueError("a pose is not finite")
        return task


def check_pose(
    world: World, pose: Sequence[float], what: str, where: str | os.PathLike[str]
) -> None:
    """Refuse a pose the robot cannot be put at: outside the arena, or where it does not fit.

    Parameters
    ----------
    world
        The world the pose is for.
    pose
        ``(x_m, y_m, heading)``; only the position is checked.
    what, where
        What the pose is (``"start"``) and where it came from (an option or file), for the
        message.

    Raises
    ------
    InputError
        Naming ``where``.
    """
    x, y = float(pose[0]), float(pose[1])
    if not (world.inside_arena(x, y) and world.is_free(x, y)):
        raise InputError(
            f"{what} ({pose[0]}, {pose[1]}) is outside the arena or the robot does not fit "
            "there (inside an object or against a wall)",
            where,
        )


def draw_tasks(
    world: RobotWorld,
    config: ExperimentConfig,
    rng: np.random.Generator,
    *,
    max_tries: int = 10_000,
) -> list[Task]:
    """The experiment's tasks: ``config.task_poses`` if given (validated), else drawn at random.

    Random tasks have start and goal inside the task area, in free space, at least
    ``config.min_task_separation_m`` apart and with headings differing by at least
    ``config.min_task_turn_deg`` ("different locations and orientations").

    Examples
    --------
    >>> # tasks = draw_tasks(world, Config().experiment, phase_rng(seed, "tasks"))
    """
    if config.task_poses is not None:
        tasks = []
        for i, (start, goal) in enumerate(config.task_poses, start=1):
            for what, (x, y, _) in (("start", start), ("goal", goal)):
                if not world.in_task_area(x, y):
                    raise InputError(
                        f"task {i}: {what} ({x}, {y}) lies outside the arena's task area",
                        "experiment.task_poses",
                    )
                if not world.is_free(x, y):
                    raise InputError(
                        f"task {i}: the robot does not fit at {what} ({x}, {y})",
                        "experiment.task_poses",
                    )
            tasks.append(
                Task(
                    i,
                    (float(start[0]), float(start[1]), math.radians(start[2])),
                    (float(goal[0]), float(goal[1]), math.radians(goal[2])),
                )
            )
        return tasks

    tasks = []
    for number in range(1, config.tasks + 1):
        for _ in range(max_tries):
            s = world.random_pose_in_task_area(rng)
            g = world.random_pose_in_task_area(rng)
            start = (float(s[0]), float(s[1]), float(s[2]))
            goal = (float(g[0]), float(g[1]), float(g[2]))
            far = math.hypot(start[0] - goal[0], start[1] - goal[1]) >= config.min_task_separation_m
            if far and heading_difference_deg(start[2], goal[2]) >= config.min_task_turn_deg:
                tasks.append(Task(number, start, goal))
                break
        else:
            raise InputError(
                f"could not draw task {number} in {max_tries} tries: no start/goal pair in the "
                f"task area is at least {config.min_task_separation_m} m apart with headings "
                f"at least {config.min_task_turn_deg} deg apart (lower "
                "experiment.min_task_separation_m or experiment.min_task_turn_deg, or give "
                "experiment.task_poses)",
                "experiment",
            )
    return tasks
