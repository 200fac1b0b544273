"""``subsymbolic hypothesis``: the 2 x 2 design, the comparisons, the verdict rule, the report,
resuming and the executors."""

from __future__ import annotations

import dataclasses
import math
from pathlib import Path
from typing import Any

import pytest

from cli_helpers import invoke_bad, invoke_ok
from subsymbolic.config import Config, load_config
from subsymbolic.experiment.hypothesis_stats import ALPHA, Comparison, verdicts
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
    assert [v.claim for v in files.verdicts] == ["less failures", "much shorter paths"]
    assert "data:image/png;base64," in files.html.read_text()
    assert files.figure.stat().st_size > 0
    assert len(files.csv.read_text().splitlines()) == 1 + 4


@pytest.mark.slow
def test_processes_give_the_same_results(tiny_study: Study, tmp_path: Path) -> None:
    other = Study(tmp_path / "procs", tiny_study.base_config, tiny_study.conditions,
                  tiny_study.seeds)
    assert other.run(executor="processes", workers=2) == 4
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


def _made_up_runs(condition: str, failures: dict[str, int], actions: dict[str, int],
                  n: int = 20) -> dict[str, list[dict[str, Any]]]:
    """``n`` runs per planner in each of 2 seeds x 2 tasks: the first ``failures[p]`` of them
    fail, the others take ``actions[p] + i % 3`` actions."""
    runs = [
        {"seed": seed, "task": task, "planner": p, "complete": i >= failures[p],
         "reason": "goal" if i >= failures[p] else "timeout", "actions": actions[p] + i % 3}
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
    less, shorter = verdicts([prop], runs, 2)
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
    less, shorter = verdicts([plain, prop], runs, 2)
    assert shorter.verdict == "holds" and "Mann-Whitney, failures last p < 0.001" in shorter.why
    assert "ratio 0.50" in shorter.evidence and "Welch p = 0.025" in shorter.evidence
    assert shorter.plain_evidence.startswith("does not hold: lab, sonar")
    assert less.verdict == "not shown"  # no failures in either planner: no difference
    assert {v.verdict for v in verdicts([plain], runs, 2)} == {"not shown"}
    assert {v.why for v in verdicts([plain], runs, 2)} == {"the proposed condition is missing"}


def test_bad_options_are_refused(tmp_path: Path) -> None:
    invoke_bad(["hypothesis", "--out", str(tmp_path / "x"), "--seeds", "0"], "--seeds")
    invoke_bad(["hypothesis", "--out", str(tmp_path / "x"), "--set", "som.rows=-1"], "som.rows")
    assert not (tmp_path / "x").exists()
