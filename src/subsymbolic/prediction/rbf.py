"""RBF neural networks as perception predictors (paper, sections 3.2 and 4.2).

One radial-basis-function network per motor action maps a 16-sonar perception to another one. In the
paper's planner (Fig. 3) the network maps the perception at time ``t`` to the one at ``t - 1``
("backward", the default), because the scent search runs from the goal back to the start; the
"forward" direction (before -> after) is offered for other uses.

Training follows the paper exactly (:class:`RBFNetwork`, ``solver="delta"``):

1. Centres are drawn at random, without replacement, from the training inputs.
2. ``competitive_iterations`` (50) iterations of winner-only competitive learning (eq. 1). One
   *iteration* is one pass over the training inputs in a fresh random order; in iteration ``t``
   (counted from 1) the rate is ``eta_c = eta_c_start - (t - 1) * eta_c_step`` (0.05, 0.049, ...,
   0.001), clipped at 0.
3. Width of unit ``k``: ``sigma_k = sigma_factor * d_k`` with ``d_k`` the Euclidean distance to the
   nearest *other* centre (paper: half of it). A zero ``d_k`` (duplicate centres) is replaced by the
   smallest positive nearest-centre distance of the network; if there is none (one unit, or all
   centres equal) by the root-mean-square distance of the training inputs to their nearest centre,
   or 1.0 if that is zero too. See :func:`rbf_widths`.
4. Gaussian units ``phi_k(x) = exp(-||x - c_k||^2 / (2 sigma_k^2))`` (values below 1e-200 are
   stored as 0, see :data:`PHI_FLOOR`); linear outputs
   ``o_j = sum_k w_kj phi_k`` (plus ``w_0j`` with ``bias=True``, which the paper does not have).
5. Output weights uniform in ``±weight_init`` (±0.0001), trained online by the delta rule (eq. 2)
   ``w_kj += eta_o (tau_j - o_j) phi_k`` with ``eta_o = 0.01``; one *epoch* is one pass over the
   training set in a fresh random order.
6. After every epoch the training and validation RMS are recorded; training stops when the
   validation RMS rose ``stop_rising`` (10) epochs in a row, did not improve on its best for
   ``stop_patience`` (200) epochs, became non-finite, or after ``max_iterations`` epochs. The
   weights with the lowest validation RMS are kept.

``solver="lstsq"`` replaces steps 5-6 by the closed-form least-squares solution on the hidden
activations (optionally ridge-regularised) -- a clearly non-paper alternative.

RMS everywhere is ``sqrt(mean over samples and outputs of the squared error)``, in metres for
sonar perceptions.
"""

from __future__ import annotations

import json
import math
import os
from collections.abc import Callable, Iterator, Mapping, Sequence
from typing import Any, Literal, Self

import numpy as np
from scipy.spatial.distance import cdist

from subsymbolic.actions import ACTION_NAMES, N_ACTIONS
from subsymbolic.config import RbfConfig
from subsymbolic.errors import InputError
from subsymbolic.prediction import _rbf_kernels as kern

RandomState = np.random.Generator | np.random.SeedSequence | int | None

#: Epochs whose presentation orders are drawn (and run by the kernel) per call.
_CHUNK_EPOCHS = 64

_STOP_NAMES: dict[int, str] = {
    kern.STOP_RISING: "rising",
    kern.STOP_PATIENCE: "patience",
    kern.STOP_DIVERGED: "diverged",
    kern.STOP_MAX_ITERATIONS: "max_iterations",
    5: "closed_form",
}
_STOP_CODES: dict[str, int] = {v: k for k, v in _STOP_NAMES.items()}
_SOLVERS: tuple[str, ...] = ("delta", "lstsq")
_FORMAT_VERSION = 1


# --------------------------------------------------------------------------------------------
# Input checks and small helpers
# --------------------------------------------------------------------------------------------


def _default_config() -> RbfConfig:
    """The paper's RBF settings (``RbfConfig`` with every default)."""
    return RbfConfig.model_validate({})


def _as_matrix(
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


def _rms(pred: np.ndarray, target: np.ndarray) -> float:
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


def _competitive_rates(iterations: int, start: float, step: float) -> np.ndarray:
    """``eta_c`` of iterations 1..n: ``start - (t - 1) * step``, clipped at 0."""
    rates: np.ndarray = np.maximum(start - step * np.arange(iterations, dtype=np.float64), 0.0)
    return rates


def _permutations(rng: np.random.Generator, rows: int, n: int) -> np.ndarray:
    """``rows`` independent random orders of ``range(n)``."""
    orders: np.ndarray = rng.permuted(np.tile(np.arange(n, dtype=np.int64), (rows, 1)), axis=1)
    return orders


# --------------------------------------------------------------------------------------------
# One network
# --------------------------------------------------------------------------------------------


class RBFNetwork:
    """A Gaussian radial-basis-function network trained as in the paper (section 4.2).

    Parameters
    ----------
    n_hidden
        Number of Gaussian hidden units (paper: 250 for forward/backward, 200 for the turns).
    competitive_iterations
        Passes of winner-only competitive learning over the shuffled training inputs (paper: 50).
    eta_c_start, eta_c_step
        Competitive learning rate of the first iteration and its decrease per iteration
        (paper: 0.05 and 0.001).
    sigma_factor
        Width of a unit as a fraction of the distance to the nearest other centre (paper: 0.5).
    weight_init
        Output weights start uniform in ``[-weight_init, weight_init]`` (paper: 0.0001).
    eta_o
        Delta-rule learning rate of the output layer (paper: 0.01).
    stop_rising
        Stop when the validation RMS rose this many epochs in a row (paper: 10).
    stop_patience
        Stop when the validation RMS did not improve for this many epochs (paper: 200).
    max_iterations
        Hard cap on delta-rule epochs (chosen: 5000).
    solver
        ``"delta"`` (paper: online delta rule with early stopping) or ``"lstsq"`` (not the paper:
        closed-form least squares on the hidden activations).
    bias
        Add a constant hidden unit (``phi_0 = 1``) feeding every output; the paper names none.
    ridge
        Ridge penalty of ``solver="lstsq"`` (0: plain least squares); ignored by the delta rule.
    training_curve
        Compute the training RMS after every epoch (``history_["train_rms"]``, Fig. 7). When
        false only the kept weights' training RMS is computed (the rest is NaN): the weights,
        the validation curve and the stopping are the same, and an epoch costs a third less.
    random_state
        Generator (or seed) for the centre draw, the presentation orders and the initial weights.

    Attributes
    ----------
    centres_ : ndarray of shape (n_hidden, n_features)
    sigmas_ : ndarray of shape (n_hidden,)
    weights_ : ndarray of shape (n_hidden + bias, n_outputs)
        The kept (lowest validation RMS) output weights; with ``bias`` the last row is the bias.
    history_ : dict
        ``"train_rms"`` and ``"val_rms"``: arrays of length ``n_iterations_ + 1``; entry 0 is the
        error of the initial weights, entry ``e`` the error after epoch ``e``.
    best_iteration_ : int
        Epoch whose weights were kept (0: the initial weights).
    n_iterations_ : int
        Delta-rule epochs run until the stopping rule fired.
    stop_reason_ : str
        ``"rising"``, ``"patience"``, ``"max_iterations"``, ``"diverged"`` or ``"closed_form"``.

    Examples
    --------
    >>> import numpy as np
    >>> rng = np.random.default_rng(0)
    >>> X = rng.uniform(0, 1, (200, 2)); Y = np.sin(3 * X)
    >>> net = RBFNetwork(20, random_state=1).fit(X[:180], Y[:180], X[180:], Y[180:])
    >>> net.predict(X[0]).shape
    (2,)
    """

    def __init__(
        self,
        n_hidden: int,
        *,
        competitive_iterations: int = 50,
        eta_c_start: float = 0.05,
        eta_c_step: float = 0.001,
        sigma_factor: float = 0.5,
        weight_init: float = 1e-4,
        eta_o: float = 0.01,
        stop_rising: int = 10,
        stop_patience: int = 200,
        max_iterations: int = 5000,
        solver: Literal["delta", "lstsq"] = "delta",
        bias: bool = False,
        ridge: float = 0.0,
        training_curve: bool = True,
        random_state: RandomState = None,
    ) -> None:
        self.n_hidden = n_hidden
        self.training_curve = training_curve
        self.competitive_iterations = competitive_iterations
        self.eta_c_start = eta_c_start
        self.eta_c_step = eta_c_step
        self.sigma_factor = sigma_factor
        self.weight_init = weight_init
        self.eta_o = eta_o
        self.stop_rising = stop_rising
        self.stop_patience = stop_patience
        self.max_iterations = max_iterations
        self.solver = solver
        self.bias = bias
        self.ridge = ridge
        self.random_state = random_state

    def set_training_curve(self, record: bool) -> Self:
        """Record the training RMS after every epoch (Fig. 7) or only for the kept weights."""
        self.training_curve = bool(record)
        return self

    @classmethod
    def from_config(
        cls, n_hidden: int, config: RbfConfig | None = None, random_state: RandomState = None
    ) -> RBFNetwork:
        """A network with the training parameters of an :class:`~subsymbolic.config.RbfConfig`.

        Examples
        --------
        >>> RBFNetwork.from_config(200).eta_o
        0.01
        """
        c = config or _default_config()
        return cls(
            n_hidden,
            competitive_iterations=c.competitive_iterations,
            eta_c_start=c.eta_c_start,
            eta_c_step=c.eta_c_step,
            sigma_factor=c.sigma_factor,
            weight_init=c.weight_init,
            eta_o=c.eta_o,
            stop_rising=c.stop_rising,
            stop_patience=c.stop_patience,
            max_iterations=c.max_iterations,
            solver=c.solver,
            bias=c.bias,
            random_state=random_state,
        )

    # ---- parameter checks ------------------------------------------------------------------

    def _check_params(self) -> None:
        def integer(name: str, low: int) -> None:
            value = getattr(self, name)
            if isinstance(value, bool) or not isinstance(value, int | np.integer) or value < low:
                raise InputError(f"{name} must be an integer >= {low}, got {value!r}", name)

        def real(name: str, *, positive: bool) -> None:
            value = getattr(self, name)
            ok = isinstance(value, int | float | np.floating | np.integer) and math.isfinite(value)
            if not ok or value < 0 or (positive and value == 0):
                rule = "> 0" if positive else ">= 0"
                raise InputError(f"{name} must be a finite number {rule}, got {value!r}", name)

        integer("n_hidden", 1)
        integer("competitive_iterations", 0)
        integer("stop_rising", 1)
        integer("stop_patience", 1)
        integer("max_iterations", 1)
        real("eta_c_start", positive=False)
        real("eta_c_step", positive=False)
        real("sigma_factor", positive=True)
        real("weight_init", positive=False)
        real("eta_o", positive=True)
        real("ridge", positive=False)
        if self.solver not in _SOLVERS:
            raise InputError(f"solver must be one of {_SOLVERS}, got {self.solver!r}", "solver")

    # ---- training --------------------------------------------------------------------------

    def _activations(self, X: np.ndarray) -> np.ndarray:
        phi = gaussian_activations(X, self.centres_, self.sigmas_)
        if self.bias:
            phi = np.hstack([phi, np.ones((len(phi), 1))])
        return phi

    def fit(self, X: Any, Y: Any, X_val: Any, Y_val: Any) -> Self:
        """Train on ``(X, Y)``, using ``(X_val, Y_val)`` for the stopping rule.

        Parameters
        ----------
        X, Y
            Training inputs ``(n, n_features)`` and targets ``(n, n_outputs)``.
        X_val, Y_val
            Validation inputs and targets, with the same numbers of columns.

        Returns
        -------
        self

        Examples
        --------
        >>> import numpy as np
        >>> X = np.linspace(0, 1, 50)[:, None]
        >>> net = RBFNetwork(5, random_state=0).fit(X[::2], X[::2] ** 2, X[1::2], X[1::2] ** 2)
        >>> net.stop_reason_ in ("rising", "patience", "max_iterations")
        True
        """
        self._check_params()
        X = _as_matrix("X", X)
        Y = _as_matrix("Y", Y)
        X_val = _as_matrix("X_val", X_val)
        Y_val = _as_matrix("Y_val", Y_val)
        if len(X) != len(Y):
            raise InputError(f"X has {len(X)} samples but Y has {len(Y)}")
        if len(X_val) != len(Y_val):
            raise InputError(f"X_val has {len(X_val)} samples but Y_val has {len(Y_val)}")
        if X_val.shape[1] != X.shape[1]:
            raise InputError(f"X_val has {X_val.shape[1]} features but X has {X.shape[1]}")
        if Y_val.shape[1] != Y.shape[1]:
            raise InputError(f"Y_val has {Y_val.shape[1]} outputs but Y has {Y.shape[1]}")
        n = len(X)
        if self.n_hidden > n:
            raise InputError(
                f"{self.n_hidden} hidden units but only {n} training samples "
                "(centres are drawn from the training inputs without replacement)",
                "n_hidden",
            )
        rng = np.random.default_rng(self.random_state)

        centres = np.ascontiguousarray(X[rng.choice(n, size=self.n_hidden, replace=False)])
        if self.competitive_iterations > 0:
            orders = _permutations(rng, self.competitive_iterations, n)
            rates = _competitive_rates(
                self.competitive_iterations, self.eta_c_start, self.eta_c_step
            )
            kern.competitive_learning(centres, np.ascontiguousarray(X), orders, rates)
        self.centres_ = centres
        self.sigmas_ = rbf_widths(centres, self.sigma_factor, X)
        self.n_features_in_ = X.shape[1]
        self.n_outputs_ = Y.shape[1]

        phi_train = np.ascontiguousarray(self._activations(X))
        phi_val = np.ascontiguousarray(self._activations(X_val))
        n_weights = phi_train.shape[1]
        W = rng.uniform(-self.weight_init, self.weight_init, size=(n_weights, Y.shape[1]))
        if self.solver == "delta":
            self._fit_delta(rng, phi_train, np.ascontiguousarray(Y), phi_val, Y_val, W)
        else:
            self._fit_lstsq(phi_train, Y, phi_val, Y_val, W)
        return self

    def _fit_delta(
        self,
        rng: np.random.Generator,
        phi_train: np.ndarray,
        Y: np.ndarray,
        phi_val: np.ndarray,
        Y_val: np.ndarray,
        W: np.ndarray,
    ) -> None:
        Y_val = np.ascontiguousarray(Y_val)
        WT = np.ascontiguousarray(W.T)
        # Histories grow with the epochs run (max_iterations may be far above what is needed).
        capacity = min(self.max_iterations, 4 * _CHUNK_EPOCHS) + 1
        train_rms = np.full(capacity, np.nan)
        val_rms = np.full(capacity, np.nan)
        train_rms[0] = kern.rms_error(phi_train, Y, WT)
        val_rms[0] = kern.rms_error(phi_val, Y_val, WT)
        WT_best = WT.copy()
        istate = np.zeros(5, dtype=np.int64)
        fstate = np.array([val_rms[0], val_rms[0]])
        n = len(phi_train)
        while istate[kern.I_CODE] == kern.CONTINUE:
            done = int(istate[kern.I_EPOCH])
            rows = min(_CHUNK_EPOCHS, self.max_iterations - done)
            if done + rows + 1 > len(train_rms):
                grown = min(2 * len(train_rms), self.max_iterations + 1)
                train_rms = np.r_[train_rms, np.full(grown - len(train_rms), np.nan)]
                val_rms = np.r_[val_rms, np.full(grown - len(val_rms), np.nan)]
            orders = _permutations(rng, rows, n)
            kern.delta_rule_epochs(
                phi_train,
                Y,
                phi_val,
                Y_val,
                WT,
                WT_best,
                orders,
                float(self.eta_o),
                int(self.stop_rising),
                int(self.stop_patience),
                int(self.max_iterations),
                istate,
                fstate,
                train_rms,
                val_rms,
                bool(self.training_curve),
            )
        epochs = int(istate[kern.I_EPOCH])
        best = int(istate[kern.I_BEST_ITER])
        if not self.training_curve:  # only the kept weights' training error
            train_rms[best] = kern.rms_error(phi_train, Y, WT_best)
        self.weights_ = np.ascontiguousarray(WT_best.T)
        self.history_ = {
            "train_rms": train_rms[: epochs + 1].copy(),
            "val_rms": val_rms[: epochs + 1].copy(),
        }
        self.n_iterations_ = epochs
        self.best_iteration_ = best
        self.stop_reason_ = _STOP_NAMES[int(istate[kern.I_CODE])]

    def _fit_lstsq(
        self,
        phi_train: np.ndarray,
        Y: np.ndarray,
        phi_val: np.ndarray,
        Y_val: np.ndarray,
        W0: np.ndarray,
    ) -> None:
        A, B = phi_train, Y
        if self.ridge > 0:
            k = phi_train.shape[1]
            A = np.vstack([A, math.sqrt(self.ridge) * np.eye(k)])
            B = np.vstack([B, np.zeros((k, Y.shape[1]))])
        W, *_ = np.linalg.lstsq(A, B, rcond=None)
        self.weights_ = W
        self.history_ = {
            "train_rms": np.array([_rms(phi_train @ W0, Y), _rms(phi_train @ W, Y)]),
            "val_rms": np.array([_rms(phi_val @ W0, Y_val), _rms(phi_val @ W, Y_val)]),
        }
        self.n_iterations_ = 1
        self.best_iteration_ = 1
        self.stop_reason_ = "closed_form"

    # ---- use -------------------------------------------------------------------------------

    def _check_fitted(self) -> None:
        if not hasattr(self, "weights_"):
            raise InputError("this RBFNetwork is not fitted yet; call fit() first")

    def predict(self, X: Any) -> np.ndarray:
        """Predicted outputs ``(n, n_outputs)``; a single 1-D input gives a 1-D output.

        Examples
        --------
        >>> import numpy as np
        >>> X = np.linspace(0, 1, 40)[:, None]
        >>> net = RBFNetwork(4, solver="lstsq", random_state=0).fit(X, 2 * X, X, 2 * X)
        >>> net.predict(np.array([0.5])).shape
        (1,)
        """
        self._check_fitted()
        single = np.ndim(X) == 1
        M = _as_matrix("X", X, allow_1d=True)
        if M.shape[1] != self.n_features_in_:
            raise InputError(
                f"X has {M.shape[1]} features, the network expects {self.n_features_in_}"
            )
        out: np.ndarray = self._activations(M) @ self.weights_
        return out[0] if single else out

    def rms(self, X: Any, Y: Any) -> float:
        """RMS prediction error on ``(X, Y)`` (root of the mean over samples and outputs)."""
        pred = self.predict(_as_matrix("X", X))
        target = _as_matrix("Y", Y)
        if target.shape != pred.shape:
            raise InputError(f"Y has shape {target.shape}, predictions have {pred.shape}")
        return _rms(pred, target)

    # ---- persistence -----------------------------------------------------------------------

    def to_arrays(self) -> dict[str, np.ndarray]:
        """The learned state as plain arrays (no pickles)."""
        self._check_fitted()
        return {
            "centres": self.centres_.copy(),
            "sigmas": self.sigmas_.copy(),
            "weights": self.weights_.copy(),
            "bias": np.array(int(bool(self.bias)), dtype=np.int64),
            "train_rms": self.history_["train_rms"].copy(),
            "val_rms": self.history_["val_rms"].copy(),
            "best_iteration": np.array(self.best_iteration_, dtype=np.int64),
            "n_iterations": np.array(self.n_iterations_, dtype=np.int64),
            "stop_code": np.array(_STOP_CODES[self.stop_reason_], dtype=np.int64),
        }

    @classmethod
    def from_arrays(
        cls,
        arrays: Mapping[str, np.ndarray],
        path: str | os.PathLike[str] | None = None,
        *,
        n_features: int | None = None,
        prefix: str = "",
        config: RbfConfig | None = None,
    ) -> RBFNetwork:
        """Rebuild a fitted network from :meth:`to_arrays` output, checking every array.

        Raises :class:`~subsymbolic.errors.InputError` naming ``path`` for a missing or malformed
        array, and when the input size differs from ``n_features`` (if given).
        """

        def get(name: str) -> np.ndarray:
            key = prefix + name
            if key not in arrays:
                raise InputError(f"missing array {key!r}", path)
            arr = np.asarray(arrays[key])
            if arr.dtype.kind not in "biuf":
                raise InputError(f"array {key!r} must be numeric, got dtype {arr.dtype}", path)
            if not np.all(np.isfinite(arr)):
                raise InputError(f"array {key!r} holds non-finite values", path)
            return arr

        def scalar(name: str) -> int:
            arr = get(name)
            if arr.shape != () or arr.dtype.kind not in "biu":
                raise InputError(f"array {prefix + name!r} must be an integer scalar", path)
            return int(arr)

        centres = get("centres").astype(np.float64)
        sigmas = get("sigmas").astype(np.float64)
        weights = get("weights").astype(np.float64)
        bias = scalar("bias")
        if centres.ndim != 2 or centres.shape[0] < 1 or centres.shape[1] < 1:
            raise InputError(
                f"array {prefix}centres must be (units, features), got {centres.shape}", path
            )
        k, d = centres.shape
        if sigmas.shape != (k,) or not np.all(sigmas > 0):
            raise InputError(
                f"array {prefix}sigmas must be {k} positive widths, got shape {sigmas.shape}", path
            )
        if bias not in (0, 1):
            raise InputError(f"array {prefix}bias must be 0 or 1, got {bias}", path)
        if weights.ndim != 2 or weights.shape[0] != k + bias or weights.shape[1] < 1:
            raise InputError(
                f"array {prefix}weights must be ({k + bias}, outputs), got {weights.shape}", path
            )
        if n_features is not None and d != n_features:
            raise InputError(f"the network takes {d} inputs but {n_features} are expected", path)
        train_rms = get("train_rms").astype(np.float64)
        val_rms = get("val_rms").astype(np.float64)
        n_iter = scalar("n_iterations")
        best = scalar("best_iteration")
        code = scalar("stop_code")
        if train_rms.shape != (n_iter + 1,) or val_rms.shape != (n_iter + 1,):
            raise InputError(
                f"arrays {prefix}train_rms/{prefix}val_rms must have {n_iter + 1} entries", path
            )
        if not 0 <= best <= n_iter:
            raise InputError(f"array {prefix}best_iteration {best} outside 0..{n_iter}", path)
        if code not in _STOP_NAMES:
            raise InputError(f"array {prefix}stop_code has unknown value {code}", path)
        net = cls.from_config(k, config)
        net.bias = bool(bias)
        if code == _STOP_CODES["closed_form"]:
            net.solver = "lstsq"
        net.centres_ = centres
        net.sigmas_ = sigmas
        net.weights_ = weights
        net.n_features_in_ = d
        net.n_outputs_ = weights.shape[1]
        net.history_ = {"train_rms": train_rms, "val_rms": val_rms}
        net.n_iterations_ = n_iter
        net.best_iteration_ = best
        net.stop_reason_ = _STOP_NAMES[code]
        return net


# --------------------------------------------------------------------------------------------
# The four predictors
# --------------------------------------------------------------------------------------------


def _check_triples(
    before: Any, action: Any, after: Any
) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    b = _as_matrix("before", before)
    a_raw = np.asarray(action)
    p = _as_matrix("after", after)
    if a_raw.ndim != 1:
        raise InputError(f"action must be a 1-D array of action ids, got shape {a_raw.shape}")
    if a_raw.dtype.kind not in "iuf":
        raise InputError(f"action must hold integer action ids, got dtype {a_raw.dtype}")
    if a_raw.dtype.kind == "f" and not np.all(np.isfinite(a_raw) & (a_raw == np.round(a_raw))):
        raise InputError("action must hold integer action ids 0..3")
    a = a_raw.astype(np.int64)
    if not (len(b) == len(a) == len(p)):
        raise InputError(
            f"before, action and after must have the same length, got "
            f"{len(b)}, {len(a)} and {len(p)}"
        )
    if b.shape[1] != p.shape[1]:
        raise InputError(f"before has {b.shape[1]} sensors but after has {p.shape[1]}")
    bad = (a < 0) | (a >= N_ACTIONS)
    if np.any(bad):
        raise InputError(f"action ids must be 0..{N_ACTIONS - 1}; found {int(a[bad][0])}")
    return b, a, p


def _action_id(action: Any) -> int:
    if isinstance(action, str):
        if action not in ACTION_NAMES:
            raise InputError(f"unknown action {action!r}; expected one of {ACTION_NAMES}")
        return ACTION_NAMES.index(action)
    if isinstance(action, bool) or not isinstance(action, int | np.integer):
        raise InputError(f"action must be an id 0..{N_ACTIONS - 1} or a name, got {action!r}")
    if not 0 <= int(action) < N_ACTIONS:
        raise InputError(f"action id must be 0..{N_ACTIONS - 1}, got {action}")
    return int(action)


class _Subset:
    """One action's training and validation data."""

    def __init__(
        self, a: int, X: np.ndarray, Y: np.ndarray, fraction: float, rng: np.random.Generator
    ) -> None:
        n = len(X)
        n_val = math.floor(fraction * n + 0.5)
        self.action = a
        self.n_total = n
        self.n_val = n_val
        self.n_train = n - n_val
        name = ACTION_NAMES[a]
        if n_val < 2 or self.n_train < 1:
            raise InputError(
                f"action {name!r} has {n} triples: a {fraction:.0%} validation split leaves "
                f"{n_val} validation and {self.n_train} training triples; at least 2 validation "
                "triples and 1 training triple are needed"
            )
        perm = rng.permutation(n)
        val_idx, train_idx = np.sort(perm[:n_val]), np.sort(perm[n_val:])
        self.X_train, self.Y_train = X[train_idx], Y[train_idx]
        self.X_val, self.Y_val = X[val_idx], Y[val_idx]
        self.mean_val_rms = _rms(
            np.broadcast_to(self.Y_train.mean(axis=0), self.Y_val.shape), self.Y_val
        )

    def require_hidden(self, n_hidden: int) -> None:
        if n_hidden > self.n_train:
            raise InputError(
                f"action {ACTION_NAMES[self.action]!r} has {self.n_total} triples: its "
                f"{self.n_train} training triples are fewer than the {n_hidden} hidden units "
                "(centres are drawn from the training triples)"
            )


def _subsets(
    before: Any, action: Any, after: Any, config: RbfConfig, random_state: RandomState
) -> tuple[list[_Subset], list[np.random.Generator], int]:
    """Per-action splits (seeded) and one network Generator per action."""
    b, a, p = _check_triples(before, action, after)
    X_all, Y_all = (p, b) if config.direction == "backward" else (b, p)
    children = np.random.default_rng(random_state).spawn(N_ACTIONS)
    subsets: list[_Subset] = []
    net_rngs: list[np.random.Generator] = []
    for act, child in enumerate(children):
        split_rng, net_rng = child.spawn(2)
        mask = a == act
        subsets.append(
            _Subset(act, X_all[mask], Y_all[mask], config.validation_fraction, split_rng)
        )
        net_rngs.append(net_rng)
    return subsets, net_rngs, b.shape[1]


def _usable_cores() -> int:
    try:
        return max(1, len(os.sched_getaffinity(0)))
    except AttributeError:  # pragma: no cover - not Linux
        return max(1, os.cpu_count() or 1)


def _fit_all(
    jobs: Sequence[tuple[RBFNetwork, _Subset]],
    n_jobs: int | None,
    done: Callable[[int], None] | None = None,
) -> Iterator[RBFNetwork]:
    """Fit independent networks, several at once in threads; yields them in ``jobs`` order.

    Each network has its own Generator and data, and the Numba kernels release the GIL, so the
    fits run in parallel and give exactly the weights of fitting one after another. ``done(i)``
    is called as job ``i`` finishes.
    """
    workers = _usable_cores() if n_jobs is None else int(n_jobs)
    if workers < 1:
        raise InputError(f"n_jobs must be at least 1, got {n_jobs}", "n_jobs")

    def fit(i: int) -> RBFNetwork:
        net, sub = jobs[i]
        net.fit(sub.X_train, sub.Y_train, sub.X_val, sub.Y_val)
        return net

    if workers == 1 or len(jobs) <= 1:
        for i in range(len(jobs)):
            net = fit(i)
            if done is not None:
                done(i)
            yield net
        return
    from concurrent.futures import ThreadPoolExecutor, as_completed

    with ThreadPoolExecutor(max_workers=min(workers, len(jobs))) as pool:
        futures = {pool.submit(fit, i): i for i in range(len(jobs))}
        if done is not None:
            for future in as_completed(futures):
                future.result()
                done(futures[future])
        results = [f.result() for f in sorted(futures, key=futures.__getitem__)]
    yield from results


class PerceptionPredictor:
    """Four RBF networks, one per motor action, predicting perceptions (paper, Fig. 3).

    Parameters
    ----------
    config
        Network sizes and training parameters (defaults: the paper's).
        ``config.direction == "backward"`` (the paper's planner) maps the perception *after* an
        action to the one *before* it; ``"forward"`` maps before to after.
    random_state
        Generator or seed; each action gets its own child stream (split, then network).
    n_jobs
        Networks trained at the same time, in threads (the Numba kernels release the GIL);
        ``None`` uses every usable core. Results do not depend on it.

    Attributes
    ----------
    networks_ : list of RBFNetwork
        One fitted network per action id.
    n_features_in_ : int
        Sensors per perception.
    split_sizes_ : ndarray of shape (4, 2)
        Training and validation triples per action.
    mean_val_rms_ : ndarray of shape (4,)
        Validation RMS of the mean predictor (the training targets' mean), for comparison.

    Examples
    --------
    >>> import numpy as np
    >>> rng = np.random.default_rng(0)
    >>> before = rng.uniform(0.2, 3.0, (400, 16)); action = np.arange(400) % 4
    >>> after = np.clip(before + 0.1 * (action[:, None] - 1.5), 0.15, 5.0)
    >>> cfg = RbfConfig(hidden_forward=10, hidden_backward=10, hidden_left=8, hidden_right=8)
    >>> pp = PerceptionPredictor(cfg, random_state=3).fit(before, action, after)
    >>> pp.predict_all(after[0]).shape
    (4, 16)
    """

    def __init__(
        self,
        config: RbfConfig | None = None,
        random_state: RandomState = None,
        n_jobs: int | None = None,
    ) -> None:
        self.config = config
        self.random_state = random_state
        self.n_jobs = n_jobs

    @property
    def _config(self) -> RbfConfig:
        return self.config if self.config is not None else _default_config()

    def fit(self, before: Any, action: Any, after: Any) -> Self:
        """Train the four networks on experience triples.

        Parameters
        ----------
        before, after
            Perceptions before and after each action, ``(N, n_sensors)``.
        action
            Action ids ``(N,)`` in ``0..3`` (:class:`~subsymbolic.actions.Action`).

        Returns
        -------
        self
        """
        cfg = self._config
        subsets, net_rngs, n_features = _subsets(before, action, after, cfg, self.random_state)
        hidden = cfg.hidden_units()
        for sub in subsets:
            sub.require_hidden(hidden[sub.action])
        jobs = [
            (RBFNetwork.from_config(hidden[sub.action], cfg, random_state=rng), sub)
            for sub, rng in zip(subsets, net_rngs, strict=True)
        ]
        self.networks_ = list(_fit_all(jobs, self.n_jobs))
        self.n_features_in_ = n_features
        self.split_sizes_ = np.array([[s.n_train, s.n_val] for s in subsets], dtype=np.int64)
        self.mean_val_rms_ = np.array([s.mean_val_rms for s in subsets])
        return self

    def _check_fitted(self) -> None:
        if not hasattr(self, "networks_"):
            raise InputError("this PerceptionPredictor is not fitted yet; call fit() first")

    def predict(self, action: int | str, perceptions: Any) -> np.ndarray:
        """The network of ``action`` applied to ``perceptions`` (``(n, 16)`` or ``(16,)``).

        With the default backward direction the result is the predicted perception *before*
        ``action`` (the predecessor the scent search needs).
        """
        self._check_fitted()
        return self.networks_[_action_id(action)].predict(perceptions)

    def predict_all(self, perception: Any) -> np.ndarray:
        """All four networks applied to one perception: ``(4, n_sensors)``, in action-id order."""
        self._check_fitted()
        p = np.asarray(perception, dtype=np.float64)
        if p.ndim != 1:
            raise InputError(f"perception must be 1-D, got shape {p.shape}")
        return np.stack([net.predict(p) for net in self.networks_])

    def report(self) -> list[dict[str, Any]]:
        """One row per action: sizes, stopping, kept training / validation RMS, mean-predictor RMS.

        RMS values are the root mean squared error over samples and sensors, in metres.
        """
        self._check_fitted()
        rows = []
        for a, net in enumerate(self.networks_):
            best = net.best_iteration_
            rows.append(
                {
                    "action": ACTION_NAMES[a],
                    "action_id": a,
                    "hidden_units": int(net.centres_.shape[0]),
                    "n_train": int(self.split_sizes_[a, 0]),
                    "n_val": int(self.split_sizes_[a, 1]),
                    "stop_iteration": int(net.n_iterations_),
                    "best_iteration": int(best),
                    "stop_reason": net.stop_reason_,
                    "train_rms": float(net.history_["train_rms"][best]),
                    "val_rms": float(net.history_["val_rms"][best]),
                    "mean_val_rms": float(self.mean_val_rms_[a]),
                }
            )
        return rows

    def histories(self) -> list[dict[str, Any]]:
        """Training curves per action, in the form :func:`.rbf_figures.plot_curves` takes."""
        self._check_fitted()
        return [
            {
                "action": ACTION_NAMES[a],
                "train_rms": net.history_["train_rms"],
                "val_rms": net.history_["val_rms"],
                "best_iteration": net.best_iteration_,
            }
            for a, net in enumerate(self.networks_)
        ]

    # ---- persistence -----------------------------------------------------------------------

    def to_arrays(self) -> dict[str, np.ndarray]:
        """Everything needed to rebuild the fitted predictor, as plain arrays (no pickles)."""
        self._check_fitted()
        text = json.dumps(self._config.model_dump(mode="json"), sort_keys=True)
        out: dict[str, np.ndarray] = {
            "rbf_format_version": np.array(_FORMAT_VERSION, dtype=np.int64),
            "rbf_config_json": np.frombuffer(text.encode("utf-8"), dtype=np.uint8).copy(),
            "n_features": np.array(self.n_features_in_, dtype=np.int64),
            "split_sizes": self.split_sizes_.copy(),
            "mean_val_rms": self.mean_val_rms_.copy(),
        }
        for a, net in enumerate(self.networks_):
            for key, value in net.to_arrays().items():
                out[f"net{a}_{key}"] = value
        return out

    @classmethod
    def from_arrays(
        cls,
        arrays: Mapping[str, np.ndarray],
        path: str | os.PathLike[str] | None = None,
        n_features: int | None = None,
    ) -> PerceptionPredictor:
        """Rebuild a fitted predictor from :meth:`to_arrays` output, validating every array.

        Raises :class:`~subsymbolic.errors.InputError` naming ``path`` for a missing, malformed
        or inconsistent array, and when the networks' input size is not ``n_features``.

        Examples
        --------
        >>> import numpy as np
        >>> rng = np.random.default_rng(0)
        >>> b = rng.uniform(0.2, 3, (200, 4)); a = np.arange(200) % 4; p = b[:, ::-1]
        >>> cfg = RbfConfig(hidden_forward=5, hidden_backward=5, hidden_left=5, hidden_right=5)
        >>> pp = PerceptionPredictor(cfg, random_state=0).fit(b, a, p)
        >>> pp2 = PerceptionPredictor.from_arrays(pp.to_arrays(), n_features=4)
        >>> bool(np.allclose(pp2.predict_all(b[0]), pp.predict_all(b[0])))
        True
        """
        from pydantic import ValidationError

        from subsymbolic.errors import format_validation_error
        from subsymbolic.io import parse_json

        def need(key: str) -> np.ndarray:
            if key not in arrays:
                raise InputError(f"missing array {key!r} (not an RBF predictor file?)", path)
            return np.asarray(arrays[key])

        version = need("rbf_format_version")
        if version.shape != () or version.dtype.kind not in "iu" or int(version) != _FORMAT_VERSION:
            raise InputError(f"unsupported RBF predictor format {version!r}", path)
        raw = need("rbf_config_json")
        if raw.dtype != np.uint8 or raw.ndim != 1:
            raise InputError("array 'rbf_config_json' must be 1-D uint8", path)
        try:
            config = RbfConfig.model_validate(parse_json(raw.tobytes(), path))
        except InputError as e:
            raise InputError(
                f"array 'rbf_config_json' is not valid JSON ({e.message})", path
            ) from None
        except ValidationError as e:
            raise InputError(
                f"invalid RBF configuration: {format_validation_error(e)}", path
            ) from None
        nf = need("n_features")
        if nf.shape != () or nf.dtype.kind not in "iu" or int(nf) < 1:
            raise InputError("array 'n_features' must be a positive integer scalar", path)
        d = int(nf)
        if n_features is not None and d != n_features:
            raise InputError(
                f"the predictor takes perceptions of {d} sensors but {n_features} are expected",
                path,
            )
        split = need("split_sizes")
        if split.shape != (N_ACTIONS, 2) or split.dtype.kind not in "iu" or np.any(split < 1):
            raise InputError(f"array 'split_sizes' must be ({N_ACTIONS}, 2) positive counts", path)
        mean_rms = need("mean_val_rms")
        if (
            mean_rms.shape != (N_ACTIONS,)
            or mean_rms.dtype.kind != "f"
            or not np.all(np.isfinite(mean_rms))
        ):
            raise InputError(f"array 'mean_val_rms' must be {N_ACTIONS} finite numbers", path)
        networks = []
        for a in range(N_ACTIONS):
            net = RBFNetwork.from_arrays(arrays, path, prefix=f"net{a}_", config=config)
            if net.centres_.shape[0] != config.hidden_units()[a] or net.bias != config.bias:
                raise InputError(
                    f"network {a} ({ACTION_NAMES[a]}) has {net.centres_.shape[0]} hidden units "
                    f"and bias={net.bias}, but its configuration says "
                    f"{config.hidden_units()[a]} and bias={config.bias}",
                    path,
                )
            if net.n_features_in_ != d or net.n_outputs_ != d:
                raise InputError(
                    f"network {a} ({ACTION_NAMES[a]}) maps {net.n_features_in_} to "
                    f"{net.n_outputs_} sensors but the file declares {d} sensors",
                    path,
                )
            networks.append(net)
        pp = cls(config)
        pp.networks_ = networks
        pp.n_features_in_ = d
        pp.split_sizes_ = split.astype(np.int64)
        pp.mean_val_rms_ = mean_rms.astype(np.float64)
        return pp

    def save(self, path: str | os.PathLike[str]) -> None:
        """Write :meth:`to_arrays` to an ``.npz`` file atomically."""
        from subsymbolic.io import atomic_save_npz

        atomic_save_npz(path, self.to_arrays())

    @classmethod
    def load(
        cls, path: str | os.PathLike[str], n_features: int | None = None
    ) -> PerceptionPredictor:
        """Read a predictor written by :meth:`save` (safe ``.npz`` loading, validated)."""
        from subsymbolic.io import load_npz

        return cls.from_arrays(load_npz(path), path, n_features=n_features)


# --------------------------------------------------------------------------------------------
# Fig. 6: validation error against the number of hidden units
# --------------------------------------------------------------------------------------------

#: The hidden-unit sizes of the default sweep.
DEFAULT_SWEEP_SIZES: tuple[int, ...] = (10, 25, 50, 75, 100, 150, 200, 250, 300)


def sweep_hidden_units(
    before: Any,
    action: Any,
    after: Any,
    sizes: Sequence[int] = DEFAULT_SWEEP_SIZES,
    config: RbfConfig | None = None,
    random_state: RandomState = None,
    progress: Callable[[int, int, str], None] | None = None,
    n_jobs: int | None = None,
) -> dict[str, np.ndarray]:
    """Train one network per action and size; the table behind the paper's Fig. 6.

    Every action is split once (the same way :class:`PerceptionPredictor` splits it for the same
    ``random_state``); every size then gets its own network stream. A size larger than an
    action's training subset cannot draw its centres and is reported as a row with
    ``skipped=True`` and NaN errors.

    Parameters
    ----------
    before, action, after
        Experience triples, as for :meth:`PerceptionPredictor.fit`.
    sizes
        Hidden-unit counts to try (positive integers).
    config
        Training parameters and direction (the ``hidden_*`` fields are not used).
    random_state
        Generator or seed.
    progress
        Called as ``progress(done, total, label)`` after each (action, size) pair.
    n_jobs
        Networks trained at the same time, in threads; ``None`` uses every usable core. The
        table does not depend on it.

    Returns
    -------
    dict of str to ndarray
        Columns of equal length, one row per (action, size): ``action`` (id), ``action_name``,
        ``n_hidden``, ``n_train``, ``n_val``, ``skipped``, ``val_rms`` and ``train_rms`` (of the
        kept weights), ``iterations`` (epochs until the stopping rule), ``best_iteration``,
        ``mean_val_rms`` (the mean predictor's validation RMS).

    Examples
    --------
    >>> import numpy as np
    >>> rng = np.random.default_rng(0)
    >>> b = rng.uniform(0.2, 3, (200, 4)); a = np.arange(200) % 4; p = b[:, ::-1]
    >>> t = sweep_hidden_units(b, a, p, sizes=(5, 60), random_state=0)
    >>> t["n_hidden"].tolist(), t["skipped"].tolist()
    ([5, 60, 5, 60, 5, 60, 5, 60], [False, True, False, True, False, True, False, True])
    """
    cfg = config or _default_config()
    size_list = [int(s) for s in sizes]
    if not size_list or any(s < 1 for s in size_list):
        raise InputError(f"sizes must be positive integers, got {list(sizes)}", "sizes")
    subsets, net_rngs, _ = _subsets(before, action, after, cfg, random_state)
    rows: dict[str, list[Any]] = {
        key: []
        for key in (
            "action",
            "action_name",
            "n_hidden",
            "n_train",
            "n_val",
            "skipped",
            "val_rms",
            "train_rms",
            "iterations",
            "best_iteration",
            "mean_val_rms",
        )
    }
    cells = [
        (sub, size, rng)
        for sub, base_rng in zip(subsets, net_rngs, strict=True)
        for size, rng in zip(size_list, base_rng.spawn(len(size_list)), strict=True)
    ]
    jobs = [
        (RBFNetwork.from_config(size, cfg, random_state=rng).set_training_curve(False), sub)
        for sub, size, rng in cells
        if size <= sub.n_train
    ]
    finished = [0]

    def report(label: str) -> None:
        finished[0] += 1
        if progress is not None:
            progress(finished[0], len(cells), label)

    def done(i: int) -> None:
        net, sub = jobs[i]
        best = net.best_iteration_
        report(
            f"{ACTION_NAMES[sub.action]} {net.n_hidden} units: "
            f"val RMS {net.history_['val_rms'][best]:.3f} m"
        )

    fitted = iter(_fit_all(jobs, n_jobs, done))
    for sub, size, _rng in cells:
        skipped = size > sub.n_train
        val = train = math.nan
        iters = best = -1
        if skipped:
            report(f"{ACTION_NAMES[sub.action]} {size} units: skipped")
        else:
            net = next(fitted)
            best = net.best_iteration_
            val = float(net.history_["val_rms"][best])
            train = float(net.history_["train_rms"][best])
            iters = net.n_iterations_
        for key, value in (
            ("action", sub.action),
            ("action_name", ACTION_NAMES[sub.action]),
            ("n_hidden", size),
            ("n_train", sub.n_train),
            ("n_val", sub.n_val),
            ("skipped", skipped),
            ("val_rms", val),
            ("train_rms", train),
            ("iterations", iters),
            ("best_iteration", best),
            ("mean_val_rms", sub.mean_val_rms),
        ):
            rows[key].append(value)
    return {
        "action": np.array(rows["action"], dtype=np.int64),
        "action_name": np.array(rows["action_name"], dtype="U16"),
        "n_hidden": np.array(rows["n_hidden"], dtype=np.int64),
        "n_train": np.array(rows["n_train"], dtype=np.int64),
        "n_val": np.array(rows["n_val"], dtype=np.int64),
        "skipped": np.array(rows["skipped"], dtype=bool),
        "val_rms": np.array(rows["val_rms"], dtype=np.float64),
        "train_rms": np.array(rows["train_rms"], dtype=np.float64),
        "iterations": np.array(rows["iterations"], dtype=np.int64),
        "best_iteration": np.array(rows["best_iteration"], dtype=np.int64),
        "mean_val_rms": np.array(rows["mean_val_rms"], dtype=np.float64),
    }
