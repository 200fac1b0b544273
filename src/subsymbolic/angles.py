"""Angles: the one place headings are wrapped and compared.

Headings are radians; a wrapped angle lies in ``[-pi, pi)``. The arithmetic is written once so
that every caller rounds the same way (results are compared bit for bit across runs).
"""

from __future__ import annotations

import math

__all__ = ["heading_difference_deg", "wrap_angle"]


def wrap_angle(angle: float) -> float:
    """Wrap an angle in radians to ``[-pi, pi)``.

    Examples
    --------
    >>> round(wrap_angle(3 * math.pi / 2), 6)
    -1.570796
    >>> wrap_angle(math.pi) == -math.pi
    True
    """
    return (angle + math.pi) % (2.0 * math.pi) - math.pi


def heading_difference_deg(a_rad: float, b_rad: float) -> float:
    """The absolute smallest angle between two headings, in degrees (``0 .. 180``).

    Examples
    --------
    >>> round(heading_difference_deg(math.radians(179), math.radians(-179)), 9)
    2.0
    >>> heading_difference_deg(0.0, math.pi)
    180.0
    """
    return abs(math.degrees(wrap_angle(a_rad - b_rad)))
