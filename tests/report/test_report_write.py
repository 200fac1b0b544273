"""write_report on a tiny run directory: files, tables, embedded figures, CSV numbers, errors."""

from __future__ import annotations

import base64
import math
import re
import statistics
from pathlib import Path
from typing import Any

import numpy as np
import pytest
from report_rundir import (
    FAR_M,
    N_RUNS,
    N_TASKS,
    PLANNERS,
    TASKS,
    build_run_dir,
    report_config,
    synthetic_results,
)

from subsymbolic.experiment.judge import CLAIM_RULE
from subsymbolic.experiment.stats import PAPER_ACTIONS, PAPER_FAILURE_RATE, Z_95
from subsymbolic.experiment.success import arrived
from subsymbolic.model import Model
from subsymbolic.report.figures import read_csv
from subsymbolic.report.report import write_report


@pytest.fixture(scope="module")
def written(tmp_path_factory: pytest.TempPathFactory, tiny_model_dir: Path) -> dict[str, Any]:
    """One tiny run directory with its report written (shared: rendering takes seconds)."""
    run = build_run_dir(tmp_path_factory.mktemp("report"), tiny_model_dir)
    steps: list[str] = []
    md, html = write_report(run, progress=steps.append)
    return {
        "run": run,
        "md": md,
        "html": html,
        "md_text": md.read_text(encoding="utf-8"),
        "html_text": html.read_text(encoding="utf-8"),
        "steps": steps,
    }


def _cells(results: list[dict[str, Any]], task: int, planner: str) -> list[dict[str, Any]]:
    return [r for r in results if r["task"] == task and r["planner"] == planner]


# ------------------------------------------------------------------------------ files, content


def test_writes_both_reports_and_reports_progress(written: dict[str, Any]) -> None:
    run = written["run"]
    assert written["md"] == run / "report.md"
    assert written["html"] == run / "report.html"
    assert written["steps"][0] == "reading the run directory"
    assert written["steps"][-1] == "writing the report"
    for stem in ("tasks", "map", "fig6_rbf_sweep", "fig7_rbf_training", "fig8_failure",
                 "fig9_actions"):
        for suffix in (".png", ".pdf", ".csv"):
            assert (run / "figures" / f"{stem}{suffix}").is_file(), stem + suffix
    for task in TASKS:
        for p in PLANNERS:
            assert (run / "figures" / f"run_t{task.number}_{p}.png").is_file()


def test_markdown_has_every_section(written: dict[str, Any]) -> None:
    text = written["md_text"]
    for heading in ("Did it reproduce?", "What was run", "Summary", "Tasks",
                    "The map and the action-links", "RBF perception predictors",
                    "Table 1 and Figure 8", "Table 2 and Figure 9", "Statistical tests",
                    "Perceptual aliasing", "Why runs ended", "Why runs fail",
                    "Example trajectories", "Timings", "How to read this"):
        assert re.search(rf"^## {re.escape(heading)}", text, re.M), heading
    assert "Welch t-tests" in text and "Fisher exact tests" in text
    # every figure is linked relative to the run directory and exists
    links = re.findall(r"!\[[^\]]*\]\(([^)]+)\)", text)
    assert len(links) == 9 + N_TASKS * len(PLANNERS)
    for link in links:
        assert (written["run"] / link).is_file()


def test_config_summary_comes_from_the_run_directory(written: dict[str, Any],
                                                     tiny_model_dir: Path) -> None:
    text = written["md_text"]
    model = Model.load(tiny_model_dir)
    assert model.predictor is not None
    expected_runs = N_TASKS * N_RUNS * len(PLANNERS)
    assert f"{N_TASKS} tasks × {N_RUNS} runs × {len(PLANNERS)} planners" in text
    assert f"= {expected_runs} runs; {expected_runs} stored" in text
    assert f"{model.som.rows}x{model.som.cols} toroidal" in text
    assert f"{model.experience.n_resets} resets" in text
    assert f"{model.summary()['links']}" in text
    for row in model.predictor.report():
        assert f"| {row['action']} | {row['hidden_units']} |" in text
        assert f"{row['val_rms']:.4f}" in text


def test_table1_has_our_rates_beside_the_papers(written: dict[str, Any]) -> None:
    text = written["md_text"]
    results = synthetic_results()
    for t in range(1, N_TASKS + 1):
        line = next(ln for ln in text.splitlines()
                    if re.match(rf"^\| {t} \| [0-9.]+ \([0-9]+/[0-9]+\) \|", ln))
        cells = [c.strip() for c in line.strip().strip("|").split("|")]
        for j, p in enumerate(PLANNERS):
            cell = _cells(results, t, p)
            k = sum(not r["complete"] for r in cell)
            assert cells[1 + 3 * j] == f"{100 * k / len(cell):.1f} ({k}/{len(cell)})"
            assert cells[3 + 3 * j] == f"{PAPER_FAILURE_RATE[t][p]:.0f}"


def test_table2_means_and_sds(written: dict[str, Any]) -> None:
    text = written["md_text"]
    results = synthetic_results()
    for t in range(1, N_TASKS + 1):
        for p in PLANNERS:
            acts = [r["actions"] for r in _cells(results, t, p) if r["complete"]]
            assert f"{statistics.mean(acts):.1f}" in text
            if len(acts) > 1:
                assert f"{statistics.stdev(acts):.1f}" in text
            assert f"{PAPER_ACTIONS[t][p][0]:.1f}" in text


def test_aliasing_and_reasons_counts(written: dict[str, Any]) -> None:
    text = written["md_text"]
    results = synthetic_results()
    complete = [r for r in results if r["complete"]]
    far = [r for r in complete if r["final_distance_m"] > FAR_M]
    assert f"**{len(far)} of {len(complete)} complete runs** ended farther than {FAR_M:g} m" in text
    for p in PLANNERS:
        mine = [r for r in results if r["planner"] == p]
        counts = [sum(r["reason"] == x for r in mine) for x in ("goal", "no-plan", "timeout")]
        assert f"| all | {p} | {len(mine)} | {' | '.join(map(str, counts))} |" in text


def _claim_rows(text: str, heading: str) -> dict[str, list[str]]:
    """The rows of the claim table under ``### heading...``, by claim, as cells."""
    part = text.split(f"### {heading}")[1].split("\n#")[0]
    rows = {}
    for line in part.splitlines():
        if line.startswith("| ") and not line.startswith("| claim"):
            cells = [c.strip() for c in re.split(r"(?<!\\)\|", line.strip())[1:-1]]
            rows[cells[0]] = cells
    return rows


def test_the_verdict_comes_first_and_reads_the_runs(written: dict[str, Any]) -> None:
    text = written["md_text"]
    headings = re.findall(r"^## (.+)$", text, re.M)
    assert headings[:3] == ["Did it reproduce?", "How to read this",
                            "The paper's claims, judged"]
    results = synthetic_results()
    failed = {p: [sum(not r["complete"] for r in _cells(results, t, p))
                  for t in range(1, N_TASKS + 1)] for p in PLANNERS}
    # 4 runs a cell: Fisher's test is significant only for 4 failures against 0, which this
    # pattern never has, so the rule can show neither direction of "fails most"
    assert all(abs(a - b) < N_RUNS for a, b in zip(*failed.values(), strict=True))
    goal = _claim_rows(text, "Goal unit reached")
    most = goal["The original planner fails most, in all cases (§4.3)"]
    k_o, k_r = sum(failed["original"]), sum(failed["rbf"])
    n = N_TASKS * N_RUNS
    def per_task(p: str) -> str:  # one exploration: the rates of its tasks beside the pooled
        return " / ".join(f"{100 * k / N_RUNS:.0f}" for k in failed[p])

    assert most[1] == (f"original {100 * k_o / n:.0f} % ({k_o}/{n}) ({per_task('original')}); "
                       f"rbf {100 * k_r / n:.0f} % ({k_r}/{n}) ({per_task('rbf')})")
    assert most[4] == "not shown" and most[5].startswith("no significant difference (CMH p")
    assert f"{k_o}/{n} vs {k_r}/{n} failed" in most[5]
    assert most[6] == "0 of 1"
    # the neighbourhood planner was not run: its claims cannot be tested
    hood = goal["The neighbourhood planner fails far less than the original (§4.3, §5)"]
    assert hood[4:6] == ["not shown", "not run: neighbourhood"]
    # the original planner's failures end both ways in this pattern: "all no-plan" fails
    reasons = {r["reason"] for r in results if r["planner"] == "original" and not r["complete"]}
    assert reasons == {"no-plan", "timeout"}
    stops = goal["The original planner's failures are all stops for want of a plan (§4.3)"]
    assert stops[4] == "does not hold" and stops[6] == "0 of 1"
    # the sentence counts the table's verdicts under the engine's rule, for each reading
    arrived = _claim_rows(text, "Arrived")
    counts = []
    for rows in (goal, arrived):
        verdicts = [cells[4] for cells in rows.values()]
        counts.append(f"{verdicts.count('holds')} hold, {verdicts.count('does not hold')} do not "
                      f"hold, {verdicts.count('not shown')} not shown")
    assert (f"Of the paper's {len(goal)} claims, goal unit reached: {counts[0]}; arrived: "
            f"{counts[1]}.") in text
    assert "**The verdict rests on one exploration** (seed " in text
    assert "The verdict rests on one exploration only.**" in text  # the first line says it too
    assert "hold in only some" not in text
    assert text.count(CLAIM_RULE) == 2  # under both claim tables
    # with one other planner the RBF planner cannot lie between others: nothing may say so
    assert len(PLANNERS) == 2 and "lies between" not in text and "in between" not in text
    assert "In this run the RBF planner's failure rate" in text


def test_why_runs_fail_counts_the_mechanisms(written: dict[str, Any]) -> None:
    text = written["md_text"]
    section = text.split("## Why runs fail")[1].split("\n## ")[0]
    results = synthetic_results()
    for p in PLANNERS:
        mine = [r for r in results if r["planner"] == p]
        units = [u for r in mine for u in r["units"]]
        unmapped = 100 * sum(u == 10_000 for u in units) / len(units)
        held = 100 * sum(r["link_matches"] for r in mine) / sum(r["actions"] for r in mine)
        pairs = [(a, b) for r in mine
                 for a, b in zip(r["actions_taken"][:-1], r["actions_taken"][1:], strict=True)]
        reversals = 100 * sum(b == a ^ 1 for a, b in pairs) / len(pairs)
        complete = [r for r in mine if r["complete"]]
        aliased = 100 * sum(r["final_distance_m"] > FAR_M for r in complete) / len(complete)
        per_action = sum(r["sim_time_s"] for r in mine) / sum(r["actions"] for r in mine)
        line = next(ln for ln in section.splitlines() if ln.startswith(f"| all | {p} |"))
        cells = [c.strip() for c in line.strip().strip("|").split("|")]
        assert cells[7] == f"{unmapped:.1f}" and cells[8] == f"{held:.1f}"
        assert cells[10] == f"{reversals:.1f}" and cells[11] == f"{aliased:.1f}"
        limit = report_config().experiment.time_limit_s
        assert cells[12] == f"{per_action:.2f}" and cells[13] == f"{limit / per_action:.0f}"
        failed = len(mine) - len(complete)
        assert f"{p} failed {failed} times" in section
    assert "(figures/diagnostics.png)" in section
    assert (written["run"] / "figures" / "diagnostics.csv").is_file()


def test_why_runs_ended_counts_the_guesses(written: dict[str, Any]) -> None:
    text = written["md_text"]
    for p in PLANNERS:
        mine = [r for r in synthetic_results() if r["planner"] == p]
        guessed = sum(r["guesses"] for r in mine)
        on_plans = sum(r["guess_plans"] for r in mine)
        missing = sum(r["missing_paths"] for r in mine)
        runs = sum(r["guesses"] > 0 for r in mine)
        assert f"| {guessed} | {on_plans} | {missing} | {runs} of {len(mine)} |" in text


def test_timings_and_simulated_speed(written: dict[str, Any]) -> None:
    text = written["md_text"]
    results = synthetic_results()
    sim = sum(r["sim_time_s"] for r in results)
    wall = sum(r["wall_s"] for r in results)
    assert "| explore | 1.5 s |" in text and "| train | 2.5 s |" in text
    assert f"{sim / wall:.1f} simulated seconds per wall-clock second of one worker" in text
    assert f"{sim / 4.0:.1f} simulated seconds per wall-clock second (all workers)" in text


# ------------------------------------------------------------------------------ HTML


def test_html_is_self_contained_with_embedded_pngs(written: dict[str, Any]) -> None:
    page = written["html_text"]
    uris = re.findall(r'src="data:image/png;base64,([A-Za-z0-9+/=]+)"', page)
    assert len(uris) == 9 + N_TASKS * len(PLANNERS)
    assert all(base64.b64decode(u)[:8] == b"\x89PNG\r\n\x1a\n" for u in uris)
    assert 'src="figures/' not in page and "<link" not in page
    md_tables = sum(ln.startswith("|---") for ln in written["md_text"].splitlines())
    assert page.count("<table>") == md_tables
    assert "<th>task</th>" in page and "Welch t-tests" in page
    # same figure bytes as on disk
    png = (written["run"] / "figures" / "fig8_failure.png").read_bytes()
    assert base64.b64encode(png).decode() in uris


# ------------------------------------------------------------------------------ figure CSVs


def test_fig8_csv_holds_rates_and_wilson_intervals(written: dict[str, Any]) -> None:
    rows = read_csv(written["run"] / "figures" / "fig8_failure.csv")
    results = synthetic_results()
    assert len(rows) == N_TASKS * len(PLANNERS)
    for row in rows:
        t, p = int(row["task"]), row["planner"]
        cell = _cells(results, t, p)
        n, k = len(cell), sum(not r["complete"] for r in cell)
        assert (int(row["n"]), int(row["failures"])) == (n, k)
        assert float(row["rate_pct"]) == pytest.approx(100 * k / n)
        assert float(row["paper_pct"]) == PAPER_FAILURE_RATE[t][p]
        # Wilson bounds are the roots of (phat - q)^2 = z^2 q (1 - q) / n
        phat = k / n
        for bound in (float(row["ci_low_pct"]) / 100, float(row["ci_high_pct"]) / 100):
            assert (phat - bound) ** 2 == pytest.approx(Z_95**2 * bound * (1 - bound) / n,
                                                        abs=1e-12)
        assert float(row["ci_low_pct"]) <= float(row["rate_pct"]) <= float(row["ci_high_pct"])


def test_fig9_csv_holds_means_and_sds(written: dict[str, Any]) -> None:
    rows = read_csv(written["run"] / "figures" / "fig9_actions.csv")
    results = synthetic_results()
    for row in rows:
        t, p = int(row["task"]), row["planner"]
        acts = [r["actions"] for r in _cells(results, t, p) if r["complete"]]
        assert int(row["n_complete"]) == len(acts)
        assert float(row["mean"]) == pytest.approx(np.mean(acts))
        if len(acts) > 1:
            assert float(row["sd"]) == pytest.approx(np.std(acts, ddof=1))
        else:
            assert row["sd"] == ""
        assert (float(row["paper_mean"]), float(row["paper_sd"])) == PAPER_ACTIONS[t][p]


def test_map_csv_matches_the_model(written: dict[str, Any], tiny_model_dir: Path) -> None:
    model = Model.load(tiny_model_dir)
    rows = read_csv(written["run"] / "figures" / "map.csv")
    assert len(rows) == model.som.n_units
    umat = model.som.u_matrix()
    for row in rows:
        u = int(row["unit"])
        assert (int(row["row"]), int(row["col"])) == model.som.unit_coords(u)
        assert int(row["in_degree"]) == model.links.in_degree[u]
        assert int(row["out_degree"]) == model.links.out_degree[u]
        assert float(row["u_matrix"]) == pytest.approx(umat.flat[u])
    no_in = [int(r["unit"]) for r in rows if r["no_incoming"] == "true"]
    assert no_in == model.links.units_without_incoming().tolist()


def test_tasks_csv_and_example_runs(written: dict[str, Any]) -> None:
    fig = written["run"] / "figures"
    rows = read_csv(fig / "tasks.csv")
    for row, task in zip(rows, TASKS, strict=True):
        assert int(row["task"]) == task.number
        assert float(row["goal_heading_deg"]) == pytest.approx(math.degrees(task.goal[2]))
    results = synthetic_results()
    for task in TASKS:
        for p in PLANNERS:
            cell = sorted(_cells(results, task.number, p), key=lambda r: r["run"])
            chosen = next((r for r in cell if r["complete"]), cell[0])
            traj = read_csv(fig / f"run_t{task.number}_{p}.csv")
            assert len(traj) == chosen["actions"] + 1
            assert float(traj[-1]["x_m"]) == pytest.approx(chosen["trajectory"][-1][0])
            assert f"Task {task.number}, {p}, run {chosen['run']} (" in written["md_text"]


def test_fig6_redrawn_from_the_sweep_table(written: dict[str, Any]) -> None:
    rows = read_csv(written["run"] / "figures" / "fig6_rbf_sweep.csv")
    source = read_csv(written["run"] / "rbf_sweep.csv")
    assert [r["val_rms"] for r in rows] == [r["val_rms"] for r in source]
    assert "Figure 6 was not produced" not in written["md_text"]


def test_example_runs_are_chosen_among_the_runs_that_arrived(written: dict[str, Any]) -> None:
    text = written["md_text"]
    arrival = report_config().experiment
    for task in TASKS:
        for p in PLANNERS:
            cell = sorted(_cells(synthetic_results(), task.number, p), key=lambda r: r["run"])
            came = [r for r in cell if arrived(r, arrival)]
            done = [r for r in cell if r["complete"]]
            if came:
                why = f"run {came[0]['run']} (first run that arrived)"
            elif done:
                why = (f"run {done[0]['run']} (no run arrived: first complete run, an aliased "
                       f"arrival {done[0]['final_distance_m']:.2f} m from the goal)")
            else:
                why = "run 1 (no run complete: first run)"
            assert f"![Task {task.number}, {p}, {why}.]" in text
