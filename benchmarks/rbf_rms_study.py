"""Why the RBF networks' validation RMS rises with hidden units (issue 20): measurements.

Trains the paper's networks (``[rbf]`` defaults) on a run directory's exploration with the same
splits and streams as the Fig. 6 sweep (``rbf_sweep.csv``), and prints per size:

1. the sweep's numbers again (validation / training RMS, epochs, kept epoch) and the samples per
   centre;
2. the widths and the activations on the validation inputs: median sigma, median distance of a
   validation input to its nearest centre, the largest and the summed activation per input, the
   share of inputs no unit covers (largest activation below 0.1), and the RMS on covered and
   uncovered inputs;
3. what the network outputs where nothing fires: the mean output norm against the targets';
4. the same centres and widths with the closed-form least-squares output layer (the delta rule's
   learning rate and stopping taken out), and the variants the paper leaves open: a bias unit,
   wider units (``sigma_factor`` 1 and 2), normalised activations, standardised inputs --
   each with the delta rule as the paper trains it;
5. the baselines (mean, no change, kNN) of :mod:`subsymbolic.prediction.baselines`.

Usage::

    python benchmarks/rbf_rms_study.py RUN_DIR [--actions forward,left] [--sizes 10,50,250]

``RUN_DIR`` holds ``dataset.npz`` and ``config.toml`` (e.g. a ``subsymbolic reproduce`` output).
It takes a few minutes on two cores (every variant trains with the delta rule).
"""

from __future__ import annotations

import argparse
import math
import time
from pathlib import Path
from typing import Any

import numpy as np

from subsymbolic.actions import ACTION_NAMES
from subsymbolic.config import RbfConfig, load_config
from subsymbolic.experience import Experience
from subsymbolic.prediction.baselines import baseline_rms
from subsymbolic.prediction.network import RBFNetwork
from subsymbolic.prediction.predictor import _subsets
from subsymbolic.prediction.rbf_math import gaussian_activations, rms
from subsymbolic.presets import SWEEP_SIZES
from subsymbolic.seeding import phase_rng


def _network(size: int, cfg: RbfConfig, rng: np.random.Generator, **changes: Any) -> RBFNetwork:
    net = RBFNetwork.from_config(size, cfg, random_state=rng)
    return net.set_params(**changes) if changes else net


def _copy_rng(rng: np.random.Generator) -> np.random.Generator:
    """A Generator in the same state (each variant starts from the cell's stream)."""
    out = np.random.Generator(type(rng.bit_generator)())
    out.bit_generator.state = rng.bit_generator.state
    return out


def _diagnose(net: RBFNetwork, X_val: np.ndarray, Y_val: np.ndarray) -> dict[str, float]:
    phi = gaussian_activations(X_val, net.centres_, net.sigmas_)
    top = phi.max(axis=1)
    covered = top >= 0.1
    pred = net.predict(X_val)
    d_near = np.sqrt(((X_val[:, None, :] - net.centres_[None]) ** 2).sum(-1)).min(axis=1)
    return {
        "sigma_med": float(np.median(net.sigmas_)),
        "d_near_med": float(np.median(d_near)),
        "max_phi_med": float(np.median(top)),
        "sum_phi_med": float(np.median(phi.sum(axis=1))),
        "uncovered": float(np.mean(~covered)),
        "rms_covered": rms(pred[covered], Y_val[covered]) if covered.any() else math.nan,
        "rms_uncovered": rms(pred[~covered], Y_val[~covered]) if (~covered).any() else math.nan,
        "out_norm": float(np.linalg.norm(pred, axis=1).mean()),
        "target_norm": float(np.linalg.norm(Y_val, axis=1).mean()),
    }


class _Normalised(RBFNetwork):
    """Normalised activations ``phi_k / sum_j phi_j`` (a reading the paper does not exclude)."""

    def _activations(self, X: np.ndarray) -> np.ndarray:
        phi = super()._activations(X)
        total = phi.sum(axis=1, keepdims=True)
        return np.divide(phi, total, out=np.zeros_like(phi), where=total > 0)


def _fit(net: RBFNetwork, sub: Any, scale: tuple[np.ndarray, np.ndarray] | None = None) -> float:
    Xt, Xv = sub.X_train, sub.X_val
    if scale is not None:
        mu, sd = scale
        Xt, Xv = (Xt - mu) / sd, (Xv - mu) / sd
    net.fit(Xt, sub.Y_train, Xv, sub.Y_val)
    return float(net.history_["val_rms"][net.best_iteration_])


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("run_dir", type=Path)
    parser.add_argument("--actions", default=",".join(ACTION_NAMES))
    parser.add_argument("--sizes", default=",".join(str(s) for s in SWEEP_SIZES))
    args = parser.parse_args()
    config = load_config(args.run_dir / "config.toml")
    cfg = config.rbf
    exp = Experience.load(args.run_dir / "dataset.npz")
    sizes = [int(s) for s in args.sizes.split(",")]
    actions = [ACTION_NAMES.index(a) for a in args.actions.split(",")]
    subsets, net_rngs, _ = _subsets(
        exp.before, exp.action, exp.after, cfg, phase_rng(config.seed, "rbf")
    )
    hidden = cfg.hidden_units()
    t0 = time.perf_counter()
    for a in actions:
        sub, base = subsets[a], net_rngs[a]
        children = base.spawn(len(sizes))  # the sweep's streams (the configured size: base)
        b = baseline_rms(sub.X_train, sub.Y_train, sub.X_val, sub.Y_val)
        print(f"\n== {ACTION_NAMES[a]}: {sub.n_train} training, {sub.n_val} validation triples")
        print(f"baselines (validation RMS, m): mean {b.mean:.3f}  no change {b.no_change:.3f}  "
              f"kNN {b.knn:.3f} (k = {b.knn_k})")
        print("size  per-centre  val    train  epochs best | sigma  d_near maxphi sumphi "
              "uncov  rms_cov rms_unc  |out| |target| | lstsq  bias   sig1   sig2   norm   std")
        mu = sub.X_train.mean(axis=0)
        sd = sub.X_train.std(axis=0)
        sd = np.where(sd > 0, sd, 1.0)
        for size, child in zip(sizes, children, strict=True):
            if size > sub.n_train:
                continue
            rng = base if size == hidden[a] else child
            state = _copy_rng(rng)
            paper = _network(size, cfg, _copy_rng(state))
            val = _fit(paper, sub)
            train = float(paper.history_["train_rms"][paper.best_iteration_])
            d = _diagnose(paper, sub.X_val, sub.Y_val)
            variants = [
                _fit(_network(size, cfg, _copy_rng(state), solver="lstsq"), sub),
                _fit(_network(size, cfg, _copy_rng(state), bias=True), sub),
                _fit(_network(size, cfg, _copy_rng(state), sigma_factor=1.0), sub),
                _fit(_network(size, cfg, _copy_rng(state), sigma_factor=2.0), sub),
                _fit(_Normalised.from_config(size, cfg, random_state=_copy_rng(state)), sub),
                _fit(_network(size, cfg, _copy_rng(state)), sub, scale=(mu, sd)),
            ]
            print(
                f"{size:4d}  {sub.n_train / size:9.1f}  {val:.3f}  {train:.3f}  "
                f"{paper.n_iterations_:5d} {paper.best_iteration_:4d} | "
                f"{d['sigma_med']:.3f}  {d['d_near_med']:.3f}  {d['max_phi_med']:.3f}  "
                f"{d['sum_phi_med']:.3f}  {d['uncovered']:.2f}   {d['rms_covered']:.3f}   "
                f"{d['rms_uncovered']:.3f}  {d['out_norm']:.2f}  {d['target_norm']:.2f}  | "
                + "  ".join(f"{v:.3f}" for v in variants)
            )
    print(f"\n({time.perf_counter() - t0:.0f} s)")


if __name__ == "__main__":
    main()
