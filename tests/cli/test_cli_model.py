"""CLI: train, plan, map show, rbf, config show, export; bad input gets exit code 2."""

from __future__ import annotations

import json
import shutil
from pathlib import Path

import pytest
from typer.testing import CliRunner

from cli_helpers import invoke_bad, invoke_ok

runner = CliRunner()


_ok = invoke_ok
_bad = invoke_bad


def test_train_prints_map_and_link_figures(tmp_path: Path, tiny_model_dir: Path) -> None:
    dataset = tiny_model_dir / "dataset.npz"
    out = _ok(
        [
            "train",
            str(dataset),
            "--out",
            str(tmp_path / "m"),
            "--no-rbf",
            "--set",
            "som.rows=6",
            "--set",
            "som.cols=6",
            "--set",
            "som.epochs=5",
            "--set",
            "som.learning_rate_step=0.2",
            "--set",
            "som.radius_start=3",
        ]
    )
    assert "quantisation error" in out and "topographic error" in out
    assert "unique non-self links" in out
    assert (tmp_path / "m" / "model.json").exists()


def test_train_bad_dataset_leaves_nothing(tmp_path: Path) -> None:
    bad = tmp_path / "bad.npz"
    bad.write_bytes(b"not a zip at all")
    _bad(["train", str(bad), "--out", str(tmp_path / "m")], "bad.npz")
    assert not (tmp_path / "m").exists()


def test_train_unknown_config_key(tmp_path: Path, tiny_model_dir: Path) -> None:
    _bad(
        [
            "train",
            str(tiny_model_dir / "dataset.npz"),
            "--out",
            str(tmp_path / "m"),
            "--set",
            "som.size=3",
        ],
        "som.size",
    )


@pytest.mark.parametrize("planner", ["original", "neighbourhood", "rbf"])
def test_plan_runs_each_planner(tmp_path: Path, tiny_model_dir: Path, planner: str) -> None:
    record_path = tmp_path / "run.json"
    out = _ok(
        [
            "plan",
            str(tiny_model_dir),
            "--start",
            "3.0,1.0,90",
            "--goal",
            "3.8,1.5,0",
            "--planner",
            planner,
            "--seed",
            "1",
            "--time-limit-s",
            "30",
            "--json",
            str(record_path),
        ]
    )
    assert planner in out
    record = json.loads(record_path.read_text())
    assert record["planner"] == planner
    assert record["reason"] in ("goal", "no-plan", "timeout")


@pytest.mark.parametrize(
    ("start", "fragment"),
    [
        ("3.0,1.0", "x,y,deg"),
        ("a,b,c", "not a number"),
        ("30,1,0", "outside the arena"),
        ("0.2,0.6,0", "outside the arena"),
    ],
)
def test_plan_bad_poses(tiny_model_dir: Path, start: str, fragment: str) -> None:
    _bad(["plan", str(tiny_model_dir), "--start", start, "--goal", "3.8,1.5,0"], fragment)


def test_plan_unknown_planner(tiny_model_dir: Path) -> None:
    _bad(
        [
            "plan",
            str(tiny_model_dir),
            "--start",
            "3.0,1.0,0",
            "--goal",
            "3.8,1.5,0",
            "--planner",
            "astar",
        ],
        "astar",
    )


def test_plan_missing_model_dir(tmp_path: Path) -> None:
    _bad(["plan", str(tmp_path / "nope"), "--start", "3,1,0", "--goal", "3.8,1.5,0"], "nope")


def test_plan_corrupt_model_file(tmp_path: Path, tiny_model_dir: Path) -> None:
    broken = tmp_path / "m"
    shutil.copytree(tiny_model_dir, broken)
    (broken / "links.npz").write_bytes(b"PK\x03\x04garbage")
    _bad(["plan", str(broken), "--start", "3,1,0", "--goal", "3.8,1.5,0"], "links.npz")


def test_config_show_resolves_overrides() -> None:
    out = _ok(["config", "show", "--set", "experiment.runs=7"])
    assert "runs = 7" in out and "fingerprint" in out


def test_config_show_bad_values() -> None:
    _bad(["config", "show", "--set", "experiment.runs=-1"], "experiment.runs")
    _bad(["config", "show", "--set", "experiment.runs=many"], "experiment.runs")
    _bad(["config", "show", "--set", "nokey"], "section.key=value")


def test_config_file_errors(tmp_path: Path) -> None:
    bad = tmp_path / "c.toml"
    bad.write_text("[som]\nrows = 'thirty'\n")
    _bad(["config", "show", str(bad)], "c.toml", "som.rows")
    bad.write_text("[som\n")
    _bad(["config", "show", str(bad)], "invalid TOML")
    _bad(["config", "show", str(tmp_path / "missing.toml")], "missing.toml", "not found")


def test_shipped_paper_config_is_the_defaults() -> None:
    from subsymbolic.config import Config, data_path, load_config

    assert load_config(data_path("configs", "paper.toml")) == Config()


def test_export_needs_a_store(tmp_path: Path) -> None:
    _bad(["export", str(tmp_path)], "results.sqlite")
    _bad(["export", str(tmp_path), "--format", "xlsx"], "xlsx")


def test_plan_with_a_model_of_other_sensors_names_the_model(tmp_path: Path) -> None:
    import numpy as np

    from subsymbolic.config import load_config
    from subsymbolic.exploration import Experience
    from subsymbolic.model import train_model

    rng = np.random.default_rng(0)
    n = 200
    before = rng.uniform(0.2, 3.0, (n, 8))  # a real robot's log with 8 range sensors
    experience = Experience(
        before=before,
        action=np.arange(n) % 4,
        after=np.roll(before, 1, axis=1),
        pose_before=np.zeros((n, 3)),
        pose_after=np.zeros((n, 3)),
        reset=np.zeros(n, dtype=bool),
        duration_s=np.full(n, 3.0),
        metadata={"source": "csv"},
    )
    cfg = load_config(overrides=["som.rows=4", "som.cols=4", "som.epochs=2"])
    model_dir = tmp_path / "m8"
    train_model(experience, cfg, with_rbf=False).save(model_dir)
    message = _bad(
        ["plan", str(model_dir), "--start", "3.0,1.0,270", "--goal", "3.8,1.5,270"],
        "m8", "trained on perceptions of 8 readings", "gives 16",
    )
    assert "X has" not in message
