"""Issue 24, cause 2: a run directory's files are bound to the run that made them.

One run directory is made by the phases (explore, train, tasks, the experiment); each case
copies it, changes one file as a user might (another seed's exploration over ``dataset.npz``,
an edited ``arena.toml``, a task added to or removed from ``tasks.json``, another model in
``model/``, ``model`` made a file) and runs the commands that read the directory. Each refuses
with one line naming the file (exit 2) and changes nothing. ``tasks.json`` poses that are not
three finite numbers inside the arena and outside every object are refused by every reader,
also in a directory made before manifests existed.
"""

from __future__ import annotations

import json
import shutil
from pathlib import Path

import pytest
from fuzz_helpers import copy_tree, run_cli
from tally import count

from subsymbolic.config import Config, config_to_toml
from subsymbolic.experiment.executors import Execution
from subsymbolic.exploration import explore_arena
from subsymbolic.model import train_model
from subsymbolic.pipeline import RunDirectory

CAUSE = "2 run-directory files bound to the run"


@pytest.fixture(scope="module")
def made(tmp_path_factory: pytest.TempPathFactory, tiny_config: Config) -> Path:
    """A run directory the phases made, with its experiment finished (read-only: copy it)."""
    run = tmp_path_factory.mktemp("issue24_run") / "run"
    RunDirectory(run, tiny_config).experiment(execution=Execution("serial"))
    return run


@pytest.fixture()
def run(made: Path, tmp_path: Path) -> Path:
    return copy_tree(made, tmp_path / "run")


@pytest.fixture(scope="module")
def config_file(tmp_path_factory: pytest.TempPathFactory, tiny_config: Config) -> Path:
    path = tmp_path_factory.mktemp("issue24_cfg") / "tiny.toml"
    path.write_text(config_to_toml(tiny_config), encoding="utf-8")
    return path


def _snapshot(run: Path) -> dict[str, bytes]:
    return {
        str(p.relative_to(run)): p.read_bytes()
        for p in sorted(run.rglob("*"))
        if p.is_file() and p.name not in ("manifest.json", "experiment.lock")
        and not p.name.startswith(".")
    }


def _refused(argv: list[str], name: str) -> str:
    code, out, err = run_cli(argv)
    assert code == 2, (argv, code, out, err)
    line = err.strip()
    assert "\n" not in line and "Traceback" not in line, line
    assert name in line, line
    return line


def _commands(run: Path, config_file: Path) -> list[list[str]]:
    return [
        ["experiment", str(run), "--config", str(config_file), "--executor", "serial"],
        ["report", str(run)],
        ["export", str(run), "--out", str(run.parent / "rows.csv")],
    ]


def _other_model(run: Path, tiny_config: Config) -> None:
    experience = explore_arena("lab", tiny_config.exploration.steps, seed=99,
                               config=tiny_config.exploration)
    shutil.rmtree(run / "model")
    train_model(experience, tiny_config, seed=99, with_rbf=False).save(run / "model")


def _change(run: Path, what: str, tiny_config: Config) -> str:
    """Change one file of ``run`` the way ``what`` says; returns the name the refusal names."""
    if what == "dataset of another seed":
        explore_arena("lab", tiny_config.exploration.steps, seed=99,
                      config=tiny_config.exploration).save(run / "dataset.npz")
        return "dataset.npz"
    if what == "edited arena":
        arena = run / "arena.toml"
        arena.write_text(arena.read_text(encoding="utf-8") + "\n# edited\n", encoding="utf-8")
        return "arena.toml"
    if what in ("an extra task", "a task missing"):
        tasks = json.loads((run / "tasks.json").read_text(encoding="utf-8"))
        if what == "an extra task":
            tasks.append(dict(tasks[0], task=len(tasks) + 1))
        else:
            tasks = tasks[:-1]
        (run / "tasks.json").write_text(json.dumps(tasks), encoding="utf-8")
        return "tasks.json"
    if what == "another model":
        _other_model(run, tiny_config)
        return "model"
    if what == "model made a file":
        shutil.rmtree(run / "model")
        (run / "model").write_bytes(b"not a model")
        return "model"
    raise AssertionError(what)


CHANGES = [
    "dataset of another seed", "edited arena", "an extra task", "a task missing",
    "another model", "model made a file",
]


@pytest.mark.parametrize("what", CHANGES)
def test_a_changed_file_is_refused_by_every_reader(
    run: Path, config_file: Path, tiny_config: Config, what: str
) -> None:
    name = _change(run, what, tiny_config)
    before = _snapshot(run)
    for argv in _commands(run, config_file):
        line = _refused(argv, name)
        assert "changed" in line or "must be a directory" in line or "not in" in line, line
        count(CAUSE)
    assert _snapshot(run) == before  # nothing was written, no result added
    assert not (run / "report.md").exists()


def test_plan_refuses_a_run_directorys_replaced_model(run: Path, tiny_config: Config) -> None:
    _other_model(run, tiny_config)
    _refused(["plan", str(run / "model"), "--start", "1,1,0", "--goal", "3,1,0"], "model")
    count(CAUSE)


BAD_POSES = {
    "1e308": [1e308, 1.0, 0.0],
    "NaN": "NaN",
    "a string": ["3.0", 1.0, 0.0],
    "two numbers": [3.0, 1.0],
    "four numbers": [3.0, 1.0, 0.0, 5.0],
    "a boolean": [True, 1.0, 0.0],
    "outside the arena": [-50.0, 1.0, 0.0],
    "inside an object": [0.3, 1.45, 0.0],  # the centre of the lab arena's bin
}


@pytest.mark.parametrize("pose", sorted(BAD_POSES))
@pytest.mark.parametrize("manifest", [True, False], ids=["manifest", "made-before-manifests"])
def test_bad_task_poses_are_refused_by_report_and_export(
    run: Path, config_file: Path, pose: str, manifest: bool
) -> None:
    tasks_path = run / "tasks.json"
    text = tasks_path.read_text(encoding="utf-8")
    tasks = json.loads(text)
    value = BAD_POSES[pose]
    if value == "NaN":
        text = json.dumps(tasks).replace(str(tasks[0]["start"][0]), "NaN", 1)
    else:
        tasks[0]["start"] = value
        text = json.dumps(tasks)
    tasks_path.write_text(text, encoding="utf-8")
    if not manifest:
        (run / "manifest.json").unlink(missing_ok=True)
    for argv in _commands(run, config_file)[1:]:
        _refused(argv, "tasks.json")
        count(CAUSE)


def test_a_study_refuses_a_cells_changed_file(tmp_path: Path, config_file: Path) -> None:
    study = tmp_path / "study"
    argv = ["study", str(study), "--config", str(config_file), "--vary", "som.rows=4",
            "--seeds", "1", "--executor", "serial"]
    code, _out, err = run_cli(argv)
    assert code == 0, err
    (cell,) = [p.parent for p in study.rglob("config.toml") if (p.parent / "tasks.json").exists()]
    arena = cell / "arena.toml"
    arena.write_text(arena.read_text(encoding="utf-8") + "\n# edited\n", encoding="utf-8")
    _refused(["study", str(study)], "arena.toml")
    count(CAUSE)
