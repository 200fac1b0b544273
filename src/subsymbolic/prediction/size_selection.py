"""Choosing the networks' sizes the paper's way, from a Fig. 6 sweep.

The paper (section 4.2) "selected networks that combine converged prediction error with a minimal
number of hidden units". :func:`select_hidden_units` states that as a rule: per action, the
smallest size whose validation RMS lies within ``tolerance`` (relative) of the best size's. The
paper's own choice (250 forward and backward, 200 for the turns) came from its own curves; ours
rise with the number of hidden units (docs/paper-reading.md), so the rule picks small networks.

Examples
--------
>>> import numpy as np
>>> table = {"action": np.array([0, 0, 0, 1, 1, 1]), "n_hidden": np.array([10, 50, 250] * 2),
...          "val_rms": np.array([0.80, 0.70, 0.71, 0.90, 0.60, 0.62])}
>>> select_hidden_units(table, tolerance=0.05)
{0: 50, 1: 50}
>>> select_hidden_units(table, tolerance=0.20)
{0: 10, 1: 50}
"""

from __future__ import annotations

from collections.abc import Mapping
from typing import Final

import numpy as np
import numpy.typing as npt

from subsymbolic.errors import InputError

__all__ = ["SIZE_TOLERANCE", "select_hidden_units"]

#: The stated tolerance: within 5 % of the best validation RMS counts as converged.
SIZE_TOLERANCE: Final = 0.05


def select_hidden_units(
    table: Mapping[str, npt.ArrayLike], tolerance: float = SIZE_TOLERANCE
) -> dict[int, int]:
    """Per action, the smallest hidden-unit count whose validation RMS is at most
    ``(1 + tolerance)`` times the best of that action's sizes.

    Parameters
    ----------
    table
        The sweep's columns ``action``, ``n_hidden`` and ``val_rms`` (``rbf_sweep.csv``).
    tolerance
        Relative tolerance, non-negative.

    Raises
    ------
    InputError
        A column is missing, the tolerance is negative or not finite, or an action has no
        finite RMS.
    """
    if not (np.isfinite(tolerance) and tolerance >= 0):
        raise InputError(f"the size tolerance must be a non-negative number, got {tolerance!r}")
    try:
        action = np.asarray(table["action"], dtype=np.int64)
        hidden = np.asarray(table["n_hidden"], dtype=np.int64)
        rms = np.asarray(table["val_rms"], dtype=np.float64)
    except KeyError as e:
        raise InputError(f"the sweep table has no column {e.args[0]!r}") from None
    chosen: dict[int, int] = {}
    for a in sorted(set(action.tolist())):
        mine = (action == a) & np.isfinite(rms)
        if not mine.any():
            raise InputError(f"the sweep has no finite validation RMS for action {a}")
        best = float(rms[mine].min())
        ok = mine & (rms <= best * (1.0 + tolerance))
        chosen[a] = int(hidden[ok].min())
    return chosen
