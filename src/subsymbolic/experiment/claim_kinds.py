"""The kinds of claim the paper makes, each judged by the one rule.

Each evaluator takes a :class:`ClaimContext` (the strata of the runs, the reading of success,
the level) and returns a :class:`~subsymbolic.experiment.judge.Judgement` with the numbers it
rests on: orderings of two planners (failure rates, actions, spreads), the causes of failures,
the null claim of the t-tests, "similar" (equivalence), Table 1's agreement, Fig. 6's
convergence and the random-guess control. :mod:`subsymbolic.experiment.claims` lists the paper's
claims with these; the rule is :data:`~subsymbolic.experiment.judge.CLAIM_RULE`.
"""

from __future__ import annotations

import itertools
import math
from collections.abc import Callable, Mapping, Sequence
from dataclasses import dataclass
from typing import Any

import numpy as np

from subsymbolic.experiment.judge import (
    DOES_NOT_HOLD,
    HOLDS,
    NOT_SHOWN,
    Judgement,
    Strata,
    actions_ordering,
    combine,
    judge,
    p_text,
    rate_ordering,
    spread_ordering,
)
from subsymbolic.experiment.significance import holm, mann_whitney, t_power, welch, welch_tost
from subsymbolic.experiment.stats import (
    PAPER_FAILURE_RATE,
    Result,
    success_actions,
    wilson_interval,
)
from subsymbolic.experiment.success import Reading

__all__ = [
    "CONVERGENCE_FROM",
    "CONVERGENCE_TOLERANCE",
    "EQUIVALENCE_MARGIN",
    "PAPER_PLANNERS",
    "POWER_EFFECT_SD",
    "POWER_TARGET",
    "RANDOM_CONTROL",
    "TABLE1_FAILS",
    "TABLE1_HOLDS",
    "ClaimContext",
    "Evaluate",
    "causes",
    "convergence_claim",
    "educated_claim",
    "null_claim",
    "orderings",
    "similar_claim",
    "stat_text",
    "table1_claim",
]

#: "Similar" (equivalence) margin, as a fraction of the original planner's mean actions.
EQUIVALENCE_MARGIN = 0.20
#: Null claims need this power to detect a difference of :data:`POWER_EFFECT_SD` SDs.
POWER_TARGET = 0.80
POWER_EFFECT_SD = 1.0
#: Fig. 6 converges when every RMS beyond :data:`CONVERGENCE_FROM` hidden units lies within
#: this fraction of the curve's minimum.
CONVERGENCE_TOLERANCE = 0.10
CONVERGENCE_FROM = 50
#: Table 1 agrees with at least this share of the paper's values inside our intervals (12 of
#: 15) and does not with fewer than :data:`TABLE1_FAILS`.
TABLE1_HOLDS = 0.80
TABLE1_FAILS = 0.50
#: The control planner of "educated guesses": RBF guesses replaced by random ones.
RANDOM_CONTROL = "rbf_random"
PAPER_PLANNERS = ("original", "neighbourhood", "rbf")


@dataclass(frozen=True)
class ClaimContext:
    """What a claim is judged on: the strata of the runs (``several``: of more than one
    exploration), the planners run, the reading of success, the level and the RBF sweep."""

    strata: Strata
    names: tuple[str, ...]
    n_tasks: int
    reading: Reading
    alpha: float
    several: bool
    sweep: Mapping[str, Any] | None


Evaluate = Callable[[ClaimContext], tuple[Judgement, str]]


# -- numbers for the table ------------------------------------------------------------------------


def _pooled_rate(ctx: ClaimContext, p: str) -> str:
    runs = [r for cell in ctx.strata.values() for r in cell.get(p, [])]
    k = sum(1 for r in runs if not ctx.reading.success(r))
    return f"{p} {100.0 * k / len(runs):.0f} % ({k}/{len(runs)})" if runs else f"{p} no runs"


def _per_task(
    ctx: ClaimContext, p: str, value: Callable[[list[Result]], float], digits: int
) -> str:
    if ctx.several:
        return ""
    out = []
    for cell in ctx.strata.values():
        v = value(cell.get(p, []))
        out.append("–" if not math.isfinite(v) else f"{v:.{digits}f}")
    return " (" + " / ".join(out) + ")"


def _rate(ctx: ClaimContext) -> Callable[[list[Result]], float]:
    def f(runs: list[Result]) -> float:
        return (
            100.0 * sum(1 for r in runs if not ctx.reading.success(r)) / len(runs)
            if runs
            else math.nan
        )

    return f


def _succ(ctx: ClaimContext, runs: Sequence[Result]) -> np.ndarray:
    return success_actions(runs, ctx.reading)


def _mean(ctx: ClaimContext) -> Callable[[list[Result]], float]:
    def f(runs: list[Result]) -> float:
        x = _succ(ctx, runs)
        return float(x.mean()) if x.size else math.nan

    return f


def _sd(ctx: ClaimContext) -> Callable[[list[Result]], float]:
    def f(runs: list[Result]) -> float:
        x = _succ(ctx, runs)
        return float(x.std(ddof=1)) if x.size >= 2 else math.nan

    return f


def _rates_text(ctx: ClaimContext, planners: Sequence[str]) -> str:
    return "; ".join(_pooled_rate(ctx, p) + _per_task(ctx, p, _rate(ctx), 0) for p in planners)


def stat_text(ctx: ClaimContext, planners: Sequence[str], what: str) -> str:
    f = _mean(ctx) if what == "mean" else _sd(ctx)
    parts = []
    for p in planners:
        x = np.concatenate([np.empty(0), *(_succ(ctx, c.get(p, [])) for c in ctx.strata.values())])
        if what == "mean":
            v = f"{x.mean():.1f}" if x.size else "n/a"
        else:
            v = f"{x.std(ddof=1):.1f}" if x.size >= 2 else "n/a"
        parts.append(f"{p} {what} {v}{_per_task(ctx, p, f, 1)}")
    return "; ".join(parts)


def _missing(ctx: ClaimContext, planners: Sequence[str]) -> list[str]:
    return [
        p
        for p in planners
        if p not in ctx.names or not any(cell.get(p) for cell in ctx.strata.values())
    ]


# -- the kinds of claim ---------------------------------------------------------------------------


def orderings(
    kind: str, pairs: Sequence[tuple[str, str]], quantifier: str, ties_ok: bool = False
) -> Evaluate:
    """Claims made of orderings (``kind``: ``more``/``less`` failures, ``fewer`` actions,
    ``spread``); each pair is ``(a, b)`` in the claim's direction.

    A claim about one planner against the others ("fails most") is judged against those run:
    pairs naming a planner not run are left out, and the claim is not shown only when no pair
    is left."""

    def evaluate(ctx: ClaimContext) -> tuple[Judgement, str]:
        everyone = list(dict.fromkeys(p for pair in pairs for p in pair))
        missing = _missing(ctx, everyone)
        run = [pair for pair in pairs if not set(pair) & set(missing)]
        if not run:
            return Judgement(NOT_SHOWN, f"not run: {', '.join(missing)}"), ""
        needed = list(dict.fromkeys(p for pair in run for p in pair))
        parts = []
        for a, b in run:
            if kind in ("more", "less"):
                order = rate_ordering(ctx.strata, a, b, kind == "more", ctx.reading)
            elif kind == "fewer":
                order = actions_ordering(ctx.strata, a, b, ctx.reading)
            else:
                order = spread_ordering(ctx.strata, a, b, ctx.reading)
            parts.append((order, judge(order, quantifier, ties_ok, ctx.alpha)))
        if kind in ("more", "less"):
            ours = _rates_text(ctx, needed)
        else:
            ours = stat_text(ctx, needed, "SD" if kind == "spread" else "mean")
            if kind == "fewer":
                welch = _welch_beside(ctx, run)
                ours += f"; {welch}" if welch else ""
        return combine(parts), ours

    return evaluate


def _welch_beside(ctx: ClaimContext, pairs: Sequence[tuple[str, str]]) -> str:
    """Welch t on complete runs per stratum (the paper's test), significant ones counted."""
    out = []
    for a, b in pairs:
        k = n = 0
        for cell in ctx.strata.values():
            xa, xb = _succ(ctx, cell.get(a, [])), _succ(ctx, cell.get(b, []))
            if xa.size >= 2 and xb.size >= 2 and (xa.var() > 0 or xb.var() > 0):
                n += 1
                k += welch(xa, xb)[1] < ctx.alpha
        out.append(f"Welch {a}/{b}: {k} of {n} tasks significant")
    return ", ".join(out)


def causes(planner: str, reason: str, what: str) -> Evaluate:
    def evaluate(ctx: ClaimContext) -> tuple[Judgement, str]:
        if _missing(ctx, [planner]):
            return Judgement(NOT_SHOWN, f"not run: {planner}"), ""
        fails = [
            r
            for cell in ctx.strata.values()
            for r in cell.get(planner, [])
            if not ctx.reading.success(r)
        ]
        hits = sum(1 for r in fails if r["reason"] == reason)
        ours = f"{hits} of {len(fails)} failures are {what}"
        if not fails:
            return Judgement(NOT_SHOWN, f"no failures to judge ({planner})"), ours
        if hits < len(fails):
            others = sorted({str(r["reason"]) for r in fails if r["reason"] != reason})
            return Judgement(
                DOES_NOT_HOLD, f"{len(fails) - hits} failure(s) end otherwise ({', '.join(others)})"
            ), ours
        return Judgement(HOLDS, f"all {len(fails)} failures are {what}"), ours

    return evaluate


def null_claim(ctx: ClaimContext) -> tuple[Judgement, str]:
    """ "No statistically significant difference among the three planners (t-test)"."""
    names = [p for p in PAPER_PLANNERS if p in ctx.names]
    welch_p, ranked, small, untestable, powers = [], [], [], 0, []
    smallest = None
    for cell in ctx.strata.values():
        for a, b in itertools.combinations(names, 2):
            xa, xb = _succ(ctx, cell.get(a, [])), _succ(ctx, cell.get(b, []))
            ranked.append(
                mann_whitney(
                    [
                        float(r["actions"]) if ctx.reading.success(r) else math.inf
                        for r in cell.get(a, [])
                    ],
                    [
                        float(r["actions"]) if ctx.reading.success(r) else math.inf
                        for r in cell.get(b, [])
                    ],
                ).p_value
            )
            n = min(xa.size, xb.size)
            smallest = n if smallest is None else min(smallest, n)
            if xa.size < 2 or xb.size < 2 or not (xa.var() > 0 or xb.var() > 0):
                untestable += 1
                continue
            welch_p.append(welch(xa, xb)[1])
            power = t_power(xa.size, xb.size, POWER_EFFECT_SD, ctx.alpha)
            powers.append(power)
            small.append(power < POWER_TARGET)
    if len(names) < 2:
        return Judgement(NOT_SHOWN, "fewer than two of the paper's planners run"), ""
    adjusted = holm(welch_p)
    sig = [p for p in adjusted if p < ctx.alpha]
    ranked_sig = sum(1 for p in holm(ranked) if p < ctx.alpha)
    m = len(welch_p) + untestable
    low = min(adjusted, default=math.nan)
    ours = (
        f"Welch, Holm-corrected: {len(sig)} of {len(welch_p)} comparisons significant "
        f"(smallest adjusted p {'n/a' if math.isnan(low) else f'{low:.3g}'}); "
        f"{untestable} of {m} untestable (< 2 complete runs); smallest n = {smallest}; "
        f"Mann-Whitney with failures last, Holm: {ranked_sig} of {len(ranked)} significant"
    )
    if sig:
        return Judgement(
            DOES_NOT_HOLD,
            f"{len(sig)} of {len(welch_p)} comparisons significant "
            f"after Holm (smallest adjusted {p_text(low)})",
            low,
        ), ours
    weak = sum(small)
    if untestable or weak or not welch_p:
        least = min(powers, default=math.nan)
        return Judgement(
            NOT_SHOWN,
            f"no significant difference, but {untestable} of {m} "
            f"comparisons untestable and {weak} with power < {POWER_TARGET:.0%} "
            f"to detect a {POWER_EFFECT_SD:g}-SD difference (smallest n = "
            f"{smallest}, least power {least:.2f})",
            low,
        ), ours
    return Judgement(
        HOLDS,
        f"none of {len(welch_p)} comparisons significant after Holm, each "
        f"with power >= {POWER_TARGET:.0%} for a {POWER_EFFECT_SD:g}-SD "
        "difference",
        low,
    ), ours


def similar_claim(ctx: ClaimContext) -> tuple[Judgement, str]:
    """ "RBF ... in most cases, similar to that of the original planner": TOST per task."""
    if _missing(ctx, ["rbf", "original"]):
        return Judgement(NOT_SHOWN, f"not run: {', '.join(_missing(ctx, ['rbf', 'original']))}"), ""
    same = different = none = 0
    n = len(ctx.strata)
    for cell in ctx.strata.values():
        xr, xo = _succ(ctx, cell.get("rbf", [])), _succ(ctx, cell.get("original", []))
        if xr.size == 0 or xo.size == 0:
            none += 1
            continue
        margin = EQUIVALENCE_MARGIN * float(xo.mean())
        if welch_tost(xr, xo, -margin, margin) < ctx.alpha:
            same += 1
        elif (
            xr.size >= 2
            and xo.size >= 2
            and (xr.var() > 0 or xo.var() > 0)
            and welch(xr, xo)[1] < ctx.alpha
        ):
            different += 1
    ours = (
        f"equivalent in {same} of {n} tasks, significantly different in {different}, "
        f"no complete run in {none}; " + stat_text(ctx, ["rbf", "original"], "mean")
    )
    if 2 * same > n:
        return Judgement(HOLDS, f"equivalent (TOST) in {same} of {n} tasks"), ours
    if 2 * (different + none) > n:
        return Judgement(
            DOES_NOT_HOLD, f"different in {different} and no complete run in {none} of {n} tasks"
        ), ours
    return Judgement(
        NOT_SHOWN,
        f"equivalence shown in only {same} of {n} tasks "
        f"(different in {different}, no complete run in {none})",
    ), ours


def table1_claim(ctx: ClaimContext) -> tuple[Judgement, str]:
    """ "Table 1 agrees": the paper's 15 values against our Wilson intervals per task and
    planner, the runs of every exploration of a task pooled into its cell."""
    by_task: dict[int, dict[str, list[Result]]] = {}
    for (_, t), cell in ctx.strata.items():
        for p, runs in cell.items():
            by_task.setdefault(t, {}).setdefault(p, []).extend(runs)
    inside = total = 0
    for t, cell in sorted(by_task.items()):
        for p in PAPER_PLANNERS:
            runs = cell.get(p, [])
            paper = PAPER_FAILURE_RATE.get(t, {}).get(p)
            if paper is None or not runs:
                continue
            k = sum(1 for r in runs if not ctx.reading.success(r))
            lo, hi = wilson_interval(k, len(runs))
            total += 1
            inside += 100 * lo <= paper <= 100 * hi
    ours = f"{inside} of {total} paper values inside our 95 % Wilson intervals"
    if not total:
        return Judgement(NOT_SHOWN, "no cell with a paper value"), ours
    if inside >= TABLE1_HOLDS * total:
        return Judgement(HOLDS, f"{inside} of {total} inside (needs {TABLE1_HOLDS:.0%})"), ours
    if inside < TABLE1_FAILS * total:
        return Judgement(DOES_NOT_HOLD, f"only {inside} of {total} inside (fewer than half)"), ours
    return Judgement(
        NOT_SHOWN, f"{inside} of {total} inside: more than half, fewer than {TABLE1_HOLDS:.0%}"
    ), ours


def convergence_claim(ctx: ClaimContext) -> tuple[Judgement, str]:
    """Fig. 6: "the prediction error starts converging for networks with more than 50 hidden
    units", judged on the sweep's validation RMS per action (the root exploration's)."""
    from subsymbolic.actions import ACTION_NAMES

    sweep = ctx.sweep
    if sweep is None:
        return Judgement(NOT_SHOWN, "no sweep in this run"), ""
    actions = np.asarray(sweep["action"], dtype=np.int64)
    sizes = np.asarray(sweep["n_hidden"], dtype=np.int64)
    rms = np.asarray(sweep["val_rms"], dtype=float)
    skipped = np.asarray(sweep.get("skipped", np.zeros(rms.size, dtype=bool)), dtype=bool)
    mean_rms = np.asarray(sweep.get("mean_val_rms", np.full(rms.size, math.nan)), dtype=float)
    parts, failed, thin = [], [], []
    for a in sorted(set(actions.tolist())):
        keep = (actions == a) & ~skipped & np.isfinite(rms)
        s, v = sizes[keep], rms[keep]
        name = ACTION_NAMES[a] if 0 <= a < len(ACTION_NAMES) else str(a)
        big = s > CONVERGENCE_FROM
        if big.sum() < 2:
            thin.append(name)
            continue
        lowest = float(v.min())
        at = int(s[int(np.argmin(v))])
        above = v[big] / lowest - 1.0
        worst = float(above.max())
        mean = mean_rms[(actions == a) & np.isfinite(mean_rms)]
        quote = f", mean predictor {mean[0]:.2f}" if mean.size else ""
        parts.append(
            f"{name}: min {lowest:.2f} at {at}, beyond {CONVERGENCE_FROM} "
            f"{float(v[big].min()):.2f}–{float(v[big].max()):.2f} (up to "
            f"{100 * worst:.0f} % above the min){quote}"
        )
        if worst > CONVERGENCE_TOLERANCE:
            failed.append(
                f"{name} ({100 * worst:.0f} % above its minimum at "
                f"{int(s[big][int(np.argmax(above))])} hidden units)"
            )
    ours = "; ".join(parts)
    if failed:
        return Judgement(
            DOES_NOT_HOLD,
            f"does not settle within {CONVERGENCE_TOLERANCE:.0%}: " + ", ".join(failed),
        ), ours
    if thin or not parts:
        return Judgement(
            NOT_SHOWN,
            f"fewer than 2 sizes beyond {CONVERGENCE_FROM}: " + (", ".join(thin) or "no action"),
        ), ours
    return Judgement(
        HOLDS,
        f"every action within {CONVERGENCE_TOLERANCE:.0%} of its minimum "
        f"beyond {CONVERGENCE_FROM} hidden units",
    ), ours


def educated_claim(ctx: ClaimContext) -> tuple[Judgement, str]:
    """ "the RBF-planner attempts only educated guesses": RBF against its random-guess control."""
    if _missing(ctx, [RANDOM_CONTROL]):
        return Judgement(
            NOT_SHOWN,
            f"no random-guess control in this run: add {RANDOM_CONTROL} to "
            "experiment.planners (configs/extended.toml runs it)",
        ), ""
    return orderings("less", [("rbf", RANDOM_CONTROL)], "overall")(ctx)
