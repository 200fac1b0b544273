"""The structural types the layers hand each other (only those that earn their keep).

A lower layer names what it needs of a higher one's objects here instead of importing them:

* :class:`PerceptionMap` -- what planners and the agent need of the self-organising map
  (:class:`subsymbolic.perception.SelfOrganisingMap` has it all);
* :class:`PerceptionPredictorLike` -- what the RBF planner needs of the backward model
  (:class:`subsymbolic.prediction.PerceptionPredictor`);
* :class:`SensingWorld` and :class:`StepResult` -- a robot that has a pose, senses and acts;
* :class:`RobotWorld` -- what the closed loop (:func:`subsymbolic.agent.run_task`) and the task
  draw (:func:`subsymbolic.experiment.tasks.draw_tasks`) need of a world, and
  :class:`ExplorableWorld` -- what :func:`subsymbolic.exploration.explore` needs of one
  (:class:`subsymbolic.world.World` has both).

Planners are not a Protocol: they derive from :class:`subsymbolic.planning.planners.Planner`.
This module imports nothing of the package, so any module may use it.
"""

from __future__ import annotations

from collections.abc import Sequence
from typing import Any, Protocol

import numpy as np

__all__ = [
    "ExplorableWorld",
    "PerceptionMap",
    "PerceptionPredictorLike",
    "RobotWorld",
    "SensingWorld",
    "StepResult",
]


class PerceptionMap(Protocol):
    """What a planner needs of the self-organising map (perceptual space layer).

    Units are flat ints ``row * cols + col`` of a toroidal ``rows x cols`` grid.
    """

    @property
    def rows(self) -> int: ...

    @property
    def cols(self) -> int: ...

    @property
    def weights_(self) -> np.ndarray:
        """Codebook, shape ``(rows * cols, n_features)``."""
        ...

    def bmu(self, x: np.ndarray, /) -> Any:
        """Best matching unit: an int for a 1-D ``x``, an int64 array for a 2-D one."""
        ...

    def neighbourhood(self, unit: int, radius: int, /) -> np.ndarray:
        """Sorted units within toroidal Chebyshev distance ``radius`` of ``unit``."""
        ...

    def grid_distance(self, a: Any, b: Any, /) -> Any:
        """Toroidal Chebyshev distance between units (vectorised)."""
        ...


class PerceptionPredictorLike(Protocol):
    """What the RBF planner needs of the perception predictor (backward model, Fig. 3)."""

    def predict(self, action: int, perceptions: np.ndarray, /) -> np.ndarray:
        """Predict the perceptions *before* ``action`` from those after it, ``(M, F) -> (M, F)``."""
        ...


class StepResult(Protocol):
    """What one executed action returns (:class:`subsymbolic.world.robot.StepOutcome`)."""

    @property
    def pose(self) -> np.ndarray: ...

    @property
    def duration_s(self) -> float: ...

    @property
    def reflex(self) -> Any: ...


class SensingWorld(Protocol):
    """A simulated robot in an arena: pose, noisy sensing, noisy actions."""

    @property
    def pose(self) -> np.ndarray:
        """``(x_m, y_m, heading_rad)``."""
        ...

    def set_pose(self, pose: Sequence[float]) -> None: ...

    def sense(self, rng: np.random.Generator) -> np.ndarray: ...

    def step(self, action: int, rng: np.random.Generator) -> StepResult: ...


class RobotWorld(SensingWorld, Protocol):
    """A :class:`SensingWorld` with the task area that tasks are drawn from."""

    def is_free(self, x: float, y: float) -> bool: ...

    def in_task_area(self, x: float, y: float) -> bool: ...

    def random_pose_in_task_area(self, rng: np.random.Generator) -> np.ndarray: ...


class _Named(Protocol):
    @property
    def name(self) -> str: ...


class _Dumpable(Protocol):
    def model_dump(self, *, mode: str = ...) -> dict[str, Any]: ...


class ExplorableWorld(SensingWorld, Protocol):
    """A :class:`SensingWorld` with the reset rule's geometry, and names for the metadata."""

    @property
    def arena(self) -> _Named: ...

    @property
    def robot(self) -> _Dumpable: ...

    def distance_to_nearest_wall(self, x: float, y: float) -> float: ...

    def in_exploration_region(self, x: float, y: float) -> bool: ...

    def random_pose_near_wall(
        self, rng: np.random.Generator, min_m: float, max_m: float
    ) -> np.ndarray: ...
