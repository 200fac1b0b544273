"""Why runs fail: end reasons and the measured mechanisms, per task and planner.

:func:`diagnostics_table` counts, per task and planner (and over all tasks), how the runs ended
and what the planners' links and guesses did: perceptions in units no exploration perception
maps to, links that held, guessed links that held, runs that went on past a missing path,
action reversals, aliasing and the time budget in actions. :func:`reversal_counts` counts the
consecutive action pairs where the second undoes the first. The rows are plain data;
:mod:`subsymbolic.report.tables` and :mod:`subsymbolic.report.diagnostics` draw them.
"""

from __future__ import annotations

import math
from collections.abc import Iterable, Sequence
from dataclasses import dataclass

import numpy as np

from subsymbolic.experiment.stats import Result, RowTable, check_grid, group_cells

__all__ = ["DiagnosticsRow", "DiagnosticsTable", "diagnostics_table", "reversal_counts"]


def reversal_counts(actions: Sequence[int]) -> tuple[int, int]:
    """``(reversals, pairs)``: consecutive action pairs where the second undoes the first.

    Examples
    --------
    >>> reversal_counts([0, 1, 0, 2, 3, 3])  # fwd-back, back-fwd, left-right
    (3, 5)
    """
    a = np.asarray(actions, dtype=np.int64).reshape(-1)
    if a.size < 2:
        return 0, 0
    return int(np.count_nonzero(a[1:] == (a[:-1] ^ 1))), int(a.size - 1)


@dataclass(frozen=True)
class DiagnosticsRow:
    """Why the runs of one task (``task == 0``: all tasks) and planner went as they did.

    Shares are fractions (NaN where nothing was counted). ``unmapped_share``: of the
    perceptions of the runs, those whose unit no exploration perception maps to (NaN for runs
    stored without their units). ``link_reliability``: executed actions after which the robot's
    unit was the one the plan's link led to; ``guess_reliability`` the same for guessed links.
    ``no_plan_unmapped``: no-plan stops whose last unit no exploration perception maps to.
    ``runs_past_gap``: runs that went on after a replan without a known path (they timed out,
    or reached the goal after such a replan); ``runs_past_gap_guessing``: those of them that
    executed a guessed link.
    ``reversal_rate``: consecutive action pairs where the second undoes the first (a random walk
    over the four actions reverses a quarter of the time). ``aliasing_share``: complete runs
    that ended farther than the threshold from the goal pose. ``seconds_per_action``: simulated
    robot-seconds per executed action; ``budget_actions`` the time limit in such actions.
    """

    task: int
    planner: str
    runs: int
    goal: int
    no_plan: int
    timeout: int
    other_end: int
    no_plan_unmapped: int
    runs_missing_path: int
    runs_guessing: int
    runs_past_gap: int
    runs_past_gap_guessing: int
    guessed_actions: int
    actions: int
    unmapped_share: float
    link_reliability: float
    guess_reliability: float
    reversal_rate: float
    aliasing_share: float
    seconds_per_action: float
    budget_actions: float


class DiagnosticsTable(RowTable[DiagnosticsRow]):
    """Per task and planner (and over all tasks, ``task == 0``) the diagnostics of the runs."""

    def overall(self, planner: str) -> DiagnosticsRow:
        """The all-tasks row of ``planner``."""
        for r in self.rows:
            if r.task == 0 and r.planner == planner:
                return r
        raise KeyError(planner)


def _ratio(a: float, b: float) -> float:
    return a / b if b else math.nan


def _diagnose(
    task: int,
    planner: str,
    cell: Sequence[Result],
    mapped: np.ndarray,
    far_from_goal_m: float,
    time_limit_s: float,
) -> DiagnosticsRow:
    reasons = [str(r["reason"]) for r in cell]
    n_units = n_unmapped = 0
    with_units = False
    predictions = matches = guessed = guess_matches = no_plan_unmapped = 0
    reversals = pairs = 0
    for r in cell:
        units = r.get("units")
        if units is not None:
            with_units = True
            u = np.asarray(units, dtype=np.int64).reshape(-1)
            n_units += u.size
            n_unmapped += int(np.count_nonzero(~np.isin(u, mapped)))
            if r["reason"] == "no-plan" and u.size and not np.isin(u[-1], mapped):
                no_plan_unmapped += 1
        predictions += int(r.get("link_predictions", 0))
        matches += int(r.get("link_matches", 0))
        guessed += int(r.get("guesses", 0))
        guess_matches += int(r.get("guess_link_matches", 0))
        k, n = reversal_counts(r.get("actions_taken", []))
        reversals += k
        pairs += n
    past_gap = [
        r for r in cell
        if r["reason"] == "timeout" or (r["complete"] and int(r.get("missing_paths", 0)) > 0)
    ]
    complete = [r for r in cell if r["complete"]]
    far = sum(1 for r in complete if float(r["final_distance_m"]) > far_from_goal_m)
    sim = sum(float(r["sim_time_s"]) for r in cell if math.isfinite(float(r["sim_time_s"])))
    actions = sum(int(r["actions"]) for r in cell)
    per_action = _ratio(sim, actions)
    has_links = any("link_predictions" in r for r in cell)
    return DiagnosticsRow(
        task=task,
        planner=planner,
        runs=len(cell),
        goal=reasons.count("goal"),
        no_plan=reasons.count("no-plan"),
        timeout=reasons.count("timeout"),
        other_end=len(cell) - sum(reasons.count(x) for x in ("goal", "no-plan", "timeout")),
        no_plan_unmapped=no_plan_unmapped,
        runs_missing_path=sum(1 for r in cell if int(r.get("missing_paths", 0)) > 0),
        runs_guessing=sum(1 for r in cell if int(r.get("guesses", 0)) > 0),
        runs_past_gap=len(past_gap),
        runs_past_gap_guessing=sum(1 for r in past_gap if int(r.get("guesses", 0)) > 0),
        guessed_actions=guessed,
        actions=actions,
        unmapped_share=_ratio(n_unmapped, n_units) if with_units else math.nan,
        link_reliability=_ratio(matches, predictions) if has_links else math.nan,
        guess_reliability=_ratio(guess_matches, guessed) if has_links else math.nan,
        reversal_rate=_ratio(reversals, pairs),
        aliasing_share=_ratio(far, len(complete)),
        seconds_per_action=per_action,
        budget_actions=_ratio(time_limit_s, per_action) if math.isfinite(per_action) else math.nan,
    )


def diagnostics_table(
    results: Iterable[Result],
    planners: Sequence[str],
    n_tasks: int,
    mapped_units: Iterable[int],
    far_from_goal_m: float,
    time_limit_s: float,
) -> DiagnosticsTable:
    """"Why runs fail": end reasons and the measured mechanisms, per task and planner.

    Parameters
    ----------
    results
        Run results (``units``, ``link_predictions``, ``link_matches``, ``guesses``,
        ``guess_link_matches`` and ``missing_paths`` are optional: stores made before runs
        recorded them give NaN shares).
    planners, n_tasks
        The grid.
    mapped_units
        The units some exploration perception maps to (every source, target and self-link
        unit of the action-links).
    far_from_goal_m
        The aliasing threshold (metres).
    time_limit_s
        The run's time limit (simulated seconds).

    Returns
    -------
    DiagnosticsTable
        Rows per task and planner, then one row per planner over all tasks (``task == 0``).

    Examples
    --------
    >>> rs = [{"task": 1, "planner": "rbf", "complete": True, "reason": "goal", "actions": 3,
    ...        "sim_time_s": 6.0, "final_distance_m": 0.8, "actions_taken": [0, 1, 0],
    ...        "units": [5, 7, 5, 9], "link_predictions": 3, "link_matches": 1, "guesses": 1,
    ...        "guess_link_matches": 1, "missing_paths": 1}]
    >>> row = diagnostics_table(rs, ("rbf",), 1, [5, 9], 0.5, 300.0).overall("rbf")
    >>> row.unmapped_share, round(row.link_reliability, 3), row.reversal_rate, row.budget_actions
    (0.25, 0.333, 1.0, 150.0)
    """
    names = check_grid(planners, n_tasks)
    mapped = np.unique(np.asarray(list(mapped_units), dtype=np.int64))
    cells = group_cells(results, names, n_tasks)
    rows = [
        _diagnose(t, p, cells[(t, p)], mapped, far_from_goal_m, time_limit_s)
        for t in range(1, n_tasks + 1)
        for p in names
    ]
    for p in names:
        everything = [r for t in range(1, n_tasks + 1) for r in cells[(t, p)]]
        rows.append(_diagnose(0, p, everything, mapped, far_from_goal_m, time_limit_s))
    return DiagnosticsTable(rows, names, n_tasks)
