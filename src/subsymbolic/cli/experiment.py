"""``subsymbolic reproduce``, ``experiment``, ``report``, ``export`` and ``config show``."""

from __future__ import annotations

import time
from collections.abc import Callable
from pathlib import Path
from typing import TYPE_CHECKING, Annotated

import typer
from rich.markup import escape

from subsymbolic.cli._common import (
    ConfigOpt,
    ExecutorOpt,
    ForceOpt,
    RunDirArg,
    SchedulerOpt,
    SetOpt,
    WorkersOpt,
    check_count,
    command,
    console,
    execution_options,
    print_smoke_note,
    progress_bars,
)
from subsymbolic.errors import InputError

if TYPE_CHECKING:
    from subsymbolic.config import ExperimentConfig
    from subsymbolic.experiment.executors import Execution
    from subsymbolic.experiment.rundir import RunDirFiles
    from subsymbolic.experiment.store import ResultsStore
from subsymbolic.presets import EXPLORATIONS, QUICK_EXPLORATIONS

if TYPE_CHECKING:
    from rich.progress import Progress

    from subsymbolic.config import Config

config_app = typer.Typer(help="Show the resolved configuration.", no_args_is_help=True)

ExtendOpt = Annotated[
    bool,
    typer.Option(
        "--extend",
        help="Extend a run directory made with a smaller configuration: more runs "
        "(experiment.runs), more tasks (experiment.tasks), planners appended to "
        "experiment.planners. The runs made are kept and only the missing ones run; any other "
        "difference is still refused.",
    ),
]

#: Steps the report announces (its figures, tables and files); the bar grows if there are more.
_REPORT_STEPS = 11


class _ReportBar:
    """A bar over the steps the report announces (``write_report``'s ``progress``), shown from
    the first step."""

    def __init__(self, progress: Progress) -> None:
        self.progress = progress
        self.task = progress.add_task("report", total=_REPORT_STEPS, visible=False)
        self.seen = 0

    def __call__(self, step: str) -> None:
        self.progress.update(self.task, visible=True)
        done = self.seen
        self.seen += 1
        total = max(_REPORT_STEPS, done + 1)
        self.progress.update(self.task, completed=done, total=total,
                             description=f"report {escape(step)}")

    def finish(self) -> None:
        total = max(self.seen, _REPORT_STEPS)
        self.progress.update(self.task, completed=total, total=total, description="report")


def _phase_bar(
    progress: Progress, name: str, total: int | None = None
) -> Callable[[int, int], None]:
    """A bar ``name`` in its place among the phases, shown from the phase's first progress."""
    task = progress.add_task(name, total=total, visible=False)

    def update(done: int, total_now: int) -> None:
        progress.update(task, completed=done, total=total_now, visible=True)

    return update


class _ExperimentBar:
    """The experiment's bar; with a Dask scheduler, a line saying what it waits for until the
    first runs come back (so a slow connection is not a freeze)."""

    def __init__(self, progress: Progress, scheduler: str | None) -> None:
        self.progress = progress
        self.task = progress.add_task("experiment", total=None, visible=False)
        self.calls = 0
        self.waiting = (
            None
            if scheduler is None
            else progress.add_task(f"  connecting to {escape(scheduler)}", total=None,
                                   visible=False)
        )

    def __call__(self, done: int, total: int) -> None:
        self.calls += 1
        if self.waiting is not None:
            # the first call only shows the runs already stored
            self.progress.update(self.waiting, visible=self.calls == 1)
        self.progress.update(self.task, completed=done, total=total, visible=True)

    def finish(self) -> None:
        if self.waiting is not None:
            self.progress.update(self.waiting, visible=False)


def _resolve(config: Path | None, set_: list[str] | None, quick: bool = False) -> Config:
    from subsymbolic.config import load_config
    from subsymbolic.presets import QUICK_OVERRIDES

    overrides = (list(QUICK_OVERRIDES) if quick else []) + list(set_ or [])
    return load_config(config, overrides)


def config_show(
    file: Annotated[Path | None, typer.Argument(help="A TOML configuration.")] = None,
    set_: SetOpt = None,
) -> None:
    """Print the resolved configuration (defaults, the file, then --set overrides) as TOML."""
    from subsymbolic.config import config_to_toml

    cfg = _resolve(file, set_)
    typer.echo(config_to_toml(cfg), nl=False)
    typer.echo(f"# fingerprint {cfg.fingerprint()}")


def _run_phases(
    run_dir: Path,
    config: Path | None,
    set_: list[str] | None,
    *,
    execution: Execution,
    quick: bool = False,
    sweep: bool = False,
    report: bool = False,
    extend: bool = False,
    explorations: int = 1,
) -> None:
    from subsymbolic.outputs import check_run_directory
    from subsymbolic.pipeline import PhaseProgress
    from subsymbolic.presets import QUICK_SWEEP_SIZES, SWEEP_SIZES
    from subsymbolic.studies.reproduction import Reproduction

    check_count(explorations, "--seeds")
    t0 = time.perf_counter()
    cfg_now = _resolve(config, set_, quick)
    check_run_directory(run_dir)
    reproduction = Reproduction(run_dir, cfg_now, explorations=explorations, extend=extend)
    rd = reproduction.run_directory
    cfg = rd.config
    exp = cfg.experiment
    others = (
        "" if explorations == 1 else
        f"; and {explorations - 1} more exploration{'s' if explorations > 2 else ''} (seeds "
        f"{', '.join(map(str, reproduction.seeds[1:]))}) in {escape(str(rd.explorations_dir))}"
    )
    console.print(
        f"run directory [bold]{escape(str(rd.path))}[/]: arena {escape(cfg.arena)}, "
        f"seed {cfg.seed}, "
        f"{exp.tasks} tasks x {exp.runs} runs x {len(exp.planners)} planners{others}"
    )
    if rd.extension is not None and rd.extension.differences:
        console.print(f"extended: {escape(str(rd.extension))}")
    with progress_bars() as progress:
        explore_bar = _phase_bar(progress, "explore", cfg.exploration.steps)
        stages = iter(range(2))  # a stage is announced as it starts: done = announced - 1
        train_bar = progress.add_task("train", total=2, visible=False)

        def train_stage(name: str) -> None:
            progress.update(train_bar, visible=True, completed=next(stages, 1),
                            description=f"train {name}")

        def after_training(bar: Callable[[int, int], None]) -> Callable[[int, int], None]:
            """``bar``, which first ends the train bar: training ends where this phase begins."""

            def update(done: int, total: int) -> None:
                if not progress.tasks[train_bar].finished:
                    progress.update(train_bar, visible=True, completed=2, description="train")
                bar(done, total)

            return update

        sweep_bar = _phase_bar(progress, "rbf sweep")
        experiment_bar = _ExperimentBar(progress, execution.scheduler)
        explorations_bar = _phase_bar(progress, "explorations")
        report_bar = _ReportBar(progress)
        made = reproduction.run(
            explorations_progress=explorations_bar,
            sweep_sizes=(QUICK_SWEEP_SIZES if quick else SWEEP_SIZES) if sweep else None,
            report=report,
            execution=execution,
            progress=PhaseProgress(
                explore=explore_bar,
                train=train_stage,
                sweep=after_training(sweep_bar),
                experiment=after_training(experiment_bar),
                report=report_bar,
            ),
        )
        progress.update(train_bar, visible=True, completed=2, description="train")
        experiment_bar.finish()
        if report:
            report_bar.finish()
    summary = rd.train().summary()
    experience = rd.explore()
    total = len(rd.tasks()) * exp.runs * len(exp.planners)
    console.print(
        f"exploration: {experience.n_samples} triples, "
        f"{experience.metadata.get('resets', 0)} resets; "
        f"map {summary['map']}: quantisation error {summary['quantisation_error_m']:.3f} m, "
        f"{summary['links']} links"
    )
    console.print(f"experiment: {made} runs made now, {rd.count()} of {total} in the store")
    if explorations > 1:
        kept = len(rd.read_explorations(cfg))
        console.print(
            f"explorations: {kept + 1} of {explorations} finished (the root seed's and "
            f"{kept} more); the report judges every claim over all of them"
        )
    if report:
        from subsymbolic.report.report import headline

        console.print(
            f"report: [bold]{escape(str(rd.report_html_path))}[/] "
            f"(and {escape(rd.report_md_path.name)})"
        )
        console.print(f"[bold]verdict:[/] {escape(headline(rd.path))}")
    print_smoke_note(cfg, "reproduce")
    console.print(f"done in {time.perf_counter() - t0:.1f} s")


def reproduce(
    out: Annotated[Path, typer.Option("--out", "-o", help="Run directory.")] = Path("runs/paper"),
    quick: Annotated[
        bool, typer.Option("--quick", help="A small smoke version (seconds, for CI).")
    ] = False,
    config: ConfigOpt = None,
    set_: SetOpt = None,
    executor: ExecutorOpt = None,
    workers: WorkersOpt = None,
    scheduler: SchedulerOpt = None,
    sweep: Annotated[bool, typer.Option(help="Make Fig. 6 (RBF size sweep).")] = True,
    extend: ExtendOpt = False,
    seeds: Annotated[
        int | None,
        typer.Option(
            "--seeds",
            help=f"Explorations in all (default {EXPLORATIONS}; {QUICK_EXPLORATIONS} with "
            "--quick): the root seed's (full report, figures, sweep) and seeds-1 more derived "
            "from it (runs only, under OUT/explorations/); the verdicts pool them. 1: the "
            "single exploration of the paper.",
        ),
    ] = None,
) -> None:
    """The paper's whole experiment: explore, train, experiment (5 x 22 x 3 runs), report.

    Started again on the same directory it resumes: finished phases and runs are kept. A
    directory made with another configuration is refused, naming the keys that differ; with
    --extend a larger experiment of the same settings (more runs, tasks or planners) keeps it.
    """
    execution = execution_options(executor, workers, scheduler)  # before any work
    _run_phases(
        out,
        config,
        set_,
        quick=quick,
        sweep=sweep,
        execution=execution,
        report=True,
        extend=extend,
        explorations=seeds if seeds is not None else (
            QUICK_EXPLORATIONS if quick else EXPLORATIONS
        ),
    )


def experiment(
    run_dir: Annotated[Path, typer.Argument(help="Run directory (created if missing).")],
    config: ConfigOpt = None,
    set_: SetOpt = None,
    executor: ExecutorOpt = None,
    workers: WorkersOpt = None,
    scheduler: SchedulerOpt = None,
    extend: ExtendOpt = False,
) -> None:
    """Explore and train if needed, then run every missing run into results.sqlite (resumable).

    A directory made with another configuration is refused, naming the keys that differ; with
    --extend a larger experiment of the same settings (more runs, tasks or planners) keeps it.
    """
    execution = execution_options(executor, workers, scheduler)  # before any work
    _run_phases(run_dir, config, set_, execution=execution, extend=extend)


def report(
    run_dir: RunDirArg,
    step_throughs: Annotated[
        bool,
        typer.Option("--step-throughs", help="Also write a step-through page of each example "
                     "run (figures/run_t<task>_<planner>.html; seconds of drawing per run)."),
    ] = False,
) -> None:
    """Write report.md and a self-contained report.html for a run directory."""
    from subsymbolic.pipeline import RunDirectory

    rd = RunDirectory(run_dir)
    md, html = rd.report(step_throughs=step_throughs)
    console.print(f"report: {escape(str(html))} (and {escape(md.name)})")


def export(
    run_dir: RunDirArg,
    format_: Annotated[str, typer.Option("--format", "-f", help="csv | parquet")] = "csv",
    out: Annotated[Path | None, typer.Option("--out", "-o", help="Output file.")] = None,
    force: ForceOpt = False,
) -> None:
    """Export the results store as CSV or Parquet."""
    from subsymbolic.experiment.layout import RESULTS_FILE
    from subsymbolic.experiment.rundir import RunDirFiles
    from subsymbolic.experiment.store import ResultsStore
    from subsymbolic.io import file_kind
    from subsymbolic.outputs import check_output

    if format_ not in ("csv", "parquet"):
        raise InputError(f"unknown format {format_!r}; choose csv or parquet", "--format")
    files = RunDirFiles(run_dir)
    files.verify()  # every file a phase wrote is still the one it wrote
    if files.tasks_path.exists():
        files.read_tasks()  # the tasks the rows refer to: poses checked as everywhere
    store_path = files.store_path
    if file_kind(store_path) != "file":
        raise InputError(f"no {RESULTS_FILE} here; run `subsymbolic experiment` first", run_dir)
    target = out or run_dir / f"results.{format_}"
    check_output(target, "csv" if format_ == "csv" else "parquet", force=force, busy_ok=out is None)
    with ResultsStore.open_readonly(store_path) as store:
        experiment = _experiment_section(files, store)  # the tolerances of `arrived`
        if format_ == "csv":
            store.to_csv(target, experiment)
        else:
            store.to_parquet(target, experiment)
        n = store.count()
    console.print(f"{n} runs written to {escape(str(target))}")


def _experiment_section(files: RunDirFiles, store: ResultsStore) -> ExperimentConfig:
    """The experiment section whose tolerances decide the export's ``arrived`` column: the run
    directory's ``config.toml``, else the configuration the store itself records, else the
    defaults (a lone ``results.sqlite`` of an older version)."""
    import json

    from subsymbolic.config import ExperimentConfig, config_from_dict

    if files.config_path.exists():
        return files.read_config().experiment
    if store.config_json is not None:
        try:
            return config_from_dict(json.loads(store.config_json), store.path).experiment
        except (ValueError, InputError):
            pass
    return ExperimentConfig()


def register(app: typer.Typer) -> None:
    """Add the experiment commands."""
    command(app, "reproduce", resumable=True)(reproduce)
    command(app, "experiment", resumable=True)(experiment)
    command(app, "report", resumable=True)(report)
    command(app, "export")(export)
    command(config_app, "show")(config_show)
    app.add_typer(config_app, name="config")
