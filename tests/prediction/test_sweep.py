"""Fig. 6's sizes: one list, drawn by ``reproduce`` and ``rbf sweep`` alike (issue 12)."""

from __future__ import annotations

import numpy as np

from subsymbolic import pipeline
from subsymbolic.cli import rbf as rbf_cli
from subsymbolic.config import RbfConfig
from subsymbolic.prediction.sweep import (
    DEFAULT_SWEEP_SIZES,
    QUICK_SWEEP_SIZES,
    SWEEP_SIZES,
    sweep_hidden_units,
)


def test_one_list_of_sweep_sizes() -> None:
    assert SWEEP_SIZES == (10, 25, 50, 100, 150, 200, 250, 300)  # the paper report's Fig. 6
    assert DEFAULT_SWEEP_SIZES is SWEEP_SIZES
    assert pipeline.SWEEP_SIZES is SWEEP_SIZES
    assert pipeline.QUICK_SWEEP_SIZES is QUICK_SWEEP_SIZES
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
