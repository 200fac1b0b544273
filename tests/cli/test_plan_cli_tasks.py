"""`subsymbolic plan` on tasks chosen from the exploration itself (a noise-free world, so a visited
pose gives exactly the perception recorded there and an action exactly its recorded outcome)."""

from __future__ import annotations

import json
import math
from pathlib import Path

import numpy as np
import pytest
from typer.testing import CliRunner

from subsymbolic.cli import app
from subsymbolic.config import load_config
from subsymbolic.exploration import explore_arena
from subsymbolic.model import Model, train_model

NOISE_FREE = [
    "robot.sonar.range_noise_sd_m=0",
    "robot.sonar.range_noise_fraction=0",
    "robot.motion.translation_noise_fraction=0",
    "robot.motion.translation_heading_noise_deg=0",
    "robot.motion.rotation_noise_fraction=0",
    "exploration.steps=1500",
    "som.rows=16",
    "som.cols=16",
    "som.epochs=10",
    "som.learning_rate_step=0.1",
    "som.radius_start=8",
    "rbf.hidden_forward=15",
    "rbf.hidden_backward=15",
    "rbf.hidden_left=15",
    "rbf.hidden_right=15",
    "rbf.max_iterations=100",
]


@pytest.fixture(scope="module")
def exact_model(tmp_path_factory: pytest.TempPathFactory) -> tuple[Path, Model]:
    cfg = load_config(overrides=NOISE_FREE)
    exp = explore_arena(
        "lab", cfg.exploration.steps, seed=5, robot=cfg.robot, config=cfg.exploration
    )
    path = tmp_path_factory.mktemp("exact") / "model"
    model = train_model(exp, cfg)
    model.save(path)
    return path, model


def _pose_arg(pose: np.ndarray) -> str:
    return f"{float(pose[0])!r},{float(pose[1])!r},{math.degrees(float(pose[2]))!r}"


def _plan(
    model_dir: Path, start: np.ndarray, goal: np.ndarray, tmp_path: Path
) -> dict[str, object]:
    out = tmp_path / "record.json"
    result = CliRunner().invoke(
        app,
        [
            "plan",
            str(model_dir),
            "--start",
            _pose_arg(start),
            "--goal",
            _pose_arg(goal),
            "--planner",
            "original",
            "--json",
            str(out),
        ],
    )
    assert result.exit_code == 0, result.output
    record: dict[str, object] = json.loads(out.read_text())
    return record


def test_task_between_visited_poses_completes(
    exact_model: tuple[Path, Model], tmp_path: Path
) -> None:
    model_dir, model = exact_model
    exp, som, links = model.experience, model.som, model.links
    before_u = som.bmu(exp.before)
    after_u = som.bmu(exp.after)
    # a visited step whose units differ and are joined by exactly one link (so the plan is it)
    for i in range(exp.n_samples):
        u, v = int(before_u[i]), int(after_u[i])
        if u == v:
            continue
        out_links = links.out_target[links.out_indptr[u] : links.out_indptr[u + 1]]
        if np.count_nonzero(out_links == v) == 1:
            break
    else:
        pytest.fail("no exploration step with a unique link in the exploration")
    record = _plan(model_dir, exp.pose_before[i], exp.pose_after[i], tmp_path)
    assert record["complete"] is True and record["reason"] == "goal"
    assert record["actions"] == 1 and record["actions_taken"] == [int(exp.action[i])]


def test_goal_the_links_cannot_reach_gives_no_plan(
    exact_model: tuple[Path, Model], tmp_path: Path
) -> None:
    model_dir, model = exact_model
    exp, som, links = model.experience, model.som, model.links
    before_u = som.bmu(exp.before)
    # a visited pose whose unit no link points to (the first pose, or one just after a reset)
    starts = [i for i in range(exp.n_samples) if i == 0 or exp.reset[i]]
    unreachable = [i for i in starts if links.in_degree[int(before_u[i])] == 0]
    assert unreachable, "every reset pose's unit has an incoming link"
    goal = exp.pose_before[unreachable[0]]
    goal_unit = int(before_u[unreachable[0]])
    start_index = next(i for i in range(exp.n_samples) if int(before_u[i]) != goal_unit)
    record = _plan(model_dir, exp.pose_before[start_index], goal, tmp_path)
    assert record["complete"] is False and record["reason"] == "no-plan"
    assert record["actions"] == 0


def test_unreachable_goal_neighbourhood_and_rbf_still_plan(exact_model: tuple[Path, Model]) -> None:
    """The paper's point (section 2.3): a goal the links cannot reach stops the original
    planner, while the neighbourhood and RBF planners still produce a plan towards it."""
    from subsymbolic.world import World, load_arena

    _, model = exact_model
    exp, som, links = model.experience, model.som, model.links
    before_u = som.bmu(exp.before)
    goals = [
        i
        for i in range(exp.n_samples)
        if (i == 0 or exp.reset[i]) and links.in_degree[int(before_u[i])] == 0
    ]
    assert goals
    world = World(load_arena("lab"), model.config.robot)
    rng = np.random.default_rng(0)
    world.set_pose(exp.pose_before[goals[0]])
    goal_perception = world.sense(rng)
    planners = {name: model.planner(name) for name in ("original", "neighbourhood", "rbf")}
    planned = {name: 0 for name in planners}
    starts = [i for i in range(0, exp.n_samples, 25) if int(before_u[i]) != int(before_u[goals[0]])]
    for i in starts:
        for name, planner in planners.items():
            planned[name] += planner.plan(exp.before[i], goal_perception, rng) is not None
    assert planned["original"] == 0
    assert planned["neighbourhood"] == len(starts)
    assert planned["rbf"] > 0
