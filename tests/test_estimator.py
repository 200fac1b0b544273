"""The estimator base: parameters are the constructor's arguments (scikit-learn's conventions)."""

from __future__ import annotations

from typing import Any, ClassVar

import pytest

from subsymbolic.errors import InputError
from subsymbolic.estimator import Estimator
from subsymbolic.perception import SelfOrganisingMap
from subsymbolic.planning import NeighbourhoodPlanner, OriginalPlanner, Planner, RbfPlanner
from subsymbolic.planning.counted import CountedKnownPlanner, CountedPlanner, UncountedPlanner
from subsymbolic.prediction import PerceptionPredictor, RBFNetwork


class Inner(Estimator):
    def __init__(self, width: int = 3, depth: int = 1) -> None:
        self.width = width
        self.depth = depth


class Outer(Estimator):
    _param_attributes: ClassVar[dict[str, str]] = {"shape": "shape_name"}

    def __init__(self, inner: Any = None, shape: str = "round", *args: Any, **kw: Any) -> None:
        self.inner = inner
        self.shape_name = shape

    def shape(self) -> str:  # a method with the parameter's name
        return self.shape_name


def test_parameters_are_the_constructors_arguments_without_varargs() -> None:
    assert Inner.param_names() == ("width", "depth")
    assert Outer.param_names() == ("inner", "shape")
    assert Estimator.param_names() == ()
    assert Estimator().get_params() == {} and Estimator().set_params() is not None


def test_get_params_reads_the_attributes_and_deep_lists_nested_estimators() -> None:
    outer = Outer(Inner(5), shape="square")
    assert outer.get_params() == {"inner": outer.inner, "shape": "square"}
    assert outer.get_params(deep=True) == {
        "inner__width": 5, "inner__depth": 1, "inner": outer.inner, "shape": "square",
    }
    assert Outer(7).get_params(deep=True) == {"inner": 7, "shape": "round"}


def test_set_params_sets_by_name_nested_too_and_returns_self() -> None:
    inner = Inner()
    outer = Outer(inner)
    assert outer.set_params(shape="oval", inner__depth=4) is outer
    assert outer.shape() == "oval" and inner.depth == 4 and inner.width == 3
    replacement = Inner(9)
    outer.set_params(inner=replacement, inner__width=2)  # the new inner gets the nested value
    assert outer.inner is replacement and replacement.width == 2 and inner.width == 3


@pytest.mark.parametrize(
    ("params", "match"),
    [
        ({"colour": "red"}, r"invalid parameter 'colour' for Outer; valid parameters: inner, "),
        ({"shape_name": "x", "args": 1}, r"invalid parameters 'shape_name', 'args'"),
        ({"inner__height": 2}, r"'inner__height' for Outer; valid parameters of inner: width"),
        ({"shape__x": 1}, r"parameter 'shape' of Outer is not an estimator"),
    ],
)
def test_set_params_refuses_unknown_names_and_sets_nothing(
    params: dict[str, Any], match: str
) -> None:
    outer = Outer(Inner(), shape="round")
    with pytest.raises(InputError, match=match):
        outer.set_params(shape="oval", inner__width=8, **params)
    assert outer.shape_name == "round" and outer.inner.width == 3


def test_a_parameter_not_stored_is_a_clear_programming_error() -> None:
    class Forgetful(Estimator):
        def __init__(self, size: int = 1) -> None:
            self.n = size

    with pytest.raises(AttributeError, match="keeps no attribute 'size' for its parameter"):
        Forgetful().get_params()


def test_every_estimator_of_the_package_is_one() -> None:
    for cls in (
        SelfOrganisingMap, RBFNetwork, PerceptionPredictor, Planner, OriginalPlanner,
        NeighbourhoodPlanner, RbfPlanner, CountedPlanner, CountedKnownPlanner, UncountedPlanner,
    ):
        assert issubclass(cls, Estimator), cls
