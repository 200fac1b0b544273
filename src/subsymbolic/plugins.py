"""Plug-in planners: their names and their discovery, without the planners themselves (a leaf).

A plug-in is a *factory* published under the entry-point group :data:`ENTRY_POINT_GROUP` by
another distribution (``docs/planners.md``). This module finds them, loads each behind one guard
and remembers the outcome; :mod:`subsymbolic.planning.registry` puts the built-in factories beside
them. Living on the ground floor, it lets :mod:`subsymbolic.config` check planner names without
importing the planning layer.

The discovered plug-ins are held by one :class:`PluginCatalogue` (:data:`CATALOGUE`), whose
:meth:`~PluginCatalogue.refresh` forgets them after a new distribution is installed.

Examples
--------
>>> planner_names()[:4]
('original', 'neighbourhood', 'rbf', 'counted')
"""

from __future__ import annotations

import importlib.metadata
import re
from collections.abc import Callable
from dataclasses import dataclass, field
from typing import Any, Final

__all__ = [
    "BUILTIN_PLANNER_NAMES",
    "CATALOGUE",
    "ENTRY_POINT_GROUP",
    "Plugin",
    "PluginCatalogue",
    "planner_names",
]

#: The entry-point group plug-in planners are published under.
ENTRY_POINT_GROUP: Final = "subsymbolic.planners"

#: The built-in planners' names in order: the paper's three, those beyond it, then the RBF
#: planner's controls. A built-in name always wins over a plug-in of the same name
#: (:mod:`subsymbolic.planning.registry` gives each its factory; a test checks that the two
#: agree).
BUILTIN_PLANNER_NAMES: Final = (
    "original",
    "neighbourhood",
    "rbf",
    "counted",
    "counted_known",
    "uncounted",
    "rbf_random",
    "rbf_oracle",
)

_NAME_RE: Final = re.compile(r"^[A-Za-z_][A-Za-z0-9_]*$")


@dataclass(frozen=True)
class Plugin:
    """One plug-in entry point, loaded (``factory``) or not (``error`` says why)."""

    name: str
    origin: str
    description: str = ""
    factory: Callable[..., Any] | None = None
    error: str | None = None
    entry_point: importlib.metadata.EntryPoint | None = field(default=None, compare=False)


def first_line(obj: Any) -> str:
    """The first line of ``obj``'s docstring (``""`` without one)."""
    doc = (getattr(obj, "__doc__", None) or "").strip()
    return doc.splitlines()[0].strip() if doc else ""


def load_entry_point(ep: importlib.metadata.EntryPoint) -> Callable[..., Any] | str:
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


def _discover() -> tuple[Plugin, ...]:
    found: dict[str, Plugin] = {}
    eps = sorted(
        importlib.metadata.entry_points(group=ENTRY_POINT_GROUP), key=lambda ep: ep.name
    )
    for ep in eps:
        name, origin = ep.name, _origin(ep)
        if name in BUILTIN_PLANNER_NAMES:
            key = f"{name} (shadowed)"
            if key not in found:
                found[key] = Plugin(
                    name, origin, error=f"shadowed by the built-in planner {name!r}"
                )
            continue
        if name in found:
            continue  # the first distribution found wins
        if not _NAME_RE.match(name):
            found[name] = Plugin(
                name, origin, error="a planner name must be letters, digits and '_'"
            )
            continue
        loaded = load_entry_point(ep)
        if isinstance(loaded, str):
            found[name] = Plugin(name, origin, error=loaded, entry_point=ep)
        else:
            found[name] = Plugin(
                name, origin, first_line(loaded), factory=loaded, entry_point=ep
            )
    return tuple(found.values())


class PluginCatalogue:
    """The plug-ins installed, discovered on first use and kept until :meth:`refresh`."""

    def __init__(self) -> None:
        self._plugins: tuple[Plugin, ...] | None = None

    def plugins(self) -> tuple[Plugin, ...]:
        """Every plug-in entry point by name (broken and shadowed ones too)."""
        if self._plugins is None:
            self._plugins = _discover()
        return self._plugins

    def refresh(self) -> None:
        """Forget the discovered plug-ins (after installing one into a running process)."""
        self._plugins = None


#: The one catalogue of this process.
CATALOGUE: Final = PluginCatalogue()


def planner_names() -> tuple[str, ...]:
    """Names of the usable planners: built-ins first, then loadable plug-ins by name."""
    return BUILTIN_PLANNER_NAMES + tuple(
        p.name for p in CATALOGUE.plugins() if p.error is None
    )
