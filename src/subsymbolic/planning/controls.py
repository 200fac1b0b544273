"""Controls for the RBF planner: its staged search with random guesses, or with the true ones.

The paper says the RBF planner "attempts only educated guesses" (section 4.3). Two planners make
that a measurable claim; both are :class:`~subsymbolic.planning.planners.RbfPlanner`'s search
(the same options, the same staged use of guessed links), only the guessed sources differ
(:mod:`subsymbolic.planning.guesses`):

* :class:`RandomGuessPlanner` (``rbf_random``): each guessed source uniform over the map's units,
  drawn at the first replan of every run from the run's Generator (reproducible per run). If the
  networks' guesses are educated, ``rbf`` fails less often than ``rbf_random``.
* :class:`OracleGuessPlanner` (``rbf_oracle``): each guessed source from the simulator's true
  outcome at the exploration's poses (what an ideal backward predictor of the explored places
  would answer): the ceiling the networks could reach.

A *run* is recognised by its Generator: the planner keeps the Generator of its last replan and
draws new guesses when a replan brings another one (every run of the experiment and of
:func:`subsymbolic.agent.run_task` has its own).
"""

from __future__ import annotations

from typing import TYPE_CHECKING

from subsymbolic.planning.guesses import OracleGuesses, RandomGuesses
from subsymbolic.planning.links import ActionLinks
from subsymbolic.planning.planners import _RBF, Planner, RbfPlanner
from subsymbolic.protocols import PerceptionMap

if TYPE_CHECKING:
    from subsymbolic.experience import Experience
    from subsymbolic.world.robot import World

__all__ = ["OracleGuessPlanner", "RandomGuessPlanner"]


class RandomGuessPlanner(RbfPlanner):
    """The RBF planner's search with uniformly random guessed sources (the control).

    Parameters
    ----------
    som, links, only_without_known_path, guess_units
        As for :class:`~subsymbolic.planning.planners.RbfPlanner` (the options'
        defaults: ``[planner.rbf]``).

    Examples
    --------
    >>> import numpy as np
    >>> from subsymbolic.perception.som import SelfOrganisingMap
    >>> ring = SelfOrganisingMap(rows=1, cols=6)  # the grid is all it reads
    >>> links = ActionLinks.from_units([0, 1], [0, 0], [1, 2], n_units=6)  # nothing reaches 5
    >>> planner = RandomGuessPlanner(ring, links)
    >>> a = planner.plan_units(0, 5, np.random.default_rng(3))
    >>> b = planner.plan_units(0, 5, np.random.default_rng(3))
    >>> a == b, a.used_guess
    (True, True)
    """

    name = "rbf_random"

    def __init__(
        self,
        som: PerceptionMap,
        links: ActionLinks,
        only_without_known_path: bool = _RBF.only_without_known_path,
        guess_units: str = _RBF.guess_units,
    ) -> None:
        Planner.__init__(self, som, links)  # RbfPlanner's own builds the predicted guesses
        self._init_guesses(RandomGuesses(self.n_units), only_without_known_path, guess_units)


class OracleGuessPlanner(RbfPlanner):
    """The RBF planner's search with the simulator's true outcomes as guesses (the ceiling).

    Parameters
    ----------
    som, links
        As for :class:`~subsymbolic.planning.planners.RbfPlanner`.
    world
        The simulated world the exploration was made in (a copy of it is not needed: its pose
        is restored after the guesses are made).
    experience
        The exploration whose true poses the guesses are taken at.
    only_without_known_path, guess_units
        As for :class:`~subsymbolic.planning.planners.RbfPlanner` (``[planner.rbf]``).

    Attributes
    ----------
    oracle_ : OracleGuesses
        The guesses and how many exploration poses each unit has.
    """

    name = "rbf_oracle"

    def __init__(
        self,
        som: PerceptionMap,
        links: ActionLinks,
        world: World,
        experience: Experience,
        only_without_known_path: bool = _RBF.only_without_known_path,
        guess_units: str = _RBF.guess_units,
    ) -> None:
        Planner.__init__(self, som, links)  # RbfPlanner's own builds the predicted guesses
        self.world = world
        self.experience = experience
        self.oracle_ = OracleGuesses(som, world, experience, links.n_actions)
        self._init_guesses(self.oracle_, only_without_known_path, guess_units)
