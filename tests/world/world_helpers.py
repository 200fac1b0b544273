"""Independent oracles and small arenas for the world tests.

The oracles are deliberately plain Python / NumPy and share no code with the Numba kernels of
``subsymbolic.world._kernels``.
"""

from __future__ import annotations

import itertools
import math
from collections.abc import Sequence
from pathlib import Path

import numpy as np

from subsymbolic.config import MotionConfig, RobotConfig, SonarConfig
from subsymbolic.world import Arena
from subsymbolic.world.arena import CircleObject, PolygonObject

NOISE_FREE = RobotConfig(
    sonar=SonarConfig(range_noise_sd_m=0.0, range_noise_fraction=0.0),
    motion=MotionConfig(
        translation_noise_fraction=0.0,
        translation_heading_noise_deg=0.0,
        rotation_noise_fraction=0.0,
    ),
)

#: An exaggerated-noise robot, to stress the collision handling.
WILD = RobotConfig(
    motion=MotionConfig(
        translation_noise_fraction=0.5,
        translation_heading_noise_deg=40.0,
        rotation_noise_fraction=0.5,
    ),
)

WIDE_ROOM = """
name = "wide"
[[walls]]
points = [[0, 0], [30, 0], [30, 10], [0, 10]]
closed = true
[task_area]
points = [[14, 0.5], [16, 0.5], [16, 2], [14, 2]]
"""


def write_arena(folder: Path, text: str, name: str = "arena.toml") -> Path:
    """Write an arena TOML file and return its path."""
    path = folder / name
    path.write_text(text, encoding="utf-8")
    return path


def all_segments(arena: Arena) -> list[tuple[float, float, float, float]]:
    """Every wall segment and polygon edge, rebuilt from the model (not from the kernels)."""
    segs: list[tuple[float, float, float, float]] = []
    for wall in arena.walls:
        pts = [tuple(p) for p in wall.points]
        if wall.closed and pts[0] != pts[-1]:
            pts.append(pts[0])
        segs += [(a[0], a[1], b[0], b[1]) for a, b in itertools.pairwise(pts)]
    for obj in arena.objects:
        if isinstance(obj, PolygonObject):
            pts = [tuple(p) for p in obj.points]
            if pts[0] == pts[-1]:
                pts = pts[:-1]
            segs += [(a[0], a[1], b[0], b[1]) for a, b in zip(pts, pts[1:] + pts[:1], strict=True)]
    return segs


def point_segment_distance(px: float, py: float, seg: tuple[float, float, float, float]) -> float:
    """Exact distance from a point to a segment."""
    ax, ay, bx, by = seg
    ex, ey = bx - ax, by - ay
    ll = ex * ex + ey * ey
    s = 0.0 if ll == 0 else max(0.0, min(1.0, ((px - ax) * ex + (py - ay) * ey) / ll))
    return math.hypot(px - (ax + s * ex), py - (ay + s * ey))


def inside_polygon(px: float, py: float, pts: Sequence[Sequence[float]]) -> bool:
    """Even-odd point-in-polygon test."""
    inside = False
    n = len(pts)
    for i in range(n):
        x1, y1 = pts[i][0], pts[i][1]
        x2, y2 = pts[(i + 1) % n][0], pts[(i + 1) % n][1]
        if (y1 > py) != (y2 > py) and px < x1 + (py - y1) * (x2 - x1) / (y2 - y1):
            inside = not inside
    return inside


def disc_overlap(arena: Arena, x: float, y: float, radius: float, tol: float = 1e-9) -> str | None:
    """Describe how a disc at ``(x, y)`` overlaps the arena, or ``None`` if it does not."""
    for seg in all_segments(arena):
        d = point_segment_distance(x, y, seg)
        if d < radius - tol:
            return f"disc at ({x}, {y}) is {d} from segment {seg}"
    for obj in arena.objects:
        if isinstance(obj, CircleObject):
            d = math.hypot(x - obj.centre[0], y - obj.centre[1]) - obj.radius_m
            if d < radius - tol:
                return f"disc at ({x}, {y}) is {d} from circle {obj.name}"
        elif inside_polygon(x, y, obj.points):
            return f"centre ({x}, {y}) inside polygon {obj.name}"
    return None


def oracle_ranges(arena: Arena, robot: RobotConfig, pose: np.ndarray) -> np.ndarray:
    """Noise-free sonar readings by brute force in plain Python (see ``docs/robot-model.md``)."""
    s = robot.sonar
    segs = all_segments(arena)
    circles = [o for o in arena.objects if isinstance(o, CircleObject)]
    half = math.radians(s.cone_width_deg) / 2
    offsets = (
        [0.0]
        if s.rays_per_cone == 1
        else [-half + 2 * half * j / (s.rays_per_cone - 1) for j in range(s.rays_per_cone)]
    )
    cos_lim = math.cos(math.radians(s.max_incidence_deg))
    x, y, h = (float(v) for v in pose)
    out = np.empty(s.count)
    for i in range(s.count):
        a = h + i * 2 * math.pi / s.count
        ox, oy = x + robot.radius_m * math.cos(a), y + robot.radius_m * math.sin(a)
        best = math.inf
        for off in offsets:
            dx, dy = math.cos(a + off), math.sin(a + off)
            hit_t, hit_cos = math.inf, 0.0
            for ax, ay, bx, by in segs:
                ex, ey = bx - ax, by - ay
                den = dx * ey - dy * ex
                if den == 0:
                    continue
                t = ((ax - ox) * ey - (ay - oy) * ex) / den
                u = ((ax - ox) * dy - (ay - oy) * dx) / den
                if t >= 0 and 0 <= u <= 1 and t < hit_t:
                    hit_t = t
                    hit_cos = abs(dx * ey - dy * ex) / math.hypot(ex, ey)
            for c in circles:
                px, py = ox - c.centre[0], oy - c.centre[1]
                b = px * dx + py * dy
                cc = px * px + py * py - c.radius_m**2
                if cc > 0 and b < 0 and b * b - cc >= 0:
                    t = -b - math.sqrt(b * b - cc)
                    if t < hit_t:
                        hit_t = t
                        hx, hy = px + t * dx, py + t * dy
                        hit_cos = abs(dx * hx + dy * hy) / math.hypot(hx, hy)
            if hit_t < best and hit_cos >= cos_lim:
                best = hit_t
        out[i] = s.max_range_m if best > s.max_range_m else max(best, s.min_range_m)
    return out
