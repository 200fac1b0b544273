"""The simulated world: arenas, the disc robot with its sensor suite (the sonar ring, optionally an
infrared ring and a colour camera), and a Gymnasium environment.

Importing this package is cheap (it does not load Numba or the arenas): it registers the
Gymnasium environment ``subsymbolic/SonarRobot-v0`` and loads the modules behind :class:`World`,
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


def __getattr__(name: str) -> Any:
    module = _EXPORTS.get(name)
    if module is None:
        raise AttributeError(f"module {__name__!r} has no attribute {name!r}")
    value = getattr(importlib.import_module(f"{__name__}.{module}"), name)
    globals()[name] = value
    return value


def __dir__() -> list[str]:
    return sorted(set(globals()) | set(_EXPORTS))


register_env()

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
