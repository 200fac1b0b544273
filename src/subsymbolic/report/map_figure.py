"""The map figure: the U-matrix of the self-organising map with its action-links, and the links
per unit (:func:`plot_map`), and every link, one small map per action, in a second figure.

The links take the shortest way round the torus (:func:`link_segments`, :data:`WRAP_POLICY`).
"""

from __future__ import annotations

import os
from pathlib import Path
from typing import Any

import numpy as np
from matplotlib.axes import Axes
from matplotlib.collections import LineCollection
from matplotlib.figure import Figure
from matplotlib.lines import Line2D

from subsymbolic.actions import ACTION_NAMES
from subsymbolic.report.figures import FigureFiles, save_with_numbers
from subsymbolic.report.saver import save_figure

__all__ = ["ACTION_COLOURS", "WRAP_POLICY", "full_links_path", "link_segments", "plot_map"]

#: Colour of each action (by id) in the map figure.
ACTION_COLOURS: tuple[str, ...] = ("#1f77b4", "#d62728", "#2ca02c", "#9467bd")

#: How the map figure draws a link that is shortest the other way round the torus.
WRAP_POLICY = (
    "links whose shortest way round the torus crosses the map border are drawn from their "
    "source along that shortest displacement and clipped at the border, so they show as short "
    "stubs leaving the map"
)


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
    the RBF planner fills -- are crossed. Every link is drawn in a figure of its own, one small map
    per action (all at once they hide each other), :func:`full_links_path` (``<stem>_links.png``
    and ``.pdf``).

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

    # -- every link, one panel per action (all at once is a hairball), in its own file
    save_figure(_links_by_action(umat, x, y, dx, dy, wraps, action, extent), full_links_path(out))

    r_all, c_all = np.divmod(np.arange(n_units), cols)
    table = [
        (u, int(r_all[u]), int(c_all[u]), float(umat.flat[u]), int(in_deg[u]), int(out_deg[u]),
         int(degree[u]), bool(no_in[u]))
        for u in range(n_units)
    ]
    header = ("unit", "row", "col", "u_matrix", "in_degree", "out_degree", "degree",
              "no_incoming")
    return save_with_numbers(fig, out, header, table)


def _links_by_action(umat: np.ndarray, x: np.ndarray, y: np.ndarray, dx: np.ndarray,
                     dy: np.ndarray, wraps: np.ndarray, action: np.ndarray,
                     extent: tuple[float, float, float, float]) -> Figure:
    """Every action-link, one small map per action: a faint line from source to target with a
    dot at the target (its direction), over the faint U-matrix."""
    rows, cols = umat.shape
    n_actions = len(ACTION_NAMES)
    ncols = 2 if n_actions > 1 else 1
    nrows = -(-n_actions // ncols)
    side = 5.4
    full = Figure(figsize=(side * ncols, side * nrows * rows / max(cols, 1) + 1.0),
                  layout="constrained")
    axes = np.atleast_1d(full.subplots(nrows, ncols, squeeze=False)).ravel()
    alpha = float(np.clip(150.0 / max(int(x.size) / n_actions, 1.0), 0.15, 0.8))
    for a, ax in enumerate(axes):
        if a >= n_actions:
            ax.set_axis_off()
            continue
        sel = action == a
        colour = ACTION_COLOURS[a % len(ACTION_COLOURS)]
        ax.imshow(umat, cmap="Greys", extent=extent, interpolation="none",
                  interpolation_stage="rgba", alpha=0.45)
        segments = np.stack([np.column_stack((x[sel], y[sel])),
                             np.column_stack((x[sel] + dx[sel], y[sel] + dy[sel]))], axis=1)
        ax.add_collection(LineCollection(list(segments.astype(np.float64)), colors=colour,
                                         linewidths=0.6, alpha=alpha, zorder=3))
        ax.plot(x[sel] + dx[sel], y[sel] + dy[sel], ".", color=colour, ms=2.0, alpha=alpha,
                zorder=3)
        ax.set_xlim(-0.5, cols - 0.5)
        ax.set_ylim(rows - 0.5, -0.5)
        ax.set_xlabel("map column")
        ax.set_ylabel("map row")
        ax.set_title(f"{ACTION_NAMES[a]}: {int(sel.sum())} links, "
                     f"{int(np.sum(wraps & sel))} cross the torus border", fontsize=10, y=1.0)
    full.suptitle(
        f"Every action-link of the {rows}x{cols} map, one panel per action ({int(x.size)} in "
        "all): a line from source to target unit, a dot at the target, over the U-matrix; a "
        "link crossing the torus border is a stub leaving the panel", fontsize=10, wrap=True)
    return full
