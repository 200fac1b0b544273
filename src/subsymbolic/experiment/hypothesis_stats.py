"""The statistics of the paper's hypothesis (RBF against neighbourhood per condition).

:func:`compare` gives one condition's numbers (pooled over tasks and seeds); :func:`verdicts`
judges each half of the hypothesis in the proposed condition with the claim engine
(:mod:`subsymbolic.experiment.judge`), the same rule as every claim of the report. The study
that gathers the runs is :mod:`subsymbolic.studies.hypothesis`; the page is
:mod:`subsymbolic.report.hypothesis_report`.
"""

from __future__ import annotations

import math
from collections.abc import Callable, Iterable, Mapping, Sequence
from dataclasses import asdict, dataclass
from typing import Any, Final

import numpy as np
from scipy import stats as sps

from subsymbolic.config import ExperimentConfig
from subsymbolic.experiment.judge import (
    DOES_NOT_HOLD,
    HOLDS,
    NOT_SHOWN,
    Judgement,
    Ordering,
    StratumTest,
    actions_ordering,
    judge,
    rate_ordering,
    stratify,
)
from subsymbolic.experiment.stats import Result, fisher_test, success_actions, welch_test
from subsymbolic.experiment.success import arrival_reading, arrived

__all__ = [
    "ALPHA",
    "ARRIVAL_KS",
    "CONTROL",
    "HALVES",
    "NEIGHBOURHOOD",
    "PLAIN",
    "PROPOSED",
    "RBF",
    "Arrivals",
    "Comparison",
    "GuessVerdict",
    "Interaction",
    "Verdict",
    "arrivals_within",
    "compare",
    "complete_actions",
    "guess_verdicts",
    "interaction_test",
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
#: The random-guess control every cell runs beside the paper's planners.
CONTROL: Final = "rbf_random"
#: The action budgets of the arrivals-within-k table (the largest judges the interaction).
ARRIVAL_KS: Final = (10, 20, 40)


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


def complete_actions(runs: Sequence[Mapping[str, Any]]) -> np.ndarray:
    """The actions of the complete runs (:func:`~subsymbolic.experiment.stats.success_actions`
    under the paper's reading)."""
    return success_actions(runs)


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

    Failures: two-sided Fisher exact test (:func:`~subsymbolic.experiment.stats.fisher_test`);
    actions of complete runs: Welch t-test (:func:`~subsymbolic.experiment.stats.welch_test`);
    aliasing: complete runs that ended farther than ``far_from_goal_m`` from the goal, in
    percent.
    """
    rbf = [r for r in runs if r["planner"] == RBF]
    nb = [r for r in runs if r["planner"] == NEIGHBOURHOOD]
    fr, fn, odds, p_f = fisher_test(rbf, nb)
    xa, xb = complete_actions(rbf), complete_actions(nb)
    t, p_w = welch_test(xa, xb)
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
    """One half of the hypothesis, judged in the proposed condition and on the arena x
    perception interaction by the claim engine (:func:`~subsymbolic.experiment.judge.judge`,
    rule :data:`~subsymbolic.experiment.judge.CLAIM_RULE`).

    ``verdict`` is the engine's (``holds``, ``does not hold``, ``not shown``) in the proposed
    condition, ``why`` its reason with the pooled test and n; ``evidence`` the condition's
    numbers; ``plain_evidence`` the plain condition's verdict and numbers (empty without it);
    ``interaction`` and ``interaction_why`` the verdict on the interaction
    (:func:`interaction_test`); ``note`` what else the reader must know (uninformative
    predictors in the proposed condition), empty otherwise.
    """

    claim: str
    verdict: str
    why: str
    evidence: str
    plain_evidence: str
    interaction: str
    interaction_why: str
    note: str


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


def _within(k: int, experiment: ExperimentConfig) -> Callable[[Result], bool]:
    def ok(r: Result) -> bool:
        return arrived(r, experiment) and int(r["actions"]) <= k

    return ok


@dataclass(frozen=True)
class Arrivals:
    """One planner's runs in one condition that arrived within ``k`` actions, for each ``k``.

    ``within[i]`` counts the runs that arrived (:func:`~subsymbolic.experiment.success.arrived`)
    after at most ``ks[i]`` actions; ``complete`` and ``mean_complete`` are the paper's reading
    (mean actions over complete runs) beside it.
    """

    condition: str
    planner: str
    n: int
    ks: tuple[int, ...]
    within: tuple[int, ...]
    complete: int
    mean_complete: float


def arrivals_within(
    condition: str,
    runs: Sequence[Result],
    planners: Sequence[str],
    experiment: ExperimentConfig,
    ks: Sequence[int] = ARRIVAL_KS,
) -> list[Arrivals]:
    """Per planner, the runs that arrived within ``k`` actions for each ``k`` in ``ks``.

    A censoring-aware view of path length: a run that failed or arrived late counts as not
    arrived, so a planner cannot look short by failing its long runs.

    Examples
    --------
    >>> from subsymbolic.config import ExperimentConfig
    >>> at = {"complete": True, "final_distance_m": 0.1, "final_heading_error_deg": 0.0}
    >>> rs = [{**at, "planner": "rbf", "actions": a} for a in (5, 15, 30)]
    >>> arrivals_within("c", rs, ["rbf"], ExperimentConfig())[0].within
    (1, 2, 3)
    """
    out = []
    for planner in planners:
        mine = [r for r in runs if r["planner"] == planner]
        acts = complete_actions(mine)
        out.append(Arrivals(
            condition, planner, len(mine), tuple(int(k) for k in ks),
            tuple(sum(1 for r in mine if _within(int(k), experiment)(r)) for k in ks),
            int(acts.size), float(acts.mean()) if acts.size else math.nan,
        ))
    return out


@dataclass(frozen=True)
class Interaction:
    """The arena x perception interaction of one outcome: how much more RBF's log odds of a bad
    outcome (against neighbourhood's) drop in the proposed condition than in the plain one.

    ``log_or_*``: log odds ratio RBF vs neighbourhood of the bad outcome, 0.5 added to every
    cell; ``difference`` = proposed - plain (negative: RBF gains in the proposed condition);
    ``z`` = difference / ``se`` (Woolf), ``p_value`` two-sided; ``counts`` the four 2 x 2 tables.
    """

    outcome: str
    log_or_proposed: float
    log_or_plain: float
    difference: float
    se: float
    z: float
    p_value: float
    counts: str


def _log_or(bad_a: int, n_a: int, bad_b: int, n_b: int) -> tuple[float, float]:
    """Log odds ratio of a bad outcome, a vs b, and its Woolf variance (0.5 in every cell)."""
    cells = (bad_a + 0.5, n_a - bad_a + 0.5, bad_b + 0.5, n_b - bad_b + 0.5)
    return (math.log(cells[0] * cells[3] / (cells[1] * cells[2])),
            sum(1.0 / c for c in cells))


def interaction_test(
    outcome: str,
    proposed: Sequence[Result],
    plain: Sequence[Result],
    bad: Callable[[Result], bool],
) -> Interaction:
    """Woolf's test of the difference of two log odds ratios (RBF vs neighbourhood of ``bad``)
    between the proposed and the plain condition's runs; 0.5 continuity correction, two-sided.

    Examples
    --------
    >>> def runs(f_rbf, f_nb):
    ...     return [{"planner": p, "complete": i >= f} for p, f in (("rbf", f_rbf),
    ...             ("neighbourhood", f_nb)) for i in range(50)]
    >>> t = interaction_test("failure", runs(5, 40), runs(40, 5), lambda r: not r["complete"])
    >>> t.difference < 0, t.p_value < 0.001
    (True, True)
    """
    def table(runs: Sequence[Result]) -> tuple[int, int, int, int]:
        a = [r for r in runs if r["planner"] == RBF]
        b = [r for r in runs if r["planner"] == NEIGHBOURHOOD]
        return sum(map(bad, a)), len(a), sum(map(bad, b)), len(b)

    tp, tq = table(proposed), table(plain)
    counts = (f"proposed {tp[0]}/{tp[1]} vs {tp[2]}/{tp[3]}, plain {tq[0]}/{tq[1]} vs "
              f"{tq[2]}/{tq[3]} ({outcome}, RBF vs neighbourhood)")
    if not (tp[1] and tp[3] and tq[1] and tq[3]):
        return Interaction(outcome, math.nan, math.nan, math.nan, math.nan, math.nan, math.nan,
                           counts)
    lp, vp = _log_or(*tp)
    lq, vq = _log_or(*tq)
    diff, se = lp - lq, math.sqrt(vp + vq)
    z = diff / se
    return Interaction(outcome, lp, lq, diff, se, z, float(2.0 * sps.norm.sf(abs(z))), counts)


def _judge_interaction(t: Interaction) -> Judgement:
    """The engine's rule on an interaction: the claimed direction is a negative difference."""
    finite = math.isfinite(t.p_value)
    test = StratumTest((None, 0), -_sign(t.difference) if finite else 0, t.p_value)
    order = Ordering(
        f"RBF gains more against neighbourhood ({t.outcome}) in the proposed than in the plain "
        "condition", "Woolf z", (test,) if finite else (), test.direction, t.p_value,
        f"z = {t.z:.2f}; {t.counts}" if finite else t.counts, False,
    )
    return judge(order, "overall", alpha=ALPHA)


def _sign(x: float) -> int:
    return 0 if not math.isfinite(x) or x == 0 else (1 if x > 0 else -1)


@dataclass(frozen=True)
class GuessVerdict:
    """Are the RBF planner's guesses educated in one condition? ``rbf`` against ``rbf_random``
    (the same staged search with the guessed source drawn at random), judged by the engine on
    failures and on arrivals; ``plainly`` says what the comparison shows."""

    condition: str
    failure: Judgement
    arrival: Judgement
    plainly: str


def _plainly(fail: Judgement, arrive: Judgement) -> str:
    verdicts_ = {fail.verdict, arrive.verdict}
    if verdicts_ == {HOLDS} or (HOLDS in verdicts_ and DOES_NOT_HOLD not in verdicts_):
        return "the predicted guesses do better than random ones: they are educated here"
    if DOES_NOT_HOLD in verdicts_ and HOLDS not in verdicts_:
        return "random guesses do better than the predicted ones"
    if verdicts_ == {NOT_SHOWN}:
        return ("no measurable difference from random guesses: what the networks predict is "
                "not shown to matter here")
    return "mixed: one reading favours the predicted guesses, the other the random ones"


def guess_verdicts(
    runs: Mapping[str, Sequence[Result]],
    n_tasks: int,
    experiment: ExperimentConfig,
    control: str = CONTROL,
) -> list[GuessVerdict]:
    """Per condition (in the order of ``runs``), ``rbf`` against ``control``: "fails less" on the
    goal unit reached and on arrival, each by :func:`~subsymbolic.experiment.judge.
    rate_ordering` (Fisher per (seed, task), CMH pooled). Conditions without the control are
    left out."""
    out = []
    reading = arrival_reading(experiment)
    for condition, rows in runs.items():
        if not any(r["planner"] == control for r in rows):
            continue
        strata = stratify(rows, (RBF, control), n_tasks)
        fail = judge(rate_ordering(strata, RBF, control, more=False), "overall", alpha=ALPHA)
        arrive = judge(rate_ordering(strata, RBF, control, more=False, reading=reading),
                       "overall", alpha=ALPHA)
        out.append(GuessVerdict(condition, fail, arrive, _plainly(fail, arrive)))
    return out


def verdicts(
    comparisons: Sequence[Comparison],
    runs: Mapping[str, Sequence[Result]],
    n_tasks: int,
    experiment: ExperimentConfig,
    uninformative: Mapping[str, str] | None = None,
) -> list[Verdict]:
    """The verdict of each half of the hypothesis in the proposed condition (``rich``,
    ``sonar+ir+camera``) and on the arena x perception interaction; the plain condition
    (``lab``, ``sonar``) is judged and quoted beside it.

    The claim engine judges all, by its one rule
    (:data:`~subsymbolic.experiment.judge.CLAIM_RULE`) for a claim without a quantifier:
    "less failures" by :func:`~subsymbolic.experiment.judge.rate_ordering` (Fisher per (seed,
    task), Cochran-Mantel-Haenszel pooled), "much shorter paths" by
    :func:`~subsymbolic.experiment.judge.actions_ordering` (Mann-Whitney with the failures
    ranked last, so a planner cannot look shorter by failing its long runs), the Welch p of the
    complete runs beside it as evidence. "Much" is not quantified by the paper: the ratio of
    mean actions is given, not judged. The interaction (:func:`interaction_test`) is judged on
    failing (not complete) and on not arriving within the largest of :data:`ARRIVAL_KS`
    actions.

    Parameters
    ----------
    comparisons
        One per condition (:func:`compare`).
    runs
        Every run of each condition, by condition name, each tagged with its ``seed``
        (:func:`seeded_runs`).
    n_tasks
        Tasks ``1..n_tasks`` of every cell.
    experiment
        The experiment section (what "arrived" means).
    uninformative
        By condition name, a sentence saying that the RBF planner there planned with
        uninformative predictors (quoted in the verdicts of the proposed condition).
    """
    by = {(c.arena, c.perception): c for c in comparisons}
    prop = by.get(PROPOSED)
    plain = by.get(PLAIN)
    if prop is None:
        missing = "the proposed condition is missing"
        return [Verdict(h, NOT_SHOWN, missing, missing, "", NOT_SHOWN, missing, "")
                for h in HALVES]
    mine = _judged(runs.get(prop.condition, ()), n_tasks)
    theirs = _judged(runs.get(plain.condition, ()), n_tasks) if plain is not None else None
    k = max(ARRIVAL_KS)
    late = _within(k, experiment)
    bad: tuple[tuple[str, Callable[[Result], bool]], ...] = (
        ("failure", lambda r: not r["complete"]),
        (f"not arrived within {k} actions", lambda r: not late(r)),
    )
    evidence = (_failure_evidence, _actions_evidence)
    told = uninformative or {}
    note = " ".join(
        told[c.condition] for c in (prop, plain) if c is not None and c.condition in told
    )
    out = []
    for i, half in enumerate(HALVES):
        beside = ""
        if plain is not None and theirs is not None:
            beside = f"{theirs[i].verdict}: {evidence[i](plain)}; {theirs[i].why}"
            inter = _judge_interaction(interaction_test(
                bad[i][0], runs.get(prop.condition, ()), runs.get(plain.condition, ()),
                bad[i][1]))
        else:
            inter = Judgement(NOT_SHOWN, "the plain condition is missing")
        out.append(Verdict(half, mine[i].verdict, mine[i].why, evidence[i](prop), beside,
                           inter.verdict, inter.why, note))
    return out
