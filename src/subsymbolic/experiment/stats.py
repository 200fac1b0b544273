"""The paper's statistics of an experiment, side by side with the paper's own values.

* :func:`failure_table` — Table 1: failure rate (%) per task and planner, with the number of runs,
  failures and a 95 % Wilson score interval.
* :func:`actions_table` — Table 2: mean and sample SD (``ddof=1``) of the number of actions over the
  *successful* runs per task and planner.
* :func:`welch_tests` — Welch t-tests on the actions of successful runs between each pair of
  planners per task (the paper: "no statistically significant difference ... (t-test, p=0.05)").
* :func:`fisher_tests` — Fisher exact tests on the failure counts between each pair of planners.
  One pair's tests are :func:`welch_test` and :func:`fisher_test` (the hypothesis's too).
* :func:`aliasing_summary` — complete runs that ended physically far from the goal pose: the map
  unit matched, the place did not (perceptual aliasing).

Every function takes run results as dicts (as stored by
:class:`~subsymbolic.experiment.store.ResultsStore`) and returns a small table object: a sequence
of frozen dataclass rows with ``to_records()`` (list of dicts); :mod:`subsymbolic.report.tables`
turns each into a table for the reports (this module formats no text). Tasks are numbered from 1.
Results whose task or planner lies outside the table's grid are left out.

Tables 1 and 2 and the tests take a ``reading`` of success
(:mod:`subsymbolic.experiment.success`): by default the paper's, the goal unit reached
(``complete``); :func:`~subsymbolic.experiment.success.arrival_reading` counts a run as
successful when it ended at the goal pose. P-values here are not corrected for multiple
comparisons, as in the paper; the verdicts on the paper's claims are
:mod:`subsymbolic.experiment.claims`'s.
"""

from __future__ import annotations

import itertools
import math
import warnings
from collections.abc import Iterable, Iterator, Mapping, Sequence
from dataclasses import asdict, dataclass
from typing import Any, Generic, TypeVar

import numpy as np

from subsymbolic.experiment.significance import fisher_exact
from subsymbolic.experiment.success import GOAL_UNIT, Reading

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


class RowTable(Sequence[Row], Generic[Row]):
    """A sequence of frozen dataclass rows over a grid of planners and tasks."""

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


class ReadingTable(RowTable[Row]):
    """A :class:`RowTable` computed under one ``reading`` of success
    (:mod:`subsymbolic.experiment.success`)."""

    def __init__(
        self, rows: Iterable[Row], planners: Sequence[str], n_tasks: int, reading: Reading
    ) -> None:
        super().__init__(rows, planners, n_tasks)
        self.reading = reading


def check_grid(planners: Sequence[str], n_tasks: int) -> tuple[str, ...]:
    """The planners as a tuple, after checking they are distinct and ``n_tasks >= 1``.

    Raises
    ------
    ValueError
        On an empty or repeating planner list, or fewer than one task.
    """
    names = tuple(planners)
    if not names or len(set(names)) != len(names):
        raise ValueError(f"planners must be non-empty and distinct, got {names}")
    if n_tasks < 1:
        raise ValueError(f"n_tasks must be at least 1, got {n_tasks}")
    return names


def group_cells(
    results: Iterable[Result], planners: Sequence[str], n_tasks: int
) -> dict[tuple[int, str], list[Result]]:
    """The results by ``(task, planner)``, every cell of the grid present (results outside it
    are left out).

    Examples
    --------
    >>> cells = group_cells([{"task": 1, "planner": "rbf"}, {"task": 3, "planner": "rbf"}],
    ...                     ("rbf",), 2)
    >>> [len(cells[(t, "rbf")]) for t in (1, 2)]
    [1, 0]
    """
    cells: dict[tuple[int, str], list[Result]] = {
        (t, p): [] for t in range(1, n_tasks + 1) for p in planners
    }
    for r in results:
        cell = cells.get((int(r["task"]), str(r["planner"])))
        if cell is not None:
            cell.append(r)
    return cells


def success_actions(cell: Iterable[Result], reading: Reading = GOAL_UNIT) -> np.ndarray:
    """The ``actions`` of the runs of ``cell`` that succeeded under ``reading``.

    Examples
    --------
    >>> success_actions([{"complete": True, "actions": 4}, {"complete": False, "actions": 9}])
    array([4.])
    """
    return np.array([float(r["actions"]) for r in cell if reading.success(r)], dtype=float)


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


class FailureTable(ReadingTable[FailureRow]):
    """Table 1: failure rate per task and planner, ours beside the paper's, under ``reading``."""


def failure_table(
    results: Iterable[Result],
    planners: Sequence[str],
    n_tasks: int,
    reading: Reading = GOAL_UNIT,
) -> FailureTable:
    """Table 1: failure rate (unsuccessful runs / runs, %) per task and planner.

    Parameters
    ----------
    results
        Run results with at least ``task``, ``planner`` and ``complete``.
    planners
        The planners, in column order.
    n_tasks
        Tasks ``1..n_tasks`` are tabulated.
    reading
        What counts as success (default: the paper's, the goal unit reached; the
        experimenter's reading needs ``final_distance_m`` and ``final_heading_error_deg``).

    Examples
    --------
    >>> rs = [{"task": 1, "planner": "rbf", "complete": c} for c in (True, True, False, True)]
    >>> row = failure_table(rs, ("rbf",), 1)[0]
    >>> row.n, row.failures, row.rate_pct, row.paper_pct
    (4, 1, 25.0, 14)
    """
    names = check_grid(planners, n_tasks)
    cells = group_cells(results, names, n_tasks)
    rows = []
    for t in range(1, n_tasks + 1):
        for p in names:
            cell = cells[(t, p)]
            n = len(cell)
            k = sum(1 for r in cell if not reading.success(r))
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
    return FailureTable(rows, names, n_tasks, reading)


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


class ActionsTable(ReadingTable[ActionsRow]):
    """Table 2: mean and SD of actions over successful runs, ours beside the paper's, under
    ``reading``."""


def actions_table(
    results: Iterable[Result],
    planners: Sequence[str],
    n_tasks: int,
    reading: Reading = GOAL_UNIT,
) -> ActionsTable:
    """Table 2: mean and sample SD (``ddof=1``) of ``actions`` over the runs that succeeded
    under ``reading`` (by default the paper's: complete runs).

    Examples
    --------
    >>> rs = [{"task": 1, "planner": "rbf", "complete": True, "actions": a} for a in (4, 6)]
    >>> rs.append({"task": 1, "planner": "rbf", "complete": False, "actions": 99})
    >>> row = actions_table(rs, ("rbf",), 1)[0]
    >>> row.n_complete, row.mean, round(row.sd, 4)
    (2, 5.0, 1.4142)
    """
    names = check_grid(planners, n_tasks)
    cells = group_cells(results, names, n_tasks)
    rows = []
    for t in range(1, n_tasks + 1):
        for p in names:
            x = success_actions(cells[(t, p)], reading)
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
    return ActionsTable(rows, names, n_tasks, reading)


# -- tests between planners -----------------------------------------------------------------------


def _task_pairs(
    results: Iterable[Result], names: tuple[str, ...], n_tasks: int
) -> Iterator[tuple[int, str, str, list[Result], list[Result]]]:
    """``(task, a, b, runs of a, runs of b)`` for each task and each pair of planners, pairs in
    the order of ``names`` (``(p0, p1), (p0, p2), (p1, p2), ...``)."""
    cells = group_cells(results, names, n_tasks)
    for t in range(1, n_tasks + 1):
        for a, b in itertools.combinations(names, 2):
            yield t, a, b, cells[(t, a)], cells[(t, b)]


def _significant(p: float, alpha: float) -> bool | None:
    """Whether ``p < alpha``; None ("n/a") where the test could not be made (``p`` NaN)."""
    return None if math.isnan(p) else bool(p < alpha)


def welch_test(xa: np.ndarray, xb: np.ndarray) -> tuple[float, float]:
    """Welch's t of ``xa`` against ``xb`` and its two-sided p-value, as the paper tested:
    ``scipy.stats.ttest_ind(xa, xb, equal_var=False)``; ``(nan, nan)`` when either sample has
    fewer than 2 values or both are constant.

    Examples
    --------
    >>> t, p = welch_test(np.array([5.0, 6, 7]), np.array([9.0, 12, 15]))
    >>> round(t, 3), round(p, 4)
    (-3.286, 0.062)
    """
    from scipy import stats as sps

    if xa.size < 2 or xb.size < 2 or not (xa.var() > 0 or xb.var() > 0):
        return math.nan, math.nan
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", RuntimeWarning)
        res = sps.ttest_ind(xa, xb, equal_var=False)
    return float(res.statistic), float(res.pvalue)


def fisher_test(
    a: Sequence[Result], b: Sequence[Result], reading: Reading = GOAL_UNIT
) -> tuple[int, int, float, float]:
    """The failures (runs that did not succeed under ``reading``) of ``a`` and of ``b`` and the
    two-sided Fisher exact test of ``[[failures_a, successes_a], [failures_b, successes_b]]``:
    ``(failures_a, failures_b, odds_ratio, p_value)``, odds ratio and p NaN when either has no
    runs.

    Examples
    --------
    >>> fa, fb, odds, p = fisher_test([{"complete": False}] * 8 + [{"complete": True}] * 2,
    ...                               [{"complete": False}] + [{"complete": True}] * 9)
    >>> fa, fb, round(p, 4)
    (8, 1, 0.0055)
    """
    fa = sum(1 for r in a if not reading.success(r))
    fb = sum(1 for r in b if not reading.success(r))
    if not a or not b:
        return fa, fb, math.nan, math.nan
    odds, p = fisher_exact([[fa, len(a) - fa], [fb, len(b) - fb]])
    return fa, fb, odds, p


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


class WelchTable(RowTable[WelchRow]):
    """Welch t-tests between pairs of planners per task."""


def welch_tests(
    results: Iterable[Result],
    planners: Sequence[str],
    n_tasks: int,
    alpha: float = PAPER_ALPHA,
    reading: Reading = GOAL_UNIT,
) -> WelchTable:
    """Welch t-tests (unequal variances) on actions of successful runs (by default complete),
    each planner pair, each task.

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
    names = check_grid(planners, n_tasks)
    rows = []
    for t, a, b, ca, cb in _task_pairs(results, names, n_tasks):
        xa, xb = success_actions(ca, reading), success_actions(cb, reading)
        stat, p = welch_test(xa, xb)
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
                significant=_significant(p, alpha),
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


class FisherTable(RowTable[FisherRow]):
    """Fisher exact tests of failure counts between pairs of planners per task."""


def fisher_tests(
    results: Iterable[Result],
    planners: Sequence[str],
    n_tasks: int,
    alpha: float = PAPER_ALPHA,
    reading: Reading = GOAL_UNIT,
) -> FisherTable:
    """Two-sided Fisher exact tests on failure counts (runs that did not succeed under
    ``reading``), each planner pair, each task.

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
    names = check_grid(planners, n_tasks)
    rows = []
    for t, a, b, ca, cb in _task_pairs(results, names, n_tasks):
        fa, fb, odds, p = fisher_test(ca, cb, reading)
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
                significant=_significant(p, alpha),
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


class AliasingTable(RowTable[AliasingRow]):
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
    names = check_grid(planners, n_tasks)
    cells = group_cells(items, names, n_tasks)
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
