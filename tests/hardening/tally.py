"""The hardening tally by class of fault: how many cases each closed cause of issue 24 tried.

Tests call :func:`count` once per case they check; ``conftest.py`` prints :data:`CAUSES` with
``-v`` beside the per-file-type counts of :mod:`fuzz_helpers`.
"""

from __future__ import annotations

from collections import Counter

#: Cases checked, by cause (``"1 user files inside directories"``, ...).
CAUSES: Counter[str] = Counter()


def count(cause: str, n: int = 1) -> None:
    """Count ``n`` cases of ``cause``."""
    CAUSES[cause] += n
