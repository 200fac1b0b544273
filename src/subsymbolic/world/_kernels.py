"""The world's Numba kernels: ray casting for the sensors, clearance and the swept-disc motion.

They work on an arena compiled into contiguous float64 arrays
(:class:`~subsymbolic.world.geometry.ArenaGeometry`): ``segments`` ``(M, 4)`` (``ax, ay, bx,
by`` of every wall segment and polygon-object edge), ``circles`` ``(K, 3)`` (``cx, cy, radius``),
and the packed polygon vertices ``poly_xy`` ``(Q, 2)`` with ``poly_start`` ``(P + 1,)``, used to
tell whether a point lies *inside* a solid object. Every surface reflects on both sides and has
zero thickness; the robot is a disc.

All kernels are ``@numba.njit(cache=True)`` and take only float64 arrays and Python scalars, so
each compiles once. The ray casts of the sensors' inner loops and the helpers the three sensor
kernels share (where a sensor sits :func:`_mount`, rotation :func:`_rotate`, culling to a cone
:func:`_cull_to_wedge`, what a surface looks like :func:`_look`, noise and clipping
:func:`_noisy_clipped`, a beam's range reading :func:`_echo_reading`) are inlined into their
callers by Numba (``inline="always"``: measured, the sensor kernels then compile no slower than
with the code written out, and read as fast); the small primitives are compiled once and left
to LLVM, which inlines them as well.

The robot never overlaps a surface because translations are resolved with an exact *continuous*
collision test (:func:`free_run`: how far the disc can move along a direction before it touches
anything, via ray casting against the Minkowski sum of each primitive and the disc), not by
checking a finite set of sub-steps, so no step size can tunnel through a thin wall.

Why one file of more than 650 lines: the sensor kernels and the motion kernels share their
primitives (:func:`_ray_circle`, :func:`_point_segment_distance`), and Numba checks a cached kernel
against its own source file only, so a kernel calling one in another file would go on running the
old code after that file changed. Every kernel called here is defined here, and so are the
parameter layouts (``MP_*``, ``SP_*``, ``IP_*``, ``CP_*``, ``LOOK_*``), which the kernels freeze as
constants when they compile. The one exception is :func:`_wrap`, compiled from
:func:`subsymbolic.angles.wrap_angle` so that the wrap has one owner: after changing that function,
clear the Numba cache (the ``__pycache__`` files of this module).
"""

from __future__ import annotations

import math

import numba
import numpy as np

from subsymbolic.angles import wrap_angle

#: Gap left between the robot and a surface it stops at (metres); keeps floating-point contact out.
SKIN_M = 1e-6
#: Angular sub-step used to watch the front of the robot during a turn (radians).
TURN_SUBSTEP_RAD = math.radians(2.0)

# Layout of the motion-parameter vector handed to :func:`step_kernel`.
MP_FORWARD_M = 0
MP_BACKWARD_M = 1
MP_TURN_RAD = 2
MP_TRANS_FRAC = 3
MP_HEADING_SD_RAD = 4
MP_ROT_FRAC = 5
MP_REFLEX_M = 6
MP_BACK_M = 7
MP_BACK_RAD = 8
MP_LIN_SPEED = 9
MP_ANG_SPEED_RAD = 10
MP_OVERHEAD_S = 11
MP_RADIUS_M = 12
MP_SIZE = 13

# Layout of the sonar-parameter vector handed to :func:`sonar_readings`.
SP_RADIUS_M = 0
SP_MIN_M = 1
SP_MAX_M = 2
SP_COS_MAX_INCIDENCE = 3
SP_NOISE_SD_M = 4
SP_NOISE_FRAC = 5
SP_SIZE = 6

# Layout of the infrared-parameter vector handed to :func:`ir_readings`.
IP_RADIUS_M = 0
IP_MIN_M = 1
IP_MAX_M = 2
IP_NOISE_SD_M = 3
IP_NOISE_FRAC = 4
IP_SCALE = 5
IP_SIZE = 6

# Layout of the camera-parameter vector handed to :func:`camera_readings`.
CP_RADIUS_M = 0
CP_MAX_M = 1
CP_SHADING_M = 2
CP_NOISE_SD = 3
CP_SCALE = 4
CP_SIZE = 5

# Columns of the appearance arrays ``segment_look`` / ``circle_look``.
LOOK_R = 0
LOOK_G = 1
LOOK_B = 2
LOOK_IR = 3
LOOK_SIZE = 4


# --------------------------------------------------------------------------------------------
# Basic primitives
# --------------------------------------------------------------------------------------------


@numba.njit(cache=True)
def _ray_segment(
    ox: float, oy: float, dx: float, dy: float, ax: float, ay: float, bx: float, by: float
) -> float:
    """Distance along the unit ray ``o + t d`` (``t >= 0``) to segment ``ab``; inf if missed."""
    ex = bx - ax
    ey = by - ay
    denom = dx * ey - dy * ex
    if denom == 0.0:
        return np.inf
    wx = ax - ox
    wy = ay - oy
    t = (wx * ey - wy * ex) / denom
    if t < 0.0:
        return np.inf
    u = (wx * dy - wy * dx) / denom
    if u < 0.0 or u > 1.0:
        return np.inf
    return t


@numba.njit(cache=True)
def _ray_circle(
    ox: float, oy: float, dx: float, dy: float, cx: float, cy: float, r: float
) -> float:
    """Distance along the unit ray to the first crossing of a circle from outside; inf if none."""
    px = ox - cx
    py = oy - cy
    b = px * dx + py * dy
    c = px * px + py * py - r * r
    if c <= 0.0 or b >= 0.0:
        return np.inf
    disc = b * b - c
    if disc < 0.0:
        return np.inf
    return -b - math.sqrt(disc)


@numba.njit(cache=True)
def _segment_offset(
    px: float, py: float, ax: float, ay: float, bx: float, by: float
) -> tuple[float, float]:
    """The vector from the point of segment ``ab`` nearest to ``(px, py)`` to that point."""
    ex = bx - ax
    ey = by - ay
    ll = ex * ex + ey * ey
    s = 0.0 if ll == 0.0 else ((px - ax) * ex + (py - ay) * ey) / ll
    if s < 0.0:
        s = 0.0
    elif s > 1.0:
        s = 1.0
    return px - ax - s * ex, py - ay - s * ey


@numba.njit(cache=True)
def _point_segment_distance(
    px: float, py: float, ax: float, ay: float, bx: float, by: float
) -> float:
    vx, vy = _segment_offset(px, py, ax, ay, bx, by)
    return math.hypot(vx, vy)


@numba.njit(cache=True)
def _point_circle_distance(px: float, py: float, cx: float, cy: float, r: float) -> float:
    """Distance from ``(px, py)`` to the circle's surface (negative inside)."""
    return math.hypot(px - cx, py - cy) - r


@numba.njit(cache=True, inline="always")
def _nearest_hit(
    ox: float,
    oy: float,
    dx: float,
    dy: float,
    segments: np.ndarray,
    seg_idx: np.ndarray,
    n_seg: int,
    circles: np.ndarray,
    circ_idx: np.ndarray,
    n_circ: int,
    t_max: float,
) -> tuple[float, float, int, int]:
    """:func:`ray_first_hit` restricted to ``segments[seg_idx[:n_seg]]`` and
    ``circles[circ_idx[:n_circ]]``, and to hits nearer than ``t_max``, also saying what was hit:
    ``(t, cos_incidence, kind, index)`` with kind 0 a segment, 1 a circle, -1 nothing (then
    ``(inf, 0, -1, -1)``)."""
    best = t_max
    best_kind = -1
    best_idx = -1
    for q in range(n_seg):
        i = seg_idx[q]
        # _ray_segment without divisions: t = tn / den, u = un / den, tested on the numerators
        ax = segments[i, 0]
        ay = segments[i, 1]
        ex = segments[i, 2] - ax
        ey = segments[i, 3] - ay
        den = dx * ey - dy * ex
        if den == 0.0:
            continue
        wx = ax - ox
        wy = ay - oy
        tn = wx * ey - wy * ex
        un = wx * dy - wy * dx
        if den < 0.0:
            den = -den
            tn = -tn
            un = -un
        if tn < 0.0 or un < 0.0 or un > den or tn >= best * den:
            continue
        best = tn / den
        best_kind = 0
        best_idx = i
    for q in range(n_circ):
        k = circ_idx[q]
        t = _ray_circle(ox, oy, dx, dy, circles[k, 0], circles[k, 1], circles[k, 2])
        if t < best:
            best = t
            best_kind = 1
            best_idx = k
    if best_kind < 0:
        return np.inf, 0.0, -1, -1
    if best_kind == 0:
        ex = segments[best_idx, 2] - segments[best_idx, 0]
        ey = segments[best_idx, 3] - segments[best_idx, 1]
        cos_inc = abs(dx * ey - dy * ex) / math.hypot(ex, ey)
    else:
        hx = ox + best * dx - circles[best_idx, 0]
        hy = oy + best * dy - circles[best_idx, 1]
        norm = math.hypot(hx, hy)
        cos_inc = 1.0 if norm == 0.0 else abs(dx * hx + dy * hy) / norm
    return best, cos_inc, best_kind, best_idx


@numba.njit(cache=True)
def ray_first_hit(
    ox: float, oy: float, dx: float, dy: float, segments: np.ndarray, circles: np.ndarray
) -> tuple[float, float]:
    """Nearest surface along a unit ray and the cosine of its incidence angle.

    Returns ``(t, cos_incidence)``; ``t`` is inf when the ray meets nothing. The incidence angle is
    the angle between the ray and the surface normal (0 = head on).

    Examples
    --------
    >>> segs = np.array([[1.0, -1.0, 1.0, 1.0]])
    >>> t, c = ray_first_hit(0.0, 0.0, 1.0, 0.0, segs, np.zeros((0, 3)))
    >>> round(t, 6), round(c, 6)
    (1.0, 1.0)
    """
    m = segments.shape[0]
    k = circles.shape[0]
    t, cos_inc, _, _ = _nearest_hit(
        ox, oy, dx, dy, segments, np.arange(m), m, circles, np.arange(k), k, np.inf
    )
    return t, cos_inc


# --------------------------------------------------------------------------------------------
# What the sensor kernels share: mounting, rotation, culling to a cone, looks, noise, clipping
# --------------------------------------------------------------------------------------------


@numba.njit(cache=True, inline="always")
def _rotate(c: float, s: float, x: float, y: float) -> tuple[float, float]:
    """``(x, y)`` turned by the angle whose cosine and sine are ``c`` and ``s``."""
    return c * x - s * y, s * x + c * y


@numba.njit(cache=True, inline="always")
def _cull_to_wedge(
    ox: float,
    oy: float,
    rx: float,
    ry: float,
    lx: float,
    ly: float,
    segments: np.ndarray,
    circles: np.ndarray,
    seg_idx: np.ndarray,
    circ_idx: np.ndarray,
) -> tuple[int, int]:
    """The primitives not wholly outside the wedge at ``(ox, oy)`` between the right edge
    ``(rx, ry)`` and the left edge ``(lx, ly)`` (at most 180 degrees apart).

    Everything seen lies left of the right edge and right of the left edge: a segment with both
    ends on the wrong side of one edge, or a circle wholly there, is left out. Writes the indices
    of the others into ``seg_idx`` and ``circ_idx``; returns how many of each.
    """
    eps = 1e-12
    n_seg = 0
    for s in range(segments.shape[0]):
        px = segments[s, 0] - ox
        py = segments[s, 1] - oy
        qx = segments[s, 2] - ox
        qy = segments[s, 3] - oy
        if rx * py - ry * px < -eps and rx * qy - ry * qx < -eps:
            continue
        if lx * py - ly * px > eps and lx * qy - ly * qx > eps:
            continue
        seg_idx[n_seg] = s
        n_seg += 1
    n_circ = 0
    for c in range(circles.shape[0]):
        px = circles[c, 0] - ox
        py = circles[c, 1] - oy
        rr = circles[c, 2] + eps
        if rx * py - ry * px < -rr or lx * py - ly * px > rr:
            continue
        circ_idx[n_circ] = c
        n_circ += 1
    return n_seg, n_circ


@numba.njit(cache=True, inline="always")
def _mount(
    x: float, y: float, radius: float, ch: float, sh: float, mount_dir: np.ndarray, i: int
) -> tuple[float, float, float, float]:
    """Where sensor ``i`` of a ring sits and points: ``(ca, sa, ox, oy)``, the cosine and sine
    of its bearing ``heading + mount[i]`` (``ch``, ``sh``: of the heading) and its place on the
    body surface of a robot of ``radius`` at ``(x, y)``."""
    ca, sa = _rotate(ch, sh, mount_dir[i, 0], mount_dir[i, 1])
    return ca, sa, x + radius * ca, y + radius * sa


@numba.njit(cache=True, inline="always")
def _look(
    segment_look: np.ndarray, circle_look: np.ndarray, kind: int, idx: int, column: int
) -> float:
    """Column ``column`` (``LOOK_*``) of the appearance of what :func:`_nearest_hit` hit."""
    return segment_look[idx, column] if kind == 0 else circle_look[idx, column]


@numba.njit(cache=True, inline="always")
def _noisy_clipped(
    v: float, z: np.ndarray, i: int, noisy: bool, sd: float, frac: float, lo: float, hi: float
) -> float:
    """``v`` plus Gaussian noise ``z[i] * (sd + frac * v)`` (when ``noisy``), clipped to
    ``[lo, hi]``."""
    if noisy:
        v = v + z[i] * (sd + frac * v)
    if v < lo:
        v = lo
    elif v > hi:
        v = hi
    return v


@numba.njit(cache=True, inline="always")
def _echo_reading(
    best: float, z: np.ndarray, i: int, noisy: bool, sd: float, frac: float, lo: float, hi: float
) -> float:
    """The range reading of a beam whose nearest echo is at ``best`` (``best == hi``, the
    maximum range, when it had none): exactly ``hi`` without an echo, otherwise
    :func:`_noisy_clipped`."""
    if best >= hi:
        return hi
    return _noisy_clipped(best, z, i, noisy, sd, frac, lo, hi)


# --------------------------------------------------------------------------------------------
# Sonars, infrared ring and colour camera
# --------------------------------------------------------------------------------------------


@numba.njit(cache=True)
def sonar_readings(
    x: float,
    y: float,
    heading: float,
    mount_dir: np.ndarray,
    ray_dir: np.ndarray,
    segments: np.ndarray,
    circles: np.ndarray,
    params: np.ndarray,
    z: np.ndarray,
    out: np.ndarray,
) -> None:
    """Fill ``out`` with the sonar ring's readings at pose ``(x, y, heading)``.

    ``mount_dir`` ``(S, 2)`` holds ``cos, sin`` of each transducer's bearing relative to the
    heading, ``ray_dir`` ``(R, 2)`` those of each ray relative to its transducer's axis (sorted by
    angle, spanning at most 180 degrees). Sonar ``i`` sits on the body surface at bearing
    ``heading + mount[i]`` and casts one ray per row of ``ray_dir`` from there. A ray whose first
    surface is met at an incidence steeper than the limit (``cos < params[SP_COS_MAX_INCIDENCE]``)
    returns nothing; the reading is the nearest echo of the cone, measured from the body surface.
    A cone with no echo within ``params[SP_MAX_M]`` reads exactly the maximum range. Echoes get
    Gaussian noise ``z[i] * (sd + frac * range)`` (pass an empty ``z`` for noise-free readings),
    then are clipped to ``[min, max]``.

    Per sonar, primitives lying wholly outside the cone's wedge (the two half-planes bounded by its
    edge rays) are culled before the rays are cast.

    Examples
    --------
    >>> segs = np.array([[1.0, -5.0, 1.0, 5.0]])
    >>> out = np.empty(1)
    >>> p = np.array([0.2, 0.15, 5.0, 0.5, 0.0, 0.0])
    >>> ahead = np.array([[1.0, 0.0]])
    >>> sonar_readings(0.0, 0.0, 0.0, ahead, ahead, segs, np.zeros((0, 3)), p, np.zeros(0), out)
    >>> round(float(out[0]), 6)
    0.8
    """
    radius = params[SP_RADIUS_M]
    rmin = params[SP_MIN_M]
    rmax = params[SP_MAX_M]
    cos_lim = params[SP_COS_MAX_INCIDENCE]
    noisy = z.shape[0] == mount_dir.shape[0]
    n_rays = ray_dir.shape[0]
    seg_idx = np.empty(segments.shape[0], dtype=np.int64)
    circ_idx = np.empty(circles.shape[0], dtype=np.int64)
    ch = math.cos(heading)
    sh = math.sin(heading)
    for i in range(mount_dir.shape[0]):
        ca, sa, ox, oy = _mount(x, y, radius, ch, sh, mount_dir, i)
        # the cone's edges: its first and last ray
        rx, ry = _rotate(ca, sa, ray_dir[0, 0], ray_dir[0, 1])
        lx, ly = _rotate(ca, sa, ray_dir[n_rays - 1, 0], ray_dir[n_rays - 1, 1])
        n_seg, n_circ = _cull_to_wedge(
            ox, oy, rx, ry, lx, ly, segments, circles, seg_idx, circ_idx
        )
        # only echoes nearer than the cone's best so far (at first: the maximum range) matter
        best = rmax
        for j in range(n_rays):
            dx, dy = _rotate(ca, sa, ray_dir[j, 0], ray_dir[j, 1])
            t, cos_inc, _, _ = _nearest_hit(
                ox, oy, dx, dy, segments, seg_idx, n_seg, circles, circ_idx, n_circ, best
            )
            if t < best and cos_inc >= cos_lim:
                best = t
        out[i] = _echo_reading(
            best, z, i, noisy, params[SP_NOISE_SD_M], params[SP_NOISE_FRAC], rmin, rmax
        )


@numba.njit(cache=True)
def ir_readings(
    x: float,
    y: float,
    heading: float,
    mount_dir: np.ndarray,
    ray_dir: np.ndarray,
    segments: np.ndarray,
    circles: np.ndarray,
    segment_look: np.ndarray,
    circle_look: np.ndarray,
    params: np.ndarray,
    z: np.ndarray,
    out: np.ndarray,
) -> None:
    """Fill ``out`` with the infrared ring's readings at pose ``(x, y, heading)``.

    Geometry as in :func:`sonar_readings` (sensor ``i`` on the body surface at bearing
    ``heading + mount[i]``, one ray per row of ``ray_dir``). The sensors measure the *intensity*
    of the returned light, which falls as ``reflectance * cos(incidence) / d**2``, and report the
    distance ``d / sqrt(reflectance * cos(incidence))`` at which the calibration target (a white
    surface, reflectance 1, seen head on) would return it. Each ray stops at the first surface it
    meets; the reading is the smallest apparent distance of the beam. A beam with none within
    ``params[IP_MAX_M]`` (an absorbing surface, reflectance 0, is never seen) reads exactly the
    maximum; otherwise Gaussian noise ``z[i] * (sd + frac * d)`` is added (pass an empty ``z``
    for noise-free readings) and the result clipped to ``[min, max]``. Every reading is then
    multiplied by ``params[IP_SCALE]``.

    Examples
    --------
    >>> segs = np.array([[0.5, -5.0, 0.5, 5.0]])   # 0.3 m ahead of the body surface
    >>> look = np.array([[0.5, 0.5, 0.5, 0.25]])   # reflectance 1/4: appears twice as far
    >>> p = np.array([0.2, 0.05, 0.8, 0.0, 0.0, 1.0])
    >>> ahead = np.array([[1.0, 0.0]])
    >>> out = np.empty(1)
    >>> ir_readings(0.0, 0.0, 0.0, ahead, ahead, segs, np.zeros((0, 3)), look,
    ...             np.zeros((0, 4)), p, np.zeros(0), out)
    >>> round(float(out[0]), 6)
    0.6
    """
    radius = params[IP_RADIUS_M]
    rmin = params[IP_MIN_M]
    rmax = params[IP_MAX_M]
    scale = params[IP_SCALE]
    noisy = z.shape[0] == mount_dir.shape[0]
    n_rays = ray_dir.shape[0]
    m = segments.shape[0]
    kc = circles.shape[0]
    # only primitives within reach of some sensor can return light (apparent distance >= true)
    reach = radius + rmax
    seg_idx = np.empty(m, dtype=np.int64)
    circ_idx = np.empty(kc, dtype=np.int64)
    n_seg = 0
    for s in range(m):
        d = _point_segment_distance(
            x, y, segments[s, 0], segments[s, 1], segments[s, 2], segments[s, 3]
        )
        if d <= reach and segment_look[s, LOOK_IR] > 0.0:
            seg_idx[n_seg] = s
            n_seg += 1
    n_circ = 0
    for c in range(kc):
        d = _point_circle_distance(x, y, circles[c, 0], circles[c, 1], circles[c, 2])
        if d <= reach:
            circ_idx[n_circ] = c
            n_circ += 1
    ch = math.cos(heading)
    sh = math.sin(heading)
    for i in range(mount_dir.shape[0]):
        ca, sa, ox, oy = _mount(x, y, radius, ch, sh, mount_dir, i)
        best = rmax
        for j in range(n_rays):
            dx, dy = _rotate(ca, sa, ray_dir[j, 0], ray_dir[j, 1])
            t, cos_inc, kind, idx = _nearest_hit(
                ox, oy, dx, dy, segments, seg_idx, n_seg, circles, circ_idx, n_circ, best
            )
            if kind < 0:
                continue
            signal = _look(segment_look, circle_look, kind, idx, LOOK_IR) * cos_inc
            if signal <= 0.0:
                continue
            d = t / math.sqrt(signal)
            if d < best:
                best = d
        r = _echo_reading(
            best, z, i, noisy, params[IP_NOISE_SD_M], params[IP_NOISE_FRAC], rmin, rmax
        )
        out[i] = r * scale


@numba.njit(cache=True)
def camera_readings(
    x: float,
    y: float,
    heading: float,
    column_dir: np.ndarray,
    segments: np.ndarray,
    circles: np.ndarray,
    segment_look: np.ndarray,
    circle_look: np.ndarray,
    params: np.ndarray,
    z: np.ndarray,
    out: np.ndarray,
) -> None:
    """Fill ``out`` ``(3 * C,)`` with the colour camera's image row at pose ``(x, y, heading)``.

    The camera sits on the body surface straight ahead; column ``k`` looks along
    ``heading + angle[k]`` (``column_dir`` ``(C, 2)`` holds ``cos, sin`` of each ``angle``) and
    sees the colour of the first surface its ray meets within ``params[CP_MAX_M]``, darkened by
    distance: ``colour * 1 / (1 + d / params[CP_SHADING_M])``. Each channel gets Gaussian noise
    ``z[3k + c] * params[CP_NOISE_SD]`` (an empty ``z``: none), is clipped to ``[0, 1]`` and
    multiplied by ``params[CP_SCALE]``. A column that sees nothing reads exactly 0 (black).
    ``out`` holds ``r, g, b`` of column 0, then of column 1, and so on.

    Examples
    --------
    >>> segs = np.array([[2.2, -5.0, 2.2, 5.0]])
    >>> look = np.array([[1.0, 0.5, 0.0, 1.0]])     # an orange wall 2 m ahead of the camera
    >>> p = np.array([0.2, 10.0, 2.0, 0.0, 1.0])
    >>> out = np.empty(3)
    >>> camera_readings(0.0, 0.0, 0.0, np.array([[1.0, 0.0]]), segs, np.zeros((0, 3)), look,
    ...                 np.zeros((0, 4)), p, np.zeros(0), out)
    >>> out.round(6).tolist()
    [0.5, 0.25, 0.0]
    """
    radius = params[CP_RADIUS_M]
    tmax = params[CP_MAX_M]
    shading = params[CP_SHADING_M]
    sd = params[CP_NOISE_SD]
    scale = params[CP_SCALE]
    n_col = column_dir.shape[0]
    noisy = z.shape[0] == 3 * n_col
    m = segments.shape[0]
    kc = circles.shape[0]
    ch = math.cos(heading)
    sh = math.sin(heading)
    ox = x + radius * ch
    oy = y + radius * sh
    # Cull what lies wholly outside the wedge between the outermost columns (the leftmost is
    # column 0), as the sonar does per cone; only for a field of view of at most 180 degrees.
    seg_idx = np.empty(m, dtype=np.int64)
    circ_idx = np.empty(kc, dtype=np.int64)
    lx, ly = _rotate(ch, sh, column_dir[0, 0], column_dir[0, 1])
    rx, ry = _rotate(ch, sh, column_dir[n_col - 1, 0], column_dir[n_col - 1, 1])
    if rx * ly - ry * lx >= 0.0 and rx * lx + ry * ly > -1.0:
        n_seg, n_circ = _cull_to_wedge(
            ox, oy, rx, ry, lx, ly, segments, circles, seg_idx, circ_idx
        )
    else:
        for s in range(m):
            seg_idx[s] = s
        for c in range(kc):
            circ_idx[c] = c
        n_seg, n_circ = m, kc
    for k in range(n_col):
        dx, dy = _rotate(ch, sh, column_dir[k, 0], column_dir[k, 1])
        t, _, kind, idx = _nearest_hit(
            ox, oy, dx, dy, segments, seg_idx, n_seg, circles, circ_idx, n_circ, tmax
        )
        for c in range(3):
            if kind < 0:
                out[3 * k + c] = 0.0
                continue
            v = _look(segment_look, circle_look, kind, idx, c) / (1.0 + t / shading)
            v = _noisy_clipped(v, z, 3 * k + c, noisy, sd, 0.0, 0.0, 1.0)
            out[3 * k + c] = v * scale


@numba.njit(cache=True)
def suite_readings(
    x: float,
    y: float,
    heading: float,
    sonar_mount: np.ndarray,
    sonar_rays: np.ndarray,
    sonar_params: np.ndarray,
    ir_mount: np.ndarray,
    ir_rays: np.ndarray,
    ir_params: np.ndarray,
    column_dir: np.ndarray,
    camera_params: np.ndarray,
    segments: np.ndarray,
    look_segments: np.ndarray,
    circles: np.ndarray,
    segment_look: np.ndarray,
    circle_look: np.ndarray,
    z: np.ndarray,
    out: np.ndarray,
) -> None:
    """:func:`sonar_readings`, :func:`ir_readings` and :func:`camera_readings` in one call,
    writing ``out`` = sonar, then infrared, then camera readings.

    The sonar casts against ``segments``, the infrared and the camera against
    ``look_segments`` (whose rows ``segment_look`` describes); see :class:`ArenaGeometry`.

    A modality with no sensors (``sonar_mount`` or ``ir_mount`` with zero rows, ``column_dir``
    with zero rows) is left out. ``z`` holds one standard normal per reading, in the same
    layout, or is empty for noise-free readings.

    Examples
    --------
    >>> segs = np.array([[1.0, -5.0, 1.0, 5.0]])
    >>> look = np.array([[1.0, 0.0, 0.0, 1.0]])
    >>> ahead = np.array([[1.0, 0.0]])
    >>> out = np.empty(5)
    >>> suite_readings(0.5, 0.0, 0.0, ahead, ahead, np.array([0.2, 0.15, 5.0, 0.5, 0.0, 0.0]),
    ...                ahead, ahead, np.array([0.2, 0.05, 0.8, 0.0, 0.0, 1.0]),
    ...                ahead, np.array([0.2, 10.0, 0.3, 0.0, 1.0]), segs, segs,
    ...                np.zeros((0, 3)), look, np.zeros((0, 4)), np.zeros(0), out)
    >>> out.round(6).tolist()
    [0.3, 0.3, 0.5, 0.0, 0.0]
    """
    ns = sonar_mount.shape[0]
    ni = ir_mount.shape[0]
    nc = 3 * column_dir.shape[0]
    noisy = z.shape[0] == ns + ni + nc
    if ns > 0:
        sonar_readings(x, y, heading, sonar_mount, sonar_rays, segments, circles, sonar_params,
                       z[:ns] if noisy else z[:0], out[:ns])
    if ni > 0:
        ir_readings(x, y, heading, ir_mount, ir_rays, look_segments, circles, segment_look,
                    circle_look, ir_params, z[ns : ns + ni] if noisy else z[:0],
                    out[ns : ns + ni])
    if nc > 0:
        camera_readings(x, y, heading, column_dir, look_segments, circles, segment_look,
                        circle_look, camera_params, z[ns + ni :] if noisy else z[:0],
                        out[ns + ni :])


# --------------------------------------------------------------------------------------------
# Clearance, containment, free run
# --------------------------------------------------------------------------------------------


@numba.njit(cache=True)
def clearance(x: float, y: float, segments: np.ndarray, circles: np.ndarray) -> float:
    """Distance from ``(x, y)`` to the nearest surface (negative inside a circle); inf if none.

    Examples
    --------
    >>> segs = np.array([[1.0, -1.0, 1.0, 1.0]])
    >>> round(clearance(0.0, 0.0, segs, np.array([[-2.0, 0.0, 0.5]])), 6)
    1.0
    """
    best = np.inf
    for i in range(segments.shape[0]):
        d = _point_segment_distance(
            x, y, segments[i, 0], segments[i, 1], segments[i, 2], segments[i, 3]
        )
        if d < best:
            best = d
    for k in range(circles.shape[0]):
        d = _point_circle_distance(x, y, circles[k, 0], circles[k, 1], circles[k, 2])
        if d < best:
            best = d
    return best


@numba.njit(cache=True)
def point_in_polygon(x: float, y: float, poly: np.ndarray) -> bool:
    """Even-odd test: is ``(x, y)`` inside the polygon ``poly`` ``(P, 2)`` (open vertex list)?

    Examples
    --------
    >>> sq = np.array([[0.0, 0.0], [1.0, 0.0], [1.0, 1.0], [0.0, 1.0]])
    >>> bool(point_in_polygon(0.5, 0.5, sq)), bool(point_in_polygon(1.5, 0.5, sq))
    (True, False)
    """
    inside = False
    n = poly.shape[0]
    j = n - 1
    for i in range(n):
        xi = poly[i, 0]
        yi = poly[i, 1]
        xj = poly[j, 0]
        yj = poly[j, 1]
        if (yi > y) != (yj > y):
            xc = xi + (y - yi) * (xj - xi) / (yj - yi)
            if x < xc:
                inside = not inside
        j = i
    return inside


@numba.njit(cache=True)
def inside_solid(
    x: float, y: float, poly_xy: np.ndarray, poly_start: np.ndarray, circles: np.ndarray
) -> bool:
    """Whether ``(x, y)`` lies inside a polygon object or a circle object.

    Examples
    --------
    >>> sq = np.array([[0.0, 0.0], [1.0, 0.0], [1.0, 1.0], [0.0, 1.0]])
    >>> bool(inside_solid(0.5, 0.5, sq, np.array([0, 4]), np.zeros((0, 3))))
    True
    """
    for k in range(circles.shape[0]):
        if math.hypot(x - circles[k, 0], y - circles[k, 1]) < circles[k, 2]:
            return True
    for j in range(poly_start.shape[0] - 1):
        if point_in_polygon(x, y, poly_xy[poly_start[j] : poly_start[j + 1]]):
            return True
    return False


@numba.njit(cache=True)
def signed_clearance(
    x: float,
    y: float,
    segments: np.ndarray,
    circles: np.ndarray,
    poly_xy: np.ndarray,
    poly_start: np.ndarray,
) -> float:
    """:func:`clearance`, negated when the point lies inside a solid object.

    Examples
    --------
    >>> sq = np.array([[0.0, 0.0], [1.0, 0.0], [1.0, 1.0], [0.0, 1.0]])
    >>> segs = np.array([[0.0, 0.0, 1.0, 0.0], [1.0, 0.0, 1.0, 1.0],
    ...                  [1.0, 1.0, 0.0, 1.0], [0.0, 1.0, 0.0, 0.0]])
    >>> round(signed_clearance(0.5, 0.25, segs, np.zeros((0, 3)), sq, np.array([0, 4])), 6)
    -0.25
    """
    c = clearance(x, y, segments, circles)
    if c > 0.0 and inside_solid(x, y, poly_xy, poly_start, circles):
        return -c
    return c


@numba.njit(cache=True)
def free_run(
    x: float,
    y: float,
    dx: float,
    dy: float,
    radius: float,
    segments: np.ndarray,
    circles: np.ndarray,
) -> float:
    """How far a disc of ``radius`` at ``(x, y)`` can move along unit ``(dx, dy)`` before touching.

    Exact continuous collision test: a ray from the centre against the Minkowski sum of every
    primitive with the disc (a capsule per segment, a grown circle per circle). If the disc already
    touches a primitive (within floating point), motion towards it returns 0 and motion away from
    it is not limited by it. Returns inf when nothing is in the way.

    Examples
    --------
    >>> segs = np.array([[1.0, -1.0, 1.0, 1.0]])
    >>> round(free_run(0.0, 0.0, 1.0, 0.0, 0.2, segs, np.zeros((0, 3))), 6)
    0.8
    """
    best = np.inf
    for i in range(segments.shape[0]):
        ax = segments[i, 0]
        ay = segments[i, 1]
        bx = segments[i, 2]
        by = segments[i, 3]
        # from the closest point of the segment to the centre
        vx, vy = _segment_offset(x, y, ax, ay, bx, by)
        dist = math.hypot(vx, vy)
        if dist <= radius:
            # in contact: blocked only when moving towards the segment
            if vx * dx + vy * dy < 0.0:
                return 0.0
            continue
        if dist - radius >= best:
            continue  # cannot be nearer than what we have
        t = np.inf
        ex = bx - ax
        ey = by - ay
        ll = ex * ex + ey * ey
        if ll > 0.0:
            inv = 1.0 / math.sqrt(ll)
            nx = -ey * inv * radius
            ny = ex * inv * radius
            t1 = _ray_segment(x, y, dx, dy, ax + nx, ay + ny, bx + nx, by + ny)
            t2 = _ray_segment(x, y, dx, dy, ax - nx, ay - ny, bx - nx, by - ny)
            t = min(t1, t2)
        t3 = _ray_circle(x, y, dx, dy, ax, ay, radius)
        t4 = _ray_circle(x, y, dx, dy, bx, by, radius)
        t = min(t, t3, t4)
        if t < best:
            best = t
    for k in range(circles.shape[0]):
        cx = circles[k, 0]
        cy = circles[k, 1]
        rr = circles[k, 2] + radius
        vx = x - cx
        vy = y - cy
        if math.hypot(vx, vy) <= rr:
            if vx * dx + vy * dy < 0.0:
                return 0.0
            continue
        t = _ray_circle(x, y, dx, dy, cx, cy, rr)
        if t < best:
            best = t
    return best


# --------------------------------------------------------------------------------------------
# Batches (rejection sampling of poses)
# --------------------------------------------------------------------------------------------


@numba.njit(cache=True)
def candidate_mask(
    xs: np.ndarray,
    ys: np.ndarray,
    radius: float,
    min_dist: float,
    max_dist: float,
    region: np.ndarray,
    segments: np.ndarray,
    circles: np.ndarray,
    poly_xy: np.ndarray,
    poly_start: np.ndarray,
    out: np.ndarray,
) -> None:
    """``out[i]``: point ``i`` is inside ``region``, the disc fits, and its clearance is in range.

    Examples
    --------
    >>> sq = np.array([[0.0, 0.0], [4.0, 0.0], [4.0, 4.0], [0.0, 4.0]])
    >>> segs = np.array([[0.0, 0.0, 4.0, 0.0]])
    >>> out = np.zeros(2, dtype=np.bool_)
    >>> candidate_mask(np.array([1.0, 1.0]), np.array([0.5, 3.0]), 0.2, 0.0, 1.0, sq, segs,
    ...                np.zeros((0, 3)), np.zeros((0, 2)), np.zeros(1, dtype=np.int64), out)
    >>> out.tolist()
    [True, False]
    """
    for i in range(xs.shape[0]):
        x = xs[i]
        y = ys[i]
        ok = point_in_polygon(x, y, region)
        if ok:
            c = clearance(x, y, segments, circles)
            ok = c >= radius and c >= min_dist and c <= max_dist
            if ok:
                ok = not inside_solid(x, y, poly_xy, poly_start, circles)
        out[i] = ok


# --------------------------------------------------------------------------------------------
# One action
# --------------------------------------------------------------------------------------------


#: :func:`subsymbolic.angles.wrap_angle`, compiled for the kernels (the same operations).
_wrap = numba.njit(cache=True)(wrap_angle)


@numba.njit(cache=True)
def _take_rows(a: np.ndarray, idx: np.ndarray, n: int) -> np.ndarray:
    """The rows ``a[idx[:n]]`` as a new array."""
    out = np.empty((n, a.shape[1]))
    # element by element: a row slice assignment would compile NumPy's shape-mismatch error
    # message (string formatting), which costs more compile time than the rest of the kernel
    for j in range(n):
        for c in range(a.shape[1]):
            out[j, c] = a[idx[j], c]
    return out


@numba.njit(cache=True)
def _near_primitives(
    x: float, y: float, dist: float, segments: np.ndarray, circles: np.ndarray
) -> tuple[np.ndarray, np.ndarray]:
    """The segments and circles closer than ``dist`` to ``(x, y)``, as new arrays."""
    seg_idx = np.empty(segments.shape[0], dtype=np.int64)
    n_s = 0
    for i in range(segments.shape[0]):
        d = _point_segment_distance(
            x, y, segments[i, 0], segments[i, 1], segments[i, 2], segments[i, 3]
        )
        if d < dist:
            seg_idx[n_s] = i
            n_s += 1
    circ_idx = np.empty(circles.shape[0], dtype=np.int64)
    n_c = 0
    for k in range(circles.shape[0]):
        if _point_circle_distance(x, y, circles[k, 0], circles[k, 1], circles[k, 2]) < dist:
            circ_idx[n_c] = k
            n_c += 1
    return _take_rows(segments, seg_idx, n_s), _take_rows(circles, circ_idx, n_c)


@numba.njit(cache=True)
def step_kernel(
    x: float,
    y: float,
    heading: float,
    action: int,
    z: np.ndarray,
    mp: np.ndarray,
    segments: np.ndarray,
    circles: np.ndarray,
    poly_xy: np.ndarray,
    poly_start: np.ndarray,
) -> tuple[float, float, float, float, bool]:
    """Execute one primitive action; returns ``(x, y, heading, duration_s, reflex)``.

    ``z`` holds three standard normal draws (amount, heading drift, reflex reversal) and ``mp`` the
    motion parameters (``MP_*`` layout). ``action``: 0 forward, 1 backward, 2 left, 3 right.

    *Translation*: the robot moves straight along ``heading + drift / 2`` (backwards: plus pi) by
    the noisy distance ``L``, ending with heading ``heading + drift * travelled / L``. If the free
    run ahead (:func:`free_run`) would fall below the reflex distance, it stops where the free run
    equals the reflex distance (at once if it already is below) and reverses by the noisy reflex
    distance, limited so that it never touches anything behind.

    *Rotation*: a disc turning in place cannot collide; the robot watches its front during the turn
    in sub-steps of :data:`TURN_SUBSTEP_RAD` and, if the front free run falls below the reflex
    distance while decreasing, stops and turns back by the noisy reflex angle.

    Duration: distance (or angle) actually covered over the speed, plus the per-step overhead.

    Examples
    --------
    >>> segs = np.array([[10.0, -10.0, 10.0, 10.0]])
    >>> mp = np.zeros(MP_SIZE)
    >>> mp[MP_FORWARD_M] = 0.5; mp[MP_LIN_SPEED] = 0.25; mp[MP_RADIUS_M] = 0.2
    >>> mp[MP_ANG_SPEED_RAD] = 1.0; mp[MP_REFLEX_M] = 0.2
    >>> x, y, h, dt, reflex = step_kernel(0.0, 0.0, 0.0, 0, np.zeros(3), mp, segs,
    ...                                   np.zeros((0, 3)), np.zeros((0, 2)),
    ...                                   np.zeros(1, dtype=np.int64))
    >>> round(x, 6), round(dt, 6), reflex
    (0.5, 2.0, False)
    """
    radius = mp[MP_RADIUS_M]
    reflex_m = mp[MP_REFLEX_M]
    reflex = False
    if action == 0 or action == 1:
        base = mp[MP_FORWARD_M] if action == 0 else mp[MP_BACKWARD_M]
        length = base * max(0.0, 1.0 + mp[MP_TRANS_FRAC] * z[0])
        drift = mp[MP_HEADING_SD_RAD] * z[1]
        phi = heading + 0.5 * drift
        if action == 1:
            phi += math.pi
        dx = math.cos(phi)
        dy = math.sin(phi)
        run = free_run(x, y, dx, dy, radius, segments, circles)
        if run - length >= reflex_m:
            travel = length
        else:
            reflex = True
            travel = min(length, max(0.0, run - reflex_m))
        travel = min(travel, max(0.0, run - SKIN_M))
        x1 = x + travel * dx
        y1 = y + travel * dy
        back = 0.0
        if reflex:
            back = mp[MP_BACK_M] * max(0.0, 1.0 + mp[MP_TRANS_FRAC] * z[2])
            run_back = free_run(x1, y1, -dx, -dy, radius, segments, circles)
            back = min(back, max(0.0, run_back - SKIN_M))
            x1 = x1 - back * dx
            y1 = y1 - back * dy
        # defensive: never accept a pose where the disc overlaps a surface
        c = clearance(x1, y1, segments, circles)
        if c < radius - 1e-9 or inside_solid(x1, y1, poly_xy, poly_start, circles):
            x1 = x
            y1 = y
            travel = 0.0
            back = 0.0
        h1 = heading + (drift * travel / length if length > 0.0 else 0.0)
        duration = (travel + back) / mp[MP_LIN_SPEED] + mp[MP_OVERHEAD_S]
        return x1, y1, _wrap(h1), duration, reflex
    sign = 1.0 if action == 2 else -1.0
    angle = mp[MP_TURN_RAD] * max(0.0, 1.0 + mp[MP_ROT_FRAC] * z[0])
    turned = angle
    back = 0.0
    # the front free run is at least the clearance minus the radius, so only a robot that is
    # already close to something can trigger the reflex while turning
    if clearance(x, y, segments, circles) - radius < reflex_m and angle > 0.0:
        # Only primitives within radius + reflex of the centre can make the front free run drop
        # below the reflex distance; farther ones give free runs >= reflex and so cannot change
        # the decision "f < reflex and f < previous f". Watch the turn against those alone.
        near = radius + reflex_m + 1e-9
        near_segs, near_circles = _near_primitives(x, y, near, segments, circles)
        n = max(1, math.ceil(angle / TURN_SUBSTEP_RAD))
        prev = free_run(x, y, math.cos(heading), math.sin(heading), radius, near_segs,
                        near_circles)
        for k in range(1, n + 1):
            a = heading + sign * angle * k / n
            f = free_run(x, y, math.cos(a), math.sin(a), radius, near_segs, near_circles)
            if f < reflex_m and f < prev:
                reflex = True
                turned = angle * k / n
                break
            prev = f
    h1 = heading + sign * turned
    if reflex:
        back = mp[MP_BACK_RAD] * max(0.0, 1.0 + mp[MP_ROT_FRAC] * z[2])
        h1 -= sign * back
    duration = (turned + back) / mp[MP_ANG_SPEED_RAD] + mp[MP_OVERHEAD_S]
    return x, y, _wrap(h1), duration, reflex


@numba.njit(cache=True)
def step_pose(
    pose: np.ndarray,
    action: int,
    z: np.ndarray,
    mp: np.ndarray,
    segments: np.ndarray,
    circles: np.ndarray,
    poly_xy: np.ndarray,
    poly_start: np.ndarray,
    out: np.ndarray,
) -> tuple[float, bool]:
    """:func:`step_kernel` on a pose array: writes the new pose into ``out`` ``(3,)`` and returns
    ``(duration_s, reflex)``.

    Examples
    --------
    >>> segs = np.array([[10.0, -10.0, 10.0, 10.0]])
    >>> mp = np.zeros(MP_SIZE)
    >>> mp[MP_FORWARD_M] = 0.5; mp[MP_LIN_SPEED] = 0.25; mp[MP_RADIUS_M] = 0.2
    >>> mp[MP_ANG_SPEED_RAD] = 1.0; mp[MP_REFLEX_M] = 0.2
    >>> out = np.empty(3)
    >>> dt, reflex = step_pose(np.zeros(3), 0, np.zeros(3), mp, segs, np.zeros((0, 3)),
    ...                        np.zeros((0, 2)), np.zeros(1, dtype=np.int64), out)
    >>> out.round(6).tolist(), round(dt, 6), reflex
    ([0.5, 0.0, 0.0], 2.0, False)
    """
    x, y, h, duration, reflex = step_kernel(
        pose[0], pose[1], pose[2], action, z, mp, segments, circles, poly_xy, poly_start
    )
    out[0] = x
    out[1] = y
    out[2] = h
    return duration, reflex
