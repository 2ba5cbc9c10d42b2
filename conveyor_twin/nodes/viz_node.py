"""viz_node: the twin in Rerun (schematic, time series, analysis), fed from the twin's topics.

Thin on purpose: messages -> plain numbers -> ``conveyor_twin.viz.recorder.TwinRecorder``. All
high-rate subscriptions use sensor-data QoS (best effort, with a queue deep enough for one burst
of the sim), so a busy viewer drops samples here instead of back-pressuring the sim; the recorder
then decimates in simulation time. Each message costs this process some 0.1-0.4 ms of CPU
(rclpy executor and DDS) whatever is done with it, so by default the node reads only the 200 Hz
topics: trough x/z and tau from joint_states, the feed velocity from the motion of
feed/particles; ``fast_topics`` adds the sim's 1000 Hz topics instead. From the twin's sim_node
each of these streams comes batched, one message per chunk (``nodes/batched.BatchedInput``).
"""

from __future__ import annotations

import math
import uuid
from typing import Any, Callable, Mapping

import rerun as rr
from diagnostic_msgs.msg import DiagnosticArray
from geometry_msgs.msg import PolygonStamped, PoseArray, TwistStamped, Vector3Stamped
from rclpy.clock import Clock, ClockType
from sensor_msgs.msg import JointState
from std_msgs.msg import Float64

from conveyor_twin.errors import ConfigError
from conveyor_twin.nodes import interface as I
from conveyor_twin.nodes.batched import BatchedInput
from conveyor_twin.nodes import node_main
from conveyor_twin.nodes.ros_params import declare_and_read, on_change
from conveyor_twin.nodes.sim_parameters import SimParameters
from conveyor_twin.nodes.twin_node import TwinNode
from conveyor_twin.params.sim import SIM_PARAMS
from conveyor_twin.params.spec import load_node_params
from conveyor_twin.params.viz import VIZ_PARAMS
from conveyor_twin.physics.layout import N_PARTICLES
from conveyor_twin.viz import entities as E
from conveyor_twin.viz.blueprint import build_blueprint
from conveyor_twin.viz.recorder import TwinRecorder
from conveyor_twin.viz.schematic import Geometry
from conveyor_twin.viz.rerun_mode import check_viz_values, parse_mode
from conveyor_twin.viz.sinks import open_outputs

NODE_NAME = I.VIZ_NODE
_WARN_THROTTLE_S = 10.0
_seconds = I.seconds


class VizNode(TwinNode):
    def __init__(self, defaults: dict[str, Any] | None = None):
        super().__init__(NODE_NAME)
        self._p = declare_and_read(self, node_main.with_defaults(VIZ_PARAMS, defaults))
        check_viz_values(self._p)  # -p overrides have not been through node_main's check
        # also with rerun_mode off: every request is judged (and refused naming the parameter)
        on_change(self, VIZ_PARAMS, self._update_params)
        outputs = parse_mode(self._p["rerun_mode"])
        self._live = outputs.live
        self._recorder: TwinRecorder | None = None
        self._outputs = None
        if outputs.off:
            self.get_logger().info("rerun_mode is 'off': nothing is recorded")
            return
        name = self._p["sim_node_name"]
        self._sim_fqn = (
            name if name.startswith("/") else I.fully_qualified(self.get_namespace(), name)
        )
        self._sim_status = I.status_name(self._sim_fqn, I.STATUS_WHAT[I.SIM_NODE])

        geometry = self._shipped_geometry()
        self._rec = rr.RecordingStream(E.APPLICATION_ID, recording_id=str(uuid.uuid4()))
        self._outputs = open_outputs(
            self._rec,
            outputs,
            bind_host=self._p["bind_host"],
            serve_grpc_port=self._p["serve_grpc_port"],
            serve_web_port=self._p["serve_web_port"],
            spawn_port=self._p["spawn_port"],
            server_memory_limit=self._p["server_memory_limit"],
            blueprint=self._blueprint(geometry),
        )
        try:
            self._start(geometry)
        except BaseException:  # also Ctrl-C while starting: the web viewer process is ours to stop
            self._close()
            raise
        for message in self._outputs.messages:
            self.get_logger().info(message)

    def _start(self, geometry: Geometry) -> None:
        """Recorder, subscriptions and timers, once the outputs are open."""
        self._recorder = TwinRecorder(
            self._rec, self._p, geometry, velocity_from_particles=not self._p["fast_topics"]
        )
        r = self._recorder
        sensor = I.sensor_qos(self._p["queue_depth"])
        tables = {"particles": self._on_particle_table, "joint_state": self._on_joint_table}
        if self._p["fast_topics"]:
            tables["displacement"] = self._on_displacement_table
        inputs = BatchedInput(self, {s: self._guard(I.BATCHED, on) for s, on in tables.items()})

        def spec(stream, msg_type, topic, callback):
            inputs.spec(stream, msg_type, topic, sensor, self._guard(topic, callback))

        if self._p["fast_topics"]:
            spec(
                "displacement",
                Vector3Stamped,
                I.TROUGH_DISPLACEMENT,
                lambda m: r.on_trough(_seconds(m.header.stamp), m.vector.x, m.vector.z),
            )
            spec("displacement", JointState, I.ELIMINATOR_TAU, self._on_tau)
            spec(
                "displacement",
                TwistStamped,
                I.FEED_VELOCITY,
                lambda m: r.on_feed_velocity(_seconds(m.header.stamp), m.twist.linear.x),
            )
        spec(
            "particles",
            PoseArray,
            I.FEED_PARTICLES,
            lambda m: r.on_particles(
                _seconds(m.header.stamp),
                [p.position.x for p in m.poses],
                [p.position.z for p in m.poses],
            ),
        )
        spec("joint_state", JointState, I.JOINT_STATES, self._on_joints)
        self._subscribe(
            Float64,
            I.FREQUENCY_SETPOINT,
            I.latched_qos(),
            lambda m: r.on_frequency_setpoint(m.data),
        )
        self._subscribe(
            Float64, I.OUTPUT_FREQUENCY, sensor, lambda m: r.on_output_frequency(m.data)
        )
        self._subscribe(JointState, I.MOTOR_SUPPLY, I.latched_qos(), self._on_motor_supply)
        # the topic's angle is in radians (REP-103); the plot, read by a person, in degrees
        self._subscribe(
            Vector3Stamped,
            I.VIBRATION,
            sensor,
            lambda m: r.on_vibration(
                _seconds(m.header.stamp), m.vector.x, m.vector.y, math.degrees(m.vector.z)
            ),
        )
        self._subscribe(
            TwistStamped,
            I.TRANSPORT_VELOCITY,
            sensor,
            lambda m: r.on_transport_velocity(_seconds(m.header.stamp), m.twist.linear.x),
        )
        self._subscribe(PolygonStamped, I.SPECTRUM, sensor, _polygon(r.on_spectrum))
        self._subscribe(PolygonStamped, I.CHARACTERISTIC, sensor, _polygon(r.on_characteristic))
        self._subscribe(DiagnosticArray, I.DIAGNOSTICS, sensor, self._on_diagnostics)
        # flush on wall time, whatever the node's clock; files alone need no latency, and fewer
        # chunks keep the file sink's memory and the file small
        steady = Clock(clock_type=ClockType.STEADY_TIME)
        period = self._p["flush_period_s" if self._live else "file_flush_period_s"]
        self.create_timer(period, self._guard("flush", r.flush), clock=steady)
        self._sim_parameters = SimParameters(
            self,
            self._sim_fqn,
            Geometry.SIM_PARAMETERS,
            self._got_sim_params,
            r.on_feed_mass,
            self._guard,
        )

    # ------------------------------------------------------------------ helpers
    def _update_params(self, changes: Mapping[str, Any]) -> None:
        if self._recorder is not None:
            self._recorder.update_params(changes)

    def _guard(self, what: str, fn: Callable) -> Callable:
        """Run ``fn``; a malformed message is dropped with a (throttled) warning, never a
        traceback."""
        logger = self.get_logger()

        def guarded(*args):
            try:
                fn(*args)
            except Exception as exc:  # noqa: BLE001 - bad input must not take the node down
                logger.warning(
                    f"{what}: dropped ({type(exc).__name__}: {exc})",
                    throttle_duration_sec=_WARN_THROTTLE_S,
                )

        return guarded

    def _subscribe(self, msg_type, topic: str, qos, callback: Callable) -> None:
        self.create_subscription(msg_type, topic, self._guard(topic, callback), qos)

    def _blueprint(self, geometry: Geometry):
        return build_blueprint(
            geometry, self._p["fast_plot_window_s"], self._p["trend_plot_window_s"]
        )

    def _shipped_geometry(self) -> Geometry:
        """Geometry from the shipped parameters file, until the running sim tells its own."""
        try:
            sim = load_node_params(SIM_PARAMS, I.SIM_NODE)
        except ConfigError as exc:
            self.get_logger().warning(
                f"{exc}; drawing with the built-in defaults until {self._sim_fqn} answers"
            )
            sim = {s.name: s.default for s in SIM_PARAMS}
        return Geometry.from_sim_params(sim, self._p["trough_length_m"])

    # ------------------------------------------------------------------ callbacks
    def _on_displacement_table(self, table) -> None:
        r = self._recorder
        for t, x, z, tau, _, _, velocity in table.tolist():
            r.on_trough(t, x, z)
            r.on_tau(t, tau)
            r.on_feed_velocity(t, velocity)

    def _on_particle_table(self, table) -> None:
        n = N_PARTICLES
        for row in table.tolist():
            self._recorder.on_particles(row[0], row[1 : 1 + n], row[1 + n :])

    def _on_joint_table(self, table) -> None:
        n = len(I.JOINT_NAMES)
        for row in table.tolist():
            self._joints(
                row[0],
                dict(zip(I.JOINT_NAMES, row[1 : 1 + n])),
                dict(zip(I.JOINT_NAMES, row[1 + n :])),
            )

    def _on_joints(self, m: JointState) -> None:
        self._joints(
            _seconds(m.header.stamp), dict(zip(m.name, m.position)), dict(zip(m.name, m.velocity))
        )

    def _joints(self, t: float, positions: dict, velocities: dict) -> None:
        self._recorder.on_joints(t, positions, velocities)
        if not self._p["fast_topics"]:
            if "trough_x" in positions and "trough_z" in positions:
                self._recorder.on_trough(t, positions["trough_x"], positions["trough_z"])
            if I.ELIMINATOR_JOINT in positions:
                self._recorder.on_tau(t, positions[I.ELIMINATOR_JOINT])

    def _on_tau(self, m: JointState) -> None:
        i = list(m.name).index(I.ELIMINATOR_JOINT) if I.ELIMINATOR_JOINT in m.name else 0
        self._recorder.on_tau(_seconds(m.header.stamp), m.position[i])

    def _on_motor_supply(self, m: JointState) -> None:
        speeds = dict(zip(m.name, m.velocity))
        self._recorder.on_motor_supply(
            _seconds(m.header.stamp), *(speeds.get(n) for n in I.SUPPLY_NAMES)
        )

    def _on_diagnostics(self, m: DiagnosticArray) -> None:
        for status in m.status:
            if status.name == self._sim_status:
                for kv in status.values:
                    if kv.key == "real_time_factor":
                        self._recorder.on_real_time_factor(
                            _seconds(m.header.stamp), float(kv.value)
                        )

    def _got_sim_params(self, values: Mapping[str, Any]) -> None:
        if all(values.get(n) is not None for n in Geometry.SIM_PARAMETERS):
            self._use_geometry(values)

    def _use_geometry(self, sim: Mapping[str, Any]) -> None:
        geometry = Geometry.from_sim_params(sim, self._p["trough_length_m"])
        old_bounds = self._recorder.geometry.view_bounds()
        if self._recorder.set_geometry(geometry):
            self.get_logger().info(f"schematic redrawn with the geometry of {self._sim_fqn}")
            if geometry.view_bounds() != old_bounds:
                self._rec.send_blueprint(
                    self._blueprint(geometry), make_active=True, make_default=True
                )

    def _close(self) -> None:
        try:
            if self._recorder is not None:
                self._recorder.close()
                self._recorder = None
            if self._outputs is not None:
                # closes the sinks: the .rrd gets its footer, the gRPC server stops
                self._rec.disconnect()
        finally:
            if self._outputs is not None:
                self._outputs.close()
                self._outputs = None

    def destroy_node(self) -> None:
        self._close()
        super().destroy_node()


def _polygon(on_chart: Callable) -> Callable[[PolygonStamped], None]:
    """A chart's callback: its stamp and the points' x and y."""
    return lambda m: on_chart(
        _seconds(m.header.stamp), [p.x for p in m.polygon.points], [p.y for p in m.polygon.points]
    )


def main(args=None):
    node_main.run(NODE_NAME, VIZ_PARAMS, VizNode, args, check=check_viz_values)


if __name__ == "__main__":
    main()
