"""Tables 1 and 2, Welch and Fisher tests, aliasing: against hand computation and oracles
(the claims: test_claims.py; why runs fail: test_diagnostics.py)."""

from __future__ import annotations

import math
import statistics
from typing import Any

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st
from scipy import optimize
from scipy import stats as sps

from subsymbolic.config import ExperimentConfig
from subsymbolic.experiment.stats import (
    PAPER_ACTIONS,
    PAPER_FAILURE_RATE,
    Z_95,
    actions_table,
    aliasing_summary,
    failure_table,
    fisher_tests,
    welch_tests,
    wilson_interval,
)
from subsymbolic.experiment.success import GOAL_UNIT, arrival_reading
from subsymbolic.report.tables import (
    actions_block,
    aliasing_block,
    failure_block,
    fisher_block,
    markdown_table,
    welch_block,
)

PLANNERS = ("original", "neighbourhood", "rbf")


def run(
    task: int, planner: str, i: int, complete: bool, actions: int = 5, dist: float = 0.1
) -> dict[str, Any]:
    return {
        "task": task,
        "planner": planner,
        "run": i,
        "complete": complete,
        "actions": actions,
        "final_distance_m": dist,
    }


# -- Wilson score interval ------------------------------------------------------------------------


def test_z_is_the_normal_quantile() -> None:
    assert Z_95 == pytest.approx(sps.norm.ppf(0.975), abs=1e-12)


def test_wilson_closed_forms_at_the_edges() -> None:
    z2 = Z_95**2
    lo, hi = wilson_interval(0, 10)
    assert lo == 0.0 and hi == pytest.approx(z2 / (10 + z2))
    lo, hi = wilson_interval(22, 22)
    assert hi == 1.0 and lo == pytest.approx(22 / (22 + z2))
    assert all(math.isnan(v) for v in wilson_interval(0, 0))


def test_wilson_hand_computed() -> None:
    # 8 of 22 (the paper's 36 %): p = 0.363636, z^2 = 3.841459, n = 22
    # centre = (0.363636 + 3.841459/44) / (1 + 3.841459/22) = 0.450942 / 1.174612 = 0.383908
    # half = (1.959964 / 1.174612) * sqrt(0.0105184 + 3.841459/1936)
    #      = 1.668603 * sqrt(0.0125026) = 1.668603 * 0.111815 = 0.186575
    lo, hi = wilson_interval(8, 22)
    assert lo == pytest.approx(0.197333, abs=2e-6)
    assert hi == pytest.approx(0.570483, abs=2e-6)


@settings(max_examples=200, deadline=None)
@given(n=st.integers(1, 500), data=st.data())
def test_wilson_inverts_the_score_test(n: int, data: st.DataObject) -> None:
    k = data.draw(st.integers(0, n))
    p_hat = k / n

    def score(p: float) -> float:  # zero where |p_hat - p| = z * sqrt(p (1 - p) / n)
        return (p_hat - p) ** 2 - Z_95**2 * p * (1 - p) / n

    # score < 0 strictly inside the interval; at p_hat in {0, 1} it is 0, so step off it
    inner_lo = p_hat if k < n else 1.0 - 1e-12
    inner_hi = p_hat if k > 0 else 1e-12
    lo, hi = wilson_interval(k, n)
    expect_lo = 0.0 if k == 0 else optimize.brentq(score, 0.0, inner_lo, xtol=1e-14)
    expect_hi = 1.0 if k == n else optimize.brentq(score, inner_hi, 1.0, xtol=1e-14)
    assert lo == pytest.approx(expect_lo, abs=1e-9)
    assert hi == pytest.approx(expect_hi, abs=1e-9)
    assert lo <= p_hat <= hi


def test_wilson_rejects_impossible_counts() -> None:
    with pytest.raises(ValueError):
        wilson_interval(3, 2)


# -- Table 1 --------------------------------------------------------------------------------------


def test_paper_constants() -> None:
    assert [PAPER_FAILURE_RATE[t]["original"] for t in range(1, 6)] == [36, 27, 59, 91, 14]
    assert [PAPER_FAILURE_RATE[t]["neighbourhood"] for t in range(1, 6)] == [9, 18, 18, 32, 0]
    assert [PAPER_FAILURE_RATE[t]["rbf"] for t in range(1, 6)] == [14, 18, 27, 55, 14]
    assert PAPER_ACTIONS[1]["original"] == (10.1, 5.3)
    assert PAPER_ACTIONS[3]["original"] == (9.7, 8.0)
    assert PAPER_ACTIONS[4]["neighbourhood"] == (34.4, 18.3)
    assert PAPER_ACTIONS[5]["rbf"] == (8.5, 7.1)
    # the paper's rates are k/22 rounded
    for cells in PAPER_FAILURE_RATE.values():
        for pct in cells.values():
            assert any(round(100 * k / 22) == pct for k in range(23))


def test_failure_table_hand_counts() -> None:
    results = [run(1, "original", i, complete=i > 8) for i in range(1, 23)]  # 8 failures
    results += [run(1, "rbf", i, complete=i != 5) for i in range(1, 11)]  # 1 failure of 10
    results += [run(2, "rbf", 1, complete=True)]
    results += [run(9, "rbf", 1, complete=False), run(1, "other", 1, complete=False)]  # ignored
    table = failure_table(results, PLANNERS, 2)
    assert len(table) == 6
    cells = {(r.task, r.planner): r for r in table}
    r = cells[(1, "original")]
    assert (r.n, r.failures) == (22, 8)
    assert r.rate_pct == pytest.approx(100 * 8 / 22)
    lo, hi = wilson_interval(8, 22)
    assert (r.ci_low_pct, r.ci_high_pct) == (pytest.approx(100 * lo), pytest.approx(100 * hi))
    assert r.paper_pct == 36
    r = cells[(1, "rbf")]
    assert (r.n, r.failures, r.rate_pct) == (10, 1, 10.0)
    r = cells[(1, "neighbourhood")]
    assert r.n == 0 and math.isnan(r.rate_pct) and math.isnan(r.ci_low_pct)
    assert cells[(2, "rbf")].failures == 0 and cells[(2, "rbf")].paper_pct == 18
    assert table.to_records()[0]["planner"] == "original"


def test_failure_table_markdown_puts_paper_beside_ours() -> None:
    results = [run(1, "original", i, complete=i > 8) for i in range(1, 23)]
    text = markdown_table(failure_block(failure_table(results, ("original", "rbf"), 1)))
    lines = text.strip().splitlines()
    assert lines[0] == (
        "| task | original (%) | 95 % CI (%) | paper (%) | rbf (%) | 95 % CI (%) | paper (%) |"
    )
    assert lines[2] == "| 1 | 36.4 (8/22) | 19.7–57.0 | 36 | n/a (0/0) | n/a | 14 |"


def test_paper_value_absent_beyond_paper_tasks() -> None:
    table = failure_table([run(6, "rbf", 1, complete=True)], ("rbf",), 6)
    assert table[5].paper_pct is None
    assert "| 6 | 0.0 (0/1) |" in markdown_table(failure_block(table))


# -- Table 2 --------------------------------------------------------------------------------------


def test_actions_table_against_statistics_module() -> None:
    ok = [3, 7, 8, 12, 20]
    results = [run(1, "rbf", i + 1, True, a) for i, a in enumerate(ok)]
    results += [run(1, "rbf", 10, False, 99)]  # incomplete: left out
    results += [run(1, "original", 1, True, 4)]  # one run: SD n/a
    table = actions_table(results, PLANNERS, 1)
    cells = {r.planner: r for r in table}
    assert cells["rbf"].n_complete == 5
    assert cells["rbf"].mean == pytest.approx(statistics.mean(ok))
    assert cells["rbf"].sd == pytest.approx(statistics.stdev(ok))  # sample SD
    assert (cells["rbf"].paper_mean, cells["rbf"].paper_sd) == (10.4, 5.8)
    assert cells["original"].mean == 4 and math.isnan(cells["original"].sd)
    assert cells["neighbourhood"].n_complete == 0 and math.isnan(cells["neighbourhood"].mean)
    text = markdown_table(actions_block(table))
    assert "| 1 | mean | 4.0 | 10.1 | n/a | 14.3 | 10.0 | 10.4 |" in text
    # SD: deviations -7, -3, -2, 2, 10; (49 + 9 + 4 + 4 + 100) / 4 = 41.5; sqrt = 6.44
    assert "|  | SD | n/a | 5.3 | n/a | 11.6 | 6.4 | 5.8 |" in text
    assert "|  | complete runs | 1 |  | 0 |  | 5 |  |" in text


# -- Welch t-tests --------------------------------------------------------------------------------


def welch_oracle(a: list[float], b: list[float]) -> tuple[float, float]:
    """Welch's t and two-sided p from the Welch–Satterthwaite formula."""
    ma, mb = statistics.mean(a), statistics.mean(b)
    va, vb = statistics.variance(a) / len(a), statistics.variance(b) / len(b)
    t = (ma - mb) / math.sqrt(va + vb)
    df = (va + vb) ** 2 / (va**2 / (len(a) - 1) + vb**2 / (len(b) - 1))
    return t, 2 * sps.t.sf(abs(t), df)


@settings(max_examples=50, deadline=None)
@given(
    a=st.lists(st.integers(1, 60), min_size=2, max_size=22),
    b=st.lists(st.integers(1, 60), min_size=2, max_size=22),
)
def test_welch_against_formula(a: list[int], b: list[int]) -> None:
    results = [run(1, "original", i + 1, True, x) for i, x in enumerate(a)]
    results += [run(1, "rbf", i + 1, True, x) for i, x in enumerate(b)]
    (row,) = welch_tests(results, ("original", "rbf"), 1)
    if statistics.variance(a) == 0 and statistics.variance(b) == 0:
        assert math.isnan(row.p_value) and row.significant is None
        return
    t, p = welch_oracle([float(x) for x in a], [float(x) for x in b])
    assert row.statistic == pytest.approx(t, rel=1e-9)
    assert row.p_value == pytest.approx(p, rel=1e-7, abs=1e-12)
    assert row.significant == (p < 0.05)
    assert (row.n_a, row.n_b) == (len(a), len(b))


def test_welch_pairs_and_small_samples() -> None:
    results = [run(1, "original", i, True, 5 + i) for i in range(1, 6)]
    results += [run(1, "neighbourhood", 1, True, 30)]  # a single complete run
    results += [run(1, "rbf", i, True, 20 + 3 * i) for i in range(1, 6)]
    table = welch_tests(results, PLANNERS, 1)
    pairs = [(r.planner_a, r.planner_b) for r in table]
    assert pairs == [("original", "neighbourhood"), ("original", "rbf"), ("neighbourhood", "rbf")]
    assert math.isnan(table[0].p_value) and table[0].significant is None
    assert table[1].significant is True and table[1].p_value < 0.05
    text = markdown_table(welch_block(table, table[0].alpha))
    assert "| 1 | original | neighbourhood | 5 | 1 | 8.0 | 30.0 | n/a | n/a | n/a |" in text
    assert "| significant at 0.05 |" in text.splitlines()[0]


# -- Fisher exact tests ---------------------------------------------------------------------------


def fisher_oracle(fa: int, na: int, fb: int, nb: int) -> float:
    """Two-sided Fisher p: sum of hypergeometric table probabilities not above the observed one."""
    k, n = fa + fb, na + nb

    def prob(x: int) -> float:
        return math.comb(na, x) * math.comb(nb, k - x) / math.comb(n, k)

    observed = prob(fa)
    xs = range(max(0, k - nb), min(k, na) + 1)
    return sum(prob(x) for x in xs if prob(x) <= observed * (1 + 1e-7))


@settings(max_examples=60, deadline=None)
@given(na=st.integers(1, 22), nb=st.integers(1, 22), data=st.data())
def test_fisher_against_hypergeometric_sum(na: int, nb: int, data: st.DataObject) -> None:
    fa = data.draw(st.integers(0, na))
    fb = data.draw(st.integers(0, nb))
    results = [run(2, "original", i + 1, complete=i >= fa) for i in range(na)]
    results += [run(2, "rbf", i + 1, complete=i >= fb) for i in range(nb)]
    table = fisher_tests(results, ("original", "rbf"), 2)
    assert math.isnan(table[0].p_value)  # task 1 has no runs
    row = table[1]
    assert (row.failures_a, row.n_a, row.failures_b, row.n_b) == (fa, na, fb, nb)
    assert row.p_value == pytest.approx(min(1.0, fisher_oracle(fa, na, fb, nb)), rel=1e-6)


def test_fisher_paper_task4_original_vs_neighbourhood() -> None:
    # Paper Table 1, task 4: 20/22 (91 %) against 7/22 (32 %) failures.
    results = [run(4, "original", i + 1, complete=i >= 20) for i in range(22)]
    results += [run(4, "neighbourhood", i + 1, complete=i >= 7) for i in range(22)]
    row = fisher_tests(results, PLANNERS, 4)[-3]
    assert (row.task, row.planner_a, row.planner_b) == (4, "original", "neighbourhood")
    assert row.odds_ratio == pytest.approx((20 * 15) / (2 * 7))
    assert row.significant is True
    assert (
        "| 4 | original | neighbourhood | 20/22 | 7/22 | 21.43 |"
        in markdown_table(fisher_block(fisher_tests(results, PLANNERS, 4), 0.05))
    )


# -- aliasing -------------------------------------------------------------------------------------


def test_aliasing_summary() -> None:
    results = [
        run(1, "rbf", 1, True, dist=0.2),
        run(1, "rbf", 2, True, dist=0.9),
        run(1, "rbf", 3, True, dist=0.5),  # exactly at the threshold: not far
        run(1, "rbf", 4, False, dist=3.0),  # incomplete: not counted
        run(2, "original", 7, True, dist=1.5),
        run(2, "original", 8, True, dist=float("nan")),
    ]
    table = aliasing_summary(results, 0.5)
    assert table.planners == ("rbf", "original") and table.n_tasks == 2
    cells = {(r.task, r.planner): r for r in table}
    r = cells[(1, "rbf")]
    assert (r.n_complete, r.n_far, r.far_runs) == (3, 1, ("t1-rbf-r02",))
    assert r.fraction == pytest.approx(1 / 3) and r.max_distance_m == 0.9
    r = cells[(2, "original")]
    assert (r.n_complete, r.n_far, r.max_distance_m) == (2, 1, 1.5)
    assert cells[(1, "original")].n_complete == 0 and math.isnan(cells[(1, "original")].fraction)
    assert table.total_far == 2
    assert "t1-rbf-r02" in markdown_table(aliasing_block(table))
    assert len(aliasing_summary([], 0.5)) == 0


def test_tables_accept_numpy_bools_and_ints() -> None:
    results = [
        {
            "task": np.int64(1),
            "planner": "rbf",
            "run": 1,
            "complete": np.bool_(False),
            "actions": np.int32(3),
        }
    ]
    assert failure_table(results, ("rbf",), 1)[0].failures == 1




# -- the two readings of success ---------------------------------------------------------------


def test_tables_under_the_arrival_reading() -> None:
    """A complete run that ended 1.7 m away fails under the arrival reading, as does one that
    ended 80 deg off the goal heading; an incomplete run fails wherever it ended."""
    base = {"task": 1, "planner": "rbf", "actions": 4, "final_heading_error_deg": 10.0}
    results = [
        dict(base, run=1, complete=True, final_distance_m=0.2),
        dict(base, run=2, complete=True, final_distance_m=1.7, actions=9),
        dict(base, run=3, complete=False, final_distance_m=0.3, actions=6),
        dict(base, run=4, complete=True, final_distance_m=0.1, final_heading_error_deg=80.0),
    ]
    reading = arrival_reading(ExperimentConfig())
    goal = failure_table(results, ("rbf",), 1)[0]
    seen = failure_table(results, ("rbf",), 1, reading)[0]
    assert (goal.failures, seen.failures) == (1, 3)
    assert failure_table(results, ("rbf",), 1, reading).reading is reading
    acts = actions_table(results, ("rbf",), 1, reading)[0]
    assert (acts.n_complete, acts.mean) == (1, 4.0)  # run 1
    assert actions_table(results, ("rbf",), 1)[0].n_complete == 3
    assert failure_table(results, ("rbf",), 1).reading is GOAL_UNIT
    other = [dict(r, planner="original", complete=False) for r in results]
    row = fisher_tests([*results, *other], ("original", "rbf"), 1, reading=reading)[0]
    assert (row.failures_a, row.failures_b) == (4, 3)
    assert welch_tests([*results, *other], ("original", "rbf"), 1, reading=reading)[0].n_b == 1
