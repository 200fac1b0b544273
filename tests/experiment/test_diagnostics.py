"""Why runs fail: :func:`~subsymbolic.experiment.diagnostics.diagnostics_table`, by hand."""

from __future__ import annotations

import math
from typing import Any

import pytest

from subsymbolic.experiment.diagnostics import diagnostics_table, reversal_counts
from subsymbolic.report.tables import diagnostics_block, markdown_table


def run(task: int, planner: str, i: int, complete: bool) -> dict[str, Any]:
    return {"task": task, "planner": planner, "run": i, "complete": complete, "actions": 5,
            "final_distance_m": 0.1}


def test_reversal_counts() -> None:
    assert reversal_counts([]) == (0, 0) and reversal_counts([2]) == (0, 0)
    assert reversal_counts([0, 1, 1, 0, 2, 3, 2, 0]) == (4, 7)  # 0-1, 1-0, 2-3, 3-2
    assert reversal_counts([0, 0, 2, 2]) == (0, 3)


def test_diagnostics_by_hand() -> None:
    base = {"task": 1, "planner": "rbf", "final_distance_m": 0.2, "final_heading_error_deg": 0}
    runs = [
        dict(base, run=1, complete=True, reason="goal", actions=4, sim_time_s=10.0,
             actions_taken=[0, 1, 2, 3], units=[3, 4, 3, 99, 7], link_predictions=4,
             link_matches=2, guesses=2, guess_link_matches=1, missing_paths=2,
             final_distance_m=0.9),
        dict(base, run=2, complete=False, reason="no-plan", actions=2, sim_time_s=5.0,
             actions_taken=[2, 2], units=[3, 4, 99], link_predictions=2, link_matches=0,
             guesses=0, guess_link_matches=0, missing_paths=1),
        dict(base, run=3, complete=False, reason="timeout", actions=4, sim_time_s=11.0,
             actions_taken=[0, 0, 0, 1], units=[3, 3, 3, 3, 4], link_predictions=4,
             link_matches=4, guesses=1, guess_link_matches=1, missing_paths=1),
    ]
    table = diagnostics_table(runs, ("rbf",), 1, mapped_units=[3, 4, 7], far_from_goal_m=0.5,
                              time_limit_s=100.0)
    row = table.overall("rbf")
    assert table[0].task == 1 and row.task == 0 and len(table) == 2
    assert (row.runs, row.goal, row.no_plan, row.timeout, row.other_end) == (3, 1, 1, 1, 0)
    assert row.unmapped_share == pytest.approx(2 / 13)
    assert row.no_plan_unmapped == 1
    assert row.link_reliability == pytest.approx(6 / 10)
    assert row.guess_reliability == pytest.approx(2 / 3)
    assert row.reversal_rate == pytest.approx(3 / 7)  # 0-1, 2-3 and 0-1 of 7 pairs
    assert row.aliasing_share == 1.0
    assert row.seconds_per_action == pytest.approx(2.6)
    assert row.budget_actions == pytest.approx(100 / 2.6)
    assert (row.runs_missing_path, row.runs_guessing) == (3, 2)
    assert (row.runs_past_gap, row.runs_past_gap_guessing) == (2, 2)
    md = markdown_table(diagnostics_block(table))
    assert "| all | rbf | 3 | 1 | 1 | 1 | 3 / 2 | 15.4 | 60.0 | 66.7 | 42.9 | 100.0 |" in md


def test_diagnostics_of_old_stores_are_nan_not_zero() -> None:
    runs = [run(1, "original", i, complete=i % 2 == 0) for i in range(1, 5)]
    for r in runs:
        r.update(reason="goal" if r["complete"] else "no-plan", sim_time_s=3.0,
                 actions_taken=[0, 1, 0])
    row = diagnostics_table(runs, ("original",), 1, [1, 2], 0.5, 300.0).overall("original")
    assert math.isnan(row.unmapped_share) and math.isnan(row.link_reliability)
    assert row.reversal_rate == 1.0 and row.no_plan == 2
    with pytest.raises(KeyError):
        diagnostics_table(runs, ("original",), 1, [1], 0.5, 300.0).overall("rbf")
