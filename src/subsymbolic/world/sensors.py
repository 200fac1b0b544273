"""The robot's sensor suite: the sonar ring, an infrared ring and a forward colour camera.

``[robot.sensors] modalities`` picks the modalities; a perception is their readings concatenated
in the fixed order sonar, ir, camera (:data:`subsymbolic.config.MODALITIES`), whatever order the
configuration lists them in. The sensor models and the scaling of each modality are described in
``docs/robot-model.md``:

* ``sonar``: ``count`` ranges in metres (:mod:`subsymbolic.world.sonar`), unscaled;
* ``ir``: ``count`` apparent distances (intensity model, depends on the surface's
  ``ir_reflectance``) in ``[min_range_m, max_range_m]``, times ``scale`` (default 6.25 per
  metre, so their 0.8 m span covers the same 5 units as a sonar's);
* ``camera``: ``columns x 3`` channels (``r, g, b`` of column 0, the leftmost, then column 1, ...)
  in 0..1, times ``scale`` (default 5).

Noise comes from one block of ``n_noise`` standard normals drawn per reading (sonar first, then
IR, then camera), so the sonar-only suite draws exactly what the sonar ring alone drew before.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from subsymbolic.config import RobotConfig
from subsymbolic.world import _kernels as kernels
from subsymbolic.world.geometry import ArenaGeometry
from subsymbolic.world.sonar import Sensor, SensorRing, SonarRing, ring_angles, unit_vectors

__all__ = ["Camera", "InfraredRing", "Modality", "SensorSuite"]


@dataclass(frozen=True)
class Modality:
    """Where one modality's readings sit in a perception.

    Attributes
    ----------
    name
        ``"sonar"``, ``"ir"`` or ``"camera"``.
    start, stop
        The slice ``perception[start:stop]``.
    unit
        The physical unit of one reading before scaling (``"m"`` or ``"intensity"``).
    scale
        Map units per physical unit (perception = physical value times ``scale``).
    low, high
        The range of one scaled reading.
    """

    name: str
    start: int
    stop: int
    unit: str
    scale: float
    low: float
    high: float

    @property
    def size(self) -> int:
        """Number of readings."""
        return self.stop - self.start

    def column_names(self) -> list[str]:
        """Names of the readings: ``r0..`` (sonar), ``ir0..``, ``cam0_r, cam0_g, cam0_b, ...``.

        Examples
        --------
        >>> Modality("camera", 16, 22, "intensity", 5.0, 0.0, 5.0).column_names()[:4]
        ['cam0_r', 'cam0_g', 'cam0_b', 'cam1_r']
        """
        if self.name == "sonar":
            return [f"r{i}" for i in range(self.size)]
        if self.name == "ir":
            return [f"ir{i}" for i in range(self.size)]
        return [f"cam{k}_{c}" for k in range(self.size // 3) for c in "rgb"]

    def as_dict(self) -> dict[str, object]:
        """A JSON-serialisable description (dataset metadata)."""
        return {
            "name": self.name,
            "start": self.start,
            "stop": self.stop,
            "unit": self.unit,
            "scale": self.scale,
            "low": self.low,
            "high": self.high,
        }


@dataclass(frozen=True)
class InfraredRing(SensorRing):
    """Precomputed geometry and parameters of the infrared ring for :func:`_kernels.ir_readings`.

    Sensor ``i`` sits on the body surface at bearing ``heading + i * 2*pi / count`` (0 straight
    ahead, counter-clockwise), its beam of ``beam_width_deg`` sampled by ``rays_per_beam`` rays.

    Examples
    --------
    >>> ring = InfraredRing.from_config(RobotConfig())
    >>> ring.count, ring.ray_dir.shape
    (16, (3, 2))
    """

    mount_dir: np.ndarray
    ray_dir: np.ndarray
    params: np.ndarray

    @classmethod
    def from_config(cls, robot: RobotConfig) -> InfraredRing:
        """Build the ring from ``robot.sensors.ir``."""
        c = robot.sensors.ir
        mount, offsets = ring_angles(c.count, c.beam_width_deg, c.rays_per_beam)
        params = np.zeros(kernels.IP_SIZE, dtype=np.float64)
        params[kernels.IP_RADIUS_M] = robot.radius_m
        params[kernels.IP_MIN_M] = c.min_range_m
        params[kernels.IP_MAX_M] = c.max_range_m
        params[kernels.IP_NOISE_SD_M] = c.range_noise_sd_m
        params[kernels.IP_NOISE_FRAC] = c.range_noise_fraction
        params[kernels.IP_SCALE] = c.scale
        return cls(unit_vectors(mount), unit_vectors(offsets), params)

    def read_into(
        self, geometry: ArenaGeometry, pose: np.ndarray, z: np.ndarray, out: np.ndarray
    ) -> None:
        """Write the (scaled) readings into ``out``; ``z`` empty for noise-free readings."""
        kernels.ir_readings(
            float(pose[0]), float(pose[1]), float(pose[2]), self.mount_dir, self.ray_dir,
            *geometry.looks, self.params, z, out,
        )


@dataclass(frozen=True)
class Camera(Sensor):
    """Precomputed column directions and parameters for :func:`_kernels.camera_readings`.

    Column ``k`` (0 = leftmost) looks along ``heading + fov/2 - (k + 1/2) * fov / columns``.

    Examples
    --------
    >>> cam = Camera.from_config(RobotConfig())
    >>> cam.columns, round(math.degrees(math.atan2(*cam.column_dir[0, ::-1])), 6)
    (8, 26.25)
    """

    column_dir: np.ndarray
    params: np.ndarray

    @classmethod
    def from_config(cls, robot: RobotConfig) -> Camera:
        """Build the camera from ``robot.sensors.camera``."""
        c = robot.sensors.camera
        fov = math.radians(c.fov_deg)
        angles = fov / 2.0 - (np.arange(c.columns, dtype=np.float64) + 0.5) * fov / c.columns
        params = np.zeros(kernels.CP_SIZE, dtype=np.float64)
        params[kernels.CP_RADIUS_M] = robot.radius_m
        params[kernels.CP_MAX_M] = c.max_range_m
        params[kernels.CP_SHADING_M] = c.shading_m
        params[kernels.CP_NOISE_SD] = c.noise_sd
        params[kernels.CP_SCALE] = c.scale
        return cls(unit_vectors(angles), params)

    @property
    def columns(self) -> int:
        """Number of columns."""
        return int(self.column_dir.shape[0])

    @property
    def size(self) -> int:
        """Number of readings (three per column)."""
        return 3 * self.columns

    def read_into(
        self, geometry: ArenaGeometry, pose: np.ndarray, z: np.ndarray, out: np.ndarray
    ) -> None:
        """Write the (scaled) ``r, g, b`` of every column into ``out``."""
        kernels.camera_readings(
            float(pose[0]), float(pose[1]), float(pose[2]), self.column_dir, *geometry.looks,
            self.params, z, out,
        )


class SensorSuite(Sensor):
    """The configured modalities, read together into one perception vector.

    Parameters
    ----------
    robot
        The robot configuration; ``robot.sensors.modalities`` picks the modalities.

    Attributes
    ----------
    modalities : tuple of Modality
        In perception order.
    sonar : SonarRing
        The sonar ring (built even when the suite leaves it out, for :meth:`World.true_ranges`).
    ir : InfraredRing or None
    camera : Camera or None

    Examples
    --------
    >>> from subsymbolic.config import load_config
    >>> cfg = load_config(overrides=['robot.sensors.modalities=["sonar", "ir", "camera"]'])
    >>> suite = SensorSuite(cfg.robot)
    >>> [(m.name, m.start, m.stop) for m in suite.modalities], suite.size
    ([('sonar', 0, 16), ('ir', 16, 32), ('camera', 32, 56)], 56)
    """

    def __init__(self, robot: RobotConfig) -> None:
        cfg = robot.sensors
        self.sonar: SonarRing = SonarRing.from_config(robot)
        self.ir: InfraredRing | None = None
        self.camera: Camera | None = None
        mods: list[Modality] = []
        at = 0
        for name in cfg.modalities:
            if name == "sonar":
                n = self.sonar.count
                s = robot.sonar
                mods.append(Modality("sonar", at, at + n, "m", 1.0, s.min_range_m, s.max_range_m))
            elif name == "ir":
                self.ir = InfraredRing.from_config(robot)
                n = self.ir.count
                c = cfg.ir
                mods.append(Modality("ir", at, at + n, "m", c.scale,
                                     c.min_range_m * c.scale, c.max_range_m * c.scale))
            else:
                self.camera = Camera.from_config(robot)
                n = self.camera.size
                mods.append(Modality("camera", at, at + n, "intensity", cfg.camera.scale, 0.0,
                                     cfg.camera.scale))
            at += n
        self.modalities: tuple[Modality, ...] = tuple(mods)
        self._size = at
        self._sonar_only = cfg.modalities == ("sonar",)
        # the arguments of _kernels.suite_readings (zero rows for a modality that is off)
        none2 = np.zeros((0, 2), dtype=np.float64)
        on = cfg.modalities
        self._args = (
            self.sonar.mount_dir if "sonar" in on else none2,
            self.sonar.ray_dir,
            self.sonar.params,
            self.ir.mount_dir if self.ir is not None else none2,
            self.ir.ray_dir if self.ir is not None else none2,
            self.ir.params if self.ir is not None else np.zeros(kernels.IP_SIZE),
            self.camera.column_dir if self.camera is not None else none2,
            self.camera.params if self.camera is not None else np.zeros(kernels.CP_SIZE),
        )
        self.low: np.ndarray = np.concatenate([np.full(m.size, m.low) for m in mods])
        self.high: np.ndarray = np.concatenate([np.full(m.size, m.high) for m in mods])

    def __repr__(self) -> str:
        parts = ", ".join(f"{m.name}:{m.size}" for m in self.modalities)
        return f"SensorSuite({parts})"

    @property
    def names(self) -> tuple[str, ...]:
        """The modality names in perception order."""
        return tuple(m.name for m in self.modalities)

    def column_names(self) -> list[str]:
        """The name of every reading (``r0..``, ``ir0..``, ``cam0_r..``), in perception order."""
        return [c for m in self.modalities for c in m.column_names()]

    @property
    def size(self) -> int:
        """Length of a perception."""
        return self._size

    def read_into(
        self, geometry: ArenaGeometry, pose: np.ndarray, z: np.ndarray, out: np.ndarray
    ) -> None:
        """Write one perception into ``out``; ``z``: the noise of every reading (sonar, IR,
        camera, in that order; nothing for a modality that is off) or empty.

        Examples
        --------
        >>> from subsymbolic.world import load_arena
        >>> from subsymbolic.world.geometry import compile_geometry
        >>> suite = SensorSuite(RobotConfig())
        >>> geo = compile_geometry(load_arena("lab"))
        >>> suite.read(geo, np.array([3.0, 1.0, 0.0])).shape
        (16,)
        """
        if self._sonar_only:  # the paper's perception, exactly as the sonar ring reads it
            self.sonar.read_into(geometry, pose, z, out)
            return
        kernels.suite_readings(
            float(pose[0]), float(pose[1]), float(pose[2]), *self._args, geometry.segments,
            *geometry.looks, z, out,
        )
