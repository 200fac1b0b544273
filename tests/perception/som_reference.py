"""Test helpers: synthetic sonar-like perceptions and a plain NumPy reference SOM trainer.

The reference is written independently of the Numba kernel (boolean masks over a full grid
distance matrix instead of row/column spans), from the algorithm as documented in
``subsymbolic.perception.som``.
"""

from __future__ import annotations

import numpy as np
import numpy.typing as npt


def sonar_like(
    n: int, rng: np.random.Generator, n_sonars: int = 16, noise_m: float = 0.02
) -> npt.NDArray[np.float64]:
    """Ranges a 16-sonar ring would read at random poses in a 4 m x 3 m room with a pillar.

    Each row is the distance along 16 evenly spaced rays to the nearest wall or to a round pillar
    (radius 0.4 m at (2.6, 1.2)), with Gaussian noise, clipped to the sonar's [0.15, 5] m.
    """
    width, height = 4.0, 3.0
    cx, cy, radius = 2.6, 1.2, 0.4
    out = np.empty((n, n_sonars))
    i = 0
    while i < n:
        x, y = rng.uniform(0.25, width - 0.25), rng.uniform(0.25, height - 0.25)
        if np.hypot(x - cx, y - cy) < radius + 0.25:
            continue
        angles = rng.uniform(0.0, 2 * np.pi) + np.arange(n_sonars) * (2 * np.pi / n_sonars)
        dx, dy = np.cos(angles), np.sin(angles)
        with np.errstate(divide="ignore"):
            tx = np.where(dx > 0, (width - x) / dx, np.where(dx < 0, -x / dx, np.inf))
            ty = np.where(dy > 0, (height - y) / dy, np.where(dy < 0, -y / dy, np.inf))
        t = np.minimum(tx, ty)
        # ray-circle intersection: |p + t d - c|^2 = r^2
        px, py = x - cx, y - cy
        b = px * dx + py * dy
        disc = b * b - (px * px + py * py - radius * radius)
        hit = (disc >= 0) & (-b - np.sqrt(np.maximum(disc, 0.0)) > 0)
        t = np.where(hit, np.minimum(t, -b - np.sqrt(np.maximum(disc, 0.0))), t)
        out[i] = np.clip(t + rng.normal(0.0, noise_m, n_sonars), 0.15, 5.0)
        i += 1
    return out


def grid_distances(rows: int, cols: int, toroidal: bool, euclidean: bool = False) -> np.ndarray:
    """``(n_units, n_units)`` grid distances: Chebyshev (or Euclidean), wrapped on a torus."""
    r, c = np.divmod(np.arange(rows * cols), cols)
    dr = np.abs(r[:, None] - r[None, :])
    dc = np.abs(c[:, None] - c[None, :])
    if toroidal:
        dr = np.minimum(dr, rows - dr)
        dc = np.minimum(dc, cols - dc)
    if euclidean:
        return np.sqrt(dr.astype(float) ** 2 + dc.astype(float) ** 2)
    return np.maximum(dr, dc)


def reference_train(
    weights: np.ndarray,
    X: np.ndarray,
    orders: np.ndarray,
    alphas: np.ndarray,
    radii: np.ndarray,
    rows: int,
    cols: int,
    toroidal: bool,
    neighbourhood: str,
) -> np.ndarray:
    """Online SOM training in plain NumPy; returns the ``(n_units, n_features)`` weights.

    For each epoch ``e`` and each sample ``x = X[s]`` with ``s`` in ``orders[e]``: the best unit
    ``b = argmin ||w - x||^2`` (first index on ties), the squared distance summed in feature
    order as documented (``np.sum(axis=1)`` would not do: its SIMD pairwise sums can differ in
    the last bit between two *identical* rows, which breaks the exact ties a collapsed map has);
    bubble: every unit with Chebyshev grid
    distance ``<= radii[e]`` moves by ``alphas[e] * (x - w)``; gaussian: every unit moves by
    ``alphas[e] * exp(-d^2 / (2 r^2)) * (x - w)`` with ``d`` the Euclidean grid distance.
    """
    WT = np.array(np.asarray(weights, dtype=float).T, order="C")  # (n_features, n_units)
    n_features, n_units = WT.shape
    cheb = grid_distances(rows, cols, toroidal)
    eucl_sq = grid_distances(rows, cols, toroidal, euclidean=True) ** 2
    for e in range(len(orders)):
        alpha, radius = float(alphas[e]), float(radii[e])
        for s in orders[e]:
            x = X[s]
            d = np.zeros(n_units)
            for f in range(n_features):
                d += (WT[f] - x[f]) ** 2
            b = int(np.argmin(d))
            if neighbourhood == "bubble":
                near = np.flatnonzero(cheb[b] <= radius)
                WT[:, near] += alpha * (x[:, None] - WT[:, near])
            else:
                if radius > 0:
                    h = np.exp(-eucl_sq[b] / (2.0 * radius * radius))
                else:
                    h = (eucl_sq[b] == 0).astype(float)
                WT += (alpha * h)[None, :] * (x[:, None] - WT)
    return np.ascontiguousarray(WT.T)
