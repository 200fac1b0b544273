"""Compile the RBF, planner and model-summary kernels in a helper process while the robot explores.

With an empty Numba cache (a fresh install, or ``NUMBA_CACHE_DIR`` pointing at a new folder),
``reproduce`` would compile its kernels one phase at a time, each on the critical path: the
world's while exploring, then the map's, the RBF networks' and the planners'. Exploration and
training use one core, so :func:`start` compiles on the other, in a second process, the kernels
the main process needs *later*, on a tiny synthetic dataset with the same array types as the real
one. That process writes them to Numba's on-disk cache (every kernel has ``cache=True``); the
main process then loads them instead of compiling. The work is split so that neither core waits:

* the main process compiles the world's kernels (it explores at once);
* the helper compiles, in the order they are needed, the map's training kernel -- then announces
  the stage ``"map"`` (:data:`MAP_STAGE`) --, the best-matching-unit kernel (the links), the RBF
  training kernels and those of the model summary (computed when the model is saved) -- then
  announces ``"rbf"`` (:data:`RBF_STAGE`) -- and then the kernels of the planners and of the
  task checks, needed only after training (in ``reproduce``, after the Fig. 6 sweep).

:meth:`Precompiler.wait` with a stage (called just before the map, and again before the RBF
networks, are trained) returns once that stage's kernels are in the cache; without a stage
(called before the tasks and the experiment's workers) once the helper has finished. Nothing
it computes is used: the results of the run are the same with or without it. When the cache
already holds the kernels, no process is started. ``SUBSYMBOLIC_PRECOMPILE=0`` turns it off.

Run as ``python -m subsymbolic._precompile`` it compiles in the foreground, printing each stage
as it is reached.
"""

from __future__ import annotations

import os
import subprocess
import sys
import threading
import time
from collections.abc import Callable
from pathlib import Path
from typing import IO, Any

#: Seconds :meth:`Precompiler.wait` waits at most (then the caller compiles what is missing).
WAIT_S = 120.0
#: The stage announced once the map's training kernel is cached; ``train_model`` reports it as
#: the map's training starts.
MAP_STAGE = "map"
#: The stage announced once the kernels the rest of training needs are cached (best matching
#: units, RBF training, the model summary); ``train_model`` reports it as the RBF phase starts.
RBF_STAGE = "rbf"
#: The last stage: every kernel of :func:`compile_now` is cached.
DONE_STAGE = "done"

#: ``(module, kernel)`` of a few kernels of each stage of :func:`compile_now`: the helper is
#: started only when one of them is missing from the cache.
_WITNESSES: tuple[tuple[str, str], ...] = (
    ("subsymbolic.perception._som_kernels", "train_online"),
    ("subsymbolic.perception._som_kernels", "best_units"),
    ("subsymbolic.perception._som_kernels", "best_two_units"),
    ("subsymbolic.prediction._rbf_kernels", "delta_rule_epochs"),
    ("subsymbolic.prediction._rbf_kernels", "competitive_learning"),
    ("subsymbolic.planning._bfs_kernels", "path"),
    ("subsymbolic.planning._bfs_kernels", "staged_path"),
    ("subsymbolic.world._kernels", "ray_first_hit"),
)


def _index_paths() -> list[Path] | None:
    """The cache index files of the witness kernels that exist (None: cannot be told)."""
    import importlib

    paths: list[Path] = []
    for module_name, name in _WITNESSES:
        try:
            dispatcher: Any = getattr(importlib.import_module(module_name), name)
            paths.append(Path(dispatcher._cache._cache_file._index_path))
        except (AttributeError, ImportError):
            continue  # renamed or not a cached Numba kernel: not a witness
    return paths or None


def kernels_cached() -> bool:
    """Whether Numba's cache already holds the kernels (or whether that cannot be told).

    Examples
    --------
    >>> isinstance(kernels_cached(), bool)
    True
    """
    paths = _index_paths()
    return paths is None or all(p.exists() for p in paths)


def compile_now(stage: Callable[[str], None] | None = None) -> None:
    """Compile (or load) the kernels of the helper's stages on a tiny synthetic dataset.

    ``stage(name)`` is told :data:`MAP_STAGE` once the map's training kernel is compiled,
    :data:`RBF_STAGE` once the kernels the rest of training needs (best matching units, RBF
    training, the model summary saved with it) are, and :data:`DONE_STAGE` at the end.
    """
    import numpy as np

    from subsymbolic.config import load_config
    from subsymbolic.exploration import Experience
    from subsymbolic.model import Model, distinct_perceptions
    from subsymbolic.perception.som import SelfOrganisingMap
    from subsymbolic.planning import ActionLinks
    from subsymbolic.prediction import PerceptionPredictor
    from subsymbolic.world import _kernels as world_kernels

    tell = stage or (lambda _name: None)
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
    # what training does: the map (two epochs of a 4 x 4 map), its quantisation error (on a
    # fresh array), the links, then the four RBF networks
    som = SelfOrganisingMap.from_config(config.som, random_state=0)
    som.fit(distinct_perceptions(experience))
    tell(MAP_STAGE)
    som.quantisation_error(distinct_perceptions(experience))
    links = ActionLinks.from_experience(experience.before, experience.action, experience.after, som)
    predictor = PerceptionPredictor.from_config(config.rbf, random_state=rng)
    predictor.fit(experience.before, experience.action, experience.after)
    model = Model(config, experience, som, links, predictor)
    model.summary()  # saving the model computes it (map errors on the read-only dataset)
    tell(RBF_STAGE)
    # planners over a sparse graph (the links of 12 triples): between every pair of units, some
    # with a known path, some without, so that every search kernel runs
    few = slice(0, 12)
    sparse = ActionLinks.from_experience(before[few], experience.action[few], after[few], som)
    model = Model(config, experience, som, sparse, predictor)
    for name in config.experiment.planners:
        planner: Any = model.planner(name)
        planner.plan(before[0], before[1], rng)
        for start_unit in range(som.n_units):
            for goal_unit in range(som.n_units):
                planner.plan_units(start_unit, goal_unit, rng)
    # the task checks (a start or goal must lie inside the arena)
    world_kernels.ray_first_hit(
        0.0, 0.0, 1.0, 0.0, np.array([[1.0, -1.0, 1.0, 1.0]]), np.zeros((0, 3))
    )
    tell(DONE_STAGE)


class Precompiler:
    """The helper process started by :func:`start`, and the stages it has announced.

    Parameters
    ----------
    process
        The helper, writing one stage name per line to its standard output.
    """

    def __init__(self, process: subprocess.Popen[bytes]) -> None:
        self.process = process
        self._reached: set[str] = set()
        self._changed = threading.Condition()
        self._reader = threading.Thread(target=self._read, args=(process.stdout,), daemon=True)
        self._reader.start()

    def _read(self, stream: IO[bytes] | None) -> None:
        if stream is not None:
            for line in stream:
                with self._changed:
                    self._reached.add(line.decode("ascii", "replace").strip())
                    self._changed.notify_all()
            stream.close()
        self.process.wait()
        with self._changed:
            self._reached.add("")  # the end of the output: nothing more will come
            self._changed.notify_all()

    def wait(self, stage: str | None = None, timeout_s: float = WAIT_S) -> bool:
        """Wait (at most ``timeout_s``) until the helper reached ``stage`` (None: until it has
        compiled everything); whether it did. A helper that fails or is late only costs the
        caller the compilation it would have done anyway; one still running when waiting for
        its end times out is stopped.
        """
        goal = DONE_STAGE if stage is None else stage
        deadline = time.monotonic() + timeout_s
        with self._changed:
            while goal not in self._reached and "" not in self._reached:
                left = deadline - time.monotonic()
                if left <= 0.0:
                    break
                self._changed.wait(left)
            reached = goal in self._reached
        if stage is None and not reached and self.process.poll() is None:
            self.process.kill()  # the reader thread collects it
        return reached


def start() -> Precompiler | None:
    """Start compiling in a helper process, unless the cache holds the kernels already."""
    if os.environ.get("SUBSYMBOLIC_PRECOMPILE", "1") == "0" or kernels_cached():
        return None
    try:
        process = subprocess.Popen(
            [sys.executable, "-m", "subsymbolic._precompile"],
            stdin=subprocess.DEVNULL,
            stdout=subprocess.PIPE,
            stderr=subprocess.DEVNULL,
        )
    except OSError:
        return None
    return Precompiler(process)


def _announce(name: str) -> None:
    print(name, flush=True)


if __name__ == "__main__":
    compile_now(_announce)
