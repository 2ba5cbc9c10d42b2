"""analysis_node takes simulation time from its samples: a batch whose times are not finite must
neither stop it nor become its time (a real node process, fed over DDS)."""

import numpy as np
import pytest
from diagnostic_msgs.msg import DiagnosticArray
from std_msgs.msg import Float64MultiArray

from conveyor_twin.nodes import interface as I
from processes import node_process
from ros_graph import GraphNode, stamp_s
from test_batched import displacement_batch

T0 = 50.0  # s of simulation time of the good batch


def test_a_batch_with_a_non_finite_time_leaves_the_time_at_the_last_finite_sample(graph, tmp_path):
    probe = GraphNode("bad_batch_probe")
    pub = probe.node.create_publisher(Float64MultiArray, I.BATCHED, I.batched_qos())
    stamps = []
    probe.node.create_subscription(
        DiagnosticArray,
        I.DIAGNOSTICS,
        lambda m: stamps.extend(stamp_s(m.header.stamp) for s in m.status if "camera" in s.name),
        10,
    )
    try:
        with node_process("analysis_node", tmp_path, graph, "diagnostics_period_s:=0.2") as proc:
            probe.spin_until(lambda: pub.get_subscription_count() > 0, 30.0, "analysis_node")
            for t in (T0 + np.arange(100) * 1e-3, np.array([T0 + 0.1, np.nan])):
                pub.publish(displacement_batch(t, 1e-3 * np.sin(2 * np.pi * 25.0 * t)))
            probe.spin_for(1.5)
            assert proc.poll() is None, (tmp_path / "analysis_node.log").read_text()
            probe.spin_until(lambda: len(stamps) >= 3, 10.0, "the camera's diagnostics")
            # the newest finite sample: the bad batch's first row, not its NaN
            assert stamps[-1] == pytest.approx(T0 + 0.1, abs=1e-9)
    finally:
        probe.close()
