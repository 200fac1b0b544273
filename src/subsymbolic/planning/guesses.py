"""Where the RBF planner's guessed links come from: predicted, random, or the simulator's truth.

The RBF planner (:class:`~subsymbolic.planning.planners.RbfPlanner`, paper section 3.2) gives a
unit ``w`` one guessed incoming link per action ``a``: from a *guessed source* unit ``s`` from
which ``a`` is believed to lead to ``w``. A :class:`GuessSource` supplies those sources:

:class:`PredictedGuesses` (the paper's planner, ``rbf``)
    The backward network of ``a`` predicts the perception before ``a`` from ``w``'s weight
    vector; its best matching unit is the source.
:class:`RandomGuesses` (the control ``rbf_random``)
    Every source is drawn uniformly from the map's units, from the run's Generator: what the
    staged search does with guesses that carry no information. It is the control that tells
    whether the networks' guesses are *educated* (the paper's claim, section 4.3).
:class:`OracleGuesses` (the ceiling ``rbf_oracle``)
    The simulator's true outcome where the exploration knows one: for every true pose of the
    exploration whose perception maps to ``w``, the action is undone physically (forward 0.5 m
    -> the robot stands 0.5 m behind that pose; backward -> 0.5 m ahead; left 40 deg -> it faces
    40 deg to the right; right -> 40 deg to the left), the noise-free perception there is mapped
    to its unit, and the unit most of those poses give is the source (ties: the smallest unit).
    A pose whose undone pose does not fit the robot, lies outside the arena or is not reachable
    by the straight motion is left out; a unit without such a pose gets no guess. This is what a
    perfect backward predictor of the explored places would answer.

A source returns, for the units asked about, one source per action (``-1``: no guess) -- the
predicted and random ones for any number of actions, the oracle for the sonar robot's four; the
planner drops a guess whose source is the unit itself (an action that does not leave the unit
is no link). :attr:`GuessSource.per_run` tells the planner when to ask: a source that draws from
the run's Generator is asked at the first replan of every run (so a run's guesses are its own
and reproducible from its seed), the others once, when the planner is built.
"""

from __future__ import annotations

import math
from abc import ABC, abstractmethod
from typing import TYPE_CHECKING

import numpy as np
from numpy.typing import NDArray

from subsymbolic.actions import N_ACTIONS, Action
from subsymbolic.errors import InputError
from subsymbolic.protocols import PerceptionMap, PerceptionPredictorLike

if TYPE_CHECKING:
    from subsymbolic.experience import Experience
    from subsymbolic.world.robot import World

__all__ = ["GuessSource", "OracleGuesses", "PredictedGuesses", "RandomGuesses", "undo_action"]

#: Spacing of the checks that the robot's disc fits along an undone translation, in metres.
_PATH_STEP_M = 0.05


class GuessSource(ABC):
    """Supplies the guessed source unit of each (unit, action) pair.

    Attributes
    ----------
    per_run
        Whether the guesses are drawn from the run's Generator (asked once per run) rather than
        fixed (asked once, with ``rng=None``).
    """

    per_run: bool = False

    @abstractmethod
    def guesses(
        self, units: NDArray[np.int64], n_actions: int, rng: np.random.Generator | None
    ) -> NDArray[np.int64]:
        """The guessed sources of the links into ``units``, shape ``(units.size, n_actions)``.

        Parameters
        ----------
        units
            The units that get guesses (distinct, valid unit ids).
        n_actions
            Number of actions (columns).
        rng
            The run's Generator for a :attr:`per_run` source, else ``None``.

        Returns
        -------
        ndarray of int64
            ``out[i, a]``: the unit from which action ``a`` is guessed to lead to ``units[i]``,
            or -1 for no guess.
        """


class PredictedGuesses(GuessSource):
    """The paper's guesses: each backward network's prediction, mapped to its unit.

    Parameters
    ----------
    som
        The map (``weights_``, ``bmu``).
    predictor
        ``predict(action, perceptions)``: the perceptions *before* ``action``.

    Examples
    --------
    >>> import numpy as np
    >>> class Line:  # unit u has the weight vector (u, u, ..., u)
    ...     weights_ = np.repeat(np.arange(4.0)[:, None], 16, axis=1)
    ...     def bmu(self, x):
    ...         return np.clip(np.rint(np.asarray(x)[..., 0]), 0, 3).astype(np.int64)
    >>> class MinusOne:
    ...     def predict(self, action, perceptions):
    ...         return perceptions - 1.0 - action
    >>> PredictedGuesses(Line(), MinusOne()).guesses(np.array([2, 3]), 2, None).tolist()
    [[1, 0], [2, 1]]
    """

    def __init__(self, som: PerceptionMap, predictor: PerceptionPredictorLike) -> None:
        self.som = som
        self.predictor = predictor

    def guesses(
        self, units: NDArray[np.int64], n_actions: int, rng: np.random.Generator | None
    ) -> NDArray[np.int64]:
        """See :meth:`GuessSource.guesses` (``rng`` is not used)."""
        out = np.full((units.size, n_actions), -1, dtype=np.int64)
        if units.size == 0:
            return out
        weights = np.asarray(self.som.weights_, dtype=np.float64)[units]
        for action in range(n_actions):
            before = np.asarray(self.predictor.predict(action, weights), dtype=np.float64)
            if before.shape != weights.shape:
                raise InputError(
                    f"the predictor returned shape {before.shape} for {weights.shape} perceptions "
                    f"(action {action})"
                )
            out[:, action] = np.asarray(self.som.bmu(before), dtype=np.int64).reshape(-1)
        return out


class RandomGuesses(GuessSource):
    """The control: every guessed source uniform over the map's units, from the run's stream.

    One ``rng.integers(n_units, size=(units.size, n_actions))`` call per run (row ``i`` for
    ``units[i]``), so the same seed gives the same guesses.

    Parameters
    ----------
    n_units
        Number of map units.

    Examples
    --------
    >>> import numpy as np
    >>> source = RandomGuesses(900)
    >>> a = source.guesses(np.arange(3), 4, np.random.default_rng(7))
    >>> b = source.guesses(np.arange(3), 4, np.random.default_rng(7))
    >>> a.shape, bool((a == b).all()), bool(a.min() >= 0 and a.max() < 900)
    ((3, 4), True, True)
    """

    per_run = True

    def __init__(self, n_units: int) -> None:
        if int(n_units) < 1:
            raise InputError(f"n_units must be at least 1, got {n_units}")
        self.n_units = int(n_units)

    def guesses(
        self, units: NDArray[np.int64], n_actions: int, rng: np.random.Generator | None
    ) -> NDArray[np.int64]:
        """See :meth:`GuessSource.guesses`; ``rng`` is required."""
        if rng is None:
            raise InputError("random guesses need the run's Generator")
        return rng.integers(self.n_units, size=(units.size, n_actions), dtype=np.int64)


def undo_action(
    pose: NDArray[np.float64], action: int, forward_m: float, backward_m: float, turn_deg: float
) -> NDArray[np.float64]:
    """The pose from which ``action``, executed without noise or reflex, ends at ``pose``.

    Parameters
    ----------
    pose
        ``(x_m, y_m, heading_rad)`` after the action.
    action
        0 forward, 1 backward, 2 left, 3 right (:class:`~subsymbolic.actions.Action`).
    forward_m, backward_m, turn_deg
        The actions' nominal sizes (``[robot.motion]``).

    Examples
    --------
    >>> import numpy as np
    >>> undo_action(np.array([1.0, 1.0, 0.0]), 0, 0.5, 0.5, 40.0).tolist()  # stood 0.5 m back
    [0.5, 1.0, 0.0]
    >>> round(float(np.degrees(undo_action(np.array([1.0, 1.0, 0.0]), 2, 0.5, 0.5, 40.0)[2])))
    -40
    """
    x, y, h = (float(v) for v in pose)
    a = Action(int(action))
    if a is Action.FORWARD:
        x, y = x - forward_m * math.cos(h), y - forward_m * math.sin(h)
    elif a is Action.BACKWARD:
        x, y = x + backward_m * math.cos(h), y + backward_m * math.sin(h)
    else:
        turn = math.radians(turn_deg)
        h = h - turn if a is Action.LEFT else h + turn
        h = (h + math.pi) % (2.0 * math.pi) - math.pi
    return np.array([x, y, h], dtype=np.float64)


class OracleGuesses(GuessSource):
    """The ceiling: guesses from the simulator's true outcome at the exploration's poses.

    Built once: for every unit that some exploration perception maps to (``before`` with
    ``pose_before``, ``after`` with ``pose_after``), and every action, the poses are undone
    (:func:`undo_action`), sensed noise-free in ``world`` and mapped to their units; the most
    frequent unit is the source (ties: the smallest). See the module docstring for which undone
    poses count. The world's pose is restored afterwards.

    Parameters
    ----------
    som
        The map (``bmu``, ``rows``, ``cols``).
    world
        The simulated world the exploration was made in (its arena and robot).
    experience
        The exploration: perceptions and their true poses.
    n_actions
        Number of actions: the sonar robot's four (the only ones it knows how to undo).

    Attributes
    ----------
    table_ : ndarray of int64, shape (n_units, n_actions)
        The source of each (unit, action) pair, -1 where no pose of the unit gives one.
    poses_per_unit_ : ndarray of int64, shape (n_units,)
        Distinct exploration poses whose perception maps to each unit.
    """

    def __init__(
        self, som: PerceptionMap, world: World, experience: Experience, n_actions: int
    ) -> None:
        if int(n_actions) != N_ACTIONS or experience.n_actions != N_ACTIONS:
            raise InputError(
                f"the oracle undoes the sonar robot's {N_ACTIONS} actions; these data have "
                f"{experience.n_actions} and the links {int(n_actions)}"
            )
        source = experience.metadata.get("source", "simulation")
        if source != "simulation":
            raise InputError(
                f"the oracle needs an exploration made in the simulator; this one comes from "
                f"{source!r}, whose poses are not the world's"
            )
        if experience.n_sensors != world.n_sensors:
            raise InputError(
                f"the exploration has perceptions of {experience.n_sensors} readings but the "
                f"world's robot gives {world.n_sensors}: the oracle needs the world the "
                "exploration was made in"
            )
        self.som = som
        self.world = world
        self.experience = experience
        n_units = int(som.rows) * int(som.cols)
        units = np.concatenate(
            [
                np.asarray(som.bmu(experience.before), dtype=np.int64).reshape(-1),
                np.asarray(som.bmu(experience.after), dtype=np.int64).reshape(-1),
            ]
        )
        poses = np.concatenate([experience.pose_before, experience.pose_after])
        keyed = np.unique(np.column_stack([units.astype(np.float64), poses]), axis=0)
        units, poses = keyed[:, 0].astype(np.int64), keyed[:, 1:]
        self.poses_per_unit_ = np.bincount(units, minlength=n_units).astype(np.int64)
        self.table_ = self._truth(units, poses, n_units, int(n_actions))

    def _fits_path(self, start: NDArray[np.float64], end: NDArray[np.float64]) -> bool:
        """Whether the disc fits at ``start``, inside the arena, and all along to ``end``."""
        world = self.world
        x0, y0, x1, y1 = float(start[0]), float(start[1]), float(end[0]), float(end[1])
        if not (world.is_free(x0, y0) and world.inside_arena(x0, y0)):
            return False
        n = max(1, math.ceil(math.hypot(x1 - x0, y1 - y0) / _PATH_STEP_M))
        return all(
            world.is_free(x0 + (x1 - x0) * k / n, y0 + (y1 - y0) * k / n) for k in range(1, n)
        )

    def _truth(
        self, units: NDArray[np.int64], poses: NDArray[np.float64], n_units: int, n_actions: int
    ) -> NDArray[np.int64]:
        motion = self.world.robot.motion
        world = self.world
        saved = world.pose
        table = np.full((n_units, n_actions), -1, dtype=np.int64)
        try:
            for action in range(n_actions):
                sensed: list[NDArray[np.float64]] = []
                owners: list[int] = []
                for unit, pose in zip(units.tolist(), poses, strict=True):
                    undone = undo_action(
                        pose, action, motion.forward_m, motion.backward_m, motion.turn_deg
                    )
                    if not self._fits_path(undone, pose):
                        continue
                    world.set_pose(undone)
                    sensed.append(world.true_perception())
                    owners.append(unit)
                if not sensed:
                    continue
                sources = np.asarray(self.som.bmu(np.stack(sensed)), dtype=np.int64).reshape(-1)
                pairs, counts = np.unique(
                    np.asarray(owners, dtype=np.int64) * n_units + sources, return_counts=True
                )
                owner, source = pairs // n_units, pairs % n_units
                order = np.lexsort((source, -counts, owner))  # most frequent, then smallest
                first = order[np.r_[True, owner[order][1:] != owner[order][:-1]]]
                table[owner[first], action] = source[first]
        finally:
            world.set_pose(saved)
        return table

    def guesses(
        self, units: NDArray[np.int64], n_actions: int, rng: np.random.Generator | None
    ) -> NDArray[np.int64]:
        """See :meth:`GuessSource.guesses` (``rng`` is not used)."""
        if n_actions != self.table_.shape[1]:
            raise InputError(
                f"the oracle was built for {self.table_.shape[1]} actions, not {n_actions}"
            )
        return self.table_[units].copy()
