"""sim_node: the 46-DOF conveyor in simulated time (thin ROS adapter over
``runner.twin.TwinRunner``).

The runner (ROS-free, shared with the headless ``conveyor-twin run``) owns the worker loop, the
pacing to ``real_time_factor``, the sampling plan, pause/step/reset and the changes queued between
chunks. This node hands it parameters, ``drive/motor_supply`` and the ``sim/*`` service calls, and
publishes each chunk's samples stamped with their own simulation time: ``/clock``,
``trough/displacement``, ``eliminator/tau``, ``feed/velocity``, ``joint_states`` (efforts: motor
torques, eliminator spring force), ``foundation/force`` and ``feed/particles`` (their table and
messages: ``nodes/sim_topics.py``); ``/diagnostics`` on the wall clock. Positions are from the
static equilibrium under the current feed, in frame ``conveyor_base`` (model y = ROS z); vibrator
angles are wrapped to [-pi, pi), their velocities are the true speeds. A topic nobody reads is not
built or published; the twin's own nodes read ``batched/samples`` instead (every
``batch_period_s``; ``nodes/batched.py``). Interfaces: docs/architecture.md.
"""

from __future__ import annotations

import math
import threading
import time
from typing import Any, Mapping

import numpy as np
from diagnostic_msgs.msg import DiagnosticArray, DiagnosticStatus, KeyValue
from rclpy.clock import Clock as RclClock
from rclpy.clock import ClockType
from rclpy.node import Node
from rosgraph_msgs.msg import Clock
from sensor_msgs.msg import JointState
from std_msgs.msg import Float64MultiArray
from std_srvs.srv import Trigger

from conveyor_twin.nodes import batched as batched_msg
from conveyor_twin.nodes import interface as I
from conveyor_twin.nodes import node_main
from conveyor_twin.nodes.ros_params import declare_and_read, on_change
from conveyor_twin.nodes.sim_topics import SpecTopics
from conveyor_twin.params.sim import SIM_PARAMS
from conveyor_twin.physics.simulation import Record
from conveyor_twin.runner import samples
from conveyor_twin.runner.pacing import SamplingPlan
from conveyor_twin.runner.twin import TwinRunner

NODE_NAME = I.SIM_NODE
SUPPLY_NAMES = I.SUPPLY_NAMES
_LATCHED = I.latched_qos()
_stamp = I.stamp


class SimNode(Node):
    _ORDER = ("clock", "displacement", "joint_state", "particles")  # within one sample time

    def __init__(self, defaults: dict[str, Any] | None = None):
        super().__init__(NODE_NAME)
        values = declare_and_read(self, node_main.with_defaults(SIM_PARAMS, defaults))
        self._runner = runner = TwinRunner(values)
        runner.on_record = self._publish
        runner.on_warning = lambda text: self.get_logger().warning(text, throttle_duration_sec=5.0)
        runner.on_info = self.get_logger().info
        runner.on_error = self.get_logger().error
        runner.on_supply_change = self._log_supply
        runner.on_drive_wait = self._flush
        self._diagnostics_period_s = values["diagnostics_period_s"]
        self._worker_error = ""
        self._stopping = threading.Event()

        plan = runner.plan
        group_chunks = math.ceil(values["batch_period_s"] / plan.chunk_s)

        def depth(stream: str) -> int:
            # Deep enough for a whole burst (a group of chunks when fast-forwarding): a shallow
            # writer history would drop most of it.
            return max(10, 2 * plan.burst[stream] * group_chunks)

        self._pub_clock = self.create_publisher(Clock, I.CLOCK, I.reliable_qos(depth("clock")))
        self._spec = SpecTopics(self, depth)
        self._pub_diagnostics = self.create_publisher(DiagnosticArray, "/diagnostics", 10)
        self._pub_batched = self.create_publisher(Float64MultiArray, I.BATCHED, I.batched_qos())
        self.create_subscription(JointState, "drive/motor_supply", self._on_supply, _LATCHED)
        for name, handler in (
            ("pause", runner.pause),
            ("resume", runner.resume),
            ("step", runner.step),
            ("reset", self._reset),
        ):
            self.create_service(Trigger, f"sim/{name}", self._service(name, handler))
        on_change(self, SIM_PARAMS, self._on_parameters)
        self._m_clock = Clock()  # reused for every sample (publish serialises at once)
        self._m_batched = Float64MultiArray()
        self._held: list[Record] = []  # chunks integrated, not yet published
        self._unbatched: list[dict] = []  # tables published, not yet sent on batched/samples
        self._unbatched_chunks = 0
        self._batch_s = values["batch_period_s"]

        self._last_report = (time.monotonic(), 0.0, 0.0)  # wall, integrated s, slipped s
        # Wall clock: health reports must keep coming when simulation time stalls.
        self.create_timer(
            self._diagnostics_period_s,
            self._publish_diagnostics,
            clock=RclClock(clock_type=ClockType.STEADY_TIME),
        )
        sim = runner.sim
        self._publish_clock(sim.time_s)
        start = (
            f"presynchronised at {runner.initial_speed_rad_s:g} rad/s"
            if runner.initial_speed_rad_s > 0
            else "at rest, motors unpowered until drive/motor_supply"
        )
        self.get_logger().info(
            f"simulation set up: {sim.scheme}, dt {sim.dt:g} s, {sim.n_impact} sub-steps "
            f"({sim.n_rest} where the feed rests), chunks of {plan.chunk_s:g} s, real-time "
            f"factor {runner.pacer.real_time_factor:g}, feed {sim.feed_mass_kg:g} kg, "
            f"{sim.values['excitation_n']} N; {start}"
            + ("; paused until sim/resume" if runner.paused else "")
        )
        self._worker = threading.Thread(target=self._work, name="sim_worker", daemon=True)
        self._worker.start()

    def _work(self) -> None:
        try:
            self._runner.work(self._stopping)
        except Exception:  # noqa: BLE001 - reported in /diagnostics; the node stays up
            # a signal shuts the context down before destroy_node stops the worker: not a failure
            if not self._stopping.is_set() and self.context.ok():
                self._worker_error = self._runner.failure
                self.get_logger().error(f"the simulation worker stopped: {self._worker_error}")

    def _log_supply(self, state, timeout_s: float) -> None:
        if state.powered:
            self.get_logger().info(state.describe(timeout_s))
        else:
            self.get_logger().warning(state.describe(timeout_s))

    def _reset(self) -> tuple[bool, str]:
        reply = self._runner.reset()
        self._publish_clock(self._runner.time_s)
        return reply

    # --- callbacks (executor thread) -------------------------------------------------------------
    def _ask(self, run, wait: bool = True) -> tuple[bool, str]:
        if self._worker_error:
            return False, f"the simulation worker stopped: {self._worker_error}"

        def published_first() -> tuple[bool, str]:
            # held chunks go out as they were (before a reset, a new feed mass or a pause)
            self._flush()
            return run()

        # a signal shuts the context down while this callback waits: it must return, or the
        # executor never sees the shutdown and the node outlives its stop
        return self._runner.ask(published_first, wait, give_up=lambda: not self.context.ok())

    def _service(self, name, handler):
        def callback(request, response):
            if not self._runner.physics_ready:
                self.get_logger().info(f"sim/{name}: waits for the physics, being prepared")
            response.success, response.message = self._ask(handler)
            if not self.context.ok():  # rcl would say it cannot publish the log to /rosout
                return response
            if name == "step":  # `conveyor-twin step --duration` calls it once per chunk
                self.get_logger().info(f"sim/step: {response.message}", throttle_duration_sec=1.0)
            else:
                self.get_logger().info(f"sim/{name}: {response.message}")
            return response

        return callback

    def _on_supply(self, msg: JointState) -> None:
        speeds = dict(zip(msg.name, msg.velocity))
        if not all(n in speeds for n in SUPPLY_NAMES):
            self.get_logger().warning(
                f"drive/motor_supply refused: names {list(msg.name)} with "
                f"{len(msg.velocity)} velocities; expected {list(SUPPLY_NAMES)}",
                throttle_duration_sec=5.0,
            )
            return
        self._runner.set_supply(
            float(speeds[SUPPLY_NAMES[0]]),
            float(speeds[SUPPLY_NAMES[1]]),
            I.seconds(msg.header.stamp),
        )

    def _on_parameters(self, changes: Mapping[str, Any]) -> None:
        def apply() -> tuple[bool, str]:
            reply = self._runner.apply_changes(changes)
            self.get_logger().info(reply[1])
            return reply

        self._ask(apply, wait=False)

    # --- outputs ---------------------------------------------------------------------------------
    def _publish_clock(self, t_s: float) -> None:
        _stamp(self._m_clock.clock, t_s)
        self._pub_clock.publish(self._m_clock)

    def _publish(self, record: Record) -> None:
        if len(record.t) == 0:
            return
        self._held.append(record)
        runner = self._runner
        if runner.paused:
            self._flush(complete=True)  # a step: everything at once
        elif runner.pacer.real_time_factor > 0.0 or self._spans_batch(len(self._held)):
            self._flush()

    def _spans_batch(self, chunks: int) -> bool:
        return chunks * self._runner.plan.chunk_s >= self._batch_s - 1e-9

    def _flush(self, complete: bool = False) -> None:
        """Publish the held chunks: each SPEC topic somebody reads sample by sample, in time order
        and /clock first (a sample never arrives before its time has been announced); keep their
        samples for batched/samples if somebody reads it, and send that once it spans
        ``batch_period_s`` (or ``complete``). Fast-forwarding, /clock only at the end."""
        if self._held:
            self._publish_samples()
        if self._unbatched and (complete or self._spans_batch(self._unbatched_chunks)):
            tables = {
                s: np.concatenate([u[s] for u in self._unbatched]) for s in I.BATCHED_STREAMS
            }
            self._unbatched, self._unbatched_chunks = [], 0
            self._pub_batched.publish(batched_msg.fill(self._m_batched, tables))

    def _publish_samples(self) -> None:
        record = self._held[0] if len(self._held) == 1 else Record.concatenate(self._held)
        chunks, self._held = len(self._held), []
        runner = self._runner
        # nobody reads a topic: nothing to build (checked per flush, so a new reader gets the next)
        read = self._spec.read()
        batched = I.BATCHED_STREAMS if self._pub_batched.get_subscription_count() else ()
        tables = samples.tables(runner, record, {"clock", *batched, *(s for s in read if read[s])})
        if runner.pacer.real_time_factor == 0.0:
            tables["clock"] = record.t[-1:, None]
        loads = None
        if read["joint_state"]:
            i = runner.plan.select("joint_state", record.t)
            loads = runner.loads(Record(record.t[i], record.data[i]))
        streams = [s for s in self._ORDER if s == "clock" or read[s]]
        t = np.concatenate([tables[s][:, 0] for s in streams])
        kind = np.concatenate([np.full(len(tables[s]), k) for k, s in enumerate(streams)])
        row = np.concatenate([np.arange(len(tables[s])) for s in streams])
        rows = [tables[s].tolist() for s in streams]
        for j in np.lexsort((kind, t)).tolist():
            k, r = kind[j], row[j]
            stream = streams[k]
            if stream == "clock":
                self._publish_clock(rows[k][r][0])
            elif stream == "joint_state":
                self._spec.publish(stream, rows[k][r], read[stream], (loads[0][r], loads[1][r]))
            else:
                self._spec.publish(stream, rows[k][r], read[stream])
        if batched:
            self._unbatched.append({s: tables[s] for s in batched})
            self._unbatched_chunks += chunks

    def _publish_diagnostics(self) -> None:
        now = time.monotonic()
        runner = self._runner
        sim, pacer = runner.sim, runner.pacer
        wall0, integrated0, slipped0 = self._last_report
        self._last_report = (now, runner.integrated_s, pacer.slipped_s)
        achieved = (runner.integrated_s - integrated0) / (now - wall0) if now > wall0 else 0.0
        if self._worker_error:
            state, level, message = (
                "stopped",
                2,
                f"simulation worker stopped: {self._worker_error}",
            )
        else:
            state, level, message = runner.health(
                achieved, pacer.slipped_s - slipped0, now - wall0
            )
        status = DiagnosticStatus(
            name=I.status_name(self.get_fully_qualified_name(), I.STATUS_WHAT[NODE_NAME]),
            hardware_id="simulation",
            level=bytes([level]),
            message=message,
        )
        status.values = [
            KeyValue(key=k, value=v) for k, v in runner.status_values(state, achieved)
        ]
        msg = DiagnosticArray(status=[status])
        _stamp(msg.header.stamp, sim.time_s)
        self._pub_diagnostics.publish(msg)

    def destroy_node(self) -> None:
        self._stopping.set()
        self._runner.wake()
        # a chunk ends in milliseconds; a first run's compile (20-30 s) cannot be cut short, and
        # waiting for it would outlast `up`'s grace: the daemon thread ends with the process
        self._worker.join(timeout=10.0 if self._runner.physics_ready else 0.5)
        super().destroy_node()


def main(args=None):
    node_main.run(NODE_NAME, SIM_PARAMS, SimNode, args, check=SamplingPlan)


if __name__ == "__main__":
    main()
