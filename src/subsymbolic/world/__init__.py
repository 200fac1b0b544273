"""The simulated world: arenas, the disc robot with its sonar ring, and a Gymnasium environment.

Importing this package registers the Gymnasium environment ``subsymbolic/SonarRobot-v0``.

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

from subsymbolic.world.arena import Arena, list_arenas, load_arena
from subsymbolic.world.env import ENV_ID, SonarRobotEnv, register_env
from subsymbolic.world.robot import StepOutcome, World

register_env()

__all__ = [
    "ENV_ID",
    "Arena",
    "SonarRobotEnv",
    "StepOutcome",
    "World",
    "list_arenas",
    "load_arena",
    "register_env",
]
