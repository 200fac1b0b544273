"""The example trajectories: one run per task and planner, drawn in the arena."""

from __future__ import annotations

import functools
import math
from collections.abc import Sequence
from pathlib import Path
from typing import Any

from subsymbolic.experiment.success import GOAL_UNIT, Reading, arrival_reading
from subsymbolic.experiment.tasks import Task
from subsymbolic.report.animation import write_step_throughs
from subsymbolic.report.arena_figures import RunPlot, plot_runs
from subsymbolic.report.blocks import FigureJob, Gallery, Heading, Image, Paragraph, Report
from subsymbolic.report.sections import ReportInputs, rel
from subsymbolic.report.sections.front import TITLE

__all__ = ["STEP", "STEPS", "choose_run", "example_runs", "trajectories"]

#: The name of the example runs' figure job (drawn first, see
#: :func:`subsymbolic.report.report.write_report`).
STEP = "trajectories"
#: The name of the example runs' step-throughs job (it needs the model: drawn after it is read).
STEPS = "step-throughs"


def trajectories(inputs: ReportInputs) -> Report:
    """:func:`example_runs` of a report's inputs, and a step-through page of each example run
    (``run_t<task>_<planner>.html`` beside its figure:
    :func:`subsymbolic.report.animation.write_step_throughs`)."""
    arrival = arrival_reading(inputs.config.experiment)
    part = example_runs(inputs.results, inputs.tasks, inputs.planners, inputs.arena,
                        inputs.figures_dir, inputs.config.robot.radius_m, arrival)
    pages = [(chosen, inputs.figures_dir / f"run_t{task.number}_{p}.html")
             for task, p, chosen, _ in _chosen(inputs.results, inputs.tasks, inputs.planners,
                                               arrival)]
    if pages and not inputs.step_throughs:
        part.add(Paragraph(
            "Any example run (or any other) can be stepped through, step by step with its plans: "
            "`subsymbolic report RUN_DIR --step-throughs` writes a page beside each example "
            "figure (figures/run_t<task>_<planner>.html, linked under it; a few seconds of "
            "drawing per run), and `subsymbolic animate RUN_DIR --task T --planner P --run R "
            "--out FILE` one run as .html, .gif or .mp4."))
    elif pages:
        part.figures.append(FigureJob(STEPS, functools.partial(
            write_step_throughs, inputs.config, inputs.tasks, inputs.model, inputs.arena, pages)))
        part.add(Paragraph(
            "Each example run can be stepped through: figures/run_t<task>_<planner>.html (the "
            "'step-through' link under its figure) shows every step, with a slider and "
            "play/pause: the robot and its sonar cones, the trail, the action taken, and on the "
            "map the perceived unit, the goal unit and the plan (guessed links dashed). The plans "
            "come from replaying the run from its seed; a run whose replay does not repeat the "
            "stored one gets no page. Any run: `subsymbolic animate RUN_DIR --task T --planner P "
            "--run R --out FILE` (.html, .gif or .mp4)."))
    return part


def _chosen(results: Sequence[dict[str, Any]], tasks: Sequence[Task], planners: Sequence[str],
            arrival: Reading) -> list[tuple[Task, str, dict[str, Any], str]]:
    """The example run of each task and planner with runs: ``(task, planner, run, why)``."""
    out = []
    for task in tasks:
        for p in planners:
            cell = [r for r in results if int(r["task"]) == task.number and r["planner"] == p]
            if cell:
                out.append((task, p, *choose_run(cell, arrival)))
    return out


def choose_run(cell: Sequence[dict[str, Any]], arrival: Reading) -> tuple[dict[str, Any], str]:
    """The example run of one cell and why: the first run that arrived, else the first that
    reached the goal unit (an aliased arrival, or one facing away), else the first run.

    Examples
    --------
    >>> from subsymbolic.config import ExperimentConfig
    >>> arrive = arrival_reading(ExperimentConfig())
    >>> runs = [{"run": 1, "complete": True, "final_distance_m": 1.7,
    ...          "final_heading_error_deg": 10.0},
    ...         {"run": 2, "complete": True, "final_distance_m": 0.2,
    ...          "final_heading_error_deg": 10.0}]
    >>> [(r["run"], why) for r, why in (choose_run(runs, arrive), choose_run(runs[:1], arrive))]
    ... # doctest: +NORMALIZE_WHITESPACE
    [(2, 'first run that arrived'),
     (1, 'no run arrived: first complete run, an aliased arrival 1.70 m from the goal')]
    """
    ordered = sorted(cell, key=lambda r: int(r["run"]))
    came = next((r for r in ordered if arrival.success(r)), None)
    if came is not None:
        return came, "first run that arrived"
    done = next((r for r in ordered if GOAL_UNIT.success(r)), None)
    if done is None:
        return ordered[0], "no run complete: first run"
    return done, f"no run arrived: first complete run, {_miss(done, arrival)}"


def _far(run: dict[str, Any], arrival: Reading) -> bool:
    far_m = arrival.config.far_from_goal_m if arrival.config is not None else math.inf
    distance = float(run.get("final_distance_m", math.nan))
    return not math.isfinite(distance) or distance > far_m


def _miss(run: dict[str, Any], arrival: Reading) -> str:
    """How a complete run that did not arrive missed the goal pose."""
    if _far(run, arrival):
        return f"an aliased arrival {float(run['final_distance_m']):.2f} m from the goal"
    return (f"{float(run['final_distance_m']):.2f} m but "
            f"{abs(float(run['final_heading_error_deg'])):.0f} deg from the goal pose")


def _outcome(run: dict[str, Any], arrival: Reading) -> tuple[str | None, bool]:
    """The figure's outcome text and whether it is an aliased arrival."""
    if arrival.success(run):
        return "arrived", False
    if not GOAL_UNIT.success(run):
        return None, False
    if _far(run, arrival):
        return "aliased arrival", True
    return "goal unit, heading off", False


def example_runs(results: Sequence[dict[str, Any]], tasks: Sequence[Task],
                 planners: Sequence[str], arena: Any, figures_dir: Path,
                 robot_radius_m: float, arrival: Reading) -> Report:
    """One run per task and planner (:func:`choose_run`), chosen among the runs that arrived
    where any did; an aliased arrival is drawn and titled as such.

    It needs none of the model, so that a report can start drawing it before the model is
    read. The runs are drawn on one figure (:func:`subsymbolic.report.arena_figures.plot_runs`).
    """
    runs: list[RunPlot] = []
    captions: list[str] = []
    for task, p, chosen, why in _chosen(results, tasks, planners, arrival):
        outcome, aliased = _outcome(chosen, arrival)
        runs.append(RunPlot(chosen, task.start, task.goal,
                            figures_dir / f"run_t{task.number}_{p}.png",
                            outcome=outcome, aliased=aliased))
        captions.append(f"Task {task.number}, {p}, run {chosen['run']} ({why}).")
    part = Report(TITLE)
    part.figures.append(FigureJob(STEP, functools.partial(plot_runs, arena, runs,
                                                          robot_radius_m=robot_radius_m)))
    images = [Image(rel(run.out.with_suffix(".png")), caption)
              for run, caption in zip(runs, captions, strict=True)]
    part.add(
        Heading("Example trajectories"),
        Paragraph("One run per task and planner, of the root exploration: the first run that "
                  "arrived (lowest run number); where none arrived, the first that reached the "
                  "goal unit (titled 'aliased arrival' when it ended away from the goal, a dotted "
                  "line joining its end to the goal); where none did, run 1."),
    )
    if images:
        part.add(Gallery(tuple(images)))
    else:
        part.add(Paragraph("No runs are stored yet."))
    return part
