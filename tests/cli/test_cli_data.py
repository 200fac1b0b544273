"""Tests of the dataset commands: ``explore``, ``import-log`` and ``dataset info``."""

from __future__ import annotations

import shutil
from pathlib import Path

import numpy as np
import pytest
from typer.testing import CliRunner

from subsymbolic.cli import app
from subsymbolic.exploration import Experience

FIXTURES = Path(__file__).parent.parent / "fixtures" / "exploration"
LOG = FIXTURES / "magellan_log.csv"


runner = CliRunner()


def run(*args: str | Path) -> tuple[int, str, str]:
    result = runner.invoke(app, [str(a) for a in args])
    return result.exit_code, result.stdout, result.stderr


def assert_one_line_error(code: int, stderr: str, *fragments: str) -> None:
    assert code == 2, stderr
    lines = stderr.strip().splitlines()
    assert len(lines) == 1, stderr
    assert lines[0].startswith("error:"), stderr
    assert "Traceback" not in stderr
    for fragment in fragments:
        assert fragment in lines[0], stderr


# --------------------------------------------------------------------------------------------
# import-log
# --------------------------------------------------------------------------------------------


def test_import_log(tmp_path: Path) -> None:
    out = tmp_path / "log.npz"
    code, stdout, stderr = run("import-log", LOG, "--out", out)
    assert code == 0, stderr
    assert "triples: 5 (16 sensors each)" in stdout
    assert "resets: 1" in stdout and "episodes: 2" in stdout
    exp = Experience.load(out)
    assert len(exp) == 5 and exp.metadata["source"] == "csv"
    np.testing.assert_array_equal(exp.before, Experience.from_csv(LOG).before)


def test_import_log_max_range(tmp_path: Path) -> None:
    out = tmp_path / "clip.npz"
    code, stdout, _ = run("import-log", LOG, "--out", out, "--max-range-m", "2.0")
    assert code == 0
    exp = Experience.load(out)
    assert exp.before.max() == 2.0 and exp.metadata["max_range_m"] == 2.0
    assert f"clipped readings: {exp.metadata['clipped_readings']}" in stdout


@pytest.mark.parametrize("value", ["-1", "0", "nan"])
def test_import_log_bad_max_range(tmp_path: Path, value: str) -> None:
    out = tmp_path / "x.npz"
    code, _, stderr = run("import-log", LOG, "--out", out, "--max-range-m", value)
    assert_one_line_error(code, stderr, "--max-range-m", "positive")
    assert not out.exists()


def test_import_log_bad_row_writes_nothing(tmp_path: Path) -> None:
    log = tmp_path / "bad.csv"
    log.write_text("r0,r1,action\n1,2,left\n1,2,fly\n3,4,\n")
    out = tmp_path / "out.npz"
    code, _, stderr = run("import-log", log, "--out", out)
    assert_one_line_error(code, stderr, "bad.csv", "line 3", "unknown action 'fly'")
    assert list(tmp_path.iterdir()) == [log]


def test_import_log_failure_leaves_existing_output_untouched(tmp_path: Path) -> None:
    out = tmp_path / "out.npz"
    assert run("import-log", LOG, "--out", out)[0] == 0
    before = out.read_bytes()
    log = tmp_path / "latin.csv"
    log.write_bytes("r0,action\n1,d\xe9j\xe0\n".encode("latin-1"))
    code, _, stderr = run("import-log", log, "--out", out)
    assert_one_line_error(code, stderr, "latin.csv", "not UTF-8")
    assert out.read_bytes() == before
    assert sorted(p.name for p in tmp_path.iterdir()) == ["latin.csv", "out.npz"]


def test_import_log_missing_file(tmp_path: Path) -> None:
    code, _, stderr = run("import-log", tmp_path / "none.csv", "--out", tmp_path / "o.npz")
    assert_one_line_error(code, stderr, "none.csv", "file not found")


def test_output_that_is_a_directory(tmp_path: Path) -> None:
    code, _, stderr = run("import-log", LOG, "--out", tmp_path)
    assert_one_line_error(code, stderr, "is a directory")


# --------------------------------------------------------------------------------------------
# dataset info
# --------------------------------------------------------------------------------------------


def test_dataset_info(tmp_path: Path) -> None:
    out = tmp_path / "log.npz"
    assert run("import-log", LOG, "--out", out)[0] == 0
    exp = Experience.load(out)
    code, stdout, stderr = run("dataset", "info", out)
    assert code == 0, stderr
    counts = exp.action_counts()
    assert "triples: 5 (16 sensors each)" in stdout
    assert f"forward {counts[0]} (" in stdout and f"left {counts[2]} (" in stdout
    assert "resets: 1" in stdout
    both = np.concatenate([exp.before, exp.after])
    assert f"min {both.min():.3f} m, max {both.max():.3f} m" in stdout
    assert "source: csv" in stdout and "log: magellan_log.csv" in stdout


def test_dataset_info_truncated_file(tmp_path: Path) -> None:
    good = tmp_path / "good.npz"
    assert run("import-log", LOG, "--out", good)[0] == 0
    bad = tmp_path / "bad.npz"
    bad.write_bytes(good.read_bytes()[:200])
    code, _, stderr = run("dataset", "info", bad)
    assert_one_line_error(code, stderr, "bad.npz")


def test_dataset_info_missing_file(tmp_path: Path) -> None:
    code, _, stderr = run("dataset", "info", tmp_path / "none.npz")
    assert_one_line_error(code, stderr, "none.npz", "file not found")


def test_help_for_every_command() -> None:
    for args in (["explore", "--help"], ["import-log", "--help"], ["dataset", "info", "--help"]):
        code, stdout, _ = run(*args)
        assert code == 0 and "Usage" in stdout


# --------------------------------------------------------------------------------------------
# explore
# --------------------------------------------------------------------------------------------


@pytest.mark.parametrize("steps", ["-5", "0"])
def test_explore_rejects_non_positive_steps(tmp_path: Path, steps: str) -> None:
    out = tmp_path / "d.npz"
    code, _, stderr = run("explore", "--steps", steps, "--seed", "1", "--out", out)
    assert_one_line_error(code, stderr, "--steps", "must be at least 1", f"got {steps}")
    assert not out.exists()


def test_explore_rejects_negative_seed(tmp_path: Path) -> None:
    out = tmp_path / "d.npz"
    code, _, stderr = run("explore", "--steps", "5", "--seed", "-2", "--out", out)
    assert_one_line_error(code, stderr, "--seed", "non-negative")
    assert not out.exists()


def test_explore_rejects_bad_config(tmp_path: Path) -> None:
    cfg = tmp_path / "c.toml"
    cfg.write_text("[exploration]\nfar_from_wall_m = -1\n")
    out = tmp_path / "d.npz"
    code, _, stderr = run("explore", "--steps", "5", "--config", cfg, "--out", out)
    assert_one_line_error(code, stderr, "c.toml", "far_from_wall_m")
    assert not out.exists()


def test_explore_unknown_arena(tmp_path: Path) -> None:
    out = tmp_path / "d.npz"
    code, _, stderr = run("explore", "--arena", "atlantis", "--steps", "5", "--out", out)
    assert_one_line_error(code, stderr, "atlantis")
    assert not out.exists()


def test_explore_unknown_arena_leaves_existing_output(tmp_path: Path) -> None:
    out = tmp_path / "d.npz"
    shutil.copy(LOG, out)
    before = out.read_bytes()
    code, _, stderr = run("explore", "--arena", "atlantis", "--steps", "5", "--out", out)
    assert code == 2, stderr
    assert out.read_bytes() == before


def test_explore_writes_a_reproducible_dataset(tmp_path: Path) -> None:
    a, b = tmp_path / "a.npz", tmp_path / "b.npz"
    code, stdout, stderr = run("explore", "--arena", "lab", "--steps", "120", "--seed", "3",
                               "--out", a)
    assert code == 0, stderr
    exp = Experience.load(a)
    assert len(exp) == 120 and exp.metadata["seed"] == 3 and exp.metadata["arena"] == "lab"
    assert "triples: 120 (16 sensors each)" in stdout
    assert f"resets: {exp.n_resets}" in stdout
    counts = exp.action_counts()
    assert f"forward {counts[0]} (" in stdout and f"right {counts[3]} (" in stdout
    assert run("explore", "--arena", "lab", "--steps", "120", "--seed", "3", "--out", b)[0] == 0
    assert a.read_bytes() == b.read_bytes()


def test_explore_takes_defaults_from_config(tmp_path: Path) -> None:
    cfg = tmp_path / "c.toml"
    cfg.write_text("seed = 9\n[exploration]\nsteps = 30\n")
    out = tmp_path / "d.npz"
    code, _, stderr = run("explore", "--config", cfg, "--out", out)
    assert code == 0, stderr
    exp = Experience.load(out)
    assert len(exp) == 30 and exp.metadata["seed"] == 9
    code, _, _ = run("explore", "--config", cfg, "--set", "exploration.steps=12", "--out", out)
    assert code == 0 and len(Experience.load(out)) == 12
