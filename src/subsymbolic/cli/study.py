"""``subsymbolic study`` (a sensitivity study: every condition x seed, a whole pipeline each) and
``subsymbolic hypothesis`` (the paper's closing hypothesis as a 2 x 2 study)."""

from __future__ import annotations

import time
from pathlib import Path
from typing import Annotated

import typer
from rich.markup import escape

from subsymbolic.cli._common import (
    ConfigOpt,
    ExecutorOpt,
    SchedulerOpt,
    SetOpt,
    WorkersOpt,
    check_count,
    check_seed,
    command,
    console,
    execution_options,
    print_smoke_note,
    progress_bar,
    progress_bars,
)
from subsymbolic.presets import (
    HYPOTHESIS_SEEDS,
    QUICK_HYPOTHESIS_SEEDS,
    QUICK_STUDY_SEEDS,
    QUICK_STUDY_VARY,
    STUDY_SEEDS,
)

_VARY_HELP = (
    "A varied setting: KEY=V1,V2,... (e.g. som.rows=10,15,20,30), or several keys varied "
    "together, levels separated by ';': 'som.rows,som.cols=10,10;15,15' (or "
    "'som.rows,som.cols=10;15', one value for all keys). Repeatable: the study runs every "
    "combination."
)


def study(
    path: Annotated[Path, typer.Argument(help="Study directory (created if missing).")],
    vary: Annotated[list[str] | None, typer.Option("--vary", help=_VARY_HELP)] = None,
    seeds: Annotated[
        int | None,
        typer.Option(help=f"Seeds per condition (default {STUDY_SEEDS}; {QUICK_STUDY_SEEDS} with "
                     "--quick), derived from the root seed; the first is the root seed."),
    ] = None,
    seed: Annotated[
        int | None, typer.Option(help="The study's root seed (default: the configuration's).")
    ] = None,
    arena: Annotated[
        str | None, typer.Option(help="Arena name (lab, office, ...) or a TOML arena file.")
    ] = None,
    config: ConfigOpt = None,
    set_: SetOpt = None,
    quick: Annotated[
        bool,
        typer.Option("--quick", help="A seconds-long smoke version: the quick configuration, "
                     f"{QUICK_STUDY_SEEDS} seeds, and map 8x8 vs 12x12 unless --vary is given."),
    ] = False,
    executor: ExecutorOpt = None,
    workers: WorkersOpt = None,
    scheduler: SchedulerOpt = None,
    sweep: Annotated[
        bool, typer.Option("--sweep", help="Also make each cell's Fig. 6 sweep (slow).")
    ] = False,
    reports: Annotated[
        bool, typer.Option("--reports", help="Also write each cell's report with its figures.")
    ] = False,
) -> None:
    """Run the whole pipeline for every condition and seed; write study.csv/.md/.html.

    Each cell (condition x seed) is a run directory under PATH/cells/.

    Started again on PATH (same options, or none) it resumes and keeps all finished work.

    Without --vary: the base configuration alone, at every seed.
    """
    from subsymbolic.presets import QUICK_SWEEP_SIZES, SWEEP_SIZES
    from subsymbolic.studies.study import Study

    t0 = time.perf_counter()
    check_count(seeds, "--seeds")
    check_seed(seed)
    execution = execution_options(executor, workers, scheduler)  # before any work
    design_given = (
        quick
        or bool(vary)
        or bool(set_)
        or any(v is not None for v in (seeds, seed, arena, config))
    )
    the_study = Study.open_or_create(
        path,
        design_given,
        config=config,
        overrides=list(set_ or []),
        vary=list(vary or (QUICK_STUDY_VARY if quick else ())),
        seeds=seeds if seeds is not None else (QUICK_STUDY_SEEDS if quick else STUDY_SEEDS),
        seed=seed,
        arena=arena,
        quick=quick,
    )
    n_cells = len(the_study.cells)
    exp = the_study.base_config.experiment
    arenas = ", ".join(sorted({c.config.arena for c in the_study.cells}))
    console.print(
        f"study [bold]{escape(str(path))}[/]: {len(the_study.conditions)} condition(s) x "
        f"{len(the_study.seeds)} seed(s) = {n_cells} pipeline runs on {escape(arenas)}, "
        f"each {exp.tasks} tasks x {exp.runs} runs x {len(exp.planners)} planners"
    )
    with progress_bars() as progress:
        made = the_study.run(
            execution=execution,
            progress=progress_bar(progress, "cells", n_cells),
            sweep_sizes=(QUICK_SWEEP_SIZES if quick else SWEEP_SIZES) if sweep else None,
            reports=reports,
        )
    files = the_study.write_report()
    console.print(f"cells: {made} made now, {len(the_study.done())} of {n_cells} finished")
    for sentence in files.sentences:
        console.print(escape(sentence))
    console.print(
        f"study: [bold]{escape(str(files.html))}[/] (and {files.markdown.name}, "
        f"{files.csv.name}, figure {escape(str(files.figure.relative_to(the_study.path)))})"
    )
    print_smoke_note(the_study.base_config, "study")
    console.print(f"done in {time.perf_counter() - t0:.1f} s")




#: ``hypothesis``'s study directory when none is given.
HYPOTHESIS_DIR = Path("runs/hypothesis")


def hypothesis(
    path: Annotated[
        Path | None,
        typer.Argument(help=f"Study directory (created if missing; default {HYPOTHESIS_DIR}).",
                       show_default=False),
    ] = None,
    out: Annotated[
        Path | None,
        typer.Option("--out", "-o", help="The study directory as an option (the same as PATH).",
                     show_default=False),
    ] = None,
    seeds: Annotated[
        int | None,
        typer.Option(help=f"Seeds per condition (default {HYPOTHESIS_SEEDS}; "
                     f"{QUICK_HYPOTHESIS_SEEDS} with --quick), derived from the root seed; the "
                     "first is the root seed."),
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
    workers: WorkersOpt = None,
    scheduler: SchedulerOpt = None,
    reports: Annotated[
        bool, typer.Option("--reports", help="Also write each cell's full report.")
    ] = False,
    paper_sizes: Annotated[
        bool,
        typer.Option("--paper-sizes", help="Keep the configuration's network sizes (250/200) "
                     "in every condition instead of selecting them per condition by the Fig. 6 "
                     "procedure."),
    ] = False,
) -> None:
    """Test the paper's hypothesis: arena (lab / rich) x perception (sonar / sonar+ir+camera).

    Each of the four conditions is a whole pipeline with the paper's protocol (one run directory
    per condition and seed under PATH/cells/); writes PATH/hypothesis.md, .html and .csv. Started
    again on the same directory (with the same options, or none) it resumes.
    """
    from subsymbolic.errors import InputError
    from subsymbolic.experiment.study_files import StudyFiles
    from subsymbolic.studies.hypothesis import open_or_prepare, write_hypothesis_report

    if path is not None and out is not None and path != out:
        raise InputError(f"the study directory is given twice ({path} and {out}): give PATH "
                         "or --out", "--out")
    out = path or out or HYPOTHESIS_DIR
    t0 = time.perf_counter()
    check_count(seeds, "--seeds")
    check_seed(seed)
    execution = execution_options(executor, workers, scheduler)  # before any work
    design_given = any(
        v not in (None, False, []) for v in (seeds, seed, config, set_, quick, paper_sizes)
    )
    if not paper_sizes and (design_given or not StudyFiles(out).index.is_file()):
        console.print("choosing each condition's network sizes by the paper's Fig. 6 procedure "
                      "(an exploration and a sweep per condition) ...")
    study = open_or_prepare(
        out,
        design_given,
        config=config,
        overrides=list(set_ or []),
        seeds=seeds if seeds is not None else (
            QUICK_HYPOTHESIS_SEEDS if quick else HYPOTHESIS_SEEDS
        ),
        seed=seed,
        quick=quick,
        paper_sizes=paper_sizes,
    )
    exp = study.base_config.experiment
    console.print(
        f"hypothesis [bold]{escape(str(out))}[/]: 2 arenas x 2 perceptions x "
        f"{len(study.seeds)} seed(s) = {len(study.cells)} pipeline runs, each {exp.tasks} tasks "
        f"x {exp.runs} runs x {len(exp.planners)} planners"
    )
    with progress_bars() as progress:
        made = study.run(
            execution=execution,
            progress=progress_bar(progress, "cells", len(study.cells)),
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
    print_smoke_note(study.base_config, "hypothesis")
    console.print(f"done in {time.perf_counter() - t0:.1f} s")


def register(app: typer.Typer) -> None:
    """Add the ``study`` and ``hypothesis`` commands."""
    command(app, "study", resumable=True)(study)
    command(app, "hypothesis", resumable=True)(hypothesis)
