"""The "Why runs fail" figure: the measured mechanisms per planner, over all tasks.

:func:`plot_diagnostics` draws, for every planner, the shares of :func:`subsymbolic.experiment.
diagnostics.diagnostics_table` (perceptions in unmapped units, links that held, guessed links that
held, immediate reversals, aliased complete runs) as grouped bars, with the share of a random
walk's reversals (a quarter) as a reference line over the reversals' group and "n/a" where a
share has nothing to measure (a planner that never guesses); it writes the numbers as a CSV
beside the PNG and PDF (as every figure of the report,
:func:`subsymbolic.report.figures.save_with_numbers`).
"""

from __future__ import annotations

import math
import os

import numpy as np
from matplotlib.figure import Figure

from subsymbolic.experiment.diagnostics import DiagnosticsTable
from subsymbolic.report.figures import FigureFiles, planner_colour, save_with_numbers

__all__ = ["DIAGNOSTIC_SHARES", "plot_diagnostics"]

#: The shares drawn, as ``(DiagnosticsRow attribute, label)``.
DIAGNOSTIC_SHARES: tuple[tuple[str, str], ...] = (
    ("unmapped_share", "perceptions in\nunmapped units"),
    ("link_reliability", "links that\nheld"),
    ("guess_reliability", "guessed links\nthat held"),
    ("reversal_rate", "immediate\nreversals"),
    ("aliasing_share", "complete runs\nfar from goal"),
)


def plot_diagnostics(table: DiagnosticsTable, out: str | os.PathLike[str]) -> FigureFiles:
    """Grouped bars of the diagnostic shares (%) per planner, all tasks together.

    Parameters
    ----------
    table
        From :func:`subsymbolic.experiment.diagnostics.diagnostics_table`.
    out
        The PNG path (a PDF and a CSV with the drawn numbers are written beside it).

    Returns
    -------
    FigureFiles

    Examples
    --------
    >>> # files = plot_diagnostics(diagnostics_table(...), "figures/diagnostics.png")
    """
    planners = table.planners
    fig = Figure(figsize=(8.0, 3.6), layout="constrained")
    ax = fig.add_subplot()
    x = np.arange(len(DIAGNOSTIC_SHARES), dtype=float)
    width = 0.8 / max(len(planners), 1)
    rows = []
    for i, p in enumerate(planners):
        row = table.overall(p)
        values = [100.0 * float(getattr(row, key)) for key, _ in DIAGNOSTIC_SHARES]
        heights = [0.0 if math.isnan(v) else v for v in values]
        where = x + (i - (len(planners) - 1) / 2) * width
        colour = planner_colour(p, planners)
        ax.bar(where, heights, width, color=colour, label=p)
        for spot, v in zip(where, values, strict=True):
            if math.isnan(v):  # nothing to measure (e.g. a planner that never guesses)
                ax.annotate("n/a", (float(spot), 0.0), xytext=(0, 3), textcoords="offset points",
                            ha="center", va="bottom", fontsize=7, color=colour,
                            fontweight="bold")
        rows += [[p, key, v] for (key, _), v in zip(DIAGNOSTIC_SHARES, values, strict=True)]
    # a random walk reverses a quarter of its actions: a reference for the reversals only
    ax.hlines(25.0, x[3] - 0.45, x[3] + 0.45, color="black", lw=1.0, ls="--", zorder=3)
    ax.annotate("random walk: 25 % reversals", (x[3], 25.0), xytext=(0, 3),
                textcoords="offset points", ha="center", va="bottom", fontsize=7,
                color="black", zorder=4,
                bbox={"boxstyle": "round,pad=0.15", "fc": "white", "ec": "none", "alpha": 0.85})
    ax.set_xticks(x, [label for _, label in DIAGNOSTIC_SHARES], fontsize=8)
    ax.set_ylabel("share (%)")
    ax.set_ylim(0, 100)
    ax.legend(fontsize=8, frameon=False, ncols=max(len(planners), 1), loc="upper right")
    ax.set_title("Why runs fail: measured mechanisms, all tasks", fontsize=10, y=1.0)
    return save_with_numbers(fig, out, ["planner", "share", "percent"], rows)
