"""A Gymnasium environment around :class:`~subsymbolic.world.robot.World`.

``SonarRobotEnv`` is registered as ``subsymbolic/SonarRobot-v0`` when :mod:`subsymbolic` (or
:mod:`subsymbolic.world`) is imported::

    import gymnasium, subsymbolic
    env = gymnasium.make("subsymbolic/SonarRobot-v0", arena="office")

* Actions: ``Discrete(4)`` — 0 forward 0.5 m, 1 backward 0.5 m, 2 turn left 40 deg, 3 turn right.
* Observations: the noisy perception of the robot's sensor suite (``robot.sensors``; by default
  the 16 sonar ranges, ``Box(0, max_range_m, (16,), float32)``). Each element's upper bound is its
  modality's largest scaled reading (``World.sensors.high``), the lower bound 0.
* ``info``: ``pose`` (true ``x_m, y_m, heading_rad``), ``reflex``, ``duration_s`` (of the last
  action, 0 after reset), ``time_s`` (simulated seconds since reset), and with a goal
  ``goal_distance_m``.
* ``reset(seed=..., options={...})``: ``pose`` places the robot at ``(x_m, y_m, heading_rad)``;
  otherwise a random pose is drawn — in the task area (``start="task_area"``, the default) or in
  the exploration region 0.5–1.5 m from a wall (``start="near_wall"``). ``goal`` sets a goal pose.
* Reward: without a goal, 0 and never terminated (the exploration setting of the paper). With a
  goal, -1 per action and ``terminated`` once the robot is within ``goal_tolerance_m`` and
  ``goal_tolerance_deg`` of it. ``truncated`` once a given ``time_limit_s`` (simulated) is used up.
* ``env.unwrapped.world`` is the underlying :class:`World`.
"""

from __future__ import annotations

import math
import os
from collections.abc import Sequence
from typing import Any, Literal

import gymnasium as gym
import numpy as np
from gymnasium import spaces

from subsymbolic.angles import heading_difference_deg
from subsymbolic.config import ExplorationConfig, RobotConfig
from subsymbolic.errors import InputError
from subsymbolic.world import ENV_ID, register_env
from subsymbolic.world.arena import Arena
from subsymbolic.world.robot import World

__all__ = ["ENV_ID", "SonarRobotEnv", "register_env"]

_OPTION_KEYS = frozenset({"pose", "goal", "start"})
StartMode = Literal["task_area", "near_wall"]


def _with_sensors(robot: RobotConfig, sensors: Sequence[str]) -> RobotConfig:
    """``robot`` with ``sensors.modalities`` replaced (validated)."""
    from pydantic import ValidationError

    from subsymbolic.errors import format_validation_error

    if isinstance(sensors, str):
        sensors = [sensors]
    tree = robot.model_dump(mode="json")
    tree["sensors"]["modalities"] = list(sensors)
    try:
        return RobotConfig.model_validate(tree)
    except ValidationError as e:
        raise InputError(f"invalid sensors: {format_validation_error(e)}", "sensors") from None


def _as_pose(value: Any, what: str) -> np.ndarray:
    try:
        arr = np.asarray(value, dtype=np.float64).reshape(-1)
    except (TypeError, ValueError):
        raise InputError(f"{what} must be (x_m, y_m, heading_rad)", f"options.{what}") from None
    if arr.shape != (3,) or not np.all(np.isfinite(arr)):
        raise InputError(f"{what} must be three finite numbers (x_m, y_m, heading_rad)",
                         f"options.{what}")
    return arr


class SonarRobotEnv(gym.Env[np.ndarray, np.int64]):
    """The sonar robot as a Gymnasium environment (see the module docstring).

    Parameters
    ----------
    arena
        An :class:`Arena`, a shipped arena name or a TOML path.
    robot
        Robot parameters (default: the paper's).
    sensors
        If given, the modalities of the robot's sensor suite (``robot.sensors.modalities``),
        e.g. ``("sonar", "ir", "camera")``; the observation space follows.
    start
        Where :meth:`reset` draws the pose when no ``pose`` option is given.
    near_wall_m
        The ``(min, max)`` band of ``start="near_wall"`` (default: the exploration reset band of
        :class:`~subsymbolic.config.ExplorationConfig`, 0.5–1.5 m).
    goal_tolerance_m, goal_tolerance_deg
        How close to a goal pose counts as reaching it.
    time_limit_s
        Simulated-time limit of an episode (``None``: no limit).
    render_mode
        ``None`` or ``"rgb_array"`` (a Matplotlib drawing of the arena, trajectory and robot).

    Examples
    --------
    >>> env = SonarRobotEnv("lab")
    >>> obs, info = env.reset(seed=0, options={"pose": (3.0, 1.0, 0.0)})
    >>> obs.shape, obs.dtype.name, info["pose"].tolist()
    ((16,), 'float32', [3.0, 1.0, 0.0])
    >>> obs, reward, terminated, truncated, info = env.step(0)
    >>> reward, terminated, truncated
    (0.0, False, False)
    >>> SonarRobotEnv("rich", sensors=("sonar", "ir", "camera")).observation_space.shape
    (56,)
    """

    metadata: dict[str, Any] = {"render_modes": ["rgb_array"], "render_fps": 4}  # noqa: RUF012

    def __init__(
        self,
        arena: Arena | str | os.PathLike[str] = "lab",
        robot: RobotConfig | None = None,
        *,
        sensors: Sequence[str] | None = None,
        start: StartMode = "task_area",
        near_wall_m: tuple[float, float] | None = None,
        goal_tolerance_m: float = 0.25,
        goal_tolerance_deg: float = 20.0,
        time_limit_s: float | None = None,
        render_mode: str | None = None,
    ) -> None:
        if start not in ("task_area", "near_wall"):
            raise InputError(f"start must be 'task_area' or 'near_wall', got {start!r}", "start")
        if render_mode is not None and render_mode not in self.metadata["render_modes"]:
            raise InputError(f"unsupported render_mode {render_mode!r}", "render_mode")
        if time_limit_s is not None and not (time_limit_s > 0 and math.isfinite(time_limit_s)):
            raise InputError(f"time_limit_s must be positive, got {time_limit_s!r}",
                             "time_limit_s")
        if not (goal_tolerance_m > 0 and goal_tolerance_deg > 0):
            raise InputError("goal tolerances must be positive", "goal_tolerance_m")
        if sensors is not None:
            robot = _with_sensors(robot if robot is not None else RobotConfig(), sensors)
        self.world = World(arena, robot)
        self.start: StartMode = start
        if near_wall_m is None:
            defaults = ExplorationConfig()
            near_wall_m = (defaults.reset_min_m, defaults.reset_max_m)
        self.near_wall_m = (float(near_wall_m[0]), float(near_wall_m[1]))
        self.goal_tolerance_m = float(goal_tolerance_m)
        self.goal_tolerance_deg = float(goal_tolerance_deg)
        self.time_limit_s = time_limit_s
        self.render_mode = render_mode
        high = self.world.sensors.high.astype(np.float32)
        self.action_space = spaces.Discrete(4)
        self.observation_space: spaces.Box = spaces.Box(
            low=np.zeros_like(high), high=high, shape=(self.world.n_sensors,), dtype=np.float32
        )
        self.goal: np.ndarray | None = None
        self.time_s = 0.0
        self._trajectory: list[np.ndarray] = []

    # -------------------------------------------------------------------------------------

    def _observe(self) -> np.ndarray:
        obs = self.world.sense(self.np_random).astype(np.float32)
        high = self.observation_space.high
        # float32 rounding must not push a reading outside the space
        np.clip(obs, 0.0, high, out=obs)
        return obs

    def _goal_distance(self) -> tuple[float, float]:
        assert self.goal is not None
        pose = self.world.pose
        dist = float(math.hypot(pose[0] - self.goal[0], pose[1] - self.goal[1]))
        turn = heading_difference_deg(float(pose[2]), float(self.goal[2]))
        return dist, turn

    def _info(self, duration_s: float, reflex: bool) -> dict[str, Any]:
        info: dict[str, Any] = {
            "pose": self.world.pose,
            "reflex": bool(reflex),
            "duration_s": float(duration_s),
            "time_s": float(self.time_s),
        }
        if self.goal is not None:
            info["goal_distance_m"] = self._goal_distance()[0]
        return info

    def reset(
        self, *, seed: int | None = None, options: dict[str, Any] | None = None
    ) -> tuple[np.ndarray, dict[str, Any]]:
        """Start an episode; see the module docstring for ``options``."""
        super().reset(seed=seed)
        opts = dict(options or {})
        unknown = set(opts) - _OPTION_KEYS
        if unknown:
            raise InputError(
                f"unknown reset option(s) {sorted(unknown)}; expected {sorted(_OPTION_KEYS)}",
                "options",
            )
        start = opts.get("start", self.start)
        if start not in ("task_area", "near_wall"):
            raise InputError(f"start must be 'task_area' or 'near_wall', got {start!r}",
                             "options.start")
        if opts.get("pose") is not None:
            try:
                self.world.set_pose(tuple(_as_pose(opts["pose"], "pose")))
            except InputError as e:  # the world names its argument "pose"; here it is an option
                raise InputError(e.message, "options.pose") from None
        elif start == "near_wall":
            self.world.set_pose(
                tuple(self.world.random_pose_near_wall(self.np_random, *self.near_wall_m))
            )
        else:
            self.world.set_pose(tuple(self.world.random_pose_in_task_area(self.np_random)))
        self.goal = None if opts.get("goal") is None else _as_pose(opts["goal"], "goal")
        self.time_s = 0.0
        self._trajectory = [self.world.pose]
        return self._observe(), self._info(0.0, False)

    def step(self, action: np.int64 | int) -> tuple[np.ndarray, float, bool, bool, dict[str, Any]]:
        """Execute one action; returns ``(obs, reward, terminated, truncated, info)``."""
        if not self.action_space.contains(action):
            raise InputError(f"invalid action {action!r}; expected 0..3", "action")
        out = self.world.step(int(action), self.np_random)
        self.time_s += out.duration_s
        self._trajectory.append(out.pose)
        obs = self._observe()
        reward = 0.0
        terminated = False
        if self.goal is not None:
            reward = -1.0
            dist, turn = self._goal_distance()
            terminated = dist <= self.goal_tolerance_m and turn <= self.goal_tolerance_deg
        truncated = self.time_limit_s is not None and self.time_s >= self.time_limit_s
        return obs, reward, terminated, bool(truncated), self._info(out.duration_s, out.reflex)

    def render(self) -> np.ndarray | None:
        """An RGB image of the arena, the trajectory since reset and the robot (``rgb_array``)."""
        if self.render_mode != "rgb_array":
            return None
        # Matplotlib only when a picture is asked for (an env step must stay cheap to import)
        from matplotlib.backends.backend_agg import FigureCanvasAgg
        from matplotlib.figure import Figure
        from matplotlib.patches import Circle

        from subsymbolic.world.drawing import plot_arena

        fig = Figure(figsize=(5, 4), dpi=80)
        canvas = FigureCanvasAgg(fig)
        ax = fig.add_subplot()
        tasks = None
        if self.goal is not None:
            tasks = [(self._trajectory[0], self.goal)]
        plot_arena(
            ax,
            self.world.arena,
            trajectory=np.asarray(self._trajectory),
            tasks=tasks,
            robot_radius_m=self.world.robot.radius_m,
        )
        pose = self.world.pose
        ax.add_patch(Circle((pose[0], pose[1]), self.world.robot.radius_m, fill=False,
                            color="tab:red", lw=1.5))
        ax.plot([pose[0], pose[0] + self.world.robot.radius_m * math.cos(pose[2])],
                [pose[1], pose[1] + self.world.robot.radius_m * math.sin(pose[2])],
                color="tab:red", lw=1.5)
        canvas.draw()
        image = np.asarray(canvas.buffer_rgba())[..., :3].copy()
        return image
