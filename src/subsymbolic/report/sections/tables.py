"""The results as tables: the summary, Tables 1 and 2 (with Figures 8 and 9), the statistical
tests, perceptual aliasing and why runs ended."""

from __future__ import annotations

import functools
import math
from collections.abc import Mapping, Sequence
from typing import Any

from subsymbolic.agent import EndReason
from subsymbolic.experiment import stats
from subsymbolic.fmt import num
from subsymbolic.report.bar_figures import plot_failure_rates, plot_mean_actions
from subsymbolic.report.blocks import FigureJob, Heading, Image, Paragraph, Report
from subsymbolic.report.sections import ReportInputs, rel
from subsymbolic.report.sections.front import TITLE
from subsymbolic.report.tables import (
    Table,
    actions_block,
    aliasing_block,
    failure_block,
    fisher_block,
    welch_block,
)

__all__ = ["actions", "aliasing", "failure", "reasons", "summary", "tests"]


def summary(inputs: ReportInputs) -> Report:
    """Headline numbers: failure rate and actions per planner over all tasks, beside the paper's.

    The paper's overall figures are the means of its per-task values over the tasks this run
    has (its cells all had 22 runs, so the mean of its rates is its overall rate).
    """
    results, planners, n_tasks = inputs.results, inputs.planners, inputs.n_tasks
    fail = stats.failure_table(results, planners, n_tasks)
    acts = stats.actions_table(results, planners, n_tasks)
    rows = []
    for p in planners:
        f_cells = [r for r in fail if r.planner == p]
        n = sum(r.n for r in f_cells)
        k = sum(r.failures for r in f_cells)
        paper_rates = [float(r.paper_pct) for r in f_cells if r.paper_pct is not None]
        a_cells = [r for r in acts if r.planner == p]
        means = [r.mean for r in a_cells if math.isfinite(r.mean)]
        paper_means = [float(r.paper_mean) for r in a_cells
                       if r.paper_mean is not None and math.isfinite(r.mean)]
        rows.append((
            p,
            f"{num(100.0 * k / n if n else math.nan)} ({k}/{n})",
            num(sum(paper_rates) / len(paper_rates) if paper_rates else math.nan),
            num(sum(means) / len(means) if means else math.nan),
            num(sum(paper_means) / len(paper_means) if paper_means else math.nan),
        ))
    part = Report(TITLE)
    part.add(
        Heading("Summary"),
        Table(("planner", "failure rate, all tasks (%)", "paper (%)",
               "actions: mean of task means", "paper"), tuple(rows),
              "Failure rate over all runs of this run directory; actions: the mean of the "
              "per-task means of complete runs (tasks without a complete run left out). The "
              "paper's columns average its Table 1 and Table 2 over the same tasks."),
    )
    return part


def failure(inputs: ReportInputs) -> Report:
    """Table 1 and Figure 8: the failure rate per task and planner, with Wilson intervals."""
    results, planners, n_tasks = inputs.results, inputs.planners, inputs.n_tasks
    table = stats.failure_table(results, planners, n_tasks)
    out = inputs.figures_dir / "fig8_failure.png"
    part = Report(TITLE)
    part.figures.append(FigureJob("failure rate", functools.partial(
        plot_failure_rates, results, planners, n_tasks, out)))
    part.add(
        Heading("Table 1 and Figure 8: failure rate"),
        failure_block(table,
              "Failure rate = incomplete runs / runs (failures/runs in brackets), with the 95 % "
              "Wilson score interval; paper: Table 1 (22 runs per cell)."),
        Image(rel(out),
              "Figure 8: failure rate per task and planner; ours solid with 95 % Wilson "
              "intervals, the paper's hatched beside."),
    )
    return part


def actions(inputs: ReportInputs) -> Report:
    """Table 2 and Figure 9: the number of actions of the complete runs."""
    results, planners, n_tasks = inputs.results, inputs.planners, inputs.n_tasks
    table = stats.actions_table(results, planners, n_tasks)
    out = inputs.figures_dir / "fig9_actions.png"
    part = Report(TITLE)
    part.figures.append(FigureJob("actions", functools.partial(
        plot_mean_actions, results, planners, n_tasks, out)))
    part.add(
        Heading("Table 2 and Figure 9: number of actions"),
        actions_block(table,
              "Mean and sample SD (ddof = 1) of the number of motor actions over the complete "
              "runs only, as in the paper's Table 2."),
        Image(rel(out),
              "Figure 9: mean number of actions of the complete runs (error bars: SD); the "
              "paper's Table 2 hatched beside."),
    )
    return part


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
    n_sig = sum(1 for r in welch if r.significant)
    n_tested = sum(1 for r in welch if r.significant is not None)
    part.add(
        Paragraph(
            f"**Welch t-tests** on the number of actions of complete runs: {n_sig} of "
            f"{n_tested} testable comparisons differ at p < {alpha:g} (uncorrected). The paper "
            "found no significant difference between the planners (t-test, p = 0.05)."
        ),
        welch_block(welch, alpha),
    )
    fisher = stats.fisher_tests(results, planners, n_tasks)
    n_sig = sum(1 for r in fisher if r.significant)
    n_tested = sum(1 for r in fisher if r.significant is not None)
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
