"""Shared helpers of the perception tests: synthetic sonar-like perceptions."""

from __future__ import annotations

import numpy as np
import numpy.typing as npt


def sonar_like(
    n: int, rng: np.random.Generator, n_sonars: int = 16, noise_m: float = 0.02
) -> npt.NDArray[np.float64]:
    """Ranges a 16-sonar ring would read at random poses in a 4 m x 3 m room with a pillar.

    Each row is the distance along 16 evenly spaced rays to the nearest wall or to a round pillar
    (radius 0.4 m at (2.6, 1.2)), with Gaussian noise, clipped to the sonar's [0.15, 5] m.
    """
    width, height = 4.0, 3.0
    cx, cy, radius = 2.6, 1.2, 0.4
    out = np.empty((n, n_sonars))
    i = 0
    while i < n:
        x, y = rng.uniform(0.25, width - 0.25), rng.uniform(0.25, height - 0.25)
        if np.hypot(x - cx, y - cy) < radius + 0.25:
            continue
        angles = rng.uniform(0.0, 2 * np.pi) + np.arange(n_sonars) * (2 * np.pi / n_sonars)
        dx, dy = np.cos(angles), np.sin(angles)
        with np.errstate(divide="ignore"):
            tx = np.where(dx > 0, (width - x) / dx, np.where(dx < 0, -x / dx, np.inf))
            ty = np.where(dy > 0, (height - y) / dy, np.where(dy < 0, -y / dy, np.inf))
        t = np.minimum(tx, ty)
        # ray-circle intersection: |p + t d - c|^2 = r^2
        px, py = x - cx, y - cy
        b = px * dx + py * dy
        disc = b * b - (px * px + py * py - radius * radius)
        hit = (disc >= 0) & (-b - np.sqrt(np.maximum(disc, 0.0)) > 0)
        t = np.where(hit, np.minimum(t, -b - np.sqrt(np.maximum(disc, 0.0))), t)
        out[i] = np.clip(t + rng.normal(0.0, noise_m, n_sonars), 0.15, 5.0)
        i += 1
    return out
