"""Planners by name: the built-in ones and plug-ins from other packages (docs/planners.md).

A plug-in is a *factory* published under the entry-point group ``subsymbolic.planners``::

    # the plug-in's pyproject.toml
    [project.entry-points."subsymbolic.planners"]
    greedy = "my_package:make_planner"

The entry point's name (letters, digits and ``_``) is the planner's name in
``experiment.planners`` and ``subsymbolic plan --planner``. The factory is called with one
:class:`PlannerInputs` (the map, the action-links with their counts, the perception predictor or
``None``, the :class:`~subsymbolic.config.PlannerConfig`) and returns a
:class:`~subsymbolic.planning.planners.Planner`, whose ``plan_units(start, goal, rng)`` gets the
run's :class:`numpy.random.Generator` at every replan and returns a
:class:`~subsymbolic.planning.planners.Plan` or ``None``. A built-in name always wins over a
plug-in of the same name.
"""

from __future__ import annotations

import importlib.metadata
import re
from collections.abc import Callable
from dataclasses import dataclass
from typing import Any

from subsymbolic.config import PlannerConfig
from subsymbolic.errors import InputError
from subsymbolic.planning.counted import CountedKnownPlanner, CountedPlanner, UncountedPlanner
from subsymbolic.planning.links import ActionLinks
from subsymbolic.planning.planners import (
    NeighbourhoodPlanner,
    OriginalPlanner,
    Planner,
    RbfPlanner,
)
from subsymbolic.protocols import PerceptionMap, PerceptionPredictorLike

__all__ = [
    "BUILTIN_PLANNERS",
    "ENTRY_POINT_GROUP",
    "PlannerEntry",
    "PlannerFactory",
    "PlannerInputs",
    "available_planners",
    "clear_cache",
    "planner_entry",
    "planner_names",
]

#: The entry-point group plug-in planners are published under.
ENTRY_POINT_GROUP = "subsymbolic.planners"

_NAME_RE = re.compile(r"^[A-Za-z_][A-Za-z0-9_]*$")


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
    """

    som: PerceptionMap
    links: ActionLinks
    predictor: PerceptionPredictorLike | None
    config: PlannerConfig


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
    error
        Why a plug-in cannot be used (import failure, name clash), else ``None``.
    """

    name: str
    origin: str
    description: str
    needs_predictor: bool = False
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
        loaded = _load(self._entry_point)
        if isinstance(loaded, str):
            raise InputError(f"planner {self.name!r} cannot be used: {loaded}")
        return loaded


def _first_line(obj: Any) -> str:
    doc = (getattr(obj, "__doc__", None) or "").strip()
    return doc.splitlines()[0].strip() if doc else ""


def _original(inputs: PlannerInputs) -> Planner:
    """The plain scent search of Pisokas & Nehmzow (2003): no path, no plan."""
    return OriginalPlanner(inputs.som, inputs.links)


def _neighbourhood(inputs: PlannerInputs) -> Planner:
    """Paper, section 3.1: without a path, search between growing neighbourhoods."""
    return NeighbourhoodPlanner(
        inputs.som, inputs.links, max_radius=inputs.config.neighbourhood_max_radius
    )


def _rbf(inputs: PlannerInputs) -> Planner:
    """Paper, section 3.2: RBF predictors guess the links the experience lacks."""
    if inputs.predictor is None:
        raise InputError("the rbf planner needs a perception predictor")
    return RbfPlanner(
        inputs.som,
        inputs.links,
        inputs.predictor,
        only_without_known_path=inputs.config.rbf_only_without_known_path,
        guess_units=inputs.config.rbf_guess_units,
    )


def _counted(inputs: PlannerInputs) -> Planner:
    """Beyond the paper: minimise expected actions over the links' counts (+ RBF fill)."""
    return CountedPlanner.from_config(inputs.som, inputs.links, inputs.predictor, inputs.config)


def _counted_known(inputs: PlannerInputs) -> Planner:
    """Beyond the paper: counted, unobserved (unit, action) pairs left out."""
    return CountedKnownPlanner.from_config(
        inputs.som, inputs.links, inputs.predictor, inputs.config
    )


def _uncounted(inputs: PlannerInputs) -> Planner:
    """Beyond the paper: counted's method on the de-duplicated links (count-free)."""
    return UncountedPlanner.from_config(inputs.som, inputs.links, inputs.predictor, inputs.config)


#: The built-in planners in order: the paper's three, then those beyond it.
BUILTIN_PLANNERS: tuple[PlannerEntry, ...] = tuple(
    PlannerEntry(name, "built-in", _first_line(f), needs, _factory=f)
    for name, f, needs in (
        ("original", _original, False),
        ("neighbourhood", _neighbourhood, False),
        ("rbf", _rbf, True),
        ("counted", _counted, False),
        ("counted_known", _counted_known, False),
        ("uncounted", _uncounted, False),
    )
)

_cache: dict[str, PlannerEntry] | None = None


def _load(ep: importlib.metadata.EntryPoint) -> PlannerFactory | str:
    """The entry point's object, or why it cannot be loaded."""
    try:
        obj = ep.load()
    except Exception as e:  # any import-time failure of a foreign package
        return f"importing {ep.value} failed: {type(e).__name__}: {e}"
    if not callable(obj):
        return f"{ep.value} is not callable"
    return obj


def _origin(ep: importlib.metadata.EntryPoint) -> str:
    dist = getattr(ep, "dist", None)
    who = f"{dist.name} {dist.version}" if dist is not None else "unknown distribution"
    return f"plug-in {who} ({ep.value})"


def _discover() -> dict[str, PlannerEntry]:
    entries = {e.name: e for e in BUILTIN_PLANNERS}
    eps = sorted(
        importlib.metadata.entry_points(group=ENTRY_POINT_GROUP), key=lambda ep: ep.name
    )
    for ep in eps:
        name = ep.name
        origin = _origin(ep)
        if name in entries:
            if not entries[name].builtin:
                continue  # the first distribution found wins
            shadowed = PlannerEntry(
                f"{name}", origin, "", error=f"shadowed by the built-in planner {name!r}"
            )
            entries[f"{name} (shadowed)"] = shadowed
            continue
        if not _NAME_RE.match(name):
            entries[name] = PlannerEntry(
                name, origin, "", error="a planner name must be letters, digits and '_'"
            )
            continue
        loaded = _load(ep)
        if isinstance(loaded, str):
            entries[name] = PlannerEntry(name, origin, "", error=loaded)
        else:
            entries[name] = PlannerEntry(
                name, origin, _first_line(loaded), _factory=loaded, _entry_point=ep
            )
    return entries


def clear_cache() -> None:
    """Forget the discovered plug-ins (after installing one into a running process)."""
    global _cache
    _cache = None


def available_planners() -> tuple[PlannerEntry, ...]:
    """Every registered planner: built-ins first, then plug-ins by name (broken ones too)."""
    global _cache
    if _cache is None:
        _cache = _discover()
    return tuple(_cache.values())


def planner_names() -> tuple[str, ...]:
    """Names of the usable planners: built-ins first, then plug-ins by name.

    Examples
    --------
    >>> planner_names()[:4]
    ('original', 'neighbourhood', 'rbf', 'counted')
    """
    return tuple(e.name for e in available_planners() if e.error is None)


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
