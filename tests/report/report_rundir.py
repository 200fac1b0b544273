"""A tiny run directory for the report tests: the real tiny model, synthetic run results.

The results follow a fixed pattern (see :func:`synthetic_results`) so the tests can compute every
expected number on their own, independently of :mod:`subsymbolic.experiment.stats`.
"""

from __future__ import annotations

import json
import math
import shutil
from pathlib import Path
from typing import Any

from subsymbolic.config import Config, config_to_toml, load_config
from subsymbolic.experiment.store import ResultsStore
from subsymbolic.experiment.tasks import Task
from tiny_setup import TINY_OVERRIDES

PLANNERS = ("original", "rbf")
N_TASKS = 2
N_RUNS = 4
FAR_M = 0.5

TASKS = (
    Task(1, (3.0, 1.0, 0.0), (3.8, 1.5, math.pi / 2)),
    Task(2, (3.5, 0.6, math.pi), (2.9, 1.7, -math.pi / 2)),
)


def report_config() -> Config:
    """The tiny configuration with two planners, two tasks and four runs."""
    return load_config(
        overrides=[
            *TINY_OVERRIDES,
            f"experiment.tasks={N_TASKS}",
            f"experiment.runs={N_RUNS}",
            'experiment.planners=["original", "rbf"]',
            f"experiment.far_from_goal_m={FAR_M}",
        ]
    )


def synthetic_result(task: Task, planner_index: int, run: int) -> dict[str, Any]:
    """One run result of the fixed pattern."""
    t = task.number
    complete = (t + run + planner_index) % 3 != 0
    reason = "goal" if complete else ("no-plan" if run % 2 else "timeout")
    actions = 3 + 2 * run + t + 5 * planner_index
    final_distance = 0.9 if run == N_RUNS else 0.1 * run
    (sx, sy, sh), (gx, gy, _) = task.start, task.goal
    ex, ey = gx + final_distance, gy
    trajectory = [
        [sx + (ex - sx) * k / actions, sy + (ey - sy) * k / actions, sh + 0.1 * k]
        for k in range(actions + 1)
    ]
    return {
        "task": t,
        "planner": PLANNERS[planner_index],
        "run": run,
        "complete": complete,
        "reason": reason,
        "actions": actions,
        "sim_time_s": 3.0 * actions,
        "final_distance_m": final_distance,
        "final_heading_error_deg": 10.0,
        "guesses": planner_index * run,
        "plans": actions,
        "max_radius": 0,
        "wall_s": 0.01 * actions,
        "trajectory": trajectory,
        "actions_taken": [k % 4 for k in range(actions)],
        "radii": [0] * actions,
        "goal_unit": 1,
        "start_unit": 2,
        "reflexes": 0,
        "guess_plans": planner_index * (run + 1),
        "missing_paths": planner_index * (run + 2),
        "link_predictions": actions,
        "link_matches": actions // 3,
        "guess_link_matches": planner_index * (run // 2),
        # unit 10_000 lies on no map: a perception no exploration perception maps to
        "units": [10_000 if k % 5 == 0 else 1 for k in range(actions + 1)],
    }


def synthetic_results() -> list[dict[str, Any]]:
    """All results of the tiny experiment."""
    return [
        synthetic_result(task, pi, run)
        for task in TASKS
        for pi in range(len(PLANNERS))
        for run in range(1, N_RUNS + 1)
    ]


def write_sweep_csv(path: Path, scratch: Path) -> None:
    """An ``rbf_sweep.csv`` in the format the RBF sweep writes (via the real plot_sweep)."""
    from subsymbolic.report.rbf_figures import plot_sweep

    table: dict[str, list[Any]] = {k: [] for k in (
        "action", "action_name", "n_hidden", "n_train", "n_val", "skipped", "val_rms",
        "train_rms", "iterations", "best_iteration", "mean_val_rms")}
    names = ("forward", "backward", "left", "right")
    for a in range(4):
        for size in (3, 6, 400):
            skipped = size > 100
            table["action"].append(a)
            table["action_name"].append(names[a])
            table["n_hidden"].append(size)
            table["n_train"].append(100)
            table["n_val"].append(11)
            table["skipped"].append(skipped)
            table["val_rms"].append(math.nan if skipped else 1.0 / size + 0.1 * a)
            table["train_rms"].append(math.nan if skipped else 0.8 / size + 0.1 * a)
            table["iterations"].append(-1 if skipped else 50)
            table["best_iteration"].append(-1 if skipped else 40)
            table["mean_val_rms"].append(0.9)
    written = plot_sweep(table, scratch / "sweep.png")
    csv_file = next(p for p in written if p.suffix == ".csv")
    shutil.copyfile(csv_file, path)


def add_exploration(run: Path, seed: int, results: list[dict[str, Any]]) -> Path:
    """Give ``run`` one more finished exploration at ``seed`` with these results, as
    ``subsymbolic reproduce`` leaves it: a study of one condition under ``run/explorations/``
    (its index and the cell's ``config.toml`` and ``results.sqlite``). Returns the cell."""
    from subsymbolic.experiment.study_files import StudyFiles
    from subsymbolic.io import atomic_write_json
    from subsymbolic.studies.design import grid
    from subsymbolic.studies.study import Study

    study = Study(run / "explorations", report_config(), grid([]), [seed])
    cell = study.cells[0]
    cell.path.mkdir(parents=True)
    (cell.path / "config.toml").write_text(config_to_toml(cell.config), encoding="utf-8")
    with ResultsStore(cell.files.store_path, cell.config.fingerprint()) as store:
        for r in results:
            store.add(r)
    atomic_write_json(study.files.index, {
        "format": StudyFiles.FORMAT, "version": StudyFiles.VERSION, "design": study.design(),
        "arenas": [], "cells": {cell.key: {"done": True}},
    })
    return cell.path


def build_run_dir(
    root: Path, model_dir: Path, *, sweep: bool = True, n_results: int | None = None
) -> Path:
    """A tiny run directory under ``root``; ``n_results`` keeps only the first results (an
    experiment stopped early), ``sweep=False`` leaves out ``rbf_sweep.csv``."""
    cfg = report_config()
    run = root / "run"
    run.mkdir(parents=True)
    (run / "config.toml").write_text(config_to_toml(cfg), encoding="utf-8")
    shutil.copytree(model_dir, run / "model")
    (run / "tasks.json").write_text(json.dumps([t.to_dict() for t in TASKS]), encoding="utf-8")
    results = synthetic_results()[:n_results]
    with ResultsStore(run / "results.sqlite", cfg.fingerprint()) as store:
        for r in results:
            store.add(r)
    timings = {
        "explore_s": 1.5,
        "train_s": 2.5,
        "experiment_s": 4.0,
        "runs": len(results),
        "sim_time_s": sum(r["sim_time_s"] for r in results),
        "executor": "serial",
        "workers": None,
    }
    (run / "timings.json").write_text(json.dumps(timings), encoding="utf-8")
    if sweep:
        scratch = root / "scratch"
        scratch.mkdir()
        write_sweep_csv(run / "rbf_sweep.csv", scratch)
    return run
