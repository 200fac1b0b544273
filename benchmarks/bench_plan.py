"""Benchmark one replan (scent diffusion + plan extraction) against networkx in the same run.

Rows
----
* paper scale (900 units): the action-links of the real pipeline when it is installed (a 30x30
  map trained on ``explore_arena("lab", 2823, seed=1)``), else a random graph of ~1500 links;
  the median time of one replan between random connected start/goal pairs with

  - ``Searcher.path``: the Numba kernels with reused work buffers (scent with early exit at the
    start unit, climb, reset), returning link ids;
  - ``OriginalPlanner.plan_units``: the same plus building the :class:`Plan`;
  - goal-only scent: the plain procedure on the same Numba kernels as :func:`scent` and
    :func:`climb`, with preallocated buffers: scent from the goal alone until it reaches the
    start, climb, reset (no meeting in the middle);
  - ``scent`` + ``climb``: the allocating, validating pure functions;
  - ``networkx.shortest_path`` on the same ``DiGraph`` (bidirectional BFS), the peer;
  - ``NeighbourhoodPlanner.plan_units`` on pairs *without* a path (radius search), for scale;
* 10^6 units with about 3 links each (random graph): median ms per ``Searcher.path`` replan
  (and per goal-only scent).

Targets: <= 20 us per replan at paper scale, >= 10x faster than networkx, <= 100 ms at 10^6 units.

Usage::

    python benchmarks/bench_plan.py [--replans 3000] [--random] [--json results.json]
"""

from __future__ import annotations

import argparse
import platform
import statistics
import sys
import time
from collections.abc import Callable
from typing import Any

import networkx as nx
import numpy as np

from subsymbolic.io import atomic_write_json
from subsymbolic.planning import (
    ActionLinks,
    NeighbourhoodPlanner,
    OriginalPlanner,
    Searcher,
    climb,
    scent,
)
from subsymbolic.planning import _bfs_kernels as kernels


class _Torus:
    """A rows x cols toroidal grid (for the random graphs, which have no trained map)."""

    def __init__(self, rows: int, cols: int) -> None:
        self.rows, self.cols = rows, cols
        self.weights_ = np.zeros((rows * cols, 16))

    def bmu(self, x: np.ndarray) -> Any:
        raise NotImplementedError("the benchmark plans between units")

    def grid_distance(self, a: Any, b: Any) -> Any:
        a, b = np.asarray(a), np.asarray(b)
        dr = np.abs(a // self.cols - b // self.cols)
        dc = np.abs(a % self.cols - b % self.cols)
        return np.maximum(np.minimum(dr, self.rows - dr), np.minimum(dc, self.cols - dc))

    def neighbourhood(self, unit: int, radius: int) -> np.ndarray:
        return np.flatnonzero(self.grid_distance(unit, np.arange(self.rows * self.cols)) <= radius)


def random_links(n_units: int, n_triples: int, rng: np.random.Generator) -> ActionLinks:
    return ActionLinks.from_units(
        rng.integers(0, n_units, n_triples),
        rng.integers(0, 4, n_triples),
        rng.integers(0, n_units, n_triples),
        n_units,
    )


def paper_links(force_random: bool) -> tuple[Any, ActionLinks, str]:
    """Links of the real pipeline if it is there, else a random graph; and a description."""
    if not force_random:
        try:
            from subsymbolic.exploration import explore_arena
            from subsymbolic.perception.som import SelfOrganisingMap
        except ImportError as e:
            print(f"(real pipeline not available: {e}; using a random graph)")
        else:
            exp = explore_arena("lab", 2823, seed=1)
            perceptions = np.unique(np.concatenate([exp.before, exp.after]), axis=0)
            som = SelfOrganisingMap(rows=30, cols=30, random_state=1).fit(perceptions)
            links = ActionLinks.from_experience(exp.before, exp.action, exp.after, som)
            return som, links, 'real pipeline: 30x30 SOM on explore_arena("lab", 2823, seed=1)'
    links = random_links(900, 1500, np.random.default_rng(7))
    return _Torus(30, 30), links, "random graph: 1500 random triples over 900 units"


def connected_pairs(
    links: ActionLinks, n: int, rng: np.random.Generator, connected: bool = True
) -> list[tuple[int, int]]:
    """``n`` random (start, goal) pairs, start != goal, with (or without) a path."""
    searcher = Searcher.from_links(links)
    pairs: list[tuple[int, int]] = []
    for _ in range(200 * n):
        s, g = (int(u) for u in rng.integers(0, links.n_units, 2))
        if s != g and (searcher.path(s, g, rng) is not None) == connected:
            pairs.append((s, g))
            if len(pairs) == n:
                break
    return pairs


def median_us(
    fn: Callable[[int, int], object], pairs: list[tuple[int, int]], repeats: int = 3
) -> float:
    """Median wall time of ``fn(start, goal)`` over ``pairs``, in microseconds.

    Each call is timed alone; the smallest of ``repeats`` medians is kept (other processes on a
    shared machine only ever add time).
    """
    medians = []
    for _ in range(repeats):
        times = []
        for s, g in pairs:
            t0 = time.perf_counter_ns()
            fn(s, g)
            times.append(time.perf_counter_ns() - t0)
        medians.append(statistics.median(times) / 1e3)
    return min(medians)


class _GoalOnlyScent:
    """The plain procedure, on the Numba kernels with preallocated buffers: scent from the goal
    alone until it reaches the start (finishing that iteration), climb, reset."""

    def __init__(self, links: ActionLinks) -> None:
        n = links.n_units
        self.in_indptr = np.ascontiguousarray(links.in_indptr)
        self.in_source = np.ascontiguousarray(links.in_source)
        self.out_indptr = np.ascontiguousarray(links.out_indptr)
        self.out_target = np.ascontiguousarray(links.out_target)
        self.steps = np.full(n, -1, dtype=np.int32)
        self.queue = np.empty(n, dtype=np.int32)
        self.stop = np.full(n, -1, dtype=np.int8)  # 0 on the stop unit
        self.goal = np.zeros(1, dtype=np.int32)
        self.path = np.empty(n, dtype=np.int64)

    def __call__(self, start: int, goal: int, rng: np.random.Generator) -> object:
        self.goal[0] = goal
        self.stop[start] = 0
        n, hit = kernels.spread(
            self.in_indptr, self.in_source, self.goal, self.stop, self.steps, self.queue
        )
        self.stop[start] = -1
        ids = None
        if hit > 0:
            kernels.climb(
                self.steps, self.out_indptr, self.out_target, start, hit, rng.random(), self.path
            )
            ids = self.path[:hit].copy()
        kernels.reset(self.steps, self.queue, n)
        return ids


def digraph(links: ActionLinks) -> nx.DiGraph:
    g = nx.DiGraph()
    g.add_nodes_from(range(links.n_units))
    g.add_edges_from(zip(links.source.tolist(), links.target.tolist(), strict=True))
    return g


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.split("\n", 1)[0])
    parser.add_argument("--replans", type=int, default=3000, help="start/goal pairs per row")
    parser.add_argument("--random", action="store_true", help="use a random graph at paper scale")
    parser.add_argument("--scale-units", type=int, default=1_000_000)
    parser.add_argument("--scale-replans", type=int, default=30)
    parser.add_argument("--json", metavar="PATH", help="also write the figures as JSON")
    args = parser.parse_args(argv)

    rng = np.random.default_rng(2024)
    som, links, source = paper_links(args.random)
    print(f"paper scale: {source}")
    print(f"  {links}; units without incoming links: {links.units_without_incoming().size}")
    pairs = connected_pairs(links, args.replans, rng)
    searcher = Searcher.from_links(links)
    lengths = [len(p) for s, g in pairs if (p := searcher.path(s, g, rng)) is not None]
    print(f"  {len(pairs)} connected random start/goal pairs, plan length mean "
          f"{np.mean(lengths):.1f}, max {max(lengths)}")

    planner = OriginalPlanner(som, links)
    graph = digraph(links)
    plan_rng = np.random.default_rng(1)

    def run_searcher(s: int, g: int) -> object:
        return searcher.path(s, g, plan_rng)

    def run_planner(s: int, g: int) -> object:
        return planner.plan_units(s, g, plan_rng)

    goal_only = _GoalOnlyScent(links)

    def run_scent_only(s: int, g: int) -> object:
        return goal_only(s, g, plan_rng)

    def run_pure(s: int, g: int) -> object:
        steps = scent(links.in_indptr, links.in_source, links.n_units, g, stop_units=s)
        return climb(steps, links.out_indptr, links.out_target, links.out_action, s, plan_rng)

    def run_networkx(s: int, g: int) -> object:
        return nx.shortest_path(graph, s, g)

    for fn in (run_searcher, run_planner, run_scent_only, run_pure, run_networkx):  # warm-up, JIT
        median_us(fn, pairs[:50], 1)
    rows: dict[str, float] = {}
    for name, fn in (
        ("searcher", run_searcher),
        ("original_planner", run_planner),
        ("scent_only", run_scent_only),
        ("scent_climb", run_pure),
        ("networkx", run_networkx),
    ):
        rows[name] = median_us(fn, pairs)
    print(f"{'one replan, median':<38}{'us':>10}{'networkx / this':>18}")
    labels = {
        "searcher": "Searcher.path (kernels, reused buffers)",
        "original_planner": "OriginalPlanner.plan_units",
        "scent_only": "goal-only scent + climb (kernels)",
        "scent_climb": "scent + climb (allocating)",
        "networkx": "networkx.shortest_path",
    }
    for name, us in rows.items():
        print(f"{labels[name]:<38}{us:>10.2f}{rows['networkx'] / us:>17.1f}x")

    unconnected = connected_pairs(links, min(300, args.replans), rng, connected=False)
    hood = NeighbourhoodPlanner(som, links)
    if unconnected:
        hood_us = median_us(lambda s, g: hood.plan_units(s, g, plan_rng), unconnected)
        print(f"{'NeighbourhoodPlanner, no exact path':<38}{hood_us:>10.2f}"
              f"   ({len(unconnected)} pairs)")
    else:
        hood_us = float("nan")

    n_big = int(args.scale_units)
    t0 = time.perf_counter()
    big = random_links(n_big, 3 * n_big, np.random.default_rng(11))
    build_s = time.perf_counter() - t0
    big_pairs = connected_pairs(big, args.scale_replans, rng)
    big_searcher = Searcher.from_links(big)
    big_ms = median_us(lambda s, g: big_searcher.path(s, g, plan_rng), big_pairs, 1) / 1e3
    print(f"scale: {big} (built in {build_s:.1f} s)")
    big_goal_only = _GoalOnlyScent(big)
    big_scent_ms = median_us(lambda s, g: big_goal_only(s, g, plan_rng), big_pairs, 1) / 1e3
    print(f"{f'Searcher.path at {n_big:.0e} units':<38}{big_ms:>10.2f} ms   "
          f"({len(big_pairs)} connected pairs)")
    print(f"{f'goal-only scent at {n_big:.0e} units':<38}{big_scent_ms:>10.2f} ms")

    targets = {
        "paper_scale_us<=20": rows["searcher"] <= 20.0,
        "vs_networkx>=10x": rows["networkx"] / rows["searcher"] >= 10.0,
        "scale_ms<=100": big_ms <= 100.0,
    }
    print("targets:", ", ".join(f"{k}: {'met' if v else 'MISSED'}" for k, v in targets.items()))
    if args.json:
        atomic_write_json(
            args.json,
            {
                "source": source,
                "n_units": links.n_units,
                "n_links": links.n_links,
                "pairs": len(pairs),
                "median_us": rows,
                "ratio_networkx_over_searcher": rows["networkx"] / rows["searcher"],
                "ratio_networkx_over_planner": rows["networkx"] / rows["original_planner"],
                "neighbourhood_unconnected_us": hood_us,
                "scale": {
                    "n_units": n_big,
                    "n_links": big.n_links,
                    "median_ms": big_ms,
                    "goal_only_scent_median_ms": big_scent_ms,
                },
                "targets": targets,
                "python": sys.version.split()[0],
                "machine": platform.machine(),
                "networkx": nx.__version__,
                "numpy": np.__version__,
            },
        )
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
