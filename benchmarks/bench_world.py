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
from subsymbolic.world import geometry as g
from subsymbolic.world.robot import wrap_angle

TARGET_US = 20.0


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
        self.radius = float(p[g.SP_RADIUS_M])
        self.rmin, self.rmax = float(p[g.SP_MIN_M]), float(p[g.SP_MAX_M])
        self.cos_lim = float(p[g.SP_COS_MAX_INCIDENCE])
        self.sd, self.frac = float(p[g.SP_NOISE_SD_M]), float(p[g.SP_NOISE_FRAC])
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
        reflex_m = mp[g.MP_REFLEX_M]
        if action in (0, 1):
            base = mp[g.MP_FORWARD_M] if action == 0 else mp[g.MP_BACKWARD_M]
            length = base * max(0.0, 1.0 + mp[g.MP_TRANS_FRAC] * z[0])
            drift = mp[g.MP_HEADING_SD_RAD] * z[1]
            phi = h + 0.5 * drift + (math.pi if action == 1 else 0.0)
            dx, dy = math.cos(phi), math.sin(phi)
            run = self.free_run(x, y, dx, dy)
            reflex = run - length < reflex_m
            travel = min(length, max(0.0, run - reflex_m)) if reflex else length
            travel = min(travel, max(0.0, run - g.SKIN_M))
            x1, y1 = x + travel * dx, y + travel * dy
            back = 0.0
            if reflex:
                back = mp[g.MP_BACK_M] * max(0.0, 1.0 + mp[g.MP_TRANS_FRAC] * z[2])
                back = min(back, max(0.0, self.free_run(x1, y1, -dx, -dy) - g.SKIN_M))
                x1, y1 = x1 - back * dx, y1 - back * dy
            h1 = h + (drift * travel / length if length > 0 else 0.0)
            dt = (travel + back) / mp[g.MP_LIN_SPEED] + mp[g.MP_OVERHEAD_S]
            return np.array([x1, y1, wrap_angle(h1)]), dt, reflex
        sign = 1.0 if action == 2 else -1.0
        angle = mp[g.MP_TURN_RAD] * max(0.0, 1.0 + mp[g.MP_ROT_FRAC] * z[0])
        turned, back, reflex = angle, 0.0, False
        if self.clearance(x, y) - self.radius < reflex_m and angle > 0:
            n = max(1, math.ceil(angle / g.TURN_SUBSTEP_RAD))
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
            back = mp[g.MP_BACK_RAD] * max(0.0, 1.0 + mp[g.MP_ROT_FRAC] * z[2])
            h1 -= sign * back
        dt = (turned + back) / mp[g.MP_ANG_SPEED_RAD] + mp[g.MP_OVERHEAD_S]
        return np.array([x, y, wrap_angle(h1)]), dt, reflex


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
        ours = g.step_kernel(pose[0], pose[1], pose[2], action, z, ref.mp, ref.segs,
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
    print(f"target <= {TARGET_US:g} us/step: {'met' if results['meets_target'] else 'NOT met'}")
    print(f"cross-check: max reading difference {worst_r:.2e} m, "
          f"max step difference {worst_p:.2e}")
    if args.json is not None:
        from subsymbolic.io import atomic_write_json

        atomic_write_json(args.json, results)
        print(f"wrote {args.json}")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
