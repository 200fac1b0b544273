"""The results as tables: the summary, Tables 1 and 2 (with Figures 8 and 9) under both readings
of success, the statistical tests, perceptual aliasing and why runs ended."""

from __future__ import annotations

import functools
import math
from collections.abc import Callable, Iterable, Mapping, Sequence
from dataclasses import dataclass
from pathlib import Path
from typing import Any, Generic, TypeVar

import numpy as np
from scipy import stats as sps

from subsymbolic.agent import EndReason
from subsymbolic.experiment import stats
from subsymbolic.experiment.success import Reading
from subsymbolic.fmt import num
from subsymbolic.report.bar_figures import plot_failure_rates, plot_mean_actions
from subsymbolic.report.blocks import FigureJob, Heading, Image, Paragraph, Report
from subsymbolic.report.sections import ReportInputs, rel
from subsymbolic.report.sections.front import TITLE
from subsymbolic.report.tables import (
    Pooled,
    Table,
    actions_block,
    aliasing_block,
    failure_block,
    fisher_block,
    welch_block,
)

__all__ = ["actions", "aliasing", "failure", "reasons", "summary", "tests"]


def _across(values: Sequence[float]) -> tuple[float, float]:
    """The 95 % Student t interval of the mean of per-exploration values (NaNs left out; NaN
    with fewer than two)."""
    x = np.array([v for v in values if math.isfinite(v)], dtype=float)
    if x.size < 2:
        return math.nan, math.nan
    half = float(sps.t.ppf(0.975, x.size - 1)) * float(x.std(ddof=1)) / math.sqrt(x.size)
    return float(x.mean()) - half, float(x.mean()) + half


def _by_seed(inputs: ReportInputs) -> list[list[dict[str, Any]]]:
    """The runs of each exploration, the root seed's first."""
    others = [runs for seed, runs in inputs.explorations.items() if seed != inputs.config.seed]
    return [inputs.results, *others]


_Table = TypeVar("_Table", stats.FailureTable, stats.ActionsTable)


def _reading_tables(
    inputs: ReportInputs,
    reading: Reading,
    table_of: Callable[[Iterable[dict[str, Any]], Sequence[str], int, Reading], _Table],
    value: Callable[[Any], float],
) -> tuple[_Table, Pooled[_Table] | None]:
    """One table under ``reading``: the root exploration's and the pooled one, with per cell the
    95 % interval across explorations of the row's ``value`` (``None`` with one exploration)."""
    planners, n_tasks = inputs.planners, inputs.n_tasks
    table = table_of(inputs.results, planners, n_tasks, reading)
    if len(inputs.seeds) <= 1:
        return table, None
    pooled = table_of(inputs.pooled, planners, n_tasks, reading)
    per_seed = [table_of(runs, planners, n_tasks, reading) for runs in _by_seed(inputs)]
    across = {(r.task, r.planner): _across([value(t[i]) for t in per_seed])
              for i, r in enumerate(table)}
    return table, Pooled(pooled, across)


def _queue_figure(
    part: Report,
    inputs: ReportInputs,
    reading: Reading,
    figure: tuple[str, str, Callable[..., Any]],
) -> Path:
    """Queue in ``part`` the root exploration's bar figure under ``reading``: ``figure`` is its
    file stem, job step and plot function; returns the PNG's path."""
    stem, step, plot = figure
    tag = "" if reading.config is None else "_arrived"
    out = inputs.figures_dir / f"{stem}{tag}.png"
    part.figures.append(FigureJob(step, functools.partial(
        plot, inputs.results, inputs.planners, inputs.n_tasks, out, reading)))
    return out


def _reading_heading(reading: Reading) -> str:
    return reading.label[:1].upper() + reading.label[1:]


def summary(inputs: ReportInputs) -> Report:
    """Headline numbers per planner over all tasks under both readings, beside the paper's: the
    root exploration's failure rate, the one pooled over every exploration, the share of complete
    runs that arrived, and the actions.

    The paper's overall figures are the means of its per-task values over the tasks this run
    has (its cells all had 22 runs, so the mean of its rates is its overall rate).
    """
    results, planners, n_tasks = inputs.results, inputs.planners, inputs.n_tasks
    goal, arrival = inputs.readings
    several = len(inputs.seeds) > 1
    fail = stats.failure_table(results, planners, n_tasks)
    acts = stats.actions_table(results, planners, n_tasks)
    cells = stats.group_cells(results, planners, n_tasks)
    pooled_cells = stats.group_cells(inputs.pooled, planners, n_tasks) if several else cells

    def rate(cell_map: Mapping[tuple[int, str], list[Any]], p: str, reading: Reading) -> str:
        runs = [r for t in range(1, n_tasks + 1) for r in cell_map[(t, p)]]
        k = sum(1 for r in runs if not reading.success(r))
        return f"{num(100.0 * k / len(runs) if runs else math.nan)} ({k}/{len(runs)})"

    rows = []
    for p in planners:
        f_cells = [r for r in fail if r.planner == p]
        paper_rates = [float(r.paper_pct) for r in f_cells if r.paper_pct is not None]
        a_cells = [r for r in acts if r.planner == p]
        means = [r.mean for r in a_cells if math.isfinite(r.mean)]
        paper_means = [float(r.paper_mean) for r in a_cells
                       if r.paper_mean is not None and math.isfinite(r.mean)]
        complete = [r for t in range(1, n_tasks + 1) for r in pooled_cells[(t, p)]
                    if goal.success(r)]
        came = sum(1 for r in complete if arrival.success(r))
        row = [p, rate(cells, p, goal), rate(cells, p, arrival)]
        if several:
            row += [rate(pooled_cells, p, goal), rate(pooled_cells, p, arrival)]
        row += [
            num(sum(paper_rates) / len(paper_rates) if paper_rates else math.nan),
            f"{num(100.0 * came / len(complete) if complete else math.nan)} "
            f"({came}/{len(complete)})",
            num(sum(means) / len(means) if means else math.nan),
            num(sum(paper_means) / len(paper_means) if paper_means else math.nan),
        ]
        rows.append(tuple(row))
    where = "this exploration" if not several else "the root exploration"
    header = ["planner", f"failure %, goal unit ({where})", f"failure %, arrived ({where})"]
    if several:
        header += [f"failure %, goal unit (pooled, {len(inputs.seeds)} explorations)",
                   "failure %, arrived (pooled)"]
    header += ["paper (%)", "complete runs that arrived (%)" + (" (pooled)" if several else ""),
               "actions: mean of task means", "paper"]
    part = Report(TITLE)
    part.add(
        Heading("Summary"),
        Table(tuple(header), tuple(rows),
              "Failure rate over all runs, under both readings (goal unit reached: the robot's "
              "own criterion, the paper's; arrived: it ended at the goal pose); pooled: all runs "
              "of every exploration. Complete runs that arrived: of the runs that reached the "
              "goal unit, those that ended within the arrival tolerance of the goal pose. "
              "Actions: the mean of the per-task means of complete runs of the root exploration "
              "(tasks without a complete run left out). The paper's columns average its Table 1 "
              "and Table 2 over the same tasks."),
    )
    return part


@dataclass(frozen=True)
class _PaperTable(Generic[_Table]):
    """What makes one of the paper's tables with its figure a section (:func:`_paper_table`).

    Attributes
    ----------
    heading
        The section's heading.
    table_of, value
        The statistic (:func:`_reading_tables`): its table of runs, and the row's value whose
        interval across explorations is shown.
    figure
        The bar figure's file stem, job step and plot function (:func:`_queue_figure`).
    block
        The table as a report table (:mod:`subsymbolic.report.tables`).
    pooled
        Which runs the pooled columns pool and which of their values the interval across
        explorations is of (:func:`_pooled_text`).
    captions
        The table's and the figure's captions under a reading, given the sentence on the
        pooled columns (empty with one exploration).
    """

    heading: str
    table_of: Callable[[Iterable[dict[str, Any]], Sequence[str], int, Reading], _Table]
    value: Callable[[Any], float]
    figure: tuple[str, str, Callable[..., Any]]
    block: Callable[[_Table, str, Pooled[_Table] | None], Table]
    pooled: tuple[str, str]
    captions: Callable[[Reading, str], tuple[str, str]]


def _paper_table(inputs: ReportInputs, kind: _PaperTable[_Table]) -> Report:
    """The section of one of the paper's tables: under each reading the table and its figure."""
    part = Report(TITLE)
    part.add(Heading(kind.heading))
    for reading in inputs.readings:
        table, pooled = _reading_tables(inputs, reading, kind.table_of, kind.value)
        out = _queue_figure(part, inputs, reading, kind.figure)
        table_caption, figure_caption = kind.captions(reading, _pooled_text(inputs, kind.pooled))
        part.add(
            Heading(_reading_heading(reading), 3),
            kind.block(table, table_caption, pooled),
            Image(rel(out), figure_caption),
        )
    return part


def _pooled_text(inputs: ReportInputs, pooled: tuple[str, str]) -> str:
    """The caption's sentence on the pooled columns of ``pooled = (runs, values)``; empty with
    one exploration."""
    if len(inputs.seeds) <= 1:
        return ""
    runs, values = pooled
    return (f" Pooled: all {runs} of the {len(inputs.seeds)} explorations, with the 95 % Student "
            f"t interval of the mean of the explorations' {values} (task k of each exploration "
            "is its own k-th random task).")


def _failure_captions(reading: Reading, pooled_text: str) -> tuple[str, str]:
    what = ("incomplete runs" if reading.config is None
            else "runs that did not arrive (incomplete, or complete away from the goal pose)")
    return (f"Failure rate = {what} / runs (failures/runs in brackets) of the root exploration, "
            "with the 95 % Wilson score interval." + pooled_text
            + " Paper: Table 1 (22 runs per cell; the goal unit reached).",
            f"Figure 8{'' if reading.config is None else ' (arrived)'}: failure rate per task and "
            "planner of the root exploration; ours solid with 95 % Wilson intervals, the paper's "
            "hatched beside.")


def _actions_captions(reading: Reading, pooled_text: str) -> tuple[str, str]:
    runs = "complete runs" if reading.config is None else "runs that arrived"
    return (f"Mean and sample SD (ddof = 1) of the number of motor actions over the {runs} only "
            "(the paper's Table 2: complete runs), of the root exploration." + pooled_text,
            f"Figure 9{'' if reading.config is None else ' (arrived)'}: mean number of actions of "
            f"the {runs} of the root exploration (error bars: SD, cut at 0 actions; n per bar); "
            "the paper's Table 2 hatched beside.")


_FAILURE = _PaperTable(
    "Table 1 and Figure 8: failure rate",
    stats.failure_table, lambda row: row.rate_pct,
    ("fig8_failure", "failure rate", plot_failure_rates),
    failure_block, ("runs", "rates"), _failure_captions,
)
_ACTIONS = _PaperTable(
    "Table 2 and Figure 9: number of actions",
    stats.actions_table, lambda row: row.mean,
    ("fig9_actions", "actions", plot_mean_actions),
    actions_block, ("such runs", "means"), _actions_captions,
)


def failure(inputs: ReportInputs) -> Report:
    """Table 1 and Figure 8 under each reading: the failure rate per task and planner, with
    Wilson intervals; with several explorations the pooled rate beside the root seed's, with
    its 95 % interval across explorations."""
    return _paper_table(inputs, _FAILURE)


def actions(inputs: ReportInputs) -> Report:
    """Table 2 and Figure 9 under each reading: the number of actions of the successful runs;
    with several explorations the pooled values beside the root seed's, with the 95 % interval
    of the mean across explorations."""
    return _paper_table(inputs, _ACTIONS)


def _significant(table: stats.WelchTable | stats.FisherTable) -> tuple[int, int]:
    """How many of the tests of ``table`` found a significant difference, and how many could be
    made."""
    return (sum(1 for r in table if r.significant),
            sum(1 for r in table if r.significant is not None))


def tests(inputs: ReportInputs) -> Report:
    """Welch t-tests on the actions and Fisher exact tests on the failures, pair by pair."""
    results, planners, n_tasks = inputs.results, inputs.planners, inputs.n_tasks
    part = Report(TITLE)
    part.add(Heading("Statistical tests"))
    if len(planners) < 2:
        part.add(Paragraph("Only one planner was run; there is nothing to compare."))
        return part
    welch = stats.welch_tests(results, planners, n_tasks)
    alpha = welch[0].alpha if len(welch) else stats.PAPER_ALPHA
    n_sig, n_tested = _significant(welch)
    part.add(
        Paragraph(
            f"**Welch t-tests** on the number of actions of complete runs: {n_sig} of "
            f"{n_tested} testable comparisons differ at p < {alpha:g} (uncorrected). The paper "
            "found no significant difference between the planners (t-test, p = 0.05)."
        ),
        welch_block(welch, alpha),
    )
    fisher = stats.fisher_tests(results, planners, n_tasks)
    n_sig, n_tested = _significant(fisher)
    part.add(
        Paragraph(
            f"**Fisher exact tests** on the failure counts: {n_sig} of {n_tested} comparisons "
            f"differ at p < {alpha:g} (two-sided, uncorrected). The paper reports failure rates "
            "without a test."
        ),
        fisher_block(fisher, alpha),
    )
    return part


def aliasing(inputs: ReportInputs) -> Report:
    """Complete runs that ended far from the goal position: 'complete' by perception only."""
    far_m = inputs.far_m
    table = stats.aliasing_summary(inputs.results, far_m, inputs.planners, inputs.n_tasks)
    n_complete = sum(r.n_complete for r in table)
    part = Report(TITLE)
    part.add(
        Heading("Perceptual aliasing"),
        Paragraph(
            f"**{table.total_far} of {n_complete} complete runs** ended farther than "
            f"{far_m:g} m from the goal position: the robot's perception fell in the goal's map "
            "unit at another place. The paper could judge this only by eye; here the true pose "
            "is known."
        ),
        aliasing_block(table),
    )
    return part


def reasons(inputs: ReportInputs) -> Report:
    """Why runs ended (:class:`subsymbolic.agent.EndReason`, in its order), and the guesses made."""
    results, planners, n_tasks = inputs.results, inputs.planners, inputs.n_tasks
    seen = {str(r["reason"]) for r in results}
    known = [r.value for r in EndReason]
    ends = [x for x in known if x in seen] + sorted(seen - set(known))
    if not ends:
        ends = ["goal"]
    rows = []
    totals: dict[str, dict[str, int]] = {p: dict.fromkeys(ends, 0) for p in planners}
    for t in range(1, n_tasks + 1):
        for p in planners:
            cell = [r for r in results if int(r["task"]) == t and r["planner"] == p]
            counts = [sum(1 for r in cell if r["reason"] == x) for x in ends]
            for x, c in zip(ends, counts, strict=True):
                totals[p][x] += c
            rows.append((str(t), p, str(len(cell)), *(str(c) for c in counts),
                         *_guess_cells(cell)))
    for p in planners:
        cell = [r for r in results if r["planner"] == p and 1 <= int(r["task"]) <= n_tasks]
        rows.append(("all", p, str(len(cell)), *(str(totals[p][x]) for x in ends),
                     *_guess_cells(cell)))
    part = Report(TITLE)
    part.add(
        Heading("Why runs ended"),
        Table(("task", "planner", "runs", *ends, "guessed actions", "actions on guessing "
               "plans", "plans without a known path", "runs that executed a guess"),
              tuple(rows),
              "goal: the perception reached the goal's map unit (complete); no-plan: the planner "
              "found no path; timeout: the simulated time limit passed. Guessed actions: "
              "executed actions whose own link was a guess (a neighbourhood "
              "path leaving a neighbour of the robot's unit, or a guessed RBF link); actions on "
              "guessing plans: those whose plan used a guess anywhere; plans without a known "
              "path: replans where the observed links held no path between the exact units. "
              "Sums over the runs; n/a: a store made before runs recorded it."),
    )
    return part


def _guess_cells(cell: Sequence[Mapping[str, Any]]) -> tuple[str, str, str, str]:
    """The guess counts of a cell of runs: sums, and how many runs executed a guess."""
    guessed = sum(int(r.get("guesses", 0)) for r in cell)
    runs = sum(1 for r in cell if int(r.get("guesses", 0)) > 0)
    if not all("guess_plans" in r for r in cell):
        return str(guessed), "n/a", "n/a", f"{runs} of {len(cell)}"
    on_plans = sum(int(r["guess_plans"]) for r in cell)
    missing = sum(int(r.get("missing_paths", 0)) for r in cell)
    return str(guessed), str(on_plans), str(missing), f"{runs} of {len(cell)}"
