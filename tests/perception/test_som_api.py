"""The SOM's estimator interface: fitted attributes, input validation, parameter validation."""

from __future__ import annotations

from typing import Any

import numpy as np
import pytest
from som_reference import sonar_like

from subsymbolic.config import SomConfig
from subsymbolic.errors import InputError
from subsymbolic.perception import NotFittedError, SelfOrganisingMap


@pytest.fixture(scope="module")
def data() -> np.ndarray:
    return sonar_like(150, np.random.default_rng(21))


@pytest.fixture(scope="module")
def fitted(data: np.ndarray) -> SelfOrganisingMap:
    return SelfOrganisingMap(rows=7, cols=5, epochs=5, radius_start=3, learning_rate_step=0.2,
                             random_state=0).fit(data)  # fmt: skip


def test_fitted_attributes(fitted: SelfOrganisingMap, data: np.ndarray) -> None:
    assert fitted.weights_.shape == (35, 16) and fitted.weights_.dtype == np.float64
    assert np.all(np.isfinite(fitted.weights_))
    assert fitted.n_features_in_ == 16
    assert fitted.n_units == 35
    assert fitted.quantisation_error_ == pytest.approx(fitted.quantisation_error(data))
    assert fitted.quantisation_error_ > 0
    assert 0.0 <= fitted.topographic_error(data) <= 1.0
    u = fitted.u_matrix()
    assert u.shape == (7, 5) and np.all(u >= 0) and np.all(np.isfinite(u))
    bmus = np.asarray(fitted.bmu(data))
    assert bmus.shape == (150,) and bmus.min() >= 0 and bmus.max() < 35
    two = np.asarray(fitted.bmu2(data))
    assert two.shape == (150, 2) and np.array_equal(two[:, 0], bmus)
    assert np.all(two[:, 0] != two[:, 1])


def test_inputs_of_other_types_are_accepted(fitted: SelfOrganisingMap, data: np.ndarray) -> None:
    assert fitted.bmu(data[0].tolist()) == fitted.bmu(data[0])
    assert np.array_equal(
        fitted.bmu(data.astype(np.float32)), fitted.bmu(data.astype(np.float32).astype(float))
    )
    ints = np.ones((3, 16), dtype=np.int32)
    assert np.array_equal(fitted.bmu(ints), fitted.bmu(np.ones((3, 16))))
    fortran = np.asfortranarray(data)
    assert np.array_equal(fitted.bmu(fortran), fitted.bmu(data))


def test_one_vector_is_the_batch_unit_and_still_checked(
    fitted: SelfOrganisingMap, data: np.ndarray
) -> None:
    """bmu of one float64 vector (the agent's call at every step, which takes a shorter way)
    is the unit the batch gives it, as an int; what the longer way refuses is still refused."""
    batch = np.asarray(fitted.bmu(data))
    for i, row in enumerate(data[:40]):
        unit = fitted.bmu(np.ascontiguousarray(row))
        assert type(unit) is int and unit == batch[i]
        assert fitted.bmu(data[: i + 1, 0:16][-1]) == unit  # a view into the batch
    strided = np.ascontiguousarray(np.repeat(data[:5], 2, axis=1))[:, ::2]
    assert np.array_equal([fitted.bmu(r) for r in strided], batch[:5])  # not contiguous
    for bad, match in ((np.full(16, np.inf), "NaN or infinite"), (np.ones(15), "features"),
                       (np.r_[np.ones(15), np.nan], "NaN")):
        with pytest.raises(InputError, match=match):
            fitted.bmu(bad)
    huge = np.full(16, 1e200)  # finite, but its distances overflow: the longer way answers
    assert fitted.bmu(huge) == int(np.asarray(fitted.bmu(huge[None, :]))[0])


def test_replaced_weights_are_used(data: np.ndarray) -> None:
    som = SelfOrganisingMap(rows=2, cols=2, epochs=1, random_state=0).fit(data)
    som.weights_ = np.stack([data[3], data[9], data[4], data[1]])
    assert som.bmu(data[9]) == 1
    som.weights_ = np.stack([data[3], data[9], data[4], data[1]]).astype(np.float32)
    assert som.bmu(data[4]) == 2  # weights of another type, not the kernels' layout


@pytest.mark.parametrize(
    "bad",
    [
        np.ones(16),  # 1-D
        np.ones((2, 3, 16)),  # 3-D
        np.empty((0, 16)),  # no sample
        np.empty((5, 0)),  # no feature
        np.array([[1.0, np.nan]]),
        np.array([[1.0, np.inf]]),
        np.array([["a", "b"]]),
        np.array([[1 + 2j, 3.0]]),
        np.array([[True, False]]),
        [[1.0, 2.0], [3.0]],  # ragged
        "not data",
        None,
    ],
)
def test_fit_rejects_bad_data(bad: Any) -> None:
    with pytest.raises(InputError):
        SelfOrganisingMap(rows=2, cols=2, epochs=1).fit(bad)


@pytest.mark.parametrize(
    "params",
    [
        {"rows": 0},
        {"cols": -3},
        {"rows": 2.5},
        {"rows": True},
        {"epochs": 0},
        {"epochs": 1.0},
        {"learning_rate_start": 0.0},
        {"learning_rate_start": float("nan")},
        {"learning_rate_step": -0.1},
        {"radius_start": -1.0},
        {"radius_end": float("inf")},
        {"radius_end": "1"},
        {"neighbourhood": "mexican_hat"},
        {"init": "pca"},
        {"toroidal": "yes"},
    ],
)
def test_fit_rejects_bad_parameters(params: dict[str, Any], data: np.ndarray) -> None:
    with pytest.raises(InputError):
        SelfOrganisingMap(**{"rows": 2, "cols": 2, "epochs": 1, **params}).fit(data)


def test_methods_validate_their_inputs(fitted: SelfOrganisingMap) -> None:
    for method in (fitted.bmu, fitted.bmu2, fitted.quantisation_error, fitted.topographic_error):
        with pytest.raises(InputError, match="features"):
            method(np.ones(15))
        with pytest.raises(InputError, match="features"):
            method(np.ones((2, 17)))
        with pytest.raises(InputError, match="NaN"):
            method(np.full(16, np.nan))
        with pytest.raises(InputError):
            method(np.ones((1, 1, 16)))
    with pytest.raises(InputError):
        fitted.quantisation_error(np.empty((0, 16)))
    with pytest.raises(InputError):
        fitted.grid_distance(0, 35)


def test_unfitted_map_refuses_but_knows_its_grid() -> None:
    som = SelfOrganisingMap(rows=4, cols=4)
    for call in (lambda: som.bmu(np.ones(16)), lambda: som.bmu2(np.ones(16)), som.u_matrix,
                 som.to_arrays, lambda: som.quantisation_error(np.ones((1, 16))),
                 lambda: som.topographic_error(np.ones((2, 16)))):  # fmt: skip
        with pytest.raises(NotFittedError, match="not fitted"):
            call()
    assert som.grid_distance(0, 15) == 1
    assert len(som.neighbourhood(5, 1)) == 9


def test_repr_and_params() -> None:
    som = SelfOrganisingMap(rows=3, neighbourhood="gaussian", random_state=4)
    assert "rows=3" in repr(som) and "neighbourhood='gaussian'" in repr(som)
    assert SelfOrganisingMap(**som.get_params()).get_params() == som.get_params()
    assert som.neighbourhood_function == "gaussian"


def test_constructor_parameters_are_the_config_fields_with_its_defaults() -> None:
    import inspect

    sig = inspect.signature(SelfOrganisingMap)
    assert list(sig.parameters) == [*SomConfig.model_fields, "random_state"]
    defaults = {k: p.default for k, p in sig.parameters.items() if k != "random_state"}
    assert defaults == SomConfig().model_dump()
    cfg = SomConfig(rows=4, cols=9, epochs=3, neighbourhood="gaussian", toroidal=False)
    som = SelfOrganisingMap.from_config(cfg, random_state=3)
    assert som.get_params() == {**cfg.model_dump(), "random_state": 3}


def test_set_params_is_symmetric_with_get_params(data: np.ndarray) -> None:
    som = SelfOrganisingMap(rows=3, cols=3, epochs=2, random_state=0)
    params = {**som.get_params(), "rows": 4, "neighbourhood": "gaussian", "init": "uniform"}
    assert som.set_params(**params) is som
    assert som.get_params() == params
    assert som.neighbourhood_function == "gaussian"  # the attribute behind ``neighbourhood``
    assert callable(som.neighbourhood) and len(som.neighbourhood(0, 1)) == 9  # still the method
    # set_params then fit gives the same map as constructing with those parameters
    same = SelfOrganisingMap(**params).fit(data)
    assert np.array_equal(som.fit(data).weights_, same.weights_)
    assert som.set_params() is som and som.get_params() == params


def test_set_params_refuses_unknown_names_and_sets_nothing() -> None:
    som = SelfOrganisingMap(rows=3)
    with pytest.raises(InputError, match=r"'neighbourhood_function'.*valid parameters: rows"):
        som.set_params(rows=5, neighbourhood_function="gaussian")
    assert som.rows == 3 and som.get_params()["neighbourhood"] == "bubble"
    with pytest.raises(InputError, match="'weights_'"):
        som.set_params(weights_=np.ones((9, 16)))


def test_set_params_values_are_checked_when_used(data: np.ndarray) -> None:
    som = SelfOrganisingMap(rows=3, cols=3, epochs=1).set_params(neighbourhood="hexagonal")
    with pytest.raises(InputError, match="neighbourhood must be one of"):
        som.fit(data)
