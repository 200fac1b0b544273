"""The SOM's training: schedule, Numba kernel against a plain NumPy reference, seeding."""

from __future__ import annotations

from typing import Any

import numpy as np
import pytest
from som_reference import reference_train, sonar_like

from subsymbolic.config import SomConfig
from subsymbolic.perception import SelfOrganisingMap
from subsymbolic.perception import _som_kernels as kernels


def kernel_train(
    W0: np.ndarray,
    X: np.ndarray,
    orders: np.ndarray,
    alphas: np.ndarray,
    radii: np.ndarray,
    rows: int,
    cols: int,
    toroidal: bool,
    neighbourhood: str,
) -> np.ndarray:
    wt = np.array(np.asarray(W0, dtype=float).T, order="C", copy=True)
    kernels.train_online(
        wt,
        np.ascontiguousarray(X, dtype=float),
        np.ascontiguousarray(orders, dtype=np.int64),
        np.ascontiguousarray(alphas, dtype=float),
        np.ascontiguousarray(radii, dtype=float),
        rows,
        cols,
        toroidal,
        neighbourhood == "gaussian",
    )
    return wt.T


# ---------------------------------------------------------------------------------------- schedule


def test_paper_schedule() -> None:
    alphas, radii = SelfOrganisingMap().training_schedule()
    e = np.arange(50)
    np.testing.assert_allclose(alphas, 1.0 - 0.02 * e, rtol=0, atol=1e-12)
    assert alphas[0] == 1.0 and alphas[-1] == pytest.approx(0.02)
    expected = [15, 15, 14, 14, 14, 14, 13, 13, 13, 12, 12, 12, 12, 11, 11, 11, 10, 10, 10, 10,
                9, 9, 9, 8, 8, 8, 8, 7, 7, 7, 6, 6, 6, 6, 5, 5, 5, 4, 4, 4, 4, 3, 3, 3, 2, 2, 2,
                2, 1, 1]  # fmt: skip
    assert radii.tolist() == expected
    assert radii.tolist() == [np.floor(15 - 14 * k / 49 + 0.5) for k in e]


def test_schedule_edge_cases() -> None:
    alphas, radii = SelfOrganisingMap(epochs=1, radius_start=7, radius_end=1).training_schedule()
    assert alphas.tolist() == [1.0] and radii.tolist() == [7.0]
    alphas, _ = SelfOrganisingMap(epochs=60).training_schedule()
    assert alphas.min() == 0.0 and np.all(alphas[51:] == 0.0)  # clipped, never negative
    _, radii = SelfOrganisingMap(
        epochs=5, radius_start=3, radius_end=0.5, neighbourhood="gaussian"
    ).training_schedule()
    np.testing.assert_allclose(radii, [3.0, 2.375, 1.75, 1.125, 0.5])  # not rounded


# ------------------------------------------------------------------------ kernel against reference


@pytest.mark.parametrize(
    ("rows", "cols", "toroidal", "neighbourhood"),
    [
        (5, 5, True, "bubble"),
        (4, 7, True, "bubble"),
        (7, 4, False, "bubble"),
        (1, 6, True, "bubble"),
        (2, 3, True, "bubble"),
        (6, 6, True, "gaussian"),
        (3, 8, False, "gaussian"),
        (1, 1, True, "bubble"),
    ],
)
def test_kernel_matches_numpy_reference(
    rows: int, cols: int, toroidal: bool, neighbourhood: str
) -> None:
    rng = np.random.default_rng(rows * 100 + cols)
    n, n_features, epochs = 37, 5, 5
    X = rng.uniform(0.15, 5.0, (n, n_features))
    W0 = rng.uniform(0.15, 5.0, (rows * cols, n_features))
    orders = np.stack([rng.permutation(n) for _ in range(epochs)])
    alphas = np.array([1.0, 0.7, 0.5, 0.2, 0.05])
    if neighbourhood == "bubble":
        radii = np.array([9.0, 3.0, 2.0, 1.0, 0.0])  # wider than the map, then shrinking
    else:
        radii = np.array([4.0, 2.2, 1.1, 0.4, 0.0])
    expected = reference_train(W0, X, orders, alphas, radii, rows, cols, toroidal, neighbourhood)
    got = kernel_train(W0, X, orders, alphas, radii, rows, cols, toroidal, neighbourhood)
    np.testing.assert_allclose(got, expected, rtol=0, atol=1e-9)
    assert not np.allclose(got, W0)  # training moved the weights


def test_kernel_breaks_ties_towards_lowest_unit() -> None:
    # Every unit starts equal: unit 0 must win, and only its radius-0 neighbourhood moves.
    W0 = np.ones((9, 2))
    got = kernel_train(W0, np.array([[3.0, 3.0]]), np.array([[0]]), np.array([0.5]),
                       np.array([0.0]), 3, 3, True, "bubble")  # fmt: skip
    assert got[0].tolist() == [2.0, 2.0]
    assert np.all(got[1:] == 1.0)


def test_kernel_bubble_wraps_around_the_torus() -> None:
    # A 5x5 torus, BMU at unit 0 (corner), radius 1: the 3x3 square wraps to rows/cols 4.
    W0 = np.full((25, 1), 10.0)
    W0[0] = 0.0
    got = kernel_train(W0, np.array([[1.0]]), np.array([[0]]), np.array([1.0]), np.array([1.0]),
                       5, 5, True, "bubble")  # fmt: skip
    moved = np.flatnonzero(got[:, 0] == 1.0).tolist()
    assert moved == [0, 1, 4, 5, 6, 9, 20, 21, 24]
    flat = kernel_train(W0, np.array([[1.0]]), np.array([[0]]), np.array([1.0]),
                        np.array([1.0]), 5, 5, False, "bubble")  # fmt: skip
    assert np.flatnonzero(flat[:, 0] == 1.0).tolist() == [0, 1, 5, 6]


def test_zero_learning_rate_leaves_weights() -> None:
    rng = np.random.default_rng(3)
    W0 = rng.normal(size=(12, 3))
    X = rng.normal(size=(10, 3))
    got = kernel_train(W0, X, np.arange(10)[None], np.array([0.0]), np.array([5.0]), 3, 4, True,
                       "bubble")  # fmt: skip
    assert np.array_equal(got, W0)


# ------------------------------------------------------------------- fit: the random-draw protocol


@pytest.mark.parametrize("init", ["samples", "uniform"])
@pytest.mark.parametrize("neighbourhood", ["bubble", "gaussian"])
def test_fit_follows_documented_random_protocol(init: str, neighbourhood: str) -> None:
    X = sonar_like(60, np.random.default_rng(11))
    som = SelfOrganisingMap(
        rows=5, cols=6, epochs=6, radius_start=3, radius_end=1, learning_rate_step=0.15,
        neighbourhood=neighbourhood, init=init, random_state=42,  # type: ignore[arg-type]
    )  # fmt: skip
    som.fit(X)
    rng = np.random.default_rng(42)
    if init == "samples":
        W0 = X[rng.choice(60, size=30, replace=False)]
    else:
        W0 = rng.uniform(X.min(axis=0), X.max(axis=0), size=(30, 16))
    orders = np.stack([rng.permutation(60) for _ in range(6)])
    alphas, radii = som.training_schedule()
    expected = reference_train(W0, X, orders, alphas, radii, 5, 6, True, neighbourhood)
    np.testing.assert_allclose(som.weights_, expected, rtol=0, atol=1e-9)


def test_samples_init_with_fewer_samples_than_units_draws_with_replacement() -> None:
    X = sonar_like(5, np.random.default_rng(0))
    som = SelfOrganisingMap(rows=3, cols=3, epochs=1, learning_rate_start=1e-12,
                            random_state=7).fit(X)  # fmt: skip
    # with a vanishing learning rate the weights are (almost) the drawn samples themselves
    idx = np.random.default_rng(7).choice(5, size=9, replace=True)
    np.testing.assert_allclose(som.weights_, X[idx], atol=1e-9)


def test_determinism_and_seeding() -> None:
    X = sonar_like(80, np.random.default_rng(2))
    kw: dict[str, Any] = dict(rows=6, cols=6, epochs=4, radius_start=3, learning_rate_step=0.25)
    a = SelfOrganisingMap(**kw, random_state=5).fit(X).weights_
    b = SelfOrganisingMap(**kw, random_state=5).fit(X).weights_
    c = SelfOrganisingMap(**kw, random_state=np.random.default_rng(5)).fit(X).weights_
    d = SelfOrganisingMap(**kw, random_state=6).fit(X).weights_
    assert np.array_equal(a, b) and np.array_equal(a, c)
    assert not np.array_equal(a, d)
    # refitting the same estimator with an int seed gives the same map again
    som = SelfOrganisingMap(**kw, random_state=5)
    assert np.array_equal(som.fit(X).weights_, som.fit(X).weights_)


def test_large_order_arrays_are_drawn_in_chunks(monkeypatch: pytest.MonkeyPatch) -> None:
    import subsymbolic.perception.som as som_module

    X = sonar_like(40, np.random.default_rng(4))
    kw: dict[str, Any] = dict(
        rows=4, cols=4, epochs=7, radius_start=2, learning_rate_step=0.1, random_state=3
    )
    whole = SelfOrganisingMap(**kw).fit(X).weights_
    monkeypatch.setattr(som_module, "_MAX_ORDER_ENTRIES", 90)  # two epochs per chunk
    chunked = SelfOrganisingMap(**kw).fit(X).weights_
    assert np.array_equal(whole, chunked)


def test_from_config() -> None:
    cfg = SomConfig(rows=4, cols=9, epochs=3, neighbourhood="gaussian", toroidal=False)
    som = SelfOrganisingMap.from_config(cfg, random_state=1)
    params = som.get_params()
    assert params["rows"] == 4 and params["cols"] == 9 and params["epochs"] == 3
    assert params["neighbourhood"] == "gaussian" and params["toroidal"] is False
    assert params["random_state"] == 1
    default = SelfOrganisingMap.from_config(SomConfig()).get_params()
    assert {k: v for k, v in default.items() if k != "random_state"} == {
        k: v for k, v in SelfOrganisingMap().get_params().items() if k != "random_state"
    }


def test_training_organises_the_map() -> None:
    # A 2-D manifold (uniform square) on a flat 8x8 map: trained, the map is a good, ordered fit.
    rng = np.random.default_rng(0)
    X = rng.uniform(0.0, 1.0, (600, 2))
    som = SelfOrganisingMap(rows=8, cols=8, epochs=20, radius_start=4, radius_end=1,
                            learning_rate_start=0.5, learning_rate_step=0.024, toroidal=False,
                            random_state=0).fit(X)  # fmt: skip
    assert som.quantisation_error_ < 0.07  # an ideal 8x8 lattice of cells gives ~0.048
    assert som.topographic_error(X) < 0.05
    # ordered: each grid axis follows one data axis (up to the map's symmetries)
    rows, cols = som.unit_coords(np.arange(64))
    corr = np.corrcoef(np.vstack([rows, cols, som.weights_.T]))[:2, 2:]
    assert np.all(np.max(np.abs(corr), axis=1) > 0.9)
    assert np.argmax(np.abs(corr[0])) != np.argmax(np.abs(corr[1]))
