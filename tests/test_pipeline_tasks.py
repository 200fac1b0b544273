"""The run directory's tasks: drawn once, and read back as the very tasks drawn."""

from __future__ import annotations

import json
from pathlib import Path

import pytest

from subsymbolic.config import load_config
from subsymbolic.errors import InputError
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


def test_edited_tasks_are_refused_naming_the_file(tmp_path: Path) -> None:
    rd = RunDirectory(tmp_path / "run", CONFIG)
    rd.tasks()
    entries = json.loads(rd.tasks_path.read_text())
    entries[1]["goal"][2] = 45.0
    rd.tasks_path.write_text(json.dumps(entries))
    with pytest.raises(InputError, match=r"tasks\.json changed after") as e:
        RunDirectory(rd.path, CONFIG).tasks()
    assert e.value.path == str(rd.tasks_path)
