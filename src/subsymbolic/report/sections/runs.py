"""The example trajectories: one run per task and planner, drawn in the arena."""

from __future__ import annotations

import functools
from collections.abc import Sequence
from pathlib import Path
from typing import Any

from subsymbolic.experiment.tasks import Task
from subsymbolic.report.arena_figures import RunPlot, plot_runs
from subsymbolic.report.blocks import FigureJob, Gallery, Heading, Image, Paragraph, Report
from subsymbolic.report.sections import ReportInputs, rel
from subsymbolic.report.sections.front import TITLE

__all__ = ["STEP", "example_runs", "trajectories"]

#: The name of the example runs' figure job (drawn first, see
#: :func:`subsymbolic.report.report.write_report`).
STEP = "trajectories"


def trajectories(inputs: ReportInputs) -> Report:
    """:func:`example_runs` of a report's inputs."""
    return example_runs(inputs.results, inputs.tasks, inputs.planners, inputs.arena,
                        inputs.figures_dir, inputs.config.robot.radius_m)


def example_runs(results: Sequence[dict[str, Any]], tasks: Sequence[Task],
                 planners: Sequence[str], arena: Any, figures_dir: Path,
                 robot_radius_m: float) -> Report:
    """One run per task and planner: the first complete one, or run 1 where none is complete.

    It needs none of the model, so that a report can start drawing it before the model is
    read. The runs are drawn on one figure (:func:`subsymbolic.report.arena_figures.plot_runs`).
    """
    runs: list[RunPlot] = []
    captions: list[str] = []
    for task in tasks:
        for p in planners:
            cell = sorted((r for r in results if int(r["task"]) == task.number
                           and r["planner"] == p), key=lambda r: int(r["run"]))
            if not cell:
                continue
            chosen = next((r for r in cell if r["complete"]), cell[0])
            why = "first complete run" if chosen["complete"] else "no run complete: first run"
            runs.append(RunPlot(chosen, task.start, task.goal,
                                figures_dir / f"run_t{task.number}_{p}.png"))
            captions.append(f"Task {task.number}, {p}, run {chosen['run']} ({why}).")
    part = Report(TITLE)
    part.figures.append(FigureJob(STEP, functools.partial(plot_runs, arena, runs,
                                                          robot_radius_m=robot_radius_m)))
    images = [Image(rel(run.out.with_suffix(".png")), caption)
              for run, caption in zip(runs, captions, strict=True)]
    part.add(
        Heading("Example trajectories"),
        Paragraph("One run per task and planner: the first complete run (lowest run number), or "
                  "run 1 when no run of that cell was complete."),
    )
    if images:
        part.add(Gallery(tuple(images)))
    else:
        part.add(Paragraph("No runs are stored yet."))
    return part
