"""conveyor-twin status: one screen (or one JSON object) of the running twin's state, from its
diagnostics and a window of its topics."""

from __future__ import annotations

import json
import math
import sys
import time
from typing import Any

from conveyor_twin.cli.client_session import add_client_command
from conveyor_twin.cli.common import positive_float
from conveyor_twin.nodes import interface as I
from conveyor_twin.nodes.client import TwinClient, TwinUnreachable


def add_parser(sub) -> None:
    p = add_client_command(sub, "status", "one screen of the running twin's state", _status)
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
