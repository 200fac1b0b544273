"""Small ROS bags written with rosbags' own writers: a robot in a 4 x 4 m square room.

The robot executes discrete actions (forward 0.5 m in 2 s, turns of 40 degrees in 1.5 s); its
16 ranges (ray to the room's walls, sonar 0 ahead, counter-clockwise) are published at 5 Hz as
``sensor_msgs/Range`` topics ``/sonar0`` .. ``/sonar15`` and as one ``sensor_msgs/LaserScan``
``/scan`` (360 beams), its odometry at 10 Hz on ``/odom``, its commands on ``/cmd_vel``.
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from pathlib import Path
from typing import Any

import numpy as np

ROOM_M = 4.0
RATE_HZ = 5.0
#: (translation m, rotation rad, duration s) of the four actions.
MOTIONS = {0: (0.5, 0.0, 2.0), 1: (-0.5, 0.0, 2.0), 2: (0.0, math.radians(40), 1.5),
           3: (0.0, -math.radians(40), 1.5)}
#: An action sequence that stays inside the room from (2, 2, 0).
ACTIONS = (0, 2, 2, 0, 3, 1, 2, 0, 3, 3, 0, 1, 2, 0, 3, 2, 1, 0, 2, 3)


def wall_distance(x: float, y: float, angle: float) -> float:
    """Distance from (x, y) along ``angle`` to the room's walls."""
    c, s = math.cos(angle), math.sin(angle)
    ts = []
    if c > 1e-12:
        ts.append((ROOM_M - x) / c)
    if c < -1e-12:
        ts.append(-x / c)
    if s > 1e-12:
        ts.append((ROOM_M - y) / s)
    if s < -1e-12:
        ts.append(-y / s)
    return min(ts)


def trajectory(actions: Sequence[int], t0: float = 100.0) -> list[tuple[float, np.ndarray, int]]:
    """``(time, pose, action)`` at 20 Hz: each action's motion interpolated linearly."""
    pose = np.array([2.0, 2.0, 0.0])
    out: list[tuple[float, np.ndarray, int]] = []
    t = t0
    for a in actions:
        d, r, dur = MOTIONS[a]
        n = round(dur * 20)
        for k in range(n):
            f = k / n
            h = pose[2] + f * r
            out.append((t + k / 20, np.array([pose[0] + f * d * math.cos(pose[2]),
                                              pose[1] + f * d * math.sin(pose[2]), h]), a))
        pose = np.array([pose[0] + d * math.cos(pose[2]), pose[1] + d * math.sin(pose[2]),
                         pose[2] + r])
        t += dur
    out.append((t, pose, -1))
    return out


def write_bag(
    path: Path,
    kind: str = "ros2",
    *,
    actions: Sequence[int] = ACTIONS,
    sensors: str = "ranges",
    with_odom: bool = True,
    with_cmd: bool = True,
    odom_type: str = "nav_msgs/msg/Odometry",
    clock_jump_at: int | None = None,
) -> Path:
    """Write a bag (``kind``: ``ros1``, ``ros2`` (sqlite3) or ``mcap``); returns its path."""
    from rosbags.typesys import Stores, get_typestore

    ts = get_typestore(Stores.ROS1_NOETIC if kind == "ros1" else Stores.ROS2_HUMBLE)
    T = ts.types
    seq = [0]

    def header(t: float, frame: str) -> Any:
        stamp = T["builtin_interfaces/msg/Time"](sec=int(t), nanosec=round((t % 1) * 1e9))
        seq[0] += 1
        if kind == "ros1":
            return T["std_msgs/msg/Header"](seq=seq[0], stamp=stamp, frame_id=frame)
        return T["std_msgs/msg/Header"](stamp=stamp, frame_id=frame)

    def vec(x: float = 0.0, y: float = 0.0, z: float = 0.0) -> Any:
        return T["geometry_msgs/msg/Vector3"](x=x, y=y, z=z)

    messages: list[tuple[str, str, float, Any]] = []
    traj = trajectory(actions)
    next_sense = traj[0][0]
    for i, (t, pose, a) in enumerate(traj):
        if with_odom and i % 2 == 0:
            q = T["geometry_msgs/msg/Quaternion"](x=0.0, y=0.0, z=math.sin(pose[2] / 2),
                                                   w=math.cos(pose[2] / 2))
            p = T["geometry_msgs/msg/Pose"](position=T["geometry_msgs/msg/Point"](
                x=pose[0], y=pose[1], z=0.0), orientation=q)
            cov = np.zeros(36)
            if odom_type == "nav_msgs/msg/Odometry":
                msg = T[odom_type](
                    header=header(t, "odom"), child_frame_id="base_link",
                    pose=T["geometry_msgs/msg/PoseWithCovariance"](pose=p, covariance=cov),
                    twist=T["geometry_msgs/msg/TwistWithCovariance"](
                        twist=T["geometry_msgs/msg/Twist"](linear=vec(), angular=vec()),
                        covariance=cov))
            else:  # a wrong message type on the odometry topic
                msg = T[odom_type](header=header(t, "odom"), pose=p)
            messages.append(("/odom", odom_type, t, msg))
        if with_cmd and a >= 0 and i % 4 == 0:
            d, r, dur = MOTIONS[a]
            twist = T["geometry_msgs/msg/Twist"](linear=vec(d / dur), angular=vec(z=r / dur))
            messages.append(("/cmd_vel", "geometry_msgs/msg/Twist", t, twist))
        if t + 1e-9 >= next_sense:
            next_sense += 1 / RATE_HZ
            stamp_t = t - 50.0 if clock_jump_at is not None and len(
                [m for m in messages if m[0] in ("/scan", "/sonar0")]) >= clock_jump_at else t
            if sensors == "ranges":
                for k in range(16):
                    r = min(wall_distance(pose[0], pose[1], pose[2] + k * 2 * math.pi / 16), 5.0)
                    msg = T["sensor_msgs/msg/Range"](
                        header=header(stamp_t, f"sonar{k}"), radiation_type=0,
                        field_of_view=0.4, min_range=0.15, max_range=5.0, range=r)
                    messages.append((f"/sonar{k}", "sensor_msgs/msg/Range", t, msg))
            else:
                angles = np.arange(360) * (2 * math.pi / 360) - math.pi
                ranges = np.array([wall_distance(pose[0], pose[1], pose[2] + a_)
                                   for a_ in angles], dtype=np.float32)
                msg = T["sensor_msgs/msg/LaserScan"](
                    header=header(stamp_t, "laser"), angle_min=-math.pi,
                    angle_max=math.pi - 2 * math.pi / 360, angle_increment=2 * math.pi / 360,
                    time_increment=0.0, scan_time=0.2, range_min=0.1, range_max=8.0,
                    ranges=ranges, intensities=np.zeros(0, dtype=np.float32))
                messages.append(("/scan", "sensor_msgs/msg/LaserScan", t, msg))
    messages.sort(key=lambda m: m[2])
    if kind == "ros1":
        from rosbags.rosbag1 import Writer as Writer1

        with Writer1(path) as w1:
            conns: dict[str, Any] = {}
            for topic, mtype, t, msg in messages:
                if topic not in conns:
                    conns[topic] = w1.add_connection(topic, mtype, typestore=ts)
                w1.write(conns[topic], int(t * 1e9), ts.serialize_ros1(msg, mtype))
        return path
    from rosbags.rosbag2 import StoragePlugin
    from rosbags.rosbag2 import Writer as Writer2

    plugin = StoragePlugin.MCAP if kind == "mcap" else StoragePlugin.SQLITE3
    with Writer2(path, version=9, storage_plugin=plugin) as w2:
        conns = {}
        for topic, mtype, t, msg in messages:
            if topic not in conns:
                conns[topic] = w2.add_connection(topic, mtype, typestore=ts)
            w2.write(conns[topic], int(t * 1e9), ts.serialize_cdr(msg, mtype))
    return path
