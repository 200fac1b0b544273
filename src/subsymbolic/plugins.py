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

import contextlib
import importlib.metadata
import re
from collections.abc import Callable, Iterator
from dataclasses import dataclass, field
from typing import Any, Final

from subsymbolic.errors import InputError

__all__ = [
    "BUILTIN_PLANNER_NAMES",
    "CATALOGUE",
    "ENTRY_POINT_GROUP",
    "Plugin",
    "PluginCatalogue",
    "foreign_origin",
    "planner_names",
    "plugin_guard",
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


_CONTROL_RE: Final = re.compile(r"[\x00-\x1f\x7f-\x9f]")


def _escaped(text: str, limit: int = 300) -> str:
    """``text`` with control characters (ESC, line breaks, ...) shown as escapes, cut to ``limit``.

    >>> print(_escaped("red" + chr(27) + "[31m"))
    red\\x1b[31m
    """
    out = _CONTROL_RE.sub(lambda m: repr(m.group())[1:-1], text)
    return out if len(out) <= limit else out[: limit - 3] + "..."


def first_line(obj: Any) -> str:
    """The first line of ``obj``'s docstring (``""`` without one), control characters escaped."""
    try:
        doc = getattr(obj, "__doc__", None)
        doc = doc.strip() if isinstance(doc, str) else ""
    except Exception:  # a foreign object's __doc__ property may raise
        return ""
    return _escaped(doc.splitlines()[0].strip()) if doc else ""


def _failure(exc: BaseException) -> str:
    """``Type: message`` of a plug-in's exception, escaped (its ``str`` may itself fail)."""
    try:
        text = str(exc)
    except Exception:
        text = "(the exception's message cannot be shown)"
    return _escaped(f"{type(exc).__name__}: {text}" if text else type(exc).__name__)


def load_entry_point(ep: importlib.metadata.EntryPoint) -> Callable[..., Any] | str:
    """The entry point's object, or why it cannot be loaded.

    Anything the plug-in's code raises while it is imported -- ``SystemExit`` and
    ``KeyboardInterrupt`` included, which foreign code may raise on purpose -- becomes the
    returned reason: a broken plug-in never ends the program.
    """
    try:
        obj = ep.load()
    except BaseException as e:  # any import-time failure of a foreign package
        return f"importing {_escaped(ep.value)} failed: {_failure(e)}"
    if not callable(obj):
        return f"{_escaped(ep.value)} is not callable"
    return obj


def foreign_origin(obj: object) -> str | None:
    """Where an object not of subsymbolic comes from (``"plug-in <distribution> ..."``), else None.

    The plug-in entry point from the object's package if there is one, else the distribution
    that installed that package; looked up only here, on the error path.

    >>> foreign_origin(CATALOGUE) is None
    True
    """
    module = str(getattr(type(obj), "__module__", "") or "")
    top = module.partition(".")[0]
    if top == "subsymbolic":
        return None
    for plugin in CATALOGUE.plugins():  # the entry point whose package made the object
        ep = plugin.entry_point
        if ep is not None and ep.value.partition(":")[0].partition(".")[0] == top:
            return plugin.origin
    try:
        dists = importlib.metadata.packages_distributions().get(top, [])
    except Exception:
        dists = []
    who = f"{dists[0]}" if dists else "unknown distribution"
    for dist in dists[:1]:
        with contextlib.suppress(Exception):
            who = f"{dist} {importlib.metadata.version(dist)}"
    return f"plug-in {_escaped(who)} ({_escaped(module)}.{_escaped(type(obj).__qualname__)})"


@contextlib.contextmanager
def plugin_guard(name: str, origin: str, what: str) -> Iterator[None]:
    """Turn any failure of plug-in code inside the block into one :class:`InputError` line.

    Parameters
    ----------
    name
        The planner's name.
    origin
        ``"plug-in <distribution> <version> (<module:attr>)"`` (:class:`Plugin`).
    what
        What the block calls (``"its factory"``, ``"plan_units"``).

    Raises
    ------
    InputError
        ``planner 'x' (plug-in dist 1.0 (mod:make)) failed in its factory: ValueError: ...``;
        the CLI prints it as one line and exits 2. ``KeyboardInterrupt`` (the user's Ctrl-C
        while a plug-in runs) passes through untouched.

    Examples
    --------
    >>> with plugin_guard("x", "plug-in demo 1.0 (demo:make)", "its factory"):
    ...     raise SystemExit(7)
    Traceback (most recent call last):
    ...
    subsymbolic.errors.InputError: planner 'x' (plug-in demo 1.0 (demo:make)) failed in its \
factory: SystemExit: 7; fix or uninstall that distribution
    """
    try:
        yield
    except KeyboardInterrupt:
        raise
    except BaseException as e:  # any failure of foreign code, SystemExit too
        raise InputError(
            f"planner {_escaped(name)!r} ({origin}) failed in {what}: {_failure(e)}; "
            "fix or uninstall that distribution"
        ) from None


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
