"""Fake run functions for the experiment-layer tests (importable by worker processes).

Also a script: ``python experiment_fakes.py RUN_DIR N_TASKS N_RUNS SLEEP_S GATE_AFTER`` runs a
fake experiment loop into ``RUN_DIR`` (lock, store, resume), for the SIGKILL test.
"""

from __future__ import annotations

import os
import sys
import time
from pathlib import Path
from typing import Any

from subsymbolic.experiment.specs import RunSpec, experiment_specs

PLANNERS = ("original", "neighbourhood", "rbf")
FINGERPRINT = "fake-fingerprint-0001"


def fake_result(spec: RunSpec, root_seed: int, planners: tuple[str, ...]) -> dict[str, Any]:
    """A run result drawn from the run's own Generator only (deterministic per spec)."""
    rng = spec.rng(root_seed, planners)
    complete = bool(rng.random() < 0.7)
    reason = "goal" if complete else str(rng.choice(["no-plan", "timeout"]))
    n_actions = int(rng.integers(1, 30))
    trajectory = [[float(v) for v in rng.normal(size=3)] for _ in range(n_actions + 1)]
    return {
        "task": spec.task,
        "planner": spec.planner,
        "run": spec.run,
        "complete": complete,
        "reason": reason,
        "actions": n_actions,
        "sim_time_s": float(rng.uniform(0, 300)),
        "final_distance_m": float(rng.exponential(0.3)),
        "final_heading_error_deg": float(rng.uniform(0, 180)),
        "guesses": int(rng.integers(0, 5)),
        "plans": n_actions,
        "max_radius": int(rng.integers(0, 10)),
        "wall_s": float(rng.uniform(0, 2)),
        "trajectory": trajectory,
        "actions_taken": [int(a) for a in rng.integers(0, 4, size=n_actions)],
        "radii": [int(r) for r in rng.integers(0, 3, size=n_actions)],
        "start_pose": [float(v) for v in rng.uniform(0, 3, size=3)],
    }


def fake_run(payload: dict[str, Any], spec: RunSpec) -> dict[str, Any]:
    """Run function: optional sleep, optional gate (block from run index ``gate_after`` on)."""
    sleep_s = float(payload.get("sleep_s", 0.0))
    if sleep_s:
        time.sleep(sleep_s)
    gate_after = payload.get("gate_after")
    if gate_after is not None:
        index = payload["order"].index(spec.key)
        while index >= gate_after and not Path(payload["gate_file"]).exists():
            time.sleep(0.01)
    return fake_result(spec, payload["seed"], tuple(payload["planners"]))


def _first_attempt(payload: dict[str, Any], spec: RunSpec) -> bool:
    """True exactly once per spec (creates a marker file atomically)."""
    marker = Path(payload["marker_dir"]) / spec.key
    try:
        fd = os.open(marker, os.O_CREAT | os.O_EXCL | os.O_WRONLY)
    except FileExistsError:
        return False
    os.close(fd)
    return True


def flaky_run(payload: dict[str, Any], spec: RunSpec) -> dict[str, Any]:
    """Raises on the first attempt of every run, then behaves like :func:`fake_run`."""
    if _first_attempt(payload, spec):
        raise RuntimeError(f"transient failure of {spec.key}")
    return fake_run(payload, spec)


def dying_run(payload: dict[str, Any], spec: RunSpec) -> dict[str, Any]:
    """Kills its worker process on the first attempt of the run ``payload['victim']``."""
    if spec.key == payload["victim"] and _first_attempt(payload, spec):
        os._exit(3)
    return fake_run(payload, spec)


def broken_run(payload: dict[str, Any], spec: RunSpec) -> dict[str, Any]:
    """Always raises for the run ``payload['bad']``."""
    if spec.key == payload["bad"]:
        raise ValueError(f"bad input in {spec.key}")
    return fake_run(payload, spec)


def not_a_dict_run(payload: dict[str, Any], spec: RunSpec) -> Any:
    """Returns the wrong type."""
    return [spec.key]


def experiment_payload(n_tasks: int, n_runs: int, **extra: Any) -> dict[str, Any]:
    specs = experiment_specs(n_tasks, n_runs, PLANNERS)
    return {"seed": 1234, "planners": PLANNERS, "order": [s.key for s in specs], **extra}


def main(argv: list[str]) -> int:
    """The fake experiment loop: lock the directory, open the store, run what is missing."""
    from subsymbolic.experiment.executors import Execution, run_pending
    from subsymbolic.experiment.store import ResultsStore, acquire_lock

    run_dir, n_tasks, n_runs, sleep_s, gate_after = argv
    gate = None if gate_after == "none" else int(gate_after)
    payload = experiment_payload(
        int(n_tasks),
        int(n_runs),
        sleep_s=float(sleep_s),
        gate_after=gate,
        gate_file=str(Path(run_dir) / "gate"),
    )
    specs = experiment_specs(int(n_tasks), int(n_runs), PLANNERS)
    with acquire_lock(run_dir), ResultsStore(run_dir, FINGERPRINT, '{"fake": true}') as store:
        made = run_pending(fake_run, payload, specs, store, execution=Execution("serial"))
    print(made)
    return 0


if __name__ == "__main__":
    sys.exit(main(sys.argv[1:]))
