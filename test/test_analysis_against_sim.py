"""The camera's measurement of the live twin against the simulation's own ground truth.

sim_node starts pre-synchronised at the working point (1 kg, 40 N, 160 rad/s) and analysis_node
films it with the shipped camera settings (100 Hz, default noise). The truth is what the sim itself
publishes at 1 kHz over the same stretch: the vibrators' speed, the trough's fundamental along its
major axis, the mean horizontal velocity of the 20 particles.
"""

import math

import numpy as np
import pytest
from geometry_msgs.msg import TwistStamped, Vector3Stamped

from conveyor_twin.physics import layout as L
from conveyor_twin.physics.harmonics import harmonic, motion_ellipse, whole_periods
from sim_probe import Probe
from processes import assert_clean_exits, start_node, stop_process
from ros_graph import stamp_s

SPEED_RAD_S = 160.0
SETTLE_S = 14.0  # simulated s: the working point is steady after ~9 s (see test_steady_state)
WINDOW_S = 2.0  # the camera's shipped FFT window
#: the sim's 1 kHz streams at half rate: still 20 samples a vibration period for the truth and 5
#: for each camera frame, and half the callbacks for this test's probe, which must take them all
TRUTH_RATE_HZ = 500.0


@pytest.fixture(scope="module")
def filmed(graph, tmp_path_factory):
    log_dir = tmp_path_factory.mktemp("filmed")
    nodes = [
        start_node(
            "sim_node",
            log_dir,
            graph,
            f"initial_synchronous_speed_rad_s:={SPEED_RAD_S}",
            f"displacement_rate_hz:={TRUTH_RATE_HZ}",
        ),
        start_node(
            "analysis_node",
            log_dir,
            graph,
            "use_sim_time:=true",
            f"nyquist_reference_rate_hz:={TRUTH_RATE_HZ}",
        ),
    ]
    probe = Probe()
    probe.record_streams(["displacement", "feed_velocity", "joints"])
    vibration, transport = [], []
    probe.node.create_subscription(
        Vector3Stamped,
        "analysis/vibration",
        lambda m: vibration.append(
            (stamp_s(m.header.stamp), m.vector.x, m.vector.y, math.degrees(m.vector.z))
        ),
        100,
    )  # topic: rad
    probe.node.create_subscription(
        TwistStamped,
        "analysis/transport_velocity",
        lambda m: transport.append((stamp_s(m.header.stamp), m.twist.linear.x)),
        100,
    )
    try:
        # The truth streams are best effort: on a loaded machine the probe can miss a stretch of
        # them. An estimate is compared only with a truth window the probe received complete; a
        # later estimate is waited for otherwise.
        probe.spin_until(
            lambda: (
                probe.sim_time() > SETTLE_S
                and vibration
                and vibration[-1][0] > SETTLE_S
                and transport
                and transport[-1][0] > SETTLE_S
                and _truth_complete(probe.displacement, vibration[-1][0])
            ),
            timeout_s=180.0,
            what="the camera's estimates after the settling time, with their truth complete",
        )
        yield probe, vibration[-1], transport[-1]
    finally:
        probe.close()
        codes = {name: stop_process(proc) for name, proc, _ in nodes}
        for _, _, log in nodes:
            log.close()
        assert_clean_exits(codes, log_dir)


def _truth_window(samples, t_end):
    return [s for s in samples if t_end - WINDOW_S <= s[0] <= t_end]


def _truth_complete(displacement, t_end) -> bool:
    """The probe holds over 90 % of the displacement samples of the window ending at ``t_end``.

    Asked after every message the probe takes: it counts back from the newest sample instead of
    scanning the whole record as :func:`_truth_window` does (one writer's samples arrive in time
    order), so that waiting costs the probe no more as the record grows."""
    start, n = t_end - WINDOW_S, 0
    for sample in reversed(displacement):
        if sample[0] < start:
            break
        n += sample[0] <= t_end
    return n > 0.9 * WINDOW_S * TRUTH_RATE_HZ


def test_camera_frequency_amplitude_and_transport_velocity_match_the_simulation(filmed):
    probe, (t_v, frequency_hz, amplitude_m, direction_deg), (t_t, velocity_m_s) = filmed
    joints = _truth_window(probe.joints, t_v)
    speed = float(np.mean([v[L.PHI1] for _, _, _, v in joints]))
    disp = _truth_window(probe.displacement, t_v)
    t = np.array([d[0] for d in disp])
    window = whole_periods(t, speed)
    x = np.array([d[1] for d in disp])[window]
    z = np.array([d[2] for d in disp])[window]
    truth = motion_ellipse(harmonic(t[window], x, speed), harmonic(t[window], z, speed))
    feed = _truth_window(probe.feed_velocity, t_t)
    true_velocity = float(np.mean([v for _, v in feed]))
    print(
        f"camera: {frequency_hz:.4f} Hz, {amplitude_m * 1e3:.4f} mm at {direction_deg:.2f} deg, "
        f"{velocity_m_s:.4f} m/s; sim: {speed / (2 * math.pi):.4f} Hz, "
        f"{truth.amplitude_m * 1e3:.4f} mm at "
        f"{truth.direction_deg:.2f} deg, {true_velocity:.4f} m/s"
    )
    assert frequency_hz == pytest.approx(speed / (2 * math.pi), rel=0.005)
    assert amplitude_m == pytest.approx(truth.amplitude_m, rel=0.05)
    assert direction_deg == pytest.approx(truth.direction_deg, abs=2.0)
    assert true_velocity > 0.03  # the feed really moves at this working point
    assert velocity_m_s == pytest.approx(true_velocity, rel=0.05)
