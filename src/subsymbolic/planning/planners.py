"""The three subsymbolic planners (paper, sections 2.2, 3.1, 3.2; Figs. 1-3).

All three map the start and goal perceptions to their best matching units, spread the scent
backwards from the goal unit over the action-links and climb it from the start unit
(:mod:`subsymbolic.planning.diffusion`). They differ in what they do where the experience has
gaps:

* :class:`OriginalPlanner` (Pisokas & Nehmzow 2003): the plain search; no path, no plan.
* :class:`NeighbourhoodPlanner` (section 3.1, Fig. 2): without a path, search between the
  radius-``r`` toroidal neighbourhoods of the start and of the goal unit, ``r = 1, 2, ...``, relying
  on the map's topology preservation. The first link of the path found may leave a neighbour of the
  start unit rather than the start unit itself: executing its action is an educated guess.
* :class:`RbfPlanner` (section 3.2, Fig. 3): where the known links hold no path, every unit the
  scent has reached when it stalls gets four guessed links: four RBF networks (one per action)
  predict the perception *before* each action from the unit's weight vector, and the best
  matching unit of each prediction gets a guessed link to the unit; the search then goes on.

The agent executes a plan's first action and replans (section 2.2).
"""

from __future__ import annotations

from abc import ABC, abstractmethod
from dataclasses import dataclass
from typing import Any, ClassVar, NamedTuple

import numpy as np
from numpy.typing import ArrayLike, NDArray

from subsymbolic.config import NeighbourhoodPlannerConfig, RbfPlannerConfig
from subsymbolic.errors import InputError
from subsymbolic.estimator import Estimator
from subsymbolic.planning.diffusion import Searcher, StagedSearcher
from subsymbolic.planning.guesses import GuessSource, PredictedGuesses
from subsymbolic.planning.links import ActionLinks
from subsymbolic.protocols import PerceptionMap, PerceptionPredictorLike

__all__ = [
    "PLANNER_NAMES",
    "NeighbourhoodPlanner",
    "OriginalPlanner",
    "Plan",
    "PlanStep",
    "Planner",
    "RbfPlanner",
]

#: The paper's planner names, in the paper's order (every usable name, plug-ins included:
#: :func:`subsymbolic.planning.registry.planner_names`).
PLANNER_NAMES: tuple[str, ...] = ("original", "neighbourhood", "rbf")

#: The defaults of the planners' options: the configuration is their only owner.
_NEIGHBOURHOOD = NeighbourhoodPlannerConfig()
_RBF = RbfPlannerConfig()


class PlanStep(NamedTuple):
    """One action-link of a plan."""

    source: int
    action: int
    target: int
    guessed: bool


@dataclass(frozen=True)
class Plan:
    """A chain of action-links from (near) the start unit to (near) the goal unit.

    Attributes
    ----------
    steps
        The links in execution order.
    start_unit, goal_unit
        The units of the start and goal perceptions the plan was made for.
    radius
        Neighbourhood radius the path was found at (0: between the exact units). A path found
        at ``radius >= 1`` may leave a neighbour of ``start_unit`` (then its first step is
        ``guessed``) and end on a neighbour of ``goal_unit``.
    guess_stages
        How many times the RBF planner's scent stalled and was carried on by guessed links
        (0: the observed links held the path).

    Examples
    --------
    >>> plan = Plan((PlanStep(4, 2, 5, True), PlanStep(5, 0, 7, False)), 3, 7, radius=1)
    >>> plan.length, plan.first_action, plan.first_is_guess, plan.n_guessed
    (2, 2, True, 1)
    """

    steps: tuple[PlanStep, ...]
    start_unit: int
    goal_unit: int
    radius: int = 0
    guess_stages: int = 0

    @property
    def used_guess(self) -> bool:
        """Whether any step of the plan is a guess."""
        return any(step.guessed for step in self.steps)

    @property
    def known_path(self) -> bool:
        """Whether the observed links held a path between the exact units (no search beyond)."""
        return self.radius == 0 and self.guess_stages == 0

    @property
    def length(self) -> int:
        """Number of actions (0: the start unit is the goal unit)."""
        return len(self.steps)

    @property
    def first_action(self) -> int | None:
        """The action to execute now, or ``None`` for an empty plan."""
        return self.steps[0].action if self.steps else None

    @property
    def actions(self) -> tuple[int, ...]:
        """All actions of the plan, in order."""
        return tuple(step.action for step in self.steps)

    @property
    def n_guessed(self) -> int:
        """How many steps are guesses."""
        return sum(step.guessed for step in self.steps)

    @property
    def first_is_guess(self) -> bool:
        """Whether the action to execute now is a guess."""
        return bool(self.steps) and self.steps[0].guessed


class Planner(Estimator, ABC):
    """Common interface: perceptions (or units) in, :class:`Plan` or ``None`` out.

    A planner is an :class:`~subsymbolic.estimator.Estimator`: its parameters are its
    constructor's arguments (the map and the links first), so ``type(p)(**p.get_params())`` is
    an equal planner, and :meth:`set_params` builds the planner anew with the new parameters
    (its searchers and guessed links depend on them).

    Parameters
    ----------
    som
        The trained self-organising map.
    links
        The action-links built from the exploration.
    """

    name: ClassVar[str]

    def __init__(self, som: PerceptionMap, links: ActionLinks) -> None:
        n_units = int(som.rows) * int(som.cols)
        if links.n_units != n_units:
            raise InputError(
                f"the links are over {links.n_units} units but the map has {n_units}"
            )
        self.som = som
        self.links = links
        self.n_units = n_units

    def _set_own_params(self, params: dict[str, Any]) -> None:
        """Build the planner anew with ``params`` (what it derived from the old ones goes)."""
        rebuilt = type(self)(**{**self.get_params(), **params})
        state = vars(self)
        state.clear()
        state.update(vars(rebuilt))

    def plan(
        self,
        start_perception: ArrayLike,
        goal_perception: ArrayLike,
        rng: np.random.Generator,
    ) -> Plan | None:
        """Plan from the start perception to the goal perception.

        Parameters
        ----------
        start_perception, goal_perception
            Perceptions, shape ``(n_features,)`` (16 sonar ranges in metres).
        rng
            The run's Generator (breaks ties between equally good plans).

        Returns
        -------
        Plan or None
            ``None`` when the planner finds no plan.
        """
        start = np.asarray(start_perception, dtype=np.float64)
        goal = np.asarray(goal_perception, dtype=np.float64)
        if start.ndim != 1 or goal.shape != start.shape:
            raise InputError(
                f"start and goal perceptions must be 1-D of one length, "
                f"got shapes {start.shape} and {goal.shape}"
            )
        units = np.asarray(self.som.bmu(np.stack([start, goal])), dtype=np.int64).reshape(-1)
        return self.plan_units(int(units[0]), int(units[1]), rng)

    def plan_units(self, start_unit: int, goal_unit: int, rng: np.random.Generator) -> Plan | None:
        """Plan from the start unit to the goal unit (see :meth:`plan`).

        See Also
        --------
        OriginalPlanner : its example plans between units.
        """
        start_unit, goal_unit = int(start_unit), int(goal_unit)
        for name, unit in (("start unit", start_unit), ("goal unit", goal_unit)):
            if not 0 <= unit < self.n_units:
                raise InputError(f"{name} {unit} is outside 0..{self.n_units - 1}")
        return self._plan_units(start_unit, goal_unit, rng)

    @abstractmethod
    def _plan_units(self, start: int, goal: int, rng: np.random.Generator) -> Plan | None:
        """Plan between two valid units."""

    def __repr__(self) -> str:
        return f"{type(self).__name__}({self.links!r})"


class _Steps:
    """Turns link ids into plan steps, making each link's :class:`PlanStep` once."""

    def __init__(self, links: ActionLinks) -> None:
        self.links = links
        self._made: dict[int, PlanStep] = {}

    def __call__(self, ids: NDArray[np.integer[Any]], start: int) -> tuple[PlanStep, ...]:
        """The steps of links ``ids``; a first step not leaving ``start`` is a guess."""
        made = self._made
        steps = []
        for j in ids.tolist():
            step = made.get(j)
            if step is None:
                links = self.links
                step = made[j] = PlanStep(
                    int(links.source[j]),
                    int(links.action[j]),
                    int(links.target[j]),
                    bool(links.guessed[j]),
                )
            steps.append(step)
        if steps and steps[0].source != start:
            steps[0] = steps[0]._replace(guessed=True)
        return tuple(steps)


class OriginalPlanner(Planner):
    """The plain scent search of Pisokas & Nehmzow (2003): no path, no plan.

    Parameters
    ----------
    som
        The trained self-organising map.
    links
        The action-links.

    Examples
    --------
    >>> import numpy as np
    >>> from subsymbolic.perception.som import SelfOrganisingMap
    >>> ring = SelfOrganisingMap(rows=1, cols=4)  # the grid is all it reads
    >>> links = ActionLinks.from_units([0, 1], [0, 3], [1, 2], n_units=4)
    >>> planner = OriginalPlanner(ring, links)
    >>> plan = planner.plan_units(0, 2, np.random.default_rng(0))
    >>> plan.actions, plan.steps[-1].target
    ((0, 3), 2)
    >>> planner.plan_units(0, 3, np.random.default_rng(0)) is None
    True
    """

    name = "original"

    def __init__(self, som: PerceptionMap, links: ActionLinks) -> None:
        super().__init__(som, links)
        self._searcher = Searcher.from_links(links)
        self._steps = _Steps(links)

    def _plan_units(self, start: int, goal: int, rng: np.random.Generator) -> Plan | None:
        ids = self._searcher.path(start, goal, rng)
        if ids is None:
            return None
        return Plan(self._steps(ids, start), start, goal, 0)


class NeighbourhoodPlanner(Planner):
    """Exploit the topology preservation of the map (paper, section 3.1, Fig. 2).

    If there is no path from the start unit to the goal unit, paths are sought from any unit of
    the radius-``r`` toroidal neighbourhood of the start unit to any unit of that of the goal
    unit, for ``r = 1, 2, ...`` until one is found, the neighbourhoods cover the map
    (``r = max(rows, cols) // 2``) or ``max_radius`` is reached. Of the paths at the first
    successful radius the planner takes the shortest (at least one link, also where the two
    neighbourhoods overlap); ties go to the path whose first unit is nearest (grid distance) to
    the start unit, then to the Generator. The first step is marked ``guessed`` when it leaves a
    neighbour unit rather than the start unit: executing its action from the start is the
    paper's educated guess.

    Parameters
    ----------
    som
        The trained self-organising map (``neighbourhood``, ``grid_distance``).
    links
        The action-links.
    max_radius
        Largest neighbourhood radius to try; ``None`` for up to the whole map (default:
        ``[planner.neighbourhood]`` of the configuration).

    Examples
    --------
    >>> import numpy as np
    >>> from subsymbolic.perception.som import SelfOrganisingMap
    >>> ring = SelfOrganisingMap(rows=1, cols=6)  # the grid is all it reads
    >>> links = ActionLinks.from_units([1, 2], [0, 0], [2, 3], n_units=6)  # nothing reaches 4
    >>> plan = NeighbourhoodPlanner(ring, links).plan_units(1, 4, np.random.default_rng(0))
    >>> plan.radius, plan.actions, plan.steps[0].source, plan.first_is_guess
    (1, (0,), 2, True)
    """

    name = "neighbourhood"

    def __init__(
        self,
        som: PerceptionMap,
        links: ActionLinks,
        max_radius: int | None = _NEIGHBOURHOOD.max_radius,
    ) -> None:
        super().__init__(som, links)
        if max_radius is not None and int(max_radius) < 1:
            raise InputError(f"max_radius must be at least 1 or None, got {max_radius}")
        self.max_radius = None if max_radius is None else int(max_radius)
        self._searcher = Searcher.from_links(links)
        self._steps = _Steps(links)

    @property
    def radius_limit(self) -> int:
        """The largest radius tried: the whole map, or ``max_radius`` if smaller."""
        cover = max(int(self.som.rows), int(self.som.cols)) // 2
        return cover if self.max_radius is None else min(cover, self.max_radius)

    def _plan_units(self, start: int, goal: int, rng: np.random.Generator) -> Plan | None:
        ids = self._searcher.path(start, goal, rng)
        if ids is not None:
            return Plan(self._steps(ids, start), start, goal, 0)
        searcher = self._searcher
        for radius in range(1, self.radius_limit + 1):
            goals = np.asarray(self.som.neighbourhood(goal, radius))
            starts = np.asarray(self.som.neighbourhood(start, radius))
            try:
                length = searcher.spread(goals, starts)
                if length < 0:
                    continue
                candidates = searcher.best_starts(starts, length)
                dist = np.asarray(self.som.grid_distance(start, candidates)).reshape(-1)
                nearest = candidates[dist == dist.min()]
                first = int(nearest[rng.integers(nearest.size)]) if nearest.size > 1 else int(
                    nearest[0]
                )
                ids = searcher.climb(first, length, rng)
            finally:
                searcher.clear()
            if ids is None:  # pragma: no cover - a spread always has a climbable path
                raise RuntimeError("scent climb failed on a reached start unit")
            return Plan(self._steps(ids, start), start, goal, radius)
        return None


class RbfPlanner(Planner):
    """Complete missing links with RBF perception predictors (paper, section 3.2, Fig. 3).

    When the observed links hold no path from the start to the goal, the search goes on with
    guessed links: the networks (one per action of the links: the sonar robot's four, or a
    Gymnasium environment's) predict the perception *before* each action from a unit's weight
    vector, and the best matching unit of each prediction gets a guessed link, labelled with
    that action, to the unit (none where it is the unit itself).
    Which units get guesses is the reading of section 3.2 (``guess_units``):

    ``"scented"`` (default; ``DESIGN.md``, ``docs/paper-reading.md``)
        The scent spreads from the goal over the known links; once it stops, none of the units
        it has reached has a link towards it that the scent has not used, so every one of them
        gets its guessed links (one per action) and the search continues "as usual" from their
        sources, over the known links; where it stops again, the units reached since get
        theirs, and so on, until the start is scented or nothing new is
        (:class:`~subsymbolic.planning.diffusion.StagedSearcher`). A known link is always
        preferred: a guess enters a plan only where the known links give no way on.
    ``"no-incoming"``
        Only units that no link points to get guesses (§3.2 read literally). The scent can enter
        such a unit only when it is the goal, so the guesses are almost never usable.

    A unit's guesses depend only on its weight vector, so they are made once, at construction
    (one batched prediction per action and one batched best-matching-unit call); a replan never
    calls the networks. The guesses come from a
    :class:`~subsymbolic.planning.guesses.GuessSource` (here
    :class:`~subsymbolic.planning.guesses.PredictedGuesses`); the controls of
    :mod:`subsymbolic.planning.controls` run the same search with random guesses (drawn once
    per run, at its first replan, from the run's Generator) or with the simulator's truth.

    Parameters
    ----------
    som
        The trained self-organising map.
    links
        The observed action-links.
    predictor
        The backward perception predictor: one network per action of ``links`` (a predictor
        that says how many it has, ``n_actions_``, must have ``links.n_actions``).
    only_without_known_path
        Employ the networks only when the observed links hold no path from start to goal (the
        caption of the paper's Fig. 3); a known path is then planned exactly as the original
        planner does. ``False`` searches the known and all guessed links together every time,
        so a guessed link may shorten a plan that the known links could make.
    guess_units
        ``"scented"`` or ``"no-incoming"`` (see above). The defaults of both options are
        ``[planner.rbf]``'s (:class:`~subsymbolic.config.RbfPlannerConfig`).

    Attributes
    ----------
    links_ : ActionLinks
        The observed links plus every guessed one (``links_.guessed``).
    guess_sources_ : ndarray of int64, shape (n_units, n_actions)
        The guessed source of the link labelled ``a`` into unit ``w`` (-1: none). For guesses
        drawn per run, those of the last run (all -1 before the first).

    Examples
    --------
    >>> import numpy as np
    >>> from subsymbolic.perception.som import SelfOrganisingMap
    >>> weights = np.repeat(np.arange(4.0)[:, None], 16, axis=1)  # unit u: (u, u, ..., u)
    >>> line = SelfOrganisingMap.from_arrays({"weights": weights, "grid_shape": [1, 4]})
    >>> class MinusOne:  # every action was taken at the unit before
    ...     def predict(self, action, perceptions):
    ...         return perceptions - 1.0
    >>> links = ActionLinks.from_units([0, 1], [0, 0], [1, 2], n_units=4)  # nothing reaches 3
    >>> plan = RbfPlanner(line, links, MinusOne()).plan_units(0, 3, np.random.default_rng(0))
    >>> [(s.source, s.target, s.guessed) for s in plan.steps], plan.guess_stages
    ([(0, 1, False), (1, 2, False), (2, 3, True)], 1)
    """

    name = "rbf"

    #: The readings of section 3.2 (``guess_units``).
    GUESS_UNITS: ClassVar[tuple[str, ...]] = ("scented", "no-incoming")

    def __init__(
        self,
        som: PerceptionMap,
        links: ActionLinks,
        predictor: PerceptionPredictorLike,
        only_without_known_path: bool = _RBF.only_without_known_path,
        guess_units: str = _RBF.guess_units,
    ) -> None:
        super().__init__(som, links)
        n_networks = getattr(predictor, "n_actions_", None)
        if isinstance(n_networks, int) and n_networks != links.n_actions:
            raise InputError(
                f"the predictor has {n_networks} networks but the action-links have "
                f"{links.n_actions} actions (one network per action)"
            )
        self.predictor = predictor
        self._init_guesses(PredictedGuesses(som, predictor), only_without_known_path, guess_units)

    def _init_guesses(
        self, source: GuessSource, only_without_known_path: bool, guess_units: str
    ) -> None:
        """Take the planner's options and its guess source; make fixed guesses now."""
        if guess_units not in self.GUESS_UNITS:
            raise InputError(
                f"guess_units must be one of {', '.join(self.GUESS_UNITS)}, got {guess_units!r}"
            )
        self.only_without_known_path = bool(only_without_known_path)
        self.guess_units = guess_units
        self._source = source
        self._units = (
            np.arange(self.n_units, dtype=np.int64)
            if guess_units == "scented"
            else self.links.units_without_incoming()
        )
        self._known_searcher = Searcher.from_links(self.links)
        self._known_steps = _Steps(self.links)
        self._run_rng: np.random.Generator | None = None
        fixed = None if source.per_run else source.guesses(self._units, self.links.n_actions, None)
        self._use_guesses(fixed)

    def _use_guesses(self, sources: NDArray[np.int64] | None) -> None:
        """Build the guessed links from the sources of :attr:`_units` (``None``: no guesses)."""
        units = self._units
        table = np.full((self.n_units, self.links.n_actions), -1, dtype=np.int64)
        if sources is not None and units.size:
            sources = np.asarray(sources, dtype=np.int64)
            if sources.shape != (units.size, self.links.n_actions):
                raise InputError(
                    f"the guess source returned shape {sources.shape} for {units.size} units "
                    f"and {self.links.n_actions} actions"
                )
            if sources.min() < -1 or sources.max() >= self.n_units:
                raise InputError(f"the guess source gave a unit outside -1..{self.n_units - 1}")
            table[units] = np.where(sources != units[:, None], sources, -1)
        self.guess_sources_ = table
        w, a = np.nonzero(table >= 0)
        rows = np.column_stack([table[w, a], a, w])
        self.links_ = self.links.with_extra(rows)
        self._searcher = Searcher.from_links(self.links_)
        self._steps = _Steps(self.links_)
        self._staged = StagedSearcher(self.links_, table)

    def _plan_units(self, start: int, goal: int, rng: np.random.Generator) -> Plan | None:
        if self._source.per_run and rng is not self._run_rng:  # a new run: its own guesses
            self._run_rng = rng
            self._use_guesses(self._source.guesses(self._units, self.links.n_actions, rng))
        if self.only_without_known_path:
            known = self._known_searcher.path(start, goal, rng)
            if known is not None:
                return Plan(self._known_steps(known, start), start, goal, 0)
            if self.guess_units == "scented":
                ids = self._staged.path(start, goal, rng)
                if ids is None:
                    return None
                stages = self._staged.last_stages
                return Plan(self._steps(ids, start), start, goal, 0, guess_stages=stages)
        ids = self._searcher.path(start, goal, rng)
        if ids is None:
            return None
        steps = self._steps(ids, start)
        used = any(step.guessed for step in steps)
        return Plan(steps, start, goal, 0, guess_stages=int(used))
