"""RBFNetwork: the Numba kernels against plain NumPy references, the stopping rule, widths, fits."""

from __future__ import annotations

from collections.abc import Callable

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st
from scipy.spatial.distance import cdist

from subsymbolic.errors import InputError
from subsymbolic.prediction import RBFNetwork, gaussian_activations, rbf_widths
from subsymbolic.prediction import _rbf_kernels as kern
from subsymbolic.prediction.network import _CHUNK_EPOCHS

# ----------------------------------------------------------------------------------------------
# Plain NumPy references (written from the paper's equations, independent of the kernels)
# ----------------------------------------------------------------------------------------------


def ref_competitive(
    centres: np.ndarray, X: np.ndarray, orders: np.ndarray, etas: np.ndarray
) -> np.ndarray:
    c = centres.copy()
    for t, order in enumerate(orders):
        for i in order:
            w = int(np.argmin(np.linalg.norm(c - X[i], axis=1)))  # eq. 1: winner only
            c[w] = c[w] + etas[t] * (X[i] - c[w])
    return c


def ref_rms(phi: np.ndarray, Y: np.ndarray, W: np.ndarray) -> float:
    return float(np.sqrt(np.mean((phi @ W - Y) ** 2)))


def ref_epoch(
    phi: np.ndarray, Y: np.ndarray, W: np.ndarray, order: np.ndarray, eta: float
) -> np.ndarray:
    W = W.copy()
    for i in order:
        o = phi[i] @ W
        W = W + eta * np.outer(phi[i], Y[i] - o)  # eq. 2: w_kj += eta (tau_j - o_j) phi_k
    return W


def ref_fires(val: list[float], e: int, rising_n: int, patience: int, max_it: int) -> str | None:
    """Whether the rule stops after epoch ``e``, by the paper's wording, recomputed from scratch."""
    if not np.isfinite(val[e]):
        return "diverged"
    rising = 0
    while rising < e and val[e - rising] > val[e - rising - 1]:
        rising += 1
    since_best = e - int(np.argmin(val[: e + 1]))  # argmin: first of equal minima
    if rising >= rising_n:
        return "rising"
    if since_best >= patience:
        return "patience"
    return "max_iterations" if e >= max_it else None


def ref_stop(val: list[float], rising_n: int, patience: int, max_it: int) -> tuple[int, int, str]:
    """Stop epoch, kept epoch (lowest validation error so far) and reason of a curve."""
    for e in range(1, len(val)):
        reason = ref_fires(val, e, rising_n, patience, max_it)
        if reason is not None:
            finite = np.where(np.isfinite(val[: e + 1]), val[: e + 1], np.inf)
            return e, int(np.argmin(finite)), reason
    raise AssertionError("curve too short")


def ref_fit(
    X: np.ndarray,
    Y: np.ndarray,
    Xv: np.ndarray,
    Yv: np.ndarray,
    *,
    n_hidden: int,
    seed: int,
    max_it: int,
    rising: int = 10,
    patience: int = 200,
    bias: bool = False,
) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray, np.ndarray, int, int, str]:
    """The whole of RBFNetwork.fit in NumPy, drawing the random numbers in the documented order."""
    rng = np.random.default_rng(seed)
    n = len(X)
    c = X[rng.choice(n, size=n_hidden, replace=False)]
    orders = rng.permuted(np.tile(np.arange(n), (50, 1)), axis=1)
    c = ref_competitive(c, X, orders, np.maximum(0.05 - 0.001 * np.arange(50), 0))
    d = cdist(c, c)
    np.fill_diagonal(d, np.inf)
    sig = 0.5 * d.min(axis=1)
    phi = np.exp(-(cdist(X, c) ** 2) / (2 * sig**2))
    phiv = np.exp(-(cdist(Xv, c) ** 2) / (2 * sig**2))
    if bias:
        phi, phiv = np.c_[phi, np.ones(n)], np.c_[phiv, np.ones(len(Xv))]
    W = rng.uniform(-1e-4, 1e-4, size=(phi.shape[1], Y.shape[1]))
    weights, tr, va = [W], [ref_rms(phi, Y, W)], [ref_rms(phiv, Yv, W)]
    reason = None
    while reason is None:
        rows = min(_CHUNK_EPOCHS, max_it - (len(va) - 1))
        for order in rng.permuted(np.tile(np.arange(n), (rows, 1)), axis=1):
            W = ref_epoch(phi, Y, W, order, 0.01)
            weights.append(W)
            tr.append(ref_rms(phi, Y, W))
            va.append(ref_rms(phiv, Yv, W))
            reason = ref_fires(va, len(va) - 1, rising, patience, max_it)
            if reason is not None:
                break
    best = int(np.argmin(va))
    return c, sig, weights[best], np.array(tr), np.array(va), len(va) - 1, best, reason


def smooth_data(n: int, seed: int) -> tuple[np.ndarray, np.ndarray]:
    rng = np.random.default_rng(seed)
    X = rng.uniform(0, 1, (n, 2))
    return X, np.c_[np.sin(2 * np.pi * X[:, 0]), np.cos(2 * np.pi * X[:, 1])]


# ----------------------------------------------------------------------------------------------
# Kernels against the references
# ----------------------------------------------------------------------------------------------


@settings(max_examples=25, deadline=None)
@given(
    seed=st.integers(0, 2**32 - 1),
    n=st.integers(2, 30),
    k=st.integers(1, 8),
    d=st.integers(1, 5),
    iters=st.integers(1, 4),
)
def test_competitive_learning_matches_numpy(seed: int, n: int, k: int, d: int, iters: int) -> None:
    rng = np.random.default_rng(seed)
    X = rng.normal(size=(n, d))
    centres = rng.normal(size=(k, d))
    orders = rng.integers(0, n, size=(iters, n))  # any order, repeats allowed
    etas = rng.uniform(0, 0.5, size=iters)
    got = centres.copy()
    kern.competitive_learning(got, X, orders, etas)
    np.testing.assert_allclose(got, ref_competitive(centres, X, orders, etas), rtol=0, atol=1e-9)


@settings(max_examples=25, deadline=None)
@given(
    seed=st.integers(0, 2**32 - 1),
    n=st.integers(1, 25),
    k=st.integers(1, 40),  # past the vector widths (AVX2: 4 doubles, AVX-512: 8) and unrolling
    m=st.integers(1, 5),
    epochs=st.integers(1, 5),
)
def test_delta_rule_matches_numpy(seed: int, n: int, k: int, m: int, epochs: int) -> None:
    rng = np.random.default_rng(seed)
    phi = rng.uniform(0, 1, (n, k)) * (rng.uniform(size=(n, k)) > 0.3)
    Y = rng.normal(size=(n, m))
    phiv, Yv = rng.uniform(0, 1, (3, k)), rng.normal(size=(3, m))
    W0 = rng.uniform(-0.1, 0.1, (k, m))
    orders = rng.integers(0, n, size=(epochs, n))
    WT = W0.T.copy()  # (a transposed vector may be a view; keep W0 intact)
    istate = np.zeros(5, dtype=np.int64)
    fstate = np.array([np.inf, np.inf])
    tr, va = np.full(epochs + 1, np.nan), np.full(epochs + 1, np.nan)
    done = kern.delta_rule_epochs(
        phi, Y, phiv, Yv, WT, WT.copy(), orders, 0.05, 10**6, 10**6, 10**6, istate, fstate, tr, va
    )
    assert done == epochs
    W = W0
    for e, order in enumerate(orders, start=1):
        W = ref_epoch(phi, Y, W, order, 0.05)
        assert tr[e] == pytest.approx(ref_rms(phi, Y, W), abs=1e-9)
        assert va[e] == pytest.approx(ref_rms(phiv, Yv, W), abs=1e-9)
    np.testing.assert_allclose(WT.T, W, rtol=0, atol=1e-9)


@settings(max_examples=20, deadline=None)
@given(
    seed=st.integers(0, 2**32 - 1),
    k=st.sampled_from([1, 7, 10, 15, 16, 17, 25, 50, 199, 250, 300]),
    m=st.integers(1, 17),
)
def test_each_output_row_trains_as_it_would_alone(seed: int, k: int, m: int) -> None:
    """An output's row of the weights only ever meets its own error, so training all rows must
    give, row by row, the weights of training that row alone. The epoch updates the rows in
    pairs from 16 units; with reassociation the compiler picks a pair's order of additions and a
    lone row's separately (on AVX2 they agreed bit for bit, on AVX-512 they differ from 16
    units), so the rows agree to rounding -- and a pair that met another row's error, or skipped
    a row, would be off by far more. The same call twice gives the same bits. The step is small
    enough to converge (``eta * |phi|^2 <= 0.5``): a diverging rule would blow rounding up."""
    rng = np.random.default_rng(seed)
    n = 40
    phi = rng.uniform(0, 1, (n, k))
    Y = rng.normal(size=(n, m))
    W0 = rng.uniform(-0.1, 0.1, (m, k))
    orders = np.stack([rng.permutation(n) for _ in range(3)])
    eta = 0.5 / k
    together = W0.copy()
    again = W0.copy()
    err = np.empty(m)
    for order in orders:
        kern._delta_epoch(phi, Y, together, order, eta, err)
        kern._delta_epoch(phi, Y, again, order, eta, err)
    assert np.array_equal(together, again)
    for j in range(m):
        alone = W0[j : j + 1].copy()
        one = np.empty(1)
        for order in orders:
            kern._delta_epoch(phi, np.ascontiguousarray(Y[:, j : j + 1]), alone, order, eta, one)
        np.testing.assert_allclose(together[j], alone[0], rtol=0, atol=1e-12,
                                   err_msg=f"row {j} of {m}, {k} units")


@pytest.mark.parametrize(
    ("bias", "val_sign", "patience", "max_it", "reason"),
    [
        (False, 1.0, 30, 150, "max_iterations"),
        (True, 1.0, 30, 150, "max_iterations"),
        (False, 1.0, 3, 400, "patience"),
        (False, -1.0, 200, 400, "rising"),
    ],
)
def test_fit_matches_numpy_reference_end_to_end(
    bias: bool, val_sign: float, patience: int, max_it: int, reason: str
) -> None:
    X, Y = smooth_data(40, 0)
    Xv, Yv = smooth_data(12, 1)
    Yv = val_sign * Yv
    net = RBFNetwork(6, max_iterations=max_it, stop_patience=patience, bias=bias, random_state=7)
    net.fit(X, Y, Xv, Yv)
    c, sig, W, tr, va, epoch, best, ref_reason = ref_fit(
        X, Y, Xv, Yv, n_hidden=6, seed=7, max_it=max_it, patience=patience, bias=bias
    )
    assert ref_reason == reason  # the case exercises the intended branch of the rule
    np.testing.assert_allclose(net.centres_, c, atol=1e-9, rtol=0)
    np.testing.assert_allclose(net.sigmas_, sig, atol=1e-9, rtol=0)
    assert (net.n_iterations_, net.best_iteration_, net.stop_reason_) == (epoch, best, reason)
    np.testing.assert_allclose(net.history_["train_rms"], tr, atol=1e-9, rtol=0)
    np.testing.assert_allclose(net.history_["val_rms"], va, atol=1e-9, rtol=0)
    np.testing.assert_allclose(net.weights_, W, atol=1e-9, rtol=0)


# ----------------------------------------------------------------------------------------------
# Stopping rule
# ----------------------------------------------------------------------------------------------


def test_stops_after_ten_consecutive_rises() -> None:
    curve = np.r_[np.linspace(1.0, 0.5, 31), 0.5 + 0.01 * np.arange(1, 20)]  # minimum at 30
    assert kern.scan_stopping(curve, 10, 200) == (40, 30, kern.STOP_RISING)


def test_a_flat_step_or_a_drop_resets_the_rising_count() -> None:
    rises9 = list(0.5 + 0.01 * np.arange(1, 10))
    curve = np.array(
        [1.0, 0.5, *rises9, rises9[-1], *rises9, 0.4, *(0.4 + 0.01 * np.arange(1, 11))]
    )
    stop, best, code = kern.scan_stopping(curve, 10, 200)
    assert code == kern.STOP_RISING
    assert curve[best] == 0.4 and stop == best + 10


def test_stops_when_no_improvement_for_patience_epochs() -> None:
    # best at epoch 5, then an alternating plateau above it (never 10 rises in a row)
    curve = np.r_[np.linspace(1.0, 0.3, 6), np.tile([0.35, 0.34], 150)]
    assert kern.scan_stopping(curve, 10, 200) == (205, 5, kern.STOP_PATIENCE)


def test_max_iterations_and_divergence() -> None:
    curve = np.linspace(1.0, 0.1, 50)
    assert kern.scan_stopping(curve, 10, 200, max_iterations=20) == (
        20,
        20,
        kern.STOP_MAX_ITERATIONS,
    )
    curve[7] = np.nan
    assert kern.scan_stopping(curve, 10, 200) == (7, 6, kern.STOP_DIVERGED)


@settings(max_examples=200, deadline=None)
@given(
    vals=st.lists(st.sampled_from([0.1, 0.2, 0.3, 0.4, 0.5]), min_size=2, max_size=60),
    rising=st.integers(1, 5),
    patience=st.integers(1, 8),
)
def test_stopping_rule_matches_the_papers_wording(
    vals: list[float], rising: int, patience: int
) -> None:
    max_it = len(vals) - 1
    stop, best, code = kern.scan_stopping(np.array(vals), rising, patience, max_it)
    names = {1: "rising", 2: "patience", 3: "diverged", 4: "max_iterations"}
    assert (stop, best, names[code]) == ref_stop(vals, rising, patience, max_it)


def test_training_with_rising_validation_keeps_the_initial_weights() -> None:
    X, Y = smooth_data(60, 2)
    Xv, _ = smooth_data(15, 3)
    Yv = np.full((15, 2), -3.0)  # training pushes the outputs away from these targets
    net = RBFNetwork(10, random_state=0).fit(X, Y + 5.0, Xv, Yv)
    assert net.stop_reason_ == "rising"
    assert net.n_iterations_ == 10 and net.best_iteration_ == 0
    assert np.all(np.abs(net.weights_) <= 1e-4)  # the initial weights
    assert net.rms(Xv, Yv) == pytest.approx(net.history_["val_rms"][0], abs=1e-12)
    assert np.all(np.diff(net.history_["val_rms"]) > 0)


def test_the_best_weights_are_kept() -> None:
    X, Y = smooth_data(80, 4)
    Xv, Yv = smooth_data(20, 5)
    net = RBFNetwork(15, stop_patience=40, random_state=3).fit(X, Y, Xv + 0.03, Yv)
    hist = net.history_
    assert len(hist["val_rms"]) == len(hist["train_rms"]) == net.n_iterations_ + 1
    assert net.best_iteration_ == int(np.argmin(hist["val_rms"]))
    assert net.best_iteration_ < net.n_iterations_
    assert net.rms(Xv + 0.03, Yv) == pytest.approx(hist["val_rms"].min(), abs=1e-12)
    assert net.rms(X, Y) == pytest.approx(hist["train_rms"][net.best_iteration_], abs=1e-12)


def test_a_huge_iteration_cap_only_keeps_the_epochs_run() -> None:
    X, Y = smooth_data(30, 13)
    net = RBFNetwork(5, max_iterations=10**12, stop_patience=5, random_state=0).fit(X, Y, X, Y)
    assert net.stop_reason_ in ("patience", "rising")
    assert len(net.history_["val_rms"]) == net.n_iterations_ + 1
    assert np.all(np.isfinite(net.history_["val_rms"]))


def test_divergence_stops_and_keeps_finite_weights() -> None:
    X, Y = smooth_data(40, 6)
    net = RBFNetwork(10, sigma_factor=100.0, eta_o=5.0, random_state=0).fit(X, Y, X, Y)
    assert net.stop_reason_ == "diverged"
    assert np.all(np.isfinite(net.weights_))
    assert np.all(np.isfinite(net.predict(X)))


# ----------------------------------------------------------------------------------------------
# Widths, activations, fitting quality
# ----------------------------------------------------------------------------------------------


def test_sigma_is_half_the_distance_to_the_nearest_other_centre() -> None:
    X, Y = smooth_data(50, 7)
    net = RBFNetwork(12, max_iterations=3, random_state=1).fit(X, Y, X[:5], Y[:5])
    c = net.centres_
    brute = [min(np.linalg.norm(c[k] - c[j]) for j in range(len(c)) if j != k) for k in range(12)]
    np.testing.assert_allclose(net.sigmas_, 0.5 * np.array(brute), rtol=1e-12)


def test_sigma_guards_duplicate_and_single_centres() -> None:
    c = np.array([[0.0, 0.0], [0.0, 0.0], [3.0, 4.0], [3.0, 5.0]])
    np.testing.assert_allclose(rbf_widths(c), [0.5, 0.5, 0.5, 0.5])  # duplicates -> smallest 1.0
    X = np.array([[1.0, 0.0], [-1.0, 0.0], [0.0, 3.0]])  # RMS distance to the centre: sqrt(11/3)
    np.testing.assert_allclose(rbf_widths(np.zeros((1, 2)), 0.5, X), [0.5 * np.sqrt(11 / 3)])
    np.testing.assert_allclose(rbf_widths(np.ones((3, 2)), 0.5, np.ones((4, 2))), [0.5] * 3)
    assert np.all(rbf_widths(np.ones((2, 2)), 0.5) > 0)


def test_duplicate_training_inputs_still_train() -> None:
    X = np.repeat(np.array([[0.0], [1.0], [2.0]]), 5, axis=0)
    Y = X**2
    net = RBFNetwork(6, random_state=0).fit(X, Y, X, Y)
    assert np.all(net.sigmas_ > 0) and np.all(np.isfinite(net.weights_))


def test_gaussian_activation_formula() -> None:
    rng = np.random.default_rng(0)
    X, c, s = rng.normal(size=(5, 3)), rng.normal(size=(4, 3)), rng.uniform(0.5, 2, 4)
    want = np.exp(-((X[:, None, :] - c[None]) ** 2).sum(-1) / (2 * s**2))
    np.testing.assert_allclose(gaussian_activations(X, c, s), want, rtol=1e-12)


@pytest.mark.parametrize(
    "kw", [{}, {"bias": True}, {"solver": "lstsq"}, {"solver": "lstsq", "ridge": 1e-6}]
)
def test_fits_a_smooth_function_better_than_the_mean(kw: dict) -> None:
    X, Y = smooth_data(300, 8)
    Xv, Yv = smooth_data(60, 9)
    net = RBFNetwork(40, random_state=1, **kw).fit(X, Y, Xv, Yv)
    mean_rms = np.sqrt(np.mean((Yv - Y.mean(axis=0)) ** 2))
    assert net.rms(Xv, Yv) < 0.35 * mean_rms
    if kw.get("solver") == "lstsq":
        assert net.stop_reason_ == "closed_form" and net.best_iteration_ == 1


def test_same_seed_same_network_other_seed_other_network() -> None:
    X, Y = smooth_data(60, 10)
    a = RBFNetwork(8, max_iterations=30, random_state=5).fit(X, Y, X[:9], Y[:9])
    b = RBFNetwork(8, max_iterations=30, random_state=5).fit(X, Y, X[:9], Y[:9])
    c = RBFNetwork(8, max_iterations=30, random_state=6).fit(X, Y, X[:9], Y[:9])
    np.testing.assert_array_equal(a.weights_, b.weights_)
    assert not np.array_equal(a.centres_, c.centres_)


def test_predict_shapes() -> None:
    X, Y = smooth_data(30, 11)
    net = RBFNetwork(5, max_iterations=5, random_state=0).fit(X, Y, X, Y)
    assert net.predict(X).shape == (30, 2)
    assert net.predict(X[0]).shape == (2,)
    np.testing.assert_allclose(net.predict(X[3]), net.predict(X)[3])


def test_competitive_rates_follow_the_paper() -> None:
    from subsymbolic.prediction.rbf_math import competitive_rates as _competitive_rates

    rates = _competitive_rates(50, 0.05, 0.001)
    assert (
        rates[0] == 0.05 and rates[1] == pytest.approx(0.049) and rates[-1] == pytest.approx(0.001)
    )
    assert _competitive_rates(60, 0.05, 0.001)[-1] == 0.0


# ----------------------------------------------------------------------------------------------
# Input validation
# ----------------------------------------------------------------------------------------------


@pytest.mark.parametrize(
    ("make", "match"),
    [
        (lambda X, Y: RBFNetwork(0).fit(X, Y, X, Y), "n_hidden"),
        (lambda X, Y: RBFNetwork(11).fit(X, Y, X, Y), "only 10 training samples"),
        (lambda X, Y: RBFNetwork(3).fit(X, Y[:9], X, Y), "samples"),
        (lambda X, Y: RBFNetwork(3).fit(X, Y, X[:, :1], Y), "features"),
        (lambda X, Y: RBFNetwork(3).fit(X, Y, X, Y[:, :1]), "outputs"),
        (lambda X, Y: RBFNetwork(3).fit(np.where(X > 0.5, np.nan, X), Y, X, Y), "non-finite"),
        (lambda X, Y: RBFNetwork(3).fit(X, Y, X, np.full_like(Y, np.inf)), "non-finite"),
        (lambda X, Y: RBFNetwork(3).fit(X[:0], Y[:0], X, Y), "empty"),
        (lambda X, Y: RBFNetwork(3, solver="sgd").fit(X, Y, X, Y), "solver"),  # type: ignore[arg-type]
        (lambda X, Y: RBFNetwork(3, eta_o=0.0).fit(X, Y, X, Y), "eta_o"),
        (lambda X, Y: RBFNetwork(3, sigma_factor=-1).fit(X, Y, X, Y), "sigma_factor"),
        (
            lambda X, Y: RBFNetwork(3, max_iterations=2).fit(X, Y, X, Y).predict(X[:, :1]),
            "features",
        ),
    ],
)
def test_bad_input_raises_input_error(make: Callable[..., object], match: str) -> None:
    X, Y = smooth_data(10, 12)
    with pytest.raises(InputError, match=match):
        make(X, Y)
