"""Executors: serial, local processes and Dask give identical results; retries; clear failures."""

from __future__ import annotations

import sys
from collections.abc import Iterator
from pathlib import Path
from typing import Any

import pytest
from experiment_fakes import (
    PLANNERS,
    broken_run,
    dying_run,
    experiment_payload,
    fake_result,
    fake_run,
    flaky_run,
    not_a_dict_run,
)

from subsymbolic.errors import InputError
from subsymbolic.experiment.executors import Execution, RunFailedError, run_all
from subsymbolic.experiment.specs import RunSpec, experiment_specs
from subsymbolic.processes import FORKSERVER_ENV, worker_start_method

N_TASKS, N_RUNS = 2, 2
SPECS = experiment_specs(N_TASKS, N_RUNS, PLANNERS)


def by_key(pairs: Any) -> list[tuple[RunSpec, dict[str, Any]]]:
    out = list(pairs)
    for spec, result in out:
        assert (result["task"], result["planner"], result["run"]) == (
            spec.task,
            spec.planner,
            spec.run,
        )
    return sorted(out, key=lambda p: p[0])


@pytest.fixture(scope="module")
def dask_address() -> Iterator[str]:
    distributed = pytest.importorskip("distributed")
    cluster = distributed.LocalCluster(
        n_workers=2, threads_per_worker=1, processes=True, dashboard_address=":0"
    )
    try:
        yield cluster.scheduler_address
    finally:
        cluster.close()


@pytest.fixture(scope="module")
def serial_results() -> list[tuple[RunSpec, dict[str, Any]]]:
    payload = experiment_payload(N_TASKS, N_RUNS)
    return by_key(run_all(fake_run, payload, SPECS, execution=Execution("serial")))


def test_serial_matches_direct_computation_in_spec_order() -> None:
    payload = experiment_payload(N_TASKS, N_RUNS)
    pairs = list(run_all(fake_run, payload, SPECS, execution=Execution("serial")))
    assert [s for s, _ in pairs] == SPECS
    assert [r for _, r in pairs] == [fake_result(s, payload["seed"], PLANNERS) for s in SPECS]


def test_processes_equal_serial(serial_results: list[Any]) -> None:
    payload = experiment_payload(N_TASKS, N_RUNS)
    got = by_key(run_all(fake_run, payload, SPECS, execution=Execution("processes", 2)))
    assert got == serial_results


def test_dask_cluster_equals_serial(serial_results: list[Any], dask_address: str) -> None:
    payload = experiment_payload(N_TASKS, N_RUNS)
    got = by_key(run_all(fake_run, payload, SPECS, execution=Execution(scheduler=dask_address)))
    assert got == serial_results


def test_dask_local_cluster_equals_serial(serial_results: list[Any]) -> None:
    pytest.importorskip("distributed")
    payload = experiment_payload(N_TASKS, N_RUNS)
    local = Execution(scheduler="local", workers=1)
    got = by_key(run_all(fake_run, payload, SPECS, execution=local))
    assert got == serial_results


def test_results_depend_on_root_seed() -> None:
    a = experiment_payload(1, 1)
    b = dict(a, seed=a["seed"] + 1)
    specs = experiment_specs(1, 1, PLANNERS)
    ra = [r for _, r in run_all(fake_run, a, specs, execution=Execution("serial"))]
    rb = [r for _, r in run_all(fake_run, b, specs, execution=Execution("serial"))]
    assert ra != rb


@pytest.mark.parametrize("executor", ["serial", "processes", "dask"])
def test_fail_once_is_retried(
    executor: str, tmp_path: Path, serial_results: list[Any], request: pytest.FixtureRequest
) -> None:
    kwargs: dict[str, Any] = {"executor": executor}
    if executor == "dask":
        kwargs["scheduler"] = request.getfixturevalue("dask_address")
    elif executor == "processes":
        kwargs["workers"] = 2
    payload = experiment_payload(N_TASKS, N_RUNS, marker_dir=str(tmp_path))
    got = by_key(run_all(flaky_run, payload, SPECS, execution=Execution(**kwargs), retries=1))
    assert got == serial_results
    # every run did fail once: its marker was made by the failed first attempt
    assert sorted(p.name for p in tmp_path.iterdir()) == sorted(s.key for s in SPECS)


@pytest.mark.parametrize("executor", ["serial", "processes", "dask"])
def test_persistent_failure_names_the_run(executor: str, request: pytest.FixtureRequest) -> None:
    kwargs: dict[str, Any] = {"executor": executor}
    if executor == "dask":
        kwargs["scheduler"] = request.getfixturevalue("dask_address")
    bad = SPECS[3]
    payload = experiment_payload(N_TASKS, N_RUNS, bad=bad.key)
    with pytest.raises(RunFailedError, match=f"run {bad.key} failed after 2 attempt") as info:
        list(run_all(broken_run, payload, SPECS, execution=Execution(**kwargs), retries=1))
    assert info.value.spec == bad
    assert "bad input" in str(info.value)


def test_no_retries_means_one_attempt(tmp_path: Path) -> None:
    payload = experiment_payload(N_TASKS, N_RUNS, marker_dir=str(tmp_path))
    with pytest.raises(RunFailedError, match="after 1 attempt"):
        list(run_all(flaky_run, payload, SPECS, execution=Execution("serial"), retries=0))


def test_dead_worker_process_is_replaced(tmp_path: Path, serial_results: list[Any]) -> None:
    victim = SPECS[1]
    payload = experiment_payload(N_TASKS, N_RUNS, marker_dir=str(tmp_path), victim=victim.key)
    two = Execution("processes", 2)
    got = by_key(run_all(dying_run, payload, SPECS, execution=two, retries=2))
    assert got == serial_results
    assert (tmp_path / victim.key).exists()


@pytest.mark.parametrize("broken_at", [0, 1])
def test_a_pool_found_broken_while_handing_over_runs_is_replaced(
    monkeypatch: pytest.MonkeyPatch, serial_results: list[Any], broken_at: int
) -> None:
    """A worker can die between the wait that saw its run fail and the next hand-over: the pool
    then refuses the hand-over itself (BrokenProcessPool from ``submit``), with runs still in
    flight (``broken_at`` 1) or none (0). The run not handed over is made, once, in a new pool."""
    from concurrent.futures import ProcessPoolExecutor
    from concurrent.futures.process import BrokenProcessPool

    from subsymbolic.experiment import executors

    pools: list[int] = []

    class FirstPoolBreaks(ProcessPoolExecutor):
        def __init__(self, *args: Any, **kwargs: Any) -> None:
            super().__init__(*args, **kwargs)
            self.index = len(pools)
            pools.append(0)

        def submit(self, *args: Any, **kwargs: Any) -> Any:
            pools[self.index] += 1
            if self.index == 0 and pools[0] == broken_at + 1:
                raise BrokenProcessPool("a child process terminated abruptly")
            return super().submit(*args, **kwargs)

    monkeypatch.setattr(executors, "ProcessPoolExecutor", FirstPoolBreaks)
    payload = experiment_payload(N_TASKS, N_RUNS)
    got = by_key(run_all(fake_run, payload, SPECS, execution=Execution("processes", 2)))
    assert got == serial_results
    assert len(pools) == (2 if broken_at == 0 else 1)  # with runs in flight: the same pool goes on


def test_non_dict_result_is_a_failure() -> None:
    with pytest.raises(RunFailedError, match="not dict"):
        list(run_all(not_a_dict_run, {}, SPECS[:1], execution=Execution("processes"), retries=0))


def test_progress_and_early_close() -> None:
    calls: list[tuple[int, int]] = []
    payload = experiment_payload(N_TASKS, N_RUNS)
    list(
        run_all(
            fake_run,
            payload,
            SPECS,
            execution=Execution("serial"),
            progress=lambda d, t: calls.append((d, t)),
        )
    )
    assert calls == [(i, len(SPECS)) for i in range(1, len(SPECS) + 1)]
    gen = run_all(fake_run, payload, SPECS, execution=Execution("processes", 2))
    first = next(gen)
    gen.close()  # cancels the rest and shuts the pool down
    assert first[0] in SPECS


def test_unpicklable_payload_refused() -> None:
    with pytest.raises(TypeError, match="payload cannot be pickled"):
        list(run_all(fake_run, {"f": lambda: 0}, SPECS, execution=Execution("processes")))


def test_empty_specs() -> None:
    assert list(run_all(fake_run, {}, [], execution=Execution("processes"))) == []


@pytest.mark.timeout(60)
def test_unreachable_scheduler_is_an_input_error() -> None:
    pytest.importorskip("distributed")
    with pytest.raises(InputError, match=r"cannot reach Dask scheduler at tcp://127\.0\.0\.1:1"):
        unreachable = Execution(scheduler="tcp://127.0.0.1:1")
        list(run_all(fake_run, {}, SPECS, execution=unreachable, timeout_s=1))


def test_missing_dask_is_an_input_error(monkeypatch: pytest.MonkeyPatch) -> None:
    monkeypatch.setitem(sys.modules, "distributed", None)
    with pytest.raises(InputError, match=r"pip install 'subsymbolic\[distributed\]'"):
        list(run_all(fake_run, {}, SPECS, execution=Execution("dask")))


@pytest.mark.parametrize(
    ("kwargs", "match"),
    [
        ({"executor": "threads"}, "unknown executor"),
        ({"executor": "serial", "scheduler": "tcp://x:1"}, "scheduler was given"),
        ({"workers": 0}, "workers"),
        ({"scheduler": "  "}, "empty"),
    ],
)
def test_bad_arguments(kwargs: dict[str, Any], match: str) -> None:
    """What a command's options reach (--executor, --workers, --scheduler): an InputError, from
    the Execution itself, before any run."""
    with pytest.raises(InputError, match=match) as info:
        Execution(**kwargs)
    assert info.value.path in ("--executor", "--workers", "--scheduler")


@pytest.mark.parametrize(
    ("kwargs", "match"), [({"retries": -1}, "retries"), ({"timeout_s": 0}, "timeout_s")]
)
def test_bad_programmatic_arguments(kwargs: dict[str, Any], match: str) -> None:
    """Arguments no command passes on are a programming error, naming no command-line flag."""
    with pytest.raises(ValueError, match=match) as info:
        run_all(fake_run, {}, SPECS, **kwargs)
    assert not isinstance(info.value, InputError)


def test_duplicate_specs_refused() -> None:
    with pytest.raises(ValueError, match="distinct"):
        run_all(fake_run, {}, [SPECS[0], SPECS[0]], execution=Execution("serial"))


def test_start_method_is_not_fork() -> None:
    assert worker_start_method() in ("forkserver", "spawn")


_IMPORT_RECORDER = '''
import os
from pathlib import Path

Path(os.environ["IMPORTS_DIR"], str(os.getpid())).touch()  # who imported this module


def run(payload, spec):
    return {"pid": os.getpid(), "parent": os.getppid()}
'''

_PRELOAD_SCRIPT = '''
import json, os, sys
from subsymbolic.experiment.executors import Execution, run_all
from subsymbolic.experiment.specs import experiment_specs
import recorder

pids = [r["pid"] for _, r in run_all(recorder.run, {"x": 1}, experiment_specs(2, 2, ("rbf",)),
                                     execution=Execution("processes", 2))]
print(json.dumps({"main": os.getpid(), "workers": sorted(set(pids))}))
'''


@pytest.mark.skipif(worker_start_method() != "forkserver", reason="a fork server's preload")
def test_workers_are_forked_with_the_run_function_module_imported(tmp_path: Path) -> None:
    """The fork server imports the run function's module once; the workers it forks have it
    and do not import it again."""
    import json
    import os
    import subprocess

    (tmp_path / "recorder.py").write_text(_IMPORT_RECORDER, encoding="utf-8")
    imports = tmp_path / "imports"
    imports.mkdir()
    env = dict(os.environ, IMPORTS_DIR=str(imports), PYTHONPATH=str(tmp_path))
    done = subprocess.run([sys.executable, "-c", _PRELOAD_SCRIPT], env=env, capture_output=True,
                          text=True, timeout=120, check=True)
    pids = json.loads(done.stdout)
    importers = {int(p.name) for p in imports.iterdir()}
    assert pids["main"] in importers
    assert not importers & set(pids["workers"])  # no worker imported it itself
    assert len(importers - {pids["main"]}) == 1  # the fork server did, once


def test_the_fork_server_module_unblocks_sigint_and_says_it_is_ready(tmp_path: Path) -> None:
    """Started with SIGINT blocked (so that Ctrl-C cannot interrupt its imports), the fork
    server ignores and unblocks it once its imports are done (its workers are forked with it
    ignored), dropping the Ctrl-C that came meanwhile, and then creates the file the parent
    waits for."""
    import os
    import subprocess

    script = (
        "import os, signal\n"
        "signal.pthread_sigmask(signal.SIG_BLOCK, {signal.SIGINT})\n"
        "os.kill(os.getpid(), signal.SIGINT)  # a Ctrl-C during the imports: pending\n"
        "import subsymbolic.experiment._forkserver\n"
        "print(signal.SIGINT in signal.pthread_sigmask(signal.SIG_BLOCK, set()),\n"
        "      signal.getsignal(signal.SIGINT) is signal.SIG_IGN,\n"
        f"      {FORKSERVER_ENV!r} in os.environ)\n"
    )
    ready = tmp_path / "ready"
    env = dict(os.environ, **{FORKSERVER_ENV: str(ready)})
    if not hasattr(__import__("signal"), "pthread_sigmask"):
        pytest.skip("no signal masks here")
    done = subprocess.run([sys.executable, "-c", script], env=env, capture_output=True,
                          text=True, timeout=120)
    assert done.returncode == 0, done.stderr
    assert done.stdout.split() == ["False", "True", "False"]
    assert "Traceback" not in done.stderr
    assert ready.exists()


def test_the_fork_server_module_changes_nothing_outside_a_fork_server() -> None:
    """Imported in a process that is not a fork server being started, the start-up module
    leaves the excepthook, SIGINT and the signal mask as they were."""
    import os
    import subprocess

    script = (
        "import signal, sys\n"
        "hook, handler = sys.excepthook, signal.getsignal(signal.SIGINT)\n"
        "import subsymbolic.experiment._forkserver\n"
        "print(sys.excepthook is hook, signal.getsignal(signal.SIGINT) is handler)\n"
    )
    env = {k: v for k, v in os.environ.items() if k != FORKSERVER_ENV}
    done = subprocess.run([sys.executable, "-c", script], env=env, capture_output=True,
                          text=True, timeout=120)
    assert done.returncode == 0, done.stderr
    assert done.stdout.split() == ["True", "True"]
