"""Benchmark: how long ``--version`` and every command's ``--help`` take, warm.

Each figure is the median wall clock of ``--runs`` fresh subprocesses (``python -m subsymbolic
[COMMAND ...] --help``, or ``--version``), after one untimed warm-up run of the same command (so
Python's byte-code and the operating system's file cache are warm: what a user sees from the
second call on). Beside it, the median CPU time (user + system) of those runs: on a busy machine
the wall clock grows with the load, the CPU time hardly, so it is what an idle machine's wall
clock comes close to. The commands are every command and command group of the command line,
read from the Typer application in a subprocess of each tree.

With ``--base DIR`` (a checkout of an earlier commit, e.g. ``git archive HEAD | tar -x -C
/tmp/base``) the same commands of the earlier code run too (``PYTHONPATH=DIR/src``), each run of
ours right after the same run of the earlier code (so both see the same load), and the table shows
both medians and the speed-up (earlier / ours). Byte-code of both trees is written first
(``compileall``, as ``pip install`` does), and the jobs run without ``PYTHONDONTWRITEBYTECODE``.

Target: every figure at most 0.5 s on the project's 2-core machine (issue 23). The load average
at the start and the end is printed: on a busy machine every figure grows, the ratio much less.

Usage::

    python benchmarks/bench_help.py [--runs 5] [--base /tmp/base] [--json out.json]
"""

from __future__ import annotations

import argparse
import json
import os
import resource
import statistics
import subprocess
import sys
import time
from pathlib import Path
from typing import Any

TARGET_S = 0.5

#: Prints the command paths of the command line, one JSON list (run in each tree's subprocess).
_LIST_COMMANDS = """
import json
import typer.main
from subsymbolic.cli import app

def walk(command, path):
    yield path
    for name, sub in sorted(getattr(command, "commands", {}).items()):
        if not getattr(sub, "hidden", False):
            yield from walk(sub, [*path, name])

print(json.dumps(list(walk(typer.main.get_command(app), []))))
"""


def job_env(src: Path | None) -> dict[str, str]:
    """The environment of a job: ours (``src``: an earlier tree's ``src`` first on the path),
    with Python writing and reading byte-code caches as on a user's machine."""
    env = dict(os.environ)
    env.pop("PYTHONDONTWRITEBYTECODE", None)
    env.pop("PYTHONPYCACHEPREFIX", None)
    env["COLUMNS"] = "100"
    if src is not None:
        env["PYTHONPATH"] = str(src)
    return env


def list_commands(src: Path | None) -> list[tuple[str, ...]]:
    """Every command path of a tree's command line (``()`` is the program itself)."""
    out = subprocess.run(
        [sys.executable, "-c", _LIST_COMMANDS], env=job_env(src), capture_output=True, text=True,
        check=True,
    )
    return [tuple(p) for p in json.loads(out.stdout)]


def time_once(args: list[str], src: Path | None) -> tuple[float, float]:
    """Wall and CPU seconds of one ``python -m subsymbolic *args`` (output discarded; it must
    succeed)."""
    before = resource.getrusage(resource.RUSAGE_CHILDREN)
    t0 = time.perf_counter()
    subprocess.run(
        [sys.executable, "-m", "subsymbolic", *args], env=job_env(src), check=True,
        stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL,
    )
    wall = time.perf_counter() - t0
    after = resource.getrusage(resource.RUSAGE_CHILDREN)
    return wall, (after.ru_utime - before.ru_utime) + (after.ru_stime - before.ru_stime)


def label(args: list[str]) -> str:
    """The job as a user types it."""
    return " ".join(["subsymbolic", *args])


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("--runs", type=int, default=5, help="timed runs per job (median)")
    parser.add_argument("--base", type=Path, default=None,
                        help="a checkout of an earlier commit: time its commands beside ours")
    parser.add_argument("--json", type=Path, default=None, help="also write the figures here")
    args = parser.parse_args(argv)
    if args.runs < 1:
        parser.error("--runs must be at least 1")
    base_src = None if args.base is None else args.base.resolve() / "src"
    if base_src is not None and not (base_src / "subsymbolic").is_dir():
        parser.error(f"--base {args.base}: no src/subsymbolic there")
    ours_src = Path(__file__).resolve().parents[1] / "src"
    for src in (ours_src, base_src):  # byte-code of both trees, as an installed package has it
        if src is not None:
            subprocess.run([sys.executable, "-m", "compileall", "-q", str(src)], check=False,
                           env=job_env(None), stdout=subprocess.DEVNULL)

    ours_cmds = list_commands(None)
    base_cmds = set(list_commands(base_src)) if base_src is not None else set()
    jobs = [["--version"]] + [[*path, "--help"] for path in ours_cmds]
    load_start = os.getloadavg()
    print(f"--version and --help, median of {args.runs} warm runs each; {os.cpu_count()} CPUs, "
          f"load average {load_start[0]:.2f} {load_start[1]:.2f} {load_start[2]:.2f}")
    rows: list[dict[str, Any]] = []
    for job in jobs:
        in_base = base_src is not None and (job == ["--version"] or tuple(job[:-1]) in base_cmds)
        trees: list[Path | None] = [base_src, None] if in_base else [None]
        times: dict[str, list[float]] = {"base": [], "ours": []}
        cpu: dict[str, list[float]] = {"base": [], "ours": []}
        for src in trees:  # warm-up: byte-code, the file cache
            time_once(job, src)
        for _ in range(args.runs):
            for src in trees:  # interleaved: both trees see the same load
                wall, used = time_once(job, src)
                times["ours" if src is None else "base"].append(wall)
                cpu["ours" if src is None else "base"].append(used)
        ours = statistics.median(times["ours"])
        base = statistics.median(times["base"]) if times["base"] else None
        rows.append({"command": label(job), "ours_s": ours, "base_s": base,
                     "ours_cpu_s": statistics.median(cpu["ours"]),
                     "base_cpu_s": statistics.median(cpu["base"]) if cpu["base"] else None,
                     "ours_runs_s": times["ours"], "base_runs_s": times["base"],
                     "speedup": None if base is None else base / ours,
                     "pass": ours <= TARGET_S})
        print(f"  {label(job)}: {ours:.2f} s", flush=True)
    load_end = os.getloadavg()

    width = max(len(r["command"]) for r in rows) + 2
    head = f"{'command':<{width}}{'ours s':>8}{'CPU s':>7}"
    if base_src is not None:
        head += f"{'base s':>8}{'CPU s':>7}{'speed-up':>10}"
    print("\n" + head + f"{'target':>8}{'status':>8}")
    for r in rows:
        line = f"{r['command']:<{width}}{r['ours_s']:>8.2f}{r['ours_cpu_s']:>7.2f}"
        if base_src is not None:
            earlier = "n/a" if r["base_s"] is None else f"{r['base_s']:.2f}"
            earlier_cpu = "n/a" if r["base_cpu_s"] is None else f"{r['base_cpu_s']:.2f}"
            ratio = "n/a" if r["speedup"] is None else f"{r['speedup']:.1f}x"
            line += f"{earlier:>8}{earlier_cpu:>7}{ratio:>10}"
        print(line + f"{'<= ' + format(TARGET_S, 'g'):>8}{'pass' if r['pass'] else 'FAIL':>8}")
    slowest = max(rows, key=lambda r: r["ours_s"])
    print(f"\nslowest: {slowest['command']} {slowest['ours_s']:.2f} s; load average at the end "
          f"{load_end[0]:.2f} {load_end[1]:.2f} {load_end[2]:.2f}")
    failing = [r["command"] for r in rows if not r["pass"]]
    print("target: " + ("met by every command" if not failing else
                        f"MISSED by {len(failing)} of {len(rows)}"))
    if args.json is not None:
        args.json.write_text(json.dumps({
            "benchmark": "help", "runs": args.runs, "target_s": TARGET_S, "rows": rows,
            "base": None if args.base is None else str(args.base),
            "cpu_count": os.cpu_count(), "load_average_start": list(load_start),
            "load_average_end": list(load_end), "python": sys.version.split()[0],
        }, indent=2) + "\n", encoding="utf-8")
        print(f"wrote {args.json}")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
