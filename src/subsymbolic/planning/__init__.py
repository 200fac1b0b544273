"""Planning layer: action-links, scent diffusion and the three planners (paper, sections 2-3).

* :class:`ActionLinks` — the action space layer, deduplicated ``(unit, action, unit)`` links.
* :mod:`~subsymbolic.planning.diffusion` — :func:`scent` spreading and :func:`climb` plan
  extraction over plain arrays; :class:`Searcher` for repeated replans.
* :class:`OriginalPlanner`, :class:`NeighbourhoodPlanner`, :class:`RbfPlanner` and
  :func:`make_planner`, all returning a :class:`Plan` or ``None``.
"""

from subsymbolic.planning import planners as _planners
from subsymbolic.planning.diffusion import Searcher, climb, scent, scent_steps
from subsymbolic.planning.links import ActionLinks
from subsymbolic.planning.planners import *  # noqa: F403 (the planners' own __all__)
from subsymbolic.protocols import PerceptionMap, PerceptionPredictorLike

__all__ = [
    "ActionLinks",
    "PerceptionMap",
    "PerceptionPredictorLike",
    "Searcher",
    "climb",
    "scent",
    "scent_steps",
]
__all__ += _planners.__all__
