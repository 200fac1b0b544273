"""``subsymbolic import-bag``: a ROS 1 / ROS 2 / MCAP bag into an exploration dataset."""

from __future__ import annotations

from pathlib import Path
from typing import Annotated

import typer

from subsymbolic.cli._common import ForceOpt, command, say
from subsymbolic.errors import InputError


def import_bag(
    bag: Annotated[Path, typer.Argument(help="A ROS 1 .bag file, or a ROS 2 bag directory "
                                        "(.db3 or .mcap inside).")],
    odom_topic: Annotated[str, typer.Option("--odom-topic", help="nav_msgs/Odometry topic.")],
    out: Annotated[Path | None, typer.Option("--out", "-o", help="Dataset file (.npz).")] = None,
    range_topics: Annotated[
        str | None,
        typer.Option("--range-topics", help="Comma-separated sensor_msgs/Range topics, in "
                     "sonar order (sonar 0 straight ahead, counter-clockwise)."),
    ] = None,
    scan_topic: Annotated[
        str | None, typer.Option("--scan-topic", help="A sensor_msgs/LaserScan topic instead.")
    ] = None,
    sectors: Annotated[
        int, typer.Option(help="Sectors a scan is reduced to (the minimum range in each).")
    ] = 16,
    cmd_topic: Annotated[
        str | None,
        typer.Option("--cmd-topic", help="geometry_msgs/Twist commands to classify the actions "
                     "from (default: the odometry's motion)."),
    ] = None,
    step_m: Annotated[
        float, typer.Option(help="Motion that makes a step forward/backward (metres).")
    ] = 0.4,
    step_deg: Annotated[
        float, typer.Option(help="Turn that makes a step left/right (degrees).")
    ] = 30.0,
    max_gap_s: Annotated[
        float, typer.Option(help="A gap between perceptions longer than this starts an episode.")
    ] = 2.0,
    dry_run: Annotated[
        bool, typer.Option("--dry-run", help="Print what would be made; write nothing.")
    ] = False,
    force: ForceOpt = False,
) -> None:
    """Turn a robot's ROS bag into an exploration dataset (``docs/dataset-format.md``).

    Perceptions at the scan's (or the first range topic's) messages; a step ends once the
    odometry moved ``--step-m`` or turned ``--step-deg``; its action is classified from the
    odometry (or the commanded velocity) into forward, backward, left or right, and a step that
    is none of them is dropped and counted.
    """
    from subsymbolic.experience import Experience
    from subsymbolic.outputs import check_output
    from subsymbolic.rosbag_log import BagOptions, read_bag

    if out is None and not dry_run:
        raise InputError("give the dataset to write (or --dry-run)", "--out")
    if out is not None and not dry_run:
        check_output(out, "dataset", force=force)
    topics = tuple(t.strip() for t in range_topics.split(",") if t.strip()) if range_topics \
        else ()
    opts = BagOptions(odom_topic, topics, scan_topic, sectors, cmd_topic, step_m, step_deg,
                      max_gap_s=max_gap_s)
    arrays, metadata, summary = read_bag(bag, opts)
    exp = Experience(**arrays, metadata=metadata)
    for line in summary.lines():
        say(line)
    counts = exp.action_counts()
    actions = ", ".join(f"{name} {int(c)}" for name, c in
                        zip(("forward", "backward", "left", "right"), counts, strict=True))
    made = (f"{exp.n_samples} triples of {exp.n_sensors} ranges ({actions}), "
            f"{summary.episodes} episode{'s' if summary.episodes != 1 else ''}")
    if dry_run or out is None:
        say(f"would make {made}; nothing written (--dry-run)")
        return
    exp.save(out)
    say(f"wrote {out}: {made}")


def register(app: typer.Typer) -> None:
    """Add ``import-bag`` to ``app``."""
    command(app, "import-bag")(import_bag)
