"""sim_node as a real process, observed and driven over DDS by the test's own rclpy node.

One node for the module: presynchronised at 160 rad/s with 1.0 kg of feed, default rates and chunks
(shipped config). The first seconds of simulation are recorded once and compared with the ROS-free
core run in this process with the same parameters; the later tests change the running node
(pacing, feed mass, pause/step, divergence and reset), each from the state the module started it
in (the ``running`` fixture), so they do not depend on their order.
"""

import math
import subprocess
import sys
import threading
import time
from pathlib import Path

import numpy as np
import pytest
from diagnostic_msgs.msg import DiagnosticArray
from geometry_msgs.msg import PoseArray, TwistStamped, Vector3Stamped
from rclpy.qos import QoSProfile, ReliabilityPolicy
from rosgraph_msgs.msg import Clock
from sensor_msgs.msg import JointState

from processes import start_node, stop_process  # noqa: F401 - stop_process: modules import it
from ros_graph import GraphNode, private_env
from conveyor_twin.params.sim import SIM_PARAMS
from conveyor_twin.params.spec import load_node_params
from conveyor_twin.physics import layout as L
from conveyor_twin.physics.simulation import Record, Simulation
from conveyor_twin.runner.twin import TwinRunner
from conveyor_twin.physics.steady import harmonic, motion_ellipse, whole_periods

ROOT = Path(__file__).resolve().parent.parent
SPEED = 160.0
FEED_KG = 1.0
_SHIPPED = load_node_params(SIM_PARAMS, "sim_node")
RATES = {
    "displacement": _SHIPPED["displacement_rate_hz"],
    "joint_states": _SHIPPED["joint_state_rate_hz"],
    "particles": _SHIPPED["particles_rate_hz"],
    "clock": _SHIPPED["clock_rate_hz"],
}
CHUNK_S = 0.01
RECORD_S = 2.5  # simulation time recorded for the comparison with the core
SENSOR = QoSProfile(depth=5000, reliability=ReliabilityPolicy.BEST_EFFORT)


def stamp_s(stamp):
    return stamp.sec + stamp.nanosec * 1e-9


class Probe(GraphNode):
    """Recorders for everything sim_node publishes, and the client side of its services."""

    def __init__(self):
        super().__init__("sim_probe")
        self.clock = []  # (wall s, sim s)
        self.displacement = []  # (stamp, x, z, frame)
        self.tau = []  # (stamp, position, velocity, effort)
        self.feed_velocity = []  # (stamp, v)
        self.joints = []  # (stamp, names, positions, velocities)
        self.particles = []  # (stamp, n poses, frame, xs, zs)
        self.diagnostics = []  # (wall s, level, message, values)
        n = self.node
        n.create_subscription(
            Clock,
            "/clock",
            lambda m: self.clock.append((time.monotonic(), stamp_s(m.clock))),
            5000,
        )
        n.create_subscription(DiagnosticArray, "/diagnostics", self._on_diagnostics, 100)
        self._streams = []

    def record_streams(
        self, names=("displacement", "tau", "feed_velocity", "joints", "particles")
    ):
        """Subscribe the sample streams (a Python executor cannot take all of them for long on a
        busy machine)."""
        n = self.node
        subscriptions = {
            "displacement": (
                Vector3Stamped,
                "trough/displacement",
                lambda m: self.displacement.append(
                    (stamp_s(m.header.stamp), m.vector.x, m.vector.z, m.header.frame_id)
                ),
            ),
            "tau": (
                JointState,
                "eliminator/tau",
                lambda m: self.tau.append(
                    (stamp_s(m.header.stamp), m.position[0], m.velocity[0], m.effort[0])
                ),
            ),
            "feed_velocity": (
                TwistStamped,
                "feed/velocity",
                lambda m: self.feed_velocity.append((stamp_s(m.header.stamp), m.twist.linear.x)),
            ),
            "joints": (
                JointState,
                "joint_states",
                lambda m: self.joints.append(
                    (stamp_s(m.header.stamp), list(m.name), list(m.position), list(m.velocity))
                ),
            ),
            "particles": (
                PoseArray,
                "feed/particles",
                lambda m: self.particles.append(
                    (
                        stamp_s(m.header.stamp),
                        len(m.poses),
                        m.header.frame_id,
                        [p.position.x for p in m.poses],
                        [p.position.z for p in m.poses],
                    )
                ),
            ),
        }
        for name in names:
            self._streams.append(n.create_subscription(*subscriptions[name], SENSOR))

    def stop_streams(self):
        for subscription in self._streams:
            self.node.destroy_subscription(subscription)
        self._streams = []

    def _on_diagnostics(self, msg):
        for s in msg.status:
            if s.name == "/sim_node: simulation":
                self.diagnostics.append(
                    (
                        time.monotonic(),
                        ord(s.level),
                        s.message,
                        {kv.key: kv.value for kv in s.values},
                    )
                )

    def sim_time(self):
        return self.clock[-1][1] if self.clock else 0.0

    def next_diagnostics(self, what="/diagnostics"):
        seen = len(self.diagnostics)
        self.spin_until(lambda: len(self.diagnostics) > seen, what=what)
        return self.diagnostics[-1]

    def trigger(self, name):
        return self.client.trigger(f"sim/{name}")

    def set(self, name, value):
        return self.client.set_parameter("sim_node", name, value)


def core_reference(until_s):
    """The ROS-free core with the node's parameters over the recorded stretch (runs while the test
    spins)."""
    values = load_node_params(SIM_PARAMS, "sim_node", overrides={"feed_mass_kg": FEED_KG})
    sim = Simulation(values)
    sim.presynchronise(SPEED, 0.9 * SPEED)
    return sim, sim.advance(until_s, 1.0 / RATES["displacement"])


def runner_reference(until_s):
    """The TwinRunner with the node's parameters, chunk by chunk as the node runs it."""
    values = load_node_params(
        SIM_PARAMS,
        "sim_node",
        overrides={"feed_mass_kg": FEED_KG, "initial_synchronous_speed_rad_s": SPEED},
    )
    runner = TwinRunner(values)
    chunks = []
    while runner.time_s < until_s - 1e-9:
        chunks.append(runner.chunk())
    record = Record.concatenate(chunks)
    return record, runner.coordinates(record)


@pytest.fixture(scope="module")
def sim(graph, tmp_path_factory):
    log_dir = tmp_path_factory.mktemp("sim")
    _, proc, log = start_node(
        "sim_node",
        log_dir,
        graph,
        f"initial_synchronous_speed_rad_s:={SPEED}",
        f"feed_mass_kg:={FEED_KG}",
        "diagnostics_period_s:=0.5",
    )
    probe = Probe()
    probe.record_streams()
    reference = {}
    worker = None
    try:
        # The node starts integrating when it is ready, whether or not this probe has been matched
        # yet: the recorded stretch starts at the first sample that arrives.
        probe.spin_until(lambda: probe.clock, timeout_s=90.0, what="the first /clock")
        start = probe.clock[0][1]
        probe.window = (start, start + RECORD_S)
        # The numba kernels release the GIL: the core integrates while this thread receives.
        worker = threading.Thread(
            target=lambda: reference.update(
                zip(("sim", "record"), core_reference(probe.window[1]))
            )
        )
        worker.start()
        probe.spin_until(
            lambda: probe.sim_time() >= probe.window[1] + 0.05,
            timeout_s=90.0,
            what=f"{RECORD_S} s of simulation time",
        )
        # The best-effort 1 kHz streams trail the reliable /clock on a slow machine: take what is
        # still on its way before judging what arrived.
        probe.spin_until(
            lambda: all(
                getattr(probe, name) and getattr(probe, name)[-1][0] >= probe.window[1]
                for name in ("displacement", "tau", "feed_velocity")
            ),
            timeout_s=20.0,
            what="the fast streams up to the end of the recorded stretch",
        )
        worker.join()
        probe.reference = reference
        probe.stop_streams()
        probe.recorded = {
            name: list(getattr(probe, name))
            for name in ("clock", "displacement", "tau", "feed_velocity", "joints", "particles")
        }
        yield probe
    finally:
        if worker is not None:
            worker.join()
        probe.close()
        code = stop_process(proc)
        log.close()
        text = (log_dir / "sim_node.log").read_text()
        assert "Traceback" not in text, text
        assert code == 0, text


@pytest.fixture
def running(sim):
    """The running node as the module started it, whatever an earlier test left (so the tests
    that change it do not depend on their order): running at real time with FEED_KG."""
    state = sim.next_diagnostics()[3]["state"]
    if state == "diverged":
        assert sim.set("feed_mass_kg", FEED_KG).successful
        assert sim.trigger("reset").success
    elif state == "paused":
        assert sim.trigger("resume").success
    assert sim.set("real_time_factor", 1.0).successful
    assert sim.set("feed_mass_kg", FEED_KG).successful
    t = sim.sim_time()
    sim.spin_until(lambda: sim.sim_time() > t + 0.05, what="the simulation to run")


@pytest.mark.parametrize(
    "stream, attr",
    [
        ("displacement", "displacement"),
        ("displacement", "tau"),
        ("displacement", "feed_velocity"),
        ("joint_states", "joints"),
        ("particles", "particles"),
        ("clock", "clock"),
    ],
)
def test_every_topic_arrives_with_simulation_stamps_at_its_configured_rate(sim, stream, attr):
    start, end = sim.window
    t = np.array(sorted({s[1] if attr == "clock" else s[0] for s in sim.recorded[attr]}))
    t = t[(t >= start) & (t <= end)]
    rate = RATES[stream]
    # own stamps on the simulation grid: multiples of the period (whole chunks are published at
    # once)
    assert np.allclose(t * rate, np.rint(t * rate), atol=1e-6)
    # sensor-data QoS may lose a sample; the node sends them all, so nearly all arrive
    expected = round(RECORD_S * rate)
    assert 0.9 * expected <= len(t) <= expected + 1, (len(t), expected)
    measured_rate = (len(t) - 1) / (t[-1] - t[0])
    assert measured_rate == pytest.approx(rate, rel=0.10)
    assert np.median(np.diff(t)) == pytest.approx(1.0 / rate, rel=1e-6)


def test_messages_carry_the_documented_frames_names_and_force(sim):
    assert {s[3] for s in sim.recorded["displacement"]} == {"conveyor_base"}
    stamp, names, positions, velocities = sim.recorded["joints"][-1]
    assert tuple(names) == L.JOINT_NAMES and len(positions) == len(velocities) == 6
    k_tau = load_node_params(SIM_PARAMS, "sim_node")["eliminator_stiffness_n_m"]
    for _, tau, _, effort in sim.recorded["tau"][-20:]:
        assert effort == pytest.approx(-k_tau * tau, rel=1e-12, abs=1e-12)
    _, n, frame, xs, zs = sim.recorded["particles"][-1]
    assert n == 20 and frame == "conveyor_base"
    # index = column * 4 + layer, column 0 at x = -2d: columns 0.35 m apart, layers drawn 0.01 m
    # apart
    assert np.allclose(np.diff(np.array(xs).reshape(5, 4).mean(axis=1)), 0.35, atol=0.05)
    assert np.allclose(np.diff(np.array(zs).reshape(5, 4), axis=1), 0.01, atol=2e-3)
    # vibrator angles wrapped to [-pi, pi), both speeds near 160 rad/s less the slip
    angles = np.array([p[3:5] for _, _, p, _ in sim.recorded["joints"]])
    assert angles.min() >= -math.pi and angles.max() < math.pi
    speeds = np.array([v[3:5] for _, _, _, v in sim.recorded["joints"]])
    assert np.all((speeds > 0.9 * SPEED) & (speeds < SPEED))


def test_published_motion_is_the_cores_from_static_equilibrium(sim):
    ref_sim, record = sim.reference["sim"], sim.reference["record"]
    sag = (
        -FEED_KG * ref_sim.p[L.P_G] / (2 * ref_sim.p[L.P_K_Y])
    )  # y at rest under the feed: -m g / (2 k_y)
    by_time = {round(t * 1000): i for i, t in enumerate(record.t)}
    pairs = [
        (by_time[round(t * 1000)], x, z)
        for t, x, z, _ in sim.recorded["displacement"]
        if round(t * 1000) in by_time
    ]
    assert len(pairs) > 0.9 * RECORD_S * RATES["displacement"]
    i, x, z = (np.array(c) for c in zip(*pairs))
    assert np.allclose(x, record.q[i, L.X], rtol=0, atol=1e-12)
    assert np.allclose(z, record.q[i, L.Y] - sag, rtol=0, atol=1e-12)
    difference = max(np.abs(x - record.q[i, L.X]).max(), np.abs(z - record.q[i, L.Y] + sag).max())

    # The trough amplitude over whole periods of the recorded stretch, from the topic and from the
    # core.
    start, end = sim.window
    speed = float(np.mean(record.qd[:, L.PHI1]))
    t, x, z = (
        np.array(c)
        for c in zip(
            *[(s[0], s[1], s[2]) for s in sim.recorded["displacement"] if start <= s[0] <= end]
        )
    )
    window = whole_periods(t, speed)
    amplitude = motion_ellipse(
        harmonic(t[window], x[window], speed), harmonic(t[window], z[window], speed)
    )
    # the core over exactly the same sample times (the motion still settles: another window
    # differs)
    core = np.array([by_time[round(ti * 1000)] for ti in t[window]])
    core_amplitude = motion_ellipse(
        harmonic(record.t[core], record.q[core, L.X], speed),
        harmonic(record.t[core], record.q[core, L.Y], speed),
    )
    print(
        f"trough amplitude over {t[window][-1] - t[window][0]:.3f} s: "
        f"topic {amplitude.amplitude_m * 1e3:.5f} mm at {amplitude.direction_deg:.2f} deg, "
        f"core {core_amplitude.amplitude_m * 1e3:.5f} mm; largest sample "
        f"difference {difference:.2e} m"
    )
    assert amplitude.amplitude_m == pytest.approx(core_amplitude.amplitude_m, rel=1e-3)
    # about 1.09 mm at 29.5 deg near 160 rad/s with 1 kg; it beats by some +-5 % while it settles
    assert amplitude.amplitude_m == pytest.approx(1.09e-3, rel=0.10)
    assert amplitude.direction_deg == pytest.approx(29.5, abs=1.0)


def test_published_samples_are_the_runners_bit_for_bit(sim):
    record, q = runner_reference(sim.window[1])
    by_time = {round(t * 1000): i for i, t in enumerate(record.t)}
    pairs = [
        (by_time[round(t * 1000)], x, z)
        for t, x, z, _ in sim.recorded["displacement"]
        if round(t * 1000) in by_time
    ]
    # what arrived (best effort drops samples on a loaded machine) equals the runner's exactly
    assert len(pairs) > 0.1 * RECORD_S * RATES["displacement"]
    i, x, z = (np.array(c) for c in zip(*pairs))
    assert np.array_equal(x, q[i, L.X]) and np.array_equal(z, q[i, L.Y])
    core = sim.reference["record"]
    # the runner's chunks are the unsplit core run, sample for sample
    assert np.allclose(record.t, core.t[: len(record.t)], rtol=0, atol=1e-12)
    assert np.array_equal(record.data, core.data[: len(record.t)])
    joints = [
        (by_time[round(t * 1000)], pos, vel)
        for t, _, pos, vel in sim.recorded["joints"]
        if round(t * 1000) in by_time
    ]
    i = np.array([j[0] for j in joints])
    assert np.array_equal(np.array([j[1] for j in joints]), q[i])
    assert np.array_equal(np.array([j[2] for j in joints]), record.qd[i])


def test_joint_efforts_are_the_motor_torques_and_the_foundation_force_is_published(sim):
    from geometry_msgs.msg import WrenchStamped

    efforts, forces = [], []
    subs = [
        sim.node.create_subscription(
            JointState,
            "joint_states",
            lambda m: efforts.append((list(m.position), list(m.effort))),
            100,
        ),
        sim.node.create_subscription(
            WrenchStamped,
            "foundation/force",
            lambda m: forces.append((m.wrench.force.x, m.wrench.force.z)),
            SENSOR,
        ),
    ]
    try:
        sim.spin_until(lambda: len(efforts) > 50 and len(forces) > 50, what="efforts and forces")
    finally:
        for sub in subs:
            sim.node.destroy_subscription(sub)
    k_tau = load_node_params(SIM_PARAMS, "sim_node")["eliminator_stiffness_n_m"]
    for positions, effort in efforts[-20:]:
        assert len(effort) == 6 and all(math.isnan(e) for e in effort[:3])
        # Kloss torque at 0.14 % slip of a 10 % break-down slip: 2 M_ut s/s_k ~ 0.14 N m
        assert 0.05 < effort[3] < 0.3 and 0.05 < effort[4] < 0.3
        assert effort[5] == pytest.approx(-k_tau * positions[5], rel=1e-12)
    fx, fz = np.array(forces).T
    # springs of 2 x 71040 N/m under a ~1 mm motion and 1 kg of feed: some 100 N, the feed's weight
    # mean
    assert 30.0 < np.abs(fz - fz.mean()).max() < 400.0
    assert np.abs(fx).max() < 400.0


def pacing(sim, seconds=3.0):
    """Simulation seconds per wall second over ``seconds`` and the diagnostics seen meanwhile."""
    first_diag = len(sim.diagnostics)
    start = len(sim.clock)
    sim.spin_for(seconds)
    (w0, t0), (w1, t1) = sim.clock[start], sim.clock[-1]
    return (
        (t1 - t0) / (w1 - w0),
        sim.diagnostics[first_diag:],
        np.array([c[1] for c in sim.clock[start:]]),
    )


def at_real_time_factor(sim, factor):
    """Pacing over 3 wall seconds at ``factor``, from the next chunk on; then back to real time."""
    assert sim.set("real_time_factor", factor).successful
    try:
        sim.spin_for(1.0)  # the new schedule starts at the next chunk
        ratio, diags, clock = pacing(sim)
    finally:
        assert sim.set("real_time_factor", 1.0).successful
    print(
        f"real_time_factor {factor}: /clock advanced {ratio:.4f} s per wall s; diagnostics "
        f"{[d[2] for d in diags]}"
    )
    # continuous whatever the pace: no simulation time is ever dropped
    assert np.all(np.diff(clock) > 0) and np.diff(clock).max() <= CHUNK_S + 1e-9
    return ratio, diags


@pytest.mark.usefixtures("running")
def test_clock_follows_the_wall_clock_at_a_reachable_real_time_factor(sim):
    # a quarter of real time costs this node a fifth of a core: any machine that runs the suite
    # keeps it, so the pace itself is checked
    ratio, diags = at_real_time_factor(sim, 0.25)
    assert ratio == pytest.approx(0.25, rel=0.05)
    assert diags and all(d[1] == 0 for d in diags), diags


@pytest.mark.usefixtures("running")
def test_an_unreachable_real_time_factor_runs_flat_out_and_says_it_cannot_keep_pace(sim):
    ratio, diags = at_real_time_factor(sim, 1000.0)
    assert 0.25 < ratio < 1000.0  # faster than the paced run above, whatever the machine's load
    assert any(d[1] == 1 and "cannot keep pace" in d[2] for d in diags), diags


@pytest.mark.usefixtures("running")
def test_feed_mass_changes_at_run_time_and_bad_values_are_refused_with_the_reason(sim):
    result = sim.set("feed_mass_kg", 2.0)
    assert result.successful, result.reason
    sim.spin_until(
        lambda: sim.diagnostics and float(sim.diagnostics[-1][3]["feed_mass_kg"]) == 2.0,
        what="diagnostics with 2 kg",
    )
    assert sim.client.get_parameters("sim_node", ["feed_mass_kg"])["feed_mass_kg"] == 2.0
    for bad, shown in ((-1.0, "-1.0"), (math.nan, "nan")):
        result = sim.set("feed_mass_kg", bad)
        assert not result.successful
        assert (
            "feed_mass_kg" in result.reason
            and shown in result.reason
            and "allowed" in result.reason
        )
    result = sim.set("excitation_n", 50)
    assert not result.successful and "excitation_n" in result.reason and "40, 80" in result.reason
    result = sim.set("time_step_s", 1e-6)
    assert (
        not result.successful and "read-only" in result.reason and "time_step_s" in result.reason
    )
    assert sim.client.get_parameters("sim_node", ["feed_mass_kg"])["feed_mass_kg"] == 2.0
    t_before = sim.sim_time()
    sim.spin_until(lambda: sim.sim_time() > t_before + 0.1, what="the simulation to keep running")
    assert float(sim.next_diagnostics()[3]["feed_mass_kg"]) == 2.0
    assert sim.set("feed_mass_kg", FEED_KG).successful


@pytest.mark.usefixtures("running")
def test_pause_step_and_resume(sim):
    reply = sim.trigger("step")
    assert not reply.success and "sim/pause" in reply.message
    reply = sim.trigger("pause")
    assert reply.success and "paused at t =" in reply.message
    paused_at = float(reply.message.split("t = ")[1].split()[0])
    sim.spin_for(0.5)
    assert sim.sim_time() == pytest.approx(paused_at, abs=1e-9)
    assert sim.next_diagnostics()[3]["state"] == "paused"
    sim.record_streams(["displacement"])
    seen = len(sim.displacement)
    for n in (1, 2):
        reply = sim.trigger("step")
        assert reply.success, reply.message
        sim.spin_until(lambda: sim.sim_time() >= paused_at + n * CHUNK_S - 1e-9, what=f"step {n}")
        sim.spin_for(0.2)
        assert sim.sim_time() == pytest.approx(paused_at + n * CHUNK_S, abs=1e-9)
    stamps = sorted(s[0] for s in sim.displacement[seen:])
    assert stamps[-1] == pytest.approx(paused_at + 2 * CHUNK_S, abs=1e-9)
    assert len(stamps) >= 18  # 10 a step at 1 kHz, sensor-data QoS
    sim.stop_streams()
    reply = sim.trigger("resume")
    assert reply.success, reply.message
    sim.spin_until(lambda: sim.sim_time() > paused_at + 0.2, what="time to run on after resume")


@pytest.mark.usefixtures("running")
def test_divergence_stops_integration_with_an_error_and_reset_recovers(sim):
    # 0.1 g of feed is allowed but far too light for the contact at the default numerics: the
    # particles' contact frequency is beyond the stability of the RK4 sub-steps.
    sim.record_streams(["displacement"])
    sim.spin_until(
        lambda: sim.displacement and sim.displacement[-1][0] > sim.window[1],
        what="displacement again",
    )
    seen = len(sim.displacement)
    # at least one sample after the snapshot, so the finiteness check below has something to check
    sim.spin_until(
        lambda: len(sim.displacement) > seen, what="a displacement sample before the change"
    )
    assert sim.set("feed_mass_kg", 1e-4).successful
    sim.spin_until(
        lambda: sim.diagnostics and sim.diagnostics[-1][1] == 2, what="ERROR diagnostics"
    )
    _, level, message, values = sim.diagnostics[-1]
    assert "diverged" in message and values["state"] == "diverged"
    last_good = float(values["last_good_time_s"])
    assert last_good > 0
    sim.spin_for(0.5)
    stopped_at = sim.sim_time()
    sim.spin_for(0.5)
    assert (
        sim.sim_time() == stopped_at and stopped_at <= last_good + CHUNK_S
    )  # integration stopped
    sim.stop_streams()
    published = np.array([s[1:3] for s in sim.displacement[seen:]])
    assert len(published) > 0 and np.isfinite(published).all()  # nothing non-finite was handed on
    reply = sim.trigger("resume")
    assert not reply.success and "sim/reset" in reply.message
    assert sim.set("feed_mass_kg", FEED_KG).successful
    reply = sim.trigger("reset")
    assert reply.success and "divergence cleared" in reply.message, reply.message
    sim.spin_until(lambda: 0.0 < sim.sim_time() < stopped_at, what="the clock to restart from 0")
    restarted = sim.sim_time()
    sim.spin_until(lambda: sim.sim_time() > restarted + 0.1, what="time to run after the reset")
    _, level, message, values = sim.next_diagnostics()
    assert level != 2 and values["state"] == "running" and values["last_good_time_s"] == "", (
        message
    )


def run_node(*ros_args, timeout=60):
    return subprocess.run(
        [sys.executable, "-m", "conveyor_twin.nodes.sim_node", "--ros-args", *ros_args],
        cwd=ROOT,
        env=private_env(),
        capture_output=True,
        text=True,
        timeout=timeout,
    )


@pytest.mark.parametrize(
    "section, expected",
    [
        (
            "time_step_s: 1",
            "sim.yaml: parameter 'time_step_s' = 1 must be a double (write 1.0, not 1)",
        ),
        (
            "time_step_s: 0.001\n    displacement_rate_hz: 2000.0",
            "sim.yaml: parameter 'displacement_rate_hz' = 2000.0 is above the integration rate "
            "1/time_step_s = 1000 Hz",
        ),
        ("no_such_parameter: 1.0", "sim.yaml: unknown parameter 'no_such_parameter'"),
    ],
)
def test_bad_parameters_file_is_one_line_on_stderr_and_exit_2(tmp_path, section, expected):
    path = tmp_path / "sim.yaml"
    path.write_text(f"sim_node:\n  ros__parameters:\n    {section}\n")
    run = run_node("--params-file", str(path))
    assert run.returncode == 2, run.stderr
    lines = run.stderr.strip().splitlines()
    assert len(lines) == 1 and lines[0].startswith(f"sim_node: error: {expected}"), run.stderr


def test_bad_override_is_one_line_on_stderr_and_exit_2():
    run = run_node("-p", "feed_mass_kg:=-1.0")
    assert run.returncode == 2
    assert run.stderr.strip() == (
        "sim_node: error: parameter 'feed_mass_kg' = -1.0 is below the minimum; "
        "allowed: a finite double in [0.0001, 50]"
    )
