"""How many CPU cores this process may use (the one owner of that fact).

The RBF networks' threads, the report's background renderers and the experiment's worker
processes all default to one per usable core: the cores of this process's CPU affinity mask
(a batch scheduler's allocation), not the machine's.
"""

from __future__ import annotations

import os

__all__ = ["usable_cores"]


def usable_cores() -> int:
    """The number of cores this process may run on (at least 1).

    Examples
    --------
    >>> usable_cores() >= 1
    True
    """
    try:
        return max(1, len(os.sched_getaffinity(0)))
    except AttributeError:  # pragma: no cover - not Linux
        return max(1, os.cpu_count() or 1)
