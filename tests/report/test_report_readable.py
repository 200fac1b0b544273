"""Figures a reader can use: labels apart, readable map, honest zero bars, legends, links."""

from __future__ import annotations

import math
from pathlib import Path

import numpy as np
import pytest
from matplotlib.figure import Figure
from matplotlib.lines import Line2D
from matplotlib.patches import FancyArrow
from matplotlib.text import Annotation

from subsymbolic.errors import SubsymbolicError
from subsymbolic.model import Model
from subsymbolic.report import arena_figures, bar_figures, map_figure, saver
from subsymbolic.report.blocks import Image, Report
from subsymbolic.report.render import render_html
from subsymbolic.report.render_pool import background_rendering
from subsymbolic.report.saver import save_figure
from subsymbolic.report.sections.front import scale_banner
from subsymbolic.report.sections.timings import phase_table
from subsymbolic.world import load_arena
from subsymbolic.world.drawing import arena_figure, label_offsets, plot_arena


def test_labels_of_close_poses_go_different_ways() -> None:
    pts = np.array([[1.0, 1.0], [1.05, 1.05], [1.0, 1.08]])
    dirs = np.array(label_offsets(pts, scale_m=0.2))
    spots = pts + 0.2 * dirs
    gaps = [np.hypot(*(spots[i] - spots[j])) for i in range(3) for j in range(i + 1, 3)]
    assert min(gaps) > 0.1  # the default (all up-right) would put two 0.07 m apart


def test_task_labels_do_not_all_take_the_same_corner(tmp_path: Path) -> None:
    fig = Figure()
    ax = fig.add_subplot()
    tasks = [((3.0, 1.0, 0.0), (3.1, 1.05, 1.0)), ((3.05, 1.1, 2.0), (3.2, 1.0, 0.5))]
    plot_arena(ax, load_arena("lab"), tasks=tasks)
    offsets = {a.get_text(): a.xyann for a in ax.texts if isinstance(a, Annotation)}
    assert set(offsets) == {"S1", "G1", "S2", "G2"}
    assert len(set(offsets.values())) > 1


def test_map_draws_one_units_links_and_keeps_the_full_drawing(tmp_path: Path,
                                                              tiny_model_dir: Path) -> None:
    model = Model.load(tiny_model_dir)
    files = map_figure.plot_map(model.som, model.links, tmp_path / "map.png")
    full = map_figure.full_links_path(files.png)
    assert full == tmp_path / "map_links.png"
    assert full.stat().st_size > 0 and full.with_suffix(".pdf").stat().st_size > 0
    with pytest.raises(ValueError, match="not on the"):
        map_figure.plot_map(model.som, model.links, tmp_path / "bad.png", unit=10**6)


def _bars(paper: float, ours: float) -> Figure:
    fig = Figure()
    ax = fig.add_subplot()
    nan = math.nan
    bar_figures._grouped_bars(ax, ["rbf"], 2,
                              {(1, "rbf"): (ours, nan, nan), (2, "rbf"): (nan,) * 3},
                              {(1, "rbf"): (paper, nan, nan), (2, "rbf"): (5.0, nan, nan)})
    return fig


def test_the_papers_zero_bar_does_not_look_like_ours() -> None:
    fig = _bars(paper=0.0, ours=0.0)
    stubs = [ln for ln in fig.axes[0].lines if len(ln.get_xdata()) == 2]
    styles = sorted((ln.get_linestyle(), ln.get_alpha() or 1.0) for ln in stubs)
    assert len(stubs) == 2
    assert styles[0][0] != styles[1][0]  # one dashed, one solid
    assert min(a for _, a in styles) < 1.0


def test_na_labels_are_horizontal_and_readable() -> None:
    fig = _bars(paper=10.0, ours=20.0)
    na = [t for t in fig.axes[0].texts if t.get_text() == "n/a"]
    assert len(na) == 1
    assert na[0].get_rotation() == 0 and na[0].get_fontsize() >= 8


def test_pose_legend_entries_are_dot_and_arrow() -> None:
    fig = Figure()
    ax = fig.add_subplot()
    handle = arena_figures._pose_handle("tab:green", "start")
    legend = ax.legend(handles=[handle],
                       handler_map={arena_figures._PoseHandle: arena_figures._PoseHandler()})
    assert len(legend.legend_handles) == 1
    artists = arena_figures._PoseHandler().create_artists(legend, handle, 0, 0, 20, 7, 10,
                                                           fig.transFigure)
    assert {type(a) for a in artists} == {FancyArrow, Line2D}


def test_background_rendering_writes_the_same_bytes(tmp_path: Path) -> None:
    arena = load_arena("lab")
    serial = save_figure(arena_figure(arena), tmp_path / "serial" / "a.png")
    with background_rendering(2):
        forked = save_figure(arena_figure(arena), tmp_path / "forked" / "a.png")
    for one, two in zip(serial, forked, strict=True):
        assert one.read_bytes() == two.read_bytes()


def test_a_failing_renderer_is_reported(tmp_path: Path) -> None:
    with pytest.raises(SubsymbolicError, match="could not render"), background_rendering(2):
        saver.render_figure(Figure(), ((tmp_path / "x.png", "no-such-format", None),))
    assert not (tmp_path / "x.png").exists()


def test_phase_table_runs_in_order_with_report_and_total() -> None:
    table = phase_table({"report_s": 9.0, "train_s": 2.0, "explore_s": 1.0,
                         "experiment_s": 4.0, "sweep_s": 3.0, "sim_time_s": 99.0}, 0.5)
    assert table is not None
    assert [r[0] for r in table.rows] == ["explore", "train", "rbf sweep", "experiment",
                                          "report", "total"]
    assert table.rows[-1][1] == "10.5 s"
    kept = phase_table({"report_s": 9.0})
    assert kept is not None and kept.rows[0][1] == "9.0 s (an earlier write)"


def test_smoke_runs_are_recognised() -> None:
    from subsymbolic.config import Config, load_config
    from subsymbolic.presets import QUICK_OVERRIDES, smoke_run_kind

    assert smoke_run_kind(Config()) is None
    assert smoke_run_kind(load_config(overrides=list(QUICK_OVERRIDES))) == "quick"
    assert smoke_run_kind(load_config(overrides=["experiment.runs=5"])) == "reduced"
    (banner,) = scale_banner(load_config(overrides=list(QUICK_OVERRIDES)))
    assert "Smoke run" in banner.text
    assert scale_banner(Config()) == []


def test_html_figures_link_to_their_full_size_files(tmp_path: Path) -> None:
    save_figure(arena_figure(load_arena("lab")), tmp_path / "figures" / "a")
    page = render_html(Report("t", [Image("figures/a.png", "cap")]), tmp_path)
    assert '<a href="figures/a.png">' in page and '<a href="figures/a.pdf">PDF</a>' in page


def test_an_unchanged_figure_is_not_drawn_again(tmp_path: Path,
                                                monkeypatch: pytest.MonkeyPatch) -> None:
    drawn: list[str] = []
    real = saver._render

    def counting(fig: Figure, targets: object, dpi: int) -> None:
        drawn.append(fig.axes[0].get_title())
        real(fig, targets, dpi)  # type: ignore[arg-type]

    monkeypatch.setattr(saver, "_render", counting)
    lab = load_arena("lab")

    def figure(title: str) -> Figure:
        fig = arena_figure(lab)
        fig.axes[0].set_title(title)
        return fig

    save_figure(figure("a"), tmp_path / "f.png")
    save_figure(figure("a"), tmp_path / "f.png")  # the same drawing: skipped
    assert drawn == ["a"]
    save_figure(figure("b"), tmp_path / "f.png")  # a change: drawn again
    (tmp_path / "f.pdf").unlink()
    save_figure(figure("b"), tmp_path / "f.png")  # a file missing: drawn again
    assert drawn == ["a", "b", "b"]
    assert saver.figure_fingerprint(figure("c"), (), 150) == saver.figure_fingerprint(
        figure("c"), (), 150)


@pytest.mark.parametrize("complete", [True, False])
def test_a_run_title_fits_the_figure_whole(tmp_path: Path, complete: bool) -> None:
    from PIL import Image as PILImage

    # the longest titles the paper's experiment makes: two-digit task and run numbers, the
    # longest planner name and end reason, three-digit actions and seconds
    rec = {
        "task": 15, "run": 22, "planner": "neighbourhood", "complete": complete,
        "reason": "timeout", "actions": 115, "sim_time_s": 299.6, "final_distance_m": 12.34,
        "trajectory": [[3.0, 1.0, 0.0], [3.2, 1.1, 0.5]],
    }
    out = tmp_path / "run.png"
    arena_figures.plot_run(load_arena("lab"), rec, (3.0, 1.0, 0.0), (3.8, 1.5, 1.0), out)
    pixels = np.asarray(PILImage.open(out).convert("L"))
    band = pixels[: pixels.shape[0] // 10]  # the title's two lines
    inked = np.flatnonzero((band < 128).any(axis=0))
    assert inked.size and inked[0] > 0 and inked[-1] < band.shape[1] - 1  # no letter cut off


def test_a_wide_table_scrolls_in_its_own_box_not_the_page(tmp_path: Path) -> None:
    from subsymbolic.report.blocks import Paragraph, Table

    report = Report("t")
    report.add(Paragraph("before"),
               Table([f"column {i}" for i in range(16)], [[str(i) for i in range(16)]]))
    page = render_html(report, tmp_path)
    assert '<div class="table"><table>' in page and "</table></div>" in page
    assert ".table { overflow-x: auto; }" in page
    assert page.count("<table>") == page.count('<div class="table"><table>') == 1


def test_prose_columns_read_left_and_figures_right(tmp_path: Path) -> None:
    from subsymbolic.report.blocks import Table
    from subsymbolic.report.tables import prose_columns

    claims = Table(
        ("claim", "ours", "failure %", "95 % CI (%)", "verdict", "why (n)"),
        [
            ("The RBF planner fails less", "rbf 78 % (429/550)", "88.2 (97/110)", "61.5–92.7",
             "holds", "CMH p < 0.001"),
            ("The original fails most", "original 90 % (496/550)", "n/a", "–", "not shown",
             "too few runs"),
            ("Table 1 agrees", "1 of 15 inside", "0.0 (0/22)", "0.0–14.9", "does not hold",
             "p = 0.0193"),
        ],
    )
    assert prose_columns(claims) == (True, True, False, False, True, True)
    report = Report("t")
    report.add(claims)
    page = render_html(report, tmp_path)
    assert '<td class="text">rbf 78 % (429/550)</td>' in page
    assert "<td>88.2 (97/110)</td>" in page and "<td>61.5–92.7</td>" in page
    assert '<th class="text">why (n)</th>' in page and "<th>failure %</th>" in page
    assert "td.text, th.text { text-align: left; }" in page
    # a column of numbers with a word in only one cell of three stays a column of figures
    mixed = Table(("n",), [("12",), ("n/a",), ("none",)])
    assert prose_columns(mixed) == (False,)
    assert prose_columns(Table(("empty",), [("",), ("",)])) == (False,)
