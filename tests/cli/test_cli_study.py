"""``subsymbolic study``: the quick study, resuming, a user's arena, bad input (one line, 2)."""

from __future__ import annotations

import json
from pathlib import Path

import pytest

from cli_helpers import invoke_bad, invoke_ok
from subsymbolic.config import data_path
from subsymbolic.experiment.study_files import StudyFiles
from subsymbolic.studies.study import Study
from tiny_setup import TINY_OVERRIDES


def _tiny_args() -> list[str]:
    args = []
    for item in TINY_OVERRIDES:
        args += ["--set", item]
    return args


def test_quick_study_end_to_end_then_resume(tmp_path: Path) -> None:
    target = tmp_path / "study"
    out = invoke_ok(["study", str(target), "--quick", "--executor", "serial"])
    assert "4 made now, 4 of 4 finished" in " ".join(out.split())
    assert "Failure rate: the paper's level is matched" in " ".join(out.split())
    for name in ("study.json", "study.csv", "study.md", "study.html", "figures/study.png",
                 "figures/study.pdf", "figures/study.csv"):
        assert (target / name).is_file(), name
    study = Study.open(target)
    assert [c.name for c in study.conditions] == ["som.rows=8, som.cols=8",
                                                  "som.rows=12, som.cols=12"]
    assert len(study.seeds) == 2
    csv_lines = (target / "study.csv").read_text().splitlines()
    assert len(csv_lines) == 1 + 2 * 2 * 3
    # again with no options: the study's own design, nothing to do
    before = (target / "study.csv").read_text()
    again = invoke_ok(["study", str(target)])
    assert "0 made now, 4 of 4 finished" in " ".join(again.split())
    assert (target / "study.csv").read_text() == before


def test_vary_and_seeds_with_a_user_arena(tmp_path: Path) -> None:
    arena = tmp_path / "room.toml"
    arena.write_text(data_path("arenas", "lab.toml").read_text().replace('name = "lab"',
                                                                         'name = "room"'))
    target = tmp_path / "study"
    invoke_ok(["study", str(target), "--arena", str(arena), "--vary", "som.rows,som.cols=6,6;7,7",
               "--vary", "exploration.steps=300,400", "--seeds", "1", "--executor", "serial",
               *_tiny_args()])
    study = Study.open(target)
    assert len(study.cells) == 4
    assert all(c.config.arena == str(arena) for c in study.cells)
    assert all((c.path / "arena.toml").read_bytes() == arena.read_bytes() for c in study.cells)
    header = (target / "study.csv").read_text().splitlines()[0].split(",")
    assert header[2:5] == ["som.rows", "som.cols", "exploration.steps"]
    assert "room" in (target / "study.md").read_text()


@pytest.mark.parametrize(
    ("args", "fragments"),
    [
        (["--vary", "som.rows"], ("--vary", "is not KEY=VALUES")),
        (["--vary", "som.rowz=6,8"], ("unknown configuration key 'som.rowz'",)),
        (["--vary", "som.rows=0,8"], ("som.rows", "greater than or equal to 1")),
        (["--vary", "som.rows,som.cols=6,7,8"], ("--vary", "3 values for 2 keys")),
        (["--vary", "som.rows=6,8", "--vary", "som.rows=9"], ("varied twice",)),
        (["--vary", "seed=1,2"], ("--seeds",)),
        (["--seeds", "0"], ("--seeds", "at least 1")),
        (["--seed", "-1"], ("--seed", "non-negative")),
        (["--workers", "0"], ("--workers", "at least 1")),
        (["--arena", "no-such-arena"], ("no-such-arena",)),
        (["--arena", ""], ("--arena", "empty")),
        (["--set", "som.rows=x"], ("som.rows",)),
        (["--executor", "threads"], ("unknown executor 'threads'",)),
        (["--executor", "serial", "--scheduler", "local"], ("--scheduler", "'serial'")),
    ],
)
def test_bad_input_is_one_line_and_exit_2(
    tmp_path: Path, args: list[str], fragments: tuple[str, ...]
) -> None:
    target = tmp_path / "study"
    out = invoke_bad(["study", str(target), "--quick", *args], *fragments)
    assert len(out.strip().splitlines()) == 1, out
    assert not target.exists()


def test_bad_arena_file_is_one_line(tmp_path: Path) -> None:
    bad = tmp_path / "bad.toml"
    bad.write_text("name = 'x'\n[[walls]]\npoints = [[0, 0]]\n")
    target = tmp_path / "study"
    out = invoke_bad(["study", str(target), "--quick", "--arena", str(bad)], str(bad))
    assert len(out.strip().splitlines()) == 1, out
    assert not target.exists()


def test_a_different_design_on_an_existing_study_is_refused(tmp_path: Path) -> None:
    target = tmp_path / "study"
    invoke_ok(["study", str(target), "--vary", "som.rows,som.cols=6;7", "--seeds", "1",
               "--executor", "serial", *_tiny_args()])
    index = (target / StudyFiles.index.name).read_bytes()
    invoke_bad(["study", str(target), "--vary", "som.rows,som.cols=6;8", "--seeds", "1",
                "--executor", "serial", *_tiny_args()], "different study")
    assert (target / StudyFiles.index.name).read_bytes() == index
    assert json.loads(index)["design"]["seeds"] == [20031]


def test_a_run_directory_is_not_taken_for_a_study(tmp_path: Path) -> None:
    run = tmp_path / "run"
    invoke_ok(["experiment", str(run), "--executor", "serial", *_tiny_args()])
    invoke_bad(["study", str(run), "--quick"], "not a study")
