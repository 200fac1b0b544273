"""Saving and loading a SOM as plain arrays; corrupt arrays give an InputError naming the file."""

from __future__ import annotations

from pathlib import Path
from typing import Any

import numpy as np
import pytest
from som_reference import sonar_like

from subsymbolic.errors import InputError
from subsymbolic.io import atomic_save_npz, load_npz
from subsymbolic.perception import SelfOrganisingMap


@pytest.fixture(scope="module")
def fitted() -> SelfOrganisingMap:
    X = sonar_like(120, np.random.default_rng(5))
    return SelfOrganisingMap(rows=4, cols=6, epochs=3, radius_start=2, learning_rate_step=0.3,
                             neighbourhood="gaussian", toroidal=False,
                             random_state=1).fit(X)  # fmt: skip


def test_round_trip_through_an_npz_file(fitted: SelfOrganisingMap, tmp_path: Path) -> None:
    arrays = fitted.to_arrays()
    assert all(not a.dtype.hasobject for a in arrays.values())
    path = tmp_path / "som.npz"
    atomic_save_npz(path, arrays)
    loaded = SelfOrganisingMap.from_arrays(load_npz(path), path=path)
    assert np.array_equal(loaded.weights_, fitted.weights_)
    assert loaded.quantisation_error_ == fitted.quantisation_error_
    params = {k: v for k, v in fitted.get_params().items() if k != "random_state"}
    assert {k: v for k, v in loaded.get_params().items() if k != "random_state"} == params
    X = sonar_like(30, np.random.default_rng(9))
    assert np.array_equal(loaded.bmu(X), fitted.bmu(X))
    assert loaded.topographic_error(X) == fitted.topographic_error(X)
    np.testing.assert_array_equal(loaded.u_matrix(), fitted.u_matrix())


def test_loaded_map_does_not_share_the_callers_arrays(fitted: SelfOrganisingMap) -> None:
    arrays = fitted.to_arrays()
    loaded = SelfOrganisingMap.from_arrays(arrays)
    arrays["weights"][:] = 0.0
    assert np.array_equal(loaded.weights_, fitted.weights_)
    w = np.ones((1, 3))  # a (1, n) array whose transpose is contiguous too
    one = SelfOrganisingMap.from_arrays({"weights": w, "grid_shape": [1, 1]})
    w[:] = 5.0
    assert one.weights_.tolist() == [[1.0, 1.0, 1.0]]


def test_minimal_arrays_use_defaults() -> None:
    som = SelfOrganisingMap.from_arrays({"weights": np.zeros((6, 2)), "grid_shape": [2, 3]})
    assert som.toroidal is True and som.epochs == 50 and som.neighbourhood_function == "bubble"
    assert np.isnan(som.quantisation_error_)


def corrupt(base: dict[str, np.ndarray], **changes: Any) -> dict[str, Any]:
    out: dict[str, Any] = dict(base)
    for key, value in changes.items():
        if value is None:
            out.pop(key)
        else:
            out[key] = value
    return out


CORRUPTIONS: dict[str, dict[str, Any]] = {
    "missing weights": {"weights": None},
    "missing grid_shape": {"grid_shape": None},
    "1-D weights": {"weights": np.zeros(24)},
    "3-D weights": {"weights": np.zeros((4, 6, 16))},
    "no features": {"weights": np.zeros((24, 0))},
    "nan weight": {"weights": np.full((24, 16), np.nan)},
    "inf weight": {"weights": np.full((24, 16), np.inf)},
    "string weights": {"weights": np.full((24, 16), "x")},
    "wrong unit count": {"weights": np.zeros((25, 16))},
    "grid of three": {"grid_shape": np.array([2, 3, 4])},
    "float grid": {"grid_shape": np.array([4.0, 6.0])},
    "zero grid": {"grid_shape": np.array([0, 24])},
    "negative grid": {"grid_shape": np.array([-4, -6])},
    "toroidal twice": {"toroidal": np.array([True, False])},
    "toroidal float": {"toroidal": np.array(0.5)},
    "bad neighbourhood": {"neighbourhood": np.array("mexican_hat")},
    "numeric neighbourhood": {"neighbourhood": np.array(3)},
    "float epochs": {"epochs": np.array(2.5)},
    "zero epochs": {"epochs": np.array(0)},
    "negative radius": {"radius_start": np.array(-1.0)},
    "nan learning rate": {"learning_rate_start": np.array(np.nan)},
    "negative quantisation error": {"quantisation_error": np.array(-1.0)},
    "vector quantisation error": {"quantisation_error": np.zeros(2)},
}


@pytest.mark.parametrize("name", sorted(CORRUPTIONS))
def test_corrupt_arrays_raise_input_error_with_path(fitted: SelfOrganisingMap, name: str) -> None:
    arrays = corrupt(fitted.to_arrays(), **CORRUPTIONS[name])
    with pytest.raises(InputError) as info:
        SelfOrganisingMap.from_arrays(arrays, path="models/som.npz")
    assert info.value.path == "models/som.npz"
    assert str(info.value).startswith("models/som.npz: ")


def test_corrupt_file_on_disk(fitted: SelfOrganisingMap, tmp_path: Path) -> None:
    path = tmp_path / "bad.npz"
    atomic_save_npz(path, corrupt(fitted.to_arrays(), grid_shape=np.array([5, 5])))
    with pytest.raises(InputError, match=r"bad\.npz"):
        SelfOrganisingMap.from_arrays(load_npz(path), path=path)
    with pytest.raises(InputError):
        SelfOrganisingMap.from_arrays([1, 2, 3], path=path)  # type: ignore[arg-type]
