"""Arena files: loading, validation errors, shipped arenas."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest
from world_helpers import write_arena

from subsymbolic.errors import InputError
from subsymbolic.world import Arena, list_arenas, load_arena
from subsymbolic.world.arena import arena_from_dict

ROOM = """
[[walls]]
points = [[0, 0], [4, 0], [4, 3], [0, 3]]
closed = true
"""
TASK = """
[task_area]
points = [[2, 0.5], [3.5, 0.5], [3.5, 2], [2, 2]]
"""


def _load_text(tmp_path: Path, text: str) -> Arena:
    return load_arena(write_arena(tmp_path, text))


def _error(tmp_path: Path, text: str) -> str:
    path = write_arena(tmp_path, text)
    with pytest.raises(InputError) as info:
        load_arena(path)
    message = str(info.value)
    assert message.startswith(str(path)), message  # names the file
    return message


def test_shipped_arenas_load() -> None:
    names = list_arenas()
    assert {"lab", "office"} <= set(names)
    for name in names:
        arena = load_arena(name)
        assert arena.name == name
        assert arena.source is not None and arena.source.endswith(f"{name}.toml")
        assert arena.segments().shape[1] == 4 and arena.segments().dtype == np.float64
        assert arena.circles().shape[1] == 3


def test_lab_follows_fig5() -> None:
    lab = load_arena("lab")
    x0, y0, x1, y1 = lab.bounds()
    assert 3.0 <= x1 - x0 <= 6.0 and 2.5 <= y1 - y0 <= 5.0
    # objects along the left side
    for obj in lab.objects:
        xs = [obj.centre[0]] if obj.kind == "circle" else [p[0] for p in obj.points]
        assert max(xs) < x0 + 0.3 * (x1 - x0), obj.name
    # a simple rectangular task area in the right half
    task = lab.task_polygon()
    assert len(task) == 4 and task[:, 0].min() > (x0 + x1) / 2


def test_load_by_path_string_and_pathlike(tmp_path: Path) -> None:
    path = write_arena(tmp_path, ROOM + TASK, "my_room.toml")
    by_path = load_arena(path)
    by_str = load_arena(str(path))
    assert by_path == by_str
    assert by_path.name == "my_room"  # defaults to the file stem
    # no exploration region given: the bounding box
    np.testing.assert_array_equal(by_path.exploration_polygon(), [[0, 0], [4, 0], [4, 3], [0, 3]])


def test_unknown_name() -> None:
    with pytest.raises(InputError, match=r"unknown arena 'nowhere'.*lab"):
        load_arena("nowhere")


def test_missing_file(tmp_path: Path) -> None:
    with pytest.raises(InputError, match="file not found") as info:
        load_arena(tmp_path / "absent.toml")
    assert "absent.toml" in str(info.value)


def test_malformed_toml(tmp_path: Path) -> None:
    message = _error(tmp_path, "[[walls]\npoints = [[0, 0]")
    assert "invalid TOML" in message


@pytest.mark.parametrize(
    ("text", "expected"),
    [
        (TASK, "walls: Field required"),
        (ROOM, "task_area: Field required"),
        (ROOM + TASK + "colour = 'red'\n", "colour: Extra inputs are not permitted"),
        (ROOM + "[task_area]\npoints = [[2, 0.5], [3, 0.5]]\n", "task_area.points"),
        (ROOM + "[task_area]\npoints = [[2, 0.5], [3, 0.5], [4, 0.5]]\n", "zero area"),
        (
            ROOM + "[task_area]\npoints = [[1, 0.5], [3, 2], [3, 0.5], [1, 2]]\n",
            "crosses itself",
        ),
        (ROOM + "[task_area]\npoints = [[2, 0.5], [nan, 0.5], [3, 2]]\n", "finite number"),
        (ROOM + "[task_area]\npoints = [[2, 0.5], [inf, 0.5], [3, 2]]\n", "finite number"),
        (ROOM + "[task_area]\npoints = [[2, 0.5], ['a', 0.5], [3, 2]]\n", "valid number"),
        (
            ROOM + TASK + "[[objects]]\nkind = 'circle'\ncentre = [1, 1]\nradius_m = -1\n",
            "objects.0.circle.radius_m",
        ),
        (
            ROOM + TASK + "[[objects]]\nkind = 'star'\ncentre = [1, 1]\n",
            "does not match any of the expected tags",
        ),
        (
            ROOM + TASK + "[[objects]]\nkind = 'polygon'\npoints = [[1, 1], [1.2, 1]]\n",
            "objects.0.polygon.points",
        ),
        ("[[walls]]\npoints = [[0, 0]]\n" + TASK, "walls.0.points"),
    ],
    ids=[
        "no-walls", "no-task-area", "extra-key", "two-points", "collinear", "self-crossing", "nan",
        "inf", "string", "negative-radius", "unknown-kind", "polygon-two-points", "wall-one-point",
    ],
)
def test_invalid_arenas(tmp_path: Path, text: str, expected: str) -> None:
    message = _error(tmp_path, text)
    assert "invalid arena" in message or "invalid TOML" in message
    assert expected in message, message


def test_task_area_must_be_in_free_space(tmp_path: Path) -> None:
    crossing = ROOM + "[task_area]\npoints = [[2, 0.5], [4.5, 0.5], [4.5, 2], [2, 2]]\n"
    assert "crosses or lies inside" in _error(tmp_path, crossing)
    box = "[[objects]]\nkind = 'polygon'\nname = 'box'\npoints = [[2.5, 1], [3, 1], [3, 1.5]]\n"
    assert "object 0 ('box') overlaps" in _error(tmp_path, ROOM + TASK + box)
    bin_ = "[[objects]]\nkind = 'circle'\nname = 'bin'\ncentre = [1.8, 1]\nradius_m = 0.3\n"
    assert "('bin') overlaps" in _error(tmp_path, ROOM + TASK + bin_)


def test_task_area_must_be_inside_the_walls(tmp_path: Path) -> None:
    open_room = "[[walls]]\npoints = [[0, 0], [4, 0], [4, 3]]\n" + TASK
    assert "inside the walls" in _error(tmp_path, open_room)
    outside = ROOM + "[task_area]\npoints = [[5, 0.5], [6, 0.5], [6, 2], [5, 2]]\n"
    assert "inside the walls" in _error(tmp_path, outside)


def test_exploration_region_must_contain_task_area(tmp_path: Path) -> None:
    region = "[exploration_region]\npoints = [[0, 0], [2.5, 0], [2.5, 3], [0, 3]]\n"
    assert "must contain the task area" in _error(tmp_path, ROOM + TASK + region)


def test_closing_point_may_be_repeated(tmp_path: Path) -> None:
    text = (
        "[[walls]]\npoints = [[0, 0], [4, 0], [4, 3], [0, 3], [0, 0]]\n"
        "[task_area]\npoints = [[2, 0.5], [3.5, 0.5], [3.5, 2], [2, 2], [2, 0.5]]\n"
    )
    arena = _load_text(tmp_path, text)
    assert arena.segments().shape == (4, 4)
    assert arena.task_polygon().shape == (4, 2)


def test_arena_from_dict_without_source() -> None:
    arena = arena_from_dict(
        {
            "walls": [{"points": [[0, 0], [4, 0], [4, 3], [0, 3]], "closed": True}],
            "task_area": {"points": [[2, 0.5], [3.5, 0.5], [3.5, 2], [2, 2]]},
        }
    )
    assert arena.source is None and arena.name == ""
    with pytest.raises(InputError, match="walls"):
        arena_from_dict({"walls": "nope", "task_area": {"points": []}}, "x.toml")


def test_not_a_file(tmp_path: Path) -> None:
    folder = tmp_path / "dir.toml"
    folder.mkdir()
    with pytest.raises(InputError, match="not a regular file"):
        load_arena(folder)
