"""subsymbolic: subsymbolic action planning for mobile robots.

An implementation of Pisokas & Nehmzow, "Subsymbolic Action Planning for Mobile Robots: Do plans
need to be precise?": a simulated Magellan Pro with 16 sonars explores at random, a toroidal
self-organising map clusters its perceptions, action-links record what each motor action did, and
three planners (original, neighbourhood, RBF) find plans by scent diffusion.
"""

from __future__ import annotations

from importlib.metadata import PackageNotFoundError, version

try:
    __version__ = version("subsymbolic")
except PackageNotFoundError:  # pragma: no cover - running from a source tree
    __version__ = "0.0.0+unknown"

from subsymbolic import world as world  # registers the Gymnasium environment (cheap import)
from subsymbolic.actions import ACTION_NAMES, Action
from subsymbolic.config import Config, load_config
from subsymbolic.errors import InputError

__all__ = ["ACTION_NAMES", "Action", "Config", "InputError", "__version__", "load_config"]
