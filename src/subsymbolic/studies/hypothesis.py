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

import json
import math
from collections.abc import Mapping, Sequence
from pathlib import Path
from typing import Any

import numpy as np

from subsymbolic.actions import ACTION_NAMES
from subsymbolic.config import Config, config_from_dict
from subsymbolic.errors import InputError
from subsymbolic.experiment.hypothesis_stats import (
    CONTROL,
    Comparison,
    arrivals_within,
    compare,
    guess_verdicts,
    seeded_runs,
    verdicts,
)
from subsymbolic.experiment.store import ResultsStore
from subsymbolic.experiment.study_files import StudyFiles
from subsymbolic.model_files import ModelFiles
from subsymbolic.pipeline import RunDirectory
from subsymbolic.prediction.size_selection import SIZE_TOLERANCE, select_hidden_units
from subsymbolic.presets import HYPOTHESIS_SEEDS, QUICK_SWEEP_SIZES, SWEEP_SIZES
from subsymbolic.report.hypothesis_report import (
    CellModel,
    CellRuns,
    HypothesisFiles,
    HypothesisPage,
    write_hypothesis_page,
)
from subsymbolic.studies.design import Condition, apply_condition, slug, study_seeds
from subsymbolic.studies.study import Cell, Study
from subsymbolic.world.sensors import SensorSuite

__all__ = [
    "ARENAS",
    "PERCEPTIONS",
    "analyse",
    "hypothesis_conditions",
    "hypothesis_page",
    "hypothesis_study",
    "open_or_prepare",
    "select_sizes",
    "write_hypothesis_report",
]

#: The arena factor's levels: the paper's plain lab and the perceptually rich arena.
ARENAS: tuple[str, ...] = ("lab", "rich")
#: The perception factor's levels: name -> ``robot.sensors.modalities``.
PERCEPTIONS: dict[str, tuple[str, ...]] = {
    "sonar": ("sonar",),
    "sonar+ir+camera": ("sonar", "ir", "camera"),
}


def hypothesis_conditions(
    sizes: Mapping[tuple[str, str], Mapping[int, int]] | None = None,
) -> list[Condition]:
    """The four conditions, arena-major: lab/sonar, lab/wide, rich/sonar, rich/wide.

    ``sizes`` gives each condition's hidden units per action (``{(arena, perception): {action:
    units}}``, see :func:`select_sizes`); without it the configuration's sizes stay.

    Examples
    --------
    >>> [c.name for c in hypothesis_conditions()]  # doctest: +NORMALIZE_WHITESPACE
    ['lab, sonar', 'lab, sonar+ir+camera', 'rich, sonar', 'rich, sonar+ir+camera']
    """
    out = []
    for arena in ARENAS:
        for name, modalities in PERCEPTIONS.items():
            overrides: list[tuple[str, Any]] = [
                ("arena", arena),
                ("robot.sensors.modalities", list(modalities)),
            ]
            chosen = (sizes or {}).get((arena, name))
            if chosen:
                overrides += [
                    (f"rbf.hidden_{ACTION_NAMES[a]}", int(n)) for a, n in sorted(chosen.items())
                ]
            out.append(
                Condition(
                    f"{arena}, {name}",
                    tuple(overrides),
                    (("arena", arena), ("perception", name)),
                )
            )
    return out


def hypothesis_base(base: Config) -> Config:
    """``base`` with the random-guess control among its planners (every cell then says whether
    the RBF planner's guesses do better than random ones)."""
    planners = tuple(base.experiment.planners)
    if CONTROL in planners:
        return base
    data = base.model_dump(mode="json")
    data["experiment"]["planners"] = [*planners, CONTROL]
    return config_from_dict(data, "hypothesis")


def select_sizes(
    path: str | Path,
    base: Config,
    sweep_sizes: Sequence[int] = SWEEP_SIZES,
    tolerance: float = SIZE_TOLERANCE,
) -> dict[tuple[str, str], dict[int, int]]:
    """Each condition's network sizes by the paper's Fig. 6 procedure, at the root seed.

    For every condition, a run directory under ``path/selection/`` explores at ``base.seed`` and
    makes the Fig. 6 sweep over ``sweep_sizes``;
    :func:`~subsymbolic.prediction.size_selection.select_hidden_units` then picks, per action,
    the smallest size within ``tolerance`` of the best validation RMS. Resumable (each selection
    directory keeps its exploration and sweep).
    """
    chosen: dict[tuple[str, str], dict[int, int]] = {}
    tree = base.model_dump(mode="json")
    for cond in hypothesis_conditions():
        levels = dict(cond.levels)
        key = (str(levels["arena"]), str(levels["perception"]))
        config = config_from_dict(apply_condition(tree, cond), f"condition {cond.name!r}")
        rd = RunDirectory(StudyFiles(path).selection / slug(cond.name), config)
        rd.sweep(tuple(sweep_sizes))
        table = rd.read_sweep()
        if table is None:  # pragma: no cover - sweep() always writes it
            raise InputError("the selection sweep wrote no table", rd.sweep_path)
        chosen[key] = select_hidden_units(table, tolerance)
    return chosen


def hypothesis_study(
    path: str | Path,
    base: Config,
    seeds: Sequence[int],
    sizes: Mapping[tuple[str, str], Mapping[int, int]] | None = None,
) -> Study:
    """The 2 x 2 study in ``path`` on top of ``base`` (its arena, sensors and, with ``sizes``,
    network sizes are overridden; the random-guess control joins the planners).

    Examples
    --------
    >>> import tempfile
    >>> s = hypothesis_study(tempfile.mkdtemp(), Config(), [20031])
    >>> len(s.cells), s.cells[3].config.arena, s.cells[3].config.robot.sensors.modalities
    (4, 'rich', ('sonar', 'ir', 'camera'))
    >>> s.cells[0].config.experiment.planners
    ('original', 'neighbourhood', 'rbf', 'rbf_random')
    """
    return Study(path, hypothesis_base(base), hypothesis_conditions(sizes), list(seeds))


def open_or_prepare(
    path: str | Path,
    design_given: bool,
    *,
    config: str | Path | None = None,
    overrides: Sequence[str] = (),
    seeds: int = HYPOTHESIS_SEEDS,
    seed: int | None = None,
    quick: bool = False,
    paper_sizes: bool = False,
) -> Study:
    """The hypothesis study in ``path``: as its ``study.json`` has it when no design option was
    given and it exists; else a new one, its network sizes selected per condition
    (:func:`select_sizes`; the configuration's with ``paper_sizes``)."""
    if not design_given and StudyFiles(path).index.is_file():
        return Study.open(path)
    base = Study.from_options(
        path, config=config, overrides=overrides, seeds=seeds, seed=seed, quick=quick,
        conditions=hypothesis_conditions(),
    ).base_config
    sizes = None
    if not paper_sizes:
        sizes = select_sizes(path, base, QUICK_SWEEP_SIZES if quick else SWEEP_SIZES)
    return hypothesis_study(path, base, study_seeds(base.seed, seeds), sizes)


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
    if not cell.files.dataset_path.exists():
        return math.nan
    exp = cell.files.read_dataset()  # checked against the cell's manifest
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


def cell_model(cell: Cell) -> CellModel:
    """The trained model's numbers of one cell (from its ``model.json`` summary): the map, its
    quantisation error and the RBF networks against their baselines (empty before training)."""
    cfg = cell.config
    hidden = cfg.rbf.hidden_units()
    summary: dict[str, Any] = {}
    manifest = ModelFiles(cell.files.model_dir).manifest
    if manifest.is_file():
        summary = json.loads(manifest.read_text(encoding="utf-8")).get("summary") or {}
    return CellModel(
        condition=cell.condition.name,
        condition_index=cell.condition_index,
        seed=cell.seed,
        map=f"{cfg.som.rows}x{cfg.som.cols}",
        hidden_units=tuple(int(n) for n in hidden),
        quantisation_error_m=float(summary.get("quantisation_error_m", math.nan)),
        rbf=tuple(dict(r) for r in summary.get("rbf") or ()),
    )


def uninformative_notes(models: Sequence[CellModel]) -> dict[str, str]:
    """By condition, a sentence for each condition whose every trained cell has only networks
    that do not beat the mean predictor (empty where any network of a cell beats it)."""
    out: dict[str, str] = {}
    by: dict[str, list[CellModel]] = {}
    for m in models:
        if m.rbf:
            by.setdefault(m.condition, []).append(m)
    for condition, cells in by.items():
        if all(not any(r.get("beats_mean", True) for r in m.rbf) for m in cells):
            out[condition] = (
                f"In {condition} every RBF network of every seed validates no better than the "
                "mean predictor: the RBF planner there planned with uninformative predictors."
            )
    return out


def hypothesis_page(study: Study) -> HypothesisPage:
    """Everything the hypothesis page shows, read from the study's cells."""
    comparisons, results = analyse(study)
    done = study.done()
    exp = study.base_config.experiment
    seeded = seeded_runs((c.condition.name, c.seed, results[c.key]) for c in study.cells)
    models = tuple(cell_model(c) for c in study.cells)
    planners = tuple(exp.planners)
    return HypothesisPage(
        root=study.path,
        base=study.base_config,
        seeds=tuple(study.seeds),
        cells_total=len(study.cells),
        cells_done=len(done & {c.key for c in study.cells}),
        comparisons=tuple(comparisons),
        verdicts=tuple(verdicts(comparisons, seeded, exp.tasks, exp,
                                uninformative_notes(models))),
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
        models=models,
        arrivals=tuple(
            a for cond in study.conditions
            for a in arrivals_within(cond.name, seeded.get(cond.name, []), planners, exp)
        ),
        guesses=tuple(guess_verdicts(
            {cond.name: seeded.get(cond.name, []) for cond in study.conditions}, exp.tasks, exp
        )),
    )


def write_hypothesis_report(study: Study) -> HypothesisFiles:
    """Write the hypothesis page of ``study`` (:func:`subsymbolic.report.hypothesis_report.
    write_hypothesis_page`)."""
    return write_hypothesis_page(hypothesis_page(study))


