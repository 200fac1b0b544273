"""The experiment report of a run directory, as Markdown and as self-contained HTML.

:func:`write_report` reads only the run directory's files -- ``config.toml``, ``model/``,
``tasks.json``, ``results.sqlite``, and, if present, ``timings.json`` and ``rbf_sweep.csv`` --
draws every figure into ``figures/`` (PNG, PDF and the numbers as CSV) and writes
``report.md`` and ``report.html``. Every number in the report comes from those files; the only
constants are the paper's reference values of :mod:`subsymbolic.experiment.stats`.

The report is first built as a list of blocks (headings, paragraphs, tables, figures); the
Markdown and the HTML are two renderings of the same blocks, so they always say the same. The
HTML embeds every figure as a base64 PNG data URI and needs no other file.
"""

from __future__ import annotations

import base64
import html
import math
import os
from collections.abc import Callable, Mapping, Sequence
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any, TypeGuard

from subsymbolic import __version__
from subsymbolic.actions import ACTION_NAMES
from subsymbolic.config import Config, load_config
from subsymbolic.errors import InputError
from subsymbolic.experiment import stats
from subsymbolic.experiment.tasks import Task
from subsymbolic.io import atomic_write_text, load_json
from subsymbolic.report import figures

__all__ = ["REPORT_FILES", "build_report", "render_html", "render_markdown", "write_report"]

#: Files of a run directory the report reads (``timings.json`` and ``rbf_sweep.csv`` optional).
REPORT_FILES: tuple[str, ...] = (
    "config.toml",
    "model",
    "tasks.json",
    "results.sqlite",
    "timings.json",
    "rbf_sweep.csv",
)

#: Why a run can end, in table order (``subsymbolic.agent.REASONS``).
REASON_ORDER: tuple[str, ...] = ("goal", "no-plan", "timeout", "max-actions")


# ------------------------------------------------------------------------------ report blocks


@dataclass(frozen=True)
class Heading:
    """A section heading (level 1 is the title)."""

    text: str
    level: int = 2


@dataclass(frozen=True)
class Paragraph:
    """Plain text; ``**bold**`` is the only markup, rendered in both formats."""

    text: str


@dataclass(frozen=True)
class Bullets:
    """A bulleted list of plain-text items."""

    items: tuple[str, ...]


@dataclass(frozen=True)
class Table:
    """A table of text cells, with an optional caption below it."""

    header: tuple[str, ...]
    rows: tuple[tuple[str, ...], ...]
    caption: str = ""


@dataclass(frozen=True)
class Image:
    """A figure: a PNG file (relative to the report's directory) and its caption."""

    path: str
    caption: str


@dataclass(frozen=True)
class Gallery:
    """Several small figures side by side."""

    images: tuple[Image, ...]


Block = Heading | Paragraph | Bullets | Table | Image | Gallery


@dataclass
class Report:
    """The report's content, in order, plus the facts the CLI may print."""

    title: str
    blocks: list[Block] = field(default_factory=list)
    figures: list[Path] = field(default_factory=list)

    def add(self, *blocks: Block) -> None:
        """Append blocks."""
        self.blocks.extend(blocks)


# ----------------------------------------------------------------------------- formatting


def _num(value: Any, digits: int = 1) -> str:
    """A number for a table cell; ``n/a`` for None / NaN."""
    if value is None:
        return "n/a"
    v = float(value)
    if math.isnan(v):
        return "n/a"
    return f"{v:.{digits}f}"


def _p(value: float) -> str:
    if math.isnan(value):
        return "n/a"
    return f"{value:.3g}" if value >= 1e-3 else f"{value:.1e}"


def _sig(value: bool | None) -> str:
    return "n/a" if value is None else ("yes" if value else "no")


def _pose(pose: Sequence[float]) -> str:
    return f"({pose[0]:.2f} m, {pose[1]:.2f} m, {math.degrees(pose[2]):.0f}°)"


def _duration(seconds: float) -> str:
    if seconds < 120:
        return f"{seconds:.1f} s"
    if seconds < 7200:
        return f"{seconds / 60:.1f} min"
    return f"{seconds / 3600:.2f} h"


# ------------------------------------------------------------------------------ reading files


def _require(path: Path, what: str, hint: str, *, directory: bool = False) -> Path:
    ok = path.is_dir() if directory else path.is_file()
    if not ok:
        raise InputError(f"{what} not found ({hint})", path)
    return path


def _load_tasks(path: Path) -> list[Task]:
    data = load_json(path)
    if not isinstance(data, list) or not data:
        raise InputError("tasks file must be a non-empty JSON list of tasks", path)
    tasks = []
    for i, item in enumerate(data):
        if not isinstance(item, Mapping):
            raise InputError(f"task entry {i} is not a JSON object", path)
        try:
            task = Task.from_dict(dict(item))
        except (TypeError, KeyError, ValueError, IndexError) as e:
            raise InputError(f"malformed task entry {i} ({type(e).__name__}: {e})", path) from None
        if not all(math.isfinite(v) for v in (*task.start, *task.goal)):
            raise InputError(f"task entry {i} has a pose that is not finite", path)
        tasks.append(task)
    numbers = sorted(t.number for t in tasks)
    if numbers != list(range(1, len(tasks) + 1)):
        raise InputError(f"tasks must be numbered 1..{len(tasks)}, got {numbers}", path)
    return sorted(tasks, key=lambda t: t.number)


def _load_results(path: Path, config: Config) -> list[dict[str, Any]]:
    from subsymbolic.experiment.store import ResultsStore

    _require(path, "results store", "run `subsymbolic experiment` on this directory first")
    # read-only, so that a report never creates, converts or locks the store
    with ResultsStore.open_readonly(path) as store:
        if store.fingerprint != config.fingerprint():
            raise InputError(
                f"results store belongs to another configuration (fingerprint {store.fingerprint}"
                f", config.toml gives {config.fingerprint()})",
                path,
            )
        return store.results()


def _load_timings(path: Path) -> dict[str, Any] | None:
    if not path.exists():
        return None
    data = load_json(path)
    if not isinstance(data, dict):
        raise InputError("timings must be a JSON object", path)
    return data


def _load_model(path: Path) -> Any:
    from subsymbolic.model import Model

    _require(path, "model directory", "run `subsymbolic experiment` on this directory first",
             directory=True)
    try:
        return Model.load(path)
    except InputError:
        raise
    except (ValueError, KeyError, TypeError, OSError) as e:
        raise InputError(f"cannot load the model ({type(e).__name__}: {e})", path) from None


#: Columns of ``rbf_sweep.csv`` the report needs (written by ``subsymbolic rbf sweep``).
SWEEP_COLUMNS: tuple[str, ...] = ("action", "n_hidden", "val_rms")
_SWEEP_INT = ("action", "n_hidden", "n_train", "n_val", "iterations", "best_iteration")
_SWEEP_FLOAT = ("val_rms", "train_rms", "mean_val_rms")
_TRUE = ("true", "1", "yes")
_FALSE = ("false", "0", "no", "")


def _load_sweep(path: Path) -> dict[str, Any] | None:
    """Read ``rbf_sweep.csv`` back into the column table :func:`plot_sweep` takes."""
    import csv

    import numpy as np

    if not path.exists():
        return None
    if not path.is_file():
        raise InputError("not a regular file", path)
    try:
        with open(path, newline="", encoding="utf-8") as fh:
            rows = list(csv.DictReader(fh))
    except (OSError, UnicodeDecodeError, csv.Error) as e:
        raise InputError(f"cannot read the RBF sweep table ({e})", path) from None
    if not rows:
        raise InputError("the RBF sweep table has no rows", path)
    missing = [c for c in SWEEP_COLUMNS if c not in rows[0]]
    if missing:
        raise InputError(f"the RBF sweep table lacks column(s) {', '.join(missing)}", path)
    table: dict[str, Any] = {}
    for name in rows[0]:
        cells = [(r.get(name) or "").strip() for r in rows]
        try:
            if name in _SWEEP_INT:
                table[name] = np.array([int(float(c)) for c in cells], dtype=np.int64)
            elif name in _SWEEP_FLOAT:
                table[name] = np.array([float(c) if c else math.nan for c in cells])
            elif name == "skipped":
                if any(c.lower() not in _TRUE + _FALSE for c in cells):
                    raise ValueError("'skipped' must be true or false")
                table[name] = np.array([c.lower() in _TRUE for c in cells], dtype=bool)
            else:
                table[name] = np.array(cells)
        except ValueError as e:
            raise InputError(f"bad value in column {name!r} of the RBF sweep table ({e})",
                             path) from None
    if np.any((table["action"] < 0) | (table["action"] >= len(ACTION_NAMES))):
        raise InputError(f"column 'action' must hold ids 0..{len(ACTION_NAMES) - 1}", path)
    return table


# ------------------------------------------------------------------------------ the content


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
    ]
    report.add(Heading("What was run"), Table(("item", "value"), tuple(rows)))
    if len(results) < expected:
        report.add(Paragraph(
            f"**Incomplete experiment:** {expected - len(results)} of {expected} runs are not in "
            "the results store yet; the tables below cover the stored runs only."
        ))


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
              "Left: U-matrix (light: similar neighbours) with every action-link as an arrow, "
              f"coloured by action; {figures.WRAP_POLICY}. Right: links per unit; crosses mark "
              "units no link points to (where the original planner's search can dead-end)."),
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
    by_cell = {(r.task, r.planner): r for r in table}
    header = ["task"]
    for p in planners:
        header += [f"{p} (%)", "95 % CI (%)", "paper (%)"]
    rows = []
    for t in range(1, n_tasks + 1):
        line = [str(t)]
        for p in planners:
            r = by_cell[(t, p)]
            line += [
                f"{_num(r.rate_pct)} ({r.failures}/{r.n})",
                f"{_num(r.ci_low_pct)}–{_num(r.ci_high_pct)}" if r.n else "n/a",
                _num(r.paper_pct, 0),
            ]
        rows.append(tuple(line))
    files = figures.plot_failure_rates(results, planners, n_tasks, fig_dir / "fig8_failure.png")
    report.figures.append(files.png)
    report.add(
        Heading("Table 1 and Figure 8: failure rate"),
        Table(tuple(header), tuple(rows),
              "Failure rate = incomplete runs / runs (failures/runs in brackets), with the 95 % "
              "Wilson score interval; paper: Table 1 (22 runs per cell)."),
        Image(_rel(files.png),
              "Figure 8: failure rate per task and planner; ours solid with 95 % Wilson "
              "intervals, the paper's hatched beside."),
    )


def _actions_section(report: Report, results: list[dict[str, Any]], planners: Sequence[str],
                     n_tasks: int, fig_dir: Path) -> None:
    table = stats.actions_table(results, planners, n_tasks)
    by_cell = {(r.task, r.planner): r for r in table}
    header = ["task", "statistic"]
    for p in planners:
        header += [p, "paper"]
    rows = []
    for t in range(1, n_tasks + 1):
        cells = [by_cell[(t, p)] for p in planners]
        mean = [str(t), "mean"]
        sd = ["", "SD"]
        n = ["", "complete runs"]
        for r in cells:
            mean += [_num(r.mean), _num(r.paper_mean)]
            sd += [_num(r.sd), _num(r.paper_sd)]
            n += [str(r.n_complete), ""]
        rows += [tuple(mean), tuple(sd), tuple(n)]
    files = figures.plot_mean_actions(results, planners, n_tasks, fig_dir / "fig9_actions.png")
    report.figures.append(files.png)
    report.add(
        Heading("Table 2 and Figure 9: number of actions"),
        Table(tuple(header), tuple(rows),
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
    rows = tuple(
        (str(r.task), r.planner_a, r.planner_b, str(r.n_a), str(r.n_b), _num(r.mean_a),
         _num(r.mean_b), _num(r.statistic, 2), _p(r.p_value), _sig(r.significant))
        for r in welch
    )
    n_sig = sum(1 for r in welch if r.significant)
    n_tested = sum(1 for r in welch if r.significant is not None)
    report.add(
        Paragraph(
            f"**Welch t-tests** on the number of actions of complete runs: {n_sig} of "
            f"{n_tested} testable comparisons differ at p < {alpha:g} (uncorrected). The paper "
            "found no significant difference between the planners (t-test, p = 0.05)."
        ),
        Table(("task", "A", "B", "n A", "n B", "mean A", "mean B", "t", "p",
               f"significant at {alpha:g}"), rows),
    )
    fisher = stats.fisher_tests(results, planners, n_tasks)
    rows2 = tuple(
        (str(r.task), r.planner_a, r.planner_b, f"{r.failures_a}/{r.n_a}",
         f"{r.failures_b}/{r.n_b}", _num(r.odds_ratio, 2), _p(r.p_value), _sig(r.significant))
        for r in fisher
    )
    n_sig = sum(1 for r in fisher if r.significant)
    n_tested = sum(1 for r in fisher if r.significant is not None)
    report.add(
        Paragraph(
            f"**Fisher exact tests** on the failure counts: {n_sig} of {n_tested} comparisons "
            f"differ at p < {alpha:g} (two-sided, uncorrected). The paper reports failure rates "
            "without a test."
        ),
        Table(("task", "A", "B", "failed A", "failed B", "odds ratio", "p",
               f"significant at {alpha:g}"), rows2),
    )


def _aliasing_section(report: Report, results: list[dict[str, Any]], planners: Sequence[str],
                      n_tasks: int, far_m: float) -> None:
    table = stats.aliasing_summary(results, far_m, planners, n_tasks)
    n_complete = sum(r.n_complete for r in table)
    rows = tuple(
        (str(r.task), r.planner, str(r.n_complete), str(r.n_far), _num(100 * r.fraction),
         _num(r.max_distance_m, 2), _run_list(r.far_runs))
        for r in table
    )
    report.add(
        Heading("Perceptual aliasing"),
        Paragraph(
            f"**{table.total_far} of {n_complete} complete runs** ended farther than "
            f"{far_m:g} m from the goal position: the robot's perception fell in the goal's map "
            "unit at another place. The paper could judge this only by eye; here the true pose "
            "is known."
        ),
        Table(("task", "planner", "complete", "far", "far (%)", "largest distance (m)",
               "far runs"), rows),
    )


def _run_list(keys: Sequence[str], limit: int = 6) -> str:
    if not keys:
        return "–"
    shown = ", ".join(keys[:limit])
    return shown if len(keys) <= limit else f"{shown}, … (+{len(keys) - limit} more)"


def _reasons_section(report: Report, results: list[dict[str, Any]], planners: Sequence[str],
                     n_tasks: int) -> None:
    seen = {str(r["reason"]) for r in results}
    reasons = [x for x in REASON_ORDER if x in seen] + sorted(seen - set(REASON_ORDER))
    if not reasons:
        reasons = ["goal"]
    rows = []
    totals: dict[str, dict[str, int]] = {p: dict.fromkeys(reasons, 0) for p in planners}
    guesses: dict[tuple[int, str], list[int]] = {}
    for t in range(1, n_tasks + 1):
        for p in planners:
            cell = [r for r in results if int(r["task"]) == t and r["planner"] == p]
            counts = [sum(1 for r in cell if r["reason"] == x) for x in reasons]
            for x, c in zip(reasons, counts, strict=True):
                totals[p][x] += c
            g = [int(r.get("guesses", 0)) for r in cell]
            guesses[(t, p)] = g
            mean_g = _num(sum(g) / len(g)) if g else "n/a"
            rows.append((str(t), p, str(len(cell)), *(str(c) for c in counts), mean_g))
    for p in planners:
        cell = [r for r in results if r["planner"] == p and 1 <= int(r["task"]) <= n_tasks]
        g = [int(r.get("guesses", 0)) for r in cell]
        rows.append(("all", p, str(len(cell)), *(str(totals[p][x]) for x in reasons),
                     _num(sum(g) / len(g)) if g else "n/a"))
    report.add(
        Heading("Why runs ended"),
        Table(("task", "planner", "runs", *reasons, "mean guessed actions"), tuple(rows),
              "goal: the perception reached the goal's map unit (complete); no-plan: the planner "
              "found no path; timeout: the simulated time limit passed"
              + ("; max-actions: the action cap was reached" if "max-actions" in reasons else "")
              + ". Guessed actions: first actions taken from a neighbourhood path or a guessed "
              "RBF link."),
    )


def _example_runs(report: Report, results: list[dict[str, Any]], tasks: list[Task],
                  planners: Sequence[str], arena: Any, fig_dir: Path,
                  robot_radius_m: float) -> None:
    images = []
    for task in tasks:
        for p in planners:
            cell = sorted((r for r in results if int(r["task"]) == task.number
                           and r["planner"] == p), key=lambda r: int(r["run"]))
            if not cell:
                continue
            chosen = next((r for r in cell if r["complete"]), cell[0])
            why = "first complete run" if chosen["complete"] else "no run complete: first run"
            out = fig_dir / f"run_t{task.number}_{p}.png"
            files = figures.plot_run(arena, chosen, task.start, task.goal, out,
                                     robot_radius_m=robot_radius_m)
            report.figures.append(files.png)
            images.append(Image(_rel(files.png),
                                f"Task {task.number}, {p}, run {chosen['run']} ({why})."))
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


def _timings_section(report: Report, timings: dict[str, Any] | None,
                     results: list[dict[str, Any]]) -> None:
    report.add(Heading("Timings"))
    rows: list[tuple[str, str]] = []
    other: list[tuple[str, str]] = []
    if timings is None:
        report.add(Paragraph("No timings.json in the run directory; phase times are unknown."))
    else:
        for key in sorted(timings):
            value = timings[key]
            is_number = isinstance(value, int | float) and not isinstance(value, bool)
            if key.endswith("_s") and key not in _NOT_PHASES and is_number:
                rows.append((key[:-2], _duration(float(value))))
            elif value is not None and key not in _NOT_PHASES:
                text = f"{value:.6g}" if isinstance(value, float) else str(value)
                other.append((key, text))
        if rows:
            report.add(Table(("phase", "wall-clock time"), tuple(rows)))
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


def _how_to_read(report: Report, far_m: float) -> None:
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
            "expect the pattern (original fails most; neighbourhood fails least but takes more "
            "actions; RBF in between), not the same numbers; how the failure rates depend on "
            "the map's size and the exploration's length is measured in the package's "
            "docs/paper-reading.md ('What moves the results'). 'Complete' means the goal's map "
            f"unit was reached; the aliasing section counts complete runs that ended more than "
            f"{far_m:g} m from the goal, where 'complete' was a perceptual, not a physical, "
            "success."
        ),
    )


def _rel(path: Path) -> str:
    """Path of a figure relative to the run directory (the figures directory's parent)."""
    return f"{path.parent.name}/{path.name}"


def build_report(
    run_dir: str | os.PathLike[str], *, progress: Callable[[str], None] | None = None
) -> Report:
    """Read a run directory, draw its figures into ``run_dir/figures`` and return the content.

    See :func:`write_report` (which also renders and writes the two report files).

    Examples
    --------
    >>> # report = build_report("runs/paper"); [b for b in report.blocks][:2]
    """
    root = Path(run_dir)
    if not root.is_dir():
        raise InputError("run directory not found", root)

    def step(name: str) -> None:
        if progress is not None:
            progress(name)

    step("reading the run directory")
    config = load_config(_require(root / "config.toml", "configuration",
                                  "not a run directory? make one with `subsymbolic reproduce`"))
    tasks = _load_tasks(_require(root / "tasks.json", "tasks file",
                                 "run `subsymbolic experiment` on this directory first"))
    results = _load_results(root / "results.sqlite", config)
    timings = _load_timings(root / "timings.json")
    sweep = _load_sweep(root / "rbf_sweep.csv")
    model = _load_model(root / "model")
    from subsymbolic.world import load_arena

    copied = root / "arena.toml"  # the run directory's own copy (see subsymbolic.pipeline)
    arena = load_arena(copied if copied.exists() else config.arena)
    planners = tuple(config.experiment.planners)
    n_tasks = len(tasks)
    fig_dir = root / "figures"
    radius = config.robot.radius_m
    far_m = config.experiment.far_from_goal_m

    report = Report(title="Subsymbolic action planning: experiment report")
    report.add(
        Heading(report.title, 1),
        Paragraph(
            f"Run directory **{root.resolve().name}**, written by subsymbolic {__version__}. "
            "A reproduction of Pisokas & Nehmzow, 'Subsymbolic Action Planning for Mobile "
            "Robots: Do plans need to be precise?', in a simulated arena. Every number below is "
            "read from the run directory's files; the paper's values are quoted beside ours."
        ),
    )
    _what_was_run(report, config, model, tasks, results, arena)
    _summary_section(report, results, planners, n_tasks)
    step("tasks")
    _tasks_section(report, tasks, arena, fig_dir, radius)
    step("map")
    _map_section(report, model, fig_dir)
    step("rbf")
    _rbf_section(report, model, sweep, fig_dir, root)
    step("failure rate")
    _failure_section(report, results, planners, n_tasks, fig_dir)
    step("actions")
    _actions_section(report, results, planners, n_tasks, fig_dir)
    step("tests")
    _tests_section(report, results, planners, n_tasks)
    _aliasing_section(report, results, planners, n_tasks, far_m)
    _reasons_section(report, results, planners, n_tasks)
    step("trajectories")
    _example_runs(report, results, tasks, planners, arena, fig_dir, radius)
    _timings_section(report, timings, results)
    _how_to_read(report, far_m)
    return report


# ------------------------------------------------------------------------------ rendering


def _md_inline(text: str) -> str:
    return text.replace("|", "\\|")


def render_markdown(report: Report) -> str:
    """The report as Markdown (figures as relative image links).

    Examples
    --------
    >>> r = Report("T", [Heading("T", 1), Table(("a", "b"), (("1", "2"),))])
    >>> print(render_markdown(r))
    # T
    <BLANKLINE>
    | a | b |
    |---|---|
    | 1 | 2 |
    <BLANKLINE>
    """
    out: list[str] = []
    for block in report.blocks:
        if isinstance(block, Heading):
            out.append(f"{'#' * block.level} {block.text}\n")
        elif isinstance(block, Paragraph):
            out.append(block.text + "\n")
        elif isinstance(block, Bullets):
            out.append("\n".join(f"- {item}" for item in block.items) + "\n")
        elif isinstance(block, Table):
            lines = ["| " + " | ".join(_md_inline(h) for h in block.header) + " |",
                     "|" + "|".join("---" for _ in block.header) + "|"]
            lines += ["| " + " | ".join(_md_inline(c) for c in row) + " |" for row in block.rows]
            text = "\n".join(lines) + "\n"
            if block.caption:
                text += f"\n*{block.caption}*\n"
            out.append(text)
        elif isinstance(block, Image):
            out.append(f"![{block.caption}]({block.path})\n\n*{block.caption}*\n")
        elif isinstance(block, Gallery):
            out.append("\n".join(f"![{im.caption}]({im.path})" for im in block.images) + "\n")
    return "\n".join(out)


_CSS = """
body { font-family: -apple-system, 'Segoe UI', Helvetica, Arial, sans-serif; max-width: 1100px;
       margin: 2em auto; padding: 0 1em; color: #222; line-height: 1.45; }
h1 { border-bottom: 2px solid #444; padding-bottom: .2em; }
h2 { border-bottom: 1px solid #bbb; padding-bottom: .15em; margin-top: 2em; }
table { border-collapse: collapse; margin: .8em 0; font-size: .9em; }
th, td { border: 1px solid #ccc; padding: .25em .6em; text-align: right; }
th { background: #f0f0f0; }
td:first-child, th:first-child { text-align: left; }
caption { caption-side: bottom; text-align: left; font-size: .85em; color: #555;
          padding-top: .3em; }
figure { margin: 1em 0; }
figure img { max-width: 100%; border: 1px solid #ddd; }
figcaption { font-size: .85em; color: #555; }
.gallery { display: grid; grid-template-columns: repeat(auto-fill, minmax(320px, 1fr));
           gap: .8em; }
"""


def _html_inline(text: str) -> str:
    parts = html.escape(text).split("**")
    return "".join(f"<strong>{p}</strong>" if i % 2 else p for i, p in enumerate(parts))


def _data_uri(path: Path) -> str:
    try:
        data = path.read_bytes()
    except OSError as e:
        raise InputError(f"cannot read figure ({e})", path) from None
    return "data:image/png;base64," + base64.b64encode(data).decode("ascii")


def render_html(report: Report, base: str | os.PathLike[str]) -> str:
    """The report as one self-contained HTML page; figures (paths relative to ``base``) are
    embedded as base64 PNG data URIs.

    Examples
    --------
    >>> r = Report("T", [Heading("T", 1), Paragraph("a **b** <c>")])
    >>> "<strong>b</strong> &lt;c&gt;" in render_html(r, ".")
    True
    """
    root = Path(base)
    body: list[str] = []

    def figure(im: Image) -> str:
        return (f'<figure><img src="{_data_uri(root / im.path)}" alt="{html.escape(im.caption)}">'
                f"<figcaption>{_html_inline(im.caption)}</figcaption></figure>")

    for block in report.blocks:
        if isinstance(block, Heading):
            body.append(f"<h{block.level}>{_html_inline(block.text)}</h{block.level}>")
        elif isinstance(block, Paragraph):
            body.append(f"<p>{_html_inline(block.text)}</p>")
        elif isinstance(block, Bullets):
            items = "".join(f"<li>{_html_inline(i)}</li>" for i in block.items)
            body.append(f"<ul>{items}</ul>")
        elif isinstance(block, Table):
            head = "".join(f"<th>{_html_inline(h)}</th>" for h in block.header)
            rows = "".join(
                "<tr>" + "".join(f"<td>{_html_inline(c)}</td>" for c in row) + "</tr>"
                for row in block.rows
            )
            caption = f"<caption>{_html_inline(block.caption)}</caption>" if block.caption else ""
            body.append(f"<table>{caption}<thead><tr>{head}</tr></thead><tbody>{rows}</tbody>"
                        "</table>")
        elif isinstance(block, Image):
            body.append(figure(block))
        elif isinstance(block, Gallery):
            body.append('<div class="gallery">' + "".join(figure(im) for im in block.images)
                        + "</div>")
    return (
        "<!DOCTYPE html>\n<html lang=\"en\">\n<head>\n<meta charset=\"utf-8\">\n"
        f"<title>{html.escape(report.title)}</title>\n<style>{_CSS}</style>\n</head>\n<body>\n"
        + "\n".join(body)
        + "\n</body>\n</html>\n"
    )


def write_report(
    run_dir: str | os.PathLike[str], *, progress: Callable[[str], None] | None = None
) -> tuple[Path, Path]:
    """Write ``run_dir/report.md`` and a self-contained ``run_dir/report.html``.

    Reads ``config.toml``, ``model/``, ``tasks.json``, ``results.sqlite`` and, if present,
    ``timings.json`` and ``rbf_sweep.csv``; draws ``figures/`` (tasks, map, Figures 6-9 and one
    example trajectory per task and planner, each as PNG, PDF and CSV); then renders the report
    twice from the same content. All files are written atomically.

    Parameters
    ----------
    run_dir
        A run directory made by ``subsymbolic reproduce`` (or the same files by hand).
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
    root = Path(run_dir)
    report = build_report(root, progress=progress)
    if progress is not None:
        progress("writing the report")
    md = atomic_write_text(root / "report.md", render_markdown(report))
    page = atomic_write_text(root / "report.html", render_html(report, root))
    return md, page
