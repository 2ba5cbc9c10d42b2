"""drive_node: the variable-frequency drive of the twin (thin ROS wrapper around
``drive.vfd.Vfd``).

Subscribes ``drive/frequency_setpoint`` (Hz; from latched and volatile publishers alike) and
``joint_states`` (vibrator speeds, for stall supervision; from the twin's sim_node its batched
twin, ``nodes/batched.BatchedInput``); publishes ``drive/output_frequency`` and
``drive/motor_supply`` (w_ss, w_ut) on the node clock at ``update_rate_hz`` while they change,
every ``heartbeat_period_s`` while they hold (the supply is the sim's heartbeat), and
``/diagnostics``; serves ``drive/start``, ``drive/stop``, ``drive/reset_fault``. /diagnostics is
STALE while simulation time stands still (``clock_timeout_s``).
With ``modbus_enabled`` the same drive is also served over Modbus TCP (``drive.modbus_server``;
register map: docs/modbus.md). Interfaces: docs/architecture.md.
"""

from __future__ import annotations

import collections
import math
import time
from typing import Any

from diagnostic_msgs.msg import DiagnosticArray, DiagnosticStatus
from rclpy.clock import Clock, ClockType
from sensor_msgs.msg import JointState
from std_msgs.msg import Float64
from std_srvs.srv import Trigger

from conveyor_twin.drive import modbus_server
from conveyor_twin.drive.shared_vfd import SharedVfd
from conveyor_twin.drive.setpoint import SetpointError
from conveyor_twin.drive.vfd import DriveState, Vfd
from conveyor_twin.drive.vfd_config import VfdConfig
from conveyor_twin.log_throttle import ThrottledWarnings
from conveyor_twin.nodes import interface as I
from conveyor_twin.nodes.batched import BatchedInput
from conveyor_twin.nodes import node_main
from conveyor_twin.nodes.ros_params import declare_and_read, on_change
from conveyor_twin.nodes.twin_node import TwinNode
from conveyor_twin.params.drive import DRIVE_PARAMS
from conveyor_twin.runner.samples import JOINT_STATE_COLUMNS
from conveyor_twin.watchdog.clock import ClockWatchdog

NODE_NAME = I.DRIVE_NODE

#: setpoints remembered to drop the second delivery of one from a latched writer (it reaches both
#: readers)
_SEEN_SETPOINTS = 32


class DriveNode(TwinNode):
    def __init__(self, defaults: dict[str, Any] | None = None):
        super().__init__(NODE_NAME)
        values = declare_and_read(self, node_main.with_defaults(DRIVE_PARAMS, defaults))
        # Shared: the Modbus server thread uses the same drive (drive/shared_vfd.py says why a
        # lock).
        self._vfd = SharedVfd(Vfd(VfdConfig.from_params(values)))
        if values["initial_frequency_hz"] > 0.0:
            self._vfd.start_at(values["initial_frequency_hz"])
        on_change(self, DRIVE_PARAMS, lambda changes: self._vfd.reconfigure(**changes))
        self._last_tick = None
        self._last_sent = self._sent_output = None  # node time and values of the last outputs
        self._heartbeat_ns = int(round(values["heartbeat_period_s"] * 1e9))
        self._m_frequency = Float64()
        self._m_supply = JointState(name=list(I.SUPPLY_NAMES))
        self._reference_band = None

        self._pub_frequency = self.create_publisher(Float64, I.OUTPUT_FREQUENCY, 10)
        self._pub_supply = self.create_publisher(JointState, I.MOTOR_SUPPLY, I.latched_qos())
        self._pub_diagnostics = self.create_publisher(DiagnosticArray, I.DIAGNOSTICS, 10)
        self._seen_setpoints: collections.deque = collections.deque(maxlen=_SEEN_SETPOINTS)
        # a publisher may send refused setpoints as fast as it likes: as Modbus requests, throttled
        self._setpoint_warnings = ThrottledWarnings(self.get_logger())
        # A latched reader does not match a volatile writer (what `ros2 topic pub`, a PLC bridge
        # and a plain publisher use), so the setpoint has a second, volatile reader; a latched
        # writer matches both.
        for qos in (I.latched_qos(), I.reliable_qos(10)):
            self.create_subscription(Float64, I.FREQUENCY_SETPOINT, self._on_setpoint_message, qos)
        BatchedInput(self, {"joint_state": self._on_joint_table}).spec(
            "joint_state", JointState, I.JOINT_STATES, 10, self._on_joint_states
        )
        for command in (self._vfd.start, self._vfd.stop, self._vfd.reset_fault):
            service = I.DRIVE_SERVICES[command.__name__.replace("_", "-")]
            self.create_service(Trigger, service, self._service(command))

        self.create_timer(1.0 / values["update_rate_hz"], self._tick)
        self._clock_watch = ClockWatchdog(values["clock_timeout_s"], time.monotonic())
        # Wall clock: health reports must keep coming when simulation time stalls.
        self.create_timer(
            values["diagnostics_period_s"],
            self._publish_diagnostics,
            clock=Clock(clock_type=ClockType.STEADY_TIME),
        )
        c = self._vfd.config
        state = (
            f"running at {self._vfd.output_frequency_hz:g} Hz"
            if self._vfd.running
            else "stopped (call drive/start)"
        )
        self.get_logger().info(
            f"VFD ready: {c.min_frequency_hz:g}-{c.max_frequency_hz:g} Hz, "
            f"accel {c.accel_time_s:g} s, decel {c.decel_time_s:g} s, "
            f"skip bands {[list(b) for b in c.bands]} Hz, {c.pole_pairs} pole pairs; "
            f"{state}"
        )
        self._modbus = modbus_server.start_from_params(self._vfd, self.get_logger(), values)

    # --- inputs ----------------------------------------------------------------------------------
    def _on_setpoint_message(self, msg: Float64, info) -> None:
        key = (info["source_timestamp"], info["publication_sequence_number"])
        if key in self._seen_setpoints:
            return
        self._seen_setpoints.append(key)
        self._on_setpoint(msg)

    def _on_setpoint(self, msg: Float64) -> None:
        try:
            result = self._vfd.set_reference(msg.data)
        except SetpointError as exc:
            self._setpoint_warnings.warning(str(exc))
            return
        c = self._vfd.config
        if result.clamped:
            self._setpoint_warnings.warning(
                f"frequency setpoint {result.requested_hz:g} Hz is above max_frequency_hz "
                f"{c.max_frequency_hz:g} Hz; clamped to {result.reference_hz:g} Hz"
            )
        band = c.skip_band_containing(result.reference_hz)
        # Once per band entered: a slow sweep sends many references through the same band.
        if band is not None and band != self._reference_band:
            self.get_logger().info(
                f"frequency setpoint {result.reference_hz:g} Hz lies in the skip band "
                f"[{band[0]:g}, {band[1]:g}] Hz; the output is held at the band edge"
            )
        self._reference_band = band

    def _on_joint_states(self, msg: JointState) -> None:
        self._measure(
            {
                name: abs(msg.velocity[i])
                for i, name in enumerate(msg.name)
                if name in I.VIBRATOR_JOINTS
                and i < len(msg.velocity)
                and math.isfinite(msg.velocity[i])
            }
        )

    def _on_joint_table(self, table) -> None:
        # the drive keeps only the latest measurement: the chunk's last sample is what counts
        last = dict(zip(JOINT_STATE_COLUMNS, table[-1].tolist()))
        self._measure(
            {
                name: abs(last[f"{name}_velocity"])
                for name in I.VIBRATOR_JOINTS
                if math.isfinite(last[f"{name}_velocity"])
            }
        )

    def _measure(self, speeds: dict[str, float]) -> None:
        if speeds:
            # The slower motor is the one nearer to stalling.
            self._vfd.measure_speed(min(speeds.values()))
        if self._modbus is not None and len(speeds) == len(I.VIBRATOR_JOINTS):
            self._modbus.measure_vibrator_speeds(*(speeds[name] for name in I.VIBRATOR_JOINTS))

    def _service(self, command):
        def callback(request, response):
            outcome = command()
            response.success = outcome.success
            response.message = outcome.message
            # Two call sites: rclpy refuses one call site logging at different severities.
            if outcome.success:
                self.get_logger().info(f"{command.__name__}: {outcome.message}")
            else:
                self.get_logger().warn(f"{command.__name__}: {outcome.message}")
            return response

        return callback

    # --- outputs ---------------------------------------------------------------------------------
    def _tick(self) -> None:
        now = self.get_clock().now()
        if now.nanoseconds == 0:
            return  # use_sim_time and no /clock yet: there is no time to ramp over
        last, self._last_tick = self._last_tick, now
        # First tick, or simulation time went backwards (sim reset): no interval to integrate.
        dt = 0.0 if last is None or now < last else (now - last).nanoseconds * 1e-9
        fault_before = self._vfd.fault
        self._vfd.step(dt)
        if self._vfd.fault is not None and fault_before is None:
            self.get_logger().error(
                f"fault '{self._vfd.fault.value}': {self._vfd.fault_detail}; output off "
                "(motors coast), call drive/reset_fault"
            )
        v = self._vfd
        output = (v.output_frequency_hz, v.synchronous_speed_rad_s, v.breakdown_speed_rad_s)
        sent = self._last_sent
        # an unchanged output is a heartbeat: it need not go out at every update
        if (
            sent is not None
            and output == self._sent_output
            and not now < sent
            and (now - sent).nanoseconds < self._heartbeat_ns
        ):
            return
        self._last_sent, self._sent_output = now, output
        self._m_frequency.data = output[0]
        self._pub_frequency.publish(self._m_frequency)
        supply = self._m_supply
        supply.header.stamp = now.to_msg()
        supply.velocity = list(output[1:])
        self._pub_supply.publish(supply)

    def _publish_diagnostics(self) -> None:
        v = self._vfd
        state = v.state
        if state is DriveState.FAULT:
            level, message = DiagnosticStatus.ERROR, f"fault: {v.fault.value}"
        elif v.running and v.reference_hz > v.config.max_frequency_hz:
            level, message = DiagnosticStatus.WARN, f"{state.value}, reference clamped to maximum"
        elif v.held_at_skip_band:
            level, message = DiagnosticStatus.WARN, f"{state.value}, held at a skip band edge"
        elif v.running and v.output_frequency_hz > 0.0 and v.measured_speed_rad_s is None:
            level, message = (
                DiagnosticStatus.WARN,
                f"{state.value}, no vibrator speed: stall supervision suspended",
            )
        else:
            level, message = DiagnosticStatus.OK, state.value
        now_s = self.get_clock().now().nanoseconds * 1e-9
        clock = self._clock_watch.observe(now_s, time.monotonic(), self.get_logger())
        if clock.stale:
            level, message = (
                DiagnosticStatus.STALE,
                f"{clock.describe()}; last state {state.value}",
            )
        speed, slip = v.measured_speed_rad_s, v.slip
        values = (
            ("state", state.value),
            ("fault", v.fault.value if v.fault is not None else ""),
            ("fault_detail", v.fault_detail),
            ("reference_hz", f"{v.reference_hz:.6g}"),
            ("effective_reference_hz", f"{v.effective_reference_hz:.6g}"),
            ("output_frequency_hz", f"{v.output_frequency_hz:.6g}"),
            ("synchronous_speed_rad_s", f"{v.synchronous_speed_rad_s:.6g}"),
            ("breakdown_speed_rad_s", f"{v.breakdown_speed_rad_s:.6g}"),
            ("measured_speed_rad_s", "" if speed is None else f"{speed:.6g}"),
            ("slip", "" if slip is None else f"{slip:.4f}"),
            ("clock_still_s", f"{clock.still_for_s:.1f}"),
        )
        self._pub_diagnostics.publish(
            I.diagnostics(self, I.STATUS_WHAT[NODE_NAME], "vfd", level, message, values)
        )

    def destroy_node(self) -> None:
        if self._modbus is not None:
            self._modbus.stop()
        super().destroy_node()


def main(args=None):
    node_main.run(NODE_NAME, DRIVE_PARAMS, DriveNode, args, check=_check)


def _check(values) -> None:
    """The drive's combination, and a start frequency it could hold."""
    vfd = Vfd(VfdConfig.from_params(values))
    if values.get("initial_frequency_hz", 0.0) > 0.0:
        vfd.start_at(values["initial_frequency_hz"])


if __name__ == "__main__":
    main()
