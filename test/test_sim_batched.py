"""sim_node's batched/samples, fast-forwarding, as a real process read over DDS.

One sim_node at real_time_factor 0, presynchronised at 160 rad/s: the batches must hold every
sample without a gap, equal the SPEC topic's messages bit for bit, and /clock must announce each
stretch (once per batch_period_s), sent before its samples.
"""

import numpy as np
import pytest
from geometry_msgs.msg import Vector3Stamped
from rclpy.qos import QoSProfile
from rosgraph_msgs.msg import Clock
from std_msgs.msg import Float64MultiArray

from conveyor_twin.nodes import batched
from conveyor_twin.nodes import interface as I
from processes import node_process
from ros_graph import GraphNode, stamp_s
from sim_probe import SENSOR

BATCH_S = 0.1


@pytest.fixture(scope="module")
def received(graph, tmp_path_factory):
    with node_process(
        "sim_node",
        tmp_path_factory.mktemp("sim"),
        graph,
        "initial_synchronous_speed_rad_s:=160.0",
        "real_time_factor:=0.0",
        timeout_s=10,
    ):
        probe = GraphNode("batched_probe")
        try:
            node = probe.node
            got = {"clock": [], "batches": [], "displacement": []}
            node.create_subscription(
                Clock,
                "/clock",
                lambda m: got["clock"].append(stamp_s(m.clock)),
                QoSProfile(depth=1000),
            )
            # each batch with the latest clock taken before it: the clock must have announced it
            node.create_subscription(
                Float64MultiArray,
                I.BATCHED,
                lambda m: got["batches"].append(
                    (got["clock"][-1] if got["clock"] else None, batched.read(m))
                ),
                I.batched_qos(),
            )
            node.create_subscription(
                Vector3Stamped,
                I.TROUGH_DISPLACEMENT,
                lambda m: got["displacement"].append(
                    (stamp_s(m.header.stamp), m.vector.x, m.vector.z)
                ),
                SENSOR,
            )
            # the test below says how many arrived: a shortfall is its failure, not this fixture's
            probe.client.spin_until(lambda: len(got["batches"]) >= 40, 120.0)
            yield got
        finally:
            probe.close()


def test_the_batches_hold_every_sample_without_a_gap(received):
    assert len(received["batches"]) >= 40, "fewer than 40 batches within 120 s"
    tables = [b["displacement"] for _, b in received["batches"]]
    t = np.concatenate([tab[:, 0] for tab in tables])
    # 1 kHz without a hole from the first batch taken to the last (reliable delivery)
    assert np.allclose(np.diff(t), 1e-3, rtol=0, atol=1e-9)
    # one batch per batch_period_s of simulated time, at every stream's rate
    for _, b in received["batches"][1:]:
        assert len(b["displacement"]) == 100 and len(b["joint_state"]) == 20
        assert len(b["particles"]) == 20


def test_a_batch_carries_the_spec_topics_values_bit_for_bit(received):
    rows = {
        round(t * 1e6): (x, z)
        for _, b in received["batches"]
        for t, x, z in b["displacement"][:, :3].tolist()
    }
    pairs = [
        (rows[round(t * 1e6)], (x, z))
        for t, x, z in received["displacement"]
        if round(t * 1e6) in rows
    ]
    # best effort may drop some single messages on a loaded machine; most arrive
    assert len(pairs) > 0.5 * len(received["displacement"]) > 100
    assert all(a == b for a, b in pairs)


def test_fast_forwarding_the_clock_announces_each_stretch_once_before_its_samples(received):
    steps = np.diff(received["clock"]) / BATCH_S
    # whole stretches (a reader that falls behind a reliable writer's history may miss one)
    assert np.allclose(steps, np.rint(steps), rtol=0, atol=1e-6)
    assert np.median(np.rint(steps)) == 1.0
    clock = np.array(received["clock"])
    late = 0
    for announced, b in received["batches"]:
        end = b["displacement"][-1, 0]
        # every stretch's end is announced on /clock
        assert np.min(np.abs(clock - end)) < 1e-9
        # ... before its samples: sent first, and mostly taken first. DDS keeps no order between
        # two topics' deliveries, so a batch may be taken a moment before the clock sent ahead
        # of it (once in a CI rehearsal: 2.2 s with 2.1 s announced), never a stretch later
        assert announced is not None and end <= announced + BATCH_S + 1e-9
        late += end > announced + 1e-9
    assert late <= 0.1 * len(received["batches"])
