"""Planners by name: the built-in ones and plug-ins from other packages (docs/planners.md).

A plug-in is a *factory* published under the entry-point group ``subsymbolic.planners``::

    # the plug-in's pyproject.toml
    [project.entry-points."subsymbolic.planners"]
    greedy = "my_package:make_planner"

The entry point's name (letters, digits and ``_``) is the planner's name in
``experiment.planners`` and ``subsymbolic plan --planner``. The factory is called with one
:class:`PlannerInputs` (the map, the action-links with their counts, the perception predictor or
``None``, the :class:`~subsymbolic.config.PlannerConfig`, and where the caller has them the
exploration and its simulated world) and returns a
:class:`~subsymbolic.planning.planners.Planner`, whose ``plan_units(start, goal, rng)`` gets the
run's :class:`numpy.random.Generator` at every replan and returns a
:class:`~subsymbolic.planning.planners.Plan` or ``None``. A built-in name always wins over a
plug-in of the same name.
"""

from __future__ import annotations

import importlib.metadata
from collections.abc import Callable
from dataclasses import dataclass
from typing import TYPE_CHECKING

from subsymbolic.config import PlannerConfig
from subsymbolic.errors import InputError
from subsymbolic.planning.controls import OracleGuessPlanner, RandomGuessPlanner
from subsymbolic.planning.counted import CountedKnownPlanner, CountedPlanner, UncountedPlanner
from subsymbolic.planning.links import ActionLinks
from subsymbolic.planning.planners import (
    NeighbourhoodPlanner,
    OriginalPlanner,
    Planner,
    RbfPlanner,
)
from subsymbolic.plugins import (
    BUILTIN_PLANNER_NAMES,
    CATALOGUE,
    ENTRY_POINT_GROUP,
    first_line,
    load_entry_point,
    planner_names,
    plugin_guard,
)
from subsymbolic.protocols import PerceptionMap, PerceptionPredictorLike

if TYPE_CHECKING:
    from subsymbolic.experience import Experience
    from subsymbolic.world.robot import World

__all__ = [
    "BUILTIN_PLANNERS",
    "ENTRY_POINT_GROUP",
    "PlannerEntry",
    "PlannerFactory",
    "PlannerInputs",
    "available_planners",
    "clear_cache",
    "make_planner",
    "planner_entry",
    "planner_names",
]


@dataclass(frozen=True)
class PlannerInputs:
    """What a planner factory receives.

    Attributes
    ----------
    som
        The trained map (:class:`~subsymbolic.planning.planners.PerceptionMap`: ``rows``,
        ``cols``, ``weights_``, ``bmu``, ``neighbourhood``, ``grid_distance``).
    links
        The observed action-links (:class:`ActionLinks`): ``source``, ``action``, ``target``,
        ``count`` and the self-links ``self_unit``, ``self_action``, ``self_count``, with CSR
        indexes ``out_indptr``/``in_indptr``.
    predictor
        The perception predictor (``predict(action, perceptions)``), or ``None`` for a model
        trained without it.
    config
        The planner section of the configuration.
    experience
        The exploration the map and links were made from (with its true poses), or ``None``
        (:meth:`subsymbolic.model.Model.planner` gives it).
    world
        The simulated world the exploration was made in, or ``None``
        (:meth:`subsymbolic.model.Model.planner` gives it to the planners that need it).
    """

    som: PerceptionMap
    links: ActionLinks
    predictor: PerceptionPredictorLike | None
    config: PlannerConfig
    experience: Experience | None = None
    world: World | None = None


#: A planner factory: :class:`PlannerInputs` in, a :class:`Planner` out.
PlannerFactory = Callable[[PlannerInputs], Planner]


@dataclass(frozen=True)
class PlannerEntry:
    """One registered planner.

    Attributes
    ----------
    name
        The planner's name.
    origin
        ``"built-in"`` or ``"plug-in <distribution> <version> (<module:attr>)"``.
    description
        First line of the factory's docstring.
    needs_predictor
        Built-ins only: the planner cannot work without the perception predictor.
    needs_world
        Built-ins only: the planner needs the exploration and its simulated world
        (:attr:`PlannerInputs.experience`, :attr:`PlannerInputs.world`).
    error
        Why a plug-in cannot be used (import failure, name clash), else ``None``.
    """

    name: str
    origin: str
    description: str
    needs_predictor: bool = False
    needs_world: bool = False
    error: str | None = None
    _factory: PlannerFactory | None = None
    _entry_point: importlib.metadata.EntryPoint | None = None

    @property
    def builtin(self) -> bool:
        """Whether the planner ships with subsymbolic."""
        return self.origin == "built-in"

    def factory(self) -> PlannerFactory:
        """The factory (a plug-in's is imported here)."""
        if self.error is not None:
            raise InputError(f"planner {self.name!r} cannot be used: {self.error}")
        if self._factory is not None:
            return self._factory
        assert self._entry_point is not None
        loaded = load_entry_point(self._entry_point)
        if isinstance(loaded, str):
            raise InputError(f"planner {self.name!r} cannot be used: {loaded}")
        return loaded


def _original(inputs: PlannerInputs) -> Planner:
    """The plain scent search of Pisokas & Nehmzow (2003): no path, no plan."""
    return OriginalPlanner(inputs.som, inputs.links)


def _neighbourhood(inputs: PlannerInputs) -> Planner:
    """Paper, section 3.1: without a path, search between growing neighbourhoods."""
    options = inputs.config.neighbourhood.model_dump()
    return NeighbourhoodPlanner(inputs.som, inputs.links, **options)


def _rbf(inputs: PlannerInputs) -> Planner:
    """Paper, section 3.2: RBF predictors guess the links the experience lacks."""
    if inputs.predictor is None:
        raise InputError("the rbf planner needs a perception predictor")
    options = inputs.config.rbf.model_dump()
    return RbfPlanner(inputs.som, inputs.links, inputs.predictor, **options)


def _rbf_random(inputs: PlannerInputs) -> Planner:
    """Control: the rbf planner's search with uniformly random guesses (per run)."""
    options = inputs.config.rbf.model_dump()
    return RandomGuessPlanner(inputs.som, inputs.links, **options)


def _rbf_oracle(inputs: PlannerInputs) -> Planner:
    """Ceiling: the rbf planner's search with the simulator's true outcomes as guesses."""
    if inputs.world is None or inputs.experience is None:
        raise InputError(
            "the rbf_oracle planner needs the exploration and its simulated world "
            "(build it with Model.planner, or give make_planner world= and experience=)"
        )
    options = inputs.config.rbf.model_dump()
    return OracleGuessPlanner(
        inputs.som, inputs.links, inputs.world, inputs.experience, **options
    )


def _counted(inputs: PlannerInputs) -> Planner:
    """Beyond the paper: minimise expected actions over the links' counts (+ RBF fill)."""
    options = inputs.config.counted.model_dump()
    return CountedPlanner(inputs.som, inputs.links, inputs.predictor, **options)


def _counted_known(inputs: PlannerInputs) -> Planner:
    """Beyond the paper: counted, unobserved (unit, action) pairs left out."""
    options = inputs.config.counted.model_dump()
    return CountedKnownPlanner(inputs.som, inputs.links, inputs.predictor, **options)


def _uncounted(inputs: PlannerInputs) -> Planner:
    """Beyond the paper: counted's method on the de-duplicated links (count-free)."""
    options = inputs.config.counted.model_dump()
    return UncountedPlanner(inputs.som, inputs.links, inputs.predictor, **options)


#: The built-in planners in order: the paper's three, those beyond it, then the RBF planner's
#: controls (random guesses; the simulator's true outcomes).
BUILTIN_PLANNERS: tuple[PlannerEntry, ...] = tuple(
    PlannerEntry(name, "built-in", first_line(f), needs, world, _factory=f)
    for name, f, needs, world in (
        ("original", _original, False, False),
        ("neighbourhood", _neighbourhood, False, False),
        ("rbf", _rbf, True, False),
        ("counted", _counted, False, False),
        ("counted_known", _counted_known, False, False),
        ("uncounted", _uncounted, False, False),
        ("rbf_random", _rbf_random, False, False),
        ("rbf_oracle", _rbf_oracle, False, True),
    )
)

if tuple(e.name for e in BUILTIN_PLANNERS) != BUILTIN_PLANNER_NAMES:  # pragma: no cover
    raise RuntimeError("subsymbolic.plugins.BUILTIN_PLANNER_NAMES disagrees with the registry")


def clear_cache() -> None:
    """Forget the discovered plug-ins (after installing one into a running process)."""
    CATALOGUE.refresh()


def available_planners() -> tuple[PlannerEntry, ...]:
    """Every registered planner: built-ins first, then plug-ins by name (broken ones too)."""
    return BUILTIN_PLANNERS + tuple(
        PlannerEntry(
            p.name,
            p.origin,
            p.description,
            error=p.error,
            _factory=p.factory,
            _entry_point=p.entry_point,
        )
        for p in CATALOGUE.plugins()
    )


def planner_entry(name: str) -> PlannerEntry:
    """The registered planner ``name``; :class:`InputError` naming the choices otherwise.

    A built-in name is resolved without looking for plug-ins (a built-in always wins).
    """
    for entry in BUILTIN_PLANNERS:
        if entry.name == name:
            return entry
    for entry in available_planners():
        if entry.name == name and entry.error is None:
            return entry
    for entry in available_planners():
        if entry.name == name:
            raise InputError(f"planner {name!r} cannot be used: {entry.error}")
    raise InputError(
        f"unknown planner {name!r}; choose one of {', '.join(planner_names())} "
        "(`subsymbolic planners` lists them)"
    )


def make_planner(
    name: str,
    som: PerceptionMap,
    links: ActionLinks,
    predictor: PerceptionPredictorLike | None = None,
    config: PlannerConfig | None = None,
    *,
    experience: Experience | None = None,
    world: World | None = None,
) -> Planner:
    """Build a planner by name.

    Parameters
    ----------
    name
        ``"original"``, ``"neighbourhood"``, ``"rbf"``, or any other name of
        :func:`subsymbolic.planning.registry.planner_names` (built beyond the paper, or a
        plug-in of the entry-point group ``subsymbolic.planners``).
    som
        The trained self-organising map.
    links
        The observed action-links.
    predictor
        The perception predictor (required for ``"rbf"``).
    config
        The ``[planner]`` section (``config.neighbourhood.max_radius``, ...); defaults if
        ``None``.
    experience, world
        The exploration and the simulated world it was made in (required for
        ``"rbf_oracle"``).

    Returns
    -------
    Planner

    Raises
    ------
    InputError
        Unknown or broken name, ``"rbf"`` without a predictor, ``"rbf_oracle"`` without the
        world, a factory that fails on bad input
        or one that returns something other than a :class:`Planner`.

    Examples
    --------
    >>> from subsymbolic.perception.som import SelfOrganisingMap
    >>> ring = SelfOrganisingMap(rows=1, cols=4)  # the grid is all it reads
    >>> links = ActionLinks.from_units([0], [0], [1], n_units=4)
    >>> make_planner("original", ring, links).name
    'original'
    """
    # every name, the paper's three included, goes through the registry's factories
    entry = planner_entry(name)
    inputs = PlannerInputs(
        som,
        links,
        predictor,
        config if config is not None else PlannerConfig(),
        experience=experience,
        world=world,
    )
    factory = entry.factory()
    if entry.builtin:
        planner = factory(inputs)
    else:
        with plugin_guard(name, entry.origin, "its factory"):
            planner = factory(inputs)
    if not isinstance(planner, Planner):
        raise InputError(
            f"planner {name!r} ({entry.origin}) returned {type(planner).__name__}, "
            "not a subsymbolic.planning.Planner"
        )
    return planner
