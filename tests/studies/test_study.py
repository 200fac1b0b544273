"""Sensitivity studies: --vary parsing, validation, a small study end to end, executors agree on
the --quick study, SIGKILL and resume, a user's arena, finding a study next to a run directory."""

from __future__ import annotations

import json
import signal
import subprocess
import sys
import time
from pathlib import Path
from typing import Any

import pytest

from store_helpers import kill_after_runs
from subsymbolic.config import Config, data_path, load_config
from subsymbolic.errors import InputError
from subsymbolic.experiment.executors import Execution
from subsymbolic.experiment.study_files import StudyFiles, find_studies
from subsymbolic.experiment.summary import paper_levels, summarise
from subsymbolic.pipeline import RunDirectory
from subsymbolic.presets import QUICK_OVERRIDES, QUICK_STUDY_SEEDS, QUICK_STUDY_VARY
from subsymbolic.report.blocks import Image, Report
from subsymbolic.report.render import render_html, render_markdown
from subsymbolic.report.study_report import (
    match_sentences,
    paper_report_blocks,
    write_study_report,
)
from subsymbolic.studies.design import Condition, grid, parse_vary, study_seeds
from subsymbolic.studies.study import Study
from tiny_setup import TINY_OVERRIDES

#: Two map sizes x two seeds of the tiny configuration: four cells of ~12 runs each.
VARY = "som.rows,som.cols=6;8"


def _tiny() -> Config:
    return load_config(overrides=TINY_OVERRIDES)


def _study(path: Path, vary: str = VARY, n_seeds: int = 2, base: Config | None = None) -> Study:
    base = base or _tiny()
    return Study(path, base, grid([parse_vary(vary)]), study_seeds(base.seed, n_seeds))


def _runs(study: Study) -> dict[str, list[dict[str, Any]]]:
    """Every cell's runs, without the wall-clock fields."""
    out = {}
    for cell in study.cells:
        results = RunDirectory(cell.path, cell.config).results()
        out[cell.key] = [
            {k: v for k, v in r.items() if k not in ("wall_s", "committed_utc")} for r in results
        ]
    return out


@pytest.fixture(scope="module")
def serial_study(tmp_path_factory: pytest.TempPathFactory) -> Study:
    study = _study(tmp_path_factory.mktemp("study") / "serial")
    assert study.run(execution=Execution("serial")) == 4
    return study


# -- parsing --------------------------------------------------------------------------------------


def test_parse_vary_single_paired_and_shared_levels() -> None:
    assert parse_vary("som.rows=10,15,20,30").levels == ((10,), (15,), (20,), (30,))
    paired = parse_vary("som.rows,som.cols=10,12;15,18")
    assert paired.keys == ("som.rows", "som.cols")
    assert paired.levels == ((10, 12), (15, 18))
    assert parse_vary("som.rows,som.cols=10;15").levels == ((10, 10), (15, 15))
    assert parse_vary("rbf.solver=delta,lstsq").levels == (("delta",), ("lstsq",))
    lists = parse_vary('experiment.planners=["rbf"];["original", "rbf"]')
    assert lists.levels == ((["rbf"],), (["original", "rbf"],))


@pytest.mark.parametrize(
    ("text", "fragment"),
    [
        ("som.rows", "is not KEY=VALUES"),
        ("som.rows=", "gives no values"),
        ("som.rows=10,,15", "empty value"),
        ("som.rows=10,10", "given twice"),
        ("som..rows=10", "not a configuration key"),
        ("som.rows,=10", "empty key"),
        ("som.rows,som.cols=10,12,14", "3 values for 2 keys"),
        ("som.rows,som.rows=10;12", "named twice"),
        ("seed=1,2", "give the seeds with --seeds"),
    ],
)
def test_parse_vary_refuses_bad_text(text: str, fragment: str) -> None:
    with pytest.raises(InputError, match="--vary") as info:
        parse_vary(text)
    assert fragment in str(info.value)
    assert "\n" not in str(info.value)


def test_grid_is_the_product_in_order() -> None:
    conds = grid([parse_vary("som.rows=6,8"), parse_vary("exploration.steps=100,200,300")])
    assert len(conds) == 6
    assert conds[0].as_dict() == {"som.rows": 6, "exploration.steps": 100}
    assert conds[1].as_dict() == {"som.rows": 6, "exploration.steps": 200}
    assert conds[3].levels == (("som.rows", "8"), ("exploration.steps", "100"))
    assert grid([]) == [Condition("base")]
    with pytest.raises(InputError, match="varied twice"):
        grid([parse_vary("som.rows=6,8"), parse_vary("som.rows,som.cols=6;8")])


def test_study_seeds_first_is_the_root_and_all_differ() -> None:
    seeds = study_seeds(20031, 5)
    assert seeds[0] == 20031
    assert len(set(seeds)) == 5
    assert study_seeds(20031, 3) == seeds[:3]
    assert study_seeds(7, 3) != seeds[:3]
    with pytest.raises(InputError, match="--seeds"):
        study_seeds(1, 0)


# -- validation before any work -------------------------------------------------------------------


@pytest.mark.parametrize(
    ("vary", "fragment"),
    [
        ("som.rowz=6,8", "unknown configuration key 'som.rowz'"),
        ("som=6,8", "'som' is a section"),
        ("som.rows=0,8", "som.rows"),
        ("som.neighbourhood=bubble,square", "som.neighbourhood"),
        ("arena=lab,no-such-arena", "no-such-arena"),
    ],
)
def test_invalid_condition_refused_before_anything_is_written(
    tmp_path: Path, vary: str, fragment: str
) -> None:
    target = tmp_path / "study"
    with pytest.raises(InputError) as info:
        _study(target, vary)
    assert fragment in str(info.value)
    assert not target.exists()


def test_a_different_study_in_the_same_directory_is_refused(serial_study: Study) -> None:
    before = (serial_study.path / StudyFiles.index.name).read_bytes()
    with pytest.raises(InputError, match="different study"):
        _study(serial_study.path, "som.rows,som.cols=6;9")
    with pytest.raises(InputError, match="different study"):
        _study(serial_study.path, n_seeds=3)
    assert (serial_study.path / StudyFiles.index.name).read_bytes() == before


def test_a_directory_that_is_not_a_study_is_refused(tmp_path: Path) -> None:
    rd = tmp_path / "run"
    rd.mkdir()
    (rd / "results.sqlite").write_bytes(b"")
    with pytest.raises(InputError, match="not a study"):
        _study(rd)


# -- the quick study end to end -------------------------------------------------------------------


def test_study_runs_every_cell_and_every_run(serial_study: Study) -> None:
    cfg = _tiny()
    records = serial_study.results()
    assert len(records) == 2 * 2 * 3  # conditions x seeds x planners
    runs_per_planner = cfg.experiment.tasks * cfg.experiment.runs
    for r in records:
        assert r["n"] == r["runs_expected"] == runs_per_planner
        assert r["failures"] == r["no_plan"] + r["timeout"]
        assert r["n_complete"] == r["n"] - r["failures"]
        assert r["failure_rate_pct"] == pytest.approx(100 * r["failures"] / r["n"])
    assert {(r["som.rows"], r["som.cols"]) for r in records} == {(6, 6), (8, 8)}
    assert {r["seed"] for r in records} == set(study_seeds(cfg.seed, 2))
    # each cell is an ordinary run directory of its own configuration and seed
    for cell in serial_study.cells:
        rd = RunDirectory(cell.path)
        assert rd.config.seed == cell.seed
        assert rd.config.som.rows == cell.condition.as_dict()["som.rows"]
        assert rd.count() == runs_per_planner * len(cfg.experiment.planners)
        assert not (cell.path / "rbf_sweep.csv").exists()  # no sweep unless asked
        assert not (cell.path / "report.md").exists()  # no per-run report unless asked
    index = json.loads((serial_study.path / StudyFiles.index.name).read_text())
    assert sorted(index["cells"]) == sorted(c.key for c in serial_study.cells)
    assert all(v["done"] for v in index["cells"].values())


def test_first_seed_of_an_unchanged_condition_is_the_plain_experiment(
    serial_study: Study, tmp_path: Path
) -> None:
    base = _tiny()
    plain = RunDirectory(tmp_path / "plain", load_config(overrides=[*TINY_OVERRIDES,
                                                                    "som.rows=6", "som.cols=6"]))
    plain.experiment(execution=Execution("serial"))
    cell = serial_study.cells[0]
    assert cell.seed == base.seed
    assert _runs(serial_study)[cell.key] == [
        {k: v for k, v in r.items() if k not in ("wall_s", "committed_utc")}
        for r in plain.results()
    ]


def test_second_start_makes_nothing(serial_study: Study) -> None:
    again = Study.open(serial_study.path)
    assert again.run(execution=Execution("serial")) == 0
    assert again.results() == serial_study.results()


def test_summary_and_report(serial_study: Study) -> None:
    records = serial_study.results()
    summary = summarise(records)
    assert len(summary) == 2 * 3
    for row in summary:
        mine = [r for r in records
                if r["condition_index"] == row["condition_index"]
                and r["planner"] == row["planner"]]
        rates = [r["failure_rate_pct"] for r in mine]
        assert row["seeds"] == 2
        assert row["rate_mean_pct"] == pytest.approx(sum(rates) / 2)
        assert row["rate_by_seed"] == rates
        assert row["rate_low_pct"] <= row["rate_mean_pct"] <= row["rate_high_pct"]
    files = write_study_report(serial_study)
    lines = files.csv.read_text().splitlines()
    assert len(lines) == 1 + len(records)
    assert lines[0].startswith("condition,condition_index,som.rows,som.cols,seed,")
    md = files.markdown.read_text()
    rate_sentence, actions_sentence = match_sentences(summary)
    assert rate_sentence in md and actions_sentence in md
    assert "figures/study.png" in md
    assert files.figure.stat().st_size > 0
    assert "data:image/png;base64," in files.html.read_text()
    plotted = (files.figure.with_suffix(".csv")).read_text().splitlines()
    assert len(plotted) == 1 + 2 * len(summary)  # both measures of every condition x planner


def test_match_sentences_follow_the_numbers() -> None:
    paper = paper_levels()
    level = paper["original"].rate_pct

    def row(cond: str, lo: float, hi: float) -> dict[str, Any]:
        return {"condition": cond, "planner": "original", "rate_mean_pct": (lo + hi) / 2,
                "rate_low_pct": lo, "rate_high_pct": hi, "actions_mean": float("nan"),
                "actions_low": float("nan"), "actions_high": float("nan")}

    rate, _ = match_sentences([row("a", level - 5, level + 5), row("b", 90, 99)])
    assert "matched for original at a" in rate and "nowhere in the other 1 condition" in rate
    rate, _ = match_sentences([row("a", 90, 99), row("b", 80, 85)])
    assert "matched nowhere" in rate and "closest: original at b" in rate


def test_paper_levels_pool_the_papers_tables() -> None:
    paper = paper_levels()
    assert set(paper) == {"original", "neighbourhood", "rbf"}
    # Table 1, neighbourhood: 9, 18, 18, 32, 0 % of 22 runs = 2 + 4 + 4 + 7 + 0 failures
    assert paper["neighbourhood"].rate_pct == pytest.approx(100 * 17 / 110)
    for p in paper.values():
        assert p.rate_low_pct < p.rate_pct < p.rate_high_pct
        assert p.actions_low < p.actions_mean < p.actions_high


# -- executors agree ------------------------------------------------------------------------------


def _quick(path: Path) -> Study:
    """The design of ``subsymbolic study --quick``."""
    base = load_config(overrides=list(QUICK_OVERRIDES))
    factors = [parse_vary(v) for v in QUICK_STUDY_VARY]
    return Study(path, base, grid(factors), study_seeds(base.seed, QUICK_STUDY_SEEDS))


@pytest.fixture(scope="module")
def quick_serial(tmp_path_factory: pytest.TempPathFactory) -> Study:
    study = _quick(tmp_path_factory.mktemp("quick") / "serial")
    assert study.run(execution=Execution("serial")) == 4
    return study


def test_processes_give_the_same_results(quick_serial: Study, tmp_path: Path) -> None:
    study = _quick(tmp_path / "processes")
    assert study.run(execution=Execution("processes", 2)) == 4
    assert study.results() == quick_serial.results()
    assert _runs(study) == _runs(quick_serial)


@pytest.mark.slow
def test_dask_local_cluster_gives_the_same_results(quick_serial: Study, tmp_path: Path) -> None:
    pytest.importorskip("distributed")
    study = _quick(tmp_path / "dask")
    assert study.run(execution=Execution(scheduler="local", workers=2)) == 4
    assert study.results() == quick_serial.results()
    assert _runs(study) == _runs(quick_serial)


# -- SIGKILL and resume ---------------------------------------------------------------------------


def _done_cells(index: Path) -> int:
    try:
        data = json.loads(index.read_text())
    except (OSError, ValueError):
        return 0
    return sum(1 for v in data.get("cells", {}).values() if v.get("done"))


@pytest.mark.slow
def test_sigkill_midway_then_resume_loses_and_repeats_nothing(tmp_path: Path) -> None:
    vary = "som.rows,som.cols=5;6;7"  # three conditions x two seeds: six cells
    overrides = [*TINY_OVERRIDES, "experiment.runs=5"]  # 30 runs per cell
    base = load_config(overrides=overrides)
    reference = _study(tmp_path / "reference", vary, base=base)
    assert reference.run(execution=Execution("serial")) == 6
    target = tmp_path / "killed"
    args = [sys.executable, "-m", "subsymbolic", "study", str(target), "--vary", vary,
            "--seeds", "2", "--executor", "serial"]
    for item in overrides:
        args += ["--set", item]
    child = subprocess.Popen(args, stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL)
    deadline = time.monotonic() + 240  # a guard against hanging, not a timing assertion
    while _done_cells(target / StudyFiles.index.name) < 1 and child.poll() is None:
        assert time.monotonic() < deadline, "the study finished no cell"
        time.sleep(0.002)
    # cells run in order when serial: kill while the second cell commits its runs
    store = reference.cells[1].path.relative_to(reference.path)
    store = target / store / "results.sqlite"
    kill_after_runs(child, store, runs=3)
    assert child.returncode == -signal.SIGKILL
    study = _study(target, vary, base=base)
    finished = study.done()
    assert 1 <= len(finished) < 6, f"killed after {len(finished)} of 6 cells; expected midway"
    before = {c.key: RunDirectory(c.path, c.config).count() for c in study.cells}
    per_cell = base.experiment
    total = per_cell.tasks * per_cell.runs * len(per_cell.planners)
    partial = [k for k, n in before.items() if 0 < n < total]
    assert partial, f"no cell was killed midway through its runs: {before}"
    study.run(execution=Execution("serial"))
    index = json.loads((target / StudyFiles.index.name).read_text())["cells"]
    for cell in study.cells:
        if cell.key in finished:
            continue  # not touched again
        # every run the killed study had committed is kept, and only the others were made now
        assert index[cell.key]["made"] == total - before[cell.key]
    assert _runs(study) == _runs(reference)
    assert study.results() == reference.results()


# -- a user's arena; finding studies --------------------------------------------------------------


def test_user_arena_file_and_find_studies(tmp_path: Path) -> None:
    lab = data_path("arenas", "lab.toml").read_text()
    mine = tmp_path / "my_arena.toml"
    mine.write_text(lab.replace('name = "lab"', 'name = "mine"'))
    base = load_config(overrides=[*TINY_OVERRIDES, f'arena="{mine}"'])
    study = _study(tmp_path / "runs" / "study", "som.rows=6", 1, base)
    assert study.run(execution=Execution("serial")) == 1
    cell = study.cells[0]
    assert (cell.path / "arena.toml").read_bytes() == mine.read_bytes()
    write_study_report(study)
    # a run directory of the same arena beside the study finds it; one of another arena does not
    same = RunDirectory(tmp_path / "runs" / "paper", base)
    other = RunDirectory(tmp_path / "runs" / "other", _tiny())
    found = find_studies(same.path)
    assert [f.path for f in found] == [study.path]
    assert found[0].complete and found[0].figure == study.path / "figures" / "study.png"
    assert found[0].arenas == (str(mine),)
    assert find_studies(other.path) == []
    # the blocks the paper report shows: a link to study.html, the sentences, the figure
    blocks = paper_report_blocks(same.path)
    images = [b for b in blocks if isinstance(b, Image)]
    assert len(images) == 1 and (same.path / images[0].path).resolve() == found[0].figure
    text = render_markdown(Report("r", blocks))
    assert "study/study.html" in text and "Failure rate: the paper's level" in text
    assert "data:image/png;base64," in render_html(Report("r", blocks), same.path)
    assert paper_report_blocks(other.path) == []
    # and the paper report's study section is made of exactly these blocks
    from subsymbolic.report.sections import ReportInputs
    from subsymbolic.report.sections.studies import studies

    def inputs(root: Path, config: Config) -> ReportInputs:
        return ReportInputs(root=root, figures_dir=root / "figures", config=config, tasks=[],
                            results=[], arena=None, model=None, timings=None, sweep=None)

    section = studies(inputs(same.path, base))
    assert render_markdown(section) == text
    assert studies(inputs(other.path, _tiny())).blocks == []


def test_a_malformed_index_is_refused(tmp_path: Path) -> None:
    target = tmp_path / "study"
    target.mkdir()
    (target / StudyFiles.index.name).write_text('{"format": "something else"}')
    with pytest.raises(InputError, match="not a study index"):
        Study.open(target)
    with pytest.raises(InputError, match="not a study index"):
        _study(target)
    (target / StudyFiles.index.name).write_text("{not json")
    with pytest.raises(InputError):
        Study.open(target)


def test_condition_api_accepts_a_mapping_and_refuses_bad_overrides() -> None:
    c = Condition("office", {"arena": "office"}, levels=(("arena", "office"),))
    assert c.pairs() == (("arena", "office"),)
    assert Condition.from_json(c.to_json()) == c
    with pytest.raises(InputError, match="non-empty name"):
        Condition(" ", {})
    with pytest.raises(InputError, match="set twice"):
        Condition("x", (("som.rows", 5), ("som.rows", 6)))
    with pytest.raises(InputError, match="not a number, string"):
        Condition("x", {"som.rows": {"a": 1}})
