"""sim_node: the 46-DOF conveyor in simulated time (thin ROS wrapper around ``physics.simulation.Simulation``).

A worker thread integrates ``chunk_duration_s`` of simulation time per chunk (the numba kernels
release the GIL, so rclpy keeps spinning meanwhile) and paces simulation time to the wall clock at
``real_time_factor`` (0 = as fast as possible). After each chunk it publishes the chunk's samples,
each stamped with its own simulation time: ``/clock``, ``trough/displacement``, ``eliminator/tau``,
``feed/velocity``, ``joint_states`` and ``feed/particles``, at their configured rates. It applies
``drive/motor_supply`` and runtime parameter changes (``feed_mass_kg``, ``excitation_n``,
``real_time_factor``) between chunks, without a jump in the machine state, and serves
``sim/pause``, ``sim/resume``, ``sim/step`` and ``sim/reset``. ``/diagnostics`` (wall clock) reports
the achieved real-time factor, the lag behind the schedule and divergence.

Conventions: positions are displacements from the static equilibrium under the current feed (the
trough's sag subtracted, also from the particles' z), in frame ``conveyor_base`` (model y = ROS z);
vibrator angles in joint_states are wrapped to [-pi, pi) (phi2 counts clockwise, so both speeds are
positive in operation), their velocities are the true speeds.

Only the worker thread touches the Simulation: service and parameter callbacks hand it requests
through a queue and it runs them between chunks. Interfaces: docs/architecture.md.
"""
from __future__ import annotations

import collections
import math
import queue
import threading
import time
from dataclasses import dataclass
from typing import Any, Callable, Mapping

import numpy as np
from diagnostic_msgs.msg import DiagnosticArray, DiagnosticStatus, KeyValue
from geometry_msgs.msg import Pose, PoseArray, TwistStamped, Vector3Stamped
from rclpy.clock import Clock as RclClock
from rclpy.clock import ClockType
from rclpy.node import Node
from rclpy.qos import DurabilityPolicy, HistoryPolicy, QoSProfile, ReliabilityPolicy
from rosgraph_msgs.msg import Clock
from sensor_msgs.msg import JointState
from std_srvs.srv import Trigger

from conveyor_twin.errors import ConfigError, DivergenceError
from conveyor_twin.nodes import interface as I
from conveyor_twin.nodes import node_main
from conveyor_twin.nodes.ros_params import declare_and_read, on_change
from conveyor_twin.params.drive import DRIVE_PARAMS
from conveyor_twin.params.sim import SIM_PARAMS
from conveyor_twin.physics import layout as L
from conveyor_twin.physics.simulation import Record, Simulation, static_sag

NODE_NAME = I.SIM_NODE
FRAME_ID = I.FRAME_ID
SUPPLY_NAMES = I.SUPPLY_NAMES
#: feed/particles: layer j is drawn j * this above the particle's eta (docs/architecture.md)
DISPLAY_LAYER_SPACING_M = 0.01
#: a presynchronised start supplies the break-down speed the drive would, with the drive's default slip
_DRIVE_BREAKDOWN_SLIP = next(s.default for s in DRIVE_PARAMS if s.name == "breakdown_slip")
#: how long a service waits for the worker (its first chunk may include the JIT compile)
_REQUEST_TIMEOUT_S = 30.0
#: the worker's longest sleep while idle (paused or diverged): bounds how late it notices a stop
_IDLE_WAIT_S = 0.2
_LATCHED = I.latched_qos()
_stamp = I.stamp


# --- ROS-free helpers ---------------------------------------------------------------------------

class SamplingPlan:
    """Which samples of a chunk each stream publishes.

    The chunk is recorded on one grid, the fastest stream's period rounded to whole integration
    steps; every stream takes the grid samples at which its own count of periods ticks over, so its
    average rate is exact and its samples sit on integration steps. The chunk is a whole number of
    grid periods, so no simulated time falls between chunks.
    """

    STREAMS = ("displacement", "joint_state", "particles", "clock")

    def __init__(self, values: Mapping[str, Any]):
        dt = values["time_step_s"]
        rates = {s: values[f"{s}_rate_hz"] for s in self.STREAMS}
        for stream, rate in rates.items():
            if rate * dt > 1.0 + 1e-9:
                raise ConfigError(f"parameter '{stream}_rate_hz' = {rate!r} is above the integration rate "
                                  f"1/time_step_s = {1.0 / dt:g} Hz; allowed: at most {1.0 / dt:g}")
        self.decimation = max(1, int(round(1.0 / (max(rates.values()) * dt))))
        self.period_s = self.decimation * dt
        periods = max(1, int(round(values["chunk_duration_s"] / self.period_s)))
        self.chunk_s = periods * self.period_s
        #: grid periods per stream period (<= 1)
        self.fraction = {s: min(1.0, rate * self.period_s) for s, rate in rates.items()}
        #: samples of a stream in one chunk, at most
        self.burst = {s: math.ceil(periods * f) for s, f in self.fraction.items()}

    def select(self, stream: str, t: np.ndarray) -> np.ndarray:
        """Indices into ``t`` (grid sample times) that ``stream`` publishes."""
        k = np.rint(t / self.period_s)
        f = self.fraction[stream]
        # 1e-9: k * f lands on whole numbers up to rounding, which must count as reached
        return np.nonzero(np.floor(k * f + 1e-9) > np.floor((k - 1.0) * f + 1e-9))[0]


class Pacer:
    """Keeps simulation time on a wall-clock schedule at a target real-time factor.

    The chunk that ends at simulation time t starts when t is due. A chunk that takes longer than
    its share of wall time is an overrun; the deficit is caught up by running flat out, but only up
    to ``MAX_LAG_S``: beyond that the schedule is moved (``slipped_s`` grows), so that a machine that
    cannot keep pace runs slower instead of racing afterwards. Simulation time itself never jumps.
    """

    MAX_LAG_S = 0.2

    def __init__(self, real_time_factor: float):
        self.real_time_factor = real_time_factor
        self._anchor: tuple[float, float] | None = None  # (wall s, simulation s)
        self.lag_s = 0.0
        self.slipped_s = 0.0
        self.overruns = 0

    def restart(self) -> None:
        """Start a new schedule at the next chunk (resume, reset, new factor): no debt carried over."""
        self._anchor = None
        self.lag_s = 0.0

    def _due(self, t_s: float) -> float:
        wall0, sim0 = self._anchor
        return wall0 + (t_s - sim0) / self.real_time_factor

    def delay_s(self, chunk_end_s: float, now: float) -> float:
        """Wall seconds to wait before integrating the chunk that ends at ``chunk_end_s``."""
        if self._anchor is None or self.real_time_factor == 0.0:
            return 0.0
        return self._due(chunk_end_s) - now

    def chunk_done(self, chunk_s: float, chunk_end_s: float, started: float, now: float) -> None:
        if self.real_time_factor == 0.0:
            return
        if self._anchor is None:
            # the first chunk of a schedule sets it (and takes the JIT compile at start-up)
            self._anchor = (now, chunk_end_s)
            return
        if now - started > chunk_s / self.real_time_factor:
            self.overruns += 1
        self.lag_s = max(0.0, now - self._due(chunk_end_s))
        if self.lag_s > self.MAX_LAG_S:
            self.slipped_s += self.lag_s
            self._anchor = (now, chunk_end_s)
            self.lag_s = 0.0


def static_equilibrium(p: np.ndarray) -> np.ndarray:
    """(x, y, alpha, tau) of the machine at rest under the feed's weight: what displacements are
    published from."""
    return np.append(static_sag(p), 0.0)


@dataclass
class _Request:
    run: Callable[[], tuple[bool, str]]
    done: threading.Event
    result: tuple[bool, str] = (False, "")


# --- the node ------------------------------------------------------------------------------------

class SimNode(Node):
    def __init__(self, defaults: dict[str, Any] | None = None):
        super().__init__(NODE_NAME)
        values = declare_and_read(self, node_main.with_defaults(SIM_PARAMS, defaults))
        self._plan = SamplingPlan(values)
        self._sim = Simulation(values)
        self._initial_speed = values["initial_synchronous_speed_rad_s"]
        self._start_state()
        self._pacer = Pacer(values["real_time_factor"])
        self._diagnostics_period_s = values["diagnostics_period_s"]

        self._requests: queue.Queue[_Request] = queue.Queue()
        self._paused = False
        self._diverged_at: float | None = None
        self._worker_error = ""
        # the drive's supplies since the last chunk, judged in order at the next one (deque: thread-safe)
        self._supply_in: collections.deque[tuple[float, float]] = collections.deque(maxlen=100)  # bounded: paused
        self._drive_supply: tuple[float, float] | None = None  # the last good one the drive sent
        self._integrated_s = 0.0  # simulated seconds integrated since start (never goes back)
        self._stopping = threading.Event()

        plan = self._plan

        def sensor(stream):
            # Deep enough for a whole chunk's burst: a shallow writer history would drop most of it.
            return QoSProfile(depth=max(10, 2 * plan.burst[stream]), reliability=ReliabilityPolicy.BEST_EFFORT,
                              durability=DurabilityPolicy.VOLATILE, history=HistoryPolicy.KEEP_LAST)

        def reliable(stream):
            return QoSProfile(depth=max(10, 2 * plan.burst[stream]), reliability=ReliabilityPolicy.RELIABLE,
                              durability=DurabilityPolicy.VOLATILE, history=HistoryPolicy.KEEP_LAST)

        self._pub_clock = self.create_publisher(Clock, "/clock", reliable("clock"))
        self._pub_displacement = self.create_publisher(Vector3Stamped, "trough/displacement", sensor("displacement"))
        self._pub_tau = self.create_publisher(JointState, "eliminator/tau", sensor("displacement"))
        self._pub_feed_velocity = self.create_publisher(TwistStamped, "feed/velocity", sensor("displacement"))
        self._pub_joints = self.create_publisher(JointState, "joint_states", reliable("joint_state"))
        self._pub_particles = self.create_publisher(PoseArray, "feed/particles", sensor("particles"))
        self._pub_diagnostics = self.create_publisher(DiagnosticArray, "/diagnostics", 10)
        self.create_subscription(JointState, "drive/motor_supply", self._on_supply, _LATCHED)
        for name, handler in (("pause", self._pause), ("resume", self._resume), ("step", self._step),
                              ("reset", self._reset)):
            self.create_service(Trigger, f"sim/{name}", self._service(handler))
        on_change(self, SIM_PARAMS, self._on_parameters)
        self._make_messages()

        self._last_report = (time.monotonic(), 0.0, 0.0)  # wall, integrated s, slipped s
        # Wall clock: health reports must keep coming when simulation time stalls.
        self.create_timer(self._diagnostics_period_s, self._publish_diagnostics,
                          clock=RclClock(clock_type=ClockType.STEADY_TIME))
        self._publish_clock(self._sim.time_s)
        p = self._plan
        start = (f"presynchronised at {self._initial_speed:g} rad/s" if self._initial_speed > 0
                 else "at rest, motors unpowered until drive/motor_supply")
        self.get_logger().info(
            f"simulation ready: {self._sim.scheme}, dt {self._sim.dt:g} s, {self._sim.n_sub} sub-steps, chunks of "
            f"{p.chunk_s:g} s, real-time factor {self._pacer.real_time_factor:g}, feed "
            f"{self._sim.feed_mass_kg:g} kg, {self._sim.values['excitation_n']} N; {start}")
        self._worker = threading.Thread(target=self._work, name="sim_worker", daemon=True)
        self._worker.start()

    # --- state (worker thread, or before it starts) ------------------------------------------------
    def _start_state(self) -> None:
        if self._initial_speed > 0.0:
            self._sim.presynchronise(self._initial_speed, (1.0 - _DRIVE_BREAKDOWN_SLIP) * self._initial_speed)
        else:
            self._sim.reset()
        self._equilibrium = static_equilibrium(self._sim.p)

    def _apply_supply(self) -> None:
        while self._supply_in:
            supply = self._supply_in.popleft()
            try:
                self._sim.set_supply(*supply)
            except ConfigError as exc:
                self.get_logger().warning(f"drive/motor_supply refused: {exc}; the last good supply is kept",
                                          throttle_duration_sec=5.0)
                continue
            self._drive_supply = supply

    def _chunk(self) -> None:
        """Integrate one chunk and publish it (worker thread)."""
        self._apply_supply()
        sim, plan = self._sim, self._plan
        t0 = sim.time_s
        try:
            record = sim.advance(plan.chunk_s, plan.period_s)
        except DivergenceError as exc:
            self._integrated_s += sim.time_s - t0
            self._diverge(exc.last_good_time_s)
            return
        self._integrated_s += sim.time_s - t0
        self._publish(record)

    def _diverge(self, last_good_s: float) -> None:
        self._diverged_at = last_good_s
        self.get_logger().error(f"the simulation diverged (non-finite state) after t = {last_good_s:.6f} s; "
                                "integration stopped, the last good state is kept; call sim/reset")

    def _work(self) -> None:
        try:
            while not self._stopping.is_set():
                idle = self._paused or self._diverged_at is not None
                self._serve(_IDLE_WAIT_S if idle else 0.0)
                if self._paused or self._diverged_at is not None:
                    continue
                delay = self._pacer.delay_s(self._sim.time_s + self._plan.chunk_s, time.monotonic())
                if delay > 0.0:
                    self._serve(delay)  # a request (pause, reset, new factor) ends the wait early
                    continue
                started = time.monotonic()
                self._chunk()
                self._pacer.chunk_done(self._plan.chunk_s, self._sim.time_s, started, time.monotonic())
        except Exception as exc:  # noqa: BLE001 - reported in /diagnostics; the node stays up
            # a signal shuts the context down before destroy_node stops the worker: not a failure
            if not self._stopping.is_set() and self.context.ok():
                self._worker_error = f"{type(exc).__name__}: {exc}"
                self.get_logger().error(f"the simulation worker stopped: {self._worker_error}")

    def _serve(self, wait_s: float) -> None:
        """Run the queued requests; wait up to ``wait_s`` for the first one."""
        try:
            request = self._requests.get(timeout=wait_s) if wait_s > 0.0 else self._requests.get_nowait()
        except queue.Empty:
            return
        while True:
            try:
                request.result = request.run()
            except ConfigError as exc:
                request.result = (False, str(exc))
            except Exception as exc:
                request.result = (False, f"the simulation worker failed: {type(exc).__name__}: {exc}")
                raise
            finally:
                request.done.set()
            try:
                request = self._requests.get_nowait()
            except queue.Empty:
                return

    # --- requests (run by the worker between chunks) -----------------------------------------------
    def _pause(self) -> tuple[bool, str]:
        already = self._paused
        self._paused = True
        return True, f"{'already ' if already else ''}paused at t = {self._sim.time_s:.6f} s"

    def _resume(self) -> tuple[bool, str]:
        if self._diverged_at is not None:
            return False, self._diverged_message()
        was = self._paused
        self._paused = False
        self._pacer.restart()
        return True, f"{'resumed' if was else 'already running'} at t = {self._sim.time_s:.6f} s"

    def _step(self) -> tuple[bool, str]:
        if self._diverged_at is not None:
            return False, self._diverged_message()
        if not self._paused:
            return False, "sim/step advances one chunk while paused; call sim/pause first"
        self._chunk()
        if self._diverged_at is not None:
            return False, self._diverged_message()
        return True, f"stepped {self._plan.chunk_s:g} s to t = {self._sim.time_s:.6f} s (paused)"

    def _reset(self) -> tuple[bool, str]:
        self._start_state()
        if self._drive_supply is not None:  # the drive has spoken: its supply, not the presynchronised one
            self._sim.set_supply(*self._drive_supply)
        cleared = self._diverged_at is not None
        self._diverged_at = None
        self._pacer.restart()
        self._publish_clock(self._sim.time_s)
        state = "presynchronised" if self._initial_speed > 0 else "at rest"
        return True, (f"reset to the initial state ({state}) at t = {self._sim.time_s:g} s"
                      + ("; divergence cleared" if cleared else "") + ("; still paused" if self._paused else ""))

    def _diverged_message(self) -> str:
        return f"the simulation diverged after t = {self._diverged_at:.6f} s; call sim/reset"

    # --- callbacks (executor thread) -------------------------------------------------------------------
    def _ask(self, run: Callable[[], tuple[bool, str]], wait: bool = True) -> tuple[bool, str]:
        if self._worker_error:
            return False, f"the simulation worker stopped: {self._worker_error}"
        request = _Request(run, threading.Event())
        self._requests.put(request)
        if not wait:
            return True, ""
        if not request.done.wait(_REQUEST_TIMEOUT_S):
            return False, f"the simulation worker did not answer within {_REQUEST_TIMEOUT_S:g} s"
        return request.result

    def _service(self, handler):
        def callback(request, response):
            response.success, response.message = self._ask(handler)
            self.get_logger().info(f"sim/{handler.__name__.lstrip('_')}: {response.message}")
            return response
        return callback

    def _on_supply(self, msg: JointState) -> None:
        speeds = dict(zip(msg.name, msg.velocity))
        if not all(n in speeds for n in SUPPLY_NAMES):
            self.get_logger().warning(f"drive/motor_supply refused: names {list(msg.name)} with "
                                      f"{len(msg.velocity)} velocities; expected {list(SUPPLY_NAMES)}",
                                      throttle_duration_sec=5.0)
            return
        self._supply_in.append((float(speeds[SUPPLY_NAMES[0]]), float(speeds[SUPPLY_NAMES[1]])))

    def _on_parameters(self, changes: Mapping[str, Any]) -> None:
        def apply() -> tuple[bool, str]:
            sim = self._sim
            if "feed_mass_kg" in changes:
                sim.set_feed_mass(changes["feed_mass_kg"])
                self._equilibrium = static_equilibrium(sim.p)
            if "excitation_n" in changes:
                sim.set_excitation(changes["excitation_n"])
            if "real_time_factor" in changes:
                self._pacer.real_time_factor = changes["real_time_factor"]
                self._pacer.restart()
            self.get_logger().info(
                "applied at t = %.6f s: %s" % (sim.time_s, ", ".join(f"{k} = {v!r}" for k, v in changes.items())))
            return True, ""
        self._ask(apply, wait=False)

    # --- outputs ---------------------------------------------------------------------------------------
    def _make_messages(self) -> None:
        """Messages reused for every sample (publish serialises at once)."""
        self._m_clock = Clock()
        self._m_displacement = Vector3Stamped()
        self._m_displacement.header.frame_id = FRAME_ID
        self._m_tau = JointState(name=["eliminator_tau"])
        self._m_tau.header.frame_id = FRAME_ID
        self._m_velocity = TwistStamped()
        self._m_velocity.header.frame_id = FRAME_ID
        self._m_joints = JointState(name=list(L.JOINT_NAMES))
        self._m_joints.header.frame_id = FRAME_ID
        self._m_particles = PoseArray(poses=[Pose() for _ in range(L.N_PARTICLES)])
        self._m_particles.header.frame_id = FRAME_ID
        # PoseArray index column * N_LAYERS + layer; the state is layer-major
        self._particle_order = np.array([L.particle_index(c, j) for c in range(L.N_COLUMNS)
                                         for j in range(L.N_LAYERS)])
        columns = (np.arange(L.N_COLUMNS) - (L.N_COLUMNS - 1) / 2.0) * self._sim.p[L.P_D]
        self._particle_x0 = np.repeat(columns, L.N_LAYERS)
        self._particle_z0 = self._sim.p[L.P_H_SURF] + np.tile(np.arange(L.N_LAYERS) * DISPLAY_LAYER_SPACING_M,
                                                               L.N_COLUMNS)

    def _publish_clock(self, t_s: float) -> None:
        _stamp(self._m_clock.clock, t_s)
        self._pub_clock.publish(self._m_clock)

    def _publish(self, record: Record) -> None:
        if len(record.t) == 0:
            return
        plan = self._plan
        x0, y0, a0, tau0 = self._equilibrium
        q = record.q - np.array([x0, y0, a0, 0.0, 0.0, tau0])
        # vibrator angles wrapped to [-pi, pi); their speeds carry the unwrapped motion
        q[:, L.PHI1:L.PHI2 + 1] = np.mod(q[:, L.PHI1:L.PHI2 + 1] + math.pi, 2.0 * math.pi) - math.pi
        qd = record.qd
        k_tau = self._sim.p[L.P_K_TAU]
        t = record.t
        chosen = {}
        for stream in plan.STREAMS:
            chosen[stream] = np.zeros(len(t), dtype=bool)
            chosen[stream][plan.select(stream, t)] = True
        # in time order, /clock first: a sample never arrives before its time has been announced
        for i in np.nonzero(np.logical_or.reduce(list(chosen.values())))[0]:
            t_s = float(t[i])
            if chosen["clock"][i]:
                self._publish_clock(t_s)
            if chosen["displacement"][i]:
                self._publish_fast(t_s, q[i], qd[i], float(record.feed_velocity[i]), k_tau)
            if chosen["joint_state"][i]:
                self._publish_joints(t_s, q[i], qd[i])
            if chosen["particles"][i]:
                self._publish_particles(t_s, record.xi[i], record.eta[i], y0)

    def _publish_fast(self, t_s: float, q: np.ndarray, qd: np.ndarray, feed_velocity: float, k_tau: float) -> None:
        m = self._m_displacement
        _stamp(m.header.stamp, t_s)
        m.vector.x, m.vector.z = float(q[L.X]), float(q[L.Y])
        self._pub_displacement.publish(m)
        m = self._m_tau
        _stamp(m.header.stamp, t_s)
        tau = float(q[L.TAU])
        m.position, m.velocity, m.effort = [tau], [float(qd[L.TAU])], [-k_tau * tau]
        self._pub_tau.publish(m)
        m = self._m_velocity
        _stamp(m.header.stamp, t_s)
        m.twist.linear.x = feed_velocity
        self._pub_feed_velocity.publish(m)

    def _publish_joints(self, t_s: float, q: np.ndarray, qd: np.ndarray) -> None:
        m = self._m_joints
        _stamp(m.header.stamp, t_s)
        m.position, m.velocity = q.tolist(), qd.tolist()
        self._pub_joints.publish(m)

    def _publish_particles(self, t_s: float, xi: np.ndarray, eta: np.ndarray, y0: float) -> None:
        m = self._m_particles
        _stamp(m.header.stamp, t_s)
        xs = (self._particle_x0 + xi[self._particle_order]).tolist()
        zs = (self._particle_z0 + eta[self._particle_order] - y0).tolist()
        for pose, x, z in zip(m.poses, xs, zs):
            pose.position.x, pose.position.z = x, z
        self._pub_particles.publish(m)

    def _publish_diagnostics(self) -> None:
        now = time.monotonic()
        wall0, integrated0, slipped0 = self._last_report
        integrated, slipped = self._integrated_s, self._pacer.slipped_s
        self._last_report = (now, integrated, slipped)
        achieved = (integrated - integrated0) / (now - wall0) if now > wall0 else 0.0
        sim, pacer = self._sim, self._pacer
        target = pacer.real_time_factor
        status = DiagnosticStatus(name=I.status_name(self.get_fully_qualified_name(), I.STATUS_WHAT[NODE_NAME]),
                                  hardware_id="simulation")
        if self._worker_error:
            state = "stopped"
            status.level, status.message = DiagnosticStatus.ERROR, f"simulation worker stopped: {self._worker_error}"
        elif self._diverged_at is not None:
            state = "diverged"
            status.level = DiagnosticStatus.ERROR
            status.message = (f"diverged after t = {self._diverged_at:.6f} s (non-finite state): integration "
                              "stopped, last good state kept; call sim/reset")
        elif self._paused:
            state = "paused"
            status.level, status.message = DiagnosticStatus.OK, f"paused at t = {sim.time_s:.3f} s"
        elif target > 0.0 and (slipped > slipped0 or pacer.lag_s > 0.5 * Pacer.MAX_LAG_S):
            state = "running"
            status.level = DiagnosticStatus.WARN
            status.message = (f"cannot keep pace: real-time factor {achieved:.3f} of {target:g} (lag "
                              f"{pacer.lag_s:.2f} s; schedule moved {slipped - slipped0:.2f} s in the last "
                              f"{now - wall0:.1f} s)")
        else:
            state = "running"
            status.level = DiagnosticStatus.OK
            status.message = (f"running at real-time factor {achieved:.3f}"
                              + (" (as fast as possible)" if target == 0.0 else f" (target {target:g})"))
        status.values = [KeyValue(key=k, value=v) for k, v in (
            ("state", state),
            ("real_time_factor", f"{achieved:.4f}"),
            ("target_real_time_factor", f"{target:g}"),
            ("lag_s", f"{pacer.lag_s:.4f}"),
            ("slipped_s", f"{slipped:.4f}"),
            ("chunk_overruns", str(pacer.overruns)),
            ("sim_time_s", f"{sim.time_s:.6f}"),
            ("last_good_time_s", "" if self._diverged_at is None else f"{self._diverged_at:.6f}"),
            ("feed_mass_kg", f"{sim.feed_mass_kg:.6g}"),
            ("excitation_n", str(sim.values["excitation_n"])),
            ("synchronous_speed_rad_s", f"{sim.omega_ss:.6g}"),
            ("breakdown_speed_rad_s", f"{sim.p[L.P_OMEGA_UT]:.6g}"),
            ("vibrator_1_speed_rad_s", f"{sim.state[L.V_PHI1]:.6g}"),
            ("vibrator_2_speed_rad_s", f"{sim.state[L.V_PHI2]:.6g}"),
        )]
        msg = DiagnosticArray(status=[status])
        _stamp(msg.header.stamp, sim.time_s)
        self._pub_diagnostics.publish(msg)

    def destroy_node(self) -> None:
        self._stopping.set()
        self._requests.put(_Request(lambda: (True, ""), threading.Event()))  # wake an idle worker
        self._worker.join(timeout=10.0)
        super().destroy_node()


def main(args=None):
    node_main.run(NODE_NAME, SIM_PARAMS, SimNode, args, check=SamplingPlan)


if __name__ == "__main__":
    main()
