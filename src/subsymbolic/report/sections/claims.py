""""Did it reproduce?": one row per claim of the paper, with the verdict the numbers give."""

from __future__ import annotations

from subsymbolic.experiment.claims import claim_table
from subsymbolic.experiment.judge import DOES_NOT_HOLD, HOLDS, NOT_SHOWN
from subsymbolic.report.blocks import Heading, Paragraph, Report
from subsymbolic.report.sections import ReportInputs
from subsymbolic.report.sections.front import TITLE
from subsymbolic.report.tables import claims_block

__all__ = ["verdict"]


def verdict(inputs: ReportInputs) -> Report:
    """The paper's claims tested on this run (:func:`subsymbolic.experiment.claims.claim_table`),
    and how many hold."""
    claims = claim_table(inputs.results, inputs.planners, inputs.n_tasks)
    testable = [r for r in claims if r.verdict != NOT_SHOWN]
    holds = [r for r in testable if r.verdict == HOLDS]
    fails = [r for r in testable if r.verdict == DOES_NOT_HOLD]
    partly = len(testable) - len(holds) - len(fails)
    text = (
        f"Of the paper's {len(claims)} claims tested here, **{len(holds)} hold**, "
        f"{partly} hold in only some tasks (or values) and {len(fails)} do not hold"
    )
    untested = len(claims) - len(testable)
    text += f"; {untested} cannot be tested with the planners run." if untested else "."
    part = Report(TITLE)
    part.add(
        Heading("Did it reproduce?"),
        Paragraph(text),
        claims_block(claims,
              "Each claim is tested task by task on our runs and, with the same test, on the "
              "paper's Tables 1 and 2 (failure rates in %, mean actions of complete runs; a "
              "dash: a task without complete runs). A claim the paper makes of every task "
              "holds only if it holds in every task; one it makes of most tasks, in more than "
              "half. 'holds in k of n' gives the tasks (or values) where it does. The verdict "
              "is whatever the numbers say; no default was tuned to the paper."),
    )
    return part
