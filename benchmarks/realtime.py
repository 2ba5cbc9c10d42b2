"""Does the live twin keep real time? sim + drive + analysis, as `conveyor-twin up --no-viz` starts them.

    .venv/bin/python benchmarks/realtime.py [--duration 60] [--params FILE] [--with-viz] [--json]

``--with-viz`` adds the visualisation node, recording to a temporary .rrd file (its default
decimation), to measure what the viewer costs the twin.

Starts the twin on a private ROS domain (localhost), starts the drive and sends 50.93 Hz (160 rad/s
synchronous with 2 pole pairs; the shipped 10 s ramp, so most of the run is at the working point),
then samples /clock against the wall clock every 0.1 s for ``--duration`` seconds after a warm-up.
Reports the achieved real-time factor (overall and per 10 s), the lag of simulation time behind
the wall-clock schedule and its trend, sim_node's own diagnostics (overruns, schedule slips) and
the CPU each node used (psutil), in cores (1.0 = one core busy).
"""
from __future__ import annotations

import argparse
import json
import os
import random
import signal
import subprocess
import sys
import time
from pathlib import Path

ROOT = Path(__file__).resolve().parent.parent
NODES = ("sim_node", "drive_node", "analysis_node")
SETPOINT_HZ = 50.93
WARM_UP_S = 5.0
SAMPLE_PERIOD_S = 0.1
SEGMENT_S = 10.0


def main(argv=None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--duration", type=float, default=60.0, help="measured wall seconds (default 60)")
    parser.add_argument("--params", metavar="FILE", help="parameters file passed to `conveyor-twin up`")
    parser.add_argument("--with-viz", action="store_true", help="also run viz_node (saving to a temporary .rrd)")
    parser.add_argument("--json", action="store_true", help="print one JSON object")
    args = parser.parse_args(argv)

    os.environ["ROS_DOMAIN_ID"] = os.environ.get("CT_BENCH_DOMAIN_ID", str(random.randint(1, 200)))
    os.environ["ROS_AUTOMATIC_DISCOVERY_RANGE"] = "LOCALHOST"
    import numpy as np
    import psutil
    import rclpy
    from diagnostic_msgs.msg import DiagnosticArray
    from rclpy.executors import SingleThreadedExecutor
    from rosgraph_msgs.msg import Clock

    from conveyor_twin.nodes.client import TwinClient

    log = open(os.devnull, "w")
    params = [] if args.params is None else ["--params", os.path.abspath(args.params)]
    import tempfile

    viz = (["--rerun", "save=" + os.path.join(tempfile.mkdtemp(), "realtime.rrd")] if args.with_viz
           else ["--no-viz"])
    nodes = NODES + (("viz_node",) if args.with_viz else ())
    up = subprocess.Popen([sys.executable, "-m", "conveyor_twin.cli.main", "up", "--idle", *viz, *params], cwd=ROOT,
                          stdout=log, stderr=subprocess.STDOUT)
    rclpy.init()
    node = rclpy.create_node("realtime_benchmark")
    executor = SingleThreadedExecutor()
    executor.add_node(node)
    client = TwinClient(node, executor, timeout_s=60.0)
    latest = {}
    diagnostics = []

    def on_diagnostics(msg):
        for s in msg.status:
            if s.name == "/sim_node: simulation":
                diagnostics.append({kv.key: kv.value for kv in s.values})

    node.create_subscription(Clock, "/clock", lambda m: latest.update(t=m.clock.sec + m.clock.nanosec * 1e-9), 10)
    node.create_subscription(DiagnosticArray, "/diagnostics", on_diagnostics, 10)
    try:
        if not client.spin_until(lambda: "t" in latest, 120.0):
            raise SystemExit("realtime: no /clock within 120 s")
        if not client.trigger("drive/start").success:
            raise SystemExit("realtime: the drive did not start")
        client.send_setpoint(SETPOINT_HZ)
        children = {}
        for child in psutil.Process(up.pid).children():
            for name in nodes:
                if f"conveyor_twin.nodes.{name}" in " ".join(child.cmdline()):
                    children[name] = child
        client.spin_until(lambda: False, WARM_UP_S)

        me = psutil.Process()
        cpu0 = {name: p.cpu_times() for name, p in children.items()}
        cpu0["benchmark"] = me.cpu_times()
        samples = []
        start = time.monotonic()
        next_sample = start
        while time.monotonic() < start + args.duration:
            client.spin_until(lambda: time.monotonic() >= next_sample, SAMPLE_PERIOD_S)
            samples.append((time.monotonic(), latest["t"]))
            next_sample += SAMPLE_PERIOD_S
        wall = time.monotonic() - start
        cpu1 = {name: p.cpu_times() for name, p in children.items()}
        cpu1["benchmark"] = me.cpu_times()
    finally:
        executor.remove_node(node)
        node.destroy_node()
        rclpy.try_shutdown()
        up.send_signal(signal.SIGINT)
        up.wait(timeout=60)
        log.close()

    w, t = (np.array(c) for c in zip(*samples))
    w -= w[0]
    lag = w - (t - t[0])  # wall seconds the simulation is behind a schedule that started with the window
    segments = []
    for lo in np.arange(0.0, w[-1] - 1e-9, SEGMENT_S):
        seg = (w >= lo) & (w <= lo + SEGMENT_S)
        if seg.sum() > 2:
            segments.append(float((t[seg][-1] - t[seg][0]) / (w[seg][-1] - w[seg][0])))
    last = diagnostics[-1] if diagnostics else {}
    result = {
        "duration_s": round(wall, 3),
        "sim_time_advanced_s": round(float(t[-1] - t[0]), 4),
        "real_time_factor": round(float((t[-1] - t[0]) / w[-1]), 4),
        "real_time_factor_per_10s": [round(v, 4) for v in segments],
        "lag_end_s": round(float(lag[-1]), 4),
        "lag_trend_s_per_s": round(float(np.polyfit(w, lag, 1)[0]), 5),
        "sim_chunk_overruns": int(last.get("chunk_overruns", -1)),
        "sim_schedule_slipped_s": float(last.get("slipped_s", "nan")),
        "cpu_cores": {name: round((sum(cpu1[name][:2]) - sum(cpu0[name][:2])) / wall, 3) for name in cpu1},
        "machine_cores": psutil.cpu_count(),
        "load_average_1min": round(os.getloadavg()[0], 2),
    }
    if args.json:
        json.dump(result, sys.stdout)
        sys.stdout.write("\n")
    else:
        r = result
        print(f"{r['duration_s']:.0f} s wall, {r['sim_time_advanced_s']:.2f} s simulated: real-time factor "
              f"{r['real_time_factor']:.4f} (per 10 s: {', '.join(f'{v:.3f}' for v in r['real_time_factor_per_10s'])})")
        print(f"lag behind the wall clock: {r['lag_end_s']:+.3f} s at the end, trend "
              f"{r['lag_trend_s_per_s']:+.5f} s/s; sim_node: {r['sim_chunk_overruns']} chunk overruns, schedule "
              f"slipped {r['sim_schedule_slipped_s']:.2f} s")
        print("CPU (cores): " + ", ".join(f"{k} {v:.2f}" for k, v in r["cpu_cores"].items())
              + f"; machine {r['machine_cores']} cores, load average {r['load_average_1min']}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
