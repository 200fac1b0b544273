"""Task poses: the one check of a pose the robot is put at (``plan --start/--goal``, tasks.json)."""

from __future__ import annotations

import pytest

from subsymbolic.config import Config
from subsymbolic.errors import InputError
from subsymbolic.experiment.tasks import check_pose
from subsymbolic.world import World, load_arena


@pytest.fixture(scope="module")
def world() -> World:
    return World(load_arena("lab"), Config().robot)


def test_a_free_pose_inside_the_arena_passes(world: World) -> None:
    check_pose(world, (3.0, 1.0, 0.0), "start", "--start")  # the task area of the lab


@pytest.mark.parametrize(
    "pose",
    [(30.0, 1.0, 0.0), (-0.5, 1.0, 0.0), (0.2, 0.6, 0.0), (0.3, 1.45, 0.0), (0.02, 1.0, 0.0)],
    ids=["beyond-the-walls", "negative", "in-the-cabinet", "in-the-bin", "against-a-wall"],
)
def test_a_pose_the_robot_cannot_take_is_refused_naming_where(
    world: World, pose: tuple[float, float, float]
) -> None:
    with pytest.raises(InputError, match=r"goal \(.*\) is outside the arena or the robot") as info:
        check_pose(world, pose, "goal", "--goal")
    assert info.value.path == "--goal"


def test_an_impossible_task_draw_names_both_rules_and_the_way_out(world: World) -> None:
    import numpy as np

    from subsymbolic.experiment.tasks import draw_tasks

    cfg = Config().experiment.model_copy(update={"min_task_separation_m": 40.0})
    with pytest.raises(InputError, match="could not draw task 1") as info:
        draw_tasks(world, cfg, np.random.default_rng(0))
    message = str(info.value)
    assert "40.0 m apart" in message and "20.0 deg apart" in message
    assert "experiment.task_poses" in message
