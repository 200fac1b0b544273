"""Numba kernels of the RBF training loops (paper, section 4.2, equations 1 and 2).

The kernels are deterministic: every random choice (the order in which samples are presented) is
drawn in Python from the caller's :class:`numpy.random.Generator` and passed in as index arrays.

* :func:`competitive_learning` -- equation 1, winner-only updates of the centres.
* :func:`delta_rule_epochs` -- equation 2, online delta-rule updates of the output weights, with the
  training / validation RMS evaluated after every epoch and the paper's stopping rule applied.
* :func:`stop_step` -- one step of the stopping rule, shared by the kernel and by
  :func:`scan_stopping` (which applies it to a whole validation curve).

RMS is ``sqrt(mean over samples and outputs of the squared error)``.
"""

from __future__ import annotations

import numba
import numpy as np

#: Stop codes written by :func:`delta_rule_epochs` (0 means "still training").
CONTINUE = 0
STOP_RISING = 1
STOP_PATIENCE = 2
STOP_DIVERGED = 3
STOP_MAX_ITERATIONS = 4

#: LLVM fast-math flags of the delta-rule loops: reassociation (so the dot products vectorise with
#: several accumulators) and fused multiply-add. No "nnan"/"ninf": divergence must stay detectable.
_FASTMATH = {"reassoc", "contract"}

#: The fewest hidden units for which :func:`_delta_epoch` updates two weight rows per pass.
_PAIRED_FROM = 16

#: Indices into the integer state vector of :func:`delta_rule_epochs`.
I_RISING, I_SINCE_BEST, I_CODE, I_BEST_ITER, I_EPOCH = 0, 1, 2, 3, 4
#: Indices into the float state vector of :func:`delta_rule_epochs`.
F_PREV_VAL, F_BEST_VAL = 0, 1


@numba.njit(cache=True, nogil=True)
def competitive_learning(
    centres: np.ndarray, X: np.ndarray, orders: np.ndarray, etas: np.ndarray
) -> None:
    """Update ``centres`` in place by winner-only competitive learning (paper, eq. 1).

    For every iteration ``t`` and every sample index ``i`` in ``orders[t]`` (in that order), the
    centre nearest to ``X[i]`` in Euclidean distance (ties: the lowest index) moves towards it:
    ``c_w += etas[t] * (X[i] - c_w)``.

    Parameters
    ----------
    centres
        ``(K, d)`` float64 array, modified in place.
    X
        ``(n, d)`` float64 training inputs.
    orders
        ``(iterations, n)`` integer array; row ``t`` is the presentation order of iteration ``t``.
    etas
        ``(iterations,)`` learning rates.
    """
    n_centres, d = centres.shape
    for t in range(orders.shape[0]):
        eta = etas[t]
        for s in range(orders.shape[1]):
            i = orders[t, s]
            winner = 0
            best = np.inf
            for k in range(n_centres):
                acc = 0.0
                for j in range(d):
                    diff = X[i, j] - centres[k, j]
                    acc += diff * diff
                if acc < best:
                    best = acc
                    winner = k
            for j in range(d):
                centres[winner, j] += eta * (X[i, j] - centres[winner, j])


@numba.njit(cache=True, nogil=True, fastmath=_FASTMATH)
def rms_error(phi: np.ndarray, Y: np.ndarray, WT: np.ndarray) -> float:
    """RMS of ``phi @ WT.T - Y`` over all samples and outputs.

    ``WT`` is the *transposed* weight matrix ``(n_outputs, n_hidden)``, so every output is a
    contiguous dot product.
    """
    n, n_hidden = phi.shape
    m = Y.shape[1]
    total = 0.0
    for i in range(n):
        for j in range(m):
            acc = 0.0
            for k in range(n_hidden):
                acc += phi[i, k] * WT[j, k]
            e = Y[i, j] - acc
            total += e * e
    return float(np.sqrt(total / (n * m)))


@numba.njit(cache=True, nogil=True)
def stop_step(
    val: float,
    prev_val: float,
    best_val: float,
    rising: int,
    since_best: int,
    stop_rising: int,
    stop_patience: int,
) -> tuple[bool, int, int, int]:
    """Advance the stopping rule by one epoch whose validation RMS is ``val``.

    Returns ``(improved, rising, since_best, code)``: ``improved`` when ``val`` is strictly
    below ``best_val``; ``rising`` counts consecutive epochs with a strictly higher validation
    error than the epoch before; ``since_best`` counts epochs without improvement; ``code`` is
    :data:`STOP_RISING` once ``rising >= stop_rising``, else :data:`STOP_PATIENCE` once
    ``since_best >= stop_patience``, :data:`STOP_DIVERGED` for a non-finite ``val``, else
    :data:`CONTINUE`.
    """
    if not np.isfinite(val):
        return False, rising, since_best, STOP_DIVERGED
    rising = rising + 1 if val > prev_val else 0
    improved = val < best_val
    since_best = 0 if improved else since_best + 1
    code = CONTINUE
    if rising >= stop_rising:
        code = STOP_RISING
    elif since_best >= stop_patience:
        code = STOP_PATIENCE
    return improved, rising, since_best, code


@numba.njit(cache=True, nogil=True, fastmath=_FASTMATH)
def _delta_epoch(
    phi: np.ndarray, Y: np.ndarray, WT: np.ndarray, order: np.ndarray, eta_o: float, err: np.ndarray
) -> None:
    """One online delta-rule epoch over the samples ``order`` (eq. 2), updating ``WT`` in place.

    Sample ``s`` computes ``o = WT @ phi[order[s]]`` and ``err = eta_o * (tau - o)``, then
    ``WT += outer(err, phi[order[s]])``. To read the weights once per sample, the update of
    sample ``s`` and the output of sample ``s + 1`` are done in the same pass over ``WT``; the
    arithmetic is the same as doing them one after the other.

    Each output's row of ``WT`` only ever meets its own error, so two rows share one pass over
    ``k`` (:func:`_update_two_rows`): the same operations on each row, while the two rows' sums
    are independent chains the processor overlaps (a lone row's sum waits on its own additions),
    and the samples' two rows of ``phi`` are read once for both: an epoch (620 samples, 16
    outputs) 10-20 % faster than one row at a time from 50 units on AVX2, 19-28 % on AVX-512.
    With reassociation the compiler picks each loop's
    order of additions (by vector width and unrolling), so a pair's sums need not be a lone
    row's: on AVX2 they were, bit for bit, for 1-400 units and 1-17 outputs; on AVX-512 (AMD
    EPYC, family 26) not from 16 units -- the weights of the paper's model moved by at most
    3e-15 against one row at a time, and not one of the 1,650 runs of ``reproduce`` changed.
    Either order is as exact (``test_delta_rule_matches_numpy``); the weights are the same on
    every run on one machine, whatever the executor, and a row paired or alone agrees to
    rounding (``test_each_output_row_trains_as_it_would_alone``).
    """
    m, n_hidden = WT.shape
    n = order.shape[0]
    if n == 0:
        return
    i = order[0]
    for j in range(m):
        acc = 0.0
        for k in range(n_hidden):
            acc += phi[i, k] * WT[j, k]
        err[j] = eta_o * (Y[i, j] - acc)
    # rows one at a time below _PAIRED_FROM units: there a pair is no faster (and, on AVX2,
    # its order of additions differed from a lone row's)
    paired = m - m % 2 if n_hidden >= _PAIRED_FROM else 0
    for s in range(1, n):
        prev = i
        i = order[s]
        for j in range(0, paired, 2):
            _update_two_rows(phi, Y, WT, prev, i, j, eta_o, err)
        for j in range(paired, m):
            ej = err[j]
            acc = 0.0
            for k in range(n_hidden):
                w = WT[j, k] + ej * phi[prev, k]
                WT[j, k] = w
                acc += phi[i, k] * w
            err[j] = eta_o * (Y[i, j] - acc)
    for j in range(m):
        ej = err[j]
        for k in range(n_hidden):
            WT[j, k] += ej * phi[i, k]


@numba.njit(cache=True, nogil=True, fastmath=_FASTMATH, inline="always")
def _update_two_rows(
    phi: np.ndarray,
    Y: np.ndarray,
    WT: np.ndarray,
    prev: int,
    i: int,
    j: int,
    eta_o: float,
    err: np.ndarray,
) -> None:
    """Rows ``j`` and ``j + 1`` of :func:`_delta_epoch`'s pass: sample ``prev``'s update, then
    sample ``i``'s errors."""
    e0 = err[j]
    e1 = err[j + 1]
    a0 = 0.0
    a1 = 0.0
    for k in range(WT.shape[1]):
        p = phi[prev, k]
        q = phi[i, k]
        w0 = WT[j, k] + e0 * p
        w1 = WT[j + 1, k] + e1 * p
        WT[j, k] = w0
        WT[j + 1, k] = w1
        a0 += q * w0
        a1 += q * w1
    err[j] = eta_o * (Y[i, j] - a0)
    err[j + 1] = eta_o * (Y[i, j + 1] - a1)


@numba.njit(cache=True, nogil=True, fastmath=_FASTMATH)
def delta_rule_epochs(
    phi_train: np.ndarray,
    Y_train: np.ndarray,
    phi_val: np.ndarray,
    Y_val: np.ndarray,
    WT: np.ndarray,
    WT_best: np.ndarray,
    orders: np.ndarray,
    eta_o: float,
    stop_rising: int,
    stop_patience: int,
    max_iterations: int,
    istate: np.ndarray,
    fstate: np.ndarray,
    train_rms: np.ndarray,
    val_rms: np.ndarray,
    track_train: bool = True,
) -> int:
    """Run up to ``len(orders)`` delta-rule epochs (paper, eq. 2), stopping by the paper's rule.

    ``WT`` is the transposed weight matrix ``(n_outputs, n_hidden)`` (``WT[j, k] = w_kj``),
    updated in place. One epoch presents every training sample once, in the order ``orders[e]``;
    for each sample the outputs ``o_j = sum_k w_kj phi_k`` are computed, then every weight moves
    by ``w_kj += eta_o * (tau_j - o_j) * phi_k``. After the epoch the training and validation RMS
    are written to ``train_rms[epoch]`` / ``val_rms[epoch]`` (epoch counted from 1; index 0 holds
    the initial weights' errors, written by the caller) and :func:`stop_step` is applied.
    ``WT_best`` receives a copy of the weights whenever the validation RMS improves.

    ``istate`` (int64: rising, since_best, code, best_iter, epoch) and ``fstate`` (float64:
    prev_val, best_val) carry the stopping rule across calls, so a caller can draw the orders in
    chunks. With ``track_train`` false the training RMS is not computed (left as it is in
    ``train_rms``), which saves a third of an epoch's work when only the stopping rule matters.
    Returns the number of epochs run in this call.
    """
    err = np.empty(Y_train.shape[1])
    done = 0
    for e in range(orders.shape[0]):
        if istate[I_CODE] != CONTINUE:
            break
        if istate[I_EPOCH] >= max_iterations:
            istate[I_CODE] = STOP_MAX_ITERATIONS
            break
        _delta_epoch(phi_train, Y_train, WT, orders[e], eta_o, err)
        done += 1
        epoch = istate[I_EPOCH] + 1
        istate[I_EPOCH] = epoch
        if track_train:
            train_rms[epoch] = rms_error(phi_train, Y_train, WT)
        va = rms_error(phi_val, Y_val, WT)
        val_rms[epoch] = va
        improved, rising, since_best, code = stop_step(
            va,
            fstate[F_PREV_VAL],
            fstate[F_BEST_VAL],
            istate[I_RISING],
            istate[I_SINCE_BEST],
            stop_rising,
            stop_patience,
        )
        istate[I_RISING] = rising
        istate[I_SINCE_BEST] = since_best
        istate[I_CODE] = code
        fstate[F_PREV_VAL] = va
        if improved:
            fstate[F_BEST_VAL] = va
            istate[I_BEST_ITER] = epoch
            # element by element: a slice assignment compiles NumPy's shape-mismatch message
            # (string formatting), ~2.8 s of this kernel's ~3.9 s cold compile
            for r in range(WT.shape[0]):
                for c in range(WT.shape[1]):
                    WT_best[r, c] = WT[r, c]
        if code == CONTINUE and epoch >= max_iterations:
            istate[I_CODE] = STOP_MAX_ITERATIONS
    return done


def scan_stopping(
    val_rms: np.ndarray, stop_rising: int, stop_patience: int, max_iterations: int | None = None
) -> tuple[int, int, int]:
    """Apply the stopping rule to a whole validation curve.

    ``val_rms[0]`` is the error before training, ``val_rms[e]`` the error after epoch ``e``.
    Returns ``(stop_epoch, best_epoch, code)``: the epoch after which training stops, the epoch
    with the lowest validation error up to then (first one on ties) and the stop code. A curve
    that ends without the rule firing stops at its last epoch with :data:`STOP_MAX_ITERATIONS`.

    Examples
    --------
    >>> import numpy as np
    >>> curve = np.r_[np.linspace(1.0, 0.5, 6), np.linspace(0.51, 0.8, 12)]
    >>> scan_stopping(curve, stop_rising=10, stop_patience=200)
    (15, 5, 1)
    """
    v = np.asarray(val_rms, dtype=np.float64)
    last = len(v) - 1 if max_iterations is None else min(len(v) - 1, max_iterations)
    prev = best = float(v[0])
    best_epoch = 0
    rising = since_best = 0
    for epoch in range(1, last + 1):
        improved, rising, since_best, code = stop_step(
            float(v[epoch]), prev, best, rising, since_best, stop_rising, stop_patience
        )
        prev = float(v[epoch])
        if improved:
            best = prev
            best_epoch = epoch
        if code != CONTINUE:
            return epoch, best_epoch, int(code)
    return last, best_epoch, STOP_MAX_ITERATIONS
