"""Goal perceptions: what the map is asked to reach, one per benchmark kind (:class:`GoalSpec`).

The planners plan between map units, so a goal is a perception. Three ways to give one:

``obs:v1,v2,...``
    An observation in the environment's own units (after ``--obs-key`` and flattening), the same
    for every episode; e.g. MountainCar's flag ``obs:0.5,0.02`` (at the flag, still moving right)
    or Acrobot's ``obs:-1,0,1,0,0,0`` (both links straight up, at rest).
``pose:x,y,deg``
    A pose of an environment that has one (the sonar robot): the robot is put there and senses
    (the episode's reset seed draws the noise); the pose is also the environment's own goal
    (``reset(options={"goal": ...})``), so it ends the episode once the robot is within its
    tolerances.
``minigrid``
    From each episode's layout, after its seeded reset: the observation the agent would have one
    step before the goal tile, facing it, on a shortest path from the episode's start (the
    oracle's last state before the goal; where there is no path, the first free cell beside the
    goal, looking east, south, west, then north into it). The agent is put there, observes
    through the wrappers, and is put back. Its last action, ``forward``, enters the goal
    (:attr:`GoalSpec.goal_action`).

Examples
--------
>>> GoalSpec.parse("obs:0.5,0.02")
GoalSpec(kind='obs', values=(0.5, 0.02))
>>> GoalSpec.parse("minigrid").per_episode
True
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Any, Literal

import numpy as np
from numpy.typing import NDArray

from subsymbolic.errors import InputError
from subsymbolic.gym.oracle import (
    HEADINGS,
    cell_kind,
    minigrid_goal_cell,
    minigrid_shortest_path,
)
from subsymbolic.gym.spec import GymEnv

__all__ = ["GOAL_KINDS", "GoalSpec"]

GoalKind = Literal["obs", "pose", "minigrid"]
#: The ways to give a goal perception.
GOAL_KINDS: tuple[str, ...] = ("obs", "pose", "minigrid")


@dataclass(frozen=True)
class GoalSpec:
    """A goal perception: a fixed observation, a pose, or Minigrid's cell before the goal."""

    kind: GoalKind
    values: tuple[float, ...] = ()

    @classmethod
    def parse(cls, text: str) -> GoalSpec:
        """``obs:v1,...``, ``pose:x,y,deg`` or ``minigrid`` (see the module docstring)."""
        kind, _, rest = text.strip().partition(":")
        if kind == "minigrid" and not rest:
            return cls("minigrid")
        if kind not in ("obs", "pose") or not rest:
            raise InputError(
                f"{text!r} is not a goal: give obs:v1,v2,..., pose:x,y,deg or minigrid", "--goal"
            )
        try:
            values = tuple(float(v) for v in rest.split(","))
        except ValueError:
            raise InputError(f"{text!r}: the goal's values must be numbers", "--goal") from None
        if not all(math.isfinite(v) for v in values):
            raise InputError(f"{text!r}: the goal's values must be finite", "--goal")
        if kind == "pose" and len(values) != 3:
            raise InputError(f"{text!r}: a pose is x,y,deg", "--goal")
        return cls("obs" if kind == "obs" else "pose", values)

    def __str__(self) -> str:
        if self.kind == "minigrid":
            return "minigrid"
        return f"{self.kind}:" + ",".join(f"{v:g}" for v in self.values)

    @property
    def per_episode(self) -> bool:
        """Whether the goal depends on each episode's layout (read after its reset)."""
        return self.kind == "minigrid"

    @property
    def goal_action(self) -> str | None:
        """The action that completes the task from the goal perception, where one is known
        (Minigrid: ``forward`` into the goal tile it faces), else ``None``."""
        return "forward" if self.kind == "minigrid" else None

    def reset_options(self) -> dict[str, Any] | None:
        """Options every episode's reset gets (a pose goal: the environment's own goal)."""
        if self.kind == "pose":
            x, y, deg = self.values
            return {"goal": (x, y, math.radians(deg))}
        return None

    def fixed_observation(self, genv: GymEnv, seed: int) -> NDArray[np.float64] | None:
        """The goal observation of a fixed goal (``None`` for a per-episode goal).

        A pose goal resets the environment there with ``seed`` and returns what it senses (so
        reset the environment again before an episode).
        """
        if self.kind == "obs":
            arr = np.asarray(self.values, dtype=np.float64)
            if arr.size != genv.obs_dim:
                raise InputError(
                    f"the goal must be {genv.obs_dim} finite numbers (an observation of "
                    f"{genv.spec.env_id}), got {arr.size}", "--goal")
            return arr
        if self.kind == "pose":
            x, y, deg = self.values
            try:
                obs, _ = genv.reset(seed, {"pose": (x, y, math.radians(deg))})
            except (TypeError, ValueError, KeyError):
                raise InputError(f"{genv.spec.env_id} cannot be put at a pose", "--goal") from None
            return obs
        return None

    def episode_observation(self, genv: GymEnv) -> NDArray[np.float64]:
        """The goal observation of the episode just reset (Minigrid: before the goal tile)."""
        if self.kind != "minigrid":
            raise InputError(f"the goal {self} is fixed, not read from an episode", "--goal")
        base = genv.unwrapped
        if not hasattr(base, "grid") or not hasattr(base, "gen_obs"):
            raise InputError(f"{genv.spec.env_id} is not a Minigrid environment", "--goal")
        cell = minigrid_goal_cell(base)
        if cell is None:
            raise InputError(f"{genv.spec.env_id}'s layout has no goal tile", "--goal")
        gx, gy = cell
        before = [d for d, (dx, dy) in enumerate(HEADINGS)
                  if cell_kind(base.grid, gx - dx, gy - dy) == "free"]
        path = minigrid_shortest_path(genv)
        if path:  # the heading of the final forward step: the turns before it
            d = int(base.agent_dir)
            for a in path[:-1]:
                name = genv.action_names[a]
                d = (d - 1) % 4 if name == "left" else (d + 1) % 4 if name == "right" else d
            before = [d]
        if not before:
            raise InputError(f"{genv.spec.env_id}'s goal tile has no free cell beside it",
                             "--goal")
        d = before[0]
        saved = (base.agent_pos, base.agent_dir)
        base.agent_pos, base.agent_dir = (gx - HEADINGS[d][0], gy - HEADINGS[d][1]), d
        try:
            raw = base.gen_obs()
        finally:
            base.agent_pos, base.agent_dir = saved
        return genv.wrapped_observation(raw)
