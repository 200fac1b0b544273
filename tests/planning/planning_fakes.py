"""Small stand-ins for the map and the predictor, coded to the interfaces the planners use.

Imported by the planning tests as ``from planning_fakes import ...``.
"""

from __future__ import annotations

import numpy as np

from subsymbolic.planning import ActionLinks


class GridSom:
    """A toroidal ``rows x cols`` map with given weights; Chebyshev grid distance."""

    def __init__(self, rows: int, cols: int, weights: np.ndarray | None = None) -> None:
        self.rows = rows
        self.cols = cols
        self.n_units = rows * cols
        if weights is None:
            # unit u has weights (u, u, ..., u): bmu of x is round(x[0]).
            weights = np.repeat(np.arange(self.n_units, dtype=np.float64)[:, None], 16, axis=1)
        self.weights_ = np.asarray(weights, dtype=np.float64)

    def bmu(self, x: np.ndarray) -> int | np.ndarray:
        x = np.asarray(x, dtype=np.float64)
        d = ((x[..., None, :] - self.weights_) ** 2).sum(axis=-1)
        idx = np.argmin(d, axis=-1)
        return int(idx) if x.ndim == 1 else idx.astype(np.int64)

    def grid_distance(self, a: object, b: object) -> np.ndarray:
        a = np.asarray(a, dtype=np.int64)
        b = np.asarray(b, dtype=np.int64)
        dr = np.abs(a // self.cols - b // self.cols)
        dc = np.abs(a % self.cols - b % self.cols)
        dr = np.minimum(dr, self.rows - dr)
        dc = np.minimum(dc, self.cols - dc)
        return np.maximum(dr, dc)

    def neighbourhood(self, unit: int, radius: int) -> np.ndarray:
        everything = np.arange(self.n_units)
        return everything[self.grid_distance(unit, everything) <= radius]


class TablePredictor:
    """A backward predictor that maps unit ``u``'s weights to unit ``table[action][u]``'s."""

    def __init__(self, som: GridSom, table: np.ndarray) -> None:
        self.som = som
        self.table = np.asarray(table, dtype=np.int64)  # shape (n_actions, n_units)
        self.calls: list[int] = []

    def predict(self, action: int, perceptions: np.ndarray) -> np.ndarray:
        self.calls.append(int(perceptions.shape[0]))
        units = np.asarray(self.som.bmu(perceptions), dtype=np.int64).reshape(-1)
        return self.som.weights_[self.table[action][units]]


def real_links(links: ActionLinks) -> set[tuple[int, int, int]]:
    """The ``(source, action, target)`` rows of an ActionLinks as a set."""
    rows = zip(
        links.source.tolist(),
        links.action.tolist(),
        links.target.tolist(),
        strict=True,
    )
    return set(rows)
