"""The paper's statistics of an experiment, side by side with the paper's own values.

* :func:`failure_table` — Table 1: failure rate (%) per task and planner, with the number of runs,
  failures and a 95 % Wilson score interval.
* :func:`actions_table` — Table 2: mean and sample SD (``ddof=1``) of the number of actions over the
  *complete* runs per task and planner.
* :func:`welch_tests` — Welch t-tests on the actions of complete runs between each pair of planners
  per task (the paper: "no statistically significant difference ... (t-test, p=0.05)").
* :func:`fisher_tests` — Fisher exact tests on the failure counts between each pair of planners.
* :func:`aliasing_summary` — complete runs that ended physically far from the goal pose: the map
  unit matched, the place did not (perceptual aliasing).

Every function takes run results as dicts (as stored by
:class:`~subsymbolic.experiment.store.ResultsStore`) and returns a small table object: a sequence
of frozen dataclass rows with ``to_records()`` (list of dicts); :mod:`subsymbolic.report.tables`
turns each into a table for the reports (this module formats no text). Tasks are numbered from 1.
Results whose task or planner lies outside the table's grid are left out.
P-values are not corrected for multiple comparisons, as in the paper.
"""

from __future__ import annotations

import itertools
import math
import warnings
from collections.abc import Iterable, Iterator, Mapping, Sequence
from dataclasses import asdict, dataclass
from typing import Any, Generic, TypeVar

import numpy as np

#: Paper, Table 1: failure rate (%) per task (from 1) and planner, out of 22 runs.
PAPER_FAILURE_RATE: dict[int, dict[str, float]] = {
    1: {"original": 36, "neighbourhood": 9, "rbf": 14},
    2: {"original": 27, "neighbourhood": 18, "rbf": 18},
    3: {"original": 59, "neighbourhood": 18, "rbf": 27},
    4: {"original": 91, "neighbourhood": 32, "rbf": 55},
    5: {"original": 14, "neighbourhood": 0, "rbf": 14},
}

#: Paper, Table 2: (mean, SD) of the number of actions over complete runs, per task and planner.
PAPER_ACTIONS: dict[int, dict[str, tuple[float, float]]] = {
    1: {"original": (10.1, 5.3), "neighbourhood": (14.3, 11.6), "rbf": (10.4, 5.8)},
    2: {"original": (10.6, 6.4), "neighbourhood": (15.2, 13.7), "rbf": (10.7, 10.1)},
    3: {"original": (9.7, 8.0), "neighbourhood": (19.1, 17.1), "rbf": (9.7, 8.1)},
    4: {"original": (19.5, 4.9), "neighbourhood": (34.4, 18.3), "rbf": (31.7, 16.9)},
    5: {"original": (6.4, 3.7), "neighbourhood": (10.2, 7.2), "rbf": (8.5, 7.1)},
}

#: Paper: significance level of its t-tests.
PAPER_ALPHA = 0.05

#: Two-sided 95 % standard normal quantile, ``scipy.stats.norm.ppf(0.975)``.
Z_95 = 1.959963984540054

Row = TypeVar("Row")
Result = Mapping[str, Any]


# -- table container ------------------------------------------------------------------------------


class _Table(Sequence[Row], Generic[Row]):
    """A sequence of rows with a Markdown rendering."""

    def __init__(self, rows: Iterable[Row], planners: Sequence[str], n_tasks: int) -> None:
        self.rows: tuple[Row, ...] = tuple(rows)
        self.planners: tuple[str, ...] = tuple(planners)
        self.n_tasks = n_tasks

    def __len__(self) -> int:
        return len(self.rows)

    def __getitem__(self, index: Any) -> Any:
        return self.rows[index]

    def __iter__(self) -> Iterator[Row]:
        return iter(self.rows)

    def __repr__(self) -> str:
        return f"{type(self).__name__}({len(self.rows)} rows, planners={self.planners})"

    def to_records(self) -> list[dict[str, Any]]:
        """The rows as plain dicts (for JSON, pandas)."""
        return [asdict(r) for r in self.rows]  # type: ignore[call-overload]


def _check_grid(planners: Sequence[str], n_tasks: int) -> tuple[str, ...]:
    names = tuple(planners)
    if not names or len(set(names)) != len(names):
        raise ValueError(f"planners must be non-empty and distinct, got {names}")
    if n_tasks < 1:
        raise ValueError(f"n_tasks must be at least 1, got {n_tasks}")
    return names


def _group(
    results: Iterable[Result], planners: Sequence[str], n_tasks: int
) -> dict[tuple[int, str], list[Result]]:
    cells: dict[tuple[int, str], list[Result]] = {
        (t, p): [] for t in range(1, n_tasks + 1) for p in planners
    }
    for r in results:
        cell = cells.get((int(r["task"]), str(r["planner"])))
        if cell is not None:
            cell.append(r)
    return cells


def _complete_actions(cell: Iterable[Result]) -> np.ndarray:
    return np.array([float(r["actions"]) for r in cell if r["complete"]], dtype=float)


# -- Table 1: failure rate ------------------------------------------------------------------------


def wilson_interval(failures: int, n: int, z: float = Z_95) -> tuple[float, float]:
    """Wilson score interval of a binomial proportion ``failures / n`` (as fractions).

    Returns ``(nan, nan)`` for ``n == 0``.

    Examples
    --------
    >>> lo, hi = wilson_interval(0, 10)
    >>> round(lo, 6), round(hi, 4)
    (0.0, 0.2775)
    """
    if n < 0 or not 0 <= failures <= max(n, 0):
        raise ValueError(f"need 0 <= failures <= n, got failures={failures}, n={n}")
    if n == 0:
        return math.nan, math.nan
    p = failures / n
    z2 = z * z
    denom = 1.0 + z2 / n
    centre = (p + z2 / (2 * n)) / denom
    half = z / denom * math.sqrt(p * (1 - p) / n + z2 / (4 * n * n))
    # The bounds are exactly 0 at k = 0 and exactly 1 at k = n; rounding would miss them.
    lo = 0.0 if failures == 0 else max(0.0, centre - half)
    hi = 1.0 if failures == n else min(1.0, centre + half)
    return lo, hi


@dataclass(frozen=True)
class FailureRow:
    """One cell of Table 1. Rates in percent; NaN where there are no runs."""

    task: int
    planner: str
    n: int
    failures: int
    rate_pct: float
    ci_low_pct: float
    ci_high_pct: float
    paper_pct: float | None


class FailureTable(_Table[FailureRow]):
    """Table 1: failure rate per task and planner, ours beside the paper's."""


def failure_table(results: Iterable[Result], planners: Sequence[str], n_tasks: int) -> FailureTable:
    """Table 1: failure rate (incomplete runs / runs, %) per task and planner.

    Parameters
    ----------
    results
        Run results with at least ``task``, ``planner`` and ``complete``.
    planners
        The planners, in column order.
    n_tasks
        Tasks ``1..n_tasks`` are tabulated.

    Examples
    --------
    >>> rs = [{"task": 1, "planner": "rbf", "complete": c} for c in (True, True, False, True)]
    >>> row = failure_table(rs, ("rbf",), 1)[0]
    >>> row.n, row.failures, row.rate_pct, row.paper_pct
    (4, 1, 25.0, 14)
    """
    names = _check_grid(planners, n_tasks)
    cells = _group(results, names, n_tasks)
    rows = []
    for t in range(1, n_tasks + 1):
        for p in names:
            cell = cells[(t, p)]
            n = len(cell)
            k = sum(1 for r in cell if not r["complete"])
            lo, hi = wilson_interval(k, n)
            rows.append(
                FailureRow(
                    task=t,
                    planner=p,
                    n=n,
                    failures=k,
                    rate_pct=100.0 * k / n if n else math.nan,
                    ci_low_pct=100.0 * lo,
                    ci_high_pct=100.0 * hi,
                    paper_pct=PAPER_FAILURE_RATE.get(t, {}).get(p),
                )
            )
    return FailureTable(rows, names, n_tasks)


# -- Table 2: number of actions -------------------------------------------------------------------


@dataclass(frozen=True)
class ActionsRow:
    """One cell of Table 2: actions over complete runs (``sd`` is NaN below 2 runs)."""

    task: int
    planner: str
    n_complete: int
    mean: float
    sd: float
    paper_mean: float | None
    paper_sd: float | None


class ActionsTable(_Table[ActionsRow]):
    """Table 2: mean and SD of actions over complete runs, ours beside the paper's."""


def actions_table(results: Iterable[Result], planners: Sequence[str], n_tasks: int) -> ActionsTable:
    """Table 2: mean and sample SD (``ddof=1``) of ``actions`` over complete runs.

    Examples
    --------
    >>> rs = [{"task": 1, "planner": "rbf", "complete": True, "actions": a} for a in (4, 6)]
    >>> rs.append({"task": 1, "planner": "rbf", "complete": False, "actions": 99})
    >>> row = actions_table(rs, ("rbf",), 1)[0]
    >>> row.n_complete, row.mean, round(row.sd, 4)
    (2, 5.0, 1.4142)
    """
    names = _check_grid(planners, n_tasks)
    cells = _group(results, names, n_tasks)
    rows = []
    for t in range(1, n_tasks + 1):
        for p in names:
            x = _complete_actions(cells[(t, p)])
            paper = PAPER_ACTIONS.get(t, {}).get(p)
            rows.append(
                ActionsRow(
                    task=t,
                    planner=p,
                    n_complete=int(x.size),
                    mean=float(x.mean()) if x.size else math.nan,
                    sd=float(x.std(ddof=1)) if x.size >= 2 else math.nan,
                    paper_mean=None if paper is None else paper[0],
                    paper_sd=None if paper is None else paper[1],
                )
            )
    return ActionsTable(rows, names, n_tasks)


# -- tests between planners -----------------------------------------------------------------------


@dataclass(frozen=True)
class WelchRow:
    """Welch t-test of actions (complete runs) between two planners on one task.

    ``statistic`` and ``p_value`` are NaN, and ``significant`` is None ("n/a"), when either
    planner has fewer than 2 complete runs or both samples are constant.
    """

    task: int
    planner_a: str
    planner_b: str
    n_a: int
    n_b: int
    mean_a: float
    mean_b: float
    statistic: float
    p_value: float
    alpha: float
    significant: bool | None


class WelchTable(_Table[WelchRow]):
    """Welch t-tests between pairs of planners per task."""


def welch_tests(
    results: Iterable[Result],
    planners: Sequence[str],
    n_tasks: int,
    alpha: float = PAPER_ALPHA,
) -> WelchTable:
    """Welch t-tests (unequal variances) on actions of complete runs, each planner pair, each task.

    Computed with ``scipy.stats.ttest_ind(a, b, equal_var=False)``; pairs follow the order of
    ``planners`` (``(p0, p1), (p0, p2), (p1, p2), ...``).

    Examples
    --------
    >>> rs = [{"task": 1, "planner": p, "complete": True, "actions": a}
    ...       for p, xs in (("original", (5, 6, 7)), ("rbf", (9, 12, 15))) for a in xs]
    >>> row = welch_tests(rs, ("original", "rbf"), 1)[0]
    >>> round(row.statistic, 3), row.significant
    (-3.286, False)
    """
    from scipy import stats as sps

    names = _check_grid(planners, n_tasks)
    cells = _group(results, names, n_tasks)
    rows = []
    for t in range(1, n_tasks + 1):
        for a, b in itertools.combinations(names, 2):
            xa = _complete_actions(cells[(t, a)])
            xb = _complete_actions(cells[(t, b)])
            stat = p = math.nan
            if xa.size >= 2 and xb.size >= 2 and (xa.var() > 0 or xb.var() > 0):
                with warnings.catch_warnings():
                    warnings.simplefilter("ignore", RuntimeWarning)
                    res = sps.ttest_ind(xa, xb, equal_var=False)
                stat, p = float(res.statistic), float(res.pvalue)
            rows.append(
                WelchRow(
                    task=t,
                    planner_a=a,
                    planner_b=b,
                    n_a=int(xa.size),
                    n_b=int(xb.size),
                    mean_a=float(xa.mean()) if xa.size else math.nan,
                    mean_b=float(xb.mean()) if xb.size else math.nan,
                    statistic=stat,
                    p_value=p,
                    alpha=alpha,
                    significant=None if math.isnan(p) else bool(p < alpha),
                )
            )
    return WelchTable(rows, names, n_tasks)


@dataclass(frozen=True)
class FisherRow:
    """Fisher exact test of failure counts between two planners on one task.

    ``odds_ratio`` is that of failing with planner A against planner B; NaN values and
    ``significant=None`` when either planner has no runs.
    """

    task: int
    planner_a: str
    planner_b: str
    failures_a: int
    n_a: int
    failures_b: int
    n_b: int
    odds_ratio: float
    p_value: float
    alpha: float
    significant: bool | None


class FisherTable(_Table[FisherRow]):
    """Fisher exact tests of failure counts between pairs of planners per task."""


def fisher_tests(
    results: Iterable[Result],
    planners: Sequence[str],
    n_tasks: int,
    alpha: float = PAPER_ALPHA,
) -> FisherTable:
    """Two-sided Fisher exact tests on failure counts, each planner pair, each task.

    The 2×2 table is ``[[failures_a, successes_a], [failures_b, successes_b]]``, tested with
    ``scipy.stats.fisher_exact``.

    Examples
    --------
    >>> rs = [{"task": 1, "planner": "original", "complete": i < 2} for i in range(10)]
    >>> rs += [{"task": 1, "planner": "rbf", "complete": i < 9} for i in range(10)]
    >>> row = fisher_tests(rs, ("original", "rbf"), 1)[0]
    >>> row.failures_a, row.failures_b, round(row.p_value, 4), row.significant
    (8, 1, 0.0055, True)
    """
    from scipy import stats as sps

    names = _check_grid(planners, n_tasks)
    cells = _group(results, names, n_tasks)
    rows = []
    for t in range(1, n_tasks + 1):
        for a, b in itertools.combinations(names, 2):
            ca, cb = cells[(t, a)], cells[(t, b)]
            fa = sum(1 for r in ca if not r["complete"])
            fb = sum(1 for r in cb if not r["complete"])
            odds = p = math.nan
            if ca and cb:
                res = sps.fisher_exact([[fa, len(ca) - fa], [fb, len(cb) - fb]])
                odds, p = float(res[0]), float(res[1])
            rows.append(
                FisherRow(
                    task=t,
                    planner_a=a,
                    planner_b=b,
                    failures_a=fa,
                    n_a=len(ca),
                    failures_b=fb,
                    n_b=len(cb),
                    odds_ratio=odds,
                    p_value=p,
                    alpha=alpha,
                    significant=None if math.isnan(p) else bool(p < alpha),
                )
            )
    return FisherTable(rows, names, n_tasks)


# -- perceptual aliasing --------------------------------------------------------------------------


@dataclass(frozen=True)
class AliasingRow:
    """Complete runs of one task and planner that ended far from the goal pose."""

    task: int
    planner: str
    n_complete: int
    n_far: int
    fraction: float
    max_distance_m: float
    far_runs: tuple[str, ...]


class AliasingTable(_Table[AliasingRow]):
    """Complete runs that ended farther than a threshold from the goal (perceptual aliasing)."""

    def __init__(
        self,
        rows: Iterable[AliasingRow],
        planners: Sequence[str],
        n_tasks: int,
        far_from_goal_m: float,
    ) -> None:
        super().__init__(rows, planners, n_tasks)
        self.far_from_goal_m = far_from_goal_m

    @property
    def total_far(self) -> int:
        """Complete runs that ended far from the goal, over all tasks and planners."""
        return sum(r.n_far for r in self.rows)


def aliasing_summary(
    results: Iterable[Result],
    far_from_goal_m: float,
    planners: Sequence[str] | None = None,
    n_tasks: int | None = None,
) -> AliasingTable:
    """Complete runs that ended farther than ``far_from_goal_m`` from the goal pose.

    Parameters
    ----------
    results
        Run results with ``task``, ``planner``, ``run``, ``complete``, ``final_distance_m``.
    far_from_goal_m
        Distance threshold in metres (``experiment.far_from_goal_m`` of the configuration).
    planners, n_tasks
        The grid; by default the planners (in order of first appearance) and the largest task
        found in ``results``.

    Examples
    --------
    >>> rs = [{"task": 1, "planner": "rbf", "run": i + 1, "complete": True, "final_distance_m": d}
    ...       for i, d in enumerate((0.1, 0.9, 0.2))]
    >>> row = aliasing_summary(rs, 0.5)[0]
    >>> row.n_complete, row.n_far, row.far_runs
    (3, 1, ('t1-rbf-r02',))
    """
    from subsymbolic.experiment.specs import RunSpec

    if not far_from_goal_m > 0:
        raise ValueError(f"far_from_goal_m must be positive, got {far_from_goal_m}")
    items = list(results)
    if planners is None:
        planners = tuple(dict.fromkeys(str(r["planner"]) for r in items))
    if n_tasks is None:
        n_tasks = max((int(r["task"]) for r in items), default=0)
    if not planners or n_tasks < 1:
        return AliasingTable([], tuple(planners), max(n_tasks, 0), far_from_goal_m)
    names = _check_grid(planners, n_tasks)
    cells = _group(items, names, n_tasks)
    rows = []
    for t in range(1, n_tasks + 1):
        for p in names:
            complete = [r for r in cells[(t, p)] if r["complete"]]
            dist = np.array([float(r["final_distance_m"]) for r in complete], dtype=float)
            far = sorted(
                (r for r, d in zip(complete, dist, strict=True) if d > far_from_goal_m),
                key=lambda r: int(r["run"]),
            )
            finite = dist[np.isfinite(dist)]
            rows.append(
                AliasingRow(
                    task=t,
                    planner=p,
                    n_complete=len(complete),
                    n_far=len(far),
                    fraction=len(far) / len(complete) if complete else math.nan,
                    max_distance_m=float(finite.max()) if finite.size else math.nan,
                    far_runs=tuple(RunSpec(t, p, int(r["run"])).key for r in far),
                )
            )
    return AliasingTable(rows, names, n_tasks, far_from_goal_m)


# -- did it reproduce? ----------------------------------------------------------------------------

#: Verdicts of :func:`claim_table`.
HOLDS = "holds"
DOES_NOT_HOLD = "does not hold"
NOT_TESTABLE = "not testable"


def verdict(k: int, n: int, quantifier: str = "every", unit: str = "tasks") -> str:
    """The verdict on a claim that holds in ``k`` of ``n`` tasks (or cells).

    ``quantifier`` is ``"every"`` (the claim is made of every task: it holds only if ``k == n``)
    or ``"most"`` (it holds if ``k > n / 2``). Otherwise it "holds in k of n tasks", or "does
    not hold" when ``k == 0``; with ``n == 0`` nothing can be tested.

    Examples
    --------
    >>> verdict(5, 5), verdict(3, 5), verdict(3, 5, "most"), verdict(0, 5), verdict(0, 0)
    ('holds', 'holds in 3 of 5 tasks', 'holds', 'does not hold', 'not testable')
    """
    if quantifier not in ("every", "most"):
        raise ValueError(f"quantifier must be 'every' or 'most', got {quantifier!r}")
    if not 0 <= k <= n:
        raise ValueError(f"need 0 <= k <= n, got k={k}, n={n}")
    if n == 0:
        return NOT_TESTABLE
    if k == n or (quantifier == "most" and 2 * k > n):
        return HOLDS
    if k == 0:
        return DOES_NOT_HOLD
    return f"holds in {k} of {n} {unit}"


@dataclass(frozen=True)
class ClaimRow:
    """One claim of the paper, tested on our runs and on the paper's own tables.

    ``holds_in`` of ``out_of`` tasks (or cells) satisfy it here, ``paper_holds_in`` of
    ``paper_out_of`` in the paper's Table 1 / Table 2 (``None`` where the paper states it in
    its text only).
    """

    key: str
    claim: str
    source: str
    statistic: str
    ours: str
    paper: str
    holds_in: int
    out_of: int
    paper_holds_in: int | None
    paper_out_of: int | None
    verdict: str


class ClaimTable(_Table[ClaimRow]):
    """"Did it reproduce?": the paper's claims with our verdicts."""

    def by_key(self) -> dict[str, ClaimRow]:
        """The rows by their ``key``."""
        return {r.key: r for r in self.rows}


def _task_rates(
    cells: Mapping[tuple[int, str], list[Result]], planner: str, n_tasks: int
) -> dict[int, float]:
    """Failure rate (fraction) per task with runs."""
    out = {}
    for t in range(1, n_tasks + 1):
        cell = cells[(t, planner)]
        if cell:
            out[t] = sum(1 for r in cell if not r["complete"]) / len(cell)
    return out


def _task_means(
    cells: Mapping[tuple[int, str], list[Result]], planner: str, n_tasks: int
) -> dict[int, float]:
    """Mean actions of complete runs per task with complete runs."""
    out = {}
    for t in range(1, n_tasks + 1):
        x = _complete_actions(cells[(t, planner)])
        if x.size:
            out[t] = float(x.mean())
    return out


def _paper_rates(planner: str, n_tasks: int) -> dict[int, float]:
    return {
        t: PAPER_FAILURE_RATE[t][planner] / 100.0
        for t in range(1, n_tasks + 1)
        if planner in PAPER_FAILURE_RATE.get(t, {})
    }


def _paper_means(planner: str, n_tasks: int) -> dict[int, float]:
    return {
        t: PAPER_ACTIONS[t][planner][0]
        for t in range(1, n_tasks + 1)
        if planner in PAPER_ACTIONS.get(t, {})
    }


def _compare(
    per_planner: Mapping[str, Mapping[int, float]],
    test: Any,
    names: Sequence[str],
) -> tuple[int, int, list[int]]:
    """Tasks where ``test(*values)`` holds, of tasks where all ``names`` have a value."""
    common = sorted(set.intersection(*(set(per_planner[p]) for p in names)))
    ok = [t for t in common if test(*(per_planner[p][t] for p in names))]
    return len(ok), len(common), ok


def _pct_list(values: Mapping[int, float], n_tasks: int) -> str:
    return " / ".join(
        f"{100.0 * values[t]:.0f}" if t in values else "–" for t in range(1, n_tasks + 1)
    )


def _num_list(values: Mapping[int, float], n_tasks: int) -> str:
    return " / ".join(
        f"{values[t]:.1f}" if t in values else "–" for t in range(1, n_tasks + 1)
    )


def claim_table(
    results: Iterable[Result],
    planners: Sequence[str],
    n_tasks: int,
    alpha: float = PAPER_ALPHA,
) -> ClaimTable:
    """"Did it reproduce?": each claim of the paper's section 4.3 tested on our runs.

    Claims about failure rates and actions are tested task by task, on our runs and, with the
    same test, on the paper's Tables 1 and 2; a claim the paper makes of every task ("in all
    cases") holds here only if it holds in every task, one it makes of most tasks ("in most
    cases", "tends to") if it holds in more than half (:func:`verdict`). Ties count for "fails
    most" and "fewest / most actions" (the paper's own Table 1 ties original and RBF on task 5,
    and calls the original planner the one that fails most "in all cases"), but not for
    "fails less". Claims on planners that were not run are "not testable".

    Parameters
    ----------
    results
        Run results with ``task``, ``planner``, ``complete``, ``reason`` and ``actions``.
    planners
        The planners that were run.
    n_tasks
        Tasks ``1..n_tasks``.
    alpha
        Significance level of the t-tests claim.

    Returns
    -------
    ClaimTable
        Rows with keys ``original_fails_most``, ``neighbourhood_fails_less``,
        ``rbf_fails_less``, ``rbf_fails_more_than_neighbourhood``,
        ``neighbourhood_failures_timeouts``, ``original_failures_no_plan``,
        ``original_fewest_actions``, ``neighbourhood_most_actions``, ``rbf_actions_between``,
        ``no_significant_difference`` and ``table1_in_intervals``.

    Examples
    --------
    >>> rs = [{"task": 1, "planner": p, "complete": c, "reason": "goal" if c else r,
    ...        "actions": 5}
    ...       for p, c, r in (("original", False, "no-plan"), ("original", True, ""),
    ...                       ("neighbourhood", True, ""), ("neighbourhood", True, ""))]
    >>> claims = claim_table(rs, ("original", "neighbourhood"), 1).by_key()
    >>> claims["original_fails_most"].verdict, claims["rbf_fails_less"].verdict
    ('holds', 'not testable')
    """
    items = list(results)
    names = _check_grid(planners, n_tasks)
    cells = _group(items, names, n_tasks)
    known = ("original", "neighbourhood", "rbf")
    rates = {p: _task_rates(cells, p, n_tasks) if p in names else {} for p in known}
    means = {p: _task_means(cells, p, n_tasks) if p in names else {} for p in known}
    p_rates = {p: _paper_rates(p, n_tasks) for p in known}
    p_means = {p: _paper_means(p, n_tasks) for p in known}
    rows: list[ClaimRow] = []

    def per_task(
        key: str,
        claim: str,
        source: str,
        statistic: str,
        needs: Sequence[str],
        test: Any,
        quantifier: str,
        kind: str,
    ) -> None:
        ours_v, paper_v = (rates, p_rates) if kind == "rate" else (means, p_means)
        fmt = _pct_list if kind == "rate" else _num_list
        if not all(p in names for p in needs):
            rows.append(ClaimRow(key, claim, source, statistic,
                                 f"not run: {', '.join(p for p in needs if p not in names)}",
                                 "", 0, 0, None, None, NOT_TESTABLE))
            return
        k, n, _ = _compare(ours_v, test, needs)
        pk, pn, _ = _compare(paper_v, test, needs)
        ours = f"{k} of {n} tasks; " + "; ".join(
            f"{p} {fmt(ours_v[p], n_tasks)}" for p in needs
        )
        paper = f"{pk} of {pn} tasks; " + "; ".join(
            f"{p} {fmt(paper_v[p], n_tasks)}" for p in needs
        )
        rows.append(ClaimRow(key, claim, source, statistic, ours, paper, k, n, pk, pn,
                             verdict(k, n, quantifier)))

    # The paper's claims compare its three planners; planners beyond the paper are left out.
    others = [p for p in known if p in names and p != "original"]
    per_task(
        "original_fails_most", "The original planner fails most, in every task", "§4.3",
        "tasks where its failure rate is at least every other planner's (%)",
        ["original", *others], lambda o, *xs: all(o >= x for x in xs), "every", "rate",
    )
    per_task(
        "neighbourhood_fails_less", "The neighbourhood planner fails less than the original",
        "§4.3", "tasks with a lower failure rate (%)", ["neighbourhood", "original"],
        lambda a, b: a < b, "every", "rate",
    )
    per_task(
        "rbf_fails_less", "The RBF planner fails less than the original in most tasks", "§4.3",
        "tasks with a lower failure rate (%)", ["rbf", "original"], lambda a, b: a < b,
        "most", "rate",
    )
    per_task(
        "rbf_fails_more_than_neighbourhood",
        "The RBF planner tends to fail more than the neighbourhood planner", "§4.3",
        "tasks with a higher failure rate (%)", ["rbf", "neighbourhood"], lambda a, b: a > b,
        "most", "rate",
    )
    for key, planner, reason, what, claim in (
        ("neighbourhood_failures_timeouts", "neighbourhood", "timeout", "time-outs",
         "The neighbourhood planner's failures are all time-outs"),
        ("original_failures_no_plan", "original", "no-plan", "no-plan stops",
         "The original planner's failures are all stops for want of a plan"),
    ):
        statistic = f"tasks whose failures are all {what}; failures that are {what}"
        if planner not in names:
            rows.append(ClaimRow(key, claim, "§4.3", statistic, f"not run: {planner}", "", 0, 0,
                                 None, None, NOT_TESTABLE))
            continue
        n_fail = n_match = k = n = 0
        for t in range(1, n_tasks + 1):
            fails = [r for r in cells[(t, planner)] if not r["complete"]]
            if not cells[(t, planner)]:
                continue
            n += 1
            n_fail += len(fails)
            hits = sum(1 for r in fails if r["reason"] == reason)
            n_match += hits
            k += hits == len(fails)
        rows.append(ClaimRow(key, claim, "§4.3", statistic,
                             f"{k} of {n} tasks; {n_match} of {n_fail} failures", "all (text)",
                             k, n, None, None, verdict(k, n)))
    per_task(
        "original_fewest_actions", "The original planner takes the fewest actions, in every task",
        "§4.3, Table 2", "tasks where its mean is at most every other planner's (actions)",
        ["original", *others], lambda o, *xs: all(o <= x for x in xs), "every", "mean",
    )
    rest = [p for p in known if p in names and p != "neighbourhood"]
    per_task(
        "neighbourhood_most_actions",
        "The neighbourhood planner takes the most actions, in every task", "§4.3, Table 2",
        "tasks where its mean is at least every other planner's (actions)",
        ["neighbourhood", *rest], lambda h, *xs: all(h >= x for x in xs), "every", "mean",
    )
    per_task(
        "rbf_actions_between",
        "The RBF planner's actions lie between the other two planners'", "§4.3, Table 2",
        "tasks with original <= RBF <= neighbourhood (mean actions)",
        ["original", "rbf", "neighbourhood"], lambda o, r, h: o <= r <= h, "every", "mean",
    )
    welch = welch_tests(items, names, n_tasks, alpha) if len(names) > 1 else WelchTable(
        [], names, n_tasks)
    tested = [r for r in welch if r.significant is not None]
    n_sig = sum(1 for r in tested if r.significant)
    rows.append(ClaimRow(
        "no_significant_difference",
        "No significant difference in actions between the planners", "§4.3",
        f"Welch t-test comparisons (task x pair) without a difference at p < {alpha:g}",
        f"{len(tested) - n_sig} of {len(tested)} comparisons", "all (text)",
        len(tested) - n_sig, len(tested), None, None,
        verdict(len(tested) - n_sig, len(tested), unit="comparisons"),
    ))
    fail = failure_table(items, names, n_tasks)
    cells_with_paper = [r for r in fail if r.paper_pct is not None and r.n > 0]
    inside = [
        r for r in cells_with_paper
        if r.paper_pct is not None and r.ci_low_pct <= r.paper_pct <= r.ci_high_pct
    ]
    rows.append(ClaimRow(
        "table1_in_intervals", "Our failure rates agree with the paper's Table 1", "Table 1",
        "paper values inside our 95 % Wilson intervals",
        f"{len(inside)} of {len(cells_with_paper)} values", "the reference",
        len(inside), len(cells_with_paper), None, None,
        verdict(len(inside), len(cells_with_paper), unit="values"),
    ))
    return ClaimTable(rows, names, n_tasks)


# -- why runs fail --------------------------------------------------------------------------------


def _inverse(action: int) -> int:
    """The action that undoes ``action``: forward <-> backward (0, 1), left <-> right (2, 3)."""
    return action ^ 1


def reversal_counts(actions: Sequence[int]) -> tuple[int, int]:
    """``(reversals, pairs)``: consecutive action pairs where the second undoes the first.

    Examples
    --------
    >>> reversal_counts([0, 1, 0, 2, 3, 3])  # fwd-back, back-fwd, left-right
    (3, 5)
    """
    a = np.asarray(actions, dtype=np.int64).reshape(-1)
    if a.size < 2:
        return 0, 0
    return int(np.count_nonzero(a[1:] == (a[:-1] ^ 1))), int(a.size - 1)


@dataclass(frozen=True)
class DiagnosticsRow:
    """Why the runs of one task (``task == 0``: all tasks) and planner went as they did.

    Shares are fractions (NaN where nothing was counted). ``unmapped_share``: of the
    perceptions of the runs, those whose unit no exploration perception maps to (NaN for runs
    stored without their units). ``link_reliability``: executed actions after which the robot's
    unit was the one the plan's link led to; ``guess_reliability`` the same for guessed links.
    ``no_plan_unmapped``: no-plan stops whose last unit no exploration perception maps to.
    ``runs_past_gap``: runs that went on after a replan without a known path (they timed out,
    or reached the goal after such a replan); ``runs_past_gap_guessing``: those of them that
    executed a guessed link.
    ``reversal_rate``: consecutive action pairs where the second undoes the first (a random walk
    over the four actions reverses a quarter of the time). ``aliasing_share``: complete runs
    that ended farther than the threshold from the goal pose. ``seconds_per_action``: simulated
    robot-seconds per executed action; ``budget_actions`` the time limit in such actions.
    """

    task: int
    planner: str
    runs: int
    goal: int
    no_plan: int
    timeout: int
    other_end: int
    no_plan_unmapped: int
    runs_missing_path: int
    runs_guessing: int
    runs_past_gap: int
    runs_past_gap_guessing: int
    guessed_actions: int
    actions: int
    unmapped_share: float
    link_reliability: float
    guess_reliability: float
    reversal_rate: float
    aliasing_share: float
    seconds_per_action: float
    budget_actions: float


class DiagnosticsTable(_Table[DiagnosticsRow]):
    """Per task and planner (and over all tasks, ``task == 0``) the diagnostics of the runs."""

    def overall(self, planner: str) -> DiagnosticsRow:
        """The all-tasks row of ``planner``."""
        for r in self.rows:
            if r.task == 0 and r.planner == planner:
                return r
        raise KeyError(planner)


def _ratio(a: float, b: float) -> float:
    return a / b if b else math.nan


def _diagnose(
    task: int,
    planner: str,
    cell: Sequence[Result],
    mapped: np.ndarray,
    far_from_goal_m: float,
    time_limit_s: float,
) -> DiagnosticsRow:
    reasons = [str(r["reason"]) for r in cell]
    n_units = n_unmapped = 0
    with_units = False
    predictions = matches = guessed = guess_matches = no_plan_unmapped = 0
    reversals = pairs = 0
    for r in cell:
        units = r.get("units")
        if units is not None:
            with_units = True
            u = np.asarray(units, dtype=np.int64).reshape(-1)
            n_units += u.size
            n_unmapped += int(np.count_nonzero(~np.isin(u, mapped)))
            if r["reason"] == "no-plan" and u.size and not np.isin(u[-1], mapped):
                no_plan_unmapped += 1
        predictions += int(r.get("link_predictions", 0))
        matches += int(r.get("link_matches", 0))
        guessed += int(r.get("guesses", 0))
        guess_matches += int(r.get("guess_link_matches", 0))
        k, n = reversal_counts(r.get("actions_taken", []))
        reversals += k
        pairs += n
    past_gap = [
        r for r in cell
        if r["reason"] == "timeout" or (r["complete"] and int(r.get("missing_paths", 0)) > 0)
    ]
    complete = [r for r in cell if r["complete"]]
    far = sum(1 for r in complete if float(r["final_distance_m"]) > far_from_goal_m)
    sim = sum(float(r["sim_time_s"]) for r in cell if math.isfinite(float(r["sim_time_s"])))
    actions = sum(int(r["actions"]) for r in cell)
    per_action = _ratio(sim, actions)
    has_links = any("link_predictions" in r for r in cell)
    return DiagnosticsRow(
        task=task,
        planner=planner,
        runs=len(cell),
        goal=reasons.count("goal"),
        no_plan=reasons.count("no-plan"),
        timeout=reasons.count("timeout"),
        other_end=len(cell) - sum(reasons.count(x) for x in ("goal", "no-plan", "timeout")),
        no_plan_unmapped=no_plan_unmapped,
        runs_missing_path=sum(1 for r in cell if int(r.get("missing_paths", 0)) > 0),
        runs_guessing=sum(1 for r in cell if int(r.get("guesses", 0)) > 0),
        runs_past_gap=len(past_gap),
        runs_past_gap_guessing=sum(1 for r in past_gap if int(r.get("guesses", 0)) > 0),
        guessed_actions=guessed,
        actions=actions,
        unmapped_share=_ratio(n_unmapped, n_units) if with_units else math.nan,
        link_reliability=_ratio(matches, predictions) if has_links else math.nan,
        guess_reliability=_ratio(guess_matches, guessed) if has_links else math.nan,
        reversal_rate=_ratio(reversals, pairs),
        aliasing_share=_ratio(far, len(complete)),
        seconds_per_action=per_action,
        budget_actions=_ratio(time_limit_s, per_action) if math.isfinite(per_action) else math.nan,
    )


def diagnostics_table(
    results: Iterable[Result],
    planners: Sequence[str],
    n_tasks: int,
    mapped_units: Iterable[int],
    far_from_goal_m: float,
    time_limit_s: float,
) -> DiagnosticsTable:
    """"Why runs fail": end reasons and the measured mechanisms, per task and planner.

    Parameters
    ----------
    results
        Run results (``units``, ``link_predictions``, ``link_matches``, ``guesses``,
        ``guess_link_matches`` and ``missing_paths`` are optional: stores made before runs
        recorded them give NaN shares).
    planners, n_tasks
        The grid.
    mapped_units
        The units some exploration perception maps to (every source, target and self-link
        unit of the action-links).
    far_from_goal_m
        The aliasing threshold (metres).
    time_limit_s
        The run's time limit (simulated seconds).

    Returns
    -------
    DiagnosticsTable
        Rows per task and planner, then one row per planner over all tasks (``task == 0``).

    Examples
    --------
    >>> rs = [{"task": 1, "planner": "rbf", "complete": True, "reason": "goal", "actions": 3,
    ...        "sim_time_s": 6.0, "final_distance_m": 0.8, "actions_taken": [0, 1, 0],
    ...        "units": [5, 7, 5, 9], "link_predictions": 3, "link_matches": 1, "guesses": 1,
    ...        "guess_link_matches": 1, "missing_paths": 1}]
    >>> row = diagnostics_table(rs, ("rbf",), 1, [5, 9], 0.5, 300.0).overall("rbf")
    >>> row.unmapped_share, round(row.link_reliability, 3), row.reversal_rate, row.budget_actions
    (0.25, 0.333, 1.0, 150.0)
    """
    names = _check_grid(planners, n_tasks)
    mapped = np.unique(np.asarray(list(mapped_units), dtype=np.int64))
    cells = _group(results, names, n_tasks)
    rows = [
        _diagnose(t, p, cells[(t, p)], mapped, far_from_goal_m, time_limit_s)
        for t in range(1, n_tasks + 1)
        for p in names
    ]
    for p in names:
        everything = [r for t in range(1, n_tasks + 1) for r in cells[(t, p)]]
        rows.append(_diagnose(0, p, everything, mapped, far_from_goal_m, time_limit_s))
    return DiagnosticsTable(rows, names, n_tasks)
