"""Baselines for the perception predictors: what a network has to beat to be informative.

Each RBF network (:mod:`subsymbolic.prediction.network`) is measured on its action's validation
split beside three predictors fitted on the same training split:

``mean``
    Always the training targets' mean (the best constant in RMS): a network that does not beat
    it has learnt nothing about *which* perception came before (or after).
``no_change``
    The target is the input (the perception does not change with the action): after = before.
    No fitting; it tells how much the action changes the perception at all.
``knn``
    A k-nearest-neighbour regressor (Euclidean in the raw perception space, the uniform mean of
    the ``k`` nearest training targets), a reference learner with one parameter. ``k`` is chosen
    on the training split alone: the candidate of :data:`KNN_CANDIDATES` (those below the number
    of training samples) with the smallest leave-one-out RMS over the training samples (each
    predicted from its ``k`` nearest *other* training samples); ties go to the smaller ``k``.

RMS is ``sqrt(mean over samples and outputs of the squared error)``, as for the networks.

Examples
--------
>>> import numpy as np
>>> rng = np.random.default_rng(0)
>>> X = rng.uniform(0, 1, (300, 4)); Y = X[:, ::-1] + rng.normal(0, 0.01, (300, 4))
>>> b = baseline_rms(X[:270], Y[:270], X[270:], Y[270:])
>>> b.knn < b.mean, b.knn_k in KNN_CANDIDATES
(True, True)
"""

from __future__ import annotations

from typing import NamedTuple

import numpy as np
from numpy.typing import NDArray
from scipy.spatial import cKDTree

from subsymbolic.errors import InputError
from subsymbolic.prediction.rbf_math import rms

__all__ = [
    "BASELINE_NAMES",
    "KNN_CANDIDATES",
    "BaselineRms",
    "KnnRegressor",
    "baseline_rms",
    "choose_k",
]

#: The baselines' names, in the order of :class:`BaselineRms`'s RMS fields.
BASELINE_NAMES: tuple[str, ...] = ("mean", "no_change", "knn")
#: The ``k`` tried by :func:`choose_k` (roughly geometric, 1 to 34).
KNN_CANDIDATES: tuple[int, ...] = (1, 2, 3, 5, 8, 13, 21, 34)



def _pair(X: object, Y: object, what: str) -> tuple[NDArray[np.float64], NDArray[np.float64]]:
    x = np.asarray(X, dtype=np.float64)
    y = np.asarray(Y, dtype=np.float64)
    if x.ndim != 2 or y.ndim != 2 or x.shape[0] != y.shape[0] or x.shape[0] == 0:
        raise InputError(
            f"{what}: inputs and targets must be 2-D with the same positive number of rows, "
            f"got shapes {x.shape} and {y.shape}"
        )
    return x, y


class KnnRegressor:
    """The uniform mean of the ``k`` nearest training targets (a SciPy k-d tree).

    Parameters
    ----------
    k
        Neighbours averaged (at most the number of training samples).

    Examples
    --------
    >>> import numpy as np
    >>> X = np.array([[0.0], [1.0], [2.0], [10.0]]); Y = np.array([[0.0], [2.0], [4.0], [20.0]])
    >>> KnnRegressor(2).fit(X, Y).predict(np.array([[0.4], [9.0]])).ravel().tolist()
    [1.0, 12.0]
    """

    def __init__(self, k: int) -> None:
        if int(k) < 1:
            raise InputError(f"k must be at least 1, got {k}")
        self.k = int(k)

    def fit(self, X: object, Y: object) -> KnnRegressor:
        """Keep the training samples (``X`` inputs, ``Y`` targets) in a k-d tree."""
        x, y = _pair(X, Y, "kNN training data")
        if self.k > x.shape[0]:
            raise InputError(f"k = {self.k} exceeds the {x.shape[0]} training samples")
        self.tree_ = cKDTree(x)
        self.targets_ = y
        return self

    def predict(self, X: object) -> NDArray[np.float64]:
        """The mean target of each row's ``k`` nearest training inputs."""
        x = np.asarray(X, dtype=np.float64)
        _, idx = self.tree_.query(x, k=self.k)
        idx = np.asarray(idx).reshape(x.shape[0], self.k)
        out: NDArray[np.float64] = self.targets_[idx].mean(axis=1)
        return out


def choose_k(X_train: object, Y_train: object) -> tuple[int, dict[int, float]]:
    """The ``k`` of :data:`KNN_CANDIDATES` with the smallest leave-one-out training RMS.

    Returns
    -------
    k, scores
        The chosen ``k`` (ties: the smaller) and the leave-one-out RMS of every candidate tried.

    Examples
    --------
    >>> import numpy as np
    >>> X = np.arange(40.0)[:, None]; Y = np.sin(X / 6)
    >>> k, scores = choose_k(X, Y)
    >>> k, sorted(scores)[:3]
    (2, [1, 2, 3])
    """
    x, y = _pair(X_train, Y_train, "kNN training data")
    n = x.shape[0]
    candidates = [k for k in KNN_CANDIDATES if k < n]
    if not candidates:
        raise InputError(f"choosing k needs at least 2 training samples, got {n}")
    tree = cKDTree(x)
    _, idx = tree.query(x, k=candidates[-1] + 1)
    idx = np.asarray(idx).reshape(n, -1)
    # drop each sample itself (it is its own nearest neighbour, also among exact duplicates)
    rows = np.arange(n)[:, None]
    is_self = idx == rows
    own = np.where(is_self.any(axis=1), is_self.argmax(axis=1), idx.shape[1] - 1)
    keep = np.ones_like(idx, dtype=bool)
    keep[np.arange(n), own] = False
    others = idx[keep].reshape(n, -1)
    cumulative = np.cumsum(y[others], axis=1)  # (n, K, outputs)
    scores = {k: rms(cumulative[:, k - 1] / k, y) for k in candidates}
    best = min(candidates, key=lambda k: (scores[k], k))
    return best, scores


class BaselineRms(NamedTuple):
    """The three baselines' validation RMS for one action, and the ``k`` the kNN chose."""

    mean: float
    no_change: float
    knn: float
    knn_k: int


def baseline_rms(
    X_train: object, Y_train: object, X_val: object, Y_val: object
) -> BaselineRms:
    """Validation RMS of the mean, no-change and kNN predictors fitted on the training split.

    Parameters
    ----------
    X_train, Y_train
        Training inputs and targets (for the paper's backward networks: the perception after the
        action and the one before it).
    X_val, Y_val
        Validation inputs and targets; ``X_val`` and ``Y_val`` must have the same width for the
        no-change predictor.

    Returns
    -------
    BaselineRms
    """
    xt, yt = _pair(X_train, Y_train, "training split")
    xv, yv = _pair(X_val, Y_val, "validation split")
    if xv.shape[1] != yv.shape[1]:
        raise InputError("the no-change predictor needs inputs and targets of one width")
    mean = rms(np.broadcast_to(yt.mean(axis=0), yv.shape), yv)
    k, _ = choose_k(xt, yt)
    knn = rms(KnnRegressor(k).fit(xt, yt).predict(xv), yv)
    return BaselineRms(mean, rms(xv, yv), knn, k)
