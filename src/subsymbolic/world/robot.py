"""The simulated robot in its arena: :class:`World` (motion, sonar, poses) and :class:`StepOutcome`.

The motion, reflex and time models are described in ``docs/robot-model.md``; the numbers come from
:class:`subsymbolic.config.RobotConfig`. The geometry runs in the Numba kernels of
:mod:`subsymbolic.world._kernels`.
"""

from __future__ import annotations

import math
import os
from collections.abc import Sequence
from typing import NamedTuple

import numpy as np

from subsymbolic.actions import N_ACTIONS
from subsymbolic.angles import wrap_angle
from subsymbolic.config import Config, RobotConfig
from subsymbolic.errors import InputError
from subsymbolic.world import _kernels as kernels
from subsymbolic.world.arena import Arena, load_arena
from subsymbolic.world.geometry import ArenaGeometry, compile_geometry
from subsymbolic.world.sensors import SensorSuite
from subsymbolic.world.sonar import SonarRing

#: Candidate points drawn per batch when sampling poses by rejection.
_BATCH = 256
#: Batches tried before giving up.
_MAX_BATCHES = 400


class StepOutcome(NamedTuple):
    """What one action did.

    Attributes
    ----------
    pose
        ``(3,)`` ``x_m, y_m, heading_rad`` after the action (heading in ``[-pi, pi)``).
    duration_s
        Simulated seconds the action took (motion plus the per-step overhead).
    reflex
        Whether the obstacle reflex stopped and reversed the action.
    """

    pose: np.ndarray
    duration_s: float
    reflex: bool


def motion_parameters(robot: RobotConfig) -> np.ndarray:
    """The motion parameter vector of :func:`subsymbolic.world._kernels.step_kernel`.

    Examples
    --------
    >>> mp = motion_parameters(RobotConfig())
    >>> float(mp[kernels.MP_FORWARD_M]), round(math.degrees(mp[kernels.MP_TURN_RAD]), 6)
    (0.5, 40.0)
    """
    m = robot.motion
    mp = np.zeros(kernels.MP_SIZE, dtype=np.float64)
    mp[kernels.MP_FORWARD_M] = m.forward_m
    mp[kernels.MP_BACKWARD_M] = m.backward_m
    mp[kernels.MP_TURN_RAD] = math.radians(m.turn_deg)
    mp[kernels.MP_TRANS_FRAC] = m.translation_noise_fraction
    mp[kernels.MP_HEADING_SD_RAD] = math.radians(m.translation_heading_noise_deg)
    mp[kernels.MP_ROT_FRAC] = m.rotation_noise_fraction
    mp[kernels.MP_REFLEX_M] = m.reflex_distance_m
    mp[kernels.MP_BACK_M] = m.reflex_back_m
    mp[kernels.MP_BACK_RAD] = math.radians(m.reflex_back_deg)
    mp[kernels.MP_LIN_SPEED] = m.linear_speed_m_s
    mp[kernels.MP_ANG_SPEED_RAD] = math.radians(m.angular_speed_deg_s)
    mp[kernels.MP_OVERHEAD_S] = m.step_overhead_s
    mp[kernels.MP_RADIUS_M] = robot.radius_m
    return mp


class World:
    """A disc robot with its sensor suite (by default the sonar ring alone) in an arena.

    Parameters
    ----------
    arena
        The arena, or a shipped arena name / TOML path passed to :func:`load_arena`.
    robot
        Robot, sonar and motion parameters; the defaults follow the paper.

    Attributes
    ----------
    arena : Arena
    robot : RobotConfig
    n_sonars : int
    n_sensors : int
        Length of a perception (:meth:`sense`): the readings of every modality of the suite.
    geometry : ArenaGeometry
        The arena compiled into contiguous arrays.
    sensors : SensorSuite
        The configured modalities (``robot.sensors``).
    sonars : SonarRing

    Notes
    -----
    The robot starts at the free point of the task area nearest to its centroid, heading 0.
    The disc never overlaps a wall or object: translations are resolved with an exact continuous
    collision test and the obstacle reflex stops them 0.20 m short of whatever is ahead.

    Examples
    --------
    >>> world = World(load_arena("lab"))
    >>> rng = np.random.default_rng(0)
    >>> world.set_pose((3.0, 1.0, 0.0))
    >>> out = world.step(0, rng)       # forward 0.5 m
    >>> out.reflex, world.sense(rng).shape
    (False, (16,))
    """

    @classmethod
    def from_config(cls, config: Config) -> World:
        """The world of a configuration: its ``arena`` and its ``robot``.

        Examples
        --------
        >>> from subsymbolic.config import Config
        >>> World.from_config(Config()).arena.name
        'lab'
        """
        return cls(config.arena, config.robot)

    def __init__(
        self, arena: Arena | str | os.PathLike[str], robot: RobotConfig | None = None
    ) -> None:
        self.arena: Arena = arena if isinstance(arena, Arena) else load_arena(arena)
        self.robot: RobotConfig = RobotConfig() if robot is None else robot
        self.geometry: ArenaGeometry = compile_geometry(self.arena)
        self.sensors: SensorSuite = SensorSuite(self.robot)
        self.sonars: SonarRing = self.sensors.sonar
        self.n_sonars: int = self.sonars.count
        self.n_sensors: int = self.sensors.size
        self._mp = motion_parameters(self.robot)
        self._radius = float(self.robot.radius_m)
        self._pose = self._initial_pose()

    def __repr__(self) -> str:
        x, y, h = self._pose
        return (
            f"World(arena={self.arena.name!r}, radius_m={self._radius}, "
            f"pose=({x:.3f}, {y:.3f}, {math.degrees(h):.1f} deg))"
        )

    def _initial_pose(self) -> np.ndarray:
        ring = self.geometry.task_area
        x0, y0 = ring.min(axis=0)
        x1, y1 = ring.max(axis=0)
        xs, ys = np.meshgrid(np.linspace(x0, x1, 41), np.linspace(y0, y1, 41))
        xs = np.ascontiguousarray(xs.ravel())
        ys = np.ascontiguousarray(ys.ravel())
        ok = self._candidates(xs, ys, ring, self._radius, math.inf)
        if not ok.any():
            raise InputError(
                f"the task area has no place where the robot (radius {self._radius} m) fits",
                self.arena.source or self.arena.name,
            )
        cx, cy = ring.mean(axis=0)
        d = np.where(ok, np.hypot(xs - cx, ys - cy), np.inf)
        i = int(np.argmin(d))
        return np.array([xs[i], ys[i], 0.0], dtype=np.float64)

    # ---------------------------------------------------------------------------------------
    # Pose

    @property
    def pose(self) -> np.ndarray:
        """A copy of the current pose ``(x_m, y_m, heading_rad)``."""
        return self._pose.copy()

    def set_pose(self, pose: Sequence[float] | np.ndarray) -> None:
        """Place the robot at ``(x_m, y_m, heading_rad)``.

        Raises
        ------
        InputError
            When ``pose`` is not three finite numbers or the disc does not fit there.

        Examples
        --------
        >>> world = World("lab")
        >>> world.set_pose((0.1, 0.1, 0.0))
        Traceback (most recent call last):
        ...
        subsymbolic.errors.InputError: pose: the robot (radius 0.2 m) does not fit at (0.100, 0.100)
        """
        try:
            x, y, h = (float(v) for v in pose)
        except (TypeError, ValueError):
            raise InputError(
                f"pose {pose!r} must be three finite numbers (x_m, y_m, heading_rad)", "pose"
            ) from None
        if not (math.isfinite(x) and math.isfinite(y) and math.isfinite(h)):
            raise InputError(
                f"pose {pose!r} must be three finite numbers (x_m, y_m, heading_rad)", "pose"
            )
        if not self.is_free(x, y):
            raise InputError(
                f"the robot (radius {self._radius} m) does not fit at ({x:.3f}, {y:.3f})", "pose"
            )
        self._pose = np.array([x, y, wrap_angle(h)], dtype=np.float64)

    # ---------------------------------------------------------------------------------------
    # Sensing and acting

    def sense(self, rng: np.random.Generator) -> np.ndarray:
        """The noisy perception at the current pose, ``(n_sensors,)`` float64: the readings of
        the suite's modalities concatenated (by default the sonar ring alone, in metres).

        Examples
        --------
        >>> world = World("lab")
        >>> r = world.sense(np.random.default_rng(1))
        >>> bool(r.min() >= 0.15 and r.max() <= 5.0)
        True
        """
        return self.sensors.read(self.geometry, self._pose, rng)

    def true_perception(self) -> np.ndarray:
        """The noise-free perception at the current pose, ``(n_sensors,)`` float64: every
        modality of the suite, where :meth:`true_ranges` is the sonar ring's alone.

        Examples
        --------
        >>> world = World("lab")  # the default suite: the sonar ring alone
        >>> bool(np.array_equal(world.true_perception(), world.true_ranges()))
        True
        >>> from subsymbolic.config import load_config
        >>> cfg = load_config(overrides=['robot.sensors.modalities=["sonar", "ir"]'])
        >>> wide = World.from_config(cfg)
        >>> wide.true_perception().shape, wide.true_ranges().shape
        ((32,), (16,))
        """
        return self.sensors.read(self.geometry, self._pose, None)

    def true_ranges(self) -> np.ndarray:
        """Noise-free sonar readings at the current pose, ``(n_sonars,)`` float64 metres.

        Examples
        --------
        >>> world = World("lab")
        >>> world.set_pose((3.5, 1.0, 0.0))
        >>> round(float(world.true_ranges()[0]), 6)  # 1.0 m to the wall minus the 0.2 m radius
        0.8
        """
        return self.sonars.read(self.geometry, self._pose, None)

    def step(self, action: int | np.integer, rng: np.random.Generator) -> StepOutcome:
        """Execute one action (0 forward, 1 backward, 2 left, 3 right) with motion noise.

        Always draws exactly three standard normals from ``rng``, so streams stay aligned
        whatever happens.

        Examples
        --------
        >>> world = World("lab")
        >>> world.set_pose((3.0, 1.0, 0.0))
        >>> out = world.step(2, np.random.default_rng(0))   # turn left ~40 deg
        >>> 35 < math.degrees(out.pose[2]) < 45
        True
        """
        a = int(action)
        if a != action or not 0 <= a < N_ACTIONS:
            raise InputError(f"unknown action {action!r}; expected 0..{N_ACTIONS - 1}", "action")
        z = rng.standard_normal(3)
        geo = self.geometry
        pose = np.empty(3, dtype=np.float64)
        duration, reflex = kernels.step_pose(
            self._pose, a, z, self._mp, geo.segments, geo.circles, geo.poly_xy, geo.poly_start,
            pose,
        )
        self._pose = pose
        return StepOutcome(pose.copy(), duration, reflex)

    # ---------------------------------------------------------------------------------------
    # Geometry queries

    def is_free(self, x: float, y: float) -> bool:
        """Whether the robot's disc fits at ``(x, y)`` (no overlap, not inside an object).

        Purely geometric: a point outside the walls counts as free too; combine with
        :meth:`in_exploration_region` where that matters.

        Examples
        --------
        >>> world = World("lab")
        >>> world.is_free(3.0, 1.0), world.is_free(4.4, 1.0)
        (True, False)
        """
        geo = self.geometry
        x = float(x)
        y = float(y)
        if not (math.isfinite(x) and math.isfinite(y)):
            return False
        c = kernels.clearance(x, y, geo.segments, geo.circles)
        return bool(c >= self._radius) and not kernels.inside_solid(
            x, y, geo.poly_xy, geo.poly_start, geo.circles
        )

    def distance_to_nearest_wall(self, x: float, y: float) -> float:
        """Distance from the point ``(x, y)`` (the robot's centre) to the nearest wall or object
        surface; negative inside a solid object.

        Examples
        --------
        >>> world = World("lab")
        >>> round(world.distance_to_nearest_wall(4.0, 1.0), 6)
        0.5
        """
        geo = self.geometry
        return float(
            kernels.signed_clearance(float(x), float(y), geo.segments, geo.circles, geo.poly_xy,
                               geo.poly_start)
        )

    def in_exploration_region(self, x: float, y: float) -> bool:
        """Whether ``(x, y)`` lies inside the arena's exploration region.

        Examples
        --------
        >>> World("lab").in_exploration_region(2.0, 2.0)
        True
        """
        return bool(kernels.point_in_polygon(float(x), float(y), self.geometry.exploration_region))

    def in_task_area(self, x: float, y: float) -> bool:
        """Whether ``(x, y)`` lies inside the arena's task area (the disc need not fit there).

        Examples
        --------
        >>> world = World("lab")
        >>> world.in_task_area(3.0, 1.0), world.in_task_area(1.0, 1.0)
        (True, False)
        """
        return bool(kernels.point_in_polygon(float(x), float(y), self.geometry.task_area))

    def inside_arena(self, x: float, y: float, directions: int = 16) -> bool:
        """Whether ``(x, y)`` is enclosed by the arena: a ray in each of ``directions`` evenly
        spaced directions meets a wall or object (a point outside a walled room, or beyond an
        open end, has a way out).

        Examples
        --------
        >>> world = World("lab")
        >>> world.inside_arena(3.0, 1.0), world.inside_arena(30.0, 1.0)
        (True, False)
        """
        x, y = float(x), float(y)
        if not (math.isfinite(x) and math.isfinite(y)):
            return False
        geo = self.geometry
        for k in range(directions):
            angle = 2.0 * math.pi * k / directions
            dx, dy = math.cos(angle), math.sin(angle)
            t, _ = kernels.ray_first_hit(x, y, dx, dy, geo.segments, geo.circles)
            if not math.isfinite(t):
                return False
        return True

    def wandered_off(self, far_from_wall_m: float) -> bool:
        """The exploration reset test at the current pose: outside the exploration region, or
        farther than ``far_from_wall_m`` from every wall and object.

        Examples
        --------
        >>> world = World("lab")
        >>> world.set_pose((3.0, 1.0, 0.0))
        >>> world.wandered_off(1.6)
        False
        """
        x, y = float(self._pose[0]), float(self._pose[1])
        return (not self.in_exploration_region(x, y)) or (
            self.distance_to_nearest_wall(x, y) > far_from_wall_m
        )

    def _candidates(
        self, xs: np.ndarray, ys: np.ndarray, region: np.ndarray, lo: float, hi: float
    ) -> np.ndarray:
        geo = self.geometry
        out = np.zeros(xs.shape[0], dtype=np.bool_)
        kernels.candidate_mask(
            xs, ys, self._radius, lo, hi, region, geo.segments, geo.circles, geo.poly_xy,
            geo.poly_start, out,
        )
        return out

    def _sample(
        self, rng: np.random.Generator, region: np.ndarray, lo: float, hi: float, what: str
    ) -> np.ndarray:
        x0, y0 = region.min(axis=0)
        x1, y1 = region.max(axis=0)
        for _ in range(_MAX_BATCHES):
            xs = rng.uniform(x0, x1, _BATCH)
            ys = rng.uniform(y0, y1, _BATCH)
            ok = self._candidates(xs, ys, region, lo, hi)
            hits = np.flatnonzero(ok)
            if hits.size:
                i = int(hits[0])
                heading = float(rng.uniform(-math.pi, math.pi))
                return np.array([xs[i], ys[i], heading], dtype=np.float64)
        raise InputError(
            f"found no free pose {what} in {_BATCH * _MAX_BATCHES} tries",
            self.arena.source or self.arena.name,
        )

    def random_pose_near_wall(
        self, rng: np.random.Generator, min_m: float, max_m: float
    ) -> np.ndarray:
        """A random free pose in the exploration region whose centre is ``min_m``..``max_m`` from
        the nearest wall or object surface, with a uniform random heading.

        The disc needs a clearance of at least its radius, so the band actually used is
        ``[max(min_m, radius_m), max_m]``. Positions are uniform over the admissible area.

        Raises
        ------
        InputError
            When the band is empty or no such pose is found.

        Examples
        --------
        >>> world = World("lab")
        >>> x, y, h = world.random_pose_near_wall(np.random.default_rng(0), 0.5, 1.5)
        >>> 0.5 <= world.distance_to_nearest_wall(x, y) <= 1.5
        True
        """
        lo, hi = float(min_m), float(max_m)
        if not (math.isfinite(lo) and math.isfinite(hi)) or lo > hi:
            raise InputError(f"need finite min_m <= max_m, got {min_m!r}, {max_m!r}", "min_m")
        lo = max(lo, self._radius)
        if lo > hi:
            raise InputError(
                f"max_m={max_m} is smaller than the robot radius {self._radius} m", "max_m"
            )
        return self._sample(
            rng, self.geometry.exploration_region, lo, hi,
            f"in the exploration region {lo:g}-{hi:g} m from a wall",
        )

    def random_pose_in_task_area(self, rng: np.random.Generator) -> np.ndarray:
        """A random free pose inside the task area (uniform position, uniform heading).

        Examples
        --------
        >>> world = World("lab")
        >>> x, y, h = world.random_pose_in_task_area(np.random.default_rng(0))
        >>> world.is_free(x, y)
        True
        """
        return self._sample(rng, self.geometry.task_area, self._radius, math.inf,
                            "in the task area")
