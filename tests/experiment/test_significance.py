"""The claim engine's tests against textbook values and independent computations."""

from __future__ import annotations

import math

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st
from scipy import stats as sps

from subsymbolic.experiment.significance import (
    brown_forsythe,
    cmh_test,
    holm,
    mann_whitney,
    stratified_mann_whitney,
    t_power,
    welch,
    welch_tost,
)

# R's datasets::Rabbits (Penicillin and Rabbits), the example of ?mantelhaen.test: rows delay
# none / 1.5 h, columns cured / died, one table per penicillin level.
RABBITS = [[[0, 6], [0, 5]], [[3, 3], [0, 6]], [[6, 0], [2, 4]], [[5, 1], [6, 0]],
           [[2, 0], [5, 0]]]


def test_cmh_textbook_value() -> None:
    # R: mantelhaen.test(Rabbits): Mantel-Haenszel X-squared = 3.9286, df = 1, p = 0.04747
    r = cmh_test(RABBITS)
    assert r.statistic == pytest.approx(3.9286, abs=5e-5)
    assert r.p_value == pytest.approx(0.04747, abs=5e-6)
    assert r.odds_ratio == pytest.approx((3 * 6 / 12 + 6 * 4 / 12) / (1 * 6 / 12))
    assert r.strata == 5


def cmh_by_hand(tables: list[list[list[int]]]) -> float:
    """The uncorrected CMH statistic from its definition, in fractions (exact arithmetic)."""
    from fractions import Fraction

    dev = var = Fraction(0)
    for (a, b), (c, d) in tables:
        n = a + b + c + d
        if n < 2:
            continue
        dev += a - Fraction((a + b) * (a + c), n)
        var += Fraction((a + b) * (c + d) * (a + c) * (b + d), n * n * (n - 1))
    return float(dev * dev / var) if var else math.nan


@settings(max_examples=60, deadline=None)
@given(st.lists(st.tuples(*[st.integers(0, 15)] * 4), min_size=1, max_size=6))
def test_cmh_against_its_definition_and_pearson(cells: list[tuple[int, ...]]) -> None:
    tables = [[[a, b], [c, d]] for a, b, c, d in cells]
    r = cmh_test(tables, correction=False)
    want = cmh_by_hand(tables)
    if math.isnan(want):
        assert math.isnan(r.statistic)
        return
    assert r.statistic == pytest.approx(want, rel=1e-9)
    if len(tables) == 1 and sum(cells[0]) >= 2:
        # one stratum: the MH statistic is Pearson's chi-square times (n - 1) / n
        n = sum(cells[0])
        pearson = sps.chi2_contingency(tables[0], correction=False)[0]
        assert r.statistic == pytest.approx(pearson * (n - 1) / n, rel=1e-9)


def test_mann_whitney_ranks_failures_last_like_a_large_number() -> None:
    a = [5, 7, math.inf, math.inf, 3]
    b = [9, 12, math.inf, 4]
    r = mann_whitney(a, b)
    big = sps.mannwhitneyu([5, 7, 1e9, 1e9, 3], [9, 12, 1e9, 4], method="asymptotic",
                           use_continuity=False)
    assert r.p_value == pytest.approx(big.pvalue, rel=1e-12)
    # scipy's U counts the pairs where a is *larger*; ours where a is smaller
    assert r.u == pytest.approx(len(a) * len(b) - big.statistic)
    # a failure is worse than any complete run: one complete run beats two failures
    assert mann_whitney([50], [math.inf, math.inf]).effect == 1.0


@settings(max_examples=80, deadline=None)
@given(st.lists(st.integers(0, 40), min_size=1, max_size=20),
       st.lists(st.integers(0, 40), min_size=1, max_size=20), st.data())
def test_mann_whitney_against_scipy(a: list[int], b: list[int], data: st.DataObject) -> None:
    fail_a = data.draw(st.lists(st.booleans(), min_size=len(a), max_size=len(a)))
    xa = [math.inf if f else float(x) for x, f in zip(a, fail_a, strict=True)]
    r = mann_whitney(xa, b)
    ref = sps.mannwhitneyu([1e9 if math.isinf(x) else x for x in xa], b, method="asymptotic",
                           use_continuity=False)
    if math.isnan(r.p_value):
        assert len(set(xa) | set(b)) == 1 or math.isnan(ref.pvalue)
        return
    assert r.p_value == pytest.approx(ref.pvalue, rel=1e-9, abs=1e-15)
    one = stratified_mann_whitney([(xa, b)])
    assert one.z == pytest.approx(r.z) and one.effect == pytest.approx(r.effect)


def test_stratified_mann_whitney_sums_u_within_strata() -> None:
    s1, s2 = ([1, 2, 3], [4, 5, 6]), ([10, 30], [20, 40, 50])
    r = stratified_mann_whitney([s1, s2, ([], [1])])
    u1, u2 = mann_whitney(*s1), mann_whitney(*s2)
    assert r.u == u1.u + u2.u and r.expected == u1.expected + u2.expected
    assert r.variance == pytest.approx(u1.variance + u2.variance)
    assert (r.n_a, r.n_b) == (5, 6)
    assert r.effect == pytest.approx((u1.u + u2.u) / (9 + 6))


@settings(max_examples=60, deadline=None)
@given(st.lists(st.integers(0, 30), min_size=2, max_size=15),
       st.lists(st.integers(0, 30), min_size=2, max_size=15))
def test_welch_and_brown_forsythe_against_scipy(a: list[int], b: list[int]) -> None:
    _t, p = welch(a, b)
    ref = sps.ttest_ind(a, b, equal_var=False)
    assert (math.isnan(p) and math.isnan(ref.pvalue)) or p == pytest.approx(ref.pvalue, rel=1e-9)
    with np.errstate(all="ignore"):
        lev = sps.levene(a, b, center="median").pvalue
    bf = brown_forsythe(a, b)
    assert (math.isnan(bf) and math.isnan(lev)) or bf == pytest.approx(lev, rel=1e-9, abs=1e-15)


def test_tost_is_the_90_percent_interval_inside_the_margin() -> None:
    rng = np.random.default_rng(3)
    for _ in range(50):
        a = rng.normal(10, 2, 15)
        b = rng.normal(10.5, 2, 12)
        va, vb = a.var(ddof=1) / a.size, b.var(ddof=1) / b.size
        df = (va + vb) ** 2 / (va**2 / (a.size - 1) + vb**2 / (b.size - 1))
        half = sps.t.ppf(0.95, df) * math.sqrt(va + vb)
        d = a.mean() - b.mean()
        inside = -2 < d - half and d + half < 2
        assert (welch_tost(a, b, -2, 2) < 0.05) == inside
    assert math.isnan(welch_tost([1], [1, 2], -1, 1))


def test_power_and_holm() -> None:
    assert t_power(17, 17) == pytest.approx(0.807, abs=0.001)  # the textbook n for d = 1
    assert t_power(64, 64, effect=0.5) == pytest.approx(0.80, abs=0.01)
    rng = np.random.default_rng(5)  # Monte Carlo: the share of significant t-tests at d = 1
    hits = sum(sps.ttest_ind(rng.normal(1, 1, 10), rng.normal(0, 1, 10)).pvalue < 0.05
               for _ in range(4000))
    assert hits / 4000 == pytest.approx(t_power(10, 10), abs=0.025)
    assert holm([0.01, 0.04, 0.03]) == pytest.approx([0.03, 0.06, 0.06])
    assert holm([0.5, 0.001]) == pytest.approx([0.5, 0.002])
    assert math.isnan(holm([math.nan, 0.2])[0]) and holm([math.nan, 0.2])[1] == 0.2
