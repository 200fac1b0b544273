"""Summaries over explorations: intervals across seeds, and the paper's pooled level."""

from __future__ import annotations

import math

import pytest

from subsymbolic.experiment.summary import PAPER_RUNS_PER_TASK, paper_levels, summarise

#: Student's t, 97.5 % quantile with 2 degrees of freedom (tables; not computed by SciPy here).
T_975_DF2 = 4.302652729911275


def _record(seed: int, failures: int, mean: float) -> dict[str, object]:
    return {"condition": "a", "condition_index": 1, "planner": "rbf", "n": 10,
            "failures": failures, "failure_rate_pct": 10.0 * failures,
            "n_complete": 10 - failures, "mean_actions": mean, "sd_actions": 2.0,
            "seed": seed}


def test_the_interval_across_seeds_is_students_two_sided_95() -> None:
    # failure rates 40, 50, 60 % over three seeds: mean 50, SD 10
    s = summarise([_record(1, 4, 10.0), _record(2, 5, 12.0), _record(3, 6, 14.0)])[0]
    half = T_975_DF2 * 10.0 / math.sqrt(3)
    assert s["rate_mean_pct"] == pytest.approx(50.0)
    assert (s["rate_low_pct"], s["rate_high_pct"]) == pytest.approx((50.0 - half, 50.0 + half))
    a_half = T_975_DF2 * 2.0 / math.sqrt(3)
    assert (s["actions_low"], s["actions_high"]) == pytest.approx((12.0 - a_half, 12.0 + a_half))
    assert s["seeds"] == 3 and s["n"] == 30 and s["failures"] == 15


def test_one_seed_falls_back_to_the_runs_own_intervals() -> None:
    s = summarise([_record(1, 5, 10.0)])[0]
    assert s["seeds"] == 1 and s["rate_mean_pct"] == pytest.approx(50.0)
    assert 0.0 < s["rate_low_pct"] < 50.0 < s["rate_high_pct"] < 100.0  # Wilson
    assert s["actions_low"] < 10.0 < s["actions_high"]


def test_paper_level_pools_its_five_tasks_of_22_runs() -> None:
    assert PAPER_RUNS_PER_TASK == 22
    levels = paper_levels()
    # Table 1, original: 36, 27, 59, 91, 14 % of 22 runs -> 8 + 6 + 13 + 20 + 3 = 50 failures
    assert levels["original"].runs == 110
    assert levels["original"].rate_pct == pytest.approx(100.0 * 50 / 110)
    assert levels["neighbourhood"].rate_pct < levels["rbf"].rate_pct < levels["original"].rate_pct
