"""Reading a map back from its arrays (``som.npz``): every array checked, nothing trusted.

:func:`read_som_arrays` validates what :meth:`subsymbolic.perception.som.SelfOrganisingMap.
to_arrays` wrote (or a hand-made mapping) and returns plain values; the map is built from them by
:meth:`~subsymbolic.perception.som.SelfOrganisingMap.from_arrays`.

Examples
--------
>>> import numpy as np
>>> a = read_som_arrays({"weights": np.zeros((6, 2)), "grid_shape": [2, 3]})
>>> a.rows, a.cols, a.weights.shape, a.toroidal
(2, 3, (6, 2), True)
"""

from __future__ import annotations

import math
import os
from collections.abc import Mapping
from dataclasses import dataclass
from typing import Any

import numpy as np

from subsymbolic.config import SomConfig
from subsymbolic.errors import InputError
from subsymbolic.model_files import MAX_READING

__all__ = ["SomArrays", "read_som_arrays"]

_DEFAULTS = SomConfig()


@dataclass(frozen=True)
class SomArrays:
    """A map's arrays, checked: its weights ``(n_units, n_features)``, grid, training
    parameters (the constructor's names) and stored quantisation error (NaN if absent)."""

    weights: np.ndarray
    rows: int
    cols: int
    toroidal: bool
    params: dict[str, Any]
    quantisation_error: float


def read_som_arrays(d: Mapping[str, Any], path: str | os.PathLike[str] | None = None) -> SomArrays:
    """The checked contents of a map's arrays.

    Only ``weights`` and ``grid_shape`` are required; ``toroidal`` and the training parameters
    default to :class:`~subsymbolic.config.SomConfig`'s. Keys it does not know are ignored.

    Raises
    ------
    InputError
        Naming ``path``, if an array is missing, of the wrong shape or type, not finite, or
        ``rows * cols`` differs from the number of weight vectors.
    """
    if not isinstance(d, Mapping):
        raise InputError("a SOM must be given as a mapping of arrays", path)

    def get(name: str) -> np.ndarray:
        if name not in d:
            raise InputError(f"SOM array {name!r} is missing", path)
        try:
            return np.asarray(d[name])
        except (TypeError, ValueError) as e:
            raise InputError(f"SOM array {name!r} is not an array ({e})", path) from None

    def number(name: str, default: float, integer: bool = False) -> Any:
        if name not in d:
            return default
        arr = get(name)
        kinds = "iu" if integer else "iuf"
        if arr.shape != () or arr.dtype.kind not in kinds:
            kind = "integer" if integer else "number"
            raise InputError(f"SOM array {name!r} must be a single {kind}", path)
        value = arr.item()
        if not math.isfinite(float(value)):
            raise InputError(f"SOM array {name!r} is not finite", path)
        return value

    def word(name: str, default: str) -> str:
        if name not in d:
            return default
        arr = get(name)
        if arr.shape != () or arr.dtype.kind != "U":
            raise InputError(f"SOM array {name!r} must be a single string", path)
        return str(arr.item())

    weights = get("weights")
    if weights.ndim != 2 or weights.shape[0] < 1 or weights.shape[1] < 1:
        raise InputError(
            f"SOM array 'weights' must be 2-D (n_units, n_features), got shape {weights.shape}",
            path,
        )
    if weights.dtype.kind not in "iuf":
        raise InputError(f"SOM array 'weights' must be numeric, got {weights.dtype}", path)
    weights = np.ascontiguousarray(weights, dtype=np.float64)
    if not np.all(np.isfinite(weights)):
        raise InputError("SOM array 'weights' contains NaN or infinite values", path)
    if weights.size and float(np.max(np.abs(weights))) > MAX_READING:
        raise InputError(f"SOM array 'weights' exceeds +-{MAX_READING:.0e} (the readings' bound)",
                         path)
    shape = get("grid_shape")
    if shape.shape != (2,) or shape.dtype.kind not in "iu":
        raise InputError(
            f"SOM array 'grid_shape' must be two integers [rows, cols], got {shape!r}", path
        )
    rows, cols = (int(v) for v in shape)
    if rows < 1 or cols < 1:
        raise InputError(f"SOM grid_shape must be positive, got [{rows}, {cols}]", path)
    if rows * cols != weights.shape[0]:
        raise InputError(
            f"SOM grid_shape {rows}x{cols} = {rows * cols} units, but 'weights' has "
            f"{weights.shape[0]} rows",
            path,
        )
    toroidal = _DEFAULTS.toroidal
    if "toroidal" in d:
        t = get("toroidal")
        if t.shape != () or t.dtype.kind not in "bi" or t.item() not in (0, 1):
            raise InputError("SOM array 'toroidal' must be a single boolean", path)
        toroidal = bool(t.item())
    params = {
        "epochs": int(number("epochs", _DEFAULTS.epochs, integer=True)),
        "learning_rate_start": float(number("learning_rate_start", _DEFAULTS.learning_rate_start)),
        "learning_rate_step": float(number("learning_rate_step", _DEFAULTS.learning_rate_step)),
        "radius_start": float(number("radius_start", _DEFAULTS.radius_start)),
        "radius_end": float(number("radius_end", _DEFAULTS.radius_end)),
        "neighbourhood": word("neighbourhood", _DEFAULTS.neighbourhood),
        "init": word("init", _DEFAULTS.init),
    }
    qe = float("nan")
    if "quantisation_error" in d:
        q = get("quantisation_error")
        if q.shape != () or q.dtype.kind != "f":
            raise InputError("SOM array 'quantisation_error' must be a single number", path)
        qe = float(q.item())
        if not (math.isnan(qe) or qe >= 0.0) or math.isinf(qe):
            raise InputError("SOM quantisation_error must be >= 0 (or nan)", path)
    return SomArrays(weights, rows, cols, toroidal, params, qe)
