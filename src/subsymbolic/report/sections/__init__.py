"""The sections of the experiment report, each built from the run directory's data alone.

Every section is a function ``section(inputs) -> Report`` of a :class:`ReportInputs`: it returns
its blocks and the :class:`~subsymbolic.report.blocks.FigureJob` objects that draw its figures,
and writes nothing (:func:`subsymbolic.report.report.build_report` puts them together,
:func:`~subsymbolic.report.report.write_report` draws and writes). By topic:

* :mod:`~.front` -- the title, the scale banner, "What was run", "How to read this";
* :mod:`~.claims` -- "Did it reproduce?", the paper's claims judged;
* :mod:`~.tables` -- the summary, Tables 1 and 2 with Figures 8 and 9, the tests, aliasing and
  why runs ended;
* :mod:`~.model` -- the tasks and the map, with their figures;
* :mod:`~.rbf` -- the RBF predictors with Figures 6 and 7;
* :mod:`~.diagnostics` -- "Why runs fail";
* :mod:`~.runs` -- the example trajectories;
* :mod:`~.timings` -- the phases' times;
* :mod:`~.studies` -- the sensitivity studies found beside the run directory.
"""

from __future__ import annotations

from dataclasses import dataclass
from pathlib import Path
from typing import TYPE_CHECKING, Any

if TYPE_CHECKING:
    from subsymbolic.config import Config
    from subsymbolic.experiment.tasks import Task

__all__ = ["ReportInputs", "rel"]


@dataclass(frozen=True)
class ReportInputs:
    """Everything a report is made of: a run directory's files, read.

    Attributes
    ----------
    root
        The run directory.
    figures_dir
        Where the figures are drawn (``root/figures``).
    config, tasks, results, arena, model
        The configuration, the tasks, the stored runs, the arena and the trained model.
    timings, sweep
        ``timings.json`` and ``rbf_sweep.csv``, None where missing.
    """

    root: Path
    figures_dir: Path
    config: Config
    tasks: list[Task]
    results: list[dict[str, Any]]
    arena: Any
    model: Any
    timings: dict[str, Any] | None
    sweep: dict[str, Any] | None

    @property
    def planners(self) -> tuple[str, ...]:
        """The planners of the experiment, in the configured order."""
        return tuple(self.config.experiment.planners)

    @property
    def n_tasks(self) -> int:
        """How many tasks the experiment has."""
        return len(self.tasks)

    @property
    def far_m(self) -> float:
        """The aliasing threshold: how far from the goal a complete run may end (m)."""
        return self.config.experiment.far_from_goal_m


def rel(path: Path) -> str:
    """Path of a figure relative to the run directory (the figures directory's parent).

    Examples
    --------
    >>> rel(Path("runs/paper/figures/map.png"))
    'figures/map.png'
    """
    return f"{path.parent.name}/{path.name}"
