"""Numba kernels of the self-organising feature map.

The kernels hold the map's weights *transposed*, as an ``(n_features, n_units)`` C-contiguous array.
With that layout the squared distance of one perception to every unit is accumulated feature by
feature over a contiguous row of units: the inner loop has no loop-carried dependency, so LLVM
vectorises it without ``fastmath``, and each unit's sum is still taken in plain feature order
(``((d0 + d1) + d2) + ...``). With no ``fastmath`` (so no reassociation and no fused multiply-add)
the bubble training is plain IEEE-754 double arithmetic: the same bits as the NumPy reference in
the tests, on any machine. (The Gaussian neighbourhood also calls ``exp``, whose last bit is up to
the platform's maths library.)

All randomness is drawn by the caller: the training kernel receives the initial weights, the sample
order of every epoch and the per-epoch learning rate and radius, and is a pure function of those.

Ties between equally distant units always go to the lowest unit index.
"""

from __future__ import annotations

import math

import numba
import numpy as np
import numpy.typing as npt

FloatArray = npt.NDArray[np.float64]
IntArray = npt.NDArray[np.int64]


@numba.njit(cache=True, nogil=True)
def _sq_distances(weights_t: FloatArray, x: FloatArray, out: FloatArray) -> None:
    """Squared Euclidean distance of ``x`` to every unit, written into ``out``.

    Each unit's sum runs in feature order, ``((0 + d0^2) + d1^2) + ...``; eight features are
    handled per pass over the units to spare loads and stores of ``out``.
    """
    n_features, n_units = weights_t.shape
    for u in range(n_units):
        out[u] = 0.0
    f = 0
    while f + 8 <= n_features:
        x0, x1, x2, x3 = x[f], x[f + 1], x[f + 2], x[f + 3]
        x4, x5, x6, x7 = x[f + 4], x[f + 5], x[f + 6], x[f + 7]
        w0, w1, w2, w3 = weights_t[f], weights_t[f + 1], weights_t[f + 2], weights_t[f + 3]
        w4, w5, w6, w7 = weights_t[f + 4], weights_t[f + 5], weights_t[f + 6], weights_t[f + 7]
        for u in range(n_units):
            t0 = w0[u] - x0
            t1 = w1[u] - x1
            t2 = w2[u] - x2
            t3 = w3[u] - x3
            t4 = w4[u] - x4
            t5 = w5[u] - x5
            t6 = w6[u] - x6
            t7 = w7[u] - x7
            out[u] = (
                ((((((out[u] + t0 * t0) + t1 * t1) + t2 * t2) + t3 * t3) + t4 * t4) + t5 * t5)
                + t6 * t6
            ) + t7 * t7
        f += 8
    while f < n_features:
        xf = x[f]
        wf = weights_t[f]
        for u in range(n_units):
            t = wf[u] - xf
            out[u] += t * t
        f += 1


@numba.njit(cache=True, nogil=True)
def _argmin(d: FloatArray) -> int:
    """Index of the smallest value; the lowest index wins a tie.

    Four interleaved running minima (each keeping its first minimum) break the compare chain;
    the lanes are then merged preferring the lower index among equal values.
    """
    n = d.shape[0]
    best = 0
    best_value = d[0]
    u = 1
    if n >= 8:
        b0, b1, b2, b3 = 0, 1, 2, 3
        v0, v1, v2, v3 = d[0], d[1], d[2], d[3]
        u = 4
        while u + 4 <= n:
            if d[u] < v0:
                v0 = d[u]
                b0 = u
            if d[u + 1] < v1:
                v1 = d[u + 1]
                b1 = u + 1
            if d[u + 2] < v2:
                v2 = d[u + 2]
                b2 = u + 2
            if d[u + 3] < v3:
                v3 = d[u + 3]
                b3 = u + 3
            u += 4
        best, best_value = b0, v0
        if v1 < best_value or (v1 == best_value and b1 < best):
            best, best_value = b1, v1
        if v2 < best_value or (v2 == best_value and b2 < best):
            best, best_value = b2, v2
        if v3 < best_value or (v3 == best_value and b3 < best):
            best, best_value = b3, v3
    while u < n:
        if d[u] < best_value:
            best_value = d[u]
            best = u
        u += 1
    return best


@numba.njit(cache=True, nogil=True)
def _axis_span(centre: int, radius: int, size: int, toroidal: bool) -> tuple[int, int, int, int]:
    """Grid cells within ``radius`` of ``centre`` on one axis, as up to two ranges.

    Returns ``(a0, a1, b0, b1)``: the cells are ``range(a0, a1)`` followed by ``range(b0, b1)``
    (the second range is empty unless the span wraps around a toroidal axis).
    """
    if toroidal:
        if 2 * radius + 1 >= size:
            return 0, size, 0, 0
        lo = centre - radius
        hi = centre + radius + 1
        if lo < 0:
            return lo + size, size, 0, hi
        if hi > size:
            return lo, size, 0, hi - size
        return lo, hi, 0, 0
    lo = max(0, centre - radius)
    hi = min(size, centre + radius + 1)
    return lo, hi, 0, 0


@numba.njit(cache=True, nogil=True)
def _move(weights_t: FloatArray, f: int, lo: int, n: int, alpha: float, xf: float) -> None:
    """``w += alpha * (xf - w)`` on the run ``weights_t[f, lo : lo + n]``.

    The indices are unsigned so that Numba emits no negative-index wrap-around and LLVM sees a
    plain contiguous loop, which it vectorises.
    """
    row = np.uint64(f)
    base = np.uint64(lo)
    for k in range(n):
        j = base + np.uint64(k)
        weights_t[row, j] += alpha * (xf - weights_t[row, j])


@numba.njit(cache=True, nogil=True)
def _bubble_update(
    weights_t: FloatArray,
    x: FloatArray,
    bmu: int,
    alpha: float,
    radius: int,
    rows: int,
    cols: int,
    toroidal: bool,
) -> None:
    """``w += alpha * (x - w)`` for every unit within Chebyshev grid distance ``radius``.

    The square is visited as runs of consecutive units: whole blocks of rows when it spans every
    column, otherwise one or two column segments per row.
    """
    n_features = weights_t.shape[0]
    r0, r1, r2, r3 = _axis_span(bmu // cols, radius, rows, toroidal)
    c0, c1, c2, c3 = _axis_span(bmu % cols, radius, cols, toroidal)
    if (c1 - c0) + (c3 - c2) == cols:
        for f in range(n_features):
            xf = x[f]
            _move(weights_t, f, r0 * cols, (r1 - r0) * cols, alpha, xf)
            if r3 > r2:
                _move(weights_t, f, r2 * cols, (r3 - r2) * cols, alpha, xf)
        return
    for f in range(n_features):
        xf = x[f]
        for part in range(2):
            lo = r0 if part == 0 else r2
            hi = r1 if part == 0 else r3
            for rr in range(lo, hi):
                base = rr * cols
                _move(weights_t, f, base + c0, c1 - c0, alpha, xf)
                if c3 > c2:
                    _move(weights_t, f, base + c2, c3 - c2, alpha, xf)


@numba.njit(cache=True, nogil=True)
def axis_distance(
    a: int | np.int64, b: int | np.int64, size: int, toroidal: bool
) -> int | np.int64:
    """Distance between cells ``a`` and ``b`` of an axis of ``size`` cells, the short way round
    when the axis wraps (``toroidal``): the one owner of the map's toroidal wrap.

    Examples
    --------
    >>> axis_distance(0, 29, 30, True), axis_distance(0, 29, 30, False)
    (1, 29)
    """
    d = a - b if a >= b else b - a
    if toroidal and size - d < d:
        d = size - d
    return d


@numba.njit(cache=True, nogil=True)
def grid_distances(
    a: IntArray, b: IntArray, rows: int, cols: int, toroidal: bool, out: IntArray
) -> None:
    """``out[i]``: the Chebyshev grid distance between units ``a[i]`` and ``b[i]``.

    Unit ``u >= 0`` sits at row ``u // cols``, column ``u % cols`` (computed unsigned: one
    division per unit, without the sign fix-up of a signed floor division); on a toroidal map
    both axes wrap (:func:`axis_distance`).

    Examples
    --------
    >>> out = np.empty(3, dtype=np.int64)
    >>> grid_distances(np.array([0, 0, 0]), np.array([29, 31, 465]), 30, 30, True, out)
    >>> out.tolist()
    [1, 1, 15]
    """
    c = np.uint64(cols)
    for i in range(a.shape[0]):
        ua = np.uint64(a[i])
        ub = np.uint64(b[i])
        ra = ua // c
        rb = ub // c
        dr = axis_distance(np.int64(ra), np.int64(rb), rows, toroidal)
        dc = axis_distance(np.int64(ua - ra * c), np.int64(ub - rb * c), cols, toroidal)
        out[i] = max(dr, dc)


@numba.njit(cache=True, nogil=True)
def _axis_gains(centre: int, size: int, toroidal: bool, table: FloatArray, out: FloatArray) -> None:
    """``out[i] = table[d(i, centre)]`` with ``d`` the (toroidal) distance along one axis."""
    for i in range(size):
        out[i] = table[axis_distance(i, centre, size, toroidal)]


@numba.njit(cache=True, nogil=True)
def _gaussian_update(
    weights_t: FloatArray,
    x: FloatArray,
    bmu: int,
    alpha: float,
    table: FloatArray,
    row_gain: FloatArray,
    col_gain: FloatArray,
    rows: int,
    cols: int,
    toroidal: bool,
    gain: FloatArray,
) -> None:
    """``w += alpha * h * (x - w)`` on every unit, ``h = exp(-dr^2/(2r^2)) * exp(-dc^2/(2r^2))``.

    ``table[k] = exp(-k^2 / (2 r^2))``; the product of the two axis factors is the Gaussian of
    the Euclidean grid distance ``sqrt(dr^2 + dc^2)``.
    """
    n_features, n_units = weights_t.shape
    _axis_gains(bmu // cols, rows, toroidal, table, row_gain)
    _axis_gains(bmu % cols, cols, toroidal, table, col_gain)
    for rr in range(rows):
        g_row = alpha * row_gain[rr]
        base = rr * cols
        for cc in range(cols):
            gain[base + cc] = g_row * col_gain[cc]
    for f in range(n_features):
        xf = x[f]
        wf = weights_t[f]
        for u in range(n_units):
            wf[u] += gain[u] * (xf - wf[u])


@numba.njit(cache=True, nogil=True)
def train_online(
    weights_t: FloatArray,
    data: FloatArray,
    orders: IntArray,
    alphas: FloatArray,
    radii: FloatArray,
    rows: int,
    cols: int,
    toroidal: bool,
    gaussian: bool,
) -> None:
    """Sequential (online) SOM training, in place on ``weights_t``.

    Parameters
    ----------
    weights_t
        ``(n_features, n_units)`` weights, C-contiguous; updated in place.
    data
        ``(n_samples, n_features)`` training perceptions, C-contiguous.
    orders
        ``(n_epochs, n_presented)`` sample indices, one row per epoch, presented in that order.
    alphas, radii
        ``(n_epochs,)`` learning rate and neighbourhood radius of each epoch. For the bubble the
        radius is truncated to an integer (the caller passes integer values).
    rows, cols, toroidal
        The grid; unit ``u`` sits at row ``u // cols``, column ``u % cols``.
    gaussian
        ``False``: bubble (every unit within Chebyshev distance ``radius`` gets ``alpha``);
        ``True``: Gaussian ``h = exp(-d^2 / (2 r^2))`` on the Euclidean grid distance.
    """
    n_features, n_units = weights_t.shape
    d = np.empty(n_units)
    x = np.empty(n_features)
    size = max(rows, cols) + 1
    table = np.empty(size)
    row_gain = np.empty(rows)
    col_gain = np.empty(cols)
    gain = np.empty(n_units)
    for e in range(orders.shape[0]):
        alpha = alphas[e]
        if alpha == 0.0:
            continue  # w += 0 * (x - w) leaves every weight exactly as it is
        radius = radii[e]
        if gaussian:
            for k in range(size):
                if radius > 0.0:
                    table[k] = math.exp(-(k * k) / (2.0 * radius * radius))
                else:
                    table[k] = 1.0 if k == 0 else 0.0
        int_radius = int(radius)
        for i in range(orders.shape[1]):
            s = orders[e, i]
            for f in range(n_features):
                x[f] = data[s, f]
            _sq_distances(weights_t, x, d)
            bmu = _argmin(d)
            if gaussian:
                _gaussian_update(
                    weights_t,
                    x,
                    bmu,
                    alpha,
                    table,
                    row_gain,
                    col_gain,
                    rows,
                    cols,
                    toroidal,
                    gain,
                )
            else:
                _bubble_update(weights_t, x, bmu, alpha, int_radius, rows, cols, toroidal)


@numba.njit(cache=True, nogil=True)
def best_units(weights_t: FloatArray, data: FloatArray) -> tuple[IntArray, FloatArray]:
    """Best matching unit of every row of ``data`` and its squared distance."""
    n_units = weights_t.shape[1]
    n = data.shape[0]
    units = np.empty(n, np.int64)
    sq = np.empty(n)
    d = np.empty(n_units)
    x = np.empty(data.shape[1])  # each row copied into a buffer, as train_online does: one
    for i in range(n):  # argument type for _sq_distances, so it is compiled once, not twice
        for f in range(x.shape[0]):
            x[f] = data[i, f]
        _sq_distances(weights_t, x, d)
        b = _argmin(d)
        units[i] = b
        sq[i] = d[b]
    return units, sq


@numba.njit(cache=True, nogil=True)
def best_two_units(weights_t: FloatArray, data: FloatArray) -> tuple[IntArray, FloatArray]:
    """Best and second-best matching units of every row of ``data`` (``(n, 2)``) and distances.

    The map must have at least two units. Ties: the lowest index is best, the next lowest second.
    """
    n_units = weights_t.shape[1]
    n = data.shape[0]
    units = np.empty((n, 2), np.int64)
    sq = np.empty((n, 2))
    d = np.empty(n_units)
    x = np.empty(data.shape[1])  # a writable row buffer: see best_units
    for i in range(n):
        for f in range(x.shape[0]):
            x[f] = data[i, f]
        _sq_distances(weights_t, x, d)
        b1 = 0
        v1 = d[0]
        b2 = 1
        v2 = d[1]
        if v2 < v1:
            b1, b2 = 1, 0
            v1, v2 = v2, v1
        for u in range(2, n_units):
            du = d[u]
            if du < v1:
                b2 = b1
                v2 = v1
                b1 = u
                v1 = du
            elif du < v2:
                b2 = u
                v2 = du
        units[i, 0] = b1
        units[i, 1] = b2
        sq[i, 0] = v1
        sq[i, 1] = v2
    return units, sq
