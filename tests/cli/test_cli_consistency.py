"""Equal output and options across commands: progress piped to a file, smoke banners, the
hypothesis directory as an argument, and a malformed pose named by its own option."""

from __future__ import annotations

import io
import re
from pathlib import Path

import pytest
from rich.console import Console

from cli_helpers import invoke_bad, invoke_ok
from subsymbolic.cli._common import _PhaseLines, parse_pose, smoke_note
from subsymbolic.config import Config, load_config
from subsymbolic.errors import InputError
from subsymbolic.presets import QUICK_OVERRIDES
from subsymbolic.report.sections.front import scale_banner


def test_progress_into_a_file_prints_one_line_per_phase_with_its_time() -> None:
    out = io.StringIO()
    with _PhaseLines(Console(file=out, force_terminal=False, width=100)) as progress:
        done = progress.add_task("explore", total=3)
        hidden = progress.add_task("never shown", total=2, visible=False)
        left = progress.add_task("experiment", total=10)
        for k in range(1, 4):
            progress.update(done, completed=k)
        progress.update(done, completed=3)  # told once only
        progress.advance(left, 4)
        progress.update(hidden, completed=1)
    lines = out.getvalue().splitlines()
    assert len(lines) == 2, lines
    assert re.fullmatch(r"  explore +3/3 in \d+\.\d s", lines[0])
    assert re.fullmatch(r"  experiment +4/10 \(unfinished\) in \d+\.\d s", lines[1])


def test_a_phase_is_timed_from_when_it_is_first_shown() -> None:
    out = io.StringIO()
    now = [100.0]
    progress = _PhaseLines(Console(file=out, force_terminal=False, width=100))
    progress.get_time = lambda: now[0]
    with progress:
        sweep = progress.add_task("rbf sweep", total=2, visible=False)  # made at the start
        now[0] = 160.0  # another phase ran meanwhile
        progress.update(sweep, completed=1, visible=True)
        now[0] = 172.5
        progress.update(sweep, completed=2)
    assert out.getvalue().splitlines() == ["  rbf sweep    2/2 in 12.5 s"]


def test_rbf_sweep_piped_ends_with_its_elapsed_time(tiny_model_dir: Path, tmp_path: Path) -> None:
    text = invoke_ok(["rbf", "sweep", str(tiny_model_dir), "--sizes", "4", "--out",
                      str(tmp_path / "fig6.png")])
    assert re.search(r"rbf sweep +4/4 in \d+\.\d s", text), text
    assert "0:00:00" not in text and "%" not in text


def test_smoke_banners_name_their_command() -> None:
    quick = load_config(overrides=list(QUICK_OVERRIDES))
    for command in ("reproduce", "study", "hypothesis"):
        note = smoke_note(quick, command)
        assert note is not None and f"smoke run ({command} --quick), not a result" in note
        (banner,) = scale_banner(quick, command)
        assert f"Smoke run ({command} --quick), not a result" in banner.text
    reduced = load_config(overrides=["experiment.runs=3"])
    assert "reduced-scale" in (smoke_note(reduced, "study") or "")
    assert smoke_note(Config(), "study") is None and scale_banner(Config(), "study") == []


def test_hypothesis_takes_its_directory_as_an_argument(tmp_path: Path) -> None:
    # the argument is read (the check of --seeds comes next, before anything runs)
    invoke_bad(["hypothesis", str(tmp_path / "h"), "--seeds", "0"], "--seeds")
    invoke_bad(["hypothesis", "--out", str(tmp_path / "h"), "--seeds", "0"], "--seeds")
    invoke_bad(["hypothesis", str(tmp_path / "a"), "--out", str(tmp_path / "b")],
               "--out", "given twice")
    assert not (tmp_path / "a").exists() and not (tmp_path / "b").exists()


@pytest.mark.parametrize(
    ("text", "fragment"),
    [("3,1", "must be x,y,deg"), ("3,x,0", "not a number"), ("3,1,inf", "finite")],
)
def test_a_malformed_pose_names_its_own_option(text: str, fragment: str) -> None:
    for what in ("goal", "start"):
        with pytest.raises(InputError, match=fragment) as caught:
            parse_pose(text, what)
        assert caught.value.path == f"--{what}"


def test_plan_names_the_malformed_pose_not_the_missing_one(tiny_model_dir: Path) -> None:
    text = invoke_bad(["plan", str(tiny_model_dir), "--goal", "3,1"], "--goal", "goal pose")
    assert "--start" not in text
    invoke_bad(["plan", str(tiny_model_dir), "--goal", "3.8,1.5,0", "--start", "3;1;0"],
               "--start", "start pose")
    invoke_bad(["plan", str(tiny_model_dir), "--goal", "3.8,1.5,0"], "--start")
