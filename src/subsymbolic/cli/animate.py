"""CLI command ``subsymbolic animate``: a step-through of one stored run (GIF, MP4 or HTML)."""

from __future__ import annotations

from pathlib import Path
from typing import Annotated

import typer

from subsymbolic.cli._common import ForceOpt, RunDirArg, check_count, command, say


def animate_command(
    run_dir: RunDirArg,
    task: Annotated[int, typer.Option("--task", "-t", help="Task number (from 1).")],
    planner: Annotated[str, typer.Option("--planner", "-p", help="Planner name.")],
    run: Annotated[int, typer.Option("--run", "-r", help="Run number (from 1).")],
    out: Annotated[
        Path,
        typer.Option("--out", "-o",
                     help="Output file: .gif, .mp4 (needs the 'video' extra) or .html (one "
                          "self-contained page with a slider and play/pause)."),
    ],
    fps: Annotated[float, typer.Option(help="Frames (steps) per second.")] = 4.0,
    force: ForceOpt = False,
) -> None:
    """Step through one stored run: a GIF, an MP4 or one HTML page with a slider.

    Each step shows the robot, its sonar cones and trail in the arena, the action taken, and
    the map with the perceived unit, the goal unit and the plan (guessed links dashed).

    The plans are not stored: the run is made again from the root seed and its identity, and
    the command refuses unless the replay repeats the stored run exactly.
    """
    import math

    from subsymbolic.errors import InputError
    from subsymbolic.outputs import check_output
    from subsymbolic.report.animation import ANIMATION_SUFFIXES, StepThrough, write_animation
    from subsymbolic.report.replay import replay_run

    check_count(task, "--task")
    check_count(run, "--run")
    if not (math.isfinite(fps) and 0.1 <= fps <= 60.0):
        raise InputError(f"must be between 0.1 and 60 frames per second (got {fps})", "--fps")
    if out.suffix.lower() not in ANIMATION_SUFFIXES:
        raise InputError(f"the file must end in {', '.join(ANIMATION_SUFFIXES)}", "--out")
    check_output(out, "animation", force=force)
    replay = replay_run(run_dir, task, planner, run)
    steps = StepThrough(replay)
    written = write_animation(steps, out, fps=fps)
    rec = replay.record
    state = "complete" if rec["complete"] else f"incomplete ({rec['reason']})"
    say(f"wrote {written}: {steps.n_frames} frames, {steps.title.lower()}, {state}, "
        f"{'arrived' if replay.arrived else 'did not arrive'}")


def register(app: typer.Typer) -> None:
    """Add ``animate`` to ``app``."""
    command(app, "animate")(animate_command)
