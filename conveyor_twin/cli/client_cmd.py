"""Clients of a running twin: set-frequency, start, stop, reset-fault, set-feed-mass, status.

Each joins the ROS graph of the environment (ROS_DOMAIN_ID ...), does one thing with a timeout and
leaves. A twin that does not answer in time is one line on stderr and exit status 1; a request the
twin refuses (a bad feed mass, a drive that cannot start) is its reason on stderr and exit status 2.
"""
from __future__ import annotations

import math
import os
import sys
import time
from typing import Any, Callable

from conveyor_twin.cli.common import non_negative_float, positive_float

SIM_NODE = "sim_node"
DRIVE_NODE = "drive_node"
#: the /diagnostics status names of the nodes (``<node>: <what>``)
STATUS_NAMES = {"sim": f"{SIM_NODE}: simulation", "drive": f"{DRIVE_NODE}: VFD", "analysis": "analysis_node: camera"}
_TRIGGERS = {"start": "drive/start", "stop": "drive/stop", "reset-fault": "drive/reset_fault"}


class TwinUnreachable(Exception):
    """The twin (or the part of it asked) did not answer in time."""


class TwinClient:
    """The client side of the twin's interfaces on a node the caller owns (the CLI, the tests)."""

    def __init__(self, node, executor, timeout_s: float = 5.0):
        self.node = node
        self.executor = executor
        self.timeout_s = timeout_s
        self._parameter_clients: dict[str, Any] = {}

    def spin_until(self, condition: Callable[[], bool], timeout_s: float | None = None) -> bool:
        deadline = time.monotonic() + (self.timeout_s if timeout_s is None else timeout_s)
        while not condition():
            left = deadline - time.monotonic()
            if left <= 0.0:
                return False
            self.executor.spin_once(timeout_sec=min(left, 0.05))
        return True

    def _result(self, future, what: str):
        if not self.spin_until(future.done):
            raise TwinUnreachable(f"{what} did not answer within {self.timeout_s:g} s")
        return future.result()

    def trigger(self, service: str):
        """Call a std_srvs/Trigger service; the response (success, message)."""
        from std_srvs.srv import Trigger

        client = self.node.create_client(Trigger, service)
        try:
            if not self.spin_until(client.service_is_ready):
                raise TwinUnreachable(f"no {service} service within {self.timeout_s:g} s")
            return self._result(client.call_async(Trigger.Request()), service)
        finally:
            self.node.destroy_client(client)

    def _parameters(self, node_name: str):
        from rclpy.parameter_client import AsyncParameterClient

        client = self._parameter_clients.get(node_name)
        if client is None:
            client = self._parameter_clients[node_name] = AsyncParameterClient(self.node, node_name)
        if not self.spin_until(client.services_are_ready):
            raise TwinUnreachable(f"{node_name} has no parameter services within {self.timeout_s:g} s")
        return client

    def get_parameters(self, node_name: str, names: list[str]) -> dict[str, Any]:
        from rclpy.parameter import parameter_value_to_python

        response = self._result(self._parameters(node_name).get_parameters(names), f"{node_name}/get_parameters")
        return {n: parameter_value_to_python(v) for n, v in zip(names, response.values)}

    def set_parameter(self, node_name: str, name: str, value: Any):
        """Set one parameter; the SetParametersResult (successful, reason)."""
        from rclpy.parameter import Parameter

        response = self._result(self._parameters(node_name).set_parameters([Parameter(name, value=value)]),
                                f"{node_name}/set_parameters")
        return response.results[0]

    def send_setpoint(self, frequency_hz: float) -> None:
        """Publish drive/frequency_setpoint (latched, as the drive subscribes) and wait until it is acked."""
        from rclpy.duration import Duration
        from rclpy.qos import DurabilityPolicy, QoSProfile, ReliabilityPolicy
        from std_msgs.msg import Float64

        latched = QoSProfile(depth=1, reliability=ReliabilityPolicy.RELIABLE,
                             durability=DurabilityPolicy.TRANSIENT_LOCAL)
        publisher = self.node.create_publisher(Float64, "drive/frequency_setpoint", latched)
        try:
            if not self.spin_until(lambda: publisher.get_subscription_count() > 0):
                raise TwinUnreachable(f"nothing subscribes drive/frequency_setpoint within {self.timeout_s:g} s")
            publisher.publish(Float64(data=frequency_hz))
            if not publisher.wait_for_all_acked(Duration(seconds=self.timeout_s)):
                raise TwinUnreachable(f"the setpoint was not acknowledged within {self.timeout_s:g} s")
        finally:
            self.node.destroy_publisher(publisher)


class _Session:
    """rclpy context + a short-lived node for one CLI command."""

    def __init__(self, timeout_s: float):
        self.timeout_s = timeout_s

    def __enter__(self) -> TwinClient:
        import rclpy
        from rclpy.executors import SingleThreadedExecutor

        rclpy.init(args=[sys.argv[0]])
        self._node = rclpy.create_node(f"conveyor_twin_client_{os.getpid()}")
        self._executor = SingleThreadedExecutor()
        self._executor.add_node(self._node)
        return TwinClient(self._node, self._executor, self.timeout_s)

    def __exit__(self, *exc) -> None:
        import rclpy

        self._executor.remove_node(self._node)
        self._node.destroy_node()
        rclpy.try_shutdown()


# --- commands -------------------------------------------------------------------------------------

def add_parser(sub) -> None:
    def command(name: str, help_text: str, run: Callable, description: str | None = None):
        p = sub.add_parser(name, help=help_text, description=description or help_text)
        p.add_argument("--timeout", type=positive_float, default=5.0, metavar="S",
                       help="how long to wait for the twin, s (default 5)")
        p.set_defaults(run=_guarded(run))
        return p

    p = command("set-frequency", "send the drive a frequency setpoint", _set_frequency,
                "Publish drive/frequency_setpoint. With --unit rad_s the value is the synchronous speed, "
                "converted with the drive's pole_pairs (read from drive_node).")
    p.add_argument("value", type=non_negative_float, help="setpoint (Hz, or rad/s with --unit rad_s)")
    p.add_argument("--unit", choices=("hz", "rad_s"), default="hz", help="unit of VALUE (default hz)")
    for name, service in _TRIGGERS.items():
        command(name, f"call {service} on the drive", _trigger)
    p = command("set-feed-mass", "change the feed mass of the running simulation", _set_feed_mass,
                "Set sim_node's feed_mass_kg through the parameter service; a refusal prints the reason "
                "and exits 2.")
    p.add_argument("kg", type=float, help="total feed mass, kg (the sim node judges the value)")
    p = command("status", "one screen of the running twin's state", _status)
    p.add_argument("--watch", action="store_true", help="refresh until Ctrl-C")
    p.add_argument("--window", type=positive_float, default=1.0, metavar="S",
                   help="wall seconds of topics averaged per screen (default 1)")


def _guarded(run: Callable) -> Callable:
    def wrapper(args) -> int:
        try:
            with _Session(args.timeout) as client:
                return run(args, client)
        except TwinUnreachable as exc:
            print(f"conveyor-twin {args.command}: error: {exc}: is the twin running? "
                  "(start it with `conveyor-twin up`)", file=sys.stderr)
            return 1
    return wrapper


def _refused(args, reason: str) -> int:
    print(f"conveyor-twin {args.command}: refused: {reason}", file=sys.stderr)
    return 2


def _set_frequency(args, client: TwinClient) -> int:
    drive = client.get_parameters(DRIVE_NODE, ["pole_pairs", "max_frequency_hz"])
    pole_pairs, max_hz = drive["pole_pairs"], drive["max_frequency_hz"]
    if args.unit == "rad_s":
        frequency_hz = args.value * pole_pairs / (2.0 * math.pi)
    else:
        frequency_hz = args.value
    client.send_setpoint(frequency_hz)
    speed = 2.0 * math.pi * frequency_hz / pole_pairs
    note = f"; the drive clamps it to max_frequency_hz {max_hz:g} Hz" if frequency_hz > max_hz else ""
    print(f"frequency setpoint {frequency_hz:.6g} Hz sent (synchronous speed {speed:.6g} rad/s with "
          f"{pole_pairs} pole pairs){note}")
    return 0


def _trigger(args, client: TwinClient) -> int:
    response = client.trigger(_TRIGGERS[args.command])
    if not response.success:
        return _refused(args, response.message)
    print(response.message)
    return 0


def _set_feed_mass(args, client: TwinClient) -> int:
    result = client.set_parameter(SIM_NODE, "feed_mass_kg", float(args.kg))
    if not result.successful:
        return _refused(args, result.reason)
    print(f"feed_mass_kg = {args.kg:g} kg set on {SIM_NODE} (applied at its next chunk)")
    return 0


# --- status ---------------------------------------------------------------------------------------

class _Observer:
    """Subscriptions behind ``status``: the latest diagnostics of each node and a window of samples."""

    def __init__(self, node):
        from diagnostic_msgs.msg import DiagnosticArray
        from geometry_msgs.msg import TwistStamped, Vector3Stamped
        from rclpy.qos import QoSProfile, ReliabilityPolicy
        from sensor_msgs.msg import JointState
        from std_msgs.msg import Float64

        sensor = QoSProfile(depth=1000, reliability=ReliabilityPolicy.BEST_EFFORT)
        self.status: dict[str, dict[str, Any]] = {}
        self.clear()
        by_name = {v: k for k, v in STATUS_NAMES.items()}

        def on_diagnostics(msg):
            for s in msg.status:
                if s.name in by_name:
                    level = ord(s.level) if isinstance(s.level, bytes) else int(s.level)  # rclpy: a byte
                    self.status[by_name[s.name]] = {"level": level, "message": s.message,
                                                    **{kv.key: kv.value for kv in s.values}}

        node.create_subscription(DiagnosticArray, "/diagnostics", on_diagnostics, 10)
        node.create_subscription(Vector3Stamped, "trough/displacement",
                                 lambda m: self.trough.append((m.vector.x, m.vector.z)), sensor)
        node.create_subscription(TwistStamped, "feed/velocity", lambda m: self.feed.append(m.twist.linear.x), sensor)
        node.create_subscription(JointState, "joint_states", self._on_joints, sensor)
        node.create_subscription(Float64, "drive/output_frequency", lambda m: setattr(self, "output_hz", m.data),
                                 sensor)
        node.create_subscription(Vector3Stamped, "analysis/vibration",
                                 lambda m: setattr(self, "vibration", (m.vector.x, m.vector.y, m.vector.z)), sensor)
        node.create_subscription(TwistStamped, "analysis/transport_velocity",
                                 lambda m: setattr(self, "transport", m.twist.linear.x), sensor)
        self.output_hz = self.vibration = self.transport = None

    def clear(self) -> None:
        self.trough: list[tuple[float, float]] = []
        self.feed: list[float] = []
        self.speeds: tuple[float, float] | None = None

    def _on_joints(self, msg) -> None:
        v = dict(zip(msg.name, msg.velocity))
        if "vibrator_1" in v and "vibrator_2" in v:
            self.speeds = (v["vibrator_1"], v["vibrator_2"])


def _fmt(value, spec: str, unit: str = "") -> str:
    try:
        return f"{float(value):{spec}}{unit}"
    except (TypeError, ValueError):
        return "-"


_LEVELS = {0: "OK", 1: "WARN", 2: "ERROR", 3: "STALE"}


def status_screen(obs: _Observer) -> str:
    """The status text from what ``obs`` has collected."""
    import numpy as np

    sim, drive, analysis = (obs.status.get(k, {}) for k in ("sim", "drive", "analysis"))
    lines = []
    if sim:
        lines.append(f"simulation  {sim.get('state', '?')}, t = {_fmt(sim.get('sim_time_s'), '.3f', ' s')}, "
                     f"real-time factor {_fmt(sim.get('real_time_factor'), '.3f')} "
                     f"(target {sim.get('target_real_time_factor', '-')}), lag {_fmt(sim.get('lag_s'), '.3f', ' s')}"
                     f" [{_LEVELS.get(sim['level'], '?')}: {sim['message']}]")
        lines.append(f"feed        {_fmt(sim.get('feed_mass_kg'), 'g', ' kg')}, "
                     f"excitation {sim.get('excitation_n', '-')} N")
    else:
        lines.append("simulation  no diagnostics from sim_node")
    if drive:
        fault = drive.get("fault") or "none"
        lines.append(f"drive       {drive.get('state', '?')}, output {_fmt(obs.output_hz, '.3f', ' Hz')} "
                     f"(reference {_fmt(drive.get('reference_hz'), '.3f', ' Hz')}), synchronous speed "
                     f"{_fmt(drive.get('synchronous_speed_rad_s'), '.2f', ' rad/s')}, fault {fault} "
                     f"[{_LEVELS.get(drive['level'], '?')}: {drive['message']}]")
    else:
        lines.append("drive       no diagnostics from drive_node")
    if obs.speeds is not None:
        lines.append(f"vibrators   {obs.speeds[0]:.2f} / {obs.speeds[1]:.2f} rad/s")
    if obs.trough:
        xz = np.array(obs.trough)
        # single-sided amplitude of a harmonic rectilinear motion from its RMS over the window
        rms_amplitude = math.sqrt(2.0 * float(xz.var(axis=0).sum()))
        line = f"trough      amplitude {rms_amplitude * 1e3:.4f} mm (RMS x sqrt 2 over {len(xz)} samples)"
        if obs.vibration is not None:
            f, a, d = obs.vibration
            line += f"; camera: {a * 1e3:.4f} mm at {d:.1f} deg, {f:.3f} Hz"
        lines.append(line)
    if obs.feed or obs.transport is not None:
        parts = []
        if obs.feed:
            parts.append(f"mean particle velocity {float(np.mean(obs.feed)):.4f} m/s over {len(obs.feed)} samples")
        if obs.transport is not None:
            parts.append(f"camera estimate {obs.transport:.4f} m/s")
        lines.append("transport   " + "; ".join(parts))
    if analysis:
        lines.append(f"analysis    [{_LEVELS.get(analysis['level'], '?')}: {analysis['message']}]")
    return "\n".join(lines)


def _status(args, client: TwinClient) -> int:
    obs = _Observer(client.node)
    # Both report once per second or so; a missing one is shown as missing after the timeout.
    client.spin_until(lambda: "sim" in obs.status and "drive" in obs.status)
    if not obs.status:
        raise TwinUnreachable(f"no /diagnostics from {SIM_NODE} or {DRIVE_NODE} within {args.timeout:g} s")
    try:
        while True:
            obs.clear()
            client.spin_until(lambda: False, args.window)
            screen = status_screen(obs)
            if not args.watch:
                print(screen)
                return 0
            sys.stdout.write("\033[H\033[J" + time.strftime("%H:%M:%S  ") + "conveyor-twin status --watch "
                             "(Ctrl-C ends)\n" + screen + "\n")
            sys.stdout.flush()
    except KeyboardInterrupt:
        return 0

