"""Extending a run directory (``--extend``): which differences are sound, and that an extended
directory holds exactly what a fresh directory of the larger configuration holds."""

from __future__ import annotations

import json
from pathlib import Path
from typing import Any

import pytest

from subsymbolic.config import Config, load_config
from subsymbolic.errors import InputError
from subsymbolic.experiment import extend as extend_module
from subsymbolic.experiment.executors import Execution
from subsymbolic.experiment.extend import examine, extend_run_directory, extendable, mismatch_text
from subsymbolic.experiment.lock import acquire_lock
from subsymbolic.experiment.manifest import model_content_hash
from subsymbolic.experiment.store import ResultsStore
from subsymbolic.pipeline import RunDirectory
from tiny_setup import TINY_OVERRIDES

#: Seed 3's second tiny task has a goal heading that does not survive tasks.json's degrees bit
#: for bit, so the tests also check that runs made after reading the tasks back are unchanged.
BASE = [*TINY_OVERRIDES, "seed=3"]
#: The larger experiment every source below is extended to.
TARGET = [*BASE, "experiment.tasks=3", "experiment.runs=4"]
PLANNERS = "experiment.planners=['original', 'neighbourhood', 'rbf']"


def _cfg(*overrides: str) -> Config:
    return load_config(overrides=list(overrides))


def _rows(rd: RunDirectory) -> list[dict[str, Any]]:
    """The stored runs as exported, less the two wall-clock fields."""
    return [{k: v for k, v in r.items() if k not in ("wall_s", "committed_utc")}
            for r in rd.results()]


def _snapshot(root: Path) -> dict[str, bytes]:
    return {str(p.relative_to(root)): p.read_bytes() for p in sorted(root.rglob("*"))
            if p.is_file()}


@pytest.fixture(scope="module")
def fresh(tmp_path_factory: pytest.TempPathFactory) -> RunDirectory:
    """A fresh directory of the target configuration, run once."""
    rd = RunDirectory(tmp_path_factory.mktemp("fresh") / "run", _cfg(*TARGET, PLANNERS))
    assert rd.experiment(execution=Execution("serial")) == 3 * 4 * 3
    return rd


@pytest.fixture(scope="module")
def small(tmp_path_factory: pytest.TempPathFactory) -> Path:
    """A finished directory of the brief's small experiment (3 tasks x 2 runs), read-only."""
    rd = RunDirectory(tmp_path_factory.mktemp("small") / "run",
                      _cfg(*BASE, "experiment.tasks=3", "experiment.runs=2"))
    assert rd.experiment(execution=Execution("serial")) == 18
    return rd.path


def _copy(src: Path, dst: Path) -> Path:
    import shutil

    shutil.copytree(src, dst)
    return dst


# -- which differences are sound -------------------------------------------------------------------


@pytest.mark.parametrize(
    ("old", "new"),
    [
        (["experiment.runs=2"], ["experiment.runs=4"]),
        (["experiment.tasks=2"], ["experiment.tasks=5"]),
        (["experiment.planners=['original']"], ["experiment.planners=['original', 'rbf']"]),
        (["experiment.task_poses=[[[3.0, 1.0, 90], [3.8, 1.5, 0]]]"],
         ["experiment.task_poses=[[[3.0, 1.0, 90], [3.8, 1.5, 0]], "
          "[[2.0, 1.0, 0], [3.0, 2.0, 90]]]"]),
        (["experiment.far_from_goal_m=0.5"], ["experiment.far_from_goal_m=0.8"]),
        (["experiment.runs=2", "experiment.tasks=1"], ["experiment.runs=3", "experiment.tasks=2"]),
    ],
)
def test_sound_differences(old: list[str], new: list[str]) -> None:
    diffs = examine(_cfg(*old), _cfg(*new))
    assert diffs and all(d.sound for d in diffs)
    assert extendable(_cfg(*old), _cfg(*new))


@pytest.mark.parametrize(
    ("old", "new", "key", "why"),
    [
        (["experiment.runs=4"], ["experiment.runs=2"], "experiment.runs", "fewer runs"),
        (["experiment.tasks=4"], ["experiment.tasks=2"], "experiment.tasks", "fewer tasks"),
        (["experiment.planners=['original', 'rbf']"],
         ["experiment.planners=['rbf', 'original']"], "experiment.planners", "position"),
        (["experiment.planners=['original', 'rbf']"],
         ["experiment.planners=['original', 'neighbourhood', 'rbf']"], "experiment.planners",
         "append the new ones"),
        (["experiment.planners=['original', 'rbf']"], ["experiment.planners=['original']"],
         "experiment.planners", "rbf would be dropped"),
        (["experiment.task_poses=[[[3.0, 1.0, 90], [3.8, 1.5, 0]]]"],
         ["experiment.task_poses=[[[3.0, 1.0, 80], [3.8, 1.5, 0]]]"], "experiment.task_poses",
         "tasks would change"),
        (["experiment.task_poses=[[[3.0, 1.0, 90], [3.8, 1.5, 0]]]", "experiment.tasks=1"],
         ["experiment.task_poses=[[[3.0, 1.0, 90], [3.8, 1.5, 0]]]", "experiment.tasks=2"],
         "experiment.tasks", "not used"),
        (["seed=1"], ["seed=2"], "seed", "root seed"),
        (["experiment.time_limit_s=100"], ["experiment.time_limit_s=200"],
         "experiment.time_limit_s", "time limit"),
        (["experiment.min_task_separation_m=0.5"], ["experiment.min_task_separation_m=0.7"],
         "experiment.min_task_separation_m", "tasks are drawn"),
        (["som.rows=10"], ["som.rows=12"], "som.rows", "map"),
        (["rbf.hidden_forward=10"], ["rbf.hidden_forward=12"], "rbf.hidden_forward", "sweep"),
        (["exploration.steps=500"], ["exploration.steps=600"], "exploration.steps", "dataset"),
        (["arena=lab"], ["arena=office"], "arena", "arena"),
        (["planner.counted.prior=1.0"], ["planner.counted.prior=2.0"], "planner.counted.prior",
         "planners"),
    ],
)
def test_unsound_differences_say_why(old: list[str], new: list[str], key: str, why: str) -> None:
    a, b = _cfg(*old), _cfg(*new)
    [diff] = [d for d in examine(a, b) if d.key == key]
    assert not diff.sound
    assert why in str(diff.reason)
    assert not extendable(a, b)
    text = mismatch_text(a, b, extend=True)
    assert text.startswith("cannot extend the run directory")
    assert f"{key}: {diff.reason}" in text


def test_the_messages_say_how_to_go_on() -> None:
    small, large, other = _cfg("experiment.runs=2"), _cfg("experiment.runs=4"), _cfg("seed=5")
    sound = mismatch_text(small, large, "runs/x")
    assert "experiment.runs 2 (directory) -> 4 (now)" in sound
    assert "add --extend" in sound and "--config runs/x/config.toml" in sound
    unsound = mismatch_text(small, other, "runs/x")
    assert "--extend cannot help: seed: the root seed" in unsound
    assert "add --extend" not in unsound
    mixed = mismatch_text(small, _cfg("experiment.runs=4", "seed=5"))
    assert "--extend cannot help: seed:" in mixed and "experiment.runs:" not in mixed


def test_the_model_and_sweep_use_no_experiment_key(tiny_config: Config) -> None:
    """What an extension keeps does not depend on what it changes."""
    from subsymbolic.exploration import explore_arena
    from subsymbolic.model import train_model
    from subsymbolic.pipeline import sweep_table

    other = _cfg(*TINY_OVERRIDES, "experiment.runs=9", "experiment.tasks=4",
                 "experiment.planners=['original', 'neighbourhood', 'rbf', 'counted_known']",
                 "experiment.far_from_goal_m=0.9")
    experience = explore_arena("lab", 300, seed=5, config=tiny_config.exploration)
    a, b = train_model(experience, tiny_config), train_model(experience, other)
    for name in ("som", "links", "predictor"):
        left, right = getattr(a, name).to_arrays(), getattr(b, name).to_arrays()
        assert left.keys() == right.keys()
        assert all((left[k] == right[k]).all() for k in left), name
    ta, tb = sweep_table(experience, tiny_config, (4, 8)), sweep_table(experience, other, (4, 8))
    assert ta.keys() == tb.keys() and all((ta[k] == tb[k]).all() for k in ta)


# -- an extended directory is a fresh one ----------------------------------------------------------


@pytest.mark.parametrize(
    "source",
    [
        pytest.param([*BASE, "experiment.tasks=3", "experiment.runs=2", PLANNERS], id="runs"),
        pytest.param([*BASE, "experiment.tasks=2", "experiment.runs=4", PLANNERS], id="tasks"),
        pytest.param([*BASE, "experiment.tasks=3", "experiment.runs=4",
                      "experiment.planners=['original', 'neighbourhood']"], id="planners"),
        pytest.param([*BASE, "experiment.tasks=1", "experiment.runs=1",
                      "experiment.planners=['original']"], id="all-three"),
    ],
)
def test_extended_directory_equals_a_fresh_one(
    source: list[str], fresh: RunDirectory, tmp_path: Path
) -> None:
    small = RunDirectory(tmp_path / "run", _cfg(*source))
    made = small.experiment(execution=Execution("serial"))
    target = _cfg(*TARGET, PLANNERS)
    extended = RunDirectory(small.path, target, extend=True)
    assert extended.extension is not None and extended.extension.kept_runs == made
    assert extended.experiment(execution=Execution("serial")) == 36 - made
    assert _rows(extended) == _rows(fresh)
    for name in ("config.toml", "tasks.json", "dataset.npz", "model/model.json"):
        assert (extended.path / name).read_bytes() == (fresh.path / name).read_bytes(), name
    assert model_content_hash(extended.model_dir) == model_content_hash(fresh.model_dir)
    with ResultsStore.open_readonly(extended.store_path) as a, \
            ResultsStore.open_readonly(fresh.store_path) as b:
        assert (a.fingerprint, a.model_hash, a.config_json) == (
            b.fingerprint, b.model_hash, b.config_json)
    assert RunDirectory(small.path).config == target  # the directory is now the target's


def test_appended_task_poses_extend_like_drawn_tasks(tmp_path: Path) -> None:
    one = "[[3.0, 1.0, 90], [3.8, 1.5, 0]]"
    two = f"{one}, [[3.39, 0.38, 0], [3.0, 0.76, 135]]"
    target = _cfg(*BASE, f"experiment.task_poses=[{two}]")
    fresh = RunDirectory(tmp_path / "fresh", target)
    fresh.experiment(execution=Execution("serial"))
    small = RunDirectory(tmp_path / "run", _cfg(*BASE, f"experiment.task_poses=[{one}]"))
    assert small.experiment(execution=Execution("serial")) == 6
    extended = RunDirectory(small.path, target, extend=True)
    assert extended.experiment(execution=Execution("serial")) == 6
    assert _rows(extended) == _rows(fresh) and len(extended.tasks()) == 2


def test_an_identical_configuration_is_no_extension(small: Path, tmp_path: Path) -> None:
    run = _copy(small, tmp_path / "run")
    before = _snapshot(run)
    rd = RunDirectory(run, _cfg(*BASE, "experiment.tasks=3", "experiment.runs=2"), extend=True)
    assert rd.extension is None and _snapshot(run) == before


def test_extending_a_directory_without_runs_yet(tmp_path: Path, fresh: RunDirectory) -> None:
    rd = RunDirectory(tmp_path / "run", _cfg(*BASE, "experiment.runs=1"))
    rd.train()  # model, no tasks, no store
    extended = RunDirectory(rd.path, _cfg(*TARGET, PLANNERS), extend=True)
    assert extended.extension is not None and extended.extension.kept_runs == 0
    extended.experiment(execution=Execution("serial"))
    assert _rows(extended) == _rows(fresh)


# -- refusals change nothing -----------------------------------------------------------------------


def test_without_extend_a_sound_difference_is_refused_naming_the_flag(
    small: Path, tmp_path: Path
) -> None:
    run = _copy(small, tmp_path / "run")
    before = _snapshot(run)
    with pytest.raises(InputError) as info:
        RunDirectory(run, _cfg(*TARGET))
    assert "add --extend" in info.value.message
    assert "experiment.runs 2 (directory) -> 4 (now)" in info.value.message
    assert _snapshot(run) == before


@pytest.mark.parametrize("extra", ["seed=4", "experiment.time_limit_s=50", "experiment.runs=1"])
def test_with_extend_an_unsound_difference_is_refused_and_nothing_changes(
    small: Path, tmp_path: Path, extra: str
) -> None:
    run = _copy(small, tmp_path / "run")
    before = _snapshot(run)
    with pytest.raises(InputError) as info:
        RunDirectory(run, _cfg(*BASE, "experiment.tasks=3", "experiment.runs=4", extra),
                     extend=True)
    key = extra.split("=")[0]
    assert info.value.message.startswith("cannot extend the run directory")
    assert f"{key}: " in info.value.message
    assert _snapshot(run) == before


def test_a_held_lock_refuses_the_extension(small: Path, tmp_path: Path) -> None:
    run = _copy(small, tmp_path / "run")
    with acquire_lock(run):
        before = _snapshot(run)
        with pytest.raises(InputError, match="experiment"):
            RunDirectory(run, _cfg(*TARGET), extend=True)
        assert _snapshot(run) == before


def test_edited_tasks_refuse_an_extension_of_the_tasks(small: Path, tmp_path: Path) -> None:
    run = _copy(small, tmp_path / "run")
    tasks = json.loads((run / "tasks.json").read_text())
    tasks[0]["goal"][2] += 1.0  # by hand: no longer the configuration's draw
    (run / "tasks.json").write_text(json.dumps(tasks))
    before = _snapshot(run)
    with pytest.raises(InputError, match=r"tasks\.json changed after"):
        RunDirectory(run, _cfg(*BASE, "experiment.tasks=4", "experiment.runs=2"), extend=True)
    assert _snapshot(run) == before


def test_edited_tasks_are_kept_when_only_the_runs_grow(small: Path, tmp_path: Path) -> None:
    run = _copy(small, tmp_path / "run")
    tasks = json.loads((run / "tasks.json").read_text())
    tasks[0]["goal"][2] += 1.0
    (run / "tasks.json").write_text(json.dumps(tasks))
    edited = (run / "tasks.json").read_bytes()
    RunDirectory(run, _cfg(*TARGET), extend=True)
    assert (run / "tasks.json").read_bytes() == edited


def test_a_replaced_model_refuses_the_extension(small: Path, tmp_path: Path) -> None:
    run = _copy(small, tmp_path / "run")
    (run / "model" / "links.npz").write_bytes(b"not the model the runs used")
    before = _snapshot(run)
    with pytest.raises(InputError, match="another model"):
        RunDirectory(run, _cfg(*TARGET), extend=True)
    assert _snapshot(run) == before


# -- an interrupted extension ----------------------------------------------------------------------


def test_an_interrupted_extension_is_told_and_finished_by_extending_again(
    small: Path, tmp_path: Path, fresh: RunDirectory, monkeypatch: pytest.MonkeyPatch
) -> None:
    run = _copy(small, tmp_path / "run")
    saved = _cfg(*BASE, "experiment.tasks=3", "experiment.runs=2")
    target = _cfg(*TARGET, PLANNERS)
    real = extend_module.atomic_write_text

    def crash_at_config(path: Any, text: str) -> Path:
        if Path(path).name == "config.toml":
            raise KeyboardInterrupt  # stopped after the store and the model, before config.toml
        return real(path, text)

    monkeypatch.setattr(extend_module, "atomic_write_text", crash_at_config)
    with pytest.raises(KeyboardInterrupt):
        RunDirectory(run, target, extend=True)
    monkeypatch.undo()
    assert not (run / "experiment.lock").exists()  # the lock went with the interruption
    # the old configuration no longer fits the store, and is told why
    with pytest.raises(InputError, match=r"interrupted: run the same command with --extend"):
        RunDirectory(run, saved).experiment(execution=Execution("serial"))
    again = RunDirectory(run, target, extend=True)
    assert again.extension is not None and again.extension.kept_runs == 18
    again.experiment(execution=Execution("serial"))
    assert _rows(again) == _rows(fresh)


def test_extend_run_directory_says_what_it_did_and_is_idempotent(
    small: Path, tmp_path: Path
) -> None:
    run = _copy(small, tmp_path / "run")
    target = _cfg(*TARGET)
    done = extend_run_directory(run, target)
    assert [d.key for d in done.differences] == ["experiment.runs"]
    assert str(done) == "experiment.runs 2 -> 4 (18 runs kept, only the missing ones run)"
    assert extend_run_directory(run, target).differences == ()  # now nothing is left to do


# -- the store's side ------------------------------------------------------------------------------


def test_rebind_retags_the_runs_and_keeps_them(tmp_path: Path) -> None:
    row = {"task": 1, "planner": "rbf", "run": 1, "complete": True, "reason": "goal",
           "actions": 3, "sim_time_s": 9.5, "final_distance_m": 0.1,
           "final_heading_error_deg": 4.0, "guesses": 1, "plans": 3, "max_radius": 0,
           "wall_s": 0.2, "trajectory": [[0.0, 0.0, 0.0]], "actions_taken": [0, 2, 0],
           "radii": []}
    with ResultsStore(tmp_path, fingerprint="old") as store:
        store.bind_model("a" * 64)
        store.add(row)
        before = store.results()
        store.rebind("new", '{"x": 1}', "b" * 64)
    with pytest.raises(InputError, match="interrupted"):
        ResultsStore(tmp_path, fingerprint="old")
    with ResultsStore(tmp_path, fingerprint="new") as store:
        assert store.config_json == '{"x": 1}' and store.model_hash == "b" * 64
        after = store.results()
        store.bind_model("b" * 64)  # the new model is the one bound now
    assert [r["model_hash"] for r in after] == ["b" * 64]
    assert [{**r, "model_hash": ""} for r in after] == [{**r, "model_hash": ""} for r in before]
