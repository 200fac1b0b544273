"""``subsymbolic hypothesis``: the 2 x 2 design, the comparisons, the verdict rule, the report,
resuming and the executors."""

from __future__ import annotations

import dataclasses
import math
from pathlib import Path
from typing import Any

import pytest

from cli_helpers import invoke_bad, invoke_ok
from subsymbolic.config import Config, ExperimentConfig, load_config
from subsymbolic.experiment.executors import Execution
from subsymbolic.experiment.hypothesis_stats import (
    ALPHA,
    Comparison,
    arrivals_within,
    interaction_test,
    verdicts,
)
from subsymbolic.pipeline import RunDirectory
from subsymbolic.studies.design import study_seeds
from subsymbolic.studies.hypothesis import (
    analyse,
    hypothesis_conditions,
    hypothesis_study,
    write_hypothesis_report,
)
from subsymbolic.studies.study import Study
from tiny_setup import TINY_OVERRIDES

#: The tiny configuration, smaller still: four whole pipelines in a few seconds.
OVERRIDES = [*TINY_OVERRIDES, "exploration.steps=300", "som.rows=6", "som.cols=6"]


def _tiny() -> Config:
    return load_config(overrides=OVERRIDES)


def _runs(study: Study) -> dict[str, list[dict[str, Any]]]:
    out = {}
    for cell in study.cells:
        results = RunDirectory(cell.path, cell.config).results()
        out[cell.key] = [
            {k: v for k, v in r.items() if k not in ("wall_s", "committed_utc")} for r in results
        ]
    return out


@pytest.fixture(scope="module")
def tiny_study(tmp_path_factory: pytest.TempPathFactory) -> Study:
    path = tmp_path_factory.mktemp("hypothesis") / "serial"
    # --quick: one seed and the quick sweep sizes for the per-condition size selection
    args = ["hypothesis", "--out", str(path), "--executor", "serial", "--quick"]
    for item in OVERRIDES:
        args += ["--set", item]
    out = invoke_ok(args)
    assert "4 made now, 4 of 4 finished" in " ".join(out.split())
    return Study.open(path)


def test_the_design_is_arena_by_perception() -> None:
    conds = hypothesis_conditions()
    assert [c.as_dict() for c in conds] == [
        {"arena": a, "robot.sensors.modalities": m}
        for a in ("lab", "rich")
        for m in (["sonar"], ["sonar", "ir", "camera"])
    ]
    assert [dict(c.levels)["perception"] for c in conds] == ["sonar", "sonar+ir+camera"] * 2


def test_the_plain_cell_is_the_base_configuration_with_the_control(tmp_path: Path) -> None:
    base = Config()
    study = hypothesis_study(tmp_path / "h", base, study_seeds(base.seed, 1))
    plain = study.cells[0].config  # lab, sonar, the root seed: `reproduce`'s run ...
    assert plain.experiment.planners == (*base.experiment.planners, "rbf_random")
    assert plain.model_dump(exclude={"experiment"}) == base.model_dump(exclude={"experiment"})
    assert plain.experiment.model_dump(exclude={"planners"}) == base.experiment.model_dump(
        exclude={"planners"}
    )  # ... with the random-guess control beside the paper's planners
    wide = study.cells[3].config
    assert (wide.arena, wide.robot.sensors.modalities) == ("rich", ("sonar", "ir", "camera"))
    assert wide.model_dump(exclude={"arena", "robot", "experiment"}) == base.model_dump(
        exclude={"arena", "robot", "experiment"}
    )


def test_each_condition_gets_the_sizes_its_own_sweep_selects(tiny_study: Study) -> None:
    from subsymbolic.actions import ACTION_NAMES
    from subsymbolic.experiment.rundir import RunDirFiles
    from subsymbolic.experiment.study_files import StudyFiles
    from subsymbolic.prediction.size_selection import select_hidden_units
    from subsymbolic.studies.design import slug

    for cond, cell in zip(tiny_study.conditions, tiny_study.cells, strict=True):
        table = RunDirFiles(StudyFiles(tiny_study.path).selection / slug(cond.name)).read_sweep()
        assert table is not None
        chosen = select_hidden_units(table)
        got = cell.config.rbf
        assert [getattr(got, f"hidden_{ACTION_NAMES[a]}") for a in range(4)] == [
            chosen[a] for a in range(4)
        ]


def test_every_cell_ran_and_the_comparisons_count_them(tiny_study: Study) -> None:
    cfg = _tiny()
    per_planner = cfg.experiment.tasks * cfg.experiment.runs
    comparisons, results = analyse(tiny_study)
    assert [c.condition for c in comparisons] == [c.name for c in hypothesis_conditions()]
    assert [c.readings for c in comparisons] == [16, 56, 16, 56]
    for comp, cell in zip(comparisons, tiny_study.cells, strict=True):
        runs = results[cell.key]
        assert comp.rbf_n == comp.nb_n == per_planner
        rbf_fail = sum(1 for r in runs if r["planner"] == "rbf" and not r["complete"])
        assert comp.rbf_failures == rbf_fail
        assert comp.rbf_complete == per_planner - rbf_fail
        assert comp.rbf_rate_pct == pytest.approx(100 * rbf_fail / per_planner)
        assert 0.0 <= comp.fisher_p <= 1.0
        assert comp.perception_change > 0.0
    # the cells really differ in what the robot perceived
    from subsymbolic.exploration import Experience

    lab_wide = Experience.load(tiny_study.cells[1].path / "dataset.npz")
    assert lab_wide.n_sensors == 56
    assert [m["name"] for m in lab_wide.metadata["modalities"]] == ["sonar", "ir", "camera"]


def test_second_start_makes_nothing(tiny_study: Study) -> None:
    before = _runs(tiny_study)
    out = invoke_ok(["hypothesis", "--out", str(tiny_study.path), "--executor", "serial"])
    assert "choosing each condition's network sizes" not in out  # resumed: no new selection
    assert "0 made now, 4 of 4 finished" in " ".join(out.split())
    assert _runs(tiny_study) == before


def test_report_has_every_condition_tables_figure_and_verdict(tiny_study: Study) -> None:
    files = write_hypothesis_report(tiny_study)
    md = files.markdown.read_text()
    for cond in hypothesis_conditions():
        assert f"## {cond.name} (seed {tiny_study.seeds[0]})" in md
    assert md.count("Table 1, failure rate per task") == 4
    assert md.count("Table 2, actions of complete runs per task") == 4
    assert "| less failures |" in md and "| much shorter paths |" in md
    for heading in ("Network sizes and map size, per condition",
                    "RBF networks against the mean predictor",
                    "Arrivals within k actions", "Educated guesses? RBF against random guesses"):
        assert f"## {heading}" in md
    assert "verdict on the arena x perception interaction" in md and "Woolf" in md
    assert [v.claim for v in files.verdicts] == ["less failures", "much shorter paths"]
    assert "data:image/png;base64," in files.html.read_text()
    assert files.figure.stat().st_size > 0
    assert len(files.csv.read_text().splitlines()) == 1 + 4


@pytest.mark.slow
def test_processes_give_the_same_results(tiny_study: Study, tmp_path: Path) -> None:
    other = Study(tmp_path / "procs", tiny_study.base_config, tiny_study.conditions,
                  tiny_study.seeds)
    assert other.run(execution=Execution("processes", 2)) == 4
    mine, theirs = _runs(tiny_study), _runs(other)
    assert list(mine.values()) == list(theirs.values())


# -- the verdict rule, on made-up numbers ---------------------------------------------------------


def _comparison(arena: str, perception: str, **kw: Any) -> Comparison:
    fields = {f.name: math.nan for f in dataclasses.fields(Comparison)}
    fields.update(condition=f"{arena}, {perception}", arena=arena, perception=perception,
                  seeds=1, readings=56, rbf_failures=0, rbf_n=0, nb_failures=0, nb_n=0,
                  rbf_complete=0, nb_complete=0)
    fields.update(kw)
    return Comparison(**fields)


EXP = ExperimentConfig()


def _made_up_runs(condition: str, failures: dict[str, int], actions: dict[str, int],
                  n: int = 20) -> dict[str, list[dict[str, Any]]]:
    """``n`` runs per planner in each of 2 seeds x 2 tasks: the first ``failures[p]`` of them
    fail, the others take ``actions[p] + i % 3`` actions."""
    runs = [
        {"seed": seed, "task": task, "planner": p, "complete": i >= failures[p],
         "reason": "goal" if i >= failures[p] else "timeout", "actions": actions[p] + i % 3,
         "final_distance_m": 0.1, "final_heading_error_deg": 0.0}
        for seed in (1, 2) for task in (1, 2) for p in failures for i in range(n)
    ]
    return {condition: runs}


@pytest.mark.parametrize(
    ("rbf_fails", "nb_fails", "expected"),
    [(2, 12, "holds"), (6, 8, "not shown"), (12, 2, "does not hold")],
)
def test_failure_verdict_follows_the_engine(rbf_fails: int, nb_fails: int,
                                            expected: str) -> None:
    prop = _comparison("rich", "sonar+ir+camera")
    runs = _made_up_runs(prop.condition, {"rbf": rbf_fails, "neighbourhood": nb_fails},
                         {"rbf": 10, "neighbourhood": 10})
    less, shorter = verdicts([prop], runs, 2, EXP)
    assert less.verdict == expected
    assert "CMH p" in less.why and f"{4 * rbf_fails}/80 vs {4 * nb_fails}/80 failed" in less.why
    # equal actions: the rank test of the actions is decided by the failures ranked last
    assert shorter.verdict == {"holds": "holds", "not shown": "not shown",
                               "does not hold": "does not hold"}[expected]


def test_actions_verdict_and_missing_condition() -> None:
    prop = _comparison("rich", "sonar+ir+camera", rbf_actions_mean=10.0, nb_actions_mean=20.0,
                       actions_ratio=0.5, welch_p=ALPHA / 2, rbf_complete=80, nb_complete=80)
    plain = _comparison("lab", "sonar", rbf_actions_mean=30.0, nb_actions_mean=20.0,
                        welch_p=0.5, rbf_complete=80, nb_complete=80)
    none = {"rbf": 0, "neighbourhood": 0}
    runs = {**_made_up_runs(prop.condition, none, {"rbf": 10, "neighbourhood": 20}),
            **_made_up_runs(plain.condition, none, {"rbf": 30, "neighbourhood": 20})}
    less, shorter = verdicts([plain, prop], runs, 2, EXP)
    assert shorter.verdict == "holds" and "Mann-Whitney, failures last p < 0.001" in shorter.why
    assert "ratio 0.50" in shorter.evidence and "Welch p = 0.025" in shorter.evidence
    assert shorter.plain_evidence.startswith("does not hold: lab, sonar")
    assert less.verdict == "not shown"  # no failures in either planner: no difference
    assert {v.verdict for v in verdicts([plain], runs, 2, EXP)} == {"not shown"}
    assert {v.why for v in verdicts([plain], runs, 2, EXP)} == {"the proposed condition is missing"}


def test_interaction_is_woolfs_z_on_the_difference_of_log_odds_ratios() -> None:
    def runs(f_rbf: int, f_nb: int, n: int = 40) -> list[dict[str, Any]]:
        return [{"planner": p, "complete": i >= f} for p, f in
                (("rbf", f_rbf), ("neighbourhood", f_nb)) for i in range(n)]

    def failed(r: dict[str, Any]) -> bool:
        return not r["complete"]

    t = interaction_test("failure", runs(10, 30), runs(30, 10), failed)
    lp = math.log((10.5 * 10.5) / (30.5 * 30.5))  # (a d) / (b c), 0.5 in every cell
    assert t.log_or_proposed == pytest.approx(lp) and t.log_or_plain == pytest.approx(-lp)
    se = math.sqrt(2 * (2 / 10.5 + 2 / 30.5))
    assert t.se == pytest.approx(se) and t.z == pytest.approx(2 * lp / se)
    assert t.p_value == pytest.approx(math.erfc(abs(2 * lp / se) / math.sqrt(2)))
    # the same gain in both conditions: no interaction, whatever the main effect
    same = interaction_test("failure", runs(10, 30), runs(10, 30), failed)
    assert same.difference == 0.0 and same.p_value == pytest.approx(1.0)
    # judged by the engine's rule: holds where RBF gains in the proposed condition only ...
    prop, plain = _comparison("rich", "sonar+ir+camera"), _comparison("lab", "sonar")
    tag = [{**r, "seed": 1, "task": 1, "reason": "x", "actions": 5, "final_distance_m": 0.1,
            "final_heading_error_deg": 0.0} for r in runs(10, 30)]
    flip = [{**r, "seed": 1, "task": 1, "reason": "x", "actions": 5, "final_distance_m": 0.1,
             "final_heading_error_deg": 0.0} for r in runs(30, 10)]
    less = verdicts([plain, prop], {prop.condition: tag, plain.condition: flip}, 1, EXP)[0]
    assert less.interaction == "holds" and "Woolf z p < 0.001" in less.interaction_why
    # ... and does not hold the other way round
    less = verdicts([plain, prop], {prop.condition: flip, plain.condition: tag}, 1, EXP)[0]
    assert less.interaction == "does not hold"
    # no runs of a planner: not shown
    empty = interaction_test("failure", [], runs(1, 1), failed)
    assert math.isnan(empty.p_value)


def test_arrivals_within_k_count_only_runs_that_arrived_in_time() -> None:
    here = {"complete": True, "final_distance_m": 0.1, "final_heading_error_deg": 0.0}
    rows = [
        {**here, "planner": "rbf", "actions": 8},
        {**here, "planner": "rbf", "actions": 20},
        {**here, "planner": "rbf", "actions": 41},
        {**here, "planner": "rbf", "actions": 5, "final_distance_m": 3.0},  # aliased stop
        {**here, "planner": "rbf", "actions": 5, "complete": False},  # gave up near the goal
        {**here, "planner": "neighbourhood", "actions": 40},
    ]
    rbf, nb = arrivals_within("c", rows, ["rbf", "neighbourhood"], EXP)
    assert (rbf.n, rbf.ks, rbf.within) == (5, (10, 20, 40), (1, 2, 2))
    assert rbf.complete == 4 and rbf.mean_complete == pytest.approx((8 + 20 + 41 + 5) / 4)
    assert (nb.n, nb.within) == (1, (0, 0, 1))
    assert arrivals_within("c", rows, ["rbf"], EXP, ks=(5,))[0].within == (0,)


def test_bad_options_are_refused(tmp_path: Path) -> None:
    invoke_bad(["hypothesis", "--out", str(tmp_path / "x"), "--seeds", "0"], "--seeds")
    invoke_bad(["hypothesis", "--out", str(tmp_path / "x"), "--set", "som.rows=-1"], "som.rows")
    assert not (tmp_path / "x").exists()
