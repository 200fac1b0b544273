"""The sonar ring of the simulated Magellan Pro (sensor model in ``docs/robot-model.md``).

Sonar ``i`` sits on the body surface at bearing ``heading + i * 2*pi / count`` (sonar 0 straight
ahead, counter-clockwise). Its cone of ``cone_width_deg`` is sampled by ``rays_per_cone`` rays
spread evenly from edge to edge (one ray: the axis only), all starting at the transducer on the
body surface. A reading is the nearest echo of the cone, **measured from the body surface**, with
Gaussian noise of standard deviation ``range_noise_sd_m + range_noise_fraction * range``, clipped to
``[min_range_m, max_range_m]``. A ray whose first surface is met at an incidence steeper than
``max_incidence_deg`` (angle between the ray and the surface normal) returns nothing; a cone with no
echo within ``max_range_m`` reads exactly ``max_range_m`` (no noise).

The base of every sensor model, :class:`Sensor` (:meth:`Sensor.read` over each model's
:meth:`Sensor.read_into`), and what the infrared ring shares with the sonar ring
(:class:`SensorRing`, the layout :func:`ring_angles`) are here too:
:mod:`subsymbolic.world.sensors` builds the wider suite on them.
"""

from __future__ import annotations

import math
from abc import ABC, abstractmethod
from dataclasses import dataclass

import numpy as np

from subsymbolic.config import RobotConfig
from subsymbolic.world import _kernels as kernels
from subsymbolic.world.geometry import ArenaGeometry

_EMPTY = np.zeros(0, dtype=np.float64)


def unit_vectors(angles: np.ndarray) -> np.ndarray:
    """``(n, 2)`` ``cos, sin`` of each angle, as the kernels take directions."""
    return np.ascontiguousarray(np.column_stack([np.cos(angles), np.sin(angles)]))


def ring_angles(count: int, width_deg: float, rays: int) -> tuple[np.ndarray, np.ndarray]:
    """The bearings of a ring of ``count`` sensors and the offsets of the rays of each one.

    Sensor ``i`` sits at bearing ``i * 2*pi / count`` from the heading (0 straight ahead,
    counter-clockwise); its beam of ``width_deg`` is sampled by ``rays`` rays spread evenly from
    edge to edge (one ray: the axis only). Both in radians, float64.

    Examples
    --------
    >>> mount, offsets = ring_angles(4, 20.0, 3)
    >>> [round(math.degrees(a), 6) for a in mount], [round(math.degrees(a), 6) for a in offsets]
    ([0.0, 90.0, 180.0, 270.0], [-10.0, 0.0, 10.0])
    """
    mount = np.arange(count, dtype=np.float64) * (2.0 * math.pi / count)
    half = math.radians(width_deg) / 2.0
    if rays == 1:
        offsets = np.zeros(1, dtype=np.float64)
    else:
        offsets = np.linspace(-half, half, rays, dtype=np.float64)
    return mount, offsets


class Sensor(ABC):
    """A sensor model whose kernel writes :attr:`size` readings into a given array.

    The sonar ring, the infrared ring, the camera and the whole suite
    (:class:`~subsymbolic.world.sensors.SensorSuite`) each implement :meth:`read_into`;
    :meth:`read` allocates the readings and draws their noise, one standard normal per reading.
    """

    @property
    @abstractmethod
    def size(self) -> int:
        """Number of readings."""

    @abstractmethod
    def read_into(
        self, geometry: ArenaGeometry, pose: np.ndarray, z: np.ndarray, out: np.ndarray
    ) -> None:
        """Write the readings at ``pose`` into ``out`` ``(size,)``; ``z`` holds one standard
        normal per reading, or is empty for noise-free readings."""

    def read(
        self,
        geometry: ArenaGeometry,
        pose: np.ndarray,
        rng: np.random.Generator | None = None,
    ) -> np.ndarray:
        """Readings ``(size,)`` at ``pose``: noisy when ``rng`` is given, noise-free otherwise.

        Draws exactly :attr:`size` standard normals from ``rng`` (none without it).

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
        out = np.empty(self.size, dtype=np.float64)
        z = _EMPTY if rng is None else rng.standard_normal(self.size)
        self.read_into(geometry, pose, z, out)
        return out


class SensorRing(Sensor):
    """A ring of sensors on the body surface, one reading each: sensor ``i`` at the bearing whose
    ``cos, sin`` relative to the heading are ``mount_dir[i]`` (the sonar and infrared rings)."""

    mount_dir: np.ndarray

    @property
    def count(self) -> int:
        """Number of sensors."""
        return int(self.mount_dir.shape[0])

    @property
    def size(self) -> int:
        """Number of readings (one per sensor)."""
        return self.count


@dataclass(frozen=True)
class SonarRing(SensorRing):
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
        mount, offsets = ring_angles(s.count, s.cone_width_deg, s.rays_per_cone)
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
            unit_vectors(mount),
            unit_vectors(offsets),
        )

    def read_into(
        self, geometry: ArenaGeometry, pose: np.ndarray, z: np.ndarray, out: np.ndarray
    ) -> None:
        """Write the ranges into ``out``; ``z`` empty for noise-free readings."""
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
