"""Explore an arena of your own, train a model on it and plan in it (no ROS, no robot needed).

    python examples/user_arena/explore_and_plan.py --out two_rooms-model

The arena is ``two_rooms.toml`` beside this script (the format: ``docs/arena-format.md``; draw it
with ``subsymbolic arena show examples/user_arena/two_rooms.toml --out arena.png``). The script
lets the simulated robot explore it at random, trains the self-organising map, the action-links
and the four RBF networks on what it perceived, draws start and goal poses in the task area and
lets each of the paper's three planners try to reach the goal. ``--out`` keeps the model
directory, which the command line reads (``subsymbolic plan DIR --start ... --goal ...``,
``subsymbolic map show DIR``). The sizes are small so that it runs in seconds; ``--arena`` takes
another arena file, or a shipped arena's name.
"""

from __future__ import annotations

import argparse
import json
from pathlib import Path

import numpy as np

from subsymbolic import explore_arena, load_arena, load_config, run_task, train_model

ARENA = Path(__file__).resolve().parent / "two_rooms.toml"

#: Smaller than the paper's (2823 steps, a 30 x 30 map): seconds instead of a minute.
SMALL = [
    "exploration.steps=1200",
    "som.rows=12",
    "som.cols=12",
    "som.epochs=20",
    "som.radius_start=6",
    "rbf.max_iterations=300",
    "experiment.time_limit_s=150",
]


def main(argv: list[str] | None = None) -> None:
    """Explore, train, save the model to ``--out`` and run ``--tasks`` tasks per planner."""
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--arena", default=str(ARENA), help="arena file or shipped name")
    parser.add_argument("--out", type=Path, default=Path("two_rooms-model"), help="model folder")
    parser.add_argument("--tasks", type=int, default=2, help="tasks to try with each planner")
    parser.add_argument("--seed", type=int, default=1, help="root seed")
    args = parser.parse_args(argv)

    # the arena is a configuration value like any other (a TOML string: any path works)
    config = load_config(overrides=[*SMALL, f"arena={json.dumps(args.arena)}", f"seed={args.seed}"])
    arena = load_arena(config.arena)
    print(f"arena {arena.name}: {arena.description}")

    experience = explore_arena(config)  # the configuration's arena, steps, seed and robot
    print(f"explored: {len(experience)} perception-action-perception triples")
    model = train_model(experience, config)
    print(f"trained: {model.som.rows}x{model.som.cols} map, {model.links.n_links} action-links")
    model.save(args.out)
    print(f"model saved to {args.out}")

    world = model.world()  # a fresh world of the model's arena and robot
    rng = np.random.default_rng(args.seed)
    draw = world.random_pose_in_task_area  # (x_m, y_m, heading_rad), uniform in the task area
    tasks = [(tuple(draw(rng)), tuple(draw(rng))) for _ in range(args.tasks)]
    for number, (start, goal) in enumerate(tasks, start=1):
        print(f"task {number}: start {_pose(start)}, goal {_pose(goal)}")
        for planner in config.experiment.planners:
            record = run_task(world, model, planner, start, goal, np.random.default_rng(number))
            print(f"  {planner}: complete={record.complete} reason={record.reason} "
                  f"actions={record.actions}")


def _pose(pose: tuple[float, ...]) -> str:
    """``x,y,heading`` as ``subsymbolic plan --start`` takes it (metres, degrees)."""
    return f"{pose[0]:.2f},{pose[1]:.2f},{np.degrees(pose[2]) % 360:.0f}"


if __name__ == "__main__":
    main()
