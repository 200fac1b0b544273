""""Why runs fail": the measured mechanisms behind the failure level, per planner and task."""

from __future__ import annotations

import functools
import math
from collections.abc import Callable, Sequence

from subsymbolic.experiment import stats
from subsymbolic.experiment.diagnostics import DiagnosticsTable, diagnostics_table
from subsymbolic.fmt import pct
from subsymbolic.report.blocks import FigureJob, Heading, Image, Paragraph, Report
from subsymbolic.report.diagnostics import plot_diagnostics
from subsymbolic.report.sections import ReportInputs, rel
from subsymbolic.report.sections.front import TITLE
from subsymbolic.report.tables import diagnostics_block

__all__ = ["why_runs_fail"]


def _span(values: Sequence[float], fmt: Callable[[float], str], unit: str = "") -> str:
    """``lo–hi`` (or one value) of the finite ``values``, ``unit`` once at the end."""
    finite = [v for v in values if math.isfinite(v)]
    if not finite:
        return "n/a"
    lo, hi = fmt(min(finite)), fmt(max(finite))
    return (lo if lo == hi else f"{lo}–{hi}") + unit


def _share(v: float) -> str:
    return f"{100.0 * v:.0f}"


def _plural(n: int, word: str) -> str:
    return f"{n} {word}" + ("" if n == 1 else "s")


def _diagnostics_prose(table: DiagnosticsTable, time_limit_s: float) -> list[str]:
    """Conclusions drawn from the diagnostics, as sentences (each only where its numbers exist)."""
    rows = {p: table.overall(p) for p in table.planners}
    lines: list[str] = []
    ends = []
    for p, r in rows.items():
        failed = r.runs - r.goal
        if not failed:
            ends.append(f"{p} never failed")
            continue
        part = (f"{p} failed {failed} times: {_plural(r.no_plan, 'no-plan stop')} and "
                f"{_plural(r.timeout, 'time-out')}")
        if r.other_end:
            part += f" and {r.other_end} other"
        if r.no_plan and math.isfinite(r.unmapped_share):
            part += (f" ({r.no_plan_unmapped} of the stops in a unit no exploration perception "
                     "maps to)")
        ends.append(part)
    if ends:
        lines.append("**End reasons.** " + "; ".join(ends) + ".")
    gaps = [f"{p} executed a guessed link in {r.runs_past_gap_guessing} of the "
            f"{r.runs_past_gap} runs that went on past a missing path"
            for p, r in rows.items() if r.runs_past_gap and r.guessed_actions]
    if gaps:
        lines.append("**Guesses.** " + "; ".join(gaps) + " (they timed out, or reached the "
                     "goal after a replan without a known path).")
    budget = [r.budget_actions for r in rows.values()]
    spa = [r.seconds_per_action for r in rows.values()]
    paper_means = [m for t in range(1, table.n_tasks + 1)
                   for m, _ in stats.PAPER_ACTIONS.get(t, {}).values()]
    if any(math.isfinite(v) for v in budget):
        text = (f"**The time budget.** One action costs {_span(spa, lambda v: f'{v:.2f}')} "
                f"simulated seconds, so the {time_limit_s:g} s limit holds about "
                f"{_span(budget, lambda v: f'{v:.0f}')} actions")
        if paper_means:
            finite = [v for v in budget if math.isfinite(v)]
            text += (f"; the paper's complete runs took {min(paper_means):.1f}–"
                     f"{max(paper_means):.1f} actions on average, so a run times out only "
                     f"after {min(finite) / max(paper_means):.1f} times the paper's longest "
                     "mean run")
        lines.append(text + ".")
    rel = [r.link_reliability for r in rows.values()]
    if any(math.isfinite(v) for v in rel):
        guess = [(p, r.guess_reliability) for p, r in rows.items()
                 if r.guessed_actions and math.isfinite(r.guess_reliability)]
        held = _span(rel, _share, " %")
        text = (f"**Links are unreliable.** After an executed action the robot's perception "
                f"fell in the unit the plan's link led to in only {held} of the actions")
        if guess:
            text += " (guessed links: " + ", ".join(f"{p} {pct(v)}" for p, v in guess) + ")"
        lines.append(text + ": a plan is a guess about the next unit at best, and the robot "
                     "replans after every action.")
    rev = [r.reversal_rate for r in rows.values()]
    if any(math.isfinite(v) for v in rev):
        hi = max(v for v in rev if math.isfinite(v))
        judged = ("more than a random walk's 25 %" if hi > 0.25
                  else "no more than a random walk's 25 %")
        lines.append(f"**The robot oscillates.** {_span(rev, _share, ' %')} of consecutive actions "
                     f"undo the one before (forward/backward, left/right), {judged}: a plan's "
                     "next step often leads back to where the last one started.")
    unm = [r.unmapped_share for r in rows.values()]
    if any(math.isfinite(v) for v in unm):
        lines.append(f"**Unexplored perceptions.** {_span(unm, _share, ' %')} of the "
                     "perceptions fell in units no exploration perception maps to; from such "
                     "a unit no observed link leads on.")
    ali = [r.aliasing_share for r in rows.values()]
    if any(math.isfinite(v) for v in ali):
        lines.append(f"**Aliasing.** {_span(ali, _share, ' %')} of the complete runs ended "
                     "far from the goal pose: the goal's unit is reached at other places too, so "
                     "'complete' overstates success.")
    return lines


def why_runs_fail(inputs: ReportInputs) -> Report:
    """The diagnostics (:func:`subsymbolic.experiment.diagnostics.diagnostics_table`): what
    they say in sentences, as a table and as a figure."""
    far_m = inputs.far_m
    time_limit_s = inputs.config.experiment.time_limit_s
    links = inputs.model.links
    mapped = sorted({*links.source.tolist(), *links.target.tolist(), *links.self_unit.tolist()})
    table = diagnostics_table(inputs.results, inputs.planners, inputs.n_tasks, mapped, far_m,
                              time_limit_s)
    out = inputs.figures_dir / "diagnostics.png"
    part = Report(TITLE)
    part.figures.append(FigureJob("diagnostics", functools.partial(plot_diagnostics, table, out)))
    part.add(Heading("Why runs fail"))
    part.add(*(Paragraph(line) for line in _diagnostics_prose(table, time_limit_s)))
    part.add(
        diagnostics_block(table,
              f"Unmapped: perceptions in units no exploration perception maps to. Links held: "
              f"executed actions after which the robot's unit was the one the plan's link led "
              f"to. Reversals: consecutive actions where the second undoes the first. "
              f"Aliased: complete runs ending more than {far_m:g} m from the goal. Budget: the "
              f"time limit in actions. n/a: nothing to count (or a store made before runs "
              f"recorded it)."),
        Image(rel(out),
              "The diagnostic shares per planner over all tasks; dashed: the reversals of a "
              "random walk over the four actions."),
    )
    return part
