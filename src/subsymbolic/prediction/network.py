"""One RBF neural network, trained as in the paper (sections 3.2 and 4.2).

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

import inspect
import math
import os
from collections.abc import Mapping
from typing import Any, Literal, Self

import numpy as np

from subsymbolic.config import RbfConfig
from subsymbolic.errors import InputError
from subsymbolic.estimator import Estimator, check_is_fitted
from subsymbolic.prediction import _rbf_kernels as kern
from subsymbolic.prediction.rbf_math import (
    PHI_FLOOR,
    as_matrix,
    competitive_rates,
    gaussian_activations,
    permutations,
    rbf_widths,
    rms,
    validation_split,
)

__all__ = ["CONFIG_PARAMETERS", "PHI_FLOOR", "RBFNetwork", "RandomState", "stored_array"]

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

#: The paper's RBF settings: the constructor's defaults come from here (``config.py`` owns them).
_PAPER = RbfConfig.model_validate({})


def stored_array(
    arrays: Mapping[str, np.ndarray],
    key: str,
    path: str | os.PathLike[str] | None,
    hint: str = "",
) -> np.ndarray:
    """``arrays[key]`` of an RBF file (a network's or a predictor's) as an array.

    Raises :class:`~subsymbolic.errors.InputError` naming ``path`` when it is missing, the message
    ending in ``hint`` (e.g. ``" (not an RBF predictor file?)"``).

    Examples
    --------
    >>> stored_array({"bias": np.array(1)}, "bias", None).shape
    ()
    >>> stored_array({}, "bias", "rbf.npz")
    Traceback (most recent call last):
    ...
    subsymbolic.errors.InputError: rbf.npz: missing array 'bias'
    """
    if key not in arrays:
        raise InputError(f"missing array {key!r}{hint}", path)
    return np.asarray(arrays[key])


# --------------------------------------------------------------------------------------------
# One network
# --------------------------------------------------------------------------------------------


class RBFNetwork(Estimator):
    """A Gaussian radial-basis-function network trained as in the paper (section 4.2).

    The training parameters have the names of the :class:`~subsymbolic.config.RbfConfig` fields
    and their defaults (the paper's), so ``RBFNetwork.from_config(n, cfg)`` is
    ``RBFNetwork(n, **<those fields of cfg>)``; :meth:`get_params` and :meth:`set_params` follow
    scikit-learn (:class:`~subsymbolic.estimator.Estimator`).

    Parameters
    ----------
    n_hidden
        Number of Gaussian hidden units (paper: 250 for forward/backward, 200 for the turns).
    validation_fraction
        Share of ``(X, Y)`` held out for the stopping rule when :meth:`fit` is given no
        validation set (paper: 10 %), as scikit-learn's ``validation_fraction``.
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
        error of the initial weights, entry ``e`` the error after epoch ``e`` (without
        ``training_curve``, ``"train_rms"`` is NaN but at 0 and at the kept epoch).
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
    >>> net = RBFNetwork(20, random_state=1).fit(X, Y)  # 10 % of it held out for stopping
    >>> net.predict(X[0]).shape
    (2,)
    >>> explicit = RBFNetwork(20, random_state=1).fit(X[:180], Y[:180], X[180:], Y[180:])
    """

    def __init__(
        self,
        n_hidden: int,
        *,
        validation_fraction: float = _PAPER.validation_fraction,
        competitive_iterations: int = _PAPER.competitive_iterations,
        eta_c_start: float = _PAPER.eta_c_start,
        eta_c_step: float = _PAPER.eta_c_step,
        sigma_factor: float = _PAPER.sigma_factor,
        weight_init: float = _PAPER.weight_init,
        eta_o: float = _PAPER.eta_o,
        stop_rising: int = _PAPER.stop_rising,
        stop_patience: int = _PAPER.stop_patience,
        max_iterations: int = _PAPER.max_iterations,
        solver: Literal["delta", "lstsq"] = _PAPER.solver,
        bias: bool = _PAPER.bias,
        ridge: float = 0.0,
        training_curve: bool = True,
        random_state: RandomState = None,
    ) -> None:
        self.n_hidden = n_hidden
        self.validation_fraction = validation_fraction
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
        c = config if config is not None else _PAPER
        params = {name: getattr(c, name) for name in CONFIG_PARAMETERS}
        return cls(n_hidden, **params, random_state=random_state)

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
        real("validation_fraction", positive=True)
        if not self.validation_fraction < 1:
            raise InputError(
                f"validation_fraction must be below 1, got {self.validation_fraction!r}",
                "validation_fraction",
            )
        if self.solver not in _SOLVERS:
            raise InputError(f"solver must be one of {_SOLVERS}, got {self.solver!r}", "solver")

    # ---- training --------------------------------------------------------------------------

    def _activations(self, X: np.ndarray) -> np.ndarray:
        phi = gaussian_activations(X, self.centres_, self.sigmas_)
        if self.bias:
            phi = np.hstack([phi, np.ones((len(phi), 1))])
        return phi

    def fit(self, X: Any, Y: Any, X_val: Any = None, Y_val: Any = None) -> Self:
        """Train on ``(X, Y)``; the stopping rule watches a validation set.

        Without ``X_val`` and ``Y_val`` the validation set is ``validation_fraction`` of
        ``(X, Y)``, drawn (:func:`validation_split`) from the network's Generator before
        anything else; with them (the :class:`~subsymbolic.prediction.PerceptionPredictor`'s
        90/10 split, made once per action) all of ``(X, Y)`` is trained on.

        Parameters
        ----------
        X, Y
            Inputs ``(n, n_features)`` and targets ``(n, n_outputs)``.
        X_val, Y_val
            Optional validation inputs and targets, with the same numbers of columns (both or
            neither).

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
        X = as_matrix("X", X)
        Y = as_matrix("Y", Y)
        if len(X) != len(Y):
            raise InputError(f"X has {len(X)} samples but Y has {len(Y)}")
        rng = np.random.default_rng(self.random_state)
        if X_val is None and Y_val is None:
            train, val = validation_split(len(X), self.validation_fraction, rng)
            if len(val) < 1 or len(train) < 1:
                raise InputError(
                    f"a {self.validation_fraction:.0%} validation split of {len(X)} samples "
                    f"leaves {len(val)} validation and {len(train)} training samples; at least "
                    "one of each is needed",
                    "validation_fraction",
                )
            X, Y, X_val, Y_val = X[train], Y[train], X[val], Y[val]
        elif X_val is None or Y_val is None:
            raise InputError("give both X_val and Y_val, or neither (validation_fraction)")
        X_val = as_matrix("X_val", X_val)
        Y_val = as_matrix("Y_val", Y_val)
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
        centres = np.ascontiguousarray(X[rng.choice(n, size=self.n_hidden, replace=False)])
        if self.competitive_iterations > 0:
            orders = permutations(rng, self.competitive_iterations, n)
            rates = competitive_rates(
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
            orders = permutations(rng, rows, n)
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
            "train_rms": np.array([rms(phi_train @ W0, Y), rms(phi_train @ W, Y)]),
            "val_rms": np.array([rms(phi_val @ W0, Y_val), rms(phi_val @ W, Y_val)]),
        }
        self.n_iterations_ = 1
        self.best_iteration_ = 1
        self.stop_reason_ = "closed_form"

    # ---- use -------------------------------------------------------------------------------

    def _check_fitted(self) -> None:
        check_is_fitted(self, "weights_", "fit() or from_arrays()")

    def predict(self, X: Any) -> np.ndarray:
        """Predicted outputs ``(n, n_outputs)``; a single 1-D input gives a 1-D output.

        Examples
        --------
        >>> import numpy as np
        >>> X = np.linspace(0, 1, 40)[:, None]
        >>> net = RBFNetwork(4, solver="lstsq", random_state=0).fit(X, 2 * X)
        >>> net.predict(np.array([0.5])).shape
        (1,)
        """
        self._check_fitted()
        single = np.ndim(X) == 1
        M = as_matrix("X", X, allow_1d=True)
        if M.shape[1] != self.n_features_in_:
            raise InputError(
                f"X has {M.shape[1]} features, the network expects {self.n_features_in_}"
            )
        out: np.ndarray = self._activations(M) @ self.weights_
        return out[0] if single else out

    def rms(self, X: Any, Y: Any) -> float:
        """RMS prediction error on ``(X, Y)`` (root of the mean over samples and outputs)."""
        pred = self.predict(as_matrix("X", X))
        target = as_matrix("Y", Y)
        if target.shape != pred.shape:
            raise InputError(f"Y has shape {target.shape}, predictions have {pred.shape}")
        return rms(pred, target)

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

        def get(name: str, *, unrecorded: bool = False) -> np.ndarray:
            """The array ``name``, finite (``unrecorded``: NaN allowed, +-inf not)."""
            key = prefix + name
            arr = stored_array(arrays, key, path)
            if arr.dtype.kind not in "biuf":
                raise InputError(f"array {key!r} must be numeric, got dtype {arr.dtype}", path)
            if not np.all(np.isfinite(arr) | (unrecorded & np.isnan(arr))):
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
        # NaN: an epoch whose training RMS was not computed (training_curve=False)
        train_rms = get("train_rms", unrecorded=True).astype(np.float64)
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
        if np.isnan(train_rms[best]):
            raise InputError(
                f"array {prefix}train_rms has no value for the kept iteration {best}", path
            )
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
        net.training_curve = not bool(np.isnan(train_rms).any())
        net.n_iterations_ = n_iter
        net.best_iteration_ = best
        net.stop_reason_ = _STOP_NAMES[code]
        return net


#: The constructor's parameters that are :class:`~subsymbolic.config.RbfConfig` fields (same
#: names): what :meth:`RBFNetwork.from_config` passes on.
CONFIG_PARAMETERS: tuple[str, ...] = tuple(
    name for name in inspect.signature(RBFNetwork.__init__).parameters
    if name in RbfConfig.model_fields
)
