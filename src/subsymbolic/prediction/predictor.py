"""The perception predictor: one RBF network per motor action (paper, Fig. 3: the four).

The sonar robot's four actions give the paper's four networks; data with another number of
actions (a Gymnasium environment's) give one network for each of theirs, sized by
:meth:`~subsymbolic.config.RbfConfig.hidden_units`. Each action's triples are split once, 90 %
training and 10 % validation (paper, section 4.2), from the action's own child of the root
Generator; its network then trains from a second child
(:class:`~subsymbolic.prediction.network.RBFNetwork`). The networks train at the same time in
threads (the Numba kernels release the GIL) and give exactly the weights of training them one
after another. The fitted predictor is saved as plain arrays (``rbf.npz``), never pickled.
"""

from __future__ import annotations

import json
import os
from collections.abc import Callable, Iterator, Mapping, Sequence
from typing import Any, Self

import numpy as np
from pydantic import ValidationError

from subsymbolic.actions import N_ACTIONS, default_action_names
from subsymbolic.config import RbfConfig
from subsymbolic.cores import worker_budget
from subsymbolic.errors import InputError, format_validation_error
from subsymbolic.estimator import Estimator, check_is_fitted
from subsymbolic.io import atomic_save_npz, load_npz, parse_json
from subsymbolic.prediction.baselines import BaselineRms, baseline_rms
from subsymbolic.prediction.network import RandomState, RBFNetwork, stored_array
from subsymbolic.prediction.rbf_math import as_matrix, rms, validation_split

__all__ = ["PerceptionPredictor"]

_FORMAT_VERSION = 1
#: The end of the message for an array a predictor file lacks.
_NOT_A_PREDICTOR = " (not an RBF predictor file?)"


def _check_triples(
    before: Any, action: Any, after: Any, n_actions: int
) -> tuple[np.ndarray, np.ndarray, np.ndarray, int]:
    """The checked arrays and the number of actions (``n_actions``, checked)."""
    b = as_matrix("before", before)
    a_raw = np.asarray(action)
    p = as_matrix("after", after)
    if a_raw.ndim != 1:
        raise InputError(f"action must be a 1-D array of action ids, got shape {a_raw.shape}")
    if a_raw.dtype.kind not in "iuf":
        raise InputError(f"action must hold integer action ids, got dtype {a_raw.dtype}")
    if a_raw.dtype.kind == "f" and not np.all(np.isfinite(a_raw) & (a_raw == np.round(a_raw))):
        raise InputError("action must hold integer action ids")
    a = a_raw.astype(np.int64)
    if not (len(b) == len(a) == len(p)):
        raise InputError(
            f"before, action and after must have the same length, got "
            f"{len(b)}, {len(a)} and {len(p)}"
        )
    if b.shape[1] != p.shape[1]:
        raise InputError(f"before has {b.shape[1]} sensors but after has {p.shape[1]}")
    if isinstance(n_actions, bool) or not isinstance(n_actions, int | np.integer) \
            or n_actions < 1:
        raise InputError(f"n_actions must be an integer >= 1, got {n_actions!r}", "n_actions")
    n = int(n_actions)
    bad = (a < 0) | (a >= n)
    if np.any(bad):
        raise InputError(f"action ids must be 0..{n - 1}; found {int(a[bad][0])}")
    return b, a, p, n


def _action_id(action: Any, n_actions: int) -> int:
    names = default_action_names(n_actions)
    if isinstance(action, str):
        if action not in names:
            raise InputError(f"unknown action {action!r}; expected one of {names}")
        return names.index(action)
    if isinstance(action, bool) or not isinstance(action, int | np.integer):
        raise InputError(f"action must be an id 0..{n_actions - 1} or a name, got {action!r}")
    if not 0 <= int(action) < n_actions:
        raise InputError(f"action id must be 0..{n_actions - 1}, got {action}")
    return int(action)


class _Subset:
    """One action's training and validation data."""

    def __init__(
        self,
        a: int,
        name: str,
        X: np.ndarray,
        Y: np.ndarray,
        fraction: float,
        rng: np.random.Generator,
    ) -> None:
        n = len(X)
        train_idx, val_idx = validation_split(n, fraction, rng)
        n_val = len(val_idx)
        self.action = a
        self.name = name
        self.n_total = n
        self.n_val = n_val
        self.n_train = n - n_val
        if n_val < 2 or self.n_train < 1:
            raise InputError(
                f"action {name!r} has {n} triples: a {fraction:.0%} validation split leaves "
                f"{n_val} validation and {self.n_train} training triples; at least 2 validation "
                "triples and 1 training triple are needed"
            )
        self.X_train, self.Y_train = X[train_idx], Y[train_idx]
        self.X_val, self.Y_val = X[val_idx], Y[val_idx]
        self.mean_val_rms = rms(
            np.broadcast_to(self.Y_train.mean(axis=0), self.Y_val.shape), self.Y_val
        )
        self._baselines: BaselineRms | None = None

    @property
    def baselines(self) -> BaselineRms:
        """The mean, no-change and kNN predictors' validation RMS (computed on first use)."""
        if self._baselines is None:
            self._baselines = baseline_rms(self.X_train, self.Y_train, self.X_val, self.Y_val)
        return self._baselines

    def require_hidden(self, n_hidden: int) -> None:
        if n_hidden > self.n_train:
            raise InputError(
                f"action {self.name!r} has {self.n_total} triples: its "
                f"{self.n_train} training triples are fewer than the {n_hidden} hidden units "
                "(centres are drawn from the training triples)"
            )


def _subsets(
    before: Any,
    action: Any,
    after: Any,
    config: RbfConfig,
    random_state: RandomState,
    n_actions: int = N_ACTIONS,
) -> tuple[list[_Subset], list[np.random.Generator], int]:
    """Per-action splits (seeded) and one network Generator per action (``n_actions``: as
    :meth:`PerceptionPredictor.fit`'s)."""
    b, a, p, n = _check_triples(before, action, after, n_actions)
    X_all, Y_all = (p, b) if config.direction == "backward" else (b, p)
    children = np.random.default_rng(random_state).spawn(n)
    names = default_action_names(n)
    subsets: list[_Subset] = []
    net_rngs: list[np.random.Generator] = []
    for act, child in enumerate(children):
        split_rng, net_rng = child.spawn(2)
        mask = a == act
        subsets.append(_Subset(
            act, names[act], X_all[mask], Y_all[mask], config.validation_fraction, split_rng
        ))
        net_rngs.append(net_rng)
    return subsets, net_rngs, b.shape[1]


def _fit_all(
    jobs: Sequence[tuple[RBFNetwork, _Subset]],
    n_jobs: int | None,
    done: Callable[[int], None] | None = None,
) -> Iterator[RBFNetwork]:
    """Fit independent networks, several at once in threads; yields them in ``jobs`` order.

    Each network has its own Generator and data, and the Numba kernels release the GIL, so the
    fits run in parallel and give exactly the weights of fitting one after another. The largest
    networks start first (longest job first), so the last one to finish is a small one and no
    core waits long for it. ``done(i)`` is called as job ``i`` finishes. ``n_jobs`` None: the
    free cores (:func:`subsymbolic.cores.worker_budget`).
    """
    if n_jobs is not None and int(n_jobs) < 1:
        raise InputError(f"n_jobs must be at least 1, got {n_jobs}", "n_jobs")
    if len(jobs) <= 1:
        workers = 1
    else:
        workers = worker_budget(limit=len(jobs)) if n_jobs is None else int(n_jobs)

    def fit(i: int) -> RBFNetwork:
        net, sub = jobs[i]
        net.fit(sub.X_train, sub.Y_train, sub.X_val, sub.Y_val)
        return net

    if workers == 1 or len(jobs) <= 1:
        for i in range(len(jobs)):
            net = fit(i)
            if done is not None:
                done(i)
            yield net
        return
    from concurrent.futures import ThreadPoolExecutor, as_completed

    pool = ThreadPoolExecutor(max_workers=min(workers, len(jobs)))
    try:
        largest_first = sorted(range(len(jobs)), key=lambda i: -jobs[i][0].n_hidden)
        futures = {pool.submit(fit, i): i for i in largest_first}
        if done is not None:
            for future in as_completed(futures):
                future.result()
                done(futures[future])
        results = [f.result() for f in sorted(futures, key=futures.__getitem__)]
    except BaseException:  # Ctrl-C or a failed fit: the networks not started are not trained
        pool.shutdown(wait=False, cancel_futures=True)
        raise
    pool.shutdown()
    yield from results


def _recorded_baselines(
    arrays: Mapping[str, np.ndarray], path: str | os.PathLike[str] | None, n_actions: int
) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """The no-change and kNN RMS and kNN ``k`` of a predictor file (NaN / -1: not recorded).

    Files written before the baselines were recorded lack all three arrays; a file with some of
    them, or malformed ones, is refused.
    """
    names = ("no_change_val_rms", "knn_val_rms", "knn_k")
    present = [n for n in names if n in arrays]
    if not present:
        return np.full(n_actions, np.nan), np.full(n_actions, np.nan), np.full(n_actions, -1)
    if len(present) != len(names):
        missing = ", ".join(repr(n) for n in names if n not in arrays)
        raise InputError(f"missing array(s) {missing} beside the other baselines", path)
    no_change, knn = (_per_action_rms(arrays, name, path, n_actions) for name in names[:2])
    k = np.asarray(arrays["knn_k"])
    if k.shape != (n_actions,) or k.dtype.kind not in "iu" or np.any(k < 1):
        raise InputError(f"array 'knn_k' must be {n_actions} positive integers", path)
    return no_change, knn, k.astype(np.int64)


def _per_action_rms(
    arrays: Mapping[str, np.ndarray], name: str, path: str | os.PathLike[str] | None,
    n_actions: int,
) -> np.ndarray:
    """The array ``name`` of a predictor file: one finite RMS per action, as float64."""
    v = stored_array(arrays, name, path, _NOT_A_PREDICTOR)
    if v.shape != (n_actions,) or v.dtype.kind != "f" or not np.all(np.isfinite(v)):
        raise InputError(f"array {name!r} must be {n_actions} finite numbers", path)
    return v.astype(np.float64)


class PerceptionPredictor(Estimator):
    """One RBF network per motor action, predicting perceptions (paper, Fig. 3: the four).

    :meth:`get_params` and :meth:`set_params` follow scikit-learn
    (:class:`~subsymbolic.estimator.Estimator`): the parameters are ``config``,
    ``random_state``, ``n_jobs`` and ``training_curve``.

    Parameters
    ----------
    config
        Network sizes and training parameters (defaults: the paper's).
        ``config.direction == "backward"`` (the paper's planner) maps the perception *after* an
        action to the one *before* it; ``"forward"`` maps before to after.
    random_state
        Generator or seed; each action gets its own child stream (split, then network).
    n_jobs
        Networks trained at the same time, in threads (the Numba kernels release the GIL);
        ``None`` uses the free cores. Results do not depend on it.
    training_curve
        Record every epoch's training RMS (:meth:`histories`, Fig. 7). False computes it only
        for the kept weights: about a third less training work, and the same networks, the same
        validation curves and the same predictions (:class:`RBFNetwork`'s ``training_curve``).

    Attributes
    ----------
    networks_ : list of RBFNetwork
        One fitted network per action id.
    n_actions_ : int
        Number of actions (networks): the sonar robot's four, or the data's.
    n_features_in_ : int
        Sensors per perception.
    split_sizes_ : ndarray of shape (n_actions, 2)
        Training and validation triples per action.
    mean_val_rms_ : ndarray of shape (n_actions,)
        Validation RMS of the mean predictor (the training targets' mean), for comparison.
    no_change_val_rms_, knn_val_rms_ : ndarray of shape (n_actions,)
        Validation RMS of the "no change" predictor (the target is the input) and of the
        k-nearest-neighbour regressor (:mod:`subsymbolic.prediction.baselines`); NaN for a
        predictor read from a file written before they were recorded.
    knn_k_ : ndarray of int64, shape (n_actions,)
        The ``k`` the kNN regressor chose on each training split (-1 where not recorded).

    Examples
    --------
    >>> import numpy as np
    >>> rng = np.random.default_rng(0)
    >>> before = rng.uniform(0.2, 3.0, (400, 16)); action = np.arange(400) % 4
    >>> after = np.clip(before + 0.1 * (action[:, None] - 1.5), 0.15, 5.0)
    >>> cfg = RbfConfig(hidden_forward=10, hidden_backward=10, hidden_left=8, hidden_right=8)
    >>> pp = PerceptionPredictor(cfg, random_state=3).fit(before, action, after)
    >>> pp.predict_all(after[0]).shape
    (4, 16)
    >>> six = PerceptionPredictor(RbfConfig(hidden_forward=8), random_state=3).fit(
    ...     before, np.arange(400) % 6, after, n_actions=6)
    >>> six.n_actions_, [row["hidden_units"] for row in six.report()]
    (6, [8, 8, 8, 8, 8, 8])
    """

    def __init__(
        self,
        config: RbfConfig | None = None,
        random_state: RandomState = None,
        n_jobs: int | None = None,
        training_curve: bool = True,
    ) -> None:
        self.config = config
        self.random_state = random_state
        self.n_jobs = n_jobs
        self.training_curve = training_curve

    @classmethod
    def from_config(
        cls, config: RbfConfig, random_state: RandomState = None, n_jobs: int | None = None
    ) -> PerceptionPredictor:
        """The predictor of an :class:`~subsymbolic.config.RbfConfig` (as the map's and the
        network's ``from_config``); the predictor keeps the whole section, whose per-action
        sizes and direction it needs besides the networks' training parameters."""
        return cls(config, random_state=random_state, n_jobs=n_jobs)

    @property
    def _config(self) -> RbfConfig:
        return self.config if self.config is not None else RbfConfig()

    def fit(self, before: Any, action: Any, after: Any, n_actions: int = N_ACTIONS) -> Self:
        """Train one network per action on experience triples.

        Parameters
        ----------
        before, after
            Perceptions before and after each action, ``(N, n_sensors)``.
        action
            Action ids ``(N,)`` in ``0 .. n_actions - 1`` (the sonar robot's
            :class:`~subsymbolic.actions.Action`, or a Gymnasium environment's).
        n_actions
            Number of actions, one network each (default: the sonar robot's four; a dataset's
            :attr:`~subsymbolic.experience.Experience.n_actions`); every action needs enough
            triples for its validation split and hidden units.

        Returns
        -------
        self
        """
        cfg = self._config
        subsets, net_rngs, n_features = _subsets(
            before, action, after, cfg, self.random_state, n_actions
        )
        hidden = cfg.hidden_units(len(subsets))
        for sub in subsets:
            sub.require_hidden(hidden[sub.action])
        jobs = [
            (
                RBFNetwork.from_config(hidden[sub.action], cfg, random_state=rng)
                .set_training_curve(self.training_curve),
                sub,
            )
            for sub, rng in zip(subsets, net_rngs, strict=True)
        ]
        self.networks_ = list(_fit_all(jobs, self.n_jobs))
        self.n_actions_ = len(subsets)
        self.n_features_in_ = n_features
        self.split_sizes_ = np.array([[s.n_train, s.n_val] for s in subsets], dtype=np.int64)
        self.mean_val_rms_ = np.array([s.mean_val_rms for s in subsets])
        self.no_change_val_rms_ = np.array([s.baselines.no_change for s in subsets])
        self.knn_val_rms_ = np.array([s.baselines.knn for s in subsets])
        self.knn_k_ = np.array([s.baselines.knn_k for s in subsets], dtype=np.int64)
        return self

    def _check_fitted(self) -> None:
        check_is_fitted(self, "networks_", "fit() or from_arrays()")

    def predict(self, action: int | str, perceptions: Any) -> np.ndarray:
        """The network of ``action`` applied to ``perceptions`` (``(n, 16)`` or ``(16,)``).

        With the default backward direction the result is the predicted perception *before*
        ``action`` (the predecessor the scent search needs).
        """
        self._check_fitted()
        return self.networks_[_action_id(action, self.n_actions_)].predict(perceptions)

    def predict_all(self, perception: Any) -> np.ndarray:
        """Every network applied to one perception: ``(n_actions, n_sensors)``, in action-id
        order."""
        self._check_fitted()
        p = np.asarray(perception, dtype=np.float64)
        if p.ndim != 1:
            raise InputError(f"perception must be 1-D, got shape {p.shape}")
        return np.stack([net.predict(p) for net in self.networks_])

    def report(self) -> list[dict[str, Any]]:
        """One row per action: sizes, stopping, kept training / validation RMS, and the
        validation RMS of the baselines (mean, no change, kNN with its ``k``).

        RMS values are the root mean squared error over samples and sensors, in metres.
        ``beats_mean`` says whether the network's validation RMS is below the mean predictor's.
        """
        self._check_fitted()
        rows = []
        names = default_action_names(self.n_actions_)
        for a, net in enumerate(self.networks_):
            best = net.best_iteration_
            rows.append(
                {
                    "action": names[a],
                    "action_id": a,
                    "hidden_units": int(net.centres_.shape[0]),
                    "n_train": int(self.split_sizes_[a, 0]),
                    "n_val": int(self.split_sizes_[a, 1]),
                    "stop_iteration": int(net.n_iterations_),
                    "best_iteration": int(best),
                    "stop_reason": net.stop_reason_,
                    "train_rms": float(net.history_["train_rms"][best]),
                    "val_rms": float(net.history_["val_rms"][best]),
                    "mean_val_rms": float(self.mean_val_rms_[a]),
                    "no_change_val_rms": float(self.no_change_val_rms_[a]),
                    "knn_val_rms": float(self.knn_val_rms_[a]),
                    "knn_k": int(self.knn_k_[a]),
                    "beats_mean": bool(
                        net.history_["val_rms"][best] < self.mean_val_rms_[a]
                    ),
                }
            )
        return rows

    def histories(self) -> list[dict[str, Any]]:
        """Training curves per action, in the form :func:`.rbf_figures.plot_curves` takes."""
        self._check_fitted()
        names = default_action_names(self.n_actions_)
        return [
            {
                "action": names[a],
                "train_rms": net.history_["train_rms"],
                "val_rms": net.history_["val_rms"],
                "best_iteration": net.best_iteration_,
                "mean_val_rms": float(self.mean_val_rms_[a]),
            }
            for a, net in enumerate(self.networks_)
        ]

    # ---- persistence -----------------------------------------------------------------------

    def to_arrays(self) -> dict[str, np.ndarray]:
        """Everything needed to rebuild the fitted predictor, as plain arrays (no pickles)."""
        self._check_fitted()
        text = json.dumps(self._config.model_dump(mode="json"), sort_keys=True)
        out: dict[str, np.ndarray] = {
            "rbf_format_version": np.array(_FORMAT_VERSION, dtype=np.int64),
            "rbf_config_json": np.frombuffer(text.encode("utf-8"), dtype=np.uint8).copy(),
            "n_features": np.array(self.n_features_in_, dtype=np.int64),
            "split_sizes": self.split_sizes_.copy(),
            "mean_val_rms": self.mean_val_rms_.copy(),
            "no_change_val_rms": self.no_change_val_rms_.copy(),
            "knn_val_rms": self.knn_val_rms_.copy(),
            "knn_k": self.knn_k_.copy(),
        }
        for a, net in enumerate(self.networks_):
            for key, value in net.to_arrays().items():
                out[f"net{a}_{key}"] = value
        return out

    @classmethod
    def from_arrays(
        cls,
        arrays: Mapping[str, np.ndarray],
        path: str | os.PathLike[str] | None = None,
        n_features: int | None = None,
    ) -> PerceptionPredictor:
        """Rebuild a fitted predictor from :meth:`to_arrays` output, validating every array.

        Raises :class:`~subsymbolic.errors.InputError` naming ``path`` for a missing, malformed
        or inconsistent array, and when the networks' input size is not ``n_features``.

        Examples
        --------
        >>> import numpy as np
        >>> rng = np.random.default_rng(0)
        >>> b = rng.uniform(0.2, 3, (200, 4)); a = np.arange(200) % 4; p = b[:, ::-1]
        >>> cfg = RbfConfig(hidden_forward=5, hidden_backward=5, hidden_left=5, hidden_right=5)
        >>> pp = PerceptionPredictor(cfg, random_state=0).fit(b, a, p)
        >>> pp2 = PerceptionPredictor.from_arrays(pp.to_arrays(), n_features=4)
        >>> bool(np.allclose(pp2.predict_all(b[0]), pp.predict_all(b[0])))
        True
        """
        def need(key: str) -> np.ndarray:
            return stored_array(arrays, key, path, _NOT_A_PREDICTOR)

        version = need("rbf_format_version")
        if version.shape != () or version.dtype.kind not in "iu" or int(version) != _FORMAT_VERSION:
            raise InputError(f"unsupported RBF predictor format {version!r}", path)
        raw = need("rbf_config_json")
        if raw.dtype != np.uint8 or raw.ndim != 1:
            raise InputError("array 'rbf_config_json' must be 1-D uint8", path)
        try:
            config = RbfConfig.model_validate(parse_json(raw.tobytes(), path))
        except InputError as e:
            raise InputError(
                f"array 'rbf_config_json' is not valid JSON ({e.message})", path
            ) from None
        except ValidationError as e:
            raise InputError(
                f"invalid RBF configuration: {format_validation_error(e)}", path
            ) from None
        nf = need("n_features")
        if nf.shape != () or nf.dtype.kind not in "iu" or int(nf) < 1:
            raise InputError("array 'n_features' must be a positive integer scalar", path)
        d = int(nf)
        if n_features is not None and d != n_features:
            raise InputError(
                f"the predictor takes perceptions of {d} sensors but {n_features} are expected",
                path,
            )
        split = need("split_sizes")
        if (
            split.ndim != 2
            or split.shape[0] < 1
            or split.shape[1] != 2
            or split.dtype.kind not in "iu"
            or np.any(split < 1)
        ):
            raise InputError("array 'split_sizes' must be (n_actions, 2) positive counts", path)
        n_actions = int(split.shape[0])  # one network per action; the sonar robot's files: 4
        names = default_action_names(n_actions)
        hidden = config.hidden_units(n_actions)
        mean_rms = _per_action_rms(arrays, "mean_val_rms", path, n_actions)
        baselines = _recorded_baselines(arrays, path, n_actions)
        if f"net{n_actions}_centres" in arrays:
            raise InputError(f"the file holds more networks than its {n_actions} actions", path)
        networks = []
        for a in range(n_actions):
            net = RBFNetwork.from_arrays(arrays, path, prefix=f"net{a}_", config=config)
            if net.centres_.shape[0] != hidden[a] or net.bias != config.bias:
                raise InputError(
                    f"network {a} ({names[a]}) has {net.centres_.shape[0]} hidden units "
                    f"and bias={net.bias}, but its configuration says "
                    f"{hidden[a]} and bias={config.bias}",
                    path,
                )
            if net.n_features_in_ != d or net.n_outputs_ != d:
                raise InputError(
                    f"network {a} ({names[a]}) maps {net.n_features_in_} to "
                    f"{net.n_outputs_} sensors but the file declares {d} sensors",
                    path,
                )
            networks.append(net)
        pp = cls(config, training_curve=all(net.training_curve for net in networks))
        pp.networks_ = networks
        pp.n_actions_ = n_actions
        pp.n_features_in_ = d
        pp.split_sizes_ = split.astype(np.int64)
        pp.mean_val_rms_ = mean_rms
        pp.no_change_val_rms_, pp.knn_val_rms_, pp.knn_k_ = baselines
        return pp

    def save(self, path: str | os.PathLike[str]) -> None:
        """Write :meth:`to_arrays` to an ``.npz`` file atomically."""
        atomic_save_npz(path, self.to_arrays())

    @classmethod
    def load(
        cls, path: str | os.PathLike[str], n_features: int | None = None
    ) -> PerceptionPredictor:
        """Read a predictor written by :meth:`save` (safe ``.npz`` loading, validated)."""
        return cls.from_arrays(load_npz(path), path, n_features=n_features)
