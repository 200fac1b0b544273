"""The report layer: figures and the experiment report of a run directory.

* :mod:`~subsymbolic.report.saver` -- ``save_figure`` (PNG + PDF, atomic), never drawn twice.
* :mod:`~subsymbolic.report.render_pool` -- the figures rendered in forked processes inside
  ``background_rendering`` (the processes are :mod:`subsymbolic.processes`').
* :mod:`~subsymbolic.report.png` -- the fast PNG encoder of rendered figures.
* :mod:`~subsymbolic.report.figures` -- what the figures share: colours, their files, their CSV.
* :mod:`~subsymbolic.report.map_figure` -- the map with its action-links.
* :mod:`~subsymbolic.report.arena_figures` -- single runs (``plot_run``, several at once
  ``plot_runs``) and the tasks, in the arena.
* :mod:`~subsymbolic.report.bar_figures` -- the paper's Figures 8 and 9.
* :mod:`~subsymbolic.report.rbf_figures` -- the paper's Figures 6 and 7 (RBF networks).
* :mod:`~subsymbolic.report.diagnostics` -- the "Why runs fail" figure.
* :mod:`~subsymbolic.report.tables`, :mod:`~subsymbolic.report.blocks`,
  :mod:`~subsymbolic.report.render` -- a report's content and its Markdown and HTML.
* :mod:`~subsymbolic.report.sections` -- the experiment report's sections;
  :mod:`~subsymbolic.report.report` -- :func:`build_report` (the content, pure) and
  :func:`write_report`: ``report.md`` and a self-contained ``report.html`` from a run
  directory's files.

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
    "plot_map": "subsymbolic.report.map_figure",
    "plot_run": "subsymbolic.report.arena_figures",
    "plot_runs": "subsymbolic.report.arena_figures",
    "plot_tasks": "subsymbolic.report.arena_figures",
    "plot_failure_rates": "subsymbolic.report.bar_figures",
    "plot_mean_actions": "subsymbolic.report.bar_figures",
    "save_figure": "subsymbolic.report.saver",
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
