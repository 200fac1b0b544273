"""Benchmark: training the paper's four RBF perception predictors (250/250/200/200 hidden units).

Data: ``explore_arena("lab", 2823, seed=1)`` when the exploration module works; otherwise a
synthetic sonar-like dataset of the same size (a rectangular room with two boxes, 16 single-ray
sonars, the paper's four actions and reset rule), and the script says which one it used.

For every action it reports the Numba training time (warm: the kernels are compiled before the
clock starts), the epochs until the stopping rule fired, the kept epoch, the training and
validation RMS (root mean squared error over samples and sensors, metres) and the validation RMS
of the mean predictor. Beside it runs the same algorithm as a plain NumPy loop (one sample at a
time, same random draws) for ``--numpy-epochs`` epochs only, checks that its weights equal the
Numba ones after those epochs, and extrapolates its time per epoch to the Numba epoch count.

Usage::

    python benchmarks/bench_rbf.py [--numpy-epochs 20] [--json results.json]
"""

from __future__ import annotations

import argparse
import math
import sys
import time
from pathlib import Path
from typing import Any

import numpy as np
from scipy.spatial.distance import cdist

from subsymbolic.actions import ACTION_NAMES
from subsymbolic.config import RbfConfig
from subsymbolic.io import atomic_write_json
from subsymbolic.prediction import PerceptionPredictor, RBFNetwork
from subsymbolic.prediction.network import _CHUNK_EPOCHS
from subsymbolic.prediction.predictor import _subsets

# ---------------------------------------------------------------------------------------------
# Data
# ---------------------------------------------------------------------------------------------

_ROOM = [
    ((0.0, 0.0), (6.0, 0.0)),
    ((6.0, 0.0), (6.0, 4.0)),
    ((6.0, 4.0), (0.0, 4.0)),
    ((0.0, 4.0), (0.0, 0.0)),
]
_BOXES = [((0.0, 1.0), (0.6, 1.8)), ((0.0, 2.6), (0.5, 3.1))]


def _segments() -> np.ndarray:
    segs: list[tuple[float, float, float, float]] = [(*a, *b) for a, b in _ROOM]
    for (x0, y0), (x1, y1) in _BOXES:
        segs += [(x0, y0, x1, y0), (x1, y0, x1, y1), (x1, y1, x0, y1), (x0, y1, x0, y0)]
    return np.array(segs, dtype=np.float64)


def _cast(segs: np.ndarray, x: float, y: float, angles: np.ndarray) -> np.ndarray:
    """Distance along each ray from (x, y) to the nearest segment (inf if none)."""
    dx, dy = np.cos(angles)[:, None], np.sin(angles)[:, None]
    ex, ey = (segs[:, 2] - segs[:, 0])[None, :], (segs[:, 3] - segs[:, 1])[None, :]
    wx, wy = (segs[:, 0] - x)[None, :], (segs[:, 1] - y)[None, :]
    den = dx * ey - dy * ex
    with np.errstate(divide="ignore", invalid="ignore"):
        t = (wx * ey - wy * ex) / den
        u = (wx * dy - wy * dx) / den
    hit = (np.abs(den) > 1e-12) & (t > 0) & (u >= 0) & (u <= 1)
    result: np.ndarray = np.where(hit, t, np.inf).min(axis=1)
    return result


def _wall_distance(segs: np.ndarray, x: float, y: float) -> float:
    p = np.array([x, y])
    a, b = segs[:, :2], segs[:, 2:]
    ab = b - a
    t = np.clip(np.einsum("ij,ij->i", p - a, ab) / np.einsum("ij,ij->i", ab, ab), 0, 1)
    return float(np.min(np.linalg.norm(a + t[:, None] * ab - p, axis=1)))


def _free(x: float, y: float) -> bool:
    if not (0.2 < x < 5.8 and 0.2 < y < 3.8):
        return False
    return all(
        not (x0 - 0.2 < x < x1 + 0.2 and y0 - 0.2 < y < y1 + 0.2) for (x0, y0), (x1, y1) in _BOXES
    )


def synthetic_sonar(steps: int, seed: int) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Random exploration of a 6 m x 4 m room with two boxes; returns (before, action, after)."""
    rng = np.random.default_rng(seed)
    segs = _segments()
    offsets = np.arange(16) * (2 * math.pi / 16)

    def sense(x: float, y: float, h: float) -> np.ndarray:
        r = _cast(segs, x, y, h + offsets)
        r = r + rng.normal(0.0, 0.01 + 0.01 * np.minimum(r, 5.0))
        return np.clip(r, 0.15, 5.0)

    def random_pose_near_wall() -> tuple[float, float, float]:
        while True:
            x, y = rng.uniform(0.2, 5.8), rng.uniform(0.2, 3.8)
            if _free(x, y) and 0.5 <= _wall_distance(segs, x, y) <= 1.5:
                return x, y, rng.uniform(-math.pi, math.pi)

    x, y, h = random_pose_near_wall()
    before, action, after = [], [], []
    p = sense(x, y, h)
    for _ in range(steps):
        a = int(rng.integers(4))
        if a < 2:
            sign = 1.0 if a == 0 else -1.0
            dist = 0.5 * (1 + rng.normal(0, 0.05))
            nx, ny = x, y
            for frac in np.linspace(0.05, 1.0, 20):
                tx, ty = x + sign * frac * dist * math.cos(h), y + sign * frac * dist * math.sin(h)
                if not _free(tx, ty):  # obstacle reflex: stop and move back 0.1 m
                    nx, ny = nx - sign * 0.1 * math.cos(h), ny - sign * 0.1 * math.sin(h)
                    if not _free(nx, ny):
                        nx, ny = x, y
                    break
                nx, ny = tx, ty
            x, y, h = nx, ny, h + rng.normal(0, math.radians(2))
        else:
            h += (1 if a == 2 else -1) * math.radians(40) * (1 + rng.normal(0, 0.05))
        q = sense(x, y, h)
        before.append(p)
        action.append(a)
        after.append(q)
        p = q
        if _wall_distance(segs, x, y) > 1.6:  # wandered off: reset near a wall
            x, y, h = random_pose_near_wall()
            p = sense(x, y, h)
    return np.array(before), np.array(action, dtype=np.int64), np.array(after)


def load_data(
    steps: int, seed: int, source: str = "auto"
) -> tuple[np.ndarray, np.ndarray, np.ndarray, str]:
    """The lab exploration (``source`` "lab", or "auto" when it works), else synthetic data."""
    why = "asked for"
    if source in ("auto", "lab"):
        try:
            from subsymbolic.exploration import explore_arena

            exp = explore_arena("lab", steps, seed=seed)
            return exp.before, exp.action, exp.after, f'explore_arena("lab", {steps}, seed={seed})'
        except Exception as e:  # the exploration module is another engineer's, maybe unfinished
            if source == "lab":
                raise
            why = f"lab failed: {type(e).__name__}: {e}"
    b, a, p = synthetic_sonar(steps, seed)
    return b, a, p, f"synthetic sonar-like data ({steps} steps, seed {seed}; {why})"


# ---------------------------------------------------------------------------------------------
# The same algorithm as a plain NumPy loop (same random draws as RBFNetwork.fit)
# ---------------------------------------------------------------------------------------------


def numpy_fit(
    net: RBFNetwork,
    X: np.ndarray,
    Y: np.ndarray,
    X_val: np.ndarray,
    Y_val: np.ndarray,
    rng: np.random.Generator,
    epochs: int,
) -> tuple[np.ndarray, float, float]:
    """Competitive learning + ``epochs`` delta-rule epochs, one sample at a time in NumPy.

    Returns the final weights ``(n_hidden, n_outputs)``, the competitive-learning seconds and the
    seconds per delta-rule epoch (including the per-epoch RMS evaluation).
    """
    n = len(X)
    t0 = time.perf_counter()
    centres = X[rng.choice(n, size=net.n_hidden, replace=False)].copy()
    iters = net.competitive_iterations
    orders = rng.permuted(np.tile(np.arange(n), (iters, 1)), axis=1)
    for t in range(iters):
        eta = max(net.eta_c_start - t * net.eta_c_step, 0.0)
        for i in orders[t]:
            w = int(np.argmin(((centres - X[i]) ** 2).sum(axis=1)))
            centres[w] += eta * (X[i] - centres[w])
    t_comp = time.perf_counter() - t0
    dist = cdist(centres, centres)
    np.fill_diagonal(dist, np.inf)
    sig = net.sigma_factor * dist.min(axis=1)
    phi = np.exp(-cdist(X, centres, "sqeuclidean") / (2 * sig**2))
    phi_val = np.exp(-cdist(X_val, centres, "sqeuclidean") / (2 * sig**2))
    W = rng.uniform(-net.weight_init, net.weight_init, size=(net.n_hidden, Y.shape[1]))
    t0 = time.perf_counter()
    done = 0
    while done < epochs:
        chunk = rng.permuted(np.tile(np.arange(n), (min(_CHUNK_EPOCHS, epochs - done), 1)), axis=1)
        for order in chunk:
            for i in order:
                o = phi[i] @ W
                W += np.outer(phi[i], net.eta_o * (Y[i] - o))
            np.sqrt(np.mean((phi @ W - Y) ** 2))
            np.sqrt(np.mean((phi_val @ W - Y_val) ** 2))
            done += 1
    return W, t_comp, (time.perf_counter() - t0) / epochs


# ---------------------------------------------------------------------------------------------
# Main
# ---------------------------------------------------------------------------------------------


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--steps", type=int, default=2823, help="exploration steps (paper: 2823)")
    parser.add_argument("--seed", type=int, default=1, help="exploration seed")
    parser.add_argument(
        "--data",
        choices=("auto", "lab", "synthetic"),
        default="auto",
        help="auto: the lab exploration if it works, else synthetic sonar-like data",
    )
    parser.add_argument("--fit-seed", type=int, default=0, help="seed of the RBF training")
    parser.add_argument(
        "--numpy-epochs", type=int, default=20, help="delta-rule epochs of the NumPy loop"
    )
    parser.add_argument("--bias", action="store_true", help="also train with a bias unit")
    parser.add_argument("--json", type=Path, default=None, help="write the results here")
    args = parser.parse_args(argv)

    before, action, after, source = load_data(args.steps, args.seed, args.data)
    print(f"data: {source}")
    counts = np.bincount(action, minlength=4)
    print(
        "triples per action: "
        + ", ".join(f"{n} {c}" for n, c in zip(ACTION_NAMES, counts, strict=True))
    )
    cfg = RbfConfig.model_validate({})

    # Warm-up: compile (or load from the cache) every kernel before timing.
    PerceptionPredictor(
        RbfConfig.model_validate(
            {
                "hidden_forward": 3,
                "hidden_backward": 3,
                "hidden_left": 3,
                "hidden_right": 3,
                "max_iterations": 3,
            }
        ),
        random_state=0,
    ).fit(before, action, after)

    t0, c0 = time.perf_counter(), time.process_time()
    pp = PerceptionPredictor(cfg, random_state=args.fit_seed).fit(before, action, after)
    total_s, total_cpu_s = time.perf_counter() - t0, time.process_time() - c0

    # Per-network timing and the NumPy comparison, on the predictor's own splits and streams.
    subsets, net_rngs, _ = _subsets(before, action, after, cfg, args.fit_seed)
    rows: list[dict[str, Any]] = []
    for sub, row, rng in zip(subsets, pp.report(), net_rngs, strict=True):
        a = sub.action
        t0, c0 = time.perf_counter(), time.process_time()
        net = RBFNetwork.from_config(row["hidden_units"], cfg, random_state=rng)
        net.fit(sub.X_train, sub.Y_train, sub.X_val, sub.Y_val)
        numba_s, numba_cpu_s = time.perf_counter() - t0, time.process_time() - c0
        assert net.n_iterations_ == row["stop_iteration"]  # same stream as inside the predictor

        seed_seq = np.random.SeedSequence(12345, spawn_key=(a,))
        capped = RBFNetwork.from_config(row["hidden_units"], cfg, random_state=None)
        capped.max_iterations = args.numpy_epochs
        capped.random_state = np.random.default_rng(seed_seq)
        capped.fit(sub.X_train, sub.Y_train, sub.X_val, sub.Y_val)
        W_np, comp_np_s, epoch_np_s = numpy_fit(
            capped,
            sub.X_train,
            sub.Y_train,
            sub.X_val,
            sub.Y_val,
            np.random.default_rng(seed_seq),
            args.numpy_epochs,
        )
        agree = float(np.max(np.abs(W_np - capped.weights_)))
        numpy_est_s = comp_np_s + epoch_np_s * net.n_iterations_
        bias_val = math.nan
        if args.bias:
            nb = RBFNetwork.from_config(row["hidden_units"], cfg, random_state=args.fit_seed)
            nb.bias = True
            nb.fit(sub.X_train, sub.Y_train, sub.X_val, sub.Y_val)
            bias_val = float(nb.history_["val_rms"][nb.best_iteration_])
        lstsq = RBFNetwork.from_config(row["hidden_units"], cfg, random_state=args.fit_seed)
        lstsq.solver = "lstsq"
        lstsq.fit(sub.X_train, sub.Y_train, sub.X_val, sub.Y_val)
        rows.append(
            {
                **row,
                "numba_s": numba_s,
                "numba_cpu_s": numba_cpu_s,
                "numba_ms_per_epoch": 1e3 * numba_s / max(net.n_iterations_, 1),
                "numpy_competitive_s": comp_np_s,
                "numpy_ms_per_epoch": 1e3 * epoch_np_s,
                "numpy_estimated_s": numpy_est_s,
                "speedup": numpy_est_s / numba_s,
                "numpy_vs_numba_max_abs_weight_diff": agree,
                "bias_val_rms": bias_val,
                "lstsq_val_rms": float(lstsq.history_["val_rms"][1]),
            }
        )

    print(
        f"\nfour paper-size networks, PerceptionPredictor.fit (warm, Numba): {total_s:.2f} s wall, "
        f"{total_cpu_s:.2f} s CPU (target: 10 s)"
    )
    head = (
        f"{'action':<9}{'units':>6}{'train':>6}{'val':>5}{'stop':>6}{'best':>6} {'reason':<9}"
        f"{'train m':>8}{'val m':>7}{'mean m':>7}{'numba s':>8}{'ms/ep':>7}{'numpy s*':>9}"
        f"{'ms/ep':>7}{'x':>6}{'|dW|':>9}{'lstsq m':>8}"
    )
    if args.bias:
        head += f"{'bias m':>7}"
    print(head)
    for r in rows:
        line = (
            f"{r['action']:<9}{r['hidden_units']:>6}{r['n_train']:>6}{r['n_val']:>5}"
            f"{r['stop_iteration']:>6}{r['best_iteration']:>6} {r['stop_reason']:<9}"
            f"{r['train_rms']:>8.3f}{r['val_rms']:>7.3f}{r['mean_val_rms']:>7.3f}"
            f"{r['numba_s']:>8.2f}{r['numba_ms_per_epoch']:>7.2f}{r['numpy_estimated_s']:>9.1f}"
            f"{r['numpy_ms_per_epoch']:>7.1f}{r['speedup']:>6.0f}"
            f"{r['numpy_vs_numba_max_abs_weight_diff']:>9.1e}{r['lstsq_val_rms']:>8.3f}"
        )
        if args.bias:
            line += f"{r['bias_val_rms']:>7.3f}"
        print(line)
    print(
        f"* NumPy: same algorithm one sample at a time, run for {args.numpy_epochs} epochs and "
        "extrapolated per epoch to the Numba epoch count (plus its competitive learning); |dW| "
        "is the largest weight difference to Numba after those epochs (same random draws)."
    )
    print(
        "RMS: sqrt(mean over samples and sensors of the squared error), metres; "
        "'mean m' = validation RMS of predicting the training mean."
    )
    if args.json is not None:
        atomic_write_json(
            args.json,
            {
                "benchmark": "rbf",
                "data": source,
                "total_numba_s": total_s,
                "total_numba_cpu_s": total_cpu_s,
                "numpy_epochs": args.numpy_epochs,
                "actions": rows,
            },
        )
        print(f"wrote {args.json}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
