"""``import-bag``: ROS 1, ROS 2 and MCAP bags (written with rosbags' own writers) into datasets."""

from __future__ import annotations

import math
from pathlib import Path

import numpy as np
import pytest

from cli_helpers import invoke_bad, invoke_ok
from subsymbolic.errors import InputError
from subsymbolic.experience import Experience

pytest.importorskip("rosbags")

from rosbag_helpers import ACTIONS, wall_distance, write_bag
from subsymbolic.rosbag_log import BagOptions, read_bag

SONARS = ",".join(f"/sonar{k}" for k in range(16))


@pytest.fixture(scope="module")
def bags(tmp_path_factory: pytest.TempPathFactory) -> dict[str, Path]:
    root = tmp_path_factory.mktemp("bags")
    return {
        "ros1": write_bag(root / "robot.bag", "ros1"),
        "ros2": write_bag(root / "robot2", "ros2"),
        "mcap": write_bag(root / "robot_mcap", "mcap"),
        "scan": write_bag(root / "scan.bag", "ros1", sensors="scan"),
    }


@pytest.mark.parametrize("kind", ["ros1", "ros2", "mcap"])
def test_range_topics_and_odometry_make_one_triple_per_action(bags: dict[str, Path],
                                                              kind: str) -> None:
    arrays, meta, summary = read_bag(bags[kind], BagOptions("/odom", tuple(SONARS.split(","))))
    exp = Experience(**arrays, metadata=meta)
    assert exp.action.tolist() == list(ACTIONS)  # the stated thresholds recover every action
    assert exp.n_sensors == 16 and not exp.reset.any() and summary.episodes == 1
    assert meta["source"] == "rosbag" and meta["bag_kind"] == ("ROS 1" if kind == "ros1"
                                                               else "ROS 2")
    # chained: each triple's after is the next one's before
    assert np.array_equal(exp.after[:-1], exp.before[1:])
    # sonar 0 looks ahead from the odometry's pose (the synthetic room's walls)
    x, y, h = exp.pose_before[0]
    assert exp.before[0, 0] == pytest.approx(wall_distance(x, y, h), abs=0.3)
    assert meta["pose_frame"] == "odom" and meta["thresholds"]["step_m"] == 0.4


def test_a_scan_is_reduced_to_the_minimum_of_each_sector(bags: dict[str, Path]) -> None:
    arrays, meta, _ = read_bag(bags["scan"], BagOptions("/odom", scan_topic="/scan"))
    assert arrays["before"].shape[1] == 16 and meta["reduction"].startswith("minimum")
    x, y, h = arrays["pose_before"][3]
    for k in (0, 4, 9):
        beams = [wall_distance(x, y, h + math.radians(a))
                 for a in np.arange(-180, 180) if abs(((a - 22.5 * k + 180) % 360) - 180) <= 11.25]
        assert arrays["before"][3, k] == pytest.approx(min(beams), abs=0.1)
    assert arrays["action"].tolist() == list(ACTIONS)


def test_commanded_motion_classifies_and_unclassifiable_steps_are_counted(
        bags: dict[str, Path]) -> None:
    opts = BagOptions("/odom", tuple(SONARS.split(",")), cmd_topic="/cmd_vel")
    arrays, meta, summary = read_bag(bags["ros1"], opts)
    kept = len(arrays["action"])
    dropped = sum(summary.dropped.values())
    assert kept + dropped == len(ACTIONS) and dropped > 0
    assert set(meta["dropped_steps"]) <= {"commands changing within the step"}
    assert arrays["reset"].sum() == summary.episodes - 1 > 0  # a dropped step breaks the chain
    assert any("none of the four actions" in line for line in summary.lines())


def test_the_command_line_imports_and_the_dataset_trains_and_plans(bags: dict[str, Path],
                                                                  tmp_path: Path) -> None:
    data, model = tmp_path / "bag.npz", tmp_path / "model"
    dry = invoke_ok(["import-bag", str(bags["ros2"]), "--range-topics", SONARS,
                     "--odom-topic", "/odom", "--dry-run"])
    assert "would make 20 triples of 16 ranges" in dry and not data.exists()
    text = invoke_ok(["import-bag", str(bags["ros1"]), "--range-topics", SONARS,
                      "--odom-topic", "/odom", "-o", str(data)])
    assert "wrote" in text and Experience.load(data).n_samples == 20
    invoke_ok(["train", str(data), "-o", str(model), "--no-rbf", "--set", "som.rows=4",
               "--set", "som.cols=4", "--set", "som.radius_start=2", "--set", "som.epochs=5"])
    out = invoke_ok(["plan", str(model), "--start", "3.0,1.0,270", "--goal", "3.8,1.5,270",
                     "--planner", "counted"])
    assert out.startswith("counted: ") and "from the goal pose" in out  # a run record


@pytest.mark.parametrize(
    ("make", "args", "fragment"),
    [
        (lambda p: write_bag(p / "a.bag", "ros1", with_odom=False), [], "no topic /odom"),
        (lambda p: write_bag(p / "b.bag", "ros1", odom_type="geometry_msgs/msg/PoseStamped"),
         [], "holds geometry_msgs/msg/PoseStamped"),
        (lambda p: write_bag(p / "c", "ros2", clock_jump_at=10), [], "clock jumps back"),
        (lambda p: write_bag(p / "d.bag", "ros1"), ["--cmd-topic", "/nothing"], "no topic"),
        (lambda p: write_bag(p / "e.bag", "ros1", actions=()), [], "no step"),
    ],
)
def test_malformed_bags_are_refused_in_one_line(tmp_path: Path, make, args: list[str],  # type: ignore[no-untyped-def]
                                                fragment: str) -> None:
    bag = make(tmp_path)
    message = invoke_bad(["import-bag", str(bag), "--range-topics", SONARS, "--odom-topic",
                          "/odom", "-o", str(tmp_path / "x.npz"), *args], fragment)
    assert "Traceback" not in message and len(message.strip().splitlines()) == 1
    assert not (tmp_path / "x.npz").exists()


def test_not_a_bag_and_bad_options(tmp_path: Path) -> None:
    junk = tmp_path / "junk.bag"
    junk.write_bytes(b"not a bag")
    invoke_bad(["import-bag", str(junk), "--scan-topic", "/scan", "--odom-topic", "/odom",
                "--dry-run"], "cannot read the bag")
    invoke_bad(["import-bag", str(tmp_path / "none.bag"), "--scan-topic", "/scan",
                "--odom-topic", "/odom", "--dry-run"], "no such bag")
    with pytest.raises(InputError, match="one of them"):
        BagOptions("/odom")
    with pytest.raises(InputError, match="positive"):
        BagOptions("/odom", scan_topic="/scan", step_m=0)
