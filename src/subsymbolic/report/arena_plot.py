"""Drawing an arena (walls, objects, task area, exploration region, trajectories, tasks).

Figures are built on :class:`matplotlib.figure.Figure` directly (no pyplot, no global backend
state) and written with :func:`save_figure`, which renders PNG and PDF to memory and writes both
atomically.
"""

from __future__ import annotations

import io
import math
import os
from collections.abc import Sequence
from pathlib import Path
from typing import Any

import numpy as np
from matplotlib.axes import Axes
from matplotlib.figure import Figure
from matplotlib.patches import Circle, FancyArrow, Polygon

from subsymbolic.errors import InputError
from subsymbolic.io import atomic_write_bytes
from subsymbolic.world.arena import Arena, CircleObject, PolygonObject

WALL_COLOUR = "black"
OBJECT_COLOUR = "#7a6a58"
TASK_COLOUR = "#c8c8c8"
REGION_COLOUR = "#3b6fb6"
TRAJECTORY_COLOUR = "#d2691e"

Pose = Sequence[float] | np.ndarray


def _pose_glyph(
    ax: Axes, pose: Pose, label: str, colour: str, length_m: float, radius_m: float | None
) -> None:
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
    ax.annotate(label, (x, y), xytext=(4, 4), textcoords="offset points", fontsize=8,
                color=colour, zorder=7)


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
        Polygon(region, closed=True, fill=False, edgecolor=REGION_COLOUR, ls="--", lw=1.0,
                label="exploration region", zorder=3.5)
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
        patch.set(facecolor=OBJECT_COLOUR, edgecolor="black", lw=0.8, alpha=0.85, zorder=2,
                  label="objects" if k == 0 else None)
        ax.add_patch(patch)
    for i, wall in enumerate(arena.walls):
        segs = wall.segment_array()
        xs = np.append(segs[:, 0], segs[-1, 2])
        ys = np.append(segs[:, 1], segs[-1, 3])
        ax.plot(xs, ys, color=WALL_COLOUR, lw=2.0, solid_capstyle="round", zorder=3,
                label="walls" if i == 0 else None)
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
        for k, (start, goal) in enumerate(tasks, start=1):
            _pose_glyph(ax, start, f"S{k}", "tab:green", arrow, robot_radius_m)
            _pose_glyph(ax, goal, f"G{k}", "tab:red", arrow, robot_radius_m)
    pad = 0.05 * span
    ax.set_xlim(x0 - pad, x1 + pad)
    ax.set_ylim(y0 - pad, y1 + pad)
    ax.set_aspect("equal")
    ax.set_xlabel("x (m)")
    ax.set_ylabel("y (m)")
    ax.set_title(arena.name or "arena")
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


def save_figure(fig: Figure, path: str | os.PathLike[str], dpi: int = 150) -> tuple[Path, Path]:
    """Write ``fig`` as PNG and as PDF beside it (same stem), each atomically.

    ``path`` may end in ``.png`` or ``.pdf`` (or have no suffix); both files are written.

    Returns
    -------
    tuple of Path
        ``(png_path, pdf_path)``.

    Examples
    --------
    >>> import tempfile
    >>> from subsymbolic.world import load_arena
    >>> out = Path(tempfile.mkdtemp()) / "lab.png"
    >>> png, pdf = save_figure(arena_figure(load_arena("lab")), out)
    >>> png.name, pdf.name, png.stat().st_size > 0
    ('lab.png', 'lab.pdf', True)
    """
    p = Path(path)
    if p.suffix.lower() not in ("", ".png", ".pdf"):
        raise InputError(f"figure file must end in .png or .pdf, not {p.suffix!r}", p)
    png = p.with_suffix(".png")
    pdf = p.with_suffix(".pdf")
    blobs = {}
    for target, fmt in ((png, "png"), (pdf, "pdf")):
        buf = io.BytesIO()
        # no creation date in the PDF, so the same figure gives the same bytes; the figures use
        # constrained layout, so no bbox_inches="tight" (which draws every figure twice)
        metadata = {"CreationDate": None} if fmt == "pdf" else None
        fig.savefig(buf, format=fmt, dpi=dpi, metadata=metadata)
        blobs[target] = buf.getvalue()
    for target, data in blobs.items():
        atomic_write_bytes(target, data)
    return png, pdf
