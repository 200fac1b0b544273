"""The report layer: figures and the experiment report of a run directory.

* :mod:`~subsymbolic.report.arena_plot` -- drawing arenas; ``save_figure`` (PNG + PDF, atomic),
  rendered in forked processes inside ``background_rendering``, never drawn twice.
* :mod:`~subsymbolic.report.png` -- the fast PNG encoder of rendered figures.
* :mod:`~subsymbolic.report.rbf_figures` -- the paper's Figures 6 and 7 (RBF networks).
* :mod:`~subsymbolic.report.figures` -- the map, single runs (``plot_run``, several at once
  ``plot_runs``), the tasks, Figures 8 and 9.
* :mod:`~subsymbolic.report.report` -- :func:`write_report`: ``report.md`` and a
  self-contained ``report.html`` from a run directory's files.

The names below are imported lazily, so ``import subsymbolic.report`` does not load matplotlib.

Examples
--------
>>> from subsymbolic.report import write_report
>>> # md, html = write_report("runs/paper")
"""

from __future__ import annotations

import importlib
from typing import Any

_LAZY = {
    "write_report": "subsymbolic.report.report",
    "plot_map": "subsymbolic.report.figures",
    "plot_run": "subsymbolic.report.figures",
    "plot_runs": "subsymbolic.report.figures",
    "plot_tasks": "subsymbolic.report.figures",
    "plot_failure_rates": "subsymbolic.report.figures",
    "plot_mean_actions": "subsymbolic.report.figures",
    "plot_arena": "subsymbolic.report.arena_plot",
    "save_figure": "subsymbolic.report.arena_plot",
    "plot_sweep": "subsymbolic.report.rbf_figures",
    "plot_curves": "subsymbolic.report.rbf_figures",
}

__all__ = sorted(_LAZY)


def __getattr__(name: str) -> Any:
    if name in _LAZY:
        return getattr(importlib.import_module(_LAZY[name]), name)
    raise AttributeError(f"module {__name__!r} has no attribute {name!r}")


def __dir__() -> list[str]:
    return sorted([*globals(), *_LAZY])
