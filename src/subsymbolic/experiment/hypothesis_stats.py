"""The statistics of the paper's hypothesis (RBF against neighbourhood per condition).

:func:`compare` judges one condition's runs (pooled over tasks and seeds); :func:`verdicts`
judges each half of the hypothesis in the proposed condition. The study that gathers the runs is
:mod:`subsymbolic.studies.hypothesis`; the page is :mod:`subsymbolic.report.hypothesis_report`.
"""

from __future__ import annotations

import math
import warnings
from collections.abc import Sequence
from dataclasses import asdict, dataclass
from typing import Any, Final

import numpy as np
from scipy import stats as sps

__all__ = [
    "ALPHA",
    "NEIGHBOURHOOD",
    "PLAIN",
    "PROPOSED",
    "RBF",
    "Comparison",
    "Verdict",
    "compare",
    "complete_actions",
    "p_text",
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
    """One half of the hypothesis, judged in the proposed condition."""

    claim: str
    verdict: str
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


def _judge(lower: bool | None, p: float) -> str:
    if lower is None or not math.isfinite(p):
        return "not testable"
    if lower and p < ALPHA:
        return "holds"
    if not lower and p < ALPHA:
        return "does not hold (the opposite is significant)"
    return "not shown (difference not significant)"


def verdicts(comparisons: Sequence[Comparison]) -> list[Verdict]:
    """The verdict of each half of the hypothesis in the proposed condition (``rich``,
    ``sonar+ir+camera``); the plain condition (``lab``, ``sonar``) is quoted beside it.

    Rule: a half *holds* when RBF is lower than neighbourhood (failure rate; mean actions of
    complete runs) and the two-sided test (Fisher; Welch) gives p < 0.05; *does not hold* when it
    is higher with p < 0.05; otherwise *not shown*. "Much" shorter is not quantified by the paper:
    the ratio of mean actions is given, not judged.
    """
    by = {(c.arena, c.perception): c for c in comparisons}
    prop = by.get(PROPOSED)
    plain = by.get(PLAIN)
    out = []
    if prop is None:
        return [
            Verdict("less failures", "not testable", "the proposed condition is missing", ""),
            Verdict("much shorter paths", "not testable", "the proposed condition is missing", ""),
        ]
    lower_f = None if not (prop.rbf_n and prop.nb_n) else prop.rbf_rate_pct < prop.nb_rate_pct
    out.append(
        Verdict(
            "less failures",
            _judge(lower_f, prop.fisher_p),
            _failure_evidence(prop),
            "" if plain is None else _failure_evidence(plain),
        )
    )
    finite = math.isfinite(prop.rbf_actions_mean) and math.isfinite(prop.nb_actions_mean)
    lower_a = prop.rbf_actions_mean < prop.nb_actions_mean if finite else None
    out.append(
        Verdict(
            "much shorter paths",
            _judge(lower_a, prop.welch_p),
            _actions_evidence(prop),
            "" if plain is None else _actions_evidence(plain),
        )
    )
    return out


