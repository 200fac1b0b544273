"""The run directory's tasks: drawn once, and read back as the very tasks drawn."""

from __future__ import annotations

import json
import math
from pathlib import Path

from subsymbolic.config import load_config
from subsymbolic.experiment.tasks import Task
from subsymbolic.pipeline import RunDirectory
from tiny_setup import TINY_OVERRIDES

#: Seed 3 draws a tiny task whose goal heading tasks.json's degrees do not give back bit for bit.
CONFIG = load_config(overrides=[*TINY_OVERRIDES, "seed=3"])


def test_tasks_read_back_are_the_drawn_ones(tmp_path: Path) -> None:
    drawn = RunDirectory(tmp_path / "run", CONFIG).tasks()
    # the reason for the rule: the file alone would give another heading (in the last bit)
    assert any(Task.from_dict(t.to_dict()) != t for t in drawn)
    assert RunDirectory(tmp_path / "run", CONFIG).tasks() == drawn


def test_edited_tasks_are_used_as_the_file_has_them(tmp_path: Path) -> None:
    rd = RunDirectory(tmp_path / "run", CONFIG)
    drawn = rd.tasks()
    entries = json.loads(rd.tasks_path.read_text())
    entries[1]["goal"][2] = 45.0
    rd.tasks_path.write_text(json.dumps(entries))
    tasks = RunDirectory(rd.path, CONFIG).tasks()
    assert tasks[0] == drawn[0]
    assert tasks[1].goal[2] == math.radians(45.0)
