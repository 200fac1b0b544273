"""The claim engine's one rule, applied to one ordering of two planners.

Results are grouped into strata by (exploration, task): an exploration is a result's ``seed``
(results without one are a single exploration), a task its ``task``. One ordering ("A fails more
than B", "A takes fewer actions than B", "A's actions spread less than B's") is tested per
stratum and pooled over strata (:func:`rate_ordering`, :func:`actions_ordering`,
:func:`spread_ordering`); :func:`judge` turns it into a :class:`Judgement` by the rule
:data:`CLAIM_RULE` for the claim's wording (:data:`QUANTIFIERS`).
:mod:`subsymbolic.experiment.claims` builds the paper's claims from these; the studies call the
same functions.
"""

from __future__ import annotations

import math
from collections.abc import Iterable, Iterator, Mapping, Sequence
from dataclasses import dataclass
from typing import Any

import numpy as np

from subsymbolic.experiment.significance import (
    brown_forsythe,
    cmh_test,
    fisher_exact,
    mann_whitney,
    stratified_mann_whitney,
)
from subsymbolic.experiment.stats import PAPER_ALPHA, Result, check_grid, success_actions
from subsymbolic.experiment.success import GOAL_UNIT, Reading

__all__ = [
    "CLAIM_RULE",
    "DOES_NOT_HOLD",
    "HOLDS",
    "NOT_SHOWN",
    "QUANTIFIERS",
    "Judgement",
    "Ordering",
    "Strata",
    "StratumTest",
    "actions_ordering",
    "combine",
    "judge",
    "rate_ordering",
    "spread_ordering",
    "stratify",
]

HOLDS = "holds"
DOES_NOT_HOLD = "does not hold"
NOT_SHOWN = "not shown"

#: How a claim is worded: ``every`` ("in all cases"), ``most`` ("in most cases", "tends to"),
#: ``overall`` (said of the planners without a quantifier).
QUANTIFIERS = ("every", "most", "overall")

#: The rule every verdict of the claim tables follows (printed under every claim table).
CLAIM_RULE: str = (
    "Rule (one for every claim, at the 0.05 level; strata are (exploration, task)). "
    "HOLDS: the claimed direction is seen and a test of it is significant: failure rates by "
    "Fisher's exact test per task and the Cochran-Mantel-Haenszel test over the strata; actions "
    "by Mann-Whitney U with incomplete runs ranked last (per task, and summed over the strata), "
    "Welch's t on complete runs shown beside it as the paper used it; spreads (SD) by the "
    "stratified Mann-Whitney test of each run's distance from its cell's median. A claim worded "
    "'in all cases' also needs the claimed direction (or a tie) in every task, one worded 'in "
    "most cases' in more than half of them. DOES NOT HOLD: the opposite direction is "
    "significant, or a claim worded 'in all cases' is contradicted in at least one task (the "
    "opposite significant there, or, for actions, no complete run of the planner claimed to "
    "take fewer). NOT SHOWN: neither; the reason says which (too few runs, or no significant "
    "difference) with the n. A task where a planner completed nothing counts against an action "
    "claim ('no complete run'); it is never left out. Null claims ('no significant difference') "
    "are judged per comparison with Holm's correction: they do not hold when one comparison is "
    "significant, hold only when none is and every comparison has 80 % power to detect a "
    "difference of one SD, and are not shown otherwise (the smallest n is given). 'Similar' is "
    "equivalence within 20 % of the original planner's mean (two one-sided Welch tests). "
    "Table 1 agrees when at least 80 % of the paper's values (12 of 15) lie inside our 95 % "
    "Wilson intervals and does not hold when fewer than half do. Fig. 6 converges when every "
    "validation RMS beyond 50 hidden units lies within 10 % of the curve's minimum. Claims that "
    "all failures have one cause hold when every failure has it and do not hold when one has "
    "another. Each claim is judged pooled over all explorations and in each one alone "
    "('k of N explorations')."
)

#: Strata: ``(seed, task) -> planner -> runs``.
Strata = dict[tuple[Any, int], dict[str, list[Result]]]


def stratify(results: Iterable[Result], planners: Sequence[str], n_tasks: int) -> Strata:
    """The results by (exploration, task) and planner, tasks ``1..n_tasks`` and the given
    planners only; a result's exploration is its ``seed`` (``None`` when it has none).

    Examples
    --------
    >>> s = stratify([{"task": 1, "planner": "rbf", "seed": 7}, {"task": 2, "planner": "rbf"}],
    ...              ("rbf",), 2)
    >>> list(s)
    [(7, 1), (None, 2)]
    """
    names = check_grid(planners, n_tasks)
    out: Strata = {}
    order: dict[Any, int] = {}
    for r in results:
        t, p = int(r["task"]), str(r["planner"])
        if p in names and 1 <= t <= n_tasks:
            seed = r.get("seed")
            order.setdefault(seed, len(order))
            cell = out.setdefault((seed, t), {q: [] for q in names})
            cell[p].append(r)
    return dict(sorted(out.items(), key=lambda kv: (order[kv[0][0]], kv[0][1])))


def stratum_label(key: tuple[Any, int], several: bool) -> str:
    """``task 3`` (one exploration) or ``seed 42 task 3``."""
    seed, task = key
    return f"seed {seed} task {task}" if several and seed is not None else f"task {task}"


def _paired_cells(
    strata: Strata, a: str, b: str
) -> Iterator[tuple[tuple[Any, int], list[Result], list[Result]]]:
    """``(key, runs of a, runs of b)`` of every stratum where both planners ran, in order.

    Examples
    --------
    >>> s = stratify([{"task": 1, "planner": "a"}, {"task": 2, "planner": "a"},
    ...               {"task": 2, "planner": "b"}], ("a", "b"), 2)
    >>> [(key, len(ra), len(rb)) for key, ra, rb in _paired_cells(s, "a", "b")]
    [((None, 2), 1, 1)]
    """
    for key, cell in strata.items():
        ra, rb = cell.get(a, []), cell.get(b, [])
        if ra and rb:
            yield key, ra, rb


@dataclass(frozen=True)
class StratumTest:
    """One stratum of an ordering: ``direction`` +1 claimed, -1 opposite, 0 tie or untestable;
    ``against`` names a stratum that counts against the claim whatever the test says."""

    key: tuple[Any, int]
    direction: int
    p_value: float
    against: str = ""


@dataclass(frozen=True)
class Ordering:
    """An ordering of two planners tested per stratum and pooled.

    ``text`` says the ordering ("rbf fails less than original"); ``test`` names the pooled test;
    ``n`` the numbers it rests on ("110 + 110 runs").
    """

    text: str
    test: str
    strata: tuple[StratumTest, ...]
    direction: int
    p_value: float
    n: str
    several: bool


@dataclass(frozen=True)
class Judgement:
    """A verdict (:data:`HOLDS`, :data:`DOES_NOT_HOLD` or :data:`NOT_SHOWN`) and why."""

    verdict: str
    why: str
    p_value: float = math.nan


def _sign(x: float) -> int:
    return 0 if not math.isfinite(x) or x == 0 else (1 if x > 0 else -1)


def p_text(p: float, name: str = "p") -> str:
    """``p = 0.0120``, ``p < 0.001`` or ``p n/a`` (three significant digits, so that 0.0500 is
    not read as 0.05).

    Examples
    --------
    >>> p_text(0.05004), p_text(0.0004), p_text(float("nan"), "CMH p")
    ('p = 0.0500', 'p < 0.001', 'CMH p n/a')
    """
    if not math.isfinite(p):
        return f"{name} n/a"
    return f"{name} < 0.001" if p < 0.001 else f"{name} = {p:#.3g}"


def rate_ordering(
    strata: Strata,
    a: str,
    b: str,
    more: bool,
    reading: Reading = GOAL_UNIT,
) -> Ordering:
    """ "``a`` fails more (``more``) or less than ``b``": Fisher per stratum, CMH pooled.

    Examples
    --------
    >>> rs = [{"task": 1, "planner": p, "complete": i >= k}
    ...       for p, k in (("original", 8), ("rbf", 1)) for i in range(10)]
    >>> o = rate_ordering(stratify(rs, ("original", "rbf"), 1), "rbf", "original", False)
    >>> o.direction, o.strata[0].direction, round(o.strata[0].p_value, 4)
    (1, 1, 0.0055)
    """
    sign = 1 if more else -1
    tests, tables = [], []
    fa_all = na_all = fb_all = nb_all = 0
    for key, ra, rb in _paired_cells(strata, a, b):
        fa = sum(1 for r in ra if not reading.success(r))
        fb = sum(1 for r in rb if not reading.success(r))
        table = [[fa, len(ra) - fa], [fb, len(rb) - fb]]
        tables.append(table)
        p = fisher_exact(table)[1]
        tests.append(StratumTest(key, sign * _sign(fa / len(ra) - fb / len(rb)), p))
        fa_all, na_all = fa_all + fa, na_all + len(ra)
        fb_all, nb_all = fb_all + fb, nb_all + len(rb)
    cmh = cmh_test(tables)
    odds = cmh.odds_ratio
    pooled = (
        _sign(math.log(odds))
        if odds and math.isfinite(odds)
        else (_sign(fa_all / na_all - fb_all / nb_all) if na_all and nb_all else 0)
    )
    return Ordering(
        f"{a} fails {'more' if more else 'less'} than {b}",
        "CMH",
        tuple(tests),
        sign * pooled,
        cmh.p_value,
        f"{fa_all}/{na_all} vs {fb_all}/{nb_all} failed",
        _several_tasks(strata),
    )


def _several_tasks(strata: Strata) -> bool:
    """Whether the strata span more than one task (their labels then name the task)."""
    return len({k[0] for k in strata}) > 1


def _mann_whitney_ordering(
    text: str,
    test: str,
    tests: Sequence[StratumTest],
    pairs: Sequence[tuple[Sequence[float], Sequence[float]]],
    n: str,
    strata: Strata,
) -> Ordering:
    """The :class:`Ordering` whose pooled test is the stratified Mann-Whitney of ``pairs``
    (:func:`~subsymbolic.experiment.significance.stratified_mann_whitney`); its direction is
    the sign of the pooled effect less one half."""
    pooled = stratified_mann_whitney(pairs)
    return Ordering(
        text, test, tuple(tests), _sign(pooled.effect - 0.5), pooled.p_value, n,
        _several_tasks(strata),
    )


def _ranked(runs: Sequence[Result], reading: Reading) -> list[float]:
    return [float(r["actions"]) if reading.success(r) else math.inf for r in runs]


def actions_ordering(
    strata: Strata,
    fewer: str,
    more: str,
    reading: Reading = GOAL_UNIT,
) -> Ordering:
    """ "``fewer`` takes fewer actions than ``more``": Mann–Whitney U per stratum with
    unsuccessful runs ranked last, summed over strata. A stratum where ``fewer`` completed
    nothing counts against ("no complete run").

    Examples
    --------
    >>> rs = [{"task": 1, "planner": "original", "complete": True, "actions": a} for a in (3, 4)]
    >>> rs += [{"task": 1, "planner": "rbf", "complete": c, "actions": 9} for c in (True, False)]
    >>> o = actions_ordering(stratify(rs, ("original", "rbf"), 1), "original", "rbf")
    >>> o.direction, o.strata[0].direction
    (1, 1)
    """
    tests, pairs = [], []
    ok_a = n_a = ok_b = n_b = 0
    for key, ra, rb in _paired_cells(strata, fewer, more):
        xa, xb = _ranked(ra, reading), _ranked(rb, reading)
        pairs.append((xa, xb))
        u = mann_whitney(xa, xb)
        none = not any(math.isfinite(x) for x in xa)
        tests.append(
            StratumTest(
                key, _sign(u.effect - 0.5), u.p_value, f"no complete run ({fewer})" if none else ""
            )
        )
        ok_a += sum(math.isfinite(x) for x in xa)
        ok_b += sum(math.isfinite(x) for x in xb)
        n_a, n_b = n_a + len(xa), n_b + len(xb)
    return _mann_whitney_ordering(
        f"{fewer} takes fewer actions than {more}",
        "Mann-Whitney, failures last",
        tests,
        pairs,
        f"{ok_a}/{n_a} vs {ok_b}/{n_b} complete",
        strata,
    )


def spread_ordering(
    strata: Strata,
    smaller: str,
    larger: str,
    reading: Reading = GOAL_UNIT,
) -> Ordering:
    """ "``smaller``'s actions (successful runs) have a smaller SD than ``larger``'s":
    Brown–Forsythe (Levene about the median) per stratum; pooled, the stratified Mann–Whitney
    test of the runs' absolute distances from their cell's median. Strata where either planner
    has fewer than 2 successful runs have no SD and are left out of both (the claim's table row
    counts them).

    Examples
    --------
    >>> rs = [{"task": 1, "planner": "rbf", "complete": True, "actions": a} for a in (9, 10, 11)]
    >>> rs += [{"task": 1, "planner": "neighbourhood", "complete": True, "actions": a}
    ...        for a in (2, 10, 30)]
    >>> o = spread_ordering(stratify(rs, ("rbf", "neighbourhood"), 1), "rbf", "neighbourhood")
    >>> o.direction
    1
    """
    tests, pairs = [], []
    with_sd = 0
    for key, ra, rb in _paired_cells(strata, smaller, larger):
        xa, xb = success_actions(ra, reading), success_actions(rb, reading)
        if xa.size < 2 or xb.size < 2:
            continue
        with_sd += 1
        da, db = np.abs(xa - np.median(xa)), np.abs(xb - np.median(xb))
        pairs.append((da, db))
        p = brown_forsythe(xa, xb)
        tests.append(StratumTest(key, _sign(xb.std(ddof=1) - xa.std(ddof=1)), p))
    return _mann_whitney_ordering(
        f"{smaller}'s SD is smaller than {larger}'s",
        "stratified Mann-Whitney on |x - median|",
        tests,
        pairs,
        f"{with_sd} of {len(strata)} tasks with 2+ complete runs each",
        strata,
    )


def judge(
    order: Ordering, quantifier: str, ties_ok: bool = False, alpha: float = PAPER_ALPHA
) -> Judgement:
    """The verdict on one ordering under :data:`CLAIM_RULE` for a claim worded ``quantifier``.

    ``ties_ok``: a tie in a stratum is consistent with the claim ("the most failures", "the
    fewest actions": the paper's own Table 1 ties original and RBF in task 5).

    Examples
    --------
    >>> o = Ordering("a < b", "CMH", (StratumTest((None, 1), 1, 0.01),
    ...              StratumTest((None, 2), -1, 0.01)), 1, 0.001, "n", False)
    >>> judge(o, "every").verdict, judge(o, "overall").verdict
    ('does not hold', 'holds')
    """
    if quantifier not in QUANTIFIERS:
        raise ValueError(f"quantifier must be one of {QUANTIFIERS}, got {quantifier!r}")
    p = order.p_value
    pooled = f"{p_text(p, order.test + ' p')}, {order.n}"
    if not order.strata:
        return Judgement(NOT_SHOWN, f"too few runs ({order.n})", p)

    def where(s: StratumTest) -> str:
        return stratum_label(s.key, order.several)

    if order.direction < 0 and p < alpha:
        return Judgement(DOES_NOT_HOLD, f"the opposite is significant ({pooled})", p)
    against = [s for s in order.strata if s.against]
    contra = [s for s in order.strata if not s.against and s.direction < 0 and s.p_value < alpha]
    if quantifier == "every" and (against or contra):
        s = (against or contra)[0]
        what = s.against or f"the opposite is significant ({p_text(s.p_value)})"
        n_bad = len(against) + len(contra)
        more = f" and {n_bad - 1} more task(s)" if n_bad > 1 else ""
        return Judgement(DOES_NOT_HOLD, f"{where(s)}: {what}{more}", p)
    if not math.isfinite(p):
        return Judgement(NOT_SHOWN, f"too few runs to test ({order.n})", p)
    if not (order.direction > 0 and p < alpha):
        return Judgement(NOT_SHOWN, f"no significant difference ({pooled})", p)
    seen = [
        s
        for s in order.strata
        if not s.against and (s.direction > 0 or (ties_ok and s.direction == 0))
    ]
    n = len(order.strata)
    if quantifier == "every" and len(seen) < n:
        s = next(s for s in order.strata if s not in seen)
        return Judgement(
            NOT_SHOWN,
            f"{pooled}, but {where(s)} shows "
            f"{'a tie' if s.direction == 0 else 'the opposite'} "
            f"({p_text(s.p_value)}, not significant)",
            p,
        )
    if quantifier == "most" and 2 * len(seen) <= n:
        return Judgement(
            NOT_SHOWN, f"{pooled}, but the claimed direction in only {len(seen)} of {n} tasks", p
        )
    return Judgement(HOLDS, f"{pooled}; claimed direction in {len(seen)} of {n} tasks", p)


def combine(parts: Sequence[tuple[Ordering, Judgement]]) -> Judgement:
    """A claim made of several orderings: it does not hold if one does not, holds if all hold,
    and is not shown otherwise; the reason quotes the deciding ordering."""
    for verdict in (DOES_NOT_HOLD, NOT_SHOWN):
        for order, j in parts:
            if j.verdict == verdict:
                why = j.why if len(parts) == 1 else f"{order.text}: {j.why}"
                return Judgement(verdict, why, j.p_value)
    if len(parts) == 1:
        return parts[0][1]
    p = max(j.p_value for _, j in parts)
    return Judgement(HOLDS, "; ".join(f"{o.text}: {j.why}" for o, j in parts), p)


def seeds_of(strata: Mapping[tuple[Any, int], Any]) -> list[Any]:
    """The explorations of ``strata`` in order of first appearance."""
    return list(dict.fromkeys(k[0] for k in strata))


def only_seed(strata: Strata, seed: Any) -> Strata:
    """The strata of one exploration."""
    return {k: v for k, v in strata.items() if k[0] == seed}
