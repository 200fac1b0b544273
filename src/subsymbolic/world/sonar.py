"""The sonar ring of the simulated Magellan Pro (sensor model in ``docs/robot-model.md``).

Sonar ``i`` sits on the body surface at bearing ``heading + i * 2*pi / count`` (sonar 0 straight
ahead, counter-clockwise). Its cone of ``cone_width_deg`` is sampled by ``rays_per_cone`` rays
spread evenly from edge to edge (one ray: the axis only), all starting at the transducer on the
body surface. A reading is the nearest echo of the cone, **measured from the body surface**, with
Gaussian noise of standard deviation ``range_noise_sd_m + range_noise_fraction * range``, clipped to
``[min_range_m, max_range_m]``. A ray whose first surface is met at an incidence steeper than
``max_incidence_deg`` (angle between the ray and the surface normal) returns nothing; a cone with no
echo within ``max_range_m`` reads exactly ``max_range_m`` (no noise).
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from subsymbolic.config import RobotConfig
from subsymbolic.world import _kernels as kernels
from subsymbolic.world.geometry import ArenaGeometry


@dataclass(frozen=True)
class SonarRing:
    """Precomputed sonar geometry and parameters for the kernels.

    Attributes
    ----------
    mount_rad
        ``(count,)`` bearings of the transducers relative to the heading.
    ray_offsets_rad
        ``(rays_per_cone,)`` ray directions relative to a transducer's axis.
    mount_dir, ray_dir
        The same angles as unit vectors ``(n, 2)`` (``cos, sin``), as the kernel takes them.
    params
        ``(geometry.SP_SIZE,)`` radius, min/max range, cosine of the incidence limit, noise.

    Examples
    --------
    >>> ring = SonarRing.from_config(RobotConfig())
    >>> ring.count, round(math.degrees(ring.mount_rad[1]), 6)
    (16, 22.5)
    """

    mount_rad: np.ndarray
    ray_offsets_rad: np.ndarray
    params: np.ndarray
    mount_dir: np.ndarray
    ray_dir: np.ndarray

    @classmethod
    def from_config(cls, robot: RobotConfig) -> SonarRing:
        """Build the ring from a :class:`~subsymbolic.config.RobotConfig`.

        Examples
        --------
        >>> SonarRing.from_config(RobotConfig()).ray_offsets_rad.shape
        (7,)
        """
        s = robot.sonar
        mount = np.arange(s.count, dtype=np.float64) * (2.0 * math.pi / s.count)
        half = math.radians(s.cone_width_deg) / 2.0
        if s.rays_per_cone == 1:
            offsets = np.zeros(1, dtype=np.float64)
        else:
            offsets = np.linspace(-half, half, s.rays_per_cone, dtype=np.float64)
        params = np.zeros(kernels.SP_SIZE, dtype=np.float64)
        params[kernels.SP_RADIUS_M] = robot.radius_m
        params[kernels.SP_MIN_M] = s.min_range_m
        params[kernels.SP_MAX_M] = s.max_range_m
        params[kernels.SP_COS_MAX_INCIDENCE] = math.cos(math.radians(s.max_incidence_deg))
        params[kernels.SP_NOISE_SD_M] = s.range_noise_sd_m
        params[kernels.SP_NOISE_FRAC] = s.range_noise_fraction
        return cls(
            np.ascontiguousarray(mount),
            np.ascontiguousarray(offsets),
            params,
            _unit_vectors(mount),
            _unit_vectors(offsets),
        )

    @property
    def count(self) -> int:
        """Number of sonars."""
        return int(self.mount_rad.shape[0])

    def read(
        self,
        geometry: ArenaGeometry,
        pose: np.ndarray,
        rng: np.random.Generator | None = None,
    ) -> np.ndarray:
        """Readings at ``pose``: noisy when ``rng`` is given, noise-free otherwise.

        Examples
        --------
        >>> from subsymbolic.world import load_arena
        >>> from subsymbolic.world.geometry import compile_geometry
        >>> ring = SonarRing.from_config(RobotConfig())
        >>> geo = compile_geometry(load_arena("lab"))
        >>> r = ring.read(geo, np.array([3.0, 1.0, 0.0]))
        >>> round(float(r[0]), 3)  # facing the right-hand wall at x = 4.5 from x = 3.0
        1.3
        """
        out = np.empty(self.count, dtype=np.float64)
        z = _EMPTY if rng is None else rng.standard_normal(self.count)
        kernels.sonar_readings(
            float(pose[0]),
            float(pose[1]),
            float(pose[2]),
            self.mount_dir,
            self.ray_dir,
            geometry.segments,
            geometry.circles,
            self.params,
            z,
            out,
        )
        return out


_EMPTY = np.zeros(0, dtype=np.float64)


def _unit_vectors(angles: np.ndarray) -> np.ndarray:
    return np.ascontiguousarray(np.column_stack([np.cos(angles), np.sin(angles)]))
