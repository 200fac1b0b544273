"""The U-matrix of a map: how far each unit's weights lie from its neighbours' (map borders).

Examples
--------
>>> import numpy as np
>>> u_matrix(np.arange(4.0).reshape(1, 4), 2, 2, toroidal=False)
array([[2.        , 1.33333333],
       [1.33333333, 2.        ]])
"""

from __future__ import annotations

import numpy as np
import numpy.typing as npt

__all__ = ["u_matrix"]


def _neighbour_shifts(size: int, toroidal: bool) -> list[int]:
    """Distinct non-trivial moves along one axis (-1, 0, 1 taken modulo a toroidal axis)."""
    if not toroidal:
        return [-1, 0, 1]
    seen: dict[int, int] = {}
    for s in (-1, 0, 1):
        seen.setdefault(s % size, s)
    return sorted(seen.values())


def u_matrix(
    weights_t: npt.NDArray[np.float64], rows: int, cols: int, toroidal: bool
) -> npt.NDArray[np.float64]:
    """Mean Euclidean weight distance of every unit to its distinct 8-neighbours.

    ``weights_t`` is ``(n_features, rows * cols)`` (unit ``u = row * cols + col``). On a
    toroidal map the neighbours wrap around; on a flat one, border units have fewer. A unit
    without any neighbour (a 1 x 1 map) gets 0.
    """
    grid = weights_t.T.reshape(rows, cols, -1)
    total = np.zeros((rows, cols))
    count = np.zeros((rows, cols))
    r_idx = np.arange(rows)[:, None]
    c_idx = np.arange(cols)[None, :]
    for dr in _neighbour_shifts(rows, toroidal):
        for dc in _neighbour_shifts(cols, toroidal):
            if dr == 0 and dc == 0:
                continue
            nr = r_idx + dr
            nc = c_idx + dc
            if toroidal:
                nr = nr % rows
                nc = nc % cols
                valid = np.ones((rows, cols), dtype=bool)
            else:
                valid = (nr >= 0) & (nr < rows) & (nc >= 0) & (nc < cols)
                nr = np.clip(nr, 0, rows - 1)
                nc = np.clip(nc, 0, cols - 1)
            dist = np.linalg.norm(grid - grid[nr, nc], axis=-1)
            total += np.where(valid, dist, 0.0)
            count += valid
    return np.divide(total, count, out=np.zeros_like(total), where=count > 0)
