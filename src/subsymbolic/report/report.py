"""The experiment report of a run directory, as Markdown and as self-contained HTML.

:func:`build_report` makes the report's content from a run directory's data
(:class:`~subsymbolic.report.sections.ReportInputs`): the blocks of its sections
(:mod:`subsymbolic.report.sections`), in document order, and the figure jobs that draw its
images; it writes nothing and starts no process. :func:`write_report` reads the run directory --
``config.toml``, ``model/``, ``tasks.json``, ``results.sqlite``, and, if present,
``timings.json`` and ``rbf_sweep.csv``, all through
:class:`subsymbolic.experiment.rundir.RunDirFiles` (the one owner of their names and formats) --
draws the figures into ``figures/`` (PNG, PDF and the numbers as CSV) in the render pool
(:mod:`subsymbolic.report.render_pool`) and writes ``report.md`` and ``report.html``. Every number
in the report comes from those files; the only constants are the paper's reference values of
:mod:`subsymbolic.experiment.stats`.

The Markdown and the HTML are two renderings of the same blocks, so they always say the same.
The HTML embeds every figure as a base64 PNG data URI and needs no other file.
"""

from __future__ import annotations

import contextlib
import gc
import os
import time
from collections.abc import Callable, Iterator
from pathlib import Path

from subsymbolic.experiment.rundir import RunDirFiles
from subsymbolic.experiment.success import arrival_reading
from subsymbolic.io import atomic_write_text
from subsymbolic.report.blocks import Report
from subsymbolic.report.render import render_html, render_markdown
from subsymbolic.report.render_pool import background_rendering
from subsymbolic.report.sections import (
    ReportInputs,
    claims,
    diagnostics,
    front,
    model,
    rbf,
    runs,
    studies,
    tables,
    timings,
)
from subsymbolic.report.tables import Table

__all__ = ["build_report", "headline", "write_report"]

#: The sections in document order.
SECTIONS: tuple[Callable[[ReportInputs], Report], ...] = (
    front.head,
    claims.verdict,
    front.what_was_run,
    tables.summary,
    model.tasks,
    model.map_and_links,
    rbf.predictors,
    tables.failure,
    tables.actions,
    tables.tests,
    tables.aliasing,
    tables.reasons,
    diagnostics.why_runs_fail,
    studies.studies,
    runs.trajectories,
    timings.timings,
)

#: The order the figure jobs are drawn in: the example runs first (the costliest to render;
#: they need only what is read first), the others in the order their renderers are best started.
DRAW_ORDER: tuple[str, ...] = (runs.STEP, "map", "rbf", "tasks", "failure rate", "actions",
                               "diagnostics", runs.STEPS)


def build_report(inputs: ReportInputs) -> Report:
    """The report's content: every section's blocks in document order, and its figure jobs.

    Pure: it writes nothing and starts no process. The figure jobs
    (:class:`~subsymbolic.report.blocks.FigureJob`) come in :data:`DRAW_ORDER`; running them
    writes the files the report's images name (see :func:`write_report`).

    Examples
    --------
    >>> # report = build_report(inputs); [job.step for job in report.figures][:2]
    >>> # ['trajectories', 'map']
    """
    report = Report(front.TITLE)
    for section in SECTIONS:
        report.extend(section(inputs))
    report.figures.sort(key=lambda job: DRAW_ORDER.index(job.step)
                        if job.step in DRAW_ORDER else len(DRAW_ORDER))
    return report


def write_report(
    run_dir: str | os.PathLike[str] | RunDirFiles,
    *,
    progress: Callable[[str], None] | None = None,
    step_throughs: bool = False,
) -> tuple[Path, Path]:
    """Write ``run_dir/report.md`` and a self-contained ``run_dir/report.html``.

    Reads ``config.toml``, ``model/``, ``tasks.json``, ``results.sqlite`` and, if present,
    ``timings.json`` and ``rbf_sweep.csv``; draws ``figures/`` (tasks, map, Figures 6-9 and one
    example trajectory per task and planner, each as PNG, PDF and CSV); then renders the report
    twice from the same content. All files are written atomically.

    The figures are rendered in forked processes while the next ones are built
    (:func:`~subsymbolic.report.render_pool.background_rendering`); the example runs are drawn
    first, while the rest of the run directory is read, and their files are written only once
    all of it has been read (a bad file leaves no figure behind).

    Parameters
    ----------
    run_dir
        A run directory made by ``subsymbolic reproduce`` (or the same files by hand): its
        :class:`~subsymbolic.experiment.rundir.RunDirFiles` or its path.
    progress
        Optional callback told the name of each step as it starts.
    step_throughs
        Also write a step-through page of each example run (``figures/run_t<task>_<planner>.
        html``, :func:`subsymbolic.report.animation.write_step_throughs`): off by default, as
        replaying and drawing every step costs seconds per run.

    Returns
    -------
    tuple of Path
        ``(report.md, report.html)``.

    Raises
    ------
    InputError
        If a required file is missing or corrupt (the message names it), or the results store
        belongs to another configuration.

    Examples
    --------
    >>> # md, html = write_report("runs/paper")
    """

    def step(name: str) -> None:
        if progress is not None:
            progress(name)

    files = RunDirFiles.of(run_dir)
    t0 = time.perf_counter()
    with _long_lived_frozen(), background_rendering(hold=True) as pool:
        root = files.require_directory()
        step("reading the run directory")
        config = files.read_config()
        tasks = files.read_tasks()
        results = files.read_results(config)
        arena = files.read_arena(config)
        drawn: set[str] = set()
        if pool.held:  # drawn while the rest is read; written only once all of it is read
            step(runs.STEP)
            early = runs.example_runs(results, tasks, tuple(config.experiment.planners), arena,
                                      files.figures_dir, config.robot.radius_m,
                                      arrival_reading(config.experiment))
            for job in early.figures:
                job.draw()
            drawn.add(runs.STEP)
        inputs = ReportInputs(root=root, figures_dir=files.figures_dir, config=config,
                              tasks=tasks, results=results, arena=arena,
                              timings=files.read_timings(), sweep=files.read_sweep(),
                              model=files.read_model(),
                              explorations=files.read_explorations(config),
                              step_throughs=step_throughs)
        pool.release()
        gc.freeze()  # the run's data lives as long as the report: no collection walks it again
        step("tables")
        report = build_report(inputs)
        for job in report.figures:
            if job.step not in drawn:
                step(job.step)
                job.draw()
        step("rendering the figures")
    timings_now = files.read_timings()
    if timings_now is not None:  # this write's own report phase, in the timings table
        table = timings.phase_table(timings_now, time.perf_counter() - t0)
        report.blocks = [table if isinstance(b, Table) and b.header == timings.PHASE_HEADER
                         and table else b for b in report.blocks]
    step("writing the report")
    md = atomic_write_text(files.report_md_path, render_markdown(report))
    page = atomic_write_text(files.report_html_path, render_html(report, files.path))
    _HEADLINES[files.path.resolve()] = claims.first_screen(
        inputs.claims, inputs.pooled, inputs.planners, inputs.n_tasks, inputs.readings[1])
    return md, page


#: The first-screen line of each report written by this process, by run directory.
_HEADLINES: dict[Path, str] = {}


def headline(run_dir: str | os.PathLike[str] | RunDirFiles) -> str:
    """The report's first-screen line (:func:`subsymbolic.report.sections.claims.first_screen`)
    for the terminal, in plain text.

    The line of a report this process wrote is given as written (``subsymbolic reproduce``
    prints it after its report, without judging the claims again); otherwise it is made from
    the run directory's files.

    Examples
    --------
    >>> # print(headline("runs/paper"))
    """
    files = RunDirFiles.of(run_dir)
    known = _HEADLINES.get(files.path.resolve())
    if known is not None:
        return known
    config = files.read_config()
    tasks = files.read_tasks(config)
    inputs = ReportInputs(root=files.path, figures_dir=files.figures_dir, config=config,
                          tasks=tasks, results=files.read_results(config), arena=None,
                          model=None, timings=None, sweep=files.read_sweep(),
                          explorations=files.read_explorations(config))
    return claims.first_screen(inputs.claims, inputs.pooled, inputs.planners, inputs.n_tasks,
                               inputs.readings[1])


@contextlib.contextmanager
def _long_lived_frozen() -> Iterator[None]:
    """Keep the garbage collector off the objects that outlive the report while it is made.

    Building the figures makes much cyclic garbage, so the collector runs often, and each full
    collection walks every object of the process: the modules, the model, the results (a tenth
    of a second each time, several times a report). Objects made before the block, and the run
    directory's data once read, are frozen (:func:`gc.freeze`): still alive, never walked.
    Leaving the block unfreezes them, unless the caller had frozen objects of its own (they
    stay frozen, and so do these).
    """
    had_frozen = gc.get_freeze_count() > 0
    gc.freeze()
    try:
        yield
    finally:
        if not had_frozen:
            gc.unfreeze()
