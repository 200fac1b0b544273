"""Planning layer: action-links, scent diffusion and the planners (paper, sections 2-3).

* :class:`ActionLinks` — the action space layer, deduplicated ``(unit, action, unit)`` links.
* :mod:`~subsymbolic.planning.diffusion` — :func:`scent` spreading and :func:`climb` plan
  extraction over plain arrays; :class:`Searcher` for repeated replans.
* :class:`OriginalPlanner`, :class:`NeighbourhoodPlanner`, :class:`RbfPlanner`, all returning a
  :class:`Plan` or ``None``; :func:`make_planner` builds any registered planner by name.
"""

from subsymbolic.planning.diffusion import Searcher, climb, scent
from subsymbolic.planning.links import ActionLinks
from subsymbolic.planning.planners import (
    PLANNER_NAMES,
    NeighbourhoodPlanner,
    OriginalPlanner,
    Plan,
    Planner,
    PlanStep,
    RbfPlanner,
)
from subsymbolic.planning.registry import make_planner
from subsymbolic.protocols import PerceptionMap, PerceptionPredictorLike

__all__ = [
    "PLANNER_NAMES",
    "ActionLinks",
    "NeighbourhoodPlanner",
    "OriginalPlanner",
    "PerceptionMap",
    "PerceptionPredictorLike",
    "Plan",
    "PlanStep",
    "Planner",
    "RbfPlanner",
    "Searcher",
    "climb",
    "make_planner",
    "scent",
]
