"""The predictors' baselines: mean, no change and kNN, in the predictor, its file and the sweep."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest
from matplotlib.figure import Figure

from subsymbolic.config import RbfConfig
from subsymbolic.errors import InputError
from subsymbolic.prediction import PerceptionPredictor
from subsymbolic.prediction.baselines import (
    KNN_CANDIDATES,
    KnnRegressor,
    baseline_rms,
    choose_k,
)
from subsymbolic.prediction.predictor import _subsets
from subsymbolic.prediction.sweep import sweep_hidden_units


def rms(a: np.ndarray, b: np.ndarray) -> float:
    return float(np.sqrt(np.mean((a - b) ** 2)))


def brute_knn(X: np.ndarray, Y: np.ndarray, Q: np.ndarray, k: int, skip_self: bool) -> np.ndarray:
    d = np.linalg.norm(Q[:, None, :] - X[None], axis=2)
    if skip_self:
        np.fill_diagonal(d, np.inf)
    idx = np.argsort(d, axis=1, kind="stable")[:, :k]
    return Y[idx].mean(axis=1)


def data(n: int = 240, seed: int = 0) -> tuple[np.ndarray, np.ndarray]:
    rng = np.random.default_rng(seed)
    X = rng.uniform(0.2, 3.0, (n, 5))
    Y = np.roll(X, 1, axis=1) + rng.normal(0, 0.05, X.shape)
    return X, Y


def test_knn_predicts_the_mean_of_the_k_nearest_targets() -> None:
    X, Y = data()
    Q = np.random.default_rng(1).uniform(0.2, 3.0, (30, 5))
    for k in (1, 4, 9):
        got = KnnRegressor(k).fit(X, Y).predict(Q)
        assert np.allclose(got, brute_knn(X, Y, Q, k, skip_self=False))


def test_k_is_chosen_by_leave_one_out_on_the_training_split() -> None:
    X, Y = data(120)
    k, scores = choose_k(X, Y)
    assert set(scores) == {c for c in KNN_CANDIDATES if c < 120}
    for c, score in scores.items():
        assert score == pytest.approx(rms(brute_knn(X, Y, X, c, skip_self=True), Y))
    assert scores[k] == min(scores.values())


def test_baselines_on_a_split() -> None:
    X, Y = data()
    b = baseline_rms(X[:200], Y[:200], X[200:], Y[200:])
    assert b.mean == pytest.approx(rms(np.broadcast_to(Y[:200].mean(0), Y[200:].shape), Y[200:]))
    assert b.no_change == pytest.approx(rms(X[200:], Y[200:]))
    assert b.knn == pytest.approx(rms(brute_knn(X[:200], Y[:200], X[200:], b.knn_k, False),
                                      Y[200:]))
    assert b.knn < b.no_change and b.knn < b.mean  # the relation is learnable here


def test_bad_inputs_are_refused() -> None:
    with pytest.raises(InputError):
        KnnRegressor(0)
    with pytest.raises(InputError):
        KnnRegressor(5).fit(np.zeros((3, 2)), np.zeros((3, 2)))
    with pytest.raises(InputError):
        choose_k(np.zeros((1, 2)), np.zeros((1, 2)))
    with pytest.raises(InputError):
        baseline_rms(np.zeros((5, 2)), np.zeros((5, 2)), np.zeros((2, 2)), np.zeros((2, 3)))


def triples(seed: int = 0) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    rng = np.random.default_rng(seed)
    before = rng.uniform(0.2, 3.0, (400, 16))
    action = np.arange(400) % 4
    after = np.clip(before + 0.1 * (action[:, None] - 1.5), 0.15, 5.0)
    return before, action, after


CFG = RbfConfig(hidden_forward=10, hidden_backward=12, hidden_left=8, hidden_right=8)


def test_predictor_reports_and_saves_its_baselines() -> None:
    before, action, after = triples()
    pp = PerceptionPredictor(CFG, random_state=3).fit(before, action, after)
    rows = pp.report()
    subsets, _, _ = _subsets(before, action, after, CFG, 3)
    for row, sub in zip(rows, subsets, strict=True):
        assert row["no_change_val_rms"] == pytest.approx(rms(sub.X_val, sub.Y_val))
        assert row["knn_val_rms"] > 0 and row["knn_k"] in KNN_CANDIDATES
        assert row["beats_mean"] == (row["val_rms"] < row["mean_val_rms"])
    back = PerceptionPredictor.from_arrays(pp.to_arrays(), n_features=16)
    assert back.report() == rows
    assert [h["mean_val_rms"] for h in pp.histories()] == [r["mean_val_rms"] for r in rows]


def test_a_file_without_baselines_loads_and_a_partial_one_is_refused() -> None:
    before, action, after = triples()
    arrays = PerceptionPredictor(CFG, random_state=3).fit(before, action, after).to_arrays()
    old = {k: v for k, v in arrays.items() if k not in ("no_change_val_rms", "knn_val_rms",
                                                        "knn_k")}
    rows = PerceptionPredictor.from_arrays(old).report()
    assert all(np.isnan(r["knn_val_rms"]) and r["knn_k"] == -1 for r in rows)
    partial = {k: v for k, v in arrays.items() if k != "knn_k"}
    with pytest.raises(InputError, match="knn_k"):
        PerceptionPredictor.from_arrays(partial)


def test_sweep_rows_carry_the_baselines_and_mark_the_configured_sizes() -> None:
    before, action, after = triples()
    pp = PerceptionPredictor(CFG, random_state=3).fit(before, action, after)
    table = sweep_hidden_units(before, action, after, sizes=(5, 10, 12), config=CFG,
                               random_state=3, n_jobs=1)
    hidden = CFG.hidden_units()
    for i, a in enumerate(table["action"].tolist()):
        assert table["no_change_val_rms"][i] == pp.no_change_val_rms_[a]
        assert table["knn_val_rms"][i] == pp.knn_val_rms_[a]
        assert table["knn_k"][i] == pp.knn_k_[a]
        assert bool(table["configured"][i]) == (table["n_hidden"][i] == hidden[a])
    assert int(table["configured"].sum()) == 2  # forward 10 and backward 12 are swept


def test_fig6_draws_the_baselines_and_marks_the_sizes_used(
    tmp_path: Path, monkeypatch: pytest.MonkeyPatch
) -> None:
    from subsymbolic.report import rbf_figures

    drawn: list[Figure] = []
    monkeypatch.setattr(rbf_figures, "save_figure", lambda fig, out: drawn.append(fig) or [])
    before, action, after = triples()
    table = sweep_hidden_units(before, action, after, sizes=(5, 10), config=CFG,
                               random_state=3, n_jobs=1)
    rbf_figures.plot_sweep(table, tmp_path / "fig6")
    forward = drawn[0].axes[0]
    labels = {str(line.get_label()) for line in forward.lines}
    assert {"mean predictor (validation)", "no change: after = before (validation)",
            "k-nearest neighbours (validation)", "size used (configuration)"} <= labels
    star = next(x for x in forward.lines if x.get_label() == "size used (configuration)")
    assert star.get_xdata().tolist() == [10]
    header = (tmp_path / "fig6.csv").read_text().splitlines()[0]
    assert header.endswith("mean_val_rms,no_change_val_rms,knn_val_rms,knn_k,configured")

    pp = PerceptionPredictor(CFG, random_state=3).fit(before, action, after)
    rbf_figures.plot_curves(pp, tmp_path / "fig7")
    mean_lines = [x for x in drawn[1].axes[0].lines
                  if str(x.get_label()).startswith("mean predictor")]
    assert len(mean_lines) == 1
    assert mean_lines[0].get_ydata()[0] == pytest.approx(pp.mean_val_rms_[0])
