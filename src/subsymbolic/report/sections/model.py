"""What the method built, with its figures: the tasks in the arena and the map with its links."""

from __future__ import annotations

import functools
import math
from collections.abc import Sequence

from subsymbolic.report.arena_figures import plot_tasks
from subsymbolic.report.blocks import FigureJob, Heading, Image, Report
from subsymbolic.report.map_figure import WRAP_POLICY, full_links_path, plot_map
from subsymbolic.report.sections import ReportInputs, rel
from subsymbolic.report.sections.front import TITLE
from subsymbolic.report.tables import Table

__all__ = ["map_and_links", "tasks"]


def _pose(pose: Sequence[float]) -> str:
    return f"({pose[0]:.2f} m, {pose[1]:.2f} m, {math.degrees(pose[2]):.0f}°)"


def tasks(inputs: ReportInputs) -> Report:
    """The tasks' start and goal poses, as a table and in the arena."""
    out = inputs.figures_dir / "tasks.png"
    part = Report(TITLE)
    part.figures.append(FigureJob("tasks", functools.partial(
        plot_tasks, inputs.arena, inputs.tasks, out,
        robot_radius_m=inputs.config.robot.radius_m)))
    rows = tuple(
        (
            str(t.number),
            _pose(t.start),
            _pose(t.goal),
            f"{math.hypot(t.goal[0] - t.start[0], t.goal[1] - t.start[1]):.2f}",
        )
        for t in inputs.tasks
    )
    part.add(
        Heading("Tasks"),
        Table(("task", "start (x, y, heading)", "goal (x, y, heading)", "distance (m)"), rows),
        Image(rel(out),
              "The arena with the tasks: start S1, S2, … (green) and goal G1, G2, … (red); "
              "arrows show the heading, circles the robot's footprint."),
    )
    return part


def map_and_links(inputs: ReportInputs) -> Report:
    """The map's quality and its action-links, with the U-matrix figure."""
    model = inputs.model
    summary = model.summary()
    out = inputs.figures_dir / "map.png"
    part = Report(TITLE)
    part.figures.append(FigureJob("map", functools.partial(plot_map, model.som, model.links,
                                                           out)))
    no_in = len(model.links.units_without_incoming())
    rows = (
        ("perceptions", str(summary["samples"])),
        ("map", f"{summary['map']} = {model.som.n_units} units"),
        ("quantisation error", f"{summary['quantisation_error_m']:.4f} m"),
        ("topographic error", f"{summary['topographic_error']:.4f}"),
        ("unique action-links", str(summary["links"])),
        ("self-links (not searched)", str(summary["self_links"])),
        ("units with any link", f"{summary['units_with_links']} of {model.som.n_units}"),
        ("units without incoming link", f"{no_in} of {model.som.n_units}"),
    )
    part.add(
        Heading("The map and the action-links"),
        Table(("quantity", "value"), rows,
              "Quantisation error: mean distance of the exploration's perceptions to their best "
              "matching unit. Topographic error: share of perceptions whose two best units are "
              "not neighbours on the torus."),
        Image(rel(out),
              "Left: U-matrix (light: similar neighbours) with the action-links of the unit "
              "with the most links (ringed), coloured by action; "
              f"{WRAP_POLICY}. Right: links per unit; crosses mark units no link points "
              "to (where the original planner's search can dead-end). Every link, one small "
              "map per action (source to target, a dot at the target): "
              f"figures/{full_links_path(out).name} (and .pdf)."),
    )
    return part
