"""Tables: the one place a table's cells are formatted and rendered as Markdown or HTML.

A :class:`Table` is a header, rows of text cells and an optional caption. The statistics of
:mod:`subsymbolic.experiment.stats` are plain data; the functions ``*_block`` below turn each of
them into a :class:`Table` (the experiment report, the study and hypothesis reports and the tests
all use these), and :func:`markdown_table` / :func:`html_table` render any table. The numbers in
the cells are spelled by :mod:`subsymbolic.fmt`.

Examples
--------
>>> print(markdown_table(Table(("a", "b|c"), (("1", "2"),), "note")))
| a | b\\|c |
|---|---|
| 1 | 2 |
<BLANKLINE>
*note*
<BLANKLINE>
"""

from __future__ import annotations

import html
import math
import re
from collections.abc import Callable, Mapping, Sequence
from dataclasses import dataclass
from typing import Generic, TypeVar

from subsymbolic.experiment import stats
from subsymbolic.experiment.claims import ClaimTable
from subsymbolic.experiment.diagnostics import DiagnosticsTable
from subsymbolic.fmt import num, p_value

__all__ = [
    "Pooled",
    "Table",
    "actions_block",
    "aliasing_block",
    "claims_block",
    "diagnostics_block",
    "failure_block",
    "fisher_block",
    "html_table",
    "markdown_table",
    "run_list",
    "welch_block",
    "yes_no",
]


@dataclass(frozen=True)
class Table:
    """A table of text cells, with an optional caption below it."""

    header: tuple[str, ...]
    rows: tuple[tuple[str, ...], ...]
    caption: str = ""


# -- cells ----------------------------------------------------------------------------------------


def yes_no(value: bool | None) -> str:
    """``yes`` / ``no``; ``n/a`` for None (a test that could not be made)."""
    return "n/a" if value is None else ("yes" if value else "no")


def run_list(keys: Sequence[str], limit: int = 6) -> str:
    """The first ``limit`` run keys, then how many more.

    Examples
    --------
    >>> run_list([]), run_list(["a", "b"], limit=1)
    ('–', 'a, … (+1 more)')
    """
    if not keys:
        return "–"
    shown = ", ".join(keys[:limit])
    return shown if len(keys) <= limit else f"{shown}, … (+{len(keys) - limit} more)"


# -- the statistics as tables ---------------------------------------------------------------------


def _interval(bounds: tuple[float, float] | None, digits: int = 1) -> str:
    if bounds is None or not all(map(math.isfinite, bounds)):
        return "n/a"
    return f"{num(bounds[0], digits)}–{num(bounds[1], digits)}"


_Stat = TypeVar("_Stat", stats.FailureTable, stats.ActionsTable)


@dataclass(frozen=True)
class Pooled(Generic[_Stat]):
    """A table over every exploration, with per cell its interval across the explorations.

    Attributes
    ----------
    table
        The same table as the root exploration's, over the runs of every exploration.
    across
        Per ``(task, planner)``, the 95 % interval of the mean of the explorations' values of
        the cell (rates in %, or mean actions).
    """

    table: _Stat
    across: Mapping[tuple[int, str], tuple[float, float]]

    def interval(self, task: int, planner: str) -> tuple[float, float]:
        """The cell's interval across explorations; NaNs for a cell :attr:`across` lacks."""
        return self.across.get((task, planner), (math.nan, math.nan))


def failure_block(
    table: stats.FailureTable,
    caption: str = "",
    pooled: Pooled[stats.FailureTable] | None = None,
) -> Table:
    """Table 1: per task, per planner our failure rate (failures/runs), its 95 % CI, the paper's.

    With ``pooled``, two columns per planner more: the pooled rate and its interval across
    explorations (in %, clipped to 0–100 %).
    """
    by_cell = {(r.task, r.planner): r for r in table}
    pooled_cell = {(r.task, r.planner): r for r in pooled.table} if pooled is not None else {}
    header = ["task"]
    for p in table.planners:
        header += [f"{p} (%)", "95 % CI (%)"]
        if pooled is not None:
            header += ["pooled (%)", "across explorations (95 %)"]
        header.append("paper (%)")
    rows = []
    for t in range(1, table.n_tasks + 1):
        line = [str(t)]
        for p in table.planners:
            r = by_cell[(t, p)]
            line += [
                f"{num(r.rate_pct)} ({r.failures}/{r.n})",
                f"{num(r.ci_low_pct)}–{num(r.ci_high_pct)}" if r.n else "n/a",
            ]
            if pooled is not None:
                q = pooled_cell[(t, p)]
                lo, hi = pooled.interval(t, p)
                line += [f"{num(q.rate_pct)} ({q.failures}/{q.n})",
                         _interval((max(0.0, lo), min(100.0, hi)))]
            line.append(num(r.paper_pct, 0))
        rows.append(tuple(line))
    return Table(tuple(header), tuple(rows), caption)


def actions_block(
    table: stats.ActionsTable,
    caption: str = "",
    pooled: Pooled[stats.ActionsTable] | None = None,
) -> Table:
    """Table 2: per task three lines (mean, SD, successful runs), ours beside the paper's.

    With ``pooled``, two columns per planner more: the pooled value and, on the mean's line,
    its interval across explorations.
    """
    by_cell = {(r.task, r.planner): r for r in table}
    pooled_cell = {(r.task, r.planner): r for r in pooled.table} if pooled is not None else {}
    header = ["task", "statistic"]
    for p in table.planners:
        header.append(p)
        if pooled is not None:
            header += ["pooled", "across explorations (95 %)"]
        header.append("paper")
    rows = []
    for t in range(1, table.n_tasks + 1):
        mean = [str(t), "mean"]
        sd = ["", "SD"]
        n = ["", "complete runs" if table.reading.config is None else "runs that arrived"]
        for p in table.planners:
            r = by_cell[(t, p)]
            mean.append(num(r.mean))
            sd.append(num(r.sd))
            n.append(str(r.n_complete))
            if pooled is not None:
                q = pooled_cell[(t, p)]
                lo, hi = pooled.interval(t, p)
                mean += [num(q.mean), _interval((max(0.0, lo), hi))]
                sd += [num(q.sd), ""]
                n += [str(q.n_complete), ""]
            mean.append(num(r.paper_mean))
            sd.append(num(r.paper_sd))
            n.append("")
        rows += [tuple(mean), tuple(sd), tuple(n)]
    return Table(tuple(header), tuple(rows), caption)


def welch_block(table: stats.WelchTable, alpha: float, caption: str = "") -> Table:
    """Welch t-tests on the actions of complete runs, one row per task and pair of planners."""
    rows = tuple(
        (str(r.task), r.planner_a, r.planner_b, str(r.n_a), str(r.n_b), num(r.mean_a),
         num(r.mean_b), num(r.statistic, 2), p_value(r.p_value), yes_no(r.significant))
        for r in table
    )  # fmt: skip
    header = ("task", "A", "B", "n A", "n B", "mean A", "mean B", "t", "p",
              f"significant at {alpha:g}")  # fmt: skip
    return Table(header, rows, caption)


def fisher_block(table: stats.FisherTable, alpha: float, caption: str = "") -> Table:
    """Fisher exact tests on the failure counts, one row per task and pair of planners."""
    rows = tuple(
        (str(r.task), r.planner_a, r.planner_b, f"{r.failures_a}/{r.n_a}",
         f"{r.failures_b}/{r.n_b}", num(r.odds_ratio, 2), p_value(r.p_value),
         yes_no(r.significant))
        for r in table
    )  # fmt: skip
    header = ("task", "A", "B", "failed A", "failed B", "odds ratio", "p",
              f"significant at {alpha:g}")  # fmt: skip
    return Table(header, rows, caption)


def aliasing_block(table: stats.AliasingTable, caption: str = "") -> Table:
    """Complete runs that ended far from the goal position, per task and planner."""
    rows = tuple(
        (str(r.task), r.planner, str(r.n_complete), str(r.n_far), num(100 * r.fraction),
         num(r.max_distance_m, 2), run_list(r.far_runs))
        for r in table
    )  # fmt: skip
    header = ("task", "planner", "complete", "far", "far (%)", "largest distance (m)",
              "far runs")  # fmt: skip
    return Table(header, rows, caption)


def claims_block(table: ClaimTable, caption: str = "") -> Table:
    """The paper's claims under one reading: ours beside the paper's numbers, the test, the
    verdict pooled over the explorations with its reason, and in how many explorations it holds
    alone. The caption is the engine's rule (:data:`~subsymbolic.experiment.judge.CLAIM_RULE`),
    after ``caption`` if one is given."""
    rows = tuple((f"{r.claim} ({r.source})", r.ours or "–", r.paper or "–", r.statistic,
                  r.verdict, r.why, f"{r.explorations_holding} of {r.explorations}"
                  if r.explorations else "–")
                 for r in table)  # fmt: skip
    header = ("claim (where the paper makes it)", "ours", "paper", "statistic", "verdict",
              "why (n)", "holds in (explorations)")
    return Table(header, rows, f"{caption} {table.rule}" if caption else table.rule)


def diagnostics_block(table: DiagnosticsTable, caption: str = "") -> Table:
    """The measured failure mechanisms per planner and task (task ``0`` is "all")."""
    rows = tuple(
        ("all" if r.task == 0 else str(r.task), r.planner, str(r.runs), str(r.goal),
         str(r.no_plan), str(r.timeout), f"{r.runs_missing_path} / {r.runs_guessing}",
         num(100 * r.unmapped_share), num(100 * r.link_reliability),
         num(100 * r.guess_reliability), num(100 * r.reversal_rate),
         num(100 * r.aliasing_share), num(r.seconds_per_action, 2),
         num(r.budget_actions, 0))
        for r in table
    )  # fmt: skip
    header = ("task", "planner", "runs", "goal", "no-plan", "timeout",
              "runs without a known path / that executed a guess", "unmapped (%)",
              "links held (%)", "guessed links held (%)", "reversals (%)", "aliased (%)",
              "s per action", "budget (actions)")  # fmt: skip
    return Table(header, rows, caption)


# -- rendering ------------------------------------------------------------------------------------


def _md_inline(text: str) -> str:
    return text.replace("|", "\\|")


def markdown_table(table: Table) -> str:
    """The table as Markdown (``|`` in cells escaped), its caption in italics below."""
    lines = ["| " + " | ".join(_md_inline(h) for h in table.header) + " |",
             "|" + "|".join("---" for _ in table.header) + "|"]  # fmt: skip
    lines += ["| " + " | ".join(_md_inline(c) for c in row) + " |" for row in table.rows]
    text = "\n".join(lines) + "\n"
    if table.caption:
        text += f"\n*{table.caption}*\n"
    return text


#: A word of three letters or more: a cell that has one is prose, not a figure (``n/a``, ``–``,
#: ``88.2 (97/110)``, ``61.5–92.7`` and ``p < 0.001`` are figures)
_WORD = re.compile(r"[^\W\d_]{3,}")


def prose_columns(table: Table) -> tuple[bool, ...]:
    """Per column: is it prose (most of its filled cells have a word), to be read left-aligned?
    Figures stay right-aligned, so that their digits line up.

    Examples
    --------
    >>> prose_columns(Table(("claim", "n", "why"), (("a claim", "12", "CMH p < 0.001"),
    ...                                            ("another", "n/a", "too few runs"))))
    (True, False, True)
    """
    flags = []
    for k in range(len(table.header)):
        cells = [row[k] for row in table.rows if k < len(row) and row[k].strip()]
        worded = sum(bool(_WORD.search(c)) for c in cells)
        flags.append(bool(cells) and 2 * worded > len(cells))
    return tuple(flags)


def html_table(table: Table, inline: Callable[[str], str] = html.escape) -> str:
    """The table as an HTML ``<table>``; ``inline`` renders each cell's text (escaping it).
    Prose columns (:func:`prose_columns`) have ``class="text"`` on their cells.

    Examples
    --------
    >>> html_table(Table(("planner", "failure %"), (("original", "88.2"),)))[:78]
    '<table><thead><tr><th class="text">planner</th><th>failure %</th></tr></thead>'
    """
    prose = prose_columns(table)

    def cell(tag: str, k: int, text: str) -> str:
        css = ' class="text"' if k < len(prose) and prose[k] else ""
        return f"<{tag}{css}>{inline(text)}</{tag}>"

    head = "".join(cell("th", k, h) for k, h in enumerate(table.header))
    rows = "".join(
        "<tr>" + "".join(cell("td", k, c) for k, c in enumerate(row)) + "</tr>"
        for row in table.rows
    )
    caption = f"<caption>{inline(table.caption)}</caption>" if table.caption else ""
    return f"<table>{caption}<thead><tr>{head}</tr></thead><tbody>{rows}</tbody></table>"
