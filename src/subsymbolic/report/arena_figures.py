"""Figures drawn in the arena: single runs (:func:`plot_run`; several at once, faster:
:func:`plot_runs`) and the experiment's tasks (:func:`plot_tasks`).

The arena itself is drawn by :mod:`subsymbolic.world.drawing`; a pose is a dot with an arrow
showing its heading, in the figure and in its legend.
"""

from __future__ import annotations

import functools
import math
import os
from collections.abc import Mapping, Sequence
from pathlib import Path
from typing import Any, NamedTuple

import numpy as np
from matplotlib.axes import Axes
from matplotlib.figure import Figure
from matplotlib.legend_handler import HandlerBase
from matplotlib.lines import Line2D
from matplotlib.patches import Circle, FancyArrow

from subsymbolic.actions import ACTION_NAMES
from subsymbolic.io import atomic_write_csv
from subsymbolic.report.figures import FigureFiles, as_run_dict, save_with_numbers
from subsymbolic.report.render_pool import background_workers, run_in_background
from subsymbolic.report.saver import LayeredPNG
from subsymbolic.world.drawing import plot_arena

__all__ = ["RunPlot", "plot_run", "plot_runs", "plot_tasks"]

class _PoseHandle(Line2D):
    """A legend entry drawn like the figure's pose glyph: a dot with a heading arrow."""


class _PoseHandler(HandlerBase):
    """Draws a :class:`_PoseHandle` as a dot with an arrow pointing right."""

    def create_artists(self, legend: Any, orig_handle: Any, xdescent: float, ydescent: float,
                       width: float, height: float, fontsize: float, trans: Any) -> list[Any]:
        colour = orig_handle.get_color()
        y = height / 2 - ydescent
        x0 = -xdescent + 0.2 * width
        arrow = FancyArrow(x0, y, 0.75 * width, 0.0, width=0.12 * height,
                           head_width=0.6 * height, head_length=0.3 * width,
                           length_includes_head=True, color=colour, transform=trans)
        dot = Line2D([x0], [y], marker="o", ms=5, color=colour, transform=trans)
        return [arrow, dot]


def _pose_handle(colour: str, label: str) -> _PoseHandle:
    return _PoseHandle([], [], color=colour, label=label)


def _pose_arrow(ax: Axes, pose: Sequence[float], colour: str, label: str,
                length_m: float) -> list[Any]:
    x, y, h = float(pose[0]), float(pose[1]), float(pose[2])
    arrow = ax.add_patch(
        FancyArrow(x, y, length_m * math.cos(h), length_m * math.sin(h),
                   width=length_m * 0.1, head_width=length_m * 0.4, head_length=length_m * 0.4,
                   length_includes_head=True, color=colour, zorder=8)
    )
    (dot,) = ax.plot([x], [y], "o", color=colour, ms=5, zorder=9, label=label)
    return [arrow, dot]


class RunPlot(NamedTuple):
    """One run to draw with :func:`plot_runs` (the arguments of :func:`plot_run`)."""

    record: Any
    start_pose: Sequence[float]
    goal_pose: Sequence[float]
    out: Path
    title: str | None = None
    #: Replaces the outcome in the title ("complete" / "incomplete (reason)"), e.g. "arrived".
    outcome: str | None = None
    #: The run reached the goal's map unit away from the goal pose: the end is joined to the
    #: goal by a dotted line, in the legend as an aliased arrival.
    aliased: bool = False


#: The size of a run figure (inches).
_RUN_FIGSIZE = (7.2, 5.0)


def _run_axes(arena: Any) -> tuple[Figure, Axes, float]:
    """The part of a run figure that is the same for every run: the arena on its axes.

    Returns the figure, its axes and the length of the pose arrows (m).
    """
    fig = Figure(figsize=_RUN_FIGSIZE, layout="constrained")
    ax = fig.add_subplot()
    # the run's path is drawn below, thicker (the arena helper's thin one would lie under it)
    plot_arena(ax, arena, legend=False)
    # drawn two to a row in the report: fonts large enough to read there
    ax.tick_params(labelsize=11)
    ax.xaxis.label.set_fontsize(12)
    ax.yaxis.label.set_fontsize(12)
    x0, x1 = ax.get_xlim()
    y0, y1 = ax.get_ylim()
    return fig, ax, 0.06 * max(x1 - x0, y1 - y0)


def _run_trajectory(rec: Mapping[str, Any], start_pose: Sequence[float]) -> np.ndarray:
    traj = np.asarray(rec.get("trajectory") or [], dtype=np.float64)
    if traj.size == 0:
        traj = np.asarray([start_pose], dtype=np.float64)
    if traj.ndim != 2 or traj.shape[1] < 2:
        raise ValueError(f"trajectory must be (N, 2) or (N, 3), got shape {traj.shape}")
    return traj


def _draw_run(ax: Axes, length: float, rec: Mapping[str, Any], traj: np.ndarray,
              start_pose: Sequence[float], goal_pose: Sequence[float],
              robot_radius_m: float | None, title: str | None, outcome: str | None = None,
              aliased: bool = False) -> list[Any]:
    """Draw one run on :func:`_run_axes`'s axes: its path, poses, legend and title
    (``outcome`` and ``aliased``: see :class:`RunPlot`).

    Returns what was added (the legend last), so that it can be removed again.
    """
    added: list[Any] = []
    added += ax.plot(traj[:, 0], traj[:, 1], "-", color="#d2691e", lw=1.6, zorder=6)
    added += ax.plot(traj[:, 0], traj[:, 1], ".", color="#d2691e", ms=3, zorder=6)
    if robot_radius_m is not None:
        for pose, colour in ((start_pose, "tab:green"), (goal_pose, "tab:red")):
            added.append(ax.add_patch(Circle((float(pose[0]), float(pose[1])), robot_radius_m,
                                             fill=False, edgecolor=colour, lw=1.0, zorder=7)))
    added += _pose_arrow(ax, start_pose, "tab:green", "start", length)
    added += _pose_arrow(ax, goal_pose, "tab:red", "goal", length)
    handles: list[Any] = [_pose_handle("tab:green", "start"), _pose_handle("tab:red", "goal")]
    if traj.shape[0] > 1:
        if traj.shape[1] >= 3:
            added += _pose_arrow(ax, traj[-1], "black", "end", 0.7 * length)
            handles.append(_pose_handle("black", "end"))
        else:
            added += ax.plot([traj[-1, 0]], [traj[-1, 1]], "o", color="black", ms=5, zorder=9)
            handles.append(Line2D([], [], color="black", marker="o", ls="", ms=5, label="end"))
    handles.append(Line2D([], [], color="#d2691e", lw=1.6, marker=".", label="trajectory"))
    if aliased:
        added += ax.plot([traj[-1, 0], float(goal_pose[0])], [traj[-1, 1], float(goal_pose[1])],
                         ":", color=_ALIASED_COLOUR, lw=1.8, zorder=7)
        handles.append(Line2D([], [], color=_ALIASED_COLOUR, ls=":", lw=1.8,
                              label="aliased"))
    planner = str(rec.get("planner", "?"))
    complete = bool(rec.get("complete", False))
    state = outcome or ("complete" if complete else f"incomplete ({rec.get('reason', '?')})")
    where = ""
    if "task" in rec and "run" in rec:
        where = f"task {rec['task']}, run {rec['run']}: "
    head = title or f"{where}{planner} planner"
    sim = rec.get("sim_time_s")
    sim_text = "" if sim is None else f", {float(sim):.0f} s simulated"
    dist = rec.get("final_distance_m")
    dist_text = "" if dist is None else f", ends {float(dist):.2f} m from goal"
    # at the top of the axes (their ticks are below): placed, not searched for at every draw;
    # the outcome goes on the first line, so that the longest second line still fits the figure
    # (a clipped "incomplete" reads as "complete")
    ax.set_title(f"{head}: {state}\n{int(rec.get('actions', 0))} actions{sim_text}{dist_text}",
                 fontsize=13, y=1.0, parse_math=False)  # user strings are drawn literally
    added.append(ax.legend(handles=handles, loc="upper left", bbox_to_anchor=(1.01, 1.0),
                           fontsize=11, frameon=False,
                           handler_map={_PoseHandle: _PoseHandler()}))
    return added


#: The dotted line from an aliased arrival's end to the goal.
_ALIASED_COLOUR = "tab:purple"

_RUN_CSV_HEADER = ("step", "x_m", "y_m", "heading_deg", "action")


def _run_table(rec: Mapping[str, Any], traj: np.ndarray) -> list[tuple[Any, ...]]:
    taken = list(rec.get("actions_taken") or [])
    heading = traj[:, 2] if traj.shape[1] >= 3 else np.full(traj.shape[0], np.nan)
    table = []
    for i in range(traj.shape[0]):
        act: Any = None
        if i >= 1 and i - 1 < len(taken):
            a = int(taken[i - 1])
            act = ACTION_NAMES[a] if 0 <= a < len(ACTION_NAMES) else a
        table.append((i, float(traj[i, 0]), float(traj[i, 1]),
                      math.degrees(float(heading[i])), act))
    return table


def plot_run(
    arena: Any,
    record_or_dict: Any,
    start_pose: Sequence[float],
    goal_pose: Sequence[float],
    out: str | os.PathLike[str],
    *,
    robot_radius_m: float | None = None,
    title: str | None = None,
) -> FigureFiles:
    """Draw one run in the arena: trajectory, start and goal (arrows show the heading).

    The title names the planner, whether the run was complete (and why it ended), the number of
    actions and the simulated time. The CSV holds the trajectory: ``step, x_m, y_m,
    heading_deg, action`` (the action that led to the pose; empty for the start). Several runs
    in one arena: :func:`plot_runs` (the same figures, drawn faster).

    Parameters
    ----------
    arena
        The :class:`~subsymbolic.world.arena.Arena`.
    record_or_dict
        A :class:`~subsymbolic.agent.RunRecord` or a run result dict (``planner``, ``complete``,
        ``reason``, ``actions``, ``trajectory``, optionally ``sim_time_s``, ``actions_taken``,
        ``task``, ``run``).
    start_pose, goal_pose
        ``(x_m, y_m, heading_rad)``.
    out
        Figure path (``.png``; PDF and CSV beside it).
    robot_radius_m
        If given, the robot's disc is outlined at the start and the goal.
    title
        Replaces the first line of the default title.

    Returns
    -------
    FigureFiles

    Examples
    --------
    >>> # plot_run(world.arena, record, start, goal, "run.png")
    """
    rec = as_run_dict(record_or_dict)
    traj = _run_trajectory(rec, start_pose)
    fig, ax, length = _run_axes(arena)
    _draw_run(ax, length, rec, traj, start_pose, goal_pose, robot_radius_m, title)
    return save_with_numbers(fig, out, _RUN_CSV_HEADER, _run_table(rec, traj))


def plot_runs(arena: Any, runs: Sequence[RunPlot], *,
              robot_radius_m: float | None = None) -> list[FigureFiles]:
    """Draw several runs in one arena, one figure each: :func:`plot_run`'s figures, faster.

    The arena, its axes and their ticks are built once and each run is drawn on them in turn;
    its PNG is the arena's pixels, drawn once (again only where the layout or the legend
    changes), with the run drawn over them (:class:`~subsymbolic.report.saver.LayeredPNG`);
    the files are pixel for pixel :func:`plot_run`'s. Inside
    :func:`~subsymbolic.report.render_pool.background_rendering` the runs are shared among the
    renderers, each drawing its share in the background.

    Parameters
    ----------
    arena
        The :class:`~subsymbolic.world.arena.Arena`.
    runs
        The runs (record, start and goal poses, figure path, optional title).
    robot_radius_m
        If given, the robot's disc is outlined at the start and the goal.

    Returns
    -------
    list of FigureFiles
        In the order of ``runs``.

    Examples
    --------
    >>> # plot_runs(arena, [RunPlot(record, start, goal, Path("run.png"))])
    """
    items = []
    for run in runs:
        rec = as_run_dict(run.record)
        items.append((rec, _run_trajectory(rec, run.start_pose), run))
    files = [FigureFiles(p.with_suffix(".png"), p.with_suffix(".pdf"), p.with_suffix(".csv"))
             for p in (Path(run.out) for run in runs)]
    shares = max(1, min(background_workers(), len(items)))
    for k in range(shares):
        share = items[k::shares]
        if share:
            run_in_background(functools.partial(_draw_runs, arena, share, robot_radius_m),
                              f"{Path(share[0][2].out).name} and {len(share) - 1} more",
                              figures=len(share))
    return files


def _draw_runs(arena: Any, items: Sequence[tuple[dict[str, Any], np.ndarray, RunPlot]],
               robot_radius_m: float | None) -> None:
    """Draw and write the figures of :func:`plot_runs` on one reused figure."""
    fig, ax, length = _run_axes(arena)
    layered = LayeredPNG(fig)

    def draw(rec: dict[str, Any], traj: np.ndarray, run: RunPlot) -> list[Any]:
        return _draw_run(ax, length, rec, traj, run.start_pose, run.goal_pose, robot_radius_m,
                         run.title, run.outcome, run.aliased)

    for rec, traj, run in items:
        atomic_write_csv(Path(run.out).with_suffix(".csv"), _RUN_CSV_HEADER,
                         _run_table(rec, traj))
        added = draw(rec, traj, run)
        # the arena as it was before any run was drawn, the run (and the title) as it is now
        key = layered.fingerprint(run.out, fresh=[*added, ax.title])
        if not layered.is_drawn(run.out, key):
            # the legend (one of a few) belongs to the arena's pixels; the rest is the run's
            labels = tuple(t.get_text() for t in added[-1].get_texts())
            layered.save([*added[:-1], ax.title], run.out, key, layer_key=labels)
        for artist in added:
            artist.remove()


def _draw_tasks(ax: Axes, arena: Any, ordered: Sequence[Any], robot_radius_m: float | None,
                legend: bool) -> None:
    """The arena with start ``S<k>`` / goal ``G<k>`` glyphs of every task and a dotted line."""
    numbers = [int(t.number) for t in ordered]
    if numbers == list(range(1, len(ordered) + 1)):
        # plot_arena labels the k-th pair S<k>/G<k>
        plot_arena(ax, arena, tasks=[(t.start, t.goal) for t in ordered],
                   robot_radius_m=robot_radius_m, legend=legend)
    else:
        plot_arena(ax, arena, robot_radius_m=robot_radius_m, legend=legend)
        x0, x1 = ax.get_xlim()
        y0, y1 = ax.get_ylim()
        length = 0.06 * max(x1 - x0, y1 - y0)
        for t in ordered:
            for pose, colour, letter in ((t.start, "tab:green", "S"), (t.goal, "tab:red", "G")):
                _pose_arrow(ax, pose, colour, "", length)
                ax.annotate(f"{letter}{t.number}", (pose[0], pose[1]), xytext=(4, 4),
                            textcoords="offset points", fontsize=8, color=colour)
    for t in ordered:
        ax.plot([t.start[0], t.goal[0]], [t.start[1], t.goal[1]], ":", color="0.35", lw=0.8,
                zorder=4)


def plot_tasks(arena: Any, tasks: Sequence[Any], out: str | os.PathLike[str], *,
               robot_radius_m: float | None = None) -> FigureFiles:
    """Draw the arena with the experiment's tasks: start ``S<k>`` and goal ``G<k>`` of task k.

    The CSV has one row per task: ``task, start_x_m, start_y_m, start_heading_deg, goal_x_m,
    goal_y_m, goal_heading_deg, distance_m``.

    Parameters
    ----------
    arena
        The :class:`~subsymbolic.world.arena.Arena`.
    tasks
        :class:`~subsymbolic.experiment.tasks.Task` objects (``number``, ``start``, ``goal``,
        headings in radians).
    out
        Figure path (``.png``; PDF and CSV beside it).
    robot_radius_m
        If given, the robot's disc is outlined at every pose.

    Returns
    -------
    FigureFiles

    Examples
    --------
    >>> # plot_tasks(load_arena("lab"), tasks, "figures/tasks.png")
    """
    ordered = sorted(tasks, key=lambda t: int(t.number))
    fig = Figure(figsize=(13.0, 5.6), layout="constrained")
    ax_all, ax_zoom = fig.subplots(1, 2, gridspec_kw={"width_ratios": [1.25, 1.0]})
    for ax in (ax_all, ax_zoom):
        _draw_tasks(ax, arena, ordered, robot_radius_m, legend=ax is ax_all)
    ax_all.set_title(f"{getattr(arena, 'name', '') or 'arena'}: {len(ordered)} tasks "
                     "(S = start, G = goal; arrows show heading)", fontsize=10, y=1.0,
                     parse_math=False)  # the arena's name is drawn literally
    # zoom on the poses (plus the robot's footprint and a margin)
    xy = np.array([p[:2] for t in ordered for p in (t.start, t.goal)], dtype=np.float64)
    if xy.size:
        margin = 2.0 * (robot_radius_m or 0.0) + 0.25
        (x0, y0), (x1, y1) = xy.min(axis=0) - margin, xy.max(axis=0) + margin
        half = 0.5 * max(x1 - x0, y1 - y0)
        cx, cy = 0.5 * (x0 + x1), 0.5 * (y0 + y1)
        ax_zoom.set_xlim(cx - half, cx + half)
        ax_zoom.set_ylim(cy - half, cy + half)
    ax_zoom.set_title("close-up of the task poses (dotted: start to goal)", fontsize=10, y=1.0)
    table = [
        (int(t.number), float(t.start[0]), float(t.start[1]), math.degrees(float(t.start[2])),
         float(t.goal[0]), float(t.goal[1]), math.degrees(float(t.goal[2])),
         math.hypot(float(t.goal[0]) - float(t.start[0]), float(t.goal[1]) - float(t.start[1])))
        for t in ordered
    ]
    header = ("task", "start_x_m", "start_y_m", "start_heading_deg", "goal_x_m", "goal_y_m",
              "goal_heading_deg", "distance_m")
    return save_with_numbers(fig, out, header, table)
