"""Benchmark the counted planner's replan at paper scale against plain NumPy value iteration.

The model: a 30x30 map, action-links and RBF predictors trained on the paper's exploration
(``explore_arena("lab", 2823, seed=20031)``, the default configuration; about 2400 links), or a
model directory given with ``--model``. Rows, medians over random goals (and starts):

* cold replan: ``CountedPlanner.plan_units`` for a goal not seen before (value iteration from
  scratch: breadth-first lower bound, Numba Gauss-Seidel sweeps, greedy action, plan chain);
* warm replan: the same goal again (the agent's case: a run keeps its goal, so every replan
  after the first is a lookup over four actions and the plan chain);
* ``solve_values`` alone, and the sweeps it needs;
* plain NumPy value iteration (the tests' reference: a dense ``P[u, a, v]``, Jacobi sweeps to
  the same tolerance), the peer; the ratio is NumPy / cold replan;
* the same Jacobi iteration with a ``scipy.sparse`` matrix, a fairer peer;
* ``OriginalPlanner.plan_units`` (the paper's scent search), for scale.

Target: a cold replan <= 1 ms at paper scale.

Usage::

    python benchmarks/bench_counted.py [--goals 200] [--model DIR] [--json out.json]
"""

from __future__ import annotations

import argparse
import os
import platform
import statistics
import sys
import time
from typing import Any

import numpy as np

from subsymbolic.io import atomic_write_json
from subsymbolic.planning import OriginalPlanner
from subsymbolic.planning.counted import CountedPlanner, TransitionModel, solve_values


def numpy_values(model: TransitionModel, goal: int, dead_end: float, tol: float) -> np.ndarray:
    """Plain value iteration on a dense transition array (Jacobi sweeps)."""
    n, n_a = model.n_units, model.n_actions
    P = np.zeros((n * n_a, n))
    pair = np.repeat(np.arange(n * n_a), np.diff(model.indptr))
    leave = 1.0 - model.stay
    P[pair, model.target] = model.prob * leave[pair]
    avail = np.diff(model.indptr) > 0
    P[np.arange(n * n_a), np.repeat(np.arange(n), n_a)] += np.where(avail, model.stay, 0.0)
    P = P.reshape(n, n_a, n)
    avail = avail.reshape(n, n_a)
    V = np.zeros(n)
    while True:
        Q = 1.0 + P @ V
        Q[~avail] = np.inf
        new = np.minimum(dead_end, Q.min(axis=1))
        new[goal] = 0.0
        if np.max(np.abs(new - V)) <= tol:
            return new
        V = new


def sparse_values(model: TransitionModel, goal: int, dead_end: float, tol: float) -> np.ndarray:
    """The same Jacobi value iteration with a scipy.sparse transition matrix."""
    from scipy import sparse

    n, n_a = model.n_units, model.n_actions
    counts = np.diff(model.indptr)
    avail = counts > 0
    pair = np.repeat(np.arange(n * n_a), counts)
    leave = 1.0 - model.stay
    rows = np.concatenate([pair, np.flatnonzero(avail)])
    cols = np.concatenate([model.target, np.flatnonzero(avail) // n_a])
    vals = np.concatenate([model.prob * leave[pair], model.stay[avail]])
    P = sparse.csr_matrix((vals, (rows, cols)), shape=(n * n_a, n))
    V = np.zeros(n)
    while True:
        Q = (1.0 + P @ V).reshape(n, n_a)
        Q[~avail.reshape(n, n_a)] = np.inf
        new = np.minimum(dead_end, Q.min(axis=1))
        new[goal] = 0.0
        if np.max(np.abs(new - V)) <= tol:
            return new
        V = new


def load_model(path: str | None) -> tuple[Any, str]:
    from subsymbolic.model import Model, train_model

    if path is not None:
        return Model.load(path), f"model directory {path}"
    from subsymbolic.exploration import explore_arena

    exp = explore_arena("lab", 2823, seed=20031)
    return train_model(exp), 'default configuration trained on explore_arena("lab", 2823, 20031)'


def median_us(f: Any, args: list[Any]) -> float:
    times = []
    for a in args:
        t0 = time.perf_counter()
        f(*a)
        times.append(time.perf_counter() - t0)
    return statistics.median(times) * 1e6


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--goals", type=int, default=200)
    parser.add_argument("--model", default=None)
    parser.add_argument("--json", default=None)
    args = parser.parse_args(argv)

    model, source = load_model(args.model)
    planner = CountedPlanner(
        model.som, model.links, model.predictor, **model.config.planner.counted.model_dump()
    )
    original = OriginalPlanner(model.som, model.links)
    tm = planner.model
    n = tm.n_units
    rng = np.random.default_rng(0)
    goals = rng.choice(n, size=min(args.goals, n), replace=False).tolist()
    starts = rng.integers(n, size=len(goals)).tolist()
    tol, dead = planner.tolerance, planner.dead_end_cost

    planner.plan_units(0, 1, rng)  # compile / load the kernels
    solve_values(tm, 0)

    def cold(s: int, g: int) -> None:
        planner._cache.clear()
        planner.plan_units(s, g, rng)

    cold_us = median_us(cold, list(zip(starts, goals, strict=True)))
    def warm(s: int, g: int) -> float:
        planner.values(g)  # the run's first replan solved it
        t0 = time.perf_counter()
        planner.plan_units(s, g, rng)
        return time.perf_counter() - t0

    warm_us = statistics.median(warm(s, g) for s, g in zip(starts, goals, strict=True)) * 1e6
    sweeps = []
    solve_times = []
    for g in goals:
        t0 = time.perf_counter()
        sweeps.append(solve_values(tm, g, dead_end_cost=dead, tol=tol)[2])
        solve_times.append(time.perf_counter() - t0)
    solve_us = statistics.median(solve_times) * 1e6
    few = goals[: max(5, len(goals) // 10)]
    numpy_us = median_us(lambda g: numpy_values(tm, g, dead, tol), [(g,) for g in few])
    sparse_us = median_us(lambda g: sparse_values(tm, g, dead, tol), [(g,) for g in few])
    worst = max(
        float(np.max(np.abs(numpy_values(tm, g, dead, tol) - solve_values(tm, g, tol=tol)[0])))
        for g in few[:5]
    )
    orig_us = median_us(original.plan_units, [(s, g, rng) for s, g in zip(starts, goals,
                                                                            strict=True)])
    rows = {
        "cold_replan_us": cold_us,
        "warm_replan_us": warm_us,
        "solve_values_us": solve_us,
        "median_sweeps": statistics.median(sweeps),
        "numpy_value_iteration_us": numpy_us,
        "numpy_over_cold": numpy_us / cold_us,
        "scipy_sparse_value_iteration_us": sparse_us,
        "sparse_over_cold": sparse_us / cold_us,
        "max_abs_difference_to_numpy": worst,
        "original_replan_us": orig_us,
    }
    print(f"counted planner, {source}")
    print(f"  {n} units, {model.links.n_links} links ({model.links.n_self_links} self-links), "
          f"{tm.n_outcomes} outcomes in the model (RBF fill: {planner.unobserved})")
    print(f"  cold replan (new goal)      {cold_us:9.1f} us   target <= 1000 us")
    print(f"  warm replan (same goal)     {warm_us:9.1f} us")
    sw = rows["median_sweeps"]
    print(f"  solve_values alone          {solve_us:9.1f} us   ({sw:.0f} sweeps)")
    print(f"  plain NumPy value iteration {numpy_us:9.1f} us   ratio NumPy / cold "
          f"{rows['numpy_over_cold']:.1f}x (max |dV| {worst:.1e})")
    print(f"  scipy.sparse value iteration {sparse_us:8.1f} us   ratio sparse / cold "
          f"{rows['sparse_over_cold']:.1f}x")
    print(f"  original planner replan     {orig_us:9.1f} us")
    load = os.getloadavg() if hasattr(os, "getloadavg") else (float("nan"),) * 3
    print(f"  load average {load[0]:.2f} {load[1]:.2f} {load[2]:.2f}; {platform.processor()}")
    if args.json:
        atomic_write_json(args.json, {"bench_counted": rows, "load": list(load)})
    return 0 if cold_us <= 1000 else 1


if __name__ == "__main__":
    sys.exit(main())
