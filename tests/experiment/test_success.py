"""The two readings of success and the export's ``arrived`` column."""

from __future__ import annotations

import csv
import math
from pathlib import Path
from typing import Any

import pytest

from subsymbolic.agent import RunRecord
from subsymbolic.config import ExperimentConfig, load_config
from subsymbolic.experiment.export import ARRIVED, write_csv
from subsymbolic.experiment.success import GOAL_UNIT, arrival_reading, arrived, readings


def test_arrived_is_distance_and_heading() -> None:
    cfg = ExperimentConfig()
    assert (cfg.far_from_goal_m, cfg.arrival_heading_deg) == (0.5, 45.0)

    def row(d: float, h: float, complete: bool = True) -> dict[str, Any]:
        return {"complete": complete, "final_distance_m": d, "final_heading_error_deg": h}

    assert arrived(row(0.5, 45.0), cfg)  # both limits inclusive
    assert not arrived(row(0.51, 0.0), cfg)
    assert not arrived(row(0.1, 45.1), cfg)
    assert arrived(row(0.1, -30.0), cfg)  # a signed heading error is taken as its size
    assert not arrived(row(math.nan, 0.0), cfg) and not arrived(row(0.1, math.nan), cfg)
    assert not arrived(row(0.1, 0.0, complete=False), cfg)  # a no-plan stop at the goal pose
    wide = load_config(overrides=["experiment.arrival_heading_deg=90"]).experiment
    assert arrived(row(0.3, 79.0), wide) and not arrived(row(0.3, 79.0), cfg)


def test_arrived_takes_a_run_record() -> None:
    from dataclasses import fields

    values = {f.name: None for f in fields(RunRecord)}
    rec = RunRecord(**{**values, "complete": True, "final_distance_m": 0.2,
                       "final_heading_error_deg": 79.0})
    assert not arrived(rec, ExperimentConfig())
    rec.final_heading_error_deg = 9.0
    assert arrived(rec, ExperimentConfig())


def test_readings() -> None:
    cfg = ExperimentConfig()
    goal, seen = readings(cfg)
    assert goal is GOAL_UNIT and seen == arrival_reading(cfg)
    aliased = {"complete": True, "final_distance_m": 1.7, "final_heading_error_deg": 5.0}
    assert goal.success(aliased) and not seen.success(aliased)
    assert "robot's own criterion" in goal.label and "experimenter" in seen.label


def test_the_heading_tolerance_is_validated() -> None:
    with pytest.raises(Exception, match="arrival_heading_deg"):
        load_config(overrides=["experiment.arrival_heading_deg=0"])


def test_export_adds_arrived_last(tmp_path: Path) -> None:
    base = {"task": 1, "planner": "rbf", "complete": True, "final_heading_error_deg": 5.0}
    rows = [dict(base, run=1, final_distance_m=0.2), dict(base, run=2, final_distance_m=1.7)]
    out = write_csv(rows, tmp_path / "r.csv", ExperimentConfig())
    with out.open(newline="") as fh:
        got = list(csv.DictReader(fh))
    header = out.read_text().splitlines()[0].split(",")
    assert header[-1] == ARRIVED and header[:3] == ["task", "planner", "run"]
    assert [r[ARRIVED] for r in got] == ["true", "false"]
