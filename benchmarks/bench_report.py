"""Benchmark: the report phase alone (``subsymbolic report RUN_DIR``), first write and rewrite.

Each job runs the command line in a fresh subprocess (``python -m subsymbolic report COPY``) on a
fresh copy of a finished run directory without ``figures/``, ``report.md`` and ``report.html``, so
every figure is drawn (the first report of a run directory):

* **first** -- the report of the fresh copy: every figure drawn, every file written.
* **rewrite** -- ``report`` again on the same copy, nothing changed: only what changed is drawn
  (nothing), the rest is checked and kept.

For each job: the wall clock of the subprocess (start-up and imports included), the report phase
as the run directory records it (``report_s`` in ``timings.json``: what ``reproduce`` reports and
``bench_reproduce.py`` reads), the CPU seconds of the job and all its children (the forked
renderers included) and the 1-minute load average at its start.

With ``--base DIR`` (a checkout of an earlier commit, e.g. ``/tmp/base``) the same jobs run the
earlier code too (``PYTHONPATH=DIR/src``), interleaved with ours (earlier first, ours first, earlier
rewrite, ours rewrite, per repeat), so both see the same load. An earlier checkout may not read a
run directory made by this code (its configuration has fewer keys): ``--base-run`` names the run
directory it reads (by default the same). Byte-code for both trees goes to one fresh
``PYTHONPYCACHEPREFIX`` (nothing is written into the earlier checkout; the jobs run without
``PYTHONDONTWRITEBYTECODE``, so that it is written), filled by one untimed report per tree first
(``--no-warm-up`` leaves that out), which also brings the files into the operating system's
cache; both use the caller's Numba cache unless ``--cold`` gives each job an empty one.

The target (issue 13): the report phase of the first report at most 3 s on the project's 2-core
machine when quiet.

Usage::

    python benchmarks/bench_report.py runs/paper [--repeats 3] [--json out.json]
    python benchmarks/bench_report.py runs/paper --base /tmp/base --base-run runs/paper_base
"""

from __future__ import annotations

import argparse
import os
import resource
import shutil
import subprocess
import sys
import tempfile
import time
from pathlib import Path
from typing import Any

from subsymbolic.io import atomic_write_json, load_json

TARGET_REPORT_S = 3.0
#: What a report writes into a run directory (removed from the copy: a first report).
REPORT_OUTPUTS = ("figures", "report.md", "report.html")


def fresh_copy(source: Path, target: Path) -> Path:
    """Copy a run directory without the report's outputs (figures, report.md, report.html)."""
    shutil.copytree(source, target, ignore=shutil.ignore_patterns(*REPORT_OUTPUTS))
    return target


def run_report(run_dir: Path, env_extra: dict[str, str], log: Path,
               timeout_s: float) -> dict[str, Any]:
    """``python -m subsymbolic report run_dir`` in a subprocess: wall, CPU, ``report_s``."""
    # byte-code goes to the jobs' own PYTHONPYCACHEPREFIX: with PYTHONDONTWRITEBYTECODE set
    # (as it may be in a container) nothing would be written there, and every job would compile
    # every module from source
    env = {k: v for k, v in os.environ.items() if k != "PYTHONDONTWRITEBYTECODE"}
    env.update({"COLUMNS": "120", **env_extra})
    load = os.getloadavg()[0]
    before = resource.getrusage(resource.RUSAGE_CHILDREN)
    t0 = time.perf_counter()
    with log.open("wb") as out:
        proc = subprocess.run([sys.executable, "-m", "subsymbolic", "report", str(run_dir)],
                              stdout=out, stderr=subprocess.STDOUT, env=env, timeout=timeout_s,
                              check=False)
    wall = time.perf_counter() - t0
    after = resource.getrusage(resource.RUSAGE_CHILDREN)
    timings = load_json(run_dir / "timings.json") if (run_dir / "timings.json").exists() else {}
    report_s = timings.get("report_s") if isinstance(timings, dict) else None
    return {
        "ok": proc.returncode == 0,
        "returncode": proc.returncode,
        "wall_s": wall,
        "report_s": float(report_s) if isinstance(report_s, int | float) else None,
        "cpu_s": (after.ru_utime - before.ru_utime) + (after.ru_stime - before.ru_stime),
        "load": load,
        "log": str(log),
    }


def _fmt(value: float | None, spec: str = ".2f") -> str:
    return "n/a" if value is None else format(value, spec)


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("run_dir", type=Path, help="a finished run directory (read only)")
    parser.add_argument("--base", type=Path, default=None,
                        help="an earlier checkout to time beside ours (its src/ is used)")
    parser.add_argument("--base-run", type=Path, default=None,
                        help="the run directory the earlier checkout reports on (default: run_dir)")
    parser.add_argument("--repeats", type=int, default=1, help="tries per job (default 1)")
    parser.add_argument("--cold", action="store_true",
                        help="an empty Numba cache for every job (kernels compiled)")
    parser.add_argument("--no-warm-up", action="store_true",
                        help="no untimed report per tree first (byte-code compiled in the first)")
    parser.add_argument("--timeout", type=float, default=300.0, help="seconds per job")
    parser.add_argument("--json", type=Path, default=None, help="write the figures here")
    args = parser.parse_args(argv)
    for name, path in (("run_dir", args.run_dir), ("--base-run", args.base_run)):
        if path is not None and not (path / "config.toml").is_file():
            parser.error(f"{name} {path}: not a run directory (no config.toml)")
    if args.base is not None and not (args.base / "src" / "subsymbolic").is_dir():
        parser.error(f"--base {args.base}: no src/subsymbolic there")
    if args.repeats < 1:
        parser.error("--repeats must be at least 1")

    with tempfile.TemporaryDirectory(prefix="bench_report_") as tmp:
        work = Path(tmp)
        prefix = work / "pycache"
        trees: list[tuple[str, dict[str, str], Path]] = []
        if args.base is not None:
            trees.append(("base", {"PYTHONPATH": str(args.base.resolve() / "src"),
                                   "PYTHONPYCACHEPREFIX": str(prefix)},
                          args.base_run or args.run_dir))
        trees.append(("ours", {"PYTHONPYCACHEPREFIX": str(prefix)}, args.run_dir))
        for tree, env, source in trees:  # byte-code compiled once, outside the timings
            if args.no_warm_up:
                continue
            copy = fresh_copy(source, work / f"{tree}_warm_up")
            job = run_report(copy, env, work / f"{tree}_warm_up.log", args.timeout)
            print(f"  {tree:4s} warm-up (untimed): wall {job['wall_s']:.2f} s", flush=True)
            shutil.rmtree(copy)
        jobs: dict[str, list[dict[str, Any]]] = {}
        for k in range(args.repeats):
            copies = {}
            for tree, _, source in trees:
                copies[tree] = fresh_copy(source, work / f"{tree}_{k}")
            for kind in ("first", "rewrite"):
                for tree, env, _ in trees:
                    env_k = dict(env)
                    if args.cold:
                        env_k["NUMBA_CACHE_DIR"] = str(work / f"numba_{tree}_{k}_{kind}")
                    job = run_report(copies[tree], env_k, work / f"{tree}_{k}_{kind}.log",
                                     args.timeout)
                    if not job["ok"]:
                        tail = Path(job["log"]).read_text(errors="replace").splitlines()[-20:]
                        print(f"{tree} {kind} failed (exit {job['returncode']}):")
                        print("\n".join("    " + line for line in tail))
                        return 1
                    jobs.setdefault(f"{tree}_{kind}", []).append(job)
                    print(f"  {tree:4s} {kind:7s} try {k + 1}: report_s {_fmt(job['report_s'])}"
                          f" s, wall {job['wall_s']:.2f} s, cpu {job['cpu_s']:.2f} s, "
                          f"load {job['load']:.2f}", flush=True)
            for tree, _, _ in trees:
                shutil.rmtree(copies[tree])

    def best(name: str, key: str) -> float | None:
        values = [j[key] for j in jobs.get(name, []) if j[key] is not None]
        return min(values) if values else None

    print()
    print(f"report phase of {args.run_dir} (best of {args.repeats}; "
          f"{os.cpu_count()} CPUs, load now {os.getloadavg()[0]:.2f})")
    header = f"{'job':16s} {'report_s':>9s} {'wall':>7s} {'cpu':>7s}"
    if args.base is not None:
        header += f" {'base report_s':>14s} {'speed-up':>9s}"
    print(header)
    summary: dict[str, Any] = {}
    for kind in ("first", "rewrite"):
        ours = best(f"ours_{kind}", "report_s")
        row = (f"{kind:16s} {_fmt(ours):>9s} {_fmt(best(f'ours_{kind}', 'wall_s')):>7s} "
               f"{_fmt(best(f'ours_{kind}', 'cpu_s')):>7s}")
        entry: dict[str, Any] = {"report_s": ours, "wall_s": best(f"ours_{kind}", "wall_s"),
                                 "cpu_s": best(f"ours_{kind}", "cpu_s")}
        if args.base is not None:
            base = best(f"base_{kind}", "report_s")
            ratio = base / ours if base is not None and ours else None
            row += f" {_fmt(base):>14s} {_fmt(ratio, '.2f') + 'x':>9s}"
            entry.update(base_report_s=base, base_wall_s=best(f"base_{kind}", "wall_s"),
                         speedup=ratio)
        print(row)
        summary[kind] = entry
    first = summary["first"]["report_s"]
    verdict = "n/a" if first is None else ("pass" if first <= TARGET_REPORT_S else "FAIL")
    print(f"target: first report <= {TARGET_REPORT_S:g} s: {verdict}")
    if args.json is not None:
        atomic_write_json(args.json, {"summary": summary, "jobs": jobs,
                                      "target_report_s": TARGET_REPORT_S, "verdict": verdict,
                                      "run_dir": str(args.run_dir),
                                      "base": None if args.base is None else str(args.base)})
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
