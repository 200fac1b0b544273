"""Grid geometry and best matching units of the SOM, with hypothesis and brute-force oracles."""

from __future__ import annotations

import itertools

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st
from hypothesis.extra.numpy import arrays

from subsymbolic.errors import InputError
from subsymbolic.perception import SelfOrganisingMap

grids = st.tuples(st.integers(1, 12), st.integers(1, 12), st.booleans())


@st.composite
def grid_and_units(draw: st.DrawFn, k: int = 3) -> tuple[SelfOrganisingMap, list[int]]:
    rows, cols, toroidal = draw(grids)
    som = SelfOrganisingMap(rows=rows, cols=cols, toroidal=toroidal)
    units = [draw(st.integers(0, rows * cols - 1)) for _ in range(k)]
    return som, units


def brute_distance(som: SelfOrganisingMap, a: int, b: int) -> int:
    """Chebyshev distance by trying every wrap of b's position (an independent formulation)."""
    ra, ca = divmod(a, som.cols)
    rb, cb = divmod(b, som.cols)
    shifts = (-1, 0, 1) if som.toroidal else (0,)
    return min(
        max(abs(ra - (rb + i * som.rows)), abs(ca - (cb + j * som.cols)))
        for i, j in itertools.product(shifts, shifts)
    )


@given(grid_and_units())
def test_grid_distance_is_a_metric(case: tuple[SelfOrganisingMap, list[int]]) -> None:
    som, (a, b, c) = case
    dab, dba = som.grid_distance(a, b), som.grid_distance(b, a)
    assert isinstance(dab, int)
    assert dab == dba
    assert som.grid_distance(a, a) == 0
    assert (dab == 0) == (a == b)
    assert som.grid_distance(a, c) <= dab + som.grid_distance(b, c)
    assert dab == brute_distance(som, a, b)
    if som.toroidal:
        assert dab <= max(som.rows // 2, som.cols // 2)


@given(grid_and_units(), st.integers(-30, 30), st.integers(-30, 30))
def test_torus_wraps_and_is_translation_invariant(
    case: tuple[SelfOrganisingMap, list[int]], dr: int, dc: int
) -> None:
    som, (a, b, _) = case
    som.toroidal = True

    def shift(u: int) -> int:
        r, c = divmod(u, som.cols)
        return ((r + dr) % som.rows) * som.cols + (c + dc) % som.cols

    assert som.grid_distance(shift(a), shift(b)) == som.grid_distance(a, b)
    # moving k cells along a row of length cols: distance min(k, cols - k) after wrapping
    k = dc % som.cols
    assert som.grid_distance(0, k) == min(k, som.cols - k)


def test_grid_distance_examples_and_vectorisation() -> None:
    som = SelfOrganisingMap(rows=30, cols=30)
    assert som.grid_distance(0, 29) == 1  # same row, across the wrap
    assert som.grid_distance(0, 870) == 1  # same column, across the wrap
    assert som.grid_distance(0, 899) == 1  # diagonal, across both wraps
    assert som.grid_distance(0, 15 * 30 + 15) == 15
    flat = SelfOrganisingMap(rows=30, cols=30, toroidal=False)
    assert flat.grid_distance(0, 899) == 29
    a = np.arange(900)
    d = np.asarray(som.grid_distance(a[:, None], a[None, :]))
    assert d.shape == (900, 900) and d.dtype == np.int64
    assert np.array_equal(d, d.T)
    assert np.array_equal(som.grid_distance(5, a), d[5])


@given(grids, st.integers(0, 14), st.data())
def test_neighbourhood_sizes_and_membership(
    grid: tuple[int, int, bool], radius: int, data: st.DataObject
) -> None:
    rows, cols, toroidal = grid
    som = SelfOrganisingMap(rows=rows, cols=cols, toroidal=toroidal)
    unit = data.draw(st.integers(0, rows * cols - 1))
    hood = som.neighbourhood(unit, radius)
    assert hood.dtype == np.int64
    assert np.all(np.diff(hood) > 0)  # sorted, unique
    assert unit in hood
    d = np.asarray(som.grid_distance(unit, np.arange(som.n_units)))
    assert np.array_equal(hood, np.flatnonzero(d <= radius))
    if toroidal:
        assert len(hood) == min(2 * radius + 1, rows) * min(2 * radius + 1, cols)
        if rows == cols:
            assert len(hood) == min((2 * radius + 1) ** 2, som.n_units)
        if radius >= max(rows, cols) // 2:
            assert len(hood) == som.n_units
    else:
        r, c = divmod(unit, cols)
        height = min(r + radius, rows - 1) - max(r - radius, 0) + 1
        width = min(c + radius, cols - 1) - max(c - radius, 0) + 1
        assert len(hood) == height * width


def test_neighbourhood_examples() -> None:
    som = SelfOrganisingMap(rows=30, cols=30)
    assert som.neighbourhood(0, 0).tolist() == [0]
    assert som.neighbourhood(0, 1).tolist() == [0, 1, 29, 30, 31, 59, 870, 871, 899]
    assert len(som.neighbourhood(123, 15)) == 900
    assert len(som.neighbourhood(123, 14)) == 29 * 29
    assert len(som.neighbourhood(123, 1.5)) == 9  # a real radius: distance <= 1.5
    with pytest.raises(InputError):
        som.neighbourhood(900, 1)
    with pytest.raises(InputError):
        som.neighbourhood(0, -1)
    with pytest.raises(InputError):
        som.neighbourhood(0, float("nan"))
    with pytest.raises(InputError):
        som.neighbourhood([0, 1], 1)  # type: ignore[arg-type]


def test_unit_coords() -> None:
    som = SelfOrganisingMap(rows=3, cols=4)
    assert som.unit_coords(0) == (0, 0)
    assert som.unit_coords(11) == (2, 3)
    rows, cols = som.unit_coords(np.arange(12))
    assert np.array_equal(rows * 4 + cols, np.arange(12))
    for bad in (12, -1, 1.5, "a"):
        with pytest.raises(InputError):
            som.unit_coords(bad)


# --------------------------------------------------------------------------- best matching units

finite = st.floats(-100, 100, allow_nan=False, allow_infinity=False, width=64)


@st.composite
def weights_and_inputs(draw: st.DrawFn) -> tuple[np.ndarray, np.ndarray, int, int]:
    rows, cols = draw(st.integers(1, 6)), draw(st.integers(1, 6))
    n_features = draw(st.integers(1, 19))  # below and above the kernel's 8-feature blocks
    # few distinct values so that equal distances (ties) are common
    values = st.sampled_from([0.0, 0.5, 1.0, 2.0, -1.0]) | finite
    W = draw(arrays(np.float64, (rows * cols, n_features), elements=values))
    X = draw(arrays(np.float64, (draw(st.integers(1, 7)), n_features), elements=values))
    return W, X, rows, cols


@settings(max_examples=150, deadline=None)
@given(weights_and_inputs())
def test_bmu_and_bmu2_against_brute_force(case: tuple[np.ndarray, np.ndarray, int, int]) -> None:
    W, X, rows, cols = case
    som = SelfOrganisingMap.from_arrays({"weights": W, "grid_shape": [rows, cols]})
    # sequential sum over features, as documented, then a stable sort: ties -> lowest index
    d2 = np.zeros((len(X), len(W)))
    for f in range(W.shape[1]):
        d2 += (X[:, f, None] - W[None, :, f]) ** 2
    order = np.argsort(d2, axis=1, kind="stable")
    got = np.asarray(som.bmu(X))
    assert got.dtype == np.int64
    assert np.array_equal(got, order[:, 0])
    assert som.bmu(X[0]) == order[0, 0] and isinstance(som.bmu(X[0]), int)
    if rows * cols >= 2:
        assert np.array_equal(som.bmu2(X), order[:, :2])
        assert som.bmu2(X[0]) == (order[0, 0], order[0, 1])
        te = som.topographic_error(X)
        assert 0.0 <= te <= 1.0
    qe = som.quantisation_error(X)
    assert qe == pytest.approx(np.mean(np.sqrt(d2[np.arange(len(X)), order[:, 0]])), rel=1e-12)


def test_bmu_ties_go_to_lowest_index() -> None:
    som = SelfOrganisingMap.from_arrays({"weights": np.zeros((12, 16)), "grid_shape": [3, 4]})
    assert som.bmu(np.ones(16)) == 0
    assert som.bmu2(np.ones(16)) == (0, 1)
    assert np.asarray(som.bmu(np.ones((3, 16)))).tolist() == [0, 0, 0]
    assert np.asarray(som.bmu(np.empty((0, 16)))).shape == (0,)


def test_topographic_error_uses_toroidal_adjacency() -> None:
    # A 1 x 5 row of scalar weights 0, 2, 4, 3, 1 (units 0..4).
    arrays = {"weights": np.array([[0.0], [2.0], [4.0], [3.0], [1.0]]), "grid_shape": [1, 5]}
    torus = SelfOrganisingMap.from_arrays(arrays)
    flat = SelfOrganisingMap.from_arrays({**arrays, "toroidal": np.array(False)})
    assert torus.bmu2([0.4]) == (0, 4)  # values 0 and 1: units 0 and 4, adjacent across the wrap
    assert torus.bmu2([2.4]) == (1, 3)  # values 2 and 3: units 1 and 3, two cells apart
    assert torus.topographic_error([[0.4], [2.4]]) == 0.5
    assert flat.topographic_error([[0.4], [2.4]]) == 1.0  # on a flat map 0 and 4 do not touch
    one = SelfOrganisingMap.from_arrays({"weights": np.zeros((1, 2)), "grid_shape": [1, 1]})
    assert np.isnan(one.topographic_error([[1.0, 1.0]]))
    with pytest.raises(InputError):
        one.bmu2([1.0, 1.0])


def test_u_matrix_by_hand() -> None:
    # 3 x 3 torus, scalar weights: every unit has 8 distinct neighbours
    w = np.arange(9.0).reshape(9, 1)
    som = SelfOrganisingMap.from_arrays({"weights": w, "grid_shape": [3, 3]})
    u = som.u_matrix()
    grid = w.reshape(3, 3)
    expected = np.zeros((3, 3))
    for r, c in itertools.product(range(3), range(3)):
        nbrs = [grid[(r + i) % 3, (c + j) % 3] for i in (-1, 0, 1) for j in (-1, 0, 1)
                if (i, j) != (0, 0)]  # fmt: skip
        expected[r, c] = np.mean(np.abs(np.array(nbrs) - grid[r, c]))
    np.testing.assert_allclose(u, expected)
    # 2 x 2 torus: the neighbour "above" is the one "below": 3 distinct neighbours per unit
    w2 = np.array([[0.0], [1.0], [3.0], [7.0]])
    u2 = SelfOrganisingMap.from_arrays({"weights": w2, "grid_shape": [2, 2]}).u_matrix()
    assert u2[0, 0] == pytest.approx((1 + 3 + 7) / 3)
    # flat 1 x 3: the ends have one neighbour, the middle two
    u3 = SelfOrganisingMap.from_arrays(
        {"weights": np.array([[0.0], [1.0], [3.0]]), "grid_shape": [1, 3], "toroidal": False}
    ).u_matrix()
    np.testing.assert_allclose(u3, [[1.0, 1.5, 2.0]])
    single = SelfOrganisingMap.from_arrays({"weights": np.ones((1, 3)), "grid_shape": [1, 1]})
    assert single.u_matrix().tolist() == [[0.0]]
