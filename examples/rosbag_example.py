"""Write ``rosbag_example.bag``: the simulated sonar robot's exploration as a ROS 1 bag.

The robot explores the lab arena with 40 random actions (the simulator's noisy motion); the bag
holds what a Magellan Pro under ROS would record: its 16 sonars as ``sensor_msgs/Range`` topics
``/sonar0`` .. ``/sonar15`` at 1 Hz (sonar 0 ahead, counter-clockwise), ``nav_msgs/Odometry`` on
``/odom`` at 4 Hz and the commanded ``geometry_msgs/Twist`` on ``/cmd_vel``; poses between two
actions are interpolated. Written with rosbags' own writer (``pip install 'subsymbolic[ros]'``)::

    python examples/rosbag_example.py            # writes examples/rosbag_example.bag
    subsymbolic import-bag examples/rosbag_example.bag --odom-topic /odom \\
        --range-topics /sonar0,/sonar1,...,/sonar15 --out bag.npz
"""

from __future__ import annotations

import math
import sys
from pathlib import Path

import numpy as np
from rosbags.rosbag1 import Writer
from rosbags.typesys import Stores, get_typestore

from subsymbolic.angles import wrap_angle
from subsymbolic.world import World, load_arena

OUT = Path(__file__).with_name("rosbag_example.bag")
ACTIONS, SENSE_HZ, ODOM_HZ, SEED = 40, 1.0, 4.0, 7


def main(out: Path = OUT) -> Path:
    """Explore and write the bag; returns its path."""
    ts = get_typestore(Stores.ROS1_NOETIC)
    T = ts.types
    rng = np.random.default_rng(SEED)
    world = World(load_arena("lab"))
    world.set_pose(world.random_pose_in_task_area(rng))
    seq = [0]

    def header(t: float, frame: str) -> object:
        seq[0] += 1
        stamp = T["builtin_interfaces/msg/Time"](sec=int(t), nanosec=int((t % 1) * 1e9))
        return T["std_msgs/msg/Header"](seq=seq[0], stamp=stamp, frame_id=frame)

    def vec(x: float = 0.0, z: float = 0.0) -> object:
        return T["geometry_msgs/msg/Vector3"](x=x, y=0.0, z=z)

    messages: list[tuple[str, str, float, object]] = []
    t, next_sense, next_odom = 1000.0, 1000.0, 1000.0
    cov = np.zeros(36)
    for _ in range(ACTIONS):
        start = world.pose.copy()
        action = int(rng.integers(4))
        outcome = world.step(action, rng)
        end, dur = outcome.pose, float(outcome.duration_s)
        turn = wrap_angle(float(end[2] - start[2]))
        speed = math.hypot(*(end[:2] - start[:2])) / dur * (1 if action != 1 else -1)
        twist = T["geometry_msgs/msg/Twist"](linear=vec(speed), angular=vec(z=turn / dur))
        messages.append(("/cmd_vel", "geometry_msgs/msg/Twist", t, twist))
        while next_odom < t + dur or next_sense < t + dur:
            now = min(next_odom, next_sense)
            f = (now - t) / dur
            pose = np.array([*(start[:2] + f * (end[:2] - start[:2])), start[2] + f * turn])
            if now == next_odom:
                q = T["geometry_msgs/msg/Quaternion"](x=0.0, y=0.0, z=math.sin(pose[2] / 2),
                                                       w=math.cos(pose[2] / 2))
                p = T["geometry_msgs/msg/Pose"](position=T["geometry_msgs/msg/Point"](
                    x=pose[0], y=pose[1], z=0.0), orientation=q)
                messages.append(("/odom", "nav_msgs/msg/Odometry", now, T["nav_msgs/msg/Odometry"](
                    header=header(now, "odom"), child_frame_id="base_link",
                    pose=T["geometry_msgs/msg/PoseWithCovariance"](pose=p, covariance=cov),
                    twist=T["geometry_msgs/msg/TwistWithCovariance"](
                        twist=T["geometry_msgs/msg/Twist"](linear=vec(), angular=vec()),
                        covariance=cov))))
                next_odom += 1 / ODOM_HZ
            else:
                world.set_pose(pose)
                ranges = world.sense(rng)[:16]
                for k, r in enumerate(ranges):
                    messages.append((f"/sonar{k}", "sensor_msgs/msg/Range", now,
                                     T["sensor_msgs/msg/Range"](
                                         header=header(now, f"sonar{k}"), radiation_type=0,
                                         field_of_view=0.44, min_range=0.15, max_range=5.0,
                                         range=float(r))))
                next_sense += 1 / SENSE_HZ
        world.set_pose(end)
        t += dur
    messages.sort(key=lambda m: m[2])
    out.unlink(missing_ok=True)
    writer = Writer(out)
    writer.set_compression(Writer.CompressionFormat.BZ2)  # chunks compressed: a small file
    with writer:
        conns: dict[str, object] = {}
        for topic, mtype, when, msg in messages:
            if topic not in conns:
                conns[topic] = writer.add_connection(topic, mtype, typestore=ts)
            writer.write(conns[topic], int(when * 1e9), ts.serialize_ros1(msg, mtype))
    return out


if __name__ == "__main__":
    print(main(Path(sys.argv[1]) if len(sys.argv) > 1 else OUT))
