"""The run directory: phases, resuming, refusing a foreign configuration, executors agree."""

from __future__ import annotations

import shutil
import subprocess
import sys
from pathlib import Path
from typing import Any

import pytest

from store_helpers import kill_after_runs
from subsymbolic.config import Config, load_config
from subsymbolic.errors import InputError
from subsymbolic.experiment.executors import Execution
from subsymbolic.experiment.store import ResultsStore
from subsymbolic.pipeline import RunDirectory
from tiny_setup import TINY_OVERRIDES


def _comparable(results: list[dict[str, Any]]) -> list[dict[str, Any]]:
    return [{k: v for k, v in r.items() if k not in ("wall_s", "committed_utc")} for r in results]


@pytest.fixture(scope="module")
def serial_run(tmp_path_factory: pytest.TempPathFactory, tiny_config: Config) -> RunDirectory:
    rd = RunDirectory(tmp_path_factory.mktemp("serial") / "run", tiny_config)
    assert rd.experiment(execution=Execution("serial")) == 12
    return rd


def test_experiment_fills_the_store(serial_run: RunDirectory, tiny_config: Config) -> None:
    results = serial_run.results()
    assert len(results) == 2 * 2 * 3
    keys = {(r["task"], r["planner"], r["run"]) for r in results}
    assert len(keys) == 12
    assert {r["planner"] for r in results} == {"original", "neighbourhood", "rbf"}
    for r in results:
        assert r["reason"] in ("goal", "no-plan", "timeout")
        assert r["complete"] == (r["reason"] == "goal")
    for name in ("config.toml", "dataset.npz", "model", "tasks.json", "results.sqlite"):
        assert (serial_run.path / name).exists()
    timings = serial_run.timings()
    assert timings["runs"] == 12 and timings["experiment_s"] > 0


def test_second_start_makes_nothing(serial_run: RunDirectory, tiny_config: Config) -> None:
    again = RunDirectory(serial_run.path, tiny_config)
    assert again.experiment(execution=Execution("serial")) == 0
    assert len(again.results()) == 12


def test_foreign_configuration_refused_and_store_untouched(serial_run: RunDirectory) -> None:
    store = serial_run.store_path
    before = store.read_bytes()
    other = load_config(overrides=[*TINY_OVERRIDES, "experiment.runs=3"])
    with pytest.raises(InputError, match="different configuration"):
        RunDirectory(serial_run.path, other)
    assert store.read_bytes() == before


def test_processes_give_the_same_results(
    serial_run: RunDirectory, tmp_path: Path, tiny_config: Config
) -> None:
    rd = RunDirectory(tmp_path / "run", tiny_config)
    assert rd.experiment(execution=Execution("processes", 2)) == 12
    assert _comparable(rd.results()) == _comparable(serial_run.results())


def test_dask_local_cluster_gives_the_same_results(
    serial_run: RunDirectory, tmp_path: Path, tiny_config: Config
) -> None:
    pytest.importorskip("distributed")
    rd = RunDirectory(tmp_path / "run", tiny_config)
    assert rd.experiment(execution=Execution(scheduler="local", workers=2)) == 12
    assert _comparable(rd.results()) == _comparable(serial_run.results())


def test_sigkill_midway_then_resume_gives_every_run_once(
    serial_run: RunDirectory, tmp_path: Path, tiny_config: Config
) -> None:
    run_dir = tmp_path / "run"
    rd = RunDirectory(run_dir, tiny_config)
    rd.train()  # prepare so the child spends its time in runs
    rd.tasks()
    args = [sys.executable, "-m", "subsymbolic", "experiment", str(run_dir), "--executor", "serial"]
    for item in TINY_OVERRIDES:
        args += ["--set", item]
    child = subprocess.Popen(args, stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL)
    kill_after_runs(child, rd.store_path, runs=3)
    with ResultsStore(rd.store_path, tiny_config.fingerprint()) as store:
        killed_at = store.count()  # what the restarted experiment will find
    assert 0 < killed_at < 12, f"the child was killed after {killed_at} runs; expected midway"
    resumed = RunDirectory(run_dir, tiny_config)
    assert resumed.experiment(execution=Execution("serial")) == 12 - killed_at
    assert _comparable(resumed.results()) == _comparable(serial_run.results())


@pytest.mark.slow
def test_paper_experiment_killed_midway_ends_with_exactly_330_runs(
    tmp_path_factory: pytest.TempPathFactory,
) -> None:
    """The paper's configuration: SIGKILL during the 330 runs, start again, compare."""
    paper = Config()
    whole = RunDirectory(tmp_path_factory.mktemp("paper") / "whole", paper)
    whole.train()
    whole.tasks()
    killed_dir = tmp_path_factory.mktemp("paper") / "killed"
    killed_dir.mkdir()
    # same exploration, model and tasks: copy the prepared files, then let a child run
    for name in ("config.toml", "arena.toml", "dataset.npz", "tasks.json"):
        shutil.copy2(whole.path / name, killed_dir / name)
    shutil.copytree(whole.model_dir, killed_dir / "model")
    args = [
        sys.executable,
        "-m",
        "subsymbolic",
        "experiment",
        str(killed_dir),
        "--executor",
        "serial",
    ]
    child = subprocess.Popen(args, stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL)
    store = killed_dir / "results.sqlite"
    kill_after_runs(child, store, runs=60)
    with ResultsStore(store, paper.fingerprint()) as s:
        killed_at = s.count()
    assert 0 < killed_at < 330, f"killed after {killed_at} of 330 runs; expected midway"
    resumed = RunDirectory(killed_dir, paper)
    assert resumed.experiment(execution=Execution("serial")) == 330 - killed_at
    assert whole.experiment(execution=Execution("serial")) == 330
    assert len(resumed.results()) == 330
    assert _comparable(resumed.results()) == _comparable(whole.results())
