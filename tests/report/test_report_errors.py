"""write_report refuses missing and corrupt run-directory files; Fig. 6 may be missing."""

from __future__ import annotations

import json
import shutil
from pathlib import Path

import pytest
from report_rundir import build_run_dir

from subsymbolic.errors import InputError
from subsymbolic.report.report import write_report


@pytest.fixture
def bare_run(tmp_path: Path, tiny_model_dir: Path) -> Path:
    """A fresh run directory without a report and without rbf_sweep.csv."""
    return build_run_dir(tmp_path, tiny_model_dir, sweep=False)


def test_stopped_experiment_without_sweep_still_reports(tmp_path: Path,
                                                        tiny_model_dir: Path) -> None:
    run = build_run_dir(tmp_path, tiny_model_dir, sweep=False, n_results=0)
    md, html = write_report(run)
    text = md.read_text(encoding="utf-8")
    assert "Figure 6 was not produced" in text and "subsymbolic rbf sweep" in text
    assert not (run / "figures" / "fig6_rbf_sweep.png").exists()
    assert "**Incomplete experiment:** 16 of 16 runs are not in the results store yet" in text
    assert "No runs are stored yet." in text
    assert "**0 of 0 complete runs**" in text
    assert html.is_file() and (run / "figures" / "fig8_failure.csv").is_file()


@pytest.mark.parametrize("name", ["config.toml", "model", "tasks.json", "results.sqlite"])
def test_missing_file_is_an_input_error_naming_it(bare_run: Path, name: str) -> None:
    target = bare_run / name
    if target.is_dir():
        shutil.rmtree(target)
    else:
        target.unlink()
    with pytest.raises(InputError) as info:
        write_report(bare_run)
    assert name in str(info.value)
    assert not (bare_run / "report.md").exists()
    if name == "results.sqlite":
        assert not target.exists()  # the report never creates a store


@pytest.mark.parametrize(
    ("name", "content"),
    [
        ("config.toml", "seed = [not toml"),
        ("config.toml", "seed = -4\n"),
        ("tasks.json", "{not json"),
        ("tasks.json", json.dumps([{"task": 1, "start": [1, 2]}])),
        ("tasks.json", json.dumps([])),
        ("timings.json", "[1, 2"),
        ("timings.json", "[1, 2]"),
        ("results.sqlite", "this is not a database, just text " * 20),
        ("rbf_sweep.csv", "action,n_hidden\n0,5\n"),
        ("rbf_sweep.csv", "action,n_hidden,val_rms\nzero,5,0.3\n"),
        ("model/som.npz", "garbage"),
    ],
)
def test_corrupt_file_is_an_input_error_naming_it(bare_run: Path, name: str,
                                                  content: str) -> None:
    (bare_run / name).write_text(content, encoding="utf-8")
    with pytest.raises(InputError) as info:
        write_report(bare_run)
    assert Path(name).name in str(info.value)


def test_results_of_another_configuration_are_refused(bare_run: Path) -> None:
    path = bare_run / "config.toml"
    path.write_text(path.read_text(encoding="utf-8").replace("seed = 20031", "seed = 7"),
                    encoding="utf-8")
    with pytest.raises(InputError, match="another configuration") as info:
        write_report(bare_run)
    assert "results.sqlite" in str(info.value)


def test_run_directory_must_exist(tmp_path: Path) -> None:
    with pytest.raises(InputError, match="run directory not found"):
        write_report(tmp_path / "nowhere")
