"""The files of a sensitivity study: ``study.csv``, ``study.md``, ``study.html`` and its figure.

:func:`write_study_report` reads only the study directory (``study.json`` and each cell's
``results.sqlite``, through :class:`~subsymbolic.studies.study.Study`) and writes:

* ``study.csv`` -- one row per condition, seed and planner (:meth:`Study.results`): the varied
  settings, ``n`` runs, failures, failure rate, end reasons, mean and SD of the actions of the
  complete runs, and the cell's run directory.
* ``figures/study.png`` (PDF and CSV beside it) -- failure rate and mean actions against the
  varied settings, one column per planner: the mean over seeds with its 95 % interval, each seed
  as a faint dot, and the paper's level (pooled over its five tasks) as a grey band.
* ``study.md`` and a self-contained ``study.html`` -- the design, a generated sentence on where
  the paper's level is matched, the figure, the paper's claims judged in each condition by the
  claim engine (:func:`study_claims`, under both readings of success, the engine's rule under
  each table) and the table of means (two renderings of the same blocks, as for the run
  report).

"Matched" means the paper's pooled value lies inside our 95 % interval of the mean over seeds
(see :func:`~subsymbolic.experiment.summary.summarise`).
"""

from __future__ import annotations

import math
import os
from collections.abc import Mapping, Sequence
from dataclasses import dataclass
from pathlib import Path
from typing import Any, NamedTuple, Protocol

from subsymbolic.config import Config
from subsymbolic.errors import InputError
from subsymbolic.experiment.claims import ClaimTable, claim_table
from subsymbolic.experiment.study_files import StudyFiles, find_studies
from subsymbolic.experiment.success import readings
from subsymbolic.experiment.summary import PaperLevel, paper_levels, summarise
from subsymbolic.fmt import num as _num
from subsymbolic.io import (
    atomic_write_csv,
    atomic_write_json,
    atomic_write_text,
    csv_text,
    load_json,
)
from subsymbolic.report.blocks import Block, Bullets, Heading, Image, Paragraph, Report
from subsymbolic.report.render import render_html, render_markdown
from subsymbolic.report.saver import save_figure
from subsymbolic.report.sections.front import scale_banner
from subsymbolic.report.tables import Table

__all__ = [
    "StudyReportFiles",
    "StudyView",
    "match_sentences",
    "paper_report_blocks",
    "plot_study",
    "write_study_csv",
    "write_study_report",
]

class StudyView(Protocol):
    """What the study pages read of a study (:class:`subsymbolic.studies.study.Study` is one)."""

    path: Path
    base_config: Config
    conditions: tuple[Any, ...]
    seeds: tuple[int, ...]
    cells: list[Any]

    def done(self) -> set[str]: ...

    def results(self) -> list[dict[str, Any]]: ...

    def runs(self) -> dict[int, list[dict[str, Any]]]: ...


#: Colours of the series (combinations of the factors other than the x-axis's).
SERIES_COLOURS = ("#1f77b4", "#d62728", "#2ca02c", "#9467bd", "#ff7f0e", "#8c564b",
                  "#e377c2", "#17becf", "#bcbd22", "#7f7f7f")


class StudyReportFiles(NamedTuple):
    """The files :func:`write_study_report` wrote, and its two sentences on where the paper's
    level is matched (:func:`match_sentences`)."""

    csv: Path
    markdown: Path
    html: Path
    figure: Path
    sentences: tuple[str, str]


def write_study_csv(records: Sequence[Mapping[str, Any]], path: str | os.PathLike[str]) -> Path:
    """Write :meth:`Study.results` records as CSV (NaN and None as empty cells), atomically.

    Examples
    --------
    >>> import tempfile
    >>> p = write_study_csv([{"a": 1, "b": float("nan")}], Path(tempfile.mkdtemp()) / "s.csv")
    >>> p.read_text()
    'a,b\\n1,\\n'
    """
    header = list(records[0]) if records else ["condition", "seed", "planner", "n"]
    return atomic_write_csv(path, header, [[r[k] for k in header] for r in records])


# ----------------------------------------------------------------------------------- layout


@dataclass(frozen=True)
class _Layout:
    """Where each condition goes in the figure: x position and series."""

    x_label: str
    x_levels: tuple[str, ...]
    series: tuple[str, ...]
    place: dict[int, tuple[int, int]]  # condition index (from 1) -> (x index, series index)


def _layout(study: StudyView) -> _Layout:
    conds = study.conditions
    factors = [f for f, _ in conds[0].levels]
    same_factors = all([f for f, _ in c.levels] == factors for c in conds)
    if not factors or not same_factors:
        names = tuple(c.name for c in conds)
        return _Layout("condition", names, ("",), {i + 1: (i, 0) for i in range(len(conds))})
    x_levels: list[str] = []
    series: list[str] = []
    place = {}
    for i, c in enumerate(conds):
        x = c.levels[0][1]
        s = "; ".join(f"{f} = {v}" for f, v in c.levels[1:])
        if x not in x_levels:
            x_levels.append(x)
        if s not in series:
            series.append(s)
        place[i + 1] = (x_levels.index(x), series.index(s))
    return _Layout(factors[0], tuple(x_levels), tuple(series), place)


# ----------------------------------------------------------------------------------- figure


def plot_study(
    study: StudyView, summary: Sequence[Mapping[str, Any]], out: str | os.PathLike[str]
) -> tuple[Path, Path, Path]:
    """Failure rate and mean actions against the varied settings, one column per planner.

    Rows: failure rate (%) and mean actions of complete runs. Each point is the mean over seeds
    with its 95 % interval (:func:`~subsymbolic.experiment.summary.summarise`); faint dots are the
    single seeds; the grey band is the paper's level pooled over its five tasks with its 95 %
    interval, the dashed line its value. The x-axis is the first varied setting; the other
    settings' combinations are the coloured series. A CSV of every plotted number is written
    beside the PNG (and a PDF).

    Returns
    -------
    tuple of Path
        ``(png, pdf, csv)``.
    """
    layout = _layout(study)
    planners = list(dict.fromkeys(str(r["planner"]) for r in summary)) or list(
        study.base_config.experiment.planners
    )
    paper = paper_levels()
    n_seeds = len(study.seeds)
    from matplotlib.figure import Figure  # only a study's page draws: not at every start

    fig = Figure(figsize=(max(7.5, 3.6 * len(planners)), 6.6), layout="constrained")
    axes = fig.subplots(2, len(planners), squeeze=False, sharex=True)
    n_series = len(layout.series)
    width = min(0.5, 0.12 * n_series)
    offsets = [(j - (n_series - 1) / 2) * (width / max(1, n_series - 1)) if n_series > 1 else 0.0
               for j in range(n_series)]
    rows_csv: list[list[Any]] = []
    handles: dict[str, Any] = {}
    for col, planner in enumerate(planners):
        mine = [r for r in summary if r["planner"] == planner]
        for row, (mean_key, low_key, high_key, seeds_key) in enumerate(
            (("rate_mean_pct", "rate_low_pct", "rate_high_pct", "rate_by_seed"),
             ("actions_mean", "actions_low", "actions_high", "actions_by_seed"))
        ):
            ax = axes[row][col]
            level = paper.get(planner)
            if level is not None:
                value, lo, hi = (
                    (level.rate_pct, level.rate_low_pct, level.rate_high_pct)
                    if row == 0
                    else (level.actions_mean, level.actions_low, level.actions_high)
                )
                band = ax.axhspan(lo, hi, color="0.55", alpha=0.2, lw=0)
                ax.axhline(value, color="0.35", ls="--", lw=1.0)
                handles.setdefault("paper (pooled over its 5 tasks, 95 % interval)", band)
            for j, name in enumerate(layout.series):
                pts = sorted(
                    (layout.place[int(r["condition_index"])][0], r)
                    for r in mine
                    if layout.place[int(r["condition_index"])][1] == j
                )
                if not pts:
                    continue
                colour = SERIES_COLOURS[j % len(SERIES_COLOURS)]
                xs = [x + offsets[j] for x, _ in pts]
                ys = [float(r[mean_key]) for _, r in pts]
                lo_err = [max(0.0, y - float(r[low_key])) if math.isfinite(r[low_key]) else 0.0
                          for y, (_, r) in zip(ys, pts, strict=True)]
                hi_err = [max(0.0, float(r[high_key]) - y) if math.isfinite(r[high_key]) else 0.0
                          for y, (_, r) in zip(ys, pts, strict=True)]
                line = ax.errorbar(xs, ys, yerr=[lo_err, hi_err], color=colour, marker="o",
                                   ms=5, capsize=3, lw=1.4)
                for x, (_, r) in zip(xs, pts, strict=True):
                    by_seed = list(r[seeds_key])
                    if by_seed:
                        ax.scatter([x] * len(by_seed), by_seed, s=16, color=colour, alpha=0.5,
                                   lw=0, zorder=3)
                if name:
                    handles.setdefault(name, line)
                for x_idx, r in pts:
                    rows_csv.append([
                        planner, "failure_rate_pct" if row == 0 else "mean_actions",
                        layout.x_levels[x_idx], name, r["condition"], r["seeds"],
                        r[mean_key], r[low_key], r[high_key],
                        ";".join(f"{v:.6g}" for v in r[seeds_key]),
                        None if level is None else (level.rate_pct if row == 0
                                                    else level.actions_mean),
                    ])
            if row == 0:
                ax.set_ylim(0.0, 100.0)
                ax.set_title(planner, fontsize=11)
                if col == 0:
                    ax.set_ylabel("failure rate (%)")
            else:
                tops = [float(r[mean_key]) for r in mine if math.isfinite(float(r[mean_key]))]
                tops += [float(v) for r in mine for v in r[seeds_key]]
                if level is not None:
                    tops.append(level.actions_high)
                ax.set_ylim(0.0, 1.3 * max([t for t in tops if math.isfinite(t)] or [1.0]))
                if col == 0:
                    ax.set_ylabel("actions per complete run")
                ax.set_xlabel(layout.x_label)
            ax.set_xticks(range(len(layout.x_levels)))
            ax.set_xticklabels(layout.x_levels, rotation=0 if len(layout.x_levels) < 6 else 30,
                               fontsize=9)
            ax.set_xlim(-0.5, len(layout.x_levels) - 0.5)
            ax.grid(axis="y", alpha=0.3)
    runs = study.base_config.experiment
    fig.suptitle(
        f"Sensitivity study: mean over {n_seeds} seed{'s' if n_seeds != 1 else ''} with 95 % "
        f"interval (dots: single seeds); {runs.tasks} tasks x {runs.runs} runs per planner and "
        "seed",
        fontsize=10,
    )
    if handles:
        fig.legend(list(handles.values()), list(handles.keys()), loc="outside lower center",
                   ncol=min(4, len(handles)), fontsize=8, frameon=False)
    png, pdf = save_figure(fig, out)
    table = atomic_write_text(
        png.with_suffix(".csv"),
        csv_text(
            ("planner", "measure", "x", "series", "condition", "seeds", "mean", "low", "high",
             "by_seed", "paper"),
            rows_csv,
        ),
    )
    return png, pdf, table


# -------------------------------------------------------------------------------- sentences


def _join(items: Sequence[str]) -> str:
    items = list(items)
    if len(items) <= 1:
        return "".join(items)
    return ", ".join(items[:-1]) + " and " + items[-1]


def _matched(row: Mapping[str, Any], value: float, low_key: str, high_key: str) -> bool:
    lo, hi = float(row[low_key]), float(row[high_key])
    return math.isfinite(lo) and math.isfinite(hi) and lo <= value <= hi


def _measure_sentence(
    summary: Sequence[Mapping[str, Any]],
    paper: Mapping[str, PaperLevel],
    *,
    what: str,
    keys: tuple[str, str, str],
    value_of: Any,
    unit: str,
) -> str:
    mean_key, low_key, high_key = keys
    rows = [r for r in summary if r["planner"] in paper and math.isfinite(float(r[mean_key]))]
    if not rows:
        return f"{what}: no condition has results yet."
    planners = list(dict.fromkeys(str(r["planner"]) for r in rows))
    conditions = list(dict.fromkeys(str(r["condition"]) for r in rows))
    shown = {c: f"[{c}]" if "," in c else c for c in conditions}
    matched: dict[str, list[str]] = {c: [] for c in conditions}
    for r in rows:
        if _matched(r, value_of(paper[r["planner"]]), low_key, high_key):
            matched[str(r["condition"])].append(str(r["planner"]))
    full = [c for c in conditions if len(matched[c]) == len(planners)]
    partial = [c for c in conditions if 0 < len(matched[c]) < len(planners)]
    if not full and not partial:
        best = min(rows, key=lambda r: abs(float(r[mean_key]) - value_of(paper[r["planner"]])))
        return (
            f"{what}: the paper's level is matched nowhere in this study (for no planner in any "
            f"of the {len(conditions)} conditions does our 95 % interval contain it); closest: "
            f"{best['planner']} at {shown[str(best['condition'])]}, "
            f"{float(best[mean_key]):.1f}{unit} "
            f"({float(best[low_key]):.1f}–{float(best[high_key]):.1f}) against the paper's "
            f"{value_of(paper[best['planner']]):.1f}{unit}."
        )
    parts = []
    if full:
        every = "both planners" if len(planners) == 2 else f"all {len(planners)} planners"
        every = planners[0] if len(planners) == 1 else every
        parts.append(f"for {every} at {_join([shown[c] for c in full])}")
    groups: dict[tuple[str, ...], list[str]] = {}
    for c in partial:
        groups.setdefault(tuple(p for p in planners if p in matched[c]), []).append(c)
    for names, where in groups.items():
        parts.append(f"for {_join(names)} only at {_join([shown[c] for c in where])}")
    rest = len(conditions) - len(full) - len(partial)
    tail = f"; nowhere in the other {rest} condition{'s' if rest != 1 else ''}" if rest else ""
    return f"{what}: the paper's level is matched {'; '.join(parts)}{tail}."


def match_sentences(summary: Sequence[Mapping[str, Any]]) -> tuple[str, str]:
    """Where the paper's failure rate and mean actions are matched, as two sentences.

    A planner's level is matched at a condition when the paper's pooled value
    (:func:`~subsymbolic.experiment.summary.paper_levels`) lies inside our 95 % interval of the mean
    over seeds.

    Examples
    --------
    >>> row = {"condition": "a", "planner": "rbf", "rate_mean_pct": 90.0,
    ...        "rate_low_pct": 85.0, "rate_high_pct": 95.0, "actions_mean": 9.0,
    ...        "actions_low": 5.0, "actions_high": 30.0}
    >>> rate, actions = match_sentences([row])
    >>> "matched nowhere" in rate, "matched for rbf at a" in actions
    (True, True)
    """
    paper = paper_levels()
    rate = _measure_sentence(
        summary, paper, what="Failure rate",
        keys=("rate_mean_pct", "rate_low_pct", "rate_high_pct"),
        value_of=lambda p: p.rate_pct, unit=" %",
    )
    actions = _measure_sentence(
        summary, paper, what="Actions per complete run",
        keys=("actions_mean", "actions_low", "actions_high"),
        value_of=lambda p: p.actions_mean, unit="",
    )
    return rate, actions


# ---------------------------------------------------------------------------------- report


def _interval(lo: Any, hi: Any) -> str:
    if math.isnan(float(lo)) or math.isnan(float(hi)):
        return "n/a"
    return f"{float(lo):.1f}–{float(hi):.1f}"


def study_claims(study: StudyView) -> dict[str, tuple[ClaimTable, ...]]:
    """The paper's claims judged by the claim engine in each condition, pooled over its seeds
    (strata (seed, task)), one table per reading of success (goal unit reached, arrived)."""
    runs = study.runs()
    out = {}
    for i, cond in enumerate(study.conditions):
        cells = [c for c in study.cells if c.condition_index == i]
        if not cells:
            continue
        exp = cells[0].config.experiment
        out[cond.name] = tuple(
            claim_table(runs.get(i + 1, []), tuple(exp.planners), exp.tasks, reading)
            for reading in readings(exp)
        )
    return out


def claims_blocks(claims: Mapping[str, Sequence[ClaimTable]]) -> list[Block]:
    """One table per reading: a row per claim, a column per condition with the pooled verdict
    and in how many seeds it holds alone; the engine's rule under each."""
    if not claims:
        return []
    names = list(claims)
    blocks: list[Block] = [Heading("The paper's claims in each condition", 2)]
    for k, reading in enumerate(claims[names[0]]):
        label = reading.reading.label
        rows = []
        for j, row in enumerate(reading):
            cells = []
            for name in names:
                r = claims[name][k][j]
                held = f" ({r.explorations_holding} of {r.explorations} seeds)" if (
                    r.explorations) else ""
                cells.append(f"{r.verdict}{held}")
            rows.append((f"{row.claim} ({row.source})", *cells))
        blocks += [
            Heading(label[:1].upper() + label[1:], 3),
            Table(("claim", *names), tuple(rows),
                  "Each condition's runs of every seed pooled (strata: seed and task); in "
                  "brackets, the seeds in which the claim holds alone. The reasons with their n "
                  "are in each cell's own report. " + reading.rule),
        ]
    return blocks


def build_study_report(
    study: StudyView,
    summary: Sequence[Mapping[str, Any]],
    figure: str,
    claims: Mapping[str, Sequence[ClaimTable]] | None = None,
) -> Report:
    """The study report's blocks (rendered by :func:`write_study_report`); ``claims``
    (:func:`study_claims`) adds the paper's claims judged in each condition."""
    cfg = study.base_config
    exp = cfg.experiment
    done = study.done()
    total = len(study.cells)
    paper = paper_levels()
    report = Report(f"Sensitivity study {study.path.name}")
    report.add(Heading(f"Sensitivity study: {study.path.name}", 1))
    report.add(*scale_banner(cfg, "study"))
    factors: dict[str, list[str]] = {}
    for c in study.conditions:
        for f, v in c.levels:
            factors.setdefault(f, [])
            if v not in factors[f]:
                factors[f].append(v)
    def level_text(v: str) -> str:
        return f"({v})" if "," in v else v

    design = (
        "; ".join(f"**{f}** = {', '.join(level_text(v) for v in vs)}"
                  for f, vs in factors.items())
        if factors
        else "; ".join(c.name for c in study.conditions)
    )
    report.add(
        Paragraph(
            f"{len(study.conditions)} condition{'s' if len(study.conditions) != 1 else ''} "
            f"({design}) x {len(study.seeds)} seed{'s' if len(study.seeds) != 1 else ''} "
            f"({', '.join(str(s) for s in study.seeds)}): {total} whole pipeline runs (explore, "
            f"train, {exp.tasks} tasks x {exp.runs} runs x {len(exp.planners)} planners each) "
            f"on arena {', '.join(sorted({c.config.arena for c in study.cells}))}; "
            f"the base configuration, which the varied settings override, has exploration "
            f"{cfg.exploration.steps} steps, map {cfg.som.rows}x{cfg.som.cols} and time limit "
            f"{exp.time_limit_s:g} s. "
            f"{len(done & {c.key for c in study.cells})} of {total} cells are finished."
        )
    )
    report.add(Heading("Where the paper's level is matched", 2))
    rate, actions = match_sentences(summary)
    report.add(Bullets((rate, actions)))
    report.add(
        Image(
            figure,
            "Failure rate (top) and actions per complete run (bottom) against the varied "
            "settings: mean over seeds with its 95 % interval, single seeds as faint dots, the "
            "paper's level pooled over its five tasks as a grey band (dashed: its value). "
            "Intervals that leave a panel are cut at its edge; the table below has them all.",
        )
    )
    report.add(*claims_blocks(claims or {}))
    report.add(Heading("Means over seeds", 2))
    body = []
    for r in summary:
        level = paper.get(str(r["planner"]))
        body.append((
            str(r["condition"]),
            str(r["planner"]),
            str(r["seeds"]),
            _num(r["rate_mean_pct"]),
            _interval(r["rate_low_pct"], r["rate_high_pct"]),
            f"{_num(r['pooled_rate_pct'])} ({r['failures']}/{r['n']})",
            "n/a" if level is None else _num(level.rate_pct),
            _num(r["actions_mean"]),
            _interval(r["actions_low"], r["actions_high"]),
            "n/a" if level is None else _num(level.actions_mean),
        ))
    report.add(
        Table(
            ("condition", "planner", "seeds", "failure %", "95 % CI", "pooled", "paper %",
             "actions", "95 % CI", "paper"),
            tuple(body),
            "Failure %: mean over seeds of each seed's failure rate; pooled: all runs of all "
            "seeds together. Actions: mean over seeds of each seed's mean actions of complete "
            "runs. Per-seed numbers: study.csv.",
        )
    )
    report.add(Heading("How to read this", 2))
    report.add(
        Bullets((
            "Each cell (condition, seed) is a whole pipeline run of its own: its own exploration, "
            "map, links, RBF networks and randomly drawn tasks, so the spread over seeds includes "
            "all of them, not only the runs' noise.",
            "Intervals: Student t 95 % interval of the mean over seeds (with one seed, the Wilson "
            "interval of its runs for the failure rate). With three seeds the t factor is 4.3, "
            "so the intervals are wide; a match says the data do not exclude the paper's level, "
            "not that they establish it.",
            "The paper's level: its Table 1 and Table 2 pooled over its five tasks (22 runs per "
            "task and planner; actions weighted by complete runs). Our tasks are drawn at random, "
            "not the paper's, so only the pooled level is comparable.",
            "Every cell is an ordinary run directory (study.csv, column run_dir): "
            "`subsymbolic report` on it gives its full report.",
        ))
    )
    return report


def write_study_report(study: StudyView) -> StudyReportFiles:
    """Write ``study.csv``, ``figures/study.png`` (PDF, CSV), ``study.md`` and ``study.html``.

    Cells without results yet are left out of the means (``study.csv`` lists them with
    ``n = 0``). All files are written atomically.

    Examples
    --------
    >>> # files = write_study_report(Study.open("runs/study")); files.html
    """
    records = study.results()
    summary = summarise(records)
    files = StudyFiles(study.path)
    csv_path = write_study_csv(records, files.csv)
    png, _, _ = plot_study(study, summary, files.figure)
    report = build_study_report(study, summary, str(png.relative_to(study.path)),
                                study_claims(study))
    md = atomic_write_text(files.markdown, render_markdown(report))
    page = atomic_write_text(files.html, render_html(report, study.path))
    sentences = match_sentences(summary)
    atomic_write_json(files.summary, {"sentences": list(sentences)})
    return StudyReportFiles(csv_path, md, page, png, sentences)


def paper_report_blocks(run_dir: str | os.PathLike[str]) -> list[Block]:
    """Blocks for a run directory's report: the studies of its arena found beside it.

    For each study :func:`~subsymbolic.experiment.study_files.find_studies` finds whose report
    has been written: a heading (once), a paragraph naming the study and linking its
    ``study.html``, its sentences on where the paper's level is matched, and its figure (paths
    relative to
    ``run_dir``, as the run report's renderers expect). No study: no blocks.

    Examples
    --------
    >>> import tempfile
    >>> paper_report_blocks(tempfile.mkdtemp())
    []
    """
    root = Path(run_dir)
    blocks: list[Block] = []
    for info in find_studies(root):
        if info.figure is None or info.html is None:
            continue
        if not blocks:
            blocks.append(Heading("What moves the failure level: sensitivity studies", 2))
        sentences: list[str] = []
        try:
            data = load_json(StudyFiles(info.path).summary)
            if isinstance(data, dict) and isinstance(data.get("sentences"), list):
                sentences = [str(x) for x in data["sentences"]]
        except InputError:
            sentences = []
        done = f"{info.cells_done} of {info.conditions * info.seeds} cells finished"
        blocks.append(Paragraph(
            f"A sensitivity study of this arena, {os.path.relpath(info.html, root)}: "
            f"{info.conditions} condition{'s' if info.conditions != 1 else ''} x {info.seeds} "
            f"seed{'s' if info.seeds != 1 else ''}, each a whole pipeline run ({done})."
        ))
        if sentences:
            blocks.append(Bullets(tuple(sentences)))
        blocks.append(Image(
            os.path.relpath(info.figure, root),
            f"Study {info.path.name}: failure rate and actions per complete run against the "
            "varied settings (mean over seeds, 95 % interval; grey: the paper's level).",
        ))
    return blocks
