"""The report's figure functions: geometry of links on the torus, CSV numbers, odd inputs."""

from __future__ import annotations

import math
from pathlib import Path

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from subsymbolic.agent import RunRecord
from subsymbolic.experiment.tasks import Task
from subsymbolic.perception.som import SelfOrganisingMap
from subsymbolic.planning.links import ActionLinks
from subsymbolic.report.arena_figures import plot_run, plot_tasks
from subsymbolic.report.bar_figures import plot_failure_rates, plot_mean_actions
from subsymbolic.report.blocks import Heading, Image, Paragraph, Report, Table
from subsymbolic.report.figures import read_csv
from subsymbolic.report.map_figure import link_segments, plot_map
from subsymbolic.report.render import render_html, render_markdown
from subsymbolic.world import Arena, load_arena


@pytest.fixture(scope="module")
def lab() -> Arena:
    return load_arena("lab")


# ------------------------------------------------------------------------------ map geometry


@settings(max_examples=200, deadline=None)
@given(
    rows=st.integers(1, 40),
    cols=st.integers(1, 40),
    data=st.data(),
    toroidal=st.booleans(),
)
def test_link_segments_take_the_short_way_round(rows: int, cols: int, data: st.DataObject,
                                                toroidal: bool) -> None:
    n = rows * cols
    src = np.array(data.draw(st.lists(st.integers(0, n - 1), min_size=1, max_size=20)))
    tgt = np.array(data.draw(st.lists(st.integers(0, n - 1), min_size=len(src),
                                      max_size=len(src))))
    x, y, dx, dy, wraps = link_segments(rows, cols, src, tgt, toroidal)
    assert np.array_equal(y * cols + x, src)
    r1, c1 = np.divmod(tgt, cols)
    if toroidal:
        # the arrow ends on the target, modulo the torus, by the shortest displacement
        assert np.array_equal((x + dx) % cols, c1) and np.array_equal((y + dy) % rows, r1)
        assert np.all(np.abs(dx) <= cols // 2) and np.all(np.abs(dy) <= rows // 2)
        direct_dc = np.abs(c1 - x)
        assert np.all(np.abs(dx) == np.minimum(direct_dc, cols - direct_dc))
    else:
        assert np.array_equal(x + dx, c1) and np.array_equal(y + dy, r1)
    outside = (x + dx < 0) | (x + dx >= cols) | (y + dy < 0) | (y + dy >= rows)
    assert np.array_equal(wraps, outside)
    if not toroidal:
        assert not wraps.any()


def test_plot_map_csv_counts_unique_links(tmp_path: Path) -> None:
    rows, cols = 3, 4
    weights = np.random.default_rng(0).uniform(0.2, 3.0, size=(rows * cols, 5))
    som = SelfOrganisingMap.from_arrays({"weights": weights, "grid_shape": [rows, cols]})
    before = [0, 0, 0, 1, 5, 11, 11, 3]
    action = [0, 0, 1, 2, 3, 0, 1, 2]
    after = [1, 1, 4, 1, 6, 0, 8, 3]  # a duplicate (0,0,1), two self-links (1,2,1), (3,2,3)
    links = ActionLinks.from_units(before, action, after, n_units=rows * cols)
    files = plot_map(som, links, tmp_path / "map.png")
    assert files.png.is_file() and files.pdf.is_file()
    table = read_csv(files.csv)
    unique = {(b, a, t) for b, a, t in zip(before, action, after, strict=True) if b != t}
    for row in table:
        u = int(row["unit"])
        assert int(row["in_degree"]) == sum(1 for _, _, t in unique if t == u)
        assert int(row["out_degree"]) == sum(1 for b, _, _ in unique if b == u)
        assert (int(row["row"]), int(row["col"])) == divmod(u, cols)
        assert (row["no_incoming"] == "true") == (int(row["in_degree"]) == 0)
    assert float(table[5]["u_matrix"]) == pytest.approx(som.u_matrix()[1, 1])


def test_plot_map_pdfs_carry_the_map_at_its_own_size(tmp_path: Path) -> None:
    # each map image (U-matrix, links per unit; the full links drawing's U-matrix) is put in
    # the PDF as rows x cols cells for the viewer to scale, not enlarged to 150 dpi first
    import re

    rows, cols = 3, 4
    weights = np.random.default_rng(1).uniform(0.2, 3.0, size=(rows * cols, 5))
    som = SelfOrganisingMap.from_arrays({"weights": weights, "grid_shape": [rows, cols]})
    links = ActionLinks.from_units([0, 1, 5], [0, 1, 2], [1, 2, 9], n_units=rows * cols)
    files = plot_map(som, links, tmp_path / "map.png")
    for pdf, images in ((files.pdf, 2), (tmp_path / "map_links.pdf", 1)):
        # an image's dictionary is not compressed: "/Subtype /Image /Width w /Height h"
        found = re.findall(rb"/Subtype /Image\s*/Width (\d+)\s*/Height (\d+)",
                           pdf.read_bytes())
        # (the colorbars are images too, rasterized as before)
        sizes = [(int(w), int(h)) for w, h in found]
        assert sizes.count((cols, rows)) == images, (pdf.name, sizes)


# ------------------------------------------------------------------------------ bar figures


def test_failure_csv_marks_empty_cells_and_missing_paper_values(tmp_path: Path) -> None:
    results = [{"task": 1, "planner": "custom", "run": r, "complete": r != 2} for r in (1, 2, 3)]
    results += [{"task": 7, "planner": "rbf", "run": 1, "complete": False}]
    files = plot_failure_rates(results, ("rbf", "custom"), 7, tmp_path / "fig8.png")
    rows = {(int(r["task"]), r["planner"]): r for r in read_csv(files.csv)}
    assert len(rows) == 14
    assert rows[(1, "rbf")]["n"] == "0" and rows[(1, "rbf")]["rate_pct"] == ""
    assert rows[(1, "rbf")]["paper_pct"] == "14"
    assert float(rows[(1, "custom")]["rate_pct"]) == pytest.approx(100 / 3)
    assert rows[(1, "custom")]["paper_pct"] == ""  # not a planner of the paper
    assert rows[(7, "rbf")]["rate_pct"] == "100.0" and rows[(7, "rbf")]["paper_pct"] == ""
    assert float(rows[(7, "rbf")]["ci_high_pct"]) == 100.0


def test_actions_csv_uses_complete_runs_only(tmp_path: Path) -> None:
    results = [
        {"task": 1, "planner": "original", "run": 1, "complete": True, "actions": 4},
        {"task": 1, "planner": "original", "run": 2, "complete": True, "actions": 10},
        {"task": 1, "planner": "original", "run": 3, "complete": False, "actions": 99},
        {"task": 2, "planner": "original", "run": 1, "complete": True, "actions": 5},
        {"task": 2, "planner": "neighbourhood", "run": 1, "complete": False, "actions": 9},
    ]
    files = plot_mean_actions(results, ("original", "neighbourhood"), 2, tmp_path / "fig9")
    assert files.png.name == "fig9.png" and files.csv.name == "fig9.csv"
    rows = {(int(r["task"]), r["planner"]): r for r in read_csv(files.csv)}
    assert float(rows[(1, "original")]["mean"]) == 7.0
    assert float(rows[(1, "original")]["sd"]) == pytest.approx(math.sqrt(18.0))
    assert rows[(2, "original")]["sd"] == ""  # one complete run: no SD
    assert rows[(2, "neighbourhood")]["n_complete"] == "0"
    assert rows[(2, "neighbourhood")]["mean"] == ""
    assert float(rows[(2, "neighbourhood")]["paper_mean"]) == 15.2


# ------------------------------------------------------------------------------ arena figures


def test_plot_run_takes_a_record_or_a_dict(tmp_path: Path, lab: Arena) -> None:
    traj = [[3.0, 1.0, 0.0], [3.5, 1.0, 0.0], [3.5, 1.0, math.radians(40)]]
    record = RunRecord(
        planner="rbf", complete=False, reason="timeout", actions=2, sim_time_s=301.0,
        final_distance_m=0.7, final_heading_error_deg=50.0, plans=2, guesses=1, max_radius=0,
        goal_unit=3, start_unit=4, trajectory=traj, actions_taken=[0, 2],
    )
    start, goal = (3.0, 1.0, 0.0), (3.8, 1.5, math.pi / 2)
    a = plot_run(lab, record, start, goal, tmp_path / "a.png")
    b = plot_run(lab, record.to_dict(), start, goal, tmp_path / "b.png", robot_radius_m=0.2)
    rows_a, rows_b = read_csv(a.csv), read_csv(b.csv)
    assert rows_a == rows_b
    assert [r["action"] for r in rows_a] == ["", "forward", "left"]
    assert float(rows_a[2]["heading_deg"]) == pytest.approx(40.0)
    with pytest.raises(TypeError):
        plot_run(lab, [1, 2, 3], start, goal, tmp_path / "c.png")


def test_plot_run_without_trajectory_draws_the_start(tmp_path: Path, lab: Arena) -> None:
    start = (3.0, 1.0, 0.5)
    files = plot_run(lab, {"planner": "original", "complete": False, "reason": "no-plan",
                           "actions": 0, "trajectory": []}, start, (3.5, 1.5, 0.0),
                     tmp_path / "empty.png")
    rows = read_csv(files.csv)
    assert len(rows) == 1 and float(rows[0]["heading_deg"]) == pytest.approx(math.degrees(0.5))


def test_plot_tasks_keeps_task_numbers(tmp_path: Path, lab: Arena) -> None:
    tasks = [Task(5, (3.0, 1.0, 0.0), (3.8, 1.5, 1.0)), Task(2, (3.5, 0.6, 3.0), (2.9, 1.7, -1.0))]
    files = plot_tasks(lab, tasks, tmp_path / "tasks.png", robot_radius_m=0.2)
    rows = read_csv(files.csv)
    assert [int(r["task"]) for r in rows] == [2, 5]
    assert float(rows[1]["distance_m"]) == pytest.approx(math.hypot(0.8, 0.5))


# ------------------------------------------------------------------------------ rendering


def test_renderers_escape_their_markup(tmp_path: Path) -> None:
    png = tmp_path / "figures" / "x.png"
    png.parent.mkdir()
    png.write_bytes(b"\x89PNG\r\n\x1a\nfake")
    report = Report("T", [
        Heading("T & <co>", 1),
        Paragraph("a **bold** <script>"),
        Table(("a|b", "c"), (("1 | 2", "<3>"),), "cap"),
        Image("figures/x.png", "an <image>"),
    ])
    md = render_markdown(report)
    assert "| a\\|b | c |" in md and "| 1 \\| 2 | <3> |" in md and "*cap*" in md
    page = render_html(report, tmp_path)
    assert "<h1>T &amp; &lt;co&gt;</h1>" in page
    assert "<strong>bold</strong> &lt;script&gt;" in page
    assert "<td>&lt;3&gt;</td>" in page and "<caption>cap</caption>" in page
    assert 'src="data:image/png;base64,iVBORw0KGgpmYWtl"' in page
