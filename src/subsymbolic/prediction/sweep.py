"""The paper's Fig. 6: validation error against the number of hidden units, per action.

The sizes are :data:`subsymbolic.presets.SWEEP_SIZES`, the one list that ``subsymbolic
reproduce`` (the run directory's ``rbf_sweep.csv``) and ``subsymbolic rbf sweep`` both draw.
"""

from __future__ import annotations

import math
from collections.abc import Callable, Mapping, Sequence
from typing import Any

import numpy as np

from subsymbolic.config import RbfConfig
from subsymbolic.errors import InputError
from subsymbolic.prediction.network import RandomState, RBFNetwork
from subsymbolic.prediction.predictor import PerceptionPredictor, _fit_all, _Subset, _subsets
from subsymbolic.presets import SWEEP_SIZES

__all__ = [
    "TRAINED_COLUMNS",
    "sweep_hidden_units",
]


def sweep_hidden_units(
    before: Any,
    action: Any,
    after: Any,
    sizes: Sequence[int] = SWEEP_SIZES,
    config: RbfConfig | None = None,
    random_state: RandomState = None,
    progress: Callable[[int, int, str], None] | None = None,
    n_jobs: int | None = None,
    fitted: PerceptionPredictor | None = None,
    kept: Mapping[tuple[int, int], Mapping[str, Any]] | None = None,
    on_row: Callable[[dict[str, Any]], None] | None = None,
) -> dict[str, np.ndarray]:
    """Train one network per action and size; the table behind the paper's Fig. 6.

    Every action is split once (the same way :class:`PerceptionPredictor` splits it for the same
    ``random_state``). The size the configuration gives an action (``config.hidden_*``, the
    paper's 250 and 200) takes that action's network stream itself, so its network *is* the
    predictor's network for that action (the one the planners use); every other size gets its
    own child of that stream. A size larger than an action's training subset cannot draw its
    centres and is reported as a row with ``skipped=True`` and NaN errors.

    Because of that, a predictor already fitted on the same triples with the same ``config`` and
    ``random_state`` (``fitted``) holds those networks: they are taken from it instead of being
    trained again, and the table is the same either way (``reproduce`` saves about a sixth of the
    sweep so). Each taken network is checked against the action's validation split: its
    recorded validation error must be the one it has on that split.

    Parameters
    ----------
    before, action, after
        Experience triples, as for :meth:`PerceptionPredictor.fit`.
    sizes
        Hidden-unit counts to try (positive integers).
    config
        Training parameters and direction (the ``hidden_*`` fields are not used).
    random_state
        Generator or seed.
    progress
        Called as ``progress(done, total, label)`` after each (action, size) pair.
    n_jobs
        Networks trained at the same time, in threads; ``None`` uses the free cores. The
        table does not depend on it.
    fitted
        Optional :class:`PerceptionPredictor` fitted with the same triples, ``config`` and
        ``random_state``; its networks fill the cells of the configured sizes.
    kept
        Cells already trained by an interrupted sweep of the same triples, ``config``,
        ``random_state`` and sizes, keyed by ``(action id, n_hidden)``: the
        :data:`TRAINED_COLUMNS` of each row ``on_row`` was given. They are not trained again;
        every cell has its own stream, so the table is the one an uninterrupted sweep gives.
    on_row
        Called with each newly trained cell's row (a dict of the table's columns) as it
        finishes, in the calling thread: what a caller saves to resume an interrupted sweep.

    Returns
    -------
    dict of str to ndarray
        Columns of equal length, one row per (action, size): ``action`` (id), ``action_name``,
        ``n_hidden``, ``n_train``, ``n_val``, ``skipped``, ``val_rms`` and ``train_rms`` (of the
        kept weights), ``iterations`` (epochs until the stopping rule), ``best_iteration``,
        ``mean_val_rms`` (the mean predictor's validation RMS), then the other baselines'
        validation RMS on the action's split, ``no_change_val_rms`` and ``knn_val_rms`` with the
        ``knn_k`` it chose (:mod:`subsymbolic.prediction.baselines`), and ``configured`` (the
        size is the one ``config`` gives the action: the network the planners use).

    Examples
    --------
    >>> import numpy as np
    >>> rng = np.random.default_rng(0)
    >>> b = rng.uniform(0.2, 3, (200, 4)); a = np.arange(200) % 4; p = b[:, ::-1]
    >>> t = sweep_hidden_units(b, a, p, sizes=(5, 60), random_state=0)
    >>> t["n_hidden"].tolist(), t["skipped"].tolist()
    ([5, 60, 5, 60, 5, 60, 5, 60], [False, True, False, True, False, True, False, True])
    """
    cfg = config if config is not None else RbfConfig()
    size_list = [int(s) for s in sizes]
    if not size_list or any(s < 1 for s in size_list):
        raise InputError(f"sizes must be positive integers, got {list(sizes)}", "sizes")
    subsets, net_rngs, _ = _subsets(before, action, after, cfg, random_state)
    hidden = cfg.hidden_units(len(subsets))
    reused = _fitted_networks(fitted, subsets, hidden)
    kept_rows = _check_kept(kept, size_list, subsets)
    cells = [
        (sub, size, base_rng if size == hidden[sub.action] else child)
        for sub, base_rng in zip(subsets, net_rngs, strict=True)
        for size, child in zip(size_list, base_rng.spawn(len(size_list)), strict=True)
    ]

    def from_model(sub: _Subset, size: int) -> bool:
        return size == hidden[sub.action] and sub.action in reused

    jobs = [
        (RBFNetwork.from_config(size, cfg, random_state=rng).set_training_curve(False), sub)
        for sub, size, rng in cells
        if size <= sub.n_train and (sub.action, size) not in kept_rows and not from_model(sub, size)
    ]
    finished = [0]
    table_rows: dict[tuple[int, int], dict[str, Any]] = {}

    def record(sub: _Subset, size: int, net: RBFNetwork | None, label: str) -> None:
        """The cell's row (``net`` None: skipped), told to ``progress`` and ``on_row``."""
        configured = size == hidden[sub.action]
        if (sub.action, size) in kept_rows:
            row = _cell_row(sub, size, None, configured)
            row.update(kept_rows[(sub.action, size)], skipped=False)
        else:
            row = _cell_row(sub, size, net, configured)
            if net is not None and not from_model(sub, size) and on_row is not None:
                on_row(dict(row))
        table_rows[(sub.action, size)] = row
        finished[0] += 1
        if progress is not None:
            progress(finished[0], len(cells), f"{sub.name} {size} units: {label}")

    for sub, size, _rng in cells:  # what needs no training first: kept, skipped, the model's
        if (sub.action, size) in kept_rows:
            record(sub, size, None, "kept from the interrupted sweep")
        elif size > sub.n_train:
            record(sub, size, None, "skipped")
        elif from_model(sub, size):
            record(sub, size, reused[sub.action], "the model's network")

    def done(i: int) -> None:
        net, sub = jobs[i]
        val = net.history_["val_rms"][net.best_iteration_]
        record(sub, net.n_hidden, net, f"val RMS {val:.3f} m")

    for _ in _fit_all(jobs, n_jobs, done):
        pass
    ordered = [table_rows[(sub.action, size)] for sub, size, _rng in cells]
    return {
        key: np.array([row[key] for row in ordered], dtype=dtype)
        for key, dtype in _COLUMNS.items()
    }


#: The table's columns and their types, in order.
_COLUMNS: dict[str, Any] = {
    "action": np.int64,
    "action_name": "U16",
    "n_hidden": np.int64,
    "n_train": np.int64,
    "n_val": np.int64,
    "skipped": bool,
    "val_rms": np.float64,
    "train_rms": np.float64,
    "iterations": np.int64,
    "best_iteration": np.int64,
    "mean_val_rms": np.float64,
    "no_change_val_rms": np.float64,
    "knn_val_rms": np.float64,
    "knn_k": np.int64,
    "configured": bool,
}
#: The columns a trained network decides (the rest follow from the split): what
#: :func:`sweep_hidden_units` hands ``on_row`` and takes back as ``kept``.
TRAINED_COLUMNS: tuple[str, ...] = ("val_rms", "train_rms", "iterations", "best_iteration")


def _check_kept(
    kept: Mapping[tuple[int, int], Mapping[str, Any]] | None,
    sizes: Sequence[int],
    subsets: Sequence[_Subset],
) -> dict[tuple[int, int], dict[str, Any]]:
    """``kept`` as plain rows of :data:`TRAINED_COLUMNS`, each for a cell this sweep trains."""
    out: dict[tuple[int, int], dict[str, Any]] = {}
    for key, row in (kept or {}).items():
        a, h = (int(k) for k in key)
        trainable = 0 <= a < len(subsets) and h in sizes and h <= subsets[a].n_train
        if not trainable or set(row) != set(TRAINED_COLUMNS):
            raise InputError(
                f"kept cell {key!r} is not a trained cell of this sweep with the columns "
                f"{', '.join(TRAINED_COLUMNS)}",
                "kept",
            )
        val, train = float(row["val_rms"]), float(row["train_rms"])
        iters, best = int(row["iterations"]), int(row["best_iteration"])
        if not (math.isfinite(val) and math.isfinite(train) and 0 <= best <= iters):
            raise InputError(f"kept cell {key!r} holds impossible values {dict(row)!r}", "kept")
        out[(a, h)] = {"val_rms": val, "train_rms": train, "iterations": iters,
                       "best_iteration": best}
    return out


def _cell_row(
    sub: _Subset, size: int, net: RBFNetwork | None, configured: bool
) -> dict[str, Any]:
    """One row of the table; ``net`` None gives a skipped row (NaN errors, -1 epochs)."""
    baselines = sub.baselines
    row: dict[str, Any] = {
        "action": sub.action,
        "action_name": sub.name,
        "n_hidden": size,
        "n_train": sub.n_train,
        "n_val": sub.n_val,
        "skipped": net is None,
        "val_rms": math.nan,
        "train_rms": math.nan,
        "iterations": -1,
        "best_iteration": -1,
        "mean_val_rms": sub.mean_val_rms,
        "no_change_val_rms": baselines.no_change,
        "knn_val_rms": baselines.knn,
        "knn_k": baselines.knn_k,
        "configured": configured,
    }
    if net is not None:
        best = net.best_iteration_
        row.update(
            val_rms=float(net.history_["val_rms"][best]),
            train_rms=float(net.history_["train_rms"][best]),
            iterations=int(net.n_iterations_),
            best_iteration=int(best),
        )
    return row


def _fitted_networks(
    fitted: PerceptionPredictor | None, subsets: Sequence[_Subset], hidden: Sequence[int]
) -> dict[int, RBFNetwork]:
    """The networks of ``fitted`` by action id, each checked to belong to these splits."""
    if fitted is None:
        return {}
    networks = fitted.networks_  # raises NotFittedError when it is not fitted
    out: dict[int, RBFNetwork] = {}
    for sub in subsets:
        net = networks[sub.action]
        name = sub.name
        if net.n_hidden != hidden[sub.action] or net.n_features_in_ != sub.X_val.shape[1]:
            raise InputError(
                f"the fitted predictor's {name!r} network has {net.n_hidden} units and "
                f"{net.n_features_in_} inputs; the sweep's configuration gives "
                f"{hidden[sub.action]} units and the triples {sub.X_val.shape[1]} sensors",
                "fitted",
            )
        recorded = float(net.history_["val_rms"][net.best_iteration_])
        measured = net.rms(sub.X_val, sub.Y_val)
        if not math.isclose(measured, recorded, rel_tol=1e-9, abs_tol=1e-12):
            raise InputError(
                f"the fitted predictor's {name!r} network was not validated on this split "
                f"(validation RMS {measured:.6g} m here, {recorded:.6g} m recorded): it was "
                "trained on other triples, another configuration or another random_state",
                "fitted",
            )
        out[sub.action] = net
    return out
