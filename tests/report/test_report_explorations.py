"""The report over several explorations: "holds in k of N", Tables 1 and 2 pooled beside the
root seed's under both readings, the first screen's line, and one rule on every page."""

from __future__ import annotations

import math
import re
from pathlib import Path
from types import SimpleNamespace
from typing import Any

import numpy as np
import pytest
from report_rundir import (
    FAR_M,
    N_TASKS,
    PLANNERS,
    add_exploration,
    build_run_dir,
    report_config,
    synthetic_results,
)
from scipy import stats as sps

from subsymbolic.config import Config, ExperimentConfig
from subsymbolic.experiment.claims import claim_table
from subsymbolic.experiment.hypothesis_stats import Comparison, seeded_runs, verdicts
from subsymbolic.experiment.judge import CLAIM_RULE
from subsymbolic.experiment.success import GOAL_UNIT, arrival_reading, arrived
from subsymbolic.report import report as report_module
from subsymbolic.report.blocks import Report
from subsymbolic.report.hypothesis_report import CellRuns, HypothesisPage, write_hypothesis_page
from subsymbolic.report.render import render_markdown
from subsymbolic.report.report import headline, write_report
from subsymbolic.report.sections.claims import first_screen
from subsymbolic.report.study_report import claims_blocks, study_claims
from subsymbolic.studies.design import grid

#: The second exploration's seed.
OTHER = 777


def other_results() -> list[dict[str, Any]]:
    """The second exploration: the same pattern, but every failure of the original planner a
    stop for want of a plan, and one more failure of the RBF planner in task 1."""
    out = []
    for r in synthetic_results():
        r = dict(r)
        if r["planner"] == "original" and not r["complete"]:
            r["reason"] = "no-plan"
        if r["planner"] == "rbf" and r["task"] == 1 and r["run"] == 2:
            r["complete"], r["reason"] = False, "timeout"
        out.append(r)
    return out


@pytest.fixture(scope="module")
def two(tmp_path_factory: pytest.TempPathFactory, tiny_model_dir: Path) -> dict[str, Any]:
    """A tiny run directory with a second exploration, its report written."""
    run = build_run_dir(tmp_path_factory.mktemp("explorations"), tiny_model_dir)
    add_exploration(run, OTHER, other_results())
    md, _ = write_report(run)
    return {"run": run, "md_text": md.read_text(encoding="utf-8")}


def _section(text: str, heading: str, end: str = "\n#") -> str:
    return text.split(heading)[1].split(end)[0]


def _rows(part: str) -> list[list[str]]:
    return [[c.strip() for c in re.split(r"(?<!\\)\|", line.strip())[1:-1]]
            for line in part.splitlines() if line.startswith("| ")][1:]


def test_the_claim_table_says_in_how_many_explorations_each_claim_holds(
        two: dict[str, Any]) -> None:
    text = two["md_text"]
    seed = report_config().seed
    assert f"pooled over **2 explorations** (seeds {seed}, {OTHER};" in text
    first = _section(text, "## Did it reproduce?\n\n").split("\n\n")[0]
    runs = synthetic_results() + other_results()
    k = sum(1 for r in runs if not r["complete"])
    # 4 runs a cell: too few for any ordering to be significant
    assert first.startswith(f"**None of the paper's orderings holds. Failures "
                            f"{100 * k / len(runs):.0f} % of {len(runs)} runs (goal unit ")
    assert first.endswith("The verdict rests on 2 explorations.**")
    for heading in ("### Goal unit reached", "### Arrived"):
        rows = {r[0]: r for r in _rows(_section(text, heading))}
        assert len(rows) == 18
        for claim, cells in rows.items():
            n = "1" if "Fig. 6" in claim else "2"  # the sweep is the root exploration's alone
            assert re.fullmatch(rf"[0-{n}] of {n}", cells[6]), (claim, cells[6])
    # all of the second exploration's original failures are no-plan stops, not the root's
    goal = {r[0]: r for r in _rows(_section(text, "### Goal unit reached"))}
    stops = goal["The original planner's failures are all stops for want of a plan (§4.3)"]
    timeouts = sum(1 for r in synthetic_results()
                   if r["planner"] == "original" and r["reason"] == "timeout")
    assert stops[4:7] == ["does not hold", f"{timeouts} failure(s) end otherwise (timeout)",
                          "1 of 2"]
    assert text.count(CLAIM_RULE) == 2


def _failed(runs: list[dict[str, Any]], t: int, p: str, reading: Any) -> tuple[int, int]:
    cell = [r for r in runs if r["task"] == t and r["planner"] == p]
    return sum(1 for r in cell if not reading.success(r)), len(cell)


def test_tables_1_and_2_give_the_root_beside_the_pooled_under_both_readings(
        two: dict[str, Any]) -> None:
    text = two["md_text"]
    root, other = synthetic_results(), other_results()
    arrive = arrival_reading(report_config().experiment)
    t_factor = float(sps.t.ppf(0.975, 1))
    table1 = _section(text, "## Table 1 and Figure 8", "\n## ")
    table2 = _section(text, "## Table 2 and Figure 9", "\n## ")
    for reading, heading in ((GOAL_UNIT, "### Goal unit reached"), (arrive, "### Arrived")):
        rows = _rows(_section(table1, heading))
        assert [r[0] for r in rows] == [str(t) for t in range(1, N_TASKS + 1)]
        for t, cells in enumerate(rows, start=1):
            for j, p in enumerate(PLANNERS):
                k1, n1 = _failed(root, t, p, reading)
                k2, n2 = _failed(other, t, p, reading)
                mine = cells[1 + 5 * j: 6 + 5 * j]
                assert mine[0] == f"{100 * k1 / n1:.1f} ({k1}/{n1})"
                assert mine[2] == f"{100 * (k1 + k2) / (n1 + n2):.1f} ({k1 + k2}/{n1 + n2})"
                rates = np.array([100 * k1 / n1, 100 * k2 / n2])
                half = t_factor * rates.std(ddof=1) / math.sqrt(2)
                lo, hi = max(0.0, rates.mean() - half), min(100.0, rates.mean() + half)
                assert mine[3] == f"{lo:.1f}–{hi:.1f}"
        # Table 2: the mean of the successful runs, root and pooled
        rows2 = _rows(_section(table2, heading))
        means = [r for r in rows2 if r[1] == "mean"]
        for t, cells in enumerate(means, start=1):
            for j, p in enumerate(PLANNERS):
                a1, a2 = ([r["actions"] for r in runs
                           if r["task"] == t and r["planner"] == p and reading.success(r)]
                          for runs in (root, other))
                assert cells[2 + 4 * j] == (f"{np.mean(a1):.1f}" if a1 else "n/a")
                assert cells[3 + 4 * j] == (f"{np.mean(a1 + a2):.1f}" if a1 + a2 else "n/a")
    # the arrival reading counts the complete runs that ended away from the goal as failures
    far = [r for r in root if r["complete"] and r["final_distance_m"] > FAR_M]
    assert far and all(not arrive.success(r) for r in far)
    assert "fig8_failure_arrived.png" in table1 and "fig9_actions_arrived.png" in table2
    assert (two["run"] / "figures" / "fig8_failure_arrived.png").is_file()


def test_the_terminal_gets_the_report_s_first_line(two: dict[str, Any],
                                                   monkeypatch: pytest.MonkeyPatch) -> None:
    line = headline(two["run"])  # as the report of this process wrote it
    assert f"**{line}**" in two["md_text"]
    assert "\n" not in line and "*" not in line
    monkeypatch.setattr(report_module, "_HEADLINES", {})  # another process: made from the files
    assert headline(two["run"]) == line


def _runs(planner: str, seed: int, task: int, n: int, fails: int, far: int) -> list[dict[str, Any]]:
    """``n`` runs: the first ``fails`` failed, the next ``far`` complete 2 m from the goal."""
    return [{"seed": seed, "task": task, "planner": planner, "run": i + 1,
             "complete": i >= fails, "reason": "goal" if i >= fails else "timeout",
             "actions": 5 + i % 3, "final_distance_m": 2.0 if i < fails + far else 0.1,
             "final_heading_error_deg": 5.0} for i in range(n)]


def test_the_first_line_on_constructed_data() -> None:
    runs = []
    for seed in (1, 2):
        runs += _runs("original", seed, 1, 20, 18, 0) + _runs("neighbourhood", seed, 1, 20, 2, 3)
    planners = ("original", "neighbourhood")
    arrive = arrival_reading(ExperimentConfig())
    tables = [claim_table(runs, planners, 1, r) for r in (GOAL_UNIT, arrive)]
    line = first_screen(tables, runs, planners, 1, arrive)
    # 40 runs each: 36 and 4 failed, and 6 of the neighbourhood's 36 complete runs ended 2 m
    # away (46 of 80 did not arrive); the paper's task 1: (36 + 9) / 2 = 22.5 %
    assert line == (
        "Holds under both readings: the original planner fails most, in all cases; the "
        "neighbourhood planner fails far less than the original. Failures "
        "50 % of 80 runs (goal unit reached; arrived: 58 %) against the paper's 22 % (Table 1, "
        "same tasks and planners). 6 of 40 complete runs (15 %) did not arrive. The verdict "
        "rests on 2 explorations."
    )
    # with every run failed, nothing holds
    failing = [{**r, "complete": False, "reason": "timeout"} for r in runs]
    tables = [claim_table(failing, planners, 1, r) for r in (GOAL_UNIT, arrive)]
    line = first_screen(tables, failing, planners, 1, arrive)
    assert line.startswith("None of the paper's orderings holds. Failures 100 % of 80 runs")
    assert "0 of 0 complete runs (n/a) did not arrive" in line
    # an ordering that holds under one reading only is named as such
    some = [{**r, "final_distance_m": 2.0} if r["planner"] == "neighbourhood" and r["run"] > 10
            else r for r in runs]
    tables = [claim_table(some, planners, 1, r) for r in (GOAL_UNIT, arrive)]
    line = first_screen(tables, some, planners, 1, arrive)
    assert line.startswith("Holds only with the goal unit reached: the original planner fails "
                           "most, in all cases; the neighbourhood planner fails far less than "
                           "the original. Failures 50 % of 80 runs (goal unit reached; arrived: "
                           "82 %)")


def test_the_first_line_counts_the_paper_planners_runs_only_beside_a_control() -> None:
    # the random-guess control beside the paper's planners: 20 runs, all complete, 12 of them
    # 2 m from the goal -- neither its failures nor its complete runs enter the line's counts
    runs = (_runs("original", 1, 1, 20, 18, 0) + _runs("neighbourhood", 1, 1, 20, 2, 3)
            + _runs("rbf_random", 1, 1, 20, 0, 12))
    planners = ("original", "neighbourhood", "rbf_random")
    arrive = arrival_reading(ExperimentConfig())
    tables = [claim_table(runs, planners, 1, r) for r in (GOAL_UNIT, arrive)]
    line = first_screen(tables, runs, planners, 1, arrive)
    assert ("Failures 50 % of 40 runs of the paper's planners (goal unit reached; arrived: 58 %) "
            "against the paper's 22 %") in line
    assert "3 of 20 complete runs (15 %) did not arrive" in line
    # without a planner of the paper's, the line counts every planner's runs
    line = first_screen([claim_table(runs[40:], ("rbf_random",), 1, r)
                         for r in (GOAL_UNIT, arrive)], runs[40:], ("rbf_random",), 1, arrive)
    assert "Failures 0 % of 20 runs (goal unit reached; arrived: 60 %). 12 of 20" in line


def test_the_rbf_planners_place_is_read_against_the_papers_two_other_planners() -> None:
    from types import SimpleNamespace
    from typing import cast

    from subsymbolic.report.sections import ReportInputs
    from subsymbolic.report.sections.front import _pattern_sentence

    # failure rates: original 90 %, neighbourhood 10 %, rbf 50 %, the control 40 %
    runs = (_runs("original", 1, 1, 20, 18, 0) + _runs("neighbourhood", 1, 1, 20, 2, 0)
            + _runs("rbf", 1, 1, 20, 10, 0) + _runs("rbf_random", 1, 1, 20, 8, 0))
    planners = ("original", "neighbourhood", "rbf", "rbf_random")
    inputs = cast(ReportInputs, SimpleNamespace(results=runs, planners=planners, n_tasks=1))
    text = _pattern_sentence(inputs)
    assert text.startswith("In this run the RBF planner's failure rate, 50.0 %, lies between "
                           "original's 90.0 % and neighbourhood's 10.0 %;")
    assert "rbf_random" not in text
    # without the paper's two others, the planners that ran are the others
    inputs = cast(ReportInputs, SimpleNamespace(results=runs[40:], planners=planners[2:],
                                                n_tasks=1))
    assert _pattern_sentence(inputs).startswith(
        "In this run the RBF planner's failure rate, 50.0 %, is at or above rbf_random's 40.0 %")


def test_the_rule_is_the_same_on_the_report_the_study_and_the_hypothesis_page(
        two: dict[str, Any], tmp_path: Path) -> None:
    assert CLAIM_RULE in two["md_text"]
    # the study page: the claims of each condition, pooled over its seeds
    config = report_config()
    results = synthetic_results()
    study = SimpleNamespace(
        conditions=tuple(grid([])), cells=[SimpleNamespace(condition_index=0, config=config)],
        runs=lambda: {1: [*({**r, "seed": 1} for r in results),
                          *({**r, "seed": 2} for r in other_results())]})
    claims = study_claims(study)
    assert [t.reading.key for t in claims["base"]] == ["goal-unit", "arrived"]
    study_md = render_markdown(Report("s", claims_blocks(claims)))
    assert study_md.count(CLAIM_RULE) == 2
    row = next(ln for ln in study_md.splitlines() if ln.startswith("| The original planner's "
                                                                    "failures are all stops"))
    assert row.endswith("| does not hold (1 of 2 seeds) |")
    # the hypothesis page: its verdict table
    cells = [("rich, sonar+ir+camera", s, tuple(_runs("rbf", s, 1, 20, 2, 0)
                                              + _runs("neighbourhood", s, 1, 20, 15, 0)))
             for s in (1, 2)]
    nan: dict[str, Any] = {f: math.nan for f in Comparison.__dataclass_fields__}
    comparison = Comparison(**{**nan, "condition": "rich, sonar+ir+camera", "arena": "rich",
                               "perception": "sonar+ir+camera", "seeds": 2, "readings": 56,
                               "rbf_failures": 4, "rbf_n": 40, "nb_failures": 30, "nb_n": 40,
                               "rbf_complete": 36, "nb_complete": 10})
    judged = verdicts([comparison], seeded_runs((c, s, r) for c, s, r in cells), 1,
                      Config().experiment)
    assert [v.verdict for v in judged] == ["holds", "holds"]
    page = HypothesisPage(
        root=tmp_path, base=Config(), seeds=(1, 2), cells_total=2, cells_done=2,
        comparisons=(comparison,), verdicts=tuple(judged),
        cells=tuple(CellRuns(c, 0, s, Path(f"cells/{s}"), 1, r) for c, s, r in cells),
        models=(), arrivals=(), guesses=())
    files = write_hypothesis_page(page)
    assert files.markdown.read_text(encoding="utf-8").count(CLAIM_RULE) == 1
    assert all(t.rule is CLAIM_RULE for t in claims["base"])
    assert arrived({"complete": True, "final_distance_m": 0.1, "final_heading_error_deg": 5.0},
                   config.experiment)
