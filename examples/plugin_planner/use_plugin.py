"""Use a plug-in planner: ``most_seen``, from the package beside this script.

    pip install ./examples/plugin_planner       # once: publishes the planner's entry point
    python examples/plugin_planner/use_plugin.py

A plug-in is a package with one entry point in the group ``subsymbolic.planners``: here
``pyproject.toml`` declares it and ``example_planner/__init__.py`` is the planner (the shortest
chain of action-links, the most-seen link first; ``docs/planners.md`` explains the interface).
Installed, its name works wherever a built-in planner's does: ``subsymbolic planners`` lists it,
``experiment.planners`` and ``subsymbolic plan --planner most_seen`` take it, and so do
``Model.planner`` and ``run_task`` from Python. This script trains a small model of the lab and
runs the same tasks with the plug-in and with the paper's original planner.
"""

from __future__ import annotations

import argparse
import sys

import numpy as np

from subsymbolic import InputError, explore_arena, load_config, run_task, train_model

PLUGIN = "most_seen"

#: Smaller than the paper's (2823 steps, a 30 x 30 map): seconds instead of a minute.
SMALL = [
    "exploration.steps=1200",
    "som.rows=12",
    "som.cols=12",
    "som.epochs=20",
    "som.radius_start=6",
    "experiment.time_limit_s=150",
]


def main(argv: list[str] | None = None) -> int:
    """Train a small lab model and compare the plug-in with the original planner."""
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--tasks", type=int, default=3, help="tasks to try with each planner")
    parser.add_argument("--seed", type=int, default=1, help="root seed")
    args = parser.parse_args(argv)

    config = load_config(overrides=[*SMALL, f"seed={args.seed}"])
    experience = explore_arena(config)
    model = train_model(experience, config, with_rbf=False)  # neither planner needs the networks
    try:
        planner = model.planner(PLUGIN)  # found through its entry point, like a built-in name
    except InputError as e:
        print(f"{e}\ninstall the plug-in first: pip install ./examples/plugin_planner",
              file=sys.stderr)
        return 1
    print(f"plug-in planner {planner.name!r} ({type(planner).__name__}) loaded")

    world = model.world()
    rng = np.random.default_rng(args.seed)
    for number in range(1, args.tasks + 1):
        start = tuple(world.random_pose_in_task_area(rng))  # (x_m, y_m, heading_rad)
        goal = tuple(world.random_pose_in_task_area(rng))
        outcomes = []
        for name in (PLUGIN, "original"):
            record = run_task(world, model, name, start, goal, np.random.default_rng(number))
            outcomes.append(f"{name} {record.reason} after {record.actions} actions")
        print(f"task {number}: " + "; ".join(outcomes))
    return 0


if __name__ == "__main__":
    sys.exit(main())
