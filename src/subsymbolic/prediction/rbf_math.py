"""The arithmetic of an RBF network, as plain functions: input checks, activations, widths,
learning-rate schedules and the validation split (paper, section 4.2).

:class:`subsymbolic.prediction.network.RBFNetwork` trains with them; they are public so tests and
studies (``benchmarks/rbf_rms_study.py``) can look inside a network.
"""

from __future__ import annotations

import math
import os
from typing import Any

import numpy as np
from scipy.spatial.distance import cdist

from subsymbolic.errors import InputError

__all__ = [
    "PHI_FLOOR",
    "as_matrix",
    "competitive_rates",
    "gaussian_activations",
    "permutations",
    "rbf_widths",
    "rms",
    "validation_split",
]


def as_matrix(
    name: str, value: Any, path: str | os.PathLike[str] | None = None, *, allow_1d: bool = False
) -> np.ndarray:
    """``value`` as a finite float64 matrix (a 1-D array becomes one row when ``allow_1d``)."""
    try:
        arr = np.asarray(value, dtype=np.float64)
    except (TypeError, ValueError):
        raise InputError(f"{name} must be an array of numbers", path) from None
    if arr.ndim == 1 and allow_1d:
        arr = arr[None, :]
    if arr.ndim != 2:
        raise InputError(f"{name} must be a 2-D array, got shape {arr.shape}", path)
    if arr.shape[0] == 0 or arr.shape[1] == 0:
        raise InputError(f"{name} must not be empty, got shape {arr.shape}", path)
    if not np.all(np.isfinite(arr)):
        bad = int(np.count_nonzero(~np.isfinite(arr)))
        raise InputError(f"{name} holds {bad} non-finite value(s) (NaN or infinity)", path)
    return arr


def rms(pred: np.ndarray, target: np.ndarray) -> float:
    """``sqrt(mean over samples and outputs of the squared error)``."""
    return float(np.sqrt(np.mean((np.asarray(pred) - np.asarray(target)) ** 2)))


#: Activations below this are set to exactly 0: their contribution to an output (< 1e-195 m for
#: weights of metres) is far below rounding, and it keeps the delta-rule arithmetic out of subnormal
#: numbers, which are two orders of magnitude slower on x86 CPUs.
PHI_FLOOR = 1e-200


def gaussian_activations(X: np.ndarray, centres: np.ndarray, sigmas: np.ndarray) -> np.ndarray:
    """Hidden-unit outputs ``phi[i, k] = exp(-||X[i] - c_k||^2 / (2 sigma_k^2))``.

    Values below :data:`PHI_FLOOR` (1e-200) are returned as 0.

    Examples
    --------
    >>> import numpy as np
    >>> gaussian_activations(np.zeros((1, 2)), np.array([[0.0, 0.0], [1.0, 0.0]]), np.ones(2))
    array([[1.        , 0.60653066]])
    """
    d2 = cdist(np.asarray(X, dtype=np.float64), centres, metric="sqeuclidean")
    phi: np.ndarray = np.exp(-d2 / (2.0 * np.square(sigmas))[None, :])
    phi[phi < PHI_FLOOR] = 0.0
    return phi


def rbf_widths(
    centres: np.ndarray, sigma_factor: float = 0.5, X: np.ndarray | None = None
) -> np.ndarray:
    """Unit widths: ``sigma_factor`` times the distance to the nearest other centre (paper: half).

    A zero distance (duplicate centres) is replaced by the smallest positive nearest-centre
    distance among all centres. If no centre has a positive distance to another (one unit, or all
    centres equal) the fallback distance is the root-mean-square distance of ``X`` to its nearest
    centre, or 1.0 if ``X`` is not given or that is zero too.

    Examples
    --------
    >>> import numpy as np
    >>> rbf_widths(np.array([[0.0, 0.0], [2.0, 0.0], [2.0, 3.0]]))
    array([1. , 1. , 1.5])
    """
    c = np.asarray(centres, dtype=np.float64)
    if len(c) > 1:
        dist = cdist(c, c)
        np.fill_diagonal(dist, np.inf)
        nearest = dist.min(axis=1)
    else:
        nearest = np.zeros(len(c))
    positive = nearest[nearest > 0]
    if positive.size:
        fallback = float(positive.min())
    else:
        fallback = 0.0
        if X is not None:
            d2 = cdist(np.asarray(X, dtype=np.float64), c, metric="sqeuclidean").min(axis=1)
            fallback = float(np.sqrt(np.mean(d2)))
        if not fallback > 0:
            fallback = 1.0
    nearest = np.where(nearest > 0, nearest, fallback)
    return sigma_factor * nearest


def competitive_rates(iterations: int, start: float, step: float) -> np.ndarray:
    """``eta_c`` of iterations 1..n: ``start - (t - 1) * step``, clipped at 0."""
    rates: np.ndarray = np.maximum(start - step * np.arange(iterations, dtype=np.float64), 0.0)
    return rates


def permutations(rng: np.random.Generator, rows: int, n: int) -> np.ndarray:
    """``rows`` independent random orders of ``range(n)``."""
    orders: np.ndarray = rng.permuted(np.tile(np.arange(n, dtype=np.int64), (rows, 1)), axis=1)
    return orders



def validation_split(
    n: int, fraction: float, rng: np.random.Generator
) -> tuple[np.ndarray, np.ndarray]:
    """Indices ``(train, validation)`` of a random split of ``range(n)``, each sorted.

    ``round(fraction * n)`` samples (halves rounded up) go to validation; one permutation is
    drawn from ``rng``.

    Examples
    --------
    >>> import numpy as np
    >>> train, val = validation_split(10, 0.1, np.random.default_rng(0))
    >>> len(train), len(val), sorted([*train, *val]) == list(range(10))
    (9, 1, True)
    """
    n_val = math.floor(fraction * n + 0.5)
    perm = rng.permutation(n)
    return np.sort(perm[n_val:]), np.sort(perm[:n_val])
