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
3 planners), run by the study engine (:mod:`subsymbolic.experiment.study`): one cell per condition
and seed, resumable, on every executor. With the same seed every condition gets the same root
seed, so the ``lab``/``sonar`` cell of seed 20031 *is* ``subsymbolic reproduce``.

:func:`analyse` reads the cells back and compares RBF with neighbourhood in every condition, pooled
over the tasks (and seeds): failures with a two-sided Fisher exact test, actions of complete runs
with a Welch t-test; it also gives the perceptual-aliasing share of complete runs and how much
the perception changes per action. :func:`verdicts` judges each half of the hypothesis in the
proposed setup (``rich``, ``sonar+ir+camera``) by a rule stated in the report.
"""

from __future__ import annotations

import math
import warnings
from collections.abc import Sequence
from dataclasses import asdict, dataclass
from pathlib import Path
from typing import Any, NamedTuple

import numpy as np

from subsymbolic.config import Config
from subsymbolic.experiment.study import Cell, Condition, Study

__all__ = [
    "ARENAS",
    "PERCEPTIONS",
    "Comparison",
    "HypothesisFiles",
    "Verdict",
    "analyse",
    "hypothesis_conditions",
    "hypothesis_study",
    "verdicts",
    "write_hypothesis_report",
]

#: The arena factor's levels: the paper's plain lab and the perceptually rich arena.
ARENAS: tuple[str, ...] = ("lab", "rich")
#: The perception factor's levels: name -> ``robot.sensors.modalities``.
PERCEPTIONS: dict[str, tuple[str, ...]] = {
    "sonar": ("sonar",),
    "sonar+ir+camera": ("sonar", "ir", "camera"),
}
#: The condition the paper's hypothesis is about.
PROPOSED = ("rich", "sonar+ir+camera")
#: The condition of the paper's own experiment.
PLAIN = ("lab", "sonar")
#: Significance level of the verdicts (the paper's t-tests used 0.05).
ALPHA = 0.05
#: The two planners the hypothesis compares.
RBF, NEIGHBOURHOOD = "rbf", "neighbourhood"


def hypothesis_conditions() -> list[Condition]:
    """The four conditions, arena-major: lab/sonar, lab/wide, rich/sonar, rich/wide.

    Examples
    --------
    >>> [c.name for c in hypothesis_conditions()]  # doctest: +NORMALIZE_WHITESPACE
    ['lab, sonar', 'lab, sonar+ir+camera', 'rich, sonar', 'rich, sonar+ir+camera']
    """
    out = []
    for arena in ARENAS:
        for name, modalities in PERCEPTIONS.items():
            out.append(
                Condition(
                    f"{arena}, {name}",
                    (("arena", arena), ("robot.sensors.modalities", list(modalities))),
                    (("arena", arena), ("perception", name)),
                )
            )
    return out


def hypothesis_study(path: str | Path, base: Config, seeds: Sequence[int]) -> Study:
    """The 2 x 2 study in ``path`` on top of ``base`` (its arena and sensors are overridden).

    Examples
    --------
    >>> import tempfile
    >>> s = hypothesis_study(tempfile.mkdtemp(), Config(), [20031])
    >>> len(s.cells), s.cells[3].config.arena, s.cells[3].config.robot.sensors.modalities
    (4, 'rich', ('sonar', 'ir', 'camera'))
    """
    return Study(path, base, hypothesis_conditions(), list(seeds))


# -- analysis -------------------------------------------------------------------------------------


def _levels(cell: Cell) -> tuple[str, str]:
    levels = dict(cell.condition.levels)
    return levels.get("arena", cell.config.arena), levels.get("perception", "?")


def cell_results(cell: Cell) -> list[dict[str, Any]]:
    """The run results of one cell (empty when it has none yet)."""
    from subsymbolic.experiment.store import ResultsStore

    store = cell.files.store_path
    if not store.exists():
        return []
    with ResultsStore.open_readonly(store) as s:
        return list(s.results())


def perception_change(cell: Cell) -> float:
    """Mean over the exploration's triples of the RMS change of one reading per action, in map
    units (NaN without a dataset): how much one action changes what the robot perceives."""
    from subsymbolic.exploration import Experience

    path = cell.files.dataset_path
    if not path.exists():
        return math.nan
    exp = Experience.load(path)
    diff = exp.after - exp.before
    return float(np.sqrt((diff**2).mean(axis=1)).mean())


@dataclass(frozen=True)
class Comparison:
    """RBF against neighbourhood in one condition, pooled over its tasks and seeds.

    Rates in percent; ``actions_*`` over complete runs; ``aliasing_*_pct``: complete runs that
    ended farther than ``experiment.far_from_goal_m`` from the goal, in percent of complete runs.
    """

    condition: str
    arena: str
    perception: str
    seeds: int
    readings: int
    perception_change: float
    rbf_failures: int
    rbf_n: int
    nb_failures: int
    nb_n: int
    rbf_rate_pct: float
    nb_rate_pct: float
    fisher_odds_ratio: float
    fisher_p: float
    rbf_complete: int
    nb_complete: int
    rbf_actions_mean: float
    rbf_actions_sd: float
    nb_actions_mean: float
    nb_actions_sd: float
    actions_ratio: float
    welch_t: float
    welch_p: float
    aliasing_rbf_pct: float
    aliasing_nb_pct: float
    aliasing_all_pct: float

    def to_record(self) -> dict[str, Any]:
        """A flat dict (``hypothesis.csv``)."""
        return asdict(self)


def _actions(runs: Sequence[dict[str, Any]]) -> np.ndarray:
    return np.array([float(r["actions"]) for r in runs if r["complete"]], dtype=float)


def _far_pct(runs: Sequence[dict[str, Any]], far_m: float) -> float:
    complete = [r for r in runs if r["complete"]]
    if not complete:
        return math.nan
    far = sum(1 for r in complete if float(r["final_distance_m"]) > far_m)
    return 100.0 * far / len(complete)


def _compare(
    condition: str, cells: Sequence[Cell], results: dict[str, list[dict[str, Any]]]
) -> Comparison:
    from scipy import stats as sps

    runs = [r for c in cells for r in results[c.key]]
    rbf = [r for r in runs if r["planner"] == RBF]
    nb = [r for r in runs if r["planner"] == NEIGHBOURHOOD]
    fr = sum(1 for r in rbf if not r["complete"])
    fn = sum(1 for r in nb if not r["complete"])
    odds = p_f = math.nan
    if rbf and nb:
        res = sps.fisher_exact([[fr, len(rbf) - fr], [fn, len(nb) - fn]])
        odds, p_f = float(res[0]), float(res[1])
    xa, xb = _actions(rbf), _actions(nb)
    t = p_w = math.nan
    if xa.size >= 2 and xb.size >= 2 and (xa.var() > 0 or xb.var() > 0):
        with warnings.catch_warnings():
            warnings.simplefilter("ignore", RuntimeWarning)
            res_w = sps.ttest_ind(xa, xb, equal_var=False)
        t, p_w = float(res_w.statistic), float(res_w.pvalue)
    ma = float(xa.mean()) if xa.size else math.nan
    mb = float(xb.mean()) if xb.size else math.nan
    far_m = cells[0].config.experiment.far_from_goal_m
    changes = [perception_change(c) for c in cells]
    finite = [v for v in changes if math.isfinite(v)]
    arena, perception = _levels(cells[0])
    from subsymbolic.world.sensors import SensorSuite

    return Comparison(
        condition=condition,
        arena=arena,
        perception=perception,
        seeds=sum(1 for c in cells if results[c.key]),
        readings=SensorSuite(cells[0].config.robot).size,
        perception_change=float(np.mean(finite)) if finite else math.nan,
        rbf_failures=fr,
        rbf_n=len(rbf),
        nb_failures=fn,
        nb_n=len(nb),
        rbf_rate_pct=100.0 * fr / len(rbf) if rbf else math.nan,
        nb_rate_pct=100.0 * fn / len(nb) if nb else math.nan,
        fisher_odds_ratio=odds,
        fisher_p=p_f,
        rbf_complete=int(xa.size),
        nb_complete=int(xb.size),
        rbf_actions_mean=ma,
        rbf_actions_sd=float(xa.std(ddof=1)) if xa.size >= 2 else math.nan,
        nb_actions_mean=mb,
        nb_actions_sd=float(xb.std(ddof=1)) if xb.size >= 2 else math.nan,
        actions_ratio=ma / mb if xa.size and xb.size and mb > 0 else math.nan,
        welch_t=t,
        welch_p=p_w,
        aliasing_rbf_pct=_far_pct(rbf, far_m),
        aliasing_nb_pct=_far_pct(nb, far_m),
        aliasing_all_pct=_far_pct(runs, far_m),
    )


def analyse(study: Study) -> tuple[list[Comparison], dict[str, list[dict[str, Any]]]]:
    """One :class:`Comparison` per condition (in the study's order) and every cell's results
    by cell key."""
    results = {c.key: cell_results(c) for c in study.cells}
    comparisons = []
    for ci, cond in enumerate(study.conditions):
        cells = [c for c in study.cells if c.condition_index == ci]
        comparisons.append(_compare(cond.name, cells, results))
    return comparisons, results


@dataclass(frozen=True)
class Verdict:
    """One half of the hypothesis, judged in the proposed condition."""

    claim: str
    verdict: str
    evidence: str
    plain_evidence: str


def _pct(v: float) -> str:
    return "n/a" if not math.isfinite(v) else f"{v:.1f} %"


def _p(v: float) -> str:
    if not math.isfinite(v):
        return "n/a"
    return "< 0.001" if v < 0.001 else f"{v:.3f}"


def _p_is(v: float) -> str:
    """``p = 0.012``, ``p < 0.001`` or ``p n/a``."""
    text = _p(v)
    return f"p {text}" if text[0] in "<n" else f"p = {text}"


def _failure_evidence(c: Comparison) -> str:
    return (
        f"{c.condition}: RBF {_pct(c.rbf_rate_pct)} ({c.rbf_failures}/{c.rbf_n}) vs "
        f"neighbourhood {_pct(c.nb_rate_pct)} ({c.nb_failures}/{c.nb_n}), Fisher "
        f"{_p_is(c.fisher_p)}"
    )


def _actions_evidence(c: Comparison) -> str:
    def num(v: float) -> str:
        return "n/a" if not math.isfinite(v) else f"{v:.1f}"

    ratio = "n/a" if not math.isfinite(c.actions_ratio) else f"{c.actions_ratio:.2f}"
    return (
        f"{c.condition}: RBF {num(c.rbf_actions_mean)} actions (n = {c.rbf_complete}) vs "
        f"neighbourhood {num(c.nb_actions_mean)} (n = {c.nb_complete}), ratio {ratio}, Welch "
        f"{_p_is(c.welch_p)}"
    )


def _judge(lower: bool | None, p: float) -> str:
    if lower is None or not math.isfinite(p):
        return "not testable"
    if lower and p < ALPHA:
        return "holds"
    if not lower and p < ALPHA:
        return "does not hold (the opposite is significant)"
    return "not shown (difference not significant)"


def verdicts(comparisons: Sequence[Comparison]) -> list[Verdict]:
    """The verdict of each half of the hypothesis in the proposed condition (``rich``,
    ``sonar+ir+camera``); the plain condition (``lab``, ``sonar``) is quoted beside it.

    Rule: a half *holds* when RBF is lower than neighbourhood (failure rate; mean actions of
    complete runs) and the two-sided test (Fisher; Welch) gives p < 0.05; *does not hold* when it
    is higher with p < 0.05; otherwise *not shown*. "Much" shorter is not quantified by the paper:
    the ratio of mean actions is given, not judged.
    """
    by = {(c.arena, c.perception): c for c in comparisons}
    prop = by.get(PROPOSED)
    plain = by.get(PLAIN)
    out = []
    if prop is None:
        return [
            Verdict("less failures", "not testable", "the proposed condition is missing", ""),
            Verdict("much shorter paths", "not testable", "the proposed condition is missing", ""),
        ]
    lower_f = None if not (prop.rbf_n and prop.nb_n) else prop.rbf_rate_pct < prop.nb_rate_pct
    out.append(
        Verdict(
            "less failures",
            _judge(lower_f, prop.fisher_p),
            _failure_evidence(prop),
            "" if plain is None else _failure_evidence(plain),
        )
    )
    finite = math.isfinite(prop.rbf_actions_mean) and math.isfinite(prop.nb_actions_mean)
    lower_a = prop.rbf_actions_mean < prop.nb_actions_mean if finite else None
    out.append(
        Verdict(
            "much shorter paths",
            _judge(lower_a, prop.welch_p),
            _actions_evidence(prop),
            "" if plain is None else _actions_evidence(plain),
        )
    )
    return out


# -- report ---------------------------------------------------------------------------------------


class HypothesisFiles(NamedTuple):
    """What :func:`write_hypothesis_report` wrote."""

    csv: Path
    markdown: Path
    html: Path
    figure: Path
    verdicts: tuple[Verdict, ...]


def plot_hypothesis(comparisons: Sequence[Comparison], results: dict[str, list[dict[str, Any]]],
                    study: Study, out: Path) -> Path:
    """Failure rate and mean actions per condition and planner (pooled), with 95 % intervals."""
    from matplotlib.figure import Figure

    from subsymbolic.experiment.stats import Z_95, wilson_interval
    from subsymbolic.report.arena_plot import save_figure
    from subsymbolic.report.figures import planner_colour

    planners = list(study.base_config.experiment.planners)
    fig = Figure(figsize=(8.0, 6.0), layout="constrained")
    ax_f, ax_a = fig.subplots(2, 1, sharex=True)
    width = 0.8 / max(1, len(planners))
    x = np.arange(len(comparisons))
    for j, planner in enumerate(planners):
        rates, lo, hi, means, half = [], [], [], [], []
        for ci in range(len(comparisons)):
            runs = [
                r for c in study.cells if c.condition_index == ci for r in results[c.key]
                if r["planner"] == planner
            ]
            n = len(runs)
            k = sum(1 for r in runs if not r["complete"])
            low, high = wilson_interval(k, n) if n else (math.nan, math.nan)
            rate = 100.0 * k / n if n else math.nan
            rates.append(rate)
            lo.append(rate - 100.0 * low if n else 0.0)
            hi.append(100.0 * high - rate if n else 0.0)
            acts = _actions(runs)
            means.append(float(acts.mean()) if acts.size else math.nan)
            half.append(Z_95 * float(acts.std(ddof=1)) / math.sqrt(acts.size)
                        if acts.size >= 2 else 0.0)
        pos = x + (j - (len(planners) - 1) / 2) * width
        colour = planner_colour(planner, planners)
        ax_f.bar(pos, rates, width, yerr=[lo, hi], color=colour, label=planner, capsize=3)
        ax_a.bar(pos, means, width, yerr=half, color=colour, label=planner, capsize=3)
    ax_f.set_ylabel("failure rate (%)")
    ax_f.set_ylim(0, 115)
    ax_f.set_yticks(range(0, 101, 20))
    ax_a.set_ylabel("actions per complete run")
    ax_a.set_xticks(x, [c.condition.replace(", ", "\n") for c in comparisons])
    ax_f.legend(loc="upper center", fontsize=8, frameon=False, ncols=len(planners))
    ax_f.set_title("Failure rate (Wilson 95 % CI) and actions (normal 95 % CI), pooled over tasks"
                   " and seeds", fontsize=9)
    png, _ = save_figure(fig, out)
    return png


def _num(v: float, digits: int = 1) -> str:
    return "n/a" if not math.isfinite(v) else f"{v:.{digits}f}"


def write_hypothesis_report(study: Study) -> HypothesisFiles:
    """Write ``hypothesis.csv``, ``figures/hypothesis.png`` (and PDF), ``hypothesis.md`` and a
    self-contained ``hypothesis.html`` into the study directory, each atomically."""
    from subsymbolic.experiment import stats
    from subsymbolic.io import atomic_write_text
    from subsymbolic.report.blocks import Bullets, Heading, Image, Paragraph, Report
    from subsymbolic.report.render import render_html, render_markdown
    from subsymbolic.report.study_report import write_study_csv
    from subsymbolic.report.tables import Table, actions_block, failure_block

    comparisons, results = analyse(study)
    judged = verdicts(comparisons)
    root = study.path
    csv_path = write_study_csv([c.to_record() for c in comparisons], root / "hypothesis.csv")
    png = plot_hypothesis(comparisons, results, study, root / "figures" / "hypothesis.png")
    exp = study.base_config.experiment
    planners = tuple(exp.planners)
    done = study.done()

    rep = Report("The paper's hypothesis, tested")
    rep.add(Heading("The paper's hypothesis, tested: arena x perception", 1))
    rep.add(Paragraph(
        "Pisokas & Nehmzow (section 5): \"the RBF-planner will result in less failures and much "
        "shorter paths compared to the neighbourhood-planner when operating in environments where "
        "small changes in the robot's physical location often cause large changes on its sensory "
        "perception and vice versa\", to be tested in an environment richer in perceptual clues "
        "with infrared range detectors and a colour camera added. This 2 x 2 design separates the "
        "two changes: arena **lab** / **rich** x perception **sonar** / **sonar+ir+camera**. "
        f"Each condition is a whole pipeline per seed (seeds {', '.join(map(str, study.seeds))}):"
        f" exploration of {study.base_config.exploration.steps} steps, a "
        f"{study.base_config.som.rows}x{study.base_config.som.cols} map, {exp.tasks} tasks x "
        f"{exp.runs} runs x {len(planners)} planners, time limit {exp.time_limit_s:g} s. "
        f"{len(done & {c.key for c in study.cells})} of {len(study.cells)} cells are finished."
    ))
    rep.add(Heading("Verdict", 2))
    rep.add(Table(
        ("half of the hypothesis", "verdict (rich, sonar+ir+camera)", "evidence",
         "plain condition (lab, sonar)"),
        tuple((v.claim, v.verdict, v.evidence, v.plain_evidence) for v in judged),
        f"Rule: a half holds when RBF is lower than neighbourhood and the two-sided test (Fisher "
        f"exact on failures, Welch t on actions of complete runs; all tasks and seeds pooled) "
        f"gives p < {ALPHA:g}; does not hold when it is higher with p < {ALPHA:g}; otherwise not "
        "shown. 'Much' is not quantified by the paper: the ratio of mean actions is reported, not "
        "judged.",
    ))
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
                _p(c.fisher_p),
                f"{_num(c.rbf_actions_mean)} ± {_num(c.rbf_actions_sd)} (n {c.rbf_complete})",
                f"{_num(c.nb_actions_mean)} ± {_num(c.nb_actions_sd)} (n {c.nb_complete})",
                _num(c.actions_ratio, 2),
                _p(c.welch_p),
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
    for ci, cond in enumerate(study.conditions):
        for cell in (c for c in study.cells if c.condition_index == ci):
            runs = results[cell.key]
            rep.add(Heading(f"{cond.name} (seed {cell.seed})", 2))
            if not runs:
                rep.add(Paragraph("No results yet."))
                continue
            n_tasks = cell.config.experiment.tasks
            t1 = stats.failure_table(runs, planners, n_tasks)
            t2 = stats.actions_table(runs, planners, n_tasks)
            rep.add(Paragraph(
                f"Run directory **{cell.path.relative_to(root)}** (subsymbolic report on it gives "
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
        "P-values are uncorrected, as in the paper; one condition's verdict is one test per half.",
    )))
    md = atomic_write_text(root / "hypothesis.md", render_markdown(rep))
    page = atomic_write_text(root / "hypothesis.html", render_html(rep, root))
    return HypothesisFiles(csv_path, md, page, png, tuple(judged))

