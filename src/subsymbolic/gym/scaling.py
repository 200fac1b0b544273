"""Observations scaled per dimension to ``[0, 1]`` over the exploration.

:class:`ObservationScaling` holds the offsets and scales.

The map compares perceptions by Euclidean distance, so a dimension measured in large numbers
would outweigh the others; scaling each to the range the exploration saw puts them on one footing.
The sonar robot's ranges in metres are used as they are (the paper's map takes them so).
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Any

import numpy as np
from numpy.typing import ArrayLike, NDArray

from subsymbolic.errors import InputError

__all__ = ["ObservationScaling"]


@dataclass(frozen=True)
class ObservationScaling:
    """``scaled = (obs - offset) / scale``, per dimension (identity for the sonar robot).

    Examples
    --------
    >>> s = ObservationScaling.fit(np.array([[0.0, 10.0], [2.0, 30.0]]))
    >>> s.apply([1.0, 20.0]).tolist()
    [0.5, 0.5]
    >>> ObservationScaling.from_metadata(s.to_metadata()) == s
    True
    """

    offset: tuple[float, ...]
    scale: tuple[float, ...]

    @classmethod
    def identity(cls, n: int) -> ObservationScaling:
        """No scaling."""
        return cls((0.0,) * n, (1.0,) * n)

    @classmethod
    def fit(cls, observations: NDArray[np.float64]) -> ObservationScaling:
        """Min-max over the observations (a constant dimension gets scale 1)."""
        lo = observations.min(axis=0)
        span = observations.max(axis=0) - lo
        span = np.where(span > 0, span, 1.0)
        return cls(tuple(float(v) for v in lo), tuple(float(v) for v in span))

    def apply(self, obs: ArrayLike) -> NDArray[np.float64]:
        """Scale an observation (or rows of them)."""
        return (np.asarray(obs, dtype=np.float64) - np.asarray(self.offset)) / np.asarray(
            self.scale
        )

    def to_metadata(self) -> dict[str, list[float]]:
        """JSON-able form (dataset metadata)."""
        return {"offset": list(self.offset), "scale": list(self.scale)}

    @classmethod
    def from_metadata(cls, d: Any) -> ObservationScaling:
        """Inverse of :meth:`to_metadata`, validated."""
        try:
            offset = tuple(float(v) for v in d["offset"])
            scale = tuple(float(v) for v in d["scale"])
        except (TypeError, KeyError, ValueError):
            raise InputError("the dataset's observation scaling is malformed") from None
        if len(offset) != len(scale) or not all(
            math.isfinite(v) for v in (*offset, *scale)
        ) or min(scale, default=1.0) <= 0:
            raise InputError("the dataset's observation scaling is malformed")
        return cls(offset, scale)
