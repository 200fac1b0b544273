"""How figures are rendered: the same pixels by every faster path, failures named, no redraws."""

from __future__ import annotations

import functools
import gc
import io
import math
import os
from pathlib import Path
from typing import Any

import numpy as np
import pytest
from matplotlib.figure import Figure
from PIL import Image

from subsymbolic.errors import SubsymbolicError
from subsymbolic.report import arena_figures, render_pool, saver
from subsymbolic.report.render_pool import RenderPool, background_rendering
from subsymbolic.report.saver import save_figure
from subsymbolic.world import Arena, load_arena
from subsymbolic.world.drawing import arena_figure


@pytest.fixture(scope="module")
def lab() -> Arena:
    return load_arena("lab")


def _pixels(path: Path) -> np.ndarray:
    with Image.open(path) as image:
        return np.asarray(image.convert("RGBA"))


def _run(planner: str, traj: list[list[float]], complete: bool, n: int) -> dict[str, Any]:
    return {"planner": planner, "complete": complete, "reason": "goal" if complete else "timeout",
            "actions": max(0, len(traj) - 1), "trajectory": traj, "sim_time_s": 3.0 * n,
            "final_distance_m": 0.1 * n, "task": 1, "run": n,
            "actions_taken": [n % 4] * max(0, len(traj) - 1)}


def _runs(out: Path) -> list[arena_figures.RunPlot]:
    start, goal = (3.0, 1.0, 0.0), (3.8, 1.5, math.pi / 2)
    return [
        arena_figures.RunPlot(_run("original", [[3.0, 1.0, 0.0], [3.4, 1.1, 0.3], [3.7, 1.4, 1.2]],
                             True, 1), start, goal, out / "a.png"),
        # no trajectory: no end pose, another legend
        arena_figures.RunPlot(_run("rbf", [], False, 2), start, goal, out / "b.png"),
        arena_figures.RunPlot(_run("neighbourhood", [[3.0, 1.0, 0.0], [2.5, 0.8, 2.0],
                                               [2.2, 1.6, 2.5], [2.6, 1.9, 1.0]], False, 3),
                        start, goal, out / "c.png", title="a title of its own"),
        arena_figures.RunPlot(_run("original", [[3.0, 1.0, 0.0], [3.2, 1.3, 0.9]], True, 4), start,
                        goal, out / "d.png"),
    ]


def test_png_pixels_are_savefigs(tmp_path: Path, lab: Arena) -> None:
    fig = arena_figure(lab, trajectory=np.array([[1.0, 1.0], [2.0, 1.5]]))
    png, _ = save_figure(fig, tmp_path / "a.png")
    reference = io.BytesIO()
    arena_figure(lab, trajectory=np.array([[1.0, 1.0], [2.0, 1.5]])).savefig(
        reference, format="png", dpi=150)
    reference.seek(0)
    with Image.open(reference) as image:
        expected = np.asarray(image.convert("RGBA"))
    assert np.array_equal(_pixels(png), expected)
    with Image.open(png) as image:
        assert image.mode == "RGB"  # an opaque figure: no alpha channel to compress


def test_plot_runs_draws_plot_runs_figures(tmp_path: Path, lab: Arena) -> None:
    runs = _runs(tmp_path / "many")
    files = arena_figures.plot_runs(lab, runs, robot_radius_m=0.2)
    assert [f.png for f in files] == [r.out for r in runs]
    for run, made in zip(runs, files, strict=True):
        one = arena_figures.plot_run(lab, run.record, run.start_pose, run.goal_pose,
                               tmp_path / "one" / run.out.name, robot_radius_m=0.2,
                               title=run.title)
        assert np.array_equal(_pixels(made.png), _pixels(one.png)), run.out.name
        assert made.pdf.stat().st_size > 0
        assert made.csv.read_bytes() == one.csv.read_bytes()


def test_plot_runs_in_the_background_draws_the_same(tmp_path: Path, lab: Arena) -> None:
    here = arena_figures.plot_runs(lab, _runs(tmp_path / "here"))
    with background_rendering(2):
        away = arena_figures.plot_runs(lab, _runs(tmp_path / "away"))
        assert render_pool.background_workers() == 2
    assert render_pool.background_workers() == 1
    for one, two in zip(here, away, strict=True):
        assert np.array_equal(_pixels(one.png), _pixels(two.png))


def test_plot_runs_draws_nothing_that_is_drawn_already(tmp_path: Path, lab: Arena) -> None:
    files = arena_figures.plot_runs(lab, _runs(tmp_path))
    before = {f.png: (f.png.stat().st_ino, f.pdf.stat().st_ino) for f in files}
    again = arena_figures.plot_runs(lab, _runs(tmp_path))  # files are replaced, never rewritten
    assert {f.png: (f.png.stat().st_ino, f.pdf.stat().st_ino) for f in again} == before
    changed = _runs(tmp_path)
    changed[1] = changed[1]._replace(title="changed")
    arena_figures.plot_runs(lab, changed)
    assert files[1].png.stat().st_ino != before[files[1].png][0]
    assert files[0].png.stat().st_ino == before[files[0].png][0]


def test_a_run_figures_fingerprint_does_not_depend_on_the_runs_before_it(
        tmp_path: Path, lab: Arena) -> None:
    # each run is drawn after the others on one reused figure; its fingerprint is that of the
    # run alone, so a later report with fewer (or other) runs before it keeps its files
    files = arena_figures.plot_runs(lab, _runs(tmp_path))
    before = [(f.png.stat().st_ino, f.pdf.stat().st_ino) for f in files]
    for k in range(1, len(files)):
        again = arena_figures.plot_runs(lab, _runs(tmp_path)[k:k + 1])
        assert (again[0].png.stat().st_ino, again[0].pdf.stat().st_ino) == before[k], k


def test_plot_runs_lays_a_figure_out_again_when_its_title_grows(tmp_path: Path,
                                                                lab: Arena) -> None:
    # the layout of a run is reused only while what it measures is the same: a title of three
    # lines (taller than the others') moves the axes, and the figure is laid out anew
    runs = _runs(tmp_path / "many")
    runs.insert(1, runs[0]._replace(out=tmp_path / "many" / "tall.png",
                                    title="a title\nof three lines"))
    files = arena_figures.plot_runs(lab, runs)
    for run, made in zip(runs, files, strict=True):
        one = arena_figures.plot_run(lab, run.record, run.start_pose, run.goal_pose,
                               tmp_path / "one" / run.out.name, title=run.title)
        assert np.array_equal(_pixels(made.png), _pixels(one.png)), run.out.name


class _Gate:
    """A pipe that forked renderers wait on until the test opens it: a job that blocks on it
    keeps its renderer busy for exactly as long as the test wants, with no sleep."""

    def __init__(self) -> None:
        self.read_end, self.write_end = os.pipe()

    def wait(self) -> None:
        """In a renderer: block until the gate opens."""
        assert os.read(self.read_end, 1) == b"1"

    def open(self, waiting: int) -> None:
        """Let ``waiting`` renderers through."""
        os.write(self.write_end, b"1" * waiting)

    def close(self) -> None:
        os.close(self.read_end)
        os.close(self.write_end)


@pytest.fixture
def gate() -> Any:
    g = _Gate()
    yield g
    g.close()


def _counting_forks(pool: RenderPool) -> list[list[str]]:
    """Record what each renderer the pool forks is given."""
    forks: list[list[str]] = []
    fork = pool._fork

    def counted(batch: list[tuple[Any, str, int]]) -> None:
        forks.append([what for _, what, _ in batch])
        fork(batch)

    pool._fork = counted  # type: ignore[method-assign]
    return forks


def test_small_waiting_figures_go_to_one_renderer(tmp_path: Path, gate: _Gate) -> None:
    pool = RenderPool(2)
    forks = _counting_forks(pool)

    def write(name: str, wait: bool = False) -> None:
        if wait:
            gate.wait()
        (tmp_path / name).write_text("x")

    pool.submit(lambda: write("busy", wait=True), "busy")
    pool.submit(lambda: write("busy too", wait=True), "busy too")
    for name in ("a", "b", "c", "d"):  # both renderers are busy (at the gate): these wait
        pool.submit(functools.partial(write, name), name)
    pool.submit(lambda: write("big"), "big", weight=render_pool._MIN_SHARE + 1)
    assert forks == [["busy"], ["busy too"]] and len(pool.pending) == 5
    gate.open(2)
    pool.drain()
    assert not pool.failures
    # a share each: the small ones together (a fork costs about as much as drawing a small
    # figure), the big one apart
    assert forks == [["busy"], ["busy too"], ["a", "b", "c", "d"], ["big"]]
    assert {p.name for p in tmp_path.iterdir()} == {"busy", "busy too", "a", "b", "c", "d",
                                                    "big"}


def test_a_figures_weight_counts_its_arrows_and_markers() -> None:
    fig = Figure()
    ax = fig.add_subplot()
    n = 1200
    ax.quiver(np.zeros(n), np.zeros(n), np.ones(n), np.ones(n))  # its paths: made when drawn
    assert saver.figure_weight(fig) == 1 + n // 500
    ax.scatter(np.zeros(n), np.zeros(n))  # one path, n offsets
    assert saver.figure_weight(fig) == 1 + 2 * (n // 500)


def test_an_unsampled_image_is_nearest_in_the_png_and_its_own_size_in_the_pdf(
        tmp_path: Path) -> None:
    # what plot_map relies on: interpolation="none" draws the PNG pixel for pixel as "nearest"
    # (Agg cannot draw an image unsampled) and puts the data's own pixels in the PDF
    data = np.random.default_rng(3).uniform(size=(5, 7))

    def figure(interpolation: str) -> Figure:
        fig = Figure(figsize=(4, 3), layout="constrained")
        fig.add_subplot().imshow(data, cmap="Greys", interpolation=interpolation,
                                 interpolation_stage="rgba")
        return fig

    none_png, none_pdf = save_figure(figure("none"), tmp_path / "none.png")
    nearest_png, nearest_pdf = save_figure(figure("nearest"), tmp_path / "nearest.png")
    assert np.array_equal(_pixels(none_png), _pixels(nearest_png))
    assert _pdf_image_sizes(none_pdf) == [(7, 5)]
    assert all(w > 7 and h > 5 for w, h in _pdf_image_sizes(nearest_pdf))  # enlarged first


def _pdf_image_sizes(pdf: Path) -> list[tuple[int, int]]:
    """(width, height) of every image XObject of a PDF (its dictionaries are not compressed)."""
    import re

    found = re.findall(rb"/Subtype /Image\s*/Width (\d+)\s*/Height (\d+)", pdf.read_bytes())
    return [(int(w), int(h)) for w, h in found]


def test_a_failing_figure_in_a_batch_is_named_and_the_others_are_written(
        tmp_path: Path, gate: _Gate) -> None:
    pool = RenderPool(1)
    forks = _counting_forks(pool)

    def write(name: str, wait: bool = False) -> None:
        if wait:
            gate.wait()
        (tmp_path / name).write_text("x")

    def fail() -> None:
        raise RuntimeError("no such thing")

    pool.submit(lambda: write("first", wait=True), "first")
    # the one worker is busy (at the gate): the next three wait, then go to one renderer
    pool.submit(lambda: write("second"), "second")
    pool.submit(fail, "the broken one")
    pool.submit(lambda: write("fourth"), "fourth")
    gate.open(1)
    pool.drain()
    assert forks == [["first"], ["second", "the broken one", "fourth"]]
    assert pool.failures == ["the broken one: RuntimeError: no such thing"]
    assert {p.name for p in tmp_path.iterdir()} == {"first", "second", "fourth"}


def test_after_an_error_no_waiting_figure_is_drawn(tmp_path: Path, gate: _Gate) -> None:
    pool = RenderPool(1)

    def write(name: str, wait: bool = False) -> None:
        if wait:
            gate.wait()
        (tmp_path / name).write_text("x")

    pool.submit(lambda: write("running", wait=True), "running")
    pool.submit(lambda: write("waiting"), "waiting")  # the one worker is busy: it waits
    assert len(pool.pending) == 1
    gate.open(1)
    pool.drain(render_pending=False)  # what background_rendering does after an error
    assert [p.name for p in tmp_path.iterdir()] == ["running"]


def test_renderers_do_not_reap_other_children(tmp_path: Path, lab: Arena,
                                              gate: _Gate) -> None:
    pid = os.fork()
    if pid == 0:  # a child of the caller's own, alive while the renderers come and go
        try:
            gate.wait()
        finally:
            os._exit(7)
    try:
        with background_rendering(2):
            save_figure(arena_figure(lab), tmp_path / "a.png")
        assert os.waitpid(pid, os.WNOHANG) == (0, 0)  # still there, not reaped by the pool
    finally:
        gate.open(1)
        _, status = os.waitpid(pid, 0)
    assert os.WEXITSTATUS(status) == 7


def test_the_fingerprint_sees_tick_labels_without_making_ticks() -> None:
    def figure(labels: list[str]) -> Figure:
        fig = Figure()
        ax = fig.add_subplot()
        ax.bar([1, 2], [3, 4])
        ax.set_xticks([1, 2], labels)
        return fig

    one, two = figure(["a", "b"]), figure(["a", "c"])
    key = saver.figure_fingerprint(one, (), 150)
    assert key != saver.figure_fingerprint(two, (), 150)
    assert key == saver.figure_fingerprint(figure(["a", "b"]), (), 150)
    assert key == saver.figure_fingerprint(one, (), 150)  # asking again changes nothing


def test_a_renderer_failure_raises(tmp_path: Path) -> None:
    with pytest.raises(SubsymbolicError, match=r"could not render.*x\.png"), \
            background_rendering(2):
        render_pool.run_in_background(lambda: save_figure(Figure(), tmp_path / "y.txt"), "x.png")


def test_the_report_leaves_the_collector_as_it_found_it(tmp_path: Path) -> None:
    from subsymbolic.report.report import write_report

    assert gc.get_freeze_count() == 0
    with pytest.raises(SubsymbolicError):
        write_report(tmp_path / "missing")
    assert gc.get_freeze_count() == 0  # what it froze, it unfroze
    own = [object()]  # the caller's own frozen objects stay frozen
    gc.freeze()
    try:
        with pytest.raises(SubsymbolicError):
            write_report(tmp_path / "missing")
        assert gc.get_freeze_count() > 0
        assert all(o is not own for o in gc.get_objects())  # not back in a generation
    finally:
        gc.unfreeze()
    assert any(o is own for o in gc.get_objects())


def test_building_a_report_writes_nothing_and_names_every_figure_it_draws(
        tmp_path: Path, tiny_model_dir: Path) -> None:
    from report_rundir import build_run_dir

    from subsymbolic.experiment.rundir import RunDirFiles
    from subsymbolic.report.blocks import Gallery, Image
    from subsymbolic.report.report import DRAW_ORDER, build_report
    from subsymbolic.report.sections import ReportInputs

    files = RunDirFiles.of(build_run_dir(tmp_path, tiny_model_dir))
    config = files.read_config()
    inputs = ReportInputs(root=files.path, figures_dir=files.figures_dir, config=config,
                          tasks=files.read_tasks(), results=files.read_results(config),
                          arena=files.read_arena(config), model=files.read_model(),
                          timings=files.read_timings(), sweep=files.read_sweep())
    before = sorted(p.relative_to(files.path) for p in files.path.rglob("*"))
    report = build_report(inputs)
    assert sorted(p.relative_to(files.path) for p in files.path.rglob("*")) == before
    steps = [job.step for job in report.figures]
    assert steps == sorted(steps, key=DRAW_ORDER.index)  # the example runs first
    for job in report.figures:
        job.draw()
    images = [b for b in report.blocks if isinstance(b, Image)]
    images += [i for b in report.blocks if isinstance(b, Gallery) for i in b.images]
    assert images and all((files.path / i.path).is_file() for i in images)


def test_a_bad_model_stops_the_report_before_any_figure_is_written(
        tmp_path: Path, tiny_model_dir: Path) -> None:
    from report_rundir import build_run_dir

    from subsymbolic.errors import InputError
    from subsymbolic.report.report import write_report

    run = build_run_dir(tmp_path, tiny_model_dir)
    (run / "model" / "som.npz").write_text("garbage")
    # the example runs are drawn while the model is read (with two renderers): not written
    with pytest.raises(InputError, match=r"som\.npz"):
        write_report(run)
    figures_dir = run / "figures"
    assert not figures_dir.exists() or not list(figures_dir.iterdir())
    assert not (run / "report.md").exists()


def test_held_figures_are_written_on_release(tmp_path: Path, lab: Arena) -> None:
    with background_rendering(2, hold=True) as pool:
        assert pool.held
        png, _ = save_figure(arena_figure(lab), tmp_path / "a.png")
        pool.release()
        assert not pool.held
        later, _ = save_figure(arena_figure(lab), tmp_path / "b.png")
    assert png.is_file() and later.is_file()
    assert not render_pool.active().held


def test_a_renderer_loads_no_module(tmp_path: Path) -> None:
    """The fork rule (subsymbolic.processes): a forked renderer runs only code loaded before
    the fork. Checked in a fresh interpreter, where nothing has been drawn before."""
    import subprocess
    import sys

    script = f'''
import sys
from pathlib import Path
from subsymbolic.report import arena_figures
from subsymbolic.report.render_pool import background_rendering, run_in_background
from subsymbolic.report.saver import save_figure
from subsymbolic.world import load_arena
from subsymbolic.world.drawing import arena_figure

lab = load_arena("lab")
out = Path({str(tmp_path)!r})
run = arena_figures.RunPlot({{"planner": "rbf", "complete": True, "reason": "goal",
                              "actions": 1, "trajectory": [[3.0, 1.0, 0.0], [3.4, 1.1, 0.3]]}},
                             (3.0, 1.0, 0.0), (3.8, 1.5, 1.0), out / "run.png")


def checked(job):
    def run_it():
        before = set(sys.modules)
        job()
        new = sorted(set(sys.modules) - before)
        if new:
            raise RuntimeError(f"loaded {{new}}")
    return run_it


with background_rendering(2):
    fig = arena_figure(lab)  # built here, rendered in a renderer
    run_in_background(checked(lambda: save_figure(fig, out / "a.png")), "a.png")
    run_in_background(checked(lambda: arena_figures.plot_runs(lab, [run])), "run.png")
'''
    done = subprocess.run([sys.executable, "-c", script], capture_output=True, text=True,
                          timeout=120)
    assert done.returncode == 0, done.stderr
    assert (tmp_path / "a.png").is_file() and (tmp_path / "run.png").is_file()
