"""The significance tests the claim engine judges with (plain functions on numbers).

* :func:`fisher_exact` -- Fisher's exact test of one 2×2 table (SciPy's, remembered: the claim
  engine tests the same tables under several claims and both readings).
* :func:`cmh_test` -- Cochran–Mantel–Haenszel test of 2×2 tables stratified by (seed, task),
  with the Mantel–Haenszel common odds ratio (scipy has no CMH test).
* :func:`mann_whitney` -- Mann–Whitney U (normal approximation with the tie correction) of one
  stratum; :func:`stratified_mann_whitney` sums U over strata (a stratified Wilcoxon test).
  The claim engine passes incomplete runs as ``inf`` actions: they rank last.
* :func:`welch_tost` -- two one-sided Welch tests for equivalence within a margin.
* :func:`t_power` -- power of a two-sided two-sample t-test to detect a given effect size.
* :func:`holm` -- Holm's step-down adjusted p-values.

Every p-value is two-sided unless said otherwise; NaN means "not testable" (too few values,
or no variation).
"""

from __future__ import annotations

import functools
import math
from collections.abc import Sequence
from dataclasses import dataclass

import numpy as np

__all__ = [
    "CmhResult",
    "UResult",
    "brown_forsythe",
    "cmh_test",
    "fisher_exact",
    "holm",
    "mann_whitney",
    "stratified_mann_whitney",
    "t_power",
    "welch",
    "welch_tost",
]


def fisher_exact(table: Sequence[Sequence[int]]) -> tuple[float, float]:
    """Fisher's exact test (two-sided) of a 2×2 table of counts: ``(odds ratio, p)``.

    ``scipy.stats.fisher_exact``'s numbers, remembered per table: the same few tables of small
    counts recur across the claims, the explorations and both readings of success.

    Examples
    --------
    >>> odds, p = fisher_exact([[8, 2], [1, 9]])
    >>> odds, round(p, 4)
    (36.0, 0.0055)
    """
    (a, b), (c, d) = table
    return _fisher_exact(int(a), int(b), int(c), int(d))


@functools.lru_cache(maxsize=65536)
def _fisher_exact(a: int, b: int, c: int, d: int) -> tuple[float, float]:
    from scipy import stats as sps

    res = sps.fisher_exact([[a, b], [c, d]])
    return float(res[0]), float(res[1])


@dataclass(frozen=True)
class CmhResult:
    """A Cochran–Mantel–Haenszel test: ``statistic`` (chi-square, 1 df), ``p_value``, the
    Mantel–Haenszel common odds ratio and the strata that entered (two or more runs)."""

    statistic: float
    p_value: float
    odds_ratio: float
    strata: int


def cmh_test(tables: Sequence[Sequence[Sequence[float]]], correction: bool = True) -> CmhResult:
    """Cochran–Mantel–Haenszel test of independence in stratified 2×2 tables.

    Parameters
    ----------
    tables
        One ``[[a, b], [c, d]]`` per stratum (rows: the two groups; columns: event, no event).
        Strata with fewer than 2 observations carry no information and are left out.
    correction
        Subtract 0.5 from ``|sum(a - E[a])|`` (the continuity correction of R's
        ``mantelhaen.test``).

    Returns
    -------
    CmhResult
        NaN statistic and p-value when no stratum has variance (nothing to test); the odds
        ratio is ``sum(a d / n) / sum(b c / n)`` (NaN when both sums are 0).

    Examples
    --------
    R's ``mantelhaen.test(Rabbits)`` (penicillin and delay, five strata): X² = 3.9286,
    p = 0.04747; the Mantel–Haenszel odds ratio is ``(1.5 + 2) / 0.5 = 7``.

    >>> rabbits = [[[0, 6], [0, 5]], [[3, 3], [0, 6]], [[6, 0], [2, 4]],
    ...            [[5, 1], [6, 0]], [[2, 0], [5, 0]]]
    >>> r = cmh_test(rabbits)
    >>> round(r.statistic, 4), round(r.p_value, 5), round(r.odds_ratio, 4)
    (3.9286, 0.04747, 7.0)
    """
    from scipy import stats as sps

    dev = var = num = den = 0.0
    used = 0
    for t in tables:
        (a, b), (c, d) = ((float(x) for x in row) for row in t)
        n = a + b + c + d
        if n < 2:
            continue
        used += 1
        dev += a - (a + b) * (a + c) / n
        var += (a + b) * (c + d) * (a + c) * (b + d) / (n * n * (n - 1))
        num += a * d / n
        den += b * c / n
    odds = num / den if den else (math.inf if num else math.nan)
    if var <= 0:
        return CmhResult(math.nan, math.nan, odds, used)
    top = max(0.0, abs(dev) - 0.5) if correction else abs(dev)
    stat = top * top / var
    return CmhResult(stat, float(sps.chi2.sf(stat, 1)), odds, used)


@dataclass(frozen=True)
class UResult:
    """A Mann–Whitney comparison of ``a`` against ``b``.

    ``u`` counts the pairs where ``a`` is smaller (ties a half); ``expected`` and ``variance``
    are its null mean and tie-corrected variance; ``z`` is ``(u - expected) / sqrt(variance)``
    (positive: ``a`` tends to be smaller) and ``p_value`` its two-sided normal p-value.
    ``effect`` is ``u / (n_a n_b)``: the probability that a value of ``a`` is smaller than one
    of ``b`` (ties a half).
    """

    u: float
    expected: float
    variance: float
    z: float
    p_value: float
    effect: float
    n_a: int
    n_b: int


def _average_ranks(x: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Ranks from 1 (ties: their mean rank) and the size of every group of equal values."""
    order = np.argsort(x, kind="mergesort")
    xs = x[order]
    starts = np.flatnonzero(np.r_[True, xs[1:] != xs[:-1]])
    counts = np.diff(np.r_[starts, x.size])
    mean_rank = starts + (counts + 1) / 2.0
    ranks = np.empty(x.size)
    ranks[order] = np.repeat(mean_rank, counts)
    return ranks, counts


def _u_parts(a: np.ndarray, b: np.ndarray) -> tuple[float, float, float]:
    na, nb = a.size, b.size
    both = np.concatenate([a, b])
    ranks, counts = _average_ranks(both)
    # U of "a smaller": pairs (x in a, y in b) with x < y, ties a half
    u = na * nb + na * (na + 1) / 2 - float(ranks[:na].sum())
    n = na + nb
    ties = float((counts.astype(float) ** 3 - counts).sum())
    variance = na * nb / 12 * ((n + 1) - ties / (n * (n - 1))) if n > 1 else 0.0
    return u, na * nb / 2, variance


def _u_result(u: float, expected: float, variance: float, na: int, nb: int) -> UResult:
    from scipy import special

    if variance <= 0 or na == 0 or nb == 0:
        effect = u / (na * nb) if na and nb else math.nan
        return UResult(u, expected, variance, math.nan, math.nan, effect, na, nb)
    z = (u - expected) / math.sqrt(variance)
    # ndtr(-|z|) is what scipy.stats.norm.sf(|z|) computes, without its per-call set-up
    p = float(2 * special.ndtr(-abs(z)))
    return UResult(u, expected, variance, z, p, u / (na * nb), na, nb)


def mann_whitney(a: Sequence[float], b: Sequence[float]) -> UResult:
    """Mann–Whitney U of ``a`` against ``b`` (normal approximation, tie correction, no
    continuity correction); ``inf`` values rank after every finite one (tied among themselves).

    Examples
    --------
    Two complete runs of 5 and 7 actions and a failure, against runs of 9 and 12 actions:

    >>> r = mann_whitney([5, 7, float("inf")], [9, 12])
    >>> r.u, r.effect
    (4.0, 0.6666666666666666)
    """
    x = np.asarray(a, dtype=float)
    y = np.asarray(b, dtype=float)
    if x.size == 0 or y.size == 0:
        return UResult(math.nan, math.nan, 0.0, math.nan, math.nan, math.nan, x.size, y.size)
    return _u_result(*_u_parts(x, y), x.size, y.size)


def stratified_mann_whitney(pairs: Sequence[tuple[Sequence[float], Sequence[float]]]) -> UResult:
    """Mann–Whitney U summed over strata: ``z = sum(U - E[U]) / sqrt(sum Var U)``.

    Values are ranked within their stratum only (a stratified Wilcoxon test with the sum of
    U as statistic). Strata where either side is empty are left out; ``n_a``, ``n_b`` and
    ``effect`` are over the strata that entered.

    Examples
    --------
    One stratum gives the plain test:

    >>> one = stratified_mann_whitney([([1, 2, 3], [4, 5])])
    >>> one.z == mann_whitney([1, 2, 3], [4, 5]).z
    True
    """
    u = expected = variance = 0.0
    na = nb = 0
    pairs_total = 0
    for a, b in pairs:
        x = np.asarray(a, dtype=float)
        y = np.asarray(b, dtype=float)
        if x.size == 0 or y.size == 0:
            continue
        du, de, dv = _u_parts(x, y)
        u, expected, variance = u + du, expected + de, variance + dv
        na, nb = na + x.size, nb + y.size
        pairs_total += x.size * y.size
    if not pairs_total:
        return UResult(math.nan, math.nan, 0.0, math.nan, math.nan, math.nan, na, nb)
    res = _u_result(u, expected, variance, na, nb)
    return UResult(res.u, res.expected, res.variance, res.z, res.p_value, u / pairs_total, na, nb)


def welch(a: Sequence[float] | np.ndarray, b: Sequence[float] | np.ndarray) -> tuple[float, float]:
    """Welch's t of ``mean(a) - mean(b)`` and its two-sided p-value (what
    ``scipy.stats.ttest_ind(a, b, equal_var=False)`` gives, without its per-call overhead).

    ``(nan, nan)`` when either sample has fewer than 2 values or both are the same constant;
    ``(±inf, 0)`` when both are constant and differ.

    Examples
    --------
    >>> t, p = welch([5, 6, 7], [9, 12, 15])
    >>> round(t, 3), round(p, 4)
    (-3.286, 0.062)
    """
    from scipy import stats as sps

    x = np.asarray(a, dtype=float)
    y = np.asarray(b, dtype=float)
    if x.size < 2 or y.size < 2:
        return math.nan, math.nan
    va, vb = x.var(ddof=1) / x.size, y.var(ddof=1) / y.size
    se2 = va + vb
    diff = float(x.mean() - y.mean())
    if se2 <= 0:  # both constant: as scipy, an infinite t for different values
        return (math.copysign(math.inf, diff), 0.0) if diff else (math.nan, math.nan)
    df = se2 * se2 / (va * va / (x.size - 1) + vb * vb / (y.size - 1))
    t = diff / math.sqrt(se2)
    return t, float(2 * sps.t.sf(abs(t), df))


def brown_forsythe(a: Sequence[float] | np.ndarray, b: Sequence[float] | np.ndarray) -> float:
    """p-value of the Brown–Forsythe test of equal spread (Levene's test about the median) of
    two samples: ``scipy.stats.levene(a, b, center="median")``, computed directly.

    NaN when either sample has fewer than 2 values or the deviations from the medians do not
    vary at all; 0 when they vary only between the samples.

    Examples
    --------
    >>> round(brown_forsythe([9, 10, 11, 10], [1, 20, 40, 10]), 4)
    0.0485
    """
    from scipy import stats as sps

    x = np.asarray(a, dtype=float)
    y = np.asarray(b, dtype=float)
    if x.size < 2 or y.size < 2:
        return math.nan
    dx, dy = np.abs(x - np.median(x)), np.abs(y - np.median(y))
    n = x.size + y.size
    within = float(((dx - dx.mean()) ** 2).sum() + ((dy - dy.mean()) ** 2).sum()) / (n - 2)
    grand = (dx.sum() + dy.sum()) / n
    between = x.size * (dx.mean() - grand) ** 2 + y.size * (dy.mean() - grand) ** 2
    if within <= 0:  # every deviation equals its sample's mean deviation
        return 0.0 if between > 0 else math.nan
    return float(sps.f.sf(between / within, 1, n - 2))


def welch_tost(
    a: Sequence[float] | np.ndarray, b: Sequence[float] | np.ndarray, low: float, high: float
) -> float:
    """p-value of two one-sided Welch tests that ``mean(a) - mean(b)`` lies in ``(low, high)``.

    Equivalence is shown at level alpha when the returned p is below alpha. NaN when either
    sample has fewer than 2 values or both are constant.

    Examples
    --------
    >>> p = welch_tost([10, 11, 9, 10, 10, 11, 9, 10], [10, 9, 11, 10, 10, 9, 11, 10], -2, 2)
    >>> p < 0.05
    True
    """
    from scipy import stats as sps

    x = np.asarray(a, dtype=float)
    y = np.asarray(b, dtype=float)
    if x.size < 2 or y.size < 2:
        return math.nan
    va, vb = x.var(ddof=1) / x.size, y.var(ddof=1) / y.size
    se2 = va + vb
    if se2 <= 0:
        return math.nan
    df = se2 * se2 / (va * va / (x.size - 1) + vb * vb / (y.size - 1))
    diff = float(x.mean() - y.mean())
    se = math.sqrt(se2)
    p_low = float(sps.t.sf((diff - low) / se, df))  # H0: diff <= low
    p_high = float(sps.t.cdf((diff - high) / se, df))  # H0: diff >= high
    return max(p_low, p_high)


def t_power(n_a: int, n_b: int, effect: float = 1.0, alpha: float = 0.05) -> float:
    """Power of a two-sided two-sample t-test (equal variances) to detect a difference of
    ``effect`` standard deviations with ``n_a`` and ``n_b`` values (noncentral t).

    Examples
    --------
    >>> round(t_power(17, 17), 3)  # the textbook n for 80 % power at d = 1
    0.807
    >>> t_power(1, 5)
    nan
    """
    from scipy import stats as sps

    if n_a < 2 or n_b < 2:
        return math.nan
    df = n_a + n_b - 2
    nc = effect * math.sqrt(n_a * n_b / (n_a + n_b))
    crit = float(sps.t.ppf(1 - alpha / 2, df))
    return float(sps.nct.sf(crit, df, nc) + sps.nct.cdf(-crit, df, nc))


def holm(p_values: Sequence[float]) -> list[float]:
    """Holm's step-down adjusted p-values (NaN entries stay NaN and are not counted).

    Examples
    --------
    >>> [round(p, 3) for p in holm([0.01, 0.04, 0.03, float("nan")])]
    [0.03, 0.06, 0.06, nan]
    """
    finite = [(p, i) for i, p in enumerate(p_values) if not math.isnan(p)]
    finite.sort()
    m = len(finite)
    out = [math.nan] * len(p_values)
    running = 0.0
    for rank, (p, i) in enumerate(finite):
        running = max(running, min(1.0, (m - rank) * p))
        out[i] = running
    return out
