"""Soak and setpoint storm: the whole twin for N minutes with the viewer recording (issue 11).

    .venv/bin/python benchmarks/soak.py [--minutes 10] [--storm-s 60] [--json] [--out FILE]

Starts ``conveyor-twin up --rerun save=<temporary>.rrd`` on a private ROS domain, pre-synchronised
at 160 rad/s with the drive running at the same speed (50.93 Hz), and watches it from a probe node:

- soak (``--minutes``): RSS of every node (psutil, every 5 s; slope of a straight line through the
  samples after the first fifth, kB/min), the real-time factor per minute (simulation time from
  /clock against the wall clock), sim_node's schedule slips and chunk overruns, lost supplies, and
  dropped samples: joint_states (reliable, 200 Hz of simulation time) not received by the probe;
- storm (``--storm-s``): random frequency setpoints, uniform over [0, max_frequency_hz], at 1 kHz
  (wall clock) from a plain volatile publisher. The drive's output (from drive/motor_supply and its
  simulation-time stamps) must never change faster than its ramps allow; the twin must keep time.

The twin's stderr and the recording go to a temporary directory, removed at the end unless the
twin did not exit cleanly (then the summary names it).

Prints a summary (stderr) and one JSON object (stdout) with ``--json``; ``--out FILE`` writes it
(an existing file is refused unless ``--overwrite``). Exit status 1 if the storm broke a ramp
limit,
the drive faulted or simulation time went backwards, else 0.
"""

from __future__ import annotations

import argparse
import json
import math
import os
import random
import shutil
import signal
import subprocess
import sys
import tempfile
import time
from pathlib import Path

import numpy as np
from private_domain import private_domain_id
from soak_figures import MAX_HZ, POLE_PAIRS, ramp_check, rss_slopes, rtf_per_minute
from up_processes import node_processes

from conveyor_twin import lifetime
from conveyor_twin.cli.common import positive_float
from conveyor_twin.cli.up_nodes import NODES
from conveyor_twin.nodes import interface as I

ROOT = Path(__file__).resolve().parent.parent
SPEED_RAD_S = 160.0
SETPOINT_HZ = SPEED_RAD_S * POLE_PAIRS / (2 * math.pi)
JOINT_RATE_HZ = 200.0  # the shipped joint_state_rate_hz
RSS_PERIOD_S = 5.0
STORM_RATE_HZ = 1000.0
_STORM_SPIN_EVERY = 20


def _params(tmp: Path) -> Path:
    path = tmp / "soak.yaml"
    path.write_text(
        f"sim_node:\n  ros__parameters:\n    initial_synchronous_speed_rad_s: {SPEED_RAD_S}\n"
    )
    return path


class Probe:
    """The benchmark's subscriptions on a TwinClient's node: clock, joint_states stamps, supply,
    diagnostics; and a plain volatile setpoint publisher."""

    def __init__(self, client):
        from diagnostic_msgs.msg import DiagnosticArray
        from rclpy.qos import DurabilityPolicy, QoSProfile, ReliabilityPolicy
        from rosgraph_msgs.msg import Clock
        from sensor_msgs.msg import JointState
        from std_msgs.msg import Float64

        self.client = client
        self.clock = []  # (wall s, sim s)
        self.joints = []  # stamps
        self.supply = []  # (stamp, w_ss)
        self.sim = {}  # last sim_node diagnostics values
        self.drive = {}
        n = client.node
        n.create_subscription(
            Clock,
            I.CLOCK,
            lambda m: self.clock.append((time.monotonic(), I.seconds(m.clock))),
            1000,
        )
        n.create_subscription(
            JointState,
            I.JOINT_STATES,
            lambda m: self.joints.append(I.seconds(m.header.stamp)),
            1000,
        )
        latched = QoSProfile(
            depth=1000,
            reliability=ReliabilityPolicy.RELIABLE,
            durability=DurabilityPolicy.TRANSIENT_LOCAL,
        )
        n.create_subscription(
            JointState,
            I.MOTOR_SUPPLY,
            lambda m: self.supply.append((I.seconds(m.header.stamp), m.velocity[0])),
            latched,
        )
        n.create_subscription(DiagnosticArray, I.DIAGNOSTICS, self._on_diagnostics, 100)
        self.setpoints = n.create_publisher(Float64, I.FREQUENCY_SETPOINT, 10)  # volatile
        self.Float64 = Float64

    def _on_diagnostics(self, msg):
        for s in msg.status:
            values = {kv.key: kv.value for kv in s.values}
            node = s.name.split(":")[0].split("/")[-1]  # "/ns/node: what" -> node
            if node == I.SIM_NODE:
                self.sim = values
            elif node == I.DRIVE_NODE:
                self.drive = values

    def spin_for(self, seconds: float) -> None:
        self.client.spin_until(lambda: False, seconds)


def _soak(probe: Probe, up: subprocess.Popen, minutes: float) -> dict:
    """Memory, real-time factor, slips and dropped samples over ``minutes`` of steady running."""
    nodes = node_processes(up.pid, [name for name, _ in NODES])
    rss: dict[str, list[tuple[float, float]]] = {n: [] for n in nodes}
    sim0 = dict(probe.sim)
    soak0 = time.monotonic()
    joints0 = len(probe.joints)
    next_rss = soak0
    while time.monotonic() < soak0 + 60.0 * minutes:
        if time.monotonic() >= next_rss:
            for name, proc in nodes.items():
                rss[name].append((time.monotonic() - soak0, proc.memory_info().rss))
            next_rss += RSS_PERIOD_S
        probe.spin_for(0.2)
    soak1 = time.monotonic()
    stamps = np.array(probe.joints[joints0:])
    expected = int(round((stamps.max() - stamps.min()) * JOINT_RATE_HZ)) + 1 if len(stamps) else 0
    sim1 = dict(probe.sim)
    return {
        "rss": rss_slopes(rss),
        "real_time_factor_per_minute": rtf_per_minute(probe.clock, soak0, soak1),
        "slipped_s": round(float(sim1["slipped_s"]) - float(sim0["slipped_s"]), 3),
        "chunk_overruns": int(sim1["chunk_overruns"]) - int(sim0["chunk_overruns"]),
        "motor_supply_losses": int(sim1["motor_supply_losses"]) - int(sim0["motor_supply_losses"]),
        "joint_states_received": int(len(stamps)),
        "joint_states_dropped": max(0, expected - len(stamps)),
    }


def _storm(probe: Probe, storm_s: float) -> dict:
    """Random setpoints at STORM_RATE_HZ for ``storm_s``: the drive's ramps and the clock."""
    sim0 = dict(probe.sim)
    supply0 = len(probe.supply)
    storm0 = time.monotonic()
    sent, rng = 0, random.Random(11)
    while time.monotonic() < storm0 + storm_s:
        probe.setpoints.publish(probe.Float64(data=rng.uniform(0.0, MAX_HZ)))
        sent += 1
        if sent % _STORM_SPIN_EVERY == 0:  # spinning after every message would cap the rate
            probe.client.executor.spin_once(timeout_sec=0.0)
        time.sleep(max(0.0, storm0 + sent / STORM_RATE_HZ - time.monotonic()))
    storm1 = time.monotonic()
    probe.spin_for(1.0)
    clock = [c for c in probe.clock if storm0 <= c[0] <= storm1]
    sim1 = dict(probe.sim)
    return {
        "setpoints_sent": sent,
        "rate_hz": round(sent / (storm1 - storm0), 1),
        "ramp": ramp_check(probe.supply[supply0:]),
        "drive_state": probe.drive.get("state", ""),
        "drive_fault": probe.drive.get("fault", ""),
        "real_time_factor": rtf_per_minute(clock, storm0, storm1),
        "slipped_s": round(float(sim1["slipped_s"]) - float(sim0["slipped_s"]), 3),
        "clock_monotonic": bool(np.all(np.diff([c[1] for c in clock]) >= 0.0)),
    }


def run(minutes: float, storm_s: float) -> dict:
    from conveyor_twin.nodes.client import session

    tmp = Path(tempfile.mkdtemp(prefix="conveyor_soak_"))
    rrd = tmp / "soak.rrd"
    up_err = open(tmp / "up.err", "w")
    env = dict(os.environ, ROS_DOMAIN_ID=private_domain_id())
    # started through lifetime: a soak killed outright takes its twin with it
    up = subprocess.Popen(
        lifetime.command(
            [
                sys.executable,
                "-m",
                "conveyor_twin.cli.main",
                "up",
                "--idle",
                "--params",
                str(_params(tmp)),
                "--rerun",
                f"save={rrd}",
            ]
        ),
        cwd=ROOT,
        env=env,
        stdout=subprocess.DEVNULL,
        stderr=up_err,
    )
    os.environ["ROS_DOMAIN_ID"] = env["ROS_DOMAIN_ID"]
    result: dict = {
        "minutes": minutes,
        "storm_s": storm_s,
        "ros_domain_id": env["ROS_DOMAIN_ID"],
        "directory": str(tmp),
    }
    try:
        with session(timeout_s=60.0, name="soak_probe") as client:
            probe = Probe(client)
            assert client.trigger(I.DRIVE_SERVICES["start"]).success
            client.send_setpoint(SETPOINT_HZ)
            probe.spin_for(10.0)  # warm-up: discovery, JIT, the drive takes over
            result["soak"] = _soak(probe, up, minutes)
            result["storm"] = _storm(probe, storm_s)
        result["recording_bytes"] = rrd.stat().st_size if rrd.exists() else 0
        result["load_average"] = os.getloadavg()
    finally:
        up.send_signal(signal.SIGINT)
        result["up_exit_status"] = up.wait(timeout=120)
        up_err.close()
    # the recording (MiBs a minute) and the twin's stderr are kept only when something went wrong
    result["directory_kept"] = result["up_exit_status"] != 0
    if not result["directory_kept"]:
        shutil.rmtree(tmp, ignore_errors=True)
    return result


def _summary(r: dict) -> str:
    s, st = r["soak"], r["storm"]
    load = ", ".join(f"{x:.1f}" for x in r["load_average"])
    lines = [f"soak {r['minutes']:g} min (load {load}):"]
    for name, v in s["rss"].items():
        lines.append(
            f"  {name:14s} RSS {v['rss_mib_end']:7.1f} MiB, "
            f"slope {v['rss_slope_kib_per_min']:+8.1f} kiB/min"
        )
    lines.append(
        f"  real-time factor per minute {s['real_time_factor_per_minute']}; "
        f"slipped {s['slipped_s']} s, "
        f"{s['chunk_overruns']} chunk overruns, {s['motor_supply_losses']} lost supplies"
    )
    lines.append(
        f"  joint_states: {s['joint_states_received']} received, "
        f"{s['joint_states_dropped']} dropped"
    )
    ramp = st["ramp"]
    lines.append(
        f"storm {r['storm_s']:g} s: {st['setpoints_sent']} setpoints at {st['rate_hz']} Hz; "
        f"output rate max +{ramp['max_rise_hz_s']} / -{ramp['max_fall_hz_s']} Hz/s "
        f"(limits {ramp['limit_rise_hz_s']:g} / {ramp['limit_fall_hz_s']:g}), "
        f"{ramp['violations']} violations over {ramp['samples']} samples; "
        f"drive {st['drive_state']} {st['drive_fault']}; RTF {st['real_time_factor']}, slipped "
        f"{st['slipped_s']} s, clock monotonic {st['clock_monotonic']}"
    )
    lines.append(
        f"recording {r['recording_bytes'] / 2**20:.1f} MiB; up exit status {r['up_exit_status']}"
        + (f"; its stderr and recording kept in {r['directory']}" if r["directory_kept"] else "")
    )
    return "\n".join(lines)


def main(argv=None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument(
        "--minutes",
        type=positive_float,
        default=10.0,
        help="soak length, wall minutes (default 10)",
    )
    parser.add_argument(
        "--storm-s",
        type=positive_float,
        default=60.0,
        help="storm length, wall seconds (default 60)",
    )
    parser.add_argument("--json", action="store_true", help="print one JSON object on stdout")
    parser.add_argument("--out", metavar="FILE", help="also write the JSON object to FILE")
    parser.add_argument("--overwrite", action="store_true", help="replace an existing --out FILE")
    args = parser.parse_args(argv)
    if args.out:
        from conveyor_twin.errors import ConfigError
        from conveyor_twin.output_files import check_replaceable

        try:
            check_replaceable(args.out, args.overwrite, "pass --overwrite")
        except ConfigError as exc:
            print(f"soak: error: {exc}", file=sys.stderr)
            return 2
    r = run(args.minutes, args.storm_s)
    print(_summary(r), file=sys.stderr)
    if args.out:
        Path(args.out).write_text(json.dumps(r, indent=1) + "\n")
    if args.json:
        print(json.dumps(r))
    st = r["storm"]
    return 1 if st["ramp"]["violations"] or st["drive_fault"] or not st["clock_monotonic"] else 0


if __name__ == "__main__":
    sys.exit(main())
