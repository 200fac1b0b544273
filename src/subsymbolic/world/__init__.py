"""The simulated world: arenas, the disc robot with its sensor suite (the sonar ring, optionally an
infrared ring and a colour camera), and a Gymnasium environment.

Importing this package is cheap (it loads neither Numba, the arenas nor Gymnasium): it registers
the Gymnasium environment ``subsymbolic/SonarRobot-v0`` -- at once if Gymnasium is loaded already,
else as soon as anything imports it -- and loads the modules behind :class:`World`,
:class:`Arena`, :class:`SensorSuite`, :class:`SonarRobotEnv` and friends on first use.

Examples
--------
>>> import numpy as np
>>> from subsymbolic.world import World, load_arena
>>> world = World(load_arena("lab"))
>>> rng = np.random.default_rng(0)
>>> world.sense(rng).shape
(16,)
"""

from __future__ import annotations

import importlib
import importlib.abc
import importlib.util
import sys
from collections.abc import Sequence
from importlib.machinery import ModuleSpec
from types import ModuleType
from typing import TYPE_CHECKING, Any

#: The registered Gymnasium environment id.
ENV_ID = "subsymbolic/SonarRobot-v0"

_EXPORTS = {
    "Arena": "arena",
    "list_arenas": "arena",
    "load_arena": "arena",
    "StepOutcome": "robot",
    "World": "robot",
    "SensorSuite": "sensors",
    "SonarRobotEnv": "env",
}

if TYPE_CHECKING:
    from subsymbolic.world.arena import Arena, list_arenas, load_arena
    from subsymbolic.world.env import SonarRobotEnv
    from subsymbolic.world.robot import StepOutcome, World
    from subsymbolic.world.sensors import SensorSuite


def register_env() -> None:
    """Register :class:`SonarRobotEnv` as ``subsymbolic/SonarRobot-v0`` (idempotent).

    Examples
    --------
    >>> import gymnasium
    >>> register_env()
    >>> ENV_ID in gymnasium.registry
    True
    """
    import gymnasium

    if ENV_ID not in gymnasium.registry:
        gymnasium.register(id=ENV_ID, entry_point="subsymbolic.world.env:SonarRobotEnv")


class _RegisterWhenImported(importlib.abc.MetaPathFinder):
    """Calls :func:`register_env` right after Gymnasium is imported, whoever imports it.

    Importing Gymnasium costs a few tenths of a second, which most commands (and the worker
    processes of an experiment) never need; ``gymnasium.make`` finds the environment all the same.
    """

    def find_spec(
        self, fullname: str, path: Sequence[str] | None, target: ModuleType | None = None
    ) -> ModuleSpec | None:
        if fullname != "gymnasium":
            return None
        _unhook()
        spec = importlib.util.find_spec(fullname)  # found as it would be without this finder
        loader = None if spec is None else spec.loader
        if loader is None:
            return spec
        execute = loader.exec_module

        def exec_module(module: ModuleType) -> None:
            execute(module)
            register_env()

        loader.exec_module = exec_module  # type: ignore[method-assign]
        return spec


_HOOK = _RegisterWhenImported()


def _unhook() -> None:
    if _HOOK in sys.meta_path:
        sys.meta_path.remove(_HOOK)


def _register_now_or_on_import() -> None:
    if "gymnasium" in sys.modules:
        register_env()
    elif _HOOK not in sys.meta_path:
        sys.meta_path.insert(0, _HOOK)


def __getattr__(name: str) -> Any:
    module = _EXPORTS.get(name)
    if module is None:
        raise AttributeError(f"module {__name__!r} has no attribute {name!r}")
    value = getattr(importlib.import_module(f"{__name__}.{module}"), name)
    globals()[name] = value
    return value


def __dir__() -> list[str]:
    return sorted(set(globals()) | set(_EXPORTS))


_register_now_or_on_import()

__all__ = [
    "ENV_ID",
    "Arena",
    "SensorSuite",
    "SonarRobotEnv",
    "StepOutcome",
    "World",
    "list_arenas",
    "load_arena",
    "register_env",
]
