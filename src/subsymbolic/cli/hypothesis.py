"""``subsymbolic hypothesis``: the paper's closing hypothesis as a 2 x 2 study."""

from __future__ import annotations

import time
from pathlib import Path
from typing import Annotated

import typer
from rich.markup import escape

from subsymbolic.cli._common import ConfigOpt, SetOpt, command, console
from subsymbolic.cli.experiment import ExecutorOpt, SchedulerOpt, _bar, _bars
from subsymbolic.errors import InputError

#: Seeds per condition without ``--seeds``: the configuration's seed alone (the paper ran one).
DEFAULT_SEEDS = 1


def hypothesis(
    out: Annotated[
        Path, typer.Option("--out", "-o", help="Study directory (created if missing).")
    ] = Path("runs/hypothesis"),
    seeds: Annotated[
        int | None,
        typer.Option(help=f"Seeds per condition (default {DEFAULT_SEEDS}), derived from the root "
                     "seed; the first is the root seed, so lab/sonar is `reproduce`'s run."),
    ] = None,
    seed: Annotated[
        int | None, typer.Option(help="The root seed (default: the configuration's).")
    ] = None,
    config: ConfigOpt = None,
    set_: SetOpt = None,
    quick: Annotated[
        bool, typer.Option("--quick", help="A small smoke version (the quick configuration).")
    ] = False,
    executor: ExecutorOpt = None,
    workers: Annotated[
        int | None, typer.Option(help="Local worker processes (default: one per core).")
    ] = None,
    scheduler: SchedulerOpt = None,
    reports: Annotated[
        bool, typer.Option("--reports", help="Also write each cell's full report.")
    ] = False,
) -> None:
    """Test the paper's hypothesis: arena (lab / rich) x perception (sonar / sonar+ir+camera).

    Each of the four conditions is a whole pipeline with the paper's protocol (one run directory
    per condition and seed under OUT/cells/); writes OUT/hypothesis.md, .html and .csv. Started
    again on the same directory (with the same options, or none) it resumes.
    """
    from subsymbolic.config import config_from_dict, load_config
    from subsymbolic.experiment.hypothesis import hypothesis_study, write_hypothesis_report
    from subsymbolic.experiment.study import INDEX_NAME, Study, study_seeds
    from subsymbolic.pipeline import QUICK_OVERRIDES

    t0 = time.perf_counter()
    if seeds is not None and seeds < 1:
        raise InputError(f"must be at least 1, got {seeds}", "--seeds")
    if seed is not None and seed < 0:
        raise InputError(f"must be a non-negative integer, got {seed}", "--seed")
    if workers is not None and workers < 1:
        raise InputError(f"must be at least 1, got {workers}", "--workers")
    design_given = any(v not in (None, False, []) for v in (seeds, seed, config, set_, quick))
    if not design_given and (out / INDEX_NAME).is_file():
        study = Study.open(out)
    else:
        base = load_config(config, (list(QUICK_OVERRIDES) if quick else []) + list(set_ or []))
        if seed is not None:
            data = base.model_dump(mode="json")
            data["seed"] = seed
            base = config_from_dict(data, "--seed")
        n = seeds if seeds is not None else DEFAULT_SEEDS
        study = hypothesis_study(out, base, study_seeds(base.seed, n))
    exp = study.base_config.experiment
    console.print(
        f"hypothesis [bold]{escape(str(out))}[/]: 2 arenas x 2 perceptions x "
        f"{len(study.seeds)} seed(s) = {len(study.cells)} pipeline runs, each {exp.tasks} tasks "
        f"x {exp.runs} runs x {len(exp.planners)} planners"
    )
    with _bars() as progress:
        made = study.run(
            executor=executor,  # type: ignore[arg-type]
            workers=workers,
            scheduler=scheduler,
            progress=_bar(progress, "cells", len(study.cells)),
            reports=reports,
        )
    files = write_hypothesis_report(study)
    console.print(f"cells: {made} made now, {len(study.done())} of {len(study.cells)} finished")
    for v in files.verdicts:
        console.print(escape(f"{v.claim}: {v.verdict} ({v.evidence})"))
    console.print(
        f"report: [bold]{escape(str(files.html))}[/] (and {files.markdown.name}, "
        f"{files.csv.name})"
    )
    console.print(f"done in {time.perf_counter() - t0:.1f} s")


def register(app: typer.Typer) -> None:
    """Add the ``hypothesis`` command."""
    command(app, "hypothesis", resumable=True)(hypothesis)
