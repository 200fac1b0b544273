"""One owner of how much runs at once: :func:`subsymbolic.cores.worker_budget` (issue 23)."""

from __future__ import annotations

import os
import subprocess
import sys
from collections.abc import Iterator

import numpy as np
import pytest

from subsymbolic import cores
from subsymbolic.cores import busy_cores, usable_cores, worker_budget


def test_usable_cores_are_the_affinity_mask() -> None:
    assert usable_cores() == len(os.sched_getaffinity(0))


@pytest.mark.parametrize(
    ("busy", "expected"), [(0.0, 4), (0.4, 4), (0.6, 3), (1.0, 3), (2.5, 2), (3.6, 1), (4.0, 1)]
)
def test_the_budget_is_the_free_cores_rounded(
    monkeypatch: pytest.MonkeyPatch, busy: float, expected: int
) -> None:
    monkeypatch.setattr(cores, "usable_cores", lambda: 4)
    monkeypatch.setattr(cores, "busy_cores", lambda window_s: busy)
    assert worker_budget() == expected
    assert worker_budget(limit=2) == min(expected, 2)


@pytest.mark.parametrize(
    ("readings", "expected"),
    [
        ([0.0], 2),  # nothing else: measured once
        ([0.3], 2),  # too little to take a core: measured once
        ([1.0, 0.0], 2),  # a burst, gone in the next window: not a job of someone else's
        ([1.0, 0.9], 1),  # still there: a core less
        ([2.0, 1.0], 1),
        ([0.6, 2.0], 1),  # the smaller reading counts
    ],
)
def test_other_work_takes_a_core_only_when_seen_twice(
    monkeypatch: pytest.MonkeyPatch, readings: list[float], expected: int
) -> None:
    monkeypatch.setattr(cores, "usable_cores", lambda: 2)
    left = list(readings)
    monkeypatch.setattr(cores, "busy_cores", lambda window_s: left.pop(0))
    assert worker_budget() == expected
    assert left == []  # every reading was taken, none more


def test_one_core_is_a_budget_of_one_without_measuring(monkeypatch: pytest.MonkeyPatch) -> None:
    monkeypatch.setattr(cores, "usable_cores", lambda: 1)
    monkeypatch.setattr(cores, "busy_cores", lambda window_s: pytest.fail("measured"))
    assert worker_budget() == 1


def _readings(values: list[float]) -> Iterator[float]:
    yield from values


def test_busy_cores_leave_out_this_process_trees_own_work(monkeypatch: pytest.MonkeyPatch) -> None:
    # in the window: 1.5 core-seconds busy in all, 0.5 of them ours -> 1.0 core of other work
    busy = _readings([10.0, 11.5])
    own = _readings([3.0, 3.5])
    clock = _readings([100.0, 101.0])
    monkeypatch.setattr(cores, "_busy_seconds", lambda cpu_ids: next(busy))
    monkeypatch.setattr(cores, "_own_seconds", lambda: next(own))
    monkeypatch.setattr(cores.time, "monotonic", lambda: next(clock))
    monkeypatch.setattr(cores.time, "sleep", lambda s: None)
    assert busy_cores(1.0) == pytest.approx(1.0)


def test_busy_cores_see_another_cpu_bound_process() -> None:
    import os
    import signal
    import time

    import psutil

    # another program, not a child of ours (our own process tree's CPU is left out): the loop is
    # started by a process that exits at once, so it is re-parented away from this one
    starter = subprocess.run(
        [sys.executable, "-c", "import subprocess, sys; "
         "print(subprocess.Popen([sys.executable, '-c', 'while True: pass'], "
         "stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL).pid)"],
        capture_output=True, text=True, check=True,
    )
    pid = int(starter.stdout.strip())
    try:
        # measure once the loop really runs (its CPU time says so; the deadline guards a hang)
        other, deadline = psutil.Process(pid), time.monotonic() + 30
        while sum(other.cpu_times()[:2]) < 0.3 and time.monotonic() < deadline:
            time.sleep(0.05)
        assert busy_cores(0.5) >= 0.5
    finally:
        os.kill(pid, signal.SIGKILL)


def test_the_networks_threads_take_the_budget(monkeypatch: pytest.MonkeyPatch) -> None:
    from subsymbolic.prediction import predictor
    from subsymbolic.prediction.predictor import PerceptionPredictor

    asked: list[int | None] = []

    def budget(limit: int | None = None, window_s: float = cores.WINDOW_S) -> int:
        asked.append(limit)
        return 1

    monkeypatch.setattr(predictor, "worker_budget", budget)
    rng = np.random.default_rng(0)
    before = rng.uniform(0.2, 3.0, (200, 3))
    action = np.arange(200) % 4
    from subsymbolic.config import RbfConfig

    config = RbfConfig(hidden_forward=5, hidden_backward=5, hidden_left=5, hidden_right=5,
                       max_iterations=3, competitive_iterations=1)
    PerceptionPredictor(config, random_state=0).fit(before, action, before[:, ::-1])
    assert asked == [4]  # one budget for the four networks, none is more than there are
    asked.clear()
    PerceptionPredictor(config, random_state=0, n_jobs=2).fit(before, action, before[:, ::-1])
    assert asked == []  # a caller's number is kept


def test_the_render_pool_takes_the_budget(monkeypatch: pytest.MonkeyPatch) -> None:
    from subsymbolic.report import render_pool

    monkeypatch.setattr(render_pool, "worker_budget", lambda limit=None, window_s=0.1: 1)
    with render_pool.background_rendering() as pool:
        assert not pool.forking  # a budget of one: the caller draws
    monkeypatch.setattr(render_pool, "worker_budget", lambda limit=None, window_s=0.1: 2)
    with render_pool.background_rendering() as pool:
        assert pool.forking == render_pool.can_fork() and pool.workers == 2
