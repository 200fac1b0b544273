"""Ctrl-C and a killed parent: one line, exit 130, no traceback, no orphan, the same results.

Ctrl-C is sent as a terminal sends it, to the whole process group (the command, its fork server,
its workers and multiprocessing's resource tracker): the command is started in a session of its
own and the group gets SIGINT. After a random moment of the run:

* the command prints exactly ``interrupted; run again to resume`` on stderr, no traceback (no
  ``ForkServerProcess ... KeyboardInterrupt`` from a worker) and exits with 130;
* every process it started has ended;
* started again it finishes, and its results equal those of a run never interrupted.

A parent killed with SIGKILL leaves workers behind that must end by themselves and quietly (no
``UnpicklingError`` traceback, no leaked-semaphore warning).
"""

from __future__ import annotations

import os
import shutil
import signal
import subprocess
import sys
import time
from pathlib import Path
from typing import Any

import numpy as np
import psutil
import pytest
from fault_helpers import descendants, run_count, wait_gone, wait_until
from fuzz_helpers import copy_tree

from subsymbolic.config import Config, config_to_toml
from subsymbolic.experiment.store import ResultsStore

INTERRUPTED = "interrupted; run again to resume"


def _argv(*args: str) -> list[str]:
    return [sys.executable, "-m", "subsymbolic", *args]


def _as_from_a_terminal() -> None:
    """In the child: Ctrl-C handled as a command started from a terminal has it. A test run
    started in the background by a non-interactive shell inherits SIGINT ignored, and so would
    the command, which then (rightly) runs on through the signal."""
    signal.signal(signal.SIGINT, signal.SIG_DFL)


def _start(argv: list[str]) -> subprocess.Popen[bytes]:
    env = {**os.environ, "PYTHONUNBUFFERED": "1", "COLUMNS": "120"}
    return subprocess.Popen(
        argv, stdout=subprocess.PIPE, stderr=subprocess.PIPE, start_new_session=True, env=env,
        preexec_fn=_as_from_a_terminal,
    )


def comparable(run: Path) -> list[dict[str, Any]]:
    """The stored runs without their wall-clock times."""
    with ResultsStore.open_readonly(run / "results.sqlite") as store:
        return [{k: v for k, v in r.items() if k != "wall_s"} for r in store.results()]


def _watch(proc: subprocess.Popen[bytes], seen: dict[int, psutil.Process]) -> None:
    for child in descendants(proc.pid):
        seen.setdefault(child.pid, child)


def interrupt(
    proc: subprocess.Popen[bytes], delay_s: float, ready: Any, give_up_s: float = 180.0
) -> tuple[int | None, str, list[psutil.Process]]:
    """SIGINT ``proc``'s process group ``delay_s`` after ``ready()`` holds.

    Returns the exit code, stderr, and every descendant process seen while it ran.
    """
    seen: dict[int, psutil.Process] = {}
    deadline = time.monotonic() + give_up_s
    while proc.poll() is None and not ready() and time.monotonic() < deadline:
        _watch(proc, seen)
        time.sleep(0.01)
    end = time.monotonic() + delay_s
    while proc.poll() is None and time.monotonic() < end:
        _watch(proc, seen)
        time.sleep(0.01)
    if proc.poll() is None:
        _watch(proc, seen)
        os.killpg(proc.pid, signal.SIGINT)
    _, err = proc.communicate(timeout=120)
    return proc.returncode, err.decode("utf-8", "replace"), list(seen.values())


#: The exit status a shell reports after Ctrl-C: 128 + SIGINT, whether the process exited with
#: it or was ended by the signal (Popen's returncode -2).
_SHELL_INTERRUPTED = (130, -signal.SIGINT)


def check_interrupted(code: int | None, stderr: str, seen: list[psutil.Process]) -> bool:
    """Whether the command was interrupted (else it had finished): then it ended as it must.

    A Ctrl-C in the few tenths of a second after a command has finished (its work done and
    stored, the interpreter shutting down) ends the process by the signal, with nothing printed:
    that counts as finished.
    """
    assert "Traceback" not in stderr, stderr
    assert "KeyboardInterrupt" not in stderr, stderr
    assert not wait_gone(seen, 30.0), f"processes left behind: {wait_gone(seen, 0.1)}"
    if code == 0 or (code == -signal.SIGINT and not stderr.strip()):
        return False
    assert code in _SHELL_INTERRUPTED, stderr
    assert stderr.strip().splitlines() == [INTERRUPTED], stderr
    return True


@pytest.fixture(scope="module")
def tiny_toml(tmp_path_factory: pytest.TempPathFactory, tiny_config: Config) -> Path:
    path = tmp_path_factory.mktemp("interrupts") / "tiny.toml"
    path.write_text(config_to_toml(tiny_config), encoding="utf-8")
    return path


#: Runs per task and planner of the interrupted experiment: the prepared directory (2) extended,
#: so that 42 runs are still to make when the first new one is stored (with only the prepared
#: directory's 6 missing runs left, the Ctrl-C could come after the last of them).
MORE_RUNS = 8


@pytest.fixture(scope="module")
def more_runs_toml(tmp_path_factory: pytest.TempPathFactory, tiny_config: Config) -> Path:
    path = tmp_path_factory.mktemp("interrupts") / "more_runs.toml"
    more = tiny_config.model_copy(
        update={"experiment": tiny_config.experiment.model_copy(update={"runs": MORE_RUNS})}
    )
    path.write_text(config_to_toml(more), encoding="utf-8")
    return path


@pytest.fixture(scope="module")
def finished_run(
    tmp_path_factory: pytest.TempPathFactory, targets: dict, more_runs_toml: Path
) -> Path:
    """The prepared run directory (model, tasks, 6 of 12 runs), extended to ``MORE_RUNS`` runs
    per task and planner and completed without interruption."""
    run = copy_tree(targets["run/config.toml"].path.parent, tmp_path_factory.mktemp("done") / "r")
    done = subprocess.run(
        _argv("experiment", str(run), "--config", str(more_runs_toml), "--extend",
              "--executor", "serial"),
        capture_output=True,
        timeout=300,
    )
    assert done.returncode == 0, done.stderr.decode()
    assert run_count(run / "results.sqlite") == 2 * 3 * MORE_RUNS
    return run


def test_ctrl_c_during_experiment_one_line_no_orphans_same_results(
    tmp_path: Path, targets: dict, more_runs_toml: Path, finished_run: Path
) -> None:
    run = copy_tree(targets["run/config.toml"].path.parent, tmp_path / "run")
    before = run_count(run / "results.sqlite")
    argv = _argv("experiment", str(run), "--config", str(more_runs_toml), "--extend",
                 "--workers", "2")
    proc = _start(argv)
    code, stderr, seen = interrupt(
        proc, 0.0, lambda: run_count(run / "results.sqlite") > before
    )
    assert check_interrupted(code, stderr, seen), "the experiment finished before the Ctrl-C"
    assert not (run / "experiment.lock").exists()
    resumed = subprocess.run(argv, capture_output=True, timeout=300)
    assert resumed.returncode == 0, resumed.stderr.decode()
    assert comparable(run) == comparable(finished_run)


def test_parent_killed_workers_end_quietly(tmp_path: Path, targets: dict, tiny_toml: Path) -> None:
    run = copy_tree(targets["run/config.toml"].path.parent, tmp_path / "run")
    before = run_count(run / "results.sqlite")
    proc = _start(_argv("experiment", str(run), "--config", str(tiny_toml), "--workers", "2"))
    seen: dict[int, psutil.Process] = {}

    def ready() -> bool:
        _watch(proc, seen)
        return run_count(run / "results.sqlite") > before or proc.poll() is not None

    wait_until(ready, "a first run committed", timeout_s=180)
    _watch(proc, seen)
    assert proc.poll() is None, "the experiment finished before the kill"
    os.kill(proc.pid, signal.SIGKILL)  # the parent only: its workers are orphaned
    _, err = proc.communicate(timeout=120)  # until every holder of the pipes has ended
    stderr = err.decode("utf-8", "replace")
    assert proc.returncode == -signal.SIGKILL
    assert not wait_gone(list(seen.values()), 30.0)
    assert "Traceback" not in stderr, stderr
    assert "leaked semaphore" not in stderr, stderr
    assert "Error" not in stderr, stderr


@pytest.mark.slow
def test_ctrl_c_at_random_moments_of_reproduce_resumes_to_the_same_result(
    tmp_path: Path, tiny_toml: Path
) -> None:
    args = ["--config", str(tiny_toml), "--workers", "2", "--no-sweep"]
    plain = tmp_path / "plain"
    t0 = time.monotonic()
    done = subprocess.run(_argv("reproduce", "--out", str(plain), *args), capture_output=True,
                          timeout=600)
    assert done.returncode == 0, done.stderr.decode()
    duration = time.monotonic() - t0
    run = tmp_path / "interrupted"
    rng = np.random.default_rng(20031)
    interrupted = 0
    for _ in range(8):  # Ctrl-C at three random moments (a run that finished first starts over)
        proc = _start(_argv("reproduce", "--out", str(run), *args))
        code, stderr, seen = interrupt(
            proc, float(rng.uniform(0.0, 0.6 * duration)), lambda: (run / "config.toml").exists()
        )
        if check_interrupted(code, stderr, seen):
            interrupted += 1
        elif interrupted == 0:
            shutil.rmtree(run)
        else:
            break  # it finished: the resume below checks the result
        if interrupted == 3:
            break
    assert interrupted >= 1
    final = subprocess.run(_argv("reproduce", "--out", str(run), *args), capture_output=True,
                           timeout=600)
    assert final.returncode == 0, final.stderr.decode()
    assert comparable(run) == comparable(plain)
    for name in ("dataset.npz", "tasks.json", "config.toml"):
        assert (run / name).read_bytes() == (plain / name).read_bytes(), name
    for name in ("model.json", "som.npz", "links.npz", "rbf.npz"):
        assert (run / "model" / name).read_bytes() == (plain / "model" / name).read_bytes()
    assert (run / "report.md").exists()
    shutil.rmtree(plain)


@pytest.mark.slow
def test_ctrl_c_while_the_explorations_run_beside_the_sweep_resumes_to_the_same_result(
    tmp_path: Path, tiny_config: Config
) -> None:
    """``reproduce`` trains the Fig. 6 sweep in a thread while the other explorations run in
    the main one: a Ctrl-C then stops both (the sweep at its next network), and started again
    the command ends with every store, the sweep's table and the model as never interrupted."""
    slow_sweep = tiny_config.model_copy(update={"rbf": tiny_config.rbf.model_copy(
        # every network trains all its epochs: a sweep of some seconds
        update={"max_iterations": 20000, "stop_patience": 20000, "stop_rising": 20000}
    )})
    toml = tmp_path / "slow_sweep.toml"
    toml.write_text(config_to_toml(slow_sweep), encoding="utf-8")
    args = ["--config", str(toml), "--seeds", "3", "--workers", "2"]
    plain = tmp_path / "plain"
    done = subprocess.run(_argv("reproduce", "--out", str(plain), *args), capture_output=True,
                          timeout=600)
    assert done.returncode == 0, done.stderr.decode()
    run = tmp_path / "interrupted"
    cells = run / "explorations" / "cells"

    def both_running() -> bool:
        return bool(list(cells.glob("*/*/dataset.npz"))) and not (run / "rbf_sweep.csv").exists()

    proc = _start(_argv("reproduce", "--out", str(run), *args))
    code, stderr, seen = interrupt(proc, 0.0, both_running)
    assert check_interrupted(code, stderr, seen), "the reproduction finished before the Ctrl-C"
    assert not (run / "rbf_sweep.csv").exists(), "the sweep had finished: nothing was beside it"
    assert not (run / "experiment.lock").exists()
    final = subprocess.run(_argv("reproduce", "--out", str(run), *args), capture_output=True,
                           timeout=600)
    assert final.returncode == 0, final.stderr.decode()
    assert (run / "rbf_sweep.csv").read_bytes() == (plain / "rbf_sweep.csv").read_bytes()
    assert comparable(run) == comparable(plain)
    stores = sorted(p.relative_to(plain) for p in (plain / "explorations").rglob("results.sqlite"))
    assert len(stores) == 2
    for store in stores:
        assert comparable((run / store).parent) == comparable((plain / store).parent), store
    for name in ("model.json", "som.npz", "links.npz", "rbf.npz"):
        assert (run / "model" / name).read_bytes() == (plain / "model" / name).read_bytes()
