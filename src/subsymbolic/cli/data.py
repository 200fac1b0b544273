"""CLI commands for datasets: ``explore``, ``import-log`` and ``dataset info``.

Every command writes its output atomically: on any error the output file is neither created nor
changed.
"""

from __future__ import annotations

import json
from pathlib import Path
from typing import TYPE_CHECKING, Annotated, Any

import typer

from subsymbolic.cli._common import (
    ConfigOpt,
    DatasetOutOpt,
    ForceOpt,
    RootSeedOpt,
    SetOpt,
    check_count,
    check_seed,
    command,
    err_console,
    printable,
    say,
)
from subsymbolic.cli.env import ActionsOpt, EnvArgOpt, EnvOpt, ObsKeyOpt, WrapperOpt, env_spec
from subsymbolic.errors import InputError

if TYPE_CHECKING:
    from subsymbolic.exploration import Experience

#: Largest ``--steps`` (the configuration's limit of ``exploration.steps``).
MAX_STEPS = 10_000_000


def _check_out(out: Path, force: bool) -> None:
    from subsymbolic.outputs import check_output

    check_output(out, "dataset", force=force)


def _save_saying_folders(exp: Experience, out: Path) -> None:
    """Save, and say which folders that made, so a mistyped path does not go unseen."""
    missing = [d for d in (out.parent, *out.parent.parents) if not d.exists()]
    exp.save(out)  # atomic; a failure is a WriteError naming ``out``
    if missing:
        say(f"created {len(missing)} new folder{'s' if len(missing) > 1 else ''} for it: "
             f"{missing[0]}")


def _counts_text(exp: Experience) -> str:
    from subsymbolic.gym import action_names_of

    names = action_names_of(exp)
    counts = exp.action_counts()[: len(names)]
    n = max(exp.n_samples, 1)
    return ", ".join(
        f"{name} {int(c)} ({100.0 * int(c) / n:.1f} %)"
        for name, c in zip(names, counts, strict=True)
    )


def _summary_lines(exp: Experience) -> list[str]:
    return [
        f"triples: {exp.n_samples} ({exp.n_sensors} sensors each)",
        f"actions: {_counts_text(exp)}",
        f"resets: {exp.n_resets}",
    ]


dataset_app = typer.Typer(
    name="dataset",
    help="Inspect experience datasets (.npz).",
    no_args_is_help=True,
    add_completion=False,
)


def explore(
    out: DatasetOutOpt,
    arena: Annotated[
        str | None,
        typer.Option(help="Arena name or TOML file (default: the config's, 'lab')."),
    ] = None,
    steps: Annotated[
        int | None,
        typer.Option(help="Number of random actions (default: the config's, 2823)."),
    ] = None,
    seed: RootSeedOpt = None,
    config: ConfigOpt = None,
    set_: SetOpt = None,
    force: ForceOpt = False,
    env: EnvOpt = None,
    env_arg: EnvArgOpt = None,
    wrapper: WrapperOpt = None,
    obs_key: ObsKeyOpt = None,
    actions: ActionsOpt = None,
) -> None:
    """Explore an arena (or, with --env, a Gymnasium environment) at random; save the triples.

    The dataset holds every (perception before, action, perception after) triple."""
    from rich.progress import (
        BarColumn,
        MofNCompleteColumn,
        Progress,
        TextColumn,
        TimeRemainingColumn,
    )

    from subsymbolic.config import load_config
    from subsymbolic.exploration import explore_arena

    if env is not None and arena is not None:
        raise InputError("give --arena or --env, not both", "--arena")
    for option, value in (("--wrapper", wrapper), ("--obs-key", obs_key), ("--actions", actions)):
        if env is None and value is not None:
            raise InputError("is used only with --env", option)

    check_count(steps, "--steps", MAX_STEPS)
    check_seed(seed)
    _check_out(out, force)
    cfg = load_config(config, set_)
    n_steps = steps if steps is not None else cfg.exploration.steps
    with Progress(
        TextColumn("exploring"),
        BarColumn(),
        MofNCompleteColumn(),
        TimeRemainingColumn(),
        console=err_console,
        transient=True,
        disable=not err_console.is_terminal,  # no bar (and no stray blank line) in a log
    ) as bar:
        task = bar.add_task("explore", total=n_steps)
        if env is not None:
            from subsymbolic.gym import explore_env

            exp = explore_env(
                env_spec(env, env_arg, wrapper, obs_key, actions),
                n_steps,
                seed if seed is not None else cfg.seed,
                progress=lambda n: bar.advance(task, n),
            )
        else:
            exp = explore_arena(
                arena if arena is not None else cfg.arena,
                n_steps,
                seed if seed is not None else cfg.seed,
                robot=cfg.robot,
                config=cfg.exploration,
                progress=lambda n: bar.advance(task, n),
            )
    _save_saying_folders(exp, out)
    say(f"wrote {out}")
    for line in _summary_lines(exp):
        say(line)

def import_log(
    log: Annotated[Path, typer.Argument(help="CSV log of a real robot.")],
    out: DatasetOutOpt,
    max_range_m: Annotated[
        float | None, typer.Option("--max-range-m", help="Clip ranges above this (metres).")
    ] = None,
    force: ForceOpt = False,
) -> None:
    """Convert a real robot's CSV log into a dataset."""
    import numpy as np

    from subsymbolic.exploration import Experience

    if max_range_m is not None and not (np.isfinite(max_range_m) and max_range_m > 0):
        raise InputError(f"must be a positive number (got {max_range_m})", "--max-range-m")
    _check_out(out, force)
    exp = Experience.from_csv(log, max_range_m=max_range_m)
    exp.save(out)  # atomic; a failure is a WriteError naming ``out``
    say(f"wrote {out}")
    for line in _summary_lines(exp):
        say(line)
    meta = exp.metadata
    say(
        f"rows: {meta['rows']}, episodes: {meta['episodes']}, "
        f"clipped readings: {meta['clipped_readings']}, "
        f"poses: {'known' if meta['poses_known'] else 'unknown'}"
    )

def dataset_info(
    path: Annotated[Path, typer.Argument(help="Dataset file (.npz).")],
) -> None:
    """Print a summary of a dataset: size, actions, resets, ranges and metadata."""
    import numpy as np

    from subsymbolic.exploration import Experience

    exp = Experience.load(path)
    say(str(path))
    for line in _summary_lines(exp):
        say(line)
    from subsymbolic.gym import reading_unit

    both = np.concatenate([exp.before, exp.after])
    unit = f" {reading_unit(exp)}" if reading_unit(exp) else ""
    what = "ranges" if unit else "readings (no unit)"
    say(f"{what}: min {both.min():.3f}{unit}, max {both.max():.3f}{unit}, "
        f"mean {both.mean():.3f}{unit}")
    if np.isfinite(exp.duration_s).any():
        say(
            f"time: {np.nansum(exp.duration_s):.1f} s "
            f"({np.nanmean(exp.duration_s):.2f} s per action)"
        )
    say("metadata:")
    for key in sorted(exp.metadata):
        value: Any = exp.metadata[key]
        text = json.dumps(value, sort_keys=True) if isinstance(value, dict | list) else value
        say(f"  {printable(key)}: {printable(text)}")


def register(app: typer.Typer) -> None:
    """Add ``explore``, ``import-log`` and the ``dataset`` group to ``app``."""
    command(app, "explore")(explore)
    command(app, "import-log")(import_log)
    command(dataset_app, "info")(dataset_info)
    app.add_typer(dataset_app, name="dataset")
