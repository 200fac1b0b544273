"""The causes of issue 10, one test (or more) each: never destroy a user's files, and one line.

Numbered as in the issue. Cause 2 (write errors as tracebacks) is covered command by command in
``test_write_faults.py`` and cause 9 (Ctrl-C, a killed parent) in ``test_interrupts.py``.
"""

from __future__ import annotations

import hashlib
import json
import os
import shutil
import sqlite3
import stat
import subprocess
import sys
import tomllib
from pathlib import Path

import numpy as np
import pytest
from fuzz_helpers import copy_tree
from typer.testing import CliRunner

from subsymbolic.cli import app
from subsymbolic.config import Config, config_to_toml, data_path
from subsymbolic.experiment.lock import acquire_lock
from subsymbolic.experiment.store import ResultsStore
from subsymbolic.exploration import Experience
from subsymbolic.io import load_json, save_npz_with_metadata
from subsymbolic.model import Model, train_model
from subsymbolic.pipeline import RunDirectory

runner = CliRunner()
START, GOAL = "3.0,1.0,90", "3.8,1.5,0"


def refused(args: list[str | Path], *fragments: str) -> str:
    """Run ``subsymbolic ARGS``: exit 2, one line on stderr, no traceback; return the line."""
    result = runner.invoke(app, [str(a) for a in args])
    assert result.exit_code == 2, f"exit {result.exit_code}: {result.output}"
    assert "Traceback" not in result.output
    lines = result.stderr.strip().splitlines()
    assert len(lines) == 1 and lines[0].startswith("error:"), result.stderr
    for fragment in fragments:
        assert fragment in lines[0], lines[0]
    return lines[0]


def ok(args: list[str | Path]) -> str:
    result = runner.invoke(app, [str(a) for a in args])
    assert result.exit_code == 0, f"exit {result.exit_code}: {result.output}"
    return result.stdout


def digest(path: Path) -> str:
    h = hashlib.sha256()
    for p in sorted([path, *path.rglob("*")] if path.is_dir() else [path]):
        h.update(str(p.relative_to(path)).encode() + b"\0")
        if p.is_file():
            h.update(p.read_bytes())
    return h.hexdigest()


@pytest.fixture
def thesis(tmp_path: Path) -> Path:
    folder = tmp_path / "thesis"
    (folder / "figures").mkdir(parents=True)
    (folder / "thesis.tex").write_text("\\title{Four years}", encoding="utf-8")
    (folder / "figures" / "plot.txt").write_text("data", encoding="utf-8")
    return folder


@pytest.fixture(scope="module")
def dataset(tmp_path_factory: pytest.TempPathFactory, tiny_model_dir: Path) -> Path:
    path = tmp_path_factory.mktemp("policy") / "data.npz"
    shutil.copyfile(tiny_model_dir / "dataset.npz", path)
    return path


TRAIN = ["--no-rbf", "--set", "som.rows=4", "--set", "som.cols=4", "--set", "som.epochs=2"]


# -- 1. train --out replaces whatever is at PATH ---------------------------------------------------


def test_1_train_refuses_a_foreign_directory(thesis: Path, dataset: Path) -> None:
    before = digest(thesis)
    refused(["train", dataset, "--out", thesis, *TRAIN], "not a model's", "thesis.tex")
    refused(["train", dataset, "--out", thesis, "--force", *TRAIN], "never replaced")
    assert digest(thesis) == before


def test_1_train_refuses_its_own_dataset_and_the_working_directory(
    tmp_path: Path, dataset: Path, monkeypatch: pytest.MonkeyPatch
) -> None:
    data = tmp_path / "data.npz"
    shutil.copyfile(dataset, data)
    before = data.read_bytes()
    refused(["train", data, "--out", data, *TRAIN], "is a file, not a model directory")
    assert data.read_bytes() == before and data.is_file()
    work = tmp_path / "work"
    work.mkdir()
    (work / "notes.txt").write_text("keep me", encoding="utf-8")
    monkeypatch.chdir(work)
    refused(["train", data, "--out", ".", *TRAIN], "working directory")
    refused(["train", data, "--out", ".", "--force", *TRAIN], "working directory")
    assert (work / "notes.txt").read_text(encoding="utf-8") == "keep me"


def test_1_train_refuses_the_model_of_a_run_directory_in_use(tmp_path: Path, dataset: Path,
                                                             tiny_model_dir: Path) -> None:
    run = tmp_path / "run"
    model = copy_tree(tiny_model_dir, run / "model")
    before = digest(model)
    with acquire_lock(run):  # a live experiment (this process) holds the run directory
        refused(["train", dataset, "--out", model, "--force", *TRAIN], "running experiment")
    assert digest(model) == before


def test_1_train_replaces_its_own_model_and_force_replaces_a_file(
    tmp_path: Path, dataset: Path, tiny_model_dir: Path
) -> None:
    model = copy_tree(tiny_model_dir, tmp_path / "model")
    old = (model / "som.npz").read_bytes()
    ok(["train", dataset, "--out", model, *TRAIN])
    assert Model.load(model).som.rows == 4 and (model / "som.npz").read_bytes() != old
    note = tmp_path / "note.txt"
    note.write_text("a note", encoding="utf-8")
    refused(["train", dataset, "--out", note, *TRAIN], "--force")
    ok(["train", dataset, "--out", note, "--force", *TRAIN])
    assert Model.load(note).som.rows == 4


def test_1_outputs_of_another_kind_are_refused(tmp_path: Path, tiny_model_dir: Path) -> None:
    essay = tmp_path / "essay.json"
    essay.write_text("not JSON, an essay", encoding="utf-8")
    refused(["plan", tiny_model_dir, "--start", START, "--goal", GOAL, "--json", essay],
            "not a JSON file")
    png = tmp_path / "photo.png"
    png.write_bytes(b"\xff\xd8\xff\xe0 a JPEG named .png")
    refused(["map", "show", tiny_model_dir, "--out", png], "not a figure")
    assert png.read_bytes().startswith(b"\xff\xd8")
    assert essay.read_text(encoding="utf-8") == "not JSON, an essay"


# -- 3. special files are replaced -----------------------------------------------------------------


@pytest.mark.parametrize("special", ["char-device", "fifo", "link-to-dev-null"])
def test_3_special_files_are_never_replaced(
    special: str, tmp_path: Path, tiny_model_dir: Path, targets: dict
) -> None:
    dev = tmp_path / "dev"
    if special == "char-device":
        try:
            os.mknod(dev, stat.S_IFCHR | 0o666, os.makedev(1, 3))  # like /dev/null
        except PermissionError:
            pytest.skip("mknod not allowed here")
    elif special == "fifo":
        os.mkfifo(dev)
    else:
        dev.symlink_to("/dev/null")
    mode = dev.lstat().st_mode
    store = targets["run/results.sqlite"].path.parent
    for args in (
        ["plan", tiny_model_dir, "--start", START, "--goal", GOAL, "--time-limit-s", "10",
         "--json", dev],
        ["export", store, "--out", dev],
        ["export", store, "--out", dev, "--force"],
        ["explore", "--steps", "3", "--out", dev],
    ):
        refused(args, "not a regular file")
        assert dev.lstat().st_mode == mode


# -- 4. mathtext in names --------------------------------------------------------------------------


def test_4_names_with_dollar_signs_are_drawn_literally(tmp_path: Path) -> None:
    text = data_path("arenas", "lab.toml").read_text(encoding="utf-8")
    data = tomllib.loads(text)
    data["name"] = "$\\frac{1}{$"
    import tomli_w

    arena = tmp_path / "odd.toml"
    arena.write_text(tomli_w.dumps(data), encoding="utf-8")
    ok(["arena", "show", arena, "--out", tmp_path / "odd.png"])
    assert (tmp_path / "odd.png").stat().st_size > 0

    from subsymbolic.experiment.tasks import Task
    from subsymbolic.report.arena_figures import plot_tasks
    from subsymbolic.world import load_arena

    task = Task(1, (3.0, 1.0, 1.57), (3.8, 1.5, 0.0))
    files = plot_tasks(load_arena(arena), [task], tmp_path / "tasks.png")  # the report's figure
    assert files[0].stat().st_size > 0


# -- 5., 6., 7. values that passed validation and crashed later ------------------------------------


def test_5_a_huge_integer_override_is_one_line() -> None:
    refused(["config", "show", "--set", "seed=" + "7" * 5000], "seed", "too many digits")


def test_6_duplicate_planners_are_refused_before_any_work(tmp_path: Path) -> None:
    run = tmp_path / "run"
    refused(["experiment", run, "--set", 'experiment.planners=["rbf","rbf"]'], "listed twice")
    assert not run.exists()


def test_7_command_line_integers_are_checked(tmp_path: Path, tiny_model_dir: Path) -> None:
    refused(["plan", tiny_model_dir, "--start", START, "--goal", GOAL, "--seed", "-1"], "--seed")
    refused(["explore", "--steps", "9223372036854775808", "--out", tmp_path / "d.npz"],
            "--steps", "at most")
    refused(["plan", tiny_model_dir, "--start", START, "--goal", GOAL, "--time-limit-s", "nan"],
            "--time-limit-s")
    assert not (tmp_path / "d.npz").exists()


# -- 8. dataset info prints metadata raw -----------------------------------------------------------


def test_8_dataset_info_escapes_control_characters(tmp_path: Path, dataset: Path) -> None:
    exp = Experience.load(dataset)
    arrays = {
        "before": exp.before, "action": exp.action, "after": exp.after,
    }
    from subsymbolic.io import load_npz

    raw = load_npz(dataset)
    meta = json.loads(raw.pop("metadata_json").tobytes())
    meta["note"] = "\x1b[2J\x1b[31mgotcha\x07"
    meta["\x1b]0;title\x07"] = "key"
    hostile = tmp_path / "hostile.npz"
    save_npz_with_metadata(hostile, raw, meta)
    del arrays
    out = ok(["dataset", "info", hostile])
    assert "\x1b" not in out and "\x07" not in out
    assert "\\x1b[2J" in out


# -- 10. run-directory files are trusted -----------------------------------------------------------


@pytest.fixture
def run(tmp_path: Path, targets: dict) -> Path:
    return copy_tree(targets["run/config.toml"].path.parent, tmp_path / "run")


@pytest.fixture(scope="module")
def tiny_toml(tmp_path_factory: pytest.TempPathFactory, tiny_config: Config) -> Path:
    path = tmp_path_factory.mktemp("policy_cfg") / "tiny.toml"
    path.write_text(config_to_toml(tiny_config), encoding="utf-8")
    return path


def _experiment(run: Path, tiny_toml: Path, timeout: float = 120) -> subprocess.CompletedProcess:
    argv = [sys.executable, "-m", "subsymbolic", "experiment", str(run), "--config",
            str(tiny_toml), "--executor", "serial"]
    return subprocess.run(argv, capture_output=True, timeout=timeout, text=True)


def _one_line(done: subprocess.CompletedProcess, *fragments: str) -> None:
    assert done.returncode == 2, done.stderr
    assert "Traceback" not in done.stderr
    lines = done.stderr.strip().splitlines()
    assert len(lines) == 1, done.stderr
    for fragment in fragments:
        assert fragment in lines[0], lines[0]


@pytest.mark.parametrize("lock", ["link-to-dev-zero", "fifo", "directory", "huge"])
def test_10_hostile_lock_files_are_refused_quickly(
    lock: str, run: Path, tiny_toml: Path
) -> None:
    path = run / "experiment.lock"
    if lock == "link-to-dev-zero":
        path.symlink_to("/dev/zero")
    elif lock == "fifo":
        os.mkfifo(path)
    elif lock == "directory":
        path.mkdir()
    else:
        path.write_text(json.dumps({"pid": os.getpid(), "pad": "x" * 100_000}), encoding="utf-8")
    done = _experiment(run, tiny_toml, timeout=60)  # a FIFO read or /dev/zero would not return
    _one_line(done, "experiment.lock", "unreadable lock file")
    assert not (run / "dataset.npz").exists()


def test_10_lock_guard_as_a_directory(run: Path, tiny_toml: Path) -> None:
    (run / ".experiment.lock.guard").mkdir()
    _one_line(_experiment(run, tiny_toml), ".experiment.lock.guard", "remove it")


def test_10_tasks_file_with_a_pose_outside_the_world(run: Path, tiny_toml: Path) -> None:
    tasks = load_json(run / "tasks.json")
    tasks[0]["start"] = [1e308, 1e308, 1e308]
    (run / "tasks.json").write_text(json.dumps(tasks), encoding="utf-8")
    count = _count(run)
    _one_line(_experiment(run, tiny_toml), "tasks.json", "changed after")  # not the run's file
    (run / "manifest.json").unlink()  # as made before manifests: the poses are still checked
    _one_line(_experiment(run, tiny_toml), "tasks.json", "task 1", "outside the arena")
    assert _count(run) == count


def _count(run: Path) -> int:
    with sqlite3.connect(f"file:{run / 'results.sqlite'}?mode=ro", uri=True) as conn:
        return int(conn.execute("SELECT COUNT(*) FROM runs").fetchone()[0])


# -- 11. results of two models mixed silently ------------------------------------------------------


def test_11_a_replaced_model_is_refused_on_resume(
    run: Path, tiny_toml: Path, tiny_config: Config
) -> None:
    from subsymbolic.experiment.manifest import model_content_hash

    first = _experiment(run, tiny_toml)
    assert first.returncode == 0, first.stderr
    with ResultsStore.open_readonly(run / "results.sqlite") as store:
        recorded = store.model_hash
        made_now = [r for r in store.results() if "model_hash" in r]
    assert recorded == model_content_hash(run / "model")
    assert made_now and all(r["model_hash"] == recorded for r in made_now)
    with sqlite3.connect(run / "results.sqlite") as conn:  # as if interrupted: runs 2 missing
        conn.execute("DELETE FROM runs WHERE run = 2")
    left = _count(run)
    other = train_model(Experience.load(run / "model" / "dataset.npz"), tiny_config, seed=77,
                        with_rbf=False)
    other.save(run / "model")
    _one_line(_experiment(run, tiny_toml), "model", "changed after")  # the manifest sees it
    (run / "manifest.json").unlink()  # made before manifests: the store's model hash sees it
    _one_line(_experiment(run, tiny_toml), "results.sqlite", "another model")
    assert _count(run) == left


# -- 12. the lock is taken first -------------------------------------------------------------------


def test_12_a_second_experiment_is_refused_before_it_works(
    tmp_path: Path, tiny_toml: Path, tiny_config: Config
) -> None:
    run = tmp_path / "run"
    RunDirectory(run, tiny_config)  # made by the first experiment, which holds it now
    with acquire_lock(run):
        done = _experiment(run, tiny_toml)
    _one_line(done, "in use by another experiment")
    assert not (run / "dataset.npz").exists() and not (run / "model").exists()


# -- the store's model column on an older store ------------------------------------------------


def test_an_older_store_gains_the_model_column(tmp_path: Path, targets: dict) -> None:
    path = tmp_path / "results.sqlite"
    shutil.copyfile(targets["run/results.sqlite"].path, path)
    with sqlite3.connect(path) as conn:
        conn.execute("ALTER TABLE runs DROP COLUMN model_hash")
    with ResultsStore.open_readonly(path) as store:
        old = store.results()
    with ResultsStore(path, store_fingerprint(path)) as store:
        store.bind_model("f" * 64)
        assert store.results() == old
    assert np.all([r.get("model_hash") is None for r in old])


def store_fingerprint(path: Path) -> str:
    with ResultsStore.open_readonly(path) as store:
        return store.fingerprint


# -- weaker points: cheap checks first -------------------------------------------------------------


def test_an_archive_of_many_empty_members_is_refused_from_its_end_record(
    tmp_path: Path, monkeypatch: pytest.MonkeyPatch
) -> None:
    import io as _io
    import zipfile

    buf = _io.BytesIO()
    np.lib.format.write_array(buf, np.zeros(0))
    member = buf.getvalue()
    path = tmp_path / "many.npz"
    with zipfile.ZipFile(path, "w") as zf:
        for i in range(20_000):
            zf.writestr(f"a{i}.npy", member)

    def no_parse(*args: object, **kwargs: object) -> None:
        raise AssertionError("the whole central directory was parsed")

    monkeypatch.setattr("subsymbolic.io.zipfile.ZipFile", no_parse)
    refused(["dataset", "info", path], "20000 members")


def _lab_with(tmp_path: Path, change: object) -> Path:
    import tomli_w

    data = tomllib.loads(data_path("arenas", "lab.toml").read_text(encoding="utf-8"))
    change(data)  # type: ignore[operator]
    path = tmp_path / "arena.toml"
    path.write_text(tomli_w.dumps(data), encoding="utf-8")
    return path


@pytest.mark.parametrize("value", ["4.5", True])
def test_coordinates_must_be_numbers(tmp_path: Path, value: object) -> None:
    arena = _lab_with(tmp_path, lambda d: d["walls"][0]["points"].__setitem__(0, [value, 0.0]))
    refused(["arena", "show", arena, "--out", tmp_path / "a.png"], "walls.0.points.0.0",
            "valid number")


def test_a_polyline_of_1001_points_is_refused_as_documented(tmp_path: Path) -> None:
    line = {"points": [[0.001 * i, 0.01] for i in range(1001)]}
    arena = _lab_with(tmp_path, lambda d: d["walls"].append(line))
    refused(["arena", "show", arena, "--out", tmp_path / "a.png"], "at most 1000")


def test_a_huge_arena_file_is_refused_before_it_is_parsed(
    tmp_path: Path, monkeypatch: pytest.MonkeyPatch
) -> None:
    arena = tmp_path / "huge.toml"
    arena.write_text("[[walls]]\npoints = [[0, 0], [1, 0]]\n" * 200_000, encoding="utf-8")

    def no_parse(*args: object, **kwargs: object) -> None:
        raise AssertionError("the file was parsed")

    monkeypatch.setattr(tomllib, "loads", no_parse)
    refused(["arena", "show", arena, "--out", tmp_path / "a.png"], "larger than the limit")


@pytest.mark.parametrize("value", ['"3"', "true", "3.0"])
def test_configuration_integers_are_not_coerced(value: str) -> None:
    refused(["config", "show", "--set", f"experiment.runs={value}"], "experiment.runs",
            "valid integer")
