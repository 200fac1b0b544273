"""The structural types the layers hand each other (only those that earn their keep).

A lower layer names what it needs of a higher one's objects here instead of importing them:

* :class:`PerceptionMap` -- what planners and the agent need of the self-organising map
  (:class:`subsymbolic.perception.SelfOrganisingMap` has it all);
* :class:`PerceptionPredictorLike` -- what the RBF planner needs of the backward model
  (:class:`subsymbolic.prediction.PerceptionPredictor`);
* :class:`RobotWorld` and :class:`StepResult` -- what the closed loop
  (:func:`subsymbolic.agent.run_task`) and the task draw
  (:func:`subsymbolic.experiment.tasks.draw_tasks`) need of a world
  (:class:`subsymbolic.world.World` has it all).

Planners are not a Protocol: they derive from :class:`subsymbolic.planning.planners.Planner`.
This module imports nothing of the package, so any module may use it.
"""

from __future__ import annotations

from collections.abc import Sequence
from typing import Any, Protocol

import numpy as np

__all__ = ["PerceptionMap", "PerceptionPredictorLike", "RobotWorld", "StepResult"]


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


class RobotWorld(Protocol):
    """A simulated robot in an arena: pose, noisy sensing, noisy actions, the task area."""

    @property
    def pose(self) -> np.ndarray:
        """``(x_m, y_m, heading_rad)``."""
        ...

    def set_pose(self, pose: Sequence[float]) -> None: ...

    def sense(self, rng: np.random.Generator) -> np.ndarray: ...

    def step(self, action: int, rng: np.random.Generator) -> StepResult: ...

    def is_free(self, x: float, y: float) -> bool: ...

    def in_task_area(self, x: float, y: float) -> bool: ...

    def random_pose_in_task_area(self, rng: np.random.Generator) -> np.ndarray: ...
