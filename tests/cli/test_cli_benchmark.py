"""``subsymbolic benchmark``: explore, train, every policy's episodes, the page; resumable."""

from __future__ import annotations

import json
from pathlib import Path

import pytest

from cli_helpers import invoke_bad, invoke_ok
from subsymbolic.studies.benchmark import (
    BUILTIN_BENCHMARKS,
    BenchmarkSpec,
    builtin_benchmark,
    run_benchmark,
    summarise,
)

pytest.importorskip("minigrid")

TINY = ["--explore-steps", "300", "--set", "som.rows=6", "--set", "som.cols=6", "--set",
        "som.radius_start=3", "--set", "som.epochs=10"]
EMPTY5 = ["--env", "MiniGrid-Empty-5x5-v0", "--wrapper", "minigrid.wrappers:ImgObsWrapper",
          "--actions", "0,1,2", "--goal", "minigrid"]


def _episodes(out: Path) -> dict[str, list[dict]]:  # type: ignore[type-arg]
    data = json.loads((out / "episodes.json").read_text())
    by: dict[str, list[dict]] = {}  # type: ignore[type-arg]
    for batch in data["batches"].values():
        by.setdefault(batch["policy"], []).extend(batch["episodes"])
    return by


def test_a_minigrid_benchmark_writes_its_page_and_resumes(tmp_path: Path) -> None:
    out = tmp_path / "bench"
    args = ["benchmark", *EMPTY5, *TINY, "--episodes", "6", "--planners", "counted", "-o",
            str(out)]
    text = invoke_ok(args)
    for policy in ("counted:", "random:", "oracle:"):
        assert policy in text
    assert "SPL 1.000" in text  # the oracle's path is the shortest
    for name in ("report.md", "report.html", "benchmark.png", "benchmark.pdf"):
        assert (out / name).stat().st_size > 0
    md = (out / "report.md").read_text()
    assert "| oracle | 6 of 6: 100.0 %" in md and "Wilson" in md
    eps = _episodes(out)
    assert sorted(eps) == ["counted", "oracle", "random"]
    assert all(len(v) == 6 for v in eps.values())
    # the same start states for every policy: the oracle's optimal length is everyone's
    assert [e["optimal"] for e in eps["counted"]] == [e["optimal"] for e in eps["oracle"]]
    before = (out / "episodes.json").read_bytes()
    again = invoke_ok(args)  # resumed: nothing left to run, the same numbers
    assert (out / "episodes.json").read_bytes() == before
    rows = [line for line in text.splitlines() if line.startswith("  ")]
    assert [line for line in again.splitlines() if line.startswith("  ")] == rows
    assert "training" not in again  # the stored model is reused
    invoke_bad([*args[:-2], "--seed", "5", "-o", str(out)], str(out), "another benchmark")
    invoke_ok([*args[:-2], "--seed", "5", "-o", str(out), "--force"])


def test_a_policys_episodes_do_not_depend_on_the_other_policies(tmp_path: Path) -> None:
    import dataclasses

    from subsymbolic.gym import EnvSpec, GoalSpec

    base = BenchmarkSpec("tiny", EnvSpec("MiniGrid-Empty-5x5-v0",
                                         wrappers=("minigrid.wrappers:ImgObsWrapper",),
                                         actions=(0, 1, 2)),
                         GoalSpec("minigrid"), episodes=3, planners=("counted",),
                         explore_steps=300, batch=2,
                         overrides=("som.rows=6", "som.cols=6", "som.radius_start=3",
                                    "som.epochs=10"))
    one = run_benchmark(base, tmp_path / "one")
    two = run_benchmark(dataclasses.replace(base, planners=("original", "counted")),
                        tmp_path / "two")
    rows = {r["policy"]: r for r in two["summary"]}
    assert set(rows) == {"original", "counted", "random", "oracle"}
    pick = next(r for r in one["summary"] if r["policy"] == "counted")
    assert rows["counted"]["successes"] == pick["successes"]
    assert _episodes(tmp_path / "one")["random"] == _episodes(tmp_path / "two")["random"]


def test_mountaincar_has_no_oracle_and_no_spl(tmp_path: Path) -> None:
    out = tmp_path / "car"
    text = invoke_ok(["benchmark", "--builtin", "mountaincar", "--episodes", "2",
                      "--planners", "counted", *TINY, "-o", str(out)])
    assert "no oracle: MountainCar-v0 exposes no discrete true state" in text
    assert "SPL n/a" in text and "  oracle:" not in text


def test_the_command_line_refuses_in_one_line(tmp_path: Path) -> None:
    out = str(tmp_path / "x")
    invoke_bad(["benchmark", "-o", out], "--env", "--builtin NAME or --env ID")
    invoke_bad(["benchmark", "--builtin", "nosuch", "-o", out], "--builtin", "fourrooms")
    invoke_bad(["benchmark", "--env", "CartPole-v1", "-o", out], "--goal")
    invoke_bad(["benchmark", "--builtin", "mountaincar", "--planners", "nosuch", "-o", out],
               "--planners", "unknown planner")
    invoke_bad(["benchmark", "--builtin", "mountaincar", "--success", "often", "-o", out],
               "--success")
    invoke_bad(["benchmark", "--builtin", "fourrooms", "--wrapper", "a:B", "-o", out],
               "--builtin", "fixes its environment")
    assert not (tmp_path / "x").exists()
    # --actions replaces a built-in's action subset (all: every action of the space)
    invoke_bad(["benchmark", "--builtin", "fourrooms", "--actions", "0,9", "-o",
                str(tmp_path / "y")], "--actions", "9 is not one of them")


def test_builtins_and_summary() -> None:
    assert set(BUILTIN_BENCHMARKS) == {"fourrooms", "empty8", "mountaincar", "acrobot", "sonar"}
    assert builtin_benchmark("mountaincar").success_rule == "terminated"
    assert builtin_benchmark("fourrooms").env.actions == (0, 1, 2)
    assert "rbf" in builtin_benchmark("fourrooms").planners  # one network per action explored
    eps = [{"policy": "p", "success": s, "goal_unit_reached": False, "actions": a, "spl": v}
           for s, a, v in ((True, 10, 0.5), (False, 100, 0.0), (True, 5, 1.0))]
    row = summarise(eps, ["p"], seed=1)[0]
    assert row["spl"] == pytest.approx(0.5) and row["spl_ci"][0] <= 0.5 <= row["spl_ci"][1]
    lo, hi = row["success_ci"]
    assert 0 < lo < 2 / 3 < hi < 1 and row["mean_steps"] == 7.5
