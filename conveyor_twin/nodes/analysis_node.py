"""analysis_node: the lab's high-speed camera and its FFT analysis (thin wrapper around
``analysis.pipeline``).

Subscribes ``trough/displacement`` and ``feed/particles`` (sensor-data QoS) until the twin's
sim_node sends their batched twins (``nodes/batched.BatchedInput``), and
``drive/output_frequency``; publishes ``analysis/vibration``, ``analysis/transport_velocity``,
``analysis/spectrum`` after every window, ``analysis/characteristic`` while a ramp-down is being
measured (latched), and ``/diagnostics``.

Simulation time is what the samples carry: outputs (and the drive frequencies it hears) are stamped
with the time of the newest sample received, and /diagnostics is STALE while that time stands still
(``clock_timeout_s``). The node needs no /clock, so it wakes only for its inputs (a batch every
``batch_period_s`` of the twin's sim) and its wall-clock timers; on this kind of host every wake-up
costs far more than the work it does (docs/efficiency.md, "Live twin CPU").
Interfaces: docs/architecture.md.
"""

from __future__ import annotations

import math
import time
from typing import Any

import numpy as np
from diagnostic_msgs.msg import DiagnosticArray, DiagnosticStatus
from geometry_msgs.msg import Point32, PolygonStamped, PoseArray, TwistStamped, Vector3Stamped
from rclpy.clock import Clock, ClockType
from std_msgs.msg import Float64

from conveyor_twin.analysis.pipeline import AnalysisConfig, AnalysisPipeline
from conveyor_twin.errors import ConfigError
from conveyor_twin.nodes import interface as I
from conveyor_twin.nodes.batched import BatchedInput
from conveyor_twin.nodes import node_main
from conveyor_twin.nodes.ros_params import declare_and_read, on_change
from conveyor_twin.nodes.twin_node import TwinNode
from conveyor_twin.params.analysis import ANALYSIS_PARAMS
from conveyor_twin.physics.layout import N_PARTICLES
from conveyor_twin.watchdog.clock import ClockWatchdog

NODE_NAME = I.ANALYSIS_NODE
#: input samples handed to the pipeline at once: the camera is vectorised, and a batch of 20 costs
#: about a tenth per sample of one-by-one (the latency, 20 ms at 1 kHz, is far below a window hop)
_BATCH = 20
#: wall-clock period at which a partial batch is processed anyway (a paused stream must not hold
#: it)
_FLUSH_PERIOD_S = 0.1

# Sensor-data reliability (best effort, volatile), but deep: sim_node publishes a whole integration
# chunk of samples at once, and the stock depth of 5 would drop most of a burst; 1000 samples also
# ride out a second of this process being starved of CPU at 1 kHz.
_SENSOR = I.sensor_qos(1000)


class AnalysisNode(TwinNode):
    def __init__(self, defaults: dict[str, Any] | None = None):
        super().__init__(NODE_NAME)
        specs = node_main.with_defaults(ANALYSIS_PARAMS, defaults)
        self._values = declare_and_read(self, specs)
        self._pipeline = AnalysisPipeline(AnalysisConfig.from_params(self._values))
        on_change(self, ANALYSIS_PARAMS, self._reconfigure)

        self._pub_vibration = self.create_publisher(Vector3Stamped, I.VIBRATION, 10)
        self._pub_transport = self.create_publisher(TwistStamped, I.TRANSPORT_VELOCITY, 10)
        self._pub_spectrum = self.create_publisher(PolygonStamped, I.SPECTRUM, 10)
        # The characteristic is a result, not a stream: a late subscriber gets the last one.
        self._pub_characteristic = self.create_publisher(
            PolygonStamped, I.CHARACTERISTIC, I.latched_qos()
        )
        self._pub_diagnostics = self.create_publisher(DiagnosticArray, I.DIAGNOSTICS, 10)
        inputs = BatchedInput(
            self, {"displacement": self._on_trough_table, "particles": self._on_particle_table}
        )
        inputs.spec(
            "displacement", Vector3Stamped, I.TROUGH_DISPLACEMENT, _SENSOR, self._on_displacement
        )
        inputs.spec("particles", PoseArray, I.FEED_PARTICLES, _SENSOR, self._on_particles)
        self.create_subscription(Float64, I.OUTPUT_FREQUENCY, self._on_drive_frequency, 10)

        self._trough_batch: list[tuple[float, float, float]] = []
        self._feed_batch: list[tuple[float, list[float]]] = []
        self._published_characteristic = self._pipeline.characteristic_version
        self._nyquist_warned = False
        self._restarts_reported: dict[str, int] = {}
        self._last_error = ""
        self._last_input_wall_s = math.nan
        self._sim_time_s = 0.0  # of the newest sample received (0: none yet)
        source = f"samples on {I.TROUGH_DISPLACEMENT}"
        self._clock_watch = ClockWatchdog(
            self._values["clock_timeout_s"], time.monotonic(), source
        )
        # Wall clock: processing and health reports must go on when simulation time stalls.
        steady = Clock(clock_type=ClockType.STEADY_TIME)
        self.create_timer(_FLUSH_PERIOD_S, self._flush, clock=steady)
        self.create_timer(
            self._values["diagnostics_period_s"], self._publish_diagnostics, clock=steady
        )
        c = self._pipeline.config
        self.get_logger().info(
            f"camera {c.camera_rate_hz:g} Hz ({c.camera_sampling}, noise {c.noise_std_m:g} m), "
            f"{c.window_s:g} s windows with {c.window_overlap:g} overlap, {c.taper} taper"
        )

    def _reconfigure(self, changes: dict[str, Any]) -> None:
        values = {**self._values, **changes}
        config = AnalysisConfig.from_params(
            values
        )  # a ConfigError refuses the change with its message
        self._flush()
        self._pipeline.configure(config)
        self._restarts_reported.clear()
        self._values = values
        self.get_logger().info(
            f"reconfigured ({', '.join(sorted(changes))}); the camera records restart"
        )

    # --- inputs ----------------------------------------------------------------------------------
    def _on_displacement(self, msg: Vector3Stamped) -> None:
        self._last_input_wall_s = time.monotonic()
        self._sim_time_s = I.seconds(msg.header.stamp)
        self._trough_batch.append((self._sim_time_s, msg.vector.x, msg.vector.z))
        if len(self._trough_batch) >= _BATCH:
            self._flush_trough()

    def _on_particles(self, msg: PoseArray) -> None:
        if not msg.poses:
            return
        if self._feed_batch and len(self._feed_batch[-1][1]) != len(msg.poses):
            # a new marker set starts a new record; keep the batches rectangular
            self._flush_feed()
        self._feed_batch.append((I.seconds(msg.header.stamp), [p.position.x for p in msg.poses]))
        if len(self._feed_batch) >= _BATCH:
            self._flush_feed()

    def _on_trough_table(self, table: np.ndarray) -> None:
        self._last_input_wall_s = time.monotonic()
        finite = table[np.isfinite(table[:, 0]), 0]  # a bad time is the pipeline's to refuse
        if len(finite):
            self._sim_time_s = float(finite[-1])
        self._flush_trough()  # what came sample by sample goes first
        self._take_trough(table[:, 0], table[:, 1], table[:, 2])

    def _on_particle_table(self, table: np.ndarray) -> None:
        self._flush_feed()
        self._take_particles(table[:, 0], table[:, 1 : 1 + N_PARTICLES])

    def _on_drive_frequency(self, msg: Float64) -> None:
        event = self._guarded(self._pipeline.add_drive_frequency, self._sim_time_s, msg.data)
        if event:
            self.get_logger().info(
                f"ramp-down {event} at {msg.data:.3f} Hz output; characteristic has "
                f"{self._pipeline.characteristic.points} points"
            )
        self._publish_characteristic_if_changed()

    def _flush(self) -> None:
        self._flush_trough()
        self._flush_feed()

    def _flush_trough(self) -> None:
        if not self._trough_batch:
            return
        t, x, z = np.array(self._trough_batch, dtype=float).T
        self._trough_batch.clear()
        self._take_trough(t, x, z)

    def _take_trough(self, t: np.ndarray, x: np.ndarray, z: np.ndarray) -> None:
        estimates = self._guarded(self._pipeline.add_trough, t, x, z) or []
        self._report_restart(I.TROUGH_DISPLACEMENT, self._pipeline.trough.camera)
        if estimates:
            self._publish_vibration(estimates)
        self._publish_characteristic_if_changed()
        self._check_nyquist()

    def _flush_feed(self) -> None:
        if not self._feed_batch:
            return
        t = np.array([s for s, _ in self._feed_batch], dtype=float)
        positions = np.array([p for _, p in self._feed_batch], dtype=float)
        self._feed_batch.clear()
        self._take_particles(t, positions)

    def _take_particles(self, t: np.ndarray, positions: np.ndarray) -> None:
        estimates = self._guarded(self._pipeline.add_particles, t, positions) or []
        self._report_restart(I.FEED_PARTICLES, self._pipeline.feed.camera)
        for estimate in estimates:
            msg = TwistStamped()
            I.stamp(msg.header.stamp, self._sim_time_s)
            msg.header.frame_id = I.FRAME_ID
            msg.twist.linear.x = estimate.velocity_m_s
            self._pub_transport.publish(msg)

    def _report_restart(self, topic: str, camera) -> None:
        if camera.restarts != self._restarts_reported.get(topic, 0):
            self._restarts_reported[topic] = camera.restarts
            self.get_logger().warn(f"{topic}: the camera record restarts, {camera.last_restart}")

    def _guarded(self, call, *args):
        """Run a pipeline call; bad input is logged once per distinct message and the last good
        state kept."""
        try:
            return call(*args)
        except (ConfigError, ValueError, FloatingPointError) as exc:
            text = f"{call.__name__}: {exc}"
            if text != self._last_error:
                self.get_logger().error(f"{text}; input ignored, last results kept")
            self._last_error = text
            return None

    # --- outputs ---------------------------------------------------------------------------------
    def _publish_vibration(self, estimates) -> None:
        for e in estimates:
            msg = Vector3Stamped()
            I.stamp(msg.header.stamp, self._sim_time_s)
            # REP-103: the angle on the topic in radians
            msg.vector.x, msg.vector.y, msg.vector.z = (
                e.frequency_hz,
                e.amplitude_m,
                math.radians(e.direction_deg),
            )
            self._pub_vibration.publish(msg)
        last = estimates[-1]
        spectrum = PolygonStamped()
        I.stamp(spectrum.header.stamp, self._sim_time_s)
        spectrum.polygon.points = [
            Point32(x=float(f), y=float(a), z=0.0)
            for f, a in zip(last.spectrum_frequencies_hz, last.spectrum_amplitude_m)
        ]
        self._pub_spectrum.publish(spectrum)

    def _publish_characteristic_if_changed(self) -> None:
        if self._pipeline.characteristic_version == self._published_characteristic:
            return
        self._published_characteristic = self._pipeline.characteristic_version
        curve = self._pipeline.curve()
        msg = PolygonStamped()
        I.stamp(msg.header.stamp, self._sim_time_s)
        msg.polygon.points = [
            Point32(x=float(w), y=float(a), z=0.0)
            for w, a in zip(curve.speed_rad_s, curve.amplitude_m)
        ]
        self._pub_characteristic.publish(msg)

    def _check_nyquist(self) -> None:
        check = self._pipeline.nyquist()
        if check is None:
            return
        if not check.ok and not self._nyquist_warned:
            self.get_logger().warn(check.message())
        elif check.ok and self._nyquist_warned:
            self.get_logger().info(check.message())
        self._nyquist_warned = not check.ok

    def _publish_diagnostics(self) -> None:
        p = self._pipeline
        values = p.status()
        check = p.nyquist()
        sweep = p.ramp_sweep_hz()
        if check is not None and not check.ok:
            level, message = DiagnosticStatus.WARN, check.message()
        elif sweep is not None and sweep > p.frequency_resolution_hz:
            level = DiagnosticStatus.WARN
            message = (
                f"ramp too fast for the window: {sweep:.3g} Hz swept per window, resolution "
                f"{p.frequency_resolution_hz:.3g} Hz (slow the drive's deceleration)"
            )
        elif p.trough.camera.frames_taken == 0:
            level, message = DiagnosticStatus.OK, f"waiting for {I.TROUGH_DISPLACEMENT}"
        elif values["window_state"] == "filling":
            level = DiagnosticStatus.OK
            message = f"window filling ({100 * p.trough.fill_fraction:.0f} %)"
        else:
            v = p.last_vibration
            level = DiagnosticStatus.OK
            message = (
                f"ready: {v.frequency_hz:.3f} Hz, {v.amplitude_m * 1e3:.3f} mm at "
                f"{v.direction_deg:.1f} deg"
                if v
                else "ready"
            )
        clock = self._clock_watch.observe(self._sim_time_s, time.monotonic(), self.get_logger())
        if clock.stale:
            level, message = DiagnosticStatus.STALE, f"{clock.describe()}; results not current"
        values["clock_still_s"] = f"{clock.still_for_s:.1f}"
        values["trough_input_age_s"] = (
            f"{time.monotonic() - self._last_input_wall_s:.3f}"  # wall clock; nan: never
        )
        values["last_error"] = self._last_error
        self._pub_diagnostics.publish(
            I.diagnostics(
                self,
                I.STATUS_WHAT[NODE_NAME],
                "camera",
                level,
                message,
                values.items(),
                self._sim_time_s,
            )
        )


def main(args=None):
    node_main.run(NODE_NAME, ANALYSIS_PARAMS, AnalysisNode, args, check=AnalysisConfig.from_params)


if __name__ == "__main__":
    main()
