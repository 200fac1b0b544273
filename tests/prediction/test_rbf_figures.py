"""Fig. 6 and Fig. 7 of the RBF predictors: PNG + PDF + CSV, written atomically."""

from __future__ import annotations

import csv
from collections.abc import Callable, Sequence
from pathlib import Path

import numpy as np
import pytest

from subsymbolic.config import RbfConfig
from subsymbolic.errors import InputError
from subsymbolic.prediction import PerceptionPredictor, sweep_hidden_units
from subsymbolic.report.rbf_figures import plot_curves, plot_sweep

Triples = tuple[np.ndarray, np.ndarray, np.ndarray]


@pytest.fixture(scope="module")
def data() -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    rng = np.random.default_rng(0)
    before = rng.uniform(0.2, 3.0, (200, 16))
    action = np.arange(200) % 4
    after = np.clip(before + 0.2 * (action[:, None] - 1.5), 0.15, 5.0)
    return before, action, after


CFG = RbfConfig.model_validate(
    {
        "hidden_forward": 6,
        "hidden_backward": 6,
        "hidden_left": 5,
        "hidden_right": 5,
        "max_iterations": 40,
    }
)


def read_csv(path: Path) -> list[dict[str, str]]:
    with open(path, newline="") as fh:
        return list(csv.DictReader(fh))


def assert_figure_files(paths: Sequence[Path], stem: str) -> None:
    assert [p.name for p in paths] == [f"{stem}.png", f"{stem}.pdf", f"{stem}.csv"]
    png, pdf, _ = paths
    assert png.read_bytes()[:8] == b"\x89PNG\r\n\x1a\n" and png.stat().st_size > 10_000
    assert pdf.read_bytes()[:5] == b"%PDF-"
    assert not list(png.parent.glob("*.tmp"))  # atomic writes leave no temporaries


def test_plot_sweep_writes_png_pdf_and_csv(data: Triples, tmp_path: Path) -> None:
    b, a, p = data
    table = sweep_hidden_units(b, a, p, sizes=(3, 8, 100), config=CFG, random_state=0)
    paths = plot_sweep(table, tmp_path / "fig6.png")  # the suffix given is replaced
    assert_figure_files(paths, "fig6")
    rows = read_csv(paths[2])
    assert len(rows) == len(table["action"]) == 12
    assert list(rows[0]) == list(table)
    assert [r["skipped"] for r in rows] == ["False", "False", "True"] * 4
    assert rows[2]["val_rms"] == ""  # skipped: no error
    assert float(rows[0]["val_rms"]) == pytest.approx(table["val_rms"][0], rel=1e-12)


def test_plot_curves_marks_the_kept_iteration(data: Triples, tmp_path: Path) -> None:
    pp = PerceptionPredictor(CFG, random_state=0).fit(*data)
    paths = plot_curves(pp, tmp_path / "out" / "fig7")
    assert_figure_files(paths, "fig7")
    rows = read_csv(paths[2])
    hist = pp.histories()
    assert len(rows) == sum(len(h["val_rms"]) for h in hist)
    for h in hist:
        mine = [r for r in rows if r["action"] == h["action"]]
        kept = [int(r["iteration"]) for r in mine if r["kept"] == "1"]
        assert kept == [h["best_iteration"]]
        np.testing.assert_allclose([float(r["val_rms"]) for r in mine], h["val_rms"], rtol=1e-12)


def test_plot_curves_of_networks_trained_without_the_curve_draws_what_was_computed(
    data: Triples, tmp_path: Path
) -> None:
    pp = PerceptionPredictor(CFG, random_state=0, training_curve=False).fit(*data)
    rows = read_csv(plot_curves(pp, tmp_path / "fig7")[2])
    for h in pp.histories():
        mine = [r for r in rows if r["action"] == h["action"]]
        recorded = [int(r["iteration"]) for r in mine if r["train_rms"] != ""]
        assert recorded == sorted({0, h["best_iteration"]})  # the rest: empty, not invented
        assert all(r["val_rms"] != "" for r in mine)


def test_plot_curves_accepts_plain_histories(tmp_path: Path) -> None:
    hist = [{"train_rms": [1.0, 0.5, 0.4, 0.35], "val_rms": [1.0, 0.6, 0.55, 0.7]}]
    paths = plot_curves(hist, tmp_path / "one")
    rows = read_csv(paths[2])
    assert [r["kept"] for r in rows] == ["0", "0", "1", "0"]  # default: lowest validation RMS


@pytest.mark.parametrize(
    ("call", "match"),
    [
        (lambda p: plot_sweep({"action": [0], "n_hidden": [5]}, p), "val_rms"),
        (
            lambda p: plot_sweep({"action": [0, 1], "n_hidden": [5], "val_rms": [1, 2]}, p),
            "n_hidden",
        ),
        (lambda p: plot_sweep({"action": [9], "n_hidden": [5], "val_rms": [1.0]}, p), "action"),
        (lambda p: plot_curves([], p), "1..4"),
        (lambda p: plot_curves([{"train_rms": [1.0]}], p), "val_rms"),
        (lambda p: plot_curves([{"train_rms": [1.0], "val_rms": [1.0, 2.0]}], p), "equal length"),
        (
            lambda p: plot_curves([{"train_rms": [1.0], "val_rms": [1.0], "best_iteration": 3}], p),
            "best_iteration",
        ),
    ],
)
def test_bad_tables_raise_input_error(
    call: Callable[[Path], object], match: str, tmp_path: Path
) -> None:
    with pytest.raises(InputError, match=match):
        call(tmp_path / "bad")
    assert not list(tmp_path.iterdir())  # nothing written
