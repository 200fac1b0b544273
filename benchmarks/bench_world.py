"""Benchmark: one robot step (one action + one 16-sonar reading) in the ``lab`` arena.

Runs the package's Numba implementation (:class:`subsymbolic.world.World`) and a plain NumPy
reference written here (a Python loop over the 16 x 7 sonar rays, each ray tested against all
segments and circles at once with vectorised NumPy; the same motion and reflex model) side by
side on the same action sequence, and prints the median microseconds per step of each and their
ratio. The reference also serves as a cross-check: the table reports the largest difference
between the two implementations' noise-free readings and step results.

Usage::

    python benchmarks/bench_world.py [--steps 2000] [--repeats 15] [--json results.json]

Target: at most 20 us per step for the package implementation.

The second table (:func:`bench_full_suite`) times one step with the full sensor suite (16 sonars,
16 infrared sensors and the 8-column colour camera, ``robot.sensors.modalities = ["sonar", "ir",
"camera"]``) in the ``rich`` arena against the NumPy reference extended the same way
(:class:`FullSuiteReference`). Target: at most 40 us per step.
"""

from __future__ import annotations

import argparse
import math
import platform
import sys
import time
from pathlib import Path

import numpy as np

from subsymbolic.world import World, load_arena
from subsymbolic.world import _kernels as kernels
from subsymbolic.world.robot import wrap_angle

TARGET_US = 20.0
FULL_SUITE_TARGET_US = 40.0


class NumpyReference:
    """The world's sensor and motion model in plain NumPy, one ray at a time."""

    def __init__(self, world: World) -> None:
        geo = world.geometry
        self.segs = geo.segments
        self.circles = geo.circles
        self.poly_xy = geo.poly_xy
        self.poly_start = geo.poly_start
        self.mount = world.sonars.mount_rad
        self.offsets = world.sonars.ray_offsets_rad
        p = world.sonars.params
        self.radius = float(p[kernels.SP_RADIUS_M])
        self.rmin, self.rmax = float(p[kernels.SP_MIN_M]), float(p[kernels.SP_MAX_M])
        self.cos_lim = float(p[kernels.SP_COS_MAX_INCIDENCE])
        self.sd, self.frac = float(p[kernels.SP_NOISE_SD_M]), float(p[kernels.SP_NOISE_FRAC])
        from subsymbolic.world.robot import motion_parameters

        self.mp = motion_parameters(world.robot)
        ax, ay, bx, by = (self.segs[:, k] for k in range(4))
        self.ax, self.ay, self.ex, self.ey = ax, ay, bx - ax, by - ay
        self.elen = np.hypot(self.ex, self.ey)

    # -- sonar ------------------------------------------------------------------------------

    def ray(self, ox: float, oy: float, dx: float, dy: float) -> tuple[float, float]:
        """Nearest hit along a ray against all segments and circles (vectorised)."""
        den = dx * self.ey - dy * self.ex
        wx, wy = self.ax - ox, self.ay - oy
        with np.errstate(divide="ignore", invalid="ignore"):
            t = (wx * self.ey - wy * self.ex) / den
            u = (wx * dy - wy * dx) / den
        ok = (den != 0) & (t >= 0) & (u >= 0) & (u <= 1)
        t = np.where(ok, t, np.inf)
        i = int(np.argmin(t)) if t.size else -1
        best = float(t[i]) if t.size else math.inf
        cos_inc = abs(dx * self.ey[i] - dy * self.ex[i]) / self.elen[i] if i >= 0 else 0.0
        if len(self.circles):
            px, py = ox - self.circles[:, 0], oy - self.circles[:, 1]
            b = px * dx + py * dy
            c = px * px + py * py - self.circles[:, 2] ** 2
            disc = b * b - c
            with np.errstate(invalid="ignore"):
                tc = np.where((c > 0) & (b < 0) & (disc >= 0), -b - np.sqrt(disc), np.inf)
            k = int(np.argmin(tc))
            if tc[k] < best:
                best = float(tc[k])
                hx = ox + best * dx - self.circles[k, 0]
                hy = oy + best * dy - self.circles[k, 1]
                cos_inc = abs(dx * hx + dy * hy) / math.hypot(hx, hy)
        return best, cos_inc

    def sense(self, pose: np.ndarray, z: np.ndarray | None) -> np.ndarray:
        x, y, h = (float(v) for v in pose)
        out = np.empty(len(self.mount))
        for i, m in enumerate(self.mount):
            a = h + m
            ox, oy = x + self.radius * math.cos(a), y + self.radius * math.sin(a)
            best = math.inf
            for off in self.offsets:
                t, c = self.ray(ox, oy, math.cos(a + off), math.sin(a + off))
                if t < best and c >= self.cos_lim:
                    best = t
            if best > self.rmax:
                out[i] = self.rmax
                continue
            r = best if z is None else best + z[i] * (self.sd + self.frac * best)
            out[i] = min(max(r, self.rmin), self.rmax)
        return out

    # -- motion -----------------------------------------------------------------------------

    def clearance(self, x: float, y: float) -> float:
        ll = self.elen**2
        s = np.clip(((x - self.ax) * self.ex + (y - self.ay) * self.ey) / ll, 0.0, 1.0)
        d = float(np.min(np.hypot(x - self.ax - s * self.ex, y - self.ay - s * self.ey)))
        if len(self.circles):
            dc = np.hypot(x - self.circles[:, 0], y - self.circles[:, 1]) - self.circles[:, 2]
            d = min(d, float(dc.min()))
        return d

    def free_run(self, x: float, y: float, dx: float, dy: float) -> float:
        """Swept-disc free run, vectorised over segments (capsules) and circles."""
        r = self.radius
        ll = self.elen**2
        s = np.clip(((x - self.ax) * self.ex + (y - self.ay) * self.ey) / ll, 0.0, 1.0)
        vx, vy = x - self.ax - s * self.ex, y - self.ay - s * self.ey
        dist = np.hypot(vx, vy)
        contact = dist <= r
        if np.any(contact & (vx * dx + vy * dy < 0)):
            return 0.0
        best = np.full(len(dist), np.inf)
        nx, ny = -self.ey / self.elen * r, self.ex / self.elen * r
        for sgn in (1.0, -1.0):
            ax, ay = self.ax + sgn * nx, self.ay + sgn * ny
            den = dx * self.ey - dy * self.ex
            wx, wy = ax - x, ay - y
            with np.errstate(divide="ignore", invalid="ignore"):
                t = (wx * self.ey - wy * self.ex) / den
                u = (wx * dy - wy * dx) / den
            best = np.minimum(best, np.where((den != 0) & (t >= 0) & (u >= 0) & (u <= 1), t,
                                             np.inf))
        for cx, cy in ((self.ax, self.ay), (self.ax + self.ex, self.ay + self.ey)):
            best = np.minimum(best, self._ray_circles(x, y, dx, dy, cx, cy, np.full_like(cx, r)))
        best = np.where(contact, np.inf, best)
        run = float(best.min()) if best.size else math.inf
        if len(self.circles):
            cx, cy = self.circles[:, 0], self.circles[:, 1]
            rr = self.circles[:, 2] + r
            vx, vy = x - cx, y - cy
            inside = np.hypot(vx, vy) <= rr
            if np.any(inside & (vx * dx + vy * dy < 0)):
                return 0.0
            tc = np.where(inside, np.inf, self._ray_circles(x, y, dx, dy, cx, cy, rr))
            run = min(run, float(tc.min()))
        return run

    @staticmethod
    def _ray_circles(x: float, y: float, dx: float, dy: float, cx: np.ndarray, cy: np.ndarray,
                     rr: np.ndarray) -> np.ndarray:
        px, py = x - cx, y - cy
        b = px * dx + py * dy
        c = px * px + py * py - rr * rr
        disc = b * b - c
        with np.errstate(invalid="ignore"):
            return np.where((c > 0) & (b < 0) & (disc >= 0), -b - np.sqrt(disc), np.inf)

    def step(self, pose: np.ndarray, action: int, z: np.ndarray) -> tuple[np.ndarray, float, bool]:
        mp = self.mp
        x, y, h = (float(v) for v in pose)
        reflex_m = mp[kernels.MP_REFLEX_M]
        if action in (0, 1):
            base = mp[kernels.MP_FORWARD_M] if action == 0 else mp[kernels.MP_BACKWARD_M]
            length = base * max(0.0, 1.0 + mp[kernels.MP_TRANS_FRAC] * z[0])
            drift = mp[kernels.MP_HEADING_SD_RAD] * z[1]
            phi = h + 0.5 * drift + (math.pi if action == 1 else 0.0)
            dx, dy = math.cos(phi), math.sin(phi)
            run = self.free_run(x, y, dx, dy)
            reflex = run - length < reflex_m
            travel = min(length, max(0.0, run - reflex_m)) if reflex else length
            travel = min(travel, max(0.0, run - kernels.SKIN_M))
            x1, y1 = x + travel * dx, y + travel * dy
            back = 0.0
            if reflex:
                back = mp[kernels.MP_BACK_M] * max(0.0, 1.0 + mp[kernels.MP_TRANS_FRAC] * z[2])
                back = min(back, max(0.0, self.free_run(x1, y1, -dx, -dy) - kernels.SKIN_M))
                x1, y1 = x1 - back * dx, y1 - back * dy
            h1 = h + (drift * travel / length if length > 0 else 0.0)
            dt = (travel + back) / mp[kernels.MP_LIN_SPEED] + mp[kernels.MP_OVERHEAD_S]
            return np.array([x1, y1, wrap_angle(h1)]), dt, reflex
        sign = 1.0 if action == 2 else -1.0
        angle = mp[kernels.MP_TURN_RAD] * max(0.0, 1.0 + mp[kernels.MP_ROT_FRAC] * z[0])
        turned, back, reflex = angle, 0.0, False
        if self.clearance(x, y) - self.radius < reflex_m and angle > 0:
            n = max(1, math.ceil(angle / kernels.TURN_SUBSTEP_RAD))
            prev = self.free_run(x, y, math.cos(h), math.sin(h))
            for k in range(1, n + 1):
                a = h + sign * angle * k / n
                f = self.free_run(x, y, math.cos(a), math.sin(a))
                if f < reflex_m and f < prev:
                    reflex, turned = True, angle * k / n
                    break
                prev = f
        h1 = h + sign * turned
        if reflex:
            back = mp[kernels.MP_BACK_RAD] * max(0.0, 1.0 + mp[kernels.MP_ROT_FRAC] * z[2])
            h1 -= sign * back
        dt = (turned + back) / mp[kernels.MP_ANG_SPEED_RAD] + mp[kernels.MP_OVERHEAD_S]
        return np.array([x, y, wrap_angle(h1)]), dt, reflex


class FullSuiteReference(NumpyReference):
    """:class:`NumpyReference` plus the infrared ring and the camera, one ray at a time."""

    def __init__(self, world: World) -> None:
        super().__init__(world)
        geo = world.geometry
        # the IR ring and the camera see every panel (look_segments); the sonar and the motion
        # use the joined walls (segments) of the parent class
        ls = geo.look_segments
        self.lax, self.lay = ls[:, 0], ls[:, 1]
        self.lex, self.ley = ls[:, 2] - ls[:, 0], ls[:, 3] - ls[:, 1]
        self.lelen = np.hypot(self.lex, self.ley)
        self.seg_look = geo.segment_look
        self.circ_look = geo.circle_look
        cfg = world.robot.sensors
        self.ir_cfg = cfg.ir
        self.cam_cfg = cfg.camera
        self.ir_mount = np.arange(cfg.ir.count) * (2 * math.pi / cfg.ir.count)
        half = math.radians(cfg.ir.beam_width_deg) / 2
        self.ir_offsets = (np.zeros(1) if cfg.ir.rays_per_beam == 1
                           else np.linspace(-half, half, cfg.ir.rays_per_beam))
        fov = math.radians(cfg.camera.fov_deg)
        self.cam_angles = fov / 2 - (np.arange(cfg.camera.columns) + 0.5) * fov / cfg.camera.columns

    def ray_id(self, ox: float, oy: float, dx: float, dy: float) -> tuple[float, float, np.ndarray]:
        """Nearest hit, cosine of incidence and the look (r, g, b, ir) of what was hit."""
        den = dx * self.ley - dy * self.lex
        wx, wy = self.lax - ox, self.lay - oy
        with np.errstate(divide="ignore", invalid="ignore"):
            t = (wx * self.ley - wy * self.lex) / den
            u = (wx * dy - wy * dx) / den
        t = np.where((den != 0) & (t >= 0) & (u >= 0) & (u <= 1), t, np.inf)
        i = int(np.argmin(t))
        best = float(t[i])
        cos_inc = abs(dx * self.ley[i] - dy * self.lex[i]) / self.lelen[i]
        look = self.seg_look[i]
        if len(self.circles):
            tc = self._ray_circles(ox, oy, dx, dy, self.circles[:, 0], self.circles[:, 1],
                                   self.circles[:, 2])
            k = int(np.argmin(tc))
            if tc[k] < best:
                best = float(tc[k])
                hx = ox + best * dx - self.circles[k, 0]
                hy = oy + best * dy - self.circles[k, 1]
                cos_inc = abs(dx * hx + dy * hy) / math.hypot(hx, hy)
                look = self.circ_look[k]
        return best, cos_inc, look

    def sense_ir(self, pose: np.ndarray, z: np.ndarray | None) -> np.ndarray:
        c = self.ir_cfg
        x, y, h = (float(v) for v in pose)
        out = np.empty(len(self.ir_mount))
        for i, m in enumerate(self.ir_mount):
            a = h + m
            ox, oy = x + self.radius * math.cos(a), y + self.radius * math.sin(a)
            best = math.inf
            for off in self.ir_offsets:
                t, cos_inc, look = self.ray_id(ox, oy, math.cos(a + off), math.sin(a + off))
                signal = look[3] * cos_inc
                if math.isfinite(t) and signal > 0:
                    best = min(best, t / math.sqrt(signal))
            if best >= c.max_range_m:
                out[i] = c.max_range_m * c.scale
                continue
            r = best if z is None else best + z[i] * (c.range_noise_sd_m
                                                      + c.range_noise_fraction * best)
            out[i] = min(max(r, c.min_range_m), c.max_range_m) * c.scale
        return out

    def sense_camera(self, pose: np.ndarray, z: np.ndarray | None) -> np.ndarray:
        c = self.cam_cfg
        x, y, h = (float(v) for v in pose)
        ox, oy = x + self.radius * math.cos(h), y + self.radius * math.sin(h)
        out = np.zeros(3 * len(self.cam_angles))
        for k, ang in enumerate(self.cam_angles):
            t, _, look = self.ray_id(ox, oy, math.cos(h + ang), math.sin(h + ang))
            if t >= c.max_range_m:
                continue
            v = look[:3] / (1.0 + t / c.shading_m)
            if z is not None:
                v = v + c.noise_sd * z[3 * k : 3 * k + 3]
            out[3 * k : 3 * k + 3] = np.clip(v, 0.0, 1.0) * c.scale
        return out

    def sense_all(self, pose: np.ndarray, z: np.ndarray | None) -> np.ndarray:
        n_s, n_i = len(self.mount), len(self.ir_mount)
        parts = [
            self.sense(pose, None if z is None else z[:n_s]),
            self.sense_ir(pose, None if z is None else z[n_s : n_s + n_i]),
            self.sense_camera(pose, None if z is None else z[n_s + n_i :]),
        ]
        return np.concatenate(parts)


def bench_full_suite(args: argparse.Namespace) -> dict[str, object]:
    """Time one step with the full suite in ``rich``: ours against :class:`FullSuiteReference`."""
    from subsymbolic.config import RobotConfig

    robot = RobotConfig.model_validate({"sensors": {"modalities": ["sonar", "ir", "camera"]}})
    world = World(load_arena("rich"), robot)
    ref = FullSuiteReference(world)
    rng = np.random.default_rng(0)
    start = world.random_pose_in_task_area(rng)
    actions = rng.integers(0, 4, max(args.steps, args.reference_steps))
    worst = 0.0
    check = np.random.default_rng(54321)
    for _ in range(300):
        pose = world.random_pose_near_wall(check, 0.2, 1.5)
        world.set_pose(pose)
        worst = max(worst, float(np.abs(world.true_perception() - ref.sense_all(pose, None)).max()))

    def ours(seed: int, n: int) -> tuple[float, float]:
        r = np.random.default_rng(seed)
        world.set_pose(start)
        t0, c0 = time.perf_counter(), time.process_time()
        for a in actions[:n]:
            world.step(int(a), r)
            world.sense(r)
        return (time.perf_counter() - t0) / n * 1e6, (time.process_time() - c0) / n * 1e6

    def theirs(seed: int, n: int) -> tuple[float, float]:
        r = np.random.default_rng(seed)
        pose = start.copy()
        t0, c0 = time.perf_counter(), time.process_time()
        for a in actions[:n]:
            pose, _, _ = ref.step(pose, int(a), r.standard_normal(3))
            ref.sense_all(pose, r.standard_normal(world.n_sensors))
        return (time.perf_counter() - t0) / n * 1e6, (time.process_time() - c0) / n * 1e6

    ours(1, 200)
    theirs(1, 20)
    o = np.array([ours(k, args.steps) for k in range(args.repeats)])
    t = np.array([theirs(k, args.reference_steps) for k in range(args.repeats)])
    ours_us, ref_us = float(np.median(o[:, 0])), float(np.median(t[:, 0]))
    print()
    print(f"one robot step with the full suite ({world.n_sensors} readings: 16 sonars, "
          f"16 IR, 8x3 camera), rich arena ({world.geometry.look_segments.shape[0]} panels and "
          f"edges, {world.geometry.segments.shape[0]} segments once collinear panels are joined, "
          f"{world.geometry.circles.shape[0]} circles)")
    print(f"{'implementation':<26}{'median us/step':>16}{'min us/step':>14}{'CPU us/step':>14}")
    print(f"{'numba (subsymbolic)':<26}{ours_us:>16.2f}{o[:, 0].min():>14.2f}"
          f"{np.median(o[:, 1]):>14.2f}")
    print(f"{'numpy per-ray reference':<26}{ref_us:>16.2f}{t[:, 0].min():>14.2f}"
          f"{np.median(t[:, 1]):>14.2f}")
    print(f"{'speed-up (reference/ours)':<26}{ref_us / ours_us:>16.1f}")
    met = ours_us <= FULL_SUITE_TARGET_US
    print(f"target <= {FULL_SUITE_TARGET_US:g} us/step: {'met' if met else 'NOT met'}")
    print(f"cross-check: max perception difference {worst:.2e} (map units)")
    return {
        "full_suite_arena": "rich",
        "full_suite_readings": int(world.n_sensors),
        "full_suite_numba_us_per_step": ours_us,
        "full_suite_numba_cpu_us_per_step": float(np.median(o[:, 1])),
        "full_suite_numpy_reference_us_per_step": ref_us,
        "full_suite_speedup": ref_us / ours_us,
        "full_suite_target_us_per_step": FULL_SUITE_TARGET_US,
        "full_suite_meets_target": met,
        "full_suite_max_perception_difference": worst,
    }


class VectorisedReference(NumpyReference):
    """The fair NumPy peer: every ray of a reading against every segment and circle at once.

    The sonar reading is one broadcast over ``(rays, segments)`` and ``(rays, circles)`` arrays
    (16 sonars x 7 rays = 112 rays in the paper's set-up), with no Python loop over rays; the
    motion is :class:`NumpyReference`'s (already vectorised over the segments).
    """

    def __init__(self, world: World) -> None:
        super().__init__(world)
        angles = self.mount[:, None] + self.offsets[None, :]  # (sonars, rays) relative to h
        self.rel = angles.ravel()
        self.owner = np.repeat(np.arange(len(self.mount)), len(self.offsets))

    def sense(self, pose: np.ndarray, z: np.ndarray | None) -> np.ndarray:
        x, y, h = (float(v) for v in pose)
        mount = h + self.mount[self.owner]
        ox = (x + self.radius * np.cos(mount))[:, None]
        oy = (y + self.radius * np.sin(mount))[:, None]
        a = h + self.rel
        dx, dy = np.cos(a)[:, None], np.sin(a)[:, None]
        den = dx * self.ey - dy * self.ex  # (rays, segments)
        wx, wy = self.ax - ox, self.ay - oy
        with np.errstate(divide="ignore", invalid="ignore"):
            t = (wx * self.ey - wy * self.ex) / den
            u = (wx * dy - wy * dx) / den
        t = np.where((den != 0) & (t >= 0) & (u >= 0) & (u <= 1), t, np.inf)
        i = np.argmin(t, axis=1)
        rows = np.arange(len(a))
        best = t[rows, i]
        cos_inc = np.abs(dx[:, 0] * self.ey[i] - dy[:, 0] * self.ex[i]) / self.elen[i]
        if len(self.circles):
            px, py = ox - self.circles[:, 0], oy - self.circles[:, 1]  # (rays, circles)
            b = px * dx + py * dy
            c = px * px + py * py - self.circles[:, 2] ** 2
            disc = b * b - c
            with np.errstate(invalid="ignore"):
                tc = np.where((c > 0) & (b < 0) & (disc >= 0), -b - np.sqrt(disc), np.inf)
            k = np.argmin(tc, axis=1)
            tk = tc[rows, k]
            closer = tk < best
            hx = ox[:, 0] + tk * dx[:, 0] - self.circles[k, 0]
            hy = oy[:, 0] + tk * dy[:, 0] - self.circles[k, 1]
            with np.errstate(invalid="ignore", divide="ignore"):
                cc = np.abs(dx[:, 0] * hx + dy[:, 0] * hy) / np.hypot(hx, hy)
            best = np.where(closer, tk, best)
            cos_inc = np.where(closer, cc, cos_inc)
        seen = np.where(cos_inc >= self.cos_lim, best, np.inf).reshape(len(self.mount), -1)
        nearest = seen.min(axis=1)
        far = nearest > self.rmax
        r = nearest if z is None else nearest + z * (self.sd + self.frac * nearest)
        with np.errstate(invalid="ignore"):
            out = np.clip(r, self.rmin, self.rmax)
        return np.where(far, self.rmax, out)


def bench_vectorised_peer(
    world: World, start: np.ndarray, actions: np.ndarray, ours_us: float,
    args: argparse.Namespace,
) -> dict[str, object]:
    """Time the step against :class:`VectorisedReference` (the fair peer); print its rows."""
    ref = NumpyReference(world)
    vec = VectorisedReference(world)
    rng = np.random.default_rng(777)
    worst = 0.0
    for _ in range(300):  # the broadcast peer must read what the per-ray reference reads
        pose = world.random_pose_near_wall(rng, 0.2, 1.5)
        worst = max(worst, float(np.abs(vec.sense(pose, None) - ref.sense(pose, None)).max()))
    steps = max(args.reference_steps, min(args.steps, 1000))
    _time_reference(vec, start, actions[:50], 1)
    t = np.array([_time_reference(vec, start, actions[:steps], k) for k in range(args.repeats)])
    sense_t = []
    for _ in range(args.repeats):  # the reading alone, the figure quoted in issue 13
        pose = start.copy()
        t0 = time.perf_counter()
        for _ in range(steps):
            vec.sense(pose, None)
        sense_t.append((time.perf_counter() - t0) / steps * 1e6)
    vec_us = float(np.median(t[:, 0]))
    n_rays = len(vec.rel)
    print(f"{'numpy vectorised (fair)':<26}{vec_us:>16.2f}{t[:, 0].min():>14.2f}"
          f"{np.median(t[:, 1]):>14.2f}")
    print(f"  its {n_rays}-ray x {len(vec.ax)}-segment reading alone: "
          f"{float(np.median(sense_t)):.1f} us")
    print(f"{'speed-up (vectorised/ours)':<26}{vec_us / ours_us:>16.1f}  (target >= 4)")
    print(f"cross-check: vectorised vs per-ray readings differ by at most {worst:.2e} m")
    return {
        "numpy_vectorised_us_per_step": vec_us,
        "numpy_vectorised_us_per_step_min": float(t[:, 0].min()),
        "numpy_vectorised_sense_us": float(np.median(sense_t)),
        "speedup_vs_vectorised": vec_us / ours_us,
        "meets_vectorised_ratio": vec_us / ours_us >= 4.0,
        "max_vectorised_reading_difference_m": worst,
    }


def _time_ours(
    world: World, start: np.ndarray, actions: np.ndarray, seed: int
) -> tuple[float, float]:
    """(wall-clock, CPU) microseconds per step."""
    rng = np.random.default_rng(seed)
    world.set_pose(start)
    t0, c0 = time.perf_counter(), time.process_time()
    for a in actions:
        world.step(int(a), rng)
        world.sense(rng)
    n = len(actions)
    return (time.perf_counter() - t0) / n * 1e6, (time.process_time() - c0) / n * 1e6


def _time_reference(
    ref: NumpyReference, start: np.ndarray, actions: np.ndarray, seed: int
) -> tuple[float, float]:
    """(wall-clock, CPU) microseconds per step."""
    rng = np.random.default_rng(seed)
    pose = start.copy()
    t0, c0 = time.perf_counter(), time.process_time()
    for a in actions:
        pose, _, _ = ref.step(pose, int(a), rng.standard_normal(3))
        ref.sense(pose, rng.standard_normal(len(ref.mount)))
    n = len(actions)
    return (time.perf_counter() - t0) / n * 1e6, (time.process_time() - c0) / n * 1e6


def _cross_check(world: World, ref: NumpyReference, n: int = 300) -> tuple[float, float]:
    """Largest |difference| of noise-free readings and of step poses between the two."""
    rng = np.random.default_rng(12345)
    worst_r = worst_p = 0.0
    for _ in range(n):
        pose = world.random_pose_near_wall(rng, 0.2, 1.5)
        world.set_pose(pose)
        worst_r = max(worst_r, float(np.abs(world.true_ranges() - ref.sense(pose, None)).max()))
        action = int(rng.integers(4))
        z = rng.standard_normal(3)
        ours = kernels.step_kernel(pose[0], pose[1], pose[2], action, z, ref.mp, ref.segs,
                             ref.circles, ref.poly_xy, ref.poly_start)
        theirs, _, _ = ref.step(pose, action, z)
        dh = abs(wrap_angle(ours[2] - theirs[2]))
        worst_p = max(worst_p, abs(ours[0] - theirs[0]), abs(ours[1] - theirs[1]), dh)
    return worst_r, worst_p


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("--steps", type=int, default=2000, help="steps per timed repeat")
    parser.add_argument("--repeats", type=int, default=15, help="timed repeats (median taken)")
    parser.add_argument("--reference-steps", type=int, default=200,
                        help="steps per repeat for the (slow) NumPy reference")
    parser.add_argument("--json", type=Path, default=None, help="also write the figures here")
    args = parser.parse_args(argv)
    if args.steps < 1 or args.repeats < 1 or args.reference_steps < 1:
        parser.error("--steps, --repeats and --reference-steps must be positive")

    world = World(load_arena("lab"))
    ref = NumpyReference(world)
    rng = np.random.default_rng(0)
    start = world.random_pose_in_task_area(rng)
    actions = rng.integers(0, 4, max(args.steps, args.reference_steps))

    worst_r, worst_p = _cross_check(world, ref)
    _time_ours(world, start, actions[:200], 1)  # warm-up (JIT cache load)
    _time_reference(ref, start, actions[:20], 1)
    ours_t = np.array(
        [_time_ours(world, start, actions[: args.steps], k) for k in range(args.repeats)]
    )
    theirs_t = np.array(
        [
            _time_reference(ref, start, actions[: args.reference_steps], k)
            for k in range(args.repeats)
        ]
    )
    ours, ours_cpu = ours_t[:, 0], ours_t[:, 1]
    theirs, theirs_cpu = theirs_t[:, 0], theirs_t[:, 1]
    ours_us = float(np.median(ours))
    ref_us = float(np.median(theirs))
    n_rays = world.n_sonars * world.sonars.ray_offsets_rad.shape[0]
    results = {
        "benchmark": "world_step",
        "arena": "lab",
        "segments": int(world.geometry.segments.shape[0]),
        "circles": int(world.geometry.circles.shape[0]),
        "rays_per_reading": int(n_rays),
        "numba_us_per_step": ours_us,
        "numba_us_per_step_min": float(np.min(ours)),
        "numba_cpu_us_per_step": float(np.median(ours_cpu)),
        "numpy_reference_us_per_step": ref_us,
        "numpy_reference_cpu_us_per_step": float(np.median(theirs_cpu)),
        "speedup": ref_us / ours_us,
        "target_us_per_step": TARGET_US,
        "meets_target": ours_us <= TARGET_US,
        "max_reading_difference_m": worst_r,
        "max_step_difference": worst_p,
        "steps": args.steps,
        "reference_steps": args.reference_steps,
        "repeats": args.repeats,
        "python": sys.version.split()[0],
        "machine": platform.machine(),
    }
    print(f"one robot step (action + {world.n_sonars}-sonar reading, {n_rays} rays), lab arena "
          f"({results['segments']} segments, {results['circles']} circles)")
    print("(median over repeats of wall-clock time; CPU time of this process for comparison)")
    print(f"{'implementation':<26}{'median us/step':>16}{'min us/step':>14}{'CPU us/step':>14}")
    print(f"{'numba (subsymbolic)':<26}{ours_us:>16.2f}{np.min(ours):>14.2f}"
          f"{np.median(ours_cpu):>14.2f}")
    print(f"{'numpy per-ray reference':<26}{ref_us:>16.2f}{np.min(theirs):>14.2f}"
          f"{np.median(theirs_cpu):>14.2f}")
    print(f"{'speed-up (reference/ours)':<26}{ref_us / ours_us:>16.1f}")
    results.update(bench_vectorised_peer(world, start, actions, ours_us, args))
    print(f"target <= {TARGET_US:g} us/step: {'met' if results['meets_target'] else 'NOT met'}")
    print(f"cross-check: max reading difference {worst_r:.2e} m, "
          f"max step difference {worst_p:.2e}")
    results.update(bench_full_suite(args))
    if args.json is not None:
        from subsymbolic.io import atomic_write_json

        atomic_write_json(args.json, results)
        print(f"wrote {args.json}")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
