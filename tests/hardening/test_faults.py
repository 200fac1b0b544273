"""Faults: SIGKILL while ``train`` or ``explore`` writes, a Dask worker killed mid-experiment, and a
second experiment on a run directory in use.

Complements ``tests/test_pipeline.py`` (``experiment`` killed midway, then resumed in-process) and
``tests/experiment/test_experiment_store.py`` (the lock and the store on their own).
"""

from __future__ import annotations

import json
import os
import re
import shutil
import signal
import subprocess
import sys
import time
from collections.abc import Callable
from pathlib import Path
from typing import Any

import numpy as np
import pytest
from fault_helpers import (
    descendants,
    kill_when,
    leftovers,
    run_count,
    subsymbolic_argv,
    temporary_appeared,
    time_reached,
    tree_digest,
    wait_gone,
    wait_until,
)
from typer.testing import CliRunner

from subsymbolic.cli import app
from subsymbolic.config import Config, load_config
from subsymbolic.experiment.executors import Execution
from subsymbolic.experiment.layout import LOCK_FILE as LOCK_FILENAME
from subsymbolic.exploration import Experience, explore_arena
from subsymbolic.model import Model, train_model
from subsymbolic.pipeline import RunDirectory
from tiny_setup import TINY_OVERRIDES

HELPER = Path(__file__).with_name("fault_helpers.py")
#: The tiny configuration with more runs: 2 tasks x 40 runs x 3 planners.
EXPERIMENT_OVERRIDES = [*TINY_OVERRIDES, "experiment.runs=40"]
TOTAL_RUNS = 2 * 40 * 3
#: The step-killing helper forks, so it must run single-threaded (no BLAS thread pool).
SINGLE_THREADED = {
    **os.environ,
    "OPENBLAS_NUM_THREADS": "1",
    "OMP_NUM_THREADS": "1",
    "MKL_NUM_THREADS": "1",
}
#: ``explore`` arguments giving the same dataset as the tiny model's.
EXPLORE_ARGS = ["explore", "--arena", "lab", "--steps", "500", "--seed", "3"]


def comparable(results: list[dict[str, Any]]) -> list[dict[str, Any]]:
    """Results without their wall-clock times."""
    return [{k: v for k, v in r.items() if k != "wall_s"} for r in results]


# -- fixtures -------------------------------------------------------------------------------------


@pytest.fixture(scope="module")
def previous_model(
    tmp_path_factory: pytest.TempPathFactory, tiny_model_dir: Path, tiny_config: Config
) -> Path:
    """A complete model that differs from the tiny one (other seed, no RBF networks)."""
    experience = Experience.load(tiny_model_dir / "dataset.npz")
    path = tmp_path_factory.mktemp("previous") / "model"
    train_model(experience, tiny_config, seed=99, with_rbf=False).save(path)
    return path


@pytest.fixture(scope="module")
def previous_dataset(tmp_path_factory: pytest.TempPathFactory, tiny_config: Config) -> Path:
    """A complete dataset that differs from the tiny one."""
    path = tmp_path_factory.mktemp("previous") / "data.npz"
    explore_arena("lab", 200, seed=8, config=tiny_config.exploration).save(path)
    return path


@pytest.fixture(scope="module")
def step_kills(
    tmp_path_factory: pytest.TempPathFactory,
    tiny_model_dir: Path,
    previous_model: Path,
    previous_dataset: Path,
) -> dict[str, dict[str, list[dict[str, Any]]]]:
    """The tiny model and its dataset saved, killed before each step, fresh and over another."""
    root = tmp_path_factory.mktemp("steps")
    jobs = {
        "model": (tiny_model_dir, previous_model),
        "dataset": (tiny_model_dir / "dataset.npz", previous_dataset),
    }
    procs = {}
    for kind, (source, previous) in jobs.items():
        argv = [sys.executable, str(HELPER), "kill-each-step", kind, str(source), str(root / kind)]
        argv += ["--previous", str(previous)]
        procs[kind] = subprocess.Popen(
            argv, stdout=subprocess.PIPE, stderr=subprocess.PIPE, env=SINGLE_THREADED
        )
    out = {}
    for kind, proc in procs.items():
        stdout, stderr = proc.communicate(timeout=240)
        assert proc.returncode == 0, stderr.decode()
        out[kind] = json.loads(stdout)
    return out


@pytest.fixture(scope="module")
def serial_reference(tmp_path_factory: pytest.TempPathFactory) -> RunDirectory:
    """The whole experiment of :data:`EXPERIMENT_OVERRIDES`, run serially without faults."""
    config = load_config(overrides=EXPERIMENT_OVERRIDES)
    rd = RunDirectory(tmp_path_factory.mktemp("serial") / "run", config)
    assert rd.experiment(execution=Execution("serial")) == TOTAL_RUNS
    return rd


def prepared_copy(reference: RunDirectory, path: Path) -> RunDirectory:
    """A run directory with the reference's dataset, model and tasks, and no results yet."""
    path.mkdir()
    for name in ("config.toml", "arena.toml", "dataset.npz", "tasks.json"):
        shutil.copy2(reference.path / name, path / name)
    shutil.copytree(reference.model_dir, path / "model")
    return RunDirectory(path, reference.config)


# -- killed at every step of a save ---------------------------------------------------------------


def check_steps(
    steps: list[dict[str, Any]],
    name: str,
    before: str | None,
    new: str,
    load: Callable[[Path], object],
) -> list[str | None]:
    """Each kill left the state before the save or the new one, loadable; returns the digests."""
    digests = []
    for step in steps:
        assert step["status"] == -signal.SIGKILL, step
        target = Path(step["dir"]) / name
        digest = tree_digest(target)
        assert digest in (before, new), (
            f"killed before step {step['step']} ({step['event']}): {name} is neither the state "
            f"before the save nor the new one (files: {sorted(os.listdir(step['dir']))})"
        )
        if digest is not None:
            load(target)
        digests.append(digest)
    # The kills span the whole save (before it: the old state; at the end: the new one), and the
    # switch from old to new happens at a single step.
    assert digests[0] == before and digests[-1] == new
    switch = digests.index(new)
    assert set(digests[:switch]) == {before} and set(digests[switch:]) == {new}
    return digests


def test_model_save_killed_at_every_step_leaves_old_or_new(
    step_kills: dict[str, dict[str, list[dict[str, Any]]]],
    tiny_model_dir: Path,
    previous_model: Path,
) -> None:
    new, old = tree_digest(tiny_model_dir), tree_digest(previous_model)
    assert new is not None and old is not None and new != old
    cases = step_kills["model"]
    # Every file is created, written and renamed into the temporary folder, then the folder
    # replaces the target; a kill before each of these steps was tried.
    assert len(cases["fresh"]) >= 12 and len(cases["previous"]) >= 12
    check_steps(cases["fresh"], "model", None, new, Model.load)
    check_steps(cases["previous"], "model", old, new, Model.load)
    # What the kills left behind (temporary folders) is ignored by the next save.
    model = Model.load(tiny_model_dir)
    assert any(leftovers(Path(s["dir"]), "model") for s in cases["previous"])
    for step in cases["previous"]:
        target = Path(step["dir"]) / "model"
        model.save(target)
        assert tree_digest(target) == new


def test_dataset_save_killed_at_every_step_leaves_old_or_new(
    step_kills: dict[str, dict[str, list[dict[str, Any]]]],
    tiny_model_dir: Path,
    previous_dataset: Path,
) -> None:
    new, old = tree_digest(tiny_model_dir / "dataset.npz"), tree_digest(previous_dataset)
    assert new is not None and old is not None and new != old
    cases = step_kills["dataset"]
    assert len(cases["fresh"]) >= 2 and len(cases["previous"]) >= 2
    check_steps(cases["fresh"], "data.npz", None, new, Experience.load)
    check_steps(cases["previous"], "data.npz", old, new, Experience.load)


# -- the real commands killed at random moments ---------------------------------------------------


def test_train_command_killed_at_random_moments(
    tmp_path: Path, tiny_model_dir: Path, previous_model: Path
) -> None:
    rng = np.random.default_rng(20241213)
    dataset = tiny_model_dir / "dataset.npz"
    new, old = tree_digest(tiny_model_dir), tree_digest(previous_model)
    folders = []
    for trial, start_from in enumerate([None, previous_model, previous_model]):
        folder = tmp_path / f"trial{trial}"
        folder.mkdir()
        target = folder / "model"
        if start_from is not None:
            shutil.copytree(start_from, target)
        proc = subprocess.Popen(
            subsymbolic_argv("train", str(dataset), "--out", str(target), overrides=TINY_OVERRIDES),
            stdout=subprocess.DEVNULL,
            stderr=subprocess.DEVNULL,
        )
        # Kill while the model is being saved: once its temporary folder appeared, plus 0-150 ms.
        kill = kill_when(proc, temporary_appeared(folder, "model"), rng, 0.15)
        assert kill.returncode in (0, -signal.SIGKILL), kill
        digest = tree_digest(target)
        before = None if start_from is None else old
        assert digest in (before, new), f"trial {trial} ({kill}): neither old nor new model"
        if digest is not None:
            Model.load(target)
        folders.append(folder)
    # The next `train` in each folder ignores what a killed one left behind.
    runner = CliRunner()
    for folder in folders:
        args = ["train", str(dataset), "--out", str(folder / "model")]
        for item in TINY_OVERRIDES:
            args += ["--set", item]
        result = runner.invoke(app, args)
        assert result.exit_code == 0, result.output
        assert tree_digest(folder / "model") == new


def test_explore_command_killed_at_random_moments(tmp_path: Path, previous_dataset: Path) -> None:
    rng = np.random.default_rng(20241214)
    runner = CliRunner()
    reference = tmp_path / "reference.npz"
    assert runner.invoke(app, [*EXPLORE_ARGS, "--out", str(reference)]).exit_code == 0
    new, old = tree_digest(reference), tree_digest(previous_dataset)
    trials = [(None, "writing"), (previous_dataset, "writing"), (previous_dataset, "any time")]
    for trial, (start_from, when) in enumerate(trials):
        folder = tmp_path / f"trial{trial}"
        folder.mkdir()
        target = folder / "data.npz"
        if start_from is not None:
            shutil.copy2(start_from, target)
        proc = subprocess.Popen(
            subsymbolic_argv(*EXPLORE_ARGS, "--out", str(target)),
            stdout=subprocess.DEVNULL,
            stderr=subprocess.DEVNULL,
        )
        if when == "writing":  # once the temporary file appeared, plus 0-5 ms
            kill = kill_when(proc, temporary_appeared(folder, "data.npz"), rng, 0.005)
        else:  # at a moment drawn from the command's whole life
            at = time.monotonic() + rng.uniform(0.0, 4.0)
            kill = kill_when(proc, time_reached(at), rng, 0.0)
        assert kill.returncode in (0, -signal.SIGKILL), kill
        digest = tree_digest(target)
        before = None if start_from is None else old
        assert digest in (before, new), f"trial {trial} ({kill}): neither old nor new dataset"
        if digest is not None:
            Experience.load(target)
        result = runner.invoke(app, [*EXPLORE_ARGS, "--out", str(target)])
        assert result.exit_code == 0, result.output
        assert tree_digest(target) == new


# -- a Dask worker killed mid-experiment ----------------------------------------------------------


def test_dask_worker_killed_mid_experiment_every_run_once(
    serial_reference: RunDirectory, tmp_path: Path
) -> None:
    distributed = pytest.importorskip("distributed")
    rd = prepared_copy(serial_reference, tmp_path / "run")
    run_key = re.compile(r"^t\d+-\w+-r\d+-")  # the keys of the experiment's runs
    killed: dict[str, Any] = {}
    with (
        distributed.LocalCluster(
            n_workers=2, threads_per_worker=1, processes=True, dashboard_address=":0"
        ) as cluster,
        distributed.Client(cluster) as client,
    ):

        def results_held(address: str) -> int:
            """Finished runs whose results are on the worker, not fetched yet."""
            return sum(bool(run_key.match(str(k))) for k in client.has_what().get(address, ()))

        def workers() -> set[str]:
            return set(client.scheduler_info()["workers"])

        def progress(done: int, total: int) -> None:
            if done != 20 or killed:
                return
            pids = client.run(os.getpid)
            address = sorted(pids)[0]
            # While this callback runs nothing is fetched, so finished runs pile up on the worker:
            # the kill loses results as well as the runs it is computing.
            wait_until(lambda: results_held(address) >= 5, "results to pile up on a worker")
            busy = len(client.processing()[address])
            killed.update(pid=pids[address], busy=busy, held=results_held(address))
            os.kill(pids[address], signal.SIGKILL)
            # Go on as soon as the scheduler knows, while it computes the lost runs again.
            wait_until(lambda: address not in workers(), "the scheduler to drop the worker")

        on_cluster = Execution(scheduler=cluster.scheduler_address)
        made = rd.experiment(execution=on_cluster, progress=progress)
        survivors = client.run(os.getpid)
    assert killed["busy"] > 0 and killed["held"] >= 5, killed
    assert killed["pid"] not in survivors.values()
    assert made == TOTAL_RUNS == len(rd.results())  # the store refuses a run stored twice
    assert comparable(rd.results()) == comparable(serial_reference.results())


# -- two experiments on one run directory ---------------------------------------------------------


def test_second_experiment_refused_then_stale_lock_recovered(
    serial_reference: RunDirectory, tmp_path: Path
) -> None:
    rd = prepared_copy(serial_reference, tmp_path / "run")
    lock = rd.path / LOCK_FILENAME
    argv = subsymbolic_argv(
        "experiment", str(rd.path), "--workers", "2", overrides=EXPERIMENT_OVERRIDES
    )
    first = subprocess.Popen(argv, stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL)
    try:
        deadline = time.monotonic() + 120  # a guard against hanging, not a timing assertion
        while run_count(rd.store_path) < 1 and first.poll() is None:
            assert time.monotonic() < deadline, "the first experiment made no run"
            time.sleep(0.002)
        os.kill(first.pid, signal.SIGSTOP)  # alive and holding the lock while the second starts
        assert first.poll() is None, "the first experiment ended before it could be stopped"
        assert json.loads(lock.read_text())["pid"] == first.pid
        workers = descendants(first.pid)
        second = subprocess.run(argv, capture_output=True, text=True, timeout=120)
        assert second.returncode == 2, second.stderr
        lines = second.stderr.strip().splitlines()
        assert len(lines) == 1, second.stderr
        assert f"PID {first.pid}" in lines[0] and str(lock) in lines[0]
        os.kill(first.pid, signal.SIGKILL)
        assert first.wait() == -signal.SIGKILL
    finally:
        if first.poll() is None:
            first.kill()
            first.wait()
    # The killed experiment's worker processes end by themselves; its lock stays behind.
    assert wait_gone(workers, timeout_s=60) == []
    assert json.loads(lock.read_text())["pid"] == first.pid
    committed = run_count(rd.store_path)
    assert 1 <= committed < TOTAL_RUNS
    # The next start (serial here, to be quick) recovers the stale lock and makes the other runs.
    third = subprocess.run(
        [*argv, "--executor", "serial"], capture_output=True, text=True, timeout=240
    )
    assert third.returncode == 0, third.stderr
    assert f"{TOTAL_RUNS - committed} runs made now" in third.stdout
    assert not lock.exists()
    assert comparable(rd.results()) == comparable(serial_reference.results())
