"""Drawing an arena on Matplotlib axes: walls, objects, task area, exploration region, poses.

The world's own picture (:meth:`subsymbolic.world.env.SonarRobotEnv.render` draws with it), built
on :class:`matplotlib.figure.Figure` directly (no pyplot, no global backend state). Saving a
figure (PNG and PDF, atomically, rendered in the background) is the report's job:
:mod:`subsymbolic.report.saver`.
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from typing import Any

import numpy as np
from matplotlib.axes import Axes
from matplotlib.collections import LineCollection
from matplotlib.figure import Figure
from matplotlib.patches import Circle, FancyArrow, Polygon

from subsymbolic.world.arena import Arena, CircleObject, PolygonObject

__all__ = [
    "OBJECT_COLOUR",
    "REGION_COLOUR",
    "TASK_COLOUR",
    "TRAJECTORY_COLOUR",
    "WALL_COLOUR",
    "Pose",
    "arena_figure",
    "label_offsets",
    "plot_arena",
    "pose_glyph",
]

WALL_COLOUR = "black"
OBJECT_COLOUR = "#7a6a58"
TASK_COLOUR = "#c8c8c8"
#: The exploration region's dashed outline: a colour of its own, visible where the region's
#: border runs along the walls (as in the shipped arenas).
REGION_COLOUR = "#d6249f"
TRAJECTORY_COLOUR = "#d2691e"

Pose = Sequence[float] | np.ndarray


#: Label directions tried around a pose (unit vectors, first preferred).
_LABEL_DIRECTIONS = tuple(
    (math.cos(math.radians(a)), math.sin(math.radians(a)))
    for a in (45, 135, -45, -135, 90, -90, 0, 180)
)


def label_offsets(
    points: np.ndarray, headings: np.ndarray | None = None, scale_m: float = 1.0
) -> list[tuple[float, float]]:
    """A direction for each point's text label that keeps labels apart (greedy placement).

    Each label goes, in turn, to the candidate direction (of eight) whose spot, ``scale_m`` from
    its point, is farthest from every other point, every label placed so far and the heading
    arrows (``2 * scale_m`` long: their middles and tips). Returns unit vectors ``(dx, dy)``.

    Examples
    --------
    >>> import numpy as np
    >>> label_offsets(np.array([[0.0, 0.0], [0.1, 0.1]]), scale_m=0.2)[1]
    (0.7071067811865476, 0.7071067811865475)
    """
    pts = np.asarray(points, dtype=np.float64).reshape(-1, 2)
    placed: list[np.ndarray] = []
    out: list[tuple[float, float]] = []
    arrows: list[np.ndarray] = []
    if headings is not None:
        for q, h in zip(pts, np.asarray(headings, dtype=np.float64), strict=True):
            way = np.array([math.cos(float(h)), math.sin(float(h))])
            arrows += [q + scale_m * way, q + 2.0 * scale_m * way]
    for i, p in enumerate(pts):
        obstacles = [q for j, q in enumerate(pts) if j != i] + placed + arrows
        best, best_d = _LABEL_DIRECTIONS[0], -1.0
        for d in _LABEL_DIRECTIONS:
            spot = p + scale_m * np.asarray(d)
            dist = min((float(np.hypot(*(spot - q))) for q in obstacles), default=math.inf)
            if dist > best_d + 1e-9:
                best, best_d = d, dist
        out.append(best)
        placed.append(p + scale_m * np.asarray(best))
    return out


def pose_glyph(
    ax: Axes, pose: Pose, label: str, colour: str, length_m: float, radius_m: float | None,
    direction: tuple[float, float] = (0.7071, 0.7071), *, offset_m: float | None = None,
    fontsize: float = 8,
) -> None:
    """Draw a pose as a heading arrow of ``length_m`` labelled ``label`` (and the robot's disc).

    The label sits in ``direction`` from the pose: ``offset_m`` away (in data units: the spot
    :func:`label_offsets` chose), or 9 points away where ``offset_m`` is None.
    """
    x, y, h = float(pose[0]), float(pose[1]), float(pose[2])
    if radius_m is not None:
        ax.add_patch(Circle((x, y), radius_m, fill=False, edgecolor=colour, lw=1.0, zorder=5))
    ax.add_patch(
        FancyArrow(
            x, y, length_m * math.cos(h), length_m * math.sin(h),
            width=length_m * 0.08, head_width=length_m * 0.35, head_length=length_m * 0.35,
            length_includes_head=True, color=colour, zorder=6,
        )
    )
    dx, dy = direction
    if offset_m is None:
        spot, coords = (9 * dx, 9 * dy), "offset points"
    else:
        spot, coords = (x + offset_m * dx, y + offset_m * dy), "data"
    ax.annotate(label, (x, y), xytext=spot, textcoords=coords, fontsize=fontsize,
                color=colour, zorder=7, fontweight="bold",
                ha="left" if dx > 0.3 else ("right" if dx < -0.3 else "center"),
                va="bottom" if dy > 0.3 else ("top" if dy < -0.3 else "center"),
                bbox={"boxstyle": "round,pad=0.1", "fc": "white", "ec": "none", "alpha": 0.7})


def plot_arena(
    ax: Axes,
    arena: Arena,
    *,
    trajectory: np.ndarray | None = None,
    tasks: Sequence[tuple[Pose, Pose]] | None = None,
    robot_radius_m: float | None = None,
    legend: bool = True,
) -> Axes:
    """Draw ``arena`` on ``ax``: walls, objects, task area (grey), exploration region (dashed).

    Parameters
    ----------
    ax
        The axes to draw on.
    arena
        The arena.
    trajectory
        ``(N, 2)`` or ``(N, 3)`` robot positions (poses) drawn as a thin line.
    tasks
        ``(start_pose, goal_pose)`` pairs, drawn as heading arrows labelled ``S1``/``G1``, ...
    robot_radius_m
        If given, the robot's disc is outlined at every start and goal pose.
    legend
        Whether to add a small legend (outside the axes, to the right).

    Returns
    -------
    Axes
        ``ax``, for chaining.

    Examples
    --------
    >>> from matplotlib.figure import Figure
    >>> from subsymbolic.world import load_arena
    >>> fig = Figure()
    >>> ax = plot_arena(fig.add_subplot(), load_arena("lab"),
    ...                 tasks=[((3.0, 1.0, 0.0), (3.8, 1.5, 1.57))], robot_radius_m=0.2)
    >>> ax.get_aspect()
    1.0
    """
    region = arena.exploration_polygon()
    ax.add_patch(
        Polygon(region, closed=True, fill=False, edgecolor=REGION_COLOUR, ls=(0, (4, 3)),
                lw=1.4, label="exploration region", zorder=3.5)
    )
    ax.add_patch(
        Polygon(arena.task_polygon(), closed=True, facecolor=TASK_COLOUR, edgecolor="none",
                label="task area", zorder=0)
    )
    for k, obj in enumerate(arena.objects):
        if isinstance(obj, PolygonObject):
            patch: Polygon | Circle = Polygon(obj.ring(), closed=True)
        else:
            assert isinstance(obj, CircleObject)
            patch = Circle(obj.centre, obj.radius_m)
        face = OBJECT_COLOUR if obj.colour is None else tuple(obj.colour)
        patch.set(facecolor=face, edgecolor="black", lw=0.8, alpha=0.85, zorder=2,
                  label="objects" if k == 0 else None)
        ax.add_patch(patch)
    for i, wall in enumerate(arena.walls):
        segs = wall.segment_array()
        xs = np.append(segs[:, 0], segs[-1, 2])
        ys = np.append(segs[:, 1], segs[-1, 3])
        ax.plot(xs, ys, color=WALL_COLOUR, lw=2.0, solid_capstyle="round", zorder=3,
                label="walls" if i == 0 else None)
        if wall.colour is not None:  # coloured panels drawn over the black wall line
            rgb = wall.segment_looks()[:, :3]
            ax.add_collection(LineCollection(list(segs.reshape(-1, 2, 2)), colors=rgb, lw=4.0,
                                             capstyle="butt", zorder=3.2))
    if trajectory is not None:
        traj = np.asarray(trajectory, dtype=np.float64)
        if traj.ndim != 2 or traj.shape[1] < 2:
            raise ValueError(f"trajectory must be (N, 2) or (N, 3), got shape {traj.shape}")
        ax.plot(traj[:, 0], traj[:, 1], color=TRAJECTORY_COLOUR, lw=0.5, alpha=0.7, zorder=4,
                label="trajectory")
    x0, y0, x1, y1 = arena.bounds()
    rx0, ry0 = region.min(axis=0)
    rx1, ry1 = region.max(axis=0)
    x0, y0, x1, y1 = min(x0, rx0), min(y0, ry0), max(x1, rx1), max(y1, ry1)
    span = max(x1 - x0, y1 - y0)
    if tasks:
        arrow = 0.08 * span
        poses = np.array([[float(v) for v in pose[:3]] for pair in tasks for pose in pair])
        offset = 0.5 * arrow  # the labels go where label_offsets found room for them
        directions = label_offsets(poses[:, :2], poses[:, 2], scale_m=offset)
        for k, (start, goal) in enumerate(tasks, start=1):
            pose_glyph(ax, start, f"S{k}", "tab:green", arrow, robot_radius_m,
                       directions[2 * k - 2], offset_m=offset, fontsize=7)
            pose_glyph(ax, goal, f"G{k}", "tab:red", arrow, robot_radius_m,
                       directions[2 * k - 1], offset_m=offset, fontsize=7)
    pad = 0.05 * span
    ax.set_xlim(x0 - pad, x1 + pad)
    ax.set_ylim(y0 - pad, y1 + pad)
    ax.set_aspect("equal")
    ax.set_xlabel("x (m)")
    ax.set_ylabel("y (m)")
    ax.set_title(arena.name or "arena", parse_math=False)  # a name is drawn literally ($...$)
    if legend:
        ax.legend(loc="upper left", bbox_to_anchor=(1.01, 1.0), fontsize=7, frameon=False)
    return ax


def arena_figure(arena: Arena, **kwargs: Any) -> Figure:
    """A ready-made figure with :func:`plot_arena` on a single axes (``kwargs`` go to it).

    Examples
    --------
    >>> from subsymbolic.world import load_arena
    >>> fig = arena_figure(load_arena("lab"))
    >>> len(fig.axes)
    1
    """
    x0, y0, x1, y1 = arena.bounds()
    aspect = (y1 - y0) / max(x1 - x0, 1e-9)
    height = max(2.5, min(9.0, 5.5 * aspect + 0.9))
    fig = Figure(figsize=(7.2, height))
    plot_arena(fig.add_subplot(), arena, **kwargs)
    return fig
