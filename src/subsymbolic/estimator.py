"""What every estimator of the package shares (scikit-learn's conventions).

* :class:`Estimator` -- the base of the map, the RBF network, the perception predictor and the
  planners: the parameters are the constructor's arguments, stored under the same names, read by
  :meth:`~Estimator.get_params` and set by :meth:`~Estimator.set_params`.
* :class:`NotFittedError` -- what a fitted-only method of an unfitted estimator raises
  (:func:`check_is_fitted`). It is a programming error, not bad user input, so it does not
  derive from :class:`~subsymbolic.errors.InputError` (which the CLI turns into exit code 2);
  like scikit-learn's it is both a ``ValueError`` and an ``AttributeError``.
"""

from __future__ import annotations

import inspect
from collections.abc import Mapping
from types import MappingProxyType
from typing import Any, ClassVar, Self

from subsymbolic.errors import InputError, SubsymbolicError

__all__ = ["Estimator", "NotFittedError", "check_is_fitted"]


class Estimator:
    """Parameters as scikit-learn has them: the constructor's arguments, by their own names.

    A subclass stores every argument of its ``__init__`` as an attribute of the same name (or
    of the name :attr:`_param_attributes` gives, where the parameter's name is a method's) and
    keeps what it learns in trailing-underscore attributes. Then
    ``type(e)(**e.get_params())`` is an unfitted copy of ``e``, and ``e.set_params(**p)``
    changes parameters by name.

    Examples
    --------
    >>> class Scaler(Estimator):
    ...     def __init__(self, factor: float = 2.0, offset: float = 0.0) -> None:
    ...         self.factor = factor
    ...         self.offset = offset
    >>> s = Scaler(3.0)
    >>> s.get_params()
    {'factor': 3.0, 'offset': 0.0}
    >>> s.set_params(offset=1.0) is s, s.offset
    (True, 1.0)
    >>> Scaler(**s.get_params()).get_params() == s.get_params()
    True
    >>> s.set_params(scale=1.0)
    Traceback (most recent call last):
    ...
    subsymbolic.errors.InputError: invalid parameter 'scale' for Scaler; valid parameters: factor, offset
    """  # noqa: E501

    #: Parameters stored under another attribute name (a parameter named like a method).
    _param_attributes: ClassVar[Mapping[str, str]] = MappingProxyType({})

    @classmethod
    def param_names(cls) -> tuple[str, ...]:
        """The constructor's parameter names, in order (``*args`` and ``**kwargs`` left out).

        Examples
        --------
        >>> Estimator.param_names()
        ()
        """
        init = cls.__init__
        if init is object.__init__:
            return ()
        skip = (inspect.Parameter.VAR_POSITIONAL, inspect.Parameter.VAR_KEYWORD)
        params = list(inspect.signature(init).parameters.values())[1:]  # without self
        return tuple(p.name for p in params if p.kind not in skip)

    def get_params(self, deep: bool = False) -> dict[str, Any]:
        """The constructor's parameters and their values (scikit-learn semantics).

        Parameters
        ----------
        deep
            Also list the parameters of parameter values that are estimators themselves (a
            planner's map), as ``<parameter>__<its parameter>``.

        Returns
        -------
        dict
            Parameter name to value, in the constructor's order.
        """
        out: dict[str, Any] = {}
        for name in self.param_names():
            attribute = self._param_attributes.get(name, name)
            try:
                value = getattr(self, attribute)
            except AttributeError:
                raise AttributeError(
                    f"{type(self).__name__} keeps no attribute {attribute!r} for its parameter "
                    f"{name!r}: an Estimator stores every constructor argument"
                ) from None
            if deep and isinstance(value, Estimator):
                out.update((f"{name}__{k}", v) for k, v in value.get_params(deep=True).items())
            out[name] = value
        return out

    def set_params(self, **params: Any) -> Self:
        """Set parameters by name (scikit-learn semantics) and return ``self``.

        Every name is checked before anything is set; ``<parameter>__<its parameter>`` sets a
        parameter of an estimator-valued parameter. Values are checked as the constructor or
        the method that uses them checks them. Learned attributes stay as they are, as in
        scikit-learn (fit again to update them), except where a subclass builds its state in
        the constructor (the planners: built anew with the new parameters).

        Raises
        ------
        InputError
            A name that is not a parameter (the message lists the parameters).
        """
        names = self.param_names()
        own: dict[str, Any] = {}
        nested: dict[str, dict[str, Any]] = {}
        unknown: list[str] = []
        for key, value in params.items():
            name, sep, sub = key.partition("__")
            if name not in names:
                unknown.append(key)
            elif sep:
                nested.setdefault(name, {})[sub] = value
            else:
                own[name] = value
        if unknown:
            plural = "s" if len(unknown) > 1 else ""
            raise InputError(
                f"invalid parameter{plural} {', '.join(map(repr, unknown))} for "
                f"{type(self).__name__}; valid parameters: {', '.join(names) or '(none)'}"
            )
        current = self.get_params()
        for name, sub_params in nested.items():
            inner = own.get(name, current[name])
            if not isinstance(inner, Estimator):
                raise InputError(
                    f"parameter {name!r} of {type(self).__name__} is not an estimator: "
                    f"cannot set {', '.join(f'{name}__{k}' for k in sub_params)}"
                )
            inner_names = inner.param_names()
            bad = sorted({k.partition("__")[0] for k in sub_params} - set(inner_names))
            if bad:
                raise InputError(
                    f"invalid parameter(s) {', '.join(repr(f'{name}__{k}') for k in bad)} for "
                    f"{type(self).__name__}; valid parameters of {name}: {', '.join(inner_names)}"
                )
        for name, sub_params in nested.items():
            own.get(name, current[name]).set_params(**sub_params)
        if own or nested:
            self._set_own_params(own)
        return self

    def _set_own_params(self, params: dict[str, Any]) -> None:
        """Store checked parameters (names only of this estimator's own parameters).

        An estimator whose constructor builds state from its parameters overrides this to build
        that state anew.
        """
        for name, value in params.items():
            setattr(self, self._param_attributes.get(name, name), value)


class NotFittedError(SubsymbolicError, ValueError, AttributeError):
    """A method that needs learned attributes was called before ``fit`` (or a loader).

    Examples
    --------
    >>> issubclass(NotFittedError, ValueError) and issubclass(NotFittedError, AttributeError)
    True
    """


def check_is_fitted(estimator: Any, attribute: str, how: str = "fit()") -> Any:
    """The learned ``attribute`` of ``estimator``; :class:`NotFittedError` if it has none.

    Parameters
    ----------
    estimator
        Any object.
    attribute
        The learned attribute that exists only once fitted (e.g. ``"weights_"``).
    how
        How to fit it, for the message (e.g. ``"fit() or from_arrays()"``).

    Examples
    --------
    >>> class E:
    ...     pass
    >>> check_is_fitted(E(), "weights_")
    Traceback (most recent call last):
    ...
    subsymbolic.estimator.NotFittedError: this E is not fitted yet: call fit() first
    """
    value = getattr(estimator, attribute, None)
    if value is None:
        raise NotFittedError(f"this {type(estimator).__name__} is not fitted yet: call {how} first")
    return value
