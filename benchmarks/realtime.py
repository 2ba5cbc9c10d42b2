"""Does the live twin keep real time? sim + drive + analysis, as `conveyor-twin up --no-viz` starts
them.

    .venv/bin/python benchmarks/realtime.py [--duration 60] [--params FILE] [--with-viz]
        [--real-time-factor F] [--presynchronised] [--runs N] [--json]

``--runs N`` measures N runs in turn, each with a twin of its own, and adds their medians
(realtime_report.median_of): with --json, ``{"runs": [report, ...], "median": {...}}``.

``--with-viz`` adds the visualisation node, recording to a temporary .rrd file (its default
decimation; removed with the run), to measure what the viewer costs the twin.
``--real-time-factor 0`` measures the fast-forward: sim_node's ``real_time_factor`` is set
(through its parameter service) before the drive starts, and the achieved factor is what the twin
reached.

Starts the twin on a private ROS domain (localhost), starts the drive and sends 50.93 Hz (160 rad/s
synchronous with 2 pole pairs; the shipped 10 s ramp, so most of the run is at the working point),
then samples /clock against the wall clock every 0.1 s for ``--duration`` seconds after a warm-up.
Reports the achieved real-time factor (overall and per 10 s), the lag of simulation time behind
the wall-clock schedule and its trend, sim_node's own diagnostics (overruns, schedule slips) and
the CPU each node used (psutil), in cores (1.0 = one core busy), which code the nodes ran (this
checkout, its commit), the analysis node's camera record restarts during the window (a restart
means lost samples) and the median (and spread) of the analysis estimates stamped ``SETTLED_S``
to ``SETTLED_S + ESTIMATES_S`` of simulation time after the setpoint was sent.

``--presynchronised`` starts the twin at the working point instead (a scenario whose ``start``
is the drive at 50.93 Hz, so ``up`` starts the vibrators at 160 rad/s with the drive running):
after a ramp from rest the estimates' stretch is still in the vibrators' pull-in, whose course a
few milliseconds of difference in the ramp shift, so only a
settled machine shows whether fast-forward and real time estimate the same.
"""

from __future__ import annotations

import argparse
import json
import os
import random
import shutil
import signal
import subprocess
import sys
import tempfile
import time
from pathlib import Path

from private_domain import private_domain_id
from realtime_report import code_ran, median_of, print_median, print_report
from up_processes import node_processes

from conveyor_twin import lifetime
from conveyor_twin.cli.common import finite_float, non_negative_float, positive_int
from conveyor_twin.cli.up_nodes import NODES

ROOT = Path(__file__).resolve().parent.parent
SETPOINT_HZ = 50.93
WARM_UP_S = 5.0
SAMPLE_PERIOD_S = 0.1
SEGMENT_S = 10.0
#: simulation seconds after the setpoint before the estimates count (ramp 10 s, then settling),
#: and the stretch they are taken from: the same simulated stretch whatever the factor reached
#: (the machine is lightly damped and still drifts there)
SETTLED_S = 20.0
ESTIMATES_S = 10.0
#: the shortest window measured: a rate needs samples (every SAMPLE_PERIOD_S) to span it
MIN_DURATION_S = 1.0


def _presynchronised_scenario(directory: str) -> str:
    """A scenario that only starts the twin at the working point (``up --scenario`` then sets
    the nodes' initial speed and frequency as for any scenario's ``start``)."""
    out = Path(directory) / "presynchronised.yaml"
    out.write_text(f"name: working point\nstart: {{drive_hz: {SETPOINT_HZ}}}\nduration_s: 0.1\n")
    return str(out)


def _twin_stopped(up, log, when: str) -> str:
    """What to say when the twin (``up``) ended on its own: its status and its last line."""
    log.flush()
    log.seek(0)
    lines = [line.strip() for line in log.read().splitlines() if line.strip()]
    return f"the twin exited with status {up.returncode} {when}: " + (
        lines[-1] if lines else "no output"
    )


def main(argv=None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument(
        "--duration",
        type=finite_float,
        default=60.0,
        help=f"measured wall seconds (default 60, at least {MIN_DURATION_S:g})",
    )
    parser.add_argument(
        "--params", metavar="FILE", help="parameters file passed to `conveyor-twin up`"
    )
    parser.add_argument(
        "--with-viz", action="store_true", help="also run viz_node (saving to a temporary .rrd)"
    )
    parser.add_argument(
        "--real-time-factor",
        type=non_negative_float,
        metavar="F",
        help="sim_node's real_time_factor for the run (0: as fast as possible; "
        "default: the shipped value)",
    )
    parser.add_argument(
        "--presynchronised",
        action="store_true",
        help="start at the working point (vibrators at speed, drive running) instead of at rest",
    )
    parser.add_argument(
        "--runs",
        type=positive_int,
        default=1,
        help="runs, one twin each, in turn; more than one adds their medians (default 1)",
    )
    parser.add_argument("--json", action="store_true", help="print one JSON object")
    args = parser.parse_args(argv)
    if args.duration < MIN_DURATION_S:
        parser.error(
            f"--duration {args.duration:g} is not allowed; allowed: >= {MIN_DURATION_S:g} wall s"
        )
    if args.params is not None and not os.path.isfile(args.params):
        parser.error(f"--params {args.params}: no such file")
    os.environ["ROS_DOMAIN_ID"] = private_domain_id()
    os.environ["ROS_AUTOMATIC_DISCOVERY_RANGE"] = "LOCALHOST"
    # each run starts its own twin: one run's start-up or warm-up does not help the next
    reports = [_measure(args) for _ in range(args.runs)]
    if args.json:
        out = reports[0] if args.runs == 1 else {"runs": reports, "median": median_of(reports)}
        json.dump(out, sys.stdout)
        sys.stdout.write("\n")
    else:
        for n, report in enumerate(reports, 1):
            if args.runs > 1:
                print(f"run {n} of {args.runs}:")
            print_report(report)
        if args.runs > 1:
            print_median(median_of(reports))
    return 0


def _measure(args: argparse.Namespace) -> dict:
    """One run: the twin started, measured for --duration wall s and stopped; its report."""
    import numpy as np
    import psutil
    from diagnostic_msgs.msg import DiagnosticArray
    from geometry_msgs.msg import TwistStamped, Vector3Stamped
    from rosgraph_msgs.msg import Clock

    from conveyor_twin.nodes import interface as I
    from conveyor_twin.nodes.client import session

    # the run's scenario and recording (megabytes a run), removed with the run
    work = tempfile.mkdtemp(prefix="realtime_")
    # the twin's own output, for the one line that says why it stopped if it does
    log = tempfile.NamedTemporaryFile("w+", prefix="realtime_up_", suffix=".log")
    params = [] if args.params is None else ["--params", os.path.abspath(args.params)]
    start = ["--scenario", _presynchronised_scenario(work)] if args.presynchronised else ["--idle"]
    viz = (
        ["--rerun", "save=" + os.path.join(work, "realtime.rrd")]
        if args.with_viz
        else ["--no-viz"]
    )
    nodes = [name for name, _ in NODES if args.with_viz or name != "viz_node"]
    # own TCP ports (Modbus, Rerun): twins of tests running beside it use the shipped ones
    ports = ["--port-offset", str(random.randint(100, 900))]
    # started through lifetime: a benchmark killed outright takes its twin with it
    up = subprocess.Popen(
        lifetime.command(
            [sys.executable, "-m", "conveyor_twin.cli.main", "up", *start, *viz, *params, *ports]
        ),
        cwd=ROOT,
        stdout=log,
        stderr=subprocess.STDOUT,
    )
    try:
        with session(timeout_s=60.0, name="realtime_benchmark") as client:
            node = client.node
            latest = {}
            diagnostics = []

            camera = []
            estimates = {"vibration": [], "transport": []}

            def on_diagnostics(msg):
                for s in msg.status:
                    if s.name == "/sim_node: simulation":
                        diagnostics.append({kv.key: kv.value for kv in s.values})
                    elif s.name == "/analysis_node: camera":
                        camera.append({kv.key: kv.value for kv in s.values})

            node.create_subscription(
                Vector3Stamped,
                "analysis/vibration",
                lambda m: estimates["vibration"].append(
                    (I.seconds(m.header.stamp), m.vector.x, m.vector.y, np.degrees(m.vector.z))
                ),
                100,
            )
            node.create_subscription(
                TwistStamped,
                "analysis/transport_velocity",
                lambda m: estimates["transport"].append(
                    (I.seconds(m.header.stamp), m.twist.linear.x)
                ),
                100,
            )

            node.create_subscription(
                Clock, "/clock", lambda m: latest.update(t=I.seconds(m.clock)), 10
            )
            node.create_subscription(DiagnosticArray, "/diagnostics", on_diagnostics, 10)
            client.spin_until(lambda: "t" in latest or up.poll() is not None, 120.0)
            if up.poll() is not None:
                raise SystemExit(f"realtime: {_twin_stopped(up, log, 'before its /clock')}")
            if "t" not in latest:
                raise SystemExit("realtime: no /clock within 120 s")
            # fast-forwarding, the estimates' stretch passes within 2 s of wall time after the
            # setpoint: a probe that has not met the analysis by then misses all of it
            estimate_topics = ("analysis/vibration", "analysis/transport_velocity")
            if not client.spin_until(
                lambda: all(node.count_publishers(n) for n in estimate_topics), 60.0
            ):
                raise SystemExit("realtime: analysis_node's estimates not seen within 60 s")
            if args.real_time_factor is not None:
                result = client.set_parameter(
                    "sim_node", "real_time_factor", float(args.real_time_factor)
                )
                if not result.successful:
                    raise SystemExit(f"realtime: real_time_factor refused: {result.reason}")
            if not client.trigger("drive/start").success:
                raise SystemExit("realtime: the drive did not start")
            client.send_setpoint(SETPOINT_HZ)
            settled_from = latest["t"] + SETTLED_S
            children = node_processes(up.pid, nodes)
            code = code_ran(ROOT, children)
            client.spin_until(lambda: False, WARM_UP_S)

            me = psutil.Process()
            cpu0 = {name: p.cpu_times() for name, p in children.items()}
            cpu0["benchmark"] = me.cpu_times()
            restarts0 = int(camera[-1]["record_restarts"]) if camera else 0
            samples = []
            start = time.monotonic()
            next_sample = start
            while time.monotonic() < start + args.duration:
                client.spin_until(lambda: time.monotonic() >= next_sample, SAMPLE_PERIOD_S)
                samples.append((time.monotonic(), latest["t"]))
                next_sample += SAMPLE_PERIOD_S
                if up.poll() is not None:
                    raise SystemExit(f"realtime: {_twin_stopped(up, log, 'while measured')}")
            wall = time.monotonic() - start
            cpu1 = {name: p.cpu_times() for name, p in children.items()}
            cpu1["benchmark"] = me.cpu_times()
    finally:
        up.send_signal(signal.SIGINT)
        up.wait(timeout=60)
        log.close()
        shutil.rmtree(work, ignore_errors=True)

    w, t = (np.array(c) for c in zip(*samples))
    w -= w[0]
    lag = w - (
        t - t[0]
    )  # wall seconds the simulation is behind a schedule that started with the window
    segments = []
    for lo in np.arange(0.0, w[-1] - 1e-9, SEGMENT_S):
        seg = (w >= lo) & (w <= lo + SEGMENT_S)
        if seg.sum() > 2:
            segments.append(float((t[seg][-1] - t[seg][0]) / (w[seg][-1] - w[seg][0])))
    last = diagnostics[-1] if diagnostics else {}

    def taken(t_s):
        return settled_from <= t_s <= settled_from + ESTIMATES_S

    vibration = np.array([e[1:] for e in estimates["vibration"] if taken(e[0])]).reshape(-1, 3)
    transport = np.array([e[1] for e in estimates["transport"] if taken(e[0])])

    def spread(values, digits):
        if len(values) == 0:
            return None
        return {
            "median": round(float(np.median(values)), digits),
            "std": round(float(np.std(values)), digits),
        }

    result = {
        "duration_s": round(wall, 3),
        "sim_time_advanced_s": round(float(t[-1] - t[0]), 4),
        "real_time_factor": round(float((t[-1] - t[0]) / w[-1]), 4),
        "real_time_factor_per_10s": [round(v, 4) for v in segments],
        "lag_end_s": round(float(lag[-1]), 4),
        "lag_trend_s_per_s": round(float(np.polyfit(w, lag, 1)[0]), 5),
        "sim_chunk_overruns": int(last.get("chunk_overruns", -1)),
        "sim_schedule_slipped_s": float(last.get("slipped_s", "nan")),
        "camera_record_restarts": (int(camera[-1]["record_restarts"]) - restarts0)
        if camera
        else None,
        "presynchronised": args.presynchronised,
        "estimates_after_s": [SETTLED_S, SETTLED_S + ESTIMATES_S],
        "motor_supply_losses": int(last.get("motor_supply_losses", -1)),
        # fast-forwarding, the sim waits for a drive that falls behind (runner/drive_lead.py)
        "sim_drive_waits": int(last.get("drive_waits", -1)),
        "sim_drive_wait_s": float(last.get("drive_wait_s", "nan")),
        "vibration_estimates": len(vibration),
        "frequency_hz": spread(vibration[:, 0], 4),
        "amplitude_m": spread(vibration[:, 1], 8),
        "direction_deg": spread(vibration[:, 2], 3),
        "transport_velocity_m_s": spread(transport, 5),
        "cpu_cores": {
            name: round((sum(cpu1[name][:2]) - sum(cpu0[name][:2])) / wall, 3) for name in cpu1
        },
        "twin_cpu_cores": round(
            sum(sum(cpu1[n][:2]) - sum(cpu0[n][:2]) for n in children) / wall, 3
        ),
        # the cost of one simulated second: comparable between runs that reach different factors
        "cpu_core_s_per_sim_s": {
            n: round(float(sum(cpu1[n][:2]) - sum(cpu0[n][:2])) / float(t[-1] - t[0]), 3)
            for n in children
        }
        if t[-1] > t[0]
        else None,
        "code": code,
        "machine_cores": psutil.cpu_count(),
        "load_average_1min": round(os.getloadavg()[0], 2),
    }
    return result


if __name__ == "__main__":
    sys.exit(main())
