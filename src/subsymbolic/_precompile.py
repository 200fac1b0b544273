"""Compile the training and planning kernels in a helper process while the robot explores.

With an empty Numba cache (a fresh install, or ``NUMBA_CACHE_DIR`` pointing at a new folder),
``reproduce`` would compile its kernels one phase at a time: the world's while exploring, then
the map's, the RBF networks' and the planners' while training. Exploration uses one core, so
:func:`start` compiles the others at the same time in a second process, on a tiny synthetic
dataset with the same array types as the real one; that process writes them to Numba's on-disk
cache (every kernel has ``cache=True``) and :meth:`Precompiler.wait`, called before training,
waits for it, so training loads them instead of compiling. Nothing it computes is used: the
results of the run are the same with or without it. When the cache already holds the kernels, no
process is started. ``SUBSYMBOLIC_PRECOMPILE=0`` turns it off.

Run as ``python -m subsymbolic._precompile`` it compiles in the foreground.
"""

from __future__ import annotations

import os
import subprocess
import sys
from pathlib import Path
from typing import Any

#: Seconds :meth:`Precompiler.wait` waits at most (then training compiles what is missing).
WAIT_S = 120.0


def _index_paths() -> list[Path] | None:
    """The cache index files of a few kernels of each module compiled here (None: unknown)."""
    try:
        from subsymbolic.perception import _som_kernels
        from subsymbolic.planning import diffusion
        from subsymbolic.prediction import _rbf_kernels

        dispatchers: list[Any] = [
            _som_kernels.train_online,
            _som_kernels.best_units,
            _rbf_kernels.delta_rule_epochs,
            _rbf_kernels.competitive_learning,
            diffusion._spread,
        ]
        return [Path(d._cache._cache_file._index_path) for d in dispatchers]
    except (AttributeError, ImportError):
        return None


def kernels_cached() -> bool:
    """Whether Numba's cache already holds the kernels (or whether that cannot be told).

    Examples
    --------
    >>> isinstance(kernels_cached(), bool)
    True
    """
    paths = _index_paths()
    return paths is None or all(p.exists() for p in paths)


def compile_now() -> None:
    """Compile (or load) the map, link, RBF and planner kernels on a tiny synthetic dataset."""
    import numpy as np

    from subsymbolic.config import load_config
    from subsymbolic.exploration import Experience
    from subsymbolic.model import train_model

    rng = np.random.default_rng(0)
    n = 160
    before = rng.uniform(0.2, 3.0, (n, 16))
    after = np.roll(before, 1, axis=1)
    experience = Experience(
        before=before,
        action=np.arange(n) % 4,
        after=after,
        pose_before=np.zeros((n, 3)),
        pose_after=np.zeros((n, 3)),
        reset=np.zeros(n, dtype=bool),
        duration_s=np.full(n, 3.0),
        metadata={"source": "simulation"},
    )
    config = load_config(
        overrides=[
            "som.rows=4",
            "som.cols=4",
            "som.epochs=2",
            "som.radius_start=2",
            "rbf.hidden_forward=5",
            "rbf.hidden_backward=5",
            "rbf.hidden_left=5",
            "rbf.hidden_right=5",
            "rbf.max_iterations=3",
        ]
    )
    model = train_model(experience, config)
    for name in config.experiment.planners:
        planner: Any = model.planner(name)
        planner.plan(before[0], before[1], rng)
        planner.plan_units(0, 1, rng)


class Precompiler:
    """The helper process started by :func:`start`."""

    def __init__(self, process: subprocess.Popen[bytes]) -> None:
        self.process = process

    def wait(self, timeout_s: float = WAIT_S) -> bool:
        """Wait until it has finished (at most ``timeout_s``); whether it succeeded."""
        try:
            return self.process.wait(timeout=timeout_s) == 0
        except subprocess.TimeoutExpired:
            self.process.kill()
            self.process.wait()
            return False


def start() -> Precompiler | None:
    """Start compiling in a helper process, unless the cache holds the kernels already."""
    if os.environ.get("SUBSYMBOLIC_PRECOMPILE", "1") == "0" or kernels_cached():
        return None
    try:
        process = subprocess.Popen(
            [sys.executable, "-m", "subsymbolic._precompile"],
            stdin=subprocess.DEVNULL,
            stdout=subprocess.DEVNULL,
            stderr=subprocess.DEVNULL,
        )
    except OSError:
        return None
    return Precompiler(process)


if __name__ == "__main__":
    compile_now()
