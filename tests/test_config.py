"""The configuration's bounds (``subsymbolic.config``)."""

from __future__ import annotations

import pytest

from subsymbolic.config import Config, config_from_dict
from subsymbolic.errors import InputError


def test_min_task_turn_below_180_is_accepted() -> None:
    cfg = config_from_dict({"experiment": {"min_task_turn_deg": 179.0}})
    assert cfg.experiment.min_task_turn_deg == 179.0
    assert Config().experiment.min_task_turn_deg == 20.0


def test_min_task_turn_of_180_is_refused_naming_the_field() -> None:
    """Random headings are never exactly opposite: 180 could never draw a task."""
    with pytest.raises(InputError, match=r"min_task_turn_deg.*less than 180"):
        config_from_dict({"experiment": {"min_task_turn_deg": 180}})
