"""What a wake-up costs a node of the twin: rclpy's SingleThreadedExecutor against InlineExecutor.

    .venv/bin/python benchmarks/executor_cost.py [--seconds 10] [--rate-hz 200] [--repeats 3]
        [--json]

A publisher process sends /clock at ``--rate-hz`` (simulation time advancing with wall time) for
``--seconds``. A listener process, shaped like drive_node (use_sim_time, a timer of 100 Hz in
simulation time, a subscription to /clock through its TimeSource and one of its own, and the
parameter services of any node), spins with one executor or the other and reports the CPU it
used (all its threads) per second and per message. The two listeners run one after the other on
the same traffic, ``--repeats`` times alternating, and the medians are printed: CPU time, not wall
time, so a busy machine disturbs the figures less than it would a timing.
"""

from __future__ import annotations

import argparse
import json
import os
import statistics
import subprocess
import sys
import time

from private_domain import private_domain_id

from conveyor_twin import lifetime  # children end with this script
from conveyor_twin.cli.common import positive_float, positive_int

EXECUTORS = ("rclpy", "inline")


def _publish(seconds: float, rate_hz: float) -> None:
    import rclpy
    from rclpy.signals import SignalHandlerOptions
    from rosgraph_msgs.msg import Clock

    # no handlers of rclpy's: the SIGTERM that ends this source after the listener ends it at once
    rclpy.init(signal_handler_options=SignalHandlerOptions.NO)
    node = rclpy.create_node("clock_source")
    pub = node.create_publisher(Clock, "/clock", 10)
    msg = Clock()
    start = time.monotonic()
    k = 0
    while time.monotonic() < start + seconds:
        k += 1
        t_ns = int(k * 1e9 / rate_hz)
        msg.clock.sec, msg.clock.nanosec = divmod(t_ns, 1_000_000_000)
        pub.publish(msg)
        time.sleep(max(0.0, start + k / rate_hz - time.monotonic()))
    node.destroy_node()
    rclpy.try_shutdown()


def _listen(executor_name: str, seconds: float) -> None:
    import rclpy
    from rclpy.executors import SingleThreadedExecutor
    from rclpy.parameter import Parameter
    from rosgraph_msgs.msg import Clock

    from conveyor_twin.nodes.executor import InlineExecutor

    rclpy.init()
    node = rclpy.create_node(
        "listener", parameter_overrides=[Parameter("use_sim_time", value=True)]
    )
    counts = {"clock": 0, "timer": 0}
    node.create_subscription(
        Clock, "/clock", lambda m: counts.__setitem__("clock", counts["clock"] + 1), 10
    )
    node.create_timer(0.01, lambda: counts.__setitem__("timer", counts["timer"] + 1))
    executor = InlineExecutor() if executor_name == "inline" else SingleThreadedExecutor()
    executor.add_node(node)
    while counts["clock"] == 0:  # the traffic has started: measure from here
        executor.spin_once(timeout_sec=0.1)
    cpu0, wall0 = time.process_time(), time.monotonic()
    while time.monotonic() < wall0 + seconds:
        executor.spin_once(timeout_sec=0.1)
    cpu, wall = time.process_time() - cpu0, time.monotonic() - wall0
    callbacks = counts["clock"] + counts["timer"]
    print(
        json.dumps(
            {
                "cpu_cores": cpu / wall,
                "cpu_us_per_callback": 1e6 * cpu / callbacks,
                "callbacks_per_s": callbacks / wall,
            }
        )
    )
    executor.shutdown()
    node.destroy_node()
    rclpy.try_shutdown()


def _one_run(executor_name: str, seconds: float, rate_hz: float, env: dict) -> dict:
    me = [sys.executable, os.path.abspath(__file__)]
    # the publisher outlasts the listener's wait for traffic and its measured stretch, and is
    # ended when the listener has reported
    source = subprocess.Popen(
        lifetime.command(
            [*me, "--role", "publish", "--seconds", str(seconds + 8), "--rate-hz", str(rate_hz)]
        ),
        env=env,
    )
    try:
        out = subprocess.run(
            [*me, "--role", executor_name, "--seconds", str(seconds)],
            env=env,
            capture_output=True,
            text=True,
            timeout=seconds + 60,
        )
    finally:
        source.terminate()
        source.wait(timeout=10)
    if out.returncode != 0:
        raise SystemExit(f"executor_cost: the {executor_name} listener failed: {out.stderr}")
    return json.loads(out.stdout.strip().splitlines()[-1])


def main(argv=None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--seconds", type=positive_float, default=10.0, help="measured s per run")
    parser.add_argument(
        "--rate-hz", type=positive_float, default=200.0, help="/clock messages per s"
    )
    parser.add_argument("--repeats", type=positive_int, default=3, help="runs per executor")
    parser.add_argument("--json", action="store_true", help="print one JSON object")
    parser.add_argument("--role", choices=("publish", *EXECUTORS), help=argparse.SUPPRESS)
    args = parser.parse_args(argv)
    if args.role == "publish":
        _publish(args.seconds, args.rate_hz)
        return 0
    if args.role is not None:
        _listen(args.role, args.seconds)
        return 0
    env = {
        **os.environ,
        "ROS_DOMAIN_ID": private_domain_id(),
        "ROS_AUTOMATIC_DISCOVERY_RANGE": "LOCALHOST",
    }
    runs = {name: [] for name in EXECUTORS}
    for _ in range(args.repeats):
        for name in EXECUTORS:
            runs[name].append(_one_run(name, args.seconds, args.rate_hz, env))
    result = {
        "rate_hz": args.rate_hz,
        "seconds": args.seconds,
        "repeats": args.repeats,
        "load_average": os.getloadavg()[0],
    }
    for name, rs in runs.items():
        result[name] = {k: statistics.median(r[k] for r in rs) for k in rs[0]}
        result[name]["cpu_cores_runs"] = [round(r["cpu_cores"], 4) for r in rs]
    if args.json:
        print(json.dumps(result))
    else:
        for name in EXECUTORS:
            r = result[name]
            print(
                f"{name:7s} {r['cpu_cores']:.3f} cores, {r['cpu_us_per_callback']:.0f} us per "
                f"callback ({r['callbacks_per_s']:.0f} callbacks/s; runs {r['cpu_cores_runs']})"
            )
        print(f"load average {result['load_average']:.2f}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
