"""MiniSom as an independent oracle (on flat maps, which is all MiniSom has)."""

from __future__ import annotations

import warnings

import numpy as np
import pytest
from som_reference import sonar_like

from subsymbolic.perception import SelfOrganisingMap
from subsymbolic.perception import _som_kernels as kernels

minisom = pytest.importorskip("minisom")


@pytest.mark.parametrize("neighbourhood", ["bubble", "gaussian"])
def test_training_matches_minisom_update_rule(neighbourhood: str) -> None:
    """Same initial weights and sample order: MiniSom's own update() gives the same map.

    MiniSom's bubble is square (|dr| < sigma and |dc| < sigma), its Gaussian the product of two
    axis Gaussians, both on a flat grid. Driving ``update(x, winner(x), t=epoch, max_iteration=T)``
    with ``linear_decay_to_one`` and a chosen ``T`` reproduces our linear radius exactly
    (bubble: sigma = radius + 0.5), and a callable decay function our learning rate.
    """
    rows, cols, n_features, n, epochs = 6, 8, 4, 60, 6
    rng = np.random.default_rng(0)
    X = rng.uniform(0.0, 1.0, (n, n_features))
    r0, r1 = 4.0, 0.6
    som = SelfOrganisingMap(
        rows=rows,
        cols=cols,
        epochs=epochs,
        radius_start=r0,
        radius_end=r1,
        learning_rate_start=0.9,
        learning_rate_step=0.15,
        neighbourhood=neighbourhood,  # type: ignore[arg-type]
        toroidal=False,
    )
    alphas, radii = som.training_schedule()
    sigma0 = r0 + 0.5 if neighbourhood == "bubble" else r0
    T = (epochs - 1) * (sigma0 - 1.0) / (r0 - r1)
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")  # MiniSom warns about a non-integer bubble sigma
        ms = minisom.MiniSom(
            rows,
            cols,
            n_features,
            sigma=sigma0,
            learning_rate=1.0,
            decay_function=lambda lr, t, max_iter: alphas[t],
            neighborhood_function=neighbourhood,
            sigma_decay_function="linear_decay_to_one",
            random_seed=1,
        )
    W0 = ms.get_weights().reshape(-1, n_features).copy()  # MiniSom's own (distinct) random init
    orders = np.stack([rng.permutation(n) for _ in range(epochs)])
    for e in range(epochs):
        for s in orders[e]:
            ms.update(X[s], ms.winner(X[s]), e, T)
    wt = np.ascontiguousarray(W0.T)
    kernels.train_online(wt, X, orders, alphas, radii, rows, cols, False,
                         neighbourhood == "gaussian")  # fmt: skip
    np.testing.assert_allclose(wt.T, ms.get_weights().reshape(-1, n_features), atol=1e-9)


@pytest.fixture(scope="module")
def trained_minisom() -> tuple[object, np.ndarray, SelfOrganisingMap]:
    X = sonar_like(400, np.random.default_rng(8))
    ms = minisom.MiniSom(9, 7, 16, sigma=2.0, learning_rate=0.5, random_seed=3)
    ms.train(X, 2000, random_order=True)
    som = SelfOrganisingMap.from_arrays(
        {"weights": ms.get_weights().reshape(-1, 16), "grid_shape": [9, 7], "toroidal": False}
    )
    return ms, X, som


def test_bmu_agrees_with_minisom_winner(trained_minisom: tuple) -> None:
    ms, X, som = trained_minisom
    winners = np.array([np.ravel_multi_index(ms.winner(x), (9, 7)) for x in X])
    assert np.array_equal(som.bmu(X), winners)
    assert som.bmu(X[5]) == winners[5]


def test_errors_agree_with_minisom(trained_minisom: tuple) -> None:
    ms, X, som = trained_minisom
    assert som.quantisation_error(X) == pytest.approx(ms.quantization_error(X), rel=1e-9)
    # MiniSom's rectangular topographic error: best two units farther apart than sqrt(2),
    # i.e. not 8-neighbours on the flat grid, the same as ours on a non-toroidal map
    assert som.topographic_error(X) == pytest.approx(ms.topographic_error(X), abs=1e-12)


def test_u_matrix_agrees_with_minisom_distance_map(trained_minisom: tuple) -> None:
    ms, _, som = trained_minisom
    u = som.u_matrix()
    np.testing.assert_allclose(u / u.max(), ms.distance_map(scaling="mean"), rtol=1e-9)
