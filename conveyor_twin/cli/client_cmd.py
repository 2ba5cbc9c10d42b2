"""Clients of a running twin: the drive, the simulation's world control, parameters and status.

Each joins the ROS graph of the environment (ROS_DOMAIN_ID ...) in the twin's namespace
(``--namespace``, default ``$ROS_NAMESPACE``), does one thing with a timeout and leaves. A twin
that does not answer in time is one line on stderr and exit status 1; a request the twin refuses (a
bad feed mass, a drive that cannot start, an unknown parameter) is its reason on stderr and exit 2.
"""

from __future__ import annotations

import json
import math
import sys
import time
from typing import Any, Callable

from conveyor_twin.cli.common import add_namespace_argument, non_negative_float, positive_float
from conveyor_twin.nodes import interface as I
from conveyor_twin.nodes.client import TwinClient, TwinUnreachable, session

_COMMANDS = {**I.DRIVE_SERVICES, **I.SIM_SERVICES}
#: rcl_interfaces/ParameterType values -> the words ros2 param uses
_TYPE_NAMES = {
    1: "bool",
    2: "integer",
    3: "double",
    4: "string",
    5: "byte array",
    6: "bool array",
    7: "integer array",
    8: "double array",
    9: "string array",
}
_DOUBLE, _DOUBLE_ARRAY = 3, 8


def add_parser(sub) -> None:
    def command(name: str, help_text: str, run: Callable, description: str | None = None):
        p = sub.add_parser(name, help=help_text, description=description or help_text)
        p.add_argument(
            "--timeout",
            type=positive_float,
            default=5.0,
            metavar="S",
            help="how long to wait for the twin, s (default 5)",
        )
        add_namespace_argument(p)
        p.set_defaults(run=_guarded(run))
        return p

    p = command(
        "set-frequency",
        "send the drive a frequency setpoint",
        _set_frequency,
        "Publish drive/frequency_setpoint. With --unit rad_s the value is the synchronous speed, "
        "converted with the drive's pole_pairs (read from drive_node).",
    )
    p.add_argument(
        "value", type=non_negative_float, help="setpoint (Hz, or rad/s with --unit rad_s)"
    )
    p.add_argument(
        "--unit", choices=("hz", "rad_s"), default="hz", help="unit of VALUE (default hz)"
    )
    for name, service in I.DRIVE_SERVICES.items():
        command(name, f"call {service} on the drive", _trigger)
    for name, service in I.SIM_SERVICES.items():
        if name != "step":
            command(name, f"call {service} on the simulation", _trigger)
    p = command(
        "step",
        "advance the paused simulation",
        _step,
        "Call sim/step: one chunk (chunk_duration_s), or as many chunks as fill --duration.",
    )
    p.add_argument(
        "--duration",
        type=positive_float,
        metavar="S",
        help="simulated seconds to advance (rounded to whole chunks; default one chunk)",
    )
    p = command(
        "set-rtf",
        "set the simulation's real-time factor",
        _set_rtf,
        "Set sim_node's real_time_factor (0 = as fast as possible).",
    )
    p.add_argument("factor", type=non_negative_float, help="target real-time factor")
    p = command(
        "set-feed-mass",
        "change the feed mass of the running simulation",
        _set_feed_mass,
        "Set sim_node's feed_mass_kg through the parameter service; a refusal prints the reason "
        "and exits 2.",
    )
    p.add_argument("kg", type=float, help="total feed mass, kg (the sim node judges the value)")
    p = command(
        "param",
        "list, get, set or describe a node's parameters (as ros2 param)",
        _param,
        "The twin nodes' parameters through their parameter services. VALUE is read as YAML "
        "(1.0 double, 2 integer, true bool, [1.0, 2.0] array, text string); an integer is taken "
        "as a double where the parameter is one.",
    )
    p.add_argument("verb", choices=("list", "get", "set", "describe"))
    p.add_argument(
        "node",
        metavar="NODE",
        help="node name (sim_node, drive_node, ...; relative to --namespace)",
    )
    p.add_argument("name", nargs="?", metavar="NAME", help="parameter name (get, set, describe)")
    p.add_argument("value", nargs="?", metavar="VALUE", help="new value (set)")
    p = command("status", "one screen of the running twin's state", _status)
    p.add_argument("--watch", action="store_true", help="refresh until Ctrl-C")
    p.add_argument(
        "--json", action="store_true", help="print one JSON object instead of the screen"
    )
    p.add_argument(
        "--window",
        type=positive_float,
        default=1.0,
        metavar="S",
        help="wall seconds of topics averaged per screen (default 1)",
    )


def _guarded(run: Callable) -> Callable:
    def wrapper(args) -> int:
        try:
            with session(args.namespace, args.timeout) as client:
                return run(args, client)
        except TwinUnreachable as exc:
            where = f" in namespace {args.namespace}" if args.namespace else ""
            print(
                f"conveyor-twin {args.command}: error: {exc}: is the twin running{where}? "
                "(start it with `conveyor-twin up`)",
                file=sys.stderr,
            )
            return 1

    return wrapper


def _refused(args, reason: str) -> int:
    print(f"conveyor-twin {args.command}: refused: {reason}", file=sys.stderr)
    return 2


def _usage(args, message: str) -> int:
    print(f"conveyor-twin {args.command}: error: {message}", file=sys.stderr)
    return 2


def _set_frequency(args, client: TwinClient) -> int:
    drive = client.get_parameters(I.DRIVE_NODE, ["pole_pairs", "max_frequency_hz"])
    pole_pairs, max_hz = drive["pole_pairs"], drive["max_frequency_hz"]
    if args.unit == "rad_s":
        frequency_hz = args.value * pole_pairs / (2.0 * math.pi)
    else:
        frequency_hz = args.value
    client.send_setpoint(frequency_hz)
    speed = 2.0 * math.pi * frequency_hz / pole_pairs
    note = (
        f"; the drive clamps it to max_frequency_hz {max_hz:g} Hz" if frequency_hz > max_hz else ""
    )
    print(
        f"frequency setpoint {frequency_hz:.6g} Hz sent (synchronous speed {speed:.6g} rad/s with "
        f"{pole_pairs} pole pairs){note}"
    )
    return 0


def _trigger(args, client: TwinClient) -> int:
    response = client.trigger(_COMMANDS[args.command])
    if not response.success:
        return _refused(args, response.message)
    print(response.message)
    return 0


def _step(args, client: TwinClient) -> int:
    chunks = 1
    if args.duration is not None:
        chunk_s = client.get_parameters(I.SIM_NODE, ["chunk_duration_s"])["chunk_duration_s"]
        chunks = max(1, round(args.duration / chunk_s))
    for _ in range(chunks):
        response = client.trigger(I.SIM_SERVICES["step"])
        if not response.success:
            return _refused(args, response.message)
    print(response.message + (f" ({chunks} chunks)" if chunks > 1 else ""))
    return 0


def _set_sim_parameter(args, client: TwinClient, name: str, value: float, unit: str = "") -> int:
    result = client.set_parameter(I.SIM_NODE, name, value)
    if not result.successful:
        return _refused(args, result.reason)
    print(f"{name} = {value:g}{unit} set on {client.fqn(I.SIM_NODE)} (applied at its next chunk)")
    return 0


def _set_rtf(args, client: TwinClient) -> int:
    return _set_sim_parameter(args, client, "real_time_factor", float(args.factor))


def _set_feed_mass(args, client: TwinClient) -> int:
    return _set_sim_parameter(args, client, "feed_mass_kg", float(args.kg), " kg")


# --- param ---------------------------------------------------------------------------------------


def _param(args, client: TwinClient) -> int:
    if args.verb == "list":
        if args.name is not None:
            return _usage(args, "param list takes only NODE")
        for name in client.list_parameters(args.node):
            print(name)
        return 0
    if args.name is None:
        return _usage(args, f"param {args.verb} needs NODE and NAME")
    if (args.verb == "set") != (args.value is not None):
        return _usage(
            args,
            "param set needs NODE NAME VALUE"
            if args.verb == "set"
            else f"param {args.verb} takes NODE NAME only",
        )
    # rclpy answers an undeclared name with no descriptor at all (or one of type NOT_SET)
    descriptor = next(iter(client.describe_parameters(args.node, [args.name])), None)
    if descriptor is None or descriptor.type == 0:
        return _refused(
            args,
            f"parameter '{args.name}' is not declared on {client.fqn(args.node)} "
            f"(see `conveyor-twin param list {args.node}`)",
        )
    if args.verb == "get":
        value = client.get_parameters(args.node, [args.name])[args.name]
        print(f"{args.name} = {_show(value)} ({_TYPE_NAMES.get(descriptor.type, '?')})")
        return 0
    if args.verb == "describe":
        print(describe_text(descriptor))
        return 0
    value = _typed(args.value, descriptor.type)
    result = client.set_parameter(args.node, args.name, value)
    if not result.successful:
        return _refused(args, result.reason)
    print(f"{args.name} = {_show(value)} set on {client.fqn(args.node)}")
    return 0


def _typed(text: str, declared_type: int) -> Any:
    """VALUE as ros2 param reads it (YAML), an integer widened where a double is declared."""
    import yaml

    try:
        value = yaml.safe_load(text)
    except yaml.YAMLError:
        value = text
    if value is None:
        value = text
    if declared_type == _DOUBLE and isinstance(value, int) and not isinstance(value, bool):
        return float(value)
    if declared_type == _DOUBLE_ARRAY and isinstance(value, list):
        return [float(v) if isinstance(v, int) and not isinstance(v, bool) else v for v in value]
    return value


def _show(value: Any) -> str:
    return json.dumps(value) if isinstance(value, (list, str)) else repr(value)


def describe_text(d) -> str:
    """A ParameterDescriptor in the layout of ``ros2 param describe``."""
    lines = [
        f"Parameter name: {d.name}",
        f"  Type: {_TYPE_NAMES.get(d.type, '?')}",
        f"  Description: {d.description}",
        "  Constraints:",
    ]
    if d.read_only:
        lines.append("    Read only: true")
    for r in d.floating_point_range:
        lines += [f"    Min value: {r.from_value!r}", f"    Max value: {r.to_value!r}"]
    for r in d.integer_range:
        lines += [f"    Min value: {r.from_value}", f"    Max value: {r.to_value}"]
    if d.additional_constraints:
        lines.append(f"    {d.additional_constraints}")
    return "\n".join(lines)


# --- status --------------------------------------------------------------------------------------


class _Observer:
    """Subscriptions behind ``status``: the latest diagnostics of each node and a window of
    samples."""

    def __init__(self, client: TwinClient):
        from diagnostic_msgs.msg import DiagnosticArray
        from geometry_msgs.msg import TwistStamped, Vector3Stamped
        from sensor_msgs.msg import JointState
        from std_msgs.msg import Float64

        node = client.node
        sensor = I.sensor_qos(1000)
        self.status: dict[str, dict[str, Any]] = {}
        self.clear()
        # only this twin's statuses: the names carry the fully qualified node name
        by_name = {I.status_name(client.fqn(n), what): n for n, what in I.STATUS_WHAT.items()}

        def on_diagnostics(msg):
            for s in msg.status:
                if s.name in by_name:
                    level = (
                        ord(s.level) if isinstance(s.level, bytes) else int(s.level)
                    )  # rclpy: a byte
                    self.status[by_name[s.name]] = {
                        "level": level,
                        "message": s.message,
                        **{kv.key: kv.value for kv in s.values},
                    }

        node.create_subscription(DiagnosticArray, I.DIAGNOSTICS, on_diagnostics, 10)
        node.create_subscription(
            Vector3Stamped,
            I.TROUGH_DISPLACEMENT,
            lambda m: self.trough.append((m.vector.x, m.vector.z)),
            sensor,
        )
        node.create_subscription(
            TwistStamped, I.FEED_VELOCITY, lambda m: self.feed.append(m.twist.linear.x), sensor
        )
        node.create_subscription(JointState, I.JOINT_STATES, self._on_joints, sensor)
        node.create_subscription(
            Float64, I.OUTPUT_FREQUENCY, lambda m: setattr(self, "output_hz", m.data), sensor
        )
        node.create_subscription(
            Vector3Stamped,
            I.VIBRATION,
            lambda m: setattr(self, "vibration", (m.vector.x, m.vector.y, m.vector.z)),
            sensor,
        )
        node.create_subscription(
            TwistStamped,
            I.TRANSPORT_VELOCITY,
            lambda m: setattr(self, "transport", m.twist.linear.x),
            sensor,
        )
        self.output_hz = self.vibration = self.transport = None

    def clear(self) -> None:
        self.trough: list[tuple[float, float]] = []
        self.feed: list[float] = []
        self.speeds: tuple[float, float] | None = None

    def _on_joints(self, msg) -> None:
        v = dict(zip(msg.name, msg.velocity))
        if all(j in v for j in I.VIBRATOR_JOINTS):
            self.speeds = tuple(v[j] for j in I.VIBRATOR_JOINTS)

    def trough_amplitude_m(self) -> float | None:
        """Single-sided amplitude of a harmonic rectilinear motion from its RMS over the window."""
        import numpy as np

        if not self.trough:
            return None
        return math.sqrt(2.0 * float(np.array(self.trough).var(axis=0).sum()))

    def mean_feed_velocity_m_s(self) -> float | None:
        return sum(self.feed) / len(self.feed) if self.feed else None


def _fmt(value, spec: str, unit: str = "") -> str:
    try:
        return f"{float(value):{spec}}{unit}"
    except (TypeError, ValueError):
        return "-"


def _number(value) -> float | None:
    try:
        number = float(value)
    except (TypeError, ValueError):
        return None
    return number if math.isfinite(number) else None


_LEVELS = {0: "OK", 1: "WARN", 2: "ERROR", 3: "STALE"}


def status_json(obs: _Observer, namespace: str) -> dict[str, Any]:
    """What ``status --json`` prints: SI units in the key names, null where nothing was heard."""
    sim, drive = obs.status.get(I.SIM_NODE, {}), obs.status.get(I.DRIVE_NODE, {})
    camera = obs.vibration
    return {
        "namespace": namespace,
        "sim_state": sim.get("state"),
        "sim_time_s": _number(sim.get("sim_time_s")),
        "real_time_factor": _number(sim.get("real_time_factor")),
        "target_real_time_factor": _number(sim.get("target_real_time_factor")),
        "drive_state": drive.get("state"),
        "drive_fault": drive.get("fault") or None,
        "drive_reference_hz": _number(drive.get("reference_hz")),
        "drive_output_hz": _number(
            obs.output_hz if obs.output_hz is not None else drive.get("output_frequency_hz")
        ),
        "synchronous_speed_rad_s": _number(drive.get("synchronous_speed_rad_s")),
        "vibrator_speeds_rad_s": list(obs.speeds) if obs.speeds is not None else None,
        "feed_mass_kg": _number(sim.get("feed_mass_kg")),
        "excitation_n": _number(sim.get("excitation_n")),
        "trough_amplitude_m": obs.trough_amplitude_m(),
        "transport_velocity_m_s": obs.mean_feed_velocity_m_s(),
        "camera_frequency_hz": camera[0] if camera else None,
        "camera_amplitude_m": camera[1] if camera else None,
        "camera_direction_rad": camera[2] if camera else None,
        "camera_transport_velocity_m_s": obs.transport,
    }


def status_screen(obs: _Observer) -> str:
    """The status text from what ``obs`` has collected."""
    sim, drive, analysis = (
        obs.status.get(k, {}) for k in (I.SIM_NODE, I.DRIVE_NODE, I.ANALYSIS_NODE)
    )
    lines = []
    if sim:
        lines.append(
            f"simulation  {sim.get('state', '?')}, t = "
            f"{_fmt(sim.get('sim_time_s'), '.3f', ' s')}, real-time factor "
            f"{_fmt(sim.get('real_time_factor'), '.3f')} (target "
            f"{sim.get('target_real_time_factor', '-')}), lag "
            f"{_fmt(sim.get('lag_s'), '.3f', ' s')} [{_LEVELS.get(sim['level'], '?')}: "
            f"{sim['message']}]"
        )
        lines.append(
            f"feed        {_fmt(sim.get('feed_mass_kg'), 'g', ' kg')}, "
            f"excitation {sim.get('excitation_n', '-')} N"
        )
    else:
        lines.append(f"simulation  no diagnostics from {I.SIM_NODE}")
    if drive:
        fault = drive.get("fault") or "none"
        lines.append(
            f"drive       {drive.get('state', '?')}, output {_fmt(obs.output_hz, '.3f', ' Hz')} "
            f"(reference {_fmt(drive.get('reference_hz'), '.3f', ' Hz')}), synchronous speed "
            f"{_fmt(drive.get('synchronous_speed_rad_s'), '.2f', ' rad/s')}, fault {fault} "
            f"[{_LEVELS.get(drive['level'], '?')}: {drive['message']}]"
        )
    else:
        lines.append(f"drive       no diagnostics from {I.DRIVE_NODE}")
    if obs.speeds is not None:
        lines.append(f"vibrators   {obs.speeds[0]:.2f} / {obs.speeds[1]:.2f} rad/s")
    amplitude = obs.trough_amplitude_m()
    if amplitude is not None:
        line = (
            f"trough      amplitude {amplitude * 1e3:.4f} mm "
            f"(RMS x sqrt 2 over {len(obs.trough)} samples)"
        )
        if obs.vibration is not None:
            f, a, d = obs.vibration
            line += f"; camera: {a * 1e3:.4f} mm at {math.degrees(d):.1f} deg, {f:.3f} Hz"
        lines.append(line)
    if obs.feed or obs.transport is not None:
        parts = []
        if obs.feed:
            parts.append(
                f"mean particle velocity {obs.mean_feed_velocity_m_s():.4f} m/s over "
                f"{len(obs.feed)} samples"
            )
        if obs.transport is not None:
            parts.append(f"camera estimate {obs.transport:.4f} m/s")
        lines.append("transport   " + "; ".join(parts))
    if analysis:
        lines.append(f"analysis    [{_LEVELS.get(analysis['level'], '?')}: {analysis['message']}]")
    return "\n".join(lines)


def _status(args, client: TwinClient) -> int:
    obs = _Observer(client)
    # Both report once per second or so; a missing one is shown as missing after the timeout.
    client.spin_until(lambda: I.SIM_NODE in obs.status and I.DRIVE_NODE in obs.status)
    if not obs.status:
        raise TwinUnreachable(
            f"no /diagnostics from {client.fqn(I.SIM_NODE)} or {client.fqn(I.DRIVE_NODE)} "
            f"within {args.timeout:g} s"
        )
    try:
        while True:
            obs.clear()
            client.spin_until(lambda: False, args.window)
            screen = (
                json.dumps(status_json(obs, client.namespace)) if args.json else status_screen(obs)
            )
            if not args.watch:
                print(screen)
                return 0
            if args.json:
                print(screen, flush=True)  # one object a line: a stream a program can read
                continue
            sys.stdout.write(
                "\033[H\033[J" + time.strftime("%H:%M:%S  ") + "conveyor-twin status --watch "
                "(Ctrl-C ends)\n" + screen + "\n"
            )
            sys.stdout.flush()
    except KeyboardInterrupt:
        return 0
