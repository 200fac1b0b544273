"""Soak: a long experiment (5,010 runs by default) on local worker processes, watching memory.

A small configuration (8x8 map, small RBF networks, 20 s of simulated time per run) keeps each run
short, so the experiment is many thousands of runs through the whole machinery: the executor, the
worker processes, the results store committing run by run. A background thread samples the
resident set size (RSS) of the process tree every ``--sample-s`` seconds: this process plus every
descendant (the worker processes, the forkserver, the resource tracker), via psutil. The
experiment's progress callback tags each sample with the number of runs done and takes one extra
sample as 10 % and 100 % of the runs are reached.

Printed and written to ``--json``:

* the peak RSS (main process, workers, and their sum) over the samples taken until 10 % of the
  runs were done, and until 100 % were done; then also with what follows the last run (the
  experiment reads every result back from the store for its timings, and stops the workers);
* their ratio (100 % / 10 %): memory that grows with the number of runs (a leak, results kept in
  memory) shows as a ratio well above 1;
* runs per second of the experiment phase (training is done before and not counted), and the load
  average before and after (the machine may be shared).

Usage::

    python benchmarks/soak.py [--tasks 5] [--runs-per-task 334] [--workers 2] [--json soak.json]
                              [--out RUN_DIR] [--sample-s 0.1] [--set section.key=value ...]

Without ``--out`` the run directory is a temporary one, removed at the end.
"""

from __future__ import annotations

import argparse
import os
import platform
import shutil
import sys
import tempfile
import threading
import time
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import psutil

from subsymbolic.config import load_config
from subsymbolic.experiment.executors import Execution
from subsymbolic.io import atomic_write_json
from subsymbolic.pipeline import RunDirectory

#: The soak's configuration: every phase small, runs short (20 s of simulated time).
SOAK_OVERRIDES: tuple[str, ...] = (
    "exploration.steps=500",
    "som.rows=8",
    "som.cols=8",
    "som.epochs=10",
    "som.learning_rate_step=0.1",
    "som.radius_start=4",
    "rbf.hidden_forward=12",
    "rbf.hidden_backward=12",
    "rbf.hidden_left=10",
    "rbf.hidden_right=10",
    "rbf.max_iterations=150",
    "experiment.time_limit_s=20",
)

MIB = 1024.0 * 1024.0


@dataclass(frozen=True)
class Sample:
    """One RSS reading of the process tree (bytes) and the runs done at that moment."""

    t_s: float
    done: int
    after_runs: bool
    main_bytes: int
    workers_bytes: int
    n_workers: int

    @property
    def total_bytes(self) -> int:
        return self.main_bytes + self.workers_bytes


def tree_rss(root: psutil.Process) -> tuple[int, int, int]:
    """RSS of ``root`` and the summed RSS and count of its live descendants (bytes).

    Examples
    --------
    >>> main, workers, n = tree_rss(psutil.Process())
    >>> main > 0 and workers >= 0 and n >= 0
    True
    """
    main = root.memory_info().rss
    workers = n = 0
    for child in root.children(recursive=True):
        try:
            workers += child.memory_info().rss
            n += 1
        except (psutil.NoSuchProcess, psutil.ZombieProcess, psutil.AccessDenied):
            continue
    return main, workers, n


class RssSampler:
    """Samples :func:`tree_rss` of this process in a background thread.

    Examples
    --------
    >>> with RssSampler(0.01) as sampler:
    ...     sampler.done = 3
    ...     sampler.sample_now()
    >>> sampler.samples[-1].done
    3
    """

    def __init__(self, interval_s: float) -> None:
        self.interval_s = interval_s
        self.done = 0
        self.after_runs = False
        self.samples: list[Sample] = []
        self._root = psutil.Process()
        self._lock = threading.Lock()
        self._stop = threading.Event()
        self._thread = threading.Thread(target=self._loop, name="rss-sampler", daemon=True)
        self._t0 = time.perf_counter()

    def sample_now(self) -> None:
        """Take one sample, tagged with the current ``done``."""
        main, workers, n = tree_rss(self._root)
        with self._lock:
            self.samples.append(
                Sample(time.perf_counter() - self._t0, self.done, self.after_runs, main, workers, n)
            )

    def _loop(self) -> None:
        while not self._stop.wait(self.interval_s):
            self.sample_now()

    def __enter__(self) -> RssSampler:
        self.sample_now()
        self._thread.start()
        return self

    def __exit__(self, *exc: object) -> None:
        self._stop.set()
        self._thread.join()
        self.sample_now()


def peaks(samples: list[Sample]) -> dict[str, float]:
    """Peak RSS in MiB of the main process, the workers and their sum over ``samples``.

    Examples
    --------
    >>> peaks([Sample(0.0, 0, False, 2 * 1024**2, 1024**2, 1)])["total_mib"]
    3.0
    """
    return {
        "main_mib": max(s.main_bytes for s in samples) / MIB,
        "workers_mib": max(s.workers_bytes for s in samples) / MIB,
        "total_mib": max(s.total_bytes for s in samples) / MIB,
        "max_worker_processes": max(s.n_workers for s in samples),
    }


def soak(
    run_dir: Path,
    tasks: int,
    runs_per_task: int,
    workers: int,
    sample_s: float,
    extra: list[str],
) -> dict[str, Any]:
    """Prepare (explore, train, draw tasks), then run the experiment while sampling RSS."""
    config = load_config(
        overrides=[
            *SOAK_OVERRIDES,
            f"experiment.tasks={tasks}",
            f"experiment.runs={runs_per_task}",
            *extra,
        ]
    )
    rd = RunDirectory(run_dir, config)
    t0 = time.perf_counter()
    rd.train()
    rd.tasks()
    prepare_s = time.perf_counter() - t0
    total = tasks * runs_per_task * len(config.experiment.planners)
    tenth = max(1, total // 10)
    load_before = os.getloadavg()
    with RssSampler(sample_s) as sampler:

        def progress(done: int, _total: int) -> None:
            sampler.done = done
            if done in (tenth, total):
                sampler.sample_now()
            if done == total:  # what follows reads every result back and stops the workers
                sampler.after_runs = True

        t0 = time.perf_counter()
        made = rd.experiment(execution=Execution("processes", workers), progress=progress)
        experiment_s = time.perf_counter() - t0
    load_after = os.getloadavg()
    stored = len(rd.results())
    if made != total or stored != total:
        raise RuntimeError(f"expected {total} new runs in the store, made {made}, {stored} stored")
    at_10 = peaks([s for s in sampler.samples if s.done <= tenth])
    at_100 = peaks([s for s in sampler.samples if not s.after_runs])
    with_read_back = peaks(sampler.samples)
    return {
        "runs": total,
        "tasks": tasks,
        "runs_per_task": runs_per_task,
        "planners": list(config.experiment.planners),
        "workers": workers,
        "executor": "processes",
        "time_limit_s": config.experiment.time_limit_s,
        "prepare_s": prepare_s,
        "experiment_s": experiment_s,
        "runs_per_s": total / experiment_s,
        "samples": len(sampler.samples),
        "sample_s": sample_s,
        "peak_rss_10pct": at_10,
        "peak_rss_100pct": at_100,
        "peak_rss_with_read_back": with_read_back,
        "ratio_total_100_over_10": at_100["total_mib"] / at_10["total_mib"],
        "ratio_main_100_over_10": at_100["main_mib"] / at_10["main_mib"],
        "ratio_workers_100_over_10": at_100["workers_mib"] / max(at_10["workers_mib"], 1e-9),
        "load_average_before": list(load_before),
        "load_average_after": list(load_after),
        "cpu_count": os.cpu_count(),
        "python": platform.python_version(),
        "platform": platform.platform(),
    }


def _report(r: dict[str, Any]) -> None:
    a, b = r["peak_rss_10pct"], r["peak_rss_100pct"]
    print(
        f"soak: {r['runs']} runs ({r['tasks']} tasks x {r['runs_per_task']} runs x "
        f"{len(r['planners'])} planners, {r['time_limit_s']:g} s simulated limit), "
        f"{r['workers']} worker processes; load average before "
        f"{r['load_average_before'][0]:.2f}, after {r['load_average_after'][0]:.2f} "
        f"on {r['cpu_count']} CPUs"
    )
    c = r["peak_rss_with_read_back"]
    for label, p in (("at 10 % of runs ", a), ("at 100 % of runs", b), ("incl. read-back ", c)):
        print(
            f"peak RSS {label}: {p['total_mib']:7.1f} MiB total "
            f"(main {p['main_mib']:.1f} MiB, descendants {p['workers_mib']:.1f} MiB "
            f"in {p['max_worker_processes']} processes: workers, forkserver, resource tracker)"
        )
    print(
        f"ratio 100 % / 10 %: total {r['ratio_total_100_over_10']:.3f}, "
        f"main {r['ratio_main_100_over_10']:.3f}, workers {r['ratio_workers_100_over_10']:.3f}"
    )
    print(
        f"throughput: {r['runs_per_s']:.1f} runs/s ({r['experiment_s']:.1f} s for the runs; "
        f"{r['prepare_s']:.1f} s to explore, train and draw tasks before; {r['samples']} samples)"
    )


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(
        description=__doc__.split("\n\n")[0], formatter_class=argparse.RawDescriptionHelpFormatter
    )
    parser.add_argument("--tasks", type=int, default=5, help="tasks (default 5)")
    parser.add_argument(
        "--runs-per-task", type=int, default=334, help="runs per task and planner (default 334)"
    )
    parser.add_argument("--workers", type=int, default=2, help="worker processes (default 2)")
    parser.add_argument("--sample-s", type=float, default=0.1, help="RSS sampling interval")
    parser.add_argument("--out", type=Path, help="run directory (default: a temporary one)")
    parser.add_argument("--json", type=Path, help="write the figures to this JSON file")
    parser.add_argument(
        "--set", dest="extra", action="append", default=[], help="extra config override"
    )
    args = parser.parse_args(argv)
    for name in ("tasks", "runs_per_task", "workers"):
        if getattr(args, name) < 1:
            parser.error(f"--{name.replace('_', '-')} must be at least 1")
    if not args.sample_s > 0:
        parser.error("--sample-s must be positive")
    if args.out is not None and args.out.exists():
        parser.error(f"{args.out} exists; the soak needs a new run directory")
    scratch = None
    if args.out is None:
        scratch = Path(tempfile.mkdtemp(prefix="subsymbolic-soak-"))
        args.out = scratch / "run"
    try:
        result = soak(
            args.out, args.tasks, args.runs_per_task, args.workers, args.sample_s, args.extra
        )
    finally:
        if scratch is not None:
            shutil.rmtree(scratch, ignore_errors=True)
    _report(result)
    if args.json is not None:
        atomic_write_json(args.json, result)
        print(f"figures written to {args.json}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
