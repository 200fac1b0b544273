"""The statistics of the paper's hypothesis (RBF against neighbourhood per condition).

:func:`compare` gives one condition's numbers (pooled over tasks and seeds); :func:`verdicts`
judges each half of the hypothesis in the proposed condition with the claim engine
(:mod:`subsymbolic.experiment.judge`), the same rule as every claim of the report. The study
that gathers the runs is :mod:`subsymbolic.studies.hypothesis`; the page is
:mod:`subsymbolic.report.hypothesis_report`.
"""

from __future__ import annotations

import math
import warnings
from collections.abc import Iterable, Mapping, Sequence
from dataclasses import asdict, dataclass
from typing import Any, Final

import numpy as np
from scipy import stats as sps

from subsymbolic.experiment.judge import (
    NOT_SHOWN,
    Judgement,
    actions_ordering,
    judge,
    rate_ordering,
    stratify,
)
from subsymbolic.experiment.stats import Result

__all__ = [
    "ALPHA",
    "HALVES",
    "NEIGHBOURHOOD",
    "PLAIN",
    "PROPOSED",
    "RBF",
    "Comparison",
    "Verdict",
    "compare",
    "complete_actions",
    "p_text",
    "seeded_runs",
    "verdicts",
]

#: The condition the paper's hypothesis is about: (arena, perception).
PROPOSED: Final = ("rich", "sonar+ir+camera")
#: The condition of the paper's own experiment.
PLAIN: Final = ("lab", "sonar")
#: Significance level of the verdicts (the paper's t-tests used 0.05).
ALPHA: Final = 0.05
#: The two planners the hypothesis compares.
RBF: Final = "rbf"
NEIGHBOURHOOD: Final = "neighbourhood"


@dataclass(frozen=True)
class Comparison:
    """RBF against neighbourhood in one condition, pooled over its tasks and seeds.

    Rates in percent; ``actions_*`` over complete runs; ``aliasing_*_pct``: complete runs that
    ended farther than ``experiment.far_from_goal_m`` from the goal, in percent of complete runs.
    """

    condition: str
    arena: str
    perception: str
    seeds: int
    readings: int
    perception_change: float
    rbf_failures: int
    rbf_n: int
    nb_failures: int
    nb_n: int
    rbf_rate_pct: float
    nb_rate_pct: float
    fisher_odds_ratio: float
    fisher_p: float
    rbf_complete: int
    nb_complete: int
    rbf_actions_mean: float
    rbf_actions_sd: float
    nb_actions_mean: float
    nb_actions_sd: float
    actions_ratio: float
    welch_t: float
    welch_p: float
    aliasing_rbf_pct: float
    aliasing_nb_pct: float
    aliasing_all_pct: float

    def to_record(self) -> dict[str, Any]:
        """A flat dict (``hypothesis.csv``)."""
        return asdict(self)


def complete_actions(runs: Sequence[dict[str, Any]]) -> np.ndarray:
    return np.array([float(r["actions"]) for r in runs if r["complete"]], dtype=float)


def _far_pct(runs: Sequence[dict[str, Any]], far_m: float) -> float:
    complete = [r for r in runs if r["complete"]]
    if not complete:
        return math.nan
    far = sum(1 for r in complete if float(r["final_distance_m"]) > far_m)
    return 100.0 * far / len(complete)


def compare(
    condition: str,
    arena: str,
    perception: str,
    runs: Sequence[dict[str, Any]],
    *,
    seeds: int,
    readings: int,
    far_from_goal_m: float,
    perception_change: float,
) -> Comparison:
    """RBF against neighbourhood over ``runs`` (every run of one condition, all seeds).

    Failures: two-sided Fisher exact test; actions of complete runs: Welch t-test; aliasing:
    complete runs that ended farther than ``far_from_goal_m`` from the goal, in percent.
    """
    rbf = [r for r in runs if r["planner"] == RBF]
    nb = [r for r in runs if r["planner"] == NEIGHBOURHOOD]
    fr = sum(1 for r in rbf if not r["complete"])
    fn = sum(1 for r in nb if not r["complete"])
    odds = p_f = math.nan
    if rbf and nb:
        res = sps.fisher_exact([[fr, len(rbf) - fr], [fn, len(nb) - fn]])
        odds, p_f = float(res[0]), float(res[1])
    xa, xb = complete_actions(rbf), complete_actions(nb)
    t = p_w = math.nan
    if xa.size >= 2 and xb.size >= 2 and (xa.var() > 0 or xb.var() > 0):
        with warnings.catch_warnings():
            warnings.simplefilter("ignore", RuntimeWarning)
            res_w = sps.ttest_ind(xa, xb, equal_var=False)
        t, p_w = float(res_w.statistic), float(res_w.pvalue)
    ma = float(xa.mean()) if xa.size else math.nan
    mb = float(xb.mean()) if xb.size else math.nan
    far_m = far_from_goal_m
    return Comparison(
        condition=condition,
        arena=arena,
        perception=perception,
        seeds=seeds,
        readings=readings,
        perception_change=perception_change,
        rbf_failures=fr,
        rbf_n=len(rbf),
        nb_failures=fn,
        nb_n=len(nb),
        rbf_rate_pct=100.0 * fr / len(rbf) if rbf else math.nan,
        nb_rate_pct=100.0 * fn / len(nb) if nb else math.nan,
        fisher_odds_ratio=odds,
        fisher_p=p_f,
        rbf_complete=int(xa.size),
        nb_complete=int(xb.size),
        rbf_actions_mean=ma,
        rbf_actions_sd=float(xa.std(ddof=1)) if xa.size >= 2 else math.nan,
        nb_actions_mean=mb,
        nb_actions_sd=float(xb.std(ddof=1)) if xb.size >= 2 else math.nan,
        actions_ratio=ma / mb if xa.size and xb.size and mb > 0 else math.nan,
        welch_t=t,
        welch_p=p_w,
        aliasing_rbf_pct=_far_pct(rbf, far_m),
        aliasing_nb_pct=_far_pct(nb, far_m),
        aliasing_all_pct=_far_pct(runs, far_m),
    )


@dataclass(frozen=True)
class Verdict:
    """One half of the hypothesis, judged in the proposed condition by the claim engine
    (:func:`~subsymbolic.experiment.judge.judge`, rule
    :data:`~subsymbolic.experiment.judge.CLAIM_RULE`).

    ``verdict`` is the engine's (``holds``, ``does not hold``, ``not shown``), ``why`` its
    reason with the pooled test and n; ``evidence`` the condition's numbers;
    ``plain_evidence`` the plain condition's verdict and numbers (empty without it).
    """

    claim: str
    verdict: str
    why: str
    evidence: str
    plain_evidence: str


def _pct(v: float) -> str:
    return "n/a" if not math.isfinite(v) else f"{v:.1f} %"


def p_text(v: float) -> str:
    """A p-value for a reader: ``"< 0.001"``, ``"0.012"`` or ``"n/a"``."""
    if not math.isfinite(v):
        return "n/a"
    return "< 0.001" if v < 0.001 else f"{v:.3f}"


def _p_is(v: float) -> str:
    """``p = 0.012``, ``p < 0.001`` or ``p n/a``."""
    text = p_text(v)
    return f"p {text}" if text[0] in "<n" else f"p = {text}"


def _failure_evidence(c: Comparison) -> str:
    return (
        f"{c.condition}: RBF {_pct(c.rbf_rate_pct)} ({c.rbf_failures}/{c.rbf_n}) vs "
        f"neighbourhood {_pct(c.nb_rate_pct)} ({c.nb_failures}/{c.nb_n}), Fisher "
        f"{_p_is(c.fisher_p)}"
    )


def _actions_evidence(c: Comparison) -> str:
    def num(v: float) -> str:
        return "n/a" if not math.isfinite(v) else f"{v:.1f}"

    ratio = "n/a" if not math.isfinite(c.actions_ratio) else f"{c.actions_ratio:.2f}"
    return (
        f"{c.condition}: RBF {num(c.rbf_actions_mean)} actions (n = {c.rbf_complete}) vs "
        f"neighbourhood {num(c.nb_actions_mean)} (n = {c.nb_complete}), ratio {ratio}, Welch "
        f"{_p_is(c.welch_p)}"
    )


#: The halves of the hypothesis, in the paper's order.
HALVES: Final = ("less failures", "much shorter paths")


def seeded_runs(cells: Iterable[tuple[str, int, Sequence[Result]]]) -> dict[str, list[Result]]:
    """Every run of each condition, tagged with its cell's ``seed`` (the claim engine's strata
    are (seed, task)): ``cells`` are ``(condition, seed, runs)``.

    Examples
    --------
    >>> seeded_runs([("a", 1, [{"task": 1}]), ("a", 2, [{"task": 1}])])["a"]
    [{'task': 1, 'seed': 1}, {'task': 1, 'seed': 2}]
    """
    out: dict[str, list[Result]] = {}
    for condition, seed, runs in cells:
        out.setdefault(condition, []).extend({**r, "seed": seed} for r in runs)
    return out


def _judged(runs: Sequence[Result], n_tasks: int) -> tuple[Judgement, Judgement]:
    """Both halves on one condition's runs: RBF fails less than neighbourhood (Fisher per
    stratum, CMH pooled); RBF takes fewer actions (Mann-Whitney, failures ranked last)."""
    strata = stratify(runs, (RBF, NEIGHBOURHOOD), n_tasks)
    fewer_failures = rate_ordering(strata, RBF, NEIGHBOURHOOD, more=False)
    shorter = actions_ordering(strata, RBF, NEIGHBOURHOOD)
    return (judge(fewer_failures, "overall", alpha=ALPHA), judge(shorter, "overall", alpha=ALPHA))


def verdicts(
    comparisons: Sequence[Comparison], runs: Mapping[str, Sequence[Result]], n_tasks: int
) -> list[Verdict]:
    """The verdict of each half of the hypothesis in the proposed condition (``rich``,
    ``sonar+ir+camera``); the plain condition (``lab``, ``sonar``) is judged and quoted beside
    it.

    The claim engine judges both, by its one rule
    (:data:`~subsymbolic.experiment.judge.CLAIM_RULE`) for a claim without a quantifier:
    "less failures" by :func:`~subsymbolic.experiment.judge.rate_ordering` (Fisher per (seed,
    task), Cochran-Mantel-Haenszel pooled), "much shorter paths" by
    :func:`~subsymbolic.experiment.judge.actions_ordering` (Mann-Whitney with the failures
    ranked last, so a planner cannot look shorter by failing its long runs), the Welch p of the
    complete runs beside it as evidence. "Much" is not quantified by the paper: the ratio of
    mean actions is given, not judged.

    Parameters
    ----------
    comparisons
        One per condition (:func:`compare`).
    runs
        Every run of each condition, by condition name, each tagged with its ``seed``
        (:func:`seeded_runs`).
    n_tasks
        Tasks ``1..n_tasks`` of every cell.
    """
    by = {(c.arena, c.perception): c for c in comparisons}
    prop = by.get(PROPOSED)
    plain = by.get(PLAIN)
    if prop is None:
        missing = "the proposed condition is missing"
        return [Verdict(h, NOT_SHOWN, missing, missing, "") for h in HALVES]
    mine = _judged(runs.get(prop.condition, ()), n_tasks)
    theirs = _judged(runs.get(plain.condition, ()), n_tasks) if plain is not None else None
    evidence = (_failure_evidence, _actions_evidence)
    out = []
    for i, half in enumerate(HALVES):
        beside = ""
        if plain is not None and theirs is not None:
            beside = f"{theirs[i].verdict}: {evidence[i](plain)}; {theirs[i].why}"
        out.append(Verdict(half, mine[i].verdict, mine[i].why, evidence[i](prop), beside))
    return out
