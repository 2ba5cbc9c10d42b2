"""Plays a scenario on the live twin through its ROS interfaces (``conveyor-twin up --scenario``).

Events go where a user's would: the drive's setpoint topic and start/stop/reset_fault services,
sim_node's parameters (feed mass, excitation, end stop). They fire when ``/clock`` reaches their
time. Phases are measured from the published samples the way ``steady`` measures
(``physics.window.Window`` on the joint_states samples; the transport velocity from the particles'
travel between the first and last feed/particles sample), so the viewer's run and ``conveyor-twin
run`` can be compared.
Waits need the block-by-block judgement of the headless player: a scenario with waits is refused.
"""

from __future__ import annotations

import json
import math
import threading
import time
from typing import Any, Callable

import numpy as np

from conveyor_twin.errors import ConfigError
from conveyor_twin.nodes import interface as I
from conveyor_twin.nodes.client import ClientStopped
from conveyor_twin.physics import layout as L
from conveyor_twin.physics.simulation import Record, Simulation
from conveyor_twin.runner.measure import evaluate, window_results
from conveyor_twin.runner.scenario import Scenario, ramp_reaches

#: how often a continuous loading sets the feed mass, simulated s
FEED_RATE_PERIOD_S = 0.1
#: wall seconds the player waits, once it hears every stream it measures, before it resumes the
#: sim: the sim publishes a stream only to readers it has met, and it meets them a moment later
MATCH_MARGIN_S = 0.5
#: the event actions that set the sim_node parameter of their name
SIM_PARAMETER_ACTIONS = ("excitation_n", "eliminator_stop_enabled", "feed_mass_kg")


def check_playable(scenario: Scenario) -> None:
    if scenario.waits:
        raise ConfigError(
            f"{scenario.path}: waits are judged by the headless player only; play it "
            "with `conveyor-twin run`, or leave the waits out for `up --scenario`"
        )


def record_from_samples(joints: dict) -> Record:
    """A Record on the joint_states stamps (ms keys -> (positions, velocities)).

    The vibrator angles are unwrapped (published wrapped to [-pi, pi)); positions are from the
    static equilibrium, which the harmonic measurement does not see.
    """
    keys = sorted(joints)
    data = np.zeros((len(keys), L.N_REC))
    for n, k in enumerate(keys):
        pos, vel = joints[k]
        data[n, L.REC_Q : L.REC_Q + L.N_Q] = pos
        data[n, L.REC_QD : L.REC_QD + L.N_Q] = vel
    angles = slice(L.REC_Q + L.PHI1, L.REC_Q + L.PHI2 + 1)
    if keys:
        data[:, angles] = np.unwrap(data[:, angles], axis=0)
    return Record(np.array(keys) * 1e-3, data)


def transport_velocity(mean_x: dict) -> float | None:
    """Mean horizontal velocity of the particles from their mean (unwrapped) position at the first
    and the last sample (ms keys -> m): the time mean of the instantaneous mean velocity, which is
    what ``steady`` averages, and it needs only two of the best-effort samples to arrive."""
    if len(mean_x) < 2:
        return None
    first, last = min(mean_x), max(mean_x)
    return (mean_x[last] - mean_x[first]) / ((last - first) * 1e-3)


def playback_verdict(sc: Scenario, results: dict, clock_s: float, finished: bool) -> str:
    """The one line that ends a playback. One stopped before its end (Ctrl-C, ``up --duration``)
    judges the expectations of the phases it measured only: the others were not played, which is
    not a failure."""
    expectations = evaluate(sc, results, [])
    if finished:
        head = f"scenario '{sc.name}' played to t = {clock_s:.2f} s"
    else:
        expectations = [e for e in expectations if e.get("phase") in results]
        when = f"at t = {clock_s:.2f} s" if clock_s >= 0.0 else "before its first /clock"
        head = (
            f"scenario '{sc.name}' stopped {when}, before its end at "
            f"{sc.duration_s:g} s ({len(results)}/{len(sc.phases)} phases measured)"
        )
    held = sum(e["passed"] for e in expectations)
    return f"{head}: {held}/{len(expectations)} expectations hold" + (
        "" if held == len(expectations) else "; FAILED"
    )


class ScenarioPlayer:
    """One playback on the graph of ``node`` (the caller spins nothing else on it)."""

    def __init__(
        self,
        scenario: Scenario,
        sim_values: dict,
        pole_pairs: int,
        client,
        report: Callable[[str], None],
    ):
        check_playable(scenario)
        self.scenario = scenario
        self.sim = Simulation(sim_values)  # only the bookkeeping of steady's operating point
        self.pole_pairs = pole_pairs
        self.client = client
        self.report = report
        self.clock_s = -1.0
        self._streams = {"joints": {}, "feed": {}}
        self._lock = threading.Lock()
        self._drive_hz: list[tuple[float, float]] = []
        self._subscribe(client.node)
        # the clients the events call, made now: met by the time of their event, they send at
        # once instead of waiting for the match (and, sent once, FIRST_REQUEST_DELAY_S more)
        for event in scenario.events:
            for action, value in event.actions:
                if action in SIM_PARAMETER_ACTIONS or action == "feed_rate_kg_s":  # sets the mass
                    client.prepare_parameters(I.SIM_NODE)
                elif action == "drive":
                    client.prepare_trigger(f"drive/{value}")

    def _keep(self, t: float) -> bool:
        return any(p.from_s - 1e-6 <= t <= p.to_s + 1e-6 for p in self.scenario.phases)

    def _subscribe(self, node) -> None:
        from geometry_msgs.msg import PoseArray
        from rclpy.qos import QoSProfile, ReliabilityPolicy
        from rosgraph_msgs.msg import Clock
        from sensor_msgs.msg import JointState
        from std_msgs.msg import Float64

        sensor = QoSProfile(depth=5000, reliability=ReliabilityPolicy.BEST_EFFORT)

        def stamp(h) -> float:
            return h.stamp.sec + h.stamp.nanosec * 1e-9

        def store(stream: str, t: float, value: Any) -> None:
            if self._keep(t):
                with self._lock:
                    self._streams[stream][round(t * 1000)] = value

        def on_clock(m) -> None:
            self.clock_s = m.clock.sec + m.clock.nanosec * 1e-9

        # a namespaced twin keeps its own clock (/NS/clock)
        clock = node.create_subscription(
            Clock, I.clock_topic(self.client.namespace), on_clock, 100
        )
        # joint_states is reliable (all six coordinates and speeds); feed/particles best effort
        joints = node.create_subscription(
            JointState,
            "joint_states",
            lambda m: store("joints", stamp(m.header), (list(m.position), list(m.velocity))),
            1000,
        )
        feed = node.create_subscription(
            PoseArray,
            "feed/particles",
            lambda m: store(
                "feed", stamp(m.header), float(np.mean([p.position.x for p in m.poses]))
            ),
            sensor,
        )
        drive = node.create_subscription(
            Float64,
            "drive/output_frequency",
            lambda m: (
                self._drive_hz.append((self.clock_s, m.data)) if self._keep(self.clock_s) else None
            ),
            100,
        )
        self._measured = (clock, joints, feed, drive)

    def _start(self, spin_once: Callable[[], None], stopping: threading.Event) -> None:
        """Resume the sim (``up --scenario`` starts it paused at t = 0) once every stream the
        phases are measured from has a publisher here, so that no phase misses its first
        samples (a phase from 1 s had missed up to 1.2 s of them while the player met the twin)."""
        deadline = time.monotonic() + self.client.timeout_s
        while not stopping.is_set() and not all(s.get_publisher_count() for s in self._measured):
            if time.monotonic() > deadline:
                self.report(
                    "not every measured stream (/clock, joint_states, feed/particles, "
                    f"drive/output_frequency) was heard within {self.client.timeout_s:g} s; "
                    "resuming the sim anyway"
                )
                break
            spin_once()
        until = time.monotonic() + MATCH_MARGIN_S
        while not stopping.is_set() and time.monotonic() < until:
            spin_once()
        if stopping.is_set():  # a stopping twin is not to be started
            return
        reply = self.client.trigger("sim/resume")
        if not reply.success:
            self.report(f"sim/resume refused: {reply.message}")

    # --- events ---------------------------------------------------------------------------------
    def _apply(self, event) -> None:
        for action, value in event.actions:
            try:
                ok, why = self._act(event, action, value)
            except ClientStopped:
                self.report(
                    f"t = {self.clock_s:.2f} s: {action} {value!r} cut short: the playback stopped"
                )
                raise
            self.report(
                f"t = {self.clock_s:.2f} s: {action} {value!r}"
                + ("" if ok else f" refused: {why}")
            )

    def _act(self, event, action: str, value) -> tuple[bool, str]:
        """One action of ``event``: whether it was taken, and why not."""
        c = self.client
        if action in SIM_PARAMETER_ACTIONS:
            result = c.set_parameter(I.SIM_NODE, action, value)
            return result.successful, result.reason
        if action == "feed_rate_kg_s":
            self._ramp = (value, event.until_kg, self.clock_s)
            return True, ""
        if action in ("setpoint_hz", "setpoint_rad_s"):
            c.send_setpoint(
                value if action == "setpoint_hz" else value * self.pole_pairs / (2.0 * math.pi)
            )
            return True, ""
        reply = c.trigger(f"drive/{value}")
        return reply.success, reply.message

    def _ramp_feed(self) -> None:
        rate, until, since = self._ramp
        if not ramp_reaches(rate, until, self._feed_kg):  # at or past its mass: nothing to ramp
            self._ramp = None
            return
        if self.clock_s - since < FEED_RATE_PERIOD_S:
            return
        mass = self._feed_kg + rate * (self.clock_s - since)
        done = (rate > 0 and mass >= until) or (rate < 0 and mass <= until)
        mass = until if done else mass
        self.client.set_parameter(I.SIM_NODE, "feed_mass_kg", float(mass))
        self._feed_kg = mass
        self._ramp = None if done else (rate, until, self.clock_s)

    # --- phases ---------------------------------------------------------------------------------
    def _measure(self, phase) -> dict:
        lo, hi = round(phase.from_s * 1000), round(phase.to_s * 1000)
        with self._lock:
            parts = [
                {k: v for k, v in self._streams[name].items() if lo < k <= hi}
                for name in ("joints", "feed")
            ]
        joints, feed = parts
        record = record_from_samples(joints)
        out = {
            "name": phase.name,
            "from_s": phase.from_s,
            "to_s": phase.to_s,
            "samples": len(record.t),
            "feed_samples": len(feed),
        }
        out.update(window_results(self.sim, record) if len(record.t) > 10 else {})
        out["transport_velocity_m_s"] = transport_velocity(feed)
        hz = [f for t, f in self._drive_hz if phase.from_s <= t <= phase.to_s]
        out["drive_output_hz"] = float(np.mean(hz)) if hz else None
        return out

    def play(self, spin_once: Callable[[], None], stopping: threading.Event) -> list[dict]:
        """Fire the events and measure the phases as /clock passes them; the phase results."""
        sc = self.scenario
        events = list(sc.events)
        pending = list(sc.phases)
        results: dict[str, dict] = {}
        try:
            self._start(spin_once, stopping)
            self._fire(spin_once, stopping, events, pending, results)
        except ClientStopped:  # stopped while a call waited (the sim compiling its physics)
            pass
        finished = not (events or pending) and self.clock_s >= sc.duration_s - 1e-9
        self.report(playback_verdict(sc, results, self.clock_s, finished))
        return [results[p.name] for p in sc.phases if p.name in results]

    def _fire(self, spin_once, stopping, events: list, pending: list, results: dict) -> None:
        """Take ``events`` and ``pending`` phases off as /clock passes them, into ``results``."""
        sc = self.scenario
        self._ramp = None
        self._feed_kg = self.sim.feed_mass_kg
        while not stopping.is_set() and (events or pending or self.clock_s < sc.duration_s):
            spin_once()
            t = self.clock_s
            if t < 0.0:
                continue
            while events and events[0].at_s <= t + 1e-9:
                event = events.pop(0)
                if any(a == "feed_mass_kg" for a, _ in event.actions):
                    self._feed_kg = dict(event.actions)["feed_mass_kg"]
                    self._ramp = None
                self._apply(event)
            if self._ramp is not None:
                self._ramp_feed()
            for phase in [p for p in pending if t >= p.to_s + 0.05]:
                pending.remove(phase)
                results[phase.name] = self._measure(phase)
                self.report(f"phase {json.dumps(results[phase.name])}")
