"""drive_node: the variable-frequency drive of the twin (thin ROS wrapper around ``drive.vfd.Vfd``).

Subscribes ``drive/frequency_setpoint`` (Hz) and ``joint_states`` (vibrator speeds, for stall
supervision); publishes ``drive/output_frequency`` and ``drive/motor_supply`` (w_ss, w_ut) at
``update_rate_hz`` on the node clock, and ``/diagnostics``; serves ``drive/start``, ``drive/stop``,
``drive/reset_fault``. Interfaces: docs/architecture.md.
"""
from __future__ import annotations

import math
from typing import Any

from diagnostic_msgs.msg import DiagnosticArray, DiagnosticStatus
from rclpy.clock import Clock, ClockType
from rclpy.node import Node
from sensor_msgs.msg import JointState
from std_msgs.msg import Float64
from std_srvs.srv import Trigger

from conveyor_twin.drive.vfd import DriveState, SetpointError, Vfd, VfdConfig
from conveyor_twin.nodes import interface as I
from conveyor_twin.nodes import node_main
from conveyor_twin.nodes.ros_params import declare_and_read, on_change
from conveyor_twin.params.drive import DRIVE_PARAMS

NODE_NAME = I.DRIVE_NODE


class DriveNode(Node):
    def __init__(self, defaults: dict[str, Any] | None = None):
        super().__init__(NODE_NAME)
        values = declare_and_read(self, node_main.with_defaults(DRIVE_PARAMS, defaults))
        self._vfd = Vfd(VfdConfig.from_params(values))
        on_change(self, DRIVE_PARAMS, lambda changes: self._vfd.reconfigure(**changes))
        self._last_tick = None
        self._reference_band = None

        self._pub_frequency = self.create_publisher(Float64, I.OUTPUT_FREQUENCY, 10)
        self._pub_supply = self.create_publisher(JointState, I.MOTOR_SUPPLY, I.latched_qos())
        self._pub_diagnostics = self.create_publisher(DiagnosticArray, I.DIAGNOSTICS, 10)
        self.create_subscription(Float64, I.FREQUENCY_SETPOINT, self._on_setpoint, I.latched_qos())
        self.create_subscription(JointState, I.JOINT_STATES, self._on_joint_states, 10)
        for command in (self._vfd.start, self._vfd.stop, self._vfd.reset_fault):
            service = I.DRIVE_SERVICES[command.__name__.replace("_", "-")]
            self.create_service(Trigger, service, self._service(command))

        self.create_timer(1.0 / values["update_rate_hz"], self._tick)
        # Wall clock: health reports must keep coming when simulation time stalls.
        self.create_timer(values["diagnostics_period_s"], self._publish_diagnostics,
                          clock=Clock(clock_type=ClockType.STEADY_TIME))
        c = self._vfd.config
        self.get_logger().info(
            f"VFD ready: {c.min_frequency_hz:g}-{c.max_frequency_hz:g} Hz, accel {c.accel_time_s:g} s, "
            f"decel {c.decel_time_s:g} s, skip bands {[list(b) for b in c.bands]} Hz, {c.pole_pairs} pole pairs; "
            "stopped (call drive/start)")

    # --- inputs -----------------------------------------------------------------------------------
    def _on_setpoint(self, msg: Float64) -> None:
        try:
            result = self._vfd.set_reference(msg.data)
        except SetpointError as exc:
            self.get_logger().warn(str(exc))
            return
        c = self._vfd.config
        if result.clamped:
            self.get_logger().warn(f"frequency setpoint {result.requested_hz:g} Hz is above max_frequency_hz "
                                   f"{c.max_frequency_hz:g} Hz; clamped to {result.reference_hz:g} Hz")
        band = c.skip_band_containing(result.reference_hz)
        # Once per band entered: a slow sweep sends many references through the same band.
        if band is not None and band != self._reference_band:
            self.get_logger().info(f"frequency setpoint {result.reference_hz:g} Hz lies in the skip band "
                                   f"[{band[0]:g}, {band[1]:g}] Hz; the output is held at the band edge")
        self._reference_band = band

    def _on_joint_states(self, msg: JointState) -> None:
        speeds = [abs(msg.velocity[i]) for i, name in enumerate(msg.name)
                  if name in I.VIBRATOR_JOINTS and i < len(msg.velocity) and math.isfinite(msg.velocity[i])]
        if speeds:
            # The slower motor is the one nearer to stalling.
            self._vfd.measure_speed(min(speeds))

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

    # --- outputs ----------------------------------------------------------------------------------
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
            self.get_logger().error(f"fault '{self._vfd.fault.value}': {self._vfd.fault_detail}; output off "
                                    "(motors coast), call drive/reset_fault")
        self._pub_frequency.publish(Float64(data=self._vfd.output_frequency_hz))
        supply = JointState()
        supply.header.stamp = now.to_msg()
        supply.name = list(I.SUPPLY_NAMES)
        supply.velocity = [self._vfd.synchronous_speed_rad_s, self._vfd.breakdown_speed_rad_s]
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
            level, message = DiagnosticStatus.WARN, f"{state.value}, no vibrator speed: stall " \
                                                    "supervision suspended"
        else:
            level, message = DiagnosticStatus.OK, state.value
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
        )
        self._pub_diagnostics.publish(I.diagnostics(self, I.STATUS_WHAT[NODE_NAME], "vfd", level, message,
                                                    values))


def main(args=None):
    node_main.run(NODE_NAME, DRIVE_PARAMS, DriveNode, args, check=VfdConfig.from_params)


if __name__ == "__main__":
    main()
