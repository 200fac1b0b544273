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

from collections.abc import Mapping
from dataclasses import dataclass, field
from functools import cached_property
from pathlib import Path
from typing import TYPE_CHECKING, Any

from subsymbolic.experiment.claims import ClaimTable, claim_table
from subsymbolic.experiment.success import Reading, readings

if TYPE_CHECKING:
    from subsymbolic.config import Config
    from subsymbolic.experiment.tasks import Task

__all__ = ["ReportInputs", "rel"]


@dataclass(frozen=True)
class ReportInputs:
    """Everything a report is made of: a run directory's files, read.

    The claim tables (:attr:`claims`, one per reading of success) are computed once, when a
    section first asks for them.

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
    explorations
        The finished runs of the other explorations, by seed
        (:meth:`~subsymbolic.experiment.rundir.RunDirFiles.read_explorations`); empty for a
        single exploration.
    step_throughs
        Also write a step-through page of each example run (its frames cost seconds each).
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
    explorations: Mapping[int, list[dict[str, Any]]] = field(default_factory=dict)
    step_throughs: bool = False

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

    @property
    def seeds(self) -> tuple[int, ...]:
        """The explorations the verdicts pool: the root seed first, then the others'."""
        return (self.config.seed, *(s for s in self.explorations if s != self.config.seed))

    @property
    def readings(self) -> tuple[Reading, Reading]:
        """Both readings of success: the goal unit reached (the paper's), then arrived."""
        return readings(self.config.experiment)

    @cached_property
    def pooled(self) -> list[dict[str, Any]]:
        """Every run of every exploration, each tagged with its exploration's ``seed`` (the
        claim engine's strata are (seed, task))."""
        out = [{**r, "seed": self.config.seed} for r in self.results]
        for seed, runs in self.explorations.items():
            if seed != self.config.seed:
                out += [{**r, "seed": seed} for r in runs]
        return out

    @cached_property
    def claims(self) -> tuple[ClaimTable, ...]:
        """The paper's claims judged over :attr:`pooled`, one table per reading (in the order
        of :attr:`readings`); computed once."""
        return tuple(claim_table(self.pooled, self.planners, self.n_tasks, reading,
                                 sweep=self.sweep) for reading in self.readings)


def rel(path: Path) -> str:
    """Path of a figure relative to the run directory (the figures directory's parent).

    Examples
    --------
    >>> rel(Path("runs/paper/figures/map.png"))
    'figures/map.png'
    """
    return f"{path.parent.name}/{path.name}"
