"""Benchmark: what each Numba kernel costs to compile with an empty cache, and who compiles it.

``reproduce`` with a cold Numba cache compiles its kernels in two processes at once (see
:mod:`subsymbolic._precompile`): the main process compiles the world's kernels (it explores at
once) and the map's training kernel; the helper compiles the best-matching-unit, RBF and
model-summary kernels (announcing the stage ``rbf``), then those of the planners and the task
checks. This script measures those three groups separately, each in a fresh subprocess with its
own empty ``NUMBA_CACHE_DIR``, one after the other (so they do not compete for a core):

* **world** -- a 30-step exploration of the ``lab`` arena (pose sampling, sonar, the step);
* **map** -- training a small map (the kernels the main process compiles after exploring);
* **helper** -- :func:`subsymbolic._precompile.compile_now`, with the time of each stage.

For every compilation Numba reports (its ``numba:compile`` event) it records the kernel, its
signature and the CPU seconds of the compiling thread (``time.thread_time``, so other processes on
the machine inflate it less than wall time would): *self* excludes the kernels compiled while
it was typed (callees, and NumPy functions Numba implements in Python), *total* includes them.
It flags a kernel of the package compiled with more than one signature in one group (each
signature is a full compilation). Group wall seconds include the start-up and the first cache
access of the process.

Usage::

    python benchmarks/bench_compile.py [--top 12] [--json out.json]
"""

from __future__ import annotations

import argparse
import json
import os
import subprocess
import sys
import tempfile
import time
from collections import defaultdict
from pathlib import Path
from typing import Any

GROUPS: tuple[str, ...] = ("world", "map", "helper")


def _listen(records: list[dict[str, Any]]) -> None:
    """Record every Numba compilation into ``records`` (CPU seconds, nesting)."""
    from numba.core import event

    stack: list[list[Any]] = []

    class Listener(event.Listener):
        def on_start(self, ev: event.Event) -> None:
            stack.append([time.thread_time(), 0.0])

        def on_end(self, ev: event.Event) -> None:
            t0, inner = stack.pop()
            total = time.thread_time() - t0
            if stack:
                stack[-1][1] += total
            func = ev.data["dispatcher"].py_func
            records.append(
                {
                    "kernel": f"{func.__module__}.{func.__qualname__}",
                    "signature": str(ev.data["args"]),
                    "self_s": total - inner,
                    "total_s": total,
                    "depth": len(stack),
                }
            )

    event.register("numba:compile", Listener())


def _run_group(group: str) -> dict[str, Any]:
    """Compile one group's kernels in this process (with an empty cache: see ``main``)."""
    records: list[dict[str, Any]] = []
    stages: dict[str, float] = {}
    t0 = time.perf_counter()
    _listen(records)
    if group == "world":
        from subsymbolic.exploration import explore_arena

        explore_arena("lab", 30, seed=1)
    elif group == "map":
        import numpy as np

        from subsymbolic.perception.som import SelfOrganisingMap

        data = np.random.default_rng(0).uniform(0.2, 3.0, (200, 16))
        SelfOrganisingMap(rows=6, cols=6, epochs=2, radius_start=3).fit(data)
    else:
        from subsymbolic import _precompile

        def stage(name: str) -> None:
            stages[name] = time.perf_counter() - t0

        try:
            _precompile.compile_now(stage)
        except TypeError:  # an earlier tree's helper (PYTHONPATH=...): no stages
            _precompile.compile_now()
    return {"wall_s": time.perf_counter() - t0, "stages_s": stages, "records": records}


def _child(group: str) -> int:
    print(json.dumps(_run_group(group)))
    return 0


def measure(group: str) -> dict[str, Any]:
    """Run ``group`` in a fresh subprocess with an empty Numba cache; its records."""
    with tempfile.TemporaryDirectory(prefix="bench_compile_") as cache:
        env = {**os.environ, "NUMBA_CACHE_DIR": cache}
        t0 = time.perf_counter()
        out = subprocess.run(
            [sys.executable, __file__, "--child", group],
            env=env,
            capture_output=True,
            text=True,
            check=True,
        )
        result: dict[str, Any] = json.loads(out.stdout.strip().splitlines()[-1])
        result["process_wall_s"] = time.perf_counter() - t0
    return result


def summarise(result: dict[str, Any]) -> list[dict[str, Any]]:
    """Per kernel: signatures compiled, self and total CPU seconds (largest self first)."""
    per: dict[str, dict[str, Any]] = defaultdict(
        lambda: {"signatures": set(), "self_s": 0.0, "total_s": 0.0}
    )
    for r in result["records"]:
        k = per[r["kernel"]]
        k["signatures"].add(r["signature"])
        k["self_s"] += r["self_s"]
        k["total_s"] = max(k["total_s"], r["total_s"])
    rows = [
        {
            "kernel": name,
            "signatures": len(v["signatures"]),
            "self_s": v["self_s"],
            "total_s": v["total_s"],
        }
        for name, v in per.items()
    ]
    return sorted(rows, key=lambda row: -row["self_s"])


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("--child", choices=GROUPS, help=argparse.SUPPRESS)
    parser.add_argument("--top", type=int, default=12, help="kernels listed per group")
    parser.add_argument("--json", type=Path, default=None, help="also write the figures here")
    args = parser.parse_args(argv)
    if args.child:
        return _child(args.child)
    print(
        f"cold Numba compilation per group; {os.cpu_count()} CPUs, load average "
        f"{' '.join(f'{v:.2f}' for v in os.getloadavg())}"
    )
    report: dict[str, Any] = {}
    repeated: list[str] = []
    for group in GROUPS:
        result = measure(group)
        rows = summarise(result)
        top_cpu = sum(r["total_s"] for r in result["records"] if r["depth"] == 0)
        print(
            f"\n{group}: {len(result['records'])} compilations, {top_cpu:.2f} CPU s compiling, "
            f"{result['wall_s']:.2f} s wall in the process "
            f"({result['process_wall_s']:.2f} s with start-up)"
        )
        for stage, at in result["stages_s"].items():
            print(f"  stage {stage!r} reached after {at:.2f} s")
        print(f"  {'kernel':58s} {'sigs':>4s} {'self s':>7s} {'total s':>8s}")
        for r in rows[: args.top]:
            print(
                f"  {r['kernel'][-58:]:58s} {r['signatures']:4d} {r['self_s']:7.2f} "
                f"{r['total_s']:8.2f}"
            )
        repeated += [
            f"{group}: {r['kernel']}"
            for r in rows
            if r["signatures"] > 1 and r["kernel"].startswith("subsymbolic.")
        ]
        report[group] = {
            "compile_cpu_s": top_cpu,
            "wall_s": result["wall_s"],
            "stages_s": result["stages_s"],
            "kernels": rows,
        }
    print(
        "\nkernels of the package compiled with more than one signature: "
        + (", ".join(repeated) if repeated else "none")
    )
    if args.json is not None:
        args.json.write_text(json.dumps(report, indent=2) + "\n")
        print(f"wrote {args.json}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
