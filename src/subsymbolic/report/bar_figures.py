"""The paper's Figures 8 and 9 as grouped bars: per task and planner, ours beside the paper's.

* :func:`plot_failure_rates` -- Fig. 8: failure rate per task and planner, ours with a 95 %
  Wilson interval, beside the paper's Table 1.
* :func:`plot_mean_actions` -- Fig. 9: mean (SD) number of actions of the complete runs, beside
  the paper's Table 2.

Each writes the figure as PNG and PDF and the numbers it draws as a CSV beside them.

Examples
--------
>>> import tempfile
>>> from pathlib import Path
>>> from subsymbolic.report.figures import read_csv
>>> rs = [{"task": 1, "planner": "rbf", "complete": i % 4 > 0, "actions": 2 * (i % 4)}
...       for i in range(8)]
>>> files = plot_failure_rates(rs, ["rbf"], 1, Path(tempfile.mkdtemp()) / "fig8.png")
>>> read_csv(files.csv)[0]["rate_pct"]
'25.0'
>>> files = plot_mean_actions(rs, ["rbf"], 1, Path(tempfile.mkdtemp()) / "fig9.png")
>>> read_csv(files.csv)[0]["mean"]
'4.0'
"""

from __future__ import annotations

import math
import os
from collections.abc import Iterable, Mapping, Sequence
from typing import Any

from matplotlib.axes import Axes
from matplotlib.figure import Figure
from matplotlib.patches import Patch

from subsymbolic.experiment.stats import actions_table, failure_table
from subsymbolic.experiment.success import GOAL_UNIT, Reading
from subsymbolic.report.figures import FigureFiles, planner_colour, save_with_numbers

__all__ = ["plot_failure_rates", "plot_mean_actions"]

#: Bar heights and error bars by ``(task, planner)``: ``(height, err_low, err_high)``.
_Cells = Mapping[tuple[int, str], tuple[float, float, float]]
#: :func:`_grouped_bars`' arguments after the axes: planners, n_tasks, ours, paper, labels.
_Bars = tuple[Sequence[str], int, _Cells, _Cells, Mapping[tuple[int, str], str] | None]

def _grouped_bars(
    ax: Axes,
    planners: Sequence[str],
    n_tasks: int,
    ours: _Cells,
    paper: _Cells,
    labels: Mapping[tuple[int, str], str] | None = None,
) -> None:
    """Bars per task: per planner ours (solid) and the paper's (hatched, lighter) beside it.

    ``ours`` / ``paper`` map ``(task, planner)`` to ``(height, err_low, err_high)``; NaN heights
    are not drawn (a small "n/a" marks our missing cells), NaN errors get no error bar, and a
    bar of height 0 is marked "0" so it is not mistaken for a missing one. ``labels`` are small
    texts written at the foot of our bars.
    """
    has_paper = any(math.isfinite(v[0]) for v in paper.values())
    per_planner = 2 if has_paper else 1
    n_bars = per_planner * len(planners)
    group = 0.84
    w = group / n_bars
    for j, p in enumerate(planners):
        colour = planner_colour(p, planners)
        for kind in ("ours", "paper") if has_paper else ("ours",):
            slot = j * per_planner + (1 if kind == "paper" else 0)
            offset = -group / 2 + (slot + 0.5) * w
            cells = ours if kind == "ours" else paper
            xs, hs = [], []
            ex, ey, lo, hi = [], [], [], []
            for t in range(1, n_tasks + 1):
                h, el, eh = cells.get((t, p), (math.nan, math.nan, math.nan))
                x = t + offset
                if not math.isfinite(h):
                    if kind == "ours":
                        ax.annotate("n/a", (x, 0.0), xytext=(0, 3), textcoords="offset points",
                                    ha="center", va="bottom", fontsize=8, color=colour,
                                    fontweight="bold", zorder=5)
                    continue
                xs.append(x)
                hs.append(h)
                if h == 0:
                    if kind == "ours":  # a solid stub, like our bars
                        ax.plot([x - w / 2, x + w / 2], [0.0, 0.0], color=colour, lw=2.5,
                                solid_capstyle="butt", zorder=3, clip_on=False)
                    else:  # the paper's: a light dashed stub, like its hatched bars
                        ax.plot([x - w / 2, x + w / 2], [0.0, 0.0], color=colour, lw=1.5,
                                ls=(0, (2, 1)), alpha=0.6, solid_capstyle="butt", zorder=3,
                                clip_on=False)
                    ax.annotate("0", (x, 0.0), xytext=(0, 3), textcoords="offset points",
                                ha="center", va="bottom", fontsize=7, zorder=5,
                                color=colour if kind == "ours" else "0.45",
                                fontstyle="normal" if kind == "ours" else "italic",
                                bbox={"boxstyle": "square,pad=0.1", "fc": "white", "ec": "none"})
                if math.isfinite(el) and math.isfinite(eh) and (el > 0 or eh > 0):
                    ex.append(x)
                    ey.append(h)
                    lo.append(el)
                    hi.append(eh)
                if kind == "ours" and labels and (t, p) in labels:
                    top = h + (eh if math.isfinite(eh) else 0.0)
                    ax.annotate(labels[(t, p)], (x, top), xytext=(0, 2),
                                textcoords="offset points", ha="center", va="bottom",
                                fontsize=8, rotation=90, color=colour, zorder=4)
            if not xs:
                continue
            if kind == "ours":
                ax.bar(xs, hs, width=w, color=colour, edgecolor=colour, zorder=2)
                ecolour = "black"
            else:
                ax.bar(xs, hs, width=w, color=colour, alpha=0.35, hatch="///",
                       edgecolor=colour, lw=0.8, zorder=2)
                ecolour = "0.4"
            if ex:
                ax.errorbar(ex, ey, yerr=[lo, hi], fmt="none", ecolor=ecolour, elinewidth=0.9,
                            capsize=2.0, zorder=3)
    ax.set_xticks(range(1, n_tasks + 1))
    ax.set_xlim(0.5, n_tasks + 0.5)
    ax.set_xlabel("task")
    ax.grid(axis="y", color="0.9", zorder=0)
    ax.set_axisbelow(True)
    handles: list[Any] = [Patch(facecolor=planner_colour(p, planners), label=p) for p in planners]
    handles.append(Patch(facecolor="0.35", label="ours"))
    if has_paper:
        handles.append(Patch(facecolor="0.35", alpha=0.35, hatch="///", edgecolor="0.35",
                             label="paper"))
    ax.legend(handles=handles, loc="upper left", bbox_to_anchor=(1.01, 1.0), fontsize=8,
              frameon=False)


def _bar_figure(
    out: str | os.PathLike[str],
    bars: _Bars,
    axis: tuple[float, str, str],
    numbers: tuple[Sequence[str], Iterable[Sequence[Any]]],
) -> FigureFiles:
    """Draw one grouped-bar figure and save it with its numbers (Figs. 8 and 9).

    ``bars`` are :func:`_grouped_bars`' arguments after the axes, ``axis`` the y axis' top,
    the y label and the title, ``numbers`` the CSV's header and rows
    (:func:`~subsymbolic.report.figures.save_with_numbers`).
    """
    fig = Figure(figsize=(10.0, 4.8), layout="constrained")
    ax = fig.add_subplot()
    _grouped_bars(ax, *bars)
    y_top, ylabel, title = axis
    ax.set_ylim(0.0, y_top)
    ax.set_ylabel(ylabel)
    # placed (the ticks are below), not searched for at every draw
    ax.set_title(title, fontsize=10, y=1.0)
    return save_with_numbers(fig, out, *numbers)


def _numbers(
    table: Iterable[object], columns: tuple[str, ...]
) -> tuple[tuple[str, ...], list[tuple[Any, ...]]]:
    """A figure's CSV header and rows: the ``columns``, each row's fields of those names."""
    return columns, [tuple(getattr(r, c) for c in columns) for r in table]


def _tag(reading: Reading) -> str:
    """Nothing for the paper's reading; `` (arrived)`` for the experimenter's."""
    return "" if reading.config is None else " (arrived)"


def plot_failure_rates(
    results: Iterable[Mapping[str, Any]],
    planners: Sequence[str],
    n_tasks: int,
    out: str | os.PathLike[str],
    reading: Reading = GOAL_UNIT,
) -> FigureFiles:
    """Fig. 8: failure rate (%) per task and planner, ours beside the paper's Table 1.

    Our bars carry 95 % Wilson score intervals of the failure proportion; the paper's bars
    (:data:`~subsymbolic.experiment.stats.PAPER_FAILURE_RATE`, 22 runs each) are hatched and
    lighter, beside ours. The numbers come from
    :func:`~subsymbolic.experiment.stats.failure_table`; the CSV has one row per task and
    planner: ``task, planner, n, failures, rate_pct, ci_low_pct, ci_high_pct, paper_pct``.

    Parameters
    ----------
    results
        Run result dicts (``task``, ``planner``, ``complete``).
    planners
        The planners, in bar order.
    n_tasks
        Tasks ``1..n_tasks`` are drawn.
    out
        Figure path (``.png``; PDF and CSV beside it).
    reading
        What counts as success (:mod:`subsymbolic.experiment.success`): the goal unit reached
        (the paper's, the default) or arrived (the title says "(arrived)").

    Returns
    -------
    FigureFiles
        The PNG, PDF and CSV written (example: the module's).
    """
    table = failure_table(results, planners, n_tasks, reading)
    ours = {}
    paper = {}
    for r in table:
        rate = r.rate_pct
        ours[(r.task, r.planner)] = (rate, rate - r.ci_low_pct, r.ci_high_pct - rate)
        pp = math.nan if r.paper_pct is None else float(r.paper_pct)
        paper[(r.task, r.planner)] = (pp, math.nan, math.nan)
    runs = sorted({r.n for r in table})
    runs_text = ", ".join(str(n) for n in runs) if len(runs) <= 3 else f"{runs[0]}-{runs[-1]}"
    return _bar_figure(
        out, (table.planners, n_tasks, ours, paper, None),
        (105.0,
         "failure rate (% of runs incomplete)" if reading.config is None
         else "failure rate (% of runs that did not arrive)",
         f"Figure 8{_tag(reading)}: failure rate per task (ours: {runs_text} runs per bar, "
         "95 % Wilson interval; paper: Table 1, 22 runs)"),
        _numbers(table, ("task", "planner", "n", "failures", "rate_pct", "ci_low_pct",
                         "ci_high_pct", "paper_pct")),
    )


def plot_mean_actions(
    results: Iterable[Mapping[str, Any]],
    planners: Sequence[str],
    n_tasks: int,
    out: str | os.PathLike[str],
    reading: Reading = GOAL_UNIT,
) -> FigureFiles:
    """Fig. 9: mean number of actions of the complete runs per task and planner, with SD.

    Our bars (mean, error bar one sample SD, ``ddof=1``) stand beside the paper's Table 2
    (:data:`~subsymbolic.experiment.stats.PAPER_ACTIONS`, hatched, lighter). Cells without a
    complete run are marked "n/a". The numbers come from
    :func:`~subsymbolic.experiment.stats.actions_table`; the CSV has one row per task and
    planner: ``task, planner, n_complete, mean, sd, paper_mean, paper_sd``.

    Parameters
    ----------
    results, planners, n_tasks, out, reading
        As for :func:`plot_failure_rates`; the results also need ``actions``.

    Returns
    -------
    FigureFiles
        As for :func:`plot_failure_rates`.
    """
    table = actions_table(results, planners, n_tasks, reading)
    ours = {}
    paper = {}
    for r in table:
        # the bars below the mean stop at 0: a run has no fewer than 0 actions
        sd = r.sd if math.isfinite(r.sd) else math.nan
        ours[(r.task, r.planner)] = (r.mean, min(sd, r.mean), sd)
        pm = math.nan if r.paper_mean is None else float(r.paper_mean)
        ps = math.nan if r.paper_sd is None else float(r.paper_sd)
        paper[(r.task, r.planner)] = (pm, min(ps, pm), ps)
    labels = {(r.task, r.planner): f"n={r.n_complete}" for r in table if r.n_complete}
    tops = [h + e for h, _, e in list(ours.values()) + list(paper.values())
            if math.isfinite(h)]
    tops = [v for v in tops if math.isfinite(v)] or [1.0]
    return _bar_figure(
        out, (table.planners, n_tasks, ours, paper, labels),
        (1.2 * max(tops),  # room for the n labels above the bars
         "actions per complete run (mean ± SD)" if reading.config is None
         else "actions per run that arrived (mean ± SD)",
         f"Figure 9{_tag(reading)}: mean number of motor actions of complete runs per "
         "task (error bars: SD, cut at 0; n = complete runs; paper: Table 2)"),
        _numbers(table, ("task", "planner", "n_complete", "mean", "sd", "paper_mean",
                         "paper_sd")),
    )
