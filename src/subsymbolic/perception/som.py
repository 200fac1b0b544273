"""The perceptual space layer: a toroidal self-organising feature map (paper, section 4.2).

The map is a ``rows x cols`` grid of units, each holding a weight vector of the perception's size
(16 sonar ranges). Units are flat indices ``unit = row * cols + col``. On a toroidal map the grid
wraps around both axes, and the distance between two units is the *square* (Chebyshev) grid
distance ``max(dr, dc)`` with ``dr``, ``dc`` taken the short way round, as in the paper's Fig. 2.

Training follows the paper's schedule, epoch ``e = 0 .. epochs-1``:

* learning rate ``alpha_e = max(0, learning_rate_start - learning_rate_step * e)``
  (paper: ``1 - 0.02 e``, so 1 in the first epoch, 0.02 in the 50th, 0 after it);
* neighbourhood radius ``N_e = radius_start + (radius_end - radius_start) * e / (epochs - 1)``
  (15 down to 1), rounded half up to an integer for the bubble (``floor(N_e + 0.5)``) and used
  as is for the Gaussian; with a single epoch the radius is ``radius_start``;
* ``neighbourhood="bubble"``: every unit within grid distance ``N_e`` of the best matching unit
  gets ``w += alpha_e * (x - w)``; ``"gaussian"``: every unit gets
  ``w += alpha_e * h * (x - w)``, ``h = exp(-d^2 / (2 N_e^2))`` with ``d`` the (toroidal)
  *Euclidean* grid distance ``sqrt(dr^2 + dc^2)`` (a Gaussian on the Chebyshev distance would be
  square-shaped; ``N_e = 0`` updates the best unit only);
* online updates, one perception at a time, the perceptions shuffled anew every epoch;
* weights are not normalised.

Randomness, all from the one ``numpy.random.Generator`` made from ``random_state``, in this order:
the initial weights (``init="samples"``: ``rng.choice(n_samples, n_units,
replace=n_samples < n_units)`` picks training perceptions, copied as they are, without added
noise; ``init="uniform"``: ``rng.uniform(min, max, (n_units, n_features))`` within each feature's
range in the data), then one ``rng.permutation(n_samples)`` per epoch. The sequential loop itself
is a Numba kernel (:func:`subsymbolic.perception._som_kernels.train_online`) that receives all of
that as arrays, so a seed fixes the trained map exactly.

The best matching unit is the unit of smallest squared Euclidean distance; ties go to the lowest
unit index.
"""

from __future__ import annotations

import math
import os
from collections.abc import Mapping
from typing import Any, ClassVar, Literal

import numpy as np
import numpy.typing as npt

from subsymbolic.config import SomConfig
from subsymbolic.errors import InputError
from subsymbolic.estimator import Estimator, NotFittedError, check_is_fitted
from subsymbolic.perception import _som_kernels as kernels
from subsymbolic.perception.som_arrays import read_som_arrays
from subsymbolic.perception.u_matrix import u_matrix

__all__ = ["NotFittedError", "SelfOrganisingMap"]

FloatArray = npt.NDArray[np.float64]
IntArray = npt.NDArray[np.int64]
RandomState = int | np.random.Generator | np.random.SeedSequence | None

_NEIGHBOURHOODS = ("bubble", "gaussian")
_INITS = ("samples", "uniform")
#: Largest number of sample indices drawn and held at once (epochs are drawn in chunks).
_MAX_ORDER_ENTRIES = 1 << 24


#: The defaults of every parameter: :class:`~subsymbolic.config.SomConfig` is their only owner.
_DEFAULTS = SomConfig()


def _as_float_array(
    X: Any, name: str, *, ndims: tuple[int, ...], n_features: int | None, min_rows: int
) -> FloatArray:
    """Validate ``X`` as a finite float64 array of one of ``ndims`` dimensions."""
    try:
        arr = np.asarray(X)
    except (TypeError, ValueError) as e:
        raise InputError(f"{name} is not a numeric array ({e})") from None
    if arr.dtype.kind not in "iuf":
        raise InputError(f"{name} must hold real numbers, not dtype {arr.dtype}")
    if arr.ndim not in ndims:
        wanted = " or ".join(f"{d}-D" for d in ndims)
        raise InputError(f"{name} must be {wanted}, got an array of shape {arr.shape}")
    if arr.ndim == 2 and arr.shape[0] < min_rows:
        raise InputError(f"{name} needs at least {min_rows} sample(s), got {arr.shape[0]}")
    width = arr.shape[-1]
    if n_features is not None and width != n_features:
        raise InputError(f"{name} has {width} features, the map was trained on {n_features}")
    if width < 1:
        raise InputError(f"{name} must have at least one feature")
    out = np.ascontiguousarray(arr, dtype=np.float64)
    if not np.all(np.isfinite(out)):
        raise InputError(f"{name} contains NaN or infinite values")
    return out


def _readonly_rows(X: FloatArray) -> FloatArray:
    """``X`` as a read-only 2-D view (no copy), the one array type the search kernels get.

    Numba compiles a kernel once per argument type, and a writable array is another type than
    a read-only one (a dataset loaded from disk is read-only, a fresh array is not): one type
    saves a second compilation of each search kernel (about 0.9 CPU-s with an empty cache).
    """
    view = np.atleast_2d(X).view()
    view.flags.writeable = False
    return view


class SelfOrganisingMap(Estimator):
    """A (toroidal) self-organising feature map trained online with the paper's schedule.

    The parameters are the fields of :class:`~subsymbolic.config.SomConfig`, with its defaults
    (the only place they are written), plus ``random_state``; :meth:`get_params` and
    :meth:`set_params` follow scikit-learn (:class:`~subsymbolic.estimator.Estimator`).

    Parameters
    ----------
    rows, cols
        Size of the grid (paper: 30 x 30).
    epochs
        Presentations of the whole data set (paper: 50).
    learning_rate_start, learning_rate_step
        ``alpha_e = max(0, learning_rate_start - learning_rate_step * e)`` (paper: 1 and 0.02).
    radius_start, radius_end
        Neighbourhood radius, linear over the epochs (paper: 15 down to 1); rounded half up to
        an integer for the bubble.
    neighbourhood
        ``"bubble"`` (paper, square Chebyshev neighbourhood) or ``"gaussian"``. The one
        parameter stored under another name, the attribute ``neighbourhood_function``, because
        :meth:`neighbourhood` is the method that lists a unit's grid neighbours;
        :meth:`get_params` and :meth:`set_params` use the parameter name ``neighbourhood``.
    init
        ``"samples"`` (weights copied from randomly chosen training perceptions) or
        ``"uniform"`` (uniform within each feature's range in the data).
    toroidal
        Whether the grid wraps around (paper: a toroid).
    random_state
        Seed, :class:`numpy.random.Generator`, :class:`numpy.random.SeedSequence` or ``None``;
        the only source of randomness. A Generator is used as it is (each fit advances it); an
        int seed makes every fit identical.

    Attributes
    ----------
    weights_ : ndarray of shape (n_units, n_features)
        The units' weight vectors, ``float64``.
    n_features_in_ : int
        Number of features seen in :meth:`fit`.
    quantisation_error_ : float
        Mean Euclidean distance of the training perceptions to their best matching unit
        (``nan`` for a map loaded with :meth:`from_arrays` without that figure).

    Examples
    --------
    >>> import numpy as np
    >>> X = np.random.default_rng(0).uniform(0.15, 5.0, size=(200, 16))
    >>> som = SelfOrganisingMap(rows=6, cols=6, epochs=5, radius_start=3, random_state=1).fit(X)
    >>> som.weights_.shape
    (36, 16)
    >>> unit = som.bmu(X[0])
    >>> som.unit_coords(unit) == (unit // 6, unit % 6)
    True
    """

    #: ``neighbourhood`` is the configuration's name (TOML key, fingerprint) and the
    #: constructor's, but ``som.neighbourhood(unit, radius)`` is the method listing a unit's grid
    #: neighbours, so the value lives in ``neighbourhood_function``; ``get_params`` and
    #: ``set_params`` map it back.
    _param_attributes: ClassVar[Mapping[str, str]] = {"neighbourhood": "neighbourhood_function"}

    def __init__(
        self,
        rows: int = _DEFAULTS.rows,
        cols: int = _DEFAULTS.cols,
        epochs: int = _DEFAULTS.epochs,
        learning_rate_start: float = _DEFAULTS.learning_rate_start,
        learning_rate_step: float = _DEFAULTS.learning_rate_step,
        radius_start: float = _DEFAULTS.radius_start,
        radius_end: float = _DEFAULTS.radius_end,
        neighbourhood: Literal["bubble", "gaussian"] = _DEFAULTS.neighbourhood,
        init: Literal["samples", "uniform"] = _DEFAULTS.init,
        toroidal: bool = _DEFAULTS.toroidal,
        random_state: RandomState = None,
    ) -> None:
        self.rows = rows
        self.cols = cols
        self.epochs = epochs
        self.learning_rate_start = learning_rate_start
        self.learning_rate_step = learning_rate_step
        self.radius_start = radius_start
        self.radius_end = radius_end
        # The one parameter whose attribute has another name (see _param_attributes).
        self.neighbourhood_function = neighbourhood
        self.init = init
        self.toroidal = toroidal
        self.random_state = random_state

    # ------------------------------------------------------------------ construction

    @classmethod
    def from_config(cls, cfg: SomConfig, random_state: RandomState = None) -> SelfOrganisingMap:
        """An unfitted map with the parameters of a :class:`~subsymbolic.config.SomConfig`.

        The constructor's parameters are the configuration's field names, so this is
        ``cls(**cfg.model_dump(), random_state=random_state)``.

        Examples
        --------
        >>> som = SelfOrganisingMap.from_config(SomConfig(), random_state=0)
        >>> som.rows, som.cols, som.epochs, som.neighbourhood_function
        (30, 30, 50, 'bubble')
        """
        return cls(**cfg.model_dump(), random_state=random_state)

    def _check_grid(self) -> None:
        for name in ("rows", "cols"):
            value = getattr(self, name)
            if isinstance(value, bool) or not isinstance(value, int | np.integer) or value < 1:
                raise InputError(f"{name} must be an integer >= 1, got {value!r}")

    def _check_params(self) -> None:
        self._check_grid()
        e = self.epochs
        if isinstance(e, bool) or not isinstance(e, int | np.integer) or e < 1:
            raise InputError(f"epochs must be an integer >= 1, got {e!r}")
        for name, low, strict in (
            ("learning_rate_start", 0.0, True),
            ("learning_rate_step", 0.0, False),
            ("radius_start", 0.0, False),
            ("radius_end", 0.0, False),
        ):
            value = getattr(self, name)
            if isinstance(value, bool) or not isinstance(value, int | float | np.number):
                raise InputError(f"{name} must be a number, got {value!r}")
            v = float(value)
            if not math.isfinite(v) or v < low or (strict and v == low):
                op = ">" if strict else ">="
                raise InputError(f"{name} must be finite and {op} {low}, got {value!r}")
        if self.neighbourhood_function not in _NEIGHBOURHOODS:
            raise InputError(
                f"neighbourhood must be one of {_NEIGHBOURHOODS}, "
                f"got {self.neighbourhood_function!r}"
            )
        if self.init not in _INITS:
            raise InputError(f"init must be one of {_INITS}, got {self.init!r}")
        if not isinstance(self.toroidal, bool | np.bool_):
            raise InputError(f"toroidal must be True or False, got {self.toroidal!r}")

    # ------------------------------------------------------------------ training

    @property
    def n_units(self) -> int:
        """Number of units, ``rows * cols``."""
        return int(self.rows) * int(self.cols)

    def training_schedule(self) -> tuple[FloatArray, FloatArray]:
        """The learning rate and neighbourhood radius of every epoch.

        Returns
        -------
        alphas, radii : ndarray of shape (epochs,)
            ``alphas[e] = max(0, learning_rate_start - learning_rate_step * e)``;
            ``radii[e]`` the linear radius, rounded half up for the bubble.

        Examples
        --------
        >>> alphas, radii = SelfOrganisingMap().training_schedule()
        >>> float(alphas[0]), round(float(alphas[-1]), 12), float(radii[0]), float(radii[-1])
        (1.0, 0.02, 15.0, 1.0)
        """
        self._check_params()
        e = np.arange(int(self.epochs), dtype=np.float64)
        lr0, step = float(self.learning_rate_start), float(self.learning_rate_step)
        alphas = np.maximum(0.0, lr0 - step * e)
        r0, r1 = float(self.radius_start), float(self.radius_end)
        if self.epochs == 1:
            radii = np.full(1, r0)
        else:
            radii = r0 + (r1 - r0) * e / (int(self.epochs) - 1)
        if self.neighbourhood_function == "bubble":
            radii = np.floor(radii + 0.5)
        return alphas, radii

    def _initial_weights(self, X: FloatArray, rng: np.random.Generator) -> FloatArray:
        n = X.shape[0]
        if self.init == "samples":
            idx = rng.choice(n, size=self.n_units, replace=n < self.n_units)
            return np.array(X[idx], dtype=np.float64)
        lo = X.min(axis=0)
        hi = X.max(axis=0)
        return rng.uniform(lo, hi, size=(self.n_units, X.shape[1]))

    def fit(self, X: npt.ArrayLike) -> SelfOrganisingMap:
        """Train the map on perceptions ``X`` (online, the paper's schedule).

        Parameters
        ----------
        X : array-like of shape (n_samples, n_features)
            Finite real values, at least one sample.

        Returns
        -------
        self

        Raises
        ------
        InputError
            If ``X`` is not a finite 2-D numeric array with a sample, or a parameter is invalid.

        Examples
        --------
        >>> import numpy as np
        >>> X = np.random.default_rng(0).uniform(0.15, 5.0, size=(100, 16))
        >>> som = SelfOrganisingMap(rows=5, cols=5, epochs=4, radius_start=2, random_state=0)
        >>> som.fit(X) is som, som.n_features_in_
        (True, 16)
        """
        self._check_params()
        data = _as_float_array(X, "X", ndims=(2,), n_features=None, min_rows=1)
        rng = np.random.default_rng(self.random_state)
        alphas, radii = self.training_schedule()
        weights = self._initial_weights(data, rng)
        weights_t = np.ascontiguousarray(weights.T)
        n = data.shape[0]
        chunk = max(1, _MAX_ORDER_ENTRIES // n)
        gaussian = self.neighbourhood_function == "gaussian"
        for start in range(0, int(self.epochs), chunk):
            stop = min(int(self.epochs), start + chunk)
            orders = np.empty((stop - start, n), dtype=np.int64)
            for i in range(stop - start):
                orders[i] = rng.permutation(n)
            kernels.train_online(
                weights_t,
                _readonly_rows(data),
                orders,
                np.ascontiguousarray(alphas[start:stop]),
                np.ascontiguousarray(radii[start:stop]),
                int(self.rows),
                int(self.cols),
                bool(self.toroidal),
                gaussian,
            )
        self._set_weights(weights_t)
        self.quantisation_error_ = self.quantisation_error(data)
        return self

    def _set_weights(self, weights_t: FloatArray) -> None:
        """Store ``(n_features, n_units)`` weights; ``weights_`` is their transposed view."""
        self.weights_ = weights_t.T
        self.n_features_in_ = int(weights_t.shape[0])

    def _fitted_weights_t(self) -> FloatArray:
        """The weights as the kernels want them: ``(n_features, n_units)``, C-contiguous."""
        w: FloatArray = check_is_fitted(self, "weights_", "fit() or from_arrays()")
        wt = w.T
        if wt.dtype != np.float64 or not wt.flags.c_contiguous:
            wt = np.ascontiguousarray(wt, dtype=np.float64)
        return wt

    # ------------------------------------------------------------------ best matching units

    def _data(self, X: npt.ArrayLike, name: str, min_rows: int) -> FloatArray:
        wt = self._fitted_weights_t()
        return _as_float_array(X, name, ndims=(1, 2), n_features=wt.shape[0], min_rows=min_rows)

    def bmu(self, X: npt.ArrayLike) -> int | IntArray:
        """Best matching unit(s): the unit of smallest Euclidean distance (ties: lowest index).

        Parameters
        ----------
        X : array-like of shape (n_features,) or (n_samples, n_features)

        Returns
        -------
        int or ndarray of shape (n_samples,), dtype int64

        Examples
        --------
        >>> import numpy as np
        >>> som = SelfOrganisingMap.from_arrays({"weights": np.eye(4), "grid_shape": [2, 2]})
        >>> som.bmu([0.1, 0.0, 0.9, 0.0]), som.bmu(np.eye(4)[::-1]).tolist()
        (2, [3, 2, 1, 0])
        """
        unit = self._bmu_of_vector(X)
        if unit >= 0:
            return unit
        data = self._data(X, "X", min_rows=0)
        units, _ = kernels.best_units(self._fitted_weights_t(), _readonly_rows(data))
        if data.ndim == 1:
            return int(units[0])
        return units

    def _bmu_of_vector(self, X: Any) -> int:
        """:meth:`bmu` of one perception that needs no conversion, or -1 to take the full path.

        The agent asks for one perception's unit at every step; its perceptions are already
        contiguous float64 vectors of the map's width, so the checks here are what is left to
        check: a vector holding NaN or an infinity gives a non-finite distance (the weights are
        finite), and -1 sends it through :meth:`_data`, which says what is wrong.
        """
        w = getattr(self, "weights_", None)
        if (
            type(X) is not np.ndarray
            or X.dtype != np.float64
            or X.ndim != 1
            or not X.flags.c_contiguous
            or type(w) is not np.ndarray
        ):
            return -1
        wt = w.T
        if wt.dtype != np.float64 or not wt.flags.c_contiguous or X.shape[0] != wt.shape[0]:
            return -1
        units, sq = kernels.best_units(wt, _readonly_rows(X))
        if not math.isfinite(sq[0]):
            return -1
        return int(units[0])

    def bmu2(self, X: npt.ArrayLike) -> tuple[int, int] | IntArray:
        """Best and second-best matching units (ties: lowest index first).

        Parameters
        ----------
        X : array-like of shape (n_features,) or (n_samples, n_features)

        Returns
        -------
        (int, int) or ndarray of shape (n_samples, 2), dtype int64
            Column 0 holds the best unit, column 1 the second best.

        Raises
        ------
        InputError
            If the map has a single unit.

        Examples
        --------
        >>> import numpy as np
        >>> som = SelfOrganisingMap.from_arrays({"weights": np.eye(4), "grid_shape": [2, 2]})
        >>> som.bmu2([0.1, 0.0, 0.9, 0.2])
        (2, 3)
        """
        data = self._data(X, "X", min_rows=0)
        if self.n_units < 2:
            raise InputError("a map of one unit has no second-best matching unit")
        units, _ = kernels.best_two_units(self._fitted_weights_t(), _readonly_rows(data))
        if data.ndim == 1:
            return int(units[0, 0]), int(units[0, 1])
        return units

    def quantisation_error(self, X: npt.ArrayLike) -> float:
        """Mean Euclidean distance of the perceptions to their best matching unit.

        Examples
        --------
        >>> import numpy as np
        >>> som = SelfOrganisingMap.from_arrays({"weights": np.zeros((4, 2)), "grid_shape": [2, 2]})
        >>> som.quantisation_error([[3.0, 4.0], [0.0, 1.0]])
        3.0
        """
        data = self._data(X, "X", min_rows=1)
        _, sq = kernels.best_units(self._fitted_weights_t(), _readonly_rows(data))
        return float(np.mean(np.sqrt(sq)))

    def topographic_error(self, X: npt.ArrayLike) -> float:
        """Fraction of perceptions whose best and second-best units are not grid neighbours.

        Two units are neighbours when their (toroidal) Chebyshev grid distance is 1, i.e. one is
        in the other's 8-neighbourhood. A map of one unit has no second unit: the result is
        ``nan``.

        Examples
        --------
        >>> import numpy as np
        >>> w = np.array([[0.0], [1.0], [2.0], [3.0]])
        >>> som = SelfOrganisingMap.from_arrays({"weights": w, "grid_shape": [1, 4],
        ...                                      "toroidal": False})
        >>> som.topographic_error([[0.1], [1.5], [2.9]])
        0.0
        """
        data = self._data(X, "X", min_rows=1)
        if self.n_units < 2:
            return float("nan")
        units, _ = kernels.best_two_units(self._fitted_weights_t(), _readonly_rows(data))
        d = self.grid_distance(units[:, 0], units[:, 1])
        return float(np.mean(np.asarray(d) > 1))

    # ------------------------------------------------------------------ grid geometry

    def _units(self, unit: npt.ArrayLike, name: str) -> IntArray:
        self._check_grid()
        arr = np.asarray(unit)
        if arr.dtype.kind not in "iu":
            if arr.dtype.kind == "f" and np.all(np.isfinite(arr)) and np.all(arr == np.round(arr)):
                arr = arr.astype(np.int64)
            else:
                raise InputError(f"{name} must be integer unit indices, got dtype {arr.dtype}")
        out = arr.astype(np.int64, copy=False)
        if out.size and (out.min() < 0 or out.max() >= self.n_units):
            raise InputError(f"{name} must lie in [0, {self.n_units}), got {unit!r}")
        return out

    def unit_coords(self, unit: npt.ArrayLike) -> tuple[int, int] | tuple[IntArray, IntArray]:
        """Grid ``(row, col)`` of a unit (or arrays of them for an array of units).

        Examples
        --------
        >>> som = SelfOrganisingMap(rows=3, cols=4)
        >>> som.unit_coords(6)
        (1, 2)
        """
        u = self._units(unit, "unit")
        rows, cols = np.divmod(u, int(self.cols))
        if u.ndim == 0:
            return int(rows), int(cols)
        return rows, cols

    def grid_distance(self, a: npt.ArrayLike, b: npt.ArrayLike) -> int | IntArray:
        """Chebyshev grid distance between units, the short way round on a toroidal map.

        ``a`` and ``b`` broadcast against each other; two scalars give an ``int``.

        Examples
        --------
        >>> som = SelfOrganisingMap(rows=30, cols=30)
        >>> som.grid_distance(0, 29), som.grid_distance(0, 31), som.grid_distance(0, 465)
        (1, 1, 15)
        >>> som.grid_distance(0, [1, 2, 899]).tolist()
        [1, 2, 1]
        """
        ua, ub = np.broadcast_arrays(self._units(a, "a"), self._units(b, "b"))
        d = np.empty(ua.shape, dtype=np.int64)
        kernels.grid_distances(
            np.ravel(ua), np.ravel(ub), int(self.rows), int(self.cols), bool(self.toroidal),
            d.reshape(-1),
        )
        if d.ndim == 0:
            return int(d)
        return d

    def neighbourhood(self, unit: int, radius: float) -> IntArray:
        """Sorted indices of the units within grid distance ``radius`` of ``unit``.

        ``radius`` 0 gives the unit itself; on a toroidal map a radius of at least half the
        larger side gives every unit.

        Examples
        --------
        >>> som = SelfOrganisingMap(rows=5, cols=5)
        >>> som.neighbourhood(0, 1).tolist()
        [0, 1, 4, 5, 6, 9, 20, 21, 24]
        >>> len(som.neighbourhood(12, 2)) == som.n_units
        True
        """
        u = self._units(unit, "unit")
        if u.ndim != 0:
            raise InputError(f"unit must be a single unit index, got {unit!r}")
        try:
            r = float(radius)
        except (TypeError, ValueError):
            raise InputError(f"radius must be a number, got {radius!r}") from None
        if not r >= 0:
            raise InputError(f"radius must be >= 0, got {radius!r}")
        d = self.grid_distance(u, np.arange(self.n_units))
        return np.flatnonzero(np.asarray(d) <= r).astype(np.int64)

    def u_matrix(self) -> FloatArray:
        """Mean Euclidean weight distance of every unit to its distinct 8-neighbours
        (:func:`subsymbolic.perception.u_matrix.u_matrix`).

        Returns
        -------
        ndarray of shape (rows, cols)

        Examples
        --------
        >>> import numpy as np
        >>> w = np.arange(9.0).reshape(9, 1)
        >>> som = SelfOrganisingMap.from_arrays({"weights": w, "grid_shape": [3, 3]})
        >>> som.u_matrix().shape
        (3, 3)
        """
        return u_matrix(self._fitted_weights_t(), int(self.rows), int(self.cols), self.toroidal)

    # ------------------------------------------------------------------ persistence

    def to_arrays(self) -> dict[str, np.ndarray]:
        """The fitted map as plain arrays (no objects), for :func:`subsymbolic.io.atomic_save_npz`.

        Keys: ``weights`` ``(n_units, n_features)``, ``grid_shape`` ``[rows, cols]``,
        ``toroidal``, ``quantisation_error``, and the training parameters ``epochs``,
        ``learning_rate_start``, ``learning_rate_step``, ``radius_start``, ``radius_end``,
        ``neighbourhood``, ``init`` (0-d arrays; strings as unicode arrays).

        Examples
        --------
        >>> import numpy as np
        >>> som = SelfOrganisingMap.from_arrays({"weights": np.ones((6, 3)), "grid_shape": [2, 3]})
        >>> sorted(som.to_arrays())[:3]
        ['epochs', 'grid_shape', 'init']
        """
        wt = self._fitted_weights_t()
        return {
            "weights": np.ascontiguousarray(wt.T).copy(),
            "grid_shape": np.array([int(self.rows), int(self.cols)], dtype=np.int64),
            "toroidal": np.array(bool(self.toroidal)),
            "quantisation_error": np.array(float(getattr(self, "quantisation_error_", np.nan))),
            "epochs": np.array(int(self.epochs), dtype=np.int64),
            "learning_rate_start": np.array(float(self.learning_rate_start)),
            "learning_rate_step": np.array(float(self.learning_rate_step)),
            "radius_start": np.array(float(self.radius_start)),
            "radius_end": np.array(float(self.radius_end)),
            "neighbourhood": np.array(str(self.neighbourhood_function)),
            "init": np.array(str(self.init)),
        }

    @classmethod
    def from_arrays(
        cls, d: Mapping[str, Any], path: str | os.PathLike[str] | None = None
    ) -> SelfOrganisingMap:
        """A fitted map from the arrays of :meth:`to_arrays` (e.g. read with ``load_npz``).

        Only ``weights`` and ``grid_shape`` are required; ``toroidal`` and the training
        parameters default to :class:`~subsymbolic.config.SomConfig`'s. Keys it does not know
        are ignored.

        Raises
        ------
        InputError
            Naming ``path``, if an array is missing, of the wrong shape or type, not finite, or
            ``rows * cols`` differs from the number of weight vectors.

        Examples
        --------
        >>> import numpy as np
        >>> som = SelfOrganisingMap.from_arrays({"weights": np.zeros((6, 2)), "grid_shape": [2, 3]})
        >>> som.rows, som.cols, som.n_features_in_
        (2, 3, 2)
        """
        arrays = read_som_arrays(d, path)
        som = cls(
            rows=arrays.rows,
            cols=arrays.cols,
            toroidal=arrays.toroidal,
            **arrays.params,
        )
        try:
            som._check_params()
        except InputError as e:
            raise InputError(f"invalid SOM parameters: {e.message}", path) from None
        som._set_weights(np.array(arrays.weights.T, order="C", copy=True))
        som.quantisation_error_ = arrays.quantisation_error
        return som

    def __repr__(self) -> str:
        params = ", ".join(f"{k}={v!r}" for k, v in self.get_params().items())
        return f"{type(self).__name__}({params})"
