"""The experiment report of a run directory, as Markdown and as self-contained HTML.

:func:`write_report` reads only the run directory's files -- ``config.toml``, ``model/``,
``tasks.json``, ``results.sqlite``, and, if present, ``timings.json`` and ``rbf_sweep.csv`` --
draws every figure into ``figures/`` (PNG, PDF and the numbers as CSV) and writes
``report.md`` and ``report.html``. Every number in the report comes from those files, read through
:class:`subsymbolic.experiment.rundir.RunDirFiles` (the one owner of their names and formats);
the only constants are the paper's reference values of :mod:`subsymbolic.experiment.stats`.

The report is first built as a list of blocks (headings, paragraphs, tables, figures); the
Markdown and the HTML are two renderings of the same blocks, so they always say the same. The
HTML embeds every figure as a base64 PNG data URI and needs no other file.
"""

from __future__ import annotations

import contextlib
import gc
import math
import os
from collections.abc import Callable, Iterator, Mapping, Sequence
from pathlib import Path
from typing import Any, TypeGuard

from subsymbolic._version import __version__
from subsymbolic.actions import ACTION_NAMES
from subsymbolic.agent import EndReason
from subsymbolic.config import Config
from subsymbolic.experiment import layout, stats
from subsymbolic.experiment.rundir import RunDirFiles
from subsymbolic.experiment.tasks import Task
from subsymbolic.io import atomic_write_text
from subsymbolic.presets import smoke_run_kind
from subsymbolic.report import figures
from subsymbolic.report.blocks import (
    Bullets,
    Gallery,
    Heading,
    Image,
    Paragraph,
    Report,
)
from subsymbolic.report.render import render_html, render_markdown
from subsymbolic.report.tables import (
    Table,
    actions_block,
    aliasing_block,
    claims_block,
    diagnostics_block,
    failure_block,
    fisher_block,
    num,
    welch_block,
)

__all__ = ["REPORT_FILES", "build_report", "render_html", "render_markdown", "write_report"]

#: Files of a run directory the report reads (``timings.json`` and ``rbf_sweep.csv`` optional).
REPORT_FILES: tuple[str, ...] = (
    layout.CONFIG_FILE,
    layout.MODEL_DIR,
    layout.TASKS_FILE,
    layout.RESULTS_FILE,
    layout.TIMINGS_FILE,
    layout.SWEEP_FILE,
)


# ----------------------------------------------------------------------------- formatting


# the cell formatter of report.tables, under the name this module's sections use
_num = num


def _pose(pose: Sequence[float]) -> str:
    return f"({pose[0]:.2f} m, {pose[1]:.2f} m, {math.degrees(pose[2]):.0f}°)"


def _duration(seconds: float) -> str:
    if seconds < 120:
        return f"{seconds:.1f} s"
    if seconds < 7200:
        return f"{seconds / 60:.1f} min"
    return f"{seconds / 3600:.2f} h"


# ------------------------------------------------------------------------------ the content


def _scale_banner(report: Report, config: Config) -> None:
    kind = smoke_run_kind(config)
    if kind is None:
        return
    exp, som = config.experiment, config.som
    scale = (f"{exp.tasks} tasks x {exp.runs} runs on a {som.rows}x{som.cols} map after "
             f"{config.exploration.steps} exploration steps (the paper: 5 x 22 on 30x30 after "
             "2823)")
    if kind == "quick":
        text = (f"**Smoke run (reproduce --quick), not a result:** {scale}. It checks that "
                "every phase works; its rates and tests say nothing about the paper, and the "
                "paper's values below are shown only so the layout is the real one. Run "
                "'subsymbolic reproduce' without --quick for the experiment.")
    else:
        text = (f"**Reduced-scale run:** {scale}. Compare it with the paper's values with "
                "care: fewer runs give wider intervals, a smaller map or exploration a "
                "different model.")
    report.add(Paragraph(text))


def _what_was_run(report: Report, config: Config, model: Any, tasks: list[Task],
                  results: list[dict[str, Any]], arena: Any) -> None:
    exp = config.experiment
    rbf = config.rbf
    som = config.som
    experience = model.experience
    expected = len(tasks) * exp.runs * len(exp.planners)
    hidden = ", ".join(f"{n} {u}" for n, u in zip(ACTION_NAMES, rbf.hidden_units(), strict=True))
    rows = [
        ("root seed", str(config.seed)),
        ("configuration fingerprint", config.fingerprint()),
        ("arena", _arena_text(arena, config.arena)),
        (
            "exploration",
            f"{experience.n_samples} random actions (configured {config.exploration.steps}), "
            f"{experience.n_resets} resets to {config.exploration.reset_min_m:g}-"
            f"{config.exploration.reset_max_m:g} m from the nearest wall after wandering off",
        ),
        (
            "self-organising map",
            f"{model.som.rows}x{model.som.cols} {'toroidal' if som.toroidal else 'flat'}, "
            f"{som.epochs} epochs, {som.neighbourhood} neighbourhood, radius "
            f"{som.radius_start:g} → {som.radius_end:g}",
        ),
        (
            "RBF predictors",
            f"hidden units {hidden}; {rbf.direction} model, {rbf.solver} solver, "
            f"{100 * (1 - rbf.validation_fraction):.0f} / {100 * rbf.validation_fraction:.0f} % "
            "train / validation",
        ),
        (
            "experiment",
            f"{len(tasks)} tasks × {exp.runs} runs × {len(exp.planners)} planners "
            f"({', '.join(exp.planners)}) = {expected} runs; {len(results)} stored",
        ),
        (
            "time limit",
            f"{exp.time_limit_s:g} s simulated per run",
        ),
        ("aliasing threshold", f"{exp.far_from_goal_m:g} m from the goal position"),
        ("RBF planner", _rbf_reading(config)),
    ]
    report.add(Heading("What was run"), Table(("item", "value"), tuple(rows)))
    if len(results) < expected:
        report.add(Paragraph(
            f"**Incomplete experiment:** {expected - len(results)} of {expected} runs are not in "
            "the results store yet; the tables below cover the stored runs only."
        ))


def _rbf_reading(config: Config) -> str:
    planner = config.planner.rbf
    reading = (
        "guessed links into every unit the scent has reached, at each stall of the search"
        if planner.guess_units == "scented"
        else "guessed links only into units no link points to"
    )
    when = (
        "only when the observed links hold no path"
        if planner.only_without_known_path
        else "searched together with the observed links every time"
    )
    return f"{planner.guess_units}: {reading}; {when}"


def _arena_text(arena: Any, configured: str) -> str:
    name = str(getattr(arena, "name", "") or configured)
    return name if name == configured else f"{name} (from {configured})"


def _summary_section(report: Report, results: list[dict[str, Any]], planners: Sequence[str],
                     n_tasks: int) -> None:
    """Headline numbers: failure rate and actions per planner over all tasks, beside the paper's.

    The paper's overall figures are the means of its per-task values over the tasks this run
    has (its cells all had 22 runs, so the mean of its rates is its overall rate).
    """
    fail = stats.failure_table(results, planners, n_tasks)
    acts = stats.actions_table(results, planners, n_tasks)
    rows = []
    for p in planners:
        f_cells = [r for r in fail if r.planner == p]
        n = sum(r.n for r in f_cells)
        k = sum(r.failures for r in f_cells)
        paper_rates = [float(r.paper_pct) for r in f_cells if r.paper_pct is not None]
        a_cells = [r for r in acts if r.planner == p]
        means = [r.mean for r in a_cells if math.isfinite(r.mean)]
        paper_means = [float(r.paper_mean) for r in a_cells
                       if r.paper_mean is not None and math.isfinite(r.mean)]
        rows.append((
            p,
            f"{_num(100.0 * k / n if n else math.nan)} ({k}/{n})",
            _num(sum(paper_rates) / len(paper_rates) if paper_rates else math.nan),
            _num(sum(means) / len(means) if means else math.nan),
            _num(sum(paper_means) / len(paper_means) if paper_means else math.nan),
        ))
    report.add(
        Heading("Summary"),
        Table(("planner", "failure rate, all tasks (%)", "paper (%)",
               "actions: mean of task means", "paper"), tuple(rows),
              "Failure rate over all runs of this run directory; actions: the mean of the "
              "per-task means of complete runs (tasks without a complete run left out). The "
              "paper's columns average its Table 1 and Table 2 over the same tasks."),
    )


def _tasks_section(report: Report, tasks: list[Task], arena: Any, fig_dir: Path,
                   robot_radius_m: float) -> None:
    files = figures.plot_tasks(arena, tasks, fig_dir / "tasks.png", robot_radius_m=robot_radius_m)
    report.figures.append(files.png)
    rows = tuple(
        (
            str(t.number),
            _pose(t.start),
            _pose(t.goal),
            f"{math.hypot(t.goal[0] - t.start[0], t.goal[1] - t.start[1]):.2f}",
        )
        for t in tasks
    )
    report.add(
        Heading("Tasks"),
        Table(("task", "start (x, y, heading)", "goal (x, y, heading)", "distance (m)"), rows),
        Image(_rel(files.png),
              "The arena with the tasks: start S1, S2, … (green) and goal G1, G2, … (red); "
              "arrows show the heading, circles the robot's footprint."),
    )


def _map_section(report: Report, model: Any, fig_dir: Path) -> None:
    summary = model.summary()
    files = figures.plot_map(model.som, model.links, fig_dir / "map.png")
    report.figures.append(files.png)
    no_in = len(model.links.units_without_incoming())
    rows = (
        ("perceptions", str(summary["samples"])),
        ("map", f"{summary['map']} = {model.som.n_units} units"),
        ("quantisation error", f"{summary['quantisation_error_m']:.4f} m"),
        ("topographic error", f"{summary['topographic_error']:.4f}"),
        ("unique action-links", str(summary["links"])),
        ("self-links (not searched)", str(summary["self_links"])),
        ("units with any link", f"{summary['units_with_links']} of {model.som.n_units}"),
        ("units without incoming link", f"{no_in} of {model.som.n_units}"),
    )
    report.add(
        Heading("The map and the action-links"),
        Table(("quantity", "value"), rows,
              "Quantisation error: mean distance of the exploration's perceptions to their best "
              "matching unit. Topographic error: share of perceptions whose two best units are "
              "not neighbours on the torus."),
        Image(_rel(files.png),
              "Left: U-matrix (light: similar neighbours) with the action-links of the unit "
              "with the most links (ringed), coloured by action; "
              f"{figures.WRAP_POLICY}. Right: links per unit; crosses mark units no link points "
              "to (where the original planner's search can dead-end). Every link at once, "
              f"full size: figures/{figures.full_links_path(files.png).name} (and .pdf)."),
    )


def _rbf_section(report: Report, model: Any, sweep: dict[str, Any] | None, fig_dir: Path,
                 run_dir: Path) -> None:
    report.add(Heading("RBF perception predictors"))
    predictor = model.predictor
    if predictor is None:
        report.add(Paragraph("The model was trained without RBF networks (`--no-rbf`); the "
                             "RBF planner cannot run and Figures 6 and 7 were not produced."))
        return
    rows = []
    for r in predictor.report():
        mean_rms = r.get("mean_val_rms", r.get("mean_predictor_val_rms"))
        rows.append((
            str(r["action"]),
            str(r["hidden_units"]),
            f"{r.get('n_train', 'n/a')} / {r.get('n_val', 'n/a')}",
            str(r["stop_iteration"]),
            str(r.get("best_iteration", "n/a")),
            str(r.get("stop_reason", "n/a")),
            _num(r["train_rms"], 4),
            _num(r["val_rms"], 4),
            _num(mean_rms, 4),
        ))
    report.add(Table(
        ("action", "hidden units", "train / val samples", "stop iteration", "kept iteration",
         "stop reason", "train RMS (m)", "val RMS (m)", "mean-predictor val RMS (m)"),
        tuple(rows),
        "RMS over samples and sonars of the kept weights. The mean predictor always answers the "
        "training mean; a network is useful where its validation RMS is below that.",
    ))
    from subsymbolic.report.rbf_figures import plot_curves, plot_sweep

    if sweep is not None:
        out6 = fig_dir / "fig6_rbf_sweep.png"
        plot_sweep(sweep, out6)
        report.figures.append(out6)
        report.add(Image(_rel(out6),
                         "Figure 6: validation RMS error against the number of hidden units, one "
                         "graph per action (from rbf_sweep.csv)."))
    else:
        report.add(Paragraph(
            f"**Figure 6 was not produced:** {run_dir.name}/rbf_sweep.csv is missing. Make it "
            f"with `subsymbolic rbf sweep {run_dir}/model --out {run_dir}/rbf_sweep.png` (the "
            "table is written beside the figure) or `subsymbolic reproduce --out "
            f"{run_dir}` with its default `--sweep`, then write the report again "
            f"(`subsymbolic report {run_dir}`)."
        ))
    out7 = fig_dir / "fig7_rbf_training.png"
    plot_curves(predictor.histories(), out7)
    report.figures.append(out7)
    report.add(Image(_rel(out7),
                     "Figure 7: training and validation RMS error against the delta-rule "
                     "iteration, one graph per action; the kept iteration is marked."))


def _failure_section(report: Report, results: list[dict[str, Any]], planners: Sequence[str],
                     n_tasks: int, fig_dir: Path) -> None:
    table = stats.failure_table(results, planners, n_tasks)
    files = figures.plot_failure_rates(results, planners, n_tasks, fig_dir / "fig8_failure.png")
    report.figures.append(files.png)
    report.add(
        Heading("Table 1 and Figure 8: failure rate"),
        failure_block(table,
              "Failure rate = incomplete runs / runs (failures/runs in brackets), with the 95 % "
              "Wilson score interval; paper: Table 1 (22 runs per cell)."),
        Image(_rel(files.png),
              "Figure 8: failure rate per task and planner; ours solid with 95 % Wilson "
              "intervals, the paper's hatched beside."),
    )


def _actions_section(report: Report, results: list[dict[str, Any]], planners: Sequence[str],
                     n_tasks: int, fig_dir: Path) -> None:
    table = stats.actions_table(results, planners, n_tasks)
    files = figures.plot_mean_actions(results, planners, n_tasks, fig_dir / "fig9_actions.png")
    report.figures.append(files.png)
    report.add(
        Heading("Table 2 and Figure 9: number of actions"),
        actions_block(table,
              "Mean and sample SD (ddof = 1) of the number of motor actions over the complete "
              "runs only, as in the paper's Table 2."),
        Image(_rel(files.png),
              "Figure 9: mean number of actions of the complete runs (error bars: SD); the "
              "paper's Table 2 hatched beside."),
    )


def _tests_section(report: Report, results: list[dict[str, Any]], planners: Sequence[str],
                   n_tasks: int) -> None:
    report.add(Heading("Statistical tests"))
    if len(planners) < 2:
        report.add(Paragraph("Only one planner was run; there is nothing to compare."))
        return
    welch = stats.welch_tests(results, planners, n_tasks)
    alpha = welch[0].alpha if len(welch) else stats.PAPER_ALPHA
    n_sig = sum(1 for r in welch if r.significant)
    n_tested = sum(1 for r in welch if r.significant is not None)
    report.add(
        Paragraph(
            f"**Welch t-tests** on the number of actions of complete runs: {n_sig} of "
            f"{n_tested} testable comparisons differ at p < {alpha:g} (uncorrected). The paper "
            "found no significant difference between the planners (t-test, p = 0.05)."
        ),
        welch_block(welch, alpha),
    )
    fisher = stats.fisher_tests(results, planners, n_tasks)
    n_sig = sum(1 for r in fisher if r.significant)
    n_tested = sum(1 for r in fisher if r.significant is not None)
    report.add(
        Paragraph(
            f"**Fisher exact tests** on the failure counts: {n_sig} of {n_tested} comparisons "
            f"differ at p < {alpha:g} (two-sided, uncorrected). The paper reports failure rates "
            "without a test."
        ),
        fisher_block(fisher, alpha),
    )


def _aliasing_section(report: Report, results: list[dict[str, Any]], planners: Sequence[str],
                      n_tasks: int, far_m: float) -> None:
    table = stats.aliasing_summary(results, far_m, planners, n_tasks)
    n_complete = sum(r.n_complete for r in table)
    report.add(
        Heading("Perceptual aliasing"),
        Paragraph(
            f"**{table.total_far} of {n_complete} complete runs** ended farther than "
            f"{far_m:g} m from the goal position: the robot's perception fell in the goal's map "
            "unit at another place. The paper could judge this only by eye; here the true pose "
            "is known."
        ),
        aliasing_block(table),
    )


def _verdict_section(report: Report, results: list[dict[str, Any]], planners: Sequence[str],
                     n_tasks: int) -> stats.ClaimTable:
    """"Did it reproduce?": one row per claim of the paper, with the verdict the numbers give."""
    claims = stats.claim_table(results, planners, n_tasks)
    testable = [r for r in claims if r.verdict != stats.NOT_TESTABLE]
    holds = [r for r in testable if r.verdict == stats.HOLDS]
    fails = [r for r in testable if r.verdict == stats.DOES_NOT_HOLD]
    partly = len(testable) - len(holds) - len(fails)
    text = (
        f"Of the paper's {len(claims)} claims tested here, **{len(holds)} hold**, "
        f"{partly} hold in only some tasks (or values) and {len(fails)} do not hold"
    )
    untested = len(claims) - len(testable)
    text += f"; {untested} cannot be tested with the planners run." if untested else "."
    report.add(
        Heading("Did it reproduce?"),
        Paragraph(text),
        claims_block(claims,
              "Each claim is tested task by task on our runs and, with the same test, on the "
              "paper's Tables 1 and 2 (failure rates in %, mean actions of complete runs; a "
              "dash: a task without complete runs). A claim the paper makes of every task "
              "holds only if it holds in every task; one it makes of most tasks, in more than "
              "half. 'holds in k of n' gives the tasks (or values) where it does. The verdict "
              "is whatever the numbers say; no default was tuned to the paper."),
    )
    return claims


def _pct(value: float) -> str:
    return "n/a" if math.isnan(value) else f"{100.0 * value:.0f} %"


def _span(values: Sequence[float], fmt: Callable[[float], str], unit: str = "") -> str:
    """``lo–hi`` (or one value) of the finite ``values``, ``unit`` once at the end."""
    finite = [v for v in values if math.isfinite(v)]
    if not finite:
        return "n/a"
    lo, hi = fmt(min(finite)), fmt(max(finite))
    return (lo if lo == hi else f"{lo}–{hi}") + unit


def _share(v: float) -> str:
    return f"{100.0 * v:.0f}"


def _plural(n: int, word: str) -> str:
    return f"{n} {word}" + ("" if n == 1 else "s")


def _diagnostics_prose(table: stats.DiagnosticsTable, time_limit_s: float) -> list[str]:
    """Conclusions drawn from the diagnostics, as sentences (each only where its numbers exist)."""
    rows = {p: table.overall(p) for p in table.planners}
    lines: list[str] = []
    ends = []
    for p, r in rows.items():
        failed = r.runs - r.goal
        if not failed:
            ends.append(f"{p} never failed")
            continue
        part = (f"{p} failed {failed} times: {_plural(r.no_plan, 'no-plan stop')} and "
                f"{_plural(r.timeout, 'time-out')}")
        if r.other_end:
            part += f" and {r.other_end} other"
        if r.no_plan and math.isfinite(r.unmapped_share):
            part += (f" ({r.no_plan_unmapped} of the stops in a unit no exploration perception "
                     "maps to)")
        ends.append(part)
    if ends:
        lines.append("**End reasons.** " + "; ".join(ends) + ".")
    gaps = [f"{p} executed a guessed link in {r.runs_past_gap_guessing} of the "
            f"{r.runs_past_gap} runs that went on past a missing path"
            for p, r in rows.items() if r.runs_past_gap and r.guessed_actions]
    if gaps:
        lines.append("**Guesses.** " + "; ".join(gaps) + " (they timed out, or reached the "
                     "goal after a replan without a known path).")
    budget = [r.budget_actions for r in rows.values()]
    spa = [r.seconds_per_action for r in rows.values()]
    paper_means = [m for t in range(1, table.n_tasks + 1)
                   for m, _ in stats.PAPER_ACTIONS.get(t, {}).values()]
    if any(math.isfinite(v) for v in budget):
        text = (f"**The time budget.** One action costs {_span(spa, lambda v: f'{v:.2f}')} "
                f"simulated seconds, so the {time_limit_s:g} s limit holds about "
                f"{_span(budget, lambda v: f'{v:.0f}')} actions")
        if paper_means:
            finite = [v for v in budget if math.isfinite(v)]
            text += (f"; the paper's complete runs took {min(paper_means):.1f}–"
                     f"{max(paper_means):.1f} actions on average, so a run times out only "
                     f"after {min(finite) / max(paper_means):.1f} times the paper's longest "
                     "mean run")
        lines.append(text + ".")
    rel = [r.link_reliability for r in rows.values()]
    if any(math.isfinite(v) for v in rel):
        guess = [(p, r.guess_reliability) for p, r in rows.items()
                 if r.guessed_actions and math.isfinite(r.guess_reliability)]
        held = _span(rel, _share, " %")
        text = (f"**Links are unreliable.** After an executed action the robot's perception "
                f"fell in the unit the plan's link led to in only {held} of the actions")
        if guess:
            text += " (guessed links: " + ", ".join(f"{p} {_pct(v)}" for p, v in guess) + ")"
        lines.append(text + ": a plan is a guess about the next unit at best, and the robot "
                     "replans after every action.")
    rev = [r.reversal_rate for r in rows.values()]
    if any(math.isfinite(v) for v in rev):
        hi = max(v for v in rev if math.isfinite(v))
        judged = ("more than a random walk's 25 %" if hi > 0.25
                  else "no more than a random walk's 25 %")
        lines.append(f"**The robot oscillates.** {_span(rev, _share, ' %')} of consecutive actions "
                     f"undo the one before (forward/backward, left/right), {judged}: a plan's "
                     "next step often leads back to where the last one started.")
    unm = [r.unmapped_share for r in rows.values()]
    if any(math.isfinite(v) for v in unm):
        lines.append(f"**Unexplored perceptions.** {_span(unm, _share, ' %')} of the "
                     "perceptions fell in units no exploration perception maps to; from such "
                     "a unit no observed link leads on.")
    ali = [r.aliasing_share for r in rows.values()]
    if any(math.isfinite(v) for v in ali):
        lines.append(f"**Aliasing.** {_span(ali, _share, ' %')} of the complete runs ended "
                     "far from the goal pose: the goal's unit is reached at other places too, so "
                     "'complete' overstates success.")
    return lines


def _diagnostics_section(report: Report, results: list[dict[str, Any]],
                         planners: Sequence[str], n_tasks: int, model: Any, far_m: float,
                         time_limit_s: float, fig_dir: Path) -> None:
    """"Why runs fail": the measured mechanisms behind the failure level, per planner and task."""
    from subsymbolic.report.diagnostics import plot_diagnostics

    links = model.links
    mapped = sorted({*links.source.tolist(), *links.target.tolist(), *links.self_unit.tolist()})
    table = stats.diagnostics_table(results, planners, n_tasks, mapped, far_m, time_limit_s)
    files = plot_diagnostics(table, fig_dir / "diagnostics.png")
    report.figures.append(files.png)
    report.add(Heading("Why runs fail"))
    report.add(*(Paragraph(line) for line in _diagnostics_prose(table, time_limit_s)))
    report.add(
        diagnostics_block(table,
              f"Unmapped: perceptions in units no exploration perception maps to. Links held: "
              f"executed actions after which the robot's unit was the one the plan's link led "
              f"to. Reversals: consecutive actions where the second undoes the first. "
              f"Aliased: complete runs ending more than {far_m:g} m from the goal. Budget: the "
              f"time limit in actions. n/a: nothing to count (or a store made before runs "
              f"recorded it)."),
        Image(_rel(files.png),
              "The diagnostic shares per planner over all tasks; dashed: the reversals of a "
              "random walk over the four actions."),
    )


def _study_section(report: Report, root: Path, config: Config) -> None:
    """Hook for ``subsymbolic study`` (issue 9, item 5): what moves the failure level.

    Studies of the same arena found beside the run directory
    (:func:`subsymbolic.experiment.study.find_studies`) add their figure, their sentences on where
    the paper's level is matched and a link to their ``study.html``; without one this adds
    nothing, and the "How to read this" section points to ``subsymbolic study``.
    """
    del config
    # imported here: study_report needs Matplotlib and the study engine, which a report of a run
    # directory without a study never has to load
    from subsymbolic.report.study_report import paper_report_blocks

    report.add(*paper_report_blocks(root))


def _reasons_section(report: Report, results: list[dict[str, Any]], planners: Sequence[str],
                     n_tasks: int) -> None:
    seen = {str(r["reason"]) for r in results}
    known = [r.value for r in EndReason]
    reasons = [x for x in known if x in seen] + sorted(seen - set(known))
    if not reasons:
        reasons = ["goal"]
    rows = []
    totals: dict[str, dict[str, int]] = {p: dict.fromkeys(reasons, 0) for p in planners}
    for t in range(1, n_tasks + 1):
        for p in planners:
            cell = [r for r in results if int(r["task"]) == t and r["planner"] == p]
            counts = [sum(1 for r in cell if r["reason"] == x) for x in reasons]
            for x, c in zip(reasons, counts, strict=True):
                totals[p][x] += c
            rows.append((str(t), p, str(len(cell)), *(str(c) for c in counts),
                         *_guess_cells(cell)))
    for p in planners:
        cell = [r for r in results if r["planner"] == p and 1 <= int(r["task"]) <= n_tasks]
        rows.append(("all", p, str(len(cell)), *(str(totals[p][x]) for x in reasons),
                     *_guess_cells(cell)))
    report.add(
        Heading("Why runs ended"),
        Table(("task", "planner", "runs", *reasons, "guessed actions", "actions on guessing "
               "plans", "plans without a known path", "runs that executed a guess"),
              tuple(rows),
              "goal: the perception reached the goal's map unit (complete); no-plan: the planner "
              "found no path; timeout: the simulated time limit passed. Guessed actions: "
              "executed actions whose own link was a guess (a neighbourhood "
              "path leaving a neighbour of the robot's unit, or a guessed RBF link); actions on "
              "guessing plans: those whose plan used a guess anywhere; plans without a known "
              "path: replans where the observed links held no path between the exact units. "
              "Sums over the runs; n/a: a store made before runs recorded it."),
    )


def _guess_cells(cell: Sequence[Mapping[str, Any]]) -> tuple[str, str, str, str]:
    """The guess counts of a cell of runs: sums, and how many runs executed a guess."""
    guessed = sum(int(r.get("guesses", 0)) for r in cell)
    runs = sum(1 for r in cell if int(r.get("guesses", 0)) > 0)
    if not all("guess_plans" in r for r in cell):
        return str(guessed), "n/a", "n/a", f"{runs} of {len(cell)}"
    on_plans = sum(int(r["guess_plans"]) for r in cell)
    missing = sum(int(r.get("missing_paths", 0)) for r in cell)
    return str(guessed), str(on_plans), str(missing), f"{runs} of {len(cell)}"


def _example_runs(report: Report, results: list[dict[str, Any]], tasks: list[Task],
                  planners: Sequence[str], arena: Any, fig_dir: Path,
                  robot_radius_m: float) -> None:
    runs: list[figures.RunPlot] = []
    captions: list[str] = []
    for task in tasks:
        for p in planners:
            cell = sorted((r for r in results if int(r["task"]) == task.number
                           and r["planner"] == p), key=lambda r: int(r["run"]))
            if not cell:
                continue
            chosen = next((r for r in cell if r["complete"]), cell[0])
            why = "first complete run" if chosen["complete"] else "no run complete: first run"
            runs.append(figures.RunPlot(chosen, task.start, task.goal,
                                        fig_dir / f"run_t{task.number}_{p}.png"))
            captions.append(f"Task {task.number}, {p}, run {chosen['run']} ({why}).")
    # one arena, many runs: drawn on one figure, in the background (figures.plot_runs)
    images = []
    for files, caption in zip(figures.plot_runs(arena, runs, robot_radius_m=robot_radius_m),
                              captions, strict=True):
        report.figures.append(files.png)
        images.append(Image(_rel(files.png), caption))
    report.add(
        Heading("Example trajectories"),
        Paragraph("One run per task and planner: the first complete run (lowest run number), or "
                  "run 1 when no run of that cell was complete."),
    )
    if images:
        report.add(Gallery(tuple(images)))
    else:
        report.add(Paragraph("No runs are stored yet."))


#: ``timings.json`` keys that are not phase durations although they end in ``_s``.
_NOT_PHASES = ("sim_time_s",)
#: The phases in the order they run, with the names the progress bars give them.
_PHASE_NAMES = {"explore_s": "explore", "train_s": "train", "sweep_s": "rbf sweep",
                "experiment_s": "experiment", "report_s": "report"}


def _phase_order(key: str) -> tuple[int, str]:
    order = list(_PHASE_NAMES)
    return (order.index(key), key) if key in order else (len(order), key)


_PHASE_HEADER = ("phase", "wall-clock time")


def _phase_table(timings: Mapping[str, Any], report_now_s: float | None = None) -> Table | None:
    """The phases' seconds in the order they run, and their total (None if none recorded).

    ``report_now_s`` is this write's report phase (drawing, before the files are rendered);
    without it a ``report_s`` recorded by an earlier write is shown.

    Examples
    --------
    >>> _phase_table({"train_s": 2.0, "explore_s": 1.0}, 0.5).rows[-2:]
    (('report', '0.5 s (this write)'), ('total', '3.5 s'))
    """
    phases: list[tuple[str, float, str]] = []
    for key in sorted(timings, key=_phase_order):
        value = timings[key]
        is_number = isinstance(value, int | float) and not isinstance(value, bool)
        if key.endswith("_s") and key not in _NOT_PHASES and is_number:
            if key == "report_s" and report_now_s is not None:
                continue
            note = " (an earlier write)" if key == "report_s" else ""
            phases.append((_PHASE_NAMES.get(key, key[:-2]), float(value), note))
    if report_now_s is not None:
        phases.append(("report", float(report_now_s), " (this write)"))
    if not phases:
        return None
    rows = [(name, _seconds(v) + note) for name, v, note in phases]
    rows.append(("total", _seconds(sum(v for _, v, _ in phases))))
    return Table(_PHASE_HEADER, tuple(rows),
                 "In the order the phases run, the names the progress bars give them.")


def _seconds(value: float) -> str:
    """A duration as seconds (one decimal), with minutes beside it from a minute up.

    Examples
    --------
    >>> _seconds(28.84), _seconds(75.0)
    ('28.8 s', '75.0 s (1:15)')
    """
    if value < 60:
        return f"{value:.1f} s"
    minutes, secs = divmod(round(value), 60)
    hours, minutes = divmod(minutes, 60)
    clock = f"{hours}:{minutes:02d}:{secs:02d}" if hours else f"{minutes}:{secs:02d}"
    return f"{value:.1f} s ({clock})"


def _timings_section(report: Report, timings: dict[str, Any] | None,
                     results: list[dict[str, Any]]) -> None:
    report.add(Heading("Timings"))
    other: list[tuple[str, str]] = []
    if timings is None:
        report.add(Paragraph("No timings.json in the run directory; phase times are unknown."))
    else:
        for key in sorted(timings, key=_phase_order):
            value = timings[key]
            is_number = isinstance(value, int | float) and not isinstance(value, bool)
            if not (key.endswith("_s") and is_number) and value is not None:
                text = f"{value:.6g}" if isinstance(value, float) else str(value)
                other.append((key, text))
        phase_table = _phase_table(timings)
        if phase_table is not None:
            report.add(phase_table)
        if other:
            report.add(Table(("recorded", "value"), tuple(other)))
    sim = [float(r["sim_time_s"]) for r in results if _finite(r.get("sim_time_s"))]
    wall = [float(r["wall_s"]) for r in results if _finite(r.get("wall_s"))]
    lines = []
    if sim and wall and sum(wall) > 0:
        lines.append(
            f"Per run: {sum(sim):.0f} simulated robot-seconds in {sum(wall):.3g} s of run time, "
            f"{sum(sim) / sum(wall):.1f} simulated seconds per wall-clock second of one worker."
        )
    exp_s = None if timings is None else timings.get("experiment_s")
    total_sim = None if timings is None else timings.get("sim_time_s")
    if _finite(exp_s) and _finite(total_sim) and float(exp_s) > 0:
        e, t = float(exp_s), float(total_sim)
        lines.append(
            f"Whole experiment: {t:.0f} simulated robot-seconds in {_duration(e)}, "
            f"{t / e:.1f} simulated seconds per wall-clock second (all workers)."
        )
    if lines:
        report.add(Bullets(tuple(lines)))


def _finite(value: Any) -> TypeGuard[float]:
    """Whether ``value`` is a finite real number (not a bool)."""
    if isinstance(value, bool) or not isinstance(value, int | float):
        return False
    return math.isfinite(float(value))


def _position(name: str, value: float, others: Mapping[str, float], unit: str) -> str:
    """Where ``value`` lies against the others', in words ("between" only when it is)."""
    finite = {k: v for k, v in others.items() if math.isfinite(v)}
    if not math.isfinite(value) or not finite:
        return ""
    lo, hi = min(finite.values()), max(finite.values())
    names = " and ".join(f"{k}'s {v:.1f}{unit}" for k, v in finite.items())
    if len(finite) >= 2 and lo < value < hi:
        where = "lies between"
    elif value <= lo:
        where = "is at or below"
    else:
        where = "is at or above"
    return f"{name}, {value:.1f}{unit}, {where} {names}"


def _pattern_sentence(results: list[dict[str, Any]], planners: Sequence[str],
                      n_tasks: int) -> str:
    """The RBF planner's place among the planners in this run, read off the numbers."""
    if "rbf" not in planners or len(planners) < 2:
        return ""
    fail = stats.failure_table(results, planners, n_tasks)
    acts = stats.actions_table(results, planners, n_tasks)
    rate: dict[str, float] = {}
    mean: dict[str, float] = {}
    for p in planners:
        cells = [r for r in fail if r.planner == p]
        n = sum(r.n for r in cells)
        rate[p] = 100.0 * sum(r.failures for r in cells) / n if n else math.nan
        means = [r.mean for r in acts if r.planner == p and math.isfinite(r.mean)]
        mean[p] = sum(means) / len(means) if means else math.nan
    others_rate = {p: v for p, v in rate.items() if p != "rbf"}
    others_mean = {p: v for p, v in mean.items() if p != "rbf"}
    parts = [x for x in (_position("failure rate", rate["rbf"], others_rate, " %"),
                         _position("mean of task means of actions", mean["rbf"], others_mean,
                                   "")) if x]
    if not parts:
        return ""
    return "In this run the RBF planner's " + "; its ".join(parts) + " (see the Summary)."


def _how_to_read(report: Report, far_m: float, pattern: str = "") -> None:
    report.add(
        Heading("How to read this"),
        Paragraph(
            "The robot explored its arena with random actions; a toroidal self-organising map "
            "clustered the sonar perceptions, and every perception-action-perception triple "
            "became an action-link between two map units. To go from a start to a goal the "
            "planner spreads 'scent' back from the goal's unit along the links and the robot "
            "takes the first action of the best path, then plans again. The original planner "
            "stops when no path exists; the neighbourhood planner widens the start and goal to "
            "grid neighbourhoods; the RBF planner guesses missing links with networks that "
            "predict the previous perception. A run is complete when the robot's perception "
            "falls in the goal's unit, incomplete when it cannot plan or runs out of time."
        ),
        Paragraph(
            "Table 1 / Figure 8 show how often each planner failed (lower is better); the Wilson "
            "intervals show how far our rates could move by chance with this many runs, so a "
            "paper value inside our interval is consistent with ours. Table 2 / Figure 9 show "
            "how many actions the complete runs took (lower is more direct). Our simulated arena, "
            "sonar model and random exploration differ from the paper's Magellan Pro lab, so "
            "compare the pattern rather than the numbers: 'Did it reproduce?' at the top tests "
            "each of the paper's claims on this run and says which hold. "
            + (pattern + " " if pattern else "")
            + "'Why runs fail' shows the measured mechanisms behind the failure level; how the "
            "failure rates depend on the map's size and the exploration's length is measured in "
            "the package's docs/paper-reading.md ('What moves the results'). 'Complete' means "
            "the goal's map "
            f"unit was reached; the aliasing section counts complete runs that ended more than "
            f"{far_m:g} m from the goal, where 'complete' was a perceptual, not a physical, "
            "success."
        ),
    )


def _rel(path: Path) -> str:
    """Path of a figure relative to the run directory (the figures directory's parent)."""
    return f"{path.parent.name}/{path.name}"


def build_report(
    run_dir: str | os.PathLike[str] | RunDirFiles,
    *,
    progress: Callable[[str], None] | None = None,
) -> Report:
    """Read a run directory, draw its figures into ``run_dir/figures`` and return the content.

    ``run_dir`` is a :class:`~subsymbolic.experiment.rundir.RunDirFiles` (or its path): every
    file is read through it. See :func:`write_report` (which also renders and writes the two
    report files).

    Examples
    --------
    >>> # report = build_report("runs/paper"); [b for b in report.blocks][:2]
    """
    with _long_lived_frozen():
        return _build_report(RunDirFiles.of(run_dir), progress)


@contextlib.contextmanager
def _long_lived_frozen() -> Iterator[None]:
    """Keep the garbage collector off the objects that outlive the report while it is built.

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


def _build_report(files: RunDirFiles, progress: Callable[[str], None] | None) -> Report:
    root = files.require_directory()

    def step(name: str) -> None:
        if progress is not None:
            progress(name)

    from subsymbolic.report.arena_plot import keep_rendering, release_writes, writes_held

    step("reading the run directory")
    config = files.read_config()
    tasks = files.read_tasks()
    results = files.read_results(config)
    arena = files.read_arena(config)
    planners = tuple(config.experiment.planners)
    fig_dir = files.figures_dir
    radius = config.robot.radius_m
    title = "Subsymbolic action planning: experiment report"
    # The sections in document order, each built into its own part. The parts are built in
    # another order: the example runs first (the costliest to render; they need nothing but what
    # was read so far), so the renderers (forked processes, see write_report) start at once,
    # then the tables and the other figures while they draw.
    order = ("head", "verdict", "what", "summary", "tasks", "map", "rbf", "failure", "actions",
             "tests", "aliasing", "reasons", "diagnostics", "study", "trajectories", "timings",
             "how")
    parts = {name: Report(title=title) for name in order}
    early = writes_held()  # drawn while the rest is read; written only once all of it is read
    if early:
        step("trajectories")
        _example_runs(parts["trajectories"], results, tasks, planners, arena, fig_dir, radius)
    timings = files.read_timings()
    sweep = files.read_sweep()
    model = files.read_model()
    release_writes()
    n_tasks = len(tasks)
    far_m = config.experiment.far_from_goal_m
    gc.freeze()  # the run's data lives as long as the report: no collection walks it again

    if not early:
        step("trajectories")
        _example_runs(parts["trajectories"], results, tasks, planners, arena, fig_dir, radius)
    # the tables while the example runs are drawn (in the renderers): the figures after them,
    # so that building the figures, which starts each renderer that has finished on the next,
    # comes last
    step("tests")
    parts["head"].add(
        Heading(title, 1),
        Paragraph(
            f"Run directory **{root.resolve().name}**, written by subsymbolic {__version__}. "
            "A reproduction of Pisokas & Nehmzow, 'Subsymbolic Action Planning for Mobile "
            "Robots: Do plans need to be precise?', in a simulated arena. Every number below is "
            "read from the run directory's files; the paper's values are quoted beside ours."
        ),
    )
    _scale_banner(parts["head"], config)
    _verdict_section(parts["verdict"], results, planners, n_tasks)
    keep_rendering()
    _what_was_run(parts["what"], config, model, tasks, results, arena)
    _summary_section(parts["summary"], results, planners, n_tasks)
    _tests_section(parts["tests"], results, planners, n_tasks)
    keep_rendering()
    _aliasing_section(parts["aliasing"], results, planners, n_tasks, far_m)
    _reasons_section(parts["reasons"], results, planners, n_tasks)
    _timings_section(parts["timings"], timings, results)
    _how_to_read(parts["how"], far_m, _pattern_sentence(results, planners, n_tasks))
    step("map")
    _map_section(parts["map"], model, fig_dir)
    step("rbf")
    _rbf_section(parts["rbf"], model, sweep, fig_dir, root)
    step("tasks")
    _tasks_section(parts["tasks"], tasks, arena, fig_dir, radius)
    step("failure rate")
    _failure_section(parts["failure"], results, planners, n_tasks, fig_dir)
    step("actions")
    _actions_section(parts["actions"], results, planners, n_tasks, fig_dir)
    step("diagnostics")
    _diagnostics_section(parts["diagnostics"], results, planners, n_tasks, model, far_m,
                         config.experiment.time_limit_s, fig_dir)
    _study_section(parts["study"], root, config)
    report = Report(title=title)
    for name in order:
        report.blocks.extend(parts[name].blocks)
        report.figures.extend(parts[name].figures)
    return report


def write_report(
    run_dir: str | os.PathLike[str] | RunDirFiles,
    *,
    progress: Callable[[str], None] | None = None,
) -> tuple[Path, Path]:
    """Write ``run_dir/report.md`` and a self-contained ``run_dir/report.html``.

    Reads ``config.toml``, ``model/``, ``tasks.json``, ``results.sqlite`` and, if present,
    ``timings.json`` and ``rbf_sweep.csv``; draws ``figures/`` (tasks, map, Figures 6-9 and one
    example trajectory per task and planner, each as PNG, PDF and CSV); then renders the report
    twice from the same content. All files are written atomically.

    Parameters
    ----------
    run_dir
        A run directory made by ``subsymbolic reproduce`` (or the same files by hand): its
        :class:`~subsymbolic.experiment.rundir.RunDirFiles` or its path.
    progress
        Optional callback told the name of each step as it starts.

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
    import time

    from subsymbolic.report.arena_plot import background_rendering

    files = RunDirFiles.of(run_dir)
    root = files.path
    t0 = time.perf_counter()
    # figures render in forked processes while the next is built; the first ones while the
    # run directory is still being read (held: written only once all of it has been read)
    with background_rendering(hold=True):
        report = build_report(files, progress=progress)
        if progress is not None:
            progress("rendering the figures")
    timings = files.read_timings()
    if timings is not None:  # this write's own report phase, in the timings table
        table = _phase_table(timings, time.perf_counter() - t0)
        report.blocks = [table if isinstance(b, Table) and b.header == _PHASE_HEADER and table
                         else b for b in report.blocks]
    if progress is not None:
        progress("writing the report")
    md = atomic_write_text(files.report_md_path, render_markdown(report))
    page = atomic_write_text(files.report_html_path, render_html(report, root))
    return md, page
