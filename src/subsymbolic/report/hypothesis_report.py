"""The hypothesis page: ``hypothesis.md``/``.html``/``.csv`` and its figure (paper, section 5).

It renders a :class:`HypothesisPage` -- plain data gathered by
:mod:`subsymbolic.studies.hypothesis` -- and writes nothing else.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from pathlib import Path
from typing import Any, NamedTuple

import numpy as np
from matplotlib.figure import Figure

from subsymbolic.config import Config
from subsymbolic.experiment import stats
from subsymbolic.experiment.hypothesis_stats import (
    ARRIVAL_KS,
    CONTROL,
    Arrivals,
    Comparison,
    GuessVerdict,
    Verdict,
    complete_actions,
    p_text,
)
from subsymbolic.experiment.judge import CLAIM_RULE
from subsymbolic.experiment.stats import Z_95, wilson_interval
from subsymbolic.experiment.study_files import StudyFiles
from subsymbolic.io import atomic_write_text
from subsymbolic.report.blocks import Bullets, Heading, Image, Paragraph, Report
from subsymbolic.report.figures import planner_colour
from subsymbolic.report.render import render_html, render_markdown
from subsymbolic.report.saver import save_figure
from subsymbolic.report.sections.front import scale_banner
from subsymbolic.report.study_report import write_study_csv
from subsymbolic.report.tables import Table, actions_block, failure_block

__all__ = ["CellModel", "CellRuns", "HypothesisFiles", "HypothesisPage", "plot_hypothesis",
           "write_hypothesis_page"]


class HypothesisFiles(NamedTuple):
    """What :func:`write_hypothesis_report` wrote."""

    csv: Path
    markdown: Path
    html: Path
    figure: Path
    verdicts: tuple[Verdict, ...]


@dataclass(frozen=True)
class CellRuns:
    """One cell of the hypothesis study: its condition, seed, run directory and runs."""

    condition: str
    condition_index: int
    seed: int
    run_dir: Path
    n_tasks: int
    runs: tuple[dict[str, Any], ...]


@dataclass(frozen=True)
class CellModel:
    """One cell's trained model: its map, network sizes, quantisation error (m) and the RBF
    rows of its summary (``val_rms``, the baselines, ``beats_mean``); ``rbf`` is empty before
    training or without networks."""

    condition: str
    condition_index: int
    seed: int
    map: str
    hidden_units: tuple[int, ...]
    quantisation_error_m: float
    rbf: tuple[dict[str, Any], ...]


@dataclass(frozen=True)
class HypothesisPage:
    """What the hypothesis page shows (gathered by :mod:`subsymbolic.studies.hypothesis`)."""

    root: Path
    base: Config
    seeds: tuple[int, ...]
    cells_total: int
    cells_done: int
    comparisons: tuple[Comparison, ...]
    verdicts: tuple[Verdict, ...]
    cells: tuple[CellRuns, ...]
    models: tuple[CellModel, ...]
    arrivals: tuple[Arrivals, ...]
    guesses: tuple[GuessVerdict, ...]


def plot_hypothesis(page: HypothesisPage, out: Path) -> Path:
    """Failure rate and mean actions per condition and planner (pooled), with 95 % intervals."""
    comparisons = page.comparisons
    planners = list(page.base.experiment.planners)
    fig = Figure(figsize=(8.0, 6.0), layout="constrained")
    ax_f, ax_a = fig.subplots(2, 1, sharex=True)
    width = 0.8 / max(1, len(planners))
    x = np.arange(len(comparisons))
    for j, planner in enumerate(planners):
        rates, lo, hi, means, half, below = [], [], [], [], [], []
        n_runs, n_complete = [], []
        for ci in range(len(comparisons)):
            runs = [
                r for c in page.cells if c.condition_index == ci for r in c.runs
                if r["planner"] == planner
            ]
            n = len(runs)
            k = sum(1 for r in runs if not r["complete"])
            low, high = wilson_interval(k, n) if n else (math.nan, math.nan)
            rate = 100.0 * k / n if n else math.nan
            rates.append(rate)
            lo.append(rate - 100.0 * low if n else 0.0)
            hi.append(100.0 * high - rate if n else 0.0)
            acts = complete_actions(runs)
            means.append(float(acts.mean()) if acts.size else math.nan)
            half.append(Z_95 * float(acts.std(ddof=1)) / math.sqrt(acts.size)
                        if acts.size >= 2 else 0.0)
            below.append(min(half[-1], means[-1]) if acts.size else 0.0)  # no run below 0
            n_runs.append(n)
            n_complete.append(int(acts.size))
        pos = x + (j - (len(planners) - 1) / 2) * width
        colour = planner_colour(planner, planners)
        ax_f.bar(pos, rates, width, yerr=[lo, hi], color=colour, label=planner, capsize=3)
        ax_a.bar(pos, means, width, yerr=[below, half], color=colour, label=planner, capsize=3)
        for ax, tops, counts in ((ax_f, np.add(rates, hi), n_runs),
                                 (ax_a, np.add(means, half), n_complete)):
            for spot, top, count in zip(pos, tops, counts, strict=True):
                # n per bar: runs (failures), complete runs (actions); n=0 where none is drawn
                ax.annotate(f"n={count}", (float(spot), float(top) if count else 0.0),
                            xytext=(0, 2), textcoords="offset points", ha="center",
                            va="bottom", fontsize=7, rotation=90, color=colour)
    ax_f.set_ylabel("failure rate (%)")
    ax_f.set_ylim(0, 135)  # room for the n labels above 100 %
    ax_f.set_yticks(range(0, 101, 20))
    ax_a.set_ylabel("actions per complete run")
    ax_a.set_ylim(0, 1.25 * max(ax_a.get_ylim()[1], 1.0))  # room for the n labels
    ax_a.set_xticks(x, [c.condition.replace(", ", "\n") for c in comparisons])
    ax_f.legend(loc="upper center", fontsize=8, frameon=False, ncols=len(planners))
    ax_f.set_title("Failure rate (Wilson 95 % CI) and actions (normal 95 % CI, cut at 0), pooled "
                   "over tasks and seeds\nn = runs (top), complete runs (bottom)", fontsize=9)
    png, _ = save_figure(fig, out)
    return png


def _num(v: float, digits: int = 1) -> str:
    return "n/a" if not math.isfinite(v) else f"{v:.{digits}f}"


def _sizes_blocks(page: HypothesisPage) -> list[Any]:
    """Per condition: the chosen hidden units, the map and its quantisation error per seed."""
    rows = []
    for c in page.comparisons:
        mine = [m for m in page.models if m.condition == c.condition]
        if not mine:
            continue
        errors = ", ".join(f"{_num(m.quantisation_error_m, 2)} (seed {m.seed})" for m in mine)
        rows.append((c.condition, str(c.readings), " / ".join(map(str, mine[0].hidden_units)),
                     mine[0].map, errors))
    return [
        Heading("Network sizes and map size, per condition", 2),
        Table(
            ("condition", "readings", "hidden units (forward / backward / left / right)",
             "map", "quantisation error (m)"),
            tuple(rows),
            "Hidden units: re-selected per condition by the paper's Fig. 6 procedure on the "
            "condition's own exploration at the root seed (the smallest size whose validation "
            "RMS is within the stated tolerance of the best; subsymbolic hypothesis "
            "--paper-sizes keeps the configuration's). Map: kept at the configuration's size in "
            "every condition, because the paper gives no rule to scale it with the input (it "
            "sets 30x30 for its 16 sonars without a reason that would carry over); the "
            "quantisation error (mean distance of an exploration perception to its best unit, "
            "from each cell's model summary) shows what that costs as the input grows.",
        ),
    ]


def _rms_cell(row: dict[str, Any]) -> str:
    flag = "" if row.get("beats_mean", True) else " **does not beat the mean**"
    return (f"{_num(float(row['val_rms']), 3)} vs mean {_num(float(row['mean_val_rms']), 3)}"
            f"{flag}")


def _networks_blocks(page: HypothesisPage) -> list[Any]:
    """Per cell: each network's validation RMS beside the mean predictor's, flagged."""
    rows = []
    for m in sorted(page.models, key=lambda m: (m.condition_index, m.seed)):
        if not m.rbf:
            continue
        useless = sum(1 for r in m.rbf if not r.get("beats_mean", True))
        rows.append((m.condition, str(m.seed), *(_rms_cell(r) for r in m.rbf),
                     f"{useless} of {len(m.rbf)}"))
    if not rows:
        return [Heading("RBF networks against the mean predictor", 2),
                Paragraph("No cell has trained RBF networks yet.")]
    return [
        Heading("RBF networks against the mean predictor", 2),
        Table(
            ("condition", "seed", "forward", "backward", "left", "right",
             "networks not beating the mean"),
            tuple(rows),
            "Validation RMS (m) of each network against the mean predictor's (which always "
            "answers the training mean). A network that does not beat it is flagged: the RBF "
            "planner's guesses from it carry no information about the perception; where every "
            "network of a condition is flagged the verdict says so.",
        ),
    ]


def _arrivals_blocks(page: HypothesisPage) -> list[Any]:
    """Arrivals within k actions per planner and condition, beside the mean of complete runs."""
    ks = page.arrivals[0].ks if page.arrivals else ARRIVAL_KS
    rows = tuple(
        (a.condition, a.planner, str(a.n),
         *(f"{w} ({_num(100.0 * w / a.n if a.n else math.nan)} %)" for w in a.within),
         f"{_num(a.mean_complete)} (n {a.complete})")
        for a in page.arrivals
    )
    return [
        Heading("Arrivals within k actions (censoring-aware path length)", 2),
        Table(
            ("condition", "planner", "runs", *(f"arrived within {k}" for k in ks),
             "paper's reading: mean actions of complete runs"),
            rows,
            "Arrived: the run was complete and ended within "
            f"{page.base.experiment.far_from_goal_m:g} m and "
            f"{page.base.experiment.arrival_heading_deg:g} deg of the goal pose; within k: after "
            "at most k actions. A failed or late run counts as not arrived, so a planner cannot "
            "look short by failing its long runs; the paper's mean over complete runs is beside "
            "it. Pooled over tasks and seeds.",
        ),
    ]


def _beating(page: HypothesisPage, condition: str) -> str:
    """``"3 of 12"``, with a warning where none does (the guesses cannot be educated)."""
    rows = [r for m in page.models if m.condition == condition for r in m.rbf]
    good = sum(1 for r in rows if r.get("beats_mean", True))
    if not rows:
        return "n/a"
    return f"{good} of {len(rows)}" + (" (all uninformative)" if not good else "")


def _guesses_blocks(page: HypothesisPage) -> list[Any]:
    """Per condition: are the RBF planner's guesses educated (rbf against rbf_random)?"""
    if not page.guesses:
        return [Heading("Educated guesses? RBF against random guesses", 2),
                Paragraph(f"The random-guess control ({CONTROL}) did not run.")]
    return [
        Heading("Educated guesses? RBF against random guesses", 2),
        Table(
            ("condition", "RBF fails less than random guesses", "RBF fails to arrive less",
             "what it shows", "networks beating the mean predictor"),
            tuple((g.condition, f"{g.failure.verdict}: {g.failure.why}",
                   f"{g.arrival.verdict}: {g.arrival.why}", g.plainly,
                   _beating(page, g.condition)) for g in page.guesses),
            f"{CONTROL} is the RBF planner's staged search with every guessed source unit drawn "
            "at random instead of predicted by the networks: the same model and tasks. Judged "
            "by the claim engine (Fisher per (seed, task), CMH pooled), on the goal unit "
            "reached and on arrival (what the experimenter saw). Where neither differs, the "
            "guesses act as an escape from dead ends whatever they predict.",
        ),
    ]


def write_hypothesis_page(page: HypothesisPage) -> HypothesisFiles:
    """Write ``hypothesis.csv``, ``figures/hypothesis.png`` (and PDF), ``hypothesis.md`` and a
    self-contained ``hypothesis.html`` into the study directory, each atomically."""
    comparisons, judged = page.comparisons, page.verdicts
    root = page.root
    files = StudyFiles(root)
    csv_path = write_study_csv([c.to_record() for c in comparisons], files.hypothesis(".csv"))
    png = plot_hypothesis(page, files.hypothesis(".png"))
    exp = page.base.experiment
    planners = tuple(exp.planners)

    rep = Report("The paper's hypothesis, tested")
    rep.add(Heading("The paper's hypothesis, tested: arena x perception", 1))
    rep.add(*scale_banner(page.base, "hypothesis"))
    rep.add(Paragraph(
        "Pisokas & Nehmzow (section 5): \"the RBF-planner will result in less failures and much "
        "shorter paths compared to the neighbourhood-planner when operating in environments where "
        "small changes in the robot's physical location often cause large changes on its sensory "
        "perception and vice versa\", to be tested in an environment richer in perceptual clues "
        "with infrared range detectors and a colour camera added. This 2 x 2 design separates the "
        "two changes: arena **lab** / **rich** x perception **sonar** / **sonar+ir+camera**. "
        f"Each condition is a whole pipeline per seed (seeds {', '.join(map(str, page.seeds))}):"
        f" exploration of {page.base.exploration.steps} steps, a "
        f"{page.base.som.rows}x{page.base.som.cols} map, {exp.tasks} tasks x "
        f"{exp.runs} runs x {len(planners)} planners, time limit {exp.time_limit_s:g} s. "
        f"{page.cells_done} of {page.cells_total} cells are finished."
    ))
    rep.add(Heading("Verdict", 2))
    rep.add(Table(
        ("half of the hypothesis", "verdict (rich, sonar+ir+camera)", "why (pooled test, n)",
         "evidence", "verdict on the arena x perception interaction",
         "plain condition (lab, sonar)"),
        tuple((v.claim, v.verdict, v.why, v.evidence, f"{v.interaction}: {v.interaction_why}",
               v.plain_evidence) for v in judged),
        "Judged by the claim engine over every run of the condition, strata (seed, task): 'less "
        "failures' is 'RBF fails less than neighbourhood', 'much shorter paths' is 'RBF takes "
        "fewer actions than neighbourhood' (failures ranked last; the Welch p on complete runs "
        "in the evidence, as the paper tested). 'Much' is not quantified by the paper: the "
        "ratio of mean actions is reported, not judged. The interaction: the log odds ratio "
        "RBF vs neighbourhood of the bad outcome (failure; for paths, not arriving within "
        f"{max(ARRIVAL_KS)} actions), 0.5 added to every cell, in the proposed minus the plain "
        "condition, by Woolf's z, two-sided; the claimed direction is a lower value in the "
        f"proposed condition (the hypothesis is about that environment). {CLAIM_RULE}",
    ))
    notes = sorted({v.note for v in judged if v.note})
    if notes:
        rep.add(Paragraph("**Uninformative predictors.** " + " ".join(notes)))
    rep.add(*_sizes_blocks(page))
    rep.add(*_networks_blocks(page))
    rep.add(*_arrivals_blocks(page))
    rep.add(*_guesses_blocks(page))
    rep.add(Heading("RBF against neighbourhood, per condition", 2))
    rep.add(Table(
        ("condition", "readings", "perception change / action", "RBF failures",
         "neighbourhood failures", "Fisher p", "RBF actions", "neighbourhood actions",
         "ratio", "Welch p", "aliasing RBF", "aliasing neighbourhood", "aliasing all"),
        tuple(
            (
                c.condition,
                str(c.readings),
                _num(c.perception_change, 3),
                f"{_num(c.rbf_rate_pct)} % ({c.rbf_failures}/{c.rbf_n})",
                f"{_num(c.nb_rate_pct)} % ({c.nb_failures}/{c.nb_n})",
                p_text(c.fisher_p),
                f"{_num(c.rbf_actions_mean)} ± {_num(c.rbf_actions_sd)} (n {c.rbf_complete})",
                f"{_num(c.nb_actions_mean)} ± {_num(c.nb_actions_sd)} (n {c.nb_complete})",
                _num(c.actions_ratio, 2),
                p_text(c.welch_p),
                f"{_num(c.aliasing_rbf_pct)} %",
                f"{_num(c.aliasing_nb_pct)} %",
                f"{_num(c.aliasing_all_pct)} %",
            )
            for c in comparisons
        ),
        "Pooled over tasks and seeds. Actions: mean ± SD over complete runs. Ratio: RBF mean / "
        "neighbourhood mean. Aliasing: complete runs (the goal's map unit reached) that ended more "
        f"than {exp.far_from_goal_m:g} m from the goal position, in % of complete runs. "
        "Perception change: mean over the exploration's actions of the RMS change of one reading "
        "(map units; a sonar metre each) — how strongly one action changes the perception.",
    ))
    rep.add(Image(
        str(png.relative_to(root)),
        "Failure rate (top) and actions per complete run (bottom) per condition and planner.",
    ))
    for cell in sorted(page.cells, key=lambda c: c.condition_index):
        runs = list(cell.runs)
        rep.add(Heading(f"{cell.condition} (seed {cell.seed})", 2))
        if not runs:
            rep.add(Paragraph("No results yet."))
            continue
        t1 = stats.failure_table(runs, planners, cell.n_tasks)
        t2 = stats.actions_table(runs, planners, cell.n_tasks)
        rep.add(Paragraph(
            f"Run directory **{cell.run_dir}** (subsymbolic report on it gives "
            "its full report). Table 1, failure rate per task:"
        ))
        rep.add(failure_block(t1))
        rep.add(Paragraph("Table 2, actions of complete runs per task:"))
        rep.add(actions_block(t2))
    rep.add(Heading("How to read this", 2))
    rep.add(Bullets((
        "The lab/sonar condition with the configuration's seed is exactly the run of "
        "subsymbolic reproduce; the other three change only the arena and/or the sensor suite "
        "(docs/robot-model.md, docs/arena-format.md).",
        "The paper's numbers in Tables 1 and 2 are those of its own lab with sonar; they are "
        "quoted for the lab/sonar condition's sake only.",
        "Tasks are drawn at random inside the task area from each cell's seed, so the four "
        "conditions of one seed share start and goal poses only where the arena leaves the same "
        "free space (lab and rich share the task area).",
        "Actions count complete runs only. A planner that fails more often may complete only "
        "its easier runs, so a shorter mean next to many more failures is no sign of a better "
        "planner by itself; read both halves together (the n of each mean is in the tables).",
        "The verdicts follow the same rule as every claim of the run report (printed under the "
        "verdict table); the per-condition p-values of the table are uncorrected, as in the "
        "paper.",
    )))
    md = atomic_write_text(files.hypothesis(".md"), render_markdown(rep))
    html = atomic_write_text(files.hypothesis(".html"), render_html(rep, root))
    return HypothesisFiles(csv_path, md, html, png, tuple(judged))

