"""PerceptionPredictor (one RBF network per action) and the hidden-unit sweep."""

from __future__ import annotations

import json
from collections.abc import Callable
from pathlib import Path

import numpy as np
import pytest

from subsymbolic.actions import ACTION_NAMES
from subsymbolic.config import RbfConfig
from subsymbolic.errors import InputError
from subsymbolic.estimator import NotFittedError
from subsymbolic.io import atomic_save_npz
from subsymbolic.prediction import PerceptionPredictor, sweep_hidden_units

Triples = tuple[np.ndarray, np.ndarray, np.ndarray]


def small_config(**kw: object) -> RbfConfig:
    base: dict[str, object] = {
        "hidden_forward": 12,
        "hidden_backward": 12,
        "hidden_left": 10,
        "hidden_right": 10,
        "max_iterations": 300,
    }
    base.update(kw)
    return RbfConfig.model_validate(base)


def ring(t: np.ndarray) -> np.ndarray:
    """Sonar-like perceptions on a 1-D manifold: 16 ranges (m) that rotate with ``t``."""
    s = 2 * np.pi * np.arange(16) / 16
    return 1.5 + 0.6 * np.sin(t[:, None] + s) + 0.2 * np.cos(2 * t[:, None] - s)


def ring_triples(n: int, seed: int) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Forward brings walls nearer, backward farther, left/right rotate the ring by one sonar."""
    rng = np.random.default_rng(seed)
    before = ring(rng.uniform(0, 2 * np.pi, n))
    action = rng.permutation(np.arange(n) % 4)
    after = np.empty_like(before)
    after[action == 0] = 0.8 * before[action == 0]
    after[action == 1] = 1.2 * before[action == 1]
    after[action == 2] = np.roll(before[action == 2], 1, axis=1)
    after[action == 3] = np.roll(before[action == 3], -1, axis=1)
    return before, action, after


@pytest.fixture(scope="module")
def triples() -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    return ring_triples(480, 0)


@pytest.fixture(scope="module")
def fitted(triples: Triples) -> PerceptionPredictor:
    """With a bias unit: the paper's bias-free network sags towards 0 m between its narrow units."""
    return PerceptionPredictor(small_config(bias=True, max_iterations=3000), random_state=1).fit(
        *triples
    )


def test_backward_predictors_recover_the_previous_perception(
    fitted: PerceptionPredictor, triples: Triples
) -> None:
    before, action, _ = triples
    test_b, test_a, test_p = ring_triples(200, 99)
    for a, row in enumerate(fitted.report()):
        mask = test_a == a
        pred = fitted.predict(a, test_p[mask])  # perception at t -> perception at t-1
        rms = float(np.sqrt(np.mean((pred - test_b[mask]) ** 2)))
        mean_rms = float(np.sqrt(np.mean((test_b[mask] - before[action == a].mean(0)) ** 2)))
        assert rms < 0.4 * mean_rms, (ACTION_NAMES[a], rms, mean_rms)
        assert row["val_rms"] < row["mean_val_rms"]


@pytest.mark.parametrize("direction", ["backward", "forward"])
def test_direction_decides_inputs_and_targets(direction: str) -> None:
    rng = np.random.default_rng(2)
    before = rng.uniform(1.0, 2.0, (200, 16))
    after = before + 2.0  # disjoint ranges: [1, 2] before, [3, 4] after
    action = np.arange(200) % 4
    cfg = small_config(
        direction=direction,
        hidden_forward=8,
        hidden_backward=8,
        hidden_left=8,
        hidden_right=8,
        max_iterations=20,
    )
    pp = PerceptionPredictor(cfg, random_state=0).fit(before, action, after)
    lo, hi = (3.0, 4.0) if direction == "backward" else (1.0, 2.0)
    for net in pp.networks_:
        assert np.all((net.centres_ >= lo) & (net.centres_ <= hi))  # centres come from inputs


def test_predict_accepts_names_and_single_perceptions(
    fitted: PerceptionPredictor, triples: Triples
) -> None:
    _, _, after = triples
    np.testing.assert_array_equal(fitted.predict("left", after[:5]), fitted.predict(2, after[:5]))
    assert fitted.predict(0, after[0]).shape == (16,)
    everything = fitted.predict_all(after[0])
    assert everything.shape == (4, 16)
    for a in range(4):
        np.testing.assert_array_equal(everything[a], fitted.predict(a, after[0]))
    with pytest.raises(InputError, match="action"):
        fitted.predict(4, after[:2])
    with pytest.raises(InputError, match="unknown action"):
        fitted.predict("jump", after[:2])
    with pytest.raises(InputError, match="features"):
        fitted.predict(0, after[:2, :8])
    with pytest.raises(NotFittedError, match="not fitted"):
        PerceptionPredictor().predict(0, after[:2])


def test_report_rows(fitted: PerceptionPredictor) -> None:
    rows = fitted.report()
    assert [r["action"] for r in rows] == list(ACTION_NAMES)
    assert [r["hidden_units"] for r in rows] == [12, 12, 10, 10]
    for r, net in zip(rows, fitted.networks_, strict=True):
        assert r["n_train"] + r["n_val"] == 120 and r["n_val"] == 12  # 90 % / 10 %
        assert r["stop_iteration"] == net.n_iterations_
        assert r["val_rms"] == net.history_["val_rms"][net.best_iteration_]
        assert r["train_rms"] == net.history_["train_rms"][net.best_iteration_]
        assert r["stop_reason"] in ("rising", "patience", "max_iterations")


def test_mean_predictor_rms_is_zero_for_constant_targets() -> None:
    rng = np.random.default_rng(3)
    action = np.arange(160) % 4
    before = np.repeat(np.arange(4.0)[action][:, None], 16, axis=1)  # constant per action
    after = rng.uniform(0.2, 3.0, (160, 16))
    cfg = small_config(
        hidden_forward=5, hidden_backward=5, hidden_left=5, hidden_right=5, max_iterations=5
    )
    pp = PerceptionPredictor(cfg, random_state=0).fit(before, action, after)
    assert [r["mean_val_rms"] for r in pp.report()] == [0.0] * 4


def test_same_seed_gives_the_same_predictor(triples: Triples) -> None:
    cfg = small_config(max_iterations=30)
    a = PerceptionPredictor(cfg, random_state=5).fit(*triples)
    b = PerceptionPredictor(cfg, random_state=5).fit(*triples)
    for na, nb in zip(a.networks_, b.networks_, strict=True):
        np.testing.assert_array_equal(na.weights_, nb.weights_)


# ----------------------------------------------------------------------------------------------
# Too few triples and bad datasets
# ----------------------------------------------------------------------------------------------


def uneven_triples(counts: tuple[int, int, int, int]) -> Triples:
    rng = np.random.default_rng(4)
    action = np.repeat(np.arange(4), counts)
    before = rng.uniform(0.2, 3.0, (len(action), 16))
    return before, action, before[:, ::-1].copy()


def test_too_few_training_triples_names_the_action_and_count() -> None:
    data = uneven_triples((100, 100, 15, 100))  # left: 15 -> 2 validation, 13 training
    with pytest.raises(InputError, match=r"action 'left' has 15 triples.*13 training.*20 hidden"):
        PerceptionPredictor(small_config(hidden_left=20)).fit(*data)


def test_too_few_validation_triples_names_the_action_and_count() -> None:
    data = uneven_triples((100, 100, 100, 8))  # right: 8 -> 1 validation triple
    with pytest.raises(InputError, match=r"action 'right' has 8 triples.*1 validation"):
        PerceptionPredictor(small_config(hidden_right=5)).fit(*data)


def test_an_action_without_triples_is_reported() -> None:
    data = uneven_triples((100, 0, 100, 100))
    with pytest.raises(InputError, match=r"action 'backward' has 0 triples"):
        PerceptionPredictor(small_config()).fit(*data)


@pytest.mark.parametrize(
    ("mutate", "match"),
    [
        (lambda b, a, p: (b, a[:-1], p), "same length"),
        (lambda b, a, p: (b, a, p[:, :8]), "sensors"),
        (lambda b, a, p: (b, np.where(a == 3, 7, a), p), "0..3"),
        (lambda b, a, p: (b, a + 0.5, p), "integer"),
        (lambda b, a, p: (np.where(b > 2.0, np.nan, b), a, p), "non-finite"),
        (lambda b, a, p: (b[:, :, None], a, p), "2-D"),
    ],
)
def test_bad_datasets_raise_input_error(
    triples: Triples, mutate: Callable[..., Triples], match: str
) -> None:
    with pytest.raises(InputError, match=match):
        PerceptionPredictor(small_config()).fit(*mutate(*triples))


# ----------------------------------------------------------------------------------------------
# Persistence
# ----------------------------------------------------------------------------------------------


def test_arrays_round_trip(fitted: PerceptionPredictor, triples: Triples, tmp_path: Path) -> None:
    _, _, after = triples
    path = tmp_path / "rbf.npz"
    fitted.save(path)
    back = PerceptionPredictor.load(path, n_features=16)
    np.testing.assert_array_equal(back.predict_all(after[7]), fitted.predict_all(after[7]))
    assert back.report() == fitted.report()
    assert back.config == fitted.config
    for a, b in zip(back.histories(), fitted.histories(), strict=True):
        np.testing.assert_array_equal(a["val_rms"], b["val_rms"])
    again = PerceptionPredictor.from_arrays(back.to_arrays())
    np.testing.assert_array_equal(again.predict(1, after[:3]), fitted.predict(1, after[:3]))
    plain = PerceptionPredictor(small_config(max_iterations=20), random_state=0).fit(*triples)
    plain_back = PerceptionPredictor.from_arrays(plain.to_arrays())
    assert not plain_back.networks_[0].bias and fitted.networks_[0].bias
    np.testing.assert_array_equal(plain_back.predict_all(after[1]), plain.predict_all(after[1]))


def _corrupt(
    arrays: dict[str, np.ndarray], key: str, value: object | None
) -> dict[str, np.ndarray]:
    out = dict(arrays)
    if value is None:
        del out[key]
    else:
        out[key] = np.asarray(value)
    return out


@pytest.mark.parametrize(
    ("key", "value", "match"),
    [
        ("net2_weights", None, "missing array 'net2_weights'"),
        ("rbf_format_version", None, "not an RBF predictor file"),
        ("rbf_format_version", 99, "unsupported"),
        ("net0_weights", np.zeros((3, 16)), "weights must be"),
        ("net1_sigmas", -np.ones(12), "positive"),
        ("net3_centres", np.full((10, 16), np.nan), "non-finite"),
        ("net0_centres", np.array(["a", "b"]), "numeric"),
        ("net0_best_iteration", 10**6, "outside"),
        ("net0_stop_code", 42, "stop_code"),
        ("net0_train_rms", np.zeros(2), "entries"),
        ("n_features", 8, "maps 16 to 16 sensors but the file declares 8"),
        ("rbf_config_json", np.frombuffer(b"{not json", dtype=np.uint8), "not valid JSON"),
        (
            "rbf_config_json",
            np.frombuffer(json.dumps({"eta_o": -1}).encode(), dtype=np.uint8),
            "invalid RBF configuration",
        ),
        (
            "rbf_config_json",
            np.frombuffer(
                json.dumps(
                    small_config(bias=True, max_iterations=3000, hidden_left=11).model_dump()
                ).encode(),
                dtype=np.uint8,
            ),
            "network 2 .left. has 10 hidden units and bias=True, but its configuration says 11",
        ),
        ("split_sizes", np.zeros((4, 2), dtype=np.int64), "split_sizes"),
        ("mean_val_rms", np.zeros(3), "mean_val_rms"),
    ],
)
def test_corrupt_arrays_raise_input_error_naming_the_file(
    fitted: PerceptionPredictor, key: str, value: object, match: str
) -> None:
    arrays = _corrupt(fitted.to_arrays(), key, value)
    with pytest.raises(InputError, match=match) as info:
        PerceptionPredictor.from_arrays(arrays, path="models/rbf.npz")
    assert "models/rbf.npz" in str(info.value)


def test_wrong_sensor_count_is_refused(fitted: PerceptionPredictor, tmp_path: Path) -> None:
    path = tmp_path / "rbf.npz"
    atomic_save_npz(path, fitted.to_arrays())
    with pytest.raises(InputError, match="16 sensors but 24 are expected") as info:
        PerceptionPredictor.load(path, n_features=24)
    assert str(path) in str(info.value)


def test_truncated_file_is_refused(fitted: PerceptionPredictor, tmp_path: Path) -> None:
    path = tmp_path / "rbf.npz"
    fitted.save(path)
    path.write_bytes(path.read_bytes()[:200])
    with pytest.raises(InputError) as info:
        PerceptionPredictor.load(path)
    assert str(path) in str(info.value)


def test_pickled_arrays_are_refused(fitted: PerceptionPredictor, tmp_path: Path) -> None:
    path = tmp_path / "rbf.npz"
    arrays = fitted.to_arrays()
    arrays["net0_centres"] = np.array([object()], dtype=object)
    np.savez(path, **arrays, allow_pickle=True)
    with pytest.raises(InputError, match="pickle"):
        PerceptionPredictor.load(path)


# ----------------------------------------------------------------------------------------------
# Sweep (Fig. 6)
# ----------------------------------------------------------------------------------------------


def test_sweep_table_skips_sizes_larger_than_the_training_subset(triples: Triples) -> None:
    calls: list[tuple[int, int, str]] = []
    cfg = small_config(max_iterations=40)
    b, a, p = triples
    table = sweep_hidden_units(
        b,
        a,
        p,
        sizes=(4, 9, 500),
        config=cfg,
        random_state=1,
        progress=lambda d, t, s: calls.append((d, t, s)),
        n_jobs=1,
    )
    assert len({len(v) for v in table.values()}) == 1 and len(table["action"]) == 12
    assert table["action"].tolist() == [0, 0, 0, 1, 1, 1, 2, 2, 2, 3, 3, 3]
    assert table["n_hidden"].tolist() == [4, 9, 500] * 4
    assert table["skipped"].tolist() == [False, False, True] * 4
    assert np.all(np.isnan(table["val_rms"][table["skipped"]]))
    assert np.all(np.isfinite(table["val_rms"][~table["skipped"]]))
    assert np.all(table["iterations"][~table["skipped"]] >= 1)
    assert [c[0] for c in calls] == list(range(1, 13)) and {c[1] for c in calls} == {12}
    assert "skipped" in calls[2][2]
    # the sweep splits each action the way the predictor does for the same seed
    pp = PerceptionPredictor(small_config(max_iterations=2), random_state=1).fit(*triples)
    sizes = np.c_[table["n_train"], table["n_val"]][::3]
    np.testing.assert_array_equal(sizes, pp.split_sizes_)


def test_sweep_rejects_bad_sizes(triples: Triples) -> None:
    b, a, p = triples
    with pytest.raises(InputError, match="sizes"):
        sweep_hidden_units(b, a, p, sizes=(0, 5))
    with pytest.raises(InputError, match="sizes"):
        sweep_hidden_units(b, a, p, sizes=())


def test_parallel_training_gives_the_sequential_results(triples: Triples) -> None:
    cfg = small_config(max_iterations=40)
    b, a, p = triples
    one = PerceptionPredictor(cfg, random_state=5, n_jobs=1).fit(b, a, p)
    two = PerceptionPredictor(cfg, random_state=5, n_jobs=2).fit(b, a, p)
    for n1, n2 in zip(one.networks_, two.networks_, strict=True):
        np.testing.assert_array_equal(n1.weights_, n2.weights_)
        np.testing.assert_array_equal(n1.history_["val_rms"], n2.history_["val_rms"])
    s1 = sweep_hidden_units(b, a, p, sizes=(3, 6), config=cfg, random_state=2, n_jobs=1)
    s2 = sweep_hidden_units(b, a, p, sizes=(3, 6), config=cfg, random_state=2, n_jobs=3)
    for key in s1:
        np.testing.assert_array_equal(s1[key], s2[key])


def test_without_training_curve_the_weights_and_stopping_are_the_same(triples: Triples) -> None:
    from subsymbolic.prediction import RBFNetwork

    b, a, p = triples
    X, Y = p[a == 0], b[a == 0]
    n_val = max(2, len(X) // 10)
    args = (X[n_val:], Y[n_val:], X[:n_val], Y[:n_val])
    full = RBFNetwork(6, max_iterations=60, random_state=3).fit(*args)
    lean = RBFNetwork(6, max_iterations=60, training_curve=False, random_state=3).fit(*args)
    np.testing.assert_array_equal(full.weights_, lean.weights_)
    np.testing.assert_array_equal(full.history_["val_rms"], lean.history_["val_rms"])
    assert full.best_iteration_ == lean.best_iteration_
    best = lean.best_iteration_
    assert lean.history_["train_rms"][best] == pytest.approx(full.history_["train_rms"][best])
    assert np.isnan(lean.history_["train_rms"][1:]).sum() >= len(lean.history_["train_rms"]) - 2


def test_a_failed_fit_cancels_the_networks_not_started() -> None:
    import threading

    import pytest

    from subsymbolic.prediction.predictor import _fit_all

    started: list[int] = []
    lock = threading.Lock()
    release = threading.Event()  # the fits in flight wait for it: no timing involved

    class Net:
        def __init__(self, i: int) -> None:
            self.i = i
            self.n_hidden = 100 - i  # submitted in this order (largest first)

        def fit(self, *args: object) -> None:
            with lock:
                started.append(self.i)
            if self.i == 0:
                raise KeyboardInterrupt
            release.wait(30)

    class Sub:
        X_train = Y_train = X_val = Y_val = None

    jobs = [(Net(i), Sub()) for i in range(40)]
    with pytest.raises(KeyboardInterrupt):
        list(_fit_all(jobs, 2, done=lambda i: None))  # type: ignore[arg-type]
    # Two threads: job 0 failed, so at most one job was in flight beside it and the freed thread
    # took at most one more before the queue was cancelled; both wait on ``release``.
    release.set()
    assert set(started) <= {0, 1, 2} and 0 in started  # the queued networks were cancelled


def test_a_predictor_without_training_curves_is_the_same_model_and_says_so(
    triples: Triples,
) -> None:
    b, a, p = triples
    cfg = small_config(max_iterations=80)
    full = PerceptionPredictor(cfg, random_state=5).fit(b, a, p)
    lean = PerceptionPredictor(cfg, random_state=5, training_curve=False).fit(b, a, p)
    assert lean.get_params()["training_curve"] is False
    for nf, nl in zip(full.networks_, lean.networks_, strict=True):
        np.testing.assert_array_equal(nf.weights_, nl.weights_)
        np.testing.assert_array_equal(nf.history_["val_rms"], nl.history_["val_rms"])
        best = nl.best_iteration_
        assert nl.history_["train_rms"][best] == nf.history_["train_rms"][best]
        assert np.isnan(nl.history_["train_rms"]).any()
        assert not np.isnan(nf.history_["train_rms"]).any()
    np.testing.assert_array_equal(full.predict_all(p[0]), lean.predict_all(p[0]))
    assert full.report() == lean.report()
    # a file of it reads back as what it is: NaN where an epoch's training RMS was not computed
    back = PerceptionPredictor.from_arrays(lean.to_arrays())
    assert back.training_curve is False
    assert PerceptionPredictor.from_arrays(full.to_arrays()).training_curve is True
    for nl, nb in zip(lean.networks_, back.networks_, strict=True):
        np.testing.assert_array_equal(nl.history_["train_rms"], nb.history_["train_rms"])


@pytest.mark.parametrize(
    ("value", "match"),
    [(np.inf, "non-finite"), (np.nan, "no value for the kept iteration")],
)
def test_an_unrecorded_training_rms_is_accepted_but_not_at_the_kept_epoch_nor_infinite(
    fitted: PerceptionPredictor, value: float, match: str
) -> None:
    arrays = fitted.to_arrays()
    train = arrays["net0_train_rms"].copy()
    best = int(arrays["net0_best_iteration"])
    train[best] = value
    with pytest.raises(InputError, match=match):
        PerceptionPredictor.from_arrays(_corrupt(arrays, "net0_train_rms", train), "rbf.npz")
    other = 0 if best != 0 else 1
    train = arrays["net0_train_rms"].copy()
    train[other] = np.nan
    read = PerceptionPredictor.from_arrays(_corrupt(arrays, "net0_train_rms", train))
    assert read.networks_[0].training_curve is False and read.training_curve is False
