"""``subsymbolic reproduce`` over several explorations: killed with SIGKILL, started again.

The root seed's run directory and the other explorations (a study under ``explorations/``) are
made by one command; a SIGKILL while an exploration beyond the root's commits its runs must lose
nothing that was committed and repeat nothing: started again, the command makes only the runs
still missing, and every store ends equal to that of a reproduction never interrupted.
"""

from __future__ import annotations

import json
import signal
import subprocess
import sys
import time
from pathlib import Path
from typing import Any

import numpy as np
import pytest

from store_helpers import kill_after_runs
from subsymbolic.config import load_config
from subsymbolic.experiment.store import ResultsStore
from tiny_setup import TINY_OVERRIDES

SEEDS = 3
OVERRIDES = [*TINY_OVERRIDES, "experiment.runs=6"]  # 2 tasks x 6 runs x 3 planners: 36 a seed


def _argv(out: Path) -> list[str]:
    args = [sys.executable, "-m", "subsymbolic", "reproduce", "--out", str(out),
            "--seeds", str(SEEDS), "--no-sweep", "--executor", "serial"]
    for item in OVERRIDES:
        args += ["--set", item]
    return args


def _stores(run: Path) -> dict[str, Path]:
    """Every results store of a reproduction: the root's, then one per other exploration."""
    out = {"root": run / "results.sqlite"}
    for store in sorted((run / "explorations" / "cells").glob("*/*/results.sqlite")):
        out[store.parent.name] = store
    return out


def _runs(store: Path) -> list[dict[str, Any]]:
    """The stored runs without their wall-clock times (and commit times)."""
    with ResultsStore.open_readonly(store) as s:
        rows = s.results()
    return [{k: v for k, v in r.items() if k != "wall_s"} for r in rows]


def _count(store: Path) -> int:
    if not store.exists():
        return 0
    with ResultsStore.open_readonly(store) as s:
        return s.count()


def test_the_other_explorations_train_without_training_curves_and_make_the_same_runs(
    tmp_path: Path,
) -> None:
    """Only the root's report draws Fig. 7, so only the root's networks record every epoch's
    training RMS; an exploration's model is otherwise the one a plain run of its seed trains,
    and its runs are the same."""
    from subsymbolic.experiment.executors import Execution
    from subsymbolic.model import Model
    from subsymbolic.pipeline import RunDirectory
    from subsymbolic.studies.reproduction import Reproduction

    config = load_config(overrides=TINY_OVERRIDES)
    r = Reproduction(tmp_path / "run", config, explorations=2)
    r.run(sweep_sizes=None, report=False, execution=Execution("serial"))
    (cell,) = sorted((tmp_path / "run" / "explorations" / "cells").glob("*/*/"))
    root_model = Model.load(tmp_path / "run" / "model")
    cell_model = Model.load(cell / "model")
    assert root_model.predictor is not None and cell_model.predictor is not None
    assert root_model.predictor.training_curve and not cell_model.predictor.training_curve
    plain = RunDirectory(tmp_path / "plain", RunDirectory(cell).config)
    plain.reproduce(sweep_sizes=None, report=False, execution=Execution("serial"))
    plain_model = Model.load(tmp_path / "plain" / "model")
    assert plain_model.predictor is not None and plain_model.predictor.training_curve
    for mine, theirs in zip(cell_model.predictor.networks_, plain_model.predictor.networks_,
                            strict=True):
        np.testing.assert_array_equal(mine.weights_, theirs.weights_)
        np.testing.assert_array_equal(mine.history_["val_rms"], theirs.history_["val_rms"])

    def runs(store: Path) -> list[dict[str, Any]]:  # the model's hash names its files' bytes
        return [{k: v for k, v in row.items() if k != "model_hash"} for row in _runs(store)]

    assert runs(cell / "results.sqlite") == runs(tmp_path / "plain" / "results.sqlite")


@pytest.mark.slow
def test_reproduce_killed_in_an_exploration_resumes_losing_and_repeating_nothing(
    tmp_path: Path,
) -> None:
    per_seed = load_config(overrides=OVERRIDES).experiment
    total = per_seed.tasks * per_seed.runs * len(per_seed.planners)
    reference = tmp_path / "reference"
    done = subprocess.run(_argv(reference), capture_output=True, timeout=600)
    assert done.returncode == 0, done.stderr.decode()
    expected = {name: _runs(store) for name, store in _stores(reference).items()}
    assert len(expected) == SEEDS and all(len(r) == total for r in expected.values())

    target = tmp_path / "killed"
    child = subprocess.Popen(_argv(target), stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL)
    # serial: the root's runs first, then the explorations one after another; kill while the
    # first exploration beyond the root's commits its runs
    cells_dir = target / "explorations" / "cells"
    deadline = time.monotonic() + 300  # a guard against hanging, not a timing assertion
    while not list(cells_dir.glob("*/*/results.sqlite")) and child.poll() is None:
        assert time.monotonic() < deadline, "no exploration beyond the root's began its runs"
        time.sleep(0.002)
    store = next(iter(cells_dir.glob("*/*/results.sqlite")))
    first = store.parent.name
    kill_after_runs(child, store, runs=3)
    assert child.returncode == -signal.SIGKILL, "the reproduction ended before it was killed"
    before = {name: _count(s) for name, s in _stores(target).items()}
    assert before["root"] == total, before
    assert 0 < before[first] < total, f"not killed midway through an exploration: {before}"
    assert not (target / "report.md").exists()

    again = subprocess.run(_argv(target), capture_output=True, timeout=600)
    assert again.returncode == 0, again.stderr.decode()
    got = {name: _runs(s) for name, s in _stores(target).items()}
    assert got == expected  # nothing lost, nothing repeated, the same runs as uninterrupted
    cells = json.loads((target / "explorations" / "study.json").read_text())["cells"]
    made = {key.rsplit("/", 1)[1]: status["made"] for key, status in cells.items()}
    # the killed exploration made only what it lacked, and the ones not begun made everything
    assert made[first] == total - before[first], made
    assert all(made[n] == total for n in made if n != first), made
    report = (target / "report.md").read_text()
    assert f"rests on {SEEDS} explorations" in report
    reference_report = (reference / "report.md").read_text()
    assert _claim_lines(report) == _claim_lines(reference_report)


def _claim_lines(report: str) -> list[str]:
    """The lines of the report that state a verdict (no timings, no paths)."""
    return [line for line in report.splitlines()
            if "holds" in line or "not shown" in line or "does not hold" in line]
