""""Did it reproduce?": the first screen's one line, and every claim of the paper judged by the
claim engine (:mod:`subsymbolic.experiment.claims`) under both readings of success, pooled over
the explorations."""

from __future__ import annotations

from collections.abc import Sequence
from typing import Any

from subsymbolic.experiment.claims import ClaimTable
from subsymbolic.experiment.judge import DOES_NOT_HOLD, HOLDS, NOT_SHOWN
from subsymbolic.experiment.stats import PAPER_FAILURE_RATE
from subsymbolic.experiment.success import GOAL_UNIT, Reading
from subsymbolic.report.blocks import Heading, Paragraph, Report
from subsymbolic.report.sections import ReportInputs
from subsymbolic.report.sections.front import TITLE, how_to_read
from subsymbolic.report.tables import claims_block

__all__ = ["ORDERING_QUANTIFIERS", "first_screen", "verdict", "verdict_counts"]

#: The quantifiers of the claims that order two planners (failures, actions, spreads).
ORDERING_QUANTIFIERS = ("every", "most", "overall")


def _explorations_text(n: int) -> str:
    return "one exploration only" if n == 1 else f"{n} explorations"


def _short(claim: str) -> str:
    """A claim as a clause: ``The RBF planner ...`` -> ``the RBF planner ...``."""
    return claim[:1].lower() + claim[1:] if claim.startswith("The ") else claim


def _holding(table: ClaimTable) -> list[str]:
    return [_short(r.claim) for r in table
            if r.quantifier in ORDERING_QUANTIFIERS and r.verdict == HOLDS]


def _fmt_pct(k: int, n: int) -> str:
    return f"{100.0 * k / n:.0f} %" if n else "n/a"


def first_screen(
    tables: Sequence[ClaimTable],
    results: Sequence[dict[str, Any]],
    planners: Sequence[str],
    n_tasks: int,
    arrival: Reading,
) -> str:
    """The report's first line, in plain text: which of the paper's orderings hold (under each
    reading), our pooled failure rate against the paper's, the share of complete runs that did
    not arrive, and how many explorations the verdict rests on.

    Parameters
    ----------
    tables
        The claim tables, the goal-unit reading's first (:attr:`ReportInputs.claims`).
    results
        Every run of every exploration (:attr:`ReportInputs.pooled`).
    planners, n_tasks
        The experiment's grid.
    arrival
        The arrival reading (its label names the tolerances).

    Examples
    --------
    >>> from subsymbolic.config import ExperimentConfig
    >>> from subsymbolic.experiment.claims import claim_table
    >>> from subsymbolic.experiment.success import arrival_reading
    >>> rs = [{"task": 1, "planner": p, "complete": i >= k, "reason": "no-plan", "actions": 5,
    ...        "final_distance_m": 0.1, "final_heading_error_deg": 5.0}
    ...       for p, k in (("original", 9), ("neighbourhood", 1)) for i in range(12)]
    >>> arrive = arrival_reading(ExperimentConfig())
    >>> tables = [claim_table(rs, ("original", "neighbourhood"), 1, r) for r in (GOAL_UNIT, arrive)]
    >>> print(first_screen(tables, rs, ("original", "neighbourhood"), 1, arrive))
    ... # doctest: +NORMALIZE_WHITESPACE
    Holds under both readings: the original planner fails most, in all cases; the neighbourhood
    planner fails far less than the original. Failures 42 % of 24 runs (goal
    unit reached; arrived: 42 %) against the paper's 22 % (Table 1, same tasks and planners). 0
    of 14 complete runs (0 %) did not arrive. The verdict rests on one exploration only.
    """
    goal, arrived = tables[0], tables[1]
    paper_names = [p for p in planners if p in PAPER_FAILURE_RATE[1]]
    held_goal, held_arrived = _holding(goal), _holding(arrived)
    both = [c for c in held_goal if c in held_arrived]
    parts = [f"Holds {label}: {'; '.join(claims)}" for label, claims in (
        ("under both readings", both),
        ("only with the goal unit reached", [c for c in held_goal if c not in both]),
        ("only for the runs that arrived", [c for c in held_arrived if c not in both]))
        if claims]
    holds = ". ".join(parts) if parts else "None of the paper's orderings holds"
    # the failure level and the share that did not arrive over the same runs: those of the
    # paper's planners (where the experiment has any; a control or a plug-in beside them has its
    # own rows in the tables)
    shown = paper_names or list(planners)
    whose = " of the paper's planners" if paper_names and len(paper_names) < len(planners) else ""
    runs = [r for r in results if str(r["planner"]) in shown
            and 1 <= int(r["task"]) <= n_tasks]
    failed_goal = sum(1 for r in runs if not GOAL_UNIT.success(r))
    failed_arrived = sum(1 for r in runs if not arrival.success(r))
    paper = [PAPER_FAILURE_RATE[t][p] for t in range(1, n_tasks + 1) if t in PAPER_FAILURE_RATE
             for p in paper_names]
    paper_text = (f" against the paper's {sum(paper) / len(paper):.0f} % (Table 1, same tasks "
                  "and planners)" if paper else "")
    complete = [r for r in runs if GOAL_UNIT.success(r)]
    not_arrived = sum(1 for r in complete if not arrival.success(r))
    seeds = len(goal.seeds)
    return (
        f"{holds}. "
        f"Failures {_fmt_pct(failed_goal, len(runs))} of {len(runs)} runs{whose} (goal unit "
        "reached; "
        f"arrived: {_fmt_pct(failed_arrived, len(runs))}){paper_text}. "
        f"{not_arrived} of {len(complete)} complete runs ({_fmt_pct(not_arrived, len(complete))})"
        f" did not arrive. The verdict rests on {_explorations_text(seeds)}."
    )


def verdict_counts(table: ClaimTable) -> str:
    """How many claims hold, do not hold and are not shown under the engine's rule.

    Examples
    --------
    >>> from subsymbolic.experiment.claims import claim_table
    >>> rs = [{"task": 1, "planner": p, "complete": i >= k, "reason": "timeout", "actions": 5}
    ...       for p, k in (("original", 9), ("neighbourhood", 1)) for i in range(12)]
    >>> verdict_counts(claim_table(rs, ("original", "neighbourhood"), 1))
    '3 hold, 3 do not hold, 12 not shown'
    """
    counts = {v: sum(1 for r in table if r.verdict == v) for v in (HOLDS, DOES_NOT_HOLD,
                                                                    NOT_SHOWN)}
    return (f"{counts[HOLDS]} hold, {counts[DOES_NOT_HOLD]} do not hold, "
            f"{counts[NOT_SHOWN]} not shown")


def verdict(inputs: ReportInputs) -> Report:
    """The first screen: the one line (:func:`first_screen`), the verdicts counted and "How to
    read this" (:func:`~subsymbolic.report.sections.front.how_to_read`), then the claim table
    under each reading with the engine's rule under it."""
    tables = inputs.claims
    goal, arrived = tables[0], tables[1]
    seeds = inputs.seeds
    line = first_screen(tables, inputs.pooled, inputs.planners, inputs.n_tasks,
                        inputs.readings[1])
    if len(seeds) == 1:
        rests = ("**The verdict rests on one exploration** (seed "
                 f"{seeds[0]}): another exploration of the same arena can change which "
                 "orderings hold; 'subsymbolic reproduce' with its default --seeds 5 pools five.")
    else:
        rests = (f"Every claim is judged pooled over **{len(seeds)} explorations** (seeds "
                 f"{', '.join(map(str, seeds))}; strata: exploration and task), and in each "
                 f"exploration alone: 'holds in' counts the explorations where it holds on its "
                 "own.")
    counts = (f"Of the paper's {len(goal)} claims, goal unit reached: {verdict_counts(goal)}; "
              f"arrived: {verdict_counts(arrived)}. {rests}")
    part = Report(TITLE)
    part.add(Heading("Did it reproduce?"), Paragraph(f"**{line}**"), Paragraph(counts))
    part.extend(how_to_read(inputs))
    part.add(Heading("The paper's claims, judged"))
    for table in tables:
        part.add(Heading(f"{table.reading.label[:1].upper()}{table.reading.label[1:]}", 3),
                 claims_block(table))
    return part
