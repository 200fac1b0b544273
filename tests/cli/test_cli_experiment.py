"""CLI: experiment, report, export, reproduce, rbf figures; bad input gets exit code 2."""

from __future__ import annotations

import csv
import time
from pathlib import Path

import pytest
from typer.testing import CliRunner

from cli_helpers import invoke_bad, invoke_ok
from subsymbolic.cli import app
from tiny_setup import TINY_OVERRIDES

runner = CliRunner()


def _sets(overrides: list[str]) -> list[str]:
    out: list[str] = []
    for item in overrides:
        out += ["--set", item]
    return out


_ok = invoke_ok
_bad = invoke_bad


@pytest.fixture(scope="module")
def run_dir(tmp_path_factory: pytest.TempPathFactory) -> Path:
    path = tmp_path_factory.mktemp("cli") / "run"
    out = _ok(["experiment", str(path), "--executor", "serial", *_sets(TINY_OVERRIDES)])
    assert "12 runs made now, 12 of 12 in the store" in out
    return path


def test_experiment_again_makes_nothing(run_dir: Path) -> None:
    out = _ok(["experiment", str(run_dir), "--executor", "serial", *_sets(TINY_OVERRIDES)])
    assert "0 runs made now, 12 of 12" in out


def test_foreign_configuration_refused(run_dir: Path) -> None:
    store = run_dir / "results.sqlite"
    before = store.read_bytes()
    _bad(
        ["experiment", str(run_dir), *_sets([*TINY_OVERRIDES, "experiment.runs=5"])],
        "different configuration",
    )
    assert store.read_bytes() == before


def test_report_and_exports(run_dir: Path) -> None:
    out = _ok(["report", str(run_dir)])
    assert "report.html" in out
    assert "Table 1" in (run_dir / "report.md").read_text()
    _ok(["export", str(run_dir), "--format", "csv"])
    with (run_dir / "results.csv").open() as fh:
        rows = list(csv.DictReader(fh))
    assert len(rows) == 12 and {r["planner"] for r in rows} == {"original", "neighbourhood", "rbf"}
    pytest.importorskip("pyarrow")
    _ok(["export", str(run_dir), "--format", "parquet", "--out", str(run_dir / "r.parquet")])
    import pyarrow.parquet as pq

    assert pq.read_table(run_dir / "r.parquet").num_rows == 12


def test_rbf_figures(run_dir: Path, tmp_path: Path) -> None:
    model = run_dir / "model"
    _ok(["rbf", "curves", str(model), "--out", str(tmp_path / "fig7.png")])
    _ok(["rbf", "sweep", str(model), "--out", str(tmp_path / "fig6.png"), "--sizes", "3,6"])
    for stem in ("fig6", "fig7"):
        for ext in ("png", "pdf", "csv"):
            assert (tmp_path / f"{stem}.{ext}").stat().st_size > 0
    with (tmp_path / "fig6.csv").open() as fh:
        sizes = {row["n_hidden"] for row in csv.DictReader(fh)}
    assert sizes == {"3", "6"}


def test_rbf_bad_sizes(run_dir: Path, tmp_path: Path) -> None:
    _bad(
        [
            "rbf",
            "sweep",
            str(run_dir / "model"),
            "--out",
            str(tmp_path / "f.png"),
            "--sizes",
            "10,x",
        ],
        "--sizes",
    )
    _bad(
        ["rbf", "sweep", str(run_dir / "model"), "--out", str(tmp_path / "f.png"), "--sizes", "0"],
        "positive",
    )


def test_unreachable_scheduler_fails_fast(run_dir: Path, tmp_path: Path) -> None:
    target = tmp_path / "run"
    t0 = time.monotonic()
    _bad(
        ["experiment", str(target), "--scheduler", "tcp://127.0.0.1:1", *_sets(TINY_OVERRIDES)],
        "scheduler",
    )
    assert time.monotonic() - t0 < 60


def test_task_outside_the_task_area(tmp_path: Path) -> None:
    tasks = "experiment.task_poses=[[[0.5, 3.0, 0.0], [3.5, 1.0, 90.0]]]"
    _bad(
        [
            "experiment",
            str(tmp_path / "run"),
            "--executor",
            "serial",
            *_sets([*TINY_OVERRIDES, "experiment.tasks=1", tasks]),
        ],
        "task 1",
        "outside the arena's task area",
    )


def test_explicit_tasks_are_used(tmp_path: Path) -> None:
    tasks = "experiment.task_poses=[[[3.0, 1.0, 0.0], [3.6, 1.5, 90.0]]]"
    run = tmp_path / "run"
    _ok(
        [
            "experiment",
            str(run),
            "--executor",
            "serial",
            *_sets([*TINY_OVERRIDES, "experiment.tasks=1", "experiment.runs=1", tasks]),
        ]
    )
    import json

    saved = json.loads((run / "tasks.json").read_text())
    assert saved == [{"task": 1, "start": [3.0, 1.0, 0.0], "goal": [3.6, 1.5, 90.0]}]


def test_bad_executor_and_workers(tmp_path: Path) -> None:
    _bad(
        ["experiment", str(tmp_path / "r"), "--executor", "gpu", *_sets(TINY_OVERRIDES)], "executor"
    )
    result = runner.invoke(app, ["experiment", str(tmp_path / "r"), "--workers", "0"])
    assert result.exit_code == 2


def test_report_on_a_non_run_directory(tmp_path: Path) -> None:
    _bad(["report", str(tmp_path)], "config.toml")


def test_reproduce_quick(tmp_path: Path) -> None:
    out = _ok(
        [
            "reproduce",
            "--quick",
            "--out",
            str(tmp_path / "q"),
            "--executor",
            "serial",
            *_sets(TINY_OVERRIDES),
        ]
    )
    assert "report:" in out
    html = (tmp_path / "q" / "report.html").read_text()
    assert "data:image/png;base64" in html and "Table 2" in html
