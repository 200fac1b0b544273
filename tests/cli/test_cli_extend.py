"""CLI: ``experiment --extend`` and ``reproduce --extend``; what a user sees when refused."""

from __future__ import annotations

import csv
import shutil
from pathlib import Path

import pytest

from cli_helpers import invoke_bad, invoke_ok
from tiny_setup import TINY_OVERRIDES


def _sets(overrides: list[str]) -> list[str]:
    out: list[str] = []
    for item in overrides:
        out += ["--set", item]
    return out


SMALL = _sets([*TINY_OVERRIDES, "experiment.runs=2"])
LARGE = _sets([*TINY_OVERRIDES, "experiment.runs=4"])


def _files(root: Path) -> dict[str, bytes]:
    return {str(p.relative_to(root)): p.read_bytes() for p in sorted(root.rglob("*"))
            if p.is_file()}


def _csv_rows(path: Path) -> list[dict[str, str]]:
    """The exported rows, less the wall-clock seconds (the one field that is not a result)."""
    with path.open(newline="") as fh:
        return [{k: v for k, v in row.items() if k != "wall_s"} for row in csv.DictReader(fh)]


@pytest.fixture(scope="module")
def small(tmp_path_factory: pytest.TempPathFactory) -> Path:
    """A finished tiny directory with 2 runs per task and planner (copy before changing it)."""
    path = tmp_path_factory.mktemp("small") / "run"
    invoke_ok(["experiment", str(path), "--executor", "serial", *SMALL])
    return path


def _copy(small: Path, tmp_path: Path) -> Path:
    return Path(shutil.copytree(small, tmp_path / "run"))


def test_the_flag_is_in_the_help() -> None:
    for command in ("experiment", "reproduce"):
        out = " ".join(invoke_ok([command, "--help"]).replace("│", " ").split())
        assert "--extend" in out and "only the missing ones run" in out


def test_more_runs_without_the_flag_are_refused_naming_it(small: Path, tmp_path: Path) -> None:
    run = _copy(small, tmp_path)
    before = _files(run)
    invoke_bad(["experiment", str(run), "--executor", "serial", *LARGE],
               "experiment.runs 2 (directory) -> 4 (now)", "add --extend",
               f"--config {run / 'config.toml'}")
    assert _files(run) == before


def test_an_unsound_difference_with_the_flag_is_refused(small: Path, tmp_path: Path) -> None:
    run = _copy(small, tmp_path)
    before = _files(run)
    invoke_bad(["experiment", str(run), "--executor", "serial", "--extend", *LARGE,
                "--set", "experiment.time_limit_s=60"],
               "cannot extend the run directory", "experiment.time_limit_s 40.0 (directory) -> "
               "60.0 (now)", "experiment.time_limit_s: every run ends at the time limit")
    assert _files(run) == before


def test_an_unsound_difference_without_the_flag_says_why_the_flag_cannot_help(
    small: Path, tmp_path: Path
) -> None:
    run = _copy(small, tmp_path)
    invoke_bad(["experiment", str(run), *SMALL, "--set", "seed=4"],
               "seed 20031 (directory) -> 4 (now)", "--extend cannot help: seed: the root seed")


def test_extended_directory_exports_what_a_fresh_one_does(small: Path, tmp_path: Path) -> None:
    run = _copy(small, tmp_path)
    out = " ".join(invoke_ok(["experiment", str(run), "--executor", "serial", "--extend",
                              *LARGE]).split())
    assert "extended: experiment.runs 2 -> 4 (12 runs kept, only the missing ones run)" in out
    assert "12 runs made now, 24 of 24 in the store" in out
    fresh = tmp_path / "fresh"
    invoke_ok(["experiment", str(fresh), "--executor", "serial", *LARGE])
    invoke_ok(["export", str(run), "--out", str(tmp_path / "extended.csv")])
    invoke_ok(["export", str(fresh), "--out", str(tmp_path / "fresh.csv")])
    rows = _csv_rows(tmp_path / "extended.csv")
    assert len(rows) == 24 and rows == _csv_rows(tmp_path / "fresh.csv")
    # the directory is now the larger configuration's: a plain resume takes it, the small refuses
    assert "0 runs made now, 24 of 24" in invoke_ok(["experiment", str(run), *LARGE])
    invoke_bad(["experiment", str(run), *SMALL], "experiment.runs 4 (directory) -> 2 (now)",
               "--extend cannot help: experiment.runs: fewer runs")


@pytest.mark.slow
def test_reproduce_extend_redoes_the_report_for_the_new_run_count(tmp_path: Path) -> None:
    run = tmp_path / "run"
    invoke_ok(["reproduce", "--quick", "--out", str(run), "--executor", "serial"])
    sweep = (run / "rbf_sweep.csv").read_bytes()
    assert "2 tasks × 3 runs × 3 planners" in (run / "report.md").read_text()
    out = " ".join(invoke_ok(["reproduce", "--quick", "--out", str(run), "--executor", "serial",
                              "--set", "experiment.runs=5", "--extend"]).split())
    assert "extended: experiment.runs 3 -> 5 (18 runs kept" in out
    report = (run / "report.md").read_text()
    assert "2 tasks × 5 runs × 3 planners (original, neighbourhood, rbf) = 30 runs; 30 stored" \
        in report
    assert (run / "rbf_sweep.csv").read_bytes() == sweep  # Fig. 6 uses no experiment key
