"""sim_node's topics as a real process: rates, stamps, frames and names, and the samples
against the ROS-free core.

One node for the module (``sim_probe.started_sim``: presynchronised at 160 rad/s with 1.0 kg of
feed, default rates and chunks). The first seconds of simulation are recorded once and compared
with the core and the TwinRunner run in this process with the same parameters.
"""

import math
import threading

import numpy as np
import pytest
from geometry_msgs.msg import WrenchStamped
from sensor_msgs.msg import JointState

from sim_probe import FEED_KG, RATES, SENSOR, SPEED, STREAMS, started_sim
from conveyor_twin.params.sim import SIM_PARAMS
from conveyor_twin.params.spec import load_node_params
from conveyor_twin.physics import layout as L
from conveyor_twin.physics.simulation import Record, Simulation
from conveyor_twin.runner.twin import TwinRunner
from conveyor_twin.physics.harmonics import harmonic, motion_ellipse, whole_periods

RECORD_S = 2.5  # simulation time recorded for the comparison with the core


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
    with started_sim(graph, tmp_path_factory.mktemp("sim"), STREAMS) as probe:
        start = probe.clock[0][1]
        probe.window = (start, start + RECORD_S)
        reference = {}
        # The numba kernels release the GIL: the core integrates while this thread receives.
        worker = threading.Thread(
            target=lambda: reference.update(
                zip(("sim", "record"), core_reference(probe.window[1]))
            )
        )
        worker.start()
        try:
            probe.spin_until(
                lambda: probe.sim_time() >= probe.window[1] + 0.05,
                timeout_s=90.0,
                what=f"{RECORD_S} s of simulation time",
            )
            # The best-effort 1 kHz streams trail the reliable /clock on a slow machine: take what
            # is still on its way before judging what arrived.
            probe.spin_until(
                lambda: all(
                    getattr(probe, name) and getattr(probe, name)[-1][0] >= probe.window[1]
                    for name in ("displacement", "tau", "feed_velocity")
                ),
                timeout_s=20.0,
                what="the fast streams up to the end of the recorded stretch",
            )
        finally:
            worker.join()
        probe.reference = reference
        probe.stop_streams()
        probe.recorded = {name: list(getattr(probe, name)) for name in ("clock", *STREAMS)}
        yield probe


def displacement_at(record, displacement):
    """The displacement samples at the times of ``record`` (ms grid): ``record``'s row of each
    time, and (row, x, z) of each sample found there."""
    by_time = {round(t * 1000): i for i, t in enumerate(record.t)}
    pairs = [
        (by_time[round(t * 1000)], x, z)
        for t, x, z, _ in displacement
        if round(t * 1000) in by_time
    ]
    return by_time, pairs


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
    by_time, pairs = displacement_at(record, sim.recorded["displacement"])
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
    by_time, pairs = displacement_at(record, sim.recorded["displacement"])
    # what arrived (best effort drops samples on a loaded machine) equals the runner's exactly
    assert len(pairs) > 0.1 * RECORD_S * RATES["displacement"]
    i, x, z = (np.array(c) for c in zip(*pairs))
    assert np.array_equal(x, q[i, L.X]) and np.array_equal(z, q[i, L.Y])
    core = sim.reference["record"]
    # the runner's chunks are the unsplit core run, sample for sample (the runner stops at a
    # whole chunk, at or after the core's end)
    n = len(core.t)
    assert len(record.t) >= n
    assert np.allclose(record.t[:n], core.t, rtol=0, atol=1e-12)
    assert np.array_equal(record.data[:n], core.data)
    joints = [
        (by_time[round(t * 1000)], pos, vel)
        for t, _, pos, vel in sim.recorded["joints"]
        if round(t * 1000) in by_time
    ]
    i = np.array([j[0] for j in joints])
    assert np.array_equal(np.array([j[1] for j in joints]), q[i])
    assert np.array_equal(np.array([j[2] for j in joints]), record.qd[i])


def test_joint_efforts_are_the_motor_torques_and_the_foundation_force_is_published(sim):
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
