"""The claim engine on constructed data: holds / does not hold / not shown for every claim."""

from __future__ import annotations

import itertools
from collections.abc import Callable
from typing import Any

import numpy as np
import pytest

from subsymbolic.config import ExperimentConfig
from subsymbolic.experiment import claims as claims_module
from subsymbolic.experiment import judge as judge_module
from subsymbolic.experiment.claim_kinds import RANDOM_CONTROL
from subsymbolic.experiment.claims import CLAIMS, claim_table
from subsymbolic.experiment.judge import CLAIM_RULE, DOES_NOT_HOLD, HOLDS, NOT_SHOWN
from subsymbolic.experiment.stats import PAPER_FAILURE_RATE
from subsymbolic.experiment.success import arrival_reading
from subsymbolic.report.tables import claims_block, markdown_table

ORIG, HOOD, RBF = "original", "neighbourhood", "rbf"
PLANNERS = (ORIG, HOOD, RBF)
Runs = list[dict[str, Any]]


def cell(
    task: int,
    planner: str,
    n: int,
    fails: int,
    actions: tuple[int, ...] = (5, 6, 7),
    reason: str = "timeout",
    seed: int | None = None,
) -> Runs:
    """``n`` runs, the first ``fails`` failed (``reason``), the others complete with
    ``actions`` cycled."""
    out = []
    for i in range(n):
        failed = i < fails
        r = {
            "task": task,
            "planner": planner,
            "run": i + 1,
            "complete": not failed,
            "reason": reason if failed else "goal",
            "actions": 60 if failed else actions[i % len(actions)],
            "final_distance_m": 0.1,
            "final_heading_error_deg": 5.0,
        }
        if seed is not None:
            r["seed"] = seed
        out.append(r)
    return out


def grid(
    fails: dict[str, list[int]],
    actions: dict[str, Any] | None = None,
    n: int = 20,
    reasons: dict[str, str] | None = None,
    seed: int | None = None,
) -> Runs:
    """Per planner, ``fails[p][t - 1]`` failed runs of ``n`` in task ``t``; ``actions[p]`` the
    values cycled over complete runs (one tuple for every task or a list per task)."""
    out: Runs = []
    for p, per_task in fails.items():
        for t, k in enumerate(per_task, start=1):
            acts = (actions or {}).get(p, (5, 6, 7))
            if isinstance(acts, list):
                acts = acts[t - 1]
            out += cell(t, p, n, k, acts, (reasons or {}).get(p, "timeout"), seed)
    return out


def verdicts(
    runs: Runs, planners: tuple[str, ...] = PLANNERS, n_tasks: int = 5, **kw: Any
) -> dict[str, claims_module.ClaimRow]:
    return claim_table(runs, planners, n_tasks, **kw).by_key()


# -- datasets -------------------------------------------------------------------------------------

ALL = [0] * 5
PAPERLIKE_FAILS = {ORIG: [14] * 5, HOOD: [3] * 5, RBF: [7] * 5}
PAPERLIKE_REASONS = {ORIG: "no-plan", HOOD: "timeout", RBF: "timeout"}
ACTIONS = {ORIG: (4, 5, 6), RBF: (9, 10, 11), HOOD: (19, 20, 21)}
SPREADS = {ORIG: (9, 10, 11), RBF: (5, 10, 15), HOOD: (1, 20, 40)}


def failure_runs(**change: list[int]) -> Runs:
    return grid({**PAPERLIKE_FAILS, **change}, reasons=PAPERLIKE_REASONS)


def action_runs(n: int = 20, fails: dict[str, list[int]] | None = None, **change: Any) -> Runs:
    return grid({ORIG: ALL, HOOD: ALL, RBF: ALL, **(fails or {})}, {**ACTIONS, **change}, n=n)


def spread_runs(**change: Any) -> Runs:
    return grid({ORIG: ALL, HOOD: ALL, RBF: ALL}, {**SPREADS, **change}, n=21)


def with_task(base: Any, task: int, value: Any) -> list[Any]:
    out = [base] * 5
    out[task - 1] = value
    return out


SAME = (5, 10, 15)
CASES: list[tuple[str, str, Callable[[], Runs], str]] = [
    # failure rates
    ("original_fails_most", HOLDS, failure_runs, ""),
    (
        "original_fails_most",
        DOES_NOT_HOLD,
        lambda: failure_runs(**{ORIG: with_task(14, 3, 2), RBF: with_task(7, 3, 18)}),
        "task 3: the opposite",
    ),
    (
        "original_fails_most",
        NOT_SHOWN,
        lambda: failure_runs(**{ORIG: with_task(14, 3, 9), RBF: with_task(7, 3, 10)}),
        "task 3 shows the opposite",
    ),
    ("neighbourhood_fails_less", HOLDS, failure_runs, ""),
    (
        "neighbourhood_fails_less",
        DOES_NOT_HOLD,
        lambda: failure_runs(**{HOOD: [16] * 5, ORIG: [5] * 5}),
        "the opposite is significant",
    ),
    (
        "neighbourhood_fails_less",
        NOT_SHOWN,
        lambda: failure_runs(**{HOOD: [8] * 5, ORIG: [8] * 5}),
        "no significant difference",
    ),
    ("rbf_fails_less", HOLDS, failure_runs, ""),
    (
        "rbf_fails_less",
        DOES_NOT_HOLD,
        lambda: failure_runs(**{RBF: [16] * 5, ORIG: [5] * 5}),
        "the opposite is significant",
    ),
    (
        "rbf_fails_less",
        NOT_SHOWN,
        lambda: failure_runs(**{RBF: [1, 1, 8, 8, 8], ORIG: [16, 16, 8, 8, 8]}),
        "in only 2 of 5 tasks",
    ),
    ("rbf_fails_more_than_neighbourhood", HOLDS, failure_runs, ""),
    (
        "rbf_fails_more_than_neighbourhood",
        DOES_NOT_HOLD,
        lambda: failure_runs(**{RBF: [2] * 5, HOOD: [12] * 5}),
        "the opposite is significant",
    ),
    (
        "rbf_fails_more_than_neighbourhood",
        NOT_SHOWN,
        lambda: failure_runs(**{RBF: [5] * 5, HOOD: [5] * 5}),
        "no significant difference",
    ),
    # causes of failures
    ("neighbourhood_failures_timeouts", HOLDS, failure_runs, ""),
    (
        "neighbourhood_failures_timeouts",
        DOES_NOT_HOLD,
        lambda: [
            dict(r, reason="no-plan") if (r["planner"], r["task"], r["run"]) == (HOOD, 2, 1) else r
            for r in failure_runs()
        ],
        "1 failure(s) end otherwise (no-plan)",
    ),
    (
        "neighbourhood_failures_timeouts",
        NOT_SHOWN,
        lambda: failure_runs(**{HOOD: ALL}),
        "no failures to judge",
    ),
    ("original_failures_no_plan", HOLDS, failure_runs, ""),
    (
        "original_failures_no_plan",
        DOES_NOT_HOLD,
        lambda: [
            dict(r, reason="timeout") if (r["planner"], r["run"]) == (ORIG, 1) else r
            for r in failure_runs()
        ],
        "5 failure(s) end otherwise (timeout)",
    ),
    (
        "original_failures_no_plan",
        NOT_SHOWN,
        lambda: failure_runs(**{ORIG: ALL}),
        "no failures to judge",
    ),
    # actions (Mann-Whitney, failures last)
    ("original_fewest_actions", HOLDS, action_runs, ""),
    (
        "original_fewest_actions",
        DOES_NOT_HOLD,
        lambda: action_runs(fails={ORIG: with_task(0, 2, 20)}),
        "task 2: no complete run (original)",
    ),
    (
        "original_fewest_actions",
        NOT_SHOWN,
        lambda: action_runs(**{ORIG: SAME, HOOD: SAME, RBF: SAME}),
        "no significant difference",
    ),
    ("neighbourhood_most_actions", HOLDS, action_runs, ""),
    (
        "neighbourhood_most_actions",
        DOES_NOT_HOLD,
        lambda: action_runs(**{HOOD: with_task((19, 20, 21), 4, (1, 2, 3))}),
        "task 4: the opposite is significant",
    ),
    (
        "neighbourhood_most_actions",
        NOT_SHOWN,
        lambda: action_runs(**{ORIG: SAME, HOOD: SAME, RBF: SAME}),
        "no significant",
    ),
    ("rbf_actions_between", HOLDS, action_runs, ""),
    (
        "rbf_actions_between",
        DOES_NOT_HOLD,
        lambda: action_runs(**{RBF: (30, 31, 32)}),
        "rbf takes fewer actions than neighbourhood: the opposite is significant",
    ),
    (
        "rbf_actions_between",
        NOT_SHOWN,
        lambda: action_runs(**{ORIG: SAME, HOOD: SAME, RBF: SAME}),
        "no significant",
    ),
    ("rbf_fewer_actions_than_neighbourhood", HOLDS, action_runs, ""),
    (
        "rbf_fewer_actions_than_neighbourhood",
        DOES_NOT_HOLD,
        lambda: action_runs(**{RBF: (30, 31)}),
        "the opposite is significant",
    ),
    (
        "rbf_fewer_actions_than_neighbourhood",
        NOT_SHOWN,
        lambda: action_runs(**{RBF: ACTIONS[HOOD]}),
        "no significant difference",
    ),
    # spreads
    ("original_sd_small", HOLDS, spread_runs, ""),
    (
        "original_sd_small",
        DOES_NOT_HOLD,
        lambda: spread_runs(**{ORIG: SPREADS[HOOD], HOOD: SPREADS[ORIG]}),
        "the opposite is significant",
    ),
    (
        "original_sd_small",
        NOT_SHOWN,
        lambda: spread_runs(**{ORIG: SAME, HOOD: SAME, RBF: SAME}),
        "no significant difference",
    ),
    ("neighbourhood_sd_large", HOLDS, spread_runs, ""),
    (
        "neighbourhood_sd_large",
        DOES_NOT_HOLD,
        lambda: spread_runs(**{ORIG: SPREADS[HOOD], HOOD: SPREADS[ORIG]}),
        "the opposite is significant",
    ),
    (
        "neighbourhood_sd_large",
        NOT_SHOWN,
        lambda: spread_runs(**{ORIG: SAME, HOOD: SAME, RBF: SAME}),
        "no significant difference",
    ),
    ("rbf_sd_smaller", HOLDS, spread_runs, ""),
    (
        "rbf_sd_smaller",
        DOES_NOT_HOLD,
        lambda: spread_runs(**{RBF: SPREADS[HOOD], HOOD: SPREADS[ORIG]}),
        "the opposite is significant",
    ),
    (
        "rbf_sd_smaller",
        NOT_SHOWN,
        lambda: spread_runs(**{RBF: SAME, HOOD: SAME}),
        "no significant difference",
    ),
    # the null claim of the t-tests
    (
        "no_significant_difference",
        HOLDS,
        lambda: grid({ORIG: ALL, HOOD: ALL, RBF: ALL}, {ORIG: SAME, HOOD: SAME, RBF: SAME}, n=24),
        "",
    ),
    (
        "no_significant_difference",
        DOES_NOT_HOLD,
        lambda: grid(
            {ORIG: ALL, HOOD: ALL, RBF: ALL},
            {ORIG: SAME, HOOD: with_task(SAME, 1, (45, 50, 55)), RBF: SAME},
            n=24,
        ),
        "2 of 15 comparisons significant after Holm",
    ),
    (
        "no_significant_difference",
        NOT_SHOWN,
        lambda: grid({ORIG: ALL, HOOD: ALL, RBF: ALL}, {ORIG: SAME, HOOD: SAME, RBF: SAME}, n=4),
        "with power < 80%",
    ),
    # similar (equivalence)
    ("rbf_similar_to_original", HOLDS, lambda: action_runs(**{RBF: ACTIONS[ORIG]}), ""),
    ("rbf_similar_to_original", DOES_NOT_HOLD, action_runs, "different in 5"),
    (
        "rbf_similar_to_original",
        NOT_SHOWN,
        lambda: grid({ORIG: ALL, RBF: ALL, HOOD: ALL}, {ORIG: (1, 10, 19), RBF: (1, 10, 19)}, n=6),
        "equivalence shown in only 0 of 5",
    ),
    # Table 1
    (
        "table1_in_intervals",
        HOLDS,
        lambda: grid(
            {
                p: [round(PAPER_FAILURE_RATE[t][p] * 22 / 100) for t in range(1, 6)]
                for p in PLANNERS
            },
            n=22,
        ),
        "15 of 15 inside",
    ),
    (
        "table1_in_intervals",
        DOES_NOT_HOLD,
        lambda: grid({p: [22] * 5 for p in PLANNERS}, n=22),
        "only 1 of 15 inside",
    ),
]


@pytest.mark.parametrize(
    ("key", "expected", "make", "why"), CASES, ids=[f"{k}-{v}" for k, v, *_ in CASES]
)
def test_each_outcome_of_each_claim(
    key: str, expected: str, make: Callable[[], Runs], why: str
) -> None:
    row = verdicts(make())[key]
    assert row.verdict == expected, (row.why, row.ours)
    assert why in row.why
    assert row.explorations == 1 and row.explorations_holding == int(expected == HOLDS)


def test_every_claim_has_all_three_outcomes_tested() -> None:
    tested = {(k, v) for k, v, *_ in CASES}
    extra = {("educated_guesses", v) for v in (HOLDS, DOES_NOT_HOLD, NOT_SHOWN)}
    extra |= {("fig6_converges", v) for v in (HOLDS, DOES_NOT_HOLD, NOT_SHOWN)}
    extra |= {("table1_in_intervals", NOT_SHOWN)}  # the thresholds test
    for spec in CLAIMS:
        for v in (HOLDS, DOES_NOT_HOLD, NOT_SHOWN):
            assert (spec.key, v) in tested | extra, (spec.key, v)


# -- the wording "in all cases" -------------------------------------------------------------------


def test_an_every_task_claim_failing_one_task_does_not_hold() -> None:
    # the pooled test favours the claim, yet task 3 contradicts it significantly
    runs = failure_runs(**{ORIG: with_task(14, 3, 2), RBF: with_task(7, 3, 18)})
    row = verdicts(runs)["original_fails_most"]
    assert row.verdict == DOES_NOT_HOLD and row.why.startswith("original fails more than rbf")
    # the same task contradicting a "most" claim leaves it standing: the pooled test decides
    assert verdicts(runs)["neighbourhood_fails_less"].verdict == HOLDS


def test_ties_are_consistent_with_most_and_fewest() -> None:
    # the paper's own task 5 ties original and RBF at 14 %: "fails most in all cases" still holds
    row = verdicts(failure_runs(**{ORIG: with_task(14, 5, 7)}))["original_fails_most"]
    assert row.verdict == HOLDS


def test_a_task_without_a_complete_run_counts_against_an_action_claim() -> None:
    runs = action_runs(fails={ORIG: with_task(0, 2, 20)})
    rows = verdicts(runs)
    assert rows["original_fewest_actions"].verdict == DOES_NOT_HOLD
    assert "no complete run (original)" in rows["original_fewest_actions"].why
    assert "– " in rows["original_fewest_actions"].ours  # the task stays in the row, as a dash
    # "between" is worded without "in all cases": its pooled rank test counts the failures last
    between = rows["rbf_actions_between"]
    assert between.verdict == HOLDS and "claimed direction in 4 of 5 tasks" in between.why


def test_mann_whitney_ranks_failures_last() -> None:
    # every complete original run is quicker, but it fails 15 of 20: ranked last, it is slower
    runs = action_runs(fails={ORIG: [15] * 5})
    row = verdicts(runs)["original_fewest_actions"]
    assert row.verdict == DOES_NOT_HOLD and "the opposite is significant" in row.why
    assert "Welch original/neighbourhood: 5 of 5 tasks significant" in row.ours


# -- Table 1 thresholds ---------------------------------------------------------------------------


def table1_runs(inside: int) -> Runs:
    """22 runs per cell: ``inside`` cells with the paper's failure count, the others far off."""
    out: Runs = []
    cells = [(t, p) for t in range(1, 6) for p in PLANNERS]
    for i, (t, p) in enumerate(cells):
        paper = round(PAPER_FAILURE_RATE[t][p] * 22 / 100)
        k = paper if i < inside else (0 if paper > 11 else 22)
        out += cell(t, p, 22, k)
    return out


@pytest.mark.parametrize(
    ("inside", "expected"), [(11, NOT_SHOWN), (12, HOLDS), (7, DOES_NOT_HOLD), (8, NOT_SHOWN)]
)
def test_table1_thresholds(inside: int, expected: str) -> None:
    row = verdicts(table1_runs(inside))["table1_in_intervals"]
    assert row.ours.startswith(f"{inside} of 15 ")
    assert row.verdict == expected


# -- Fig. 6 ---------------------------------------------------------------------------------------


def sweep(
    curves: dict[int, list[float]],
    sizes: tuple[int, ...] = (10, 25, 50, 100, 200, 300),
) -> dict[str, np.ndarray]:
    rows = [(a, s, v) for a, vs in curves.items() for s, v in zip(sizes, vs, strict=True)]
    return {
        "action": np.array([r[0] for r in rows]),
        "n_hidden": np.array([r[1] for r in rows]),
        "val_rms": np.array([r[2] for r in rows]),
        "mean_val_rms": np.full(len(rows), 0.88),
    }


FLAT = [1.0, 0.9, 0.8, 0.70, 0.69, 0.72]


def test_fig6_outcomes() -> None:
    runs = failure_runs()
    row = verdicts(runs, sweep=sweep(dict.fromkeys(range(4), FLAT)))["fig6_converges"]
    assert row.verdict == HOLDS and "mean predictor 0.88" in row.ours
    assert (row.explorations_holding, row.explorations) == (1, 1)
    rising = {0: [0.64, 0.70, 0.67, 0.73, 0.82, 0.91], 1: FLAT, 2: FLAT, 3: FLAT}
    row = verdicts(runs, sweep=sweep(rising))["fig6_converges"]
    assert row.verdict == DOES_NOT_HOLD and "forward (42 % above its minimum at 300" in row.why
    row = verdicts(runs, sweep=sweep(dict.fromkeys(range(4), FLAT[:4]), (10, 25, 50, 100)))[
        "fig6_converges"
    ]
    assert row.verdict == NOT_SHOWN and "fewer than 2 sizes beyond 50" in row.why
    row = verdicts(runs)["fig6_converges"]
    assert (row.verdict, row.why, row.explorations) == (NOT_SHOWN, "no sweep in this run", 0)


# -- educated guesses -----------------------------------------------------------------------------


def test_educated_guesses_need_the_random_control() -> None:
    base = failure_runs()
    planners = (*PLANNERS, RANDOM_CONTROL)
    row = verdicts(base)["educated_guesses"]
    assert row.verdict == NOT_SHOWN
    assert "no random-guess control in this run: add rbf_random" in row.why
    better = base + grid({RANDOM_CONTROL: [17] * 5})
    assert verdicts(better, planners)["educated_guesses"].verdict == HOLDS
    worse = base + grid({RANDOM_CONTROL: [0] * 5})
    assert verdicts(worse, planners)["educated_guesses"].verdict == DOES_NOT_HOLD
    same = base + grid({RANDOM_CONTROL: [7] * 5})
    row = verdicts(same, planners)["educated_guesses"]
    assert row.verdict == NOT_SHOWN and "no significant difference" in row.why


def test_planners_beyond_the_paper_do_not_change_the_paper_claims() -> None:
    extra = grid({"counted": [20] * 5})
    plain = verdicts(failure_runs())
    wider = verdicts(failure_runs() + extra, (*PLANNERS, "counted"))
    for key, row in plain.items():
        assert (wider[key].verdict, wider[key].ours) == (row.verdict, row.ours), key


def test_claims_on_planners_not_run_are_not_shown() -> None:
    runs = [r for r in failure_runs() if r["planner"] != RBF]
    rows = verdicts(runs, (ORIG, HOOD))
    for key in (
        "rbf_fails_less",
        "rbf_fails_more_than_neighbourhood",
        "rbf_actions_between",
        "rbf_sd_smaller",
        "rbf_similar_to_original",
    ):
        assert (rows[key].verdict, rows[key].why) == (NOT_SHOWN, "not run: rbf"), key
    assert rows["original_fails_most"].verdict == HOLDS


# -- explorations ---------------------------------------------------------------------------------


def test_holds_in_k_of_n_explorations() -> None:
    good = [failure_runs() for _ in range(2)]
    flat = failure_runs(**{RBF: [14] * 5})  # RBF as bad as the original in this exploration
    runs = [dict(r, seed=s) for s, rs in zip((11, 12, 13), [*good, flat], strict=True) for r in rs]
    rows = verdicts(runs)
    row = rows["rbf_fails_less"]
    assert row.verdict == HOLDS and (row.explorations_holding, row.explorations) == (2, 3)
    assert "140/300 vs 210/300 failed" in row.why  # pooled over the (seed, task) strata
    assert rows["neighbourhood_fails_less"].explorations_holding == 3
    table = claim_table(runs, PLANNERS, 5)
    assert table.seeds == (11, 12, 13)
    # one exploration: its own verdict
    alone = verdicts([r for r in runs if r["seed"] == 13])["rbf_fails_less"]
    assert (alone.verdict, alone.explorations_holding, alone.explorations) == (NOT_SHOWN, 0, 1)


def test_strata_are_seed_and_task() -> None:
    """Simpson's paradox: within every stratum RBF fails less, but pooled naively it fails
    more, because it ran mostly in the hard exploration. CMH over (seed, task) sees the truth."""
    runs = [
        *cell(1, RBF, 20, 2, seed=1),
        *cell(1, ORIG, 80, 40, seed=1),
        *cell(1, RBF, 80, 64, seed=2),
        *cell(1, ORIG, 20, 20, seed=2),
    ]
    row = verdicts(runs, n_tasks=1)["rbf_fails_less"]
    naive_rbf, naive_orig = 66 / 100, 60 / 100
    assert naive_rbf > naive_orig
    assert row.verdict == HOLDS, row.why


# -- the two readings -----------------------------------------------------------------------------


def test_claims_under_the_arrival_reading() -> None:
    runs = failure_runs()
    # half the neighbourhood's complete runs ended 1.7 m from the goal: aliased arrivals
    runs = [
        dict(r, final_distance_m=1.7)
        if r["planner"] == HOOD and r["complete"] and r["run"] % 2
        else r
        for r in runs
    ]
    reading = arrival_reading(ExperimentConfig())
    goal = verdicts(runs)
    seen = claim_table(runs, PLANNERS, 5, reading)
    assert seen.reading is reading
    assert goal["neighbourhood_failures_timeouts"].verdict == HOLDS
    row = seen.by_key()["neighbourhood_failures_timeouts"]
    assert row.verdict == DOES_NOT_HOLD and "(goal)" in row.why


# -- one rule -------------------------------------------------------------------------------------


def test_one_rule_object_everywhere() -> None:
    table = claim_table(failure_runs(), PLANNERS, 5)
    assert table.rule is CLAIM_RULE is claims_module.CLAIM_RULE is judge_module.CLAIM_RULE
    for words in (
        "HOLDS",
        "DOES NOT HOLD",
        "NOT SHOWN",
        "Cochran-Mantel-Haenszel",
        "ranked last",
        "Holm",
        "12 of 15",
        "no complete run",
    ):
        assert words in CLAIM_RULE
    verdict_set = {r.verdict for r in table}
    assert verdict_set <= {HOLDS, DOES_NOT_HOLD, NOT_SHOWN}
    md = markdown_table(claims_block(table))
    assert md.startswith("| claim (where the paper makes it) |")


def test_quantifier_is_checked() -> None:
    order = judge_module.Ordering("x", "CMH", (), 1, 0.01, "n", False)
    with pytest.raises(ValueError, match="quantifier"):
        judge_module.judge(order, "some")
    assert judge_module.judge(order, "most").why.startswith("too few runs")


def test_claims_are_those_of_the_paper() -> None:
    keys = [spec.key for spec in CLAIMS]
    assert len(keys) == len(set(keys)) == 18
    assert {spec.quantifier for spec in CLAIMS} <= {
        "every",
        "most",
        "overall",
        "all",
        "null",
        "similar",
        "threshold",
    }
    assert all(a != b for a, b in itertools.pairwise(keys))
