"""The report's figure functions: geometry of links on the torus, CSV numbers, odd inputs."""

from __future__ import annotations

import math
from pathlib import Path
from types import SimpleNamespace
from typing import cast

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st
from matplotlib.axes import Axes
from matplotlib.collections import LineCollection
from matplotlib.figure import Figure
from matplotlib.text import Annotation

from subsymbolic.actions import ACTION_NAMES
from subsymbolic.agent import RunRecord
from subsymbolic.experiment.diagnostics import DiagnosticsTable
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
    for pdf, images in ((files.pdf, 2), (tmp_path / "map_links.pdf", len(ACTION_NAMES))):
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


# ------------------------------------------------------------------------------ what is drawn


class _Captured:
    """Stands in for a figure module's save function: keeps the figure, writes nothing."""

    def __init__(self) -> None:
        self.figures: list[Figure] = []

    def __call__(self, fig: Figure, out: object, *args: object) -> list[Path]:
        self.figures.append(fig)
        return [Path(str(out))]


def _capture(monkeypatch: pytest.MonkeyPatch, module: object, name: str) -> _Captured:
    captured = _Captured()
    monkeypatch.setattr(module, name, captured)
    return captured


def _errorbar_lows(ax: Axes) -> list[float]:
    """The lowest end of every error bar on ``ax``."""
    lows = []
    for collection in ax.collections:
        if isinstance(collection, LineCollection):
            lows += [float(np.min(seg[:, 1])) for seg in collection.get_segments()]
    return lows


def test_fig9_sd_bars_stop_at_zero_and_label_n(monkeypatch: pytest.MonkeyPatch,
                                               tmp_path: Path) -> None:
    import subsymbolic.report.bar_figures as bars

    captured = _capture(monkeypatch, bars, "save_with_numbers")
    # task 1: mean 8, SD 10.6 -- the bar below the mean would reach -2.6
    results = [{"task": 1, "planner": "rbf", "run": r, "complete": True, "actions": a}
               for r, a in ((1, 1), (2, 3), (3, 20))]
    bars.plot_mean_actions(results, ("rbf",), 1, tmp_path / "fig9.png")
    (ax,) = captured.figures[0].axes
    lows = _errorbar_lows(ax)
    assert lows and min(lows) == pytest.approx(0.0)
    labels = [t for t in ax.texts if t.get_text() == "n=3"]
    assert len(labels) == 1 and float(labels[0].get_fontsize()) >= 8
    assert "cut at 0" in ax.get_title()


def test_diagnostics_reference_line_only_over_reversals(monkeypatch: pytest.MonkeyPatch,
                                                        tmp_path: Path) -> None:
    import subsymbolic.report.diagnostics as diag

    captured = _capture(monkeypatch, diag, "save_with_numbers")
    nan = float("nan")
    rows = {
        "original": SimpleNamespace(unmapped_share=0.1, link_reliability=0.5,
                                    guess_reliability=nan, reversal_rate=0.3,
                                    aliasing_share=0.0),
        "rbf": SimpleNamespace(unmapped_share=0.2, link_reliability=0.4,
                               guess_reliability=0.2, reversal_rate=0.2, aliasing_share=0.1),
    }
    table = SimpleNamespace(planners=("original", "rbf"), overall=rows.__getitem__)
    diag.plot_diagnostics(cast(DiagnosticsTable, table), tmp_path / "d.png")
    (ax,) = captured.figures[0].axes
    (line,) = [c for c in ax.collections if isinstance(c, LineCollection)]
    (segment,) = line.get_segments()
    group = [k for k, _ in diag.DIAGNOSTIC_SHARES].index("reversal_rate")
    assert group - 0.5 < segment[:, 0].min() < segment[:, 0].max() < group + 0.5
    assert segment[0, 1] == segment[1, 1] == 25.0
    (na,) = [t for t in ax.texts if isinstance(t, Annotation) and t.get_text() == "n/a"]
    guess = [k for k, _ in diag.DIAGNOSTIC_SHARES].index("guess_reliability")
    assert guess - 0.5 < na.xy[0] < guess  # the original planner's slot, left of the group's middle


def test_map_links_one_panel_per_action(monkeypatch: pytest.MonkeyPatch, tmp_path: Path) -> None:
    import subsymbolic.report.map_figure as mf

    captured = _capture(monkeypatch, mf, "save_figure")
    monkeypatch.setattr(mf, "save_with_numbers", lambda fig, out, *a: captured(fig, out))
    rows, cols = 4, 4
    weights = np.random.default_rng(2).uniform(0.2, 3.0, size=(rows * cols, 5))
    som = SelfOrganisingMap.from_arrays({"weights": weights, "grid_shape": [rows, cols]})
    links = ActionLinks.from_units([0, 1, 5, 6, 7], [0, 1, 2, 3, 0], [1, 2, 9, 15, 3],
                                   n_units=rows * cols)
    mf.plot_map(som, links, tmp_path / "map.png")
    full = captured.figures[0]  # every link, written first
    panels = [ax for ax in full.axes if ax.get_visible() and ax.axison]
    assert len(panels) == len(ACTION_NAMES)
    for a, ax in enumerate(panels):
        (drawn,) = [c for c in ax.collections if isinstance(c, LineCollection)]
        expected = int(np.sum(np.asarray(links.action) == a))
        assert len(drawn.get_segments()) == expected
        assert ax.get_title().startswith(f"{ACTION_NAMES[a]}: {expected} links")


def test_task_labels_sit_where_label_offsets_put_them(monkeypatch: pytest.MonkeyPatch,
                                                      tmp_path: Path, lab: Arena) -> None:
    import subsymbolic.report.arena_figures as af

    captured = _capture(monkeypatch, af, "save_with_numbers")
    tasks = [Task(1, (3.0, 1.0, 0.0), (3.1, 1.1, 1.0)), Task(2, (3.05, 0.95, 3.0),
                                                             (2.9, 1.2, -1.0))]
    af.plot_tasks(lab, tasks, tmp_path / "tasks.png", robot_radius_m=0.2)
    ax = captured.figures[0].axes[0]
    labels = {t.get_text(): t for t in ax.texts
              if isinstance(t, Annotation) and t.get_text()[:1] in ("S", "G")}
    assert set(labels) == {"S1", "G1", "S2", "G2"}
    spots = np.array([label.xyann for label in labels.values()])
    assert all(label.get_fontsize() == 7 for label in labels.values())
    gaps = [float(np.hypot(*(p - q))) for i, p in enumerate(spots) for q in spots[i + 1:]]
    assert min(gaps) > 0.05  # labels apart though the poses are 7 cm apart
    region = [p for p in ax.patches if p.get_label() == "exploration region"]
    assert region and region[0].get_edgecolor()[:3] != (0.0, 0.0, 0.0)
    legend = ax.get_legend()
    assert legend is not None
    assert "exploration region" in [t.get_text() for t in legend.get_texts()]


def test_fig7_legends_sit_below_their_panels(monkeypatch: pytest.MonkeyPatch,
                                             tmp_path: Path) -> None:
    import subsymbolic.report.rbf_figures as rf

    captured = _capture(monkeypatch, rf, "save_figure")
    monkeypatch.setattr(rf, "_write_csv", lambda path, *a: Path(path))
    h = [{"train_rms": [1.0, 0.5, 0.4, 0.4], "val_rms": [1.0, 0.6, 0.55, 0.7]}] * 4
    rf.plot_curves(h, tmp_path / "fig7")
    fig = captured.figures[0]
    fig.canvas.draw()  # lay it out
    for ax in fig.axes:
        legend = ax.get_legend()
        assert legend is not None
        assert legend.get_window_extent().y1 < ax.get_window_extent().y0  # below the panel
