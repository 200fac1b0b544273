"""The paper's closing hypothesis, tested as a 2 x 2 study (``subsymbolic hypothesis``).

Pisokas & Nehmzow end (section 5) with the hypothesis that "the RBF-planner will result in less
failures and much shorter paths compared to the neighbourhood-planner when operating in
environments where small changes in the robot's physical location often cause large changes on
its sensory perception and vice versa", to be tested in "an environment richer in perceptual
clues" with a robot that also has "infrared range detectors and a colour camera". Those are two
causes at once; this design separates them:

=============  ==========================  ==========================
arena          perception ``sonar``        ``sonar+ir+camera``
=============  ==========================  ==========================
``lab``        the paper's own experiment  wider perception only
``rich``       richer arena only           the paper's proposed setup
=============  ==========================  ==========================

Each condition is a whole pipeline with the paper's protocol (explore, train, 5 tasks x 22 runs x
3 planners), run by the study engine (:mod:`subsymbolic.studies.study`): one cell per condition
and seed, resumable, on every executor. With the same seed every condition gets the same root
seed, so the ``lab``/``sonar`` cell of seed 20031 *is* ``subsymbolic reproduce``.

:func:`analyse` reads the cells back and compares RBF with neighbourhood in every condition, pooled
over the tasks (and seeds): failures with a two-sided Fisher exact test, actions of complete runs
with a Welch t-test; it also gives the perceptual-aliasing share of complete runs and how much
the perception changes per action. :func:`verdicts` judges each half of the hypothesis in the
proposed setup (``rich``, ``sonar+ir+camera``) by a rule stated in the report.
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from pathlib import Path
from typing import Any

import numpy as np

from subsymbolic.config import Config
from subsymbolic.experiment.hypothesis_stats import Comparison, compare, verdicts
from subsymbolic.experiment.store import ResultsStore
from subsymbolic.exploration import Experience
from subsymbolic.report.hypothesis_report import (
    CellRuns,
    HypothesisFiles,
    HypothesisPage,
    write_hypothesis_page,
)
from subsymbolic.studies.design import Condition
from subsymbolic.studies.study import Cell, Study
from subsymbolic.world.sensors import SensorSuite

__all__ = [
    "ARENAS",
    "PERCEPTIONS",
    "analyse",
    "hypothesis_conditions",
    "hypothesis_page",
    "hypothesis_study",
    "write_hypothesis_report",
]

#: The arena factor's levels: the paper's plain lab and the perceptually rich arena.
ARENAS: tuple[str, ...] = ("lab", "rich")
#: The perception factor's levels: name -> ``robot.sensors.modalities``.
PERCEPTIONS: dict[str, tuple[str, ...]] = {
    "sonar": ("sonar",),
    "sonar+ir+camera": ("sonar", "ir", "camera"),
}


def hypothesis_conditions() -> list[Condition]:
    """The four conditions, arena-major: lab/sonar, lab/wide, rich/sonar, rich/wide.

    Examples
    --------
    >>> [c.name for c in hypothesis_conditions()]  # doctest: +NORMALIZE_WHITESPACE
    ['lab, sonar', 'lab, sonar+ir+camera', 'rich, sonar', 'rich, sonar+ir+camera']
    """
    out = []
    for arena in ARENAS:
        for name, modalities in PERCEPTIONS.items():
            out.append(
                Condition(
                    f"{arena}, {name}",
                    (("arena", arena), ("robot.sensors.modalities", list(modalities))),
                    (("arena", arena), ("perception", name)),
                )
            )
    return out


def hypothesis_study(path: str | Path, base: Config, seeds: Sequence[int]) -> Study:
    """The 2 x 2 study in ``path`` on top of ``base`` (its arena and sensors are overridden).

    Examples
    --------
    >>> import tempfile
    >>> s = hypothesis_study(tempfile.mkdtemp(), Config(), [20031])
    >>> len(s.cells), s.cells[3].config.arena, s.cells[3].config.robot.sensors.modalities
    (4, 'rich', ('sonar', 'ir', 'camera'))
    """
    return Study(path, base, hypothesis_conditions(), list(seeds))


# -- analysis -------------------------------------------------------------------------------------


def _levels(cell: Cell) -> tuple[str, str]:
    levels = dict(cell.condition.levels)
    return levels.get("arena", cell.config.arena), levels.get("perception", "?")


def cell_results(cell: Cell) -> list[dict[str, Any]]:
    """The run results of one cell (empty when it has none yet)."""
    store = cell.files.store_path
    if not store.exists():
        return []
    with ResultsStore.open_readonly(store) as s:
        return list(s.results())


def perception_change(cell: Cell) -> float:
    """Mean over the exploration's triples of the RMS change of one reading per action, in map
    units (NaN without a dataset): how much one action changes what the robot perceives."""
    path = cell.files.dataset_path
    if not path.exists():
        return math.nan
    exp = Experience.load(path)
    diff = exp.after - exp.before
    return float(np.sqrt((diff**2).mean(axis=1)).mean())


def analyse(study: Study) -> tuple[list[Comparison], dict[str, list[dict[str, Any]]]]:
    """One :class:`~subsymbolic.experiment.hypothesis_stats.Comparison` per condition (in the
    study's order) and every cell's results by cell key."""
    results = {c.key: cell_results(c) for c in study.cells}
    comparisons = []
    for ci, cond in enumerate(study.conditions):
        cells = [c for c in study.cells if c.condition_index == ci]
        changes = [v for v in (perception_change(c) for c in cells) if math.isfinite(v)]
        arena, perception = _levels(cells[0])
        comparisons.append(
            compare(
                cond.name,
                arena,
                perception,
                [r for c in cells for r in results[c.key]],
                seeds=sum(1 for c in cells if results[c.key]),
                readings=SensorSuite(cells[0].config.robot).size,
                far_from_goal_m=cells[0].config.experiment.far_from_goal_m,
                perception_change=float(np.mean(changes)) if changes else math.nan,
            )
        )
    return comparisons, results


def hypothesis_page(study: Study) -> HypothesisPage:
    """Everything the hypothesis page shows, read from the study's cells."""
    comparisons, results = analyse(study)
    done = study.done()
    return HypothesisPage(
        root=study.path,
        base=study.base_config,
        seeds=tuple(study.seeds),
        cells_total=len(study.cells),
        cells_done=len(done & {c.key for c in study.cells}),
        comparisons=tuple(comparisons),
        verdicts=tuple(verdicts(comparisons)),
        cells=tuple(
            CellRuns(
                condition=cell.condition.name,
                condition_index=cell.condition_index,
                seed=cell.seed,
                run_dir=cell.path.relative_to(study.path),
                n_tasks=cell.config.experiment.tasks,
                runs=tuple(results[cell.key]),
            )
            for cell in study.cells
        ),
    )


def write_hypothesis_report(study: Study) -> HypothesisFiles:
    """Write the hypothesis page of ``study`` (:func:`subsymbolic.report.hypothesis_report.
    write_hypothesis_page`)."""
    return write_hypothesis_page(hypothesis_page(study))


