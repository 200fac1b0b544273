"""What every estimator of the package shares (scikit-learn's conventions).

:class:`NotFittedError` is what a fitted-only method of an unfitted estimator raises (the SOM
today; the RBF classes still raise :class:`~subsymbolic.errors.InputError`, see issue 12). It is a
programming error, not bad user input, so it does not derive from ``InputError`` (which the CLI
turns into exit code 2); like scikit-learn's it is both a ``ValueError`` and an
``AttributeError``.
"""

from __future__ import annotations

from typing import Any

from subsymbolic.errors import SubsymbolicError

__all__ = ["NotFittedError", "check_is_fitted"]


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
