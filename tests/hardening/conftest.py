"""Fixtures of the hardening tests: valid base files of every type a user can give, built once.

With ``-v`` (or more), also prints at the end of the session how many corrupted and hostile cases
were tried per file type, and per class of fault of issue 24 (:mod:`tally`)
(``pytest_terminal_summary``); a default or ``-q`` run stays quiet.
"""

from __future__ import annotations

import shutil
from pathlib import Path

import pytest
from fuzz_helpers import CASES, Target, copy_tree, totals
from tally import CAUSES

from subsymbolic.config import Config, config_to_toml, data_path, load_config
from subsymbolic.experiment.store import ResultsStore
from subsymbolic.exploration import Experience, explore_arena
from subsymbolic.io import atomic_write_json
from subsymbolic.model import Model
from subsymbolic.pipeline import RunDirectory
from subsymbolic.world import load_arena

FIXTURES = Path(__file__).resolve().parent.parent / "fixtures"


def synthetic_results(config: Config) -> list[dict[str, object]]:
    """A few valid run results, one per planner and task (the store's schema, see ``add``)."""
    results: list[dict[str, object]] = []
    for task in (1, 2):
        for planner in config.experiment.planners:
            complete = planner != "original"
            results.append(
                {
                    "task": task,
                    "planner": planner,
                    "run": 1,
                    "complete": complete,
                    "reason": "goal" if complete else "no-plan",
                    "actions": 4,
                    "sim_time_s": 12.5,
                    "final_distance_m": 0.2,
                    "final_heading_error_deg": float("nan"),
                    "guesses": 1,
                    "plans": 2,
                    "max_radius": 0,
                    "wall_s": 0.01,
                    "trajectory": [[3.0, 1.0, 1.5], [3.2, 1.0, 1.5]],
                    "actions_taken": [0, 2],
                    "radii": [0, 1],
                    "seed_key": f"t{task}-{planner}",
                }
            )
    return results


def _bind(rd: RunDirectory, *names: str) -> None:
    """Record ``names`` in the run directory's manifest, as if its phases had written them.

    (Through ``getattr``: these tests also run against the original tree, which has no manifest,
    to show that the issue-24 tests fail there.)
    """
    manifest = getattr(rd, "manifest", None)
    if manifest is not None:
        manifest.record(*names)


def _read_store(path: Path, fingerprint: str) -> object:
    with ResultsStore.open_readonly(path) as store:
        results = store.results()
    with ResultsStore(path, fingerprint) as store:
        keys = store.completed_keys()
    return results, keys


@pytest.fixture(scope="session")
def targets(
    tmp_path_factory: pytest.TempPathFactory, tiny_config: Config, tiny_model_dir: Path
) -> dict[str, Target]:
    """Every user-supplied file type, as a :class:`~fuzz_helpers.Target` over a working copy."""
    work = tmp_path_factory.mktemp("fuzz")
    cli_out = work / "cli_out"
    cli_out.mkdir()

    arena = work / "arena.toml"
    shutil.copyfile(data_path("arenas", "lab.toml"), arena)
    config = work / "config.toml"
    config.write_text(config_to_toml(tiny_config), encoding="utf-8")
    dataset = work / "dataset.npz"
    explore_arena("lab", 40, seed=5).save(dataset)
    log = work / "log.csv"
    shutil.copyfile(FIXTURES / "exploration" / "magellan_log.csv", log)
    model = copy_tree(tiny_model_dir, work / "model")

    run = work / "run"
    rd = RunDirectory(run, tiny_config)
    rd.tasks()
    copy_tree(tiny_model_dir, run / "model")
    fingerprint = tiny_config.fingerprint()
    with ResultsStore(run / "results.sqlite", fingerprint) as store:
        for result in synthetic_results(tiny_config):
            store.add(result)
    atomic_write_json(
        run / "timings.json",
        {"explore_s": 1.5, "train_s": 2.0, "runs": 6, "sim_time_s": 75.0, "executor": "serial"},
    )
    _bind(rd, "model", "timings.json")  # assembled here: the directory's own files
    store_dir = work / "store"
    store_dir.mkdir()
    shutil.copyfile(run / "results.sqlite", store_dir / "results.sqlite")

    map_cli = ["map", "show", model, "--out", cli_out / "map.png"]
    made = [
        Target(
            "arena.toml",
            arena,
            lambda: load_arena(arena),
            ["explore", "--arena", arena, "--steps", "1", "--out", cli_out / "e.npz"],
        ),
        Target("config.toml", config, lambda: load_config(config), ["config", "show", config]),
        Target(
            "dataset.npz", dataset, lambda: Experience.load(dataset), ["dataset", "info", dataset]
        ),
        Target(
            "log.csv",
            log,
            lambda: Experience.from_csv(log),
            ["import-log", log, "--out", cli_out / "log.npz"],
        ),
        *(
            Target(f"model/{name}", model / name, lambda: Model.load(model), map_cli)
            for name in ("model.json", "dataset.npz", "som.npz", "links.npz", "rbf.npz")
        ),
        Target("run/config.toml", run / "config.toml", lambda: RunDirectory(run), ["report", run],
               bind=lambda: _bind(rd, "config.toml")),
        Target(
            "run/tasks.json", run / "tasks.json", lambda: RunDirectory(run).tasks(),
            ["report", run], bind=lambda: _bind(rd, "tasks.json"),
        ),
        Target("run/timings.json", run / "timings.json", lambda: RunDirectory(run).timings(),
               bind=lambda: _bind(rd, "timings.json")),
        Target(
            "run/results.sqlite",
            store_dir / "results.sqlite",
            lambda: _read_store(store_dir / "results.sqlite", fingerprint),
            ["export", store_dir, "--out", cli_out / "results.csv"],
        ),
    ]
    for t in made:  # the base files are valid
        t.load()
    return {t.kind: t for t in made}


def pytest_terminal_summary(terminalreporter: pytest.TerminalReporter) -> None:
    """Print the number of cases tried per file type, only when the run is verbose (``-v``)."""
    if terminalreporter.config.get_verbosity() < 1:
        return
    if CAUSES:
        terminalreporter.section("hardening: cases per class of fault (issue 24)")
        for cause, n in sorted(CAUSES.items(), key=lambda kv: int(kv[0].split()[0])):
            terminalreporter.write_line(f"{cause:<44} {n:>5} cases")
        terminalreporter.write_line(
            f"{'all':<44} {sum(CAUSES.values()):>5} cases in {len(CAUSES)} classes"
        )
    if not CASES:
        return
    terminalreporter.section("hardening: corrupted and hostile cases tried")
    grand = 0
    for kind, outcomes in sorted(
        totals().items(), key=lambda kv: (kv[0].startswith("hostile"), kv[0])
    ):
        n = outcomes.get("refused", 0) + outcomes.get("accepted", 0)
        grand += n
        parts = ", ".join(f"{k} {v}" for k, v in sorted(outcomes.items()))
        terminalreporter.write_line(f"{kind:<36} {n:>5} cases ({parts})")
    terminalreporter.write_line(f"{'all':<36} {grand:>5} cases")
    terminalreporter.write_line(
        "refused: InputError (CLI: exit 2, one line); accepted: the corruption left a valid file"
    )
