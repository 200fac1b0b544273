"""The paper's Fig. 6: validation error against the number of hidden units, per action.

:data:`SWEEP_SIZES` is the one list of sizes: ``subsymbolic reproduce`` (the run directory's
``rbf_sweep.csv``) and ``subsymbolic rbf sweep`` both draw it.
"""

from __future__ import annotations

import math
from collections.abc import Callable, Sequence
from typing import Any

import numpy as np

from subsymbolic.actions import ACTION_NAMES
from subsymbolic.config import RbfConfig
from subsymbolic.errors import InputError
from subsymbolic.prediction.network import RandomState, RBFNetwork
from subsymbolic.prediction.predictor import PerceptionPredictor, _fit_all, _Subset, _subsets

__all__ = ["DEFAULT_SWEEP_SIZES", "QUICK_SWEEP_SIZES", "SWEEP_SIZES", "sweep_hidden_units"]

#: Hidden-unit sizes of Fig. 6 (the paper's report; 250 and 200 are the sizes it chose).
SWEEP_SIZES: tuple[int, ...] = (10, 25, 50, 100, 150, 200, 250, 300)
#: The sizes of a ``--quick`` run (a small smoke version).
QUICK_SWEEP_SIZES: tuple[int, ...] = (5, 10, 20, 40)
#: The sizes :func:`sweep_hidden_units` tries by default: :data:`SWEEP_SIZES`.
DEFAULT_SWEEP_SIZES: tuple[int, ...] = SWEEP_SIZES


def sweep_hidden_units(
    before: Any,
    action: Any,
    after: Any,
    sizes: Sequence[int] = DEFAULT_SWEEP_SIZES,
    config: RbfConfig | None = None,
    random_state: RandomState = None,
    progress: Callable[[int, int, str], None] | None = None,
    n_jobs: int | None = None,
    fitted: PerceptionPredictor | None = None,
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
    trained again, and the table is the same either way (``reproduce`` saves a fifth of the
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
        Networks trained at the same time, in threads; ``None`` uses every usable core. The
        table does not depend on it.
    fitted
        Optional :class:`PerceptionPredictor` fitted with the same triples, ``config`` and
        ``random_state``; its networks fill the cells of the configured sizes.

    Returns
    -------
    dict of str to ndarray
        Columns of equal length, one row per (action, size): ``action`` (id), ``action_name``,
        ``n_hidden``, ``n_train``, ``n_val``, ``skipped``, ``val_rms`` and ``train_rms`` (of the
        kept weights), ``iterations`` (epochs until the stopping rule), ``best_iteration``,
        ``mean_val_rms`` (the mean predictor's validation RMS).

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
    rows: dict[str, list[Any]] = {
        key: []
        for key in (
            "action",
            "action_name",
            "n_hidden",
            "n_train",
            "n_val",
            "skipped",
            "val_rms",
            "train_rms",
            "iterations",
            "best_iteration",
            "mean_val_rms",
        )
    }
    hidden = cfg.hidden_units()
    reused = _fitted_networks(fitted, subsets, hidden)
    cells = [
        (sub, size, base_rng if size == hidden[sub.action] else child)
        for sub, base_rng in zip(subsets, net_rngs, strict=True)
        for size, child in zip(size_list, base_rng.spawn(len(size_list)), strict=True)
    ]
    jobs = [
        (RBFNetwork.from_config(size, cfg, random_state=rng).set_training_curve(False), sub)
        for sub, size, rng in cells
        if size <= sub.n_train and not (size == hidden[sub.action] and sub.action in reused)
    ]
    finished = [0]

    def report(label: str) -> None:
        finished[0] += 1
        if progress is not None:
            progress(finished[0], len(cells), label)

    def done(i: int) -> None:
        net, sub = jobs[i]
        best = net.best_iteration_
        report(
            f"{ACTION_NAMES[sub.action]} {net.n_hidden} units: "
            f"val RMS {net.history_['val_rms'][best]:.3f} m"
        )

    trained = iter(_fit_all(jobs, n_jobs, done))
    for sub, size, _rng in cells:
        skipped = size > sub.n_train
        val = train = math.nan
        iters = best = -1
        if skipped:
            report(f"{ACTION_NAMES[sub.action]} {size} units: skipped")
        else:
            if size == hidden[sub.action] and sub.action in reused:
                net = reused[sub.action]
                report(f"{ACTION_NAMES[sub.action]} {size} units: the model's network")
            else:
                net = next(trained)
            best = net.best_iteration_
            val = float(net.history_["val_rms"][best])
            train = float(net.history_["train_rms"][best])
            iters = net.n_iterations_
        for key, value in (
            ("action", sub.action),
            ("action_name", ACTION_NAMES[sub.action]),
            ("n_hidden", size),
            ("n_train", sub.n_train),
            ("n_val", sub.n_val),
            ("skipped", skipped),
            ("val_rms", val),
            ("train_rms", train),
            ("iterations", iters),
            ("best_iteration", best),
            ("mean_val_rms", sub.mean_val_rms),
        ):
            rows[key].append(value)
    return {
        "action": np.array(rows["action"], dtype=np.int64),
        "action_name": np.array(rows["action_name"], dtype="U16"),
        "n_hidden": np.array(rows["n_hidden"], dtype=np.int64),
        "n_train": np.array(rows["n_train"], dtype=np.int64),
        "n_val": np.array(rows["n_val"], dtype=np.int64),
        "skipped": np.array(rows["skipped"], dtype=bool),
        "val_rms": np.array(rows["val_rms"], dtype=np.float64),
        "train_rms": np.array(rows["train_rms"], dtype=np.float64),
        "iterations": np.array(rows["iterations"], dtype=np.int64),
        "best_iteration": np.array(rows["best_iteration"], dtype=np.int64),
        "mean_val_rms": np.array(rows["mean_val_rms"], dtype=np.float64),
    }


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
        name = ACTION_NAMES[sub.action]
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
