"""The paper-sized map (2823 x 16 sonar-like data, 30 x 30 torus): kernel against NumPy reference.

The two must agree exactly (to floating-point rounding), not statistically.

The plain NumPy reference needs about 0.3 s of CPU per epoch at this size, so the comparison runs
10 epochs of the paper's kind of schedule (alpha from 1 down by 1/epochs, radius 15 -> 1) on the
full-size data and map, instead of 50.
"""

from __future__ import annotations

import numpy as np
import pytest
from som_reference import reference_train, sonar_like

from subsymbolic.perception import SelfOrganisingMap


@pytest.mark.slow
def test_paper_sized_map_matches_reference_exactly() -> None:
    X = sonar_like(2823, np.random.default_rng(2003))
    assert X.min() >= 0.15 and X.max() <= 5.0
    epochs = 10
    som = SelfOrganisingMap(epochs=epochs, learning_rate_step=1.0 / epochs, random_state=17)
    som.fit(X)
    # Rebuild the same initial weights and sample orders (documented draw order) for the reference.
    rng = np.random.default_rng(17)
    W0 = X[rng.choice(len(X), size=900, replace=False)]
    orders = np.stack([rng.permutation(len(X)) for _ in range(epochs)])
    alphas, radii = som.training_schedule()
    assert radii[0] == 15 and radii[-1] == 1 and alphas[-1] == pytest.approx(0.1)
    W_ref = reference_train(W0, X, orders, alphas, radii, 30, 30, True, "bubble")
    # Same initial weights, orders and schedule: kernel and reference agree to rounding (the
    # update order is the same; measured difference 0.0).
    np.testing.assert_allclose(som.weights_, W_ref, rtol=0, atol=1e-9)
    ref = SelfOrganisingMap.from_arrays({"weights": W_ref, "grid_shape": [30, 30]})
    assert som.quantisation_error(X) == pytest.approx(ref.quantisation_error(X), abs=1e-9)
    assert som.topographic_error(X) == ref.topographic_error(X)
    # training orders the map (the initial weights, random samples, have no topology at all)
    init = SelfOrganisingMap.from_arrays({"weights": W0, "grid_shape": [30, 30]})
    assert som.topographic_error(X) < 0.1 < 0.5 < init.topographic_error(X)
    assert len(np.unique(som.bmu(X))) > 300  # and spreads the perceptions over many units
