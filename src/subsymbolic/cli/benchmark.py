"""``subsymbolic benchmark``: the method, random actions and an oracle on a Gymnasium benchmark."""

from __future__ import annotations

import time
from pathlib import Path
from typing import Annotated

import typer

from subsymbolic.cli._common import (
    SetOpt,
    check_count,
    check_seed,
    command,
    err_console,
    execution_options,
    say,
)
from subsymbolic.cli.env import ActionsOpt, EnvArgOpt, ObsKeyOpt, WrapperOpt, env_spec
from subsymbolic.errors import InputError


def benchmark(
    out: Annotated[Path, typer.Option("--out", "-o", help="Directory of the benchmark.")],
    builtin: Annotated[
        str | None,
        typer.Option("--builtin", help="fourrooms | empty8 | mountaincar | acrobot | sonar "
                     "(its environment, goal and sizes; options given override them, --actions "
                     "its action subset)."),
    ] = None,
    env: Annotated[
        str | None, typer.Option("--env", help="A Gymnasium environment id (Discrete actions).")
    ] = None,
    env_arg: EnvArgOpt = None,
    wrapper: WrapperOpt = None,
    obs_key: ObsKeyOpt = None,
    actions: ActionsOpt = None,
    goal: Annotated[
        str | None,
        typer.Option(help="The goal perception: obs:v1,v2,... (an observation), pose:x,y,deg "
                     "(the sonar robot) or minigrid (one step before the goal tile, facing it, "
                     "from each episode's layout; the default for Minigrid). An environment of "
                     "a built-in benchmark defaults to its goal and sizes."),
    ] = None,
    episodes: Annotated[int | None, typer.Option(help="Episodes per policy (default 100).")] = None,
    planners: Annotated[
        str | None,
        typer.Option(help="Comma-separated planner names (default original,neighbourhood,"
                     "rbf,counted; rbf where every action has the triples its network needs)."),
    ] = None,
    explore_steps: Annotated[
        int | None, typer.Option(help="Random actions of the exploration (default 2823).")
    ] = None,
    set_: SetOpt = None,
    seed: Annotated[int | None, typer.Option(help="Root seed (default 20031).")] = None,
    success: Annotated[
        str | None,
        typer.Option(help="How the environment says its goal was reached: auto "
                     "(info['is_success'], else terminated with a positive reward), "
                     "positive-reward, terminated, is-success."),
    ] = None,
    executor: Annotated[
        str, typer.Option(help="serial | processes | dask (as `subsymbolic experiment`).")
    ] = "serial",
    workers: Annotated[int | None, typer.Option(help="Worker processes.")] = None,
    force: Annotated[
        bool, typer.Option("--force", help="Start again, replacing the episodes in --out.")
    ] = False,
) -> None:
    """Explore, train, then run the planners, random actions and an oracle on the same episodes.

    The oracle takes a shortest path where the environment exposes its true state. Writes
    report.md, report.html and benchmark.png into --out.

    Resumes: the episodes are stored after every batch, and a rerun with the same settings
    carries on. Success is the environment's own; SPL where the oracle knows the optimal length.
    """
    import dataclasses

    from subsymbolic.gym import SUCCESS_RULES, GoalSpec
    from subsymbolic.studies.benchmark import (
        EPISODES_FILE,
        BenchmarkSpec,
        builtin_benchmark,
        run_benchmark,
    )
    from subsymbolic.studies.benchmark_page import write_benchmark_page

    check_seed(seed)
    for value, option in ((episodes, "--episodes"), (explore_steps, "--explore-steps")):
        check_count(value, option)
    execution = execution_options(executor, workers)  # before any work
    if (builtin is None) == (env is None):
        raise InputError("give --builtin NAME or --env ID (one of them)", "--env")
    if success is not None and success not in SUCCESS_RULES:
        raise InputError(f"choose one of {', '.join(SUCCESS_RULES)}", "--success")
    if builtin is not None:
        spec = builtin_benchmark(builtin)
        if any(v is not None for v in (env_arg, wrapper, obs_key)):
            raise InputError("a built-in benchmark fixes its environment; use --env instead",
                             "--builtin")
        if actions is not None:
            from subsymbolic.cli.env import parse_actions

            spec = dataclasses.replace(
                spec, env=dataclasses.replace(spec.env, actions=parse_actions(actions)))
    else:
        assert env is not None
        from subsymbolic.gym import default_success_rule
        from subsymbolic.studies.benchmark import BUILTIN_BENCHMARKS

        same = [b for b in BUILTIN_BENCHMARKS.values() if b.env.env_id == env]
        if goal is None and not same and not env.startswith(("MiniGrid-", "BabyAI-")):
            raise InputError("give the goal perception (obs:..., pose:... or minigrid)", "--goal")
        default_goal = same[0].goal if same else GoalSpec("minigrid")
        spec = BenchmarkSpec(env, env_spec(env, env_arg, wrapper, obs_key, actions),
                             default_goal, success_rule=default_success_rule(env))
        if same:
            spec = dataclasses.replace(spec, overrides=same[0].overrides,
                                       explore_steps=same[0].explore_steps)
    changes: dict[str, object] = {}
    if goal is not None:
        changes["goal"] = GoalSpec.parse(goal)
    if episodes is not None:
        changes["episodes"] = episodes
    if planners is not None:
        changes["planners"] = tuple(p.strip() for p in planners.split(",") if p.strip())
    if explore_steps is not None:
        changes["explore_steps"] = explore_steps
    if set_:
        changes["overrides"] = (*spec.overrides, *set_)
    if seed is not None:
        changes["seed"] = seed
    if success is not None:
        changes["success_rule"] = success
    spec = dataclasses.replace(spec, **changes)  # type: ignore[arg-type]
    from subsymbolic.config import load_config
    from subsymbolic.plugins import planner_names

    load_config(overrides=list(spec.overrides))  # refuse a bad --set before any work
    for name in spec.planners:
        if name not in planner_names():
            raise InputError(f"unknown planner {name!r}; choose from {', '.join(planner_names())}",
                             "--planners")
    if out.exists() and not out.is_dir():
        raise InputError("is not a directory", out)
    if out.is_dir() and any(out.iterdir()) and not (out / EPISODES_FILE).exists() \
            and not (out / "model").exists():
        raise InputError("holds other files; give a new or empty directory", out)
    if force and out.is_dir():
        import shutil

        for name in (EPISODES_FILE, "model"):
            target = out / name
            if target.is_dir():
                shutil.rmtree(target)
            elif target.exists():
                target.unlink()
    started = time.monotonic()
    last = [""]

    def progress(phase: str, done: int, total: int) -> None:
        if phase != "episodes":
            say(f"{spec.name}: {phase}")
        elif err_console.is_terminal or done in (0, total) or phase != last[0]:
            err_console.print(f"{spec.name}: episode batches {done} of {total}", markup=False,
                              highlight=False)
        last[0] = phase

    result = run_benchmark(spec, out, execution=execution, progress=progress)
    seconds = time.monotonic() - started
    md, html = write_benchmark_page(spec, result, out, seconds)
    from subsymbolic.studies.benchmark_page import benchmark_rows

    say(f"{spec.env.describe()}: {spec.episodes} episodes per policy in {seconds:.0f} s")
    for row in benchmark_rows(result["summary"]):
        say(f"  {row[0]}: success {row[1]}; SPL {row[2]}; steps of successes {row[3]}; "
            f"goal unit {row[4]}")
    if result.get("oracle_note"):
        say(f"  {result['oracle_note']}")
    say(f"wrote {md} and {html}")


def register(app: typer.Typer) -> None:
    """Add ``benchmark`` to ``app``."""
    command(app, "benchmark", resumable=True)(benchmark)
