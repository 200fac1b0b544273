"""Benchmark: the whole ``subsymbolic reproduce`` on the paper's defaults, cold and warm.

Every job runs the command line in a fresh subprocess (``python -m subsymbolic ...``) in a fresh
temporary run directory, so imports, Numba cache loads and worker start-up are all counted:

* **cold** -- ``reproduce`` with ``NUMBA_CACHE_DIR`` set to a new, empty directory: every Numba
  kernel is compiled (in the main process and in the worker processes) and written to that cache.
  Python's own byte-code caches and the operating system's file cache are *not* emptied.
* **warm** -- ``reproduce`` again, in another fresh run directory, reusing that Numba cache.
* **serial / 1 / 2 workers** -- the experiment phase alone (``subsymbolic experiment DIR
  --executor serial``, ``--workers 1``, ``--workers 2``) on copies of the warm run directory with
  ``results.sqlite`` removed: runs per second from the experiment phase's own clock
  (``timings.json``, so start-up and model loading are left out, worker start-up is not), the
  best of ``--repeats`` tries each.

For each job: the wall clock of the subprocess, each phase's seconds and share of it (from the run
directory's ``timings.json``: ``explore_s``, ``train_s``, ``sweep_s``, ``experiment_s``,
``report_s``; "other" is the rest: start-up, imports, drawing tasks, writing files), simulated
robot-seconds per wall-second (``sim_time_s / experiment_s`` and over the whole job), and the peak
resident memory of the whole process tree (the main process plus every descendant -- the
forkserver and the workers -- summed, sampled every 50 ms with psutil). Summed RSS counts pages
shared between processes (the Python, NumPy, LLVM libraries) once per process, so it is an upper
bound; the summed PSS (each shared page divided among its sharers, sampled every 200 ms) is shown
beside it as the better estimate of what the job really occupies. The target is checked on RSS.

Targets: one exploration (``--seeds 1``): cold ``reproduce`` at most 20 s and warm at most 12 s
on the project's 2-core machine (issue 13; it was 60 s); the default five explorations: cold at
most 60 s, warm at most 45 s, each exploration beyond the first at most 6 s warm (issue 19). When
ours makes more than one exploration, a warm ``reproduce --seeds 1`` of ours runs too (after the
warm run of the earlier tree, before ours), and the extra explorations' cost is
``(warm - warm --seeds 1) / (explorations - 1)``. Also: the report phase at most 3 s, at least
1000 simulated robot-seconds per wall-second in the experiment phase, peak memory of the tree
under 1 GiB. With ``--base`` an earlier tree that makes one exploration, ours with one
exploration must be no slower than it (warm; and cold when ours runs ``--seeds 1``): checked
strictly, so the machine's noise can fail it -- run the benchmark more than once. The header
names the CPU: the machine's speed differs between sessions, so compare figures only within one
run of the benchmark, or across runs on the same CPU.

With ``--base DIR`` (a checkout of an earlier commit, e.g. ``/tmp/base``) the same cold and warm
jobs run the earlier code too (``PYTHONPATH=DIR/src``, its own Numba cache), interleaved with
ours (earlier cold, ours cold, earlier warm, ours warm) so both see the same load, and a table
shows both side by side per phase with the load average at the start of each job. Byte-code for
both trees is written first (``compileall``, next to the sources, as ``pip install`` does), and
the jobs run without ``PYTHONDONTWRITEBYTECODE``, so no job compiles the package from source.

With ``--load N``, N busy processes (each a CPU-bound Python loop: another user's job) run for
the benchmark's whole duration, so every job is timed on a busy machine; they are stopped on
every way out (an error, Ctrl-C, and -- each watches its parent -- a killed benchmark).
``--seeds N`` passes ``--seeds N`` to our tree's ``reproduce`` (explorations; it defaults to
5): ``--seeds 1`` runs the single exploration that earlier trees without the option run.

Usage::

    python benchmarks/bench_reproduce.py [--quick] [--no-sweep] [--repeats 3] [--json out.json]
    python benchmarks/bench_reproduce.py --base /tmp/base --no-scaling --seeds 1 [--load 1]

``--quick`` times ``reproduce --quick`` (a small smoke configuration): a check that the benchmark
works, not a measurement against the targets, which are for the paper's defaults.
"""

from __future__ import annotations

import argparse
import os
import platform
import shutil
import subprocess
import sys
import tempfile
import threading
import time
from dataclasses import asdict, dataclass, field
from pathlib import Path
from typing import Any

import psutil

from subsymbolic.io import atomic_write_json, load_json

TARGET_COLD_S = 20.0
TARGET_WARM_S = 12.0
TARGET_REPORT_S = 3.0
TARGET_SIM_RATE = 1000.0
TARGET_PEAK_BYTES = 1 << 30
#: Issue 19's targets for the default five explorations (the root's protocol and 4 more)
TARGET_FIVE_COLD_S = 60.0
TARGET_FIVE_WARM_S = 45.0
#: ... and for each exploration beyond the first, warm (against ``--seeds 1`` in the same run)
TARGET_EXTRA_WARM_S = 6.0
SAMPLE_INTERVAL_S = 0.05
PHASES: tuple[str, ...] = ("explore_s", "train_s", "sweep_s", "experiment_s", "report_s")
MIB = float(1 << 20)


class TreeMemorySampler(threading.Thread):
    """Sample the summed RSS of a process and all its descendants until stopped.

    Parameters
    ----------
    pid
        The root process.
    interval_s
        Seconds between samples.
    pss_every
        Also sum the proportional set size (PSS: shared pages divided among the processes that
        share them; slower to read, Linux only) every this many samples.

    Examples
    --------
    >>> sampler = TreeMemorySampler(os.getpid(), 0.01)
    >>> sampler.start(); time.sleep(0.05); sampler.stop()
    >>> sampler.peak_bytes > 0
    True
    """

    def __init__(self, pid: int, interval_s: float = SAMPLE_INTERVAL_S, pss_every: int = 4) -> None:
        super().__init__(daemon=True)
        self.pid = pid
        self.interval_s = interval_s
        self.pss_every = pss_every
        self.peak_bytes = 0
        self.peak_pss_bytes = 0
        self.peak_processes = 0
        self.samples = 0
        self._done = threading.Event()

    def sample(self, with_pss: bool = False) -> None:
        """Take one sample (processes that end meanwhile are skipped)."""
        try:
            root = psutil.Process(self.pid)
            procs = [root, *root.children(recursive=True)]
        except psutil.Error:
            return
        total = pss = alive = 0
        for proc in procs:
            try:
                if with_pss:
                    info = proc.memory_full_info()
                    pss += getattr(info, "pss", info.rss)
                else:
                    info = proc.memory_info()
                total += info.rss
                alive += 1
            except psutil.Error:
                continue
        self.samples += 1
        self.peak_bytes = max(self.peak_bytes, total)
        self.peak_pss_bytes = max(self.peak_pss_bytes, pss)
        self.peak_processes = max(self.peak_processes, alive)

    def run(self) -> None:
        while not self._done.is_set():
            self.sample(with_pss=self.pss_every > 0 and self.samples % self.pss_every == 0)
            self._done.wait(self.interval_s)

    def stop(self) -> None:
        """Stop sampling and wait for the thread."""
        self._done.set()
        self.join()


@dataclass
class Job:
    """One command-line job: its wall clock, peak memory and the run directory's timings."""

    name: str
    command: list[str]
    run_dir: str
    wall_s: float
    returncode: int
    peak_rss_bytes: int
    peak_pss_bytes: int
    peak_processes: int
    samples: int
    timings: dict[str, Any] = field(default_factory=dict)
    cpu_s: float | None = None

    @property
    def ok(self) -> bool:
        return self.returncode == 0

    def phases(self) -> dict[str, float]:
        """Seconds per phase, plus ``other_s`` (the wall clock not in any phase)."""
        out = {p: float(self.timings[p]) for p in PHASES if p in self.timings}
        out["other_s"] = max(self.wall_s - sum(out.values()), 0.0)
        return out

    def summary(self) -> dict[str, Any]:
        """The job's figures as plain JSON-able values."""
        phases = self.phases()
        sim = float(self.timings.get("sim_time_s", 0.0))
        exp_s = float(self.timings.get("experiment_s", 0.0))
        data = asdict(self)
        data.update(
            phases=phases,
            shares={k: v / self.wall_s for k, v in phases.items()} if self.wall_s > 0 else {},
            runs=int(self.timings.get("runs", 0)),
            sim_time_s=sim,
            sim_rate_experiment=sim / exp_s if exp_s > 0 else None,
            sim_rate_job=sim / self.wall_s if self.wall_s > 0 else None,
            peak_rss_mib=self.peak_rss_bytes / MIB,
            peak_pss_mib=self.peak_pss_bytes / MIB,
        )
        return data


def run_cli(
    name: str,
    cli_args: list[str],
    run_dir: Path,
    cache_dir: Path,
    log_path: Path,
    timeout_s: float,
    env_extra: dict[str, str] | None = None,
) -> Job:
    """Run ``python -m subsymbolic *cli_args`` in a subprocess, sampling its tree's memory.

    The output goes to ``log_path``; ``NUMBA_CACHE_DIR`` is ``cache_dir``; ``env_extra`` is
    added to the environment (``PYTHONPATH`` of an earlier checkout).
    """
    env = {**_job_env(), "NUMBA_CACHE_DIR": str(cache_dir), "COLUMNS": "120",
           **(env_extra or {})}
    command = [sys.executable, "-m", "subsymbolic", *cli_args]
    import resource

    before = resource.getrusage(resource.RUSAGE_CHILDREN)
    with log_path.open("wb") as log:
        t0 = time.perf_counter()
        proc = subprocess.Popen(command, stdout=log, stderr=subprocess.STDOUT, env=env)
        sampler = TreeMemorySampler(proc.pid)
        sampler.start()
        try:
            returncode = proc.wait(timeout=timeout_s)
        except subprocess.TimeoutExpired:
            _kill_tree(proc.pid)
            returncode = proc.wait()
        wall_s = time.perf_counter() - t0
        sampler.stop()
    after = resource.getrusage(resource.RUSAGE_CHILDREN)
    # CPU seconds of the job and of every descendant that was waited for (workers, renderers):
    # far less moved by other load on a shared machine than the wall clock
    cpu_s = (after.ru_utime - before.ru_utime) + (after.ru_stime - before.ru_stime)
    timings_path = run_dir / "timings.json"
    timings = load_json(timings_path) if timings_path.exists() else {}
    return Job(
        name=name,
        command=["python", "-m", "subsymbolic", *cli_args],
        run_dir=str(run_dir),
        wall_s=wall_s,
        returncode=returncode,
        peak_rss_bytes=sampler.peak_bytes,
        peak_pss_bytes=sampler.peak_pss_bytes,
        peak_processes=sampler.peak_processes,
        samples=sampler.samples,
        timings=dict(timings) if isinstance(timings, dict) else {},
        cpu_s=cpu_s,
    )


def _job_env() -> dict[str, str]:
    """The environment of a job: ours, but Python writes and reads byte-code caches as it
    does on a user's machine (a container may set ``PYTHONDONTWRITEBYTECODE``, which would make
    every job compile every module of the package from source)."""
    env = dict(os.environ)
    env.pop("PYTHONDONTWRITEBYTECODE", None)
    env.pop("PYTHONPYCACHEPREFIX", None)
    return env


def _kill_tree(pid: int) -> None:
    """Kill a job that ran past its time limit, and everything it started."""
    try:
        root = psutil.Process(pid)
        procs = [*root.children(recursive=True), root]
    except psutil.Error:
        return
    for proc in procs:
        try:
            proc.kill()
        except psutil.Error:
            continue


def _fail(job: Job, log_path: Path) -> None:
    tail = log_path.read_text(encoding="utf-8", errors="replace").splitlines()[-25:]
    print(f"{job.name} failed (exit {job.returncode}); the last lines of its output:")
    print("\n".join("    " + line for line in tail))


def prepare_copy(source: Path, target: Path) -> Path:
    """Copy a finished run directory without its results store (ready to run the experiment)."""
    shutil.copytree(source, target)
    for name in ("results.sqlite", "results.sqlite-wal", "results.sqlite-shm", "experiment.lock"):
        (target / name).unlink(missing_ok=True)
    return target


def scaling_job(
    source: Path, workers: str, work: Path, cache_dir: Path, timeout_s: float, repeats: int = 3
) -> dict[str, Any]:
    """Runs per second of the experiment phase alone, the best of ``repeats`` tries.

    ``workers`` is ``"serial"`` (``--executor serial``: every run in the main process) or a
    number of local worker processes (``--workers N``). Each try runs on a fresh copy of
    ``source`` without its results store; the fastest try is kept (other processes on a shared
    machine only ever add time), every try's seconds are recorded.
    """
    extra = ["--executor", "serial"] if workers == "serial" else ["--workers", workers]
    tries: list[float] = []
    best: dict[str, Any] = {}
    for k in range(repeats):
        copy = prepare_copy(source, work / f"workers_{workers}_{k}")
        before = float(load_json(copy / "timings.json").get("experiment_s", 0.0))
        log = work / f"workers_{workers}_{k}.log"
        job = run_cli(
            f"experiment {' '.join(extra)}",
            ["experiment", str(copy), "--config", str(copy / "config.toml"), *extra],
            copy,
            cache_dir,
            log,
            timeout_s,
        )
        if not job.ok:
            _fail(job, log)
            return {"workers": workers, "ok": False, "returncode": job.returncode}
        exp_s = float(job.timings.get("experiment_s", 0.0)) - before
        tries.append(exp_s)
        if exp_s == min(tries):
            runs = int(job.timings.get("runs", 0))
            sim = float(job.timings.get("sim_time_s", 0.0))
            best = {
                "runs": runs,
                "experiment_s": exp_s,
                "runs_per_s": runs / exp_s if exp_s > 0 else None,
                "sim_rate_experiment": sim / exp_s if exp_s > 0 else None,
                "wall_s": job.wall_s,
                "peak_rss_bytes": job.peak_rss_bytes,
                "peak_rss_mib": job.peak_rss_bytes / MIB,
            }
        shutil.rmtree(copy)
    return {"workers": workers, "ok": True, **best, "tries_experiment_s": tries}


#: The code of a busy process: a CPU-bound loop that ends by itself once its parent is gone.
_BUSY_LOOP = """
import os
parent = os.getppid()
while os.getppid() == parent:
    for _ in range(200_000):
        pass
"""


class BusyLoad:
    """``n`` CPU-bound processes running while the block runs (another user's jobs).

    They are killed when the block ends, however it ends; each also ends by itself once the
    process that started it is gone (a benchmark killed with SIGKILL leaves none behind).

    Examples
    --------
    >>> with BusyLoad(1) as load:
    ...     len(load.processes)
    1
    >>> all(p.poll() is not None for p in load.processes)
    True
    """

    def __init__(self, n: int) -> None:
        self.n = n
        self.processes: list[subprocess.Popen[bytes]] = []

    def __enter__(self) -> BusyLoad:
        try:
            for _ in range(self.n):
                self.processes.append(subprocess.Popen([sys.executable, "-c", _BUSY_LOOP]))
        except BaseException:
            self.stop()
            raise
        return self

    def __exit__(self, *exc: object) -> None:
        self.stop()

    def stop(self) -> None:
        """Kill and reap every busy process (those ended already are only reaped)."""
        for proc in self.processes:
            if proc.poll() is None:
                proc.kill()
        for proc in self.processes:
            proc.wait()


def explorations_in(run_dir: Path) -> int:
    """How many explorations a ``reproduce`` run directory holds: the root's and, where its
    ``explorations/study.json`` exists (trees with ``--seeds``), one per cell of that study."""
    study = run_dir / "explorations" / "study.json"
    if not study.is_file():
        return 1
    cells = load_json(study).get("cells", {})
    return 1 + (len(cells) if isinstance(cells, dict) else 0)


def cpu_model() -> str:
    """The CPU's name as ``/proc/cpuinfo`` gives it (with its family and model numbers), or
    :func:`platform.processor` elsewhere."""
    try:
        text = Path("/proc/cpuinfo").read_text(encoding="utf-8", errors="replace")
    except OSError:
        return platform.processor() or "unknown CPU"
    fields: dict[str, str] = {}
    for line in text.splitlines():
        key, sep, value = line.partition(":")
        if not sep:
            if fields:
                break  # the first processor's block is enough
            continue
        fields.setdefault(key.strip(), value.strip())
    name = fields.get("model name", platform.processor() or "unknown CPU")
    if "cpu family" in fields and "model" in fields:
        name += f" (family {fields['cpu family']}, model {fields['model']})"
    return name


def _fmt(value: float | None, spec: str) -> str:
    return "n/a" if value is None else format(value, spec)


def _verdict(ok: bool | None) -> str:
    return "n/a" if ok is None else ("pass" if ok else "FAIL")


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument(
        "--quick",
        action="store_true",
        help="time `reproduce --quick` (a smoke check, not against the targets)",
    )
    parser.add_argument("--no-sweep", action="store_true", help="pass --no-sweep (no Fig. 6)")
    parser.add_argument(
        "--timeout",
        type=float,
        default=1800.0,
        help="seconds allowed to each job before it is killed",
    )
    parser.add_argument(
        "--repeats",
        type=int,
        default=3,
        help="tries of each experiment-phase job (serial, 1 and 2 workers); the fastest is kept",
    )
    parser.add_argument("--json", type=Path, default=None, help="also write the figures here")
    parser.add_argument("--base", type=Path, default=None,
                        help="a checkout of an earlier commit: time its reproduce beside ours")
    parser.add_argument("--no-scaling", action="store_true",
                        help="skip the experiment-phase jobs (serial, 1 and 2 workers)")
    parser.add_argument("--load", type=int, default=0, metavar="N",
                        help="run N busy processes (CPU-bound loops) for the whole benchmark")
    parser.add_argument("--seeds", type=int, default=None, metavar="N",
                        help="pass --seeds N to our reproduce (explorations; earlier trees "
                        "without the option run one)")
    args = parser.parse_args(argv)
    if args.timeout <= 0 or args.repeats < 1:
        parser.error("--timeout must be positive and --repeats at least 1")
    if args.load < 0 or (args.seeds is not None and args.seeds < 1):
        parser.error("--load must be at least 0 and --seeds at least 1")
    if args.base is not None and not (args.base / "src" / "subsymbolic").is_dir():
        parser.error(f"--base {args.base}: no src/subsymbolic there")
    with BusyLoad(args.load):
        return _bench(args)


def _bench(args: argparse.Namespace) -> int:
    """The benchmark proper (``main``'s, inside its busy load)."""

    load_start = os.getloadavg()
    mode = "quick" if args.quick else "paper"
    extra = (["--quick"] if args.quick else []) + (["--no-sweep"] if args.no_sweep else [])
    ours_extra = [] if args.seeds is None else ["--seeds", str(args.seeds)]
    print(
        f"reproduce ({mode} configuration{', no sweep' if args.no_sweep else ''}"
        f"{'' if args.seeds is None else f'; ours with --seeds {args.seeds}'}); "
        f"{os.cpu_count()} CPUs ({cpu_model()}), {args.load} busy process(es) beside it, "
        f"load average {load_start[0]:.2f} {load_start[1]:.2f} {load_start[2]:.2f}"
    )

    with tempfile.TemporaryDirectory(prefix="bench_reproduce_") as tmp:
        work = Path(tmp)
        cache = work / "numba_cache"
        cache.mkdir()
        jobs: dict[str, Job] = {}
        base_jobs: dict[str, Job] = {}
        loads: dict[str, float] = {}
        trees: list[tuple[str, dict[str, str] | None]] = [("ours", None)]
        ours_src = Path(str(__import__("subsymbolic").__file__)).resolve().parents[1]
        sources = [ours_src]
        if args.base is not None:
            trees = [("base", {"PYTHONPATH": str(args.base.resolve() / "src")}), ("ours", None)]
            sources.append(args.base.resolve() / "src")
        for src in sources:  # byte-code of both trees, as an installed package has it
            subprocess.run([sys.executable, "-m", "compileall", "-q", str(src)], check=False,
                           env=_job_env(), stdout=subprocess.DEVNULL)
        plan = [(name, tree, env) for name in ("cold", "warm") for tree, env in trees]
        while plan:
            name, tree, env_extra = plan.pop(0)
            if (name, tree) == ("warm", "ours") and explorations_in(
                Path(jobs["cold"].run_dir)
            ) > 1 and "warm1" not in jobs:
                # ours with one exploration, warm: the cost of the others is the difference
                plan[:0] = [("warm1", tree, env_extra), (name, tree, env_extra)]
                continue
            run_dir = work / f"run_{tree}_{name}"
            log = work / f"{tree}_{name}.log"
            tree_cache = cache if tree == "ours" else work / "numba_cache_base"
            tree_cache.mkdir(exist_ok=True)
            loads[f"{tree}_{name}"] = os.getloadavg()[0]
            label = "warm --seeds 1" if name == "warm1" else name
            print(f"  {label} reproduce ({tree}), load average {os.getloadavg()[0]:.2f} ...",
                  flush=True)
            tree_args = (["--seeds", "1"] if name == "warm1" else ours_extra) if tree == "ours" \
                else []
            job = run_cli(
                f"reproduce ({label}, {tree})",
                ["reproduce", "--out", str(run_dir), *extra, *tree_args],
                run_dir,
                tree_cache,
                log,
                args.timeout,
                env_extra,
            )
            if not job.ok:
                _fail(job, log)
                return 1
            (jobs if tree == "ours" else base_jobs)[name] = job
        n_ours = explorations_in(Path(jobs["cold"].run_dir))
        n_base = explorations_in(Path(base_jobs["cold"].run_dir)) if base_jobs else None
        scaling: dict[str, dict[str, Any]] = {}
        for workers in () if args.no_scaling else ("serial", "1", "2"):
            print(
                f"  experiment phase alone, {workers} worker(s), best of {args.repeats} ...",
                flush=True,
            )
            scaling[workers] = scaling_job(
                Path(jobs["warm"].run_dir), workers, work, cache, args.timeout, args.repeats
            )
    load_end = os.getloadavg()

    cold, warm = jobs["cold"].summary(), jobs["warm"].summary()
    serial, one, two = (scaling.get(k, {}) for k in ("serial", "1", "2"))
    speedup = (
        two["runs_per_s"] / one["runs_per_s"]
        if one.get("runs_per_s") and two.get("runs_per_s")
        else None
    )
    peak = max(cold["peak_rss_bytes"], warm["peak_rss_bytes"])
    # the wall-clock targets for ours' number of explorations (none for other numbers)
    target_cold, target_warm = {1: (TARGET_COLD_S, TARGET_WARM_S),
                                5: (TARGET_FIVE_COLD_S, TARGET_FIVE_WARM_S)}.get(
                                    n_ours, (None, None))
    warm1 = jobs["warm1"].summary() if "warm1" in jobs else (warm if n_ours == 1 else None)
    extra_s = (
        (warm["wall_s"] - warm1["wall_s"]) / (n_ours - 1)
        if warm1 is not None and n_ours > 1
        else None
    )
    bases = (base_jobs["cold"].summary(), base_jobs["warm"].summary()) if base_jobs else None
    cold_key = "cold_s" if target_cold is None else f"cold_s<={target_cold:g}"
    warm_key = "warm_s" if target_warm is None else f"warm_s<={target_warm:g}"
    checks: dict[str, bool | None] = {
        cold_key: None if target_cold is None else cold["wall_s"] <= target_cold,
        warm_key: None if target_warm is None else warm["wall_s"] <= target_warm,
        f"extra_exploration_warm_s<={TARGET_EXTRA_WARM_S:g}": None if extra_s is None
        else extra_s <= TARGET_EXTRA_WARM_S,
        "one_exploration_warm_s<=base": None
        if bases is None or n_base != 1 or warm1 is None
        else warm1["wall_s"] <= bases[1]["wall_s"],
        "one_exploration_cold_s<=base": None
        if bases is None or n_base != 1 or n_ours != 1
        else cold["wall_s"] <= bases[0]["wall_s"],
        "report_s<=3": None
        if "report_s" not in warm["phases"]
        else warm["phases"]["report_s"] <= TARGET_REPORT_S,
        "sim_rate_cold>=1000": None
        if cold["sim_rate_experiment"] is None
        else cold["sim_rate_experiment"] >= TARGET_SIM_RATE,
        "sim_rate_warm>=1000": None
        if warm["sim_rate_experiment"] is None
        else warm["sim_rate_experiment"] >= TARGET_SIM_RATE,
        "peak_rss<1GiB": peak < TARGET_PEAK_BYTES,
    }

    print(
        f"\nruns: {cold['runs']}, simulated robot time {cold['sim_time_s']:.0f} s; "
        f"load average at the end {load_end[0]:.2f} {load_end[1]:.2f} {load_end[2]:.2f}"
    )
    if args.quick:
        print(
            "(quick configuration: the targets are for the paper's defaults; shown for "
            "reference only)"
        )
    cores = len(os.sched_getaffinity(0)) if hasattr(os, "sched_getaffinity") else os.cpu_count()
    cores = max(int(cores or 1), 1)
    n_label = f"{n_ours} exploration{'s' if n_ours != 1 else ''}"
    rows: list[tuple[str, str, str, str]] = [
        (
            f"reproduce cold (empty Numba cache), {n_label}, s",
            f"{cold['wall_s']:.1f}",
            "-" if target_cold is None else f"<= {target_cold:g}",
            _verdict(checks[cold_key]),
        ),
        (
            f"reproduce warm (Numba cache filled), {n_label}, s",
            f"{warm['wall_s']:.1f}",
            "-" if target_warm is None else f"<= {target_warm:g}",
            _verdict(checks[warm_key]),
        ),
    ]
    if "warm1" in jobs and warm1 is not None:
        rows += [
            ("reproduce warm --seeds 1 (1 exploration), s", f"{warm1['wall_s']:.1f}", "-",
             "info"),
            (
                "  each exploration beyond the first (warm), s",
                _fmt(extra_s, ".1f"),
                f"<= {TARGET_EXTRA_WARM_S:g}",
                _verdict(checks[f"extra_exploration_warm_s<={TARGET_EXTRA_WARM_S:g}"]),
            ),
        ]
    if bases is not None and n_base == 1 and warm1 is not None:
        rows.append((
            "1 exploration warm, ours / base",
            f"{warm1['wall_s'] / bases[1]['wall_s']:.2f}",
            "<= 1",
            _verdict(checks["one_exploration_warm_s<=base"]),
        ))
        if n_ours == 1:
            rows.append((
                "1 exploration cold, ours / base",
                f"{cold['wall_s'] / bases[0]['wall_s']:.2f}",
                "<= 1",
                _verdict(checks["one_exploration_cold_s<=base"]),
            ))
    rows += [
        (
            "report phase (warm), s",
            _fmt(warm["phases"].get("report_s"), ".1f"),
            f"<= {TARGET_REPORT_S:g}",
            _verdict(checks["report_s<=3"]),
        ),
        (
            "sim robot-s / wall-s, experiment phase (cold)",
            _fmt(cold["sim_rate_experiment"], ".0f"),
            f">= {TARGET_SIM_RATE:g}",
            _verdict(checks["sim_rate_cold>=1000"]),
        ),
        (
            "sim robot-s / wall-s, experiment phase (warm)",
            _fmt(warm["sim_rate_experiment"], ".0f"),
            f">= {TARGET_SIM_RATE:g}",
            _verdict(checks["sim_rate_warm>=1000"]),
        ),
        ("CPU of the process tree (cold), s", _fmt(cold["cpu_s"], ".1f"), "-", "info"),
        ("CPU of the process tree (warm), s", _fmt(warm["cpu_s"], ".1f"), "-", "info"),
        (
            f"  warm CPU / {cores} cores: the wall floor, s",
            _fmt(None if warm["cpu_s"] is None else warm["cpu_s"] / cores, ".1f"),
            "-",
            "info",
        ),
        ("sim robot-s / wall-s, whole job (cold)", _fmt(cold["sim_rate_job"], ".0f"), "-", "info"),
        ("sim robot-s / wall-s, whole job (warm)", _fmt(warm["sim_rate_job"], ".0f"), "-", "info"),
        (
            "peak RSS of the process tree (cold), MiB",
            f"{cold['peak_rss_mib']:.0f}",
            f"< {TARGET_PEAK_BYTES / MIB:.0f}",
            _verdict(cold["peak_rss_bytes"] < TARGET_PEAK_BYTES),
        ),
        (
            "peak RSS of the process tree (warm), MiB",
            f"{warm['peak_rss_mib']:.0f}",
            f"< {TARGET_PEAK_BYTES / MIB:.0f}",
            _verdict(warm["peak_rss_bytes"] < TARGET_PEAK_BYTES),
        ),
        ("peak PSS of the process tree (cold), MiB", f"{cold['peak_pss_mib']:.0f}", "-", "info"),
        (
            "runs / s, experiment phase, serial (in-process)",
            _fmt(serial.get("runs_per_s"), ".1f"),
            "-",
            "info",
        ),
        ("runs / s, experiment phase, 1 worker", _fmt(one.get("runs_per_s"), ".1f"), "-", "info"),
        ("runs / s, experiment phase, 2 workers", _fmt(two.get("runs_per_s"), ".1f"), "-", "info"),
        ("  2 workers / 1 worker", _fmt(speedup, ".2f"), "-", "info"),
    ]
    width = max(len(r[0]) for r in rows) + 2
    print(f"\n{'figure':<{width}}{'value':>10}{'target':>10}{'status':>8}")
    for label, value, target, status in rows:
        print(f"{label:<{width}}{value:>10}{target:>10}{status:>8}")

    print(f"\n{'phase':<14}{'cold s':>9}{'share':>8}{'warm s':>9}{'share':>8}")
    for phase in (*PHASES, "other_s"):
        if phase not in cold["phases"] and phase not in warm["phases"]:
            continue
        c, w = cold["phases"].get(phase), warm["phases"].get(phase)
        cs, ws = cold["shares"].get(phase), warm["shares"].get(phase)
        print(
            f"{phase.removesuffix('_s'):<14}{_fmt(c, '9.1f')}{_fmt(cs, '8.0%')}"
            f"{_fmt(w, '9.1f')}{_fmt(ws, '8.0%')}"
        )
    dominant = max((p for p in cold["phases"] if p != "other_s"), key=cold["phases"].__getitem__)
    print(f"slowest phase (cold): {dominant.removesuffix('_s')}")
    base_summary: dict[str, Any] = {}
    if base_jobs:
        bc, bw = base_jobs["cold"].summary(), base_jobs["warm"].summary()
        base_summary = {"cold": bc, "warm": bw, "path": str(args.base), "explorations": n_base}
        print(f"\nside by side, the same run (earlier code: {args.base}, {n_base} "
              f"exploration{'s' if n_base != 1 else ''}; ours: {n_ours}); seconds")
        columns = [("base cold", bc, "base_cold"), ("ours cold", cold, "ours_cold"),
                   ("base warm", bw, "base_warm")]
        if "warm1" in jobs:
            columns.append(("ours warm1", jobs["warm1"].summary(), "ours_warm1"))
        columns.append(("ours warm", warm, "ours_warm"))
        print(f"{'phase':<14}" + "".join(f"{c[0]:>11}" for c in columns))
        for phase in (*PHASES, "other_s"):
            vals = [d["phases"].get(phase) for _, d, _ in columns]
            print(f"{phase.removesuffix('_s'):<14}" + "".join(_fmt(v, "11.1f") for v in vals))
        vals = [d["wall_s"] for _, d, _ in columns]
        print(f"{'total (wall)':<14}" + "".join(_fmt(v, "11.1f") for v in vals))
        vals = [d.get("cpu_s") for _, d, _ in columns]
        print(f"{'CPU (tree)':<14}" + "".join(_fmt(v, "11.1f") for v in vals))
        print(f"{'load at start':<14}" + "".join(
            _fmt(loads.get(k), "11.2f") for _, _, k in columns))
        if "warm1" in jobs:
            print("(ours warm1: ours with --seeds 1, warm)")
        print(f"speed-up: cold {bc['wall_s'] / cold['wall_s']:.2f}x, "
              f"warm {bw['wall_s'] / warm['wall_s']:.2f}x")

    failing = [k for k, v in checks.items() if v is False]
    print("targets: " + ("all met" if not failing else "MISSED: " + ", ".join(failing)))
    if args.json is not None:
        import numba
        import numpy as np

        atomic_write_json(
            args.json,
            {
                "benchmark": "reproduce",
                "mode": mode,
                "sweep": not args.no_sweep,
                "busy_processes": args.load,
                "seeds_ours": args.seeds,
                "explorations_ours": n_ours,
                "cold": cold,
                "warm": warm,
                "warm_one_exploration": jobs["warm1"].summary() if "warm1" in jobs else None,
                "extra_exploration_warm_s": extra_s,
                "base": base_summary,
                "load_average_at_job_start": loads,
                "workers": scaling,
                "speedup_2_over_1_workers": speedup,
                "peak_rss_bytes": peak,
                "slowest_phase": dominant,
                "targets": {
                    "cold_s": target_cold,
                    "warm_s": target_warm,
                    "extra_exploration_warm_s": TARGET_EXTRA_WARM_S,
                    "report_s": TARGET_REPORT_S,
                    "sim_rate_experiment": TARGET_SIM_RATE,
                    "peak_rss_bytes": TARGET_PEAK_BYTES,
                },
                "checks": checks,
                "cpu_count": os.cpu_count(),
                "load_average_start": list(load_start),
                "load_average_end": list(load_end),
                "python": sys.version.split()[0],
                "numpy": np.__version__,
                "numba": numba.__version__,
                "machine": platform.machine(),
                "cpu": cpu_model(),
            },
        )
        print(f"wrote {args.json}")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
