"""subsymbolic: subsymbolic action planning for mobile robots.

An implementation of Pisokas & Nehmzow, "Subsymbolic Action Planning for Mobile Robots: Do plans
need to be precise?": a simulated Magellan Pro with 16 sonars explores at random, a toroidal
self-organising map clusters its perceptions, action-links record what each motor action did, and
three planners (original, neighbourhood, RBF) find plans by scent diffusion.
"""

from __future__ import annotations

from typing import TYPE_CHECKING, Any

from subsymbolic import world as world  # registers the Gymnasium environment (cheap import)
from subsymbolic.actions import ACTION_NAMES, Action
from subsymbolic.errors import InputError

#: The names a script or notebook needs, loaded on first use so that ``import subsymbolic`` stays
#: cheap (no NumPy, Numba, SciPy, Matplotlib or pydantic until they are needed: the command
#: line's ``--help`` runs on this import alone).
_LAZY: dict[str, str] = {
    "__version__": "subsymbolic._version",  # read from the installed metadata (email parsing)
    "Config": "subsymbolic.config",
    "load_config": "subsymbolic.config",
    "Arena": "subsymbolic.world.arena",
    "load_arena": "subsymbolic.world.arena",
    "list_arenas": "subsymbolic.world.arena",
    "World": "subsymbolic.world.robot",
    "SonarRobotEnv": "subsymbolic.world.env",
    "Experience": "subsymbolic.exploration",
    "explore": "subsymbolic.exploration",
    "explore_arena": "subsymbolic.exploration",
    "SelfOrganisingMap": "subsymbolic.perception.som",
    "PerceptionPredictor": "subsymbolic.prediction",
    "ActionLinks": "subsymbolic.planning",
    "Plan": "subsymbolic.planning.planners",
    "make_planner": "subsymbolic.planning.registry",
    "Model": "subsymbolic.model",
    "train_model": "subsymbolic.model",
    "RunRecord": "subsymbolic.agent",
    "run_task": "subsymbolic.agent",
    "RunDirectory": "subsymbolic.pipeline",
    "Execution": "subsymbolic.experiment.executors",
    "ResultsStore": "subsymbolic.experiment.store",
    "arrived": "subsymbolic.experiment.success",
    "Reproduction": "subsymbolic.studies.reproduction",
    "Study": "subsymbolic.studies.study",
    "quick_config": "subsymbolic.presets",
    "Planner": "subsymbolic.planning.planners",
    "PlanStep": "subsymbolic.planning.planners",
    "PlannerInputs": "subsymbolic.planning.registry",
}

if TYPE_CHECKING:
    from subsymbolic._version import __version__
    from subsymbolic.agent import RunRecord, run_task
    from subsymbolic.config import Config, load_config
    from subsymbolic.experiment.executors import Execution
    from subsymbolic.experiment.store import ResultsStore
    from subsymbolic.experiment.success import arrived
    from subsymbolic.exploration import Experience, explore, explore_arena
    from subsymbolic.model import Model, train_model
    from subsymbolic.perception.som import SelfOrganisingMap
    from subsymbolic.pipeline import RunDirectory
    from subsymbolic.planning import ActionLinks
    from subsymbolic.planning.planners import Plan, Planner, PlanStep
    from subsymbolic.planning.registry import PlannerInputs, make_planner
    from subsymbolic.prediction import PerceptionPredictor
    from subsymbolic.presets import quick_config
    from subsymbolic.studies.reproduction import Reproduction
    from subsymbolic.studies.study import Study
    from subsymbolic.world.arena import Arena, list_arenas, load_arena
    from subsymbolic.world.env import SonarRobotEnv
    from subsymbolic.world.robot import World


def __getattr__(name: str) -> Any:
    module = _LAZY.get(name)
    if module is None:
        raise AttributeError(f"module 'subsymbolic' has no attribute {name!r}")
    import importlib

    value = getattr(importlib.import_module(module), name)
    globals()[name] = value
    return value


def __dir__() -> list[str]:
    return sorted(set(globals()) | set(_LAZY))


__all__ = [
    "ACTION_NAMES",
    "Action",
    "ActionLinks",
    "Arena",
    "Config",
    "Execution",
    "Experience",
    "InputError",
    "Model",
    "PerceptionPredictor",
    "Plan",
    "PlanStep",
    "Planner",
    "PlannerInputs",
    "Reproduction",
    "ResultsStore",
    "RunDirectory",
    "RunRecord",
    "SelfOrganisingMap",
    "SonarRobotEnv",
    "Study",
    "World",
    "__version__",
    "arrived",
    "explore",
    "explore_arena",
    "list_arenas",
    "load_arena",
    "load_config",
    "make_planner",
    "quick_config",
    "run_task",
    "train_model",
]
