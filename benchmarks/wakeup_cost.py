"""What one publish costs right after the process slept: the host's charge for a wake-up.

A node of the twin does a little work per wake-up (take a message, publish one, tick a ramp) and
sleeps in between. On the project's 2-core machine that little work costs far more after a sleep
than in a tight loop: the core, its caches and the code path are cold again. This script measures
it with the smallest ROS work there is, one ``rosgraph_msgs/Clock`` publish with nobody listening,
after sleeps of 0, 1 and 10 ms (CPU time of the publishing thread, median of ``--count``), and the
same for a plain Python loop, which shows how much of it is the core and how much the long code
path through rclpy, rcl and DDS.

    .venv/bin/python benchmarks/wakeup_cost.py [--count 300] [--json]
"""

from __future__ import annotations

import argparse
import json
import os
import statistics
import time

from conveyor_twin.cli.common import positive_int

SLEEPS_S = (0.0, 0.001, 0.01)


def _median_us(work, sleep_s: float, count: int) -> float:
    """Median CPU time of ``work()`` in us, each call after a sleep of ``sleep_s``."""
    cpu = []
    for _ in range(count):
        if sleep_s:  # else the tight loop
            time.sleep(sleep_s)
        start = time.thread_time()
        work()
        cpu.append(time.thread_time() - start)
    return statistics.median(cpu) * 1e6


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument(
        "--count", type=positive_int, default=300, help="repetitions per figure (default 300)"
    )
    ap.add_argument("--json", action="store_true", help="print one JSON object")
    args = ap.parse_args(argv)

    import rclpy
    from rosgraph_msgs.msg import Clock

    os.environ.setdefault("ROS_AUTOMATIC_DISCOVERY_RANGE", "LOCALHOST")
    rclpy.init()
    try:
        node = rclpy.create_node("wakeup_cost")
        publisher = node.create_publisher(Clock, "wakeup_cost/clock", 10)
        msg = Clock()
        figures = {
            "publish_us": {
                f"after_{s * 1e3:g}_ms": _median_us(lambda: publisher.publish(msg), s, args.count)
                for s in SLEEPS_S
            },
            "python_loop_us": {
                f"after_{s * 1e3:g}_ms": _median_us(lambda: sum(range(2000)), s, args.count)
                for s in SLEEPS_S
            },
            "count": args.count,
            "load_average_1min": os.getloadavg()[0],
        }
        node.destroy_node()
    finally:
        rclpy.try_shutdown()
    if args.json:
        print(json.dumps(figures))
    else:
        for what in ("publish_us", "python_loop_us"):
            row = ", ".join(f"{k.replace('_', ' ')} {v:.1f} us" for k, v in figures[what].items())
            print(f"{what}: {row}")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
