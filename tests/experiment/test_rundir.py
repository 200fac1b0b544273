"""The run directory's layout and readers: every bad file gives one InputError naming it."""

from __future__ import annotations

import json
import math
from pathlib import Path

import numpy as np
import pytest

from subsymbolic.config import Config, load_config
from subsymbolic.errors import InputError
from subsymbolic.experiment import layout
from subsymbolic.experiment.manifest import model_content_hash
from subsymbolic.experiment.rundir import RunDirFiles
from subsymbolic.experiment.store import ResultsStore
from subsymbolic.experiment.tasks import Task

TASKS = [
    Task(1, (3.0, 1.0, 0.0), (3.8, 1.5, math.pi / 2)),
    Task(2, (3.5, 0.6, 1.0), (2.9, 1.7, 0.0)),
]


def _write(path: Path, data: object) -> Path:
    path.write_text(json.dumps(data) if not isinstance(data, str) else data, encoding="utf-8")
    return path


def test_layout_names_every_file_once(tmp_path: Path) -> None:
    files = RunDirFiles(tmp_path)
    paths = {
        files.config_path: layout.CONFIG_FILE, files.arena_path: layout.ARENA_FILE,
        files.dataset_path: layout.DATASET_FILE, files.model_dir: layout.MODEL_DIR,
        files.sweep_path: layout.SWEEP_FILE, files.tasks_path: layout.TASKS_FILE,
        files.store_path: layout.RESULTS_FILE, files.timings_path: layout.TIMINGS_FILE,
        files.lock_path: layout.LOCK_FILE, files.figures_dir: layout.FIGURES_DIR,
        files.report_md_path: layout.REPORT_MD_FILE,
        files.report_html_path: layout.REPORT_HTML_FILE,
    }  # fmt: skip
    assert all(p.parent == tmp_path and p.name == name for p, name in paths.items())
    assert len({p.name for p in paths}) == 12
    assert RunDirFiles.of(files) is files and RunDirFiles.of(tmp_path).path == tmp_path



def test_missing_directory_and_required_files(tmp_path: Path) -> None:
    with pytest.raises(InputError, match="run directory not found"):
        RunDirFiles(tmp_path / "nope").require_directory()
    files = RunDirFiles(tmp_path)
    for read, name in ((files.read_config, "config.toml"), (files.read_tasks, "tasks.json"),
                       (files.read_model, "model"),
                       (lambda: files.read_results(Config()), "results.sqlite")):  # fmt: skip
        with pytest.raises(InputError, match="not found") as e:
            read()
        assert e.value.path is not None and Path(e.value.path).name == name
    assert files.read_timings() is None and files.read_sweep() is None
    assert files.model_hash() is None


def test_tasks_round_trip_and_sorted(tmp_path: Path) -> None:
    files = RunDirFiles(tmp_path)
    _write(files.tasks_path, [t.to_dict() for t in reversed(TASKS)])
    got = files.read_tasks(Config())  # the poses are checked against the lab arena
    assert [t.number for t in got] == [1, 2]
    for a, b in zip(got, TASKS, strict=True):
        assert a.start == pytest.approx(b.start) and a.goal == pytest.approx(b.goal)


@pytest.mark.parametrize(
    ("content", "message"),
    [
        ({"task": 1}, "non-empty JSON list"),
        ([], "non-empty JSON list"),
        ([1], "task entry 0 is not a JSON object"),
        ([{"task": 1, "start": [0, 0]}], "task entry 0: 'start' must be three finite numbers"),
        ([{"task": 1, "start": [0, 0, 0], "goal": [1, "x", 0]}], "entry 0: 'goal' must be three"),
        ([{"task": 2, "start": [0, 0, 0], "goal": [1, 1, 0]}], r"numbered 1\.\.1, got \[2\]"),
        ('[{"task": 1, "start": [0, 0, 0], "goal": [1e999, 1, 0]}]', "task entry 0"),
        ("{not json", "invalid JSON"),
    ],
)
def test_bad_tasks_name_the_file(tmp_path: Path, content: object, message: str) -> None:
    files = RunDirFiles(tmp_path)
    _write(files.tasks_path, content)
    with pytest.raises(InputError, match=message) as e:
        files.read_tasks()
    assert e.value.path == str(files.tasks_path)


def test_timings_are_checked(tmp_path: Path) -> None:
    files = RunDirFiles(tmp_path)
    good = {"explore_s": 1.5, "runs": 3, "executor": "serial", "workers": None}
    _write(files.timings_path, good)
    assert files.read_timings() == good
    for bad in ({"train_s": -1.0}, {"train_s": True}, {"train_s": "3"}, [1, 2]):
        _write(files.timings_path, bad)
        with pytest.raises(InputError) as e:
            files.read_timings()
        assert e.value.path == str(files.timings_path)
    _write(files.timings_path, '{"train_s": NaN}')
    with pytest.raises(InputError, match="non-negative number of seconds"):
        files.read_timings()


SWEEP = "action,n_hidden,val_rms,train_rms,skipped,label\n0,10,0.5,0.4,false,a\n3,20,,0.3,true,b\n"


def test_sweep_columns_and_types(tmp_path: Path) -> None:
    files = RunDirFiles(tmp_path)
    _write(files.sweep_path, SWEEP)
    table = files.read_sweep()
    assert table is not None
    assert table["action"].tolist() == [0, 3] and table["action"].dtype == np.int64
    assert table["val_rms"][0] == 0.5 and math.isnan(table["val_rms"][1])
    assert table["skipped"].tolist() == [False, True]
    assert table["label"].tolist() == ["a", "b"]


@pytest.mark.parametrize(
    ("content", "message"),
    [
        ("action,n_hidden,val_rms\n", "no rows"),
        ("action,val_rms\n0,0.5\n", "lacks column.*n_hidden"),
        ("action,n_hidden,val_rms\n0,ten,0.5\n", "bad value in column 'n_hidden'"),
        ("action,n_hidden,val_rms,skipped\n0,10,0.5,maybe\n", "'skipped' must be true or false"),
        ("action,n_hidden,val_rms\n4,10,0.5\n", r"ids 0\.\.3"),
    ],
)
def test_bad_sweep_names_the_file(tmp_path: Path, content: str, message: str) -> None:
    files = RunDirFiles(tmp_path)
    _write(files.sweep_path, content)
    with pytest.raises(InputError, match=message) as e:
        files.read_sweep()
    assert e.value.path == str(files.sweep_path)


def test_results_belong_to_the_config(tmp_path: Path) -> None:
    files = RunDirFiles(tmp_path)
    cfg = Config()
    with ResultsStore(files.store_path, cfg.fingerprint()):
        pass
    assert files.read_results(cfg) == []
    other = load_config(overrides=["seed=1"])
    with pytest.raises(InputError, match="another configuration") as e:
        files.read_results(other)
    assert e.value.path == str(files.store_path)


def test_model_hash_follows_the_bytes(tmp_path: Path, tiny_model_dir: Path) -> None:
    import shutil

    a, b = RunDirFiles(tmp_path / "a"), RunDirFiles(tmp_path / "b")
    shutil.copytree(tiny_model_dir, a.model_dir)
    shutil.copytree(tiny_model_dir, b.model_dir)
    assert a.model_hash() == b.model_hash() == model_content_hash(tiny_model_dir)
    assert a.read_model().som.n_units > 0
    first = sorted(p for p in b.model_dir.iterdir() if p.is_file())[0]
    first.write_bytes(first.read_bytes() + b" ")
    assert a.model_hash() != b.model_hash()
