"""A robot's ROS bag as perception-action-perception triples (``docs/dataset-format.md``).

Reads ROS 1 ``.bag`` files and ROS 2 bags (a directory with ``metadata.yaml`` and ``.db3`` or
``.mcap`` files, or such a file itself) with the pure-Python ``rosbags`` library (``pip install
'subsymbolic[ros]'``); no ROS installation is needed. :func:`read_bag` returns the arrays and
metadata of an :class:`~subsymbolic.experience.Experience` plus a :class:`BagSummary` of what was
kept and what was dropped, and why.

The conventions (stated, never guessed silently):

* **Times** are the messages' header stamps (``geometry_msgs/Twist`` has none: its bag time).
  A stamp earlier than the one before it on the same topic is a *clock jump* and refuses the
  bag; a gap longer than ``max_gap_s`` between perceptions starts a new episode (a reset).
* **Perceptions** are taken at the scan's messages (``--scan-topic``) or at the first range
  topic's (``--range-topics``), each range topic contributing its latest reading no older than
  ``max_age_s``. A ``LaserScan`` is reduced to ``sectors`` ranges: sector ``k`` is centred on
  ``k * 360 / sectors`` degrees counter-clockwise from straight ahead (the sonar ring's layout)
  and holds the **minimum** of its valid beams (``range_min <= r <= range_max``); a sector
  without one reads ``range_max`` (no echo). A ``Range`` reading that is not finite or above its
  ``max_range`` reads ``max_range``, one below ``min_range`` reads ``min_range``.
* **Steps**: starting from a perception, the next perception is the first at which the
  odometry has moved at least ``step_m`` metres or turned at least ``step_deg`` degrees (by
  default 0.4 m and 30 degrees: 80 % and 75 % of the paper's 0.5 m and 40 degree actions, so one
  of the paper's actions makes one step).
* **Actions** from the odometry delta in the robot's frame at the step's start: ``forward`` /
  ``backward`` when it moved ``>= step_m`` along its heading and turned ``< step_deg``;
  ``left`` / ``right`` when it turned ``>= step_deg`` and moved ``< step_m``. With ``cmd_topic``
  the commands decide instead: each ``Twist`` in effect from its time to the next is ``forward``
  for ``linear.x >= cmd_v`` m/s with ``|angular.z| < cmd_w`` rad/s, ``left`` for ``angular.z >=
  cmd_w`` with ``|linear.x| < cmd_v``, and so on, and the step takes the class in effect for at
  least 75 % of its time. A step that is neither (an arc, sideways motion, no or mixed command) is
  **dropped** and counted by reason; the next triple is then marked as following a reset, since
  no triple spans the gap.
* **Poses** are the odometry's (its frame, ``pose_frame`` in the metadata), not a world frame.
"""

from __future__ import annotations

import math
from collections import Counter
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import numpy as np

from subsymbolic._version import __version__
from subsymbolic.actions import ACTION_NAMES
from subsymbolic.angles import wrap_angle
from subsymbolic.errors import InputError

__all__ = ["BagOptions", "BagSummary", "read_bag"]

_RANGE = "sensor_msgs/msg/Range"
_SCAN = "sensor_msgs/msg/LaserScan"
_ODOM = "nav_msgs/msg/Odometry"
_TWIST = ("geometry_msgs/msg/Twist", "geometry_msgs/msg/TwistStamped")
_INSTALL = "pip install 'subsymbolic[ros]'"


@dataclass(frozen=True)
class BagOptions:
    """What to read and the stated thresholds (see the module docstring)."""

    odom_topic: str
    range_topics: tuple[str, ...] = ()
    scan_topic: str | None = None
    sectors: int = 16
    cmd_topic: str | None = None
    step_m: float = 0.4
    step_deg: float = 30.0
    cmd_v: float = 0.02
    cmd_w: float = 0.05
    max_age_s: float = 0.5
    max_gap_s: float = 2.0

    def __post_init__(self) -> None:
        if bool(self.range_topics) == (self.scan_topic is not None):
            raise InputError("give --range-topics or --scan-topic (one of them)",
                             "--range-topics")
        if self.scan_topic is not None and not 1 <= self.sectors <= 360:
            raise InputError(f"must be 1..360, got {self.sectors}", "--sectors")
        for name in ("step_m", "step_deg", "cmd_v", "cmd_w", "max_age_s", "max_gap_s"):
            value = getattr(self, name)
            if not (math.isfinite(value) and value > 0):
                raise InputError(f"must be a positive number, got {value}",
                                 "--" + name.replace("_", "-"))


@dataclass
class BagSummary:
    """What the import made: kept triples, dropped steps by reason, clipped readings."""

    triples: int = 0
    dropped: Counter[str] = field(default_factory=Counter)
    skipped: Counter[str] = field(default_factory=Counter)
    clipped: int = 0
    episodes: int = 0
    seconds: float = 0.0
    messages: dict[str, int] = field(default_factory=dict)

    def lines(self) -> list[str]:
        """Readable lines for the command line."""
        out = [f"read {', '.join(f'{n} {t}' for t, n in self.messages.items())} messages "
               f"over {self.seconds:.1f} s"]
        if self.skipped:
            parts = ", ".join(f"{n} {why}" for why, n in sorted(self.skipped.items()))
            out.append(f"skipped {sum(self.skipped.values())} perceptions: {parts}")
        if self.dropped:
            parts = ", ".join(f"{n} {why}" for why, n in sorted(self.dropped.items()))
            out.append(f"dropped {sum(self.dropped.values())} steps that are none of the four "
                       f"actions: {parts}")
        out.append(f"readings set to a sensor's limit: {self.clipped}; episodes: {self.episodes}")
        return out


@dataclass
class _Stream:
    times: np.ndarray
    values: list[Any]


def _stamp(msg: Any, logtime: int) -> float:
    header = getattr(msg, "header", None)
    if header is None:
        return logtime * 1e-9
    return float(header.stamp.sec) + float(header.stamp.nanosec) * 1e-9


def _open(path: Path) -> Any:
    try:
        from rosbags.highlevel import AnyReader
    except ImportError:
        raise InputError(f"reading ROS bags needs the rosbags package: {_INSTALL}") from None
    if not path.exists():
        raise InputError("no such bag (a ROS 1 .bag file or a ROS 2 bag directory)", path)
    target = path
    if path.is_file() and path.suffix in (".db3", ".mcap") and (path.parent /
                                                                 "metadata.yaml").exists():
        target = path.parent
    return AnyReader([target])


def _read(path: Path, opts: BagOptions) -> tuple[dict[str, _Stream], dict[str, int], str]:
    wanted: dict[str, tuple[str, ...]] = {opts.odom_topic: (_ODOM,)}
    for topic in opts.range_topics:
        wanted[topic] = (_RANGE,)
    if opts.scan_topic is not None:
        wanted[opts.scan_topic] = (_SCAN,)
    if opts.cmd_topic is not None:
        wanted[opts.cmd_topic] = _TWIST
    try:
        reader = _open(path)
        reader.open()
    except InputError:
        raise
    except Exception as e:  # rosbags' own errors: not a bag, a broken index, unknown storage
        raise InputError(f"cannot read the bag: {str(e).splitlines()[0] if str(e) else e!r}",
                         path) from None
    try:
        present = {c.topic: c.msgtype for c in reader.connections}
        for topic, types in wanted.items():
            if topic not in present:
                have = ", ".join(sorted(present)) or "none"
                raise InputError(f"the bag has no topic {topic} (its topics: {have})", path)
            if present[topic] not in types:
                raise InputError(f"topic {topic} holds {present[topic]}, not "
                                 f"{' or '.join(types)}", path)
        streams: dict[str, _Stream] = {t: _Stream(np.empty(0), []) for t in wanted}
        times: dict[str, list[float]] = {t: [] for t in wanted}
        conns = [c for c in reader.connections if c.topic in wanted]
        for conn, logtime, raw in reader.messages(connections=conns):
            try:
                msg = reader.deserialize(raw, conn.msgtype)
            except Exception:
                raise InputError(f"a message on {conn.topic} cannot be decoded as "
                                 f"{conn.msgtype}", path) from None
            t = _stamp(msg, logtime)
            seen = times[conn.topic]
            if seen and t < seen[-1]:
                raise InputError(
                    f"the clock jumps back {seen[-1] - t:.3f} s on {conn.topic} at its message "
                    f"{len(seen) + 1} (a restarted clock or merged recordings?)", path)
            seen.append(t)
            streams[conn.topic].values.append(msg)
        kind = "ROS 1" if path.suffix == ".bag" else "ROS 2"
    finally:
        reader.close()
    for topic, stream in streams.items():
        stream.times = np.asarray(times[topic], dtype=np.float64)
        if topic != opts.cmd_topic and not stream.values:
            raise InputError(f"topic {topic} has no messages", path)
    return streams, {t: len(s.values) for t, s in streams.items()}, kind


def _yaw(q: Any) -> float:
    return math.atan2(2.0 * (q.w * q.z + q.x * q.y), 1.0 - 2.0 * (q.y * q.y + q.z * q.z))


def _sectors(scan: Any, n: int) -> tuple[np.ndarray, int]:
    """Minimum valid range per sector (``range_max`` where a sector has none), and how many
    sectors had none."""
    r = np.asarray(scan.ranges, dtype=np.float64)
    angles = scan.angle_min + scan.angle_increment * np.arange(r.size)
    valid = np.isfinite(r) & (r >= scan.range_min) & (r <= scan.range_max)
    width = 2 * math.pi / n
    sector = np.floor(np.mod(angles + width / 2, 2 * math.pi) / width).astype(np.int64) % n
    out = np.full(n, float(scan.range_max))
    np.minimum.at(out, sector[valid], r[valid])
    empty = n - np.unique(sector[valid]).size
    return out, int(empty)


def _range_value(msg: Any) -> tuple[float, bool]:
    r, lo, hi = float(msg.range), float(msg.min_range), float(msg.max_range)
    if not math.isfinite(r) or r > hi:
        return hi, True
    if r < lo:
        return lo, True
    return r, False


def _latest(stream: _Stream, t: float, max_age: float) -> Any | None:
    i = int(np.searchsorted(stream.times, t, side="right")) - 1
    if i < 0 or t - stream.times[i] > max_age:
        return None
    return stream.values[i]


def _action_of(
    forward: float, turn: float, moved: bool, turned: bool, both: str, neither: str
) -> int | str:
    """The action id of a motion (or a command) along ``forward`` and round ``turn``: 0
    forward, 1 backward (by the sign of ``forward``), 2 left, 3 right (by the sign of ``turn``);
    ``moved`` and ``turned`` say which part is large enough. With both or neither it is no
    action, and the reason ``both`` or ``neither`` comes back instead."""
    if moved and turned:
        return both
    if moved:
        return 0 if forward > 0 else 1
    if turned:
        return 2 if turn > 0 else 3
    return neither


def _classify(delta: tuple[float, float, float], opts: BagOptions) -> int | str:
    fwd, lat, turn = delta
    moved, turned = abs(fwd) >= opts.step_m, abs(math.degrees(turn)) >= opts.step_deg
    if abs(lat) > abs(fwd) and math.hypot(fwd, lat) >= opts.step_m:
        return "sideways motion"
    return _action_of(fwd, turn, moved, turned, "arcs (moved and turned)", "too little motion")


def _command_class(cmd: Any, opts: BagOptions) -> int | str:
    twist = getattr(cmd, "twist", cmd)
    v, w = float(twist.linear.x), float(twist.angular.z)
    return _action_of(v, w, abs(v) >= opts.cmd_v, abs(w) >= opts.cmd_w,
                      "mixed commands (moved and turned)", "commanded standstill")


def _classify_cmd(stream: _Stream, t0: float, t1: float, opts: BagOptions) -> int | str:
    """The class of the commands in effect for at least 75 % of ``[t0, t1]`` (each command in
    effect from its time to the next one's)."""
    lo = max(int(np.searchsorted(stream.times, t0, side="right")) - 1, 0)
    hi = int(np.searchsorted(stream.times, t1, side="left"))
    if hi <= lo or stream.times[lo] > t1:
        return "no command"
    share: dict[int | str, float] = {}
    for k in range(lo, hi):
        start = max(float(stream.times[k]), t0)
        end = min(float(stream.times[k + 1]) if k + 1 < len(stream.times) else t1, t1)
        if end > start:
            kind = _command_class(stream.values[k], opts)
            share[kind] = share.get(kind, 0.0) + end - start
    if not share:
        return "no command"
    best = max(share, key=share.__getitem__)
    if share[best] < 0.75 * (t1 - t0):
        return "commands changing within the step"
    return best


def read_bag(path: str | Path, opts: BagOptions) -> tuple[dict[str, np.ndarray], dict[str, Any],
                                                         BagSummary]:
    """Read a bag into the arrays and metadata of an :class:`Experience` (module docstring).

    Raises
    ------
    InputError
        One line naming the bag: not a bag, a missing topic, a topic of another message type,
        a clock jump, no triple left.
    """
    p = Path(path)
    streams, counts, kind = _read(p, opts)
    summary = BagSummary(messages=counts)
    odom = streams[opts.odom_topic]
    if opts.scan_topic is not None:
        instants = streams[opts.scan_topic].times
    else:
        instants = streams[opts.range_topics[0]].times
    percepts: list[tuple[float, np.ndarray, np.ndarray]] = []  # time, ranges, pose
    for t in instants:
        pose_msg = _latest(odom, float(t), opts.max_age_s)
        if pose_msg is None:
            summary.skipped["without odometry within max_age_s"] += 1
            continue
        if opts.scan_topic is not None:
            scan = _latest(streams[opts.scan_topic], float(t), 0.0)
            ranges, empty = _sectors(scan, opts.sectors)
            summary.clipped += empty
        else:
            values = []
            for topic in opts.range_topics:
                msg = _latest(streams[topic], float(t), opts.max_age_s)
                if msg is None:
                    break
                value, clipped = _range_value(msg)
                values.append(value)
                summary.clipped += int(clipped)
            if len(values) < len(opts.range_topics):
                summary.skipped["missing a range topic's reading within max_age_s"] += 1
                continue
            ranges = np.asarray(values)
        pp = pose_msg.pose.pose
        pose = np.array([pp.position.x, pp.position.y, _yaw(pp.orientation)])
        percepts.append((float(t), ranges, pose))
    if not percepts:
        raise InputError("no perception has odometry within "
                         f"{opts.max_age_s} s: no triple can be made", p)
    rows: dict[str, list[Any]] = {k: [] for k in ("before", "action", "after", "pose_before",
                                                  "pose_after", "reset", "duration_s")}
    broken = False
    i = n_kept = 0
    while i < len(percepts) - 1:
        t0, r0, q0 = percepts[i]
        j = i + 1
        while j < len(percepts):
            tj, _, qj = percepts[j]
            if tj - percepts[j - 1][0] > opts.max_gap_s:
                break
            d = qj[:2] - q0[:2]
            turn = wrap_angle(float(qj[2] - q0[2]))
            if math.hypot(*d) >= opts.step_m or abs(math.degrees(turn)) >= opts.step_deg:
                break
            j += 1
        if j >= len(percepts):
            break
        tj, rj, qj = percepts[j]
        if tj - percepts[j - 1][0] > opts.max_gap_s:  # a recording gap: a new episode
            summary.dropped["steps across a gap longer than max_gap_s"] += 1
            broken, i = True, j
            continue
        c, s = math.cos(q0[2]), math.sin(q0[2])
        dx, dy = qj[0] - q0[0], qj[1] - q0[1]
        delta = (c * dx + s * dy, -s * dx + c * dy, wrap_angle(float(qj[2] - q0[2])))
        if opts.cmd_topic is not None:
            action = _classify_cmd(streams[opts.cmd_topic], t0, tj, opts)
        else:
            action = _classify(delta, opts)
        if isinstance(action, str):
            summary.dropped[action] += 1
            broken, i = True, j
            continue
        rows["before"].append(r0)
        rows["after"].append(rj)
        rows["action"].append(action)
        rows["pose_before"].append(q0)
        rows["pose_after"].append(qj)
        rows["reset"].append(broken and n_kept > 0)  # the first triple is never a reset
        n_kept += 1
        rows["duration_s"].append(tj - t0)
        broken, i = False, j
    n = len(rows["action"])
    if n == 0:
        raise InputError("no step of the bag is one of the four actions "
                         f"({', '.join(ACTION_NAMES)}); see --step-m and --step-deg", p)
    arrays = {
        "before": np.vstack(rows["before"]), "after": np.vstack(rows["after"]),
        "action": np.asarray(rows["action"], dtype=np.int8),
        "pose_before": np.vstack(rows["pose_before"]), "pose_after": np.vstack(rows["pose_after"]),
        "reset": np.asarray(rows["reset"], dtype=bool),
        "duration_s": np.asarray(rows["duration_s"], dtype=np.float64),
    }
    summary.triples = n
    summary.episodes = 1 + int(arrays["reset"].sum())
    summary.seconds = float(percepts[-1][0] - percepts[0][0])
    sensor = {"scan": opts.scan_topic, "sectors": opts.sectors,
              "reduction": "minimum valid range per sector, range_max where none"} \
        if opts.scan_topic is not None else {"range_topics": list(opts.range_topics)}
    metadata = {
        "source": "rosbag",
        "bag": p.name,
        "bag_kind": kind,
        "arena": None,
        "robot": None,
        **sensor,
        "odom_topic": opts.odom_topic,
        "cmd_topic": opts.cmd_topic,
        "pose_frame": str(odom.values[0].header.frame_id or "odom"),
        "actions_from": "commanded velocity" if opts.cmd_topic else "odometry",
        "thresholds": {"step_m": opts.step_m, "step_deg": opts.step_deg, "cmd_v": opts.cmd_v,
                       "cmd_w": opts.cmd_w, "max_age_s": opts.max_age_s,
                       "max_gap_s": opts.max_gap_s},
        "dropped_steps": dict(sorted(summary.dropped.items())),
        "skipped_perceptions": dict(sorted(summary.skipped.items())),
        "clipped_readings": summary.clipped,
        "poses_known": True,
        "episodes": summary.episodes,
        "resets": int(arrays["reset"].sum()),
        "steps": n,
        "version": __version__,
    }
    return arrays, metadata, summary
