"""A stand-in for the running twin: publishes every topic viz_node reads, with known signals.

Used by test/test_viz_recording.py and benchmarks/viz_screenshot.py. It is named ``sim_node``
(so viz_node reads its parameters, diagnostics and parameter events as the real sim's) and
publishes at the sim's rates in simulation time (trough/displacement, eliminator/tau,
feed/velocity 1000 Hz; joint_states, feed/particles 200 Hz), plus the drive's and analysis' topics,
all stamped with simulation time, which advances at ``--rtf`` times wall time:

    trough  x = A cos(beta) sin(w t),  z = A sin(beta) sin(w t)      (A, w: --amplitude, --omega)
    tau     = TAU_RATIO * A sin(w t - TAU_PHASE)
    feed    v = V_MEAN + V_SWING sin(w t), the particles' common velocity:
            particles x = column x + V_MEAN t + V_SWING (1 - cos(w t)) / w
    feed_mass_kg: --feed-mass, changed to --feed-mass-2 at --change-at (a real parameter change)

It waits until viz_node subscribes to every topic (the 1000 Hz topics only with
``--wait-fast-topics``), and ``--match-delay`` more, before simulation time starts, prints one JSON
line (what it published) on stdout at the end, and exits 0.

    python benchmarks/viz_synthetic_twin.py --duration 4 --rtf 0.5
"""

from __future__ import annotations

import argparse
import json
import math
import sys
import time

import rclpy
from builtin_interfaces.msg import Time
from diagnostic_msgs.msg import DiagnosticArray, DiagnosticStatus, KeyValue
from geometry_msgs.msg import (
    Point32,
    PolygonStamped,
    Pose,
    PoseArray,
    TwistStamped,
    Vector3,
    Vector3Stamped,
)
from rclpy.executors import ExternalShutdownException
from rclpy.node import Node
from rclpy.parameter import Parameter
from rclpy.qos import qos_profile_sensor_data
from sensor_msgs.msg import JointState
from std_msgs.msg import Float64, Header

from conveyor_twin.cli.common import non_negative_float, positive_float
from conveyor_twin.nodes import interface as I
from conveyor_twin.params.sim import SIM_PARAMS
from conveyor_twin.params.spec import load_node_params
from conveyor_twin.physics.layout import JOINT_NAMES
from conveyor_twin.viz.schematic import Geometry

BETA = math.radians(30.0)
TAU_RATIO = 4.0
TAU_PHASE = 0.3
V_MEAN = 0.35
V_SWING = 0.2
PITCH_AMPLITUDE = 2e-4
FAST_HZ = 1000
SLOW_DIVIDER = 5  # joint_states, feed/particles: 200 Hz
OUTPUT_DIVIDER = 20  # drive/output_frequency: 50 Hz
ANALYSIS_DIVIDER = 100  # analysis/vibration, analysis/transport_velocity: 10 Hz
CHART_DIVIDER = 250  # analysis/spectrum, analysis/characteristic: 4 Hz
POLE_PAIRS = 1
SPECTRUM_BINS = 64
#: viz_node reads these only with fast_topics
OPTIONAL_TOPICS = ("trough/displacement", "eliminator/tau", "feed/velocity")
_LATCHED = I.latched_qos()
#: every topic it publishes: name -> (message type, QoS), as the twin's nodes publish them
TOPICS = {
    "trough/displacement": (Vector3Stamped, qos_profile_sensor_data),
    "eliminator/tau": (JointState, qos_profile_sensor_data),
    "feed/velocity": (TwistStamped, qos_profile_sensor_data),
    "feed/particles": (PoseArray, qos_profile_sensor_data),
    "joint_states": (JointState, 10),
    "drive/frequency_setpoint": (Float64, _LATCHED),
    "drive/output_frequency": (Float64, 10),
    "drive/motor_supply": (JointState, _LATCHED),
    "analysis/vibration": (Vector3Stamped, 10),
    "analysis/transport_velocity": (TwistStamped, 10),
    "analysis/spectrum": (PolygonStamped, 10),
    "analysis/characteristic": (PolygonStamped, 10),
    "/diagnostics": (DiagnosticArray, 10),
}


def _stamp(t: float) -> Time:
    sec = math.floor(t)
    return Time(sec=sec, nanosec=round((t - sec) * 1e9))


class SyntheticTwin(Node):
    def __init__(self, args):
        super().__init__("sim_node")
        self.a = args
        shipped = load_node_params(SIM_PARAMS, "sim_node")
        for name in Geometry.SIM_PARAMETERS:
            self.declare_parameter(name, shipped[name])
        self.declare_parameter("feed_mass_kg", args.feed_mass)
        self.H = shipped["feed_surface_height_m"]
        self.d = shipped["column_spacing_m"]
        self.pubs = {
            name: self.create_publisher(msg_type, name, qos)
            for name, (msg_type, qos) in TOPICS.items()
        }
        self.frequency_hz = args.omega * POLE_PAIRS / (2.0 * math.pi)
        self.k = 0
        self.n_end = round(args.duration * FAST_HZ)
        self.start_wall: float | None = None
        self.matched_wall: float | None = None
        self.changed = False
        self.characteristic: list[Point32] = []
        self.counts = {name: 0 for name in self.pubs}
        self.done = False
        self.create_timer(0.005, self.tick)
        self.create_timer(1.0, self.diagnostics)

    def publish(self, name: str, msg) -> None:
        self.pubs[name].publish(msg)
        self.counts[name] += 1

    def subscribed(self) -> bool:
        optional = () if self.a.wait_fast_topics else OPTIONAL_TOPICS
        return all(
            p.get_subscription_count() > 0 for name, p in self.pubs.items() if name not in optional
        )

    def tick(self) -> None:
        if self.done:
            return
        if self.start_wall is None:
            if not self.subscribed():
                self.matched_wall = None
                return
            # A writer sees the reader before the reader sees the writer: a best-effort reader
            # would lose the first samples, so give discovery a moment to finish both ways.
            if self.matched_wall is None:
                self.matched_wall = time.monotonic()
            if time.monotonic() - self.matched_wall < self.a.match_delay:
                return
            self.start_wall = time.monotonic()
            self.publish("drive/frequency_setpoint", Float64(data=self.frequency_hz))
            w_ss = 2.0 * math.pi * self.frequency_hz / POLE_PAIRS
            self.publish(
                "drive/motor_supply",
                JointState(
                    header=_header(0.0),
                    name=["synchronous_speed", "breakdown_speed"],
                    velocity=[w_ss, 0.9 * w_ss],
                ),
            )
        target = min(
            self.n_end, math.floor(self.a.rtf * (time.monotonic() - self.start_wall) * FAST_HZ)
        )
        while self.k <= target:
            self.sample(self.k)
            self.k += 1
        if self.k > self.n_end:
            self.done = True

    def sample(self, k: int) -> None:
        a = self.a
        t = k / FAST_HZ
        w = a.omega
        s, c = math.sin(w * t), math.cos(w * t)
        A = a.amplitude
        h = _header(t)
        x, z = A * math.cos(BETA) * s, A * math.sin(BETA) * s
        tau = TAU_RATIO * A * math.sin(w * t - TAU_PHASE)
        self.publish("trough/displacement", Vector3Stamped(header=h, vector=_vec(x, 0.0, z)))
        self.publish(
            "eliminator/tau",
            JointState(
                header=h,
                name=["eliminator_tau"],
                position=[tau],
                velocity=[TAU_RATIO * A * w * math.cos(w * t - TAU_PHASE)],
                effort=[320002.0 * tau],
            ),
        )
        v = TwistStamped(header=h)
        v.twist.linear.x = V_MEAN + V_SWING * s
        self.publish("feed/velocity", v)
        if k % SLOW_DIVIDER == 0:
            self.publish(
                "joint_states",
                JointState(
                    header=h,
                    name=list(JOINT_NAMES),
                    position=[x, z, PITCH_AMPLITUDE * s, w * t, w * t + 0.5, tau],
                    velocity=[
                        A * math.cos(BETA) * w * c,
                        A * math.sin(BETA) * w * c,
                        PITCH_AMPLITUDE * w * c,
                        w,
                        w,
                        0.0,
                    ],
                ),
            )
            poses = PoseArray(header=h)
            poses.header.frame_id = "conveyor_base"
            for column in range(5):
                for layer in range(4):
                    p = Pose()
                    p.position.x = (column - 2) * self.d + V_MEAN * t + V_SWING * (1.0 - c) / w
                    p.position.z = (
                        self.H + layer * 0.01 + (0.002 * max(0.0, s) if layer == 3 else 0.0)
                    )
                    poses.poses.append(p)
            self.publish("feed/particles", poses)
        if k % OUTPUT_DIVIDER == 0:
            self.publish("drive/output_frequency", Float64(data=self.frequency_hz))
        if k % ANALYSIS_DIVIDER == 0:
            self.publish(
                "analysis/vibration",
                Vector3Stamped(header=h, vector=_vec(w / (2 * math.pi), A, math.radians(30.0))),
            )
            tv = TwistStamped(header=h)
            tv.twist.linear.x = V_MEAN
            self.publish("analysis/transport_velocity", tv)
        if k % CHART_DIVIDER == 0:
            f0 = w / (2 * math.pi)
            spectrum = PolygonStamped(header=h)
            bins = [50.0 * i / SPECTRUM_BINS for i in range(SPECTRUM_BINS)]
            spectrum.polygon.points = [
                Point32(x=f, y=A * math.exp(-(((f - f0) / 1.5) ** 2))) for f in bins
            ]
            self.publish("analysis/spectrum", spectrum)
            # a ramp-down seen by the camera: one more point each time, from w downwards
            omega_i = w - 2.0 * len(self.characteristic)
            self.characteristic.append(
                Point32(x=omega_i, y=A / (1.0 + ((omega_i - w) / 20.0) ** 2))
            )
            ch = PolygonStamped(header=h)
            ch.polygon.points = list(self.characteristic)
            self.publish("analysis/characteristic", ch)
        if not self.changed and t >= a.change_at:
            self.changed = True
            self.set_parameters([Parameter("feed_mass_kg", value=a.feed_mass_2)])

    def diagnostics(self) -> None:
        if self.start_wall is None or self.done:
            return
        msg = DiagnosticArray(header=_header(self.k / FAST_HZ))
        msg.status = [
            DiagnosticStatus(
                level=DiagnosticStatus.OK,
                name="/sim_node: simulation",
                message="running",
                values=[KeyValue(key="real_time_factor", value=f"{self.a.rtf:.3f}")],
            )
        ]
        self.publish("/diagnostics", msg)


def _header(t: float) -> Header:
    return Header(stamp=_stamp(t), frame_id="conveyor_base")


def _vec(x, y, z) -> Vector3:
    return Vector3(x=float(x), y=float(y), z=float(z))


def main(argv=None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    for flag, kind, default, text in (
        ("--duration", positive_float, 4.0, "simulated seconds to publish"),
        ("--rtf", positive_float, 0.5, "simulated seconds per wall second"),
        ("--amplitude", positive_float, 2.5e-3, "trough amplitude A along beta, m"),
        ("--omega", positive_float, 166.0, "vibration (vibrator) speed w, rad/s"),
        ("--feed-mass", positive_float, 1.0, "feed mass before the change, kg"),
        ("--feed-mass-2", positive_float, 2.0, "feed mass after the change, kg"),
        ("--change-at", non_negative_float, 2.0, "simulation time of the feed mass change, s"),
        ("--wait-subscribers", positive_float, 30.0, "give up after this many wall seconds"),
        (
            "--match-delay",
            non_negative_float,
            1.0,
            "wall seconds between every topic having its subscriber and the first sample",
        ),
        ("--hold", non_negative_float, 1.0, "wall seconds to stay up after the last sample"),
    ):
        parser.add_argument(flag, type=kind, default=default, help=text)
    parser.add_argument(
        "--wait-fast-topics",
        action="store_true",
        help="also wait for subscribers of " + " and ".join(OPTIONAL_TOPICS),
    )
    args, ros_args = parser.parse_known_args(argv)
    rclpy.init(args=[sys.argv[0], *ros_args])
    node = SyntheticTwin(args)
    deadline = time.monotonic() + args.wait_subscribers
    try:
        return _run(node, args, deadline)
    except (KeyboardInterrupt, ExternalShutdownException):
        return 0
    finally:
        node.destroy_node()
        rclpy.try_shutdown()


def _run(node: SyntheticTwin, args, deadline: float) -> int:
    while not node.done:
        rclpy.spin_once(node, timeout_sec=0.05)
        if node.start_wall is None and time.monotonic() > deadline:
            print(
                "viz_synthetic_twin: error: viz_node did not subscribe to every topic",
                file=sys.stderr,
            )
            return 1
    end = time.monotonic() + args.hold
    while time.monotonic() < end:
        rclpy.spin_once(node, timeout_sec=0.05)
    print(
        json.dumps(
            {
                "duration_s": args.duration,
                "amplitude_m": args.amplitude,
                "omega_rad_s": args.omega,
                "beta_rad": BETA,
                "tau_ratio": TAU_RATIO,
                "tau_phase_rad": TAU_PHASE,
                "v_mean_m_s": V_MEAN,
                "v_swing_m_s": V_SWING,
                "pitch_amplitude_rad": PITCH_AMPLITUDE,
                "frequency_hz": node.frequency_hz,
                "rtf": args.rtf,
                "feed_mass_kg": args.feed_mass,
                "feed_mass_2_kg": args.feed_mass_2,
                "change_at_s": args.change_at,
                "characteristic_points": len(node.characteristic),
                "counts": node.counts,
            }
        ),
        flush=True,
    )
    return 0


if __name__ == "__main__":
    sys.exit(main())
