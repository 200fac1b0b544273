"""Fig. 6's sizes: one list, drawn by ``reproduce`` and ``rbf sweep`` alike (issue 12)."""

from __future__ import annotations

import numpy as np

from subsymbolic import pipeline
from subsymbolic.cli import rbf as rbf_cli
from subsymbolic.config import RbfConfig
from subsymbolic.prediction.sweep import sweep_hidden_units
from subsymbolic.presets import SWEEP_SIZES


def test_one_list_of_sweep_sizes() -> None:
    assert SWEEP_SIZES == (10, 25, 50, 100, 150, 200, 250, 300)  # the paper report's Fig. 6
    assert pipeline.SWEEP_SIZES is SWEEP_SIZES
    assert rbf_cli.DEFAULT_SIZES == ",".join(map(str, SWEEP_SIZES))


def test_the_default_sweep_uses_the_list() -> None:
    rng = np.random.default_rng(0)
    b = rng.uniform(0.2, 3, (400, 3))
    a = np.arange(400) % 4
    cfg = RbfConfig(max_iterations=3, competitive_iterations=1)
    table = sweep_hidden_units(b, a, b[:, ::-1], config=cfg, random_state=0, n_jobs=1)
    assert table["n_hidden"].tolist() == list(SWEEP_SIZES) * 4
    # 90 training triples per action: the larger sizes cannot draw their centres
    assert table["skipped"].tolist() == [s > 90 for s in SWEEP_SIZES] * 4


def _triples(n: int = 480, seed: int = 0) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    rng = np.random.default_rng(seed)
    before = rng.uniform(0.2, 3.0, (n, 4))
    action = np.arange(n) % 4
    after = np.clip(before + 0.2 * (action[:, None] - 1.5) + rng.normal(0, 0.05, (n, 4)), 0, 5)
    return before, action, after


_SMALL = RbfConfig(
    hidden_forward=12,
    hidden_backward=12,
    hidden_left=8,
    hidden_right=8,
    competitive_iterations=3,
    max_iterations=60,
    stop_patience=20,
)


def test_the_configured_size_is_the_predictors_network() -> None:
    from subsymbolic.prediction import PerceptionPredictor

    b, a, p = _triples()
    table = sweep_hidden_units(b, a, p, sizes=(8, 12, 20), config=_SMALL, random_state=5)
    pp = PerceptionPredictor(_SMALL, random_state=5, n_jobs=1).fit(b, a, p)
    for act, net in enumerate(pp.networks_):
        row = int(np.flatnonzero((table["action"] == act) & (table["n_hidden"] == net.n_hidden))[0])
        best = net.best_iteration_
        assert table["val_rms"][row] == net.history_["val_rms"][best]
        assert table["train_rms"][row] == net.history_["train_rms"][best]
        assert table["iterations"][row] == net.n_iterations_
        assert table["best_iteration"][row] == best


def test_a_fitted_predictor_gives_the_same_table_without_training_its_networks() -> None:
    from subsymbolic.prediction import PerceptionPredictor

    b, a, p = _triples()
    sizes = (8, 12, 20)
    alone = sweep_hidden_units(b, a, p, sizes=sizes, config=_SMALL, random_state=5, n_jobs=2)
    pp = PerceptionPredictor(_SMALL, random_state=5, n_jobs=1).fit(b, a, p)
    labels: list[str] = []
    reused = sweep_hidden_units(
        b, a, p, sizes=sizes, config=_SMALL, random_state=5, n_jobs=2, fitted=pp,
        progress=lambda done, total, label: labels.append(label),
    )
    assert alone.keys() == reused.keys()
    for key in alone:
        np.testing.assert_array_equal(alone[key], reused[key], err_msg=key)
    assert sum("the model's network" in label for label in labels) == 4
    assert len(labels) == 12


def test_a_predictor_of_other_data_is_refused() -> None:
    import pytest

    from subsymbolic.errors import InputError
    from subsymbolic.prediction import PerceptionPredictor

    b, a, p = _triples()
    other = PerceptionPredictor(_SMALL, random_state=6, n_jobs=1).fit(b, a, p)
    with pytest.raises(InputError, match="not validated on this split"):
        sweep_hidden_units(b, a, p, sizes=(12,), config=_SMALL, random_state=5, fitted=other)
    bigger = _SMALL.model_copy(update={"hidden_forward": 20})
    with pytest.raises(InputError, match="12 units"):
        sweep_hidden_units(b, a, p, sizes=(12,), config=bigger, random_state=5, fitted=other)


def test_an_interrupted_sweep_resumed_from_its_rows_gives_the_same_table() -> None:
    from subsymbolic.prediction.sweep import TRAINED_COLUMNS

    b, a, p = _triples()
    sizes = (8, 12, 20, 500)  # 500: more units than training triples, skipped
    told: list[dict[str, object]] = []
    whole = sweep_hidden_units(
        b, a, p, sizes=sizes, config=_SMALL, random_state=5, n_jobs=2, on_row=told.append
    )
    assert len(told) == 12  # every trained cell, none of the skipped ones
    # "killed" after 5 cells: those are kept, the other 7 are trained again
    kept = {
        (int(r["action"]), int(r["n_hidden"])): {k: r[k] for k in TRAINED_COLUMNS}
        for r in told[:5]
    }
    again: list[dict[str, object]] = []
    labels: list[str] = []
    resumed = sweep_hidden_units(
        b, a, p, sizes=sizes, config=_SMALL, random_state=5, n_jobs=2, kept=kept,
        on_row=again.append, progress=lambda done, total, label: labels.append(label),
    )
    for key in whole:
        np.testing.assert_array_equal(whole[key], resumed[key], err_msg=key)
    assert len(again) == 7
    assert {(r["action"], r["n_hidden"]) for r in again}.isdisjoint(kept)
    assert sum("kept from the interrupted sweep" in label for label in labels) == 5
    assert len(labels) == 16


def test_kept_cells_that_cannot_be_are_refused() -> None:
    import pytest

    from subsymbolic.errors import InputError

    b, a, p = _triples()
    good = {"val_rms": 0.5, "train_rms": 0.4, "iterations": 10, "best_iteration": 3}
    cases = {
        (0, 99): good,  # not one of the sizes
        (7, 8): good,  # no such action
        (0, 8): {**good, "best_iteration": 11},  # best after the last epoch
        (1, 8): {"val_rms": 0.5},  # columns missing
        (2, 8): {**good, "val_rms": float("nan")},
    }
    for key, row in cases.items():
        with pytest.raises(InputError, match="kept cell"):
            sweep_hidden_units(
                b, a, p, sizes=(8,), config=_SMALL, random_state=5, kept={key: row}
            )
