"""The arena compiled into contiguous float64 arrays for the world's Numba kernels.

:func:`compile_geometry` turns an :class:`~subsymbolic.world.arena.Arena` into an
:class:`ArenaGeometry`:

* ``segments`` ``(M, 4)``: every wall segment and every polygon-object edge, ``ax, ay, bx, by``;
* ``circles`` ``(K, 3)``: circular objects, ``cx, cy, radius``;
* ``poly_xy`` ``(Q, 2)`` with ``poly_start`` ``(P + 1,)``: the vertices of the ``P`` polygon
  objects, packed one after another (polygon ``j`` is ``poly_xy[poly_start[j]:poly_start[j + 1]]``);
  used to tell whether a point lies *inside* a solid object;
* the appearance of each surface (``segment_look``, ``circle_look``) for the camera and the
  infrared sensors.

The kernels that read these arrays (ray casting, clearance, motion) are in
:mod:`subsymbolic.world._kernels`.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np


@dataclass(frozen=True)
class ArenaGeometry:
    """An arena compiled into contiguous arrays for the kernels.

    Attributes
    ----------
    segments
        ``(M, 4)`` float64, ``ax, ay, bx, by`` of every wall segment and polygon-object edge.
    circles
        ``(K, 3)`` float64, ``cx, cy, radius`` of every circular object.
    poly_xy
        ``(Q, 2)`` float64, the packed vertices of the polygon objects.
    poly_start
        ``(P + 1,)`` int64, where each polygon object starts in ``poly_xy``.
    task_area
        ``(T, 2)`` float64, the task-area polygon.
    exploration_region
        ``(E, 2)`` float64, the exploration-region polygon.
    look_segments, segment_look
        ``(L, 4)`` the segments as the arena file gives them (each wall panel on its own) and
        ``(L, 4)`` their ``r, g, b, ir_reflectance`` (the kernels' ``LOOK_*`` columns), for the
        camera and the infrared sensors. ``segments`` is the same geometry with consecutive
        collinear segments of a wall joined (the sonar and the motion ignore appearance; fewer
        segments, same surfaces), so ``M <= L``; an arena without such panels has
        ``segments == look_segments``.
    circle_look
        ``(K, 4)`` float64, ``r, g, b, ir_reflectance`` of each circle.

    Examples
    --------
    >>> from subsymbolic.world import load_arena
    >>> geo = compile_geometry(load_arena("lab"))
    >>> geo.segments.shape[1], geo.circles.shape[1]
    (4, 3)
    """

    segments: np.ndarray
    circles: np.ndarray
    poly_xy: np.ndarray
    poly_start: np.ndarray
    task_area: np.ndarray
    exploration_region: np.ndarray
    look_segments: np.ndarray
    segment_look: np.ndarray
    circle_look: np.ndarray

    @property
    def looks(self) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
        """What the camera and the infrared sensors cast against, in their kernels' argument
        order: ``(look_segments, circles, segment_look, circle_look)``."""
        return self.look_segments, self.circles, self.segment_look, self.circle_look


def join_collinear(segments: np.ndarray) -> np.ndarray:
    """Join each run of consecutive segments of one polyline that continue in exactly the same
    direction (``b`` of one is ``a`` of the next, cross product 0, dot product > 0).

    Examples
    --------
    >>> join_collinear(np.array([[0.0, 0, 1, 0], [1, 0, 2, 0], [2, 0, 2, 1]])).tolist()
    [[0.0, 0.0, 2.0, 0.0], [2.0, 0.0, 2.0, 1.0]]
    """
    rows: list[list[float]] = []
    for seg in segments.tolist():
        if rows:
            last = rows[-1]
            ex, ey = last[2] - last[0], last[3] - last[1]
            fx, fy = seg[2] - seg[0], seg[3] - seg[1]
            if (last[2], last[3]) == (seg[0], seg[1]) and ex * fy - ey * fx == 0.0 and (
                ex * fx + ey * fy > 0.0
            ):
                last[2], last[3] = seg[2], seg[3]
                continue
        rows.append(list(seg))
    return np.asarray(rows, dtype=np.float64).reshape(-1, 4)


def compile_geometry(arena: object) -> ArenaGeometry:
    """Precompile an :class:`~subsymbolic.world.arena.Arena` into :class:`ArenaGeometry` arrays.

    Examples
    --------
    >>> from subsymbolic.world import load_arena
    >>> geo = compile_geometry(load_arena("lab"))
    >>> bool(geo.segments.flags.c_contiguous)
    True
    """
    from subsymbolic.world.arena import Arena

    if not isinstance(arena, Arena):
        raise TypeError(f"expected an Arena, got {type(arena).__name__}")
    polys = arena.object_polygons()
    if polys:
        poly_xy = np.ascontiguousarray(np.concatenate(polys, axis=0), dtype=np.float64)
        starts = np.cumsum([0] + [len(p) for p in polys])
    else:
        poly_xy = np.zeros((0, 2), dtype=np.float64)
        starts = np.zeros(1, dtype=np.int64)
    look_segments = np.ascontiguousarray(arena.segments(), dtype=np.float64)
    parts = [join_collinear(w.segment_array()) for w in arena.walls]
    n_wall = sum(len(w.segment_array()) for w in arena.walls)
    parts.append(look_segments[n_wall:])  # polygon-object edges as they are
    return ArenaGeometry(
        segments=np.ascontiguousarray(np.vstack(parts), dtype=np.float64),
        circles=np.ascontiguousarray(arena.circles(), dtype=np.float64),
        poly_xy=poly_xy,
        poly_start=np.ascontiguousarray(starts, dtype=np.int64),
        task_area=np.ascontiguousarray(arena.task_polygon(), dtype=np.float64),
        exploration_region=np.ascontiguousarray(arena.exploration_polygon(), dtype=np.float64),
        look_segments=look_segments,
        segment_look=np.ascontiguousarray(arena.segment_looks(), dtype=np.float64),
        circle_look=np.ascontiguousarray(arena.circle_looks(), dtype=np.float64),
    )
