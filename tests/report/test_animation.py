"""Step-throughs of stored runs: the replay repeats the store, and the GIF, MP4 and HTML forms."""

from __future__ import annotations

import base64
import json
import re
import shutil
import subprocess
import tempfile
from pathlib import Path

import numpy as np
import pytest

from cli_helpers import invoke_bad, invoke_ok
from subsymbolic.config import Config
from subsymbolic.errors import InputError
from subsymbolic.experiment.executors import Execution
from subsymbolic.experiment.rundir import RunDirFiles
from subsymbolic.experiment.runner import RunContext
from subsymbolic.pipeline import RunDirectory
from subsymbolic.report.animation import (
    StepThrough,
    gif_bytes,
    html_page,
    write_animation,
    write_step_throughs,
)
from subsymbolic.report.replay import replay, replay_run


@pytest.fixture(scope="module")
def run_dir(tmp_path_factory: pytest.TempPathFactory, tiny_config: Config) -> Path:
    """A tiny experiment made for real (12 runs), so that its runs can be replayed."""
    rd = RunDirectory(tmp_path_factory.mktemp("anim") / "run", tiny_config)
    rd.experiment(execution=Execution("serial"))
    return rd.path


def _stored(run_dir: Path) -> list[dict]:
    files = RunDirFiles(run_dir)
    return files.read_results(files.read_config())


def _longest(run_dir: Path) -> dict:
    return max(_stored(run_dir), key=lambda r: (r["actions"], r["task"], r["run"]))


def test_replay_repeats_every_stored_run_with_its_plans(run_dir: Path) -> None:
    for row in _stored(run_dir):
        rep = replay_run(run_dir, row["task"], row["planner"], row["run"])
        assert rep.record["actions_taken"] == row["actions_taken"]
        extra = 1 if row["reason"] == "no-plan" else 0
        assert len(rep.plans) == row["actions"] + extra == row["plans"]
        # each plan was made from the unit perceived at its step, and led with the action taken
        for i, plan in enumerate(rep.plans[: row["actions"]]):
            assert plan is not None
            assert plan.start_unit == row["units"][i]
            assert plan.first_action == row["actions_taken"][i]
        if extra:
            assert rep.plans[-1] is None or rep.plans[-1].first_action is None


def test_a_replay_that_differs_from_the_store_is_refused(run_dir: Path) -> None:
    files = RunDirFiles(run_dir)
    config = files.read_config()
    row = _longest(run_dir)
    changed = {**row, "actions_taken": [*row["actions_taken"][:-1], 3 - row["actions_taken"][-1]]}
    with pytest.raises(InputError, match=r"did not give the stored run.*actions_taken"):
        replay(RunContext(config, files.read_model(), tuple(files.read_tasks(config)),
                          arena=files.read_arena(config)), changed)


def test_unknown_runs_are_refused_naming_what(run_dir: Path) -> None:
    with pytest.raises(InputError, match="not in the results store"):
        replay_run(run_dir, 1, "rbf", 99)
    with pytest.raises(InputError, match="not one of this experiment's"):
        replay_run(run_dir, 1, "nonesuch", 1)
    with pytest.raises(InputError, match="task 7 is not one"):
        replay_run(run_dir, 7, "rbf", 1)


def test_frames_change_with_the_step_and_the_last_tells_the_end(run_dir: Path) -> None:
    row = _longest(run_dir)
    steps = StepThrough(replay_run(run_dir, row["task"], row["planner"], row["run"]), dpi=40)
    assert steps.n_frames == row["actions"] + 1
    first, second = steps.frame(0), steps.frame(1)
    assert first.shape == (240, 480, 3) and first.dtype == np.uint8
    assert not np.array_equal(first, second)
    assert np.array_equal(steps.frame(0), first)  # a frame does not depend on those before
    captions = steps.captions()
    assert captions[0].startswith(f"step 0 of {row['actions']}: action 1 is ")
    assert captions[-1].startswith(f"end after {row['actions']} actions")
    assert ("did not arrive" in captions[-1]) != steps.replay.arrived


def test_a_reused_step_through_draws_what_a_new_one_does(run_dir: Path) -> None:
    rows = sorted(_stored(run_dir), key=lambda r: (r["task"], r["planner"], r["run"]))
    first, second = (replay_run(run_dir, r["task"], r["planner"], r["run"])
                     for r in (rows[0], rows[-1]))
    assert first.task != second.task
    reused = StepThrough(first, dpi=40)
    reused.frame(0)
    reused.use(second)
    fresh = StepThrough(second, dpi=40)
    assert reused.n_frames == fresh.n_frames
    for i in (0, fresh.n_frames - 1):
        assert np.array_equal(reused.frame(i), fresh.frame(i))


def test_gif_and_mp4_have_one_frame_per_pose(run_dir: Path, tmp_path: Path) -> None:
    iio = pytest.importorskip("imageio.v3")
    row = _longest(run_dir)
    steps = StepThrough(replay_run(run_dir, row["task"], row["planner"], row["run"]))
    gif = iio.imread(write_animation(steps, tmp_path / "run.gif"), index=None)
    assert gif.shape[:3] == (steps.n_frames, 480, 960)
    pytest.importorskip("imageio_ffmpeg")
    mp4 = iio.imread(write_animation(steps, tmp_path / "run.mp4", fps=5), plugin="FFMPEG",
                     index=None)
    assert mp4.shape == (steps.n_frames, 480, 960, 3)
    assert not list(tmp_path.glob(".*partial*"))


def test_gif_bytes_keeps_the_frames_colours() -> None:
    iio = pytest.importorskip("imageio.v3")
    frames = np.full((3, 8, 40, 3), 255, dtype=np.uint8)
    frames[1, :, :10] = (0xE0, 0x7B, 0x00)  # the plan's colour
    frames[2, :, 10:20] = (128, 128, 128)
    back = iio.imread(gif_bytes(frames, 4.0), index=None)[..., :3]
    assert back.shape == frames.shape
    assert np.abs(back.astype(int) - frames.astype(int)).max() <= 8


def test_html_page_is_self_contained() -> None:
    page = html_page([b"\x89PNG-a", b"\x89PNG-b"], ["one", "two </script> <b>"], "T <x>")
    assert "<script src" not in page and "http://" not in page and "https://" not in page
    assert "T &lt;x&gt;" in page
    data = _page_data(page)
    assert data["captions"][1] == "two </script> <b>"
    assert base64.b64decode(data["frames"][1].split(",", 1)[1]) == b"\x89PNG-b"
    with pytest.raises(ValueError, match="one caption per frame"):
        html_page([b"x"], [], "T")


def _find(pattern: str, text: str) -> str:
    """The first group of ``pattern`` in ``text`` (failing the test where it is absent)."""
    match = re.search(pattern, text, re.S)
    assert match is not None, f"{pattern!r} not found"
    return match.group(1)


def _page_data(text: str) -> dict:
    return json.loads(_find(r'<script id="data" type="application/json">(.*?)</script>', text))


def _chromium() -> str | None:
    for name in ("chromium", "chromium-browser", "google-chrome"):
        if shutil.which(name):
            return name
    return None


def _dom_after(browser: str, page: Path, frame: int) -> str:
    with tempfile.TemporaryDirectory(prefix="chromium_profile_") as profile:
        proc = subprocess.run(
            [browser, "--headless", "--no-sandbox", "--disable-gpu", "--disable-quic",
             "--no-first-run", "--disable-background-networking", "--disable-component-update",
             "--disable-sync", f"--user-data-dir={profile}", "--dump-dom",
             f"{page.resolve().as_uri()}?frame={frame}"],
            capture_output=True, text=True, timeout=120, check=False)
    assert proc.returncode == 0, proc.stderr[-2000:]
    return proc.stdout


def test_html_slider_changes_the_frame_in_chromium(run_dir: Path, tmp_path: Path) -> None:
    browser = _chromium()
    if browser is None:
        pytest.skip("chromium is not installed (Debian: apt-get install chromium)")
    row = _longest(run_dir)
    steps = StepThrough(replay_run(run_dir, row["task"], row["planner"], row["run"]), dpi=40)
    page = write_animation(steps, tmp_path / "run.html")
    text = page.read_text(encoding="utf-8")
    data = _page_data(text)
    assert len(data["frames"]) == steps.n_frames
    last = steps.n_frames - 1
    seen = {}
    for frame in (0, 2, last, last + 50):  # past the end: the slider's last position
        dom = _dom_after(browser, page, frame)
        img = _find(r'(<img id="frame"[^>]*>)', dom)
        shown = int(_find(r'data-frame="(\d+)"', img))
        src = _find(r'src="([^"]+)"', img)
        assert shown == min(frame, last)
        assert src == data["frames"][shown]  # the frame the slider points at is the one shown
        caption = _find(r'<p id="caption">(.*?)</p>', dom)
        assert caption.replace("&lt;", "<").replace("&gt;", ">").replace("&amp;", "&") \
            == data["captions"][shown]
        seen[shown] = src
    assert len(set(seen.values())) == 3  # frames 0, 2 and the last differ


def test_cli_writes_a_step_through_and_refuses_bad_input(run_dir: Path, tmp_path: Path) -> None:
    row = _longest(run_dir)
    out = tmp_path / "steps.gif"
    text = invoke_ok(["animate", str(run_dir), "--task", str(row["task"]), "--planner",
                      row["planner"], "--run", str(row["run"]), "--out", str(out)])
    assert f"{row['actions'] + 1} frames" in text and out.read_bytes()[:6] == b"GIF89a"
    base = ["animate", str(run_dir), "--task", "1", "--planner", "rbf", "--run", "1"]
    invoke_bad([*base, "--out", str(tmp_path / "x.png")], "--out", ".gif, .mp4, .html")
    invoke_bad([*base, "--out", str(out), "--fps", "0"], "--fps")
    invoke_bad(["animate", str(run_dir), "--task", "0", "--planner", "rbf", "--run", "1",
                "--out", str(out)], "--task")


def test_report_pages_are_drawn_once_and_only_for_runs_that_replay(run_dir: Path,
                                                                  tmp_path: Path) -> None:
    files = RunDirFiles(run_dir)
    config = files.read_config()
    tasks, model, arena = files.read_tasks(config), files.read_model(), files.read_arena(config)
    rows = sorted(_stored(run_dir), key=lambda r: r["actions"])[:2]
    pages = [(row, tmp_path / f"run_{k}.html") for k, row in enumerate(rows)]
    write_step_throughs(config, tasks, model, arena, pages, dpi=30)
    stamps = [page.stat().st_mtime_ns for _, page in pages]
    assert all(page.read_text(encoding="utf-8").startswith("<!DOCTYPE html>")
               for _, page in pages)
    write_step_throughs(config, tasks, model, arena, pages, dpi=30)  # the same: not drawn again
    assert [page.stat().st_mtime_ns for _, page in pages] == stamps
    other = {**rows[0], "actions_taken": [9, *rows[0]["actions_taken"]]}  # not what was run
    write_step_throughs(config, tasks, model, arena, [(other, pages[0][1])], dpi=30)
    assert not pages[0][1].exists() and pages[1][1].exists()
