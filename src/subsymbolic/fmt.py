"""Numbers for people to read: table cells, percentages, p-values and durations.

The one owner of how the package spells a number in its reports, pages and messages; every
formatter here turns a missing value (``None`` or NaN) into ``n/a``. A leaf: it imports nothing
of the package.

Examples
--------
>>> num(2.345), pct(0.125), p_value(2e-5), duration_s(75.0)
('2.3', '12 %', '2.0e-05', '75.0 s (1:15)')
"""

from __future__ import annotations

import math
from typing import Any

__all__ = ["NA", "duration_s", "num", "p_value", "pct"]

#: What every formatter writes for a value that is missing (None or NaN).
NA = "n/a"


def _missing(value: Any) -> bool:
    return value is None or math.isnan(float(value))


def num(value: Any, digits: int = 1) -> str:
    """A number with ``digits`` decimals; ``n/a`` for None / NaN (infinities stay ``inf``).

    Examples
    --------
    >>> num(2.345), num(None), num(float("nan")), num(3, 0), num(float("inf"))
    ('2.3', 'n/a', 'n/a', '3', 'inf')
    """
    if _missing(value):
        return NA
    return f"{float(value):.{digits}f}"


def pct(fraction: Any, digits: int = 0) -> str:
    """A fraction (``0.25``) as a percentage (``25 %``); ``n/a`` for None / NaN.

    Examples
    --------
    >>> pct(0.25), pct(0.1234, 1), pct(float("nan"))
    ('25 %', '12.3 %', 'n/a')
    """
    if _missing(fraction):
        return NA
    return f"{100.0 * float(fraction):.{digits}f} %"


def p_value(value: float) -> str:
    """A p-value: three significant digits, scientific below 0.001; ``n/a`` for NaN.

    Examples
    --------
    >>> p_value(0.04567), p_value(2e-5), p_value(float("nan"))
    ('0.0457', '2.0e-05', 'n/a')
    """
    if _missing(value):
        return NA
    return f"{value:.3g}" if value >= 1e-3 else f"{value:.1e}"


def duration_s(seconds: float) -> str:
    """A duration in seconds (one decimal), with the clock time beside it from a minute up.

    Examples
    --------
    >>> duration_s(28.84), duration_s(75.0), duration_s(3725.0)
    ('28.8 s', '75.0 s (1:15)', '3725.0 s (1:02:05)')
    """
    if seconds < 60:
        return f"{seconds:.1f} s"
    minutes, secs = divmod(round(seconds), 60)
    hours, minutes = divmod(minutes, 60)
    clock = f"{hours}:{minutes:02d}:{secs:02d}" if hours else f"{minutes}:{secs:02d}"
    return f"{seconds:.1f} s ({clock})"
