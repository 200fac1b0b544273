"""Benchmark: training the paper's SOFM (30 x 30 toroid, 16 inputs, 50 epochs, 2823 perceptions).

Data: ``explore_arena("lab", 2823, seed=1).before`` when the exploration module works; otherwise
synthetic sonar-like perceptions of the same size (16 rays from random poses in a 4 m x 3 m room
with a pillar, clipped to [0.15, 5] m), and the script says which it used.

Side by side, in one run:

* **subsymbolic** -- :class:`subsymbolic.perception.SelfOrganisingMap` with the paper's schedule.
  Compilation is timed apart (in a fresh process with an empty Numba cache, and the first call
  here, which is a compilation or a cache load); then the warm median of ``--runs`` fits
  (different seeds), wall clock and CPU time.
* **MiniSom** -- the closest stock configuration of MiniSom: rectangular (flat, not toroidal)
  topology, bubble neighbourhood, ``decay_function="linear_decay_to_zero"`` (learning rate
  ``1 - e/50`` in epoch ``e``, as the paper), ``sigma_decay_function="linear_decay_to_one"`` from
  sigma 16 (its bubble covers ``|d| < sigma``: radius 15 down to 1), ``use_epochs=True`` and
  ``random_order=True`` (the same number of updates, 50 x 2823; MiniSom shuffles once and repeats
  that order every epoch).
* **NumPy loop** -- the same algorithm as subsymbolic in plain NumPy, one perception at a time,
  with the same random draws; its weights are checked against subsymbolic's. ``--numpy-epochs``
  runs fewer epochs and extrapolates the time to 50.

Targets: subsymbolic warm at most 1.0 s, and at least 10x faster than MiniSom.

Usage::

    python benchmarks/bench_som.py [--runs 5] [--numpy-epochs 50] [--json results.json]
"""

from __future__ import annotations

import argparse
import os
import platform
import statistics
import subprocess
import sys
import tempfile
import time
import warnings
from pathlib import Path
from typing import Any

import numpy as np

from subsymbolic.io import atomic_write_json
from subsymbolic.perception import SelfOrganisingMap
from subsymbolic.perception import _som_kernels as kernels

N_SAMPLES = 2823
ROWS = COLS = 30
EPOCHS = 50
TARGET_WARM_S = 1.0
TARGET_RATIO = 10.0


def synthetic_sonar(n: int, seed: int) -> np.ndarray:
    """16 ray ranges from random poses in a 4 m x 3 m room with a round pillar, in [0.15, 5]."""
    rng = np.random.default_rng(seed)
    width, height, cx, cy, radius = 4.0, 3.0, 2.6, 1.2, 0.4
    out = np.empty((n, 16))
    i = 0
    while i < n:
        x, y = rng.uniform(0.25, width - 0.25), rng.uniform(0.25, height - 0.25)
        if np.hypot(x - cx, y - cy) < radius + 0.25:
            continue
        angles = rng.uniform(0.0, 2 * np.pi) + np.arange(16) * (2 * np.pi / 16)
        dx, dy = np.cos(angles), np.sin(angles)
        with np.errstate(divide="ignore"):
            tx = np.where(dx > 0, (width - x) / dx, np.where(dx < 0, -x / dx, np.inf))
            ty = np.where(dy > 0, (height - y) / dy, np.where(dy < 0, -y / dy, np.inf))
        t = np.minimum(tx, ty)
        px, py = x - cx, y - cy
        b = px * dx + py * dy
        root = np.sqrt(np.maximum(b * b - (px * px + py * py - radius * radius), 0.0))
        hit = (b * b - (px * px + py * py - radius * radius) >= 0) & (-b - root > 0)
        t = np.where(hit, np.minimum(t, -b - root), t)
        out[i] = np.clip(t + rng.normal(0.0, 0.02, 16), 0.15, 5.0)
        i += 1
    return out


def load_data() -> tuple[np.ndarray, str]:
    try:
        from subsymbolic.exploration import explore_arena

        before = np.asarray(explore_arena("lab", N_SAMPLES, seed=1).before, dtype=np.float64)
        return before, 'explore_arena("lab", 2823, seed=1).before'
    except Exception as e:  # the exploration module is another engineer's, maybe not there yet
        return synthetic_sonar(N_SAMPLES, 1), f"synthetic sonar-like data ({type(e).__name__})"


def numpy_train(X: np.ndarray, epochs: int, seed: int) -> tuple[np.ndarray, float]:
    """The same algorithm and random draws as ``SelfOrganisingMap(random_state=seed)``."""
    som = SelfOrganisingMap(random_state=seed)
    alphas, radii = som.training_schedule()
    rng = np.random.default_rng(seed)
    n = len(X)
    WT = np.array(X[rng.choice(n, size=ROWS * COLS, replace=n < ROWS * COLS)].T, order="C")
    r, c = np.divmod(np.arange(ROWS * COLS), COLS)
    dr = np.abs(r[:, None] - r[None, :])
    dc = np.abs(c[:, None] - c[None, :])
    cheb = np.maximum(np.minimum(dr, ROWS - dr), np.minimum(dc, COLS - dc))
    t0 = time.perf_counter()
    for e in range(epochs):
        order = rng.permutation(n)
        alpha, radius = alphas[e], radii[e]
        for s in order:
            x = X[s]
            d = np.zeros(ROWS * COLS)
            for f in range(X.shape[1]):  # feature order, as the kernel sums
                d += (WT[f] - x[f]) ** 2
            near = np.flatnonzero(cheb[int(np.argmin(d))] <= radius)
            WT[:, near] += alpha * (x[:, None] - WT[:, near])
    return np.ascontiguousarray(WT.T), time.perf_counter() - t0


_COLD = """
import time
import numpy as np
from subsymbolic.perception import SelfOrganisingMap
X = np.random.default_rng(0).uniform(0.15, 5.0, (20, 16))
t0 = time.perf_counter()
SelfOrganisingMap(rows=3, cols=3, epochs=2, radius_start=1, random_state=0).fit(X)
print(time.perf_counter() - t0)
"""


def cold_compile_seconds() -> float | None:
    """Numba compilation time of the kernels a fit needs, in a fresh process, empty cache."""
    with tempfile.TemporaryDirectory() as cache:
        env = {**os.environ, "NUMBA_CACHE_DIR": cache}
        proc = subprocess.run(
            [sys.executable, "-c", _COLD], env=env, capture_output=True, text=True, check=False
        )
    try:
        return float(proc.stdout.strip().splitlines()[-1])
    except (ValueError, IndexError):
        return None


def bench_subsymbolic(X: np.ndarray, runs: int) -> dict[str, Any]:
    t0 = time.perf_counter()
    SelfOrganisingMap(rows=3, cols=3, epochs=2, radius_start=1, random_state=0).fit(X[:20])
    first_s = time.perf_counter() - t0
    hits = sum(kernels.train_online.stats.cache_hits.values())
    times, cpu, qes, tes = [], [], [], []
    som = SelfOrganisingMap()
    for i in range(runs):
        som = SelfOrganisingMap(random_state=i)
        c0, t0 = time.process_time(), time.perf_counter()
        som.fit(X)
        times.append(time.perf_counter() - t0)
        cpu.append(time.process_time() - c0)
        qes.append(som.quantisation_error_)
        tes.append(som.topographic_error(X))
    return {
        "first_call_s": first_s,
        "first_call_was_cache_load": bool(hits),
        "warm_median_s": statistics.median(times),
        "warm_min_s": min(times),
        "warm_cpu_median_s": statistics.median(cpu),
        "warm_runs_s": times,
        "quantisation_error": statistics.median(qes),
        "topographic_error": statistics.median(tes),
    }


def bench_minisom(X: np.ndarray, runs: int) -> dict[str, Any] | None:
    try:
        from minisom import MiniSom
    except ImportError:
        return None
    times, qes, tes = [], [], []
    for i in range(runs):
        som = MiniSom(
            ROWS,
            COLS,
            X.shape[1],
            sigma=16.0,
            learning_rate=1.0,
            decay_function="linear_decay_to_zero",
            neighborhood_function="bubble",
            sigma_decay_function="linear_decay_to_one",
            topology="rectangular",
            random_seed=i,
        )
        som.random_weights_init(X)
        t0 = time.perf_counter()
        with warnings.catch_warnings():
            warnings.simplefilter("ignore")
            som.train(X, EPOCHS, random_order=True, use_epochs=True)
        times.append(time.perf_counter() - t0)
        qes.append(float(som.quantization_error(X)))
        tes.append(float(som.topographic_error(X)))
    return {
        "median_s": statistics.median(times),
        "runs_s": times,
        "quantisation_error": statistics.median(qes),
        "topographic_error_flat": statistics.median(tes),
    }


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("--runs", type=int, default=5, help="warm subsymbolic fits (median)")
    parser.add_argument("--minisom-runs", type=int, default=1, help="MiniSom trainings")
    parser.add_argument("--numpy-epochs", type=int, default=EPOCHS, help="epochs of NumPy loop")
    parser.add_argument("--json", type=Path, default=None, help="write the figures as JSON")
    args = parser.parse_args(argv)
    if args.runs < 1 or args.minisom_runs < 0 or not 0 <= args.numpy_epochs <= EPOCHS:
        parser.error("--runs >= 1, --minisom-runs >= 0, 0 <= --numpy-epochs <= 50")

    X, source = load_data()
    print(f"data: {source}: {X.shape[0]} x {X.shape[1]}, range [{X.min():.3f}, {X.max():.3f}] m")
    print(f"map: {ROWS} x {COLS} toroid, {EPOCHS} epochs, bubble, {EPOCHS * len(X)} updates")
    print(f"machine: {platform.processor() or platform.machine()}, {os.cpu_count()} CPUs")

    ours = bench_subsymbolic(X, args.runs)
    ours["compile_s"] = cold_compile_seconds()
    kind = "cache load" if ours["first_call_was_cache_load"] else "compilation"
    cold = "n/a" if ours["compile_s"] is None else f"{ours['compile_s']:.3f} s"
    print(f"\nsubsymbolic compilation (fresh process, empty Numba cache): {cold}")
    print(f"subsymbolic first call in this process ({kind}): {ours['first_call_s']:.3f} s")
    print(
        f"subsymbolic warm: median {ours['warm_median_s']:.3f} s over {args.runs} runs "
        f"(min {ours['warm_min_s']:.3f} s, CPU median {ours['warm_cpu_median_s']:.3f} s); "
        f"QE {ours['quantisation_error']:.4f}, TE {ours['topographic_error']:.4f}"
    )

    mini = bench_minisom(X, args.minisom_runs) if args.minisom_runs else None
    if mini is not None:
        print(
            f"MiniSom (flat bubble, linear decay): {mini['median_s']:.3f} s; "
            f"QE {mini['quantisation_error']:.4f}, TE (flat) {mini['topographic_error_flat']:.4f}"
        )

    numpy_result: dict[str, Any] | None = None
    if args.numpy_epochs:
        W_np, np_s = numpy_train(X, args.numpy_epochs, seed=0)
        full_s = np_s * EPOCHS / args.numpy_epochs
        numpy_result = {"epochs_run": args.numpy_epochs, "seconds": np_s, "seconds_50": full_s}
        if args.numpy_epochs == EPOCHS:
            ref = SelfOrganisingMap(random_state=0).fit(X)
            diff = float(np.max(np.abs(ref.weights_ - W_np)))
            numpy_result["max_weight_difference"] = diff
            agree = f"max |w_numpy - w_subsymbolic| = {diff:.3g}"
        else:
            agree = "weights compared only after all 50 epochs"
        scaled = "" if args.numpy_epochs == EPOCHS else f" ({args.numpy_epochs} run, scaled)"
        print(f"NumPy loop (same algorithm): {full_s:.3f} s for 50 epochs{scaled}; {agree}")

    warm = ours["warm_median_s"]
    print("\n| implementation | seconds | x subsymbolic |")
    print("| --- | ---: | ---: |")
    print(f"| subsymbolic (warm median) | {warm:.3f} | 1.0 |")
    figures: dict[str, Any] = {"data": source, "subsymbolic": ours}
    if mini is not None:
        ratio = mini["median_s"] / warm
        mini["ratio"] = ratio
        figures["minisom"] = mini
        print(f"| MiniSom | {mini['median_s']:.3f} | {ratio:.1f} |")
    if numpy_result is not None:
        numpy_result["ratio"] = numpy_result["seconds_50"] / warm
        figures["numpy"] = numpy_result
        print(f"| NumPy loop | {numpy_result['seconds_50']:.3f} | {numpy_result['ratio']:.1f} |")

    ok_time = warm <= TARGET_WARM_S
    print(f"\ntarget warm <= {TARGET_WARM_S} s: {'met' if ok_time else 'MISSED'} ({warm:.3f} s)")
    if mini is not None:
        ok_ratio = mini["ratio"] >= TARGET_RATIO
        verdict = "met" if ok_ratio else "MISSED"
        print(f"target >= {TARGET_RATIO:.0f}x MiniSom: {verdict} ({mini['ratio']:.1f}x)")
    figures["targets"] = {"warm_s": TARGET_WARM_S, "ratio_vs_minisom": TARGET_RATIO}
    if args.json is not None:
        atomic_write_json(args.json, figures)
        print(f"figures written to {args.json}")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
