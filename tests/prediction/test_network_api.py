"""RBFNetwork as an estimator: config-named parameters, validation_fraction, unfitted use."""

from __future__ import annotations

import inspect

import numpy as np
import pytest

from subsymbolic.config import RbfConfig
from subsymbolic.errors import InputError
from subsymbolic.estimator import NotFittedError
from subsymbolic.prediction.network import CONFIG_PARAMETERS, RBFNetwork
from subsymbolic.prediction.predictor import PerceptionPredictor
from subsymbolic.prediction.rbf_math import validation_split


def _data(n: int = 60) -> tuple[np.ndarray, np.ndarray]:
    rng = np.random.default_rng(0)
    X = rng.uniform(0, 1, (n, 2))
    return X, np.sin(3 * X)


def test_training_parameters_are_the_config_fields_with_its_defaults() -> None:
    params = inspect.signature(RBFNetwork.__init__).parameters
    own = {"self", "n_hidden", "ridge", "training_curve", "random_state"}
    assert set(CONFIG_PARAMETERS) == set(params) - own
    assert set(CONFIG_PARAMETERS) <= set(RbfConfig.model_fields)
    paper = RbfConfig()
    for name in CONFIG_PARAMETERS:
        assert params[name].default == getattr(paper, name), name


def test_from_config_passes_every_config_field() -> None:
    cfg = RbfConfig(
        validation_fraction=0.25, competitive_iterations=7, eta_c_start=0.2, eta_c_step=0.01,
        sigma_factor=0.7, weight_init=0.0, eta_o=0.05, stop_rising=3, stop_patience=9,
        max_iterations=11, solver="lstsq", bias=True,
    )
    net = RBFNetwork.from_config(5, cfg, random_state=4)
    for name in CONFIG_PARAMETERS:
        assert getattr(net, name) == getattr(cfg, name), name
    assert net.n_hidden == 5 and net.random_state == 4


def test_validation_fraction_holds_out_part_of_the_data() -> None:
    X, Y = _data(60)
    net = RBFNetwork(5, validation_fraction=0.25, max_iterations=30, random_state=1).fit(X, Y)
    # the split is the first thing drawn from the network's Generator
    train, val = validation_split(60, 0.25, np.random.default_rng(1))
    assert (len(train), len(val)) == (45, 15)
    explicit = RBFNetwork(5, max_iterations=30, random_state=np.random.default_rng(1))
    rng = explicit.random_state
    assert isinstance(rng, np.random.Generator)
    rng.permutation(60)  # what the split consumed
    explicit.fit(X[train], Y[train], X[val], Y[val])
    np.testing.assert_array_equal(net.weights_, explicit.weights_)
    np.testing.assert_array_equal(net.history_["val_rms"], explicit.history_["val_rms"])


def test_validation_split_is_a_partition() -> None:
    for n, fraction in ((10, 0.1), (7, 0.5), (200, 0.1)):
        train, val = validation_split(n, fraction, np.random.default_rng(n))
        assert len(val) == int(np.floor(fraction * n + 0.5))
        assert sorted([*train.tolist(), *val.tolist()]) == list(range(n))


@pytest.mark.parametrize(
    ("kwargs", "match"),
    [
        ({"validation_fraction": 0.0}, "validation_fraction"),
        ({"validation_fraction": 1.0}, "validation_fraction must be below 1"),
        ({"validation_fraction": 0.01}, "leaves 0 validation"),
    ],
)
def test_bad_validation_fraction(kwargs: dict[str, float], match: str) -> None:
    X, Y = _data(20)
    with pytest.raises(InputError, match=match):
        RBFNetwork(3, **kwargs).fit(X, Y)


def test_validation_inputs_come_together() -> None:
    X, Y = _data(20)
    with pytest.raises(InputError, match="both X_val and Y_val"):
        RBFNetwork(3).fit(X, Y, X_val=X)


def test_unfitted_estimators_raise_not_fitted_error() -> None:
    X, _ = _data(5)
    for call in (
        lambda: RBFNetwork(3).predict(X),
        lambda: RBFNetwork(3).to_arrays(),
        lambda: PerceptionPredictor().predict(0, X),
        lambda: PerceptionPredictor().report(),
    ):
        with pytest.raises(NotFittedError, match="not fitted yet"):
            call()
    assert not issubclass(NotFittedError, InputError)  # a programming error, not user input


def test_get_and_set_params_follow_scikit_learn() -> None:
    X, Y = _data()
    net = RBFNetwork(6, eta_o=0.05, solver="lstsq", ridge=0.1, random_state=3)
    params = net.get_params()
    assert list(params) == [n for n in inspect.signature(RBFNetwork).parameters]
    assert params["n_hidden"] == 6 and params["ridge"] == 0.1 and params["random_state"] == 3
    twin = RBFNetwork(**params)  # an unfitted copy: fits to the same weights
    np.testing.assert_array_equal(twin.fit(X, Y).weights_, net.fit(X, Y).weights_)
    fitted_weights = net.weights_
    assert net.set_params(n_hidden=9, solver="delta") is net
    assert net.n_hidden == 9 and net.weights_ is fitted_weights  # learned state stays till refit
    assert net.fit(X, Y).centres_.shape == (9, 2)
    with pytest.raises(InputError, match="invalid parameter 'hidden' for RBFNetwork"):
        net.set_params(hidden=3)
    with pytest.raises(InputError, match="solver must be one of"):  # checked when used
        net.set_params(solver="adam").fit(X, Y)


def test_the_predictor_params_round_trip() -> None:
    cfg = RbfConfig(hidden_forward=4, hidden_backward=4, hidden_left=3, hidden_right=3)
    pp = PerceptionPredictor(cfg, random_state=7, n_jobs=1)
    assert pp.get_params() == {
        "config": cfg, "random_state": 7, "n_jobs": 1, "training_curve": True
    }
    assert PerceptionPredictor(**pp.get_params()).get_params() == pp.get_params()
    assert pp.set_params(n_jobs=2).n_jobs == 2
    with pytest.raises(InputError, match="invalid parameter 'networks_' for PerceptionPredictor"):
        pp.set_params(networks_=[])
