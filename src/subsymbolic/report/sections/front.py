"""The report's front matter: the title, the scale banner, "What was run", "How to read this"."""

from __future__ import annotations

import math
from collections.abc import Mapping
from typing import Any

from subsymbolic._version import __version__
from subsymbolic.actions import ACTION_NAMES
from subsymbolic.config import Config
from subsymbolic.experiment import stats
from subsymbolic.experiment.claim_kinds import PAPER_PLANNERS
from subsymbolic.presets import smoke_run_kind
from subsymbolic.report.blocks import Heading, Paragraph, Report
from subsymbolic.report.sections import ReportInputs
from subsymbolic.report.tables import Table

__all__ = ["TITLE", "head", "how_to_read", "scale_banner", "what_was_run"]

#: The report's title.
TITLE = "Subsymbolic action planning: experiment report"


def head(inputs: ReportInputs) -> Report:
    """The title, what the run directory is, and the scale banner of a smaller run."""
    part = Report(TITLE)
    part.add(
        Heading(TITLE, 1),
        Paragraph(
            f"Run directory **{inputs.root.resolve().name}**, written by subsymbolic "
            f"{__version__}. A reproduction of Pisokas & Nehmzow, 'Subsymbolic Action Planning "
            "for Mobile Robots: Do plans need to be precise?', in a simulated arena. Every "
            "number below is read from the run directory's files; the paper's values are quoted "
            "beside ours."
        ),
    )
    part.add(*scale_banner(inputs.config))
    return part


def scale_banner(config: Config, command: str = "reproduce") -> list[Paragraph]:
    """A warning paragraph for a run smaller than the paper's (none for the paper's scale);
    ``command`` (``reproduce``, ``study``, ``hypothesis``) is the one whose page it heads.

    Examples
    --------
    >>> scale_banner(Config())
    []
    """
    kind = smoke_run_kind(config)
    if kind is None:
        return []
    exp, som = config.experiment, config.som
    scale = (f"{exp.tasks} tasks x {exp.runs} runs on a {som.rows}x{som.cols} map after "
             f"{config.exploration.steps} exploration steps (the paper: 5 x 22 on 30x30 after "
             "2823)")
    if kind == "quick":
        text = (f"**Smoke run ({command} --quick), not a result:** {scale}. It checks that "
                "every phase works; its rates and tests say nothing about the paper, and the "
                "paper's values below are shown only so the layout is the real one. Run "
                f"'subsymbolic {command}' without --quick for the experiment.")
    else:
        text = (f"**Reduced-scale run:** {scale}. Compare it with the paper's values with "
                "care: fewer runs give wider intervals, a smaller map or exploration a "
                "different model.")
    return [Paragraph(text)]


def what_was_run(inputs: ReportInputs) -> Report:
    """The settings of the run: seed, arena, exploration, map, predictors, experiment."""
    config, model, tasks, results = inputs.config, inputs.model, inputs.tasks, inputs.results
    exp = config.experiment
    rbf = config.rbf
    som = config.som
    experience = model.experience
    expected = len(tasks) * exp.runs * len(exp.planners)
    hidden = ", ".join(f"{n} {u}" for n, u in zip(ACTION_NAMES, rbf.hidden_units(), strict=True))
    rows = [
        ("root seed", str(config.seed)),
        ("configuration fingerprint", config.fingerprint()),
        ("arena", _arena_text(inputs.arena, config.arena)),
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
        ("arrival", f"within {exp.far_from_goal_m:g} m and {exp.arrival_heading_deg:g} deg of "
                    "the goal pose (a complete run farther away: aliased)"),
        ("explorations", _explorations_text(inputs)),
        ("RBF planner", _rbf_reading(config)),
    ]
    part = Report(TITLE)
    part.add(Heading("What was run"), Table(("item", "value"), tuple(rows)))
    if len(results) < expected:
        part.add(Paragraph(
            f"**Incomplete experiment:** {expected - len(results)} of {expected} runs are not in "
            "the results store yet; the tables below cover the stored runs only."
        ))
    return part


def _explorations_text(inputs: ReportInputs) -> str:
    seeds = inputs.seeds
    if len(seeds) == 1:
        return f"1 (seed {seeds[0]}): the verdicts rest on this exploration alone"
    runs = sum(len(v) for s, v in inputs.explorations.items() if s != inputs.config.seed)
    return (f"{len(seeds)}: the root seed {seeds[0]} (this directory: every table, figure and the "
            f"sweep) and {', '.join(map(str, seeds[1:]))} (explorations/, {runs} runs), pooled "
            "in the verdicts and in Tables 1 and 2")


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


def _pattern_sentence(inputs: ReportInputs) -> str:
    """The RBF planner's place among the planners in this run, read off the numbers."""
    results, planners, n_tasks = inputs.results, inputs.planners, inputs.n_tasks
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
    # against the paper's other two planners where both ran (the paper's pattern: RBF between
    # them), a control or a plug-in beside them has its own rows in the Summary
    against = [p for p in PAPER_PLANNERS if p != "rbf" and p in planners]
    if len(against) < 2:
        against = [p for p in planners if p != "rbf"]
    others_rate = {p: rate[p] for p in against}
    others_mean = {p: mean[p] for p in against}
    parts = [x for x in (_position("failure rate", rate["rbf"], others_rate, " %"),
                         _position("mean of task means of actions", mean["rbf"], others_mean,
                                   "")) if x]
    if not parts:
        return ""
    return "In this run the RBF planner's " + "; its ".join(parts) + " (see the Summary)."


def how_to_read(inputs: ReportInputs) -> Report:
    """What the method does, the two readings of success and how to read the tables, with
    this run's pattern (placed beside the first screen's verdict)."""
    exp = inputs.config.experiment
    pattern = _pattern_sentence(inputs)
    part = Report(TITLE)
    part.add(
        Heading("How to read this"),
        Paragraph(
            "The robot explored its arena with random actions; a toroidal self-organising map "
            "clustered the sonar perceptions, and every perception-action-perception triple "
            "became an action-link between two map units. To go from a start to a goal the "
            "planner spreads 'scent' back from the goal's unit along the links and the robot "
            "takes the first action of the best path, then plans again. The original planner "
            "stops when no path exists; the neighbourhood planner widens the start and goal to "
            "grid neighbourhoods; the RBF planner guesses missing links with networks that "
            "predict the previous perception. A run fails when it cannot plan or runs out of "
            "time."
        ),
        Paragraph(
            "Every table and claim is read twice. **Goal unit reached** (the robot's own "
            "criterion, the paper's tables): the run stopped because its perception fell in "
            "the goal's map unit. **Arrived** (what the paper's experimenter saw): it did so "
            f"within {exp.far_from_goal_m:g} m and {exp.arrival_heading_deg:g} deg of the goal "
            "pose; a run that reached the goal unit elsewhere was fooled by perceptual "
            "aliasing. The claims are judged by one rule, printed under each claim table: a "
            "claim holds only when its direction is seen and a test of it is significant, "
            "does not hold when the opposite is significant (or a claim of every task fails "
            "one), and is otherwise not shown."
        ),
        Paragraph(
            "Table 1 / Figure 8 show how often each planner failed (lower is better); the Wilson "
            "intervals show how far our rates could move by chance with this many runs, so a "
            "paper value inside our interval is consistent with ours. Table 2 / Figure 9 show "
            "how many actions the successful runs took (lower is more direct). Our simulated "
            "arena, sonar model and random exploration differ from the paper's Magellan Pro "
            "lab, so compare the pattern rather than the numbers. "
            + (pattern + " " if pattern else "")
            + "'Why runs fail' shows the measured mechanisms behind the failure level; how the "
            "failure rates depend on the map's size and the exploration's length is measured in "
            "the package's docs/paper-reading.md ('What moves the results')."
        ),
    )
    return part
