"""Plain NumPy polygon, segment and ray tests for validating an arena file.

They run once, while :mod:`subsymbolic.world.arena` checks a file (polygons simple, the task area
in free space and enclosed by walls), on many points or segment pairs at a time, block by block so
that a hostile file needs bounded memory. The simulation's own geometry is the Numba kernels of
:mod:`subsymbolic.world._kernels`.
"""

from __future__ import annotations

from collections.abc import Sequence

import numpy as np

#: Segment pairs tested at once during validation (bounds its memory to a few MB).
PAIR_BLOCK = 1 << 16


def open_ring(points: Sequence[Sequence[float]]) -> np.ndarray:
    """Vertices as ``(n, 2)`` with a repeated closing vertex removed."""
    arr = np.asarray(points, dtype=np.float64).reshape(-1, 2)
    if len(arr) > 1 and np.array_equal(arr[0], arr[-1]):
        arr = arr[:-1]
    return arr


def polygon_area(ring: np.ndarray) -> float:
    """Signed area of the open ring ``(n, 2)`` (positive when counter-clockwise).

    Examples
    --------
    >>> polygon_area(np.array([[0.0, 0.0], [2.0, 0.0], [2.0, 1.0], [0.0, 1.0]]))
    2.0
    """
    x, y = ring[:, 0], ring[:, 1]
    return 0.5 * float(np.dot(x, np.roll(y, -1)) - np.dot(y, np.roll(x, -1)))


def ring_edges(ring: np.ndarray) -> np.ndarray:
    """The closed ring's edges as rows ``ax, ay, bx, by`` (the last joins back to the first)."""
    return np.hstack([ring, np.roll(ring, -1, axis=0)])


def orient(ax: np.ndarray, ay: np.ndarray, bx: np.ndarray, by: np.ndarray,
            cx: np.ndarray, cy: np.ndarray) -> np.ndarray:
    """Twice the signed area of triangle ``a, b, c`` (> 0: ``c`` left of ``a -> b``)."""
    return (bx - ax) * (cy - ay) - (by - ay) * (cx - ax)


def segments_intersect(p: np.ndarray, q: np.ndarray, eps: float = 1e-12) -> np.ndarray:
    """``(len(p), len(q))`` matrix: do segments ``p[i]`` and ``q[j]`` (rows ``ax, ay, bx, by``)
    intersect or touch?"""
    a = p[:, None, :]
    b = q[None, :, :]
    o1 = orient(a[..., 0], a[..., 1], a[..., 2], a[..., 3], b[..., 0], b[..., 1])
    o2 = orient(a[..., 0], a[..., 1], a[..., 2], a[..., 3], b[..., 2], b[..., 3])
    o3 = orient(b[..., 0], b[..., 1], b[..., 2], b[..., 3], a[..., 0], a[..., 1])
    o4 = orient(b[..., 0], b[..., 1], b[..., 2], b[..., 3], a[..., 2], a[..., 3])
    proper = (o1 * o2 < 0) & (o3 * o4 < 0)

    def on_seg(s: np.ndarray, px: np.ndarray, py: np.ndarray, o: np.ndarray) -> np.ndarray:
        return (
            (np.abs(o) <= eps)
            & (np.minimum(s[..., 0], s[..., 2]) - eps <= px)
            & (px <= np.maximum(s[..., 0], s[..., 2]) + eps)
            & (np.minimum(s[..., 1], s[..., 3]) - eps <= py)
            & (py <= np.maximum(s[..., 1], s[..., 3]) + eps)
        )

    touch = (
        on_seg(a, b[..., 0], b[..., 1], o1)
        | on_seg(a, b[..., 2], b[..., 3], o2)
        | on_seg(b, a[..., 0], a[..., 1], o3)
        | on_seg(b, a[..., 2], a[..., 3], o4)
    )
    result: np.ndarray = proper | touch
    return result


def first_crossing(
    p: np.ndarray, q: np.ndarray, ring_edges: bool = False
) -> tuple[int, int] | None:
    """The first ``(i, j)`` for which segments ``p[i]`` and ``q[j]`` intersect or touch, or None.

    Tested block by block, so memory stays bounded. With ``ring_edges`` (``p`` and ``q`` both the
    edges of one closed ring) an edge meeting itself or a neighbour does not count.
    """
    n = len(q)
    if len(p) == 0 or n == 0:
        return None
    step = max(1, PAIR_BLOCK // n)
    j = np.arange(n)[None, :]
    for start in range(0, len(p), step):
        hits = segments_intersect(p[start : start + step], q)
        if ring_edges:
            i = np.arange(start, start + len(hits))[:, None]
            hits &= ~((i == j) | ((i + 1) % n == j) | ((j + 1) % n == i))
        bad = np.argwhere(hits)
        if len(bad):
            return start + int(bad[0, 0]), int(bad[0, 1])
    return None


def points_in_ring(xy: np.ndarray, ring: np.ndarray) -> np.ndarray:
    """Even-odd point-in-polygon for many points (plain NumPy, block by block; validation)."""
    step = max(1, PAIR_BLOCK // max(1, len(ring)))
    if len(xy) > step:
        return np.concatenate(
            [points_in_ring(xy[k : k + step], ring) for k in range(0, len(xy), step)]
        )
    x = xy[:, 0][:, None]
    y = xy[:, 1][:, None]
    xi, yi = ring[:, 0][None, :], ring[:, 1][None, :]
    xj, yj = np.roll(ring[:, 0], 1)[None, :], np.roll(ring[:, 1], 1)[None, :]
    straddle = (yi > y) != (yj > y)
    with np.errstate(divide="ignore", invalid="ignore"):
        xc = xi + (y - yi) * (xj - xi) / (yj - yi)
    crossings = straddle & (x < xc)
    result: np.ndarray = (np.count_nonzero(crossings, axis=1) % 2) == 1
    return result


def point_segments_distance(xy: np.ndarray, segs: np.ndarray) -> np.ndarray:
    """``(len(xy), len(segs))`` distances from points to segments (plain NumPy)."""
    ax, ay, bx, by = (segs[:, k][None, :] for k in range(4))
    px, py = xy[:, 0][:, None], xy[:, 1][:, None]
    ex, ey = bx - ax, by - ay
    ll = ex * ex + ey * ey
    with np.errstate(divide="ignore", invalid="ignore"):
        s = np.where(ll > 0, ((px - ax) * ex + (py - ay) * ey) / ll, 0.0)
    s = np.clip(s, 0.0, 1.0)
    result: np.ndarray = np.hypot(px - ax - s * ex, py - ay - s * ey)
    return result


def ray_meets_anything(
    ox: float, oy: float, dx: float, dy: float, segs: np.ndarray, circles: np.ndarray
) -> bool:
    """Plain NumPy ray test used at validation time."""
    ex = segs[:, 2] - segs[:, 0]
    ey = segs[:, 3] - segs[:, 1]
    wx = segs[:, 0] - ox
    wy = segs[:, 1] - oy
    denom = dx * ey - dy * ex
    ok = denom != 0
    with np.errstate(divide="ignore", invalid="ignore"):
        t = (wx * ey - wy * ex) / denom
        u = (wx * dy - wy * dx) / denom
    if np.any(ok & (t > 0) & (u >= 0) & (u <= 1)):
        return True
    if len(circles):
        px = ox - circles[:, 0]
        py = oy - circles[:, 1]
        b = px * dx + py * dy
        c = px * px + py * py - circles[:, 2] ** 2
        if np.any((b * b - c >= 0) & ((b < 0) | (c < 0))):
            return True
    return False
