"""The experiment's figures: the map, single runs, the tasks and the paper's Figures 8 and 9.

Every function builds a :class:`matplotlib.figure.Figure` (never pyplot), writes it with
:func:`subsymbolic.report.arena_plot.save_figure` (PNG plus a PDF beside it, atomically) and
writes the numbers it drew as a CSV file beside the figure (same stem, ``.csv``), so every bar
and every arrow can be checked without reading pixels. Each returns the three paths as a
:class:`FigureFiles`.

* :func:`plot_map` -- the U-matrix of the toroidal map with the action-links and the link
  counts per unit.
* :func:`plot_run` -- one run in the arena: trajectory, start and goal poses;
  :func:`plot_runs` -- several, faster.
* :func:`plot_tasks` -- the arena with the experiment's tasks, numbered.
* :func:`plot_failure_rates` -- Fig. 8: failure rate per task and planner, ours with a 95 %
  Wilson interval, beside the paper's Table 1.
* :func:`plot_mean_actions` -- Fig. 9: mean (SD) number of actions of the complete runs, beside
  the paper's Table 2.

In CSV files a missing value (no runs, no paper value) is an empty cell.
"""

from __future__ import annotations

import csv
import functools
import math
import os
from collections.abc import Iterable, Mapping, Sequence
from pathlib import Path
from typing import Any, NamedTuple

import numpy as np
from matplotlib.axes import Axes
from matplotlib.figure import Figure
from matplotlib.legend_handler import HandlerBase
from matplotlib.lines import Line2D
from matplotlib.patches import FancyArrow, Patch

from subsymbolic.actions import ACTION_NAMES
from subsymbolic.experiment.stats import actions_table, failure_table
from subsymbolic.io import atomic_write_csv
from subsymbolic.report.arena_plot import plot_arena, save_figure

__all__ = [
    "ACTION_COLOURS",
    "PLANNER_COLOURS",
    "WRAP_POLICY",
    "FigureFiles",
    "RunPlot",
    "full_links_path",
    "link_segments",
    "planner_colour",
    "plot_failure_rates",
    "plot_map",
    "plot_mean_actions",
    "plot_run",
    "plot_runs",
    "plot_tasks",
    "read_csv",
]

#: Colour of each planner in every figure.
PLANNER_COLOURS: dict[str, str] = {
    "original": "#1f77b4",
    "neighbourhood": "#ff7f0e",
    "rbf": "#2ca02c",
}
_EXTRA_COLOURS = ("#9467bd", "#8c564b", "#e377c2", "#7f7f7f", "#bcbd22", "#17becf")
#: Colour of each action (by id) in the map figure.
ACTION_COLOURS: tuple[str, ...] = ("#1f77b4", "#d62728", "#2ca02c", "#9467bd")

#: How the map figure draws a link that is shortest the other way round the torus.
WRAP_POLICY = (
    "links whose shortest way round the torus crosses the map border are drawn from their "
    "source along that shortest displacement and clipped at the border, so they show as short "
    "stubs leaving the map"
)


class FigureFiles(NamedTuple):
    """The files one figure function wrote."""

    png: Path
    pdf: Path
    csv: Path


# ------------------------------------------------------------------------------------ helpers


def planner_colour(planner: str, planners: Sequence[str] = ()) -> str:
    """The colour of ``planner``: fixed for the paper's three, from a cycle for others.

    Examples
    --------
    >>> planner_colour("rbf")
    '#2ca02c'
    """
    if planner in PLANNER_COLOURS:
        return PLANNER_COLOURS[planner]
    others = [p for p in planners if p not in PLANNER_COLOURS]
    i = others.index(planner) if planner in others else len(others)
    return _EXTRA_COLOURS[i % len(_EXTRA_COLOURS)]


def _write_csv(
    path: str | os.PathLike[str], header: Sequence[str], rows: Iterable[Sequence[Any]]
) -> Path:
    # the package's one CSV writer: empty cells for None / NaN, ``repr`` floats, true/false
    return atomic_write_csv(path, header, rows)


def read_csv(path: str | os.PathLike[str]) -> list[dict[str, str]]:
    """Read a CSV file written by one of this module's functions as a list of dicts.

    Examples
    --------
    >>> import tempfile
    >>> p = Path(tempfile.mkdtemp()) / "t.csv"
    >>> _ = _write_csv(p, ["a", "b"], [[1, float("nan")]])
    >>> read_csv(p)
    [{'a': '1', 'b': ''}]
    """
    with open(path, newline="", encoding="utf-8") as fh:
        return list(csv.DictReader(fh))


def _save(fig: Figure, out: str | os.PathLike[str], header: Sequence[str],
          rows: Iterable[Sequence[Any]]) -> FigureFiles:
    png, pdf = save_figure(fig, out)
    table = _write_csv(png.with_suffix(".csv"), header, rows)
    return FigureFiles(png, pdf, table)


def _as_dict(record: Any) -> dict[str, Any]:
    if isinstance(record, Mapping):
        return dict(record)
    to_dict = getattr(record, "to_dict", None)
    if callable(to_dict):
        out = to_dict()
        if isinstance(out, Mapping):
            return dict(out)
    raise TypeError(f"expected a RunRecord or a run result dict, got {type(record).__name__}")


# ---------------------------------------------------------------------------------------- map


def _torus_delta(d: np.ndarray, size: int, toroidal: bool) -> np.ndarray:
    """The shortest signed displacement along an axis of ``size`` (wrapping if toroidal)."""
    if not toroidal:
        return d
    return (d + size // 2) % size - size // 2


def link_segments(
    rows: int, cols: int, source: np.ndarray, target: np.ndarray, toroidal: bool = True
) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
    """Arrow geometry of links on the map grid: ``(x, y, dx, dy, wraps)``.

    ``x`` is the source's column and ``y`` its row; ``(dx, dy)`` is the shortest displacement
    to the target (the short way round on a toroidal map); ``wraps`` says whether the arrow's end
    lies outside the grid (the link crosses the border).

    Examples
    --------
    >>> x, y, dx, dy, wraps = link_segments(30, 30, np.array([0, 0]), np.array([1, 29]))
    >>> dx.tolist(), dy.tolist(), wraps.tolist()
    ([1, -1], [0, 0], [False, True])
    """
    src = np.asarray(source, dtype=np.int64)
    tgt = np.asarray(target, dtype=np.int64)
    r0, c0 = np.divmod(src, cols)
    r1, c1 = np.divmod(tgt, cols)
    dy = _torus_delta(r1 - r0, rows, toroidal)
    dx = _torus_delta(c1 - c0, cols, toroidal)
    ex, ey = c0 + dx, r0 + dy
    wraps = (ex < 0) | (ex >= cols) | (ey < 0) | (ey >= rows)
    return c0, r0, dx, dy, wraps


def full_links_path(out: str | os.PathLike[str]) -> Path:
    """Where :func:`plot_map` writes the full drawing of every link: ``<stem>_links.png``.

    Examples
    --------
    >>> full_links_path("figures/map.png").name
    'map_links.png'
    """
    p = Path(out)
    return p.with_name(p.with_suffix("").name + "_links.png")


def _quiver_links(ax: Axes, x: np.ndarray, y: np.ndarray, dx: np.ndarray, dy: np.ndarray,
                  action: np.ndarray, width: float, alpha: float, headwidth: float = 4.0
                  ) -> list[Line2D]:
    handles = []
    for a in range(len(ACTION_NAMES)):
        sel = action == a
        colour = ACTION_COLOURS[a % len(ACTION_COLOURS)]
        if np.any(sel):
            ax.quiver(
                x[sel], y[sel], dx[sel], dy[sel], color=colour, angles="xy", scale_units="xy",
                scale=1.0, width=width, headwidth=headwidth, headlength=headwidth + 1.0,
                headaxislength=headwidth + 0.5, alpha=alpha, zorder=3,
            )
        handles.append(
            Line2D([], [], color=colour, lw=2.0, label=f"{ACTION_NAMES[a]} ({int(np.sum(sel))})")
        )
    return handles


def plot_map(som: Any, links: Any, out: str | os.PathLike[str],
             unit: int | None = None) -> FigureFiles:
    """Draw the map: the U-matrix with one unit's action-links, and the links per unit.

    The left panel shows the U-matrix (mean weight distance of each unit to its neighbours, in
    metres of sonar range) as a grey image on the ``rows x cols`` grid, with the action-links of
    one unit -- ``unit``, by default the unit with the most links -- drawn as arrows from source
    to target, coloured by action (its outgoing links solid, its incoming ones faint). Links take
    the shortest way round the torus; see :data:`WRAP_POLICY`. The right panel shows each unit's
    number of links (in + out, self-links excluded); units that no link points to -- the gaps
    the RBF planner fills -- are crossed. Every link at once, a dense drawing, is written as its
    own figure, :func:`full_links_path` (``<stem>_links.png`` and ``.pdf``).

    The CSV beside the figure has one row per unit: ``unit, row, col, u_matrix, in_degree,
    out_degree, degree, no_incoming``.

    Parameters
    ----------
    som
        A fitted :class:`~subsymbolic.perception.som.SelfOrganisingMap`.
    links
        Its :class:`~subsymbolic.planning.links.ActionLinks`.
    out
        Figure path (``.png``; the PDF and CSV are written beside it).
    unit
        The unit whose links the left panel draws (default: the one with the most links).

    Returns
    -------
    FigureFiles

    Examples
    --------
    >>> # plot_map(model.som, model.links, "figures/map.png")
    """
    rows, cols = int(som.rows), int(som.cols)
    toroidal = bool(getattr(som, "toroidal", True))
    umat = np.asarray(som.u_matrix(), dtype=np.float64).reshape(rows, cols)
    n_units = rows * cols
    in_deg = np.asarray(links.in_degree, dtype=np.int64)
    out_deg = np.asarray(links.out_degree, dtype=np.int64)
    if in_deg.shape != (n_units,) or out_deg.shape != (n_units,):
        raise ValueError(
            f"links are over {in_deg.shape[0]} units but the map has {n_units} units"
        )
    degree = in_deg + out_deg
    no_in = in_deg == 0

    source = np.asarray(links.source)
    target = np.asarray(links.target)
    action = np.asarray(links.action)
    x, y, dx, dy, wraps = link_segments(rows, cols, source, target, toroidal)
    if unit is None:
        unit = int(np.argmax(degree)) if n_units else 0
    if not 0 <= unit < n_units:
        raise ValueError(f"unit {unit} is not on the {rows}x{cols} map")
    extent = (-0.5, cols - 0.5, rows - 0.5, -0.5)
    big = max(rows, cols) > 20

    # -- the overview: one unit's links over the U-matrix, and the counts per unit
    width = 13.0
    height = max(3.5, min(9.0, width / 2.25 * rows / max(cols, 1) + 1.0))
    fig = Figure(figsize=(width, height), layout="constrained")
    ax_u, ax_d = fig.subplots(1, 2)
    # interpolation_stage="rgba": colour the map's units, then enlarge them (the same pixels as
    # enlarging the data first, at "nearest"; colouring every pixel of the figure is slow).
    # interpolation="none" is "nearest" in the PNG (Agg falls back to it, pixel for pixel);
    # the PDF embeds the map at its own rows x cols, each unit a cell the viewer scales,
    # instead of an image enlarged to 150 dpi first (most of the PDF's time and size)
    im = ax_u.imshow(umat, cmap="Greys", extent=extent, interpolation="none",
                     interpolation_stage="rgba")
    fig.colorbar(im, ax=ax_u, shrink=0.85, label="U-matrix: mean distance to neighbours (m)")
    outgoing = source == unit
    incoming = (target == unit) & ~outgoing
    if np.any(incoming):
        _quiver_links(ax_u, x[incoming], y[incoming], dx[incoming], dy[incoming],
                      action[incoming], 0.004 if big else 0.006, 0.45)
    handles = _quiver_links(ax_u, x[outgoing], y[outgoing], dx[outgoing], dy[outgoing],
                            action[outgoing], 0.006 if big else 0.009, 0.95)
    ur, uc = divmod(unit, cols)
    ax_u.scatter([uc], [ur], s=90, facecolor="none", edgecolor="#ff4040", linewidths=1.6,
                 zorder=4)
    ax_u.set_xlim(-0.5, cols - 0.5)
    ax_u.set_ylim(rows - 0.5, -0.5)
    ax_u.set_xlabel("map column")
    ax_u.set_ylabel("map row")
    ax_u.set_title(
        f"U-matrix with the links of unit {unit} (row {ur}, column {uc}): "
        f"{int(outgoing.sum())} out, {int(incoming.sum())} in (faint)\n"
        f"all {int(source.size)} links: see {full_links_path(out).name}",
        fontsize=10, y=1.0,  # placed (the ticks are below), not searched for at every draw
    )
    ax_u.legend(handles=handles, title="action (links out of the unit)", loc="upper left",
                bbox_to_anchor=(0.0, -0.08), ncol=4, fontsize=8, title_fontsize=8,
                frameon=False)

    im2 = ax_d.imshow(degree.reshape(rows, cols), cmap="viridis", extent=extent,
                      interpolation="none", interpolation_stage="rgba")
    fig.colorbar(im2, ax=ax_d, shrink=0.85, label="links per unit (in + out)")
    rr, cc = np.divmod(np.flatnonzero(no_in), cols)
    marker = ax_d.scatter(cc, rr, marker="x", s=14 if max(rows, cols) > 12 else 40,
                          color="#ff4040", linewidths=0.9, zorder=3)
    ax_d.set_xlim(-0.5, cols - 0.5)
    ax_d.set_ylim(rows - 0.5, -0.5)
    ax_d.set_xlabel("map column")
    ax_d.set_ylabel("map row")
    ax_d.set_title(
        f"Links per unit; {int(no_in.sum())} of {n_units} units have no incoming link",
        fontsize=10, y=1.0,
    )
    ax_d.legend([marker], ["no incoming link"], loc="upper left", bbox_to_anchor=(0.0, -0.08),
                fontsize=8, frameon=False)
    fig.suptitle(f"Self-organising map {rows}x{cols}" + (" (toroidal)" if toroidal else ""))

    # -- every link at once, large, in its own file
    side = 11.0 if big else 8.0
    full = Figure(figsize=(side, side * rows / max(cols, 1) + 1.2), layout="constrained")
    ax_f = full.add_subplot()
    ax_f.imshow(umat, cmap="Greys", extent=extent, interpolation="none",
                interpolation_stage="rgba")  # as above
    arrow_w = 0.0012 if big else (0.0022 if max(rows, cols) > 12 else 0.004)
    alpha = float(np.clip(500.0 / max(int(source.size), 1), 0.3, 0.8))
    full_handles = _quiver_links(ax_f, x, y, dx, dy, action, arrow_w, alpha)
    ax_f.set_xlim(-0.5, cols - 0.5)
    ax_f.set_ylim(rows - 0.5, -0.5)
    ax_f.set_xlabel("map column")
    ax_f.set_ylabel("map row")
    ax_f.set_title(
        f"Every action-link of the {rows}x{cols} map over its U-matrix: {int(source.size)} "
        f"links, {int(np.sum(wraps))} cross the torus border (clipped stubs)",
        fontsize=10, y=1.0,
    )
    ax_f.legend(handles=full_handles, title="action (links)", loc="upper left",
                bbox_to_anchor=(0.0, -0.05), ncol=4, fontsize=8, title_fontsize=8,
                frameon=False)
    save_figure(full, full_links_path(out))

    r_all, c_all = np.divmod(np.arange(n_units), cols)
    table = [
        (u, int(r_all[u]), int(c_all[u]), float(umat.flat[u]), int(in_deg[u]), int(out_deg[u]),
         int(degree[u]), bool(no_in[u]))
        for u in range(n_units)
    ]
    header = ("unit", "row", "col", "u_matrix", "in_degree", "out_degree", "degree",
              "no_incoming")
    return _save(fig, out, header, table)


# ---------------------------------------------------------------------------------------- runs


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
              robot_radius_m: float | None, title: str | None) -> list[Any]:
    """Draw one run on :func:`_run_axes`'s axes: its path, poses, legend and title.

    Returns what was added (the legend last), so that it can be removed again.
    """
    added: list[Any] = []
    added += ax.plot(traj[:, 0], traj[:, 1], "-", color="#d2691e", lw=1.6, zorder=6)
    added += ax.plot(traj[:, 0], traj[:, 1], ".", color="#d2691e", ms=3, zorder=6)
    if robot_radius_m is not None:
        from matplotlib.patches import Circle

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
    planner = str(rec.get("planner", "?"))
    complete = bool(rec.get("complete", False))
    state = "complete" if complete else f"incomplete ({rec.get('reason', '?')})"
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
    rec = _as_dict(record_or_dict)
    traj = _run_trajectory(rec, start_pose)
    fig, ax, length = _run_axes(arena)
    _draw_run(ax, length, rec, traj, start_pose, goal_pose, robot_radius_m, title)
    return _save(fig, out, _RUN_CSV_HEADER, _run_table(rec, traj))


def plot_runs(arena: Any, runs: Sequence[RunPlot], *,
              robot_radius_m: float | None = None) -> list[FigureFiles]:
    """Draw several runs in one arena, one figure each: :func:`plot_run`'s figures, faster.

    The arena, its axes and their ticks are built once and each run is drawn on them in turn;
    its PNG is the arena's pixels, drawn once (again only where the layout or the legend
    changes), with the run drawn over them (:class:`~subsymbolic.report.arena_plot.LayeredPNG`);
    the files are pixel for pixel :func:`plot_run`'s. Inside
    :func:`~subsymbolic.report.arena_plot.background_rendering` the runs are shared among the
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
    from subsymbolic.report.arena_plot import background_workers, run_in_background

    items = []
    for run in runs:
        rec = _as_dict(run.record)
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
    from subsymbolic.report.arena_plot import LayeredPNG

    fig, ax, length = _run_axes(arena)
    layered = LayeredPNG(fig)

    def draw(rec: dict[str, Any], traj: np.ndarray, run: RunPlot) -> list[Any]:
        return _draw_run(ax, length, rec, traj, run.start_pose, run.goal_pose, robot_radius_m,
                         run.title)

    for rec, traj, run in items:
        _write_csv(Path(run.out).with_suffix(".csv"), _RUN_CSV_HEADER, _run_table(rec, traj))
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
    return _save(fig, out, header, table)


# --------------------------------------------------------------------- Figures 8 and 9 (bars)


def _grouped_bars(
    ax: Axes,
    planners: Sequence[str],
    n_tasks: int,
    ours: Mapping[tuple[int, str], tuple[float, float, float]],
    paper: Mapping[tuple[int, str], tuple[float, float, float]],
    labels: Mapping[tuple[int, str], str] | None = None,
) -> None:
    """Bars per task: per planner ours (solid) and the paper's (hatched, lighter) beside it.

    ``ours`` / ``paper`` map ``(task, planner)`` to ``(height, err_low, err_high)``; NaN heights
    are not drawn (a small "n/a" marks our missing cells), NaN errors get no error bar, and a
    bar of height 0 is marked "0" so it is not mistaken for a missing one. ``labels`` are small
    texts written at the foot of our bars.
    """
    has_paper = any(math.isfinite(v[0]) for v in paper.values())
    per_planner = 2 if has_paper else 1
    n_bars = per_planner * len(planners)
    group = 0.84
    w = group / n_bars
    for j, p in enumerate(planners):
        colour = planner_colour(p, planners)
        for kind in ("ours", "paper") if has_paper else ("ours",):
            slot = j * per_planner + (1 if kind == "paper" else 0)
            offset = -group / 2 + (slot + 0.5) * w
            cells = ours if kind == "ours" else paper
            xs, hs = [], []
            ex, ey, lo, hi = [], [], [], []
            for t in range(1, n_tasks + 1):
                h, el, eh = cells.get((t, p), (math.nan, math.nan, math.nan))
                x = t + offset
                if not math.isfinite(h):
                    if kind == "ours":
                        ax.annotate("n/a", (x, 0.0), xytext=(0, 3), textcoords="offset points",
                                    ha="center", va="bottom", fontsize=8, color=colour,
                                    fontweight="bold", zorder=5)
                    continue
                xs.append(x)
                hs.append(h)
                if h == 0:
                    if kind == "ours":  # a solid stub, like our bars
                        ax.plot([x - w / 2, x + w / 2], [0.0, 0.0], color=colour, lw=2.5,
                                solid_capstyle="butt", zorder=3, clip_on=False)
                    else:  # the paper's: a light dashed stub, like its hatched bars
                        ax.plot([x - w / 2, x + w / 2], [0.0, 0.0], color=colour, lw=1.5,
                                ls=(0, (2, 1)), alpha=0.6, solid_capstyle="butt", zorder=3,
                                clip_on=False)
                    ax.annotate("0", (x, 0.0), xytext=(0, 3), textcoords="offset points",
                                ha="center", va="bottom", fontsize=7, zorder=5,
                                color=colour if kind == "ours" else "0.45",
                                fontstyle="normal" if kind == "ours" else "italic",
                                bbox={"boxstyle": "square,pad=0.1", "fc": "white", "ec": "none"})
                if math.isfinite(el) and math.isfinite(eh) and (el > 0 or eh > 0):
                    ex.append(x)
                    ey.append(h)
                    lo.append(el)
                    hi.append(eh)
                if kind == "ours" and labels and (t, p) in labels:
                    top = h + (eh if math.isfinite(eh) else 0.0)
                    ax.annotate(labels[(t, p)], (x, top), xytext=(0, 2),
                                textcoords="offset points", ha="center", va="bottom",
                                fontsize=6, color=colour, zorder=4)
            if not xs:
                continue
            if kind == "ours":
                ax.bar(xs, hs, width=w, color=colour, edgecolor=colour, zorder=2)
                ecolour = "black"
            else:
                ax.bar(xs, hs, width=w, color=colour, alpha=0.35, hatch="///",
                       edgecolor=colour, lw=0.8, zorder=2)
                ecolour = "0.4"
            if ex:
                ax.errorbar(ex, ey, yerr=[lo, hi], fmt="none", ecolor=ecolour, elinewidth=0.9,
                            capsize=2.0, zorder=3)
    ax.set_xticks(range(1, n_tasks + 1))
    ax.set_xlim(0.5, n_tasks + 0.5)
    ax.set_xlabel("task")
    ax.grid(axis="y", color="0.9", zorder=0)
    ax.set_axisbelow(True)
    handles: list[Any] = [Patch(facecolor=planner_colour(p, planners), label=p) for p in planners]
    handles.append(Patch(facecolor="0.35", label="ours"))
    if has_paper:
        handles.append(Patch(facecolor="0.35", alpha=0.35, hatch="///", edgecolor="0.35",
                             label="paper"))
    ax.legend(handles=handles, loc="upper left", bbox_to_anchor=(1.01, 1.0), fontsize=8,
              frameon=False)


def plot_failure_rates(
    results: Iterable[Mapping[str, Any]],
    planners: Sequence[str],
    n_tasks: int,
    out: str | os.PathLike[str],
) -> FigureFiles:
    """Fig. 8: failure rate (%) per task and planner, ours beside the paper's Table 1.

    Our bars carry 95 % Wilson score intervals of the failure proportion; the paper's bars
    (:data:`~subsymbolic.experiment.stats.PAPER_FAILURE_RATE`, 22 runs each) are hatched and
    lighter, beside ours. The numbers come from
    :func:`~subsymbolic.experiment.stats.failure_table`; the CSV has one row per task and
    planner: ``task, planner, n, failures, rate_pct, ci_low_pct, ci_high_pct, paper_pct``.

    Parameters
    ----------
    results
        Run result dicts (``task``, ``planner``, ``complete``).
    planners
        The planners, in bar order.
    n_tasks
        Tasks ``1..n_tasks`` are drawn.
    out
        Figure path (``.png``; PDF and CSV beside it).

    Returns
    -------
    FigureFiles

    Examples
    --------
    >>> import tempfile
    >>> rs = [{"task": 1, "planner": "rbf", "complete": i % 4 > 0} for i in range(8)]
    >>> files = plot_failure_rates(rs, ["rbf"], 1, Path(tempfile.mkdtemp()) / "fig8.png")
    >>> read_csv(files.csv)[0]["rate_pct"]
    '25.0'
    """
    table = failure_table(results, planners, n_tasks)
    ours = {}
    paper = {}
    for r in table:
        rate = r.rate_pct
        ours[(r.task, r.planner)] = (rate, rate - r.ci_low_pct, r.ci_high_pct - rate)
        pp = math.nan if r.paper_pct is None else float(r.paper_pct)
        paper[(r.task, r.planner)] = (pp, math.nan, math.nan)
    fig = Figure(figsize=(10.0, 4.8), layout="constrained")
    ax = fig.add_subplot()
    _grouped_bars(ax, table.planners, n_tasks, ours, paper)
    ax.set_ylim(0.0, 105.0)
    ax.set_ylabel("failure rate (% of runs incomplete)")
    runs = sorted({r.n for r in table})
    runs_text = ", ".join(str(n) for n in runs) if len(runs) <= 3 else f"{runs[0]}-{runs[-1]}"
    ax.set_title(
        f"Figure 8: failure rate per task (ours: {runs_text} runs per bar, 95 % Wilson "
        "interval; paper: Table 1, 22 runs)",
        fontsize=10, y=1.0,  # placed (the ticks are below), not searched for at every draw
    )
    rows = [
        (r.task, r.planner, r.n, r.failures, r.rate_pct, r.ci_low_pct, r.ci_high_pct,
         r.paper_pct)
        for r in table
    ]
    header = ("task", "planner", "n", "failures", "rate_pct", "ci_low_pct", "ci_high_pct",
              "paper_pct")
    return _save(fig, out, header, rows)


def plot_mean_actions(
    results: Iterable[Mapping[str, Any]],
    planners: Sequence[str],
    n_tasks: int,
    out: str | os.PathLike[str],
) -> FigureFiles:
    """Fig. 9: mean number of actions of the complete runs per task and planner, with SD.

    Our bars (mean, error bar one sample SD, ``ddof=1``) stand beside the paper's Table 2
    (:data:`~subsymbolic.experiment.stats.PAPER_ACTIONS`, hatched, lighter). Cells without a
    complete run are marked "n/a". The numbers come from
    :func:`~subsymbolic.experiment.stats.actions_table`; the CSV has one row per task and
    planner: ``task, planner, n_complete, mean, sd, paper_mean, paper_sd``.

    Parameters
    ----------
    results
        Run result dicts (``task``, ``planner``, ``complete``, ``actions``).
    planners
        The planners, in bar order.
    n_tasks
        Tasks ``1..n_tasks`` are drawn.
    out
        Figure path (``.png``; PDF and CSV beside it).

    Returns
    -------
    FigureFiles

    Examples
    --------
    >>> import tempfile
    >>> rs = [{"task": 1, "planner": "rbf", "complete": True, "actions": a} for a in (4, 8)]
    >>> files = plot_mean_actions(rs, ["rbf"], 1, Path(tempfile.mkdtemp()) / "fig9.png")
    >>> read_csv(files.csv)[0]["mean"]
    '6.0'
    """
    table = actions_table(results, planners, n_tasks)
    ours = {}
    paper = {}
    for r in table:
        sd = r.sd if math.isfinite(r.sd) else math.nan
        ours[(r.task, r.planner)] = (r.mean, sd, sd)
        pm = math.nan if r.paper_mean is None else float(r.paper_mean)
        ps = math.nan if r.paper_sd is None else float(r.paper_sd)
        paper[(r.task, r.planner)] = (pm, ps, ps)
    fig = Figure(figsize=(10.0, 4.8), layout="constrained")
    ax = fig.add_subplot()
    labels = {(r.task, r.planner): f"n={r.n_complete}" for r in table if r.n_complete}
    _grouped_bars(ax, table.planners, n_tasks, ours, paper, labels)
    tops = [h + e for h, _, e in list(ours.values()) + list(paper.values())
            if math.isfinite(h)]
    tops = [v for v in tops if math.isfinite(v)] or [1.0]
    ax.set_ylim(0.0, 1.12 * max(tops))
    ax.set_ylabel("actions per complete run (mean ± SD)")
    ax.set_title("Figure 9: mean number of motor actions of complete runs per task "
                 "(error bars: SD; n = complete runs; paper: Table 2)", fontsize=10, y=1.0)
    rows = [
        (r.task, r.planner, r.n_complete, r.mean, r.sd, r.paper_mean, r.paper_sd)
        for r in table
    ]
    header = ("task", "planner", "n_complete", "mean", "sd", "paper_mean", "paper_sd")
    return _save(fig, out, header, rows)
