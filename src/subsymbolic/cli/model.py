"""``subsymbolic train``, ``plan`` and ``map show``."""

from __future__ import annotations

from pathlib import Path
from typing import Annotated

import typer
from rich.markup import escape
from rich.table import Table

from subsymbolic.cli._common import (
    ConfigOpt,
    FigureOutOpt,
    ForceOpt,
    ModelDirArg,
    RootSeedOpt,
    SetOpt,
    check_seed,
    command,
    console,
    parse_pose,
)
from subsymbolic.cli.env import EnvArgOpt, EnvOpt, check_dataset_env, plan_env
from subsymbolic.errors import InputError

map_app = typer.Typer(help="Inspect a trained map.", no_args_is_help=True)



def _print_summary(summary: dict[str, object], unit: str = "m") -> None:
    """Print the training summary; ``unit`` is the readings' (``""`` for scaled readings)."""
    u, per = (f" {unit}", f" ({unit})") if unit else (" (scaled readings)", "")
    console.print(
        f"map {summary['map']}: quantisation error {summary['quantisation_error_m']:.4f}{u}, "
        f"topographic error {summary['topographic_error']:.4f}"
    )
    console.print(
        f"action-links: {summary['links']} unique non-self links "
        f"({summary['self_links']} self-links kept out of the search), "
        f"{summary['units_with_links']} units linked"
    )
    rbf = summary.get("rbf")
    if isinstance(rbf, list):
        table = Table(title="RBF perception predictors (perception at t -> t-1)")
        for col in (
            "action",
            "hidden",
            "stop iter",
            f"train RMS{per}",
            f"val RMS{per}",
            f"mean RMS{per}",
            f"no-change RMS{per}",
            f"kNN RMS{per} (k)",
        ):
            table.add_column(col, justify="right")
        for row in rbf:
            table.add_row(
                str(row["action"]),
                str(row["hidden_units"]),
                str(row["stop_iteration"]),
                f"{row['train_rms']:.4f}",
                f"{row['val_rms']:.4f}",
                f"{row['mean_val_rms']:.4f}",
                f"{row['no_change_val_rms']:.4f}",
                f"{row['knn_val_rms']:.4f} ({row['knn_k']})",
            )
        console.print(table)


def train(
    dataset: Annotated[Path, typer.Argument(help="Exploration dataset (.npz).")],
    out: Annotated[Path, typer.Option("--out", "-o", help="Model directory to write.")],
    config: ConfigOpt = None,
    set_: SetOpt = None,
    seed: RootSeedOpt = None,
    no_rbf: Annotated[bool, typer.Option("--no-rbf", help="Skip the RBF networks.")] = False,
    force: ForceOpt = False,
    env: EnvOpt = None,
) -> None:
    """Train the map, the action-links and one RBF network per action into a model directory.

    With ``--env ID`` the dataset must come from ``subsymbolic explore --env ID`` (any number of
    actions); where an action has fewer triples than its network needs, the model is trained
    without the RBF networks, and says why.

    An existing model directory at ``--out`` is replaced atomically; anything else there is
    refused (see ``--force``).
    """
    from subsymbolic.config import load_config
    from subsymbolic.exploration import Experience
    from subsymbolic.gym import reading_unit
    from subsymbolic.model import train_model
    from subsymbolic.outputs import check_output

    check_seed(seed)
    check_output(out, "model", force=force)
    cfg = load_config(config, set_)
    experience = Experience.load(dataset)
    if env is not None:
        no_rbf = check_dataset_env(experience, env, no_rbf, dataset, cfg)
    with console.status("training") as status:
        model = train_model(
            experience,
            cfg,
            seed=seed,
            with_rbf=not no_rbf,
            progress=lambda phase: status.update(f"training: {phase}"),
        )
    check_output(out, "model", force=force)  # again: the path may have changed meanwhile
    model.save(out)
    _print_summary(model.summary(), reading_unit(model.experience))
    console.print(f"model written to {escape(str(out))}")


def plan(
    model_dir: ModelDirArg,
    goal: Annotated[
        str,
        typer.Option(
            help="Goal pose x,y,deg (metres, degrees); with --env an observation v1,v2,... "
            "(a pose for subsymbolic/SonarRobot-v0)."
        ),
    ],
    start: Annotated[
        str | None,
        typer.Option(
            help="Start pose x,y,deg (metres, degrees); optional with --env (default: the "
            "environment's reset)."
        ),
    ] = None,
    planner: Annotated[
        str,
        typer.Option(help="A planner name: original | neighbourhood | rbf | counted | ... "
                     "(`subsymbolic planners` lists all, plug-ins included)."),
    ] = "original",
    seed: Annotated[int, typer.Option(help="Seed of this run's Generator.")] = 0,
    arena: Annotated[
        str | None, typer.Option(help="Arena name or file (default: the model's).")
    ] = None,
    time_limit_s: Annotated[float | None, typer.Option(help="Simulated time limit.")] = None,
    plot: Annotated[
        Path | None, typer.Option(help="Draw the run (PNG, with a PDF beside).")
    ] = None,
    json_out: Annotated[
        Path | None, typer.Option("--json", help="Also write the run record as JSON.")
    ] = None,
    force: ForceOpt = False,
    env: EnvOpt = None,
    env_arg: EnvArgOpt = None,
    episodes: Annotated[
        int, typer.Option(help="With --env: episodes of the planner and of random actions.")
    ] = 20,
    max_actions: Annotated[
        int | None,
        typer.Option(help="With --env: actions per episode (default: the env's time limit)."),
    ] = None,
) -> None:
    """Run one task with one planner and print the run record.

    With ``--env ID`` the model (trained on ``subsymbolic explore --env ID``) plans in that
    Gymnasium environment: ``--episodes`` episodes of the planner and of random actions from the
    same start states, reported as success rates (the goal's map unit reached) and actions.
    """
    import math

    from subsymbolic.agent import run_task
    from subsymbolic.experiment.manifest import verify_run_model
    from subsymbolic.experiment.success import arrived
    from subsymbolic.experiment.tasks import check_pose
    from subsymbolic.io import atomic_write_json, write_group
    from subsymbolic.model import Model
    from subsymbolic.outputs import check_output
    from subsymbolic.seeding import plan_rng

    check_seed(seed)
    verify_run_model(model_dir)  # a run directory's model/: the one its train phase wrote
    if time_limit_s is not None and not (math.isfinite(time_limit_s) and time_limit_s > 0):
        raise InputError(
            f"must be a positive number of seconds (got {time_limit_s})", "--time-limit-s"
        )
    if json_out is not None:
        check_output(json_out, "json", force=force)
    if plot is not None:
        check_output(plot, "figure", force=force, beside=(".png", ".pdf", ".csv"))
    if env is not None:
        unused = (("--arena", arena), ("--plot", plot), ("--time-limit-s", time_limit_s))
        for option, value in unused:
            if value is not None:
                raise InputError("is not used with --env (see --env-arg, --max-actions)", option)
        plan_env(
            model_dir, env, env_arg, planner, start, goal, seed, episodes, max_actions, json_out
        )
        return
    goal_pose = parse_pose(goal, "goal")
    if start is None:
        raise InputError("a start pose is needed (x,y,deg)", "--start")
    start_pose = parse_pose(start, "start")
    model = Model.load(model_dir)
    try:
        world = model.world(arena)
    except InputError as e:
        raise InputError(e.message, e.path or model_dir) from None
    for what, pose in (("start", start_pose), ("goal", goal_pose)):
        check_pose(world, pose, what, f"--{what}")
    record = run_task(
        world, model, planner, start_pose, goal_pose, plan_rng(seed), time_limit_s=time_limit_s
    )
    exp = model.config.experiment
    came = arrived(record, exp)
    status = "[green]complete[/]" if record.complete else "[red]incomplete[/]"
    console.print(
        f"{record.planner}: {status} ({record.reason}) after {record.actions} actions, "
        f"{record.sim_time_s:.1f} simulated s, {record.plans} plans; units "
        f"{record.start_unit} -> {record.goal_unit}"
    )
    console.print(
        f"goal unit reached: {'yes' if record.complete else 'no'}; arrived: "
        f"{'[green]yes[/]' if came else '[red]no[/]'} (ended {record.final_distance_m:.2f} m and "
        f"{abs(record.final_heading_error_deg):.0f} deg from the goal pose; arrived means "
        f"within {exp.far_from_goal_m:g} m and {exp.arrival_heading_deg:g} deg)"
    )
    console.print(
        f"guesses: {record.guesses} of {record.actions} actions executed a guessed link, "
        f"{record.guess_plans} followed a plan with a guess; {record.missing_paths} of "
        f"{record.plans} plans found no known path; links held {record.link_matches} of "
        f"{record.link_predictions} times (the robot reached the unit the plan predicted)"
    )
    if json_out is not None:
        atomic_write_json(json_out, record.to_dict())
    if plot is not None:
        from subsymbolic.report.arena_figures import plot_run

        with write_group():
            plot_run(world.arena, record, start_pose, goal_pose, plot)
        console.print(f"plot written to {escape(str(plot))}")


def map_show(
    model_dir: ModelDirArg,
    out: FigureOutOpt,
    force: ForceOpt = False,
) -> None:
    """Draw the map's U-matrix with one unit's action-links and per-unit link counts; every
    link at once goes to a second figure beside it (``<stem>_links.png`` and ``.pdf``)."""
    from subsymbolic.io import write_group
    from subsymbolic.model import Model
    from subsymbolic.outputs import check_output
    from subsymbolic.report.map_figure import full_links_path, plot_map

    check_output(out, "figure", force=force, beside=(".png", ".pdf", ".csv"))
    full = full_links_path(out)
    check_output(full, "figure", force=force, beside=(".png", ".pdf"))
    model = Model.load(model_dir)
    with write_group():
        plot_map(model.som, model.links, out)
    console.print(f"map written to {escape(str(out))} (every link: {escape(full.name)})")


def register(app: typer.Typer) -> None:
    """Add ``train``, ``plan`` and ``map show``."""
    command(app, "train")(train)
    command(app, "plan")(plan)
    command(map_app, "show")(map_show)
    app.add_typer(map_app, name="map")
