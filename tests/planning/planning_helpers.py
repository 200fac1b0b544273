"""Helpers of the planning tests: maps with chosen weights, a table-driven predictor.

Imported by the planning tests as ``from planning_helpers import ...``. The map is the real
:class:`~subsymbolic.perception.som.SelfOrganisingMap`, given weights instead of trained; the
predictor is a stand-in whose predictions land on units the test chooses.
"""

from __future__ import annotations

import numpy as np
from numpy.typing import NDArray

from subsymbolic.perception.som import SelfOrganisingMap
from subsymbolic.planning import ActionLinks


def grid_som(rows: int, cols: int, weights: np.ndarray | None = None) -> SelfOrganisingMap:
    """A toroidal ``rows x cols`` map; by default unit ``u`` has the weights ``(u, u, ..., u)``.

    So the best matching unit of a perception ``x`` is ``round(x[0])`` (clipped to the map).
    """
    if weights is None:
        weights = np.repeat(np.arange(rows * cols, dtype=np.float64)[:, None], 16, axis=1)
    return SelfOrganisingMap.from_arrays(
        {"weights": np.asarray(weights, dtype=np.float64), "grid_shape": np.array([rows, cols])}
    )


class RecordingSom(SelfOrganisingMap):
    """A map that records the radii of its ``neighbourhood`` calls (see :func:`recording_som`)."""

    radii: list[int]

    def neighbourhood(self, unit: int, radius: float) -> NDArray[np.int64]:
        self.radii.append(int(radius))
        return super().neighbourhood(unit, radius)


def recording_som(rows: int, cols: int) -> RecordingSom:
    """:func:`grid_som` as a :class:`RecordingSom`."""
    som = RecordingSom.from_arrays(grid_som(rows, cols).to_arrays())
    assert isinstance(som, RecordingSom)
    som.radii = []
    return som


class TablePredictor:
    """A backward predictor that maps unit ``u``'s weights to unit ``table[action][u]``'s."""

    def __init__(self, som: SelfOrganisingMap, table: np.ndarray) -> None:
        self.som = som
        self.table = np.asarray(table, dtype=np.int64)  # shape (n_actions, n_units)
        self.calls: list[int] = []

    def predict(self, action: int, perceptions: np.ndarray) -> np.ndarray:
        self.calls.append(int(perceptions.shape[0]))
        units = np.asarray(self.som.bmu(perceptions), dtype=np.int64).reshape(-1)
        return np.asarray(self.som.weights_[self.table[action][units]])


def real_links(links: ActionLinks) -> set[tuple[int, int, int]]:
    """The ``(source, action, target)`` rows of an ActionLinks as a set."""
    rows = zip(links.source.tolist(), links.action.tolist(), links.target.tolist(), strict=True)
    return set(rows)
