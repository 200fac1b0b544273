""" "Did it reproduce?": every claim of the paper's sections 4.2–4.3, judged by one rule.

:func:`claim_table` judges each claim on our runs under one reading of success
(:mod:`subsymbolic.experiment.success`), pooled over the explorations (strata (seed, task)) and
in each exploration alone ("holds in k of N explorations"). The rule is
:data:`~subsymbolic.experiment.judge.CLAIM_RULE`, printed under every claim table; the
orderings and their tests are :mod:`subsymbolic.experiment.judge`'s. The report, the study and
the hypothesis page call this module (or :mod:`~subsymbolic.experiment.judge` directly), so a
verdict means the same everywhere.
"""

from __future__ import annotations

from collections.abc import Callable, Iterable, Mapping, Sequence
from dataclasses import dataclass
from typing import Any, NamedTuple

from subsymbolic.experiment.claim_kinds import (
    CONVERGENCE_FROM,
    CONVERGENCE_TOLERANCE,
    EQUIVALENCE_MARGIN,
    PAPER_PLANNERS,
    RANDOM_CONTROL,
    ClaimContext,
    Evaluate,
    causes,
    convergence_claim,
    educated_claim,
    null_claim,
    orderings,
    similar_claim,
    table1_claim,
)
from subsymbolic.experiment.judge import CLAIM_RULE, HOLDS, Strata, only_seed, seeds_of, stratify
from subsymbolic.experiment.stats import (
    PAPER_ACTIONS,
    PAPER_ALPHA,
    PAPER_FAILURE_RATE,
    ReadingTable,
    Result,
    check_grid,
)
from subsymbolic.experiment.success import GOAL_UNIT, Reading

__all__ = ["CLAIMS", "CLAIM_RULE", "ClaimRow", "ClaimTable", "claim_table"]


@dataclass(frozen=True)
class ClaimRow:
    """One claim of the paper, judged on our runs.

    ``quantifier``: how the paper words it (``every``, ``most``, ``overall``, ``all`` for the
    causes of failures, ``null``, ``similar``, ``threshold`` for Table 1 and Fig. 6).
    ``verdict`` is ``holds``, ``does not hold`` or ``not shown``; ``why`` gives the reason with
    its n; ``p_value`` the deciding test's (NaN where none). ``explorations_holding`` of
    ``explorations`` is the count of explorations in which the claim holds on its own.
    """

    key: str
    claim: str
    source: str
    quantifier: str
    statistic: str
    ours: str
    paper: str
    verdict: str
    why: str
    p_value: float
    explorations_holding: int
    explorations: int


class ClaimTable(ReadingTable[ClaimRow]):
    """ "Did it reproduce?": the paper's claims with our verdicts under one reading.

    ``rule`` is :data:`CLAIM_RULE` (print it under the table); ``seeds`` the explorations.
    """

    def __init__(
        self,
        rows: Iterable[ClaimRow],
        planners: Sequence[str],
        n_tasks: int,
        reading: Reading,
        seeds: Sequence[Any],
    ) -> None:
        super().__init__(rows, planners, n_tasks, reading)
        self.seeds = tuple(seeds)
        self.rule = CLAIM_RULE

    def by_key(self) -> dict[str, ClaimRow]:
        """The rows by their ``key``."""
        return {r.key: r for r in self.rows}


def _paper_values(planners: Sequence[str], what: str, n_tasks: int) -> list[list[float]]:
    tasks = [t for t in range(1, n_tasks + 1) if t in PAPER_FAILURE_RATE]
    if what == "rate":
        return [[PAPER_FAILURE_RATE[t][p] for t in tasks] for p in planners]
    i = 0 if what == "mean" else 1
    return [[PAPER_ACTIONS[t][p][i] for t in tasks] for p in planners]


def _paper_text(planners: Sequence[str], what: str, n_tasks: int, test: Callable[..., bool]) -> str:
    if any(p not in PAPER_PLANNERS for p in planners):
        return "text only"
    values = _paper_values(planners, what, n_tasks)
    if not values or not values[0]:
        return "–"
    k = sum(1 for xs in zip(*values, strict=True) if test(*xs))
    unit = " %" if what == "rate" else ""
    listed = "; ".join(
        f"{p} " + " / ".join(f"{v:g}" for v in vs) + unit
        for p, vs in zip(planners, values, strict=True)
    )
    return f"in {k} of {len(values[0])} tasks; {listed}"


@dataclass(frozen=True)
class _Claim:
    key: str
    claim: str
    source: str
    quantifier: str
    statistic: str
    paper: Callable[[int], str]
    evaluate: Evaluate
    #: False: judged once on the root exploration's data (the sweep), not per exploration.
    per_exploration: bool = True


def _paper(planners: Sequence[str], what: str, test: Callable[..., bool]) -> Callable[[int], str]:
    return lambda n_tasks: _paper_text(planners, what, n_tasks, test)


def _text(words: str) -> Callable[[int], str]:
    return lambda _n: words


class _Ordered(NamedTuple):
    """What an ordering claim orders (failures, actions, spread of actions): its statistic, the
    paper's values it is checked on (Table 1's ``rate``, Table 2's ``mean`` or ``sd``) and the
    claim engine's ordering (:func:`~subsymbolic.experiment.claim_kinds.orderings`) of "``a``
    less than ``b``"."""

    statistic: str
    paper: str
    less: str


_ORDERED = {
    "failures": _Ordered("failure rate: Fisher per task, CMH pooled", "rate", "less"),
    "actions": _Ordered(
        "actions: Mann-Whitney, failures ranked last, per task and summed", "mean", "fewer"
    ),
    "spread": _Ordered(
        "SD of actions (complete runs): Brown-Forsythe per task, stratified rank test pooled",
        "sd",
        "spread",
    ),
}


def _ordering_claim(
    key: str,
    claim: str,
    source: str,
    quantifier: str,
    kind: str,
    direction: str,
    pairs: Sequence[tuple[str, str]],
    *,
    ties_ok: bool = False,
    paper_ties_ok: bool | None = None,
) -> _Claim:
    """The claim that for each pair ``(a, b)`` ``a`` has ``direction`` (``more`` or ``less``)
    ``kind`` (:data:`_ORDERED`: failures, actions, spread of actions) than ``b``, stated once:
    the paper's check (in how many tasks its values show every pair so) and the judged
    orderings both follow from it.

    ``ties_ok``: a tie is consistent with the claim ("fails most", "the fewest actions"), in
    the judged strata and in the paper's values; ``paper_ties_ok`` sets the latter alone.
    """
    statistic, what, less = _ORDERED[kind]
    if direction not in ("more", "less"):
        raise ValueError(f"direction must be 'more' or 'less', got {direction!r}")
    planners = list(dict.fromkeys(p for pair in pairs for p in pair))
    lesser = [(b, a) if direction == "more" else (a, b) for a, b in pairs]
    ties = ties_ok if paper_ties_ok is None else paper_ties_ok

    def shown(*values: float) -> bool:
        v = dict(zip(planners, values, strict=True))
        return all(v[lo] <= v[hi] if ties else v[lo] < v[hi] for lo, hi in lesser)

    if kind == "failures":  # the engine orders failures both ways, actions and spreads one way
        judged = orderings(direction, pairs, quantifier, ties_ok)
    else:
        judged = orderings(less, lesser, quantifier, ties_ok)
    return _Claim(key, claim, source, quantifier, statistic, _paper(planners, what, shown), judged)


ORIG, NB, RBF = "original", "neighbourhood", "rbf"

CLAIMS: tuple[_Claim, ...] = (
    _ordering_claim(
        "original_fails_most",
        "The original planner fails most, in all cases",
        "§4.3",
        "every",
        "failures",
        "more",
        [(ORIG, NB), (ORIG, RBF)],
        ties_ok=True,
    ),
    _ordering_claim(
        "neighbourhood_fails_less",
        "The neighbourhood planner fails far less than the original",
        "§4.3, §5",
        "overall",
        "failures",
        "less",
        [(NB, ORIG)],
    ),
    _ordering_claim(
        "rbf_fails_less",
        "The RBF planner fails less than the original in most cases",
        "§4.3, §5",
        "most",
        "failures",
        "less",
        [(RBF, ORIG)],
    ),
    _ordering_claim(
        "rbf_fails_more_than_neighbourhood",
        "The RBF planner tends to fail more than the neighbourhood planner",
        "§4.3",
        "most",
        "failures",
        "more",
        [(RBF, NB)],
    ),
    _Claim(
        "neighbourhood_failures_timeouts",
        "The neighbourhood planner's failures are all time-outs",
        "§4.3",
        "all",
        "failures that are time-outs",
        _text("all (text)"),
        causes(NB, "timeout", "time-outs"),
    ),
    _Claim(
        "original_failures_no_plan",
        "The original planner's failures are all stops for want of a plan",
        "§4.3",
        "all",
        "failures that are no-plan stops",
        _text("all (text)"),
        causes(ORIG, "no-plan", "no-plan stops"),
    ),
    _ordering_claim(
        "original_fewest_actions",
        "The original planner takes the fewest actions, in all cases",
        "§4.3, Table 2",
        "every",
        "actions",
        "less",
        [(ORIG, NB), (ORIG, RBF)],
        ties_ok=True,
    ),
    _ordering_claim(
        "original_sd_small",
        "The original planner's SD of actions is relatively small",
        "§4.3, Table 2",
        "overall",
        "spread",
        "less",
        [(ORIG, NB), (ORIG, RBF)],
    ),
    _ordering_claim(
        "neighbourhood_most_actions",
        "The neighbourhood planner takes the most actions, in all cases",
        "§4.3, Table 2",
        "every",
        "actions",
        "more",
        [(NB, ORIG), (NB, RBF)],
        ties_ok=True,
    ),
    _ordering_claim(
        "neighbourhood_sd_large",
        "The neighbourhood planner's SD of actions is large",
        "§4.3, Table 2",
        "overall",
        "spread",
        "more",
        [(NB, ORIG), (NB, RBF)],
    ),
    _ordering_claim(
        "rbf_actions_between",
        "The RBF planner's actions lie between the other two planners'",
        "§4.3, Table 2",
        "overall",
        "actions",
        "less",
        [(ORIG, RBF), (RBF, NB)],
        paper_ties_ok=True,  # "between" the paper's values reads inclusive (task 3 ties at 9.7)
    ),
    _ordering_claim(
        "rbf_fewer_actions_than_neighbourhood",
        "The RBF planner tends to take (much) fewer actions than the neighbourhood planner",
        "§4.3",
        "most",
        "actions",
        "less",
        [(RBF, NB)],
    ),
    _ordering_claim(
        "rbf_sd_smaller",
        "The RBF planner's SD of actions is much smaller than the neighbourhood planner's",
        "§4.3, Table 2",
        "overall",
        "spread",
        "less",
        [(RBF, NB)],
    ),
    _Claim(
        "no_significant_difference",
        "No significant difference in actions between the planners (t-test, p = 0.05)",
        "§4.3",
        "null",
        "Welch t per task and pair on complete runs, Holm-corrected; power at 1 SD",
        _text("no significant difference (text)"),
        null_claim,
    ),
    _Claim(
        "rbf_similar_to_original",
        "The RBF planner's actions are in most cases similar to the original planner's",
        "§4.3",
        "similar",
        f"TOST (Welch) per task, margin ±{EQUIVALENCE_MARGIN:.0%} of the original's mean",
        _paper([RBF, ORIG], "mean", lambda r, o: abs(r - o) <= EQUIVALENCE_MARGIN * o),
        similar_claim,
    ),
    _Claim(
        "educated_guesses",
        "The RBF planner's guesses are educated, not random search",
        "§4.3",
        "overall",
        f"failure rate of rbf against {RANDOM_CONTROL}: CMH",
        _text("text only"),
        educated_claim,
    ),
    _Claim(
        "fig6_converges",
        "The prediction error converges beyond 50 hidden units",
        "§4.2, Fig. 6",
        "threshold",
        f"validation RMS beyond {CONVERGENCE_FROM} hidden units "
        f"within {CONVERGENCE_TOLERANCE:.0%} of the curve's minimum",
        _text("converges (text)"),
        convergence_claim,
        per_exploration=False,
    ),
    _Claim(
        "table1_in_intervals",
        "Our failure rates agree with the paper's Table 1",
        "Table 1",
        "threshold",
        "paper values inside our 95 % Wilson intervals",
        _text("the reference"),
        table1_claim,
    ),
)


def claim_table(
    results: Iterable[Result],
    planners: Sequence[str],
    n_tasks: int,
    reading: Reading = GOAL_UNIT,
    *,
    sweep: Mapping[str, Any] | None = None,
    alpha: float = PAPER_ALPHA,
) -> ClaimTable:
    """Every claim of the paper judged on ``results`` by :data:`CLAIM_RULE`.

    Parameters
    ----------
    results
        Run results with ``task``, ``planner``, ``complete``, ``reason``, ``actions`` (and
        ``final_distance_m``, ``final_heading_error_deg`` for the arrival reading). A result's
        ``seed`` names its exploration; results without one are a single exploration.
    planners
        The planners that were run. The paper's claims name its three; planners beyond them
        enter only as the random-guess control (:data:`RANDOM_CONTROL`).
    n_tasks
        Tasks ``1..n_tasks`` of every exploration.
    reading
        What counts as success (the goal unit by default; the arrival reading judges every
        claim on the runs that ended at the goal pose).
    sweep
        The RBF sweep's columns (:meth:`~subsymbolic.experiment.rundir.RunDirFiles.read_sweep`:
        ``action``, ``n_hidden``, ``val_rms``, optional ``skipped`` and ``mean_val_rms``) for
        Fig. 6's claim; without it that claim is not shown.
    alpha
        The significance level.

    Returns
    -------
    ClaimTable
        One row per claim in the paper's order (Fig. 6 last but one, Table 1 last).

    Examples
    --------
    >>> rs = [{"task": 1, "planner": p, "complete": i >= k, "reason": "no-plan", "actions": 5}
    ...       for p, k in (("original", 9), ("neighbourhood", 1)) for i in range(12)]
    >>> claims = claim_table(rs, ("original", "neighbourhood"), 1).by_key()
    >>> claims["neighbourhood_fails_less"].verdict, claims["rbf_fails_less"].why
    ('holds', 'not run: rbf')
    """
    names = check_grid(planners, n_tasks)
    judged_as = reading
    if reading.config is not None:  # each run read once: the claims then read ``complete``
        results = [{**r, "complete": reading.success(r)} for r in results]
        judged_as = GOAL_UNIT
    strata = stratify(results, names, n_tasks)
    seeds = seeds_of(strata)
    several = len(seeds) > 1

    def ctx_of(part: Strata, many: bool) -> ClaimContext:
        return ClaimContext(part, names, n_tasks, judged_as, alpha, many, sweep)

    whole = ctx_of(strata, several)
    per_seed = [ctx_of(only_seed(strata, s), False) for s in seeds] if several else []
    rows = []
    for spec in CLAIMS:
        if not spec.per_exploration:
            j, ours = spec.evaluate(whole)
            k, n = (int(j.verdict == HOLDS), 1) if sweep is not None else (0, 0)
        else:
            j, ours = spec.evaluate(whole)
            if several:
                k = sum(spec.evaluate(c)[0].verdict == HOLDS for c in per_seed)
            else:  # one exploration: its verdict is the pooled one
                k = int(j.verdict == HOLDS and bool(seeds))
            n = len(seeds)
        rows.append(
            ClaimRow(
                spec.key,
                spec.claim,
                spec.source,
                spec.quantifier,
                spec.statistic,
                ours,
                spec.paper(n_tasks),
                j.verdict,
                j.why,
                j.p_value,
                k,
                n,
            )
        )
    return ClaimTable(rows, names, n_tasks, reading, seeds)
