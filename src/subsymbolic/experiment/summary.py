"""Summaries over explorations: a study's records pooled over seeds, and the paper's level.

:func:`summarise` pools the per-cell records of a study (one per condition, seed and planner) into
one record per condition and planner with 95 % intervals across seeds; :func:`paper_levels` gives
the paper's Tables 1-2 pooled over its five tasks, the level a study is compared with.
"""

from __future__ import annotations

import math
from collections.abc import Iterable, Mapping
from dataclasses import dataclass
from typing import Any, Final

import numpy as np

from subsymbolic.config import ExperimentConfig
from subsymbolic.experiment.stats import PAPER_ACTIONS, PAPER_FAILURE_RATE, Z_95, wilson_interval

__all__ = ["PAPER_RUNS_PER_TASK", "PaperLevel", "paper_levels", "summarise"]

#: The paper's runs per planner and task (section 4.1), the default of ``experiment.runs``.
PAPER_RUNS_PER_TASK: Final[int] = int(ExperimentConfig.model_fields["runs"].default)


def summarise(records: Iterable[Mapping[str, Any]]) -> list[dict[str, Any]]:
    """Aggregate a study's per-cell records over seeds: one record per condition and planner.

    The records are :meth:`subsymbolic.studies.study.Study.results`'s.

    Each: ``condition``, ``condition_index``, ``planner``, ``seeds`` (with runs), ``n`` and
    ``failures`` (pooled), ``pooled_rate_pct``, ``rate_mean_pct``, ``rate_low_pct``,
    ``rate_high_pct`` (95 % interval of the mean over seeds: Student t with ``seeds - 1`` degrees
    of freedom; with one seed, the Wilson interval of the pooled runs), ``rate_by_seed``,
    ``actions_mean``, ``actions_low``, ``actions_high`` (mean over seeds of each seed's mean
    actions of complete runs, t interval; one seed: normal interval from the runs' SD) and
    ``actions_by_seed``.

    Examples
    --------
    >>> rs = [{"condition": "a", "condition_index": 1, "planner": "rbf", "n": 10,
    ...        "failures": f, "failure_rate_pct": 10.0 * f, "n_complete": 10 - f,
    ...        "mean_actions": 5.0, "sd_actions": 1.0} for f in (2, 4)]
    >>> s = summarise(rs)[0]
    >>> s["rate_mean_pct"], s["pooled_rate_pct"], s["seeds"]
    (30.0, 30.0, 2)
    """
    groups: dict[tuple[int, str], list[Mapping[str, Any]]] = {}
    for r in records:
        groups.setdefault((int(r["condition_index"]), str(r["planner"])), []).append(r)
    out = []
    for (ci, planner), rows in sorted(groups.items(), key=lambda kv: kv[0][0]):
        with_runs = [r for r in rows if int(r["n"]) > 0]
        n = sum(int(r["n"]) for r in with_runs)
        failures = sum(int(r["failures"]) for r in with_runs)
        rates = np.array([float(r["failure_rate_pct"]) for r in with_runs])
        acts = np.array(
            [float(r["mean_actions"]) for r in with_runs if int(r["n_complete"]) > 0]
        )
        k = len(rates)
        if k >= 2:
            half = float(_t_quantile(0.975, k - 1) * rates.std(ddof=1) / math.sqrt(k))
            rate_mean = float(rates.mean())
            low, high = max(0.0, rate_mean - half), min(100.0, rate_mean + half)
        elif k == 1:
            rate_mean = float(rates[0])
            lo, hi = wilson_interval(failures, n)
            low, high = 100.0 * lo, 100.0 * hi
        else:
            rate_mean = low = high = math.nan
        if len(acts) >= 2:
            a_mean = float(acts.mean())
            t = float(_t_quantile(0.975, len(acts) - 1))
            a_half = t * float(acts.std(ddof=1)) / math.sqrt(len(acts))
        elif len(acts) == 1:
            only = next(r for r in with_runs if int(r["n_complete"]) > 0)
            a_mean = float(acts[0])
            sd = float(only.get("sd_actions", math.nan))
            nc = int(only["n_complete"])
            a_half = Z_95 * sd / math.sqrt(nc) if math.isfinite(sd) and nc > 1 else math.nan
        else:
            a_mean = a_half = math.nan
        out.append(
            {
                "condition": rows[0]["condition"],
                "condition_index": ci,
                "planner": planner,
                "seeds": k,
                "n": n,
                "failures": failures,
                "pooled_rate_pct": 100.0 * failures / n if n else math.nan,
                "rate_mean_pct": rate_mean,
                "rate_low_pct": low,
                "rate_high_pct": high,
                "rate_by_seed": [float(v) for v in rates],
                "actions_mean": a_mean,
                "actions_low": max(0.0, a_mean - a_half) if math.isfinite(a_half) else math.nan,
                "actions_high": a_mean + a_half if math.isfinite(a_half) else math.nan,
                "actions_by_seed": [float(v) for v in acts],
            }
        )
    return out


@dataclass(frozen=True)
class PaperLevel:
    """The paper's level for one planner, pooled over its five tasks (22 runs each)."""

    planner: str
    rate_pct: float
    rate_low_pct: float
    rate_high_pct: float
    actions_mean: float
    actions_low: float
    actions_high: float
    runs: int


def paper_levels() -> dict[str, PaperLevel]:
    """The paper's failure rate (Table 1) and mean actions (Table 2), pooled over its tasks.

    Failures per task are ``round(22 * rate)``; the rate's interval is the Wilson 95 % interval of
    the pooled count. The actions' mean is weighted by each task's complete runs, its SD combines
    the within-task SDs and the spread of the task means (law of total variance), and its
    interval is the normal 95 % interval of that mean.

    Examples
    --------
    >>> p = paper_levels()["original"]
    >>> round(p.rate_pct, 1), p.runs
    (45.5, 110)
    """
    runs_per_task = PAPER_RUNS_PER_TASK
    planners = list(next(iter(PAPER_FAILURE_RATE.values())))
    out = {}
    for p in planners:
        fails = [round(runs_per_task * PAPER_FAILURE_RATE[t][p] / 100) for t in PAPER_FAILURE_RATE]
        n = runs_per_task * len(fails)
        lo, hi = wilson_interval(sum(fails), n)
        counts = np.array([runs_per_task - f for f in fails], dtype=float)
        means = np.array([PAPER_ACTIONS[t][p][0] for t in PAPER_ACTIONS])
        sds = np.array([PAPER_ACTIONS[t][p][1] for t in PAPER_ACTIONS])
        total = counts.sum()
        mean = float((counts * means).sum() / total)
        var = float(((counts - 1) * sds**2).sum() + (counts * (means - mean) ** 2).sum()) / (
            total - 1
        )
        half = Z_95 * math.sqrt(var / total)
        out[p] = PaperLevel(
            p, 100.0 * sum(fails) / n, 100.0 * lo, 100.0 * hi, mean, mean - half, mean + half, n
        )
    return out


def _t_quantile(q: float, df: int) -> float:
    """Student's t quantile (SciPy's; imported when a summary needs it, not at every start)."""
    from scipy import stats

    return float(stats.t.ppf(q, df))
