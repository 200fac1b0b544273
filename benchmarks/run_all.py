"""Run every benchmark and print one table: each figure, its peer from the same run, the target.

Each benchmark runs in its own subprocess (``python benchmarks/bench_<name>.py ... --json FILE``),
one after another, so they never compete with each other for the two cores; the figures are read
back from the JSON files. The table has one row per figure:

* **value** -- ours (subsymbolic);
* **peer** / **peer value** -- the independent implementation timed in the same run (the NumPy
  reference for the world step, MiniSom and a NumPy loop for the SOM, networkx for replanning, a
  NumPy loop for the RBF networks; for the experiment phase, the serial (in-process) executor
  for one worker process and one worker for two);
* **speed-up** -- how many times faster ours is than the peer (peer time / our time; for rates,
  our rate / the peer's rate);
* **target** and **status** -- ``pass`` / ``FAIL`` against the project's target, ``info`` where
  there is none.

Everything, with the machine (CPU count, Python / NumPy / Numba versions, load average at the start
and the end, the date), goes to ``benchmarks/results.json`` (written atomically).

Usage::

    python benchmarks/run_all.py [--quick] [--skip NAME ...] [--out benchmarks/results.json]
"""

from __future__ import annotations

import argparse
import datetime as dt
import math
import os
import platform
import subprocess
import sys
import tempfile
import time
from collections.abc import Callable
from dataclasses import asdict, dataclass
from pathlib import Path
from typing import Any

from subsymbolic.io import atomic_write_json, load_json

HERE = Path(__file__).resolve().parent

#: Targets the benchmark JSON files do not carry themselves.
RBF_TARGET_S = 10.0  # bench_rbf.py prints "(target: 10 s)"
PLAN_TARGET_US = 20.0  # bench_plan.py: "<= 20 us per replan at paper scale"
PLAN_TARGET_RATIO = 10.0  # "... >= 10x faster than networkx"
PLAN_SCALE_TARGET_MS = 100.0  # "... <= 100 ms at 10^6 units"


@dataclass(frozen=True)
class Bench:
    """A benchmark script and its arguments (full and ``--quick``)."""

    name: str
    script: str
    description: str
    args: tuple[str, ...] = ()
    quick_args: tuple[str, ...] = ()


BENCHES: tuple[Bench, ...] = (
    Bench(
        "world",
        "bench_world.py",
        "one robot step (action + 16-sonar reading)",
        quick_args=("--steps", "500", "--repeats", "5", "--reference-steps", "50"),
    ),
    Bench(
        "som",
        "bench_som.py",
        "SOFM training, 30x30 toroid, 50 epochs",
        quick_args=("--runs", "2", "--numpy-epochs", "2"),
    ),
    Bench(
        "plan",
        "bench_plan.py",
        "one replan (paper scale and 10^6 units)",
        quick_args=("--replans", "500", "--scale-replans", "10"),
    ),
    Bench(
        "rbf",
        "bench_rbf.py",
        "training the four RBF predictors",
        quick_args=("--numpy-epochs", "3"),
    ),
    Bench(
        "reproduce",
        "bench_reproduce.py",
        "the whole `subsymbolic reproduce`",
        quick_args=("--quick",),
    ),
)
NAMES: tuple[str, ...] = tuple(b.name for b in BENCHES)


@dataclass
class Row:
    """One line of the table."""

    benchmark: str
    figure: str
    value: float | None
    unit: str
    peer: str = ""
    peer_value: float | None = None
    speedup: float | None = None
    target: str = ""
    passed: bool | None = None

    @property
    def status(self) -> str:
        if not self.target:
            return "info"
        return "n/a" if self.passed is None else ("pass" if self.passed else "FAIL")


def _num(value: Any) -> float | None:
    """A finite float, or ``None`` (missing, null, NaN)."""
    if isinstance(value, bool) or not isinstance(value, int | float):
        return None
    return float(value) if math.isfinite(value) else None


def _ratio(slow: float | None, fast: float | None) -> float | None:
    return slow / fast if slow is not None and fast else None


def _at_most(value: float | None, limit: float) -> bool | None:
    return None if value is None else value <= limit


def _at_least(value: float | None, limit: float) -> bool | None:
    return None if value is None else value >= limit


# -- rows of each benchmark ----------------------------------------------------------------------


def rows_world(d: dict[str, Any]) -> list[Row]:
    ours, ref = _num(d.get("numba_us_per_step")), _num(d.get("numpy_reference_us_per_step"))
    target = _num(d.get("target_us_per_step")) or 20.0
    return [
        Row(
            "world",
            "world step: action + 16-sonar reading (median)",
            ours,
            "us",
            "NumPy reference",
            ref,
            _ratio(ref, ours),
            f"<= {target:g} us",
            _at_most(ours, target),
        ),
        Row("world", "world step, fastest repeat", _num(d.get("numba_us_per_step_min")), "us"),
        Row(
            "world",
            "world step against the vectorised NumPy peer",
            ours,
            "us",
            "NumPy, all rays x all segments",
            _num(d.get("numpy_vectorised_us_per_step")),
            _ratio(_num(d.get("numpy_vectorised_us_per_step")), ours),
            ">= 4x",
            _at_least(_ratio(_num(d.get("numpy_vectorised_us_per_step")), ours), 4.0),
        ),
    ]


def rows_som(d: dict[str, Any]) -> list[Row]:
    ours_d, mini, nloop = d.get("subsymbolic", {}), d.get("minisom"), d.get("numpy")
    targets = d.get("targets", {})
    t_s, t_ratio = _num(targets.get("warm_s")) or 1.0, _num(targets.get("ratio_vs_minisom")) or 10.0
    warm = _num(ours_d.get("warm_median_s"))
    mini_s = _num(mini.get("median_s")) if isinstance(mini, dict) else None
    rows = [
        Row(
            "som",
            "SOM fit 30x30, 50 epochs, warm (median)",
            warm,
            "s",
            "MiniSom",
            mini_s,
            _ratio(mini_s, warm),
            f"<= {t_s:g} s",
            _at_most(warm, t_s),
        ),
        Row(
            "som",
            "SOM speed-up over MiniSom",
            _ratio(mini_s, warm),
            "x",
            "",
            None,
            None,
            f">= {t_ratio:g}x",
            _at_least(_ratio(mini_s, warm), t_ratio),
        ),
    ]
    if isinstance(nloop, dict):
        np_s = _num(nloop.get("seconds_50"))
        rows.append(
            Row(
                "som",
                "SOM fit, warm, against the same algorithm in NumPy",
                warm,
                "s",
                "NumPy loop",
                np_s,
                _ratio(np_s, warm),
            )
        )
    rows.append(
        Row(
            "som",
            "SOM kernels compile (fresh process, empty cache)",
            _num(ours_d.get("compile_s")),
            "s",
        )
    )
    return rows


def rows_plan(d: dict[str, Any]) -> list[Row]:
    med, scale = d.get("median_us", {}), d.get("scale", {})
    ours, nx_us = _num(med.get("searcher")), _num(med.get("networkx"))
    planner = _num(med.get("original_planner"))
    big, big_scent = _num(scale.get("median_ms")), _num(scale.get("goal_only_scent_median_ms"))
    units = scale.get("n_units", 0)
    return [
        Row(
            "plan",
            f"replan at paper scale ({d.get('n_units')} units), Searcher.path",
            ours,
            "us",
            "networkx",
            nx_us,
            _ratio(nx_us, ours),
            f"<= {PLAN_TARGET_US:g} us",
            _at_most(ours, PLAN_TARGET_US),
        ),
        Row(
            "plan",
            "replan speed-up over networkx",
            _ratio(nx_us, ours),
            "x",
            "",
            None,
            None,
            f">= {PLAN_TARGET_RATIO:g}x",
            _at_least(_ratio(nx_us, ours), PLAN_TARGET_RATIO),
        ),
        Row(
            "plan",
            "replan with Plan object, OriginalPlanner.plan_units",
            planner,
            "us",
            "networkx",
            nx_us,
            _ratio(nx_us, planner),
        ),
        Row(
            "plan",
            f"replan at {units:.0e} units, Searcher.path",
            big,
            "ms",
            "goal-only scent",
            big_scent,
            _ratio(big_scent, big),
            f"<= {PLAN_SCALE_TARGET_MS:g} ms",
            _at_most(big, PLAN_SCALE_TARGET_MS),
        ),
    ]


def rows_rbf(d: dict[str, Any]) -> list[Row]:
    ours = _num(d.get("total_numba_s"))
    actions = d.get("actions", [])
    estimates = [_num(a.get("numpy_estimated_s")) for a in actions]
    numpy_s = (
        sum(e for e in estimates if e is not None) if actions and None not in estimates else None
    )
    return [
        Row(
            "rbf",
            "RBF: four paper-size networks, warm",
            ours,
            "s",
            "NumPy loop (extrap.)",
            numpy_s,
            _ratio(numpy_s, ours),
            f"<= {RBF_TARGET_S:g} s",
            _at_most(ours, RBF_TARGET_S),
        ),
    ]


def rows_reproduce(d: dict[str, Any]) -> list[Row]:
    cold, warm, workers = d.get("cold", {}), d.get("warm", {}), d.get("workers", {})
    targets = d.get("targets", {})
    t_cold = _num(targets.get("cold_s")) or 20.0
    t_warm = _num(targets.get("warm_s")) or 12.0
    t_report = _num(targets.get("report_s")) or 3.0
    base = d.get("base") or {}
    base_cold = _num((base.get("cold") or {}).get("wall_s"))
    base_warm = _num((base.get("warm") or {}).get("wall_s"))
    peer = "pre-round commit" if base else ""
    t_rate = _num(targets.get("sim_rate_experiment")) or 1000.0
    t_mem = (_num(targets.get("peak_rss_bytes")) or float(1 << 30)) / (1 << 20)
    label = "reproduce" if d.get("mode") == "paper" else f"reproduce --{d.get('mode')}"
    if not d.get("sweep", True):
        label += " --no-sweep"
    cold_s = _num(cold.get("wall_s"))
    rows = [
        Row(
            "reproduce",
            f"{label}, cold (empty Numba cache)",
            cold_s,
            "s",
            peer,
            base_cold,
            _ratio(base_cold, cold_s),
            f"<= {t_cold:g} s",
            _at_most(cold_s, t_cold),
        ),
        Row(
            "reproduce",
            f"{label}, warm (Numba cache filled)",
            _num(warm.get("wall_s")),
            "s",
            peer,
            base_warm,
            _ratio(base_warm, _num(warm.get("wall_s"))),
            f"<= {t_warm:g} s",
            _at_most(_num(warm.get("wall_s")), t_warm),
        ),
        Row(
            "reproduce",
            f"{label}, report phase (warm)",
            _num((warm.get("phases") or {}).get("report_s")),
            "s",
            peer,
            _num(((base.get("warm") or {}).get("phases") or {}).get("report_s")),
            _ratio(_num(((base.get("warm") or {}).get("phases") or {}).get("report_s")),
                   _num((warm.get("phases") or {}).get("report_s"))),
            f"<= {t_report:g} s",
            _at_most(_num((warm.get("phases") or {}).get("report_s")), t_report),
        ),
    ]
    phases, shares = cold.get("phases", {}), cold.get("shares", {})
    for phase in ("explore_s", "train_s", "sweep_s", "experiment_s", "report_s", "other_s"):
        if phase in phases:
            share = _num(shares.get(phase))
            pct = "" if share is None else f" ({share:.0%})"
            rows.append(
                Row(
                    "reproduce",
                    f"  cold phase {phase.removesuffix('_s')}{pct}",
                    _num(phases[phase]),
                    "s",
                )
            )
    for name, job in (("cold", cold), ("warm", warm)):
        rate = _num(job.get("sim_rate_experiment"))
        rows.append(
            Row(
                "reproduce",
                f"sim robot-s per wall-s, experiment phase ({name})",
                rate,
                "",
                "",
                None,
                None,
                f">= {t_rate:g}",
                _at_least(rate, t_rate),
            )
        )
    rows.append(
        Row(
            "reproduce",
            "sim robot-s per wall-s, whole job (cold)",
            _num(cold.get("sim_rate_job")),
            "",
        )
    )
    peak = _num(d.get("peak_rss_bytes"))
    peak_mib = None if peak is None else peak / (1 << 20)
    rows.append(
        Row(
            "reproduce",
            "peak RSS, whole process tree (summed)",
            peak_mib,
            "MiB",
            "",
            None,
            None,
            f"< {t_mem:g} MiB",
            None if peak_mib is None else peak_mib < t_mem,
        )
    )
    rows.append(
        Row(
            "reproduce",
            "peak PSS, whole process tree (cold)",
            _num(cold.get("peak_pss_mib")),
            "MiB",
        )
    )
    serial, one, two = workers.get("serial", {}), workers.get("1", {}), workers.get("2", {})
    r0, r1 = _num(serial.get("runs_per_s")), _num(one.get("runs_per_s"))
    r2 = _num(two.get("runs_per_s"))
    rows.append(Row("reproduce", "runs per s, experiment phase, serial", r0, "/s"))
    rows.append(
        Row(
            "reproduce",
            "runs per s, experiment phase, 1 worker",
            r1,
            "/s",
            "serial",
            r0,
            _ratio(r1, r0),
        )
    )
    rows.append(
        Row(
            "reproduce",
            "runs per s, experiment phase, 2 workers",
            r2,
            "/s",
            "1 worker",
            r1,
            _ratio(r2, r1),
        )
    )
    return rows


ROWS: dict[str, Callable[[dict[str, Any]], list[Row]]] = {
    "world": rows_world,
    "som": rows_som,
    "plan": rows_plan,
    "rbf": rows_rbf,
    "reproduce": rows_reproduce,
}


# -- running -------------------------------------------------------------------------------------


def run_bench(bench: Bench, quick: bool, timeout_s: float, work: Path) -> dict[str, Any]:
    """Run one benchmark script in a subprocess; its JSON figures and how the run went."""
    out = work / f"{bench.name}.json"
    args = bench.quick_args if quick else bench.args
    command = [sys.executable, str(HERE / bench.script), *args, "--json", str(out)]
    load = os.getloadavg()
    t0 = time.perf_counter()
    try:
        proc = subprocess.run(
            command, capture_output=True, text=True, timeout=timeout_s, check=False
        )
        returncode, output = proc.returncode, proc.stdout + proc.stderr
    except subprocess.TimeoutExpired as e:
        text = e.stdout if isinstance(e.stdout, str) else (e.stdout or b"").decode(errors="replace")
        returncode, output = -1, text + f"\n(killed after {timeout_s:g} s)"
    wall_s = time.perf_counter() - t0
    record: dict[str, Any] = {
        "command": ["python", f"benchmarks/{bench.script}", *args, "--json", "FILE"],
        "returncode": returncode,
        "wall_s": wall_s,
        "load_average_start": list(load),
    }
    if returncode == 0 and out.exists():
        record["figures"] = load_json(out)
    else:
        record["error"] = "\n".join(output.splitlines()[-30:])
    return record


def machine_info() -> dict[str, Any]:
    """The machine and the library versions the figures were measured with."""
    import numba
    import numpy as np

    info: dict[str, Any] = {
        "cpu_count": os.cpu_count(),
        "python": sys.version.split()[0],
        "numpy": np.__version__,
        "numba": numba.__version__,
        "platform": platform.platform(),
        "machine": platform.machine(),
        "processor": platform.processor(),
    }
    try:
        import psutil

        info["cpu_count_physical"] = psutil.cpu_count(logical=False)
        info["memory_total_bytes"] = psutil.virtual_memory().total
    except ImportError:
        pass
    for module in ("minisom", "networkx", "subsymbolic"):
        try:
            from importlib.metadata import version

            info[module] = version(module)
        except Exception:
            info[module] = None
    try:
        commit = subprocess.run(
            ["git", "rev-parse", "--short", "HEAD"],
            cwd=HERE,
            capture_output=True,
            text=True,
            check=False,
            timeout=10,
        )
        info["git_head"] = commit.stdout.strip() or None
    except (OSError, subprocess.SubprocessError):
        info["git_head"] = None
    return info


def _fmt(value: float | None, unit: str = "") -> str:
    if value is None:
        return "n/a"
    a = abs(value)
    text = (
        f"{value:.0f}"
        if a >= 100
        else f"{value:.1f}"
        if a >= 10
        else f"{value:.2f}"
        if a >= 0.1 or a == 0
        else f"{value:.2g}"
    )
    return f"{text} {unit}".rstrip() if unit not in ("x", "") else text + unit


def print_table(rows: list[Row]) -> None:
    """The one table, aligned for a terminal."""
    head = ("figure", "value", "peer", "peer value", "speed-up", "target", "status")
    cells = [
        (
            r.figure,
            _fmt(r.value, r.unit),
            r.peer,
            _fmt(r.peer_value, r.unit) if r.peer else "",
            _fmt(r.speedup, "x") if r.peer else "",
            r.target,
            r.status,
        )
        for r in rows
    ]
    widths = [max(len(head[i]), *(len(c[i]) for c in cells)) for i in range(len(head))]
    left = {0, 2}

    def line(c: tuple[str, ...]) -> str:
        return "  ".join(
            v.ljust(w) if i in left else v.rjust(w)
            for i, (v, w) in enumerate(zip(c, widths, strict=True))
        )

    print(line(head))
    print("  ".join("-" * w for w in widths))
    last = ""
    for row, c in zip(rows, cells, strict=True):
        if last and row.benchmark != last:
            print()
        print(line(c))
        last = row.benchmark


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument(
        "--skip",
        action="append",
        default=[],
        choices=NAMES,
        metavar="NAME",
        help=f"leave a benchmark out (repeatable): {', '.join(NAMES)}",
    )
    parser.add_argument(
        "--quick",
        action="store_true",
        help="smaller, faster runs of each (a check, not the figures)",
    )
    parser.add_argument(
        "--out",
        type=Path,
        default=HERE / "results.json",
        help="where the results go (default benchmarks/results.json)",
    )
    parser.add_argument(
        "--timeout", type=float, default=3600.0, help="seconds allowed to each benchmark"
    )
    args = parser.parse_args(argv)

    started = dt.datetime.now(dt.UTC)
    load_start = os.getloadavg()
    machine = machine_info()
    print(
        f"{started:%Y-%m-%d %H:%M} UTC, {machine['cpu_count']} CPUs, Python "
        f"{machine['python']}, NumPy {machine['numpy']}, Numba {machine['numba']}; load average "
        f"{load_start[0]:.2f} {load_start[1]:.2f} {load_start[2]:.2f}"
        f"{'; quick runs' if args.quick else ''}"
    )
    records: dict[str, dict[str, Any]] = {}
    rows: list[Row] = []
    failed: list[str] = []
    with tempfile.TemporaryDirectory(prefix="bench_all_") as tmp:
        for bench in BENCHES:
            if bench.name in args.skip:
                continue
            print(f"  {bench.name}: {bench.description} ...", end="", flush=True)
            record = run_bench(bench, args.quick, args.timeout, Path(tmp))
            records[bench.name] = record
            if "figures" in record:
                print(f" {record['wall_s']:.0f} s", flush=True)
                rows += ROWS[bench.name](record["figures"])
            else:
                failed.append(bench.name)
                print(f" FAILED (exit {record['returncode']}) after {record['wall_s']:.0f} s")
                print("\n".join("      " + line for line in record["error"].splitlines()[-12:]))
    load_end = os.getloadavg()

    print()
    print_table(rows)
    missed = [r for r in rows if r.passed is False]
    print(
        f"\nload average at the end {load_end[0]:.2f} {load_end[1]:.2f} {load_end[2]:.2f}; "
        f"targets missed: {len(missed)} of {sum(r.target != '' for r in rows)}"
        + (f"; benchmarks that did not run: {', '.join(failed)}" if failed else "")
    )
    atomic_write_json(
        args.out,
        {
            "date_utc": started.isoformat(timespec="seconds"),
            "quick": args.quick,
            "skipped": sorted(set(args.skip)),
            "machine": machine,
            "load_average_start": list(load_start),
            "load_average_end": list(load_end),
            "rows": [{**asdict(r), "status": r.status} for r in rows],
            "benchmarks": records,
        },
    )
    print(f"wrote {args.out}")
    return 1 if failed else 0


if __name__ == "__main__":
    raise SystemExit(main())
